"""The invariant rule (UPPAAL's), decided once in ``hyauto.compose``: a move whose
post-state violates an invariant of any component is not enabled.  The simulator and the
verifier both take it from there and agree (issue #21, item 2)."""

from __future__ import annotations

import numpy as np
import pytest

import hyauto
from hyauto import compose
from hyauto.lang.load import analyse
from hyauto.network import State, build_network
from hyauto.sim import events as X
from hyauto.verify.search import deadlock_search

# S (c <= 1) -> T (c <= -1) at c >= 1, then T -> final U: T can never be entered
TARGET = """
automaton A {
    clock c = 0
    initial mode S { invariant c <= 1 }
    mode T { invariant c <= BOUND }
    final mode U {}
    edge S -> T when c >= 1
    edge T -> U
}
system { a: A() }
"""


def _net(text: str):
    return build_network(hyauto.loads(text, "m.ha"))


def test_a_move_into_a_violated_target_invariant_is_not_admitted():
    net = _net(TARGET.replace("BOUND", "-1"))
    at_one = State((0,), np.array([1.0]))
    (move,) = compose.enabled_moves(net, at_one)  # its guard holds ...
    fired = compose.fire(net, at_one, move)
    assert compose.landing(net, at_one, fired) == 0  # ... but a's invariant fails after it
    assert compose.admit(net, at_one, move) is None


def test_the_target_invariant_is_read_with_the_simulators_slack():
    net = _net(TARGET.replace("BOUND", "1"))
    # the simulator locates c >= 1 up to 1e-9 relative beyond 1: T's c <= 1 still holds there
    assert compose.SLACK == X.SLACK
    just_past = State((0,), np.array([1.0 + 0.5e-9]))
    (move,) = compose.enabled_moves(net, just_past)
    assert compose.admit(net, just_past, move) is not None
    beyond = State((0,), np.array([1.0 + 2e-9]))
    assert compose.admit(net, beyond, move) is None


def test_simulator_and_deadlock_agree_on_a_target_invariant():
    text = TARGET.replace("BOUND", "-1")
    tr = hyauto.simulate(hyauto.loads(text, "m.ha"), t_end=5)
    # S is left at c = 1 + slack: T cannot be entered, so time locks (it used to complete via T)
    assert tr.status == "time-lock"
    assert tr.t_final == pytest.approx(1.0, abs=2e-9)
    assert tr.events == []
    assert "no edge is enabled (a.S->T would violate the invariant of a in T)" in tr.reason
    r = deadlock_search(_net(text)).report
    assert (r.verdict, r.kind, r.confirmed) == ("found", "time-lock", True)
    assert r.end_state["modes"] == {"a": "S"}


def test_with_a_satisfiable_target_both_complete():
    text = TARGET.replace("BOUND", "1")
    tr = hyauto.simulate(hyauto.loads(text, "m.ha"), t_end=5)
    assert tr.status == "completed"
    assert [e.target for e in tr.events] == ["T", "U"]
    assert tr.event_times("a") == pytest.approx([1.0, 1.0], rel=1e-8)
    assert deadlock_search(_net(text)).report.verdict == "free"


def test_a_shared_variable_written_by_one_component_is_checked_against_anothers_invariant():
    # b's invariant n <= 1 holds while a is idle; a's step to n = 2 would violate it
    text = """
shared int n in 0..3 = 0
automaton A {
    initial mode Idle {}
    final mode Done {}
    edge one: Idle -> Idle when n == 0 do n := 1
    edge two: Idle -> Done when n == 1 do n := 2
}
automaton B {
    initial final mode Watch { invariant n <= 1 }
}
system { a: A()  b: B() }
"""
    tr = hyauto.simulate(hyauto.loads(text, "m.ha"), t_end=5)
    assert tr.status == "deadlock"
    assert [e.edge for e in tr.events] == ["one"]
    r = deadlock_search(_net(text)).report
    assert (r.verdict, r.kind) == ("found", "deadlock")
    assert r.end_state["values"]["n"] == 1


def test_a_random_draw_that_breaks_the_target_invariant_is_refused_and_another_move_fires():
    # go draws x in 0..9 and lands only with x <= 4; stay (lower priority) always lands.
    # Over seeds the simulator takes go exactly when its draw is at most 4.
    text = """
automaton A {
    discrete int x in 0..9 = 0
    initial mode S {}
    final mode T { invariant x <= 4 }
    final mode W {}
    edge go: S -> T do x := randint(0, 9) priority 1
    edge stay: S -> W
}
system { a: A() }
"""
    model = hyauto.loads(text, "m.ha")
    seen = set()
    for seed in range(30):
        tr = hyauto.simulate(model, t_end=1, seed=seed)
        assert tr.status == "completed"
        (event,) = tr.events
        seen.add(event.edge)
        if event.edge == "go":
            assert tr.values("a.x")[-1] <= 4
    assert seen == {"go", "stay"}


EMPTY = """
automaton A {
    clock c = 0
    clock d = 0
    discrete int n in 0..5 = 0
    continuous x = 0
    initial mode S { invariant c <= 1 }
    mode T { invariant c <= -1 }
    mode V { invariant x <= 1 and x >= 2 }
    mode W { invariant n > 7 }
    mode Y { invariant x < 2 and 2 <= x }
    mode Z { invariant c >= 0 and x <= 2 and 2 <= x and d <= -1 }
    edge S -> T when c >= 1
    edge T -> V
    edge V -> W
    edge W -> Y
    edge Y -> Z
    edge Z -> S do d := -3
}
system { a: A() }
"""


def test_check_warns_about_an_invariant_no_valuation_satisfies():
    _, findings = analyse(EMPTY, "e.ha")
    got = [(f.severity, f.line, f.column, f.message) for f in findings]
    no_entry = "(no move can enter the mode)"
    assert got == [
        ("warning", 8, 24, f"the invariant of mode 'T' of 'A' can never hold: 'c' is a clock that is never negative "
                           f"{no_entry}"),
        ("warning", 9, 24, f"the invariant of mode 'V' of 'A' can never hold: its bounds on 'x' leave no value {no_entry}"),
        ("warning", 10, 24, f"the invariant of mode 'W' of 'A' can never hold: 'n' is in its domain, which the bounds "
                            f"miss {no_entry}"),
        ("warning", 11, 24, f"the invariant of mode 'Y' of 'A' can never hold: its bounds on 'x' leave no value {no_entry}"),
    ]  # Z: x == 2 is a value; d may be reset to -3, so d <= -1 can hold


def test_check_warns_about_the_target_invariant_model_and_hyauto_check_exits_0():
    _, findings = analyse(TARGET.replace("BOUND", "-1"), "m.ha")
    assert [f.message.split(":")[0] for f in findings] == ["the invariant of mode 'T' of 'A' can never hold"]
    assert analyse(TARGET.replace("BOUND", "1"), "m.ha")[1] == []
