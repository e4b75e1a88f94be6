"""What a preset campaign runs: the scene template, the (scene, seed) cells, the trial counts, and
the perturbation grids the presets share (torch-free).

A *cell* is one (scene, seed): the scene is rendered with that seed and every random choice of the
cell (perturbation table, pose noise, depth noise) is drawn from it, so a cell's result depends on
its key and the settings only, never on which process computed it or when.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

from docvo.study.seeds import TUNING_SEEDS, stream_seed
from docvo.study.success import SuccessCriterion

#: Rotation-only (deg) and translation-only (m) perturbation magnitudes of the full basin table,
#: and its combined ``(deg, m)`` perturbations.
ROTATION_DEG = (0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0)
TRANSLATION_M = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5)
COMBINED = ((0.5, 0.05), (1.0, 0.1), (2.0, 0.2))


@dataclass(frozen=True)
class StudyScene:
    """The rendered sequence a study cell draws its problems from (``seed``: the cell's seed)."""

    scene: str = "street"
    frames: int = 8
    size: tuple[int, int] = (208, 64)
    seed: int = 0
    scene_params: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    pair_frames: tuple[int, ...] = (2, 5)

    @property
    def key(self) -> str:
        """The cell's name in outputs and on disk, e.g. ``street-seed3``."""
        return f"{self.scene}-seed{self.seed}"

    @property
    def stream_seed(self) -> int:
        """The seed the cell renders with and draws every noise from (:func:`docvo.study.seeds.stream_seed`)."""
        return stream_seed(self.scene, self.seed)


@dataclass(frozen=True)
class PresetSettings:
    """Size of a preset campaign (defaults keep every preset to minutes on two cores).

    ``scenes`` (``None``: the preset's own default, ``street`` for most) times ``seeds`` are the
    evaluation cells; ``tuning_seeds`` are the cells on which a preset that *chooses* a value
    (``lr``) chooses it, never evaluation seeds.  ``scene`` is the template of every cell (its
    ``scene`` and ``seed`` are replaced per cell).  ``sequence_frames`` is the length of the
    whole-sequence presets' runs; the pair presets use ``scene.frames`` frames and the pairs
    ``scene.pair_frames``.  ``methods`` are method specs (:mod:`docvo.vo.method_registry`: a
    built-in name or an import path ``package.module:Name`` / ``file.py:Name``) run as extra rows
    beside the preset's own, by the presets that take methods (``basin``, ``masks``, ``optimizers``).
    """

    scene: StudyScene = field(default_factory=StudyScene)
    scenes: tuple[str, ...] | None = None
    seeds: tuple[int, ...] = (0,)
    tuning_seeds: tuple[int, ...] = TUNING_SEEDS
    trials: int = 8
    criterion: SuccessCriterion = field(default_factory=SuccessCriterion)
    sequence_frames: int = 40
    methods: tuple[str, ...] = ()
    progress: bool = True

    def __post_init__(self) -> None:
        if not self.seeds:
            raise ValueError("PresetSettings.seeds: need at least one seed")
        if self.scenes is not None and not self.scenes:
            raise ValueError("PresetSettings.scenes: need at least one scene (or None for the preset's default)")
        for name in ("seeds", "tuning_seeds"):
            values = getattr(self, name)
            if len(set(values)) != len(values):
                raise ValueError(f"PresetSettings.{name} repeats a seed: {list(values)}")
        if self.trials < 1:
            raise ValueError(f"PresetSettings.trials must be >= 1, got {self.trials}")
        if isinstance(self.sequence_frames, bool) or not isinstance(self.sequence_frames, int) or self.sequence_frames < 1:
            raise ValueError(f"PresetSettings.sequence_frames must be an integer >= 1, got {self.sequence_frames!r}")
        if len(set(self.methods)) != len(self.methods) or not all(isinstance(m, str) and m for m in self.methods):
            raise ValueError(f"PresetSettings.methods must be distinct non-empty method specs, got {list(self.methods)}")

    def cells(self, default_scenes: tuple[str, ...], seeds: tuple[int, ...] | None = None) -> list[StudyScene]:
        """The cells ``scenes x seeds`` (scene-major, in the order given) as scenes of the template;
        the template's ``scene_params`` belong to the template's scene and go to its cells only."""
        return [replace(self.scene, scene=name, seed=seed, scene_params=self.scene.scene_params if name == self.scene.scene else {})
                for name in (self.scenes or default_scenes) for seed in (self.seeds if seeds is None else seeds)]


def render_study_sequence(s: StudyScene) -> Any:
    """Render ``s`` into memory (a ``sim.sequence`` sequence; ``sim`` is imported only here)."""
    from sim.sequence import generate_sequence

    return generate_sequence(s.scene, s.frames, s.size, seed=s.stream_seed, scene_params=s.scene_params or None, progress=False, **s.options)


def settings_record(s: PresetSettings) -> dict[str, Any]:
    """``s`` as written into a preset's JSON (sizes and seed sets as lists, no progress flag)."""
    d = asdict(s)
    d["scene"]["size"] = list(s.scene.size)
    d["scene"]["pair_frames"] = list(s.scene.pair_frames)
    d.pop("progress")
    for name in ("scenes", "seeds", "tuning_seeds", "methods"):
        d[name] = None if d[name] is None else list(d[name])
    return d
