"""Interval arithmetic and three-valued truth, for running the network's compiled closures
over sets of values.

The network compiles every guard, reset and flow into closures that use Python's
operators.  Put an :class:`Interval` where a number is expected and the same closures
compute interval bounds: ``+ - * /``, integer powers, ``abs``, ``floor`` and ``ceil`` are
exact interval operations; a comparison answers ``True``, ``False`` or :data:`MAYBE`.
Where an operation needs one number or one truth value (``if``, ``not``, ``sqrt``, an
index, a comparison that the bounds do not decide), :class:`Undecided` is raised and the
caller treats the whole expression as unknown.  That is always sound: unknown means
"any value", "may be true".
"""

from __future__ import annotations

import math

from hyauto.network import AbstractValue


class Undecided(Exception):
    """An expression over intervals needed a single value that the bounds do not fix."""


class Drawn(Exception):
    """A real random draw (``uniform``, ``normal``): its range, as an interval."""

    def __init__(self, value: "Interval"):
        super().__init__(str(value))
        self.value = value


class _Maybe:
    """The third truth value: true for some values of the intervals, false for others."""

    __slots__ = ()
    __array_ufunc__ = None

    def __bool__(self):
        raise Undecided("maybe")

    def __repr__(self) -> str:
        return "MAYBE"


MAYBE = _Maybe()


def _fix(lo: float, hi: float) -> tuple[float, float]:
    return (-math.inf if lo != lo else lo), (math.inf if hi != hi else hi)


def _mul(a: float, b: float) -> float:
    return 0.0 if a == 0 or b == 0 else a * b


def _bounds(x) -> tuple[float, float] | None:
    if isinstance(x, Interval):
        return x.lo, x.hi
    if isinstance(x, (int, float)):
        return float(x), float(x)
    try:
        f = float(x)  # numpy scalars
    except (TypeError, ValueError):
        return None
    return f, f


def interval(lo: float, hi: float):
    """``[lo, hi]`` as an :class:`Interval`, or as a float when it is one point."""
    lo, hi = _fix(float(lo), float(hi))
    if lo > hi:
        raise ValueError(f"empty interval [{lo}, {hi}]")
    return lo if lo == hi else Interval(lo, hi)


def bounds(x) -> tuple[float, float]:
    """The bounds of a value held in an abstract valuation (a float is its own bounds)."""
    return (x.lo, x.hi) if isinstance(x, Interval) else (x, x)


def hull(a, b):
    """The smallest interval containing both values."""
    (alo, ahi), (blo, bhi) = bounds(a), bounds(b)
    return interval(min(alo, blo), max(ahi, bhi))


class Interval(AbstractValue):
    """A closed interval ``[lo, hi]`` of reals, ``lo < hi`` (points are plain floats)."""

    __slots__ = ("lo", "hi")
    __array_ufunc__ = None  # numpy scalars defer to the reflected operators below
    __hash__ = None

    def __init__(self, lo: float, hi: float):
        self.lo = lo
        self.hi = hi

    def __repr__(self) -> str:
        return f"[{_num(self.lo)}, {_num(self.hi)}]"

    def __contains__(self, x: float) -> bool:
        return self.lo <= x <= self.hi

    # ---- arithmetic
    def __add__(self, other):
        b = _bounds(other)
        return NotImplemented if b is None else interval(*_fix(self.lo + b[0], self.hi + b[1]))

    __radd__ = __add__

    def __sub__(self, other):
        b = _bounds(other)
        return NotImplemented if b is None else interval(*_fix(self.lo - b[1], self.hi - b[0]))

    def __rsub__(self, other):
        b = _bounds(other)
        return NotImplemented if b is None else interval(*_fix(b[0] - self.hi, b[1] - self.lo))

    def __mul__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        products = [_mul(x, y) for x in (self.lo, self.hi) for y in b]
        return interval(min(products), max(products))

    __rmul__ = __mul__

    def __truediv__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        if b[0] <= 0 <= b[1]:
            raise Undecided("division by an interval containing 0")
        return self * Interval(1 / b[1], 1 / b[0]) if b[0] != b[1] else self * (1 / b[0])

    def __rtruediv__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        if self.lo <= 0 <= self.hi:
            raise Undecided("division by an interval containing 0")
        return interval(*b) * Interval(1 / self.hi, 1 / self.lo)

    def __pow__(self, other):
        if isinstance(other, Interval) or other != int(other) or other < 0:
            raise Undecided("power of an interval with a non-integer exponent")
        n = int(other)
        a, b = self.lo ** n, self.hi ** n
        if n % 2 == 1 or self.lo >= 0:
            return interval(min(a, b), max(a, b))
        if self.hi <= 0:
            return interval(b, a)
        return interval(0.0, max(a, b))

    def __rpow__(self, other):
        raise Undecided("interval exponent")

    def __mod__(self, other):
        raise Undecided("remainder of an interval")

    __rmod__ = __mod__

    def __neg__(self):
        return Interval(-self.hi, -self.lo)

    def __pos__(self):
        return self

    def __abs__(self):
        if self.lo >= 0:
            return self
        if self.hi <= 0:
            return -self
        return interval(0.0, max(-self.lo, self.hi))

    def __floor__(self):
        return interval(math.floor(self.lo), math.floor(self.hi)) if math.isfinite(self.lo) and math.isfinite(self.hi) else self

    def __ceil__(self):
        return interval(math.ceil(self.lo), math.ceil(self.hi)) if math.isfinite(self.lo) and math.isfinite(self.hi) else self

    # ---- comparisons: True, False or MAYBE
    def __lt__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        return True if self.hi < b[0] else (False if self.lo >= b[1] else MAYBE)

    def __le__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        return True if self.hi <= b[0] else (False if self.lo > b[1] else MAYBE)

    def __gt__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        return True if self.lo > b[1] else (False if self.hi <= b[0] else MAYBE)

    def __ge__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        return True if self.lo >= b[1] else (False if self.hi < b[0] else MAYBE)

    def __eq__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        return False if self.hi < b[0] or self.lo > b[1] else MAYBE

    def __ne__(self, other):
        b = _bounds(other)
        if b is None:
            return NotImplemented
        return True if self.hi < b[0] or self.lo > b[1] else MAYBE

    # ---- where one number or one truth value is needed
    def __bool__(self):
        if self.lo > 0 or self.hi < 0:
            return True
        raise Undecided("truth of an interval containing 0")

    def __float__(self):
        raise Undecided("an interval used where one number is needed")

    __int__ = __float__
    __index__ = __float__


def _num(x: float) -> str:
    return str(int(x)) if math.isfinite(x) and x == int(x) else f"{x:g}"


def truth(getter, env):
    """Evaluate a compiled predicate over an abstract valuation: True, False or MAYBE."""
    try:
        r = getter(env)
        if r is MAYBE:
            return MAYBE
        return bool(r)
    except Undecided:
        return MAYBE


def show(x) -> str:
    """A value of an abstract valuation as text: ``3``, ``2.5`` or ``[0, 5]``."""
    return repr(x) if isinstance(x, Interval) else _num(x)
