"""The result of a simulation: sampled valuations, discrete events and a run status.

Everything is numpy arrays or plain Python data (no pandas).  ``Trace.to_csv(dir)``
writes ``trace.csv`` and ``events.csv``, ``Trace.to_json(dir)`` writes ``summary.json``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hyauto import jsontext
from hyauto.errors import UnknownName
from hyauto.paths import output_directory
from hyauto.sim.display import TraceView

STATUSES = ("completed", "deadlock", "livelock", "timeout", "zeno", "time-lock", "error")


@dataclass(frozen=True)
class Event:
    """One component's move at a discrete step (a broadcast gives one row per participant)."""

    t: float
    j: int  # the step: the state after it has hybrid time (t, j)
    component: str
    edge: str
    source: str
    target: str
    sync: str | None
    binding: str = ""  # select values, e.g. "j=3"


class _Rows:
    """A table that grows by rows, kept in blocks of ``BLOCK`` rows: appending copies into
    the last block, and the blocks are joined once at the end (a table that is copied into
    a larger one as it grows touches twice the memory, and fresh memory is slow to touch).
    Rows given as tuples (``append``: the time and step, the modes) wait in a list and are
    converted a block at a time, which costs less than one conversion per row."""

    BLOCK = 512

    def __init__(self, width: int, dtype):
        self.width, self.dtype = width, dtype
        self.blocks: list[np.ndarray] = []
        self.k = self.BLOCK  # rows used in the last block
        self.waiting: list[tuple] = []  # appended rows not yet in a block, in order

    def _room(self) -> np.ndarray:
        if self.k == self.BLOCK:
            self.blocks.append(np.empty((self.BLOCK, self.width), dtype=self.dtype))
            self.k = 0
        return self.blocks[-1]

    def add(self, row: np.ndarray) -> None:
        """Copy the row (an array, which its owner may change later)."""
        if self.waiting:
            self._flush()
        self._room()[self.k] = row
        self.k += 1

    def append(self, row: tuple) -> None:
        """Add a row of Python numbers."""
        self.waiting.append(row)
        if len(self.waiting) == self.BLOCK:
            self._flush()

    def _flush(self) -> None:
        rows = np.array(self.waiting, dtype=self.dtype).reshape(len(self.waiting), self.width)
        self.waiting = []
        self._copy(rows)

    def extend(self, rows: np.ndarray) -> None:
        if self.waiting:
            self._flush()
        self._copy(rows)

    def _copy(self, rows: np.ndarray) -> None:
        done = 0
        while done < len(rows):
            block = self._room()
            take = min(self.BLOCK - self.k, len(rows) - done)
            block[self.k:self.k + take] = rows[done:done + take]
            self.k += take
            done += take

    def array(self) -> np.ndarray:
        if self.waiting:
            self._flush()
        if not self.blocks:
            return np.zeros((0, self.width), dtype=self.dtype)
        return np.concatenate(self.blocks[:-1] + [self.blocks[-1][:self.k]])


class Recorder:
    """Collects trace rows: on the --dt grid during flows and around every discrete step.

    ``columns``: the valuation entries kept in each row (None: all of them)."""

    def __init__(self, n: int, ncomp: int, dt: float | None, columns: np.ndarray | None = None):
        self.dt = dt
        self.next_k = 1  # the next grid time is next_k * dt
        self.columns = columns
        width = n if columns is None else len(columns)
        self.tj = _Rows(2, float)  # t and j (exact as floats: j < 2**53)
        self.ms = _Rows(ncomp, np.int32)
        self.vs = _Rows(width, float)
        self.n, self.ncomp = n, ncomp
        self.last: tuple[float, int] | None = None

    def row(self, t: float, j: int, modes, v: np.ndarray) -> None:
        at = (t, j)
        if self.last == at:
            return
        self.tj.append(at)
        self.ms.append(modes)
        self.vs.add(v if self.columns is None else v[self.columns])
        self.last = at

    def grid(self, t_until: float, after: float, j: int, modes, states) -> None:
        """Rows at the grid times in (after, t_until]; ``states(ts)`` gives their valuations."""
        if not self.dt:
            return
        k_lo = max(self.next_k, int(np.floor(after / self.dt)) + 1)
        k_hi = int(np.floor(t_until / self.dt))
        if k_hi < k_lo:
            return
        ts = np.arange(k_lo, k_hi + 1) * self.dt
        ts = ts[(ts > after) & (ts <= t_until)]
        self.next_k = k_hi + 1
        if not len(ts):
            return
        self.tj.extend(np.column_stack([ts, np.full(len(ts), j)]))
        self.ms.extend(np.tile(np.array(modes, dtype=np.int32), (len(ts), 1)))
        rows = states(ts)
        self.vs.extend(rows if self.columns is None else rows[:, self.columns])
        self.last = (float(ts[-1]), j)

    def arrays(self):
        tj = self.tj.array()
        return tj[:, 0].copy(), tj[:, 1].astype(int), self.ms.array(), self.vs.array()


@dataclass
class Trace(TraceView):
    """A simulation run.  Arrays share one row per sample: ``t``, ``j``, ``values(name)``;
    ``plot()``, ``to_dataframe()`` and the notebook view come from :class:`TraceView`."""

    status: str
    reason: str
    t: np.ndarray
    j: np.ndarray
    mode_index: np.ndarray  # (rows, components): mode numbers
    data: np.ndarray  # (rows, variables)
    names: tuple[str, ...]  # variable names: "ball.h", "robots[2].x", "k[0]"
    components: tuple[str, ...]
    mode_names: tuple[tuple[str, ...], ...]  # per component
    events: list[Event]
    t_final: float
    horizon: float
    transitions: int
    seed: int
    params: dict
    wall_time: float
    model: str = ""
    stats: dict = field(default_factory=dict)
    replay: dict | None = None  # with simulate(replay=...): confirmed, steps, diverged_at, reason

    def values(self, name: str) -> np.ndarray:
        """The samples of variable ``name`` (e.g. ``"ball.h"``)."""
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise UnknownName(f"no variable '{name}' in the trace (recorded: {', '.join(self.names[:20])}"
                              f"{', ...' if len(self.names) > 20 else ''})") from None

    def modes(self, component: str) -> np.ndarray:
        """The mode of ``component`` at each sample, as names."""
        c = self._component(component)
        return np.array(self.mode_names[c], dtype=object)[self.mode_index[:, c]]

    def _component(self, component: str) -> int:
        try:
            return self.components.index(component)
        except ValueError:
            raise UnknownName(f"no component '{component}' (components: {', '.join(self.components[:20])}"
                              f"{', ...' if len(self.components) > 20 else ''})") from None

    def event_times(self, component: str | None = None, edge: str | None = None) -> np.ndarray:
        """Times of the events, optionally of one component and/or one edge label (a
        component the network does not have is an error; an edge that never fired has
        no times)."""
        if component is not None:
            self._component(component)
        return np.array([e.t for e in self.events
                         if (component is None or e.component == component) and (edge is None or e.edge == edge)])

    def summary(self) -> dict:
        return {
            "status": self.status,
            "reason": self.reason,
            "t_end": self.t_final,
            "horizon": self.horizon,
            "transitions": self.transitions,
            "events": len(self.events),
            "seed": self.seed,
            "params": self.params,
            "wall_time": round(self.wall_time, 6),
            "model": self.model,
            "stats": self.stats,
            **({} if self.replay is None else {"replay": self.replay}),
        }

    def to_json(self, directory: str | Path) -> Path:
        """Write ``summary.json`` into ``directory``; return its path."""
        out = output_directory(directory, "directory")
        path = out / "summary.json"
        path.write_text(jsontext.dumps(self.summary()) + "\n", encoding="utf-8")
        return path

    def to_csv(self, directory: str | Path) -> tuple[Path, Path]:
        """Write ``trace.csv`` and ``events.csv`` into ``directory``; return their paths."""
        out = output_directory(directory, "directory")
        events = out / "events.csv"
        with events.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["t", "j", "component", "edge", "source", "target", "sync", "binding"])
            for e in self.events:
                w.writerow([repr(e.t), e.j, e.component, e.edge, e.source, e.target, e.sync or "", e.binding])
        trace = out / "trace.csv"
        with trace.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["t", "j", *(f"{c}.mode" for c in self.components), *self.names])
            modes = [np.array(m, dtype=object)[self.mode_index[:, c]] for c, m in enumerate(self.mode_names)]
            for r in range(len(self.t)):
                w.writerow([repr(float(self.t[r])), int(self.j[r]), *(m[r] for m in modes),
                            *(repr(float(x)) for x in self.data[r])])
        return trace, events

    def save(self, directory: str | Path) -> list[Path]:
        """``to_csv`` and ``to_json``: the three files of ``hyauto simulate --out``."""
        return [*self.to_csv(directory), self.to_json(directory)]
