"""The shipped reference clips (package data in ``scenesit/motion/clips/``) and how to rebuild them.

``python -m scenesit.motion`` regenerates every clip from ``authored`` (a few seconds).
"""
from __future__ import annotations

from pathlib import Path

from scenesit.errors import InputError
from scenesit.motion.clip import MotionClip

CLIP_NAMES = ("walk", "left-turn", "right-turn", "sit", "stop", "step-back")
"""The subtasks' clips: the paper's four in its order, then ``stop`` (walk to standing still) and
``step-back`` (0.3 m back, standing to standing)."""
HOLISTIC = ("walk", "stop", "left-turn", "left-turn", "sit")
"""The holistic clip of the paper's non-hierarchical baselines, composed of the shipped clips: one walk
cycle (1.98 m), stop (0.62 m), a half turn (two quarter turns left), sit."""
CLIPS_DIR = Path(__file__).parent / "clips"
"""Where the shipped ``<name>.npz`` clips live."""


def build_clip(name: str, kin=None) -> MotionClip:
    """Author clip ``name`` from scratch (``authored``), with the default parameters.

    Raises:
        InputError: unknown name.
    """
    from scenesit.motion import authored
    builders = {"walk": authored.walk_clip, "left-turn": authored.left_turn_clip,
                "right-turn": authored.right_turn_clip, "sit": authored.sit_clip, "stop": authored.stop_clip,
                "step-back": authored.step_back_clip}
    if name not in builders:
        raise InputError(f"unknown clip {name!r}: expected one of {', '.join(CLIP_NAMES)}")
    return builders[name](kin=kin)


def holistic_clip() -> MotionClip:
    """The walk -> stop -> half turn -> sit clip (``HOLISTIC``) of the non-hierarchical baselines, joined
    by ``clip.concatenate``."""
    from scenesit.motion.clip import concatenate
    return concatenate([load_clip(n) for n in HOLISTIC], "holistic")


def load_clip(name: str) -> MotionClip:
    """The shipped clip ``name`` (one of ``CLIP_NAMES``, or ``holistic``: ``holistic_clip``).

    Raises:
        InputError: unknown name, or the clip file is missing (rebuild with
            ``python -m scenesit.motion``).
    """
    if name == "holistic":
        return holistic_clip()
    if name not in CLIP_NAMES:
        raise InputError(f"unknown clip {name!r}: expected one of {', '.join(CLIP_NAMES)} or a .bvh file")
    path = CLIPS_DIR / f"{name}.npz"
    if not path.is_file():
        raise InputError(f"shipped clip {path} is missing: rebuild it with `python -m scenesit.motion`")
    return MotionClip.load(path)


def regenerate_clips(out_dir: str | Path = CLIPS_DIR) -> list[Path]:
    """Author every clip and write ``<out_dir>/<name>.npz``; returns the paths."""
    from scenesit.motion.kinematics import HumanoidKinematics
    kin = HumanoidKinematics()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in CLIP_NAMES:
        path = out_dir / f"{name}.npz"
        build_clip(name, kin).save(path)
        paths.append(path)
    return paths
