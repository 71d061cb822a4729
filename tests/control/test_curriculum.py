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
