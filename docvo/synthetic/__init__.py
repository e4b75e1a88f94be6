"""Renderer-free analytic scenes, ray-cast in torch with exact depth and poses.

``planes``: textured planes and their ray casting (and the tiny sliding-plane problem);
``corridor``: a mono street corridor in the Sequence interface (``docvo run analytic``);
``stereo_corridor``: a stereo corridor for training examples and tests.
"""
