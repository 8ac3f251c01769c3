"""Modules that are also functions of the top-level API.

``hyauto.render``, ``hyauto.compose`` (modules: the engines' code) and the package
``hyauto.verify`` are, called, the API functions of their names: a module imported as
``hyauto.NAME`` is bound to that attribute of the package, so the module itself has to
be the function.
"""

from __future__ import annotations

import importlib
import sys
import types


class _CallableModule(types.ModuleType):
    """A module whose call is the function its ``_api_function`` names (imported then)."""

    def __call__(self, *args, **kwargs):
        module, name = self.__dict__["_api_function"]
        return getattr(importlib.import_module(module), name)(*args, **kwargs)


def make_callable(module_name: str, function: str) -> None:
    """Make the module ``module_name`` (``hyauto.render``) callable as ``function``
    (``"hyauto.api:render"``), which is imported on the first call."""
    module = sys.modules[module_name]
    module._api_function = tuple(function.split(":"))
    module.__class__ = _CallableModule
