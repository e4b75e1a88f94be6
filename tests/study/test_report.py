"""The perturbation-table reports (docvo.study.report): on hand-made trial records over several
(scene, seed) cells, pooled Wilson intervals, per-cell figures, comparisons paired by cell,
verdicts by the rule, outputs that depend on the cells' results only, and the lines ``docvo
study`` prints; on real trials of a corridor, every output file of ``write_study``."""

import csv
import json

import numpy as np
import pytest

from docvo.correction.config import DOCConfig
from docvo.study.cases import pair_from_sequence
from docvo.study.intervals import Interval, bootstrap_interval, wilson_interval
from docvo.study.perturbations import make_table
from docvo.study.report import summarise, write_study
from docvo.study.success import SuccessCriterion
from docvo.study.trials import TrialRecord, run_trials
from docvo.study.verdicts import Claim
from docvo.synthetic.corridor import corridor_sequence

CRITERION = SuccessCriterion()


def record(label, scene, seed, successes, n=8, method="doc"):
    """A record of ``n`` trials of which the first ``successes`` converged (final error 0.01 deg,
    1 mm) and the rest did not (1 deg, 10 cm)."""
    table = make_table(rotation_deg=(1.0,), trials=n, seed=seed)
    ok = np.arange(n) < successes
    fr = np.where(ok, 0.01, 1.0)
    ft = np.where(ok, 0.001, 0.1)
    hist = np.vstack([table.rot_deg, fr])
    return TrialRecord(label=label, problem="pair2", method=method, config=DOCConfig(), table=table,
                       rot_err_deg=hist, trans_err_m=np.vstack([table.trans_m, ft]), loss=np.zeros((2, n)),
                       final_rot_deg=fr, final_trans_m=ft, best_iteration=np.ones(n, int), fell_back=np.zeros(n, bool),
                       nonfinite=np.zeros(n, bool), seconds=0.5, scene=scene, seed=seed)


def campaign(shift=2, seeds=range(6)):
    """Rows A and B on six cells; B converges in ``shift`` more trials of 8 than A in every cell."""
    recs = []
    for seed in seeds:
        a = 2 + seed % 3
        recs += [record("A", "street", seed, a), record("B", "street", seed, a + shift)]
    return recs


def test_pooled_success_has_the_wilson_interval_of_all_trials_and_per_cell_figures():
    """The pooled rate is k/n over every cell's trials with Wilson's interval of (k, n); each cell
    keeps its own rate; the rate over cells has a bootstrap interval of the per-cell rates."""
    s = summarise(campaign(), CRITERION)["A"]
    rates = [(2 + seed % 3) / 8 for seed in range(6)]
    k = sum(2 + seed % 3 for seed in range(6))
    assert s["trials"] == 48 and s["success_rate"] == k / 48
    assert Interval.from_dict(s["success_interval"]) == wilson_interval(k, 48)
    assert [c["success_rate"] for c in s["cells"].values()] == rates
    assert list(s["cells"]) == [f"street-seed{i}" for i in range(6)]
    assert Interval.from_dict(s["success_rate_over_cells"]) == bootstrap_interval(rates)


def test_comparisons_are_paired_by_cell(tmp_path):
    """B is better by exactly 2/8 in every cell, although the per-cell rates vary a lot: the paired
    difference is 0.25 with a zero-width interval, and the claim "B improves on A" holds."""
    claim = Claim(name="B helps", statement="B helps", metric="success_rate", treatment="B", baseline="A", better="higher", margin=0.02)
    doc = write_study(tmp_path, campaign(), CRITERION, {"preset": "test"}, [claim])
    (cmp,) = doc["comparisons"]
    d = Interval.from_dict(cmp["difference"])
    assert (cmp["treatment"], cmp["baseline"]) == ("B", "A")
    assert d.estimate == pytest.approx(0.25) and d.low == pytest.approx(0.25) and d.high == pytest.approx(0.25)
    assert doc["verdicts"][0]["verdict"] == "holds"
    reversed_doc = write_study(tmp_path / "r", campaign(shift=-2), CRITERION, {"preset": "test"}, [claim])
    assert reversed_doc["verdicts"][0]["verdict"] == "reversed"


def test_one_cell_gives_no_interval_over_cells_and_an_inconclusive_verdict(tmp_path):
    """With one cell a comparison has no interval, so no claim can be decided."""
    claim = Claim(name="B helps", statement="B helps", metric="success_rate", treatment="B", baseline="A", better="higher")
    doc = write_study(tmp_path, campaign(seeds=[0]), CRITERION, {"preset": "test"}, [claim])
    assert doc["comparisons"][0]["difference"]["low"] is None
    assert doc["verdicts"][0]["verdict"] == "inconclusive"
    assert "no interval" in (tmp_path / "summary.md").read_text()


def test_outputs_depend_on_the_results_only(tmp_path):
    """Same records, same bytes: the summary, CSV, Markdown and figures carry no wall time (which
    goes to timings.json), so two writes of one campaign are identical even if it took longer."""
    recs = campaign()
    write_study(tmp_path / "a", recs, CRITERION, {"preset": "test"})
    slower = [TrialRecord(**{**r.__dict__, "seconds": 9.0}) for r in recs]
    write_study(tmp_path / "b", slower, CRITERION, {"preset": "test"})
    for name in ("summary.json", "trials.csv", "summary.md", "convergence_frequency.png", "paired_differences.png", "final_errors.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    assert (tmp_path / "a" / "timings.json").read_bytes() != (tmp_path / "b" / "timings.json").read_bytes()
    rows = (tmp_path / "a" / "trials.csv").read_text().splitlines()
    assert rows[0].startswith("scene,seed,label") and rows[1].startswith("street,0,A")


def test_a_reference_that_is_no_configuration_is_refused(tmp_path):
    with pytest.raises(ValueError, match="reference 'C' is none of the configurations"):
        write_study(tmp_path, campaign(), CRITERION, reference="C")


def test_summary_json_is_strict():
    """No NaN reaches the JSON (a missing interval is null)."""
    s = summarise(campaign(seeds=[0]), CRITERION)
    json.dumps(s, allow_nan=False)


def test_reliable_basin_stops_at_the_first_size_whose_wilson_bound_falls_short():
    """Sizes 1, 2, 3 deg with 40/40, 38/40 and 40/40 successes: the Wilson lower bound of 38/40 is
    0.84 (>= 0.8), so the basin reaches 3 deg; with 30/40 at 2 deg it stops at 1 deg, although 3 deg
    converges again."""
    from docvo.study.report import reliable_basin

    def config(counts):
        return {"by_magnitude": [{"kind": "rotation", "magnitude": m, "rot_deg": m, "trans_m": 0.0,
                                  "success_interval": wilson_interval(k, 40).to_dict()} for m, k in zip((1, 2, 3), counts)]}

    assert reliable_basin(config((40, 38, 40)), "rotation") == "3 deg"
    assert reliable_basin(config((40, 30, 40)), "rotation") == "1 deg"
    assert reliable_basin(config((20, 40, 40)), "rotation") == "-"
    assert reliable_basin(config((40, 40, 40)), "translation") == "-"


def test_configuration_lines_are_what_docvo_study_prints():
    """One header and one line per row (the format of ``docvo study``'s output), then the verdicts."""
    from docvo.study.report import study_lines

    doc = {"cells": ["street-seed0", "street-seed1"], "configurations": {"DOC lr=0.005": {
        "success_interval": wilson_interval(52, 128).to_dict(), "median_final_rot_deg": 0.1101, "median_final_trans_m": 0.02372}},
        "verdicts": [{"statement": "", "claim": "masks help", "metric": "success_rate", "verdict": "holds"}]}
    assert study_lines(doc) == [
        "pooled over 2 cells (street-seed0, street-seed1); success with a Wilson 95 % interval:",
        "  DOC lr=0.005                       success 40.6 % [32.5, 49.3]        median final error 0.110 deg, 0.0237 m",
        "verdict: masks help [success_rate]: holds",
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
    assert summary["criterion"] == {"rot_deg": 0.1, "trans_m": 0.02} and summary["perturbation_seeds"] == [0]
    assert set(summary["configurations"]) == {"lr=0.001", "lr=0.01"}
    assert "seconds" not in summary["configurations"]["lr=0.01"]  # timings are measurements: timings.json
    assert json.loads((tmp_path / "timings.json").read_text())["configurations"]["lr=0.01"]["seconds"] > 0
    for name in ("convergence_frequency.png", "error_per_iteration.png", "final_errors.png", "paired_differences.png",
                 "perturbations/seed0.csv", "summary.md"):
        assert (tmp_path / name).stat().st_size > 0
    assert doc["configurations"]["lr=0.01"]["config"]["lr"] == 0.01
