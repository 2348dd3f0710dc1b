"""Settings of the cable-force allocation (SPEC §3.2): the one place of their defaults,
the reasons for them and their checks.

`AllocatorSettings` holds the defaults (with the reasons in its docstring) and the
checks (:meth:`AllocatorSettings.problem`). The scenario configuration takes its
allocator defaults from this class (``config.ControlConfig``) and validates a
scenario's allocator values with :meth:`AllocatorSettings.scenario_problem`, so a bad
scenario value and a bad direct argument fail the same checks.

Light on purpose (numpy and the constants only; scipy only for the polyhedron check,
on first use): `multilift_mj.config` imports it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

from multilift_mj.constants import CABLE_TENSION_MAX_N, MIN_SEPARATION_M

#: A `multilift_mj.config.Scenario` (not imported: `config` imports this module, and the
#: import graph has no circles, annotation-only imports counted).
Scenario = Any

#: An invalid value: (field or scenario key, value, reason).
Problem = tuple[str, Any, str]


@dataclass(frozen=True)
class AllocatorSettings:
    """Parameters of the cable-force allocation QP (SPEC §3.2).

    Defaults and why:

    - ``tension_min_N = 1000``: > 0 keeps every cable taut with a margin for the
      closed loop; 16 % of the hover tension of the lightest case (2000 kg on four
      cables at 37°: 6.1 kN), 0.1 m of stretch on its softest cable (k = 9651 N/m).
    - ``tension_max_N``: the helicopter's external-load capacity (SPEC §2.3).
    - ``angle_weight = 1000`` (dimensionless, see :mod:`.allocator`): in steady
      hover the fuel term pulls the cables towards the vertical and leaves
      ``tan α_achieved = tan α · w cos²α / (1 + w cos²α)``; w = 1000 gives −0.045° at
      α = 37° (w = 100: −0.44°). A cable 1° off its angle then costs as much as
      raising that cable's squared tension by 30 %.
    - ``azimuth_weight_ratio = 0.1``: relative weight of the horizontal component
      perpendicular to the linearisation azimuth. It vanishes at a fixed point and only
      damps azimuth changes between calls; small, so the iteration converges in a few.
    - ``enforce_separation = True``; ``min_separation_m = 26`` (SPEC §3.2). Either off
      (False or 0) removes the separation rows.
    - ``cable_length_m = 50``, ``cable_stiffness_N_per_m = 38604``: the 4-helicopter
      transport cable (SPEC §2.2: k = E·A/L0, E = 15000 MPa, d = 12.8 mm, L0 = 50 m).
      Simulations pass their own.
    - ``polyhedron_azimuths = 8``, ``polyhedron_ring_polar_deg = (12, 30, 55, 90, 135)``:
      48 facets per cable, see :func:`tension_polyhedron` and :mod:`.allocator`.
    - ``least_squares_regularisation = 1e-8``: ε of the least-squares fallback (forces
      scaled by T_max), just enough to make its Hessian positive definite.
      ``least_squares_eps_abs = 1e-7`` (2.7 mN): that Hessian is singular but for ε, and
      at 1e-9 ProxSuite needed up to 10⁴ iterations (150 ms) or failed; at 1e-7 it
      takes under 40.
    - ``eps_abs = 1e-9``, ``eps_rel = 0``: absolute ProxSuite tolerance on forces
      scaled by T_max, i.e. 2.7e-5 N (qpsolvers' ProxQP default, 1e-3, is far too loose).
    - ``max_iter = 100`` (outer), ``max_iter_in = 100`` (inner, per outer): solves take
      a handful; the caps bound the cost of a pathological call (a retry or fallback
      then runs) at about 10⁴ iterations per solve instead of ProxSuite's 1.5·10⁷.
    - ``unconstrained_shortcut = True``: see :mod:`.allocator`. Off: ProxSuite
      solves every call (same answers to its tolerance, several times slower).
    - ``active_set_shortcut = True``: see :mod:`.allocator` (needs the
      unconstrained shortcut's map). Off: ProxSuite solves every call in which a
      constraint binds (~200 µs instead of a few).
    - ``relinearisation_tol = 1e-3``: the linearisation (azimuths, H, separation
      hyperplanes, the map K) is rebuilt when some cable force of the previous answer
      has moved by more than this fraction of its magnitude since the last rebuild;
      otherwise the last linearisation point (within 0.1 %) is kept. That bounds the
      azimuth lag by 1e-3/sinα rad (0.1° at 37°), a second-order effect on the cable
      angle, and the frozen-scale error of the predicted helicopter positions by
      1e-3·L0 (5 cm at 50 m) on top of the one-step lag that linearising at the
      previous answer has anyway. Rebuilding costs about three times a call without
      it. 0 rebuilds whenever the previous answer moved at all (strictly "linearise
      at the previous answer").
    """

    tension_min_N: float = 1000.0
    tension_max_N: float = CABLE_TENSION_MAX_N
    angle_weight: float = 1000.0
    azimuth_weight_ratio: float = 0.1
    min_separation_m: float = MIN_SEPARATION_M
    enforce_separation: bool = True
    cable_length_m: float = 50.0
    cable_stiffness_N_per_m: float = 38604.0
    polyhedron_azimuths: int = 8
    polyhedron_ring_polar_deg: tuple[float, ...] = (12.0, 30.0, 55.0, 90.0, 135.0)
    least_squares_regularisation: float = 1e-8
    least_squares_eps_abs: float = 1e-7
    eps_abs: float = 1e-9
    eps_rel: float = 0.0
    max_iter: int = 100
    max_iter_in: int = 100
    unconstrained_shortcut: bool = True
    active_set_shortcut: bool = True
    relinearisation_tol: float = 1e-3

    def __post_init__(self) -> None:
        problem = self.problem(**{f.name: getattr(self, f.name) for f in dataclasses.fields(self)})
        if problem is not None:
            name, value, why = problem
            raise ValueError(f"AllocatorSettings.{name} = {value!r}: {why}")

    @classmethod
    def problem(cls, **values: Any) -> Problem | None:
        """The first value that these settings reject, as (field, value, reason), or None.

        ``values``: field name → value; absent fields take their defaults. The checks
        every construction runs, usable without constructing (scenario validation).
        """
        s = {f.name: f.default for f in dataclasses.fields(cls)}
        unknown = set(values) - set(s)
        if unknown:
            raise TypeError(f"AllocatorSettings has no field(s) {', '.join(sorted(unknown))}")
        s.update(values)
        for name in ("tension_min_N", "tension_max_N", "cable_length_m", "cable_stiffness_N_per_m", "eps_abs", "least_squares_eps_abs", "least_squares_regularisation"):
            v = s[name]
            if not (math.isfinite(v) and v > 0.0):
                return name, v, "must be finite and > 0"
        if s["tension_min_N"] >= s["tension_max_N"]:
            return "tension_min_N", s["tension_min_N"], f"must be < tension_max_N = {s['tension_max_N']}"
        for name in ("angle_weight", "azimuth_weight_ratio", "min_separation_m", "eps_rel", "relinearisation_tol"):
            v = s[name]
            if not (math.isfinite(v) and v >= 0.0):
                return name, v, "must be finite and >= 0"
        if s["polyhedron_azimuths"] < 3:
            return "polyhedron_azimuths", s["polyhedron_azimuths"], "must be >= 3"
        rings = tuple(float(r) for r in s["polyhedron_ring_polar_deg"])
        if not rings or any(not 0.0 < r < 180.0 for r in rings) or any(b <= a for a, b in zip(rings, rings[1:])):
            return "polyhedron_ring_polar_deg", s["polyhedron_ring_polar_deg"], "must be strictly increasing, each in (0, 180) deg"
        for name in ("max_iter", "max_iter_in"):
            if s[name] < 1:
                return name, s[name], "must be >= 1"
        if s["tension_min_N"] >= _polyhedron_min_offset(s["polyhedron_azimuths"], rings) * s["tension_max_N"]:
            return "tension_min_N", s["tension_min_N"], "leaves no room inside the tension polyhedron"
        return None

    @staticmethod
    def scenario_values(sc: Scenario) -> dict[str, tuple[str, Any]]:
        """The fields a scenario sets: field name → (scenario key, value); the others keep
        their defaults."""
        k, c = sc.control, sc.cable
        return {
            "tension_min_N": ("control.tension_min_N", k.tension_min_N),
            "tension_max_N": ("control.tension_max_N", k.tension_max_N),
            "angle_weight": ("control.angle_weight", k.angle_weight),
            "min_separation_m": ("control.min_separation_m", k.min_separation_m),
            "cable_length_m": ("cable.length_m", c.length_m),
            "cable_stiffness_N_per_m": ("cable stiffness E·A/L0 (N/m)", c.stiffness_n_per_m()),
        }

    @classmethod
    def scenario_problem(cls, sc: Scenario) -> Problem | None:
        """The first allocator value of a scenario that :meth:`problem` rejects, as
        (scenario key, value, reason), or None."""
        given = cls.scenario_values(sc)
        problem = cls.problem(**{name: value for name, (_, value) in given.items()})
        if problem is None:
            return None
        name, value, why = problem
        return (given[name][0] if name in given else name), value, why

    @classmethod
    def from_scenario(cls, sc: Scenario) -> AllocatorSettings:
        """The settings a simulation of scenario ``sc`` uses: its control.tension_min_N,
        tension_max_N, angle_weight, min_separation_m and its cable's length and
        stiffness; defaults for the rest."""
        return cls(**{name: value for name, (_, value) in cls.scenario_values(sc).items()})


@functools.lru_cache(maxsize=16)
def _polyhedron_min_offset(azimuth_count: int, ring_polar_deg: tuple[float, ...]) -> float:
    """Smallest facet offset of :func:`tension_polyhedron` (units of T_max)."""
    from multilift_mj.control.allocation.constraints import tension_polyhedron

    return float(tension_polyhedron(azimuth_count, ring_polar_deg)[1].min())
