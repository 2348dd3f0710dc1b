"""Studies that write CSV / PNG / JSON into a folder (``multilift analyze``, ``multilift wind``,
``multilift study``).

* `multilift_mj.studies.geometry` — conditioning of the least-norm allocation over
  the attachment geometry (``analyze geometry``).
* `multilift_mj.studies.controllability` — hover controllability by cable tensions
  and directions (``analyze controllability``).
* `multilift_mj.studies.response` — moment realisation by the lower layers, a
  frequency response (``analyze moment-response``).
* `multilift_mj.studies.wind_spectrum` — a Dryden gust series against its PSD
  (``multilift wind``).
* `multilift_mj.studies.li2014` — the source study's experiments per controller
  design beside its published values (``multilift study li2014``); the comparison
  in `li2014_compare`, report.md and the figures in `li2014_report`. Not re-exported
  here: import the module.

The names below are re-exported lazily (on first access): the geometry and
controllability studies import matplotlib, the moment response the simulator.
"""

from __future__ import annotations

from multilift_mj.lazy import lazy_exports

#: name → submodule that defines it.
_EXPORTS = {
    # geometry
    "Container": "geometry",
    "CONEX": "geometry",
    "ISO_20FT": "geometry",
    "ISO_20FT_CORNER_FITTINGS_M": "geometry",
    "GEOMETRY_CSV": "geometry",
    "GEOMETRY_MIN_PLOT": "geometry",
    "GEOMETRY_MAP_PLOT": "geometry",
    "symmetric_attachments": "geometry",
    "least_norm_map": "geometry",
    "pseudo_inverse_condition": "geometry",
    "symmetric_condition_grid": "geometry",
    "geometry_study": "geometry",
    # controllability
    "DEFAULT_MASS_KG": "controllability",
    "TENSION_CSV": "controllability",
    "TENSION_PLOT": "controllability",
    "DIRECTION_CSV": "controllability",
    "DIRECTION_PLOT": "controllability",
    "attachment_angle": "controllability",
    "cable_directions": "controllability",
    "hover_trim_wrench": "controllability",
    "hover_state_matrix": "controllability",
    "normalised_input_matrix": "controllability",
    "controllability_matrix": "controllability",
    "controllable_part_logdet": "controllability",
    "tension_controllability_det": "controllability",
    "direction_input_forces": "controllability",
    "direction_controllability_logdet": "controllability",
    "controllability_study": "controllability",
    # moment response
    "ResponsePoint": "response",
    "moment_response": "response",
    "moment_response_study": "response",
    # wind spectrum
    "wind_command": "wind_spectrum",
}

__all__ = list(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())

