"""The command line: JSON outputs of modal / static / ritz, and bad input."""

import json

import numpy as np
import pytest

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.cli import main
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_triangles
from flexplate.model import Model
from flexplate.paper import load_tables, table_column
from flexplate.paper.normalization import Omega

MODAL_KEYS = {"element", "bc", "mesh", "size", "thickness", "material", "dofs", "rigid_modes", "modes"}


def _check_modal_schema(d, mesh_keys):
    assert MODAL_KEYS <= set(d)
    assert set(d["mesh"]) >= mesh_keys
    assert set(d["material"]) == {"E", "nu", "rho"}
    assert len(d["size"]) == 2
    for m in d["modes"]:
        assert set(m) == {"Omega", "omega", "f", "kind"}
        assert m["f"] == pytest.approx(m["omega"] / (2 * np.pi), rel=1e-12)


def test_modal_json(tmp_path, capsys):
    f = tmp_path / "modal.json"
    assert main(["modal", "--paper-units", "--element", "dkt", "--mesh", "4", "--bc", "CCCC", "--json", str(f)]) == 0
    d = json.loads(f.read_text())
    _check_modal_schema(d, {"nx", "ny", "pattern"})
    assert d["element"] == "dkt-spacar" and d["bc"] == "CCCC"
    assert d["mesh"] == {"nx": 4, "ny": 4, "pattern": "diamond"}
    assert d["size"] == [1.0, 1.0] and d["thickness"] == 0.01
    assert d["material"] == {"E": 1.0, "nu": 0.3, "rho": 1.0}
    assert d["rigid_modes"] == 0 and len(d["modes"]) == 10
    assert all(m["kind"] == "transverse" for m in d["modes"])
    # the same as a direct modal() run
    model = Model(rectangle_triangles(4, 4, 1.0, 1.0, pattern="diamond"), "dkt", Section(Material(1.0, 0.3, 1.0), 0.01),
                  "CCCC", "transverse")
    res = modal(model, ModalSettings(n_modes=10, kind="transverse"))
    assert d["dofs"] == model.n_subproblem_dofs == 75
    np.testing.assert_allclose([m["Omega"] for m in d["modes"]], Omega(model, res), rtol=1e-12)
    np.testing.assert_allclose([m["omega"] for m in d["modes"]], res.omega, rtol=1e-12)
    assert "75 dofs" in capsys.readouterr().out


def test_modal_element_options(tmp_path, capsys):
    """--option mass_rule=3: the paper's ANCFfp mass; Table 5, 2x2, mode 8 prints 54.6686
    (the exact mass gives 54.5928, docs/reproduction.md#ancffp-table-5)."""
    f = tmp_path / "fp.json"
    assert main(["modal", "--paper-units", "--element", "ancf-fp", "--mesh", "2", "--modes", "8", "--option", "mass_rule=3",
                 "--json", str(f)]) == 0
    d = json.loads(f.read_text())
    assert d["options"] == {"mass_rule": 3}
    assert round(d["modes"][7]["Omega"], 4) == 54.6686
    capsys.readouterr()
    assert main(["modal", "--paper-units", "--element", "ancf-fp", "--mesh", "2", "--option", "mass_rul=3"]) == 2
    assert capsys.readouterr().err.strip() == ("flexplate: error: element 'ancf-fp' has no option 'mass_rul'; "
                                               "allowed: mass_rule")


def test_modal_hotint_fd(tmp_path, capsys):
    """--hotint-fd: HOTINT's finite-difference stiffness; with the paper's step and mass the CCCC
    16x16 ANCFfp column of Table 8 to every printed digit (docs/reproduction.md#hotint-fd)."""
    from flexplate.paper import table_column

    f = tmp_path / "cccc.json"
    assert main(["modal", "--paper-units", "--element", "ancf-fp", "--mesh", "16", "--bc", "CCCC", "--option", "mass_rule=3",
                 "--hotint-fd", "2e-9", "--json", str(f)]) == 0
    assert "HOTINT's finite-difference stiffness (numdiffepsi 2e-09)" in capsys.readouterr().out
    d = json.loads(f.read_text())
    assert d["hotint_numdiffepsi"] == 2e-9
    for m, p in zip(d["modes"], table_column(8, 2)):
        assert abs(m["Omega"] - p) <= 0.5e-6, (m["Omega"], p)
    assert main(["modal", "--paper-units", "--element", "ancf-tp", "--mesh", "2", "--hotint-fd", "1e-9"]) == 2
    assert capsys.readouterr().err.strip() == ("flexplate: error: --hotint-fd: the HOTINT finite-difference emulation is for "
                                               "ancf-fp; the model has 'ancf-tp'")
    assert main(["modal", "--paper-units", "--element", "ancf-fp", "--mesh", "2", "--hotint-fd", "1e-9", "--spin", "1"]) == 2
    assert "--hotint-fd and --spin are not allowed together" in capsys.readouterr().err


def test_static_json(tmp_path):
    f = tmp_path / "static.json"
    assert main(["static", "--element", "dkt", "--mesh", "2", "--load", "moment", "--json", str(f)]) == 0
    d = json.loads(f.read_text())
    assert {"element", "load", "mesh", "dofs", "w", "phi"} <= set(d)
    assert d["load"] == "moment" and d["mesh"]["nx"] == d["mesh"]["ny"] == 2
    printed = load_tables()["1"]["data"]["w"]["2x2"]["SPACAR"]
    assert printed == 1.006890
    assert f"{d['w']:.6f}" == "1.006890" and abs(d["w"] - printed) <= 0.5e-6
    assert abs(d["phi"] - load_tables()["1"]["data"]["phi"]["2x2"]["SPACAR"]) <= 0.5e-6


def test_static_clean_variant(tmp_path):
    f = tmp_path / "clean.json"
    assert main(["static", "--mesh", "2", "--clean", "--json", str(f)]) == 0
    assert abs(json.loads(f.read_text())["w"] - 1.006890) > 1e-4  # docs/reproduction.md: the slip node


def test_ritz_json(tmp_path):
    f = tmp_path / "ritz.json"
    assert main(["ritz", "--paper-units", "--bc", "CCCC", "--modes", "4", "--json", str(f)]) == 0
    d = json.loads(f.read_text())
    _check_modal_schema(d, set())
    assert d["bc"] == "CCCC" and len(d["modes"]) == 4 and d["rigid_modes"] == 0
    printed = table_column(8, 3)
    assert printed[0] == 3.646062
    for m, p in zip(d["modes"], printed[:4]):
        assert abs(m["Omega"] - p) <= 0.5e-6
    assert f"{d['modes'][0]['Omega']:.6f}" == "3.646062"


@pytest.mark.parametrize("argv", [
    ["modal", "--paper-units", "--bc", "FFX"],
    ["ritz", "--paper-units", "--bc", "FFX"],
    ["reproduce", "--tables", "0"],
    ["reproduce", "--tables", "1,x"],
    ["modal", "--paper-units", "--nu", "0.5"],
    ["ritz", "--paper-units", "--nu", "0.5"],
    ["static", "--nu", "0.5"],
    ["modal", "--paper-units", "--thickness", "-1"],
    ["static", "--thickness", "-1"],
])
def test_bad_input_one_line_exit_2(argv, capsys, tmp_path):
    if argv[0] == "reproduce":
        argv = argv + ["--out", str(tmp_path / "never")]
    assert main(argv) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flexplate: error:"), cap.err
    assert "Traceback" not in cap.err
    if argv[0] == "reproduce":
        assert not (tmp_path / "never").exists()


def test_modal_spin_with_and_without_coriolis(tmp_path):
    """flexplate modal --spin W: the modes of the spinning strip equal the campbell example's
    (flapwise and lead-lag, with the Coriolis coupling; without it, modal() about the same state)."""
    import json

    from flexplate.examples.dynamics import campbell

    args = ["modal", "--element", "ancf-tp", "--nx", "8", "--ny", "1", "--size", "1", "0.1", "--bc", "CFFF",
            "--E", "1e5", "--rho", "1", "--nu", "0", "--spin", "4", "--modes", "4"]
    assert main(args + ["--json", str(tmp_path / "c.json")]) == 0
    assert main(args + ["--no-coriolis", "--json", str(tmp_path / "p.json")]) == 0
    c, p = (json.loads((tmp_path / f).read_text()) for f in ("c.json", "p.json"))
    ref = campbell("ancf-tp", 8, rates=(0.0, 4.0))["series"]
    oc, op = [m["omega"] for m in c["modes"]], [m["omega"] for m in p["modes"]]
    for w, key in ((oc, "flapwise_coriolis"), (oc, "chordwise_coriolis"), (op, "flapwise"), (op, "chordwise")):
        assert min(abs(x - ref[key][1]) for x in w) < 1e-8 * ref[key][1], key
    assert {k: c["spin"][k] for k in ("rate", "axis", "centre", "coriolis")} == \
        {"rate": 4.0, "axis": [0.0, 0.0, 1.0], "centre": [0.0, 0.0, 0.0], "coriolis": True}
    assert 0 < c["spin"]["stretch"] < 1e-3
    assert main(["modal", "--paper-units", "--spin", "1", "--inplane"]) == 2


@pytest.mark.parametrize("cmd", ["modal", "ritz"])
def test_the_material_is_required_unless_the_papers_units_are_asked_for(capsys, tmp_path, cmd):
    """Without --E and --rho a frequency in Hz means nothing: one line naming the missing options
    and --paper-units, exit 2. --paper-units gives the paper's E = rho = 1 (the same omega as an
    explicit --E 1 --rho 1); a given --E with --paper-units keeps its value (omega ~ sqrt(E))."""
    import json

    base = [cmd, "--bc", "CCCC", "--modes", "1"] + (["--mesh", "4"] if cmd == "modal" else [])
    assert main(base) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--E PA" in err[0] and "--rho KG_M3" in err[0] and "--paper-units" in err[0]
    assert main(base + ["--E", "70e9"]) == 2 and "--rho KG_M3" in capsys.readouterr().err
    omega = []
    for k, extra in enumerate((["--paper-units"], ["--E", "1", "--rho", "1"], ["--paper-units", "--E", "4"])):
        out = tmp_path / f"{k}.json"
        assert main(base + extra + ["--json", str(out)]) == 0
        omega.append(json.loads(out.read_text())["modes"][0]["omega"])
    assert omega[0] == omega[1] and omega[2] == pytest.approx(2 * omega[0], rel=1e-12)


def test_example_shows_its_progress_and_quiet_silences_it(capsys, monkeypatch):
    """flexplate example: each time step or load increment of the example is a progress step
    (after the 1 s delay; here the delay is lifted), on stderr; --quiet silences it."""
    from flexplate import progress

    orig = progress.Progress.__post_init__

    def no_delay(self):
        self.delay = 0.0
        self.interval = 0.0
        orig(self)

    monkeypatch.setattr(progress.Progress, "__post_init__", no_delay)
    # a coarse mesh, fast (its checks may fail: exit 1; the progress is what is tested here)
    assert main(["example", "elastica", "--element", "dkt-batoz", "--mesh", "4"]) in (0, 1)
    err = capsys.readouterr().err.splitlines()
    assert len(err) >= 16 and all(line.startswith("elastica: ") for line in err) and "load factor 1" in err[-1]
    assert main(["example", "elastica", "--element", "dkt-batoz", "--mesh", "4", "--quiet"]) in (0, 1)
    assert capsys.readouterr().err == ""


def test_commands_run_with_one_blas_thread_unless_told(monkeypatch, capsys):
    """A command's BLAS threads (threadpoolctl): one by default, FLEXPLATE_BLAS_THREADS's number,
    the user's own OPENBLAS_NUM_THREADS (or OMP_, MKL_) left alone; a bad value is one line, exit 2."""
    from threadpoolctl import threadpool_info

    import flexplate.cli as cli

    seen = []

    def probe(args):
        seen.append(max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"))
        return 0

    monkeypatch.setattr(cli, "_COMMANDS", tuple((n, add, probe if n == "ritz" else cmd) for n, add, cmd in cli._COMMANDS))
    for k in cli._BLAS_ENV + ("FLEXPLATE_BLAS_THREADS",):
        monkeypatch.delenv(k, raising=False)
    before = max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
    assert main(["ritz"]) == 0 and seen[-1] == 1
    monkeypatch.setenv("FLEXPLATE_BLAS_THREADS", "2")
    assert main(["ritz"]) == 0 and seen[-1] == 2
    monkeypatch.setenv("FLEXPLATE_BLAS_THREADS", "auto")
    assert main(["ritz"]) == 0 and seen[-1] == before
    monkeypatch.delenv("FLEXPLATE_BLAS_THREADS")
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    assert main(["ritz"]) == 0 and seen[-1] == before
    capsys.readouterr()
    monkeypatch.setenv("FLEXPLATE_BLAS_THREADS", "0")
    assert main(["ritz"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "FLEXPLATE_BLAS_THREADS = '0' is not allowed" in err[0]
    assert max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas") == before


def test_the_blas_limit_falls_back_without_threadpoolctl(monkeypatch):
    """An install without its dependencies (the MPI set-up's system Python) may lack threadpoolctl:
    the limit is then no limit, and the command runs."""
    import sys as _sys

    from flexplate.solvers.threads import limit_blas_threads

    monkeypatch.setitem(_sys.modules, "threadpoolctl", None)  # import fails
    with limit_blas_threads(1):
        assert main(["ritz", "--bc", "SSSS", "--modes", "2", "--paper-units"]) == 0
