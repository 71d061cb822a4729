"""Auto framing steps around furniture that would hide the person."""
from __future__ import annotations

import mujoco
import numpy as np

from scenesit.render.camera import frame_action
from scenesit.render.occlusion import furniture_occlusion
from scenesit.render.timeline import action_extent

_SCENE = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1"/>
    <geom name="wall_0" type="box" pos="0 -6 1.2" size="8 0.05 1.2"/>
    {cabinet}
    <body name="h0_pelvis" pos="0 0 1">
      <freejoint/>
      <geom type="capsule" size="0.15 0.4"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_only_static_furniture_counts(red_box_model):
    assert furniture_occlusion(red_box_model) is None
    assert furniture_occlusion(mujoco.MjModel.from_xml_string(_SCENE.format(cabinet=""))) is None


def test_auto_framing_avoids_a_cabinet_in_the_way():
    bare = mujoco.MjModel.from_xml_string(_SCENE.format(cabinet=""))
    extent = action_extent(bare, np.tile(bare.qpos0, (5, 1)))
    default = frame_action(extent, 4 / 3)
    # A tall cabinet half way between the person and the default camera.
    mid = (np.asarray(default.eye) + np.asarray(default.target)) / 2
    cabinet = f'<geom name="cabinet" type="box" pos="{mid[0]} {mid[1]} 1.5" size="0.5 0.5 1.5"/>'
    model = mujoco.MjModel.from_xml_string(_SCENE.format(cabinet=cabinet))
    hidden = furniture_occlusion(model)
    person = extent.points
    assert hidden(np.asarray(default.eye), person) == 1.0
    chosen = frame_action(extent, 4 / 3, occlusion=hidden)
    assert hidden(np.asarray(chosen.eye), person) == 0.0
    assert np.linalg.norm(np.subtract(chosen.eye, default.eye)) > 1.0
    assert np.allclose(chosen.target, default.target)
