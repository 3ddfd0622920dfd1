"""The reproduction report: tables.json, extras.json, report.md, report.html and the figures.

Every printed entry is shown beside ours with the deviation; an entry that
deviates by more than half a unit of its last printed digit is highlighted and
carries a reason with a link to the section of docs/reproduction.md that
documents it (:data:`REASONS`, :func:`deviation_reason`).
"""

from __future__ import annotations

import base64
import html
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..io import write_json, write_text
from ..solvers.threads import limit_blas_threads
from . import load_tables
from .reproduce import (
    ALL_TABLES,
    EXTRA_COLUMNS,
    TABLE_SETUP,
    Progress,
    available,
    cantilever_extra_meta,
    compute_reproduction,
    n_steps,
)

#: decimals the paper prints in each table
PRINTED_DECIMALS = {1: 6, 2: 6, 3: 4, 4: 4, 5: 4, 6: 6, 7: 6, 8: 6, 9: 4, 10: 6}
#: the page that documents every deviation, relative to the repository root
REPRODUCTION_DOC = "docs/reproduction.md"

#: reason key -> (short reason, anchor in docs/reproduction.md)
REASONS = {
    "truncated": ("agrees if the paper truncated instead of rounding (the tests check floor())", "truncation"),
    "ancftp-t4": ("ANCFtp 2x2 modes 6, 9, 10: < 1 unit of the last digit off, independent of the quadrature; "
                  "no rounding convention fits all three", "ancftp-table-4"),
    "ancf-t10": ("print noise of the original in-plane ANCF runs: it splits symmetric pairs and lies below "
                 "the Ritz upper bound; for ANCFfp HOTINT's finite-difference tangent with 5x5 points and "
                 "numdiffepsi 2e-9 gives all 10 (column ANCFfp_hotint, suggestive only)", "ancf-table-10"),
    "ancffp-cantilever": ("ANCFfp cantilever: Poisson locking reproduced; the print's clamp leaves the director "
                          "free, its mean includes the edge midpoints, Table 2's w is normalized with the Mindlin "
                          "shear deflection (kappa 5/6), and HOTINT's static solve carries 0.3 of its "
                          "finite-difference Jacobian's round-off: column ANCFfp_hotint_static agrees with 39 of "
                          "40 (the 40th 0.12 units of the last digit past a rounding boundary)", "ancffp-cantilever"),
    "ancffp-t5": ("ANCFfp (mass 3x3 Gauss in-plane, as the paper): the print carries the round-off of HOTINT's "
                  "finite-difference tangent; the emulated column ANCFfp_hotint agrees with 49 of 50 (4x4 mode 2 "
                  "0.004 units short of the rounding boundary); 1x1 modes 6-10 are in-plane modes", "ancffp-table-5"),
    "ancffp-t6": ("ANCFfp 16x16 FFFF: 1-2e-6 off, the round-off of HOTINT's finite-difference tangent (column "
                  "ANCFfp_hotint: 9 of 10, mode 1 on the rounding boundary)", "hotint-fd"),
    "ancffp-edges": ("ANCFfp SSSS (the print fixes the tangential director too) and CCCC: the print carries the "
                     "round-off of HOTINT's finite-difference tangent, which acts as a stiffer in-plane normal "
                     "block of D; the emulated column ANCFfp_hotint agrees with all 20", "ancffp-tables-7-8"),
    "ritz-cccc": ("CCCC modes 9/10: the printed value lies below the Ritz upper bound of the trial space "
                  "that reproduces modes 1-8 (round-off in the original)", "ritz-cccc-9-10"),
    "undocumented": ("not documented: a regression, investigate", "deviations"),
}


def docs_folder() -> Path | None:
    """The project's docs: ``docs/`` of a source checkout, else the copy installed with the
    package (``<prefix>/share/flexplate/docs``, pyproject's data-files), else None."""
    for root in Path(__file__).resolve().parents:
        if (root / REPRODUCTION_DOC).is_file():
            return root / "docs"
    import sysconfig

    installed = Path(sysconfig.get_path("data"), "share", "flexplate", "docs")
    return installed if (installed / "reproduction.md").is_file() else None


def doc_files() -> list[str]:
    """The docs the report links to, as paths relative to the output folder (``docs/...``)."""
    src = docs_folder()
    if src is None:
        return []
    return ([f"docs/{f.name}" for f in sorted(src.glob("*.md"))]
            + [f"docs/img/{f.name}" for f in sorted((src / "img").glob("*.png"))])


def copy_docs(folder) -> list[str]:
    """Copy the docs (Markdown and images) to ``docs/`` of the output folder ``folder`` (an
    ``flexplate.outdir.OutputFolder``) so that the report's links resolve wherever the report
    is read: each file written atomically, over a copy flexplate wrote before and never over
    a file of the user's (``OutputFolder.claim``, checked before the run computes); the
    user's other files in ``docs/`` stay. Returns the files written."""
    from ..io import write_text

    src = docs_folder()
    if src is None:
        return []
    names = doc_files()
    for name in names:
        write_text(folder.path / name, (src / name.removeprefix("docs/")).read_bytes())
    folder.record(names)
    folder.remove_stale("docs/*.md", names)
    folder.remove_stale("docs/img/*.png", names)
    return names


def doc_link(anchor: str, out_dir=None) -> str:
    """Link to a section of docs/reproduction.md, relative to the report (``copy_docs`` puts
    the docs beside it)."""
    return f"{REPRODUCTION_DOC}#{anchor}"


def agrees(ours, printed, decimals: int) -> bool | None:
    """Within half a unit of the last printed digit (None when either is missing)."""
    if ours is None or printed is None:
        return None
    return abs(ours - printed) <= 0.5 * 10.0**-decimals * (1 + 1e-9)


def agrees_truncated(ours, printed, decimals: int) -> bool:
    """The printed value is ours truncated (not rounded) to ``decimals``."""
    if ours is None or printed is None:
        return False
    s = 10.0**decimals
    return abs(math.floor(ours * s + 1e-9) / s - printed) <= 1e-12 * max(1.0, abs(printed))


def column_labels(t: int, spec: dict) -> list[str]:
    """Labels of a table's columns: element (Tables 6-8, 10), mesh (3-5, 9), or the name (Analytic)."""
    if t in (1, 2):
        return list(next(iter(spec["data"]["w"].values())))
    return [c.get("element") or c.get("mesh") or c.get("name") for c in spec["columns"]]


def table_rows(t: int, ours: dict, paper: dict):
    """Rows of (row label, column label, ours, printed) for one table."""
    if t in (1, 2):
        for q in ("w", "phi"):
            for mesh, cols in paper["data"][q].items():
                for col, printed in cols.items():
                    yield f"{q} {mesh}", col, ours["data"][q][mesh][col], printed
    else:
        labels = column_labels(t, paper)
        for m in range(1, 11):
            for ci, label in enumerate(labels):
                yield f"mode {m}", label, ours["modes"][str(m)][ci], paper["modes"][str(m)][ci]


def deviation_reason(t: int, col: str, row: str) -> str:
    """Key of :data:`REASONS` for an entry that does not agree to the printed digits."""
    mode = int(row.split()[1]) if row.startswith("mode") else None
    if (t, col, mode) in {(3, "4x4", 3), (3, "4x4", 10), (9, "2x2", 5), (4, "16x16", 3)}:
        return "truncated"
    if t in (1, 2) and col.startswith("ANCFfp"):
        return "ancffp-cantilever"
    if t == 4 and col == "2x2" and mode in (6, 9, 10):
        return "ancftp-t4"
    if t == 5 and col != "Analytic":
        return "ancffp-t5"
    if t == 6 and col == "ANCFfp":
        return "ancffp-t6"
    if t in (7, 8) and col == "ANCFfp":
        return "ancffp-edges"
    if t == 8 and col == "Analytic" and mode in (9, 10):
        return "ritz-cccc"
    if t == 10 and col in ("ANCFtp", "ANCFfp"):
        return "ancf-t10"
    return "undocumented"


@dataclass
class Entry:
    row: str
    col: str
    ours: float | None
    printed: float | None
    status: str  # "ok", "truncated", "deviation", "missing" (not computed), "blank" (not printed)
    reason: str | None = None

    @property
    def dev(self):
        return None if (self.ours is None or self.printed is None) else self.ours - self.printed


def classify(t: int, ours: dict, paper: dict) -> list[Entry]:
    d = PRINTED_DECIMALS[t]
    out = []
    for r, c, o, p in table_rows(t, ours, paper):
        if p is None:
            out.append(Entry(r, c, o, p, "blank"))
        elif o is None:
            out.append(Entry(r, c, o, p, "missing"))
        elif agrees(o, p, d):
            out.append(Entry(r, c, o, p, "ok"))
        else:
            key = deviation_reason(t, c, r)
            status = "truncated" if (key == "truncated" and agrees_truncated(o, p, d)) else "deviation"
            if status == "deviation" and key == "truncated":
                key = "undocumented"
            out.append(Entry(r, c, o, p, status, key))
    return out


def summarize(t: int, ours: dict, paper: dict):
    """(entries that agree to the printed digits, printed entries compared, printed entries not computed)."""
    ent = classify(t, ours, paper)
    n_ok = sum(e.status == "ok" for e in ent)
    n_cmp = sum(e.status in ("ok", "truncated", "deviation") for e in ent)
    n_missing = sum(e.status == "missing" for e in ent)
    return n_ok, n_cmp, n_missing


def summary_line(t: int, ours: dict, paper: dict) -> str:
    """One line: how many printed entries agree to the printed digits, and what the rest are."""
    ent = classify(t, ours, paper)
    ok, n, miss = summarize(t, ours, paper)
    tr = sum(e.status == "truncated" for e in ent)
    dev = [e for e in ent if e.status == "deviation"]
    undoc = sum(e.reason == "undocumented" for e in dev)
    parts = [f"{ok} of {n} printed entries agree to the printed digits"]
    if tr:
        parts.append(f"{tr} more if the paper truncated")
    if dev:
        parts.append(f"{len(dev)} documented deviation{'s' * (len(dev) != 1)}" if not undoc else
                     f"{len(dev) - undoc} documented and {undoc} UNDOCUMENTED deviations")
    if miss:
        parts.append(f"{miss} not computed")
    return "; ".join(parts) + "."


def extra_agreement(t: int, xcols: list[dict], ours: dict, paper: dict) -> str:
    """One line for the extra columns compared with a printed column: how many entries agree.

    Per-mesh columns (Table 5's 'NAME NxN') are counted together under NAME. Empty when no
    extra column of the table is compared with the print.
    """
    labels = set(column_labels(t, paper))
    counts: dict = {}
    for xc in xcols:
        if xc.get("compare") not in labels:
            continue
        ok_n = counts.setdefault(xc["name"].split(" ")[0], [0, 0])
        for r, c, _o, pv in table_rows(t, ours, paper):
            v = xc["values"].get(r)
            if c != xc["compare"] or pv is None or v is None:
                continue
            ok_n[0] += bool(agrees(v, pv, PRINTED_DECIMALS[t]))
            ok_n[1] += 1
    if not counts:
        return ""
    return ("Extra columns against the print (same rule): "
            + "; ".join(f"{name} {ok} of {n}" for name, (ok, n) in counts.items()) + ".")


def _fmt(v, d):
    return "–" if v is None else f"{v:.{d}f}"


def _dev(v):
    return "" if v is None else f"{v:+.1e}"


# ---------------------------------------------------------------------------
# extra columns
# ---------------------------------------------------------------------------
def extra_columns(t: int, extras: dict | None) -> list[dict]:
    """The extra columns of one table: name, beside (paper column label), values by row, compare-to label."""
    if not extras or str(t) not in extras.get("tables", {}):
        return []
    ex = extras["tables"][str(t)]
    cols = []
    if t in (1, 2):
        names = []
        for q in ("w", "phi"):
            for _mesh, cells in ex["data"][q].items():
                names += [k for k in cells if k not in names]
        for name in names:
            meta = cantilever_extra_meta(name)  # a per-nu column sits beside its nu's paper column
            vals = {f"{q} {mesh}": cells.get(name) for q in ("w", "phi") for mesh, cells in ex["data"][q].items()}
            cols.append({"name": name, "beside": meta.get("beside"), "values": vals, "compare": meta.get("compare")})
    else:
        for ci, c in enumerate(ex["columns"]):
            name = c["name"]
            # a column may say itself where it sits (Table 5's per-mesh ANCFfp_exact_mass columns)
            meta = {**EXTRA_COLUMNS.get(name.split(" ")[0], {}), **{k: c[k] for k in ("beside", "compare") if k in c}}
            vals = {f"mode {m}": ex["modes"][str(m)][ci] for m in range(1, 11)}
            cols.append({"name": name, "beside": meta.get("beside"), "values": vals, "compare": meta.get("compare")})
    return cols


def _reference_value(t, ref: str, row: str, ours: dict, paper: dict, extras_cols):
    """The value an extra column is compared with: 'exact' (1), a printed column, or another extra column."""
    if ref == "exact":
        return 1.0
    for c in extras_cols:
        if c["name"] == ref:
            return c["values"].get(row)
    for r, c, _o, p in table_rows(t, ours, paper):
        if r == row and c == ref:
            return p
    return None


def _layout(t: int, paper: dict, extras_cols):
    """Column order: each paper column followed by the extra columns that sit beside it."""
    order = []
    for c in column_labels(t, paper):
        order.append(("paper", c))
        order += [("extra", e["name"]) for e in extras_cols if e["beside"] == c]
    placed = {n for k, n in order if k == "extra"}
    order += [("extra", e["name"]) for e in extras_cols if e["name"] not in placed]
    return order


def _dofs_row(t: int, ours: dict, paper: dict, extras: dict | None):
    if t in (1, 2):
        return None
    labels = column_labels(t, paper)
    cells = {}
    for lab, oc, pc in zip(labels, ours["columns"], paper["columns"]):
        if "dofs" in pc:
            cells[lab] = (oc.get("dofs"), pc["dofs"])
    if extras and str(t) in extras.get("tables", {}):
        for c in extras["tables"][str(t)]["columns"]:
            if c.get("dofs") is not None:
                cells[c["name"]] = (c["dofs"], None)
    return cells


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------
FIGURES = (
    ("fig4", "fig4_chladni.png", "Fig. 4: Chladni figures (nodal lines) of the first 32 elastic transverse modes of "
     "the free square plate, SPACAR DKT, 20x20 nested-diamond mesh, labelled with Ω."),
    ("fig5", "fig5_inplane.png", "Fig. 5: the first 10 in-plane modes of the free square plate, SPACAR DKT, 16x16 "
     "nested-diamond mesh, as deformed meshes, labelled with Ω = ω/ω_n."),
    ("convergence", "convergence.png", "Convergence: relative error of Ω of each transverse mode against the "
     "degrees of freedom (as the tables count them), log-log, one line per element, FFFF / SSSS / CCCC; "
     "reference: Rayleigh-Ritz degree 17. Solid: the paper's elements; dashed: the project's improved variants."),
)


def figure_checks(meta: dict | None) -> list[str]:
    """Sentences checking the figures against the paper (Sec. 4's Iguchi values, Table 9's 16x16 column)."""
    if not meta:
        return []
    from .figures import PAPER_IGUCHI_20x20

    out = []
    fam = meta.get("fig4_iguchi", [])
    ok = len(fam) == len(PAPER_IGUCHI_20x20) and all(abs(a - b) <= 0.5e-5 * (1 + 1e-9)
                                                     for a, b in zip(fam, PAPER_IGUCHI_20x20))
    out.append("Fig. 4, modes symmetric about the mid-lines and antisymmetric about the diagonals (Iguchi's "
               f"family): ours {', '.join(f'{v:.6f}' for v in fam)}; Sec. 4 quotes "
               f"{', '.join(f'{v:.5f}' for v in PAPER_IGUCHI_20x20)}: "
               + ("all agree to the printed digits." if ok else "NOT all agree."))
    om5 = meta.get("fig5_Omega", [])
    t9 = [load_tables()["9"]["modes"][str(m)][4] for m in range(1, 11)]
    ok5 = len(om5) == 10 and all(agrees(a, b, 4) or agrees_truncated(a, b, 4) for a, b in zip(om5, t9))
    out.append(f"Fig. 5 labels: {', '.join(f'{v:.4f}' for v in om5)}: "
               + ("Table 9's 16x16 column." if ok5 else "differ from Table 9's 16x16 column."))
    labels = meta.get("convergence_labels")
    if labels:
        out.append(f"Convergence: meshes {', '.join(f'{n}x{n}' for n in meta.get('convergence_meshes', []))}; "
                   f"elements {', '.join(labels.values())}.")
    return out


# ---------------------------------------------------------------------------
# Markdown
# ---------------------------------------------------------------------------
def _intro(quick: bool) -> list[str]:
    return [
        "Each printed entry: ours / printed / deviation (ours − printed). An entry agrees when the deviation is "
        "at most half a unit of the last printed digit; **bold** entries do not, and carry a reason [letter] "
        "below the table with a link to the section of docs/reproduction.md that documents it. "
        "*Italic* columns are the project's extra columns (not in the paper; not counted in the summaries): "
        + "; ".join(f"*{k}*: {v['description']}" for k, v in EXTRA_COLUMNS.items()) + ". "
        "– : not printed or not computed.",
        "",
    ] + (["**Quick run** (`--quick`): the 16x16 runs of ancf-fp and ancf-fp-nl are skipped and the convergence "
          "study stops at 8x8.", ""] if quick else [])


def _which(entries, key) -> str:
    """The entries of one reason, grouped by column: 'ANCFfp: modes 1, 2, 3; Analytic: mode 9'."""
    by: dict = {}
    for e in entries:
        if e.reason == key:
            by.setdefault(e.col, []).append(e.row)
    parts = []
    for col, rows in by.items():
        if all(r.startswith("mode ") for r in rows):
            nums = ", ".join(r.split()[1] for r in rows)
            parts.append(f"{col}: mode{'s' * (len(rows) > 1)} {nums}")
        else:
            parts.append(f"{col}: {', '.join(rows)}")
    return "; ".join(parts)


def _reason_letters(entries):
    keys = []
    for e in entries:
        if e.reason and e.reason not in keys:
            keys.append(e.reason)
    return {k: chr(ord("a") + i) for i, k in enumerate(keys)}


def render_markdown(ours: dict, paper: dict, tables, extras: dict | None = None, figures: dict | None = None,
                    out_dir=None, quick: bool = False) -> str:
    lines = ["# flexplate: reproduction of DETC2007-34754", ""]
    lines += _intro(quick)
    lines.append("| Table | agreement |")
    lines.append("|---|---|")
    for t in tables:
        lines.append(f"| [{t}](#table-{t}) | {summary_line(t, ours[str(t)], paper[str(t)])} |")
    lines.append("")
    for t in tables:
        d = PRINTED_DECIMALS[t]
        o, p = ours[str(t)], paper[str(t)]
        ent = classify(t, o, p)
        letters = _reason_letters(ent)
        xcols = extra_columns(t, extras)
        lines.append(f'<a id="table-{t}"></a>')
        lines.append("")
        lines.append(f"## Table {t}: {p['title']}")
        lines.append("")
        lines.append(f"Setup: {TABLE_SETUP[t]}.")
        lines.append("")
        lines.append(summary_line(t, o, p))
        lines.append("")
        xline = extra_agreement(t, xcols, o, p)
        if xline:
            lines.append(xline)
            lines.append("")
        layout = _layout(t, p, xcols)
        cells: dict = {}
        rows: list = []
        for e in ent:
            if e.row not in rows:
                rows.append(e.row)
            if e.status == "blank" and e.ours is None:
                cell = "–"
            else:
                cell = f"{_fmt(e.ours, d + 2)} / {_fmt(e.printed, d)} / {_dev(e.dev)}"
            if e.status == "truncated":
                cell = f"{cell} [{letters[e.reason]}]"
            elif e.status == "deviation":
                cell = f"**{cell}** [{letters[e.reason]}]"
            cells[(e.row, ("paper", e.col))] = cell
        for xc in xcols:
            for r in rows:
                v = xc["values"].get(r)
                ref = _reference_value(t, xc["compare"], r, o, p, xcols)
                dv = "" if (v is None or ref is None) else f" / {_dev(v - ref)}"
                cells[(r, ("extra", xc["name"]))] = f"*{_fmt(v, d + 2)}{dv}*"
        head = [c if k == "paper" else f"*{c}*" for k, c in layout]
        lines.append("| | " + " | ".join(head) + " |")
        lines.append("|---|" + "---|" * len(layout))
        dofs = _dofs_row(t, o, p, extras)
        if dofs:
            dc = []
            for _k, c in layout:
                if c in dofs:
                    ov, pv = dofs[c]
                    dc.append(f"{'–' if ov is None else ov}" + ("" if pv is None else f" / {pv}"))
                else:
                    dc.append("")
            lines.append("| dofs | " + " | ".join(dc) + " |")
        for r in rows:
            lines.append(f"| {r} | " + " | ".join(cells.get((r, lc), "") for lc in layout) + " |")
        lines.append("")
        if letters:
            for key, letter in letters.items():
                text, anchor = REASONS[key]
                lines.append(f"- [{letter}] {text} ([{REPRODUCTION_DOC}#{anchor}]({doc_link(anchor, out_dir)})): "
                             + _which(ent, key) + ".")
            lines.append("")
    if figures:
        lines.append('<a id="figures"></a>')
        lines.append("")
        lines.append("## Figures")
        lines.append("")
        for s in figure_checks(figures.get("meta")):
            lines.append(f"- {s}")
        lines.append("")
        for key, name, caption in FIGURES:
            if key in figures.get("paths", {}):
                lines.append(f"![{caption.split(':')[0]}]({name})")
                lines.append("")
                lines.append(caption)
                lines.append("")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------
# HTML (self-contained: figures as data URIs)
# ---------------------------------------------------------------------------
_CSS = """body{font-family:sans-serif;max-width:1500px;margin:auto;padding:0 1em}
table{border-collapse:collapse;font-size:12px;margin-bottom:.5em}
td,th{border:1px solid #ccc;padding:2px 5px;text-align:right;white-space:nowrap}
th{background:#f4f4f4}td.bad{background:#fcc;font-weight:bold}td.trunc{background:#ffe9b3}
td.ok{background:#efe}td.extra,th.extra{background:#eef2fb;font-style:italic}td.dev{color:#555}
img{max-width:100%;border:1px solid #ddd}p.sum{font-weight:bold}li{margin:.2em 0}"""


def render_html(ours: dict, paper: dict, tables, extras: dict | None = None, figures: dict | None = None,
                out_dir=None, quick: bool = False) -> str:
    esc = html.escape
    out = ["<!doctype html><html><head><meta charset='utf-8'><title>flexplate reproduction</title>",
           f"<style>{_CSS}</style></head><body><h1>flexplate: reproduction of DETC2007-34754</h1>",
           "<p>For each printed entry: ours, printed, deviation (ours − printed). Green: agrees within half a unit "
           "of the last printed digit; <span style='background:#fcc'>red</span>: deviates (reason below the table, "
           "linked to docs/reproduction.md); <span style='background:#ffe9b3'>amber</span>: agrees only if the "
           "paper truncated. <i>Blue italic</i> columns are the project's extra columns (not counted):</p><ul>"]
    out += [f"<li><i>{esc(k)}</i>: {esc(v['description'])}</li>" for k, v in EXTRA_COLUMNS.items()]
    out.append("</ul>")
    if quick:
        out.append("<p><b>Quick run</b> (--quick): the 16x16 runs of ancf-fp and ancf-fp-nl are skipped and the "
                   "convergence study stops at 8x8.</p>")
    out.append("<table><tr><th>Table</th><th>agreement</th></tr>")
    for t in tables:
        out.append(f"<tr><td><a href='#table-{t}'>{t}</a></td><td style='text-align:left'>"
                   f"{esc(summary_line(t, ours[str(t)], paper[str(t)]))}</td></tr>")
    out.append("</table>")
    for t in tables:
        d = PRINTED_DECIMALS[t]
        o, p = ours[str(t)], paper[str(t)]
        ent = classify(t, o, p)
        letters = _reason_letters(ent)
        xcols = extra_columns(t, extras)
        layout = _layout(t, p, xcols)
        out.append(f"<h2 id='table-{t}'>Table {t}: {esc(p['title'])}</h2>")
        out.append(f"<p>Setup: {esc(TABLE_SETUP[t])}.</p>")
        out.append(f"<p class='sum'>{esc(summary_line(t, o, p))}</p>")
        xline = extra_agreement(t, xcols, o, p)
        if xline:
            out.append(f"<p>{esc(xline)}</p>")
        head1 = ["<tr><th rowspan=2></th>"]
        head2 = ["<tr>"]
        for k, c in layout:
            if k == "paper":
                head1.append(f"<th colspan=3>{esc(c)}</th>")
                head2.append("<th>ours</th><th>paper</th><th>Δ</th>")
            else:
                head1.append(f"<th colspan=2 class='extra'>{esc(c)}</th>")
                xc = next(x for x in xcols if x["name"] == c)
                head2.append(f"<th class='extra'>value</th><th class='extra'>Δ vs {esc(str(xc['compare']))}</th>")
        out.append("<table>" + "".join(head1) + "</tr>" + "".join(head2) + "</tr>")
        dofs = _dofs_row(t, o, p, extras)
        if dofs:
            row = ["<tr><th>dofs</th>"]
            for k, c in layout:
                ov, pv = dofs.get(c, (None, None))
                if k == "paper":
                    row.append(f"<td>{'' if ov is None else ov}</td><td>{'' if pv is None else pv}</td><td></td>")
                else:
                    row.append(f"<td class='extra'>{'' if ov is None else ov}</td><td class='extra'></td>")
            out.append("".join(row) + "</tr>")
        by = {(e.row, e.col): e for e in ent}
        rows = []
        for e in ent:
            if e.row not in rows:
                rows.append(e.row)
        for r in rows:
            row = [f"<tr><th>{esc(r)}</th>"]
            for k, c in layout:
                if k == "paper":
                    e = by[(r, c)]
                    cls = {"ok": "ok", "truncated": "trunc", "deviation": "bad"}.get(e.status, "")
                    mark = ""
                    if e.reason:
                        mark = f" <a href='#reasons-{t}'>[{letters[e.reason]}]</a>"
                    row.append(f"<td class='{cls}'>{_fmt(e.ours, d + 2)}</td><td class='{cls}'>{_fmt(e.printed, d)}</td>"
                               f"<td class='{cls} dev'>{_dev(e.dev)}{mark}</td>")
                else:
                    xc = next(x for x in xcols if x["name"] == c)
                    v = xc["values"].get(r)
                    ref = _reference_value(t, xc["compare"], r, o, p, xcols)
                    dv = "" if (v is None or ref is None) else _dev(v - ref)
                    row.append(f"<td class='extra'>{_fmt(v, d + 2)}</td><td class='extra dev'>{dv}</td>")
            out.append("".join(row) + "</tr>")
        out.append("</table>")
        if letters:
            out.append(f"<ul id='reasons-{t}'>")
            for key, letter in letters.items():
                text, anchor = REASONS[key]
                which = _which(ent, key)
                out.append(f"<li>[{letter}] {esc(text)} (<a href='{esc(doc_link(anchor, out_dir))}'>"
                           f"{REPRODUCTION_DOC}#{anchor}</a>): {esc(which)}.</li>")
            out.append("</ul>")
    if figures:
        out.append("<h2 id='figures'>Figures</h2><ul>")
        out += [f"<li>{esc(s)}</li>" for s in figure_checks(figures.get("meta"))]
        out.append("</ul>")
        for key, _name, caption in FIGURES:
            path = figures.get("paths", {}).get(key)
            if path is None:
                continue
            data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
            out.append(f"<figure><img alt='{esc(caption.split(':')[0])}' src='data:image/png;base64,{data}'>"
                       f"<figcaption>{esc(caption)}</figcaption></figure>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------
# the command
# ---------------------------------------------------------------------------
def _figure_steps() -> int:
    from .figures import CONVERGENCE_ELEMENTS

    return 3 + 3 * sum(available(e) for e in CONVERGENCE_ELEMENTS)


def run_reproduce(out_dir="flexplate-report", tables=None, quick=False, quiet=False, figures=True,
                  blas_threads: int | None = 1) -> int:
    """Compute the tables and the figures, write the report files, print a summary.

    Writes ``tables.json`` (the paper's schema), ``extras.json`` (the extra
    columns), ``report.md`` (figures linked), ``report.html`` (self-contained),
    and, with ``figures``, ``fig4_chladni.png``, ``fig5_inplane.png``,
    ``convergence.png``, ``figures.json``. ``blas_threads`` limits the BLAS
    threads during the run (``solvers.threads.limit_blas_threads``; ``None``: unchanged).
    """
    with limit_blas_threads(blas_threads):
        return _run_reproduce(out_dir, tables, quick, quiet, figures)


REPORT_FILES = ("tables.json", "extras.json", "report.md", "report.html")
FIGURE_FILES = ("fig4_chladni.png", "fig5_inplane.png", "convergence.png", "figures.json")


def _run_reproduce(out_dir, tables, quick, quiet, figures) -> int:
    from ..outdir import OutputFolder

    if str(out_dir) == "":
        raise InputError("--out '' is not allowed; allowed: a folder (created if missing)")
    with OutputFolder(out_dir) as folder:
        try:
            from .figures import write_figures  # noqa: F401
        except ImportError:  # matplotlib missing
            figures = False
        # every file this run writes, claimed before it computes: a user's file of the same
        # name stops it here, untouched
        folder.claim(REPORT_FILES + (FIGURE_FILES if figures else ()) + tuple(doc_files()))
        return _reproduce_into(folder, tables, quick, quiet, figures)


def _reproduce_into(folder, tables, quick, quiet, figures) -> int:
    tables = tuple(tables or ALL_TABLES)
    t0, c0 = time.perf_counter(), time.process_time()
    paper = load_tables()
    out = folder.path
    if figures:
        from .figures import write_figures
    total = n_steps(tables, quick) + (_figure_steps() if figures else 0)
    prog = Progress(total, quiet)
    ours, extras = compute_reproduction(tables, quick=quick, progress=prog)
    fig = None
    if figures:
        paths = write_figures(out, quick=quick, progress=prog.step)
        fig = {"paths": paths, "meta": json.loads(Path(paths["json"]).read_text())}
    if not quiet and prog.tty and prog.done < prog.total:
        sys.stderr.write("\n")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    extras["seconds"] = {"wall": round(wall, 2), "cpu": round(cpu, 2)}
    write_json(out / "tables.json", {"source": "flexplate reproduction of DETC2007-34754", "tables": ours,
                                     "notes": {"schema": "the schema of the paper's tables.json; columns' dofs "
                                               "are our models' counts; null: not printed or not computed",
                                               "quick": bool(quick)}})
    write_json(out / "extras.json", extras)
    copy_docs(folder)
    write_text(out / "report.md", render_markdown(ours, paper, tables, extras, fig, out, quick))
    write_text(out / "report.html", render_html(ours, paper, tables, extras, fig, out, quick))
    folder.record(REPORT_FILES + (FIGURE_FILES if fig else ()))
    print(f"flexplate reproduce{' --quick' if quick else ''}: {wall:.1f} s wall, {cpu:.1f} s CPU, written to {out}/")
    for t in tables:
        print(f"  Table {t:>2}: {summary_line(t, ours[str(t)], paper[str(t)])}")
    if fig:
        for s in figure_checks(fig["meta"]):
            print(f"  {s}")
        print("  Figures: " + ", ".join(Path(p).name for k, p in fig["paths"].items() if k != "json"))
    print(f"  Report: {out / 'report.md'}, {out / 'report.html'} (tables.json, extras.json"
          + (", figures.json" if fig else "") + (", docs/" if (out / "docs").is_dir() else "") + ")")
    return 0
