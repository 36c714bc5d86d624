"""What a run writes as it trains besides its checkpoints: metric rows, TensorBoard scalars and the
progress bar."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from subgoal.experiments.config import TrainConfig


def csv_row(columns: list[str], row: dict) -> str:
    buf = io.StringIO()
    csv.DictWriter(buf, fieldnames=columns).writerow(row)
    return buf.getvalue()


def fmt(value) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return str(value)


class _NullWriter:
    def add_scalar(self, *args, **kwargs) -> None:
        pass

    def close(self) -> None:
        pass


class _TensorBoard:
    """TensorBoard's writer, failing in one line that names its folder.

    Its writes happen on a thread of its own; a failed write (a full disk) is raised again in the
    training thread at the next call, so the thread's own traceback is not printed."""

    def __init__(self, out: Path, purge_step: int):
        from torch.utils.tensorboard import SummaryWriter

        _quiet_tensorboard_threads()
        self._out = out
        self._writer = self._call(SummaryWriter, log_dir=str(out), purge_step=purge_step or None)

    def _call(self, method, *args, **kwargs):
        try:
            return (getattr(self._writer, method) if isinstance(method, str) else method)(*args, **kwargs)
        except OSError as exc:
            why = f"cannot write TensorBoard events: {exc.strerror or exc}"
            raise OSError(exc.errno, why, str(self._out)) from None

    def add_scalar(self, *args, **kwargs) -> None:
        self._call("add_scalar", *args, **kwargs)

    def close(self) -> None:
        self._call("close")


def _quiet_tensorboard_threads() -> None:
    import threading

    previous = threading.excepthook
    if getattr(previous, "subgoal_quiet", False):
        return

    def hook(args) -> None:
        if type(args.thread).__name__ != "_AsyncWriterThread":
            previous(args)

    hook.subgoal_quiet = True
    threading.excepthook = hook


def tensorboard(out: Path, purge_step: int):
    """The run's TensorBoard writer (a do-nothing one where tensorboard cannot be imported)."""
    try:
        return _TensorBoard(out, purge_step)
    except ImportError:  # tensorboard is a declared dependency; degrade rather than lose a run
        return _NullWriter()


def progress_bar(total: int, initial: int, cfg: TrainConfig, quiet: bool):
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        disable=quiet,
        desc=f"{cfg.algo} {cfg.env} seed {cfg.seed}",
        unit="ep",
        dynamic_ncols=True,
    )
