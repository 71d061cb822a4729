"""affordance stage: segment a room's furniture, find its seats (center, forward, size)."""
from scenesit.affordance.metrics import MatchResult
from scenesit.affordance.metrics import match_seats
from scenesit.affordance.metrics import object_labels
from scenesit.affordance.seats import Detection
from scenesit.affordance.seats import SeatParams
from scenesit.affordance.seats import detect
from scenesit.affordance.seats import detect_seats
from scenesit.affordance.seats import seats_document
from scenesit.affordance.seats import seats_table
from scenesit.affordance.segment import ObjectSegment
from scenesit.affordance.segment import SegmentParams
from scenesit.affordance.segment import segment_objects
from scenesit.affordance.surfaces import SurfaceParams

__all__ = [
    "Detection",
    "MatchResult",
    "ObjectSegment",
    "SeatParams",
    "SegmentParams",
    "SurfaceParams",
    "detect",
    "detect_seats",
    "match_seats",
    "object_labels",
    "seats_document",
    "seats_table",
    "segment_objects",
]
