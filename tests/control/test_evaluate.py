"""The main evaluation: transition counts by hand, the pursuit target, the scripted controller's plan,
and a short seeded run of the whole protocol with its report."""
from __future__ import annotations

import json

import numpy as np
import pytest

from scenesit.control.approach import pursuit_point
from scenesit.control.evaluate import ScriptedMeta, evaluate, plot_transitions, transition_counts
from scenesit.control.meta import SUBTASKS, MetaEnv
from scenesit.control.policy import ActorCritic
from scenesit.control.worlds import seat_world
from scenesit.errors import InputError
from scenesit.schema import Seat


@pytest.fixture(scope="module")
def box_world():
    box = np.array([[x, y, z] for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (0.0, 0.45)])
    seat = Seat(id=0, object_id=0, kind="stool", center=np.array([0.0, 0.0, 0.45]),
                forward=np.array([1.0, 0.0, 0.0]), size=np.array([0.5, 0.5]), height=0.45, has_backrest=False)
    return seat_world([box], seat, kind="stool")


def test_transition_counts_by_hand() -> None:
    walk, left, right, sit = range(4)
    end = len(SUBTASKS)
    m = transition_counts([[walk, walk, left, left, sit], [walk, right, walk], [sit]])
    expected = np.zeros((end + 1, end + 1), dtype=int)
    expected[0, walk] = 2           # two trials start walking
    expected[0, sit] = 1
    expected[1 + walk, left] = 1
    expected[1 + left, sit] = 1
    expected[1 + sit, end] = 2      # two trials end sitting
    expected[1 + walk, right] = 1
    expected[1 + right, walk] = 1
    expected[1 + walk, end] = 1
    np.testing.assert_array_equal(m, expected)


def test_pursuit_point_follows_the_path_and_extends_its_end() -> None:
    legs = [np.array([1.0, 0.0]), np.array([1.0, 1.0])]
    np.testing.assert_allclose(pursuit_point(np.zeros(2), legs, 0.5), [0.5, 0.0])
    np.testing.assert_allclose(pursuit_point(np.zeros(2), legs, 1.5), [1.0, 0.5])
    np.testing.assert_allclose(pursuit_point(np.array([1.0, 0.8]), legs[1:], 2.0), [1.0, 2.8])  # past the end


def test_scripted_plan_goes_round_to_the_front_and_turns_to_face_forward(box_world) -> None:
    nets = {s: ActorCritic({"walk": 52, "sit": 57}.get(s, 50), 21, (8,)) for s in SUBTASKS}
    env = MetaEnv(1, policies=nets, worlds=[box_world], seed=0)
    env.reset()
    from scenesit.sim.humanoid import standing_qpos
    env.batch.set_state(0, standing_qpos(-2.0, 0.3, 0.0), np.zeros(27))   # behind the stool, facing +X
    ctrl = ScriptedMeta(env)
    ctrl.start(np.array([0]))
    legs = np.array(ctrl.rules[0].legs)
    side = np.sign(legs[-2][1])
    # the right side: a walk round the left would turn right onto the last leg (approach.path_cost)
    assert side == -1.0
    assert legs[0][0] < -0.25 and side * legs[0][1] > 0.25     # first round the back corner on its side
    assert legs[-1][1] == pytest.approx(0.0) and legs[-1][0] > 0.25   # then the front
    a = ctrl.act(None)
    assert int(a[0, 0]) == SUBTASKS.index("walk")
    # arrived walking across the front (toward +Y from the right side)
    env.batch.set_state(0, standing_qpos(legs[-1][0], legs[-1][1], -side * np.pi / 2), np.zeros(27))
    ctrl.rules[0].legs = [legs[-1]]
    a = ctrl.act(None)
    assert SUBTASKS[int(a[0, 0])] == "right-turn"          # a quarter turn right faces +X, the seat's forward
    left = ScriptedMeta(env, turns=("left-turn",))            # one turn only: the side it suits
    left.start(np.array([0]))
    assert left.rules[0].legs[-2][1] > 0.25
    env.close()


def test_evaluate_reports_the_protocol(tmp_path) -> None:
    r = evaluate("hard", "scripted-nostop", trials=3, seed=9)
    assert r.trials == 3 and r.seed == 9 and 0.0 <= r.success_rate <= 1.0
    assert set(r.zones) <= {2, 3} and sum(z["trials"] for z in r.zones.values()) == 3
    assert np.asarray(r.transitions).sum(axis=1)[0] == 3        # every trial starts once
    assert r.min_dist_mean > 0.0 and np.isfinite(r.min_dist_std)
    assert r.bumped in (0.0, 1 / 3, 2 / 3, 1.0)                 # a share of the 3 trials
    # by chair style: trial i of a wave meets chair i of the seed's 12, whose styles cycle through TRAIN_STYLES
    from scenesit.control.worlds import TRAIN_STYLES
    assert list(r.styles) == sorted(TRAIN_STYLES[:3]) and all(s["trials"] == 1 for s in r.styles.values())
    assert sum(s["success_rate"] for s in r.styles.values()) == pytest.approx(3 * r.success_rate)
    json.dumps(r.to_json())
    again = evaluate("hard", "scripted-nostop", trials=3, seed=9)
    assert again.min_dist_mean == r.min_dist_mean              # seeded: the same trials
    plot_transitions(r, str(tmp_path / "t.png"))
    assert (tmp_path / "t.png").stat().st_size > 2000


def test_evaluate_runs_given_subtask_policies() -> None:
    """``policies`` replaces a shipped subtask policy (how a sit checkpoint is scored on the chain): an
    untrained walk net (near-zero residuals, the clip played open loop) falls where the shipped walk
    does not."""
    shipped = evaluate("easy", "scripted-nostop", trials=4, seed=3)
    untrained = evaluate("easy", "scripted-nostop", trials=4, seed=3,
                         policies={"walk": ActorCritic(52, 21, (8,))})
    assert untrained.falls == 4 and untrained.min_dist_mean > 1.5 > shipped.min_dist_mean + 0.5
    assert untrained.transitions[0] == shipped.transitions[0]    # the same spawns: every trial walks first


def test_evaluate_runs_a_named_meta_policy_in_worker_processes() -> None:
    """Two waves (65 trials) on two worker processes: they finish (forked workers hung in their first torch
    call) and give exactly the trials of one process (torch on one thread in both)."""
    pooled = evaluate("easy", "meta", trials=65, seed=5, workers=2, net="meta-clone")
    alone = evaluate("easy", "meta", trials=65, seed=5, workers=1, net="meta-clone")
    assert pooled.trials == 65 and np.asarray(pooled.transitions).sum(axis=1)[0] == 65
    assert (pooled.success_rate, pooled.min_dist_mean, pooled.transitions) == (
        alone.success_rate, alone.min_dist_mean, alone.transitions)


def test_a_named_meta_policy_drives_with_given_subtask_policies() -> None:
    """How a subtask checkpoint is scored under a named meta policy: the name still picks the meta (the
    shipped sit given by hand gives the trials of the name alone, not those of the default ``meta``)."""
    from scenesit.control.policy import load_policy
    named = evaluate("easy", "meta", trials=2, seed=5, net="meta-clone")
    given = evaluate("easy", "meta", trials=2, seed=5, net="meta-clone", policies={"sit": load_policy("sit").net})
    default = evaluate("easy", "meta", trials=2, seed=5, policies={"sit": load_policy("sit").net})
    assert given.min_dist_mean == named.min_dist_mean and given.transitions == named.transitions
    assert (default.min_dist_mean, default.transitions) != (named.min_dist_mean, named.transitions)


def test_kinematic_baseline_passes_the_seat_without_touching_it() -> None:
    """The holistic clip played from Zone-1 spawns: the path passes near the seat (the walk heads for
    it, 2.6 m, then sits 0.2 m further on) but success is never claimed without physics."""
    r = evaluate("easy", "kinematic", trials=20, seed=4)
    assert r.success_rate == 0.0 and r.falls == 0 and r.zones[1]["trials"] == 20
    assert sum(s["trials"] for s in r.styles.values()) == 20 and len(r.styles) > 1
    assert 0.3 < r.min_dist_mean < 1.0        # the standing pelvis passes ~0.47 m above the seat centre


def test_holistic_baseline_runs_its_imitation_policy() -> None:
    """``holistic`` runs one imitation policy from Zone-1 spawns: untrained (the clip played open loop),
    it falls on the way, seated nowhere, with no subtasks chosen."""
    r = evaluate("easy", "holistic", trials=3, seed=4, policies={"holistic": ActorCritic(57, 21, (8,))})
    assert r.trials == 3 and r.success_rate == 0.0 and r.falls == 3 and r.bumped is None
    assert 1.0 < r.min_dist_mean < 2.3 and np.asarray(r.transitions)[0, -1] == 3   # start -> end, no subtask


def test_evaluate_refuses_bad_options() -> None:
    for kwargs in ({"setting": "medium"}, {"controller": "magic"}, {"trials": 0}, {"chairs": "other"},
                   {"setting": "hard", "controller": "kinematic"}, {"controller": "meta", "net": "sit"},
                   {"controller": "meta", "net": "no-such-meta"}):
        with pytest.raises(InputError):
            evaluate(**kwargs)


def test_cli_evaluate_mistakes_are_one_line() -> None:
    import subprocess
    import sys
    for args in (["--trials", "0"], ["--setting", "medium"], ["--controller", "meta", "--meta-policy", "walk"]):
        out = subprocess.run([sys.executable, "-m", "scenesit.cli", "evaluate", *args], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, out.stderr
