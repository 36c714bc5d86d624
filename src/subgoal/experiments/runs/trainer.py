"""The training harness every algorithm runs on: run directory, evaluation
cadence, metrics, TensorBoard, checkpoints, resume and the final test.

Run directory::

    config.yaml      resolved configuration
    metrics.csv      one row per evaluation
    diagnostics.csv  the algorithm's own numbers at each evaluation (RCVL's vicinity size, replay sizes)
    events.*         TensorBoard scalars
    checkpoints/     the newest checkpoint (see checkpoint.py)
    test.json        the final test
"""

from __future__ import annotations

import csv
import io
import math
import re
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from subgoal.algorithms import build_algorithm
from subgoal.errors import CheckpointError, TrainingDiverged, UsageError
from subgoal.experiments.config import TrainConfig, apply_test_options, check_seed, save_yaml
from subgoal.experiments.files import (
    append_text,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    read_json,
    read_metric_rows,
    read_text,
)
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.checkpoint import latest_checkpoint, load_checkpoint, save_checkpoint
from subgoal.experiments.runs.evaluation import (
    EVAL_STREAM,
    STREAMS,
    evaluate,
    evaluate_draws,
    final_test_draws,
    validation_draws,
)
from subgoal.experiments.runs.logs import csv_row, fmt, progress_bar, tensorboard
from subgoal.experiments.runs.rundir import (
    MARKER,
    RunLock,
    check_out_path,
    clear_run,
    is_empty,
    is_marked_run,
    is_run_dir,
    write_marker,
)
from subgoal.inputs import MAP_BYTES
from subgoal.worlds import Oracle, World, check_run_fits, is_map_path, resolve_layout, world_slip
from subgoal.worlds.layout import Layout
from subgoal.worlds.point_maze import PointMazeWorld, StepBound, is_point_maze

METRIC_COLUMNS = [
    "episode",
    "env_steps",
    "wall_seconds",
    "success_rate",
    "mean_steps",
    "mean_steps_success",
    "steps_over_optimal",
    "optimal_mean_steps",
    "subgoals_per_episode",
    "low_success",
    "fail_timeout",
    "fail_proposals",
    "fail_stuck",
    "train_success_rate",
    "epsilon",
    "loss",
]


# The fields every test.json carries (hierarchies add subgoals_per_episode and low_success).
RESULT_KEYS = [
    "algo",
    "env",
    "seed",
    "episodes_trained",
    "test_episodes",
    "success_rate",
    "mean_steps",
    "mean_steps_success",
    "optimal_mean_steps",
    "steps_over_optimal",
    "wall_seconds",
    "env_steps",
]


MAP_FILE = "map.txt"
DIAGNOSTICS_FILE = "diagnostics.csv"
LOG_FILES = ("metrics.csv", DIAGNOSTICS_FILE)


def run_layout(cfg: TrainConfig, out: Path | None = None) -> Layout:
    """The run's world: its own copy of a map file where it has one (so neither an edited map
    nor another working directory changes the world of a run), else the world by name."""
    stored = Path(out) / MAP_FILE if out is not None else None
    if stored is not None and stored.is_file():
        return Layout.from_ascii(read_text(stored, "the run's map", limit=MAP_BYTES), name=Path(cfg.env).stem)
    return resolve_layout(cfg.env)


def make_world(cfg: TrainConfig, layout: Layout | None = None):
    """The world a run's configuration names (a map file: as it is on disk now, unless ``layout``
    is given), and what measures its episodes against: the grid's exact oracle, or a continuous
    world's lower bound on steps."""
    layout = layout or run_layout(cfg)
    if is_point_maze(cfg.env):
        world = PointMazeWorld(cfg.env, layout, cfg.protocol.max_episode_steps)
        return world, StepBound(world)
    check_run_fits(layout, cfg.algo)
    world = World(layout, cfg.agent.goal_mode, cfg.protocol.max_episode_steps, world_slip(cfg.env))
    return world, Oracle(world)


def identity(cfg: TrainConfig, world: World) -> dict:
    """What a checkpoint must match to be loaded into this run: the algorithm, the world (its
    name and the hash of its map) and the state format."""
    from subgoal.algorithms import algorithm_entry

    version = algorithm_entry(cfg.algo).cls.state_version
    return {
        "algo": cfg.algo,
        "env": cfg.env,
        "goal_mode": getattr(cfg.agent, "goal_mode", "position"),
        "state_version": version,
        "world_sha256": world.layout.sha256(),
    }


class Trainer:
    """Trains one configuration into one run directory.

    Args:
        cfg: The resolved configuration.
        out: The run directory.
        quiet: No progress bar (logs and CI).
    """

    def __init__(self, cfg: TrainConfig, out: Path, quiet: bool = False, layout: Layout | None = None):
        cfg.validate()
        self.cfg = cfg
        self.out = Path(out)
        self.quiet = quiet
        self._lock: RunLock | None = None
        torch.set_num_threads(cfg.protocol.torch_threads)
        threadpool_limits(cfg.protocol.torch_threads, user_api="blas")  # OpenBLAS would take every core
        self.world, self.oracle = make_world(cfg, layout or run_layout(cfg, self.out))
        self.algo = build_algorithm(cfg.algo, self.world, cfg.agent, cfg.seed)
        self.episode = 0
        self.env_steps = 0
        self.wall_seconds = 0.0
        self._window_success: list[bool] = []
        self._window_loss: list[float] = []
        self._logs: dict[str, bytes] | None = None  # the logs as the restored checkpoint holds them
        # where this run was resumed from its checkpoints, and on which machine each part ran
        self.resumes: list[dict] = []

    # --- run directory --------------------------------------------------------
    @classmethod
    def create(cls, cfg: TrainConfig, out: Path, overwrite: bool = False, quiet: bool = False) -> Trainer:
        """A new run in ``out``; with ``overwrite`` it replaces a subgoal run there (only the files
        the run wrote: anything else in the folder stays)."""
        out = Path(out)
        check_out_path(out)
        # the world named now, not a copy a run being replaced left in ``out``
        trainer = cls(cfg, out, quiet, layout=resolve_layout(cfg.env))  # validates before anything is written
        try:
            out.mkdir(parents=True, exist_ok=True)
            trainer._lock = RunLock(out)  # a second writer is refused from here on
            if not is_empty(out):
                if not is_marked_run(out):
                    raise UsageError(
                        f"{str(out)!r} holds files and is not a run that subgoal wrote (no {MARKER}); "
                        "nothing was changed: choose another --out"
                    )
                if is_run_dir(out) and not overwrite:  # a run stopped before its config.yaml never began
                    raise UsageError(f"{str(out)!r} already holds a run; use --resume to continue it or --overwrite")
            clear_run(out)
            write_marker(out)
            save_yaml(cfg, out / "config.yaml")
            if is_map_path(cfg.env):
                atomic_write_text(out / MAP_FILE, trainer.world.layout.to_ascii())
            atomic_write_text(out / "metrics.csv", ",".join(METRIC_COLUMNS) + "\n")
            atomic_write_text(out / DIAGNOSTICS_FILE, ",".join(trainer._diagnostic_columns()) + "\n")
        except OSError as exc:
            trainer.release()
            raise UsageError(f"cannot write the run directory {str(out)!r}: {exc.strerror}") from None
        except UsageError:
            trainer.release()
            raise
        return trainer

    @classmethod
    def load(cls, out: Path, quiet: bool = False) -> Trainer:
        """A run as of its newest checkpoint (untrained if it has none); changes nothing on disk."""
        from subgoal.experiments.setup import load_run_config

        out = Path(out)
        trainer = cls(load_run_config(out), out, quiet)
        ckpt = latest_checkpoint(out / "checkpoints")
        if ckpt is not None:
            trainer._restore(ckpt)
        return trainer

    @classmethod
    def resume(cls, out: Path, quiet: bool = False) -> Trainer:
        """Continue an interrupted run: hold its directory, restore its checkpoint, forget later
        metric rows."""
        from subgoal.experiments.setup import load_run_config

        out = Path(out)
        load_run_config(out)  # one line for a folder that is no run, before a lock file is made there
        lock = RunLock(out)
        try:
            trainer = cls.load(out, quiet)
            trainer._lock = lock
            trainer._truncate_metrics()
            if trainer.episode > 0:  # with no checkpoint the run starts afresh: nothing was resumed
                trainer.resumes.append(
                    {"episode": trainer.episode, "env_steps": trainer.env_steps, "machine": machine()}
                )
        except BaseException:
            lock.release()
            raise
        return trainer

    def release(self) -> None:
        """Let another process write the run directory."""
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def _restore(self, ckpt: Path) -> None:
        # checkpoints from before the world's hash was stored: a registered world's name fixes its map
        legacy = () if is_map_path(self.cfg.env) else ("world_sha256",)
        episode, state = load_checkpoint(ckpt, identity(self.cfg, self.world), may_lack=legacy)
        if not isinstance(state, dict):
            raise CheckpointError(f"checkpoint {str(ckpt)!r} is corrupt (its state is no mapping)")
        try:
            self.algo.load_state_dict(state["algorithm"])
        except (KeyError, AttributeError, RuntimeError, ValueError, TypeError) as exc:
            raise CheckpointError(
                f"checkpoint {str(ckpt)!r} does not fit this {self.cfg.algo} ({_misfit(exc)})"
            ) from None
        env_steps, wall = state.get("env_steps"), state.get("wall_seconds")
        if isinstance(env_steps, bool) or not isinstance(env_steps, int) or env_steps < 0:
            raise CheckpointError(f"checkpoint {str(ckpt)!r} is corrupt (env_steps {env_steps!r})")
        if isinstance(wall, bool) or not isinstance(wall, int | float) or not 0 <= wall < math.inf:
            raise CheckpointError(f"checkpoint {str(ckpt)!r} is corrupt (wall_seconds {wall!r})")
        logs = state.get("logs")
        if logs is not None and not (
            isinstance(logs, dict)
            and set(logs) == set(LOG_FILES)
            and all(isinstance(v, np.ndarray) and v.dtype == np.uint8 and v.ndim == 1 for v in logs.values())
        ):
            raise CheckpointError(f"checkpoint {str(ckpt)!r} is corrupt (its copy of the run's logs)")
        self._logs = None if logs is None else {name: logs[name].tobytes() for name in LOG_FILES}
        self.resumes = _checked_resumes(state.get("resumes", []), ckpt)  # older checkpoints lack them
        self.episode = episode
        self.env_steps = env_steps
        self.wall_seconds = float(wall)

    def _diagnostic_columns(self) -> list[str]:
        return ["episode", *sorted(self.algo.diagnostics())]

    def _truncate_metrics(self) -> None:
        """Put back the metric and diagnostic rows as they were at the checkpoint we resume from:
        rows written after it are dropped, torn or lost rows restored from the checkpoint's copy.
        (Checkpoints from before that copy: later rows dropped; a run begun before diagnostics.csv
        existed gets one from here on.)"""
        if self._logs is not None:
            for name, data in self._logs.items():
                atomic_write_bytes(self.out / name, data)
            return
        for path, columns, numeric in (
            (self.out / "metrics.csv", METRIC_COLUMNS, ("episode", "success_rate")),
            (self.out / DIAGNOSTICS_FILE, self._diagnostic_columns(), ("episode",)),
        ):
            rows = read_metric_rows(path, numeric) if path.is_file() else []
            buf = io.StringIO()
            writer = csv.DictWriter(buf, fieldnames=columns)
            writer.writeheader()
            writer.writerows(r for r in rows if int(r["episode"]) <= self.episode)
            atomic_write_text(path, buf.getvalue())

    def _checkpoint(self) -> None:
        state = {
            "algorithm": self.algo.state_dict(),
            "env_steps": self.env_steps,
            "wall_seconds": self.wall_seconds,
            # the rows so far, under the checkpoint's checksum: a resume restores them exactly
            "logs": {name: _file_bytes(self.out / name) for name in LOG_FILES},
            "resumes": self.resumes,
        }
        if not _finite(state["algorithm"]):
            raise TrainingDiverged(
                f"the networks hold non-finite values by episode {self.episode} (the loss diverged); "
                "the run keeps its last finite checkpoint: try a smaller learning rate"
            )
        save_checkpoint(self.out / "checkpoints", self.episode, identity(self.cfg, self.world), state)
        self._checkpointed = time.monotonic()

    # --- the loop ------------------------------------------------------------------
    def train(self, stop_when: Callable[[dict], bool] | None = None) -> dict:
        """Train to ``protocol.episodes`` (or to the first evaluation at or past
        ``protocol.max_env_steps``), evaluating and checkpointing on the way; then test.

        ``stop_when`` sees every ``protocol.test_at`` result; when it says so, training ends there
        (checkpointed, no final test) and that result is returned: how benchmarks/time_to_solve.py
        stops a run once it is solved."""
        p = self.cfg.protocol
        if (self.out / "test.json").is_file():
            self.release()
            return read_json(self.out / "test.json")
        writer = tensorboard(self.out, purge_step=self.episode)
        bar = progress_bar(p.episodes, self.episode, self.cfg, self.quiet)
        if p.update_process:
            self.algo.start_update_process(p.torch_threads)
        self._checkpointed = time.monotonic()  # what a kill now would lose is counted from here
        try:
            tic = time.perf_counter()
            if self.episode == 0:
                self.env_steps += self.algo.prepare()
            while self.episode < p.episodes and not (self.episode % p.eval_every == 0 and self._budget_spent()):
                stats = self.algo.train_episode(self.episode)
                self.episode += 1
                self.env_steps += stats.steps
                self._window_success.append(stats.success)
                if "loss" in stats.extra:
                    self._window_loss.append(stats.extra["loss"])
                bar.update(1)
                if self.episode % p.eval_every == 0 or self.episode == p.episodes:
                    self.wall_seconds += time.perf_counter() - tic
                    tic = time.perf_counter()
                    row = self._evaluate_and_log(writer)
                    bar.set_postfix(success=f"{row['success_rate']:.2f}", refresh=False)
                    stop = False
                    if self.episode in p.test_at and self.episode != p.episodes:
                        interim = self.final_test(write=False)
                        atomic_write_json(self.out / f"test-ep{self.episode}.json", interim)
                        stop = stop_when is not None and stop_when(interim)
                    last = self.episode == p.episodes or self._budget_spent()
                    due = self.episode % p.checkpoint_every == 0 and (
                        time.monotonic() - self._checkpointed >= p.checkpoint_seconds
                    )
                    if due or last or stop:
                        self._checkpoint()
                    if stop:
                        return interim
                    self.wall_seconds += time.perf_counter() - tic
                    tic = time.perf_counter()
            return self.final_test()
        finally:
            self.algo.close()
            bar.close()
            writer.close()
            self.release()  # this trainer writes no more, whether it finished or was stopped

    def set_test_options(self, options: dict) -> None:
        """Change test-time decision options of the loaded agent (``apply_test_options``). Training
        is untouched: only how the agent acts."""
        apply_test_options(self.cfg, options)

    def test_with(self, options: dict, episodes: int | None = None, seed: int | None = None, stream: str = "test"):
        """``final_test`` with changed test-time options (nested, as ``--set`` gives them), never
        written to test.json, the options named in the result."""
        self.set_test_options(options)
        result = self.final_test(episodes=episodes, seed=seed, write=False, stream=stream)
        result["test_options"] = options.get("agent", {})
        return result

    def _budget_spent(self) -> bool:
        budget = self.cfg.protocol.max_env_steps
        return bool(budget) and self.env_steps >= budget

    def _evaluate_and_log(self, writer) -> dict:
        eval_index = self.episode // self.cfg.protocol.eval_every
        rng = np.random.default_rng([self.cfg.seed, EVAL_STREAM, eval_index])
        metrics = evaluate(self.algo, self.world, self.oracle, rng, self.cfg.protocol.eval_episodes)
        row = {c: float("nan") for c in METRIC_COLUMNS}
        row.update(metrics)
        row.update(
            episode=self.episode,
            env_steps=self.env_steps,
            wall_seconds=round(self.wall_seconds, 3),
            train_success_rate=float(np.mean(self._window_success)) if self._window_success else float("nan"),
            epsilon=self.algo.exploration(self.episode - 1),
            loss=float(np.nanmean(self._window_loss)) if self._window_loss else float("nan"),
        )
        self._window_success.clear()
        self._window_loss.clear()
        append_text(self.out / "metrics.csv", csv_row(METRIC_COLUMNS, {k: fmt(row[k]) for k in METRIC_COLUMNS}))
        for key in METRIC_COLUMNS[3:]:
            if not math.isnan(row[key]):
                writer.add_scalar(f"eval/{key}", row[key], self.episode)
        diagnostics = self.algo.diagnostics()
        for key, value in diagnostics.items():
            writer.add_scalar(f"train/{key}", value, self.episode)
        row_out = {"episode": self.episode, **{k: fmt(v) for k, v in diagnostics.items()}}
        append_text(self.out / DIAGNOSTICS_FILE, csv_row(["episode", *sorted(diagnostics)], row_out))
        return row

    def final_test(
        self, episodes: int | None = None, seed: int | None = None, write: bool = True, stream: str = "test"
    ) -> dict:
        """The final greedy test on its own stream, written to test.json; or, with
        ``stream="validation"``, the same on validation draws (never written: choices are made on
        them, results are not reported from them)."""
        n = self.cfg.protocol.test_episodes if episodes is None else episodes
        if n <= 0:
            raise UsageError(f"test episodes must be positive, got {n}")
        if stream not in STREAMS:
            raise UsageError(f"unknown stream {stream!r}; choose one of {', '.join(STREAMS)}")
        test_seed = self.cfg.seed if seed is None else seed
        check_seed(test_seed, "the test seed")
        if stream == "test":
            starts, goals, rng = final_test_draws(self.world, test_seed, n)
        else:
            starts, goals, rng = validation_draws(self.world, test_seed, n, self.cfg.protocol.test_episodes)
            write = False
        tic = time.perf_counter()
        metrics = evaluate_draws(self.algo, self.oracle, starts, goals, rng)
        result = {
            "algo": self.cfg.algo,
            "env": self.cfg.env,
            "seed": self.cfg.seed,
            **({"stream": stream} if stream != "test" else {}),  # test.json keeps its fields
            "test_seed": test_seed,
            "episodes_trained": self.episode,
            "test_episodes": n,
            **metrics,
            "success_last_500_eval": _last_eval_success(
                self.out / "metrics.csv", 500 // self.cfg.protocol.eval_episodes
            ),
            "wall_seconds": round(self.wall_seconds, 2),
            "test_wall_seconds": round(time.perf_counter() - tic, 2),
            "env_steps": self.env_steps,
            "machine": machine(),  # where this process trained and tested (a resumed run: its last part)
            "peak_rss_mb": peak_rss_mb(),  # this process's (a resumed run: since its last resume)
            **({"resumes": self.resumes} if self.resumes else {}),  # an uninterrupted run's test lacks it
        }
        if write:
            atomic_write_json(self.out / "test.json", result)
        return result


def _checked_resumes(resumes, ckpt: Path) -> list[dict]:
    fields = {"episode": int, "env_steps": int, "machine": str}
    if not isinstance(resumes, list) or not all(
        isinstance(r, dict)
        and set(r) == set(fields)
        and all(isinstance(r[k], t) and not isinstance(r[k], bool) for k, t in fields.items())
        for r in resumes
    ):
        raise CheckpointError(f"checkpoint {str(ckpt)!r} is corrupt (its record of resumes)")
    return [dict(r) for r in resumes]


def _file_bytes(path: Path) -> np.ndarray:
    return np.frombuffer(path.read_bytes(), dtype=np.uint8)


def peak_rss_mb() -> float:
    """The most resident memory this process has held (an update process holds its own).

    Linux's VmHWM counts this program only; getrusage's maxrss also keeps the peak of the process
    that started it (a spawned study worker would report its parent's memory)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return round(int(line.split()[1]) / 1024, 1)  # kB
    except OSError:
        pass
    import resource

    kilobytes = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # Linux and BSD: kB
    return round(kilobytes / 1024, 1)


def _last_eval_success(path: Path, rows: int) -> float:
    """Mean success of the last evaluations (the thesis's "last 500 episodes" figure)."""
    if not path.is_file():
        return float("nan")
    values = [float(r["success_rate"]) for r in read_metric_rows(path)]
    return float(np.mean(values[-max(rows, 1) :])) if values else float("nan")


_SIZE_MISMATCH = re.compile(
    r"size mismatch for (\S+): copying a param with shape torch\.Size\((\[[^\]]*\])\) from checkpoint, "
    r"the shape in current model is torch\.Size\((\[[^\]]*\])\)"
)


def _misfit(exc: BaseException) -> str:
    """Why a checkpoint's state does not load, in one line (torch's own message spans several)."""
    text = str(exc)
    if match := _SIZE_MISMATCH.search(text):
        name, stored, expected = match.groups()
        return f"tensor {name} has shape {stored} in the checkpoint and {expected} in this network"
    return " ".join(text.split())


def _finite(state) -> bool:
    """Whether every floating-point tensor of a state (networks, optimiser moments) is finite."""
    if isinstance(state, torch.Tensor):
        return not state.is_floating_point() or bool(torch.isfinite(state).all())
    if isinstance(state, dict):
        return all(_finite(v) for v in state.values())
    if isinstance(state, list | tuple):
        return all(_finite(v) for v in state)
    return True
