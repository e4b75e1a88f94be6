"""Seeded tables of relative-pose perturbations (Baker-Matthews protocol).

Every method in a comparison is run on the *same* table.  A row holds a perturbation
``delta = (r, t)`` in the paper's pose-vector form with ``|r|`` = ``rot_deg`` degrees and ``|t|`` =
``trans_m`` metres along directions drawn uniformly on the sphere; it is applied on the right of the
true relative pose, ``T_init = T_gt @ exp(delta)`` (a perturbation expressed in the current frame).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Sequence

import numpy as np
import torch

from docvo.data.atomic import write_bytes_atomic
from docvo.geometry.se3 import pose_exp

Kind = Literal["rotation", "translation", "combined"]
KINDS: tuple[Kind, ...] = ("rotation", "translation", "combined")
COLUMNS = ("id", "kind", "rot_deg", "trans_m", "r_x", "r_y", "r_z", "t_x", "t_y", "t_z")


@dataclass(frozen=True)
class PerturbationTable:
    """``n`` perturbations: ``kind (n,)``, ``rot_deg (n,)``, ``trans_m (n,)``, ``delta (n, 6)``."""

    kind: np.ndarray
    rot_deg: np.ndarray
    trans_m: np.ndarray
    delta: np.ndarray
    seed: int

    def __len__(self) -> int:
        return len(self.kind)

    def magnitude(self) -> np.ndarray:
        """The magnitude a row is listed under: degrees for rotation rows, metres otherwise."""
        return np.where(self.kind == "rotation", self.rot_deg, self.trans_m)

    def apply(self, T_gt: torch.Tensor) -> torch.Tensor:
        """``T_gt (4, 4) -> T_init (n, 4, 4) = T_gt @ exp(delta)``."""
        d = torch.as_tensor(self.delta, dtype=T_gt.dtype, device=T_gt.device)
        return T_gt @ pose_exp(d)

    def to_csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(COLUMNS)
        for i in range(len(self)):
            w.writerow([i, self.kind[i], repr(float(self.rot_deg[i])), repr(float(self.trans_m[i])), *map(lambda x: repr(float(x)), self.delta[i])])
        return buf.getvalue()

    def save(self, path: str | Path) -> None:
        """Write as CSV atomically (``# seed=...`` on the first line)."""
        write_bytes_atomic(path, (f"# seed={self.seed}\n" + self.to_csv()).encode())

    @staticmethod
    def load(path: str | Path) -> "PerturbationTable":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"perturbation table not found: {path}")
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except UnicodeDecodeError as e:
            raise ValueError(f"{path}: not a perturbation table (not UTF-8 text: {e})") from None
        if not lines or not lines[0].startswith("# seed="):
            raise ValueError(f"{path}: not a perturbation table (first line must be '# seed=N')")
        try:
            seed = int(lines[0].split("=", 1)[1])
        except ValueError:
            raise ValueError(f"{path}: not a perturbation table (first line must be '# seed=N' with an integer N)") from None
        try:
            rows = list(csv.DictReader(lines[1:]))
        except csv.Error as e:
            raise ValueError(f"{path}: malformed CSV ({e})") from None
        if not rows or tuple(rows[0].keys()) != COLUMNS:
            raise ValueError(f"{path}: expected columns {COLUMNS}")
        bad = [i for i, r in enumerate(rows) if None in r or None in r.values() or r["kind"] not in KINDS]
        if bad:
            raise ValueError(f"{path}: malformed row {bad[0]} (wrong number of fields or unknown kind)")
        try:
            delta = np.array([[float(r[c]) for c in COLUMNS[4:]] for r in rows])
            table = PerturbationTable(
                kind=np.array([r["kind"] for r in rows]),
                rot_deg=np.array([float(r["rot_deg"]) for r in rows]),
                trans_m=np.array([float(r["trans_m"]) for r in rows]),
                delta=delta,
                seed=seed,
            )
        except ValueError as e:
            raise ValueError(f"{path}: malformed row ({e})") from None
        if not (np.isfinite(table.delta).all() and np.isfinite(table.rot_deg).all() and np.isfinite(table.trans_m).all()):
            raise ValueError(f"{path}: non-finite values in the table")
        return table


def _directions(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def make_table(
    rotation_deg: Sequence[float] = (),
    translation_m: Sequence[float] = (),
    combined: Sequence[tuple[float, float]] = (),
    trials: int = 16,
    seed: int = 0,
) -> PerturbationTable:
    """Build a table: ``trials`` rows per rotation-only magnitude (degrees), per translation-only
    magnitude (metres) and per combined ``(degrees, metres)`` pair."""
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    for name, vals in (("rotation_deg", rotation_deg), ("translation_m", translation_m)):
        if any(not (v >= 0 and math.isfinite(v)) for v in vals):
            raise ValueError(f"{name}: magnitudes must be finite and >= 0, got {list(vals)}")
    rng = np.random.default_rng(seed)
    kinds, rots, transs, deltas = [], [], [], []
    specs = [("rotation", a, 0.0) for a in rotation_deg] + [("translation", 0.0, m) for m in translation_m]
    specs += [("combined", a, m) for a, m in combined]
    if not specs:
        raise ValueError("make_table: give at least one magnitude")
    for kind, a, m in specs:
        r = _directions(rng, trials) * math.radians(a)
        t = _directions(rng, trials) * m
        kinds += [kind] * trials
        rots += [a] * trials
        transs += [m] * trials
        deltas.append(np.concatenate([r, t], axis=1))
    return PerturbationTable(np.array(kinds), np.array(rots, float), np.array(transs, float), np.concatenate(deltas), seed)
