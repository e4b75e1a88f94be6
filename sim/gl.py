"""Headless OpenGL context selection: EGL (default) or OSMesa, for pyrender.

PyOpenGL binds its platform when ``OpenGL`` is first imported, so the platform is chosen here,
before pyrender is imported. Order of precedence: the ``gl_platform`` argument, then the
``SIM_GL_PLATFORM`` environment variable, then an already set ``PYOPENGL_PLATFORM``, then EGL.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from typing import Any

PLATFORMS = ("egl", "osmesa")

_FIX = (
    "To fix: install a headless OpenGL driver -- Mesa EGL (Debian/Ubuntu: "
    "`apt-get install libegl1 libgl1-mesa-dri libgbm1`) or OSMesa (`apt-get install libosmesa6`) -- "
    "and select it with PYOPENGL_PLATFORM=egl or PYOPENGL_PLATFORM=osmesa (or SIM_GL_PLATFORM, or the "
    "gl_platform argument) before anything imports OpenGL."
)


class GLUnavailableError(RuntimeError):
    """No off-screen OpenGL context could be created; the message says how to fix it."""


def select_platform(gl_platform: str | None = None) -> str:
    """Choose and export ``PYOPENGL_PLATFORM``; returns the platform name ('egl' or 'osmesa').

    Raises:
        ValueError: unknown platform name.
        GLUnavailableError: OpenGL was already imported with a different platform.
    """
    current = os.environ.get("PYOPENGL_PLATFORM")
    wanted = gl_platform or os.environ.get("SIM_GL_PLATFORM") or current or "egl"
    wanted = wanted.lower()
    if wanted not in PLATFORMS:
        raise ValueError(f"unknown GL platform {wanted!r}; choose one of {PLATFORMS}")
    if "OpenGL" in sys.modules and (current or "").lower() != wanted:
        raise GLUnavailableError(
            f"OpenGL was already imported with PYOPENGL_PLATFORM={current!r}, so platform "
            f"{wanted!r} can no longer be selected. Set PYOPENGL_PLATFORM={wanted} in the "
            "environment before starting Python (or before importing pyrender/OpenGL)."
        )
    os.environ["PYOPENGL_PLATFORM"] = wanted
    return wanted


def import_pyrender(platform: str) -> Any:
    """Import pyrender (which loads PyOpenGL's platform); GLUnavailableError with the fix if the
    platform's library cannot be loaded."""
    try:
        import pyrender
    except Exception as exc:  # PyOpenGL fails in several ways when the library is missing
        raise GLUnavailableError(
            f"could not load OpenGL for PYOPENGL_PLATFORM={platform}: {type(exc).__name__}: {exc}. {_FIX}"
        ) from exc
    return pyrender


def preload_torch_compiler() -> None:
    """Import PyTorch's compiler stack, if PyTorch is installed, before Mesa loads llvmpipe.

    PyTorch's wheel brings Triton, which bundles its own LLVM. Once llvmpipe has loaded the system
    LLVM, a later import of Triton in the same process (``torch.optim`` imports it through
    ``torch._dynamo``) segfaults on the clashing symbols; loaded first, both coexist. ``sim`` itself
    does not use torch.
    """
    if importlib.util.find_spec("torch") is None:
        return
    try:
        import torch._dynamo  # noqa: F401
    except Exception:  # a broken torch install must not stop rendering
        pass


def create_context(width: int, height: int, platform: str) -> Any:
    """Create and make current a pyrender off-screen platform object of the given size.

    Returns the pyrender platform (``EGLPlatform`` or ``OSMesaPlatform``).
    Raises GLUnavailableError with the fix when the driver is missing or fails.
    """
    preload_torch_compiler()
    try:
        if platform == "egl":
            from pyrender.platforms import egl

            device = egl.get_device_by_index(int(os.environ.get("EGL_DEVICE_ID", "0")))
            ctx = egl.EGLPlatform(width, height, device=device)
        else:
            from pyrender.platforms.osmesa import OSMesaPlatform

            ctx = OSMesaPlatform(width, height)
        ctx.init_context()
        ctx.make_current()
    except Exception as exc:  # driver errors come as many types (ImportError, OSError, GLError...)
        raise GLUnavailableError(
            f"could not create an off-screen OpenGL context with PYOPENGL_PLATFORM={platform}: "
            f"{type(exc).__name__}: {exc}. {_FIX}"
        ) from exc
    return ctx


def current_gl_strings() -> dict[str, str]:
    """GL_RENDERER, GL_VENDOR and GL_VERSION of the current context."""
    from OpenGL import GL

    def get(name: int) -> str:
        value = GL.glGetString(name)
        return value.decode() if isinstance(value, bytes) else str(value)

    return {"renderer": get(GL.GL_RENDERER), "vendor": get(GL.GL_VENDOR), "version": get(GL.GL_VERSION)}


def destroy_context(ctx: Any, platform: str) -> None:
    """Destroy a context made by ``create_context``.

    For EGL only the context is destroyed: pyrender's ``delete_context`` also calls
    ``eglTerminate`` on the display, which all EGL contexts of the process share, and that would
    break every other live renderer (pyrender's platform ``__del__`` would do the same, so the
    platform object is disarmed here).
    """
    if platform == "egl":
        from OpenGL.EGL import eglDestroyContext, eglMakeCurrent, EGL_NO_CONTEXT, EGL_NO_SURFACE

        eglMakeCurrent(ctx._egl_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT)
        eglDestroyContext(ctx._egl_display, ctx._egl_context)
        ctx._egl_context = None
        ctx._egl_display = None  # so that the platform's __del__ does not terminate the display
    else:
        ctx.delete_context()
