"""The ``sweeps`` report: the study of every sweep row, with verdicts on truncation and SSIM."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from docvo.study.presets.sweeps.cell import SWEEP_ROWS
from docvo.study.report import study_lines, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.verdicts import Claim

#: The paper's claims this preset tests, declared before the confirmatory run, on the success rate
#: per cell, judged as one family.  2 points is the smallest gain in success that counts (a smaller
#: real one reads "holds, below margin"); "about as good" is non-inferiority: SSIM may be at most 5
#: points worse (better reads "holds, better", never "reversed").
CLAIMS = (
    Claim(name="truncation helps", statement="truncation helps (Table III: (d) -> (f))", metric="success_rate",
          treatment="truncated L1 (default)", baseline="loss: L1", better="higher", margin=0.02),
    Claim(name="SSIM about as good", statement="SSIM is about as good as truncated L1 (Table III: (e) vs (f))", metric="success_rate",
          treatment="loss: SSIM + L1", baseline="truncated L1 (default)", better="higher", kind="non-inferiority", margin=0.05),
)


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the sweep study into ``out``, with verdicts on truncation and SSIM."""
    records = [r for _, c in done for r in c["records"]]
    rows = {label: {"scene": replace(s.scene, **ch).scene, **ch, "depth_noise": n, "config": cc} for label, (ch, n, cc) in SWEEP_ROWS.items()}
    return write_study(out, records, s.criterion, {"preset": "sweeps", "settings": settings_record(s), "sweep_rows": rows}, CLAIMS,
                       title="sweeps: success over one shared table")


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every row's success over cells, then the verdicts."""
    return study_lines(doc)
