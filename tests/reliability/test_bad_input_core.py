"""Bad-input table over the library's public entry points.

Every row is one malformed input to one entry point.  The property checked for each row: the call
raises the documented exception type (``ValueError`` or ``TypeError``, or a subclass such as
``TrajectoryFileError`` / ``DepthSourceError``) with a message that names the problem (the regex);
never a bare ``RuntimeError``/``IndexError`` from deep inside torch or numpy, and never a silent NaN.
Inputs with a documented graceful result (all-invalid depth, a 1-pixel image, ...) are in
``GRACEFUL`` below, each with the result it must give.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
import torch

from docvo.geometry.trajectory import check_poses
from docvo.metrics.alignment import align_trajectory, umeyama
from docvo.errors import DataFormatError
from docvo.geometry.camera import scale_intrinsics
from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.vo.depth_sources import DirectoryDepth, GroundTruthDepth, NetworkDepth, NoisyGroundTruthDepth, depth_source_from_spec
from docvo.vo.experiment import run_experiment
from docvo.geometry.se3 import pose_exp
from docvo.metrics.trajectory import ErrorStatistics, evaluate, kitti_segments
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NetworkPoses, NoisyGroundTruthPoses, TrajectoryFilePoses, pose_source_from_spec
from docvo.vo.settings import ExperimentSettings, PoseNoise
from docvo.data.resize import ResizedSequence
from sim.camera import parse_size
from sim.nuisance import Nuisance
from sim.scenes import build_scene
from sim.sequence import SequenceOptions
from docvo.study.registry import run_preset
from docvo.synthetic.planes import sliding_plane_frames
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.data.images import read_rgb
from docvo.data.trajectory_files import write_kitti, write_tum
from docvo.testing.damaged_files import png_claiming_size
from sim.textures import image_texture
from docvo.geometry.warp import inverse_warp

H, W = 16, 24
IMGS, DEPTHS, K, T = sliding_plane_frames(H, W)
I0, I1, I2 = IMGS
D0, D1, D2 = DEPTHS
NAN = float("nan")
FAST = DOCConfig(iterations=2)


def with_value(x: torch.Tensor, value: float, where=(0, 0, 3, 4)) -> torch.Tensor:
    """A copy of ``x`` with one entry set to ``value``."""
    y = x.clone()
    y[where[: y.ndim]] = value
    return y


def pair(**kw: Any):
    """``refine_pair`` on the plane problem with some arguments replaced."""
    args = dict(image_prev=I0, image_cur=I1, depth_prev=D0, depth_cur=D1, K=K, T_prev_cur=T, config=FAST)
    args.update(kw)
    return lambda: refine_pair(**args)


def triplet(**kw: Any):
    """``refine_triplet`` on the plane problem with some arguments replaced."""
    args = dict(image_pp=I0, image_prev=I1, image_cur=I2, depth_pp=D0, depth_prev=D1, depth_cur=D2, K=K,
                T_pp_prev=T, T_prev_cur=T, config=FAST)
    args.update(kw)
    return lambda: refine_triplet(**args)


def warp(**kw: Any):
    args = dict(image_src=I0, depth_tgt=D1, T_src_tgt=T, K=K)
    args.update(kw)
    return lambda: inverse_warp(**args)


def K_with(i: int, j: int, v: float) -> torch.Tensor:
    k = K.clone()
    k[i, j] = v
    return k


def poses_line(n: int = 6) -> np.ndarray:
    """``n`` poses 1 m apart along z."""
    P = np.tile(np.eye(4), (n, 1, 1))
    P[:, 2, 3] = np.arange(n, dtype=np.float64)
    return P


GT = poses_line()


def poses_with(i: int, j: int, k: int, v: float, n: int = 6) -> np.ndarray:
    P = poses_line(n)
    P[i, j, k] = v
    return P


class FakeSeq:
    """A 4-frame sequence whose frames can be made bad one member at a time."""

    def __init__(self, image=None, depth=None, poses="gt", n=4, size=(W, H), K=None, explain=None):
        self.size = size
        self.K = K.numpy().astype(np.float64) if K is not None else globals()["K"].numpy().astype(np.float64)
        self._n = n
        self.poses = poses_line(n) if isinstance(poses, str) else poses
        self.meta = {"seed": 0}
        self._image, self._depth, self._explain = image, depth, explain

    def __len__(self) -> int:
        return self._n

    def image(self, i: int) -> np.ndarray:
        if self._image is not None:
            return self._image(i)
        return IMGS[min(i, 2)][0].permute(1, 2, 0).numpy().copy()

    def depth(self, i: int) -> np.ndarray | None:
        if self._depth is not None:
            return self._depth(i)
        return DEPTHS[min(i, 2)][0, 0].numpy().copy()

    def explainable_mask(self, i: int) -> np.ndarray | None:
        return None if self._explain is None else self._explain(i)


def image_fn(value: float | None = None, shape=None, dtype=np.float32, frame: int = 1):
    """An image callback: frame ``frame`` has a NaN/inf ``value`` or another ``shape``/``dtype``."""

    def f(i: int) -> np.ndarray:
        img = IMGS[min(i, 2)][0].permute(1, 2, 0).numpy().copy()
        if i == frame:
            if value is not None:
                img[3, 4, 0] = value
            if shape is not None:
                img = np.zeros(shape, dtype=np.float32)
            img = img.astype(dtype)
        return img

    return f


def depth_fn(value: float | None = None, shape=None, frame: int = 1):
    def f(i: int) -> np.ndarray:
        d = DEPTHS[min(i, 2)][0, 0].numpy().copy()
        if i == frame:
            if value is not None:
                d[3, 4] = value
            if shape is not None:
                d = np.ones(shape, dtype=np.float32)
        return d

    return f


def run(seq, method="doc", depth="gt", init=None, **kw):
    """``run_sequence`` on ``seq`` with ground-truth depth and (by default) exact initial poses."""

    def call():
        dsrc = GroundTruthDepth(seq) if depth == "gt" else depth
        psrc = init or NoisyGroundTruthPoses(poses_line(len(seq)), PoseNoise(0, 0, 0))
        return run_sequence(seq, method, dsrc, psrc, FAST, progress=False, **kw)

    return call


class NetPose:
    """A stand-in pose network returning a fixed value."""

    def __init__(self, value: Any) -> None:
        self.value = value

    def __call__(self, a, b):
        return self.value


def experiment(seq, tmp_factory, **kw):
    def call():
        settings = ExperimentSettings(methods=("none",), error_map_frames=0, progress=False, **kw)
        return run_experiment(seq, settings, tmp_factory(), log=lambda s: None)

    return call


def _tmpdir() -> str:
    import tempfile

    return tempfile.mkdtemp(prefix="docvo-rel-")


def _depth_dir(n: int) -> str:
    """A directory of ``n`` depth maps ``0.npy .. n-1.npy``."""
    d = _tmpdir()
    for i in range(n):
        np.save(f"{d}/{i}.npy", np.ones((H, W), np.float32))
    return d


def _huge_png() -> str:
    """A PNG whose header claims 100000 x 100000 pixels."""
    path = _tmpdir() + "/huge.png"
    Path(path).write_bytes(png_claiming_size(100000, 100000))
    return path


def _short_trajectory() -> str:
    """A KITTI file of 2 poses (for a 4-frame sequence)."""
    path = _tmpdir() + "/short.kitti.txt"
    write_kitti(path, GT[:2])
    return path


@dataclass(frozen=True)
class Bad:
    """One row: ``call()`` must raise ``exc`` with a message matching ``match``."""

    id: str
    call: Callable[[], Any]
    exc: type[BaseException]
    match: str
    xfail: str = ""  # a known bug in a module this suite may not change (strict xfail, see the reason)


CASES: list[Bad] = [
    # --- refine_pair: images --------------------------------------------------------------
    Bad("pair/image 3-D", pair(image_prev=I0[0]), ValueError, "image_prev: expected 4 dimensions"),
    Bad("pair/image 5-D", pair(image_cur=I1[None]), ValueError, "image_cur: expected 4 dimensions"),
    Bad("pair/image uint8", pair(image_prev=(I0 * 255).to(torch.uint8)), TypeError, "image_prev: expected a floating-point"),
    Bad("pair/image int64", pair(image_cur=I1.long()), TypeError, "image_cur: expected a floating-point"),
    Bad("pair/image float16", pair(image_prev=I0.half(), image_cur=I1.half(), depth_prev=D0.half(), depth_cur=D1.half(),
                                   T_prev_cur=T.half(), K=K.half()), TypeError, "float32 or float64"),
    Bad("pair/image bfloat16", pair(image_prev=I0.bfloat16(), image_cur=I1.bfloat16(), depth_prev=D0.bfloat16(),
                                    depth_cur=D1.bfloat16(), T_prev_cur=T.bfloat16(), K=K.bfloat16()), TypeError, "float32 or float64"),
    Bad("pair/image numpy", pair(image_prev=I0.numpy()), TypeError, "image_prev: expected a torch.Tensor"),
    Bad("pair/image list", pair(image_prev=I0.tolist()), TypeError, "image_prev: expected a torch.Tensor"),
    Bad("pair/image NaN", pair(image_prev=with_value(I0, NAN)), ValueError, "image_prev: contains 1 non-finite"),
    Bad("pair/image +inf", pair(image_cur=with_value(I1, math.inf)), ValueError, "image_cur: contains 1 non-finite"),
    Bad("pair/image -inf", pair(image_cur=with_value(I1, -math.inf)), ValueError, "image_cur: contains 1 non-finite"),
    Bad("pair/image sizes differ", pair(image_cur=I1[..., :-1], depth_cur=D1[..., :-1]), ValueError, "image_cur has shape"),
    Bad("pair/image channels differ", pair(image_cur=I1[:, :1]), ValueError, "image_cur has shape"),
    Bad("pair/image empty batch", pair(image_prev=I0[:0], image_cur=I1[:0], depth_prev=D0[:0], depth_cur=D1[:0], T_prev_cur=T[:0]),
        ValueError, "empty"),
    Bad("pair/image zero width", pair(image_prev=I0[..., :0], image_cur=I1[..., :0], depth_prev=D0[..., :0], depth_cur=D1[..., :0]),
        ValueError, "empty"),
    Bad("pair/image float64 vs float32 depth", pair(image_prev=I0.double(), image_cur=I1.double()), TypeError, "dtype"),
    # --- refine_pair: depths ------------------------------------------------------------
    Bad("pair/depth 3-D", pair(depth_prev=D0[0]), ValueError, "depth_prev: expected 4 dimensions"),
    Bad("pair/depth 2 channels", pair(depth_cur=D1.expand(1, 2, H, W)), ValueError, "depth_cur: expected 1 channel"),
    Bad("pair/depth NaN", pair(depth_prev=with_value(D0, NAN)), ValueError, "depth_prev: contains 1 non-finite"),
    Bad("pair/depth inf", pair(depth_cur=with_value(D1, math.inf)), ValueError, "depth_cur: contains 1 non-finite"),
    Bad("pair/depth negative", pair(depth_cur=with_value(D1, -1.0)), ValueError, "depth_cur: depth must be >= 0"),
    Bad("pair/depth all negative", pair(depth_prev=-D0), ValueError, "depth_prev: depth must be >= 0"),
    Bad("pair/depth other size", pair(depth_cur=D1[..., :-2, :]), ValueError, "depth_cur is"),
    Bad("pair/depth int", pair(depth_prev=D0.int()), TypeError, "depth_prev: expected a floating-point"),
    Bad("pair/depth batch 2 vs pose batch 3", pair(depth_cur=D1.expand(2, 1, H, W), T_prev_cur=T.expand(3, 4, 4)),
        ValueError, "batch size 2 does not match 3"),
    # --- refine_pair: explainability masks -------------------------------------------------
    Bad("pair/explain NaN", pair(explain_cur=with_value(torch.ones_like(D1), NAN)), ValueError, "explain_cur: contains 1 non-finite"),
    Bad("pair/explain > 1", pair(explain_prev=torch.full_like(D0, 2.0)), ValueError, "explain_prev: explainability must lie in"),
    Bad("pair/explain < 0", pair(explain_prev=-torch.ones_like(D0)), ValueError, "explain_prev: explainability must lie in"),
    Bad("pair/explain other size", pair(explain_cur=torch.ones(1, 1, H + 1, W)), ValueError, "explain_cur is"),
    Bad("pair/explain bool", pair(explain_cur=torch.ones(1, 1, H, W, dtype=torch.bool)), TypeError, "explain_cur: expected a floating"),
    # --- refine_pair: poses ----------------------------------------------------------------
    Bad("pair/pose 4x4 no batch", pair(T_prev_cur=T[0]), ValueError, "T_prev_cur: expected 3 dimensions"),
    Bad("pair/pose 3x4", pair(T_prev_cur=T[:, :3]), ValueError, r"T_prev_cur: expected shape \(B, 4, 4\)"),
    Bad("pair/pose NaN", pair(T_prev_cur=with_value(T, NAN, (0, 0, 3))), ValueError, "T_prev_cur: contains 1 non-finite"),
    Bad("pair/pose inf", pair(T_prev_cur=with_value(T, math.inf, (0, 1, 1))), ValueError, "T_prev_cur: contains 1 non-finite"),
    Bad("pair/pose scaled rotation", pair(T_prev_cur=T * torch.tensor([2.0, 2, 2, 1])[:, None]), ValueError, "not a proper rotation"),
    Bad("pair/pose reflection", pair(T_prev_cur=T @ torch.diag(torch.tensor([-1.0, 1, 1, 1]))), ValueError, "not a proper rotation"),
    Bad("pair/pose last row", pair(T_prev_cur=with_value(T, 1.0, (0, 3, 0))), ValueError, r"last row .* \[0, 0, 0, 1\]"),
    Bad("pair/pose zeros", pair(T_prev_cur=torch.zeros(1, 4, 4)), ValueError, "T_prev_cur: last row"),
    Bad("pair/pose float64 vs float32 images", pair(T_prev_cur=T.double()), TypeError, "T_prev_cur has dtype"),
    Bad("pair/pose batch 0", pair(T_prev_cur=T[:0]), ValueError, "empty"),
    # --- refine_pair: intrinsics -----------------------------------------------------------
    Bad("pair/K fx = 0", pair(K=K_with(0, 0, 0.0)), ValueError, "focal lengths"),
    Bad("pair/K fy < 0", pair(K=K_with(1, 1, -5.0)), ValueError, "focal lengths"),
    Bad("pair/K NaN cx", pair(K=K_with(0, 2, NAN)), ValueError, "K: contains 1 non-finite"),
    Bad("pair/K inf fx", pair(K=K_with(0, 0, math.inf)), ValueError, "K: contains 1 non-finite"),
    Bad("pair/K last row 0", pair(K=K_with(2, 2, 0.0)), ValueError, r"K: last row must be \[0, 0, 1\]"),
    Bad("pair/K shear", pair(K=K_with(1, 0, 3.0)), ValueError, r"K: .*lower triangle"),
    Bad("pair/K 2x2", pair(K=K[:2, :2]), ValueError, r"K: expected shape \(3, 3\)"),
    Bad("pair/K batch 2 for B=1", pair(K=K.expand(2, 3, 3)), ValueError, r"K: expected shape \(3, 3\) or \(1, 3, 3\)"),
    Bad("pair/K int", pair(K=K.int()), TypeError, "K: expected a floating-point"),
    Bad("pair/K numpy", pair(K=K.numpy()), TypeError, "K: expected a torch.Tensor"),
    # --- refine_pair: config --------------------------------------------------------------
    Bad("pair/config not DOCConfig", pair(config={"iterations": 3}), TypeError, "config: expected a DOCConfig"),
    Bad("config/lr NaN", lambda: DOCConfig(lr=NAN), ValueError, "DOCConfig.lr must be a positive finite"),
    Bad("config/lr 0", lambda: DOCConfig(lr=0.0), ValueError, "DOCConfig.lr must be a positive finite"),
    Bad("config/lr inf", lambda: DOCConfig(lr=math.inf), ValueError, "DOCConfig.lr must be a positive finite"),
    Bad("config/lr_translation negative", lambda: DOCConfig(lr_translation=-1.0), ValueError, "lr_translation"),
    Bad("config/iterations -1", lambda: DOCConfig(iterations=-1), ValueError, "DOCConfig.iterations"),
    Bad("config/iterations float", lambda: DOCConfig(iterations=2.5), TypeError, "DOCConfig.iterations must be an integer"),
    Bad("config/alpha 2", lambda: DOCConfig(alpha=2.0), ValueError, "DOCConfig.alpha"),
    Bad("config/alpha NaN", lambda: DOCConfig(alpha=NAN), ValueError, "DOCConfig.alpha"),
    Bad("config/d_max NaN", lambda: DOCConfig(d_max=NAN), ValueError, "DOCConfig.d_max"),
    Bad("config/unknown loss", lambda: DOCConfig(loss="l2"), ValueError, "DOCConfig.loss"),
    Bad("config/unknown optimizer", lambda: DOCConfig(optimizer="sgd"), ValueError, "DOCConfig.optimizer"),
    Bad("config/unknown backend", lambda: DOCConfig(backend="cuda"), ValueError, "DOCConfig.backend"),
    Bad("config/unknown occlusion form", lambda: DOCConfig(occlusion_form="exact"), ValueError, "DOCConfig.occlusion_form"),
    Bad("config/ssim with gauss-newton", lambda: DOCConfig(loss="ssim", optimizer="gauss-newton"), ValueError, "ssim"),
    Bad("config/lm_up 1", lambda: DOCConfig(lm_up=1.0), ValueError, "DOCConfig.lm_up"),
    Bad("config/lm_down 1", lambda: DOCConfig(lm_down=1.0), ValueError, "DOCConfig.lm_down"),
    Bad("config/huber_delta 0", lambda: DOCConfig(huber_delta=0.0), ValueError, "DOCConfig.huber_delta"),
    Bad("config/betas 1", lambda: DOCConfig(betas=(1.0, 0.999)), ValueError, r"DOCConfig.betas must be two numbers in \[0, 1\)"),
    Bad("config/betas NaN", lambda: DOCConfig(betas=(0.9, NAN)), ValueError, "DOCConfig.betas"),
    Bad("config/betas one value", lambda: DOCConfig(betas=(0.9,)), ValueError, "DOCConfig.betas"),
    Bad("config/betas negative", lambda: DOCConfig(betas=(-0.1, 0.999)), ValueError, "DOCConfig.betas"),
    Bad("config/eps 0", lambda: DOCConfig(eps=0.0), ValueError, r"DOCConfig.eps must be a number in \(0, 1\)"),
    Bad("config/eps NaN", lambda: DOCConfig(eps=NAN), ValueError, "DOCConfig.eps"),
    Bad("config/eps inf", lambda: DOCConfig(eps=math.inf), ValueError, "DOCConfig.eps"),
    Bad("render options/fps NaN", lambda: SequenceOptions(fps=NAN), ValueError, "fps must be a positive finite number"),
    Bad("render options/fps 0", lambda: SequenceOptions(fps=0.0), ValueError, "fps must be a positive finite number"),
    Bad("render options/fps inf", lambda: SequenceOptions(fps=math.inf), ValueError, "fps must be a positive finite number"),
    Bad("render options/baseline NaN", lambda: SequenceOptions(baseline=NAN), ValueError, "baseline must be a positive finite"),
    Bad("render options/focal 0", lambda: SequenceOptions(focal_per_width=0.0), ValueError, "focal_per_width"),
    Bad("render options/occlusion tol 1", lambda: SequenceOptions(occlusion_rel_tol=1.0), ValueError, "occlusion_rel_tol"),
    Bad("nuisance/exposure std 50 (every frame saturated)", lambda: Nuisance(exposure_std=50.0), ValueError, r"exposure_std must be a number in \[0, 1\]"),
    Bad("nuisance/brightness std 1 (black or white)", lambda: Nuisance(brightness_std=1.0), ValueError, "brightness_std"),
    Bad("nuisance/noise std NaN", lambda: Nuisance(noise_std=NAN), ValueError, "noise_std"),
    Bad("nuisance/light intensity std 3", lambda: Nuisance(light_intensity_std=3.0), ValueError, "light_intensity_std"),
    Bad("scene param/wrong type (was: can't multiply sequence)", lambda: build_scene("street", 0, speed="fast"), ValueError,
        "scene 'street' parameter speed='fast': expected a finite number"),
    Bad("scene param/a billion moving cars (rendered forever)", lambda: build_scene("street", 0, n_moving_cars=10**9), ValueError,
        r"n_moving_cars=1000000000: expected a count in \[0, 1000\]"),
    Bad("scene param/trees every millimetre", lambda: build_scene("street", 0, tree_spacing=0.001), ValueError, "tree_spacing=0.001: expected a spacing"),
    Bad("scene param/huge texture", lambda: build_scene("boxes", 0, texture_size=100000), ValueError, "texture_size=100000"),
    Bad("texture/PNG header past OpenCV's pixel limit (was: cv2.error)", lambda: image_texture(_huge_png()), ValueError,
        "cannot be decoded: .*CV_IO_MAX_IMAGE_PIXELS"),
    Bad("read_rgb/PNG header past OpenCV's pixel limit (was: cv2.error)", lambda: read_rgb(Path(_huge_png())), DataFormatError,
        "unreadable image .*pixels <= CV_IO_MAX_IMAGE_PIXELS"),
    Bad("scene param/NaN length", lambda: build_scene("street", 0, length=NAN), ValueError, "length=nan: expected a finite number"),
    Bad("scene param/probability 2", lambda: build_scene("street", 0, parked_car_prob=2.0), ValueError, "expected a probability"),
    Bad("scene param/bool for a count", lambda: build_scene("room", 0, n_boxes=True), ValueError, "n_boxes=True: expected an integer"),
    Bad("scene param/tuple of the wrong length", lambda: build_scene("room", 0, camera_extent=[1.0]), ValueError, "camera_extent"),
    Bad("nuisance/light azimuth NaN", lambda: Nuisance(light_azimuth_deg_per_frame=NAN), ValueError, "light_azimuth_deg_per_frame"),
    Bad("config/unknown robust", lambda: DOCConfig(robust="cauchy"), ValueError, "DOCConfig.robust"),
    Bad("config/fused with ssim", pair(config=DOCConfig(iterations=1, loss="ssim", backend="fused")), ValueError, "backend='fused'"),
    # --- refine_triplet ---------------------------------------------------------------------
    Bad("triplet/image_pp NaN", triplet(image_pp=with_value(I0, NAN)), ValueError, "image_pp: contains 1 non-finite"),
    Bad("triplet/depth_pp negative", triplet(depth_pp=with_value(D0, -0.5)), ValueError, "depth_pp: depth must be >= 0"),
    Bad("triplet/image_cur other size", triplet(image_cur=I2[..., 1:], depth_cur=D2[..., 1:]), ValueError, "image_cur has shape"),
    Bad("triplet/T_pp_prev NaN", triplet(T_pp_prev=with_value(T, NAN, (0, 2, 3))), ValueError, "T_pp_prev: contains 1 non-finite"),
    Bad("triplet/T_prev_cur reflection", triplet(T_prev_cur=T @ torch.diag(torch.tensor([1.0, -1, 1, 1]))), ValueError,
        "T_prev_cur: rotation block"),
    Bad("triplet/pose batches 2 and 3", triplet(T_pp_prev=T.expand(2, 4, 4), T_prev_cur=T.expand(3, 4, 4)), ValueError,
        "batch size 2 does not match 3"),
    Bad("triplet/K fx = 0", triplet(K=K_with(0, 0, 0.0)), ValueError, "focal lengths"),
    Bad("triplet/explain_pp > 1", triplet(explain_pp=torch.full_like(D0, 1.5)), ValueError, "explain_pp: explainability"),
    Bad("triplet/empty batch", triplet(T_pp_prev=T[:0], T_prev_cur=T[:0]), ValueError, "empty"),
    # --- inverse_warp -----------------------------------------------------------------------
    Bad("warp/image NaN", warp(image_src=with_value(I0, NAN)), ValueError, "image_src: contains 1 non-finite"),
    Bad("warp/depth negative", warp(depth_tgt=with_value(D1, -2.0)), ValueError, "depth_tgt: depth must be >= 0"),
    Bad("warp/depth other size", warp(depth_tgt=D1[..., 1:]), ValueError, "depth_tgt"),
    Bad("warp/pose NaN", warp(T_src_tgt=with_value(T, NAN, (0, 0, 0))), ValueError, "T_src_tgt: contains 1 non-finite"),
    Bad("warp/K fx < 0", warp(K=K_with(0, 0, -1.0)), ValueError, "focal lengths"),
    Bad("warp/K last row", warp(K=K_with(2, 0, 1.0)), ValueError, r"K: last row must be \[0, 0, 1\]"),
    # --- geometry / camera ----------------------------------------------------------------
    Bad("geometry/pose_exp (5,)", lambda: pose_exp(torch.zeros(5)), ValueError, r"xi must have shape \(\.\.\., 6\)"),
    Bad("camera/scale_intrinsics sx 0", lambda: scale_intrinsics(K, 0.0, 1.0), ValueError, "scale factors"),
    Bad("camera/scale_intrinsics sy NaN", lambda: scale_intrinsics(K, 1.0, NAN), ValueError, "scale factors"),
    # --- trajectories, metrics, alignment ------------------------------------------------
    Bad("check_poses/(N, 3, 4)", lambda: check_poses(np.zeros((3, 3, 4))), ValueError, r"expected an \(N, 4, 4\)"),
    Bad("check_poses/NaN", lambda: check_poses(poses_with(2, 0, 3, NAN)), ValueError, "pose 2 has non-finite"),
    Bad("check_poses/strings", lambda: check_poses([["a"]]), ValueError, "poses"),
    Bad("evaluate/lengths differ", lambda: evaluate(GT, GT[:-1], (1.0,)), ValueError, "ground truth has 6 poses but the estimate has 5"),
    Bad("evaluate/one pose", lambda: evaluate(GT[:1], GT[:1], (1.0,)), ValueError, "at least 2 poses"),
    Bad("evaluate/empty", lambda: evaluate(GT[:0], GT[:0], (1.0,)), ValueError, "at least 2 poses"),
    Bad("evaluate/NaN estimate", lambda: evaluate(GT, poses_with(3, 1, 3, NAN), (1.0,)), ValueError, "pose 3 has non-finite"),
    Bad("evaluate/inf ground truth", lambda: evaluate(poses_with(1, 0, 3, math.inf), GT, (1.0,)), ValueError, "pose 1 has non-finite"),
    Bad("evaluate/non-rigid estimate", lambda: evaluate(GT, poses_with(2, 0, 0, 3.0), (1.0,)), ValueError, "non-rigid"),
    Bad("evaluate/unknown alignment", lambda: evaluate(GT, GT, (1.0,), "sim2"), ValueError, "unknown alignment 'sim2'"),
    Bad("evaluate/negative length", lambda: evaluate(GT, GT, (-1.0,)), ValueError, "segment lengths"),
    Bad("evaluate/NaN length", lambda: evaluate(GT, GT, (NAN,)), ValueError, "segment lengths"),
    Bad("evaluate/no lengths", lambda: evaluate(GT, GT, ()), ValueError, "segment lengths"),
    Bad("kitti_segments/lengths too long", lambda: kitti_segments(GT, GT, (100.0,)), ValueError, "100"),
    Bad("evaluate/static ground truth", lambda: evaluate(np.tile(np.eye(4), (6, 1, 1)), GT, (1.0,)), ValueError, "coincide"),
    Bad("kitti_segments/step 0", lambda: kitti_segments(GT, GT, (1.0,), 0), ValueError, "step size"),
    Bad("umeyama/2 points", lambda: umeyama(np.zeros((2, 3)), np.zeros((2, 3)), False), ValueError, "at least 3 poses"),
    Bad("umeyama/coincident", lambda: umeyama(np.zeros((4, 3)), np.zeros((4, 3)), True), ValueError, "coincide"),
    Bad("align/unknown method", lambda: align_trajectory(GT, GT, "affine"), ValueError, "unknown alignment 'affine'"),
    Bad("ErrorStatistics/empty", lambda: ErrorStatistics.of([]), ValueError, "non-empty"),
    Bad("ErrorStatistics/NaN", lambda: ErrorStatistics.of([1.0, NAN]), ValueError, "finite"),
    Bad("write_kitti/NaN pose", lambda: write_kitti(_tmpdir() + "/t.txt", poses_with(2, 1, 3, NAN)), ValueError, "pose 2 has non-finite"),
    Bad("write_kitti/no poses", lambda: write_kitti(_tmpdir() + "/t.txt", GT[:0]), ValueError, "no poses"),
    Bad("write_kitti/unwritable dir", lambda: write_kitti("/proc/docvo-no/t.txt", GT), ValueError, "cannot write trajectory"),
    Bad("write_tum/stamps length", lambda: write_tum(_tmpdir() + "/t.txt", np.arange(5.0), GT), ValueError, "6 poses but timestamps"),
    Bad("write_tum/NaN stamp", lambda: write_tum(_tmpdir() + "/t.txt", np.array([0, 1, 2, NAN, 4, 5.0]), GT), ValueError, "non-finite"),
    # --- pose sources -----------------------------------------------------------------------
    Bad("PoseNoise/scale -1", lambda: PoseNoise(scale_bias=-1.0), ValueError, "scale_bias"),
    Bad("PoseNoise/rotation NaN", lambda: PoseNoise(rotation_deg=NAN), ValueError, "rotation_deg"),
    Bad("PoseNoise/translation < 0", lambda: PoseNoise(translation_m=-0.1), ValueError, "translation_m"),
    Bad("NoisyGT/NaN poses", lambda: NoisyGroundTruthPoses(poses_with(1, 2, 3, NAN)), ValueError, "ground-truth poses: pose 1"),
    Bad("NoisyGT/(N, 3, 4)", lambda: NoisyGroundTruthPoses(GT[:, :3]), ValueError, "ground-truth poses: expected"),
    Bad("pose spec/unknown", lambda: pose_source_from_spec("orb-slam", GT, 6, PoseNoise(), 0), ValueError, "unknown initial pose source"),
    Bad("pose spec/gt-noisy without poses", lambda: pose_source_from_spec("gt-noisy", None, 6, PoseNoise(), 0), ValueError, "ground-truth poses"),
    Bad("pose spec/missing file", lambda: pose_source_from_spec("file:/nonexistent/x.txt", GT, 6, PoseNoise(), 0), FileNotFoundError,
        "no such trajectory file"),
    Bad("TrajectoryFilePoses/is a directory", lambda: TrajectoryFilePoses(_tmpdir()), FileNotFoundError, "no such trajectory file"),
    Bad("NetworkPoses/NaN", lambda: NetworkPoses(NetPose(np.full((4, 4), NAN))).relative_pose(1, I0, I1), ValueError, "pose of frame 1"),
    Bad("NetworkPoses/(3, 4)", lambda: NetworkPoses(NetPose(np.eye(4)[:3])).relative_pose(1, I0, I1), ValueError, "pose of frame 1"),
    Bad("NetworkPoses/(2, 4, 4)", lambda: NetworkPoses(NetPose(np.tile(np.eye(4), (2, 1, 1)))).relative_pose(1, I0, I1), ValueError,
        "pose of frame 1"),
    Bad("NetworkPoses/None", lambda: NetworkPoses(NetPose(None)).relative_pose(1, I0, I1), ValueError, "pose of frame 1"),
    # --- depth sources ----------------------------------------------------------------------
    Bad("GTDepth/NaN", lambda: GroundTruthDepth(FakeSeq(depth=depth_fn(NAN))).depth(1), ValueError, "ground-truth depth of frame 1"),
    Bad("GTDepth/negative", lambda: GroundTruthDepth(FakeSeq(depth=depth_fn(-3.0))).depth(1), ValueError, "ground-truth depth of frame 1"),
    Bad("GTDepth/3-D", lambda: GroundTruthDepth(FakeSeq(depth=depth_fn(shape=(H, W, 1)))).depth(1), ValueError, r"expected an \(H, W\)"),
    Bad("GTDepth/None", lambda: GroundTruthDepth(FakeSeq(depth=lambda i: None)).depth(1), DataFormatError, "needs ground-truth depth, and frame 1 has none"),
    Bad("NoisyDepth/sigma < 0", lambda: NoisyGroundTruthDepth(FakeSeq(), sigma=-1.0), ValueError, "sigma"),
    Bad("NoisyDepth/sigma NaN", lambda: NoisyGroundTruthDepth(FakeSeq(), sigma=NAN), ValueError, "sigma"),
    Bad("NoisyDepth/bias -1", lambda: NoisyGroundTruthDepth(FakeSeq(), scale_bias=-1.0), ValueError, "scale bias"),
    Bad("depth spec/unknown", lambda: depth_source_from_spec("lidar", FakeSeq()), ValueError, "unknown depth source 'lidar'"),
    Bad("depth spec/missing dir", lambda: depth_source_from_spec("dir:/nonexistent", FakeSeq()), FileNotFoundError, "no such depth directory"),
    Bad("DirectoryDepth/empty dir", lambda: DirectoryDepth(_tmpdir()), ValueError, "no .npy or .png"),
    Bad("DirectoryDepth/one map more than frames (paired off by one)", lambda: DirectoryDepth(_depth_dir(4), 3), ValueError,
        "4 depth maps for 3 frames; the folder must hold exactly one map per frame"),
    Bad("DirectoryDepth/one map fewer than frames", lambda: DirectoryDepth(_depth_dir(2), 3), ValueError, "2 depth maps for 3 frames"),
    Bad("NetworkDepth/NaN", lambda: NetworkDepth(lambda im: torch.full((1, 1, H, W), NAN)).depth(0, I0), ValueError, "depth of frame 0"),
    Bad("NetworkDepth/negative", lambda: NetworkDepth(lambda im: -torch.ones(H, W)).depth(0, I0), ValueError, "depth of frame 0"),
    Bad("NetworkDepth/explain NaN", lambda: NetworkDepth(lambda im: (torch.ones(H, W), torch.full((H, W), NAN))).explainability(0, I0),
        ValueError, "explainability of frame 0"),
    Bad("NetworkDepth/explain > 1", lambda: NetworkDepth(lambda im: (torch.ones(H, W), torch.full((H, W), 3.0))).explainability(0, I0),
        ValueError, "explainability of frame 0"),
    # --- sequences ------------------------------------------------------------------------
    Bad("parse_size/empty", lambda: parse_size(""), ValueError, "WIDTHxHEIGHT"),
    Bad("parse_size/one number", lambda: parse_size("416"), ValueError, "WIDTHxHEIGHT"),
    Bad("parse_size/three numbers", lambda: parse_size("1x2x3"), ValueError, "WIDTHxHEIGHT"),
    Bad("parse_size/zero", lambda: parse_size("0x128"), ValueError, "positive"),
    Bad("parse_size/negative", lambda: parse_size("-4x128"), ValueError, "WIDTHxHEIGHT"),
    Bad("parse_size/float", lambda: parse_size("41.5x12"), ValueError, "WIDTHxHEIGHT"),
    Bad("ResizedSequence/size 0", lambda: ResizedSequence(FakeSeq(), (0, 8)), ValueError, "size"),
    # --- pipeline ---------------------------------------------------------------------------
    Bad("run/unknown method", run(FakeSeq(), method="dso"), ValueError, "unknown method 'dso'"),
    Bad("run/doc without depth", lambda: run_sequence(FakeSeq(), "doc", None, NoisyGroundTruthPoses(GT[:4], PoseNoise(0, 0, 0))),
        ValueError, "needs a depth source"),
    Bad("run/n_frames 1", run(FakeSeq(), n_frames=1), ValueError, "need 2 <= frames"),
    Bad("run/n_frames > len", run(FakeSeq(), n_frames=9), ValueError, "need 2 <= frames <= 4"),
    Bad("run/empty sequence", run(FakeSeq(n=0, poses=np.zeros((0, 4, 4))), init=NetworkPoses(NetPose(np.eye(4)))), ValueError,
        "need 2 <= frames <= 0"),
    Bad("run/one-frame sequence", run(FakeSeq(n=1, poses=GT[:1]), init=NetworkPoses(NetPose(np.eye(4)))), ValueError, "need 2 <= frames"),
    Bad("run/checkpoint_every 0", run(FakeSeq(), checkpoint_every=0), ValueError, "checkpoint_every"),
    Bad("run/image NaN", run(FakeSeq(image=image_fn(NAN))), ValueError, "image of frame 1"),
    Bad("run/image inf (method none)", run(FakeSeq(image=image_fn(math.inf)), method="none"), ValueError, "image of frame 1"),
    Bad("run/image gray (H, W)", run(FakeSeq(image=image_fn(shape=(H, W)))), ValueError, "image of frame 1"),
    Bad("run/image wrong size", run(FakeSeq(image=image_fn(shape=(H + 2, W, 3)))), ValueError, "image of frame 1"),
    Bad("run/image uint8", run(FakeSeq(image=image_fn(dtype=np.uint8))), ValueError, "image of frame 1"),
    Bad("run/depth NaN", run(FakeSeq(depth=depth_fn(NAN))), ValueError, "depth of frame 1"),
    Bad("run/depth negative", run(FakeSeq(depth=depth_fn(-1.0))), ValueError, "depth of frame 1"),
    Bad("run/explain NaN", run(FakeSeq(explain=lambda i: np.full((H, W), NAN, np.float32))), ValueError, "explainab"),
    Bad("run/K fx 0", run(FakeSeq(K=K_with(0, 0, 0.0))), ValueError, "focal lengths"),
    Bad("run/K NaN", run(FakeSeq(K=K_with(1, 2, NAN))), ValueError, "non-finite"),
    Bad("run/init NaN from network", run(FakeSeq(), init=NetworkPoses(NetPose(np.full((4, 4), NAN)))), ValueError, "pose of frame 1"),
    Bad("run/init file too short", lambda: pose_source_from_spec("file:" + _short_trajectory(), GT[:4], 4, PoseNoise(), 0),
        ValueError, "has 2 poses, the sequence has 4 frames"),
    # --- experiment -----------------------------------------------------------------------
    Bad("settings/unknown method", lambda: ExperimentSettings(methods=("orb",)), ValueError, "unknown method"),
    Bad("settings/no methods", lambda: ExperimentSettings(methods=()), ValueError, "unknown method"),
    Bad("experiment/no poses, gt-noisy init", experiment(FakeSeq(poses=None), _tmpdir), ValueError, "init=.gt-noisy. needs ground-truth poses"),
    Bad("experiment/frames 1", experiment(FakeSeq(), _tmpdir, frames=1), ValueError, "^frames must be between 2 and 4"),
    Bad("experiment/frames 9", experiment(FakeSeq(), _tmpdir, frames=9), ValueError, "^frames must be between 2 and 4"),
    Bad("experiment/fewer poses than frames", experiment(FakeSeq(poses=GT[:3]), _tmpdir), ValueError, "3 ground-truth poses for 4 frames"),
    Bad("experiment/NaN ground truth", experiment(FakeSeq(poses=poses_with(2, 0, 3, NAN, 4)), _tmpdir), ValueError, "pose 2 has non-finite"),
    Bad("experiment/network without checkpoint", experiment(FakeSeq(), _tmpdir, depth="network"), ValueError, "^checkpoint is required for depth='network'"),
    Bad("experiment/missing checkpoint", experiment(FakeSeq(), _tmpdir, depth="network", checkpoint="/nonexistent/n.pt"),
        FileNotFoundError, "n.pt"),
    Bad("experiment/unwritable out", lambda: run_experiment(FakeSeq(), ExperimentSettings(methods=("none",), progress=False),
                                                            "/proc/docvo-unwritable", log=lambda s: None), OSError, "docvo-unwritable"),
    # --- study ------------------------------------------------------------------------------
    Bad("study/unknown preset", lambda: run_preset("nope", _tmpdir()), ValueError, "unknown study preset 'nope'"),
]
def _param(c: Bad):
    marks = [pytest.mark.xfail(strict=True, reason=c.xfail)] if c.xfail else []
    return pytest.param(c, id=c.id, marks=marks)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_bad_input_raises_a_named_error(case: Bad) -> None:
    """The malformed input is refused with the documented exception type and a message naming it."""
    with pytest.raises(case.exc, match=case.match):
        case.call()


def test_case_ids_are_unique() -> None:
    """Every row of the table is a distinct input (the table's size is the number of ids)."""
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))


# ---------------------------------------------------------------------------------------------
# Graceful results: inputs that are legal but give the correction nothing to work with.  The
# documented result (docvo.correction.refine): the initial pose itself, exactly, flagged ``fell_back``,
# with a finite energy; for every optimiser and backend.
# ---------------------------------------------------------------------------------------------
OPTIMIZERS = [(o, b) for o in ("adam", "gauss-newton", "levenberg-marquardt") for b in ("fused", "autograd")]
FAR = torch.tensor([[[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -100.0], [0, 0, 0, 1]]])  # every point behind the camera
ZERO_D0, ZERO_D1 = torch.zeros_like(D0), torch.zeros_like(D1)
NOTHING_TO_DO = {
    "all-invalid depth": dict(depth_prev=ZERO_D0, depth_cur=ZERO_D1),
    "all-invalid explainability": dict(explain_prev=ZERO_D0, explain_cur=ZERO_D1),
    "no overlap (points behind camera)": dict(T_prev_cur=FAR),
    "1x1 image": dict(image_prev=I0[..., :1, :1], image_cur=I1[..., :1, :1], depth_prev=D0[..., :1, :1], depth_cur=D1[..., :1, :1]),
    "textureless images": dict(image_prev=torch.full_like(I0, 0.5), image_cur=torch.full_like(I1, 0.5)),
}


@pytest.mark.parametrize("optimizer,backend", OPTIMIZERS)
@pytest.mark.parametrize("what", list(NOTHING_TO_DO))
def test_nothing_to_correct_returns_the_initial_pose(what: str, optimizer: str, backend: str) -> None:
    """No valid pixel (or no gradient): refine_pair returns its initial pose exactly, flagged fell_back,
    with a finite energy, and the triplet does the same for both poses."""
    config = DOCConfig(iterations=3, optimizer=optimizer, backend=backend)
    kw = NOTHING_TO_DO[what]
    T0 = kw.get("T_prev_cur", T)
    r = refine_pair(**{**dict(image_prev=I0, image_cur=I1, depth_prev=D0, depth_cur=D1, K=K, T_prev_cur=T, config=config), **kw})
    assert bool(r.fell_back.all()) and torch.equal(r.T, T0)
    assert torch.isfinite(r.loss).all() and torch.equal(r.loss, r.loss_initial)
    if what == "1x1 image":
        return
    tkw = {k.replace("_prev", "_pp").replace("_cur", "_prev") if k != "T_prev_cur" else k: v for k, v in kw.items()}
    if "depth_pp" in tkw:
        tkw["depth_cur"] = torch.zeros_like(D2)
    if "explain_pp" in tkw:
        tkw["explain_cur"] = torch.zeros_like(D2)
    if "image_pp" in tkw:
        tkw["image_cur"] = torch.full_like(I2, 0.5)
    if "T_prev_cur" in tkw:
        tkw["T_pp_prev"] = FAR
    t = refine_triplet(**{**dict(image_pp=I0, image_prev=I1, image_cur=I2, depth_pp=D0, depth_prev=D1, depth_cur=D2, K=K,
                                 T_pp_prev=T, T_prev_cur=T, config=config), **tkw})
    assert bool(t.fell_back.all())
    assert torch.equal(t.T_prev, tkw.get("T_pp_prev", T)) and torch.equal(t.T_cur, tkw.get("T_prev_cur", T))
    assert torch.isfinite(t.loss).all()


def test_images_outside_unit_range_are_not_refused() -> None:
    """Documented: the range [0, 1] of images is not checked; images in 0..255 still give a finite
    pose whose energy is no higher than the start (the L1 energy scales with the images)."""
    r = refine_pair(I0 * 255, I1 * 255, D0, D1, K, T, DOCConfig(iterations=3))
    assert torch.isfinite(r.T).all() and float(r.loss) <= float(r.loss_initial)


@pytest.mark.parametrize("method", ["doc", "doc+"])
def test_pipeline_with_all_invalid_depth_keeps_the_initial_poses(method: str) -> None:
    """A run whose depth is 0 everywhere writes the chained initial poses (finite), every frame fell back."""
    seq = FakeSeq(depth=lambda i: np.zeros((H, W), np.float32))
    init = NoisyGroundTruthPoses(poses_line(4), PoseNoise(0.1, 0.5, 0.05), seed=3)
    r = run_sequence(seq, method, GroundTruthDepth(seq), init, FAST, progress=False)
    assert r.fell_back.all() and np.isfinite(r.poses).all()
    chained = np.tile(np.eye(4), (4, 1, 1))
    for i in range(1, 4):
        chained[i] = chained[i - 1] @ init.relative_pose(i)
    np.testing.assert_array_equal(r.poses, chained)


@pytest.mark.parametrize("fps", [None, 0, -5, math.nan, math.inf, "fast", True])
def test_timestamps_with_a_bad_frame_rate_use_10_hz(fps) -> None:
    """Documented: a missing or invalid meta["fps"] (absent, <= 0, NaN, inf, not a number) gives 10 Hz TUM stamps."""
    from docvo.vo.outputs import timestamps

    np.testing.assert_array_equal(timestamps(3, {} if fps is None else {"fps": fps}), [0.0, 0.1, 0.2])


def test_one_pose_ground_truth_gives_no_relative_poses() -> None:
    """Documented: NoisyGroundTruthPoses of one pose holds no relative pose (run_sequence refuses < 2 frames)."""
    assert len(NoisyGroundTruthPoses(GT[:1]).poses) == 0


# ---------------------------------------------------------------------------------------------
# Training entry points (docvo train's library side), on the in-memory stereo corridor.
# ---------------------------------------------------------------------------------------------
def _train_case(sequences_fn, **overrides):
    """``train`` for one step of the tiny preset at 32x96 (batch 2, one thread) with ``overrides``."""

    def call():
        import tempfile
        from dataclasses import replace

        from docvo.training.config import sized, tiny
        from docvo.training.trainer import train

        config = replace(sized(tiny(), 32, 96), steps=1, batch_size=2, lr=1e-3, log_every=1, checkpoint_every=0, val_every=0,
                         num_threads=1)
        return train(replace(config, **overrides), sequences_fn(), tempfile.mkdtemp(), progress=False)

    return call


def _corridor(n: int, nan_frame: int | None = None):
    """A factory of one ``n``-frame stereo corridor whose left image of ``nan_frame`` has a NaN."""

    class WithNaN(StereoCorridor):
        def image(self, i):
            im = super().image(i)
            if i == nan_frame:
                im = im.copy()
                im[0, 0, 0] = np.nan
            return im

    return lambda: [WithNaN(n)]


TRAIN_CASES = [
    Bad("train/no sequences", _train_case(lambda: []), ValueError, "no training sequences"),
    Bad("train/2-frame sequence", _train_case(_corridor(2)), ValueError, "has 2 frames; training needs at least 3"),
    Bad("train/NaN image", _train_case(_corridor(4, nan_frame=1)), ValueError, "frame 1: left image has non-finite"),
    Bad("train/steps 0", _train_case(_corridor(4), steps=0), ValueError, "steps and batch_size must be >= 1"),
    Bad("train/unknown supervision", _train_case(_corridor(4), supervision="magic"), ValueError, "supervision must be"),
    Bad("train/unknown preset", lambda: __import__("docvo.training.config", fromlist=["preset"]).preset("huge"), ValueError,
        "unknown config 'huge'"),
]


@pytest.mark.parametrize("case", [_param(c) for c in TRAIN_CASES])
def test_bad_training_input_raises_a_named_error(case: Bad) -> None:
    """Malformed training input is refused with a ValueError naming it (before any step is taken)."""
    with pytest.raises(case.exc, match=case.match):
        case.call()


def test_check_tensor_finite_values_that_overflow_a_sum_pass() -> None:
    """The fast finiteness test (a sum) falls back to the exact one: finite values whose float32 sum
    overflows are accepted, and a single NaN or inf is still named."""
    from docvo.geometry.validation import check_tensor

    big = torch.full((1, 1, 4, 4), 3e38, dtype=torch.float32)
    assert torch.isinf(big.sum())
    check_tensor("big", big)
    for bad in (float("nan"), float("inf"), -float("inf")):
        x = torch.zeros(1, 1, 4, 4)
        x[0, 0, 1, 2] = bad
        with pytest.raises(ValueError, match="x: contains 1 non-finite"):
            check_tensor("x", x)
    opposite = torch.zeros(1, 1, 4, 4)
    opposite[0, 0, 0, 0], opposite[0, 0, 0, 1] = float("inf"), -float("inf")
    with pytest.raises(ValueError, match="contains 2 non-finite"):
        check_tensor("x", opposite)
