"""Study figures drawn from plain summaries: one panel per perturbation kind present, one line or
box per configuration, and the files written as PNG."""

import numpy as np
import pytest

import docvo.viz.study_plots as study_plots

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def drawn(capture_figures):
    """The figures the plot functions save, instead of files."""
    return capture_figures(study_plots)


@pytest.mark.parametrize("kinds", [("rotation", "translation", "combined"), ("translation",)])
def test_convergence_frequency_has_a_panel_per_kind_and_a_line_per_configuration(drawn, kinds, make_summary):
    summary = make_summary
    study_plots.plot_convergence_frequency(summary(kinds), "unused.png", 0.1, 0.02)
    (fig,) = drawn
    assert [ax.get_title() for ax in fig.axes] == list(kinds)
    assert all(len(ax.containers) == 2 for ax in fig.axes)  # one error-bar series per configuration
    # the t interval over cells is drawn: the bars of the first series span [0.1, 0.9]
    (segments,) = [c.get_segments() for c in fig.axes[0].containers[0].lines[2]]
    assert all(np.allclose(sorted(seg[:, 1]), [0.1, 0.9]) for seg in segments)
    assert "95 % t intervals" in fig.get_suptitle() and "rotation < 0.1 deg and translation < 0.02 m" in fig.get_suptitle()


def test_convergence_frequency_draws_a_rates_interval_inside_0_and_1(drawn, make_summary):
    """A t interval of few cells may reach below 0 or above 1; a success rate cannot, so its bar
    stops at 0 and 1."""
    summary = make_summary()
    for s in summary.values():
        s["by_magnitude"] = [{**r, "success_interval": {"estimate": 0.5, "low": -0.4, "high": 1.4}} for r in s["by_magnitude"]]
    study_plots.plot_convergence_frequency(summary, "unused.png", 0.1, 0.02)
    (segments,) = [c.get_segments() for c in drawn[0].axes[0].containers[0].lines[2]]
    assert all(np.allclose(sorted(seg[:, 1]), [0.0, 1.0]) for seg in segments)


def test_error_per_iteration_against_time_spreads_iterations_over_the_seconds(drawn, make_summary):
    summary = make_summary
    study_plots.plot_error_per_iteration(summary(), "unused.png", against="time")
    rot = drawn[0].axes[0]
    assert [line.get_xdata()[-1] for line in rot.get_lines()] == [1.0, 2.0]
    with pytest.raises(ValueError, match="against must be"):
        study_plots.plot_error_per_iteration(summary(), "unused.png", against="frames")


def test_final_errors_has_a_box_per_configuration(drawn):
    study_plots.plot_final_errors({"A": (np.array([0.1, 0.0]), np.array([0.01, 0.0])), "B": (np.ones(3), np.ones(3))}, "unused.png")
    assert [t.get_text() for t in drawn[0].axes[0].get_yticklabels()] == ["A (1 at 0 deg)", "B"]


def test_learning_rate_plot_shows_tuning_and_held_out_seeds(drawn, make_interval):
    """Two series (tuning, held-out) in each panel when the choice has held-out figures."""
    interval = make_interval
    per_rate = {str(lr): {"success_rate": 0.5, "success_interval": interval(0.5), "median_final_rot_deg": 0.1,
                          "held_out": {"success_rate": 0.4, "success_interval": interval(0.4), "median_final_rot_deg": 0.12}}
                for lr in (1e-3, 1e-2)}
    study_plots.plot_learning_rate_choice("unused.png", {"chosen_lr": 1e-3, "per_rate": per_rate})
    success, error = drawn[0].axes
    assert len(success.containers) == 2 and len(error.get_lines()) == 2 + 1  # two series and the chosen rate
    assert [t.get_text() for t in error.get_legend().get_texts()] == ["tuning seeds", "held-out seeds"]


def test_every_study_plot_writes_a_png(tmp_path, make_summary, make_interval):
    summary = make_summary
    interval = make_interval
    choice = {"chosen_lr": 1e-3, "per_rate": {"0.0001": {"success_rate": 0.2, "median_final_rot_deg": 0.5},
                                              "0.001": {"success_rate": 0.9, "median_final_rot_deg": 0.05}}}
    metrics = lambda rte, ate: {"rte_percent": interval(rte), "ate_rmse_m": interval(ate, 0.01)}
    rows = {"initial": {"metrics": metrics(4.0, 0.4), "noise": "demo", "method": "none", "optimizer": None, "levels": None},
            "doc": {"metrics": metrics(1.0, 0.1), "noise": "demo", "method": "doc", "optimizer": "adam", "levels": 1}}
    per_scene = {"street": {"cells": ["street-seed0", "street-seed1"], "rows": rows}}
    comparisons = [{"treatment": "B", "difference": interval(0.2)}, {"treatment": "C", "difference": {"estimate": 0.1, "low": None, "high": None}}]
    study_plots.plot_convergence_frequency(summary(), tmp_path / "a.png", 0.1, 0.02)
    study_plots.plot_error_per_iteration(summary(), tmp_path / "b.png")
    study_plots.plot_final_errors({"A": (np.ones(2), np.ones(2))}, tmp_path / "c.png")
    study_plots.plot_learning_rate_choice(tmp_path / "d.png", choice)
    study_plots.plot_sequence_accuracy(per_scene, tmp_path / "e.png")
    study_plots.plot_paired_differences(comparisons, tmp_path / "f.png", "difference")
    assert all((tmp_path / f"{n}.png").read_bytes()[:8] == PNG for n in "abcdef")
