"""RGB-D frames as input: back-projection in the camera frame, the floor found facing -Y."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from scenesit.errors import InputError
from scenesit.reconstruct import Intrinsics, RGBDInput, load_rgbd, load_scan, to_world

FRAMES = Path("/work/shared/realdata/rgbd_frames")
CAM = Intrinsics(525.0, 525.0, 319.5, 239.5)


def _frame(tmp_path, pitch_deg: float = 30.0, height: float = 1.4):
    """A 640x480 frame of a floor and a wall 4 m ahead, camera ``height`` m up, pitched down.

    Returns (colour path, depth path (uint16 mm), the up direction in the camera frame)."""
    a = np.radians(pitch_deg)
    up_cam = np.array([0.0, -np.cos(a), -np.sin(a)])           # world up seen from a camera pitched down
    v, u = np.mgrid[0:480, 0:640].astype(float)
    rays = np.stack([(u - CAM.cx) / CAM.fx, (v - CAM.cy) / CAM.fy, np.ones_like(u)], axis=-1)
    denom = rays @ up_cam
    t_floor = np.where(denom < -1e-6, -height / np.minimum(denom, -1e-6), np.inf)
    depth = np.minimum(t_floor, 4.0)                            # z of the ray's hit (rays have z = 1)
    depth_mm = np.round(depth * 1000).astype(np.uint16)
    color = np.full((480, 640, 3), 128, np.uint8)
    o3d.io.write_image(str(tmp_path / "c.png"), o3d.geometry.Image(color))
    o3d.io.write_image(str(tmp_path / "d.png"), o3d.geometry.Image(depth_mm))
    return tmp_path / "c.png", tmp_path / "d.png", up_cam


def test_frame_is_back_projected_and_aligned(tmp_path):
    color, depth, up_cam = _frame(tmp_path)
    scan = load_rgbd(color, depth, CAM)
    assert scan.up_hint == "-y" and scan.units_hint == "m" and scan.colors is not None
    assert 1.0 < np.median(scan.points[:, 2]) < 4.01
    world = to_world(scan)
    assert world.up_input @ up_cam > 0.999 and world.scale == 1.0
    assert np.percentile(world.points[:, 2], 1) > -0.02              # the floor at z = 0
    # through load_scan (the CLI's path) the same
    again = load_scan(color, rgbd=RGBDInput(depth=depth, intrinsics=CAM))
    assert np.array_equal(again.points, scan.points)


@pytest.mark.parametrize("change, message", [
    (dict(intrinsics=Intrinsics(525, 525, 900, 239.5)), "do not fit a 640x480 image"),
    (dict(depth="missing.png"), "no such depth image"),
    (dict(depth_scale=0.0), "--depth-scale should be a positive"),
    (dict(depth_trunc=0.1), "no depth pixel within"),
])
def test_bad_frames_are_one_line(tmp_path, change, message):
    color, depth, _ = _frame(tmp_path)
    kw = dict(depth=depth, intrinsics=CAM, depth_scale=1000.0)
    kw.update({k: (tmp_path / v if k == "depth" else v) for k, v in change.items()})
    with pytest.raises(InputError, match=message) as err:
        load_rgbd(color, kw.pop("depth"), kw.pop("intrinsics"), **kw)
    assert "\n" not in str(err.value)


def test_intrinsics_text_is_checked():
    assert Intrinsics.parse("525,525,319.5,239.5") == CAM
    with pytest.raises(InputError, match="--intrinsics should be fx,fy,cx,cy"):
        Intrinsics.parse("525,525")


@pytest.mark.skipif(not FRAMES.is_dir(), reason="real RGB-D frames not present (../shared/realdata)")
def test_real_tum_frame_through_the_cli():
    res = subprocess.run([sys.executable, "-m", "scenesit.cli", "detect-seats", str(FRAMES / "TUM_color.png"),
                          "--depth", str(FRAMES / "TUM_depth.png"), "--intrinsics", "525,525,319.5,239.5",
                          "--depth-scale", "5000", "--json"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert '"input_to_world"' in res.stdout
