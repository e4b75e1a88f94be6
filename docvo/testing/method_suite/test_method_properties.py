"""The properties of :mod:`docvo.testing.method_properties` on the method ``--docvo-method`` names."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, Phase, given, settings

from docvo.testing import method_properties as props
from docvo.testing.rendered import rendered_pairs

# No shrinking: every example costs a correction, and the drawn problem is already readable.
SUITE = settings(max_examples=int(os.environ.get("DOCVO_SUITE_EXAMPLES", "6")), deadline=None, database=None,
                 phases=(Phase.explicit, Phase.generate), suppress_health_check=[HealthCheck.too_slow])
STREET = dict(scene="street", seeds=(5, 6), frames=(2, 3, 4))


@SUITE
@given(pair=rendered_pairs(**STREET, rotation_deg=(0.0, 0.0), translation_m=(0.0, 0.0)))
def test_returns_the_truth_when_started_at_the_truth(docvo_gl, docvo_method, pair):
    props.check_fixed_point(docvo_method, pair)


@SUITE
@given(pair=rendered_pairs(**STREET, rotation_deg=(0.0, 1.0), translation_m=(0.0, 0.05)))
def test_never_increases_the_doc_energy(docvo_gl, docvo_method, pair):
    props.check_energy_not_increased(docvo_method, pair)


@SUITE
@given(pair=rendered_pairs(**STREET, rotation_deg=(0.25, 0.5), translation_m=(0.0, 0.0)))
def test_halves_rotations_inside_the_stated_basin(docvo_gl, docvo_method, pair):
    props.check_rotation_halved(docvo_method, pair)
