"""populate stage: many people in one room, each walking to a seat and sitting down.

One job per module: ``freespace`` (the floor grid), ``planner`` (paths), ``seating`` (front
points, assignment), ``spawn`` (start points), ``traffic`` (who yields), ``success`` (the sitting
rule), ``controller`` (the per-person interface and the scripted baseline), ``simulate`` (the
loop), ``room`` (planning a run), ``outputs`` / ``report`` / ``plot`` / ``html`` (what a run
writes). ``scenesit.pipeline.populate_room`` chains them.
"""
from scenesit.populate.controller import HoldPoseController
from scenesit.populate.controller import PersonController
from scenesit.populate.controller import SupportsWaiting
from scenesit.populate.controller import controller_names
from scenesit.populate.controller import make_controller
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.freespace import GridParams
from scenesit.populate.freespace import free_space
from scenesit.populate.planner import Route
from scenesit.populate.planner import route
from scenesit.populate.report import PersonReport
from scenesit.populate.report import PopulateReport
from scenesit.populate.room import RoomPlan
from scenesit.populate.room import plan_room
from scenesit.populate.room import populate_model
from scenesit.populate.seating import assign
from scenesit.populate.seating import front_point
from scenesit.populate.simulate import Person
from scenesit.populate.simulate import SimParams
from scenesit.populate.simulate import SimResult
from scenesit.populate.simulate import simulate
from scenesit.populate.success import SitDetector
from scenesit.populate.success import SuccessParams
from scenesit.populate.success import on_seat
from scenesit.populate.success import sit_success

__all__ = [
    "FreeSpace",
    "GridParams",
    "HoldPoseController",
    "Person",
    "PersonController",
    "PersonReport",
    "PopulateReport",
    "RoomPlan",
    "Route",
    "SimParams",
    "SimResult",
    "SitDetector",
    "SuccessParams",
    "SupportsWaiting",
    "assign",
    "controller_names",
    "free_space",
    "front_point",
    "make_controller",
    "on_seat",
    "plan_room",
    "populate_model",
    "route",
    "simulate",
    "sit_success",
]
