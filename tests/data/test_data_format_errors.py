"""One exception base: every bad-file / bad-layout error of the data and metrics layers is a
docvo.errors.DataFormatError (and so a ValueError), whichever reader raised it."""

from __future__ import annotations

import pytest

from docvo.data.images import ImageFileError, read_rgb
from docvo.data.trajectory_files import TrajectoryFileError, read_tum
from docvo.errors import DataFormatError
from docvo.metrics.association import AssociationError, associate_timestamps


@pytest.mark.parametrize("cls", [TrajectoryFileError, ImageFileError, AssociationError])
def test_named_errors_subclass_the_one_base(cls):
    assert issubclass(cls, DataFormatError) and issubclass(DataFormatError, ValueError)


def test_each_raises_as_the_base(tmp_path):
    with pytest.raises(DataFormatError, match="missing image"):
        read_rgb(tmp_path / "none.png")
    (tmp_path / "t.txt").write_text("0 1 2\n")
    with pytest.raises(DataFormatError, match="t.txt:1"):
        read_tum(tmp_path / "t.txt")
    with pytest.raises(DataFormatError, match="no timestamps within"):
        associate_timestamps([0.0, 1.0], [10.0, 11.0])
