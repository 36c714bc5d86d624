"""Greedy episodes side by side, their network reads in shared calls.

A two-level episode is written once, as a generator that yields every network read it needs (a
``Read``) and is sent the answer. ``alone`` answers each read as it comes, with exactly the call
plain code would make (a training episode: bit for bit the same run). ``in_lock_step`` runs many
episodes at once and answers their pending reads of one function in one call: during a test the
weights stand still, and a forward pass of fifty rows costs far less than fifty passes of one row
(a few rows' pass is mostly per-call overhead). Only the products' rounding differs: a BLAS sums a
batch's rows in another order than a single row's, so values agree to float32 rounding and an
episode's decisions agree unless two of its options were within that rounding of each other.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")


@dataclass(frozen=True)
class Read:
    """A row-wise network read: ``fn(*args, *fixed)``, where each of ``args`` is a scalar (one row)
    or a 1-D array (rows) and the answer has a row for each; ``fixed`` are arguments every
    batched read of ``fn`` must share."""

    fn: Callable[..., np.ndarray]
    args: tuple[Any, ...]
    fixed: tuple[Any, ...] = ()


Episode = Generator[Read, Any, T]


def answered(part: Episode[T] | T) -> Episode[T]:
    """``yield from answered(part)``: the reads and the value of a part written as a generator, or
    the part itself, a value that needed no read (a proposer or a low run may be either)."""
    if isinstance(part, Generator):
        return (yield from part)
    return part


def alone(episode: Episode[T]) -> T:
    """Run one episode, answering each read at once."""
    try:
        read = next(episode)
        while True:
            read = episode.send(read.fn(*read.args, *read.fixed))
    except StopIteration as end:
        return end.value


def in_lock_step(episodes: Sequence[Episode[T]]) -> list[T]:
    """Run every episode to its end, each round answering all pending reads of one function (and
    fixed arguments) in one call; returns the episodes' results in order."""
    results: list[Any] = [None] * len(episodes)
    pending: dict[int, Read] = {}

    def advance(i: int, answer: Any) -> None:
        try:
            pending[i] = episodes[i].send(answer)
        except StopIteration as end:
            results[i] = end.value

    for i in range(len(episodes)):
        advance(i, None)
    while pending:
        groups: dict[tuple, list[int]] = defaultdict(list)
        for i, read in pending.items():
            groups[(read.fn, read.fixed)].append(i)
        asked = pending
        pending = {}
        for (fn, fixed), members in groups.items():
            reads = [asked[i] for i in members]
            single = [np.ndim(r.args[0]) == 0 for r in reads]
            sizes = [1 if s else len(r.args[0]) for r, s in zip(reads, single)]
            args = [np.concatenate([np.atleast_1d(r.args[k]) for r in reads]) for k in range(len(reads[0].args))]
            rows = fn(*args, *fixed)
            ends = np.cumsum(sizes)
            for i, s, hi, n in zip(members, single, ends, sizes):
                advance(i, rows[hi - 1] if s else rows[hi - n : hi])
    return results
