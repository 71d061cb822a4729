"""Video and still outputs: H.264 mp4 (yuv420p, plays in browsers), thumbnail and contact sheet PNGs.

Every output is written to a temporary sibling and renamed when complete (``scenesit.atomic``),
so a failed or interrupted render leaves no half-written file behind.
"""
from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from scenesit.atomic import atomic_path
from scenesit.errors import BackendError, InputError


@dataclass(frozen=True)
class VideoParams:
    """Encoder settings (libx264 through imageio-ffmpeg's bundled ffmpeg)."""

    crf: int = 20  # constant rate factor: 0 lossless .. 51 worst; 18-23 looks clean
    preset: str = "veryfast"  # x264 speed/size trade-off; encoding shares the CPU with rendering


def check_video_size(width: int, height: int) -> None:
    """Raise InputError unless ``width`` x ``height`` pixels can be H.264 yuv420p (positive, even)."""
    if width <= 0 or height <= 0:
        raise InputError(f"video size should be positive: got {width}x{height}")
    if width % 2 or height % 2:
        even = f"{width + width % 2}x{height + height % 2}"
        raise InputError(f"video size should be even on both sides for H.264 yuv420p: got "
                         f"{width}x{height} (try {even})")


@contextlib.contextmanager
def video_writer(path: str | os.PathLike, width: int, height: int, fps: float,
                 params: VideoParams = VideoParams()) -> Iterator["_Sink"]:
    """Open an mp4 for writing frames; the file appears at ``path`` only once complete.

    Args:
        path: output .mp4 file.
        width, height: frame size in pixels (even).
        fps: frames per second.
        params: encoder settings.

    Yields:
        An object with ``write(frame)`` taking (H, W, 3) uint8 RGB, and ``frames`` (count).

    Raises:
        InputError: odd or non-positive size, fps not positive. BackendError: ffmpeg failed.
    """
    import imageio_ffmpeg

    check_video_size(width, height)
    if not fps > 0:
        raise InputError(f"video fps should be positive: got {fps}")
    with atomic_path(path) as tmp:
        gen = imageio_ffmpeg.write_frames(
            str(tmp), (width, height), fps=float(fps), codec="libx264", pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p", quality=None, macro_block_size=2, ffmpeg_log_level="error",
            output_params=["-preset", params.preset, "-crf", str(params.crf), "-movflags", "+faststart"])
        try:
            gen.send(None)  # starts ffmpeg
        except (OSError, RuntimeError) as exc:
            raise BackendError(f"ffmpeg did not start: {exc}") from exc
        sink = _Sink(gen, width, height)
        try:
            yield sink
        finally:
            try:
                gen.close()
            except (OSError, RuntimeError) as exc:
                raise BackendError(f"ffmpeg failed while finishing {path}: {exc}") from exc


class _Sink:
    """Feeds frames to an imageio-ffmpeg generator, checking their shape."""

    def __init__(self, gen, width: int, height: int) -> None:
        self._gen, self._shape, self.frames = gen, (height, width, 3), 0

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 RGB frame."""
        if frame.shape != self._shape or frame.dtype != np.uint8:
            raise InputError(f"video frame should be {self._shape} uint8: got {frame.shape} {frame.dtype}")
        try:
            self._gen.send(np.ascontiguousarray(frame))
        except (OSError, RuntimeError, BrokenPipeError) as exc:
            raise BackendError(f"ffmpeg stopped accepting frames: {exc}") from exc
        self.frames += 1


def write_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 RGB image to a PNG file atomically."""
    from PIL import Image

    with atomic_path(path) as tmp:
        Image.fromarray(np.asarray(image, np.uint8)).save(tmp, format="PNG")


def contact_sheet(frames: list[np.ndarray], labels: list[str], *, columns: int = 4,
                  tile_width: int = 320) -> np.ndarray:
    """A grid of downscaled frames, each labelled (e.g. with its time).

    Args:
        frames: (H, W, 3) uint8 RGB images of one size.
        labels: one short text per frame, drawn in its top-left corner.
        columns: tiles per row.
        tile_width: width of each tile in pixels (height keeps the aspect).

    Returns:
        (rows * tile_h, columns * tile_width, 3) uint8 image; unused tiles are white.
    """
    from PIL import Image, ImageDraw

    if not frames:
        raise InputError("contact sheet needs at least one frame")
    h, w = frames[0].shape[:2]
    tile_h = max(1, round(tile_width * h / w))
    rows = -(-len(frames) // columns)
    sheet = Image.new("RGB", (columns * tile_width, rows * tile_h), (255, 255, 255))
    for k, (frame, label) in enumerate(zip(frames, labels)):
        tile = Image.fromarray(frame).resize((tile_width, tile_h), Image.Resampling.BILINEAR)
        draw = ImageDraw.Draw(tile)
        draw.rectangle((0, 0, 7 * len(label) + 8, 16), fill=(0, 0, 0))
        draw.text((4, 2), label, fill=(255, 255, 255))
        sheet.paste(tile, ((k % columns) * tile_width, (k // columns) * tile_h))
    return np.asarray(sheet)


def probe(path: str | os.PathLike) -> dict:
    """Codec, pixel format, size, fps and frame count of a video (decoded with the bundled ffmpeg).

    Returns:
        dict with ``codec`` (e.g. 'h264'), ``pix_fmt`` (e.g. 'yuv420p'), ``size`` (W, H),
        ``fps`` and ``frames`` (counted by decoding).
    """
    import imageio_ffmpeg

    path = Path(path)
    if not path.is_file():
        raise InputError(f"video file not found: {path}")
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    reader.close()
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    return {"codec": meta.get("codec"), "pix_fmt": str(meta.get("pix_fmt", "")).split("(")[0],
            "size": tuple(meta["size"]), "fps": float(meta["fps"]), "frames": int(frames)}
