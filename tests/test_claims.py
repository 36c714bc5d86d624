"""The claim tests control their error rate: simulated with equal distributions (no training), each
rule decides wrongly at most at its stated level, at 3 and at 5 seeds a condition."""

from __future__ import annotations

import numpy as np
import pytest

from subgoal.experiments.studies.claims import LEVEL, MARGINS, METRICS, Claim, difference_interval, judge

DRAWS = 20_000
# A rate measured on DRAWS simulated studies has a standard error of about sqrt(LEVEL / DRAWS); the
# bound allows three of them above the level.
TOLERANCE = 3 * np.sqrt(LEVEL * (1 - LEVEL) / DRAWS)


def rate(expect: str, verdict: str, seeds: int, shift: float, sample, metric: str = "test_success") -> float:
    rng = np.random.default_rng([seeds, int(1e6 * abs(shift)), shift < 0])
    claim = Claim("x", metric, "a", "b", expect)
    a, b = sample(rng, (DRAWS, seeds)) + shift, sample(rng, (DRAWS, seeds))
    _, lows, highs = difference_interval(a, b)  # every simulated study at once
    return float(np.mean([judge(claim, low, high) == verdict for low, high in zip(lows, highs)]))


def normal(rng, n):
    return rng.normal(0.95, 0.01, n)


def skewed(rng, n):  # success rates piled up under 1, as converged runs are
    return 1.0 - rng.exponential(0.02, n)


@pytest.mark.parametrize("seeds", [3, 5])
@pytest.mark.parametrize("sample", [normal, skewed])
def test_greater_and_less_err_at_most_at_the_level_under_equal_distributions(seeds, sample):
    assert rate("greater", "holds", seeds, 0.0, sample) <= LEVEL + TOLERANCE
    assert rate("greater", "does not hold", seeds, 0.0, sample) <= LEVEL + TOLERANCE
    assert rate("less", "holds", seeds, 0.0, sample) <= LEVEL + TOLERANCE


@pytest.mark.parametrize("seeds", [3, 5])
@pytest.mark.parametrize("sample", [normal, skewed])
def test_equal_holds_at_most_at_the_level_at_the_margin(seeds, sample):
    margin = MARGINS["test_success"]
    assert rate("equal", "holds", seeds, margin, sample) <= LEVEL + TOLERANCE
    assert rate("equal", "holds", seeds, -margin, sample) <= LEVEL + TOLERANCE
    assert rate("equal", "does not hold", seeds, 0.0, sample) <= LEVEL + TOLERANCE


def test_a_clear_difference_is_decided_and_a_close_one_is_not():
    def claim(expect):
        return Claim("x", "test_success", "a", "b", expect)

    clear = difference_interval([0.90, 0.92, 0.91], [0.80, 0.81, 0.79])
    overlap = difference_interval([0.90, 0.80, 0.85], [0.86, 0.84, 0.88])
    same = difference_interval([0.951, 0.949, 0.950], [0.950, 0.951, 0.949])
    assert clear[0] == pytest.approx(0.11) and 0 < clear[1] < clear[0] < clear[2]
    assert judge(claim("greater"), *clear[1:]) == "holds"
    assert judge(claim("less"), *clear[1:]) == "does not hold"
    assert judge(claim("greater"), *overlap[1:]) == "not resolved"
    assert judge(claim("equal"), *overlap[1:]) == "not resolved"  # no difference resolved is not equality
    assert judge(claim("equal"), *clear[1:]) == "does not hold"
    assert judge(claim("equal"), *same[1:]) == "holds"


def test_the_curve_metrics_read_the_evaluations_up_to_their_episode():
    episodes = np.arange(50, 1501, 50)  # 30 evaluations
    run = {"episode": episodes, "success_rate": episodes / 1500}
    run["success_rate"][-1] = np.nan  # an evaluation that logged no success rate is skipped
    until = 1000
    mean_all = METRICS["eval_success"][1](run, {}, until)
    last_ten = METRICS["late_eval_success"][1](run, {}, until)
    assert mean_all == pytest.approx(np.mean(episodes[:20] / 1500))
    assert last_ten == pytest.approx(np.mean(episodes[10:20] / 1500))  # Table 5.5's last 500 episodes
    assert METRICS["late_eval_success"][1](run, {}, None) == pytest.approx(np.mean(episodes[19:29] / 1500))
    assert np.isnan(METRICS["late_eval_success"][1](run, {}, 10))  # no evaluation yet
    assert set(MARGINS) == set(METRICS)  # every metric can be claimed equal, with its measured margin
