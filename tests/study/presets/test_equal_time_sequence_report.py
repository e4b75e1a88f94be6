"""The equal-time-sequence report on synthetic cells (no rendering): Adam's metric interpolated at
each second-order row's own time per cell, cells outside Adam's times unusable, declared margins,
one family over scenes x noises x rows, both neighbouring Adam rows with time ratios."""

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


def done(scenes=("street", "room"), seeds=range(1000, 1004), outside=None, scale=1.0):
    return [(StudyScene(scene=sc, seed=s), {"rows": cell_rows(k, 0.5 if (sc, s) == outside else 0.25, scale), "segment_lengths": [1.0],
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
    """Cell 0: GN at 0.25 s between Adam 60 (0.2 s, RTE 2) and Adam 100 (0.3 s, RTE 1.5): Adam at
    equal time 1.75, GN 1.7; cell 1 (Adam times 1 % longer: 0.202, 0.303): 2 - 0.5 * 0.048 / 0.101;
    the paired difference is their mean; the faster neighbour is Adam 60 with time ratio 0.25 / 0.2
    (cell 0), the slower Adam 100."""
    doc = et.report(tmp_path, PresetSettings(), done(scenes=("street",), seeds=range(1000, 1002)))
    e = doc["per_scene"]["street"]["equal_time"]["demo noise"]["Gauss-Newton, 3 levels"]
    adam = e["adam_interpolated"]["rte_percent"]
    cell1 = 2.0 - 0.5 * (0.25 - 0.202) / (0.303 - 0.202)
    assert adam["street-seed1000"] == pytest.approx(1.75) and adam["street-seed1001"] == pytest.approx(cell1)
    assert e["difference"]["rte_percent"]["estimate"] == pytest.approx(((1.75 - 1.7) + (cell1 - 1.69)) / 2)
    assert e["neighbours"]["faster"]["adam_row"] == "Adam, 60 iterations" and e["neighbours"]["slower"]["adam_row"] == "Adam, 100 iterations"
    assert e["neighbours"]["faster"]["time_ratio"]["estimate"] == pytest.approx((0.25 / 0.2 + 0.25 / 0.202) / 2)


def test_a_cell_outside_the_adam_times_is_unusable_and_said_so(tmp_path):
    """A cell whose GN time (0.5 s) lies beyond its slowest Adam row gives no value: the other
    cells carry the test, the report names the unusable cell; with one usable cell left there is no
    verdict at all."""
    doc = et.report(tmp_path / "a", PresetSettings(), done(outside=("street", 1001)))
    e = doc["per_scene"]["street"]["equal_time"]["demo noise"]["Gauss-Newton, 3 levels"]
    assert e["unusable_cells"] == ["street-seed1001"] and len(e["cells_used"]) == 3
    gn = [v for v in doc["verdicts"] if v["where"] == "street, demo noise" and v["treatment"] == "Gauss-Newton, 3 levels"]
    assert {v["cells_used"] for v in gn} == {3} and {v["cells"] for v in gn} == {4}
    assert "outside the Adam rows' times: street-seed1001" in (tmp_path / "a" / "equal_time_sequence.md").read_text()
    two = et.report(tmp_path / "b", PresetSettings(), done(seeds=range(1000, 1002), outside=("street", 1001)))
    assert not [v for v in two["verdicts"] if v["where"].startswith("street") and v["treatment"] == "Gauss-Newton, 3 levels"]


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
