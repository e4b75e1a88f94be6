"""How many cells a confirmatory campaign needs, planned from a pilot campaign's verdict records.

Every verdict record of :func:`docvo.study.verdicts.judge_family` carries the standard deviation
of its per-cell differences and ``cells_needed``: the cells for which the two-sided t test at the
family's Bonferroni level (``0.05 / family size`` for a primary test, Holm being at least as
powerful) detects a true difference of one margin with 80 % probability.  A pilot runs on seeds
below the confirmatory range (say 0-7); its plan sizes the confirmatory run on seeds 1000 and up.
Planning a confirmatory run from its own cells would be optional stopping: the plan says so when
its records are confirmatory.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from docvo.study.tables import METRIC_LABELS, markdown_table

_RECORD_KEYS = frozenset({"claim", "metric", "margin", "cells_needed", "verdict", "difference"})


def verdict_records(doc: Any) -> Iterator[dict[str, Any]]:
    """Every verdict record inside a report document (nested dicts and lists), in document order."""
    if isinstance(doc, dict):
        if _RECORD_KEYS <= doc.keys():
            yield doc
            return
        for v in doc.values():
            yield from verdict_records(v)
    elif isinstance(doc, list):
        for v in doc:
            yield from verdict_records(v)


def plan_rows(doc: Any) -> tuple[list[str], list[list[str]]]:
    """Head and rows of the plan table: claim, where, metric (role), cells judged, sd of the
    per-cell differences, margin, cells needed for 80 % power, the pilot's verdict."""
    head = ["claim", "where", "metric (role)", "cells now", "sd of differences", "margin", "cells for 80 % power", "pilot verdict"]
    rows = []
    for v in verdict_records(doc):
        sd = "-" if v.get("sd") is None else f"{v['sd']:.3g}"
        need = "-" if v.get("cells_needed") is None else str(v["cells_needed"])
        rows.append([v["statement"] or v["claim"], v.get("where") or "-", f"{METRIC_LABELS.get(v['metric'], v['metric'])} ({v.get('role', '-')})",
                     str(v["difference"]["n"]), sd, f"{v['margin']:.3g}", need, v["verdict"]])
    return head, rows


def plan_lines(doc: Any) -> list[str]:
    """What ``docvo study --plan`` prints: the plan table, and a warning when the records were judged
    on confirmatory seeds (a plan should come from a pilot)."""
    head, rows = plan_rows(doc)
    if not rows:
        return ["no verdicts in this study's report: nothing to plan"]
    lines = markdown_table(head, rows).rstrip("\n").split("\n")
    if any(v.get("confirmatory") for v in verdict_records(doc)):
        lines.append("warning: these cells are confirmatory (seeds 1000 and up); sizing a run from its own results is "
                     "optional stopping: plan from a pilot on seeds below 1000")
    return lines
