"""Cost and memory as the world grows: a short RCVL run (today's sized defaults) per world, each in
a process of its own, with its training time per episode and its peak resident memory.

    python benchmarks/world_scale.py [--worlds FourRooms-15x15 FourRooms-31x31 FourRooms-51x51
        FourRooms-101x101] [--episodes 200] [--algo rcvl]

Each run: ``subgoal train --episodes N`` with one evaluation of 10 episodes at the end and a
50-episode final test, into a temporary directory. Printed per world: poses, the sized H_h and
step limit, training seconds per episode (the run's own wall_seconds / episodes; early episodes,
before anything is learned, are the longest) and peak RSS (the child's own getrusage). The last line
is the largest world's peak RSS in MB.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from subgoal.experiments.machine import machine
from subgoal.worlds import World, resolve_layout

# The run in this child process, then its own peak resident memory (kB) on stderr's last line.
MEASURED = (
    "import resource, sys; from subgoal.cli import main; code = main(sys.argv[1:]); "
    "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr); sys.exit(code)"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--worlds", nargs="+", default=["FourRooms-15x15", "FourRooms-31x31", "FourRooms-51x51", "FourRooms-101x101"]
    )
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--algo", default="rcvl")
    args = parser.parse_args()
    print(f"{args.algo}, {args.episodes} episodes a world, seed 0; {machine()}")
    print(f"{'world':<20} {'poses':>7} {'H_h':>5} {'steps':>6} {'s/episode':>10} {'peak RSS MB':>12}")
    peak_mb = 0.0
    for name in args.worlds:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            sets = [f"protocol.eval_every={args.episodes}", "protocol.eval_episodes=10", "protocol.test_episodes=50"]
            sets += [f"protocol.checkpoint_every={args.episodes}"]
            argv = ["train", "--algo", args.algo, "--env", name, "--episodes", str(args.episodes)]
            argv += ["--out", str(out), "--quiet", *[x for s in sets for x in ("--set", s)]]
            done = subprocess.run([sys.executable, "-c", MEASURED, *argv], check=True, capture_output=True, text=True)
            rss = int(done.stderr.strip().splitlines()[-1]) / 1024  # kB -> MB
            peak_mb = max(peak_mb, rss)
            cfg = yaml.safe_load((out / "config.yaml").read_text())
            test = json.loads((out / "test.json").read_text())
        per = test["wall_seconds"] / args.episodes
        world = World(resolve_layout(name))
        steps = cfg["protocol"]["max_episode_steps"] or world.max_steps
        hh = cfg["agent"].get("high_horizon", "-")
        print(f"{name:<20} {world.n_poses:>7} {hh:>5} {steps:>6} {per:>10.3f} {rss:>12.0f}")
    print(f"peak RSS of the largest world: {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
