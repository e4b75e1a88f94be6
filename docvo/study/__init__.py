"""Convergence studies of the online correction (Baker-Matthews protocol).

``perturbations``: the seeded table of pose perturbations shared by every method compared;
``cases``: the ground-truth frames a trial corrects (a pair or a triplet); ``trials``: a table run batched through ``refine_pair`` /
``refine_triplet``; ``success``: when a trial converged; ``report``: CSV and JSON outputs (plots
by :mod:`docvo.viz.study_plots`); ``registry``: the named studies (``docvo study --preset``) and
their dispatcher; ``presets``: one module per named study.
"""
