"""The simulator's static plan (which path each flow and atom takes) and its closed forms."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hyauto
from hyauto.lang.parser import parse_tree
from hyauto.lang.syntax import to_expr
from hyauto.sim import analysis as A
from hyauto.sim import events as X

MODEL = """
param k = 2, W = 10
shared real level = 1
shared clock tick = 0
automaton Bot {
    continuous x = 0, y = 0, heading = 1, temp = 20, speed = 1, z = 1
    clock c = 0
    discrete int n = 0
    initial mode Go {
        flow x' = speed * cos(heading), y' = x + c, temp' = -k * (temp - 5), z' = z * x
        invariant c <= 3 and temp >= 6
    }
    edge a: Go -> Go when x >= W and cos(heading) > 0 do heading := 0
    edge b: Go -> Go when y <= 0 or n == 2 do n := 1
    edge d: Go -> Go when temp <= 10 - level
    edge e: Go -> Go when x == 4
    edge f: Go -> Go when not (c < 2 and tick <= 1)
    edge g: Go -> Go when hypot(x, 1) >= 5
    edge h: Go -> Go when z + y >= 3
}
system { bot: Bot() }
"""


@pytest.fixture(scope="module")
def plan():
    model = hyauto.loads(MODEL)
    a = model.automaton("Bot")
    return A.plan_mode(model, a, 0, A.moving_shared(model)), a


def paths(cond: A.Condition) -> dict[str, str]:
    return {atom.text: atom.path for atom in cond.atoms}


def test_flow_classes(plan):
    p, _ = plan
    assert {f.name: f.kind for f in p.flows} == {"x": A.RATE, "y": A.QUADRATIC, "temp": A.LINEAR, "z": A.ODE}
    assert p.moving == {"x", "y", "temp", "z", "c", "tick"}
    assert p.classes["c"] == A.RATE and p.classes["tick"] == A.RATE


def test_atom_paths(plan):
    p, a = plan
    guards = {a.edges[k].name: cond for k, cond in p.guards}
    assert paths(guards["a"]) == {"x >= W": A.CLOSED, "cos(heading) > 0": A.CONST}
    assert paths(guards["b"]) == {"y <= 0": A.CLOSED, "n == 2": A.CONST}
    assert guards["b"].atoms[0].quadratic and not guards["a"].atoms[0].quadratic
    assert paths(guards["d"]) == {"temp <= 10 - level": A.CLOSED}
    assert guards["d"].atoms[0].linear == "temp"
    assert paths(guards["e"]) == {"x == 4": A.EQUALITY}
    # not pushed inside: not (c < 2 and tick <= 1) = c >= 2 or tick > 1
    assert guards["f"].tree[0] == "or"
    assert paths(guards["f"]) == {"c >= 2": A.CLOSED, "tick > 1": A.CLOSED}
    assert paths(guards["g"]) == {"hypot(x, 1) >= 5": A.NUMERIC}
    assert paths(guards["h"]) == {"z + y >= 3": A.NUMERIC}
    assert paths(p.invariant) == {"c <= 3": A.CLOSED, "temp >= 6": A.CLOSED}
    assert p.shared_reads == {"level", "tick"}


def test_without_closed_forms_everything_is_numeric():
    model = hyauto.loads(MODEL)
    p = A.plan_mode(model, model.automaton("Bot"), 0, A.moving_shared(model), exact=False)
    assert {f.kind for f in p.flows} == {A.ODE}
    assert {a.path for a in p.invariant.atoms} == {A.NUMERIC}


def expr(text):
    return to_expr(parse_tree(text, "<test>", start="expr"), "<test>", text)


def test_affine_and_derivative():
    moving = frozenset({"x", "y"})
    assert A.affine(expr("2 * x - y / 4 + sin(z)"), moving, {})
    assert not A.affine(expr("x * y"), moving, {})
    assert not A.affine(expr("sin(x)"), moving, {})
    assert A.affine(expr("if z > 0 then x else -y"), moving, {})
    assert not A.affine(expr("if x > 0 then x else -y"), moving, {})
    d = A.derivative(expr("2 * x - y / 4 + 7"), moving, {})
    # evaluated with x, y holding their rates x' = 3, y' = 8: 2*3 - 8/4 = 4
    from hyauto.model.compile import MappingScope, compile_expr

    assert compile_expr(d, MappingScope({"x": 3.0, "y": 8.0}))(None) == pytest.approx(4.0)


def test_affine_through_functions():
    model = hyauto.loads("""
fun lin(a, b) = 3 * a - b
fun sq(a) = a * a
fun cube(a) = a * sq(a)
fun near(a, c) = a >= c - 1 and not (a > c + 1)
automaton T { continuous x = 0
  initial mode M { flow x' = 1 }
  edge M -> M when lin(x, 2) >= 1
  edge M -> M when sq(x) >= 1
  edge M -> M when cube(x) >= 1
  edge M -> M when near(x, 4)
}
system { t: T() }
""")
    p = A.plan_mode(model, model.automaton("T"), 0, A.moving_shared(model))
    lin, sq, cube = (cond.atoms[0] for _, cond in p.guards[:3])
    assert (lin.path, sq.path, cube.path) == (A.CLOSED, A.CLOSED, A.NUMERIC)
    assert sq.poly and not lin.poly  # x^2 along x' = 1 is quadratic in time
    # a boolean function is split into the comparisons of its body
    near = p.guards[3][1]
    assert near.tree[0] == "and" and paths(near) == {"x >= 4 - 1": A.CLOSED, "x <= 4 + 1": A.CLOSED}


@pytest.fixture(autouse=True)
def quiet_numpy():
    # the simulator runs with numpy's floating-point warnings silenced (inf and nan are expected)
    with np.errstate(all="ignore"):
        yield


def test_degree():
    moving = frozenset({"x", "y"})
    assert A.degree(expr("(x - 3) ^ 2 + (y - 1) ^ 2 - 36"), moving, {}) == 2
    assert A.degree(expr("x * y + 2 * x"), moving, {}) == 2
    assert A.degree(expr("x ^ 3"), moving, {}) == 3
    assert A.degree(expr("x / 2 + z ^ 5"), moving, {}) == 1
    assert A.degree(expr("2 / x"), moving, {}) is None
    assert A.degree(expr("x ^ z"), moving, {}) is None
    assert A.degree(expr("hypot(x, y)"), moving, {}) is None


def test_rise_and_fall_times():
    # g(τ) = g0 + r τ
    np.testing.assert_allclose(X.rise_time(np.array([-2.0, -2.0, 1.0]), np.array([1.0, -1.0, 1.0]), np.zeros(3)),
                               [2.0, math.inf, math.inf])
    # g(τ) = g0 + r (e^{ατ} - 1)/α: -1 + (e^τ - 1) = 0 at τ = ln 2
    assert X.rise_time(np.array([-1.0]), np.array([1.0]), np.array([1.0]))[0] == pytest.approx(math.log(2), rel=1e-15)
    # decaying towards an asymptote that never reaches 0: -1 + (1 - e^{-τ}) < 0 for all τ
    assert X.rise_time(np.array([-1.0]), np.array([1.0]), np.array([-1.0]))[0] == math.inf
    # -0.5 + (1 - e^{-τ}) = 0 at τ = ln 2
    assert X.rise_time(np.array([-0.5]), np.array([1.0]), np.array([-1.0]))[0] == pytest.approx(math.log(2), rel=1e-15)
    assert X.fall_time(np.array([3.0]), np.array([-1.5]), np.array([0.0]))[0] == pytest.approx(2.0)


@pytest.mark.parametrize("vectorised", [True, False])
def test_quadratic_rise_and_fall_times(vectorised):
    def rise(g0, g1, g2):
        if vectorised:  # enough copies for the array arithmetic (few real roots are solved one by one)
            n = X.SPARSE_ROOTS + 1
            return float(X.rise_time2(np.full(n, g0), np.full(n, g1), np.full(n, g2))[0])
        return X.rise_time2_1(g0, g1, g2)

    # a ball dropped from 10: g = -h = -10 + 9.81 t^2 / 2 reaches 0 at sqrt(20 / 9.81)
    assert rise(-10.0, 0.0, 9.81) == pytest.approx(math.sqrt(20 / 9.81), rel=1e-15)
    # just bounced (h = 0, h' = 5): -h is 0 now, falls below 0, and rises through 0 at 2 v / g
    assert rise(0.0, -5.0, 9.81) == pytest.approx(10 / 9.81, rel=1e-15)
    assert rise(1e-17, -5.0, 9.81) == pytest.approx(10 / 9.81, rel=1e-15)
    # concave from below: -1 + 2 t - t^2 = -(t - 1)^2 only touches 0 at t = 1
    assert rise(-1.0, 2.0, -2.0) == pytest.approx(1.0, rel=1e-7)
    # concave, never reaching 0; concave from above: never rises again
    assert rise(-1.0, 1.0, -2.0) == math.inf
    assert rise(1.0, 1.0, -2.0) == math.inf
    # no acceleration: the linear case
    assert rise(-3.0, 1.5, 0.0) == pytest.approx(2.0) and rise(3.0, 1.5, 0.0) == math.inf
    # invariant h >= 0 left by a falling ball: h = 2 + t - 4.905 t^2
    fall = X.fall_time2(np.array([2.0]), np.array([1.0]), np.array([-9.81]))[0] if vectorised \
        else X.fall_time2_1(2.0, 1.0, -9.81)
    assert fall == pytest.approx((1 + math.sqrt(1 + 8 * 4.905)) / (2 * 4.905), rel=1e-14)



def _upward_root(g0: float, g1: float, g2: float) -> float:
    """The larger root of g0 + g1 t + g2 t^2 / 2 (g2 > 0), in 60-digit decimals: no overflow."""
    from decimal import Decimal, localcontext

    with localcontext() as ctx:
        ctx.prec = 60
        a, b, c = Decimal(g2) / 2, Decimal(g1), Decimal(g0)
        return float((-b + (b * b - 4 * a * c).sqrt()) / (2 * a))


@pytest.mark.parametrize("vectorised", [True, False])
@pytest.mark.parametrize("g0, g1, g2", [(-1e307, 0.0, 9.81), (-1e308, 0.0, 1.0), (-1e300, 1e160, 3.0),
                                        (-1.0, 1e200, 1e200), (-1e-300, 0.0, 1e-300)])
def test_quadratic_rise_times_whose_discriminant_overflows(vectorised, g0, g1, g2):
    # issue #26: b^2 - 4ac overflowed to inf, the root q / a to -inf and c / q to 0, so a
    # ball dropped from 1e307 "landed" at t = 0 and the run ended deadlock there
    n = X.SPARSE_ROOTS + 1 if vectorised else 1
    got = float(X.rise_time2(np.full(n, g0), np.full(n, g1), np.full(n, g2))[0]) if vectorised \
        else X.rise_time2_1(g0, g1, g2)
    assert got == pytest.approx(_upward_root(g0, g1, g2), rel=1e-14)
    assert X.real_roots(np.array([g0]), np.array([g1]), np.array([g2]))[0]
    fall = X.fall_time2(np.array([-g0]), np.array([-g1]), np.array([-g2]))[0] if vectorised \
        else X.fall_time2_1(-g0, -g1, -g2)
    assert fall == got


@pytest.mark.parametrize("vectorised", [True, False])
def test_exponential_rise_times_whose_argument_overflows(vectorised):
    # g = -1e300 + 1e-9 (e^t - 1): alpha q = 1e309 overflows; the root is ln(1 + 1e309) = 309 ln 10
    got = float(X.rise_time(np.array([-1e300]), np.array([1e-9]), np.array([1.0]))[0]) if vectorised \
        else X.rise_time1(-1e300, 1e-9, 1.0)
    assert got == pytest.approx(309 * math.log(10), rel=1e-14)
    # at alpha = 0 the root 1e309 is beyond every float: no crossing (t_end is finite)
    assert X.rise_time1(-1e300, 1e-9, 0.0) == math.inf


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(*[st.one_of(st.sampled_from([0.0, 1.0, -1.0, 1e308, -1e308]),
                                      st.floats(-1e308, 1e308))] * 3), min_size=1, max_size=3 * X.SPARSE_ROOTS))
def test_quadratic_rise_times_of_huge_arrays_are_those_of_each_entry(rows):
    g0, g1, g2 = (np.array(col).reshape(1, -1) for col in zip(*rows))
    with np.errstate(all="ignore"):
        got = X.rise_time2(g0, g1, g2)
    assert got[0].tolist() == [X.rise_time2_1(*row) for row in rows]

@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(*[st.one_of(st.sampled_from([0.0, 1.0, -1.0]), st.floats(-1e3, 1e3))] * 3),
                min_size=1, max_size=3 * X.SPARSE_ROOTS))
def test_quadratic_rise_times_of_arrays_are_those_of_each_entry(rows):
    # the array arithmetic (many real roots) and the one-by-one one (few) give rise_time2_1's times
    g0, g1, g2 = (np.array(col).reshape(1, -1) for col in zip(*rows))
    got = X.rise_time2(g0, g1, g2)
    assert got.shape == g0.shape
    assert got[0].tolist() == [X.rise_time2_1(*row) for row in rows]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(*[st.one_of(st.sampled_from([0.0, 1.0, -1.0]), st.floats(-1e3, 1e3))] * 3, st.booleans()),
                min_size=1, max_size=3 * X.SPARSE_ROOTS))
def test_quadratic_rise_times_where_asked_are_those_of_each_entry(rows):
    # rise_time2_at solves the entries asked for (few one by one, many as arrays), inf
    # elsewhere; an entry without a real root (real_roots) has no finite rise time
    g0, g1, g2, asked = (np.array(col).reshape(1, -1) for col in zip(*rows))
    real = X.real_roots(g0, g1, g2)
    got = X.rise_time2_at(g0, g1, g2, asked & real)
    assert got[0].tolist() == [X.rise_time2_1(*row[:3]) if row[3] and ok else math.inf
                               for row, ok in zip(rows, real[0].tolist())]
    assert np.isinf(X.rise_time2(g0, g1, g2)[~real]).all()


def test_quadratic_rise_times_broadcast_scalar_operands():
    # g = -1 + t + t^2 rises through 0 at (sqrt(5) - 1) / 2; g = -4 + t^2 at 2
    got = X.rise_time2(np.array([[-1.0], [-4.0]]), np.array([[1.0], [0.0]]), 2.0)
    np.testing.assert_allclose(got[:, 0], [(math.sqrt(5) - 1) / 2, 2.0], rtol=1e-15)


def _trees():
    """Read-once and/or trees over atoms (numbered later) and constants."""
    leaf = st.one_of(st.just(("atom",)), st.booleans().map(lambda b: ("const", b)))
    return st.recursive(leaf, lambda kids: st.tuples(st.sampled_from(["and", "or"]),
                                                     st.lists(kids, min_size=2, max_size=3).map(tuple)), max_leaves=8)


def _numbered(tree, count):
    if tree[0] == "atom":
        count.append(None)
        return ("atom", len(count) - 1)
    if tree[0] == "const":
        return tree
    return (tree[0], tuple(_numbered(c, count) for c in tree[1]))


@settings(max_examples=300, deadline=None)
@given(_trees(), st.lists(st.sampled_from([0, 1, 2]), min_size=8, max_size=8))
def test_open_atoms_of_one_entry_are_those_of_the_array_version(shape_tree, statuses):
    count: list = []
    tree = _numbered(shape_tree, count)
    leaf = dict(enumerate(statuses[:len(count)]))
    arrays = {i: np.full((1, 1), s, dtype=np.int8) for i, s in leaf.items()}
    alive = X.open_atoms(tree, arrays, (1, 1))
    assert X.open_atoms1(tree, leaf) == [i for i in sorted(alive) if alive[i][0, 0]]
    assert X.status1(tree, leaf) == int(X.status(tree, arrays, (1, 1))[0, 0])


def test_open_atoms_after_constant_propagation():
    model = hyauto.loads(MODEL)
    p = A.plan_mode(model, model.automaton("Bot"), 0, A.moving_shared(model))
    b = dict(p.guards)[1]  # y <= 0 or n == 2
    shape = (1, 2)
    leaf = {0: np.full(shape, 2, np.int8), 1: np.array([[0, 1]], np.int8)}
    alive = X.open_atoms(b.tree, leaf, shape)
    # where n == 2 holds the guard holds whatever y does: y <= 0 does not matter there
    assert alive[0].tolist() == [[True, False]]
    assert X.truth(b.tree, {0: np.array([[0, 0]], np.int8), 1: np.array([[0, 1]], np.int8)}, shape).tolist() == [[False, True]]


def test_nudge_never_goes_back():
    assert X.nudge(1.0, lambda t: t >= 1.0) == 1.0
    t = X.nudge(1.0, lambda t: t > 1.0)
    assert 1.0 < t < 1.0 + 1e-15
    assert X.nudge(1.0, lambda t: False) is None


def test_one_component_path_agrees_with_the_family_arrays():
    """Crossing times computed for the whole family at once and one component at a time."""
    from hyauto.network import build_network
    from hyauto.sim.family import families
    from hyauto.sim.engine import Engine

    net = build_network(hyauto.load(Path(__file__).resolve().parent.parent / "models" / "swarm.ha", params={"N": 6}))
    state = net.initial_state(np.random.default_rng(3))
    fams, fam_of, local_of = families(net)
    together = Engine(net, fams, fam_of, local_of, True, state.v)
    together.refresh(range(6), 0.0, state.v, state.modes)
    alone = Engine(net, fams, fam_of, local_of, True, state.v)
    for c in range(6):
        alone.refresh([c], 0.0, state.v, state.modes)
    assert np.isfinite(together.next_t).all()
    np.testing.assert_allclose(alone.next_t, together.next_t, rtol=1e-14)
    for c in range(6):
        a, b = alone.guard_hit[c], together.guard_hit[c]
        assert (a.kind, a.atom, a.guard.edge if a.guard else None) == (b.kind, b.atom, b.guard.edge if b.guard else None)


def test_integer_comparisons_are_marked_exact_and_others_are_not():
    """``analysis.integral``: integers and booleans by + - *, comparisons, and/or/not and
    conditionals; a real read, a division, a power or a library call is not exact."""
    functions = {}
    names = {"n", "k", "j", "done", "arr"}

    def exact(text: str) -> bool:
        return A.integral(expr(text), names, functions)

    assert exact("n + 2 * k - 1") and exact("arr[j + 1] * -3") and exact("if done then n else -1")
    assert exact("not done and n < k") and exact("n == k or arr[n] != 2")
    assert not exact("n / 2") and not exact("n ^ 2") and not exact("abs(n)") and not exact("x + n")
    assert not exact("arr[x]") and not exact("1.5 * n") and not exact("sum i in 0..2: arr[i]")


SEATS = """
shared int taken = 2
shared int seats = 2
automaton Guest {
    continuous x = 0
    initial mode Walk { flow x' = 1 invariant x <= 10 }
    mode Seated {}
    edge sit: Walk -> Seated when taken < seats and x >= 0 do taken := taken + 1
    edge stop: Walk -> Walk when x >= 10 do x := 0
}
system { g: Guest() }
"""


def test_an_integer_comparison_on_its_boundary_is_definitely_false():
    """``taken < seats`` with taken == seats is false exactly, not "within the slack": the
    guest, past x >= 0, is not asked about its moves after a refresh (``Engine.possible``)."""
    from hyauto.network import build_network
    from hyauto.sim.engine import Engine, definite
    from hyauto.sim.family import families

    net = build_network(hyauto.loads(SEATS, "seats.ha"))
    state = net.initial_state(np.random.default_rng(0))
    fams, fam_of, local_of = families(net)
    sit = fams[0].modes[0].guards[0]
    taken, x_ge_0 = sit.cond.atoms
    assert taken.exact and not x_ge_0.exact
    assert definite(taken, np.array([[2.0, 1.0, np.nan]]), np.array([[2.0, 2.0, 2.0]])).tolist() == [[0, 1, 2]]
    eng = Engine(net, fams, fam_of, local_of, True, state.v)
    eng.refresh([0], 0.0, state.v, state.modes)
    assert eng.possible([0], state.v, state.modes) == []
    free = state.v.copy()
    free[net.position("seats")] = 3
    eng.refresh([0], 0.0, free, state.modes)
    assert eng.possible([0], free, state.modes) == [0]
