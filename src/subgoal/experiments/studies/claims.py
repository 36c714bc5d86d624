"""The thesis's conclusions as checks on a study's trials, each with a verdict.

A study file may list claims::

    claims:
      - says: unidirectional collection succeeds more often during learning   # the thesis, in a few words
        metric: eval_success            # a key of METRICS
        until: 25000                    # curve metrics: the mean of the evaluations up to this episode
        a: symmetric=False              # a condition of the study (its name's end after the world)
        b: symmetric=True
        expect: greater                 # a - b > 0; also "less", or "equal" for "converge to similar"

The verdict compares the mean over seeds of ``a`` with that of ``b``: the difference a - b and its
95% percentile-bootstrap interval (seeds resampled within each condition, independently). For
``greater`` or ``less`` the claim **holds** when the interval lies on the claimed side of zero,
**does not hold** when it lies on the other side, and is **within noise** when it contains zero. For
``equal`` it **holds** when the interval contains zero and does not hold otherwise: with a handful of
seeds "no difference resolved", not a proof of equality. With fewer than 5 seeds a condition the
interval is about the range the seeds span, and the report says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from subgoal.errors import UsageError

CLAIM_KEYS = {"says", "metric", "until", "a", "b", "expect"}
EXPECTATIONS = ("greater", "less", "equal")
REPS = 2000


def _test(key: str):
    return lambda run, test, until: float(test.get(key, np.nan))


def _curve(column: str):
    def value(run: dict[str, np.ndarray], test: dict, until: int | None) -> float:
        within = run["episode"] <= (until if until is not None else np.inf)
        return float(np.nanmean(run[column][within])) if column in run and within.any() else np.nan

    return value


def _final(column: str):
    def value(run: dict[str, np.ndarray], test: dict, until: int | None) -> float:
        if column not in run:
            return np.nan
        within = np.isfinite(run[column]) & (run["episode"] <= (until if until is not None else np.inf))
        return float(run[column][within][-1]) if within.any() else np.nan

    return value


# name: (what it is, for the report; a trial's value from its metrics (plots.read_metrics) and test.json)
METRICS = {
    "test_success": ("final test success", _test("success_rate")),
    "test_mean_steps": ("final test steps per success", _test("mean_steps_success")),
    "test_steps_over_optimal": ("final test steps / optimal", _test("steps_over_optimal")),
    "test_subgoals": ("final test subgoals per episode", _test("subgoals_per_episode")),
    "eval_success": ("mean evaluation success", _curve("success_rate")),
    "eval_low_success": ("mean evaluation low-level success", _curve("low_success")),
    "eval_subgoals": ("mean evaluation subgoals per episode", _curve("subgoals_per_episode")),
    "vicinity_size": ("mean vicinity size at the last evaluation", _final("vicinity_mean_size")),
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


@dataclass(frozen=True)
class Verdict:
    claim: Claim
    a_values: tuple[float, ...]
    b_values: tuple[float, ...]
    difference: float
    low: float
    high: float
    verdict: str


def difference_interval(a, b, reps: int = REPS, seed: int = 0) -> tuple[float, float, float]:
    """mean(a) - mean(b) and a 95% percentile-bootstrap interval, seeds resampled within each group."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    rng = np.random.default_rng(seed)
    boot = a[rng.integers(len(a), size=(reps, len(a)))].mean(1) - b[rng.integers(len(b), size=(reps, len(b)))].mean(1)
    low, high = np.percentile(boot, [2.5, 97.5])
    return float(a.mean() - b.mean()), float(low), float(high)


def judge(claim: Claim, low: float, high: float) -> str:
    if claim.expect == "equal":
        return "holds" if low <= 0 <= high else "does not hold"
    sign = 1 if claim.expect == "greater" else -1
    if sign * low > 0 and sign * high > 0:
        return "holds"
    if sign * low < 0 and sign * high < 0:
        return "does not hold"
    return "within noise"


def verdict(claim: Claim, values: dict[str, list[float]]) -> Verdict | None:
    """The claim judged on the trials' values of its metric; None until both conditions have two finite
    values."""
    a = [v for v in values.get(claim.a, []) if np.isfinite(v)]
    b = [v for v in values.get(claim.b, []) if np.isfinite(v)]
    if len(a) < 2 or len(b) < 2:
        return None
    diff, low, high = difference_interval(a, b)
    return Verdict(claim, tuple(a), tuple(b), diff, low, high, judge(claim, low, high))
