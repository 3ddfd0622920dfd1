"""The paper's printed values (Tables 1-10 of DETC2007-34754) as data."""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources


@lru_cache(maxsize=1)
def load_tables() -> dict:
    """Return the paper's tables in the schema of ``tables.json``.

    Tables 1/2: ``data[w|phi][mesh][column]``; Tables 3-10: ``columns`` and
    ``modes["1".."10"]`` with one value per column (``None`` for "-").
    """
    text = resources.files(__package__).joinpath("tables.json").read_text()
    return json.loads(text)["tables"]


def table_column(table: int | str, column: int) -> list[float | None]:
    """Values of the modes 1..10 of one column of a modal table (3-10)."""
    t = load_tables()[str(table)]
    return [t["modes"][str(k)][column] for k in range(1, 11)]
