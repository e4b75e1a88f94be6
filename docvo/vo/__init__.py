"""Visual odometry over a sequence: the pipeline, its sources, experiments and their outputs.

``default_rows``: the built-in rows of a run (``none``, ``doc``, ``doc+``) and their labels
(torch-free); ``settings``: PoseNoise and ExperimentSettings (torch-free); ``pose_sources``: initial
relative poses; ``depth_sources``: depth and explainability; ``pipeline``: ``run_sequence``, one
method over a sequence; ``outputs``: every file a run writes (``write_run``); ``experiment``:
several methods run, evaluated and written; ``experiment_result``: what an experiment found, and its
table; ``network_rows``: the demo table's network rows; ``depth_accuracy``: a Depth-CNN's AbsRel
over a sequence.
"""
