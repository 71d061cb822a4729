"""The curriculum's stages: each grows from an earlier one, ships under its own name, and together they
ship every policy the hierarchy runs."""
from __future__ import annotations

from scenesit.control.curriculum import META_STAGES, STAGES
from scenesit.control.evaluate import CONTROLLERS
from scenesit.control.meta import SUBTASKS
from scenesit.control.sequencing import policy_name
from scenesit.populate.controller import meta_policy_names


def test_stages_grow_from_earlier_ones_and_ship_distinct_names() -> None:
    seen: set[str] = set()
    for stage in STAGES + META_STAGES:
        for parent in (stage.init_from, stage.mirror_of, *stage.bank_from):
            assert parent is None or parent in seen, (stage.run, parent)
        # rule-timed chains, or shipped meta policies
        assert set(stage.handover_from) <= {c for c in CONTROLLERS if c.startswith("scripted")} | set(meta_policy_names())
        seen.add(stage.run)
    names = [s.policy for s in STAGES + META_STAGES]
    assert len(names) == len(set(names))


def test_every_policy_the_hierarchy_runs_is_a_stage() -> None:
    shipped = {s.policy for s in STAGES}
    for subtask in SUBTASKS:
        for previous in (None, *SUBTASKS):
            assert policy_name(subtask, previous) in shipped, (subtask, previous)


def test_stand_in_policies_are_shipped_and_replace_policies_the_chain_runs() -> None:
    """``with_policies``: each pair names a policy the hierarchy runs and a shipped stage's policy of the same
    subtask, loaded as its network for the hand-over and selection trials (a meta stage: also for training)."""
    from scenesit.control.curriculum import _stand_ins
    runs = {policy_name(s, p) for s in SUBTASKS for p in (None, *SUBTASKS)}
    by_policy = {s.policy: s for s in STAGES}
    staged = [s for s in STAGES + META_STAGES if s.with_policies]
    assert staged and any(s.task == "meta" for s in staged)
    for stage in staged:
        nets = _stand_ins(stage)
        for name, shipped in stage.with_policies:
            assert name in runs and by_policy[shipped].task == by_policy[name].task, (name, shipped)
            assert nets[name].act_size == 21


def test_a_mirror_switch_stage_ships_its_source_unreflected_as_a_symmetric_walk(tmp_path) -> None:
    """``mirror_switch_deg``: the stage ships its source's weights as they are, with the switch in its metadata,
    so ``load_policy`` runs them as a ``SymmetricWalk``; a plain mirror stage ships them reflected."""
    import numpy as np
    import torch

    from scenesit.control.curriculum import Stage, _mirror, ship
    from scenesit.control.policy import ActorCritic, SymmetricWalk, load_policy, save_net
    torch.manual_seed(6)
    source = ActorCritic(52, 21, (8, 8))
    with torch.no_grad():
        source.actor[-1].weight.normal_()
    (tmp_path / "src").mkdir()
    save_net(source, tmp_path / "src" / "policy.pt", name="walk", extra={"samples": 1000, "wall_s": 2.0})
    (tmp_path / "src" / "log.csv").write_text("iteration,samples\n1,1000\n")
    src = Stage("src", "walk", 1000, "src")
    stages = (src, Stage("sym", "walk", 0, "sym", mirror_of="src", mirror_switch_deg=45.0),
              Stage("flip", "walk", 0, "flip", mirror_of="src"))
    for stage in stages[1:]:
        _mirror(tmp_path, stage)
        ship(tmp_path, stage, tmp_path / "policies", stages)
    obs = np.random.default_rng(7).normal(size=(4, 52))
    obs[:, 50], obs[:, 51] = 0.5, 0.8   # targets ahead, on the left
    sym, flip = load_policy("sym", tmp_path / "policies"), load_policy("flip", tmp_path / "policies")
    assert isinstance(sym.net, SymmetricWalk) and sym.metadata["mirror_switch_deg"] == 45.0
    np.testing.assert_allclose(sym.net.act(obs), source.act(obs), atol=1e-6)
    assert isinstance(flip.net, ActorCritic) and np.abs(flip.net.act(obs) - source.act(obs)).max() > 1e-3
    assert sym.metadata["samples"] == 1000


def test_a_bank_from_a_mirror_switch_stage_runs_it_as_it_ships() -> None:
    """``bank_from`` a ``mirror_switch_deg`` stage collects the end states of the walk as it ships (a
    ``SymmetricWalk``), not of its unreflected weights alone."""
    from pathlib import Path

    from scenesit.control.curriculum import _bank_net
    from scenesit.control.policy import ActorCritic, SymmetricWalk
    root = Path(__file__).resolve().parents[2] / "training"
    assert isinstance(_bank_net(root, "walk-sym"), SymmetricWalk)
    assert isinstance(_bank_net(root, "walk-stage2"), ActorCritic)
