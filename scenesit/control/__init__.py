"""control stage: features, subtask tasks, batched environments, PPO, policies, evaluation.

Importing it registers the Gymnasium environments (``scenesit/Walk-v0``, ``scenesit/LeftTurn-v0``,
``scenesit/RightTurn-v0``, ``scenesit/Sit-v0``).
"""
from scenesit.control.features import CHAIR_FEATURE_SIZE
from scenesit.control.features import OBSERVATION_STRUCTURE
from scenesit.control.features import PROPRIOCEPTION_SIZE
from scenesit.control.features import WALK_GOAL_SIZE
from scenesit.control.features import chair_feature
from scenesit.control.features import foot_contacts
from scenesit.control.features import heading_frame
from scenesit.control.features import proprioception
from scenesit.control.features import walk_goal_feature
from scenesit.control.gym_envs import ENV_IDS
from scenesit.control.gym_envs import SubtaskEnv
from scenesit.control.gym_envs import register as _register_gym
from scenesit.control.policy import ActorCritic
from scenesit.control.policy import Policy
from scenesit.control.policy import load_policy
from scenesit.control.tasks import TASKS
from scenesit.control.vec_env import VecEnv

_register_gym()

__all__ = [
    "CHAIR_FEATURE_SIZE",
    "ENV_IDS",
    "OBSERVATION_STRUCTURE",
    "PROPRIOCEPTION_SIZE",
    "TASKS",
    "WALK_GOAL_SIZE",
    "ActorCritic",
    "Policy",
    "SubtaskEnv",
    "VecEnv",
    "chair_feature",
    "foot_contacts",
    "heading_frame",
    "load_policy",
    "proprioception",
    "walk_goal_feature",
]
