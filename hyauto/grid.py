"""Grids of param values: ``--param tau=0:30:2`` or ``--param tau=1,2,5`` (verdict sweeps, simulation sweeps).

A value ``lo:hi:step`` is the grid lo, lo+step, ... up to hi (hi included when it lands
on the grid); ``a,b,c`` is a list; anything else is one value.  Several swept params
give every combination, in the order the params were given.
"""

from __future__ import annotations

import itertools
import math

from hyauto.errors import HyautoError
from hyauto.lang.params import parse_value

MAX_POINTS = 10_000


def _number(text: str, name: str) -> int | float:
    value = parse_value(text, name)
    if isinstance(value, bool):
        raise HyautoError(f"--param {name}: a range needs numbers, not '{text}'")
    return value


def values(name: str, text: str) -> list:
    """The values one ``--param NAME=TEXT`` stands for."""
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise HyautoError(f"--param {name}={text}: a range is written lo:hi:step")
        lo, hi, step = (_number(p, name) for p in parts)
        if step == 0 or (hi - lo) * step < 0:
            raise HyautoError(f"--param {name}={text}: the step must be non-zero and go from lo towards hi")
        count = math.floor((hi - lo) / step + 1e-9) + 1
        if count > MAX_POINTS:
            raise HyautoError(f"--param {name}={text}: {count} values, more than {MAX_POINTS}")
        if all(isinstance(x, int) for x in (lo, hi, step)):
            return [lo + k * step for k in range(count)]
        return [round(lo + k * step, 10) for k in range(count)]
    if "," in text:
        return [parse_value(p, name) for p in text.split(",")]
    return [parse_value(text, name)]


def points(pairs: dict[str, str]) -> list[dict]:
    """Every combination of the params' values (one dict when nothing is swept)."""
    names = list(pairs)
    grids = [values(n, pairs[n]) for n in names]
    total = math.prod(len(g) for g in grids)
    if total > MAX_POINTS:
        raise HyautoError(f"the sweep has {total} combinations of params, more than {MAX_POINTS}")
    return [dict(zip(names, combo)) for combo in itertools.product(*grids)]
