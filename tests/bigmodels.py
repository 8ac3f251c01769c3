"""Large generated models, for the bounded scaling tests and tests/benchmarks/bench_parse.py.

Each generator makes a valid model of about ``n`` units of one kind (the cases of issue
#26's "parsing is linear": many automata, many consts, one very long line), so that the
time to check it can be compared at two sizes.
"""

from __future__ import annotations

_TAIL = "automaton A { initial mode X {} }\nsystem { a: A() }\n"


def automata(n: int) -> str:
    """``n`` templates of 7 lines (about 300 bytes) each, and a system of one instance each."""
    parts = ["param rate = 1.0\n"]
    for i in range(n):
        parts.append(f"""automaton A{i}(k = 2) {{
    clock c = 0  // a comment
    continuous x in [0, 100] = 1.5
    initial mode Idle {{ flow x' = rate * k  invariant c <= 5 }}
    mode Busy {{ invariant x <= 90 }}
    edge go: Idle -> Busy when c >= 5 and x > 1 do c := 0, x := x / 2
    edge Busy -> Idle when x >= 1 do c := 0
}}
""")
    parts.append("system {\n" + "\n".join(f"    a{i}: A{i}()" for i in range(n)) + "\n}\n")
    return "".join(parts)


def consts(n: int) -> str:
    """``n`` consts, each reading the one before (a chain the checker orders)."""
    return "const c0 = 1\n" + "".join(f"const c{i} = c{i - 1} + 1\n" for i in range(1, n)) + _TAIL


def one_line(n: int) -> str:
    """``n`` consts on a single line."""
    return " ".join(f"const c{i} = {i} * 2" for i in range(n)) + "\n" + _TAIL
