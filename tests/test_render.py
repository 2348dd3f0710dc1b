"""Offscreen rendering, video writing and the visual scene (render.py, scene.py)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from multilift_mj import names, render, scene
from multilift_mj import storage as io
from multilift_mj.config import load_scenario
from multilift_mj.constants import HELI_MASS_KG
from multilift_mj.geometry import ring_cable_length
from multilift_mj.model import ROTOR_MASS_KG
from multilift_mj.run import Simulation, run_scenario

SMALL = (320, 240)


def _gl_or_skip() -> str:
    try:
        return render.select_gl_backend()
    except render.RenderError as err:
        pytest.skip(f"no offscreen OpenGL backend on this machine: {err}")


def _hover(n: int = 4, **overrides) -> Simulation:
    over = {"helicopters.count": n, "sim.duration_s": 2.0, "noise.enabled": False, "wind.turbulence": False, **overrides}
    return Simulation(load_scenario("hover_mc_cable_angle", over))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A 2 s hover run folder (summary, timeseries, model.xml)."""
    d = tmp_path_factory.mktemp("hover_run")
    sc = load_scenario("hover_mc_cable_angle", {"sim.duration_s": 2.0})
    io.write_run(d, run_scenario(sc))
    return d


def _container_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the CONEX's orange-brown under any lighting (not the yellow helicopters,
    green ground or blue sky): red dominant, green < 0.62 red, blue < 0.4 red."""
    r, g, b = (img[..., k].astype(float) for k in range(3))
    return (r > 60) & (g < 0.62 * r) & (b < 0.4 * r)


# --- scene ---------------------------------------------------------------------------


# 16: its formation layout is an SLSQP solve, ~70 s on 2 shared cores (make test-slow).
@pytest.mark.parametrize("n", [3, 4, 6, pytest.param(16, marks=pytest.mark.slow)])
def test_visuals_add_no_mass_or_contact(n):
    sim = _hover(n)
    m = sim.model
    for i in range(1, n + 1):
        rotor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, names.rotor_body(i))
        heli = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, names.heli_body(i))
        assert m.body_mass[rotor] == pytest.approx(ROTOR_MASS_KG, rel=1e-12, abs=0)
        assert m.body_mass[heli] == pytest.approx(HELI_MASS_KG - ROTOR_MASS_KG, rel=1e-15)
        assert np.sum(m.geom_bodyid == rotor) >= 3  # fuselage, tail, rotor discs, ...
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    for cam in (names.TRACKING_CAMERA, names.OVERVIEW_CAMERA, scene.TOP_CAMERA):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, cam) >= 0


@pytest.mark.parametrize("n", [4, 8])
def test_chase_frames_not_blank_and_container_near_centre(n):
    _gl_or_skip()
    # cables long enough for N helicopters on the 26 m-separation ring at 37° (65 m for
    # N = 8); shorter ones make the allocator flatten the cables to keep them apart
    sim = _hover(n, **{"cable.length_m": ring_cable_length(n, math.radians(37.0), 26.0)})
    q0 = sim.data.qpos.copy()
    frames = render.render_frames(sim.model, np.stack([q0, q0]), names.TRACKING_CAMERA, SMALL)
    assert frames.shape == (2, SMALL[1], SMALL[0], 3) and frames.dtype == np.uint8
    img = frames[0]
    assert img.std() > 15.0, "frame is (nearly) uniform"
    h, w = img.shape[:2]
    centre = _container_mask(img)[int(0.3 * h) : int(0.8 * h), int(0.3 * w) : int(0.7 * w)]
    assert centre.sum() >= 4, "container colour not found near the image centre"
    # helicopters (yellow) in the upper half, sky (blue) at the top
    r, g, b = (img[: h // 2, :, k].astype(float) for k in range(3))
    assert np.sum((r > 120) & (g > 0.65 * r) & (b < 0.4 * r)) >= 10 * n
    assert img[0, :, 2].mean() > img[0, :, 0].mean()


def test_all_cameras_render_something():
    _gl_or_skip()
    sim = _hover(6, **{"trajectory.kind": "transport"})
    q0 = sim.data.qpos[None]
    for cam in (names.TRACKING_CAMERA, names.OVERVIEW_CAMERA, scene.TOP_CAMERA):
        assert render.render_frames(sim.model, q0, cam, SMALL)[0].std() > 5.0, cam


def test_unknown_camera_is_a_clear_error():
    _gl_or_skip()
    sim = _hover()
    with pytest.raises(render.RenderError, match="unknown camera 'nope'.*chase"):
        render.render_frames(sim.model, sim.data.qpos[None], "nope", SMALL)


# --- video ---------------------------------------------------------------------------


def test_video_roundtrip(tmp_path):
    _gl_or_skip()
    sim = _hover()
    q = np.repeat(sim.data.qpos[None], 10, axis=0)
    m = sim.model
    # move the whole formation north 3 m per frame: the tracking camera follows it, the ground moves
    xs = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, names.PAYLOAD_JOINT)]]
    xs += [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, names.heli_slide_joint(i, "x"))] for i in range(1, 5)]
    q[:, xs] += 3.0 * np.arange(10)[:, None]
    frames = render.render_frames(m, q, names.TRACKING_CAMERA, SMALL)
    out = render.write_video(tmp_path / "clip.mp4", frames, fps=10)
    assert out.is_file() and out.stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.mp4"]  # no temp file left
    video = render.read_video(out)
    assert video.shape == (10, SMALL[1], SMALL[0], 3)
    assert np.abs(video[0].astype(float) - video[-1].astype(float)).mean() > 1.0
    # H.264 is lossy, but close to what was rendered
    assert np.abs(video[0].astype(float) - frames[0].astype(float)).mean() < 6.0


def test_render_run_writes_mp4(run_dir, tmp_path):
    _gl_or_skip()
    out = render.render_run(run_dir, output=tmp_path / "v.mp4", size=SMALL, fps=10, speed=1.0, progress=False)
    assert out == tmp_path / "v.mp4"
    video = render.read_video(out)
    assert video.shape == (21, SMALL[1], SMALL[0], 3)  # 2 s at 10 fps, both ends
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]


@pytest.mark.parametrize("size", [(321, 240), (320, 241), (0, 240), (-2, 240)])
def test_odd_or_bad_size_rejected(run_dir, tmp_path, size):
    with pytest.raises(ValueError, match="even"):
        render.render_run(run_dir, output=tmp_path / "v.mp4", size=size, progress=False)
    assert not any(tmp_path.iterdir())


def test_parse_size():
    assert render.parse_size("1280x720") == (1280, 720)
    with pytest.raises(ValueError, match="even"):
        render.parse_size("1279x720")
    with pytest.raises(ValueError, match="1280x720"):
        render.parse_size("big")


def test_not_a_run_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="model.xml"):
        render.render_run(tmp_path, progress=False)


# --- helpers ---------------------------------------------------------------------------


def test_default_speed():
    assert render.default_speed(20.0) == 1.0
    assert render.default_speed(60.0) == 1.0
    assert render.default_speed(120.0) == 2.0
    assert render.default_speed(520.0) == 10.0
    assert render.default_speed(600.0) == 10.0


def test_resample_qpos_interpolates_and_keeps_unit_quaternions():
    sim = _hover()
    m = sim.model
    q0 = sim.data.qpos.copy()
    q1 = q0.copy()
    q1[0] += 2.0
    q1[3:7] = [np.cos(0.5), 0.0, 0.0, np.sin(0.5)]  # payload yawed 1 rad
    t = np.array([0.0, 1.0])
    out = render.resample_qpos(m, t, np.stack([q0, q1]), np.array([-1.0, 0.0, 0.5, 1.0, 2.0]))
    assert out[0] == pytest.approx(q0) and out[-1] == pytest.approx(q1)
    assert out[2, 0] == pytest.approx(q0[0] + 1.0)
    assert np.linalg.norm(out[2, 3:7]) == pytest.approx(1.0)


def test_tension_colours():
    rgba = render.tension_rgba(np.array([0.0, 5000.0, 26703.0, 40000.0]))
    assert rgba.shape == (4, 4)
    assert rgba[0, :3] == pytest.approx(render.SLACK_RGB)  # slack: grey
    assert rgba[2, :3] == pytest.approx(render.CABLE_COLOURS[-1])  # at capacity: red
    assert rgba[3, :3] == pytest.approx(render.CABLE_COLOURS[-1])


def test_no_gl_backend_names_the_packages(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(render, "_probe_backend", lambda backend: "cannot open libEGL.so.1")
    render.select_gl_backend.cache_clear()
    try:
        with pytest.raises(render.RenderError) as err:
            render.select_gl_backend()
    finally:
        render.select_gl_backend.cache_clear()
        monkeypatch.undo()
    msg = str(err.value)
    assert "\n" not in msg
    assert "libegl1" in msg and "libgl1-mesa-dri" in msg and "libosmesa6" in msg
