"""hyauto: hybrid automata — a modelling language, networks, simulation and deadlock search."""

from hyauto.errors import HyautoError, HyautoWarning, Span
from hyauto.lang.load import load, loads

__version__ = "0.1.0"

__all__ = ["HyautoError", "HyautoWarning", "Span", "load", "loads", "__version__"]
