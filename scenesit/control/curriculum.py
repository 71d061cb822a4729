"""The paper's training stages for the four subtasks, in order, resumable at any point.

1. sit, walk stage 1 (velocity imitation), left turn and right turn from the clip's first frame
   (with reference-state starts);
2. walk stage 2 (toward targets), fine-tuned from walk stage 1; stop (a recovery subtask beyond the
   paper) from its clip, then fine-tuned from end states of the stage-2 walk;
3. left and right turn after walk (start states: end states of the stage-2 walk), fine-tuned;
4. sit after a turn (start states: end states of both fine-tuned turns), fine-tuned;
5. the left turn, then sit, where the whole rule-timed chain hands over to them (start states and seat
   poses: ``banks.collect_handover_bank`` over the policies shipped by then), fine-tuned again and
   selected on the chain's own Easy and Hard success (``evaluate``) rather than on a subtask trial;
   sit once more (stage 4) with a reward for being on the seat (``tasks.sit``) and a learned spread,
   and (stage 5) again where the chain hands over after its paths changed.

Each stage is a run folder ``training/<stage>/`` (``ppo`` writes checkpoint, log and curve there);
a stage whose checkpoint already holds its samples is skipped, an unfinished one resumes. When a
stage finishes, its policy is shipped to ``scenesit/policies/<policy>.pt`` with metadata JSON.
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from scenesit.control.meta import BUMP_PENALTY
from scenesit.control.policy import POLICIES_DIR, as_shipped, load_net, save_net
from scenesit.control.ppo import Args, train


@dataclass(frozen=True)
class Stage:
    """One training run of the curriculum."""

    run: str
    """Run folder name under the training root."""
    task: str
    samples: int
    """This stage's own samples."""
    policy: str
    """Name it ships as (``scenesit/policies/<policy>.pt``)."""
    init_from: str | None = None
    """Run whose policy it starts from."""
    bank_from: tuple[str, ...] = ()
    """Runs whose policies provide its start states (their subtasks' end states)."""
    handover_from: tuple[str, ...] = ()
    """``evaluate`` controllers whose hand-overs to this subtask provide its start states (and the
    seat's pose; an equal share each), over the policies shipped when the bank is made; a shipped meta policy's
    name gives that policy's hand-overs."""
    handover_zones: tuple[int, ...] = (1, 2, 3)
    """Spawn zones of the hand-over trials (``meta.ZONES``)."""
    with_policies: tuple[tuple[str, str], ...] = ()
    """(policy name, shipped policy) pairs that stand in for the chain's own in the hand-over trials and in the
    ``controller`` selection trials (``meta.MetaEnv`` policies, e.g. ``("left-turn", "left-turn-goal")``); for a
    meta stage, the subtask policies it trains and is scored over (recorded in its metadata, ``policies``)."""
    overrides: dict = field(default_factory=dict)
    """``TaskConfig`` fields to replace."""
    args: dict = field(default_factory=dict)
    """``ppo.Args`` fields to replace (e.g. a lower learning rate for fine-tuning)."""
    clone_of: str | None = None
    """A rule-timed ``evaluate`` controller whose decisions this (meta) stage learns by behaviour cloning
    (``clone.clone_rules``, three DAgger rounds of ``samples // 3`` decisions) instead of PPO."""
    mirror_of: str | None = None
    """A run whose policy, reflected left <-> right (``ActorCritic.mirrored``, ``features.mirror_map``), is this
    stage's policy, with no training of its own (the body and the turn clips are exact mirrors)."""
    mirror_switch_deg: float | None = None
    """With ``mirror_of``: the source's weights unreflected, run as a ``policy.SymmetricWalk`` (itself toward
    targets on its left, its mirror toward those more than this many degrees to its right; the metadata's
    ``mirror_switch_deg``)."""
    select: tuple[dict, ...] = ()
    """``evaluate_subtask`` settings that score each checkpoint (mean success over them, ``select_trials``
    seeded trials each); the best-scoring weights ship. Empty: the last weights ship. A setting with a
    ``controller`` is an ``evaluate`` trial instead, the candidate running the stage's subtask."""
    select_trials: int = 64
    """Seeded trials per ``select`` setting (``SELECT_SEED``)."""
    stand_in_for: str | None = None
    """A shipped meta policy that runs this stage's policy for its subtask once it ships (its metadata's
    ``policies``, ``policy.meta_stand_ins``): a subtask fine-tuned on that meta policy's own hand-overs."""


_FINE = {"lr": 1e-4}
"""Fine-tuning and continued runs: at 3e-4 a continued sit run fell from 79 % to 38 % success in 2.2M
samples (PPO steps too large for the fixed 0.05 rad standard deviation)."""
_FINER = {"lr": 3e-5, "target_kl": 0.01}
"""Fine-tuning on a new start distribution: at 1e-4 sit stage 3's updates hit the 0.02 KL limit every
iteration (22 % of ratios clipped) and its own success fell from 35 % to 15 % in 2.5M samples."""

_SEATED = {"lr": 5e-5, "target_kl": 0.01, "learn_std": True, "action_std": 0.08, "critic_warmup": 50,
           "gamma": 0.99}
"""Sit stage 4: with a fixed 0.05 rad spread sit stage 3 never found the step back that far starts
need; here the spread starts at 0.08 and is learned, and 50 iterations (200k samples) first fit the
critic to the new reward term before the policy moves. At gamma 0.97 (a 0.5 s horizon) where the feet
go in the first second is worth 0.97^110 = 3 % of landing on the seat two seconds later: 3.7M samples
of that left its training success flat (20-26 %) and its selection score at 19.5 % (from 21.9 %);
0.99 weighs it at 33 %."""

_LARGE_BATCH = {"n_envs": 256, "lr": 3e-5, "critic_warmup": 15}
"""Four times the batch (256 worlds x 64 steps), lr 3e-5, 15 critic-only updates first: the recipe of sit-meta3, the
goal turns 3-4, sit-clip2 and sit-turn2 (scored on 128 selection trials, as 64 cannot tell 78 from 73 %)."""
_GOAL_TURNS = (("left-turn", "left-turn-goal"), ("right-turn", "right-turn-goal"))
"""The full model's turns (``with_policies``)."""
_FULL_MODEL = ({"setting": "easy", "controller": "meta"}, {"setting": "hard", "controller": "meta"})
"""Selection under the full model (``meta``): its Easy and Hard success, the candidate running its subtask."""

_CHAIN = ({"setting": "easy", "controller": "scripted-nostop"}, {"setting": "hard", "controller": "scripted-nostop"})
_CHAIN_STOP = ({"setting": "easy", "controller": "scripted"}, {"setting": "hard", "controller": "scripted"})
"""Stage-3 selection: the rule-timed chains' success, the candidate running its subtask."""
_META_CHAIN = ({"setting": "easy", "controller": "meta", "net": "meta-planned"},
               {"setting": "far", "controller": "meta", "net": "meta-planned"})
"""Selection under the room's meta controller (``meta-planned``): its Easy and far success, the candidate
running its subtask."""

STAGES: tuple[Stage, ...] = (
    # 0-4M at 3e-4, 4-8M at 1e-4 on 12 chairs; then 64 chairs (a failing eval chair was unlike all 12)
    Stage("sit-stage1", "sit", 14_000_000, "sit-stage1", args=_FINE,
          overrides={"extra": {"chairs": 64, "chair_seed": 1}}, select=({},)),
    # sit stage 1 on with the large-batch recipe that lifted the turns (256 worlds x 64 steps, lr 3e-5, the critic
    # fitted first, 128 selection trials): at 64 worlds and 1e-4 its last updates clipped 20 % of the ratios.
    # Selection 75.8 -> 83.6 / 78.1 / 89.1 / 92.2 (7.8M, its pick) / 85.2 % in 8M samples (0.7 h); its pick seated
    # 99.0 % of the 200 benchmark trials (sit-stage1 92.5 %), 98.0 % on held-out styles (74.5 %) and 89.25 % of 400
    # at seed 2000 (68.0 %)
    Stage("sit-clip2", "sit", 8_000_000, "sit-clip2", init_from="sit-stage1",
          args={**_FINER, **_LARGE_BATCH},
          overrides={"extra": {"chairs": 64, "chair_seed": 1}}, select=({},), select_trials=128),
    Stage("walk-stage1", "walk", 5_000_000, "walk-stage1", overrides={"extra": {"stage": 1}}),
    Stage("left-turn-stage1", "left-turn", 3_000_000, "left-turn-stage1"),
    # 0-3M at 3e-4; it ships as right-turn-stage1a, since right-turn-stage1b (below) ships as right-turn-stage1
    Stage("right-turn-stage1", "right-turn", 5_000_000, "right-turn-stage1a", args=_FINE),
    # 0-16M samples with stand_prob 0.3 and no selection: from a standstill 40 % of walks fell
    Stage("walk-stage2", "walk", 40_000_000, "walk-stage2", init_from="walk-stage1",
          overrides={"extra": {"stage": 2}, "stand_prob": 0.5}, args=_FINE,
          select=({"mode": "target"}, {"mode": "target", "standing": True})),
    # stop (beyond the paper): from its clip, then from the walk's end states
    Stage("stop-stage1", "stop", 2_000_000, "stop-stage1", select=({},)),
    Stage("stop-stage2", "stop", 6_000_000, "stop-stage2", init_from="stop-stage1", bank_from=("walk-stage2",),
          overrides={"bank_prob": 0.8}, args=_FINE, select=({"from_subtask": "walk"},)),
    # on from there (its score was still rising, 42 -> 72 % over the last 3.6M samples): every traffic wait
    # in a room is a stop after a walk, and 10-11 of 118 people fell in one (20 generated rooms)
    Stage("stop-stage3", "stop", 8_000_000, "stop", init_from="stop-stage2", bank_from=("walk-stage2",),
          overrides={"bank_prob": 0.8}, args=_FINE, select=({"from_subtask": "walk"},)),
    # turns and sit after: 0-2M from the 16M walk's (and those turns') end states; then the banks anew
    Stage("left-turn-stage2", "left-turn", 6_000_000, "left-turn-stage2", init_from="left-turn-stage1",
          bank_from=("walk-stage2",), overrides={"bank_prob": 0.8}, args=_FINE,
          select=({"from_subtask": "walk"},)),
    Stage("right-turn-stage2", "right-turn", 6_000_000, "right-turn", init_from="right-turn-stage1",
          bank_from=("walk-stage2",), overrides={"bank_prob": 0.8}, args=_FINE,
          select=({"from_subtask": "walk"},)),
    Stage("sit-stage2", "sit", 10_000_000, "sit-stage2", init_from="sit-stage1",
          bank_from=("left-turn-stage2", "right-turn-stage2"), args=_FINE,
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 2}},
          select=({"from_subtask": "left-turn"}, {"from_subtask": "right-turn"})),
    # step back (beyond the paper): from its clip, then from the fine-tuned turns' end states
    Stage("step-back-stage1", "step-back", 3_000_000, "step-back-stage1", select=({},)),
    Stage("step-back-stage2", "step-back", 3_000_000, "step-back", init_from="step-back-stage1",
          bank_from=("left-turn-stage2", "right-turn-stage2"), overrides={"bank_prob": 0.8}, args=_FINE,
          select=({"from_subtask": "left-turn"}, {"from_subtask": "right-turn"})),
    # the chain's hand-overs: turns 36-42 % after the bank walk, sits outside stage 2's seat placements.
    # The left turn's 3M samples never beat its start on the chain (21.9 % -> 18.0 / 20.3 %), so the
    # right turn keeps its stage-2 weights (a right-turn-stage3 would mirror this one).
    Stage("left-turn-stage3", "left-turn", 3_000_000, "left-turn", init_from="left-turn-stage2",
          handover_from=("scripted-nostop",), args=_FINE, overrides={"bank_prob": 0.8}, select=_CHAIN),
    # sit after either chain's turn (after a walk, or after stop): both chains' hand-overs, both scored
    # stopped at 3.9M: its chain score fell 21.9 -> 16.4 % and its own success stayed 25-35 %
    Stage("sit-stage3", "sit", 3_900_000, "sit-stage3", init_from="sit-stage2",
          handover_from=("scripted-nostop", "scripted"), args=_FINER,
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 3}},
          select=_CHAIN + _CHAIN_STOP),
    # the same hand-overs with a reward for being on the seat, a learned spread and a critic warm-up
    Stage("sit-stage4", "sit", 16_000_000, "sit-stage4", init_from="sit-stage2",
          handover_from=("scripted-nostop", "scripted"), args=_SEATED,
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 4, "seated_reward": 0.5}},
          select=_CHAIN + _CHAIN_STOP),
    # sit once more where the chain hands over to it after its paths changed (the cheaper side, its walk
    # turning left onto the last leg, ``approach.path_cost``; 41.7 -> 56.2 % Easy). Stopped at 5.0M: its
    # chain score went 53.9 -> 53.9 / 50.8 / 48.4 / 51.6 %, so it ships its start (stage 4's weights)
    Stage("sit-stage5", "sit", 4_988_928, "sit", init_from="sit-stage4", handover_from=("scripted-nostop",),
          args={**_SEATED, "checkpoint_minutes": 5.0},
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 5, "seated_reward": 0.5}},
          select=_CHAIN),
    # the walk again, progress weighed 5x (``tasks.walk``): at eq. 5's 0.1 it hardly turns right toward a
    # target behind it; scored on the chain, which starts every turn and sit from its end states. Stopped
    # at 2.0M: the chain score fell 53.9 -> 10.2 % (the turns and the sit were fine-tuned on the old
    # walk's end states), so it ships its start (stage 2's weights)
    Stage("walk-stage3", "walk", 2_007_040, "walk", init_from="walk-stage2",
          overrides={"extra": {"stage": 2, "progress_weight": 0.5}, "stand_prob": 0.5},
          args={**_FINER, "lr": 5e-5, "checkpoint_minutes": 5.0}, select=_CHAIN),
    # the shipped walk turns toward targets on its left, hardly toward those behind it on its right: run mirrored
    # toward targets more than 45 degrees to its right, it reaches 96.0 % of the benchmark's targets (93.5 %;
    # 30 degrees 96.5 %, 60 degrees 96.0 %); no samples of its own. Not the chain's walk: the turns and the sit
    # were fine-tuned on the walk's own end states, and the meta controllers on its turning
    Stage("walk-sym", "walk", 0, "walk-sym", mirror_of="walk-stage3", mirror_switch_deg=45.0),
    # sit where the learned meta controllers hand over to it, from every zone: in 20 generated rooms half the
    # sits ``meta-planned`` began lay outside the chain's hand-overs (turned too early, or arriving head-on) and
    # seated 16 % against 86-93 % from inside them; scored on meta-planned's Easy and far trials. Stopped at 6.3M:
    # its score went 62.5 -> 70.3 % (2.7M) -> 64.1 / 52.3 / 52.3 %, and its 2.7M pick in place of ``sit`` seated 48
    # of 118 people in the populate benchmark's rooms against 47, so it is not shipped
    Stage("sit-stage6", "sit", 6_316_032, "sit-stage6", init_from="sit-stage5", handover_from=("meta-planned", "meta"),
          handover_zones=(1, 2, 3, 4), args=_SEATED,
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 6, "seated_reward": 0.5}},
          select=_META_CHAIN),
    # the left turn where the learned meta controllers hand over to it (zones 1-4): its bank of walk end states
    # is harder than those hand-overs (its own success there 25-35 %; in the chain 83 % of its turns go on to
    # the sit), and in generated rooms a turn was where 9 of 26 falls began. The bank recipe at gamma 0.99
    # with a learned spread went 37.5 -> 17.2 % on its selection trials in 3.1M samples and was dropped. Stopped
    # at 4.5M: its score went 62.5 -> 61.7 / 57.8 / 60.2 % (its own success 32 -> 41 %), so nothing ships
    Stage("left-turn-stage4", "left-turn", 4_468_736, "left-turn-stage4", init_from="left-turn-stage3",
          handover_from=("meta-planned", "meta"), handover_zones=(1, 2, 3, 4), args=_FINE,
          overrides={"bank_prob": 0.8}, select=_META_CHAIN),
    # the right turn from its clip's first frame again, the heading weighed 5x (``tasks.turn``): stage 1 stood in
    # every trial but ended within 15 degrees in 88.5 % (its mirror, the left turn, 100 %); its best weights (2.99M)
    # 100 % of 200 trials, and they ship as right-turn-stage1 (the policy a turn from standing runs). (The same weight on
    # both turns after the walk, from left-turn-stage3 and right-turn-stage2 on the walk bank, was dropped: the
    # left turn's selection score stayed 37.5 % over 2.9M samples, its rotation term flat at 0.2 of 0.5; the
    # right turn's fell 54.7 -> 28.1 % in 1.3M. And sit stage 1 fine-tuned with the reward for being on the seat,
    # lr 5e-5 after a 50-iteration critic warm-up: its selection score, training and held-out chairs, fell
    # 75.0 -> 44.5 % in 0.7M samples; at 1e-4 without the warm-up its training success fell 0.6 -> 0.3 in 0.3M.)
    Stage("right-turn-stage1b", "right-turn", 3_000_000, "right-turn-stage1", init_from="right-turn-stage1",
          args=_FINE, overrides={"extra": {"rotation_weight": 0.5}}, select=({},)),
    # the turns after the walk once more, now seeing the turn still to go, the yaw rate and the clip's phase (the
    # 54-d state, ``tasks.turn``; the 50-d weights they start from get zero weights on the new inputs), the heading
    # weighed 5x and the critic fitted to that first: from a walk the paper's state cannot tell how far the body
    # has turned or how fast it turns (the shipped left turn ended 40 degrees past to 58 short, 10-90 %). Without
    # the warm-up and the yaw rate its selection score fell 37.5 -> 23.4 % in 1.8M samples. With them:
    # 37.5 -> 32.8 / 42.2 / 73.4 (4.65M) / 64.1 / 57.8 %; its 4.65M weights ship as left-turn-goal. Not yet in the
    # chain: the shipped sit was fine-tuned on the 50-d turns' end states, and after these turns it seats 73.0 /
    # 80.0 % (left / right; 86.0 / 86.5 % after the 50-d turns), and with both in place of the 50-d turns
    # meta-planned seated 29 of 93 people in the populate benchmark's easy rooms against 42. Next: the sit
    # fine-tuned from these turns' end states, then all three shipped together.
    Stage("left-turn-goal", "left-turn", 6_000_000, "left-turn-goal", init_from="left-turn-stage3",
          bank_from=("walk-stage2",), overrides={"bank_prob": 0.8, "extra": {"rotation_weight": 0.5}},
          args={**_FINE, "critic_warmup": 50}, select=({"from_subtask": "walk"},)),
    # (Sit from its clip fine-tuned from sit-stage1 on 64 new chairs, seed 7, seeing also the seat's width, depth
    # and backrest (a 60-d state, its 57-d start with zero weights on them): selection 73.4 -> 81.3 % at 1.3M samples,
    # then 54.7 % at 2.5M; its 1.3M weights seated 90.5 % of the 200 benchmark trials, sit-stage1 92.5 %: dropped,
    # with the feature.)
    # the right turn after a walk: the left one's mirror. Trained as the left one was from right-turn-stage2 (6M
    # samples), its selection score went 54.7 -> 56.3 / 23.4 / 21.9 / 29.7 %; the mirrored left-turn-goal turned 74.0 %
    # of the 200 benchmark trials (the trained run's start, the shipped right turn then: 42 %)
    Stage("right-turn-mirror", "right-turn", 0, "right-turn-goal", mirror_of="left-turn-goal"),
    # the goal turn after a walk on with a quarter of the noise: PPO scores the sampled actions, the hierarchy runs
    # the mean ones, and the two part ways: on its own bank of walk end states (256 trials) left-turn-goal's last
    # weights (6M) turned 84 % sampled and 64 % with the mean, its 4.65M pick 62 and 78.5 % (falls 11-19 %; the
    # mean's final headings 10.7 degrees short in the median, the pick's 2 degrees). Selection 73.4 -> 75.0 / 73.4 /
    # 78.1 % (5.1M) / 75.0 % in 6M samples, but its 5.1M pick turned 73.0 % of the 200 benchmark trials (seed 1000;
    # left-turn-goal 74.5 %): not shipped
    Stage("left-turn-goal2", "left-turn", 6_000_000, "left-turn-goal2", init_from="left-turn-goal",
          bank_from=("walk-stage2",), overrides={"bank_prob": 0.8, "extra": {"rotation_weight": 0.5}},
          args={**_FINE, "critic_warmup": 20, "action_std": 0.025}, select=({"from_subtask": "walk"},)),
    # the goal turn after a walk on with sit-meta3's recipe (the one fine-tune that beat its start): four times the
    # batch (256 worlds x 64 steps), lr 3e-5, the critic fitted first, 128 selection trials (64 told 78 from 73 %
    # no better than chance). Selection 82.8 -> 82.0 / 82.0 / 85.2 % in 8M samples (0.5 h, 4.9k samples/s); its last
    # weights turned 83.5 % of the 200 benchmark trials (seed 1000; left-turn-goal 74.5 %) and 81.0 % of 400 fresh
    # ones (seed 2000; 74.0 %)
    Stage("left-turn-goal3", "left-turn", 8_000_000, "left-turn-goal3", init_from="left-turn-goal",
          bank_from=("walk-stage2",), overrides={"bank_prob": 0.8, "extra": {"rotation_weight": 0.5}},
          args={**_FINER, **_LARGE_BATCH}, select=({"from_subtask": "walk"},), select_trials=128),
    Stage("right-turn-mirror3", "right-turn", 0, "right-turn-goal3", mirror_of="left-turn-goal3"),
    # on with the same recipe: selection 85.2 -> 87.5 / 93.8 / 95.3 (7.8M) / 95.3 % in 8M samples (0.54 h)
    Stage("left-turn-goal4", "left-turn", 8_000_000, "left-turn-goal4", init_from="left-turn-goal3",
          bank_from=("walk-stage2",), overrides={"bank_prob": 0.8, "extra": {"rotation_weight": 0.5}},
          args={**_FINER, **_LARGE_BATCH}, select=({"from_subtask": "walk"},), select_trials=128),
    Stage("right-turn-mirror4", "right-turn", 0, "right-turn-goal4", mirror_of="left-turn-goal4"),
    # (On again the same way, 8M samples more, dropped: selection 95.3 -> 82.8 / 93.0 / 94.5 %, its start the pick;
    # its last weights turned 88.5 % of the 200 benchmark trials and 88.9 % of 1,000 at seed 2000, goal4's 88.0 and
    # 88.8 %: a plateau, nearly every failure a fall. training/left-turn-goal5/ keeps its log and curve.)
    # (The goal turn after either walk, dropped: goal4's recipe on an even bank of the shipped walk's and walk-sym's end
    # states, from goal4's weights, scored after both (goal4 turned 85.5 % of the benchmark's trials after walk-sym):
    # selection 94.9 (its start) -> 88.3 / 94.5 / 73.4 % in 8M samples (0.4 h), none above its start.
    # training/left-turn-goal6/ keeps its log and curve.)
    # the sit after the goal turns (from their end states), sit stage 4's recipe, scored after them: selection
    # 75.8 -> 75.8 / 74.2 / 78.9 / 76.6 / 82.0 / 82.8 (7.2M) / 80.5 % in 8M samples. Not shipped: with meta-planned
    # over 200 Easy trials (seed 2000) its 7.2M weights seated 40.0 % in place of the shipped sit (50.5 %), the goal
    # turns alone 45.5 %, and the three together 17.0 %; in the populate benchmark the three seated 14 of 93 people
    # (easy) and 11 of 79 (hard) against 42 and 18, 26 and 20 of them falling in the sit. Its bank holds the turns'
    # end states from their clips' first frame (``collect_bank``), where the seat lies as the sit clip expects;
    # the meta controller hands over elsewhere
    Stage("sit-goal", "sit", 8_000_000, "sit-goal", init_from="sit-stage5",
          bank_from=("left-turn-goal", "right-turn-mirror"), args=_SEATED,
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 7, "seated_reward": 0.5}},
          select=({"from_subtask": "left-turn", "from_policy": "left-turn-goal"},
                  {"from_subtask": "right-turn", "from_policy": "right-turn-goal"})),
    # the sit where meta-planned hands over to it with the goal turns in the chain (zones 1-4), from sit-goal's
    # weights (which know those turns' end states), scored under meta-planned with the goal turns: sit-goal and the
    # goal turns together seated 17.0 % of 200 Easy trials there (the shipped chain 50.5 %), as the meta controller
    # hands over where the turns' banks never put the seat. Selection 20.3 -> 40.6 / 48.4 / 50.8 / 64.1 % (7.9M) /
    # 60.9 % in 8M samples (the chain's 62.5 %), but over 200 Easy trials (seed 2000) with meta-planned and the goal
    # turns it seated 46.5 % (the shipped chain 50.5 %; with the chain's turns 46.0 %), under meta 42.0 % (58.5 %):
    # shipped as sit-meta-goal for meta-goal, not as sit
    Stage("sit-meta-goal", "sit", 8_000_000, "sit-meta-goal", init_from="sit-goal", handover_from=("meta-planned",),
          handover_zones=(1, 2, 3, 4), with_policies=_GOAL_TURNS,
          args=_SEATED, overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 8, "seated_reward": 0.5}},
          select=_META_CHAIN),
    # (A round two, sit-meta-goal fine-tuned where meta-goal, shipped as meta, hands over to it, scored under it,
    # was dropped: there sit-meta-goal seated 74 % of 256 hand-overs (seed 4242; armchairs 56 %), the seat a median
    # 0.42 m further behind than the clip's start, 0.13 m aside, 0.3 rad off; on them, with sit-meta-goal's recipe
    # (chair seed 9, hand-overs of zones 1-4), its selection score went 72.7 -> 68.8 / 63.3 / 46.1 % in 4.1M
    # samples and its own success 0.84 -> 0.59; training/sit-meta2/ keeps its log and curve.)
    # That round again with four times the batch (256 worlds x 64 steps): at 4,096 samples its return rose for 1.1M
    # samples, then fell with its success (0.79 -> 0.58) at 10-17 % of ratios clipped, as noisy updates do; scored
    # on 128 + 128 trials, as 64 + 64 cannot tell a 4-point change from chance. Its own success rose 0.72 -> 0.8 over
    # 8M samples (1.0 h); selection 75.0 -> 71.9 / 69.1 / 73.0 / 77.7 (6.3M) / 74.6 %. In place of sit-meta-goal under
    # the full model its pick seated 64.7 % of 1,000 Easy trials (seed 2000; 63.4 % before), 74.6 % of 1,000 Hard
    # (73.0 %) and 67.7 % of 1,000 Easy at seed 3000 (64.5 %), so the full model runs it (``stand_in_for``)
    Stage("sit-meta3", "sit", 8_000_000, "sit-meta3", init_from="sit-meta-goal", handover_from=("meta",),
          handover_zones=(1, 2, 3, 4), with_policies=_GOAL_TURNS,
          args={**_SEATED, **_LARGE_BATCH},
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 9, "seated_reward": 0.5}},
          select=_FULL_MODEL,
          select_trials=128, stand_in_for="meta"),
    # on from its pick over 64 other chairs (seed 11), the recipe unchanged: its own success was still rising.
    # Selection 77.7 -> 75.4 / 76.6 / 71.5 / 73.4 % at 5.7M samples (stopped there at a session's end; resumable)
    Stage("sit-meta4", "sit", 8_000_000, "sit-meta4", init_from="sit-meta3", handover_from=("meta",),
          handover_zones=(1, 2, 3, 4), with_policies=_GOAL_TURNS,
          args={**_SEATED, **_LARGE_BATCH},
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 11, "seated_reward": 0.5}},
          select=_FULL_MODEL,
          select_trials=128),
    # the full model's hand-overs again, from sit-clip2 (the large-batch sit from its clip, 99 % there and 98 % on
    # held-out styles) instead of sit-meta3's line of fine-tunes, over 64 other chairs. Selection (under the full
    # model, easy + hard) 8.2 -> 9.0 / 32.0 / 50.8 % in its first 6.0M samples (sit-meta3 77.7 %), still rising
    # steeply: on to 53.1 / 58.2 / 64.5 / 66.8 % at 14M, then 65.6 / 66.8 / 61.3 / 62.9 % to 20M (2.1 h in all): a
    # plateau under sit-meta3's 77.7 %, so not shipped (its 14M pick is training/sit-meta5/best.pt)
    Stage("sit-meta5", "sit", 20_000_000, "sit-meta5", init_from="sit-clip2", handover_from=("meta",),
          handover_zones=(1, 2, 3, 4), with_policies=_GOAL_TURNS,
          args={**_SEATED, **_LARGE_BATCH},
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 13, "seated_reward": 0.5}},
          select=_FULL_MODEL,
          select_trials=128),
    # the sit after the chain's lone turns (the benchmark's rows: their end states from their clips' first frame),
    # from the shipped sit with the large-batch recipe of sit-meta3, over 64 other chairs. Selection 80.5 -> 88.7 /
    # 88.3 / 90.2 / 91.0 % (6.0M, its pick) in 6M samples (0.6 h); its pick seated 95.0 / 94.0 % of the 200
    # benchmark trials after the left / right turn (the shipped sit 86.0 / 86.5 %), 91.25 / 86.75 % of 400 at seed 2000
    # (85.0 / 84.75 %). Not the chain's sit: under meta-planned it seated 56.4 % of 512 Easy trials (seed 4000)
    # against the shipped sit's 65.4 % (the meta controller hands over elsewhere). On to 12M: selection 90.2 / 91.8
    # (7.9M, its pick) / 90.2 / 90.2 %; the pick seated 91.5 / 94.0 % of the benchmark trials
    Stage("sit-turn2", "sit", 12_000_000, "sit-turn2", init_from="sit-stage5",
          bank_from=("left-turn-stage3", "right-turn-stage2"),
          args={**_SEATED, **_LARGE_BATCH},
          overrides={"bank_prob": 0.8, "extra": {"chairs": 64, "chair_seed": 12, "seated_reward": 0.5}},
          select=({"from_subtask": "left-turn"}, {"from_subtask": "right-turn"}), select_trials=128),
)
"""Every subtask stage, in training order."""

_META = {"n_steps": 16, "action_std": 0.3, "gamma": 0.95}
"""Meta stages: a sample is a decision (30 control steps), so shorter rollouts per update; the walk
target's Gaussian is in metres (0.3 m), not radians."""

_META_TUNE = {**_META, "lr": 1e-4, "target_kl": 0.01, "critic_warmup": 30, "checkpoint_minutes": 5.0}
"""PPO from the cloned rules: a fine-tuning rate, and the critic fitted first (the clone has none)."""

_GOAL_STAND_INS = (*_GOAL_TURNS, ("sit", "sit-meta-goal"))
"""The subtask policies meta-goal (the full model before meta-clear) trained over."""
_FULL_STAND_INS = (*_GOAL_TURNS, ("sit", "sit-meta3"))
"""The subtask policies the full model (``meta-clear2``, shipped as ``meta``) trains and runs over: the goal turns, ``sit-meta3``."""

META_STAGES: tuple[Stage, ...] = (
    Stage("meta-zone1", "meta", 200_000, "meta-zone1", overrides={"zones": [1], "plan": False}, args=_META,
          select=({"setting": "zone1"},)),
    Stage("meta-zone2", "meta", 200_000, "meta-zone2", init_from="meta-zone1",
          overrides={"zones": [1, 2], "plan": False},
          args=_META, select=({"setting": "zone1"}, {"setting": "zone2"})),
    Stage("meta-zone3", "meta", 200_000, "meta-zone3", init_from="meta-zone2",
          overrides={"zones": [1, 2, 3], "plan": False},
          args=_META, select=({"setting": "zone1"}, {"setting": "zone2"}, {"setting": "zone3"})),
    # beyond the paper: the rules cloned from the planned state (``clone``), then PPO over all zones
    Stage("meta-clone", "meta", 90_000, "meta-clone", clone_of="scripted-nostop"),
    Stage("meta-planned", "meta", 300_000, "meta-planned", init_from="meta-clone", overrides={"zones": [1, 2, 3]},
          args=_META_TUNE, select=({"setting": "easy"}, {"setting": "hard"})),
    # on, with half the episodes in Zone 1: over Zones 1-3 evenly PPO traded Easy (clone 56 -> 44 %,
    # 100 trials) for Zones 2-3 (61 / 40 -> 66 / 71 %)
    Stage("meta-planned2", "meta", 600_000, "meta-planned2", init_from="meta-planned",
          overrides={"zones": [1, 1, 2, 3]}, args=_META_TUNE, select=({"setting": "easy"}, {"setting": "hard"})),
    # on again, three fifths in Zone 1: meta-planned2 (its best at 402k decisions) lifted Easy 44 -> 61 %
    # and held Zones 2-3 at 61 / 59 % (100 trials each); its Easy failures are mostly falls in the sit.
    # Its pick (308k decisions, best of 15 checkpoint scores on the same 64 + 64 trials) lost to its last
    # weights on fresh trials (seed 9100, 200 + 200: Easy / Hard 66.0 / 75.5 % against 71.0 / 74.5 %), so the
    # pick is kept as pick-308k.pt and the last weights hand on (seed 9300, 400 + 400: 62.3 / 72.2 %;
    # meta-planned2's pick 59.0 / 60.2 %)
    Stage("meta-planned3", "meta", 600_000, "meta-planned3", init_from="meta-planned2",
          overrides={"zones": [1, 1, 1, 2, 3]}, args=_META_TUNE, select=({"setting": "easy"}, {"setting": "hard"})),
    # on for rooms: half the episodes from zone 4 (any side, 2.25-5 m out, beyond the paper), as a room's
    # approaches are; in 20 generated rooms people with paths over 4 m sat 11 of 45 times, under 2.5 m 15 of 26
    Stage("meta-room", "meta", 600_000, "meta-room", init_from="meta-planned3", overrides={"zones": [1, 2, 3, 4, 4, 4]},
          args=_META_TUNE, select=({"setting": "easy"}, {"setting": "hard"}, {"setting": "far"})),
    # the full model over the goal turns and the sit trained where meta-planned hands over to them: each of the
    # three, better alone (turns after the walk 74.5 / 74.0 % against 36 / 42 %), seats fewer under a meta
    # controller tuned to the chain's own (Easy 200 trials: meta 58.5 -> 42.0 %), so the meta learns them (the full
    # model, ``meta``, until meta-clear)
    Stage("meta-goal", "meta", 600_000, "meta-goal", init_from="meta-planned3",
          with_policies=_GOAL_STAND_INS,
          overrides={"zones": [1, 1, 1, 2, 3]}, args=_META_TUNE, select=({"setting": "easy"}, {"setting": "hard"})),
    # on from the full model's pick over 64 chairs (seed 10) instead of the 12 every meta stage trained on (seed 0):
    # the full model seats 64.6 % of 10,000 Easy trials on seed 2000's 12 chairs and 74.6 % of 256 on seed 4000's,
    # so which chairs it meets decides much of its score. Selection 72.7 -> 68.8 / 66.4 / 60.9 / 70.3 / 70.3 / 70.3 /
    # 68.8 / 71.1 / 65.6 / 68.0 / 71.1 % in 300k decisions (none above its start; a control on the 12 chairs went
    # 72.7 -> 68.8 % at 30k and was stopped); its last weights seated 63.9 % of 1,000 Easy trials and 65.9 % of 1,000
    # Hard (seed 2000; the full model 63.4 / 73.0 %): not shipped
    Stage("meta-chairs", "meta", 300_000, "meta-chairs", init_from="meta-goal",
          with_policies=_GOAL_STAND_INS,
          overrides={"zones": [1, 1, 1, 2, 3], "chairs": 64, "chair_seed": 10}, args={**_META_TUNE, "lr": 5e-5},
          select=({"setting": "easy"}, {"setting": "hard"})),
    # on from the full model over the sit it runs now (``sit-meta3``), with sit-meta3's recipe: four times the
    # batch (256 worlds x 16 decisions), a third of the rate, the critic fitted first, 128 + 128 selection trials:
    # selection 77.3 -> 71.9 / 71.5 / 68.8 % in 332k decisions (none above its start, like meta-chairs); stopped there
    Stage("meta-goal2", "meta", 600_000, "meta-goal2", init_from="meta-goal",
          with_policies=_FULL_STAND_INS,
          overrides={"zones": [1, 1, 1, 2, 3]},
          args={**_META_TUNE, "n_envs": 256, "lr": 3e-5, "critic_warmup": 15, "checkpoint_minutes": 10.0},
          select=({"setting": "easy"}, {"setting": "hard"}), select_trials=128),
    # the full model over walk-sym, the walk that turns right as it turns left: run by the full model as it is, it
    # seated 57.0 % of 256 Easy trials against 60.9 % with the walk it was trained over; here it learns the new walk
    # (meta-goal's recipe, from the full model's weights). Selection 63.3 -> 71.5 / 72.7 / 75.0 (136k) / 73.4 / 73.0 /
    # 71.1 / 68.0 % in 287k decisions, then 71.5 / 72.7 / 64.1 / 75.0 / 71.1 % to 600k (1.2 h in all): no climb.
    # Its 136k pick seated 60.9 % of 1,000 Easy trials (seed 2000; the full model 64.7 %), though its 100k weights
    # 68.0 % of 256 (60.9 %); not shipped (training/meta-sym/ keeps its pick, log and curve)
    Stage("meta-sym", "meta", 600_000, "meta-sym", init_from="meta-goal",
          with_policies=(("walk", "walk-sym"), *_FULL_STAND_INS),
          overrides={"zones": [1, 1, 1, 2, 3]}, args=_META_TUNE,
          select=({"setting": "easy"}, {"setting": "hard"}), select_trials=128),
    # the full model with the reward taken down for touching the seating object outside the sit
    # (``meta.BUMP_PENALTY``): on eq. 8 alone it cut round the chair close enough to trip on its legs in 36 % of
    # Easy trials (the rule-timed chain on the planned legs 19 %), meta-goal's recipe over the subtasks it runs.
    # Selection 74.6 -> 77.3 / 78.1 / 78.1 / 69.1 / 76.6 / 71.1 / 76.2 / 72.3 / 69.5 / 81.3 % (its last weights) in
    # 600k decisions (0.9 h); they seat 72.4 % of 1,000 Easy trials (seed 2000; meta-goal 68.0 %, the same session),
    # 71.7 % at seed 3000 and 74.2 % of 1,000 Hard (meta-goal 76.6 %): shipped as the full model, ``meta``, until
    # meta-clear2 (since: as ``meta-clear``)
    Stage("meta-clear", "meta", 600_000, "meta-clear", init_from="meta-goal",
          with_policies=_FULL_STAND_INS,
          overrides={"zones": [1, 1, 1, 2, 3], "bump_penalty": BUMP_PENALTY}, args=_META_TUNE,
          select=({"setting": "easy"}, {"setting": "hard"}), select_trials=128),
    # the same with four times the penalty: selection 74.6 -> 75.8 / 74.6 / 75.0 / 76.6 / 78.9 / 75.4 / 77.0 / 82.0
    # (494k) / 77.3 / 76.6 % in 600k decisions (0.9 h); its 494k pick seats 76.8 % of 1,000 Easy trials (seed 2000;
    # meta-clear 72.4 %) touching the chair in 16.0 % (32.0 %), and 75.1 % of 1,000 Hard (74.2 %): shipped as the
    # full model, ``meta``
    Stage("meta-clear2", "meta", 600_000, "meta", init_from="meta-goal",
          with_policies=_FULL_STAND_INS,
          overrides={"zones": [1, 1, 1, 2, 3], "bump_penalty": 4 * BUMP_PENALTY}, args=_META_TUNE,
          select=({"setting": "easy"}, {"setting": "hard"}), select_trials=128),
    # on from meta-clear2's pick with twice its penalty again (eight times ``BUMP_PENALTY``): from 0.5 to 2.0 the
    # full model's Easy score rose 72.4 -> 76.8 % and its touches fell 32 -> 16 %. Selection 82.0 (its start) ->
    # 75.4 / 76.2 / 75.4 / 75.4 / 77.3 / 80.1 / 76.6 / 77.7 / 76.2 / 76.6 / 75.8 % in 600k decisions (0.9 h): never
    # above its start, so not shipped (its best.pt is meta-clear2's pick)
    Stage("meta-clear3", "meta", 600_000, "meta-clear3", init_from="meta-clear2",
          with_policies=_FULL_STAND_INS,
          overrides={"zones": [1, 1, 1, 2, 3], "bump_penalty": 8 * BUMP_PENALTY}, args=_META_TUNE,
          select=({"setting": "easy"}, {"setting": "hard"}), select_trials=128),
)
"""The meta controller's curriculum: the paper's (Fig. 4: spawns in Zone 1, then Zones 1-2, then all three,
each stage fine-tuned from the one before), from the paper's 57-d state; then ours: the rules cloned from
the 69-d planned state, PPO from there over all zones, on with half its episodes in Zone 1, on with three
fifths over the goal turns (``meta-goal``), and on with a penalty for touching the seating object outside the sit
(``meta-clear``; four times that, ``meta-clear2``, ships as ``meta``); then on with half the episodes from a room's distances (``meta-room``)."""

BASELINE_STAGES: tuple[Stage, ...] = (
    Stage("holistic", "holistic", 4_000_000, "holistic", select=({"setting": "easy", "controller": "holistic"},)),
)
"""The paper's non-hierarchical physics baseline (Table 1, "Physics"): one policy imitating the holistic
clip from Zone-1 spawns (``tasks.holistic``)."""

_BANK_STATES = 2048
SELECT_SEED = 77
"""Checkpoint selection trials: seeded apart from the benchmark's (1000) and the tests'."""


def _evaluator(stage: Stage, threads: int):
    """The checkpoint score of a stage (None when it ships its last weights)."""
    if not stage.select:
        return None
    from scenesit.control.evaluate import evaluate
    from scenesit.control.evaluate_subtask import evaluate_subtask

    stand_ins = _stand_ins(stage)   # loaded once, not at every checkpoint

    def run(net, spec: dict):
        if stage.task == "meta":
            return evaluate(controller="meta", net=net, policies=stand_ins or None, **spec)
        if "controller" in spec:
            return evaluate(policies={**stand_ins, stage.task: net}, **spec)
        return evaluate_subtask(stage.task, net=net, **spec)

    def score(net) -> float:
        return float(np.mean([run(net, {"trials": stage.select_trials, "seed": SELECT_SEED, "threads": threads, **spec}
                                  ).success_rate for spec in stage.select]))
    return score


def _samples_done(run_dir: Path) -> int:
    ck = run_dir / "checkpoint.pt"
    if not ck.is_file():
        return 0
    return int(torch.load(ck, map_location="cpu", weights_only=False)["samples"])


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _bank_net(root: Path, run: str):
    """The network whose end states a ``bank_from`` run gives: its weights, run as ``ship`` writes its metadata
    (``policy.as_shipped``: a ``mirror_switch_deg`` stage's as a ``policy.SymmetricWalk``)."""
    stage = next((s for s in STAGES if s.run == run), None)
    switch = {} if stage is None or stage.mirror_switch_deg is None else {"mirror_switch_deg": stage.mirror_switch_deg}
    return as_shipped(load_net(weights_of(root / run)), switch)


def _make_bank(root: Path, stage: Stage, threads: int) -> str:
    from scenesit.control.banks import collect_bank, collect_handover_bank, save_bank
    path = root / stage.run / "start_bank.npz"
    if not path.is_file():
        if stage.handover_from:
            parts = [collect_handover_bank(_BANK_STATES // len(stage.handover_from), stage.task, controller=c,
                                           zones=stage.handover_zones, seed=13 + k, threads=threads,
                                           policies=_stand_ins(stage) or None)
                     for k, c in enumerate(stage.handover_from)]
        else:
            parts = [collect_bank(_bank_net(root, r), _task_of(r), _BANK_STATES // len(stage.bank_from),
                                  seed=11 + k, threads=threads) for k, r in enumerate(stage.bank_from)]
        save_bank(path, *(np.concatenate([p[j] for p in parts]) for j in range(len(parts[0]))))
    return str(path)


def _stand_ins(stage: Stage) -> dict:
    """Policy name -> network of the stage's ``with_policies``."""
    from scenesit.control.policy import load_policy
    return {name: load_policy(shipped).net for name, shipped in stage.with_policies}


def _mirror(root: Path, stage: Stage) -> None:
    """Write a mirror stage's ``policy.pt``: its source run's weights reflected left <-> right, or as they are
    for a ``mirror_switch_deg`` stage (no samples of its own; ``ship`` counts the source's)."""
    from scenesit.control.features import mirror_map
    net = load_net(weights_of(root / stage.mirror_of))
    (root / stage.run).mkdir(parents=True, exist_ok=True)
    if stage.mirror_switch_deg is None:
        net = net.mirrored(mirror_map(net.obs_size), mirror_map(net.act_size))
    save_net(net, root / stage.run / "policy.pt", name=stage.task, extra={"samples": 0, "wall_s": 0.0})


def weights_of(run_dir: Path) -> Path:
    """The weights a run hands on (to ``ship``, fine-tuning and start banks): the best-scoring
    checkpoint when the run selects, else its latest."""
    best = run_dir / "best.pt"
    return best if best.is_file() else run_dir / "policy.pt"


def _task_of(run: str) -> str:
    return next(s.task for s in STAGES + META_STAGES + BASELINE_STAGES if s.run == run)


def ship(root: Path, stage: Stage, directory: Path = POLICIES_DIR, stages: tuple[Stage, ...] = ()) -> Path:
    """Copy a stage's policy into ``directory`` as ``<policy>.pt`` with its metadata JSON (``stages``: where
    to find the stages it was fine-tuned from; default every curriculum stage)."""
    stages = stages or STAGES + META_STAGES
    from scenesit.atomic import atomic_path
    run_dir = root / stage.run
    log = (root / (stage.mirror_of or stage.run) / "log.csv").read_text().splitlines()
    last = dict(zip(log[0].split(","), log[-1].split(",")))
    chain, wall, samples = [], 0.0, 0
    s: Stage | None = stage
    while s is not None:  # a fine-tuned stage's cost includes the stages it grew from (up to their weights)
        ck = torch.load(weights_of(root / s.run), map_location="cpu", weights_only=False)
        chain.append(s.run)
        wall += float(ck["wall_s"])
        samples += int(ck["samples"])
        s = next((p for p in stages if p.run == (s.mirror_of or s.init_from)), None)
    meta = {"name": stage.policy, "subtask": stage.task, "clip": stage.task, "stages": chain[::-1],
            "samples": samples, "wall_s": round(wall, 1), "cpu_hours": round(wall / 3600, 3),
            "machine": f"{platform.machine()} {platform.processor() or ''} {os.cpu_count() or 1} cores".strip(),
            "commit": _commit(), "trained": time.strftime("%Y-%m-%d"),
            "final_training_log": last, "figures": {}}
    weights = weights_of(run_dir)
    payload = torch.load(weights, map_location="cpu", weights_only=False)
    if stage.mirror_of:
        meta["mirror_of"] = stage.mirror_of
    if stage.mirror_switch_deg is not None:
        meta["mirror_switch_deg"] = stage.mirror_switch_deg
    if stage.task == "meta" and stage.with_policies:
        meta["policies"] = dict(stage.with_policies)
    if "score" in payload:
        meta["selected"] = {"samples": int(payload["samples"]), "score": payload["score"],
                            "by": [dict(s) for s in stage.select], "trials": stage.select_trials, "seed": SELECT_SEED}
    dest = directory / f"{stage.policy}.pt"
    save_net(load_net(weights), dest, name=stage.policy)
    # figures are measured on these weights afterwards (benchmarks/bench_subtasks.py), never carried over
    with atomic_path(dest.with_suffix(".json")) as tmp:
        tmp.write_text(json.dumps(meta, indent=1) + "\n")
    if stage.stand_in_for:
        meta_json = directory / f"{stage.stand_in_for}.json"
        doc = json.loads(meta_json.read_text())
        doc.setdefault("policies", {})[stage.task] = stage.policy
        with atomic_path(meta_json) as tmp:
            tmp.write_text(json.dumps(doc, indent=1) + "\n")
    return dest


def run_curriculum(root: str | Path = "training", *, only: tuple[str, ...] = (), threads: int = 1,
                   n_envs: int = 64, progress: bool = True, stages: tuple[Stage, ...] = STAGES,
                   policies_dir: Path = POLICIES_DIR) -> None:
    """Train every stage of ``stages`` in order (or only the named runs), resuming each where it stopped,
    and ship each finished one to ``policies_dir``."""
    root = Path(root)
    for stage in stages:
        if only and stage.run not in only:
            continue
        run_dir = root / stage.run
        if stage.mirror_of:
            if not (run_dir / "policy.pt").is_file():
                _mirror(root, stage)
            ship(root, stage, policies_dir, stages)
            continue
        if _samples_done(run_dir) >= stage.samples:
            continue
        if stage.clone_of:
            from scenesit.control.clone import clone_rules
            clone_rules(run_dir, controller=stage.clone_of, decisions=stage.samples // 3, rounds=3, threads=threads,
                        **{"n_envs": n_envs, **stage.args})
            ship(root, stage, policies_dir, stages)
            continue
        overrides = dict(stage.overrides)
        if stage.task == "meta" and stage.with_policies:
            overrides["policies"] = dict(stage.with_policies)
        if stage.bank_from or stage.handover_from:
            overrides["start_bank"] = _make_bank(root, stage, threads)
        args = Args(task=stage.task, out=str(run_dir), samples=stage.samples, resume=True,
                    init_from=str(weights_of(root / stage.init_from)) if stage.init_from else None,
                    task_overrides=overrides, threads=threads, **{"n_envs": n_envs, **stage.args})
        if (run_dir / "checkpoint.pt").is_file():
            args.init_from = None  # resuming: the checkpoint has the weights
        train(args, progress=progress, evaluate=_evaluator(stage, threads))
        ship(root, stage, policies_dir, stages)
