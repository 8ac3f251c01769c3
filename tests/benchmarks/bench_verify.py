"""States per second of the deadlock search on the dining philosophers, N = 6..9.

Baseline in the same run: a plain-Python breadth-first search over the same semantics
(tuples of modes and forks, the ``brute_force`` of ``tests/test_verify_philosophers.py``),
the honest yardstick for what the general move semantics costs.  Best of 3 runs each.

    .venv/bin/python tests/benchmarks/bench_verify.py
    .venv/bin/python -m pytest -m benchmark tests/benchmarks/bench_verify.py -s
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import hyauto  # noqa: E402
from hyauto.network import build_network  # noqa: E402
from hyauto.verify.search import deadlock_search  # noqa: E402
from test_verify_philosophers import PLAIN, brute_force  # noqa: E402

SIZES = (6, 7, 8, 9)
REPEAT = 3


def best_of(fn):
    best, result = float("inf"), None
    for _ in range(REPEAT):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def measure(n: int) -> dict:
    net = build_network(hyauto.loads(PLAIN, params={"N": n}))
    seconds, outcome = best_of(lambda: deadlock_search(net))
    base_seconds, (dist, transitions, _) = best_of(lambda: brute_force(n, ordered=False))
    report = outcome.report
    assert report.states == len(dist) and report.transitions == transitions and report.verdict == "found"
    return {"N": n, "states": report.states, "transitions": report.transitions, "seconds": seconds,
            "states_per_s": report.states / seconds, "baseline_seconds": base_seconds,
            "baseline_states_per_s": len(dist) / base_seconds}


def table(rows: list[dict]) -> str:
    lines = ["| N | states | transitions | hyauto deadlock (s) | states/s | baseline BFS (s) | baseline states/s | ratio |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['N']} | {r['states']:,} | {r['transitions']:,} | {r['seconds']:.3f} | "
                     f"{r['states_per_s']:,.0f} | {r['baseline_seconds']:.4f} | {r['baseline_states_per_s']:,.0f} | "
                     f"{r['baseline_states_per_s'] / r['states_per_s']:.1f}x |")
    return "\n".join(lines)


@pytest.mark.benchmark
def test_bench_philosophers():
    rows = [measure(n) for n in SIZES]
    print("\n" + table(rows))
    assert all(r["states_per_s"] > 0 for r in rows)


if __name__ == "__main__":
    print(table([measure(n) for n in SIZES]))
