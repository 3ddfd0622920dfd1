"""Every shipped dynamic example, run to four times its t_end, for rho_inf = 0.5, 0.8 and 1
(generalized-alpha) and by the energy-momentum scheme.

    python bench/long_runs.py [--json bench/long_runs.json] [--factor 4] [--em] [NAME ...]

``--em``: only the energy-momentum column, merged into ``--json``.

Each model file of examples/ with a dynamic block is run as it is but for ``t_end``
(times ``--factor``) and ``rho_inf``; the outcome is recorded: completed or failed (with the
reason), the time reached, the largest energy created by the integration (``created_max``:
max of (E - E0 - W) / scale, which the run's ``energy_tol`` bounds), the step rejections are
inside. docs/dynamics.md#long-runs is rendered from the JSON (tests/test_docs_figures.py).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from flexplate import modelfile  # noqa: E402
from flexplate.errors import FlexplateError  # noqa: E402

RHOS = (0.5, 0.8, 1.0)

#: further runs: (example, t_end (None: factor x its own), rho_inf values, settings of its dynamic
#: block). free_hub to 12 s is the audit's case; its joints make it an index-3 system, on which the
#: undamped trapezoidal rule is unstable (Cardona and Geradin 1989) without the velocity projection
#: (velocity_tol = 1e30 turns it off); the pendulum with the earlier energy_step_tol = 0.1
EXTRA = (("examples/multibody/free_hub.toml", 12.0, (1.0,), {}),
         ("examples/multibody/free_hub.toml", 12.0, (1.0,), {"velocity_tol": 1e30}),
         ("examples/pendulum.toml", None, (1.0,), {"energy_step_tol": 0.1}),
         ("examples/pendulum.toml", None, (1.0,), {"predictor": "velocity"}))


def dynamic_examples() -> list[Path]:
    """The example model files with a dynamic block."""
    files = sorted((ROOT / "examples").glob("*.toml")) + sorted((ROOT / "examples" / "multibody").glob("*.toml"))
    return [f for f in files if 'type = "dynamic"' in f.read_text()]


def variant(text: str, factor: float, rho: float, t_end: float | None = None, settings=None) -> str:
    """The model text with ``t_end`` times ``factor`` (or ``t_end`` itself) and ``rho_inf = rho``
    in its dynamic block."""
    t0 = float(re.search(r"^t_end\s*=\s*([0-9.eE+-]+)", text, re.M).group(1))
    t1 = factor * t0 if t_end is None else t_end
    if rho is None:  # the energy-momentum scheme: no rho_inf
        text = re.sub(r"^rho_inf\s*=.*\n", "", text, count=1, flags=re.M)
        if not re.search(r"^scheme\s*=", text, re.M):
            settings = {**(settings or {}), "scheme": "energy-momentum"}
    text = re.sub(r"^t_end\s*=.*$", f"t_end = {t1!r}" + "".join(f"\n{k} = {v!r}" for k, v in (settings or {}).items()),
                  text, count=1, flags=re.M)
    if rho is None:
        return text
    text = re.sub(r"^scheme\s*=.*\n", "", text, count=1, flags=re.M)  # generalized-alpha
    if re.search(r"^rho_inf\s*=", text, re.M):
        return re.sub(r"^rho_inf\s*=.*$", f"rho_inf = {rho!r}", text, count=1, flags=re.M)
    return text.replace('type = "dynamic"', f'type = "dynamic"\nrho_inf = {rho!r}', 1)


class _Budget(BaseException):
    """The run's CPU budget is spent (``--budget``)."""


def _stopped(out: Path) -> dict:
    """What a run stopped by its budget reached: the time of its last checkpoint."""
    import numpy as np

    ckpt = next(out.glob("*.ckpt"), None)
    t = float(np.load(ckpt)["t"]) if ckpt is not None else 0.0
    return {"analyses": [{"t_end": t, "steps": None, "energy_drift": None, "files": []}]}


def run_one(path: Path, factor: float, rho: float, t_end: float | None = None, settings=None,
            budget: float | None = None) -> dict:
    """One long run: its outcome and energy figures; ``budget``: CPU seconds, then "stopped"."""
    import signal

    text = variant(path.read_text(), factor, rho, t_end, settings)
    t0 = time.process_time()

    def spent(signum, frame):
        raise _Budget()

    if budget:
        signal.signal(signal.SIGXCPU, spent)
        import resource

        used = resource.getrusage(resource.RUSAGE_SELF).ru_utime
        resource.setrlimit(resource.RLIMIT_CPU, (int(used + budget) + 1, resource.RLIM_INFINITY))
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / path.name
        model.write_text(text)
        for f in path.parent.glob("*.msh"):
            (Path(tmp) / f.name).write_bytes(f.read_bytes())
        status, error = "completed", None
        try:
            modelfile.run_file(model, Path(tmp) / "out", quiet=True, echo=lambda s: None)
        except FlexplateError as exc:
            status, error = ("failed" if exc.exit_code == 1 else "error"), str(exc).split(": ", 2)[-1]
        except _Budget:
            status, error = "stopped", f"its CPU budget of {budget:g} s was spent"
        finally:
            if budget:
                import resource

                resource.setrlimit(resource.RLIMIT_CPU, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
        summary = _stopped(Path(tmp) / "out") if status == "stopped" else \
            json.loads((Path(tmp) / "out" / "summary.json").read_text())
        a = summary["analyses"][0]
        doc = json.loads((Path(tmp) / "out" / f"{a['name']}.json").read_text()) if a.get("files") else {}
    t_end = float(re.search(r"^t_end\s*=\s*([0-9.eE+-]+)", text, re.M).group(1))
    return {"example": str(path.relative_to(ROOT)), "rho_inf": rho, "t_end": t_end, "settings": settings or {},
            "status": status,
            "error": error, "t_reached": a.get("t_end"), "steps": a.get("steps"),
            "created_max": doc.get("energy", {}).get("created_max"),
            "energy_drift": a.get("energy_drift"), "cpu_seconds": round(time.process_time() - t0, 1)}


def table(runs: list[dict]) -> str:
    """Markdown: one row per example, one column per rho_inf."""
    examples = list(dict.fromkeys(r["example"] for r in runs))
    rhos = sorted({r["rho_inf"] for r in runs if r["rho_inf"] is not None}) + (
        [None] if any(r["rho_inf"] is None for r in runs) else [])
    cell = {(r["example"], r["rho_inf"]): r for r in runs}
    out = ["| example | t_end | " + " | ".join("energy-momentum" if p is None else f"rho_inf = {p:g}" for p in rhos)
           + " |",
           "|---|---:|" + "---|" * len(rhos)]
    for ex in examples:
        cells = []
        for p in rhos:
            r = cell.get((ex, p))
            if r is None:
                cells.append("-")
            elif r["status"] == "completed":
                cells.append(f"to t_end, created at most {r['created_max']:.2g}")
            else:
                cells.append(f"**{r['status']}** at t = {r['t_reached']:.4g} s ({r['cpu_seconds']:g} s CPU)")
        t_end = next(r["t_end"] for r in runs if r["example"] == ex)
        out.append(f"| `{ex}` | {t_end:g} s | " + " | ".join(cells) + " |")
    return "\n".join(out)


def extra_table(runs: list[dict]) -> str:
    """Markdown: one row per further run."""
    out = ["| example | t_end | rho_inf | settings | outcome | energy created at most |",
           "|---|---:|---:|---|---|---:|"]
    for r in runs:
        what = "completed" if r["status"] == "completed" else f"**{r['status']}** at t = {r['t_reached']:.4g} s"
        created = "-" if r["created_max"] is None else f"{r['created_max']:.2g}"
        kw = ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in r["settings"].items()) \
            or "defaults"
        out.append(f"| `{r['example']}` | {r['t_end']:g} s | {r['rho_inf']:g} | {kw} | {what} | {created} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="example file names (default: every dynamic example)")
    ap.add_argument("--factor", type=float, default=4.0, help="multiple of each example's t_end (default 4)")
    ap.add_argument("--json", default=None, help="write the runs to this file")
    ap.add_argument("--budget", type=float, default=None, help="CPU seconds a run may take (then: stopped)")
    ap.add_argument("--docs", action="store_true", help="render docs/dynamics.md#long-runs from --json and stop")
    ap.add_argument("--extra", action="store_true", help="only the further runs (EXTRA), merged into --json")
    ap.add_argument("--em", action="store_true", help="only the energy-momentum runs, merged into --json")
    args = ap.parse_args(argv)
    if args.docs:
        data = json.loads(Path(args.json or ROOT / "bench" / "long_runs.json").read_text())
        import _common

        for key, body in (("long-runs", table(data["runs"])), ("long-runs:extra", extra_table(data["extra"]))):
            _common.render_block(ROOT / "docs" / "dynamics.md", key, body)
        return 0
    files = [f for f in dynamic_examples() if not args.names or f.stem in args.names]
    runs, extra = [], []
    cases = [(f, None, (None,) if args.em else RHOS + (None,), {}, runs) for f in files]
    if not args.em and (not args.names or args.extra):
        cases = [] if args.extra else cases
        cases += [(ROOT / name, t_end, rhos, kw, extra) for name, t_end, rhos, kw in EXTRA]
    for f, t_end, rhos, kw, into in cases:
        for rho in rhos:
            r = run_one(f, args.factor, rho, t_end, kw, args.budget)
            print(f"{r['example']} {'energy-momentum' if rho is None else f'rho_inf = {rho:g}'}: {r['status']} to "
                  f"t = {r['t_reached']} s "
                  f"({r['cpu_seconds']} s CPU){'; ' + r['error'] if r['error'] else ''}", flush=True)
            into.append(r)
    if args.json:
        if (args.extra or args.em or args.names) and Path(args.json).exists():
            # a partial run replaces its own entries (example, rho_inf) and keeps the others
            old = json.loads(Path(args.json).read_text())
            mine = {(r["example"], r["rho_inf"]) for r in runs}
            runs = [r for r in old["runs"] if (r["example"], r["rho_inf"]) not in mine] + runs
            extra = extra if args.extra else old["extra"]
        Path(args.json).write_text(json.dumps({"factor": args.factor, "runs": runs, "extra": extra}, indent=1) + "\n")
    print(table(runs))
    print(extra_table(extra))
    return 0 if all(r["status"] == "completed" for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
