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
