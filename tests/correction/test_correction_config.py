"""Contracts of docvo.correction.config.DOCConfig beyond refusing bad values (the refusals, one
message per field, are tabled in tests/reliability/test_bad_input_core.py): the paper's defaults
are valid, a config survives its JSON form, values read back from JSON are normalised, and the
derived views (``terms``, ``level_iterations``) restate the fields."""

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from docvo.correction.config import BACKENDS, LOSSES, OCCLUSION_FORMS, OPTIMIZERS, DOCConfig, EnergyTerms


def test_the_module_imports_without_torch_or_numpy():
    """The CLI reads the choices and defaults without loading torch or numpy."""
    code = "import sys, docvo.correction.config; assert not {'torch', 'numpy'} & set(sys.modules), sorted(sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_energy_defaults_are_stated_once_in_energy_terms():
    """A default DOCConfig's energy part is a default EnergyTerms."""
    assert DOCConfig().terms == EnergyTerms()


@given(iterations=st.integers(0, 50), lr=st.floats(1e-6, 1.0), alpha=st.floats(0.0, 1.0),
       loss=st.sampled_from(LOSSES), occlusion_form=st.sampled_from(OCCLUSION_FORMS), backend=st.sampled_from(BACKENDS),
       optimizer=st.sampled_from(OPTIMIZERS), levels=st.integers(1, 3), per_level=st.booleans())
def test_a_config_survives_its_json_form(iterations, lr, alpha, loss, occlusion_form, backend, optimizer, levels, per_level):
    """``DOCConfig(**json.loads(json.dumps(c.to_dict())))`` equals ``c``: JSON's lists become the
    tuples they were (``betas``, ``pyramid_iterations``)."""
    if optimizer != "adam" and loss == "ssim":
        loss = "l1"
    c = DOCConfig(iterations=iterations, lr=lr, alpha=alpha, loss=loss, occlusion_form=occlusion_form, backend=backend,
                  optimizer=optimizer, pyramid_levels=levels,
                  pyramid_iterations=tuple(range(1, levels + 1)) if per_level else None)
    back = DOCConfig(**json.loads(json.dumps(c.to_dict())))
    assert back == c and isinstance(back.betas, tuple)


def test_numpy_integers_become_python_ints():
    """An iteration count from numpy (a study's table) is stored as ``int``; a float is refused."""
    c = DOCConfig(iterations=np.int64(7))
    assert c.iterations == 7 and type(c.iterations) is int
    with pytest.raises(TypeError, match="iterations must be an integer"):
        DOCConfig(iterations=7.0)


def test_level_iterations_is_iterations_per_level_unless_given():
    """Without ``pyramid_iterations`` every level runs ``iterations``; with it, its entries, coarsest first."""
    assert DOCConfig(iterations=4, pyramid_levels=3).level_iterations == (4, 4, 4)
    assert DOCConfig(pyramid_levels=2, pyramid_iterations=[5, 2]).level_iterations == (5, 2)
    with pytest.raises(ValueError, match="one per level"):
        DOCConfig(pyramid_levels=2, pyramid_iterations=(5,))


def test_terms_restate_the_energy_fields():
    """``terms`` carries exactly the energy's fields, renamed to EnergyTerms' names."""
    c = DOCConfig(loss="l1", occlusion_mask=False, occlusion_form="printed", explainability_mask=False, d_max=2.0,
                  occlusion_tol=0.05)
    assert c.terms == EnergyTerms(loss="l1", occlusion=False, occlusion_form="printed", explainability=False, d_max=2.0,
                                  occlusion_tol=0.05)


def test_d_max_may_be_infinite():
    """``d_max = inf`` switches ``d_m`` off and is a valid setting."""
    assert DOCConfig(d_max=float("inf")).terms.d_max == float("inf")
