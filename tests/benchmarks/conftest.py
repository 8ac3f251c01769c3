"""Benchmark scripts are named ``bench_*.py``: collect them as test modules when pytest is
given the directory (``make bench``); a file given by name is collected anyway."""

from __future__ import annotations

import pytest


def pytest_collect_file(parent, file_path):
    if file_path.suffix == ".py" and file_path.name.startswith("bench_") and not parent.session.isinitpath(file_path):
        return pytest.Module.from_parent(parent, path=file_path)
    return None
