"""Contracts of docvo.viz.style, the one look of every figure: a label's family (and so its colour)
is read off the label, item tags skipped; within a figure the later variants of a family are
shades of its colour, line styles and markers follow the position and widths fall from first to
last; rows that never overlap keep their family's own colour. (A method's colour across the
figure kinds: tests/viz/test_figure_readability.py.)"""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from docvo.viz.style import FAMILY_COLOURS, LINE_STYLES, OTHER_COLOURS, family, family_colour, row_colours, series_styles


@pytest.mark.parametrize("label, fam", [
    ("ground truth", "ground truth"), ("initial poses (none)", "start"), ("Pose-CNN alone", "start"),
    ("DOC+, exact depth", "doc+"), ("DOC, Depth-CNN depth", "doc"), ("Adam (paper)", "doc"), ("(e) DOC w/ SSIM", "doc"),
    ("GN, 3 levels", "gauss-newton"), ("LM", "levenberg-marquardt"), ("LBFGS (kornia warp)", None),
])
def test_the_family_is_read_off_the_label(label, fam):
    """Case and a leading item tag do not matter; DOC+ is not DOC; unknown methods have no family."""
    assert family(label) == fam and family(label.upper()) == fam


def test_the_first_variant_has_the_family_colour_and_later_ones_other_shades():
    """Variant 0 is the family's colour; the next variants are distinct shades of it."""
    assert family_colour("doc") == FAMILY_COLOURS["doc"]
    shades = [family_colour("doc", k) for k in range(5)]
    assert len(set(shades)) == 5


@given(n=st.integers(1, 12))
def test_series_styles_follow_the_position_and_widths_fall(n):
    """For ``n`` plug-in series: the other colours in order, the line styles by position, widths
    non-increasing from first to last (a series drawn over an earlier one leaves its edges visible)."""
    labels = [f"method {j}" for j in range(n)]
    styles = series_styles(labels)
    assert list(styles) == labels
    assert [s["color"] for s in styles.values()] == [OTHER_COLOURS[j % len(OTHER_COLOURS)] for j in range(n)]
    assert [s["ls"] for s in styles.values()] == [LINE_STYLES[j % len(LINE_STYLES)] for j in range(n)]
    widths = [s["lw"] for s in styles.values()]
    assert widths == sorted(widths, reverse=True) and widths[-1] == 1.0


def test_row_colours_are_unshaded_and_take_the_given_family():
    """Rows of a forest plot: every DOC row the same DOC colour; a row named by the caller's family
    map gets that family's colour; repeated labels count once."""
    rows = row_colours(["(a) DOC w/o mask", "(b) DOC w/ SSIM", "(f) d_m = 2 m", "(a) DOC w/o mask"], {"(f) d_m = 2 m": "doc"})
    assert list(rows) == ["(a) DOC w/o mask", "(b) DOC w/ SSIM", "(f) d_m = 2 m"]
    assert set(rows.values()) == {FAMILY_COLOURS["doc"]}
