"""hyauto.builder: models built in Python equal the models parsed from the same text."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import hyauto
from hyauto import builder as B
from hyauto.errors import HyautoError, ModelErrors
from hyauto.lang.printer import format_model
from hyauto.model import expr as E
from hyauto.model import ir

DOC = Path(__file__).resolve().parent.parent / "docs" / "builder.md"


def _blocks(tag: str) -> list[str]:
    return re.findall(rf"```{tag}\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)


def _same(built: ir.Model, text: str) -> None:
    parsed = hyauto.loads(text)
    assert built == parsed
    assert repr(built) == repr(parsed)  # also tells 10 from 10.0


def test_documented_example_builds_the_documented_model():
    (code,) = _blocks("python")
    (text,) = _blocks("ha")
    namespace: dict = {}
    exec(compile(code, str(DOC), "exec"), namespace)  # our own documentation's Python, not model text
    ball = namespace["ball"]
    assert ball == hyauto.loads(text)
    assert format_model(ball) == text


def test_bouncing_ball_equals_its_text():
    ball = B.build(
        params={"g": 9.81, "e": 0.8},
        automata=[B.automaton(
            "Ball",
            variables=[B.continuous("h", init="10.0", domain=("0", "inf")), B.continuous("v", init=0.0)],
            modes=[B.mode("Fall", flow={"h": "v", "v": "-g"}, invariant="h >= 0", initial=True)],
            edges=[B.edge("Fall", "Fall", when="h <= 0 and v < 0", do={"v": "-e * v"}, name="bounce")],
        )],
        system=B.system(instances=[B.instance("ball", "Ball")]),
    )
    _same(ball, """
        param g = 9.81, e = 0.8
        automaton Ball {
            continuous h in [0, inf) = 10.0, v = 0.0
            initial mode Fall { flow h' = v, v' = -g  invariant h >= 0 }
            edge bounce: Fall -> Fall when h <= 0 and v < 0 do v := -e * v
        }
        system { ball: Ball() }
    """)


def test_every_helper_against_its_text():
    built = B.build(
        consts={"N": 3, "M": 2},
        params={"tau": 2.0, "W": 100, "fast": True},
        shared=[
            B.shared("k", "int", size="M", domain=(0, 5), init="randint(2, 5)"),
            B.shared("done", "bool", size="M", init=False),
            B.shared("ox", size="M", init="{1.5, W}"),
        ],
        channels=[B.channel("offer", broadcast=True, size="M"), B.channel("go")],
        functions=[B.function("dist", ["a", "b"], "hypot(a, b) + tau")],
        automata=[B.automaton(
            "Robot",
            params=[B.tparam("id", within=(0, "N - 1")), B.tparam("speed", 1.5)],
            variables=[
                B.continuous("x", init="uniform(0, W)", domain=(0, "W")),
                B.continuous("y", domain=("-inf", "inf")),
                B.clock("c", init=0),
                B.discrete("t", "int", init=-1, domain=(-1, "M - 1")),
                B.discrete("busy", "bool", init=False),
            ],
            modes=[
                B.mode("Explore", flow={"x": "speed"}, invariant="c <= 8", initial=True),
                B.mode("Work", final=True, urgent=True),
            ],
            edges=[
                B.edge("Explore", "Work", name="join", select={"j": (0, "M - 1")},
                       when="dist(x, y) <= 6 and not busy", on="offer[j]?",
                       do={"t": "j", "k[j]": "k[j] + 1", "busy": True},
                       priority="-dist(x, y) ^ 2", kind="reallocation"),
                B.edge("Work", "Explore", on="offer[0]!", when="ox[0] > 0 and y > 0 and t >= 0 and done[1] == fast"),
                B.edge("Work", "Work", on="go!"),
                B.edge("Work", "Work", on="go?", do={"c": 0}),
            ],
        )],
        system=B.system(
            instances=[B.instance("robots", "Robot", count="N", speed=2), B.instance("solo", "Robot", 1, 3)],
            goal="forall j in 0..M - 1: k[j] > 0",
            properties={"moving": "robots[0].Explore or solo.x > 0"},
        ),
    )
    _same(built, """
        const N = 3, M = 2
        param tau = 2.0, W = 100, fast = true
        shared int k[M] in 0..5 = randint(2, 5)
        shared bool done[M] = false
        shared real ox[M] = {1.5, W}
        broadcast channel offer[M]
        channel go
        fun dist(a, b) = hypot(a, b) + tau
        automaton Robot(id in 0..N - 1, speed = 1.5) {
            continuous x in [0, W] = uniform(0, W)
            continuous y in (-inf, inf)
            clock c = 0
            discrete int t in -1..M - 1 = -1
            discrete bool busy = false
            initial mode Explore { flow x' = speed  invariant c <= 8 }
            final urgent mode Work {}
            edge join: Explore -> Work select j in 0..M - 1
                when dist(x, y) <= 6 and not busy on offer[j]?
                do t := j, k[j] := k[j] + 1, busy := true
                priority -dist(x, y) ^ 2 kind reallocation
            edge Work -> Explore on offer[0]! when ox[0] > 0 and y > 0 and t >= 0 and done[1] == fast
            edge Work -> Work on go!
            edge Work -> Work on go? do c := 0
        }
        system {
            robots: Robot[N](speed = 2)
            solo: Robot(1, 3)
            goal: forall j in 0..M - 1: k[j] > 0
            property moving: robots[0].Explore or solo.x > 0
        }
    """)


def test_expr_parses_to_the_ir():
    assert B.expr("a - (b - c) * 2") == E.Binary(
        "-", E.Name("a"), E.Binary("*", E.Binary("-", E.Name("b"), E.Name("c")), E.Num(2)))
    assert B.expr("-x ^ 2") == E.Unary("-", E.Binary("^", E.Name("x"), E.Num(2)))


def test_numbers_become_literals():
    assert B.value(3, "w") == E.Num(3)
    assert B.value(-2.5, "w") == E.Unary("-", E.Num(2.5))
    assert B.value(float("-inf"), "w") == E.Unary("-", E.Name("inf"))
    assert B.value(True, "w") == E.BoolLit(True)
    with pytest.raises(HyautoError, match="w: NaN is not a value"):
        B.value(float("nan"), "w")
    with pytest.raises(HyautoError, match=r"w: \[1\] is not an expression"):
        B.value([1], "w")


def test_bad_expression_text_is_placed_with_a_caret():
    with pytest.raises(HyautoError) as info:
        B.mode("Fall", invariant="h >= ")
    err = info.value
    assert err.span.file == "<mode Fall, invariant>"
    assert (err.span.line, err.span.column) == (1, 5)
    assert str(err).splitlines()[1:] == ["h >= ", "    ^"]


def test_expr_reports_what_lowering_finds():
    with pytest.raises(HyautoError, match="too large"):
        B.expr("1e999")


@pytest.mark.parametrize("call, message", [
    (lambda: B.edge("A", "B", on="go"), r"<edge A -> B, on>: a sync ends with '!' \(send\) or '\?' \(receive\)"),
    (lambda: B.edge("A", "B", kind="solid"), r"<edge A -> B>: unknown edge kind 'solid'"),
    (lambda: B.edge("A", "B", name="e", do={"f(x)": 1}), r"<edge e, do>: 'f\(x\)' is not a variable"),
    (lambda: B.discrete("t", "integer"), r"variable 't': unknown type 'integer'"),
    (lambda: B.continuous("x", domain=(0,)), r"<variable x, domain>: a domain is a pair"),
    (lambda: B.tparam("id", within=3), r"parameter 'id': within is a pair"),
])
def test_helper_errors_name_the_thing(call, message):
    with pytest.raises(HyautoError, match=message):
        call()


def _ball(**edge_parts) -> ir.Model:
    return B.model(
        automata=[B.automaton(
            "Ball",
            variables=[B.continuous("h", init=1)],
            modes=[B.mode("Fall", flow={"h": -1}, invariant="h >= 0", initial=True)],
            edges=[B.edge("Fall", "Fall", name="bounce", **edge_parts)],
        )],
        system=B.system(instances=[B.instance("ball", "Ball")]),
    )


def test_check_returns_a_valid_model_unchanged():
    m = _ball(when="h <= 0", do={"h": 1})
    assert B.check(m) is m


def test_check_errors_of_a_built_model_name_their_place():
    with pytest.raises(HyautoError) as info:
        B.check(_ball(when="h + 1"))
    assert str(info.value) == "<edge bounce, when>:1:1: a guard must be a bool, but this is a number"


def test_check_raises_every_error():
    with pytest.raises(ModelErrors) as info:
        B.check(_ball(when="hh <= 0", do={"g": 1}))
    messages = [e.message for e in info.value.errors]
    assert "unknown name 'hh' (did you mean 'h'?)" in messages
    assert any("unknown variable 'g'" in m for m in messages)
    assert all(e.span is not None and e.span.file.startswith("<edge bounce") for e in info.value.errors)


def test_check_errors_about_declarations_name_them():
    m = B.model(automata=[B.automaton("Ball", modes=[B.mode("Fall")])],
                system=B.system(instances=[B.instance("ball", "Ball")]))
    with pytest.raises(HyautoError, match="automaton 'Ball' has no initial mode"):
        B.check(m)
