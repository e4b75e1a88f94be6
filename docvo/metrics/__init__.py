"""Trajectory and depth accuracy (numpy / torch only: no file I/O, never imports docvo.data or sim).

    trajectory   KITTI RTE/RRE segments, ATE, frame-to-frame RPE, evaluate() -> EvaluationResult
    alignment    pose checks and Umeyama alignment (none / se3 / sim3)
    association  pairing two timestamped trajectories by nearest stamp (evo's rule)
    depth        AbsRel, metric and median-scaled
    report       the evo-style text of an EvaluationResult
"""
