"""Validation of the MuJoCo model against hand-written reference dynamics (SPEC §8).

* `multilift_mj.validation.reference` — the reference equations of motion (numpy,
  independent of MuJoCo: it imports no mujoco).
* `multilift_mj.validation.state` — MuJoCo's state and derivative as reference
  vectors, and how MuJoCo is run for the checks (RK4, passive callback).
* `multilift_mj.validation.checks` — the three checks: derivatives, trajectories,
  energy.
* `multilift_mj.validation.report` — `run_validation`: the checks, report.json, plots.

The names below are re-exported lazily (on first access), so that importing
`multilift_mj.validation.reference` does not import MuJoCo or the simulator.
"""

from __future__ import annotations

from multilift_mj.lazy import lazy_exports

#: name → submodule that defines it.
_EXPORTS = {
    "run_validation": "report",
    "check_derivatives": "checks",
    "check_energy": "checks",
    "compare_trajectory": "checks",
    "trajectory_cases": "checks",
    "TrajectoryCase": "checks",
    "TRAJECTORY_DTS": "checks",
    "DERIVATIVE_SCALES": "checks",
    "MAX_DERIVATIVE_REL_ERR": "checks",
    "MIN_OBSERVED_ORDER": "checks",
    "MAX_FINEST_POS_ERR_M": "checks",
    "MAX_ENERGY_DRIFT": "checks",
    "mujoco_state": "state",
    "set_mujoco_state": "state",
    "mujoco_derivative": "state",
    "passive_hook": "state",
}
#: Internal helpers the tests reach through the package (not part of the API).
_TEST_HELPERS = {
    "_prepare_rk4": "state",
    "_random_state": "checks",
    "_initial_reference_state": "checks",
    "_equilibrium_commands": "checks",
}

__all__ = ["reference", *_EXPORTS]


__getattr__, __dir__ = lazy_exports(__name__, {**_EXPORTS, **_TEST_HELPERS}, globals(), listed=_EXPORTS)

