"""Each shipped policy does its job on a few seeded trials (seeds the figures never use), and the CLI runs.

Thresholds sit below what each policy measured on 96-200 trials (README), so a test fails when a
policy is broken or replaced by a worse one, not by the luck of a few trials.
"""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from scenesit.control.evaluate_subtask import evaluate_subtask
from scenesit.control.policy import POLICIES_DIR, load_net

_SHIPPED = {p.stem for p in POLICIES_DIR.glob("*.pt")}


def _needs(name: str):
    return pytest.mark.skipif(name not in _SHIPPED, reason=f"policy {name} not shipped yet")


@pytest.mark.parametrize(("sit", "rate"), [("sit-stage1", 0.5), ("sit-clip2", 0.75)])
def test_shipped_sit_seats_the_humanoid(sit: str, rate: float) -> None:
    """From the sit clip's first frame; ``sit-clip2`` (sit stage 1 on with a four times larger batch) seated
    89-99 % of the benchmark's trials where sit stage 1 seated 68-92 %."""
    if sit not in _SHIPPED:
        pytest.skip(f"policy {sit} not shipped yet")
    r = evaluate_subtask("sit", trials=12, seed=77, net=load_net(POLICIES_DIR / f"{sit}.pt"), threads=1)
    assert r.success_rate >= rate, r
    assert r.min_dist_mean < 0.25


@pytest.mark.parametrize("sit", ["sit", "sit-turn2"])
def test_shipped_sits_after_a_lone_left_turn(sit: str) -> None:
    """From the shipped left turn's end states (its clip's first frame on): both seated 85-95 % of the
    benchmark's trials after it."""
    if sit not in _SHIPPED:
        pytest.skip(f"policy {sit} not shipped yet")
    r = evaluate_subtask("sit", trials=16, seed=79, from_subtask="left-turn", net=load_net(POLICIES_DIR / f"{sit}.pt"),
                         threads=1)
    assert r.success_rate >= 0.6, r


@_needs("walk-stage1")
def test_shipped_walk_walks() -> None:
    """The open-loop walk falls after 1.2 s (72 control steps); the policy walks several times longer."""
    r = evaluate_subtask("walk", trials=8, seed=78, net=load_net(POLICIES_DIR / "walk-stage1.pt"),
                         mode="endurance", threads=1)
    assert r.mean_episode_length > 5 * 72, r


@pytest.mark.parametrize("turn", ["left-turn-stage1", "right-turn-stage1"])
def test_shipped_turns_turn(turn: str) -> None:
    if turn not in _SHIPPED:
        pytest.skip(f"policy {turn} not shipped yet")
    r = evaluate_subtask(turn.removesuffix("-stage1"), trials=8, seed=79, net=load_net(POLICIES_DIR / f"{turn}.pt"),
                         threads=1)
    assert r.success_rate >= 0.5, r


@pytest.mark.parametrize("turn", ["left-turn-goal", "right-turn-goal", "left-turn-goal3", "right-turn-goal3",
                                  "left-turn-goal4", "right-turn-goal4"])
def test_shipped_goal_turns_after_a_walk_end_on_their_heading(turn: str) -> None:
    """The turns on the 54-d state (the right ones the left ones' mirrors) from walk end states; the 50-d
    turns after walk (``left-turn``, ``right-turn``) turned 8 of these 24 each."""
    if turn not in _SHIPPED:
        pytest.skip(f"policy {turn} not shipped yet")
    r = evaluate_subtask(turn.split("-goal")[0], trials=24, seed=79, from_subtask="walk",
                         net=load_net(POLICIES_DIR / f"{turn}.pt"), threads=1)
    assert r.success_rate >= 0.6, r


def test_cli_train_and_evaluate_subtask(tmp_path) -> None:
    """`scenesit train` with a tiny budget writes a run folder; `evaluate-subtask --policy` reads it."""
    run = tmp_path / "turn"
    cli = [sys.executable, "-m", "scenesit.cli"]
    out = subprocess.run([*cli, "train", "left-turn", "--out", str(run), "--samples", "2048", "--envs", "16"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert (run / "policy.pt").is_file() and (run / "log.csv").is_file() and (run / "curve.png").is_file()
    out = subprocess.run([*cli, "evaluate-subtask", "left-turn", "--policy", str(run / "policy.pt"), "--trials", "4",
                          "--seed", "5", "--threads", "1", "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["trials"] == 4 and 0.0 <= report["success_rate"] <= 1.0 and report["seed"] == 5
    assert np.isfinite(report["mean_rp"])


def test_cli_mistakes_are_one_line(tmp_path) -> None:
    cli = [sys.executable, "-m", "scenesit.cli"]
    for args in (["evaluate-subtask", "sit", "--from-subtask", "walk", "--trials", "2"],
                 ["evaluate-subtask", "walk", "--policy", str(tmp_path / "missing.pt")],
                 ["evaluate-subtask", "walk", "--policy", str(POLICIES_DIR / "sit.pt")],   # another subtask's
                 ["train", "walk", "--samples", "0"]):
        out = subprocess.run([*cli, *args], capture_output=True, text=True, timeout=120)
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, (args, out.stderr)
        assert "Traceback" not in out.stderr


def _heading_change(policy: str, azimuth_deg: float, straight_s: float) -> float:
    """Degrees the shipped ``policy`` turns in 2 s toward a target 2 m out at ``azimuth_deg`` (+ left), after
    ``straight_s`` seconds from standing toward one straight ahead (one humanoid on the empty floor)."""
    import math

    import mujoco

    from scenesit.control.hierarchy import SubtaskDriver
    from scenesit.control.policy import load_policy
    from scenesit.control.worlds import floor_world
    from scenesit.motion.rotations import heading
    from scenesit.sim.humanoid import standing_qpos
    world = floor_world()
    model, data, idx = world.model, mujoco.MjData(world.model), world.idx
    data.qpos[idx.root_qpos:idx.root_qpos + 28] = standing_qpos()
    mujoco.mj_forward(model, data)
    walk = SubtaskDriver(load_policy(policy))
    yaws = []
    for seconds, azimuth in ((straight_s, 0.0), (2.0, math.radians(azimuth_deg))):
        root = data.qpos[idx.root_qpos:idx.root_qpos + 7]
        yaw = float(heading(root[3:7]))
        target = root[:2] + 2.0 * np.array([math.cos(yaw + azimuth), math.sin(yaw + azimuth)])
        yaws.append(yaw)
        for _ in range(int(round(seconds * 60))):
            data.ctrl[idx.actuators] = walk.act(model, data, idx, target_xy=target)
            mujoco.mj_step(model, data, nstep=4)
    assert data.qpos[idx.root_qpos + 2] > 0.6, "fell"
    final = float(heading(data.qpos[idx.root_qpos + 3:idx.root_qpos + 7]))
    return math.degrees((final - yaws[1] + math.pi) % (2 * math.pi) - math.pi)


@_needs("walk-sym")
def test_shipped_symmetric_walk_turns_toward_a_target_behind_it_on_its_right() -> None:
    """``walk-sym`` (the shipped walk, run mirrored toward targets right of 45 degrees) turns right as the walk turns
    left: in 2 s toward a target 120 degrees off, 63-86 degrees either way (the walk alone 19-44 degrees toward
    the right one; ``benchmarks/bench_walk_turning.py`` measures both over more trials)."""
    right = [_heading_change("walk-sym", -120.0, s) for s in (1.0, 1.5, 2.0)]
    left = [_heading_change("walk-sym", 120.0, s) for s in (1.0, 1.5, 2.0)]
    assert np.median(right) < -55.0, right   # the walk alone: -44, -41, -19
    assert np.median(left) > 45.0, left


@_needs("walk")
def test_shipped_walk_reaches_targets_from_standing() -> None:
    """populate-room spawns people standing: the walk starts from rest and reaches targets 3-5 m away."""
    r = evaluate_subtask("walk", trials=8, seed=80, net=load_net(POLICIES_DIR / "walk.pt"), standing=True, threads=1)
    assert r.standing and r.success_rate >= 0.75, r


@_needs("stop")
def test_shipped_stop_stops_a_walk() -> None:
    r = evaluate_subtask("stop", trials=8, seed=81, from_subtask="walk", net=load_net(POLICIES_DIR / "stop.pt"),
                         threads=1)
    assert r.success_rate >= 0.5, r


@_needs("meta")
def test_shipped_meta_seats_the_humanoid_from_easy_spawns() -> None:
    """The learned meta controller over the shipped subtasks (about 60 % of Easy trials, README): at least
    a quarter of 12 seeded trials; its first choice is to walk."""
    from scenesit.control.evaluate import evaluate
    from scenesit.control.meta import SUBTASKS
    r = evaluate("easy", "meta", trials=12, seed=79)
    assert r.success_rate >= 0.25, r
    assert np.asarray(r.transitions)[0, SUBTASKS.index("walk")] == 12


def test_a_sit_trial_can_start_from_the_end_states_of_another_turn_policy() -> None:
    """``from_policy``: the goal turn runs before the sit instead of the shipped ``left-turn``; its end
    states are another bank."""
    from scenesit.control.evaluate_subtask import _bank_file
    if "left-turn-goal" not in _SHIPPED:
        pytest.skip("policy left-turn-goal not shipped yet")
    own, goal = (np.load(_bank_file("left-turn", 4, 81, 1, policy)) for policy in (None, "left-turn-goal"))
    assert own["qpos"].shape == goal["qpos"].shape == (64, 28)
    assert not np.allclose(own["qpos"], goal["qpos"])
    r = evaluate_subtask("sit", trials=2, seed=81, from_subtask="left-turn", from_policy="left-turn-goal", threads=1)
    assert r.trials == 2 and r.from_subtask == "left-turn"
