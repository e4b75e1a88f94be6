"""Testing aids for users of docvo (no renderer or downloads needed).

``strategies``: hypothesis strategies for poses, intrinsics, depth maps and images;
``dataset_layouts``: write any sequence in the KITTI-odometry, TUM RGB-D or EuRoC layout.
"""
