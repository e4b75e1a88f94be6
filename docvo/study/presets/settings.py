"""Scene and size of a preset run, and the perturbation grids the presets share (torch-free)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from docvo.study.success import SuccessCriterion

#: Rotation-only (deg) and translation-only (m) perturbation magnitudes of the full basin table,
#: and its combined ``(deg, m)`` perturbations.
ROTATION_DEG = (0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0)
TRANSLATION_M = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5)
COMBINED = ((0.5, 0.05), (1.0, 0.1), (2.0, 0.2))


@dataclass(frozen=True)
class StudyScene:
    """The rendered sequence a study draws its problems from."""

    scene: str = "street"
    frames: int = 8
    size: tuple[int, int] = (208, 64)
    seed: int = 0
    scene_params: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    pair_frames: tuple[int, ...] = (2, 5)


@dataclass(frozen=True)
class PresetSettings:
    """Size of a preset run (defaults keep every preset to minutes on two cores).

    ``sequence_frames`` is the length of the ablation's whole-sequence runs; the other presets use
    ``scene.frames`` frames and the pairs ``scene.pair_frames``.
    """

    scene: StudyScene = field(default_factory=StudyScene)
    trials: int = 8
    seed: int = 0
    criterion: SuccessCriterion = field(default_factory=SuccessCriterion)
    sequence_frames: int = 40
    progress: bool = True


def render_study_sequence(s: StudyScene) -> Any:
    """Render ``s`` into memory (a ``sim.sequence`` sequence; ``sim`` is imported only here)."""
    from sim.sequence import generate_sequence

    return generate_sequence(s.scene, s.frames, s.size, seed=s.seed, scene_params=s.scene_params or None, progress=False, **s.options)


def settings_record(s: PresetSettings) -> dict[str, Any]:
    """``s`` as written into a preset's JSON (the size as a list)."""
    d = asdict(s)
    d["scene"]["size"] = list(s.scene.size)
    return d
