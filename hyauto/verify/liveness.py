"""Maximal paths within a set of states: ``E[] p``, and through it ``A<> p`` and ``p --> q``.

UPPAAL's semantics: ``E[] p`` holds when some maximal path from an initial state stays
in states where ``p`` holds.  A path is maximal when it is infinite (in a finite graph:
it reaches a cycle) or when it ends in a state it never has to leave: one where no move
is possible, now or after any delay (a deadlock or a time-lock), or one where time may
pass for ever.  Time divergence is not assumed: a path that lets time pass for ever in
one state, without another move, is a maximal path.

The functions take the explored graph and a set of states, and find the maximal paths
that stay in it.  The verifier asks twice: over the states where the predicate *may*
hold, with every step and :func:`ending` (an over-approximation: no such path means none
exists concretely), and over the states where it *surely* holds, with the steps and ends
that hold for every valuation (a path found there exists concretely): on an exact graph
every step and :func:`ending` again; under intervals only the moves every valuation can
take (:func:`certain_move`) and :func:`surely_ending`.  Only expanded states count: the
successors of a frontier state are unknown.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import networkx as nx

from hyauto.errors import HyautoError

from hyauto.verify.explore import EXPANDED, Graph

CYCLE, STUCK, IDLE = "cycle", "stuck", "idle"  # how a maximal path goes on for ever or ends


@dataclass(frozen=True)
class Stay:
    """A maximal path from ``start`` inside a set of states: ``path`` the edges to
    ``target``, then ``cycle`` (edges from ``target`` back to it) when ``end`` is
    ``cycle``; ``stuck`` when no move is possible in ``target``, ``idle`` when time may pass
    there for ever."""

    start: int
    target: int
    path: list[int]
    end: str
    cycle: list[int]


def ending(g: Graph, n: int) -> str | None:
    """Whether a maximal path may end in state ``n``: ``stuck`` (no move, now or later, is
    sure), ``idle`` (time may pass for ever) or None.  Exact on an exact graph."""
    if not g.sure[n]:
        return STUCK
    if g.can_delay[n] and not g.bounded[n]:
        return IDLE
    return None


def surely_ending(g: Graph, n: int) -> str | None:
    """Whether a maximal path ends in state ``n`` from each of its valuations, under intervals:
    ``stuck`` when no move leaves it at all, ``idle`` when time surely passes for ever (no
    invariant's bound ahead, every invariant surely true while it passes)."""
    if not g.out_edges(n):
        return STUCK
    info = g.abstraction.time(g.states[n])
    if info.can_delay and not info.bounded and not info.opaque and not info.uncertain:
        return IDLE
    return None


def certain_move(g: Graph, e: int) -> bool:
    """The edge's move can be taken from every valuation of its source (a delay up to a
    bound cannot: another bound may come first)."""
    step = g.steps[e]
    return step.move is not None and g.certain[e] and not step.may


def never_ending(g: Graph, n: int) -> None:
    """No state ends a path: only cycles make maximal paths (see :func:`certain_alone`)."""
    return None


def certain_alone(g: Graph, e: int) -> bool:
    """Under zones: every valuation of the edge's source can take its move, now or after a
    delay within the invariants, and every valuation it leads to lies in the edge's target
    (no other edge leaves the source with the same step: the zone after it was not split
    on a difference constraint).  A cycle of such edges is followed for ever from any
    valuation of its states."""
    step = g.steps[e]
    if step.move is None or not g.certain[e]:
        return False
    return sum(1 for f in g.out_edges(g.src[e]) if g.steps[f] == step) == 1


def _subgraph(g: Graph, inside: set[int], edge_ok) -> nx.DiGraph:
    """The expanded states of ``inside`` and every step (move or delay) between them that ``edge_ok`` accepts."""
    sub = nx.DiGraph()
    sub.add_nodes_from(inside)
    for e, (i, j) in enumerate(zip(g.src, g.dst)):
        if i in inside and j in inside and not sub.has_edge(i, j) and (edge_ok is None or edge_ok(g, e)):
            sub.add_edge(i, j, edge=e)
    return sub


@dataclass(frozen=True)
class Paths:
    """The states of a set from which a maximal path stays in it (``found``), with the
    subgraph, the states on a cycle of it and the rule for where a path ends."""

    found: set[int]
    sub: nx.DiGraph
    on_cycle: set[int]
    end_of: object  # (graph, state) -> stuck | idle | None

    def stay_from(self, g: Graph, start: int) -> Stay:
        """The shortest maximal path from ``start`` (in ``found``) inside ``found``: breadth
        first to the nearest state where a path ends or that lies on a cycle (an end preferred)."""
        if start not in self.found:
            raise HyautoError(f"stay_from: state {start} is not one from which a maximal path stays in the set")
        parent = {start: None}
        todo = deque([start])
        while True:
            n = todo.popleft()
            end = self.end_of(g, n)
            if end is not None or n in self.on_cycle:
                path = []
                m = n
                while parent[m] is not None:
                    path.append(self.sub.edges[parent[m], m]["edge"])
                    m = parent[m]
                path.reverse()
                if end is not None:
                    return Stay(start, n, path, end, [])
                return Stay(start, n, path, CYCLE, _cycle(self.sub, n))
            for m in self.sub.successors(n):
                if m in self.found and m not in parent:
                    parent[m] = n
                    todo.append(m)


def staying(g: Graph, inside: set[int], end_of=ending, edge_ok=None, cycles: bool = True) -> Paths:
    """The states of ``inside`` from which a maximal path stays in ``inside``, following the
    steps ``edge_ok`` accepts (all by default) and ending where ``end_of`` says, or going
    round a cycle (unless ``cycles`` is False: finite maximal paths only)."""
    inside = {n for n in inside if g.status[n] == EXPANDED}
    sub = _subgraph(g, inside, edge_ok)
    on_cycle = set()
    for comp in (nx.strongly_connected_components(sub) if cycles else ()):
        n = next(iter(comp))
        if len(comp) > 1 or sub.has_edge(n, n):
            on_cycle |= comp
    targets = on_cycle | {n for n in inside if end_of(g, n) is not None}
    found = set(targets)
    todo = deque(targets)
    while todo:
        n = todo.popleft()
        for m in sub.predecessors(n):
            if m not in found:
                found.add(m)
                todo.append(m)
    return Paths(found, sub, on_cycle, end_of)


def _cycle(sub: nx.DiGraph, n: int) -> list[int]:
    """The edges of a shortest cycle from ``n`` back to it (``n`` lies on one)."""
    if sub.has_edge(n, n):
        return [sub.edges[n, n]["edge"]]
    back = min((nx.shortest_path(sub, m, n) for m in sub.successors(n) if nx.has_path(sub, m, n)), key=len)
    cycle = [n] + back
    return [sub.edges[a, b]["edge"] for a, b in zip(cycle, cycle[1:])]


def certain_paths(g: Graph) -> dict[int, list[int]]:
    """The states reached from an initial state by moves every valuation can take, each with
    the edges of a shortest such path."""
    paths = {n: [] for n in initial_states(g)}
    todo = deque(paths)
    while todo:
        n = todo.popleft()
        if g.status[n] != EXPANDED:
            continue
        for e in g.out_edges(n):
            m = g.dst[e]
            if m not in paths and certain_move(g, e):
                paths[m] = paths[n] + [e]
                todo.append(m)
    return paths


def initial_states(g: Graph) -> list[int]:
    return [n for n in range(g.size) if g.parent[n] < 0]


__all__ = ["CYCLE", "IDLE", "STUCK", "Paths", "Stay", "certain_alone", "certain_move", "certain_paths", "ending",
           "initial_states", "never_ending", "staying", "surely_ending"]
