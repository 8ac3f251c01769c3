"""A trace in a notebook: ``_repr_html_`` (status, reason, a small plot, the first events), a pandas
DataFrame of the samples, and matplotlib Figures of the variables (:class:`TraceView`,
which :class:`~hyauto.sim.trace.Trace` inherits)."""

from __future__ import annotations

import re
from typing import Iterable

import numpy as np

from hyauto import notebook
from hyauto.errors import HyautoError, UnknownName

MAX_LEGEND = 8  # lines in one panel that a legend still labels one by one
MAX_MARKS = 200  # discrete steps marked (the first ones)
HTML_PANELS = 3  # panels of the small plot in a trace's HTML view


class TraceView:
    """The notebook side of a Trace (it has ``status``, ``reason``, ``t``, ``data``,
    ``names``, ``components``, ``mode_index``, ``mode_names``, ``events``...)."""

    def _repr_html_(self) -> str:
        facts = {"t_end": self.t_final, "transitions": self.transitions, "events": len(self.events),
                 "samples": len(self.t), "seed": self.seed}
        facts.update(self.params)
        events = [(e.t, e.j, e.component, e.edge + (f" {e.binding}" if e.binding else ""), f"{e.source} -> {e.target}",
                   e.sync) for e in self.events]
        tables = [notebook.table(["t", "j", "component", "edge", "modes", "sync"], events)] if events else []
        return notebook.card(self.model or "trace", self.status, self.reason, facts, [self._small_plot(), *tables])

    def _small_plot(self) -> str:
        """An inline SVG of the first few variables ('' for a trace without samples or variables)."""
        import io

        panels = [name for name, _ in self._selected(None)][:HTML_PANELS]
        if not panels or not len(self.t):
            return ""
        fig = self.plot(variables=panels)
        fig.set_size_inches(6, 1.1 * len(panels) + 0.6)
        text = io.StringIO()
        fig.savefig(text, format="svg")
        svg = text.getvalue()
        return svg[svg.index("<svg"):]

    def to_dataframe(self):
        """The samples as a pandas DataFrame: ``t``, ``j``, one ``COMPONENT.mode`` column of
        mode names per component, one column per variable (needs pandas:
        ``pip install 'hyauto[pandas]'``)."""
        pd = notebook.pandas()
        columns = {"t": self.t, "j": self.j}
        for c, component in enumerate(self.components):
            columns[f"{component}.mode"] = np.array(self.mode_names[c], dtype=object)[self.mode_index[:, c]]
        for i, name in enumerate(self.names):
            columns[name] = self.data[:, i]
        return pd.DataFrame(columns)

    def _selected(self, variables) -> list[tuple[str, list[int]]]:
        """Panels of columns: one per name (``robots[*].x`` stands for every robot's x)."""
        if variables is None:
            groups: dict[str, list[int]] = {}
            for i, name in enumerate(self.names):
                groups.setdefault(re.sub(r"\[\d+\]", "[*]", name), []).append(i)
            return sorted(groups.items(), key=lambda kv: "." not in kv[0])
        if isinstance(variables, str) or not isinstance(variables, Iterable):
            raise HyautoError(f"variables takes a list of variable names (e.g. ['ball.h']), not {variables!r}")
        panels = []
        for name in variables:
            if not isinstance(name, str):
                raise HyautoError(f"variables takes names (str), not {type(name).__name__} {name!r}")
            pattern = re.compile(re.escape(name).replace(r"\[\*\]", r"\[\d+\]") + r"\Z")
            cols = [i for i, n in enumerate(self.names) if pattern.match(n)]
            if not cols:
                raise UnknownName(f"no variable '{name}' in the trace (recorded: {', '.join(self.names[:20])}"
                                  f"{', ...' if len(self.names) > 20 else ''})")
            panels.append((name, cols))
        return panels

    def plot(self, ax=None, variables: Iterable[str] | None = None):
        """Plot variables against time; return the matplotlib Figure.

        ``variables`` names them (``"ball.h"``; ``"robots[*].x"`` for a family); the default
        is every variable, one panel per name.  With ``ax`` (a matplotlib Axes) every line
        goes on it and its figure is returned; otherwise a new Figure has one panel per
        name.  Discrete steps are marked by dashed vertical lines, and the title gives the
        model and the status.
        """
        panels = self._selected(variables)
        if ax is None:
            from hyauto.sim.plot import canvas_figure

            fig = canvas_figure(8, 1.8 * max(len(panels), 1) + 0.6)
            axes = list(fig.subplots(max(len(panels), 1), 1, sharex=True, squeeze=False)[:, 0])
        else:
            fig, axes = ax.figure, [ax] * len(panels)
        for axis, (label, cols) in zip(axes, panels):
            for i in cols:
                axis.plot(self.t, self.data[:, i], lw=1, label=self.names[i])
            if ax is None:
                axis.set_ylabel(label, fontsize=8)
            axis.grid(alpha=0.3)
        shown = list(dict.fromkeys(axes))  # (each axes once: with ax, every panel is ax)
        for axis in shown:
            lines = len(axis.get_lines())
            if (lines > 1 or ax is not None) and lines <= MAX_LEGEND:
                axis.legend(fontsize=7, loc="best")
        for t in sorted({e.t for e in self.events})[:MAX_MARKS]:
            for axis in shown:
                axis.axvline(t, color="0.7", lw=0.5, ls="--")
        axes[-1].set_xlabel("t")
        fig.suptitle(f"{self.model or 'trace'}: {self.status}", fontsize=10)
        return fig
