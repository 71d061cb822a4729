"""control stage: features, rewards, policies and the controller hierarchy."""
from scenesit.control.features import CHAIR_FEATURE_SIZE
from scenesit.control.features import OBSERVATION_STRUCTURE
from scenesit.control.features import PROPRIOCEPTION_SIZE
from scenesit.control.features import WALK_GOAL_SIZE
from scenesit.control.features import chair_feature
from scenesit.control.features import foot_contacts
from scenesit.control.features import heading_frame
from scenesit.control.features import proprioception
from scenesit.control.features import walk_goal_feature

__all__ = [
    "CHAIR_FEATURE_SIZE",
    "OBSERVATION_STRUCTURE",
    "PROPRIOCEPTION_SIZE",
    "WALK_GOAL_SIZE",
    "chair_feature",
    "foot_contacts",
    "heading_frame",
    "proprioception",
    "walk_goal_feature",
]
