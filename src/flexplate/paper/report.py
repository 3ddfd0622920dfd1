"""The reproduction report: tables.json, report.md, report.html."""

from __future__ import annotations

import html
import time
from pathlib import Path

from ..io import write_json, write_text
from . import load_tables
from .reproduce import ALL_TABLES, compute_tables

#: decimals the paper prints in each table
PRINTED_DECIMALS = {1: 6, 2: 6, 3: 4, 4: 4, 5: 4, 6: 6, 7: 6, 8: 6, 9: 4, 10: 6}


def agrees(ours, printed, decimals: int) -> bool | None:
    """Within half a unit of the last printed digit (None when either is missing)."""
    if ours is None or printed is None:
        return None
    return abs(ours - printed) <= 0.5 * 10.0**-decimals * (1 + 1e-9)


def table_rows(t: int, ours: dict, paper: dict):
    """Rows of (row label, column label, ours, printed) for one table."""
    if t in (1, 2):
        for q in ("w", "phi"):
            for mesh, cols in paper["data"][q].items():
                for col, printed in cols.items():
                    yield f"{q} {mesh}", col, ours["data"][q][mesh][col], printed
    else:
        for m in range(1, 11):
            for ci, col in enumerate(paper["columns"]):
                label = col.get("element") or col.get("name") or col.get("mesh")
                if "element" in col:
                    label = col["element"]
                elif "mesh" in col:
                    label = col["mesh"]
                yield f"mode {m}", label, ours["modes"][str(m)][ci], paper["modes"][str(m)][ci]


def summarize(t: int, ours: dict, paper: dict):
    d = PRINTED_DECIMALS[t]
    n_ok = n_cmp = n_missing = 0
    for _, _, o, p in table_rows(t, ours, paper):
        a = agrees(o, p, d)
        if a is None:
            n_missing += p is not None
            continue
        n_cmp += 1
        n_ok += a
    return n_ok, n_cmp, n_missing


def _fmt(v, d):
    return "–" if v is None else f"{v:.{d}f}"


def render_markdown(ours: dict, paper: dict, tables) -> str:
    lines = ["# flexplate: reproduction of DETC2007-34754", ""]
    lines.append("Each entry: ours / printed / deviation. **Bold**: deviation beyond half a unit of the last "
                 "printed digit. – : not printed or not computed.")
    lines.append("")
    for t in tables:
        d = PRINTED_DECIMALS[t]
        ok, n, miss = summarize(t, ours[str(t)], paper[str(t)])
        lines.append(f"## Table {t}: {paper[str(t)]['title']}")
        lines.append("")
        lines.append(f"{ok} of {n} entries agree to the printed digits" + (f"; {miss} not computed" if miss else "") + ".")
        lines.append("")
        rows = {}
        cols = []
        for r, c, o, p in table_rows(t, ours[str(t)], paper[str(t)]):
            if c not in cols:
                cols.append(c)
            a = agrees(o, p, d)
            dev = "" if (o is None or p is None) else f"{o - p:+.1e}"
            cell = f"{_fmt(o, d + 2)} / {_fmt(p, d)} / {dev}"
            rows.setdefault(r, {})[c] = f"**{cell}**" if a is False else cell
        lines.append("| | " + " | ".join(cols) + " |")
        lines.append("|---|" + "---|" * len(cols))
        for r, cells in rows.items():
            lines.append(f"| {r} | " + " | ".join(cells.get(c, "") for c in cols) + " |")
        lines.append("")
    return "\n".join(lines) + "\n"


def render_html(ours: dict, paper: dict, tables) -> str:
    out = ["<!doctype html><html><head><meta charset='utf-8'><title>flexplate reproduction</title><style>",
           "body{font-family:sans-serif;max-width:1200px;margin:auto}table{border-collapse:collapse;font-size:12px}",
           "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}.bad{background:#fdd}.ok{background:#efe}",
           "</style></head><body><h1>flexplate: reproduction of DETC2007-34754</h1>",
           "<p>Each cell: ours, printed, deviation. Red: deviation beyond half a unit of the last printed digit.</p>"]
    for t in tables:
        d = PRINTED_DECIMALS[t]
        ok, n, miss = summarize(t, ours[str(t)], paper[str(t)])
        out.append(f"<h2>Table {t}: {html.escape(paper[str(t)]['title'])}</h2>")
        out.append(f"<p>{ok} of {n} entries agree to the printed digits" + (f"; {miss} not computed" if miss else "") + ".</p>")
        rows, cols = {}, []
        for r, c, o, p in table_rows(t, ours[str(t)], paper[str(t)]):
            if c not in cols:
                cols.append(c)
            a = agrees(o, p, d)
            cls = "" if a is None else ("ok" if a else "bad")
            dev = "" if (o is None or p is None) else f"{o - p:+.1e}"
            rows.setdefault(r, {})[c] = f"<td class='{cls}'>{_fmt(o, d + 2)}<br>{_fmt(p, d)}<br>{dev}</td>"
        out.append("<table><tr><th></th>" + "".join(f"<th>{html.escape(c)}</th>" for c in cols) + "</tr>")
        for r, cells in rows.items():
            out.append(f"<tr><th>{r}</th>" + "".join(cells.get(c, "<td></td>") for c in cols) + "</tr>")
        out.append("</table>")
    out.append("</body></html>")
    return "\n".join(out)


def run_reproduce(out_dir="flexplate-report", tables=None, quick=False, quiet=False) -> int:
    """Compute the tables and write the report files; print a summary."""
    tables = tuple(tables or ALL_TABLES)
    t0 = time.perf_counter()
    paper = load_tables()
    ours = compute_tables(tables, quick=quick, quiet=quiet)
    out = Path(out_dir)
    write_json(out / "tables.json", {"source": "flexplate reproduction of DETC2007-34754", "tables": ours})
    write_text(out / "report.md", render_markdown(ours, paper, tables))
    write_text(out / "report.html", render_html(ours, paper, tables))
    print(f"flexplate reproduce: {time.perf_counter() - t0:.1f} s, written to {out}/")
    for t in tables:
        ok, n, miss = summarize(t, ours[str(t)], paper[str(t)])
        print(f"  Table {t:>2}: {ok:>3}/{n:<3} agree to the printed digits" + (f", {miss} not computed" if miss else ""))
    return 0
