"""Instantiation of a model's system into a Network: components, parameters, layout, values.

Every expected value is written out by hand from the model text in the test.
"""

from __future__ import annotations

import numpy as np
import pytest

import hyauto
from hyauto.compose import Move, Transition, fire
from hyauto.errors import HyautoError
from hyauto.network import build_network, read


def net_of(text: str, params=None):
    return build_network(hyauto.loads(text, params=params))


ARRAYS = """\
const N = 4
param base = 10
shared int total in 0..100 = 0
automaton R(id in 1..N, gain = base * 2, offset = 0) {
    discrete int me = id
    initial mode A {}
    edge A -> A when me + gain + offset > total do total := total + 1
}
automaton S(a, b = 3) {
    discrete int s = a + b
    initial mode A {}
    edge A -> A when s > total do total := total + 1
}
system {
    robots: R[3](5)
    solo: R(id = 4, offset = 7)
    s1: S(1)
    s2: S(2, b = 8)
    s3: S(b = 0, a = 6)
}
"""


def test_instance_arrays_bind_the_first_ranged_parameter_from_its_lower_bound():
    net = net_of(ARRAYS)
    names = [c.name for c in net.components]
    assert names == ["robots[0]", "robots[1]", "robots[2]", "solo", "s1", "s2", "s3"]
    # id ranges over 1..N: robots[k] gets id = 1 + k; the positional 5 binds gain.
    assert [net.components[k].params for k in range(3)] == [
        {"id": 1, "gain": 5, "offset": 0},
        {"id": 2, "gain": 5, "offset": 0},
        {"id": 3, "gain": 5, "offset": 0},
    ]
    assert [c.position for c in net.components] == [0, 1, 2, None, None, None, None]
    assert net.instances == {"robots": (0, 3), "solo": (3, None), "s1": (4, None), "s2": (5, None), "s3": (6, None)}


def test_named_and_positional_arguments_and_defaults():
    net = net_of(ARRAYS)
    by = {c.name: c.params for c in net.components}
    assert by["solo"] == {"id": 4, "gain": 20, "offset": 7}  # gain's default is base * 2
    assert by["s1"] == {"a": 1, "b": 3}
    assert by["s2"] == {"a": 2, "b": 8}
    assert by["s3"] == {"a": 6, "b": 0}
    s = net.initial_state()
    assert [read(net, s, f"{n}.s") for n in ("s1", "s2", "s3")] == [4, 10, 6]
    assert [read(net, s, f"robots[{k}].me") for k in range(3)] == [1, 2, 3]


def test_a_param_override_reaches_template_defaults():
    net = net_of(ARRAYS, params={"base": 1})
    assert net.component("solo").params["gain"] == 2


def test_valuation_layout_shared_first_then_components_in_declaration_order():
    net = net_of("""\
shared int k[2] = 0
shared real w = 1.5
automaton A {
    continuous x = 0, y[3] = 0
    clock c = 0
    discrete bool f = true
    initial mode M {}
    edge M -> M when f and x + y[0] + c + w + k[0] > 0 do f := false
}
system {
    a: A[2]
    b: A()
}
""")
    assert net.names == (
        "k[0]", "k[1]", "w",
        "a[0].x", "a[0].y[0]", "a[0].y[1]", "a[0].y[2]", "a[0].c", "a[0].f",
        "a[1].x", "a[1].y[0]", "a[1].y[1]", "a[1].y[2]", "a[1].c", "a[1].f",
        "b.x", "b.y[0]", "b.y[1]", "b.y[2]", "b.c", "b.f",
    )
    assert net.kinds[:3] == ("discrete", "discrete", "discrete")
    assert net.kinds[3:9] == ("continuous",) * 4 + ("clock", "discrete")
    assert net.types[3:9] == ("real",) * 5 + ("bool",)
    assert net.position("a[1].c") == 13
    assert net.components[1].clocks == (13,)
    s = net.initial_state()
    assert read(net, s, "w") == 1.5 and read(net, s, "b.f") is True


def test_an_instance_array_larger_than_the_index_range_is_an_error():
    with pytest.raises(HyautoError, match="'r' makes 3 instances, but their index 'id' ranges over 2 values"):
        net_of("""\
automaton R(id in 0..1) {
    discrete int me = id
    initial mode A {}
    edge A -> A when me > 0
}
system {
    r: R[3]
}
""")


def test_an_initial_value_outside_an_int_range_raises():
    net = net_of("""\
automaton R {
    discrete int n in 0..3 = randint(0, 9) * 1
    initial mode A {}
    edge A -> A when n > 0
}
system {
    r: R()
}
""")  # (a bare randint(0, 9) is refused by the checker: its bounds are constant)
    # The first seed whose randint(0, 9) is above 3, found with numpy directly.
    seed = next(s for s in range(100) if np.random.default_rng(s).integers(0, 10) > 3)
    with pytest.raises(HyautoError, match=r"'r.n' = \d is outside its range 0..3"):
        net.initial_state(np.random.default_rng(seed))


def test_a_reset_outside_an_int_range_raises_naming_the_variable():
    net = net_of("""\
automaton R {
    discrete int n in 0..2 = 2
    initial mode A {}
    edge up: A -> A do n := n + 1
}
system {
    r: R()
}
""")
    s = net.initial_state()
    with pytest.raises(HyautoError, match=r"'r.n' = 3 is outside its range 0..2"):
        fire(net, s, Move("local", Transition(0, 0)))


def test_an_int_receiving_a_fraction_raises():
    net = net_of("""\
automaton R {
    discrete int n = 0
    initial mode A {}
    edge A -> A do n := n + 0.5
}
system {
    r: R()
}
""")
    with pytest.raises(HyautoError, match=r"'r.n' is an int but receives 0.5"):
        fire(net, net.initial_state(), Move("local", Transition(0, 0)))


RANDOM = """\
shared real u[3] = uniform(0, 1)
automaton R {
    continuous x = normal(5, 2)
    discrete int n in 1..6 = randint(1, 6)
    initial mode A {}
    edge A -> A when x + n + u[0] + u[1] + u[2] > 0
}
system {
    r: R[2]
}
"""


def test_initial_draws_follow_the_layout_order_from_one_generator():
    net = net_of(RANDOM)
    s = net.initial_state(np.random.default_rng(42))
    g = np.random.default_rng(42)
    expected = [g.uniform(0, 1) for _ in range(3)]
    for _ in range(2):
        expected += [g.normal(5, 2), g.integers(1, 7)]
    assert s.v.tolist() == pytest.approx(expected, abs=0, rel=0)


def test_initial_draws_are_reproducible_per_seed_and_differ_across_seeds():
    net = net_of(RANDOM)
    a = net.initial_state(np.random.default_rng(7)).v
    b = net.initial_state(np.random.default_rng(7)).v
    c = net.initial_state(np.random.default_rng(8)).v
    assert a.tobytes() == b.tobytes()
    assert a[:3].tolist() != c[:3].tolist()
    assert len(set(a[:3].tolist())) == 3  # one draw per array element


def test_random_initial_values_without_a_generator_are_an_error():
    with pytest.raises(HyautoError, match="needs a random generator"):
        net_of(RANDOM).initial_state()
