"""Seed sets of docvo.study.seeds: the accepted spellings, the refused ones with messages that
quote them, the reserved seeds, the tuning / held-out split, the confirmatory range and the seed
each cell draws from."""

import hashlib

import numpy as np
import pytest

from docvo.study.seeds import CONFIRMATORY_FIRST, RESERVED_SEEDS, TUNING_SEEDS, check_split, is_confirmatory, parse_seeds, stream_seed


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


@pytest.mark.parametrize("seed", [CONFIRMATORY_FIRST, CONFIRMATORY_FIRST + 15, 5000])
def test_check_split_refuses_confirmatory_tuning_seeds(seed):
    """Property: nothing tunes on the confirmatory range; the refusal names the seed and the range."""
    with pytest.raises(ValueError, match=rf"confirmatory range \({CONFIRMATORY_FIRST} and up\).*{seed}"):
        check_split((100, seed), (CONFIRMATORY_FIRST + 100,))


def test_is_confirmatory_needs_every_seed_in_the_range():
    """Property: a verdict is confirmatory only when every judged cell's seed is 1000 or more."""
    assert is_confirmatory(range(CONFIRMATORY_FIRST, CONFIRMATORY_FIRST + 16))
    assert not is_confirmatory((CONFIRMATORY_FIRST, 999))
    assert not is_confirmatory(())
    assert all(s < CONFIRMATORY_FIRST for s in TUNING_SEEDS) and all(s < CONFIRMATORY_FIRST for s in RESERVED_SEEDS)


@pytest.mark.parametrize("scene", ["street", "room", "plane", "boxes"])
def test_stream_seed_of_a_plain_scene_is_its_seed(scene):
    """Property: a plain scene's cell renders with its own seed (``docvo render --seed N`` reproduces it)."""
    assert stream_seed(scene, 1007) == 1007


def test_stream_seeds_of_variants_are_distinct_per_variant_and_seed():
    """Property: each variant's cells draw from their own seeds, distinct from every other variant's
    and from the plain street's over a confirmatory range, and stable (a pinned value)."""
    from sim.variants import list_variants

    seeds = range(CONFIRMATORY_FIRST, CONFIRMATORY_FIRST + 64)
    drawn = [stream_seed(v, s) for v in list_variants() for s in seeds]
    assert len(set(drawn) | set(seeds)) == len(drawn) + len(seeds)
    assert all(0 <= d < 2**31 for d in drawn)
    assert stream_seed("street-occluders", 1000) == int.from_bytes(hashlib.sha256(b"street-occluders/1000").digest()[:4], "little") & 0x7FFFFFFF


def test_study_scene_renders_and_draws_from_its_stream_seed():
    """Property: a cell's scene carries its stream seed, so presets seed renders and noise by it."""
    from docvo.study.settings import StudyScene

    assert StudyScene(scene="street-traffic", seed=1001).stream_seed == stream_seed("street-traffic", 1001)
    assert StudyScene(scene="street", seed=1001).stream_seed == 1001
