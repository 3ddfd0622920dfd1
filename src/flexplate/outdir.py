"""Output folders: what flexplate wrote there, and a lock against concurrent runs.

A run writes into a folder the user names (``flexplate run --out``, ``flexplate
reproduce --out``). Whatever else is in that folder belongs to the user:

- ``.flexplate-manifest.json`` lists the files flexplate wrote there. Only those are
  ever overwritten or deleted (a series shortened by a rerun loses its stale steps, a
  regenerated folder its stale files); a file of the same name that flexplate did not
  write stops the run *before* it computes anything, with the file named.
- ``.flexplate.lock`` is held (``fcntl.flock``) for the duration of a run: a second run
  into the same folder stops at once with a clear message instead of mixing its files
  and checkpoints with the first one's.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from .errors import InputError

MANIFEST = ".flexplate-manifest.json"
LOCK = ".flexplate.lock"


class OutputFolder:
    """The folder ``path`` as a run's output: ``with OutputFolder(p) as out: ...``.

    Parameters
    ----------
    path : path-like
        The folder; created when missing.
    lock : bool
        Hold the folder's lock for the ``with`` block.
    """

    def __init__(self, path, lock: bool = True):
        self.path = Path(path)
        self._lock = lock
        self._fd = None
        if self.path.exists() and not self.path.is_dir():
            raise InputError(f"output folder {str(self.path)!r} is not a folder; allowed: a folder (created if missing)")

    # -- the lock ------------------------------------------------------------------------
    def __enter__(self) -> OutputFolder:
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"output folder {str(self.path)!r} cannot be created ({exc.strerror})") from None
        if not os.access(self.path, os.W_OK | os.X_OK):
            raise InputError(f"output folder {str(self.path)!r} is not writable")
        if self._lock:
            self._acquire()
        return self

    def _acquire(self):
        import fcntl

        fd = os.open(self.path / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                pid = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
            finally:
                os.close(fd)
            raise InputError(f"output folder {str(self.path)!r} is in use by another flexplate run (pid {pid}); "
                             "wait for it to finish or choose another --out") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            import fcntl

            try:
                os.unlink(self.path / LOCK)
            except OSError:
                pass
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    # -- what flexplate wrote ----------------------------------------------------------------
    def owned(self) -> set[str]:
        """Paths (relative, POSIX) that flexplate wrote into this folder."""
        try:
            data = json.loads((self.path / MANIFEST).read_text())
            return {str(p) for p in data.get("files", [])}
        except (OSError, ValueError, AttributeError):
            return set()

    def _save(self, owned: set[str]) -> None:
        from .io import write_text

        write_text(self.path / MANIFEST, json.dumps({"written_by": "flexplate", "files": sorted(owned)}, indent=1)
                   + "\n")

    def claim(self, names) -> None:
        """Refuse (before any computation) to write over a file flexplate did not write."""
        owned = self.owned()
        for name in names:
            p = self.path / name
            if (p.exists() or p.is_symlink()) and str(name) not in owned:
                if p.is_dir():
                    raise InputError(f"{str(p)!r} is a folder where flexplate writes a file; choose another --out")
                raise InputError(f"{str(p)!r} exists and was not written by flexplate; it is left alone: move it, "
                                 "or choose another --out")

    def claim_pattern(self, pattern: str) -> None:
        """As :meth:`claim` for every existing file matching the glob ``pattern``."""
        self.claim(sorted(str(p.relative_to(self.path)) for p in self.path.glob(pattern)))

    def record(self, names) -> None:
        """Add ``names`` (relative paths) to what flexplate wrote here."""
        owned = self.owned()
        owned.update(str(Path(n)) for n in names)
        self._save(owned)

    def adopt_new(self, patterns, since: float) -> None:
        """Record the files matching ``patterns`` that were modified at or after ``since`` (a
        ``time.time()``): what an interrupted run wrote before it could record it (this folder
        is locked, so nobody else wrote them)."""
        new = [str(p.relative_to(self.path)) for pat in patterns for p in self.path.glob(pat)
               if p.is_file() and p.stat().st_mtime >= since]
        if new:
            self.record(new)

    def remove_stale(self, pattern: str, keep) -> list[str]:
        """Delete the files matching ``pattern`` that flexplate wrote before and did not write
        now (``keep``): a series shortened by a rerun. Returns their names."""
        owned, keep = self.owned(), {str(Path(k)) for k in keep}
        gone = []
        for p in self.path.glob(pattern):
            rel = str(p.relative_to(self.path))
            if rel in owned and rel not in keep and p.is_file():
                p.unlink()
                gone.append(rel)
        if gone:
            self._save(owned - set(gone))
        return gone


def claim_beside(path) -> Path:
    """A default output written beside its input (``flexplate view``): refuse to replace a file
    there that flexplate did not write; the caller records it with :func:`record_beside`."""
    path = Path(path)
    OutputFolder(path.parent, lock=False).claim([path.name])
    return path


def record_beside(path) -> None:
    """Note a default output as flexplate's (its folder's manifest), so that a later run may
    replace it."""
    path = Path(path)
    OutputFolder(path.parent, lock=False).record([path.name])
