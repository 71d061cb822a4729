"""The meta controller's environment: a decision every 0.5 s over the frozen subtask policies.

State (57-d): proprioception + chair feature, as sit's. Action (hybrid, ``distributions.Hybrid``):
``[k, x, y]``, k the subtask (``SUBTASKS`` order: walk, left turn, right turn, sit, stop, step back) and (x, y)
the walk target in the heading frame at the decision, metres (used when k is walk). One meta step
runs the chosen subtask policy for ``DECISION_STEPS`` = 30 control steps (60 Hz; 2 Hz decisions); a
subtask chosen again continues its reference clock, a new one starts it at 0 with the policy that
fits what ran before (``sequencing``: a turn after walk runs its fine-tuned policy, after stop its
stage-1 policy).

Reward (paper eq. 8): 1 when the pelvis touches the seat (the DESIGN.md seat contact) at the end of
the meta step, else ``0.5 * (-V_sit)``, ``V_sit`` the rate of change of the pelvis-seat-centre
distance over the meta step (m/s). An episode ends in success after 3.0 s of continuous seat contact,
in a fall (head below 0.6 m, torso past horizontal, or a body geom other than the feet on the floor),
or after 20 s (40 decisions).

Spawn (DESIGN.md protocol): the pelvis 1.75-2.25 m from the seat centre at an azimuth phi from the
seat's forward direction in the episode's zone (1: |phi| <= 90 deg, 2: 90 < |phi| <= 150, 3:
|phi| > 150), standing, heading toward the seat centre +- 15 deg.
"""
from __future__ import annotations

import math

import numpy as np

from scenesit.control.batch import BatchEnv, SimBatch, World
from scenesit.control.features import chair_feature_batch, proprioception_batch, walk_goal_batch
from scenesit.control.policy import ActorCritic
from scenesit.control.sequencing import policy_name, shipped_policy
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
ZONES = {1: (0.0, 90.0), 2: (90.0, 150.0), 3: (150.0, 180.0)}
"""Zone -> (low, high] of |phi|, degrees."""


def spawn_pose(seat_center: np.ndarray, seat_forward: np.ndarray, zone: int, rng: np.random.Generator) -> np.ndarray:
    """(3,) x, y (world, metres), yaw (radians) of a DESIGN.md spawn in ``zone`` around a seat (centre
    (2+,) world metres, forward (2+,) unit)."""
    lo, hi = ZONES[zone]
    phi = math.radians(rng.uniform(lo, hi)) * (1 if rng.random() < 0.5 else -1)
    r = rng.uniform(1.75, 2.25)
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
    """

    def __init__(self, n: int, *, zones: tuple[int, ...] = (1,), policies: dict[str, ActorCritic] | None = None,
                 worlds: list[World] | None = None, threads: int = 1, seed: int = 0) -> None:
        from scenesit.control.worlds import procedural_chair_worlds
        self.rng = np.random.default_rng(seed)
        self.n, self.zones = n, tuple(zones)
        self._given = dict(policies or {})
        self.nets: dict[str, ActorCritic] = {}
        self.refs = {s: Reference.load(s) for s in SUBTASKS}
        self.batch = BatchEnv(worlds if worlds is not None else procedural_chair_worlds(12), n, threads=threads)
        self.obs_size, self.act_size = 57, 3
        self.seat_center = np.array([self.batch.world(i).seat_center for i in range(n)])
        fwd = np.array([self.batch.world(i).seat_forward for i in range(n)])
        self.seat_yaw = np.arctan2(fwd[:, 1], fwd[:, 0])
        self.choice = np.full(n, -1)          # subtask index running in each world
        self.previous = np.full(n, -1)        # the subtask before it (-1: none)
        self.clock = np.zeros(n, dtype=np.int64)
        self.target = np.zeros((n, 2))
        self.decisions = np.zeros(n, dtype=np.int64)
        self.seated = np.zeros(n, dtype=np.int64)
        self.zone = np.ones(n, dtype=np.int64)
        self.min_dist = np.full(n, np.inf)
        self.history: list[list[int]] = [[] for _ in range(n)]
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
            self._return[i] = 0.0

    def reset(self) -> np.ndarray:
        """Spawn every world; returns (n, 57)."""
        self.reset_worlds(np.arange(self.n))
        return self.observe()

    def observe(self) -> np.ndarray:
        """(n, 57) proprioception + chair feature."""
        sim = self.batch.sim
        return np.concatenate([proprioception_batch(sim.qpos, sim.qvel, sim.feet),
                               chair_feature_batch(sim.qpos, self.seat_center, self.seat_yaw)], axis=1)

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
        self.previous[changed] = self.choice[changed]
        self.choice = k
        for i in range(self.n):
            self.history[i].append(int(k[i]))
        d0 = np.linalg.norm(sim.qpos[:, :3] - self.seat_center, axis=1)
        fell = np.zeros(self.n, dtype=bool)
        success = np.zeros(self.n, dtype=bool)
        for _ in range(DECISION_STEPS):
            sim = self.batch.step(self._subtask_targets(self.batch.sim))
            self.clock += 1
            self.seated = np.where(sim.on_seat, self.seated + 1, 0)
            success |= self.seated >= SEATED_STEPS
            fell |= (sim.head_z < 0.6) | (sim.up_z < 0.0) | sim.body_on_floor
            self.min_dist = np.minimum(self.min_dist, np.linalg.norm(sim.qpos[:, :3] - self.seat_center, axis=1))
        d1 = np.linalg.norm(sim.qpos[:, :3] - self.seat_center, axis=1)
        touching = sim.on_seat
        reward = np.where(touching, 1.0, 0.5 * -(d1 - d0) / (DECISION_STEPS / CONTROL_HZ))
        self.decisions += 1
        terminated = (fell & ~success) | success
        truncated = (self.decisions >= MAX_DECISIONS) & ~terminated
        self._return += reward
        info: dict = {"reward/meta": reward}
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
            self.reset_worlds(done)
        return self.observe(), reward, terminated, truncated, info
