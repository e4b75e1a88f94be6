"""Rendered sequences: N frames of a scene along a camera trajectory, with exact ground truth.

Per frame: left image, right image (stereo rig, right camera at +x of the left, ``baseline``
metres), planar depth, ``T_w_c``, dynamic-object mask and ground-truth explainable mask (static,
Lambertian pixels with geometry). Per consecutive pair (i-1, i): occlusion and optical flow of
frame i's pixels with respect to frame i-1 (``sim.groundtruth``).

    seq = generate_sequence("boxes", frames=5, size=(208, 64), seed=0)     # in memory
    render_to_directory("street", 200, "416x128", 0, "out/street")           # straight to disk

Poses are re-based so that the first camera is the world origin (KITTI convention); the original
scene-world pose of the first camera is kept in ``meta["T_scene_first"]``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from sim.camera import KITTI_FOCAL_PER_WIDTH, PinholeCamera, parse_size
from sim.dataset import InMemorySequence
from sim.groundtruth import pair_ground_truth
from sim.nuisance import Nuisance
from sim.scenes import build_scene
from sim.scenes.base import Scene
from sim.trajectories import from_poses
from sim.variants import is_variant, resolve

FORMAT = "docvo-sim/1"


@dataclass(frozen=True)
class FrameRecord:
    """Everything rendered for one frame (arrays at the sequence's resolution).

    ``occlusion`` and ``flow`` are None for frame 0. ``T_w_c`` is in the scene's world frame.
    """

    index: int
    time: float
    T_w_c: np.ndarray
    image: np.ndarray                 # (H, W, 3) uint8
    image_right: np.ndarray | None    # (H, W, 3) uint8
    depth: np.ndarray                 # (H, W) float32
    dynamic: np.ndarray               # (H, W) bool
    explainable: np.ndarray           # (H, W) bool
    occlusion: np.ndarray | None      # (H, W) bool
    flow: np.ndarray | None           # (H, W, 2) float32


@dataclass(frozen=True)
class SequenceOptions:
    """Rendering options of a sequence (all recorded in the metadata).

    Attributes:
        baseline: stereo baseline in metres; None renders no right images.
        shading: 'flat' (exact brightness constancy), 'lambertian' or 'specular'.
        focal_per_width: fx = fy = focal_per_width * W, principal point at the image centre.
        fps: frame rate; None takes the scene's.
        nuisance: exposure, noise and lighting changes (``sim.nuisance.Nuisance``).
        gl_platform: 'egl' / 'osmesa' / None (``sim.gl``).
        occlusion_rel_tol: depth margin of the ground-truth occlusion test.
        progress: show a tqdm progress bar.
    """

    baseline: float | None = 0.54
    shading: str = "flat"
    focal_per_width: float = KITTI_FOCAL_PER_WIDTH
    fps: float | None = None
    nuisance: Nuisance = Nuisance()
    gl_platform: str | None = None
    occlusion_rel_tol: float = 0.005
    progress: bool = True

    def __post_init__(self) -> None:
        # NaN fails every comparison, so "not 0 < v < inf" refuses it too
        for name in ("baseline", "fps"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, numbers.Real) and 0 < v < math.inf):
                raise ValueError(f"{name} must be a positive finite number or None, got {v!r}")
        if not (isinstance(self.focal_per_width, numbers.Real) and 0 < self.focal_per_width < math.inf):
            raise ValueError(f"focal_per_width must be a positive finite number, got {self.focal_per_width!r}")
        if not (isinstance(self.occlusion_rel_tol, numbers.Real) and 0 <= self.occlusion_rel_tol < 1):
            raise ValueError(f"occlusion_rel_tol must be a number in [0, 1), got {self.occlusion_rel_tol!r}")
        if self.nuisance.changes_lighting and self.shading == "flat":
            raise ValueError("lighting changes need shading='lambertian' or 'specular'")


def make_options(**options: Any) -> SequenceOptions:
    """SequenceOptions from keyword arguments; nuisance fields may be given flat
    (``noise_std=0.01``). Unknown names raise ValueError listing the valid ones."""
    nuisance_fields = {f.name for f in dataclasses.fields(Nuisance)}
    nuisance = {k: options.pop(k) for k in list(options) if k in nuisance_fields}
    allowed = {f.name for f in dataclasses.fields(SequenceOptions)}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ValueError(f"unknown sequence option(s) {unknown}; valid: {sorted(allowed | nuisance_fields)}")
    if nuisance:
        options["nuisance"] = dataclasses.replace(options.get("nuisance", Nuisance()), **nuisance)
    return SequenceOptions(**options)


def _prepare(scene: str | Scene, frames: int, size: str | tuple[int, int], seed: int,
             scene_params: dict[str, Any] | None, trajectory: np.ndarray | None,
             options: SequenceOptions) -> tuple[Scene, PinholeCamera, np.ndarray, float]:
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    if isinstance(scene, str):
        scene = build_scene(scene, seed, **(scene_params or {}))
    elif scene_params:
        raise ValueError("scene_params only apply when the scene is given by name")
    W, H = parse_size(size)
    camera = PinholeCamera.default(W, H, options.focal_per_width)
    poses = scene.default_trajectory(frames) if trajectory is None else from_poses(trajectory)
    if len(poses) != frames:
        raise ValueError(f"trajectory has {len(poses)} poses for {frames} frames")
    fps = scene.fps if options.fps is None else options.fps
    return scene, camera, poses, fps


def iter_frames(scene: Scene, camera: PinholeCamera, poses: np.ndarray, seed: int,
                options: SequenceOptions, fps: float, gl_info: dict[str, Any] | None = None,
                first: int = 0) -> Iterator[FrameRecord]:
    """Render frames one by one (constant memory), from frame ``first`` of ``poses`` on: the
    records are numbered from 0, their times, object motion and nuisances are those of the frames'
    places in the whole sequence (frame ``first`` has no previous frame, so no occlusion or flow).
    ``gl_info``, if given, is filled with the GL renderer strings once the context exists."""
    from tqdm import tqdm

    from sim.render import Renderer

    need_labels = scene.has_dynamic or (options.shading == "specular" and scene.has_glossy)
    T_left_right = np.eye(4)
    if options.baseline is not None:
        T_left_right[0, 3] = options.baseline
    with Renderer(scene, camera, options.shading, options.gl_platform) as renderer:
        if gl_info is not None:
            gl_info.update(renderer.gl_info, platform=renderer.platform)
        dynamic_ids = np.array([k + 1 for k, lab in enumerate(renderer.labels) if lab.dynamic], int)
        glossy_ids = np.array([k + 1 for k, lab in enumerate(renderer.labels)
                               if lab.glossy and options.shading == "specular"], int)
        dyn_objects = {k + 1: scene.objects[[o.name for o in scene.objects].index(lab.objects[0])]
                       for k, lab in enumerate(renderer.labels) if lab.dynamic}
        prev = None
        for i in tqdm(range(first, len(poses)), desc=f"render {scene.name}", disable=None if options.progress else True):
            t = i / fps
            lights = (options.nuisance.lights(scene.lights, seed, i)
                      if options.nuisance.changes_lighting else None)
            view = renderer.render(poses[i], time=t, lights=lights, labels=need_labels)
            right = None
            if options.baseline is not None:
                right = renderer.render(poses[i] @ T_left_right, time=t, lights=lights).rgb
                right = options.nuisance.apply(right, seed, i, camera=1)
            has_geom = view.depth > 0
            if need_labels:
                dynamic = np.isin(view.labels, dynamic_ids)
                explainable = has_geom & ~dynamic & ~np.isin(view.labels, glossy_ids)
            else:
                dynamic = np.zeros_like(has_geom)
                explainable = has_geom
            occ = flow = None
            if prev is not None:
                motions = {lab: obj.poses(np.array([prev[2]]))[0] @ np.linalg.inv(obj.poses(np.array([t]))[0])
                           for lab, obj in dyn_objects.items()}
                gt = pair_ground_truth(view.depth, prev[0], camera.K, poses[i], prev[1],
                                       view.labels, motions, options.occlusion_rel_tol)
                occ, flow = gt.occlusion, gt.flow
            yield FrameRecord(i - first, t, poses[i], options.nuisance.apply(view.rgb, seed, i, camera=0),
                              right, view.depth, dynamic, explainable, occ, flow)
            prev = (view.depth, poses[i], t)


def _resolve(scene: str | Scene, scene_params: dict[str, Any] | None,
             options: dict[str, Any]) -> tuple[str | Scene, dict[str, Any] | None, dict[str, Any], str | None]:
    """A variant name expanded into its scene, parameters and options (``sim.variants``)."""
    if not isinstance(scene, str) or not is_variant(scene):
        return scene, scene_params, options, None
    name, params, opts = resolve(scene, scene_params, options)
    return name, params, opts, scene


def _meta(scene: Scene, camera: PinholeCamera, poses: np.ndarray, seed: int,
          options: SequenceOptions, fps: float, gl_info: dict[str, Any], variant: str | None = None) -> dict[str, Any]:
    from sim.writer import library_versions

    params = dataclasses.asdict(scene.params) if dataclasses.is_dataclass(scene.params) else None
    opts = dataclasses.asdict(options)
    return {
        "format": FORMAT, "seed": seed, "scene": scene.name, "scene_params": params,
        "frames": len(poses), "size": list(camera.size), "K": camera.K.tolist(),
        "baseline": options.baseline, "fps": fps, "options": opts,
        "T_scene_first": poses[0].tolist(), "n_faces": scene.n_faces,
        "gl": gl_info, "versions": library_versions(),
    } | ({"variant": variant} if variant else {})


def rebase(poses: np.ndarray) -> np.ndarray:
    """(N, 4, 4) poses -> the same trajectory with the first pose exactly the identity.

    The twin of ``docvo.geometry.trajectory.rebase_to_first`` (``sim`` cannot import ``docvo``): same formula."""
    out = np.linalg.inv(poses[0]) @ poses
    out[0] = np.eye(4)
    return out


def generate_sequence(scene: str | Scene, frames: int, size: str | tuple[int, int] = (416, 128),
                      seed: int = 0, scene_params: dict[str, Any] | None = None,
                      trajectory: np.ndarray | None = None, **options: Any) -> InMemorySequence:
    """Render a sequence into memory.

    Args:
        scene: a registered scene or variant name (``sim.variants``; built with ``seed`` and
            ``scene_params``) or a Scene.
        frames: number of frames N; size: (W, H) or "WxH".
        seed: seeds the scene, its default trajectory and the nuisances.
        trajectory: optional (N, 4, 4) OpenCV T_w_c in the scene's world (default: the scene's).
        **options: SequenceOptions / Nuisance fields (see ``make_options``).
    """
    scene, scene_params, options, variant = _resolve(scene, scene_params, options)
    opts = make_options(**options)
    scene_obj, camera, poses, fps = _prepare(scene, frames, size, seed, scene_params, trajectory, opts)
    gl_info: dict[str, Any] = {}
    recs = list(iter_frames(scene_obj, camera, poses, seed, opts, fps, gl_info))
    meta = _meta(scene_obj, camera, poses, seed, opts, fps, gl_info, variant)
    return InMemorySequence(
        camera.K, camera.size, opts.baseline, meta, rebase(poses), [r.image for r in recs],
        None if opts.baseline is None else [r.image_right for r in recs], [r.depth for r in recs],
        [r.dynamic for r in recs], [r.explainable for r in recs],
        [r.occlusion for r in recs], [r.flow for r in recs])


def _render_arguments(scene: str | Scene, frames: int, size: str | tuple[int, int], scene_params: dict[str, Any] | None,
                      first: int, channels: Any, depth_format: str, options: dict[str, Any]
                      ) -> tuple[tuple[str, ...], str | Scene, dict[str, Any] | None, SequenceOptions, str | None]:
    """The arguments of :func:`render_to_directory`, checked without building the scene."""
    from sim.scenes import check_params
    from sim.writer import CHANNELS, check_channels, check_depth_format

    if isinstance(first, bool) or not isinstance(first, int) or first < 0:
        raise ValueError(f"first must be an integer frame index >= 0, got {first!r}")
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    channels = check_channels(CHANNELS if channels is None else channels)
    check_depth_format(depth_format)
    parse_size(size)
    scene, scene_params, options, variant = _resolve(scene, scene_params, options)
    if isinstance(scene, str):
        check_params(scene, scene_params or {})
    opts = make_options(**options)
    return channels, scene, scene_params, opts, variant


def check_render_arguments(scene: str, frames: int, size: str | tuple[int, int], scene_params: dict[str, Any] | None = None,
                           first: int = 0, channels: Any = None, depth_format: str = "npy", **options: Any) -> None:
    """``ValueError`` naming the first bad argument that :func:`render_to_directory` would refuse
    (scene, parameter, size, channel, depth format, option), found without building the scene or
    starting GL: a command checks them before it creates its output folder."""
    _render_arguments(scene, frames, size, scene_params, first, channels, depth_format, options)


def render_to_directory(scene: str | Scene, frames: int, size: str | tuple[int, int], seed: int,
                        out: str | Path, scene_params: dict[str, Any] | None = None,
                        trajectory: np.ndarray | None = None, first: int = 0,
                        channels: Any = None, depth_format: str = "npy", **options: Any) -> Path:
    """Render a sequence straight to ``out`` in the KITTI odometry layout (``sim.writer``), one frame
    at a time. Arguments as for ``generate_sequence``, and:

    * ``first``: render frames ``first .. first + frames - 1`` of the scene's ``first + frames``-frame
      sequence (the same images, depths and masks as in that sequence; poses re-based to the first
      rendered frame, times kept; ``meta.json`` records ``first_frame``);
    * ``channels``: which of ``sim.writer.CHANNELS`` to write (default all; ``rgb`` always);
    * ``depth_format``: ``npy`` (float32 metres) or ``png16`` (KITTI's uint16, 1/256 m).

    This is what ``docvo render --scene street --frames 200 --size 416x128 --seed 0 --out DIR``
    calls.
    """
    from sim.writer import SequenceWriter

    channels, scene, scene_params, opts, variant = _render_arguments(scene, frames, size, scene_params, first, channels,
                                                                    depth_format, options)
    scene_obj, camera, poses, fps = _prepare(scene, first + frames, size, seed, scene_params, trajectory, opts)
    writer = SequenceWriter(out, channels, depth_format)
    gl_info: dict[str, Any] = {}
    for rec in iter_frames(scene_obj, camera, poses, seed, opts, fps, gl_info, first=first):
        writer.write_frame(rec)
    meta = _meta(scene_obj, camera, poses[first:], seed, opts, fps, gl_info, variant)
    writer.finish(camera.K, opts.baseline, rebase(poses[first:]), np.arange(first, first + frames) / fps,
                  meta | ({"first_frame": first} if first else {}))
    return Path(out)
