"""The scripted approach rules: the front point matches the sit start, pursuit, and the rule sequence."""
from __future__ import annotations

import math

import numpy as np
import pytest

from scenesit.control import approach
from scenesit.control.tasks.sit import start_distance


def test_front_point_clears_the_seat_edge_within_the_sit_starts_reach() -> None:
    for depth in (0.3, 0.4, 0.5, 0.9):
        p = approach.front_point(np.array([1.0, 2.0, 0.45]), np.array([0.0, 1.0, 0.0]), depth)
        assert p[0] == 1.0 and abs(p[1] - 2.0 - depth / 2 - approach.LEG_CLEARANCE) < 1e-12
        assert 0.05 <= p[1] - 2.0 - start_distance(depth) <= 0.35      # beyond the clip's start, not far


def _crosses_footprint(start, legs, half_width, back, front_edge) -> bool:
    pts = [start, *legs]
    for a, b in zip(pts[:-1], pts[1:]):
        p = a + np.linspace(0, 1, 200)[:, None] * (b - a)
        if np.any((p[:, 0] > back) & (p[:, 0] < front_edge) & (np.abs(p[:, 1]) < half_width)):
            return True
    return False


def test_legs_round_go_behind_only_from_behind_and_never_through_the_object() -> None:
    center, fwd = np.zeros(2), np.array([1.0, 0.0])
    behind = approach.legs_round(np.array([-2.0, 0.1]), center, fwd, 0.5, (0.3, 0.3), -0.3, 1.0)
    front = approach.legs_round(np.array([2.0, 0.5]), center, fwd, 0.5, (0.3, 0.3), -0.3, 1.0)
    beside = approach.legs_round(np.array([0.0, 1.5]), center, fwd, 0.5, (0.3, 0.3), -0.3, 1.0)   # level with the seat
    assert len(behind) == 3 and behind[0][0] < -0.3 and behind[0][1] > 0.3
    assert len(front) == 2 and front[0][1] > 0.3 and abs(front[1][1]) < 1e-9
    assert len(beside) == 2                                        # straight out to the corner, not round the back
    rng = np.random.default_rng(0)
    for _ in range(50):
        r, a = rng.uniform(1.75, 2.25), rng.uniform(-np.pi, np.pi)
        start = r * np.array([np.cos(a), np.sin(a)])
        for side in (1.0, -1.0):
            legs = approach.legs_round(start, center, fwd, 0.5, (0.3, 0.3), -0.3, side)
            assert np.sign(legs[-2][1]) == side and abs(legs[-1][1]) < 1e-9
            assert not _crosses_footprint(start, legs, 0.3 + approach.CLEAR - 0.01, -0.3 - approach.CLEAR + 0.01, 0.25)
    assert approach.turn_for_side(1.0) == "left-turn" and approach.turn_for_side(-1.0) == "right-turn"


def test_legs_round_an_end_place_keep_its_open_side_short() -> None:
    """A bench's end place (the bench 1.5 m to its left, 0.3 m to its right): from its right the last leg
    starts ``CORNER`` beyond its own short side, not as far out as the bench's far end, and from either side
    the legs keep out of the bench."""
    center, fwd, sides = np.zeros(2), np.array([1.0, 0.0]), (0.3, 1.5)
    right = approach.legs_round(np.array([0.5, -2.0]), center, fwd, 0.5, sides, -0.3, -1.0)
    left = approach.legs_round(np.array([0.5, -2.0]), center, fwd, 0.5, sides, -0.3, 1.0)
    assert right[-2][1] == pytest.approx(-(0.3 + approach.CORNER))
    assert left[-2][1] == pytest.approx(1.5 + approach.CORNER)
    start, yaw = np.array([0.5, -2.0]), math.pi / 2
    assert approach.path_cost(start, yaw, right) == pytest.approx(2.0)                  # straight along its front
    assert approach.path_cost(start, yaw, left) > 4.0                                    # round the far end
    for legs in (right, left):
        pts = [np.array([0.5, -2.0]), *legs]
        for a, b in zip(pts[:-1], pts[1:]):
            p = a + np.linspace(0, 1, 200)[:, None] * (b - a)
            assert not np.any((p[:, 0] > -0.3) & (p[:, 0] < 0.25) & (p[:, 1] > -0.3) & (p[:, 1] < 1.5))


def test_path_cost_is_length_plus_right_turns() -> None:
    legs = [np.array([1.0, 0.0]), np.array([1.0, -1.0]), np.array([2.0, -1.0])]   # right, then left
    assert approach.path_cost(np.zeros(2), 0.0, legs) == pytest.approx(3.0 + approach.RIGHT_TURN_COST * np.pi / 2)
    assert approach.path_cost(np.zeros(2), 0.0, [np.array([1.0, 0.0]), np.array([1.0, 1.0])]) == pytest.approx(2.0)
    # no heading given: the first leg costs no turn; a start facing away costs its right turn
    assert approach.path_cost(np.zeros(2), None, legs[:1]) == pytest.approx(1.0)
    assert approach.path_cost(np.zeros(2), np.pi / 2, legs[:1]) == pytest.approx(1.0 + approach.RIGHT_TURN_COST * np.pi / 2)


def test_rules_walk_turn_and_sit_in_order() -> None:
    front = np.array([0.3, 0.0])
    rules = approach.ScriptedRules([np.array([0.3, 1.0]), front], seat_yaw=0.0)
    name, target = rules.decide(np.array([2.0, 2.0]), math.pi, "", 0, 0)
    assert name == "walk" and target is not None
    assert rules.decide(np.array([0.3, 0.85]), -math.pi / 2, "walk", 70, 109)[0] == "walk"  # past the corner
    assert len(rules.legs) == 1
    name, _ = rules.decide(np.array([0.3, 0.2]), -math.pi / 2, "walk", 100, 109)     # at the front, facing -Y
    assert name == "left-turn"
    assert rules.decide(np.array([0.3, 0.1]), -1.0, "left-turn", 60, 193)[0] == "left-turn"   # the clip goes on
    assert rules.decide(np.array([0.3, 0.1]), 0.1, "left-turn", 192, 193)[0] == "sit"          # done and facing
    assert rules.decide(np.array([0.3, 0.1]), 2.0, "sit", 5, 235)[0] == "sit"                  # sit is final


def test_rules_do_not_repeat_the_turn_just_done() -> None:
    rules = approach.ScriptedRules([np.zeros(2)], seat_yaw=0.0, phase="turn")
    assert rules.decide(np.zeros(2), -1.2, "left-turn", 192, 193)[0] == "sit"     # left again would not restart
    rules = approach.ScriptedRules([np.zeros(2)], seat_yaw=0.0, phase="turn")
    assert rules.decide(np.zeros(2), 1.2, "left-turn", 192, 193)[0] == "right-turn"


def test_rules_step_back_once_when_the_seat_is_too_far_behind() -> None:
    """Given the seat centre, a finished turn that leaves the seat more than ``BACK_TRIGGER`` beyond the sit
    clip's start leads to one step back, then sit; a seat in reach leads straight to sit."""
    seat, sit_at = np.zeros(2), start_distance(0.4)

    def after_turn(x: float) -> approach.ScriptedRules:
        rules = approach.ScriptedRules([np.array([x, 0.0])], seat_yaw=0.0, seat_center=seat, sit_distance=sit_at)
        rules.phase = "turn"
        return rules

    far = after_turn(sit_at + approach.BACK_TRIGGER + 0.1)
    pos = np.array([sit_at + approach.BACK_TRIGGER + 0.1, 0.0])
    assert far.decide(pos, 0.0, "left-turn", 192, 193)[0] == "step-back"
    assert far.decide(pos - [0.1, 0.0], 0.0, "step-back", 60, 193)[0] == "step-back"   # the clip goes on
    assert far.decide(pos - [0.3, 0.0], 0.0, "step-back", 192, 193)[0] == "sit"        # once, then sit
    near = after_turn(sit_at + approach.BACK_TRIGGER - 0.1)
    assert near.decide(np.array([sit_at + approach.BACK_TRIGGER - 0.1, 0.0]), 0.0, "left-turn", 192, 193)[0] == "sit"
    assert far.decide(pos, 0.0, "left-turn", 192, 193)[0] == "sit"  # already stepped back: never twice
    blind = approach.ScriptedRules([pos], seat_yaw=0.0)  # no seat centre: the paper's rules, no step back
    blind.phase = "turn"
    assert blind.decide(pos, 0.0, "left-turn", 192, 193)[0] == "sit"
