"""Atomic writes: never a half-written file, and the permissions a plain open() would give."""

import os
import stat

import pytest

from docvo.data.atomic import STALE_TEMPORARY_S, atomic_file, prepare_output_dir, write_bytes_atomic


def test_permissions_follow_the_umask(tmp_path):
    """Files get 0o666 less the umask (mkstemp alone would leave 0o600)."""
    mask = os.umask(0o022)
    try:
        write_bytes_atomic(tmp_path / "a.bin", b"x")
    finally:
        os.umask(mask)
    assert stat.S_IMODE((tmp_path / "a.bin").stat().st_mode) == 0o644


def test_failed_write_keeps_previous_content_and_leaves_no_temporary(tmp_path):
    """An exception inside the write leaves the old file untouched and no temporary file behind."""
    path = tmp_path / "t.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_file(path, "w") as f:
            f.write("new, half")
            raise RuntimeError("interrupted")
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["t.txt"]


def test_prepare_output_dir_sweeps_only_stale_temporaries(tmp_path):
    """A killed writer's old ``.NAME.XXXX.tmp`` goes; a fresh one (a writer at work), other hidden files
    and the outputs stay; missing parents are made."""
    out = prepare_output_dir(tmp_path / "a" / "b")
    stale, fresh = out / ".metrics.json.k2j4d9xq.tmp", out / ".poses.txt.a81kdl2m.tmp"
    other, kept = out / ".gitignore", out / "metrics.json"
    for f in (stale, fresh, other, kept):
        f.write_text("x")
    old = stale.stat().st_mtime - STALE_TEMPORARY_S - 5
    os.utime(stale, (old, old))
    os.utime(other, (old, old))
    assert prepare_output_dir(out) == out
    assert sorted(p.name for p in out.iterdir()) == sorted([fresh.name, other.name, kept.name])



def test_prepare_output_dir_sweeps_only_the_atomic_writers_stale_temporaries(tmp_path):
    """Property (issue 37, data loss): a stale ``.NAME.XXXXXXXX.tmp`` of the atomic writer is swept,
    a user's hidden ``.notes.tmp`` or ``.draft.v2.tmp`` of the same age is kept, byte for byte."""
    import os
    import time

    from docvo.data.atomic import STALE_TEMPORARY_S, prepare_output_dir

    ours = tmp_path / ".summary.json.k3j_9x2a.tmp"
    theirs = [tmp_path / ".notes.tmp", tmp_path / ".draft.v2.tmp", tmp_path / ".a.b.ABCDEFGH.tmp"]
    old = time.time() - 10 * STALE_TEMPORARY_S
    for f in (ours, *theirs):
        f.write_bytes(b"keep me")
        os.utime(f, (old, old))
    prepare_output_dir(tmp_path)
    assert not ours.exists()
    assert all(f.read_bytes() == b"keep me" for f in theirs)
