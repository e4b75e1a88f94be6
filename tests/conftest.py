"""Test-suite configuration: hypothesis profiles and the GL marker.

Profiles: ``default`` (fast, used by ``make test``) and ``deep`` (many more examples), selected with
``HYPOTHESIS_PROFILE=deep``.
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile("default", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("deep", max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
