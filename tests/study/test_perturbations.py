"""Perturbation tables (docvo.study.perturbations): seeded, exact magnitudes, saved and loaded
unchanged; bad magnitudes and files refused clearly."""

import numpy as np
import pytest
import torch

from docvo.geometry.se3 import relative_pose_error
from docvo.study.perturbations import PerturbationTable, make_table


def test_table_is_seeded_and_magnitudes_exact(tmp_path):
    """Same seed, same table; every row's perturbation has exactly its listed magnitudes."""
    a = make_table(rotation_deg=(0.5, 2), translation_m=(0.05,), combined=[(1.0, 0.1)], trials=5, seed=3)
    b = make_table(rotation_deg=(0.5, 2), translation_m=(0.05,), combined=[(1.0, 0.1)], trials=5, seed=3)
    assert np.array_equal(a.delta, b.delta) and len(a) == 20
    assert np.allclose(np.degrees(np.linalg.norm(a.delta[:, :3], axis=1)), a.rot_deg)
    assert np.allclose(np.linalg.norm(a.delta[:, 3:], axis=1), a.trans_m)
    T = a.apply(torch.eye(4, dtype=torch.float64))
    r, t = relative_pose_error(T, torch.eye(4, dtype=torch.float64))
    assert np.allclose(np.degrees(r.numpy()), a.rot_deg) and np.allclose(t.numpy(), a.trans_m)
    a.save(tmp_path / "p.csv")
    c = PerturbationTable.load(tmp_path / "p.csv")
    assert np.array_equal(c.delta, a.delta) and c.seed == 3 and list(c.kind) == list(a.kind)


def test_table_errors():
    """Bad magnitudes, no magnitude, or a malformed file give clear errors."""
    with pytest.raises(ValueError, match="rotation_deg"):
        make_table(rotation_deg=(-1,))
    with pytest.raises(ValueError, match="at least one"):
        make_table()
    with pytest.raises(FileNotFoundError, match="not found"):
        PerturbationTable.load("/nonexistent/table.csv")
