"""The method interface in studies: any object with ``name``, ``kind`` and ``__call__`` runs through
``run_trials`` like DOC; DOC itself goes through the interface unchanged; a method that raises or
returns a bad pose fails only the hypotheses it fails on, with a message naming it and the row;
import paths (module and file) resolve, and bad ones say what is wrong."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
import torch

from docvo.correction.config import DOCConfig
from docvo.correction.doc_methods import DOCMethod
from docvo.correction.method_interface import MethodError, MethodResult, check_result
from docvo.geometry.se3 import pose_exp
from docvo.geometry.validation import rigid_mask
from docvo.study.cases import pair_from_sequence, triplet_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.trials import run_trials, with_methods
from docvo.synthetic.corridor import corridor_sequence
from docvo.vo.method_registry import list_methods, make_method, register_method, source_digest


@pytest.fixture(scope="module")
def problems():
    seq = corridor_sequence(n_frames=3, size=(96, 32))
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


def test_rigidity_check():
    """Rigid poses pass; scaled, sheared, non-finite or wrong-bottom-row ones do not."""
    T = pose_exp(torch.tensor([[0.3, -0.2, 0.1, 1.0, 2.0, -3.0]], dtype=torch.float64)).repeat(5, 1, 1)
    T[1, :3, :3] *= 1.01
    T[2, 0, 1] += 0.01
    T[3, 0, 3] = float("nan")
    T[4, 3, 0] = 0.5
    assert rigid_mask(T).tolist() == [True, False, False, False, False]


def test_registry_builtins_and_registration():
    assert {"doc", "doc+", "gauss-newton", "levenberg-marquardt"} <= set(list_methods())
    gn = make_method("gauss-newton", DOCConfig(iterations=4))
    assert gn.kind == "pair" and gn.config.optimizer == "gauss-newton" and gn.config.iterations == 4
    register_method("test-oracle", lambda config: Truth())
    assert make_method("test-oracle").name == "oracle"
    with pytest.raises(ValueError, match="built-in"):
        register_method("doc", lambda c: Truth())
    with pytest.raises(ValueError, match="unknown method 'nope'.*import path"):
        make_method("nope")


def test_import_paths(tmp_path, monkeypatch):
    """``file.py:Name`` and ``module:Name`` resolve (a class is instantiated); a missing file,
    module, attribute or a non-method say which."""
    f = tmp_path / "my_method.py"
    f.write_text(textwrap.dedent('''
        from docvo.correction.method_interface import MethodResult
        class Mine:
            name, kind = "mine", "pair"
            def __call__(self, p):
                return MethodResult(T=p.T_init)
        not_a_method = 3
    '''))
    assert make_method(f"{f}:Mine").name == "mine"
    monkeypatch.syspath_prepend(str(tmp_path))
    assert make_method("my_method:Mine").name == "mine"
    assert len(source_digest(f"{f}:Mine")) == 64 and source_digest("doc") == ""
    with pytest.raises(MethodError, match="no file"):
        make_method(f"{tmp_path}/missing.py:Mine")
    with pytest.raises(MethodError, match="cannot import module 'no_such_module_xyz'"):
        make_method("no_such_module_xyz:Mine")
    with pytest.raises(MethodError, match="has no 'Other'.*Mine"):
        make_method(f"{f}:Other")
    with pytest.raises(MethodError, match="not a pose-correction method"):
        make_method(f"{f}:not_a_method")


def test_an_edited_method_file_is_imported_afresh(tmp_path):
    """A file-path method reflects the file as it is now (a notebook edits its method and resolves it
    again): an added class resolves and a changed one runs its new code."""
    f = tmp_path / "edited.py"
    body = 'from docvo.correction.method_interface import MethodResult\nclass A:\n    name, kind = "{}", "pair"\n' \
           '    def __call__(self, p):\n        return MethodResult(T=p.T_init)\n'
    f.write_text(body.format("first"))
    assert make_method(f"{f}:A").name == "first"
    f.write_text(body.format("second") + body.replace("class A", "class B").format("b"))
    assert make_method(f"{f}:A").name == "second" and make_method(f"{f}:B").name == "b"


def test_with_methods_labels():
    rows = with_methods({"DOC": ("doc", DOCConfig())}, ("doc", "gauss-newton"))
    assert list(rows) == ["DOC", "doc", "gauss-newton"] and rows["gauss-newton"][0] == "gauss-newton"
    assert list(with_methods({"doc": ("doc", DOCConfig())}, ("doc",))) == ["doc", "doc (doc)"]
