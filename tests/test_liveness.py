"""Live variables per mode, and the livelock check that relies on them."""

from __future__ import annotations

import hyauto
from hyauto.model.liveness import live_variables

MODEL = """\
automaton A() {
    clock c = 0
    clock d = 0
    discrete int n in 0..100 = 0
    discrete real w = 0

    initial mode Go {
        invariant c <= 2
    }

    mode Wait {}

    mode Back {
        invariant d <= 1
    }

    edge Go -> Wait when c >= 2 do w := n + 1
    edge Wait -> Back when w > 0 do d := 0, c := 0
    edge Back -> Go when d >= 1 do n := n + 1
}

system {
    a: A()
    goal: a.n > 100
}
"""


def test_live_sets_by_hand():
    model = hyauto.loads(MODEL)
    live = live_variables(model, model.automaton("A"))
    # Go reads c (invariant, guard) and n (reset w := n + 1); w is written before Wait
    # reads it; d is reset on the way to Back before being read.  n is read by the goal
    # (a.n), so it is live everywhere.
    assert live["Go"] == {"c", "n"}
    assert live["Wait"] == {"w", "n"}
    assert live["Back"] == {"d", "n", "c"}


# Two leaders offer every 2 time units, in step; a waiting robot's clock grows for ever
# and nothing else changes: the run repeats (its waiting clock is dead), and the tie
# between the two simultaneous offers commutes, so the run is a livelock.
STUCK = """\
broadcast channel offer[2]

automaton Leader(j in 0..1) {
    clock c = 0

    initial mode Lead {
        invariant c <= 2
    }

    edge Lead -> Lead
        when c >= 2
        on offer[j]!
        do c := 0
}

automaton Waiter() {
    clock c = 0

    initial mode Wait {}

    mode Done {}

    edge Wait -> Done
        select j in 0..1
        when false
        on offer[j]?
}

system {
    leaders: Leader[2]
    w: Waiter()
    goal: w.Done
}
"""


def test_waiting_robot_and_tied_leaders_end_in_livelock():
    trace = hyauto.simulate(hyauto.loads(STUCK), t_end=1000, seed=3)
    assert trace.status == "livelock"
    # After the two tied offers at t = 2 the leaders' clocks are 0 again and the waiter's
    # clock is dead: the state equals the initial one.
    assert trace.t_final == 2.0
    assert "repeats the state after step 0" in trace.reason


def test_many_tied_leaders_still_end_in_livelock():
    # Twelve leaders offering in step: a tie of twelve moves that commute, decided when
    # the state after step 12 (every clock 0 again) repeats the initial one.
    text = STUCK.replace("offer[2]", "offer[12]").replace("j in 0..1", "j in 0..11") \
        .replace("select j in 0..1", "select j in 0..11").replace("Leader[2]", "Leader[12]")
    trace = hyauto.simulate(hyauto.loads(text), t_end=1000, seed=3)
    assert trace.status == "livelock"
    assert trace.t_final == 2.0 and trace.transitions == 12
    assert "repeats the state after step 0" in trace.reason


# Two writers set a shared variable to their own index at the same instants: the order
# the generator picks decides the value after each tie, so the ties are real choices and
# the repetitions of the state (every 2 time units) are no livelock.
RACE = """\
shared int last in 0..1 = 0

automaton Writer(j in 0..1) {
    clock c = 0

    initial mode W {
        invariant c <= 2
    }

    edge W -> W
        when c >= 2
        do c := 0, last := j
}

system {
    writers: Writer[2]
    goal: last > 1
}
"""


def test_ties_that_do_not_commute_are_choices():
    trace = hyauto.simulate(hyauto.loads(RACE), t_end=50, seed=1)
    assert trace.status == "timeout"
    assert trace.transitions == 50
