"""Runnable examples, each also a test with measured figures.

Every example is a function ``run(element=..., mesh=...) -> dict`` returning
``{"name", "element", "mesh", "checks": [{"what", "measured", "reference",
"tolerance", "passed"}, ...], "series": {...}}``; ``flexplate example NAME``
runs one from the command line, ``python -m flexplate.examples.statics``
runs the static ones.
"""

from __future__ import annotations

from dataclasses import dataclass


def check(what: str, measured: float, reference: float, tolerance: float, relative: bool = False,
          at_least: bool = False) -> dict:
    """One measured figure beside its reference value.

    ``at_least``: passes when ``measured >= reference - tolerance`` (e.g. an
    observed convergence order).
    """
    dev = abs(measured - reference) / (abs(reference) if relative and reference else 1.0)
    ok = measured >= reference - tolerance if at_least else dev <= tolerance
    return {
        "what": what,
        "measured": float(measured),
        "reference": float(reference),
        "tolerance": float(tolerance),
        "relative": relative,
        "passed": bool(ok),
    }


@dataclass(frozen=True)
class Example:
    name: str
    summary: str
    run: object
    elements: tuple
    default_mesh: int
    #: why the example has no model file (examples/), if it has none
    no_model_file: str = ""


def registry() -> dict[str, Example]:
    from . import dynamics, flying, statics, sze

    out = {}
    for mod in (statics, dynamics, flying, sze):
        for ex in mod.EXAMPLES:
            out[ex.name] = ex
    return out
