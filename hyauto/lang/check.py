"""Semantic checks of a model: names, types, structure.

``check_model`` returns every finding (errors and warnings) instead of stopping at the
first, so ``hyauto check`` can list them all.  Each finding has a span and the source.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Iterable

import networkx as nx

from hyauto.errors import HyautoError, HyautoWarning, Span
from hyauto.model import expr as E
from hyauto.model import ir
from hyauto.model.compile import const_eval

NUM, BOOL, ANY = "number", "bool", "any"

# What a name denotes in a scope.
CONST, PARAM, TPARAM, SELECT, BOUND, FUNPARAM, SHARED, LOCAL, INSTANCE = (
    "const", "param", "template parameter", "select variable", "bound variable",
    "function parameter", "shared variable", "variable", "instance",
)
_READ_ONLY = {CONST, PARAM, TPARAM, SELECT, BOUND, FUNPARAM}


@dataclass
class Entry:
    kind: str
    type: str  # NUM or BOOL
    span: Span | None
    var: ir.Variable | None = None
    instance: ir.Instance | None = None


def _vtype(v: ir.Variable) -> str:
    return BOOL if v.type == "bool" else NUM


def _where(span: Span | None) -> str:
    return f" at line {span.line}" if span else ""


class Checker:
    def __init__(self, model: ir.Model):
        self.model = model
        self.src = model.source
        self.findings: list[HyautoError] = []
        self.functions: dict[str, ir.Function] = {}
        self.channels: dict[str, ir.Channel] = {}
        self.templates: dict[str, ir.Automaton] = {}
        self.globals: dict[str, Entry] = {}
        self.constants: dict[str, object] = {}
        self.reads: set[int] = set()  # ids of Variable objects read somewhere
        self.syncs: dict[str, dict[str, list[Span]]] = {}

    # ---- reporting
    def error(self, message: str, span: Span | None) -> None:
        self.findings.append(HyautoError(message, span, self.src))

    def warn(self, message: str, span: Span | None) -> None:
        self.findings.append(HyautoWarning(message, span, self.src))

    def unknown(self, what: str, name: str, candidates: Iterable[str], span: Span | None) -> None:
        close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        self.error(f"unknown {what} '{name}'{hint}", span)

    # ---- entry
    def run(self) -> list[HyautoError]:
        self.declare_globals()
        self.check_functions()
        self.evaluate_constants()
        for v in self.model.shared:
            self.check_variable(v, self.globals, template=None)
        for a in self.model.automata:
            self.check_automaton(a)
        self.check_system()
        self.check_channel_use()
        self.check_unused()
        return self.findings

    # ---- declarations
    def declare(self, table: dict, name: str, entry: Entry, what: str) -> None:
        if name in table:
            prev = table[name]
            self.error(f"'{name}' is already declared as a {prev.kind}{_where(prev.span)}", entry.span)
            return
        if name in E.CONSTANTS or name in E.MATH_FUNCTIONS or name in E.RANDOM_FUNCTIONS:
            self.error(f"'{name}' is a built-in name and cannot be declared as a {what}", entry.span)
            return
        table[name] = entry

    def declare_globals(self) -> None:
        for c in self.model.consts:
            self.declare(self.globals, c.name, Entry(CONST, ANY, c.span), CONST)
        for p in self.model.params:
            self.declare(self.globals, p.name, Entry(PARAM, ANY, p.span), PARAM)
        for v in self.model.shared:
            self.declare(self.globals, v.name, Entry(SHARED, _vtype(v), v.span, var=v), SHARED)
        for ch in self.model.channels:
            if ch.name in self.channels:
                self.error(f"channel '{ch.name}' is already declared{_where(self.channels[ch.name].span)}", ch.span)
            else:
                self.channels[ch.name] = ch
        for f in self.model.functions:
            if f.name in self.functions:
                self.error(f"function '{f.name}' is already declared{_where(self.functions[f.name].span)}", f.span)
            elif f.name in E.MATH_FUNCTIONS or f.name in E.RANDOM_FUNCTIONS:
                self.error(f"'{f.name}' is a built-in function and cannot be redefined", f.span)
            else:
                self.functions[f.name] = f
        for a in self.model.automata:
            if a.name in self.templates:
                self.error(f"automaton '{a.name}' is already declared{_where(self.templates[a.name].span)}", a.span)
            else:
                self.templates[a.name] = a

    def evaluate_constants(self) -> None:
        """Values of consts and params, in dependency order; cycles and non-constants are errors."""
        decls = {d.name: d for d in (*self.model.consts, *self.model.params)}
        graph = nx.DiGraph()
        for name, d in decls.items():
            graph.add_node(name)
            self.check_expr(d.value, self.globals, where="constant")
            for dep in E.free_names(d.value):
                if dep in decls:
                    graph.add_edge(dep, name)
                elif dep in self.globals:
                    self.error(f"the value of '{name}' must be constant, but reads {self.globals[dep].kind} '{dep}'", d.value.span)
        for cycle in nx.simple_cycles(graph):
            first = decls[sorted(cycle)[0]]
            self.error(f"'{first.name}' is defined in terms of itself (through {' -> '.join(cycle)})", first.span)
            return
        for name in nx.topological_sort(graph):
            d = decls[name]
            try:
                self.constants[name] = const_eval(d.value, self.constants, self.functions)
            except HyautoError as err:
                self.error(err.message if err.span else f"cannot evaluate '{name}': {err.message}", err.span or d.span)
            except (TypeError, ValueError, ArithmeticError) as err:
                self.error(f"cannot evaluate '{name}': {err}", d.span)
            if E.has_random(d.value):
                self.error(f"the value of '{name}' must be constant, not a random draw", d.value.span)

    def constant(self, e: E.Expr | None):
        """The value of ``e`` if it is a constant expression whose parts are known, else None."""
        if e is None or not E.free_names(e) <= set(self.constants) | E.CONSTANTS or E.has_random(e):
            return None
        try:
            return const_eval(e, self.constants, self.functions)
        except (HyautoError, TypeError, ValueError, ArithmeticError, IndexError):
            return None

    def check_size(self, e: E.Expr, what: str, table) -> int | None:
        self.check_expr(e, table, where="constant", want=NUM)
        for n in E.free_names(e):
            if n in table and table[n].kind not in (CONST, PARAM):
                self.error(f"the size of {what} must be constant, but reads {table[n].kind} '{n}'", e.span)
                return None
        value = self.constant(e)
        if value is None:
            return None
        if isinstance(value, bool) or int(value) != value or value < 1:
            self.error(f"the size of {what} must be a positive integer, got {value!r}", e.span)
            return None
        return int(value)

    def check_functions(self) -> None:
        graph = nx.DiGraph()
        for f in self.functions.values():
            local = dict(self.globals)
            seen = set()
            for p in f.params:
                if p in seen:
                    self.error(f"function '{f.name}' has two parameters named '{p}'", f.span)
                seen.add(p)
                local[p] = Entry(FUNPARAM, ANY, f.span)
            self.check_expr(f.body, local, where="function")
            graph.add_node(f.name)
            for callee in E.calls(f.body):
                if callee in self.functions:
                    graph.add_edge(f.name, callee)
        for cycle in nx.simple_cycles(graph):
            f = self.functions[sorted(cycle)[0]]
            path = " -> ".join(cycle + [cycle[0]])
            self.error(f"function '{f.name}' is recursive ({path}); functions cannot call themselves", f.span)

    # ---- variables
    def check_variable(self, v: ir.Variable, table, template: ir.Automaton | None) -> None:
        size = self.check_size(v.size, f"'{v.name}'", table) if v.size is not None else None
        if v.kind == "clock" and v.size is None and v.domain is not None:
            self.error(f"clock '{v.name}' has no domain: a clock grows at rate 1", v.domain.span)
        if v.domain is not None:
            if v.type == "bool":
                self.error(f"bool variable '{v.name}' cannot have a domain", v.domain.span)
            for bound in (v.domain.lo, v.domain.hi):
                self.check_expr(bound, table, where="constant", want=NUM)
                self.require_static(bound, table, f"a bound of '{v.name}'")
            lo, hi = self.constant(v.domain.lo), self.constant(v.domain.hi)
            if isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and lo > hi:
                self.error(f"empty domain for '{v.name}': {lo} > {hi}", v.domain.span)
            if v.type == "int" and not (v.domain.lo_closed and v.domain.hi_closed):
                self.error(f"int '{v.name}' takes a range 'lo..hi'", v.domain.span)
        if v.init is not None:
            init = v.init
            if isinstance(init, E.ArrayLit):
                if v.size is None:
                    self.error(f"'{v.name}' is not an array but is initialised with one", init.span)
                elif size is not None and len(init.items) != size:
                    self.error(f"'{v.name}' has {size} elements but its initialiser has {len(init.items)}", init.span)
                items = init.items
            else:
                items = (init,)
            for item in items:
                self.check_expr(item, table, where="init", want=_vtype(v))
                for n in E.free_names(item):
                    entry = table.get(n)
                    if entry is not None and entry.kind in (SHARED, LOCAL):
                        self.error(f"the initial value of '{v.name}' reads variable '{n}'; use constants, parameters or random draws", item.span)
                        break

    def require_static(self, e: E.Expr, table, what: str) -> None:
        for n in E.free_names(e):
            entry = table.get(n)
            if entry is not None and entry.kind in (SHARED, LOCAL, SELECT, BOUND):
                self.error(f"{what} must not depend on {entry.kind} '{n}'", e.span)
                return

    # ---- automata
    def check_automaton(self, a: ir.Automaton) -> None:
        table = dict(self.globals)
        for p in a.params:
            if p.name in table and table[p.name].kind == TPARAM:
                self.error(f"automaton '{a.name}' has two parameters named '{p.name}'", p.span)
                continue
            if p.name in table:
                self.error(f"parameter '{p.name}' of '{a.name}' hides the {table[p.name].kind} declared{_where(table[p.name].span)}", p.span)
            for e in (p.lo, p.hi, p.default):
                if e is not None:
                    self.check_expr(e, self.globals, where="constant", want=NUM if e is not p.default else None)
            table[p.name] = Entry(TPARAM, NUM if p.lo is not None else ANY, p.span)
        for v in a.variables:
            self.declare(table, v.name, Entry(LOCAL, _vtype(v), v.span, var=v), LOCAL)
        for v in a.variables:
            self.check_variable(v, table, template=a)

        modes: dict[str, ir.Mode] = {}
        for m in a.modes:
            if m.name in modes:
                self.error(f"mode '{m.name}' is already declared in '{a.name}'{_where(modes[m.name].span)}", m.span)
            else:
                modes[m.name] = m
        initials = [m for m in a.modes if m.initial]
        if not a.modes:
            self.error(f"automaton '{a.name}' has no modes", a.span)
        elif not initials:
            self.error(f"automaton '{a.name}' has no initial mode: mark one 'initial mode ...'", a.span)
        elif len(initials) > 1:
            self.error(f"automaton '{a.name}' has {len(initials)} initial modes ({', '.join(m.name for m in initials)}); mark exactly one", initials[1].span)
        for m in a.modes:
            self.check_mode(m, table)

        names = {}
        for e in a.edges:
            if e.name is not None:
                if e.name in names:
                    self.error(f"edge '{e.name}' is already declared in '{a.name}'{_where(names[e.name].span)}", e.span)
                names[e.name] = e
            self.check_edge(a, e, modes, table)
        self.check_reachability(a, modes)

    def check_mode(self, m: ir.Mode, table) -> None:
        flowed: dict[str, Span | None] = {}
        for fl in m.flows:
            target = fl.target
            base = target.base if isinstance(target, E.Index) else target
            if not isinstance(base, E.Name):
                self.error("a flow's left side is a variable or an array element", fl.span)
                continue
            entry = table.get(base.id)
            self.check_expr(fl.rhs, table, where="flow", want=NUM)
            if entry is None:
                self.unknown("variable", base.id, [n for n, e in table.items() if e.kind in (LOCAL, SHARED)], base.span)
                continue
            if entry.var is None:
                self.error(f"flow on {entry.kind} '{base.id}': only continuous variables have flows", base.span)
                continue
            v = entry.var
            if v.kind == "clock":
                self.error(f"flow on clock '{v.name}': a clock always has flow 1 (declare it 'continuous' to give it another rate)", base.span)
            elif v.kind != "continuous":
                self.error(f"flow on {v.type} variable '{v.name}': only continuous variables have flows", base.span)
            self.check_lvalue_index(target, v, table, where="flow")
            key = _lvalue_key(target)
            if key in flowed:
                self.error(f"mode '{m.name}' gives '{key}' two flows", fl.span)
            flowed[key] = fl.span
        if m.invariant is not None:
            self.check_expr(m.invariant, table, where="invariant", want=BOOL)

    def check_lvalue_index(self, target: ir.LValue, v: ir.Variable, table, where: str) -> None:
        if isinstance(target, E.Index):
            if v.size is None:
                self.error(f"'{v.name}' is not an array", target.span)
            self.check_expr(target.index, table, where=where, want=NUM)
            self.check_constant_index(v, target.index, target.span)
        elif v.size is not None:
            self.error(f"'{v.name}' is an array: write {v.name}[i]", target.span)

    def check_constant_index(self, v: ir.Variable, index: E.Expr, span) -> None:
        size = self.constant(v.size) if v.size is not None else None
        i = self.constant(index)
        if isinstance(size, (int, float)) and isinstance(i, (int, float)) and not isinstance(i, bool):
            if i != int(i) or not 0 <= i < size:
                self.error(f"index {i} out of bounds for '{v.name}' (size {int(size)}, indices 0..{int(size) - 1})", span)

    def check_edge(self, a: ir.Automaton, e: ir.Edge, modes, table) -> None:
        for end, name, span in (("source", e.source, e.source_span), ("target", e.target, e.target_span)):
            if name not in modes:
                self.unknown(f"{end} mode", name, modes, span or e.span)
        local = dict(table)
        for s in e.selects:
            self.check_expr(s.lo, table, where="constant", want=NUM)
            self.check_expr(s.hi, table, where="constant", want=NUM)
            self.require_static(s.lo, table, f"the range of '{s.var}'")
            self.require_static(s.hi, table, f"the range of '{s.var}'")
            if s.var in local and local[s.var].kind == SELECT:
                self.error(f"edge selects '{s.var}' twice", s.span)
            elif s.var in local:
                self.error(f"select variable '{s.var}' hides the {local[s.var].kind} declared{_where(local[s.var].span)}", s.span)
            local[s.var] = Entry(SELECT, NUM, s.span)
        if e.guard is not None:
            self.check_expr(e.guard, local, where="guard", want=BOOL)
        if e.sync is not None:
            self.check_sync(e.sync, local)
        assigned: set[str] = set()
        for r in e.resets:
            self.check_assign(r, local, assigned)
        if e.priority is not None:
            self.check_expr(e.priority, local, where="priority", want=NUM)

    def check_sync(self, s: ir.Sync, table) -> None:
        ch = self.channels.get(s.channel)
        if ch is None:
            kinds = {name: entry.kind for name, entry in table.items()}
            if s.channel in kinds:
                self.error(f"'{s.channel}' is a {kinds[s.channel]}, not a channel", s.span)
            else:
                self.unknown("channel", s.channel, self.channels, s.span)
            return
        self.syncs.setdefault(s.channel, {"!": [], "?": []})[s.direction].append(s.span)
        if ch.size is not None and s.index is None:
            self.error(f"channel '{ch.name}' is an array: write {ch.name}[i]{s.direction}", s.span)
        elif ch.size is None and s.index is not None:
            self.error(f"channel '{ch.name}' is not an array", s.index.span)
        if s.index is not None:
            self.check_expr(s.index, table, where="sync", want=NUM)
            size, i = self.constant(ch.size), self.constant(s.index)
            if isinstance(size, (int, float)) and isinstance(i, (int, float)) and not 0 <= i < size:
                self.error(f"index {i} out of bounds for channel '{ch.name}' (size {int(size)})", s.index.span)

    def check_assign(self, r: ir.Assign, table, assigned: set[str]) -> None:
        target = r.target
        base = target.base if isinstance(target, E.Index) else target
        if not isinstance(base, E.Name):
            self.error("the left side of ':=' is a variable or an array element", r.span)
            return
        entry = table.get(base.id)
        if entry is None:
            self.unknown("variable", base.id, [n for n, e in table.items() if e.kind in (LOCAL, SHARED)], base.span)
            return
        if entry.kind in _READ_ONLY:
            self.error(f"cannot assign to {entry.kind} '{base.id}'", base.span)
            return
        v = entry.var
        self.check_lvalue_index(target, v, table, where="reset")
        key = _lvalue_key(target)
        if key in assigned:
            self.error(f"'{key}' is assigned twice on one edge", r.span)
        assigned.add(key)
        self.check_expr(r.value, table, where="reset", want=_vtype(v))

    def check_reachability(self, a: ir.Automaton, modes) -> None:
        initial = next((m for m in a.modes if m.initial), None)
        if initial is None:
            return
        graph = nx.DiGraph()
        graph.add_nodes_from(modes)
        graph.add_edges_from((e.source, e.target) for e in a.edges if e.source in modes and e.target in modes)
        reach = nx.descendants(graph, initial.name) | {initial.name}
        for m in a.modes:
            if m.name not in reach:
                self.warn(f"mode '{m.name}' of '{a.name}' is unreachable from initial mode '{initial.name}'", m.span)

    # ---- system
    def check_system(self) -> None:
        system = self.model.system
        if system is None:
            if self.model.automata:
                self.warn("the model has no 'system' block: nothing is instantiated", self.model.automata[0].span)
            return
        table = dict(self.globals)
        for inst in system.instances:
            a = self.templates.get(inst.template)
            if a is None:
                self.unknown("automaton", inst.template, self.templates, inst.span)
            else:
                self.check_instance(inst, a)
            if inst.name in table:
                self.error(f"'{inst.name}' is already declared as a {table[inst.name].kind}{_where(table[inst.name].span)}", inst.span)
            else:
                table[inst.name] = Entry(INSTANCE, ANY, inst.span, instance=inst)
        if not system.instances:
            self.error("the system instantiates no automaton", system.span)
        if system.goal is not None:
            self.check_expr(system.goal, table, where="goal", want=BOOL)
        seen = {}
        for p in system.properties:
            if p.name in seen:
                self.error(f"property '{p.name}' is already declared{_where(seen[p.name].span)}", p.span)
            seen[p.name] = p
            self.check_expr(p.expr, table, where="property", want=BOOL)

    def check_instance(self, inst: ir.Instance, a: ir.Automaton) -> None:
        params = {p.name: p for p in a.params}
        given: set[str] = set()
        positional = [arg for arg in inst.args if arg.name is None]
        named = [arg for arg in inst.args if arg.name is not None]
        if inst.count is not None:
            self.check_size(inst.count, f"instance array '{inst.name}'", self.globals)
        index_param = next((p for p in a.params if p.lo is not None), None) if inst.count is not None else None
        free = [p for p in a.params if p is not index_param]
        if len(positional) > len(free):
            self.error(f"'{a.name}' takes {len(free)} argument(s) here, {len(positional)} given", inst.span)
        for p, arg in zip(free, positional):
            given.add(p.name)
            self.check_expr(arg.value, self.globals, where="constant")
        for arg in named:
            if arg.name not in params:
                self.unknown(f"parameter of '{a.name}'", arg.name, params, arg.span)
                continue
            if arg.name in given:
                self.error(f"parameter '{arg.name}' is given twice", arg.span)
            given.add(arg.name)
            self.check_expr(arg.value, self.globals, where="constant")
        for p in a.params:
            if p.name in given or p.default is not None or p is index_param:
                continue
            if inst.count is None and p.lo is not None:
                self.error(f"'{inst.name}' must give '{p.name}' (in {_text(p.lo)}..{_text(p.hi)}), or be an array '{a.name}[n]'", inst.span)
            else:
                self.error(f"'{inst.name}' must give parameter '{p.name}' of '{a.name}'", inst.span)

    # ---- channels and unused names
    def check_channel_use(self) -> None:
        for name, ch in self.channels.items():
            use = self.syncs.get(name, {"!": [], "?": []})
            if use["!"] and not use["?"]:
                self.warn(f"channel '{name}' has senders but no receivers", ch.span)
            elif use["?"] and not use["!"]:
                self.warn(f"channel '{name}' has receivers but no senders", ch.span)
            elif not use["!"]:
                self.warn(f"channel '{name}' is never used", ch.span)

    def check_unused(self) -> None:
        variables = list(self.model.shared) + [v for a in self.model.automata for v in a.variables]
        for v in variables:
            if id(v) not in self.reads:
                where = "shared variable" if v.shared else "variable"
                self.warn(f"{where} '{v.name}' is never read", v.span)

    # ---- expressions
    def check_expr(self, e: E.Expr, table, where: str, want: str | None = None) -> str:
        t = self.type_of(e, table, where)
        if want is not None and t != ANY and t != want:
            role = {"guard": "a guard", "invariant": "an invariant", "goal": "the goal", "property": "a property",
                    "flow": "a flow", "priority": "a priority"}.get(where, "this value")
            self.error(f"{role} must be a {want}, but this is a {t}", e.span)
        return t

    def type_of(self, e: E.Expr, table, where: str) -> str:
        match e:
            case E.Num():
                return NUM
            case E.BoolLit():
                return BOOL
            case E.Name(ident):
                if ident in E.CONSTANTS:
                    return NUM
                entry = table.get(ident)
                if entry is None:
                    if ident in self.functions or ident in E.MATH_FUNCTIONS:
                        self.error(f"'{ident}' is a function: call it as {ident}(...)", e.span)
                    elif ident in self.templates:
                        self.error(f"'{ident}' is an automaton, not a value", e.span)
                    else:
                        self.unknown("name", ident, [n for n in table] + sorted(E.CONSTANTS), e.span)
                    return ANY
                if entry.kind == INSTANCE:
                    self.error(f"'{ident}' is an instance: read its variables as {ident}.x or its modes as {ident}.Mode", e.span)
                    return ANY
                if entry.var is not None:
                    self.reads.add(id(entry.var))
                    if entry.var.size is not None:
                        self.error(f"'{ident}' is an array: index it, {ident}[i]", e.span)
                return entry.type
            case E.Index(base, idx):
                self.check_expr(idx, table, where, want=NUM)
                if isinstance(base, E.Name):
                    entry = table.get(base.id)
                    if entry is not None and entry.var is not None:
                        self.reads.add(id(entry.var))
                        if entry.var.size is None:
                            self.error(f"'{base.id}' is not an array", e.span)
                        else:
                            self.check_constant_index(entry.var, idx, e.span)
                        return entry.type
                    if entry is not None and entry.kind == INSTANCE:
                        if entry.instance.count is None:
                            self.error(f"instance '{base.id}' is not an array", e.span)
                        return ANY
                    if entry is None and base.id not in E.CONSTANTS:
                        self.unknown("name", base.id, table, base.span)
                        return ANY
                self.error("only arrays can be indexed", e.span)
                return ANY
            case E.Member(base, field):
                return self.type_of_member(e, table, where)
            case E.Call(func, args):
                return self.type_of_call(e, table, where)
            case E.Unary("-", operand):
                self.check_expr(operand, table, where, want=NUM)
                return NUM
            case E.Unary("not", operand):
                self.check_expr(operand, table, where, want=BOOL)
                return BOOL
            case E.Binary(op, left, right) if op in E.LOGICAL:
                self.check_operand(left, table, where, BOOL, op)
                self.check_operand(right, table, where, BOOL, op)
                return BOOL
            case E.Binary(op, left, right) if op in ("==", "!="):
                lt = self.type_of(left, table, where)
                rt = self.type_of(right, table, where)
                if ANY not in (lt, rt) and lt != rt:
                    self.error(f"'{op}' compares a {lt} with a {rt}", e.span)
                return BOOL
            case E.Binary(op, left, right) if op in E.COMPARISON:
                self.check_operand(left, table, where, NUM, op)
                self.check_operand(right, table, where, NUM, op)
                return BOOL
            case E.Binary(op, left, right):
                self.check_operand(left, table, where, NUM, op)
                self.check_operand(right, table, where, NUM, op)
                return NUM
            case E.Cond(test, then, other):
                self.check_expr(test, table, where, want=BOOL)
                a, b = self.type_of(then, table, where), self.type_of(other, table, where)
                if ANY not in (a, b) and a != b:
                    self.error(f"the branches of 'if' differ: a {a} and a {b}", e.span)
                return a if a != ANY else b
            case E.Quant(kind, var, lo, hi, body):
                self.check_expr(lo, table, where, want=NUM)
                self.check_expr(hi, table, where, want=NUM)
                inner = dict(table)
                inner[var] = Entry(BOUND, NUM, e.span)
                self.check_expr(body, inner, where, want=BOOL if kind in ("forall", "exists", "count") else NUM)
                return BOOL if kind in ("forall", "exists") else NUM
            case E.ArrayLit():
                self.error("an array literal {...} is only allowed as an array's initial value", e.span)
                return ANY
        return ANY

    def check_operand(self, e, table, where, want, op) -> None:
        t = self.type_of(e, table, where)
        if t != ANY and t != want:
            self.error(f"'{op}' needs a {want} operand, but this is a {t}", e.span)

    def type_of_member(self, e: E.Member, table, where: str) -> str:
        base = e.base
        if where not in ("goal", "property"):
            self.error("instance members (a.x, a.Mode) can only be read in the system's goal and properties", e.span)
            return ANY
        name = base.base if isinstance(base, E.Index) else base
        if not isinstance(name, E.Name) or name.id not in table or table[name.id].kind != INSTANCE:
            self.error("'.' reads a member of an instance: inst.x or insts[i].Mode", e.span)
            return ANY
        inst = table[name.id].instance
        if isinstance(base, E.Index):
            self.check_expr(base.index, table, where, want=NUM)
            if inst.count is None:
                self.error(f"instance '{inst.name}' is not an array", base.span)
        elif inst.count is not None:
            self.error(f"'{inst.name}' is an array of instances: write {inst.name}[i].{e.name}", e.span)
        a = self.templates.get(inst.template)
        if a is None:
            return ANY
        if any(m.name == e.name for m in a.modes):
            return BOOL
        for v in a.variables:
            if v.name == e.name:
                self.reads.add(id(v))
                return _vtype(v)
        choices = [m.name for m in a.modes] + [v.name for v in a.variables]
        self.unknown(f"mode or variable of '{a.name}'", e.name, choices, e.span)
        return ANY

    def type_of_call(self, e: E.Call, table, where: str) -> str:
        func, args = e.func, e.args
        if func in E.MATH_FUNCTIONS or func in E.RANDOM_FUNCTIONS:
            lo, hi = E.MATH_FUNCTIONS.get(func) or E.RANDOM_FUNCTIONS[func]
            if len(args) < lo or (hi is not None and len(args) > hi):
                want = f"{lo}" if lo == hi else (f"at least {lo}" if hi is None else f"{lo} to {hi}")
                self.error(f"'{func}' takes {want} argument(s), {len(args)} given", e.span)
            if func in E.RANDOM_FUNCTIONS and where not in ("init", "reset"):
                self.error(f"random draw '{func}' is only allowed in initial values and resets, not in a {where}", e.span)
            for a in args:
                self.check_expr(a, table, where, want=NUM)
            return NUM
        f = self.functions.get(func)
        if f is None:
            self.unknown("function", func, list(self.functions) + list(E.MATH_FUNCTIONS) + list(E.RANDOM_FUNCTIONS), e.span)
            for a in args:
                self.type_of(a, table, where)
            return ANY
        if len(args) != len(f.params):
            self.error(f"'{func}' takes {len(f.params)} argument(s), {len(args)} given", e.span)
        for a in args:
            self.type_of(a, table, where)
        return self.function_type(f)

    def function_type(self, f: ir.Function) -> str:
        local = dict(self.globals)
        for p in f.params:
            local[p] = Entry(FUNPARAM, ANY, f.span)
        saved = self.findings
        self.findings = []
        try:
            return self.type_of(f.body, local, "function")
        finally:
            self.findings = saved


def _lvalue_key(target: ir.LValue) -> str:
    from hyauto.lang.printer import format_expr

    return format_expr(target)


def _text(e: E.Expr | None) -> str:
    from hyauto.lang.printer import format_expr

    return format_expr(e) if e is not None else "?"


def check_model(model: ir.Model) -> list[HyautoError]:
    """Every error and warning found in ``model``."""
    return Checker(model).run()
