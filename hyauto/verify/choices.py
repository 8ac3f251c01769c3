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
