"""docvo.correction.guards: the best iterate is the earliest of least energy, and a best iterate that
moved the scene out of view is refused in favour of the start."""

import torch

from docvo.correction.energy import prepare_frame
from docvo.correction.guards import MIN_OVERLAP_RATIO, best_iterate, overlap, refuse_lost_overlap
from docvo.correction.problem import pair_problem
from docvo.synthetic.planes import default_intrinsics


def test_best_iterate_is_the_earliest_minimum():
    """Ties keep the earlier row (the start wins a tie); inf rows are never chosen over finite ones."""
    losses = torch.tensor([[1.0, float("inf")], [0.5, 2.0], [0.5, 3.0]])
    params = torch.arange(12.0).reshape(3, 2, 2)
    tr = best_iterate(losses, params, torch.tensor([False, True]))
    assert tr.best_iteration.tolist() == [1, 1]
    assert torch.equal(tr.best_params, torch.stack([params[1, 0], params[1, 1]]))


def _frames(B: int):
    H, W = 12, 16
    K = default_intrinsics(H, W)[None].expand(B, 3, 3)
    depth = torch.full((B, 1, H, W), 4.0, dtype=torch.float64)
    image = torch.rand(B, 3, H, W, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    return [prepare_frame(image, depth, K), prepare_frame(image, depth, K)]


def test_lost_overlap_returns_the_start():
    """Problem 0's best iterate keeps its overlap; problem 1's moves every point out of view: only
    problem 1 falls back to iteration 0 (its start)."""
    frames = _frames(2)
    x0 = torch.zeros(2, 6, dtype=torch.float64)
    moved = torch.tensor([[0.0, 0.0, 0.0, 0.01, 0.0, 0.0], [0.0, 0.0, 0.0, 50.0, 0.0, 0.0]], dtype=torch.float64)
    start = overlap(frames, pair_problem(), x0)
    assert (overlap(frames, pair_problem(), moved) < MIN_OVERLAP_RATIO * start).tolist() == [False, True]
    tr = best_iterate(torch.tensor([[1.0, 1.0], [0.5, 0.0]], dtype=torch.float64), torch.stack([x0, moved]), torch.zeros(2, dtype=torch.bool))
    out = refuse_lost_overlap(tr, x0, frames, pair_problem())
    assert out.best_iteration.tolist() == [1, 0]
    assert torch.equal(out.best_params[0], moved[0]) and torch.equal(out.best_params[1], x0[1])
