"""Ground contact (issue 30): the physical ground plane of `[ground]` and the contact
force the ground phases read.

`add_ground(spec, sc)` is called by `model.build_spec` only when ``ground.enabled``: it
turns MuJoCo's contact on and adds an invisible plane (group 3) that collides with the
container's box and nothing else (plane: contype 0, conaffinity 1; box: contype 1,
conaffinity 0; every other geom stays 0/0). The parameters and their sources are in
`multilift_mj.ground`. Without `[ground]` nothing here runs: the contact-free model of
every other scenario is unchanged.

The ground phases read the contact normal force from MuJoCo's touch sensor on a zone
around the container (`contact_force`: a number in ``d.sensordata``, which the compiled
step reads too; the constraint arrays move in MuJoCo's arena from step to step).
`contact_normal_force` sums it independently from the contact rows of MjData's constraint
arrays (pyramidal cones: a contact's normal force is the sum of its pyramid-edge forces;
elliptic: its first row): the tests hold the two to round-off.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from multilift_mj import names
from multilift_mj.ground import slope_normal_mj
from multilift_mj.jit import njit

#: The physical plane's geom name, and its half size (a plane of size 0 is infinite).
CONTACT_GEOM = "ground_contact"
#: The touch sensor's zone (a site on the container) and the sensor: the contact normal force.
TOUCH_SITE, TOUCH_SENSOR = "ground_touch_zone", "ground_touch"
#: mjtConstraint codes (mujoco/mjmodel.h).
CNSTR_CONTACT_PYRAMIDAL = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_PYRAMIDAL)
CNSTR_CONTACT_ELLIPTIC = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_ELLIPTIC)


def _quat_from_normal(n: tuple[float, float, float]) -> list[float]:
    """Quaternion (w, x, y, z) turning +z onto the unit vector n."""
    z = np.array([0.0, 0.0, 1.0])
    nv = np.asarray(n, float)
    axis = np.cross(z, nv)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return [1.0, 0.0, 0.0, 0.0]
    ang = math.atan2(s, float(z @ nv))
    axis /= s
    return [math.cos(ang / 2), *(math.sin(ang / 2) * axis)]


def add_ground(spec: mujoco.MjSpec, sc) -> None:
    """Contact on, the physical ground plane through the world origin, the payload box colliding with it."""
    g = sc.ground
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    plane = spec.worldbody.add_geom(name=CONTACT_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0])
    plane.quat = _quat_from_normal(slope_normal_mj(g))
    plane.contype, plane.conaffinity = 0, 1
    plane.group, plane.rgba = 3, [0.3, 0.3, 0.3, 0.0]  # invisible: the scene draws the ground
    box = spec.geom(names.PAYLOAD_GEOM)
    box.contype, box.conaffinity = 1, 0
    # MuJoCo's touch sensor on a box zone around the container (1.5× its half sizes): every
    # container-ground contact point lies inside it, so it reads their total normal force.
    zone = spec.body(names.PAYLOAD_BODY).add_site(name=TOUCH_SITE, type=mujoco.mjtGeom.mjGEOM_BOX,
                                                 size=[1.5 * float(x) for x in box.size], group=5)
    zone.rgba = [0.0, 0.0, 0.0, 0.0]
    spec.add_sensor(name=TOUCH_SENSOR, type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=TOUCH_SITE)
    for geom in (plane, box):
        geom.condim = 3
        geom.friction = [g.friction, 0.0, 0.0]
        geom.solref = [g.timeconst(sc.sim.physics_dt_s), g.solref_dampratio]
        geom.solimp = list(g.solimp)
        geom.margin = g.margin_m


@njit
def contact_normal_force(efc_type: np.ndarray, efc_force: np.ndarray, contact_efc_address: np.ndarray, ncon: int) -> float:
    """Total normal force of the active contacts, N (≥ 0): every contact here is
    container–ground. Arrays: MjData.efc_type, efc_force, contact.efc_address, and d.ncon."""
    total = 0.0
    for c in range(ncon):
        adr = contact_efc_address[c]
        if adr < 0:
            continue
        if efc_type[adr] == CNSTR_CONTACT_ELLIPTIC:
            total += efc_force[adr]
        else:  # pyramidal, condim 3: four edges
            for j in range(4):
                total += efc_force[adr + j]
    return total


def touch_address(m: mujoco.MjModel) -> int:
    """Index in ``d.sensordata`` of the ground touch sensor (−1: no ground in this model)."""
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, TOUCH_SENSOR)
    return int(m.sensor_adr[sid]) if sid >= 0 else -1


def contact_force(d: mujoco.MjData, m: mujoco.MjModel) -> float:
    """The container's contact normal force, N, by the touch sensor (after mj_step / mj_forward)."""
    return float(d.sensordata[touch_address(m)])


def normal_force(d: mujoco.MjData) -> float:
    """`contact_normal_force` of an MjData (after mj_forward / mj_step1 + the constraint solve)."""
    return contact_normal_force(d.efc_type, d.efc_force, d.contact.efc_address, int(d.ncon))
