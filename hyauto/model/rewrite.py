"""Rewriting IR expressions: substitution, simplification over known constants, and
sequential composition of assignments.

Used to flatten a network into one automaton (``hyauto.product``): template
parameters and select variables become literals (:func:`substitute`), constant parts
fold (:meth:`Rewriter.simplify`), and an expression that reads the state after some
assignments is rewritten to read the state before them (:meth:`Rewriter.after`), which
turns "these resets, then those" into one simultaneous assignment (:meth:`Rewriter.seq`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Mapping

import numpy as np

from hyauto.errors import HyautoError
from hyauto.model import expr as E
from hyauto.model.compile import const_eval
from hyauto.model.ir import Function, LValue

TRUE, FALSE = E.BoolLit(True), E.BoolLit(False)

Write = tuple[LValue, E.Expr]  # an assignment: target, value


class RandomRead(Exception):
    """A rewritten expression would read a value drawn at random by an earlier assignment
    (the substitution would draw it a second time)."""


def map_children(e: E.Expr, f) -> E.Expr:
    """``e`` with ``f`` applied to its direct sub-expressions (``e`` itself when none changes)."""
    return remake(e, tuple(f(c) for c in E.children(e)))


def remake(e: E.Expr, new: tuple[E.Expr, ...]) -> E.Expr:
    """``e`` with the direct sub-expressions ``new`` (in :func:`expr.children` order)."""
    if all(a is b for a, b in zip(new, E.children(e))):
        return e
    match e:
        case E.Index():
            return replace(e, base=new[0], index=new[1])
        case E.Member():
            return replace(e, base=new[0])
        case E.Call():
            return replace(e, args=new)
        case E.ArrayLit():
            return replace(e, items=new)
        case E.Unary():
            return replace(e, operand=new[0])
        case E.Binary():
            return replace(e, left=new[0], right=new[1])
        case E.Cond():
            return replace(e, test=new[0], then=new[1], other=new[2])
        case E.Quant():
            return replace(e, lo=new[0], hi=new[1], body=new[2])
    raise TypeError(f"not an expression: {e!r}")


def fresh(base: str, taken: set[str]) -> str:
    k = 1
    while f"{base}_{k}" in taken:
        k += 1
    return f"{base}_{k}"


def substitute(e: E.Expr, mapping: dict[str, E.Expr]) -> E.Expr:
    """``e`` with its free names replaced by ``mapping`` (capture-avoiding under quantifiers)."""
    if not mapping:
        return e
    match e:
        case E.Name(ident):
            return mapping.get(ident, e)
        case E.Quant(_, var, lo, hi, body):
            inner = {k: v for k, v in mapping.items() if k != var and k in E.free_names(body)}
            free = set().union(*(E.free_names(v) for v in inner.values())) if inner else set()
            if var in free:
                renamed = fresh(var, free | E.free_names(body))
                body, var = substitute(body, {var: E.Name(renamed)}), renamed
            return replace(e, var=var, lo=substitute(lo, mapping), hi=substitute(hi, mapping),
                           body=substitute(body, inner))
    return map_children(e, lambda c: substitute(c, mapping))


def constant_expr(value) -> E.Expr | None:
    """A literal for a constant value (bool, int or real); None for what has no literal (nan, arrays)."""
    if isinstance(value, (bool, np.bool_)):
        return E.BoolLit(bool(value))
    if isinstance(value, (int, np.integer)):
        v = int(value)
        return E.Num(v) if v >= 0 else E.Unary("-", E.Num(-v))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return None
        body = E.Name("inf") if math.isinf(x) else E.Num(abs(x))
        return body if x >= 0 else E.Unary("-", body)
    return None


def conj(*parts: E.Expr) -> E.Expr:
    """The conjunction of ``parts``, flattened, without duplicates and ``true``; ``false`` absorbs."""
    seen: list[E.Expr] = []
    for p in parts:
        for c in E.conjuncts(p):
            if c == FALSE or neg(c) in seen or (isinstance(c, E.Unary) and c.op == "not" and c.operand in seen):
                return FALSE
            if c != TRUE and c not in seen:
                seen.append(c)
    if not seen:
        return TRUE
    out = seen[0]
    for c in seen[1:]:
        out = E.Binary("and", out, c)
    return out


def disj(a: E.Expr, b: E.Expr) -> E.Expr:
    if TRUE in (a, b):
        return TRUE
    if a == FALSE:
        return b
    if b == FALSE or a == b:
        return a
    return E.Binary("or", a, b)


def neg(a: E.Expr) -> E.Expr:
    if isinstance(a, E.BoolLit):
        return E.BoolLit(not a.value)
    return E.Unary("not", a)


def is_literal(e: E.Expr) -> bool:
    return isinstance(e, (E.Num, E.BoolLit)) or (isinstance(e, E.Unary) and e.op == "-" and isinstance(e.operand, E.Num))


def same_value(a: E.Expr | None, b: E.Expr | None) -> bool | None:
    """Whether two index expressions (over the same state) are equal: True, False, or None (unknown)."""
    if isinstance(a, E.Num) and isinstance(b, E.Num):
        return a.value == b.value
    return True if a == b else None


class Rewriter:
    """Rewrites expressions knowing the values of the model's consts and params and its functions."""

    def __init__(self, values: Mapping[str, object], functions: Mapping[str, Function]):
        self.values = dict(values)
        self.functions = dict(functions)
        self.fn_reads: dict[str, set[str]] = {}
        for name in self.functions:
            self._reads(name)

    def _reads(self, name: str) -> set[str]:
        if name not in self.fn_reads:
            f = self.functions[name]
            reads = E.free_names(f.body) - set(f.params) - E.CONSTANTS
            for callee in E.calls(f.body):
                if callee in self.functions:
                    reads |= self._reads(callee)
            self.fn_reads[name] = reads
        return self.fn_reads[name]

    def _eval(self, e: E.Expr):
        try:
            return const_eval(e, self.values, self.functions)
        except (HyautoError, ArithmeticError, TypeError, ValueError, IndexError):
            return None

    def value(self, e: E.Expr):
        """The value of ``e`` if it reads only consts and params, else None."""
        out, closed = self._simp(e)
        return self._eval(out) if closed else None

    def number(self, e: E.Expr | None) -> E.Expr | None:
        """An index expression, folded to an integer literal when it is constant."""
        return None if e is None else self._number(*self._simp(e))

    def _number(self, e: E.Expr, closed: bool) -> E.Expr:
        if isinstance(e, E.Num) or not closed:
            return e
        v = self._eval(e)
        if v is None or isinstance(v, (bool, np.bool_, np.ndarray)):
            return e
        return E.Num(int(v)) if float(v).is_integer() and v >= 0 else e

    def simplify(self, e: E.Expr) -> E.Expr:
        """``e`` with constant boolean parts folded, and/or/not/if simplified, constant indices and
        literal arithmetic (``0 + 1``) folded; named constants are kept (``x <= W`` stays)."""
        return self._simp(e)[0]

    def _simp(self, e: E.Expr) -> tuple[E.Expr, bool]:
        """``e`` simplified, and whether it reads only consts and params."""
        match e:
            case E.Num() | E.BoolLit():
                return e, True
            case E.Name(ident):
                if ident in E.CONSTANTS:
                    return e, True
                if ident not in self.values:
                    return e, False
                v = self.values[ident]
                return (E.BoolLit(bool(v)) if isinstance(v, (bool, np.bool_)) else e), True
            case E.Member() | E.ArrayLit():
                return map_children(e, self.simplify), False
            case E.Binary("and" | "or" as op, left, right):
                (a, ca), (b, cb) = self._simp(left), self._simp(right)
                out, closed = (conj(a, b) if op == "and" else disj(a, b)), ca and cb
            case E.Unary("not", operand):
                a, closed = self._simp(operand)
                out = neg(a)
            case E.Cond(test, then, other):
                t, ct = self._simp(test)
                if isinstance(t, E.BoolLit):
                    return self._simp(then if t.value else other)
                (a, ca), (b, cb) = self._simp(then), self._simp(other)
                out, closed = remake(e, (t, a, b)), ct and ca and cb
            case E.Index(base, index):
                (b, cb), (i, ci) = self._simp(base), self._simp(index)
                out, closed = remake(e, (b, self._number(i, ci))), cb and ci
            case E.Quant(_, var, lo, hi, body):
                if var in self.values:
                    return e, False  # a bound variable hiding a constant: left alone
                out = remake(e, (self.simplify(lo), self.simplify(hi), self.simplify(body)))
                closed = self._closed_quant(out)
            case E.Call(func, args):
                parts = [self._simp(a) for a in args]
                out = remake(e, tuple(a for a, _ in parts))
                closed = (all(c for _, c in parts) and func not in E.RANDOM_FUNCTIONS
                          and (func not in self.functions or self.fn_reads[func] <= self.values.keys()))
            case E.Unary(_, operand):
                a, closed = self._simp(operand)
                out = remake(e, (a,))
            case E.Binary(_, left, right):
                (a, ca), (b, cb) = self._simp(left), self._simp(right)
                out, closed = remake(e, (a, b)), ca and cb
            case _:
                return e, False
        if not closed or isinstance(out, (E.Num, E.BoolLit)):
            return out, closed
        v = self._eval(out)
        if isinstance(v, (bool, np.bool_)):
            return E.BoolLit(bool(v)), True
        if v is not None and all(is_literal(c) for c in E.children(out)):  # literal arithmetic: 0 + 1 is 1
            return constant_expr(v) or out, True
        return out, True

    def _closed_quant(self, q: E.Quant) -> bool:
        if not E.free_names(q) - E.CONSTANTS <= self.values.keys():
            return False
        for n in E.walk(q):
            if isinstance(n, E.Member) or (isinstance(n, E.Quant) and n.var in self.values):
                return False
            if isinstance(n, E.Call) and (n.func in E.RANDOM_FUNCTIONS or (
                    n.func in self.functions and not self.fn_reads[n.func] <= self.values.keys())):
                return False
        return True

    def after(self, e: E.Expr | None, writes) -> E.Expr | None:
        """``e``, which reads the state after ``writes``, rewritten to read the state before them."""
        if e is None or not writes:
            return e
        table: dict[str, list[tuple[E.Expr | None, E.Expr]]] = {}
        for tgt, rhs in writes:
            if isinstance(tgt, E.Index):
                table.setdefault(tgt.base.id, []).append((tgt.index, rhs))
            else:
                table.setdefault(tgt.id, []).append((None, rhs))
        out = self._after(e, table)
        return e if out is e else self.simplify(out)

    def _after(self, e: E.Expr, table) -> E.Expr:
        match e:
            case E.Name(ident) if ident in table:
                rhs = table[ident][-1][1]
                _no_random(rhs, ident)
                return rhs
            case E.Index(E.Name(ident) as base, index) if ident in table:
                i = self.number(self.simplify(self._after(index, table)))
                out: E.Expr = E.Index(base, i)
                for c, rhs in table[ident]:
                    same = same_value(i, c)
                    if same is False:
                        continue
                    _no_random(rhs, ident)
                    out = rhs if same else E.Cond(E.Binary("==", i, c), rhs, out)
                return out
            case E.Call(func, args) if func in self.functions and self.fn_reads[func] & table.keys():
                f = self.functions[func]
                return self._after(substitute(f.body, dict(zip(f.params, args))), table)
            case E.Quant(_, var, lo, hi, body):
                inner = {k: v for k, v in table.items() if k != var}
                free: set[str] = set()
                for entries in inner.values():
                    for c, rhs in entries:
                        free |= E.free_names(rhs) | (E.free_names(c) if c is not None else set())
                if var in free:
                    renamed = fresh(var, free | E.free_names(body))
                    body, var = substitute(body, {var: E.Name(renamed)}), renamed
                return replace(e, var=var, lo=self._after(lo, table), hi=self._after(hi, table),
                               body=self._after(body, inner))
        return map_children(e, lambda c: self._after(c, table))

    def seq(self, writes: tuple[Write, ...], more: tuple[Write, ...]) -> tuple[Write, ...]:
        """One assignment doing ``writes`` and then ``more`` (whose sides read the state after ``writes``)."""
        moved = []
        for tgt, rhs in more:
            if isinstance(tgt, E.Index):
                tgt = replace(tgt, index=self.number(self.after(tgt.index, writes)))
            moved.append((tgt, self.after(rhs, writes)))
        out = list(writes)
        for tgt, rhs in moved:
            out = [w for w in out if w[0] != tgt] + [(tgt, rhs)]
        return tuple(out)


def _no_random(rhs: E.Expr, name: str) -> None:
    if E.has_random(rhs):
        raise RandomRead(f"a later update reads '{name}', which an earlier one draws at random")
