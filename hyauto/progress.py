"""A small progress bar on stderr, drawn only when stderr is a terminal.

One :class:`Bar` serves every long command: sweeps (``runs [###...] 12/40``), the
verifier's exploration (``exploring [###...] 12,345 states, ...``, the bar filled
towards the state cap) and the simulator (``simulating [###...] t = 12.5 / 100  40 steps``,
drawn after its first second only).
"""

from __future__ import annotations

import sys
import time


class Bar:
    """``label [#####.....] done/total  extra  elapsed``, redrawn at most ``every`` seconds,
    from ``delay`` seconds after the start; ``counts=False`` leaves out ``done/total``."""

    WIDTH = 24

    def __init__(self, total: float | None, label: str, stream=None, enabled: bool | None = None, every: float = 0.2,
                 delay: float = 0.0, counts: bool = True):
        self.total = total
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = (getattr(self.stream, "isatty", lambda: False)()) if enabled is None else enabled
        self.every = every
        self.counts = counts
        self.start = time.perf_counter()
        self.last = self.start + delay - every
        self.shown = 0

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def due(self) -> bool:
        """Whether ``update`` would redraw now (callers can skip building ``extra``)."""
        return self.enabled and time.perf_counter() - self.last >= self.every

    def update(self, done: float, extra: str = "", total: float | None = None) -> None:
        """Redraw with ``done`` of ``total`` (the bar's own total when None)."""
        if not self.due():
            return
        now = time.perf_counter()
        self.last = now
        total = self.total if total is None else total
        bar = ""
        if total:
            filled = min(self.WIDTH, max(0, int(self.WIDTH * done / total)))
            count = f" {done:,.6g}/{total:,.6g}" if self.counts else ""
            bar = "[" + "#" * filled + "." * (self.WIDTH - filled) + f"]{count} "
        line = f"{self.label} {bar}{extra}  {now - self.start:.1f} s".rstrip()
        self.stream.write("\r" + line.ljust(self.shown))
        self.stream.flush()
        self.shown = len(line)

    def close(self) -> None:
        if self.enabled and self.shown:
            self.stream.write("\r" + " " * self.shown + "\r")
            self.stream.flush()
            self.shown = 0
