"""Testing aids for users of docvo and of their own methods (no downloads needed).

``strategies``: hypothesis strategies for poses, intrinsics, depth maps and images;
``poses``: random rigid transforms and trajectories from a numpy generator;
``dataset_layouts``: write any sequence in the KITTI-odometry, TUM RGB-D or EuRoC layout;
``rendered``: rendered problems with exact ground truth, cached on disk (``rendered_pairs``; needs
off-screen GL); ``method_properties``: properties any pair method should have on them;
``method_suite``: those properties as a pytest suite for any method (``--docvo-method``);
``pytest_plugin``: the ``docvo`` pytest plugin (the option and fixtures);
``damaged_files``: files that reach a decoder and break it (a PNG header past OpenCV's limit);
``figures``: readability checks of a drawn figure (hidden series, overlapping text, legends on data).
"""
