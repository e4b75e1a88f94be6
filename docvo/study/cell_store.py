"""The results of a campaign's cells on disk: one JSON document a key, data only, written atomically,
checked by digest.

A cell is stored as ``DIRECTORY/KEY.cell.json`` holding ``{"format": FORMAT, "key": KEY, "digest":
DIGEST, "provenance": PROVENANCE, "result": RESULT}``; ``PROVENANCE`` is what the digest hashes, in
plain values (:func:`docvo.study.campaign.cell_provenances`), or None.  A campaign folder is what
collaborators send each other, so reading a cell never runs code: it is strict JSON (no ``NaN``
tokens, no duplicate names), and its values are decoded by the tags below into a closed set of types,
the dataclasses among them only from :func:`cell_dataclasses` (never a type named by the file).
Cell files of an older docvo (``KEY.pkl``, pickles, which run code when loaded) are never opened:
the store holds no cell for them and says so once on stderr; they are left in place.

Provenance and result are encoded alike.  ``None``, ``bool``, ``int``, ``str`` and finite ``float``
are themselves (``repr`` round-trips a float exactly); a list is a JSON array; every other value is
a JSON object with one tag:

* ``{"float": "7ff8000000000000"}``: a non-finite float by its IEEE-754 bits (big-endian hex);
* ``{"tuple": [...]}``; ``{"dict": [[key, value], ...]}`` (any keys, in order);
* ``{"ndarray": {"dtype": "<f8", "shape": [2, 3], "order": "C", "data": BASE64}}``: the array's raw
  bytes, so every value (NaN payloads, ``-0.0``) comes back bit for bit; ``{"numpy": {"dtype",
  "data"}}``: a numpy scalar.  Dtypes: bool, integers, floats, complex, fixed-size ``S``/``U``;
* ``{"dataclass": ["TrialRecord", [[field, value], ...]]}``: an instance of a class of
  :func:`cell_dataclasses`, each field checked against its declared type, then rebuilt through its
  constructor (fields with ``init=False`` set after), so a class's own checks refuse a forged one.

Arrays live inside the document (base64, a third larger than raw) rather than in an ``.npz`` beside
it: one file a cell is one atomic write, so a killed writer leaves a whole cell or none and no JSON
can point at an array file of another write.  :meth:`CellStore.load` returns :data:`MISSING` for a
cell that is absent or computed from other inputs (another digest), and for a damaged file after one
stderr line naming it; the caller recomputes it.  :meth:`CellStore.read` returns what is stored under
a key, with its digest and provenance, for a caller that judges them itself (``docvo study
--report-only``), and raises :class:`CellFileError` naming a damaged file.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import math
import re
import struct
import sys
import types
import typing
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic
from docvo.errors import DataFormatError

#: A key is a file name: letters, digits and ``. _ + -``, not starting with a dot (hidden files,
#: ``.`` and ``..``).
KEY_PATTERN = re.compile(r"[A-Za-z0-9_+-][A-Za-z0-9._+-]*")

SUFFIX = ".cell.json"

#: The suffix of the pickled cells of docvo before this format; never opened.
PICKLE_SUFFIX = ".pkl"

#: The ``format`` of every stored cell.
FORMAT = "docvo-cell/1"

#: The fields of a stored cell.
FIELDS = ("format", "key", "digest", "provenance", "result")

#: The dtypes an array may have: byte order, kind (bool, signed, unsigned, float, complex, bytes,
#: unicode) and item size, as ``numpy.dtype.str`` writes them; never objects or records.
DTYPE_PATTERN = re.compile(r"[<>|][biufcSU][0-9]{1,4}")


@lru_cache(maxsize=1)
def cell_dataclasses() -> dict[str, type]:
    """The dataclasses a cell's result may hold, by name (what the presets' cells return): the one
    way a stored name becomes a type.  Imported on first use (they pull in torch; the command line
    starts without it)."""
    from docvo.correction.config import DOCConfig
    from docvo.study.perturbations import PerturbationTable
    from docvo.study.trials import TrialRecord

    return {cls.__name__: cls for cls in (TrialRecord, PerturbationTable, DOCConfig)}


class _Missing:
    """The type of :data:`MISSING`."""

    def __repr__(self) -> str:
        return "MISSING"


#: What :meth:`CellStore.load` returns when there is no usable stored result.
MISSING: Any = _Missing()


class CellFileError(DataFormatError):
    """A stored cell file that is not a cell of this format; the message names the file and the fault."""


@dataclass(frozen=True)
class StoredCell:
    """What is stored under ``key``: the digest of its inputs, their ``provenance`` (None when not
    recorded) and the ``result``."""

    key: str
    digest: str
    provenance: dict[str, Any] | None
    result: Any


def validate_key(key: str) -> str:
    """``key`` itself when it can name a file (:data:`KEY_PATTERN`); ``ValueError`` naming it otherwise."""
    if not isinstance(key, str) or KEY_PATTERN.fullmatch(key) is None:
        raise ValueError(f"bad cell key {key!r}: use letters, digits and . _ + - (not starting with a dot)")
    return key


# ---------------------------------------------------------------------------------------------
# the codec: a value <-> JSON values (module docstring)

def encode(value: Any, where: str = "result") -> Any:
    """``value`` as JSON values by the store's tags; ``TypeError`` naming ``where`` in it for a type
    the store cannot hold."""
    t = type(value)
    if value is None or t in (bool, int, str):
        return value
    if t is float:
        return value if math.isfinite(value) else {"float": struct.pack(">d", value).hex()}
    if t is list:
        return [encode(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if t is tuple:
        return {"tuple": [encode(v, f"{where}[{i}]") for i, v in enumerate(value)]}
    if t is dict:
        return {"dict": [[encode(k, f"{where} key"), encode(v, f"{where}[{k!r}]")] for k, v in value.items()]}
    if t is np.ndarray:
        dtype = _dtype_str(value.dtype, where)
        order = "F" if value.flags.f_contiguous and not value.flags.c_contiguous else "C"
        return {"ndarray": {"dtype": dtype, "shape": list(value.shape), "order": order,
                            "data": base64.b64encode(value.tobytes(order=order)).decode("ascii")}}
    if isinstance(value, np.generic):
        return {"numpy": {"dtype": _dtype_str(value.dtype, where), "data": base64.b64encode(value.tobytes()).decode("ascii")}}
    if dataclasses.is_dataclass(value) and cell_dataclasses().get(t.__name__) is t:
        return {"dataclass": [t.__name__, [[f.name, encode(getattr(value, f.name), f"{where}.{f.name}")]
                                           for f in dataclasses.fields(value)]]}
    raise TypeError(f"cannot store {where} of type {t.__module__}.{t.__qualname__} in a cell: a result holds None, bool, int, "
                    f"float, str, lists, tuples, dicts, numpy arrays and scalars, and the dataclasses {', '.join(cell_dataclasses())}")


def _dtype_str(dtype: np.dtype, where: str) -> str:
    if DTYPE_PATTERN.fullmatch(dtype.str) is None:
        raise TypeError(f"cannot store {where} of dtype {dtype} in a cell: use bool, integer, float, complex or fixed-size strings")
    return dtype.str


class _Malformed(ValueError):
    """A value that the codec cannot decode; the message says what and where."""


def decode(data: Any, where: str = "result") -> Any:
    """The value that :func:`encode` made ``data`` from; :class:`_Malformed` naming ``where`` otherwise."""
    t = type(data)
    if data is None or t in (bool, int, str):
        return data
    if t is float:
        if not math.isfinite(data):
            raise _Malformed(f"{where}: a non-finite float outside its tag")
        return data
    if t is list:
        return [decode(v, f"{where}[{i}]") for i, v in enumerate(data)]
    if t is not dict or len(data) != 1:
        raise _Malformed(f"{where}: expected a value or an object with one tag, got {_short(data)}")
    (tag, body), = data.items()
    if tag == "float":
        if not (type(body) is str and re.fullmatch(r"[0-9a-f]{16}", body)):
            raise _Malformed(f"{where}: a float's bits must be 16 hex digits, got {_short(body)}")
        value = struct.unpack(">d", bytes.fromhex(body))[0]
        if math.isfinite(value):
            raise _Malformed(f"{where}: a finite float {value!r} in a non-finite tag")
        return value
    if tag == "tuple":
        return tuple(decode(_list(body, where), where))
    if tag == "dict":
        out = {}
        for i, pair in enumerate(_list(body, where)):
            if type(pair) is not list or len(pair) != 2:
                raise _Malformed(f"{where}: dict entry {i} must be a [key, value] pair, got {_short(pair)}")
            key = decode(pair[0], f"{where} key {i}")
            try:
                if key in out:
                    raise _Malformed(f"{where}: duplicate key {key!r}")
            except TypeError:
                raise _Malformed(f"{where}: unhashable key {_short(pair[0])}") from None
            out[key] = decode(pair[1], f"{where}[{key!r}]")
        return out
    if tag == "ndarray":
        fields = _object(body, ("dtype", "shape", "order", "data"), where)
        shape = _list(fields["shape"], f"{where}.shape")
        if not all(type(n) is int and n >= 0 for n in shape) or len(shape) > 32:
            raise _Malformed(f"{where}: shape must be at most 32 sizes >= 0, got {_short(shape)}")
        if fields["order"] not in ("C", "F"):
            raise _Malformed(f"{where}: order must be 'C' or 'F', got {_short(fields['order'])}")
        dtype = _dtype(fields["dtype"], where)
        return _array(fields["data"], dtype, math.prod(shape), where).reshape(shape, order=fields["order"]).copy(order="K")
    if tag == "numpy":
        fields = _object(body, ("dtype", "data"), where)
        return _array(fields["data"], _dtype(fields["dtype"], where), 1, where)[0]
    if tag == "dataclass":
        if type(body) is not list or len(body) != 2 or type(body[0]) is not str:
            raise _Malformed(f"{where}: a dataclass must be [name, fields], got {_short(body)}")
        name, stored = body
        cls = cell_dataclasses().get(name)
        if cls is None:
            raise _Malformed(f"{where}: {name!r} is not a dataclass a cell may hold ({', '.join(cell_dataclasses())})")
        if type(stored) is not list or not all(type(p) is list and len(p) == 2 and type(p[0]) is str for p in stored):
            raise _Malformed(f"{where}: the fields of {name} must be [name, value] pairs, got {_short(stored)}")
        values = {field: decode(value, f"{where}.{field}") for field, value in stored}
        fields = dataclasses.fields(cls)
        if list(values) != [f.name for f in fields]:
            raise _Malformed(f"{where}: {name} has fields {[f.name for f in fields]}, the file gives {list(values)}")
        hints = _field_types(cls)
        for f in fields:
            if not _conforms(values[f.name], hints[f.name]):
                raise _Malformed(f"{where}.{f.name}: {name} declares {hints[f.name]}, the file gives {_short(values[f.name])}")
        try:
            obj = cls(**{f.name: values[f.name] for f in fields if f.init})
        except (TypeError, ValueError) as exc:
            raise _Malformed(f"{where}: {name} refuses the stored fields: {exc}") from None
        for f in fields:
            if not f.init:
                object.__setattr__(obj, f.name, values[f.name])
        return obj
    raise _Malformed(f"{where}: unknown tag {tag!r}")


@lru_cache(maxsize=None)
def _field_types(cls: type) -> dict[str, Any]:
    """The declared field types of a dataclass of :func:`cell_dataclasses` (its own annotations,
    evaluated in its own module: never text from a file)."""
    return typing.get_type_hints(cls)


def _conforms(value: Any, hint: Any) -> bool:
    """Whether ``value`` has the declared type ``hint`` (numpy scalars count as their Python kind; an
    int as a float; a hint this does not know, as satisfied)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is float:
        return type(value) in (int, float) or isinstance(value, (np.floating, np.integer))
    if hint is int:
        return type(value) is int or isinstance(value, np.integer)
    if hint is bool:
        return type(value) is bool or isinstance(value, np.bool_)
    if origin is typing.Literal:
        return any(type(value) is type(a) and value == a for a in args)
    if origin in (typing.Union, types.UnionType):
        return any(_conforms(value, a) for a in args)
    if origin is tuple:
        if type(value) is not tuple:
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(_conforms(v, args[0]) for v in value)
        return len(value) == len(args) and all(_conforms(v, a) for v, a in zip(value, args))
    if hint is type(None):
        return value is None
    if isinstance(hint, type):
        return isinstance(value, hint)
    return True


def _short(x: Any) -> str:
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _list(x: Any, where: str) -> list:
    if type(x) is not list:
        raise _Malformed(f"{where}: expected a list, got {_short(x)}")
    return x


def _object(x: Any, names: tuple[str, ...], where: str) -> dict:
    if type(x) is not dict or set(x) != set(names):
        raise _Malformed(f"{where}: expected an object with {', '.join(names)}, got {_short(x)}")
    return x


def _dtype(x: Any, where: str) -> np.dtype:
    if type(x) is not str or DTYPE_PATTERN.fullmatch(x) is None:
        raise _Malformed(f"{where}: dtype must be bool, integer, float, complex or fixed-size string, got {_short(x)}")
    return np.dtype(x)


def _array(text: Any, dtype: np.dtype, count: int, where: str) -> np.ndarray:
    """A flat array of ``count`` items of ``dtype`` from base64 ``text``."""
    try:
        raw = base64.b64decode(text, validate=True) if type(text) is str else None
    except ValueError:
        raw = None
    if raw is None:
        raise _Malformed(f"{where}: data must be base64 text")
    if len(raw) != count * dtype.itemsize:
        raise _Malformed(f"{where}: {len(raw)} bytes of data for {count} items of {dtype}")
    if dtype.itemsize == 0:
        return np.zeros(count, dtype)
    return np.frombuffer(raw, dtype)


def _no_constants(name: str) -> Any:
    raise _Malformed(f"{name} is not strict JSON")


def _unique_names(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):
        raise _Malformed(f"an object repeats a name ({', '.join(sorted({k for k, _ in pairs if sum(k == j for j, _ in pairs) > 1}))})")
    return out


# ---------------------------------------------------------------------------------------------

class CellStore:
    """The directory ``path`` (created if needed; stale temporaries of a killed writer removed).
    Opening it says once on stderr how many pickled cells of an older docvo it ignores."""

    def __init__(self, path: str | Path) -> None:
        self.path = prepare_output_dir(path)
        pickles = [p for p in self.path.glob(f"*{PICKLE_SUFFIX}") if p.is_file()]
        if pickles:
            print(f"docvo: ignoring {len(pickles)} pickled cell file(s) (*{PICKLE_SUFFIX}) from an older docvo in {self.path}: "
                  "loading a pickle can run code, so they are never opened and left in place; their cells count as not stored "
                  "and a run recomputes them", file=sys.stderr)

    def file(self, key: str) -> Path:
        """Where the cell ``key`` is stored."""
        return self.path / f"{validate_key(key)}{SUFFIX}"

    def read(self, key: str) -> Any:
        """The :class:`StoredCell` under ``key``, whatever its digest, or :data:`MISSING` (no file).
        :class:`CellFileError` naming the file for one that is unreadable, not strict JSON, not a
        cell of :data:`FORMAT`, stored under another key or holding a value that does not decode."""
        path = self.file(key)
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return MISSING
        except OSError as exc:
            raise CellFileError(f"cell file {path} is unreadable: {exc}") from None
        try:
            doc = json.loads(data.decode("utf-8"), object_pairs_hook=_unique_names, parse_constant=_no_constants)
            if type(doc) is not dict or tuple(doc) != FIELDS:
                raise _Malformed(f"expected an object with the fields {', '.join(FIELDS)}, got {_short(doc)}")
            if doc["format"] != FORMAT:
                raise _Malformed(f"format {_short(doc['format'])} is not {FORMAT!r}")
            if doc["key"] != key:
                raise _Malformed(f"it holds the cell {_short(doc['key'])}, not {key!r}")
            if type(doc["digest"]) is not str:
                raise _Malformed(f"digest must be text, got {_short(doc['digest'])}")
            provenance = decode(doc["provenance"], "provenance")
            if provenance is not None and type(provenance) is not dict:
                raise _Malformed(f"provenance must be a dict or null, got {_short(provenance)}")
            result = decode(doc["result"])
        except _Malformed as exc:
            raise CellFileError(f"cell file {path} is malformed: {exc}") from None
        except (ValueError, RecursionError) as exc:  # not UTF-8, json's own errors, ints too long, nesting too deep
            raise CellFileError(f"cell file {path} is not a strict JSON cell: {str(exc) or type(exc).__name__}") from None
        return StoredCell(key, doc["digest"], provenance, result)

    def load(self, key: str, digest: str) -> Any:
        """The stored result of ``key`` if it was computed from inputs with ``digest``, else :data:`MISSING`
        (no file, another digest inside, or a damaged file: then one stderr line names it)."""
        try:
            cell = self.read(key)
        except CellFileError as exc:
            print(f"docvo: {exc}; the cell is recomputed", file=sys.stderr)
            return MISSING
        if cell is MISSING or cell.digest != digest:
            return MISSING
        return cell.result

    def save(self, key: str, digest: str, result: Any, provenance: dict[str, Any] | None = None) -> None:
        """Store ``result`` of ``key`` with ``digest`` and ``provenance`` atomically, replacing what was
        there; ``TypeError`` naming the part of ``result`` the store cannot hold (module docstring)."""
        doc = {"format": FORMAT, "key": validate_key(key), "digest": digest,
               "provenance": encode(provenance, "provenance"), "result": encode(result)}
        write_bytes_atomic(self.file(key), json.dumps(doc, allow_nan=False, separators=(",", ":")).encode("utf-8"))

    def keys(self) -> list[str]:
        """The stored keys, sorted (temporaries and other files ignored)."""
        return sorted(p.name[: -len(SUFFIX)] for p in self.path.glob(f"*{SUFFIX}")
                      if p.is_file() and KEY_PATTERN.fullmatch(p.name[: -len(SUFFIX)]))
