"""Every figure kind, drawn on small data made to be hard to read (series that coincide exactly,
several variants of one method), passes the readability checks of :mod:`docvo.testing.figures`:
every series visible, no text on text, legends outside the data, plain numbers on log axes; and
a method keeps its colour from one figure to the next."""

from __future__ import annotations

import numpy as np
import pytest

import docvo.viz.run_plots as run_plots
import docvo.viz.study_plots as study_plots
from docvo.viz.style import family, series_styles
from docvo.testing.figures import problems


@pytest.fixture
def drawn(monkeypatch):
    figures = []
    for module in (study_plots, run_plots):
        monkeypatch.setattr(module, "save_figure", lambda fig, path, dpi=120: figures.append(fig))
    return figures


def readable(fig) -> None:
    found = problems(fig)
    assert not any(found.values()), found


#: Rows as the basin preset names them: three DOC variants, DOC+ and a plug-in, A and DOC+ identical.
ROWS = ("DOC lr=0.005", "DOC lr=0.005, lr_t=0.02", "DOC lr=0.005, 60 it", "DOC+ lr=0.005", "LBFGS (kornia warp)")


def test_convergence_frequency(drawn, make_summary):
    summary = make_summary
    study_plots.plot_convergence_frequency(summary(labels=ROWS), "unused.png", 0.1, 0.02)
    readable(drawn[0])


@pytest.mark.parametrize("against", ["iteration", "time"])
def test_error_per_iteration_with_identical_curves(drawn, against, make_summary):
    summary = make_summary
    s = summary(labels=ROWS, iterations=21)   # every row has the same curve: each must still show
    study_plots.plot_error_per_iteration(s, "unused.png", against=against)
    readable(drawn[0])


def test_final_errors_without_a_floor(drawn):
    rng = np.random.default_rng(0)
    errors = {r: (np.r_[rng.lognormal(-3, 1, 40), 0.0, 0.0], np.r_[rng.lognormal(-5, 1, 40), 0.0]) for r in ROWS}
    study_plots.plot_final_errors(errors, "unused.png")
    fig = drawn[0]
    readable(fig)
    low = min(ax.get_xlim()[0] for ax in fig.axes)
    assert low > 1e-5, "zeros are counted, not floored to an artificial 1e-6"
    assert fig.axes[0].get_yticklabels()[0].get_text() == "DOC lr=0.005 (2 at 0 deg)"


def test_learning_rate_choice(drawn, make_interval):
    interval = make_interval
    per_rate = {str(lr): {"success_rate": 0.5, "success_interval": interval(0.5), "median_final_rot_deg": 0.1 + lr,
                          "held_out": {"success_rate": 0.5, "success_interval": interval(0.5), "median_final_rot_deg": 0.1 + lr}}
                for lr in (1e-4, 1e-3, 5e-3, 1e-2)}
    study_plots.plot_learning_rate_choice("unused.png", {"chosen_lr": 5e-3, "per_rate": per_rate})
    readable(drawn[0])


def test_sequence_accuracy(drawn, make_interval):
    interval = make_interval
    metrics = lambda rte, ate: {"rte_percent": interval(rte, 0.3), "ate_rmse_m": interval(ate, 0.01)}  # noqa: E731
    rows = {"initial": {"metrics": metrics(4.0, 0.4), "noise": "demo", "method": "none", "optimizer": None, "levels": None}}
    for m in ("doc", "doc+"):
        for o in ("adam", "gauss-newton"):
            for lv in (1, 3):
                rows[f"{m} {o} {lv}"] = {"metrics": metrics(1.0 + lv, 0.1), "noise": "demo", "method": m, "optimizer": o, "levels": lv}
    study_plots.plot_sequence_accuracy({"street": {"cells": ["a", "b"], "rows": rows}}, "unused.png")
    readable(drawn[0])


def test_accuracy_against_time_with_coinciding_rows(drawn, make_interval):
    """Two rows at the same time and accuracy (and the initial-pose line) all stay visible."""
    interval = make_interval

    def row(name, t, rte):
        return {"metrics": {"rte_percent": interval(rte), "ate_rmse_m": interval(0.1 * rte)}, "noise": "demo", "row": name,
                "seconds_per_frame": interval(t)}

    rows = {"initial": row("initial poses", 0.0, 9.0), "a": row("Adam (paper)", 0.05, 3.0), "b": row("Adam, 60 iterations", 0.15, 2.0),
            "c": row("Gauss-Newton, 3 levels", 0.15, 2.0), "d": row("Levenberg-Marquardt, 3 levels", 0.2, 2.5)}
    study_plots.plot_accuracy_against_time({"street": {"cells": ["a", "b"], "rows": rows}}, "unused.png")
    readable(drawn[0])


def test_paired_differences(drawn, make_interval):
    interval = make_interval
    comps = [{"treatment": r, "difference": interval(0.1 * i)} for i, r in enumerate(ROWS[1:])]
    study_plots.plot_paired_differences({"street": comps, "street-occluders": comps}, "unused.png", "difference")
    readable(drawn[0])


def test_paired_differences_rows_in_their_family_colour(drawn, make_interval):
    """The ablation's forest plot: a row is in its method's colour whether its label names the
    method (``(h) DOC+``, item tag and all) or the preset says it (``(f) d_m = 2 m`` is DOC); a
    plug-in row gets a colour of its own."""
    from matplotlib.colors import to_hex

    from docvo.viz.style import FAMILY_COLOURS

    rows = ("(a) DOC w/o mask", "(h) DOC+", "(f) d_m = 2 m", "LBFGS (kornia warp)")
    comps = [{"treatment": r, "difference": make_interval(0.1 * i)} for i, r in enumerate(rows)]
    study_plots.plot_paired_differences(comps, "unused.png", "difference", families={"(f) d_m = 2 m": "doc"})
    fig = drawn[0]
    readable(fig)
    by_row = dict(zip(rows, (to_hex(c.lines[0].get_color()) for c in fig.axes[0].containers), strict=True))
    assert by_row["(a) DOC w/o mask"] == by_row["(f) d_m = 2 m"] == FAMILY_COLOURS["doc"]
    assert by_row["(h) DOC+"] == FAMILY_COLOURS["doc+"]
    assert by_row["LBFGS (kornia warp)"] not in FAMILY_COLOURS.values()


def _poses(n: int, bend: float = 0.0) -> np.ndarray:
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, 2, 3] = np.arange(n, dtype=float)
    T[:, 0, 3] = bend * np.arange(n) ** 2
    return T


def test_top_view_shows_coinciding_trajectories(drawn):
    """DOC and DOC+ on exactly the same path (and the ground truth under both) all stay visible."""
    gt = _poses(30)
    run_plots.plot_top_view("unused.png", gt, {"initial poses (none)": _poses(30, 0.01), "DOC": gt.copy(), "DOC+": gt.copy()})
    readable(drawn[0])


def test_frame_errors_with_coinciding_series(drawn):
    gt = _poses(30)
    est = _poses(30, 0.002)
    run_plots.plot_frame_errors("unused.png", gt, {"initial poses (none)": _poses(30, 0.01), "DOC": est, "DOC+": est.copy()})
    readable(drawn[0])


@pytest.mark.parametrize("method", ["initial poses (none)", "DOC, Depth-CNN depth"])
def test_point_cloud_map(drawn, method):
    from docvo.geometry.point_cloud import PointCloud

    rng = np.random.default_rng(0)
    # a street's proportions: 150 m long, 16 m wide, 3 m high (the height is what overprinted)
    pts = np.column_stack([rng.uniform(-8, 8, 3000), rng.uniform(-2, 1, 3000), rng.uniform(0, 150, 3000)]).astype(np.float32)
    cloud = PointCloud(pts, rng.integers(0, 255, (3000, 3)).astype(np.uint8))
    run_plots.plot_point_cloud_map("unused.png", cloud, _poses(150), _poses(150, 0.001), method)
    fig = drawn[0]
    readable(fig)
    assert fig.axes[0].get_title() == f"Map: {method}, top view"
    z = fig.axes[1].zaxis.label
    assert z.get_text() == "up (m)" and z.get_rotation() == 90


def test_one_colour_per_method_in_every_figure():
    """A method's colour comes from its family, not from its position: DOC is the same blue as the
    first row of a basin table, DOC+ the same red in a run and in a study; variants of one family
    get distinct line styles."""
    run = series_styles(["ground truth", "initial poses (none)", "DOC", "DOC+"])
    study = series_styles(ROWS)
    opt = series_styles(["Adam (paper)", "Gauss-Newton", "Levenberg-Marquardt", "Gauss-Newton, 3 levels"])
    assert run["DOC"]["color"] == study["DOC lr=0.005"]["color"] == opt["Adam (paper)"]["color"]
    assert run["DOC+"]["color"] == study["DOC+ lr=0.005"]["color"]
    assert family("Gauss-Newton, 3 levels") == family("Gauss-Newton") == "gauss-newton"
    assert family("(h) DOC+") == "doc+" and family("(e) DOC w/ SSIM") == "doc"   # Table III's item tags
    assert opt["Gauss-Newton"]["color"] != opt["Levenberg-Marquardt"]["color"]
    doc_variants = [study[r] for r in ROWS[:3]]
    assert len({(s["color"], str(s["ls"])) for s in doc_variants}) == 3


def test_the_checks_catch_what_they_claim_to():
    """A figure built to be unreadable fails each check: a line drawn exactly under an identical
    one, two titles on one spot, a legend on the data, a log axis in scientific notation."""
    from docvo.viz.figures import new_figure

    fig = new_figure(figsize=(4, 3))
    ax = fig.subplots()
    x = np.linspace(1, 10, 20)
    ax.plot(x, x, color="C0", label="under")
    ax.plot(x, x, color="C0", label="over")
    ax.set_yscale("log")
    ax.legend(loc="center")
    ax.text(0.5, 0.5, "on top", transform=ax.transAxes)
    ax.text(0.5, 0.5, "on top too", transform=ax.transAxes)
    found = problems(fig)
    assert found["hidden series"] == ["axes: under", "axes: over"]   # each hides the other
    assert ("on top", "on top too") in found["overlapping texts"]
    assert found["legends over data"] and found["scientific log ticks"]


def test_mask_quality(drawn, make_interval):
    interval = make_interval
    labels = {"occ": "M_o, d_m = 5 m", "std": "M_std", "net": "Depth-CNN M_e < 0.5"}
    iv = {"precision": interval(0.8, 0.05), "recall": interval(0.2, 0.05)}   # every variant the same
    s = {v: {"masks": {k: iv for k in labels}} for v in ("street", "street-occluders", "street-traffic")}
    study_plots.plot_mask_quality(s, labels, "unused.png")
    readable(drawn[0])
