"""A small progress bar on stderr for long runs (only on a terminal)."""

from __future__ import annotations

import sys
import time


class Progress:
    """Redraws at most ten times a second, after the first second of a run."""

    def __init__(self, horizon: float, stream=None, width: int = 30):
        self.horizon = horizon
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.start = time.perf_counter()
        self.next_draw = self.start + 1.0
        self.drawn = False

    def update(self, t: float, steps: int) -> None:
        now = time.perf_counter()
        if now < self.next_draw:
            return
        self.next_draw = now + 0.1
        frac = min(max(t / self.horizon, 0.0), 1.0) if self.horizon > 0 else 1.0
        filled = int(frac * self.width)
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r[{bar}] t = {t:.6g} / {self.horizon:g}  {steps} steps  {now - self.start:.1f} s")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            self.stream.write("\r" + " " * (self.width + 60) + "\r")
            self.stream.flush()


def progress_for(horizon: float, stream=None) -> Progress | None:
    """A bar when ``stream`` (stderr by default) is a terminal, else None."""
    stream = stream if stream is not None else sys.stderr
    return Progress(horizon, stream) if getattr(stream, "isatty", lambda: False)() else None
