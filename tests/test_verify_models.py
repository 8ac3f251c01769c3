"""The shipped models under ``hyauto deadlock``.

``cooperative_transport_small.ha``: 3 robots, objects {k, v} = {2, 3} and {2, 2}.  A
volunteer for an object whose leader is attached sees k_w = 1 robot awaited, so its
utility is v^2 / 2 + near: 4.5 + near for object 0 and 2 + near for object 1, with near
1/2 or 1/3.  For tau >= 2.5 nobody volunteers for object 1: once a robot leads it, it
waits for ever (non-progress).  For tau < 2 every offer is worth taking.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import hyauto
from hyauto.network import build_network
from hyauto.verify.search import deadlock_search

MODELS = Path(__file__).resolve().parent.parent / "models"
SMALL = MODELS / "cooperative_transport_small.ha"
PHILOSOPHERS = MODELS / "dining_philosophers.ha"
ORDERED = MODELS / "dining_philosophers_ordered.ha"


def verdict(path: Path, **params):
    return deadlock_search(build_network(hyauto.load(path, params=params or None))).report


@pytest.mark.parametrize("tau, expected", [(0, "free"), (1, "free"), (1.9, "free"), (2.5, "found"), (5, "found")])
def test_small_transport_threshold(tau, expected):
    r = verdict(SMALL, tau=tau)
    assert r.verdict == expected and r.abstraction_name == "discrete"
    assert r.checks["deadlock"] == "free"
    if expected == "found":
        assert r.kind == "non-progress"


def test_small_transport_large_tau_witness():
    r = verdict(SMALL, tau=5)
    # two robots find the two objects; the third finds nothing and takes no offer
    assert [(s["moves"][0]["component"], s["moves"][0]["edge"], s["moves"][0]["binding"]) for s in r.witness] == [
        ("robots[0]", "find", {"j": 0}), ("robots[1]", "find", {"j": 1})]
    assert [m["edge"] for m in r.cycle[0]["moves"]] == ["offer"]
    values = r.end_state["values"]
    assert [values[f"committed[{j}]"] for j in range(2)] == [1, 1]


@pytest.mark.skipif(not PHILOSOPHERS.exists(), reason="models/dining_philosophers.ha is not there yet")
def test_shipped_philosophers_deadlock():
    net = build_network(hyauto.load(PHILOSOPHERS))
    r = deadlock_search(net).report
    n = int(net.values["N"])
    assert (r.verdict, r.kind) == ("found", "deadlock") and r.confirmed
    assert len(r.witness) == n
    # every philosopher (the first instance array of the system) is named, each with an
    # edge that cannot fire
    first, count = next(iter(net.instances.values()))
    philosophers = [net.components[first + i].name for i in range(count)]
    assert count == n
    assert {c["component"] for c in r.explanation if c["edges"]} >= set(philosophers)


@pytest.mark.skipif(not ORDERED.exists(), reason="models/dining_philosophers_ordered.ha is not there yet")
def test_shipped_ordered_philosophers_free():
    assert verdict(ORDERED).verdict == "free"
