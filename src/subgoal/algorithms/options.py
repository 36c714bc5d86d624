"""The options of the algorithms' configurations, each declared once, on its dataclass field.

A field made with ``option`` carries what the other layers need to know of it: whether it only
decides how a trained agent acts (``subgoal eval --set`` may then change it on a checkpoint), the
value that runs saved before the option existed ran with (a saved config that lacks the key
loads with it), and the value of the thesis and the original code where ours differs (both
``--preset thesis`` and ``--preset original`` take it). Every choice is a ``Literal`` type,
checked here for dataclasses built in code and by the config layer for files and ``--set``.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, Literal

DecisionMode = Literal["never", "test", "always"]  # when a decision option acts: never, in greedy episodes, always


def acts_now(mode: DecisionMode, train: bool) -> bool:
    """Whether a ``DecisionMode`` option acts in a training (or else greedy) episode."""
    return mode == "always" or (mode == "test" and not train)


def option(
    default: Any,
    *,
    test_time: bool = False,
    legacy: Any = dataclasses.MISSING,
    paper: Any = dataclasses.MISSING,
    experimental: bool = False,
) -> Any:
    """A configuration field.

    Args:
        default: Its default.
        test_time: It changes only how a trained agent decides, never what it learned.
        legacy: The value runs saved before the option existed ran with.
        paper: The value of the thesis and of the original code, where they agree and ours differs.
        experimental: A lever that was measured and not adopted: ``--print-config`` leaves it out
            while it keeps its default, ``--explain`` lists it apart.
    """
    metadata: dict[str, Any] = {"test_time": test_time, "experimental": experimental}
    if legacy is not dataclasses.MISSING:
        metadata["legacy"] = legacy
    if paper is not dataclasses.MISSING:
        metadata["paper"] = paper
    return dataclasses.field(default=default, metadata=metadata)


def test_time_options(config) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(config) if f.metadata.get("test_time"))


def legacy_values(config) -> dict[str, Any]:
    return {f.name: f.metadata["legacy"] for f in dataclasses.fields(config) if "legacy" in f.metadata}


def paper_values(config, prefix: str = "agent.") -> dict[str, Any]:
    """The fields' values in the thesis and the original code, as dotted preset keys."""
    return {prefix + f.name: f.metadata["paper"] for f in dataclasses.fields(config) if "paper" in f.metadata}


def check_choices(config, prefix: str = "") -> None:
    """ValueError for a field whose value is not one of its ``Literal`` choices."""
    hints = typing.get_type_hints(type(config))
    for f in dataclasses.fields(config):
        if typing.get_origin(hints[f.name]) is Literal:
            choices = typing.get_args(hints[f.name])
            value = getattr(config, f.name)
            if value not in choices:
                raise ValueError(f"{prefix}{f.name} must be one of {', '.join(map(str, choices))}, got {value!r}")
