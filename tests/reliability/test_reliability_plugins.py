"""Plug-in isolation (issue 37, class 3): a plug-in method cannot change what the other methods of a
study or a run see, and every way it breaks the interface is a ``MethodError`` naming it.

A method that writes into its inputs (images, depth, ``K``, the hypotheses), calls ``sys.exit``,
returns an empty, complex or non-float field, or a field of the other kind (``T_pp_prev`` from a pair
method) leaves the built-in rows of the same study bit for bit as without it, has its own hypotheses
counted as failed with a message naming it and what is wrong, and makes the command exit 1 with one
line and no traceback, as for bad input; ``KeyboardInterrupt`` still stops everything.  The plug-ins
are the small classes below, imported by ``THIS_FILE:Name`` as a user's would be.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
import torch

from docvo.cli import main
from docvo.correction.config import DOCConfig
from docvo.correction.method_interface import MethodError, MethodResult, PairInput, call_method
from docvo.study.cases import pair_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.trials import run_configurations, run_trials
from docvo.synthetic.corridor import corridor_sequence

THIS_FILE = __file__


class WritesImages:
    """Darkens the previous image and doubles the current depth in place, then returns its start."""

    name, kind = "writes-images", "pair"

    def __call__(self, p):
        p.image_prev.mul_(0.5)
        p.depth_cur.mul_(2.0)
        return MethodResult(T=p.T_init.clone())


class ScalesK:
    """Scales the focal lengths of ``K`` in place (a resize done on the caller's tensor)."""

    name, kind = "scales-k", "pair"

    def __call__(self, p):
        p.K[:2] *= 2.0
        return MethodResult(T=p.T_init.clone())


class WritesHypotheses:
    """Moves its start hypotheses in place and returns them."""

    name, kind = "writes-hypotheses", "pair"

    def __call__(self, p):
        p.T_init[:, :3, 3] += 0.1
        return MethodResult(T=p.T_init)


class SwapsData:
    """Replaces the image's storage through ``.data`` (no in-place arithmetic at all)."""

    name, kind = "swaps-data", "pair"

    def __call__(self, p):
        p.image_cur.data = torch.zeros_like(p.image_cur)
        return MethodResult(T=p.T_init.clone())


class Exits:
    """Calls ``sys.exit(3)`` (a script's habit)."""

    name, kind = "exits", "pair"

    def __call__(self, p):
        sys.exit(3)


class EmptyLoss:
    """Returns an empty ``loss``."""

    name, kind = "empty-loss", "pair"

    def __call__(self, p):
        return MethodResult(T=p.T_init.clone(), loss=torch.empty(0))


class EmptyFellBack:
    """Returns an empty ``fell_back``."""

    name, kind = "empty-fell-back", "pair"

    def __call__(self, p):
        return MethodResult(T=p.T_init.clone(), fell_back=torch.empty(0, dtype=torch.bool))


class ComplexT:
    """Returns a complex-valued ``T`` (rigid in its real part)."""

    name, kind = "complex-t", "pair"

    def __call__(self, p):
        return MethodResult(T=p.T_init.to(torch.complex64))


class IntegerT:
    """Returns an integer ``T``."""

    name, kind = "integer-t", "pair"

    def __call__(self, p):
        return MethodResult(T=p.T_init.round().to(torch.int64))


class PairWithPrevious:
    """A pair method that also returns ``T_pp_prev`` (a triplet method's field)."""

    name, kind = "pair-with-previous", "pair"

    def __call__(self, p):
        yaw = torch.tensor([[0.0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
        return MethodResult(T=p.T_init.clone(), T_pp_prev=yaw.expand(p.batch, 4, 4).clone())


class OtherDevice:
    """Returns ``T`` on another device than its input's (``meta`` stands for a GPU here)."""

    name, kind = "other-device", "pair"

    def __call__(self, p):
        return MethodResult(T=torch.empty(p.batch, 4, 4, device="meta"))


class Interrupts:
    """Raises ``KeyboardInterrupt`` (the user pressed Ctrl-C inside the method)."""

    name, kind = "interrupts", "pair"

    def __call__(self, p):
        raise KeyboardInterrupt


#: plug-in class -> a fragment its MethodError must hold (besides the method's name).
BAD_PLUGINS = {
    WritesImages: "wrote into its input image_prev, depth_cur",
    ScalesK: "wrote into its input K",
    WritesHypotheses: "wrote into its input T_init",
    SwapsData: "wrote into its input image_cur",
    Exits: "called sys.exit(3)",
    EmptyLoss: "loss of shape (0,) (an empty tensor)",
    EmptyFellBack: "fell_back of shape (0,) (an empty tensor)",
    ComplexT: "T of dtype torch.complex64",
    IntegerT: "T of dtype torch.int64",
    PairWithPrevious: "returned T_pp_prev, but it is a pair method",
    OtherDevice: "returned T (meta), expected tensors on cpu",
}


@pytest.fixture(scope="module")
def pairs():
    seq = corridor_sequence(n_frames=3, size=(48, 16))
    return [pair_from_sequence(seq, 1), pair_from_sequence(seq, 2)]


TABLE = make_table(rotation_deg=(1.0,), translation_m=(0.02,), trials=2, seed=0)
CONFIG = DOCConfig(iterations=3)


def _doc_rows(records) -> list[tuple]:
    return [(r.problem, r.rot_err_deg.tobytes(), r.trans_err_m.tobytes(), r.final_rot_deg.tobytes(), r.loss.tobytes(), r.failures)
            for r in records if r.label == "DOC"]


@pytest.fixture(scope="module")
def doc_alone(pairs):
    """The DOC rows of a study without any plug-in."""
    return _doc_rows(run_configurations(pairs, TABLE, {"DOC": ("doc", CONFIG)}, progress=False))


@pytest.mark.parametrize("plugin", list(BAD_PLUGINS), ids=lambda c: c.name)
def test_a_bad_plugin_leaves_the_builtin_rows_unchanged_and_is_named(plugin, pairs, doc_alone):
    """Run first (its warm-up and its rows before DOC's), the plug-in leaves DOC's rows bit for bit
    as without it; every one of its hypotheses fails with a message naming it and what is wrong."""
    spec = f"{THIS_FILE}:{plugin.__name__}"
    records = run_configurations(pairs, TABLE, {"bad": (spec, CONFIG), "DOC": ("doc", CONFIG)}, progress=False)
    assert _doc_rows(records) == doc_alone
    for r in (r for r in records if r.label == "bad"):
        assert len(r.failures) == len(TABLE) and np.isinf(r.final_rot_deg).all()
        assert all(f"method {plugin.name!r}" in f and BAD_PLUGINS[plugin] in f for f in r.failures), r.failures[0]


def test_a_plugin_cannot_change_the_inputs_of_a_direct_call(pairs):
    """``call_method`` gives the method its own copy: the caller's tensors keep their values (and a
    write is named), so a pipeline's cached frames and ``K`` survive the method."""
    x = pairs[0].method_input(TABLE.apply(pairs[0].T_gt.double()).float())
    before = [t.clone() for t in (x.image_prev, x.depth_cur, x.K, x.T_init)]
    for plugin in (WritesImages, ScalesK, WritesHypotheses):
        with pytest.raises(MethodError, match=plugin.name):
            call_method(plugin(), x, " on the test pair")
    assert all(torch.equal(a, b) for a, b in zip(before, (x.image_prev, x.depth_cur, x.K, x.T_init)))


def test_keyboard_interrupt_still_stops_everything(pairs):
    """Ctrl-C inside a method is not a failed hypothesis: it stops the study."""
    with pytest.raises(KeyboardInterrupt):
        run_trials(pairs[0], TABLE, CONFIG, method=Interrupts())


def test_a_method_that_only_reads_is_unaffected(pairs):
    """The isolation is invisible to a well-behaved method: DOC through ``call_method`` returns what it
    returns called directly."""
    from docvo.correction.doc_methods import DOCMethod

    x = pairs[0].method_input(TABLE.apply(pairs[0].T_gt.double()).float())
    direct = DOCMethod(CONFIG)(PairInput(*(t.clone() if t is not None else None for t in
                                           (x.image_prev, x.image_cur, x.depth_prev, x.depth_cur, x.K, x.T_init, x.explain_prev, x.explain_cur))))
    result, ok = call_method(DOCMethod(CONFIG), x)
    assert bool(ok.all()) and torch.equal(result.T, direct.T) and torch.equal(result.history, direct.history)


@pytest.mark.parametrize("plugin", [WritesImages, Exits, EmptyLoss, EmptyFellBack, ComplexT, PairWithPrevious], ids=lambda c: c.name)
def test_docvo_run_stops_with_one_line_naming_the_plugin(plugin, tmp_path, capsys):
    """``docvo run`` with the plug-in beside DOC: exit 1, one line naming the plug-in and what is wrong,
    no traceback (a pair method's ``T_pp_prev`` is refused before it replaces the first pose)."""
    argv = ["run", "analytic", "--frames", "3", "--working-size", "48x16", "--method", f"{THIS_FILE}:{plugin.__name__}",
            "--no-progress", "--out", str(tmp_path / "out")]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and f"method {plugin.name!r}" in err and BAD_PLUGINS[plugin] in err, err


@pytest.mark.gl
@pytest.mark.parametrize("workers", ["0", "1"])
def test_a_study_with_an_exiting_plugin_reports_it_and_keeps_the_builtin_rows(workers, tmp_path, capsys, gl_context):
    """``docvo study --method`` with a plug-in calling ``sys.exit(3)`` (in-process, and in a worker
    process that it used to kill): the study completes, the built-in rows are those of a study without
    it, its hypotheses are listed as failed naming it, exit 1, no traceback."""
    import json

    toy = ["study", "--preset", "basin", "--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2",
           "--trials", "1", "--no-progress", "--workers", workers]
    assert main([*toy, "--out", str(tmp_path / "alone")]) == 0
    capsys.readouterr()
    assert main([*toy, "--method", f"{THIS_FILE}:Exits", "--out", str(tmp_path / "with")]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "method 'exits'" in err and "called sys.exit(3)" in err, err
    alone, with_ = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("alone", "with"))
    assert all(with_["configurations"][k] == v for k, v in alone["configurations"].items())
    assert with_["method_failures"] and all("'exits'" in f for f in with_["method_failures"])


@pytest.mark.parametrize("where", ["import", "construction"])
def test_a_plugin_exiting_while_it_loads_is_named(where, tmp_path, capsys):
    """A plug-in module that calls ``sys.exit`` at import, or a class that calls it in ``__init__``, is a
    one-line error naming the method spec (exit 1), not docvo exiting with the plug-in's status."""
    body = {"import": "import sys\nsys.exit(3)\n",
            "construction": "import sys\nclass M:\n    name, kind = 'm', 'pair'\n    def __init__(self):\n        sys.exit(3)\n"}[where]
    (tmp_path / "exiting.py").write_text(body)
    argv = ["run", "analytic", "--frames", "3", "--working-size", "48x16", "--method", f"{tmp_path / 'exiting.py'}:M",
            "--no-progress", "--out", str(tmp_path / "out")]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "exiting.py:M" in err and "SystemExit: 3" in err, err


def test_the_methods_digest_covers_the_helpers_a_plugin_imports(tmp_path, monkeypatch):
    """A campaign's methods digest (which keys its cells) changes when a helper module or package the
    plug-in imports changes, not when an unrelated file beside it does; docvo's own modules are left
    to the code digest."""
    from docvo.study.campaign import check_methods
    from docvo.study.import_closure import plugin_roots
    from docvo.study.registry import preset

    (tmp_path / "helper.py").write_text("SCALE = 1.0\n")
    (tmp_path / "hpkg").mkdir()
    (tmp_path / "hpkg" / "__init__.py").write_text("")
    (tmp_path / "hpkg" / "sub.py").write_text("OFFSET = 0.0\n")
    (tmp_path / "unrelated.py").write_text("X = 1\n")
    (tmp_path / "m.py").write_text("import helper\nfrom hpkg import sub\nfrom docvo.correction.method_interface import MethodResult\n"
                                   "class M:\n    name, kind = 'm', 'pair'\n    def __call__(self, p):\n"
                                   "        return MethodResult(T=p.T_init.clone())\n")
    monkeypatch.syspath_prepend(str(tmp_path))  # the helpers are importable, as with PYTHONPATH
    spec = f"{tmp_path / 'm.py'}:M"
    digest = lambda: check_methods("basin", preset("basin"), (spec,))  # noqa: E731
    first = digest()
    (tmp_path / "unrelated.py").write_text("X = 2\n")
    assert digest() == first
    (tmp_path / "helper.py").write_text("SCALE = 2.0\n")
    second = digest()
    assert second != first
    (tmp_path / "hpkg" / "sub.py").write_text("OFFSET = 0.5\n")
    assert digest() != second
    assert "docvo" not in plugin_roots(tmp_path / "m.py", "m")


class GradResult:
    """A well-behaved method whose returned tensors still require grad (it forgot ``detach``)."""

    name, kind = "grad-result", "pair"

    def __call__(self, p):
        T = p.T_init.clone().requires_grad_()
        history = torch.stack([T, T * 1])
        return MethodResult(T=T * 1, history=history, loss_history=history.sum((2, 3)) * 0, loss=history.sum((0, 2, 3)) * 0,
                            best_iteration=torch.ones(p.batch, dtype=torch.long), fell_back=torch.zeros(p.batch, dtype=torch.bool))


def test_a_result_that_requires_grad_is_recorded(pairs):
    """Fields that still require grad are read like any other (it was a RuntimeError from ``.numpy()``,
    exit 70): the hypotheses are recorded at their start, no failure."""
    rec = run_trials(pairs[0], TABLE, CONFIG, method=GradResult())
    assert rec.failures == () and np.allclose(rec.final_rot_deg, rec.init_rot_deg)
