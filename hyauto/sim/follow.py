"""Following a verifier's witness in the simulator (``simulate(..., replay=...)``).

A witness file (``hyauto deadlock --witness-out``, format ``hyauto-witness``) lists the
moves of a path from an initial state, with the random draws of the initial state and of
each move.  While steps remain, the run fires only the witness's next move, at the
earliest instant it is enabled; other enabled moves wait.  A step with a ``wait`` (zone
witnesses: the delay before the move, after the previous move or the start) is fired
exactly that long after the previous one, not earlier (the eager rule does not apply):
the replay is refuted at that step when time cannot pass that long (an invariant would be
left, an urgent or committed mode) or when the move is not enabled then.  After the last
move, an ``end_wait`` holds every move back for that long.  The run's random generator
(:meth:`Follower.generator`) gives the witness's draws instead of the seeded ones: the
initial state's, then each followed move's.  The replay **diverges** at step k when that
move can never become enabled along the flows (the run would end without it) or when the
state after it leaves the witness's (modes differ, or a value is outside the witness's
interval).  After the last step (or a divergence) the run goes on under the usual eager
rules with the seeded draws, and the replay is **confirmed** when every step was
followed and, for a deadlock or time-lock witness, the run then ends with that status
without another discrete step.  A delay step of the witness (up to an invariant's bound)
has no move: the run follows it by letting time pass.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hyauto.compose import Move
from hyauto.errors import HyautoError, shown
from hyauto.network import Network, State
from hyauto.witnessfile import PICKS, ReplayRng, read_draws, read_moves

STUCK = ("deadlock", "time-lock")
SLACK = 1e-9  # relative slack of the interval check of a value


def read_witness(source) -> dict:
    """A witness as data: a dict, or the path of a JSON witness file."""
    if isinstance(source, dict):
        return source
    p = Path(source)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as err:
        raise HyautoError(f"{p}: cannot read the witness ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise HyautoError(f"{p}: not a JSON witness (byte {err.start + 1} is not UTF-8 text)") from None
    except json.JSONDecodeError as err:
        raise HyautoError(f"{p}:{err.lineno}:{err.colno}: not a JSON witness ({err.msg})") from None
    except RecursionError:
        raise HyautoError(f"{p}: not a witness of hyauto deadlock --witness-out (JSON nested too deeply)") from None
    if not isinstance(data, dict):
        raise HyautoError(f"{p}: not a witness of hyauto deadlock --witness-out (a JSON object)")
    return data


def witness_params(data: dict) -> dict:
    """The params the witness was found for (applied unless the caller overrides them)."""
    params = data.get("params") or {}
    if not isinstance(params, dict) or not all(
            isinstance(v, (bool, int, float)) for v in params.values()):
        raise HyautoError(f"malformed witness: params is an object of param names to numbers or bools, "
                          f"not {shown(params)}")
    return dict(params)


def _state(record, where: str) -> dict:
    """The state a witness records ({modes, values}), checked for its shape."""
    if not isinstance(record, dict):
        raise HyautoError(f"malformed witness: {where} is an object, not {shown(record)}")
    modes, values = record.get("modes") or {}, record.get("values") or {}
    if not isinstance(modes, dict) or not all(isinstance(m, str) for m in modes.values()):
        raise HyautoError(f"malformed witness: the modes in {where} are an object of names to modes, "
                          f"not {shown(modes)}")
    if not isinstance(values, dict) or not all(_bound(b) for b in values.values()):
        raise HyautoError(f"malformed witness: the values in {where} are an object of names to numbers, "
                          f"bools or [lo, hi], not {shown(values)}")
    return record


def _value(x) -> bool:
    return isinstance(x, (int, float))  # (bools included: a bool variable's value)


def _bound(b) -> bool:
    return _value(b) or (isinstance(b, list) and len(b) == 2 and all(map(_value, b)))


def _wait(record, where: str) -> float | None:
    """A recorded delay (``wait``, ``end_wait``): a number >= 0, or absent."""
    if record is None:
        return None
    if isinstance(record, bool) or not isinstance(record, (int, float)) or not record >= 0:
        raise HyautoError(f"malformed witness: {where} is a delay (a number >= 0), not {shown(record)}")
    return float(record)


@dataclass(frozen=True)
class _Step:
    """A move step of the witness: its number (delays included), move, record, draws, and
    the delay before it (None: at the earliest instant)."""

    number: int
    move: Move
    record: dict
    draws: list[tuple]
    wait: float | None


class Follower:
    """The witness's moves, and how far the run followed them."""

    def __init__(self, net: Network, data: dict):
        try:
            moves = read_moves(net, data)
            records = data["steps"] + data["cycle"]
            self.initial_draws = read_draws(data["initial"]["draws"])
            self.initial_state = _state(data["initial"].get("state") or {}, "the initial state")
            waits = []
            for k, r in enumerate(records, 1):
                _state(r.get("state") or {}, f"the state of step {k}")
                waits.append(_wait(r.get("wait"), f"the wait of step {k}"))
            self.end_wait = _wait(data.get("end_wait"), "end_wait")
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise HyautoError(f"malformed witness: {type(err).__name__} {err}") from None
        self.net = net
        self.kind = data.get("kind")
        self.params = ", ".join(f"{k}={v}" for k, v in (data.get("params") or {}).items()) or "none"
        self.real_draws = data.get("real_draws") or PICKS[0]  # where the verifier's replay took them
        if self.real_draws not in PICKS:
            raise HyautoError(f"malformed witness: real_draws is {self.real_draws!r}, not one of {', '.join(PICKS)}")
        self.total = len(records)  # the witness's steps, delays included
        self.steps = [_Step(k, m, r, d, w) for k, ((m, d), r, w) in enumerate(zip(moves, records, waits), 1)
                      if m is not None]
        self.done = 0  # moves followed
        self.diverged: tuple[int, str] | None = None
        self.draws: ReplayRng | None = None
        # the run's discrete step count when the last move was followed (0: the witness has none)
        self.end_j: int | None = None if self.steps else 0
        self.last_t = 0.0  # when the last move was followed (the start before the first)

    def generator(self, rng: np.random.Generator) -> ReplayRng:
        """The run's random generator: the witness's draws, then ``rng``'s."""
        self.draws = ReplayRng(self.initial_draws, self.real_draws, fallback=rng)
        return self.draws

    @property
    def active(self) -> bool:
        return self.diverged is None and self.done < len(self.steps)

    def next_move(self) -> Move:
        return self.steps[self.done].move

    def due(self) -> float | None:
        """The time before which no move may fire: the witness's next move's (the previous
        move's time plus its ``wait``), or after the last move the end of ``end_wait``;
        None when the witness says nothing (eager firing)."""
        if self.diverged is not None:
            return None
        wait = self.steps[self.done].wait if self.done < len(self.steps) else self.end_wait
        return None if wait is None else self.last_t + wait

    def late(self, t: float) -> None:
        """The witness's next move is not enabled at ``t``, its due time: refuted there."""
        self._release()
        step = self.steps[self.done]
        self.diverged = (step.number, f"{self.label()} is not enabled after the witness's wait of "
                                      f"{step.wait:.10g} (t = {t:.10g})")

    def pick(self, moves: list[Move]) -> Move | None:
        """The witness's next move if it is among ``moves``; the run fires it next, and
        its random draws are the witness's."""
        target = self.next_move()
        move = next((m for m in moves if m == target), None)
        if move is not None and self.draws is not None:
            self.draws.load(self.steps[self.done].draws)
        return move

    def label(self) -> str:
        step = self.steps[self.done]
        m = step.move
        parts = [m.first] + ([m.partner] if m.partner is not None else [])
        names = " + ".join(f"{self.net.components[t.component].name}."
                           f"{self.net.components[t.component].edges[t.edge].label}" for t in parts)
        return f"step {step.number} ({names})"

    def started(self, state: State) -> None:
        """The run's initial state, checked against the witness's (params given to the
        replay may have changed it): a difference refutes the replay at step 0."""
        wrong = self._misfit() or self._mismatch(state, self.initial_state)
        if wrong:
            self._release()
            self.diverged = (0, f"the initial state: {wrong}")

    def followed(self, state: State, t: float, j: int) -> None:
        """The witness's next move was fired at ``t``: check the state against its record."""
        self._release()
        step = self.steps[self.done]
        wrong = self._misfit() or self._mismatch(state, step.record.get("state") or {})
        if wrong:
            self.diverged = (step.number, f"after step {step.number} at t = {t:.10g}: {wrong}")
            return
        self.done += 1
        self.last_t = t
        if self.done == len(self.steps):
            self.end_j = j

    def give_up(self, t: float, why: str) -> None:
        self._release()
        self.diverged = (self.steps[self.done].number, f"{self.label()} never became enabled (t = {t:.10g}: {why})")

    def _release(self) -> None:
        """The draws from now on are the seeded generator's (until the next move is picked)."""
        if self.draws is not None:
            self.draws.load([])

    def _misfit(self) -> str:
        """A witness's draw that did not fit the model's draw (see ReplayRng), if any."""
        return (self.draws.misfit or "") if self.draws is not None else ""

    def _mismatch(self, state: State, record: dict) -> str:
        net = self.net
        modes = record.get("modes") or {}
        if modes:  # (the witness names every component: another set is another network)
            names = {c.name for c in net.components}
            ours = [c.name for c in net.components if c.name not in modes]
            theirs = [name for name in modes if name not in names]
            if ours or theirs:
                which = f"{_some(ours)} not in the witness" if ours else f"its {_some(theirs)} not in this network"
                return f"the witness is of another network (its params: {self.params}): {which}"
        for c in net.components:
            want = modes.get(c.name)
            have = c.modes[state.modes[c.index]]
            if want is not None and want != have:
                return f"{c.name} is in {have}, the witness says {want}"
        index = {n: i for i, n in enumerate(net.names)}
        for name, bound in (record.get("values") or {}).items():
            if name not in index:
                return f"the witness's {name} is not a variable of this network (its params: {self.params})"
            x = float(state.v[index[name]])
            lo, hi = (bound, bound) if not isinstance(bound, list) else (bound[0], bound[1])
            eps = SLACK * max(1.0, abs(x))
            if not (float(lo) - eps <= x <= float(hi) + eps):
                return f"{name} = {x:.10g}, outside the witness's [{lo}, {hi}]"
        return ""

    def result(self, status: str, j: int) -> dict:
        """``{confirmed, steps, diverged_at, reason}`` for the run's final ``status``
        (``steps``: the witness's steps followed, delays included)."""
        n = self.total
        if self.diverged is not None:
            k, why = self.diverged
            return {"confirmed": False, "steps": max(k - 1, 0), "diverged_at": k, "reason": why}
        if self.done < len(self.steps):
            k = self.steps[self.done].number
            return {"confirmed": False, "steps": k - 1, "diverged_at": k,
                    "reason": f"the run ended ({status}) before {self.label()}"}
        if self.kind in STUCK:
            if j != self.end_j:
                return {"confirmed": False, "steps": n, "diverged_at": None,
                        "reason": f"after the witness's {_count(n, 'step')} the run went on "
                                  f"({_count(j - self.end_j, 'more discrete step')}): the end state is not stuck"}
            if status != self.kind:
                return {"confirmed": False, "steps": n, "diverged_at": None,
                        "reason": f"after the witness's {_count(n, 'step')} the run ended {status}, not {self.kind}"}
        if not n:
            said = f", and the run ends {status} without a discrete step" if self.kind in STUCK else ""
            return {"confirmed": True, "steps": 0, "diverged_at": None, "reason": "the witness has no step" + said}
        said = f", and the run ends {status} there" if self.kind in STUCK else ""
        return {"confirmed": True, "steps": n, "diverged_at": None,
                "reason": f"the witness's {_count(n, 'step')} {'was' if n == 1 else 'were'} followed{said}"}


def _count(n: int, what: str) -> str:
    return f"{n} {what}" + ("" if n == 1 else "s")


def _some(names: list[str]) -> str:
    """``a, b is``/``are``: the first few of ``names``."""
    shown = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    return f"{shown} {'is' if len(names) == 1 else 'are'}"
