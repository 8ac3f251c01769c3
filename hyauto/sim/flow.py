"""Continuous evolution between discrete steps: where the state is at time t, and when
the next guard may fire or an invariant be left.

* :class:`Kinematics` keeps, per valuation entry, its class (const, rate, linear, ode)
  and a reference point: rate and linear entries are known in closed form at any time.
  A component keeps its reference until it is *refreshed* (it moved, read a changed
  shared variable, or one of its crossings was handled), so the crossing times of
  untouched components stay valid from one flow to the next.
* Per component, the earliest **closed-form** crossing (guard) or exit (invariant) time.
* A :class:`Phase` integrates the ``ode`` entries with a scipy ``OdeSolver`` (the
  solvers of ``solve_ivp``), evaluates the **numeric** atoms of every family as numpy
  arrays after each step, locates their crossings with ``brentq`` on the dense output,
  and reports the earliest event.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.integrate

from hyauto.errors import HyautoError
from hyauto.network import Env, Network
from hyauto.sim import analysis as A
from hyauto.sim import events as X
from hyauto.sim.family import CAtom, CCondition, CGuard, CMode, Family, evaluate, scalar

CONST, RATE, LINEAR, ODE = 0, 1, 2, 3
INF = np.inf

METHODS = {"RK45": "RK45", "RK23": "RK23", "DOP853": "DOP853", "Radau": "Radau", "BDF": "BDF", "LSODA": "LSODA"}


def solver_class(method: str):
    if method not in METHODS:
        raise HyautoError(f"unknown integration method '{method}' (methods: {', '.join(METHODS)})")
    return getattr(scipy.integrate, METHODS[method])


class Kinematics:
    """Closed forms of the rate and linear entries: x(t) = x_ref + d_ref·E(α, t - t_ref)."""

    def __init__(self, n: int):
        self.cls = np.zeros(n, dtype=np.int8)
        self.xref = np.zeros(n)
        self.tref = np.zeros(n)
        self.dref = np.zeros(n)
        self.alpha = np.zeros(n)
        self._index = None

    def set(self, pos: np.ndarray, cls, t: float = 0.0, x=0.0, d=0.0, alpha=0.0) -> None:
        self.cls[pos] = cls
        self.xref[pos] = x
        self.tref[pos] = t
        self.dref[pos] = d
        self.alpha[pos] = alpha
        self._index = None

    def index(self):
        """Entries by class: (rate, linear, ode, rate or linear)."""
        if self._index is None:
            r, lin = np.flatnonzero(self.cls == RATE), np.flatnonzero(self.cls == LINEAR)
            self._index = (r, lin, np.flatnonzero(self.cls == ODE), np.sort(np.concatenate([r, lin])))
            self._gathered = (self.xref[r], self.dref[r], self.tref[r],
                              self.xref[lin], self.dref[lin], self.tref[lin], self.alpha[lin])
        return self._index

    def fill(self, t: float, v: np.ndarray) -> None:
        """Write the closed-form entries at time ``t`` into ``v``."""
        r, lin, _, _ = self.index()
        xr, dr, tr, xl, dl, tl, al = self._gathered
        if len(r):
            v[r] = xr + dr * (t - tr)
        if len(lin):
            v[lin] = xl + dl * np.expm1(al * (t - tl)) / al

    def fill_grid(self, ts: np.ndarray, base: np.ndarray) -> np.ndarray:
        """The valuation at each time of ``ts``: a (len(ts), n) array."""
        out = np.tile(base, (len(ts), 1))
        r, lin, _, _ = self.index()
        if len(r):
            out[:, r] = self.xref[r] + self.dref[r] * (ts[:, None] - self.tref[r])
        if len(lin):
            a = self.alpha[lin]
            out[:, lin] = self.xref[lin] + self.dref[lin] * np.expm1(a * (ts[:, None] - self.tref[lin])) / a
        return out

    def rates(self, t: float, v: np.ndarray) -> np.ndarray:
        """``v`` with every closed-form entry replaced by its rate at ``t``."""
        w = v.copy()
        r, lin, _, _ = self.index()
        w[r] = self.dref[r]
        if len(lin):
            w[lin] = self.dref[lin] * np.exp(self.alpha[lin] * (t - self.tref[lin]))
        return w


@dataclass
class Hit:
    """What the closed-form table knows about one component's next crossing."""

    t: float = INF
    kind: str = ""  # guard | invariant
    guard: CGuard | None = None
    binding: int = 0
    atom: int = 0


@dataclass
class Crossing:
    t: float
    v: np.ndarray
    candidates: list[int] | None  # components whose moves to look for (None: all)
    exits: list[tuple[int, int]] = field(default_factory=list)  # (component, invariant atom) about to be left
    timeout: bool = False
    path: str = ""  # closed | numeric
    g: list = field(default_factory=list)  # the numeric blocks' values at t


@dataclass
class NumBlock:
    """The numeric atoms of one (family, mode) group, evaluated together."""

    fam: Family
    fam_index: int
    members: np.ndarray
    comps: np.ndarray
    guard: CGuard | None  # None for the invariant
    atom_index: int
    atom: CAtom
    mask: np.ndarray  # (B, G): where the atom matters
    eps: np.ndarray | None  # (B, G) invariant slack


@dataclass
class FlowBlock:
    fam: Family
    members: np.ndarray
    getter: object
    slots: np.ndarray  # indices into the integrated vector
    env: object


class Engine:
    """Everything about continuous time that outlives one flow: references and crossing tables."""

    def __init__(self, net: Network, fams: list[Family], fam_of: np.ndarray, local_of: np.ndarray, exact: bool,
                 v0: np.ndarray):
        self.net = net
        self.fams = fams
        self.fam_of = fam_of
        self.local_of = local_of
        self.exact = exact
        n = net.size
        self.kin = Kinematics(n)
        self.guard_hit = [Hit() for _ in net.components]
        self.exit_hit = [Hit() for _ in net.components]
        self.next_t = np.full(len(net.components), INF)
        self.violated = np.zeros(len(net.components), dtype=bool)
        # whether some mode has numeric atoms or integrated flows (else a flow needs no groups)
        self.numeric_modes = any(
            any(cf.row is None or cf.plan.kind == A.ODE or not exact for cf in cm.flows)
            or any(a.atom.path == A.NUMERIC for cg in cm.guards if cg.cond is not None for a in cg.cond.atoms)
            or (cm.invariant is not None and any(a.atom.path == A.NUMERIC for a in cm.invariant.atoms))
            for fam in fams for cm in fam.modes)
        self.stats = {"closed events": 0, "numeric events": 0, "flows": 0, "integrated flows": 0, "solver steps": 0}
        for slot in net.shared.values():
            pos = np.arange(slot.start, slot.stop)
            if slot.var.kind == "clock":
                self.kin.set(pos, RATE if exact else ODE, 0.0, v0[pos], 1.0)
        for name in A.moving_shared(net.model):
            slot = net.shared[name]
            if slot.var.kind != "clock":
                self.kin.set(np.arange(slot.start, slot.stop), ODE)

    # -- groups

    def groups(self, comps, modes) -> dict[tuple[int, int], np.ndarray]:
        """``comps`` split by (family, mode): local member indices."""
        comps = np.asarray(comps, dtype=int)
        if len(comps) == 1:
            c = int(comps[0])
            return {(int(self.fam_of[c]), modes[c]): self.local_of[comps]}
        mode_of = np.asarray(modes, dtype=int)[comps]
        keys = self.fam_of[comps] * (int(mode_of.max(initial=0)) + 1) + mode_of
        order = np.argsort(keys, kind="stable")
        _, starts = np.unique(keys[order], return_index=True)
        out = {}
        for chunk in np.split(order, starts[1:]):
            first = int(comps[chunk[0]])
            out[(int(self.fam_of[first]), modes[first])] = self.local_of[comps[chunk]]
        return out

    # -- refreshing

    def refresh(self, comps, t: float, v: np.ndarray, modes, entry: bool = True) -> None:
        """Re-reference ``comps`` at (t, v) and recompute their closed-form crossing times.

        ``entry``: the components (may) have moved or entered their modes: re-reference
        their flows and check their invariants; otherwise only time passed.
        """
        groups = self.groups(comps, modes)
        if entry:  # after a crossing only, the flows and their references stand
            for (f, m), members in groups.items():
                self._flows(self.fams[f], self.fams[f].modes[m], members, t, v, modes)
        w = self.kin.rates(t, v)
        for (f, m), members in groups.items():
            self._crossings(self.fams[f], self.fams[f].modes[m], members, t, v, w, entry)

    def _flows(self, fam: Family, cm: CMode, members, t, v, modes) -> None:
        kin = self.kin
        cols = fam.cols[:, members]
        if cols.size:
            kin.set(cols.ravel(), CONST)
        for name in fam.arrays:
            r, size = fam.arrays[name]
            starts = fam.starts[r, members]
            kin.set((starts[:, None] + np.arange(size)).ravel(), CONST)
        for name in fam.clocks:
            if name in fam.rows:
                pos = cols[fam.rows[name]]
            else:
                r, size = fam.arrays[name]
                pos = (fam.starts[r, members][:, None] + np.arange(size)).ravel()
            kin.set(pos, RATE if self.exact else ODE, t, v[pos], 1.0)
        for cf in cm.flows:
            if cf.row is None:
                for mem in members:
                    c = int(fam.comps[mem])
                    target = fam.net.components[c].flows[cm.plan.index][cf.index][0]
                    kin.set(np.array([int(target(Env(v, modes, (), None, c)))]), ODE)
                continue
            pos = cols[cf.row]
            if cf.plan.kind == A.ODE or not self.exact:
                kin.set(pos, ODE)
                continue
            d = evaluate(fam, cf.rhs, members, v)[0]
            if cf.plan.kind == A.RATE:
                kin.set(pos, RATE, t, v[pos], d)
                continue
            u = v.copy()
            u[pos] = 1.0
            alpha = evaluate(fam, cf.deriv, members, u)[0]
            lin = alpha != 0
            kin.set(pos[~lin], RATE, t, v[pos[~lin]], d[~lin])
            kin.set(pos[lin], LINEAR, t, v[pos[lin]], d[lin], alpha[lin])

    def _crossings(self, fam: Family, cm: CMode, members, t, v, w, entry: bool) -> None:
        comps = fam.comps[members]
        best_g = [Hit() for _ in members]
        best_i = [Hit() for _ in members]
        violated = np.zeros(len(members), dtype=bool)
        one = len(members) == 1
        for cg in cm.guards:
            if cg.cond is None or not cg.watch or not cg.closed:
                continue
            if one and len(cg.bindings) == 1:
                hit = self._guard1(fam, cg, int(members[0]), t, v, w)
                if hit.t < best_g[0].t:
                    best_g[0] = hit
            else:
                self._guard(fam, cg, members, t, v, w, best_g)
        if cm.invariant is not None and (entry or cm.invariant.closed):
            if one:
                best_i[0], violated[0] = self._invariant1(fam, cm.invariant, int(members[0]), t, v, w)
            else:
                violated = self._invariant(fam, cm.invariant, members, t, v, w, best_i)
        for g, c in enumerate(comps):
            self.guard_hit[c], self.exit_hit[c] = best_g[g], best_i[g]
            self.next_t[c] = min(best_g[g].t, best_i[g].t)
            if entry:
                self.violated[c] = violated[g]

    def _guard(self, fam: Family, cg: CGuard, members, t, v, w, best: list[Hit]) -> None:
        shape = (len(cg.bindings), len(members))
        leaf, times = {}, {}
        for i, ca in enumerate(cg.cond.atoms):
            path = ca.atom.path
            if path in (A.CONST, A.EQUALITY):
                lhs = evaluate(fam, ca.lhs, members, v, cg)
                rhs = evaluate(fam, ca.rhs, members, v, cg)
                leaf[i] = X.compare(ca.atom.op, lhs, rhs).astype(np.int8)
                continue
            leaf[i] = np.full(shape, 2, dtype=np.int8)
            if path == A.CLOSED:
                g0, rate, alpha = self._closed(fam, ca, members, v, w, cg)
                times[i] = X.rise_time(g0, rate, alpha)
        for i, alive in X.open_atoms(cg.cond.cond.tree, leaf, shape).items():
            if i in times:
                self._keep(best, "guard", cg, i, np.where(alive, times[i], INF), t)

    def _invariant(self, fam: Family, cond: CCondition, members, t, v, w, best: list[Hit]) -> np.ndarray:
        """Exit times into ``best``; return where the invariant does not hold now."""
        shape = (1, len(members))
        leaf, times, now = {}, {}, {}
        for i, ca in enumerate(cond.atoms):
            lhs = evaluate(fam, ca.lhs, members, v)
            rhs = evaluate(fam, ca.rhs, members, v)
            if ca.atom.path in (A.CONST, A.EQUALITY):
                leaf[i] = now[i] = X.compare(ca.atom.op, lhs, rhs).astype(np.int8)
                continue
            h0 = ca.atom.side * (lhs - rhs) + X.slack(lhs, rhs)
            now[i] = (h0 > 0).astype(np.int8)
            leaf[i] = np.where(h0 > 0, 2, 0).astype(np.int8)
            if ca.atom.path == A.CLOSED:
                _, rate, alpha = self._closed(fam, ca, members, v, w, None, lhs - rhs)
                times[i] = X.fall_time(h0, rate, alpha)
        for i, alive in X.open_atoms(cond.cond.tree, leaf, shape).items():
            if i in times:
                self._keep(best, "invariant", None, i, np.where(alive, times[i], INF), t)
        return ~X.truth(cond.cond.tree, now, shape)[0]

    # one component, one binding: the same in Python floats

    def _closed1(self, fam: Family, ca: CAtom, env, v, w, phi: float) -> tuple[float, float, float]:
        env.v = w
        rate = ca.atom.side * float(ca.deriv(env))
        env.v = v
        alpha = 0.0 if ca.atom.linear is None else float(self.kin.alpha[env.cols[fam.rows[ca.atom.linear]]])
        return ca.atom.side * phi, rate, alpha

    def _guard1(self, fam: Family, cg: CGuard, member: int, t, v, w) -> Hit:
        binding = tuple(int(x) for x in cg.bindings[0])
        env = fam.env1(member, v, binding)
        leaf, times = {}, {}
        for i, ca in enumerate(cg.cond.atoms):
            path = ca.atom.path
            if path in (A.CONST, A.EQUALITY):
                leaf[i] = int(bool(X.compare(ca.atom.op, ca.lhs(env), ca.rhs(env))))
                continue
            leaf[i] = 2
            if path == A.CLOSED:
                phi = float(ca.lhs(env)) - float(ca.rhs(env))
                times[i] = X.rise_time1(*self._closed1(fam, ca, env, v, w, phi))
        best = Hit()
        for i in X.open_atoms1(cg.cond.cond.tree, leaf):
            if i in times and t + times[i] < best.t:
                best = Hit(t + times[i], "guard", cg, 0, i)
        return best

    def _invariant1(self, fam: Family, cond: CCondition, member: int, t, v, w) -> tuple[Hit, bool]:
        env = fam.env1(member, v)
        leaf, times, now = {}, {}, {}
        for i, ca in enumerate(cond.atoms):
            lhs, rhs = float(ca.lhs(env)), float(ca.rhs(env))
            if ca.atom.path in (A.CONST, A.EQUALITY):
                leaf[i] = now[i] = int(bool(X.compare(ca.atom.op, lhs, rhs)))
                continue
            h0 = ca.atom.side * (lhs - rhs) + X.slack1(lhs, rhs)
            now[i] = int(h0 > 0)
            leaf[i] = 2 if h0 > 0 else 0
            if ca.atom.path == A.CLOSED:
                _, rate, alpha = self._closed1(fam, ca, env, v, w, lhs - rhs)
                times[i] = X.fall_time1(h0, rate, alpha)
        best = Hit()
        for i in X.open_atoms1(cond.cond.tree, leaf):
            if i in times and t + times[i] < best.t:
                best = Hit(t + times[i], "invariant", None, 0, i)
        return best, X.status1(cond.cond.tree, now) != 1

    def _closed(self, fam: Family, ca: CAtom, members, v, w, cg, phi=None):
        side = ca.atom.side
        if phi is None:
            phi = evaluate(fam, ca.lhs, members, v, cg) - evaluate(fam, ca.rhs, members, v, cg)
        rate = side * evaluate(fam, ca.deriv, members, w, cg)
        if ca.atom.linear is None:
            alpha = np.zeros_like(rate)
        else:
            alpha = np.broadcast_to(self.kin.alpha[fam.cols[fam.rows[ca.atom.linear], members]], rate.shape)
        return side * phi, rate, alpha

    @staticmethod
    def _keep(best: list[Hit], kind: str, cg: CGuard | None, atom: int, tau: np.ndarray, t: float) -> None:
        if not np.isfinite(tau).any():
            return
        b = np.argmin(tau, axis=0)
        mins = tau[b, np.arange(tau.shape[1])]
        for g in np.flatnonzero(mins < INF):
            when = t + mins[g]
            if when < best[g].t:
                best[g] = Hit(when, kind, cg, int(b[g]), atom)

    # -- shared clocks written by a reset

    def rebase(self, pos: np.ndarray, t: float, v: np.ndarray) -> None:
        rate = pos[self.kin.cls[pos] == RATE]
        if len(rate):
            self.kin.set(rate, RATE, t, v[rate], self.kin.dref[rate])


class Phase:
    """One flow: from (t0, v0) in fixed modes until the next event or ``t_end``."""

    def __init__(self, eng: Engine, t0: float, v0: np.ndarray, modes, opts, sample):
        self.eng, self.net, self.opts = eng, eng.net, opts
        self.modes = modes
        self.base = v0.copy()
        self.sample = sample  # callback(ts: array, V: array) for trace rows
        self.t_lo = t0
        self.t_last = t0  # the last event: events never go back
        self.dense = None
        self.t_hi = t0
        self.found = False  # the earliest numeric crossing of (t_lo, t_hi], once searched
        self._memo = (None, None, None)  # the last state_at: (t, dense, v)
        eng.stats["flows"] += 1
        self.ode = eng.kin.index()[2]
        self.blocks: list[NumBlock] = []
        self.flows: list[FlowBlock] = []
        self.groups = eng.groups(np.arange(len(self.net.components)), modes) if eng.numeric_modes else {}
        self._numeric_blocks(v0)
        self.solver = None
        if len(self.ode):
            self._flow_blocks(v0)
            eng.stats["integrated flows"] += 1
            if t0 < opts.t_end:
                self.work = v0.copy()
                self.solver = opts.solver(self._rhs, t0, v0[self.ode], opts.t_end, rtol=opts.rtol, atol=opts.atol,
                                          max_step=opts.max_step)
        self.g_lo = self._numeric(v0)

    # -- set-up

    def _numeric_blocks(self, v) -> None:
        eng = self.eng
        for (f, m), members in self.groups.items():
            fam = eng.fams[f]
            cm = fam.modes[m]
            comps = fam.comps[members]
            for cg in cm.guards:
                if cg.cond is None or not cg.watch or not any(a.atom.path == A.NUMERIC for a in cg.cond.atoms):
                    continue
                shape = (len(cg.bindings), len(members))
                if not any(a.atom.path in (A.CONST, A.EQUALITY) for a in cg.cond.atoms):
                    everywhere = np.ones(shape, dtype=bool)
                    self.blocks.extend(NumBlock(fam, f, members, comps, cg, i, ca, everywhere, None)
                                       for i, ca in enumerate(cg.cond.atoms) if ca.atom.path == A.NUMERIC)
                    continue
                leaf = {}
                for i, ca in enumerate(cg.cond.atoms):
                    if ca.atom.path in (A.CONST, A.EQUALITY):
                        lhs = evaluate(fam, ca.lhs, members, v, cg)
                        rhs = evaluate(fam, ca.rhs, members, v, cg)
                        leaf[i] = X.compare(ca.atom.op, lhs, rhs).astype(np.int8)
                    else:
                        leaf[i] = np.full(shape, 2, dtype=np.int8)
                for i, alive in X.open_atoms(cg.cond.cond.tree, leaf, shape).items():
                    ca = cg.cond.atoms[i]
                    if ca.atom.path == A.NUMERIC and alive.any():
                        self.blocks.append(NumBlock(fam, f, members, comps, cg, i, ca, alive, None))
            cond = cm.invariant
            if cond is None or not any(a.atom.path == A.NUMERIC for a in cond.atoms):
                continue
            shape = (1, len(members))
            leaf, eps = {}, {}
            for i, ca in enumerate(cond.atoms):
                lhs = evaluate(fam, ca.lhs, members, v)
                rhs = evaluate(fam, ca.rhs, members, v)
                if ca.atom.path in (A.CONST, A.EQUALITY):
                    leaf[i] = X.compare(ca.atom.op, lhs, rhs).astype(np.int8)
                else:
                    eps[i] = X.slack(lhs, rhs)
                    h0 = ca.atom.side * (lhs - rhs) + eps[i]
                    leaf[i] = np.where(h0 > 0, 2, 0).astype(np.int8)
            for i, alive in X.open_atoms(cond.cond.tree, leaf, shape).items():
                ca = cond.atoms[i]
                if ca.atom.path == A.NUMERIC and alive.any():
                    self.blocks.append(NumBlock(fam, f, members, comps, None, i, ca, alive, eps[i]))

    def _flow_blocks(self, v) -> None:
        eng = self.eng
        index = {int(p): k for k, p in enumerate(self.ode)}
        owner: dict[int, int] = {}
        for (f, m), members in self.groups.items():
            fam = eng.fams[f]
            cm = fam.modes[m]
            for cf in cm.flows:
                if cf.row is not None:
                    if cf.plan.kind != A.ODE and eng.exact:
                        continue
                    positions = fam.cols[cf.row, members]
                else:
                    positions = np.array([
                        int(self.net.components[int(fam.comps[mem])].flows[m][cf.index][0](
                            Env(v, self.modes, (), None, int(fam.comps[mem]))))
                        for mem in members
                    ])
                for p, mem in zip(positions, members):
                    c = int(fam.comps[mem])
                    if int(p) in owner:
                        a, b = self.net.components[owner[int(p)]].name, self.net.components[c].name
                        raise HyautoError(f"'{self.net.names[p]}' has two flows at once: in {a} and in {b}", cf.plan.target.span)
                    owner[int(p)] = c
                slots = np.array([index[int(p)] for p in positions], dtype=int)
                self.flows.append(FlowBlock(fam, members, cf.rhs, slots, fam.env(members, v)))
        # integrated entries no flow writes: clocks (without closed forms) grow at rate 1,
        # shared variables that no component flows now stay constant
        self.base_rate = np.array([1.0 if self.net.kinds[int(p)] == "clock" and int(p) not in owner else 0.0
                                   for p in self.ode])

    # -- evaluation

    def _rhs(self, t, y):
        w = self.work
        w[self.ode] = y
        self.eng.kin.fill(t, w)
        dy = self.base_rate.copy()
        for fb in self.flows:
            if fb.env.scalar:  # one component: a Python float, no array round trip
                fb.env.v = w
                dy[fb.slots[0]] = fb.getter(fb.env)
            else:
                dy[fb.slots] = evaluate(fb.fam, fb.getter, fb.members, w, env=fb.env)[0]
        if not np.isfinite(dy).all():
            k = int(np.flatnonzero(~np.isfinite(dy))[0])
            raise SolverFailure(t, f"the flow of {self.net.names[self.ode[k]]} is {dy[k]}", int(self.ode[k]))
        return dy

    def state_at(self, t: float) -> np.ndarray:
        """The valuation at ``t`` (within the current step); do not modify it."""
        if t == self._memo[0] and self.dense is self._memo[1]:
            return self._memo[2]
        v = self.base.copy()
        self.eng.kin.fill(t, v)
        if self.dense is not None:
            v[self.ode] = self.dense(t)
        elif len(self.ode):
            v[self.ode] = self.solver.y if self.solver is not None else self.base[self.ode]
        self._memo = (t, self.dense, v)
        return v

    def _numeric(self, v) -> list[np.ndarray]:
        out = []
        for nb in self.blocks:
            lhs = evaluate(nb.fam, nb.atom.lhs, nb.members, v, nb.guard)
            rhs = evaluate(nb.fam, nb.atom.rhs, nb.members, v, nb.guard)
            g = nb.atom.atom.side * (lhs - rhs)
            out.append(g if nb.eps is None else g + nb.eps)
        return out

    def _scalar_g(self, nb: NumBlock, b: int, g: int):
        """g (or g + eps) of one entry of a numeric block as a function of time."""
        binding = tuple(int(x) for x in nb.guard.bindings[b]) if nb.guard is not None else ()
        env = nb.fam.env1(int(nb.members[g]), self.base, binding)
        lhs, rhs, side = nb.atom.lhs, nb.atom.rhs, nb.atom.atom.side
        eps = 0.0 if nb.eps is None else float(nb.eps[b, g])

        def f(t):
            env.v = self.state_at(t)
            return side * (float(lhs(env)) - float(rhs(env))) + eps

        return f

    def holds(self, fam: Family, member: int, ca: CAtom, binding: tuple):
        """Whether the atom holds at time t (the network's own comparison of lhs and rhs)."""
        env = fam.env1(member, self.base, binding)

        def check(t):
            env.v = self.state_at(t)
            return bool(X.compare(ca.atom.op, ca.lhs(env), ca.rhs(env)))

        return check

    # -- stepping

    def _advance(self) -> bool:
        """Take one step; False at t_end."""
        opts = self.opts
        if self.t_hi >= opts.t_end:
            return False
        if self.solver is not None:
            message = self.solver.step()
            if self.solver.status == "failed":
                raise SolverFailure(self.t_hi, message or "step failed")
            self.eng.stats["solver steps"] += 1
            self.dense = self.solver.dense_output()
            self.t_hi = self.solver.t
            if not np.all(np.isfinite(self.solver.y)):
                raise SolverFailure(self.t_hi, "the state is not finite")
        else:
            closed = float(self.eng.next_t.min())
            horizon = min(closed if closed > self.t_lo else INF, opts.t_end)
            self.t_hi = min(self.t_lo + (opts.max_step if self.blocks else INF), horizon)
        self.g_hi = self._numeric(self.state_at(self.t_hi)) if self.blocks else []
        return True

    def _sample_to(self, t: float) -> None:
        self.sample(self, t)

    def states(self, ts: np.ndarray) -> np.ndarray:
        """The valuations at the times ``ts`` (within the current step): a (len(ts), n) array."""
        out = self.eng.kin.fill_grid(ts, self.base)
        if len(self.ode) and self.dense is not None:
            out[:, self.ode] = self.dense(ts).T
        return out

    def next_event(self) -> Crossing:
        eng = self.eng
        while True:
            closed = float(eng.next_t.min()) if len(eng.next_t) else INF
            if self.t_lo < self.t_hi:
                if closed <= self.t_hi and self.found is False:
                    # a closed-form event inside the step: look for numeric crossings before it only
                    t_c = max(closed, self.t_lo)
                    g_c = self._numeric(self.state_at(t_c)) if self.blocks else []
                    found = self._numeric_crossing(t_c, g_c)
                    if found is None:
                        return self._closed_event(closed)
                    return self._numeric_event(found)
                if self.found is False:
                    self.found = self._numeric_crossing(self.t_hi, self.g_hi)
                found = self.found
                if closed <= self.t_hi and (found is None or closed <= found[0]):
                    return self._closed_event(closed)
                if found is not None:
                    return self._numeric_event(found)
                self._sample_to(self.t_hi)
                self.t_lo, self.g_lo, self.found = self.t_hi, self.g_hi, False
            elif closed <= self.t_lo:
                return self._closed_event(closed)
            if not self._advance():
                self._sample_to(self.opts.t_end)
                return Crossing(self.opts.t_end, self.state_at(self.opts.t_end), None, timeout=True)

    def _numeric_crossing(self, t_b: float, g_b: list[np.ndarray]):
        """The earliest numeric crossing in (t_lo, t_b] (``g_b``: the values at t_b):
        (t, block, binding, member), or None.

        Sign changes are located guards first, each kind in the order of their linearly
        interpolated times; once one is located, another is only located if it has already
        crossed at that root (an invariant on a guard's boundary is left just after it).
        """
        hits = []
        for k, nb in enumerate(self.blocks):
            lo, hi = self.g_lo[k], g_b[k]
            hit = nb.mask & ((lo < 0) & (hi >= 0) if nb.eps is None else (lo > 0) & (hi <= 0))
            for b, g in zip(*np.nonzero(hit)):
                a, z = lo[b, g], hi[b, g]
                hits.append((nb.eps is not None, a / (a - z) if a != z else 0.0, k, int(b), int(g)))
        if not hits:
            return None
        hits.sort()
        best = None
        for _, _, k, b, g in hits:
            f = self._scalar_g(self.blocks[k], b, g)
            if best is None:
                best = (X.locate(f, self.t_lo, t_b), k, b, g)
                continue
            crossed = f(best[0])
            if (crossed >= 0) if self.blocks[k].eps is None else (crossed <= 0):
                t = X.locate(f, self.t_lo, best[0])
                if t < best[0]:
                    best = (t, k, b, g)
        return best

    def _closed_event(self, t_c: float) -> Crossing:
        eng = self.eng
        eng.stats["closed events"] += 1
        c = int(np.argmin(eng.next_t))
        hit = eng.guard_hit[c] if eng.guard_hit[c].t <= eng.exit_hit[c].t else eng.exit_hit[c]
        t_n = t_c
        if hit.kind == "guard":
            fam = eng.fams[int(eng.fam_of[c])]
            member = int(eng.local_of[c])
            binding = tuple(int(x) for x in hit.guard.bindings[hit.binding])
            t_n = X.nudge(t_c, self.holds(fam, member, hit.guard.cond.atoms[hit.atom], binding))
            if t_n is None:
                t_n = X.nudge_limit(t_c)
        return self._event(max(t_n, self.t_last), "closed")

    def _numeric_event(self, found) -> Crossing:
        self.eng.stats["numeric events"] += 1
        t_r, k, b, g = found
        nb = self.blocks[k]
        if nb.eps is None:
            binding = tuple(int(x) for x in nb.guard.bindings[b])
            crossed = self.holds(nb.fam, int(nb.members[g]), nb.atom, binding)
        else:
            f = self._scalar_g(nb, b, g)
            crossed = lambda t: f(t) <= 0  # noqa: E731 - the exit is visible
        t_n = X.nudge(t_r, crossed)
        if t_n is None:
            t_n = X.nudge_limit(t_r)
        ev = self._event(max(t_n, self.t_last), "numeric")
        c = int(nb.comps[g])
        if ev.candidates is not None and c not in ev.candidates:
            ev.candidates = sorted({*ev.candidates, c})
        if nb.eps is not None and (c, nb.atom_index) not in ev.exits:
            ev.exits.append((c, nb.atom_index))
        if nb.guard is not None and nb.guard.binary_receiver:
            ev.candidates = None
        return ev

    def _event(self, t_n: float, path: str) -> Crossing:
        eng = self.eng
        self.t_last = t_n
        self._sample_to(t_n)
        v = self.state_at(t_n)
        cands = set(int(c) for c in np.flatnonzero(eng.next_t <= t_n))
        exits = [(c, eng.exit_hit[c].atom) for c in cands if eng.exit_hit[c].t <= t_n]
        everyone = False
        g_n = self._numeric(v) if self.blocks else []
        if self.blocks:
            for k, nb in enumerate(self.blocks):
                lo, hi = self.g_lo[k], g_n[k]
                hit = nb.mask & ((lo < 0) & (hi >= 0) if nb.eps is None else (lo > 0) & (hi <= 0))
                cols = np.flatnonzero(hit.any(axis=0))
                for g in cols:
                    c = int(nb.comps[g])
                    cands.add(c)
                    if nb.eps is not None:
                        exits.append((c, nb.atom_index))
                    elif nb.guard.binary_receiver:
                        everyone = True
        for c in list(cands):
            hit = eng.guard_hit[c]
            if hit.t <= t_n and hit.guard is not None and hit.guard.binary_receiver:
                everyone = True
        return Crossing(t_n, v, None if everyone else sorted(cands), exits, path=path, g=g_n)

    def resume(self, ev: Crossing) -> None:
        """Go on after an event where nothing fired: refresh the components concerned, and
        search the rest of the step from the event (its values there refine the sampling)."""
        comps = ev.candidates if ev.candidates is not None else range(len(self.net.components))
        self.eng.refresh(comps, ev.t, ev.v, self.modes, entry=False)
        self.t_lo = ev.t
        if self.t_hi < ev.t:
            self.t_hi = ev.t
        self.g_lo = ev.g
        self.found = False


class SolverFailure(Exception):
    """The integrator cannot go on at time ``t`` (``position``: the valuation entry at fault)."""

    def __init__(self, t: float, message: str, position: int | None = None):
        super().__init__(message)
        self.t = t
        self.message = message
        self.position = position
