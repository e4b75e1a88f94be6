"""``docvo`` command line: ``render``, ``run``, ``eval``, ``demo``, ``study`` and ``train``.

Thin by design: each command parses its options, loads data and calls the library
(:mod:`sim.sequence`, :mod:`docvo.vo.experiment`, :mod:`docvo.metrics.trajectory`).  torch and sim are imported
inside the commands, so ``docvo --help`` and ``docvo eval`` start fast.  Errors a user can cause
(missing data, unknown scene or method, unreadable file) print one line on stderr and exit with
status 1; an interrupted run exits with 130 and keeps the trajectory written so far.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from docvo.metrics.association import DEFAULT_MAX_DIFF_S

METHODS = ("none", "doc", "doc+")  # = docvo.vo.pipeline.METHODS, repeated to keep this import light
DEMO_FRAMES = 150
DEMO_SIZE = "416x128"
#: Shipped tiny networks, trained on street seeds 1-3 (the demo's seed 0 is held out); `make checkpoint`.
DEMO_CHECKPOINT = "checkpoints/tiny_street/networks.pt"


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in every option's help, descriptions kept as written."""


class _Parser(argparse.ArgumentParser):
    """An argument error is one line (``docvo run: error: ...``), exit status 2, no usage dump."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _size(text: str) -> tuple[int, int]:
    from docvo.data.sequence import parse_size

    try:
        return parse_size(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _key_value(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with VALUE parsed as JSON when it is JSON (numbers, true/false, lists), else a string."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


# -- render ------------------------------------------------------------------------------------
def _add_render_options(p: argparse.ArgumentParser, frames: int = 200, size: str = DEMO_SIZE) -> None:
    p.add_argument("--scene", default="street", help="scene name (sim.scenes.list_scenes(): boxes, plane, room, street)")
    p.add_argument("--frames", type=int, default=frames, help="number of frames to render")
    p.add_argument("--size", type=_size, default=size, help="image size WIDTHxHEIGHT in pixels")
    p.add_argument("--seed", type=int, default=0, help="seed of the scene, its trajectory and every noise model")
    p.add_argument("--shading", choices=("flat", "lambertian", "specular"), default="flat",
                   help="flat = unlit, exact brightness constancy; lambertian = lit diffuse; specular = lit, glossy objects")
    p.add_argument("--baseline", type=float, default=0.54, help="stereo baseline in metres (right images)")
    p.add_argument("--mono", action="store_true", help="render no right images")
    p.add_argument("--fps", type=float, default=None, help="frame rate (None = the scene's)")
    p.add_argument("--exposure-std", type=float, default=0.0, help="std of the per-frame log gain")
    p.add_argument("--brightness-std", type=float, default=0.0, help="std of the per-frame additive brightness")
    p.add_argument("--noise-std", type=float, default=0.0, help="std of per-pixel Gaussian sensor noise")
    p.add_argument("--gl-platform", choices=("egl", "osmesa"), default=None,
                   help="off-screen GL platform (None = SIM_GL_PLATFORM / PYOPENGL_PLATFORM / egl)")
    p.add_argument("--param", type=_key_value, action="append", default=[], metavar="KEY=VALUE",
                   help="scene parameter override (repeatable; see the scene's parameter dataclass)")


def _render(args: argparse.Namespace, out: Path, progress: bool = True) -> Path:
    from sim.sequence import render_to_directory

    if not args.mono and not 0 < args.baseline < float("inf"):  # checked before the progress bar starts
        raise ValueError(f"--baseline must be a positive number of metres (or use --mono), got {args.baseline}")

    return render_to_directory(
        args.scene, args.frames, args.size, args.seed, out, scene_params=dict(args.param) or None,
        baseline=None if args.mono else args.baseline, shading=args.shading, fps=args.fps,
        exposure_std=args.exposure_std, brightness_std=args.brightness_std, noise_std=args.noise_std,
        gl_platform=args.gl_platform, progress=progress,
    )


def cmd_render(args: argparse.Namespace) -> int:
    out = _render(args, Path(args.out), progress=not args.no_progress)
    print(f"rendered {args.frames} frames of {args.scene!r} into {out}")
    return 0


# -- run ---------------------------------------------------------------------------------------
def _add_correction_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("correction (DOCConfig)")
    g.add_argument("--lr", type=float, default=None, help="Adam learning rate of the pose (None: DOCConfig's, 5e-3, from the lr study)")
    g.add_argument("--lr-translation", type=float, default=None, help="separate rate for the translation (None = --lr)")
    g.add_argument("--iterations", type=int, default=20, help="optimiser iterations per frame (paper: 20 Adam steps)")
    g.add_argument("--loss", choices=("l1_truncated", "l1", "ssim"), default="l1_truncated",
                   help="photometric loss: the paper's truncated L1, plain L1, or SSIM + L1")
    g.add_argument("--no-occlusion-mask", action="store_true", help="do not use the occlusion mask M_o")
    g.add_argument("--occlusion-form", choices=("compensated", "printed"), default="compensated",
                   help="occlusion test: motion-compensated or as printed in the paper")
    g.add_argument("--no-explainability-mask", action="store_true", help="do not use the explainability mask M_e")
    g.add_argument("--prev-lr-scale", type=float, default=0.1, help="DOC+: rate of the previous pose relative to --lr")
    g.add_argument("--alpha", type=float, default=0.8, help="DOC+: weight of the consecutive pair")
    g.add_argument("--optimizer", choices=("adam", "gauss-newton", "levenberg-marquardt"), default="adam",
                   help="pose optimiser: the paper's Adam, or second-order steps on the same energy")
    g.add_argument("--pyramid-levels", type=int, default=1, help="coarse-to-fine levels (1 = full resolution only)")


def _add_source_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("initial poses and depth")
    g.add_argument("--init", default="gt-noisy", help="initial relative poses: gt-noisy | file:PATH (KITTI or TUM) | network")
    g.add_argument("--pose-scale-bias", type=float, default=0.05, help="gt-noisy: translation scaled by 1 + this")
    g.add_argument("--pose-rotation-deg", type=float, default=0.15, help="gt-noisy: rotation noise std per axis (deg/frame)")
    g.add_argument("--pose-translation-m", type=float, default=0.02, help="gt-noisy: translation noise std per axis (m/frame)")
    g.add_argument("--depth", default="gt", help="depth: gt | noisy | dir:PATH (.npy metres or 16-bit .png mm) | network")
    g.add_argument("--checkpoint", default=None, help="networks checkpoint (docvo train's networks.pt) for --depth/--init network")
    g.add_argument("--depth-sigma", type=float, default=0.05, help="noisy depth: std of the log-normal factor")
    g.add_argument("--depth-scale-bias", type=float, default=0.0, help="noisy depth: maps scaled by 1 + this")


def _add_output_options(p: argparse.ArgumentParser, out: str) -> None:
    p.add_argument("--out", default=out, help="output directory (trajectories, metrics.json, plots, maps)")
    p.add_argument("--working-size", type=_size, default=None, help="resize images to WIDTHxHEIGHT before the correction (None = as stored)")
    p.add_argument("--lengths", type=float, nargs="+", default=None,
                   help="KITTI segment lengths in metres (None = 100..800 m scaled to the path length)")
    p.add_argument("--align", choices=("none", "se3", "sim3"), default="se3", help="alignment for ATE")
    p.add_argument("--error-map-frames", type=int, default=3, help="frames that get before/after error-map figures")
    p.add_argument("--map-stride", type=int, default=8, help="point-cloud map: every n-th pixel in each direction")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--threads", type=int, default=1,
                   help="torch CPU threads; more than 1 only helps on an otherwise idle machine (OpenMP threads "
                        "competing with other processes for the cores slow the correction down many times)")


def _settings(args: argparse.Namespace, methods: Sequence[str]) -> Any:
    from docvo.correction.refine import DOCConfig
    from docvo.vo.experiment import ExperimentSettings
    from docvo.vo.pose_sources import PoseNoise

    extra = {} if args.lr is None else {"lr": args.lr}
    config = DOCConfig(
        iterations=args.iterations, lr_translation=args.lr_translation, loss=args.loss,
        occlusion_mask=not args.no_occlusion_mask, occlusion_form=args.occlusion_form,
        explainability_mask=not args.no_explainability_mask, prev_lr_scale=args.prev_lr_scale, alpha=args.alpha,
        optimizer=args.optimizer, pyramid_levels=args.pyramid_levels, **extra,
    )
    return ExperimentSettings(
        methods=tuple(dict.fromkeys(methods)), depth=args.depth, checkpoint=args.checkpoint, depth_sigma=args.depth_sigma,
        depth_scale_bias=args.depth_scale_bias, init=args.init,
        pose_noise=PoseNoise(args.pose_scale_bias, args.pose_rotation_deg, args.pose_translation_m),
        config=config, seed=args.seed, frames=args.frames, working_size=args.working_size,
        segment_lengths=None if args.lengths is None else tuple(args.lengths), alignment=args.align,
        error_map_frames=args.error_map_frames, map_stride=args.map_stride, progress=not args.no_progress,
    )


def _load(data: str, frames: int | None, size: tuple[int, int] | None, seed: int) -> Any:
    """A sequence directory (TUM RGB-D with ``rgb.txt``, EuRoC MAV with ``mav0/``; else sim.io: rendered
    or KITTI odometry) or
    ``analytic`` (ray-cast corridor, ``frames`` or 100 frames at ``size`` or 416x128)."""
    if data == "analytic":
        from docvo.synthetic.corridor import corridor_sequence

        return corridor_sequence(frames or 100, size or (416, 128), seed)
    if not Path(data).is_dir():
        raise FileNotFoundError(f"{data}: no such sequence directory (render one with `docvo render --out DIR`)")
    from docvo.data.euroc import is_euroc, load_euroc
    from docvo.data.tum_rgbd import is_tum_rgbd, load_tum_rgbd

    if is_tum_rgbd(data):
        return load_tum_rgbd(data)
    if is_euroc(data):
        return load_euroc(data)
    from sim.io import load_sequence

    return load_sequence(data)


def _set_threads(n: int) -> None:
    import torch

    if n < 1:
        raise ValueError(f"--threads must be >= 1, got {n}")
    torch.set_num_threads(n)


def _print_result(result: Any, started: float) -> None:
    print()
    print(result.table())
    print(f"\noutputs in {result.out_dir}/ (wall time {time.perf_counter() - started:.0f} s)")


def cmd_run(args: argparse.Namespace) -> int:
    from docvo.vo.experiment import run_experiment

    started = time.perf_counter()
    _set_threads(args.threads)
    settings = _settings(args, args.method)
    seq = _load(args.data, args.frames, args.working_size, args.seed)
    if "summary" in seq.meta:  # the real-data loaders say what they kept
        print(seq.meta["summary"])
    _print_result(run_experiment(seq, settings, args.out), started)
    return 0


# -- eval --------------------------------------------------------------------------------------
def cmd_eval(args: argparse.Namespace) -> int:
    from docvo.metrics.association import associate_timestamps
    from docvo.metrics.report import format_evaluation
    from docvo.metrics.trajectory import evaluate
    from docvo.vo.pose_sources import read_trajectory_stamped
    from docvo.metrics.trajectory import default_segment_lengths

    for path in (args.gt, args.est):
        if not Path(path).is_file():
            raise FileNotFoundError(f"{path}: no such trajectory file")
    (t_gt, gt), (t_est, est) = read_trajectory_stamped(args.gt), read_trajectory_stamped(args.est)
    if t_gt is not None and t_est is not None:
        i_gt, i_est = associate_timestamps(t_gt, t_est, args.t_max_diff, args.t_offset)
        print(f"associated {i_gt.size} of at most {min(gt.shape[0], est.shape[0])} poses by timestamp "
              f"(max diff {args.t_max_diff:g} s, estimate offset {args.t_offset:g} s)")
        gt, est = gt[i_gt], est[i_est]
    elif gt.shape[0] != est.shape[0]:
        raise ValueError(f"{args.gt} has {gt.shape[0]} poses but {args.est} has {est.shape[0]}; without timestamps in "
                         "both (TUM files) poses are paired line by line, so the counts must match")
    lengths = tuple(args.lengths) if args.lengths else default_segment_lengths(gt)
    print(format_evaluation(evaluate(gt, est, lengths, args.align), reference=args.gt, estimate=args.est))
    return 0


# -- demo --------------------------------------------------------------------------------------
def _demo_sequence(args: argparse.Namespace) -> Any:
    """The cached street sequence in ``args.data`` (rendered when missing or made with other settings);
    the analytic corridor when sim cannot render the street."""
    data = Path(args.data)
    wanted = {"scene": args.scene, "frames": args.frames, "size": list(args.size), "seed": args.seed}
    try:
        from sim.io import load_sequence
    except ImportError as e:
        return _fallback(args, f"sim is not importable ({e})")
    if (data / "meta.json").is_file():
        try:
            seq = load_sequence(data)
            if {k: seq.meta.get(k) for k in wanted} == wanted:
                print(f"reusing the rendered sequence in {data}/ (same scene, frames, size and seed)")
                return seq
        except ValueError:
            pass
    print(f"rendering {args.frames} frames of {args.scene!r} at {args.size[0]}x{args.size[1]} into {data}/ ...")
    try:
        _render(args, data, progress=not args.no_progress)
    except (ImportError, NotImplementedError, RuntimeError) as e:
        return _fallback(args, f"cannot render {args.scene!r} ({type(e).__name__}: {e})")
    return load_sequence(data)


def _fallback(args: argparse.Namespace, why: str) -> Any:
    from docvo.synthetic.corridor import corridor_sequence

    print(f"docvo demo: {why}; running on the analytic ray-cast corridor instead", file=sys.stderr)
    return corridor_sequence(args.frames, tuple(args.size), args.seed)


def cmd_demo(args: argparse.Namespace) -> int:
    from docvo.vo.experiment import run_experiment

    started = time.perf_counter()
    _set_threads(args.threads)
    settings = _settings(args, METHODS)
    if args.frames < 3:  # checked before rendering: DOC+ needs three frames
        raise ValueError(f"--frames must be >= 3 for the demo (DOC+ uses three frames), got {args.frames}")
    seq = _demo_sequence(args)
    print(f"running {', '.join(METHODS)} with ground-truth depth and noisy initial poses "
          f"(scale bias {args.pose_scale_bias:+.0%}, {args.pose_rotation_deg} deg, {args.pose_translation_m} m per frame)")
    _print_result(run_experiment(seq, settings, args.out), started)
    if args.no_networks:
        return 0
    checkpoint = Path(args.network_checkpoint)
    if not checkpoint.is_file():
        print(f"\nno networks checkpoint at {checkpoint}: network rows skipped "
              f"(`make checkpoint` trains one; see README, Networks)")
        return 0
    from docvo.vo.network_rows import run_network_rows

    started = time.perf_counter()
    print(f"\nrunning the Pose-CNN alone, then DOC and DOC+ from its poses on Depth-CNN and exact depth ({checkpoint})")
    rows = run_network_rows(seq, settings, checkpoint, Path(args.out) / "networks")
    print()
    print(rows.table())
    print(f"\noutputs in {Path(args.out) / 'networks'}/ (wall time {time.perf_counter() - started:.0f} s)")
    return 0


# -- study -------------------------------------------------------------------------------------
STUDY_PRESETS = ("basin", "lr", "masks", "ablation", "sweeps", "optimizers", "optimizers-sequence")  # = docvo.study.presets.PRESETS


def cmd_study(args: argparse.Namespace) -> int:
    from docvo.study.presets import PresetSettings, StudyScene, run_preset
    from docvo.study.success import SuccessCriterion

    started = time.perf_counter()
    _set_threads(args.threads)
    scene = StudyScene(scene=args.scene, frames=args.frames, size=args.size, seed=args.seed,
                       scene_params=dict(args.scene_param), pair_frames=tuple(args.pairs))
    if max(scene.pair_frames) >= scene.frames or min(scene.pair_frames) < 2:
        raise ValueError(f"--pairs must lie in [2, --frames - 1] = [2, {scene.frames - 1}], got {list(scene.pair_frames)}")
    settings = PresetSettings(scene=scene, trials=args.trials, seed=args.seed,
                              criterion=SuccessCriterion(args.success_rot_deg, args.success_trans_m),
                              sequence_frames=args.sequence_frames, progress=not args.no_progress)
    doc = run_preset(args.preset, args.out, settings)
    for label, c in doc.get("configurations", {}).items():
        print(f"{label:<34} success {c['success_rate']:6.1%}  median final error {c['median_final_rot_deg']:.3f} deg, "
              f"{c['median_final_trans_m']:.4f} m  ({c['seconds']:.0f} s)")
    if "learning_rate" in doc:
        print(f"chosen learning rate: {doc['learning_rate']['chosen_lr']:g} ({doc['learning_rate']['rule']})")
    for label, r in doc.get("rows", {}).items():
        print(f"{label:<28} RTE {r['rte_percent']:6.2f} %  RRE {r['rre_deg_per_100m']:6.2f} deg/100m  ATE {r['ate']['rmse']:.3f} m")
    print(f"outputs in {args.out}/ (wall time {time.perf_counter() - started:.0f} s)")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from docvo.training.trainer import run_args

    run_args(args)
    return 0


# -- parser ------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="docvo", formatter_class=_Formatter,
        description="Deep Online Correction (DOC/DOC+) of monocular visual odometry on rendered sequences.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("render", formatter_class=_Formatter, help="render a sequence to a directory",
                       description="Render a sequence (images, depth, poses, masks, flow) in the KITTI odometry layout.")
    _add_render_options(p)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("run", formatter_class=_Formatter, help="run none / DOC / DOC+ over a sequence",
                       description="Run the VO pipeline over a sequence and write trajectories, metrics.json, plots and maps.")
    p.add_argument("data", help="sequence directory (docvo render output, or a KITTI odometry, TUM RGB-D or EuRoC MAV sequence), or 'analytic' "
                        "(the ray-cast corridor of docvo.testing, no renderer: --frames or 100 frames at "
                        "--working-size or 416x128)")
    p.add_argument("--method", nargs="+", choices=METHODS, default=list(METHODS), help="methods to run, in order")
    p.add_argument("--frames", type=int, default=None, help="use the first N frames (None = all)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise models")
    _add_source_options(p)
    _add_correction_options(p)
    _add_output_options(p, "out/run")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("eval", formatter_class=_Formatter, help="evaluate a trajectory file against ground truth",
                       description="Print RTE/RRE (KITTI devkit), ATE and RPE of EST against GT, laid out like evo.")
    p.add_argument("gt", metavar="GT", help="ground-truth trajectory (KITTI or TUM format)")
    p.add_argument("est", metavar="EST", help="estimated trajectory (KITTI or TUM format); two TUM files are paired by "
                                              "nearest timestamp as evo does, otherwise line by line")
    p.add_argument("--lengths", type=float, nargs="+", default=None,
                   help="KITTI segment lengths in metres (None = 100..800 m scaled to the path length)")
    p.add_argument("--align", choices=("none", "se3", "sim3"), default="se3", help="alignment for ATE")
    p.add_argument("--t-max-diff", type=float, default=DEFAULT_MAX_DIFF_S, help="TUM files: largest time difference of a pair (s)")
    p.add_argument("--t-offset", type=float, default=0.0, help="TUM files: seconds added to EST's timestamps")
    p.set_defaults(func=cmd_eval)

    p = sub.add_parser("demo", formatter_class=_Formatter, help="render the street and compare none / DOC / DOC+",
                       description="Render (or reuse) the default street sequence, run the noisy-initialisation baseline, "
                                   "DOC and DOC+ with ground-truth depth, print a table like the paper's Table II.")
    _add_render_options(p, frames=DEMO_FRAMES)
    p.add_argument("--data", default="data/demo", help="where the rendered sequence is cached")
    p.add_argument("--network-checkpoint", default=DEMO_CHECKPOINT,
                   help="networks for the network rows (Pose-CNN alone, DOC/DOC+ from its poses); skipped when missing")
    p.add_argument("--no-networks", action="store_true", help="skip the network rows")
    _add_source_options(p)
    _add_correction_options(p)
    _add_output_options(p, "out/demo")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("study", formatter_class=_Formatter, help="convergence studies (basin, lr, masks, ablation, sweeps)",
                       description="Run a study preset on a rendered scene: CSV per trial, summary.json and PNG plots "
                                   "(ablation: Table III rows as whole-sequence runs, ablation.json).")
    p.add_argument("--preset", required=True, choices=STUDY_PRESETS, help="which study")
    p.add_argument("--scene", default="street", help="scene name")
    p.add_argument("--frames", type=int, default=8, help="frames rendered for the pair/triplet presets")
    p.add_argument("--sequence-frames", type=int, default=40, help="frames of the ablation's whole-sequence runs")
    p.add_argument("--size", type=_size, default="208x64", help="image size WIDTHxHEIGHT")
    p.add_argument("--seed", type=int, default=0, help="seed of the scene and of the perturbation table")
    p.add_argument("--pairs", type=int, nargs="+", default=[2, 5], help="frames i whose pairs (i-1, i) / triplets are studied")
    p.add_argument("--trials", type=int, default=8, help="perturbations per magnitude")
    p.add_argument("--scene-param", type=_key_value, action="append", default=[], metavar="KEY=VALUE",
                   help="scene parameter, e.g. n_moving_cars=4 (masks and ablation default to 4 moving cars)")
    p.add_argument("--success-rot-deg", type=float, default=0.1, help="success threshold on the final rotation error")
    p.add_argument("--success-trans-m", type=float, default=0.02, help="success threshold on the final translation error")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--out", default="out/study", help="output directory")
    p.set_defaults(func=cmd_study)

    from docvo.training.arguments import build_parser as build_train_parser

    p = sub.add_parser("train", formatter_class=_Formatter, help="train the Depth-CNN and Pose-CNN on rendered sequences",
                       description="Self-supervised (stereo + temporal) or supervised training of the networks.")
    build_train_parser(p)
    p.set_defaults(func=cmd_train)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (0 ok, 1 user error, 130 interrupted)."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("docvo: interrupted (trajectories written so far are kept)", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError, ImportError, NotImplementedError) as e:
        print(f"docvo: error: {e}", file=sys.stderr)
        return 1
    except RuntimeError as e:  # no off-screen GL is the user's environment, not a bug: one line too
        if type(e).__name__ != "GLUnavailableError":  # (matched by name: sim is not imported here)
            raise
        print(f"docvo: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
