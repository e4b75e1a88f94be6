"""Trials (docvo.study.trials): a table run batched, independent of chunking; DOC+ trials start the
previous pose at its truth."""

import numpy as np
import pytest

from docvo.correction.config import DOCConfig
from docvo.study.cases import pair_from_sequence, triplet_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.trials import run_trials
from docvo.synthetic.corridor import corridor_sequence


@pytest.fixture(scope="module")
def seq():
    return corridor_sequence(n_frames=3, size=(96, 32))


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
