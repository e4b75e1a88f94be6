"""The equal-time-sequence report on synthetic cells (no rendering): each row's time its median over
the cells, Adam's metric interpolated per cell at a second-order row's median time, no usable cell
where that time lies outside Adam's, declared margins, one family over scenes x noises x rows, both
neighbouring Adam rows with time ratios."""

import pytest

from docvo.study.presets.equal_time_sequence import report as et
from docvo.study.presets.equal_time_sequence.cell import ROWS, row_label
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE
from docvo.study.settings import PresetSettings, StudyScene

#: One cell's Adam rows: wall time per frame (s) and RTE (%); ATE is RTE / 50 m throughout.
ADAM = {"Adam (paper)": (0.1, 3.0), "Adam, 60 iterations": (0.2, 2.0), "Adam, 100 iterations": (0.3, 1.5)}


def run(name, t, rte, noise):
    return {"rte_percent": rte, "rre_deg_per_100m": 2 * rte, "ate": {"rmse": rte / 50}, "seconds_per_frame": t, "noise": noise,
            "row": name, "levels": 3, "fell_back": 0}


def cell_rows(k, gn_time=0.25, scale=1.0):
    """Cell ``k``: the Adam rows of :data:`ADAM` (times shifted by 1 % a cell), GN at ``gn_time``
    with RTE 1.7 - 0.01 k, LM at 0.15 s with RTE 2.4 + 0.01 k; every metric times ``scale``."""
    rows = {}
    for noise in SEQUENCE_NOISE:
        rows[row_label(noise, "initial poses")] = run("initial poses", 0.0, 6.0 * scale, noise)
        for name, (t, rte) in ADAM.items():
            rows[row_label(noise, name)] = run(name, t * (1 + 0.01 * k), rte * scale, noise)
        rows[row_label(noise, "Gauss-Newton, 3 levels")] = run("Gauss-Newton, 3 levels", gn_time, (1.7 - 0.01 * k) * scale, noise)
        rows[row_label(noise, "Levenberg-Marquardt, 3 levels")] = run("Levenberg-Marquardt, 3 levels", 0.15, (2.4 + 0.01 * k) * scale, noise)
    assert list(rows) == [row_label(n, r) for n in SEQUENCE_NOISE for r in ("initial poses", *ROWS)]
    return rows


def done(scenes=("street", "room"), seeds=range(1000, 1004), slow=(), scale=1.0):
    """Cells of ``scenes`` x ``seeds``; GN takes 0.5 s a frame (beyond every Adam row) in the cells
    named in ``slow``, 0.25 s elsewhere."""
    return [(StudyScene(scene=sc, seed=s), {"rows": cell_rows(k, 0.5 if (sc, s) in slow else 0.25, scale), "segment_lengths": [1.0],
                                            "scene": {"scene": sc}})
            for sc in scenes for k, s in enumerate(seeds)]


def test_adam_at_time_interpolates_linearly_between_the_bracketing_rows():
    """0.25 s lies halfway between the 0.2 s (RTE 2) and 0.3 s (RTE 1.5) rows: 1.75; the order the
    rows come in does not matter; the end points are the rows themselves; outside, no value."""
    times, rte = [0.1, 0.2, 0.3], [3.0, 2.0, 1.5]
    assert et.adam_at_time(0.25, times, rte) == pytest.approx(1.75)
    assert et.adam_at_time(0.125, times[::-1], rte[::-1]) == pytest.approx(2.75)
    assert et.adam_at_time(0.1, times, rte) == 3.0 and et.adam_at_time(0.3, times, rte) == 1.5
    assert et.adam_at_time(0.31, times, rte) is None and et.adam_at_time(0.09, times, rte) is None


def test_equal_time_on_a_synthetic_cell_by_hand(tmp_path):
    """Two cells (Adam times 0.1 / 0.2 / 0.3 s and 1 % longer): median Adam times 0.1005, 0.201 and
    0.3015 s, GN's 0.25 s; Adam at GN's time in each cell is 2 - 0.5 (0.25 - 0.201) / 0.1005 (RTE 2
    at 60 iterations, 1.5 at 100); GN has 1.7 and 1.69; the paired difference is the mean; the faster
    neighbour is Adam 60 with the mean per-cell time ratio (0.25 / 0.2, 0.25 / 0.202), the slower
    Adam 100."""
    doc = et.report(tmp_path, PresetSettings(), done(scenes=("street",), seeds=range(1000, 1002)))
    e = doc["per_scene"]["street"]["equal_time"]["demo noise"]["Gauss-Newton, 3 levels"]
    adam = e["adam_interpolated"]["rte_percent"]
    at = 2.0 - 0.5 * (0.25 - 0.201) / (0.3015 - 0.201)
    assert adam["street-seed1000"] == pytest.approx(at) and adam["street-seed1001"] == pytest.approx(at)
    assert e["difference"]["rte_percent"]["estimate"] == pytest.approx(((at - 1.7) + (at - 1.69)) / 2)
    assert e["median_seconds_per_frame"]["Adam, 60 iterations"] == pytest.approx(0.201)
    assert e["neighbours"]["faster"]["adam_row"] == "Adam, 60 iterations" and e["neighbours"]["slower"]["adam_row"] == "Adam, 100 iterations"
    assert e["neighbours"]["faster"]["time_ratio"]["estimate"] == pytest.approx((0.25 / 0.2 + 0.25 / 0.202) / 2)


def test_one_slow_cell_does_not_move_the_times_and_a_row_beyond_adam_has_no_verdict(tmp_path):
    """One cell whose GN frame took 0.5 s (a load spike) leaves GN's median time at 0.25 s: every
    cell carries the test.  When GN is beyond every Adam row in most cells, its median is too: no
    cell is usable, the report names them, and there is no verdict."""
    doc = et.report(tmp_path / "a", PresetSettings(), done(slow={("street", 1001)}))
    e = doc["per_scene"]["street"]["equal_time"]["demo noise"]["Gauss-Newton, 3 levels"]
    assert e["unusable_cells"] == [] and len(e["cells_used"]) == 4
    gn = [v for v in doc["verdicts"] if v["where"] == "street, demo noise" and v["treatment"] == "Gauss-Newton, 3 levels"]
    assert {v["cells_used"] for v in gn} == {4}
    slow = {("street", s) for s in (1000, 1001, 1002)}
    three = et.report(tmp_path / "b", PresetSettings(), done(slow=slow))
    e = three["per_scene"]["street"]["equal_time"]["demo noise"]["Gauss-Newton, 3 levels"]
    assert len(e["unusable_cells"]) == 4 and e["cells_used"] == []
    assert "outside the Adam rows' times: street-seed1000" in (tmp_path / "b" / "equal_time_sequence.md").read_text()
    assert not [v for v in three["verdicts"] if v["where"].startswith("street") and v["treatment"] == "Gauss-Newton, 3 levels"]


def test_equal_time_margins_are_declared_and_the_family_is_one(tmp_path):
    """Street: RTE primary at 0.05 points, ATE secondary at 3 mm; room: ATE primary at 3 mm; the
    margins do not move when every value is doubled; one Holm family whose size is the number of
    primary tests over every scene, noise and row (2 x 2 x 2 = 8)."""
    once = et.report(tmp_path / "a", PresetSettings(), done())
    twice = et.report(tmp_path / "b", PresetSettings(), done(scale=2.0))
    expected = {("street", "rte_percent", "primary"): 0.05, ("street", "ate_rmse_m", "secondary"): 0.003, ("room", "ate_rmse_m", "primary"): 0.003}
    for doc in (once, twice):
        got = {(v["where"].split(",")[0], v["metric"], v["role"]): v["margin"] for v in doc["verdicts"]}
        assert got == expected
        primary = [v for v in doc["verdicts"] if v["role"] == "primary"]
        assert len(primary) == 8 and {v["family_size"] for v in primary} == {8}
    assert not hasattr(et, "MARGIN_SHARE")
