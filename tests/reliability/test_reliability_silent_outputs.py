"""Outputs that were silently wrong, or refused although valid (issue 37, class 4).

- ``--iterations 0`` returns the start: DOC and DOC+ (Adam and Gauss-Newton) report a history of
  the start alone, which the interface accepts; a study records the hypotheses themselves as the
  result, and ``docvo run`` exits 0 with trajectories identical to the initial poses' (a
  regression: the run failed with "returned a history of shape (1, 1, 4, 4)").
- ``render --depth-format png16`` beyond the format's 255.996 m: such pixels are written as 0
  (invalid), counted in ``meta.json`` and reported in one stderr line (they were clipped to 255.996 m,
  silently); and the ``depth/`` folder states its unit (``units.json``), so a copy of it alone used
  with ``--depth dir:`` is read in 1/256 m, not as millimetres (DOC RTE 2.18 % instead of 1.03 %).
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from docvo.cli import main
from docvo.data.kitti import KittiSequence
from docvo.correction.config import DOCConfig
from docvo.study.cases import pair_from_sequence, triplet_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.trials import run_trials
from docvo.synthetic.corridor import corridor_sequence

OPTIMIZERS = ["adam", "gauss-newton"]


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_zero_iterations_in_a_study_record_the_start(optimizer) -> None:
    """DOC on a pair and DOC+ on a triplet: one iterate (the start), no failure, every hypothesis
    kept, and the final errors are the perturbations' own."""
    seq = corridor_sequence(n_frames=3, size=(48, 16))
    table = make_table(rotation_deg=(1.0,), translation_m=(0.05,), trials=2, seed=0)
    config = DOCConfig(iterations=0, optimizer=optimizer)
    for case in (pair_from_sequence(seq, 2), triplet_from_sequence(seq, 2)):
        rec = run_trials(case, table, config)
        assert rec.failures == () and rec.rot_err_deg.shape == (1, len(table)), (case.name, rec.failures)
        assert rec.fell_back.all() and (rec.best_iteration == 0).all()
        assert np.allclose(rec.final_rot_deg, table.rot_deg, atol=1e-5) and np.allclose(rec.final_rot_deg, rec.rot_err_deg[0], atol=1e-5)
        assert np.allclose(rec.final_trans_m, rec.trans_err_m[0], atol=1e-6)


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_run_with_zero_iterations_writes_the_initial_poses(optimizer, tmp_path, capsys) -> None:
    """`docvo run analytic --iterations 0` exits 0; DOC's and DOC+'s trajectory files are the
    initial poses' byte for byte and their metrics are the initial poses' metrics."""
    out = tmp_path / "out"
    code = main(["run", "analytic", "--frames", "6", "--working-size", "104x32", "--iterations", "0", "--optimizer", optimizer,
                 "--error-map-frames", "0", "--no-progress", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    start = (out / "trajectory_none.kitti.txt").read_bytes()
    for name in ("doc", "doc_plus"):
        assert (out / f"trajectory_{name}.kitti.txt").read_bytes() == start, name
    results = json.loads((out / "metrics.json").read_text())["results"]
    for method in ("doc", "doc+"):
        for metric in ("rte_percent", "rre_deg_per_100m", "ate"):
            assert results[method][metric] == results["none"][metric], (method, metric)


def test_png16_render_of_a_plane_beyond_256_m_writes_it_invalid_and_says_so(tmp_path, capsys) -> None:
    """A plane about 400 m away (npy: 394-406 m) rendered as png16: every pixel is 0 (invalid), their
    number is in meta.json and in one warning line on stderr; the command still exits 0."""
    common = ["render", "--scene", "plane", "--param", "distance=400", "--param", "size=2000", "--frames", "2",
              "--size", "32x16", "--mono", "--channels", "rgb,depth", "--no-progress"]
    assert main([*common, "--out", str(tmp_path / "npy")]) == 0
    exact = np.stack([KittiSequence(tmp_path / "npy").depth(i) for i in range(2)])
    assert 390.0 < exact.min() and exact.max() < 410.0
    capsys.readouterr()
    assert main([*common, "--depth-format", "png16", "--out", str(tmp_path / "png")]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and err[0].startswith("docvo render: warning: 1024 depth pixels in 2 frame(s)") and "0 (invalid" in err[0], err
    meta = json.loads((tmp_path / "png" / "meta.json").read_text())
    assert meta["depth_beyond_range"]["pixels"] == exact.size == 1024
    assert all(not KittiSequence(tmp_path / "png").depth(i).any() for i in range(2))


def test_a_copied_png16_depth_folder_is_read_in_its_own_unit(tmp_path, capsys) -> None:
    """`docvo run RENDER --depth dir:COPY` with COPY a copy of a png16 render's depth/ folder (no
    meta.json beside it) gives the metrics of the render's own depth, bit for bit."""
    assert main(["render", "--scene", "boxes", "--size", "64x24", "--seed", "3", "--mono", "--frames", "4", "--no-progress",
                 "--depth-format", "png16", "--out", str(tmp_path / "seq")]) == 0
    shutil.copytree(tmp_path / "seq" / "depth", tmp_path / "copy")
    run = ["run", str(tmp_path / "seq"), "--method", "doc", "--iterations", "3", "--lengths", "0.1", "--error-map-frames", "0",
           "--no-progress"]
    assert main([*run, "--depth", "gt", "--out", str(tmp_path / "gt")]) == 0
    assert main([*run, "--depth", f"dir:{tmp_path / 'copy'}", "--out", str(tmp_path / "dir")]) == 0, capsys.readouterr().err
    gt, copy = (json.loads((tmp_path / d / "metrics.json").read_text())["results"]["doc"] for d in ("gt", "dir"))
    assert copy["ate"] == gt["ate"] and copy["rpe_trans"] == gt["rpe_trans"]
