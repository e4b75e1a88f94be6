"""The ``masks`` report: the study of every mask configuration, with the verdicts on "masks help"
and on "dropping d_m beats d_m = 5 m" per scene variant, as one family."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from docvo.study.report import cell_strata, cell_values, study_lines, summarise, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.verdicts import Claim, ClaimTest, claim_tests

#: The claims this preset tests, declared before the confirmatory run, on the success rate per cell,
#: on each scene variant (the masks are for near occluders and traffic, so a pooled verdict would
#: mix scenes where they have work with one where they have none).  2 points is the smallest
#: difference in success that counts.  The d_m claim is the finding the ablation's four-setting
#: sweep picked after the fact (no d_m was best), declared here so that fresh seeds test it.
CLAIMS = (
    Claim(name="masks help", statement="masks help (Table III: (a) -> (f))", metric="success_rate",
          treatment="both", baseline="no mask", better="higher", margin=0.02),
    Claim(name="dropping d_m helps", statement="dropping d_m beats the paper's d_m = 5 m (ablation's d_m sweep)", metric="success_rate",
          treatment="both (no d_m)", baseline="both", better="higher", margin=0.02),
)


def scene_tests(summary: dict[str, Any], claims: Sequence[Claim]) -> list[ClaimTest]:
    """Each claim on each scene's cells (``where`` = the scene), scenes in the cells' order."""
    values, scenes = cell_values(summary), cell_strata(summary)
    tests = []
    for scene in dict.fromkeys(scenes):
        mine = [i for i, sc in enumerate(scenes) if sc == scene]
        tests += claim_tests(claims, {label: [v[i] for i in mine] for label, v in values.items()}, where=scene)
    return tests


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the mask study into ``out``, with the verdicts of :data:`CLAIMS` per scene."""
    records = [r for _, c in done for r in c["records"]]
    extra = {"preset": "masks", "settings": settings_record(s), "scene_params": {sc.key: c["scene_params"] for sc, c in done}}
    tests = scene_tests(summarise(records, s.criterion), CLAIMS)
    return write_study(out, records, s.criterion, extra, tests=tests, title="masks: success over the table, exact explainability")


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every row's success over cells, then the verdicts."""
    return study_lines(doc)
