"""Witness files and concrete replay choices: what the verifier writes and the simulator
reads (``hyauto simulate --replay``), neutral between the two engines.

``read_moves`` and ``read_draws`` read a witness file's moves and random draws for a
network; ``ReplayRng`` gives a replay the recorded draws (a value inside each recorded
range, at the ``pick``: one of ``PICKS``).
"""

from __future__ import annotations

import numpy as np

from hyauto.compose import Move, Transition
from hyauto.errors import HyautoError, shown
from hyauto.network import Network

FORMAT = "hyauto-witness"
VERSION = 1


def read_moves(net: Network, data: dict) -> list[tuple[Move | None, list[tuple]]]:
    """The moves of a replay file (steps, then cycle) for ``net``, with their draws."""
    if data.get("format") != FORMAT:
        raise HyautoError(f"not a hyauto witness file (format {data.get('format')!r})")
    index = {c.name: c.index for c in net.components}

    def transition(r: dict) -> Transition:
        if not isinstance(r, dict):
            raise HyautoError(f"malformed witness: a transition is an object, not {shown(r)}")
        name, edge, binding = r["component"], r["edge_index"], r["binding"]
        if not isinstance(name, str) or name not in index:
            raise HyautoError(f"witness names component {shown(name)}, which the network does not have")
        edges = len(net.components[index[name]].edges)
        if not _integer(edge) or not 0 <= edge < edges:
            raise HyautoError(f"malformed witness: {name} has {edges} edges, no edge_index {shown(edge)}")
        if not isinstance(binding, list) or not all(map(_integer, binding)):
            raise HyautoError(f"malformed witness: a binding is a list of integers, not {shown(binding)}")
        return Transition(index[name], edge, tuple(binding))

    steps, cycle = data["steps"], data["cycle"]
    if not (isinstance(steps, list) and isinstance(cycle, list) and all(isinstance(s, dict) for s in steps + cycle)):
        raise HyautoError("malformed witness: steps and cycle are lists of step objects")
    out = []
    for step in steps + cycle:
        m = step["move"]
        if m is not None and not isinstance(m, dict):
            raise HyautoError(f"malformed witness: a move is an object or null, not {shown(m)}")
        move = None if m is None else Move(m["kind"], transition(m["first"]),
                                           None if m["partner"] is None else transition(m["partner"]),
                                           m["channel"], m["channel_index"])
        out.append((move, read_draws(step["draws"])))
    return out


def read_draws(records: list) -> list[tuple]:
    """A replay file's draws as events: ``("int", value)`` or ``("real", lo, hi)``."""
    if not isinstance(records, list):
        raise HyautoError(f"malformed witness: draws are a list, not {shown(records)}")
    out = []
    for r in records:
        kind = r[0] if isinstance(r, (list, tuple)) and r else None
        if kind == "int" and len(r) == 2 and _integer(r[1]):
            out.append(("int", r[1]))
        elif kind == "real" and len(r) == 3 and all(_integer(x) or isinstance(x, float) for x in r[1:]):
            out.append(("real", float(r[1]), float(r[2])))
        else:
            raise HyautoError(f"malformed witness: a draw is [\"int\", value] or [\"real\", lo, hi], not {shown(r)}")
    return out


def _integer(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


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
