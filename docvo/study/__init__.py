"""Convergence studies of the online correction (Baker-Matthews protocol).

What a cell computes: ``settings`` (a campaign's scene template, cells and sizes; the shared
perturbation grids), ``perturbations`` (the seeded table of pose perturbations shared by every method
compared), ``cases`` (the ground-truth frames a trial corrects: a pair or a triplet), ``trials`` (a
table run batched through any pose-correction method), ``success`` (when a trial converged),
``mask_scoring`` (each mask against the renderer's exact masks).

What a report computes from the cells: ``report`` (the perturbation-table presets' CSV, JSON,
Markdown and plots, by :mod:`docvo.viz.study_plots`), ``sequence_report`` (the whole-sequence
presets'), ``intervals``, ``verdicts``, ``tables``.

How a campaign runs: ``registry`` (the named studies, ``docvo study --preset``: torch-free),
``campaign`` (a preset over its cells, stored cells reused while the code of their import closure,
``import_closure``, is unchanged), ``execution`` and ``cell_store`` (cells on worker processes or
Dask, stored atomically), ``seeds``; ``presets``: one package a named study, its ``cell`` and its
``report``.
"""
