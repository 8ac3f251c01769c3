"""hyauto: hybrid automata — a modelling language, networks, simulation and deadlock search.

The public API (docs/api.md; each function takes a Model or the path of a ``.ha`` file,
``builtin:NAME`` for a bundled model, and raises :class:`HyautoError` on a mistake):
``load``/``loads`` (a checked Model; the checker's warnings through :mod:`warnings`),
``check`` (errors and warnings), ``simulate`` (a Trace), ``deadlock`` and ``reach`` (a
search's Outcome), ``verify`` (the answer to a query), ``compose`` (the product),
``render`` (a Diagram), ``sweep`` (a SweepResult); ``hyauto.models`` the bundled models,
``hyauto.builder`` models made in Python.
"""

from hyauto.errors import HyautoError, HyautoWarning, Span

__version__ = "0.1.0"

# Imported on first use, so that ``import hyauto`` loads neither the parser nor numpy,
# and scipy, networkx and matplotlib stay unloaded until something needs them.
_LAZY = {name: "hyauto.api" for name in
         ("load", "loads", "check", "simulate", "deadlock", "reach", "sweep")}
# Submodules, imported on first use; verify, compose and render are callable, as the API
# functions of their names: hyauto.verify(model, query), hyauto.render(model, out).
_MODULES = ("verify", "compose", "render", "models", "builder")


def __getattr__(name: str):
    import importlib

    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _MODULES:
        return importlib.import_module(f"hyauto.{name}")
    raise AttributeError(f"module 'hyauto' has no attribute {name!r}")


def __dir__() -> list[str]:
    # the lazily imported names too (tab completion in a notebook lists dir())
    return sorted(set(globals()) | set(_LAZY) | set(_MODULES))


__all__ = ["HyautoError", "HyautoWarning", "Span", *_LAZY, "verify", "compose", "render", "models", "__version__"]
