"""Run settings and the method list: torch-free to import (the CLI reads its defaults from them), and
refusing bad values with the field's name."""

import subprocess
import sys

import pytest

from docvo.vo.default_rows import METHOD_LABELS, METHODS
from docvo.vo.settings import ExperimentSettings, PoseNoise


def test_methods_and_settings_import_without_torch():
    code = "import sys, docvo.vo.default_rows, docvo.vo.settings; assert 'torch' not in sys.modules, 'torch'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_method_has_a_label_and_runs_by_default():
    assert list(METHOD_LABELS) == list(METHODS) == ["none", "doc", "doc+"]
    assert ExperimentSettings().methods == METHODS


@pytest.mark.parametrize("changes, message", [
    ({"methods": ("orb",)}, "unknown method"),
    ({"error_map_frames": -1}, "^error_map_frames must be >= 0"),
    ({"map_stride": 0}, "^map_stride must be >= 1"),
    ({"checkpoint_every": 0}, "^checkpoint_every must be >= 1"),
    ({"segment_lengths": (2.0, 2.0)}, "^segment_lengths must be distinct positive finite numbers"),
])
def test_bad_settings_name_the_field(changes, message):
    with pytest.raises(ValueError, match=message):
        ExperimentSettings(**changes)


@pytest.mark.parametrize("field, value", [("scale_bias", -1.0), ("rotation_deg", float("nan")), ("translation_m", -0.1)])
def test_bad_pose_noise_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"^{field} must be"):
        PoseNoise(**{field: value})
