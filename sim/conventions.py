"""The one place where OpenGL/pyrender camera frames are converted to OpenCV frames.

OpenGL camera: x right, y up, z backward. OpenCV camera: x right, y down, z forward.
Both are right-handed and differ by a rotation of pi about x: ``p_gl = D @ p_cv`` with
``D = diag(1, -1, -1, 1)`` (D is its own inverse), hence

    T_w_cv = T_w_gl @ D        and        T_w_gl = T_w_cv @ D.
"""

from __future__ import annotations

import numpy as np

#: ``T_gl_cv``: maps OpenCV camera coordinates to OpenGL camera coordinates (and back: D = D^-1).
GL_FROM_CV = np.diag([1.0, -1.0, -1.0, 1.0])


def gl_pose_from_cv(T_w_c: np.ndarray) -> np.ndarray:
    """OpenCV camera-to-world pose (..., 4, 4) -> OpenGL camera-to-world pose (..., 4, 4)."""
    return np.asarray(T_w_c, dtype=np.float64) @ GL_FROM_CV

