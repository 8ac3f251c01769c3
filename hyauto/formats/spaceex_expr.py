"""SpaceEx's expression syntax, parsed (never evaluated) into hyauto expressions.

A SpaceEx flow, invariant, guard, assignment or cfg set is a conjunction (``&``) of
clauses: ``x' == e`` (a flow), ``x := e`` (an assignment), a comparison chain
``a <= x <= b``, ``true``/``false``, and ``loc(c) == name`` (a location, in cfg sets).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput

from hyauto.errors import HyautoError, Span
from hyauto.model import expr as E

_GRAMMAR = r"""
start: clause ("&" clause)*
?clause: chain | flow | assign | TRUE -> true_ | FALSE -> false_
flow: NAME "'" COMP sum
assign: NAME ":=" sum
chain: sum (COMP sum)+
?sum: product | sum ADD product -> binop
?product: unary | product MUL unary -> binop
?unary: power | ADD unary -> sign
?power: atom | atom "^" unary -> pow_
?atom: NUMBER -> number
     | NAME -> name
     | NAME "(" [sum ("," sum)*] ")" -> call
     | "(" sum ")"
TRUE.2: "true"
FALSE.2: "false"
COMP: "<=" | ">=" | "==" | "<" | ">"
ADD: "+" | "-"
MUL: "*" | "/"
NUMBER: /(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?/
NAME: /[A-Za-z_][A-Za-z_0-9]*(\.[A-Za-z_][A-Za-z_0-9]*)*/
%import common.WS
%ignore WS
"""


@dataclass(frozen=True)
class Flow:
    var: str
    op: str  # == for an equation; SpaceEx also allows inequalities (inclusions)
    rhs: E.Expr


@dataclass(frozen=True)
class Assign:
    var: str
    rhs: E.Expr


@dataclass(frozen=True)
class Chain:
    """``a0 op1 a1 op2 a2 ...``: the conjunction of ``a_{i-1} op_i a_i``."""

    terms: tuple[E.Expr, ...]
    ops: tuple[str, ...]

    def comparisons(self) -> tuple[E.Binary, ...]:
        return tuple(E.Binary(op, a, b) for op, a, b in zip(self.ops, self.terms, self.terms[1:]))


@dataclass(frozen=True)
class Truth:
    value: bool


Clause = Flow | Assign | Chain | Truth


@v_args(inline=True)
class _ToClauses(Transformer):
    def start(self, *clauses):
        return tuple(clauses)

    def true_(self, _):
        return Truth(True)

    def false_(self, _):
        return Truth(False)

    def flow(self, name, op, rhs):
        return Flow(str(name), str(op), rhs)

    def assign(self, name, rhs):
        return Assign(str(name), rhs)

    def chain(self, *items):
        return Chain(tuple(items[0::2]), tuple(str(op) for op in items[1::2]))

    def binop(self, left, op, right):
        return E.Binary(str(op), left, right)

    def sign(self, op, operand):
        return operand if op == "+" else E.Unary("-", operand)

    def pow_(self, base, exponent):
        return E.Binary("^", base, exponent)

    def number(self, tok):
        return number(str(tok))

    def name(self, tok):
        return E.Name(str(tok))

    def call(self, name, *args):
        return E.Call(str(name), tuple(a for a in args if a is not None))


def number(text: str) -> E.Expr:
    """The expression of a numeral, a negative one as ``-`` applied to a number (as the
    .ha parser reads ``-5``), so that printing and parsing give the same model back."""
    text = text.strip()
    negative = text.startswith("-")
    digits = text.lstrip("+-")
    value = int(digits) if digits.isdigit() else float(digits)
    return E.Unary("-", E.Num(value)) if negative else E.Num(value)


def constant(value: float) -> E.Expr:
    return number(repr(value)) if isinstance(value, float) else number(str(value))


@lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark(_GRAMMAR, parser="lalr")


def _offset_position(text: str, offset: int, span: Span) -> Span:
    """The position of ``text[offset]``, where ``text`` starts at ``span``."""
    before = text[:offset]
    line = span.line + before.count("\n")
    column = offset - before.rfind("\n") if "\n" in before else span.column + offset
    return Span(span.file, line, column, line, column + 1)


def parse_clauses(text: str, span: Span, what: str) -> tuple[Clause, ...]:
    """The clauses of the SpaceEx expression ``text`` (the content of ``what``, which
    starts at ``span``); a syntax error is a :class:`HyautoError` at its place."""
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as err:
        at = _offset_position(text, err.pos_in_stream or 0, span) if err.pos_in_stream is not None else span
        found = repr(text[err.pos_in_stream]) if isinstance(err, UnexpectedCharacters) else (
            repr(str(err.token)) if isinstance(getattr(err, "token", None), Token) and str(err.token) else "the end")
        raise HyautoError(f"{what}: SpaceEx expression syntax not understood at {found} in "
                          f"{text.strip()[:60]!r}", at) from None
    except LarkError as err:
        raise HyautoError(f"{what}: SpaceEx expression not understood ({err}) in {text.strip()[:60]!r}",
                          span) from None
    _reject_deep_nesting(tree, span, what)
    return _ToClauses().transform(tree)


def _reject_deep_nesting(tree: Tree, span: Span, what: str) -> None:
    """Refuse trees deeper than the .ha parser's limit: the passes after this recurse,
    and the printed model would not parse."""
    from hyauto.lang.parser import MAX_DEPTH

    stack = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise HyautoError(f"{what}: the expression is nested more than {MAX_DEPTH} levels deep "
                              "(each operator of a chain a + b + ... is a level)", span)
        stack.extend((c, depth + 1) for c in node.children if isinstance(c, Tree))
