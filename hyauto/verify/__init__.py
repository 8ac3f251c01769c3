"""Verification: explore a network's reachable states and search them.

``hyauto.verify.search`` has the entry points (``deadlock_search``, ``reach_search``,
``predicate``); ``explore`` the breadth-first exploration, ``abstraction`` and ``boxes``
what a state is, ``checks`` the checks over the explored graph, ``replay`` the concrete
confirmation of witnesses, ``witness`` and ``report`` what is printed, ``draw`` the
Graphviz picture.  This module stays light: the CLI reads it at start-up.
"""

DEFAULT_MAX_STATES = 200_000
