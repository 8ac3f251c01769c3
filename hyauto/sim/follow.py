"""Following a verifier's witness in the simulator (``simulate(..., replay=...)``).

A witness file (``hyauto deadlock --witness-out``, format ``hyauto-witness``) lists the
moves of a path from an initial state.  While steps remain, the run fires only the
witness's next move, at the earliest instant it is enabled; other enabled moves wait.
The replay **diverges** at step k when that move can never become enabled along the
flows (the run would end without it) or when the state after it leaves the witness's
(modes differ, or a value is outside the witness's interval).  After the last step
(or a divergence) the run goes on under the usual eager rules, and the replay is
**confirmed** when every step was followed and, for a deadlock or time-lock witness,
the run then ends with that status without another discrete step.
"""

from __future__ import annotations

import json
from pathlib import Path

from hyauto.compose import Move
from hyauto.errors import HyautoError
from hyauto.network import Network, State

STUCK = ("deadlock", "time-lock")
SLACK = 1e-9  # relative slack of the interval check of a value


def read_witness(source) -> dict:
    """A witness as data: a dict, or the path of a JSON witness file."""
    if isinstance(source, dict):
        return source
    p = Path(source)
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except OSError as err:
        raise HyautoError(f"{p}: cannot read the witness ({err.strerror})") from None
    except json.JSONDecodeError as err:
        raise HyautoError(f"{p}:{err.lineno}:{err.colno}: not a JSON witness ({err.msg})") from None


def witness_params(data: dict) -> dict:
    """The params the witness was found for (applied unless the caller overrides them)."""
    return dict(data.get("params") or {})


class Follower:
    """The witness's moves, and how far the run followed them."""

    def __init__(self, net: Network, data: dict):
        from hyauto.verify.witness import read_moves

        try:
            moves = read_moves(net, data)
            records = data["steps"] + data["cycle"]
        except (KeyError, TypeError, ValueError) as err:
            raise HyautoError(f"malformed witness: {type(err).__name__} {err}") from None
        self.net = net
        self.kind = data.get("kind")
        self.steps = [(k, m, r) for k, ((m, _), r) in enumerate(zip(moves, records), 1) if m is not None]
        self.done = 0  # steps followed
        self.diverged: tuple[int, str] | None = None
        self.end_j: int | None = None  # the run's discrete step count when the last step was followed

    @property
    def active(self) -> bool:
        return self.diverged is None and self.done < len(self.steps)

    def next_move(self) -> Move:
        return self.steps[self.done][1]

    def pick(self, moves: list[Move]) -> Move | None:
        """The witness's next move if it is among ``moves``."""
        target = self.next_move()
        return next((m for m in moves if m == target), None)

    def label(self) -> str:
        k, m, _ = self.steps[self.done]
        parts = [m.first] + ([m.partner] if m.partner is not None else [])
        names = " + ".join(f"{self.net.components[t.component].name}."
                           f"{self.net.components[t.component].edges[t.edge].label}" for t in parts)
        return f"step {k} ({names})"

    def followed(self, state: State, t: float, j: int) -> None:
        """The witness's next move was fired at ``t``: check the state against its record."""
        k, _, record = self.steps[self.done]
        wrong = self._mismatch(state, record.get("state") or {})
        if wrong:
            self.diverged = (k, f"after step {k} at t = {t:.10g}: {wrong}")
            return
        self.done += 1
        if self.done == len(self.steps):
            self.end_j = j

    def give_up(self, t: float, why: str) -> None:
        self.diverged = (self.steps[self.done][0], f"{self.label()} never became enabled (t = {t:.10g}: {why})")

    def _mismatch(self, state: State, record: dict) -> str:
        net = self.net
        for c in net.components:
            want = (record.get("modes") or {}).get(c.name)
            have = c.modes[state.modes[c.index]]
            if want is not None and want != have:
                return f"{c.name} is in {have}, the witness says {want}"
        index = {n: i for i, n in enumerate(net.names)}
        for name, bound in (record.get("values") or {}).items():
            if name not in index:
                continue
            x = float(state.v[index[name]])
            lo, hi = (bound, bound) if not isinstance(bound, list) else (bound[0], bound[1])
            eps = SLACK * max(1.0, abs(x))
            if not (float(lo) - eps <= x <= float(hi) + eps):
                return f"{name} = {x:.10g}, outside the witness's [{lo}, {hi}]"
        return ""

    def result(self, status: str, j: int) -> dict:
        """``{confirmed, steps, diverged_at, reason}`` for the run's final ``status``."""
        n = len(self.steps)
        if self.diverged is not None:
            k, why = self.diverged
            return {"confirmed": False, "steps": self.done, "diverged_at": k, "reason": why}
        if self.done < n:
            k = self.steps[self.done][0]
            return {"confirmed": False, "steps": self.done, "diverged_at": k,
                    "reason": f"the run ended ({status}) before {self.label()}"}
        if self.kind in STUCK:
            if j != self.end_j:
                return {"confirmed": False, "steps": n, "diverged_at": None,
                        "reason": f"after the witness's {_steps(n, verb=False)} the run went on ({j - self.end_j} more "
                                  f"discrete steps): the end state is not stuck"}
            if status != self.kind:
                return {"confirmed": False, "steps": n, "diverged_at": None,
                        "reason": f"after the witness's {_steps(n, verb=False)} the run ended {status}, not {self.kind}"}
        said = f", and the run ends {status} there" if self.kind in STUCK else ""
        return {"confirmed": True, "steps": n, "diverged_at": None,
                "reason": f"the witness's {_steps(n)} followed{said}"}


def _steps(n: int, verb: bool = True) -> str:
    words = "1 step" if n == 1 else f"{n} steps"
    return words + (" was" if n == 1 else " were") if verb else words
