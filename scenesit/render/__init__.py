"""render stage: offscreen moderngl rendering of MuJoCo models, cameras, mp4 / PNG outputs.

Heavy dependencies (moderngl, imageio-ffmpeg, PIL) load only when a renderer or writer is used.
"""
from scenesit.render.camera import CAMERA_MODES
from scenesit.render.camera import Camera
from scenesit.render.camera import camera_path
from scenesit.render.camera import frame_action
from scenesit.render.context import create_context
from scenesit.render.offscreen import RenderParams
from scenesit.render.offscreen import Renderer
from scenesit.render.run import RenderResult
from scenesit.render.run import render_run
from scenesit.render.run import render_video
from scenesit.render.video import probe
from scenesit.render.video import video_writer
from scenesit.render.video import write_png

__all__ = [
    "CAMERA_MODES",
    "Camera",
    "RenderParams",
    "RenderResult",
    "Renderer",
    "camera_path",
    "create_context",
    "frame_action",
    "probe",
    "render_run",
    "render_video",
    "video_writer",
    "write_png",
]
