"""Divergence: extreme initial perturbations and learning rates, for every optimiser and backend.

Properties (hypothesis over the perturbation size and the learning rate):

* the correction returns a finite, rigid pose whose energy, recomputed at the returned pose, is the
  reported one and is no higher than the energy at the start;
* the result is flagged consistently: ``fell_back`` exactly when the initial pose is returned (and
  then it is the caller's matrix, bit for bit), ``nonfinite`` whenever an iterate had a non-finite
  energy;
* the pipeline never writes a NaN pose, even with absurd rates or a correction that misbehaves.

A known gap is recorded as a strict xfail: the energy is a mean over valid pixels, so a pose that
moves every point out of view has energy 0, and a huge step "improves" on any start without a flag.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp
from docvo.vo.pipeline import run_sequence
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.pose_sources import NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise
from docvo.data.trajectory_files import read_kitti
from docvo.vo.outputs import TrajectoryCheckpoint
from docvo.geometry.warp import inverse_warp
from docvo.synthetic.planes import sliding_plane_frames

(I0, I1, I2), (D0, D1, D2), K, T = sliding_plane_frames()
#: examples per property; DOCVO_FUZZ_SCALE=10 for a deeper run (as the loader fuzzing)
SCALE = int(os.environ.get("DOCVO_FUZZ_SCALE", "1"))
COMBOS = [(o, b) for o in ("adam", "gauss-newton", "levenberg-marquardt") for b in ("fused", "autograd")]

# Perturbation: a direction (unit 6-vector) and a size spanning 1e-4 .. 1e2 (radians / metres,
# rotation part wrapped by the exponential); learning rates 1e-6 .. 1e6.
directions = st.lists(st.floats(-1, 1, allow_nan=False), min_size=6, max_size=6).filter(lambda v: sum(x * x for x in v) > 1e-3)
sizes = st.floats(-4, 2).map(lambda e: 10.0**e)
rates = st.floats(-6, 6).map(lambda e: 10.0**e)


def perturbed(direction: list[float], size: float) -> torch.Tensor:
    """``T`` perturbed by ``exp(size * direction / |direction|)`` (left), float32 ``(1, 4, 4)``."""
    d = torch.tensor(direction, dtype=torch.float64)
    xi = size * d / d.norm()
    return (pose_exp(xi[None]) @ T.double()).float()


def energy_at(Tq: torch.Tensor, config: DOCConfig) -> torch.Tensor:
    """The pair energy at ``Tq`` with ``config``'s backend and terms (0 iterations: the start's energy)."""
    return refine_pair(I0, I1, D0, D1, K, Tq, DOCConfig(**{**config.to_dict(), "iterations": 0})).loss_initial


def assert_well_behaved(r, T0: torch.Tensor, config: DOCConfig) -> None:
    assert torch.isfinite(r.T).all()
    R = r.T[0, :3, :3].double()
    assert torch.allclose(R @ R.T, torch.eye(3, dtype=torch.float64), atol=1e-4) and float(torch.det(R)) > 0
    assert torch.isfinite(r.loss).all() and torch.isfinite(r.loss_initial).all()
    assert float(r.loss) <= float(r.loss_initial)
    recomputed = energy_at(r.T, config)
    assert float(recomputed) == pytest.approx(float(r.loss), rel=1e-3, abs=1e-6)
    assert bool(r.fell_back) == bool(r.best_iteration == 0)
    if bool(r.fell_back):
        assert torch.equal(r.T, T0)
    if not torch.isfinite(r.loss_history).all():
        assert bool(r.nonfinite)


@pytest.mark.parametrize("optimizer,backend", COMBOS)
@settings(max_examples=12 * SCALE)
@given(direction=directions, size=sizes, lr=rates)
def test_pair_result_is_finite_no_worse_and_flagged(optimizer, backend, direction, size, lr) -> None:
    """refine_pair under any perturbation (up to 100 m / rad) and rate (up to 1e6): finite rigid pose,
    energy no higher than the start (recomputed), flags consistent."""
    T0 = perturbed(direction, size)
    config = DOCConfig(iterations=4, optimizer=optimizer, backend=backend, lr=lr, lm_lambda0=min(lr, 1e3))
    r = refine_pair(I0, I1, D0, D1, K, T0, config)
    assert_well_behaved(r, T0, config)


@pytest.mark.parametrize("optimizer", ["adam", "gauss-newton", "levenberg-marquardt"])
@settings(max_examples=8 * SCALE)
@given(direction=directions, size=sizes, lr=rates)
def test_triplet_result_is_finite_no_worse_and_flagged(optimizer, direction, size, lr) -> None:
    """refine_triplet likewise: both poses finite, energy no higher than the start, fell_back exactly
    when both initial matrices come back unchanged."""
    T0 = perturbed(direction, size)
    config = DOCConfig(iterations=3, optimizer=optimizer, lr=lr, prev_lr_scale=0.1)
    r = refine_triplet(I0, I1, I2, D0, D1, D2, K, T, T0, config)
    assert torch.isfinite(r.T_prev).all() and torch.isfinite(r.T_cur).all()
    assert torch.isfinite(r.loss).all() and float(r.loss) <= float(r.loss_initial)
    assert bool(r.fell_back) == bool(r.best_iteration == 0)
    if bool(r.fell_back):
        assert torch.equal(r.T_prev, T) and torch.equal(r.T_cur, T0)


def _visible_fraction(Tq: torch.Tensor) -> float:
    """Fraction of the current frame's pixels that land inside the previous image under ``Tq``."""
    _, valid = inverse_warp(I0, D1, Tq, K)
    return float(valid.float().mean())


@pytest.mark.parametrize("lr", [1.0, 100.0])
def test_a_pose_that_loses_all_overlap_is_not_returned_unflagged(lr: float) -> None:
    """If the start sees the scene, the returned pose sees it too, or the result says it fell back
    (the energy is a mean over valid pixels, so a step out of view scores 0: docvo.correction.refine refuses
    a best iterate that keeps under MIN_OVERLAP_RATIO of the starting overlap)."""
    config = DOCConfig(iterations=5, lr=lr)
    assert _visible_fraction(T) > 0.5
    r = refine_pair(I0, I1, D0, D1, K, T, config)
    assert bool(r.fell_back) or _visible_fraction(r.T) > 0


@pytest.mark.parametrize("method", ["doc", "doc+"])
def test_pipeline_never_writes_a_nan_pose_with_absurd_rates(method, tiny_corridor, tmp_path) -> None:
    """With rate 1e6 and large initial noise, every pose of the run and of its trajectory file is finite."""
    init = NoisyGroundTruthPoses(tiny_corridor.poses, PoseNoise(0.5, 20.0, 2.0), seed=1)
    checkpoint = TrajectoryCheckpoint(tmp_path, method, tiny_corridor.meta)
    r = run_sequence(tiny_corridor, method, GroundTruthDepth(tiny_corridor), init, DOCConfig(iterations=3, lr=1e6),
                     checkpoint=checkpoint, progress=False)
    assert np.isfinite(r.poses).all()
    assert np.isfinite(read_kitti(checkpoint.kitti)).all()


@pytest.mark.parametrize("method", ["doc", "doc+"])
def test_pipeline_stops_naming_the_method_when_the_correction_returns_nan(method, monkeypatch, tiny_corridor) -> None:
    """Guard: if the correction ever returned a non-finite pose vector (unflagged: a bug, since its
    own guards fall back), the run stops with a MethodError naming the method and the frame, as for
    any method of the interface, and the poses before it are checkpointed, all finite."""
    import docvo.correction.doc_methods as builtin
    from docvo.correction.method_interface import MethodError

    def breaking(real, fields):
        def broken(*args, **kwargs):
            r = real(*args, **kwargs)
            for name in fields:
                setattr(r, name, torch.full_like(getattr(r, name), math.nan))
            r.fell_back = torch.zeros_like(r.fell_back)
            return r

        return broken

    monkeypatch.setattr(builtin, "refine_pair", breaking(builtin.refine_pair, ["xi"]))
    monkeypatch.setattr(builtin, "refine_triplet", breaking(builtin.refine_triplet, ["xi_cur"]))
    init = NoisyGroundTruthPoses(tiny_corridor.poses, PoseNoise(), seed=0)
    saved = []
    with pytest.raises(MethodError, match=re.escape(f"method '{method}' returned a non-finite or non-rigid pose at frame 1")):
        run_sequence(tiny_corridor, method, GroundTruthDepth(tiny_corridor), init, DOCConfig(iterations=1),
                     progress=False, checkpoint=saved.append)
    assert saved and np.isfinite(saved[-1]).all()
