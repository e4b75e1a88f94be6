"""Sources of per-frame depth ``D`` and explainability ``M_e`` (the Depth-CNN's role in the paper).

A source gives, for frame ``i`` and its working-resolution image ``(1, 3, H, W)``, a float32 planar
depth map in metres (0 = invalid) and optionally an explainability mask in [0, 1].  The pipeline
resizes a map of another resolution to the image's by nearest pixel centre
(:func:`docvo.data.resize.resize_nearest`).  Sources:

* :class:`GroundTruthDepth`: the sequence's exact depth and ground-truth explainable mask.
* :class:`NoisyGroundTruthDepth`: ground truth times ``(1 + scale_bias) * exp(sigma * n)`` with
  ``n ~ N(0, 1)`` i.i.d. per pixel (log-normal, so depth stays positive and 0 stays 0), drawn from
  ``numpy.random.default_rng([seed, i])``: the same frame always gets the same noise, in any order.
* :class:`DirectoryDepth`: one file a frame, in frame-number order: ``.npy`` float32 metres or
  16-bit ``.png`` millimetres (0 = invalid); a folder that states its unit in ``units.json`` (the
  ``depth/`` folder of a render written with ``--depth-format png16``: KITTI's 1/256 m, a copy of the
  folder included) is read in that unit, as is a ``depth/`` folder whose render's ``meta.json`` says
  ``png16``.
* :class:`NetworkDepth`: a hook for a depth network ``image -> depth`` or ``(depth, explainability)``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np
from numpy.typing import NDArray
from torch import Tensor

from docvo.data.frame_files import frame_files
from docvo.data.images import ImageFileError, read_depth_png
from docvo.data.sequence import Sequence
from docvo.errors import DataFormatError
from docvo.geometry.validation import MAP, check_depth, check_explainability


class DepthSourceError(DataFormatError):
    """A depth map that is missing, unreadable or malformed (a depth directory's file, the sequence's
    ground truth, a network's output); the message names the file or the frame."""


class DepthSource(Protocol):
    """Depth (and optional explainability) of frame ``i``; ``describe()`` for metadata."""

    def depth(self, i: int, image: Tensor) -> NDArray[np.float32]: ...

    def explainability(self, i: int, image: Tensor) -> NDArray[np.float32] | None: ...

    def describe(self) -> dict[str, Any]: ...


def _check_map(check: Callable[..., NDArray[np.float32]], x: Any, what: str) -> NDArray[np.float32]:
    """``x`` as a float32 ``(H, W)`` map passed by ``check`` (depth or explainability, the
    correction's own rules), or a :class:`DepthSourceError` with its message."""
    try:
        return check(what, np.asarray(x, dtype=np.float32), MAP)
    except ValueError as e:
        raise DepthSourceError(str(e)) from None


def _check_depth(d: Any, what: str) -> NDArray[np.float32]:
    return _check_map(check_depth, d, what)


class GroundTruthDepth:
    """The sequence's own depth maps and explainable masks."""

    def __init__(self, seq: Sequence) -> None:
        self.seq = seq

    def depth(self, i: int, image: Tensor | None = None) -> NDArray[np.float32]:
        d = self.seq.depth(i)
        if d is None:
            raise DepthSourceError(f"depth='gt' needs ground-truth depth, and frame {i} has none; use depth='dir:PATH'")
        return _check_depth(d, f"ground-truth depth of frame {i}")

    def explainability(self, i: int, image: Tensor | None = None) -> NDArray[np.float32] | None:
        m = self.seq.explainable_mask(i)
        return None if m is None else np.asarray(m, dtype=np.float32)

    def describe(self) -> dict[str, Any]:
        return {"source": "gt"}


class NoisyGroundTruthDepth(GroundTruthDepth):
    """Ground-truth depth with seeded log-normal multiplicative noise and an optional scale bias.

    Args:
        seq: the sequence.
        sigma: standard deviation of ``log`` depth noise per pixel (0.05: about 5 %).
        scale_bias: relative scale error of every map (0.1: 10 % too far).
        seed: noise seed.
    """

    def __init__(self, seq: Sequence, sigma: float = 0.05, scale_bias: float = 0.0, seed: int = 0) -> None:
        super().__init__(seq)
        if not (np.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"depth noise sigma must be >= 0, got {sigma}")
        if not (np.isfinite(scale_bias) and scale_bias > -1):
            raise ValueError(f"depth scale bias must be > -1, got {scale_bias}")
        self.sigma, self.scale_bias, self.seed = float(sigma), float(scale_bias), int(seed)

    def depth(self, i: int, image: Tensor | None = None) -> NDArray[np.float32]:
        d = super().depth(i)
        n = np.random.default_rng([self.seed, i]).standard_normal(d.shape)
        return (d * (1.0 + self.scale_bias) * np.exp(self.sigma * n)).astype(np.float32)

    def describe(self) -> dict[str, Any]:
        return {"source": "noisy", "sigma": self.sigma, "scale_bias": self.scale_bias, "seed": self.seed}


class DirectoryDepth:
    """Depth maps from ``directory``: ``.npy`` (float32 m) or 16-bit ``.png``, in frame-number order; PNG
    values are ``png_units_per_metre`` a metre (default: what the folder's ``units.json`` states, or
    256 for the ``depth/`` folder of a ``png16`` render by its ``meta.json``, else millimetres)."""

    def __init__(self, directory: str | Path, n_frames: int | None = None, png_units_per_metre: float | None = None) -> None:
        self.directory = Path(directory)
        if not self.directory.is_dir():
            raise FileNotFoundError(f"{self.directory}: no such depth directory")
        self.png_units_per_metre = png_units_per_metre or _stated_png_units(self.directory) or 1000.0
        self.files = frame_files(self.directory, (".npy", ".png"))   # by frame number, not as strings
        if not self.files:
            raise DepthSourceError(f"{self.directory}: no .npy or .png depth maps")
        if n_frames is not None and len(self.files) != n_frames:
            # maps pair with frames by position: one too many and every pair is off by one
            raise DepthSourceError(f"{self.directory}: {len(self.files)} depth maps for {n_frames} frames; "
                                   f"the folder must hold exactly one map per frame, named by frame number")

    def depth(self, i: int, image: Tensor | None = None) -> NDArray[np.float32]:
        path = self.files[i]
        if path.suffix.lower() == ".npy":
            try:
                d = np.load(path, allow_pickle=False)
            except Exception as e:  # numpy raises OSError, ValueError, EOFError, SyntaxError, TokenError, ... on a bad file
                raise DepthSourceError(f"{path}: cannot read depth map: {e}") from e
        else:
            try:
                d = read_depth_png(path, units_per_metre=self.png_units_per_metre)
            except ImageFileError as e:
                raise DepthSourceError(f"{e} (depth PNGs here are {self.png_units_per_metre:g} units a metre)") from None
        return _check_depth(d, str(path))

    def explainability(self, i: int, image: Tensor | None = None) -> None:
        return None

    def describe(self) -> dict[str, Any]:
        return {"source": "dir", "path": str(self.directory)}


#: A depth folder's statement of its PNG unit, ``{"units_per_metre": U, ...}``: written into a
#: ``png16`` render's ``depth/`` by ``sim.writer`` (its ``DEPTH_UNITS_FILE``), or by a user.
DEPTH_UNITS_FILE = "units.json"


def _stated_png_units(directory: Path) -> float | None:
    """The PNG unit ``directory`` states: its ``units.json``'s ``units_per_metre`` (a malformed one is
    a :class:`DepthSourceError` naming it), else 256 where it is the ``depth/`` folder of a render
    whose ``meta.json`` records ``depth_format: png16`` (KITTI's 1/256 m), else None."""
    sidecar = directory / DEPTH_UNITS_FILE
    if sidecar.is_file():
        try:
            units = json.loads(sidecar.read_text())["units_per_metre"]
        except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as e:
            raise DepthSourceError(f"{sidecar}: cannot read the depth unit ({type(e).__name__}: {e}); expected a JSON "
                                   f'object such as {{"units_per_metre": 256}}') from None
        if isinstance(units, bool) or not isinstance(units, (int, float)) or not 0 < units < float("inf"):
            raise DepthSourceError(f"{sidecar}: 'units_per_metre' must be a positive finite number, got {units!r:.80}")
        return float(units)
    meta = directory.parent / "meta.json"
    if directory.name != "depth" or not meta.is_file():
        return None
    try:
        fmt = json.loads(meta.read_text()).get("depth_format")
    except (OSError, ValueError, AttributeError):
        return None
    return 256.0 if fmt == "png16" else None


class NetworkDepth:
    """Hook for a depth network: ``network(image)`` on a ``(1, 3, H, W)`` float32 tensor in [0, 1]
    returns depth (``(H, W)`` or ``(1, 1, H, W)``, metres) or a pair ``(depth, explainability)``.

    The result of the last frame asked for is cached, so depth and explainability of one frame cost
    one forward pass.
    """

    def __init__(self, network: Callable[[Tensor], Any], name: str = "network") -> None:
        self.network, self.name = network, name
        self._last: tuple[int, NDArray[np.float32], NDArray[np.float32] | None] | None = None

    def _run(self, i: int, image: Tensor) -> tuple[NDArray[np.float32], NDArray[np.float32] | None]:
        if self._last is None or self._last[0] != i:
            out = self.network(image)
            depth, explain = out if isinstance(out, tuple) else (out, None)

            def to_numpy(x: Any) -> NDArray[np.float32]:
                x = x.detach().cpu().numpy() if isinstance(x, Tensor) else np.asarray(x)
                return np.asarray(x, dtype=np.float32).reshape(x.shape[-2:])

            d = _check_depth(to_numpy(depth), f"{self.name} depth of frame {i}")
            m = None if explain is None else _check_map(check_explainability, to_numpy(explain), f"{self.name} explainability of frame {i}")
            self._last = (i, d, m)
        return self._last[1], self._last[2]

    def depth(self, i: int, image: Tensor) -> NDArray[np.float32]:
        return self._run(i, image)[0]

    def explainability(self, i: int, image: Tensor) -> NDArray[np.float32] | None:
        return self._run(i, image)[1]

    def describe(self) -> dict[str, Any]:
        return {"source": "network", "name": self.name}


DEPTH_SPECS = "gt | noisy | dir:PATH"


def image_batch(image: NDArray) -> Tensor:
    """A sequence's ``(H, W, 3)`` image as the ``(1, 3, H, W)`` float32 tensor a depth source (and
    the correction) is given."""
    import torch

    return torch.from_numpy(np.ascontiguousarray(image, dtype=np.float32)).permute(2, 0, 1)[None]


def depth_source_from_spec(spec: str, seq: Sequence, sigma: float = 0.05, scale_bias: float = 0.0, seed: int = 0) -> DepthSource:
    """Build a source from its spec (``ExperimentSettings.depth``): ``gt``, ``noisy`` or ``dir:PATH``."""
    if spec == "gt":
        return GroundTruthDepth(seq)
    if spec == "noisy":
        return NoisyGroundTruthDepth(seq, sigma, scale_bias, seed)
    if spec.startswith("dir:"):
        return DirectoryDepth(spec[len("dir:"):], len(seq))
    raise ValueError(f"unknown depth source {spec!r}; choose {DEPTH_SPECS}")
