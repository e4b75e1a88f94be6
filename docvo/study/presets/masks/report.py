"""The ``masks`` report: the study of every mask configuration, with the verdict on "masks help"."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.study.report import study_lines, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.verdicts import Claim

#: The paper's claim this preset tests, on the success rate per cell (margin: 2 points).
CLAIMS = (
    Claim(name="masks help", statement="masks help (Table III: (a) -> (f))", metric="success_rate",
          treatment="both", baseline="no mask", better="higher", margin=0.02),
)


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the mask study into ``out``, with the verdict on "masks help"."""
    records = [r for _, c in done for r in c["records"]]
    extra = {"preset": "masks", "settings": settings_record(s), "scene_params": {sc.key: c["scene_params"] for sc, c in done}}
    return write_study(out, records, s.criterion, extra, CLAIMS, title="masks: success over the table, exact explainability")


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every row's pooled success, then the verdict."""
    return study_lines(doc)
