"""JSON for other programs: strict RFC 8259 text.

Python's ``json`` writes the non-finite floats as ``Infinity``, ``-Infinity`` and ``NaN``,
which JavaScript's ``JSON.parse`` and most other parsers refuse; here they are the strings
``"inf"``, ``"-inf"`` and ``"nan"`` (a clock's interval ``[0.0, "inf"]``, a param set to
``inf``).  What hyauto writes for itself to read back (``runs.jsonl``, witness files) keeps
Python's form, since that reads back to the same floats.
"""

from __future__ import annotations

import json
import math


def plain(data):
    """``data`` with every non-finite float replaced by its name (``"inf"``, ``"-inf"``, ``"nan"``)."""
    if isinstance(data, float) and not math.isfinite(data):
        return "nan" if math.isnan(data) else ("inf" if data > 0 else "-inf")
    if isinstance(data, dict):
        return {k: plain(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [plain(v) for v in data]
    return data


def dumps(data, indent: int | None = 2) -> str:
    """``data`` as strict JSON text (see the module's docstring)."""
    return json.dumps(plain(data), indent=indent, allow_nan=False)
