"""Output paths: directories and files checked (and tried for writing) before the work
that fills them, never one of the command's inputs; files replaced whole or not at all."""

from __future__ import annotations

import os
import re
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


def file_stem(name: str) -> str:
    """``name`` (a metric's, read from a results file that anyone may have written) as part
    of a file name: every character but letters, digits, ``_`` and ``-`` becomes ``_``, so
    the file stays in its directory (``x/../../escaped`` gives ``x_______escaped``)."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name) or "_"


def not_an_input(target, inputs, what: str) -> None:
    """Refuse ``target`` (the path ``what`` names) when it is one of ``inputs`` (the same
    file under another name included): writing there would destroy the input."""
    t = Path(target)
    for source in inputs:
        if source is None:
            continue
        s = Path(source)
        try:
            same = os.path.samefile(t, s) if t.exists() and s.exists() else t.resolve() == s.resolve()
        except OSError:
            same = False
        if same:
            raise HyautoError(f"{what} {target}: that is the input file {source}; writing there would replace it "
                              f"(choose another name)")


def writable_file(path, what: str) -> None:
    """Try ``path`` for writing, as the write will (for root too): opened for appending,
    which changes nothing in an existing file; a file made by the try is removed."""
    p = Path(path)
    existed = p.exists()
    try:
        with p.open("ab"):
            pass
    except OSError as err:
        raise HyautoError(f"{what} {path}: cannot write there ({err.strerror or err})") from None
    if not existed:
        p.unlink()


def write_atomic(path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same directory, renamed
    over it once complete: a write that fails (a full disk) leaves the old file as it was.
    A symbolic link is followed (the file it names is replaced); the file keeps its mode
    (and its owner, where the process may give it); a read-only file is refused, as a
    write in place would be."""
    import errno
    import tempfile

    target = Path(path).resolve()
    if target.exists() and not os.access(target, os.W_OK):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        if target.exists():
            st = target.stat()
            os.chmod(tmp, st.st_mode & 0o7777)
            if (st.st_uid, st.st_gid) != (os.geteuid(), os.getegid()):
                try:
                    os.chown(tmp, st.st_uid, st.st_gid)
                except PermissionError:  # (only root may give a file away: it is then the writer's)
                    pass
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return Path(path)
