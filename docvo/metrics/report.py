"""Plain-text report of an :class:`~docvo.metrics.trajectory.EvaluationResult`, laid out the way ``evo`` prints.

Each block is a title, a blank line and ``name<TAB>value`` rows with names right-aligned to 10
characters and values with 6 decimals, as in ``evo_ape`` / ``evo_rpe`` output. The report ends with
a one-line-per-metric summary table. Pure formatting: no I/O, no computation beyond the result.
"""

from __future__ import annotations

from docvo.metrics.trajectory import ErrorStatistics, EvaluationResult

_ALIGNMENT_TITLES = {
    "none": "(not aligned)",
    "se3": "(with SE(3) Umeyama alignment)",
    "sim3": "(with Sim(3) Umeyama alignment)",
}


def _lengths(values: tuple[float, ...]) -> str:
    return ", ".join(f"{v:g}" for v in values)


def _stats_block(title: str, stats: ErrorStatistics) -> str:
    rows = {
        "max": stats.max,
        "mean": stats.mean,
        "median": stats.median,
        "min": stats.min,
        "rmse": stats.rmse,
        "sse": stats.sse,
        "std": stats.std,
    }
    return f"{title}\n\n" + "".join(f"{name:>10}\t{value:.6f}\n" for name, value in rows.items())


def format_evaluation(result: EvaluationResult, reference: str = "ground truth", estimate: str = "estimate") -> str:
    """The text ``docvo eval GT EST`` prints: KITTI RTE/RRE, APE (ATE) and RPE blocks, then a summary table.

    ``reference`` and ``estimate`` are the names shown (typically the two file paths). The segment
    lengths used are always printed, with whether they are the devkit's and those that fit no
    segment; where none fits, ATE and RPE are still printed and the KITTI block says why not.
    """
    unused = tuple(x for x, n in zip(result.segment_lengths, result.segments_per_length) if n == 0)
    which = ("the KITTI devkit's lengths" if result.devkit_lengths
             else "not the devkit's 100..800 m: not comparable with published KITTI figures")
    kitti_title = (
        f"KITTI relative errors for segment lengths {_lengths(result.segment_lengths)} (m; {which})\n"
        f"(distances along the reference, start frames every {result.step_size} frames, "
        f"{result.num_segments} segments pooled"
        + (f"; no segment for {_lengths(unused)} m" if unused and result.has_kitti else "")
        + ")"
    )
    if result.has_kitti:
        kitti = (
            f"{kitti_title}\n\n"
            f"{'RTE':>10}\t{result.rte_percent:.6f}\t%\n"
            f"{'RRE':>10}\t{result.rre_deg_per_100m:.6f}\tdeg/100m\n"
        )
    else:
        kitti = f"{kitti_title}\n\nRTE and RRE not computed: {result.kitti_note}\n"
    ape_title = "APE w.r.t. translation part (m)\n" + _ALIGNMENT_TITLES[result.alignment]
    if result.alignment == "sim3":
        ape_title += f"\n(scale correction {result.alignment_scale:.6f})"
    consecutive = "for delta = 1 (frames) using consecutive pairs"
    summary_rows = [
        *((("RTE", result.rte_percent, "%"), ("RRE", result.rre_deg_per_100m, "deg/100m")) if result.has_kitti else ()),
        ("ATE rmse", result.ate.rmse, "m"),
        ("RPE t rmse", result.rpe_trans.rmse, "m"),
        ("RPE R rmse", result.rpe_rot.rmse, "deg"),
    ]
    summary = (
        f"Summary ({result.num_poses} poses, segment lengths {_lengths(result.segment_lengths)} m, "
        f"ATE alignment {result.alignment})\n\n"
        + "".join(f"{name:>10}\t{value:.6f}\t{unit}\n" for name, value, unit in summary_rows)
    )
    blocks = [
        f"{estimate} against {reference}: {result.num_poses} poses\n",
        kitti,
        _stats_block(ape_title, result.ate),
        _stats_block(f"RPE w.r.t. translation part (m)\n{consecutive}", result.rpe_trans),
        _stats_block(f"RPE w.r.t. rotation angle in degrees (deg)\n{consecutive}", result.rpe_rot),
        summary,
    ]
    return "\n".join(blocks)
