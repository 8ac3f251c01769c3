"""The parallel product (hyauto.product) and ``hyauto compose``.

Independent truths used here:

* product sizes counted by hand (the reasoning is in the comments);
* for the philosophers, a brute-force search over who holds which fork, written
  plainly below with no hyauto code;
* the network's own moves (hyauto.compose, tested on its own in test_compose.py): the
  flattened automaton, built into a network of one component, must offer from every
  state the same successors, flows, invariants and goal value as the network;
* algebra: composition is commutative and associative up to renaming product modes,
  and a one-mode automaton without edges is its identity.
"""

from __future__ import annotations

import json
from collections import Counter, deque
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hyauto
from hyauto.cli import main
from hyauto.compose import enabled_moves, fire
from hyauto.errors import HyautoError
from hyauto.lang.printer import format_model
from hyauto.network import Env, State, build_network
from hyauto.product import mode_names, product, product_graph, to_model
from hyauto.render import product_dot
from test_compose import BROADCAST, HANDSHAKE, RECRUIT, SELECT, SEQUENCE

MODELS = Path(__file__).resolve().parent.parent / "models"
DOCS = Path(__file__).resolve().parent.parent / "docs"


def net_of(text: str, params=None):
    return build_network(hyauto.loads(text, params=params))


def named_edges(p) -> Counter:
    names = mode_names(p)
    return Counter((names[e.source], names[e.target]) for e in p.edges)


# ---------------------------------------------------------------------------
# sizes counted by hand

TWO_BY_TWO = """\
channel c
automaton A {
    initial mode A0 {}
    mode A1 {}
    edge A0 -> A1 on c!
    edge A1 -> A0
}
automaton B {
    initial mode B0 {}
    mode B1 {}
    edge B0 -> B1 on c?
    edge B1 -> B0
}
system {
    a: A()
    b: B()
}
"""


def test_two_two_mode_automata_with_a_binary_sync():
    p = product(net_of(TWO_BY_TWO))
    # (A0,B0) -sync-> (A1,B1); from there a goes back (A0,B1) or b does (A1,B0); from
    # (A0,B1) only b's local edge (a's c! has no receiver in B1); from (A1,B0) only a's
    # (b's c? cannot fire alone): 4 modes, 1 + 2 + 1 + 1 = 5 edges.
    assert [p.mode_names(q) for q in p.modes] == [("A0", "B0"), ("A1", "B1"), ("A0", "B1"), ("A1", "B0")]
    assert named_edges(p) == Counter({
        ("A0_B0", "A1_B1"): 1, ("A1_B1", "A0_B1"): 1, ("A1_B1", "A1_B0"): 1,
        ("A0_B1", "A0_B0"): 1, ("A1_B0", "A0_B0"): 1,
    })
    assert [e.kind for e in p.edges] == ["binary", "local", "local", "local", "local"]
    assert not p.truncated and p.exact and p.deadends() == []
    # the receiver declared first: the same 4 modes and 5 edges, tuples the other way round
    q = product(net_of(TWO_BY_TWO.replace("    a: A()\n    b: B()\n", "    b: B()\n    a: A()\n")))
    assert Counter([(u[::-1], v[::-1]) for u, v in named_pairs(q)]) == Counter(named_pairs(p))


def named_pairs(p) -> list[tuple[tuple[str, ...], tuple[str, ...]]]:
    return [(p.mode_names(e.source), p.mode_names(e.target)) for e in p.edges]


def test_constant_false_guards_and_select_values_are_left_out():
    p = product(net_of("""\
automaton A(id in 0..1) {
    discrete int n in 0..3 = 0
    initial mode M {}
    mode Z {}
    edge M -> M select j in 0..3 when j != 2 do n := j
    edge M -> Z when id == 1 and n > 0
    edge M -> Z when false
}
system {
    a: A[2]
}
"""))
    # a[0]: three bindings j = 0, 1, 3 and no edge to Z (id == 1 is false);
    # a[1]: the same three, plus M -> Z guarded by n > 0 (id == 1 folded away).
    first = [e for e in p.edges if e.source == (0, 0)]
    assert [(e.transitions[0].component, e.transitions[0].binding) for e in first] == [
        (0, (0,)), (0, (1,)), (0, (3,)), (1, (0,)), (1, (1,)), (1, (3,)), (1, ()),
    ]
    assert [p.mode_names(q) for q in p.modes] == [("M", "M"), ("M", "Z")]
    flat = format_model(to_model(p))
    assert "do a_1_n := 3" in flat and "when a_1_n > 0\n" in flat
    assert "select" not in flat and "id" not in flat and "when false" not in flat


def test_broadcast_combinations():
    p = product(net_of(BROADCAST))
    # three receivers, each guarded by want[id]: 2^3 combinations from (A,W,W,W), each to
    # its own mode; no edge leaves a mode in B (the sender has no edge there)
    assert len(p.modes) == 9 and len(p.edges) == 8
    guards = {mode_names(p)[e.target]: e.guard for e in p.edges}
    assert str_of(guards["B_H_W_H"]) == "want[0] and not want[1] and want[2]"
    unguarded = product(net_of(BROADCAST.replace("when want[id] ", "")))
    # unguarded receivers are always taken: one combination is left, all three join
    assert [mode_names(unguarded)[e.target] for e in unguarded.edges] == ["B_H_H_H"]
    assert [str_of(a) + " := " + str_of(b) for a, b in unguarded.edges[0].resets] == ["heard := 3"]


def str_of(e) -> str:
    from hyauto.lang.printer import format_expr

    return format_expr(e)


def test_recruiting_combinations_read_the_counter_after_earlier_receivers():
    p = product(net_of(RECRUIT.replace("    v2: Vol(1)\n    v3: Vol(7)\n    v4: Vol(5)\n", "")))
    # v1 (priority 9) goes before v0 (priority 3); four combinations
    by_target = {mode_names(p)[e.target]: e for e in p.edges}
    both = by_target["Done_Joined_Joined"]
    assert str_of(both.guard) == "committed < cap and committed + 1 < cap"
    assert [f"{str_of(a)} := {str_of(b)}" for a, b in both.resets] == [
        "v1_rank := committed", "v0_rank := committed + 1", "committed := committed + 1 + 1",
    ]
    # v0 alone would need v1 to be refused although it comes first at the same counter
    assert "Done_Joined_Idle" not in by_target
    assert str_of(by_target["Done_Idle_Idle"].guard) == "not committed < cap"


def test_leader_exchange_product():
    p = product(build_network(hyauto.load(MODELS / "leader_exchange.ha")))
    # Start,Start: each robot keeps the start edge of its id (the other is constant
    # false); both Leader/Follower orders exchange over swap or arrive over done.
    assert named_edges(p) == Counter({
        ("Start_Start", "Leader_Start"): 1, ("Start_Start", "Start_Follower"): 1,
        ("Leader_Start", "Leader_Follower"): 1, ("Start_Follower", "Leader_Follower"): 1,
        ("Leader_Follower", "Follower_Leader"): 1, ("Follower_Leader", "Leader_Follower"): 1,
        ("Leader_Follower", "Stop_Stop"): 1, ("Follower_Leader", "Stop_Stop"): 1,
    })
    assert sorted(e.edge_kind or "-" for e in p.edges if e.kind == "binary") == ["-", "-", "exchange", "exchange"]
    g = product_graph(p)
    assert g.nodes["Stop", "Stop"]["final"] and g.nodes["Start", "Start"]["urgent"]
    assert p.deadends() == []


# ---------------------------------------------------------------------------
# the philosophers against a brute force


def brute_force(n: int, ordered: bool):
    """Reachable (modes, holders) of the shipped philosophers and their transition count.

    Philosopher modes: 0 Think, 1 holds its first fork, 2 Eat, 3 holds only its second.
    holders[f] is the philosopher holding fork f, or -1."""
    def forks(i):
        left, right = i, (i + 1) % n
        return (right, left) if ordered and i == n - 1 else (left, right)

    start = ((0,) * n, (-1,) * n)
    seen, queue, transitions = {start}, deque([start]), 0
    stuck = []
    while queue:
        modes, holders = queue.popleft()
        succ = []
        for i in range(n):
            first, second = forks(i)
            m, h = list(modes), list(holders)
            if modes[i] == 0 and holders[first] == -1:
                m[i], h[first] = 1, i
            elif modes[i] == 1 and holders[second] == -1:
                m[i], h[second] = 2, i
            elif modes[i] == 2:
                m[i], h[first] = 3, -1
            elif modes[i] == 3:
                m[i], h[second] = 0, -1
            else:
                continue
            succ.append((tuple(m), tuple(h)))
        transitions += len(succ)
        if not succ:
            stuck.append(modes)
        for s in succ:
            if s not in seen:
                seen.add(s)
                queue.append(s)
    return len(seen), transitions, stuck


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("ordered", [False, True])
def test_philosophers_product_is_the_state_graph(n, ordered):
    path = MODELS / ("dining_philosophers_ordered.ha" if ordered else "dining_philosophers.ha")
    p = product(build_network(hyauto.load(path, params={"N": n})))
    states, transitions, stuck = brute_force(n, ordered)
    assert (len(p.modes), len(p.edges)) == (states, transitions)
    dead = [p.mode_names(q) for q in p.deadends()]
    if ordered:
        assert dead == [] and stuck == []
    else:
        assert stuck == [(1,) * n]
        assert dead == [("HasLeft",) * n + ("Taken",) * n]


def test_philosophers_sizes_by_hand():
    # N = 2: philosopher 0 holds nothing, {0}, {0,1} or {1} in Think, HasLeft, Eat,
    # HasRight; philosopher 1 nothing, {1}, {0,1}, {0}.  Of the pairs with disjoint
    # holdings, HasRight/HasRight is unreachable (whoever entered HasRight second
    # would have needed the fork the other one still held): 8 modes.  Edges: 2 from
    # Think/Think, 2 from each one-left-fork mode, 0 from HasLeft/HasLeft, 1 from each
    # of the four with an eater or a HasRight: 10.
    p = product(build_network(hyauto.load(MODELS / "dining_philosophers.ha", params={"N": 2})))
    assert (len(p.modes), len(p.edges)) == (8, 10)
    # ordered, N = 2: both take fork 0 first; 9 modes (Think with anything, HasFirst or
    # HasSecond against Think or each other, Eat/Think both ways) and 12 edges.
    q = product(build_network(hyauto.load(MODELS / "dining_philosophers_ordered.ha", params={"N": 2})))
    assert (len(q.modes), len(q.edges)) == (9, 12)


# ---------------------------------------------------------------------------
# the flattened automaton steps like the network


def flat_pair(net, model_text: bool = True):
    """The product's model as a one-component network, with the maps between the two."""
    p = product(net)
    model = to_model(p)
    if model_text:
        text = format_model(model)
        assert format_model(hyauto.loads(text)) == text  # round-trips through fmt
        model = hyauto.loads(text)
    flat = build_network(model)
    names = mode_names(p)
    fc = flat.components[0]
    mode_index = {q: fc.modes.index(names[q]) for q in p.modes}
    perm = []
    for name in net.names:
        comp, dot, rest = name.partition(".")
        if not dot:
            perm.append(flat.position(name))
            continue
        var, bracket, index = rest.partition("[")
        perm.append(flat.position(f"{fc.name}.{p.flattener.flat[net.component(comp).index][var]}{bracket}{index}"))
    return flat, mode_index, np.array(perm)


def successors(net, s: State):
    out = []
    for m in enabled_moves(net, s):
        f = fire(net, s, m, np.random.default_rng(5))
        out.append((f.state.modes, tuple(f.state.v)))
    return sorted(out)


def flows_at(net, s: State) -> dict[int, float]:
    out = {}
    for c, m in zip(net.components, s.modes):
        env = Env(s.v, s.modes, (), None, c.index)
        for target, rhs, _ in c.flows[m]:
            out[target(env)] = float(rhs(env))
    return out


def invariant_at(net, s: State) -> bool:
    return all(c.invariants[m] is None or bool(c.invariants[m](Env(s.v, s.modes, (), None, c.index)))
               for c, m in zip(net.components, s.modes))


def assert_steps_alike(net, seeds=range(10), steps=25, perturb=True, model_text=True):
    flat, mode_index, perm = flat_pair(net, model_text)
    back = {v: k for k, v in mode_index.items()}
    for seed in seeds:
        rng = np.random.default_rng(seed)
        s = net.initial_state(np.random.default_rng(seed))
        if perturb:
            v = s.v.copy()
            for i, (lo, hi, ty) in enumerate(zip(net.lower, net.upper, net.types)):
                if ty == "bool":
                    v[i] = rng.integers(2)
                elif ty == "int":
                    v[i] = rng.integers(max(lo, -2), min(hi, 4) + 1)
            s = State(s.modes, v)
        for _ in range(steps):
            fv = np.empty(flat.size)
            fv[perm] = s.v
            fs = State((mode_index[s.modes],), fv)
            mine = successors(net, s)
            theirs = sorted((back[m[0]], tuple(np.array(v)[perm])) for m, v in successors(flat, fs))
            assert mine == theirs
            assert {int(perm[i]): x for i, x in flows_at(net, s).items()} == flows_at(flat, fs)
            assert invariant_at(net, s) == invariant_at(flat, fs)
            if net.goal is not None:
                assert bool(net.goal(Env(s.v, s.modes))) == bool(flat.goal(Env(fs.v, fs.modes)))
            if not mine:
                break
            modes, v = mine[rng.integers(len(mine))]
            s = State(modes, np.array(v))


@pytest.mark.parametrize("text", [HANDSHAKE, BROADCAST, SELECT, SEQUENCE], ids=["handshake", "broadcast", "select", "sequence"])
def test_flattened_product_steps_like_the_network(text):
    assert_steps_alike(net_of(text))


@pytest.mark.parametrize("cap", range(6))
def test_flattened_recruiting_takes_the_same_volunteers(cap):
    assert_steps_alike(net_of(RECRUIT, params={"cap": cap}), seeds=range(3), perturb=False)


STRESS = """\
const M = 2
shared int k[M] in -5..30 = 0
shared int t in 0..1 = 0
shared int cnt in -20..20 = 0
broadcast channel offer[M]
channel c
fun load(j) = k[j] + cnt
fun total() = sum j in 0..M - 1: k[j]
automaton Tx {
    discrete int me in 0..1 = 0
    initial mode A {}
    edge A -> A select j in 0..M - 1 when k[j] < 4 on offer[j]! do t := j, k[j] := k[j] + 1, cnt := cnt + 1
    edge A -> A when total() < 6 on offer[t]! do k[t] := k[t] + 2, t := (t + 1) % M
    edge A -> A on c! do k[me] := k[me] - 1, me := (me + 1) % M
}
automaton Rx(p, q) {
    discrete int got in -1..1 = -1
    discrete int arr[M] in -9..40 = 0
    initial mode W {}
    mode H {}
    edge one: W -> H select j in 0..M - 1 when load(j) < 5 and (forall i in 0..M - 1: k[i] >= 0) on offer[j]? do got := j, k[t] := k[t] + 1, arr[t] := k[j], cnt := cnt - 1 priority p
    edge two: W -> H select j in 0..M - 1 when k[j] <= 3 on offer[j]? do got := j, k[j] := load(j), arr[(got + 1) % M] := 5 priority q
    edge back: H -> W when got >= 0 do got := -1
    edge rc: W -> W when t != 1 on c? do arr[t] := arr[t] + k[t], t := 1
}
system {
    tx: Tx()
    r1: Rx(1, 2)
    r2: Rx(2, 2)
}
"""


def test_flattening_is_exact_with_computed_indices_functions_and_several_receive_edges():
    # array elements written at computed indices, a function reading a shared array
    # that an earlier receiver wrote (inlined), quantifiers, and receivers with two
    # receive edges each, whose priorities tie across components
    assert_steps_alike(net_of(STRESS), seeds=range(6), steps=15)


@pytest.mark.parametrize("name", ["leader_exchange.ha", "dining_philosophers.ha", "dining_philosophers_ordered.ha"])
def test_flattened_shipped_models_step_like_the_network(name):
    net = build_network(hyauto.load(MODELS / name, params={"N": 3} if "dining" in name else None))
    assert_steps_alike(net, seeds=range(4), perturb=False)


def test_a_quantified_goal_over_instances_is_translated():
    text = HANDSHAKE.replace("    r: R()\n", "    r: R()\n    goal: exists i in 0..0: x > i and s.Sent\n")
    flat = to_model(product(net_of(text)))
    assert str_of(flat.system.goal) == "exists i in 0..0: x > i and product.Sent_Got"
    arrays = to_model(product(net_of(BROADCAST.replace("    rx: Rx[3]\n", "    rx: Rx[3]\n    goal: forall i in 0..2: rx[i].H or want[i]\n"))))
    goal = str_of(arrays.system.goal)
    assert goal.startswith("forall i in 0..2: (if i == 0 then product.B_H_W_W or ")
    assert_steps_alike(net_of(BROADCAST.replace("    rx: Rx[3]\n", "    rx: Rx[3]\n    goal: forall i in 0..2: rx[i].H or want[i]\n")))


# ---------------------------------------------------------------------------
# the rewriting underneath (hyauto.model.rewrite)


def parse(text: str):
    from hyauto.lang.parser import parse_tree
    from hyauto.lang.syntax import to_expr

    return to_expr(parse_tree(text, "<e>", start="expr"), "<e>", text)


def rewriter():
    from hyauto.model.rewrite import Rewriter

    model = hyauto.loads("const N = 3\nparam ready = true\nshared int k[N] = 0\nfun first() = k[0]\n")
    return Rewriter({"N": 3, "ready": True}, {f.name: f for f in model.functions})


def test_substitution_renames_a_bound_variable_that_would_capture():
    from hyauto.model.rewrite import substitute

    e = substitute(parse("sum j in 0..2: k[j] + x"), {"x": parse("j")})
    assert str_of(e) == "sum j_1 in 0..2: k[j_1] + j"


def test_reading_after_writes_at_computed_and_constant_indices():
    rw = rewriter()
    writes = ((parse("k[t]"), parse("5")), (parse("x"), parse("x + 1")))
    # k[0] may or may not be the element written; k[t] is; x is
    assert str_of(rw.after(parse("k[0] + k[t] + x"), writes)) == "(if 0 == t then 5 else k[0]) + 5 + (x + 1)"
    # a function reading a written variable is inlined; literal arithmetic folds
    assert str_of(rw.after(parse("first() + 1"), ((parse("k[0]"), parse("7")),))) == "8"
    # under a quantifier whose variable the written value reads, the variable is renamed
    assert str_of(rw.after(parse("sum j in 0..2: k[j] + x"), ((parse("x"), parse("j")),))) == \
        "sum j_1 in 0..2: k[j_1] + j"
    # constant parts: a bool param and constant comparisons fold, named constants stay
    assert str_of(rw.simplify(parse("ready and N - 1 > 1 and x < N"))) == "x < N"


def test_sequential_assignments_keep_the_later_write_last():
    rw = rewriter()
    first = ((parse("k[t]"), parse("1")), (parse("k[0]"), parse("2")))
    # k[t] is written again: the first write goes, the new one comes last, so that when
    # t == 0 at run time the later write still wins over k[0] := 2
    out = rw.seq(first, ((parse("k[t]"), parse("k[0] + 3")),))
    assert [f"{str_of(a)} := {str_of(b)}" for a, b in out] == ["k[0] := 2", "k[t] := 5"]


# ---------------------------------------------------------------------------
# honest limits


STATE_PRIORITY = """\
shared int n in 0..9 = 0
broadcast channel b
automaton Tx {
    initial mode A {}
    mode B {}
    edge A -> B on b!
}
automaton Rx {
    discrete int u in 0..9 = 0
    initial mode W {}
    mode H {}
    edge W -> H on b? do n := n + 1, u := n priority u
}
system {
    tx: Tx()
    r: Rx[2]
}
"""


def test_state_dependent_receiver_order_is_kept_for_the_graph_but_not_flattened():
    p = product(net_of(STATE_PRIORITY))
    # two receivers, each in or out: 4 combinations, kept as "may" edges
    assert len(p.edges) == 4 and not p.exact
    assert p.notes == ["the order of the receivers of 'b' depends on the state "
                       "(priority of r[0]'s edge W->H is not constant)"]
    with pytest.raises(HyautoError, match="cannot be flattened exactly"):
        to_model(p)


def test_a_random_draw_read_by_a_later_receiver_is_not_flattened():
    p = product(net_of("""\
shared real x = 0
shared real y = 0
channel c
automaton S {
    initial mode A {}
    edge A -> A on c! do x := uniform(0, 1)
}
automaton R {
    initial mode A {}
    edge A -> A on c? do y := x
}
system {
    s: S()
    r: R()
}
"""))
    assert p.notes == ["a later update reads 'x', which an earlier one draws at random"]
    with pytest.raises(HyautoError, match="reads 'x'"):
        to_model(p)


def test_two_flows_on_one_shared_variable_are_an_error():
    p = product(net_of("""\
shared continuous x = 0
automaton F {
    initial mode M {
        flow x' = 1
    }
}
system {
    a: F()
    b: F()
}
"""))
    with pytest.raises(HyautoError, match="a and b both give a flow to the shared variable 'x'"):
        to_model(p)


def test_caps_truncate_honestly():
    net = build_network(hyauto.load(MODELS / "dining_philosophers.ha", params={"N": 3}))
    p = product(net, max_modes=5)
    assert p.truncated and len(p.modes) == 5 and p.reason == "the cap of 5 product modes was reached"
    assert p.deadends() == [] and p.incomplete
    with pytest.raises(HyautoError, match="truncated"):
        to_model(p)
    q = product(net, max_edges=3)
    assert q.truncated and len(q.edges) == 3 and q.reason.startswith("the cap of 3 product edges was reached")
    assert q.reason.endswith(": 3 edges kept)")
    assert len(product(net).modes) == 26


# ---------------------------------------------------------------------------
# algebra (hypothesis)

SYNCS = [None, "c!", "c?", "c!", "c?", "d!", "d?"]


@st.composite
def automata(draw, syncs):
    n_modes = draw(st.integers(1, 3))
    edges = draw(st.lists(st.tuples(st.integers(0, n_modes - 1), st.integers(0, n_modes - 1),
                                    st.sampled_from(syncs), st.sampled_from([None, "false", "x > 0"]),
                                    st.booleans()), max_size=4))
    return n_modes, edges


def network_text(autos, order=None, extra="") -> str:
    """A model with one template and one instance per automaton; priorities all distinct."""
    lines = ["shared int x = 0", "channel c", "channel d", "broadcast channel b"]
    prio = 0
    for k, (n_modes, edges) in enumerate(autos):
        lines.append(f"automaton T{k} {{")
        lines += [f"    {'initial ' if m == 0 else ''}mode M{m} {{}}" for m in range(n_modes)]
        for src, dst, sync, guard, bump in edges:
            prio += 1
            parts = [f"edge M{src} -> M{dst}"]
            parts += [f"when {guard}"] if guard else []
            parts += [f"on {sync}"] if sync else []
            parts += ["do x := x + 1"] if bump else []
            lines.append("    " + " ".join(parts + [f"priority {prio}"]))
        lines.append("}")
    lines.append(extra)
    lines.append("system {")
    lines += [f"    i{k}: T{k}()" for k in (order if order is not None else range(len(autos)))]
    lines.append("}")
    return "\n".join(lines) + "\n"


def graph_of(text: str, **kw):
    p = product(net_of(text), **kw)
    return p, {p.mode_names(q) for q in p.modes}, Counter((p.mode_names(e.source), p.mode_names(e.target)) for e in p.edges)


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(st.lists(automata(SYNCS + ["b!", "b?"]), min_size=2, max_size=3), st.data())
def test_composition_is_commutative(autos, data):
    order = data.draw(st.permutations(range(len(autos))))
    _, modes, edges = graph_of(network_text(autos))
    _, modes2, edges2 = graph_of(network_text(autos, order))

    def perm(t):  # the second network's tuple, component k at position order.index(k)
        return tuple(t[order.index(k)] for k in range(len(autos)))

    assert {perm(t) for t in modes2} == modes
    assert Counter({(perm(u), perm(v)): n for (u, v), n in edges2.items()}) == edges


def regroup(text: str, group: list[str]):
    """Flatten the instances ``group`` of the model into one automaton, keeping the rest."""
    p = product(net_of(text), instances=group)
    model = to_model(p)
    out = format_model(model)
    inverse = {name: p.mode_names(q) for q, name in mode_names(p).items()}
    return out, inverse


@SETTINGS
@given(st.lists(automata(SYNCS), min_size=3, max_size=3))
def test_composition_is_associative(autos):
    text = network_text(autos)
    _, modes, edges = graph_of(text)
    # (i0 || i1) || i2: the flattened pair is the first component
    left, inv = regroup(text, ["i0", "i1"])
    _, lmodes, ledges = graph_of(left)

    def flat_left(t):
        return (*inv[t[0]], t[1])

    assert {flat_left(t) for t in lmodes} == modes
    assert Counter({(flat_left(u), flat_left(v)): n for (u, v), n in ledges.items()}) == edges
    # i0 || (i1 || i2)
    right, inv2 = regroup(text, ["i1", "i2"])
    _, rmodes, redges = graph_of(right)

    def flat_right(t):
        return (t[0], *inv2[t[1]])

    assert {flat_right(t) for t in rmodes} == modes
    assert Counter({(flat_right(u), flat_right(v)): n for (u, v), n in redges.items()}) == edges


@SETTINGS
@given(st.lists(automata(SYNCS + ["b!", "b?"]), min_size=1, max_size=3))
def test_a_one_mode_automaton_without_edges_is_the_identity(autos):
    text = network_text(autos)
    _, modes, edges = graph_of(text)
    with_idle = text.replace("system {\n", "system {\n    idle: Idle()\n").replace(
        "\nsystem {", "automaton Idle {\n    initial mode Only {}\n}\nsystem {")
    _, imodes, iedges = graph_of(with_idle)
    assert {t[1:] for t in imodes} == modes and all(t[0] == "Only" for t in imodes)
    assert Counter({(u[1:], v[1:]): n for (u, v), n in iedges.items()}) == edges


@SETTINGS
@given(st.lists(automata(SYNCS + ["b!", "b?"]), min_size=1, max_size=3))
def test_every_flattened_product_checks_and_round_trips(autos):
    model = to_model(product(net_of(network_text(autos))))
    text = format_model(model)
    assert format_model(hyauto.loads(text)) == text


def test_a_broadcast_crossing_a_partial_product_is_refused():
    text = network_text([(1, [(0, 0, "b!", None, False)]), (1, [(0, 0, "b?", None, False)]),
                         (1, [(0, 0, "b?", None, False)])])
    with pytest.raises(HyautoError, match="share broadcast channel 'b' with components outside"):
        product(net_of(text), instances=["i0", "i1"])
    with pytest.raises(HyautoError, match="no instance 'nope'"):
        product(net_of(text), instances=["nope"])


# ---------------------------------------------------------------------------
# the command line and the drawing


def test_compose_cli_writes_a_model_that_checks(tmp_path, capsys):
    out = tmp_path / "p.ha"
    assert main(["compose", str(MODELS / "dining_philosophers.ha"), "--param", "N=3", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "product of 6 components: 26 modes, 51 edges" in printed
    assert "1 mode without outgoing edges (not final): HasLeft_HasLeft_HasLeft_Taken_Taken_Taken" in printed
    assert main(["check", str(out)]) == 0
    assert main(["fmt", "--check", str(out)]) == 0
    text = out.read_text()
    assert "const N = 3" in text and "param" not in text and "channel" not in text


def test_compose_cli_json_truncation_and_errors(tmp_path, capsys):
    model = str(MODELS / "dining_philosophers_ordered.ha")
    assert main(["compose", model, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["modes"], data["edges"], data["truncated"], data["deadends"], data["output"]) == (243, 810, False, [], None)
    out = tmp_path / "t.ha"
    assert main(["compose", model, "--max-modes", "20", "-o", str(out), "--json"]) == 3
    data = json.loads(capsys.readouterr().out)
    assert data["truncated"] and data["modes"] == 20 and data["output"] is None and not out.exists()
    assert main(["compose", model, "--param", "M=3"]) == 2
    assert "unknown parameter 'M'" in capsys.readouterr().err


def test_render_product_marks_the_deadlock(tmp_path, capsys):
    out = tmp_path / "p.dot"
    assert main(["render", str(MODELS / "dining_philosophers.ha"), "--param", "N=2", "--product", "-o", str(out)]) == 0
    dot = out.read_text()
    assert 'HasLeft_HasLeft_Taken_Taken [label="HasLeft, HasLeft, Taken, Taken" color=red' in dot
    assert "Think_Think_Free_Free -> HasLeft_Think_Taken_Free" in dot
    assert dot.count(" -> ") == 10 + 1  # the edges and the entry arrow
    p = product(build_network(hyauto.load(MODELS / "dining_philosophers.ha", params={"N": 2})), max_modes=3)
    assert "style=\"rounded,dashed\"" in product_dot(product_graph(p))
    assert main(["render", str(MODELS / "dining_philosophers.ha"), "--product", "--automaton", "Fork",
                 "-o", str(out)]) == 2


# ---------------------------------------------------------------------------
# docs/semantics.md: each ```ha compose block is followed by the output of hyauto compose


def doc_examples():
    blocks, info, body = [], None, []
    for line in (DOCS / "semantics.md").read_text(encoding="utf-8").splitlines():
        if info is None and line.startswith("```"):
            info, body = line[3:].strip(), []
        elif info is not None and line.startswith("```"):
            blocks.append((info, "\n".join(body) + "\n"))
            info = None
        elif info is not None:
            body.append(line)
    return [(text, blocks[i + 1][1]) for i, (tag, text) in enumerate(blocks) if tag == "ha compose"]


def test_semantics_doc_has_compose_examples():
    assert len(doc_examples()) >= 3


@pytest.mark.parametrize("model, expected", doc_examples())
def test_semantics_doc_compose_examples(model, expected, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("model.ha").write_text(model)
    assert main(["compose", "model.ha", "-o", "flat.ha"]) == 0
    flat = Path("flat.ha").read_text()
    printed = capsys.readouterr().out
    assert f"$ hyauto compose model.ha -o flat.ha\n{printed}$ cat flat.ha\n{flat}" == expected

