"""mp4 output: frame count, size, H.264 yuv420p, atomic; stills."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.render.video import contact_sheet, probe, video_writer, write_png


def _frames(n: int, w: int, h: int):
    for k in range(n):
        frame = np.zeros((h, w, 3), np.uint8)
        frame[:, : (k + 1) * w // n] = (200, 40, 40)
        yield frame


def test_writes_h264_yuv420p_with_asked_frames_and_size(tmp_path):
    out = tmp_path / "v.mp4"
    with video_writer(out, 96, 64, 24) as sink:
        for f in _frames(17, 96, 64):
            sink.write(f)
    assert sink.frames == 17
    info = probe(out)
    assert info == {"codec": "h264", "pix_fmt": "yuv420p", "size": (96, 64), "fps": 24.0, "frames": 17}
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]  # no temporary left


@pytest.mark.parametrize("size, match", [((97, 64), "even.*try 98x64"), ((0, 64), "positive")])
def test_bad_sizes_rejected_before_writing(tmp_path, size, match):
    with pytest.raises(InputError, match=match):
        with video_writer(tmp_path / "v.mp4", *size, 30):
            pass
    assert not list(tmp_path.iterdir())


def test_failure_midway_leaves_nothing(tmp_path):
    out = tmp_path / "v.mp4"
    with pytest.raises(InputError, match=r"\(64, 96, 3\) uint8"):
        with video_writer(out, 96, 64, 30) as sink:
            sink.write(np.zeros((64, 96, 3), np.uint8))
            sink.write(np.zeros((64, 95, 3), np.uint8))
    assert not list(tmp_path.iterdir())


def test_contact_sheet_grid_and_png(tmp_path):
    frames = list(_frames(5, 64, 48))
    sheet = contact_sheet(frames, [f"t={k}" for k in range(5)], columns=2, tile_width=32)
    assert sheet.shape == (3 * 24, 2 * 32, 3)
    assert (sheet[-24:, 32:] == 255).all()  # the sixth tile is empty
    from PIL import Image

    write_png(tmp_path / "s.png", sheet)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "s.png")), sheet)
