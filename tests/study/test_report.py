"""The perturbation-table reports (docvo.study.report) on hand-made trial records over several
(scene, seed) cells: the cell is the unit (success over cells with its stratified t interval, per
magnitude and per scene too), comparisons paired by cell, the claims judged as one family
(confirmatory only on seeds 1000 and up), the reliable basin from the t lower bound of per-cell
rates, the Markdown summary with its verdicts and rule, outputs that depend on the cells' results
only, and the lines ``docvo study`` prints; on real trials of a corridor, every output file of
``write_study``."""

import csv
import json

import numpy as np
import pytest
import scipy.stats as st

from docvo.correction.config import DOCConfig
from docvo.study.cases import pair_from_sequence
from docvo.study.intervals import Interval, paired_difference, t_interval
from docvo.study.perturbations import make_table
from docvo.study.report import (
    cell_seeds,
    cell_strata,
    cell_values,
    compare_to,
    judge_claims,
    reliable_basin,
    summarise,
    summary_markdown,
    write_study,
)
from docvo.study.success import SuccessCriterion
from docvo.study.trials import TrialRecord, run_trials
from docvo.study.verdicts import RULE, Claim, ClaimTest
from docvo.synthetic.corridor import corridor_sequence

CRITERION = SuccessCriterion()
CLAIM = Claim(name="B helps", statement="B helps", metric="success_rate", treatment="B", baseline="A", better="higher", margin=0.02)


def record(label, scene, seed, ok, sizes=(1.0,), method="doc"):
    """A record of a table of rotations ``sizes`` with ``len(ok) / len(sizes)`` trials each; trial
    ``i`` converged (final error 0.01 deg, 1 mm) where ``ok[i]``, else not (1 deg, 10 cm)."""
    ok = np.asarray(ok, bool)
    n = ok.size
    table = make_table(rotation_deg=sizes, trials=n // len(sizes), seed=seed)
    fr = np.where(ok, 0.01, 1.0)
    ft = np.where(ok, 0.001, 0.1)
    return TrialRecord(label=label, problem="pair2", method=method, config=DOCConfig(), table=table,
                       rot_err_deg=np.vstack([table.rot_deg, fr]), trans_err_m=np.vstack([table.trans_m, ft]),
                       loss=np.zeros((2, n)), final_rot_deg=fr, final_trans_m=ft, best_iteration=np.ones(n, int),
                       fell_back=np.zeros(n, bool), nonfinite=np.zeros(n, bool), seconds=0.5, scene=scene, seed=seed)


def first(k, n=8):
    """``n`` trials of which the first ``k`` converge."""
    return np.arange(n) < k


def campaign(shift=2, seeds=range(6), scenes=("street",)):
    """Rows A and B on every (scene, seed) cell; B converges in ``shift`` more trials of 8 than A in
    every cell, A in ``2 + seed % 3`` (plus 2 in the second scene)."""
    recs = []
    for j, scene in enumerate(scenes):
        for seed in seeds:
            a = 2 + seed % 3 + 2 * j
            recs += [record("A", scene, seed, first(a)), record("B", scene, seed, first(a + shift))]
    return recs


def test_success_is_the_mean_over_cells_with_its_stratified_t_interval():
    """Two scenes of four cells: a row's success rate is the mean of the per-cell rates, its interval
    the t interval of those rates stratified by scene; each cell keeps its own figures and its scene;
    per scene, the t interval of that scene's cells; no pooled-trial interval is left."""
    s = summarise(campaign(seeds=range(4), scenes=("street", "room")), CRITERION)["A"]
    rates = [(2 + seed % 3 + 2 * j) / 8 for j in range(2) for seed in range(4)]
    scenes = ["street"] * 4 + ["room"] * 4
    assert s["trials"] == 64 and s["success_rate"] == pytest.approx(np.mean(rates))
    assert Interval.from_dict(s["success_interval"]) == t_interval(rates, strata=scenes)
    assert s["success_interval"]["method"] == "stratified t"
    assert [c["success_rate"] for c in s["cells"].values()] == rates
    assert [c["scene"] for c in s["cells"].values()] == scenes
    assert list(s["cells"]) == [f"{sc}-seed{i}" for sc in ("street", "room") for i in range(4)]
    assert Interval.from_dict(s["scenes"]["room"]["success_interval"]) == t_interval(rates[4:])
    assert s["scenes"]["room"]["cells"] == 4
    assert "success_rate_over_cells" not in s


def test_each_magnitude_has_the_t_interval_of_its_per_cell_rates():
    """Two sizes, 4 trials each, over 5 cells: a size's success interval is the t interval of the
    per-cell rates at that size (not of the trials pooled over cells)."""
    recs = []
    small, large = [4, 4, 3, 4, 4], [1, 3, 0, 2, 2]
    for seed, (k1, k2) in enumerate(zip(small, large)):
        recs.append(record("A", "street", seed, np.r_[first(k1, 4), first(k2, 4)], sizes=(1.0, 2.0)))
    rows = summarise(recs, CRITERION)["A"]["by_magnitude"]
    assert [r["magnitude"] for r in rows] == [1.0, 2.0]
    for r, ks in zip(rows, (small, large)):
        rates = [k / 4 for k in ks]
        assert r["trials"] == 20 and r["success_rate"] == pytest.approx(np.mean(rates))
        assert Interval.from_dict(r["success_interval"]) == t_interval(rates, strata=["street"] * 5)


def test_cell_values_strata_and_seeds_are_in_one_cell_order():
    """cell_values gives each row's per-cell metric in the first row's cell order, cell_strata each
    cell's scene and cell_seeds its seed (from the key SCENE-seedN); rows with other cells are refused."""
    s = summarise(campaign(seeds=(1000, 1003), scenes=("street", "room-dark")), CRITERION)
    assert cell_values(s)["B"] == [c["success_rate"] for c in s["B"]["cells"].values()]
    assert cell_strata(s) == ["street", "street", "room-dark", "room-dark"]
    assert cell_seeds(s) == [1000, 1003, 1000, 1003]
    broken = {**s, "B": {**s["B"], "cells": dict(list(s["B"]["cells"].items())[:2])}}
    with pytest.raises(ValueError, match="configuration 'B' has cells"):
        cell_values(broken)


def test_comparisons_are_paired_by_cell_and_stratified():
    """B is better by exactly 2/8 in every cell, although the per-cell rates vary a lot: the paired
    difference is 0.25 with a zero-width interval; with noise, compare_to is paired_difference of the
    per-cell rates with the scenes as strata."""
    (cmp,) = compare_to(summarise(campaign(), CRITERION), "A")
    d = Interval.from_dict(cmp["difference"])
    assert (cmp["treatment"], cmp["baseline"], cmp["metric"]) == ("B", "A", "success_rate")
    assert d.estimate == pytest.approx(0.25) and d.low == pytest.approx(0.25) and d.high == pytest.approx(0.25)
    recs = campaign(seeds=range(3), scenes=("street", "room")) + [
        record("C", sc, seed, first(3 + seed)) for sc in ("street", "room") for seed in range(3)]
    s = summarise(recs, CRITERION)
    values = cell_values(s)
    (_, c_vs_a) = compare_to(s, "A")
    assert Interval.from_dict(c_vs_a["difference"]) == paired_difference(values["C"], values["A"], cell_strata(s))


def test_judge_claims_is_one_family_confirmatory_only_on_seeds_from_1000():
    """The claims of a preset are judged as one family (Holm over both primary claims: family_size 2;
    8 cells, so that 2 x the smallest sign-flip p, 2 x 2/256, can reject); on seeds 0-7 the verdicts
    are exploratory, on 1000-1007 confirmatory, with one seed below 1000 exploratory again; no claims
    give no verdicts."""
    other = Claim(name="A helps", statement="A helps", metric="success_rate", treatment="A", baseline="B", better="higher",
                  margin=0.02)
    low = judge_claims(summarise(campaign(seeds=range(8)), CRITERION), [CLAIM, other])
    assert [v["family_size"] for v in low] == [2, 2] and [v["adjustment"] for v in low] == ["holm", "holm"]
    assert [v["verdict"] for v in low] == ["holds", "reversed"] and not any(v["confirmatory"] for v in low)
    high = judge_claims(summarise(campaign(seeds=range(1000, 1008)), CRITERION), [CLAIM])
    assert high[0]["confirmatory"] is True and high[0]["verdict"] == "holds"
    mixed = judge_claims(summarise(campaign(seeds=[999, *range(1000, 1007)]), CRITERION), [CLAIM])
    assert mixed[0]["confirmatory"] is False
    assert judge_claims(summarise(campaign(), CRITERION), []) == []


def test_a_presets_own_tests_join_the_claims_family():
    """judge_claims(summary, claims, tests): the preset's own ClaimTests are judged in the same family
    as its claims (Holm over all primaries: family_size 2), with the claims' records first."""
    s = summarise(campaign(seeds=range(8)), CRITERION)
    values = cell_values(s)
    own = ClaimTest(CLAIM, values["B"], values["A"], cell_strata(s), where="at equal time")
    out = judge_claims(s, [CLAIM], [own])
    assert [v["where"] for v in out] == ["", "at equal time"] and [v["family_size"] for v in out] == [2, 2]
    assert judge_claims(s, [], [own])[0]["family_size"] == 1


def test_judge_claims_judges_each_claim_on_its_own_metric():
    """A claim on another per-cell metric (here the median final rotation error, lower is better) is
    judged on that metric's per-cell values, or refused naming the metric; never silently on the
    success rate while its record says median_final_rot_deg."""
    s = summarise(campaign(), CRITERION)
    errors = Claim(name="B helps", statement="B lowers the final error", metric="median_final_rot_deg", treatment="B",
                   baseline="A", better="lower", margin=0.01, primary=False)
    try:
        out = judge_claims(s, [CLAIM, errors])
    except ValueError as exc:
        assert "median_final_rot_deg" in str(exc)
        return
    values = cell_values(s, "median_final_rot_deg")
    assert out[1]["metric"] == "median_final_rot_deg"
    assert Interval.from_dict(out[1]["difference"]) == paired_difference(values["A"], values["B"], cell_strata(s))


def test_write_study_judges_the_claims(tmp_path):
    """write_study writes the verdicts of judge_claims and the rule: B better by 2/8 in each of 6
    cells holds; 2/8 worse is reversed."""
    doc = write_study(tmp_path, campaign(), CRITERION, {"preset": "test"}, [CLAIM])
    assert doc["verdicts"] == judge_claims(doc["configurations"], [CLAIM]) and doc["verdict_rule"] == RULE
    assert doc["verdicts"][0]["verdict"] == "holds"
    reversed_doc = write_study(tmp_path / "r", campaign(shift=-2), CRITERION, {"preset": "test"}, [CLAIM])
    assert reversed_doc["verdicts"][0]["verdict"] == "reversed"


def test_one_cell_gives_no_interval_over_cells_and_an_inconclusive_verdict(tmp_path):
    """With one cell a comparison has no interval, so no claim can be decided."""
    doc = write_study(tmp_path, campaign(seeds=[0]), CRITERION, {"preset": "test"}, [CLAIM])
    assert doc["comparisons"][0]["difference"]["low"] is None
    assert doc["verdicts"][0]["verdict"] == "inconclusive"
    assert "no interval" in (tmp_path / "summary.md").read_text()


def test_summary_markdown_has_the_tables_the_verdicts_and_the_rule():
    """The headline table over cells, a per-scene table when there are several scenes, the verdict
    table (exploratory verdicts marked) and the rule; without verdicts no rule."""
    s = summarise(campaign(scenes=("street", "room")), CRITERION)
    doc = {"configurations": s, "cells": list(s["A"]["cells"]), "reference": "A", "comparisons": compare_to(s, "A"),
           "verdicts": judge_claims(s, [CLAIM]), "verdict_rule": RULE}
    text = summary_markdown(doc, "Title")
    assert text.startswith("Title\n\nCells: street-seed0,")
    assert "success, mean over 12 cells (95 % t)" in text and "success, room (6 cells, 95 % t)" in text
    assert "holds (exploratory)" in text and "(holm, 1)" in text and f"Rule: {RULE}" in text
    assert "Rule:" not in summary_markdown({**doc, "verdicts": []})


def test_outputs_depend_on_the_results_only(tmp_path):
    """Same records, same bytes: the summary, CSV, Markdown and figures carry no wall time (which
    goes to timings.json), so two writes of one campaign are identical even if it took longer."""
    recs = campaign()
    write_study(tmp_path / "a", recs, CRITERION, {"preset": "test"}, [CLAIM])
    slower = [TrialRecord(**{**r.__dict__, "seconds": 9.0}) for r in recs]
    write_study(tmp_path / "b", slower, CRITERION, {"preset": "test"}, [CLAIM])
    for name in ("summary.json", "trials.csv", "summary.md", "convergence_frequency.png", "paired_differences.png", "final_errors.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    assert (tmp_path / "a" / "timings.json").read_bytes() != (tmp_path / "b" / "timings.json").read_bytes()
    rows = (tmp_path / "a" / "trials.csv").read_text().splitlines()
    assert rows[0].startswith("scene,seed,label") and rows[1].startswith("street,0,A")


def test_a_reference_that_is_no_configuration_is_refused(tmp_path):
    """write_study's reference must be one of the rows; the message lists them."""
    with pytest.raises(ValueError, match="reference 'C' is none of the configurations"):
        write_study(tmp_path, campaign(), CRITERION, reference="C")


def test_summary_json_is_strict():
    """No NaN reaches the JSON (a missing interval is null), one cell or several."""
    for seeds in ([0], range(3)):
        json.dumps(summarise(campaign(seeds=seeds), CRITERION), allow_nan=False)


def test_reliable_basin_uses_the_t_lower_bound_of_per_cell_rates():
    """Sizes 1, 2, 3 deg, each with the t interval of per-cell success rates: the basin reaches the
    largest size up to which every lower bound is at least 0.8; a size that falls short stops it
    even if a larger one converges again; the smallest falling short, or no interval (one cell), or
    no size of the kind gives "-"."""
    good, shaky, bad = [1.0, 1.0, 0.95, 1.0], [1.0, 0.95, 0.9, 0.95], [1.0, 0.5, 0.9, 0.7]
    assert t_interval(shaky).low >= 0.8 > t_interval(bad).low

    def config(per_cell):
        return {"by_magnitude": [{"kind": "rotation", "magnitude": m, "rot_deg": m, "trans_m": 0.0,
                                  "success_interval": t_interval(rates).to_dict()} for m, rates in zip((1, 2, 3), per_cell)]}

    assert reliable_basin(config((good, shaky, good)), "rotation") == "3 deg"
    assert reliable_basin(config((good, bad, good)), "rotation") == "1 deg"
    assert reliable_basin(config((bad, good, good)), "rotation") == "-"
    assert reliable_basin(config(([1.0], good, good)), "rotation") == "-"
    assert reliable_basin(config((good, good, good)), "translation") == "-"


def test_reliable_basin_of_a_summary_counts_cells_not_trials():
    """Two sizes, 64 trials each, over 4 cells whose rates at 2 deg are 64, 64, 48 and 64 of 64:
    pooled, 240/256 trials have a Wilson lower bound of 0.90 (the old basin reached 2 deg); over the
    4 cells the t lower bound is 0.74 < 0.8, so the basin stops at 1 deg."""
    recs = [record("A", "street", seed, np.r_[first(64, 64), first(k, 64)], sizes=(1.0, 2.0))
            for seed, k in enumerate((64, 64, 48, 64))]
    conf = summarise(recs, CRITERION)["A"]
    assert st.binomtest(240, 256).proportion_ci(method="wilson").low > 0.8
    assert conf["by_magnitude"][1]["success_interval"]["low"] == pytest.approx(t_interval([1, 1, 0.75, 1]).low)
    assert reliable_basin(conf, "rotation") == "1 deg"


def test_configuration_lines_are_what_docvo_study_prints():
    """One header naming the cells and one line per row (success over cells with its t interval,
    median final errors), then one line per verdict."""
    from docvo.study.report import study_lines

    iv = t_interval([0.35, 0.4, 0.45, 0.42]).to_dict()
    doc = {"cells": ["street-seed0", "street-seed1"], "configurations": {"DOC lr=0.005": {
        "success_interval": iv, "median_final_rot_deg": 0.1101, "median_final_trans_m": 0.02372}},
        "verdicts": [{"statement": "", "claim": "masks help", "metric": "success_rate", "role": "primary", "where": "",
                      "verdict": "holds", "p_adjusted": 0.01, "confirmatory": True}]}
    assert study_lines(doc) == [
        "over 2 cells (street-seed0, street-seed1); success, mean over cells (95 % t):",
        f"  {'DOC lr=0.005':<34} success {Interval.from_dict(iv).format('.1f', scale=100, unit=' %'):<26} "
        "median final error 0.110 deg, 0.0237 m",
        "verdict: masks help [success_rate, primary]: holds (p adj 0.01)",
    ]


def test_write_study_outputs(tmp_path):
    """CSV has one row per trial with its cell's scene and seed, the summary names the criterion and
    the perturbation seeds, the tables, timings and plots exist."""
    p = pair_from_sequence(corridor_sequence(n_frames=3, size=(96, 32)), 1)
    table = make_table(rotation_deg=(0.5, 1.0), trials=2, seed=0)
    recs = [run_trials(p, table, DOCConfig(iterations=2, lr=lr), label=f"lr={lr}") for lr in (1e-3, 1e-2)]
    doc = write_study(tmp_path, recs, SuccessCriterion())
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert len(rows) == 8 and {r["label"] for r in rows} == {"lr=0.001", "lr=0.01"}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert {r["scene"] for r in rows} == {""} and {r["seed"] for r in rows} == {"0"}
    assert summary["criterion"] == {"rot_deg": 0.1, "trans_m": 0.02} and summary["perturbation_tables"] == ["-seed0"]
    assert set(summary["configurations"]) == {"lr=0.001", "lr=0.01"}
    assert "seconds" not in summary["configurations"]["lr=0.01"]  # timings are measurements: timings.json
    assert json.loads((tmp_path / "timings.json").read_text())["configurations"]["lr=0.01"]["seconds"] > 0
    for name in ("convergence_frequency.png", "error_per_iteration.png", "final_errors.png", "paired_differences.png",
                 "perturbations/-seed0.csv", "summary.md"):
        assert (tmp_path / name).stat().st_size > 0
    assert doc["configurations"]["lr=0.01"]["config"]["lr"] == 0.01
