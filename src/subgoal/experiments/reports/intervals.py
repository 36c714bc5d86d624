"""rliable's estimates over seeds, made the same every time: the mean and IQM with 95%
stratified-bootstrap intervals, and the probability of improvement between groups of runs."""

from __future__ import annotations

import contextlib
import warnings

import numpy as np

BOOTSTRAP_REPS = 2000
BOOTSTRAP_SEED = 0


@contextlib.contextmanager
def _seeded_rliable():
    """rliable's stratified bootstrap draws its resampling indices with ``np.random.choice``, from numpy's
    global generator, whatever ``random_state`` says: seed it for the call, then put the caller's state back,
    so that a report is the same every time it is made and leaves no trace in the caller's randomness."""
    saved = np.random.get_state()
    np.random.seed(BOOTSTRAP_SEED)
    try:
        with warnings.catch_warnings():  # rliable hands arch a random_state, which arch 7 deprecates
            warnings.simplefilter("ignore", FutureWarning)
            yield np.random.RandomState(BOOTSTRAP_SEED)
    finally:
        np.random.set_state(saved)


def _bootstrap(scores, statistic, reps: int) -> tuple[np.ndarray, np.ndarray]:
    """rliable's point estimate and 95% stratified-bootstrap interval of ``statistic`` over one set
    of scores (a group's runs, or a pair of groups), resampled on its own from the same seed."""
    from rliable import library as rly

    with _seeded_rliable() as random_state:
        points, cis = rly.get_interval_estimates({"scores": scores}, statistic, reps=reps, random_state=random_state)
    return points["scores"], cis["scores"]


def interval_estimates(groups: dict[str, np.ndarray], reps: int = BOOTSTRAP_REPS, min_runs: int = 1) -> dict[str, dict]:
    """Mean and IQM with 95% stratified-bootstrap intervals per group of per-run scores.

    Each group is resampled on its own, from the same seed: a group's interval does not depend on
    which other groups are estimated with it. A group of fewer than ``min_runs`` runs gets its
    point estimates only (its intervals are the points), for a caller that shows no interval there."""
    from rliable import metrics

    def aggregate(x):
        return np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])

    out = {}
    for name, values in groups.items():
        scores = np.asarray(values, dtype=float).reshape(-1, 1)
        if not len(scores):
            continue
        if len(scores) < min_runs:
            points = aggregate(scores)
            cis = np.array([points, points])
        else:
            points, cis = _bootstrap(scores, aggregate, reps)
        out[name] = {"mean": points[0], "mean_ci": tuple(cis[:, 0]), "iqm": points[1], "iqm_ci": tuple(cis[:, 1])}
    return out


def probability_of_improvement(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """rliable's ``metrics.probability_of_improvement``, the same number: per task the Mann-Whitney
    U statistic over the n x m pairs of runs (a tie counts half) divided by n m, averaged over tasks.
    Counted by broadcasting, because the bootstrap calls it ``reps`` times a pair and scipy's test
    costs a millisecond a call in its argument handling alone."""
    x, y = scores_x[:, None, :], scores_y[None, :, :]
    if np.isnan(x).any() or np.isnan(y).any():
        return float("nan")
    u = (x > y).sum(axis=(0, 1)) + 0.5 * (x == y).sum(axis=(0, 1))
    return np.mean(u / (scores_x.shape[0] * scores_y.shape[0]))


def improvement_probabilities(groups: dict[str, np.ndarray], reps: int = BOOTSTRAP_REPS) -> dict[tuple, tuple]:
    """P(X > Y) for every ordered pair of groups, with a 95% bootstrap interval; each pair resampled
    on its own from the same seed, so that a pair's interval does not depend on the other groups."""
    names = [k for k, v in groups.items() if len(v)]
    out = {}
    for x in names:
        for y in names:
            if x == y:
                continue
            pair = [np.asarray(groups[g], float).reshape(-1, 1) for g in (x, y)]
            point, cis = _bootstrap(pair, probability_of_improvement, reps)
            lo, hi = np.ravel(cis)
            out[(x, y)] = (float(np.ravel(point)[0]), float(lo), float(hi))
    return out
