"""The paper's whole experiment against issue 6's targets: the 11 x 100 sweep of
``models/cooperative_transport.ha`` within 15 minutes with ``--jobs 2``, and a median wall
time of one run of at most 1 s (``HYAUTO_SWEEP=1 pytest -q -s -m benchmark
tests/benchmarks/bench_sweep.py``; about 10 minutes on 2 cores).

The sweep runs as a user runs it, ``hyauto sweep FILE --param tau=0:10:1 --runs RUNS
--t-end 20000 --jobs JOBS --out DIR``, in a fresh interpreter; the total is its wall time
and the per-run figures are the rows' ``wall_time`` (a run's simulation and metrics, as
the worker measured it; with ``--jobs 2`` the two workers share the machine's two cores).
``HYAUTO_SWEEP_RUNS`` (default 100) and ``HYAUTO_SWEEP_JOBS`` (default 2) change the sweep;
``HYAUTO_SWEEP_OUT`` keeps its results in that directory (else a temporary one).  The
figures are printed with whether each target is met; they are not asserted, as they
depend on the machine.  Every run must end with a status of the study (no ``error``).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.benchmark

ROOT = Path(__file__).resolve().parents[2]
SWEEP_TARGET = 15 * 60.0  # seconds, for the 11 x 100 sweep with --jobs 2
RUN_TARGET = 1.0  # seconds, the median of one run


def test_the_whole_sweep_against_the_targets():
    if not os.environ.get("HYAUTO_SWEEP"):
        pytest.skip("set HYAUTO_SWEEP=1 to run the whole sweep (about 10 minutes on 2 cores)")
    runs = int(os.environ.get("HYAUTO_SWEEP_RUNS", "100"))
    jobs = int(os.environ.get("HYAUTO_SWEEP_JOBS", "2"))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(os.environ.get("HYAUTO_SWEEP_OUT") or Path(tmp) / "results")
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "hyauto", "sweep", str(ROOT / "models" / "cooperative_transport.ha"),
                        "--param", "tau=0:10:1", "--runs", str(runs), "--t-end", "20000", "--jobs", str(jobs),
                        "--out", str(out)], cwd=ROOT, check=True, capture_output=True, text=True)
        total = time.perf_counter() - start
        rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines() if line.strip()]
    assert len(rows) == 11 * runs
    assert not [r["key"] for r in rows if r["status"] == "error"]
    walls = sorted(r["wall_time"] for r in rows)
    steps = sum(r["transitions"] for r in rows)
    median = statistics.median(walls)
    print(f"\n{len(rows)} runs with --jobs {jobs}: {total:.0f} s in all ({total / 60:.1f} min), "
          f"{sum(walls):.0f} s of worker time, {sum(walls) / steps * 1e3:.3f} ms per step")
    print(f"one run: median {median:.3f} s, mean {statistics.mean(walls):.3f} s, "
          f"{sum(w <= RUN_TARGET for w in walls)} runs of at most {RUN_TARGET:g} s")
    if runs == 100 and jobs == 2:
        print(f"sweep <= 15 min: {'met' if total <= SWEEP_TARGET else 'NOT met'}")
    print(f"median run <= {RUN_TARGET:g} s: {'met' if median <= RUN_TARGET else 'NOT met'}")
