"""Loading a subtask policy from a weights file to run in place of the shipped one: sizes checked, bad files
refused with a clear error."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.control.policy import POLICIES_DIR, load_policy, load_policy_file
from scenesit.errors import InputError


def test_a_weights_file_loads_as_its_subtask():
    policy = load_policy_file("sit", POLICIES_DIR / "sit-stage1.pt")
    shipped = load_policy("sit").net
    assert policy.name == "sit" and policy.metadata["subtask"] == "sit"
    assert (policy.net.obs_size, policy.net.act_size) == (shipped.obs_size, shipped.act_size) == (57, 21)
    assert policy.metadata["file"].endswith("sit-stage1.pt")


def test_a_network_on_the_tasks_grown_state_loads_and_other_sizes_do_not(tmp_path):
    """A turn net on the paper's 50 numbers or the task's 54 (``tasks.turn``) is a turn policy; 52 is not."""
    from scenesit.control.policy import ActorCritic, save_net
    for size, ok in ((50, True), (54, True), (52, False)):
        save_net(ActorCritic(size, 21, (8,)), tmp_path / f"turn{size}.pt", name="left-turn")
        if ok:
            assert load_policy_file("left-turn", tmp_path / f"turn{size}.pt").net.obs_size == size
        else:
            with pytest.raises(InputError, match="reads 52 numbers and gives 21, a left-turn policy 50 or 54"):
                load_policy_file("left-turn", tmp_path / f"turn{size}.pt")


def test_another_subtasks_network_is_refused():
    with pytest.raises(InputError, match=r"walk\.pt is not a sit policy: it reads 52 numbers and gives 21, "
                                         r"a sit policy 57 and 21"):
        load_policy_file("sit", POLICIES_DIR / "walk.pt")
    with pytest.raises(InputError, match="is not a walk policy"):
        load_policy_file("walk", POLICIES_DIR / "meta.pt")  # the meta controller's hybrid network


def test_bad_subtasks_and_files_are_clear_errors(tmp_path):
    with pytest.raises(InputError, match=r"unknown subtask 'dance': expected one of walk, left-turn"):
        load_policy_file("dance", POLICIES_DIR / "walk.pt")
    with pytest.raises(InputError, match="policy file not found"):
        load_policy_file("walk", tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_text("not a network\n")
    with pytest.raises(InputError, match="is not a scenesit policy"):
        load_policy_file("walk", junk)


def test_a_net_from_before_an_appended_feature_loads_unchanged_and_reads_wider_observations():
    import torch

    from scenesit.control.policy import ActorCritic
    torch.manual_seed(0)
    old, new = ActorCritic(50, 21, (16, 16)), ActorCritic(54, 21, (16, 16))
    old.norm.update(np.random.default_rng(0).normal(2.0, 3.0, size=(64, 50)))
    new.load_fewer_inputs(old)
    obs = np.random.default_rng(1).normal(size=(8, 54))
    np.testing.assert_allclose(new.act(obs), old.act(obs[:, :50]), atol=1e-6)
    np.testing.assert_allclose(old.act(obs), old.act(obs[:, :50]))   # a 50-input net reads the first 50
    with torch.no_grad():
        torch.testing.assert_close(new.value(torch.as_tensor(obs, dtype=torch.float32)),
                                   old.value(torch.as_tensor(obs[:, :50], dtype=torch.float32)))
    assert float(new.actor[0].weight[:, 50:].detach().abs().max()) == 0.0
    obs[:, 50:] += 5.0                                                # the new inputs do not move it yet
    np.testing.assert_allclose(new.act(obs), old.act(obs[:, :50]), atol=1e-6)
    with pytest.raises(ValueError):
        old.load_fewer_inputs(new)


def test_a_mirrored_network_acts_as_the_original_on_the_mirrored_observation():
    import torch

    from scenesit.control.features import mirror_map
    from scenesit.control.policy import ActorCritic
    torch.manual_seed(1)
    net = ActorCritic(54, 21, (16, 16))
    net.norm.update(np.random.default_rng(2).normal(1.0, 2.0, size=(64, 54)))
    with torch.no_grad():
        net.actor[-1].weight.normal_()   # not the near-zero start: every output moves
    (po, so), (pa, sa) = mirror_map(54), mirror_map(21)
    obs = np.random.default_rng(3).normal(size=(6, 54))
    flipped = np.empty_like(obs)
    flipped[:, po] = so * obs
    want = np.empty((6, 21))
    want[:, pa] = sa * net.act(flipped)
    mirrored = net.mirrored((po, so), (pa, sa))
    np.testing.assert_allclose(mirrored.act(obs), want, atol=1e-5)
    with torch.no_grad():
        torch.testing.assert_close(mirrored.value(torch.as_tensor(obs, dtype=torch.float32)),
                                   net.value(torch.as_tensor(flipped, dtype=torch.float32)))
    np.testing.assert_allclose(mirrored.mirrored((po, so), (pa, sa)).act(obs), net.act(obs), atol=1e-5)


def test_a_symmetric_walk_runs_its_mirror_toward_targets_on_its_right(tmp_path) -> None:
    """``SymmetricWalk``: the network itself toward targets ahead and on the left, its mirror
    (``ActorCritic.mirrored``) toward targets more than the switch to the right; ``load_policy`` makes one from a
    shipped walk whose metadata has ``mirror_switch_deg``."""
    import json
    import math

    import torch

    from scenesit.control.features import mirror_map
    from scenesit.control.policy import ActorCritic, SymmetricWalk, load_policy, save_net
    torch.manual_seed(4)
    net = ActorCritic(52, 21, (16, 16))
    with torch.no_grad():
        net.actor[-1].weight.normal_()
    obs = np.random.default_rng(5).normal(size=(6, 52))
    psi = np.radians([0.0, 80.0, 170.0, -30.0, -60.0, -150.0])   # target azimuths, + left
    obs[:, 50], obs[:, 51] = np.sin(psi), np.cos(psi)
    walk = SymmetricWalk(net, math.radians(45.0))
    mirrored = net.mirrored(mirror_map(52), mirror_map(21))
    out = walk.act(obs)
    np.testing.assert_allclose(out[:4], net.act(obs[:4]), atol=1e-6)        # ahead, left, behind left, 30 right
    np.testing.assert_allclose(out[4:], mirrored.act(obs[4:]), atol=1e-6)   # 60 and 150 degrees right
    assert np.abs(out[4:] - net.act(obs[4:])).max() > 1e-3                  # the mirror is another network
    save_net(net, tmp_path / "w.pt", name="walk")
    (tmp_path / "w.json").write_text(json.dumps({"subtask": "walk", "mirror_switch_deg": 45.0}))
    (tmp_path / "plain.json").write_text(json.dumps({"subtask": "walk"}))
    save_net(net, tmp_path / "plain.pt", name="walk")
    loaded = load_policy("w", tmp_path).net
    assert isinstance(loaded, SymmetricWalk)
    np.testing.assert_allclose(loaded.act(obs), out, atol=1e-6)
    assert isinstance(load_policy("plain", tmp_path).net, ActorCritic)
