"""The examples of docs/language.md are true of the implementation.

Conventions of the document (stated at its top, enforced here):

* a fenced block tagged ``ha`` is a complete model; ``hyauto check`` finds nothing in
  it: no error and no warning;
* a block tagged ``ha error`` or ``ha warning`` is a complete model followed by a
  ``text`` block holding exactly the findings ``hyauto check`` prints for it (without
  the caret lines), the file being called ``model.ha``; an ``ha error`` block has at
  least one error, an ``ha warning`` block none;
* a line ``const name = expr  // = value`` in any ``ha`` block states the value of
  ``expr``: computed here, it must equal ``value`` — an integer, a real (written with a
  point or an exponent, and then the result must be a real too) or true/false.

There are no fragments: every example is a whole model.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import hyauto
from hyauto.lang.load import analyse
from hyauto.lang.params import parse_value
from hyauto.model import expr as E
from hyauto.model.compile import const_eval

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "language.md"
GRAMMAR = ROOT / "hyauto" / "lang" / "grammar.lark"
FILENAME = "model.ha"


@dataclass(frozen=True)
class Block:
    info: str
    text: str
    line: int  # line of the opening fence in the document

    def __str__(self) -> str:
        return f"language.md:{self.line}"


def fenced_blocks(markdown: str) -> list[Block]:
    blocks, info, start, body = [], None, 0, []
    for number, line in enumerate(markdown.splitlines(), 1):
        if info is None and line.startswith("```"):
            info, start, body = line[3:].strip(), number, []
        elif info is not None and line.startswith("```"):
            blocks.append(Block(info, "\n".join(body) + "\n", start))
            info = None
        elif info is not None:
            body.append(line)
    if info is not None:
        raise AssertionError(f"language.md:{start}: unclosed code block")
    return blocks


BLOCKS = fenced_blocks(DOC.read_text(encoding="utf-8"))
MODELS = [b for b in BLOCKS if b.info == "ha"]
FINDING_EXAMPLES = [
    (b, BLOCKS[i + 1]) for i, b in enumerate(BLOCKS) if b.info in ("ha error", "ha warning")
]
ANNOTATION = re.compile(r"^const (\w+) = .*//\s*=\s*(\S+)\s*$")
ANNOTATED = [(b, m.group(1), m.group(2)) for b in BLOCKS if b.info.startswith("ha")
             for m in map(ANNOTATION.match, b.text.splitlines()) if m]


def rendered(findings) -> list[str]:
    return [f"{f.span}: {f.severity}: {f.message}" for f in findings]


def test_the_document_has_examples_of_each_kind() -> None:
    assert len(MODELS) >= 15
    assert sum(b.info == "ha error" for b, _ in FINDING_EXAMPLES) >= 5
    assert sum(b.info == "ha warning" for b, _ in FINDING_EXAMPLES) >= 1
    assert len(ANNOTATED) >= 30
    unknown = {b.info for b in BLOCKS if b.info.startswith("ha")} - {"ha", "ha error", "ha warning"}
    assert not unknown, f"unknown block tags {unknown}"


@pytest.mark.parametrize("block", MODELS, ids=str)
def test_model_example_checks_with_no_findings(block: Block) -> None:
    model, findings = analyse(block.text, FILENAME)
    assert rendered(findings) == []
    assert hyauto.loads(block.text, FILENAME) == model


@pytest.mark.parametrize(("block", "expected"), FINDING_EXAMPLES, ids=lambda b: str(b) if isinstance(b, Block) else "")
def test_finding_example_gives_the_output_shown(block: Block, expected: Block) -> None:
    assert expected.info == "text", f"{block}: the findings must follow in a ```text block"
    _, findings = analyse(block.text, FILENAME)
    assert rendered(findings) == expected.text.strip().splitlines()
    errors = [f for f in findings if f.severity == "error"]
    if block.info == "ha error":
        assert errors
        with pytest.raises(hyauto.HyautoError, match=re.escape(errors[0].message)):
            hyauto.loads(block.text, FILENAME)
    else:
        assert not errors
        hyauto.loads(block.text, FILENAME)


def constant_values(model) -> dict[str, object]:
    """The values of the model's consts and params, in the order the text declares them."""
    functions = {f.name: f for f in model.functions}
    decls = sorted((*model.consts, *model.params), key=lambda d: (d.span.line, d.span.column))
    values: dict[str, object] = {}
    for d in decls:
        values[d.name] = const_eval(d.value, values, functions)
    return values


@pytest.mark.parametrize(("block", "name", "written"), ANNOTATED, ids=lambda x: str(x))
def test_stated_value_is_the_computed_value(block: Block, name: str, written: str) -> None:
    actual = constant_values(hyauto.loads(block.text, FILENAME))[name]
    expected = parse_value(written)
    if isinstance(expected, bool):
        assert isinstance(actual, (bool, np.bool_)) and bool(actual) is expected
        return
    assert not isinstance(actual, (bool, np.bool_))
    assert math.isclose(actual, expected, rel_tol=1e-12), f"{name} = {actual!r}, the document says {written}"
    is_real = isinstance(expected, float)
    assert isinstance(actual, (float, np.floating)) == is_real, f"{name} = {actual!r}: the document says {written}"


def test_the_keyword_list_is_the_grammars() -> None:
    doc = DOC.read_text(encoding="utf-8")
    section = doc.split("**Keywords.**", 1)[1].split("```", 2)[1]
    listed = set(section.split())
    in_grammar = set(re.findall(r'"([a-z]+)"', GRAMMAR.read_text(encoding="utf-8")))
    assert listed == in_grammar


def test_every_builtin_function_is_documented() -> None:
    doc = DOC.read_text(encoding="utf-8")
    for name in (*E.MATH_FUNCTIONS, *E.RANDOM_FUNCTIONS):
        assert f"`{name}(" in doc, f"{name} is not in the function tables"
    for name in E.CONSTANTS:
        assert f"`{name}`" in doc
