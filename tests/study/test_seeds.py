"""Seed sets of docvo.study.seeds: the accepted spellings, the refused ones with messages that
quote them, the reserved seeds and the tuning / held-out split."""

import numpy as np
import pytest

from docvo.study.seeds import RESERVED_SEEDS, TUNING_SEEDS, check_split, parse_seeds


@pytest.mark.parametrize(
    "items, expected",
    [
        ("0-15", tuple(range(16))),
        ("0,3,5", (0, 3, 5)),
        ("7", (7,)),
        ("5-5", (5,)),
        (["0-3", "8"], (0, 1, 2, 3, 8)),
        (["8", "0-3"], (8, 0, 1, 2, 3)),  # the order given is kept
        ("5,1, 3", (5, 1, 3)),  # spaces around a token are allowed
        (["12,10", "100-101"], (12, 10, 100, 101)),
        ([3, 1], (3, 1)),
        (np.int64(4), (4,)),
    ],
)
def test_parse_seeds_accepted_forms(items, expected):
    """Single seeds, inclusive ranges, comma lists and lists of those, in the order given."""
    assert parse_seeds(items) == expected


@pytest.mark.parametrize(
    "items, words",
    [
        ("0-3,2", "seed 2 is given twice"),
        (["0-3", "3"], "seed 3 is given twice"),
        ("-3", "non-negative integers, got '-3'"),
        ([-1], "non-negative"),
        ("5-2", "'5-2' is reversed"),
        ("abc", "cannot read seeds from 'abc'; accepted forms"),
        ("1.5", "'1.5'"),
        ("0,,3", "cannot read seeds from ''"),
        ("0-3-5", "'0-3-5'"),
        ("\u0663", "cannot read seeds"),  # a non-ASCII digit is not a seed
        ([], "no seeds given"),
        ("", "cannot read seeds from ''"),
        ([1.0], "cannot read seeds from 1.0"),
        ([True], "cannot read seeds from True"),
        ("0-100000000", "more than"),
    ],
)
def test_parse_seeds_refusals_quote_the_token(items, words):
    """Duplicates, negative seeds, reversed ranges and garbage: a ValueError quoting what was wrong
    (and for garbage the accepted forms)."""
    with pytest.raises(ValueError, match=words):
        parse_seeds(items)


def test_reserved_seeds_are_the_demo_and_network_seeds():
    """Seed 0 is the demo's scene, 1-3 the shipped networks' training data, 4 their validation."""
    assert sorted(RESERVED_SEEDS) == [0, 1, 2, 3, 4]
    assert "demo" in RESERVED_SEEDS[0]
    assert all("training" in RESERVED_SEEDS[s] for s in (1, 2, 3)) and "validation" in RESERVED_SEEDS[4]


def test_default_tuning_seeds_pass_against_the_usual_held_out_ranges():
    """The default tuning seeds are not reserved and stay clear of held-out seeds 0-15 and 0-99."""
    assert TUNING_SEEDS == (100, 101, 102, 103)
    check_split(TUNING_SEEDS, parse_seeds("0-15"))
    check_split(TUNING_SEEDS, parse_seeds("0-99"))
    check_split(parse_seeds("5-8"), parse_seeds("0-4"))  # reserved seeds may be held out


def test_check_split_names_shared_seeds():
    """Tuning and held-out sets that overlap are refused, naming the shared seeds."""
    with pytest.raises(ValueError, match="overlap: 101, 103"):
        check_split(TUNING_SEEDS, [0, 1, 103, 101])


def test_check_split_refuses_empty_tuning():
    """No tuning seeds: nothing to choose a value on."""
    with pytest.raises(ValueError, match="tuning seed set is empty"):
        check_split((), (0, 1))


@pytest.mark.parametrize(
    "seed, words",
    [(0, "seed 0 is the demo's scene"), (2, "seed 2 is training data"), (4, "seed 4 is validation data")],
)
def test_check_split_refuses_reserved_tuning_seeds_saying_why(seed, words):
    """A reserved seed among the tuning seeds is refused with its role."""
    with pytest.raises(ValueError, match=words):
        check_split((100, seed), (10, 11))


def test_check_split_refuses_non_seeds():
    """Negative or non-integer seeds are not seeds."""
    with pytest.raises(ValueError):
        check_split((100, -1), (10,))
    with pytest.raises(ValueError):
        check_split((100,), (1.5,))
