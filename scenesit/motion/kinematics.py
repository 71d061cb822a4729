"""Forward and inverse kinematics of one humanoid standing on a floor, through MuJoCo.

``HumanoidKinematics`` owns a model of the floor plus one humanoid (whose qpos block is the
whole model's qpos, the layout of ``MotionClip``). ``forward`` runs ``mj_kinematics`` and
``mj_comPos``; ``solve`` is a damped Gauss-Newton whole-body IK over weighted tasks (foot
poses, centre of mass, root pose) regularised toward a reference posture, with joint limits.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from scenesit.motion.rotations import quat_conj, quat_mul, quat_to_rotvec
from scenesit.sim import humanoid_constants as hc
from scenesit.sim.humanoid import HumanoidIndex, add_humanoids, floor_spec

FEET = ("left", "right")
"""Foot order everywhere in this package (as ``humanoid_constants.FOOT_BODIES``)."""


@dataclass(frozen=True)
class FootTarget:
    """Where a foot body (its ankle joint frame) should be.

    Attributes:
        pos: (3,) float64, world frame, metres: the ankle joint position.
        quat: (4,) float64 wxyz, world frame: the foot body orientation.
    """

    pos: np.ndarray
    quat: np.ndarray


@dataclass(frozen=True)
class IKWeights:
    """Task weights of ``HumanoidKinematics.solve`` (dimensionless, relative)."""

    foot_pos: float = 100.0      # per metre of ankle position error
    foot_rot: float = 30.0       # per radian of foot orientation error
    com: float = 30.0            # per metre of horizontal CoM error
    root_pos: float = 50.0       # per metre of root position error
    root_rot: float = 10.0       # per radian of root orientation error
    posture: float = 0.05        # pull toward the reference posture, per radian
    damping: float = 1e-3        # Levenberg-Marquardt damping


class HumanoidKinematics:
    """A floor plus one humanoid; the model's qpos is one humanoid's 28 entries."""

    def __init__(self) -> None:
        spec = floor_spec()
        (prefix,) = add_humanoids(spec, 1)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.index = HumanoidIndex.from_model(self.model, prefix)
        if self.index.root_qpos != 0 or self.model.nq != 7 + hc.N_JOINTS:
            raise RuntimeError("the kinematics model should hold one humanoid and nothing else")
        self.foot_bodies = np.array([mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"{prefix}{s}_foot")
                                     for s in FEET])
        self.pelvis = self.index.pelvis_body
        self._geoms = self.index.geoms  # sorted geom ids of the humanoid
        self._lo = self.model.jnt_range[1:, 0].copy()
        self._hi = self.model.jnt_range[1:, 1].copy()

    # ---------------------------------------------------------------- forward kinematics
    def forward(self, qpos: np.ndarray) -> None:
        """Pose the body at ``qpos`` (28,) and compute positions and the centre of mass."""
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def com(self) -> np.ndarray:
        """(3,) float64 whole-body centre of mass, world frame, metres (after ``forward``)."""
        return self.data.subtree_com[self.pelvis].copy()

    def sole_corners(self) -> np.ndarray:
        """(2, 4, 3) float64 sole corners of the left and right foot, world frame, metres."""
        out = np.empty((2, 4, 3))
        for f, g in enumerate(self.index.foot_geoms):
            half = self.model.geom_size[g]
            local = np.array([[sx * half[0], sy * half[1], -half[2]] for sx in (-1, 1) for sy in (-1, 1)])
            out[f] = self.data.geom_xpos[g] + local @ self.data.geom_xmat[g].reshape(3, 3).T
        return out

    def lowest_points(self) -> np.ndarray:
        """(m,) float64 lowest z of every humanoid geom, world metres (capsule, sphere, box)."""
        z = np.empty(len(self._geoms))
        for k, g in enumerate(self._geoms):
            size, mat = self.model.geom_size[g], self.data.geom_xmat[g].reshape(3, 3)
            kind = self.model.geom_type[g]
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                z[k] = self.data.geom_xpos[g][2] - np.abs(mat[2]) @ size
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                z[k] = self.data.geom_xpos[g][2] - abs(mat[2, 2]) * size[1] - size[0]
            else:
                z[k] = self.data.geom_xpos[g][2] - size[0]
        return z

    def pelvis_bottom(self) -> float:
        """Lowest z of the pelvis capsule, world metres (after ``forward``)."""
        return float(self.lowest_points()[np.searchsorted(self._geoms, self.index.pelvis_geoms[0])])

    def foot_pose(self, foot: int) -> FootTarget:
        """Current pose of foot ``foot`` (0 left, 1 right) as a ``FootTarget``."""
        b = self.foot_bodies[foot]
        return FootTarget(self.data.xpos[b].copy(), self.data.xquat[b].copy())

    # ---------------------------------------------------------------- inverse kinematics
    def solve(self, qpos: np.ndarray, *, feet: dict[int, FootTarget] | None = None,
              com_box: np.ndarray | None = None, root: np.ndarray | None = None,
              reference: np.ndarray | None = None, free_root: bool = False,
              weights: IKWeights = IKWeights(), iterations: int = 30) -> np.ndarray:
        """Whole-body IK from ``qpos``: meet the tasks, stay near ``reference``.

        Args:
            qpos: (28,) start pose.
            feet: foot index (0 left, 1 right) -> target pose of its ankle frame.
            com_box: (2, 2) [[x_lo, y_lo], [x_hi, y_hi]] world metres: keep the horizontal centre
                of mass inside this box (a one-sided task, active only where violated).
            root: (7,) target root pose (used when ``free_root``).
            reference: (28,) posture the solution is pulled toward (default: ``qpos``).
            free_root: let the root move; else it stays at ``qpos[:7]``.
            weights: task weights.
            iterations: Gauss-Newton steps.

        Returns:
            (28,) float64 solved pose, joints inside their limits.
        """
        m, d = self.model, self.data
        q = np.array(qpos, dtype=np.float64)
        ref = q.copy() if reference is None else np.asarray(reference, dtype=np.float64)
        active = np.arange(m.nv) if free_root else np.arange(6, m.nv)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for _ in range(iterations):
            self.forward(q)
            rows, errs = [], []
            for foot, target in (feet or {}).items():
                b = self.foot_bodies[foot]
                mujoco.mj_jacBody(m, d, jacp, jacr, b)
                rows += [weights.foot_pos * jacp, weights.foot_rot * jacr]
                rot_err = quat_to_rotvec(quat_mul(target.quat, quat_conj(d.xquat[b])))
                errs += [weights.foot_pos * (target.pos - d.xpos[b]), weights.foot_rot * rot_err]
            if com_box is not None:
                com = d.subtree_com[self.pelvis][:2]
                err = np.clip(com, com_box[0], com_box[1]) - com
                mujoco.mj_jacSubtreeCom(m, d, jacp, self.pelvis)
                rows.append(weights.com * jacp[:2] * (err != 0)[:, None])
                errs.append(weights.com * err)
            if root is not None and free_root:
                mujoco.mj_jacBody(m, d, jacp, jacr, self.pelvis)
                rows += [weights.root_pos * jacp, weights.root_rot * jacr]
                rot_err = quat_to_rotvec(quat_mul(root[3:7], quat_conj(d.xquat[self.pelvis])))
                errs += [weights.root_pos * (root[:3] - d.xpos[self.pelvis]), weights.root_rot * rot_err]
            to_ref = np.zeros(m.nv)
            mujoco.mj_differentiatePos(m, to_ref, 1.0, q, ref)
            jac = np.vstack(rows)[:, active] if rows else np.zeros((0, len(active)))
            err = np.concatenate(errs) if errs else np.zeros(0)
            lam = weights.posture ** 2 + weights.damping
            h = jac.T @ jac + lam * np.eye(len(active))
            g = jac.T @ err + weights.posture ** 2 * to_ref[active]
            dq = np.zeros(m.nv)
            dq[active] = np.linalg.solve(h, g)
            mujoco.mj_integratePos(m, q, dq, 1.0)
            q[7:] = np.clip(q[7:], self._lo, self._hi)
            if np.max(np.abs(dq)) < 1e-7:
                break
        return q
