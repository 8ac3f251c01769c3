"""The few directed-graph algorithms the checker needs, over names.

The checker orders consts by dependency, finds recursive functions and unreachable
modes.  networkx does all of that but takes longer to import (about 0.15 s) than
``hyauto check`` of a model should take; these are the textbook linear-time
algorithms, iterative (a chain of 200,000 consts is no deeper a recursion than one),
with networkx's orders where an order shows in a message.
"""

from __future__ import annotations

from typing import Hashable, Iterable, Iterator


class DiGraph:
    """Nodes in insertion order, each with its successors in insertion order."""

    def __init__(self) -> None:
        self._succ: dict[Hashable, dict[Hashable, None]] = {}
        self._pred: dict[Hashable, dict[Hashable, None]] = {}

    def add_node(self, n: Hashable) -> None:
        if n not in self._succ:
            self._succ[n] = {}
            self._pred[n] = {}

    def add_nodes_from(self, nodes: Iterable[Hashable]) -> None:
        for n in nodes:
            self.add_node(n)

    def add_edge(self, a: Hashable, b: Hashable) -> None:
        self.add_node(a)
        self.add_node(b)
        self._succ[a][b] = None
        self._pred[b][a] = None

    def add_edges_from(self, edges: Iterable[tuple[Hashable, Hashable]]) -> None:
        for a, b in edges:
            self.add_edge(a, b)

    def has_edge(self, a: Hashable, b: Hashable) -> bool:
        return b in self._succ.get(a, ())

    def successors(self, n: Hashable) -> Iterator[Hashable]:
        return iter(self._succ[n])

    def predecessors(self, n: Hashable) -> Iterator[Hashable]:
        return iter(self._pred[n])

    def subgraph(self, nodes: Iterable[Hashable]) -> DiGraph:
        """The graph induced by ``nodes`` (in this graph's order)."""
        keep = set(nodes)
        sub = DiGraph()
        sub.add_nodes_from(n for n in self if n in keep)
        sub.add_edges_from((n, m) for n in sub for m in self.successors(n) if m in keep)
        return sub

    def __iter__(self) -> Iterator[Hashable]:
        return iter(self._succ)

    def __contains__(self, n: Hashable) -> bool:
        return n in self._succ

    def __len__(self) -> int:
        return len(self._succ)


def topological_sort(g: DiGraph) -> list[Hashable]:
    """The nodes, each after its predecessors: Kahn's algorithm generation by generation,
    in insertion order (networkx's order).  A cycle is a ValueError."""
    indegree = dict.fromkeys(g, 0)
    for n in g:
        for m in g.successors(n):
            indegree[m] += 1
    generation = [n for n, d in indegree.items() if d == 0]
    order: list[Hashable] = []
    while generation:
        order.extend(generation)
        following = []
        for n in generation:
            for m in g.successors(n):
                indegree[m] -= 1
                if indegree[m] == 0:
                    following.append(m)
        generation = following
    if len(order) != len(g):
        raise ValueError("the graph has a cycle")
    return order


def strongly_connected_components(g: DiGraph) -> list[set[Hashable]]:
    """Tarjan's algorithm without recursion; components in the order they complete."""
    index: dict[Hashable, int] = {}
    low: dict[Hashable, int] = {}
    on_stack: set[Hashable] = set()
    stack: list[Hashable] = []
    components: list[set[Hashable]] = []
    for root in g:
        if root in index:
            continue
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        work = [(root, g.successors(root))]
        while work:
            node, succ = work[-1]
            for m in succ:
                if m not in index:
                    index[m] = low[m] = len(index)
                    stack.append(m)
                    on_stack.add(m)
                    work.append((m, g.successors(m)))
                    break
                if m in on_stack:
                    low[node] = min(low[node], index[m])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    comp = set()
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        comp.add(m)
                        if m == node:
                            break
                    components.append(comp)
    return components


def cyclic_components(g: DiGraph) -> list[set[Hashable]]:
    """The strongly connected components that hold a cycle (a self-loop included)."""
    return [c for c in strongly_connected_components(g) if len(c) > 1 or g.has_edge(next(iter(c)), next(iter(c)))]


def descendants(g: DiGraph, source: Hashable) -> set[Hashable]:
    """The nodes reachable from ``source``, ``source`` itself excluded (as in networkx)."""
    return _reach(source, g.successors)


def ancestors(g: DiGraph, target: Hashable) -> set[Hashable]:
    """The nodes from which ``target`` is reachable, ``target`` itself excluded."""
    return _reach(target, g.predecessors)


def _reach(start: Hashable, step) -> set[Hashable]:
    seen = {start}
    todo = [start]
    while todo:
        for m in step(todo.pop()):
            if m not in seen:
                seen.add(m)
                todo.append(m)
    seen.discard(start)
    return seen
