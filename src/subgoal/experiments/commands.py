"""The experiment commands of the CLI: train, eval, choose, plot, report, study."""

from __future__ import annotations

import argparse
import fnmatch
import json
import sys
from pathlib import Path

from subgoal.experiments.files import atomic_write_text


def _cmd_train(args: argparse.Namespace) -> int:
    from subgoal.experiments.config import parse_set
    from subgoal.experiments.runs.trainer import Trainer
    from subgoal.experiments.setup import default_run_dir, resolve_config, sized_keys
    from subgoal.experiments.sizing import describe_sizing

    if args.resume is not None:
        given = [
            flag
            for flag, value in (
                ("--algo", args.algo),
                ("--env", args.env),
                ("--episodes", args.episodes),
                ("--seed", args.seed),
                ("--out", args.out),
                ("--preset", args.preset),
                ("--config", args.config),
                ("--set", args.set),
                ("--overwrite", args.overwrite or None),
                ("--print-config", args.print_config or None),
                ("--explain", args.explain or None),
            )
            if value is not None
        ]
        if given:
            print(
                f"subgoal train: error: --resume continues a run as it was configured; {given[0]} cannot change it "
                "(give only --resume DIR and perhaps --quiet)",
                file=sys.stderr,
            )
            return 2
        trainer = Trainer.resume(args.resume, quiet=args.quiet)
        out = args.resume
    else:
        if not args.algo:
            print("subgoal train: error: --algo is required (or --resume DIR)", file=sys.stderr)
            return 2
        cfg = resolve_config(
            args.algo,
            preset=args.preset or "default",
            files=args.config or [],
            overrides=parse_set(args.set or []),
            env=args.env,
            seed=args.seed,
            episodes=args.episodes,
            alone=True,
        )
        sized = sized_keys(cfg, args.preset or "default")
        if args.explain:
            from subgoal.experiments.explain import explain

            print(explain(cfg, sized), end="")
            return 0
        if args.print_config:
            import yaml

            from subgoal.experiments.explain import printable

            print(yaml.safe_dump(printable(cfg), sort_keys=False), end="")
            return 0
        out = args.out or default_run_dir(cfg)
        trainer = Trainer.create(cfg, out, overwrite=args.overwrite, quiet=args.quiet)
        if line := describe_sizing(trainer.world.layout, cfg, sized):
            print(f"subgoal train: {line}", file=sys.stderr)
    try:
        result = trainer.train()
    except KeyboardInterrupt:
        print(f"subgoal train: interrupted; continue with: subgoal train --resume {out}", file=sys.stderr)
        return 130
    print_result(result)
    print(f"run directory: {out}")
    return 0


def print_result(result: dict) -> None:
    from subgoal.experiments.runs.trainer import RESULT_KEYS

    extra = ["subgoals_per_episode", "low_success", "fail_timeout", "fail_proposals", "fail_stuck"]
    keys = RESULT_KEYS[:-2] + extra + RESULT_KEYS[-2:]
    width = max(len(k) for k in keys)
    for key in keys:
        if key in result:
            value = result[key]
            text = f"{value:.4g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {text}")


def _cmd_eval(args: argparse.Namespace) -> int:
    from subgoal.errors import UsageError
    from subgoal.experiments.config import parse_set
    from subgoal.experiments.files import atomic_write_json
    from subgoal.experiments.runs.trainer import Trainer

    options = parse_set(args.set or [])
    if args.episodes <= 0:
        raise UsageError(f"--episodes must be positive, got {args.episodes}")
    trainer = Trainer.load(args.run, quiet=True)
    if trainer.episode == 0:
        print(f"subgoal eval: error: {args.run} has no checkpoint yet", file=sys.stderr)
        return 2
    result = trainer.test_with(options, episodes=args.episodes, seed=args.seed, stream=args.stream)
    if args.out:
        atomic_write_json(args.out, result)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print_result(result)
    return 0


def _cmd_choose(args: argparse.Namespace) -> int:
    from subgoal.experiments.files import atomic_write_json
    from subgoal.experiments.studies.choose import choose, describe, parse_candidates

    if args.episodes <= 0:
        from subgoal.errors import UsageError

        raise UsageError(f"--episodes must be positive, got {args.episodes}")
    record = choose(args.runs, parse_candidates(args.try_ or []), args.episodes)
    if args.out:
        atomic_write_json(args.out, record)
    print(describe(record), end="")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from subgoal.experiments.reports.plots import plot_runs

    plot_runs(args.runs, args.out, labels=args.label)
    print(f"wrote {args.out}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from subgoal.experiments.machine import machine
    from subgoal.experiments.reports.study_report import study_report
    from subgoal.experiments.reports.tables import table

    if args.machine:
        print(machine())
        return 0
    if not args.runs:
        print("subgoal report: error: give a study directory or run directories", file=sys.stderr)
        return 2
    if args.claims:
        from subgoal.experiments.reports.verdicts import claims_summary

        print(claims_summary(args.runs), end="")
        return 0
    is_study = len(args.runs) == 1 and (args.runs[0] / "study.yaml").is_file()
    if args.by_world:
        from subgoal.experiments.reports.world_summary import world_summary

        if not is_study:
            print("subgoal report: error: --by-world takes one study directory", file=sys.stderr)
            return 2
        print(world_summary(args.runs[0], args.by_world), end="")
        return 0
    if is_study:
        text = study_report(args.runs[0])
        atomic_write_text(args.runs[0] / "report.md", text)
        if args.out:
            atomic_write_text(args.out, text)
        print(text)
        return 0
    text = table(args.runs, args.test_file)
    print(
        "Mean over seeds with a 95% percentile-bootstrap interval of the mean (with 2-4 seeds, the range of the "
        f"seeds instead); reported on {machine()} (each run's test.json names where it ran).\n"
    )
    print(text)
    return 0


def _selected(study, only: list[str] | None) -> list:
    if not only:
        return study.trials
    return [t for t in study.trials if any(fnmatch.fnmatchcase(t.name, pattern) for pattern in only)]


def _refusal(study, out: Path, trials: list, only: list[str] | None) -> str | None:
    """Why a study command leaves ``out`` alone: no trial selected, or ``out`` holds another study."""
    from subgoal.experiments.config import load_yaml
    from subgoal.experiments.studies.spec import same_trials

    if not trials:
        return f"no trial of {study.name} matches {' '.join(only or [])}"
    previous = out / "study.yaml"
    if previous.is_file() and not same_trials(load_yaml(previous), study.spec):
        return f"{out} holds another study; choose another --out"
    return None


def _run_study(study, out: Path, args) -> int:
    from subgoal.experiments.reports.study_report import study_report
    from subgoal.experiments.studies.executors import run_trials
    from subgoal.experiments.studies.spec import save_spec

    trials = _selected(study, args.only)
    if refusal := _refusal(study, out, trials, args.only):
        print(f"subgoal study: error: {refusal}", file=sys.stderr)
        return 2
    from subgoal.experiments.studies.adopt import adopt_run, matching_trial
    from subgoal.experiments.studies.executors import trial_dir

    adopted = [(source, *matching_trial(source, study.trials)) for source in args.adopt or []]
    out.mkdir(parents=True, exist_ok=True)
    save_spec(study, out)
    for source, trial, test in adopted:
        adopt_run(source, trial, test, trial_dir(out, trial))
        print(f"  adopted  {trial.name} from {source} ({test.name})", flush=True)
    print(
        f"study {study.name}: {len(trials)} of {len(study.trials)} trials -> {out} ({args.backend} backend)", flush=True
    )

    def progress(record: dict) -> None:
        extra = f" ({record['error']})" if record.get("error") else ""
        print(f"  {record['status']:<8} {record['name']}{extra}", flush=True)

    records = run_trials(
        trials, out, backend=args.backend, workers=args.workers, address=args.address, on_result=progress
    )
    text = study_report(out)
    atomic_write_text(out / "report.md", text)
    print(text)
    failed = [r for r in records if r["status"] == "failed"]
    busy = [r for r in records if r["status"] == "busy"]
    if failed:
        print(f"subgoal study: {len(failed)} trial(s) failed; see their error.txt", file=sys.stderr)
    if busy:
        print(f"subgoal study: {len(busy)} trial(s) are held by another process and were left alone", file=sys.stderr)
    return 1 if failed or busy else 0


def _cmd_study(args: argparse.Namespace) -> int:
    from subgoal.experiments.studies.spec import load_study

    study = load_study(args.file)
    out = args.out or Path("runs") / "studies" / study.name
    if args.status:
        return _study_status(study, out, args.only)
    return _run_study(study, out, args)


def _study_status(study, out: Path, only: list[str] | None) -> int:
    """Each selected trial's state, and what is left to train; runs nothing and writes nothing."""
    from subgoal.experiments.studies.executors import trial_state
    from subgoal.experiments.studies.progress import status_lines

    trials = _selected(study, only)
    if refusal := _refusal(study, out, trials, only):
        print(f"subgoal study: error: {refusal}", file=sys.stderr)
        return 2
    print(f"study {study.name}: {len(trials)} of {len(study.trials)} trials in {out}")
    print("\n".join(status_lines(trials, [trial_state(out, t) for t in trials])))
    return 0


# The thesis's main comparison; RCRL's successes use manual positioning, so it keeps a study and report of its own.
REPRODUCE = ("main-comparison", "rcrl")
REPRODUCE_QUICK = ("main-comparison-quick",)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from subgoal.experiments.studies.spec import load_study

    if args.adopt:
        print("subgoal reproduce: error: --adopt is for one study: use subgoal study NAME --adopt", file=sys.stderr)
        return 2
    studies = [load_study(name) for name in (REPRODUCE_QUICK if args.quick else REPRODUCE)]
    studies = [study for study in studies if _selected(study, args.only)]
    if not studies:
        print(f"subgoal reproduce: error: no trial matches {' '.join(args.only)}", file=sys.stderr)
        return 2
    parent = args.out or Path("runs") / "studies"
    return max(_run_study(study, parent / study.name, args) for study in studies)


def _add_backend_options(p, out_help: str = "study directory (default runs/studies/NAME)") -> None:
    p.add_argument("--out", type=Path, help=out_help)
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="local process pool (default) or Ray")
    p.add_argument("--address", help="address of a running Ray cluster (default: start Ray on this machine)")
    p.add_argument("--workers", type=int, help="trials at a time (default: one per core)")
    p.add_argument(
        "--only",
        action="append",
        metavar="PATTERN",
        help="run only the trials whose name matches this glob, e.g. 'rcvl-*' (repeatable); the report covers all",
    )
    p.add_argument(
        "--adopt",
        action="append",
        type=Path,
        metavar="RUN_DIR",
        help="a finished longer run of a trial's configuration and seed, tested at the trial's horizon "
        "(protocol.test_at), stands as that trial (repeatable)",
    )


def add_experiment_commands(sub) -> None:
    from subgoal.algorithms import ALGORITHMS

    p = sub.add_parser(
        "train",
        help="train an algorithm (or continue a run with --resume)",
        description="Train one algorithm on one world into a run directory.",
    )
    p.add_argument("--algo", choices=list(ALGORITHMS), help="algorithm to train")
    p.add_argument("--env", help="world: short name, gymnasium id, original id or map file (default FourRooms-15x15)")
    p.add_argument("--episodes", type=int, help="training episodes (default 25000; the thesis preset 50000)")
    p.add_argument("--seed", type=int, help="the one seed of the run: world draws, exploration, replay, torch")
    p.add_argument("--out", type=Path, help="run directory (default runs/ALGO-ENV-sSEED)")
    p.add_argument(
        "--preset",
        help="configuration preset: default, thesis, original; lrgp also pose (3-D goals), rcrl also levelled",
    )
    p.add_argument("--config", type=Path, action="append", help="YAML file of configuration overrides")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override one key, e.g. agent.q.lr=1e-3")
    p.add_argument("--resume", type=Path, metavar="DIR", help="continue an interrupted run from its checkpoint")
    p.add_argument("--overwrite", action="store_true", help="replace a run already in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--print-config", action="store_true", help="print the resolved configuration (every key) and exit")
    p.add_argument(
        "--explain", action="store_true", help="print every key with its value, meaning and source, and exit"
    )
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("eval", help="test a trained run (greedy episodes)")
    p.add_argument("run", type=Path, help="run directory")
    p.add_argument("--episodes", type=int, default=1000, help="test episodes (default 1000)")
    p.add_argument("--seed", type=int, default=None, help="seed of the test draws (default: the run's seed)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--stream",
        choices=("test", "validation"),
        default="test",
        help="the test's draws (default), or validation draws, which leave out every task of the run's "
        "test: choose options, margins and budgets on these",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="test with a changed test-time decision option (e.g. agent.shortcut=never); the run is untouched",
    )
    p.add_argument("--out", type=Path, help="also write the test result (JSON) here")
    p.set_defaults(func=_cmd_eval)

    p = sub.add_parser(
        "choose", help="choose test-time options on validation draws, then test the choice on the test draws"
    )
    p.add_argument("runs", type=Path, nargs="+", help="run directories (the seeds of one condition)")
    p.add_argument(
        "--try",
        dest="try_",
        action="append",
        metavar="KEY=V1,V2",
        help="a test-time option and the values to try (repeatable: every combination is tried)",
    )
    p.add_argument("--episodes", type=int, default=1000, help="validation episodes a run and candidate (default 1000)")
    p.add_argument("--out", type=Path, help="write the record (every candidate, the choice, its test) as JSON")
    p.set_defaults(func=_cmd_choose)

    p = sub.add_parser("plot", help="learning curves of one or more runs (mean and 95%% band)")
    p.add_argument("runs", type=Path, nargs="+", help="run directories; runs of the same algo and world are pooled")
    p.add_argument("--out", type=Path, required=True, help="output PNG")
    p.add_argument("--label", action="append", help="legend label per group (default algo/world)")
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("report", help="aggregate a study directory, or a table of run directories")
    p.add_argument("runs", type=Path, nargs="*", help="a study directory, or run directories")
    p.add_argument("--machine", action="store_true", help="print the machine line the reports carry")
    p.add_argument("--test-file", default="test.json", help="runs: which test to report, e.g. test-ep25000.json")
    p.add_argument("--out", type=Path, help="study: also write the report here (e.g. docs/results/my-study.md)")
    p.add_argument(
        "--claims", action="store_true", help="study directories: one table of their claims of the thesis, judged"
    )
    p.add_argument(
        "--by-world",
        metavar="ALGO",
        help="a study: one row a world, one column an algorithm, and whether a rival matches or beats ALGO",
    )
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("study", help="run a study file: a grid of trials, multi-seed, resumable")
    p.add_argument("file", type=Path, help="study YAML file, or the name of a bundled study")
    _add_backend_options(p)
    p.add_argument(
        "--status", action="store_true", help="list each trial's state (finished, running, interrupted...); run nothing"
    )
    p.set_defaults(func=_cmd_study)

    p = sub.add_parser(
        "reproduce", help="the thesis's main comparison and RCRL's study end to end (--quick: a 15-minute scale)"
    )
    p.add_argument(
        "--quick", action="store_true", help="the main comparison at a small scale, still showing the ranking"
    )
    _add_backend_options(p, "parent of the study directories (default runs/studies)")
    p.set_defaults(func=_cmd_reproduce)
