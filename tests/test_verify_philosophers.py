"""Acceptance: dining philosophers, N = 2..6.

The independent truths: a brute-force exploration of the same semantics written
plainly below (tuples of modes and forks, no hyauto code), and for the plain version the
closed form trace(A^N), A = [[1,1,1],[1,1,1],[1,0,0]] over Think/HasLeft/Eat (fork i+1
is philosopher i's right and philosopher i+1's left fork: i eating excludes i+1 holding
its left fork; every other pair of neighbouring modes is possible).
"""

from __future__ import annotations

import json
from collections import deque

import numpy as np
import pytest

import hyauto
from hyauto.compose import describe, enabled_moves, fire
from hyauto.network import build_network
from hyauto.witnessfile import ReplayRng
from hyauto.verify.search import deadlock_search
from hyauto.verify.witness import witness_file
from hyauto.witnessfile import read_moves

PLAIN = """\
param N = 3
shared bool fork[N] = false
automaton Phil(id in 0..N - 1) {
    initial mode Think {}
    mode HasLeft {}
    mode Eat {}
    edge take_left: Think -> HasLeft when not fork[id] do fork[id] := true
    edge take_right: HasLeft -> Eat when not fork[(id + 1) % N] do fork[(id + 1) % N] := true
    edge release: Eat -> Think do fork[id] := false, fork[(id + 1) % N] := false
}
system { phils: Phil[N] }
"""

# Each philosopher takes the lower-numbered of its two forks first.
ORDERED = """\
param N = 3
shared bool fork[N] = false
fun low(i) = min(i, (i + 1) % N)
fun high(i) = max(i, (i + 1) % N)
automaton Phil(id in 0..N - 1) {
    initial mode Think {}
    mode HasFirst {}
    mode Eat {}
    edge take_first: Think -> HasFirst when not fork[low(id)] do fork[low(id)] := true
    edge take_second: HasFirst -> Eat when not fork[high(id)] do fork[high(id)] := true
    edge release: Eat -> Think do fork[low(id)] := false, fork[high(id)] := false
}
system { phils: Phil[N] }
"""


def brute_force(n: int, ordered: bool):
    """BFS over (modes, forks): distances of the reachable states, the transition count
    and the states without a move.  Mode 0 thinks, 1 holds its first fork, 2 eats."""
    def forks_of(i):
        a, b = i, (i + 1) % n
        return (min(a, b), max(a, b)) if ordered else (a, b)

    start = ((0,) * n, (False,) * n)
    dist = {start: 0}
    queue = deque([start])
    transitions = 0
    stuck = []
    while queue:
        modes, forks = s = queue.popleft()
        succ = []
        for i in range(n):
            first, second = forks_of(i)
            m, f = list(modes), list(forks)
            if modes[i] == 0 and not forks[first]:
                m[i], f[first] = 1, True
            elif modes[i] == 1 and not forks[second]:
                m[i], f[second] = 2, True
            elif modes[i] == 2:
                m[i], f[first], f[second] = 0, False, False
            else:
                continue
            succ.append((tuple(m), tuple(f)))
        transitions += len(succ)
        if not succ:
            stuck.append(s)
        for t in succ:
            if t not in dist:
                dist[t] = dist[s] + 1
                queue.append(t)
    return dist, transitions, stuck


A = np.array([[1, 1, 1], [1, 1, 1], [1, 0, 0]])


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_plain_philosophers_deadlock(n):
    net = build_network(hyauto.loads(PLAIN, params={"N": n}))
    outcome = deadlock_search(net)
    report = outcome.report
    dist, transitions, stuck = brute_force(n, ordered=False)
    assert report.states == len(dist) == int(np.trace(np.linalg.matrix_power(A, n)))
    assert report.transitions == transitions
    assert report.verdict == "found" and report.kind == "deadlock" and report.exit_code == 1
    assert report.abstraction_name == "discrete"
    # the only stuck state: everybody holds the left fork, reached in n steps at best
    assert stuck == [((1,) * n, (True,) * n)] and dist[stuck[0]] == n
    assert len(report.witness) == n
    assert all(s["moves"][0]["edge"] == "take_left" for s in report.witness)
    assert report.confirmed
    # the explanation: every philosopher waits on its right fork, held by its neighbour
    assert [c["component"] for c in report.explanation] == [f"phils[{i}]" for i in range(n)]
    for i, comp in enumerate(report.explanation):
        assert comp["mode"] == "HasLeft"
        assert comp["edges"] == [{
            "edge": "take_right", "target": "Eat", "sync": None,
            "reason": f"guard false: not fork[(id + 1) % N] (fork[{(i + 1) % n}] = true)",
        }]


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_ordered_philosophers_are_free(n):
    net = build_network(hyauto.loads(ORDERED, params={"N": n}))
    report = deadlock_search(net).report
    dist, transitions, stuck = brute_force(n, ordered=True)
    assert stuck == []
    assert report.verdict == "free" and report.exit_code == 0
    assert report.states == len(dist) and report.transitions == transitions
    assert report.checks == {"deadlock": "free", "time-lock": "free", "zeno": "free", "non-progress": "skipped"}


@pytest.mark.parametrize("n", [2, 4, 6])
def test_witness_replays_through_compose(n):
    """Re-fire the reported steps with compose alone and land in a state with no move."""
    net = build_network(hyauto.loads(PLAIN, params={"N": n}))
    report = deadlock_search(net).report
    state = net.initial_state(None)
    for step in report.witness:
        wanted = [(m["component"], m["edge"]) for m in step["moves"]]
        matching = [m for m in enabled_moves(net, state)
                    if [(describe(net, t)["component"], describe(net, t)["edge"]) for t in (m.first,)] == wanted]
        assert len(matching) == 1
        state = fire(net, state, matching[0]).state
    assert enabled_moves(net, state) == []
    assert [net.components[i].modes[m] for i, m in enumerate(state.modes)] == ["HasLeft"] * n


def test_witness_file_round_trip():
    net = build_network(hyauto.loads(PLAIN, params={"N": 4}))
    outcome = deadlock_search(net)
    data = json.loads(json.dumps(witness_file(outcome.graph, outcome.finding, {"model": "plain"})))
    assert data["format"] == "hyauto-witness" and len(data["steps"]) == 4
    state = net.initial_state(ReplayRng(data["initial"]["draws"]))
    for move, draws in read_moves(net, data):
        assert move in enabled_moves(net, state)
        state = fire(net, state, move, ReplayRng(draws)).state
    assert {c.name: c.modes[m] for c, m in zip(net.components, state.modes)} == data["steps"][-1]["state"]["modes"]
    assert enabled_moves(net, state) == []
