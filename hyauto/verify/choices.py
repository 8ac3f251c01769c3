"""Nondeterministic choices made while firing a move, enumerated by re-firing.

Verification reads a random draw as a choice over its range, and an undecided guard of
a broadcast receiver as a choice between taking part and not.  :func:`every_run` calls a
function once per combination of such choices: each run takes its choices from a
:class:`Script` (the first option where the script has none yet), and every option not
taken at a choice point becomes a new script to run.  A script's ``events`` are what a
concrete replay needs again: the value of every random draw, in draw order.
"""

from __future__ import annotations

from typing import Callable, Iterator, TypeVar

import numpy as np

from hyauto.errors import SearchLimit
from hyauto.verify.intervals import Drawn, Interval, interval

T = TypeVar("T")

MAX_RUNS = 4096  # combinations of choices for one move


class Script:
    """The choices of one run: given a prefix, then the first option at each new point."""

    __slots__ = ("prefix", "taken", "events")

    def __init__(self, prefix: tuple[int, ...] = ()):
        self.prefix = prefix
        self.taken: list[tuple[int, int]] = []  # (option, number of options)
        self.events: list[tuple] = []

    def choose(self, n: int) -> int:
        k = len(self.taken)
        option = self.prefix[k] if k < len(self.prefix) else 0
        self.taken.append((option, n))
        return option

    # ---- the random generator interface the network's draws call
    def integers(self, low: int, high: int | None = None) -> int:
        lo, hi = (0, low) if high is None else (low, high)
        value = int(lo) + (self.choose(int(hi) - int(lo)) if hi - lo > 1 else 0)
        self.events.append(("int", value))
        return value

    def uniform(self, a, b):
        lo = min(_lower(a), _lower(b))
        hi = max(_upper(a), _upper(b))
        self.events.append(("real", lo, hi))
        raise Drawn(interval(lo, hi) if lo <= hi else interval(hi, lo))

    def normal(self, m, s):
        self.events.append(("real", -float("inf"), float("inf")))
        raise Drawn(Interval(-float("inf"), float("inf")))


def _lower(x) -> float:
    return x.lo if isinstance(x, Interval) else float(x)


def _upper(x) -> float:
    return x.hi if isinstance(x, Interval) else float(x)


def every_run(run: Callable[[Script], T], what: str) -> Iterator[tuple[T, Script]]:
    """``run`` once per combination of the choices it makes; yields (result, script)."""
    pending: list[tuple[int, ...]] = [()]
    runs = 0
    while pending:
        prefix = pending.pop()
        runs += 1
        if runs > MAX_RUNS:
            raise SearchLimit(f"{what}: more than {MAX_RUNS} combinations of random draws and undecided guards")
        script = Script(prefix)
        result = run(script)
        options = [o for o, _ in script.taken]
        for k in range(len(script.taken) - 1, len(prefix) - 1, -1):
            for alt in range(script.taken[k][1] - 1, 0, -1):
                pending.append(tuple(options[:k]) + (alt,))
        yield result, script


PICKS = ("middle", "low", "high")  # where in its range a replayed real draw falls


class ReplayRng:
    """A generator for concrete replay: integer draws return the recorded values; a real
    draw returns a value inside its recorded range, at the ``pick`` (middle, low or high
    end; an infinite end gives the other end, or 0). A draw with no recorded event left
    (or a recorded int outside the draw's range) comes from ``fallback`` when there is one
    (the seeded generator of a simulation that follows a witness), else from the draw's
    own range at the pick.  With a ``fallback``, so does a recorded real range that is not
    inside the draw's (a witness of other params), and ``misfit`` then says which draw
    did not fit (the first one)."""

    def __init__(self, events: list[tuple] | tuple = (), pick: str = "middle",
                 fallback: np.random.Generator | None = None):
        self.events = list(events)
        self.k = 0
        self.pick = pick
        self.fallback = fallback
        self.misfit: str | None = None

    def load(self, events: list[tuple] | tuple) -> None:
        """The recorded draws to give next (the rest of the previous ones are dropped)."""
        self.events, self.k = list(events), 0

    def _next(self, kind: str):
        while self.k < len(self.events):
            event = self.events[self.k]
            self.k += 1
            if event[0] == kind:
                return event
        return None

    def integers(self, low: int, high: int | None = None) -> int:
        lo, hi = (0, low) if high is None else (low, high)
        event = self._next("int")
        if event is not None and (self.fallback is None or lo <= event[1] < hi):
            return int(event[1])
        if event is not None:
            self._misfit(f"{event[1]}, outside {lo}..{hi - 1}")
        return int(self.fallback.integers(low, high)) if self.fallback is not None else int(lo)

    def uniform(self, a: float, b: float) -> float:
        event = self._next("real")
        if event is not None and self.fallback is not None and not _within(event[1], event[2], a, b):
            self._misfit(f"in [{event[1]:.10g}, {event[2]:.10g}], outside uniform({a:.10g}, {b:.10g})")
            event = None
        if event is None and self.fallback is not None:
            return float(self.fallback.uniform(a, b))
        lo, hi = (a, b) if event is None else (event[1], event[2])
        return inside(lo, hi, self.pick)

    def _misfit(self, what: str) -> None:
        if self.misfit is None:
            self.misfit = f"the witness's draw {what}"

    def normal(self, m: float, s: float) -> float:
        event = self._next("real")
        if event is None:
            return float(self.fallback.normal(m, s)) if self.fallback is not None else float(m)
        return inside(event[1], event[2], self.pick)


def _within(lo: float, hi: float, a: float, b: float) -> bool:
    """Whether the recorded range [lo, hi] lies in the draw's range [a, b] (either order),
    up to the slack of the simulator's comparisons."""
    a, b = min(a, b), max(a, b)
    eps = 1e-9 * max(1.0, abs(a), abs(b))
    return a - eps <= lo and hi <= b + eps


def inside(lo: float, hi: float, pick: str) -> float:
    """The value at ``pick`` (middle, low or high end) of a recorded draw's range."""
    finite = [x for x in (lo, hi) if abs(x) != float("inf")]
    if len(finite) < 2:
        return finite[0] if finite else 0.0
    return {"middle": (lo + hi) / 2, "low": lo, "high": hi}[pick]
