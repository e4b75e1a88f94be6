"""The ``basin`` report: the study of :func:`docvo.study.report.write_study` over every cell, with
the verdicts on the README's three basin findings (:data:`CLAIMS`, one family)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.study.presets.basin.cell import configurations
from docvo.study.report import study_lines, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.verdicts import Claim

DOC, LR_T, LONGER, DOC_PLUS = configurations()

#: The findings the README states of this table, declared before the confirmatory run, on the
#: success rate per cell, judged as one family (scenes are strata of the pooled interval).  2
#: points is the smallest difference in success that counts (the optimizers' and sweeps' margin);
#: 5 points is how much worse "as good" may be.  "A separate rate does not help" is the
#: superiority claim the single-seed study had read as a win: its two-sided test reads "no effect"
#: when the 90 % interval lies inside +-2 points.
CLAIMS = (
    Claim(name="60 iterations widen the basin", statement="60 iterations widen the basin",
          metric="success_rate", treatment=LONGER, baseline=DOC, better="higher", margin=0.02),
    Claim(name="a separate translation rate helps", statement="a separate translation rate lr_t = 4 lr helps (README: no clear effect)",
          metric="success_rate", treatment=LR_T, baseline=DOC, better="higher", margin=0.02),
    Claim(name="DOC+ as good as DOC", statement="DOC+ is as good as DOC on this table (its previous pose starts at the truth)",
          metric="success_rate", treatment=DOC_PLUS, baseline=DOC, better="higher", kind="non-inferiority", margin=0.05),
)


def report(out: Path, s: PresetSettings, cells: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the basin study into ``out`` (:func:`docvo.study.report.write_study`) with the verdicts
    on :data:`CLAIMS` and return its summary."""
    records = [r for _, c in cells for r in c["records"]]
    extra = {"preset": "basin", "settings": settings_record(s), "energy_minimum": [m for _, c in cells for m in c["energy_minimum"]]}
    return write_study(out, records, s.criterion, extra, CLAIMS, title="basin: success over the whole perturbation table")


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every row's success over cells, then the verdicts
    (:func:`docvo.study.report.study_lines`)."""
    return study_lines(doc)
