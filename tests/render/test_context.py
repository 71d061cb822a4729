"""Headless GL: EGL starts here; failures name the missing library and its package."""
from __future__ import annotations

import pytest

from scenesit.errors import BackendError
from scenesit.render.context import _find, create_context

HAVE_OSMESA = _find("OSMesa") is not None


def test_egl_context_starts():
    ctx = create_context("egl")
    try:
        assert ctx.version_code >= 330
        assert ctx.info["GL_RENDERER"]
    finally:
        ctx.release()


def test_unknown_backend_names_the_choices(monkeypatch):
    monkeypatch.setenv("SCENESIT_GL_BACKEND", "nonexistent")
    with pytest.raises(BackendError, match=r"'nonexistent'.*auto, egl, osmesa"):
        create_context()


def test_missing_libegl_names_library_and_package(monkeypatch):
    monkeypatch.setenv("GLCONTEXT_LINUX_LIBEGL", "/nonexistent/libEGL.so.1")
    with pytest.raises(BackendError, match=r"/nonexistent/libEGL.so.1 is missing.*apt-get install libegl1"):
        create_context("egl")


@pytest.mark.skipif(HAVE_OSMESA, reason="OSMesa is installed here, so auto falls back to it")
def test_auto_without_egl_or_osmesa_names_both(monkeypatch):
    monkeypatch.setenv("GLCONTEXT_LINUX_LIBEGL", "/nonexistent/libEGL.so.1")
    with pytest.raises(BackendError) as err:
        create_context("auto")
    message = str(err.value)
    assert "\n" not in message
    assert "apt-get install libegl1" in message and "apt-get install libosmesa6" in message


@pytest.mark.skipif(not HAVE_OSMESA, reason="libOSMesa is not installed (apt-get install libosmesa6)")
def test_osmesa_renders_like_egl(person_model):
    import numpy as np

    from scenesit.render import Camera, Renderer

    cam = Camera(eye=(3, -4, 2.5), target=(0, 0, 0.8))
    images = []
    for backend in ("egl", "osmesa"):
        with Renderer(person_model, 160, 120, backend=backend) as r:
            images.append(r.render(person_model.qpos0, cam).astype(int))
    assert np.abs(images[0] - images[1]).mean() < 1.0
