"""Contracts of docvo.viz.run_plots, the figures of one run: what each draws, in which frame and
from which numbers (the figures' readability on hard cases: tests/viz/test_figure_readability.py).
Trajectories are drawn in the first camera's frame, unaligned; error panels are the metrics' own
per-frame terms; a map draws at most ``max_points`` points of a seeded subset."""

from __future__ import annotations

import numpy as np
import pytest

import docvo.viz.run_plots as run_plots
from docvo.correction.error_maps import ErrorMaps
from docvo.geometry.point_cloud import PointCloud
from docvo.metrics.trajectory import frame_to_frame_errors, position_errors

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def drawn(capture_figures):
    """The figures the plot functions save, instead of files."""
    return capture_figures(run_plots)


def _path(n: int, bend: float = 0.0, start_x: float = 0.0) -> np.ndarray:
    """``n`` poses 1 m apart along z, bending in x by ``bend * i^2``, the first at ``x = start_x``."""
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, 2, 3] = np.arange(n, dtype=float)
    T[:, 0, 3] = start_x + bend * np.arange(n) ** 2
    return T


def _lines(ax) -> dict[str, np.ndarray]:
    return {line.get_label(): np.asarray(line.get_xydata()) for line in ax.lines if not line.get_label().startswith("_")}


def test_top_view_draws_the_ground_truth_in_the_first_camera_frame(drawn):
    """Ground truth starting 5 m off is moved to start at the origin (x-z plane, unaligned); each
    estimate is drawn as given, under its label."""
    est = _path(6, 0.01)
    run_plots.plot_top_view("unused.png", _path(6, start_x=5.0), {"DOC": est})
    lines = _lines(drawn[0].axes[0])
    assert list(lines) == ["ground truth", "DOC"]
    assert np.allclose(lines["ground truth"], np.column_stack([np.zeros(6), np.arange(6.0)]))
    assert np.allclose(lines["DOC"], est[:, [0, 2], 3])


def test_top_view_without_ground_truth_draws_the_estimates_only(drawn):
    run_plots.plot_top_view("unused.png", None, {"DOC": _path(4), "DOC+": _path(4, 0.02)})
    assert list(_lines(drawn[0].axes[0])) == ["DOC", "DOC+"]


def test_frame_errors_are_the_metrics_per_frame_terms(drawn):
    """Panel 1 is the aligned position error of every frame, panels 2-3 the frame-to-frame RPE from frame 1."""
    gt, est = _path(8), _path(8, 0.01)
    run_plots.plot_frame_errors("unused.png", gt, {"DOC": est}, alignment="se3")
    ate, _ = position_errors(gt, est, "se3")
    rpe_t, rpe_r = frame_to_frame_errors(gt, est)
    a0, a1, a2 = (_lines(ax)["DOC"] for ax in drawn[0].axes[:3])
    assert np.allclose(a0, np.column_stack([np.arange(8), ate]))
    assert np.allclose(a1, np.column_stack([np.arange(1, 8), rpe_t])) and np.allclose(a2[:, 1], rpe_r)


def test_error_maps_are_written_as_a_png(tmp_path):
    """Fig. 3 goes to the named file as a PNG."""
    rng = np.random.default_rng(0)
    img = rng.uniform(0, 1, (8, 24, 3)).astype(np.float32)
    err = rng.uniform(0, 0.2, (8, 24)).astype(np.float32)
    maps = ErrorMaps(3, img, img, img, err, err / 2, 0.1234, 0.0567)
    path = tmp_path / "maps.png"
    run_plots.plot_error_maps(path, maps, "DOC")
    assert path.read_bytes().startswith(PNG)


def test_error_maps_show_five_panels_with_the_terms_in_the_titles(drawn):
    """Current image, both reconstructions, both error maps, the maps titled with their terms."""
    img = np.zeros((8, 24, 3), np.float32)
    err = np.ones((8, 24), np.float32)
    run_plots.plot_error_maps("unused.png", ErrorMaps(3, img, img, img, err, err, 0.1234, 0.0567), "DOC")
    titles = [ax.get_title() for ax in drawn[0].axes[:5]]
    assert titles[0] == "frame 3: current image" and titles[2] == "reconstructed, after DOC"
    assert "term 0.1234" in titles[3] and "term 0.0567" in titles[4]


def test_a_map_draws_at_most_max_points_of_a_seeded_subset(drawn):
    """Over ``max_points`` a seeded random subset is drawn in both views, the same for the same seed."""
    rng = np.random.default_rng(1)
    cloud = PointCloud(rng.uniform(-5, 5, (500, 3)).astype(np.float32), rng.integers(0, 255, (500, 3)).astype(np.uint8))
    for _ in range(2):
        run_plots.plot_point_cloud_map("unused.png", cloud, _path(5), _path(5, 0.01), "DOC", max_points=100, seed=3)
    first, again = (fig.axes[0].collections[0].get_offsets() for fig in drawn)
    assert len(first) == 100 and np.array_equal(first, again)
    assert set(map(tuple, np.asarray(first))) <= set(map(tuple, cloud.points[:, [0, 2]].astype(float)))
