"""Where a trained hierarchy's extra steps come from: the high level's waypoints or the low level's runs.

    python benchmarks/path_excess.py RUN_DIR [RUN_DIR ...] [--episodes 1000] [--draws-offset K] [--decisions]
        [--decide KEY=VALUE ...] [--low-estimates] [--parts-from OTHER_RUN]

For each run's newest checkpoint, the greedy test on the run's own test draws (or those of test
seed ``seed + K``), episode by episode. For every successful episode: the optimum (the shortest
path from start to goal), the plan (the shortest path through the same waypoints: start, then the
end of every low run, Σ d(w_i, w_i+1)) and the steps taken. steps / optimal = (plan / optimal) ×
(steps / plan): the first factor is the high level's choice of waypoints, the second the low
level's detours between them. Prints the means of the three ratios (the first is the test's
steps / optimal), the share of episodes each factor makes longer, the steps they add, and the low
runs taken against the fewest that could cover the optimum (ceil(optimal / H_l)): a high level that
counts its cost in runs (``agent.high_reward: runs``) is indifferent to the steps within those.
The shortest paths are the oracle's BFS, which no decision uses. Nothing on disk changes.

With ``--decisions`` (RCVL), every vicinity decision of the same episodes is split instead. From
state s towards target t the proposer scores the candidates C (the target's vicinity, less the
excluded cells) and picks c*. Through a candidate c the way is d(s, c) + d(c, t) steps. Coverage
is min_C d(s, c) + d(c, t) - d(s, t), what the best candidate on offer adds: the vicinity's fault.
Ranking is d(s, c*) + d(c*, t) - min_C (...), what the pick adds beyond that best: the values'
fault. Prints both means (steps per decision), how often each is positive, the candidates per
decision, how often the pick is the best on offer, and, where it is not, how often a best one lay
within the step tiebreak's margin of the highest Q (the low level's step estimates chose against
it) rather than outside (the high level's values rated it a run worse).

``--low-estimates`` instead compares the low level's step estimates (``expected_steps``, which the
step tiebreak adds up) with the true distance on 3,000 random pose pairs, by distance; prints the
greedy value of the pairs 32 or more steps apart (an undiscounted low level does not bound it); and,
for goals 1 to 8 steps away (up to 3,000 pairs each, from 300 random poses), the share whose greedy
action lies on a shortest path.

``--parts-from OTHER_RUN`` also tests each run with one part of OTHER_RUN's checkpoint in place of its
own, part by part: the low level's DDQN, the high level's SAC, the proposer's memory (RCVL's vicinities).
Of two checkpoints of one run, it tells which part makes the later one's paths longer or shorter.

``--decide candidate_q=mean`` (any agent key) makes the trained agents decide by another rule; for
a key that also shapes training, such as ``candidate_q``, that probes the values learned, and is
not a run trained with it.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from subgoal.experiments.config import apply, parse_set
from subgoal.experiments.runs.checkpoint import latest_checkpoint
from subgoal.experiments.runs.evaluation import TEST_STREAM
from subgoal.experiments.runs.trainer import Trainer

PARTS = ("low", "high", "memory")


def agent_part(algo, part: str):
    """One part of a trained hierarchy: the low DDQN, the high SAC or the proposer (its memory)."""
    return {"low": algo.learners.low, "high": algo.learners.high, "memory": algo.proposer}[part]


def load(run: Path, decide: dict, swap: tuple[str, object] | None = None) -> Trainer:
    """A run's checkpoint deciding by ``decide``; with ``swap = (part, donor)``, that part taken from the
    donor agent (another checkpoint's, loaded once by the caller)."""
    trainer = Trainer.load(run, quiet=True)
    apply(trainer.algo.cfg, decide, "agent.")  # the proposer reads the same config object
    if swap:
        part, donor = swap
        agent_part(trainer.algo, part).load_state_dict(agent_part(donor, part).state_dict())
    return trainer


def excess(
    run: Path, episodes: int, draws_offset: int, decide: dict, swap: tuple[str, object] | None = None
) -> dict[str, float]:
    trainer = load(run, decide, swap)
    world, oracle, algo = trainer.world, trainer.oracle, trainer.algo
    rng = np.random.default_rng([trainer.cfg.seed + draws_offset, TEST_STREAM])
    starts, goals = world.sample_start_goal(rng, episodes)
    optimal = oracle.steps(starts, goals)
    horizon = trainer.cfg.agent.low_horizon
    taken, planned, best, runs, wins = [], [], [], [], 0
    streams = rng.spawn(episodes)  # as Algorithm.test: each episode its own stream
    for s, g, opt, stream in zip(starts.tolist(), goals.tolist(), optimal.tolist(), streams):
        record = algo.runner.run(s, g, 0.0, train=False, test_rng=stream)
        if not record.success:
            continue
        wins += 1
        waypoints = np.asarray(record.solution, dtype=np.int64)
        legs = oracle.pose_distances(waypoints[:-1])[np.arange(len(waypoints) - 1), waypoints[1:]]
        taken.append(record.steps)
        planned.append(int(legs.sum()))
        best.append(opt)
        runs.append(len(waypoints) - 1)
    taken, planned, best, runs = (np.asarray(x, float) for x in (taken, planned, best, runs))
    return {
        "success": wins / episodes,
        "steps/optimal": float(np.mean(taken / best)),
        "plan/optimal": float(np.mean(planned / best)),
        "steps/plan": float(np.mean(taken / planned)),
        "longer plan": float(np.mean(planned > best)),
        "low detour": float(np.mean(taken > planned)),
        "plan adds": float(np.mean(planned - best)),
        "low adds": float(np.mean(taken - planned)),
        "low runs": float(np.mean(runs)),
        "fewest runs": float(np.mean(np.ceil(best / horizon))),
    }


def decisions(run: Path, episodes: int, draws_offset: int, decide: dict) -> dict[str, float]:
    trainer = load(run, decide)
    world, oracle, algo = trainer.world, trainer.oracle, trainer.algo
    proposer = algo.proposer
    seen: list[tuple[int, int, np.ndarray, int, np.ndarray]] = []
    scored: list[tuple[np.ndarray, np.ndarray]] = []
    score, propose = proposer.high.q_values, proposer.propose

    def recording_score(states, subgoals, goals, which="min"):
        q = score(states, subgoals, goals, which)
        scored.append((np.asarray(subgoals), q))
        return q

    def recording_propose(state, target, ctx):
        scored.clear()
        choice = yield from propose(state, target, ctx)
        if scored:  # the vicinity answered (the actor answers an empty one)
            seen.append((state, target, *scored[0][:1], choice[0], scored[0][1]))
        return choice

    proposer.high.q_values, proposer.propose = recording_score, recording_propose
    rng = np.random.default_rng([trainer.cfg.seed + draws_offset, TEST_STREAM])
    starts, goals = world.sample_start_goal(rng, episodes)
    for s, g, stream in zip(starts.tolist(), goals.tolist(), rng.spawn(episodes)):
        algo.runner.run(s, g, 0.0, train=False, test_rng=stream)
    margin = trainer.cfg.agent.step_tiebreak_margin
    coverage, ranking, sizes, picked_best, best_in_margin = [], [], [], 0, []
    for state, target, candidates, chosen, q in seen:
        from_state = oracle.pose_distances([state])[0]
        via = from_state[candidates] + oracle.pose_distances(candidates)[:, target]
        best = int(via.min())
        coverage.append(best - int(from_state[target]))
        ranking.append(int(via[candidates == chosen][0]) - best)
        sizes.append(len(candidates))
        picked_best += int(via[candidates == chosen][0]) == best
        if ranking[-1] > 0:  # was a best candidate among those the step tiebreak weighs (within the margin of max Q)?
            best_in_margin.append(bool((q[via == best] >= q.max() - margin).any()))
    coverage, ranking = np.asarray(coverage, float), np.asarray(ranking, float)
    return {
        "decisions": len(seen) / episodes,
        "candidates": float(np.mean(sizes)),
        "coverage adds": float(coverage.mean()),
        "ranking adds": float(ranking.mean()),
        "coverage > 0": float(np.mean(coverage > 0)),
        "ranking > 0": float(np.mean(ranking > 0)),
        "pick is best": picked_best / len(seen),
        "missed best within Q margin": float(np.mean(best_in_margin)) if best_in_margin else float("nan"),
    }


def low_estimates(run: Path, pairs: int = 3000, starts: int = 300, reach: int = 8) -> None:
    """The low level's step estimates against the true distance; the value of far goals, whose
    size an undiscounted low level does not bound; and, for goals within ``reach`` steps, how often
    its greedy action lies on a shortest path."""
    trainer = Trainer.load(run, quiet=True)
    world, oracle, low = trainer.world, trainer.oracle, trainer.algo.learners.low
    rng = np.random.default_rng(0)
    a, b = rng.integers(0, world.n_poses, pairs), rng.integers(0, world.n_goals, pairs)
    true = oracle.goal_distances(a)[np.arange(pairs), b]
    estimate = low.expected_steps(a, b)
    for lo, hi in [(1, 4), (4, 8), (8, 12), (12, 20), (20, 40), (40, 80), (80, 200)]:
        m = (true >= lo) & (true < hi)
        if m.sum() > 1:
            err = np.abs(estimate[m] - true[m]).mean()
            print(
                f"{run}: true {lo}-{hi - 1} steps, {m.sum()} pairs: estimate {estimate[m].mean():.1f} against "
                f"{true[m].mean():.1f}, mean absolute error {err:.1f}"
            )
    far = true >= 4 * reach
    if far.any():
        value = low.q_values(a[far], b[far]).max(axis=-1)
        print(
            f"{run}: {far.sum()} pairs {4 * reach}+ steps apart: "
            f"greedy value mean {value.mean():.1f}, min {value.min():.1f}"
        )
    origin = rng.choice(world.n_poses, min(starts, world.n_poses), replace=False)
    dist = oracle.goal_distances(origin)
    for d in range(1, reach + 1):
        row, goal = np.nonzero(dist == d)
        if len(row) == 0:
            continue
        pick = rng.choice(len(row), min(pairs, len(row)), replace=False)
        row, goal = row[pick], goal[pick]
        action = low.q_values(origin[row], goal).argmax(axis=-1)
        after, where = np.unique(world.next_pose[origin[row], action], return_inverse=True)
        on_path = oracle.goal_distances(after)[where, goal] == d - 1
        print(f"{run}: goal {d} steps away, {len(row)} pairs: greedy action on a shortest path {on_path.mean():.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--draws-offset", type=int, default=0, help="test on the draws of test seed seed + K")
    parser.add_argument("--decisions", action="store_true", help="split every vicinity decision instead (RCVL)")
    parser.add_argument("--decide", action="append", default=[], metavar="KEY=VALUE", help="an agent key to decide by")
    parser.add_argument("--low-estimates", action="store_true", help="the low level's step estimates by distance")
    parser.add_argument(
        "--parts-from", type=Path, metavar="RUN_DIR", help="also test each run with each part of this one"
    )
    args = parser.parse_args()
    decide = parse_set(args.decide)
    for run in [*args.runs, *([args.parts_from] if args.parts_from else [])]:
        if latest_checkpoint(run / "checkpoints") is None:  # Trainer.load would test an untrained agent
            raise SystemExit(f"path_excess: {run} has no checkpoint to test")
    if args.low_estimates:
        for run in args.runs:
            low_estimates(run)
        return
    tic = time.perf_counter()
    donor = Trainer.load(args.parts_from, quiet=True).algo if args.parts_from else None
    rows = []
    for run in args.runs:
        row = (decisions if args.decisions else excess)(run, args.episodes, args.draws_offset, decide)
        rows.append(row)
        print(f"{run}: " + ", ".join(f"{k} {v:.3f}" for k, v in row.items()), flush=True)
        for part in PARTS if donor else ():
            swapped = excess(run, args.episodes, args.draws_offset, decide, (part, donor))
            print(
                f"{run} with the {part} of {args.parts_from}: " + ", ".join(f"{k} {v:.3f}" for k, v in swapped.items())
            )
    if len(rows) > 1:
        print(f"mean of {len(rows)} runs: " + ", ".join(f"{k} {np.mean([r[k] for r in rows]):.3f}" for k in rows[0]))
    draws = f"test seed = seed + {args.draws_offset}" if args.draws_offset else "the runs' own test draws"
    if decide:
        draws += f", deciding by {decide}"
    print(f"{args.episodes} episodes a run, {draws}; {time.perf_counter() - tic:.0f} s")


if __name__ == "__main__":
    main()
