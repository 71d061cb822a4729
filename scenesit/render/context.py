"""Headless OpenGL contexts: EGL first, OSMesa as the fallback, and errors that name the fix.

``create_context()`` returns a standalone ``moderngl.Context`` (OpenGL >= 3.3 core) with no
window. The backend is chosen by the ``backend`` argument or the ``SCENESIT_GL_BACKEND``
environment variable: ``auto`` (default: EGL, then OSMesa), ``egl`` or ``osmesa``.
EGL runs on NVIDIA's driver where a GPU exists and on Mesa (llvmpipe, CPU) elsewhere.
When no backend works, ``BackendError`` says which system library is missing and which
Debian/Ubuntu package provides it, instead of a bare ``eglInitialize failed``.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os

from scenesit.errors import BackendError

_LOG = logging.getLogger(__name__)

BACKENDS = ("auto", "egl", "osmesa")
"""Values accepted by ``create_context(backend=...)`` and ``SCENESIT_GL_BACKEND``."""

_ENV = "SCENESIT_GL_BACKEND"
_GL_VERSION = 330
# (library short name for find_library, environment override used by glcontext, apt package).
_EGL_LIBS = (("EGL", "GLCONTEXT_LINUX_LIBEGL", "libegl1"), ("GL", "GLCONTEXT_LINUX_LIBGL", "libgl1"))
_OSMESA_LIB = ("OSMesa", "libosmesa6")
_SONAME_VERSIONS = {"EGL": ("1",), "GL": ("1",), "OSMesa": ("8", "6")}
_EGL_DRIVER_HINT = ("libEGL loaded but no EGL display started: install Mesa's drivers "
                    "(apt-get install libegl-mesa0 libgl1-mesa-dri) or the NVIDIA driver")


def create_context(backend: str | None = None):
    """Create a standalone, windowless moderngl context.

    Args:
        backend: ``auto``, ``egl`` or ``osmesa``; None reads ``SCENESIT_GL_BACKEND``
            (default ``auto``: EGL, then OSMesa).

    Returns:
        A ``moderngl.Context`` with OpenGL >= 3.3.

    Raises:
        BackendError: unknown backend name, or no backend could start; the message names the
            missing library and the apt package that provides it.
    """
    name = (backend or os.environ.get(_ENV) or "auto").strip().lower()
    if name not in BACKENDS:
        raise BackendError(f"GL backend {name!r} (argument or ${_ENV}) is not known: "
                           f"choose one of {', '.join(BACKENDS)}")
    order = ("egl", "osmesa") if name == "auto" else (name,)
    failures = []
    for candidate in order:
        try:
            ctx = _CREATORS[candidate]()
        except BackendError as exc:
            failures.append(f"{candidate}: {exc}")
            if name == "auto" and candidate == "egl":
                _LOG.info("EGL unavailable (%s); trying OSMesa", exc)
            continue
        _LOG.info("OpenGL context: %s via %s", ctx.info.get("GL_RENDERER", "?"), candidate)
        return ctx
    raise BackendError("no headless OpenGL context could start (" + "; ".join(failures) + ")")


def _find(short: str, env: str | None = None) -> str | None:
    """Path or soname of a system library that loads, honouring glcontext's override variable.

    ``find_library`` only reads the linker cache, so the usual sonames are also tried
    directly (they honour ``LD_LIBRARY_PATH``).
    """
    override = os.environ.get(env) if env else None
    if override:
        return override if _loads(override) else None
    candidates = [ctypes.util.find_library(short)] + [f"lib{short}.so.{v}" for v in _SONAME_VERSIONS[short]]
    return next((c for c in candidates if c and _loads(c)), None)


def _loads(lib: str) -> bool:
    try:
        ctypes.CDLL(lib)
    except OSError:
        return False
    return True


def _create_egl():
    """EGL through glcontext (moderngl's own backend)."""
    import moderngl

    for short, env, package in _EGL_LIBS:
        if _find(short, env) is None:
            where = os.environ.get(env) or f"lib{short}.so"
            raise BackendError(f"{where} is missing or does not load (apt-get install {package})")
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=_GL_VERSION)
    except Exception as exc:  # glcontext raises bare Exception with EGL's message.
        raise BackendError(f"{_EGL_DRIVER_HINT}; EGL said: {exc}") from exc
    return ctx


class _OSMesaLoader:
    """moderngl loader for a current OSMesa context (an off-screen RGBA buffer in memory)."""

    _ATTRIBS = (0x22, 0x1908,  # OSMESA_FORMAT: GL_RGBA (values from Mesa's GL/osmesa.h)
                0x30, 24,  # OSMESA_DEPTH_BITS
                0x33, 0x34,  # OSMESA_PROFILE: OSMESA_CORE_PROFILE
                0x36, 3, 0x37, 3,  # OSMESA_CONTEXT_MAJOR_VERSION, _MINOR_VERSION: 3.3
                0)

    def __init__(self, libpath: str) -> None:
        lib = ctypes.CDLL(libpath)
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
        lib.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                                          ctypes.c_int, ctypes.c_int]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        attribs = (ctypes.c_int * len(self._ATTRIBS))(*self._ATTRIBS)
        self._ctx = lib.OSMesaCreateContextAttribs(attribs, None)
        if not self._ctx:
            raise BackendError("OSMesaCreateContextAttribs failed (needs Mesa >= 12 with core profile)")
        # The default framebuffer is never drawn to (we render to FBOs): one pixel is enough.
        self._buffer = (ctypes.c_ubyte * 4)()
        if not lib.OSMesaMakeCurrent(self._ctx, self._buffer, 0x1401, 1, 1):  # GL_UNSIGNED_BYTE
            raise BackendError("OSMesaMakeCurrent failed")
        self._lib = lib

    def load_opengl_function(self, name: str) -> int:
        return self._lib.OSMesaGetProcAddress(name.encode()) or 0

    def __enter__(self):
        return self

    def __exit__(self, *args) -> None:
        return None

    def release(self) -> None:
        return None


def _create_osmesa():
    """OSMesa (Mesa's software renderer without a display) through moderngl's loader hook."""
    import moderngl

    short, package = _OSMESA_LIB
    libpath = _find(short)
    if libpath is None:
        raise BackendError(f"libOSMesa.so is missing (apt-get install {package})")
    loader = _OSMesaLoader(libpath)
    try:
        moderngl.init_context(loader=loader)
    except Exception as exc:
        raise BackendError(f"OSMesa context did not start: {exc}") from exc
    ctx = moderngl.get_context()
    ctx.extra = {"osmesa_loader": loader}  # Keep the OSMesa context alive with the moderngl one.
    return ctx


_CREATORS = {"egl": _create_egl, "osmesa": _create_osmesa}
