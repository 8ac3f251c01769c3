"""Parse .ha text: lark (LALR) over the grammar shipped as package data.

Syntax errors come out as :class:`HyautoError` with a position and a message in words
(lark's ``match_examples`` idiom: sample bad inputs name the parser states they fail in).
"""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources

from lark import Lark, Tree, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from hyauto.errors import HyautoError, Span
from hyauto.model.ir import Comment

# Human names for the grammar's terminals.
_TERMINALS = {
    "NAME": "a name",
    "NUMBER": "a number",
    "LBRACE": "'{'",
    "RBRACE": "'}'",
    "LPAR": "'('",
    "RPAR": "')'",
    "LSQB": "'['",
    "RSQB": "']'",
    "COMMA": "','",
    "COLON": "':'",
    "EQUAL": "'='",
    "ASSIGN": "':='",
    "ARROW": "'->'",
    "QUOTE": "\"'\"",
    "DOT": "'.'",
    "RANGE": "'..'",
    "CIRCUMFLEX": "'^'",
    "ADD_OP": "'+' or '-'",
    "MUL_OP": "'*', '/' or '%'",
    "COMP_OP": "a comparison",
    "SYNC_DIR": "'!' or '?'",
    "VALUE_TYPE": "'int', 'bool' or 'real'",
    "MODE_MARKER": "'initial', 'final' or 'urgent'",
    "QUANT": "a quantifier",
    "TRUE": "'true'",
    "FALSE": "'false'",
    "$END": "the end of the file",
}

# Sample bad inputs, each naming what went wrong in the parser state it fails in.
_EXAMPLES: dict[str, list[str]] = {
    "an edge needs '->' between its source and target modes": [
        "automaton A { edge X Y }",
        "automaton A { edge e: X Y }",
        "automaton A { edge X - Y }",
    ],
    "a reset assigns with ':=', not '='": [
        "automaton A { edge X -> Y do x = 1 }",
        "automaton A { edge X -> Y do x := 1, y = 2 }",
    ],
    "a flow equation is written x' = expr (the variable name followed by a prime)": [
        "automaton A { mode M { flow x = 1 } }",
        "automaton A { mode M { flow x' = 1, y = 2 } }",
    ],
    "a sync needs a direction after the channel: 'c!' to send, 'c?' to receive": [
        "automaton A { edge X -> Y on c }",
        "automaton A { edge X -> Y on c when x > 0 }",
        "automaton A { edge X -> Y on c[1] do x := 1 }",
    ],
    "missing '=' and a value in a const or param declaration": [
        "const N",
        "param tau",
        "const N 3",
        "param a = 1, b",
    ],
    "a mode needs a name and a body in braces: mode Name { ... }": [
        "automaton A { mode { } }",
        "automaton A { initial mode M }",
        "automaton A { mode M flow x' = 1 }",
    ],
    "a variable declaration needs a name": [
        "automaton A { continuous = 1 }",
        "automaton A { clock }",
        "shared int = 3",
    ],
    "an expression is incomplete here": [
        "const N = 1 +",
        "const N = (1 + 2",
        "const N = 2 *",
        "automaton A { edge X -> Y when x > }",
        "automaton A { edge X -> Y when }",
    ],
    "an automaton needs a body in braces: automaton Name(params) { ... }": [
        "automaton A",
        "automaton A()",
        "automaton { }",
    ],
    "a comparison cannot be chained: write 'a < b and b < c'": [
        "const N = 1 < 2 < 3",
        "automaton A { mode M { invariant 0 <= x <= 1 } }",
    ],
}


@lru_cache(maxsize=1)
def _parser() -> Lark:
    text = resources.files("hyauto.lang").joinpath("grammar.lark").read_text(encoding="utf-8")
    return Lark(text, parser="lalr", propagate_positions=True, maybe_placeholders=True, start=["start", "expr"])


def _describe(token) -> str:
    if token is None or token.type == "$END":
        return "the end of the file"
    return f"'{token}'"


def _expected(names) -> str:
    words = sorted({_TERMINALS.get(n, f"'{_anon(n)}'") for n in names})
    if len(words) > 8:
        words = words[:8] + ["..."]
    return ", ".join(words)


def _anon(name: str) -> str:
    """Terminal names lark gives keywords ('WHEN') back as the keyword ('when')."""
    return name.lower() if name.isupper() else name


@lru_cache(maxsize=1)
def _examples() -> dict[str, list[str]]:
    return _EXAMPLES


def parse_tree(text: str, filename: str = "<string>", start: str = "start") -> Tree:
    """Parse ``text`` (a whole model, or one expression with ``start="expr"``) into lark's tree.

    Raises a positioned :class:`HyautoError` on a syntax error.
    """
    parser = _parser()
    try:
        return parser.parse(text, start=start)
    except UnexpectedInput as err:
        raise _syntax_error(err, parser, text, filename) from None


def _syntax_error(err: UnexpectedInput, parser: Lark, text: str, filename: str) -> HyautoError:
    line = getattr(err, "line", None)
    column = getattr(err, "column", None)
    token = getattr(err, "token", None)
    if isinstance(err, UnexpectedEOF) or (token is not None and token.type == "$END"):
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
    if not isinstance(line, int) or line < 1:
        line, column = 1, 1
    width = len(str(token)) if token is not None and token.type != "$END" else 1
    span = Span(filename, line, column, line, column + max(width, 1))

    if isinstance(err, UnexpectedCharacters):
        char = text[err.pos_in_stream] if 0 <= err.pos_in_stream < len(text) else "?"
        message = f"unexpected character {char!r}"
        if char == "'":
            message += " (a prime marks a flow: flow x' = ...)"
        return HyautoError(message, span, text)

    label = None
    try:
        label = err.match_examples(lambda t: parser.parse(t, start="start"), _examples(), use_accepts=True)
    except Exception:  # noqa: BLE001 - a failing example must not hide the real error
        label = None
    found = _describe(token)
    expected = getattr(err, "expected", None) or getattr(err, "accepts", None) or set()
    if isinstance(err, UnexpectedToken) and err.accepts:
        expected = err.accepts
    if label:
        message = f"{label} (found {found})"
    else:
        message = f"unexpected {found}; expected {_expected(expected)}"
    return HyautoError(message, span, text)


_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)


def scan_comments(text: str) -> tuple[Comment, ...]:
    """The comments of a text that parsed (the language has no strings, so a scan is exact)."""
    out = []
    for m in _COMMENT.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        column = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
        out.append(Comment(line, column, m.group(0)))
    return tuple(out)
