"""The ``mask-quality`` cell: the counts of every mask against the exact masks over every pair of
one cell's sequence, and the share of pixels each phenomenon covers."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from docvo.networks.config import SHIPPED_CHECKPOINT, SHIPPED_CHECKPOINT_NAME
from docvo.study.mask_scoring import D_MAX_M, explainability_separation, network_explainer, pair_mask_counts, phenomenon_shares, pool
from docvo.study.settings import PresetSettings, StudyScene, render_study_sequence


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: the pooled mask counts over every pair of the cell's sequence, per pair too, and the
    phenomenon shares per frame."""
    seq = render_study_sequence(scene)
    explainers, checkpoint = {}, Path(SHIPPED_CHECKPOINT)
    if checkpoint.is_file():
        explainers["shipped"] = network_explainer(str(checkpoint))
    frames = range(1, scene.frames)
    per_pair = [pair_mask_counts(seq, i, D_MAX_M, explainers) for i in frames]
    shares = [phenomenon_shares(seq, i, D_MAX_M) for i in frames]
    separation = {name: [explainability_separation(seq, i, e) for i in frames] for name, e in explainers.items()}
    return {"counts": pool(per_pair), "per_pair": per_pair, "shares": shares, "frames": list(frames), "separation": separation,
            "checkpoint": {"path": SHIPPED_CHECKPOINT_NAME, "sha256": _sha256(checkpoint)} if explainers else None}
