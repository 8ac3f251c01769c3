"""The LALR tables of the grammar, built once and shipped as data.

Building lark's LALR parser from ``grammar.lark`` takes about 0.2 s, in every process.
``parser_tables.json`` (package data next to the grammar) holds lark's own serialised
form of the built parser (``Lark.memo_serialize``, what lark's standalone generator
embeds), keyed by the SHA-256 of the grammar text with the build options and by lark's
version; loading it takes a few milliseconds.

Why a file in the package rather than lark's ``cache=`` option: that option pickles the
parser to a path (a temporary directory by default), which an installed package cannot
write when it is read-only, and loading a pickle from a shared directory runs whatever
another user put there.  The file here is JSON (data, never code), written by the
developer with ``python -m hyauto.lang.tables`` after editing the grammar, and checked
by ``tests/test_parser_tables.py``.  When the key does not match (the grammar edited
and the tables not regenerated, or another lark version installed) the parser is built
from the grammar as before: slower, never wrong.
"""

from __future__ import annotations

import hashlib
import json
import sys
from importlib import resources
from pathlib import Path

from lark import Lark

TABLES = "parser_tables.json"

# How the parser is built; part of the key, since each changes the tables.
OPTIONS = {"parser": "lalr", "propagate_positions": True, "maybe_placeholders": True, "start": ["start", "expr"]}

_INT_KEYS = "#int"  # JSON objects have string keys only: {"#int": [[k, v], ...]} is a dict with int keys


def key(grammar: str) -> dict[str, str]:
    """What the tables were built from: the grammar with the options, and lark's version."""
    import lark

    built_from = grammar + json.dumps(OPTIONS, sort_keys=True)
    return {"grammar_sha256": hashlib.sha256(built_from.encode("utf-8")).hexdigest(), "lark": lark.__version__}


def build(grammar: str, postlex) -> Lark:
    """The parser built from the grammar (the slow way)."""
    return Lark(grammar, postlex=postlex, **OPTIONS)


def load(grammar: str, postlex) -> Lark:
    """The parser from the shipped tables when they were built from this grammar, else built."""
    try:
        text = resources.files("hyauto.lang").joinpath(TABLES).read_text(encoding="utf-8")
    except OSError:
        return build(grammar, postlex)
    return from_text(text, grammar, postlex) or build(grammar, postlex)


def from_text(text: str, grammar: str, postlex) -> Lark | None:
    """The parser stored in ``text`` (``serialise``'s output), or None when ``text`` does
    not hold tables of ``grammar`` for this lark."""
    try:
        stored = json.loads(text, object_hook=_decode)
    except ValueError:
        return None
    if not isinstance(stored, dict) or stored.get("key") != key(grammar):
        return None
    # (Lark._load_from_dict is how lark's own standalone parsers load their tables)
    return Lark._load_from_dict(stored["data"], stored["memo"], postlex=postlex,
                                propagate_positions=OPTIONS["propagate_positions"])


def serialise(parser: Lark, grammar: str) -> str:
    """The JSON text of ``parser``'s tables, keyed by ``grammar``."""
    from lark.grammar import Rule
    from lark.lark import _LOAD_ALLOWED_OPTIONS
    from lark.lexer import TerminalDef

    data, memo = parser.memo_serialize([TerminalDef, Rule])
    # the options given again at load time (the post-lexer, positions) are not data
    data["options"] = {k: v for k, v in data["options"].items() if k not in _LOAD_ALLOWED_OPTIONS}
    stored = {"key": key(grammar), "data": _encode(data), "memo": _encode(memo)}
    return json.dumps(stored, sort_keys=True, separators=(",", ":")) + "\n"


def _encode(value):
    if isinstance(value, dict):
        if all(isinstance(k, str) for k in value):
            return {k: _encode(v) for k, v in value.items()}
        if all(type(k) is int for k in value):
            return {_INT_KEYS: [[k, _encode(v)] for k, v in value.items()]}
        raise TypeError(f"cannot store a dict with keys {sorted(map(repr, value))[:3]}")
    if isinstance(value, (list, tuple)):
        return [_encode(v) for v in value]
    if value is None or type(value) in (str, int, float, bool):
        return value
    raise TypeError(f"cannot store a {type(value).__name__} in the parser tables")


def _decode(obj: dict):
    if len(obj) == 1 and _INT_KEYS in obj:
        return {k: v for k, v in obj[_INT_KEYS]}
    return obj


def current_text() -> str:
    """The tables of the grammar as it is now (what ``parser_tables.json`` must hold)."""
    from hyauto.lang.parser import WholeWords, grammar_text

    grammar = grammar_text()
    return serialise(build(grammar, WholeWords()), grammar)


def main() -> int:
    """``python -m hyauto.lang.tables``: rewrite ``parser_tables.json`` from the grammar."""
    path = Path(__file__).with_name(TABLES)
    path.write_text(current_text(), encoding="utf-8")
    print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
