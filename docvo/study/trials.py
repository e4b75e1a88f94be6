"""Run a perturbation table through the correction, batched, and record every iterate's error.

One call corrects all rows of a table for one problem in chunks of ``chunk`` hypotheses (one tensor
each, the images broadcast without copies), not in a Python loop over trials.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import torch
from tqdm.auto import tqdm

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, relative_pose_error
from docvo.study.perturbations import PerturbationTable
from docvo.study.problems import PairProblem, TripletProblem


@dataclass
class TrialRecord:
    """Outcome of one table on one problem under one configuration (``n`` rows, ``N`` iterations).

    ``rot_err_deg``/``trans_err_m``/``loss`` are ``(N + 1, n)`` per iterate (iterate 0 = start);
    ``final_*`` are the errors of the *returned* pose (best iterate by loss).
    """

    label: str
    problem: str
    method: str
    config: DOCConfig
    table: PerturbationTable
    rot_err_deg: np.ndarray
    trans_err_m: np.ndarray
    loss: np.ndarray
    final_rot_deg: np.ndarray
    final_trans_m: np.ndarray
    best_iteration: np.ndarray
    fell_back: np.ndarray
    nonfinite: np.ndarray
    seconds: float
    scene: str = ""
    seed: int = 0

    @property
    def cell(self) -> str:
        """The (scene, seed) cell it belongs to, e.g. ``street-seed3`` (set by the campaign)."""
        return f"{self.scene}-seed{self.seed}"

    @property
    def init_rot_deg(self) -> np.ndarray:
        return self.rot_err_deg[0]

    @property
    def init_trans_m(self) -> np.ndarray:
        return self.trans_err_m[0]


def _errors_of_history(xi_history: torch.Tensor, T_gt: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    r, t = relative_pose_error(pose_exp(xi_history.double()), T_gt.double())
    return np.degrees(r.numpy()), t.numpy()


def run_trials(
    problem: PairProblem | TripletProblem,
    table: PerturbationTable,
    config: DOCConfig = DOCConfig(),
    label: str = "",
    chunk: int = 256,
) -> TrialRecord:
    """Correct ``T_gt @ exp(delta)`` for every row of ``table``.

    For a :class:`TripletProblem` (DOC+) the previous pose starts at its truth (as if refined at the
    previous frame) and the table perturbs the current one; errors are those of the current pose.
    """
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    triplet = isinstance(problem, TripletProblem)
    T_gt = problem.T_prev_cur_gt if triplet else problem.T_gt
    T_init = table.apply(T_gt.double()).float()
    parts = []
    t0 = time.perf_counter()
    for s in range(0, len(table), chunk):
        T0 = T_init[s : s + chunk]
        if triplet:
            T_prev = problem.T_pp_prev_gt[None].expand(len(T0), 4, 4)
            res = refine_triplet(*problem.images, *problem.depths, problem.K, T_prev, T0, config, *problem.explains)
            xi_hist, T_final = res.xi_history[..., 6:], res.T_cur
        else:
            res = refine_pair(
                problem.image_prev, problem.image_cur, problem.depth_prev, problem.depth_cur, problem.K, T0, config,
                problem.explain_prev, problem.explain_cur,
            )
            xi_hist, T_final = res.xi_history, res.T
        rot, trans = _errors_of_history(xi_hist, T_gt)
        fr, ft = relative_pose_error(T_final.double(), T_gt.double())
        parts.append((rot, trans, res.loss_history.numpy(), np.degrees(fr.numpy()), ft.numpy(), res.best_iteration.numpy(), res.fell_back.numpy(), res.nonfinite.numpy()))
    seconds = time.perf_counter() - t0
    cat = [np.concatenate([p[k] for p in parts], axis=-1) for k in range(8)]
    return TrialRecord(
        label=label or ("doc+" if triplet else "doc"),
        problem=problem.name,
        method="doc+" if triplet else "doc",
        config=config,
        table=table,
        rot_err_deg=cat[0],
        trans_err_m=cat[1],
        loss=cat[2],
        final_rot_deg=cat[3],
        final_trans_m=cat[4],
        best_iteration=cat[5],
        fell_back=cat[6],
        nonfinite=cat[7],
        seconds=seconds,
    )


def run_configurations(
    pairs: list[PairProblem],
    table: PerturbationTable,
    configs: dict[str, tuple[str, DOCConfig]],
    progress: bool = True,
    triplets: list[TripletProblem] | None = None,
) -> list[TrialRecord]:
    """``table`` under every labelled configuration ``label -> (method, config)`` on every problem:
    the pair ``pairs[i]`` for ``doc``, the triplet ``triplets[i]`` for ``doc+``; configuration-major order."""
    records = []
    jobs = [(label, method, cfg, i) for label, (method, cfg) in configs.items() for i in range(len(pairs))]
    for label, method, cfg, i in tqdm(jobs, desc="trials", unit="config", disable=None if progress else True):
        problem = triplets[i] if method == "doc+" else pairs[i]
        records.append(run_trials(problem, table, cfg, label=label))
    return records


def tag_cell(records: list[TrialRecord], scene: str, seed: int) -> list[TrialRecord]:
    """``records`` marked with the (scene, seed) cell they were computed in."""
    return [replace(r, scene=scene, seed=seed) for r in records]


def energy_minimum(problem: PairProblem | TripletProblem, config: DOCConfig = DOCConfig(), iterations: int = 300) -> tuple[float, float]:
    """Where the energy's own minimum lies: rotation (deg) and translation (m) error of the pose that
    Adam reaches from the *true* pose in ``iterations`` steps at a fifth of the configured rate.

    A success threshold below this offset would count the energy's bias (depth noise, resolution,
    interpolation) as the optimiser's failure.
    """
    table = PerturbationTable(np.array(["rotation"]), np.zeros(1), np.zeros(1), np.zeros((1, 6)), seed=0)
    cfg = replace(config, iterations=iterations, lr=config.lr / 5, lr_translation=None if config.lr_translation is None else config.lr_translation / 5)
    rec = run_trials(problem, table, cfg)
    return float(rec.final_rot_deg[0]), float(rec.final_trans_m[0])
