"""The shared command-line options (docvo.cli.options): value types that refuse what the library
would refuse (naming the expected form), ``KEY=VALUE`` parsed as JSON when it is JSON, channel lists
from the known channels, and the correction options mapping onto DOCConfig with its defaults."""

import argparse
import dataclasses

import pytest

from docvo.cli.options import (CHANNELS, add_correction_options, channel_list, correction_config, defaults, image_size, key_value,
                               non_negative_int, non_negative_number, positive_int, positive_number, set_threads)
from docvo.correction.config import DOCConfig


def test_number_types_accept_their_range_and_refuse_the_rest():
    """Positive numbers refuse 0, negatives, NaN and inf; non-negative ones accept 0; integers refuse
    fractions; every refusal says what was expected and what was given."""
    assert positive_number("0.5") == 0.5 and non_negative_number("0") == 0.0
    assert positive_int("3") == 3 and non_negative_int("0") == 0
    for parse, text in ((positive_number, "0"), (positive_number, "nan"), (positive_number, "inf"), (non_negative_number, "-1"),
                        (positive_int, "0"), (positive_int, "1.5"), (non_negative_int, "-1")):
        with pytest.raises(argparse.ArgumentTypeError, match=f"expected .*, got '{text}'"):
            parse(text)


def test_image_size_is_width_by_height():
    """``WIDTHxHEIGHT`` -> ``(W, H)``; anything else is an argument error."""
    assert image_size("64x24") == (64, 24)
    with pytest.raises(argparse.ArgumentTypeError):
        image_size("64")


def test_key_value_parses_json_values_and_keeps_other_text():
    """Numbers, booleans and lists are JSON; other text stays a string; a missing key or ``=`` is refused."""
    assert key_value("n=4") == ("n", 4) and key_value("on=true") == ("on", True) and key_value("xs=[1, 2]") == ("xs", [1, 2])
    assert key_value("name=street") == ("name", "street") and key_value("e=") == ("e", "")
    for text in ("n", "=4"):
        with pytest.raises(argparse.ArgumentTypeError, match="expected KEY=VALUE"):
            key_value(text)


def test_channel_list_takes_known_channels_only():
    """A comma-separated list of known channels, blanks ignored; an unknown or empty list names the choices."""
    assert channel_list("rgb, depth,") == ("rgb", "depth")
    for text in ("rgb,colour", ","):
        with pytest.raises(argparse.ArgumentTypeError, match=f"choose from {', '.join(CHANNELS)}"):
            channel_list(text)


def test_correction_options_default_to_docconfig():
    """With no options given, :func:`correction_config` is ``DOCConfig()``; a flag changes its field only."""
    p = argparse.ArgumentParser()
    add_correction_options(p)
    assert correction_config(p.parse_args([])) == DOCConfig()
    assert correction_config(p.parse_args(["--no-occlusion-mask", "--iterations", "3"])) == DOCConfig(occlusion_mask=False, iterations=3)


def test_defaults_are_the_fields_with_a_default_value():
    """A dataclass's plain defaults by field name; a required field or a default factory is left out."""

    @dataclasses.dataclass
    class Example:
        required: int
        size: int = 3
        names: list = dataclasses.field(default_factory=list)

    assert defaults(Example) == {"size": 3}


def test_threads_below_one_are_refused():
    """``--threads 0`` is refused before any thread setting is touched."""
    with pytest.raises(ValueError, match="--threads must be >= 1, got 0"):
        set_threads(0)
