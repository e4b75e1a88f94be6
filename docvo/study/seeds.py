"""Seed sets of a campaign, and the split of seeds into tuning and held-out sets.

A value a study chooses (the default learning rate first) is chosen on :data:`TUNING_SEEDS` and
reported on held-out seeds; :func:`check_split` refuses a split whose tuning set overlaps the
held-out set or uses a :data:`RESERVED_SEEDS` seed (the demo's evaluation scene, the shipped
networks' training and validation scenes: see the Makefile's ``checkpoint`` target and
``docvo/cli/demo.py``).
"""

from __future__ import annotations

import re
from numbers import Integral
from collections.abc import Iterable, Sequence

#: Seeds with a fixed role elsewhere in docvo, which tuning must not touch.
RESERVED_SEEDS: dict[int, str] = {
    0: "the demo's scene (street seed 0)",
    1: "training data of the shipped networks",
    2: "training data of the shipped networks",
    3: "training data of the shipped networks",
    4: "validation data of the shipped networks",
}

#: Where values are tuned: far from the evaluation seeds (0-15 and the like), so that a held-out
#: range written as "0-N" never meets them by accident.
TUNING_SEEDS: tuple[int, ...] = (100, 101, 102, 103)

#: The most seeds one range token may name (a mistyped "0-1000000000" fails instead of hanging).
MAX_RANGE = 100_000

_FORMS = "accepted forms: '7', '0-15', '0,3,5', or several such tokens ('0-3' '8')"
_INT = re.compile(r"[0-9]+")
_RANGE = re.compile(r"([0-9]+)-([0-9]+)")
_NEGATIVE = re.compile(r"-[0-9]+")


def _token_seeds(token: str) -> range:
    """The seeds of one comma-free token: ``"7"`` or ``"0-15"`` (inclusive)."""
    t = token.strip()
    if _INT.fullmatch(t):
        return range(int(t), int(t) + 1)
    m = _RANGE.fullmatch(t)
    if m:
        first, last = int(m[1]), int(m[2])
        if last < first:
            raise ValueError(f"seed range {token!r} is reversed; write it as '{last}-{first}'")
        if last - first + 1 > MAX_RANGE:
            raise ValueError(f"seed range {token!r} names more than {MAX_RANGE} seeds")
        return range(first, last + 1)
    if _NEGATIVE.fullmatch(t):
        raise ValueError(f"seeds are non-negative integers, got {token!r}")
    raise ValueError(f"cannot read seeds from {token!r}; {_FORMS}")


def parse_seeds(items: str | int | Sequence[str | int]) -> tuple[int, ...]:
    """The seeds named by ``items`` (``"0-15"``, ``"0,3,5"``, ``"7"``, or a list of such strings or
    of ints), in the order given; a repeated seed, a negative seed, a reversed range or an
    unreadable token is a ValueError quoting it."""
    tokens: list[str | int] = [items] if isinstance(items, (str, Integral)) else list(items)
    seeds: list[int] = []
    seen: set[int] = set()
    for item in tokens:
        if isinstance(item, bool):
            raise ValueError(f"cannot read seeds from {item!r}; {_FORMS}")
        if isinstance(item, Integral):
            if item < 0:
                raise ValueError(f"seeds are non-negative integers, got {item}")
            parts: Iterable[int] = (int(item),)
        elif isinstance(item, str):
            parts = (s for piece in item.split(",") for s in _token_seeds(piece))
        else:
            raise ValueError(f"cannot read seeds from {item!r}; {_FORMS}")
        for s in parts:
            if s in seen:
                raise ValueError(f"seed {s} is given twice (in {item!r})")
            seen.add(s)
            seeds.append(s)
    if not seeds:
        raise ValueError(f"no seeds given; {_FORMS}")
    return tuple(seeds)


def check_split(tuning: Iterable[int], held_out: Iterable[int]) -> None:
    """Refuse (ValueError) an empty tuning set, a tuning seed in :data:`RESERVED_SEEDS` (naming it
    and its role), or tuning and held-out sets that share seeds (naming them)."""
    tune, held = tuple(tuning), tuple(held_out)
    for s in tune + held:
        if isinstance(s, bool) or not isinstance(s, Integral) or s < 0:
            raise ValueError(f"seeds are non-negative integers, got {s!r}")
    if not tune:
        raise ValueError("the tuning seed set is empty; a chosen value needs tuning seeds")
    reserved = [s for s in tune if s in RESERVED_SEEDS]
    if reserved:
        why = "; ".join(f"seed {s} is {RESERVED_SEEDS[s]}" for s in reserved)
        raise ValueError(f"tuning seeds must not be reserved: {why}")
    shared = sorted(set(tune) & set(held))
    if shared:
        raise ValueError(f"tuning and held-out seeds overlap: {', '.join(map(str, shared))}")
