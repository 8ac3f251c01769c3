"""Instructions executed by runs of models/cooperative_transport.ha, this tree against a
baseline, counted by valgrind (``pytest -q -s -m benchmark
tests/benchmarks/bench_instructions.py``, with ``HYAUTO_BASELINE=DIR``: a directory
holding the baseline's ``hyauto`` package, ``git archive REV hyauto | tar -x -C DIR``).

Wall times on a shared 2-core machine drift by 10-25 % from one ten-minute stretch to the
next (by up to half within minutes at times), so a change worth 1 % cannot be seen in them; the number of instructions the
interpreter executes repeats to about 0.05 % (``PYTHONHASHSEED=0``; valgrind's
``cachegrind --cache-sim=no``, about 40 times slower than a plain run).  It is not the
wall time (cache misses and branches are not counted), but what a change removes from the
per-step work shows in it.

For each tau of ``HYAUTO_COUNT_TAUS`` (default 2 and 6) and each tree, one process runs
the sweep's own worker (``experiments.runs.execute``: the network built once, the
metrics' variables recorded) for the runs of ``HYAUTO_COUNT_RUNS`` (default 0 and 1, the
sweep's seeds), and one process stops those runs at t = 0.001 (the imports, the model and
the set-up); the difference is the runs' instructions.  The two trees' processes run side
by side (the counts do not depend on the load).  Both trees must give the same rows
(status, steps, completion time and metric curves).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

pytestmark = pytest.mark.benchmark

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "cooperative_transport.ha"

RUN = """
import json, sys
from hyauto.experiments import runs
from hyauto.experiments.sweep import run_seed
text = open(sys.argv[1]).read()
tau, t_end = float(sys.argv[2]), float(sys.argv[4])
rows = []
for run in map(int, sys.argv[3].split(",")):
    row = runs.execute(runs.Task("m", text, (("tau", tau),), run, run_seed(0, run), t_end))
    rows.append([row["status"], row["transitions"], row["completion_time"], row["metrics"]])
print(json.dumps(rows))
"""


def counted(tree: Path, tau: float, which: str, t_end: float) -> tuple[int, list]:
    """(instructions, rows) of one process running ``RUN`` under valgrind with ``tree``'s hyauto."""
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONHASHSEED="0")
    out = subprocess.run(["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
                          sys.executable, "-c", RUN, str(MODEL), str(tau), which, str(t_end)],
                         env=env, capture_output=True, text=True, check=True, cwd=tree)
    refs = re.search(r"I\s+refs:\s+([\d,]+)", out.stderr)
    if refs is None:
        raise RuntimeError(f"no instruction count in valgrind's output:\n{out.stderr[-2000:]}")
    return int(refs.group(1).replace(",", "")), json.loads(out.stdout.strip().splitlines()[-1])


def test_instructions_per_step_against_a_baseline():
    baseline = os.environ.get("HYAUTO_BASELINE")
    if not baseline:
        pytest.skip("set HYAUTO_BASELINE to a directory holding the baseline's hyauto package")
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    taus = [float(x) for x in os.environ.get("HYAUTO_COUNT_TAUS", "2,6").split(",")]
    which = os.environ.get("HYAUTO_COUNT_RUNS", "0,1")
    trees = {"baseline": Path(baseline), "now": ROOT}
    print("\n| tau | runs | steps | baseline (instructions per step) | now | now / baseline |")
    print("|---|---|---|---|---|---|")
    with ThreadPoolExecutor(max_workers=2) as pool:
        for tau in taus:
            jobs = {(name, t_end): pool.submit(counted, tree, tau, which, t_end)
                    for name, tree in trees.items() for t_end in (20000.0, 0.001)}
            got = {key: job.result() for key, job in jobs.items()}
            rows = {name: got[(name, 20000.0)][1] for name in trees}
            assert rows["now"] == rows["baseline"], f"tau = {tau}: the rows differ from the baseline's"
            steps = sum(r[1] for r in rows["now"])
            per_step = {name: (got[(name, 20000.0)][0] - got[(name, 0.001)][0]) / steps for name in trees}
            print(f"| {tau:g} | {which} | {steps:,} | {per_step['baseline']:,.0f} | {per_step['now']:,.0f} | "
                  f"{per_step['now'] / per_step['baseline']:.4f} |")
