"""Broadcast receivers' guards, remembered with the values they read.

A broadcast offers its move to every component listening on the channel, and each
listener's guard is evaluated in the state after the sender's updates.  Leaders that
offer every few time units ask the same waiting robots again and again, and between two
offers neither those robots nor the shared variables their guards read have changed.
A guard is a function of the valuation entries it reads, its select binding and
constants only (no random draws, no time), so its value is kept with the entries it
read (recorded while it was evaluated) and their values, and evaluated again only when
one of them differs.

A guard that reads a flowing variable (a local variable with a flow in the edge's source
mode, a clock, a continuous shared variable: an explorer's position changes between
offers) is kept the same way when its interval bounds (``sim/bounds.py``) decide it for
every value of those variables, with the entries the bounds read; otherwise, and while
those entries stay the same, it is evaluated each time without trying the bounds again.

``Receivers`` keeps, per offer (channel, index, sender), the list of listeners and their
kept values with the modes and all the entries they were found from: an offer that
finds them unchanged costs two comparisons and the guards that must be evaluated.
"""

from __future__ import annotations

import numpy as np

from hyauto.compose import Transition, listening, listening_edges
from hyauto.model import expr as E
from hyauto.network import Env, Network, State
from hyauto.sim.analysis import reads
from hyauto.sim.bounds import bounds

KEEP, EXACT = "keep", "exact"
_NONE = np.zeros(0, dtype=np.int64)


class ReceiverGuards:
    """``holds(state, t)`` for ``compose.fire``: whether receiver ``t``'s guard holds in ``state``."""

    def __init__(self, net: Network):
        self.net = net
        self.functions = {f.name: f for f in net.model.functions}
        self.how: dict[tuple[int, int], object] = {}  # per (component, edge): KEEP, EXACT or its bounds
        self.memo: dict[tuple[str, int], dict] = {}  # per (template, edge): what its bounds share (see bounds)
        # per transition: the valuation entries its guard read (its bounds, for a guard that
        # reads flowing variables), their values (bytes), and the value (None: undecided)
        self.results: dict[Transition, tuple[np.ndarray, bytes, bool | None]] = {}

    def __call__(self, state: State, t: Transition) -> bool:
        value, _ = self.status(state, t)
        if value is None:  # depends on the flowing variables: evaluated in the state
            return self.exact(state, t)
        return value

    def exact(self, state: State, t: Transition) -> bool:
        """The guard evaluated in ``state``."""
        e = self.net.components[t.component].edges[t.edge]
        return e.guard is None or bool(e.guard(Env(state.v, state.modes, t.binding, None, t.component)))

    def status(self, state: State, t: Transition) -> tuple[bool | None, np.ndarray]:
        """The guard's value as kept (None: it must be evaluated in each state), and the
        valuation entries that value was found from (while they stay, so does the value)."""
        c, k = t.component, t.edge
        e = self.net.components[c].edges[k]
        if e.guard is None:
            return True, _NONE
        how = self.how.get((c, k))
        if how is None:
            how = self.how[(c, k)] = self._plan(c, k)
        if how is EXACT:
            return None, _NONE
        v = state.v
        hit = self.results.get(t)
        if hit is not None and v[hit[0]].tobytes() == hit[1]:
            return hit[2], hit[0]
        seen = Reads(v)
        env = Env(seen, state.modes, t.binding, None, c)
        value = bool(e.guard(env)) if how is KEEP else how(env)
        pos = np.array(sorted(seen.positions), dtype=np.int64)
        self.results[t] = (pos, v[pos].tobytes(), value)
        return value, pos

    def _plan(self, c: int, k: int):
        """KEEP for a guard that reads nothing that changes while time passes (in the edge's
        source mode); else its ``bounds`` (decided for every value of what flows), or
        EXACT when it has none."""
        net = self.net
        comp = net.components[c]
        e = comp.edges[k]
        if e.guard is None or e.edge.guard is None:
            return EXACT
        template = comp.template
        moving = {_target(f.target) for f in template.modes[e.source].flows}
        moving |= {v.name for v in template.variables if v.kind == "clock"}
        local_names = frozenset(comp.slots) - set(e.select_names)
        shared_names = frozenset(net.shared) - local_names - set(e.select_names) - set(comp.params)
        flowing = frozenset(local_names & moving) | {n for n in shared_names if net.shared[n].var.kind != "discrete"}
        if not reads(e.edge.guard, flowing, self.functions):
            return KEEP
        decide = bounds(net, c, k, flowing, self.memo.setdefault((comp.template.name, k), {}))
        return EXACT if decide is None else decide


class Receivers:
    """``receiving(state, channel, index, exclude)`` for ``compose.fire``: a broadcast's
    enabled receivers, remembered per (channel, index, sender) with the modes and the
    valuation entries their guards' kept values were found from.

    While those are the same, so is the list: only the guards that must be evaluated in
    each state (an explorer's, when its bounds cannot decide it) are.  A leader offering
    every few time units asks the same robots again and again; this answers with one
    comparison of the modes and one of the entries.  When they differ, each listener's
    part of the list is kept the same way (its mode and its entries), and only the parts
    of the listeners that changed are found again.  Channels whose receivers choose
    their binding by evaluating a sync index are not remembered (``compose.receivers``)."""

    def __init__(self, net: Network, guards: ReceiverGuards):
        self.net, self.guards = net, guards
        # (channel, index, exclude) -> (modes, entries, bytes, [(t, value)], {listener: its part})
        self.kept: dict[tuple, tuple] = {}
        self.fixed = {channel: all(net.components[ci].edges[k].by_channel_index is not None
                                   or net.components[ci].edges[k].sync_index is None
                                   for ci, by_mode in pairs for ks in by_mode.values() for k in ks)
                      for channel, pairs in net.listeners.items()}

    def __call__(self, state: State, channel: str, index: int | None, exclude: int) -> list[Transition]:
        if not self.fixed.get(channel, True):
            return [t for t in listening(self.net, state, channel, index, exclude) if self.guards(state, t)]
        key = (channel, index, exclude)
        hit = self.kept.get(key)
        v = state.v
        if hit is None or hit[0] != state.modes or v[hit[1]].tobytes() != hit[2]:
            hit = self.kept[key] = self._build(state, channel, index, exclude, hit[4] if hit is not None else {})
        return [t for t, value in hit[3] if value or (value is None and self.guards.exact(state, t))]

    def _build(self, state: State, channel: str, index: int | None, exclude: int, old: dict) -> tuple:
        """The list, from the listeners' parts (a listener's part is kept from ``old`` when
        its mode and the entries its values were found from are the same)."""
        v, modes = state.v, state.modes
        entries, reads, parts = [], [_NONE], {}
        for ci, by_mode in self.net.listeners.get(channel, ()):
            edges = by_mode.get(modes[ci])
            if edges is None or ci == exclude:
                continue
            part = old.get(ci)
            if part is None or part[0] != modes[ci] or v[part[1]].tobytes() != part[2]:
                found, pos = [], [_NONE]
                for t in listening_edges(self.net, state, index, ci, edges):
                    value, at = self.guards.status(state, t)
                    found.append((t, value))
                    pos.append(at)
                at = np.concatenate(pos)  # (repeats cost less than sorting them out)
                part = (modes[ci], at, v[at].tobytes(), found)
            parts[ci] = part
            entries.extend(part[3])
            reads.append(part[1])
        pos = np.concatenate(reads)
        return modes, pos, v[pos].tobytes(), entries, parts


class Reads:
    """A valuation that records which entries are read (by an int, a slice or an index array)."""

    __slots__ = ("v", "positions")

    def __init__(self, v: np.ndarray):
        self.v = v
        self.positions: set[int] = set()

    def __len__(self) -> int:
        return len(self.v)

    def __getitem__(self, i):
        if isinstance(i, slice):
            self.positions.update(range(*i.indices(len(self.v))))
        elif isinstance(i, np.ndarray):
            self.positions.update(np.arange(len(self.v))[i].ravel().tolist())
        else:
            self.positions.add(int(i))
        return self.v[i]


def _target(target) -> str:
    return target.id if isinstance(target, E.Name) else _target(target.base)
