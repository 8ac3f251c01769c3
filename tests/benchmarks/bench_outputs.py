"""What writing a run's files costs, against the simulation itself, in the same run.

One transport run (``--param tau=1 --seed 7 --t-end 20000``, the run of ``make demo``):
the simulation's own time, then ``Trace.save`` with the default ``trace.npz`` and with
``trace="csv"`` (the full text table), best of REPEAT writes each.  Target (issue #22):
the default files cost at most 10 % of the simulation.

    .venv/bin/python tests/benchmarks/bench_outputs.py
    .venv/bin/python -m pytest -m benchmark tests/benchmarks/bench_outputs.py -s
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import pytest

import hyauto

ROOT = Path(__file__).resolve().parents[2]
REPEAT = 3


def measure() -> dict:
    model = hyauto.load(ROOT / "models" / "cooperative_transport.ha", params={"tau": 1})
    start = time.perf_counter()
    trace = hyauto.simulate(model, t_end=20000, seed=7, progress=False)
    simulation = time.perf_counter() - start
    out = {"simulation": simulation, "rows": trace.data.shape[0], "columns": trace.data.shape[1] + 2 + len(trace.components)}
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in ("npz", "csv"):
            best = float("inf")
            for _ in range(REPEAT):
                start = time.perf_counter()
                files = trace.save(Path(tmp) / fmt, trace=fmt)
                best = min(best, time.perf_counter() - start)
            out[fmt] = best
            out[fmt + " bytes"] = sum(p.stat().st_size for p in files)
    return out


def table(m: dict) -> str:
    sim = m["simulation"]
    lines = [f"transport tau=1 seed 7 t_end 20000: {m['rows']:,} rows x {m['columns']} columns, "
             f"simulation {sim:.3f} s",
             "| files (best of 3) | seconds | bytes | share of the simulation |", "|---|---|---|---|"]
    for fmt, what in (("npz", "events.csv + trace.npz + summary.json (default)"),
                      ("csv", "events.csv + trace.csv + summary.json (--trace csv)")):
        lines.append(f"| {what} | {m[fmt]:.3f} | {m[fmt + ' bytes']:,} | {100 * m[fmt] / sim:.1f} % |")
    return "\n".join(lines)


@pytest.mark.benchmark
def test_bench_outputs():
    m = measure()
    print("\n" + table(m))
    assert m["npz"] > 0 and m["csv"] > 0


if __name__ == "__main__":
    print(table(measure()))
