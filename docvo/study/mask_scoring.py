"""How well each DOC mask finds what it is meant to remove, against the renderer's exact masks.

For a rendered pair (frames ``i-1``, ``i``) at the true pose, with the target frame ``i`` and the
source ``i-1`` (the forward warp of :func:`docvo.correction.energy.warp_term`), over the warp's valid
pixels:

* the **occlusion** mask ``M_o`` (printed and compensated forms, each with several ``d_m``) against
  the exact occlusion (pixels of frame ``i`` whose surface is hidden in frame ``i-1``);
* the **truncation** ``M_std`` (pixels whose error exceeds mean + std) against the exact
  *unexplainable* pixels (dynamic or non-Lambertian), and against unexplainable or occluded ones;
* a Depth-CNN's **explainability** output below 0.5 against the exact unexplainable pixels.

A mask "flags" the pixels it removes.  Counts (true positives, flagged, truth) are kept raw so that
pairs pool by summing them; precision and recall of a pooled count follow from :func:`rates`.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np
import torch

from docvo.correction.config import EnergyTerms
from docvo.correction.energy import prepare_frame, warp_term
from docvo.study.cases import pair_from_sequence

#: ``d_m`` values (m) of the occlusion masks measured; ``inf``: no ``d_m`` (the depth test alone).
D_MAX_M = (2.0, 5.0, 10.0, float("inf"))
#: Below this a network's explainability counts as "flagged".
EXPLAIN_THRESHOLD = 0.5

#: ``explain(image (1, 3, H, W) float in [0, 1]) -> (1, 1, H, W)`` in (0, 1).
Explainer = Callable[[torch.Tensor], torch.Tensor]


def d_max_tag(d_max: float) -> str:
    """``5.0 -> "dm5"``, ``inf -> "no_dm"`` (keys of :func:`pair_mask_counts`)."""
    return "no_dm" if not np.isfinite(d_max) else f"dm{d_max:g}"


def counts(flagged: np.ndarray, truth: np.ndarray) -> dict[str, int]:
    """``{"tp", "flagged", "truth"}`` of two boolean masks of one shape."""
    if flagged.shape != truth.shape:
        raise ValueError(f"mask shapes differ: flagged {flagged.shape}, truth {truth.shape}")
    return {"tp": int((flagged & truth).sum()), "flagged": int(flagged.sum()), "truth": int(truth.sum())}


def rates(c: dict[str, int]) -> dict[str, float]:
    """Precision ``tp / flagged`` and recall ``tp / truth`` of counts (NaN where the denominator is 0:
    a mask that flags nothing has no precision)."""
    return {"precision": c["tp"] / c["flagged"] if c["flagged"] else float("nan"),
            "recall": c["tp"] / c["truth"] if c["truth"] else float("nan")}


def phenomenon_shares(seq: Any, i: int, d_maxes: Sequence[float] = D_MAX_M) -> dict[str, float]:
    """Share of frame ``i``'s pixels that are occluded in frame ``i-1`` (in all and within each finite
    ``d_m``), dynamic, glossy (static but non-Lambertian) and without geometry (sky)."""
    depth = np.asarray(seq.depth(i))
    occluded = np.asarray(seq.occlusion(i), bool)
    dynamic = np.asarray(seq.dynamic_mask(i), bool)
    explainable = np.asarray(seq.explainable_mask(i), bool)
    geometry = depth > 0
    out = {"occluded": float(occluded.mean())}
    for d in d_maxes:
        if np.isfinite(d):
            out[f"occluded_within_{d_max_tag(d)}"] = float((occluded & geometry & (depth <= d)).mean())
    out.update(dynamic=float(dynamic.mean()), glossy=float((~explainable & ~dynamic & geometry).mean()),
               no_geometry=float((~geometry).mean()))
    return out


def pair_mask_counts(seq: Any, i: int, d_maxes: Sequence[float] = D_MAX_M,
                     explainers: dict[str, Explainer] | None = None) -> dict[str, dict[str, int]]:
    """Counts of every mask at pair ``(i-1, i)`` of ``seq`` at the true pose (keys:
    ``occlusion_<form>_<dm tag>``, ``truncation_vs_unexplainable``,
    ``truncation_vs_unexplainable_or_occluded``, ``explainability_<name>`` per explainer)."""
    p = pair_from_sequence(seq, i, explain="gt")
    K = p.K[None]
    prev, cur = prepare_frame(p.image_prev, p.depth_prev, K), prepare_frame(p.image_cur, p.depth_cur, K)
    T = p.T_gt[None]
    occ_true = np.asarray(seq.occlusion(i), bool)
    unexplainable = ~np.asarray(seq.explainable_mask(i), bool) & (np.asarray(seq.depth(i)) > 0)
    out: dict[str, dict[str, int]] = {}
    for form in ("printed", "compensated"):
        for d in d_maxes:
            w = warp_term(prev, cur, T, K, EnergyTerms(loss="l1", occlusion=True, occlusion_form=form, d_max=d))
            valid = w.valid[0, 0].numpy()
            out[f"occlusion_{form}_{d_max_tag(d)}"] = counts(~w.occlusion[0, 0].numpy() & valid, occ_true & valid)
    w = warp_term(prev, cur, T, K, EnergyTerms(loss="l1_truncated", occlusion=False))
    valid = w.valid[0, 0].numpy()
    removed = valid & (w.weight[0, 0].numpy() == 0)
    out["truncation_vs_unexplainable"] = counts(removed, unexplainable & valid)
    out["truncation_vs_unexplainable_or_occluded"] = counts(removed, (unexplainable | occ_true) & valid)
    for name, explain in (explainers or {}).items():
        with torch.no_grad():
            e = explain(p.image_cur.float())[0, 0].numpy()
        out[f"explainability_{name}"] = counts(valid & (e < EXPLAIN_THRESHOLD), unexplainable & valid)
    return out


def explainability_separation(seq: Any, i: int, explain: Explainer) -> dict[str, float]:
    """How well an explainability output separates frame ``i``'s unexplainable pixels from the
    explainable ones (pixels with geometry), whatever the threshold: the ROC area
    ``P(M_e(unexplainable) < M_e(explainable))`` (ties count half; 0.5 = chance, 1 = perfect), and
    the mean ``M_e`` on each set.  NaN where frame ``i`` has no unexplainable pixel."""
    from scipy.stats import rankdata

    p = pair_from_sequence(seq, i, explain="gt")
    with torch.no_grad():
        e = explain(p.image_cur.float())[0, 0].numpy().astype(np.float64)
    geometry = np.asarray(seq.depth(i)) > 0
    bad = ~np.asarray(seq.explainable_mask(i), bool) & geometry
    good = np.asarray(seq.explainable_mask(i), bool) & geometry
    n_bad, n_good = int(bad.sum()), int(good.sum())
    if n_bad == 0 or n_good == 0:
        return {"auc": float("nan"), "mean_unexplainable": float("nan"), "mean_explainable": float(e[good].mean()) if n_good else float("nan"),
                "n_unexplainable": n_bad}
    ranks = rankdata(np.concatenate([e[bad], e[good]]))
    # Mann-Whitney: U of the explainable pixels counts the (unexplainable, explainable) pairs ordered as wanted
    u_good = ranks[n_bad:].sum() - n_good * (n_good + 1) / 2
    return {"auc": float(u_good / (n_bad * n_good)), "mean_unexplainable": float(e[bad].mean()),
            "mean_explainable": float(e[good].mean()), "n_unexplainable": n_bad}


def pool(per_pair: Sequence[dict[str, dict[str, int]]]) -> dict[str, dict[str, int]]:
    """Sum the counts of several pairs, mask by mask."""
    out: dict[str, dict[str, int]] = {}
    for q in per_pair:
        for mask, c in q.items():
            acc = out.setdefault(mask, {"tp": 0, "flagged": 0, "truth": 0})
            for k in acc:
                acc[k] += c[k]
    return out


def network_explainer(checkpoint: str) -> Explainer:
    """The explainability output of the Depth-CNN in ``checkpoint`` (one torch thread is the
    caller's business)."""
    from docvo.networks.checkpoint import load_networks

    depth_net, _ = load_networks(checkpoint)
    return lambda image: depth_net.predict(image)[1]
