"""Simulator benchmarks, each side by side with a hand-written solve_ivp loop for the same
system, in the same run (``make bench``, or ``pytest -m benchmark -s tests/benchmarks/bench_sim.py``).

Each benchmark first checks that both loops compute the same events, then prints the best
of ``REPEATS`` interleaved timings; the numbers go to docs/performance.md.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hyauto

pytestmark = pytest.mark.benchmark

MODELS = Path(__file__).resolve().parents[2] / "models"
REPEATS = 5
RTOL, ATOL = 1e-8, 1e-10  # hyauto's defaults, used by both sides
ZERO_TIME = 1e-12


def best(fn, repeats: int = REPEATS):
    """(best wall time, last result) of ``repeats`` calls."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def report(name: str, hyauto_s: float, hand_s: float, extra: str = "") -> None:
    print(f"\n| {name} | {hyauto_s * 1e3:.1f} ms | {hand_s * 1e3:.1f} ms | {hyauto_s / hand_s:.2f} | {extra} |")


# ---- bouncing ball to Zeno


def hand_ball(g=9.81, e=0.8, h0=10.0, max_zero_steps=1):
    """One solve_ivp call per flight, a terminal event on h going down, v := -e v."""
    def f(t, y):
        return [y[1], -g]

    def ground(t, y):
        return y[0]

    ground.terminal, ground.direction = True, -1
    t, y, times, zero_run = 0.0, np.array([h0, 0.0]), [], 0
    while True:
        sol = solve_ivp(f, (t, 20.0), y, events=ground, rtol=RTOL, atol=ATOL)
        if sol.status != 1:
            break
        t_new = float(sol.t_events[0][0])
        zero_run = zero_run + 1 if t_new - t <= ZERO_TIME * max(1.0, t_new) else 0
        t, y = t_new, sol.y_events[0][0].copy()
        y[1] = -e * y[1]
        times.append(t)
        if zero_run > max_zero_steps:
            break
    return np.array(times)


def test_ball_to_zeno():
    model = hyauto.load(MODELS / "bouncing_ball.ha")
    runs = {
        "closed forms": lambda: hyauto.simulate(model, t_end=20, max_zero_steps=1, dt=0),
        "numeric (--no-closed-forms)": lambda: hyauto.simulate(model, t_end=20, max_zero_steps=1, dt=0, closed_forms=False),
    }
    hand_s, hand = best(hand_ball)
    for label, run in runs.items():
        sim_s, tr = best(run)
        n = min(len(hand), len(tr.events))
        np.testing.assert_allclose(tr.event_times()[:n], hand[:n], rtol=1e-9)
        report(f"ball to Zeno, {label}", sim_s, hand_s, f"{tr.transitions} bounces (hand loop {len(hand)}), {tr.status}")
    full_s, tr = best(lambda: hyauto.simulate(model, t_end=20, dt=0), repeats=2)
    print(f"\nball with the default --max-zero-steps 1000: {tr.transitions} steps, {full_s * 1e3:.0f} ms, {tr.status}")


# ---- thermostat for 1000 cycles


def hand_thermostat(cycles, a=0.1, H=30.0, lo=18.0, hi=22.0, x0=20.0):
    def off(t, x):
        return -a * x

    def on(t, x):
        return a * (H - x)

    def cold(t, x):
        return x[0] - lo

    def hot(t, x):
        return x[0] - hi

    cold.terminal, cold.direction = True, -1
    hot.terminal, hot.direction = True, 1
    t, x, times = 0.0, np.array([x0]), []
    for _ in range(cycles):
        for rhs, event in ((off, cold), (on, hot)):
            sol = solve_ivp(rhs, (t, t + 1000.0), x, events=event, rtol=RTOL, atol=ATOL)
            t, x = float(sol.t_events[0][0]), sol.y_events[0][0]
            times.append(t)
    return np.array(times)


def test_thermostat_1000_cycles():
    cycles = 1000
    period = (math.log(22 / 18) + math.log(12 / 8)) / 0.1
    t_end = math.log(20 / 18) / 0.1 + cycles * period - 1.0
    model = hyauto.load(MODELS / "thermostat.ha")
    hand_s, hand = best(lambda: hand_thermostat(cycles), repeats=3)
    for label, exact in (("closed forms", True), ("numeric (--no-closed-forms)", False)):
        sim_s, tr = best(lambda: hyauto.simulate(model, t_end=t_end, dt=0, closed_forms=exact), repeats=3)
        got = tr.event_times()
        assert len(got) == len(hand) == 2 * cycles
        np.testing.assert_allclose(got, hand, rtol=1e-6)
        report(f"thermostat, 1000 cycles, {label}", sim_s, hand_s, f"{tr.transitions} switches")


# ---- swarm


def hand_swarm(n, t_end, seed, W=100.0, speed=1.0, period=5.0):
    """All robots in one solve_ivp state, one terminal event callable per robot and wall or
    clock (5 N callables), restarted after every event."""
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(0, W, n), rng.uniform(0, W, n)
    heading, c = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, period, n)
    t, events = 0.0, 0

    def rhs(t, s):
        return np.concatenate([speed * np.cos(heading), speed * np.sin(heading), np.ones(n)])

    def make(k, kind):
        if kind == "left":
            fn = lambda t, s: s[k]  # noqa: E731
        elif kind == "right":
            fn = lambda t, s: W - s[k]  # noqa: E731
        elif kind == "bottom":
            fn = lambda t, s: s[n + k]  # noqa: E731
        elif kind == "top":
            fn = lambda t, s: W - s[n + k]  # noqa: E731
        else:
            fn = lambda t, s: period - s[2 * n + k]  # noqa: E731
        fn.terminal, fn.direction = True, -1
        return fn

    kinds = ("left", "right", "bottom", "top", "turn")
    fns = [make(k, kind) for kind in kinds for k in range(n)]
    state = np.concatenate([x, y, c])
    while t < t_end:
        sol = solve_ivp(rhs, (t, t_end), state, events=fns, rtol=RTOL, atol=ATOL)
        state = sol.y[:, -1].copy()
        t = float(sol.t[-1])
        if sol.status != 1:
            break
        hit = next(i for i, te in enumerate(sol.t_events) if len(te))
        kind, k = kinds[hit // n], hit % n
        if kind in ("left", "right"):
            heading[k] = np.pi - heading[k]
        elif kind in ("bottom", "top"):
            heading[k] = -heading[k]
        else:
            heading[k] = rng.uniform(0, 2 * np.pi)
            state[2 * n + k] = 0.0
        events += 1
    return events


@pytest.mark.parametrize("n", [10, 20, 40, 80, 160])
def test_swarm_scaling(n):
    t_end = 50.0
    model = hyauto.load(MODELS / "swarm.ha", params={"N": n})
    sim_s, tr = best(lambda: hyauto.simulate(model, t_end=t_end, seed=1, dt=0), repeats=3)
    assert tr.status == "timeout" and tr.stats["solver steps"] == 0
    hand_s, events = best(lambda: hand_swarm(n, t_end, seed=1), repeats=1 if n >= 80 else 3)
    # the hand loop draws its own random numbers: compare event rates, not events
    assert abs(events - tr.transitions) < 0.35 * tr.transitions
    report(f"swarm N = {n}, t_end = {t_end:g}", sim_s, hand_s,
           f"{tr.transitions} events ({events} in the hand loop); hyauto {sim_s / t_end * 1e3:.2f} ms "
           f"per simulated second, {sim_s / tr.transitions * 1e6:.0f} us per event")
