"""The named studies, one module each (listed with one line each in :mod:`docvo.study.registry`).

``settings`` (scene and size of a preset run, the shared perturbation grids), ``basin``,
``learning_rate`` (``lr``), ``masks``, ``ablation``, ``sweeps``, ``optimizers``,
``optimizers_sequence``, ``equal_time_sequence``; each module's ``run(out, settings)`` writes its outputs into ``out``.
Scenes are rendered into memory with ``sim`` (this layer joins ``docvo`` and ``sim``).
"""
