"""synth stage: procedural rooms with ground-truth seats, and a virtual scanner.

``generate_room`` lays out walls, floor, tables, shelves and 1-6 seating objects;
``scan_room`` ray-casts it into a noisy point cloud; ``make_room`` writes both and
``truth.json``. Seat conventions: see ``scenesit.synth.furniture``.
"""
from scenesit.synth.export import make_room
from scenesit.synth.export import write_scan_ply
from scenesit.synth.furniture import CHAIR_STYLES_HELDOUT
from scenesit.synth.furniture import CHAIR_STYLES_TRAIN
from scenesit.synth.furniture import PIECE_KINDS
from scenesit.synth.furniture import FurniturePiece
from scenesit.synth.furniture import make_chair
from scenesit.synth.furniture import make_piece
from scenesit.synth.rooms import LayoutParams
from scenesit.synth.rooms import Room
from scenesit.synth.rooms import generate_room
from scenesit.synth.scanner import ScannerParams
from scenesit.synth.scanner import ScanPoints
from scenesit.synth.scanner import perturb_frame
from scenesit.synth.scanner import scan_room

__all__ = [
    "CHAIR_STYLES_HELDOUT",
    "CHAIR_STYLES_TRAIN",
    "PIECE_KINDS",
    "FurniturePiece",
    "LayoutParams",
    "Room",
    "ScanPoints",
    "ScannerParams",
    "generate_room",
    "make_chair",
    "make_piece",
    "make_room",
    "perturb_frame",
    "scan_room",
    "write_scan_ply",
]
