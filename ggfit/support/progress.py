"""Progress on stderr: a command's stages and the steps of long work (stdout stays the command's own).

`stage(name)` prints 'ggfit: NAME' when GGFIT_PROGRESS=1. `Progress` is quiet for `quiet_s`, then on a
terminal one line rewritten in place, elsewhere plain lines at most every EVERY_S; `finish` (or the end
of a with block, an interruption too) ends the line.
"""

from __future__ import annotations

import os
import sys
import time

QUIET_S = 3.0  # "longer than a few seconds"
EVERY_S = 1.0
ENV_PROGRESS = "GGFIT_PROGRESS"


def stage(name: str) -> None:
    """One 'ggfit: NAME' line on stderr when GGFIT_PROGRESS=1."""
    if os.environ.get(ENV_PROGRESS) == "1":
        print(f"ggfit: {name}", file=sys.stderr, flush=True)


class Progress:
    """Steps of one piece of work: `step(done, what)` after each, `finish()` at the end."""

    def __init__(self, label: str, total: int, stream=None, quiet_s: float = QUIET_S):
        self.label, self.total, self.quiet_s = label, total, quiet_s
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.live = bool(isatty and isatty())  # a terminal: one line, rewritten
        self.start = time.perf_counter()
        self.last_shown = None
        self._open = 0  # the length of the live line left open, 0 if none

    def _show(self, text: str) -> None:
        line = f"ggfit: {self.label}: {text} ({time.perf_counter() - self.start:.0f} s)"
        if self.live:
            self.stream.write("\r" + line.ljust(self._open))
            self._open = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self.last_shown = time.perf_counter()

    def step(self, done: int, what: str = "") -> None:
        now = time.perf_counter()
        every = 0.0 if self.live else EVERY_S
        if now - self.start < self.quiet_s or (self.last_shown is not None and now - self.last_shown < every):
            return
        self._show(f"{done}/{self.total}" + (f" {what}" if what else ""))

    def finish(self, completed: bool = True) -> None:
        """A last 'done' line if any was shown and the work completed; the live line ended in any case."""
        if self.last_shown is not None and completed:
            self._show("done")
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = 0

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback) -> None:
        self.finish(completed=kind is None)


__all__ = ["ENV_PROGRESS", "Progress", "stage"]
