"""Hypothesis strategies over *rendered* correction problems, with their exact ground truth.

    from hypothesis import given
    from docvo.testing.rendered import rendered_pairs

    @given(problem=rendered_pairs(scene="street"))
    def test_my_method_is_not_worse_than_its_start(problem):
        result = my_method(problem.input)
        ...

A drawn :class:`RenderedPair` is one frame pair ``(i-1, i)`` of a rendered sequence (scene or
variant, seed, size), a perturbation ``T_init = T_gt @ exp(delta)`` of its true relative pose, and
the problem in the method interface's form (:class:`docvo.correction.method_interface.PairInput`).  Each
distinct sequence is rendered **once** and cached on disk (``$DOCVO_RENDER_CACHE``, default
``~/.cache/docvo/rendered``; written atomically), so a property test with 50 examples renders each
of its few sequences once, and later runs none.  Rendering needs off-screen OpenGL (``sim.gl``);
the pytest plugin (:mod:`docvo.testing.pytest_plugin`) skips with the reason where there is none.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch
from hypothesis import strategies as st

from docvo.correction.method_interface import PairInput
from docvo.geometry.se3 import pose_exp
from docvo.study.cases import PairCase, pair_from_sequence

CACHE_ENV = "DOCVO_RENDER_CACHE"
#: Bumped when the cached arrays change meaning.
CACHE_FORMAT = 1


def cache_dir() -> Path:
    """Where rendered sequences are cached."""
    return Path(os.environ.get(CACHE_ENV) or Path.home() / ".cache" / "docvo" / "rendered")


class CachedSequence:
    """The parts of a rendered sequence a problem needs: images, exact depth, explainable masks,
    ``K`` and poses (as :class:`sim.dataset.InMemorySequence` names them)."""

    def __init__(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        self._a, self.meta = arrays, meta
        self.K = arrays["K"]
        self.poses = arrays["poses"]
        self.size = tuple(int(v) for v in arrays["size"])

    def __len__(self) -> int:
        return len(self.poses)

    def image(self, i: int) -> np.ndarray:
        """(H, W, 3) float32 RGB in [0, 1] (stored as the renderer's uint8)."""
        return self._a["images"][i].astype(np.float32) / np.float32(255)

    def depth(self, i: int) -> np.ndarray:
        return self._a["depths"][i]

    def explainable_mask(self, i: int) -> np.ndarray:
        return self._a["explainable"][i]


def _key(scene: str, seed: int, frames: int, size: tuple[int, int]) -> str:
    from docvo.study.import_closure import closure_digest

    text = json.dumps([CACHE_FORMAT, scene, seed, frames, list(size), closure_digest("sim.sequence")])
    return f"{scene}-seed{seed}-{frames}f-{size[0]}x{size[1]}-" + hashlib.sha256(text.encode()).hexdigest()[:12]


@lru_cache(maxsize=32)
def rendered_sequence(scene: str, seed: int, frames: int = 6, size: tuple[int, int] = (208, 64)) -> CachedSequence:
    """The sequence ``scene`` (a scene or variant name) rendered with ``seed``, from the disk cache
    when an earlier call rendered it with the same code (the key includes the renderer's code digest)."""
    path = cache_dir() / f"{_key(scene, seed, frames, tuple(size))}.npz"
    if path.is_file():
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        return CachedSequence(arrays, json.loads(str(arrays.pop("meta"))))
    from sim.sequence import generate_sequence

    seq = generate_sequence(scene, frames, tuple(size), seed=seed, baseline=None, progress=False)
    arrays = {"images": np.stack([np.asarray(seq.images_uint8[i]) for i in range(frames)]), "depths": np.stack([seq.depth(i) for i in range(frames)]),
              "explainable": np.stack([seq.explainable_mask(i) for i in range(frames)]), "K": np.asarray(seq.K),
              "poses": np.asarray(seq.poses), "size": np.asarray(seq.size)}
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"scene": scene, "seed": seed, "frames": frames, "size": list(size)}
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, meta=np.asarray(json.dumps(meta)), **arrays)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return CachedSequence(arrays, meta)


@dataclass(frozen=True)
class RenderedPair:
    """One drawn problem: ``problem`` (images, exact depth, ``K``, ``T_gt``), the perturbation
    ``delta`` (``(6,)``: rotation vector in rad, translation in m, applied as ``T_gt @ exp(delta)``)
    and where it comes from."""

    scene: str
    seed: int
    frame: int
    problem: PairCase
    delta: tuple[float, ...]

    @property
    def T_init(self) -> torch.Tensor:
        """``(1, 4, 4)`` the perturbed start."""
        xi = torch.tensor(self.delta, dtype=torch.float64)
        return (self.problem.T_gt.double() @ pose_exp(xi[None])[0])[None].float()

    @property
    def rotation_deg(self) -> float:
        return float(np.degrees(np.linalg.norm(self.delta[:3])))

    @property
    def translation_m(self) -> float:
        return float(np.linalg.norm(self.delta[3:]))

    def input(self, T_init: torch.Tensor | None = None) -> PairInput:
        """The method-interface input, from ``T_init`` (default: the perturbed start)."""
        return self.problem.method_input(self.T_init if T_init is None else T_init)

    def __repr__(self) -> str:
        return (f"RenderedPair(scene={self.scene!r}, seed={self.seed}, frame={self.frame}, "
                f"rotation={self.rotation_deg:.3f} deg, translation={100 * self.translation_m:.2f} cm, delta={self.delta})")

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:   # what hypothesis prints for a falsifying example
        printer.text(repr(self))


def _unit(draw: Any) -> np.ndarray:
    v = np.array([draw(st.floats(-1, 1, allow_subnormal=False)) for _ in range(3)])
    n = np.linalg.norm(v)
    return v / n if n > 1e-3 else np.array([1.0, 0.0, 0.0])


@st.composite
def rendered_pairs(draw: Any, scene: str = "street", seeds: Sequence[int] = (5, 6), frames: Sequence[int] = (2, 3, 4),
                   size: tuple[int, int] = (208, 64), rotation_deg: tuple[float, float] = (0.0, 0.5),
                   translation_m: tuple[float, float] = (0.0, 0.01), explain: str = "gt") -> RenderedPair:
    """A :class:`RenderedPair` of ``scene`` with a seed from ``seeds``, a frame from ``frames`` and a
    perturbation of rotation and translation size drawn uniformly from the given ranges, in a drawn
    direction.  Keep ``seeds`` short: each distinct seed is one rendering."""
    seed = draw(st.sampled_from(list(seeds)))
    frame = draw(st.sampled_from(list(frames)))
    seq = rendered_sequence(scene, int(seed), max(frames) + 1, tuple(size))
    problem = pair_from_sequence(seq, frame, explain=explain)  # type: ignore[arg-type]
    rot = np.radians(draw(st.floats(*rotation_deg))) * _unit(draw)
    trans = draw(st.floats(*translation_m)) * _unit(draw)
    return RenderedPair(scene, int(seed), frame, problem, tuple(float(v) for v in np.concatenate([rot, trans])))
