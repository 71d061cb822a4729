"""Behaviour cloning of the rule-timed chain: labelled decisions, a fit that learns them, and a stage that
ships a meta network reading the planned state."""
from __future__ import annotations

import json

import numpy as np
import torch

from scenesit.control.clone import collect_decisions, fit
from scenesit.control.meta import PAPER_SIZE, PLAN_SIZE, SUBTASKS
from scenesit.control.policy import HybridActorCritic, load_net


def test_rules_label_planned_states_and_a_fit_learns_their_choices() -> None:
    obs, act = collect_decisions(96, zones=(1,), n_envs=4, seed=3)
    assert obs.shape == (96, PAPER_SIZE + PLAN_SIZE) and act.shape == (96, 3)
    assert np.all(act[:4, 0] == SUBTASKS.index("walk"))            # every trial starts walking
    assert np.all(obs[:4, PAPER_SIZE + 5:PAPER_SIZE + 11] == 0)     # nothing runs before the first decision
    torch.manual_seed(0)  # the fit reaches 0.91-0.93 from most initialisations: the test's own, not the run's order
    net = HybridActorCritic(obs.shape[1], len(SUBTASKS), (32, 32))
    before = float(np.mean(net.act(obs)[:, 0] == act[:, 0]))
    losses = fit(net, obs, act, epochs=60, batch=32)
    assert losses[-1] < losses[0] - 1.0
    after = float(np.mean(net.act(obs)[:, 0] == act[:, 0]))
    assert after >= 0.9 and after > before


def test_a_clone_stage_ships_a_planned_state_meta_network(tmp_path) -> None:
    from scenesit.control.curriculum import Stage, run_curriculum
    stage = Stage("c", "meta", 3 * 16, "c", clone_of="scripted-nostop", args={"hidden": (16, 16), "epochs": 2})
    run_curriculum(tmp_path / "runs", stages=(stage,), n_envs=4, progress=False, policies_dir=tmp_path)
    net = load_net(tmp_path / "c.pt")
    assert net.obs_size == PAPER_SIZE + PLAN_SIZE and net.n_choices == len(SUBTASKS)
    meta = json.loads((tmp_path / "c.json").read_text())
    assert meta["samples"] == 48 and meta["stages"] == ["c"]
    log = (tmp_path / "runs" / "c" / "log.csv").read_text().splitlines()
    assert len(log) == 4 and log[0].startswith("round,samples")
