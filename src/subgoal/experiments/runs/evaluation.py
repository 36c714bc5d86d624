"""The evaluation protocol: greedy test episodes on their own random stream,
measured against the exact optimum."""

from __future__ import annotations

import numpy as np

from subgoal.algorithms.base import FAILURES, Algorithm
from subgoal.errors import UsageError
from subgoal.worlds.core import World
from subgoal.worlds.limits import memory_limit
from subgoal.worlds.oracle import Oracle

# Random-stream tags: evaluations and tests never draw from the training streams.
EVAL_STREAM = 1
TEST_STREAM = 2


# What a test holds per episode until it is summarised (start, goal, the hierarchy's record of it):
# about 1.2 KB measured on FourRooms-15x15, with a margin.
BYTES_PER_EPISODE = 1536


def check_test_fits(n: int) -> None:
    """Refuse a test whose episodes would not fit in memory, before the first one runs."""
    need, limit = n * BYTES_PER_EPISODE, memory_limit()
    if need > limit:
        raise UsageError(
            f"a test of {n:,} episodes would hold about {need / 2**30:,.1f} GB, more than the limit of "
            f"{limit / 2**30:,.1f} GB; test fewer episodes"
        )


def evaluate(algo: Algorithm, world: World, oracle: Oracle, rng: np.random.Generator, n: int) -> dict[str, float]:
    """Run ``n`` greedy episodes drawn from the reset distribution and summarise them.

    ``steps_over_optimal`` is the mean, over successful episodes, of steps
    divided by that episode's optimal steps.
    """
    check_test_fits(n)
    starts, goals = world.sample_start_goal(rng, n)
    res = algo.test(starts, goals, rng)
    optimal = oracle.steps(starts, goals)
    ok = res.success
    metrics = {
        "success_rate": float(ok.mean()),
        "mean_steps": float(res.steps.mean()),
        "mean_steps_success": float(res.steps[ok].mean()) if ok.any() else float("nan"),
        "optimal_mean_steps": float(optimal.mean()),
        "steps_over_optimal": float((res.steps[ok] / optimal[ok]).mean()) if ok.any() else float("nan"),
    }
    for reason in FAILURES:
        metrics[f"fail_{reason}"] = float((res.failure == reason).mean())
    if res.subgoals is not None:
        metrics["subgoals_per_episode"] = float(res.subgoals.mean())
        metrics["low_success"] = res.low_successes / res.low_runs if res.low_runs else float("nan")
    return metrics
