"""Headless OpenGL context for MuJoCo: EGL by default, OSMesa as automatic fallback.

MuJoCo's Python bindings pick their GL backend from ``MUJOCO_GL`` when ``mujoco.GLContext`` is
first imported, and PyOpenGL fixes its platform (``PYOPENGL_PLATFORM``) when ``OpenGL`` is first
imported. This module therefore imports the backend modules (``mujoco.egl``/``mujoco.osmesa``)
itself, lazily, when the first context is created -- never at import time -- and sets both
variables then (only if the user has not set them). If EGL fails, the half-initialised PyOpenGL
modules are dropped from ``sys.modules`` and OSMesa is tried in the same process.

Backend choice: the ``backend`` argument, else ``MUJOCO_GL`` if it is ``egl`` or ``osmesa``, else
EGL then OSMesa. ``LP_NUM_THREADS`` (llvmpipe's thread count) is read by Mesa when the first
context is created; set it before calling :func:`create_context` to pin rendering to one core.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from typing import Any

__all__ = ["GLContext", "create_context", "active_backend", "BACKENDS"]

BACKENDS = ("egl", "osmesa")
_INSTALL = {
    "egl": "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri",
    "osmesa": "apt-get install -y libosmesa6",
}
_active: str | None = None


class GLContext:
    """An offscreen GL context of at least ``width`` x ``height`` pixels, made current.

    Attributes:
        backend: ``"egl"`` or ``"osmesa"``.
    """

    def __init__(self, inner: Any, backend: str) -> None:
        self._inner = inner
        self.backend = backend

    def make_current(self) -> None:
        """Make the context current on this thread."""
        self._inner.make_current()

    def free(self) -> None:
        """Release the context (idempotent)."""
        if self._inner is not None:
            try:
                self._inner.free()
            finally:
                self._inner = None


def active_backend() -> str | None:
    """The backend the first successful context used in this process (``None`` before that)."""
    return _active


def _purge_opengl() -> None:
    for name in list(sys.modules):
        if name == "OpenGL" or name.startswith("OpenGL.") or name.startswith(("mujoco.egl",
                                                                                 "mujoco.osmesa")):
            del sys.modules[name]


def _try(backend: str, width: int, height: int) -> GLContext:
    platform = os.environ.get("PYOPENGL_PLATFORM", "").lower()
    if platform and platform != backend:
        if any(n == "OpenGL" for n in sys.modules) and _active is not None:
            raise RuntimeError(f"PyOpenGL is already bound to {platform!r} in this process")
        _purge_opengl()
    os.environ["PYOPENGL_PLATFORM"] = backend
    module = importlib.import_module(f"mujoco.{backend}")
    ctx = module.GLContext(int(width), int(height))
    try:
        ctx.make_current()
    except Exception:
        ctx.free()
        raise
    return GLContext(ctx, backend)


def _preload_triton() -> None:
    """Load triton's native library before Mesa's, if triton is installed.

    Mesa's software rasteriser (llvmpipe) loads LLVM; triton (installed with CUDA builds of torch)
    bundles another LLVM. Loaded in that order, the second one crashes the process with a
    segmentation fault the first time torch imports triton (e.g. when a ``torch.optim`` optimizer
    is created after a render). Loaded triton-first, both coexist.
    """
    if "triton" in sys.modules or importlib.util.find_spec("triton") is None:
        return
    try:
        importlib.import_module("triton._C.libtriton")
    except ImportError:  # a triton without its native part cannot clash either
        pass


def create_context(width: int, height: int, backend: str | None = None) -> GLContext:
    """Create and make current an offscreen GL context.

    Args:
        width, height: the largest framebuffer in pixels the context must support.
        backend: ``"egl"``, ``"osmesa"`` or ``None`` (automatic, see the module docstring).

    Raises:
        ValueError: unknown ``backend``.
        RuntimeError: no backend works; the message lists each failure and the system packages
            to install.
    """
    global _active
    if backend is not None and backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS} or None, got {backend!r}")
    if backend is not None:
        order = [backend]
    elif _active is not None:
        order = [_active]
    else:
        env = os.environ.get("MUJOCO_GL", "").lower().strip()
        order = [env] + [b for b in BACKENDS if b != env] if env in BACKENDS else list(BACKENDS)
    _preload_triton()
    errors = []
    for name in order:
        try:
            ctx = _try(name, width, height)
        except Exception as err:  # noqa: BLE001 -- any failure means: try the next backend
            errors.append(f"{name}: {type(err).__name__}: {err}")
            continue
        if _active is None:
            _active = name
            os.environ.setdefault("MUJOCO_GL", name)
        return ctx
    hints = "; ".join(f"for {b}: {_INSTALL[b]}" for b in order)
    raise RuntimeError("no headless OpenGL backend works (" + " | ".join(errors) + "). "
                       f"Install the system packages ({hints}) or set MUJOCO_GL=egl|osmesa.")
