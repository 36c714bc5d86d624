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


def interval_estimates(groups: dict[str, np.ndarray], reps: int = BOOTSTRAP_REPS) -> dict[str, dict]:
    """Mean and IQM with 95% stratified-bootstrap intervals per group of per-run scores."""
    from rliable import library as rly
    from rliable import metrics

    data = {k: np.asarray(v, dtype=float).reshape(-1, 1) for k, v in groups.items() if len(v)}

    def aggregate(x):
        return np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])

    with _seeded_rliable() as random_state:
        points, cis = rly.get_interval_estimates(data, aggregate, reps=reps, random_state=random_state)
    return {
        k: {"mean": points[k][0], "mean_ci": tuple(cis[k][:, 0]), "iqm": points[k][1], "iqm_ci": tuple(cis[k][:, 1])}
        for k in data
    }


def improvement_probabilities(groups: dict[str, np.ndarray], reps: int = BOOTSTRAP_REPS) -> dict[tuple, tuple]:
    """P(X > Y) for every ordered pair of groups, with a 95% bootstrap interval."""
    from rliable import library as rly
    from rliable import metrics

    pairs = {}
    names = [k for k, v in groups.items() if len(v)]
    for x in names:
        for y in names:
            if x != y:
                pairs[f"{x}|{y}"] = [
                    np.asarray(groups[x], float).reshape(-1, 1),
                    np.asarray(groups[y], float).reshape(-1, 1),
                ]
    if not pairs:
        return {}
    with _seeded_rliable() as random_state:
        points, cis = rly.get_interval_estimates(
            pairs, metrics.probability_of_improvement, reps=reps, random_state=random_state
        )
    out = {}
    for k in pairs:
        lo, hi = np.ravel(cis[k])
        out[tuple(k.split("|"))] = (float(np.ravel(points[k])[0]), float(lo), float(hi))
    return out
