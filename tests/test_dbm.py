"""DBM operations against brute force: random small constraint systems over 2-4 clocks,
every operation compared with the set of grid points it keeps.

The grid: clock values k / (n + 1) for k = 0..(n*C + 2)(n + 1).  A nonempty zone whose
constants are integers of size at most C holds a point of that grid (each region does: its
fractional parts can be chosen among the multiples of 1/(n+1)), so emptiness, inclusion
and equality of zones are decided exactly by the grid points they hold.  Delays and
resets are checked on the grid refined twice (an open interval of delays between two
grid points holds a point of the finer one), over 2-3 clocks (4 make the refined search
too slow for the default suite).  Everything is exact integer arithmetic at
scale 2(n + 1).
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings, strategies as st

from hyauto.verify import dbm


def _c_max(n: int) -> int:
    return 2 if n < 4 else 1


@st.composite
def systems(draw, n=None):
    n = draw(st.integers(2, 4)) if n is None else n
    c = _c_max(n)
    atoms = draw(st.lists(st.tuples(st.integers(0, n), st.integers(0, n), st.integers(-c, c), st.booleans())
                          .filter(lambda a: a[0] != a[1]), min_size=0, max_size=6))
    return n, atoms


class Grid:
    """The points of the grid, and zone membership at scale ``s = 2(n + 1)``."""

    def __init__(self, n: int):
        self.n = n
        self.s = 2 * (n + 1)
        top = (n * _c_max(n) + 2) * self.s
        axis = np.arange(0, top + 1, 2)  # the grid: even numbers at scale s
        self.points = np.array(list(itertools.product(axis, repeat=n)), dtype=np.int64).reshape(-1, n)
        self.delays = np.arange(0, top + (_c_max(n) + 1) * self.s + 1)  # the refined grid, past the top

    def holds(self, pts: np.ndarray, atoms) -> np.ndarray:
        xs = np.concatenate([np.zeros((len(pts), 1), dtype=np.int64), pts], axis=1)
        ok = np.ones(len(pts), dtype=bool)
        for i, j, c, strict in atoms:
            diff, k = xs[:, i] - xs[:, j], c * self.s
            ok &= diff < k if strict else diff <= k
        return ok

    def members(self, d, pts=None) -> np.ndarray:
        pts = self.points if pts is None else pts
        if d is None:
            return np.zeros(len(pts), dtype=bool)
        return self.holds(pts, zone_atoms(d, self.n))


def zone_atoms(d, n):
    size = n + 1
    out = []
    for i in range(size):
        for j in range(size):
            raw = d[i * size + j]
            if i != j and raw < dbm.INF:
                out.append((i, j, dbm.value(raw), dbm.is_strict(raw)))
    return out


def build(n, atoms):
    return dbm.constrain_all(dbm.universe(n), n, [(i, j, dbm.bound(c, s)) for i, j, c, s in atoms])


class _Lazy(dict):
    def __missing__(self, n):
        self[n] = Grid(n)
        return self[n]


GRIDS = _Lazy()


@settings(max_examples=30, deadline=None)
@given(systems())
def test_canonical_form_and_emptiness_agree_with_the_points(system):
    n, atoms = system
    grid = GRIDS[n]
    d = build(n, atoms)
    expected = grid.holds(grid.points, atoms)
    assert (d is None) == (not expected.any())
    assert np.array_equal(grid.members(d), expected)
    if d is not None:
        assert dbm.close(d, n) == d  # canonical: closing again changes nothing
        raw = dbm.universe(n)
        for i, j, c, s in atoms:
            raw[i * (n + 1) + j] = min(raw[i * (n + 1) + j], dbm.bound(c, s))
        assert dbm.close(raw, n) == d  # Floyd–Warshall and incremental closure agree
        point = dbm.pick(dbm.scale(d, 1), n)
        assert point is None or dbm.contains(d, n, point)


@settings(max_examples=30, deadline=None)
@given(systems(), systems())
def test_intersection_inclusion_and_subtraction_agree_with_the_points(a_sys, b_sys):
    n, a_atoms = a_sys
    _, b_atoms = b_sys
    b_atoms = [(min(i, n), min(j, n), c, s) for i, j, c, s in b_atoms if min(i, n) != min(j, n)]
    grid = GRIDS[n]
    a, b = build(n, a_atoms), build(n, b_atoms)
    pa, pb = grid.members(a), grid.members(b)
    both = dbm.intersect(a, b, n)
    assert np.array_equal(grid.members(both), pa & pb)
    assert (both is None) == (not (pa & pb).any())
    assert dbm.includes(a, b) == bool(np.all(pa | ~pb))
    assert dbm.includes(b, a) == bool(np.all(pb | ~pa))
    pieces = dbm.subtract(a, b, n)
    union = np.zeros(len(grid.points), dtype=bool)
    for p in pieces:
        union |= grid.members(p)
    assert np.array_equal(union, pa & ~pb)


def _fine_members(grid: Grid, d, pts: np.ndarray) -> np.ndarray:
    return grid.holds(pts, zone_atoms(d, grid.n)) if d is not None else np.zeros(len(pts), dtype=bool)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 3).flatmap(lambda n: systems(n)))
def test_up_and_down_agree_with_the_points(system):
    n, atoms = system
    grid = GRIDS[n]
    d = build(n, atoms)
    if d is None:
        return
    pts = grid.points
    later = np.zeros(len(pts), dtype=bool)
    earlier = np.zeros(len(pts), dtype=bool)
    for t in grid.delays:  # delays on the refined grid
        later |= grid.holds(pts - t, atoms) & np.all(pts - t >= 0, axis=1)
        earlier |= grid.holds(pts + t, atoms)
    assert np.array_equal(grid.members(dbm.up(d, n)), later)
    assert np.array_equal(grid.members(dbm.down(d, n)), earlier)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 3).flatmap(lambda n: systems(n)), st.data())
def test_reset_and_free_agree_with_the_points(system, data):
    n, atoms = system
    grid = GRIDS[n]
    d = build(n, atoms)
    if d is None:
        return
    i = data.draw(st.integers(1, n))
    c = data.draw(st.integers(0, 2))
    pts = grid.points
    # p is in reset(d) iff p_i = c and some q in d agrees with p off clock i
    some = np.zeros(len(pts), dtype=bool)
    for q in grid.delays:
        moved = pts.copy()
        moved[:, i - 1] = q
        some |= grid.holds(moved, atoms)
    expected = some & (pts[:, i - 1] == c * grid.s)
    assert np.array_equal(grid.members(dbm.reset(d, n, i, c)), expected)
    assert np.array_equal(grid.members(dbm.free(d, n, i)), some)


@settings(max_examples=40, deadline=None)
@given(systems())
def test_a_picked_point_lies_in_the_zone_at_a_fine_enough_scale(system):
    n, atoms = system
    d = build(n, atoms)
    if d is None:
        return
    for factor in (1, 2, 4, 8, 16):
        point = dbm.pick(dbm.scale(d, factor), n, factor)
        if point is not None:
            assert dbm.contains(dbm.scale(d, factor), n, point)
            return
    raise AssertionError("no integer point at scale 16 in a nonempty zone of at most 4 clocks")


def test_extrapolation_by_maximal_constants_keeps_regions():
    # x in (5, 6) with max constant 3: becomes x > 3, and only that
    n = 1
    d = build(n, [(1, 0, 6, True), (0, 1, -5, True)])
    e = dbm.extra_m(d, n, [0, 3])
    assert zone_atoms(e, n) == [(0, 1, -3, True)]
    assert dbm.includes(e, d)


def test_lu_extrapolation_drops_what_no_guard_reads():
    # x == 2 and y - x == 1; guards read x >= 1 and x <= 5 (L(x) = 1, U(x) = 5), never y.
    # x's lower bound 2 is past L(x): its upper bound no longer matters, its lower bound
    # still does (below U(x)); y matters not at all
    n = 2
    d = build(n, [(1, 0, 2, False), (0, 1, -2, False), (2, 1, 1, False), (1, 2, -1, False)])
    e = dbm.extra_lu_plus(d, n, [0, 1, dbm.NO_BOUND], [0, 5, dbm.NO_BOUND])
    assert dbm.includes(e, d)
    assert zone_atoms(e, n) == [(0, 1, -2, False), (0, 2, 0, False)]  # x >= 2, y >= 0
    # with no upper bound on x, a larger x simulates a smaller one: nothing is left
    e = dbm.extra_lu_plus(d, n, [0, 1, dbm.NO_BOUND], [0, dbm.NO_BOUND, dbm.NO_BOUND])
    assert e == dbm.universe(n)


@settings(max_examples=40, deadline=None)
@given(systems(3), st.lists(st.tuples(st.sampled_from([(1, 2), (2, 1), (1, 3), (3, 2)]), st.integers(-2, 2),
                                      st.booleans()), min_size=1, max_size=3))
def test_the_split_normalisation_decides_every_difference_constraint(system, diagonals):
    # Extra_M alone can make a difference constraint satisfiable that no reachable
    # valuation satisfies (Bouyer 2004); each part of the split normalisation decides
    # every compared difference constraint, the same way as the part of the zone it came from
    n, atoms = system
    d = build(n, atoms)
    if d is None:
        return
    gs = [(i, j, dbm.bound(c, s)) for (i, j), c, s in diagonals]
    m = [0, 2, 2, 2]
    parts = dbm.split_diagonals(d, n, m, gs)
    grid = GRIDS[n]
    covered = np.zeros(len(grid.points), dtype=bool)
    for p in parts:
        covered |= grid.members(p)
        origin = d
        for g in gs:
            holds = dbm.constrain(p, n, *g)
            fails = dbm.constrain(p, n, g[1], g[0], dbm.negate(g[2]))
            assert holds is None or fails is None  # decided
            side = g if fails is None else (g[1], g[0], dbm.negate(g[2]))
            origin = dbm.constrain(origin, n, *side)
        assert origin is not None  # the zone has valuations on the same sides
        assert dbm.includes(p, origin)
    assert np.all(covered | ~grid.members(d))  # nothing of the zone is lost
