"""The paper's main evaluation (Tables 1 and 3): sit down on a chair from a DESIGN.md spawn.

Each trial spawns a standing humanoid about 2 m from a chair (``meta.spawn_pose``, zone by
``setting``: easy = zone 1, hard = zones 2 and 3, or one zone; ``far``, beyond the paper, 2.25-5 m at any
azimuth) and runs a meta controller for at most
20 s over the shipped subtask policies (``meta.MetaEnv``: a decision every 0.5 s). Success: the
pelvis on the seat (DESIGN.md contact) for 3.0 s without a break; ``success_within_20cm``: the
pelvis within 0.20 m of the seat centre at the trial's end (the later systems' looser rule). Trials
run in waves of up to 64 worlds, each world's first episode one trial, seeded; ``workers`` processes
split the waves.

Controllers (``CONTROLLERS``):

- ``scripted``: rule-timed walk -> stop -> turn -> sit (``ScriptedMeta``, the rules of ``approach``):
  walk round the chair to a corner beside its front, across to the front, stop, a quarter turn to face
  the seat's forward direction, sit. ``stop`` is a recovery subtask beyond the paper's four.
- ``scripted-nostop``: the same without stop (the paper's subtasks only; the turn follows the walk).
- ``scripted-left`` / ``scripted-right``: one turn direction only and no stop (the paper's walk / left
  turn / sit baselines), approaching from the side that needs it.
- ``scripted-back``: ``scripted-nostop`` with the step back before sitting when the seat lies too far
  behind (``approach.BACK_TRIGGER``; ``step-back``, a recovery subtask beyond the paper).
- ``meta``: the learned meta controller (``load_policy("meta")``), when shipped.
- ``kinematic`` and ``holistic``: the paper's non-hierarchical baselines, Easy only. Kinematic plays
  the holistic clip (walk, stop, half turn, sit; ``motion.library.holistic_clip``) from the spawn, its
  first frame aligned to the spawn's position and yaw, with no physics: only its min dist means
  anything (success is reported as 0, the pelvis never touching a simulated seat). Holistic runs the
  policy trained to imitate that clip in physics (``tasks.holistic``, ``load_policy("holistic")``).
"""
from __future__ import annotations

import multiprocessing
import time
from dataclasses import asdict, dataclass, field
from functools import partial

import numpy as np
import torch

from scenesit.control.approach import TURNS, ScriptedRules
from scenesit.control.meta import DECISION_STEPS, SUBTASKS, MetaEnv
from scenesit.control.reference import to_heading, yaw_pitch_roll
from scenesit.control.tasks.sit import start_distance
from scenesit.conventions import CONTROL_HZ
from scenesit.errors import InputError

SETTINGS = {"easy": (1,), "hard": (2, 3), "zone1": (1,), "zone2": (2,), "zone3": (3,), "far": (4,)}
"""Setting -> spawn zones (drawn uniformly per trial; ``meta.ZONES``). ``far`` is beyond the paper: any
azimuth, 2.25-5 m from the seat, as a room's approaches are."""
CONTROLLERS = ("scripted", "scripted-nostop", "scripted-left", "scripted-right", "scripted-back", "meta", "kinematic",
               "holistic")
HOLISTIC = ("kinematic", "holistic")
"""The non-hierarchical baselines (Easy only, no subtasks)."""
WITHIN = 0.20
"""``success_within_20cm`` radius, metres."""
_WAVE = 64


class ScriptedMeta:
    """Rule-timed walk -> turn -> sit over a ``MetaEnv`` (the fixed-order baseline): one
    ``approach.ScriptedRules`` per world, with the legs round its lone chair (``approach.legs_round``).

    Args:
        env: the environment it drives (reads its worlds' seats and the humanoids' states).
        turns: the turn subtasks it may use; one only forces the side it approaches from.
        stop: stop walking before the turn.
        step_back: step back before sitting when the seat is too far behind (``approach.BACK_TRIGGER``).
    """

    def __init__(self, env: MetaEnv, turns: tuple[str, ...] = TURNS, stop: bool = False,
                 step_back: bool = False) -> None:
        self.env, self.turns, self.stop, self.step_back = env, turns, stop, step_back
        self.rules: list[ScriptedRules] = [ScriptedRules([], 0.0, turns) for _ in range(env.n)]

    def start(self, ids: np.ndarray) -> None:
        """Plan the legs of freshly spawned worlds ``ids`` (``MetaEnv.plan``, the sides its turns allow)."""
        env = self.env
        for i in np.asarray(ids, dtype=int):
            center = env.seat_center[i]
            self.rules[i] = ScriptedRules(env.plan(i, self.turns), float(env.seat_yaw[i]), self.turns, self.stop,
                                          seat_center=center.copy() if self.step_back else None,
                                          sit_distance=start_distance(env.batch.world(i).seat_size[1]))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(n, 3) meta actions ``[subtask index, target x, target y]`` (target in the heading frame)."""
        del obs  # The rules read the simulator's state.
        env, sim = self.env, self.env.batch.sim
        yaw = yaw_pitch_roll(sim.qpos[:, 3:7])[:, 0]
        out = np.zeros((env.n, 3))
        for i in range(env.n):
            running = SUBTASKS[env.choice[i]] if env.choice[i] >= 0 else ""
            steps = env.refs[running].n_steps if running else 0
            name, target = self.rules[i].decide(sim.qpos[i, :2], float(yaw[i]), running, int(env.clock[i]), steps)
            out[i, 0] = SUBTASKS.index(name)
            if target is not None:
                goal = np.zeros((1, 3))
                goal[0, :2] = target - sim.qpos[i, :2]
                out[i, 1:] = to_heading(goal, yaw[i:i + 1])[0, :2]
        return out


class LearnedMeta:
    """A meta policy (deterministic: the likeliest subtask, the mean target): ``net`` a network or the name
    of a shipped meta policy (default ``meta``)."""

    def __init__(self, env: MetaEnv, net=None) -> None:
        from scenesit.control.policy import load_policy
        self.env = env
        self.net = load_policy(net or "meta").net if net is None or isinstance(net, str) else net

    def start(self, ids: np.ndarray) -> None:
        """Nothing to plan: the policy reads the state."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(n, 3) meta actions (a network trained on the paper's 57-d state reads the first 57)."""
        return self.net.act(obs[:, :self.net.obs_size])


@dataclass
class EvaluationReport:
    """One ``scenesit evaluate --json`` object."""

    setting: str
    controller: str
    trials: int
    seed: int
    chairs: str
    success_rate: float
    success_within_20cm: float
    min_dist_mean: float
    min_dist_std: float
    falls: int
    mean_time_to_sit_s: float | None
    wall_s: float
    bumped: float | None = None
    """Share of trials in which the body touched the seating object outside the sit (``meta.BUMP_PENALTY``);
    None for the holistic baselines, which have no subtasks."""
    zones: dict = field(default_factory=dict)
    """Zone -> {trials, success_rate, min_dist_mean}."""
    styles: dict = field(default_factory=dict)
    """Chair style (the procedural style, ``sofa``, or the mesh's name) -> {trials, success_rate, falls}: the
    chairs a seed draws decide much of a score (the full model: 64.6 % of seed 2000's Easy trials, 74.6 % of
    seed 4000's)."""
    transitions: list = field(default_factory=list)
    """(k + 1, k + 1) counts, k = len(meta.SUBTASKS): rows from start and each subtask, columns to each
    subtask and end, over consecutive distinct subtasks of every trial (paper Fig. 6)."""

    def to_json(self) -> dict:
        """A JSON-ready dict."""
        return asdict(self)


def _controller(name: str, env: MetaEnv, net=None):
    if name == "meta":
        return LearnedMeta(env, net)
    turns = {"scripted-left": ("left-turn",), "scripted-right": ("right-turn",)}.get(name, TURNS)
    return ScriptedMeta(env, turns, stop=name == "scripted", step_back=name == "scripted-back")


def _worlds(chairs: str, chair_mesh: str | None, seed: int):
    from scenesit.control.worlds import HELDOUT_STYLES, TRAIN_STYLES, chair_world_from_mesh, procedural_chair_worlds
    if chair_mesh is not None:
        return [chair_world_from_mesh(chair_mesh)]
    return procedural_chair_worlds(12, seed=seed, styles=TRAIN_STYLES if chairs == "train" else HELDOUT_STYLES)


def _wave_size(wave: int, trials: int) -> int:
    """Trials in wave ``wave``: 64, the last one short."""
    return min(_WAVE, trials - wave * _WAVE)


def run_waves(waves: list[int], *, setting: str, controller: str, trials: int, seed: int, chairs: str,
              chair_mesh: str | None, threads: int, on_wave=None, net=None, policies=None) -> list[dict]:
    """Run the given waves (``_wave_size`` trials each) and return one dict per trial (``net``: the meta
    network; ``policies``: subtask networks replacing the shipped ones, ``meta.MetaEnv``)."""
    worlds = _worlds(chairs, chair_mesh, seed)
    if controller == "meta" and (net is None or isinstance(net, str)):  # a shipped meta runs its stand-ins
        from scenesit.control.policy import with_stand_in_nets
        policies = with_stand_in_nets(net or "meta", policies)
    if controller in HOLISTIC:
        given = (policies or {}).get("holistic")
        return _holistic_trials(waves, controller, trials, seed, worlds, threads, on_wave, given)
    out = []
    for wave in waves:
        n = _wave_size(wave, trials)
        env = MetaEnv(n, zones=SETTINGS[setting], worlds=worlds, threads=threads, seed=seed * 1000 + wave,
                      policies=policies)
        try:
            out += _wave(env, _controller(controller, env, net))
        finally:
            env.close()
        if on_wave is not None:
            on_wave(n)
    return out


def _holistic_trials(waves: list[int], controller: str, trials: int, seed: int, worlds, threads: int, on_wave,
                     net=None) -> list[dict]:
    """The non-hierarchical baselines' trials (Zone-1 spawns of ``tasks.holistic.Holistic``), per wave."""
    from scenesit.control.evaluate_subtask import run_trials
    from scenesit.control.tasks import Holistic
    config = Holistic.with_overrides(rsi=0.0)
    out = []
    for wave in waves:
        n = _wave_size(wave, trials)
        if controller == "kinematic":
            min_dist = _kinematic_min_dist(n, worlds, seed * 1000 + wave)
            success, fell, length, final = np.zeros(n, bool), np.zeros(n, bool), np.zeros(n), min_dist * np.nan
        else:
            if net is None:
                from scenesit.control.policy import load_policy
                net = load_policy("holistic").net
            success, fell, length, _, min_dist, final = run_trials("holistic", net, config, worlds, n,
                                                                   seed * 1000 + wave, threads, False)
        out += [{"zone": 1, "chair": worlds[i % len(worlds)].name, "success": bool(success[i]), "fell": bool(fell[i]),
                 "min_dist": float(min_dist[i]), "final_dist": float(final[i]),
                 "decisions": int(np.ceil(length[i] / DECISION_STEPS)),
                 "subtasks": []} for i in range(n)]
        if on_wave is not None:
            on_wave(n)
    return out


def _kinematic_min_dist(n: int, worlds, seed: int) -> np.ndarray:
    """(n,) the kinematic baseline's min pelvis-seat-centre distance, metres: the holistic clip's root
    path from ``n`` seeded Zone-1 spawns, the worlds taken in turn."""
    from scenesit.control.tasks import Holistic
    task, rng = Holistic(1), np.random.default_rng(seed)
    ref = task.ref
    out = np.zeros(n)
    for i in range(n):
        world = worlds[i % len(worlds)]
        dx, dy, dyaw = task.placement(0, world, ref.qpos[0], rng)
        c, s = np.cos(dyaw), np.sin(dyaw)
        x, y = ref.qpos[:, 0], ref.qpos[:, 1]
        path = np.column_stack([c * x - s * y + dx, s * x + c * y + dy, ref.qpos[:, 2]])
        out[i] = float(np.min(np.linalg.norm(path - world.seat_center, axis=1)))
    return out


def drive_step(env: MetaEnv, ctrl, action: np.ndarray) -> tuple:
    """One decision of ``env`` (``MetaEnv.step``'s tuple); the worlds that ended respawn, and ``ctrl`` (a
    ``ScriptedMeta`` or ``LearnedMeta``) plans them."""
    out = env.step(action)
    done = out[4].get("done_ids", np.zeros(0, dtype=int))
    if len(done):
        ctrl.start(done)
    return out


def _wave(env: MetaEnv, ctrl) -> list[dict]:
    obs = env.reset()
    zone = env.zone.copy()
    ctrl.start(np.arange(env.n))
    alive = np.ones(env.n, dtype=bool)
    trials: list[dict | None] = [None] * env.n
    while alive.any():
        obs, _, term, _, info = drive_step(env, ctrl, ctrl.act(obs))   # respawned worlds are not counted
        for j, i in enumerate(info.get("done_ids", ())):
            if alive[i]:
                alive[i] = False
                success = bool(info["episode_success"][j])
                trials[i] = {"zone": int(zone[i]), "chair": env.batch.world(i).name, "success": success,
                             "fell": bool(term[i]) and not success,
                             "min_dist": float(info["episode_min_dist"][j]),
                             "final_dist": float(info["episode_final_dist"][j]),
                             "decisions": int(info["episode_length"][j]),
                             "bumped": bool(info["episode_bumped"][j]),
                             "subtasks": [int(k) for k in info["episode_subtasks"][j]]}
    return trials


def transition_counts(histories: list[list[int]]) -> np.ndarray:
    """(k + 1, k + 1) int counts of consecutive distinct subtasks (rows: start + subtasks; columns:
    subtasks + end)."""
    m = np.zeros((len(SUBTASKS) + 1, len(SUBTASKS) + 1), dtype=np.int64)
    for h in histories:
        seq = [k for j, k in enumerate(h) if j == 0 or k != h[j - 1]]
        prev = 0
        for k in seq:
            m[prev, k] += 1
            prev = k + 1
        m[prev, len(SUBTASKS)] += 1
    return m


def evaluate(setting: str = "easy", controller: str = "scripted", *, trials: int = 100, seed: int = 2000,
             chairs: str = "train", chair_mesh: str | None = None, workers: int = 1, threads: int = 1,
             progress: bool = False, net=None, policies: dict | None = None) -> EvaluationReport:
    """Run the seeded trials of a setting with a controller and report (see the module docstring).

    ``net``: with ``controller="meta"``, this meta network (one process) or the name of a shipped meta
    policy instead of ``meta``; ``policies``: subtask name -> network run instead of the shipped one
    (one process).

    Raises:
        InputError: unknown setting, controller or chair option, or a non-positive count.
    """
    if setting not in SETTINGS:
        raise InputError(f"unknown setting {setting!r}: expected one of {', '.join(SETTINGS)}")
    if controller not in CONTROLLERS:
        raise InputError(f"unknown controller {controller!r}: expected one of {', '.join(CONTROLLERS)}")
    if chairs not in ("train", "heldout"):
        raise InputError(f"`chairs` should be train or heldout: got {chairs!r}")
    if trials <= 0 or workers <= 0 or threads <= 0:
        raise InputError("trials, workers and threads should be positive")
    if controller in HOLISTIC and setting not in ("easy", "zone1"):
        raise InputError(f"the {controller} baseline runs the Easy setting only (the paper's Table 1)")
    named = net is None or isinstance(net, str)
    if controller in ("meta", "holistic") and named and not (policies or {}).get(controller):
        from scenesit.control.policy import load_policy
        loaded = load_policy(net or controller)  # fail early and clearly when it is not shipped
        if controller == "meta" and not getattr(loaded.net, "n_choices", 0):
            raise InputError(f"{loaded.name!r} is a subtask policy, not a meta policy")
    t0 = time.perf_counter()
    waves = list(range(-(-trials // _WAVE)))
    job = partial(run_waves, setting=setting, controller=controller, trials=trials, seed=seed, chairs=chairs,
                  chair_mesh=chair_mesh, threads=threads)
    if isinstance(net, str):  # a shipped policy's name travels to the worker processes
        job, net = partial(job, net=net), None
    given = {k: v for k, v in (("net", net), ("policies", policies)) if v is not None}
    torch_threads = torch.get_num_threads()
    torch.set_num_threads(1)   # as in the workers: a policy's outputs differ in the last bits with torch's thread count
    try:
        results = job(waves, **given) if given else _run(job, waves, workers, progress, trials)
    finally:
        torch.set_num_threads(torch_threads)
    success = np.array([r["success"] for r in results])
    fell = np.array([r["fell"] for r in results])
    min_dist = np.array([r["min_dist"] for r in results])
    zone = np.array([r["zone"] for r in results])
    sit_t = [r["decisions"] * DECISION_STEPS / CONTROL_HZ for r in results if r["success"]]
    zones = {int(z): {"trials": int(np.sum(zone == z)), "success_rate": float(np.mean(success[zone == z])),
                      "min_dist_mean": float(np.mean(min_dist[zone == z]))} for z in sorted(set(zone.tolist()))}
    chair = np.array([r["chair"] for r in results])
    styles = {str(c): {"trials": int(np.sum(chair == c)), "success_rate": float(np.mean(success[chair == c])),
                       "falls": int(np.sum(fell[chair == c]))} for c in sorted(set(chair))}
    return EvaluationReport(
        setting=setting, controller=controller, trials=trials, seed=seed, chairs="mesh" if chair_mesh else chairs,
        success_rate=float(np.mean(success)),
        success_within_20cm=float(np.mean([r["final_dist"] <= WITHIN for r in results])),  # kinematic: NaN, not within
        min_dist_mean=float(np.mean(min_dist)), min_dist_std=float(np.std(min_dist)),
        falls=int(np.sum(fell)), mean_time_to_sit_s=float(np.mean(sit_t)) if sit_t else None,
        wall_s=round(time.perf_counter() - t0, 2), zones=zones, styles=styles,
        bumped=float(np.mean([r["bumped"] for r in results])) if "bumped" in results[0] else None,
        transitions=transition_counts([r["subtasks"] for r in results]).tolist())


def _run(job: partial, waves: list[int], workers: int, progress: bool, trials: int) -> list[dict]:
    bar = None
    if progress:
        from rich.progress import Progress
        bar = Progress(transient=True)
        bar.start()
        task = bar.add_task("evaluate", total=trials)
    tick = (lambda n: bar.update(task, advance=n)) if bar is not None else None
    try:
        if workers == 1 or len(waves) == 1:
            return job(waves, on_wave=tick)
        from concurrent.futures import ProcessPoolExecutor
        chunks = [waves[k::workers] for k in range(workers) if waves[k::workers]]
        # Spawned, not forked: a child forked after this process ran torch hangs in its first torch call.
        with ProcessPoolExecutor(len(chunks), mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_one_torch_thread) as pool:
            futures = [pool.submit(job, c) for c in chunks]
            by_wave: dict[int, list[dict]] = {}
            for c, f in zip(chunks, futures):
                res = f.result()
                pos = 0
                for w in c:
                    n = _wave_size(w, trials)
                    by_wave[w] = res[pos:pos + n]
                    pos += n
                    if tick:
                        tick(n)
            return [r for w in waves for r in by_wave[w]]
    finally:
        if bar is not None:
            bar.stop()


def _one_torch_thread() -> None:
    """A worker's torch runs on one thread, as ``evaluate``'s own: the same trials give the same results with
    any number of workers, and the workers share the cores (two torch pools each spinning over both cores made
    two workers five times slower than one)."""
    torch.set_num_threads(1)


def plot_transitions(report: EvaluationReport, path: str) -> None:
    """The subtask transition matrix as a PNG (row-normalised, counts in the cells)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from scenesit.atomic import atomic_path
    m = np.array(report.transitions, dtype=np.float64)
    frac = m / np.maximum(m.sum(axis=1, keepdims=True), 1)
    k = len(SUBTASKS) + 1
    fig, ax = plt.subplots(figsize=(5.2, 4.6), dpi=100)
    ax.imshow(frac, cmap="Blues", vmin=0, vmax=1)
    names = [s.replace("-", " ") for s in SUBTASKS]
    ax.set_xticks(range(k), [*names, "end"], rotation=30)
    ax.set_yticks(range(k), ["start", *names])
    for r in range(k):
        for c in range(k):
            if m[r, c]:
                ax.text(c, r, f"{int(m[r, c])}", ha="center", va="center", color="black" if frac[r, c] < 0.6 else "white")
    ax.set_xlabel("to")
    ax.set_ylabel("from")
    ax.set_title(f"{report.controller}, {report.setting}: {100 * report.success_rate:.1f} % seated")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
