"""The structure of DOC and DOC+: which frames are warped into which, with which pose and weight.

The one description that the autograd energy (:func:`docvo.correction.energy.doc_energy`), the
fused kernels' bridge (:class:`docvo.correction.fused.bridge.FusedObjective`), the Gauss-Newton
normal equations (:func:`docvo.correction.gauss_newton.normal_equations`) and the overlap guard
(:mod:`docvo.correction.guards`) all consume.

The parameters are ``x (B, 6 P)``: ``P`` pose vectors ``xi_k = (r, t)`` (``docs/CONVENTIONS.md``),
block ``k`` in columns ``6k .. 6k + 5``.  A :class:`Link` is one relative pose ``T_s_t`` between
frames ``s`` and ``t``, the product of the blocks' transforms along its ``chain``, and enters the
energy with both of its directional errors:

``E(x) = sum_l w_l (E_s^t(T_s_t) + E_t^s(inv(T_s_t)))``  (paper, eq. 2-6; the bracket is summed
first, then weighted, then the links are added in order).

* DOC (:func:`pair_problem`): frames ``(prev, cur)``, one block ``xi`` of ``T_prev_cur``, one link
  ``(prev, cur)`` of weight 1: ``E = E_prev^cur(T) + E_cur^prev(inv T)``.
* DOC+ (:func:`triplet_problem`): frames ``(i-2, i-1, i)``, blocks ``(xi_prev, xi_cur)`` of
  ``T_{i-2<-i-1}`` and ``T_{i-1<-i}``; links ``(i-1, i)`` with chain ``(cur,)`` and weight
  ``alpha``, and ``(i-2, i)`` with chain ``(prev, cur)``, i.e. ``T_20 = T_10 T_21``, and weight
  ``1 - alpha``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, TypeVar

from torch import Tensor

from docvo.geometry.se3 import pose_compose, pose_exp, pose_inverse

#: Coordinates of one pose block ``(r, t)``.
POSE_SIZE = 6

_X = TypeVar("_X")


@dataclass(frozen=True)
class Link:
    """One relative pose of the energy and its pair of directional errors.

    Attributes:
        src, tgt: frame indices ``s, t``; the link's pose is ``T_s_t`` (target points into the source).
        chain: pose blocks whose transforms, multiplied left to right, give ``T_s_t``.
        weight: ``w_l`` of the pair ``E_s^t + E_t^s``.
    """

    src: int
    tgt: int
    chain: tuple[int, ...]
    weight: float


@dataclass(frozen=True)
class Warp:
    """One directional error ``E_src^tgt``: frame ``src`` warped into frame ``tgt`` with ``T_src_tgt``,
    which is link ``link``'s pose (``inverse=False``) or its inverse (``inverse=True``)."""

    src: int
    tgt: int
    link: int
    inverse: bool
    weight: float


@dataclass(frozen=True)
class Problem:
    """Structure of a DOC-type energy (see the module docstring).

    Attributes:
        frames: number of frames the energy reads.
        links: the relative poses, in the order their terms are added.
        rate_scales: per pose block, its step size relative to the optimiser's (Adam: rate
            ``scale * lr``; Gauss-Newton/LM: extra Marquardt damping ``1 / scale - 1``).
    """

    frames: int
    links: tuple[Link, ...]
    rate_scales: tuple[float, ...]

    @property
    def poses(self) -> int:
        """Number of pose blocks ``P``."""
        return len(self.rate_scales)

    @property
    def size(self) -> int:
        """Length ``6 P`` of the parameter vector."""
        return POSE_SIZE * self.poses

    @property
    def warps(self) -> tuple[Warp, ...]:
        """The directional errors, link by link: ``(s -> t, T_s_t)``, then ``(t -> s, inv(T_s_t))``."""
        return tuple(
            w
            for j, l in enumerate(self.links)
            for w in (Warp(l.src, l.tgt, j, False, l.weight), Warp(l.tgt, l.src, j, True, l.weight))
        )

    def blocks(self, x: _X) -> list[_X]:
        """The pose blocks ``(B, 6)`` of ``x (B, 6 P)`` (tensor or array)."""
        return [x[:, POSE_SIZE * k : POSE_SIZE * (k + 1)] for k in range(self.poses)]  # type: ignore[index]

    def link_transforms(self, x: Tensor) -> list[Tensor]:
        """``T_s_t (B, 4, 4)`` of every link at ``x (B, 6 P)``."""
        T = [pose_exp(b) for b in self.blocks(x)]
        out = []
        for link in self.links:
            T_st = T[link.chain[0]]
            for k in link.chain[1:]:
                T_st = pose_compose(T_st, T[k])
            out.append(T_st)
        return out

    def warp_transforms(self, x: Tensor) -> list[Tensor]:
        """``T_src_tgt (B, 4, 4)`` of every warp, in the order of :attr:`warps`, at ``x (B, 6 P)``."""
        return [T for T_st in self.link_transforms(x) for T in (T_st, pose_inverse(T_st))]

    def combine(self, losses: Sequence[_X]) -> _X:
        """``sum_l w_l (e_fwd + e_bwd)`` of per-warp errors ``losses[j] (B,)`` in the order of :attr:`warps`."""
        total = None
        for j, link in enumerate(self.links):
            term = link.weight * (losses[2 * j] + losses[2 * j + 1])  # type: ignore[operator]
            total = term if total is None else total + term
        return total  # type: ignore[return-value]


def pair_problem() -> Problem:
    """DOC: frames ``(prev, cur)``, one pose block ``xi`` of ``T_prev_cur``."""
    return Problem(frames=2, links=(Link(0, 1, (0,), 1.0),), rate_scales=(1.0,))


def triplet_problem(alpha: float, prev_rate_scale: float) -> Problem:
    """DOC+: frames ``(i-2, i-1, i)``, pose blocks ``(xi_prev, xi_cur)`` of ``T_{i-2<-i-1}`` and
    ``T_{i-1<-i}``; the consecutive pair has weight ``alpha``, the pair ``(i-2, i)`` ``1 - alpha``,
    and the previous pose moves ``prev_rate_scale`` times as fast (:class:`~docvo.correction.config.DOCConfig`)."""
    return Problem(
        frames=3,
        links=(Link(1, 2, (1,), alpha), Link(0, 2, (0, 1), 1 - alpha)),
        rate_scales=(prev_rate_scale, 1.0),
    )
