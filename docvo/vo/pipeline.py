"""Visual odometry over a sequence: initial relative poses, optionally refined by DOC or DOC+, chained.

Methods (:data:`docvo.vo.default_rows.METHODS` names the built-in rows):

* ``none``: the initial relative poses as they come (the noisy-initialisation / Pose-CNN baseline).
* ``doc``: every pair ``(i-1, i)`` refined by :func:`docvo.correction.refine.refine_pair`
  (:class:`docvo.correction.doc_methods.DOCMethod`).
* ``doc+``: the first pair by DOC (there is no ``i-2``), then for every ``i >= 2`` the triplet
  ``(i-2, i-1, i)`` by :func:`docvo.correction.refine.refine_triplet`, whose previous pose is the one already
  refined at ``i-1``; its re-refined value replaces it in the trajectory (docs/CONVENTIONS.md)
  (:class:`docvo.correction.doc_methods.DOCPlusMethod`).
* any other method of the interface (:mod:`docvo.correction.method_interface`), by name or import path,
  exactly as DOC and DOC+: there is no private path for the built-ins.

Poses chain as ``T_w_cur = T_w_prev @ T_prev_cur`` from ``T_w_0 = I`` (the estimate's world frame is
the first camera frame).  Every pose is finite: where a method cannot improve on its initial pose
it says so (``fell_back``) and the run keeps the pose source's own float64 matrix, bit for bit
(:func:`docvo.correction.method_interface.keep_initial`, the one place of that rule).  The
correction runs in float32 on the working-resolution images; DOC and DOC+ return float64 matrices
(``pose_exp`` of the refined pose vector) for chaining, so every written pose is rigid to float64
precision.  Each pose is checked where it enters: from the pose source (:func:`_initial_pose`), by
the correction's own argument checks, and from the method (``check_result``), by docvo's one
rigidity rule (:mod:`docvo.geometry.rigidity`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor
from tqdm import tqdm

from docvo.correction.config import DOCConfig
from docvo.correction.error_maps import ErrorMaps, error_maps
from docvo.correction.method_interface import (
    MethodError,
    MethodResult,
    PairInput,
    PoseCorrectionMethod,
    TripletInput,
    call_method,
    check_method,
    check_result,
    keep_initial,
)
from docvo.data.resize import at_resolution, resize_nearest
from docvo.data.sequence import Sequence, check_frame_image
from docvo.geometry.trajectory import check_poses
from docvo.geometry.validation import MAP, check_depth, check_explainability, check_intrinsics
from docvo.vo.depth_sources import DepthSource, image_batch
from docvo.vo.method_registry import make_method
from docvo.vo.pose_sources import PoseSource

#: Called with the poses ``T_e_c (k, 4, 4)`` of the frames done so far (see :func:`run_sequence`).
Checkpoint = Callable[[NDArray[np.float64]], None]


@dataclass
class RunResult:
    """One method's run over ``N`` frames.

    Attributes:
        method: ``none`` or the method's name (``doc``, ``doc+``, a plug-in's ``name``).
        poses: ``(N, 4, 4)`` estimated ``T_e_c``, ``T_e_c0 = I``.
        relative_initial: ``(N-1, 4, 4)`` initial ``T_{i-1<-i}`` from the pose source.
        relative: ``(N-1, 4, 4)`` final ``T_{i-1<-i}`` (DOC+: after its re-refinement).
        loss_initial, loss_final: ``(N-1,)`` energy the method minimised at frame ``i`` (pair energy
            for DOC, triplet energy for DOC+ from ``i = 2``), at the start and at the result; NaN
            for ``none`` and for a method that reports none (``MethodResult.loss_initial``/``loss``).
        fell_back: ``(N-1,)`` the correction kept the initial pose at frame ``i``.
        seconds: wall time of the frame loop.
        K, size: working intrinsics and ``(W, H)``.
        samples: error maps of the sample frames (DOC and DOC+ only).
    """

    method: str
    poses: NDArray[np.float64]
    relative_initial: NDArray[np.float64]
    relative: NDArray[np.float64]
    loss_initial: NDArray[np.float64]
    loss_final: NDArray[np.float64]
    fell_back: NDArray[np.bool_]
    seconds: float
    K: NDArray[np.float64]
    size: tuple[int, int]
    samples: list[ErrorMaps] = field(default_factory=list)

    @property
    def fps(self) -> float:
        """Frames (pairs) processed per second."""
        return len(self.relative) / self.seconds if self.seconds > 0 else float("inf")


@dataclass(frozen=True)
class _Frame:
    image: Tensor  # (1, 3, H, W) float32
    depth: Tensor | None  # (1, 1, H, W)
    explain: Tensor | None  # (1, 1, H, W)


class _FrameCache:
    """Loads frames at the working resolution, keeping the last three (DOC+ needs ``i-2 .. i``)."""

    def __init__(self, seq: Sequence, depth_source: DepthSource | None, explainability: bool) -> None:
        self.seq, self.depth_source, self.explainability = seq, depth_source, explainability
        self._frames: dict[int, _Frame] = {}

    def __getitem__(self, i: int) -> _Frame:
        if i not in self._frames:
            # Every frame is checked here, with its index in the message, so a bad frame is named as
            # such instead of surfacing as "image_cur" / "depth_prev" from the correction.
            size = tuple(self.seq.size)
            img = check_frame_image(self.seq.image(i), size, f"image of frame {i}")
            image = image_batch(img)
            depth = explain = None
            if self.depth_source is not None:
                d = check_depth(f"depth of frame {i}", np.asarray(self.depth_source.depth(i, image), dtype=np.float32), MAP)
                d = resize_nearest(d, size)
                depth = torch.from_numpy(np.ascontiguousarray(d, dtype=np.float32))[None, None]
                m = self.depth_source.explainability(i, image) if self.explainability else None
                if m is not None:
                    m = check_explainability(f"explainability of frame {i}", np.asarray(m, dtype=np.float32), MAP)
                    m = resize_nearest(m, size)
                    explain = torch.from_numpy(np.ascontiguousarray(m, dtype=np.float32))[None, None]
            self._frames = {k: v for k, v in self._frames.items() if k >= i - 2}
            self._frames[i] = _Frame(image, depth, explain)
        return self._frames[i]


def _initial_pose(pose_source: PoseSource, i: int, prev: _Frame, cur: _Frame) -> NDArray[np.float64]:
    """``T_{i-1<-i}`` from the pose source, checked once here, where it enters the run: a finite
    rigid ``(4, 4)`` transform."""
    T = np.asarray(pose_source.relative_pose(i, prev.image, cur.image), dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"initial pose of frame {i}: expected a (4, 4) transform, got shape {T.shape}")
    return check_poses(T[None], f"initial pose of frame {i}")[0]


def _call_method(method: PoseCorrectionMethod, x: PairInput | TripletInput, where: str) -> MethodResult:
    """``method(x)`` by :func:`~docvo.correction.method_interface.call_method` (the method cannot
    change the cached frames or ``K`` of the frames after it): a method that raises, breaks the
    interface or returns a non-finite or non-rigid pose stops the run with a :class:`MethodError`
    naming it and the frame."""
    try:
        result, ok = call_method(method, x, where)
    except MethodError:
        raise
    except Exception as e:
        raise MethodError(f"method {method.name!r} raised{where}: {type(e).__name__}: {e}") from e
    if not bool(ok[0]):
        raise MethodError(f"method {method.name!r} returned a non-finite or non-rigid pose{where}")
    if result.T_pp_prev is not None:
        _, ok_prev = check_result(method.name, MethodResult(T=result.T_pp_prev), 1, where + " (previous pose)")
        if not bool(ok_prev[0]):
            raise MethodError(f"method {method.name!r} returned a non-finite or non-rigid previous pose{where}")
    return result


@dataclass(frozen=True)
class _FrameCorrection:
    """What a method made of frame ``i``.

    Attributes:
        T_prev_cur: ``(4, 4)`` float64 final ``T_{i-1<-i}`` (the caller's own matrix where ``kept``).
        T_pp_prev: ``(4, 4)`` float64 re-refined ``T_{i-2<-i-1}`` of a triplet method, or None
            (the previous pose stays).
        kept: the method kept its initial pose (``fell_back``), or had nothing to run on.
        loss_initial, loss: the method's objective at the start and at the result, NaN where not
            reported (and ``loss = loss_initial`` where kept).
    """

    T_prev_cur: NDArray[np.float64]
    T_pp_prev: NDArray[np.float64] | None
    kept: bool
    loss_initial: float
    loss: float


def _correct_frame(method: PoseCorrectionMethod, frames: _FrameCache, i: int, K: torch.Tensor,
                   T_init: NDArray[np.float64], T_pp_prev: NDArray[np.float64] | None) -> _FrameCorrection:
    """Frame ``i`` by ``method`` from its initial ``T_init = T_{i-1<-i}``: the pair ``(i-1, i)``, or
    for a triplet method the triplet ``(i-2, i-1, i)`` with ``T_pp_prev``, the previous frame's final
    pose (None at ``i = 1``), which it may re-refine.  A triplet method's first frame goes to its
    ``first_pair`` method, or keeps its initial pose.  Where the method falls back, the result holds
    the caller's own float64 matrices exactly (:func:`~docvo.correction.method_interface.keep_initial`)."""
    prev, cur = frames[i - 1], frames[i]
    where = f" at frame {i}"
    if method.kind == "triplet" and i == 1:
        method = getattr(method, "first_pair", None)
        if method is None:
            return _FrameCorrection(T_init, None, True, float("nan"), float("nan"))
    T0 = torch.from_numpy(T_init)[None]
    if method.kind == "pair":
        x: PairInput | TripletInput = PairInput(prev.image, cur.image, prev.depth, cur.depth, K, T0.to(torch.float32),
                                                prev.explain, cur.explain)
        T_pp0 = None
    else:
        pp = frames[i - 2]
        T_pp0 = torch.from_numpy(T_pp_prev)[None]
        x = TripletInput((pp.image, prev.image, cur.image), (pp.depth, prev.depth, cur.depth), K, T_pp0.to(torch.float32),
                         T0.to(torch.float32), (pp.explain, prev.explain, cur.explain))
    r = keep_initial(_call_method(method, x, where), T0, T_pp0)
    value = lambda t: float(t.reshape(-1)[0]) if t is not None else float("nan")  # noqa: E731
    loss0 = value(r.loss_initial)
    kept = r.fell_back is not None and bool(r.fell_back.reshape(-1)[0])
    pose = lambda t: t[0].detach().double().numpy()  # noqa: E731
    if kept:
        return _FrameCorrection(pose(r.T), None, True, loss0, loss0)
    return _FrameCorrection(pose(r.T), None if r.T_pp_prev is None else pose(r.T_pp_prev), False, loss0, value(r.loss))


def run_sequence(
    seq: Sequence,
    method: str | PoseCorrectionMethod,
    depth_source: DepthSource | None,
    pose_source: PoseSource,
    config: DOCConfig = DOCConfig(),
    *,
    n_frames: int | None = None,
    working_size: tuple[int, int] | None = None,
    sample_frames: Iterable[int] = (),
    checkpoint: Checkpoint | None = None,
    checkpoint_every: int = 10,
    progress: bool = True,
) -> RunResult:
    """Run ``method`` over the first ``n_frames`` frames of ``seq`` (all by default).

    Args:
        seq: the sequence (only images are needed for ``none``; depth comes from ``depth_source``).
        method: ``"none"``, ``"doc"``, ``"doc+"``, another method spec
            (:func:`docvo.vo.method_registry.make_method`: a built-in name or an import path) or a
            method object (:mod:`docvo.correction.method_interface`).  A triplet method keeps frame 1's
            initial pose and refines from the second triplet on.
        depth_source: depth and explainability; may be None for ``none``.
        pose_source: initial relative poses.
        config: correction settings (``config.explainability_mask`` decides whether the depth
            source's explainability is used).
        working_size: ``(W, H)`` to resize images (and depth, masks, ``K``) to, or None.
        sample_frames: frames ``i >= 1`` whose forward error maps are recorded before and after
            correction (:mod:`docvo.correction.error_maps`).
        checkpoint: called with the poses done so far every ``checkpoint_every`` frames, at the end,
            and, when the run raises (or is interrupted), with what was done before re-raising.
        progress: show a tqdm bar (frames/s).
    """
    # "none" is no correction; every other method, DOC and DOC+ included, runs through the interface
    method_obj = None if method == "none" else check_method(method) if not isinstance(method, str) else make_method(method, config)
    if method != "none" and depth_source is None:
        raise ValueError(f"method {method!r} needs a depth source")
    if checkpoint_every < 1:
        raise ValueError(f"checkpoint_every must be >= 1, got {checkpoint_every}")
    seq = at_resolution(seq, working_size)
    N = len(seq) if n_frames is None else int(n_frames)
    if not 2 <= N <= len(seq):
        raise ValueError(f"need 2 <= frames <= {len(seq)} (the sequence length), got {N}")
    frames = _FrameCache(seq, depth_source if method != "none" else None, config.explainability_mask)
    # what every method is handed is checked here, so that bad input is docvo's error, not the method's
    K = check_intrinsics("the sequence's K", torch.as_tensor(np.asarray(seq.K), dtype=torch.float32), 1)[0]
    samples_wanted = set(sample_frames) if method != "none" else set()

    poses = np.tile(np.eye(4), (N, 1, 1))
    rel_init = np.tile(np.eye(4), (N - 1, 1, 1))
    rel = rel_init.copy()
    loss0 = np.full(N - 1, np.nan)
    loss1 = np.full(N - 1, np.nan)
    fell_back = np.zeros(N - 1, dtype=bool)
    samples: list[ErrorMaps] = []
    done = 1  # frames whose pose is final in ``poses[:done]`` (frame 0 = identity)
    written = 0
    start = time.perf_counter()
    bar = tqdm(range(1, N), desc="none" if method_obj is None else method_obj.name, unit="frame", disable=None if progress else True, leave=False, dynamic_ncols=True)
    try:
        for i in bar:
            prev, cur = frames[i - 1], frames[i]
            rel_init[i - 1] = _initial_pose(pose_source, i, prev, cur)
            if method_obj is None:
                rel[i - 1] = rel_init[i - 1]
            else:
                c = _correct_frame(method_obj, frames, i, K, rel_init[i - 1], rel[i - 2] if i >= 2 else None)
                rel[i - 1], fell_back[i - 1], loss0[i - 1], loss1[i - 1] = c.T_prev_cur, c.kept, c.loss_initial, c.loss
                if c.T_pp_prev is not None:  # a triplet method moved the previous pose: it moves in the chain too
                    rel[i - 2] = c.T_pp_prev
                    poses[i - 1] = poses[i - 2] @ rel[i - 2]
            poses[i] = poses[i - 1] @ rel[i - 1]
            done = i + 1
            if i in samples_wanted:
                T0 = torch.from_numpy(rel_init[i - 1]).to(torch.float32)[None]
                samples.append(error_maps(i, prev.image, cur.image, prev.depth, cur.depth, K[None], T0,
                                          torch.from_numpy(rel[i - 1]).to(torch.float32)[None], config, cur.explain))
            if checkpoint is not None and i % checkpoint_every == 0:
                checkpoint(poses[:done])
                written = done
    except BaseException:
        if checkpoint is not None and done > written:
            checkpoint(poses[:done])
        raise
    finally:
        bar.close()
    seconds = time.perf_counter() - start
    if checkpoint is not None and done > written:
        checkpoint(poses[:done])
    return RunResult(
        method="none" if method_obj is None else method_obj.name,
        poses=poses,
        relative_initial=rel_init,
        relative=rel,
        loss_initial=loss0,
        loss_final=loss1,
        fell_back=fell_back,
        seconds=seconds,
        K=np.asarray(seq.K, dtype=np.float64),
        size=tuple(seq.size),
        samples=samples,
    )
