"""Checkpoints that never execute code: safetensors for tensors, npz (no pickle) for
arrays, JSON for everything else, each file hashed in the JSON.

Layout inside a run directory::

    checkpoints/ep-000050/{tensors.safetensors, arrays.npz, state.json}
    checkpoints/LATEST        # name of the newest complete checkpoint

A checkpoint folder is written under a temporary name and renamed when
complete; ``LATEST`` is replaced atomically afterwards. A run killed at any
moment therefore leaves the previous checkpoint intact.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.torch import load as load_tensors
from safetensors.torch import save as save_tensors

from subgoal.errors import CheckpointError
from subgoal.experiments.files import atomic_write_text

FORMAT = "subgoal-checkpoint/1"
_TENSORS, _ARRAYS, _STATE = "tensors.safetensors", "arrays.npz", "state.json"


def _flatten(obj: Any, tensors: dict, arrays: dict) -> Any:
    if isinstance(obj, torch.Tensor):
        key = f"t{len(tensors)}"
        tensors[key] = obj.detach().cpu().contiguous().clone()
        return {"__tensor__": key}
    if isinstance(obj, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"__array__": key}
    if isinstance(obj, dict):
        if all(isinstance(k, str) for k in obj):
            return {k: _flatten(v, tensors, arrays) for k, v in obj.items()}
        return {"__items__": [[k, _flatten(v, tensors, arrays)] for k, v in obj.items()]}
    if isinstance(obj, list | tuple):
        return [_flatten(v, tensors, arrays) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    raise TypeError(f"cannot checkpoint a {type(obj).__name__}")


def _unflatten(obj: Any, tensors: dict, arrays: dict) -> Any:
    if isinstance(obj, dict):
        if "__tensor__" in obj:
            return tensors[obj["__tensor__"]]
        if "__array__" in obj:
            return arrays[obj["__array__"]]
        if "__items__" in obj:
            return {k: _unflatten(v, tensors, arrays) for k, v in obj["__items__"]}
        return {k: _unflatten(v, tensors, arrays) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_unflatten(v, tensors, arrays) for v in obj]
    return obj


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def save_checkpoint(folder: Path, episode: int, identity: dict, state: dict, keep: int = 1) -> Path:
    """Write ``state`` as checkpoint ``ep-{episode}`` under ``folder`` and point LATEST at it.

    ``identity`` (algo, env, ...) is stored and checked on load. Older
    checkpoints beyond the newest ``keep`` are removed.
    """
    folder.mkdir(parents=True, exist_ok=True)
    tensors: dict[str, torch.Tensor] = {}
    arrays: dict[str, np.ndarray] = {}
    structure = _flatten(state, tensors, arrays)
    tensor_bytes = save_tensors(tensors) if tensors else b""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    array_bytes = buf.getvalue()
    meta = {
        "format": FORMAT,
        "episode": episode,
        "identity": identity,
        "sha256": {_TENSORS: _sha256(tensor_bytes), _ARRAYS: _sha256(array_bytes)},
        "state": structure,
    }
    name = f"ep-{episode:07d}"
    tmp = folder / f".{name}.partial"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    for fname, data in ((_TENSORS, tensor_bytes), (_ARRAYS, array_bytes), (_STATE, json.dumps(meta).encode())):
        with open(tmp / fname, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    final = folder / name
    shutil.rmtree(final, ignore_errors=True)
    os.replace(tmp, final)
    atomic_write_text(folder / "LATEST", name + "\n")
    for old in sorted(p for p in folder.glob("ep-*") if p.is_dir())[:-keep]:
        shutil.rmtree(old, ignore_errors=True)
    return final


_NAME = re.compile(r"ep-\d{7}")


def latest_checkpoint(folder: Path) -> Path | None:
    """The checkpoint ``LATEST`` names, or, where LATEST is gone, the newest complete one (said on
    stderr); ``None`` for a run without checkpoints. LATEST may name only a checkpoint of this
    folder."""
    pointer = folder / "LATEST"
    if pointer.is_file():
        name = pointer.read_text(errors="replace").strip()
        if not _NAME.fullmatch(name):
            raise CheckpointError(f"{str(pointer)!r} names {name!r}, which is not a checkpoint of this run")
        return folder / name
    complete = sorted(p for p in folder.glob("ep-*") if _NAME.fullmatch(p.name) and (p / _STATE).is_file())
    if not complete:
        return None
    print(f"subgoal: {pointer} is missing; using {complete[-1].name}, the newest complete checkpoint", file=sys.stderr)
    return complete[-1]


def load_checkpoint(path: Path, identity: dict, may_lack: tuple[str, ...] = ()) -> tuple[int, dict]:
    """(episode, state) of a checkpoint folder; CheckpointError if it is corrupt or foreign.

    ``may_lack`` names identity keys that older checkpoints did not store."""
    try:
        meta = json.loads((path / _STATE).read_text())
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {str(path)!r} is missing or incomplete") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt (unreadable state.json)") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        found = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
        raise CheckpointError(f"{str(path)!r} is not a subgoal checkpoint (format {found!r})")
    stored = meta.get("identity")
    hashes = meta.get("sha256")
    if not isinstance(stored, dict) or not isinstance(hashes, dict) or "state" not in meta:
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt (its state.json lacks identity, sha256 or state)")
    for key, value in identity.items():
        if key in may_lack and key not in stored:
            continue
        if stored.get(key) != value:
            what = "the world's map" if key == "world_sha256" else f"{key}={stored.get(key)!r}"
            raise CheckpointError(f"checkpoint {str(path)!r} belongs to {what}, not to this run's")
    blobs = {}
    for fname in (_TENSORS, _ARRAYS):
        try:
            data = (path / fname).read_bytes()
        except OSError:
            raise CheckpointError(f"checkpoint {str(path)!r} is missing {fname}") from None
        if _sha256(data) != hashes.get(fname):
            raise CheckpointError(f"checkpoint {str(path)!r} is corrupt ({fname} fails its checksum)")
        blobs[fname] = data
    try:
        tensors = load_tensors(blobs[_TENSORS]) if blobs[_TENSORS] else {}
        with np.load(io.BytesIO(blobs[_ARRAYS]), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
        state = _unflatten(meta["state"], tensors, arrays)
        episode = meta["episode"]
        if isinstance(episode, bool) or not isinstance(episode, int) or episode < 0:
            raise ValueError(f"episode {episode!r}")
    except Exception as exc:  # a checksummed file that still fails to parse, or names a missing entry
        raise CheckpointError(f"checkpoint {str(path)!r} cannot be read ({exc.__class__.__name__})") from None
    return episode, state
