"""Concrete replay of a witness: the check that a finding is real.

The witness's moves are fired again through :func:`hyauto.compose.fire` on concrete
states (floats, random draws taken from the witness), with concrete delays chosen so
that each move's guard holds, and each concrete state must lie in the abstract state the
witness passes through.  The end state must then have the finding's property
concretely: stuck (and not an end) for a deadlock or a time-lock, back at the start of
the cycle with time frozen for a Zeno cycle, inside the bottom component for
non-progress, the predicate true for reachability (at once, or after the earliest delay
found that makes it true: the replay's last state is then the one after that delay).

Delays are exact for clocks and for flows whose rate reads no clock or continuous
variable (piecewise-constant rates); a witness that needs another flow to run is left
unconfirmed here (the simulator's replay can follow it).  Under zones the delays are the
abstraction's (:meth:`~hyauto.verify.zones.Zones.timing`, back-propagated through the
zones of the path) and the end state is checked by the zone machinery on its point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hyauto.compose import enabled_moves, fire
from hyauto.network import Env, State
from hyauto.verify.checks import DEADLOCK, NON_PROGRESS, REACHABLE, TIMELOCK, ZENO, Finding
from hyauto.witnessfile import PICKS, ReplayRng
from hyauto.verify.explore import Graph
from hyauto.verify.intervals import Interval, Undecided, bounds, interval

MAX_WINDOWS = 1000  # windows of delays evaluated when looking for one where the predicate holds
MAX_DOUBLINGS = 60  # an unbounded delay is looked for up to 2^MAX_DOUBLINGS


@dataclass
class Replay:
    confirmed: bool
    reason: str
    states: list[State] = field(default_factory=list)  # the concrete state after each step
    pick: str = PICKS[0]  # where in their ranges the real draws were taken (choices.PICKS)
    waits: list[float] = field(default_factory=list)  # the delay before each step's move
    end_wait: float = 0.0  # the delay after the last step (zones: into the stuck or the predicate's valuations)


class _Refuted(Exception):
    pass


def _rates(abst, c: State) -> list[tuple[int, float]]:
    """(element, rate) of every flowing variable; a rate must not read a flowing variable
    (it is evaluated with every flowing variable left open)."""
    out = []
    lifted = abst.lift(c)
    flows = abst.flowing(lifted)
    open_v = lifted.v.copy()
    for pos, _, _ in flows:
        open_v[pos] = Interval(-math.inf, math.inf)
    for pos, getter, ci in flows:
        if getter is None:
            out.append((pos, 1.0))
            continue
        try:
            r = getter(Env(open_v, c.modes, (), None, ci))
        except Undecided:
            r = None
        if r is None or isinstance(r, Interval):
            raise _Refuted(f"the rate of {abst.net.names[pos]} changes while time passes; "
                           "replaying it needs the simulator")
        out.append((pos, float(r)))
    return out


def _advance(abst, c: State, d: float, snap: tuple[int, float] | None = None) -> State | None:
    """``c`` after a delay ``d`` (None if an urgent mode or an invariant forbids it)."""
    if d == 0:
        return c
    if abst.urgent(c):
        return None
    v = c.v.copy()
    for pos, r in _rates(abst, c):
        v[pos] = v[pos] + r * d
    if snap is not None:
        v[snap[0]] = snap[1]
    later = State(c.modes, v)
    return later if abst.invariant(abst.lift(later))[0] is True else None


def _delays(abst, c: State, box: State) -> list[float]:
    """Delays after which ``c``'s flowing variables lie in the firing box."""
    lo_d, hi_d = 0.0, math.inf
    flowing = dict(_rates(abst, c))
    for pos, x in enumerate(c.v):
        blo, bhi = bounds(box.v[pos])
        r = flowing.get(pos, 0.0)
        if r == 0:
            if not blo - 1e-9 * max(1, abs(x)) <= x <= bhi + 1e-9 * max(1, abs(x)):
                return []
            continue
        a, b = (blo - x) / r, (bhi - x) / r
        lo_d, hi_d = max(lo_d, min(a, b)), min(hi_d, max(a, b))
    if lo_d > hi_d:
        return []
    out = [lo_d]
    out += [(lo_d + hi_d) / 2, hi_d] if math.isfinite(hi_d) else [lo_d + 1.0]
    return sorted(set(out))


def _first_bound(abst, c: State) -> tuple[float, int, float] | None:
    """(delay, element, bound) of the first invariant bound a flowing variable of ``c``
    reaches (None if time is not bounded)."""
    lower, upper = abst.limits(abst.lift(c).v, c.modes)
    best = None
    for pos, r in _rates(abst, c):
        x = c.v[pos]
        bound = upper[pos] if r > 0 else (lower[pos] if r < 0 else math.inf)
        if r == 0 or not math.isfinite(bound):
            continue
        d = (bound - x) / r
        if best is None or d < best[0]:
            best = (max(d, 0.0), pos, float(bound))
    return best


def _longest_delay(abst, c: State) -> State | None:
    """``c`` after the longest delay the invariants allow (None if time is not bounded)."""
    best = _first_bound(abst, c)
    return None if best is None else _advance(abst, c, best[0], (best[1], best[2]))


def _step(abst, g: Graph, e: int, c: State, number: int, pick: str, wait: float | None = None) -> tuple[State, float]:
    """The concrete state after edge ``e`` from ``c``, and the delay taken before its
    move (``wait`` when the abstraction chose it: zones)."""
    step = g.steps[e]
    source, target = g.states[g.src[e]], g.states[g.dst[e]]
    net = abst.net
    if step.move is None:
        later = _longest_delay(abst, c)
        if later is None:
            raise _Refuted("time does not reach an invariant's bound")
        return later, 0.0
    candidates = [0.0]
    if wait is not None:
        candidates = [wait]
    elif abst.timed:
        box = abst.firing_box(source, step.move)
        candidates = _delays(abst, c, box) if box is not None else []
    for d in candidates:
        now = _advance(abst, c, d)
        if now is None or step.move not in enabled_moves(net, now):
            continue
        fired = fire(net, now, step.move, ReplayRng(step.events, pick))
        if abst.invariant(abst.lift(fired.state))[0] is not True:
            continue
        if abst.covers(target, fired.state):
            return fired.state, d
    raise _Refuted(f"step {number}: the move cannot be taken concretely")


def _stuck(abst, c: State, kind: str) -> str | None:
    """Why ``c`` is not concretely stuck as ``kind`` says (None when it is)."""
    lifted = abst.lift(c)
    if abst.accepted(lifted) is not False:
        return "the end state is accepted (goal or all final)"
    if abst.zoned:
        stuck, bounded, can_delay = abst.concrete(c)
        if not stuck:
            return "a move is enabled in the end state, now or after a delay"
        if kind == TIMELOCK:
            return "time can still pass in the end state" if can_delay else None
        return "time is bounded in the end state" if bounded else None
    if not abst.timed:
        if abst.successors(c):
            return "a move is enabled in the end state"
        urgent = bool(abst.urgent(c))
        return None if urgent == (kind == TIMELOCK) else f"the end state is not a {kind}"
    if kind == TIMELOCK:
        if abst.time(lifted).can_delay:
            return "time can still pass in the end state"
        return "a move is enabled in the end state" if abst.successors(lifted) else None
    info = abst.time(lifted)
    if info.bounded:
        return "time is bounded in the end state"
    if info.opaque:
        return "an invariant the intervals cannot bound may stop time in the end state"
    later = abst.close(lifted)
    if abst.accepted(later) is not False:
        return "the goal may hold after a delay"
    return "a move may be enabled after a delay" if abst.successors(later) else None


def replay(g: Graph, finding: Finding, predicate=None) -> Replay:
    """Replay ``finding``'s witness concretely; ``predicate`` for reachability findings.

    Real random draws are replayed at the middle of their range, then (if that does not
    confirm the finding) at the low and at the high end."""
    edges = finding.path + finding.cycle
    real = any(ev[0] == "real" for e in edges for ev in g.steps[e].events) or any(
        ev[0] == "real" for ev in g.initial_events.get(g.root(finding.target), ()))
    result = None
    for pick in PICKS if real else PICKS[:1]:
        result = _replay(g, finding, predicate, pick)
        if result.confirmed:
            break
    return result


def _replay(g: Graph, finding: Finding, predicate, pick: str) -> Replay:
    abst = g.abstraction
    net = abst.net
    root = g.root(finding.target)
    c = net.initial_state(ReplayRng(g.initial_events.get(root, ()), pick))
    states = [c]
    waits: list[float] = []
    end_wait = 0.0
    try:
        if not abst.covers(g.states[root], c):
            raise _Refuted("the initial state differs")
        chosen = [None] * (len(finding.path) + len(finding.cycle))
        end = 0.0
        if abst.zoned:
            timing = abst.timing(g, finding, predicate)
            if timing is None:
                raise _Refuted("no concrete delays were found in the zones along the witness")
            chosen, end = [float(w) for w in timing[0]], float(timing[1])
        for k, e in enumerate(finding.path):
            c, d = _step(abst, g, e, c, len(states), pick, chosen[k])
            states.append(c)
            waits.append(d)
        if abst.zoned and end > 0 and finding.kind in (DEADLOCK, TIMELOCK, REACHABLE):
            later = _advance(abst, c, end)
            if later is None:
                raise _Refuted("the last delay leaves the invariants")
            c, end_wait = later, end
            states[-1] = c
        why = None
        if finding.kind in (DEADLOCK, TIMELOCK):
            why = _stuck(abst, c, finding.kind)
        elif finding.kind == ZENO:
            first = len(finding.path)
            if abst.zoned and chosen[first]:
                # under zones the cycle's first state may stand for more (subsumption): wait
                # into the valuation the cycle repeats from
                later = _advance(abst, c, chosen[first])
                if later is None:
                    raise _Refuted("the delay into the cycle leaves the invariants")
                c, chosen[first] = later, 0.0
                states[-1] = c
            start = c
            for k, e in enumerate(finding.cycle, len(finding.path)):
                if not _frozen(abst, c):
                    raise _Refuted("time can pass on the cycle")
                c, d = _step(abst, g, e, c, len(states), pick, chosen[k])
                states.append(c)
                waits.append(d)
            if c.modes != start.modes or not np.allclose(c.v, start.v):
                why = "the cycle does not come back to the same state"
        elif finding.kind == NON_PROGRESS:
            if not finding.bottom:
                why = "may moves lead out of the component: it may not be a trap"
            elif not _goal_false(abst, g, finding):
                why = "the goal may hold in the bottom component"
        elif finding.kind == REACHABLE:
            reached = _reached(abst, c, predicate)
            if reached is None:
                why = "the predicate is false in the end state and after the delays tried"
            else:
                states[-1] = reached
        if why is not None:
            return Replay(False, why, states, pick, waits, end_wait)
    except _Refuted as err:
        return Replay(False, str(err), states, pick, waits, end_wait)
    return Replay(True, "confirmed by concrete replay", states, pick, waits, end_wait)


def _frozen(abst, c: State) -> bool:
    """Time cannot pass in the concrete state ``c``."""
    if abst.timed:
        return not abst.time(abst.lift(c)).can_delay
    return bool(abst.urgent(c))


def _goal_false(abst, g: Graph, finding: Finding) -> bool:
    return all(abst.goal(g.states[m]) is False for m in finding.states)


def _holds(abst, c: State, predicate) -> bool:
    return abst.truth(predicate, abst.lift(c)) is True


def _reached(abst, c: State, predicate) -> State | None:
    """``c`` after the shortest delay the invariants allow at which ``predicate`` holds
    (found to within rounding; None when none is found): no delay, else the earliest one
    :func:`_earliest` finds, else the longest delay."""
    if _holds(abst, c, predicate):
        return c
    if not abst.timed:
        return None
    rates = [(pos, r) for pos, r in _rates(abst, c) if r != 0]
    if not rates:
        return None
    longest = _first_bound(abst, c)
    found = _earliest(abst, c, rates, predicate, math.inf if longest is None else longest[0])
    if found is None and longest is not None:
        later = _advance(abst, c, longest[0], (longest[1], longest[2]))
        found = later if later is not None and _holds(abst, later, predicate) else None
    return found


def _earliest(abst, c: State, rates: list[tuple[int, float]], predicate, horizon: float) -> State | None:
    """``c`` after the earliest delay in [0, ``horizon``] at which ``predicate`` holds, by
    bisection: the predicate is evaluated over the intervals each flowing variable sweeps
    in a window of delays, earliest window first; a window where it surely holds gives its
    start, one where it may hold is halved (down to rounding: then both ends are tried).
    An unbounded horizon is cut into [0, 1], [1, 2], [2, 4]... up to 2^MAX_DOUBLINGS."""
    if math.isfinite(horizon):
        windows = [(0.0, horizon)]
    else:
        ends = [0.0] + [2.0 ** k for k in range(MAX_DOUBLINGS + 1)]
        windows = list(zip(ends, ends[1:]))[::-1]
    for _ in range(MAX_WINDOWS):
        if not windows:
            return None
        d0, d1 = windows.pop()
        value = abst.truth(predicate, _swept(abst, c, rates, d0, d1))
        if value is False:
            continue
        mid = (d0 + d1) / 2
        split = d0 < mid < d1
        tries = ((d0,) if value is True else ()) if split else (d0, d1)
        for d in tries:
            later = _advance(abst, c, d)
            if later is not None and _holds(abst, later, predicate):
                return later
        if split:
            windows += [(mid, d1), (d0, mid)]
    return None


def _swept(abst, c: State, rates: list[tuple[int, float]], d0: float, d1: float) -> State:
    """The lifted ``c`` with each flowing variable over the values it takes for the delays in [d0, d1]."""
    lifted = abst.lift(c)
    for pos, r in rates:
        a, b = c.v[pos] + r * d0, c.v[pos] + r * d1
        lifted.v[pos] = interval(min(a, b), max(a, b))
    return lifted
