"""The renderer puts objects where a pinhole projection says, agrees with MuJoCo's renderer."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.render import Camera, Renderer
from scenesit.render.offscreen import RenderParams

W, H, FOVY = 320, 240, 40.0
BACKGROUND = np.round(np.array(RenderParams().background) * 255)
# Looking along +Y from 5 m in front of the box centre (0, 0, 1): image right is +X, up is +Z.
CAMERA = Camera(eye=(0.0, -5.0, 1.0), target=(0.0, 0.0, 1.0), fovy=FOVY)


def _red(image: np.ndarray) -> np.ndarray:
    """Pixels where red dominates (lit or in shade)."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return (r > 40) & (r > 2 * g + 20) & (r > 2 * b + 20)


def _pinhole_bbox(center: np.ndarray, half: float) -> tuple[float, float, float, float]:
    """Pixel bounds (u0, u1, v0, v1) of a cube's corners seen by CAMERA (independent formula)."""
    f = (H / 2) / math.tan(math.radians(FOVY) / 2)
    corners = center + half * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    depth = corners[:, 1] + 5.0
    u = W / 2 + f * corners[:, 0] / depth
    v = H / 2 - f * (corners[:, 2] - 1.0) / depth
    return u.min(), u.max(), v.min(), v.max()


def _mask_bbox(mask: np.ndarray) -> tuple[float, float, float, float]:
    rows, cols = np.nonzero(mask)
    return cols.min(), cols.max() + 1, rows.min(), rows.max() + 1


@pytest.fixture
def box_renderer(red_box_model):
    with Renderer(red_box_model, W, H) as r:
        yield red_box_model, r


@pytest.mark.parametrize("x", [0.0, 1.0, -0.6])
def test_box_pixels_where_the_projection_says(box_renderer, x):
    model, r = box_renderer
    q = model.qpos0.copy()
    q[0] = x
    image = r.render(q, CAMERA)
    assert image.shape == (H, W, 3) and image.dtype == np.uint8
    mask = _red(image)
    want = _pinhole_bbox(np.array([x, 0.0, 1.0]), 0.2)
    got = _mask_bbox(mask)
    assert np.allclose(got, want, atol=1.5), (got, want)
    # Everything off the box is the background colour.
    outside = np.ones_like(mask)
    u0, u1, v0, v1 = (int(round(v)) for v in want)
    outside[max(v0 - 2, 0):v1 + 2, max(u0 - 2, 0):u1 + 2] = False
    assert np.abs(image[outside].astype(int) - BACKGROUND).max() <= 1


def test_out_array_and_mjdata_input(box_renderer):
    model, r = box_renderer
    data = mujoco.MjData(model)
    data.qpos[0] = 1.0
    mujoco.mj_forward(model, data)
    out = np.zeros((H, W, 3), np.uint8)
    assert r.render(data, CAMERA, out=out) is out
    assert np.array_equal(out, r.render(data.qpos.copy(), CAMERA))
    with pytest.raises(InputError, match=r"\(240, 320, 3\) uint8"):
        r.render(data, CAMERA, out=np.zeros((H, W, 4), np.uint8))


def test_wrong_qpos_length_is_one_line_error(box_renderer):
    model, r = box_renderer
    with pytest.raises(InputError, match=f"nq = {model.nq}"):
        r.render(np.zeros(model.nq + 3), CAMERA)


@pytest.mark.parametrize("size", [(0, 480), (640, 0), (-2, 10)])
def test_size_zero_rejected(red_box_model, size):
    with pytest.raises(InputError, match="1-8192 pixels"):
        Renderer(red_box_model, *size)


def test_matches_mujoco_renderer_silhouette(person_model):
    """The person's red pixels overlap MuJoCo's own renderer's from the same camera."""
    model = person_model
    model.vis.global_.fovy = FOVY
    data = mujoco.MjData(model)
    data.qpos[:3] = (0.3, 0.2, 1.0)
    mujoco.mj_forward(model, data)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (0.0, 0.0, 1.0)
    cam.distance, cam.azimuth, cam.elevation = 5.0, 90.0, 0.0  # from -Y looking along +Y
    with mujoco.Renderer(model, H, W) as mj:
        mj.update_scene(data, camera=cam)
        theirs = _red(mj.render())
    with Renderer(model, W, H) as r:
        ours = _red(r.render(data, CAMERA))
    iou = (ours & theirs).sum() / (ours | theirs).sum()
    assert theirs.sum() > 500 and iou > 0.9, iou


def test_seat_marker_and_shadow(person_model):
    """The seat disc is drawn on the seat; the person casts a shadow on the floor."""
    from scenesit.schema import Seat

    seat = Seat(id=0, object_id=0, kind="chair", center=[1.5, 1.0, 0.45], forward=[-1, 0, 0],
                size=[0.44, 0.44], height=0.45, has_backrest=False)
    top = Camera(eye=(1.5, 1.0, 4.0), target=(1.5, 1.0, 0.0), up=(0, 1, 0), fovy=30)
    with Renderer(person_model, W, H, seats=[seat]) as r:
        image = r.render(person_model.qpos0, top).astype(int)
        green = (image[..., 1] > image[..., 0] + 60) & (image[..., 1] > image[..., 2] + 60)
        rows, cols = np.nonzero(green)
        assert green.sum() > 100
        assert abs(cols.mean() - W / 2) < 6 and abs(rows.mean() - H / 2) < 6
        # Floor under the light's path from the person is darker than open floor far away.
        lit, shadowed = _floor_brightness(r, person_model)
        assert shadowed < 0.8 * lit


def _floor_brightness(r: Renderer, model) -> tuple[float, float]:
    """Mean brightness of open floor vs. the floor where the person's shadow falls."""
    light = np.asarray(r.params.light_dir) / np.linalg.norm(r.params.light_dir)
    shadow_at = np.array([0.0, 0.0, 1.0]) + light * (1.0 / -light[2])  # where the ray from the torso lands
    cam = Camera(eye=(shadow_at[0], shadow_at[1], 6.0), target=(shadow_at[0], shadow_at[1], 0.0),
                 up=(0, 1, 0), fovy=20)
    image = r.render(model.qpos0, cam).astype(float).mean(axis=2)
    f = (H / 2) / math.tan(math.radians(10))
    # The shadow point is the image centre; open floor 1.2 m towards the light (-light) is lit.
    back = -light[:2] / np.linalg.norm(light[:2]) * 1.2
    u, v = int(W / 2 + f * back[0] / 6.0), int(H / 2 - f * back[1] / 6.0)
    return image[v - 3:v + 3, u - 3:u + 3].mean(), image[H // 2 - 3:H // 2 + 3, W // 2 - 3:W // 2 + 3].mean()


def test_msaa_keeps_the_geometry(red_box_model):
    with Renderer(red_box_model, W, H, params=RenderParams(samples=4)) as r:
        image = r.render(red_box_model.qpos0, CAMERA)
    assert np.allclose(_mask_bbox(_red(image)), _pinhole_bbox(np.array([0.0, 0.0, 1.0]), 0.2), atol=1.5)
    assert np.abs(image[5, 5].astype(int) - BACKGROUND).max() <= 1


def test_walls_between_camera_and_room_are_cut_away(person_model):
    """wall_0 stands at y = 4: seen from outside (y = 8) it is cut and the person shows
    against the background; from inside (y = -5) it stays, behind the person."""
    with Renderer(person_model, W, H) as r:
        outside = r.render(person_model.qpos0, Camera(eye=(0.0, 8.0, 1.5), target=(0.0, 0.0, 1.0), fovy=FOVY))
        inside = r.render(person_model.qpos0, CAMERA)
    rows, cols = np.nonzero(_red(outside))
    assert len(rows) > 300
    above_head = outside[max(rows.min() - 10, 0):rows.min() - 1, cols.min():cols.max()]
    assert np.abs(above_head.astype(int) - BACKGROUND).max() <= 1
    # Inside: just above the horizon (image centre row), beside the person, is the wall.
    cols = np.nonzero(_red(inside))[1]
    beside = inside[H // 2 - 20:H // 2 - 5, cols.min() - 30:cols.min() - 15].astype(int)
    assert np.abs(beside - BACKGROUND).min(axis=2).min() > 20
