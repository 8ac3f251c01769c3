"""The cooperative-transport study in small: the direction of the paper's findings.

The paper (Chaimowicz, Campos, Kumar) finds that a larger reallocation threshold tau
makes the team slower and, for large tau, stuck in more than half of the runs.  Here a
smaller team than the paper's (8 robots, 6 objects, a 50 x 50 arena, so that the test
runs in seconds) is simulated 10 times at tau = 0 and at tau = 8 with the same seeds.
"""

from __future__ import annotations

from pathlib import Path

from hyauto.experiments import sweep
from hyauto.experiments.figures import completion_table

MODEL = Path(__file__).resolve().parent.parent / "models" / "cooperative_transport.ha"
SMALL = {"N": 8, "M": 6, "W": 50.0}


def test_larger_threshold_is_slower_and_gets_stuck(tmp_path):
    grid = [{"tau": 0, **SMALL}, {"tau": 8, **SMALL}]
    rows = sweep(MODEL, grid, runs=10, t_end=20000, out=tmp_path, jobs=2)
    low, high = completion_table(rows, "tau")
    assert low["runs"] == high["runs"] == 10
    # tau = 0: every robot takes any offer; no run gets stuck.
    assert low["completed"] == 10 and low["stuck"] == 0
    # tau = 8: only objects worth v^2 / (k_w + 1) > 8 recruit; runs get stuck (the
    # robots wait by objects that never get enough helpers) ...
    assert high["stuck"] > low["stuck"]
    assert high["stuck"] == high["livelock"] + high["deadlock"] and high["timeout"] == 0
    # ... and the runs that complete take longer.
    assert high["mean_completion"] > low["mean_completion"]
    stuck = [r for r in rows if r["status"] == "livelock"]
    assert all("repeats the state" in r["reason"] for r in stuck)
