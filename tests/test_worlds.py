"""The worlds: layouts, dynamics, reset distribution, Gymnasium conformance, oracle."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import subgoal  # noqa: F401  (registers the worlds)
from subgoal.worlds import WORLDS, BatchedWorld, GoalDictView, GridEnv, Layout, Oracle, World, resolve_layout
from subgoal.worlds.core import FORWARD, N_DIRS, TURN_LEFT, TURN_RIGHT

FOUR_ROOMS_DOORS_15 = {(7, 3), (7, 11), (3, 7), (11, 7)}


def world(name: str, goal_mode: str = "pose") -> World:
    return World(resolve_layout(name), goal_mode)


@pytest.mark.parametrize(
    "name,cells",
    [
        ("Empty-5x5", 25),
        ("Empty-10x10", 100),
        ("Empty-15x15", 225),
        ("Empty-20x20", 400),
        ("Empty-25x25", 625),
        ("FourRooms-5x5", 20),
        ("FourRooms-10x10", 68),
        ("FourRooms-15x15", 200),
        ("FourRooms-20x20", 328),
        ("FourRooms-25x25", 580),
        ("FourRooms-31x31", 904),
        ("FourRooms-51x51", 2504),
        ("NineRooms-17x17", 237),
        ("NineRooms-23x23", 453),
        ("FourRooms-101x101", 10004),
        ("Maze-11x11-s0", 71),  # a perfect maze: 36 rooms and the 35 passages of a tree
        ("Maze-21x21-s0", 241),
        ("Maze-21x21-s1", 241),
        ("Maze-21x21-s2", 241),
        ("BraidMaze-21x21-s0", 253),  # the same 121 rooms, dead ends opened
        ("BraidMaze-21x21-s1", 253),
        ("BraidMaze-21x21-s2", 254),
        ("Spiral-15x15", 127),  # one corridor: about half the cells
        ("Spiral-21x21", 241),
        ("Spiral-31x31", 511),
        ("RoomGrid-23x23-s0", 416),  # 16 rooms of 25 cells, 15 doors of a tree and the extra ones
        ("RoomGrid-23x23-s1", 416),
        ("RoomGrid-23x23-s2", 417),
    ],
)
def test_free_cells_of_every_world(name, cells):
    assert world(name).n_cells == cells


def test_every_registered_world_is_in_the_cell_table():
    assert len(WORLDS) == 28


def test_four_rooms_15_walls_and_doors():
    layout = resolve_layout("FourRooms-15x15")
    walls = {(x, y) for y, x in np.argwhere(layout.walls)}
    cross = {(7, y) for y in range(15)} | {(x, 7) for x in range(15)}
    assert walls == cross - FOUR_ROOMS_DOORS_15
    assert len(walls) == 25


@pytest.mark.parametrize(
    "name,size,wall,doors", [("FourRooms-10x10", 9, 4, (1, 7)), ("FourRooms-20x20", 19, 9, (4, 14))]
)
def test_four_rooms_nominal_sizes_are_the_originals(name, size, wall, doors):
    layout = resolve_layout(name)
    assert layout.width == layout.height == size
    free_on_wall = {y for y in range(size) if not layout.walls[y, wall]}
    assert free_on_wall == set(doors)


def test_empty_has_no_inner_wall():
    assert not resolve_layout("Empty-15x15").walls.any()


def test_dynamics_turns_forward_and_wall_bump():
    w = world("Empty-5x5")
    p = w.pose_id(0, 0, 0)  # facing right
    assert tuple(w.pose_xyd[w.next_pose[p, TURN_LEFT]]) == (0, 0, 3)
    assert tuple(w.pose_xyd[w.next_pose[p, TURN_RIGHT]]) == (0, 0, 1)
    assert tuple(w.pose_xyd[w.next_pose[p, FORWARD]]) == (1, 0, 0)
    up = w.pose_id(0, 0, 3)
    assert w.next_pose[up, FORWARD] == up  # the outer wall


def test_forward_into_inner_wall_stays_and_costs_a_step():
    env = GridEnv(resolve_layout("FourRooms-15x15"))
    env.reset(seed=0, options={"start": (6, 0, 0), "goal": (0, 14, 0)})
    obs, reward, terminated, truncated, _ = env.step(FORWARD)
    assert tuple(obs["state"]) == (6, 0, 0)
    assert reward == -1.0 and not terminated and not truncated
    assert env.steps == 1


def test_termination_on_goal_with_zero_reward():
    env = GridEnv(resolve_layout("Empty-5x5"))
    env.reset(seed=0, options={"start": (0, 0, 0), "goal": (1, 0, 0)})
    _, reward, terminated, truncated, info = env.step(FORWARD)
    assert (reward, terminated, truncated, info["is_success"]) == (0.0, True, False, True)


def test_pose_goal_needs_the_direction():
    env = GridEnv(resolve_layout("Empty-5x5"))
    env.reset(seed=0, options={"start": (0, 0, 0), "goal": (1, 0, 1)})
    _, reward, terminated, *_ = env.step(FORWARD)
    assert not terminated and reward == -1.0
    _, reward, terminated, *_ = env.step(TURN_RIGHT)
    assert terminated and reward == 0.0


def test_position_goal_ignores_direction():
    env = GridEnv(resolve_layout("Empty-5x5"), goal_mode="position")
    env.reset(seed=0, options={"start": (0, 0, 0), "goal": (1, 0)})
    assert env.step(FORWARD)[2]


def test_truncation_at_eight_times_size():
    env = GridEnv(resolve_layout("FourRooms-15x15"))
    assert env.world.max_steps == 120
    env.reset(seed=0, options={"start": (0, 0, 3), "goal": (14, 14, 0)})
    for t in range(120):
        _, _, terminated, truncated, _ = env.step(TURN_LEFT)
        assert not terminated
        assert truncated == (t == 119)


def test_reset_distribution_is_uniform():
    w = world("FourRooms-5x5")
    rng = np.random.default_rng(0)
    n = 400_000
    starts, goals = w.sample_start_goal(rng, n)
    start_cell, goal_cell = starts // N_DIRS, goals // N_DIRS
    assert not np.any(start_cell == goal_cell)
    # every (start cell, goal cell) pair of different cells, equally often
    counts = np.bincount(start_cell * w.n_cells + goal_cell, minlength=w.n_cells**2).reshape(w.n_cells, -1)
    off = ~np.eye(w.n_cells, dtype=bool)
    expected = n / (w.n_cells * (w.n_cells - 1))
    assert np.all(np.abs(counts[off] - expected) < 5 * np.sqrt(expected))
    assert np.all(counts[~off] == 0)
    for dirs in (starts % 4, goals % 4):  # all four directions, uniformly (the original drew goals from 0..2)
        assert np.all(np.abs(np.bincount(dirs, minlength=4) - n / 4) < 5 * np.sqrt(n / 4))


def test_env_reset_draws_from_the_same_distribution():
    env = GridEnv(resolve_layout("FourRooms-5x5"))
    seen = set()
    for seed in range(3000):
        obs, _ = env.reset(seed=seed)
        assert tuple(obs["state"][:2]) != tuple(obs["goal"][:2])
        seen.add((tuple(obs["state"]), tuple(obs["goal"])))
    assert len(seen) > 2000  # 20 cells * 4 * 19 * 4 = 6080 possible draws


def test_seed_determinism():
    def rollout(seed):
        env = gym.make("subgoal/FourRooms-15x15-v0")
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [tuple(obs["state"]) + tuple(obs["goal"])]
        for _ in range(50):
            obs, *_ = env.step(env.action_space.sample())
            out.append(tuple(obs["state"]))
        return out

    assert rollout(3) == rollout(3)
    assert rollout(3) != rollout(4)


@pytest.mark.parametrize("spec", list(WORLDS.values()), ids=lambda s: s.name)
def test_check_env_on_every_world(spec):
    check_env(gym.make(spec.gym_id).unwrapped, skip_render_check=False)
    if spec.original_id:
        env = gym.make(spec.original_id)
        assert env.unwrapped.world.goal_mode == "position"  # the original package's goals


def test_short_and_long_names_resolve_to_the_same_world():
    a = resolve_layout("FourRooms-15x15")
    b = resolve_layout("subgoal/FourRooms-15x15-v0")
    c = resolve_layout("Simple-MiniGrid-FourRooms-15x15-v0")
    assert np.array_equal(a.walls, b.walls) and np.array_equal(a.walls, c.walls)


def test_oracle_optimum_four_rooms_and_empty():
    fr = Oracle(world("FourRooms-15x15")).summary()
    assert round(fr.mean_steps_pose_goal, 3) == 14.846
    assert round(fr.mean_steps_position_goal, 3) == 13.847
    assert fr.longest == 34
    em = Oracle(world("Empty-15x15")).summary()
    assert f"{em.mean_steps_pose_goal:.3f}" == "12.438"
    assert f"{em.mean_steps_position_goal:.3f}" == "11.438"
    assert em.longest == 32


def test_oracle_steps_match_hand_counts():
    w = world("Empty-5x5")
    o = Oracle(w)
    s = w.pose_id(0, 0, 0)
    assert o.steps([s], [w.pose_id(2, 0, 0)])[0] == 2
    assert o.steps([s], [w.pose_id(2, 0, 2)])[0] == 4  # two forward, two turns
    wp = world("Empty-5x5", "position")
    assert Oracle(wp).steps([s], [wp.cell_index(0, 2)])[0] == 3  # turn right, two forward


def test_ascii_round_trip_and_custom_map(tmp_path):
    text = "#....\n..#..\n.....\n"
    layout = Layout.from_ascii(text, "mine")
    assert layout.to_ascii() == text
    path = tmp_path / "maze.txt"
    path.write_text(text)
    again = resolve_layout(str(path))
    assert np.array_equal(again.walls, layout.walls)
    assert World(again).n_cells == 13
    for spec in WORLDS.values():
        lay = spec.layout()
        assert Layout.from_ascii(lay.to_ascii()).to_ascii() == lay.to_ascii()


@pytest.mark.parametrize(
    "text,message",
    [
        ("...\n..\n", "ragged rows"),
        ("..x\n...\n", "unknown character 'x'"),
        ("###\n###\n", "no free cell"),
        ("..#..\n..#..\n", "cannot be reached"),
        ("", "empty"),
    ],
)
def test_malformed_maps_are_refused(text, message):
    with pytest.raises(ValueError, match=message):
        Layout.from_ascii(text)


def test_bad_positions_are_refused():
    env = GridEnv(resolve_layout("FourRooms-15x15"))
    with pytest.raises(ValueError, match="is a wall"):
        env.reset(options={"start": (7, 0, 0)})
    with pytest.raises(ValueError, match="outside"):
        env.reset(options={"goal": (15, 0, 0)})
    with pytest.raises(ValueError, match=r"needs \(x, y, dir\)"):
        env.reset(options={"start": (1, 1)})
    with pytest.raises(ValueError, match="direction"):
        env.set_pose((1, 1, 4))
    with pytest.raises(ValueError, match="unknown world"):
        resolve_layout("FourRoom-15x15")


def test_manual_positioning():
    env = GridEnv(resolve_layout("FourRooms-15x15"))
    env.reset(seed=1)
    steps = env.steps
    obs = env.set_pose((2, 3, 1))
    assert tuple(obs["state"]) == (2, 3, 1) and env.steps == steps
    obs, *_ = env.step(FORWARD)
    assert tuple(obs["state"]) == (2, 4, 1)


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped")
def test_goal_dict_view_and_vectorised_reward():
    env = GoalDictView(GridEnv(resolve_layout("Empty-5x5"), goal_mode="position"))
    obs, _ = env.reset(seed=0, options={"start": (0, 0, 0), "goal": (1, 0)})
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    assert tuple(obs["achieved_goal"]) == (0, 0)
    obs, reward, terminated, *_ = env.step(FORWARD)
    assert terminated and reward == env.compute_reward(obs["achieved_goal"], obs["desired_goal"], {})
    achieved = np.array([[1, 0], [2, 2], [1, 0]])
    desired = np.array([[1, 0], [1, 0], [0, 0]])
    assert env.compute_reward(achieved, desired, [{}] * 3).tolist() == [0.0, -1.0, -1.0]
    check_env(env, skip_render_check=True)


def test_stable_baselines3_her_relabels_through_the_view():
    """SB3's HerReplayBuffer relabels goals through the view's compute_reward: every sampled reward is
    0 exactly where the next achieved goal equals the (relabelled) desired goal, and relabelling
    creates successes that the episodes' own goals did not have."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import DQN, HerReplayBuffer

    env = GoalDictView(GridEnv(resolve_layout("Empty-5x5")))
    model = DQN(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=10_000,  # no learning: only the buffer is under test
        buffer_size=2000,
        seed=0,
        verbose=0,
    )
    model.learn(600)
    batch = model.replay_buffer.sample(512)
    achieved = batch.next_observations["achieved_goal"].numpy()
    desired = batch.observations["desired_goal"].numpy()
    rewards = batch.rewards.numpy().ravel()
    expected = np.where((achieved == desired).all(axis=1), 0.0, -1.0)
    assert np.array_equal(rewards, expected)
    successes = int((rewards == 0).sum())
    assert 50 < successes < 512  # 'future' goals are often reached, the episodes' own rarely by random moves
    assert np.array_equal(env.compute_reward(achieved, desired, None), expected)


def test_batched_world_agrees_with_the_single_world():
    rng = np.random.default_rng(0)
    for mode in ("pose", "position"):
        w = world("FourRooms-15x15", mode)
        batch = BatchedWorld(w, 64, seed=5)
        singles = []
        for i in range(64):
            env_i = GridEnv(resolve_layout("FourRooms-15x15"), goal_mode=mode)
            start = tuple(w.pose_xyd[batch.poses[i]])
            goal = tuple(w.goal_xy(batch.goals[i]))
            env_i.reset(options={"start": start, "goal": goal})
            singles.append(env_i)
        alive = np.ones(64, dtype=bool)  # an episode is compared until its first end
        for _ in range(130):
            actions = rng.integers(3, size=64).astype(np.int32)
            expect = [e.step(int(a)) for e, a in zip(singles, actions)]
            rewards, terminated, truncated = batch.step(actions)
            for i in np.flatnonzero(alive):
                _, r, te, tr, _ = expect[i]
                assert (rewards[i], terminated[i], truncated[i]) == (r, te, tr)
                if te or tr:
                    alive[i] = False
                else:
                    assert tuple(w.pose_xyd[batch.poses[i]]) == tuple(singles[i].world.pose_xyd[singles[i].pose])
        assert not alive.any()


def test_render_frame_shows_agent_goal_and_subgoals(tmp_path):
    from subgoal.worlds.render import save_gif, save_png

    env = GridEnv(resolve_layout("FourRooms-15x15"), render_mode="rgb_array", tile_size=16)
    env.reset(seed=0, options={"start": (0, 0, 0), "goal": (14, 14, 2)})
    env.subgoals = [(6, 6, 0), (3, 7, 1)]
    frame = env.render()
    assert frame.shape == (17 * 16, 17 * 16, 3) and frame.dtype == np.uint8
    cell = frame[16 * 15 + 2 : 16 * 16 - 1, 16 * 15 + 2 : 16 * 16 - 1]  # goal cell (14, 14)
    assert (cell == (60, 110, 230)).all(axis=-1).mean() > 0.5
    save_png(frame, tmp_path / "f.png")
    save_gif([frame, frame], tmp_path / "f.gif")
    assert (tmp_path / "f.png").stat().st_size > 0 and (tmp_path / "f.gif").stat().st_size > 0


def test_a_map_file_registers_with_gymnasium(tmp_path):
    from subgoal.worlds import register_world

    path = tmp_path / "mymap.txt"
    path.write_text("#####\n#...#\n#.#.#\n#...#\n#####\n")
    gym_id = register_world(str(path))
    assert gym_id == "subgoal/mymap.txt-v0" and register_world(str(path)) == gym_id  # idempotent
    env = gym.make(gym_id)
    obs, _ = env.reset(seed=0)
    assert int((~env.unwrapped.world.layout.walls).sum()) == 8 and set(obs) == {"state", "goal"}
    other = tmp_path / "elsewhere"
    other.mkdir()
    (other / "mymap.txt").write_text(path.read_text())
    with pytest.raises(ValueError, match="already registered"):
        register_world(str(other / "mymap.txt"))


@pytest.mark.parametrize("size", [15, 21, 31])
def test_a_spiral_is_one_corridor_from_its_corner_to_its_centre(size):
    layout = resolve_layout(f"Spiral-{size}x{size}")
    free = ~layout.walls
    padded = np.pad(free, 1)
    neighbours = padded[:-2, 1:-1].astype(int) + padded[2:, 1:-1] + padded[1:-1, :-2] + padded[1:-1, 2:]
    degree = neighbours[free]
    assert degree.max() == 2 and (degree == 1).sum() == 2  # a path: two ends, no branch, no loop
    assert free[0, 0] and neighbours[0, 0] == 1  # it begins in the corner


def test_room_grids_differ_by_seed_and_keep_every_room_reachable():
    layouts = [resolve_layout(f"RoomGrid-23x23-s{k}") for k in range(3)]
    assert len({layout.to_ascii() for layout in layouts}) == 3
    assert resolve_layout("RoomGrid-23x23-s1").to_ascii() == layouts[1].to_ascii()
    for layout in layouts:
        world = World(layout, "position")
        assert np.isfinite(Oracle(world).summary().mean_steps_pose_goal)  # no task without a path


def test_a_slippery_world_is_named_by_its_probability_and_keeps_its_layout():
    from subgoal.worlds import world_name, world_slip

    assert world_name("subgoal/FourRooms-15x15-slip25-v0") == "FourRooms-15x15-slip25"
    assert world_slip("FourRooms-15x15-slip25") == 0.25 and world_slip("FourRooms-15x15") == 0.0
    assert resolve_layout("BraidMaze-21x21-s1-slip10").to_ascii() == resolve_layout("BraidMaze-21x21-s1").to_ascii()
    for bad in ("FourRooms-15x15-slip0", "FourRooms-15x15-slip100", "Mars-slip25"):
        with pytest.raises(ValueError, match="unknown world"):
            world_name(bad)


def test_a_slip_replaces_the_action_at_its_rate_and_only_then():
    world = World(resolve_layout("Empty-15x15"), "pose", slip=0.3)
    world.slip_rng = np.random.default_rng(0)
    actions = np.full(30_000, FORWARD)
    moved = world.slipped_all(actions)
    # a slip draws among all three actions, so a third of the slips keep forward
    assert abs((moved != FORWARD).mean() - 0.3 * 2 / 3) < 0.01
    deterministic = World(resolve_layout("Empty-15x15"), "pose")
    assert deterministic.slipped_all(actions) is actions  # no stream needed, nothing drawn


def test_a_slippery_gym_env_is_reproducible_from_its_seed():
    trajectories = []
    from subgoal.worlds import register_world

    for _ in range(2):
        env = gym.make(register_world("Empty-15x15-slip25"))
        env.reset(seed=3)
        trajectories.append([tuple(env.step(FORWARD)[0]["state"]) for _ in range(30)])
    assert trajectories[0] == trajectories[1]
    plain = gym.make("subgoal/Empty-15x15-v0")
    plain.reset(seed=3)
    assert trajectories[0] != [tuple(plain.step(FORWARD)[0]["state"]) for _ in range(30)]
