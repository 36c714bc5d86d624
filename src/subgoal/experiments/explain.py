"""A configuration that explains itself: every key with its value, its meaning, where its default
comes from and whether it only decides how a trained agent acts (``subgoal train --explain``).

The meanings are the config dataclasses' own docstrings (their ``Args:`` or ``Attributes:``
entries), so the explanation cannot drift from the code. A field marked ``experimental`` (a lever
that was measured and not adopted) is listed under its own heading and left out of
``--print-config`` while it keeps its default.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

from subgoal.experiments.config import TrainConfig, to_dict
from subgoal.worlds.point_maze import is_point_maze

_SECTION = re.compile(r"^\s*(Args|Attributes):\s*$")
_ENTRY = re.compile(r"^(\s*)(\w+(?:, \w+)*)(?: \([^)]*\))?:\s*(.*)$")


def field_docs(cls: type) -> dict[str, str]:
    """``{field: text}`` from a dataclass's docstring and those of its bases."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        docs.update(_parse(klass.__doc__ or ""))
    return docs


def _parse(doc: str) -> dict[str, str]:
    entries: dict[str, list[str]] = {}
    inside, indent, current = False, None, None
    for line in doc.splitlines():
        if _SECTION.match(line):
            inside, indent, current = True, None, None
            continue
        if not inside:
            continue
        if not line.strip():
            continue
        match = _ENTRY.match(line)
        depth = len(line) - len(line.lstrip())
        if match and (indent is None or depth == indent):
            indent, current = depth, match.group(2).split(", ")
            for name in current:
                entries[name] = [match.group(3)]
        elif current is not None and indent is not None and depth > indent:
            for name in current:
                entries[name].append(line.strip())
        else:
            inside = False
    return {name: " ".join(parts) for name, parts in entries.items()}


def one_line(text: str, width: int = 110) -> str:
    """The first sentence (a full stop or semicolon outside parentheses), cut to ``width``."""
    depth, end = 0, len(text)
    for i, char in enumerate(text):
        depth += {"(": 1, ")": -1}.get(char, 0)
        if depth == 0 and char in ".;" and (i + 1 == len(text) or text[i + 1] == " "):
            end = i
            break
    sentence = text[:end]
    return sentence if len(sentence) <= width else sentence[: width - 1].rstrip() + "…"


def source_of(text: str) -> str:
    """Where a default comes from, as its docstring says: a thesis table or section, the original
    code, or ours."""
    if text.lower().startswith("ours"):
        return "ours"
    table = re.search(r"Table A\.\d", text)
    if table:
        return f"thesis {table.group(0)}"
    if "§" in text or "thesis" in text.lower():
        return "thesis"
    if "original" in text.lower():
        return "original code"
    paper = re.search(r"[A-Z][a-z]+ et al\.", text)
    return paper.group(0) if paper else "ours"


@dataclasses.dataclass(frozen=True)
class KeyInfo:
    key: str
    value: Any
    meaning: str
    source: str
    test_time: bool
    experimental: bool


def idle_sections(cfg: TrainConfig) -> set[str]:
    """The agent's sections that do nothing in the run's kind of world: a hierarchy's continuous low
    level on a grid world, its grid DDQN on a continuous one. Listings leave them out."""
    agent = cfg.agent
    if not (hasattr(agent, "low") and hasattr(agent, "low_continuous")):
        return set()
    return {"agent.low"} if is_point_maze(cfg.env) else {"agent.low_continuous"}


def defaults_set_by_owner(field: dataclasses.Field, cls: type) -> dict[str, Any]:
    """The fields of a nested configuration whose defaults its enclosing field's factory changes,
    with the enclosing configuration's values."""
    if field.default_factory is dataclasses.MISSING:
        return {}
    given, own = field.default_factory(), cls()
    return {
        f.name: getattr(given, f.name)
        for f in dataclasses.fields(cls)
        if getattr(given, f.name) != getattr(own, f.name)
    }


def key_infos(cfg: TrainConfig) -> list[KeyInfo]:
    """Every key of a resolved configuration, in the order of ``--print-config``."""
    infos: list[KeyInfo] = []
    idle = idle_sections(cfg)

    def walk(obj: Any, prefix: str, owned: dict[str, Any] | None = None, owner: str = "") -> None:
        """``owned``: the fields whose default the enclosing configuration ``owner`` sets itself
        (RCVL's ``low=DDQNConfig(lr=1e-3)``): at that value their own class's docstring does not
        say where it comes from (a preset's other value does not come from ``owner``)."""
        owned = owned or {}
        docs = field_docs(type(obj))
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            key = f"{prefix}{f.name}"
            if key in idle:
                continue
            if dataclasses.is_dataclass(value):
                walk(value, f"{key}.", defaults_set_by_owner(f, type(value)), f"{type(obj).__name__}.{f.name}")
                continue
            text = docs.get(f.name, "")
            infos.append(
                KeyInfo(
                    key=key,
                    value=to_dict(value),
                    meaning=one_line(text) if text else "(undocumented)",
                    source=f"ours: {owner}" if f.name in owned and value == owned[f.name] else source_of(text),
                    test_time=bool(f.metadata.get("test_time")),
                    experimental=bool(f.metadata.get("experimental")),
                )
            )

    walk(cfg, "")
    return infos


def explain(cfg: TrainConfig, sized: dict[str, Any]) -> str:
    """The ``--explain`` listing: one line a key; ``sized`` marks the keys the size rule set."""
    infos = key_infos(cfg)
    width = max(len(f"{i.key} = {i.value}") for i in infos)
    lines = [f"{cfg.algo} on {cfg.env}: every key, its value, meaning and source ([test-time]: changes only how a "]
    lines[0] += "trained agent acts; [sized]: set by the world, its size or its kind)"
    for heading, group in (("", [i for i in infos if not i.experimental]), ("experimental", [])):
        if heading:
            group = [i for i in infos if i.experimental]
            if not group:
                continue
            lines += ["", "experimental (measured, not adopted; hidden from --print-config at their defaults):"]
        for info in group:
            marks = "".join(
                f" [{mark}]" for mark, on in (("test-time", info.test_time), ("sized", info.key in sized)) if on
            )
            lines.append(f"{f'{info.key} = {info.value}':<{width}}  {info.meaning} ({info.source}){marks}")
    return "\n".join(lines) + "\n"


def printable(cfg: TrainConfig) -> dict:
    """The configuration as ``--print-config`` shows it: experimental keys left out at their defaults,
    and the sections that do nothing in the run's kind of world (``idle_sections``)."""
    data = to_dict(cfg)
    for section in idle_sections(cfg):
        del data["agent"][section.removeprefix("agent.")]

    def prune(obj: Any, node: dict) -> None:
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if f.name not in node:  # an idle section, already left out
                continue
            if dataclasses.is_dataclass(value):
                prune(value, node[f.name])
            elif f.metadata.get("experimental") and value == f.default:
                del node[f.name]

    prune(cfg, data)
    return data
