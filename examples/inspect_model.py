"""Inspect the bundled models through hyauto's public Python API.

Loads a model, lists its automata, modes and edges (guards printed in the language's
own syntax), overrides a parameter, and draws the robot's role diagram (the paper's
Figure 2) into the current directory.

    python examples/inspect_model.py
"""

from __future__ import annotations

from pathlib import Path

import hyauto
from hyauto.lang.printer import format_expr, format_sync
from hyauto.render import render

MODELS = Path(__file__).resolve().parent.parent / "models"


def describe(model: hyauto.model.Model) -> None:
    params = ", ".join(f"{p.name} = {format_expr(p.value)}" for p in model.params)
    print(f"{model.filename}: params {params}")
    for automaton in model.automata:
        print(f"automaton {automaton.name}")
        for mode in automaton.modes:
            markers = [word for word, on in (("initial", mode.initial), ("final", mode.final), ("urgent", mode.urgent)) if on]
            print(f"  mode {mode.name}" + (f" ({', '.join(markers)})" if markers else ""))
        for edge in automaton.edges:
            name = f"{edge.name}: " if edge.name else ""
            selects = "".join(f" select {s.var} in {format_expr(s.lo)}..{format_expr(s.hi)}" for s in edge.selects)
            guard = format_expr(edge.guard) if edge.guard is not None else "true"
            sync = f" on {format_sync(edge.sync)}" if edge.sync is not None else ""
            kind = f" [{edge.kind}]" if edge.kind else ""
            print(f"  edge {name}{edge.source} -> {edge.target}{selects} when {guard}{sync}{kind}")


def main() -> None:
    describe(hyauto.load(MODELS / "thermostat.ha"))

    ball = hyauto.load(MODELS / "bouncing_ball.ha", params={"e": 0.5})
    restitution = next(p for p in ball.params if p.name == "e")
    print(f"bouncing ball with e overridden: e = {format_expr(restitution.value)}")

    robots = hyauto.load(MODELS / "cooperative_transport.ha")
    describe(robots)
    try:
        path = render(robots, "robot.svg", automaton="Robot")
    except hyauto.HyautoError as err:
        print(f"no SVG ({err}); writing the DOT source instead")
        path = render(robots, "robot.dot", automaton="Robot")
    print(f"role diagram written to {path}")


if __name__ == "__main__":
    main()
