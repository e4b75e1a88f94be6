"""The ``basin`` report: the study of :func:`docvo.study.report.write_study` over every cell."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.study.report import study_lines, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record


def report(out: Path, s: PresetSettings, cells: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the basin study into ``out`` (:func:`docvo.study.report.write_study`) and return its summary."""
    records = [r for _, c in cells for r in c["records"]]
    extra = {"preset": "basin", "settings": settings_record(s), "energy_minimum": [m for _, c in cells for m in c["energy_minimum"]]}
    return write_study(out, records, s.criterion, extra, title="basin: success over the whole perturbation table")


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every row's pooled success (:func:`docvo.study.report.study_lines`)."""
    return study_lines(doc)
