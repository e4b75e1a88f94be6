"""Options shared by several ``docvo`` commands, their value types, and the settings built from them.

Choices and defaults come from the library (:mod:`docvo.correction.config`, :mod:`docvo.vo.settings`,
:mod:`docvo.metrics.alignment`), never retyped.  The renderer's are the exception: importing ``sim``
would slow down every command line, so :data:`SHADINGS`, :data:`GL_PLATFORMS`, :data:`SCENES`, :data:`SCENE_VARIANTS` and
:data:`STEREO_BASELINE` repeat ``sim``'s, and ``tests/cli/test_render.py`` pins them to it.
This module imports neither torch nor sim: the commands import those when they run.
"""

from __future__ import annotations

import argparse
import textwrap
import dataclasses
import json
import time
from typing import Any, Sequence

from docvo.correction.config import LOSSES, OCCLUSION_FORMS, OPTIMIZERS, DOCConfig
from docvo.metrics.alignment import ALIGN_METHODS
from docvo.vo.settings import ExperimentSettings, PoseNoise

#: ``sim.render.SHADINGS``, ``sim.gl.PLATFORMS``, ``sim.scenes.list_scenes()`` and
#: ``sim.sequence.SequenceOptions.baseline`` (pinned by tests/cli/test_render.py).
SHADINGS = ("flat", "lambertian", "specular")
GL_PLATFORMS = ("egl", "osmesa")
SCENES = ("boxes", "plane", "room", "street")
SCENE_VARIANTS = ("street-busy", "street-exposure", "street-glossy", "street-occluders", "street-traffic")
STEREO_BASELINE = 0.54
#: sim.writer.CHANNELS and DEPTH_FORMATS, spelled out so that parsing imports no part of sim (pinned by a test).
CHANNELS = ("rgb", "depth", "dynamic", "explainable", "occlusion", "flow")
DEPTH_FORMATS = ("npy", "png16")

#: Image size of ``docvo demo`` and the default of ``docvo render``.
DEMO_SIZE = "416x128"


class Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in an option's help where it has one to show, descriptions kept as written: no
    "(default: None)" (a required option, or one whose absence means "the preset's own"), no
    "(default: False)" on a flag, and none added to a help that already states its default."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        help_text = action.help or ""
        if (action.default is None or action.default is argparse.SUPPRESS or action.required
                or isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction))
                or "default" in help_text or not help_text):
            return action.help
        return super()._get_help_string(action)

    def _split_lines(self, text: str, width: int) -> list[str]:
        # Never break a hyphenated name (a preset such as equal-time-sequence) across lines.
        return textwrap.wrap(self._whitespace_matcher.sub(" ", text).strip(), width, break_on_hyphens=False)


class Parser(argparse.ArgumentParser):
    """An argument error is one line (``docvo run: error: ...``), exit status 2, no usage dump."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def defaults(cls: type) -> dict[str, Any]:
    """Field name -> default of a dataclass (fields with a default value only)."""
    return {f.name: f.default for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}


def image_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` -> ``(W, H)`` with :func:`sim.camera.parse_size` (numpy only, no OpenGL;
    imported here so that building the parser loads no part of sim)."""
    from sim.camera import parse_size

    try:
        return parse_size(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


#: The longest image side the renderer is given (pixels): OpenGL refuses a larger framebuffer
#: (GL_MAX_RENDERBUFFER_SIZE is 16384 on Mesa's llvmpipe and OSMesa, the smallest of the platforms
#: sim runs on), which sim would report as an OpenGL TypeError.
MAX_RENDER_SIDE = 16384


def render_size(text: str) -> tuple[int, int]:
    """:func:`image_size` of an image the renderer draws: each side at most :data:`MAX_RENDER_SIDE`;
    the refusal suggests the largest size of the same shape that fits."""
    w, h = image_size(text)
    if max(w, h) > MAX_RENDER_SIDE:
        scale = MAX_RENDER_SIDE / max(w, h)
        fit = f"{max(1, int(w * scale))}x{max(1, int(h * scale))}"
        raise argparse.ArgumentTypeError(f"{w}x{h} is larger than the renderer draws: each side at most {MAX_RENDER_SIDE} "
                                         f"pixels (OpenGL's framebuffer limit); e.g. {fit}")
    return w, h


def _number(text: str, cast: type, low: float, closed: bool, what: str) -> Any:
    try:
        v = cast(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if not (v >= low if closed else v > low) or v == float("inf"):  # NaN fails both comparisons
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return v


def positive_number(text: str) -> float:
    """A finite number > 0 (NaN, inf, 0 and negatives refused; argparse names the option)."""
    return _number(text, float, 0.0, False, "a positive finite number")


def non_negative_number(text: str) -> float:
    """A finite number >= 0."""
    return _number(text, float, 0.0, True, "a finite number >= 0")


def positive_int(text: str) -> int:
    """An integer >= 1."""
    return _number(text, int, 1, True, "an integer >= 1")


def non_negative_int(text: str) -> int:
    """An integer >= 0 (seeds)."""
    return _number(text, int, 0, True, "an integer >= 0")


def key_value(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with VALUE parsed as JSON when it is JSON (numbers, true/false, lists), else a string."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def add_render_options(p: argparse.ArgumentParser, frames: int = 200, size: str = DEMO_SIZE) -> None:
    """What ``docvo render`` and ``docvo demo`` render: scene, frames, size, seed, shading, nuisances."""
    p.add_argument("--scene", default="street", help=f"scene name (sim.scenes.list_scenes(): {', '.join(SCENES)}) "
                                                       f"or variant (sim.variants.list_variants(): {', '.join(SCENE_VARIANTS)})")
    p.add_argument("--frames", type=positive_int, default=frames, help="number of frames to render")
    p.add_argument("--size", type=render_size, default=size,
                   help=f"image size WIDTHxHEIGHT in pixels (each side at most {MAX_RENDER_SIDE})")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the scene, its trajectory and every noise model")
    p.add_argument("--shading", choices=SHADINGS, default=SHADINGS[0],
                   help="flat = unlit, exact brightness constancy; lambertian = lit diffuse; specular = lit, glossy objects")
    p.add_argument("--baseline", type=positive_number, default=STEREO_BASELINE, help="stereo baseline in metres (right images)")
    p.add_argument("--mono", action="store_true", help="render no right images")
    p.add_argument("--fps", type=positive_number, default=None, help="frame rate (None = the scene's)")
    p.add_argument("--exposure-std", type=non_negative_number, default=0.0, help="std of the per-frame log gain")
    p.add_argument("--brightness-std", type=non_negative_number, default=0.0, help="std of the per-frame additive brightness")
    p.add_argument("--noise-std", type=non_negative_number, default=0.0, help="std of per-pixel Gaussian sensor noise")
    p.add_argument("--gl-platform", choices=GL_PLATFORMS, default=None,
                   help="off-screen GL platform (None = SIM_GL_PLATFORM / PYOPENGL_PLATFORM / egl)")
    p.add_argument("--param", type=key_value, action="append", default=[], metavar="KEY=VALUE",
                   help="scene parameter override (repeatable; see the scene's parameter dataclass)")


def channel_list(text: str) -> tuple[str, ...]:
    """``rgb,depth`` -> ``("rgb", "depth")``, every name one of ``CHANNELS``."""
    names = tuple(c.strip() for c in text.split(",") if c.strip())
    unknown = [c for c in names if c not in CHANNELS]
    if not names or unknown:
        raise argparse.ArgumentTypeError(f"unknown channel(s) {', '.join(unknown) or repr(text)}; choose from {', '.join(CHANNELS)}")
    return names


def add_correction_options(p: argparse.ArgumentParser) -> None:
    """The :class:`~docvo.correction.config.DOCConfig` fields a command line sets, with its defaults."""
    d = defaults(DOCConfig)
    g = p.add_argument_group("correction (DOCConfig)")
    g.add_argument("--lr", type=float, default=d["lr"], help="Adam learning rate of the pose (from the lr study)")
    g.add_argument("--lr-translation", type=float, default=d["lr_translation"], help="separate rate for the translation (None = --lr)")
    g.add_argument("--iterations", type=int, default=d["iterations"], help="optimiser iterations per frame (paper: 20 Adam steps)")
    g.add_argument("--loss", choices=LOSSES, default=d["loss"],
                   help="photometric loss: the paper's truncated L1, plain L1, or SSIM + L1")
    g.add_argument("--no-occlusion-mask", action="store_true", help="do not use the occlusion mask M_o")
    g.add_argument("--occlusion-form", choices=OCCLUSION_FORMS, default=d["occlusion_form"],
                   help="occlusion test: motion-compensated or as printed in the paper")
    g.add_argument("--no-explainability-mask", action="store_true", help="do not use the explainability mask M_e")
    g.add_argument("--prev-lr-scale", type=float, default=d["prev_lr_scale"], help="DOC+: rate of the previous pose relative to --lr")
    g.add_argument("--alpha", type=float, default=d["alpha"], help="DOC+: weight of the consecutive pair")
    g.add_argument("--optimizer", choices=OPTIMIZERS, default=d["optimizer"],
                   help="pose optimiser: the paper's Adam, or second-order steps on the same energy")
    g.add_argument("--pyramid-levels", type=int, default=d["pyramid_levels"], help="coarse-to-fine levels (1 = full resolution only)")


def correction_config(args: argparse.Namespace) -> DOCConfig:
    """The :class:`DOCConfig` of :func:`add_correction_options`' options."""
    return DOCConfig(
        iterations=args.iterations, lr=args.lr, lr_translation=args.lr_translation, loss=args.loss,
        occlusion_mask=not args.no_occlusion_mask, occlusion_form=args.occlusion_form,
        explainability_mask=not args.no_explainability_mask, prev_lr_scale=args.prev_lr_scale, alpha=args.alpha,
        optimizer=args.optimizer, pyramid_levels=args.pyramid_levels,
    )


def add_source_options(p: argparse.ArgumentParser) -> None:
    """Initial poses and depth of ``docvo run`` and ``docvo demo`` (defaults: :class:`ExperimentSettings`, :class:`PoseNoise`)."""
    run, noise = defaults(ExperimentSettings), defaults(PoseNoise)
    g = p.add_argument_group("initial poses and depth")
    g.add_argument("--init", default=run["init"], help="initial relative poses: gt-noisy | file:PATH (KITTI or TUM) | network")
    g.add_argument("--pose-scale-bias", type=float, default=noise["scale_bias"], help="gt-noisy: translation scaled by 1 + this")
    g.add_argument("--pose-rotation-deg", type=float, default=noise["rotation_deg"],
                   help="gt-noisy: rotation noise std per axis (deg/frame)")
    g.add_argument("--pose-translation-m", type=float, default=noise["translation_m"],
                   help="gt-noisy: translation noise std per axis (m/frame)")
    g.add_argument("--depth", default=run["depth"], help="depth: gt | noisy | dir:PATH (.npy metres or 16-bit .png: mm, "
                                                         "or the unit PATH/units.json states) | network")
    g.add_argument("--checkpoint", default=run["checkpoint"],
                   help="networks checkpoint (docvo train's networks.pt) for --depth/--init network")
    g.add_argument("--depth-sigma", type=float, default=run["depth_sigma"], help="noisy depth: std of the log-normal factor")
    g.add_argument("--depth-scale-bias", type=float, default=run["depth_scale_bias"], help="noisy depth: maps scaled by 1 + this")


def source_inputs(args: argparse.Namespace) -> dict[str, str | None]:
    """The files and folders that :func:`add_source_options`' options read (option -> path, None when
    unused), which the output folder must stay apart from."""
    def path(spec: str, prefix: str) -> str | None:
        return spec[len(prefix):] if spec.startswith(prefix) else None

    return {"--checkpoint": args.checkpoint, "--depth": path(args.depth, "dir:"), "--init": path(args.init, "file:")}


def add_lengths_and_align(p: argparse.ArgumentParser) -> None:
    """KITTI segment lengths and the ATE alignment (``docvo run``, ``demo`` and ``eval``)."""
    p.add_argument("--lengths", type=float, nargs="+", default=None,
                   help="KITTI segment lengths in metres (None = 100..800 m scaled to the path length)")
    p.add_argument("--align", choices=ALIGN_METHODS, default=defaults(ExperimentSettings)["alignment"], help="alignment for ATE")


def add_threads(p: argparse.ArgumentParser, text: str = "CPU threads of torch, numba and BLAS together") -> None:
    """``--threads`` (default 1: the machines this runs on are shared, see :func:`set_threads`)."""
    p.add_argument("--threads", type=int, default=1, help=text)


def add_output_options(p: argparse.ArgumentParser, out: str) -> None:
    """Where and what ``docvo run`` and ``docvo demo`` write (defaults: :class:`ExperimentSettings`)."""
    run = defaults(ExperimentSettings)
    p.add_argument("--out", default=out, help="output directory (trajectories, metrics.json, plots, maps)")
    p.add_argument("--working-size", type=image_size, default=None,
                   help="resize images to WIDTHxHEIGHT before the correction (None = as stored)")
    add_lengths_and_align(p)
    p.add_argument("--error-map-frames", type=int, default=run["error_map_frames"], help="frames that get before/after error-map figures")
    p.add_argument("--map-stride", type=int, default=run["map_stride"], help="point-cloud map: every n-th pixel in each direction")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_threads(p, "CPU threads of torch, numba and BLAS; more than 1 only helps on an otherwise idle machine (threads "
                   "competing with other processes for the cores slow the correction down many times)")


def experiment_settings(args: argparse.Namespace, methods: Sequence[str]) -> ExperimentSettings:
    """The :class:`ExperimentSettings` of ``docvo run`` / ``docvo demo``."""
    return ExperimentSettings(
        methods=tuple(dict.fromkeys(methods)), depth=args.depth, checkpoint=args.checkpoint, depth_sigma=args.depth_sigma,
        depth_scale_bias=args.depth_scale_bias, init=args.init,
        pose_noise=PoseNoise(args.pose_scale_bias, args.pose_rotation_deg, args.pose_translation_m),
        config=correction_config(args), seed=args.seed, frames=args.frames, working_size=args.working_size,
        segment_lengths=None if args.lengths is None else tuple(args.lengths), alignment=args.align,
        error_map_frames=args.error_map_frames, map_stride=args.map_stride, progress=not args.no_progress,
    )


def set_threads(n: int) -> None:
    """:func:`docvo.threads.limit_threads` (torch, numba and BLAS together) after checking ``n >= 1``
    (imports torch and numba)."""
    if n < 1:
        raise ValueError(f"--threads must be >= 1, got {n}")
    from docvo.threads import limit_threads

    limit_threads(n)


def print_result(result: Any, started: float) -> None:
    """An experiment's table and where its outputs went."""
    print()
    print(result.table())
    print(f"\noutputs in {result.out_dir}/ (wall time {time.perf_counter() - started:.0f} s)")
