"""Study figures drawn from plain summaries: one panel per perturbation kind present, one line or
box per configuration, and the files written as PNG."""

import numpy as np
import pytest

import docvo.viz.study_plots as study_plots

PNG = b"\x89PNG\r\n\x1a\n"


def summary(kinds=("rotation", "translation", "combined"), labels=("A", "B"), iterations=4):
    """A summary shaped like ``docvo.study.report.summarise``'s, rows kind by kind."""
    rows = []
    for k in kinds:
        for m, (r, t) in enumerate([(0.5, 0.05), (1.0, 0.1)], start=1):
            rows.append({"kind": k, "magnitude": float(m), "unit": "deg" if k == "rotation" else "m", "trials": 2,
                         "rot_deg": r, "trans_m": t, "success_rate": 0.5, "median_final_rot_deg": 0.1, "median_final_trans_m": 0.01})
    return {label: {"by_magnitude": rows, "seconds": 1.0 + j, "mean_rot_err_deg_per_iteration": list(np.geomspace(1, 0.1, iterations)),
                    "mean_trans_err_m_per_iteration": list(np.geomspace(0.1, 0.01, iterations))} for j, label in enumerate(labels)}


@pytest.fixture
def drawn(monkeypatch):
    """The figures the plot functions save, instead of files."""
    figures = []
    monkeypatch.setattr(study_plots, "save_figure", lambda fig, path, dpi=120: figures.append(fig))
    return figures


@pytest.mark.parametrize("kinds", [("rotation", "translation", "combined"), ("translation",)])
def test_convergence_frequency_has_a_panel_per_kind_and_a_line_per_configuration(drawn, kinds):
    study_plots.plot_convergence_frequency(summary(kinds), "unused.png", 0.1, 0.02)
    (fig,) = drawn
    assert [ax.get_title() for ax in fig.axes] == list(kinds)
    assert all(len(ax.get_lines()) == 2 for ax in fig.axes)
    assert "rotation < 0.1 deg and translation < 0.02 m" in fig.get_suptitle()


def test_error_per_iteration_against_time_spreads_iterations_over_the_seconds(drawn):
    study_plots.plot_error_per_iteration(summary(), "unused.png", against="time")
    rot = drawn[0].axes[0]
    assert [line.get_xdata()[-1] for line in rot.get_lines()] == [1.0, 2.0]
    with pytest.raises(ValueError, match="against must be"):
        study_plots.plot_error_per_iteration(summary(), "unused.png", against="frames")


def test_final_errors_has_a_box_per_configuration(drawn):
    study_plots.plot_final_errors({"A": (np.array([0.1, 0.0]), np.array([0.01, 0.0])), "B": (np.ones(3), np.ones(3))}, "unused.png")
    assert [t.get_text() for t in drawn[0].axes[0].get_xticklabels()] == ["A", "B"]


def test_every_study_plot_writes_a_png(tmp_path):
    choice = {"chosen_lr": 1e-3, "per_rate": {"0.0001": {"success_rate": 0.2, "median_final_rot_deg": 0.5},
                                              "0.001": {"success_rate": 0.9, "median_final_rot_deg": 0.05}}}
    rows = {"initial": {"rte_percent": 4.0, "ate": {"rmse": 0.4}, "scene": "street", "noise": "demo", "method": "none", "optimizer": None, "levels": None},
            "doc": {"rte_percent": 1.0, "ate": {"rmse": 0.1}, "scene": "street", "noise": "demo", "method": "doc", "optimizer": "adam", "levels": 1}}
    study_plots.plot_convergence_frequency(summary(), tmp_path / "a.png", 0.1, 0.02)
    study_plots.plot_error_per_iteration(summary(), tmp_path / "b.png")
    study_plots.plot_final_errors({"A": (np.ones(2), np.ones(2))}, tmp_path / "c.png")
    study_plots.plot_learning_rate_choice(tmp_path / "d.png", choice)
    study_plots.plot_sequence_accuracy(rows, tmp_path / "e.png")
    assert all((tmp_path / f"{n}.png").read_bytes()[:8] == PNG for n in "abcde")
