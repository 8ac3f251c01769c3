"""The `$ hyauto smc` examples of docs/statistics.md print what the page shows (all but the seconds)."""

import re
import shlex
from pathlib import Path

import pytest

from hyauto.cli import main

ROOT = Path(__file__).parent.parent
PAGE = ROOT / "docs" / "statistics.md"
SECONDS = re.compile(r"\d+\.\d+ s\b")


def _examples():
    blocks = re.findall(r"```text\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S)
    return [b for b in blocks if b.startswith("$ hyauto smc ")]


def test_the_page_has_examples():
    assert len(_examples()) >= 5


@pytest.mark.parametrize("block", _examples(), ids=lambda b: b.splitlines()[0][2:60])
def test_example_prints_what_the_page_shows(block, capsys, monkeypatch):
    command, *expected = block.rstrip("\n").split("\n")
    monkeypatch.chdir(ROOT)
    code = main(shlex.split(command[2:])[1:] + ["--no-progress"])
    out = capsys.readouterr().out.rstrip("\n").split("\n")
    assert code == 0
    assert [SECONDS.sub("S s", line) for line in out] == [SECONDS.sub("S s", line) for line in expected]
