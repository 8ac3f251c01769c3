"""The models bundled with hyauto: ``names()`` lists them, ``path(name)`` finds one.

The command line reaches them as ``builtin:NAME`` wherever it takes a model or query file
(``hyauto check builtin:bouncing_ball``); so do :func:`hyauto.load` and every function of
the top-level API that takes a path.  In a checkout (or an unpacked sdist) they are the
files of ``models/``; an installed wheel carries the same files as ``hyauto/_models/``.

>>> import hyauto.models
>>> "bouncing_ball" in hyauto.models.names()
True
>>> hyauto.models.path("bouncing_ball").name
'bouncing_ball.ha'
"""

from __future__ import annotations

import difflib
import os
from pathlib import Path

from hyauto.errors import HyautoError

PREFIX = "builtin:"
SUFFIXES = (".ha", ".q")  # models and their query files


def directory() -> Path:
    """The directory that holds the bundled models."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "_models", here.parent / "models"):  # installed wheel, then checkout
        if candidate.is_dir() and any(candidate.glob("*.ha")):
            return candidate
    raise HyautoError(f"the bundled models are missing: neither {here / '_models'} nor {here.parent / 'models'} "
                      "holds .ha files (reinstall hyauto)")


def names() -> list[str]:
    """The names of the bundled models (without ``.ha``), sorted.

    >>> import hyauto.models
    >>> hyauto.models.names()[:2]
    ['bouncing_ball', 'cooperative_transport']
    """
    return sorted(p.stem for p in directory().glob("*.ha"))


def path(name: str) -> Path:
    """The file of the bundled model ``name`` (``"bouncing_ball"`` is ``bouncing_ball.ha``;
    ``"dining_philosophers.q"`` names a query file); an unknown name raises
    :class:`HyautoError` with the names there are.

    >>> import hyauto.models
    >>> hyauto.models.path("dining_philosophers.q").name
    'dining_philosophers.q'
    """
    if not isinstance(name, str):
        raise HyautoError(f"a bundled model's name is a str, not {type(name).__name__} {name!r}")
    file = name if name.endswith(SUFFIXES) else f"{name}.ha"
    found = directory() / file
    if "/" in file or os.sep in file or not found.is_file():
        files = sorted(p.name for p in directory().iterdir() if p.suffix in SUFFIXES)
        close = difflib.get_close_matches(file, files, n=1)
        hint = f" (did you mean '{Path(close[0]).stem if close[0].endswith('.ha') else close[0]}'?)" if close else ""
        raise HyautoError(f"no bundled model '{name}'{hint}; the bundled models are {', '.join(names())}")
    return found


def resolve(source: str | os.PathLike) -> str | os.PathLike:
    """``builtin:NAME`` as the path of the bundled file, any other path as it is."""
    if isinstance(source, str) and source.startswith(PREFIX):
        return path(source[len(PREFIX):])
    return source


def is_builtin(source) -> bool:
    """Whether ``source`` is a ``builtin:NAME`` reference (not a file of the user's)."""
    return isinstance(source, str) and source.startswith(PREFIX)
