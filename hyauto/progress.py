"""A small progress bar on stderr, drawn only when stderr is a terminal."""

from __future__ import annotations

import sys
import time


class Bar:
    """``label [#####.....] done/total  extra  elapsed``, redrawn at most ``every`` seconds."""

    WIDTH = 24

    def __init__(self, total: float | None, label: str, stream=None, enabled: bool | None = None, every: float = 0.2):
        self.total = total
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = (getattr(self.stream, "isatty", lambda: False)()) if enabled is None else enabled
        self.every = every
        self.start = time.perf_counter()
        self.last = 0.0
        self.shown = 0

    def update(self, done: float, extra: str = "") -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last < self.every:
            return
        self.last = now
        bar = ""
        if self.total:
            filled = min(self.WIDTH, int(self.WIDTH * done / self.total))
            bar = "[" + "#" * filled + "." * (self.WIDTH - filled) + f"] {done:,.6g}/{self.total:,.6g} "
        line = f"{self.label} {bar}{extra}  {now - self.start:.1f} s".rstrip()
        self.stream.write("\r" + line.ljust(self.shown))
        self.stream.flush()
        self.shown = len(line)

    def close(self) -> None:
        if self.enabled and self.shown:
            self.stream.write("\r" + " " * self.shown + "\r")
            self.stream.flush()
            self.shown = 0
