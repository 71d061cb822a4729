"""Fixtures of the render tests: small inline MJCF scenes and run folders built from them."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from scenesit.schema import Seat, SeatsDocument, Trajectory

# A capsule "person" on a free joint (pelvis body), a box chair and a wall on a floor plane.
PERSON_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.8 0.8 0.8 1"/>
    <geom name="wall_0" type="box" pos="0 4 1.2" size="4 0.05 1.2" rgba="0.9 0.9 0.85 1"/>
    <body name="chair" pos="1.5 1 0.225">
      <geom name="chair_seat" type="box" size="0.22 0.22 0.225" rgba="0.5 0.35 0.2 1"/>
    </body>
    <body name="h0_pelvis" pos="0 0 1">
      <freejoint/>
      <geom name="h0_torso" type="capsule" size="0.15 0.4" rgba="1 0 0 1"/>
      <geom name="h0_head" type="sphere" pos="0 0 0.65" size="0.12" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>
"""

# One red box of half size 0.2 m centred at the world origin's (0, 0, 1) on a free joint; no floor.
RED_BOX_XML = """
<mujoco>
  <worldbody>
    <body name="box" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.2 0.2 0.2" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture
def person_model() -> mujoco.MjModel:
    """PERSON_XML compiled: nq = 7 (the person's free joint)."""
    return mujoco.MjModel.from_xml_string(PERSON_XML)


@pytest.fixture
def red_box_model() -> mujoco.MjModel:
    """RED_BOX_XML compiled."""
    return mujoco.MjModel.from_xml_string(RED_BOX_XML)


@pytest.fixture
def make_run():
    """``make_run(folder, *, n=30, fps=30.0, nq_extra=0) -> folder``: write a run folder."""
    return _make_run


def walk_qpos(model: mujoco.MjModel, n: int) -> np.ndarray:
    """(n, nq) frames of the person moving from x = -1 to x = 1."""
    q = np.tile(model.qpos0, (n, 1))
    q[:, 0] = np.linspace(-1.0, 1.0, n)
    return q


def _make_run(folder: Path, *, n: int = 30, fps: float = 30.0, nq_extra: int = 0) -> Path:
    """A run folder: scene.xml, trajectory.npz (n frames at fps), seats.json.

    ``nq_extra`` adds columns to qpos, making a trajectory recorded in another scene.
    """
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scene.xml").write_text(PERSON_XML)
    model = mujoco.MjModel.from_xml_string(PERSON_XML)
    q = walk_qpos(model, n)
    if nq_extra:
        q = np.hstack([q, np.zeros((n, nq_extra))])
    Trajectory(qpos=q, time=np.arange(n) / fps, fps=fps).save(folder / "trajectory.npz")
    seat = Seat(id=0, object_id=0, kind="chair", center=[1.5, 1.0, 0.45], forward=[-1, 0, 0],
                size=[0.44, 0.44], height=0.45, has_backrest=False)
    SeatsDocument(input="test", seats=[seat]).save(folder / "seats.json")
    return folder
