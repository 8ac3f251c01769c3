"""Broadcast receivers' guards, remembered under the values they read.

A broadcast offers its move to every component listening on the channel, and each
listener's guard is evaluated in the state after the sender's updates.  Leaders that
offer every few time units ask the same waiting robots again and again, and between two
offers neither those robots nor the shared variables their guards read have changed.
A guard is a function of the variables it reads, its select binding and constants only
(no random draws, no time), so its value is kept under the values it read and evaluated
again only when one of them differs.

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

LIMIT = 100_000  # remembered results; all are dropped when there are more


class ReceiverGuards:
    """``holds(state, t)`` for ``compose.fire``: whether receiver ``t``'s guard holds in ``state``."""

    def __init__(self, net: Network):
        self.net = net
        self.functions = {f.name: f for f in net.model.functions}
        self.specs: dict[tuple[int, int], tuple | None] = {}
        self.results: dict[tuple, bool] = {}
        self.tokens: dict[bytes, int] = {}  # the values of a set of shared positions -> a small int
        self._v = None  # the valuation whose shared tokens are in _token_of
        self._token_of: dict[int, int] = {}

    def __call__(self, state: State, t: Transition) -> bool:
        c, k = t.component, t.edge
        e = self.net.components[c].edges[k]
        spec = self.specs.get((c, k), False)
        if spec is False:
            spec = self.specs[(c, k)] = self._spec(c, k)
        if spec is None:
            return bool(e.guard(Env(state.v, state.modes, t.binding, None, c)))
        local, shared, group = spec
        v = state.v
        key = (c, k, t.binding, self._token(v, shared, group), tuple(v[local].tolist()))
        hit = self.results.get(key)
        if hit is None:
            if len(self.results) >= LIMIT:
                self.results.clear()
            hit = self.results[key] = bool(e.guard(Env(v, state.modes, t.binding, None, c)))
        return hit

    def _token(self, v: np.ndarray, shared: np.ndarray, group: int) -> int:
        """A small int naming the values of ``shared`` in ``v``, computed once per valuation."""
        if v is not self._v:
            self._v, self._token_of = v, {}
        token = self._token_of.get(group)
        if token is None:
            data = v[shared].tobytes()
            token = self.tokens.get(data)
            if token is None:
                if len(self.tokens) >= LIMIT:
                    self.tokens.clear()
                    self.results.clear()
                token = self.tokens[data] = len(self.tokens)
            self._token_of[group] = token
        return token

    def _spec(self, c: int, k: int) -> tuple | None:
        """(local positions, shared positions, shared group) that the guard of edge ``k`` of
        component ``c`` reads; None when its value may change while time passes."""
        net = self.net
        comp = net.components[c]
        e = comp.edges[k]
        if e.guard is None or e.edge.guard is None:
            return None
        guard = e.edge.guard
        template = comp.template
        flowing = {_target(f.target) for f in template.modes[e.source].flows}
        flowing |= {v.name for v in template.variables if v.kind == "clock"}
        local_names = frozenset(comp.slots) - set(e.select_names)
        local = reads(guard, local_names, self.functions)
        shared_names = frozenset(net.shared) - local_names - set(e.select_names) - set(comp.params)
        shared = reads(guard, shared_names, self.functions)
        if local & flowing or any(net.shared[n].var.kind != "discrete" for n in shared):
            return None
        local_pos = np.array(sorted(i for n in local for i in range(comp.slots[n].start, comp.slots[n].stop)), dtype=int)
        shared_pos = np.array(sorted(i for n in shared for i in range(net.shared[n].start, net.shared[n].stop)), dtype=int)
        groups = {spec[2]: spec[1] for spec in self.specs.values() if spec is not None}
        group = next((g for g, pos in groups.items() if np.array_equal(pos, shared_pos)), len(groups))
        return local_pos, shared_pos, group


def _target(target) -> str:
    return target.id if isinstance(target, E.Name) else _target(target.base)
