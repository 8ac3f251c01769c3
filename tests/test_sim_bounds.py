"""Guards decided for every value of their flowing variables (sim/bounds.py): a decided
guard has that value wherever the flowing variables are, and the bounds of the
transportation study's utility are the hand-computed ones."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import hyauto
from hyauto.errors import HyautoError
from hyauto.network import Env, build_network
from hyauto.sim.bounds import bounds

MODEL = """
shared real a = 0
shared int b in -5..5 = 0
broadcast channel go
automaton S {
    clock c = 0
    initial mode R { invariant c <= 1 }
    edge e: R -> R when c >= 1 on go! do c := 0
}
automaton T {
    continuous x = 0
    continuous y = 0
    initial mode M { flow x' = 1, y' = 1 }
    edge take: M -> M when GUARD on go?
}
system { s: S() t: T() }
"""

FLOWING = frozenset({"x", "y"})
POINTS = (-1e6, -3.0, -1.0, -0.5, 0.0, 1e-300, 0.5, 1.0, 2.5, 7.0, 1e6)


def _guard(text: str):
    net = build_network(hyauto.loads(MODEL.replace("GUARD", text), "bounds.ha"))
    t = next(c.index for c in net.components if c.name == "t")
    return net, t


def _state(net, **values):
    v = net.initial_state().v.copy()
    for name, value in values.items():
        v[net.position(name)] = value
    return v


def _decide(net, t, v):
    decide = bounds(net, t, 0, FLOWING)
    with np.errstate(all="ignore"):  # as in the simulator's loop
        return None if decide is None else decide(Env(v, (0, 0), (), None, t))


def _exact(net, t, v):
    with np.errstate(all="ignore"):
        return bool(net.components[t].edges[0].guard(Env(v, (0, 0), (), None, t)))


UTILITY = """
param tau = 2.0
shared int k[2] in 2..5 = 2
shared int v[2] in 1..5 = 3
shared int attached[2] in 0..5 = 0
shared real ox[2] = 50
shared real oy[2] = 50
broadcast channel offer[2]
fun mu(j, px, py) = v[j] ^ 2 / (k[j] - attached[j] + 1) + 1 / (1 + hypot(px - ox[j], py - oy[j]))
automaton Leader {
    clock c = 0
    initial mode Lead { invariant c <= 5 }
    edge offer: Lead -> Lead when c >= 5 on offer[0]! do c := 0
}
automaton Robot {
    continuous x = 0
    continuous y = 0
    initial mode Explore { flow x' = 1, y' = 0 }
    mode Approach {}
    edge volunteer: Explore -> Approach select j in 0..1 when mu(j, x, y) > tau on offer[j]?
}
system { leader: Leader() robot: Robot() }
"""


def test_the_utility_is_bounded_by_its_first_term_and_that_term_plus_one():
    # v = 3, k = 2, attached = 0: the first term is 9 / 3 = 3, the utility in (3, 4]
    # (mu > 4 is false everywhere: 1 / (1 + d) <= 1 in floats too)
    for tau, expected in ((2.0, True), (2.99, True), (3.5, None), (4.0, False), (4.01, False), (10.0, False)):
        net = build_network(hyauto.loads(UTILITY, "utility.ha", params={"tau": tau}))
        robot = next(c.index for c in net.components if c.name == "robot")
        decide = bounds(net, robot, 0, frozenset({"x", "y"}))
        env = Env(net.initial_state().v, (0, 0), (0,), None, robot)
        assert decide(env) is expected, tau
    # one robot attached: 9 / 2 = 4.5, so at tau = 4.01 the guard holds everywhere
    net = build_network(hyauto.loads(UTILITY, "utility.ha", params={"tau": 4.01}))
    robot = next(c.index for c in net.components if c.name == "robot")
    v = net.initial_state().v.copy()
    v[net.position("attached[0]")] = 1
    assert bounds(net, robot, 0, frozenset({"x", "y"}))(Env(v, (0, 0), (0,), None, robot)) is True


def test_discrete_parts_decide_through_and_or_not_and_branches():
    cases = {
        "b >= 1 and x > 0": ({"b": 0}, False),  # the left side alone: false for every x
        "b >= 1 or x > 0": ({"b": 1}, True),
        "x > 0 and b >= 1": ({"b": 0}, False),  # an unknown left side, a false right one
        "x > 0 or b >= 1": ({"b": 1}, True),
        "not (x ^ 2 < 0)": ({}, True),  # a square is never negative
        "x * x >= 0": ({}, None),  # a product of two intervals: each x on its own
        "(if b > 0 then abs(x) else -1) >= 0": ({"b": 2}, True),
        "(if x > 0 then 1 else 2) >= 1": ({}, True),  # both branches
        "x > 0 and b >= 1 ": ({"b": 1}, None),
    }
    for text, (values, expected) in cases.items():
        net, t = _guard(text)
        assert _decide(net, t, _state(net, **values)) is expected, text


def test_what_might_raise_or_give_nan_somewhere_is_left_undecided():
    for text in ("1 / x > 0", "sqrt(x) >= 0", "log(x) > -inf", "x ^ 0.5 >= 0", "x - x == 0", "x ^ -1 != 0"):
        net, t = _guard(text)
        assert _decide(net, t, _state(net)) is None, text
    for text in ("x % 2 >= 0", "(sum i in 0..2: x) > 0"):  # not bounded here at all
        net, t = _guard(text)
        assert bounds(net, t, 0, FLOWING) is None, text


# random guards over the flowing x, y and the discrete a, b: wherever the bounds decide,
# the guard has that value at every point tried, and does not raise there

_LEAVES = st.sampled_from(["x", "y", "a", "b", "0", "1", "2", "0.5", "3"])


def _numbers(children):
    unary = st.tuples(st.sampled_from(["-({})", "abs({})", "sqrt({})", "exp({})", "log({})", "cos({})",
                                       "({}) ^ 2", "({}) ^ 3", "({}) ^ 0.5", "({}) ^ -1"]), children)
    binary = st.tuples(st.sampled_from(["({}) + ({})", "({}) - ({})", "({}) * ({})", "({}) / ({})",
                                        "hypot({}, {})", "min({}, {})", "max({}, {})", "atan2({}, {})"]),
                       children, children)
    return st.one_of(unary.map(lambda p: p[0].format(p[1])), binary.map(lambda p: p[0].format(p[1], p[2])))


_NUMBERS = st.recursive(_LEAVES, _numbers, max_leaves=6)
_COMPARISONS = st.tuples(_NUMBERS, st.sampled_from(["<", "<=", ">", ">=", "==", "!="]), _NUMBERS).map(
    lambda p: f"({p[0]}) {p[1]} ({p[2]})")


def _logic(children):
    return st.one_of(children.map(lambda c: f"not ({c})"),
                     st.tuples(children, st.sampled_from(["and", "or"]), children).map(
                         lambda p: f"({p[0]}) {p[1]} ({p[2]})"),
                     st.tuples(children, _NUMBERS, _NUMBERS, st.sampled_from(["<", ">="]), _NUMBERS).map(
                         lambda p: f"(if {p[0]} then {p[1]} else {p[2]}) {p[3]} ({p[4]})"))


_GUARDS = st.recursive(_COMPARISONS, _logic, max_leaves=3)


@settings(max_examples=120, deadline=None)
@given(_GUARDS, st.sampled_from([-2.5, 0.0, 1.0, 3.0]), st.integers(-5, 5))
def test_a_decided_guard_has_its_value_wherever_the_flowing_variables_are(text, a, b):
    net, t = _guard(text)
    v = _state(net, a=a, b=b)
    decided = _decide(net, t, v)
    if decided is None:
        return
    for px in POINTS:
        for py in (-2.0, 0.0, 3.0):
            w = v.copy()
            w[net.position("t.x")], w[net.position("t.y")] = px, py
            try:
                exact = _exact(net, t, w)
            except HyautoError as err:
                raise AssertionError(f"{text}: decided {decided}, but raises at x={px}, y={py}: {err}") from None
            assert exact is decided, (text, a, b, px, py)


def test_infinite_ends_carry_through_and_library_functions_ends_are_widened():
    net, t = _guard("1 / (1 + hypot(x, y)) <= 1 and x ^ 2 >= 0")  # 1 / [1, inf] = [0, 1]
    assert _decide(net, t, _state(net)) is True
    # a library function's ends are rounded outwards by a few ulps: equality is undecided
    net, t = _guard("hypot(x, 3) >= 3")
    assert _decide(net, t, _state(net)) is None
    net, t = _guard("hypot(x, 3) >= 2.9999999")
    assert _decide(net, t, _state(net)) is True
    net, t = _guard("exp(x) >= -1e-9 and atan2(y, x) <= 3.2 and cos(x) * 2 <= 2.0001")
    assert _decide(net, t, _state(net)) is True
