"""Wall time of one full run of models/cooperative_transport.ha (20 robots, 30 objects),
the workhorse of the study (``make bench``, or
``pytest -q -s -m benchmark tests/benchmarks/bench_transport.py``).

For each tau the median over ``SEEDS`` of one run (``t_end=20000``, ``dt=0``, run to
``completed``) is printed next to the baseline: the same runs of the code before the
per-step optimisations.  With ``HYAUTO_BASELINE`` set to a directory holding that code's
``hyauto`` package (``git archive <commit> hyauto | tar -x -C DIR``), the baseline is
measured in the same session, each run in a fresh interpreter and alternating with this
tree's, and both must produce the same events; else the figures recorded below are shown.
Every run must end ``completed`` after the baseline's discrete steps, with its events.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.benchmark

ROOT = Path(__file__).resolve().parents[2]
SEEDS = (1, 3, 4)
TAUS = (0, 2, 6)

# The baseline per (seed, tau): discrete steps, the start of the events' blake2b digest
# and the wall time (s) of one run, measured with this script's RUN on the code before
# the per-step optimisations (2 shared cores, load average 3-4 from other jobs).
RECORDED = {
    (1, 0): (1820, "f49f077b929d50ff", 3.52), (3, 0): (1847, "d70ffd716d70a087", 3.38),
    (4, 0): (2277, "9b015cf60c017593", 3.59),
    (1, 2): (4519, "35b1a719b0018d14", 7.54), (3, 2): (3010, "c5ded07d429a0145", 5.08),
    (4, 2): (3564, "a5500da74fa016d3", 6.05),
    (1, 6): (8773, "7ecab43b3fe41110", 18.73), (3, 6): (4811, "0aed521cd54ec757", 8.76),
    (4, 6): (9854, "d88d35acef7a9553", 19.42),
}

RUN = """
import hashlib, json, sys, time
import hyauto
from hyauto.lang.load import load
seed, tau = int(sys.argv[1]), float(sys.argv[2])
model = load(sys.argv[3], params={"tau": tau})
start = time.perf_counter()
trace = hyauto.simulate(model, t_end=20000, seed=seed, dt=0)
wall = time.perf_counter() - start
events = hashlib.blake2b(repr([(e.t, e.component, e.edge, e.binding) for e in trace.events]).encode()).hexdigest()
print(json.dumps({"wall": wall, "status": trace.status, "steps": trace.events[-1].j, "events": events}))
"""


def one_run(tree: Path, seed: int, tau: float) -> dict:
    """One simulation in a fresh interpreter importing ``hyauto`` from ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", RUN, str(seed), str(tau), str(ROOT / "models" / "cooperative_transport.ha")],
                         env=env, capture_output=True, text=True, check=True, cwd=tree)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_cooperative_transport_wall_time():
    baseline_tree = os.environ.get("HYAUTO_BASELINE")
    print("\n| tau | seeds | steps (median) | baseline (s, median) | now (s, median) | speed-up |")
    print("|---|---|---|---|---|---|")
    for tau in TAUS:
        now, before, steps = [], [], []
        for seed in SEEDS:
            if baseline_tree:
                base = one_run(Path(baseline_tree), seed, tau)
            current = one_run(ROOT, seed, tau)
            recorded_steps, recorded_events, recorded_wall = RECORDED[seed, tau]
            assert current["status"] == "completed"
            assert current["steps"] == recorded_steps
            assert current["events"].startswith(recorded_events), f"seed {seed}, tau {tau}: the events differ"
            if baseline_tree:
                assert base["events"] == current["events"], f"seed {seed}, tau {tau}: the events differ"
                before.append(base["wall"])
            else:
                before.append(recorded_wall)
            now.append(current["wall"])
            steps.append(current["steps"])
        b, n = statistics.median(before), statistics.median(now)
        source = "" if baseline_tree else " (recorded)"
        print(f"| {tau} | {', '.join(map(str, SEEDS))} | {statistics.median(steps):.0f} | {b:.2f}{source} | {n:.2f} | "
              f"{b / n:.2f}x |")
