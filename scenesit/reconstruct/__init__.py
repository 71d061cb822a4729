"""reconstruct stage: load a scan, align it to gravity (Z up, floor z = 0, metres), clean, mesh."""
from scenesit.reconstruct.cleanup import CleanParams
from scenesit.reconstruct.cleanup import clean_scan
from scenesit.reconstruct.gravity import GravityParams
from scenesit.reconstruct.gravity import to_world
from scenesit.reconstruct.load import KNOWN_SUFFIXES
from scenesit.reconstruct.load import load_scan
from scenesit.reconstruct.mesh import MeshParams
from scenesit.reconstruct.mesh import cleanup_mesh
from scenesit.reconstruct.mesh import mesh_scan
from scenesit.reconstruct.pipeline import prepare
from scenesit.reconstruct.pipeline import reconstruct
from scenesit.reconstruct.pipeline import write_mesh
from scenesit.reconstruct.rgbd import Intrinsics
from scenesit.reconstruct.rgbd import RGBDInput
from scenesit.reconstruct.rgbd import load_rgbd
from scenesit.reconstruct.types import RoomMesh
from scenesit.reconstruct.types import Scan
from scenesit.reconstruct.types import WorldScan

__all__ = [
    "CleanParams",
    "GravityParams",
    "Intrinsics",
    "KNOWN_SUFFIXES",
    "MeshParams",
    "RGBDInput",
    "RoomMesh",
    "Scan",
    "WorldScan",
    "clean_scan",
    "cleanup_mesh",
    "load_rgbd",
    "load_scan",
    "mesh_scan",
    "prepare",
    "reconstruct",
    "to_world",
    "write_mesh",
]
