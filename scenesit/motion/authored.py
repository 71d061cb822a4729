"""Authored reference clips of the four subtasks, built procedurally and made consistent by IK.

Each clip is authored as (a) a root trajectory, (b) foot plants (where and when each foot is
flat on the floor) with smooth swings between them, and (c) a reference posture for the
upper body; ``HumanoidKinematics.solve`` then finds, per frame, the joint angles that put the
feet exactly on their plants (so they do not slide or sink) and, for sit, keep the centre of
mass over the feet until the pelvis reaches the seat.

Clip frames (before placement): the humanoid starts at the origin facing +X. ``sit`` ends with
the pelvis capsule resting on a seat of height ``SitParams.seat_height`` centred at
``sit_seat_center()``; ``left-turn`` turns counter-clockwise (+90 deg) in place;
``right-turn`` is its mirror; ``stop`` (a recovery subtask beyond the paper's four) starts at the
walk's first frame and ends standing at rest; ``step-back`` (another) steps back 0.3 m.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from scenesit.conventions import CONTROL_HZ
from scenesit.motion.clip import MotionClip
from scenesit.motion.kinematics import FootTarget, HumanoidKinematics, IKWeights
from scenesit.motion.rotations import heading, quat_mul, quat_slerp, yaw_quat
from scenesit.sim import humanoid_constants as hc
from scenesit.sim.humanoid import standing_angles

_J = {name: i for i, name in enumerate(hc.JOINT_NAMES)}


@dataclass(frozen=True)
class WalkParams:
    """Gait of the walk clip."""

    speed: float = 1.1            # m/s, forward
    period: float = 0.9           # s per gait cycle (two steps)
    cycles: int = 2               # gait cycles in the clip
    duty: float = 0.6             # fraction of the cycle a foot is planted
    foot_y: float = 0.085         # m, lateral offset of each foot from the path
    lift: float = 0.07            # m, swing-foot clearance at mid-swing
    pelvis_z_mid: float = 0.935   # m, pelvis height at mid-stance
    pelvis_z_double: float = 0.905  # m, pelvis height in double support (legs must reach the plants)
    sway: float = 0.025           # m, lateral pelvis sway toward the stance foot
    pelvis_yaw: float = 0.08      # rad, pelvic rotation amplitude
    arm_swing: float = 0.3        # rad, shoulder pitch amplitude
    lean: float = 0.04            # rad, forward trunk lean
    heel_pitch: float = 0.25      # rad, toes up at heel strike
    heel_time: float = 0.08       # cycles, heel strike to foot flat
    toe_pitch: float = 0.6        # rad, toes down at toe-off
    toe_time: float = 0.22        # cycles, heel-off to toe-off


@dataclass(frozen=True)
class TurnParams:
    """The left turn: four steps in place, counter-clockwise."""

    angle: float = np.pi / 2      # rad, total turn
    start: float = 0.4            # s standing before the first step
    swing: float = 0.4            # s per swing
    double: float = 0.2           # s double support between swings
    hold: float = 0.6             # s standing after the last step
    foot_y: float = 0.09          # m
    lift: float = 0.06            # m
    pelvis_z: float = 0.93        # m
    shift: float = 0.07           # m, weight shift toward the stance foot
    back: float = 0.0             # m, how far behind its start each foot ends (the step back)


@dataclass(frozen=True)
class SitParams:
    """Sitting down on a seat behind the humanoid."""

    seat_height: float = 0.45     # m, seat surface above the floor
    seat_back: float = 0.22       # m, seat centre behind the ankles
    foot_y: float = 0.10          # m
    start: float = 0.5            # s standing still
    descend: float = 1.8          # s lowering onto the seat
    settle: float = 0.6           # s straightening up on the seat
    hold: float = 1.0             # s seated still
    com_margin: float = 0.03      # m, centre of mass kept this far ahead of the heels


def _minjerk(u: np.ndarray | float) -> np.ndarray:
    """Minimum-jerk ramp 0 -> 1 on u in [0, 1] (clamped), zero velocity and acceleration at the ends."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def _bump(u: np.ndarray | float) -> np.ndarray:
    """Smooth bump 0 -> 1 -> 0 on u in [0, 1], zero slope at the ends."""
    u = np.clip(u, 0.0, 1.0)
    return 16 * u ** 2 * (1 - u) ** 2


def _root(x: float, y: float, z: float, yaw: float, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """(7,) root qpos from a position and yaw-pitch-roll (intrinsic z-y-x), radians."""
    qp = np.array([np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0])
    qr = np.array([np.cos(roll / 2), np.sin(roll / 2), 0.0, 0.0])
    return np.concatenate([[x, y, z], quat_mul(quat_mul(yaw_quat(yaw), qp), qr)])


def _flat_foot(x: float, y: float, yaw: float, lift: float = 0.0) -> FootTarget:
    """A flat foot whose sole is ``lift`` metres above the floor at (x, y), facing ``yaw``."""
    return FootTarget(np.array([x, y, hc.ANKLE_HEIGHT + lift]), yaw_quat(yaw))


@dataclass(frozen=True)
class _Plant:
    """A foot on the floor from ``t0`` to ``t1`` seconds at (x, y) facing ``yaw``.

    It lands toes-up (pitch ``-heel_pitch``, rolling flat about the heel edge over ``heel_time``
    seconds) and leaves on its toes (pitch rising to ``toe_pitch`` about the toe edge over the last
    ``toe_time`` seconds). Pitches in radians, positive toes down.
    """

    t0: float
    t1: float
    x: float
    y: float
    yaw: float
    heel_pitch: float = 0.0
    heel_time: float = 0.0
    toe_pitch: float = 0.0
    toe_time: float = 0.0

    def pose(self, t: float) -> FootTarget:
        """The foot's pose at ``t`` in [t0, t1] (pivoting about the heel or toe edge, which stays put)."""
        if self.heel_time > 0 and t < self.t0 + self.heel_time:
            pitch, pivot = -self.heel_pitch * (1 - float(_minjerk((t - self.t0) / self.heel_time))), -hc.FOOT_HEEL
        elif self.toe_time > 0 and t > self.t1 - self.toe_time:
            pitch, pivot = self.toe_pitch * float(_minjerk((t - self.t1 + self.toe_time) / self.toe_time)), hc.FOOT_TOE
        else:
            pitch, pivot = 0.0, 0.0
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        edge = np.array([self.x + c * pivot, self.y + s * pivot, 0.0])
        # Ankle = edge - R_yaw R_pitch (pivot, 0, -ankle height): the edge point does not move.
        lx = pivot * np.cos(pitch) - hc.ANKLE_HEIGHT * np.sin(pitch)
        lz = -pivot * np.sin(pitch) - hc.ANKLE_HEIGHT * np.cos(pitch)
        ankle = edge - np.array([c * lx, s * lx, lz])
        quat = quat_mul(yaw_quat(self.yaw), np.array([np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0]))
        return FootTarget(ankle, quat)


def _foot_at(plants: list[_Plant], t: float, lift: float) -> FootTarget:
    """The foot pose at ``t``: planted, or swinging between plants (min-jerk, raised by a bump)."""
    for a, b in zip(plants, plants[1:] + [None]):
        if t <= a.t1 or b is None:
            return a.pose(max(t, a.t0))
        if t < b.t0:
            u = (t - a.t1) / (b.t0 - a.t1)
            s = float(_minjerk(u))
            start, end = a.pose(a.t1), b.pose(b.t0)
            pos = start.pos + s * (end.pos - start.pos) + np.array([0.0, 0.0, lift * float(_bump(u))])
            return FootTarget(pos, quat_slerp(start.quat, end.quat, s))
    raise AssertionError("unreachable")


_IK_TOL = 1e-3
"""Largest foot position error an authored frame may keep, metres."""


def _solve_frames(times: np.ndarray, root: Callable[[float], np.ndarray], posture: Callable[[float], np.ndarray],
                  feet: Callable[[float], dict[int, FootTarget]], kin: HumanoidKinematics,
                  com_box: Callable[[float], np.ndarray | None] | None = None) -> np.ndarray:
    """Per-frame IK: (T, 28) qpos with the root given, joints pulled to ``posture``, feet on target.

    When ``com_box`` gives a (2, 2) box, the root may also pitch and the CoM is kept in the box.
    """
    frames = []
    q = np.concatenate([root(times[0]), posture(times[0])])
    for t in times:
        ref = np.concatenate([root(t), posture(t)])
        box = com_box(t) if com_box is not None else None
        q[:7] = ref[:7]
        kwargs: dict = {"feet": feet(t), "reference": ref}
        if box is not None:
            kwargs.update(com_box=box, root=ref[:7], free_root=True,
                          weights=IKWeights(foot_pos=1000.0, foot_rot=300.0, root_rot=1.0, posture=0.3))
        # Warm start from the previous frame; if that lands in a poor local minimum, restart from the reference.
        best = kin.solve(q, **kwargs)
        if _foot_error(kin, best, kwargs["feet"]) > _IK_TOL:
            retry = kin.solve(ref, **kwargs)
            best = min(best, retry, key=lambda x: _foot_error(kin, x, kwargs["feet"]))
        err = _foot_error(kin, best, kwargs["feet"])
        if err > _IK_TOL:
            raise RuntimeError(f"authored clip: feet unreachable at t={t:.3f} s (error {err * 1000:.1f} mm); "
                               "lower the pelvis or shorten the step")
        q = best
        frames.append(q.copy())
    return np.array(frames)


def _foot_error(kin: HumanoidKinematics, qpos: np.ndarray, feet: dict[int, FootTarget]) -> float:
    """Largest ankle position error of ``qpos`` against its foot targets, metres."""
    kin.forward(qpos)
    return max((float(np.linalg.norm(kin.foot_pose(f).pos - t.pos)) for f, t in feet.items()), default=0.0)


def _angles(**overrides: float) -> np.ndarray:
    """(21,) standing angles with some joints replaced (radians)."""
    q = standing_angles()
    for name, value in overrides.items():
        q[_J[name]] = value
    return q


# ---------------------------------------------------------------------------------------- walk
def walk_clip(params: WalkParams = WalkParams(), *, fps: float = CONTROL_HZ,
              kin: HumanoidKinematics | None = None) -> MotionClip:
    """A looping straight walk along +X (``params.cycles`` gait cycles).

    One cycle is solved and repeated, so the last frame is exactly the first carried forward
    by ``cycles`` strides.
    """
    kin = kin or HumanoidKinematics()
    p = params
    stride = p.speed * p.period
    n_cycle = int(round(p.period * fps))
    times = np.arange(n_cycle) / fps

    def phase(t: float) -> float:
        return t / p.period

    def root(t: float) -> np.ndarray:
        ph = phase(t)
        zc, za = (p.pelvis_z_mid + p.pelvis_z_double) / 2, (p.pelvis_z_mid - p.pelvis_z_double) / 2
        z = zc - za * np.cos(4 * np.pi * (ph - (1 - p.duty) / 4))
        y = p.sway * np.cos(2 * np.pi * (ph - p.duty / 2))
        return _root(p.speed * t, y, z, -p.pelvis_yaw * np.cos(2 * np.pi * ph), pitch=p.lean / 2)

    def posture(t: float) -> np.ndarray:
        ph = phase(t)
        swing = p.arm_swing * np.cos(2 * np.pi * (ph - 0.5))
        return _angles(abdomen_y=p.lean / 2, abdomen_z=p.pelvis_yaw * np.cos(2 * np.pi * ph),
                       left_shoulder_1=-swing, right_shoulder_1=swing,
                       left_elbow=-0.35 - 0.15 * max(0.0, swing / p.arm_swing),
                       right_elbow=-0.35 - 0.15 * max(0.0, -swing / p.arm_swing))

    def plants(foot: int) -> list[_Plant]:
        # Left planted on phase [0, duty), right on [0.5, 0.5 + duty); mid-stance under the pelvis.
        start = 0.0 if foot == 0 else 0.5
        y = p.foot_y if foot == 0 else -p.foot_y
        out = []
        for k in range(-2, 3):
            t0 = (k + start) * p.period
            out.append(_Plant(t0, t0 + p.duty * p.period, p.speed * (t0 + p.duty * p.period / 2), y, 0.0,
                              heel_pitch=p.heel_pitch, heel_time=p.heel_time * p.period,
                              toe_pitch=p.toe_pitch, toe_time=p.toe_time * p.period))
        return out

    feet_plants = [plants(0), plants(1)]
    cycle = _solve_frames(times, root, posture,
                          lambda t: {f: _foot_at(feet_plants[f], t, p.lift) for f in (0, 1)}, kin)
    frames = [cycle + np.concatenate([[k * stride], np.zeros(27)]) for k in range(p.cycles)]
    closing = cycle[:1] + np.concatenate([[p.cycles * stride], np.zeros(27)])
    return MotionClip("walk", fps, hc.JOINT_NAMES, np.vstack(frames + [closing]), loop=True)


@dataclass(frozen=True)
class StopParams:
    """Coming to a stop from the walk: one shorter step, the trailing foot beside it, standing still."""

    stop_time: float = 1.1        # s from the walk's first frame to standing at rest
    final_x: float = 0.62         # m, where the feet come together (the walk's next plants: 0.30, 0.79)
    hold: float = 0.7             # s standing still


def stop_clip(params: StopParams = StopParams(), walk: WalkParams = WalkParams(), *, fps: float = CONTROL_HZ,
              kin: HumanoidKinematics | None = None) -> MotionClip:
    """Stop walking: from the walk clip's first frame (left heel strike, at walking speed) the pelvis
    slows on a cubic to rest above the feet, the right foot's step is shortened to ``final_x``, the left
    foot steps beside it, and the walk's sway, bob, lean and arm swing fade into the standing pose."""
    kin = kin or HumanoidKinematics()
    p, w = params, walk
    total = p.stop_time + p.hold
    times = np.arange(int(round(total * fps)) + 1) / fps
    z_stand = hc.STANDING_PELVIS_HEIGHT - 0.01
    period = w.period

    def fade(t: float) -> float:
        return float(_minjerk(t / p.stop_time))

    def x(t: float) -> float:
        # Cubic Hermite from (0, walking speed) to (final_x, at rest).
        u = min(t / p.stop_time, 1.0)
        return w.speed * p.stop_time * (u ** 3 - 2 * u ** 2 + u) + p.final_x * (3 * u ** 2 - 2 * u ** 3)

    def root(t: float) -> np.ndarray:
        ph, b = t / period, fade(t)
        zc, za = (w.pelvis_z_mid + w.pelvis_z_double) / 2, (w.pelvis_z_mid - w.pelvis_z_double) / 2
        z = zc - za * np.cos(4 * np.pi * (ph - (1 - w.duty) / 4))
        y = w.sway * np.cos(2 * np.pi * (ph - w.duty / 2))
        return _root(x(t), (1 - b) * y, (1 - b) * z + b * z_stand, -(1 - b) * w.pelvis_yaw * np.cos(2 * np.pi * ph),
                     pitch=(1 - b) * w.lean / 2)

    def posture(t: float) -> np.ndarray:
        ph, b = t / period, fade(t)
        swing = (1 - b) * w.arm_swing * np.cos(2 * np.pi * (ph - 0.5))
        walking = _angles(abdomen_y=w.lean / 2, abdomen_z=w.pelvis_yaw * np.cos(2 * np.pi * ph),
                          left_shoulder_1=-swing, right_shoulder_1=swing,
                          left_elbow=-0.35 - 0.15 * max(0.0, swing / w.arm_swing),
                          right_elbow=-0.35 - 0.15 * max(0.0, -swing / w.arm_swing))
        return (1 - b) * walking + b * _angles()

    stance = w.duty * period
    heel = dict(heel_pitch=w.heel_pitch, heel_time=w.heel_time * period)
    left = [_Plant(-period, -period + stance, w.speed * (-period + stance / 2), w.foot_y, 0.0),
            _Plant(0.0, stance, w.speed * stance / 2, w.foot_y, 0.0, toe_pitch=w.toe_pitch / 2,
                   toe_time=w.toe_time * period, **heel),
            _Plant(0.95, total + 1.0, p.final_x, w.foot_y, 0.0)]
    right = [_Plant(-period / 2, -period / 2 + stance, w.speed * (-period / 2 + stance / 2), -w.foot_y, 0.0,
                    toe_pitch=w.toe_pitch, toe_time=w.toe_time * period, **heel),
             _Plant(period / 2, total + 1.0, p.final_x, -w.foot_y, 0.0, heel_pitch=0.6 * w.heel_pitch,
                    heel_time=w.heel_time * period)]
    plants = [left, right]
    qpos = _solve_frames(times, root, posture, lambda t: {f: _foot_at(plants[f], t, w.lift) for f in (0, 1)}, kin)
    return MotionClip("stop", fps, hc.JOINT_NAMES, qpos, loop=False)


# ---------------------------------------------------------------------------------------- turn
STEP_BACK = TurnParams(angle=0.0, back=0.3)
"""The step back (a recovery subtask beyond the paper): the turn's four steps without turning, each
foot ending 0.3 m behind where it stood; the sit clip's seat centre lies 0.22 m behind its start, and
the chain hands over to sit with the seat up to 0.7 m behind (``control.banks.seat_relative``)."""


def left_turn_clip(params: TurnParams = TurnParams(), *, fps: float = CONTROL_HZ,
                   kin: HumanoidKinematics | None = None, name: str = "left-turn") -> MotionClip:
    """A counter-clockwise turn by ``params.angle`` (in place, or travelling ``params.back`` backwards):
    left, right, left, right steps."""
    kin = kin or HumanoidKinematics()
    p = params
    step_t = [p.start + i * (p.swing + p.double) for i in range(4)]
    total = step_t[-1] + p.swing + p.hold
    times = np.arange(int(round(total * fps)) + 1) / fps
    t_turn0, t_turn1 = step_t[0], step_t[-1] + p.swing

    def plants(foot: int) -> list[_Plant]:
        side = 1.0 if foot == 0 else -1.0
        steps = [step_t[i] for i in ((0, 2) if foot == 0 else (1, 3))]
        yaws = [0.0, p.angle / 2, p.angle]
        bounds = [0.0, steps[0], steps[0] + p.swing, steps[1], steps[1] + p.swing, total + 1.0]
        out = []
        for k, y in enumerate(yaws):
            out.append(_Plant(bounds[2 * k], bounds[2 * k + 1], -side * p.foot_y * np.sin(y) - p.back * k / 2,
                              side * p.foot_y * np.cos(y), y))
        return out

    feet_plants = [plants(0), plants(1)]

    def yaw(t: float) -> float:
        # The pelvis faces the mean direction of the feet (foot yaw = heading of the plant being left or reached).
        return float(np.mean([heading(_foot_at(feet_plants[f], t, 0.0).quat) for f in (0, 1)]))

    def root(t: float) -> np.ndarray:
        # Shift the pelvis toward the stance foot while the other swings (window a bit wider than the swing).
        # Travelling back, the pelvis stays over the feet's mean x.
        mid_x = float(np.mean([_foot_at(feet_plants[f], t, 0.0).pos[0] for f in (0, 1)])) if p.back else 0.0
        offset = np.zeros(2)
        for i, t0 in enumerate(step_t):
            w = float(_bump((t - t0 + 0.15) / (p.swing + 0.3)) ** 0.5)
            stance = _foot_at(feet_plants[1 - i % 2], t, 0.0).pos[:2] - [mid_x, 0.0]
            offset += w * p.shift * stance / max(np.linalg.norm(stance), 1e-9)
        return _root(mid_x + offset[0], offset[1], p.pelvis_z, yaw(t))

    def posture(t: float) -> np.ndarray:
        twist = 0.15 * float(_bump((t - t_turn0) / (t_turn1 - t_turn0)))
        return _angles(abdomen_z=twist, left_shoulder_1=0.05, right_shoulder_1=0.05)

    qpos = _solve_frames(times, root, posture,
                         lambda t: {f: _foot_at(feet_plants[f], t, p.lift) for f in (0, 1)}, kin)
    return MotionClip(name, fps, hc.JOINT_NAMES, qpos, loop=False)


def step_back_clip(params: TurnParams = STEP_BACK, *, fps: float = CONTROL_HZ,
                   kin: HumanoidKinematics | None = None) -> MotionClip:
    """Step back ``params.back`` metres without turning (four small steps, as the turn's), ending standing."""
    return left_turn_clip(params, fps=fps, kin=kin, name="step-back")


def right_turn_clip(params: TurnParams = TurnParams(), *, fps: float = CONTROL_HZ,
                    kin: HumanoidKinematics | None = None) -> MotionClip:
    """The clockwise turn: the mirror of ``left_turn_clip``."""
    return left_turn_clip(params, fps=fps, kin=kin).mirror(name="right-turn")


# ---------------------------------------------------------------------------------------- sit
def sit_seated_root_z(params: SitParams = SitParams()) -> float:
    """Root (pelvis origin) height when the upright pelvis capsule rests on the seat, metres."""
    return params.seat_height + hc.PELVIS_DROP + hc.PELVIS_RADIUS


def sit_seat_center(params: SitParams = SitParams()) -> np.ndarray:
    """(3,) float64, clip frame, metres: the seat centre the sit clip's pelvis ends on."""
    return np.array([-params.seat_back, 0.0, params.seat_height])


def sit_clip(params: SitParams = SitParams(), *, fps: float = CONTROL_HZ,
             kin: HumanoidKinematics | None = None) -> MotionClip:
    """Sit down on a seat behind: lean forward over the feet, lower, settle upright, stay still."""
    kin = kin or HumanoidKinematics()
    p = params
    t_d0, t_d1 = p.start, p.start + p.descend
    t_s1 = t_d1 + p.settle
    total = t_s1 + p.hold
    times = np.arange(int(round(total * fps)) + 1) / fps
    z0, z1 = hc.STANDING_PELVIS_HEIGHT - 0.01, sit_seated_root_z(p)
    feet = {f: _flat_foot(0.0, (1.0 if f == 0 else -1.0) * p.foot_y, 0.0) for f in (0, 1)}

    def descent(t: float) -> float:
        return float(_minjerk((t - t_d0) / p.descend))

    def settle(t: float) -> float:
        return float(_minjerk((t - t_d1) / p.settle))

    def root(t: float) -> np.ndarray:
        s = descent(t)
        lean = float(_minjerk(2 * s)) * (1 - settle(t))
        return _root(-p.seat_back * s, 0.0, z0 + (z1 - z0) * s, 0.0, pitch=0.3 * lean)

    def posture(t: float) -> np.ndarray:
        lean = float(_minjerk(2 * descent(t))) * (1 - settle(t))
        seated = settle(t)
        return _angles(abdomen_y=1.0 * lean + 0.1 * seated, left_shoulder_1=-1.3 * lean - 0.4 * seated,
                       right_shoulder_1=-1.3 * lean - 0.4 * seated,
                       left_elbow=-0.3 - 0.9 * seated, right_elbow=-0.3 - 0.9 * seated,
                       left_hip_y=-1.5 * descent(t), right_hip_y=-1.5 * descent(t),
                       left_knee=1.5 * descent(t), right_knee=1.5 * descent(t))

    support = np.array([[-hc.FOOT_HEEL + p.com_margin, -p.foot_y], [hc.FOOT_TOE - p.com_margin, p.foot_y]])

    def com_box(t: float) -> np.ndarray | None:
        # Until the pelvis is on the seat, the CoM stays over the feet (heels at -FOOT_HEEL, toes at FOOT_TOE).
        return support if t_d0 < t <= t_d1 else None

    qpos = _solve_frames(times, root, posture, lambda t: feet, kin, com_box=com_box)
    return MotionClip("sit", fps, hc.JOINT_NAMES, qpos, loop=False)
