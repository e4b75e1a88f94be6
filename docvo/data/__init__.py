"""Every file format and dataset layout (as evo's ``file_interface``: one home, one exception base,
:class:`docvo.errors.DataFormatError`); imports geometry, metrics and errors, never ``sim``.

    layouts           open_sequence(path) / detect_layout(path): TUM RGB-D, EuRoC MAV, KITTI (rendered or real)
    sequence          the Sequence interface (+ GroundTruthSequence), frame checks
    kitti             KittiSequence: the KITTI odometry layout sim renders, and real KITTI odometry
    tum_rgbd          TumRgbdSequence: TUM RGB-D (associated by timestamp, Freiburg calibrations)
    euroc             EurocSequence: EuRoC MAV cam0 (ground truth interpolated at the frame times)
    resize            ResizedSequence / at_resolution: a sequence at the working resolution
    trajectory_files  KITTI and TUM trajectory files, evo-compatible (the one KITTI pose parser)
    images            image, depth-PNG and mask files
    undistortion      radial-tangential undistortion to the same K
    ply               PLY point clouds
    atomic            atomic writes (temporary file, fsync, rename) and output directories
"""
