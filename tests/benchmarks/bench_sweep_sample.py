"""A sample of the paper's sweep, this tree against a baseline, point by point
(``HYAUTO_BASELINE=DIR pytest -q -s -m benchmark tests/benchmarks/bench_sweep_sample.py``).

Runs 0 .. ``RUNS - 1`` of every threshold of the sweep (tau = 0, 1, ..., 10, the sweep's
own seeds and ``t_end``), through the sweep's worker (``experiments.runs.execute``, as
``hyauto sweep`` calls it: network built once per point, only the metrics' variables
kept).  Each point's runs go to one fresh interpreter per tree, the baseline's and this
tree's alternating in order from point to point, so that a machine whose speed drifts
weighs on both alike.  The rows must agree (status, steps, reallocations, completion
time within 1e-9 relative); the worker time per point and in all is printed, with the
ratio.  DIR holds the baseline's ``hyauto`` package (``git archive REV hyauto | tar -x -C
DIR``); ``HYAUTO_SAMPLE_RUNS`` sets ``RUNS`` (default 3).  A single run's wall time on
this machine varies by 5 to 10 % from one measurement to the next; the total over the
sample is steadier.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.benchmark

ROOT = Path(__file__).resolve().parents[2]
TAUS = tuple(range(11))
T_END = 20000.0
RUNS = int(os.environ.get("HYAUTO_SAMPLE_RUNS", "3"))

RUN = """
import json, sys
from hyauto.experiments.runs import Task, execute
from hyauto.experiments.sweep import run_seed
path, tau, runs, t_end = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
text = open(path).read()
rows = [execute(Task(path, text, (("tau", tau),), r, run_seed(0, r), t_end)) for r in range(runs)]
print(json.dumps([[row["status"], row.get("transitions"), row.get("reallocations"), row.get("completion_time"),
                   row["wall_time"]] for row in rows]))
"""


def point(tree: Path, tau: float) -> list:
    """The rows of runs 0 .. RUNS - 1 at ``tau``, in a fresh interpreter importing ``hyauto`` from ``tree``."""
    out = subprocess.run([sys.executable, "-c", RUN, str(ROOT / "models" / "cooperative_transport.ha"), str(tau),
                          str(RUNS), str(T_END)],
                         env=dict(os.environ, PYTHONPATH=str(tree)), capture_output=True, text=True, check=True, cwd=tree)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_sweep_sample_against_a_baseline():
    baseline = os.environ.get("HYAUTO_BASELINE")
    if not baseline:
        pytest.skip("set HYAUTO_BASELINE to a directory holding the baseline's hyauto package")
    trees = (Path(baseline), ROOT)
    print("\n| tau | runs | baseline (s) | now (s) | speed-up |\n|---|---|---|---|---|")
    total = [0.0, 0.0]
    for k, tau in enumerate(TAUS):
        rows = {}
        for tree in trees if k % 2 == 0 else trees[::-1]:
            rows[tree] = point(tree, tau)
        before, now = rows[trees[0]], rows[trees[1]]
        for r, (a, b) in enumerate(zip(before, now)):
            assert a[:3] == b[:3], f"tau {tau}, run {r}: {a[:3]} before, {b[:3]} now"
            assert (a[3] is None) == (b[3] is None) and (a[3] is None or b[3] == pytest.approx(a[3], rel=1e-9))
        wall = [sum(row[4] for row in before), sum(row[4] for row in now)]
        total = [total[0] + wall[0], total[1] + wall[1]]
        print(f"| {tau} | {RUNS} | {wall[0]:.2f} | {wall[1]:.2f} | {wall[0] / wall[1]:.2f}x |")
    print(f"| all | {RUNS * len(TAUS)} | {total[0]:.1f} | {total[1]:.1f} | {total[0] / total[1]:.2f}x |")
