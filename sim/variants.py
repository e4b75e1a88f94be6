"""Named scene variants: a registered scene with parameters and rendering options that switch on one
phenomenon the DOC masks are meant for, at the distances where the paper's masks act.

    >>> from sim.variants import list_variants, resolve
    >>> list_variants()
    ['street-busy', 'street-exposure', 'street-glossy', 'street-occluders', 'street-traffic']
    >>> resolve("street-occluders", {}, {})[0]
    'street'

A variant's name can stand wherever a scene name is accepted (``generate_sequence``,
``render_to_directory``, ``docvo render --scene``, ``docvo study --scene``); parameters and options
given explicitly override the variant's.  Each phenomenon has its own switch, so a study can tell
which one moves a result; ``street-busy`` combines the geometric ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Variant:
    """A scene with parameter and option overrides.

    Attributes:
        name: the variant's name (``<scene>-<phenomenon>``).
        scene: the registered scene it changes.
        params: scene-parameter overrides (the scene's parameter dataclass documents each one).
        options: sequence-option overrides (``sim.sequence.SequenceOptions`` / ``sim.nuisance.Nuisance`` fields).
        description: what is switched on, in one line.
    """

    name: str
    scene: str
    params: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    description: str = ""


_OCCLUDERS = {"near_occluder_spacing": 2.0, "parked_car_prob": 0.9, "parked_van_share": 0.5}
_TRAFFIC = {"n_moving_cars": 4, "n_overtaking_cars": 3, "crossing_spacing": 8.0}

VARIANTS: dict[str, Variant] = {v.name: v for v in (
    Variant("street-occluders", "street", dict(_OCCLUDERS),
            description="posts 1.5-2 m from the camera's path in front of parked cars and vans (2.2-4 m), poles and small trees at 4.3-5 m"),
    Variant("street-traffic", "street", dict(_TRAFFIC),
            description="cars overtaking 3.5 m to the left, oncoming cars, pedestrians and cyclists crossing 12-20 m ahead"),
    Variant("street-glossy", "street", {"parked_car_prob": 0.85}, {"shading": "specular"},
            description="lit shading with specular car bodies (and more parked cars)"),
    Variant("street-exposure", "street", {}, {"exposure_std": 0.05},
            description="per-frame exposure change: log-gain std 0.05"),
    Variant("street-busy", "street", {**_OCCLUDERS, **_TRAFFIC},
            description="street-occluders and street-traffic together"),
)}


def list_variants() -> list[str]:
    """Names of the variants, sorted."""
    return sorted(VARIANTS)


def is_variant(name: str) -> bool:
    return name in VARIANTS


def resolve(name: str, params: dict[str, Any] | None, options: dict[str, Any] | None) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """``(scene, params, options)`` for a scene or variant ``name``: a variant's overrides under the
    explicit ``params`` and ``options``; a scene name passes through unchanged."""
    params, options = dict(params or {}), dict(options or {})
    if name not in VARIANTS:
        return name, params, options
    v = VARIANTS[name]
    return v.scene, {**v.params, **params}, {**v.options, **options}
