"""Pipeline: chaining, DOC/DOC+ against the noisy initialisation, fallbacks, checkpoints, working
resolution, error maps, bit-identical reruns."""

import numpy as np
import pytest

from docvo.correction.config import DOCConfig
from docvo.data.resize import ResizedSequence
from docvo.data.trajectory_files import read_kitti, read_tum
from docvo.geometry.trajectory import chain_poses, rebase_to_first
from docvo.metrics.trajectory import ate_rmse, frame_to_frame_errors
from docvo.vo.depth_sources import GroundTruthDepth, NoisyGroundTruthDepth
from docvo.vo.outputs import TrajectoryCheckpoint, trajectory_paths
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NetworkPoses, NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise

EXACT = PoseNoise(scale_bias=0.0, rotation_deg=0.0, translation_m=0.0)


def test_none_with_exact_init_reproduces_ground_truth(corridor):
    r = run_sequence(corridor, "none", None, NoisyGroundTruthPoses(corridor.poses, EXACT), progress=False)
    np.testing.assert_allclose(r.poses, rebase_to_first(corridor.poses), atol=1e-12)
    np.testing.assert_array_equal(r.poses[0], np.eye(4))


@pytest.mark.parametrize("method", ["doc", "doc+"])
def test_correction_reduces_error_of_noisy_init(corridor, method):
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    depth = GroundTruthDepth(corridor)
    base = run_sequence(corridor, "none", depth, init, progress=False)
    r = run_sequence(corridor, method, depth, init, DOCConfig(), progress=False)
    gt = corridor.poses
    assert ate_rmse(gt, r.poses) < 0.6 * ate_rmse(gt, base.poses)
    assert frame_to_frame_errors(gt, r.poses)[0].mean() < 0.8 * frame_to_frame_errors(gt, base.poses)[0].mean()
    assert np.all(r.loss_final <= r.loss_initial)
    # The trajectory is the chain of the kept relative poses (DOC+ re-refined ones included).
    np.testing.assert_allclose(r.poses, chain_poses(r.relative), atol=1e-9)


def test_doc_plus_rerefines_previous_pose(corridor):
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    depth = GroundTruthDepth(corridor)
    doc = run_sequence(corridor, "doc", depth, init, progress=False, n_frames=3)
    plus = run_sequence(corridor, "doc+", depth, init, progress=False, n_frames=3)
    np.testing.assert_allclose(plus.relative_initial, doc.relative_initial)
    # Frame 1 is refined by DOC in both, then DOC+ moves it again with the triplet at frame 2.
    assert not np.allclose(plus.relative[0], doc.relative[0], atol=1e-7)


class ZeroDepth(GroundTruthDepth):
    def depth(self, i, image=None):
        return np.zeros_like(super().depth(i))


@pytest.mark.parametrize("method", ["doc", "doc+"])
def test_no_nan_poses_without_valid_pixels(corridor, method):
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    r = run_sequence(corridor, method, ZeroDepth(corridor), init, n_frames=5, progress=False)
    assert np.isfinite(r.poses).all()
    assert r.fell_back.all()
    np.testing.assert_allclose(r.relative, r.relative_initial)


class FailingDepth(GroundTruthDepth):
    def depth(self, i, image=None):
        if i == 6:
            raise RuntimeError("simulated crash")
        return super().depth(i)


@pytest.mark.parametrize("method", ["none", "doc", "doc+"])
def test_interrupted_run_keeps_its_trajectory(corridor, tmp_path, method):
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    seen = []
    ckpt = TrajectoryCheckpoint(tmp_path, method, {"fps": 10.0})

    def checkpoint(poses):
        seen.append(len(poses))
        ckpt(poses)

    depth, source = FailingDepth(corridor), init
    if method == "none":  # no depth is read: a pose network dies at frame 6 instead
        calls = []

        def network(image_prev, image_cur):
            calls.append(1)
            if len(calls) == 6:
                raise RuntimeError("simulated crash")
            return init.relative_pose(len(calls))

        source = NetworkPoses(network)
    with pytest.raises(RuntimeError, match="simulated crash"):
        run_sequence(corridor, method, depth, source, checkpoint=checkpoint, checkpoint_every=2, progress=False)
    kitti, tum = trajectory_paths(tmp_path, method)
    poses = read_kitti(kitti)
    assert len(poses) == 6 == seen[-1]  # frames 0..5 done before frame 6 failed
    assert np.isfinite(poses).all()
    stamps, _ = read_tum(tum)
    np.testing.assert_allclose(stamps, np.arange(6) / 10.0)
    assert seen[:2] == [3, 5]  # rewrites every 2 frames while running


def test_working_resolution(corridor):
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    r = run_sequence(corridor, "doc", GroundTruthDepth(corridor), init, working_size=(48, 16), n_frames=4,
                     sample_frames=[2], progress=False)
    assert r.size == (48, 16)
    np.testing.assert_allclose(r.K, ResizedSequence(corridor, (48, 16)).K)
    assert r.K[0, 0] == pytest.approx(corridor.K[0, 0] / 2)
    assert r.samples[0].error_before.shape == (16, 48)


def test_error_maps_improve(corridor):
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(rotation_deg=0.5), seed=1)
    r = run_sequence(corridor, "doc", GroundTruthDepth(corridor), init, sample_frames=[3, 7], progress=False)
    assert [m.frame for m in r.samples] == [3, 7]
    for m in r.samples:
        assert m.loss_after <= m.loss_before
        assert m.warped_before.shape == (32, 96, 3)


def test_bad_arguments(corridor):
    init = NoisyGroundTruthPoses(corridor.poses)
    with pytest.raises(ValueError, match="unknown method"):
        run_sequence(corridor, "dso", None, init)
    with pytest.raises(ValueError, match="needs a depth source"):
        run_sequence(corridor, "doc", None, init)
    with pytest.raises(ValueError, match="frames"):
        run_sequence(corridor, "none", None, init, n_frames=100)


def test_runs_are_bit_identical(corridor):
    def run():
        init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=5)
        return run_sequence(corridor, "doc+", NoisyGroundTruthDepth(corridor, seed=5), init, n_frames=6, progress=False).poses

    np.testing.assert_array_equal(run(), run())




class _Oracle:
    """A pair method returning the true relative pose (it reads the test's ground truth)."""

    name, kind = "oracle", "pair"

    def __init__(self, poses):
        self.rel = [np.linalg.inv(a) @ b for a, b in zip(poses[:-1], poses[1:])]
        self.calls = 0

    def __call__(self, p):
        import torch

        from docvo.correction.method_interface import MethodResult

        self.calls += 1
        return MethodResult(T=torch.as_tensor(self.rel[self.calls - 1], dtype=p.T_init.dtype)[None])


class _Breaks:
    """Returns a scaled rotation (non-rigid) from frame 3 on."""

    name, kind = "breaks", "pair"

    def __init__(self):
        self.calls = 0

    def __call__(self, p):
        from docvo.correction.method_interface import MethodResult

        self.calls += 1
        T = p.T_init.clone()
        if self.calls >= 3:
            T[:, :3, :3] *= 2
        return MethodResult(T=T)


def test_a_method_object_runs_a_sequence(corridor):
    """A method of the interface (here an oracle) runs like a built-in: its poses chain into the
    trajectory and the run is labelled with its name; DOC's own spec goes through the registry too."""
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    depth = GroundTruthDepth(corridor)
    oracle = _Oracle(corridor.poses)
    r = run_sequence(corridor, oracle, depth, init, progress=False)
    assert r.method == "oracle" and oracle.calls == len(corridor) - 1
    np.testing.assert_allclose(r.poses, rebase_to_first(corridor.poses), atol=1e-5)
    gn = run_sequence(corridor, "gauss-newton", depth, init, DOCConfig(iterations=2), progress=False, n_frames=3)
    assert gn.method == "gauss-newton" and np.isfinite(gn.poses).all()


def test_a_broken_method_stops_the_run_naming_it_and_the_frame(corridor, tmp_path):
    """A non-rigid pose at frame 3 is a MethodError naming the method and the frame; the poses of
    frames 0-2 are checkpointed."""
    from docvo.correction.method_interface import MethodError

    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    saved = []
    with pytest.raises(MethodError, match="'breaks' returned a non-finite or non-rigid pose at frame 3"):
        run_sequence(corridor, _Breaks(), GroundTruthDepth(corridor), init, progress=False, checkpoint=saved.append)
    assert len(saved[-1]) == 3


class _Triplet:
    """A triplet method outside the core: DOC+'s correction behind a plain object, with or without
    a ``first_pair`` method for the sequence's first pair."""

    name, kind = "my-triplet", "triplet"

    def __init__(self, first_pair):
        from docvo.correction.doc_methods import DOCPlusMethod

        self._inner = DOCPlusMethod()
        if first_pair:
            self.first_pair = self._inner.first_pair

    def __call__(self, p):
        return self._inner(p)


def test_a_triplet_method_runs_like_doc_plus(corridor):
    """DOC+ has no private path: a triplet method that does what DOC+ does, with DOC for the first
    pair, gives DOC+'s trajectory bit for bit; without ``first_pair`` frame 1 keeps its initial pose
    (reported as kept) and the triplets start from it."""
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    depth = GroundTruthDepth(corridor)
    plus = run_sequence(corridor, "doc+", depth, init, progress=False, n_frames=5)
    same = run_sequence(corridor, _Triplet(first_pair=True), depth, init, progress=False, n_frames=5)
    np.testing.assert_array_equal(same.poses, plus.poses)
    np.testing.assert_array_equal(same.loss_final, plus.loss_final)
    bare = run_sequence(corridor, _Triplet(first_pair=False), depth, init, progress=False, n_frames=5)
    assert bare.fell_back[0] and np.isnan(bare.loss_initial[0]) and not bare.fell_back[1:].any()
    assert not np.array_equal(bare.poses, plus.poses)
    assert np.isfinite(bare.loss_final[1:]).all() and (bare.loss_final[1:] <= bare.loss_initial[1:]).all()


class _FallsBack:
    """Reports a fall-back on every frame but returns a different (rigid, float32) pose."""

    name, kind = "falls-back", "pair"

    def __call__(self, p):
        import torch

        from docvo.correction.method_interface import MethodResult
        from docvo.geometry.se3 import pose_exp

        nudge = pose_exp(torch.tensor([[0.01, 0.0, 0.0, 0.05, 0.0, 0.0]]))
        return MethodResult(T=p.T_init @ nudge, fell_back=torch.ones(1, dtype=torch.bool))


class _SlightlyScaled:
    """Returns its start with the rotation block scaled by 1 + 3e-4: over the one tolerance (1e-4),
    under the 1e-3 the method interface used to allow."""

    name, kind = "slightly-scaled", "pair"

    def __call__(self, p):
        from docvo.correction.method_interface import MethodResult

        T = p.T_init.double().clone()
        T[:, :3, :3] *= 1 + 3e-4
        return MethodResult(T=T)


@pytest.mark.parametrize("method", [_FallsBack(), "doc+"])
def test_on_fall_back_the_run_keeps_the_callers_matrix_bit_for_bit(corridor, method):
    """Where a method falls back, the run's relative pose is the pose source's float64 matrix itself
    (not the float32 copy the method was given, nor what the method returned), and the trajectory
    is its chain."""
    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    depth = ZeroDepth(corridor) if method == "doc+" else GroundTruthDepth(corridor)
    r = run_sequence(corridor, method, depth, init, n_frames=5, progress=False)
    assert r.fell_back.all()
    assert np.array_equal(r.relative, r.relative_initial)
    assert np.array_equal(r.relative_initial, np.stack([init.relative_pose(i) for i in range(1, 5)]))
    assert np.array_equal(r.poses, chain_poses(r.relative_initial))


def test_a_pose_over_the_one_rigidity_tolerance_is_refused(corridor):
    """A plug-in's pose is checked by the same rule and tolerance as every other pose."""
    from docvo.correction.method_interface import MethodError

    init = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=0)
    with pytest.raises(MethodError, match="'slightly-scaled' returned a non-finite or non-rigid pose at frame 1"):
        run_sequence(corridor, _SlightlyScaled(), GroundTruthDepth(corridor), init, n_frames=3, progress=False)
