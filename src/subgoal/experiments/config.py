"""Typed run configuration: dataclasses, presets, YAML files and ``--set key=value``.

Resolution order: the algorithm's defaults, then a preset, then a YAML file,
then ``--set`` overrides, then the explicit command-line flags. Unknown keys
and values of the wrong type or range are refused with one clear message.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from subgoal.errors import UsageError


@dataclass
class ProtocolConfig:
    """Training length and the evaluation protocol (thesis §5: every 50 episodes,
    50 greedy test episodes; a final 1000-episode test).

    Attributes:
        episodes: Training episodes (the original scripts' default 25k; the thesis plots 50k).
        eval_every: Episodes between evaluations.
        eval_episodes: Greedy episodes per evaluation.
        test_episodes: Episodes of the final test.
        checkpoint_every: Episodes between checkpoints (a multiple of ``eval_every``).
        checkpoint_seconds: Ours: a checkpoint that ``checkpoint_every`` makes due is written only
            once this many seconds have passed since the last one (0: every one). A checkpoint
            holds the replays, so fifty-episode checkpoints took 4% of a short RCVL run and one
            of a 25k-episode run takes about 0.1 s (benchmarks/checkpoint_cost.py); a killed run
            loses about a minute. The last episode and the end of a budget are always
            checkpointed; no result depends on when.
        test_at: Episodes at which to run an extra full test, written to ``test-ep{N}.json``
            (one 50k run then gives the thesis's 25k and 50k figures).
        max_episode_steps: The world's step limit; null keeps 4 * (width + height), 120 at 15x15.
        max_env_steps: Ours: training also ends at the first evaluation at or after this many
            environment steps (0: no such budget), so that runs of different algorithms can be
            given the same interaction (the continuous worlds' protocol).
        torch_threads: Torch intra-op threads, and numpy's BLAS threads (RCVL scores its candidates
            with numpy). 1 is fastest for these small networks on this machine
            (benchmarks/train_speed.py), and runs of a study share the cores.
        update_process: Hierarchies: the low level's gradient steps run in a second process, beside
            the high level's, so one run uses two cores; results are the same
            (benchmarks/update_process_speed.py). On for a hierarchy that ``subgoal train`` or
            ``subgoal.train`` runs on a machine with two cores or more; off in studies, whose runs
            fill the cores already.
    """

    episodes: int = 25_000
    eval_every: int = 50
    eval_episodes: int = 50
    test_episodes: int = 1000
    checkpoint_every: int = 50
    checkpoint_seconds: float = 60.0
    test_at: tuple[int, ...] = ()
    max_episode_steps: int | None = None
    max_env_steps: int = 0
    torch_threads: int = 1
    update_process: bool = False

    def validate(self) -> None:
        for name in ("episodes", "eval_every", "eval_episodes", "test_episodes", "checkpoint_every", "torch_threads"):
            if getattr(self, name) <= 0:
                raise ValueError(f"protocol.{name} must be positive, got {getattr(self, name)}")
        if not self.checkpoint_seconds >= 0:
            raise ValueError(f"protocol.checkpoint_seconds must be >= 0, got {self.checkpoint_seconds}")
        if self.checkpoint_every % self.eval_every:
            raise ValueError(
                f"protocol.checkpoint_every ({self.checkpoint_every}) must be a multiple of "
                f"protocol.eval_every ({self.eval_every})"
            )
        if any(e <= 0 or e % self.eval_every for e in self.test_at):
            raise ValueError(f"protocol.test_at must hold positive multiples of eval_every, got {list(self.test_at)}")
        if any(e > self.episodes for e in self.test_at):
            raise ValueError(
                f"protocol.test_at {list(self.test_at)} lies beyond protocol.episodes ({self.episodes}): "
                "that test would never run"
            )
        if self.max_env_steps < 0:
            raise ValueError(f"protocol.max_env_steps must be >= 0 (0: no budget), got {self.max_env_steps}")
        if self.max_episode_steps is not None and self.max_episode_steps <= 0:
            raise ValueError(f"protocol.max_episode_steps must be positive, got {self.max_episode_steps}")


@dataclass
class TrainConfig:
    """Everything that determines a run. Saved as the run's ``config.yaml``.

    Attributes:
        algo: The algorithm's name (``subgoal train --algo``).
        env: The world: a name, a Gymnasium id or a map file.
        seed: The one seed of the run: world draws, exploration, replay sampling, torch.
        protocol: Training length and the evaluation protocol.
        agent: The algorithm's own configuration.
    """

    algo: str
    env: str = "FourRooms-15x15"
    seed: int = 0
    protocol: ProtocolConfig = field(default_factory=ProtocolConfig)
    agent: Any = None

    def validate(self) -> None:
        from subgoal.algorithms import algorithm_entry

        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise ValueError(f"seed must be an integer from 0 to 2^63 - 1, got {self.seed!r}")
        self.protocol.validate()
        self.agent.validate()
        if self.protocol.update_process and not algorithm_entry(self.algo).cls.update_process:
            raise ValueError(f"protocol.update_process: {self.algo} has a single learner, nothing to run beside it")


def check_seed(seed: Any, what: str = "seed") -> None:
    """A seed is an integer from 0 to 2^63 - 1 (numpy's streams take no negative one)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**63:
        raise UsageError(f"{what} must be an integer from 0 to 2^63 - 1, got {seed!r}")


# --- conversion between dataclasses and plain data ------------------------------------
def to_dict(obj) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [to_dict(v) for v in obj]
    return obj


def _coerce(value: Any, annotation: Any, key: str) -> Any:
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in options:
            if option is type(None):
                continue
            try:
                return _coerce(value, option, key)
            except UsageError as exc:
                errors.append(str(exc))
        raise UsageError(errors[0] if errors else f"{key}: invalid value {value!r}")
    if origin is typing.Literal:
        choices = typing.get_args(annotation)
        if value not in choices:
            raise UsageError(f"{key} must be one of {', '.join(map(str, choices))}, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise UsageError(f"{key} must be a list, got {value!r}")
        (item, *_rest) = typing.get_args(annotation)
        return tuple(_coerce(v, item, f"{key}[{i}]") for i, v in enumerate(value))
    if annotation is bool:
        if not isinstance(value, bool):
            raise UsageError(f"{key} must be true or false, got {value!r}")
        return value
    if annotation is int:
        number = _number(value, key, "an integer")
        if isinstance(number, float):
            if not number.is_integer():
                raise UsageError(f"{key} must be an integer, got {value!r}")
            return int(number)
        return number
    if annotation is float:
        return float(_number(value, key, "a number"))
    if annotation is str:
        if not isinstance(value, str):
            raise UsageError(f"{key} must be a string, got {value!r}")
        return value
    if annotation is Any:
        return value
    raise UsageError(f"{key}: unsupported type {annotation!r}")


def _number(value: Any, key: str, kind: str) -> int | float:
    """A finite number from YAML, including the forms YAML 1.1 leaves as strings (``1e-3``, ``5e5``)."""
    if isinstance(value, str):
        try:
            value = int(value) if value.strip().lstrip("+-").isdigit() else float(value)
        except ValueError:
            raise UsageError(f"{key} must be {kind}, got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise UsageError(f"{key} must be {kind}, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise UsageError(f"{key} must be a finite number, got {value!r}")
    return value


def apply(obj, updates: dict, prefix: str = "") -> None:
    """Set nested fields of a dataclass from a plain dict, refusing unknown keys."""
    if not isinstance(updates, dict):
        raise UsageError(f"{prefix.rstrip('.') or 'config'} must be a mapping, got {updates!r}")
    hints = typing.get_type_hints(type(obj))
    names = {f.name for f in dataclasses.fields(obj)}
    for key, value in updates.items():
        full = f"{prefix}{key}"
        if key not in names:
            close = [n for n in names if n.startswith(str(key)[:3])]
            hint = f" (known here: {', '.join(sorted(names))})" if not close else f"; did you mean {close[0]}?"
            raise UsageError(f"unknown config key {full!r}{hint}")
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            apply(current, value, f"{full}.")
        else:
            setattr(obj, key, _coerce(value, hints[key], full))


def apply_test_options(cfg: TrainConfig, options: dict) -> None:
    """Change a config's test-time decision options (nested: ``{"agent": {...}}``), checked as any
    configuration; a key that is no test-time option of its algorithm is refused in one line."""
    from subgoal.algorithms.options import test_time_options

    agent = options.get("agent", {})
    allowed = test_time_options(cfg.agent)
    if set(options) - {"agent"} or not isinstance(agent, dict) or set(agent) - set(allowed):
        names = ", ".join(f"agent.{k}" for k in allowed) or "none"
        raise UsageError(f"only the test-time options of {cfg.algo} change a trained agent: {names}")
    apply(cfg, options)
    try:
        cfg.validate()
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def dotted_get(cfg: Any, dotted: str) -> Any:
    """The value of a dotted key (``agent.low.gamma``) of a config, or None where it has no such key."""
    node = cfg
    for part in dotted.split("."):
        node = getattr(node, part, None)
    return node


def dotted_to_nested(pairs: dict[str, Any]) -> dict:
    nested: dict = {}
    for dotted, value in pairs.items():
        node = nested
        parts = dotted.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise UsageError(f"config key {dotted!r} conflicts with another override")
        node[parts[-1]] = value
    return nested


def parse_set(items: list[str]) -> dict:
    """``["agent.q.lr=1e-3", ...]`` -> nested dict; values parsed as YAML scalars/lists."""
    pairs = {}
    for item in items:
        if "=" not in item:
            raise UsageError(f"--set expects key=value, got {item!r}")
        key, raw = item.split("=", 1)
        pairs[key.strip()] = safe_yaml(raw, f"--set {key}")
    return dotted_to_nested(pairs)


MAX_YAML_BYTES = 1 << 20
MAX_YAML_NODES = 100_000  # after aliases are expanded: a few hundred bytes of nested aliases can mean billions


def _expanded_size(node: yaml.Node, sizes: dict[int, int]) -> int:
    if id(node) not in sizes:
        sizes[id(node)] = 0  # a recursive alias counts once
        children = node.value if isinstance(node, yaml.SequenceNode) else []
        if isinstance(node, yaml.MappingNode):
            children = [item for pair in node.value for item in pair]
        sizes[id(node)] = min(MAX_YAML_NODES + 1, 1 + sum(_expanded_size(c, sizes) for c in children))
    return sizes[id(node)]


class _DuplicateKey(yaml.YAMLError):
    pass


class _StrictLoader(yaml.SafeLoader):
    """The safe loader, refusing a mapping that names a key twice (YAML would keep the last one)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                if isinstance(key, list):
                    key = tuple(key)
                try:
                    duplicate = key in seen
                except TypeError:  # an unhashable key: the constructor refuses it below
                    break
                if duplicate:
                    raise _DuplicateKey(f"key {key!r} appears twice (line {key_node.start_mark.line + 1})")
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


def safe_yaml(text: str, source: str) -> Any:
    """YAML's safe subset, refusing documents that expand beyond ``MAX_YAML_NODES`` (alias bombs)
    and mappings with a key given twice."""
    if len(text) > MAX_YAML_BYTES:
        raise UsageError(f"{source} is larger than {MAX_YAML_BYTES} bytes")
    try:
        loader = _StrictLoader(text)
    except yaml.YAMLError as exc:  # characters YAML does not allow at all
        raise UsageError(f"{source} is not valid YAML ({exc.__class__.__name__})") from None
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node, {}) > MAX_YAML_NODES:
            raise UsageError(f"{source} expands to more than {MAX_YAML_NODES:,} YAML nodes (nested aliases?)")
        return loader.construct_document(node)
    except _DuplicateKey as exc:
        raise UsageError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        raise UsageError(f"{source} is not valid YAML ({exc.__class__.__name__})") from None
    except RecursionError:
        raise UsageError(f"{source} nests too deeply") from None
    finally:
        loader.dispose()


def load_yaml(path: str | Path) -> dict:
    from subgoal.experiments.files import read_text

    data = safe_yaml(read_text(path, "config file", limit=MAX_YAML_BYTES), f"config file {str(path)!r}")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise UsageError(f"config file {str(path)!r} must hold a mapping")
    return data


def save_yaml(cfg: TrainConfig, path: Path) -> None:
    from subgoal.experiments.files import atomic_write_text

    atomic_write_text(path, yaml.safe_dump(to_dict(cfg), sort_keys=False))
