"""The ``hyauto`` command: a thin shell over the public Python API.

Exit codes: 0 ok, 1 property violated / deadlock found / ``fmt --check`` would change,
2 usage or model error, 3 inconclusive.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hyauto.errors import HyautoError

EXIT_OK, EXIT_FOUND, EXIT_ERROR, EXIT_INCONCLUSIVE = 0, 1, 2, 3


def _print_finding(f: HyautoError, stream) -> None:
    for single in getattr(f, "errors", None) or [f]:
        _print_one(single, stream)


def _print_one(f: HyautoError, stream) -> None:
    where = f"{f.span}: " if f.span else ""
    print(f"{where}{f.severity}: {f.message}", file=stream)
    ctx = f.context()
    if ctx:
        print(ctx, file=stream)


def _param_pairs(items: list[str] | None) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise HyautoError(f"--param expects NAME=VALUE, got '{item}'")
        out[name.strip()] = value.strip()
    return out


def cmd_check(args) -> int:
    from hyauto.lang.load import analyse, read_source
    from hyauto.lang.params import override_params

    params = _param_pairs(args.param)
    findings_all: list[HyautoError] = []
    for path in args.files:
        try:
            text = read_source(path)
        except HyautoError as err:
            findings_all.append(err)
            continue
        model, findings = analyse(text, str(path))
        if params and model is not None and not any(f.severity == "error" for f in findings):
            try:
                override_params(model, params)
            except HyautoError as err:
                findings.append(err)
        findings_all.extend(findings)
    errors = [f for f in findings_all if f.severity == "error"]
    if args.json:
        print(json.dumps([f.to_dict() for f in findings_all], indent=2))
    else:
        for f in findings_all:
            _print_finding(f, sys.stderr)
        if not errors and not args.quiet:
            warnings = len(findings_all)
            tail = f" ({warnings} warning{'s' if warnings != 1 else ''})" if warnings else ""
            print(f"ok: {len(args.files)} file{'s' if len(args.files) != 1 else ''} checked{tail}")
    return EXIT_ERROR if errors else EXIT_OK


def cmd_fmt(args) -> int:
    from hyauto.lang.load import loads, read_source
    from hyauto.lang.printer import format_model

    changed = []
    for path in args.files:
        text = read_source(path)
        model = loads(text, filename=str(path))
        out = format_model(model)
        if args.check:
            if out != text:
                changed.append(path)
                print(f"{path}: would be reformatted", file=sys.stderr)
        elif args.write:
            if out != text:
                Path(path).write_text(out, encoding="utf-8")
                changed.append(path)
                print(f"{path}: reformatted", file=sys.stderr)
        else:
            sys.stdout.write(out)
    return EXIT_FOUND if (args.check and changed) else EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    from hyauto import __version__

    parser = argparse.ArgumentParser(
        prog="hyauto",
        description="Hybrid automata: check, format, render, compose, simulate and verify .ha models.",
        epilog="Exit codes: 0 ok, 1 property violated or deadlock found, 2 usage or model error, 3 inconclusive.",
    )
    parser.add_argument("--version", action="version", version=f"hyauto {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("check", help="parse and check models; list errors and warnings",
                       description="Parse and check .ha files. Exit 0 when there are no errors (warnings allowed), 2 otherwise.")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", action="store_true", help="print findings as a JSON list of {file, line, column, severity, message}")
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="override a param (repeatable)")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing when all files are fine")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("fmt", help="print models in canonical form",
                       description="Print the canonical form of .ha files (comments are kept).")
    p.add_argument("files", nargs="+", metavar="FILE")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="rewrite the files in place")
    mode.add_argument("--check", action="store_true", help="exit 1 when a file would change; change nothing")
    p.set_defaults(func=cmd_fmt)

    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except HyautoError as err:
        _print_finding(err, sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
