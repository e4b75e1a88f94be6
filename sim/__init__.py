"""sim: off-screen rendered, procedural, seeded scenes with exact ground truth.

Conventions (see ``docs/CONVENTIONS.md``): camera frames are OpenCV (x right, y down, z forward),
poses are camera-to-world ``T_w_c`` (4x4), depth is planar z in metres with 0 meaning "no
geometry", integer pixel coordinates are pixel centres, images are float32 RGB in [0, 1].

Importing ``sim`` (or ``sim.writer``) never imports OpenGL: the renderer (``sim.render``) loads
pyrender lazily, after choosing the headless GL platform (``sim.gl``).  Rendered sequences are
written in the KITTI odometry layout (``sim.writer``) and read back by ``docvo.data.kitti``.

``sim`` never imports ``docvo``.
"""
