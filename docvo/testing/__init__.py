"""Testing aids for users of docvo: hypothesis strategies and analytic scenes (no renderer needed)."""
