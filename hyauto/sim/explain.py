"""``--explain``: which path each flow, guard and invariant takes in the simulator."""

from __future__ import annotations

from hyauto.network import Network
from hyauto.sim import analysis as A
from hyauto.sim.family import Family, families

_PATH = {
    A.CONST: "constant during a flow",
    A.CLOSED: "closed form",
    A.NUMERIC: "numeric (sampled at the integrator's steps, located by brentq)",
    A.EQUALITY: "equality over moving values: holds at isolated instants only, never located",
}
_FLOW = {
    A.RATE: "closed form (constant rate)",
    A.QUADRATIC: "closed form (x' affine in constant-rate variables: quadratic in time)",
    A.LINEAR: "closed form (x' = a·x + b, exponential)",
    A.ODE: "integrated numerically",
}


def _who(fam: Family, net: Network) -> str:
    names = [net.components[int(c)].name for c in fam.comps]
    if len(names) == 1:
        return f"{names[0]} ({fam.template.name})"
    how = "evaluated together as numpy arrays" if fam.vectorised else "evaluated one at a time (local arrays)"
    return f"{names[0]} .. {names[-1]} ({fam.template.name}, {len(names)} components, {how})"


def _atoms(cond: A.Condition) -> list[str]:
    return [f"{a.text}: {_PATH[a.path]}{' (quadratic in time)' if a.poly or a.quadratic else ''}" for a in cond.atoms]


def explain(net: Network, exact: bool = True, stats: dict | None = None) -> str:
    """A report of the simulator's plan for every family and mode of ``net``."""
    fams, _, _ = families(net, exact)
    lines = []
    for fam in fams:
        lines.append(_who(fam, net))
        for cm in fam.modes:
            plan = cm.plan
            lines.append(f"  mode {plan.mode}")
            for fp in plan.flows:
                lines.append(f"    flow {fp.text}: {_FLOW[fp.kind]}")
            clocks = [n for n in fam.clocks]
            if clocks:
                lines.append(f"    clocks {', '.join(clocks)}: {'closed form (rate 1)' if exact else 'integrated numerically'}")
            if plan.invariant is not None:
                lines.append(f"    invariant {plan.invariant.text}")
                lines.extend(f"      {x}" for x in _atoms(plan.invariant))
            for cg in cm.guards:
                edge = fam.template.edges[cg.edge]
                label = edge.name or f"{edge.source}->{edge.target}"
                note = "" if cg.watch else " (broadcast receiver: evaluated when its sender fires, not watched)"
                cond = cg.cond.cond if cg.cond is not None else None
                if cond is None:
                    lines.append(f"    edge {label}: no guard{note}")
                    continue
                lines.append(f"    edge {label}: when {cond.text}{note}")
                if cg.watch:
                    lines.extend(f"      {x}" for x in _atoms(cond))
    if stats:
        lines.append("run: " + ", ".join(f"{v} {k}" for k, v in stats.items()))
    return "\n".join(lines)
