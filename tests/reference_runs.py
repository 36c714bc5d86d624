"""Short runs of every algorithm whose metrics a refactor must not change.

``python tests/reference_runs.py`` records them into ``tests/data/reference/<machine>`` (run it on
the code *before* a change); ``test_reference_runs.py`` reruns them and compares every column but
the wall-clock, string for string. Floating-point results depend on the CPU's matrix kernels, so
each kind of machine has its own recording (its folder's ``MACHINE`` names it), compared only on a
machine of that kind. A change that rounds differently by design (a faster kernel) takes the runs
it changes out of the recordings it cannot remake on this machine; their test skips there until
a machine of that kind records them again.
"""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path

import torch
from helpers import outcome

HERE = Path(__file__).parent
RECORDINGS = HERE / "data" / "reference"
FAST = {"eval_every": 25, "eval_episodes": 20, "test_episodes": 50, "checkpoint_every": 100}

# The recordings were made when greedy episodes had H_h proposals by default (today twice that).
ONE_BUDGET = {"agent.test_budget_factor": 1}

# name: (algorithm, world, episodes, preset, overrides)
RUNS: dict[str, tuple[str, str, int, str | None, dict]] = {
    "ddqn": ("ddqn", "Empty-5x5", 50, None, {}),
    "ddqn-her": ("ddqn-her", "Empty-5x5", 50, None, {}),
    "lrgp": ("lrgp", "Empty-5x5", 100, None, ONE_BUDGET),
    "lrgp-pose": ("lrgp", "FourRooms-5x5", 100, "pose", ONE_BUDGET),
    "rcrl": ("rcrl", "FourRooms-5x5", 100, None, ONE_BUDGET),
    "rcrl-levelled": ("rcrl", "FourRooms-5x5", 100, "levelled", ONE_BUDGET),
    "rcvl": (
        "rcvl",
        "FourRooms-5x5",
        100,
        None,
        {"agent.low.lr": 3e-4, "agent.high.lr": 3e-4, "agent.high.updates_per_episode": 5, **ONE_BUDGET},
    ),
    "rcvl-thesis-variants": (
        "rcvl",
        "FourRooms-5x5",
        100,
        "thesis",
        {
            "agent.preliminary.samples": 20,
            "agent.value_estimation": True,
            "agent.symmetric": True,
            "agent.radius": 2,
            "agent.step_tiebreak": "always",
            "agent.shortcut": "always",
            "agent.retry_stuck": True,
        },
    ),
}


def machine() -> str:
    """The CPU vendor and torch's kernel family: what decides a float's last bits here."""
    vendor = "unknown"
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("vendor_id"):
                vendor = line.split(":", 1)[1].strip()
                break
    return f"{platform.machine()} {vendor} {torch.backends.cpu.get_cpu_capability()} torch {torch.__version__}"


def recording_dir(kind: str) -> Path:
    """The folder of the recording made on a machine of this kind."""
    return RECORDINGS / "-".join(kind.replace("+", " ").split())


def run(name: str, out: Path) -> tuple[list[str], dict]:
    """The metrics.csv lines without their wall-clock column, and test.json without its timings."""
    from subgoal.api import train

    algo, env, episodes, preset, overrides = RUNS[name]
    overrides = {**{f"protocol.{k}": v for k, v in FAST.items()}, **overrides}
    result = train(algo, env, episodes=episodes, seed=0, out=out / name, preset=preset, **overrides)
    lines = (result.path / "metrics.csv").read_text().splitlines()
    wall = lines[0].split(",").index("wall_seconds")
    rows = [",".join(v for i, v in enumerate(line.split(",")) if i != wall) for line in lines]
    test = {k: v for k, v in outcome(result.test).items() if "second" not in k}
    return rows, test


def record(out: Path) -> Path:
    data = recording_dir(machine())
    data.mkdir(parents=True, exist_ok=True)
    for name in RUNS:
        rows, test = run(name, out)
        (data / f"{name}.csv").write_text("\n".join(rows) + "\n")
        (data / f"{name}.test.json").write_text(json.dumps(test, indent=1, sort_keys=True) + "\n")
    (data / "MACHINE").write_text(machine() + "\n")
    return data


if __name__ == "__main__":
    import tempfile

    sys.path.insert(0, str(HERE))
    with tempfile.TemporaryDirectory() as tmp:
        data = record(Path(tmp))
    print(f"recorded {len(RUNS)} runs on {machine()} into {data}")
