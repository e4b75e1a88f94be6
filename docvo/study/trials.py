"""Run a perturbation table through the correction, batched, and record every iterate's error.

One call corrects all rows of a table for one problem in chunks of ``chunk`` hypotheses (one tensor
each, the images broadcast without copies), not in a Python loop over trials.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from docvo.correction.config import DOCConfig
from docvo.correction.doc_methods import DOCMethod, DOCPlusMethod
from docvo.correction.method_interface import MethodError, PoseCorrectionMethod, call_method, check_method, keep_initial
from docvo.geometry.se3 import relative_pose_error
from docvo.study.cases import PairCase, TripletCase
from docvo.study.perturbations import PerturbationTable
from docvo.vo.method_registry import make_method


@dataclass
class TrialRecord:
    """Outcome of one table on one problem under one configuration (``n`` rows, ``N`` iterations).

    ``rot_err_deg``/``trans_err_m``/``loss`` are ``(N + 1, n)`` per iterate (iterate 0 = start);
    ``final_*`` are the errors of the *returned* pose (best iterate by loss); ``failures`` names
    the table rows the method failed on (they count as not converged).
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
    failures: tuple[str, ...] = ()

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


def _errors_of_history(history: torch.Tensor, T_gt: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """``(N + 1, B, 4, 4)`` iterates -> rotation (deg) and translation (m) errors ``(N + 1, B)``."""
    r, t = relative_pose_error(history.double(), T_gt.double())
    return np.degrees(r.numpy()), t.numpy()


def _failed(b: int) -> tuple[torch.Tensor, dict[str, Any], torch.Tensor]:
    """NaN iterates ``(2, b, 4, 4)``, no diagnostics and ``ok`` all False, for ``b`` failed hypotheses."""
    return torch.full((2, b, 4, 4), float("nan"), dtype=torch.float64), {}, torch.zeros(b, dtype=torch.bool)


def _call(method: PoseCorrectionMethod, problem: PairCase | TripletCase, T0: torch.Tensor, first: int,
          failures: list[str]) -> tuple[torch.Tensor, torch.Tensor, dict[str, Any], torch.Tensor]:
    """``(history (N + 1, b, 4, 4) float64, T (b, 4, 4), diagnostics, ok (b,))`` of hypotheses ``T0``
    (rows ``first...`` of the table), by :func:`~docvo.correction.method_interface.call_method`, so
    that the method cannot change the problem for the other rows.  A raising chunk is retried
    hypothesis by hypothesis, so that only the hypotheses that raise fail; a chunk on which the method
    breaks the interface (:class:`MethodError`) fails whole.  A failed or non-rigid hypothesis gets NaN
    iterates and an infinite final error, and a message naming the method, the problem and the table row."""
    where = f" on problem {problem.name!r}"
    try:
        result, ok = call_method(method, problem.method_input(T0), where)
        result = keep_initial(result, T0)  # where a method fell back, the hypothesis itself
    except MethodError as e:
        failures += [f"{e} (table row {first + j})" for j in range(len(T0))]
        history, diagnostics, ok = _failed(len(T0))
        return history, T0.double(), diagnostics, ok
    except Exception as e:   # the method's own failure: isolate the hypotheses that cause it
        if len(T0) == 1:
            failures.append(f"method {method.name!r}{where}, table row {first}: raised {type(e).__name__}: {e}")
            history, diagnostics, ok = _failed(1)
            return history, T0.double(), diagnostics, ok
        parts = [_call(method, problem, T0[j : j + 1], first + j, failures) for j in range(len(T0))]
        n = max(p[0].shape[0] for p in parts)
        pad = lambda h: torch.cat([h, h[-1:].expand(n - h.shape[0], *h.shape[1:])]) if h.shape[0] < n else h  # noqa: E731
        return (torch.cat([pad(p[0]) for p in parts], 1), torch.cat([p[1] for p in parts]), {},
                torch.cat([p[3] for p in parts]))
    history = result.history.double() if result.history is not None else torch.stack([T0.double(), result.T.detach().double()])
    for j in torch.nonzero(~ok).flatten().tolist():
        failures.append(f"method {method.name!r}{where}, table row {first + j}: returned a non-finite or non-rigid pose")
    history = torch.where(ok[None, :, None, None], history, torch.full_like(history, float("nan")))
    diagnostics = {k: getattr(result, k) for k in ("loss_history", "best_iteration", "fell_back", "nonfinite")}
    return history, result.T.detach(), diagnostics, ok


def run_trials(
    problem: PairCase | TripletCase,
    table: PerturbationTable,
    config: DOCConfig = DOCConfig(),
    label: str = "",
    chunk: int = 256,
    method: PoseCorrectionMethod | None = None,
) -> TrialRecord:
    """Correct ``T_gt @ exp(delta)`` for every row of ``table`` with ``method`` (default: DOC with
    ``config`` for a pair, DOC+ for a :class:`TripletCase`).

    For a triplet the previous pose starts at its truth (as if refined at the previous frame) and
    the table perturbs the current one; errors are those of the current pose.  A method without an
    iterate history is recorded at its start and its result (``N = 1``); a hypothesis the method
    fails on (raises, non-finite or non-rigid pose) counts as not converged, with an infinite final
    error, and is listed in ``failures``.
    """
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    triplet = isinstance(problem, TripletCase)
    if method is None:
        method = DOCPlusMethod(config) if triplet else DOCMethod(config)
    method = check_method(method)
    if (method.kind == "triplet") != triplet:
        raise MethodError(f"method {method.name!r} is a {method.kind} method; problem {problem.name!r} is a "
                          f"{'triplet' if triplet else 'pair'} problem")
    T_gt = problem.T_prev_cur_gt if triplet else problem.T_gt
    T_init = table.apply(T_gt.double()).float()
    parts, failures, lengths = [], [], set()
    t0 = time.perf_counter()
    for s in range(0, len(table), chunk):
        T0 = T_init[s : s + chunk]
        history, T_final, diag, ok = _call(method, problem, T0, s, failures)
        if bool(ok.any()):  # a chunk that failed whole has no length of its own (padded below)
            lengths.add(history.shape[0])
        if len(lengths) > 1:
            raise MethodError(f"method {method.name!r} returned histories of different lengths {sorted(lengths)} on problem {problem.name!r}")
        b, n = len(T0), history.shape[0] - 1
        rot, trans = _errors_of_history(history, T_gt)
        fr, ft = relative_pose_error(torch.where(ok[:, None, None], T_final.double(), torch.eye(4, dtype=torch.float64)), T_gt.double())
        okn = ok.numpy()
        fr, ft = np.where(okn, np.degrees(fr.numpy()), np.inf), np.where(okn, ft.numpy(), np.inf)
        loss = diag.get("loss_history")
        best = diag.get("best_iteration")
        fell = diag.get("fell_back")
        nonf = diag.get("nonfinite")
        parts.append((rot, trans,
                      np.full((n + 1, b), np.nan) if loss is None else loss.detach().numpy(),
                      fr, ft,
                      np.full(b, n) if best is None else best.numpy(),
                      np.zeros(b, bool) if fell is None else fell.numpy(),
                      ~okn if nonf is None else (nonf.numpy() | ~okn)))
    seconds = time.perf_counter() - t0
    steps = lengths.pop() if lengths else 2
    parts = [p if p[0].shape[0] == steps else
             (*(np.full((steps, p[0].shape[1]), np.nan) for _ in range(3)), *p[3:5], np.full(p[0].shape[1], steps - 1), *p[6:])
             for p in parts]
    cat = [np.concatenate([p[k] for p in parts], axis=-1) for k in range(8)]
    return TrialRecord(
        label=label or method.name,
        problem=problem.name,
        method=method.name,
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
        failures=tuple(failures),
    )


def with_methods(configs: dict[str, tuple[str, DOCConfig]], specs: tuple[str, ...]) -> dict[str, tuple[str, DOCConfig]]:
    """``configs`` followed by one row per method spec of ``specs``: ``label -> (spec, DOCConfig())``,
    the label being the method's ``name`` (followed by its spec where it would repeat a label)."""
    out = dict(configs)
    for spec in specs:
        label = make_method(spec).name
        if label in out:
            label = f"{label} ({spec})"
        out[label] = (spec, DOCConfig())
    return out


def run_configurations(
    pairs: list[PairCase],
    table: PerturbationTable,
    configs: dict[str, tuple[str, DOCConfig]],
    progress: bool = True,
    triplets: list[TripletCase] | None = None,
) -> list[TrialRecord]:
    """``table`` under every labelled configuration ``label -> (method spec, config)`` on every
    problem (:func:`docvo.vo.method_registry.make_method`): the pair ``pairs[i]`` for a pair method,
    the triplet ``triplets[i]`` for a triplet method (DOC+); configuration-major order, after one
    untimed warm-up trial per configuration, so that each record's ``seconds`` is the work alone."""
    methods = {label: make_method(spec, cfg) for label, (spec, cfg) in configs.items()}
    for label, m in methods.items():
        if m.kind == "triplet" and triplets is None:
            raise ValueError(f"configuration {label!r} runs the triplet method {m.name!r}, but no triplets were given")
    # One untimed trial of every configuration first: the process loads (or, after a kernel change,
    # compiles) numba's kernels in it, which had added 20-30 s to the first timed row of a worker's
    # first cell.
    start = PerturbationTable(np.array(["rotation"]), np.zeros(1), np.zeros(1), np.zeros((1, 6)), seed=0)
    for label, (_, cfg) in configs.items():
        m = methods[label]
        run_trials(triplets[0] if m.kind == "triplet" else pairs[0], start, replace(cfg, iterations=1, pyramid_iterations=None), method=m)
    records = []
    jobs = [(label, cfg, i) for label, (_, cfg) in configs.items() for i in range(len(pairs))]
    for label, cfg, i in tqdm(jobs, desc="trials", unit="config", disable=None if progress else True):
        m = methods[label]
        problem = triplets[i] if m.kind == "triplet" else pairs[i]
        records.append(run_trials(problem, table, cfg, label=label, method=m))
    return records


def tag_cell(records: list[TrialRecord], scene: str, seed: int) -> list[TrialRecord]:
    """``records`` marked with the (scene, seed) cell they were computed in."""
    return [replace(r, scene=scene, seed=seed) for r in records]


def energy_minimum(problem: PairCase | TripletCase, config: DOCConfig = DOCConfig(), iterations: int = 300) -> tuple[float, float]:
    """Where the energy's own minimum lies: rotation (deg) and translation (m) error of the pose that
    Adam reaches from the *true* pose in ``iterations`` steps at a fifth of the configured rate.

    A success threshold below this offset would count the energy's bias (depth noise, resolution,
    interpolation) as the optimiser's failure.
    """
    table = PerturbationTable(np.array(["rotation"]), np.zeros(1), np.zeros(1), np.zeros((1, 6)), seed=0)
    cfg = replace(config, iterations=iterations, lr=config.lr / 5, lr_translation=None if config.lr_translation is None else config.lr_translation / 5)
    rec = run_trials(problem, table, cfg)
    return float(rec.final_rot_deg[0]), float(rec.final_trans_m[0])
