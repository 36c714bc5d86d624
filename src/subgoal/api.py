"""The Python front door: train, load, act and evaluate, the same runs as the command line.

import gymnasium as gym
import subgoal

run = subgoal.train("rcvl", "FourRooms-15x15", episodes=2000, seed=0, out="runs/rcvl")
run = subgoal.load("runs/rcvl")            # later, or in another process
env = gym.make("subgoal/FourRooms-15x15-v0")
obs, _ = env.reset(seed=1)
run.reset()
while True:
    obs, reward, terminated, truncated, _ = env.step(run.act(obs))
    if terminated or truncated:
        break
run.evaluate(episodes=1000)                # the test.json fields
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np

from subgoal.errors import UsageError


def _nested(overrides: dict[str, Any]) -> dict:
    """Overrides as dotted keys (``{"agent.radius": 2}``) or nested dicts (``agent={"radius": 2}``),
    merged at every depth (a dotted key beside a nested dict of the same branch keeps both)."""
    from subgoal.experiments.config import dotted_to_nested

    def merge(into: dict, other: dict) -> dict:
        for key, value in other.items():
            if isinstance(value, dict) and isinstance(into.get(key), dict):
                merge(into[key], value)
            else:
                into[key] = value
        return into

    plain = copy.deepcopy({k: v for k, v in overrides.items() if "." not in k})
    return merge(plain, dotted_to_nested({k: v for k, v in overrides.items() if "." in k}))


def train(
    algo: str,
    env: str = "FourRooms-15x15",
    episodes: int | None = None,
    seed: int = 0,
    out: str | Path | None = None,
    preset: str | None = None,
    progress: bool = False,
    overwrite: bool = False,
    **overrides: Any,
) -> Run:
    """Train ``algo`` on ``env`` into a run directory, as ``subgoal train`` does, and return the run.

    Args:
        algo: ``ddqn``, ``ddqn-her``, ``lrgp``, ``rcrl``, ``rcvl``, ``sorb``, ``hierq`` or, on a
            continuous world, ``sac-her`` (``rcvl`` and ``lrgp`` run there too).
        env: Any world name, Gymnasium id or map file, or a continuous world (``PointMaze_...``).
        episodes: Training episodes (default: the configuration's, 25,000; the thesis preset 50,000).
        seed: The one seed of the run.
        out: The run directory (default ``runs/ALGO-ENV-sSEED``, as the command line).
        preset: ``default``, ``thesis``, ``original`` (and the algorithm's own).
        progress: Show a progress bar.
        overwrite: Replace a subgoal run already in ``out``.
        **overrides: Configuration keys, dotted (``**{"agent.radius": 2}``) or nested (``agent={...}``).
    """
    from subgoal.experiments.runs.trainer import Trainer
    from subgoal.experiments.setup import default_run_dir, resolve_config

    cfg = resolve_config(
        algo,
        preset=preset or "default",
        overrides=_nested(overrides),
        env=env,
        seed=seed,
        episodes=episodes,
        alone=True,
    )
    out = Path(out) if out is not None else default_run_dir(cfg)
    Trainer.create(cfg, out, overwrite=overwrite, quiet=not progress).train()
    return Run(out)


def load(run_dir: str | Path) -> Run:
    """A finished or interrupted run, as of its newest checkpoint."""
    return Run(Path(run_dir))


class Run:
    """A run directory and its trained agent.

    Attributes:
        path: The run directory.
        config: The resolved configuration it ran with (``TrainConfig``).
        episodes_trained: Episodes of the checkpoint loaded.
    """

    def __init__(self, path: Path):
        from subgoal.experiments.runs.trainer import Trainer

        self.path = Path(path)
        self._trainer = Trainer.load(self.path, quiet=True)
        self.config = self._trainer.cfg
        self.episodes_trained = self._trainer.episode
        self.reset()

    def __repr__(self) -> str:
        cfg = self.config
        return f"Run({str(self.path)!r}, algo={cfg.algo!r}, env={cfg.env!r}, episodes={self.episodes_trained})"

    @property
    def metrics(self):
        """metrics.csv as a pandas DataFrame, one row per evaluation."""
        import pandas as pd

        return pd.read_csv(self.path / "metrics.csv")

    @property
    def test(self) -> dict | None:
        """The final test (test.json), or None before the run has finished."""
        from subgoal.experiments.files import read_json

        path = self.path / "test.json"
        return read_json(path) if path.is_file() else None

    def evaluate(self, episodes: int = 1000, seed: int | None = None, stream: str = "test") -> dict:
        """A greedy test of the agent on its own random stream: the fields of test.json (nothing is
        written). ``stream="validation"`` draws tasks that leave out every task of the run's test,
        the draws to choose options on."""
        return self._trainer.final_test(episodes=episodes, seed=seed, write=False, stream=stream)

    def reset(self) -> None:
        """Forget the current episode: the next ``act`` plans afresh, from a fresh stream for any
        randomness a greedy episode has (LRGP's re-proposals after a wall)."""
        self._plan: list[int] = []
        self._step = 0
        self._goal: int | None = None
        self._rng = np.random.default_rng([self.config.seed, 0x5EED])

    def act(self, obs: dict):
        """The agent's action for a Gymnasium observation ``{"state": (x, y, dir), "goal": ...}`` of its world
        (on a continuous world: PointMaze's ``{"observation", "desired_goal", ...}``, flat SAC+HER only).

        The whole hierarchy decides: the greedy episode from this state (subgoal proposals, then the
        low level's actions) is planned once and followed; an observation off that plan (another
        start, a moved agent, a new goal) plans again. Where the agent has no move left (the
        hierarchy gave up, say) it turns left.
        """
        algo, world = self._trainer.algo, self._trainer.world
        if getattr(world, "continuous", False):
            if algo.hierarchical:
                raise UsageError(
                    "a hierarchy on a continuous world keeps the ball's state in its own episodes: "
                    "use Run.evaluate or subgoal render, not act"
                )
            state, goal_xy = np.asarray(obs["observation"], dtype=np.float64), np.asarray(obs["desired_goal"])
            return algo.sac.act(world.features_one(state, goal_xy))[0]
        if self.config.algo == "rcrl":
            raise UsageError("RCRL moves its agent by hand (manual positioning): it cannot act in an environment")
        pose = world.pose_of(np.asarray(obs["state"]).tolist())
        goal_coords = np.asarray(obs["goal"]).tolist()
        goal = world.goal_id(goal_coords[:2] if world.goal_mode == "position" else goal_coords)
        on_plan = self._step + 1 < len(self._plan) and self._plan[self._step] == pose and goal == self._goal
        if not on_plan:
            self._plan, self._step, self._goal = algo.trace(pose, goal, self._rng).poses, 0, goal
        if self._step + 1 >= len(self._plan):
            return 0
        following = self._plan[self._step + 1]
        self._step += 1
        return int(np.flatnonzero(world.next_pose[pose] == following)[0])
