"""hyauto: hybrid automata — a modelling language, networks, simulation and deadlock search."""

from hyauto.errors import HyautoError, HyautoWarning, Span
from hyauto.lang.load import load, loads

__version__ = "0.1.0"


def __getattr__(name: str):
    # hyauto.simulate is hyauto.sim.simulate, imported on first use (scipy stays unloaded until then)
    if name == "simulate":
        from hyauto.sim import simulate

        return simulate
    raise AttributeError(f"module 'hyauto' has no attribute {name!r}")


__all__ = ["HyautoError", "HyautoWarning", "Span", "load", "loads", "simulate", "__version__"]
