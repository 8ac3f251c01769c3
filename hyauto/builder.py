"""Build models in Python without writing .ha text (see ``docs/builder.md``).

Each helper makes one IR object of :mod:`hyauto.model.ir` and turns the strings it is
given into expressions with :func:`expr`; numbers and bools are accepted wherever an
expression is, and so are expressions already built.  The dataclasses stay the ground
truth: anything a helper does not cover can be written as ``ir.X(...)`` directly.
:func:`build` (or :func:`check` on a model put together by hand) runs the semantic
checks of ``hyauto check`` and raises :class:`HyautoError` on errors.

An expression text that does not parse raises at once, placed in a pseudo-file named
after what it belongs to, e.g. ``<mode Fall, invariant>:1:6``; checker errors about
expressions carry the same place, since a built model has no source file.
"""

from __future__ import annotations

import math
import numbers
from typing import Iterable, Mapping

from hyauto.errors import HyautoError, HyautoWarning, ModelErrors
from hyauto.model import expr as E
from hyauto.model import ir

_EXPRESSIONS = (E.Num, E.BoolLit, E.Name, E.Index, E.Member, E.Call, E.Unary, E.Binary, E.Cond, E.Quant, E.ArrayLit)


def expr(text: str, where: str = "<expr>") -> E.Expr:
    """The expression written in ``text``, e.g. ``expr("x + 1")``.

    A syntax error raises :class:`HyautoError` with its line and column in ``text``
    (the pseudo-file ``where``) and the caret line.
    """
    from hyauto.lang.parser import parse_tree
    from hyauto.lang.syntax import ToModel

    lower = ToModel(where, text)
    result = lower.transform(parse_tree(text, where, start="expr"))
    if lower.problems:
        raise lower.problems[0]
    return result


def value(x, where: str) -> E.Expr:
    """``x`` as an expression: text is parsed, numbers and bools become literals."""
    if isinstance(x, _EXPRESSIONS):
        return x
    if isinstance(x, str):
        return expr(x, where)
    if isinstance(x, bool):
        return E.BoolLit(x)
    if isinstance(x, numbers.Real):
        number = float(x) if not isinstance(x, numbers.Integral) else int(x)
        if math.isnan(number):
            raise HyautoError(f"{where}: NaN is not a value")
        if math.isinf(number):
            return E.Name("inf") if number > 0 else E.Unary("-", E.Name("inf"))
        return E.Num(number) if number >= 0 else E.Unary("-", E.Num(-number))
    raise HyautoError(f"{where}: {x!r} is not an expression (give text, a number, a bool or an expression)")


def _optional(x, where: str) -> E.Expr | None:
    return None if x is None else value(x, where)


def lvalue(text, where: str) -> ir.LValue:
    """A variable or an array element that can be assigned or given a flow: ``x``, ``x[i]``."""
    target = value(text, where)
    base = target.base if isinstance(target, E.Index) else target
    if not isinstance(base, E.Name):
        raise HyautoError(f"{where}: {text!r} is not a variable or an array element")
    return target


# ---------------------------------------------------------------- declarations

def _domain(bounds, type: str, where: str) -> ir.Domain | None:
    """``(lo, hi)`` as a domain; a real domain is closed except at an infinite end."""
    if bounds is None or isinstance(bounds, ir.Domain):
        return bounds
    try:
        lo_text, hi_text = bounds
    except (TypeError, ValueError):
        raise HyautoError(f"{where}: a domain is a pair (lo, hi), got {bounds!r}") from None
    lo, hi = value(lo_text, f"{where}, lower bound"), value(hi_text, f"{where}, upper bound")
    if type == "int":
        return ir.Domain(lo, hi)
    return ir.Domain(lo, hi, lo_closed=not _infinite(lo), hi_closed=not _infinite(hi))


def _infinite(e: E.Expr) -> bool:
    return e == E.Name("inf") or e == E.Unary("-", E.Name("inf"))


def _variable(name: str, kind: str, type: str, size, domain, init, shared: bool) -> ir.Variable:
    what = f"<{'shared' if shared else 'variable'} {name}"
    return ir.Variable(
        name, kind, type,
        size=_optional(size, f"{what}, size>"),
        domain=_domain(domain, type, f"{what}, domain>"),
        init=_optional(init, f"{what}, init>"),
        shared=shared,
    )


def _value_type(type: str, name: str) -> str:
    if type not in ir.VALUE_TYPES:
        raise HyautoError(f"variable '{name}': unknown type {type!r}; use one of {', '.join(ir.VALUE_TYPES)}")
    return type


def continuous(name: str, *, init=None, domain=None, size=None) -> ir.Variable:
    """``continuous name[size] in [lo, hi] = init`` of an automaton."""
    return _variable(name, "continuous", "real", size, domain, init, shared=False)


def clock(name: str, *, init=None, size=None) -> ir.Variable:
    """``clock name[size] = init``: a continuous variable with flow 1 everywhere."""
    return _variable(name, "clock", "real", size, None, init, shared=False)


def discrete(name: str, type: str = "int", *, init=None, domain=None, size=None) -> ir.Variable:
    """``discrete int|bool|real name[size] in lo..hi = init``: changed by resets only."""
    return _variable(name, "discrete", _value_type(type, name), size, domain, init, shared=False)


def shared(name: str, type: str = "real", *, init=None, domain=None, size=None) -> ir.Variable:
    """``shared int|bool|real name[size] in lo..hi = init``: one variable for every automaton."""
    return _variable(name, "discrete", _value_type(type, name), size, domain, init, shared=True)


def channel(name: str, *, broadcast: bool = False, size=None) -> ir.Channel:
    """``[broadcast] channel name[size]``."""
    return ir.Channel(name, broadcast, _optional(size, f"<channel {name}, size>"))


def function(name: str, params: Iterable[str], body) -> ir.Function:
    """``fun name(params) = body``."""
    return ir.Function(name, tuple(params), value(body, f"<fun {name}>"))


def tparam(name: str, default=None, *, within=None) -> ir.TemplateParam:
    """A template parameter: ``name = default``, or ``name in lo..hi`` with ``within=(lo, hi)``."""
    lo = hi = None
    if within is not None:
        try:
            lo_text, hi_text = within
        except (TypeError, ValueError):
            raise HyautoError(f"parameter '{name}': within is a pair (lo, hi), got {within!r}") from None
        lo, hi = value(lo_text, f"<parameter {name}, lower bound>"), value(hi_text, f"<parameter {name}, upper bound>")
    return ir.TemplateParam(name, _optional(default, f"<parameter {name}, default>"), lo, hi)


# ---------------------------------------------------------------- automata

def mode(name: str, *, flow: Mapping[str, object] | None = None, invariant=None,
         initial: bool = False, final: bool = False, urgent: bool = False) -> ir.Mode:
    """``initial final urgent mode name { flow x' = rhs, ...  invariant inv }``."""
    flows = tuple(
        ir.Flow(lvalue(target, f"<mode {name}, flow>"), value(rhs, f"<mode {name}, flow {target}'>"))
        for target, rhs in (flow or {}).items()
    )
    return ir.Mode(name, flows, _optional(invariant, f"<mode {name}, invariant>"),
                   initial=initial, final=final, urgent=urgent)


def edge(source: str, target: str, *, name: str | None = None, select: Mapping[str, tuple] | None = None,
         when=None, on: str | None = None, do: Mapping[str, object] | None = None, priority=None,
         kind: str | None = None) -> ir.Edge:
    """``edge name: source -> target select j in lo..hi when guard on c[j]! do x := v priority p kind k``.

    ``select`` maps each variable to its ``(lo, hi)``; ``on`` is the sync as written,
    ``"offer[j]?"``; ``do`` maps each target (``"x"``, ``"k[j]"``) to its new value.
    """
    what = f"<edge {name}" if name else f"<edge {source} -> {target}"
    if kind is not None and kind not in ir.EDGE_KINDS:
        raise HyautoError(f"{what}>: unknown edge kind {kind!r}; use one of {', '.join(ir.EDGE_KINDS)}")
    selects = []
    for var, bounds in (select or {}).items():
        try:
            lo, hi = bounds
        except (TypeError, ValueError):
            raise HyautoError(f"{what}, select {var}>: a range is a pair (lo, hi), got {bounds!r}") from None
        selects.append(ir.Select(var, value(lo, f"{what}, select {var}>"), value(hi, f"{what}, select {var}>")))
    resets = tuple(
        ir.Assign(lvalue(t, f"{what}, do>"), value(v, f"{what}, do {t}>")) for t, v in (do or {}).items()
    )
    return ir.Edge(
        source, target, name=name, selects=tuple(selects),
        guard=_optional(when, f"{what}, when>"),
        sync=_sync(on, f"{what}, on>") if on is not None else None,
        resets=resets, priority=_optional(priority, f"{what}, priority>"), kind=kind,
    )


def _sync(text: str, where: str) -> ir.Sync:
    written = text.strip()
    if not written or written[-1] not in "!?":
        raise HyautoError(f"{where}: a sync ends with '!' (send) or '?' (receive), as in 'go!', got {text!r}")
    target = lvalue(written[:-1], where)
    if isinstance(target, E.Index):
        return ir.Sync(target.base.id, written[-1], target.index)
    return ir.Sync(target.id, written[-1])


def automaton(name: str, *, params: Mapping[str, object] | Iterable[ir.TemplateParam] | None = None,
              variables: Iterable[ir.Variable] = (), modes: Iterable[ir.Mode] = (),
              edges: Iterable[ir.Edge] = ()) -> ir.Automaton:
    """``automaton name(params) { variables modes edges }``.

    ``params`` maps names to default values, or lists :func:`tparam` s (needed for
    index ranges such as ``id in 0..N-1``).
    """
    if isinstance(params, Mapping):
        template = tuple(tparam(p, default) for p, default in params.items())
    else:
        template = tuple(params or ())
    return ir.Automaton(name, template, tuple(variables), tuple(modes), tuple(edges))


# ---------------------------------------------------------------- system and model

def instance(name: str, template: str, /, *args, count=None, **named) -> ir.Instance:
    """``name: template(args)``, or ``name: template[count](args)`` for an array."""
    return ir.Instance(
        name, template,
        tuple(ir.Arg(value(a, f"<instance {name}, argument {i + 1}>")) for i, a in enumerate(args))
        + tuple(ir.Arg(value(a, f"<instance {name}, argument {p}>"), p) for p, a in named.items()),
        _optional(count, f"<instance {name}, count>"),
    )


def system(*, instances: Iterable[ir.Instance] = (), goal=None,
           properties: Mapping[str, object] | None = None) -> ir.System:
    """``system { instances  goal: expr  property name: expr }``."""
    return ir.System(
        tuple(instances), _optional(goal, "<goal>"),
        tuple(ir.Property(p, value(e, f"<property {p}>")) for p, e in (properties or {}).items()),
    )


def model(*, consts: Mapping[str, object] | None = None, params: Mapping[str, object] | None = None,
          shared: Iterable[ir.Variable] = (), channels: Iterable[ir.Channel] = (),
          functions: Iterable[ir.Function] = (), automata: Iterable[ir.Automaton] = (),
          system: ir.System | None = None) -> ir.Model:
    """A model from its parts, unchecked (see :func:`build`)."""
    return ir.Model(
        consts=tuple(ir.Const(n, value(v, f"<const {n}>")) for n, v in (consts or {}).items()),
        params=tuple(ir.Param(n, value(v, f"<param {n}>")) for n, v in (params or {}).items()),
        shared=tuple(shared), channels=tuple(channels), functions=tuple(functions),
        automata=tuple(automata), system=system,
    )


def check(m: ir.Model) -> ir.Model:
    """``m`` itself once the semantic checks find no error; raises the errors otherwise
    (:class:`ModelErrors` when there are several).  Warnings do not raise; list them with
    ``hyauto.lang.check.check_model(m)``."""
    from hyauto.lang.check import check_model

    errors = [f for f in check_model(m) if not isinstance(f, HyautoWarning)]
    if errors:
        raise errors[0] if len(errors) == 1 else ModelErrors(errors)
    return m


def build(**parts) -> ir.Model:
    """``check(model(**parts))``: a checked model from its parts."""
    return check(model(**parts))
