"""The campaign plan of docvo.study.plan: it finds every verdict record in a report document,
prints the cells each claim needs, and warns when it is sized from confirmatory cells."""

import numpy as np

from docvo.study.plan import plan_lines, plan_rows, verdict_records
from docvo.study.verdicts import Claim, ClaimTest, cells_needed, judge_family

CLAIM = Claim("a beats b", "a beats b", "rte_percent", "a", "b", "lower", margin=0.05)


def _records(confirmatory: bool, sd: float = 0.1, n: int = 8) -> list[dict]:
    rng = np.random.default_rng(3)
    b = rng.normal(1.0, 0.2, n)
    return judge_family([ClaimTest(CLAIM, b - 0.02 + rng.normal(0, sd, n), b, where="street")], confirmatory=confirmatory)


def test_records_are_found_anywhere_in_a_document():
    """Property: verdict records nested in dicts and lists are all found, in document order, and
    nothing else is taken for one."""
    r1, r2 = _records(False), _records(False, sd=0.3)
    doc = {"per_scene": {"street": {"verdicts": r1, "rows": {"x": {"claim": "not a record"}}}}, "equal_time": [{"verdicts": r2}]}
    assert list(verdict_records(doc)) == r1 + r2


def test_plan_row_gives_the_cells_needed_from_the_pilot_spread():
    """Property: the plan's cell count is cells_needed of the records' own sd and margin at the
    family's Bonferroni level, and the row names the claim, scene, cells now and the pilot verdict."""
    rec = _records(False)
    head, rows = plan_rows({"verdicts": rec})
    assert rows == [["a beats b", "street", "RTE (points of %) (primary)", "8", f"{rec[0]['sd']:.3g}", "0.05",
                     str(cells_needed(rec[0]["sd"], 0.05, 0.05)), rec[0]["verdict"]]]
    assert len(head) == len(rows[0])


def test_plan_warns_when_sized_from_confirmatory_cells():
    """Property: a plan computed from confirmatory cells says that this is optional stopping."""
    assert "optional stopping" in plan_lines({"verdicts": _records(True)})[-1]
    assert not any("optional stopping" in line for line in plan_lines({"verdicts": _records(False)}))


def test_plan_without_verdicts_says_so():
    """Property: a report without claims gives a one-line answer, not an empty table."""
    assert plan_lines({"configurations": {}}) == ["no verdicts in this study's report: nothing to plan"]
