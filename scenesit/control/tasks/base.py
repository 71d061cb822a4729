"""What every subtask shares: imitation of its reference clip, residual PD actions, falls, starts.

A task is the layer between the batched worlds (``scenesit.control.batch``) and the learner: it
chooses start states, turns actions into PD targets, and computes observations, named reward terms,
terminations and successes on arrays (one row per world). One file per subtask subclasses it.

Action (21-d, radians): a residual added to the reference pose. The PD target of joint j at control
step t is ``clip(ref_joints[t + 1, j] + a_j, range_j)``, with ``a`` clipped to ``[-1, 1]``; the
reference advances on the controller's own clock (steps since the subtask started). The state is the
paper's, and where the paper's leaves the goal unobservable a task appends what is missing (the turns'
goal, ``tasks.turn``); a network trained on the paper's state reads its first part.

Similarity reward (paper eqs. 2-3): ``rS = w_p rp + w_v rv``, ``rp = exp(-alpha_p sum_j d(q_j, q^_j)^2)``,
``rv = exp(-alpha_v sum_j (dq_j - dq^_j)^2)`` with w_p = 0.5, w_v = 0.05, alpha_p = 1, alpha_v = 10.

Start states: with probability ``rsi`` a reference state at a random time of the clip (reference-
state initialisation), otherwise the clip's first frame; in the fine-tuning stage, an end state of the
preceding subtask from a bank (``start_bank``); with probability ``stand_prob`` the standing pose at
rest. Each is placed by a random planar transform.

Fall (early termination): the head below ``fall_head_z``, the torso tilted past ``fall_up_z``, or a
humanoid geom other than the feet touching the floor.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from scenesit.control.batch import SimBatch, World
from scenesit.control.features import proprioception_batch
from scenesit.control.reference import Reference, angle_diff, to_heading, yaw_pitch_roll
from scenesit.conventions import yaw_quat
from scenesit.motion.rotations import quat_mul


@dataclass(frozen=True)
class TaskConfig:
    """Settings of a subtask (every task reads these; subclasses add their own fields)."""

    max_steps: int = 300
    """Episode length limit, control steps (60 Hz)."""
    w_p: float = 0.5
    w_v: float = 0.05
    alpha_p: float = 1.0
    alpha_v: float = 10.0
    rsi: float = 0.5
    """Probability of a reference-state start at a random clip time (else the first frame)."""
    start_bank: str | None = None
    """npz of start states (``qpos`` (m, 28), ``qvel`` (m, 27), heading 0 at the origin; optionally
    ``seat`` (m, 3), ``banks.collect_handover_bank``) for fine-tuning."""
    bank_prob: float = 1.0
    """With a bank, the share of starts drawn from it (the rest as stage 1)."""
    stand_prob: float = 0.0
    """The share of starts from the standing pose at rest (the clock at 0): the subtask then starts from
    a standstill, as it does after the hierarchy's sit-ready stop or at a spawn."""
    start_yaw_noise: float = np.pi
    """Start heading drawn uniformly within +- this, radians (tasks with a seat override)."""
    fall_head_z: float = 0.6
    """Head centre below this is a fall, metres."""
    fall_up_z: float = 0.3
    """Torso up-axis z below this (tilted past ~73 degrees) is a fall."""
    extra: dict = field(default_factory=dict)
    """Task-specific settings (documented by each task)."""


def place_state(qpos: np.ndarray, qvel: np.ndarray, dx: float, dy: float, dyaw: float) -> tuple[np.ndarray, np.ndarray]:
    """Move a humanoid state by a planar rigid motion: rotate by ``dyaw`` about the origin's Z, then shift.

    Args:
        qpos: (28,) state in its own frame; qvel: (27,) (root linear velocity world, angular body).
        dx, dy: translation, metres; dyaw: rotation, radians.

    Returns:
        (qpos, qvel) copies in the new frame (body-frame angular velocity and joints unchanged).
    """
    c, s = np.cos(dyaw), np.sin(dyaw)
    q, v = qpos.copy(), qvel.copy()
    q[0], q[1] = c * qpos[0] - s * qpos[1] + dx, s * qpos[0] + c * qpos[1] + dy
    q[3:7] = quat_mul(yaw_quat(dyaw), qpos[3:7])
    v[0], v[1] = c * qvel[0] - s * qvel[1], s * qvel[0] + c * qvel[1]
    return q, v


class Task:
    """Base subtask. Subclasses set ``name``, ``clip``, ``obs_size`` and override the hooks.

    Args:
        config: settings; ``default_config()`` of the subclass when None.
        n: number of worlds the task tracks (rows of every array).
    """

    name = "task"
    clip = "walk"
    obs_size = 50
    paper_obs_size: int | None = None
    """The paper's state size where ``obs_size`` appends to it (a network trained on it reads the first part)."""

    def __init__(self, n: int, config: TaskConfig | None = None) -> None:
        self.config = config if config is not None else self.default_config()
        self.n = n
        self.ref = Reference.load(self.clip)
        self.t = np.zeros(n, dtype=np.int64)          # control steps since the episode started
        self.offset = np.zeros(n, dtype=np.int64)     # reference row at t = 0
        self.yaw0 = np.zeros(n)                       # world yaw of the reference frame
        self.fell = np.zeros(n, dtype=bool)
        self.from_bank = np.zeros(n, dtype=bool)     # this episode started from a bank state
        self.bank_row = np.zeros(n, dtype=np.int64)  # ... and which
        self._bank = None
        self.bank_seat: np.ndarray | None = None      # a handover bank's seat poses (m, 3), else None
        if self.config.start_bank:
            with np.load(self.config.start_bank) as z:
                self._bank = (z["qpos"].copy(), z["qvel"].copy())
                self.bank_seat = z["seat"].copy() if "seat" in z.files else None

    @classmethod
    def default_config(cls) -> TaskConfig:
        """The settings this subtask trains with."""
        return TaskConfig()

    @classmethod
    def with_overrides(cls, **overrides) -> TaskConfig:
        """``default_config()`` with some fields replaced."""
        return replace(cls.default_config(), **overrides)

    # ------------------------------------------------------------------ worlds and starts
    def worlds(self, rng: np.random.Generator) -> list[World]:
        """The scene variants this task runs in."""
        from scenesit.control.worlds import floor_world
        del rng  # Unused.
        return [floor_world()]

    def start_state(self, i: int, world: World, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Choose world ``i``'s start (sets ``t``, ``offset``, ``yaw0``) and return its (qpos, qvel)."""
        self.t[i] = 0
        self.fell[i] = False
        if self.config.stand_prob > 0 and rng.random() < self.config.stand_prob:
            from scenesit.sim.humanoid import standing_qpos
            qpos, qvel = standing_qpos(*self.ref.qpos[0, :2], 0.0), np.zeros(len(self.ref.qvel[0]))
            self.offset[i] = 0
            self.from_bank[i] = False
        elif self._bank is not None and rng.random() < self.config.bank_prob:
            k = int(rng.integers(len(self._bank[0])))
            qpos, qvel = self._bank[0][k], self._bank[1][k]
            self.offset[i] = 0
            self.from_bank[i] = True
            self.bank_row[i] = k
        else:
            k = self.rsi_row(world, rng) if rng.random() < self.config.rsi else 0
            qpos, qvel = self.ref.qpos[k], self.ref.qvel[k]
            self.offset[i] = k
            self.from_bank[i] = False
        dx, dy, dyaw = self.placement(i, world, qpos, rng)
        self.yaw0[i] = dyaw
        return place_state(qpos, qvel, dx, dy, dyaw)

    def rsi_row(self, world: World, rng: np.random.Generator) -> int:
        """A reference row for a reference-state start (any row but the last by default)."""
        del world  # Unused.
        return int(rng.integers(self.ref.n_steps - 1))

    def placement(self, i: int, world: World, qpos: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float]:
        """The planar motion (dx, dy, dyaw) applied to the start state (default: a random heading)."""
        del i, world, qpos  # Unused.
        return 0.0, 0.0, float(rng.uniform(-self.config.start_yaw_noise, self.config.start_yaw_noise))

    def reset_goal(self, i: int, world: World, sim: SimBatch, rng: np.random.Generator) -> None:
        """Set world ``i``'s goal after its start state is in ``sim`` (default: none)."""

    # ------------------------------------------------------------------ the step
    def ref_rows(self, ahead: int = 0) -> np.ndarray:
        """(n,) reference rows at each world's current time plus ``ahead`` steps."""
        return self.ref.row(self.offset + self.t + ahead)

    def targets(self, action: np.ndarray) -> np.ndarray:
        """(n, 21) PD targets, radians: the next reference pose plus the clipped residual ``action``."""
        return self.ref.joints[self.ref_rows(1)] + np.clip(action, -1.0, 1.0)

    def observe(self, sim: SimBatch, worlds: list[World], world_of: np.ndarray) -> np.ndarray:
        """(n, obs_size) observations (default: the 50-d proprioception)."""
        del worlds, world_of  # Unused.
        return proprioception_batch(sim.qpos, sim.qvel, sim.feet)

    def advance(self) -> None:
        """Move every world's clock one control step on (the env calls it right after physics)."""
        self.t += 1

    def similarity_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        """rp and rv against the reference row of the current time (eqs. 2-3), weighted."""
        c, rows = self.config, self.ref_rows()
        dq = angle_diff(sim.qpos[:, 7:], self.ref.joints[rows])
        dv = sim.qvel[:, 6:] - self.ref.joint_vel[rows]
        return {"pose": c.w_p * np.exp(-c.alpha_p * np.sum(dq * dq, axis=1)),
                "velocity": c.w_v * np.exp(-c.alpha_v * np.sum(dv * dv, axis=1))}

    def goal_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        """The subtask's goal reward terms (paper eqs. 4-7)."""
        raise NotImplementedError

    def root_velocity_term(self, sim: SimBatch) -> np.ndarray:
        """(n,) paper eq. 4: ``0.5 exp(-10 sum_i (v_i - v^_i)^2)``, the root's linear velocity against the
        clip's, both in the heading frame."""
        yaw = yaw_pitch_roll(sim.qpos[:, 3:7])[:, 0]
        dv = to_heading(sim.qvel[:, :3], yaw) - self.ref.root_vel_heading[self.ref_rows()]
        return 0.5 * np.exp(-10.0 * np.sum(dv * dv, axis=1))

    def reward_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        """Every named reward term, (n,) each; the reward is their sum."""
        return {**self.similarity_terms(sim), **self.goal_terms(sim)}

    def after_reward(self, sim: SimBatch, rng: np.random.Generator) -> None:
        """Update goal bookkeeping after the rewards of a step (default: nothing)."""

    def fallen(self, sim: SimBatch) -> np.ndarray:
        """(n,) bool: fell this step."""
        c = self.config
        return (sim.head_z < c.fall_head_z) | (sim.up_z < c.fall_up_z) | sim.body_on_floor

    def success(self, sim: SimBatch) -> np.ndarray:
        """(n,) bool: the subtask's success criterion holds now (read at an episode's end)."""
        raise NotImplementedError

    def pose_similarity(self, sim: SimBatch) -> np.ndarray:
        """(n,) unweighted rp in [0, 1], for evaluation reports."""
        dq = angle_diff(sim.qpos[:, 7:], self.ref.joints[self.ref_rows()])
        return np.exp(-self.config.alpha_p * np.sum(dq * dq, axis=1))
