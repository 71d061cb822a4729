"""Domain errors. The CLI prints any ``ScenesitError`` as one line on stderr and exits 2."""
from __future__ import annotations


class ScenesitError(Exception):
    """A user-facing error: bad input, missing system library, impossible request."""


class InputError(ScenesitError, ValueError):
    """An input file or argument is malformed (empty, NaN, wrong format, wrong units)."""


class NoFloorError(InputError):
    """No floor plane could be found in a scan."""


class NoSeatsError(ScenesitError):
    """A room has no seat where one is required (e.g. to sit down)."""


class BackendError(ScenesitError, RuntimeError):
    """A system backend (EGL/OSMesa, ffmpeg) is missing or failed; the message says how to fix it."""
