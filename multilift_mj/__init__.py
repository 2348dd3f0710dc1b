"""multilift_mj: cooperative multi-helicopter slung-load transport in MuJoCo.

Frames: every public function speaks NED (inertial) and FRD (payload body);
`multilift_mj.frames` is the only module that converts to MuJoCo's z-up world.

`SPEC §n` in docstrings refers to docs/SPEC.md; docs/architecture.md maps the modules.
"""

__version__ = "0.1.0"
