"""Shared helpers of the benchmarks (run by hand, never in tests)."""

from __future__ import annotations

import datetime
import json
import os
import platform
import re
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PERF = ROOT / "docs" / "performance.md"
IMG = ROOT / "docs" / "img"
sys.path.insert(0, str(ROOT / "src"))


def peak_rss_mb() -> float:
    """Peak resident set size of this process [MB] (ru_maxrss is in kB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def machine() -> str:
    cpu = ""
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name"):
                cpu = line.split(":", 1)[1].strip()
    except OSError:
        pass
    import numpy
    import scipy

    vers = [f"Python {platform.python_version()}", f"NumPy {numpy.__version__}", f"SciPy {scipy.__version__}"]
    for mod in ("sksparse", "pypardiso", "cholespy", "skfem", "exudyn"):
        try:
            m = __import__(mod)
            vers.append(f"{mod} {getattr(m, '__version__', '?')}")
        except Exception:
            pass
    return (f"- date: {datetime.datetime.now().isoformat(timespec='minutes')}\n"
            f"- `uname -a`: {' '.join(platform.uname())}\n- CPU: {cpu}, {os.cpu_count()} cores, "
            f"{os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES') / 2**30:.0f} GiB\n"
            f"- versions: {', '.join(vers)}\n"
            "- the machine was shared with other engineers running tests: CPU seconds are the robust figures")


def stamp() -> dict:
    """``{"date", "machine"}`` of a measurement: today and the CPU (the machine is shared)."""
    cpu = next((ln.split(":", 1)[1].strip() for ln in machine().splitlines() if ln.startswith("- CPU")), "?")
    return {"date": datetime.date.today().isoformat(), "machine": cpu + " (shared)"}


def parser(doc: str, name: str):
    """The arguments every measuring benchmark takes: ``--json`` (default bench/<name>.json) and
    ``--docs`` (render the stored measurement only); the caller may add its own."""
    import argparse

    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=str(ROOT / "bench" / f"{name}.json"))
    ap.add_argument("--docs", action="store_true", help="render the docs' block from --json, without running")
    return ap


def write_section(name: str, body: str) -> None:
    """Replace (or append) the block between ``<!-- bench:name -->`` markers in docs/performance.md."""
    PERF.parent.mkdir(parents=True, exist_ok=True)
    text = PERF.read_text() if PERF.exists() else "# Performance\n\n"
    start, end = f"<!-- bench:{name} -->", f"<!-- /bench:{name} -->"
    block = f"{start}\n{body.rstrip()}\n{end}"
    if start in text:
        text = re.sub(re.escape(start) + r".*?" + re.escape(end), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    PERF.write_text(text)


def render_block(doc: Path, key: str, body: str) -> None:
    """Replace what stands between ``<!-- key:begin -->`` and ``<!-- key:end -->`` (each on a line of
    its own) in the page ``doc`` with ``body``: the figures a test compares with their script."""
    text = doc.read_text()
    begin, end = f"<!-- {key}:begin -->\n", f"\n<!-- {key}:end -->"
    head, rest = text.split(begin, 1)
    doc.write_text(head + begin + body + end + rest.split(end, 1)[1])


def publish(json_path, data, doc: str, key: str, body, show=None) -> int:
    """The end of a benchmark's ``main``: write a fresh measurement ``data`` (None: render the stored
    one, ``--docs``) to ``json_path``, render the block ``key`` of ``docs/<doc>`` from the stored JSON
    by ``body(data)`` and print ``show(data)`` (default the body). Returns the exit status 0."""
    if data is not None:
        Path(json_path).write_text(json.dumps(data, indent=1) + "\n")
    data = json.loads(Path(json_path).read_text())
    render_block(ROOT / "docs" / doc, key, body(data))
    print((show or body)(data))
    return 0


def run_json(args: list[str], timeout: float = 3600, python: str | None = None) -> dict:
    """Run a benchmark case in a fresh process (its own peak memory); it prints one JSON line last."""
    p = subprocess.run([python or sys.executable, *args], capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        return {"error": (p.stderr or p.stdout).strip().splitlines()[-1:] or ["failed"]}
    return json.loads(p.stdout.strip().splitlines()[-1])


def table(header: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out)
