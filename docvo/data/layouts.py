"""Recognising a sequence directory's layout and opening it: the one entry point for real and rendered data.

    seq = open_sequence("rgbd_dataset_freiburg1_xyz")     # any supported layout -> a Sequence

Layouts, tried in this order (the first whose marker file exists wins):

    tum-rgbd   rgb.txt                   :class:`docvo.data.tum_rgbd.TumRgbdSequence`
    euroc      mav0/cam0/data.csv        :class:`docvo.data.euroc.EurocSequence` (the sequence or its mav0/)
    kitti      image_2/ or meta.json     :class:`docvo.data.kitti.KittiSequence` (rendered by sim, or KITTI odometry)

A directory that matches none raises :class:`~docvo.errors.DataFormatError` naming it and every marker
looked for; a malformed file of a recognised layout raises the reader's error naming that file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from docvo.data.euroc import EurocSequence, is_euroc
from docvo.data.kitti import KittiSequence, is_kitti
from docvo.data.sequence import Sequence
from docvo.data.tum_rgbd import TumRgbdSequence, is_tum_rgbd
from docvo.errors import DataFormatError

#: layout name -> (recogniser, what it looks for, reader), in the order they are tried.
LAYOUTS: dict[str, tuple[Callable[[Path], bool], str, Callable[[Path], Sequence]]] = {
    "tum-rgbd": (is_tum_rgbd, "rgb.txt (TUM RGB-D)", TumRgbdSequence),
    "euroc": (is_euroc, "mav0/cam0/data.csv (EuRoC MAV)", EurocSequence),
    "kitti": (is_kitti, "image_2/ or meta.json (KITTI odometry, or rendered by sim)", KittiSequence),
}


def detect_layout(path: str | Path) -> str:
    """The name of ``path``'s layout (a key of :data:`LAYOUTS`: ``"tum-rgbd"``, ``"euroc"`` or ``"kitti"``).

    Raises:
        DataFormatError: ``path`` is not a directory, or matches no layout (the message lists what
            was looked for).
    """
    directory = Path(path)
    if not directory.is_dir():
        raise DataFormatError(f"{directory}: no such sequence directory")
    for name, (recognises, _, _) in LAYOUTS.items():
        if recognises(directory):
            return name
    looked_for = "; ".join(marker for _, marker, _ in LAYOUTS.values())
    raise DataFormatError(f"{directory}: not a sequence directory of a supported layout (looked for {looked_for})")


def open_sequence(path: str | Path) -> Sequence:
    """Open the sequence in directory ``path`` (lazily) with the reader of its layout (:func:`detect_layout`)."""
    return LAYOUTS[detect_layout(path)][2](Path(path))
