"""The optimizers-sequence report on synthetic cells (no rendering): the README's findings as
pre-declared claims with absolute margins, judged as one family over both scenes; a claim whose
rows a campaign lacks is listed as untested, never dropped silently."""

import numpy as np

from docvo.study.presets.optimizers_sequence import report as osr
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE, SEQUENCE_OPTIMIZERS, row_label
from docvo.study.settings import PresetSettings, StudyScene

CONFIG = {"Adam": "adam", "Gauss-Newton": "gauss-newton", "Levenberg-Marquardt": "levenberg-marquardt"}


def cell(k, scale=1.0, levels=(1, 3)):
    """Cell ``k``: Gauss-Newton with 3 levels best (RTE 0.5, ATE 1 cm), every other row worse."""
    rng = np.random.default_rng(k)

    def row(noise, method, optimizer, lv, rte):
        rte = scale * (rte + 0.01 * rng.standard_normal())
        return {"rte_percent": rte, "rre_deg_per_100m": 3 * rte, "ate": {"rmse": rte / 50}, "rpe_trans": {"rmse": 0.01},
                "rpe_rot": {"rmse": 0.1}, "noise": noise, "method": method, "optimizer": optimizer and CONFIG[optimizer], "levels": lv,
                "fell_back": 0}

    rows = {}
    for noise in SEQUENCE_NOISE:
        rows[row_label(noise, "none", None, None)] = row(noise, "none", None, None, 6.0)
        for method in ("doc", "doc+"):
            for o in SEQUENCE_OPTIMIZERS:
                for lv in levels:
                    rte = 0.5 if (o, lv) == ("Gauss-Newton", 3) else (1.0 if o == "Adam" else 1.5 if lv == 1 else 0.8)
                    rows[row_label(noise, method, o, lv)] = row(noise, method, o, lv, rte)
    return {"rows": rows, "seconds": {}, "segment_lengths": [1.0], "scene": {}}


def done(scenes=("street", "room"), seeds=range(1000, 1011), **kw):
    return [(StudyScene(scene=sc, seed=s), cell(s, **kw)) for sc in scenes for s in seeds]


def test_optimizers_sequence_claims_are_one_family_with_declared_margins(tmp_path):
    """Street claims are decided on RTE (0.05 points) with ATE secondary (3 mm), room claims on ATE
    (3 mm); doubling every value leaves the margins as declared; the primary tests of both scenes
    form one Holm family (1 + 3 on the street, 10 + 2 in the room)."""
    for c in (c for cs in osr.CLAIMS.values() for c in cs):
        assert c.margin == {"rte_percent": 0.05, "ate_rmse_m": 0.003}[c.metric]
    assert {c.metric for c in osr.CLAIMS["room"]} == {"ate_rmse_m"}
    assert {c.metric for c in osr.CLAIMS["street"] if c.primary} == {"rte_percent"}
    for scale in (1.0, 2.0):
        doc = osr.report(tmp_path / str(scale), PresetSettings(), done(scale=scale))
        assert [v["margin"] for v in doc["verdicts"]] == [c.margin for scene in ("street", "room") for c in osr.CLAIMS[scene]]
        primary = [v for v in doc["verdicts"] if v["role"] == "primary"]
        assert len(primary) == 16 and {v["family_size"] for v in primary} == {16} and doc["untested_claims"] == []


def test_optimizers_sequence_verdicts_follow_the_data(tmp_path):
    """With GN on 3 levels best everywhere (11 confirmatory cells a scene): every 'GN with 3 levels
    beats ...' room test holds, and 'Adam beats GN on one level at 3x noise' (Adam is better here
    too) holds; the table and rule are written."""
    doc = osr.report(tmp_path, PresetSettings(), done())
    assert doc["confirmatory"] is True
    room = [v for v in doc["verdicts"] if v["where"] == "room"]
    assert {v["verdict"] for v in room if v["claim"] == "GN with 3 levels is best in the room"} == {"holds"}
    assert {v["verdict"] for v in room if v["claim"].startswith("one-level")} == {"holds"}
    text = (tmp_path / "optimizers_sequence.md").read_text()
    assert "one family of" in text and "Rule:" in text


def test_claims_a_campaign_cannot_test_are_listed(tmp_path):
    """A street-only campaign on an image that fits 2 levels (no 3-level rows) tests the one claim
    it has rows for and lists every other as untested, with the reason."""
    doc = osr.report(tmp_path, PresetSettings(), done(scenes=("street",), seeds=range(1000, 1003), levels=(1, 2)))
    assert {v["claim"] for v in doc["verdicts"]} == {"GN beats Adam at the demo noise"}
    reasons = {u["reason"] for u in doc["untested_claims"]}
    assert "scene room not in the campaign" in reasons and any(r.startswith("no row 3x noise: DOC") for r in reasons)
    assert "Not tested:" in (tmp_path / "optimizers_sequence.md").read_text()
