"""Acceptance: hand-built networks with a known time-lock, Zeno cycle, non-progress cycle
and deadlock are found with the right kind; their fixed versions are free; every found
witness replays concretely to a state that compose itself confirms (no enabled move,
the clock at its bound, the cycle back where it started).  Each model's comment gives
the reasoning behind the expected outcome."""

from __future__ import annotations

import pytest

import hyauto
from hyauto.compose import enabled_moves
from hyauto.network import build_network, read
from hyauto.verify.checks import stuck
from hyauto.verify.explore import explore
from hyauto.verify.abstraction import abstraction_for
from hyauto.verify.replay import replay
from hyauto.verify.search import deadlock_search


def search(text: str, abstraction=None, **params):
    net = build_network(hyauto.loads(text, params=params or None))
    return net, deadlock_search(net, abstraction=abstraction)


def modes_of(net, state) -> dict:
    return {c.name: c.modes[m] for c, m in zip(net.components, state.modes)}


def concrete_end(outcome):
    """The last concrete state of the replay of the reported witness."""
    r = replay(outcome.graph, outcome.finding)
    assert r.confirmed, r.reason
    return r.states[-1]


# ---- time-locks

# Decide is urgent, and its only edge needs ready > 0: one step in, time stops and
# nothing moves.  With ready = 1 the edge fires into a final mode.
URGENT = """\
param ready = 0
automaton A {
    initial mode Start {}
    urgent mode Decide {}
    final mode Done {}
    edge go: Start -> Decide
    edge decide: Decide -> Done when ready > 0
}
system { a: A() }
"""


def test_urgent_time_lock():
    net, outcome = search(URGENT)
    r = outcome.report
    assert (r.verdict, r.kind, r.abstraction_name) == ("found", "time-lock", "discrete")
    assert [s["moves"][0]["edge"] for s in r.witness] == ["go"]
    assert r.time == "time cannot pass: a is in urgent mode Decide"
    assert r.explanation[0]["edges"][0]["reason"] == "guard false: ready > 0"
    end = concrete_end(outcome)
    assert modes_of(net, end) == {"a": "Decide"} and enabled_moves(net, end) == []


def test_urgent_time_lock_fixed():
    assert search(URGENT, ready=1)[1].report.verdict == "free"


# The invariant c <= 5 stops time at c = 5, where the guard c >= need is false for
# need = 10: a time-lock after a delay of 5.  With need = 5 the edge fires at c = 5.
CLOCK = """\
param need = 10
automaton A {
    clock c = 0
    initial mode Wait { invariant c <= 5 }
    final mode Done {}
    edge Wait -> Done when c >= need
}
system { a: A() }
"""


def test_clock_time_lock():
    net, outcome = search(CLOCK, "intervals")
    r = outcome.report
    assert (r.verdict, r.kind, r.abstraction_name) == ("found", "time-lock", "intervals")
    assert len(r.witness) == 1 and r.witness[0].get("delay")
    assert r.time == "time cannot pass: a.c is at its bound 5"
    end = concrete_end(outcome)
    assert read(net, end, "a.c") == 5.0 and enabled_moves(net, end) == []


def test_clock_time_lock_under_zones():
    # zones: no delay step, the witness ends with the concrete delay 5 into the bound
    net, outcome = search(CLOCK)
    r = outcome.report
    assert (r.verdict, r.kind, r.abstraction_name) == ("found", "time-lock", "zones")
    assert r.witness == [] and r.end_wait == 5.0
    assert r.time == "time cannot pass: a.c is at its bound 5"
    end = concrete_end(outcome)
    assert read(net, end, "a.c") == 5.0 and enabled_moves(net, end) == []


def test_clock_time_lock_fixed():
    assert search(CLOCK, need=5)[1].report.verdict == "free"


# The edge is enabled while c <= 3 only, and time may pass up to c = 5: a run that
# waits past 3 is time-locked at 5, although the initial state has a move (the delay
# up to the bound is its own witness step).  With c >= 3 the edge is enabled at 5.
GAP = """\
automaton A {
    clock c = 0
    initial mode Wait { invariant c <= 5 }
    final mode Done {}
    edge Wait -> Done when c <= 3
}
system { a: A() }
"""


def test_time_lock_after_a_gap():
    net, outcome = search(GAP)
    assert (outcome.report.verdict, outcome.report.kind) == ("found", "time-lock")
    end = concrete_end(outcome)
    assert read(net, end, "a.c") == 5.0 and enabled_moves(net, end) == []
    assert search(GAP.replace("c <= 3", "c >= 3"))[1].report.verdict == "free"


# ---- zeno cycles

# Both modes urgent: P -> Q -> P repeats without time ever passing.  Making Q a plain
# mode lets time pass on the cycle.
URGENT_LOOP = """\
automaton A {
    initial urgent mode P {}
    urgent mode Q {}
    edge there: P -> Q
    edge back: Q -> P
}
system { a: A() }
"""


def test_urgent_zeno_cycle():
    net, outcome = search(URGENT_LOOP)
    r = outcome.report
    assert (r.verdict, r.kind) == ("found", "zeno")
    assert r.witness == [] and [s["moves"][0]["edge"] for s in r.cycle] == ["there", "back"]
    assert r.checks["deadlock"] == "free" and r.checks["time-lock"] == "free"
    assert search(URGENT_LOOP.replace("urgent mode Q", "mode Q"))[1].report.verdict == "free"


# The self-loop needs c >= 2 and the invariant stops time at c = 2, so once there the
# loop fires for ever at c = 2.  Resetting c on the loop lets time pass between firings.
CLOCK_LOOP = """\
automaton A {
    clock c = 0
    initial mode Go { invariant c <= 2 }
    edge loop: Go -> Go when c >= 2
}
system { a: A() }
"""


def test_clock_zeno_cycle():
    net, outcome = search(CLOCK_LOOP, "intervals")
    r = outcome.report
    assert (r.verdict, r.kind) == ("found", "zeno")
    assert len(r.witness) == 1 and len(r.cycle) == 1
    assert r.end_state["values"]["a.c"] == 2.0
    fixed = search(CLOCK_LOOP.replace("when c >= 2", "when c >= 2 do c := 0"), "intervals")[1].report
    assert fixed.verdict == "free"


def test_clock_zeno_cycle_under_zones():
    # the zone of Go, c in [0, 2], includes the loop's c = 2: the cycle starts there,
    # after the concrete delay 2
    net, outcome = search(CLOCK_LOOP)
    r = outcome.report
    assert (r.verdict, r.kind, r.abstraction_name) == ("found", "zeno", "zones")
    assert r.witness == [] and len(r.cycle) == 1
    assert concrete_end(outcome).v.tolist() == [2.0]
    fixed = search(CLOCK_LOOP.replace("when c >= 2", "when c >= 2 do c := 0"))[1].report
    assert (fixed.verdict, fixed.abstraction_name) == ("free", "zones")


# Each turn of the cycle Go -> Back -> Go resets x and needs x >= 1: it takes a time unit,
# not a Zeno cycle, although every move of it may land where y is at its bound 5 (where
# time cannot pass).  With x >= 0 the turns can all happen at y = 5, at one instant.
STRONGLY_NON_ZENO = """\
automaton A {
    clock x = 0
    clock y = 0
    initial mode Go { invariant y <= 5 }
    mode Back { invariant y <= 5 }
    edge out: Go -> Back when x >= 1 do x := 0
    edge back: Back -> Go
}
system { a: A() }
"""


def test_a_cycle_that_resets_a_clock_and_bounds_it_below_is_not_zeno():
    g = search(STRONGLY_NON_ZENO)[1].graph
    assert sum(g.instant) == g.transitions > 0  # every move may land at y = 5
    r = search(STRONGLY_NON_ZENO)[1].report
    assert (r.abstraction_name, r.checks["zeno"]) == ("zones", "free")
    # with x >= 0 the cycle stays a candidate (its replay, which does not look for the
    # instant y = 5 to start from, does not confirm it: inconclusive, not free)
    weak = search(STRONGLY_NON_ZENO.replace("x >= 1", "x >= 0"))[1].report
    assert weak.checks["zeno"] == "inconclusive"


# ---- non-progress

# The leader re-broadcasts its offer for ever; follower id accepts when id + 3 > tau.
# tau = 5: nobody ever accepts.  tau = 3.5: follower 1 accepts, follower 0 never does.
# tau = 2: both accept and the goal holds.
OFFERS = """\
param tau = 5
broadcast channel offer
shared int joined in 0..2 = 0
automaton Leader {
    initial mode Lead {}
    edge offer: Lead -> Lead on offer!
}
automaton Follower(id in 0..1) {
    initial mode Idle {}
    mode Busy {}
    edge join: Idle -> Busy on offer? when id + 3 > tau do joined := joined + 1
}
system { l: Leader()  f: Follower[2]  goal: joined == 2 }
"""


def test_offer_nobody_accepts_is_non_progress():
    net, outcome = search(OFFERS)
    r = outcome.report
    assert (r.verdict, r.kind) == ("found", "non-progress")
    assert r.checks["deadlock"] == "free"
    assert r.witness == [] and [m["edge"] for m in r.cycle[0]["moves"]] == ["offer"]
    assert outcome.finding.states == frozenset({0})


def test_offer_half_accepted_is_non_progress_after_one_step():
    net, outcome = search(OFFERS, tau=3.5)
    r = outcome.report
    assert (r.verdict, r.kind) == ("found", "non-progress")
    # the first offer takes follower 1 along; then the offers repeat unanswered
    assert [[m["component"] for m in s["moves"]] for s in r.witness] == [["l", "f[1]"]]
    assert r.end_state["values"]["joined"] == 1


def test_offer_accepted_is_free():
    r = search(OFFERS, tau=2)[1].report
    assert r.verdict == "free" and r.checks["non-progress"] == "free"


# The same with a clock: the leader offers every time unit (invariant c <= 1).
TIMED_OFFERS = """\
param tau = 5
broadcast channel offer
automaton Leader {
    clock c = 0
    initial mode Lead { invariant c <= 1 }
    edge offer: Lead -> Lead when c >= 1 on offer! do c := 0
}
automaton Follower(id in 0..1) {
    initial mode Idle {}
    final mode Busy {}
    edge Idle -> Busy on offer? when 2 > tau
}
system { l: Leader()  f: Follower[2]  goal: f[0].Busy and f[1].Busy }
"""


def test_timed_offers():
    for abstraction in ("intervals", "zones"):
        r = search(TIMED_OFFERS, abstraction)[1].report
        assert (r.verdict, r.kind, r.abstraction_name) == ("found", "non-progress", abstraction)
        assert search(TIMED_OFFERS, abstraction, tau=1)[1].report.verdict == "free"
    assert search(TIMED_OFFERS)[1].report.abstraction_name == "zones"


# The follower joins when its drawn x exceeds 5: for half the draws the leader offers for
# ever.  The abstract state (x in [0, 10]) loops on the offer and may leave the loop, so
# its component is not bottom in the abstract graph; it may still be a concrete trap,
# which replay cannot confirm: inconclusive, never free.
MAYBE_TRAP = """\
broadcast channel offer
automaton Leader {
    clock c = 0
    initial mode Lead { invariant c <= 1 }
    edge offer: Lead -> Lead when c >= 1 on offer! do c := 0
}
automaton Follower {
    continuous x = uniform(0, 10)
    initial mode Idle {}
    final mode Busy {}
    edge Idle -> Busy on offer? when x > 5
}
system { l: Leader()  f: Follower()  goal: f.Busy }
"""


def test_a_component_that_may_be_a_trap_is_inconclusive():
    r = search(MAYBE_TRAP)[1].report
    assert r.checks["non-progress"] == "inconclusive" and r.verdict == "inconclusive"
    assert search(MAYBE_TRAP.replace("x > 5", "x >= 0"))[1].report.verdict == "free"


# ---- deadlocks

# p sends on a, q receives on b: neither ever finds a partner, whatever the clock says.
NO_PARTNER = """\
channel a, b
automaton P { clock c = 0  initial mode Wait {}  final mode Done {}  edge Wait -> Done when c >= 1 on a! }
automaton Q { initial mode Wait {}  final mode Done {}  edge Wait -> Done on b? }
system { p: P()  q: Q() }
"""


def test_no_partner_deadlock():
    net, outcome = search(NO_PARTNER)
    r = outcome.report
    assert (r.verdict, r.kind) == ("found", "deadlock")
    reasons = {c["component"]: [e["reason"] for e in c["edges"]] for c in r.explanation}
    assert reasons == {"p": ["no partner: nobody can receive on a"], "q": ["no partner: nobody sends on b"]}
    assert r.time == "time can pass for ever"
    fixed = search(NO_PARTNER.replace("on b?", "on a?"))[1].report
    assert fixed.verdict == "free"


# The only edge would write x := 3 into a mode whose invariant is x <= 1.
INVARIANT = """\
shared int x in 0..5 = 0
automaton A {
    initial mode S {}
    mode T { invariant x <= 1 }
    edge S -> T do x := 3
}
system { a: A() }
"""


def test_target_invariant_blocks_the_move():
    r = search(INVARIANT)[1].report
    assert (r.verdict, r.kind) == ("found", "deadlock")
    assert r.explanation[0]["edges"][0]["reason"] == "the move would violate the invariant of a in T: x <= 1"


# A clock guard with no invariant: every valuation reaches c >= 1 by waiting.
def test_a_lower_bound_on_a_clock_is_eventually_enabled():
    r = search("""\
automaton A {
    clock c = 0
    initial mode Wait {}
    final mode Done {}
    edge Wait -> Done when c >= 1
}
system { a: A() }
""")[1].report
    assert r.verdict == "free"


# x is drawn in [0, 10] and only x >= 5 lets the automaton move: the draws below 5
# deadlock.  The abstract state (x in [0, 10]) has a may move, so the candidate needs
# replay, which confirms it with a draw at the low end of the range.
def test_a_real_draw_splits_into_a_confirmed_deadlock():
    net, outcome = search("""\
automaton A {
    continuous x = uniform(0, 10)
    initial mode Wait {}
    final mode Done {}
    edge Wait -> Done when x >= 5
}
system { a: A() }
""")
    r = outcome.report
    assert (r.verdict, r.kind) == ("found", "deadlock")
    assert r.end_state["values"]["a.x"] == 0.0
    assert r.explanation[0]["edges"][0]["reason"] == "guard false: x >= 5 (x = 0)"


def test_unconfirmed_candidates_are_inconclusive():
    # x is drawn in [0, 10]; one edge needs x <= 5, the other x >= 5: every draw can
    # move, but the abstraction cannot tell (both moves are "may" on [0, 10]), and no
    # replay (middle, low or high draw) confirms a deadlock.
    r = search("""\
automaton A {
    continuous x = uniform(0, 10)
    initial mode Wait {}
    final mode Done {}
    edge low: Wait -> Done when x <= 5
    edge high: Wait -> Done when x >= 5
}
system { a: A() }
""")[1].report
    assert r.verdict == "inconclusive" and r.checks["deadlock"] == "inconclusive" and r.exit_code == 3
    assert r.unconfirmed == 1


# A counter that only goes up: 6 states; a cap of 4 stops the search before it ends.
COUNTER = """\
shared int n in 0..5 = 0
automaton A {
    initial mode M {}
    edge M -> M when n < 5 do n := n + 1
}
system { a: A() }
"""


# x rises at rate 1 and the invariant x * x <= 100 stops time at x = 10, where nothing
# can move: a time-lock.  The invariant is not a bound x <= k, so the intervals cannot
# tell when time stops: the candidate is neither confirmed as a deadlock (time does not
# pass for ever) nor reported free.
def test_an_invariant_that_is_not_a_bound_is_inconclusive():
    r = search("""\
automaton A {
    continuous x = 0
    initial mode Rise { flow x' = 1  invariant x * x <= 100 }
}
system { a: A() }
""")[1].report
    assert r.verdict == "inconclusive" and r.checks["deadlock"] == "inconclusive"


def test_the_cap_makes_the_search_inconclusive():
    net = build_network(hyauto.loads(COUNTER))
    r = deadlock_search(net, max_states=4).report
    assert r.verdict == "inconclusive" and r.capped and r.states == 4 and r.exit_code == 3
    assert set(r.checks.values()) == {"inconclusive", "skipped"}
    full = deadlock_search(net, max_states=6).report
    # n = 5 has no move: a deadlock, found once all 6 states fit under the cap
    assert (full.verdict, full.kind, full.states, full.capped) == ("found", "deadlock", 6, False)


def test_initial_invariant_violation_is_a_model_error():
    net = build_network(hyauto.loads("""\
automaton A {
    clock c = 0
    initial mode S { invariant c >= 1 }
}
system { a: A() }
"""))
    with pytest.raises(hyauto.HyautoError, match="the initial state violates the invariant of 'a' in mode S: c >= 1"):
        explore(abstraction_for(net))


def test_stuck_lists_candidates_breadth_first():
    net = build_network(hyauto.loads(URGENT))
    g = explore(abstraction_for(net))
    assert [(f.kind, len(f.path)) for f in stuck(g)] == [("time-lock", 1)]
