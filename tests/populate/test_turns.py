"""Turn taking: neighbouring seats form one group (chained), whoever walks past the others' fronts goes
first, and the next sets off only once everyone before is seated, fallen or out of time."""
from __future__ import annotations

import numpy as np

from scenesit.populate.turns import TurnParams, Turns, groups, order

# three places of a sofa 0.6 m apart along x, a chair far away
FRONTS = np.array([[0.0, 0.0], [0.6, 0.0], [1.2, 0.0], [5.0, 5.0]])


def test_front_points_chain_into_groups():
    assert groups(FRONTS).tolist() == [0, 0, 0, 1]
    # 0.6 m apart chains with a radius of 0.7, but not with 0.5
    assert groups(FRONTS, radius=0.7).tolist() == [0, 0, 0, 1]
    assert groups(FRONTS, radius=0.5).tolist() == [0, 1, 2, 3]
    assert groups(np.zeros((0, 2))).tolist() == []


def test_who_walks_past_the_others_fronts_goes_first():
    # person 0's last leg comes from beyond the right end (x = 2.2) across places 2 and 1 to place 0;
    # person 2 comes from the right too but passes nobody; person 1 from the left, past place 0
    ways = [np.array([[3.0, 1.0], [2.2, 0.0], [0.0, 0.0]]), np.array([[-1.0, 0.0], [0.6, 0.0]]),
            np.array([[2.2, 0.0], [1.2, 0.0]]), np.array([[5.0, 4.0], [5.0, 5.0]])]
    lengths = [3.0, 2.0, 1.0, 1.0]
    assert order(FRONTS, ways, lengths) == [[0, 1, 2], [3]]
    # nobody passes anyone: the shorter path first
    short = [np.array([[0.0, -1.0], [0.0, 0.0]]), np.array([[0.6, -1.0], [0.6, 0.0]]),
             np.array([[1.2, -1.0], [1.2, 0.0]]), ways[3]]
    assert order(FRONTS, short, [3.0, 1.0, 2.0, 1.0]) == [[1, 2, 0], [3]]


def test_the_next_sets_off_once_the_one_before_is_over():
    ways = [np.array([[f[0], -1.0], [f[0], f[1]]]) for f in FRONTS]
    turns = Turns(FRONTS, ways, [1.0, 2.0, 3.0, 1.0], budget_s=20.0)
    no = [False] * 4
    assert turns.set_off(0.0, no, no) == [0, 3]       # one per group at once
    assert turns.set_off(5.0, no, no) == []           # 0 still on its way
    assert turns.set_off(6.0, [True, False, False, False], no) == [1]   # 0 sat
    assert turns.set_off(7.0, [True, False, False, False], [False, True, False, False]) == [2]   # 1 fell
    assert not turns.all_over(8.0, [True, False, False, True], [False, True, False, False])
    assert turns.over(2, 27.0, False, False)         # out of time 20 s after setting off at 7 s
    assert turns.all_over(27.0, [True, False, False, True], [False, True, False, False])
    assert turns.departed_at == [0.0, 6.0, 7.0, 0.0]


def test_without_groups_everybody_sets_off_at_once():
    ways = [np.array([[f[0], -1.0], [f[0], f[1]]]) for f in FRONTS]
    turns = Turns(FRONTS, ways, [1.0] * 4, budget_s=20.0, params=TurnParams(group_radius=0.0))
    assert turns.set_off(0.0, [False] * 4, [False] * 4) == [0, 1, 2, 3]

