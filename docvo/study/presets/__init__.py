"""The named studies, one package each (listed with their default scenes and report files in
:mod:`docvo.study.registry`): ``basin``, ``learning_rate`` (``lr``), ``masks``, ``mask_quality``,
``ablation``, ``sweeps``, ``optimizers``, ``optimizers_sequence``, ``equal_time_sequence``.

Each package has a ``cell`` module (the work of one (scene, seed) cell: its code's static import
closure is the digest of a stored cell) and a ``report`` module (the outputs and the printed summary
from the cells; it may import the cell module, never the reverse): see :mod:`docvo.study.campaign`.
Scenes are rendered into memory with ``sim`` (this layer joins ``docvo`` and ``sim``).
"""
