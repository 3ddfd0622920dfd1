"""Command line: ``flexplate reproduce | modal | static | ritz | run | view``."""

from __future__ import annotations

import sys

from ..errors import FlexplateError
from . import model, paper
from .args import _mesh_format, _Parser

# the subcommands in the order of ``flexplate --help``: (name, add its parser, run it)
_COMMANDS = (
    ("reproduce", paper.add_reproduce_parser, paper.cmd_reproduce),
    ("modal", model.add_modal_parser, model.cmd_modal),
    ("static", paper.add_static_parser, paper.cmd_static),
    ("ritz", model.add_ritz_parser, model.cmd_ritz),
    ("run", model.add_run_parser, model.cmd_run),
    ("example", model.add_example_parser, model.cmd_example),
    ("view", model.add_view_parser, model.cmd_view),
)


def _parser():
    """The parser of ``flexplate`` and its subcommands.

    Returns
    -------
    argparse.ArgumentParser
        With one subparser per command; ``args.command`` names the one given.
    """
    ap = _Parser(prog="flexplate", description=__doc__)
    from .. import __version__

    ap.add_argument("--version", action="version", version=f"flexplate {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for _, add, _ in _COMMANDS:
        add(sub)
    return ap


def _check_outputs(args):
    """The output options' errors before any computation: an error line and 2, or None."""
    for key in ("json", "out", "tables", "vtu"):
        if getattr(args, key, None) == "":
            print(f"flexplate: error: --{key} '' is not allowed; allowed: a path (or - for standard output where a "
                  "file is written)" if key != "tables" else "flexplate: error: --tables '' is not allowed; allowed: "
                  "comma-separated table numbers 1-10", file=sys.stderr)
            return 2
    for key in ("json", "vtu"):
        if getattr(args, key, None):
            from ..io import check_writable

            try:
                check_writable(getattr(args, key))  # before any computation
                if key == "vtu":
                    _mesh_format(args.vtu)
            except FlexplateError as exc:
                print(f"flexplate: error: --{key}: {exc}", file=sys.stderr)
                return 2
    return None


#: environment variables by which a user sets the BLAS threads himself (left as they are)
_BLAS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


def _blas_threads() -> int | None:
    """The BLAS threads of a command: ``FLEXPLATE_BLAS_THREADS`` (a whole number >= 1, or
    ``auto``: the BLAS library's own choice); unset, one thread unless one of ``_BLAS_ENV`` is set.

    One by default: flexplate's dense operations are small (a mode's projection on the rigid
    motions, Rayleigh-Ritz blocks, element matrices), and threaded OpenBLAS spinning on a busy
    machine made ``flexplate modal --mesh 32`` take 1.7x the CPU seconds (docs/performance.md).
    """
    import os

    from ..errors import InputError

    raw = os.environ.get("FLEXPLATE_BLAS_THREADS", "").strip().lower()
    if raw == "":
        return None if any(os.environ.get(k) for k in _BLAS_ENV) else 1
    if raw == "auto":
        return None
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise InputError(f"FLEXPLATE_BLAS_THREADS = {raw!r} is not allowed; allowed: a whole number >= 1, or auto")
    return n


def main(argv=None) -> int:
    """Run ``flexplate`` with the arguments ``argv`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: 0 done, 2 bad input, the error's own code for other failures, 130
        interrupted (argparse's errors exit with 2 themselves).
    """
    import numpy as np

    args = _parser().parse_args(argv)
    bad = _check_outputs(args)
    if bad is not None:
        return bad
    run = {name: cmd for name, _, cmd in _COMMANDS}[args.command]
    from ..solvers.threads import limit_blas_threads

    try:
        # every result is checked for finiteness where it is made: NumPy's warnings would only
        # precede the one line that says what went wrong
        with np.errstate(all="ignore"), limit_blas_threads(_blas_threads()):
            return run(args)
    except FlexplateError as exc:
        print(f"flexplate: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("flexplate: interrupted", file=sys.stderr)
        return 130


__all__ = ["main"]
