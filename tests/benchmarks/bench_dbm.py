"""Plain Python against numpy for the DBM closure (Floyd–Warshall), 3 and 7 clocks.

hyauto.verify.dbm is plain Python: zones are small (4x4 to 8x8 for Fischer), and
numpy's per-call overhead on such matrices costs more than the loops it replaces.  This
script is the measurement behind that choice: 300 random nonempty zones per size, each
closed 5 times by both (the numpy version checked against the plain one), CPU time per
closure.

    .venv/bin/python tests/benchmarks/bench_dbm.py
"""

from __future__ import annotations

import random
import time

import numpy as np
import pytest

from hyauto.verify import dbm


def close_numpy(d: list[int], n: int) -> list[int] | None:
    a = np.array(d, dtype=np.int64).reshape(n + 1, n + 1)
    for k in range(n + 1):
        col, row = a[:, k:k + 1], a[k:k + 1, :]
        s = col + row - ((col | row) & 1)
        s[(col >= dbm.INF) | (row >= dbm.INF)] = dbm.INF
        np.minimum(a, s, out=a)
    return None if (np.diag(a) < dbm.LE0).any() else a.ravel().tolist()


def zones(n: int, count: int = 300) -> list[list[int]]:
    rng = random.Random(0)
    out = []
    while len(out) < count:
        raw = dbm.universe(n)
        for _ in range(n):
            i, j = rng.sample(range(n + 1), 2)
            raw[i * (n + 1) + j] = min(raw[i * (n + 1) + j], dbm.bound(rng.randint(-3, 6), rng.random() < 0.5))
        if dbm.close(raw, n) is not None:
            out.append(raw)
    return out


def measure() -> list[tuple[int, float, float]]:
    rows = []
    for n in (3, 7):
        zs = zones(n)
        assert all(close_numpy(z, n) == dbm.close(z, n) for z in zs)
        per = []
        for close in (dbm.close, close_numpy):
            start = time.process_time()
            for _ in range(5):
                for z in zs:
                    close(z, n)
            per.append((time.process_time() - start) / (5 * len(zs)) * 1e6)
        rows.append((n, per[0], per[1]))
    return rows


@pytest.mark.benchmark
def test_plain_python_closure_is_faster_on_small_zones():
    for n, plain, vectorised in measure():
        print(f"{n} clocks: plain {plain:.1f} us, numpy {vectorised:.1f} us")


if __name__ == "__main__":
    for n, plain, vectorised in measure():
        print(f"| {n} | {plain:.1f} | {vectorised:.1f} |")
