"""``subgoal render``: a world with a random episode, or a trained run's greedy episodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from subgoal.errors import UsageError
from subgoal.experiments.config import check_seed
from subgoal.worlds.limits import check_render_fits
from subgoal.worlds.render import Renderer, save_gif, save_png


def _frames(world, trace, renderer: Renderer) -> list[np.ndarray]:
    goal = tuple(world.goal_xy(trace.goal))
    return [
        renderer.frame(tuple(world.pose_xyd[p]), goal, [tuple(world.goal_xy(s)) for s in stack])
        for p, stack in zip(trace.poses, trace.stacks)
    ]


def _render_continuous(world, algo, folder: Path, episodes: int, rng: np.random.Generator) -> list[Path]:
    from subgoal.experiments.reports.continuous_pictures import draw_continuous_trace

    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for k in range(episodes):
        start, goal = world.sample_start_goal(rng)
        trace = algo.trace(start, goal, rng)
        # the cells the episode's subgoals stood on: every stack entry above the goal
        subgoals = sorted({int(algo.grid.goal_cell(e)) for stack in trace.stacks for e in stack[1:]})
        written.append(draw_continuous_trace(world, trace, folder / f"episode-{k}.png", subgoals))
    return written


def render_target(target: str, out: Path | None, episodes: int = 1, seed: int = 0) -> list[Path]:
    """Write pictures; returns the files written."""
    from subgoal.experiments.runs.rundir import is_run_dir
    from subgoal.experiments.runs.trainer import Trainer

    if episodes <= 0:
        raise ValueError(f"--episodes must be positive, got {episodes}")
    check_seed(seed, "--seed")
    path = Path(target)
    rng = np.random.default_rng(seed)
    written: list[Path] = []
    if path.is_dir() and is_run_dir(path):
        trainer = Trainer.load(path, quiet=True)
        if trainer.episode == 0:
            raise UsageError(f"{str(path)!r} has no checkpoint yet: there is no trained agent to draw")
        world, algo = trainer.world, trainer.algo
        folder = Path(out) if out else path / "pictures"
        if getattr(world, "continuous", False):
            return _render_continuous(world, algo, folder, episodes, rng)
        check_render_fits(world.layout, world.max_steps + 1, Renderer.TILE)
        folder.mkdir(parents=True, exist_ok=True)
        renderer = Renderer(world.layout.walls)
        for k in range(episodes):
            start, goal = world.sample_start_goal(rng)
            trace = algo.trace(start, goal, rng)
            frames = _frames(world, trace, renderer)
            gif = folder / f"episode-{k}.gif"
            save_gif(frames, gif)
            written.append(gif)
            if algo.hierarchical:
                from subgoal.experiments.reports.paths import draw_path

                png = folder / f"path-{k}.png"
                draw_path(world, trace, png)
                written.append(png)
        return written

    from subgoal.algorithms.base import Trace
    from subgoal.worlds import World, resolve_layout

    layout = resolve_layout(target)
    check_render_fits(layout, layout.step_limit + 1, Renderer.TILE)
    world = World(layout)
    renderer = Renderer(layout.walls)
    start, goal = world.sample_start_goal(rng)
    poses, pose = [start], start
    for a in rng.integers(3, size=world.max_steps):
        pose = int(world.next_pose[pose, a])
        poses.append(pose)
        if pose == goal:
            break
    trace = Trace(goal=goal, poses=poses, stacks=[[] for _ in poses], success=pose == goal)
    frames = _frames(world, trace, renderer)
    stem = Path(out) if out else Path(f"{layout.name}")
    stem = stem.with_suffix("")
    stem.parent.mkdir(parents=True, exist_ok=True)
    save_png(frames[0], stem.with_suffix(".png"))
    save_gif(frames, stem.with_suffix(".gif"))
    return [stem.with_suffix(".png"), stem.with_suffix(".gif")]
