"""Estimators and tests of statistical model checking, over counts and samples (no model here).

* :func:`clopper_pearson` — the exact binomial interval (beta quantiles): its coverage is
  at least the confidence for every true probability;
* :func:`wilson` — the Wilson score interval: shorter, its coverage is the confidence only
  approximately (below it for some probabilities, most near 0 and 1);
* :func:`chernoff_runs` — the runs after which the frequency is within ε of the
  probability with at least the confidence (Chernoff–Hoeffding: P(|p̂ − p| ≥ ε) ≤
  2 exp(−2 n ε²));
* :class:`Sprt` — Wald's sequential probability ratio test of p ≥ θ against p < θ with an
  indifference region (θ − δ, θ + δ);
* :func:`student_t` — the mean of samples with its Student-t interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hyauto.errors import HyautoError

ESTIMATORS = ("clopper-pearson", "wilson")
ACCEPT, REJECT, UNDECIDED = "accept", "reject", "undecided"  # of the hypothesis p >= θ


def check_confidence(confidence: float) -> float:
    """``confidence`` as a float, when it is a number strictly between 0 and 1."""
    if isinstance(confidence, bool) or not isinstance(confidence, (int, float)) or not 0 < confidence < 1:
        raise HyautoError(f"the confidence must be a number strictly between 0 and 1, not {confidence!r}")
    return float(confidence)


def _counts(successes: int, runs: int) -> None:
    if runs < 1 or not 0 <= successes <= runs:
        raise HyautoError(f"an interval needs 0 <= successes <= runs and runs >= 1, not {successes} of {runs}")


def clopper_pearson(successes: int, runs: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper–Pearson) interval of a binomial probability: [B(a/2; k, n−k+1),
    B(1−a/2; k+1, n−k)] with a = 1 − confidence, 0 and 1 at the ends."""
    from scipy.stats import beta

    _counts(successes, runs)
    a = 1 - check_confidence(confidence)
    k, n = successes, runs
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def wilson(successes: int, runs: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval: (p̂ + z²/2n ± z √(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)."""
    from scipy.stats import norm

    _counts(successes, runs)
    z = float(norm.ppf(1 - (1 - check_confidence(confidence)) / 2))
    n, p = runs, successes / runs
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def interval(successes: int, runs: int, confidence: float, estimator: str) -> tuple[float, float]:
    if estimator == "clopper-pearson":
        return clopper_pearson(successes, runs, confidence)
    if estimator == "wilson":
        return wilson(successes, runs, confidence)
    raise HyautoError(f"unknown estimator '{estimator}': use {' or '.join(ESTIMATORS)}")


def chernoff_runs(epsilon: float, confidence: float = 0.95) -> int:
    """The runs n with 2 exp(−2 n ε²) ≤ 1 − confidence: n = ⌈ln(2 / (1 − confidence)) / (2 ε²)⌉."""
    if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)) or not 0 < epsilon < 1:
        raise HyautoError(f"epsilon must be a number strictly between 0 and 1, not {epsilon!r}")
    return math.ceil(math.log(2 / (1 - check_confidence(confidence))) / (2 * epsilon * epsilon))


@dataclass(frozen=True)
class Sprt:
    """Wald's test of H0: p ≥ θ + δ against H1: p ≤ θ − δ.

    ``alpha`` bounds the probability of rejecting H0 when it holds, ``beta`` that of
    accepting it when H1 holds; inside the indifference region either answer may come.
    After ``k`` successes in ``n`` runs the log-likelihood ratio of H1 to H0 is
    k ln(p1/p0) + (n − k) ln((1 − p1)/(1 − p0)); the test rejects H0 once it reaches
    ln((1 − β)/α) and accepts H0 once it falls to ln(β/(1 − α))."""

    theta: float
    delta: float
    alpha: float
    beta: float

    def __post_init__(self):
        for name in ("alpha", "beta"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < 0.5:
                raise HyautoError(f"{name} must be a number strictly between 0 and 0.5, not {value!r}")
        if isinstance(self.delta, bool) or not isinstance(self.delta, (int, float)) or self.delta <= 0:
            raise HyautoError(f"delta must be a positive number, not {self.delta!r}")
        if not 0 < self.theta - self.delta or not self.theta + self.delta < 1:
            raise HyautoError(f"the indifference region ({self.theta - self.delta:g}, {self.theta + self.delta:g}) "
                              f"of θ = {self.theta:g} ± δ = {self.delta:g} must lie strictly inside (0, 1)")

    @property
    def p0(self) -> float:
        return self.theta + self.delta

    @property
    def p1(self) -> float:
        return self.theta - self.delta

    def ratio(self, successes: int, runs: int) -> float:
        """The log-likelihood ratio of H1 to H0 after ``successes`` in ``runs``."""
        return (successes * math.log(self.p1 / self.p0)
                + (runs - successes) * math.log((1 - self.p1) / (1 - self.p0)))

    def decision(self, successes: int, runs: int) -> str:
        """``accept`` (p ≥ θ), ``reject`` (p < θ) or ``undecided`` after these counts."""
        r = self.ratio(successes, runs)
        if r >= math.log((1 - self.beta) / self.alpha):
            return REJECT
        if r <= math.log(self.beta / (1 - self.alpha)):
            return ACCEPT
        return UNDECIDED


def student_t(samples: list[float], confidence: float = 0.95) -> tuple[float, tuple[float, float] | None]:
    """The mean of ``samples`` and its Student-t interval mean ± t(1 − a/2; n − 1) s / √n
    (None for fewer than two samples)."""
    from scipy.stats import t as student

    n = len(samples)
    if n == 0:
        raise HyautoError("a mean needs at least one sample")
    a = 1 - check_confidence(confidence)
    mean = math.fsum(samples) / n
    if n < 2:
        return mean, None
    s = math.sqrt(math.fsum((x - mean) ** 2 for x in samples) / (n - 1))
    half = float(student.ppf(1 - a / 2, n - 1)) * s / math.sqrt(n)
    return mean, (mean - half, mean + half)


__all__ = ["ACCEPT", "ESTIMATORS", "REJECT", "UNDECIDED", "Sprt", "check_confidence", "chernoff_runs",
           "clopper_pearson", "interval", "student_t", "wilson"]
