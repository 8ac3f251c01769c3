"""The bundled models: they load cleanly and say what the paper and the issue say.

Structural facts of ``cooperative_transport.ha`` are checked against Figure 2 of
Chaimowicz, Campos and Kumar (five roles; solid arrows = allocations, dashed arrows =
reallocations, as listed in its Section 3); numeric facts against values computed by
hand from the formulas stated in the models' comments.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

import hyauto
from hyauto.lang.load import analyse, read_source
from hyauto.lang.parser import parse_tree
from hyauto.lang.printer import format_expr, format_model
from hyauto.lang.syntax import to_expr
from hyauto.model import expr as E
from hyauto.model.compile import const_eval

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"
BALL = MODELS / "bouncing_ball.ha"
THERMOSTAT = MODELS / "thermostat.ha"
TRANSPORT = MODELS / "cooperative_transport.ha"
EXAMPLE = ROOT / "examples" / "inspect_model.py"
SHIPPED = [BALL, THERMOSTAT, TRANSPORT]

ROLES = {"Explore", "AttachLead", "Approach", "Attach", "Transport"}
ALLOCATIONS = Counter([
    ("Explore", "AttachLead"),   # senses an object
    ("Approach", "Attach"),      # the object is within reach
    ("Attach", "Transport"),     # enough robots attached
    ("AttachLead", "Transport"),
    ("Transport", "Explore"),    # delivered
    # Not in Figure 2 but in the protocol of the study (issue: "an explorer that senses an
    # object becomes its leader, or joins it when it already has one"): joining is found,
    # not offered, so it is an allocation.
    ("Explore", "Approach"),
])
REALLOCATIONS = Counter([
    ("Explore", "Approach"),     # volunteers and is recruited
    ("Attach", "Approach"),      # a better offer
    ("AttachLead", "Approach"),  # no attachers, a better offer
    ("Approach", "AttachLead"),  # finds a new object worth more
    ("Approach", "Approach"),    # object i -> object j
])


def value(text: str, values: dict, model=None):
    """Evaluate an expression written in the language, names bound by ``values``."""
    node = to_expr(parse_tree(text, start="expr"), "<test>", text)
    functions = {f.name: f for f in model.functions} if model is not None else {}
    return const_eval(node, values, functions)


def evaluate(node: E.Expr, values: dict):
    return const_eval(node, values, {})


def params_of(model) -> dict[str, object]:
    return {p.name: const_eval(p.value, {}, {}) for p in model.params}


def without_comment_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if not line.lstrip().startswith("//")]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_model_loads_with_no_findings(path: Path) -> None:
    model, findings = analyse(read_source(path), str(path))
    assert [str(f) for f in findings] == []
    assert hyauto.load(path) == model


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_model_text_is_canonical_apart_from_comments(path: Path) -> None:
    text = read_source(path)
    assert without_comment_lines(format_model(hyauto.load(path))) == without_comment_lines(text)


def test_cli_checks_the_shipped_models() -> None:
    result = subprocess.run([sys.executable, "-m", "hyauto", "check", *map(str, SHIPPED)],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert result.stdout.strip() == "ok: 3 files checked"


# ---- bouncing ball


def test_ball_params_have_the_stated_defaults() -> None:
    assert params_of(hyauto.load(BALL)) == {"g": 9.81, "e": 0.8, "h0": 10}


def test_ball_falls_and_bounces() -> None:
    ball = hyauto.load(BALL).automaton("Ball")
    h, v = (ball.variables[0], ball.variables[1])
    assert (h.name, h.kind, format_expr(h.init), v.name, format_expr(v.init)) == ("h", "continuous", "h0", "v", "0")
    assert (evaluate(h.domain.lo, {}), evaluate(h.domain.hi, {}), h.domain.hi_closed) == (0, float("inf"), False)
    fall = ball.mode("Fall")
    assert fall.initial and [m.name for m in ball.modes] == ["Fall"]
    state = {"h": 3.0, "v": -2.0, "g": 9.81, "e": 0.8}
    assert {format_expr(f.target): evaluate(f.rhs, state) for f in fall.flows} == {"h": -2.0, "v": -9.81}
    (bounce,) = ball.edges
    assert (bounce.name, bounce.source, bounce.target) == ("bounce", "Fall", "Fall")
    assert evaluate(bounce.guard, {"h": 0.0, "v": -4.0}) is True
    assert evaluate(bounce.guard, {"h": 0.0, "v": 4.0}) is False
    assert evaluate(bounce.guard, {"h": 0.5, "v": -4.0}) is False
    (reset,) = bounce.resets
    assert format_expr(reset.target) == "v"
    assert evaluate(reset.value, {"e": 0.8, "v": -5.0}) == pytest.approx(4.0)


def test_param_override_through_the_api() -> None:
    ball = hyauto.load(BALL, params={"e": 0.5})
    assert params_of(ball) == {"g": 9.81, "e": 0.5, "h0": 10}
    (reset,) = ball.automaton("Ball").edges[0].resets
    assert evaluate(reset.value, {**params_of(ball), "v": -4.0}) == pytest.approx(2.0)
    assert params_of(hyauto.load(BALL, params={"h0": "2.5"}))["h0"] == 2.5
    with pytest.raises(hyauto.HyautoError, match="unknown parameter 'q'.*e, g, h0"):
        hyauto.load(BALL, params={"q": 1})


# ---- thermostat


def test_thermostat_params_have_the_stated_defaults() -> None:
    assert params_of(hyauto.load(THERMOSTAT)) == {"a": 0.1, "H": 30, "lo": 18, "hi": 22, "x0": 20}


def test_thermostat_modes_flows_and_switches() -> None:
    model = hyauto.load(THERMOSTAT)
    t = model.automaton("Thermostat")
    (x,) = t.variables
    assert (x.name, x.kind, format_expr(x.init)) == ("x", "continuous", "x0")
    off, on = t.mode("Off"), t.mode("On")
    assert off.initial and not on.initial
    state = {**params_of(model), "x": 20.0}
    # Off: x' = -a x = -0.1 * 20; On: x' = a (H - x) = 0.1 * (30 - 20).
    assert [evaluate(f.rhs, state) for f in off.flows] == [pytest.approx(-2.0)]
    assert [evaluate(f.rhs, state) for f in on.flows] == [pytest.approx(1.0)]
    assert evaluate(off.invariant, {**state, "x": 18.0}) is True
    assert evaluate(off.invariant, {**state, "x": 17.9}) is False
    assert evaluate(on.invariant, {**state, "x": 22.1}) is False
    edges = {e.name: e for e in t.edges}
    assert sorted(edges) == ["turn_off", "turn_on"]
    assert (edges["turn_on"].source, edges["turn_on"].target) == ("Off", "On")
    assert (edges["turn_off"].source, edges["turn_off"].target) == ("On", "Off")
    assert evaluate(edges["turn_on"].guard, {**state, "x": 18.0}) is True
    assert evaluate(edges["turn_on"].guard, {**state, "x": 18.5}) is False
    assert evaluate(edges["turn_off"].guard, {**state, "x": 22.0}) is True
    assert evaluate(edges["turn_off"].guard, {**state, "x": 21.5}) is False


# ---- cooperative transport


@pytest.fixture(scope="module")
def transport():
    return hyauto.load(TRANSPORT)


def test_robot_has_exactly_the_five_roles(transport) -> None:
    robot = transport.automaton("Robot")
    assert {m.name for m in robot.modes} == ROLES and len(robot.modes) == 5
    assert robot.initial_mode.name == "Explore"


def test_allocations_and_reallocations_are_those_of_figure_2(transport) -> None:
    edges = transport.automaton("Robot").edges
    assert Counter((e.source, e.target) for e in edges if e.kind == "allocation") == ALLOCATIONS
    assert Counter((e.source, e.target) for e in edges if e.kind == "reallocation") == REALLOCATIONS
    assert not [e for e in edges if e.kind == "exchange"]
    # Edges without a kind keep the role (random walk, walls, offers): never a role change.
    assert all(e.source == e.target for e in edges if e.kind is None)


def test_reallocations_on_offers_receive_the_offer_broadcast(transport) -> None:
    offers = {c.name: c for c in transport.channels}
    assert offers["offer"].broadcast and format_expr(offers["offer"].size) == "M"
    assert not offers["resign"].broadcast and format_expr(offers["resign"].size) == "M"
    by_ends = {(e.source, e.target): e for e in transport.automaton("Robot").edges if e.kind == "reallocation"}
    for ends in [("Explore", "Approach"), ("Attach", "Approach"), ("AttachLead", "Approach"), ("Approach", "Approach")]:
        e = by_ends[ends]
        assert [s.var for s in e.selects] == ["j"]
        assert (e.sync.channel, e.sync.direction, format_expr(e.sync.index)) == ("offer", "?", "j"), ends
        assert e.priority is not None
    leader = [e for e in transport.automaton("Robot").edges if e.source == e.target == "AttachLead" and e.sync]
    assert {(e.sync.channel, e.sync.direction, format_expr(e.sync.index)) for e in leader} == {
        ("offer", "!", "target"), ("resign", "?", "target")}


def test_transport_sizes_and_objects_follow_the_paper(transport) -> None:
    params = params_of(transport)
    assert (params["N"], params["M"]) == (20, 30)
    shared = {v.name: v for v in transport.shared}
    assert format_expr(shared["k"].init) == "randint(2, 5)"
    assert format_expr(shared["v"].init) == "randint(1, 5)"
    for name in ("k", "v", "ox", "oy", "leader", "committed", "attached", "delivered"):
        assert format_expr(shared[name].size) == "M", name
    assert shared["delivered"].type == "bool"
    system = transport.system
    (robots,) = system.instances
    assert (robots.name, robots.template, format_expr(robots.count)) == ("robots", "Robot", "N")
    assert format_expr(system.goal) == "forall j in 0..M - 1: delivered[j]"


def test_utility_is_the_papers_formula(transport) -> None:
    # mu = v^2 / (k_w + 1) + 1 / f(d), k_w = k - attached, f(d) = 1 + d / dist_unit.
    # Object 0 at (0, 0) with k = 4, v = 3, one robot attached; robot at (3, 4): d = 5.
    arrays = {"v": [3, 1], "k": [4, 2], "attached": [1, 0], "ox": [0.0, 6.0], "oy": [0.0, 8.0], "dist_unit": 1.0}
    assert value("mu(0, 3, 4)", arrays, transport) == pytest.approx(9 / 4 + 1 / 6)
    # Object 1 at (6, 8), k = 2, v = 1, nobody attached; robot at the origin: d = 10.
    assert value("mu(1, 0, 0)", arrays, transport) == pytest.approx(1 / 3 + 1 / 11)
    # In units of 10: f(10) = 2.
    assert value("mu(1, 0, 0)", {**arrays, "dist_unit": 10.0}, transport) == pytest.approx(1 / 3 + 1 / 2)


def test_transport_params_can_be_overridden(transport) -> None:
    small = hyauto.load(TRANSPORT, params={"N": 4, "M": 3, "tau": 0})
    assert {k: params_of(small)[k] for k in ("N", "M", "tau")} == {"N": 4, "M": 3, "tau": 0}


# ---- the example script


def run_example(tmp_path: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(EXAMPLE)], capture_output=True, text=True, cwd=tmp_path, env=env)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' is not installed")
def test_example_script_draws_the_role_diagram(tmp_path: Path) -> None:
    result = run_example(tmp_path, dict(os.environ))
    assert result.returncode == 0, result.stderr
    assert "edge turn_on: Off -> On when x <= lo" in result.stdout
    assert "e overridden: e = 0.5" in result.stdout
    assert "Approach -> Approach select j in 0..M - 1" in result.stdout
    svg = (tmp_path / "robot.svg").read_text(encoding="utf-8")
    assert "<svg" in svg and "AttachLead" in svg


def test_example_script_writes_dot_without_graphviz(tmp_path: Path) -> None:
    env = dict(os.environ, PATH=str(tmp_path))  # no 'dot' on this PATH
    result = run_example(tmp_path, env)
    assert result.returncode == 0, result.stderr
    assert "writing the DOT source instead" in result.stdout
    assert not (tmp_path / "robot.svg").exists()
    dot = (tmp_path / "robot.dot").read_text(encoding="utf-8")
    assert "digraph" in dot and "dashed" in dot
