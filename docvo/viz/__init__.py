"""Figures, drawn without pyplot and saved atomically.

``figures``: creating, saving and showing figures; ``run_plots``: a run's trajectories, per-frame
errors, Fig. 3 error maps and Fig. 1 map; ``study_plots``: the convergence studies' figures.
"""
