"""Self-supervised (Monodepth2-style, stereo + temporal) training of the Depth-CNN and Pose-CNN.

Entry points: :func:`docvo.training.trainer.train` (Python), :func:`docvo.training.trainer.main`
and :func:`docvo.training.trainer.train_from_args` (``docvo train``).
"""
