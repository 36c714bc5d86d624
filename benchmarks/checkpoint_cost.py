"""What checkpoints cost a run: one checkpoint of a late run (its replays full), and a whole run
trained with a checkpoint at every due point against the default's one a minute at most.

    python benchmarks/checkpoint_cost.py [--algo rcvl] [--env FourRooms-15x15] [--episodes 2000]
        [--pairs 2] [--full RUN_DIR]

``--pairs`` pairs of the same training run (``--episodes``, seed 0), alternately with
``protocol.checkpoint_seconds=0`` (a checkpoint every ``checkpoint_every``, 50 episodes) and with
the default: each run's wall-clock, its checkpoints, the seconds they took (timed in the run) and
their share of it, and whether the two runs' metrics agree (they
must: when a checkpoint is written changes nothing); then the median seconds of five saves of one
checkpoint's state, and its size: the last run's final one, or with ``--full`` the newest of a
finished 25k-episode run, whose replays are as large as they get. The last line is the median
ratio of the two ways' wall-clock. Machine-dependent: compare ratios measured in one run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from subgoal.experiments.config import parse_set
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.checkpoint import latest_checkpoint, load_checkpoint, save_checkpoint
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config


def save_seconds(run_dir: Path) -> tuple[float, float]:
    """Median seconds of five saves of ``run_dir``'s newest checkpoint, and its megabytes."""
    path = latest_checkpoint(run_dir / "checkpoints")
    identity = json.loads((path / "state.json").read_text())["identity"]
    episode, state = load_checkpoint(path, identity)
    size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(5):
            tic = time.perf_counter()
            save_checkpoint(Path(tmp), episode + k, identity, state)
            times.append(time.perf_counter() - tic)
    return statistics.median(times), size


def timed_run(args, out: Path, seconds: float | None) -> tuple[float, list[float], str]:
    """Wall-clock, the seconds of each checkpoint written and the metrics (without their
    wall-clock column) of a run."""
    sets = [] if seconds is None else [f"protocol.checkpoint_seconds={seconds}"]
    cfg = resolve_config(args.algo, env=args.env, episodes=args.episodes, seed=0, overrides=parse_set(sets))
    spent = []
    real = Trainer._checkpoint

    def timed(trainer):
        tic = time.perf_counter()
        real(trainer)
        spent.append(time.perf_counter() - tic)

    Trainer._checkpoint = timed
    try:
        tic = time.perf_counter()
        Trainer.create(cfg, out, quiet=True).train()
        wall = time.perf_counter() - tic
    finally:
        Trainer._checkpoint = real
    rows = (out / "metrics.csv").read_text().splitlines()
    header = rows[0].split(",")
    keep = [i for i, name in enumerate(header) if "wall" not in name]
    metrics = "\n".join(",".join(row.split(",")[i] for i in keep) for row in rows)
    return wall, spent, metrics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="rcvl")
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--pairs", type=int, default=2)
    parser.add_argument("--full", type=Path, help="a finished long run, for the cost of one late checkpoint")
    args = parser.parse_args()
    print(machine())
    print(f"{args.algo} on {args.env}, {args.episodes} episodes, seed 0, {args.pairs} pairs")
    print("| checkpoints | run | wall s | checkpoints written | their seconds | share of the run |")
    print("|---|---|---|---|---|---|")
    walls: dict[str, list[float]] = {"every 50 episodes": [], "default": []}
    shares: dict[str, list[float]] = {"every 50 episodes": [], "default": []}
    agree = True
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.pairs):
            metrics = {}
            for name, seconds in (("every 50 episodes", 0), ("default", None)):
                out = Path(tmp) / f"{k}-{name}"
                wall, spent, metrics[name] = timed_run(args, out, seconds)
                walls[name].append(wall)
                shares[name].append(sum(spent) / wall)
                print(f"| {name} | {k} | {wall:.1f} | {len(spent)} | {sum(spent):.2f} | {sum(spent) / wall:.1%} |")
            agree &= metrics["every 50 episodes"] == metrics["default"]
        late = args.full or out  # else the last run, the default's
        seconds, size = save_seconds(late)
        print(f"one checkpoint of {late}: {size:.1f} MB, {seconds:.3f} s (median of 5 saves)")
    ratios = [a / b for a, b in zip(walls["every 50 episodes"], walls["default"])]
    print(f"metrics identical: {agree}")
    for name, values in shares.items():
        print(f"checkpoints' share of the run, {name}: {statistics.median(values):.1%} (median)")
    print(f"wall-clock, every 50 episodes / default: {statistics.median(ratios):.3f}x")


if __name__ == "__main__":
    main()
