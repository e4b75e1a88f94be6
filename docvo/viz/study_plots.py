"""Figures of the convergence studies (:mod:`docvo.study`), drawn from their plain summaries.

Every function takes the dictionaries a study writes to JSON (or arrays), never study objects, and
saves one PNG atomically (:mod:`docvo.viz.figures`): frequency of convergence against perturbation
size, mean error per iteration (or against wall time), final-error distributions, the learning-rate
choice, and whole-sequence accuracy per optimiser.
"""

from __future__ import annotations

import os
from typing import Any, Mapping, Sequence

import numpy as np

from docvo.viz.figures import new_figure, save_figure
from docvo.viz.style import OTHER_COLOURS, family_colour, legend_outside, plain_ticks, row_colours, series_styles


def plot_convergence_frequency(summary: Mapping[str, Any], path: str | os.PathLike[str], success_rot_deg: float, success_trans_m: float) -> None:
    """Frequency of convergence against perturbation magnitude: one panel per perturbation kind, one
    line per configuration of ``summary`` (:func:`docvo.study.report.summarise`): the mean of the
    per-cell success rates at each size with its 95 % t interval over cells (``success_interval``)
    as error bars, drawn inside [0, 1] (a rate cannot leave it; the t interval of few cells can); the
    title states the success thresholds."""
    # summaries list their rows kind by kind in the table's order (rotation, translation, combined)
    kinds = list(dict.fromkeys(r["kind"] for s in summary.values() for r in s["by_magnitude"]))
    fig = new_figure(figsize=(4.2 * len(kinds), 3.4))
    axes = fig.subplots(1, len(kinds), squeeze=False)
    n = len(summary)
    styles = series_styles(summary)
    for ax, k in zip(axes[0], kinds):
        for j, (label, s) in enumerate(summary.items()):
            rows = [r for r in s["by_magnitude"] if r["kind"] == k]
            # a small multiplicative x offset per configuration keeps equal rates apart on the log axis
            x = np.array([r["magnitude"] for r in rows]) * 1.06 ** (j - (n - 1) / 2)
            y = np.array([r["success_rate"] for r in rows])
            lo, hi = _rate_bounds([r.get("success_interval") for r in rows], y)
            # thin bars: the t interval of few cells is long, and thick ones would hide the lines
            ax.errorbar(x, y, yerr=[y - lo, hi - y], ms=4, capsize=2, elinewidth=0.9, label=label, **styles[label])
        rows = [r for r in next(iter(summary.values()))["by_magnitude"] if r["kind"] == k]
        ax.set_xscale("log")
        ax.minorticks_off()
        if k == "combined":
            ticks = [f"{r['rot_deg']:g} deg\n{r['trans_m']:g} m" for r in rows]
            xlabel = "perturbation (rotation and translation)"
        else:
            ticks = [f"{r['magnitude']:g}" for r in rows]
            xlabel = f"perturbation ({'deg' if k == 'rotation' else 'm'})"
        ax.set_xticks([r["magnitude"] for r in rows], ticks, fontsize=7)
        ax.set(xlabel=xlabel, ylabel="frequency of convergence", title=k, ylim=(-0.03, 1.03))
        ax.grid(alpha=0.3)
    legend_outside(axes[0][-1])
    fig.suptitle(f"success, mean over cells (95 % t intervals): rotation < {success_rot_deg} deg and translation < {success_trans_m} m",
                 fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_error_per_iteration(summary: Mapping[str, Any], path: str | os.PathLike[str], against: str = "iteration") -> None:
    """Mean rotation and translation error of the table per iterate, against the iteration or
    (``against="time"``) the wall time, the iterations spread evenly over each configuration's
    measured ``seconds`` on a log time axis (iterate 0, the start all share, is left out there).
    Line styles alternate and each line ends in a marker, so that nearly equal series stay
    visible; the legend sits outside the panels."""
    if against not in ("iteration", "time"):
        raise ValueError(f"against must be 'iteration' or 'time', got {against!r}")
    fig = new_figure(figsize=(10.5, 3.4))
    a, b = fig.subplots(1, 2)
    styles = series_styles(summary)
    for label, s in summary.items():
        rot, trans = s["mean_rot_err_deg_per_iteration"], s["mean_trans_err_m_per_iteration"]
        if against == "iteration":
            x = np.arange(len(rot))
        else:
            x = np.linspace(0, s["seconds"], len(rot))[1:]
            rot, trans = rot[1:], trans[1:]
        for ax, y in ((a, rot), (b, trans)):
            ax.plot(x, y, ms=4, markevery=[len(x) - 1], label=label, **styles[label])
    xlabel = "iteration" if against == "iteration" else "wall time for the table (s, log)"
    a.set(xlabel=xlabel, ylabel="mean rotation error (deg)", yscale="log")
    b.set(xlabel=xlabel, ylabel="mean translation error (m)", yscale="log")
    for ax in (a, b):
        if against == "time":
            ax.set_xscale("log")
            plain_ticks(ax.xaxis)
        plain_ticks(ax.yaxis)
        ax.grid(alpha=0.3)
    legend_outside(b)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_final_errors(final_errors: Mapping[str, tuple[np.ndarray, np.ndarray]], path: str | os.PathLike[str]) -> None:
    """Horizontal box plots of the final rotation (deg) and translation (m) errors, ``label -> (rot
    (n,), trans (n,))``, one box per configuration in its method's colour (labels read across, however
    long), on log axes: errors of exactly 0 (a start kept at the truth) cannot be drawn there and
    are counted in the label instead of being floored, and the infinite errors of hypotheses a
    method failed on are left out."""
    labels = list(final_errors)
    styles = series_styles(labels)
    fig = new_figure(figsize=(10, 1.2 + 0.45 * len(labels)))
    axes = fig.subplots(1, 2, sharey=True)
    names = list(labels)
    for ax, k, name in ((axes[0], 0, "final rotation error (deg)"), (axes[1], 1, "final translation error (m)")):
        for i, label in enumerate(labels):
            x = np.asarray(final_errors[label][k], float)
            x = x[np.isfinite(x)]
            positive = x[x > 0]
            zeros = int((x == 0).sum())
            y = len(labels) - i
            if len(positive):
                box = ax.boxplot([positive], positions=[y], widths=0.6, orientation="horizontal", patch_artist=True,
                                 medianprops={"color": "black"}, flierprops={"ms": 2, "alpha": 0.3, "mec": "0.4"})
                for patch in box["boxes"]:
                    patch.set(facecolor=styles[label]["color"], alpha=0.35, edgecolor=styles[label]["color"])
            if zeros and k == 0:
                names[i] = f"{label} ({zeros} at 0 deg)"
        ax.set(xlabel=name, xscale="log", ylim=(0.4, len(labels) + 0.6))
        plain_ticks(ax.xaxis)
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(range(len(labels), 0, -1), names, fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_learning_rate_choice(path: str | os.PathLike[str], choice: Mapping[str, Any]) -> None:
    """Success rate (mean over cells, 95 % t intervals drawn inside [0, 1]) and median final
    rotation error against the Adam rate, on the tuning seeds and (where ``choice`` has them) the
    held-out seeds (``choice`` of
    :func:`docvo.study.presets.learning_rate.choose_learning_rate`), the chosen rate dotted; both
    splits in DOC's colour (the second a shade of it)."""
    lrs = np.array([float(k) for k in choice["per_rate"]])
    splits = [("tuning seeds", lambda v: v, "o-")]
    if all("held_out" in v for v in choice["per_rate"].values()):
        splits.append(("held-out seeds", lambda v: v["held_out"], "s--"))
    fig = new_figure(figsize=(9, 3.4))
    a, b = fig.subplots(1, 2)
    for j, (name, get, style) in enumerate(splits):
        colour = family_colour("doc", j)  # both splits are DOC's Adam, told apart by marker and dashes
        vals = [get(v) for v in choice["per_rate"].values()]
        y = np.array([v["success_rate"] for v in vals])
        lo, hi = _rate_bounds([v.get("success_interval") for v in vals], y)
        x = lrs * 1.05 ** (j - (len(splits) - 1) / 2)
        a.errorbar(x, y, yerr=[y - lo, hi - y], fmt=style, ms=4, capsize=2, label=name, color=colour)
        b.plot(x, [v["median_final_rot_deg"] for v in vals], style, ms=4, label=name, color=colour)
    a.set(xscale="log", xlabel="Adam learning rate", ylabel="frequency of convergence", ylim=(-0.03, 1.03))
    b.set(xscale="log", yscale="log", xlabel="Adam learning rate", ylabel="median final rotation error (deg)")
    for ax in (a, b):
        ax.axvline(choice["chosen_lr"], color="k", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
        plain_ticks(ax.yaxis)
        plain_ticks(ax.xaxis)
    legend_outside(b)
    fig.suptitle(f"chosen on the tuning seeds: lr = {choice['chosen_lr']:g} (dotted)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_sequence_accuracy(per_scene: Mapping[str, Mapping[str, Any]], path: str | os.PathLike[str]) -> None:
    """Mean RTE (%) and ATE (m) over a scene's cells with 95 % t intervals: one panel per
    (scene, noise) and metric, one bar group per method and optimiser (in the optimiser's colour),
    pyramid depths side by side (solid, then hatched), the initial poses' mean as a dashed line.  ``per_scene``: scene -> ``{"rows": label -> row}``
    with each row's ``noise``, ``method``, ``optimizer``, ``levels`` and ``metrics`` (intervals)."""
    groups = [(scene, noise) for scene, v in per_scene.items() for noise in dict.fromkeys(r["noise"] for r in v["rows"].values())]
    rows_all = [r for v in per_scene.values() for r in v["rows"].values()]
    opts = list(dict.fromkeys(r["optimizer"] for r in rows_all if r["method"] != "none"))
    levels = sorted({r["levels"] for r in rows_all if r["method"] != "none"})
    names = {"adam": "Adam", "gauss-newton": "GN", "levenberg-marquardt": "LM"}
    full = {"adam": "Adam", "gauss-newton": "Gauss-Newton", "levenberg-marquardt": "Levenberg-Marquardt"}
    colours = {o: series_styles([full.get(o, o)])[full.get(o, o)]["color"] for o in opts}
    fig = new_figure(figsize=(4.6 * len(groups), 6.4))
    axes = fig.subplots(2, len(groups), squeeze=False)
    width = 0.8 / max(len(levels), 1)
    for col, (scene, noise) in enumerate(groups):
        sel = [r for r in per_scene[scene]["rows"].values() if r["noise"] == noise]
        base = next(r for r in sel if r["method"] == "none")
        ticks = [(m, o) for m in ("doc", "doc+") for o in opts]
        for row_i, (metric, label) in enumerate((("rte_percent", "RTE (%)"), ("ate_rmse_m", "ATE RMSE (m)"))):
            ax = axes[row_i][col]
            estimates: list[float] = []
            lows: list[float] = []
            for k, lv in enumerate(levels):
                found = [next((r["metrics"][metric] for r in sel if r["method"] == m and r["optimizer"] == o and r["levels"] == lv), None) for m, o in ticks]
                y = np.array([np.nan if f is None else f["estimate"] for f in found])
                lo, hi = _interval_bounds(found, y)
                estimates += list(y)
                lows += list(lo)
                # Colour = the optimiser (as in every figure), fill = the pyramid depth (solid, then hatched).
                ax.bar(np.arange(len(ticks)) + (k - (len(levels) - 1) / 2) * width, y, width, yerr=[y - lo, hi - y], capsize=2,
                       color=[colours[o] if k == 0 else "white" for _, o in ticks], edgecolor=[colours[o] for _, o in ticks],
                       hatch=HATCHES[k % len(HATCHES)], lw=1.0, error_kw={"lw": 0.8})
            ax.axhline(base["metrics"][metric]["estimate"], color="k", ls="--", lw=0.8, label="initial poses")
            ax.set_xticks(range(len(ticks)), [f"{m.upper()}\n{names.get(o, o)}" for m, o in ticks], fontsize=7)
            ax.set(ylabel=label, yscale="log")
            _log_floor(ax, estimates, lows)
            plain_ticks(ax.yaxis)
            ax.set_title(f"{scene}, {noise} ({len(per_scene[scene]['cells'])} seeds)", fontsize=9)
            ax.grid(alpha=0.3, axis="y")
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(facecolor=colours[o], edgecolor=colours[o], label=names.get(o, o)) for o in opts]
    handles += [Patch(facecolor="white" if k else "0.6", edgecolor="0.3", hatch=HATCHES[k % len(HATCHES)], label=f"{lv} level{'s' if lv != 1 else ''}")
                for k, lv in enumerate(levels)]
    handles.append(Line2D([], [], color="k", ls="--", lw=0.8, label="initial poses"))
    legend_outside(axes[0][-1], handles=handles)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


#: Fills of the pyramid depths side by side in a bar group: solid, then hatched.
HATCHES = ("", "///", "xx", "..")


def plot_accuracy_against_time(per_scene: Mapping[str, Mapping[str, Any]], path: str | os.PathLike[str], curve: Sequence[str] = ()) -> None:
    """Mean RTE (%) and ATE (m) of each row against its mean wall time per frame, both with their
    95 % t intervals: one panel per (scene, noise) and metric, one marker per row in its method's
    colour, the rows named in ``curve`` (Adam's iteration budgets) joined in order of time by a thin
    line of their colour (the curve an equal-time comparison reads), the initial poses' mean as a
    dashed line.  ``per_scene``: scene -> ``{"cells", "rows": label -> row}`` with each row's
    ``noise``, ``row`` (the row's name across noises), ``seconds_per_frame`` and ``metrics``
    (intervals)."""
    from matplotlib.ticker import LogLocator, NullFormatter

    groups = [(scene, noise) for scene, v in per_scene.items() for noise in dict.fromkeys(r["noise"] for r in v["rows"].values())]
    names = list(dict.fromkeys(r["row"] for v in per_scene.values() for r in v["rows"].values() if r["row"] != "initial poses"))
    styles = series_styles(names)
    fig = new_figure(figsize=(3.9 * len(groups) + 2.2, 6.0))
    axes = fig.subplots(2, len(groups), squeeze=False)
    for col, (scene, noise) in enumerate(groups):
        sel = {r["row"]: r for r in per_scene[scene]["rows"].values() if r["noise"] == noise}
        for row_i, (metric, label) in enumerate((("rte_percent", "RTE (%)"), ("ate_rmse_m", "ATE RMSE (m)"))):
            ax = axes[row_i][col]
            drawn: dict[str, list[float]] = {"x": [], "x low": [], "y": [], "y low": []}
            for name in names:
                r = sel[name]
                t, m = r["seconds_per_frame"], r["metrics"][metric]
                x, y = 1e3 * t["estimate"], m["estimate"]
                (xl, xh), (yl, yh) = ((1e3 * _finite_or(t.get("low"), t["estimate"]), 1e3 * _finite_or(t.get("high"), t["estimate"])),
                                      (_finite_or(m.get("low"), y), _finite_or(m.get("high"), y)))
                st = styles[name]
                for key, v in (("x", x), ("x low", xl), ("y", y), ("y low", yl)):
                    drawn[key].append(v)
                ax.errorbar([x], [y], xerr=[[x - xl], [xh - x]], yerr=[[y - yl], [yh - y]], color=st["color"], marker=st["marker"],
                            ms=6, ls="none", capsize=2, lw=0.9, label=name)
            joined = sorted((1e3 * sel[n]["seconds_per_frame"]["estimate"], sel[n]["metrics"][metric]["estimate"]) for n in curve if n in sel)
            if len(joined) > 1:
                ax.plot(*zip(*joined), color=styles[curve[0]]["color"], lw=0.7, ls=":", zorder=1)
            ax.axhline(sel["initial poses"]["metrics"][metric]["estimate"], color="k", ls="--", lw=0.8, label="initial poses")
            ax.set(xlabel="wall time per frame (ms, log)", ylabel=label, xscale="log", yscale="log")
            _log_floor(ax, drawn["y"], drawn["y low"])
            _log_floor(ax, drawn["x"], drawn["x low"], axis="x")
            for axis in (ax.xaxis, ax.yaxis):  # labels at 1, 2 and 5 of each decade only: the minor ones crowd
                axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
                plain_ticks(axis)
                axis.set_minor_formatter(NullFormatter())
            ax.set_title(f"{scene}, {noise} ({len(per_scene[scene]['cells'])} seeds)", fontsize=9)
            ax.grid(alpha=0.3, which="both")
    legend_outside(axes[0][-1])
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def _log_floor(ax: Any, estimates: Sequence[float], lows: Sequence[float], axis: str = "y") -> None:
    """A log axis' lower limit below the smallest positive estimate and interval bound drawn, but at
    most one decade below the smallest estimate: the t interval of a positive metric over few cells
    can reach 0 or below, and its bar is then cut at the axis instead of stretching it by decades."""
    est = np.asarray([x for x in estimates if np.isfinite(x) and x > 0], dtype=np.float64)
    if not est.size:
        return
    low = [x for x in lows if np.isfinite(x) and x > 0]
    floor = 0.7 * max(min([float(est.min()), *low]), float(est.min()) / 10)
    (ax.set_ylim if axis == "y" else ax.set_xlim)(floor, None)


def _finite_or(v: float | None, default: float) -> float:
    return default if v is None or not np.isfinite(v) else float(v)


def plot_paired_differences(comparisons: Sequence[Mapping[str, Any]] | Mapping[str, Sequence[Mapping[str, Any]]],
                            path: str | os.PathLike[str], xlabel: str,
                            families: Mapping[str, str] | None = None, margin: float | None = None) -> None:
    """Each comparison's paired difference (``difference``: an interval dict) as a point with its 95 %
    t interval, one line per comparison labelled ``treatment`` (a forest plot), zero marked; a
    comparison without an interval (one cell) is drawn as a hollow point.  A mapping ``panel title
    -> comparisons`` (the same treatments in each) draws one panel per entry, three to a row.  Each
    row is in its method family's colour (:func:`docvo.viz.style.row_colours`; ``families`` names
    the family of rows whose label does not).  ``margin`` (> 0, in the differences' units) shades
    ``[-margin, margin]``: a difference inside it is too small to count."""
    panels = dict(comparisons) if isinstance(comparisons, Mapping) else {"": comparisons}
    labels = list(dict.fromkeys(c["treatment"] for cs in panels.values() for c in cs))
    colours = row_colours(labels, families)
    ncols = min(len(panels), 3)
    nrows = -(-len(panels) // ncols)
    fig = new_figure(figsize=(3.0 + 3.2 * ncols if len(panels) > 1 else 7.5, nrows * (0.8 + 0.32 * max(len(labels), 1)) + 0.3))
    grid = fig.subplots(nrows, ncols, sharey=True, squeeze=False)
    axes = grid.ravel()
    for ax, (title, cs) in zip(axes, panels.items()):
        if margin is not None:
            ax.axvspan(-margin, margin, color="0.85", lw=0, zorder=0)
        for c in cs:
            d = c["difference"]
            y = len(labels) - 1 - labels.index(c["treatment"])
            if d["low"] is None:
                ax.plot([d["estimate"]], [y], "o", mfc="none", color=colours[c["treatment"]])
            else:
                ax.errorbar([d["estimate"]], [y], xerr=[[d["estimate"] - d["low"]], [d["high"] - d["estimate"]]], fmt="o", color=colours[c["treatment"]], capsize=3)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel(xlabel if len(panels) == 1 else "", fontsize=8)
        if title:
            ax.set_title(title, fontsize=8)
        ax.grid(alpha=0.3, axis="x")
        ax.tick_params(axis="x", labelsize=7)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    for row in grid:
        row[0].set_yticks(range(len(labels)), labels[::-1], fontsize=7)
    if len(panels) > 1:
        fig.supxlabel(xlabel + (f"; shaded: within the margin (+-{margin:g})" if margin is not None else ""), fontsize=8)
    elif margin is not None:
        axes[0].set_xlabel(f"{xlabel}; shaded: within the margin (+-{margin:g})", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_mask_quality(summary: Mapping[str, Any], labels: Mapping[str, str], path: str | os.PathLike[str]) -> None:
    """Precision (left) and recall (right) of each mask, one row per mask of ``labels`` (key ->
    label), one marker per scene variant of ``summary`` (``mask-quality``'s ``variants``) with its
    95 % t interval (drawn inside [0, 100] %), variants offset vertically within a row so none hides
    another; legend below.  The variants are scenes, not methods, so they take none of the method
    families' colours."""
    keys = [k for k in labels if any(k in v["masks"] for v in summary.values())]
    names = list(summary)
    fig = new_figure(figsize=(10.0, 1.2 + 0.36 * len(keys)))
    axes = fig.subplots(1, 2, sharey=True)
    markers = "osD^vP*X"
    for ax, metric in zip(axes, ("precision", "recall")):
        seen: set[str] = set()
        for j, name in enumerate(names):
            off = 0.7 * (j - (len(names) - 1) / 2) / max(len(names), 1)
            for i, k in enumerate(keys):
                m = summary[name]["masks"].get(k)
                iv = None if m is None else m[metric]
                if iv is None or iv["estimate"] is None:
                    continue
                y = len(keys) - 1 - i + off
                e = 100 * iv["estimate"]
                # drawn inside [0, 100]: a rate cannot leave it, the t interval of few cells can
                lo = e if iv["low"] is None else max(0.0, 100 * iv["low"])
                hi = e if iv["high"] is None else min(100.0, 100 * iv["high"])
                ax.errorbar([e], [y], xerr=[[e - lo], [hi - e]], fmt=markers[j % len(markers)], ms=4, capsize=2, lw=1,
                            color=OTHER_COLOURS[j % len(OTHER_COLOURS)], label=None if name in seen else name)
                seen.add(name)
        ax.set_xlim(-3, 103)
        ax.set_xlabel(f"{metric} (%)", fontsize=8)
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(range(len(keys)), [labels[k] for k in keys][::-1], fontsize=7)
    handles, names_drawn = axes[1].get_legend_handles_labels()
    unique = dict(zip(names_drawn, handles))
    fig.legend(unique.values(), unique.keys(), loc="lower center", ncol=min(len(unique), 6), fontsize=7, frameon=False)
    fig.suptitle("masks against the renderer's exact masks (mean over cells, 95 % t interval)", fontsize=9)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    save_figure(fig, path, dpi=110)


def _rate_bounds(intervals: Sequence[Mapping[str, Any] | None], estimate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_interval_bounds` of success rates, clipped to [0, 1] for drawing."""
    lo, hi = _interval_bounds(intervals, estimate)
    return np.clip(lo, 0.0, 1.0), np.clip(hi, 0.0, 1.0)


def _interval_bounds(intervals: Sequence[Mapping[str, Any] | None], estimate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of interval dicts, the estimate where there is none (no error bar)."""
    lo = np.array([e if d is None or d.get("low") is None else d["low"] for d, e in zip(intervals, estimate)], float)
    hi = np.array([e if d is None or d.get("high") is None else d["high"] for d, e in zip(intervals, estimate)], float)
    return lo, hi
