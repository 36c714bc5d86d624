"""Hierarchy machinery: Monte-Carlo relabelling, reachability, vicinity, low runs,
the goal stack, RCVL's subgoal choice and preliminary acquisition."""

from __future__ import annotations

import numpy as np
import pytest

from subgoal.algorithms.rcvl import RCVL, PreliminaryConfig, RCVLConfig, value_estimated_targets
from subgoal.hierarchy.episode import EpisodeContext, EpisodeRecord, HighChain
from subgoal.hierarchy.lockstep import alone
from subgoal.hierarchy.low_run import LowLevel, LowRun
from subgoal.hierarchy.memory_paths import MemoryPaths
from subgoal.hierarchy.reachability import ReachabilityIndex
from subgoal.hierarchy.relabel import mc_tuples
from subgoal.hierarchy.vicinity import VicinityMemory
from subgoal.learners.schedules import EpsilonConfig
from subgoal.worlds import Oracle, World, resolve_layout
from subgoal.worlds.core import FORWARD, N_DIRS, TURN_LEFT, TURN_RIGHT


def test_mc_worked_example_gives_the_seven_tuples():
    s1, s2, s3, s4 = 11, 22, 33, 44
    t = mc_tuples([s1, s2, s3, s4], "thesis")
    got = sorted(zip(t["state"].tolist(), t["action"].tolist(), t["reward"].tolist(), t["goal"].tolist()))
    expected = sorted(
        [
            (s1, s2, -1, s2),
            (s1, s2, -2, s3),
            (s1, s2, -3, s4),
            (s1, s3, -3, s4),
            (s2, s3, -1, s3),
            (s2, s3, -2, s4),
            (s3, s4, -1, s4),
        ]
    )  # thesis §4.3.3
    assert got == expected
    assert t["done"].all()


def test_mc_original_variant_drops_goals_one_run_away():
    s1, s2, s3, s4 = 11, 22, 33, 44
    t = mc_tuples([s1, s2, s3, s4], "original")
    got = sorted(zip(t["state"].tolist(), t["action"].tolist(), t["reward"].tolist(), t["goal"].tolist()))
    assert got == sorted([(s1, s2, -2, s3), (s1, s2, -3, s4), (s1, s3, -3, s4), (s2, s3, -2, s4)])
    for n in range(3, 9):  # C(n, 3) tuples for n states; the thesis variant adds the n - 1 single runs
        assert len(mc_tuples(list(range(n)), "original")["state"]) == n * (n - 1) * (n - 2) // 6
        assert len(mc_tuples(list(range(n)), "thesis")["state"]) == n * (n - 1) * (n - 2) // 6 + n - 1
    assert mc_tuples([1, 2], "original") is None
    assert mc_tuples([5], "thesis") is None


def test_reachability_pairs_from_a_hand_built_run():
    world = World(resolve_layout("Empty-5x5"))
    idx = ReachabilityIndex(world)
    a, b, c = world.pose_id(0, 0, 0), world.pose_id(1, 0, 0), world.pose_id(1, 0, 1)
    idx.add_run([a, b, c])
    assert idx.contains(a, b) and idx.contains(a, c) and idx.contains(b, c)
    assert not idx.contains(b, a) and not idx.contains(c, b) and not idx.contains(a, a)
    assert len(idx) == 3
    pos = World(resolve_layout("Empty-5x5"), "position")
    pidx = ReachabilityIndex(pos)
    pidx.add_run([a, b, c])  # position goals: the cell of the later state
    assert pidx.contains(a, pos.cell_index(1, 0)) and not pidx.contains(b, pos.cell_index(1, 0))
    big = ReachabilityIndex(World(resolve_layout("FourRooms-51x51")))
    assert big.nbytes == 10016 * 1252  # one bit per (pose, goal) pair: 12.5 MB


def test_vicinity_radius_and_symmetry():
    world = World(resolve_layout("Empty-5x5"))
    p = [world.pose_id(x, 0, 0) for x in range(4)]  # a solution walking right, one cell per run
    cell = [world.cell_index(x, 0) for x in range(4)]
    v = VicinityMemory(world)
    v.add_solution(p, radius=1, symmetric=False)
    assert [v.candidates(c).tolist() for c in cell] == [[], [p[0]], [p[1]], [p[2]]]
    v2 = VicinityMemory(world)
    v2.add_solution(p, radius=2, symmetric=False)
    assert [v2.candidates(c).tolist() for c in cell] == [[], [p[0]], [p[0], p[1]], [p[1], p[2]]]
    v3 = VicinityMemory(world)
    v3.add_solution(p, radius=1, symmetric=True)
    assert [v3.candidates(c).tolist() for c in cell] == [[p[1]], [p[0], p[2]], [p[1], p[3]], [p[2]]]
    v4 = VicinityMemory(world)
    v4.add_solution([p[0], world.pose_id(0, 0, 1), p[1]], radius=1, symmetric=False)  # same cell: skipped
    assert v4.candidates(cell[0]).tolist() == [] and v4.candidates(cell[1]).tolist() == [world.pose_id(0, 0, 1)]
    assert v4.mean_size() == 1.0
    dense = np.unpackbits(v3.bits, axis=1, count=world.n_poses, bitorder="little").astype(bool)
    legacy = VicinityMemory(world)
    legacy.load_state_dict({"members": dense})  # a checkpoint of one byte a pair
    assert all(legacy.candidates(c).tolist() == v3.candidates(c).tolist() for c in cell)
    assert v3.steps_from(cell[0])[cell].tolist() == [0, 1, 2, 3] == v.steps_from(cell[0])[cell].tolist()
    assert v.steps_from(cell[3])[cell].tolist() == [-1, -1, -1, 0]  # one way: the memory leads only onwards
    assert np.array_equal(legacy.links, v3.links)  # rebuilt from the loaded vicinities
    big = VicinityMemory(World(resolve_layout("FourRooms-51x51")))
    assert big.bits.nbytes == 2504 * 1252  # one bit per (cell, pose) pair: 3.1 MB
    assert big.links.nbytes == 2504 * 313  # and per (cell, cell) pair: 0.8 MB


class OptimalLow:
    """A scripted low policy: the shortest-path action (ties to the lowest action)."""

    def __init__(self, world):
        self.world, self.oracle = world, Oracle(world)

    def act(self, pose, goal):
        nexts = self.world.next_pose[pose]
        return int(np.argmin(self.oracle.steps(nexts, np.full(3, goal))))


class ScriptedLearner:
    """What a ``LowLevel`` reads of its learner, for a scripted policy ``act(pose, goal)``: Q rows
    with 1 on its action and 0 elsewhere, never kept."""

    def __init__(self, act):
        self.act = act

    def known_q(self, pose, goal):
        return None

    def remember_q(self, pose, goal, q):
        return q

    def numpy_q(self, pose, goal):
        q = np.zeros(3, dtype=np.float32)
        q[self.act(pose, goal)] = 1.0
        return q


def script_low(algo, act):
    """The agent's low runs follow ``act(pose, goal)``; its learner's values stay its network's."""
    algo.low_level.learner = ScriptedLearner(act)


def test_low_run_budget_forward_and_steps():
    world = World(resolve_layout("Empty-15x15"))
    low = ScriptedLearner(OptimalLow(world).act)
    start, far = world.pose_id(0, 0, 0), world.pose_id(14, 14, 0)
    run = LowLevel(world, low, 4, "forward").run(start, far, 120)
    assert run.actions.count(FORWARD) <= 4 and len(run.actions) <= 8 and not run.achieved
    assert run.actions.count(FORWARD) == 4 or len(run.actions) == 8
    run = LowLevel(world, low, 4, "steps").run(start, far, 120)
    assert len(run.actions) == 4
    spinner = ScriptedLearner(lambda p, g: TURN_LEFT)  # never moves: stops at 2 H_l actions
    run = LowLevel(world, spinner, 4, "forward").run(start, far, 120)
    assert len(run.actions) == 8 and run.poses[-1] == world.pose_id(0, 0, 0)
    near = world.pose_id(2, 0, 0)
    run = LowLevel(world, low, 4, "forward").run(start, near, 120)
    assert run.achieved and len(run.actions) == 2  # stops on arrival
    run = LowLevel(world, low, 4, "forward").run(start, far, 3)
    assert len(run.actions) == 3  # the episode's steps left


def make_rcvl(world_name="Empty-15x15", **kw):
    world = World(resolve_layout(world_name))
    return RCVL(world, RCVLConfig(**kw), seed=0), world


def test_goal_stack_pops_in_order_and_penalises_illegal_proposals():
    algo, world = make_rcvl()
    script_low(algo, OptimalLow(world).act)
    start, goal = world.pose_id(0, 0, 0), world.pose_id(12, 0, 0)
    sg1, sg2 = world.pose_id(8, 0, 0), world.pose_id(4, 0, 0)
    script = iter([(start, -1), (sg1, -1), (sg2, -1)])  # first an illegal one (the current cell)

    def propose(state, target, ctx):
        subgoal, _ = next(script)
        return subgoal, int(algo.learners.high.grid_ids([subgoal])[0])

    algo.proposer.propose = propose
    for a, b in ((start, sg2), (sg2, sg1), (sg1, goal)):  # each leg known reachable
        algo.learners.reachable.add_run([a, b])
    algo.learners.reachable.bits[start, goal >> 3] = 0
    algo.learners.reachable.bits[start, sg1 >> 3] = 0
    rec = algo.runner.run(start, goal, eps=0.0, train=True, record_frames=True)
    assert rec.success and rec.proposals == 3
    assert rec.penalties == [(start, int(algo.learners.high.grid_ids([start])[0]), goal)]
    stacks = [tuple(st) for _, st in rec.frames]
    assert stacks[0] == () and (goal, sg1) in stacks and stacks[-1] == ()
    assert rec.chains[0].states == [start, sg2, sg1, goal]  # the high-level states
    assert rec.chains[0].costs == [0, 4, 8, 12]
    assert rec.steps == 12  # optimal: 12 forward moves in three runs of 4


def test_subgoal_choice_takes_the_best_candidate_and_falls_back():
    algo, world = make_rcvl()
    target = world.pose_id(10, 10, 0)
    cands = [world.pose_id(9, 10, 0), world.pose_id(10, 9, 1), world.pose_id(8, 8, 2)]
    for c in cands:
        algo.proposer.vicinity.add([world.cell_index(10, 10)], [c])
    scores = {cands[0]: -3.0, cands[1]: -1.5, cands[2]: -2.0}
    algo.learners.high.q_values = lambda s, c, g, which: np.array([scores[int(x)] for x in c])
    state = world.pose_id(0, 0, 0)
    assert alone(algo.proposer.propose(state, target, EpisodeContext(True, [target])))[0] == cands[1]
    calls = []
    answers = iter([(-1, 5), (7, 0)])
    algo.learners.high.proposal_of = lambda out, deterministic, noise=None: (
        calls.append((deterministic, noise)) or next(answers)
    )
    ctx = EpisodeContext(False, [world.pose_id(3, 3, 0)], np.random.default_rng(0))
    assert alone(algo.proposer.propose(state, world.pose_id(3, 3, 0), ctx)) == (-1, 5)
    assert alone(algo.proposer.propose(state, world.pose_id(3, 3, 0), ctx)) == (7, 0)
    assert calls[0] == (True, None)  # deterministic fallback at test time
    assert calls[1][0] and calls[1][1] is not None  # after a wall, a perturbed one
    on_cell = world.pose_id(10, 9, 3)  # the current state's cell is never proposed
    assert alone(algo.proposer.propose(on_cell, target, EpisodeContext(True, [target])))[0] == cands[2]
    # nor a candidate on the cell of a stack entry (exclude_stack), nor one a stuck run failed towards
    assert alone(algo.proposer.propose(state, target, EpisodeContext(True, [target, cands[1]])))[0] == cands[2]
    ctx = EpisodeContext(True, [target])
    ctx.avoid.add((state, cands[1] // N_DIRS))
    assert alone(algo.proposer.propose(state, target, ctx))[0] == cands[2]
    algo.cfg.exclude_stack = False
    assert alone(algo.proposer.propose(state, target, EpisodeContext(True, [target, cands[1]])))[0] == cands[1]


@pytest.mark.parametrize(
    "mode, margin, picks",
    [("never", 1.0, (1, 1)), ("test", 1.0, (1, 2)), ("always", 1.0, (2, 2)), ("test", 0.25, (1, 1))],
    ids=["never", "test", "always", "narrow-margin"],
)
def test_step_tiebreak_prefers_the_shorter_walk_among_near_best_candidates(mode, margin, picks):
    algo, world = make_rcvl(step_tiebreak=mode, step_tiebreak_margin=margin)
    target = world.pose_id(10, 10, 0)
    cands = [world.pose_id(9, 10, 0), world.pose_id(10, 9, 1), world.pose_id(8, 8, 2)]
    for c in cands:
        algo.proposer.vicinity.add([world.cell_index(10, 10)], [c])
    scores = {cands[0]: -3.0, cands[1]: -1.5, cands[2]: -2.0}  # cands[2] is half a run behind the best
    algo.learners.high.q_values = lambda s, c, g, which: np.array([scores[int(x)] for x in c])
    legs = {cands[0]: 1.0, cands[1]: 9.0, cands[2]: 4.0}  # but the shortest walk by the low level's values
    algo.learners.low.expected_steps = lambda poses, goals: np.array(
        [legs[int(p)] if int(g) == target else legs[int(g)] for p, g in zip(poses, goals)]
    )
    state = world.pose_id(0, 0, 0)
    for train, pick in zip((True, False), picks):
        ctx = EpisodeContext(train, [target], None if train else np.random.default_rng(0))
        assert alone(algo.proposer.propose(state, target, ctx))[0] == cands[pick]


def test_memory_paths_add_up_the_cheapest_one_run_legs_of_the_memory():
    world = World(resolve_layout("Empty-15x15"))
    cell, pose = world.cell_index, world.pose_id
    memory = VicinityMemory(world)
    memory.add(
        [cell(3, 0), cell(3, 0), cell(6, 0), cell(6, 0)], [pose(0, 0, 0), pose(0, 0, 1), pose(3, 0, 0), pose(0, 0, 2)]
    )
    legs = {pose(0, 0, 0): 3.0, pose(0, 0, 1): 5.0, pose(3, 0, 0): 0.2, pose(0, 0, 2): 9.0}
    calls = []

    def leg_steps(poses, goals):
        calls.append(len(poses))
        return np.array([legs[int(p)] + (int(g) % N_DIRS) for p, g in zip(poses, goals)])  # a goal's best pose: dir 0

    paths = MemoryPaths(memory, leg_steps)
    steps = paths.steps_from(cell(0, 0))
    # (0,0) -> (3,0): the cheaper of two poses, 3; (3,0) -> (6,0): 0.2 raised to one step; direct 9 is longer
    assert steps[[cell(0, 0), cell(3, 0), cell(6, 0)]].tolist() == [0.0, 3.0, 4.0]
    assert np.isinf(steps[cell(14, 14)]) and np.isinf(paths.steps_from(cell(6, 0))[cell(0, 0)])
    assert calls == [4 * N_DIRS]  # every (pose, goal pose) of the memory in one evaluation, the graph built once
    memory.add([cell(6, 0)], [pose(0, 0, 3)])
    legs[pose(0, 0, 3)] = 2.0
    paths.invalidate()
    assert paths.steps_from(cell(0, 0))[cell(6, 0)] == 2.0


def test_step_estimate_memory_ranks_the_long_leg_by_the_memory_paths():
    algo, world = make_rcvl(step_tiebreak="always", step_tiebreak_margin=10.0, step_estimate="memory")
    cell, pose = world.cell_index, world.pose_id
    target = pose(10, 10, 0)
    cands = [pose(10, 9, 1), pose(9, 10, 0)]
    vicinity = algo.proposer.vicinity
    vicinity.add([cell(10, 10)] * 2, cands)
    state = pose(0, 0, 0)
    vicinity.add_solution([state, pose(5, 5, 0), cands[1]], radius=1, symmetric=False)  # the memory leads to cands[1]
    algo.learners.high.q_values = lambda s, c, g, which: np.zeros(len(c))
    far = {cands[0]: 12.0, cands[1]: 30.0}  # one long read of the low level's values prefers cands[0]

    def expected_steps(poses, goals):
        return np.array([far[int(g)] if int(p) == state and int(g) in far else 4.0 for p, g in zip(poses, goals)])

    algo.learners.low.expected_steps = expected_steps
    ctx = EpisodeContext(True, [target])
    assert alone(algo.proposer.propose(state, target, ctx))[0] == cands[1]  # 4 + 4 through the memory: 8 < 12
    algo.cfg.step_estimate = "low"
    assert alone(algo.proposer.propose(state, target, ctx))[0] == cands[0]
    algo.cfg.step_estimate = "memory"
    vicinity.bits[...] = 0  # a memory without the way there: the low level's read for the unknown
    vicinity.add([cell(10, 10)] * 2, cands)
    assert alone(algo.proposer.propose(state, target, ctx))[0] == cands[0]


@pytest.mark.parametrize("mode, picks", [("never", (0, 0)), ("test", (0, 1)), ("always", (1, 1))])
def test_memory_search_keeps_the_candidates_the_memory_leads_to_in_fewest_steps(mode, picks):
    algo, world = make_rcvl(memory_search=mode, step_tiebreak="never")
    cell = world.cell_index
    target = world.pose_id(10, 0, 0)
    cands = [world.pose_id(9, 0, 2), world.pose_id(10, 1, 3)]  # the critic prefers the first
    vicinity = algo.proposer.vicinity
    vicinity.add([cell(10, 0)] * 2, cands)
    state = world.pose_id(10, 5, 3)
    vicinity.add_solution([state, world.pose_id(10, 3, 3), cands[1]], radius=1, symmetric=False)  # 2 steps
    vicinity.add_solution([state, world.pose_id(7, 3, 3), world.pose_id(8, 1, 0), cands[0]], 1, False)  # 3
    assert vicinity.steps_from(cell(10, 5))[[cell(10, 1), cell(9, 0), cell(10, 0), cell(0, 14)]].tolist() == [
        2,
        3,
        3,
        -1,
    ]
    scores = {cands[0]: -1.0, cands[1]: -2.0}
    algo.learners.high.q_values = lambda s, c, g, which: np.array([scores[int(x)] for x in c])
    for train, pick in zip((True, False), picks):
        ctx = EpisodeContext(train, [target], None if train else np.random.default_rng(0))
        assert alone(algo.proposer.propose(state, target, ctx))[0] == cands[pick]
    far = world.pose_id(0, 14, 0)  # a state the memory leads nowhere from: the critic ranks them all
    ctx = EpisodeContext(False, [target], np.random.default_rng(0))
    assert alone(algo.proposer.propose(far, target, ctx))[0] == cands[0]


class Preferences(ScriptedLearner):
    """A scripted low learner with a fixed order of preference: forward, then left, then right."""

    def __init__(self):
        super().__init__(None)

    def numpy_q(self, pose, goal):
        q = np.zeros(3, dtype=np.float32)
        q[FORWARD], q[TURN_LEFT], q[TURN_RIGHT] = 3.0, 2.0, 1.0
        return q


def test_a_greedy_run_that_breaks_loops_leaves_the_wall_its_greedy_action_runs_into():
    world = World(resolve_layout("Empty-15x15"))
    start = next(p for p in range(world.n_poses) if world.next_pose[p, FORWARD] == p)  # facing a wall
    low, far = LowLevel(world, Preferences(), 4, "forward"), world.pose_id(7, 7, 0)
    stuck = low.run(start, far, 120)
    assert stuck.actions == [FORWARD] * 4 and set(stuck.poses) == {start}  # the same bump until the budget
    run = low.run(start, far, 120, break_loops=True)
    assert run.actions[:3] == [FORWARD, TURN_LEFT, FORWARD]  # back on its pose: the next best action
    assert run.poses[-1] // N_DIRS != start // N_DIRS
    assert low.run(start, far, 120, epsilon=0.0, rng=np.random.default_rng(0)).actions == stuck.actions


def test_the_low_learner_acts_on_the_best_action_outside_those_excluded():
    from subgoal.learners.ddqn import DDQNConfig, GoalDDQN

    world = World(resolve_layout("Empty-5x5"))
    learner = GoalDDQN(world, DDQNConfig(hidden=(16,)), np.random.default_rng(0))
    pose, goal = 3, 40
    order = list(np.argsort(-learner.q_values([pose], [goal])[0]))
    assert learner.act(pose, goal) == order[0]
    assert learner.act(pose, goal, {order[0]}) == order[1]
    assert learner.act(pose, goal, {order[0], order[1]}) == order[2]
    assert learner.act(pose, goal, set(order)) == order[0]  # nothing left untried: the greedy action


def test_the_low_learners_remembered_actions_follow_every_change_of_its_weights():
    from subgoal.learners.ddqn import DDQNConfig, GoalDDQN

    world = World(resolve_layout("Empty-5x5"))
    learner = GoalDDQN(world, DDQNConfig(hidden=(16,), batch_size=4), np.random.default_rng(0))
    other = GoalDDQN(world, DDQNConfig(hidden=(16,), batch_size=4), np.random.default_rng(1))
    negated = {k: -v for k, v in learner.q.state_dict().items()}
    pairs = [(p, g) for p in range(0, world.n_poses, 7) for g in range(0, world.n_goals, 5)]

    def acted():
        return [learner.act(p, g) for p, g in pairs]

    def greedy():
        return [int(np.argmax(learner.q_values([p], [g])[0])) for p, g in pairs]

    before = acted()
    assert before == acted() == greedy()
    other.q.load_state_dict(negated)
    other.q_target.load_state_dict(negated)
    learner.load_state_dict(other.state_dict())
    loaded = acted()
    assert loaded == greedy() and loaded != before
    poses, goals = (np.array(column) for column in zip(*pairs))
    learner.store(poses, np.zeros_like(poses), np.full(len(poses), -1.0), poses, goals, np.zeros(len(poses), bool))
    learner.update(50)
    assert acted() == greedy() != loaded


def test_expected_steps_reads_the_low_value_as_steps():
    algo, world = make_rcvl()
    for gamma, d in ((1.0, np.array([1.0, 2.0, 7.0])), (0.9, np.array([1.0, 3.0, 12.0]))):
        algo.learners.low.cfg.gamma = gamma
        value = -(1 - gamma ** (d - 1)) / (1 - gamma) if gamma < 1 else -(d - 1)  # -1 a step, 0 arriving
        algo.learners.low.numpy_q = lambda poses, goals, v=value: np.stack([v - 1, v, v - 2], axis=1)
        np.testing.assert_allclose(algo.learners.low.expected_steps([0, 1, 2], [3, 4, 5]), d, rtol=1e-6)


def test_shortcut_drops_the_subgoals_above_the_deepest_entry_reachable_now():
    algo, world = make_rcvl()
    s, g, a, b, c = (world.pose_id(x, 0, 0) for x in (0, 12, 9, 6, 3))
    algo.learners.reachable.add_run([s, a])
    stack = [g, a, b, c]
    algo.runner.take_shortcut(s, EpisodeContext(True, stack))
    assert stack == [g, a]
    algo.learners.reachable.add_run([s, g])
    stack = [g, a, b, c]
    ctx = EpisodeContext(False, stack)
    ctx.avoid.add((s, g // N_DIRS))  # a greedy run from s went nowhere towards g: not a shortcut
    algo.runner.take_shortcut(s, ctx)
    assert stack == [g, a]


@pytest.mark.parametrize(
    "mode, calls", [("never", []), ("test", [False]), ("always", [True, False])], ids=["never", "test", "always"]
)
def test_shortcut_modes_say_when_it_is_taken(mode, calls):
    algo, world = make_rcvl(shortcut=mode)
    script_low(algo, OptimalLow(world).act)
    start, goal = world.pose_id(0, 0, 0), world.pose_id(3, 0, 0)
    algo.learners.reachable.add_run([start, goal])
    seen = []
    algo.runner.take_shortcut = lambda state, ctx: seen.append(ctx.train)
    for train in (True, False):
        algo.runner.run(start, goal, eps=0.0, train=train, test_rng=None if train else np.random.default_rng(0))
    assert seen == calls  # True: a training episode, False: a test episode


@pytest.mark.parametrize("retry", [False, True], ids=["thesis", "retry_stuck"])
def test_a_stuck_test_run_fails_or_goes_round_its_target(retry):
    algo, world = make_rcvl(retry_stuck=retry)
    optimal = OptimalLow(world)
    start, goal, detour = world.pose_id(0, 0, 0), world.pose_id(3, 0, 0), world.pose_id(1, 1, 0)
    script_low(algo, lambda pose, target: TURN_LEFT if (pose, target) == (start, goal) else optimal.act(pose, target))
    for a, b in ((start, goal), (start, detour), (detour, goal)):
        algo.learners.reachable.add_run([a, b])
    algo.proposer.vicinity.add([goal // N_DIRS], [detour])
    rec = algo.runner.run(start, goal, eps=0.0, train=False, test_rng=np.random.default_rng(0))
    if retry:
        assert rec.success and rec.proposals == 1 and rec.solution[0] == rec.solution[1] == start
    else:
        assert not rec.success and rec.failure == "stuck" and rec.proposals == 0


@pytest.mark.parametrize("retry", [False, True], ids=["thesis", "retry_loops"])
def test_a_greedy_episode_back_where_it_was_breaks_the_loop_at_the_run_that_fell_short(retry):
    algo, world = make_rcvl(retry_loops=retry)
    start, ahead, detour, goal = (world.pose_id(x, y, 0) for x, y in ((3, 0), (4, 0), (4, 1), (9, 0)))
    legs = {  # (from, target) -> where the run ends; towards the goal the low level walks back and forth
        (start, goal): ahead,
        (ahead, goal): start,
        (ahead, detour): detour,
        (detour, goal): goal,
    }
    algo.low_level.walk = lambda s, t, *_, **__: LowRun([s, legs[s, t]], [FORWARD], legs[s, t] in (t, detour))
    runner = algo.runner
    runner.one_run_away = lambda state, target, ctx: (state, runner._cell(target)) not in ctx.avoid
    algo.proposer.propose = lambda state, target, ctx: (detour, int(algo.learners.high.grid_ids([detour])[0]))
    rec = runner.run(start, goal, eps=0.0, train=False, test_rng=np.random.default_rng(0))
    if retry:  # back at the start: (ahead -> goal) marked; back ahead: (start -> goal) marked; then the detour
        assert rec.success and rec.proposals == 1
        assert rec.solution == [start, ahead, start, ahead, detour, goal]
    else:  # round and round until the step limit
        assert not rec.success and rec.failure == "timeout" and rec.proposals == 0
        assert rec.solution[:5] == [start, ahead, start, ahead, start] and rec.steps == world.max_steps


def test_preliminary_acquisition_round_and_flat_shapes():
    for flat in (False, True):
        algo, world = make_rcvl(
            "Empty-15x15",
            preliminary=PreliminaryConfig(samples=1, repetitions=4, flat=flat, low_learning=False),
            epsilon=EpsilonConfig(eps_max=0.0, eps_min=0.0),
        )
        script_low(algo, OptimalLow(world).act)
        seen = []
        algo.proposer.vicinity.add_solution = lambda sol, r, sym, seen=seen: seen.append(list(sol))
        start, goal = world.sample_start_goal(np.random.default_rng(np.random.SeedSequence(0).spawn(4)[0]))
        steps = algo.prepare()
        (solution,) = seen
        assert solution[0] == start and len(solution) == 5 and steps > 0
        d = Oracle(world).steps(solution, np.full(5, goal))
        if flat:  # every run heads to the same goal: the distance only shrinks
            assert np.all(np.diff(d) <= 0)
        else:  # round: back towards the previous start every other run
            assert d[2] >= d[1]


def test_rcvl_config_validation():
    with pytest.raises(ValueError, match="radius"):
        RCVLConfig(radius=0).validate()
    with pytest.raises(ValueError, match="goal_mode"):
        RCVLConfig(goal_mode="position").validate()


def test_mc_step_costs_count_primitive_steps():
    t = mc_tuples([11, 22, 33], "thesis", costs=[0, 5, 12])
    got = sorted(zip(t["state"].tolist(), t["action"].tolist(), t["reward"].tolist(), t["goal"].tolist()))
    assert got == sorted([(11, 22, -5.0, 22), (11, 22, -12.0, 33), (22, 33, -7.0, 33)])


def test_a_step_cost_adds_each_tuples_steps_to_its_runs_and_to_the_penalty():
    algo, world = make_rcvl(high_step_cost=0.25)
    stored = []
    algo.learners.high.store = lambda s, a, r, n, g, d: stored.append((np.asarray(s), np.asarray(r)))
    record = EpisodeRecord(
        success=True, failure="", steps=12, proposals=3, low_runs=2, low_successes=2, solution=[11, 22, 33],
        chains=[HighChain(states=[11, 22, 33], costs=[0, 5, 12])], low_states=[], low_actions=[], low_next=[],
        low_goals=[], penalties=[(11, 40, 33)],
    )  # fmt: skip
    algo.learners.store(record)
    (states, rewards), (_, penalty) = stored
    # 11 -> 22: one run of 5 steps; 22 -> 33: one run of 7; 11 -> 33: two runs, 12 steps
    assert sorted(zip(states.tolist(), rewards.tolist())) == [(11, -5.0), (11, -2.25), (22, -2.75)]
    assert penalty.tolist() == [-(algo.cfg.high_horizon + 0.25 * world.max_steps)]
    with pytest.raises(ValueError, match="high_step_cost"):
        RCVLConfig(high_reward="steps", high_step_cost=0.25).validate()


def test_a_tuple_cap_keeps_that_many_of_an_episodes_tuples_drawn_from_all_its_chains():
    def stored_by(**overrides):
        algo, _ = make_rcvl(**overrides)
        stored = []
        algo.learners.high.store = lambda *columns: stored.append([np.asarray(c) for c in columns])
        chains = [
            HighChain(states=list(range(10, 18)), costs=list(range(8))),
            HighChain(states=[40, 41, 42], costs=[0, 1, 2]),
        ]
        record = EpisodeRecord(
            success=True, failure="", steps=9, proposals=9, low_runs=9, low_successes=9, solution=list(range(10, 18)),
            chains=chains, low_states=[], low_actions=[], low_next=[], low_goals=[], penalties=[],
        )  # fmt: skip
        algo.learners.store(record)
        (tuples,) = stored
        return {tuple(x) for x in zip(*(v.tolist() for v in tuples))}, len(tuples[0])

    everything, n_all = stored_by()
    assert n_all == len(mc_tuples(list(range(10, 18)), "thesis")["state"]) + 3 == 66  # both chains, one store
    kept, n_kept = stored_by(high_max_tuples=20)
    assert n_kept == 20 and len(kept) == 20 and kept <= everything  # distinct tuples, each one of the episode's
    assert stored_by(high_max_tuples=66) == (everything, 66)  # a cap the episode does not reach keeps all
    with pytest.raises(ValueError, match="high_max_tuples"):
        RCVLConfig(high_max_tuples=-1).validate()


def test_value_estimation_targets_replace_returns_where_the_critic_rates_the_detour_higher():
    algo, world = make_rcvl(value_estimation=True)
    tuples = mc_tuples([1, 2, 3], "thesis")  # (1,2,2), (2,3,3), (1,2,3): returns -1, -1, -2
    algo.learners.high.q_values = lambda s, a, g, which: np.array([-0.5, -3.0, -0.2])
    algo.learners.high.state_value = lambda s, g: np.array([-1.0, -1.0, 0.0])
    # tuple 0: V < Q -> Q; tuples 1 and 2: V > Q -> the return
    assert value_estimated_targets(algo.learners.high, tuples, "min").tolist() == pytest.approx([-0.5, -1.0, -2.0])
    assert algo.learners.high_targets(algo.learners.high, tuples).tolist() == pytest.approx([-0.5, -1.0, -2.0])
    plain, _ = make_rcvl()
    assert plain.learners.high_targets is None  # the Monte-Carlo returns themselves


@pytest.mark.parametrize("match,steps", [("pose", 20), ("cell", 12)])
def test_subgoals_reached_by_pose_or_by_cell(match, steps):
    algo, world = make_rcvl(subgoal_match=match, shortcut="never")
    script_low(algo, OptimalLow(world).act)
    start, goal = world.pose_id(0, 0, 0), world.pose_id(12, 0, 0)
    sg1, sg2 = world.pose_id(8, 0, 2), world.pose_id(4, 0, 2)  # waypoints facing the wrong way
    script = iter([sg1, sg2])
    algo.proposer.propose = lambda s, t, ctx: (lambda x: (x, int(algo.learners.high.grid_ids([x])[0])))(next(script))
    # by pose a run stops after its 4th forward move, before the turns: another run turns round
    for a, b in (
        (start, sg2),
        (sg2, sg1),
        (sg1, goal),
        (world.pose_id(4, 0, 0), sg2),
        (world.pose_id(8, 0, 0), sg1),
        (world.pose_id(4, 0, 0), sg1),
        (world.pose_id(8, 0, 0), goal),
    ):
        algo.learners.reachable.add_run([a, b])
    algo.learners.reachable.bits[start, goal >> 3] = 0
    algo.learners.reachable.bits[start, sg1 >> 3] = 0
    rec = algo.runner.run(start, goal, eps=0.0, train=False)
    assert rec.success and rec.steps == steps  # by cell: no turning round at the waypoints


@pytest.mark.parametrize("factor", [1, 3])
def test_the_proposal_budget_of_a_greedy_episode(factor):
    """H_h bounds a training episode; a greedy one ``test_budget_factor`` times H_h."""
    algo, world = make_rcvl(high_horizon=4, test_budget_factor=factor)
    algo.proposer.propose = lambda state, target, ctx: (-1, 0)  # never a subgoal: proposals run out
    start, goal = world.pose_id(0, 0, 0), world.pose_id(12, 0, 0)
    train = algo.runner.run(start, goal, eps=0.0, train=True)
    test = algo.runner.run(start, goal, eps=0.0, train=False, test_rng=np.random.default_rng(0))
    assert train.failure == test.failure == "proposals"
    assert train.proposals == 4 + 1
    assert test.proposals == 4 * factor + 1
