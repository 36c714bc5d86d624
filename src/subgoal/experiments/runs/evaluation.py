"""The evaluation protocol: greedy episodes on random streams of their own, measured against the
exact optimum.

Three streams, none of them a training stream: the evaluations during training, the final test,
and the validation draws on which any option, margin or budget is chosen. Validation draws leave
out every (start, goal) pair of the run's own test draws, so a choice made on them is never made
on a task it is reported on."""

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
VALIDATION_STREAM = 3
STREAMS = ("test", "validation")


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


def final_test_draws(world: World, seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.random.Generator]:
    """The test's ``n`` (start, goal) draws for ``seed``, and its stream as it stands after them."""
    rng = np.random.default_rng([seed, TEST_STREAM])
    starts, goals = world.sample_start_goal(rng, n)
    return starts, goals, rng


def validation_draws(
    world: World, seed: int, n: int, test_episodes: int
) -> tuple[np.ndarray, np.ndarray, np.random.Generator]:
    """``n`` draws of the reset distribution on the validation stream of ``seed``, leaving out every
    pair of that seed's ``test_episodes`` test draws; and the stream as it stands after them."""
    test_starts, test_goals, _ = final_test_draws(world, seed, test_episodes)
    taken = np.unique(world.task_keys(test_starts, test_goals))
    # a grid world's tasks can all be drawn; a continuous world's cannot
    if not getattr(world, "continuous", False) and world.n_tasks <= len(taken):
        raise UsageError(
            f"the test's {test_episodes:,} draws hold every task of {world.layout.name}: none is left to validate on"
        )
    rng = np.random.default_rng([seed, VALIDATION_STREAM])
    kept, count = [], 0
    while count < n:
        s, g = world.sample_start_goal(rng, n)
        fresh = ~np.isin(world.task_keys(s, g), taken)
        kept.append((s[fresh], g[fresh]))
        count += int(fresh.sum())
    starts, goals = (np.concatenate(parts) for parts in zip(*kept))
    return starts[:n], goals[:n], rng


def evaluate(algo: Algorithm, world: World, oracle: Oracle, rng: np.random.Generator, n: int) -> dict[str, float]:
    """Run ``n`` greedy episodes drawn from the reset distribution on ``rng`` and summarise them."""
    starts, goals = world.sample_start_goal(rng, n)
    return evaluate_draws(algo, oracle, starts, goals, rng)


def evaluate_draws(
    algo: Algorithm, oracle: Oracle, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator
) -> dict[str, float]:
    """Greedy episodes from the given starts to the given goals, summarised; ``rng`` is the stream
    of any randomness the episodes themselves need.

    ``steps_over_optimal`` is the mean, over successful episodes, of steps
    divided by that episode's optimal steps.
    """
    check_test_fits(len(starts))
    with algo.world.slips_from(rng):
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
    metrics.update(res.extra)
    return metrics
