"""The pose-correction method interface: what any method the testbed runs is given and returns.

A **pair method** refines ``B`` hypotheses of one relative pose from one frame pair; a **triplet
method** refines the two relative poses of three frames (DOC+'s form).  A method is any object with

* ``name: str`` (its row label when no other is given),
* ``kind: "pair"`` or ``"triplet"``,
* ``__call__(problem) -> MethodResult``, ``problem`` a :class:`PairInput` or :class:`TripletInput`;
* optionally, for a triplet method, ``first_pair``: a pair method for a sequence's first frame pair,
  which has no frame ``i-2`` (DOC+ uses DOC); without it a run keeps frame 1's initial pose.

Frames and conventions are docvo's (``docs/CONVENTIONS.md``): ``T_prev_cur`` maps points of the
current camera into the previous one (OpenCV axes), depth is planar z in metres with 0 = invalid,
images are float RGB in [0, 1].  DOC, DOC+ and the Gauss-Newton / Levenberg-Marquardt settings are
methods of this interface too (:mod:`docvo.correction.doc_methods`); a study or a run treats
every method alike (:mod:`docvo.vo.method_registry` resolves names and import paths).

:func:`call_method` is how the testbed calls every method, so that one method cannot change what
the others see: the method gets its own copy of every input tensor, and one that writes into them,
or calls ``sys.exit``, breaks the interface (:class:`MethodError`, naming the method and the input);
``KeyboardInterrupt`` still stops everything.  :func:`check_result` is what it applies to every
result: a missing, empty, complex or non-float field, a wrong shape, or a field of the other kind
(``T_pp_prev`` from a pair method) is the method's bug (:class:`MethodError`); a non-finite or
non-rigid pose (docvo's one rule, :func:`docvo.geometry.validation.rigid_mask`) marks that
hypothesis as failed.  A method only reports that it kept its start (``fell_back``);
:func:`keep_initial` is where the testbed then puts the caller's own matrices back, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Literal, Protocol, runtime_checkable

import torch
from torch import Tensor

from docvo.correction.results import keep_initial_pose
from docvo.geometry.validation import rigid_mask

MethodKind = Literal["pair", "triplet"]


@dataclass(frozen=True)
class PairInput:
    """One frame pair and ``B`` initial poses.

    Attributes:
        image_prev, image_cur: ``(1, C, H, W)`` float RGB in [0, 1] of frames ``i-1`` and ``i``.
        depth_prev, depth_cur: ``(1, 1, H, W)`` planar depth in metres, 0 = invalid.
        K: ``(3, 3)`` pinhole intrinsics shared by both frames.
        T_init: ``(B, 4, 4)`` initial ``T_prev_cur`` hypotheses.
        explain_prev, explain_cur: optional ``(1, 1, H, W)`` explainability in [0, 1].
    """

    image_prev: Tensor
    image_cur: Tensor
    depth_prev: Tensor
    depth_cur: Tensor
    K: Tensor
    T_init: Tensor
    explain_prev: Tensor | None = None
    explain_cur: Tensor | None = None

    @property
    def batch(self) -> int:
        return int(self.T_init.shape[0])


@dataclass(frozen=True)
class TripletInput:
    """Three frames ``i-2, i-1, i`` (``pp, prev, cur``) and ``B`` initial pose pairs.

    Attributes:
        images, depths: ``(pp, prev, cur)``, each as in :class:`PairInput`.
        K: ``(3, 3)``.
        T_pp_prev_init: ``(B, 4, 4)`` initial ``T_{i-2<-i-1}``; T_prev_cur_init: ``(B, 4, 4)`` initial ``T_{i-1<-i}``.
        explains: ``(pp, prev, cur)`` explainability or ``(None, None, None)``.
    """

    images: tuple[Tensor, Tensor, Tensor]
    depths: tuple[Tensor, Tensor, Tensor]
    K: Tensor
    T_pp_prev_init: Tensor
    T_prev_cur_init: Tensor
    explains: tuple[Tensor | None, Tensor | None, Tensor | None] = (None, None, None)

    @property
    def batch(self) -> int:
        return int(self.T_prev_cur_init.shape[0])


@dataclass
class MethodResult:
    """What a method returns for ``B`` hypotheses.

    Attributes:
        T: ``(B, 4, 4)`` the refined ``T_prev_cur`` (triplet: the current pose ``T_{i-1<-i}``), any
            float dtype (float64 keeps a chained trajectory rigid to float64 precision).
        history: optional ``(N + 1, B, 4, 4)`` every iterate, the start first; without it a study
            records only the start and the result (``N = 1``).
        loss_history: optional ``(N + 1, B)`` the method's own objective per iterate.
        T_pp_prev: triplet methods: optional ``(B, 4, 4)`` the re-refined previous pose.
        loss_initial, loss: optional ``(B,)`` the method's objective at the start and at the result
            (a sequence run records them per frame).
        best_iteration, fell_back, nonfinite: optional ``(B,)`` diagnostics (DOC's guards);
            ``fell_back`` means the method kept its initial pose: whatever ``T`` (and ``T_pp_prev``)
            then hold, the testbed uses the caller's own matrices there (:func:`keep_initial`).
    """

    T: Tensor
    history: Tensor | None = None
    loss_history: Tensor | None = None
    T_pp_prev: Tensor | None = None
    loss_initial: Tensor | None = None
    loss: Tensor | None = None
    best_iteration: Tensor | None = None
    fell_back: Tensor | None = None
    nonfinite: Tensor | None = None
    extras: dict = field(default_factory=dict)


@runtime_checkable
class PoseCorrectionMethod(Protocol):
    """Any pair or triplet method (see the module docstring)."""

    name: str
    kind: MethodKind

    def __call__(self, problem: PairInput | TripletInput) -> MethodResult: ...


class MethodError(RuntimeError):
    """A method broke the interface (wrong kind, raised, or returned the wrong shape); the message
    names the method and, where known, the problem and the hypotheses."""


def check_method(method: object, where: str = "") -> PoseCorrectionMethod:
    """``method`` if it has a ``name``, a ``kind`` of ``"pair"``/``"triplet"`` and is callable;
    :class:`MethodError` naming what is missing otherwise."""
    label = getattr(method, "name", None) or type(method).__name__
    missing = [a for a in ("name", "kind") if not isinstance(getattr(method, a, None), str)]
    if missing or not callable(method):
        what = ", ".join(f"a string attribute {a!r}" for a in missing) + ("" if callable(method) else " and __call__(problem)")
        raise MethodError(f"method {label!r}{where} is not a pose-correction method: it needs {what.strip(', ')} "
                          f"(docvo.correction.method_interface)")
    if method.kind not in ("pair", "triplet"):
        raise MethodError(f"method {label!r}{where}: kind must be 'pair' or 'triplet', got {method.kind!r}")
    return method  # type: ignore[return-value]


def _check_field(label: str, field_name: str, value: object, shape: tuple[int, ...], dtype: str, expected: str) -> None:
    """:class:`MethodError` unless ``value`` is a tensor of ``shape`` whose dtype is of the kind
    ``dtype`` (``"float"``: real floating point; ``"bool"``; ``"integer"``: a non-bool integer)."""
    if not isinstance(value, Tensor):
        raise MethodError(f"{label} returned {field_name} of type {type(value).__name__}, expected a tensor {expected}")
    kinds = {"float": value.is_floating_point(), "bool": value.dtype == torch.bool,
             "integer": not (value.is_floating_point() or value.is_complex() or value.dtype == torch.bool)}
    if not kinds[dtype]:
        want = {"float": "a real floating-point", "bool": "a bool", "integer": "an integer"}[dtype]
        raise MethodError(f"{label} returned {field_name} of dtype {value.dtype}, expected {want} tensor {expected}")
    if tuple(value.shape) != shape:
        empty = " (an empty tensor)" if value.numel() == 0 else ""
        raise MethodError(f"{label} returned {field_name} of shape {tuple(value.shape)}{empty}, expected {expected}")


def check_result(name: str, result: object, batch: int, where: str = "", kind: MethodKind = "pair") -> tuple[MethodResult, Tensor]:
    """``(result, valid)`` where ``valid (B,)`` marks the hypotheses with a finite, rigid pose.

    Every field a method sets is checked against :class:`MethodResult`: poses and losses real
    floating point, ``best_iteration`` an integer and the flags bool tensors, each of its shape for
    ``batch`` hypotheses (``loss_history`` as long as ``history``, or 2 without one); ``T_pp_prev``
    only from a ``"triplet"`` ``kind``.

    Raises:
        MethodError: naming the method and the field, for any of these.
    """
    label = f"method {name!r}{where}"
    if not isinstance(result, MethodResult):
        raise MethodError(f"{label} returned {type(result).__name__}, not a MethodResult with a tensor T "
                          f"(docvo.correction.method_interface.MethodResult)")
    B = batch
    _check_field(label, "T", result.T, (B, 4, 4), "float", f"({B}, 4, 4)")
    h = result.history
    if h is not None:
        n = int(h.shape[0]) if isinstance(h, Tensor) and h.ndim == 4 else 0
        _check_field(label, "history", h, (max(n, 1), B, 4, 4), "float", f"(N + 1, {B}, 4, 4) with N >= 0")
    if result.T_pp_prev is not None:
        if kind != "triplet":
            raise MethodError(f"{label} returned T_pp_prev, but it is a {kind} method: only a triplet method "
                              f"re-refines the previous pose")
        _check_field(label, "T_pp_prev", result.T_pp_prev, (B, 4, 4), "float", f"({B}, 4, 4)")
    steps = 2 if h is None else int(h.shape[0])
    per_hypothesis = {"loss_history": ((steps, B), "float", f"({steps}, {B}): one loss per iterate of the history"),
                      "loss_initial": ((B,), "float", f"({B},)"), "loss": ((B,), "float", f"({B},)"),
                      "best_iteration": ((B,), "integer", f"({B},)"),
                      "fell_back": ((B,), "bool", f"({B},)"), "nonfinite": ((B,), "bool", f"({B},)")}
    for field_name, (shape, dtype, expected) in per_hypothesis.items():
        value = getattr(result, field_name)
        if value is not None:
            _check_field(label, field_name, value, shape, dtype, expected)
    return result, rigid_mask(result.T)


def _input_tensors(problem: PairInput | TripletInput) -> list[tuple[str, Tensor]]:
    """``(name, tensor)`` of every tensor ``problem`` holds, a tuple's entries as ``images[prev]``."""
    frames = ("pp", "prev", "cur")
    out = []
    for f in fields(problem):
        value = getattr(problem, f.name)
        items = [(f"{f.name}[{frames[k]}]", v) for k, v in enumerate(value)] if isinstance(value, tuple) else [(f.name, value)]
        out += [(n, v) for n, v in items if isinstance(v, Tensor)]
    return out


def _own_copy(problem: PairInput | TripletInput) -> PairInput | TripletInput:
    """``problem`` with a copy of every tensor, for one method call."""
    copy = lambda v: v.clone() if isinstance(v, Tensor) else v  # noqa: E731
    return replace(problem, **{f.name: tuple(copy(v) for v in getattr(problem, f.name)) if isinstance(getattr(problem, f.name), tuple)
                               else copy(getattr(problem, f.name)) for f in fields(problem)})


def _same(a: Tensor, b: Tensor) -> bool:
    """Same dtype, shape and values, NaN equal to NaN."""
    return a.dtype == b.dtype and a.shape == b.shape and bool(((a == b) | (a.isnan() & b.isnan())).all())


def call_method(method: PoseCorrectionMethod, problem: PairInput | TripletInput, where: str = "") -> tuple[MethodResult, Tensor]:
    """``check_result(method(problem))``, with ``method`` unable to change ``problem`` for anyone else,
    and the result's tensors detached from any autograd graph.

    The method is given its own copy of every input tensor: the caller's tensors are never the
    method's, whatever it does to them (measured on the basin preset: well under 1 % of a call).
    A method that writes into its copy (in place, ``.data``, ``set_``) or calls ``sys.exit`` breaks
    the interface.  An exception the method raises propagates as it is (the caller decides which
    hypotheses fail); ``KeyboardInterrupt`` is not caught.

    Raises:
        MethodError: the method called ``sys.exit``, wrote into an input (both named), returned a
            tensor on another device than its input's, or a result :func:`check_result` refuses.
    """
    label = f"method {method.name!r}{where}"
    own = _own_copy(problem)
    try:
        out = method(own)
    except SystemExit as e:  # a plug-in's exit must not end the study or kill its worker
        raise MethodError(f"{label} called sys.exit({e.code!r}); a method returns a MethodResult or raises an exception") from None
    written = [n for (n, a), (_, b) in zip(_input_tensors(problem), _input_tensors(own)) if not _same(a, b)]
    if written:
        raise MethodError(f"{label} wrote into its input {', '.join(written)}; inputs are read-only (clone a tensor "
                          f"before changing it)")
    if isinstance(out, MethodResult):  # a result on another device than its input cannot be read beside it
        device = _input_tensors(problem)[0][1].device
        elsewhere = [f"{f.name} ({v.device})" for f in fields(out) if isinstance(v := getattr(out, f.name), Tensor) and v.device != device]
        if elsewhere:
            raise MethodError(f"{label} returned {', '.join(elsewhere)}, expected tensors on {device}, the device of its input")
    result, ok = check_result(method.name, out, problem.batch, where, method.kind)
    # a runner reads values, never gradients: a field that still requires grad is read like any other
    detached = {f.name: v.detach() for f in fields(result) if isinstance(v := getattr(result, f.name), Tensor)}
    return replace(result, **detached), ok


def keep_initial(result: MethodResult, T_init: Tensor, T_pp_prev_init: Tensor | None = None) -> MethodResult:
    """``result`` with the caller's own initial poses where it fell back, bit for bit: ``T_init``
    ``(B, 4, 4)`` in place of ``T`` and, for a triplet method that returns one, ``T_pp_prev_init`` in
    place of ``T_pp_prev`` (:func:`~docvo.correction.results.keep_initial_pose`: the wider of the
    two dtypes, so a float64 original survives a float32 method).  What a runner applies to every
    method's result; a result without ``fell_back`` is returned as it is.
    """
    fell = result.fell_back
    if fell is None:
        return result
    T_pp_prev = result.T_pp_prev
    if T_pp_prev is not None and T_pp_prev_init is not None:
        T_pp_prev = keep_initial_pose(T_pp_prev.detach(), T_pp_prev_init, fell)
    return replace(result, T=keep_initial_pose(result.T.detach(), T_init, fell), T_pp_prev=T_pp_prev)
