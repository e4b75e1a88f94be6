"""Outputs that were silently wrong, or refused although valid (issue 37, class 4).

- ``--iterations 0`` returns the start: DOC and DOC+ (Adam and Gauss-Newton) report a history of
  the start alone, which the interface accepts; a study records the hypotheses themselves as the
  result, and ``docvo run`` exits 0 with trajectories identical to the initial poses' (a
  regression: the run failed with "returned a history of shape (1, 1, 4, 4)").
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from docvo.cli import main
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
