"""hyauto: hybrid automata — a modelling language, networks, simulation and deadlock search.

The public API (each raises :class:`HyautoError` on a mistake in a model or an argument):

* ``hyauto.load(path, params=None)`` / ``hyauto.loads(text, filename, params=None)``:
  a checked :class:`hyauto.model.ir.Model`; ``hyauto.builder`` makes one in Python;
* ``hyauto.simulate(model_or_path, t_end, seed=0, ...)``: a :class:`hyauto.sim.Trace`;
* ``hyauto.network.build_network(model)``: the executable network the verifier takes;
* ``hyauto.verify(model_or_path, query, params=None, max_states=...)``: the answer to a
  query (``'A[] not deadlock'``, ``'E<> p'``, ``'p --> q'``...): satisfied, not satisfied
  or inconclusive, with a witness or counterexample;
* ``hyauto.verify.search.deadlock_search(net)``, ``reach_search(net, predicate(model,
  net, text), text)``: an ``Outcome`` (``.report``, ``.graph``, ``.finding``);
* ``hyauto.experiments.sweep(path, grid, runs, t_end, out)``, ``load_results(out)`` and
  ``hyauto.experiments.figures.figures(rows, out)``: parameter sweeps and their figures.
"""

from hyauto.errors import HyautoError, HyautoWarning, Span

__version__ = "0.1.0"

# Imported on first use, so that ``import hyauto`` (and ``hyauto --help``) loads neither
# the parser nor numpy, and scipy stays unloaded until something is simulated.
_LAZY = {"load": "hyauto.lang.load", "loads": "hyauto.lang.load", "simulate": "hyauto.sim"}


def __getattr__(name: str):
    import importlib

    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name == "verify":  # the package hyauto.verify, which is callable: hyauto.verify(model, query)
        return importlib.import_module("hyauto.verify")
    raise AttributeError(f"module 'hyauto' has no attribute {name!r}")


def __dir__() -> list[str]:
    # the lazily imported names too (tab completion in a notebook lists dir())
    return sorted(set(globals()) | set(_LAZY) | {"verify"})


__all__ = ["HyautoError", "HyautoWarning", "Span", "load", "loads", "simulate", "verify", "__version__"]
