"""The canonical text of a model (what ``hyauto fmt`` prints).

``loads(format_model(m)) == m`` for every model ``m``: the printer parenthesises
exactly where the grammar needs it, and prints declarations in a fixed order
(consts, params, shared variables, channels, functions, automata, system).
"""

from __future__ import annotations

from hyauto.model import expr as E
from hyauto.model import ir

INDENT = "    "

# Binding strength of each form, as in the grammar (higher binds tighter).
_COND, _OR, _AND, _NOT, _CMP, _SUM, _PROD, _UNARY, _POW, _POSTFIX, _ATOM = range(11)
_BINARY_LEVEL = {"or": _OR, "and": _AND, "+": _SUM, "-": _SUM, "*": _PROD, "/": _PROD, "%": _PROD}
_BINARY_LEVEL.update({op: _CMP for op in E.COMPARISON})


def _level(e: E.Expr) -> int:
    match e:
        case E.Cond() | E.Quant():
            return _COND
        case E.Binary("^", _, _):
            return _POW
        case E.Binary(op, _, _):
            return _BINARY_LEVEL[op]
        case E.Unary("not", _):
            return _NOT
        case E.Unary():
            return _UNARY
        case E.Num(value) if value < 0:
            return _UNARY
        case E.Index() | E.Member():
            return _POSTFIX
    return _ATOM


def _number(value: int | float) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        return {"inf": "inf", "-inf": "-inf", "nan": "(0.0 / 0.0)"}[text]
    if "." not in text and "e" not in text:
        text += ".0"
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def _wrap(e: E.Expr, at_least: int) -> str:
    text = format_expr(e)
    return f"({text})" if _level(e) < at_least else text


def format_expr(e: E.Expr) -> str:
    """The canonical text of one expression."""
    match e:
        case E.Num(value):
            return _number(value)
        case E.BoolLit(value):
            return "true" if value else "false"
        case E.Name(id):
            return id
        case E.Index(base, idx):
            return f"{_wrap(base, _POSTFIX)}[{format_expr(idx)}]"
        case E.Member(base, name):
            return f"{_wrap(base, _POSTFIX)}.{name}"
        case E.Call(func, args):
            return f"{func}({', '.join(format_expr(a) for a in args)})"
        case E.ArrayLit(items):
            return "{" + ", ".join(format_expr(a) for a in items) + "}"
        case E.Unary("not", operand):
            return f"not {_wrap(operand, _NOT)}"
        case E.Unary(op, operand):
            return f"{op}{_wrap(operand, _UNARY)}"
        case E.Binary("^", left, right):
            return f"{_wrap(left, _POSTFIX)} ^ {_wrap(right, _UNARY)}"
        case E.Binary(op, left, right):
            level = _BINARY_LEVEL[op]
            if level == _CMP:
                return f"{_wrap(left, _SUM)} {op} {_wrap(right, _SUM)}"
            return f"{_wrap(left, level)} {op} {_wrap(right, level + 1)}"
        case E.Cond(test, then, other):
            return f"if {format_expr(test)} then {format_expr(then)} else {format_expr(other)}"
        case E.Quant(kind, var, lo, hi, body):
            return f"{kind} {var} in {_range(lo, hi)}: {format_expr(body)}"
    raise TypeError(f"not an expression: {e!r}")


def _range(lo: E.Expr, hi: E.Expr) -> str:
    return f"{_wrap(lo, _SUM)}..{_wrap(hi, _SUM)}"


def _domain(v: ir.Variable) -> str:
    d = v.domain
    if d is None:
        return ""
    if v.type == "int":
        return f" in {_range(d.lo, d.hi)}"
    left = "[" if d.lo_closed else "("
    right = "]" if d.hi_closed else ")"
    return f" in {left}{format_expr(d.lo)}, {format_expr(d.hi)}{right}"


def format_variable_decl(v: ir.Variable) -> str:
    """``name[size] in domain = init`` (without the type keyword)."""
    text = v.name
    if v.size is not None:
        text += f"[{format_expr(v.size)}]"
    text += _domain(v)
    if v.init is not None:
        text += f" = {format_expr(v.init)}"
    return text


def variable_keyword(v: ir.Variable) -> str:
    if v.kind in ("continuous", "clock"):
        word = v.kind
    else:
        word = v.type if v.shared else f"discrete {v.type}"
    return f"shared {word}" if v.shared else word


def format_variable(v: ir.Variable) -> str:
    return f"{variable_keyword(v)} {format_variable_decl(v)}"


def format_mode(m: ir.Mode, indent: str = INDENT) -> list[str]:
    markers = [w for w, on in (("initial", m.initial), ("final", m.final), ("urgent", m.urgent)) if on]
    head = " ".join(markers + ["mode", m.name])
    body = []
    if m.flows:
        eqs = ", ".join(f"{format_expr(f.target)}' = {format_expr(f.rhs)}" for f in m.flows)
        body.append(f"{indent}{INDENT}flow {eqs}")
    if m.invariant is not None:
        body.append(f"{indent}{INDENT}invariant {format_expr(m.invariant)}")
    if not body:
        return [f"{indent}{head} {{}}"]
    return [f"{indent}{head} {{", *body, f"{indent}}}"]


def format_edge(e: ir.Edge, indent: str = INDENT) -> list[str]:
    head = f"{indent}edge {e.name + ': ' if e.name else ''}{e.source} -> {e.target}"
    inner = indent + INDENT
    lines = [head]
    if e.selects:
        lines.append(f"{inner}select " + ", ".join(f"{s.var} in {_range(s.lo, s.hi)}" for s in e.selects))
    if e.guard is not None:
        lines.append(f"{inner}when {format_expr(e.guard)}")
    if e.sync is not None:
        lines.append(f"{inner}on {format_sync(e.sync)}")
    if e.resets:
        lines.append(f"{inner}do " + ", ".join(f"{format_expr(r.target)} := {format_expr(r.value)}" for r in e.resets))
    if e.priority is not None:
        lines.append(f"{inner}priority {format_expr(e.priority)}")
    if e.kind is not None:
        lines.append(f"{inner}kind {e.kind}")
    return lines


def format_sync(s: ir.Sync) -> str:
    index = f"[{format_expr(s.index)}]" if s.index is not None else ""
    return f"{s.channel}{index}{s.direction}"


def _tparam(p: ir.TemplateParam) -> str:
    text = p.name
    if p.lo is not None and p.hi is not None:
        text += f" in {_range(p.lo, p.hi)}"
    if p.default is not None:
        text += f" = {format_expr(p.default)}"
    return text


def format_automaton(a: ir.Automaton) -> list[str]:
    params = f"({', '.join(_tparam(p) for p in a.params)})" if a.params else ""
    lines = [f"automaton {a.name}{params} {{"]
    sections = [
        [INDENT + format_variable(v) for v in a.variables],
        *[format_mode(m) for m in a.modes],
        *[format_edge(e) for e in a.edges],
    ]
    first = True
    for section in sections:
        if not section:
            continue
        if not first:
            lines.append("")
        lines.extend(section)
        first = False
    lines.append("}")
    return lines


def _arg(a: ir.Arg) -> str:
    return f"{a.name} = {format_expr(a.value)}" if a.name else format_expr(a.value)


def format_instance(i: ir.Instance) -> str:
    text = f"{i.name}: {i.template}"
    if i.count is not None:
        text += f"[{format_expr(i.count)}]"
    if i.args or i.count is None:
        text += f"({', '.join(_arg(a) for a in i.args)})"
    return text


def format_system(s: ir.System) -> list[str]:
    lines = ["system {"]
    lines += [INDENT + format_instance(i) for i in s.instances]
    if s.goal is not None:
        lines.append(f"{INDENT}goal: {format_expr(s.goal)}")
    lines += [f"{INDENT}property {p.name}: {format_expr(p.expr)}" for p in s.properties]
    lines.append("}")
    return lines


def format_model(m: ir.Model) -> str:
    """The canonical text of a whole model, ending with a newline."""
    blocks: list[list[str]] = [
        [f"const {c.name} = {format_expr(c.value)}" for c in m.consts],
        [f"param {p.name} = {format_expr(p.value)}" for p in m.params],
        [format_variable(v) for v in m.shared],
        [f"{'broadcast ' if c.broadcast else ''}channel {c.name}{f'[{format_expr(c.size)}]' if c.size is not None else ''}" for c in m.channels],
        [f"fun {f.name}({', '.join(f.params)}) = {format_expr(f.body)}" for f in m.functions],
        *[format_automaton(a) for a in m.automata],
        format_system(m.system) if m.system is not None else [],
    ]
    out: list[str] = []
    for block in blocks:
        if block:
            if out:
                out.append("")
            out.extend(block)
    return "\n".join(out) + "\n"
