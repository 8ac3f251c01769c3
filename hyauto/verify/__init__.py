"""Verification: explore a network's reachable states and search them.

``hyauto.verify.search`` has the entry points (``deadlock_search``, ``reach_search``,
``predicate``); ``explore`` the breadth-first exploration, ``abstraction`` and ``boxes``
what a state is, ``checks`` the checks over the explored graph, ``replay`` the concrete
confirmation of witnesses, ``witness`` and ``report`` what is printed, ``draw`` the
Graphviz picture; ``queries``, ``liveness``, ``verifier`` and ``answers`` the query
language of ``hyauto verify``.  This module stays light: the CLI reads it at start-up.

The package is also a function: ``hyauto.verify(model_or_path, query, **options)`` is
:func:`hyauto.verify.verifier.verify` (an ``Answer``: satisfied, not satisfied or
inconclusive).
"""

import sys
import types

DEFAULT_MAX_STATES = 200_000


class _Package(types.ModuleType):
    """This package, callable: ``hyauto.verify(...)`` answers a query."""

    def __call__(self, model_or_path, query, **options):
        from hyauto.verify.verifier import verify

        return verify(model_or_path, query, **options)


sys.modules[__name__].__class__ = _Package
