"""The ``basin`` preset (docvo.study.presets.basin): its rows, the paper's DOC first as the reference,
its pre-declared claims on those rows, and the lines ``docvo study`` prints being the study's. The
preset's campaign end to end is in ``tests/study/test_presets_cli.py``; margins and the one family
of every pair preset in ``tests/study/presets/test_preset_claims.py``."""

from docvo.correction.config import DOCConfig
from docvo.study.intervals import t_interval
from docvo.study.presets.basin.cell import configurations
from docvo.study.presets.basin.report import CLAIMS, summary_lines
from docvo.study.report import study_lines


def test_rows_start_with_the_papers_doc_and_vary_one_thing_each():
    """The first row (the reference) is DOC with DOCConfig's defaults; the others change only the
    translation rate, the iterations, or the method (DOC+ with the default config)."""
    rows = configurations()
    (ref_label, (ref_method, ref)), *others = rows.items()
    base = DOCConfig()
    assert ref_method == "doc" and ref == base and ref_label == f"DOC lr={base.lr:g}"
    changed = {label: {k for k, v in vars(cfg).items() if v != getattr(base, k)} for label, (_, cfg) in others}
    assert list(changed.values()) == [{"lr_translation"}, {"iterations"}, set()]
    assert [method for _, (method, _) in others] == ["doc", "doc", "doc+"]


def test_claims_are_the_readmes_three_findings_against_the_papers_doc():
    """Each claim compares one changed row with the reference on success per cell: 60 iterations and
    the separate translation rate as superiority at 2 points (the latter's "no clear effect" is its
    two-sided no-effect reading), DOC+ as non-inferiority at 5 points."""
    (ref, lr_t, longer, doc_plus) = configurations()
    assert [(c.treatment, c.baseline, c.kind, c.margin) for c in CLAIMS] == [
        (longer, ref, "superiority", 0.02), (lr_t, ref, "superiority", 0.02), (doc_plus, ref, "non-inferiority", 0.05)]
    assert {c.metric for c in CLAIMS} == {"success_rate"} and all(c.primary and c.better == "higher" for c in CLAIMS)


def test_summary_lines_are_the_studys():
    """What ``docvo study`` prints for basin is :func:`docvo.study.report.study_lines` of its document."""
    doc = {"cells": ["street-seed0", "street-seed1"], "verdicts": [], "configurations": {"DOC lr=0.005": {
        "success_interval": t_interval([0.3, 0.5]).to_dict(), "median_final_rot_deg": 0.1, "median_final_trans_m": 0.01}}}
    assert summary_lines(doc) == study_lines(doc) and len(summary_lines(doc)) == 2
