"""docs/performance.md, issue 17's target 2 (the DKT cantilever in dynamics): the block is the one
bench/dkt_dynamics.py renders from bench/dkt_dynamics.json (CPU times are not re-measured), the
benchmark is the case it claims, and the tip history it stores is the code's."""

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_docs_figures import ROOT, _bench, _block  # noqa: E402


def _data():
    return json.loads((ROOT / "bench" / "dkt_dynamics.json").read_text())


def test_the_dkt_dynamics_block_in_the_docs_is_the_benchmark():
    dd = _bench("dkt_dynamics")
    data = _data()
    assert _block("performance.md", "dkt-dynamics") == dd.block(data)
    assert {(r["version"], r["newton"]) for r in data["runs"]} == {(v, n) for v in ("this", data["label"])
                                                                     for n in ("modified", "full")}
    # the versions compute the same motion: the claim of the block's last line
    assert max(data["tip_difference"].values()) < 1e-10


def test_the_dkt_dynamics_benchmark_is_the_case_it_claims():
    """512 ``dkt-spacar`` triangles (16 x 16 squares, ``/``), the full problem, clamped at x = 0,
    dt = 0.5 ms, gravity 9.81 m/s^2 along -z."""
    dd = _bench("dkt_dynamics")
    m = dd._model()
    assert (m.mesh.n_cells, m.element_type.name, m.mesh.pattern, m.bc, dd.DT, dd.G) == (
        512, "dkt-spacar", "/", "CFFF", 5e-4, 9.81)
    assert all(r["cells"] == 512 for r in _data()["runs"])


def test_the_dkt_dynamics_tip_history_is_the_codes():
    """The first 12 steps of the stored tip history (modified Newton), recomputed."""
    from flexplate.analysis.dynamic import DynamicSettings, integrate

    dd = _bench("dkt_dynamics")
    m = dd._model()
    r = integrate(m, DynamicSettings(dt=dd.DT, t_end=12 * dd.DT, newton="modified"), gravity=(0, 0, -dd.G))
    tip = int(np.argmax(m.mesh.points @ (1.0, 1.0, 0.0)))
    w = np.array([m.kernel.node_translations(q)[tip, 2] for q in r.q])
    stored = np.array(_data()["tip_history"][:13])
    assert np.abs(w[-1]) > 1e-5  # it fell
    assert np.abs(w - stored).max() <= 1e-10 * np.abs(stored).max()
