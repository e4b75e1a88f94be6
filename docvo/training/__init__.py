"""Self-supervised (Monodepth2-style, stereo + temporal) training of the Depth-CNN and Pose-CNN.

config (TrainConfig and its presets, torch-free) · dataset (FrameTriplets samples) · losses · model
(both networks with the loss as forward) · trainer (:func:`~docvo.training.trainer.train`, what
``docvo train`` calls) · evaluation (validation metrics) · distributed (DDP under ``torchrun``).
"""
