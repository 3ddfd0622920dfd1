"""Result files: atomic for regular files, written through to anything else.

``write_text(path, ...)`` (and :func:`atomic_target` for writers that need a file
name) writes a regular file atomically: a temporary file beside it, then a rename,
so an interrupted run never leaves a partial file. A symbolic link is followed (the
file it points to is replaced, the link stays). A path that is not a regular file (a
device such as ``/dev/null``, a FIFO, a terminal) is written through in place, never
replaced by a regular file; ``-`` is standard output.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import InputError

STDOUT = "-"


def _default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"cannot write {type(o).__name__} to JSON")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def is_stdout(path) -> bool:
    return str(path) == STDOUT


def _special(path: Path) -> bool:
    """An existing target that is not a regular file (after following links): written through."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    if stat.S_ISDIR(mode):
        raise InputError(f"{str(path)!r} is a folder; allowed: a file path (or - for standard output)")
    return not stat.S_ISREG(mode)


def unreadable(path) -> str | None:
    """Why ``path`` is not a file to read (missing, unreadable, a folder, a device or FIFO, which
    would block or never end), or None for an existing regular file."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "does not exist"
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if stat.S_ISDIR(mode):
        return "is a folder"
    if not stat.S_ISREG(mode):
        return "is not a regular file (a device, FIFO or socket)"
    return None


def check_readable(path, what: str = "file") -> Path:
    """A path to read: an existing regular file, else an InputError that says what it is."""
    p = Path(path)
    why = unreadable(p)
    if why is not None:
        allowed = "" if why == "does not exist" or why.startswith("cannot") else "; allowed: a file"
        raise InputError(f"{what} {str(p)!r} {why}{allowed}")
    return p


def check_writable(path) -> None:
    """Refuse, before any computation, an output path that cannot be written: a folder, a
    missing or read-only parent folder, an empty name."""
    if str(path) == "":
        raise InputError("an empty output path is not allowed; allowed: a file path (or - for standard output)")
    if is_stdout(path):
        return
    p = Path(path)
    if p.exists() or p.is_symlink():
        if _special(p):
            return
        target = Path(os.path.realpath(p))
        if not os.access(target, os.W_OK) or not os.access(target.parent, os.W_OK):
            raise InputError(f"{str(path)!r} is not writable")
        return
    parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{str(path)!r} cannot be written: {str(parent)!r} is not a writable folder")


@contextmanager
def atomic_target(path, suffix: str = ".tmp"):
    """A temporary file name to write to, moved to ``path`` on success (removed on failure).

    A regular (or new) file is replaced atomically; a link is followed; a special file
    (device, FIFO) or ``-`` receives the bytes written to the temporary file.
    ``suffix``: for writers that pick the format by the file name."""
    through = is_stdout(path) or _special(Path(path))
    target = Path(os.path.realpath(path)) if not is_stdout(path) else None
    if through:
        folder = Path(tempfile.gettempdir())
    else:
        assert target is not None  # not stdout, else ``through``
        folder = target.parent
        folder.mkdir(parents=True, exist_ok=True)
    name = "stdout" if target is None else target.name
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=suffix)
    os.close(fd)
    try:
        yield tmp
        if through:
            _copy_through(tmp, path)
            os.unlink(tmp)
        else:
            # mkstemp creates 0600; give the result the permissions a plain open() would
            os.chmod(tmp, 0o666 & ~_umask())
            assert target is not None  # not stdout, else ``through``
            os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _copy_through(tmp, path) -> None:
    with open(tmp, "rb") as src:
        if is_stdout(path):
            sys.stdout.flush()
            shutil.copyfileobj(src, sys.stdout.buffer)
            sys.stdout.buffer.flush()
            return
        with open(path, "wb") as dst:
            shutil.copyfileobj(src, dst)


def write_text(path, text: str | bytes) -> Path:
    """Write ``text`` to ``path``: atomically for a regular file (an interrupted run leaves no
    partial file), through for a device, a FIFO or ``-`` (standard output)."""
    data = text.encode() if isinstance(text, str) else text
    if is_stdout(path):
        sys.stdout.flush()
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return Path(path)
    p = Path(path)
    if _special(p):
        with open(p, "wb") as fh:
            fh.write(data)
        return p
    with atomic_target(p) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return p


def write_json(path, obj) -> Path:
    return write_text(path, json.dumps(obj, indent=1, default=_default) + "\n")
