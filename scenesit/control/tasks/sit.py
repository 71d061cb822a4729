"""Sit: lower onto the seat behind (paper eq. 7), on varied procedural chairs.

State (57-d): proprioception (50) + chair feature (7: pelvis -> seat centre in the heading frame, the
seat's rotation relative to the heading). Goal reward ``0.5 (-V_sit)``, ``V_sit = (D_{t+1} - D_t) / dt``
the rate of change of the 3-D distance from the pelvis (root) to the seat centre.

Starts: the clip's start placed so that its seat lands on the world's seat (+- 5 cm, +- 8.6 degrees),
moved forward for a deep seat so the feet stand clear of its front (``start_distance``);
reference-state starts only at clip times before the pelvis comes within 16 cm of this seat's height
(the clip is authored for a 0.45 m seat; seats here are 0.38-0.55 m); bank starts (after a turn) put
the seat ``start_distance`` - 0.05 to + 0.35 m behind the humanoid (the scripted approach turns about
0.17 m beyond the clip's start, ``approach.front_distance``, and drifts; sit-stage2's first 2M samples
used + 0.2), +- 0.2 m sideways (first 2M: 0.1), heading +- 0.3 rad off the seat's; handover-bank
starts (``banks.collect_handover_bank``: where the scripted chain hands over) put it where the chain
found it, +- ``HANDOVER_JITTER``.
Success: the pelvis on the seat (DESIGN.md contact) for 3.0 s without a break.

Beyond the paper: ``extra["seated_reward"]`` (default 0, the paper's eq. 7 alone) adds a named term
paid every control step the pelvis is on the seat. Eq. 7 pays about 0.25 over a whole sit (half the
distance closed), against about 0.4 per step of pose similarity, so from a start the clip does not fit
(the seat further back, the body turned) a fall costs little more than a sit; the term makes landing
on the seat and staying there what the return is about.
"""
from __future__ import annotations

import math

import numpy as np

from scenesit.control.batch import SimBatch, World
from scenesit.control.features import chair_feature_batch, proprioception_batch
from scenesit.control.reference import yaw_pitch_roll
from scenesit.control.tasks.base import Task, TaskConfig
from scenesit.conventions import CONTROL_HZ, CTRL_DT
from scenesit.sim import humanoid_constants as hc

SEATED_STEPS = int(round(3.0 * CONTROL_HZ))
"""Control steps of continuous seat contact that make a success (3.0 s)."""
CLIP_SEAT_BACK = 0.22
"""How far behind the sit clip's start the clip's seat centre is, metres (``motion.authored.sit_seat_center``)."""
HEEL_CLEARANCE = 0.08
"""The heels start at least this far in front of the seat's front edge, metres (seats are solid to the floor)."""
HANDOVER_JITTER = np.array([0.05, 0.05, 0.1])
"""Half-ranges of the uniform noise on a handover bank's seat pose (behind m, aside m, yaw rad)."""


def start_distance(seat_depth: float) -> float:
    """How far in front of the seat centre the root starts to sit down, metres.

    The clip's 0.22 m, or more for a deep seat (a sofa), so that the feet stand clear of its front.
    """
    return max(CLIP_SEAT_BACK, 0.5 * float(seat_depth) + HEEL_CLEARANCE)


class Sit(Task):
    """The sit subtask; ``config.extra``: ``chairs`` (number of procedural chairs), ``chair_seed``,
    ``styles`` (a tuple of ``worlds.TRAIN_STYLES`` / ``HELDOUT_STYLES`` names), ``seated_reward`` (per
    control step on the seat; 0: the paper's reward)."""

    name = "sit"
    clip = "sit"
    obs_size = 57

    def __init__(self, n: int, config: TaskConfig | None = None) -> None:
        super().__init__(n, config)
        self.seat_center = np.zeros((n, 3))
        self.seat_yaw = np.zeros(n)
        self.dist = np.zeros(n)
        self.seated = np.zeros(n, dtype=np.int64)    # consecutive control steps on the seat
        self.done_sitting = np.zeros(n, dtype=bool)

    @classmethod
    def default_config(cls) -> TaskConfig:
        # The clip leans the trunk forward to 75 degrees while lowering: only past horizontal is a fall.
        return TaskConfig(max_steps=435, rsi=0.3, fall_up_z=0.0, extra={"chairs": 12, "chair_seed": 0})

    def worlds(self, rng: np.random.Generator) -> list[World]:
        from scenesit.control.worlds import TRAIN_STYLES, procedural_chair_worlds
        del rng  # Unused: the chair seed is in the config, so every run trains on the same chairs.
        extra = self.config.extra
        return procedural_chair_worlds(int(extra.get("chairs", 12)), seed=int(extra.get("chair_seed", 0)),
                                       styles=tuple(extra.get("styles", TRAIN_STYLES)))

    def rsi_row(self, world: World, rng: np.random.Generator) -> int:
        high = np.flatnonzero(self.ref.qpos[:, 2] > world.seat_center[2] + hc.SITTING_PELVIS_ABOVE_SEAT + 0.02)
        last = int(high[-1]) if len(high) and high[0] == 0 else 0
        return int(rng.integers(last + 1))

    def placement(self, i: int, world: World, qpos: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float]:
        seat_yaw = math.atan2(world.seat_forward[1], world.seat_forward[0])
        back = start_distance(world.seat_size[1])
        if self.from_bank[i]:
            h = float(yaw_pitch_roll(qpos[3:7])[0])  # a bank state: the seat goes behind its heading
            if self.bank_seat is not None:  # where the chain put it, a little jittered
                extra, side, rel_yaw = self.bank_seat[self.bank_row[i]] + rng.uniform(-1, 1, 3) * HANDOVER_JITTER
                back += extra
            else:
                back, side, rel_yaw = back + rng.uniform(-0.05, 0.35), rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3)
            seat_local = qpos[:2] + np.array([[math.cos(h), -math.sin(h)], [math.sin(h), math.cos(h)]]) @ [-back, side]
            dyaw = seat_yaw - h - rel_yaw  # the heading after the move: seat yaw - rel_yaw
        else:
            seat_local = self.ref.qpos[0, :2] - [back, 0.0]   # the clip starts facing +X
            dyaw = seat_yaw + rng.uniform(-0.15, 0.15)
        c, s = math.cos(dyaw), math.sin(dyaw)
        target = world.seat_center[:2] + rng.uniform(-0.05, 0.05, 2)
        return (float(target[0] - (c * seat_local[0] - s * seat_local[1])),
                float(target[1] - (s * seat_local[0] + c * seat_local[1])), dyaw)

    def reset_goal(self, i: int, world: World, sim: SimBatch, rng: np.random.Generator) -> None:
        del rng  # Unused.
        self.seat_center[i] = world.seat_center
        self.seat_yaw[i] = math.atan2(world.seat_forward[1], world.seat_forward[0])
        self.dist[i] = np.linalg.norm(sim.qpos[i, :3] - self.seat_center[i])
        self.seated[i] = 0
        self.done_sitting[i] = False

    def observe(self, sim: SimBatch, worlds: list[World], world_of: np.ndarray) -> np.ndarray:
        del worlds, world_of  # Unused.
        return np.concatenate([proprioception_batch(sim.qpos, sim.qvel, sim.feet),          # [0:50]
                               chair_feature_batch(sim.qpos, self.seat_center, self.seat_yaw)], axis=1)  # [50:57]

    def goal_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        dist = np.linalg.norm(sim.qpos[:, :3] - self.seat_center, axis=1)
        rate = (dist - self.dist) / CTRL_DT
        self.dist = dist
        terms = {"seat_approach": 0.5 * -rate}
        seated = float(self.config.extra.get("seated_reward", 0.0))
        if seated:
            terms["seated"] = seated * sim.on_seat.astype(np.float64)
        return terms

    def after_reward(self, sim: SimBatch, rng: np.random.Generator) -> None:
        """Count continuous seat contact."""
        del rng  # Unused.
        self.seated = np.where(sim.on_seat, self.seated + 1, 0)
        self.done_sitting |= self.seated >= SEATED_STEPS

    def success(self, sim: SimBatch) -> np.ndarray:
        return self.done_sitting & ~self.fell
