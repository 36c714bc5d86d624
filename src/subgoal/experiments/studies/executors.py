"""Running a study's trials: a local process pool (default) or Ray.

Both call the same ``run_trial`` in a fresh process with one torch thread, and
write the same run directories, so a study's results do not depend on the
backend. A trial that fails records its error in ``error.txt`` and never stops
the others; rerunning skips finished trials and resumes interrupted ones from
their checkpoints.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import traceback
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

from subgoal.errors import UsageError
from subgoal.experiments.files import atomic_write_text
from subgoal.experiments.studies.spec import Trial
from subgoal.processes import descendants, die_with_parent, reap_when_gone

BACKENDS = ("local", "ray")


def trial_dir(study_dir: Path, trial: Trial) -> Path:
    return Path(study_dir) / "trials" / trial.name


def agent_differences(run_dir: Path, config) -> list[str]:
    """The agent keys whose value in a run's config.yaml (a key it lacks: the value it ran with) is not
    the trial's configuration as resolved today, as ``key: ran -> today``."""
    from subgoal.experiments.config import to_dict
    from subgoal.experiments.setup import load_run_config

    def flat(node, prefix="agent."):
        for key, value in node.items():
            yield from flat(value, f"{prefix}{key}.") if isinstance(value, dict) else [(prefix + key, value)]

    ran, today = dict(flat(to_dict(load_run_config(run_dir).agent))), dict(flat(to_dict(config.agent)))
    return [
        f"{k}: {ran.get(k)} -> {today.get(k)}" for k in sorted(ran.keys() | today.keys()) if ran.get(k) != today.get(k)
    ]


def after_training_files(trial: Trial) -> list[str]:
    """The files a trial writes after its training: its options sweep (the study's ``choose``) and
    its tests with other test-time settings (``also_test``)."""
    from subgoal.experiments.studies.choose import SWEEP_FILE
    from subgoal.experiments.studies.spec import extra_test_file

    return ([SWEEP_FILE] if trial.choose else []) + [extra_test_file(s) for s in trial.also_test]


def after_training_state(path: Path, trial: Trial) -> str | None:
    """The trial's tests after training: None when it has none to make, ``done``, ``due`` (its final
    checkpoint is at hand) or ``lost`` (finished, and its checkpoint is gone: a trial archived
    without it, or adopted)."""
    from subgoal.experiments.runs.checkpoint import latest_checkpoint

    files = after_training_files(trial)
    if not files:
        return None
    if all((path / f).is_file() for f in files):
        return "done"
    if not (path / "test.json").is_file() or latest_checkpoint(path / "checkpoints") is not None:
        return "due"
    return "lost"


def _test_after_training(path: Path, trial: Trial) -> None:
    """Write the missing files of ``after_training_files``."""
    from subgoal.experiments.config import dotted_to_nested
    from subgoal.experiments.files import atomic_write_json
    from subgoal.experiments.runs.trainer import Trainer
    from subgoal.experiments.studies.choose import SWEEP_FILE, sweep_run
    from subgoal.experiments.studies.spec import extra_test_file

    if trial.choose and not (path / SWEEP_FILE).is_file():
        atomic_write_json(path / SWEEP_FILE, sweep_run(path, list(trial.choose)))
    for setting in trial.also_test:
        # as `subgoal eval --set ... --out` writes it; a fresh load each, so no setting carries over
        file = path / extra_test_file(setting)
        if not file.is_file():
            atomic_write_json(file, Trainer.load(path, quiet=True).test_with(dotted_to_nested(setting)))


def foreign_run(run_dir: Path, trial: Trial) -> str | None:
    """Why a trial's directory holds a run that is not this trial's, or None. A finished run must be
    of the trial's algorithm, world and seed (the report marks one trained under older defaults); an
    unfinished one is resumed only if it is exactly the trial's configuration."""
    from subgoal.experiments.runs.rundir import is_run_dir
    from subgoal.experiments.setup import load_run_config

    if not is_run_dir(run_dir):
        return None
    ran, config = load_run_config(run_dir), trial.config()
    for key in ("algo", "env", "seed"):
        if getattr(ran, key) != getattr(config, key):
            return f"its directory holds a run of {key}={getattr(ran, key)!r}, not {getattr(config, key)!r}"
    if (run_dir / "test.json").is_file():
        return None
    differs = agent_differences(run_dir, config)
    if ran.protocol.episodes != config.protocol.episodes:
        differs.append(f"protocol.episodes: {ran.protocol.episodes} -> {config.protocol.episodes}")
    if differs:
        return f"its unfinished run has another configuration ({'; '.join(differs[:3])}); move it away to retrain"
    return None


def trial_state(study_dir: Path, trial: Trial) -> dict:
    """Where a trial stands, read from its directory without writing there: ``finished`` (its test),
    ``running`` (a live process holds its lock), ``interrupted`` (a run without its test: the next
    study run resumes it), ``failed`` (its error.txt) or ``not started``; ``episode`` is the last
    evaluated episode, ``episodes`` the trial's length, ``budget`` its environment steps (0: none) and
    ``env_steps`` those spent by its last evaluation (a finished trial's: all, beside its training's
    ``wall_seconds``); ``differs``, for a trial with a directory, the
    agent keys it ran with that today's resolution of the study would set otherwise."""
    from subgoal.experiments.files import read_json, read_metric_rows
    from subgoal.experiments.runs.rundir import is_held, is_run_dir

    path = trial_dir(study_dir, trial)
    config = trial.config()
    episodes = config.protocol.episodes
    budget = config.protocol.max_env_steps
    state = {"name": trial.name, "episodes": episodes, "episode": 0, "budget": budget, "env_steps": 0}
    if is_run_dir(path):
        state["differs"] = agent_differences(path, config)
    if (path / "test.json").is_file():
        test = read_json(path / "test.json")
        adopted = (path / "adopted.json").is_file()
        return {
            **state,
            "state": "finished",
            "episode": episodes,
            "success": test.get("success_rate"),
            "wall_seconds": test.get("wall_seconds"),
            "env_steps": test.get("env_steps", 0),
            "adopted": adopted,
            "after_training": after_training_state(path, trial),
        }
    if (path / "metrics.csv").is_file():
        rows = read_metric_rows(path / "metrics.csv", numeric=("episode", "env_steps"))
        state["episode"] = int(rows[-1]["episode"]) if rows else 0
        state["env_steps"] = int(rows[-1]["env_steps"]) if rows else 0
    if is_held(path):
        return {**state, "state": "running"}
    if (path / "error.txt").is_file():
        lines = (path / "error.txt").read_text(errors="replace").strip().splitlines()
        return {**state, "state": "failed", "error": lines[-1] if lines else ""}
    return {**state, "state": "interrupted" if is_run_dir(path) else "not started"}


def run_trial(spec: dict, out: str) -> dict:
    """Train one trial to completion (or resume it); never raises."""
    import torch

    from subgoal.experiments.runs.rundir import RunBusyError, is_run_dir
    from subgoal.experiments.runs.trainer import Trainer
    from subgoal.experiments.studies.spec import Trial

    torch.set_num_threads(1)
    point = tuple(tuple(p) for p in spec["point"])
    trial = Trial(**{**spec, "point": point, "choose": tuple(spec["choose"]), "also_test": tuple(spec["also_test"])})
    path = Path(out)
    try:
        if (path / "test.json").is_file():
            if after_training_state(path, trial) != "due":
                return {"name": trial.name, "status": "skipped"}
            _test_after_training(path, trial)
            return {"name": trial.name, "status": "tested"}
        if is_run_dir(path):
            trainer = Trainer.resume(path, quiet=True)
            status = "resumed"
        else:
            trainer = Trainer.create(trial.config(), path, quiet=True)
            status = "finished"
        trainer.train()
        _test_after_training(path, trial)
        (path / "error.txt").unlink(missing_ok=True)
        return {"name": trial.name, "status": status}
    except RunBusyError as exc:  # another live process trains it: leave its directory alone
        return {"name": trial.name, "status": "busy", "error": str(exc)}
    except Exception as exc:  # isolate the failure; the study goes on
        path.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path / "error.txt", traceback.format_exc())  # replaces a planted link, never follows it
        return {"name": trial.name, "status": "failed", "error": f"{type(exc).__name__}: {exc}"}


def run_trials(
    trials: list[Trial],
    study_dir: Path,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    on_result: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Run every unfinished trial; returns one status record per trial."""
    if backend not in BACKENDS:
        raise UsageError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    study_dir = Path(study_dir).resolve()
    done, pending = [], []
    for trial in trials:
        path = trial_dir(study_dir, trial)
        if foreign := foreign_run(path, trial):
            done.append({"name": trial.name, "status": "failed", "error": foreign})
        elif (path / "test.json").is_file() and after_training_state(path, trial) != "due":
            done.append({"name": trial.name, "status": "skipped"})
        else:
            pending.append((asdict(trial), str(path)))
    for record in done:
        on_result and on_result(record)
    if not pending:
        return done
    workers = workers or os.cpu_count() or 1
    run = _run_ray if backend == "ray" else _run_local
    return done + run(pending, workers, address, on_result)


def _worker_start(parent_pid: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: it stops the workers
    die_with_parent(parent_pid)


def _run_job(job: tuple[dict, str]) -> dict:
    return run_trial(*job)


def _stop(signum, frame):
    raise KeyboardInterrupt


def _run_local(jobs, workers, address, on_result) -> list[dict]:
    """A spawned interpreter per trial (no forked torch state). Ctrl-C or SIGTERM stops every
    worker at once, leaving each trial its last checkpoint; a SIGKILLed parent takes its workers
    with it (``die_with_parent``)."""
    if address:
        raise UsageError("--address is for the ray backend")
    results = []
    context = multiprocessing.get_context("spawn")
    # Both stop the study, even where SIGINT came in ignored (a command started in the background
    # of a script), which would leave Ctrl-C without effect.
    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    pool = context.Pool(min(workers, len(jobs)), initializer=_worker_start, initargs=(os.getpid(),), maxtasksperchild=1)
    try:
        for record in pool.imap_unordered(_run_job, jobs):
            results.append(record)
            on_result and on_result(record)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return results


def _run_ray(jobs, workers, address, on_result) -> list[dict]:
    try:
        import ray
    except ImportError:
        raise UsageError("the ray backend needs Ray: pip install 'subgoal[studies]'") from None
    started_here = not ray.is_initialized()
    watchdog = None
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:  # a local Ray instance on this machine, gone with the study however the study ends
            before = descendants(os.getpid())
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
            services = {pid: start for pid, start in descendants(os.getpid()).items() if pid not in before}
            watchdog = reap_when_gone(os.getpid(), services)
    remote = ray.remote(num_cpus=1, max_retries=0)(run_trial)
    refs = [remote.remote(spec, out) for spec, out in jobs]
    results = []
    try:
        while refs:
            ready, refs = ray.wait(refs, num_returns=1)
            record = ray.get(ready[0])
            results.append(record)
            on_result and on_result(record)
    finally:
        if started_here:
            ray.shutdown()
        if watchdog is not None:
            watchdog.terminate()
            watchdog.wait()
    return results
