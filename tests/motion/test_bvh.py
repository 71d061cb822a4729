"""BVH parsing and writing: any channel order, forward kinematics, clear one-line errors."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.motion.bvh import format_bvh, parse_bvh, read_bvh

_TWO_JOINTS = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 -5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0083333
1 2 3 0 0 0 0 0 0
1 2 3 90 0 0 90 0 0
"""


def test_parse_reads_hierarchy_channels_and_frames():
    bvh = parse_bvh(_TWO_JOINTS)
    assert [j.name for j in bvh.joints] == ["Hips", "Leg"]
    assert bvh.joints[1].channels == ("Xrotation", "Zrotation", "Yrotation")
    assert bvh.frames.shape == (2, 9) and bvh.fps == pytest.approx(120.0, rel=1e-4)
    assert np.allclose(bvh.joints[1].end_site, [0, -5, 0])


def test_forward_kinematics_applies_channels_in_file_order():
    bvh = parse_bvh(_TWO_JOINTS)
    rot, pos = bvh.global_transforms()
    assert np.allclose(pos[0, 1], [1, -8, 3])                      # hips at (1,2,3), leg 10 below
    # Frame 1: hips yaw 90 about Y, then the leg rolls 90 about its X.
    ry = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)
    rx = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)
    assert np.allclose(rot[1, 1], ry @ rx, atol=1e-12)


def test_format_parse_round_trip():
    bvh = parse_bvh(_TWO_JOINTS)
    again = parse_bvh(format_bvh(bvh))
    assert [j.channels for j in again.joints] == [j.channels for j in bvh.joints]
    assert np.allclose(again.frames, bvh.frames) and again.frame_time == pytest.approx(bvh.frame_time)


@pytest.mark.parametrize("text,message", [
    (_TWO_JOINTS.replace("    CHANNELS 3 Xrotation Zrotation Yrotation\n", ""), "no CHANNELS line"),
    (_TWO_JOINTS.replace("1 2 3 90 0 0 90 0 0\n", "1 2 3 90 0 0 90 0\n"), "missing channels"),
    (_TWO_JOINTS.replace("Zrotation Yrotation\n", "Zrotation Wrotation\n"), "unknown or missing channels"),
    (_TWO_JOINTS.replace("HIERARCHY", "HIERARCH"), "not a BVH file"),
    (_TWO_JOINTS.split("MOTION")[0], "unexpected end of file"),
    (_TWO_JOINTS.replace("Frames: 2", "Frames: x"), "MOTION"),
])
def test_bad_bvh_is_one_clear_line(text, message):
    with pytest.raises(InputError, match=message) as err:
        parse_bvh(text, source="bad.bvh")
    assert "\n" not in str(err.value) and str(err.value).startswith("bad.bvh")


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_bvh(tmp_path / "nope.bvh")
