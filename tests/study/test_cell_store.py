"""The cell store: one atomic JSON document a key, data only, loaded only under the same key and
digest; read with its digest and provenance; every value a result holds (nested containers, numpy
arrays of any dtype and shape, non-finite floats, the presets' dataclasses) comes back bit for bit
and of the same type; a damaged file is named, and pickles of an older docvo are never opened."""

import json
import math
import os
import pickle
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from docvo.correction.config import DOCConfig
from docvo.study.cell_store import MISSING, SUFFIX, CellFileError, CellStore, StoredCell, decode, encode, validate_key
from docvo.study.perturbations import make_table
from docvo.study.trials import TrialRecord


def same(a, b) -> bool:
    """``a`` and ``b`` are the same value of the same types all the way down, floats and arrays bit
    for bit (NaN payloads, ``-0.0``), dict keys in the same order, arrays in the same memory order."""
    if type(a) is not type(b):
        return False
    if type(a) is np.ndarray:
        return (a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
                and a.flags.f_contiguous == b.flags.f_contiguous and b.flags.writeable)
    if isinstance(a, np.generic):
        return a.dtype == b.dtype and a.tobytes() == b.tobytes()
    if type(a) is float:
        return struct.pack(">d", a) == struct.pack(">d", b)
    if type(a) in (list, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if type(a) is dict:
        return list(a) == list(b) and all(same(x, y) for x, y in zip(a.values(), b.values()))
    if hasattr(a, "__dataclass_fields__"):
        return all(same(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)
    return a == b


def trial_record() -> TrialRecord:
    """A record as the basin cell returns it (3 rows, 2 iterations), with a NaN loss and a failure."""
    table = make_table([1.0, 2.0], [0.1], trials=1, seed=3)
    n = len(table)
    rng = np.random.default_rng(0)
    return TrialRecord(label="doc", problem="pair 2", method="doc", config=DOCConfig(iterations=2, betas=(0.5, 0.9)), table=table,
                       rot_err_deg=rng.random((3, n)), trans_err_m=rng.random((3, n)), loss=np.full((3, n), np.nan, np.float32),
                       final_rot_deg=rng.random(n), final_trans_m=rng.random(n), best_iteration=np.arange(n),
                       fell_back=np.zeros(n, bool), nonfinite=np.ones(n, bool), seconds=0.25, scene="street", seed=3,
                       failures=("row 1: boom",))


def test_saved_cell_loads_back_only_with_its_digest(tmp_path):
    """A saved result comes back equal under its digest; another digest or an unsaved key gives MISSING."""
    store = CellStore(tmp_path / "cells")
    result = {"rte": np.array([0.5, 0.25]), "seed": 3}
    store.save("street-seed3", "abc", result)
    assert same(store.load("street-seed3", "abc"), result)
    assert store.load("street-seed3", "other") is MISSING
    assert store.load("room-seed3", "abc") is MISSING
    assert store.keys() == ["street-seed3"]


def test_a_cell_is_one_strict_json_document(tmp_path):
    """The file is ``KEY.cell.json``, strict JSON (no NaN tokens) with the format, key, digest,
    provenance and result."""
    store = CellStore(tmp_path)
    store.save("street-seed0", "abc", {"x": float("nan"), "a": np.zeros(2)}, {"preset": "basin"})
    assert store.file("street-seed0").name == "street-seed0" + SUFFIX
    doc = json.loads(store.file("street-seed0").read_text(), parse_constant=lambda name: pytest.fail(f"{name} in the file"))
    assert list(doc) == ["format", "key", "digest", "provenance", "result"] and doc["key"] == "street-seed0"


def test_the_presets_dataclasses_round_trip_exactly(tmp_path):
    """A TrialRecord (with its DOCConfig and PerturbationTable) comes back as the same types and bits."""
    store = CellStore(tmp_path)
    result = {"records": [trial_record()], "energy_minimum": [{"rot_deg": 0.0, "trans_m": -0.0}]}
    store.save("street-seed3", "d", result)
    loaded = store.load("street-seed3", "d")
    assert same(loaded, result) and isinstance(loaded["records"][0].config.betas, tuple)


@pytest.mark.parametrize("result", [{1: "int key", (2, "t"): "tuple key", None: 0}, (), [()], np.float32(-0.0), np.int64(-7),
                                    np.bool_(True), np.str_("é"), np.zeros((0, 3), np.int16), np.array(5, np.uint8),
                                    np.asfortranarray(np.arange(6.0).reshape(2, 3)), np.array(["a", "bcd"]), np.array([b"x"]),
                                    np.array([1 + 2j, complex("nan")]), 2**80, -(2**70), "", "\x00\u2028"])
def test_edge_values_round_trip(result, tmp_path):
    """Non-string dict keys, empty tuples, numpy scalars, empty, 0-d, Fortran-ordered, string, bytes
    and complex arrays, big integers and odd strings come back as themselves."""
    store = CellStore(tmp_path)
    store.save("k", "d", result)
    assert same(store.load("k", "d"), result)


def floats():
    return st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
        [-0.0, math.inf, -math.inf, struct.unpack(">d", bytes.fromhex("7ff0000000000123"))[0]])


arrays = hnp.arrays(dtype=st.sampled_from([np.float64, np.float32, np.int64, np.int8, np.uint16, np.bool_, np.complex64]),
                    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=3))
leaves = st.none() | st.booleans() | st.integers() | floats() | st.text(max_size=5) | arrays
results = st.recursive(leaves, lambda inner: st.lists(inner, max_size=3) | st.lists(inner, max_size=3).map(tuple)
                       | st.dictionaries(st.text(max_size=3) | st.integers(), inner, max_size=3), max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(results)
def test_any_nested_result_round_trips_bit_for_bit(result):
    """Nested dicts, lists and tuples of arrays of several dtypes and shapes (empty, 0-d), NaN, -0.0
    and inf come back as the same types and bits, through strict JSON text."""
    text = json.dumps(encode(result), allow_nan=False)
    assert same(decode(json.loads(text)), result)


def test_types_a_cell_cannot_hold_are_refused_on_save(tmp_path):
    """An object array, a set or an unlisted class is a TypeError naming where it is in the result."""
    store = CellStore(tmp_path)
    for bad, where in ((np.array([None]), r"result\['a'\]"), ({1, 2}, r"result\['a'\]"), (Exception("x"), r"result\['a'\]")):
        with pytest.raises(TypeError, match=f"cannot store {where}"):
            store.save("k", "d", {"a": bad})
    assert store.keys() == []


def forge(store, **changes):
    """The document of a valid cell ``k`` with ``changes``, written as its file."""
    store.save("k", "d", {"a": np.arange(3)})
    doc = json.loads(store.file("k").read_text())
    doc.update(changes)
    store.file("k").write_text(json.dumps(doc))


def forged_record(name, value):
    """The encoded :func:`trial_record` with its field ``name`` holding ``value``."""
    tag, fields = encode(trial_record())["dataclass"]
    return {"dataclass": [tag, [[f, encode(value) if f == name else v] for f, v in fields]]}


@pytest.mark.parametrize("damage", [
    lambda s: s.file("k").write_bytes(s.file("k").read_bytes()[:20]),
    lambda s: s.file("k").write_bytes(b"\x80\x05not json"),
    lambda s: s.file("k").write_text("[1, 2]"),
    lambda s: s.file("k").write_text('{"format": "docvo-cell/1", "key": "k", "key": "k", "digest": "d", "provenance": null, "result": 1}'),
    lambda s: s.file("k").write_text('{"format": "docvo-cell/1", "key": "k", "digest": "d", "provenance": null, "result": NaN}'),
    lambda s: s.file("k").write_text("[" * 100000 + "]" * 100000),
    lambda s: forge(s, format="docvo-cell/0"),
    lambda s: forge(s, key="other"),
    lambda s: forge(s, digest=7),
    lambda s: forge(s, provenance=[1]),
    lambda s: forge(s, result={"ndarray": {"dtype": "<f8", "shape": [4], "order": "C", "data": "AAAA"}}),
    lambda s: forge(s, result={"ndarray": {"dtype": "|O8", "shape": [1], "order": "C", "data": "AAAAAAAAAAA="}}),
    lambda s: forge(s, result={"dataclass": ["os.system", [["command", "touch x"]]]}),
    lambda s: forge(s, result={"dataclass": ["DOCConfig", [["iterations", -1]]]}),
    lambda s: forge(s, result={"dataclass": ["DOCConfig", [[name, -1 if name == "iterations" else value]
                                                           for name, value in encode(DOCConfig())["dataclass"][1]]]}),
    lambda s: forge(s, result=forged_record("rot_err_deg", "not an array")),
    lambda s: forge(s, result=forged_record("failures", ["a list, not a tuple"])),
    lambda s: forge(s, result=forged_record("seed", True)),
    lambda s: forge(s, result=forged_record("config", {"iterations": 20})),
    lambda s: forge(s, result={"float": "3ff0000000000000"}),
    lambda s: forge(s, result={"set": [1]}),
    lambda s: forge(s, result={"tuple": [], "dict": []}),
])
def test_a_damaged_cell_is_named_by_read_and_recomputed_by_load(damage, tmp_path, capsys):
    """Truncated, non-JSON, non-strict, wrong-field, wrong-type (a dataclass field against its
    declared type) and undecodable cell files: ``read``
    raises a CellFileError (a ValueError) naming the file, ``load`` says so in one stderr line and
    returns MISSING."""
    store = CellStore(tmp_path)
    store.save("k", "d", 1)
    damage(store)
    with pytest.raises(CellFileError, match=f"cell file {store.file('k')} is "):
        store.read("k")
    capsys.readouterr()
    assert store.load("k", "d") is MISSING
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and str(store.file("k")) in err[0] and err[0].endswith("the cell is recomputed")


def test_save_replaces_the_cell_and_leaves_no_temporary(tmp_path):
    """A second save of a key replaces the first; only the cell file remains in the directory."""
    store = CellStore(tmp_path)
    store.save("k", "d1", "first")
    store.save("k", "d2", "second")
    assert store.load("k", "d2") == "second" and store.load("k", "d1") is MISSING
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k" + SUFFIX]


def test_keys_ignore_temporaries_and_other_files(tmp_path):
    """``keys`` lists stored cells, sorted, not a writer's hidden temporaries, old pickles or unrelated files."""
    store = CellStore(tmp_path)
    for key in ("b-seed1", "a-seed2"):
        store.save(key, "d", 0)
    (tmp_path / f".b-seed1{SUFFIX}.x1y2z3.tmp").write_bytes(b"")
    (tmp_path / "c-seed0.pkl").write_bytes(pickle.dumps(0))
    (tmp_path / "notes.txt").write_text("x")
    assert store.keys() == ["a-seed2", "b-seed1"]


@pytest.mark.parametrize("key", ["", ".hidden", "..", "a/b", "a b", "street\\seed", 3])
def test_keys_that_cannot_name_a_file_are_refused(key):
    """A key with a separator, a space, a leading dot or no characters is a ValueError naming it."""
    with pytest.raises(ValueError, match="bad cell key"):
        validate_key(key)


def test_a_cell_keeps_its_provenance_and_read_returns_it_whatever_the_digest(tmp_path):
    """``read`` gives the stored digest, provenance (tuples kept) and result (``load`` would refuse the digest)."""
    store = CellStore(tmp_path)
    provenance = {"preset": "basin", "settings": {"trials": 2, "size": (64, 24), "d_max": math.inf}, "cell": {"scene": "street", "seed": 0},
                  "code": "c0de", "methods": ""}
    store.save("street-seed0", "abc", [1, 2], provenance)
    cell = store.read("street-seed0")
    assert cell == StoredCell("street-seed0", "abc", provenance, [1, 2]) and same(cell.provenance, provenance)
    assert store.load("street-seed0", "other") is MISSING and store.read("room-seed0") is MISSING
    store.save("room-seed0", "abc", 0)
    assert store.read("room-seed0").provenance is None


def test_pickled_cells_of_an_older_docvo_are_never_opened(tmp_path, capsys):
    """A ``KEY.pkl`` cell is not a stored cell (MISSING, not listed) and its unpickling code never
    runs; opening the store says once how many it ignores, and leaves them in place."""
    marker = tmp_path / "ran"
    (tmp_path / "cells").mkdir()
    for key in ("street-seed0", "street-seed1"):
        (tmp_path / "cells" / f"{key}.pkl").write_bytes(pickle.dumps(RunsCode(str(marker))))
    store = CellStore(tmp_path / "cells")
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "ignoring 2 pickled cell file(s)" in err[0] and "a run recomputes them" in err[0]
    assert store.read("street-seed0") is MISSING and store.load("street-seed0", "d") is MISSING and store.keys() == []
    assert not marker.exists() and len(list((tmp_path / "cells").glob("*.pkl"))) == 2


class RunsCode:
    """An object whose unpickling creates the file ``marker``: what a hostile cell file would do."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.makedirs, (self.marker,))
