"""Output directories: checked, made and tried for writing before the work that fills them."""

from __future__ import annotations

import os
from pathlib import Path

from hyauto.errors import HyautoError


def output_directory(path, what: str) -> Path:
    """The directory ``path`` (a str or a Path), made with its parents, where a file could
    be written: a path that cannot hold the outputs fails at once, before any work, with
    an error naming ``what`` (the option or argument it came from: ``--out``, ``out``)."""
    if not isinstance(path, (str, os.PathLike)):
        raise HyautoError(f"{what} must be the path of a directory (a str or a Path), not {type(path).__name__} {path!r}")
    if isinstance(path, str) and not path:
        raise HyautoError(f"{what} needs a directory, not ''")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise HyautoError(f"{what} {path}: is a file, not a directory")
    import tempfile  # (only for the commands that write: not at start-up)

    try:
        p.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=p):
            pass
    except OSError as err:
        raise HyautoError(f"{what} {path}: cannot write there ({err.strerror or err})") from None
    return p
