"""Breadth-first exploration of a network's abstract state graph.

States are numbered in the order they are found, which is breadth-first order: the
first state found with a property is one at the least number of steps from an initial
state, and following the ``parent`` edges back gives a shortest witness.  The graph is
kept as flat lists (source, target, step per edge); :meth:`Graph.digraph` builds the
``networkx.DiGraph`` the cycle checks need.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import networkx as nx

from hyauto.network import State
from hyauto.verify import DEFAULT_MAX_STATES
from hyauto.verify.abstraction import Abstraction, Step
from hyauto.progress import Bar

FRONTIER, EXPANDED = 0, 1


@dataclass
class Graph:
    abstraction: Abstraction
    states: list[State] = field(default_factory=list)
    index: dict = field(default_factory=dict)
    depth: list[int] = field(default_factory=list)
    parent: list[int] = field(default_factory=list)  # edge into the state on a shortest path; -1 initial
    initial_events: dict[int, tuple] = field(default_factory=dict)
    status: list[int] = field(default_factory=list)
    can_delay: list[bool] = field(default_factory=list)
    bounded: list[bool] = field(default_factory=list)
    sure: list[bool] = field(default_factory=list)  # every valuation surely has a move, now or later
    moves_out: list[int] = field(default_factory=list)  # number of move edges leaving each state
    src: list[int] = field(default_factory=list)
    dst: list[int] = field(default_factory=list)
    steps: list[Step] = field(default_factory=list)
    certain: list[bool] = field(default_factory=list)  # the edge's move can be taken from every valuation of its source
    instant: list[bool] = field(default_factory=list)  # time may be unable to pass right after the edge
    capped: bool = False
    seconds: float = 0.0
    _out: dict = field(default_factory=dict, repr=False)
    _out_size: int = field(default=-1, repr=False)

    @property
    def size(self) -> int:
        return len(self.states)

    @property
    def transitions(self) -> int:
        return len(self.steps)

    def add_state(self, state: State, key, depth: int, parent: int) -> int:
        n = len(self.states)
        self.index[key] = n
        self.states.append(state)
        self.depth.append(depth)
        self.parent.append(parent)
        self.status.append(FRONTIER)
        self.can_delay.append(True)
        self.bounded.append(False)
        self.sure.append(True)
        self.moves_out.append(0)
        return n

    def add_edge(self, i: int, j: int, step: Step, certain: bool = True, instant: bool = False) -> None:
        self.src.append(i)
        self.dst.append(j)
        self.steps.append(step)
        self.certain.append(certain)
        self.instant.append(instant)
        if step.move is not None:
            self.moves_out[i] += 1

    def path(self, n: int) -> list[int]:
        """The edges of a shortest path from an initial state to state ``n``."""
        edges = []
        while self.parent[n] >= 0:
            e = self.parent[n]
            edges.append(e)
            n = self.src[e]
        return edges[::-1]

    def root(self, n: int) -> int:
        """The initial state a shortest path to ``n`` starts from."""
        while self.parent[n] >= 0:
            n = self.src[self.parent[n]]
        return n

    def out_edges(self, n: int) -> list[int]:
        """The edges leaving state ``n``, in the order they were found."""
        if self._out_size != len(self.steps):
            self._out = {}
            for e, s in enumerate(self.src):
                self._out.setdefault(s, []).append(e)
            self._out_size = len(self.steps)
        return self._out.get(n, [])

    def digraph(self, where=None) -> nx.DiGraph:
        """The explored states and the edges of moves between them as a DiGraph (edge
        attribute ``edge``: its index); with ``where`` only the edges it accepts."""
        g = nx.DiGraph()
        g.add_nodes_from(n for n, s in enumerate(self.status) if s == EXPANDED)
        for e, (i, j, step) in enumerate(zip(self.src, self.dst, self.steps)):
            if step.move is None or self.status[i] != EXPANDED or self.status[j] != EXPANDED:
                continue
            if where is not None and not where(e):
                continue
            if not g.has_edge(i, j):
                g.add_edge(i, j, edge=e)
        return g


def explore(abstraction: Abstraction, max_states: int = DEFAULT_MAX_STATES, progress: Bar | None = None) -> Graph:
    """Every state reachable under ``abstraction``, breadth first, up to ``max_states`` states.

    When a state's successors would pass the cap the search stops there (``capped``); the
    states not yet expanded are the frontier, about which nothing is known.
    """
    start = time.perf_counter()
    g = Graph(abstraction)
    key = abstraction.key
    for state, events in abstraction.initial_states():
        k = key(state)
        if k not in g.index:
            g.initial_events[g.add_state(state, k, 0, -1)] = events
    i = 0
    try:
        while i < len(g.states):
            exp = abstraction.expand(g.states[i])
            found = exp.successors + exp.probes
            keys = [key(s.state) for s in found]
            if len(g.states) + len(keys) > max_states and len(g.states) + len(
                    {k for k in keys if k not in g.index}) > max_states:
                g.capped = True
                break
            g.status[i] = EXPANDED
            g.can_delay[i] = exp.can_delay
            g.bounded[i] = exp.bounded
            g.sure[i] = exp.sure
            d = g.depth[i] + 1
            for s, k in zip(found, keys):
                j = g.index.get(k)
                if j is None:
                    j = g.add_state(s.state, k, d, len(g.steps))
                g.add_edge(i, j, s.step, s.sure, s.instant)
            i += 1
            if progress is not None and progress.due():
                n = len(g.states)
                progress.update(n, f"{n:,} states, {len(g.steps):,} transitions, "
                                   f"{n / max(progress.elapsed(), 1e-9):,.0f} states/s", total=max_states)
    finally:
        if progress is not None:
            progress.close()
    g.seconds = time.perf_counter() - start
    return g
