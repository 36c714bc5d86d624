"""Wall-clock to solve: RCVL (today's defaults) on FourRooms-15x15 to >= 0.97 test success, and
DDQN+HER on Empty-15x15 to >= 0.99 with steps/optimal <= 1.01, several seeds.

    python benchmarks/time_to_solve.py [--seeds 0,1,2] [--check-every 250] [--tasks rcvl,ddqn-her] [--set K=V]

Each seed is a real training run (``subgoal train``'s Trainer, its protocol evaluations every 50
episodes included) with a 1000-episode greedy test on the test stream every ``--check-every``
episodes; the run stops at the first test that meets the task's bar. The runs are configured as
``subgoal train`` configures one (on two cores RCVL's low level steps in a second process;
``--set protocol.update_process=false`` keeps it in one). Printed per seed: the
episodes and the training wall-clock at that test (the time of the benchmark's own tests is
taken out), then the median per task. Run it with both cores free. The last line is
``time_to_0.97 <median seconds> s``, RCVL's median.

Beside each seed's time, the floor of that run and ``time / floor``. The floor is the run's gradient
steps (counted on its learners, their FLOPs from the networks' shapes) at the float32 rate of a
2048² product measured in this process, plus the rest of its training episodes' work (acting,
proposals, relabelling, memory) at the rate measured alone: 200 training episodes of the solved
agent with its gradient steps switched off, seconds per environment step, times the run's
environment steps. With the low level's steps in a second process the floor is the larger of the
two processes' shares (low steps; high steps and the rest), else their sum. The protocol's
evaluations (about 1 ms per training episode) are in the time, not in the floor.

Then where each seed's time went, measured in the run's main process: its training episodes
(of them, the calls that run the gradient steps: the high level's steps, and the low level's
or, with a second process, the wait for them), the protocol's evaluations, checkpoints and the rest
(logs); beside it the floor's parts: the low level's gradient steps, the high level's, the
episodes' other work.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from hierarchy_speed import run_flops, timed  # this folder: the scripts run as files
from train_speed import matmul_gflops

from subgoal.experiments.config import parse_set
from subgoal.experiments.files import read_json
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config
from subgoal.learners.ddqn import no_update


@dataclass(frozen=True)
class Task:
    algo: str
    env: str
    success: float
    steps_over_optimal: float | None = None
    max_episodes: int = 25_000

    def solved(self, test: dict) -> bool:
        if test["success_rate"] < self.success:
            return False
        return self.steps_over_optimal is None or test["steps_over_optimal"] <= self.steps_over_optimal

    def bar(self) -> str:
        extra = f", steps/optimal <= {self.steps_over_optimal}" if self.steps_over_optimal else ""
        return f"test success >= {self.success}{extra}"


TASKS = {
    "rcvl": Task("rcvl", "FourRooms-15x15", 0.97),
    "ddqn-her": Task("ddqn-her", "Empty-15x15", 0.99, 1.01),
}


def acting_seconds_per_step(algo, episode: int, episodes: int = 200) -> float:
    """Seconds per environment step of training episodes without their gradient steps, on this
    agent alone in the process: what the rest of a training episode costs."""
    learners = algo.learners if algo.hierarchical else algo.q
    update = learners.update
    learners.update = (lambda: (math.nan, math.nan)) if algo.hierarchical else no_update
    try:
        steps, tic = 0, time.perf_counter()
        for i in range(episodes):
            steps += algo.train_episode(episode + i).steps
        return (time.perf_counter() - tic) / steps
    finally:
        learners.update = update


def floor_parts(algo, env_steps: int, episode: int, rate: float) -> dict[str, float]:
    """The floor's parts in seconds: the low level's gradient steps, the high level's, the rest
    of the training episodes' work (see the module's docstring)."""
    low, high = run_flops(algo)
    return {"low": low / rate, "high": high / rate, "rest": env_steps * acting_seconds_per_step(algo, episode)}


def run_floor(parts: dict[str, float], two_processes: bool) -> float:
    """The run's floor in seconds: with the low level's steps in a second process the larger of
    the two processes' shares, else their sum."""
    if two_processes:
        return max(parts["low"], parts["high"] + parts["rest"])
    return sum(parts.values())


def time_spent(trainer: Trainer) -> dict[str, float]:
    """Wraps the trainer's parts in timers; the returned table fills as it trains (seconds; for the
    evaluation and the checkpoint, also the last one's under ``"last ..."``)."""
    spent: dict[str, float] = defaultdict(float)
    algo = trainer.algo
    algo.train_episode = timed(spent, "episodes", algo.train_episode)
    learners = algo.learners if algo.hierarchical else algo.q
    learners.update = timed(spent, "updates", learners.update)
    if algo.hierarchical:
        learners.high.update = timed(spent, "high steps", learners.high.update)

    def keeping_the_last(name: str, fn):
        def wrapper(*args):
            tic = time.perf_counter()
            out = fn(*args)
            spent[f"last {name}"] = time.perf_counter() - tic
            spent[name] += spent[f"last {name}"]
            return out

        return wrapper

    trainer._evaluate_and_log = keeping_the_last("evaluations", trainer._evaluate_and_log)
    trainer._checkpoint = keeping_the_last("checkpoints", trainer._checkpoint)
    return spent


def time_to_solve(task: Task, seed: int, check_every: int, root: Path, overrides: dict, rate: float) -> dict | None:
    """The first periodic test that solves the task: episodes, training seconds, the run's floor, its metrics."""
    checks = tuple(range(check_every, task.max_episodes, check_every))
    cfg = resolve_config(
        task.algo,
        env=task.env,
        seed=seed,
        overrides=overrides,
        alone=True,
        protocol={"episodes": task.max_episodes, "test_at": checks},
    )
    out = root / f"{task.algo}-s{seed}"
    trainer = Trainer.create(cfg, out, quiet=True)
    spent = time_spent(trainer)
    result = trainer.train(stop_when=task.solved)
    if not task.solved(result):
        return None
    earlier = [read_json(out / f"test-ep{e}.json") for e in checks if e < result["episodes_trained"]]
    train_seconds = result["wall_seconds"] - sum(t["test_wall_seconds"] for t in earlier)
    spent = dict(spent)  # the floor's measurement below runs training episodes too
    for part in ("evaluations", "checkpoints"):  # the run's time ends before its last evaluation
        spent[part] -= spent.pop(f"last {part}", 0.0)
    parts = floor_parts(trainer.algo, result["env_steps"], trainer.episode, rate)
    floor = run_floor(parts, cfg.protocol.update_process)
    spent["other"] = train_seconds - spent["episodes"] - spent["evaluations"] - spent["checkpoints"]
    return {
        "episodes": result["episodes_trained"],
        "seconds": train_seconds,
        "floor": floor,
        "parts": parts,
        "spent": spent,
        **result,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--check-every", type=int, default=250, help="episodes between the 1000-episode tests")
    parser.add_argument("--tasks", default="ddqn-her,rcvl", help=f"comma-separated, of {', '.join(TASKS)}")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a config override, all tasks")
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    rate = matmul_gflops() * 1e9
    print(f"machine: {machine()}; float32 rate of a 2048² product, 1 thread: {rate / 1e9:.1f} GFLOP/s")
    medians = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.tasks.split(","):
            task = TASKS[name]
            overrides = parse_set(args.set)
            print(f"{task.algo} on {task.env} ({' '.join(args.set) or 'defaults'}) to {task.bar()}:")
            seconds = []
            for seed in seeds:
                hit = time_to_solve(task, seed, args.check_every, Path(tmp), overrides, rate)
                if hit is None:
                    print(f"  seed {seed}: not solved in {task.max_episodes} episodes")
                    seconds.append(float("inf"))
                    continue
                seconds.append(hit["seconds"])
                print(
                    f"  seed {seed}: {hit['seconds']:7.1f} s, {hit['episodes']:6d} episodes, "
                    f"{hit['env_steps']} env steps (test success {hit['success_rate']:.3f}, "
                    f"steps/optimal {hit['steps_over_optimal']:.3f}); floor {hit['floor']:.1f} s, "
                    f"time / floor {hit['seconds'] / hit['floor']:.2f}"
                )
                spent, parts = hit["spent"], hit["parts"]
                print(
                    f"    time: episodes {spent['episodes']:.1f} s (in their update calls {spent['updates']:.1f} s, "
                    f"of it the high level's steps {spent.get('high steps', 0.0):.1f} s), "
                    f"evaluations {spent['evaluations']:.1f} s, checkpoints {spent['checkpoints']:.1f} s, "
                    f"other {spent['other']:.1f} s; floor: low steps {parts['low']:.1f} s, "
                    f"high steps {parts['high']:.1f} s, rest {parts['rest']:.1f} s"
                )
            medians[name] = statistics.median(seconds)
            print(f"  median {medians[name]:.1f} s over {len(seeds)} seeds")
    if "rcvl" in medians:
        print(f"time_to_0.97 {medians['rcvl']:.1f} s")


if __name__ == "__main__":
    main()
