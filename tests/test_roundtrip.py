"""Round-trip properties: print, parse back, get the same model; format twice, same text."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hyauto
from hyauto.builder import expr
from hyauto.errors import HyautoWarning
from hyauto.lang.check import check_model
from hyauto.lang.printer import format_expr, format_model, format_source, parse_for_format
from hyauto.model import expr as E
from hyauto.model import ir
from strategies import any_expressions, models

MODELS = sorted((Path(__file__).resolve().parent.parent / "models").glob("*.ha"))

FAST = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _errors(m: ir.Model) -> list[str]:
    return [str(f) for f in check_model(m) if not isinstance(f, HyautoWarning)]


def _round_trip(m: ir.Model) -> None:
    assert not _errors(m), format_model(m)
    text = format_model(m)
    back = hyauto.loads(text)
    assert back == m
    assert repr(back) == repr(m)  # repr also tells the int 1 from the real 1.0
    assert format_source(text) == text


@FAST
@given(models())
def test_generated_models_are_valid_and_round_trip(m):
    _round_trip(m)


@pytest.mark.slow
@SLOW
@given(models(max_automata=3))
def test_generated_models_round_trip_many(m):
    _round_trip(m)


# ---------------------------------------------------------------- comments

@st.composite
def commented(draw):
    """A generated model's text with comments put at line ends, on their own lines and
    between tokens; returns the text and the comments in order."""
    lines = format_model(draw(models())).splitlines()
    out, comments = [], []

    def note(block: bool) -> str:
        n = len(comments)
        text = (f"/* c{n}\n   more */" if draw(st.booleans()) else f"/* c{n} */") if block else f"// c{n}"
        comments.append(text)
        return text

    for line in lines:
        for _ in range(draw(st.integers(0, 2))):
            indent = " " * draw(st.integers(0, 8))
            out.append(indent + note(draw(st.booleans())))
            if draw(st.integers(0, 3)) == 0:
                out.append("")
        spaces = [i for i, c in enumerate(line) if c == " "]
        if spaces and draw(st.integers(0, 3)) == 0:
            at = draw(st.sampled_from(spaces))
            line = f"{line[:at]} /* c{len(comments)} */{line[at:]}"
            comments.append(f"/* c{len(comments)} */")
        if draw(st.integers(0, 2)) == 0:
            line += " " + note(draw(st.booleans()))
        out.append(line)
    if draw(st.booleans()):
        out.append(note(draw(st.booleans())))
    return "\n".join(out) + "\n", comments


@FAST
@given(commented())
def test_comments_survive_formatting_in_order(case):
    text, comments = case
    out = format_source(text)
    assert parse_for_format(out) == parse_for_format(text)
    at = 0
    for c in comments:  # a canonical text is not reordered, so neither are its comments
        found = out.find(c, at)
        assert found >= 0, (c, out)
        at = found + len(c)
    assert format_source(out) == out


# ---------------------------------------------------------------- shipped models

@pytest.mark.parametrize("path", MODELS, ids=[p.name for p in MODELS])
def test_shipped_models_round_trip_and_are_fmt_stable(path):
    text = path.read_text(encoding="utf-8")
    model = hyauto.loads(text, filename=str(path))
    out = format_source(text, str(path))
    assert hyauto.loads(out) == model
    assert format_source(out, str(path)) == out
    assert all(c.text.rstrip() in out for c in model.comments)


# ---------------------------------------------------------------- expressions

def _parsed(text: str) -> E.Expr:
    return expr(text)


@FAST
@given(any_expressions())
def test_expressions_print_and_parse_back(e):
    text = format_expr(e)
    back = _parsed(text)
    assert back == e
    assert repr(back) == repr(e)
    assert format_expr(back) == text


a, b, c, x = E.Name("a"), E.Name("b"), E.Name("c"), E.Name("x")
p, q = E.Name("p"), E.Name("q")
two = E.Num(2)


def _bin(op, left, right):
    return E.Binary(op, left, right)


TRAPS = [
    (_bin("-", a, _bin("-", b, c)), "a - (b - c)"),
    (_bin("-", _bin("-", a, b), c), "a - b - c"),
    (_bin("/", a, _bin("*", b, c)), "a / (b * c)"),
    (_bin("*", _bin("+", a, b), c), "(a + b) * c"),
    (E.Unary("-", _bin("^", x, two)), "-x ^ 2"),
    (_bin("^", E.Unary("-", x), two), "(-x) ^ 2"),
    (_bin("^", x, E.Unary("-", two)), "x ^ -2"),
    (_bin("^", a, _bin("^", b, c)), "a ^ b ^ c"),
    (_bin("^", _bin("^", a, b), c), "(a ^ b) ^ c"),
    (E.Unary("-", E.Unary("-", x)), "--x"),
    (_bin("-", a, E.Unary("-", b)), "a - -b"),
    (_bin("and", E.Unary("not", p), q), "not p and q"),
    (E.Unary("not", _bin("and", p, q)), "not (p and q)"),
    (E.Unary("not", _bin("<", a, b)), "not a < b"),
    (_bin("or", _bin("<", a, b), _bin("and", _bin(">=", b, c), p)), "a < b or b >= c and p"),
    (_bin("and", _bin("or", p, q), p), "(p or q) and p"),
    (_bin("==", _bin("<", a, b), _bin("<", b, c)), "(a < b) == (b < c)"),
    (_bin("+", E.Cond(p, a, b), c), "(if p then a else b) + c"),
    (E.Cond(p, a, _bin("+", b, c)), "if p then a else b + c"),
    (E.Cond(E.Cond(p, q, p), a, b), "if if p then q else p then a else b"),
    (_bin("and", E.Quant("forall", "j", E.Num(0), two, p), q), "(forall j in 0..2: p) and q"),
    (E.Quant("sum", "j", _bin("-", a, E.Num(1)), E.Cond(p, a, b), E.Name("j")), "sum j in a - 1..(if p then a else b): j"),
    (_bin("*", E.Quant("count", "j", E.Num(0), a, p), two), "(count j in 0..a: p) * 2"),
    (E.Member(E.Index(E.Name("r"), E.Num(0)), "Idle"), "r[0].Idle"),
    (E.Index(E.Name("v"), _bin("+", a, E.Num(1))), "v[a + 1]"),
    (E.Call("max", (E.Cond(p, a, b), _bin("^", E.Unary("-", a), two))), "max(if p then a else b, (-a) ^ 2)"),
    (E.Num(1.5e-07), "1.5e-07"),
    (E.Num(1e22), "1.0e+22"),
]


@pytest.mark.parametrize("tree, text", TRAPS, ids=[t for _, t in TRAPS])
def test_precedence_traps(tree, text):
    assert format_expr(tree) == text
    assert _parsed(text) == tree


# ---------------------------------------------------------------- names

@pytest.mark.parametrize("name", ["counter", "summary", "trueish", "falsey", "forall_x", "exists1"])
def test_names_that_start_with_a_keyword(name):
    m = hyauto.loads(f"const {name} = 1\nconst b = {name} + 1")
    assert m.consts[1].value == E.Binary("+", E.Name(name), E.Num(1))
