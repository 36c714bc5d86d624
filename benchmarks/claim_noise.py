"""How much a claim's metric moves when nothing that matters changes: the equivalence margins of
``subgoal.experiments.studies.claims`` are measured here, not assumed.

Two sources of noise, both from the archived runs under results/runs/:
- the same configuration and seed trained twice (in two studies, or on the two CPU kinds of these
  machines: float rounding differs between them, and a run diverges from its twin within episodes);
- the seed-to-seed spread of one configuration (conditions of three seeds or more).

    python benchmarks/claim_noise.py [results/runs] [--min-episodes 25000]

prints, per metric, every twin pair with its machines and difference, the median seed-to-seed
standard deviation, and the margin the claims use (the larger of the largest twin difference and
the median seed-to-seed standard deviation).
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import yaml

from subgoal.experiments.config import to_dict
from subgoal.experiments.files import read_json
from subgoal.experiments.reports.plots import read_metrics
from subgoal.experiments.setup import load_run_config
from subgoal.experiments.studies.claims import MARGINS, METRICS


def runs_under(root: Path) -> list[Path]:
    """Finished runs that trained themselves (adopted trials are copies of another run)."""
    return sorted(
        p.parent
        for p in root.rglob("test.json")
        if (p.parent / "config.yaml").is_file() and not (p.parent / "adopted.json").is_file()
    )


def identity(run: Path) -> tuple[str, str]:
    """(the whole configuration as it ran, keys added since at the values the run had; the same without
    its seed) as canonical text."""
    cfg = to_dict(load_run_config(run))
    for key in ("update_process", "torch_threads"):  # how a run used the machine, not what it learned
        cfg["protocol"].pop(key, None)
    whole = yaml.safe_dump(cfg, sort_keys=True)
    cfg.pop("seed", None)
    return whole, yaml.safe_dump(cfg, sort_keys=True)


def machine_of(run: Path) -> str:
    return read_json(run / "test.json").get("machine", "machine not recorded").split(",")[0]


def values(run: Path) -> dict[str, float]:
    test, metrics = read_json(run / "test.json"), read_metrics(run)
    return {name: fn(metrics, test, None) for name, (_, fn) in METRICS.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", nargs="?", type=Path, default=Path("results/runs"))
    parser.add_argument(
        "--min-episodes", type=int, default=25_000, help="only runs this long: the protocol claims are judged on"
    )
    args = parser.parse_args()
    twins: dict[str, list[Path]] = defaultdict(list)
    conditions: dict[str, list[Path]] = defaultdict(list)
    for run in runs_under(args.root):
        if read_json(run / "test.json")["episodes_trained"] < args.min_episodes:
            continue
        whole, unseeded = identity(run)
        twins[whole].append(run)
        conditions[unseeded].append(run)
    pairs = [group for group in twins.values() if len(group) >= 2]
    print(
        f"{len(pairs)} configurations trained twice or more; {sum(len(g) >= 3 for g in conditions.values())} "
        "conditions of 3 seeds or more"
    )
    for name in METRICS:
        print(f"\n{name}")
        largest = 0.0
        for group in pairs:
            found = [
                (run, values(run)[name], read_json(run / "test.json").get("machine", "?").split(",")[0])
                for run in group
            ]
            finite = [v for _, v, _ in found if np.isfinite(v)]
            if len(finite) < 2:
                continue
            spread = max(finite) - min(finite)
            largest = max(largest, spread)
            listing = "; ".join(f"{r.relative_to(args.root)} {v:.4g} ({m})" for r, v, m in found)
            print(f"  twins differ by {spread:.4g}: {listing}")
        sds = []
        for group in conditions.values():
            finite = [v for v in (values(run)[name] for run in group) if np.isfinite(v)]
            if len(finite) >= 3:
                sds.append(float(np.std(finite, ddof=1)))
        seed_sd = float(np.median(sds)) if sds else float("nan")
        print(
            f"  largest twin difference {largest:.4g}; median seed-to-seed SD {seed_sd:.4g} over {len(sds)} conditions"
        )
        measured = max(largest, seed_sd)
        print(f"  margin: measured {measured:.4g}; claims.py uses {MARGINS[name]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
