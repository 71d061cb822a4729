"""Behaviour cloning of the rule-timed chain: real MetaEnv decisions, a real fit."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.control.clone import collect_decisions, fit
from scenesit.control.meta import SUBTASKS
from scenesit.control.policy import HybridActorCritic


def test_rules_label_decisions_and_a_fit_copies_them() -> None:
    obs, act = collect_decisions(96, n_envs=8, zones=(1,), seed=4)
    assert obs.shape == (96, 57) and act.shape == (96, 3)
    assert set(np.unique(act[:, 0])) <= set(range(len(SUBTASKS)))
    walk = act[:, 0] == 0
    assert walk[:8].all()  # every spawn starts by walking
    np.testing.assert_allclose(np.linalg.norm(act[walk, 1:], axis=1), 2.0, atol=1e-6)  # ``approach.steer``: 2 m out
    net = HybridActorCritic(57, len(SUBTASKS), (32, 32), action_std=0.3)
    losses = fit(net, obs, act, epochs=100, batch=32, lr=3e-3)
    assert losses[-1] < 0.5 * losses[0]
    majority = np.max(np.bincount(act[:, 0].astype(int))) / len(act)
    assert np.mean(net.act(obs)[:, 0] == act[:, 0]) > max(0.9, majority + 0.05)


def test_learner_mixing_needs_a_network() -> None:
    with pytest.raises(ValueError):
        collect_decisions(8, n_envs=8, beta=0.5)
