"""Convergence studies of the online correction (Baker-Matthews protocol).

``perturbations`` builds the seeded table of pose perturbations shared by every method compared;
``problems`` holds the frames a trial corrects; ``trials`` runs a table batched through
``refine_pair`` / ``refine_triplet``; ``success`` states when a trial converged; ``report`` writes
CSV, JSON and plots; ``presets`` names the standard studies (``docvo study --preset``).
"""
