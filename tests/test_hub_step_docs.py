"""docs/performance.md, a plate on a spinning hub (issue 17, target 4a): the figures of the page are
the benchmarks' (bench/hub_step.json, bench/hub_profile.json)."""

import json

from test_docs_figures import ROOT, _bench, _block


def _glance_row() -> str:
    text = (ROOT / "docs" / "performance.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| 4a. ")]
    assert len(rows) == 1
    return rows[0]


def test_the_hub_profile_in_the_docs_is_the_benchmark():
    """The hub-profile block renders bench/hub_profile.json, whose phases lie within the steps' time."""
    hp = _bench("hub_profile")
    data = json.loads((ROOT / "bench" / "hub_profile.json").read_text())
    assert _block("performance.md", "hub-profile") == hp.block(data)
    for run in data["runs"]:
        assert 0 < sum(run["phases"].values()) < run["step_seconds"]


def test_the_targets_row_quotes_the_hub_step_benchmark():
    """Issue 17's at-a-glance row of target 4a quotes bench/hub_step.json's figures: the range of
    CPU ms per step of this version and of the baseline, measured alternately in one sitting, and
    the status follows from the target of 50 ms."""
    data = json.loads((ROOT / "bench" / "hub_step.json").read_text())
    after = [x for r in data["runs"] for x in r["ms"]]
    before = [x for r in data["runs"] for x in r["before_ms"]]
    row = _glance_row()
    assert f"{min(after):.0f}-{max(after):.0f} ms" in row
    assert f"{min(before):.0f}-{max(before):.0f} ms" in row
    assert data["baseline"] in row
    status = row.split("|")[4]
    assert ("not met" in status) == (max(after) > 50.0)


def test_the_hub_histories_in_the_docs_are_the_benchmark():
    """The hub-histories block renders bench/hub_histories.json, and it says what the page says of it:
    the tip's and the hub's histories of this version are the baseline's to the Newton tolerance, the
    joints' reactions to 1e-4 of their largest value (the welded nodes' exact accelerations)."""
    hh = _bench("hub_histories")
    data = json.loads((ROOT / "bench" / "hub_histories.json").read_text())
    assert _block("performance.md", "hub-histories") == hh.block(data)
    assert len(data["cases"]) == 3
    for case in data["cases"]:
        d = case["differences"]
        for quantity in ("tip in-plane positions [m]", "hub coordinates", "energies [J]"):
            assert d[quantity]["max_difference"] <= 1e-9 * d[quantity]["max_value"]
        assert d["tip deflection (z) [m]"]["max_difference"] <= 1e-8 * d["tip deflection (z) [m]"]["max_value"]
        for quantity in ("reactions, force [N]", "reactions, moment [N m]"):
            assert d[quantity]["max_difference"] <= 1e-4 * d[quantity]["max_value"]
