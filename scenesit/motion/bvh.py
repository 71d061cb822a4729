"""BVH (Biovision hierarchy) files: parse, evaluate forward kinematics, write.

Conventions of the format, as Blender and MotionBuilder read it: each joint's ``OFFSET`` is
its origin in the parent frame in the rest pose; rotation channels (degrees) apply in the
order listed, intrinsically (``R = R_c1 @ R_c2 @ R_c3``); position channels add to the
offset. The skeleton's axes and units are whatever the file uses (CMU: Y up, about
1/0.45 inch units; Mixamo: Y up, centimetres); ``scenesit.motion.retarget`` sorts that out.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.motion.rotations import axis_rotation

_ROT = {"xrotation": 0, "yrotation": 1, "zrotation": 2}
_POS = {"xposition": 0, "yposition": 1, "zposition": 2}
_CANON = {"xrotation": "Xrotation", "yrotation": "Yrotation", "zrotation": "Zrotation",
          "xposition": "Xposition", "yposition": "Yposition", "zposition": "Zposition"}


@dataclass
class BvhJoint:
    """One joint of a BVH hierarchy.

    Attributes:
        name: joint name as written in the file.
        parent: index of the parent joint, -1 for the root.
        offset: (3,) float64, origin in the parent frame, file units.
        channels: channel names in file order (canonical case, e.g. "Zrotation").
        end_site: (3,) float64 offset of an ``End Site`` child, or None.
    """

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[str, ...]
    end_site: np.ndarray | None = None


@dataclass
class Bvh:
    """A parsed BVH file.

    Attributes:
        joints: joints in file order (parents before children).
        frame_time: seconds per frame.
        frames: (F, C) float64 channel values (degrees for rotations, file units for positions).
    """

    joints: list[BvhJoint]
    frame_time: float
    frames: np.ndarray

    @property
    def fps(self) -> float:
        """Frames per second."""
        return 1.0 / self.frame_time

    def index(self, name: str) -> int:
        """Index of the joint called ``name`` (exact match)."""
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise KeyError(name)

    def children(self, i: int) -> list[int]:
        """Indices of joint ``i``'s children."""
        return [k for k, j in enumerate(self.joints) if j.parent == i]

    def _channel_starts(self) -> list[int]:
        starts, n = [], 0
        for j in self.joints:
            starts.append(n)
            n += len(j.channels)
        return starts

    def local_transforms(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-frame local rotation and translation of every joint.

        Returns:
            rotations (F, J, 3, 3) float64 in the parent frame, and translations (F, J, 3)
            float64 (offset plus any position channels), file units.
        """
        n_frames = self.frames.shape[0]
        rot = np.tile(np.eye(3), (n_frames, len(self.joints), 1, 1))
        trans = np.zeros((n_frames, len(self.joints), 3))
        for j, (joint, start) in enumerate(zip(self.joints, self._channel_starts())):
            trans[:, j] = joint.offset
            for c, channel in enumerate(joint.channels):
                values = self.frames[:, start + c]
                key = channel.lower()
                if key in _POS:
                    trans[:, j, _POS[key]] += values
                else:
                    rot[:, j] = rot[:, j] @ axis_rotation(np.eye(3)[_ROT[key]], np.radians(values))
        return rot, trans

    def global_transforms(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-frame world rotation (F, J, 3, 3) and position (F, J, 3) of every joint, file frame."""
        rot_l, trans_l = self.local_transforms()
        rot_g, pos_g = np.empty_like(rot_l), np.empty_like(trans_l)
        for j, joint in enumerate(self.joints):
            if joint.parent < 0:
                rot_g[:, j], pos_g[:, j] = rot_l[:, j], trans_l[:, j]
            else:
                p = joint.parent
                rot_g[:, j] = rot_g[:, p] @ rot_l[:, j]
                pos_g[:, j] = pos_g[:, p] + np.einsum("fab,fb->fa", rot_g[:, p], trans_l[:, j])
        return rot_g, pos_g

    def rest_positions(self) -> np.ndarray:
        """(J, 3) float64 joint positions in the rest pose (all channels zero), file frame."""
        pos = np.zeros((len(self.joints), 3))
        for j, joint in enumerate(self.joints):
            pos[j] = joint.offset + (pos[joint.parent] if joint.parent >= 0 else 0.0)
        return pos


def read_bvh(path: str | os.PathLike) -> Bvh:
    """Parse a BVH file.

    Raises:
        InputError: the file is missing or malformed (one line saying where and what).
    """
    path = Path(path)
    try:
        text = path.read_text(errors="replace")
    except FileNotFoundError as exc:
        raise InputError(f"BVH file not found: {path}") from exc
    return parse_bvh(text, source=path.name)


class _Tokens:
    """Whitespace tokens of a BVH file with a cursor; errors name the file."""

    def __init__(self, text: str, source: str) -> None:
        self.items, self.pos, self.source = text.split(), 0, source

    def fail(self, msg: str) -> InputError:
        return InputError(f"{self.source}: {msg}")

    def take(self) -> str:
        if self.pos >= len(self.items):
            raise self.fail("unexpected end of file in HIERARCHY")
        self.pos += 1
        return self.items[self.pos - 1]

    def expect(self, word: str, what: str) -> None:
        if self.take().upper() != word.upper():
            raise self.fail(what)

    def floats(self, n: int, what: str) -> np.ndarray:
        try:
            return np.array([float(self.take()) for _ in range(n)])
        except ValueError:
            raise self.fail(f"{what} should be {n} numbers") from None


def parse_bvh(text: str, *, source: str = "<bvh>") -> Bvh:
    """Parse BVH text (see ``read_bvh``)."""
    tok = _Tokens(text, source)
    if not tok.items or tok.items[0].upper() != "HIERARCHY":
        raise tok.fail("not a BVH file (it should start with HIERARCHY)")
    tok.pos = 1
    joints: list[BvhJoint] = []
    stack: list[int] = []
    while True:
        word = tok.take()
        up = word.upper()
        if up in ("ROOT", "JOINT"):
            if (up == "ROOT") != (not stack):
                raise tok.fail(f"{word} at the wrong level")
            joints.append(_parse_joint(tok, stack[-1] if stack else -1))
            stack.append(len(joints) - 1)
        elif up == "END":
            tok.take()  # "Site"
            tok.expect("{", "End Site should hold an OFFSET")
            tok.expect("OFFSET", "End Site should hold an OFFSET")
            end = tok.floats(3, "End Site OFFSET")
            tok.expect("}", "End Site: expected '}'")
            if stack:
                joints[stack[-1]].end_site = end
        elif word == "}":
            if not stack:
                raise tok.fail("unbalanced '}'")
            stack.pop()
        elif up == "MOTION":
            break
        else:
            raise tok.fail(f"unexpected {word!r} in HIERARCHY")
    if stack or not joints:
        raise tok.fail("HIERARCHY is incomplete")
    frames, frame_time = _parse_motion(tok.items[tok.pos:], sum(len(j.channels) for j in joints), tok.fail)
    return Bvh(joints, frame_time, frames)


def _parse_joint(tok: _Tokens, parent: int) -> BvhJoint:
    """The name, OFFSET and CHANNELS of a ROOT or JOINT (after its keyword)."""
    name = tok.take()
    tok.expect("{", f"joint {name!r}: expected '{{'")
    tok.expect("OFFSET", f"joint {name!r} has no OFFSET")
    offset = tok.floats(3, f"OFFSET of {name!r}")
    tok.expect("CHANNELS", f"joint {name!r} has no CHANNELS line (missing channels)")
    try:
        n_ch = int(tok.take())
    except ValueError:
        raise tok.fail(f"joint {name!r}: CHANNELS should start with a count") from None
    channels = tuple(tok.take() for _ in range(n_ch))
    bad = [c for c in channels if c.lower() not in _CANON]
    if bad or n_ch == 0:
        raise tok.fail(f"joint {name!r}: unknown or missing channels {bad or channels}")
    return BvhJoint(name, parent, offset, tuple(_CANON[c.lower()] for c in channels))


def _parse_motion(tokens: list[str], n_channels: int, fail) -> tuple[np.ndarray, float]:
    """Frames (F, C) and the frame time from the tokens after MOTION."""
    head = [t.lower() for t in tokens[:5]]
    if len(head) < 5 or head[0] != "frames:" or head[2] != "frame" or head[3] != "time:":
        raise fail("MOTION should start with 'Frames: N' and 'Frame Time: S'")
    try:
        n_frames, frame_time = int(tokens[1]), float(tokens[4])
        values = np.array(tokens[5:], dtype=np.float64)
    except ValueError:
        raise fail("MOTION holds a value that is not a number") from None
    if n_frames <= 0 or not frame_time > 0:
        raise fail(f"MOTION should have Frames > 0 and Frame Time > 0: got {n_frames}, {frame_time}")
    if values.size != n_frames * n_channels:
        raise fail(f"MOTION has {values.size} values but {n_frames} frames x {n_channels} channels need "
                   f"{n_frames * n_channels} (missing channels?)")
    if not np.all(np.isfinite(values)):
        raise fail("MOTION holds NaN or infinite values")
    return values.reshape(n_frames, n_channels), frame_time


def format_bvh(bvh: Bvh) -> str:
    """BVH text of ``bvh`` (tabs, 6 decimals)."""
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> None:
        joint, ind = bvh.joints[j], "\t" * depth
        lines.append(f"{ind}{'ROOT' if joint.parent < 0 else 'JOINT'} {joint.name}")
        lines.append(f"{ind}{{")
        lines.append(f"{ind}\tOFFSET {_fmt(joint.offset)}")
        lines.append(f"{ind}\tCHANNELS {len(joint.channels)} {' '.join(joint.channels)}")
        kids = bvh.children(j)
        for k in kids:
            emit(k, depth + 1)
        if not kids:
            end = joint.end_site if joint.end_site is not None else np.zeros(3)
            lines.extend([f"{ind}\tEnd Site", f"{ind}\t{{", f"{ind}\t\tOFFSET {_fmt(end)}", f"{ind}\t}}"])
        lines.append(f"{ind}}}")

    for root in (j for j, joint in enumerate(bvh.joints) if joint.parent < 0):
        emit(root, 0)
    lines += ["MOTION", f"Frames: {bvh.frames.shape[0]}", f"Frame Time: {bvh.frame_time:.8f}"]
    lines += [_fmt(row) for row in bvh.frames]
    return "\n".join(lines) + "\n"


def write_bvh(bvh: Bvh, path: str | os.PathLike) -> None:
    """Write ``bvh`` to ``path`` atomically."""
    from scenesit.atomic import write_text
    write_text(path, format_bvh(bvh))


def _fmt(values) -> str:
    return " ".join(f"{v:.6f}" for v in np.asarray(values, dtype=np.float64).reshape(-1))
