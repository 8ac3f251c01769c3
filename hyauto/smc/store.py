"""The runs of statistical answers kept in a directory, so that an interrupted answer resumes.

``DIR/smc.json`` records what the runs depend on (the model's text digest, the root seed
and the simulation options); ``DIR/runs.jsonl`` gets one row a run as it finishes, keyed
by the query, the point's params and the run number.  With ``resume`` the rows already
there are taken instead of simulated again (a run is the same whatever the executor, so a
resumed answer is the one an uninterrupted run would have given).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from hyauto.errors import HyautoError
from hyauto.paths import output_directory


def row_key(query: str, params: dict, run: int) -> str:
    from hyauto.experiments.runs import run_key

    return f"{query} @ {run_key(params, run)}"


class Store:
    """Rows of earlier runs, and where new ones are appended."""

    def __init__(self, directory, text: str, seed: int, options: tuple, resume: bool):
        out = output_directory(directory, "out")
        self.path = out / "runs.jsonl"
        spec = {"model_digest": hashlib.sha256(text.encode("utf-8")).hexdigest(), "seed": seed,
                "options": [list(o) for o in options]}
        spec_path = out / "smc.json"
        has_rows = self.path.exists() and self.path.stat().st_size > 0
        if has_rows and not resume:
            raise HyautoError(f"{out} already holds runs: pass --resume to continue them, or choose another --out")
        if resume and spec_path.exists():
            old = json.loads(spec_path.read_text(encoding="utf-8"))
            changed = [k for k in spec if old.get(k) != spec[k]]
            if changed:
                raise HyautoError(f"{out}: --resume needs the same model, seed and options as before; "
                                  f"not the same: {', '.join(changed)} (see {spec_path})")
        spec_path.write_text(json.dumps(spec, indent=2) + "\n", encoding="utf-8")
        self.rows: dict[str, dict] = _read(self.path) if has_rows else {}

    def get(self, key: str) -> dict | None:
        return self.rows.get(key)

    def add(self, key: str, row: dict) -> None:
        self.rows[key] = row
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps({"key": key, **row}) + "\n")


def _read(path: Path) -> dict[str, dict]:
    rows = {}
    text = path.read_text(encoding="utf-8")
    for line in text.splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:  # a line an interruption cut short: the run is done again
            continue
        if isinstance(row, dict) and isinstance(row.get("key"), str):
            key = row.pop("key")
            rows[key] = row
    if text and not text.endswith("\n"):
        with path.open("a", encoding="utf-8") as fh:
            fh.write("\n")
    return rows


__all__ = ["Store", "row_key"]
