"""Trials (docvo.study.trials): a table run batched, independent of chunking; DOC+ trials start the
previous pose at its truth. Methods through the interface: any object with ``name``, ``kind`` and
``__call__`` runs through ``run_trials`` like DOC; DOC itself goes through the interface unchanged; a
method that raises or returns a bad pose fails only the hypotheses it fails on, with a message naming
it and the row; extra method rows are labelled apart from the preset's. (Method specs and import
paths: tests/vo/test_method_registry.py.)"""

import numpy as np
import pytest
import torch

from docvo.correction.config import DOCConfig
from docvo.correction.doc_methods import DOCMethod
from docvo.correction.method_interface import MethodError, MethodResult, check_result
from docvo.study.cases import pair_from_sequence, triplet_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.trials import run_trials, with_methods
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


@pytest.fixture(scope="module")
def problems(seq):
    return pair_from_sequence(seq, 2), triplet_from_sequence(seq, 2)


class Truth:
    """Returns the true pose (it peeks at a global the test sets): the best a method can do."""

    name, kind = "oracle", "pair"
    T = None

    def __call__(self, p):
        return MethodResult(T=Truth.T.expand(p.batch, 4, 4).clone())


class Flaky:
    """Raises on hypotheses whose initial rotation exceeds 1.5 deg, and returns a scaled (non-rigid)
    pose on those between 0.75 and 1.5 deg; the others are returned unchanged."""

    name, kind = "flaky", "pair"

    def __call__(self, p):
        angle = torch.rad2deg(torch.arccos(((p.T_init[:, :3, :3].diagonal(dim1=1, dim2=2).sum(1) - 1) / 2).clamp(-1, 1)))
        if (angle > 1.5).any():
            raise RuntimeError("diverged")
        T = p.T_init.clone()
        T[angle > 0.75, :3, :3] *= 1.1
        return MethodResult(T=T)


def test_doc_through_the_interface_is_the_default(problems):
    """run_trials with DOCMethod(config) equals run_trials with config alone, bit for bit."""
    pair, _ = problems
    table = make_table((0.5,), (0.02,), trials=2, seed=1)
    cfg = DOCConfig(iterations=3)
    a = run_trials(pair, table, cfg)
    b = run_trials(pair, table, cfg, method=DOCMethod(cfg))
    assert np.array_equal(a.rot_err_deg, b.rot_err_deg) and np.array_equal(a.final_trans_m, b.final_trans_m)
    assert a.method == b.method == "doc" and a.rot_err_deg.shape == (4, 4)


def test_a_method_without_history_is_recorded_at_start_and_end(problems):
    """An oracle without history: two iterates (start, result), zero final error, no failures."""
    pair, _ = problems
    Truth.T = pair.T_gt[None].float()
    rec = run_trials(pair, make_table((1.0,), (0.05,), trials=3, seed=2), method=Truth())
    assert rec.rot_err_deg.shape == (2, 6) and rec.method == "oracle" and rec.failures == ()
    assert np.allclose(rec.final_rot_deg, 0, atol=1e-3) and np.allclose(rec.final_trans_m, 0, atol=1e-5)
    assert np.allclose(rec.rot_err_deg[0], rec.table.rot_deg, atol=1e-3)


def test_failures_are_isolated_and_named(problems):
    """Rows the method raises on or returns a non-rigid pose for fail (infinite final error, NaN
    iterates, a message naming the method, the problem and the row); the other rows keep their result."""
    pair, _ = problems
    table = make_table((0.5, 1.0, 2.0), (), trials=2, seed=3)
    rec = run_trials(pair, table, method=Flaky())
    bad = np.isinf(rec.final_rot_deg)
    assert list(bad) == [False, False, True, True, True, True]
    assert np.allclose(rec.final_rot_deg[~bad], 0.5, atol=1e-3)
    assert len(rec.failures) == 4 and all("'flaky'" in f and pair.name in f for f in rec.failures)
    assert sum("raised RuntimeError: diverged" in f for f in rec.failures) == 2
    assert sum("non-rigid" in f for f in rec.failures) == 2
    assert "table row 4" in " ".join(rec.failures) and np.isnan(rec.rot_err_deg[:, bad]).all()


def test_kind_and_shape_errors(problems):
    """A pair method on a triplet problem, or a result of the wrong shape, is a MethodError."""
    pair, triplet = problems
    table = make_table((0.5,), (), trials=1, seed=0)
    with pytest.raises(MethodError, match="is a pair method"):
        run_trials(triplet, table, method=Truth())
    with pytest.raises(MethodError, match=r"shape \(3, 4, 4\), expected \(2, 4, 4\)"):
        check_result("m", MethodResult(T=torch.eye(4).expand(3, 4, 4)), 2)
    with pytest.raises(MethodError, match="not a MethodResult"):
        check_result("m", torch.eye(4), 1)


def test_with_methods_labels():
    """Extra method rows follow the preset's under their spec; a spec that is already a label gets ``(spec)`` added."""
    rows = with_methods({"DOC": ("doc", DOCConfig())}, ("doc", "gauss-newton"))
    assert list(rows) == ["DOC", "doc", "gauss-newton"] and rows["gauss-newton"][0] == "gauss-newton"
    assert list(with_methods({"doc": ("doc", DOCConfig())}, ("doc",))) == ["doc", "doc (doc)"]
