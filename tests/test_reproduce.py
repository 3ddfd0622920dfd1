"""`flexplate reproduce` (flexplate.paper.report.run_reproduce) on a subset, --quick."""

import base64
import contextlib
import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

import matplotlib.image as mpimg  # noqa: E402

from flexplate.paper import load_tables  # noqa: E402
from flexplate.paper.agreement import (  # noqa: E402
    PRINTED_DECIMALS,
    REASONS,
    agrees,
    agrees_truncated,
    classify,
    deviation_reason,
    extra_columns,
)
from flexplate.paper.figures import panel_boxes  # noqa: E402
from flexplate.paper.report import run_reproduce  # noqa: E402
from flexplate.paper.reproduce import EXTRA_COLUMNS, Progress, _jobs, n_steps  # noqa: E402

TABLES = (1, 2, 9)
DOCS = Path(__file__).resolve().parents[1] / "docs" / "reproduction.md"
FILES = {"tables.json", "extras.json", "report.md", "report.html", "fig4_chladni.png", "fig5_inplane.png",
         "convergence_FFFF.png", "convergence_SSSS.png", "convergence_CCCC.png", "figures.json", "docs", ".flexplate-manifest.json"}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "sub" / "dir"  # not yet existing
    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        rc = run_reproduce(out, TABLES, quick=True, echo=print)
    return {"out": out, "rc": rc, "stderr": err.getvalue(), "stdout": std.getvalue(),
            "tables": json.loads((out / "tables.json").read_text()),
            "extras": json.loads((out / "extras.json").read_text())}


@pytest.mark.slow
def test_return_code_and_files(run):
    assert run["rc"] == 0
    assert {p.name for p in run["out"].iterdir()} == FILES  # no temporary files left behind
    assert [p.name for p in run["out"].glob(".*")] == [".flexplate-manifest.json"]  # no temporaries


# -- tables.json ----------------------------------------------------------------
def _structure(a, b, path=""):
    """Same keys, list lengths and column keys (values may differ)."""
    if isinstance(b, dict):
        assert isinstance(a, dict) and set(a) == set(b), (path, set(a) ^ set(b))
        for k in b:
            _structure(a[k], b[k], f"{path}/{k}")
    elif isinstance(b, list):
        assert isinstance(a, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            if isinstance(y, (dict, list)):
                _structure(x, y, f"{path}[{i}]")


def test_tables_json_has_the_paper_schema(run):
    doc = run["tables"]
    assert set(doc) == {"source", "tables", "notes"}
    paper = load_tables()
    assert set(doc["tables"]) == {str(t) for t in TABLES}
    for t in TABLES:
        ours, printed = doc["tables"][str(t)], paper[str(t)]
        _structure(ours, printed, f"table {t}")
        if t not in (1, 2):
            assert len(ours["columns"]) == len(printed["columns"])
            assert set(ours["modes"]) == {str(m) for m in range(1, 11)}
            for m in ours["modes"]:
                assert len(ours["modes"][m]) == len(printed["columns"])
            for oc, pc in zip(ours["columns"], printed["columns"]):
                assert oc.get("dofs") == pc.get("dofs")  # our counts equal the printed ones


def test_spacar_entries_match_the_print(run):
    paper, ours = load_tables(), run["tables"]["tables"]
    for t in (1, 2):
        for q in ("w", "phi"):
            for mesh, cols in paper[str(t)]["data"][q].items():
                assert agrees(ours[str(t)]["data"][q][mesh]["SPACAR"], cols["SPACAR"], 6), (t, q, mesh)
                assert agrees(ours[str(t)]["data"][q][mesh]["ANCFtp"], cols["ANCFtp"], 6), (t, q, mesh)
    spec, ot = paper["9"], ours["9"]
    for ci, col in enumerate(spec["columns"]):
        for m in range(1, 11):
            p, o = spec["modes"][str(m)][ci], ot["modes"][str(m)][ci]
            if p is None:
                continue
            if (col.get("mesh"), m) == ("2x2", 5):  # printed truncated (docs/reproduction.md#truncation)
                assert agrees_truncated(o, p, 4) and not agrees(o, p, 4)
                assert math.floor(o * 1e4) / 1e4 == pytest.approx(p, abs=1e-12)
            else:
                assert agrees(o, p, 4), (col, m, o, p)


def test_quick_skips_the_16x16_ancf_fp_runs(run):
    t1 = run["tables"]["tables"]["1"]["data"]
    assert t1["w"]["16x16"]["ANCFfp_nu0.3"] is None and t1["w"]["8x8"]["ANCFfp_nu0.3"] is not None
    nc = run["extras"]["not_computed"]
    assert {(d["table"], d["column"]) for d in nc} >= {(1, "ANCFfp_nu0.3"), (1, "ANCFfp-nl_nu0.3")}
    assert all(d["mesh"] == "16x16" for d in nc)


def test_every_deviation_is_documented(run):
    paper, ours = load_tables(), run["tables"]["tables"]
    for t in TABLES:
        for e in classify(t, ours[str(t)], paper[str(t)]):
            if e.status in ("deviation", "truncated"):
                assert e.reason != "undocumented", (t, e)
    assert "UNDOCUMENTED" not in run["stdout"]


# -- extras.json ------------------------------------------------------------------
def test_extras(run):
    ex = run["extras"]
    assert set(ex["columns"]) == {k for k, v in EXTRA_COLUMNS.items() if set(v["tables"]) & set(TABLES)}
    ours = run["tables"]["tables"]
    devs = []
    for t in (1, 2):
        for q in ("w", "phi"):
            for mesh, cells in ex["tables"][str(t)]["data"][q].items():
                devs.append(abs(cells["SPACAR_clean"] - ours[str(t)]["data"][q][mesh]["SPACAR"]))
    assert 1e-4 < max(devs) < 6e-4  # the clean variant differs by up to 5.6e-4 (NOTES.md)
    t9 = ex["tables"]["9"]
    assert [c["name"] for c in t9["columns"]] == ["Ritz_converged"]
    conv = [t9["modes"][str(m)][0] for m in range(1, 11)]
    np.testing.assert_allclose(conv[:3], [2.32059723, 2.47161848, 2.47161848], atol=1e-8)
    assert ex["tables"]["1"]["free_dofs"]["4x4"]["SPACAR_clean"] == ex["tables"]["1"]["free_dofs"]["4x4"]["SPACAR"] + 1


def test_extras_ancf_fp_hotint_static(run):
    """ANCFfp_hotint_static (Tables 1, 2) in the --quick run: 31 of the 32 computed entries agree to the
    printed digits (the 32nd: nu = 0.3, 1x1, phi of Table 1, on a rounding boundary)."""
    from flexplate.paper.agreement import agrees

    ex, paper = run["extras"], load_tables()
    ok, total = 0, 0
    for t in (1, 2):
        for q in ("w", "phi"):
            for mesh, cells in ex["tables"][str(t)]["data"][q].items():
                for nu in ("0.3", "0.0"):
                    v = cells[f"ANCFfp_hotint_static_nu{nu}"]
                    if v is not None:
                        ok += agrees(v, paper[str(t)]["data"][q][mesh][f"ANCFfp_nu{nu}"], 6)
                        total += 1
    assert (ok, total) == (31, 32)


def test_extras_ancf_fp_director_clamp(run):
    """ANCFfp_director_clamp_nu0.3/_nu0.0 (Tables 1, 2): within 1.5e-4 of the printed ANCFfp; 16x16 skipped by --quick."""
    ex, paper = run["extras"], load_tables()
    n = 0
    for t in (1, 2):
        for q in ("w", "phi"):
            for mesh, cells in ex["tables"][str(t)]["data"][q].items():
                for nu in ("0.3", "0.0"):
                    v = cells[f"ANCFfp_director_clamp_nu{nu}"]
                    if mesh == "16x16":
                        assert v is None
                        continue
                    assert abs(v - paper[str(t)]["data"][q][mesh][f"ANCFfp_nu{nu}"]) < 1.5e-4, (t, q, mesh, nu)
                    n += 1
    assert n == 32
    dofs = ex["tables"]["1"]["free_dofs"]["4x4"]
    assert dofs["ANCFfp_director_clamp_nu0.0"] == dofs["ANCFfp_nu0.0"] + 10  # x_z, y_z free at the 5 clamp nodes
    assert {(d["table"], d["column"]) for d in ex["not_computed"]} >= {(1, "ANCFfp_director_clamp_nu0.0")}
    cols = {c["name"]: c for c in extra_columns(1, ex)}
    assert cols["ANCFfp_director_clamp_nu0.0"]["beside"] == cols["ANCFfp_director_clamp_nu0.0"]["compare"] == "ANCFfp_nu0.0"
    assert cols["ANCFfp_director_clamp_nu0.3"]["beside"] == "ANCFfp_nu0.3"


def test_table7_gets_the_ancf_fp_rxz_column():
    jobs = _jobs((7,), False, load_tables())
    assert (7, "modal-extra", 2, "ANCFfp_rxz", "ancf-fp", 16) in jobs
    assert not [j for t in (6, 8) for j in _jobs((t,), False, load_tables()) if j[3] == "ANCFfp_rxz"]
    ex = {"tables": {"7": {"columns": [{"name": "ANCFfp_rxz", "mesh": "16x16"}],
                           "modes": {str(m): [1.0] for m in range(1, 11)}}}}
    (col,) = extra_columns(7, ex)
    assert col["beside"] == col["compare"] == "ANCFfp"


def test_tables_4_and_6_to_8_get_an_ancf_tp48_column_beside_ancftp():
    """Issue 20: ancf-tp48 beside ANCFtp (not counted against the print): Table 4 one column per
    mesh, Tables 6-8 one at the ANCFtp column's 16x16; none elsewhere. Its SSSS value (Table 7) is the
    closed form Omega_1 = 2 to 2e-6 at 16x16, sixteen times closer than at 8x8 (fourth order)."""
    from flexplate.paper.reproduce import modal_column

    paper = load_tables()
    t4 = [j for j in _jobs((4,), False, paper) if j[3].startswith("ANCFtp48")]
    assert [(j[3], j[5]) for j in t4] == [(f"ANCFtp48 {n}x{n}", n) for n in (1, 2, 4, 8, 16)]
    for t in (6, 7, 8):
        (job,) = [j for j in _jobs((t,), False, paper) if j[3] == "ANCFtp48"]
        assert job[1:] == ("modal-extra", 1, "ANCFtp48", "ancf-tp48", 16)
    assert not [j for t in (3, 5, 9, 10) for j in _jobs((t,), False, paper) if j[3].startswith("ANCFtp48")]
    e16, e8 = (abs(modal_column("ancf-tp48", n, "SSSS", "transverse")[0][0] - 2.0) for n in (16, 8))
    assert e16 < 2e-6 and 12 < e8 / e16 < 20
    ex = {"tables": {"7": {"columns": [{"name": "ANCFtp48", "mesh": "16x16"}],
                           "modes": {str(m): [1.0] for m in range(1, 11)}}}}
    (col,) = extra_columns(7, ex)
    assert col["beside"] == "ANCFtp" and col["compare"] == "Ritz_converged"


# -- report ---------------------------------------------------------------------------
def test_report_md(run):
    md = (run["out"] / "report.md").read_text()
    for t in TABLES:
        assert f"## Table {t}:" in md
    for t in set(range(1, 11)) - set(TABLES):
        assert f"## Table {t}:" not in md
    assert "SPACAR_clean" in md and "Ritz_converged" in md
    assert "ANCFfp_director_clamp_nu0.3" in md and "ANCFfp_director_clamp_nu0.0" in md
    # deviations highlighted, with a reason linking to docs/reproduction.md
    assert re.search(r"\*\*0\.8\d+ / 0\.8\d+ / [-+]\d\.\de-\d+\*\* \[a\]", md)
    assert "reproduction.md#ancffp-cantilever" in md and "reproduction.md#truncation" in md
    # every link to the docs resolves beside the report, to an anchor that exists there
    for target in set(re.findall(r"\]\((docs/[^)#]+)#([^)]+)\)", md)):
        doc = (run["out"] / target[0]).read_text()
        assert f'id="{target[1]}"' in doc, target
    # quick: the 16x16 ANCFfp entries (w, phi; nu = 0.3, 0.0) are not computed
    assert "20 of 36 printed entries agree to the printed digits; 16 documented deviations; 4 not computed." in md
    # the figures, by relative links to files that exist
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert set(links) == {"fig4_chladni.png", "fig5_inplane.png", "convergence_FFFF.png", "convergence_SSSS.png",
                          "convergence_CCCC.png"}
    assert all((run["out"] / name).is_file() for name in links)


def test_report_html_is_self_contained(run):
    text = (run["out"] / "report.html").read_text()
    for t in TABLES:
        assert f"<h2 id='table-{t}'>Table {t}:" in text
    srcs = re.findall(r"<img[^>]*src='([^']+)'", text)
    assert len(srcs) == 5 and all(s.startswith("data:image/png;base64,") for s in srcs)
    blobs = {base64.b64decode(s.split(",", 1)[1]) for s in srcs}
    assert blobs == {(run["out"] / n).read_bytes() for n in ("fig4_chladni.png", "fig5_inplane.png",
                                                              "convergence_FFFF.png", "convergence_SSSS.png",
                                                              "convergence_CCCC.png")}
    assert "class='bad'" in text and "class='trunc'" in text


def test_doc_anchors_exist():
    text = DOCS.read_text()
    for _, anchor in REASONS.values():
        assert f'<a id="{anchor}"></a>' in text, anchor


def test_deviation_reasons():
    assert deviation_reason(3, "4x4", "mode 3") == "truncated"
    assert deviation_reason(8, "Analytic", "mode 9") == "ritz-cccc"
    assert deviation_reason(10, "ANCFtp", "mode 1") == "ancf-t10"
    assert deviation_reason(3, "16x16", "mode 1") == "undocumented"
    assert set(PRINTED_DECIMALS) == set(range(1, 11))


# -- figures ---------------------------------------------------------------------------
def _dark(img):
    return img[..., :3].mean(axis=-1) < 0.5


@pytest.mark.parametrize("name,n,ncols", [("fig4_chladni.png", 32, 8), ("fig5_inplane.png", 10, 5)])
def test_panel_figures_not_blank(run, name, n, ncols):
    img = mpimg.imread(str(run["out"] / name))
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400
    assert 0.005 < _dark(img).mean() < 0.35
    H, W = img.shape[:2]
    for k, (x0, y0, x1, y1) in enumerate(panel_boxes(n, ncols)):
        p = img[int((1 - y1) * H) + 4:int((1 - y0) * H) - 4, int(x0 * W) + 4:int(x1 * W) - 4]
        assert p[..., :3].var() > 1e-4, f"{name}: panel {k} is blank"
        assert 0.002 < _dark(p).mean() < 0.5, (name, k)


@pytest.mark.parametrize("bc", ["FFFF", "SSSS", "CCCC"])
def test_convergence_figure_not_blank(run, bc):
    """One figure per boundary condition, its ten modes in two rows (readable at page width:
    not wider than about 2.5 times its height)."""
    img = mpimg.imread(str(run["out"] / f"convergence_{bc}.png"))
    assert img.shape[1] > 1000 and img.shape[1] < 2.5 * img.shape[0]
    assert 0.005 < _dark(img).mean() < 0.3
    # coloured lines: the elements' colours are present
    rgb = img[..., :3]
    colourful = (rgb.max(axis=-1) - rgb.min(axis=-1)) > 0.3
    assert colourful.mean() > 1e-3
    meta = json.loads((run["out"] / "figures.json").read_text())
    assert set(meta["convergence_labels"]) == {"dkt-spacar", "ancf-tp", "ancf-fp", "dkt-batoz", "ancf-fp-nl", "ancf-tp48"}
    assert set(meta["convergence"]) == {"FFFF", "SSSS", "CCCC"}
    assert meta["convergence_meshes"] == [2, 4, 8]
    np.testing.assert_allclose(meta["fig4_iguchi"], [1.981676, 11.859358, 16.290101, 29.784842], atol=5e-7)


# -- terminal --------------------------------------------------------------------------
def test_progress_prints_throttled_lines_without_a_tty(run):
    """flexplate.progress off a terminal: plain lines, the first and the last step, at most one
    every 5 s between (the quick run is shorter than that)."""
    lines = run["stderr"].splitlines()
    from flexplate.paper.convergence import CONVERGENCE_ELEMENTS

    total = n_steps(TABLES, True) + 3 + 3 * len(CONVERGENCE_ELEMENTS)
    counts = [int(ln.split()[0].split("/")[0]) for ln in lines]
    assert counts[0] == 1 and counts[-1] == total and counts == sorted(counts)
    assert all(ln.split()[0].endswith(f"/{total}") for ln in lines) and "eta" in lines[0]
    assert "\r" not in run["stderr"]


def test_progress_bar_on_a_tty():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    s = Tty()
    p = Progress(3, stream=s)
    for k in range(3):
        p.step(f"step {k}")
    text = s.getvalue()
    assert "\r" in text and text.endswith("\n") and text.count("\n") == 1 and "3/3" in text
    q = Progress(3, quiet=True, stream=s)
    q.step("x")
    assert s.getvalue() == text


def test_closing_summary(run):
    out = run["stdout"]
    assert out.startswith("flexplate reproduce --quick:") and "s wall" in out and "s CPU" in out
    for t in TABLES:
        assert re.search(rf"Table {t:>2}: \d+ of \d+ printed entries agree", out)
    assert "Iguchi" in out and "all agree to the printed digits" in out
    assert ("Figures: fig4_chladni.png, fig5_inplane.png, convergence_FFFF.png, convergence_SSSS.png, "
            "convergence_CCCC.png") in out


def test_the_report_opens_with_its_verdict(run):
    """report.md and report.html start with one verdict row per family of columns (SPACAR,
    ANCFtp, ANCFfp, its HOTINT emulation, Analytic): reproduced + explained + open = the printed
    entries, and the totals are the per-table summaries' (agree or truncated; all printed)."""
    from flexplate.paper import load_tables
    from flexplate.paper.agreement import FAMILIES, classify, verdict

    md = (run["out"] / "report.md").read_text().splitlines()
    assert md[2] == "## Verdict" and md[4].startswith("| column | reproduced | explained | open |")
    paper, ours = load_tables(), run["tables"]["tables"]
    v = verdict(TABLES, ours, paper, run["extras"])
    assert list(v) == list(FAMILIES)
    for fam, c in v.items():
        if "HOTINT" not in fam:
            assert c["reproduced"] + c["explained"] + c["open"] == c["total"], fam
    entries = [e for t in TABLES for e in classify(t, ours[str(t)], paper[str(t)]) if e.status != "blank"]
    model = [c for fam, c in v.items() if "HOTINT" not in fam]
    assert sum(c["total"] for c in model) == len(entries)
    assert sum(c["reproduced"] for c in model) == sum(e.status in ("ok", "truncated") for e in entries)
    assert v["SPACAR"]["total"] > 0 and v["SPACAR"]["reproduced"] == v["SPACAR"]["total"]  # Tables 1, 2, 9
    html = (run["out"] / "report.html").read_text()
    assert html.index("id='verdict'") < html.index("id='table-1'") and "overflow-x:auto" in html
    row = f"| all columns | {sum(c['reproduced'] for c in model)} |"
    assert any(line.startswith(row) for line in md[:16])


def test_the_reports_links_open_rendered_docs_at_their_sections(run):
    """report.html links each reason to docs/reproduction.html#anchor: the copy beside the report
    is rendered HTML (markdown-it-py) and holds every anchor the reasons name; links between the
    pages point to their HTML too."""
    import re

    from flexplate.paper.agreement import REASONS

    html = (run["out"] / "report.html").read_text()
    links = set(re.findall(r"href='(docs/reproduction\.html#[^']+)'", html))
    assert links
    page = (run["out"] / "docs" / "reproduction.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and "<h1>" in page
    for link in links:
        assert f'id="{link.split("#")[1]}"' in page, link
    for _, anchor in REASONS.values():
        assert f'id="{anchor}"' in page or anchor == "deviations" and 'id="deviations"' in page, anchor
    assert not re.search(r'href="[^":#]+\.md', page)  # other pages by their HTML


def test_the_copied_docs_are_readable_by_everyone(run):
    """The docs folder beside the report (and its files) with the usual permissions, not a
    private temporary folder's 0700."""
    import stat

    for p in [run["out"] / "docs", run["out"] / "docs" / "img", *sorted((run["out"] / "docs").glob("*"))[:3]]:
        mode = stat.S_IMODE(p.stat().st_mode)
        assert mode & 0o044 == 0o044, (p, oct(mode))  # group and others may read
        if p.is_dir():
            assert mode & 0o011 == 0o011, (p, oct(mode))
