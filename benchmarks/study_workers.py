"""A small study's wall-clock with one trial a core (``subgoal study``'s default) against one
process for every trial, the cores shared by time-slicing.

    python benchmarks/study_workers.py [--algo rcvl] [--env FourRooms-15x15] [--seeds 3]
        [--episodes 3000] [--pairs 2]

A study of ``--seeds`` trials of one algorithm and world, run ``--pairs`` times each way in turn
(``--workers`` the machine's cores, then ``--workers`` the number of trials), each time into a fresh
folder, after one untimed 50-episode study. With 3 trials on 2 cores the default runs two, then
the third alone beside an idle core; three processes keep both cores busy to the end. Prints each
run's wall-clock and the CPU seconds of its processes, whether the two ways' tests agree (they
must: a trial's results do not depend on what runs beside it), and last the median ratio of the
wall-clocks. Run it with the cores free.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from subgoal.experiments.files import read_json
from subgoal.experiments.machine import machine
from subgoal.experiments.setup import usable_cores


def run_study(spec: Path, out: Path, workers: int) -> tuple[float, float, dict]:
    """Wall-clock, CPU seconds of the study's processes, and each trial's test."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    tic = time.perf_counter()
    command = [sys.executable, "-m", "subgoal.cli", "study", str(spec), "--workers", str(workers), "--out", str(out)]
    subprocess.run(command, check=True, capture_output=True)
    wall = time.perf_counter() - tic
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    tests = {}
    for test in sorted(out.glob("trials/*/test.json")):
        figures = read_json(test)
        tests[test.parent.name] = {k: v for k, v in figures.items() if "wall" not in k and "rss" not in k}
    return wall, cpu, tests


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="rcvl")
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=3000)
    parser.add_argument("--pairs", type=int, default=2)
    args = parser.parse_args()
    cores = usable_cores()
    ways = {f"one a core ({cores})": cores, f"one a trial ({args.seeds})": args.seeds}
    print(machine())
    print(f"a study of {args.algo} on {args.env}, {args.seeds} seeds, {args.episodes} episodes a trial")
    print("| workers | run | wall s | CPU s |")
    print("|---|---|---|---|")
    walls: dict[str, list[float]] = {name: [] for name in ways}
    agree = True
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "study.yaml"
        spec.write_text(
            f"name: workers\nalgos: [{args.algo}]\nenvs: [{args.env}]\nseeds: {args.seeds}\nepisodes: {args.episodes}\n"
        )
        warm = Path(tmp) / "warm-up.yaml"  # the first study of a process tree pays for its caches
        warm.write_text(spec.read_text().replace(f"episodes: {args.episodes}", "episodes: 50"))
        run_study(warm, Path(tmp) / "warm-up", cores)
        for k in range(args.pairs):
            tests = []
            for way, (name, workers) in enumerate(ways.items()):
                wall, cpu, test = run_study(spec, Path(tmp) / f"{k}-{way}", workers)
                walls[name].append(wall)
                tests.append(test)
                print(f"| {name} | {k} | {wall:.1f} | {cpu:.1f} |")
            agree &= tests[0] == tests[1]
    print(f"tests identical: {agree}")
    first, second = walls.values()
    ratio = statistics.median(b / a for a, b in zip(first, second))
    print(f"wall-clock, one process a trial / one a core: {ratio:.3f}x")


if __name__ == "__main__":
    main()
