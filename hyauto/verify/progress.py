"""A one-line progress report on stderr while a search runs (only when stderr is a terminal)."""

from __future__ import annotations

import sys
import time


class Progress:
    """``update`` redraws ``exploring [####....] 12,345 states, 40,000 transitions, 9,876 states/s``
    at most every ``every`` seconds; ``close`` erases it."""

    WIDTH = 24

    def __init__(self, stream=None, enabled: bool | None = None, every: float = 0.2):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = (hasattr(self.stream, "isatty") and self.stream.isatty()) if enabled is None else enabled
        self.every = every
        self.start = time.perf_counter()
        self.last = self.start
        self.shown = 0

    def update(self, states: int, transitions: int, cap: int | None = None) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last < self.every:
            return
        self.last = now
        rate = states / max(now - self.start, 1e-9)
        bar = ""
        if cap:
            filled = min(self.WIDTH, int(self.WIDTH * states / cap))
            bar = "[" + "#" * filled + "." * (self.WIDTH - filled) + "] "
        line = f"exploring {bar}{states:,} states, {transitions:,} transitions, {rate:,.0f} states/s"
        self.stream.write("\r" + line.ljust(self.shown))
        self.stream.flush()
        self.shown = len(line)

    def close(self) -> None:
        if self.enabled and self.shown:
            self.stream.write("\r" + " " * self.shown + "\r")
            self.stream.flush()
            self.shown = 0
