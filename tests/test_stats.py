"""The estimators and tests of hyauto.stats against hand-computed and textbook numbers."""

import math

import pytest

from hyauto.errors import HyautoError
from hyauto.stats import ACCEPT, REJECT, UNDECIDED, Sprt, chernoff_runs, clopper_pearson, student_t, wilson


def test_clopper_pearson_at_the_ends_is_the_closed_form():
    # k = 0: the upper end solves (1 - p)^n = a/2; k = n: the lower end solves p^n = a/2
    lo, hi = clopper_pearson(0, 10, 0.95)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** (1 / 10), abs=1e-12)
    lo, hi = clopper_pearson(10, 10, 0.95)
    assert hi == 1.0 and lo == pytest.approx(0.025 ** (1 / 10), abs=1e-12)
    assert clopper_pearson(0, 10)[1] == pytest.approx(0.308497, abs=1e-6)


def test_clopper_pearson_three_of_ten_solves_its_binomial_tails():
    lo, hi = clopper_pearson(3, 10, 0.95)
    assert (round(lo, 4), round(hi, 4)) == (0.0667, 0.6525)  # the textbook interval

    def tail_at_least(p, k=3, n=10):
        return sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in range(k, n + 1))
    assert tail_at_least(lo) == pytest.approx(0.025, abs=1e-9)
    assert 1 - tail_at_least(hi, k=4) == pytest.approx(0.025, abs=1e-9)


def test_wilson_three_of_ten_by_hand():
    z = 1.959963984540054
    n, p = 10, 0.3
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert wilson(3, 10) == pytest.approx((centre - half, centre + half), abs=1e-12)
    assert tuple(round(x, 4) for x in wilson(3, 10)) == (0.1078, 0.6032)
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == pytest.approx(1.0)


def test_chernoff_runs():
    assert chernoff_runs(0.05, 0.95) == 738  # ln(40) / (2 * 0.05^2) = 737.8
    assert chernoff_runs(0.01, 0.99) == math.ceil(math.log(200) / 0.0002)
    with pytest.raises(HyautoError):
        chernoff_runs(0, 0.95)
    with pytest.raises(HyautoError):
        chernoff_runs(0.1, 1.0)


def test_student_t_by_hand():
    mean, (lo, hi) = student_t([1.0, 2.0, 3.0, 4.0, 5.0], 0.95)
    half = 2.7764451051977987 * math.sqrt(2.5) / math.sqrt(5)  # t(0.975; 4) s / sqrt(n)
    assert mean == 3.0 and (lo, hi) == pytest.approx((3 - half, 3 + half), abs=1e-12)
    assert student_t([7.0]) == (7.0, None)


def test_sprt_thresholds_by_hand():
    # p0 = 0.6, p1 = 0.4: each failure adds ln 1.5 = 0.405, each success takes it off; the
    # bounds are +-ln 19 = 2.944: 8 results in a row decide, 7 do not
    t = Sprt(0.5, 0.1, 0.05, 0.05)
    assert t.decision(0, 7) == UNDECIDED and t.decision(0, 8) == REJECT
    assert t.decision(7, 7) == UNDECIDED and t.decision(8, 8) == ACCEPT
    assert t.decision(5, 10) == UNDECIDED
    assert t.ratio(3, 10) == pytest.approx(4 * math.log(1.5))


def test_sprt_region_must_lie_inside_the_unit_interval():
    with pytest.raises(HyautoError, match="indifference region"):
        Sprt(0.995, 0.01, 0.05, 0.05)
    with pytest.raises(HyautoError, match="alpha"):
        Sprt(0.5, 0.01, 0.6, 0.05)
