"""Every benchmark that publishes a figure still runs to its last line, at a tiny size.

The figures in docs/results come from these scripts; one that no longer runs against today's API
cannot regenerate them. Nothing is timed or compared here: the sizes are too small to measure
anything, only that each script gets through all of its parts.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"

TINY = {
    "hierarchy_speed.py": ["--env", "Empty-5x5", "--episodes", "3", "--warmup", "2"],
    "update_process_speed.py": ["--env", "Empty-5x5", "--warmup", "2", "--block", "2", "--blocks", "2"],
    "acquisition_cost.py": ["--samples", "50", "--env", "Empty-5x5"],
    "kernel_heads.py": ["--seconds", "0.05", "--episodes", "2"],
    "ensemble_speed.py": ["--env", "Empty-5x5", "--seconds", "0.05", "--seeds", "1", "2"],
    "sorb_speed.py": ["--env", "Empty-5x5", "--episodes", "5", "--tests", "2", "--seconds", "0.05"],
    "point_maze_speed.py": ["--env", "PointMaze_UMaze-v3", "--seconds", "0.05"],
    "episodes_to_bar.py": ["--env", "Empty-5x5", "--seeds", "10", "--episodes", "50"],
    "claim_noise.py": [],
    "sb3_point_maze.py": ["--table", "."],  # the archive's table: no training, no SB3 needed
    "study_workers.py": [
        "--algo",
        "ddqn-her",
        "--env",
        "Empty-5x5",
        "--seeds",
        "2",
        "--episodes",
        "50",
        "--pairs",
        "1",
    ],
    "checkpoint_cost.py": ["--env", "Empty-5x5", "--episodes", "100", "--pairs", "1"],
    "greedy_test_speed.py": ["--train", "20", "--episodes", "5", "--repeats", "1"],
}


@pytest.mark.parametrize("script", list(TINY))
def test_a_benchmark_runs_through_at_a_tiny_size(script):
    if script == "point_maze_speed.py":
        pytest.importorskip("gymnasium_robotics")
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), *TINY[script]],
        cwd=BENCHMARKS,  # the benchmarks import their shared timing helpers from beside them
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip(), f"{script} printed nothing"
