"""docvo.study.mask_scoring: counts, rates and pooling of mask estimates against exact masks."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from docvo.study.mask_scoring import counts, d_max_tag, pool, rates

masks = arrays(bool, (6, 9))


def test_counts_and_rates_of_a_known_pair():
    """3 flagged, 4 true, 2 of them both: precision 2/3, recall 1/2."""
    flagged = np.zeros((2, 4), bool)
    truth = np.zeros((2, 4), bool)
    flagged[0, :3] = True
    truth[0, 1:3] = truth[1, :2] = True
    c = counts(flagged, truth)
    assert c == {"tp": 2, "flagged": 3, "truth": 4}
    assert rates(c) == {"precision": pytest.approx(2 / 3), "recall": 0.5}


def test_a_mask_that_flags_nothing_has_no_precision():
    r = rates({"tp": 0, "flagged": 0, "truth": 5})
    assert np.isnan(r["precision"]) and r["recall"] == 0.0
    assert np.isnan(rates({"tp": 0, "flagged": 3, "truth": 0})["recall"])


def test_shapes_must_match():
    with pytest.raises(ValueError, match="shapes differ"):
        counts(np.zeros((2, 3), bool), np.zeros((3, 2), bool))


@given(st.lists(st.tuples(masks, masks), min_size=1, max_size=4))
def test_pooling_equals_counting_the_stacked_masks(pairs):
    """Pooling pairs' counts is counting all their pixels at once, and the rates lie in [0, 1]."""
    pooled = pool([{"m": counts(f, t)} for f, t in pairs])["m"]
    assert pooled == counts(np.stack([f for f, _ in pairs]), np.stack([t for _, t in pairs]))
    for v in rates(pooled).values():
        assert np.isnan(v) or 0.0 <= v <= 1.0


def test_d_max_tags():
    assert d_max_tag(5.0) == "dm5" and d_max_tag(2.5) == "dm2.5" and d_max_tag(float("inf")) == "no_dm"
