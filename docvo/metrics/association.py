"""Pairing the poses of two timestamped trajectories (TUM files) by nearest timestamp.

The rule is evo's ``evo.core.sync.associate_trajectories`` with its default ``nearest_time``
method, so that ``docvo eval`` and ``evo_ape`` / ``evo_rpe`` evaluate the same pairs:

* the shorter trajectory (fewer poses; the estimate when both are as long) is walked in its own
  order, so none of its poses is lost to a match of another;
* each of its stamps takes the nearest stamp of the longer trajectory, after ``offset`` seconds
  are added to the estimate's stamps, if that is at most ``max_diff`` seconds away (on a tie the
  earlier stamp);
* as in evo, one pose of the longer trajectory may serve two stamps of the shorter one when
  ``max_diff`` exceeds half its spacing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from docvo.errors import DataFormatError

DEFAULT_MAX_DIFF_S = 0.01  # evo's default: TUM RGB-D ground truth runs at 100 Hz


class AssociationError(DataFormatError):
    """No pair of stamps of two trajectory files lies within the allowed difference."""


def _check_stamps(stamps: ArrayLike, name: str) -> NDArray[np.float64]:
    s = np.asarray(stamps, dtype=np.float64)
    if s.ndim != 1 or s.size == 0:
        raise ValueError(f"{name} timestamps must be a non-empty 1-D array, got shape {s.shape}")
    if not np.isfinite(s).all():
        raise ValueError(f"{name} timestamps contain non-finite values")
    return s


def nearest_within(queries: NDArray[np.float64], stamps: NDArray[np.float64], max_diff: float) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Indices ``(i, j)``: ``queries[i]`` is matched to ``stamps[j]``, its nearest within ``max_diff``."""
    if np.all(np.diff(stamps) >= 0):
        upper = np.minimum(np.searchsorted(stamps, queries, side="right"), stamps.size - 1)
        lower = np.maximum(upper - 1, 0)
        d_upper = stamps[upper] - queries
        d_lower = np.where(upper > 0, queries - stamps[lower], np.inf)
        # The earlier stamp wins a tie; past the last stamp d_upper is negative and the last one wins.
        take_upper = (d_upper <= max_diff) & (d_upper < d_lower)
        take_lower = ~take_upper & (d_lower <= max_diff) & (d_lower <= d_upper)
        best = np.where(take_upper, upper, lower)
        in_range = (queries >= stamps[0] - max_diff) & (queries <= stamps[-1] + max_diff)
        keep = in_range & (take_upper | take_lower)
    else:  # unsorted stamps: the nearest by full search (argmin takes the first of equals)
        diffs = np.abs(stamps[None, :] - queries[:, None])
        best = np.argmin(diffs, axis=1)
        keep = diffs[np.arange(queries.size), best] <= max_diff
    return np.flatnonzero(keep), best[keep]


def associate_timestamps(
    stamps_ref: ArrayLike,
    stamps_est: ArrayLike,
    max_diff: float = DEFAULT_MAX_DIFF_S,
    offset: float = 0.0,
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Index arrays ``(i_ref, i_est)`` of the associated poses, in the shorter trajectory's order.

    Args:
        stamps_ref: ``(N,)`` seconds, the reference (ground truth).
        stamps_est: ``(M,)`` seconds, the estimate.
        max_diff: largest allowed ``|t_ref - (t_est + offset)|`` in seconds.
        offset: seconds added to the estimate's stamps before matching (evo's ``--t_offset``).

    Raises:
        AssociationError: when no pair is within ``max_diff``, naming both ranges.
    """
    ref = _check_stamps(stamps_ref, "reference")
    est = _check_stamps(stamps_est, "estimate")
    if not (np.isfinite(max_diff) and max_diff >= 0):
        raise ValueError(f"max_diff must be a finite number >= 0, got {max_diff}")
    if not np.isfinite(offset):
        raise ValueError(f"offset must be finite, got {offset}")
    # The offset moves the longer trajectory's stamps, as in evo, so that both agree to the last bit.
    if est.size <= ref.size:
        i_est, i_ref = nearest_within(est, ref - offset, max_diff)
    else:
        i_ref, i_est = nearest_within(ref, est + offset, max_diff)
    if i_ref.size == 0:
        raise AssociationError(
            f"no timestamps within {max_diff:g} s: reference {ref.min():.6f}..{ref.max():.6f} s, "
            f"estimate {est.min():.6f}..{est.max():.6f} s with offset {offset:g} s")
    return i_ref, i_est
