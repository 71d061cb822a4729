"""synth stage: procedural rooms with ground-truth seats, and a virtual scanner.

``generate_room`` lays out walls, floor, tables, shelves and 1-6 seating objects
(``realism="easy"``), or a furnished flat (``realism="hard"``: ``scenesit.synth.hard``,
floor plans in ``scenesit.synth.plans``); ``scan_room`` ray-casts it into a noisy point
cloud (panoramic viewpoints, or one walking path for hard rooms: ``scenesit.synth.walk``);
``make_room`` writes both and ``truth.json``. Seat conventions: see
``scenesit.synth.furniture`` and ``scenesit.synth.household``.
"""
from scenesit.synth.export import make_room
from scenesit.synth.export import write_scan_ply
from scenesit.synth.furniture import CHAIR_STYLES_HELDOUT
from scenesit.synth.furniture import CHAIR_STYLES_TRAIN
from scenesit.synth.furniture import PIECE_KINDS
from scenesit.synth.furniture import FurniturePiece
from scenesit.synth.furniture import make_chair
from scenesit.synth.furniture import make_piece
from scenesit.synth.hard import HardParams
from scenesit.synth.plans import PLAN_STYLES
from scenesit.synth.plans import FloorPlan
from scenesit.synth.plans import draw_plan
from scenesit.synth.rooms import REALISMS
from scenesit.synth.rooms import LayoutParams
from scenesit.synth.rooms import Room
from scenesit.synth.rooms import generate_room
from scenesit.synth.scanner import ScannerParams
from scenesit.synth.scanner import ScanPoints
from scenesit.synth.scanner import perturb_frame
from scenesit.synth.scanner import scan_room
from scenesit.synth.walk import WalkParams
from scenesit.synth.walk import walk_path

__all__ = [
    "CHAIR_STYLES_HELDOUT",
    "CHAIR_STYLES_TRAIN",
    "PIECE_KINDS",
    "PLAN_STYLES",
    "REALISMS",
    "FloorPlan",
    "FurniturePiece",
    "HardParams",
    "LayoutParams",
    "Room",
    "ScanPoints",
    "ScannerParams",
    "WalkParams",
    "draw_plan",
    "generate_room",
    "make_chair",
    "make_piece",
    "make_room",
    "perturb_frame",
    "scan_room",
    "walk_path",
    "write_scan_ply",
]
