"""affordance stage: segment a room's furniture, find its seats (center, forward, size), and
repair and convex-decompose objects for collision."""
from scenesit.affordance.decompose import DecomposeParams
from scenesit.affordance.decompose import decompose
from scenesit.affordance.decompose import decompose_many
from scenesit.affordance.decompose import volume_iou
from scenesit.affordance.metrics import MatchResult
from scenesit.affordance.metrics import match_seats
from scenesit.affordance.metrics import object_labels
from scenesit.affordance.repair import mesh_from_points
from scenesit.affordance.repair import repair_mesh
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
    "DecomposeParams",
    "Detection",
    "MatchResult",
    "ObjectSegment",
    "SeatParams",
    "SegmentParams",
    "SurfaceParams",
    "decompose",
    "decompose_many",
    "detect",
    "detect_seats",
    "match_seats",
    "mesh_from_points",
    "object_labels",
    "repair_mesh",
    "seats_document",
    "seats_table",
    "segment_objects",
    "volume_iou",
]
