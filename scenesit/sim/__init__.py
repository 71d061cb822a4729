"""sim stage: the humanoid model and MuJoCo scene assembly."""
from scenesit.sim.humanoid import QPOS_SIZE
from scenesit.sim.humanoid import HumanoidIndex
from scenesit.sim.humanoid import add_humanoids
from scenesit.sim.humanoid import floor_spec
from scenesit.sim.humanoid import humanoid_spec
from scenesit.sim.humanoid import root_qpos
from scenesit.sim.humanoid import set_pose
from scenesit.sim.humanoid import sitting_qpos
from scenesit.sim.humanoid import standing_angles
from scenesit.sim.humanoid import standing_qpos
from scenesit.sim.scene import SceneBody
from scenesit.sim.scene import build_scene_spec
from scenesit.sim.scene_io import load_scene
from scenesit.sim.scene_io import write_scene

__all__ = [
    "QPOS_SIZE",
    "HumanoidIndex",
    "SceneBody",
    "build_scene_spec",
    "load_scene",
    "write_scene",
    "add_humanoids",
    "floor_spec",
    "humanoid_spec",
    "root_qpos",
    "set_pose",
    "sitting_qpos",
    "standing_angles",
    "standing_qpos",
]
