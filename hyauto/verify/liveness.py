"""Maximal paths within a set of states: ``E[] p``, and through it ``A<> p`` and ``p --> q``.

UPPAAL's semantics: ``E[] p`` holds when some maximal path from an initial state stays
in states where ``p`` holds.  A path is maximal when it is infinite (in a finite graph:
it reaches a cycle) or when it ends in a state it never has to leave: one where no move
is possible, now or after any delay (a deadlock or a time-lock), or one where time may
pass for ever.  Time divergence is not assumed: a path that lets time pass for ever in
one state, without another move, is a maximal path.

The functions take the explored graph and the value of the predicate in each state
(True, False, or MAYBE under an over-approximating abstraction) and work on two sets:
the states where it may hold (an over-approximation: no maximal path in them means none
exists concretely) and, on an exact graph, the states where it surely holds (a path
there exists concretely).  Only expanded states count: the successors of a frontier
state are unknown.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import networkx as nx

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
    sure), ``idle`` (time may pass for ever) or None."""
    if not g.sure[n]:
        return STUCK
    if g.can_delay[n] and not g.bounded[n]:
        return IDLE
    return None


def _subgraph(g: Graph, inside: set[int]) -> nx.DiGraph:
    """The expanded states of ``inside`` and every step (move or delay) between them."""
    sub = nx.DiGraph()
    sub.add_nodes_from(inside)
    for e, (i, j) in enumerate(zip(g.src, g.dst)):
        if i in inside and j in inside and not sub.has_edge(i, j):
            sub.add_edge(i, j, edge=e)
    return sub


def staying(g: Graph, inside: set[int]) -> tuple[set[int], nx.DiGraph, set[int]]:
    """The states of ``inside`` from which a maximal path stays in ``inside``; the subgraph;
    and the states on a cycle of it."""
    inside = {n for n in inside if g.status[n] == EXPANDED}
    sub = _subgraph(g, inside)
    on_cycle = set()
    for comp in nx.strongly_connected_components(sub):
        n = next(iter(comp))
        if len(comp) > 1 or sub.has_edge(n, n):
            on_cycle |= comp
    targets = on_cycle | {n for n in inside if ending(g, n) is not None}
    found = set(targets)
    todo = deque(targets)
    while todo:
        n = todo.popleft()
        for m in sub.predecessors(n):
            if m not in found:
                found.add(m)
                todo.append(m)
    return found, sub, on_cycle


def stay_from(g: Graph, start: int, found: set[int], sub: nx.DiGraph, on_cycle: set[int]) -> Stay:
    """The shortest maximal path from ``start`` (in ``found``) inside ``found``: breadth first
    to the nearest state where a path may end or that lies on a cycle (an end preferred)."""
    parent = {start: None}
    todo = deque([start])
    while todo:
        n = todo.popleft()
        end = ending(g, n)
        if end is not None or n in on_cycle:
            path = []
            m = n
            while parent[m] is not None:
                path.append(sub.edges[parent[m], m]["edge"])
                m = parent[m]
            path.reverse()
            if end is not None:
                return Stay(start, n, path, end, [])
            return Stay(start, n, path, CYCLE, _cycle(sub, n, found))
        for m in sub.successors(n):
            if m in found and m not in parent:
                parent[m] = n
                todo.append(m)
    raise ValueError(f"state {start} has no maximal path inside the set")  # staying() guarantees one


def _cycle(sub: nx.DiGraph, n: int, found: set[int]) -> list[int]:
    if sub.has_edge(n, n):
        return [sub.edges[n, n]["edge"]]
    inner = sub.subgraph(found)
    best = None
    for m in inner.successors(n):
        try:
            back = nx.shortest_path(inner, m, n)
        except nx.NetworkXNoPath:
            continue
        if best is None or len(back) + 1 < len(best):
            best = [n] + back
    return [sub.edges[a, b]["edge"] for a, b in zip(best, best[1:])]


def initial_states(g: Graph) -> list[int]:
    return [n for n in range(g.size) if g.parent[n] < 0]


__all__ = ["CYCLE", "IDLE", "STUCK", "Stay", "ending", "initial_states", "stay_from", "staying"]
