"""Wall time of one full run of models/cooperative_transport.ha (20 robots, 30 objects),
the workhorse of the study (``make bench``, or
``pytest -q -s -m benchmark tests/benchmarks/bench_transport.py``).

For each tau the median over ``SEEDS`` of one run (``t_end=20000``, ``dt=0``, run to
``completed``) is printed next to the baseline: the same runs of the code before the
per-step optimisations.  With ``HYAUTO_BASELINE`` set to a directory holding that code's
``hyauto`` package (``git archive <commit> hyauto | tar -x -C DIR``), the baseline is
measured in the same session, each run in a fresh interpreter and alternating with this
tree's, and both must produce the same events; else the figures recorded below are shown.
Every run must end ``completed`` after the number of discrete steps the baseline took.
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
SEEDS = (1, 2, 3)
TAUS = (0, 2, 6)

# The baseline's discrete steps and wall time (s) per (seed, tau), measured with this
# script's RUN on the code before the optimisations (2 shared cores, load average 2.5-4).
RECORDED = {
    (1, 0): (1820, 2.86), (2, 0): (1834, 2.60), (3, 0): (1802, 2.85),
    (1, 2): (4519, 6.34), (2, 2): (3655, 5.08), (3, 2): (3010, 4.25),
    (1, 6): (8773, 12.86), (2, 6): (8139, 11.95), (3, 6): (7981, 11.60),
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
            assert current["status"] == "completed"
            assert current["steps"] == RECORDED[seed, tau][0]
            if baseline_tree:
                assert base["events"] == current["events"], f"seed {seed}, tau {tau}: the events differ"
                before.append(base["wall"])
            else:
                before.append(RECORDED[seed, tau][1])
            now.append(current["wall"])
            steps.append(current["steps"])
        b, n = statistics.median(before), statistics.median(now)
        source = "" if baseline_tree else " (recorded)"
        print(f"| {tau} | {', '.join(map(str, SEEDS))} | {statistics.median(steps):.0f} | {b:.2f}{source} | {n:.2f} | "
              f"{b / n:.2f}x |")
