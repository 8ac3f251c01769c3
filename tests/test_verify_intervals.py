"""Interval arithmetic and three-valued truth (hyauto.verify.intervals), against bounds
worked out by hand, and the network's own compiled closures run over intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import hyauto
from hyauto.network import Env, build_network, compile_in
from hyauto.verify.intervals import MAYBE, Interval, Undecided, bounds, interval, truth


def test_points_are_floats_and_empty_intervals_are_refused():
    assert interval(2, 2) == 2.0 and isinstance(interval(2, 2), float)
    assert isinstance(interval(0, 1), Interval)
    with pytest.raises(ValueError):
        interval(3, 1)


def test_arithmetic_bounds():
    a, b = Interval(1, 2), Interval(-3, 4)
    # [1,2] + [-3,4] = [-2, 6]; [1,2] - [-3,4] = [1-4, 2+3] = [-3, 5]
    assert bounds(a + b) == (-2, 6)
    assert bounds(a - b) == (-3, 5)
    # products of the ends: 1*-3, 1*4, 2*-3, 2*4 -> [-6, 8]
    assert bounds(a * b) == (-6, 8)
    # [1,2] / [4,8] = [1/8, 2/4]
    assert bounds(a / Interval(4, 8)) == (0.125, 0.5)
    # 10 - [1,2] = [8, 9]; 3 * [1,2] = [3, 6]
    assert bounds(10 - a) == (8, 9)
    assert bounds(3 * a) == (3, 6)
    # even power of an interval across 0: [0, max(9, 16)]
    assert bounds(b ** 2) == (0, 16)
    assert bounds(b ** 3) == (-27, 64)
    assert bounds(abs(b)) == (0, 4)
    assert bounds(-a) == (-2, -1)
    assert bounds(math.floor(Interval(0.5, 2.5))) == (0, 2)


def test_zero_times_infinity_is_zero():
    # [0, inf) * [0, 1]: the product 0 * inf is 0, not nan
    assert bounds(Interval(0, math.inf) * Interval(0, 1)) == (0, math.inf)


def test_comparisons_are_three_valued():
    a = Interval(0, 5)
    assert (a < 6) is True and (a <= 5) is True and (a > 5.5) is False and (a >= -1) is True
    # a strict comparison at an end is maybe: the simulator passes an invariant's bound by its slack
    assert (a > 5) is MAYBE and (a < 0) is MAYBE and (a > 5 + 1e-6) is False
    assert (a < 3) is MAYBE and (a >= 5) is MAYBE
    assert (a == 7) is False and (a == 2) is MAYBE and (a != 7) is True
    assert (6 > a) is True  # reflected through Interval.__lt__


def test_needing_one_value_is_undecided():
    a = Interval(-1, 1)
    for use in (lambda: bool(a), lambda: float(a), lambda: int(a), lambda: math.sqrt(a),
                lambda: bool(a < 0), lambda: 1 / a, lambda: a % 2):
        with pytest.raises(Undecided):
            use()
    assert bool(Interval(1, 2)) is True  # never zero


@given(st.floats(-100, 100), st.floats(0, 50), st.floats(-100, 100), st.floats(0, 50),
       st.floats(0, 1), st.floats(0, 1))
def test_arithmetic_contains_every_result_of_its_members(lo1, w1, lo2, w2, t1, t2):
    a, b = interval(lo1, lo1 + w1), interval(lo2, lo2 + w2)
    x, y = lo1 + t1 * w1, lo2 + t2 * w2
    for op in (lambda p, q: p + q, lambda p, q: p - q, lambda p, q: p * q):
        lo, hi = bounds(op(a, b))
        z = op(x, y)
        assert lo - 1e-9 * max(1, abs(z)) <= z <= hi + 1e-9 * max(1, abs(z))


MODEL = """\
shared real x = 0
shared int k in 0..3 = 1
automaton A {
    initial mode M {}
    edge M -> M when x >= 2 and k == 1 or x > 10
}
system { a: A() }
"""


def test_compiled_guards_run_over_intervals():
    net = build_network(hyauto.loads(MODEL))
    guard = net.components[0].edges[0].guard
    v = np.empty(net.size, dtype=object)

    def at(x, k):
        v[net.position("x")], v[net.position("k")] = x, float(k)
        return Env(v, (0,), (), None, 0)

    # x in [0, 1]: x >= 2 false, x > 10 false -> false, decided
    assert truth(guard, at(Interval(0, 1), 1)) is False
    # x in [3, 4], k = 1: true
    assert truth(guard, at(Interval(3, 4), 1)) is True
    # x in [0, 5]: x >= 2 undecided -> the whole guard may hold
    assert truth(guard, at(Interval(0, 5), 1)) is MAYBE
    # k = 0 makes the first disjunct false, but 'and' reads its undecided left operand
    # first and stops there: the closure answers "may" (sound, not sharp) ...
    assert truth(guard, at(Interval(0, 5), 0)) is MAYBE
    # ... while x in [0, 1] decides both operands that are read: false
    assert truth(guard, at(Interval(0, 1), 0)) is False
    # an expression compiled in the system scope reads the same valuation
    assert truth(compile_in(net, hyauto.lang.syntax.to_expr(
        hyauto.lang.parser.parse_tree("x < 6", "<t>", start="expr"), "<t>", "x < 6")), at(Interval(0, 5), 0)) is True
