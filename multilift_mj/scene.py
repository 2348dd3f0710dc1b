"""Visual-only scene elements: ground, sky, lights, cameras, helicopter shapes, cable looks.

`decorate` is called by `model.build_spec` at the end of the build. Nothing here has
mass or contact (contype = conaffinity = 0, mass 0 on bodies with explicit inertia),
so the compiled physics is the same with or without it; only the picture changes.

Everything is in MuJoCo's z-up world (x North, y West, z Up); the ground is z = 0.

Cameras (names: `names.TRACKING_CAMERA`, `names.OVERVIEW_CAMERA`, and `TOP_CAMERA`
defined here):

* ``chase`` — tracks the payload's centre of mass (mode trackcom: fixed world
  offset, fixed orientation), behind-left of the direction of travel (north), a
  little above, looking slightly down, at a distance that fits the whole formation
  (cables, helicopters, rotor discs) with the horizon in view;
* ``overview`` — fixed in the world beside the flight path, always pointed at the
  payload (mode targetbody): the spectator's view of the whole flight;
* ``top`` — tracks the payload from high above at a steep angle: the formation's
  layout and separations.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from multilift_mj import names
from multilift_mj.config import Scenario
from multilift_mj.constants import HELI_HEIGHT_M, HELI_LENGTH_M, HELI_ROTOR_DIAMETER_M

#: Camera not in `names` (visual only; nothing else refers to it).
TOP_CAMERA = "top"
GROUND_GEOM = "ground"

#: Ground plane half-size, m: 20 km square, so its edge stays near the horizon from anywhere on the 3.2 km transport leg.
GROUND_HALF_SIZE_M = 10000.0
#: One ground texture tile (a checker square pair with edge lines), m. Gives a sense
#: of speed at 15 m/s cruise (one tile per ~3 s) without flicker at 1 km range.
GROUND_TILE_M = 50.0
#: Vertical field of view of all cameras, degrees (MuJoCo's default).
CAMERA_FOVY_DEG = 45.0
#: The overview camera watches from far away with a narrower (telephoto) field of
#: view, chosen per scenario within these bounds (see `overview_camera`).
OVERVIEW_FOVY_RANGE_DEG = (10.0, 45.0)
#: Cable drawing width, m. The physical 6.4–12.8 mm would be sub-pixel at 100 m range.
CABLE_DRAW_WIDTH_M = 0.18
CABLE_RGBA = (0.08, 0.08, 0.08, 1.0)

FUSELAGE_RGBA = (0.95, 0.72, 0.08, 1.0)  # K-MAX-like yellow
TRIM_RGBA = (0.15, 0.15, 0.17, 1.0)
ROTOR_RGBA = (0.12, 0.12, 0.12, 0.35)  # translucent: a spinning rotor is a blur


def _visual_geom(body: mujoco.MjsBody, rgba: tuple[float, ...], material: str = "", **kw) -> mujoco.MjsGeom:
    g = body.add_geom(**kw)
    g.contype = 0
    g.conaffinity = 0
    g.mass = 0.0
    g.density = 0.0
    g.group = 0
    g.rgba = rgba
    if material:
        g.material = material
    return g


def _look_at_quat(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """MuJoCo camera quaternion (w, x, y, z) at `pos` looking at `target`, world up = +z.

    A MuJoCo camera looks along its −z axis with +y up in the image.
    """
    back = np.asarray(pos, float) - np.asarray(target, float)
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([right, up, back]).ravel())
    return quat


def formation_extent(sc: Scenario) -> tuple[float, float]:
    """(height above the payload, horizontal radius), m, that the formation occupies.

    Cable length and angle set where the helicopters are; the margins hold the rotor
    discs and fuselages.
    """
    L, angles = sc.cable.length_m, sc.formation_layout().angles_rad  # the layout's steepest and flattest cables
    height = L * math.cos(float(angles.min())) + 1.0 + HELI_HEIGHT_M
    reach = max(0.7, float(np.max(np.hypot(*sc.formation_layout().attachments[:, :2].T))))  # attachment radius
    radius = L * math.sin(float(angles.max())) + reach + HELI_LENGTH_M / 2
    return height, radius


def chase_camera_pose(sc: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Offset from the payload (MuJoCo world, m) and quaternion of the chase camera.

    Aims at a point a quarter of the formation height above the payload, so the
    container sits just below the image centre and the helicopters fit in the upper
    part of a 45° field of view (±19° used); the camera looks 8° down, so the
    horizon is in view 8° above the image centre.
    """
    height, radius = formation_extent(sc)
    half = math.radians(CAMERA_FOVY_DEG / 2) - math.radians(3.5)  # margin to the frame edge
    aim = np.array([0.0, 0.0, 0.25 * height])
    dist = max(0.75 * height / math.tan(half), radius / math.tan(half) * 1.1)
    azimuth = math.radians(200.0)  # from the payload: south, a little east (behind-right of a northbound flight)
    elev = math.radians(8.0)
    offset = aim + dist * np.array([math.cos(elev) * math.cos(azimuth), math.cos(elev) * math.sin(azimuth), math.sin(elev)])
    return offset, _look_at_quat(offset, aim)


def _path_box(sc: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Min and max corner (MuJoCo world, m) of the payload's desired path."""
    from multilift_mj import frames
    from multilift_mj.control.trajectory import make_trajectory

    traj = make_trajectory(sc.trajectory)
    horizon = max(float(traj.duration), 1.0)
    pts = np.array([frames.ned_to_mj(traj.sample(t).pos) for t in np.linspace(0.0, horizon, 64)])
    return pts.min(axis=0), pts.max(axis=0)


def overview_camera(sc: Scenario) -> tuple[np.ndarray, float]:
    """World position and vertical field of view (deg) of the overview camera.

    East of the middle of the path and raised, a third of the path length off it
    (the formation is then never farther than ~2 km on the 3.2 km transport) and at
    least 3× the formation size from a hover point. The field of view makes the
    formation about a third of the frame height at the mean distance to the path
    (clamped to OVERVIEW_FOVY_RANGE_DEG): telephoto for the transport, wide for a hover.
    """
    lo, hi = _path_box(sc)
    mid = 0.5 * (lo + hi)
    height, radius = formation_extent(sc)
    span = float(np.linalg.norm(hi[:2] - lo[:2]))
    dist = max(3.0 * max(height, radius), 0.35 * span)
    top = hi[2] + height
    # y negative = east in MuJoCo's world (x North, y West).
    pos = np.array([mid[0], mid[1] - dist, max(top, 0.3 * dist)])
    ends = [np.linalg.norm(pos - lo), np.linalg.norm(pos - hi), np.linalg.norm(pos - mid)]
    fovy = math.degrees(2.0 * math.atan(1.5 * height / float(np.mean(ends))))
    lo_f, hi_f = OVERVIEW_FOVY_RANGE_DEG
    return pos, min(max(fovy, lo_f), hi_f)


def decorate(spec: mujoco.MjSpec, sc: Scenario) -> None:
    """Add ground, sky, lights, cameras, helicopter shapes and cable looks to a built spec.

    Works for any N: helicopters are found as ``rotor_i`` bodies, cables as
    ``cable_i`` tendons, i = 1..sc.helicopters.count.
    """
    n = sc.helicopters.count

    # --- sky, ground --------------------------------------------------------------
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.42, 0.62, 0.86],
        rgb2=[0.93, 0.95, 0.98],
        width=128,  # a smooth gradient needs few texels; big textures cost ~20 ms per compile
        height=768,
    )
    spec.add_texture(
        name="ground_grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        mark=mujoco.mjtMark.mjMARK_EDGE,
        rgb1=[0.36, 0.45, 0.30],
        rgb2=[0.40, 0.50, 0.33],
        markrgb=[0.78, 0.80, 0.72],
        width=256,
        height=256,
    )
    ground_mat = spec.add_material(name="ground", texrepeat=[1.0 / GROUND_TILE_M, 1.0 / GROUND_TILE_M], texuniform=True, reflectance=0.0)
    ground_mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "ground_grid"
    _visual_geom(
        spec.worldbody,
        (1.0, 1.0, 1.0, 1.0),
        material="ground",
        name=GROUND_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[GROUND_HALF_SIZE_M, GROUND_HALF_SIZE_M, GROUND_TILE_M],
    )

    # --- light, visual settings -----------------------------------------------------
    spec.worldbody.add_light(
        name="sun",
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        dir=[-0.35, 0.25, -0.9],
        diffuse=[0.75, 0.75, 0.72],
        specular=[0.2, 0.2, 0.2],
        castshadow=False,  # a 10 km shadow map costs llvmpipe more than it shows
    )
    vis = spec.visual
    vis.headlight.ambient = [0.35, 0.35, 0.35]
    vis.headlight.diffuse = [0.35, 0.35, 0.35]
    vis.headlight.specular = [0.05, 0.05, 0.05]
    # Clip planes are in units of the model extent: 100 m → 0.5 m near, 30 km far
    # (beyond the far edge of the ground from anywhere on the transport path).
    spec.stat.extent = 100.0
    vis.map.znear = 0.005
    vis.map.zfar = 300.0
    vis.map.haze = 0.3
    vis.rgba.haze = [0.85, 0.89, 0.94, 1.0]
    vis.global_.fovy = CAMERA_FOVY_DEG
    vis.quality.offsamples = 4

    # --- container ----------------------------------------------------------------
    spec.add_material(name="conex", specular=0.25, shininess=0.3, reflectance=0.0)
    box = spec.geom(names.PAYLOAD_GEOM)
    if box is not None:
        box.material = "conex"

    # --- helicopters: fuselage, tail, skids, intermeshing rotor discs -----------------
    # On the rotor bodies, which carry the attitude (FLU at zero angles: x forward).
    spec.add_material(name="fuselage", specular=0.4, shininess=0.5)
    Lh = HELI_LENGTH_M
    r_rotor = HELI_ROTOR_DIAMETER_M / 2
    z_skid, z_hub = -1.35, HELI_HEIGHT_M - 1.35  # 4.14 m tall overall
    for i in range(1, n + 1):
        rotor = spec.body(names.rotor_body(i))
        _visual_geom(rotor, FUSELAGE_RGBA, "fuselage", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, pos=[0.22 * Lh, 0, 0.1], size=[0.17 * Lh, 0.7, 1.2])
        _visual_geom(rotor, FUSELAGE_RGBA, "fuselage", type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.0, 0, 0.6, -0.55 * Lh, 0, 1.0], size=[0.4, 0, 0])
        _visual_geom(rotor, FUSELAGE_RGBA, "fuselage", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[-0.55 * Lh, 0, 1.8], size=[0.7, 0.05, 1.0])
        _visual_geom(rotor, TRIM_RGBA, type=mujoco.mjtGeom.mjGEOM_BOX, pos=[-0.5 * Lh, 0, 1.0], size=[0.15, 1.4, 0.04])
        _visual_geom(rotor, TRIM_RGBA, type=mujoco.mjtGeom.mjGEOM_CYLINDER, fromto=[0.1 * Lh, 0, 1.0, 0.1 * Lh, 0, z_hub], size=[0.25, 0, 0])
        for side in (-1.0, 1.0):
            _visual_geom(rotor, TRIM_RGBA, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[-0.08 * Lh, side * 1.1, z_skid, 0.3 * Lh, side * 1.1, z_skid], size=[0.08, 0, 0])
            # K-MAX: two intermeshing rotors on masts splayed ±12° sideways.
            tilt = math.radians(12.0) * side
            _visual_geom(
                rotor,
                ROTOR_RGBA,
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                pos=[0.1 * Lh, side * 0.35, z_hub],
                quat=[math.cos(tilt / 2), -math.sin(tilt / 2), 0.0, 0.0],
                size=[r_rotor, 0.04, 0],
            )

    # --- cables -------------------------------------------------------------------
    for i in range(1, n + 1):
        ten = spec.tendon(names.cable_tendon(i))
        if ten is not None:
            ten.width = CABLE_DRAW_WIDTH_M
            ten.rgba = CABLE_RGBA

    # --- cameras ------------------------------------------------------------------
    payload = spec.body(names.PAYLOAD_BODY)
    offset, quat = chase_camera_pose(sc)
    payload.add_camera(name=names.TRACKING_CAMERA, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, pos=offset, quat=quat, fovy=CAMERA_FOVY_DEG)
    height, radius = formation_extent(sc)
    top_off = np.array([-0.35 * radius, 0.0, 0.5 * height + 3.2 * radius])
    payload.add_camera(
        name=TOP_CAMERA, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, pos=top_off, quat=_look_at_quat(top_off, [0.0, 0.0, 0.5 * height]), fovy=CAMERA_FOVY_DEG
    )
    ov_pos, ov_fovy = overview_camera(sc)
    spec.worldbody.add_camera(
        name=names.OVERVIEW_CAMERA,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY,
        targetbody=names.PAYLOAD_BODY,
        pos=ov_pos,
        fovy=ov_fovy,
    )
