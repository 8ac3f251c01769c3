"""The one-binding guards and invariants whose atoms are constant or "a variable with a
constant rate op what does not move" take a planned path (``Engine._plan1``): it must
find what the general path finds, to the last bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hyauto
from hyauto.sim import engine as EN
from hyauto.sim import events as X

MODELS = Path(__file__).resolve().parent.parent / "models"

CASES = [
    ("cooperative_transport.ha", {"tau": 2}, 600.0),
    ("cooperative_transport.ha", {"tau": 6, "N": 8, "M": 10}, 3000.0),
    ("thermostat.ha", {}, 60.0),
    ("bouncing_ball.ha", {}, 10.0),
    ("dining_philosophers.ha", {}, 40.0),
    ("leader_exchange.ha", {}, 60.0),
]


def _run(name, params, t_end):
    tr = hyauto.simulate(str(MODELS / name), t_end=t_end, seed=3, params=params, dt=0)
    return tr.status, tr.t_final, [(e.t, e.component, e.edge, e.binding) for e in tr.events], tr.data


@pytest.mark.parametrize("name, params, t_end", CASES)
def test_the_planned_path_finds_what_the_general_path_finds(monkeypatch, name, params, t_end):
    if not (MODELS / name).exists():
        pytest.skip(f"no {name}")
    planned = _run(name, params, t_end)
    monkeypatch.setattr(EN.Engine, "_plan1", lambda self, cond: None)
    general = _run(name, params, t_end)
    assert planned[:3] == general[:3]
    assert np.array_equal(planned[3], general[3], equal_nan=True)


def _tables(eng, c):
    return (eng.guard_hit[c], eng.exit_hit[c], float(eng.next_t[c]), eng.open_edges[c], eng.crossing[c],
            bool(eng.maybe[c]), bool(eng.violated[c]), eng.parts[c])


@pytest.mark.parametrize("tau", [0, 2, 6])
def test_every_own_refresh_of_a_transport_run_gets_the_same_tables_both_ways(monkeypatch, tau):
    # Each refresh of one component is done twice, planned and not: the crossing tables
    # (earliest guard hit, invariant exit, edges that may hold, parts kept for readers)
    # must be equal, hits and times to the last bit.
    original, compared = EN.Engine._crossings1, [0]

    def both(self, fam, cm, members, c, t, v, entry, only):
        original(self, fam, cm, members, c, t, v, entry, only)
        planned = _tables(self, c)
        plans, self._atom_plans = self._atom_plans, {id(x): None for x in [*(g.cond for g in cm.guards), cm.invariant]}
        try:
            original(self, fam, cm, members, c, t, v, entry, only)
        finally:
            self._atom_plans = plans
        assert _tables(self, c) == planned, (t, c)
        compared[0] += 1

    monkeypatch.setattr(EN.Engine, "_crossings1", both)
    hyauto.simulate(str(MODELS / "cooperative_transport.ha"), t_end=1500, seed=5, params={"tau": tau}, dt=0)
    assert compared[0] > 500


def test_the_transport_model_s_timers_walls_and_invariants_are_planned():
    from hyauto.network import build_network
    from hyauto.sim.family import families

    net = build_network(hyauto.load(MODELS / "cooperative_transport.ha"))
    fams, fam_of, local_of = families(net, True)
    eng = EN.Engine(net, fams, fam_of, local_of, True, net.initial_state(np.random.default_rng(0)).v)
    robot = next(f for f in fams if f.template.name == "Robot")
    explore = robot.modes[[m.name for m in robot.template.modes].index("Explore")]
    labels = {robot.template.edges[cg.edge].name: eng._plan1(cg.cond) is not None
              for cg in explore.guards if cg.single and cg.cond is not None}
    assert labels == {"wander": True, "wall_x": True, "wall_y": True}
    assert eng._plan1(explore.invariant) is not None


@st.composite
def _or_of_ands(draw):
    """An "or" of atoms and conjunctions of atoms, each atom once, and a status per atom."""
    sizes = draw(st.lists(st.integers(1, 4), min_size=1, max_size=4))
    groups, k = [], 0
    for n in sizes:
        groups.append(tuple(range(k, k + n)))
        k += n
    leaf = draw(st.lists(st.sampled_from([0, 1, 2]), min_size=k, max_size=k))
    tree = ("or", [("atom", g[0]) if len(g) == 1 else ("and", [("atom", i) for i in g]) for g in groups])
    return tree, tuple(groups), leaf


@settings(max_examples=500, deadline=None)
@given(_or_of_ands())
def test_the_status_and_open_atoms_of_an_or_of_conjunctions_are_the_trees(case):
    tree, groups, leaf = case
    assert X.status_groups1(groups, leaf) == X.status1(tree, dict(enumerate(leaf)))
    assert X.open_groups1(groups, leaf) == X.open_atoms1(tree, dict(enumerate(leaf)))


def test_conditions_know_their_or_of_conjunctions():
    from hyauto.network import build_network
    from hyauto.sim.family import families

    net = build_network(hyauto.load(MODELS / "cooperative_transport.ha"))
    robot = next(f for f in families(net, True)[0] if f.template.name == "Robot")
    modes = {m.name: robot.modes[k] for k, m in enumerate(robot.template.modes)}
    walls = [cg for cg in modes["Explore"].guards if robot.template.edges[cg.edge].name == "wall_x"]
    assert walls[0].cond.groups == ((0, 1), (2, 3))  # x <= 0 and cos < 0, x >= W and cos > 0
    assert modes["Explore"].invariant.groups is None  # a conjunction
    # (the model's leaders have no invariant: "c <= offer_period or committed >= k", as it was)
    waiting = build_network(hyauto.loads("""
shared int committed in 0..4 = 0
automaton L {
    clock c = 0
    initial mode Wait { invariant c <= 5 or committed >= 2 }
    edge Wait -> Wait when c >= 5 do c := 0
}
system { l: L[2] }
"""))
    (fam,) = families(waiting, True)[0]
    assert fam.modes[0].invariant.groups == ((0,), (1,))
