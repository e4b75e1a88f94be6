"""Shared builders of the study-figure tests: summaries and intervals shaped like a study's."""

import numpy as np
import pytest


def summary(kinds=("rotation", "translation", "combined"), labels=("A", "B"), iterations=4):
    """A summary shaped like ``docvo.study.report.summarise``'s, rows kind by kind."""
    rows = []
    for k in kinds:
        for m, (r, t) in enumerate([(0.5, 0.05), (1.0, 0.1)], start=1):
            rows.append({"kind": k, "magnitude": float(m), "unit": "deg" if k == "rotation" else "m", "trials": 2,
                         "rot_deg": r, "trans_m": t, "success_rate": 0.5, "median_final_rot_deg": 0.1, "median_final_trans_m": 0.01,
                         "success_interval": {"estimate": 0.5, "low": 0.1, "high": 0.9}})
    return {label: {"by_magnitude": rows, "seconds": 1.0 + j, "mean_rot_err_deg_per_iteration": list(np.geomspace(1, 0.1, iterations)),
                    "mean_trans_err_m_per_iteration": list(np.geomspace(0.1, 0.01, iterations))} for j, label in enumerate(labels)}


def interval(estimate, half=0.1):
    return {"estimate": estimate, "low": estimate - half, "high": estimate + half}


@pytest.fixture
def make_summary():
    """:func:`summary`, for the tests (test modules import no other test module)."""
    return summary


@pytest.fixture
def make_interval():
    """:func:`interval`."""
    return interval


@pytest.fixture
def capture_figures(monkeypatch):
    """Called with a plotting module (``docvo.viz.run_plots``, ``docvo.viz.study_plots``): the list
    that the figures its functions save go into, instead of files."""
    def capture(module):
        figures = []
        monkeypatch.setattr(module, "save_figure", lambda fig, path, dpi=120: figures.append(fig))
        return figures
    return capture
