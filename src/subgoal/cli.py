"""The ``subgoal`` command line.

Every command reports bad input as one line on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subgoal.errors import TrainingDiverged, UpdateProcessError, UsageError


def _cmd_envs(args: argparse.Namespace) -> int:
    from subgoal.worlds import WORLDS, World

    print(f"{'short name':<18} {'gymnasium id':<30} {'original id':<38} {'cells':>5}  note")
    for spec in WORLDS.values():
        cells = World(spec.layout()).n_cells
        print(f"{spec.name:<18} {spec.gym_id:<30} {spec.original_id or '-':<38} {cells:>5}  {spec.note}")
    print("\nAny ASCII map file ('#' wall, '.' free) is a world too: pass its path.")
    _list_continuous()
    return 0


def _list_continuous() -> None:
    from subgoal.algorithms import ALGORITHMS
    from subgoal.worlds.point_maze import PREFIX
    from subgoal.worlds.registry import continuous_worlds

    algos = ", ".join(name for name, entry in ALGORITHMS.items() if "continuous" in entry.cls.kinds)
    print(f"\nContinuous worlds (MuJoCo PointMaze; algorithms {algos}):")
    try:
        rows = continuous_worlds()
    except UsageError as exc:
        print(f"  {exc}")
        return
    print(f"{'name':<30} {'cells':>5} {'step limit':>10}  note")
    for name, cells, limit, note in rows:
        print(f"{name:<30} {cells:>5} {limit:>10}  {note}")
    print(f"{PREFIX}NAME is any grid world NAME above (or map file) as a PointMaze, one metre a cell.")


def _cmd_oracle(args: argparse.Namespace) -> int:
    from subgoal.worlds import Oracle, World, check_oracle_fits, resolve_layout
    from subgoal.worlds.point_maze import is_point_maze

    if is_point_maze(args.env):
        raise UsageError(
            f"{args.env} is a continuous world: no exact oracle, a lower bound on steps (docs/continuous.md)"
        )
    layout = resolve_layout(args.env)
    check_oracle_fits(layout)
    summary = Oracle(World(layout)).summary()
    print(f"world                         {layout.name} ({layout.width}x{layout.height})")
    print(f"free cells                    {summary.free_cells}")
    print(f"poses                         {summary.poses}")
    print(f"optimal mean steps, pose goal {summary.mean_steps_pose_goal:.3f}")
    print(f"optimal mean steps, position  {summary.mean_steps_position_goal:.3f}")
    print(f"longest shortest path         {summary.longest}")
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    from subgoal.experiments.reports.pictures import render_target

    for path in render_target(args.target, out=args.out, episodes=args.episodes, seed=args.seed):
        print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="subgoal", description="Goal-conditioned hierarchical RL in discrete worlds (RCVL, RCRL, LRGP, DDQN)."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("envs", help="list the registered worlds")
    p.set_defaults(func=_cmd_envs)

    p = sub.add_parser("oracle", help="exact shortest-path facts of a world")
    p.add_argument("env", help="world: short name (FourRooms-15x15), gymnasium id, original id or map file")
    p.set_defaults(func=_cmd_oracle)

    p = sub.add_parser("render", help="pictures: a world with a random episode, or a trained run's episodes")
    p.add_argument("target", help="a world name or map file, or a run directory")
    p.add_argument("--out", type=Path, default=None, help="output file or folder (default: beside the run / ./)")
    p.add_argument("--episodes", type=int, default=1, help="episodes to draw (default 1)")
    p.add_argument("--seed", type=int, default=0, help="seed of the drawn episodes (default 0)")
    p.set_defaults(func=_cmd_render)

    from subgoal.experiments.commands import add_experiment_commands

    add_experiment_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (UsageError, ValueError) as exc:
        print(f"subgoal {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except UpdateProcessError as exc:
        print(f"subgoal {args.command}: error: {exc}; resume the run to continue from its checkpoint", file=sys.stderr)
        return 1
    except TrainingDiverged as exc:
        print(f"subgoal {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except MemoryError:
        print(
            f"subgoal {args.command}: error: out of memory (a configuration too large for this machine?)",
            file=sys.stderr,
        )
        return 1
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"subgoal {args.command}: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"subgoal {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
