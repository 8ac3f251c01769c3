"""Names and const values: one namespace for the global declarations (consts, params,
shared variables, channels, functions, instances), no template name hiding a global
one, and const values that stay real numbers.

Each bad model has one fault, reported once: the error names the later (or inner)
declaration, at its line and column, and shows it with a caret.
"""

from __future__ import annotations

import math

import pytest

import hyauto
from hyauto.errors import HyautoError, HyautoWarning
from hyauto.lang.load import analyse

A = "automaton A {\n    initial mode M {}\n}\n"
SYSTEM = "system { a: A() }\n"


def _errors(text: str) -> list[HyautoError]:
    _, findings = analyse(text, "m.ha")
    return [f for f in findings if not isinstance(f, HyautoWarning)]


def _error(text: str) -> HyautoError:
    errors = _errors(text)
    assert len(errors) == 1, [str(e) for e in errors]
    return errors[0]


def _caret(err: HyautoError) -> str:
    """The caret line under the source line: where the error points."""
    return err.context().split("\n")[1]


# ---------------------------------------------------------------- one global namespace

# (id, source, message, line, column): the second declaration in the source is the one at fault
GLOBAL_CLASHES = [
    ("const-then-function", "const a = 3\nfun a(x) = x\n",
     "'a' is already declared as a const at line 1, column 7", 2, 5),
    ("function-then-const", "fun a(x) = x\nconst b = 1, a = 3\n",
     "'a' is already declared as a function at line 1, column 5", 2, 14),
    ("param-then-function", "param a = 3\nfun a(x) = x\n",
     "'a' is already declared as a param at line 1, column 7", 2, 5),
    ("shared-then-function", "shared int a = 0\nfun a(x) = x + a\n",
     "'a' is already declared as a shared variable at line 1, column 12", 2, 5),
    ("param-then-const", "param N = 2\nconst N = 1\n",
     "'N' is already declared as a param at line 1, column 7", 2, 7),
    ("const-then-channel", "const c = 1\nchannel c\n",
     "'c' is already declared as a const at line 1, column 7", 2, 9),
    ("channel-then-param", "channel c\nparam c = 1\n",
     "'c' is already declared as a channel at line 1, column 9", 2, 7),
    ("shared-then-channel", "shared bool c = false\nbroadcast channel c[2]\n",
     "'c' is already declared as a shared variable at line 1, column 13", 2, 19),
    ("function-then-channel", "fun c(x) = x\nchannel c\n",
     "'c' is already declared as a function at line 1, column 5", 2, 9),
    ("channel-then-function", "channel c\nfun c(x) = x\n",
     "'c' is already declared as a channel at line 1, column 9", 2, 5),
]


@pytest.mark.parametrize("text, message, line, column", [c[1:] for c in GLOBAL_CLASHES],
                         ids=[c[0] for c in GLOBAL_CLASHES])
def test_global_declarations_share_one_namespace(text, message, line, column):
    err = next(e for e in _errors(text) if "already declared" in e.message)
    assert err.message == message
    assert (err.line, err.column) == (line, column)
    assert str(err).startswith(f"m.ha:{line}:{column}: {message}\n")
    assert _caret(err) == " " * (column - 1) + "^"
    with pytest.raises(HyautoError):
        hyauto.loads(text, "m.ha")


def test_a_const_and_a_function_of_one_name_are_one_error_with_a_caret():
    err = _error("const a = 3\nfun a(x) = x\n")
    assert str(err) == "m.ha:2:5: 'a' is already declared as a const at line 1, column 7\nfun a(x) = x\n    ^"


def test_a_name_declared_again_is_reported_where_it_comes_later_whatever_the_kinds():
    text = "fun f(x) = x\nconst N = 1\nchannel N\nparam f = 2\n"
    assert [(e.line, e.column, e.message) for e in _errors(text)] == [
        (3, 9, "'N' is already declared as a const at line 2, column 7"),
        (4, 7, "'f' is already declared as a function at line 1, column 5"),
    ]


def test_an_instance_cannot_have_the_name_of_a_channel_or_a_function():
    err = _error("channel a\n" + A + SYSTEM)
    assert err.message == "'a' is already declared as a channel at line 1, column 9"
    assert (err.line, err.column) == (5, 10)
    err = _error("fun a(x) = x\n" + A + SYSTEM)
    assert err.message == "'a' is already declared as a function at line 1, column 5"


# ---------------------------------------------------------------- channels and local names

def test_a_clock_cannot_have_the_name_of_a_channel():
    text = "channel c\n\nautomaton A {\n    clock c = 0\n    initial mode M { invariant c <= 1 }\n}\n" + SYSTEM
    err = _error(text)
    assert err.message == "variable 'c' of 'A' hides the channel 'c' declared at line 1, column 9; rename one of them"
    assert (err.line, err.column) == (4, 11)
    assert _caret(err) == " " * 10 + "^"


@pytest.mark.parametrize("decl, kind", [("channel c", "channel"), ("fun c(x) = x", "function")])
def test_template_names_cannot_hide_a_channel_or_a_function(decl, kind):
    at = "line 1, column 9" if kind == "channel" else "line 1, column 5"
    param = _error(f"{decl}\nautomaton A(c = 1) {{\n    initial mode M {{ invariant c > 0 }}\n}}\n" + SYSTEM)
    assert param.message == f"parameter 'c' of 'A' hides the {kind} 'c' declared at {at}; rename one of them"
    assert (param.line, param.column) == (2, 13)
    select = _error(f"{decl}\n" + "automaton A {\n    initial mode M {}\n    edge M -> M select c in 0..1 when c > 0\n}\n" + SYSTEM)
    assert select.message == f"select variable 'c' hides the {kind} 'c' declared at {at}; rename one of them"
    assert (select.line, select.column) == (4, 24)


def test_a_select_variable_cannot_hide_a_const_or_a_param():
    for decl in ("const j = 1", "param j = 1"):
        err = _error(f"{decl}\n" + "automaton A {\n    initial mode M {}\n    edge M -> M select j in 0..1 when j > 0\n}\n" + SYSTEM)
        assert err.message.startswith("select variable 'j' hides the ")
        assert (err.line, err.column) == (4, 24)


def test_a_channel_used_beside_variables_of_other_names_is_fine():
    text = ("channel go\nshared int n = 0\n\nautomaton A {\n    clock c = 0\n    initial mode M { invariant c <= 1 }\n"
            "    edge M -> M when c >= 1 and n >= 0 on go! do c := 0\n    edge M -> M on go?\n}\n" + SYSTEM)
    assert _errors(text) == []


# ---------------------------------------------------------------- bound variables

def test_quantifier_variables_and_function_parameters_may_reuse_global_names():
    """They are bound in one expression, their body, and hide the name only there (as
    tests/test_check.py's SHADOWING model has it for consts): a channel or a function
    of that name is no exception."""
    text = ("channel go\nfun f(x) = x + 1\nfun g(go) = go * 2\nconst s = (sum go in 0..2: go) + (sum f in 0..1: f(f))\n"
            "automaton A {\n    initial mode M {}\n    edge M -> M when forall go in 0..1: go >= 0 on go!\n"
            "    edge M -> M when g(s) > 0 on go?\n}\n" + SYSTEM)
    assert _errors(text) == []


# ---------------------------------------------------------------- values beyond any real

@pytest.mark.parametrize("value, sign", [
    ("10 ^ 1000", ""), ("10.0 ^ 400", ""), ("1e308 * 10", ""), ("-(1e308 + 1e308)", "-"), ("exp(1000)", ""),
    ("log(0)", "-"), ("sum i in 0..3: 1e308", ""), ("f(1e300)", ""), ("big * big", ""),
])
def test_a_const_that_overflows_to_infinity_is_an_error(value, sign):
    text = f"fun f(x) = x * 1e300\nconst big = 1e200\nconst a = {value}\nconst b = a + 1\n"
    err = _error(text)
    assert err.message == (f"the value of 'a' is beyond any real number: it comes out as {sign}inf "
                           f"(write '{sign}inf' if infinity is meant)")
    assert (err.line, err.column) == (3, 11)
    assert _caret(err) == " " * 10 + "^" + "~" * (len(value) - 1)


def test_a_param_that_overflows_to_infinity_is_an_error():
    err = _error("param p = 1e300 ^ 2\n")
    assert err.message.startswith("the value of 'p' is beyond any real number: it comes out as inf")
    assert (err.line, err.column) == (1, 11)


def test_a_literal_beyond_any_real_is_one_error_and_both_messages_say_inf():
    literal = _error("const a = 1e400\n")
    assert "write 'inf' for infinity" in literal.message
    assert "write 'inf' if infinity is meant" in _error("const a = 1e200 * 1e200\n").message


@pytest.mark.parametrize("text", [
    "const a = inf\n", "const a = -inf\n", "const a = 2 * inf\n", "const b = inf\nconst a = b * 2\n",
    "fun f(x) = x * inf\nconst a = f(1)\n", "const a = 1e308 * 1.5\n",
])
def test_infinity_meant_and_finite_values_are_fine(text):
    assert _errors(text) == []


def test_a_param_set_to_infinity_from_outside_is_fine():
    model = hyauto.loads("param p = 1.0\nconst q = p * 2\n", params={"p": math.inf})
    assert model.params[0].value == hyauto.loads("const r = inf\n").consts[0].value
