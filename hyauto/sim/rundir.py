"""A run's output directory holds one run's files, as a set.

``hyauto simulate --out D`` into a directory that holds an earlier run replaces that
run: the files it wrote (those its ``summary.json`` lists under ``"files"``) are removed
first, so that no plot or trace of the earlier run stays beside the new one; any other
file in ``D`` is left alone.  ``summary.json`` is written last: a directory without one
holds no complete run.  (Chosen over refusing the directory unless ``--force``: re-running
into the same directory, as ``make demo`` does, is the common case, and nothing but the
run's own files is ever touched.)
"""

from __future__ import annotations

import json
from pathlib import Path

SUMMARY = "summary.json"

# What a run wrote before summary.json listed its files (hyauto 0.1.0 runs).
_EARLIER = ("summary.json", "events.csv", "trace.csv", "trace.npz", "variables.png", "modes.png", "arena.png")


def read_summary(directory: Path) -> dict | None:
    """The summary.json of the run in ``directory``, or None when there is none (or it is
    not a run's summary)."""
    try:
        summary = json.loads((directory / SUMMARY).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) and "status" in summary else None


def run_files(directory: Path) -> list[Path]:
    """The files of the run saved in ``directory``: plain names listed by its summary
    (never a path leading elsewhere), or the names runs wrote before summaries listed them."""
    summary = read_summary(directory)
    if summary is None:
        return []
    names = summary.get("files")
    if not isinstance(names, list):
        names = [*_EARLIER, *(p.name for p in directory.glob("snapshot_*.png"))]
    plain = {n for n in names if isinstance(n, str) and n and Path(n).name == n and n not in (".", "..")}
    return [directory / n for n in sorted(plain) if (directory / n).is_file() and not (directory / n).is_symlink()]


def clear(directory: Path) -> None:
    """Remove the files of the run saved in ``directory`` (its summary.json last)."""
    files = run_files(directory)
    for path in sorted(files, key=lambda p: p.name == SUMMARY):
        path.unlink(missing_ok=True)
