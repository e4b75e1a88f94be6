"""The whole-sequence and mask-quality study figures (docvo.viz.study_plots): the ablation's forest
plot over six variants with its margin band, Adam's budgets joined in the equal-time figure, log
axes not stretched by t intervals that reach below 0, and rates drawn inside [0, 100] %."""

import numpy as np
import pytest

import docvo.viz.study_plots as study_plots
from docvo.testing.figures import problems

VARIANTS = ("street", "street-occluders", "street-traffic", "street-busy", "street-glossy", "street-exposure")


@pytest.fixture
def drawn(capture_figures):
    return capture_figures(study_plots)


def readable(fig) -> None:
    found = problems(fig)
    assert not any(found.values()), found


def test_paired_differences_over_six_variants_three_a_row_with_the_margin_shaded(drawn, make_interval):
    """Six panels in two rows of three, every one readable, each with the margin band [-m, m] and
    every row's point; row labels on the first panel of each row."""
    rows = ("(a) DOC w/o mask", "(h) DOC+", "(f) no d_m")
    comps = [{"treatment": r, "difference": make_interval(0.1 * i, 0.05)} for i, r in enumerate(rows)]
    study_plots.plot_paired_differences({v: comps for v in VARIANTS}, "unused.png", "RTE improvement", margin=0.05)
    fig = drawn[0]
    readable(fig)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 6 and len({round(ax.get_position().y0, 3) for ax in panels}) == 2
    for ax in panels:
        band = ax.patches[0]
        assert np.allclose([band.get_x(), band.get_x() + band.get_width()], [-0.05, 0.05])
        assert len(ax.containers) == len(rows)
    assert "within the margin" in fig._supxlabel.get_text()


def test_accuracy_against_time_joins_the_adam_budgets_and_keeps_log_axes_near_the_data(drawn, make_interval):
    """The rows named as the curve are joined in order of time; an interval reaching below 0 does
    not pull the log axis below a decade under the smallest estimate."""
    def row(name, t, rte, half=0.1):
        return {"metrics": {"rte_percent": make_interval(rte, half), "ate_rmse_m": make_interval(0.01 * rte, 0.01 * half)},
                "noise": "demo", "row": name, "seconds_per_frame": make_interval(t, 0.01)}

    rows = {"i": row("initial poses", 0.0, 9.0), "a": row("Adam (paper)", 0.05, 3.0, half=5.0), "b": row("Adam, 60 iterations", 0.15, 2.0),
            "c": row("Adam, 100 iterations", 0.25, 1.5), "d": row("Gauss-Newton, 3 levels", 0.2, 1.4)}
    curve = ("Adam (paper)", "Adam, 60 iterations", "Adam, 100 iterations")
    study_plots.plot_accuracy_against_time({"street": {"cells": ["a", "b"], "rows": rows}}, "unused.png", curve=curve)
    fig = drawn[0]
    readable(fig)
    rte = fig.axes[0]
    joined = [ln for ln in rte.get_lines() if ln.get_linestyle() == ":"]
    assert len(joined) == 1 and np.allclose(joined[0].get_xdata(), [50, 150, 250]) and np.allclose(joined[0].get_ydata(), [3.0, 2.0, 1.5])
    assert rte.get_ylim()[0] >= 0.7 * 1.4 / 10


def test_sequence_accuracy_log_axis_is_not_stretched_by_a_negative_bound(drawn, make_interval):
    metrics = lambda rte, half: {"rte_percent": make_interval(rte, half), "ate_rmse_m": make_interval(0.01 * rte, 0.01 * half)}  # noqa: E731
    rows = {"initial": {"metrics": metrics(6.0, 0.3), "noise": "demo", "method": "none", "optimizer": None, "levels": None},
            "a": {"metrics": metrics(1.0, 2.0), "noise": "demo", "method": "doc", "optimizer": "adam", "levels": 1},
            "g": {"metrics": metrics(0.6, 0.1), "noise": "demo", "method": "doc", "optimizer": "gauss-newton", "levels": 1}}
    study_plots.plot_sequence_accuracy({"street": {"cells": ["a", "b"], "rows": rows}}, "unused.png")
    readable(drawn[0])
    assert drawn[0].axes[0].get_ylim()[0] >= 0.7 * 0.6 / 10


def test_mask_quality_draws_rates_inside_0_to_100(drawn, make_interval):
    """A t interval of few cells past 0 or 1 is drawn cut at 0 and 100 %."""
    iv = {"precision": make_interval(0.95, 0.2), "recall": make_interval(0.05, 0.2)}
    study_plots.plot_mask_quality({"street": {"masks": {"occ": iv}}}, {"occ": "M_o"}, "unused.png")
    precision, recall = drawn[0].axes[:2]
    for ax, (lo, hi) in ((precision, (75.0, 100.0)), (recall, (0.0, 25.0))):
        segments = ax.containers[0].lines[2][0].get_segments()
        assert np.allclose([segments[0][0][0], segments[0][1][0]], [lo, hi])
