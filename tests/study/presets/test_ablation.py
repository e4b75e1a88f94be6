"""The ``ablation`` preset (docvo.study.presets.ablation): per scene, Table III's rows with RTE, RRE and
ATE, and the paper's four claims judged on each metric, through ``docvo study`` at toy size (rendered
scenes: needs GL)."""

import json

import pytest

from docvo.cli import main

TOY = ["--size", "64x24", "--frames", "4", "--pairs", "2", "3", "--trials", "1", "--no-progress", "--workers", "0"]


@pytest.mark.gl
def test_ablation_preset_rows(tmp_path):
    """The ablation writes, per scene, Table III's eight rows, the d_m sweep and the initial poses,
    each with RTE, RRE and ATE per cell and their means, and judges the five claims on each metric
    (RTE primary) at the declared margins (one cell per scene: every verdict inconclusive)."""
    assert main(["study", "--preset", "ablation", "--sequence-frames", "5", "--scene", "street", "street-occluders",
                 "--out", str(tmp_path), *TOY]) == 0
    doc = json.loads((tmp_path / "ablation.json").read_text())
    assert list(doc["per_scene"]) == ["street", "street-occluders"]
    for r in doc["per_scene"].values():
        assert len(r["rows"]) == 12 and {"(f) d_m = 2 m", "(f) no d_m"} <= set(r["rows"])
        assert all(set(row["metrics"]) == {"rte_percent", "rre_deg_per_100m", "ate_rmse_m"} for row in r["rows"].values())
    assert len(doc["verdicts"]) == 2 * 15 and {v["verdict"] for v in doc["verdicts"]} == {"inconclusive"}
    assert {v["margin"] for v in doc["verdicts"] if v["metric"] == "rte_percent"} == {0.05}
    text = (tmp_path / "ablation.md").read_text()
    assert "## street-occluders" in text and "Verdicts per claim and scene" in text
    assert (tmp_path / "ablation_differences.png").is_file()


def test_ablation_runs_on_every_variant_by_default():
    from docvo.study.registry import PRESETS

    assert PRESETS["ablation"].default_scenes == ("street", "street-occluders", "street-traffic", "street-busy", "street-glossy",
                                                  "street-exposure")


# The report on synthetic cells (no rendering): every claim's margins, family and verdicts.

import numpy as np  # noqa: E402

from docvo.study.presets.ablation import report as ablation_report  # noqa: E402
from docvo.study.presets.ablation.cell import ROWS  # noqa: E402
from docvo.study.settings import PresetSettings, StudyScene  # noqa: E402
from docvo.study.verdicts import Claim  # noqa: E402

SCENES = ("street", "street-occluders", "street-traffic")


def synthetic_done(seeds=range(1000, 1011), scale=1.0, dm_gain=0.2):
    """Cells whose rows differ by fixed amounts with seed-to-seed noise: DOC+ and dropping d_m beat
    (f) by ``dm_gain`` points of RTE (and RRE, ATE in proportion), every other row equals (f)."""
    rng = np.random.default_rng(0)
    done = []
    for scene in SCENES:
        for seed in seeds:
            base = 1.2 + 0.1 * rng.standard_normal()
            rows = {}
            for label in ("initial poses", *ROWS):
                gain = dm_gain if label in ("(h) DOC+", "(f) no d_m") else 0.0
                gain += 0.01 * rng.standard_normal() if label != "(f) DOC" else 0.0
                rte = scale * (base - gain)
                rows[label] = {"rte_percent": rte, "rre_deg_per_100m": 4.0 * rte, "ate": {"rmse": 0.05 * rte}}
            done.append((StudyScene(scene=scene, seed=seed), {"rows": rows, "segment_lengths": [2.0], "scene": {"scene": scene}}))
    return done


def test_ablation_margins_are_declared_constants_not_drawn_from_the_data(tmp_path):
    """Every claim's margin is the constant declared beside it (RTE 0.05 points, RRE 0.15 deg/100 m,
    ATE 3 mm): scaling every cell's values by 2 leaves each verdict's margin unchanged."""
    margins = {"rte_percent": 0.05, "rre_deg_per_100m": 0.15, "ate_rmse_m": 0.003}
    assert all(c.margin == margins[c.metric] for c in ablation_report.CLAIMS)
    once = ablation_report.report(tmp_path / "a", PresetSettings(), synthetic_done())
    twice = ablation_report.report(tmp_path / "b", PresetSettings(), synthetic_done(scale=2.0))
    assert [v["margin"] for v in once["verdicts"]] == [v["margin"] for v in twice["verdicts"]] == [
        margins[v["metric"]] for v in once["verdicts"]]
    assert not hasattr(ablation_report, "RELATIVE_MARGIN")


def test_ablation_judges_claims_times_scenes_as_one_family(tmp_path):
    """One family over claims x scenes: the primary (RTE) tests share one Holm adjustment whose size
    is the number of claims times the number of scenes, the secondary (RRE, ATE) tests one BH
    adjustment; each claim has exactly one primary metric."""
    doc = ablation_report.report(tmp_path, PresetSettings(), synthetic_done())
    claims = list(dict.fromkeys(c.name for c in ablation_report.CLAIMS))
    assert len(claims) == 5 and all(sum(c.primary for c in ablation_report.CLAIMS if c.name == n) == 1 for n in claims)
    primary = [v for v in doc["verdicts"] if v["role"] == "primary"]
    assert len(primary) == len(claims) * len(SCENES)
    assert {(v["family_size"], v["adjustment"], v["metric"]) for v in primary} == {(len(claims) * len(SCENES), "holm", "rte_percent")}
    assert {v["family_size"] for v in doc["verdicts"] if v["role"] == "secondary"} == {2 * len(claims) * len(SCENES)}
    assert {v["where"] for v in doc["verdicts"]} == set(SCENES)


def test_ablation_verdicts_on_known_differences(tmp_path):
    """On 11 confirmatory seeds per scene (8 could not: the exact sign-flip p of 8 cells is at least
    2/256, above 0.05 after Holm over 15 tests) with DOC+ and 'no d_m' 0.2 points better than (f) and every
    other row equal to it (up to 0.01-point noise): three frames and dropping d_m hold on every
    scene, masks and truncation show no effect, SSIM holds as non-inferior (never 'reversed'); the
    verdicts are confirmatory and the overview puts the primary verdict in bold."""
    doc = ablation_report.report(tmp_path, PresetSettings(), synthetic_done())
    assert doc["confirmatory"] is True
    primary = {(v["claim"], v["where"]): v["verdict"] for v in doc["verdicts"] if v["role"] == "primary"}
    for scene in SCENES:
        assert primary[("three frames beat two", scene)] == primary[("dropping d_m beats d_m = 5 m", scene)] == "holds"
        assert primary[("masks help", scene)] == primary[("truncation helps", scene)] == "no effect"
        assert primary[("SSIM about as good", scene)] == "holds"
    text = (tmp_path / "ablation.md").read_text()
    assert "**RTE: holds**" in text and "<sub>RRE: holds" in text and "confirmatory (every seed 1000 and up)" in text


def test_ablation_verdicts_on_seeds_below_1000_are_exploratory(tmp_path):
    doc = ablation_report.report(tmp_path, PresetSettings(), synthetic_done(seeds=range(5, 16)))
    assert doc["confirmatory"] is False and all(not v["confirmatory"] for v in doc["verdicts"])
    assert "exploratory" in (tmp_path / "ablation.md").read_text()


def test_ablation_claims_are_claims_with_positive_margins():
    assert all(isinstance(c, Claim) and c.margin > 0 for c in ablation_report.CLAIMS)
    ssim = [c for c in ablation_report.CLAIMS if c.name == "SSIM about as good"]
    assert {c.kind for c in ssim} == {"non-inferiority"}
