"""Render a motion to an mp4 (plus a thumbnail and a contact sheet): ``render_run`` for a run
folder (``RUN/scene.xml``, ``RUN/trajectory.npz``, optional ``RUN/seats.json``), and
``render_video`` for a model and frames already in memory.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from scenesit.errors import InputError
from scenesit.render import timeline
from scenesit.render.camera import Camera, camera_path
from scenesit.render.occlusion import furniture_occlusion
from scenesit.render.offscreen import Renderer, RenderParams, check_size
from scenesit.render.video import VideoParams, check_video_size, contact_sheet, video_writer, write_png
from scenesit.schema import Seat, SeatsDocument, Trajectory

SHEET_TILES = 12
"""Frames on a contact sheet (4 columns x 3 rows)."""


@dataclass
class RenderResult:
    """What a render wrote and how fast it went.

    Attributes:
        video: the mp4 file.
        thumbnail: the thumbnail PNG (the last frame), or None.
        contact_sheet: the contact sheet PNG, or None.
        frames: number of video frames.
        size: (width, height) in pixels.
        fps: video frames per second.
        wall_s: seconds spent rendering and encoding (after set-up).
        render_fps: frames / wall_s.
    """

    video: Path
    thumbnail: Path | None
    contact_sheet: Path | None
    frames: int
    size: tuple[int, int]
    fps: float
    wall_s: float
    render_fps: float


def default_stills(video: str | os.PathLike) -> tuple[Path, Path]:
    """Thumbnail and contact-sheet paths beside a video: ``NAME.png`` and ``NAME_sheet.png``."""
    video = Path(video)
    return video.with_suffix(".png"), video.with_name(video.stem + "_sheet.png")


def load_run(run: str | os.PathLike) -> tuple[Path, mujoco.MjModel, Trajectory, list[Seat]]:
    """Read a run folder: (scene.xml path, model, trajectory, seats).

    Raises:
        InputError: missing folder or files, a scene MuJoCo cannot load, a bad trajectory.
    """
    run = Path(run)
    scene = run / "scene.xml"
    if not run.is_dir():
        raise InputError(f"run folder not found: {run}")
    if not scene.is_file():
        raise InputError(f"{run} has no scene.xml: not a run folder")
    try:
        model = mujoco.MjModel.from_xml_path(str(scene))
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{scene} does not load in MuJoCo: {first}") from exc
    traj = Trajectory.load(run / "trajectory.npz")
    seats_file = run / "seats.json"
    seats = SeatsDocument.load(seats_file).seats if seats_file.is_file() else []
    return scene, model, traj, seats


def render_run(run: str | os.PathLike, out: str | os.PathLike, *, camera: str = "auto",
               size: tuple[int, int] = (640, 480), fps: float = 30.0, eye=None, target=None,
               thumbnail: str | os.PathLike | None = None, sheet: str | os.PathLike | None = None,
               stills: bool = True, progress: bool = True, backend: str | None = None) -> RenderResult:
    """Render a run folder to an mp4.

    Args:
        run: the run folder.
        out: the mp4 to write.
        camera: ``auto``, ``fixed``, ``orbit`` or ``follow`` (see ``camera.camera_path``).
        size: (width, height) in pixels, even.
        fps: video frames per second; the trajectory is resampled by time.
        eye, target: (3,) world frame, metres: override the framed camera.
        thumbnail, sheet: still paths; default beside the video (``default_stills``).
        stills: write the thumbnail and contact sheet.
        progress: show a progress bar.
        backend: GL backend (``auto``, ``egl``, ``osmesa``).

    Raises:
        InputError: bad run folder, trajectory not matching the model, bad size or fps.
        BackendError: no headless OpenGL, or ffmpeg failed.
    """
    width, height = check_size(*size)
    check_video_size(width, height)
    scene, model, traj, seats = load_run(run)
    qpos, times = timeline.resample(traj, model, fps)
    extent = timeline.action_extent(model, qpos, seats)
    cameras = camera_path(camera, len(qpos), extent, width / height, fps, eye=eye, target=target,
                          occlusion=furniture_occlusion(model))
    if stills:
        default_thumb, default_sheet = default_stills(out)
        thumbnail, sheet = thumbnail or default_thumb, sheet or default_sheet
    else:
        thumbnail = sheet = None
    return render_video(model, qpos, cameras, out, fps=fps, size=(width, height), model_path=scene,
                        seats=seats, times=times, thumbnail=thumbnail, sheet=sheet,
                        shadow_points=extent.points, progress=progress, backend=backend)


def render_video(model: mujoco.MjModel, qpos: np.ndarray, cameras: list[Camera], out: str | os.PathLike, *,
                 fps: float = 30.0, size: tuple[int, int] = (640, 480), model_path=None,
                 seats: list[Seat] = (), times: np.ndarray | None = None, thumbnail=None, sheet=None,
                 shadow_points: np.ndarray | None = None, progress: bool = True,
                 params: RenderParams = RenderParams(), video: VideoParams = VideoParams(),
                 backend: str | None = None) -> RenderResult:
    """Render (F, nq) qpos frames through F cameras to an mp4, one video frame each.

    Args:
        model: the model.
        qpos: (F, nq) float64 frames.
        cameras: F cameras (or one, used for every frame).
        out: the mp4 to write (atomically: nothing is left on failure).
        fps: video frames per second.
        size: (width, height) in pixels, even.
        model_path: the model's MJCF file (for mesh vertex colours).
        seats: seats to mark.
        times: (F,) seconds, for the contact sheet's labels (default k / fps).
        thumbnail, sheet: PNG paths for the last frame and the contact sheet, or None.
        shadow_points: (k, 3) world points the shadows must cover (e.g. the pelvis tracks).
        progress: show a progress bar.
        params, video: renderer and encoder settings.
        backend: GL backend.
    """
    width, height = check_size(*size)
    check_video_size(width, height)
    qpos = np.asarray(qpos, np.float64).reshape(len(qpos), -1)
    if qpos.shape[1] != model.nq:
        raise InputError(f"qpos frames have {qpos.shape[1]} values but the model has nq = {model.nq}")
    if len(cameras) == 1:
        cameras = list(cameras) * len(qpos)
    if len(cameras) != len(qpos):
        raise InputError(f"need one camera per frame: {len(cameras)} cameras for {len(qpos)} frames")
    times = np.arange(len(qpos)) / fps if times is None else np.asarray(times)
    keep = set(np.linspace(0, len(qpos) - 1, min(SHEET_TILES, len(qpos))).round().astype(int).tolist())
    tiles, frame = [], np.empty((height, width, 3), np.uint8)
    with Renderer(model, width, height, model_path=model_path, seats=seats, params=params,
                  backend=backend) as renderer:
        if shadow_points is not None:
            renderer.fit_shadow(shadow_points)
        start = time.perf_counter()
        with video_writer(out, width, height, fps, video) as sink, _progress(progress, len(qpos)) as advance:
            for k, (q, cam) in enumerate(zip(qpos, cameras)):
                renderer.render(q, cam, out=frame)
                sink.write(frame)
                if k in keep:
                    tiles.append((frame.copy(), f"t = {times[k] - times[0]:.1f} s"))
                advance()
        wall = time.perf_counter() - start
    if thumbnail is not None:
        write_png(thumbnail, tiles[-1][0])
    if sheet is not None:
        write_png(sheet, contact_sheet([t for t, _ in tiles], [s for _, s in tiles]))
    return RenderResult(video=Path(out), thumbnail=Path(thumbnail) if thumbnail else None,
                        contact_sheet=Path(sheet) if sheet else None, frames=len(qpos),
                        size=(width, height), fps=float(fps), wall_s=wall, render_fps=len(qpos) / max(wall, 1e-9))


class _progress:
    """A rich progress bar over frames (a no-op when disabled); yields ``advance()``."""

    def __init__(self, enabled: bool, total: int) -> None:
        self._enabled, self._total, self._bar = enabled, total, None

    def __enter__(self):
        if not self._enabled:
            return lambda: None
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self._bar = Progress(TextColumn("rendering"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                             console=Console(stderr=True), transient=True)
        self._bar.start()
        task = self._bar.add_task("render", total=self._total)
        return lambda: self._bar.advance(task)

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.stop()
