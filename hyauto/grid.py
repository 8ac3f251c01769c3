"""Grids of param values: ``--param tau=0:30:2`` or ``--param tau=1,2,5`` (verdict sweeps, simulation sweeps).

A value ``lo:hi:step`` is the grid lo, lo+step, ... up to hi (hi included when it lands
on the grid), computed in decimal so that ``0:1:0.1`` gives 0.3 (not 0.30000000000000004)
and ``1e-12:3e-12:1e-12`` gives 1e-12, 2e-12, 3e-12; ``a,b,c`` is a list (a value given
twice counts once); anything else is one value.  Several swept params
give every combination, in the order the params were given.
"""

from __future__ import annotations

import itertools
import math
from decimal import Decimal, localcontext

from hyauto.errors import HyautoError
from hyauto.lang.params import parse_value

MAX_POINTS = 10_000


def _number(text: str, name: str, whole: str) -> int | float:
    value = parse_value(text, name)
    if isinstance(value, bool):
        raise HyautoError(f"--param {name}: a range needs numbers, not '{text}'")
    if not math.isfinite(value):
        raise HyautoError(f"--param {name}={whole}: a range needs finite numbers, not '{text}' "
                          f"(a list a,b,c may hold inf)")
    return value


def _exact(x: int | float) -> Decimal:
    """The number as a decimal: a real as the shortest text that reads back as it (0.1, not
    0.1000000000000000055511151231257827)."""
    return Decimal(x) if isinstance(x, int) else Decimal(repr(x))


def values(name: str, text: str) -> list:
    """The values one ``--param NAME=TEXT`` stands for (a value given twice counts once)."""
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise HyautoError(f"--param {name}={text}: a range is written lo:hi:step")
        lo, hi, step = (_number(p, name, text) for p in parts)
        if step == 0 or (hi - lo) * step < 0:
            raise HyautoError(f"--param {name}={text}: the step must be non-zero and go from lo towards hi")
        if all(isinstance(x, int) for x in (lo, hi, step)):
            count = (hi - lo) // step + 1
            if count > MAX_POINTS:
                raise HyautoError(f"--param {name}={text}: {_many(count)} values, more than {MAX_POINTS}")
            return [lo + k * step for k in range(count)]
        with localcontext() as ctx:  # lo + k * step in decimal, each value then the nearest float
            ctx.prec = 60
            lo_d, hi_d, step_d = map(_exact, (lo, hi, step))
            count = int((hi_d - lo_d) / step_d) + 1
            if count > MAX_POINTS:
                raise HyautoError(f"--param {name}={text}: {_many(count)} values, more than {MAX_POINTS}")
            return [float(lo_d + k * step_d) for k in range(count)]
    if "," in text:
        return _distinct([parse_value(p, name) for p in text.split(",")])
    return [parse_value(text, name)]


def _many(count: int) -> str:
    return f"{count:,}" if count < 10 ** 12 else "over 10**12"


def _distinct(items: list) -> list:
    """``items`` without repeats: 21 and 21.0 are one number (a bool is not a number here)."""
    seen: set = set()
    out = []
    for x in items:
        key = (isinstance(x, bool), x)
        if key not in seen:
            seen.add(key)
            out.append(x)
    return out


def points(pairs: dict[str, str]) -> list[dict]:
    """Every combination of the params' values (one dict when nothing is swept)."""
    names = list(pairs)
    grids = [values(n, pairs[n]) for n in names]
    total = math.prod(len(g) for g in grids)
    if total > MAX_POINTS:
        raise HyautoError(f"the sweep has {total} combinations of params, more than {MAX_POINTS}")
    return [dict(zip(names, combo)) for combo in itertools.product(*grids)]
