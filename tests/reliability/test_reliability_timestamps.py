"""Timestamps must increase everywhere docvo reads them (issue 37, class 4).

A reversed, repeated or non-finite stamp in a dataset's time file (KITTI ``times.txt``, EuRoC
``cam0/data.csv`` and its ground truth, TUM ``rgb.txt``) was accepted, and the TUM files written
from it then had stamps that ``docvo eval`` refuses.  The property checked for every row, through the
command line in-process: ``docvo run DATA`` exits 1 with one ``docvo run: error:`` line that names
the file, the 1-based line and the offending values, prints no traceback, and leaves no output
folder behind.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from docvo.cli import main
from docvo.data.trajectory_files import write_tum
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.dataset_layouts import write_euroc, write_kitti_odometry, write_tum_rgbd

N, SIZE = 4, (24, 16)
RUN = ["--method", "none", "--working-size", "24x16", "--lengths", "0.1", "--error-map-frames", "0", "--no-progress"]


# A builder writes a sequence with one bad time file under a folder; it returns the sequence, that
# file and the `docvo run` arguments the sequence needs beyond RUN (a depth source).
Builder = Callable[[Path], tuple[Path, Path, list[str]]]


def _kitti(times: str) -> Builder:
    """A 4-frame rendered KITTI-layout sequence whose ``times.txt`` is ``times``."""
    def build(root: Path) -> tuple[Path, Path, list[str]]:
        seq = write_kitti_odometry(corridor_sequence(N, SIZE, seed=0), root / "seq")
        (seq / "times.txt").write_text(times)
        return seq, seq / "times.txt", []
    return build


def _euroc(member: str) -> Builder:
    """A EuRoC sequence (ground truth at every frame, depth from a directory: EuRoC has none) whose
    csv ``member`` (under ``mav0/``) has its data lines in reverse order."""
    def build(root: Path) -> tuple[Path, Path, list[str]]:
        corridor = corridor_sequence(N, SIZE, seed=0)
        write_euroc(corridor, root / "seq", first_with_groundtruth=0)
        (root / "depth").mkdir()
        for i in range(N):
            np.save(root / "depth" / f"{i:06d}.npy", corridor.depth(i))
        csv = root / "seq" / "mav0" / member
        header, *rows = csv.read_text().splitlines()
        csv.write_text("\n".join([header, *rows[::-1]]) + "\n")
        return root / "seq", csv, ["--depth", f"dir:{root / 'depth'}"]
    return build


def _tum_rgb_swapped(root: Path) -> tuple[Path, Path, list[str]]:
    """A TUM RGB-D sequence whose ``rgb.txt`` lists frames 1 and 2 the other way round."""
    write_tum_rgbd(corridor_sequence(N, SIZE, seed=0), root / "seq")
    rgb = root / "seq" / "rgb.txt"
    lines = rgb.read_text().splitlines()  # two comment lines, then frames 0..3 on lines 3..6
    lines[3], lines[4] = lines[4], lines[3]
    rgb.write_text("\n".join(lines) + "\n")
    return root / "seq", rgb, []


def _first_stamp(path: Path, line: int) -> str:
    """The stamp (first field, comma- or space-separated) on 1-based ``line`` of ``path``, as docvo
    prints it: an integer (EuRoC's nanoseconds) as written, a decimal as Python's float repr."""
    field = path.read_text().splitlines()[line - 1].replace(",", " ").split()[0]
    return field if field.isdigit() else repr(float(field))


# (id, builder, 1-based line of the error, line of the stamp it is compared with (None: a non-finite stamp), fragment)
ROWS = [
    ("kitti times reversed", _kitti("0.3\n0.2\n0.1\n0.0\n"), 2, 1, "comes before"),
    ("kitti times all zero", _kitti("0\n0\n0\n0\n"), 2, 1, "repeats"),
    ("kitti one repeated time", _kitti("0.0\n0.1\n0.1\n0.2\n"), 3, 2, "repeats"),
    ("kitti time nan", _kitti("0.0\nnan\n0.2\n0.3\n"), 2, None, "not finite"),
    ("kitti time inf", _kitti("0.0\n0.1\n0.2\ninf\n"), 4, None, "not finite"),
    ("euroc camera csv reversed", _euroc("cam0/data.csv"), 3, 2, "comes before"),
    ("euroc ground truth reversed", _euroc("state_groundtruth_estimate0/data.csv"), 3, 2, "comes before"),
    ("tum rgb.txt out of order", _tum_rgb_swapped, 5, 4, "comes before"),
]


@pytest.mark.parametrize("case_id,build,line,earlier,fragment", ROWS, ids=[r[0] for r in ROWS])
def test_run_refuses_stamps_that_do_not_increase(case_id, build, line, earlier, fragment, tmp_path, capsys) -> None:
    """Exit 1, one error line naming the file, the line and both stamps, no traceback, no output folder."""
    data, bad_file, needs = build(tmp_path)
    out = tmp_path / "out"
    code = main(["run", str(data), *RUN, *needs, "--out", str(out)])
    captured = capsys.readouterr()
    lines = [entry for entry in captured.err.splitlines() if entry.strip()]
    assert code == 1, captured.err
    assert len(lines) == 1 and lines[0].startswith("docvo run: error: ") and "Traceback" not in captured.err, captured.err
    assert f"{bad_file}:{line}: " in lines[0] and fragment in lines[0], lines[0]
    if earlier is not None:  # both values, as the file holds them, and the fix
        assert _first_stamp(bad_file, line) in lines[0] and _first_stamp(bad_file, earlier) in lines[0], lines[0]
        assert f"line {earlier}'s" in lines[0] and "timestamps must increase" in lines[0], lines[0]
    assert not out.exists(), sorted(p.name for p in out.iterdir())


def test_eval_refuses_a_trajectory_going_back_in_time(tmp_path, capsys) -> None:
    """`docvo eval` on a TUM file whose stamps go back names the file and the line (as `run` does for data)."""
    poses = np.tile(np.eye(4), (3, 1, 1))
    poses[:, 2, 3] = [0.0, 1.0, 2.0]
    write_tum(tmp_path / "gt.tum.txt", [0.0, 0.1, 0.2], poses)
    (tmp_path / "est.tum.txt").write_text("".join(reversed((tmp_path / "gt.tum.txt").read_text().splitlines(True))))
    assert main(["eval", str(tmp_path / "gt.tum.txt"), str(tmp_path / "est.tum.txt")]) == 1
    err = [entry for entry in capsys.readouterr().err.splitlines() if entry.strip()]
    assert len(err) == 1 and err[0].startswith("docvo eval: error: ") and f"{tmp_path / 'est.tum.txt'}:2: " in err[0], err


def test_row_ids_are_unique() -> None:
    assert len({r[0] for r in ROWS}) == len(ROWS)
