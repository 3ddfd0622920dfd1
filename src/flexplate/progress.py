"""A tiny progress indicator on stderr, shared by the long-running commands.

On a terminal it redraws one bar with carriage returns; when stderr is not a
terminal (a log file, CI) it prints one line per step instead. ``quiet``
silences it, and ``delay`` keeps it silent until that many seconds have
passed (so analyses shorter than that print nothing).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field


@dataclass
class Progress:
    """Progress over ``total`` steps (``total = 0``: unknown, counts only).

    ``Progress(10, quiet, t0=time.perf_counter())`` then ``step("what")`` after
    each unit of work; ``close()`` ends a bar that stopped before ``total``.
    """

    total: int = 0
    quiet: bool = False
    done: int = 0
    t0: float = 0.0
    label: str = ""
    delay: float = 0.0
    stream: object = None
    width: int = 28
    _shown: bool = field(default=False, repr=False)
    _started: bool = field(default=False, repr=False)

    def __post_init__(self):
        if not self.t0:
            self.t0 = time.perf_counter()

    def _out(self):
        return self.stream if self.stream is not None else sys.stderr

    def _tty(self) -> bool:
        try:
            return bool(self._out().isatty())
        except (AttributeError, ValueError):
            return False

    def step(self, what: str = ""):
        self.done += 1
        if self.quiet:
            return
        el = time.perf_counter() - self.t0
        if el < self.delay and not self._started:
            return
        self._started = True
        out = self._out()
        head = f"{self.label}: " if self.label else ""
        count = f"{self.done}/{self.total}" if self.total else f"{self.done}"
        if self._tty():
            if self.total:
                k = int(self.width * min(self.done, self.total) / self.total)
                bar = f"[{'#' * k}{'.' * (self.width - k)}] "
            else:
                bar = ""
            out.write(f"\r{head}{bar}{count} {el:5.1f}s {what:<34}")
            if self.total and self.done >= self.total:
                out.write("\n")
                self._shown = False
            else:
                self._shown = True
        else:
            out.write(f"{head}{count} {el:.1f}s {what}\n")
        out.flush()

    def close(self):
        """End an unfinished bar with a newline (terminals only)."""
        if self._shown and not self.quiet:
            self._out().write("\n")
            self._out().flush()
            self._shown = False
