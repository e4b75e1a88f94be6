"""Bad-input table over the ``docvo`` command line (in-process: ``docvo.cli.main``, the function).

The property checked for every row: the command exits with a non-zero status (1 for a user error
found while running, 2 for an argument the parser refuses), prints exactly one line on stderr that
starts with ``docvo COMMAND: error:`` and names the problem (the expected fragment), and prints no
traceback.
One subprocess test at the end checks the same on a real process (exit code and stderr bytes).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from docvo.cli import COMMANDS, main
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.damaged_files import png_claiming_size
from docvo.testing.dataset_layouts import write_kitti_odometry
from docvo.data.trajectory_files import write_kitti

# A run that gets past its checks costs well under a second: 3 frames of the 32x16 analytic corridor.
RUN = ["run", "analytic", "--frames", "3", "--working-size", "32x16", "--no-progress", "--method", "none", "--lengths", "1"]
STUDY = ["study", "--preset", "basin", "--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2", "--trials", "1",
         "--no-progress"]


def _files(tmp: Path) -> dict[str, str]:
    """Trajectory and data files the rows refer to as ``{name}``."""
    gt = np.tile(np.eye(4), (6, 1, 1))
    gt[:, 2, 3] = np.arange(6.0)
    write_kitti(tmp / "gt.txt", gt)
    write_kitti(tmp / "short.txt", gt[:4])
    (tmp / "nan.txt").write_text((tmp / "gt.txt").read_text().replace("0.000000000000000000e+00", "nan", 1))
    (tmp / "empty.txt").write_text("")
    (tmp / "comments.txt").write_text("# only a comment\n")
    (tmp / "binary.txt").write_bytes(bytes(range(256)))
    (tmp / "cols.txt").write_text("1 2 3\n")
    scaled = gt.copy()
    scaled[:, :3, :3] *= 2
    write_kitti_unchecked(tmp / "scaled.txt", scaled)
    static = np.tile(np.eye(4), (6, 1, 1))
    write_kitti(tmp / "static.txt", static)
    (tmp / "a_file").write_text("x")
    (tmp / "empty_dir").mkdir()
    (tmp / "not_a_sequence").mkdir()
    (tmp / "not_a_sequence" / "image_2").mkdir()
    # A valid 3-frame 24x16 sequence (the analytic corridor, every file present), and copies with one bad file.
    seq = write_kitti_odometry(corridor_sequence(3, (24, 16), seed=0), tmp / "seq", baseline=0.5, fps=10.0,
                               meta={"seed": 0, "frames": 3, "size": [24, 16]})
    for name, member, content in (("bad_calib", "calib.txt", b"P2: 1 2 3\n"), ("bad_poses", "poses.txt", b"\x80\x81"),
                                  ("bad_image", "image_2/000001.png", b"not a png"), ("bad_depth", "depth/000001.npy", b""),
                                  ("bad_meta", "meta.json", b"[1, 2]"), ("huge_image", "image_2/000001.png", png_claiming_size(100000, 100000))):
        shutil.copytree(seq, tmp / name)
        (tmp / name / member).write_bytes(content)
    (tmp / "depth4").mkdir()
    for i in range(4):
        np.save(tmp / "depth4" / f"{i}.npy", np.ones((16, 32), np.float32))
    return {"tmp": str(tmp), "unwritable": str(tmp / "a_file" / "out"), "proc": "/proc/docvo-cannot-write"}


def write_kitti_unchecked(path: Path, poses: np.ndarray) -> None:
    """KITTI text of ``poses`` without the writer's rigidity check (to make a malformed file)."""
    path.write_text("".join(" ".join(f"{v:.9e}" for v in T[:3].reshape(-1)) + "\n" for T in poses))


# (id, argv with {placeholders}, exit status, fragment of the one stderr line)
ROWS: list[tuple[str, list[str], int, str]] = [
    # --- parser-level (exit 2) -------------------------------------------------------------
    ("no command", [], 2, "required"),
    ("unknown command", ["fly"], 2, "invalid choice: 'fly'"),
    ("run/unknown method", ["run", "analytic", "--method", "dso"], 1, "unknown method(s) ['dso']"),
    ("run/size not WxH", ["run", "analytic", "--working-size", "big"], 2, "WIDTHxHEIGHT"),
    ("run/size zero", ["run", "analytic", "--working-size", "0x10"], 2, "positive"),
    ("run/frames not int", ["run", "analytic", "--frames", "three"], 2, "argument --frames: expected an integer >= 1, got 'three'"),
    ("run/lr not a number", ["run", "analytic", "--lr", "fast"], 2, "invalid float value"),
    ("run/unknown loss", ["run", "analytic", "--loss", "l2"], 2, "invalid choice: 'l2'"),
    ("run/unknown align", ["run", "analytic", "--align", "affine"], 2, "invalid choice: 'affine'"),
    ("eval/one file", ["eval", "{tmp}/gt.txt"], 2, "required: EST"),
    ("study/unknown preset", ["study", "--preset", "nope"], 2, "invalid choice: 'nope'"),
    ("study/no preset", ["study"], 2, "--preset"),
    ("train/unknown config", ["train", "--data", "x", "--out", "y", "--config", "huge"], 2, "invalid choice: 'huge'"),
    ("train/no data", ["train", "--out", "y"], 2, "--data"),
    ("render/no out", ["render"], 2, "--out"),
    ("render/param not KEY=VALUE", ["render", "--out", "{tmp}/r", "--param", "oops"], 2, "KEY=VALUE"),
    ("render/unknown shading", ["render", "--out", "{tmp}/r", "--shading", "toon"], 2, "invalid choice: 'toon'"),
    # --- run (exit 1) -----------------------------------------------------------------------
    ("run/missing data dir", ["run", "{tmp}/missing"], 1, "no such sequence directory"),
    ("run/data is a file", ["run", "{tmp}/gt.txt"], 1, "no such sequence directory"),
    ("run/empty data dir", ["run", "{tmp}/empty_dir"], 1, "not a sequence directory of a supported layout"),
    ("run/no images", ["run", "{tmp}/not_a_sequence"], 1, "no PNG images"),
    ("run/frames 1", [*RUN, "--frames", "1"], 1, "frames"),
    ("run/frames 0", [*RUN, "--frames", "0"], 2, "argument --frames: expected an integer >= 1"),
    ("run/frames -3", [*RUN, "--frames", "-3"], 2, "argument --frames: expected an integer >= 1, got '-3'"),
    ("run/pyramid-levels too many", [*RUN, "--pyramid-levels", "9"], 1, "pyramid_levels=9"),
    ("run/pyramid-levels 0", [*RUN, "--pyramid-levels", "0"], 1, "pyramid_levels must be an integer >= 1"),
    ("run/unknown optimizer", [*RUN, "--optimizer", "sgd"], 2, "invalid choice: 'sgd'"),
    ("run/lr 0", [*RUN, "--lr", "0"], 1, "DOCConfig.lr must be a positive finite"),
    ("run/lr nan", [*RUN, "--lr", "nan"], 1, "DOCConfig.lr must be a positive finite"),
    ("run/lr inf", [*RUN, "--lr", "inf"], 1, "DOCConfig.lr must be a positive finite"),
    ("run/lr negative", [*RUN, "--lr", "-0.1"], 1, "DOCConfig.lr must be a positive finite"),
    ("run/lr-translation 0", [*RUN, "--lr-translation", "0"], 1, "lr_translation"),
    ("run/iterations -1", [*RUN, "--iterations", "-1"], 1, "DOCConfig.iterations"),
    ("run/alpha 2", [*RUN, "--alpha", "2"], 1, "DOCConfig.alpha"),
    ("run/prev-lr-scale 0", [*RUN, "--prev-lr-scale", "0"], 1, "DOCConfig.prev_lr_scale"),
    ("run/threads 0", [*RUN, "--threads", "0"], 1, "--threads must be >= 1"),
    ("run/pose-scale-bias -1", [*RUN, "--pose-scale-bias", "-1"], 1, "scale_bias"),
    ("run/pose-rotation-deg nan", [*RUN, "--pose-rotation-deg", "nan"], 1, "rotation_deg"),
    ("run/pose-translation-m -1", [*RUN, "--pose-translation-m", "-1"], 1, "translation_m"),
    ("run/depth-sigma -1", [*RUN, "--depth", "noisy", "--depth-sigma", "-1"], 1, "sigma"),
    ("run/depth-scale-bias -1", [*RUN, "--depth", "noisy", "--depth-scale-bias", "-1"], 1, "scale bias"),
    ("run/unknown depth", [*RUN, "--depth", "lidar"], 1, "unknown depth source 'lidar'"),
    ("run/depth dir missing", [*RUN, "--depth", "dir:{tmp}/missing"], 1, "no such depth directory"),
    ("run/depth dir empty", [*RUN, "--depth", "dir:{tmp}/empty_dir"], 1, "no .npy or .png depth maps"),
    ("run/unknown init", [*RUN, "--init", "orb"], 1, "unknown initial pose source 'orb'"),
    ("run/init file missing", [*RUN, "--init", "file:{tmp}/missing.txt"], 1, "no such trajectory file"),
    ("run/init file malformed", [*RUN, "--init", "file:{tmp}/cols.txt"], 1, "cols.txt:1"),
    ("run/init file binary", [*RUN, "--init", "file:{tmp}/binary.txt"], 1, "binary.txt"),
    ("run/init file NaN", [*RUN, "--init", "file:{tmp}/nan.txt"], 1, "nan.txt:1"),
    ("run/init file empty", [*RUN, "--init", "file:{tmp}/empty.txt"], 1, "no poses"),
    ("run/init file too short", [*RUN, "--frames", "5", "--init", "file:{tmp}/short.txt"], 1, "has 4 poses, the sequence has 5"),
    ("run/init network no checkpoint", [*RUN, "--init", "network"], 1, "(--checkpoint)"),
    ("run/checkpoint missing", [*RUN, "--depth", "network", "--checkpoint", "{tmp}/missing.pt"], 1, "missing.pt"),
    ("run/checkpoint not a checkpoint", [*RUN, "--depth", "network", "--checkpoint", "{tmp}/binary.txt"], 1, "binary.txt"),
    ("run/lengths negative", [*RUN, "--lengths", "-1"], 1, "segment_lengths must be distinct positive finite numbers, got [-1.0] (--lengths)"),
    ("run/lengths zero", [*RUN, "--lengths", "0"], 1, "segment_lengths"),
    ("run/lengths nan", [*RUN, "--lengths", "nan"], 1, "segment_lengths"),
    ("run/lengths repeated", [*RUN, "--lengths", "1", "1"], 1, "distinct"),
    ("run/error-map-frames -1", [*RUN, "--error-map-frames", "-1"], 1, "error_map_frames must be >= 0, got -1 (--error-map-frames)"),
    ("run/map-stride 0", [*RUN, "--map-stride", "0"], 1, "map_stride must be >= 1, got 0 (--map-stride)"),
    ("run/out under a file", [*RUN, "--out", "{unwritable}"], 1, "a_file"),
    ("run/out in /proc", [*RUN, "--out", "{proc}"], 1, "docvo-cannot-write"),
    ("run/frames beyond the sequence", ["run", "{tmp}/seq", "--frames", "9", "--no-progress"], 1, "between 2 and 3 (the sequence length), got 9 (--frames)"),
    ("run/bad calib.txt", ["run", "{tmp}/bad_calib", "--no-progress"], 1, "calib.txt:1: P2 needs 12 numbers"),
    ("run/poses.txt not text", ["run", "{tmp}/bad_poses", "--no-progress"], 1, "poses.txt: cannot read"),
    ("run/meta.json not an object", ["run", "{tmp}/bad_meta", "--no-progress"], 1, "meta.json: expected a JSON object"),
    ("run/image not a PNG", ["run", "{tmp}/bad_image", "--no-progress", "--method", "none", "--lengths", "0.5"], 1,
     "unreadable image"),
    ("run/image header past OpenCV's pixel limit", ["run", "{tmp}/huge_image", "--no-progress", "--method", "none", "--lengths", "0.5"], 1,
     "000001.png: pixels <= CV_IO_MAX_IMAGE_PIXELS"),
    ("run/depth file empty", ["run", "{tmp}/bad_depth", "--no-progress", "--method", "doc", "--lengths", "0.5"], 1,
     "000001.npy: not a valid .npy"),
    ("run/depth dir of RGB PNGs", ["run", "{tmp}/seq", "--no-progress", "--depth", "dir:{tmp}/seq/image_3"], 1,
     "expected a 16-bit one-channel depth PNG"),
    # --- eval -------------------------------------------------------------------------------
    ("eval/missing gt", ["eval", "{tmp}/missing.txt", "{tmp}/gt.txt"], 1, "no such trajectory file"),
    ("eval/missing est", ["eval", "{tmp}/gt.txt", "{tmp}/missing.txt"], 1, "no such trajectory file"),
    ("eval/gt is a directory", ["eval", "{tmp}/empty_dir", "{tmp}/gt.txt"], 1, "no such trajectory file"),
    ("eval/lengths differ", ["eval", "{tmp}/gt.txt", "{tmp}/short.txt", "--lengths", "1"], 1, "short.txt has 4; without timestamps"),
    ("eval/NaN", ["eval", "{tmp}/gt.txt", "{tmp}/nan.txt", "--lengths", "1"], 1, "nan.txt:1"),
    ("eval/empty", ["eval", "{tmp}/gt.txt", "{tmp}/empty.txt"], 1, "no poses"),
    ("eval/only comments", ["eval", "{tmp}/comments.txt", "{tmp}/gt.txt"], 1, "no poses"),
    ("eval/binary", ["eval", "{tmp}/binary.txt", "{tmp}/gt.txt"], 1, "binary.txt"),
    ("eval/columns", ["eval", "{tmp}/cols.txt", "{tmp}/gt.txt"], 1, "cols.txt:1"),
    ("eval/non-rigid", ["eval", "{tmp}/gt.txt", "{tmp}/scaled.txt", "--lengths", "1"], 1, "scaled.txt:1"),
    ("eval/static ground truth", ["eval", "{tmp}/static.txt", "{tmp}/gt.txt", "--lengths", "1"], 1, "coincide"),
    ("eval/lengths negative", ["eval", "{tmp}/gt.txt", "{tmp}/gt.txt", "--lengths", "-5"], 1, "segment lengths"),
    # --- render / demo ----------------------------------------------------------------------
    ("render/unknown scene", ["render", "--scene", "moon", "--frames", "2", "--out", "{tmp}/r"], 1, "unknown scene 'moon'"),
    ("render/frames 0", ["render", "--scene", "plane", "--frames", "0", "--size", "16x8", "--out", "{tmp}/r"], 2, "argument --frames"),
    ("render/frames -2", ["render", "--scene", "plane", "--frames", "-2", "--size", "16x8", "--out", "{tmp}/r"], 2, "argument --frames"),
    ("render/fps nan (NaN times, non-strict JSON)", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--fps", "nan",
                                                   "--out", "{tmp}/r"], 2, "argument --fps: expected a positive finite number, got 'nan'"),
    ("render/fps 0 (was ignored)", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--fps", "0", "--out", "{tmp}/r"], 2,
     "argument --fps: expected a positive finite number, got '0'"),
    ("render/fps inf", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--fps", "inf", "--out", "{tmp}/r"], 2, "argument --fps"),
    ("render/seed -1", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--seed", "-1", "--out", "{tmp}/r"], 2,
     "argument --seed: expected an integer >= 0, got '-1'"),
    ("render/exposure-std 50 (every frame saturated)", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--exposure-std", "50",
                                                      "--out", "{tmp}/r"], 1, "exposure_std must be a number in [0, 1], got 50.0"),
    ("render/brightness-std 2 (black or white)", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--brightness-std", "2",
                                                "--out", "{tmp}/r"], 1, "brightness_std must be a number in [0, 0.5]"),
    ("render/noise-std inf", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--noise-std", "inf", "--out", "{tmp}/r"], 2,
     "argument --noise-std"),
    ("run/seed -1", [*RUN, "--seed", "-1"], 2, "argument --seed: expected an integer >= 0"),
    ("train/seed -1", ["train", "--data", "{tmp}/missing", "--out", "{tmp}/t", "--seed", "-1"], 2, "argument --seed: expected an integer >= 0"),
    ("run/depth folder with a map more than frames", [*RUN, "--depth", "dir:{tmp}/depth4"], 1, "4 depth maps for 3 frames"),
    ("run/working-size beyond memory", [*RUN, "--working-size", "100000x100000"], 1,
     "working_size=100000x100000 needs at least 800 GB of memory"),
    ("study/size beyond the renderer", [*STUDY, "--size", "200000x100000", "--out", "{tmp}/s"], 2, "each side at most 16384 pixels"),
    ("study/trials beyond memory", [*STUDY, "--trials", "1000000000000", "--out", "{tmp}/s"], 1, "trials=1000000000000 needs at least"),
    ("train/batch-size beyond memory", ["train", "--data", "{tmp}/seq", "--out", "{tmp}/t", "--batch-size", "1000000000",
                                        "--no-progress"], 1, "batch_size=1000000000 at 192x64 needs at least"),
    ("render/param a billion cars", ["render", "--scene", "street", "--frames", "2", "--size", "16x8", "--param", "n_moving_cars=1000000000",
                                     "--out", "{tmp}/r"], 1, "n_moving_cars=1000000000: expected a count in [0, 1000]"),
    ("render/param of the wrong type", ["render", "--scene", "street", "--frames", "2", "--size", "16x8", "--param", "speed=fast",
                                        "--out", "{tmp}/r"], 1, "parameter speed='fast': expected a finite number"),
    ("render/unknown param", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--param", "warp_drive=1",
                              "--out", "{tmp}/r"], 1, "warp_drive"),
    ("render/noise-std -1", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--noise-std", "-1",
                             "--out", "{tmp}/r"], 2, "argument --noise-std: expected a finite number >= 0"),
    ("render/baseline nan", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--baseline", "nan",
                             "--out", "{tmp}/r"], 2, "argument --baseline: expected a positive finite number, got 'nan'"),
    ("render/out under a file", ["render", "--scene", "plane", "--frames", "2", "--size", "16x8", "--out", "{unwritable}"], 1,
     "a_file"),
    ("demo/unknown scene", ["demo", "--scene", "moon", "--frames", "3", "--size", "16x8", "--data", "{tmp}/d2", "--out", "{tmp}/o2",
                            "--no-progress"], 1, "unknown scene 'moon'"),
    ("demo/frames 0", ["demo", "--scene", "plane", "--frames", "0", "--size", "16x8", "--data", "{tmp}/d", "--out", "{tmp}/o",
                       "--no-progress"], 2, "argument --frames"),
    ("demo/frames 2", ["demo", "--scene", "plane", "--frames", "2", "--size", "16x8", "--data",
                            "{tmp}/d3", "--out", "{tmp}/o3", "--no-progress"], 1, "DOC+ uses three frames"),
    # --- study ------------------------------------------------------------------------------
    ("study/pairs out of range", [*STUDY, "--pairs", "9", "--out", "{tmp}/s"], 1, "--pairs"),
    ("study/pairs 1", [*STUDY, "--pairs", "1", "--out", "{tmp}/s"], 1, "--pairs"),
    ("study/trials 0", [*STUDY, "--trials", "0", "--out", "{tmp}/s"], 2, "argument --trials: expected an integer >= 1"),
    ("study/frames 1", [*STUDY, "--frames", "1", "--out", "{tmp}/s"], 1, "--pairs"),
    ("study/unknown scene", [*STUDY, "--scene", "moon", "--out", "{tmp}/s"], 1, "unknown scene 'moon'"),
    ("study/threads 0", [*STUDY, "--threads", "0", "--out", "{tmp}/s"], 1, "--threads must be >= 1"),
    ("study/out under a file", [*STUDY, "--out", "{unwritable}"], 1, "a_file"),
    # --- train ------------------------------------------------------------------------------
    ("train/out under a file", ["train", "--data", "{tmp}/seq", "--out", "{unwritable}", "--no-progress"], 1, "a_file"),
    ("train/data with a bad file", ["train", "--data", "{tmp}/bad_calib", "--out", "{tmp}/t2", "--no-progress"], 1, "calib.txt"),
    ("train/resume with nothing to resume", ["train", "--data", "{tmp}/seq", "--out", "{tmp}/t3", "--resume", "--no-progress"], 1,
     "nothing to resume"),
    ("train/missing data", ["train", "--data", "{tmp}/missing", "--out", "{tmp}/t", "--no-progress"], 1, "missing"),
    ("train/data not a sequence", ["train", "--data", "{tmp}/empty_dir", "--out", "{tmp}/t", "--no-progress"], 1,
     "not a sequence directory of a supported layout"),
    ("train/steps 0", ["train", "--data", "{tmp}/missing", "--out", "{tmp}/t", "--steps", "0"], 1, "steps"),
    ("train/batch-size 0", ["train", "--data", "{tmp}/missing", "--out", "{tmp}/t", "--batch-size", "0"], 2, "argument --batch-size: expected an integer >= 1"),
    ("train/threads -1", ["train", "--data", "{tmp}/missing", "--out", "{tmp}/t", "--threads", "-1"], 1, "num_threads must be >= 0 (0 = the libraries' defaults), got -1 (--threads)"),
    ("train/resume without checkpoint", ["train", "--data", "{tmp}/missing", "--out", "{tmp}/t", "--resume"], 1, "missing"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, str]:
    return _files(tmp_path_factory.mktemp("cli-bad"))


@pytest.mark.parametrize("case_id,argv,status,fragment", ROWS, ids=[r[0] for r in ROWS])
def test_cli_bad_input_is_one_line(case_id, argv, status, fragment, files, capsys, tmp_path, monkeypatch) -> None:
    """Non-zero exit (1 user error, 2 parser), one stderr line ``docvo COMMAND: error: ...`` that names the problem."""
    monkeypatch.chdir(tmp_path)  # rows without --out write to the default out/..., which must not be the repository's
    argv = [a.format(**files) for a in argv]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse exits; every other error must come back as a status
        code = e.code
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == status, err
    assert len(lines) == 1, err
    command = argv[0] if argv and argv[0] in COMMANDS else None
    assert lines[0].startswith(f"docvo {command}: error: " if command else "docvo: error: ") and "Traceback" not in err
    assert fragment in lines[0], lines[0]


@pytest.mark.parametrize("command", [["render", "--scene", "plane", "--frames", "2", "--size", "16x8"],
                                     ["study", "--preset", "basin", "--scene", "plane", "--size", "16x8", "--frames", "4",
                                      "--pairs", "2", "--trials", "1", "--no-progress", "--workers", "0"]])
def test_no_opengl_is_one_line(command, tmp_path, capsys, monkeypatch) -> None:
    """Without an off-screen GL context (GLUnavailableError, a RuntimeError), render and study exit 1
    with one line naming the problem (study: and the cell it stopped) instead of a traceback (the
    study runs in this process, where the context is patched away)."""
    import sim.render
    from sim.gl import GLUnavailableError

    def no_gl(*args, **kwargs):
        raise GLUnavailableError("no EGL or OSMesa context (set SIM_GL_PLATFORM)")

    monkeypatch.setattr(sim.render.Renderer, "__init__", no_gl)
    assert main([*command, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    prefix = "task 'plane-seed0' failed: GLUnavailableError: " if command[0] == "study" else ""
    assert len(err) == 1 and err[0] == f"docvo {command[0]}: error: {prefix}no EGL or OSMesa context (set SIM_GL_PLATFORM)"


def test_row_ids_are_unique() -> None:
    """Each row is a distinct input."""
    assert len({r[0] for r in ROWS}) == len(ROWS)


def test_a_real_process_prints_one_line_and_exits_non_zero(tmp_path) -> None:
    """Out of process (what a shell sees): a user error exits 1 with one stderr line, no traceback."""
    missing = str(tmp_path / "missing")
    out = subprocess.run([sys.executable, "-m", "docvo.cli", "eval", missing, missing], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and out.stderr.count("\n") == 1, out.stderr
    assert out.stderr.startswith("docvo eval: error:") and "no such trajectory file" in out.stderr and "Traceback" not in out.stderr
