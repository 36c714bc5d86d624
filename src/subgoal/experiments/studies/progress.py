"""How far a study has got: each trial's state in a line, and the training left, in episodes or
environment steps and in core-hours at the pace of the study's own finished trials."""

from __future__ import annotations

import statistics
from collections import Counter, defaultdict

STATES = ("finished", "running", "interrupted", "failed", "not started")
AFTER_TRAINING_NOTES = {
    "due": "; its tests after training (options sweep, also_test) are due (the next study run makes them)",
    "lost": "; its tests after training were never made and its checkpoint is gone (retrain it to make them)",
}


def status_lines(trials: list, states: list[dict]) -> list[str]:
    """A line for each trial (``states`` from ``executors.trial_state``, in the order of ``trials``),
    then the counts and the work left, then the pace's estimate where there is one."""
    lines = [f"  {s['state']:<12} {s['name']}  {_detail(s)}" for s in states]
    counts = Counter(s["state"] for s in states)
    unfinished = [s for s in states if s["state"] != "finished"]
    by_steps = [s for s in unfinished if s["budget"]]
    by_episodes = [s for s in unfinished if not s["budget"]]
    left = []
    if by_episodes or not by_steps:
        left.append(f"{sum(work_left(s) for s in by_episodes):,} episodes")
    if by_steps:
        left.append(f"{sum(work_left(s) for s in by_steps):,} environment steps")
    summary = ", ".join(f"{counts[k]} {k}" for k in STATES if counts[k])
    adopted = sum(1 for s in states if s.get("adopted"))
    lines.append(f"{summary}{f' ({adopted} adopted)' if adopted else ''}; {' and '.join(left)} left to train")
    if pace := pace_left(trials, states):
        lines.append(pace)
    return lines


def _detail(s: dict) -> str:
    if s["state"] == "finished":
        detail = f"test success {s['success']:.3f}" + (", adopted" if s["adopted"] else "")
        detail += AFTER_TRAINING_NOTES.get(s["after_training"], "")
    elif s["state"] == "failed":
        detail = s["error"]
    elif s["state"] == "not started":
        detail = f"{s['budget']:,} environment steps" if s["budget"] else f"{s['episodes']} episodes"
    elif s["budget"]:
        detail = f"evaluated to {s['env_steps']:,} of {s['budget']:,} environment steps (episode {s['episode']})"
    else:
        detail = f"evaluated to episode {s['episode']} of {s['episodes']}"
    if s.get("differs"):
        detail += f"; ran another configuration than today's: {', '.join(s['differs'])}"
    return detail


def work_left(state: dict) -> int:
    """What a trial has left to train: environment steps under a budget of them, else episodes."""
    if state["budget"]:
        return max(state["budget"] - state["env_steps"], 0)
    return state["episodes"] - state["episode"]


def core_time(seconds: float) -> str:
    """A training time as a planner reads it: hours from one up, else minutes."""
    if seconds >= 3600:
        return f"about {seconds / 3600:.1f} core-hours"
    return f"about {seconds / 60:.0f} core-minutes" if seconds >= 60 else "under a core-minute"


def pace_left(trials: list, states: list[dict]) -> str:
    """The training time left at the pace of the finished trials trained here (adopted ones ran
    elsewhere): each unfinished trial at the median seconds per episode (per environment step, for
    a budget of steps) of its condition's finished trials, else of its algorithm's in its world."""
    paces: dict[tuple, list[float]] = defaultdict(list)
    for trial, s in zip(trials, states):
        if s["state"] == "finished" and not s["adopted"] and s.get("wall_seconds"):
            work = s["env_steps"] if s["budget"] else s["episodes"]
            for key in (trial.condition, (trial.algo, trial.env)):
                paces[key].append(s["wall_seconds"] / max(work, 1))
    pending = [(trial, s) for trial, s in zip(trials, states) if s["state"] != "finished"]
    seconds, unknown = 0.0, 0
    for trial, s in pending:
        pace = paces.get(trial.condition) or paces.get((trial.algo, trial.env))
        if not pace:
            unknown += 1
            continue
        seconds += statistics.median(pace) * work_left(s)
    if unknown == len(pending):  # nothing left, or nothing to go by
        return ""
    text = f"at the pace of this study's finished trials: {core_time(seconds)} of training"
    if unknown:
        text += f", and {unknown} trial(s) with no finished trial of their algorithm in their world"
    return text + " (wall-clock beside other work: an upper bound; tests after training not counted)"
