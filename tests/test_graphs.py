"""hyauto.lang.graphs (the checker's graph algorithms) against networkx, the reference.

networkx is a dependency of hyauto (the verifier uses it), so it is the independent
truth here: the same answers on random digraphs, and networkx's order where the
checker's messages show an order (topological order).
"""

from __future__ import annotations

import gc
import time

import networkx as nx
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hyauto.lang import graphs


@st.composite
def digraphs(draw):
    n = draw(st.integers(0, 12))
    nodes = [f"n{i}" for i in draw(st.permutations(range(n)))]
    edges = draw(st.lists(st.tuples(st.sampled_from(nodes), st.sampled_from(nodes)), max_size=30)) if nodes else []
    return nodes, edges


def both(nodes, edges):
    ours, ref = graphs.DiGraph(), nx.DiGraph()
    for g in (ours, ref):
        g.add_nodes_from(nodes)
        g.add_edges_from(edges)
    return ours, ref


@given(digraphs())
def test_components_and_reachability_agree_with_networkx(g):
    ours, ref = both(*g)
    assert sorted(map(sorted, graphs.strongly_connected_components(ours))) == \
        sorted(map(sorted, nx.strongly_connected_components(ref)))
    cyclic = [c for c in nx.strongly_connected_components(ref) if len(c) > 1 or ref.has_edge(*[next(iter(c))] * 2)]
    assert sorted(map(sorted, graphs.cyclic_components(ours))) == sorted(map(sorted, cyclic))
    for n in g[0]:
        assert graphs.descendants(ours, n) == nx.descendants(ref, n)
        assert graphs.ancestors(ours, n) == nx.ancestors(ref, n)
        assert sorted(ours.successors(n)) == sorted(ref.successors(n))
    assert list(ours) == list(ref) and len(ours) == len(ref)


@given(digraphs())
def test_topological_order_is_networkx_order(g):
    ours, ref = both(*g)
    if nx.is_directed_acyclic_graph(ref):
        assert graphs.topological_sort(ours) == list(nx.topological_sort(ref))
    else:
        with pytest.raises(ValueError):
            graphs.topological_sort(ours)


@given(digraphs(), st.sets(st.integers(0, 11)))
def test_subgraph_is_the_induced_graph(g, keep_idx):
    nodes, edges = g
    keep = [n for i, n in enumerate(nodes) if i in keep_idx]
    ours, ref = both(nodes, edges)
    sub = ours.subgraph(keep)
    assert list(sub) == [n for n in nodes if n in set(keep)]
    assert {(a, b) for a in sub for b in sub.successors(a)} == set(ref.subgraph(keep).edges)


def test_a_hand_made_graph():
    g = graphs.DiGraph()
    g.add_edges_from([("a", "b"), ("b", "c"), ("c", "a"), ("c", "d"), ("e", "e")])
    g.add_node("f")
    assert sorted(map(sorted, graphs.cyclic_components(g))) == [["a", "b", "c"], ["e"]]
    assert graphs.descendants(g, "a") == {"b", "c", "d"}  # a itself excluded, as in networkx
    assert graphs.ancestors(g, "d") == {"a", "b", "c"}
    assert graphs.topological_sort(g.subgraph(["c", "d", "f"])) == ["c", "f", "d"]


def test_long_chains_need_no_recursion_and_linear_time():
    def chain(n):
        g = graphs.DiGraph()
        g.add_edges_from((i, i + 1) for i in range(n))
        gc.disable()  # (its passes: noise in the times)
        try:
            start = time.process_time()
            assert len(graphs.strongly_connected_components(g)) == n + 1
            assert graphs.topological_sort(g)[:3] == [0, 1, 2]
            assert len(graphs.descendants(g, 0)) == n
            return time.process_time() - start
        finally:
            gc.enable()

    small, large = min(chain(25_000) for _ in range(3)), min(chain(100_000) for _ in range(3))
    assert large < 8 * small  # 4x the nodes: about 4x the time, far from 16x
