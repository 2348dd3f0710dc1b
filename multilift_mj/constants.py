"""Physical constants and fixed parameters, each with its source.

"SPEC" refers to the project specification (shared/SPEC.md), which in turn takes
its numbers from the source study of object-based task-level control of
multi-helicopter slung-load transport. Values marked *estimate* were not
tabulated in the source and are engineering estimates of this project.
"""

from __future__ import annotations

import numpy as np

#: Gravitational acceleration, m/s² (SPEC §2.4; standard value used by the source study).
GRAVITY = 9.81
#: Air density, kg/m³ (SPEC §2.4; ISA sea level).
AIR_DENSITY = 1.225

# --- Payload: CONEX container (SPEC §2.1) -----------------------------------------
#: Box dimensions x (length), y, z in metres (SPEC §2.1).
CONTAINER_SIZE_M = np.array([2.57, 1.88, 1.88])
#: Aerodynamic reference area, m² (SPEC §2.1: 1.88 m × 1.88 m).
CONTAINER_REF_AREA_M2 = 3.5344
#: Aerodynamic reference length, m (SPEC §2.1).
CONTAINER_REF_LENGTH_M = 1.88

# --- Payload: 20 ft ISO container (issue 22) --------------------------------------
#: Box dimensions x (length), y, z in metres: ISO 668 series 1, type 1C (20 ft),
#: 6058 × 2438 × 2591 mm external.
ISO20_SIZE_M = np.array([6.058, 2.438, 2.591])
#: Inset of the lifting points from the top-face edges, m: the centres of the top
#: apertures of the ISO 1161 corner fittings lie about 0.1 m in from the container's
#: sides and ends — *estimate* (rounded from the fitting drawing).
ISO20_CORNER_INSET_M = 0.1
#: Box size of each payload kind (`payload.kind`).
CONTAINER_SIZES_M = {"conex": CONTAINER_SIZE_M, "iso20": ISO20_SIZE_M}

#: Attachment points g_i in the payload body frame (FRD), metres (SPEC §2.1 table).
ATTACHMENTS_6 = np.array(
    [
        [-0.4654, -0.4654, -0.94],
        [-0.4654, 0.4654, -0.94],
        [0.4654, 0.4654, -0.94],
        [0.4654, -0.4654, -0.94],
        [0.0, 0.6582, -0.94],
        [0.0, -0.6582, -0.94],
    ]
)

# --- Helicopter: Kaman K-MAX-like (SPEC §2.3) -------------------------------------
#: Helicopter mass, kg (SPEC §2.3).
HELI_MASS_KG = 2720.6
#: Maximum cable tension = external load capacity 2722 kg × g, N (SPEC §2.3).
CABLE_TENSION_MAX_N = 26703.0
#: Equivalent flat-plate drag area, m² — *estimate* (not tabulated in the source; SPEC §2.3).
HELI_FLAT_PLATE_AREA_M2 = 1.9
#: Rotor diameter, fuselage length, height, m — visuals only (SPEC §2.3).
HELI_ROTOR_DIAMETER_M = 8.4
HELI_LENGTH_M = 15.8
HELI_HEIGHT_M = 4.14
#: Command filters (closed inner loops), SPEC §2.3.
ATTITUDE_FILTER_OMEGA = 4.0  # rad/s, roll and pitch
YAW_FILTER_OMEGA = 1.0  # rad/s
FILTER_ZETA = 0.9
THRUST_TIME_CONSTANT_S = 0.25
#: The li2014 gain rule's two factors (a design choice, not a source value; the reasons and
#: the measurements behind them: control/li2014_design.py): helicopter crossover = filter
#: bandwidth / bottom, payload crossover = helicopter crossover / top.
LI2014_BOTTOM_SEPARATION = 3.0
LI2014_TOP_SEPARATION = 1.25
#: Command noise standard deviations (SPEC §2.3).
NOISE_ANGLE_STD_RAD = np.deg2rad(5.0)
NOISE_THRUST_STD_N = 2668.9

#: Minimum helicopter separation, m (SPEC §3.2).
MIN_SEPARATION_M = 26.0


def box_inertia(mass_kg: float, size_m: np.ndarray = CONTAINER_SIZE_M) -> np.ndarray:
    """Principal inertia (Jx, Jy, Jz) of a uniform box, kg·m² (SPEC §2.1).

    For 2000 kg this gives 1178.1 / 1689.9 / 1689.9, the source study's values.
    """
    a, b, c = np.asarray(size_m, dtype=float)
    return mass_kg / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
