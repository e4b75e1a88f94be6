"""Figures of a run (matplotlib figures written to files, :mod:`docvo.viz.figures`): trajectories, per-frame errors, the paper's
Fig. 3 error maps and Fig. 1 point-cloud map.

Trajectories are drawn in the first camera's frame (the estimate's world frame, OpenCV: x right,
y down, z forward); ground truth is brought there with ``inv(T_w_c0) @ T_w_c``
(:func:`docvo.geometry.trajectory.rebase_to_first`), unaligned, so the
drift is what the chained estimate really does.  "Top view" is the x-z plane seen from above.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Mapping

import numpy as np
from matplotlib import patheffects
from matplotlib.ticker import MaxNLocator
from numpy.typing import NDArray

from docvo.geometry.trajectory import rebase_to_first
from docvo.metrics.alignment import AlignMethod
from docvo.metrics.trajectory import frame_to_frame_errors, position_errors
from docvo.viz.figures import new_figure, save_figure
from docvo.viz.style import legend_outside, series_styles

if TYPE_CHECKING:  # annotations: viz loads without torch (tests/layers checks them as imports all the same)
    from docvo.correction.error_maps import ErrorMaps
    from docvo.geometry.point_cloud import PointCloud

Poses = NDArray[np.float64]


def plot_top_view(path: str | os.PathLike[str], gt_w_c: Poses | None, estimates: Mapping[str, Poses]) -> None:
    """Ground truth (where there is one) against each estimate, x-z plane of the first camera; each
    method in its own colour and line style (:mod:`docvo.viz.style`), the legend outside."""
    fig = new_figure(figsize=(7.5, 6))
    ax = fig.subplots()
    styles = series_styles(["ground truth", *estimates])
    if gt_w_c is not None:
        gt = rebase_to_first(gt_w_c)
        st = styles["ground truth"]
        ax.plot(gt[:, 0, 3], gt[:, 2, 3], lw=st["lw"], label="ground truth", color=st["color"])
    for name, est in estimates.items():
        st = styles[name]
        ax.plot(est[:, 0, 3], est[:, 2, 3], label=name, ms=4, markevery=[len(est) - 1], **st)
    ax.plot(0, 0, "ko", ms=4)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Top view (first camera frame, unaligned)")
    legend_outside(ax, fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)


def plot_frame_errors(
    path: str | os.PathLike[str], gt_w_c: Poses, estimates: Mapping[str, Poses], alignment: AlignMethod = "se3"
) -> None:
    """Per frame: position error after ``alignment`` (ATE's terms) and frame-to-frame RPE."""
    fig = new_figure(figsize=(9.5, 8))
    axes = fig.subplots(3, 1, sharex=True)
    styles = series_styles(estimates)
    for name, est in estimates.items():
        ate, _ = position_errors(gt_w_c, est, alignment)
        rpe_t, rpe_r = frame_to_frame_errors(gt_w_c, est)
        frames = np.arange(len(est))
        st = {k: styles[name][k] for k in ("color", "ls", "lw")}
        axes[0].plot(frames, ate, label=name, **st)
        axes[1].plot(frames[1:], rpe_t, label=name, **st)
        axes[2].plot(frames[1:], rpe_r, label=name, **st)
    axes[0].set_ylabel(f"position error (m)\n{alignment} aligned")
    axes[1].set_ylabel("RPE translation (m)")
    axes[2].set_ylabel("RPE rotation (deg)")
    axes[2].set_xlabel("frame")
    for ax in axes:
        ax.grid(alpha=0.3)
    legend_outside(axes[0], fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def plot_error_maps(path: str | os.PathLike[str], maps: ErrorMaps, method: str) -> None:
    """Fig. 3: current image, reconstructions and photometric errors before and after correction."""
    vmax = float(np.percentile(np.concatenate([maps.error_before.ravel(), maps.error_after.ravel()]), 99)) or 1.0
    panels = [
        (maps.image_cur, f"frame {maps.frame}: current image"),
        (maps.warped_before, "reconstructed, initial pose"),
        (maps.warped_after, f"reconstructed, after {method}"),
        (maps.error_before, f"photometric error, initial pose (term {maps.loss_before:.4f})"),
        (maps.error_after, f"photometric error, after {method} (term {maps.loss_after:.4f})"),
    ]
    H, W = maps.error_before.shape
    fig = new_figure(figsize=(7, len(panels) * (6 * H / W + 0.35)), layout="constrained")
    axes = fig.subplots(len(panels), 1)
    for ax, (img, title) in zip(axes, panels):
        if img.ndim == 3:
            ax.imshow(np.clip(img, 0, 1))
        else:
            im = ax.imshow(img, cmap="inferno", vmin=0, vmax=vmax)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    fig.colorbar(im, ax=list(axes[3:]), shrink=0.9, label="photometric error")
    save_figure(fig, path)


def plot_point_cloud_map(
    path: str | os.PathLike[str],
    cloud: PointCloud,
    gt_w_c: Poses | None,
    est_e_c: Poses,
    method: str,
    max_points: int = 40000,
    seed: int = 0,
) -> None:
    """Fig. 1: the map in a top view and a perspective view, with the estimate and the ground truth
    (where there is one).

    At most ``max_points`` points (a seeded random subset) are drawn; the PLY file has all of them.
    """
    idx = np.arange(len(cloud))
    if len(idx) > max_points:
        idx = np.sort(np.random.default_rng(seed).choice(len(idx), max_points, replace=False))
    p, c = cloud.points[idx], cloud.colors[idx] / 255.0
    gt = rebase_to_first(gt_w_c) if gt_w_c is not None else None
    fig = new_figure(figsize=(13, 6))
    ax = fig.add_subplot(1, 2, 1)
    colour = series_styles(["ground truth", method])[method]["color"]
    ax.scatter(p[:, 0], p[:, 2], c=c, s=0.5, linewidths=0)
    if gt is not None:
        ax.plot(gt[:, 0, 3], gt[:, 2, 3], "k-", lw=1.5, label="ground truth")
    # a white halo keeps the estimate readable over points of any colour (grey for the start)
    halo = [patheffects.Stroke(linewidth=3.5, foreground="white"), patheffects.Normal()]
    ax.plot(est_e_c[:, 0, 3], est_e_c[:, 2, 3], "--", color=colour, lw=1.8, label=method, path_effects=halo)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.xaxis.set_major_locator(MaxNLocator(5))   # a long thin map otherwise crowds its x ticks
    ax.set_title(f"Map: {method}, top view", fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=2, frameon=False)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    ax3.set_proj_type("persp")
    # Axes (x, z, -y): forward into the picture, up = -y (OpenCV y points down).
    ax3.scatter(p[:, 0], p[:, 2], -p[:, 1], c=c, s=0.5, linewidths=0, depthshade=False)
    if gt is not None:
        ax3.plot(gt[:, 0, 3], gt[:, 2, 3], -gt[:, 1, 3], "k-", lw=1.5)
    ax3.plot(est_e_c[:, 0, 3], est_e_c[:, 2, 3], -est_e_c[:, 1, 3], "--", color=colour, lw=1.8, path_effects=halo)
    ax3.view_init(elev=25, azim=-120)
    xyz = np.column_stack([p[:, 0], p[:, 2], -p[:, 1]]) if len(p) else est_e_c[:, :3, 3][:, [0, 2, 1]]
    extent = np.maximum(np.ptp(xyz, axis=0), 1.0)
    # a street is long and flat: true proportions squash the height into overprinted ticks, so the
    # height is drawn at least an eighth of the longest extent and the title says it is stretched
    stretch = max(1.0, extent.max() / 8 / extent[2])
    ax3.set_box_aspect(extent * [1, 1, stretch])
    for axis, n in ((ax3.xaxis, 4), (ax3.yaxis, 4), (ax3.zaxis, 3)):
        axis.set_major_locator(MaxNLocator(n))   # few ticks: a 3-D axis seen end-on overprints its labels
    ax3.tick_params(labelsize=7)
    ax3.set_xlabel("x (m)", fontsize=8)
    ax3.set_ylabel("z (m)", fontsize=8)
    ax3.zaxis.set_rotate_label(False)           # read bottom to top, not upside down
    ax3.set_zlabel("up (m)", rotation=90, fontsize=8)
    ax3.set_title("perspective view" + (f" (height x{stretch:.0f})" if stretch >= 1.5 else ""), fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
