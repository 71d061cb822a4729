"""motion stage: reference clips (format, authored clips, checks), BVH import/retargeting and export,
kinematic playback into run folders.

Heavy pieces (MuJoCo models for IK, scipy) load on first use of the submodules.
"""
from scenesit.motion.clip import MotionClip
from scenesit.motion.library import CLIP_NAMES
from scenesit.motion.library import load_clip

__all__ = [
    "CLIP_NAMES",
    "MotionClip",
    "load_clip",
]
