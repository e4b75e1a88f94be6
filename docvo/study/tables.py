"""Markdown tables of study results (the README's study tables are pasted from a campaign's
``summary.md``, never typed)."""

from __future__ import annotations

from typing import Any, Sequence

from docvo.study.intervals import Interval


def markdown_table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub Markdown table; every row must have ``len(head)`` cells."""
    for r in rows:
        if len(r) != len(head):
            raise ValueError(f"markdown_table: a row has {len(r)} cells, the head {len(head)}: {list(r)}")
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


#: How a metric is named in a table (differences of rates are in percentage points).
METRIC_LABELS = {
    "success_rate": "success (points)",
    "rte_percent": "RTE (points of %)",
    "rre_deg_per_100m": "RRE (deg/100 m)",
    "ate_rmse_m": "ATE (m)",
}


def verdict_rows(verdicts: Sequence[dict[str, Any]], scale: float = 1.0, unit: str = "") -> tuple[list[str], list[list[str]]]:
    """Head and rows of a verdict table: claim, metric, the paired difference oriented so that
    positive favours the paper (times ``scale``, with ``unit``), the margin, and the verdict."""
    head = ["claim (paper)", "metric", "treatment vs baseline", "difference, positive = as the paper says (95 %)", "margin", "verdict"]
    rows = []
    for v in verdicts:
        s = v.get("scale", scale)
        rows.append([v["statement"] or v["claim"], METRIC_LABELS.get(v["metric"], v["metric"]), f"{v['treatment']} vs {v['baseline']}",
                     Interval.from_dict(v["difference"]).format("+.3g", scale=s, unit=v.get("unit", unit)),
                     f"{v['margin'] * s:.3g}" if v["margin"] else "-", f"**{v['verdict']}**"])
    return head, rows


def verdict_lines(verdicts: Sequence[dict[str, Any]], indent: str = "") -> list[str]:
    """One line per verdict, as ``docvo study`` prints it: ``verdict: CLAIM [METRIC]: VERDICT``."""
    return [f"{indent}verdict: {v['statement'] or v['claim']} [{v['metric']}]: {v['verdict']}" for v in verdicts]
