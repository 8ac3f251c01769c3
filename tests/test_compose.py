"""The move semantics of hyauto.compose on small networks whose outcomes are worked out by hand.

Each network is a few lines of .ha; the comment above each assertion gives the
reasoning that produced the expected value.
"""

from __future__ import annotations

import numpy as np
import pytest

import hyauto
from hyauto.compose import describe, enabled_moves, fire, move_priority
from hyauto.network import State, build_network, read


def net_of(text: str, params=None):
    return build_network(hyauto.loads(text, params=params))


def at(net, modes: dict[str, str] | None = None, **values) -> State:
    """The initial state with some components' modes and some variables replaced."""
    s = net.initial_state(np.random.default_rng(0))
    mode_of = list(s.modes)
    for comp, mode in (modes or {}).items():
        c = net.component(comp)
        mode_of[c.index] = c.modes.index(mode)
    v = s.v.copy()
    for name, value in values.items():
        v[net.position(name.replace("__", "."))] = value
    return State(tuple(mode_of), v)


def show(net, moves) -> list[tuple]:
    """Moves as (kind, "component.edge", partner or None, select binding of the last transition)."""
    out = []
    for m in moves:
        first = describe(net, m.first)
        partner = describe(net, m.partner) if m.partner is not None else None
        out.append((
            m.kind,
            f"{first['component']}.{first['edge']}",
            f"{partner['component']}.{partner['edge']}" if partner else None,
            (partner or first)["binding"],
        ))
    return out


def taken(net, fired) -> list[str]:
    return [f"{describe(net, t)['component']}.{describe(net, t)['edge']}" for t in fired.transitions]


HANDSHAKE = """\
shared int x in 0..10 = 0
channel c
automaton S {
    initial mode Idle {}
    mode Sent {}
    edge go: Idle -> Sent when x >= 1 on c!
    edge tick: Idle -> Idle when x < 3 do x := x + 1
}
automaton R {
    initial mode Wait {}
    mode Got {}
    mode Off {}
    edge recv: Wait -> Got when x <= 2 on c?
    edge off: Wait -> Off when x == 0
    edge back: Off -> Wait
}
system {
    s: S()
    r: R()
}
"""


def test_enabled_moves_interleave_local_edges_and_pair_binary_syncs():
    net = net_of(HANDSHAKE)
    # x = 0: go's guard x >= 1 fails; tick (0 < 3) and off (x == 0) are local.
    assert show(net, enabled_moves(net, at(net, x=0))) == [
        ("local", "s.tick", None, {}),
        ("local", "r.off", None, {}),
    ]
    # x = 1: go pairs with recv (1 <= 2); components in order, edges in declaration order.
    assert show(net, enabled_moves(net, at(net, x=1))) == [
        ("binary", "s.go", "r.recv", {}),
        ("local", "s.tick", None, {}),
    ]


def test_a_binary_sender_without_a_partner_is_not_enabled():
    net = net_of(HANDSHAKE)
    # r is in Off, which has no c? edge: go's guard holds but nobody receives.
    assert show(net, enabled_moves(net, at(net, {"r": "Off"}, x=1))) == [
        ("local", "s.tick", None, {}),
        ("local", "r.back", None, {}),
    ]
    # x = 3: the receiver's guard x <= 2 fails, and tick's x < 3 too: nothing moves.
    assert enabled_moves(net, at(net, x=3)) == []


def test_firing_a_handshake_moves_both_components():
    net = net_of(HANDSHAKE)
    (move, _) = enabled_moves(net, at(net, x=1))
    fired = fire(net, at(net, x=1), move)
    assert [net.components[i].modes[m] for i, m in enumerate(fired.state.modes)] == ["Sent", "Got"]
    assert taken(net, fired) == ["s.go", "r.recv"]
    assert fired.random_draws is False


BROADCAST = """\
shared bool want[3] = false
shared int heard in 0..3 = 0
broadcast channel b
automaton Tx {
    initial mode A {}
    mode B {}
    edge send: A -> B on b! do heard := 0
}
automaton Rx(id in 0..2) {
    initial mode W {}
    mode H {}
    edge hear: W -> H when want[id] on b? do heard := heard + 1
}
system {
    tx: Tx()
    rx: Rx[3]
}
"""


@pytest.mark.parametrize(
    ("want", "receivers"),
    [
        ((0, 0, 0), []),  # nobody listens: the sender is never blocked
        ((0, 1, 0), ["rx[1]"]),
        ((1, 0, 1), ["rx[0]", "rx[2]"]),  # equal priorities: component order
        ((1, 1, 1), ["rx[0]", "rx[1]", "rx[2]"]),
    ],
)
def test_broadcast_with_zero_one_and_several_receivers(want, receivers):
    net = net_of(BROADCAST)
    s = at(net, **{f"want[{i}]": w for i, w in enumerate(want)})
    moves = enabled_moves(net, s)
    assert show(net, moves) == [("broadcast", "tx.send", None, {})]
    fired = fire(net, s, moves[0])
    assert taken(net, fired) == ["tx.send"] + [f"{r}.hear" for r in receivers]
    assert read(net, fired.state, "heard") == len(receivers)
    modes = ["H" if f"rx[{i}]" in receivers else "W" for i in range(3)]
    assert [net.components[i + 1].modes[m] for i, m in enumerate(fired.state.modes[1:])] == modes


SELECT = """\
channel offer[3]
automaton Leader(obj in 0..2) {
    initial mode L {}
    mode Done {}
    edge give: L -> Done on offer[obj]!
}
automaton F {
    discrete int t in -1..2 = -1
    initial mode E {}
    mode Ap {}
    edge take: E -> Ap select j in 0..2 when j != 1 on offer[j]? do t := j
}
system {
    a: Leader(obj = 2)
    b: Leader(obj = 1)
    c: Leader(obj = 0)
    f: F()
}
"""


def test_select_over_a_channel_array_binds_the_receivers_index():
    net = net_of(SELECT)
    s = net.initial_state()
    # a offers on offer[2], c on offer[0]; b's offer[1] finds no binding with j != 1.
    assert show(net, enabled_moves(net, s)) == [
        ("binary", "a.give", "f.take", {"j": 2}),
        ("binary", "c.give", "f.take", {"j": 0}),
    ]
    fired = fire(net, s, enabled_moves(net, s)[0])
    assert read(net, fired.state, "f.t") == 2


def test_select_on_a_broadcast_array_reaches_only_the_matching_index():
    net = net_of(SELECT.replace("channel offer[3]", "broadcast channel offer[3]"))
    s = net.initial_state()
    moves = enabled_moves(net, s)
    assert show(net, moves) == [("broadcast", f"{n}.give", None, {}) for n in "abc"]
    assert [taken(net, fire(net, s, m)) for m in moves] == [["a.give", "f.take"], ["b.give"], ["c.give", "f.take"]]
    assert read(net, fire(net, s, moves[2]).state, "f.t") == 0


RECRUIT = """\
param cap = 2
shared int committed in 0..5 = 0
broadcast channel offer
automaton Leader {
    initial mode Offer {}
    mode Done {}
    edge call: Offer -> Done on offer!
}
automaton Vol(p) {
    discrete int rank in -1..5 = -1
    initial mode Idle {}
    mode Joined {}
    edge join: Idle -> Joined when committed < cap on offer? do rank := committed, committed := committed + 1 priority p
}
system {
    leader: Leader()
    v0: Vol(3)
    v1: Vol(9)
    v2: Vol(1)
    v3: Vol(7)
    v4: Vol(5)
}
"""


@pytest.mark.parametrize(
    ("cap", "ranks"),
    [
        # priorities 3, 9, 1, 7, 5: order v1, v3, v4, v0, v2
        (0, {}),
        (1, {"v1": 0}),
        (2, {"v1": 0, "v3": 1}),
        (4, {"v1": 0, "v3": 1, "v4": 2, "v0": 3}),
        (5, {"v1": 0, "v3": 1, "v4": 2, "v0": 3, "v2": 4}),
    ],
)
def test_ordered_receivers_recruit_exactly_k_of_n_by_priority(cap, ranks):
    net = net_of(RECRUIT, params={"cap": cap})
    s = net.initial_state()
    (move,) = enabled_moves(net, s)
    fired = fire(net, s, move)
    assert read(net, fired.state, "committed") == len(ranks)
    got = {f"v{i}": read(net, fired.state, f"v{i}.rank") for i in range(5) if read(net, fired.state, f"v{i}.rank") >= 0}
    assert got == ranks
    # the transitions are listed in update order: sender, then receivers by priority
    assert taken(net, fired) == ["leader.call"] + [f"{v}.join" for v in sorted(ranks, key=ranks.get)]


def test_equal_receiver_priorities_are_taken_in_component_order():
    text = RECRUIT.replace("Vol(3)", "Vol(5)").replace("Vol(9)", "Vol(1)").replace("Vol(7)", "Vol(1)")
    net = net_of(text, params={"cap": 2})
    s = net.initial_state()
    fired = fire(net, s, enabled_moves(net, s)[0])
    # priorities 5, 1, 1, 1, 5: v0 and v4 tie at 5, v0 comes first
    assert taken(net, fired) == ["leader.call", "v0.join", "v4.join"]


def test_one_edge_per_receiving_component_highest_priority_then_declaration_order():
    text = """\
shared int got in 0..99 = 0
broadcast channel b
automaton Tx {
    initial mode A {}
    edge A -> A on b!
}
automaton Rx(p1, p2) {
    initial mode W {}
    edge one: W -> W on b? do got := got + 1 priority p1
    edge two: W -> W on b? do got := got + 10 priority p2
}
system {
    tx: Tx()
    low_first: Rx(1, 2)
    tie: Rx(4, 4)
}
"""
    net = net_of(text)
    s = net.initial_state()
    fired = fire(net, s, enabled_moves(net, s)[0])
    # tie's edges have priority 4 (declaration order: one), low_first's best is two (2)
    assert taken(net, fired) == ["tx.A->A", "tie.one", "low_first.two"]
    assert read(net, fired.state, "got") == 11


SEQUENCE = """\
shared int x = 0
shared int y = 0
channel c
broadcast channel b
automaton S {
    initial mode A {}
    mode B {}
    edge pair: A -> B on c! do x := 5
    edge all: A -> B on b! do x := 5
}
automaton R {
    initial mode A {}
    mode B {}
    edge pre: A -> B when x == 0 on c? do y := x, x := x + 1
    edge post: A -> B when x == 5 on b? do y := x, x := x + 1
}
system {
    s: S()
    r: R()
}
"""


def test_sender_resets_come_before_receiver_resets():
    net = net_of(SEQUENCE)
    s = net.initial_state()
    moves = {m.first.edge: m for m in enabled_moves(net, s)}
    # binary: the receiver's guard reads the pre-state (x == 0), its resets the state
    # after the sender's (x = 5): y := 5, x := 6
    binary = fire(net, s, moves[0])
    assert (read(net, binary.state, "x"), read(net, binary.state, "y")) == (6, 5)
    # broadcast: the receiver's guard is evaluated after the sender's update (x == 5)
    broadcast = fire(net, s, moves[1])
    assert taken(net, broadcast) == ["s.all", "r.post"]
    assert (read(net, broadcast.state, "x"), read(net, broadcast.state, "y")) == (6, 5)


def test_resets_of_one_edge_read_the_pre_state():
    net = net_of("""\
automaton T {
    discrete int p = 1, q = 2, i in 0..1 = 0
    discrete int arr[2] = 0
    initial mode M {}
    edge swap: M -> M do p := q, q := p, i := 1, arr[i] := 7
}
system {
    t: T()
}
""")
    s = net.initial_state()
    (move,) = enabled_moves(net, s)
    after = fire(net, s, move).state
    # p and q swap; arr[i] uses i's old value 0
    assert [read(net, after, f"t.{n}") for n in ("p", "q", "i", "arr[0]", "arr[1]")] == [2, 1, 1, 7, 0]


def test_random_draws_are_reported_and_come_from_the_given_generator():
    net = net_of("""\
automaton T {
    continuous x = 0
    initial mode M {}
    edge M -> M when x >= 0 do x := uniform(0, 1)
}
system {
    t: T()
}
""")
    s = net.initial_state()
    (move,) = enabled_moves(net, s)
    fired = fire(net, s, move, np.random.default_rng(3))
    assert fired.random_draws is True
    assert read(net, fired.state, "t.x") == np.random.default_rng(3).uniform(0, 1)


def test_move_priority_is_the_priority_of_the_local_edge_or_the_sender():
    net = net_of("""\
channel c
automaton S(p) {
    initial mode A {}
    edge A -> A on c! priority p
    edge A -> A priority 2 * p
}
automaton R {
    initial mode A {}
    edge A -> A on c? priority 100
}
system {
    s: S(3)
    r: R()
}
""")
    s = net.initial_state()
    assert [move_priority(net, s, m) for m in enabled_moves(net, s)] == [3.0, 6.0]
