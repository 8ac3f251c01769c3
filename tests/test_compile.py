"""The expression compiler against hand-computed values.

Expressions are parsed from text (``start="expr"``), compiled under a scope of fixed
values and evaluated; every expected value below is worked out by hand from the
grammar's precedence (``^`` binds tighter than unary minus, and is right-associative;
``%`` is a floored modulo, as in Python and numpy).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from hyauto.errors import HyautoError
from hyauto.lang.parser import parse_tree
from hyauto.lang.syntax import to_expr
from hyauto.model import expr as E
from hyauto.model.compile import MAX_RANGE, MappingScope, compile_expr, const_eval
from hyauto.model.ir import Function


def expr(text: str) -> E.Expr:
    return to_expr(parse_tree(text, "e.ha", start="expr"), "e.ha", text)


FUNCTIONS = {
    "sq": Function("sq", ("a",), expr("a * a")),
    "f": Function("f", ("a", "b"), expr("sq(a) + b")),
    "inc": Function("inc", ("j",), expr("j + 1")),
    "shift": Function("shift", ("a",), expr("a + N")),
    "positive": Function("positive", ("a",), expr("a > 0")),
}


def ev(text: str, **values):
    values.setdefault("N", 10)
    return compile_expr(expr(text), MappingScope(values, FUNCTIONS))(None)


@pytest.mark.parametrize("text, value", [
    ("1 + 2 * 3", 7),
    ("(1 + 2) * 3", 9),
    ("10 - 2 - 3", 5),
    ("100 / 10 / 5", 2),
    ("7 / 2", 3.5),
    ("7 % 3", 1),
    ("-7 % 3", 2),
    ("7.5 % 2", 1.5),
    ("2 * 7 % 4", 2),
    ("2 ^ 3 ^ 2", 512),
    ("-2 ^ 2", -4),
    ("2 ^ -1", 0.5),
    ("2 * 3 ^ 2", 18),
    ("(2 * 3) ^ 2", 36),
    ("4 ^ 0.5", 2.0),
    ("1 + -2", -1),
    ("- -3", 3),
    ("2 ^ 2000", math.inf),
    ("(-2) ^ 2001", -math.inf),
    ("10.0 ^ 400", math.inf),
])
def test_arithmetic_and_precedence(text, value):
    assert ev(text) == value


@pytest.mark.parametrize("text, where", [
    ("1 / 0", "division by zero"),
    ("5 % (3 - 3)", "modulo by zero"),
    ("0 ^ -1", "zero raised to a negative power"),
])
def test_division_by_zero_is_a_positioned_error(text, where):
    with pytest.raises(HyautoError, match=where) as info:
        ev(text)
    assert (info.value.line, info.value.column) == (1, 1)
    assert info.value.span.end_column == len(text) + 1


def test_error_points_at_the_inner_division():
    with pytest.raises(HyautoError) as info:
        ev("1 + 2 / (N - 10)")
    assert (info.value.line, info.value.column) == (1, 5)


def test_constant_parts_are_folded_but_errors_wait_for_evaluation():
    scope = MappingScope({"N": 10, "x": 3}, FUNCTIONS)
    folded = compile_expr(expr("2 ^ 3 * N - -1"), scope)
    assert folded.constant_value == 81 and folded(None) == 81
    getter = compile_expr(expr("1 / (N - 10)"), scope)  # compiling does not raise
    with pytest.raises(HyautoError, match="division by zero"):
        getter(None)
    assert compile_expr(expr("if x > 2 then 1 else 1 / 0"), scope)(None) == 1


def test_negative_base_with_fractional_power_is_nan():
    assert math.isnan(ev("(-8) ^ (1 / 3)"))


@pytest.mark.parametrize("text, value", [
    ("1 < 2", True), ("2 < 2", False), ("2 <= 2", True), ("3 > 2", True), ("2 >= 3", False),
    ("3 == 3.0", True), ("1 != 1", False), ("true == false", False), ("1 + 1 == 2", True),
    ("not true", False), ("not (1 > 2)", True),
    ("true and false", False), ("true or false", True), ("false or false", False),
    ("not true or true", True), ("true or true and false", True),
])
def test_comparisons_and_logic(text, value):
    assert ev(text) is value or ev(text) == value
    assert isinstance(ev(text), bool)


@pytest.mark.parametrize("text, value", [
    ("false and 1 / 0 > 0", False),
    ("true or 1 / 0 > 0", True),
    ("if true then 1 else 1 / 0", 1),
    ("if 1 > 2 then 1 / 0 else 20", 20),
])
def test_and_or_if_do_not_evaluate_the_other_side(text, value):
    assert ev(text) == value


def test_and_evaluates_its_right_side_when_it_must():
    with pytest.raises(HyautoError, match="division by zero"):
        ev("true and 1 / 0 > 0")


X = np.array([1.0, 2.0, 3.0, 4.0])
B = np.array([False, True, False, True])


@pytest.mark.parametrize("text, value", [
    ("x > 2 and not b", [False, False, True, False]),
    ("x > 2 or b", [False, True, True, True]),
    ("b and x < 4", [False, True, False, False]),
    ("true and b", [False, True, False, True]),
    ("false or b", [False, True, False, True]),
    ("not b", [True, False, True, False]),
    ("x == 2 or x == 4", [False, True, False, True]),
    ("if x > 2 then x else -x", [-1, -2, 3, 4]),
    ("if b then 1 else 0", [0, 1, 0, 1]),
    ("x % 3", [1, 2, 0, 1]),
    ("x ^ 2 - 1", [0, 3, 8, 15]),
    ("2 ^ x", [2, 4, 8, 16]),
    ("x / 2", [0.5, 1, 1.5, 2]),
])
def test_element_wise_over_a_family(text, value):
    out = ev(text, x=X, b=B)
    assert isinstance(out, np.ndarray)
    np.testing.assert_array_equal(out, np.array(value))


def test_division_by_zero_in_a_family_gives_inf_not_an_error():
    np.testing.assert_array_equal(ev("1 / x", x=np.array([0.0, 2.0])), [math.inf, 0.5])


@pytest.mark.parametrize("text, value", [
    ("forall j in 0..3: j < 4", True),
    ("forall j in 0..3: j < 3", False),
    ("exists j in 0..3: j == 2", True),
    ("exists j in 0..3: j == 7", False),
    ("forall j in 1..0: false", True),
    ("exists j in 1..0: true", False),
    ("sum j in 1..4: j ^ 2", 30),
    ("sum j in 1..0: j", 0),
    ("count j in 0..9: j % 3 == 0", 4),
    ("sum i in 1..3: sum j in 1..i: j", 10),
    ("sum j in 0..N - 8: j", 3),
    ("exists j in 0..2: forall i in 0..j: i < 2", True),
    ("(sum j in 1..3: j) * 2", 12),
])
def test_quantifiers_on_scalars(text, value):
    assert ev(text) == value


@pytest.mark.parametrize("text, value", [
    ("forall j in 0..1: x > j", [False, True, True, True]),
    ("exists j in 3..4: x == j", [False, False, True, True]),
    ("sum j in 0..2: x * j", [3, 6, 9, 12]),
    ("count j in 0..3: x > j", [1, 2, 3, 4]),
    ("forall j in 0..1: b or j > 5", [False, True, False, True]),
])
def test_quantifiers_with_array_bodies(text, value):
    np.testing.assert_array_equal(ev(text, x=X, b=B), np.array(value))


def test_quantifier_variable_is_restored_after_the_quantifier():
    assert ev("(sum j in 1..2: j) + j", j=100) == 103


@pytest.mark.parametrize("text, message", [
    ("sum j in 0..2.5: j", "needs integer bounds, got 2.5"),
    ("forall j in 0..inf: true", "needs integer bounds, got inf"),
    (f"sum j in 0..{MAX_RANGE}: j", f"ranges over {MAX_RANGE + 1} values"),
])
def test_quantifier_ranges_are_checked(text, message):
    with pytest.raises(HyautoError, match=message):
        ev(text)


@pytest.mark.parametrize("text, value", [
    ("sq(3)", 9),
    ("f(3, 1)", 10),
    ("f(f(1, 1), 2)", 6),
    ("sq(sq(2))", 16),
    ("sum j in 0..2: inc(j * 2)", 9),
    ("shift(1)", 11),
    ("positive(-1) or positive(2)", True),
])
def test_user_functions(text, value):
    assert ev(text) == value


def test_function_parameters_do_not_leak_into_callers():
    # 'a' is sq's parameter; outside sq the caller's 'a' is read.
    assert ev("sq(2) + a", a=100) == 104


def test_function_body_does_not_see_the_callers_bound_variables():
    body_reads_j = {"g": Function("g", ("a",), expr("a + j"))}
    with pytest.raises(HyautoError, match="'j' is not a constant here"):
        compile_expr(expr("sum j in 0..1: g(j)"), MappingScope({}, body_reads_j))(None)


def test_functions_over_arrays():
    np.testing.assert_array_equal(ev("f(x, 1)", x=X), [2, 5, 10, 17])


@pytest.mark.parametrize("text, value", [
    ("min(3, 1, 2)", 1),
    ("max(3, 1, 2)", 3),
    ("min(2, 5)", 2),
    ("max(-1, -7, -3, -2)", -1),
    ("clip(5, 0, 3)", 3),
    ("clip(-1, 0, 3)", 0),
    ("clip(2, 0, 3)", 2),
    ("floor(-1.5)", -2),
    ("ceil(-1.5)", -1),
    ("floor(2.7)", 2),
    ("ceil(2.1)", 3),
    ("floor(inf)", math.inf),
    ("abs(-3)", 3),
    ("hypot(3, 4)", 5),
    ("sqrt(16)", 4),
    ("exp(0)", 1),
    ("log(1)", 0),
    ("log(0)", -math.inf),
    ("exp(1000)", math.inf),
    ("sin(0)", 0),
    ("cos(0)", 1),
    ("tan(0)", 0),
])
def test_math_library(text, value):
    assert ev(text) == value


@pytest.mark.parametrize("text, value", [
    ("atan2(1, 1)", math.pi / 4),
    ("atan2(1, -1)", 3 * math.pi / 4),
    ("atan2(-1, 0)", -math.pi / 2),
    ("cos(pi)", -1),
    ("exp(log(5))", 5),
    ("sin(pi / 6)", 0.5),
])
def test_math_library_approximately(text, value):
    assert ev(text) == pytest.approx(value, abs=1e-12)


@pytest.mark.parametrize("text", ["sqrt(-1)", "log(-1)", "floor(0 * inf)"])
def test_math_library_nan(text):
    assert math.isnan(ev(text))


@pytest.mark.parametrize("text, value", [
    ("min(x, 2)", [1, 2, 2, 2]),
    ("max(x, 2, 3)", [3, 3, 3, 4]),
    ("clip(x, 2, 3)", [2, 2, 3, 3]),
    ("sqrt(x * x)", [1, 2, 3, 4]),
    ("floor(x / 2)", [0, 1, 1, 2]),
    ("hypot(x, 0)", [1, 2, 3, 4]),
    ("abs(-x)", [1, 2, 3, 4]),
])
def test_math_library_over_arrays(text, value):
    np.testing.assert_array_equal(ev(text, x=X), np.array(value, dtype=float))


def test_pi_and_inf():
    assert ev("pi") == math.pi
    assert ev("-inf") == -math.inf
    assert ev("inf > 1e308")


K = [10, 20, 30]


@pytest.mark.parametrize("text, value", [("k[0]", 10), ("k[2]", 30), ("k[1 + 1]", 30), ("k[2.0]", 30)])
def test_index(text, value):
    assert ev(text, k=K) == value


@pytest.mark.parametrize("text, message", [
    ("k[3]", "index 3 out of bounds (size 3)"),
    ("k[-1]", "index -1 out of bounds (size 3)"),
    ("k[0.5]", "index 0.5 is not an integer"),
    ("k[inf]", "index inf is not an integer"),
    ("n[0]", "indexing a value that is not an array"),
])
def test_index_errors_are_positioned(text, message):
    with pytest.raises(HyautoError, match=re.escape(message)) as info:
        ev(text, k=K, n=5)
    assert (info.value.line, info.value.column) == (1, 1)
    assert info.value.span.end_column == len(text) + 1


def test_index_by_a_family_of_indices():
    np.testing.assert_array_equal(ev("k[i]", k=K, i=np.array([2, 0, 1])), [30, 10, 20])
    with pytest.raises(HyautoError, match="out of bounds"):
        ev("k[i]", k=K, i=np.array([0, 3]))


def test_const_eval_reads_constants_and_refuses_other_names():
    assert const_eval(expr("N * 2 + M"), {"N": 3, "M": 1}) == 7
    with pytest.raises(HyautoError, match="'x' is not a constant here") as info:
        const_eval(expr("1 + x"), {})
    assert info.value.column == 5


def test_random_draws_and_members_need_a_context():
    with pytest.raises(HyautoError, match="random draw 'uniform'"):
        ev("uniform(0, 1)")
    with pytest.raises(HyautoError, match="instance members"):
        ev("a.x")
