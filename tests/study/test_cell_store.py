"""The cell store: one atomic pickle a key, loaded only under the same key and digest; read with
its digest and provenance (None for cells stored before provenance was recorded)."""

import os
import pickle

import numpy as np
import pytest

from docvo.study.cell_store import MISSING, CellStore, StoredCell, validate_key


def test_saved_cell_loads_back_only_with_its_digest(tmp_path):
    """A saved result comes back equal under its digest; another digest or an unsaved key gives MISSING."""
    store = CellStore(tmp_path / "cells")
    result = {"rte": np.array([0.5, 0.25]), "seed": 3}
    store.save("street-seed3", "abc", result)
    loaded = store.load("street-seed3", "abc")
    assert loaded["seed"] == 3 and np.array_equal(loaded["rte"], result["rte"])
    assert store.load("street-seed3", "other") is MISSING
    assert store.load("room-seed3", "abc") is MISSING
    assert store.keys() == ["street-seed3"]


def test_damaged_or_foreign_files_load_as_missing(tmp_path):
    """A truncated pickle, garbage, a pickle of something else or one stored under another key is MISSING."""
    store = CellStore(tmp_path)
    store.save("a", "d", list(range(100)))
    store.file("a").write_bytes(store.file("a").read_bytes()[:20])
    assert store.load("a", "d") is MISSING
    store.file("b").write_bytes(b"not a pickle at all")
    assert store.load("b", "d") is MISSING
    store.file("c").write_bytes(pickle.dumps([1, 2, 3]))
    assert store.load("c", "d") is MISSING
    store.save("e", "d", 1)
    os.replace(store.file("e"), store.file("f"))
    assert store.load("f", "d") is MISSING


def test_save_replaces_the_cell_and_leaves_no_temporary(tmp_path):
    """A second save of a key replaces the first; only the ``KEY.pkl`` files remain in the directory."""
    store = CellStore(tmp_path)
    store.save("k", "d1", "first")
    store.save("k", "d2", "second")
    assert store.load("k", "d2") == "second" and store.load("k", "d1") is MISSING
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.pkl"]


def test_keys_ignore_temporaries_and_other_files(tmp_path):
    """``keys`` lists stored cells, sorted, not a writer's hidden temporaries or unrelated files."""
    store = CellStore(tmp_path)
    for key in ("b-seed1", "a-seed2"):
        store.save(key, "d", 0)
    (tmp_path / ".b-seed1.pkl.x1y2z3.tmp").write_bytes(b"")
    (tmp_path / "notes.txt").write_text("x")
    assert store.keys() == ["a-seed2", "b-seed1"]


@pytest.mark.parametrize("key", ["", ".hidden", "..", "a/b", "a b", "street\\seed", 3])
def test_keys_that_cannot_name_a_file_are_refused(key):
    """A key with a separator, a space, a leading dot or no characters is a ValueError naming it."""
    with pytest.raises(ValueError, match="bad cell key"):
        validate_key(key)


def test_a_cell_keeps_its_provenance_and_read_returns_it_whatever_the_digest(tmp_path):
    """``read`` gives the stored digest, provenance and result (``load`` would refuse the digest)."""
    store = CellStore(tmp_path)
    provenance = {"preset": "basin", "settings": {"trials": 2}, "cell": {"scene": "street", "seed": 0}, "code": "c0de", "methods": ""}
    store.save("street-seed0", "abc", [1, 2], provenance)
    cell = store.read("street-seed0")
    assert cell == StoredCell("street-seed0", "abc", provenance, [1, 2])
    assert store.load("street-seed0", "other") is MISSING and store.read("room-seed0") is MISSING


def test_cells_stored_before_provenance_read_with_none(tmp_path):
    """The format of cells stored before provenance was recorded (``{"key", "digest", "result"}``)
    still loads, and reads with no provenance."""
    store = CellStore(tmp_path)
    store.file("street-seed0").write_bytes(pickle.dumps({"key": "street-seed0", "digest": "abc", "result": 7}, protocol=5))
    assert store.load("street-seed0", "abc") == 7
    assert store.read("street-seed0") == StoredCell("street-seed0", "abc", None, 7)
