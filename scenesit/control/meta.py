"""The meta controller's environment: a decision every 0.5 s over the frozen subtask policies.

State (69-d): the paper's 57 (proprioception + chair feature, as sit's), then the plan (``PLAN_SIZE``,
beyond the paper, ``plan_feature``): where the planned path (``approach.legs_round``, the side with the
cheaper ``approach.path_cost``) leads, and which subtask runs and how far through its clip. A network
trained on the paper's 57 (its ``obs_size``) reads the first 57. Action (hybrid, ``distributions.Hybrid``):
``[k, x, y]``, k the subtask (``SUBTASKS`` order: walk, left turn, right turn, sit, stop, step back) and (x, y)
the walk target in the heading frame at the decision, metres (used when k is walk). One meta step
runs the chosen subtask policy for ``DECISION_STEPS`` = 30 control steps (60 Hz; 2 Hz decisions); a
subtask chosen again continues its reference clock, a new one starts it at 0 with the policy that
fits what ran before (``sequencing``: a turn after walk runs its fine-tuned policy, after stop its
stage-1 policy).

Reward (paper eq. 8): 1 when the pelvis touches the seat (the DESIGN.md seat contact) at the end of
the meta step, else ``0.5 * (-V_sit)``, ``V_sit`` the rate of change of the pelvis-seat-centre
distance over the meta step (m/s); beyond the paper, less ``bump_penalty`` (``BUMP_PENALTY`` where a stage
sets it) when the humanoid touched the seating object during the step while a subtask other than sit ran.
An episode ends in success after 3.0 s of continuous seat contact,
in a fall (head below 0.6 m, torso past horizontal, or a body geom other than the feet on the floor),
or after 20 s (40 decisions).

Spawn (DESIGN.md protocol): the pelvis 1.75-2.25 m from the seat centre at an azimuth phi from the
seat's forward direction in the episode's zone (1: |phi| <= 90 deg, 2: 90 < |phi| <= 150, 3:
|phi| > 150), standing, heading toward the seat centre +- 15 deg.
"""
from __future__ import annotations

import math

import numpy as np

from scenesit.control import approach
from scenesit.control.batch import BatchEnv, SimBatch, World
from scenesit.control.features import chair_feature_batch, proprioception_batch, walk_goal_batch
from scenesit.control.policy import ActorCritic
from scenesit.control.sequencing import policy_name, shipped_policy
from scenesit.control.tasks import turn
from scenesit.control.reference import Reference, to_heading, yaw_pitch_roll
from scenesit.conventions import CONTROL_HZ
from scenesit.sim.humanoid import standing_qpos

SUBTASKS = ("walk", "left-turn", "right-turn", "sit", "stop", "step-back")
"""The meta controller's choices, in action-index order: the paper's four, then two beyond the paper:
``stop`` (walk to a standstill, after which a turn runs its stage-1 policy, ``sequencing``) and
``step-back`` (0.3 m back from standing, ``tasks.step_back``). A network with fewer choices (trained
before a later one was added) still drives the environment; it never picks the later ones."""
DECISION_STEPS = CONTROL_HZ // 2
"""Control steps per meta decision (30: 2 Hz)."""
SEATED_STEPS = 3 * CONTROL_HZ
"""Control steps of continuous seat contact that make a success (3.0 s)."""
MAX_DECISIONS = 40
"""Decisions per episode (20 s)."""
ZONES = {1: (0.0, 90.0), 2: (90.0, 150.0), 3: (150.0, 180.0), 4: (0.0, 180.0)}
"""Zone -> (low, high] of |phi|, degrees. Zones 1-3 are DESIGN.md's, 1.75-2.25 m from the seat; zone 4
(beyond the paper) is the far approach of a furnished room, any azimuth ``FAR_RANGE`` away."""
SPAWN_RANGE = (1.75, 2.25)
"""DESIGN.md's spawn distance from the seat centre, metres (zones 1-3)."""
FAR_RANGE = (2.25, 5.0)
"""Zone 4's spawn distance, metres: ``populate-room`` starts people 1.5 m or more from a seat's front,
across the room (in 20 generated rooms 92 of 118 paths were longer than 2.5 m)."""
BUMP_PENALTY = 0.5
"""Reward off a decision in which the body touched the seating object outside the sit (``MetaEnv``): eq. 8
pays for closing on the seat, and the full model trained on it alone walked round the chair close enough to
touch it (feet and shins on its legs and front corners) in 184 of 512 Easy trials (seed 2000), which seated 41 %
against 80 % of the rest; 54 of the 60 trials that never began the sit had touched it."""
PAPER_SIZE = 57
"""The paper's meta state: proprioception (50) + chair feature (7)."""
PLAN_SIZE = 12
"""The plan's part of the state (``plan_feature``)."""


def plan_feature(pos: np.ndarray, yaw: float, legs: list[np.ndarray], running: int, clock: int,
                 clip_steps: int) -> np.ndarray:
    """(``PLAN_SIZE``,) the plan as the meta controller sees it: the pursuit point ``approach.LOOKAHEAD``
    along the path and the path's end (the seat's front point), each (x, y) in the heading frame, metres;
    the path's length left, metres; the running subtask one-hot (``SUBTASKS`` order; zeros before the
    first); the running clip's progress (control steps over its length, capped at 2).

    Args:
        pos: (2,) root xy, world metres; yaw: heading, radians.
        legs: the path's waypoints left ((2,) world xy each; the last the front point; none: at it).
        running: index of the running subtask in ``SUBTASKS`` (-1: none); clock: its control steps so far;
        clip_steps: its clip's length, control steps.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    local = lambda p: [c * (p[0] - pos[0]) + s * (p[1] - pos[1]), -s * (p[0] - pos[0]) + c * (p[1] - pos[1])]
    legs = legs or [np.asarray(pos, dtype=np.float64)[:2]]   # no path: there already
    out = np.zeros(PLAN_SIZE)
    out[0:2] = local(approach.pursuit_point(pos, legs))
    out[2:4] = local(legs[-1])
    out[4] = approach.path_left(pos, legs)
    if running >= 0:
        out[5 + running] = 1.0
        out[11] = min(clock / max(clip_steps, 1), 2.0)
    return out


def footprints(worlds: list[World]) -> tuple[np.ndarray, np.ndarray]:
    """Per scene variant, how far the seating object extends from the seat centre to the seat's right and
    left ((k, 2), ``approach.legs_round``'s ``sides``) and its back's u ((k,), seat frame), metres, from its
    geoms' bounding spheres (a safe over-estimate). The sides are measured apart: a bench's end place has the
    bench on one side, and a footprint as wide on the other sent the Easy walks from that side round the
    bench's far end (1,000 Easy trials at seed 2000, the full model: 64.7 -> 67.0 %)."""
    import mujoco
    sides, back = np.zeros((len(worlds), 2)), np.zeros(len(worlds))
    for k, world in enumerate(worlds):
        data = mujoco.MjData(world.model)
        mujoco.mj_kinematics(world.model, data)
        g = world.seat_geoms
        rel = data.geom_xpos[g, :2] - world.seat_center[:2]
        f, lat = approach.seat_axes(world.seat_forward)
        r = world.model.geom_rbound[g]
        across = rel @ lat
        sides[k] = [min(float(np.max(r - across)), 1.5), min(float(np.max(across + r)), 1.5)]
        back[k] = float(np.min(rel @ f - r))
    return sides, back


def spawn_pose(seat_center: np.ndarray, seat_forward: np.ndarray, zone: int, rng: np.random.Generator) -> np.ndarray:
    """(3,) x, y (world, metres), yaw (radians) of a spawn in ``zone`` (``ZONES``) around a seat (centre
    (2+,) world metres, forward (2+,) unit), facing the seat within 15 degrees."""
    lo, hi = ZONES[zone]
    phi = math.radians(rng.uniform(lo, hi)) * (1 if rng.random() < 0.5 else -1)
    r = rng.uniform(*(FAR_RANGE if zone == 4 else SPAWN_RANGE))
    fwd = math.atan2(seat_forward[1], seat_forward[0])
    x = seat_center[0] + r * math.cos(fwd + phi)
    y = seat_center[1] + r * math.sin(fwd + phi)
    toward = math.atan2(seat_center[1] - y, seat_center[0] - x)
    return np.array([x, y, toward + math.radians(rng.uniform(-15.0, 15.0))])


class MetaEnv:
    """Batched meta-controller environment (the ``VecEnv`` interface, one step = one decision).

    Args:
        n: number of worlds.
        zones: spawn zones drawn from uniformly per episode.
        policies: subtask name -> network; default the shipped policies.
        worlds: scene variants (default: procedural training chairs).
        threads: stepping threads.
        seed: seeds spawns.
        plan: observe the plan (69-d); False: the paper's 57-d state only.
        bump_penalty: reward taken off a decision in which the humanoid touched the seating object while a
            subtask other than sit ran (``BUMP_PENALTY``; 0, the default: the paper's eq. 8 alone).
    """

    def __init__(self, n: int, *, zones: tuple[int, ...] = (1,), policies: dict[str, ActorCritic] | None = None,
                 worlds: list[World] | None = None, threads: int = 1, seed: int = 0, plan: bool = True,
                 bump_penalty: float = 0.0) -> None:
        from scenesit.control.worlds import procedural_chair_worlds
        self.rng = np.random.default_rng(seed)
        self.n, self.zones = n, tuple(zones)
        self.bump_penalty = float(bump_penalty)
        self._given = dict(policies or {})
        self.nets: dict[str, ActorCritic] = {}
        self.refs = {s: Reference.load(s) for s in SUBTASKS}
        self.batch = BatchEnv(worlds if worlds is not None else procedural_chair_worlds(12), n, threads=threads)
        self.obs_size, self.act_size = PAPER_SIZE + (PLAN_SIZE if plan else 0), 3
        self.seat_center = np.array([self.batch.world(i).seat_center for i in range(n)])
        fwd = np.array([self.batch.world(i).seat_forward for i in range(n)])
        self.seat_yaw = np.arctan2(fwd[:, 1], fwd[:, 0])
        self.seat_forward = fwd[:, :2]
        sides, back = footprints(self.batch.worlds)
        self.sides, self.back = sides[self.batch.world_of], back[self.batch.world_of]
        self.legs: list[list[np.ndarray]] = [[] for _ in range(n)]
        self.choice = np.full(n, -1)          # subtask index running in each world
        self.previous = np.full(n, -1)        # the subtask before it (-1: none)
        self.clock = np.zeros(n, dtype=np.int64)
        self.heading0 = np.zeros(n)           # world yaw where the running subtask began (a turn's goal)
        self.target = np.zeros((n, 2))
        self.decisions = np.zeros(n, dtype=np.int64)
        self.seated = np.zeros(n, dtype=np.int64)
        self.zone = np.ones(n, dtype=np.int64)
        self.min_dist = np.full(n, np.inf)
        self.history: list[list[int]] = [[] for _ in range(n)]
        self.bumped = np.zeros(n, dtype=bool)  # the episode touched the seating object outside the sit
        self._return = np.zeros(n)

    def close(self) -> None:
        """Release the stepping threads."""
        self.batch.close()

    def reset_worlds(self, ids: np.ndarray) -> None:
        """Spawn the worlds ``ids`` afresh."""
        for i in np.asarray(ids, dtype=int):
            self.zone[i] = self.zones[int(self.rng.integers(len(self.zones)))]
            world = self.batch.world(i)
            x, y, yaw = spawn_pose(world.seat_center, world.seat_forward, int(self.zone[i]), self.rng)
            self.batch.set_state(i, standing_qpos(x, y, yaw), np.zeros(27))
            self.choice[i], self.previous[i], self.clock[i], self.decisions[i], self.seated[i] = -1, -1, 0, 0, 0
            self.min_dist[i] = np.linalg.norm(self.batch.sim.qpos[i, :3] - self.seat_center[i])
            self.history[i] = []
            self.bumped[i] = False
            self._return[i] = 0.0
            self.legs[i] = self.plan(i)

    def plan(self, i: int, turns: tuple[str, ...] = ("left-turn", "right-turn")) -> list[np.ndarray]:
        """Waypoints (2,) world xy from world ``i``'s humanoid round its seating object to the seat's front
        point (``approach.legs_round``), from the side whose quarter turn is in ``turns``, the cheaper
        (``approach.path_cost``) when both are."""
        sim = self.batch.sim
        pos, yaw = sim.qpos[i, :2], float(yaw_pitch_roll(sim.qpos[i:i + 1, 3:7])[0, 0])
        depth = self.batch.world(i).seat_size[1]
        plans = [approach.legs_round(pos, self.seat_center[i], self.seat_forward[i], depth, self.sides[i],
                                     self.back[i], side)
                 for side in (1.0, -1.0) if approach.turn_for_side(side) in turns]
        return min(plans, key=lambda legs: approach.path_cost(pos, yaw, legs))

    def reset(self) -> np.ndarray:
        """Spawn every world; returns (n, 69)."""
        self.reset_worlds(np.arange(self.n))
        return self.observe()

    def observe(self) -> np.ndarray:
        """(n, obs_size) proprioception + chair feature + plan (``plan_feature``; waypoints passed are dropped)."""
        sim = self.batch.sim
        yaw = yaw_pitch_roll(sim.qpos[:, 3:7])[:, 0]
        plan = np.zeros((self.n, PLAN_SIZE))
        for i in range(self.n):
            approach.advance(sim.qpos[i, :2], self.legs[i])
            k = int(self.choice[i])
            plan[i] = plan_feature(sim.qpos[i, :2], float(yaw[i]), self.legs[i], k, int(self.clock[i]),
                                   self.refs[SUBTASKS[k]].n_steps if k >= 0 else 0)
        return np.concatenate([proprioception_batch(sim.qpos, sim.qvel, sim.feet),
                               chair_feature_batch(sim.qpos, self.seat_center, self.seat_yaw), plan], axis=1
                              )[:, :self.obs_size]

    def net(self, subtask: str, previous: str | None) -> ActorCritic:
        """The network running ``subtask`` after ``previous`` (``sequencing.policy_name``): given at
        construction (by policy name, else by subtask), else the shipped one."""
        key = policy_name(subtask, previous)
        if key not in self.nets:
            given = self._given.get(key, self._given.get(subtask))
            self.nets[key] = given if given is not None else shipped_policy(key).net
        return self.nets[key]

    def _subtask_targets(self, sim: SimBatch) -> np.ndarray:
        """(n, 21) PD targets of every world's running subtask policy for the next control step."""
        targets = np.zeros((self.n, 21))
        prop = proprioception_batch(sim.qpos, sim.qvel, sim.feet)
        for k, name in enumerate(SUBTASKS):
            for prev in np.unique(self.previous[self.choice == k]):
                ids = np.flatnonzero((self.choice == k) & (self.previous == prev))
                targets[ids] = self._targets(name, SUBTASKS[prev] if prev >= 0 else None, ids, sim, prop)
        return targets

    def _targets(self, name: str, previous: str | None, ids: np.ndarray, sim: SimBatch, prop: np.ndarray) -> np.ndarray:
        """(len(ids), 21) PD targets of subtask ``name`` (after ``previous``) in worlds ``ids``."""
        obs = prop[ids]
        if name == "walk":
            obs = np.concatenate([obs, walk_goal_batch(sim.qpos[ids], self.target[ids])], axis=1)
        elif name == "sit":
            obs = np.concatenate([obs, chair_feature_batch(sim.qpos[ids], self.seat_center[ids], self.seat_yaw[ids])],
                                 axis=1)
        ref = self.refs[name]
        if name in ("left-turn", "right-turn"):
            obs = np.concatenate([obs, turn.goal_feature(ref, sim.qpos[ids], sim.qvel[ids], self.heading0[ids],
                                                       ref.row(self.clock[ids]))],
                                 axis=1)
        return ref.joints[ref.row(self.clock[ids] + 1)] + np.clip(self.net(name, previous).act(obs), -1, 1)

    def step(self, action: np.ndarray):
        """One decision (30 control steps) for every world; worlds that end are respawned."""
        action = np.asarray(action, dtype=np.float64)
        k = np.clip(np.round(action[:, 0]).astype(int), 0, len(SUBTASKS) - 1)
        sim = self.batch.sim
        yaw = yaw_pitch_roll(sim.qpos[:, 3:7])[:, 0]
        local = np.zeros((self.n, 3))
        local[:, :2] = action[:, 1:3]
        world_offset = to_heading(local, -yaw)[:, :2]        # heading frame -> world (rotate by +yaw)
        walk = k == 0
        self.target[walk] = sim.qpos[walk, :2] + world_offset[walk]
        changed = k != self.choice
        self.clock[changed] = 0
        self.heading0[changed] = yaw[changed]
        self.previous[changed] = self.choice[changed]
        self.choice = k
        for i in range(self.n):
            self.history[i].append(int(k[i]))
        d0 = np.linalg.norm(sim.qpos[:, :3] - self.seat_center, axis=1)
        fell = np.zeros(self.n, dtype=bool)
        success = np.zeros(self.n, dtype=bool)
        bumped = np.zeros(self.n, dtype=bool)
        sitting = k == SUBTASKS.index("sit")
        for _ in range(DECISION_STEPS):
            sim = self.batch.step(self._subtask_targets(self.batch.sim))
            self.clock += 1
            self.seated = np.where(sim.on_seat, self.seated + 1, 0)
            success |= self.seated >= SEATED_STEPS
            fell |= (sim.head_z < 0.6) | (sim.up_z < 0.0) | sim.body_on_floor
            bumped |= sim.on_furniture & ~sitting
            self.min_dist = np.minimum(self.min_dist, np.linalg.norm(sim.qpos[:, :3] - self.seat_center, axis=1))
        d1 = np.linalg.norm(sim.qpos[:, :3] - self.seat_center, axis=1)
        touching = sim.on_seat
        approach_term = np.where(touching, 1.0, 0.5 * -(d1 - d0) / (DECISION_STEPS / CONTROL_HZ))
        self.bumped |= bumped
        bump_term = -self.bump_penalty * bumped
        reward = approach_term + bump_term
        self.decisions += 1
        terminated = (fell & ~success) | success
        truncated = (self.decisions >= MAX_DECISIONS) & ~terminated
        self._return += reward
        info: dict = {"reward/meta": approach_term, "reward/bump": bump_term}
        done = np.flatnonzero(terminated | truncated)
        if len(done):
            info["final_obs"] = self.observe()
            info["done_ids"] = done
            info["episode_return"] = self._return[done].copy()
            info["episode_length"] = self.decisions[done].copy()
            info["episode_success"] = success[done]
            info["episode_min_dist"] = self.min_dist[done].copy()
            info["episode_final_dist"] = d1[done].copy()
            info["episode_zone"] = self.zone[done].copy()
            info["episode_subtasks"] = [list(self.history[i]) for i in done]
            info["episode_bumped"] = self.bumped[done].copy()
            self.reset_worlds(done)
        return self.observe(), reward, terminated, truncated, info
