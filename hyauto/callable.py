"""Modules that are also functions of the top-level API.

``hyauto.render`` and ``hyauto.compose`` are modules (the engines' code) and, called,
the functions of :mod:`hyauto.api` of the same name: a module imported as
``hyauto.NAME`` is bound to that attribute of the package, so the module itself has to
be the function (as the package ``hyauto.verify`` is).
"""

from __future__ import annotations

import sys
import types


class _CallableModule(types.ModuleType):
    """A module whose call is ``hyauto.api.<its last name>``."""

    def __call__(self, *args, **kwargs):
        from hyauto import api

        return getattr(api, self.__name__.rsplit(".", 1)[1])(*args, **kwargs)


def make_callable(module_name: str) -> None:
    """Make the module ``module_name`` (``hyauto.render``) callable as its API function."""
    sys.modules[module_name].__class__ = _CallableModule
