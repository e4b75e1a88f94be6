"""Seed sets of a campaign: reserved, tuning and confirmatory seeds, and the seed a cell draws from.

Three roles, kept apart:

- :data:`RESERVED_SEEDS` (0-4): the demo's evaluation scene and the shipped networks' training and
  validation scenes (see the Makefile's ``checkpoint`` target and ``docvo/cli/demo.py``);
- :data:`TUNING_SEEDS` (100-103 by default): where a study *chooses* a value (the default learning
  rate first) or a threshold is set; exploration and pilot runs use seeds below
  :data:`CONFIRMATORY_FIRST` too;
- the **confirmatory range**, seeds :data:`CONFIRMATORY_FIRST` (1000) and up: the seeds verdicts are
  judged on.  No exploration, tuning, threshold choice, network training or demo has used them;
  :func:`check_split` refuses them as tuning seeds, and a report calls its verdicts confirmatory only
  when every judged cell lies in this range (:func:`is_confirmatory`).

A cell ``(scene, seed)`` renders its scene and draws every noise from :func:`stream_seed`: the seed
itself for a plain scene (so ``docvo render --scene street --seed N`` renders cell
``street-seedN``), a seed mixed with the variant's name for a variant (``sim.variants``), so that the
variants' replications are independent of one another and of the plain scene's instead of sharing
its trajectory and pose noise.
"""

from __future__ import annotations

import hashlib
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

#: The first seed of the confirmatory range (every seed from it on).
CONFIRMATORY_FIRST = 1000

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


def is_confirmatory(seeds: Iterable[int]) -> bool:
    """True when every seed lies in the confirmatory range (:data:`CONFIRMATORY_FIRST` and up) and
    there is at least one."""
    seeds = tuple(seeds)
    return bool(seeds) and all(s >= CONFIRMATORY_FIRST for s in seeds)


def stream_seed(scene: str, seed: int) -> int:
    """The seed cell ``(scene, seed)`` renders with and draws its noise from: ``seed`` for a plain
    scene, for a variant the first 31 bits of ``sha256("VARIANT/SEED")`` (independent replications
    per variant, the same number on every machine).

    >>> stream_seed("street", 1000)
    1000
    >>> stream_seed("street-occluders", 1000) != stream_seed("street-traffic", 1000)
    True
    """
    from sim.variants import is_variant  # sim is imported only where a scene name is read

    if not is_variant(scene):
        return seed
    digest = hashlib.sha256(f"{scene}/{seed}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFF_FFFF


def check_split(tuning: Iterable[int], held_out: Iterable[int]) -> None:
    """Refuse (ValueError) an empty tuning set, a tuning seed in :data:`RESERVED_SEEDS` (naming it
    and its role) or in the confirmatory range, or tuning and held-out sets that share seeds
    (naming them)."""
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
    confirmatory = [s for s in tune if s >= CONFIRMATORY_FIRST]
    if confirmatory:
        raise ValueError(f"tuning seeds must lie below the confirmatory range ({CONFIRMATORY_FIRST} and up), which "
                         f"nothing may tune on; got {', '.join(map(str, confirmatory))} (the default tuning seeds are "
                         f"{TUNING_SEEDS[0]}-{TUNING_SEEDS[-1]})")
    shared = sorted(set(tune) & set(held))
    if shared:
        raise ValueError(f"tuning and held-out seeds overlap: {', '.join(map(str, shared))}")
