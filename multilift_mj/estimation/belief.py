"""What the controllers believe of the payload and the cables (issue 29, `[model_error]`).

The plant (MuJoCo's bodies, the cables' force hook) is built from the scenario's truth;
every controller from `controller_belief(sc)`:

* the top layer's PID (`control.payload.PayloadController`): the believed mass and
  principal inertia (its force command m̂ (a_cmd − g), its moment command Ĵ α_cmd);
* the allocation (both designs), the anchored formation (`control.formation.cable_geometry`),
  li2014's measured formation and the `team` filter: the attachment points relative to
  the believed CG, and the believed cable length and stiffness.

The CG offset c (`model_error.payload_cg_offset_m`, body FRD, m) is where the controllers
believe the CG to lie relative to the plant's: the attachments they use are g_i − c. The
state they read stays the plant CG's (the payload's GPS/INS at the true CG, or the truth),
so a CG error is a wrong lever arm of every cable force about the point they control:
the moment delivered about the true CG is the commanded one plus c × F.

Default: every belief equal to the plant's (the arrays returned are the plant's own, so
a run is bit-identical to one without `[model_error]`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Belief:
    """The controllers' model of the payload and cables."""

    mass_kg: float
    #: Principal inertia about the believed CG, FRD, kg m² (3,).
    inertia_kgm2: np.ndarray
    #: Attachment points from the believed CG, FRD, m (N, 3).
    attachments: np.ndarray
    #: Unstretched cable length, m.
    cable_length_m: float
    #: Cable stiffness, N/m.
    stiffness_n_per_m: float


def believed_mass(sc) -> float:
    """The payload mass the controllers start from (`model_error.payload_mass_factor` × the plant's)."""
    f = sc.model_error.payload_mass_factor
    return sc.payload.mass_kg if f == 1.0 else f * sc.payload.mass_kg


def believed_inertia(sc) -> np.ndarray:
    """(3,) the principal inertia the top layer believes: the plant's × `payload_inertia_factor`
    × `payload_inertia_axis_factors` (per axis x, y, z FRD)."""
    me, J = sc.model_error, np.asarray(sc.payload.inertia(), dtype=float)
    if me.payload_inertia_factor == 1.0 and tuple(me.payload_inertia_axis_factors) == (1.0, 1.0, 1.0):
        return J
    return J * me.payload_inertia_factor * np.asarray(me.payload_inertia_axis_factors, dtype=float)


def believed_attachments(sc, plant_attachments: np.ndarray) -> np.ndarray:
    """(N, 3) the attachments from the believed CG: g_i − c (c = `payload_cg_offset_m`)."""
    c = np.asarray(sc.model_error.payload_cg_offset_m, dtype=float)
    if not c.any():
        return plant_attachments
    return np.ascontiguousarray(plant_attachments - c)


def believed_cable(sc) -> tuple[float, float]:
    """(length m, stiffness N/m) of the cables the controllers believe."""
    me = sc.model_error
    L, k = sc.cable.length_m, sc.cable.stiffness_n_per_m()
    return (L if me.cable_length_factor == 1.0 else L * me.cable_length_factor,
            k if me.cable_stiffness_factor == 1.0 else k * me.cable_stiffness_factor)  # fmt: skip


def controller_belief(sc, plant_attachments: np.ndarray | None = None) -> Belief:
    """The controllers' `Belief` of a scenario (plant_attachments: the layout's, default
    `sc.formation_layout().attachments`)."""
    g = sc.formation_layout().attachments if plant_attachments is None else plant_attachments
    L, k = believed_cable(sc)
    return Belief(believed_mass(sc), believed_inertia(sc), believed_attachments(sc, g), L, k)


def geometry_belief_differs(sc) -> bool:
    """Whether the controllers' cable geometry (attachments, length, stiffness) differs from
    the plant's: the run then starts from the plant's equilibrium, not the believed one."""
    me = sc.model_error
    return any(me.payload_cg_offset_m) or me.cable_length_factor != 1.0 or me.cable_stiffness_factor != 1.0


def belief_summary(sc) -> dict:
    """The plant's and the believed numbers of each belief that differs (the CG, inertia,
    cable length and stiffness; the mass is `mass.mass_summary`'s), for summary.json."""
    me, out = sc.model_error, {}
    if any(me.payload_cg_offset_m):
        out["believed_cg_offset_m"] = [float(x) for x in me.payload_cg_offset_m]
    if me.payload_inertia_factor != 1.0 or tuple(me.payload_inertia_axis_factors) != (1.0, 1.0, 1.0):
        out["plant_inertia_kgm2"] = [float(x) for x in sc.payload.inertia()]
        out["believed_inertia_kgm2"] = [float(x) for x in believed_inertia(sc)]
    L, k = believed_cable(sc)
    if me.cable_length_factor != 1.0:
        out["plant_cable_length_m"], out["believed_cable_length_m"] = float(sc.cable.length_m), float(L)
    if me.cable_stiffness_factor != 1.0:
        out["plant_cable_stiffness_n_per_m"], out["believed_cable_stiffness_n_per_m"] = float(sc.cable.stiffness_n_per_m()), float(k)
    return out
