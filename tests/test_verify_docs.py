"""The worked examples of docs/verification.md print what the document says.

Convention of the document: a block tagged ``ha verify`` is a model saved as
``model.ha``; each ``text`` block after it (up to the next model) starts with a ``$``
command line, run in the model's directory, followed by exactly what it prints, except
for the seconds of the "explored ... in X s" line.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from hyauto.cli import main

DOC = Path(__file__).resolve().parent.parent / "docs" / "verification.md"
SECONDS = re.compile(r" in \d+\.\d+ s")


def examples() -> list[tuple[str, str, str, int]]:
    """(model, command, expected output, line) for each example of the document."""
    out, model, info, body, start = [], None, None, [], 0
    for number, line in enumerate(DOC.read_text(encoding="utf-8").splitlines(), 1):
        if info is None and line.startswith("```"):
            info, body, start = line[3:].strip(), [], number
        elif info is not None and line.startswith("```"):
            text = "\n".join(body) + "\n"
            if info == "ha verify":
                model = text
            elif info == "text" and model is not None and body and body[0].startswith("$ "):
                out.append((model, body[0][2:], "\n".join(body[1:]) + "\n", start))
            info = None
        elif info is not None:
            body.append(line)
    return out


def test_the_document_has_examples():
    assert len(examples()) >= 5


@pytest.mark.parametrize("model, command, expected, line", examples(), ids=lambda x: str(x) if isinstance(x, int) else None)
def test_example(model, command, expected, line, tmp_path, monkeypatch, capsys):
    (tmp_path / "model.ha").write_text(model, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(command)
    assert argv[0] == "hyauto", f"verification.md:{line}: a command starts with 'hyauto'"
    main(argv[1:] + ["--no-progress"])
    printed = capsys.readouterr().out
    assert SECONDS.sub(" in _ s", printed) == SECONDS.sub(" in _ s", expected), f"verification.md:{line}"
