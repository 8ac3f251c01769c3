"""``hyauto render``: draw mode diagrams with Graphviz."""

from __future__ import annotations

from hyauto.cli.common import EXIT_OK, add_param_option, param_pairs


def register(sub) -> None:
    p = sub.add_parser("render", help="draw mode diagrams (.svg .png .pdf .dot)",
                       description="Draw the mode diagrams of a model's automaton templates, one cluster "
                                   "each, or of the one named. The format follows the extension of -o; "
                                   ".dot needs no Graphviz installation, the others need its 'dot' program.")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--automaton", metavar="NAME", help="draw only this automaton template")
    p.add_argument("--detail", action="store_true",
                   help="print guards and resets in full, plus select ranges, priorities, flows and invariants")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output file: .svg, .png, .pdf or .dot")
    add_param_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from hyauto import load
    from hyauto.render import model_dot, write_dot

    model = load(args.file, params=param_pairs(args.param))
    source = model_dot(model, args.automaton, args.detail)
    print(write_dot(source, args.output))
    return EXIT_OK
