"""A dependency-free progress line for long runs (stderr)."""
from __future__ import annotations

import sys
import time


class Progress:
    """Counts work items and redraws ``label: done/total (pct) rate ETA`` at most ``interval`` s apart.

    On a terminal the line is redrawn in place; otherwise a line is printed every
    ``interval`` seconds. ``enabled=False`` prints nothing.
    """

    def __init__(self, total: int, *, label: str, stream=None, interval: float = 0.5, enabled: bool = True):
        self.total = max(int(total), 0)
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.done = 0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._interval = interval if self._tty else max(interval, 5.0)
        self._start = time.monotonic()
        self._last = 0.0

    def update(self, count: int = 1) -> None:
        self.done += count
        now = time.monotonic()
        if self.enabled and (now - self._last >= self._interval or self.done >= self.total):
            self._last = now
            self._draw(now, final=False)

    def _draw(self, now: float, *, final: bool) -> None:
        elapsed = max(now - self._start, 1e-9)
        rate = self.done / elapsed
        pct = 100.0 * self.done / self.total if self.total else 100.0
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        text = f"{self.label}: {self.done}/{self.total} ({pct:5.1f}%) {rate:7.1f}/s"
        text += f" {elapsed:6.1f}s" if final else f" ETA {eta:5.1f}s"
        self.stream.write(("\r" + text) if self._tty else (text + "\n"))
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self._draw(time.monotonic(), final=True)
            if self._tty:
                self.stream.write("\n")
            self.stream.flush()
