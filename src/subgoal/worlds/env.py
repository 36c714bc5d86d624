"""Gymnasium environments over the fast core.

``GridEnv`` is the Simple-MiniGrid world with the Gymnasium API: observation
``{"state": (x, y, dir), "goal": (x, y[, dir])}``, actions 0 turn left, 1 turn
right, 2 forward, reward -1 per step and 0 on the step that reaches the goal,
which terminates; truncation after ``max_steps``.

``GoalDictView`` exposes the same world as a goal-conditioned dict
(``observation`` / ``achieved_goal`` / ``desired_goal``) with a vectorised
``compute_reward``, the interface of Stable-Baselines3's ``HerReplayBuffer``.
"""

from __future__ import annotations

import operator
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from subgoal.worlds.core import N_ACTIONS, N_DIRS, GoalMode, World
from subgoal.worlds.layout import Layout
from subgoal.worlds.render import Renderer


class GridEnv(gym.Env):
    """A goal-conditioned grid world.

    Args:
        layout: The map (a ``Layout``, or ASCII text).
        goal_mode: ``"pose"`` (x, y, dir goals, the thesis) or ``"position"``
            (x, y goals, the original environment and LRGP).
        max_steps: Truncation limit; default 4 * (width + height), 120 at 15x15.
        slip: The probability that an action is replaced by a uniformly drawn one (drawn from the
            environment's ``np_random``); a ``-slipNN`` world name sets it.
        render_mode: ``None`` or ``"rgb_array"``.
        tile_size: Pixels per cell in rendered frames.

    Reset options: ``{"start": (x, y, dir), "goal": (x, y[, dir])}``; either
    may be given, the other is drawn from the reset distribution conditioned
    on a different cell.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 6}

    def __init__(
        self,
        layout: Layout | str,
        goal_mode: GoalMode = "pose",
        max_steps: int | None = None,
        render_mode: str | None = None,
        tile_size: int = 32,
        slip: float = 0.0,
    ):
        if isinstance(layout, str):
            layout = Layout.from_ascii(layout)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unknown render mode {render_mode!r}; only 'rgb_array' is supported")
        self.world = World(layout, goal_mode, max_steps, slip)
        self.render_mode = render_mode
        self.tile_size = tile_size
        w, h = layout.width, layout.height
        goal_nvec = [w, h, N_DIRS] if goal_mode == "pose" else [w, h]
        self.observation_space = spaces.Dict(
            {"state": spaces.MultiDiscrete([w, h, N_DIRS]), "goal": spaces.MultiDiscrete(goal_nvec)}
        )
        self.action_space = spaces.Discrete(N_ACTIONS)
        # Python lists: indexing them is several times faster than numpy scalars.
        self._next = self.world.next_pose.tolist()
        self._goal_of_pose = self.world.goal_of_pose(np.arange(self.world.n_poses)).tolist()
        self._pose_obs = [row for row in self.world.pose_xyd.astype(np.int64)]
        self._renderer: Renderer | None = None
        self.pose = 0
        self.goal = 1
        self.steps = 0
        self._goal_obs = self.world.goal_xy(self.goal)
        self.subgoals: list[tuple[int, ...]] = []

    # --- Gymnasium API -------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.world.slip_rng = self.np_random  # a slippery world slips on the environment's own stream
        options = options or {}
        unknown = set(options) - {"start", "goal"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; use 'start' and/or 'goal'")
        start, goal = self.world.sample_start_goal(self.np_random)
        if "start" in options:
            start = self.world.pose_of(options["start"])
        if "goal" in options:
            goal = self.world.goal_id(options["goal"])
        # Only one given: redraw the other until the cells differ (the reset distribution's rule).
        while self.world.goal_cell(goal) == start // N_DIRS:
            if "start" in options and "goal" in options:
                break
            s, g = self.world.sample_start_goal(self.np_random)
            start = start if "start" in options else s
            goal = goal if "goal" in options else g
        self.pose, self.goal, self.steps = start, goal, 0
        self._goal_obs = self.world.goal_xy(goal).astype(np.int64)
        self.subgoals = []
        return self._obs(), self._info()

    def step(self, action):
        try:
            a = operator.index(action)
        except TypeError:
            a = -1
        if not 0 <= a < N_ACTIONS:  # a negative index would otherwise pick an action from the end
            raise ValueError(f"action {action!r} is not in the action space Discrete({N_ACTIONS})")
        self.pose = pose = self._next[self.pose][self.world.slipped(a) if self.world.slip else a]
        self.steps += 1
        terminated = self._goal_of_pose[pose] == self.goal
        truncated = self.steps >= self.world.max_steps and not terminated
        obs = {"state": self._pose_obs[pose].copy(), "goal": self._goal_obs.copy()}
        return obs, (0.0 if terminated else -1.0), terminated, truncated, {"is_success": terminated}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.frame()

    # --- beyond Gymnasium ------------------------------------------------------
    def set_pose(self, pose) -> dict[str, np.ndarray]:
        """Manual positioning: put the agent at (x, y, dir) without spending a step.

        Reverse-curriculum methods (RCRL) start sub-trajectories from proposed
        states; this is how they move the agent there. Returns the observation.
        """
        self.pose = self.world.pose_of(pose)
        return self._obs()

    def set_goal(self, goal) -> dict[str, np.ndarray]:
        """Replace the episode goal by (x, y[, dir]); returns the observation."""
        self.goal = self.world.goal_id(goal)
        self._goal_obs = self.world.goal_xy(self.goal).astype(np.int64)
        return self._obs()

    def frame(self) -> np.ndarray:
        """An RGB frame of the current pose, goal and subgoal stack (``self.subgoals``)."""
        if self._renderer is None:
            self._renderer = Renderer(self.world.layout.walls, self.tile_size)
        return self._renderer.frame(tuple(self.world.pose_xyd[self.pose]), tuple(self._goal_obs), self.subgoals)

    def _obs(self) -> dict[str, np.ndarray]:
        return {"state": self._pose_obs[self.pose].copy(), "goal": self._goal_obs.copy()}

    def _info(self) -> dict[str, Any]:
        return {"is_success": self._goal_of_pose[self.pose] == self.goal}


class GoalDictView(gym.Wrapper):
    """The goal-conditioned dict interface (``observation``, ``achieved_goal``,
    ``desired_goal``) with a vectorised ``compute_reward``, as Stable-Baselines3's
    ``HerReplayBuffer`` expects."""

    def __init__(self, env: GridEnv | gym.Env):
        super().__init__(env)
        base: GridEnv = env.unwrapped  # type: ignore[assignment]
        w, h = base.world.layout.width, base.world.layout.height
        goal_space = base.observation_space["goal"]
        self._goal_dim = len(goal_space.nvec)
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.MultiDiscrete([w, h, N_DIRS]),
                "achieved_goal": goal_space,
                "desired_goal": goal_space,
            }
        )

    def _convert(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        state = obs["state"]
        return {"observation": state, "achieved_goal": state[: self._goal_dim].copy(), "desired_goal": obs["goal"]}

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self._convert(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._convert(obs), reward, terminated, truncated, info

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        """0 where the achieved goal equals the desired one, -1 elsewhere; any batch shape."""
        achieved = np.asarray(achieved_goal)
        desired = np.asarray(desired_goal)
        return -np.any(achieved != desired, axis=-1).astype(np.float32)
