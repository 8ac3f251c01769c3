"""A SpaceEx .cfg file: ``key = value`` lines; only ``system``, ``initially`` and
``forbidden`` describe the model, the other keys are analysis options (kept as read)."""

from __future__ import annotations

from dataclasses import dataclass

from hyauto.errors import HyautoError, Span


@dataclass(frozen=True)
class Setting:
    value: str
    span: Span  # where the value starts


def read_cfg(text: str, filename: str) -> dict[str, Setting]:
    """The settings of a cfg file; a line that is not ``key = value`` is an error."""
    out: dict[str, Setting] = {}
    for number, raw in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        key, eq, value = raw.partition("=")
        if not eq or not key.strip():
            raise HyautoError(f"expected 'key = value', found {line!r}",
                              Span(filename, number, 1, number, len(raw) + 1))
        column = len(key) + 2 + (len(value) - len(value.lstrip()))
        value = value.strip()
        if len(value) >= 2 and value[0] == value[-1] == '"':
            value, column = value[1:-1], column + 1
        if key.strip() in out:
            raise HyautoError(f"'{key.strip()}' is set twice", Span(filename, number, 1, number, len(key) + 1))
        out[key.strip()] = Setting(value, Span(filename, number, column, number, column + 1))
    return out
