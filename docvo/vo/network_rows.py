"""The network half of the demo table: the Pose-CNN alone, and DOC / DOC+ on network or exact depth.

The issue's table for a held-out sequence, computed in two experiments (:func:`run_experiment`)
that share the Pose-CNN's initial poses:

* ``network depth/``: Depth-CNN depth and explainability, methods ``none`` (= the Pose-CNN alone),
  ``doc`` and ``doc+``;
* ``gt depth/``: the renderer's depth with the same Pose-CNN initial poses, methods ``doc`` and
  ``doc+`` (what correction achieves when depth is not the limit);

plus the Depth-CNN's AbsRel over the whole sequence (metric and median-scaled). Everything is
written under ``out_dir`` and summarised in ``network_rows.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

from docvo.data.atomic import write_json_atomic
from docvo.data.sequence import Sequence
from docvo.metrics.trajectory import EvaluationResult
from docvo.networks.checkpoint import load_networks
from docvo.vo.depth_accuracy import sequence_depth_metrics
from docvo.vo.experiment import run_experiment
from docvo.vo.experiment_result import ExperimentResult
from docvo.vo.settings import ExperimentSettings

#: (row label, experiment sub-directory, method), in table order.
ROWS = (
    ("Pose-CNN alone", "network_depth", "none"),
    ("DOC, Depth-CNN depth", "network_depth", "doc"),
    ("DOC+, Depth-CNN depth", "network_depth", "doc+"),
    ("DOC, exact depth", "gt_depth", "doc"),
    ("DOC+, exact depth", "gt_depth", "doc+"),
)


@dataclass
class NetworkRows:
    """Evaluations per row label, the Depth-CNN's depth errors and the two experiments."""

    evaluations: dict[str, EvaluationResult]
    fps: dict[str, float]
    depth_metrics: dict[str, float]
    experiments: dict[str, ExperimentResult]
    checkpoint: str

    def table(self) -> str:
        """Rows as the paper's Table II (RTE %, RRE deg/100 m, ATE m, FPS), AbsRel above them."""
        d = self.depth_metrics
        lines = [
            f"networks {self.checkpoint}: Depth-CNN AbsRel {d['abs_rel']:.3f} (median-scaled {d['abs_rel_median_scaled']:.3f})",
            f"{'Method':<22}{'RTE (%)':>9}{'RRE (deg/100m)':>16}{'ATE (m)':>9}{'FPS':>8}",
        ]
        for label, e in self.evaluations.items():
            lines.append(f"{label:<22}{e.rte_percent:>9.2f}{e.rre_deg_per_100m:>16.2f}{e.ate.rmse:>9.2f}{self.fps[label]:>8.1f}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {
            "checkpoint": self.checkpoint,
            "depth": self.depth_metrics,
            "rows": {
                label: {"rte_percent": e.rte_percent, "rre_deg_per_100m": e.rre_deg_per_100m, "ate_rmse_m": e.ate.rmse,
                        "fps": self.fps[label]}
                for label, e in self.evaluations.items()
            },
        }


def run_network_rows(
    seq: Sequence, settings: ExperimentSettings, checkpoint: str | Path, out_dir: str | Path,
    log: Callable[[str], None] = print,
) -> NetworkRows:
    """Run the :data:`ROWS` on ``seq`` with the networks in ``checkpoint`` (a ``docvo train`` output).

    ``settings`` supplies everything else (correction config, frames, working size, segment
    lengths, alignment, seed); its ``methods``, ``depth``, ``init`` and ``checkpoint`` are replaced.
    """
    checkpoint = str(checkpoint)
    if not Path(checkpoint).is_file():
        raise FileNotFoundError(f"{checkpoint}: no such networks checkpoint (docvo train writes networks.pt)")
    out = Path(out_dir)
    specs = {
        "network_depth": replace(settings, methods=("none", "doc", "doc+"), depth="network", init="network", checkpoint=checkpoint),
        "gt_depth": replace(settings, methods=("doc", "doc+"), depth="gt", init="network", checkpoint=checkpoint),
    }
    experiments = {name: run_experiment(seq, s, out / name, log) for name, s in specs.items()}
    depth_net, _ = load_networks(checkpoint)
    rows = NetworkRows(
        evaluations={label: experiments[name].evaluations[m] for label, name, m in ROWS},
        fps={label: experiments[name].runs[m].fps for label, name, m in ROWS},
        depth_metrics=sequence_depth_metrics(depth_net, seq),
        experiments=experiments,
        checkpoint=checkpoint,
    )
    write_json_atomic(out / "network_rows.json", rows.to_dict())
    return rows
