"""Start-state banks: the scripted chain's sit hand-overs recorded, and sit starts placed from them."""
from __future__ import annotations

import math

import numpy as np

from scenesit.control.banks import collect_handover_bank, save_bank, seat_relative
from scenesit.control.reference import yaw_pitch_roll
from scenesit.control.tasks import Sit
from scenesit.control.tasks.sit import HANDOVER_JITTER, start_distance
from scenesit.control.vec_env import VecEnv
from scenesit.sim.humanoid import standing_qpos


def test_seat_relative_by_hand() -> None:
    """A humanoid at (1, 2) facing +y; a 0.5 m deep seat 0.6 m behind it, 0.1 m to its left, facing -x."""
    qpos = standing_qpos(1.0, 2.0, math.pi / 2)
    rel = seat_relative(qpos, np.array([0.9, 1.4, 0.45]), math.pi, 0.5)
    np.testing.assert_allclose(rel, [0.6 - start_distance(0.5), 0.1, math.pi / 2], atol=1e-9)


def test_handover_bank_records_the_chain_at_its_sit_decision() -> None:
    qpos, qvel, seat = collect_handover_bank(3, n_envs=6, zones=(1,), seed=3)
    assert qpos.shape == (3, 28) and qvel.shape == (3, 27) and seat.shape == (3, 3)
    np.testing.assert_allclose(qpos[:, :2], 0.0, atol=1e-9)            # normalised: at the origin ...
    np.testing.assert_allclose(yaw_pitch_roll(qpos[:, 3:7])[:, 0], 0.0, atol=1e-9)   # ... heading 0
    assert np.all(qpos[:, 2] > 0.8)                                     # standing, not fallen
    # the rules sit once the back is toward the seat: it lies behind, within the chain's reach
    assert np.all(np.abs(seat[:, 2]) < math.radians(90)) and np.all(np.abs(seat[:, :2]) < 1.5)


def test_handover_bank_records_a_meta_policy_at_its_sit_decision() -> None:
    """A shipped meta policy's hand-overs (how a sit is fine-tuned for the learned meta): standing states
    and seat poses, wherever the policy chose to sit."""
    qpos, qvel, seat = collect_handover_bank(2, controller="meta-clone", n_envs=4, zones=(1,), seed=3)
    assert qpos.shape == (2, 28) and qvel.shape == (2, 27) and seat.shape == (2, 3)
    np.testing.assert_allclose(qpos[:, :2], 0.0, atol=1e-9)
    assert np.all(qpos[:, 2] > 0.8) and np.all(np.isfinite(seat))


def test_sit_places_the_seat_where_the_handover_bank_says(tmp_path) -> None:
    row = np.array([0.3, -0.2, 0.4])
    bank = tmp_path / "bank.npz"
    save_bank(bank, standing_qpos(0.0, 0.0, 0.0)[None], np.zeros((1, 27)), row[None])
    config = Sit.with_overrides(start_bank=str(bank), bank_prob=1.0, rsi=0.0, extra={"chairs": 2, "chair_seed": 0})
    env = VecEnv(Sit, 4, config=config, seed=1)
    env.reset()
    for i in range(4):
        world = env.batch.world(i)
        yaw = math.atan2(world.seat_forward[1], world.seat_forward[0])
        got = seat_relative(env.batch.sim.qpos[i], world.seat_center, yaw, world.seat_size[1])
        # the bank's row, jittered, and the task's +-5 cm on the seat target (either axis)
        assert np.all(np.abs(got - row) <= HANDOVER_JITTER + [0.071, 0.071, 1e-6]), (got, row)
    env.close()
