"""What outlives one flow: closed-form references and the crossing table.

Per component the :class:`Engine` keeps the earliest **closed-form** crossing of a guard
(the instant it may start to hold) and exit of its invariant, computed when the component
is refreshed: after a discrete step that touched it, or when one of its crossings was
just handled.  It also says which components may have an enabled move
(:meth:`Engine.possible`), so that ``compose`` is asked about those only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyauto.errors import HyautoError
from hyauto.network import Env, Network
from hyauto.sim import analysis as A
from hyauto.sim import events as X
from hyauto.sim.family import CAtom, CCondition, CGuard, CMode, FamEnv, Family, evaluate
from hyauto.sim.kinematics import CONST, LINEAR, ODE, QUAD, RATE, Kinematics

INF = np.inf
POLY_STEP = 1.0  # the time offset of the differences giving a degree-2 atom's coefficients
# _sense1 solves up to this many bindings left one by one in Python floats, more as arrays
# (an explorer's lead and join: with 30 objects the floats cost 12 % less per refresh, with
# 80 about as much)
SENSE_LIMIT = 64
GROUPS_CACHE = 4096  # tuples of modes whose groups are remembered
# a group of at most this many members has its one-binding guards and its invariant
# evaluated member by member in Python floats (numpy's cost per operation is higher)
FEW_MEMBERS = 16
FEW_COMPONENTS = 64  # up to this many components are split into groups in Python (Engine.groups)


class Hit(NamedTuple):
    """What the closed-form table knows about one component's next crossing (a named
    tuple: several are made at every refresh, and none is ever changed)."""

    t: float = INF
    kind: str = ""  # guard | invariant
    guard: CGuard | None = None
    binding: int = 0
    atom: int = 0


NO_HIT = Hit()
_UNPLANNED = object()  # see Engine._repeat_reads


class Engine:
    """Everything about continuous time that outlives one flow: references and crossing tables."""

    def __init__(self, net: Network, fams: list[Family], fam_of: np.ndarray, local_of: np.ndarray, exact: bool,
                 v0: np.ndarray):
        self.net = net
        self.fams = fams
        self.fam_of = fam_of
        self.local_of = local_of
        self._fam_list, self._local_list = fam_of.tolist(), local_of.tolist()  # for groups
        self._alone = [np.array([m]) for m in self._local_list]  # a group of one component
        for a in self._alone:
            a.flags.writeable = False
        self.exact = exact
        n = net.size
        self.kin = Kinematics(n)
        self.guard_hit = [NO_HIT for _ in net.components]
        self.exit_hit = [NO_HIT for _ in net.components]
        self.next_t = np.full(len(net.components), INF)
        self.violated = np.zeros(len(net.components), dtype=bool)
        # per component refreshed in the valuation ``fresh_v`` (by identity): whether a move
        # may start now (see possible)
        self.maybe = np.ones(len(net.components), dtype=bool)
        self.open_edges: list[set[int]] = [set() for _ in net.components]  # see _crossings, edges_now
        self.crossing: list[dict[int, float]] = [{} for _ in net.components]
        self.fresh: set[int] = set()
        self.fresh_v: np.ndarray | None = None
        # whether some mode has numeric atoms or integrated flows (else a flow needs no groups)
        self.numeric_modes = any(
            any(cf.row is None or cf.plan.kind == A.ODE or not exact for cf in cm.flows)
            or any(a.atom.path == A.NUMERIC for cg in cm.guards if cg.cond is not None for a in cg.cond.atoms)
            or (cm.invariant is not None and any(a.atom.path == A.NUMERIC for a in cm.invariant.atoms))
            for fam in fams for cm in fam.modes)
        self.memo: dict[tuple, tuple] = {}  # see _eval
        self._all_groups: dict[tuple, dict] = {}  # see all_groups
        self._reads: dict[frozenset, set[int]] = {}  # see shared_reads
        self._stacked: dict[tuple, FamEnv] = {}  # see _stacked_env
        # per component, from its last refresh: its mode, each guard's (earliest crossing,
        # may hold now) and the invariant's (exit, violated); see refresh
        self.parts: list[tuple | None] = [None] * len(net.components)
        self._floor = -INF  # crossings due by this time are not kept (see refresh)
        self._w: np.ndarray | None = None  # the current refresh's rates (see _rates)
        self._mode_read: dict[tuple[int, int], tuple] = net.derived(("mode reads", exact), dict)  # see _mode_reads
        self._flow_plans: dict[tuple[int, int], tuple] = {}  # see _flows1
        self._repeats: dict[int, tuple] = {}  # per component: its last own refresh's relative results (see _repeated)
        self._repeat_plans: dict[tuple[int, int], tuple | None] = {}  # see _repeat_reads
        self._atom_plans: dict[int, tuple | None] = {}  # per condition (by id): see _plan1
        # per (family, mode): what its own refreshes read of the shared variables (see _repeat_names)
        self._repeat_name: dict[tuple[int, int], tuple | None] = net.derived(("repeat reads", exact), dict)
        # see _shared_memo: the valuation positions of the shared variables that only discrete
        # steps change (no flow writes them, and they are not clocks)
        moving = A.moving_shared(net.model)
        self.moving_shared = bool(moving)
        self.discrete_shared = np.array(sorted(i for name, slot in net.shared.items()
                                               if name not in moving and slot.var.kind != "clock"
                                               for i in range(slot.start, slot.stop)), dtype=np.int64)
        self._shared_atoms: dict[tuple, tuple] = {}
        self._shared_key: bytes | None = None
        self._shared_v: np.ndarray | None = None
        self.last_step: float | None = None  # the integrator's last step size
        self.shared_pos = np.zeros(n, dtype=bool)  # see rebase
        for slot in net.shared.values():
            self.shared_pos[slot.start:slot.stop] = True
        self.stats = {"closed events": 0, "numeric events": 0, "flows": 0, "integrated flows": 0, "solver steps": 0,
                      "repeated refreshes": 0}
        for slot in net.shared.values():
            pos = np.arange(slot.start, slot.stop)
            if slot.var.kind == "clock":
                self.kin.set(pos, RATE if exact else ODE, 0.0, v0[pos], 1.0)
        for name in A.moving_shared(net.model):
            slot = net.shared[name]
            if slot.var.kind != "clock":
                self.kin.set(np.arange(slot.start, slot.stop), ODE)
        # whether a shared variable has a closed-form rate (shared clocks, exact: the flows
        # of shared variables are integrated), which a step writing it re-references (rebase)
        self.shared_rates = bool((self.kin.cls[self.shared_pos] == RATE).any())

    def shared_reads(self, pairs) -> set[int]:
        """The valuation entries of the shared variables that the (family, mode) ``pairs``
        read (``ModePlan.shared_reads``), remembered per set of pairs."""
        key = frozenset(pairs)
        out = self._reads.get(key)
        if out is None:
            out = self._reads[key] = set()
            for f, m in key:
                out |= _entries(self.net, self.fams[f].modes[m].plan.shared_reads)
        return out

    def integrates(self, c: int, modes) -> bool:
        """Whether component ``c`` has a flow integrated numerically in its current mode."""
        cm = self.fams[int(self.fam_of[c])].modes[modes[c]]
        return any(cf.row is None or cf.plan.kind == A.ODE or not self.exact for cf in cm.flows)

    # -- groups

    def groups(self, comps, modes) -> dict[tuple[int, int], np.ndarray]:
        """``comps`` split by (family, mode): local member indices (arrays shared between
        calls: not to be written)."""
        if len(comps) == 1:
            c = comps[0]
            return {(self._fam_list[c], modes[c]): self._alone[c]}
        if len(comps) <= FEW_COMPONENTS:  # in Python: numpy's sorting costs more on a few
            found: dict[tuple[int, int], list[int]] = {}
            for c in comps:
                found.setdefault((self._fam_list[c], modes[c]), []).append(self._local_list[c])
            return {key: np.array(found[key], dtype=int) for key in sorted(found)}
        comps = np.asarray(comps, dtype=int)
        mode_of = np.asarray(modes, dtype=int)[comps]
        keys = self.fam_of[comps] * (int(mode_of.max(initial=0)) + 1) + mode_of
        order = np.argsort(keys, kind="stable")
        _, starts = np.unique(keys[order], return_index=True)
        out = {}
        for chunk in np.split(order, starts[1:]):
            first = int(comps[chunk[0]])
            out[(int(self.fam_of[first]), modes[first])] = self.local_of[comps[chunk]]
        return out

    def all_groups(self, modes) -> dict[tuple[int, int], np.ndarray]:
        """Every component split by (family, mode), remembered per tuple of modes (a run
        visits few distinct ones, and a flow starts after every step)."""
        key = tuple(modes)
        out = self._all_groups.get(key)
        if out is None:
            if len(self._all_groups) >= GROUPS_CACHE:
                self._all_groups.clear()
            out = self._all_groups[key] = self.groups(np.arange(len(self.net.components)), key)
        return out

    # -- refreshing

    def refresh(self, comps, t: float, v: np.ndarray, modes, entry: bool = True,
                changed: np.ndarray | None = None, moved=()) -> None:
        """Re-reference ``comps`` at (t, v) and recompute their closed-form crossing times.

        ``entry``: the components (may) have moved or entered their modes: re-reference
        their flows and check their invariants; otherwise only time passed.  ``changed``
        (the valuation entries a step changed) and ``moved`` (the components it moved): a
        component that did not move, refreshed because it reads a changed shared entry,
        has only its guards (and invariant) that read one recomputed, the others kept from
        its last refresh in the same mode, and its flows keep their references (unless
        they read one): its own variables and its mode are as they were.
        """
        if len(comps) == 1 and (not entry or changed is None or comps[0] in moved):
            c = comps[0]  # (most refreshes: a step's own component)
            fam = self.fams[self._fam_list[c]]
            split = [(fam, fam.modes[modes[c]], self._alone[c], None)]
        else:
            split = self._split(comps, modes, entry, changed, moved)
        self.memo = {}
        if entry:  # after a crossing only, the flows and their references stand
            for fam, cm, members, only in split:
                if only is None:
                    self._flows(fam, cm, members, t, v, modes)
        self._w = None  # the rates, once asked (see _rates): a repeated refresh needs none
        self._shift = (t, v, None)
        if v is not self.fresh_v:
            self.fresh, self.fresh_v = set(), v
        # after an event where nothing fired (only time passed): a guard crossing due by
        # now is the event's own, looked at already (found again, as rounding between the
        # array and the scalar evaluations may, it would be the same event for ever), unless
        # it is strictly ahead and only rounds to now (a ball's next bounce a fraction of
        # an ulp after the event: then it is at the next float, see events.after_event);
        # an invariant exit due by now is checked again at the end of the event's nudge
        self._floor = -INF if entry else t
        for fam, cm, members, only in split:
            self._crossings(fam, cm, members, t, v, entry, only)
            self.fresh.update(fam.comps[members].tolist())
        self._floor = -INF
        self.memo, self._w = {}, None

    def _split(self, comps, modes, entry: bool, changed, moved) -> list[tuple]:
        """``comps`` as (family, mode, members, guards to recompute or None for all): by
        family and mode, and a group's readers that keep parts apart (see refresh)."""
        split = []
        hit = set(changed.tolist()) if entry and changed is not None else None
        for (f, m), members in self.groups(comps, modes).items():
            fam, cm = self.fams[f], self.fams[f].modes[m]
            keep = self._kept_parts(f, m, cm, members, hit, moved) if hit is not None else None
            if keep is None:
                split.append((fam, cm, members, None))
            else:
                only, part = keep
                if not part.all():
                    split.append((fam, cm, members[~part], None))
                split.append((fam, cm, members[part], only))
        return split

    def _kept_parts(self, f: int, m: int, cm: CMode, members, hit: set[int], moved):
        """For a reader's refresh: the guards (indices; -1 the invariant) that read a changed
        entry (of ``hit``), and which members may keep the rest (not moved, last refreshed in
        this mode with its invariant checked); None when no member may, or the flows read one."""
        comps = self.fams[f].comps[members].tolist()
        if all(c in moved for c in comps):  # the step's own components (most refreshes)
            return None
        guard_reads, invariant_reads, flow_reads = self._mode_reads(f, m)
        if flow_reads & hit:
            return None
        part = np.array([c not in moved and self.parts[c] is not None and self.parts[c][0] is cm for c in comps],
                        dtype=bool)
        if not part.any():
            return None
        only = {gi for gi, r in enumerate(guard_reads) if r & hit}
        if invariant_reads & hit:
            only.add(-1)
        return only, part

    def _mode_reads(self, f: int, m: int):
        """Per guard of mode ``m`` of family ``f``, the valuation entries of the shared
        variables it reads; and those of the invariant, and of the flows."""
        key = (f, m)
        out = self._mode_read.get(key)
        if out is None:
            fam = self.fams[f]
            a = fam.template
            functions = {fn.name: fn for fn in self.net.model.functions}
            names = frozenset(self.net.shared) - frozenset(v.name for v in a.variables)

            def positions(exprs) -> frozenset[int]:
                read: set[str] = set()
                for x in exprs:
                    if x is not None:
                        read |= A.reads(x, names, functions)
                return frozenset(_entries(self.net, read))

            mode = a.modes[m]
            out = self._mode_read[key] = (
                [positions([a.edges[cg.edge].guard]) for cg in fam.modes[m].guards],
                positions([mode.invariant]),
                positions([fl.rhs for fl in mode.flows]))
        return out

    def _eval(self, fam: Family, getter, members, v, cg: CGuard | None = None) -> np.ndarray:
        """``evaluate(..., strict=False)``, remembered during one refresh or ``possible``:
        an atom that several guards share (one getter and one set of select columns per
        family, see ``Family._shared``) is evaluated once per valuation."""
        return self._once((getter, id(v), None if cg is None else id(cg.sel), members.tobytes()),
                          lambda: evaluate(fam, getter, members, v, cg, strict=False), v)

    def _once(self, key: tuple, compute, keep=None):
        """``compute()``, remembered under ``key`` until the end of the current refresh or
        ``possible`` (the valuations do not change meanwhile).  Keys name arrays by id: the
        select columns live as long as their family, and ``keep`` (a valuation) is held by
        the entry, so no id is reused while it lives."""
        hit = self.memo.get(key)
        if hit is None:
            hit = self.memo[key] = (compute(), keep)
        return hit[0]

    def _flows(self, fam: Family, cm: CMode, members, t, v, modes) -> None:
        if len(members) == 1 and self.exact and cm.rates_only and not fam.arrays:
            self._flows1(fam, cm, int(members[0]), t, v)
            return
        kin = self.kin
        cols = fam.cols[:, members]
        if len(cm.still):  # (the other rows: discrete, always constant; clocks and flows, set below)
            kin.set(cols[cm.still].ravel(), CONST)
        for name in fam.arrays:
            r, size = fam.arrays[name]
            starts = fam.starts[r, members]
            kin.set((starts[:, None] + np.arange(size)).ravel(), CONST)
        # the clocks and the constant-rate flows, set together (the checker keeps their
        # entries apart: no flow on a clock, no two flows on one variable)
        at_rate: list[tuple[np.ndarray, object]] = []
        for name in fam.clocks:
            if name in fam.rows:
                pos = cols[fam.rows[name]]
            else:
                r, size = fam.arrays[name]
                pos = (fam.starts[r, members][:, None] + np.arange(size)).ravel()
            if self.exact:
                at_rate.append((pos, np.ones(len(pos))))
            else:
                kin.set(pos, ODE, t, v[pos], 1.0)
        quadratic = []
        for cf in cm.flows:
            if cf.row is not None and cf.plan.kind == A.QUADRATIC and self.exact:
                quadratic.append(cf)
                continue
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
                at_rate.append((pos, d))
                continue
            u = v.copy()
            u[pos] = 1.0
            alpha = evaluate(fam, cf.deriv, members, u)[0]
            lin = alpha != 0
            kin.set(pos[~lin], RATE, t, v[pos[~lin]], d[~lin])
            kin.set(pos[lin], LINEAR, t, v[pos[lin]], d[lin], alpha[lin])
        if at_rate:
            pos = np.concatenate([p for p, _ in at_rate]) if len(at_rate) > 1 else at_rate[0][0]
            kin.set(pos, RATE, t, v[pos], np.concatenate([d for _, d in at_rate]) if len(at_rate) > 1 else at_rate[0][1])
        if quadratic:  # x' reads rate variables, set above: x'' is d(x')/dt over their rates
            w = kin.rates(t, v)
            for cf in quadratic:
                pos = cols[cf.row]
                d = evaluate(fam, cf.rhs, members, v)[0]
                accel = evaluate(fam, cf.deriv, members, w)[0]
                kin.set(pos, QUAD, t, v[pos], d, 0.0, accel)

    def _flows1(self, fam: Family, cm: CMode, member: int, t, v) -> None:
        """``_flows`` of one member in a mode whose flows all have constant rates (and a
        family without array variables): the rates in Python floats, the positions
        remembered per mode and member."""
        key = (id(cm), member)  # (a mode lives as long as its family)
        plan = self._flow_plans.get(key)
        if plan is None:
            cols = fam.cols[:, member]
            plan = self._flow_plans[key] = (cols[cm.still], np.array(
                [cols[fam.rows[name]] for name in fam.clocks] + [cols[cf.row] for cf in cm.flows], dtype=int))
        still, pos = plan
        last = self.parts[int(fam.comps[member])]
        entered = last is None or last[0] is not cm
        if len(still) and entered:  # (else constant since it entered the mode)
            self.kin.set(still, CONST)
        if len(pos):
            env = fam.env1(member, v)
            rates = np.array([1.0] * len(fam.clocks) + [float(cf.rhs(env)) for cf in cm.flows])
            if entered:
                self.kin.set(pos, RATE, t, v[pos], rates)
            else:  # (rate entries since it entered the mode)
                self.kin.rebase(pos, t, v[pos], rates)

    def _rates(self, t: float, v: np.ndarray) -> np.ndarray:
        """``kin.rates(t, v)`` of the current refresh, made once when first asked (its flows
        are set by then)."""
        if self._w is None:
            self._w = self.kin.rates(t, v)
        return self._w

    def _crossings(self, fam: Family, cm: CMode, members, t, v, entry: bool, only: set[int] | None = None) -> None:
        """Each guard's earliest crossing and whether it may hold now, per member, and the
        invariant's exit; then per component the earliest of them, the edges that may hold
        (see edges_now) and whether some move may start now (see possible).  ``only``: the
        guards to recompute (-1: the invariant), the others' results kept from the members'
        last refresh (``parts``)."""
        if len(members) == 1:
            self._crossings1(fam, cm, members, int(fam.comps[members[0]]), t, v, entry, only)
            return
        comps = fam.comps[members]
        guard_parts, invariants = self._parts(fam, cm, members, comps, t, v, self._rates(t, v), entry, only)
        for g, c in enumerate(comps.tolist()):
            self._keep_crossings(cm, c, guard_parts[g], invariants[g], t, entry, only)

    def _keep_crossings(self, cm: CMode, c: int, parts: list, invariant: tuple, t: float, entry: bool, only) -> None:
        """Component ``c``'s crossing table from its guards' (earliest crossing, may hold
        now) and its invariant's (exit, violated)."""
        best, crossing, open_edges, maybe = NO_HIT, {}, set(), False
        for cg, (hit, here) in zip(cm.guards, parts):
            if hit.t < INF:
                if not cg.receiver:
                    crossing[cg.edge] = hit.t
                if hit.t < best.t:
                    best = hit
            if here:
                open_edges.add(cg.edge)
                maybe = True
        if only is not None and not maybe:  # a kept guard's crossing may be due by now
            limit = X.nudge_limit(t)
            maybe = any(when <= limit for when in crossing.values())
        exit_hit, violated = invariant
        self.guard_hit[c], self.exit_hit[c] = best, exit_hit
        self.next_t[c] = min(best.t, exit_hit.t)
        self.open_edges[c], self.crossing[c] = open_edges, crossing
        self.maybe[c] = maybe
        if entry:
            self.violated[c] = violated
        # what a reader's refresh may keep: from a refresh that checked the invariant
        self.parts[c] = (cm, parts, (exit_hit, bool(self.violated[c]))) if entry else None

    def _crossings1(self, fam: Family, cm: CMode, members, c: int, t, v, entry: bool, only) -> None:
        """``_crossings`` of one member (``members``, component ``c``), in Python floats where
        a guard has one binding."""
        member = int(members[0])
        if only is None and entry:
            reads = self._repeat_reads(fam, cm, member)
            if reads is not None:
                parts, invariant = self._repeated(fam, cm, members, member, c, t, v, reads)
                self._keep_crossings(cm, c, parts, invariant, t, entry, only)
                return
        if only is None:
            parts = [None] * len(cm.guards)
            invariant = (NO_HIT, False)  # no invariant, or not checked
        else:
            parts, invariant = list(self.parts[c][1]), self.parts[c][2]
        w = self._rates(t, v)
        self._guards1(fam, cm, members, member, t, v, w, only, parts)
        if cm.invariant is not None and (entry or cm.invariant.closed) and (only is None or -1 in only):
            invariant = self._invariant1(fam, cm.invariant, member, t, v, w)
        self._keep_crossings(cm, c, parts, invariant, t, entry, only)

    def _guards1(self, fam: Family, cm: CMode, members, member: int, t, v, w, only, parts: list,
                 chains: list | None = None) -> None:
        """Each guard's (earliest crossing, may hold now) of one member into ``parts`` (those
        of ``only``, or all); with ``chains``, each guard's successive earliest crossings
        too (see _repeated)."""
        for gi, cg in enumerate(cm.guards):
            if only is not None and gi not in only:
                continue
            own = [NO_HIT] if chains is None else _Chain()
            if cg.receiver:  # never starts a move; a binary receiver's crossing still counts
                if cg.closed and cg.watch:
                    self._guard1(fam, cg, member, t, v, w, own) if cg.single else self._guard(fam, cg, members, t, v, w, own)
                here = False
            elif cg.cond is None:
                here = True
            elif not cg.closed:
                # its numeric atoms may come to hold without a crossing: open (see _parts)
                if cg.numeric:
                    here = True
                elif cg.single:
                    here = self._maybe1(fam, cg, member, v)
                else:
                    shape = (len(cg.bindings), 1)
                    leaf = {i: self._definite(fam, ca, members, v, cg, shape) for i, ca in enumerate(cg.cond.atoms)}
                    here = bool((X.status(cg.cond.cond.tree, leaf, shape) != 0).any())
            elif cg.single:
                here = self._guard1(fam, cg, member, t, v, w, own)
            else:
                here = bool(self._guard(fam, cg, members, t, v, w, own)[0])
            parts[gi] = (own[0], here)
            if chains is not None:
                chains[gi] = own.hits

    # -- a component back in a state it was refreshed in

    def _repeated(self, fam: Family, cm: CMode, members, member: int, c: int, t, v, reads: tuple):
        """``_crossings1``'s guards and invariant for an own refresh in a mode whose crossing
        times, relative to the refresh, depend only on the valuation entries ``reads`` names
        (see _repeat_reads): when those are as at the component's last such refresh in this
        mode (a leader's clock reset by its offer, nothing else changed), the relative
        results are taken again, else computed and kept.

        The relative results are what the computation gives at t = 0: each guard's
        successive earliest crossings (a chain of strictly earlier times) and whether it may
        hold now, the invariant's likewise.  ``_replay`` picks from a chain the crossing the
        computation at ``t`` picks: t + τ is monotone in τ, so its earliest among all the
        candidates (the first of equal ones) is in the chain; the same crossings, to the
        last bit, as computing them again."""
        key = _read_key(reads, v)
        kept = self._repeats.get(c)
        if key is not None and kept is not None and kept[0] is cm and kept[1] == key:
            self.stats["repeated refreshes"] += 1
        else:
            chains: list = [()] * len(cm.guards)
            parts: list = [None] * len(cm.guards)
            w = self._rates(t, v)
            self._guards1(fam, cm, members, member, 0.0, v, w, None, parts, chains)
            heres = [here for _, here in parts]
            exit_chain, violated = [], False
            if cm.invariant is not None:
                violated = self._invariant1(fam, cm.invariant, member, 0.0, v, w, exit_chain)[1]
            kept = (cm, key, chains, heres, exit_chain, violated)
            if key is not None:
                self._repeats[c] = kept
        _, _, chains, heres, exit_chain, violated = kept
        return [(_replay(chain, t), here) for chain, here in zip(chains, heres)], (_replay(exit_chain, t), violated)

    def _repeat_reads(self, fam: Family, cm: CMode, member: int) -> tuple | None:
        """The valuation entries that an own refresh of ``member`` in mode ``cm`` reads: its
        own variables and the shared entries its evaluated guards, its invariant and its
        flows read (``_repeat_names``), as (positions, elements): an element ``a[i]`` of a
        shared array indexed by an own variable (a leader's ``committed[target]``) is the
        triple (start of a, size of a, position of i), the entry found from the valuation
        (see _read_key).  None when the mode's crossing times depend on more.  Remembered
        per mode and member."""
        key = (id(cm), member)  # (a mode lives as long as its family)
        out = self._repeat_plans.get(key, _UNPLANNED)
        if out is not _UNPLANNED:
            return out
        f = self._fam_list[int(fam.comps[member])]
        names = self._repeat_names(f, next(i for i, x in enumerate(fam.modes) if x is cm))
        out = None
        if names is not None:
            whole, elements = names
            cols = fam.cols[:, member]
            positions = set(cols.tolist()) | _entries(self.net, whole)
            triples = tuple(sorted((self.net.shared[name].start, self.net.shared[name].size, int(cols[fam.rows[i]]))
                                   for name, i in elements))
            out = (np.array(sorted(positions), dtype=np.int64), triples)
        self._repeat_plans[key] = out
        return out

    def _repeat_names(self, f: int, m: int) -> tuple | None:
        """What an own refresh in mode ``m`` of family ``f`` reads of the shared variables:
        (those read as a whole, the (array, own index variable) pairs read as one element);
        None when its crossing times relative to the refresh depend on more than the
        valuation (see _repeated): degree-2 atoms (found from the valuations a step before
        and after), flows that are not constant rates, shared variables with flows (their
        rates are other components'), and array variables.  Remembered with the network."""
        key = (f, m)
        if key in self._repeat_name:
            return self._repeat_name[key]
        fam = self.fams[f]
        cm = fam.modes[m]
        evaluated = [cg for cg in cm.guards if cg.cond is not None and (not cg.receiver or (cg.closed and cg.watch))]
        conds = [cg.cond for cg in evaluated] + ([cm.invariant] if cm.invariant is not None else [])
        out = None
        if (self.exact and cm.rates_only and not fam.arrays and not self.moving_shared
                and not any(ca.atom.poly or ca.atom.quadratic for cond in conds for ca in cond.atoms)):
            a = fam.template
            mode = a.modes[m]
            functions = {fn.name: fn for fn in self.net.model.functions}
            own = frozenset(v.name for v in a.variables)
            names = frozenset(self.net.shared) - own
            exprs = [(a.edges[cg.edge].guard, {s.var for s in a.edges[cg.edge].selects}) for cg in evaluated]
            exprs += [(mode.invariant, set())] if mode.invariant is not None else []
            exprs += [(fl.rhs, set()) for fl in mode.flows]
            whole, elements = set(), set()
            for e, selects in exprs:
                w_names, w_elements = A.element_reads(e, names - selects, own - selects, functions)
                whole |= w_names
                elements |= w_elements
            whole |= {name for name, _ in elements if self.net.shared[name].size is None}
            out = (frozenset(whole), frozenset((name, i) for name, i in elements if name not in whole))
        self._repeat_name[key] = out
        return out

    def _parts(self, fam: Family, cm: CMode, members, comps, t, v, w, entry: bool, only):
        """Per member, each guard's (earliest crossing, may hold now) and the invariant's
        (exit, violated): computed, or kept from the last refresh where ``only`` says so."""
        n = len(members)
        each = n <= FEW_MEMBERS  # one binding: member by member in Python floats (see _each)
        if only is None:
            guard_parts = [[None] * len(cm.guards) for _ in members]
            invariants = [(NO_HIT, False) for _ in members]  # no invariant, or not checked
        else:
            guard_parts = [list(self.parts[c][1]) for c in comps.tolist()]
            invariants = [self.parts[c][2] for c in comps.tolist()]
        for gi, cg in enumerate(cm.guards):
            if only is not None and gi not in only:
                continue
            single = len(cg.bindings) == 1
            own = [NO_HIT for _ in members]
            if cg.receiver:  # never starts a move; a binary receiver's crossing still counts
                if cg.closed and cg.watch:
                    self._each(fam, cg, members, t, v, w, own) if each and single \
                        else self._guard(fam, cg, members, t, v, w, own)
                for g in range(n):
                    guard_parts[g][gi] = (own[g], False)
                continue
            if cg.cond is None:
                here = True
            elif not cg.closed and each and single:
                here = np.array([self._maybe1(fam, cg, m, v) for m in members.tolist()], dtype=bool)
            elif not cg.closed:
                shape = (len(cg.bindings), n)
                leaf = {i: self._definite(fam, ca, members, v, cg, shape) for i, ca in enumerate(cg.cond.atoms)}
                here = (X.status(cg.cond.cond.tree, leaf, shape) != 0).any(axis=0)
            elif each and single:
                here = self._each(fam, cg, members, t, v, w, own)
            else:
                here = self._guard(fam, cg, members, t, v, w, own)
            if cg.numeric and not cg.closed:
                # its numeric atoms were evaluated now (``_definite``), but may come to hold
                # later without a crossing: open.  A closed guard's numeric atoms count as
                # unknown above already, and its other atoms change only at their crossings
                # (kept in ``crossing``) or at steps that refresh it: where one of them is
                # false beyond its slack the guard cannot hold before one of those.
                here = True
            if isinstance(here, (bool, np.bool_)):
                for g in range(n):
                    guard_parts[g][gi] = (own[g], bool(here))
            else:
                for g, h in enumerate(here.tolist()):
                    guard_parts[g][gi] = (own[g], h)
        invariant = cm.invariant
        if invariant is not None and (entry or invariant.closed) and (only is None or -1 in only):
            if each:
                for g, m in enumerate(members.tolist()):
                    invariants[g] = self._invariant1(fam, invariant, m, t, v, w)
            else:
                best_i = [NO_HIT for _ in members]
                violated = self._invariant(fam, invariant, members, t, v, w, best_i)
                invariants = [(best_i[g], bool(violated[g])) for g in range(n)]
        return guard_parts, invariants

    @staticmethod
    def _maybe1(fam: Family, cg: CGuard, member: int, v) -> bool:
        """Whether a guard without closed-form atoms and with one binding may hold now for
        one member (no atom false beyond its slack, under the and/or structure)."""
        env = fam.env1(member, v, cg.binding1)
        leaf = {i: _definite1(ca, value(ca.lhs, env), value(ca.rhs, env)) for i, ca in enumerate(cg.cond.atoms)}
        return X.status1(cg.cond.cond.tree, leaf) != 0

    def _each(self, fam: Family, cg: CGuard, members, t, v, w, best: list[Hit]) -> np.ndarray:
        """``_guard`` of a one-binding guard, member by member (``_guard1``): for a few
        members, Python floats cost less than numpy arrays."""
        here = np.empty(len(members), dtype=bool)
        for g, m in enumerate(members.tolist()):
            mine = [best[g]]
            here[g] = self._guard1(fam, cg, m, t, v, w, mine)
            best[g] = mine[0]
        return here

    def edges_now(self, comps, t: float) -> dict[int, set[int]]:
        """Per component of ``comps``, the edges whose guard may hold at ``t`` (after the
        flow from its last refresh, with no discrete step in between that touched it): those
        that might hold then or have numeric atoms, and those whose closed-form crossing is
        due by ``t`` (within the nudge of an event).  A guard false at the refresh can only
        come to hold at a crossing: its constant atoms stay as they were."""
        limit = X.nudge_limit(t)
        out = {}
        for c in comps:
            edges = set(self.open_edges[c])
            edges.update(e for e, when in self.crossing[c].items() if when <= limit)
            out[c] = edges
        return out

    def _guard(self, fam: Family, cg: CGuard, members, t, v, w, best: list[Hit]) -> np.ndarray:
        """The guard's earliest crossings into ``best``; return, per member, whether it may
        hold now for some binding (as ``possible`` decides it, from the same values)."""
        if cg.cond.conjunction:
            return self._guard_and(fam, cg, members, t, v, w, best)
        shape = (len(cg.bindings), len(members))
        leaf, times, now = {}, {}, {}
        for i, ca in enumerate(cg.cond.atoms):
            path = ca.atom.path
            if path in (A.CONST, A.EQUALITY):
                leaf[i], now[i] = self._const_atom(fam, ca, members, v, cg)
                continue
            leaf[i] = np.full(shape, 2, dtype=np.int8)
            if path == A.CLOSED and ca.atom.poly:
                g0, rate, accel, real, false = self._poly_now(fam, ca, members, v, cg)
                times[i] = X.rise_time2_at(g0, rate, accel, real)
                now[i] = np.where(false, 0, 2).astype(np.int8)  # only where it is 0 tells (see _poly_now)
            elif path == A.CLOSED:
                g0, rate, alpha = self._closed(fam, ca, members, v, w, cg)
                if ca.atom.quadratic:
                    accel = ca.atom.side * evaluate(fam, ca.deriv, members, self.kin.accels(v), cg, strict=False)
                    times[i] = X.rise_time2(g0, rate, accel)
                else:
                    times[i] = X.rise_time(g0, rate, alpha)
                now[i] = definite(ca, self._eval(fam, ca.lhs, members, v, cg), self._eval(fam, ca.rhs, members, v, cg))
            else:
                now[i] = np.full(shape, 2, dtype=np.int8)
        for i, alive in X.open_atoms(cg.cond.cond.tree, leaf, shape).items():
            if i in times:
                self._keep(best, "guard", cg, i, np.where(alive, times[i], INF), t)
        return (X.status(cg.cond.cond.tree, now, shape) != 0).any(axis=0)

    def _guard_and(self, fam: Family, cg: CGuard, members, t, v, w, best: list[Hit]) -> np.ndarray:
        """``_guard`` for a conjunction of atoms: a crossing of a closed atom matters where
        no constant atom is false, and the guard may hold now where no atom is false
        beyond its slack (the general and/or evaluation gives the same, at more cost)."""
        blocked = unable = None  # where a constant atom is false; where some atom is false beyond its slack
        times, polys = [], []
        shared = self._shared_consts(fam, cg, members, v)
        if shared is not None:
            blocked, unable, never = shared
            if never:  # false beyond its slack for every binding: no crossing matters
                return np.zeros(len(members), dtype=bool)
            if len(members) == 1 and cg.poly_atom is not None:
                here = self._sense1(fam, cg, members, t, v, blocked, unable, best)
                if here is not None:
                    return here
        for i, ca in enumerate(cg.cond.atoms):
            path = ca.atom.path
            if path in (A.CONST, A.EQUALITY):
                if shared is not None:
                    continue
                leaf, now = self._const_atom(fam, ca, members, v, cg)
                false = leaf == 0
                blocked = false if blocked is None else blocked | false
                no = now == 0
            elif path == A.CLOSED and ca.atom.poly:
                g0, rate, accel, real, no = self._poly_now(fam, ca, members, v, cg)
                polys.append((i, g0, rate, accel, real))
            elif path == A.CLOSED:
                g0, rate, alpha = self._closed(fam, ca, members, v, w, cg)
                if ca.atom.quadratic:
                    accel = ca.atom.side * evaluate(fam, ca.deriv, members, self.kin.accels(v), cg, strict=False)
                    times.append((i, X.rise_time2(g0, rate, accel)))
                else:
                    times.append((i, X.rise_time(g0, rate, alpha)))
                no = definite(ca, self._eval(fam, ca.lhs, members, v, cg), self._eval(fam, ca.rhs, members, v, cg)) == 0
            else:
                continue
            unable = no if unable is None else unable | no
        for i, tau in times:
            self._keep(best, "guard", cg, i, tau if blocked is None else np.where(blocked, INF, tau), t)
        for i, g0, rate, accel, real in polys:  # solved only where no constant atom is false
            self._keep_rise2(best, cg, i, g0, rate, accel, real if blocked is None else real & ~blocked, t)
        if unable is None:
            return np.ones(len(members), dtype=bool)
        return ~unable.all(axis=0)

    def _sense1(self, fam: Family, cg: CGuard, members, t, v, blocked, unable, best: list[Hit]):
        """``_guard_and`` of one member for shared constant atoms and one degree-2 atom (an
        explorer's lead and join), where at most ``SENSE_LIMIT`` bindings are left: the
        rise times where no constant atom is false and the "false beyond its slack" test
        where none is false beyond its slack, binding by binding in Python floats
        (``rise_time2_1`` is inf where there is no real root: the same as solving only
        there).  None where more are left (the arrays then cost less).  The bindings left
        are kept with the shared atoms (they change when those do), and phi's values as
        Python floats once per refresh for the guards that share it (lead and join)."""
        memo = self._shared_memo(v)
        key = ("sense", id(cg.cond), id(cg.sel))
        left = memo.get(key)
        if left is None:
            left = memo[key] = ((~blocked).ravel().nonzero()[0].tolist(), (~unable).ravel().nonzero()[0].tolist())
        unblocked, undecided = left
        if len(unblocked) > SENSE_LIMIT or len(undecided) > SENSE_LIMIT:
            return None
        i = cg.poly_atom
        ca = cg.cond.atoms[i]
        f0, fa, fb = self._once(("three floats", ca.phi, id(cg.sel), members.tobytes()),
                                lambda: [x.ravel().tolist() for x in self._phi_three(fam, ca, members, v, cg)])
        side, h = ca.atom.side, POLY_STEP
        h2, hh = 2 * h, h * h
        floor, first, soonest = self._floor, -1, INF
        for b in unblocked:
            # g, g' and g'' as _poly computes them over the arrays
            p0, pa, pb = f0[b], fa[b], fb[b]
            g0, rate, accel = side * p0, side * (pa - pb) / h2, side * (pa - 2 * p0 + pb) / hh
            half = accel / 2
            if half != 0 and -INF < rate * rate - 4 * half * g0 < 0:  # no real root: rise_time2_1's first test
                continue
            tau = X.rise_time2_1(g0, rate, accel)
            if tau < soonest and (tau > 0 or not t + tau <= floor):  # (after an event where nothing fired, see refresh)
                first, soonest = b, tau
        if first >= 0:
            when = X.after_event(t, soonest, floor)
            if when < best[0].t:
                best[0] = Hit(when, "guard", cg, first, i)
        if not undecided:
            return np.zeros(1, dtype=bool)
        rhs, size = self._poly_rhs_floats(fam, ca, members, v, cg)
        for b in undecided:
            p, r = f0[b], rhs[b]
            if not side * ((p + r) - r) < -(X.SLACK * max(1.0, abs(p) + size[b])):  # (as _poly_false)
                return np.ones(1, dtype=bool)
        return np.zeros(1, dtype=bool)

    def _shared_consts(self, fam: Family, cg: CGuard, members, v):
        """For a conjunction whose constant atoms all read shared variables only: where one
        of them is false, and where one is false beyond its slack, over the bindings (the
        same for every member; kept like the atoms, see _const_atom), and whether that is
        every binding (the guard cannot hold until a step changes them).  None otherwise."""
        if not cg.shared_consts:
            return None
        memo = self._shared_memo(v)
        key = ("and", id(cg.cond), id(cg.sel))
        hit = memo.get(key)
        if hit is None:
            blocked = unable = None
            for ca in cg.cond.atoms:
                if ca.atom.path in (A.CONST, A.EQUALITY):
                    leaf, now = self._const_atom(fam, ca, members[:1], v, cg)
                    blocked = leaf == 0 if blocked is None else blocked | (leaf == 0)
                    unable = now == 0 if unable is None else unable | (now == 0)
            hit = memo[key] = (blocked, unable, bool(unable.all()))
        n = len(members)
        if n == 1:
            return hit
        return np.broadcast_to(hit[0], (hit[0].shape[0], n)), np.broadcast_to(hit[1], (hit[1].shape[0], n)), hit[2]

    def _poly_now(self, fam: Family, ca: CAtom, members, v, cg: CGuard) -> tuple:
        """A degree-2 atom's g, g' and g'' (``_poly``), where it has a real root
        (``events.real_roots``), and where it is false beyond its slack now: computed once
        per refresh for the guards that share it (lead and join sense with one phi getter:
        Family._shared), each of which solves for the rise times it needs.  Whether a guard
        may hold now depends only on where its atoms are definitely false (0): true and
        unknown count alike under and/or."""
        def compute():
            g0, rate, accel = self._poly_coeffs(fam, ca, members, v, cg)
            return g0, rate, accel, X.real_roots(g0, rate, accel), self._poly_false(fam, ca, members, v, cg)

        return self._once(("poly", ca.phi, ca.atom.side, id(cg.sel), members.tobytes()), compute)

    def _poly_coeffs(self, fam: Family, ca: CAtom, members, v, cg: CGuard) -> tuple:
        """``_poly``, once per refresh for the guards that share the atom."""
        return self._once(("coeffs", ca.phi, ca.atom.side, id(cg.sel), members.tobytes()),
                          lambda: self._poly(fam, ca, members, v, cg))

    def _poly_false(self, fam: Family, ca: CAtom, members, v, cg: CGuard) -> np.ndarray:
        """Where ``definite`` of a degree-2 atom is 0, from phi = lhs - rhs (already
        evaluated) and rhs (its magnitude remembered with it when it is shared)."""
        phi = self._eval(fam, ca.phi, members, v, cg)
        rhs, size = self._poly_rhs(fam, ca, members, v, cg)
        eps = X.SLACK * np.maximum(1.0, np.abs(phi) + size)  # (a degree-2 atom is an inequality)
        return ca.atom.side * ((phi + rhs) - rhs) < -eps

    def _poly_rhs(self, fam: Family, ca: CAtom, members, v, cg: CGuard) -> tuple[np.ndarray, np.ndarray]:
        """A degree-2 atom's right-hand side and its magnitude: remembered with the shared
        atoms when it is the same for every member ((B, 1), broadcast by its users)."""
        if not ca.rhs_shared:
            rhs = self._eval(fam, ca.rhs, members, v, cg)
            return rhs, np.abs(rhs)
        memo = self._shared_memo(v)
        key = ("rhs", id(ca), id(cg.sel))
        hit = memo.get(key)
        if hit is None:
            rhs = self._eval(fam, ca.rhs, members[:1], v, cg)
            hit = memo[key] = (rhs, np.abs(rhs))
        return hit

    def _poly_rhs_floats(self, fam: Family, ca: CAtom, members, v, cg: CGuard) -> tuple[list[float], list[float]]:
        """``_poly_rhs`` of one member as Python floats, kept as it is."""
        def compute():
            return tuple(x.ravel().tolist() for x in self._poly_rhs(fam, ca, members, v, cg))

        if not ca.rhs_shared:
            return self._once(("rhs floats", id(ca), id(cg.sel), members.tobytes()), compute)
        memo = self._shared_memo(v)
        key = ("rhs floats", id(ca), id(cg.sel))
        hit = memo.get(key)
        if hit is None:
            hit = memo[key] = compute()
        return hit

    def _const_atom(self, fam: Family, ca: CAtom, members, v, cg: CGuard) -> tuple[np.ndarray, np.ndarray]:
        """A constant atom's value (0/1) and status now (``definite``) over bindings and members.

        An atom that reads only shared variables (``CAtom.shared_only``: ``leader[j] == -1``)
        is the same for every member, and is remembered until a discrete shared variable
        changes: most refreshes follow a step that changed none (an explorer turning), so
        its arrays are computed once, for every explorer."""
        if ca.shared_only:
            memo = self._shared_memo(v)
            key = (id(ca), id(cg.sel))
            hit = memo.get(key)
            if hit is None:
                lhs = self._eval(fam, ca.lhs, members[:1], v, cg)
                rhs = self._eval(fam, ca.rhs, members[:1], v, cg)
                hit = memo[key] = X.compare(ca.atom.op, lhs, rhs).astype(np.int8), definite(ca, lhs, rhs)
            n = len(members)
            return hit if n == 1 else (np.broadcast_to(hit[0], (hit[0].shape[0], n)),
                                       np.broadcast_to(hit[1], (hit[1].shape[0], n)))
        lhs = self._eval(fam, ca.lhs, members, v, cg)
        rhs = self._eval(fam, ca.rhs, members, v, cg)
        return X.compare(ca.atom.op, lhs, rhs).astype(np.int8), definite(ca, lhs, rhs)

    def _shared_memo(self, v: np.ndarray) -> dict:
        """The memo of shared-only atoms, emptied when a discrete shared variable differs
        from the valuation it was filled in (checked once per valuation)."""
        if self._shared_v is not v:
            key = v[self.discrete_shared].tobytes()
            if key != self._shared_key:
                self._shared_atoms = {}
                self._shared_key = key
            self._shared_v = v
        return self._shared_atoms

    def _invariant(self, fam: Family, cond: CCondition, members, t, v, w, best: list[Hit]) -> np.ndarray:
        """Exit times into ``best``; return where the invariant does not hold now."""
        shape = (1, len(members))
        leaf, times, now = {}, {}, {}
        for i, ca in enumerate(cond.atoms):
            lhs = self._eval(fam, ca.lhs, members, v)
            rhs = self._eval(fam, ca.rhs, members, v)
            if ca.atom.path in (A.CONST, A.EQUALITY):
                leaf[i] = now[i] = X.compare(ca.atom.op, lhs, rhs).astype(np.int8)
                continue
            h0 = ca.atom.side * (lhs - rhs) + X.slack(lhs, rhs)
            now[i] = (h0 > 0).astype(np.int8)
            leaf[i] = np.where(h0 > 0, 2, 0).astype(np.int8)
            if ca.atom.path == A.CLOSED and ca.atom.poly:
                _, rate, accel = self._poly(fam, ca, members, v, None)
                times[i] = X.fall_time2(h0, rate, accel)
            elif ca.atom.path == A.CLOSED:
                _, rate, alpha = self._closed(fam, ca, members, v, w, None, lhs - rhs)
                if ca.atom.quadratic:
                    accel = ca.atom.side * evaluate(fam, ca.deriv, members, self.kin.accels(v), strict=False)
                    times[i] = X.fall_time2(h0, rate, accel)
                else:
                    times[i] = X.fall_time(h0, rate, alpha)
        for i, alive in X.open_atoms(cond.cond.tree, leaf, shape).items():
            if i in times:
                self._keep(best, "invariant", None, i, np.where(alive, times[i], INF), t)
        return ~X.truth(cond.cond.tree, now, shape)[0]

    # one component, one binding: the same in Python floats

    def _sides1(self, ca: CAtom, env) -> tuple[float, float]:
        """``sides`` of an atom for one component and binding (``env``), remembered during
        a refresh for the atoms with the same sides (``CAtom.same``: a guard's ``x <= 0``
        and the invariant's ``x >= 0``)."""
        key = (ca.same, env)
        hit = self.memo.get(key)
        if hit is None:
            hit = self.memo[key] = sides(ca, env)
        return hit

    def _closed_sides1(self, fam: Family, ca: CAtom, env, v, w) -> tuple[float, float, float, float, float]:
        """A closed-form atom's sides, and its g, g' (sides by ``atom.side``) and alpha for one
        component and binding; the sides and the derivative remembered as ``_sides1``."""
        if ca.row is not None:  # x op what does not move: x, the right-hand side, x's rate
            col = env.cols[ca.row]
            lhs, rhs, side = float(v[col]), value(ca.rhs, env), ca.atom.side
            return lhs, rhs, side * (lhs - rhs), side * float(w[col]), 0.0
        key = (ca.same, env, "d")
        hit = self.memo.get(key)
        if hit is None:
            lhs, rhs = sides(ca, env)
            env.v = w
            d = value(ca.deriv, env)
            env.v = v
            hit = self.memo[key] = (lhs, rhs, d)
        lhs, rhs, d = hit
        alpha = 0.0 if ca.atom.linear is None else float(self.kin.alpha[env.cols[fam.rows[ca.atom.linear]]])
        side = ca.atom.side
        return lhs, rhs, side * (lhs - rhs), side * d, alpha

    def _accel1(self, ca: CAtom, env, v) -> float:
        env.v = self.kin.accels(v)
        accel = ca.atom.side * value(ca.deriv, env)
        env.v = v
        return accel

    def _plan1(self, cond: CCondition) -> tuple | None:
        """For a condition whose atoms are all constant (``committed[target] < k[target]``) or
        "a variable with a constant rate op what does not move" (``c >= trip``, ``x <= W``):
        per atom what ``_guard1`` and ``_invariant1`` read of it, looked up once (they then
        skip the dispatch on its kind); None for any other condition."""
        key = id(cond)
        plan = self._atom_plans.get(key, _UNPLANNED)
        if plan is _UNPLANNED:
            plan = []
            for ca in cond.atoms:
                atom = ca.atom
                if atom.path in (A.CONST, A.EQUALITY):
                    plan.append((ca, None, None, atom.op, atom.side))
                elif atom.path == A.CLOSED and ca.row is not None and atom.side and not (
                        atom.poly or atom.quadratic or atom.linear):
                    fixed = getattr(ca.rhs, "constant_value", None)
                    rhs = float(fixed) if isinstance(fixed, (int, float)) and not isinstance(fixed, bool) else None
                    plan.append((ca, ca.row, rhs, atom.op, atom.side))
                else:
                    plan = None
                    break
            self._atom_plans[key] = plan = tuple(plan) if plan is not None else None
        return plan

    def _atoms1(self, plan: tuple, env, v, w, invariant: bool) -> tuple[list[int], list[int], dict[int, float]]:
        """The atoms of a planned condition (``_plan1``) for one member: each one's value
        (0/1, 2 for a closed one), its status now and the rise times of the closed ones, as
        ``_guard1`` computes them (for an invariant, as ``_invariant1``: the fall times of
        ``g + eps``, and a closed atom's value and status from ``g + eps > 0``)."""
        leaf, now, times = [], [], {}
        cols, memo, slack = env.cols, self.memo, X.SLACK
        for i, (ca, row, fixed, op, side) in enumerate(plan):
            if row is None:  # constant: its sides (shared with the atoms of the same sides), compared
                key = (ca.same, env)
                hit = memo.get(key)
                if hit is None:
                    hit = memo[key] = sides(ca, env)
                lhs, rhs = hit
                here = int(bool(X.compare(op, lhs, rhs)))
                leaf.append(here)
                now.append(here if invariant else _definite1(ca, lhs, rhs))
                continue
            col = cols[row]
            lhs = float(v[col])
            rhs = fixed if fixed is not None else value(ca.rhs, env)
            rate = side * float(w[col])
            if invariant:  # (as _invariant1: h0 is g + eps, left when it falls to 0)
                h0 = side * (lhs - rhs) + slack * max(1.0, abs(lhs), abs(rhs))
                now.append(int(h0 > 0))
                leaf.append(2 if h0 > 0 else 0)
                times[i] = h0 / -rate if h0 > 0 and rate < 0 else INF  # (fall_time1 at alpha 0)
                continue
            g0 = side * (lhs - rhs)
            times[i] = -g0 / rate if g0 < 0 and rate > 0 else INF  # (rise_time1 at alpha 0)
            leaf.append(2)
            if lhs != lhs or rhs != rhs:  # (_definite1, with g0 its g)
                now.append(2)
            elif ca.exact:
                now.append(1 if X.compare(op, lhs, rhs) else 0)
            elif ca.atom.opaque:
                now.append(2)
            else:
                eps = slack * max(1.0, abs(lhs), abs(rhs))
                now.append(1 if g0 > eps else (0 if g0 < -eps else 2))
        return leaf, now, times

    def _guard1(self, fam: Family, cg: CGuard, member: int, t, v, w, best: list[Hit]) -> bool:
        """``_guard`` for one component and one binding, in Python floats."""
        env = fam.env1(member, v, cg.binding1)
        plan = self._plan1(cg.cond)
        if plan is not None:
            leaf, now, times = self._atoms1(plan, env, v, w, False)
            return self._guard1_tail(cg, t, leaf, now, times, best)
        atoms = cg.cond.atoms
        leaf, now, times = [2] * len(atoms), [2] * len(atoms), {}
        for i, ca in enumerate(atoms):
            path = ca.atom.path
            if path in (A.CONST, A.EQUALITY):
                lhs, rhs = self._sides1(ca, env)
                leaf[i] = int(bool(X.compare(ca.atom.op, lhs, rhs)))
                now[i] = _definite1(ca, lhs, rhs)
                continue
            if path == A.CLOSED and ca.atom.poly:
                g0, rate, accel = self._poly1(ca, env, v)
                times[i] = X.rise_time2_1(g0, rate, accel)
                rhs = value(ca.rhs, env)
                phi = ca.atom.side * g0
                now[i] = _definite1(ca, phi + rhs, rhs, abs(phi) + abs(rhs))
            elif path == A.CLOSED:
                lhs, rhs, g0, rate, alpha = self._closed_sides1(fam, ca, env, v, w)
                if ca.atom.quadratic:
                    times[i] = X.rise_time2_1(g0, rate, self._accel1(ca, env, v))
                else:
                    times[i] = X.rise_time1(g0, rate, alpha)
                now[i] = _definite1(ca, lhs, rhs)
        return self._guard1_tail(cg, t, leaf, now, times, best)

    def _guard1_tail(self, cg: CGuard, t, leaf, now, times, best: list[Hit]) -> bool:
        """The earliest crossing into ``best`` and whether the guard may hold now, from its
        atoms' values, statuses and rise times (see _guard1)."""
        floor = self._floor
        if cg.cond.conjunction:  # open where no atom is false: every closed atom then
            if 0 not in leaf:
                for i, tau in times.items():
                    when = t + tau
                    if when <= floor:  # (after an event where nothing fired: see events.after_event)
                        when = X.after_event(t, tau, floor)
                    if when < best[0].t:
                        best[0] = Hit(when, "guard", cg, 0, i)
            return 0 not in now
        groups = cg.cond.groups
        for i in X.open_groups1(groups, leaf) if groups is not None else X.open_atoms1(cg.cond.cond.tree, leaf):
            if i in times:
                when = t + times[i]
                if when <= floor:  # (as above)
                    when = X.after_event(t, times[i], floor)
                if when < best[0].t:
                    best[0] = Hit(when, "guard", cg, 0, i)
        return (X.status_groups1(groups, now) if groups is not None else X.status1(cg.cond.cond.tree, now)) != 0

    def _invariant1(self, fam: Family, cond: CCondition, member: int, t, v, w,
                    chain: list | None = None) -> tuple[Hit, bool]:
        """The invariant's exit and whether it is violated now, for one member; with
        ``chain``, its successive earliest exits appended to it (see _repeated)."""
        env = fam.env1(member, v)
        plan = self._plan1(cond)
        if plan is not None:
            leaf, now, times = self._atoms1(plan, env, v, w, True)
            return self._invariant1_tail(cond, t, leaf, now, times, chain)
        leaf, now, times = [0] * len(cond.atoms), [0] * len(cond.atoms), {}
        for i, ca in enumerate(cond.atoms):
            if ca.atom.path == A.CLOSED and not ca.atom.poly:
                lhs, rhs, _, rate, alpha = self._closed_sides1(fam, ca, env, v, w)
            else:
                lhs, rhs = self._sides1(ca, env)
            if ca.atom.path in (A.CONST, A.EQUALITY):
                leaf[i] = now[i] = int(bool(X.compare(ca.atom.op, lhs, rhs)))
                continue
            h0 = ca.atom.side * (lhs - rhs) + X.SLACK * max(1.0, abs(lhs), abs(rhs))  # (+ slack1)
            now[i] = int(h0 > 0)
            leaf[i] = 2 if h0 > 0 else 0
            if ca.atom.path == A.CLOSED and ca.atom.poly:
                _, rate, accel = self._poly1(ca, env, v)
                times[i] = X.fall_time2_1(h0, rate, accel)
            elif ca.atom.path == A.CLOSED:
                if ca.atom.quadratic:
                    times[i] = X.fall_time2_1(h0, rate, self._accel1(ca, env, v))
                else:
                    times[i] = X.fall_time1(h0, rate, alpha)
        return self._invariant1_tail(cond, t, leaf, now, times, chain)

    def _invariant1_tail(self, cond: CCondition, t, leaf, now, times, chain: list | None) -> tuple[Hit, bool]:
        """The exit and whether the invariant is violated, from its atoms (see _invariant1)."""
        best = NO_HIT
        if cond.conjunction:  # as in _guard1; every atom is 0 or 1 now: violated where one is 0
            atoms = list(times) if 0 not in leaf else []
        else:
            groups = cond.groups
            opened = X.open_groups1(groups, leaf) if groups is not None else X.open_atoms1(cond.cond.tree, leaf)
            atoms = [i for i in opened if i in times]
        for i in atoms:
            when = t + times[i]
            if when <= self._floor:  # see refresh
                when = X.nudge_limit(self._floor)
            if when < best.t:
                best = Hit(when, "invariant", None, 0, i)
                if chain is not None:
                    chain.append(best)
        if cond.conjunction:
            return best, 0 in now
        return best, (X.status_groups1(cond.groups, now) if cond.groups is not None else X.status1(cond.cond.tree, now)) != 1

    def _shifted(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The valuations ``POLY_STEP`` after and before the refresh time, along the flows,
        and the refresh valuation and those two side by side (``ahead`` and ``back`` are
        views of the last: see _at_three)."""
        t, v, shifted = self._shift
        if shifted is None:
            n = len(v)
            three = np.concatenate([v, v, v])
            ahead, back = three[n:2 * n], three[2 * n:]
            self.kin.fill(t + POLY_STEP, ahead)
            self.kin.fill(t - POLY_STEP, back)
            shifted = (ahead, back, three)
            self._shift = (t, v, shifted)
        return shifted

    def _poly(self, fam: Family, ca: CAtom, members, v, cg):
        """g, g' and g'' of a degree-2 atom, from its values at t and t ± POLY_STEP (g is a
        quadratic in time along straight legs, so the differences are exact but for rounding)."""
        f0, fa, fb = self._phi_three(fam, ca, members, v, cg)
        side, h = ca.atom.side, POLY_STEP
        return side * f0, side * (fa - fb) / (2 * h), side * (fa - 2 * f0 + fb) / (h * h)

    def _phi_three(self, fam: Family, ca: CAtom, members, v, cg):
        """A degree-2 atom's phi at t, t + POLY_STEP and t - POLY_STEP, once per refresh."""
        def compute():
            three = self._at_three(fam, ca, members, v, cg) if ca.stacks and fam.vectorised else None
            if three is not None:
                return three
            ahead, back, _ = self._shifted()
            return (self._eval(fam, ca.phi, members, v, cg), self._eval(fam, ca.phi, members, ahead, cg),
                    self._eval(fam, ca.phi, members, back, cg))

        return self._once(("three", ca.phi, id(cg.sel) if cg is not None else None, members.tobytes()), compute)

    def _at_three(self, fam: Family, ca: CAtom, members, v, cg):
        """phi at t, t + POLY_STEP and t - POLY_STEP in one evaluation, over the three
        valuations side by side (each member at its columns in each: ``CAtom.stacks``);
        None when that evaluation raises or does not give one value per entry (then the
        three are evaluated one by one, as ``evaluate`` would)."""
        key = (ca.phi, id(v), None if cg is None else id(cg.sel), members.tobytes())  # as _eval's
        if key in self.memo:
            return None  # phi at t is known: the other two one by one cost as much
        env = self._stacked_env(fam, members, cg)
        env.v = self._shifted()[2]
        try:
            x = np.asarray(ca.phi(env), dtype=float)
        except HyautoError:
            return None
        n = len(members)
        if x.shape != (len(cg.bindings) if cg is not None else 1, 3 * n):
            return None
        f0 = x[:, :n]
        self.memo[key] = (f0, v)
        return f0, x[:, n:2 * n], x[:, 2 * n:]

    def _stacked_env(self, fam: Family, members, cg):
        """An environment over ``members`` three times, at their columns in the first,
        second and third valuation of a stacked one (see _at_three)."""
        key = (id(fam), members.tobytes(), None if cg is None else id(cg.sel))
        env = self._stacked.get(key)
        if env is None:
            if len(self._stacked) >= GROUPS_CACHE:
                self._stacked.clear()
            n, cols, starts = self.net.size, fam.cols[:, members], fam.starts[:, members]
            env = self._stacked[key] = FamEnv(
                None, np.concatenate([cols, cols + n, cols + 2 * n], axis=1),
                np.concatenate([starts, starts + n, starts + 2 * n], axis=1),
                [np.tile(p[members], 3) for p in fam.pvalues], cg.sel if cg is not None else (), False)
        return env

    def _poly1(self, ca: CAtom, env, v) -> tuple[float, float, float]:
        ahead, back, _ = self._shifted()
        f0 = value(ca.phi, env)
        env.v = ahead
        fa = value(ca.phi, env)
        env.v = back
        fb = value(ca.phi, env)
        env.v = v
        side, h = ca.atom.side, POLY_STEP
        return side * f0, side * (fa - fb) / (2 * h), side * (fa - 2 * f0 + fb) / (h * h)

    def _closed(self, fam: Family, ca: CAtom, members, v, w, cg, phi=None):
        side = ca.atom.side
        if phi is None:
            phi = (self._eval(fam, ca.lhs, members, v, cg)
                   - self._eval(fam, ca.rhs, members, v, cg))
        rate = side * self._eval(fam, ca.deriv, members, w, cg)
        if ca.atom.linear is None:
            alpha = np.zeros_like(rate)
        else:
            alpha = np.broadcast_to(self.kin.alpha[fam.cols[fam.rows[ca.atom.linear], members]], rate.shape)
        return side * phi, rate, alpha

    def _keep(self, best: list[Hit], kind: str, cg: CGuard | None, atom: int, tau: np.ndarray, t: float) -> None:
        """The earliest of ``tau`` (after ``t``, over bindings) into ``best``, per member;
        after an event where nothing fired, as ``refresh`` says."""
        if self._floor > -INF:
            due = t + tau <= self._floor
            if due.any():  # (a guard's: as events.after_event)
                later = np.where(tau > 0, np.nextafter(self._floor, INF) - t, INF) if kind == "guard" \
                    else X.nudge_limit(self._floor) - t
                tau = np.where(due, later, tau)
        if tau.shape[1] == 1:
            b = int(np.argmin(tau[:, 0]))
            when = t + float(tau[b, 0])
            if when < best[0].t:
                best[0] = Hit(when, kind, cg, b, atom)
            return
        if not np.isfinite(tau).any():
            return
        b = np.argmin(tau, axis=0)
        mins = tau[b, np.arange(tau.shape[1])]
        for g in (mins < INF).nonzero()[0]:
            when = t + mins[g]
            if when < best[g].t:
                best[g] = Hit(when, kind, cg, int(b[g]), atom)

    def _keep_rise2(self, best: list[Hit], cg: CGuard, atom: int, g0, rate, accel, where: np.ndarray, t: float) -> None:
        """``_keep`` of ``events.rise_time2_at``: for a few entries (bindings x members),
        each solved in Python floats and the earliest per member kept (the first binding
        among equal times, as ``_keep``), without the array of rise times."""
        few = where.ravel().nonzero()[0]
        if len(few) > X.SPARSE_ROOTS:
            self._keep(best, "guard", cg, atom, X.rise_time2_at(g0, rate, accel, where), t)
            return
        if not len(few):
            return
        shape, floor = where.shape, self._floor
        n = shape[1]
        soonest: dict[int, tuple[float, int]] = {}  # member -> (rise time, binding)
        g0s, rates, accels = (X.flat_at(x, shape, few) for x in (g0, rate, accel))
        for k, x, y, z in zip(few.tolist(), g0s, rates, accels):  # (bindings in ascending order per member)
            tau = X.rise_time2_1(x, y, z)
            if tau < INF and (tau > 0 or not t + tau <= floor):  # (after an event where nothing fired, see refresh)
                b, g = divmod(k, n)
                if g not in soonest or tau < soonest[g][0]:
                    soonest[g] = (tau, b)
        for g, (tau, b) in soonest.items():
            when = t + tau
            if when <= floor:  # (after an event where nothing fired: see events.after_event)
                when = X.after_event(t, tau, floor)
            if when < best[g].t:
                best[g] = Hit(when, "guard", cg, b, atom)

    # -- which components may have a move

    def possible(self, comps, v: np.ndarray, modes) -> list[int]:
        """The components of ``comps`` that may have an enabled move now, in ascending order.

        A component is left out only when every edge that could start a move (local or
        sender) has a guard that is definitely false: a false comparison further than its
        slack from the boundary, under the and/or structure.  Comparisons within the slack,
        booleans that are not comparisons, and atoms that cannot be evaluated count as
        unknown, so ``compose`` is still asked about everything that may hold.  A group of
        one component, or of a few evaluations, is passed on as it is (``compose`` would
        evaluate as much).  Components refreshed in this very valuation are judged by what
        the refresh found (``maybe``), which applies the same rule.
        """
        out: list[int] = []
        if v is self.fresh_v:
            fresh = [c for c in comps if c in self.fresh]
            out.extend(c for c in fresh if self.maybe[c])
            if len(fresh) == len(comps):
                return sorted(out)
            comps = [c for c in comps if c not in self.fresh]
        if len(comps) == 1:  # a group of one is passed on (below)
            return sorted(out + [int(comps[0])])
        self.memo = {}
        for (f, m), members in self.groups(comps, modes).items():
            fam, cm = self.fams[f], self.fams[f].modes[m]
            work = cm.bindings * len(members)
            if work <= 8 or len(members) == 1:
                out.extend(int(c) for c in fam.comps[members])
                continue
            maybe = np.zeros(len(members), dtype=bool)
            for cg in cm.guards:
                if cg.receiver:
                    continue
                if cg.cond is None:
                    maybe[:] = True
                    break
                shape = (len(cg.bindings), len(members))
                leaf = {i: self._definite(fam, ca, members, v, cg, shape) for i, ca in enumerate(cg.cond.atoms)}
                maybe |= (X.status(cg.cond.cond.tree, leaf, shape) != 0).any(axis=0)
            out.extend(int(c) for c in fam.comps[members[maybe]])
        self.memo = {}
        return sorted(out)

    def _definite(self, fam: Family, ca: CAtom, members, v, cg: CGuard, shape) -> np.ndarray:
        """0 where the atom is false beyond its slack, 1 where true beyond it, else 2."""
        if ca.atom.opaque:
            return np.full(shape, 2, dtype=np.int8)
        return definite(ca, self._eval(fam, ca.lhs, members, v, cg), self._eval(fam, ca.rhs, members, v, cg))

    # -- shared clocks written by a reset

    def rebase(self, pos: np.ndarray, t: float, v: np.ndarray) -> None:
        """Re-reference the shared variables among ``pos`` (written by a step) that have a
        closed-form rate; a component's own variables are re-referenced by its refresh,
        which follows every step that touches it."""
        if not self.shared_rates:
            return
        pos = pos[self.shared_pos[pos]]
        rate = pos[self.kin.cls[pos] == RATE]
        if len(rate):
            self.kin.set(rate, RATE, t, v[rate], self.kin.dref[rate])


class _Chain(list):
    """A guard's ``best`` ([Hit]) that keeps every Hit put in it, in order (see _repeated)."""

    __slots__ = ("hits",)

    def __init__(self):
        super().__init__([NO_HIT])
        self.hits: list[Hit] = []

    def __setitem__(self, i, hit):
        self.hits.append(hit)
        super().__setitem__(i, hit)


def _read_key(reads: tuple, v: np.ndarray) -> bytes | None:
    """The values of the entries ``reads`` names (see Engine._repeat_reads) in ``v``, as
    bytes; None when an element's index is not one of its array's."""
    positions, elements = reads
    key = v[positions].tobytes()
    if not elements:
        return key
    at = []
    for start, size, i in elements:
        k = float(v[i])
        if not (k.is_integer() and 0 <= k < size):
            return None
        at.append(start + int(k))
    return key + v[at].tobytes()


def _replay(chain, t: float) -> Hit:
    """The crossing that the computation at ``t`` finds, from its successive earliest
    crossings at 0 (see Engine._repeated): the first whose time at ``t`` is the earliest."""
    best = NO_HIT
    for hit in chain:
        when = t + hit.t
        if when < best.t:
            best = Hit(when, hit.kind, hit.guard, hit.binding, hit.atom)
    return best


def _entries(net: Network, names) -> set[int]:
    """The valuation entries of the shared variables ``names``."""
    return {i for name in names for i in range(net.shared[name].start, net.shared[name].stop)}


def definite(ca: CAtom, lhs: np.ndarray, rhs: np.ndarray, size: np.ndarray | None = None) -> np.ndarray:
    """0 where ``lhs op rhs`` is false beyond the slack, 1 where true beyond it, else 2 (and
    2 for an opaque atom); an exact atom (``CAtom.exact``: integers) is 0 or 1, and 2 where
    it cannot be evaluated (NaN).  ``size`` bounds the operands' magnitudes when ``lhs`` is
    reconstructed (as phi + rhs): the slack then grows with it, never shrinks."""
    if ca.exact:  # integers: no rounding to allow for, but NaN (not evaluable) is unknown
        out = X.compare(ca.atom.op, lhs, rhs).astype(np.int8)
        unknown = np.isnan(lhs) | np.isnan(rhs)
        if unknown.any():
            out[unknown] = 2
        return out
    if ca.atom.opaque:
        return np.full(np.broadcast(lhs, rhs).shape, 2, dtype=np.int8)
    diff = lhs - rhs
    eps = X.slack(lhs, rhs) if size is None else X.SLACK * np.maximum(1.0, size)
    if ca.atom.side == 0:
        far = np.abs(diff) > eps
        return np.where(far, 0 if ca.atom.op == "==" else 1, 2).astype(np.int8)
    g = ca.atom.side * diff
    return np.where(g > eps, 1, np.where(g < -eps, 0, 2)).astype(np.int8)


def _definite1(ca: CAtom, lhs: float, rhs: float, size: float | None = None) -> int:
    """``definite`` for one component and one binding."""
    if lhs != lhs or rhs != rhs:
        return 2
    if ca.exact:
        return 1 if X.compare(ca.atom.op, lhs, rhs) else 0
    if ca.atom.opaque:
        return 2
    diff = lhs - rhs
    eps = X.SLACK * max(1.0, abs(lhs), abs(rhs)) if size is None else X.SLACK * max(1.0, size)  # (slack1)
    if ca.atom.side == 0:
        if abs(diff) > eps:
            return 0 if ca.atom.op == "==" else 1
        return 2
    g = ca.atom.side * diff
    return 1 if g > eps else (0 if g < -eps else 2)


def sides(ca: CAtom, env) -> tuple[float, float]:
    """``value`` of an atom's two sides for one component (one call where neither raises)."""
    try:
        return float(ca.lhs(env)), float(ca.rhs(env))
    except HyautoError:
        return value(ca.lhs, env), value(ca.rhs, env)


def value(getter, env) -> float:
    """An atom's side for one component: NaN where it cannot be evaluated (see ``evaluate``)."""
    try:
        return float(getter(env))
    except HyautoError:
        return np.nan
