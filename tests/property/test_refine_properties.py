"""refine_pair / refine_triplet: never worse than the start, batch-independent, checked inputs."""

import pytest
import torch
from hypothesis import example, given
from hypothesis import strategies as st

from docvo.correction.config import DOCConfig
from docvo.correction.energy import doc_energy, prepare_frame
from docvo.correction.fused.bridge import FusedObjective
from docvo.correction.problem import pair_problem
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, pose_inverse, relative_pose_error
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

H, W = 24, 64


@given(
    st.floats(-6, 0).map(lambda e: 10**e),
    st.integers(1, 5),
    st.integers(0, 1000),
    st.sampled_from([("l1_truncated", "fused"), ("l1", "fused"), ("l1_truncated", "autograd"), ("l1", "autograd"), ("ssim", "autograd")]),
)
@example(10**-0.4, 2, 364, ("l1_truncated", "fused"))  # 2 kept pixels, one exactly at mean + std
@example(10**-0.4, 2, 364, ("l1_truncated", "autograd"))
def test_refined_loss_never_above_initial(scenes, lr, B, seed, loss_backend):
    """For any Adam rate in [1e-6, 1] and batch size, on either backend, the returned pose's energy
    <= the initial one, and the returned pose is finite and is exactly the iterate whose loss is
    reported (recomputed with the same backend: far from the truth only a few pixels may pass the
    masks, and then a pixel exactly at the truncation threshold mean + std can fall either way
    under the two backends' different round-off)."""
    loss, backend = loss_backend
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, B, 2.0, 0.1, seed)
    cfg = DOCConfig(lr=lr, iterations=5, loss=loss, backend=backend)
    res = refine_pair(ip, ic, dp, dc, K, T0, cfg)
    assert torch.isfinite(res.T).all() and torch.isfinite(res.loss).all()
    assert (res.loss <= res.loss_initial).all()
    prev, cur = prepare_frame(ip.expand(B, -1, -1, -1), dp.expand(B, -1, -1, -1), K.expand(B, 3, 3)), prepare_frame(
        ic.expand(B, -1, -1, -1), dc.expand(B, -1, -1, -1), K.expand(B, 3, 3)
    )
    Kb = K.expand(B, 3, 3)
    if backend == "fused":
        again = FusedObjective(pair_problem(), [prev, cur], Kb, cfg.terms).value(res.xi)
    else:
        again = doc_energy(pair_problem(), res.xi, [prev, cur], Kb, cfg.terms)
    assert torch.allclose(again, res.loss, rtol=1e-5, atol=1e-7)


def test_batch_is_independent_problems(scenes):
    """A batch of B problems gives the same poses as B separate calls (float64, so that summation
    order cannot hide a coupling)."""
    ip, ic, dp, dc, K, T_gt = scenes.pair(torch.float64)
    T0 = scenes.perturbed(T_gt, 3, 1.0, 0.05, 0)
    batched = refine_pair(ip, ic, dp, dc, K, T0)
    for b in range(3):
        single = refine_pair(ip, ic, dp, dc, K, T0[b : b + 1])
        assert torch.allclose(single.T[0], batched.T[b], atol=1e-10)
        assert torch.allclose(single.loss_history[:, 0], batched.loss_history[:, b], rtol=1e-10)


def test_history_shapes_and_best_iterate(scenes):
    """History holds N + 1 iterates; the returned loss is the history's minimum."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, 4, 1.0, 0.05, 1)
    res = refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(iterations=7))
    assert res.loss_history.shape == (8, 4) and res.xi_history.shape == (8, 4, 6)
    assert torch.equal(res.loss, res.loss_history.min(0).values)
    assert torch.equal(res.loss_initial, res.loss_history[0])


def test_refine_pair_reduces_pose_error(scenes):
    """From 1 deg / 5 cm, DOC with default settings reduces both rotation and translation error."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, 8, 1.0, 0.05, 2)
    res = refine_pair(ip, ic, dp, dc, K, T0)
    r0, t0 = relative_pose_error(T0, T_gt)
    r1, t1 = relative_pose_error(res.T, T_gt)
    assert (r1 < r0).float().mean() >= 0.75 and r1.median() < 0.5 * r0.median()
    assert t1.median() < t0.median()


def test_refine_triplet_improves_current_and_moves_previous_less(scenes):
    """DOC+: the current pose is corrected; the previous one (10x smaller rate) moves much less."""
    K = default_intrinsics(H, W)
    planes = two_planes(seed=4, near=2.0, far=5.0)
    poses = [pose_exp(scenes.xi_gt * i) for i in range(3)]
    frames = [render_planes(planes, T, K, H, W) for T in poses]
    img = [f[0][None].float() for f in frames]
    dep = [f[1][None].float() for f in frames]
    T10 = (pose_inverse(poses[0]) @ poses[1]).float()[None].expand(6, 4, 4)
    T21_gt = (pose_inverse(poses[1]) @ poses[2]).float()
    T21 = scenes.perturbed(T21_gt, 6, 1.0, 0.05, 3)
    res = refine_triplet(*img, *dep, K.float(), T10, T21)
    r0, _ = relative_pose_error(T21, T21_gt)
    r1, _ = relative_pose_error(res.T_cur, T21_gt)
    assert r1.median() < 0.5 * r0.median()
    moved_prev = relative_pose_error(res.T_prev, T10)[0]
    moved_cur = relative_pose_error(res.T_cur, T21)[0]
    assert moved_prev.median() < 0.5 * moved_cur.median()


def test_all_invalid_pixels_fall_back_to_initial_pose(scenes):
    """With no valid pixel the energy is flat: the initial pose is returned, flagged as fallback."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, 2, 1.0, 0.05, 4)
    res = refine_pair(ip, ic, torch.zeros_like(dp), torch.zeros_like(dc), K, T0)
    assert res.fell_back.all() and torch.equal(res.T, T0)


BAD_INPUTS = [
    ("image_prev", lambda a: a.update(image_prev=a["image_prev"][0]), "dimensions"),
    ("image_prev", lambda a: a.update(image_prev=a["image_prev"].to(torch.int32)), "floating-point"),
    ("image_cur", lambda a: a["image_cur"].__setitem__((0, 0, 0, 0), float("nan")), "non-finite"),
    ("depth_prev", lambda a: a.update(depth_prev=-a["depth_prev"]), "depth must be >= 0"),
    ("depth_cur", lambda a: a.update(depth_cur=a["depth_cur"][..., :-1]), "(H, W)"),
    ("K", lambda a: a.update(K=a["K"] * torch.tensor([[-1.0, 1, 1], [1, 1, 1], [1, 1, 1]])), "focal"),
    ("K", lambda a: a.update(K=a["K"][:2]), "(3, 3)"),
    ("T_prev_cur", lambda a: a.update(T_prev_cur=a["T_prev_cur"] * 2), "T_prev_cur"),
    ("T_prev_cur", lambda a: a.update(T_prev_cur=torch.eye(4, dtype=torch.float64)[None]), "dtype"),
    ("explain_cur", lambda a: a.update(explain_cur=torch.full_like(a["depth_cur"], 2.0)), "[0, 1]"),
]


@pytest.mark.parametrize("name,corrupt,message", BAD_INPUTS, ids=[f"{b[0]}-{b[2]}" for b in BAD_INPUTS])
def test_bad_input_names_the_argument(scenes, name, corrupt, message):
    """Each malformed argument raises a ValueError/TypeError naming it and what was expected."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    args = dict(image_prev=ip.clone(), image_cur=ic.clone(), depth_prev=dp.clone(), depth_cur=dc.clone(), K=K.clone(), T_prev_cur=T_gt[None].clone())
    corrupt(args)
    with pytest.raises((ValueError, TypeError)) as err:
        refine_pair(**args)
    assert name in str(err.value) and message in str(err.value)


@pytest.mark.parametrize("field,value", [("iterations", -1), ("lr", 0.0), ("lr", float("nan")), ("alpha", 1.5), ("loss", "l2"), ("occlusion_form", "x")])
def test_bad_config_is_rejected(field, value):
    """DOCConfig rejects invalid settings at construction, naming the field."""
    with pytest.raises(ValueError, match=field):
        DOCConfig(**{field: value})
