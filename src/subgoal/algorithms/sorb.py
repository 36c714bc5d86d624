"""SoRB: Search on the Replay Buffer (Eysenbach, Salakhutdinov and Levine, NeurIPS 2019), on the
goal-conditioned DDQN+HER of the flat baseline.

Training is the flat DDQN+HER's (``flat.py``): the low level learns to reach goals with hindsight
relabelling, and learns nothing of the graph. Evaluation and test episodes plan:

1. nodes: up to ``max_nodes`` distinct states drawn from the replay buffer;
2. edges: the low level's expected steps between every pair of nodes (its greedy value read as
   steps), cut beyond ``max_dist``; all shortest paths (``hierarchy/waypoint_graph.py``);
3. per episode: the shortest plan start -> nodes -> goal, or straight to the goal when that leg is
   shorter or no plan exists;
4. the low level walks to each waypoint in turn (greedy); a planned leg that takes more than
   twice ``max_dist`` steps is missed, and the episode plans again from where it stands. An
   episode with no plan walks straight to its goal and is not replanned.

The paper's agent estimates distances with a distributional critic ensemble; ours reads the
DDQN's value, the same low level the thesis's hierarchies use.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from subgoal.algorithms.base import SUCCESS, TIMEOUT, TestResults, Trace
from subgoal.algorithms.flat import FlatConfig, FlatDDQN
from subgoal.algorithms.hierarchical import SubgoalMatch
from subgoal.algorithms.options import option
from subgoal.hierarchy.waypoint_graph import WaypointGraph
from subgoal.worlds.core import N_DIRS, World
from subgoal.worlds.oracle import Oracle

EdgeSource = Literal["value", "oracle"]

THESIS_WORLD_MAX_DIST = 10.0  # at FourRooms-15x15; sized with the world (sized_defaults)
GRAPH_FIGURES = ("graph_nodes", "graph_edges", "planning_wall_seconds_per_episode", "replans_per_episode")


@dataclass
class SoRBConfig(FlatConfig):
    """SoRB over the flat DDQN+HER.

    Attributes:
        max_nodes: The most states drawn from the replay as nodes (the paper: 1,000).
        max_dist: Legs the low level expects to take longer are no edges (the paper's MaxDist),
            in primitive steps; sized with the world like H_h.
        edges: ``"value"``: the low level's estimate; ``"oracle"``: exact shortest steps, an upper
            bound for any planner over these nodes, never a row of its own.
        waypoint_match: When a waypoint counts as reached: ``"pose"``, its exact state (a node is
            a state), or ``"cell"``, any direction on its cell. The goal always needs its own.
    """

    max_nodes: int = 1000
    max_dist: float = option(THESIS_WORLD_MAX_DIST, test_time=True)
    edges: EdgeSource = option("value", test_time=True)
    waypoint_match: SubgoalMatch = option("pose", test_time=True)

    def validate(self) -> None:
        super().validate()
        if self.max_nodes <= 0:
            raise ValueError(f"agent.max_nodes must be positive, got {self.max_nodes}")
        if self.max_dist <= 0:
            raise ValueError(f"agent.max_dist must be positive, got {self.max_dist}")


class SoRB(FlatDDQN):
    """DDQN+HER that plans over its replay at evaluation and test."""

    name = "sorb"
    hierarchical = True

    def __init__(self, world: World, cfg: SoRBConfig, seed: int):
        super().__init__(world, cfg, seed)
        self._oracle: Oracle | None = None
        # the last test's graph figures, for the logs (their columns exist from the start)
        self._last_test = dict.fromkeys(GRAPH_FIGURES, float("nan"))

    @classmethod
    def sized_defaults(cls, k: float) -> dict[str, Any]:
        return {"agent.max_dist": math.ceil(THESIS_WORLD_MAX_DIST * k)}

    # --- the graph --------------------------------------------------------------
    def _leg_steps(self, poses: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Steps from each pose to its goal id: the low level's estimate or the exact optimum."""
        if self.cfg.edges == "oracle":
            if self._oracle is None:
                self._oracle = Oracle(self.world)
            return self._oracle.steps(poses, goals).astype(np.float64)
        return self.q.expected_steps_in_bulk(poses, goals).astype(np.float64)

    def _nodes(self, rng: np.random.Generator) -> np.ndarray:
        stored = self.q.buffer.data["next_state"][: len(self.q.buffer)]
        states = np.unique(stored).astype(np.int64)
        if len(states) > self.cfg.max_nodes:
            states = np.sort(rng.choice(states, size=self.cfg.max_nodes, replace=False))
        return states

    def _graph(self, rng: np.random.Generator) -> tuple[np.ndarray, WaypointGraph]:
        nodes = self._nodes(rng)
        n = len(nodes)
        goals = self.world.goal_of_pose(nodes)
        legs = self._leg_steps(np.repeat(nodes, n), np.tile(goals, n)).reshape(n, n)
        return nodes, WaypointGraph(legs, self.cfg.max_dist)

    def _plans(
        self, nodes: np.ndarray, graph: WaypointGraph, poses: np.ndarray, goals: np.ndarray
    ) -> list[tuple[list[int], bool]]:
        """Each episode's waypoints as goal ids, its own goal last, and whether the plan is the
        graph's (or the direct leg within ``max_dist``) rather than the fallback straight to the goal."""
        n, b = len(nodes), len(poses)
        node_goals = self.world.goal_of_pose(nodes)
        to_nodes = self._leg_steps(np.repeat(poses, n), np.tile(node_goals, b)).reshape(b, n)
        from_nodes = self._leg_steps(np.tile(nodes, b), np.repeat(goals, n)).reshape(b, n)
        direct = self._leg_steps(poses, goals)
        here = self.world.goal_of_pose(poses)
        plans = []
        for k in range(b):
            path, length = graph.plan(to_nodes[k], from_nodes[k], direct[k])
            # the replay holds the state itself and the goal as nodes: neither is a waypoint
            route = [int(g) for g in node_goals[path] if g != here[k] and g != goals[k]]
            plans.append((route + [int(goals[k])], bool(np.isfinite(length))))
        return plans

    def _follow(
        self, plans: list[tuple[list[int], bool]], episodes: np.ndarray, patience: np.ndarray
    ) -> list[list[int]]:
        """The routes of ``plans``, setting each episode's patience for its legs."""
        for k, (_, guided) in zip(episodes.tolist(), plans):
            patience[k] = 2 * math.ceil(self.cfg.max_dist) if guided else np.inf
        return [route for route, _ in plans]

    # --- greedy episodes ------------------------------------------------------------
    def test(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> TestResults:
        result = self._walk(starts, goals, rng)[0]
        self._last_test = result.extra
        return result

    def diagnostics(self) -> dict[str, float]:
        return {**super().diagnostics(), **self._last_test}

    def trace(self, start: int, goal: int, rng: np.random.Generator) -> Trace:
        result, frames, solution = self._walk(np.array([start]), np.array([goal]), rng, record=True)
        return Trace(
            goal=goal,
            poses=[pose for pose, _ in frames],
            stacks=[stack for _, stack in frames],
            success=bool(result.success[0]),
            solution=solution,
        )

    def _walk(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator, record: bool = False):
        """Every episode in lock step: one batched greedy call per step, plans made and remade in
        batches. With ``record``, also the first episode's frames (pose, waypoints ahead) and its
        solution (start, then each waypoint as reached)."""
        world = self.world
        tic = time.perf_counter()
        nodes, graph = self._graph(rng)
        planning = time.perf_counter() - tic
        n = len(starts)
        poses = np.asarray(starts, dtype=np.int64).copy()
        goals = np.asarray(goals, dtype=np.int64)
        steps = np.zeros(n, dtype=np.int64)
        leg_steps = np.zeros(n, dtype=np.int64)
        success = np.zeros(n, dtype=bool)
        waypoints = np.zeros(n, dtype=np.int64)
        reached_legs = replans = 0
        # a planned leg that takes over twice the longest edge is missed; the fallback straight to
        # the goal is never replanned (with no edge at all, SoRB is its low level alone)
        patience = np.full(n, np.inf)
        by_cell = self.cfg.waypoint_match == "cell"

        tic = time.perf_counter()
        plans = self._follow(self._plans(nodes, graph, poses, goals), np.arange(n), patience)
        planning += time.perf_counter() - tic
        waypoints += [len(p) - 1 for p in plans]
        frames = [(int(poses[0]), plans[0][:-1])] if record else []
        solution = [int(poses[0])]
        active = np.arange(n)
        for _ in range(world.max_steps):
            targets = np.array([plans[k][0] for k in active], dtype=np.int64)
            actions = world.slipped_all(self.q.greedy(poses[active], targets))
            poses[active] = world.next_pose[poses[active], actions]
            steps[active] += 1
            leg_steps[active] += 1
            achieved = world.goal_of_pose(poses[active])
            at_goal = achieved == goals[active]
            if by_cell:  # the goal itself is never matched by its cell: it needs its own pose
                on_target = poses[active] // N_DIRS == world.goal_cell(targets)
                at_waypoint = on_target & (targets != goals[active]) & ~at_goal
            else:
                at_waypoint = (achieved == targets) & ~at_goal
            success[active[at_goal]] = True
            if record and (at_waypoint[0] or at_goal[0]):
                solution.append(int(poses[0]))
            for k in active[at_waypoint]:
                plans[k].pop(0)
                leg_steps[k] = 0
            reached_legs += int(at_waypoint.sum() + at_goal.sum())
            if record:
                frames.append((int(poses[0]), plans[0][:-1]))
            active = active[~at_goal]
            missed = active[leg_steps[active] > patience[active]]
            if len(missed):
                tic = time.perf_counter()
                fresh = self._follow(self._plans(nodes, graph, poses[missed], goals[missed]), missed, patience)
                planning += time.perf_counter() - tic
                for k, plan in zip(missed.tolist(), fresh):
                    plans[k] = plan
                    waypoints[k] += len(plan) - 1
                leg_steps[missed] = 0
                replans += len(missed)
            if len(active) == 0:
                break
        # every leg was reached, missed (and replanned) or under way when the step limit came
        legs = reached_legs + replans + len(active)
        result = TestResults(
            steps=steps,
            success=success,
            failure=np.where(success, SUCCESS, TIMEOUT),
            subgoals=waypoints,
            low_runs=legs,
            low_successes=reached_legs,
            extra={
                "graph_nodes": float(len(nodes)),
                "graph_edges": float(graph.edges),
                "planning_wall_seconds_per_episode": planning / n,
                "replans_per_episode": replans / n,
            },
        )
        return result, frames, solution
