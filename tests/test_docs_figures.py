"""Every figure quoted in the docs comes from a script in the repository, and a test fails
when the code's figure moves away from it.

- docs/elements.md#orders is the table that bench/convergence_orders.py writes from
  bench/convergence_orders.json, and that JSON matches the code: coarse meshes of a few
  of its cases are recomputed here and compared with the frequencies it stores.
"""

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _bench(name):
    if str(ROOT / "bench") not in sys.path:  # the benchmarks import their shared helpers (_common)
        sys.path.insert(0, str(ROOT / "bench"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _block(doc: str, key: str, begin: str | None = None, end: str | None = None) -> str:
    """The text between a page's ``<!-- key:begin -->`` and ``<!-- key:end -->`` lines (or the
    markers ``begin``, ``end``)."""
    text = (ROOT / "docs" / doc).read_text()
    begin = f"<!-- {key}:begin -->\n" if begin is None else begin
    end = f"\n<!-- {key}:end -->" if end is None else end
    assert begin in text and end in text, f"docs/{doc} has no {key} block"
    return text.split(begin, 1)[1].split(end, 1)[0]


def test_the_orders_in_the_docs_are_the_benchmarks():
    co = _bench("convergence_orders")
    data = json.loads((ROOT / "bench" / "convergence_orders.json").read_text())
    expected = co.summary_table(data["cases"], "worst_finest") + "\n\n" + co.twisting_table(data["cases"])
    assert _block("elements.md", "orders") == expected


@pytest.mark.parametrize("label", ["dkt-batoz diamond CFFF 1:1", "dkt-spacar / FFFF 2:1", "ancf-tp quad SSSS 1:1"])
def test_the_orders_benchmark_matches_the_code(label):
    co = _bench("convergence_orders")
    data = json.loads((ROOT / "bench" / "convergence_orders.json").read_text())
    (rec,) = [r for r in data["cases"] if f"{r['element']} {r['pattern']} {r['family']}" == label]
    case = co.Case(rec["element"], rec["pattern"], rec["bc"], rec["a"], rec["b"])
    for k, n in enumerate(rec["levels"][:2]):
        omega = co.fe_frequencies(case, n)["omega"]
        np.testing.assert_allclose(omega, rec["omega"][k], rtol=1e-9)


def _examples():
    return json.loads((ROOT / "bench" / "examples.json").read_text())


def test_the_example_tables_in_the_docs_are_the_benchmarks():
    pe = _bench("plot_examples")
    data = _examples()
    assert _block("dynamics.md", "checks:all") == pe.table(data)
    for name in data:
        assert _block("dynamics.md", f"checks:{name}") == pe.example_table(data, name), name


def _rerun(name, element):
    from flexplate.examples import registry

    ex = registry()[name]
    got = ex.run(element=element, mesh=ex.default_mesh)["checks"]
    want = _examples()[name][element]
    assert [c["what"] for c in got] == [c["what"] for c in want]
    for g, w in zip(got, want, strict=True):
        # a check against zero is pinned to 1e-10 absolute: below that its digits are summation-order
        # round-off (the Coriolis coupling's change of the flapwise frequencies: 2.6e-11 to 5.4e-11
        # with the BLAS thread count; its tolerance is 1e-8)
        floor = 1e-10 if w["reference"] == 0 and not w["relative"] else 0.0
        assert g["measured"] == pytest.approx(w["measured"], rel=1e-6, abs=max(1e-12, floor)), (name, element, g["what"])
        assert g["passed"] == w["passed"]


@pytest.mark.parametrize("name,element", [("rollup", "dkt-batoz"), ("rollup", "ancf-tp"), ("buckling", "dkt-batoz"),
                                          ("buckling", "ancf-fp"), ("spinning", "ancf-tp")])
def test_the_examples_benchmark_matches_the_code(name, element):
    _rerun(name, element)


@pytest.mark.slow
@pytest.mark.parametrize("name,element", [("pendulum", "ancf-tp"), ("campbell", "dkt-batoz"),
                                          ("elastica", "ancf-fp"), ("rollup", "dkt-spacar")])
def test_the_slower_examples_match_the_benchmark(name, element):
    _rerun(name, element)


def test_the_long_runs_in_the_docs_are_the_benchmark():
    """docs/dynamics.md#long-runs: every shipped dynamic example to 4 x its t_end for rho_inf = 0.5,
    0.8, 1 (the trust issue's bar: all completed), and the further runs."""
    lr = _bench("long_runs")
    data = json.loads((ROOT / "bench" / "long_runs.json").read_text())
    assert _block("dynamics.md", "long-runs") == lr.table(data["runs"])
    assert _block("dynamics.md", "long-runs:extra") == lr.extra_table(data["extra"])
    shipped = {str(p.relative_to(ROOT)) for p in lr.dynamic_examples()}
    assert {r["example"] for r in data["runs"]} == shipped and data["factor"] == 4.0
    assert {r["rho_inf"] for r in data["runs"]} == {0.5, 0.8, 1.0, None}  # None: the energy-momentum scheme
    assert {(r["example"], r["rho_inf"]) for r in data["runs"]} == {(e, p) for e in shipped for p in (0.5, 0.8, 1.0, None)}
    # the one open case (docs/dynamics.md#long-runs): the undamped hub after its spin-up by generalized-alpha
    # (the energy-momentum scheme runs it: every run of that column completed)
    open_cases = {("examples/multibody/hub.toml", 1.0)}
    done = {(r["example"], r["rho_inf"]) for r in data["runs"] if r["status"] == "completed"}
    assert done == {(r["example"], r["rho_inf"]) for r in data["runs"]} - open_cases


def test_the_energy_momentum_long_runs_in_the_docs_are_the_benchmark():
    """docs/dynamics.md#long-runs-by-the-energy-momentum-scheme (bench/em_long.py): the pendulum and
    the free hub for 100 periods (issue 21), each balance bounded far below energy_tol (0.1)."""
    el = _bench("em_long")
    data = json.loads((ROOT / "bench" / "em_long.json").read_text())
    assert _block("dynamics.md", "em-long") == el.table(data)
    assert [r["example"] for r in data["runs"]] == [c[0] for c in el.CASES]
    for r in data["runs"]:
        assert r["periods"] >= 99.5 and r["created_max"] < 1e-3, r
        assert r["Lz_drift"] < 1e-4, r  # of the largest |L|: the pendulum's L_z about its pin is 0


@pytest.mark.slow
def test_the_undamped_pendulum_runs_to_four_times_its_t_end():
    """The long run that failed at the earlier energy_step_tol = 0.1 (bench/long_runs.json), re-run."""
    lr = _bench("long_runs")
    data = json.loads((ROOT / "bench" / "long_runs.json").read_text())
    (rec,) = [r for r in data["runs"] if r["example"] == "examples/pendulum.toml" and r["rho_inf"] == 1.0]
    r = lr.run_one(ROOT / "examples" / "pendulum.toml", 4.0, 1.0)
    assert r["status"] == "completed" and r["steps"] == rec["steps"]
    assert r["created_max"] == pytest.approx(rec["created_max"], rel=1e-6, abs=1e-9)


def test_the_dynamics_against_exudyn_in_the_docs_is_the_benchmark():
    """docs/performance.md#dynamics-against-exudyn is bench/dynamics_peer.py's table of
    bench/dynamics_peer.json, and its answers agree: every flexplate run's tip history is within
    1e-5 of the tip travel of Exudyn's (issue 17's bar)."""
    dp = _bench("dynamics_peer")
    data = json.loads((ROOT / "bench" / "dynamics_peer.json").read_text())
    assert _block("performance.md", "dynamics-peer") == dp.block(data)
    for n, _ in dp.CASES:
        rows = [r for r in data["rows"] if r["n"] == n]
        ref = np.array(next(r for r in rows if r["code"] == "exudyn")["tip_w"])
        for r in rows:
            w = np.array(r["tip_w"])
            assert len(w) == len(ref) and np.abs(w - ref).max() < 1e-5 * np.abs(ref).max(), (n, r["code"])


def test_the_benchmark_case_is_the_model_it_claims():
    """bench/dynamics_peer.py's flexplate case, 20 steps, recomputed: its tip history is the one the
    JSON stores for the same steps (the code's figure has not moved)."""
    dp = _bench("dynamics_peer")
    data = json.loads((ROOT / "bench" / "dynamics_peer.json").read_text())
    stored = next(r for r in data["rows"] if r["n"] == 8 and r["code"] == "flexplate" and r["newton"] == "full")
    now = dp.flexplate_run(8, 20, "full")
    np.testing.assert_allclose(now["tip_w"], stored["tip_w"][: len(now["tip_w"])], rtol=1e-9, atol=1e-15)


def test_the_results_accuracy_in_the_docs_is_the_benchmark():
    ra = _bench("results_accuracy")
    data = json.loads((ROOT / "bench" / "results_accuracy.json").read_text())
    assert _block("results.md", "accuracy") == ra.table(data)
    assert {r["element"] for r in data["ssss"]} == set(ra.ELEMENTS)


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-batoz", "dkt-spacar"])
def test_the_results_accuracy_benchmark_matches_the_code(element):
    ra = _bench("results_accuracy")
    data = json.loads((ROOT / "bench" / "results_accuracy.json").read_text())
    (rec,) = [r for r in data["ssss"] if r["element"] == element and r["n"] == 8]
    now = ra.ssss(element, 8)
    for key in ("centre_moment", "corner_force"):
        assert now[key] == pytest.approx(rec[key], rel=1e-9)
    (rec,) = [r for r in data["cantilever"] if r["element"] == element and r["nx"] == 8]
    assert ra.cantilever(element, 8, 2)["error"] == pytest.approx(rec["error"], rel=1e-6, abs=1e-10)


def test_the_in_plane_results_accuracy_matches_the_code():
    ra = _bench("results_accuracy")
    data = json.loads((ROOT / "bench" / "results_accuracy.json").read_text())
    assert ra.spinning_disk(8)["l2_error"] == pytest.approx(data["disk"][0]["l2_error"], rel=1e-9)
    assert ra.hole(16)["K"] == pytest.approx(data["hole"][0]["K"], rel=1e-9)
    assert ra.unstructured(8)["rms_error"] == pytest.approx(data["unstructured"][0]["rms_error"], rel=1e-9)
    (rec,) = [r for r in data["cccc"] if r["element"] == "dkt-batoz" and r["n"] == 8]
    assert ra.cccc("dkt-batoz", 8)["edge"] == pytest.approx(rec["edge"], rel=1e-9)


def test_the_undamped_hub_in_the_docs_is_the_benchmark():
    """docs/dynamics.md#long-runs: the undamped hub's steps per second (bench/hub_undamped.py)."""
    hu = _bench("hub_undamped")
    data = json.loads((ROOT / "bench" / "hub_undamped.json").read_text())
    assert _block("dynamics.md", "hub-undamped") == hu.table(data)
    assert [(r["scheme"], r["rho_inf"]) for r in data["runs"]] == list(hu.RUNS)


def test_the_spinning_system_modes_in_the_docs_are_the_benchmark():
    """docs/performance.md, modes of a spinning plate with joints: the block is bench/system_modes.json,
    and the largest case's sparse frequencies are re-computed (the CPU seconds are not)."""
    sm = _bench("system_modes")
    data = json.loads((ROOT / "bench" / "system_modes.json").read_text())
    assert _block("performance.md", "system-modes") == sm.block(data)
    last = data["runs"][-1]
    assert last["path"] == "sparse" and last["coordinates"] >= 1374 and last["max_rel_diff"] < 1e-8
    omega, _, n = sm.modes(last["nx"], "sparse")
    assert n == last["coordinates"] and omega == pytest.approx(last["omega"], rel=1e-9)


@pytest.mark.slow
def test_the_undamped_hubs_width_strain_grows_as_documented():
    """docs/dynamics.md#long-runs, the cause: run undamped by generalized-alpha to 8 s, the strip's
    width strain is the energy-momentum scheme's (its physical value) to 7 s and then grows, as
    bench/hub_undamped.json has it (re-run here; the same figures to round-off amplified by the growth)."""
    hu = _bench("hub_undamped")
    data = json.loads((ROOT / "bench" / "hub_undamped.json").read_text())
    ga = hu.run("generalized-alpha", 1.0, 8.0)
    em = next(r for r in data["runs"] if r["scheme"] == "energy-momentum")
    ref = data["runs"][0]
    got = [c["eyy_max"] for c in ga["seconds"]]
    assert got == pytest.approx([c["eyy_max"] for c in ref["seconds"][:8]], rel=1e-3)
    assert got[:6] == pytest.approx([c["eyy_max"] for c in em["seconds"][:6]], rel=1e-3)
    assert got[7] > 5 * em["seconds"][7]["eyy_max"]


def test_the_reports_verdict_in_the_docs_is_the_screenshots():
    """docs/reproduction.md#the-reports-verdict: the verdict table is bench/report_verdict.json
    (written with the screenshot by bench/report_screenshot.py), the screenshot has the window's
    size, and its rows add up: reproduced + explained + open = printed, per row and in total."""
    import matplotlib.image as mpimg

    rs = _bench("report_screenshot")
    data = json.loads((ROOT / "bench" / "report_verdict.json").read_text())
    assert _block("reproduction.md", "verdict") == rs.table(data)
    img = mpimg.imread(str(ROOT / "docs" / "img" / "report_first_screen.png"))
    assert list(img.shape[1::-1]) == data["window"]
    rows = {r[0]: r[1:] for r in data["rows"]}
    for name, (rep, exp, opn, tot) in rows.items():
        if exp != "–":
            assert int(rep) + int(exp) + int(opn) == int(tot), name
    assert int(rows["all columns"][3]) == sum(int(v[3]) for k, v in rows.items() if k in
                                              ("SPACAR", "ANCFtp", "ANCFfp (model)", "Analytic"))


@pytest.mark.slow
def test_the_reports_verdict_benchmark_matches_the_code():
    """The verdict of bench/report_verdict.json, recomputed from a full reproduction."""
    from flexplate.paper import load_tables
    from flexplate.paper.report import _verdict_rows
    from flexplate.paper.reproduce import compute_reproduction

    ours, extras = compute_reproduction(list(range(1, 11)), quiet=True)
    data = json.loads((ROOT / "bench" / "report_verdict.json").read_text())
    assert [list(r) for r in _verdict_rows(range(1, 11), ours, load_tables(), extras)] == data["rows"]


def test_the_flying_plate_in_the_docs_is_the_benchmark():
    """docs/dynamics.md#the-energy-momentum-scheme: the table is bench/flying_plate.json's, whose
    energy-momentum drifts are at the Newton tolerance and generalized-alpha's at its O(dt^2)
    error; the example's own checks rerun on a coarser mesh hold the same bounds."""
    fp = _bench("flying_plate")
    data = json.loads((ROOT / "bench" / "flying_plate.json").read_text())
    assert _block("dynamics.md", "energy-momentum") == fp.table(data)
    em, ga = data["energy_momentum"], data["generalized_alpha"]
    assert max(em["energy_drift"], em["angular_momentum_drift"], em["linear_momentum_drift"]) < 1e-9
    assert min(ga["energy_drift"], ga["angular_momentum_drift"]) > 1e-4 and ga["outcome"] == "completed"
    assert (ROOT / "docs" / "img" / "flying_plate.png").stat().st_size > 10_000


def _sze_rerun(name, element, mesh, **opts):
    from flexplate.examples import registry

    runs = json.loads((ROOT / "bench" / "sze2004.json").read_text())["runs"]
    want, = [r for r in runs if (r["name"], r["element"], r["mesh"], r["options"]) == (name, element, mesh, opts)]
    got = registry()[name].run(element=element, mesh=mesh, **opts)["checks"]
    assert [c["what"] for c in got] == [c["what"] for c in want["checks"]]
    for g, w in zip(got, want["checks"], strict=True):
        assert g["measured"] == pytest.approx(w["measured"], rel=1e-6, abs=1e-12), (name, element, g["what"])
        assert g["passed"] == w["passed"]


def test_the_sze_benchmarks_in_the_docs_are_the_benchmark():
    """docs/benchmarks.md: the accuracy and CPU table is bench/sze2004.json's, and the quick case
    (the end shear) still gives its figures."""
    sz = _bench("sze2004")
    data = json.loads((ROOT / "bench" / "sze2004.json").read_text())
    assert _block("benchmarks.md", "sze") == sz.table(data["runs"])
    assert [(r["name"], r["element"], r["mesh"], r["options"]) for r in data["runs"]] == list(sz.CASES)
    for img in ("sze_slit_plate", "sze_shear", "sze_rollup"):
        assert (ROOT / "docs" / "img" / f"{img}.png").is_file()
    _sze_rerun("sze-shear", "dkt-batoz", 16)
    _sze_rerun("sze-shear", "ancf-tp", 16)
    _sze_rerun("sze-shear", "ancf-tp48", 8)
    runs = {(r["name"], r["element"], r["mesh"]): r["checks"][0]["measured"] for r in data["runs"] if not r["options"]}
    # the roll-up's prose (docs/benchmarks.md#rollup): tp48 does not converge, fp-nl slowly; Eq. (2)
    # by arc length, and the unit-edge strain that meets the goal
    assert [f"{runs[('sze-rollup', e, m)]:.2g}" for e, m in (("ancf-tp48", 16), ("ancf-tp48", 32), ("ancf-fp-nl", 64),
                                                             ("ancf-fp-nl", 128))] == ["0.0084", "0.01", "0.0028", "0.0019"]
    assert [f"{runs[('sze-rollup', 'dkt-batoz', m)]:.2g}" for m in (64, 128)] == ["0.0085", "0.0035"]
    unit = {(r["element"], r["mesh"]): r for r in data["runs"] if r["options"] == {"bending_strain": "unit-edge"}}
    assert [f"{unit[('dkt-batoz', m)]['checks'][0]['measured']:.2g}" for m in (128, 256)] == ["0.0016", "0.00041"]
    assert f"{unit[('dkt-spacar', 256)]['checks'][0]['measured']:.2g}" == "0.00044"
    assert all(c["passed"] for c in unit[("dkt-batoz", 256)]["checks"]) and unit[("dkt-batoz", 256)]["cpu_s"] < 20


@pytest.mark.slow
@pytest.mark.parametrize("name,element,mesh,opts", [("slit-plate", "dkt-batoz", 10, {}),
                                                     ("slit-plate", "dkt-batoz", 10, {"levels": False, "n_steps": 10}),
                                                     ("sze-rollup", "dkt-batoz", 128, {}),
                                                     ("sze-rollup", "dkt-batoz", 256, {"bending_strain": "unit-edge"})])
def test_the_slower_sze_benchmarks_match_the_code(name, element, mesh, opts):
    _sze_rerun(name, element, mesh, **opts)


def test_the_slit_plates_directions_in_the_docs_are_the_benchmark():
    """docs/benchmarks.md#slit-plate: the CST's grids refined one direction at a time
    (bench/slit_directions.py), the prose's points from its JSON, each direction converging from
    below."""
    sd = _bench("slit_directions")
    data = json.loads((ROOT / "bench" / "slit_directions.json").read_text())
    assert _block("benchmarks.md", "slit-directions") == sd.table(data)
    dev = {(r["n_radial"], r["n_theta"]): 100 * r["dev_A"] for r in data["rows"]}
    assert [round(dev[(10, 160)] - dev[(10, 80)], 1), round(dev[(20, 80)] - dev[(10, 80)], 1),
            round(dev[(10, 80)] - dev[(10, 40)], 1), round(dev[(10, 80)] - dev[(5, 80)], 1)] == [1.6, 0.7, 5.5, 2.0]
    assert dev[(10, 40)] < dev[(10, 80)] < dev[(10, 160)] < 0 and dev[(5, 80)] < dev[(10, 80)] < dev[(20, 80)] < 0
    assert all(abs(r["load_factor"] - 1.0) <= 1e-12 for r in data["rows"])


def test_the_slit_plates_figures_in_the_docs_are_the_benchmarks():
    """docs/benchmarks.md#slit-plate: the OPT membrane's deviations, times and convergence, and the
    CST's times, as bench/sze2004.json has them; the fitted limit from the same records."""
    runs = json.loads((ROOT / "bench" / "sze2004.json").read_text())["runs"]
    text = (ROOT / "docs" / "benchmarks.md").read_text()
    slit = {(r["mesh"], json.dumps(r["options"], sort_keys=True)): r for r in runs
            if r["name"] == "slit-plate" and r["element"] == "dkt-batoz"}

    def get(mesh, **opts):
        return slit[(mesh, json.dumps(opts, sort_keys=True))]

    def dev(r, key="W_A", col=1):
        return 100 * (1 - r["series"][key][-1] / r["series"]["table"][-1][col])

    full = {"levels": False, "n_steps": 10, "line_search": False}
    path = get(12, membrane="andes")
    assert all(c["passed"] for c in path["checks"])
    assert f"W_A is {dev(path):.2f} % and W_B {dev(path, 'W_B', 2):.2f} % below" in text
    assert f"It takes {path['cpu_s']:.1f} CPU s on one thread" in text and path["cpu_s"] < 10
    five, ten = get(12, **{**full, "n_steps": 5}, membrane="andes"), get(12, **full, membrane="andes")
    assert f"{five['cpu_s']:.1f} s in 5 load steps and {ten['cpu_s']:.1f} s in 10" in text
    e = {n: dev(get(n, **full, membrane="andes")) for n in (5, 10, 12, 16)}
    assert (f"{e[5]:.2f} % low on 5 x 40, {e[10]:.2f} % on 10 x 80 ({get(10, **full, membrane='andes')['cpu_s']:.1f} s), "
            f"{e[12]:.2f} % on 12 x 96 and {e[16]:.2f} % on") in text
    C = (e[10] - e[16]) / (1 / 100 - 1 / 256)  # e = e_inf + C / n^2 through 10 and 16
    assert f"about {e[16] - C / 256:.2f} % below" in text
    assert abs((e[16] - C / 256 + C / 144) - e[12]) < 0.02  # and through 12: second order
    cst = get(10)
    assert f"iterations: {cst['cpu_s']:.1f} CPU s on one thread" in text
    assert f"{get(10, **full)['cpu_s']:.1f} s without line search and {get(10, levels=False, n_steps=10)['cpu_s']:.1f} s" \
        in text


@pytest.mark.slow
def test_the_slit_plates_directions_benchmark_matches_the_code():
    sd = _bench("slit_directions")
    data = json.loads((ROOT / "bench" / "slit_directions.json").read_text())
    (rec,) = [r for r in data["rows"] if (r["n_radial"], r["n_theta"]) == (10, 40)]
    got = sd.run(10, 40)
    assert (got["W_A"], got["W_B"]) == (pytest.approx(rec["W_A"], rel=1e-6), pytest.approx(rec["W_B"], rel=1e-6))


def test_the_tp48_orders_in_the_docs_are_the_benchmarks():
    tb = _bench("tp48_orders")
    data = json.loads((ROOT / "bench" / "tp48_orders.json").read_text())
    assert _block("elements.md", "tp48-orders") == tb.render(data)
    assert _block("elements.md", "tp48-large") == tb.render_large(data)


@pytest.mark.parametrize("element,bc,a,b", [("ancf-tp48", "CCCC", 1, 1), ("ancf-tp48", "SCSF", 2, 1),
                                            ("ancf-tp", "FFFF", 1, 1)])
def test_the_tp48_orders_benchmark_matches_the_code(element, bc, a, b):
    tb = _bench("tp48_orders")
    data = json.loads((ROOT / "bench" / "tp48_orders.json").read_text())
    (rec,) = [c for c in data["cases"] if c["kind"] == "modal" and (c["element"], c["bc"], c["a"], c["b"]) ==
              (element, bc, a, b)]
    for k, n in enumerate(data["levels"][:2]):
        np.testing.assert_allclose(tb.frequencies(element, bc, a, b, n), rec["omega"][k], rtol=1e-9)
    (static,) = [c for c in data["cases"] if c["kind"] == "static" and (c["element"], c["bc"]) == ("ancf-tp48", "CCCC")]
    assert tb.centre_deflection("ancf-tp48", "CCCC", data["levels"][0]) == pytest.approx(static["w"][0], rel=1e-9)
    first = data["large"]["ancf-tp48"][0]
    assert tb.large_deflection("ancf-tp48", first["n"])["w_over_h"] == pytest.approx(first["w_over_h"], rel=1e-8)


def _perf_section(name):
    return _block("performance.md", name, f"<!-- bench:{name} -->\n", f"\n<!-- /bench:{name} -->")


def test_the_time_to_accuracy_table_is_the_benchmarks():
    tta = _bench("time_to_accuracy")
    data = json.loads((ROOT / "bench" / "time_to_accuracy.json").read_text())
    assert _perf_section("time-to-accuracy") == tta.render(data).rstrip()


@pytest.mark.parametrize("element", ["ancf-tp48", "skfem-bfs"])
def test_the_time_to_accuracy_benchmark_matches_the_code(element):
    """The frequencies it stores at its two coarsest meshes are the code's (the same errors for
    ancf-tp48 and the BFS rectangle: linearized, they are one element)."""
    if element.startswith("skfem"):
        pytest.importorskip("skfem")
    tta = _bench("time_to_accuracy")
    data = json.loads((ROOT / "bench" / "time_to_accuracy.json").read_text())
    (rec,) = [s for s in data["studies"] if (s["element"], s["bc"]) == (element, "CCCC")]
    for r in rec["runs"][:2]:
        np.testing.assert_allclose(tta.run(element, "CCCC", r["n"])[0], r["omega"], rtol=1e-8)
    other = [s for s in data["studies"] if s["bc"] == "CCCC" and s["element"] in ("ancf-tp48", "skfem-bfs")]
    if len(other) == 2:  # one discretization: the frequencies agree to round-off (measured 1.0e-7 at 48 x 48)
        a, b = ([r["omega"] for r in s["runs"]] for s in other)
        k = min(len(a), len(b))
        np.testing.assert_allclose(a[:k], b[:k], rtol=3e-7)


def test_the_hub_step_table_in_the_docs_is_the_benchmark():
    """docs/performance.md, a plate on a spinning hub: the block is bench/hub_step.json's (CPU
    times are not re-measured), for the 2940-coordinate strip of the issue."""
    hs = _bench("hub_step")
    data = json.loads((ROOT / "bench" / "hub_step.json").read_text())
    assert _block("performance.md", "hub-step") == hs.block(data)
    assert "nx = 48" in hs.model_text("dkt-batoz", 1.0, "full") and "ny = 9" in hs.model_text("dkt-batoz", 1.0, "full")
    assert {(r["element"], r["newton"]) for r in data["runs"]} == {(e, n) for e in ("dkt-batoz", "dkt-spacar")
                                                                     for n in ("full", "modified")}


def test_the_statics_newton_table_in_the_docs_is_the_benchmark():
    """docs/benchmarks.md, full against modified Newton in nonlinear statics: the block is
    bench/statics_newton.json's (CPU seconds, factorizations), as bench/statics_newton.py renders it."""
    sn = _bench("statics_newton")
    data = json.loads((ROOT / "bench" / "statics_newton.json").read_text())
    assert {r["newton"] for r in data["runs"]} == {"full", "modified"}
    assert _block("benchmarks.md", "statics-newton") == sn.block(data)
