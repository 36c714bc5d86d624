"""The training harness every algorithm runs on: run directory, evaluation
cadence, metrics, TensorBoard, checkpoints, resume and the final test.

Run directory::

    config.yaml      resolved configuration
    metrics.csv      one row per evaluation
    events.*         TensorBoard scalars
    checkpoints/     the newest checkpoint (see checkpoint.py)
    test.json        the final test
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from subgoal.algorithms import build_algorithm
from subgoal.errors import CheckpointError, UsageError
from subgoal.experiments.checkpoint import latest_checkpoint, load_checkpoint, save_checkpoint
from subgoal.experiments.config import TrainConfig, save_yaml
from subgoal.experiments.evaluation import EVAL_STREAM, TEST_STREAM, evaluate
from subgoal.experiments.files import atomic_write_json, atomic_write_text
from subgoal.experiments.report import machine
from subgoal.worlds import Oracle, World, resolve_layout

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


def make_world(cfg: TrainConfig) -> World:
    return World(resolve_layout(cfg.env), cfg.agent.goal_mode, cfg.protocol.max_episode_steps)


def identity(cfg: TrainConfig) -> dict:
    """What a checkpoint must match to be loaded into this run."""
    from subgoal.algorithms import algorithm_entry

    version = algorithm_entry(cfg.algo).cls.state_version
    return {"algo": cfg.algo, "env": cfg.env, "goal_mode": cfg.agent.goal_mode, "state_version": version}


def is_run_dir(path: Path) -> bool:
    return (path / "config.yaml").is_file()


class Trainer:
    """Trains one configuration into one run directory.

    Args:
        cfg: The resolved configuration.
        out: The run directory.
        quiet: No progress bar (logs and CI).
    """

    def __init__(self, cfg: TrainConfig, out: Path, quiet: bool = False):
        cfg.validate()
        self.cfg = cfg
        self.out = Path(out)
        self.quiet = quiet
        torch.set_num_threads(cfg.protocol.torch_threads)
        threadpool_limits(cfg.protocol.torch_threads, user_api="blas")  # OpenBLAS would take every core
        self.world = make_world(cfg)
        self.oracle = Oracle(self.world)
        self.algo = build_algorithm(cfg.algo, self.world, cfg.agent, cfg.seed)
        self.episode = 0
        self.env_steps = 0
        self.wall_seconds = 0.0
        self._window_success: list[bool] = []
        self._window_loss: list[float] = []

    # --- run directory --------------------------------------------------------
    @classmethod
    def create(cls, cfg: TrainConfig, out: Path, overwrite: bool = False, quiet: bool = False) -> Trainer:
        out = Path(out)
        if out.exists() and any(out.iterdir()):
            if not is_run_dir(out):
                raise UsageError(f"{str(out)!r} exists and is not a run directory; choose another --out")
            if not overwrite:
                raise UsageError(f"{str(out)!r} already holds a run; use --resume to continue it or --overwrite")
        trainer = cls(cfg, out, quiet)  # validates before anything is deleted
        if out.exists() and overwrite:
            shutil.rmtree(out)
        out.mkdir(parents=True, exist_ok=True)
        save_yaml(cfg, out / "config.yaml")
        atomic_write_text(out / "metrics.csv", ",".join(METRIC_COLUMNS) + "\n")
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
        """Continue an interrupted run: restore its checkpoint, forget later metric rows."""
        trainer = cls.load(out, quiet)
        trainer._truncate_metrics()
        return trainer

    def _restore(self, ckpt: Path) -> None:
        episode, state = load_checkpoint(ckpt, identity(self.cfg))
        try:
            self.algo.load_state_dict(state["algorithm"])
        except (KeyError, AttributeError, RuntimeError, ValueError, TypeError) as exc:
            raise CheckpointError(f"checkpoint {str(ckpt)!r} does not fit this {self.cfg.algo} ({exc})") from None
        self.episode = episode
        self.env_steps = int(state["env_steps"])
        self.wall_seconds = float(state["wall_seconds"])

    def _truncate_metrics(self) -> None:
        """Drop metric rows written after the checkpoint we resume from."""
        path = self.out / "metrics.csv"
        rows = list(csv.DictReader(path.open())) if path.is_file() else []
        kept = [r for r in rows if int(r["episode"]) <= self.episode]
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=METRIC_COLUMNS)
        writer.writeheader()
        writer.writerows(kept)
        atomic_write_text(path, buf.getvalue())

    def _checkpoint(self) -> None:
        state = {
            "algorithm": self.algo.state_dict(),
            "env_steps": self.env_steps,
            "wall_seconds": self.wall_seconds,
        }
        save_checkpoint(self.out / "checkpoints", self.episode, identity(self.cfg), state)

    # --- the loop ------------------------------------------------------------------
    def train(self) -> dict:
        """Train to ``protocol.episodes``, evaluating and checkpointing on the way; then test."""
        p = self.cfg.protocol
        if (self.out / "test.json").is_file():
            return json.loads((self.out / "test.json").read_text())
        writer = _tensorboard(self.out, purge_step=self.episode)
        bar = _progress(p.episodes, self.episode, self.cfg, self.quiet)
        if p.update_process:
            self.algo.start_update_process(p.torch_threads)
        try:
            tic = time.perf_counter()
            if self.episode == 0:
                self.env_steps += self.algo.prepare()
            while self.episode < p.episodes:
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
                    if self.episode in p.test_at and self.episode != p.episodes:
                        atomic_write_json(self.out / f"test-ep{self.episode}.json", self.final_test(write=False))
                    if self.episode % p.checkpoint_every == 0 or self.episode == p.episodes:
                        self._checkpoint()
                    self.wall_seconds += time.perf_counter() - tic
                    tic = time.perf_counter()
        finally:
            self.algo.close()
            bar.close()
            writer.close()
        return self.final_test()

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
        with (self.out / "metrics.csv").open("a", newline="") as fh:
            csv.DictWriter(fh, fieldnames=METRIC_COLUMNS).writerow({k: _fmt(row[k]) for k in METRIC_COLUMNS})
        for key in METRIC_COLUMNS[3:]:
            if not math.isnan(row[key]):
                writer.add_scalar(f"eval/{key}", row[key], self.episode)
        for key, value in self.algo.diagnostics().items():
            writer.add_scalar(f"train/{key}", value, self.episode)
        return row

    def final_test(self, episodes: int | None = None, seed: int | None = None, write: bool = True) -> dict:
        """The final greedy test on its own stream; written to test.json."""
        n = episodes or self.cfg.protocol.test_episodes
        test_seed = self.cfg.seed if seed is None else seed
        rng = np.random.default_rng([test_seed, TEST_STREAM])
        tic = time.perf_counter()
        metrics = evaluate(self.algo, self.world, self.oracle, rng, n)
        result = {
            "algo": self.cfg.algo,
            "env": self.cfg.env,
            "seed": self.cfg.seed,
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
        }
        if write:
            atomic_write_json(self.out / "test.json", result)
        return result


def _last_eval_success(path: Path, rows: int) -> float:
    """Mean success of the last evaluations (the thesis's "last 500 episodes" figure)."""
    if not path.is_file():
        return float("nan")
    values = [float(r["success_rate"]) for r in csv.DictReader(path.open())]
    return float(np.mean(values[-max(rows, 1) :])) if values else float("nan")


def _fmt(value) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return str(value)


class _NullWriter:
    def add_scalar(self, *args, **kwargs) -> None:
        pass

    def close(self) -> None:
        pass


def _tensorboard(out: Path, purge_step: int):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard is a declared dependency; degrade rather than lose a run
        return _NullWriter()
    return SummaryWriter(log_dir=str(out), purge_step=purge_step or None)


def _progress(total: int, initial: int, cfg: TrainConfig, quiet: bool):
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        disable=quiet,
        desc=f"{cfg.algo} {cfg.env} seed {cfg.seed}",
        unit="ep",
        dynamic_ncols=True,
    )
