"""The thesis's conclusions as checks on a study's trials, each with a verdict.

A study file may list claims::

    claims:
      - says: unidirectional collection succeeds more often during learning   # the thesis, in a few words
        metric: eval_success            # a key of METRICS
        until: 25000                    # curve metrics: the evaluations up to this episode
        a: symmetric=False              # a condition of the study (its name's end after the world)
        b: symmetric=True
        expect: greater                 # a - b > 0; also "less", or "equal" for "converge to similar"

The verdict compares the means over seeds of ``a`` and ``b`` with Welch's t statistic (unequal
variances), each seed one observation, at the level ``LEVEL`` (0.05) for each one-sided test:

- ``greater`` (``less`` the mirror): **holds** when the one-sided test rejects a - b <= 0 at the
  level, **does not hold** when the one-sided test the other way rejects a - b >= 0, and is **not
  resolved** otherwise;
- ``equal``: an equivalence test (two one-sided tests) with the metric's margin δ (``MARGINS``):
  **holds** when both a - b <= -δ and a - b >= δ are rejected, **does not hold** when the difference
  lies beyond the margin (a - b <= δ, or a - b >= -δ, rejected), **not resolved** otherwise. "No
  difference resolved" is never read as "equal".

Each decision therefore errs at most at the level under the t model: the report's interval is the
matching 1 - 2 LEVEL (90%) Welch interval, and a claim holds exactly when that interval lies on its
side of zero (for ``equal``: inside ±δ). ``tests/test_claims.py`` simulates the rules at 3 and 5
seeds a condition. With 3 seeds against 3 an exact permutation test has only 20 arrangements: its
smallest one-sided p-value is 1/20, so at this level it could decide only a perfect separation;
Welch's test uses the size of the gap as well as its order.

The margins are measured noise (``benchmarks/claim_noise.py``): the larger of the largest difference
between two trainings of one configuration and seed (in two studies, or on the two CPU kinds these
machines have, whose float rounding differs) and the median seed-to-seed standard deviation of one
configuration, from the archived runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from subgoal.errors import UsageError

CLAIM_KEYS = {"says", "metric", "until", "a", "b", "expect"}
EXPECTATIONS = ("greater", "less", "equal")
LEVEL = 0.05  # of each one-sided test
VERDICTS = ("holds", "does not hold", "not resolved")


def _test(key: str):
    return lambda run, test, until: float(test.get(key, np.nan))


def _curve(column: str):
    def value(run: dict[str, np.ndarray], test: dict, until: int | None) -> float:
        within = run["episode"] <= (until if until is not None else np.inf)
        return float(np.nanmean(run[column][within])) if column in run and within.any() else np.nan

    return value


def _last(column: str, evaluations: int):
    """The mean of the last ``evaluations`` logged values to ``until``. Ten evaluations are the
    thesis's "mean success rate after N episodes" (Table 5.5: the last 500 episodes, ten evaluations
    of 50), as the original code logged it; one is the last value itself."""

    def value(run: dict[str, np.ndarray], test: dict, until: int | None) -> float:
        if column not in run:
            return np.nan
        within = np.isfinite(run[column]) & (run["episode"] <= (until if until is not None else np.inf))
        return float(np.mean(run[column][within][-evaluations:])) if within.any() else np.nan

    return value


# name: (what it is, for the report; a trial's value from its metrics (plots.read_metrics) and test.json)
METRICS = {
    "test_success": ("final test success", _test("success_rate")),
    "test_mean_steps": ("final test steps per success", _test("mean_steps_success")),
    "test_steps_over_optimal": ("final test steps / optimal", _test("steps_over_optimal")),
    "test_subgoals": ("final test subgoals per episode", _test("subgoals_per_episode")),
    "eval_success": ("mean evaluation success", _curve("success_rate")),
    "late_eval_success": ("mean success of the last 10 evaluations", _last("success_rate", evaluations=10)),
    "eval_low_success": ("mean evaluation low-level success", _curve("low_success")),
    "eval_subgoals": ("mean evaluation subgoals per episode", _curve("subgoals_per_episode")),
    "vicinity_size": ("mean vicinity size at the last evaluation", _last("vicinity_mean_size", evaluations=1)),
}


@dataclass(frozen=True)
class Claim:
    says: str
    metric: str
    a: str
    b: str
    expect: str
    until: int | None = None

    def describe(self) -> str:
        what = METRICS[self.metric][0]
        span = f" to episode {self.until:,}" if self.until is not None else ""
        return f"{what}{span}"


def parse_claims(value, conditions: list[str], source: str) -> list[Claim]:
    """The claims of a study file, each naming two of its conditions; one line for a bad one."""
    if value is None:
        return []
    if not isinstance(value, list):
        raise UsageError(f"{source}: 'claims' must be a list of mappings")
    claims = []
    for i, item in enumerate(value):
        where = f"{source}: claims[{i}]"
        if not isinstance(item, dict):
            raise UsageError(f"{where} must be a mapping")
        unknown = set(item) - CLAIM_KEYS
        missing = CLAIM_KEYS - {"until"} - set(item)
        if unknown or missing:
            bad = sorted(unknown or missing)[0]
            raise UsageError(
                f"{where}: {'unknown' if unknown else 'missing'} key {bad!r} (keys: {', '.join(sorted(CLAIM_KEYS))})"
            )
        if item["metric"] not in METRICS:
            raise UsageError(f"{where}: unknown metric {item['metric']!r} (known: {', '.join(METRICS)})")
        if item["expect"] not in EXPECTATIONS:
            raise UsageError(f"{where}: expect must be one of {', '.join(EXPECTATIONS)}, got {item['expect']!r}")
        until = item.get("until")
        if until is not None and (isinstance(until, bool) or not isinstance(until, int) or until <= 0):
            raise UsageError(f"{where}: until must be a positive episode, got {until!r}")
        a, b = (condition_named(str(item[k]), conditions, where) for k in ("a", "b"))
        claims.append(Claim(str(item["says"]), item["metric"], a, b, item["expect"], until))
    return claims


def condition_named(end: str, conditions: list[str], where: str) -> str:
    """The one condition whose name is ``end`` or ends with ``-end``."""
    found = [c for c in conditions if c == end or c.endswith(f"-{end}")]
    if len(found) != 1:
        raise UsageError(
            f"{where}: {end!r} names {'no' if not found else 'more than one'} condition "
            f"(conditions: {', '.join(conditions)})"
        )
    return found[0]


# The equivalence margin δ of each metric, in its own units: the noise `python benchmarks/claim_noise.py`
# measures over the archived 25k-episode runs (the larger of the largest difference between two
# trainings of one configuration and seed, and the median seed-to-seed standard deviation), rounded up.
MARGINS = {
    "test_success": 0.026,  # twins: 0.026 (Intel Xeon against AMD EPYC); seeds: 0.0095
    "test_mean_steps": 0.74,  # twins 0.736; seeds 0.405
    "test_steps_over_optimal": 0.051,  # twins 0.0508; seeds 0.0216
    "test_subgoals": 0.47,  # twins 0.467; seeds 0.147
    "eval_success": 0.019,  # twins 0.0187; seeds 0.0061
    "late_eval_success": 0.014,  # twins 0.014; seeds 0.0092
    "eval_low_success": 0.0077,  # twins 0.0076; seeds 0.0041
    "eval_subgoals": 0.32,  # twins 0.313; seeds 0.111
    "vicinity_size": 0.54,  # twins 0.50; seeds 0.538
}


def welch(a, b):
    """mean(a) - mean(b), its standard error and Welch-Satterthwaite degrees of freedom, over the
    last axis (seeds); arrays of studies give arrays of each."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    na, nb = a.shape[-1], b.shape[-1]
    va, vb = a.var(axis=-1, ddof=1) / na, b.var(axis=-1, ddof=1) / nb
    se = np.sqrt(va + vb)
    with np.errstate(divide="ignore", invalid="ignore"):
        df = np.where(se > 0, (va + vb) ** 2 / (va**2 / (na - 1) + vb**2 / (nb - 1)), na + nb - 2)
    return a.mean(-1) - b.mean(-1), se, df


def difference_interval(a, b, level: float = LEVEL):
    """mean(a) - mean(b) and its 1 - 2 ``level`` Welch interval: the interval whose ends are the
    one-sided tests at ``level``."""
    diff, se, df = welch(a, b)
    half = stats.t.ppf(1 - level, df) * se
    if np.ndim(diff) == 0:
        return float(diff), float(diff - half), float(diff + half)
    return diff, diff - half, diff + half


def judge(claim: Claim, low: float, high: float, margin: float | None = None) -> str:
    """The verdict from the difference's 1 - 2 LEVEL interval (see the module's rule)."""
    if claim.expect == "equal":
        delta = MARGINS[claim.metric] if margin is None else margin
        if -delta < low and high < delta:
            return "holds"
        if low > delta or high < -delta:
            return "does not hold"
        return "not resolved"
    sign = 1 if claim.expect == "greater" else -1
    low, high = sorted((sign * low, sign * high))
    if low > 0:
        return "holds"
    if high < 0:
        return "does not hold"
    return "not resolved"


@dataclass(frozen=True)
class Verdict:
    claim: Claim
    a_values: tuple[float, ...]
    b_values: tuple[float, ...]
    difference: float
    low: float
    high: float
    verdict: str
    margin: float | None  # the equivalence margin of an 'equal' claim


def verdict(claim: Claim, values: dict[str, list[float]]) -> Verdict | None:
    """The claim judged on the trials' values of its metric; None until both conditions have two finite
    values."""
    a = [v for v in values.get(claim.a, []) if np.isfinite(v)]
    b = [v for v in values.get(claim.b, []) if np.isfinite(v)]
    if len(a) < 2 or len(b) < 2:
        return None
    diff, low, high = difference_interval(a, b)
    margin = MARGINS[claim.metric] if claim.expect == "equal" else None
    return Verdict(claim, tuple(a), tuple(b), diff, low, high, judge(claim, low, high), margin)
