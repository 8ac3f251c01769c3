"""The answer to a statistical query, and how it is printed (text and JSON).

``answer`` is ``estimated`` (a probability or a mean, exit 0), ``satisfied`` or
``not satisfied`` (a hypothesis the test decided, exit 0 or 1) or ``inconclusive``
(exit 3: runs ended ``error`` and ``--errors-as`` was not given, or a test's run budget
ended before it decided).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hyauto.sim.trace import STATUSES
from hyauto.verify.answers import INCONCLUSIVE, NOT_SATISFIED, SATISFIED
from hyauto.verify.queries import EXPECTATION, HYPOTHESIS

ESTIMATED = "estimated"
EXIT_CODES = {ESTIMATED: 0, SATISFIED: 0, NOT_SATISFIED: 1, INCONCLUSIVE: 3}


@dataclass
class SmcAnswer:
    """The answer to one statistical query at one point of params.

    ``estimate`` is the probability (successes / counted runs) or the mean; ``interval``
    its confidence interval (None for a mean of fewer than two runs); ``runs`` the runs
    simulated, ``counted`` those the estimate counts (all but the ``error`` runs unless
    ``errors_as`` counts them), ``successes`` those that satisfied the path formula;
    ``statuses`` how many runs ended in each simulator status; ``exact`` whether the
    observation of the predicate or number is exact (it reads no flowing variable) or
    sampled every ``dt``."""

    query: str
    kind: str
    answer: str
    model: str
    params: dict
    runs: int
    counted: int
    statuses: dict
    estimate: float | None
    interval: tuple[float, float] | None
    confidence: float
    method: str
    exact: bool
    seed: int
    seconds: float
    successes: int | None = None
    errors_as: bool | None = None
    test: dict | None = None  # a hypothesis: theta, delta, alpha, beta, compare, decision
    planned: int | None = None  # the runs planned (--runs, the Chernoff bound, N, or a test's budget)
    reason: str | None = None
    line: int | None = None
    runs_per_second: float = field(default=0.0)

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.answer]

    def to_json(self) -> dict:
        return {
            "query": self.query, "kind": self.kind, "answer": self.answer, "line": self.line,
            "model": self.model, "params": self.params, "estimate": self.estimate,
            "interval": None if self.interval is None else list(self.interval), "confidence": self.confidence,
            "method": self.method, "runs": self.runs, "planned": self.planned, "counted": self.counted,
            "successes": self.successes, "statuses": self.statuses, "errors_as": self.errors_as,
            "test": self.test, "exact": self.exact, "seed": self.seed, "seconds": round(self.seconds, 6),
            "runs_per_second": round(self.runs_per_second, 3), "reason": self.reason,
        }


def status_counts(rows: list[dict]) -> dict:
    counts = dict.fromkeys(STATUSES, 0)
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return counts


def _number(x: float) -> str:
    return f"{x:.6g}"


def format_answer(a: SmcAnswer) -> str:
    """``QUERY: answer`` and, indented, the estimate, its interval, the runs and their statuses."""
    head = f"{a.query}: {a.answer}" + (f" ({a.reason})" if a.reason else "")
    lines = [head]
    what = "mean" if a.kind == EXPECTATION else "probability"
    if a.estimate is not None:
        ci = "" if a.interval is None else \
            f", {a.confidence:.4g} interval [{_number(a.interval[0])}, {_number(a.interval[1])}] ({a.method})"
        of = f" ({a.successes} of {a.counted} runs)" if a.successes is not None else f" (over {a.counted} runs)"
        lines.append(f"  {what}: {_number(a.estimate)}{of}{ci}")
    if a.kind == HYPOTHESIS and a.test is not None:
        t = a.test
        lines.append(f"  test: Wald's SPRT of p {t['compare']} {t['theta']:g}, indifference region "
                     f"[{t['low']:g}, {t['high']:g}], alpha = {t['alpha']:g}, beta = {t['beta']:g}: "
                     f"{t['decision']} after {a.runs} runs (budget {a.planned})")
    ended = ", ".join(f"{n} {s}" for s, n in a.statuses.items() if n)
    lines.append(f"  runs: {a.runs} ({ended or 'none'}), seed {a.seed}, {a.seconds:.3f} s")
    if a.statuses.get("error"):
        how = {None: "left out of the counts", True: "counted as satisfying (--errors-as true)",
               False: "counted as not satisfying (--errors-as false)"}[a.errors_as]
        lines.append(f"  error runs: {how}")
    lines.append("  observed: " + ("exactly (the expression reads only modes and discrete variables)" if a.exact
                                   else "at the discrete steps and every dt between them (it reads a flowing "
                                        "variable)"))
    return "\n".join(lines)


def exit_code(answers: list[SmcAnswer]) -> int:
    codes = {a.exit_code for a in answers}
    return 1 if 1 in codes else (3 if 3 in codes else 0)


__all__ = ["ESTIMATED", "SmcAnswer", "exit_code", "format_answer", "status_counts"]
