"""What a notebook shows of hyauto's results: small HTML tables, SVG when Graphviz is
there, and pandas DataFrames when pandas is (``pip install 'hyauto[pandas]'``).

IPython calls ``_repr_html_`` and ``_repr_svg_`` to display an object; a method that
returns None makes it fall back to the text (``repr``), which is what a diagram does when
the Graphviz ``dot`` program is missing.  Nothing here is imported by the engines.
"""

from __future__ import annotations

import html
from typing import Iterable, Sequence

from hyauto.errors import HyautoError

MAX_ROWS = 10  # rows of a table shown before "... N more"


def cell(value) -> str:
    """A value as the model language writes it: true/false, numbers to 6 significant digits."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return "-" if value is None else str(value)


def table(header: Sequence[str], rows: Iterable[Sequence], limit: int = MAX_ROWS) -> str:
    """An HTML table of at most ``limit`` rows (a last row says how many were left out)."""
    rows = list(rows)
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(cell(v))}</td>" for v in row) + "</tr>"
                   for row in rows[:limit])
    if len(rows) > limit:
        body += f'<tr><td colspan="{len(header)}">... {len(rows) - limit} more</td></tr>'
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def card(title: str, status: str, reason: str | None, facts: dict, tables: Iterable[str] = ()) -> str:
    """A result as HTML: a title with its status in bold, the reason, a line of facts, tables."""
    facts_line = ", ".join(f"{html.escape(k)} {html.escape(cell(v))}" for k, v in facts.items())
    parts = [f"<div><p><code>{html.escape(title)}</code>: <b>{html.escape(status)}</b>"
             + (f" &mdash; {html.escape(reason)}" if reason else "") + "</p>"]
    if facts_line:
        parts.append(f"<p>{facts_line}</p>")
    parts.extend(tables)
    return "".join(parts) + "</div>"


def svg(dot_source: str) -> str | None:
    """The SVG of a DOT text, or None when Graphviz cannot draw it (``dot`` missing)."""
    import subprocess

    from hyauto.render import dot_svg

    try:
        return dot_svg(dot_source)
    except (HyautoError, OSError, subprocess.CalledProcessError):
        return None


def diagram_svg(item) -> str | None:
    """The SVG of a Model's or an Automaton's diagram, or None when it cannot be drawn."""
    from hyauto.render import automaton_dot, model_dot
    from hyauto.model.ir import Automaton

    return svg(automaton_dot(item) if isinstance(item, Automaton) else model_dot(item))


def pandas():
    """The pandas module, or a HyautoError that says how to install it."""
    try:
        import pandas as pd
    except ImportError:
        raise HyautoError("to_dataframe() needs pandas, an optional dependency of hyauto: "
                          "pip install 'hyauto[pandas]' (or pip install pandas)") from None
    return pd
