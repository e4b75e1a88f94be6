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


def _p(v: float) -> str:
    return f"{v:.2g}" if v >= 1e-4 else "< 1e-4"


def verdict_rows(verdicts: Sequence[dict[str, Any]], scale: float = 1.0, unit: str = "") -> tuple[list[str], list[list[str]]]:
    """Head and rows of a verdict table (records of :func:`docvo.study.verdicts.judge_family`):
    claim, where it was tested, metric and role, the paired difference oriented so that positive
    favours the paper (times ``scale``, with ``unit``) with its 95 % interval, the margin, the
    adjusted p-value and the verdict (exploratory verdicts are marked so)."""
    head = ["claim (paper)", "where", "metric (role)", "treatment vs baseline", "difference, positive = as the paper says (95 %)",
            "margin", "p (adjusted)", "verdict"]
    rows = []
    for v in verdicts:
        s = v.get("scale", scale)
        label = f"**{v['verdict']}**" if v["confirmatory"] else f"{v['verdict']} (exploratory)"
        rows.append([v["statement"] or v["claim"], v["where"] or "-", f"{METRIC_LABELS.get(v['metric'], v['metric'])} ({v['role']})",
                     f"{v['treatment']} vs {v['baseline']}",
                     Interval.from_dict(v["difference"]).format("+.3g", scale=s, unit=v.get("unit", unit)),
                     f"{v['margin'] * s:.3g}", f"{_p(v['p_adjusted'])} ({v['adjustment']}, {v['family_size']})", label])
    return head, rows


def verdict_lines(verdicts: Sequence[dict[str, Any]], indent: str = "") -> list[str]:
    """One line per verdict, as ``docvo study`` prints it:
    ``verdict: CLAIM [METRIC, ROLE, WHERE]: VERDICT (p adj P)``, exploratory ones marked."""
    lines = []
    for v in verdicts:
        where = f", {v['where']}" if v["where"] else ""
        mark = "" if v["confirmatory"] else " (exploratory: seeds below the confirmatory range)"
        lines.append(f"{indent}verdict: {v['statement'] or v['claim']} [{v['metric']}, {v['role']}{where}]: {v['verdict']} "
                     f"(p adj {_p(v['p_adjusted'])}){mark}")
    return lines
