"""Livelock detection: a state after a discrete step that repeats an earlier one with no
real choice in between, so that the run would repeat forever.

Random draws are real choices, and so is a tie broken by the run's generator unless the
tied moves commute (:func:`confluent`, decided by the move semantics of
``hyauto.compose``).  The states are compared as :meth:`Repeats.state` makes them: the
modes, and the values that still matter (dead variables left out, reals rounded to
``DIGEST_BITS`` significant bits).  See docs/semantics.md ("Run status").
"""

from __future__ import annotations

import hashlib
from typing import NamedTuple

import numpy as np

from hyauto import compose
from hyauto.errors import HyautoError
from hyauto.model.liveness import live_variables
from hyauto.network import Network, State

# More tied moves than this count as a real choice, without checking whether they commute
# (the check fires k^2 moves, and only runs when a state repeats: see Repeats.after_step).
CONFLUENT_LIMIT = 32
DEAD_CACHE = 4096  # tuples of modes whose dead positions are remembered
DIGEST_BITS = 34  # significant bits of the real values compared by the livelock check (ints and bools: all)
SEEN_BYTES = 1 << 25  # the memory the livelock check's states may take as they are (32 MiB; beyond: digests)


class Repeat(NamedTuple):
    """A state seen again: the step and time it was first seen after, and the labels of
    the steps since then (the cycle)."""

    first: int
    t_first: float
    cycle: list[str]


class Repeats:
    """The states seen since the last real choice, and the ties not yet known to commute."""

    def __init__(self, net: Network):
        self.net = net
        self.seen: dict[bytes, tuple[int, float]] = {}  # see _key
        self.digests = False  # whether the keys of seen are digests
        self.pending: tuple | None = None  # a state not yet added to seen (see after_step)
        self.ties: list[tuple[int, State, list]] = []  # ties since the last clearing, not yet known to commute
        self.dead = net.derived("dead positions", lambda: _dead_positions(net))
        self.masks = net.derived("livelock masks", lambda: _livelock_masks(net))  # per entry, the bits compared
        # per tuple of modes: the bits its state keeps of each entry (0: dead), and the modes as bytes (see state)
        self.dead_by_modes: dict[tuple[int, ...], tuple[np.ndarray, bytes]] = {}
        self.stretch: list[str] = []  # the labels of the steps since stretch_start
        self.stretch_start = 0

    def start(self, v: np.ndarray, modes: tuple[int, ...]) -> None:
        """The initial state (the state "after step 0", at time 0)."""
        state = self.state(v, modes)
        self._remember(state, self._key(state), 0, 0.0)

    def after_step(self, fired: compose.Fired, tie, label: str, v: np.ndarray, modes: tuple[int, ...],
                   j: int, t: float) -> Repeat | None:
        """Take the state (``v``, ``modes``) after step ``j`` at time ``t`` (``fired``; ``tie``:
        (state, tied moves) when the generator broke a tie; ``label``: the step's name) and
        say whether it repeats a state seen since the last real choice.

        A tie is only decided (``confluent``) when a repetition is found: that costs
        several firings, with the same outcome as deciding it at every tie.  The state after
        a real choice has nothing to be compared with: it is made into bytes only when a
        step without one follows (about half the steps of a transport run draw a new
        heading, and the state before them is forgotten unmade).
        """
        if fired.random_draws or (tie is not None and len(tie[1]) > CONFLUENT_LIMIT):
            self._forget(j, j)
            self.stretch.append(label)
            self.pending = (v, modes, j, t)
            return None
        if tie is not None:
            self.ties.append((j, *tie))
        self.stretch.append(label)
        if self.pending is not None:
            pv, pmodes, pj, pt = self.pending
            self.pending = None
            state = self.state(pv, pmodes)
            self._remember(state, self._key(state), pj, pt)
        state = self.state(v, modes)
        key = self._key(state)
        if key in self.seen and self.ties:
            self._forget_before_ties(j)
            key = self._key(state)  # (forgetting them all may bring back exact keys)
        if key in self.seen:
            first, t_first = self.seen[key]
            return Repeat(first, t_first, self.stretch[max(first - self.stretch_start, 0):])
        self._remember(state, key, j, t)
        return None

    def state(self, v: np.ndarray, modes: tuple[int, ...]) -> bytes:
        """The state (``v``, ``modes``) as bytes: the modes, and the values that still matter.

        Variables that are dead in their component's mode (``hyauto.model.liveness``: no
        path reads them before writing them, like the clock of a robot that waits) are
        left out.  Int and bool entries are compared exactly (their whole float64 pattern);
        real ones (continuous variables, clocks, discrete reals) to ``DIGEST_BITS``
        significant bits (about 10 digits): clocks that the same period resets again and
        again drift in the last bits of a float, so an exact comparison would never see the
        repetition.  (The mask per entry, ``_livelock_masks``, is made once per network.)
        """
        hit = self.dead_by_modes.get(modes)
        if hit is None:
            if len(self.dead_by_modes) >= DEAD_CACHE:
                self.dead_by_modes.clear()
            keep = self.masks.copy()
            keep[np.concatenate([self.dead[c][m] for c, m in enumerate(modes)] or [np.zeros(0, dtype=np.int64)])] = 0
            hit = self.dead_by_modes[modes] = (keep, np.asarray(modes, dtype=np.int64).tobytes())
        keep, head = hit
        return head + _rounded(v, DIGEST_BITS, keep).tobytes()  # (dead entries: the pattern of 0.0)

    def _key(self, state: bytes) -> bytes:
        """A state's key among those seen: the state itself while the states seen since the
        last real choice take less than ``SEEN_BYTES`` (most runs: random draws come often),
        compared exactly; beyond, its blake2b digest (128 bits), which costs more to make
        than the dictionary's own hash of the bytes (see _remember)."""
        return _digest(state) if self.digests else state

    def _remember(self, state: bytes, key: bytes, j: int, t: float) -> None:
        """Add the state after step ``j``, at time ``t`` (``key``: its key), to those seen;
        past ``SEEN_BYTES`` of them, every key becomes a digest."""
        self.seen[key] = (j, t)
        if not self.digests and len(self.seen) * len(state) > SEEN_BYTES:
            self.seen = {_digest(k): s for k, s in self.seen.items()}
            self.digests = True

    def _forget(self, j: int, now: int) -> None:
        """Forget the states seen before step ``j`` (a real choice was made there; ``now``:
        the current step)."""
        if j >= now:
            self.seen.clear()
            self.digests = False
        else:
            self.seen = {k: s for k, s in self.seen.items() if s[0] >= j}
        del self.stretch[:j - self.stretch_start]
        self.stretch_start = j
        self.ties = [tie for tie in self.ties if tie[0] > j]

    def _forget_before_ties(self, now: int) -> None:
        """Decide the pending ties: forget the states before the last one whose moves do not commute."""
        real = [j for j, state, ties in self.ties if not confluent(self.net, state, ties)]
        self.ties = []
        if real:
            self._forget(real[-1], now)


def confluent(net: Network, state: State, ties: list, limit: int = CONFLUENT_LIMIT) -> bool:
    """Whether the tied moves commute: after each one, every other is still enabled, and
    each pair, fired in either order, reaches one state.

    Then the generator's choice among them cannot change where the run goes (leaders
    that offer at the same instant, say), and the livelock check may look past it.
    "Still enabled" is the move semantics' own answer (``compose.enabled_moves`` in the
    state after the other move, and ``compose.admit``'s invariant rule on its firing): the
    same move, from its component's current mode, with its partner and its channel index.  Moves that draw random numbers, or more than
    ``limit`` of them, count as a real choice.  Each move is fired once from ``state``, then
    each pair both ways: k + k(k - 1) firings.
    """
    if len(ties) > limit:
        return False
    try:
        after = [compose.fire(net, state, m).state for m in ties]
        enabled = [set(compose.enabled_moves(net, s)) for s in after]
        for i, a in enumerate(ties):
            for k in range(i + 1, len(ties)):
                b = ties[k]
                if b not in enabled[i] or a not in enabled[k]:
                    return False
                ab, ba = compose.admit(net, after[i], b), compose.admit(net, after[k], a)
                if ab is None or ba is None:  # the invariant rule refuses one order
                    return False
                if ab.state.modes != ba.state.modes or not np.array_equal(ab.state.v, ba.state.v):
                    return False
    except HyautoError:
        return False
    return True


def _digest(state: bytes) -> bytes:
    """A state's 128-bit blake2b digest (a key of ``Repeats.seen`` past ``SEEN_BYTES``)."""
    return hashlib.blake2b(state, digest_size=16).digest()


def _rounded(w: np.ndarray, bits: int, keep: np.ndarray | None = None) -> np.ndarray:
    """The bit patterns of ``w`` with the mantissas rounded to ``bits`` bits (half up),
    element-wise: the values within about 2**-bits of each other, relatively, mostly share
    one pattern (zeros and infinities keep theirs).  ``keep``: per entry, the bits kept
    (the mask of ``bits``, or 0 to leave the entry out), instead of that mask for all."""
    half, mask = _ROUNDING[bits]
    u = w.view(np.uint64) + half
    u &= mask if keep is None else keep
    return u


# per number of bits kept: the half unit added and the mask of the kept bits (see _rounded)
_ROUNDING = {bits: (np.uint64(1 << (51 - bits)), np.uint64((1 << 64) - (1 << (52 - bits)))) for bits in range(1, 52)}


def _dead_positions(net: Network) -> list[list[np.ndarray]]:
    """Per component and mode, the valuation positions of its local variables that are dead there."""
    live_by_template: dict[str, dict[str, frozenset[str]]] = {}
    out = []
    for comp in net.components:
        a = comp.template
        if a.name not in live_by_template:
            live_by_template[a.name] = live_variables(net.model, a)
        live = live_by_template[a.name]
        out.append([
            np.array([i for name, slot in comp.slots.items() if name not in live[mode]
                      for i in range(slot.start, slot.stop)], dtype=np.int64)
            for mode in comp.modes
        ])
    return out


def _livelock_masks(net: Network) -> np.ndarray:
    """Per valuation entry, the bits of its (half-up shifted) pattern that the livelock
    check compares (see ``Repeats.state`` and ``_rounded``): all 64 for ints and bools, whose
    stored values are exact (adding the half unit to every pattern is one-to-one, so all
    bits kept is an exact comparison), the mask of ``DIGEST_BITS`` for reals."""
    exact = np.array([t in ("int", "bool") for t in net.types], dtype=bool)
    return np.where(exact, np.uint64((1 << 64) - 1), _ROUNDING[DIGEST_BITS][1]).astype(np.uint64)
