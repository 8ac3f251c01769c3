"""The printer: canonical text, comments put back where they were, and ``hyauto fmt``."""

from __future__ import annotations

import textwrap

import pytest

import hyauto
from hyauto.cli import main
from hyauto.errors import HyautoError
from hyauto.lang import printer
from hyauto.lang.printer import format_model, format_source
from hyauto.model import expr as E
from hyauto.model import ir


def _text(s: str) -> str:
    return textwrap.dedent(s).lstrip("\n")


def test_model_built_in_python_prints_canonically():
    m = ir.Model(
        consts=(ir.Const("N", E.Num(2)),),
        params=(ir.Param("e", E.Num(0.8)),),
        shared=(ir.Variable("k", "discrete", "int", size=E.Name("N"), domain=ir.Domain(E.Num(0), E.Num(5)),
                            init=E.Num(1), shared=True),),
        channels=(ir.Channel("go", broadcast=True),),
        automata=(ir.Automaton(
            "A", (ir.TemplateParam("id", lo=E.Num(0), hi=E.Binary("-", E.Name("N"), E.Num(1))),),
            (ir.Variable("x", "continuous", "real", domain=ir.Domain(E.Num(0), E.Name("inf"), hi_closed=False)),),
            (ir.Mode("M", (ir.Flow(E.Name("x"), E.Unary("-", E.Name("e"))),), initial=True), ir.Mode("F", final=True)),
            (ir.Edge("M", "F", name="stop", guard=E.Binary("<=", E.Name("x"), E.Num(0)), sync=ir.Sync("go", "!"),
                     resets=(ir.Assign(E.Index(E.Name("k"), E.Name("id")), E.Num(0)),), kind="exchange"),),
        ),),
        system=ir.System((ir.Instance("a", "A", count=E.Name("N")),), goal=E.Member(E.Index(E.Name("a"), E.Num(0)), "F")),
    )
    assert format_model(m) == _text("""
        const N = 2

        param e = 0.8

        shared int k[N] in 0..5 = 1

        broadcast channel go

        automaton A(id in 0..N - 1) {
            continuous x in [0, inf)

            initial mode M {
                flow x' = -e
            }

            final mode F {}

            edge stop: M -> F
                when x <= 0
                on go!
                do k[id] := 0
                kind exchange
        }

        system {
            a: A[N]
            goal: a[0].F
        }
    """)


# (source, what fmt prints): each case is one rule of comment placement.
CASES = {
    "an own-line comment moves with the declaration after it": (
        """
        automaton A { initial mode M {} }
        // the size
        const N = 3
        system { a: A() }
        """,
        """
        // the size
        const N = 3

        automaton A {
            initial mode M {}
        }

        system {
            a: A()
        }
        """,
    ),
    "a trailing comment stays on the line of the item before it": (
        """
        const N = 3, M = 2 // sizes
        param tau = 1 /* s */ // threshold
        """,
        """
        const N = 3
        const M = 2 // sizes

        param tau = 1 /* s */ // threshold
        """,
    ),
    "comments inside an automaton stay with their variable, mode, flow and edge clause": (
        """
        automaton A { // the template
          // position
          continuous x = 0 // metres
          initial mode M { // moving
            // unit speed
            flow x' = 1 invariant x <= 5 // arena
          }
          /* leave */ edge e: M -> M
            when x >= 5 // wall
            // back to the start
            do x := 0 kind exchange // drawn dotted
        }
        """,
        """
        automaton A { // the template
            // position
            continuous x = 0 // metres

            initial mode M { // moving
                // unit speed
                flow x' = 1
                invariant x <= 5 // arena
            }

            /* leave */
            edge e: M -> M
                when x >= 5 // wall
                // back to the start
                do x := 0
                kind exchange // drawn dotted
        }
        """,
    ),
    "comments after the last item of a block stay before its closing brace": (
        """
        automaton A {
          initial mode M { flow x' = 1
            // more flows later
          }
          continuous x
          // more edges later
        } // end of A
        system { a: A()
        // more instances later
        }
        """,
        """
        automaton A {
            continuous x

            initial mode M {
                flow x' = 1
                // more flows later
            }
            // more edges later
        } // end of A

        system {
            a: A()
            // more instances later
        }
        """,
    ),
    "an empty mode with a comment inside opens up": (
        """
        automaton A { initial mode M {
            /* to do */ }
          mode N { /* later */ } // empty
        }
        """,
        """
        automaton A {
            initial mode M {
                /* to do */
            }

            mode N {} /* later */ // empty
        }
        """,
    ),
    "header comments stay at the top, end comments at the end": (
        """
        // models/x.ha: a header

        // about A
        automaton A { initial mode M {} }
        const N = 1
        // the end

        /* really */
        """,
        """
        // models/x.ha: a header

        const N = 1

        // about A
        automaton A {
            initial mode M {}
        }
        // the end

        /* really */
        """,
    ),
    "block comments over several lines are kept verbatim": (
        """
        /* one
             two
          three */
        const N = 1 /* four
        five */
        """,
        """
        /* one
             two
          three */
        const N = 1 /* four
        five */
        """,
    ),
    "a blank line before a comment is kept, except after an opening brace": (
        """
        const A = 1

        // B
        const B = 2
        system {

          // the instance
          a: T()
        }
        automaton T { initial mode M {} }
        """,
        """
        const A = 1

        // B
        const B = 2

        automaton T {
            initial mode M {}
        }

        system {
            // the instance
            a: T()
        }
        """,
    ),
    "comments on one line after code end up after it, block comments first": (
        """
        automaton A { initial mode M {} edge M -> M // x
          when true /* y */ }
        """,
        """
        automaton A {
            initial mode M {}

            edge M -> M // x
                when true /* y */
        }
        """,
    ),
    "a model of comments only": (
        """
        // nothing yet

        /* still nothing */
        """,
        """
        // nothing yet

        /* still nothing */
        """,
    ),
}


@pytest.mark.parametrize("source, expected", CASES.values(), ids=CASES.keys())
def test_comments_are_put_back(source, expected):
    source, expected = _text(source), _text(expected)
    out = format_source(source, "x.ha")
    assert out == expected
    assert format_source(out, "x.ha") == out
    assert printer.parse_for_format(out) == printer.parse_for_format(source)


def test_trailing_comments_of_two_source_lines_stay_two_comments():
    source = "param a = 1 +  // one\n    2 // two\n"
    out = format_source(source)
    assert out == "param a = 1 + 2 // one\n// two\n"
    assert format_source(out) == out
    assert [c.text for c in printer.parse_for_format(out).comments] == ["// one", "// two"]


def test_a_line_comment_never_swallows_a_block_comment_after_it():
    source = "param a = 1 +  // one\n    2 /* two\n three */\nconst b = 2\n"
    out = format_source(source)
    assert out == "const b = 2\n\nparam a = 1 + 2 // one\n/* two\n three */\n"
    assert format_source(out) == out


def test_a_later_line_comment_goes_below_where_formatting_again_keeps_it():
    source = _text("""
        automaton A {
            initial mode M {}

            edge M -> M
                when true // one
                    and true /* two */ // three
                do
                    // four
                    n := 0 // five
                    , m := 1 // six
        }
        """)
    out = format_source(source)
    assert out == _text("""
        automaton A {
            initial mode M {}

            edge M -> M
                when true and true // one
                /* two */
                // three
                // four
                do n := 0, m := 1 // five
            // six
        }
        """)
    assert format_source(out) == out


def test_format_keeps_semantic_errors_but_refuses_lost_structure():
    assert format_source("const N = unknown_name") == "const N = unknown_name\n"
    twice = "automaton A { initial mode M {} edge M -> M when true when false }"
    with pytest.raises(HyautoError) as info:
        format_source(twice)
    assert info.value.span.column == twice.rindex("when") + 1
    with pytest.raises(HyautoError) as info:
        format_source("const N = ", "bad.ha")
    assert info.value.span.file == "bad.ha"


def test_format_source_refuses_output_that_loses_a_comment(monkeypatch):
    monkeypatch.setattr(printer, "format_model", lambda m: "const N = 1\n")
    with pytest.raises(HyautoError, match="formatting would drop the comment '// keep'"):
        format_source("const N = 1 // keep\n", "k.ha")


def test_format_source_refuses_output_that_changes_the_model(monkeypatch):
    monkeypatch.setattr(printer, "format_model", lambda m: "const N = 2\n")
    with pytest.raises(HyautoError, match="k.ha: formatting would change the model"):
        format_source("const N = 1\n", "k.ha")


# ---------------------------------------------------------------- hyauto fmt

UNFORMATTED = "const N = 3 // three\nautomaton A { initial mode M {} }\nsystem { a: A() }\n"
FORMATTED = format_source(UNFORMATTED)


def test_fmt_prints_the_canonical_text(tmp_path, capsys):
    path = tmp_path / "m.ha"
    path.write_text(UNFORMATTED)
    assert main(["fmt", str(path)]) == 0
    assert capsys.readouterr().out == FORMATTED
    assert FORMATTED.startswith("const N = 3 // three\n\nautomaton A {\n")
    assert path.read_text() == UNFORMATTED


def test_fmt_check_exits_1_when_a_file_would_change(tmp_path, capsys):
    messy, tidy = tmp_path / "messy.ha", tmp_path / "tidy.ha"
    messy.write_text(UNFORMATTED)
    tidy.write_text(FORMATTED)
    assert main(["fmt", "--check", str(tidy)]) == 0
    assert main(["fmt", "--check", str(tidy), str(messy)]) == 1
    assert capsys.readouterr().err == f"{messy}: would be reformatted\n"
    assert messy.read_text() == UNFORMATTED


def test_fmt_write_rewrites_in_place(tmp_path, capsys):
    path = tmp_path / "m.ha"
    path.write_text(UNFORMATTED)
    assert main(["fmt", "--write", str(path)]) == 0
    assert path.read_text() == FORMATTED
    assert capsys.readouterr().err == f"{path}: reformatted\n"
    assert main(["fmt", "--check", str(path)]) == 0
    assert hyauto.load(path) == hyauto.loads(UNFORMATTED)


def test_fmt_reports_a_syntax_error_with_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.ha"
    path.write_text("const N = \n")
    assert main(["fmt", "--write", str(path)]) == 2
    assert capsys.readouterr().err.startswith(f"{path}:1:")
    assert path.read_text() == "const N = \n"
