"""Choosing test-time options on validation draws, then testing the choice on the test draws.

Every candidate setting of the given options is tested on the validation stream of every run (tasks
that leave out each run's test tasks); the best mean test success wins, ties going to the shorter
paths and then to the candidate listed first. Only the winner is then tested on the test stream,
so a published figure never rests on a choice made on its own tasks. The record keeps every
candidate's validation figures beside the choice.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from subgoal.errors import UsageError
from subgoal.experiments.config import dotted_to_nested, safe_yaml


def parse_candidates(items: list[str]) -> list[dict[str, Any]]:
    """``["agent.a=x,y", "agent.b=1,2"]`` -> every combination, as dotted key -> value."""
    axes = []
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not raw:
            raise UsageError(f"--try expects key=value[,value...], got {item!r}")
        values = [safe_yaml(v, f"--try {key}") for v in raw.split(",")]
        axes.append([(key.strip(), v) for v in values])
    return [dict(combo) for combo in itertools.product(*axes)]


def choose(runs: list[Path], candidates: list[dict[str, Any]], episodes: int) -> dict:
    """The choice among ``candidates`` on validation draws, and its test on the test draws."""
    from subgoal.experiments.runs.trainer import Trainer

    if not runs or not candidates:
        raise UsageError("give at least one run and one option to try")
    trainers = [Trainer.load(run, quiet=True) for run in runs]
    scored = []
    for options in candidates:
        tests = []
        for trainer in trainers:
            trainer.set_test_options(dotted_to_nested(options))
            tests.append(trainer.final_test(episodes=episodes, write=False, stream="validation"))
        scored.append(
            {
                "options": options,
                "validation_success": float(np.mean([t["success_rate"] for t in tests])),
                "validation_steps_over_optimal": float(np.nanmean([t["steps_over_optimal"] for t in tests])),
            }
        )
    best = max(
        range(len(scored)),
        key=lambda i: (scored[i]["validation_success"], -scored[i]["validation_steps_over_optimal"], -i),
    )
    chosen = scored[best]["options"]
    tested = []
    for run, trainer in zip(runs, trainers):
        trainer.set_test_options(dotted_to_nested(chosen))
        tested.append({"run": str(run), **trainer.final_test(write=False, stream="test")})
    return {
        "chosen_on": "validation",
        "validation_episodes": episodes,
        "candidates": scored,
        "chosen": chosen,
        "test": tested,
    }


def describe(record: dict) -> str:
    keys = list(record["chosen"])
    lines = [
        "| " + " | ".join(keys) + " | validation success | validation steps / optimal |",
        "|---" * (len(keys) + 2) + "|",
    ]
    for c in record["candidates"]:
        mark = " (chosen)" if c["options"] == record["chosen"] else ""
        cells = [str(c["options"][k]) for k in keys]
        lines.append(
            "| "
            + " | ".join(cells)
            + f" | {c['validation_success']:.3f}{mark} | {c['validation_steps_over_optimal']:.3f} |"
        )
    success = np.mean([t["success_rate"] for t in record["test"]])
    lines.append("")
    lines.append(
        f"the choice on the test draws ({len(record['test'])} run(s), {record['test'][0]['test_episodes']} episodes "
        f"each): test success {success:.3f}"
    )
    return "\n".join(lines) + "\n"
