"""Helpers shared by the command modules: exit codes, printing findings, --param."""

from __future__ import annotations

from hyauto.errors import HyautoError

EXIT_OK, EXIT_FOUND, EXIT_ERROR, EXIT_INCONCLUSIVE = 0, 1, 2, 3


def print_finding(f: HyautoError, stream) -> None:
    """Print an error or warning (every one of a ModelErrors) with its caret context."""
    for single in getattr(f, "errors", None) or [f]:
        where = f"{single.span}: " if single.span else ""
        print(f"{where}{single.severity}: {single.message}", file=stream)
        ctx = single.context()
        if ctx:
            print(ctx, file=stream)


def param_pairs(items: list[str] | None) -> dict[str, str]:
    """``--param NAME=VALUE`` options as a dict of strings."""
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise HyautoError(f"--param expects NAME=VALUE, got '{item}'")
        out[name.strip()] = value.strip()
    return out


def add_param_option(parser) -> None:
    parser.add_argument("--param", action="append", metavar="NAME=VALUE",
                        help="override a param of the model (repeatable)")
