"""Study harness: seeded tables, batched trials independent of chunking, complete outputs."""

import csv
import json

import numpy as np
import pytest
import torch

from docvo.correction.config import DOCConfig
from docvo.geometry.se3 import relative_pose_error
from docvo.study.perturbations import PerturbationTable, make_table
from docvo.study.cases import pair_from_sequence, triplet_from_sequence
from docvo.study.report import write_study
from docvo.study.success import SuccessCriterion
from docvo.study.trials import run_trials
from docvo.synthetic.corridor import corridor_sequence


@pytest.fixture(scope="module")
def seq():
    return corridor_sequence(n_frames=3, size=(96, 32))


def test_table_is_seeded_and_magnitudes_exact(tmp_path):
    """Same seed, same table; every row's perturbation has exactly its listed magnitudes."""
    a = make_table(rotation_deg=(0.5, 2), translation_m=(0.05,), combined=[(1.0, 0.1)], trials=5, seed=3)
    b = make_table(rotation_deg=(0.5, 2), translation_m=(0.05,), combined=[(1.0, 0.1)], trials=5, seed=3)
    assert np.array_equal(a.delta, b.delta) and len(a) == 20
    assert np.allclose(np.degrees(np.linalg.norm(a.delta[:, :3], axis=1)), a.rot_deg)
    assert np.allclose(np.linalg.norm(a.delta[:, 3:], axis=1), a.trans_m)
    T = a.apply(torch.eye(4, dtype=torch.float64))
    r, t = relative_pose_error(T, torch.eye(4, dtype=torch.float64))
    assert np.allclose(np.degrees(r.numpy()), a.rot_deg) and np.allclose(t.numpy(), a.trans_m)
    a.save(tmp_path / "p.csv")
    c = PerturbationTable.load(tmp_path / "p.csv")
    assert np.array_equal(c.delta, a.delta) and c.seed == 3 and list(c.kind) == list(a.kind)


def test_table_errors():
    """Bad magnitudes, no magnitude, or a malformed file give clear errors."""
    with pytest.raises(ValueError, match="rotation_deg"):
        make_table(rotation_deg=(-1,))
    with pytest.raises(ValueError, match="at least one"):
        make_table()
    with pytest.raises(FileNotFoundError, match="not found"):
        PerturbationTable.load("/nonexistent/table.csv")


def test_trials_do_not_depend_on_chunking(seq):
    """Trials run batched; splitting the table into chunks changes nothing (independent problems)."""
    p = pair_from_sequence(seq, 1)
    table = make_table(rotation_deg=(1.0,), translation_m=(0.05,), trials=3, seed=0)
    cfg = DOCConfig(iterations=4)
    a = run_trials(p, table, cfg, chunk=100)
    b = run_trials(p, table, cfg, chunk=2)
    assert np.allclose(a.final_rot_deg, b.final_rot_deg, atol=1e-4)
    assert np.allclose(a.rot_err_deg, b.rot_err_deg, atol=1e-4)
    assert a.rot_err_deg.shape == (5, 6)
    # Iterate 0 is the perturbation itself.
    assert np.allclose(a.init_rot_deg, table.rot_deg, atol=1e-3)


def test_triplet_trials_start_previous_pose_at_truth(seq):
    """DOC+ trials: errors are those of the current pose; the previous pose starts at its truth."""
    tp = triplet_from_sequence(seq, 2)
    table = make_table(rotation_deg=(1.0,), trials=2, seed=1)
    rec = run_trials(tp, table, DOCConfig(iterations=3))
    assert rec.method == "doc+" and np.allclose(rec.init_rot_deg, 1.0, atol=1e-3)


def test_write_study_outputs(seq, tmp_path):
    """CSV has one row per trial with its cell's scene and seed, the summary names the criterion and
    the perturbation seeds, the tables, timings and plots exist."""
    p = pair_from_sequence(seq, 1)
    table = make_table(rotation_deg=(0.5, 1.0), trials=2, seed=0)
    recs = [run_trials(p, table, DOCConfig(iterations=2, lr=lr), label=f"lr={lr}") for lr in (1e-3, 1e-2)]
    doc = write_study(tmp_path, recs, SuccessCriterion())
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert len(rows) == 8 and {r["label"] for r in rows} == {"lr=0.001", "lr=0.01"}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert {r["scene"] for r in rows} == {""} and {r["seed"] for r in rows} == {"0"}
    assert summary["criterion"] == {"rot_deg": 0.1, "trans_m": 0.02} and summary["perturbation_seeds"] == [0]
    assert set(summary["configurations"]) == {"lr=0.001", "lr=0.01"}
    assert "seconds" not in summary["configurations"]["lr=0.01"]  # timings are measurements: timings.json
    assert json.loads((tmp_path / "timings.json").read_text())["configurations"]["lr=0.01"]["seconds"] > 0
    for name in ("convergence_frequency.png", "error_per_iteration.png", "final_errors.png", "paired_differences.png",
                 "perturbations/seed0.csv", "summary.md"):
        assert (tmp_path / name).stat().st_size > 0
    assert doc["configurations"]["lr=0.01"]["config"]["lr"] == 0.01


def test_success_criterion():
    """Success needs both errors under their thresholds; thresholds must be positive."""
    c = SuccessCriterion(rot_deg=0.1, trans_m=0.02)
    assert c(np.array([0.05, 0.05, 0.2]), np.array([0.01, 0.03, 0.01])).tolist() == [True, False, False]
    with pytest.raises(ValueError, match="rot_deg"):
        SuccessCriterion(rot_deg=0)
