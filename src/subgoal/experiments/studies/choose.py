"""Choosing test-time options on validation draws, then testing the choice on the test draws.

Every candidate setting of the given options is tested on the validation stream of every run (tasks
that leave out each run's test tasks); the best mean success over the runs wins, ties going to the
shorter paths and then to the candidate listed first. Only the winner's test is reported, so a
published figure never rests on a choice made on its own tasks.

Two ways to get there, one rule:

- ``choose``: the runs' checkpoints at hand, every candidate is validated and only the winner tested.
- ``sweep_run`` then ``choose_from_sweeps``: each run, while its checkpoint exists, validates *and*
  tests every candidate into a sweep record kept beside its test (a study does this for the
  algorithms of its ``choose`` key); the choice is made later from the archived records, reading
  their validation figures only, over the condition's finished seeds (a report makes it anew as
  seeds finish; each row says how many it rests on). A checkpoint is never
  archived, so this is how a choice survives the machine its runs trained on.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from subgoal.errors import UsageError
from subgoal.experiments.config import dotted_to_nested, safe_yaml

SWEEP_FILE = "options.json"  # a run's sweep record, beside its test.json


def parse_candidates(items: list[str]) -> list[dict[str, Any]]:
    """``["agent.a=x,y", "agent.b=1,2"]`` -> every combination, as dotted key -> value."""
    axes = []
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not raw:
            raise UsageError(f"--try expects key=value[,value...], got {item!r}")
        values = [safe_yaml(v, f"--try {key}") for v in raw.split(",")]
        axes.append([(key.strip(), v) for v in values])
    return combinations(axes)


def combinations(axes: list[list[tuple[str, Any]]]) -> list[dict[str, Any]]:
    """Every combination of the axes' (dotted key, value) pairs, the first axis slowest."""
    return [dict(combo) for combo in itertools.product(*axes)]


def _validate(trainer, options: dict, episodes: int) -> dict:
    trainer.set_test_options(dotted_to_nested(options))
    return trainer.final_test(episodes=episodes, write=False, stream="validation")


def _test(trainer, options: dict) -> dict:
    trainer.set_test_options(dotted_to_nested(options))
    return trainer.final_test(write=False, stream="test")


def _scores(candidates: list[dict], validations: list[list[dict]]) -> list[dict]:
    """Each candidate's validation figures, the mean over the runs (``validations[run][candidate]``)."""
    return [
        {
            "options": options,
            "validation_success": float(np.mean([v[i]["success_rate"] for v in validations])),
            "validation_steps_over_optimal": float(np.nanmean([v[i]["steps_over_optimal"] for v in validations])),
        }
        for i, options in enumerate(candidates)
    ]


def _best(scored: list[dict]) -> int:
    return max(
        range(len(scored)),
        key=lambda i: (scored[i]["validation_success"], -scored[i]["validation_steps_over_optimal"], -i),
    )


def _record(scored: list[dict], episodes: int, tested: list[dict]) -> dict:
    return {
        "chosen_on": "validation",
        "validation_episodes": episodes,
        "candidates": scored,
        "chosen": scored[_best(scored)]["options"],
        "test": tested,
    }


def choose(runs: list[Path], candidates: list[dict[str, Any]], episodes: int) -> dict:
    """The choice among ``candidates`` on validation draws, and its test on the test draws."""
    from subgoal.experiments.runs.trainer import Trainer

    if not runs or not candidates:
        raise UsageError("give at least one run and one option to try")
    trainers = [Trainer.load(run, quiet=True) for run in runs]
    scored = _scores(candidates, [[_validate(t, c, episodes) for c in candidates] for t in trainers])
    chosen = scored[_best(scored)]["options"]
    return _record(scored, episodes, [{"run": str(run), **_test(t, chosen)} for run, t in zip(runs, trainers)])


def sweep_run(run: Path, candidates: list[dict[str, Any]], episodes: int | None = None) -> dict:
    """Every candidate's validation and test figures on one run (its sweep record)."""
    from subgoal.experiments.runs.trainer import Trainer

    trainer = Trainer.load(run, quiet=True)
    n = trainer.cfg.protocol.test_episodes if episodes is None else episodes
    return {
        "validation_episodes": n,
        "candidates": [
            {"options": c, "validation": _validate(trainer, c, n), "test": _test(trainer, c)} for c in candidates
        ],
    }


def choose_from_sweeps(runs: list[Path], sweeps: list[dict]) -> dict:
    """The choice from the runs' sweep records (their validation figures only), with the chosen
    candidate's recorded tests: the same record as ``choose``."""
    candidates = [c["options"] for c in sweeps[0]["candidates"]]
    if any([c["options"] for c in s["candidates"]] != candidates for s in sweeps):
        raise UsageError("the runs' sweeps tried different candidates: no choice over them")
    episodes = {s["validation_episodes"] for s in sweeps}
    if len(episodes) != 1:
        raise UsageError("the runs' sweeps validated on different numbers of episodes")
    scored = _scores(candidates, [[c["validation"] for c in s["candidates"]] for s in sweeps])
    best = _best(scored)
    tested = [{"run": str(run), **sweep["candidates"][best]["test"]} for run, sweep in zip(runs, sweeps)]
    return _record(scored, episodes.pop(), tested)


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
