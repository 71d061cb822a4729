"""`scenesit render RUN --out video.mp4`: the video and stills, and one-line errors."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from scenesit.render.video import probe


def _cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scenesit.cli", "render", *args], capture_output=True,
                          text=True, timeout=120, env={**os.environ, "OMP_NUM_THREADS": "1", **(env or {})})


def test_render_writes_video_and_stills(tmp_path, make_run):
    run = make_run(tmp_path / "run", n=40, fps=60.0)  # 0.65 s at 60 fps -> 20 frames at 30 fps
    out = tmp_path / "out" / "video.mp4"
    res = _cli(str(run), "--out", str(out), "--size", "160x120", "--camera", "follow", "--json")
    assert res.returncode == 0, res.stderr
    report = json.loads(res.stdout)
    assert report["frames"] == 20 and report["size"] == [160, 120]
    assert probe(out) == {"codec": "h264", "pix_fmt": "yuv420p", "size": (160, 120), "fps": 30.0, "frames": 20}
    assert (tmp_path / "out" / "video.png").is_file() and (tmp_path / "out" / "video_sheet.png").is_file()


@pytest.mark.parametrize("extra, message", [
    ((), "trajectory has 10 positions per frame but the model has nq = 7"),
    (("--size", "0x480"), "--size should be positive"),
    (("--size", "641x480"), "even on both sides"),
])
def test_bad_input_is_one_line_and_leaves_nothing(tmp_path, make_run, extra, message):
    run = make_run(tmp_path / "run", n=5, nq_extra=3 if not extra else 0)
    out = tmp_path / "out" / "video.mp4"
    res = _cli(str(run), "--out", str(out), *extra)
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1 and message in res.stderr, res.stderr
    assert not out.exists() and not (out.parent.exists() and list(out.parent.iterdir()))


def test_missing_gl_backend_is_one_line(tmp_path, make_run):
    run = make_run(tmp_path / "run", n=3)
    out = tmp_path / "video.mp4"
    res = _cli(str(run), "--out", str(out), env={"SCENESIT_GL_BACKEND": "nonexistent"})
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1 and "auto, egl, osmesa" in res.stderr
    assert not out.exists()
