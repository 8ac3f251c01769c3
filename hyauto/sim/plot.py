"""Pictures of a trace (PNG, matplotlib's Agg canvas; no pyplot state is touched).

* ``variables.png``: the variables against time, discrete steps marked (mode changes
  only, when there are many);
* ``modes.png``: a mode timeline per component, coloured by mode;
* ``arena.png``: for components with variables ``x`` and ``y``, their paths in the plane.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hyauto.sim.trace import Trace

MAX_PANELS = 8  # variables.png: at most this many variable names
MAX_LINES = 20  # lines per panel (instances of a family)
MAX_ROWS = 40  # modes.png: components shown
MAX_MARKS = 200  # mode switches drawn as vertical lines


def canvas_figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _panels(trace: Trace) -> list[tuple[str, list[int]]]:
    """Columns grouped by name with every index starred: ``robots[*].x``, ``k[*]``;
    the components' variables first, shared ones after."""
    groups: dict[str, list[int]] = {}
    for i, name in enumerate(trace.names):
        groups.setdefault(re.sub(r"\[\d+\]", "[*]", name), []).append(i)
    ordered = sorted(groups.items(), key=lambda kv: "." not in kv[0])
    return ordered[:MAX_PANELS]


def plot_variables(trace: Trace, path: Path) -> Path:
    panels = _panels(trace)
    fig = canvas_figure(9, 1.8 * max(len(panels), 1) + 0.6)
    axes = fig.subplots(max(len(panels), 1), 1, sharex=True, squeeze=False)[:, 0]
    switches = sorted({e.t for e in trace.events})
    if len(switches) > MAX_MARKS:  # too many to draw: mark the changes of mode only
        switches = sorted({e.t for e in trace.events if e.source != e.target})
    for ax, (label, cols) in zip(axes, panels):
        for i in cols[:MAX_LINES]:
            ax.plot(trace.t, trace.data[:, i], lw=1, label=trace.names[i] if len(cols) == 1 else None)
        if len(switches) <= MAX_MARKS:
            for t in switches:
                ax.axvline(t, color="0.6", lw=0.6, ls="--")
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t")
    fig.suptitle(f"{trace.model}: {trace.status}", fontsize=10)
    fig.savefig(path, dpi=110)
    return path


def plot_modes(trace: Trace, path: Path) -> Path:
    rows = list(range(min(len(trace.components), MAX_ROWS)))
    fig = canvas_figure(9, 0.35 * len(rows) + 1.4)
    ax = fig.subplots()
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    seen: dict[str, int] = {}
    t = trace.t
    for r in rows:
        modes = trace.mode_index[:, r]
        names = trace.mode_names[r]
        if not len(t):
            continue
        starts = np.flatnonzero(np.r_[True, modes[1:] != modes[:-1]])
        ends = np.r_[starts[1:], len(t) - 1]
        for s, e in zip(starts, ends):
            name = names[modes[s]]
            colour = cmap(seen.setdefault(name, len(seen)) % 10)
            ax.broken_barh([(t[s], max(t[e] - t[s], 0.0))], (r - 0.4, 0.8), facecolors=colour)
    ax.set_yticks(rows, [trace.components[r] for r in rows], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("t")
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=cmap(k % 10), label=n) for n, k in seen.items()], fontsize=7,
              loc="upper right", ncols=min(len(seen), 5))
    ax.set_title("modes", fontsize=10)
    fig.savefig(path, dpi=110)
    return path


def planar(trace: Trace) -> list[tuple[str, int, int]]:
    """Components with variables ``x`` and ``y``: (component, x column, y column)."""
    cols = {name: i for i, name in enumerate(trace.names)}
    return [(c, cols[f"{c}.x"], cols[f"{c}.y"]) for c in trace.components if f"{c}.x" in cols and f"{c}.y" in cols]


def plot_arena(trace: Trace, path: Path) -> Path:
    fig = canvas_figure(6.5, 6.5)
    ax = fig.subplots()
    for comp, xi, yi in planar(trace):
        line, = ax.plot(trace.data[:, xi], trace.data[:, yi], lw=0.8, alpha=0.8)
        ax.plot(trace.data[:1, xi], trace.data[:1, yi], "o", ms=3, color=line.get_color())
        ax.plot(trace.data[-1:, xi], trace.data[-1:, yi], "s", ms=4, color=line.get_color())
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title("paths (o start, \u25a1 end)", fontsize=10)
    fig.savefig(path, dpi=110)
    return path


def plot(trace: Trace, directory: str | Path) -> list[Path]:
    """Write the pictures of ``trace`` into ``directory``; return their paths."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = [plot_variables(trace, out / "variables.png"), plot_modes(trace, out / "modes.png")]
    if planar(trace):
        paths.append(plot_arena(trace, out / "arena.png"))
    return paths
