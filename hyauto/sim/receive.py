"""Broadcast receivers' guards, remembered with the values they read.

A broadcast offers its move to every component listening on the channel, and each
listener's guard is evaluated in the state after the sender's updates.  Leaders that
offer every few time units ask the same waiting robots again and again, and between two
offers neither those robots nor the shared variables their guards read have changed.
A guard is a function of the valuation entries it reads, its select binding and
constants only (no random draws, no time), so its value is kept with the entries it
read (recorded while it was evaluated) and their values, and evaluated again only when
one of them differs.

Only guards that read no flowing variable are kept: no local variable with a flow in the
edge's source mode, no clock and no continuous shared variable (an explorer's position
changes between offers; its guard is evaluated each time).
"""

from __future__ import annotations

import numpy as np

from hyauto.compose import Transition
from hyauto.model import expr as E
from hyauto.network import Env, Network, State
from hyauto.sim.analysis import reads


class ReceiverGuards:
    """``holds(state, t)`` for ``compose.fire``: whether receiver ``t``'s guard holds in ``state``."""

    def __init__(self, net: Network):
        self.net = net
        self.functions = {f.name: f for f in net.model.functions}
        self.kept: dict[tuple[int, int], bool] = {}  # per (component, edge): whether its guard may be kept
        # per transition: the valuation entries its guard read, their values (bytes), the value
        self.results: dict[Transition, tuple[np.ndarray, bytes, bool]] = {}

    def __call__(self, state: State, t: Transition) -> bool:
        c, k = t.component, t.edge
        e = self.net.components[c].edges[k]
        kept = self.kept.get((c, k))
        if kept is None:
            kept = self.kept[(c, k)] = self._may_keep(c, k)
        v = state.v
        if not kept:
            return bool(e.guard(Env(v, state.modes, t.binding, None, c)))
        hit = self.results.get(t)
        if hit is not None and v[hit[0]].tobytes() == hit[1]:
            return hit[2]
        seen = _Reads(v)
        value = bool(e.guard(Env(seen, state.modes, t.binding, None, c)))
        pos = np.array(sorted(seen.positions), dtype=np.int64)
        self.results[t] = (pos, v[pos].tobytes(), value)
        return value

    def _may_keep(self, c: int, k: int) -> bool:
        """Whether the guard of edge ``k`` of component ``c`` reads nothing that changes
        while time passes (in the edge's source mode)."""
        net = self.net
        comp = net.components[c]
        e = comp.edges[k]
        if e.guard is None or e.edge.guard is None:
            return False
        guard = e.edge.guard
        template = comp.template
        flowing = {_target(f.target) for f in template.modes[e.source].flows}
        flowing |= {v.name for v in template.variables if v.kind == "clock"}
        local_names = frozenset(comp.slots) - set(e.select_names)
        shared_names = frozenset(net.shared) - local_names - set(e.select_names) - set(comp.params)
        local = reads(guard, local_names, self.functions)
        shared = reads(guard, shared_names, self.functions)
        return not (local & flowing) and all(net.shared[n].var.kind == "discrete" for n in shared)


class _Reads:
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
