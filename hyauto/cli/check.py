"""``hyauto check``: parse and check models, list errors and warnings."""

from __future__ import annotations

import sys

from hyauto import jsontext
from hyauto.cli.common import EXIT_ERROR, EXIT_OK, add_param_option, param_pairs, print_finding
from hyauto.errors import HyautoError


def register(sub) -> None:
    p = sub.add_parser("check", help="parse and check models; list errors and warnings",
                       description="Parse and check .ha files. Exit 0 when there are no errors (warnings allowed), 2 otherwise.")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", action="store_true", help="print findings as a JSON list of {file, line, column, severity, message}")
    add_param_option(p)
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing when all files are fine")
    p.set_defaults(func=run)


def run(args) -> int:
    from hyauto.lang.load import analyse, read_source
    from hyauto.lang.params import override_params

    params = param_pairs(args.param)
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
        print(jsontext.dumps([f.to_dict() for f in findings_all]))
    else:
        for f in findings_all:
            print_finding(f, sys.stderr)
        if not errors and not args.quiet:
            warnings = len(findings_all)
            tail = f" ({warnings} warning{'s' if warnings != 1 else ''})" if warnings else ""
            print(f"ok: {len(args.files)} file{'s' if len(args.files) != 1 else ''} checked{tail}")
    return EXIT_ERROR if errors else EXIT_OK
