"""Progress on stderr for work longer than a few seconds (predict's bands, editing refits, studies).

Quiet until the work has run QUIET_S; then one line per step at most every EVERY_S, and a last line
when it ends. Standard output stays the command's own (pure JSON with --json -).
"""

from __future__ import annotations

import sys
import time

QUIET_S = 3.0  # "longer than a few seconds"
EVERY_S = 1.0


class Progress:
    """Steps of one piece of work: `step(done, what)` after each, `finish()` at the end."""

    def __init__(self, label: str, total: int, stream=None):
        self.label, self.total = label, total
        self.stream = sys.stderr if stream is None else stream
        self.start = time.perf_counter()
        self.last_shown = None

    def _show(self, text: str) -> None:
        print(f"ggfit: {self.label}: {text} ({time.perf_counter() - self.start:.0f} s)", file=self.stream, flush=True)
        self.last_shown = time.perf_counter()

    def step(self, done: int, what: str = "") -> None:
        now = time.perf_counter()
        if now - self.start < QUIET_S or (self.last_shown is not None and now - self.last_shown < EVERY_S):
            return
        self._show(f"{done}/{self.total}" + (f" {what}" if what else ""))

    def finish(self) -> None:
        if self.last_shown is not None:
            self._show("done")


__all__ = ["Progress"]
