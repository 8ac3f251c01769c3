"""Soundness of the interval abstraction against the simulator: verdicts that a simulation
contradicts (issue 26), each as the CLI and as the API give them, and the rounding of
interval operations against exact rational arithmetic."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import pytest

import hyauto
from hyauto.cli import main
from hyauto.network import build_network
from hyauto.sim.run import simulate
from hyauto.verify.intervals import Interval, bounds
from hyauto.verify.search import deadlock_search, predicate, reach_search

# 49 * (1 / 49) is 0.9999999999999999 while 49 / 49 is 1: an interval division computed
# as a product with a rounded reciprocal left c / 49 below 1 on [0, 49]
DIVIDED = """\
automaton A {
    clock c = 0
    initial mode Run { invariant c <= 49 }
    mode Bad {}
    edge Run -> Bad when c / 49 >= 1
}
system { a: A() }
"""

# the float 5 / 3 is 1.6666666666666667, above the real 5/3; c / 3 at c = 5 is that float
# too: the simulator fires the edge at c = 5 and then deadlocks in Bad
PERIOD = """\
const period = 3
const limit = 5 / period
automaton A {
    clock c = 0
    initial mode Run { invariant c <= 5 }
    mode Bad {}
    edge Run -> Bad when c / period >= limit
}
system { a: A() }
"""


def _file(tmp_path, text: str) -> str:
    p = tmp_path / "model.ha"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("text, t", [(DIVIDED, 49), (PERIOD, 5)])
def test_simulation_reaches_bad_and_deadlocks_there(text, t):
    trace = simulate(hyauto.loads(text), t_end=100)
    assert trace.status == "deadlock" and "a.Bad" in trace.reason
    assert trace.event_times("a").tolist() == [pytest.approx(t, rel=1e-9)]


@pytest.mark.parametrize("text", [DIVIDED, PERIOD])
def test_cli_reach_and_deadlock_agree_with_the_simulation(tmp_path, capsys, text):
    path = _file(tmp_path, text)
    assert main(["reach", path, "a.Bad", "--json", "--no-progress"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert (data["verdict"], data["confirmed"]) == ("found", True)
    assert main(["deadlock", path, "--json", "--no-progress"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert (data["verdict"], data["kind"], data["confirmed"]) == ("found", "deadlock", True)
    assert data["end_state"]["modes"] == {"a": "Bad"}


@pytest.mark.parametrize("text", [DIVIDED, PERIOD])
def test_api_reach_and_deadlock_agree_with_the_simulation(text):
    model = hyauto.loads(text)
    net = build_network(model)
    found = reach_search(net, predicate(model, net, "a.Bad"), "a.Bad").report
    assert (found.verdict, found.confirmed) == ("found", True)
    stuck = deadlock_search(net).report
    assert (stuck.verdict, stuck.kind, stuck.confirmed) == ("found", "deadlock", True)


def test_the_division_that_lost_the_bound():
    # for a, b <= 20, the pairs where a * (1 / b) < a / b: 45 of them (issue 26)
    low = [(a, b) for a in range(1, 21) for b in range(1, 21) if a * (1 / b) < a / b]
    assert len(low) == 45
    for a, b in low:
        lo, hi = bounds(Interval(0, a) / b)
        assert lo == 0 and hi >= a / b and Fraction(hi) >= Fraction(a, b)


def _real(x: float) -> Fraction | float:
    return Fraction(x) if math.isfinite(x) else x


def _tight_above(hi: float, exact: Fraction) -> bool:
    """``hi`` is the least float >= ``exact`` (inf beyond the largest float)."""
    return _real(hi) >= exact and _real(math.nextafter(hi, -math.inf)) < exact


def _tight_below(lo: float, exact: Fraction) -> bool:
    return _real(lo) <= exact and _real(math.nextafter(lo, math.inf)) > exact


@pytest.mark.parametrize("a", [1, 3, 5, 7, 49, 0.1, 1e-300, 1e300])
@pytest.mark.parametrize("b", [3, 7, 49, 0.3, 1e-8, 12345.678])
def test_each_end_is_the_nearest_float_on_the_safe_side(a, b):
    x = Interval(a, 2 * a)
    fa, fb = Fraction(a), Fraction(b)
    cases = [
        (x + b, fa + fb, 2 * fa + fb), (x - b, fa - fb, 2 * fa - fb), (b - x, fb - 2 * fa, fb - fa),
        (x * b, fa * fb, 2 * fa * fb), (x / b, fa / fb, 2 * fa / fb), (b / x, fb / (2 * fa), fb / fa),
        (x ** 3, fa ** 3, (2 * fa) ** 3),
    ]
    for value, lo, hi in cases:
        got_lo, got_hi = bounds(value)
        assert _tight_below(got_lo, lo) and _tight_above(got_hi, hi)


def test_exact_results_stay_exact():
    # 49 / 49, 0.5 * 4, 3 + 0.25 and 1.5 ^ 2 are floats exactly: no ulp is added
    assert bounds(Interval(0, 49) / 49) == (0, 1)
    assert bounds(Interval(0.5, 1) * 4) == (2, 4)
    assert bounds(Interval(3, 4) + 0.25) == (3.25, 4.25)
    assert bounds(Interval(1, 1.5) ** 2) == (1, 2.25)
    assert bounds(Interval(4, 9) ** 0.5) != (2, 3)  # a real power is a library result: widened
    assert bounds(hyauto_sqrt(Interval(4, 9))) == (2, 3)  # sqrt is exact where it can be


def hyauto_sqrt(x):
    from hyauto.model.compile import MATH
    return MATH["sqrt"](x)
