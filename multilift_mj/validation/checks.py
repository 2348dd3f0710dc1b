"""Validation of the MuJoCo model against the hand-written reference dynamics (SPEC §8).

The three checks; `validation.report.run_validation(out_dir)` runs them and writes
``out_dir/report.json`` plus PNG plots of the differences:

1. **Derivatives.** At many random physical states (stretched and slack cables,
   extending and retracting, random velocities, attitudes, filter states, commands,
   wind) MuJoCo's accelerations (``qacc``, ``act_dot`` after ``mj_forward`` with the
   force hook) are mapped to the reference's NED / Euler-rate form and compared with
   `reference.derivative`. Error per quantity group (payload ṗ, v̇, Euler rates, ω̇;
   per helicopter ṙ, r̈, filter rates and accelerations, Ṫ_c):
   ``‖a_mj − a_ref‖ / max(‖a_ref‖, scale)`` with a physical scale per group
   (`DERIVATIVE_SCALES`). Found ~1e-14 everywhere except the filter hinges, ~1.5e-9:
   the 1e-9 kg·m² rotor inertia of the
   MuJoCo model is on top of the armature 1 of each filter hinge, so the hinge
   accelerations differ from the ideal filter by ~1e-9 relative — it is in the model
   and is left in the comparison.
2. **Trajectories.** An open-loop case (equilibrium commands plus ramps, container
   aero, helicopter drag, constant wind) and a closed-loop case (the project's
   controller via `Simulation.control` on both simulators, noise and turbulence off)
   are run with MuJoCo's RK4 at three physics steps halving (`TRAJECTORY_DTS`), and
   with the reference's RK4 at a step 8× below the finest (4× in quick mode; its own
   error is then ~1e-11 m, at the round-off floor of these runs). Reported: maximum
   payload position error, attitude error (angle of R_mjᵀ R_ref), cable tension error
   relative to the peak tension, and the observed order log2(e(dt)/e(dt/2)) of the
   payload position error — the smaller of the two halvings.
3. **Energy.** Undamped cables, no air, no thrust and gravity off (a free spinning
   star: the helicopters circle the payload in the plane of the attachment points, the
   cables carry the centripetal force and stay taut, perturbations make them
   oscillate): relative drift of kinetic + elastic energy over the run, MuJoCo RK4 and
   reference RK4.

How the MuJoCo side is run (RK4, the force hook as passive callback, the thrust
filter type): see `multilift_mj.validation.state`.

Non-smooth terms and the observed order. RK4 is fourth order only for a smooth
right-hand side. These terms have kinks (continuous, slope jumps), and each crossing
of a kink costs RK4 a local error O(h²) with a constant that depends on where in the
step the crossing falls — the global error then goes as ~h², erratically:

* the slack gate (Δl = 0) and the damping gate (l̇ = 0) of the cable law: the cases
  keep every cable taut and every l̇ of one sign after the start (the tensions only
  grow), so neither gate switches mid-run;
* the container aero table, interpolated bilinearly on its 5° (α, β) grid: its
  slope jumps on every grid line. The hover equilibrium sits exactly on the α = 0
  and β = 0 lines, so any wobble of the flow direction around them crosses kinks
  again and again (a cruise start, α wobbling about 0, gave orders 0.2–1.5). So both
  cases climb, which moves α away from 0 monotonically; the open-loop case blows the
  wind from 17° (β ≈ 17°, inside a cell), the symmetric closed-loop climb keeps β = 0
  to round-off. Each α line crossed (−5°, −10°, −15° in the
  open-loop case, at 6.6, 8.8 and 10.6 s — visible as steps in its error plot) adds
  an O(h²) error. So the open-loop case shows order ≈ 2 in the full run (4 in the
  quick run, which ends before the first crossing), the closed-loop climb 4 in
  position and ≈ 2 in attitude (the pitching-moment kinks at the α lines; with aero
  off its attitude error is at round-off). A smooth interpolant (bicubic/spline) in
  `physics.aero` would restore order 4.

Commands are held over a control step and jump between steps at the same instants in
both simulators, which costs nothing. Steps much below 5 ms would push the errors of
these slow (≤ 5 rad/s) dynamics to the ~1e-12 m round-off floor, where no order can
be measured.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import mujoco
import numpy as np

from multilift_mj import frames
from multilift_mj.config import Scenario, load_scenario
from multilift_mj.control.payload import PayloadState
from multilift_mj.model import ModelIndex
from multilift_mj.physics.hooks import ForceHook
from multilift_mj.run import Observation, Simulation
from multilift_mj.validation import reference as ref
from multilift_mj.validation.state import _prepare_rk4, mujoco_derivative, mujoco_state, passive_hook, set_mujoco_state

#: Physics steps of the MuJoCo runs (halving), s; all divide the 0.02 s control step and
#: reach down to the project's 5 ms (finer steps meet the round-off floor).
TRAJECTORY_DTS = (0.02, 0.01, 0.005)
#: The reference's RK4 step is the finest MuJoCo step divided by this.
REFERENCE_REFINEMENT = 8
REFERENCE_REFINEMENT_QUICK = 4
#: Scales below which a group's error is measured absolutely (see module docstring).
DERIVATIVE_SCALES = {
    "payload_vel": 1.0,  # m/s
    "payload_acc": 9.81,  # m/s²
    "payload_euler_rate": 1.0,  # rad/s
    "payload_omega_dot": 1.0,  # rad/s²
    "heli_vel": 1.0,  # m/s
    "heli_acc": 9.81,  # m/s²
    "heli_att_rate": 1.0,  # rad/s
    "heli_att_acc": 1.0,  # rad/s²
    "heli_thrust_rate": 1.0e4,  # N/s (10 % of T ≈ 25 kN over τ = 0.25 s)
}
#: Open-loop case: from 1 s all thrusts rise by 0.5 %/s, helicopter 1's roll command by
#: 0.1°/s and helicopter 3's yaw command by 0.5°/s (see `TrajectoryCase`).
OPEN_LOOP_RAMPS = ((1.0, -1, 3, 0.005), (1.0, 0, 0, math.radians(0.1)), (1.0, 2, 2, math.radians(0.5)))
#: Thresholds (SPEC §8 / the validation contract), asserted by tests/test_validate.py.
MAX_DERIVATIVE_REL_ERR = 1e-6
MIN_OBSERVED_ORDER = 1.8
MAX_FINEST_POS_ERR_M = 1e-3
MAX_ENERGY_DRIFT = 1e-4


# --- state groups ---------------------------------------------------------------------


def _groups(n: int) -> list[tuple[str, np.ndarray]]:
    """(group name, indices) of the state vector for the derivative comparison."""
    lay = ref.StateLayout(n)
    out = [
        ("payload_vel", np.arange(0, 3)),
        ("payload_acc", np.arange(3, 6)),
        ("payload_euler_rate", np.arange(6, 9)),
        ("payload_omega_dot", np.arange(9, 12)),
    ]
    for name, sl in (("heli_vel", lay.heli_pos), ("heli_acc", lay.heli_vel), ("heli_att_rate", lay.heli_att), ("heli_att_acc", lay.heli_att_rate)):
        base = np.arange(sl.start, sl.stop).reshape(n, 3)
        out += [(name, base[i]) for i in range(n)]
    out += [("heli_thrust_rate", np.array([lay.thrust.start + i])) for i in range(n)]
    return out


# --- (1) derivatives ------------------------------------------------------------------


def _derivative_scenarios() -> list[Scenario]:
    ov = {"noise.enabled": False, "wind.turbulence": False}
    return [load_scenario("hover_mc_cable_angle", ov), load_scenario("transport_6heli", ov)]


def _random_state(rng: np.random.Generator, p: ref.ReferenceParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A random physical state: (x, commands (N, 4), wind payload (3,), wind heli (N, 3))."""
    n = p.n
    pos = np.array([rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-300, -10)])
    vel = rng.uniform(-10, 10, 3)
    euler = np.array([rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-math.pi, math.pi)])
    omega = rng.uniform(-0.5, 0.5, 3)
    R = ref.euler_dcm(*euler)
    g = p.attachments_body
    attach = pos + g @ R.T
    # cable directions: upward cones around the vertical, random azimuth
    az = rng.uniform(-math.pi, math.pi, n)
    el = rng.uniform(math.radians(10), math.radians(70), n)  # angle from −D (up)
    u = np.column_stack([np.sin(el) * np.cos(az), np.sin(el) * np.sin(az), -np.cos(el)])
    # lengths: ~1/3 slack, the rest stretched by up to ~2.5 kN … 25 kN
    slack = rng.random(n) < 0.33
    stretch = np.where(slack, -rng.uniform(0.0, 0.5, n), rng.uniform(0.0, 25e3 / max(p.cable_stiffness, 1.0), n))
    heli_pos = attach + (p.cable_length + stretch)[:, None] * u
    attach_vel = vel + ref._cross(omega, g) @ R.T
    heli_vel = attach_vel + rng.uniform(-2.0, 2.0, (n, 3))  # l̇ of either sign
    att = np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n), rng.uniform(-math.pi, math.pi, n)])
    att_rate = rng.uniform(-0.5, 0.5, (n, 3))
    thrust = rng.uniform(0.0, 60e3, n)
    x = ref.StateLayout(n).pack(pos, vel, euler, omega, heli_pos, heli_vel, att, att_rate, thrust)
    cmd = np.column_stack([att[:, 0] + rng.uniform(-0.3, 0.3, n), att[:, 1] + rng.uniform(-0.3, 0.3, n), att[:, 2] + rng.uniform(-0.5, 0.5, n), rng.uniform(0.0, 60e3, n)])
    wind_p = np.array([rng.uniform(-15, 15), rng.uniform(-15, 15), rng.uniform(-2, 2)])
    wind_h = wind_p + rng.uniform(-2, 2, (n, 3))
    return x, cmd, wind_p, wind_h


def check_derivatives(
    n_states: int,
    seed: int = 0,
    reference_change: Callable[[ref.ReferenceParams], ref.ReferenceParams] | None = None,
) -> dict[str, Any]:
    """Compare MuJoCo's accelerations with the reference right-hand side at random states.

    Args:
        n_states: number of random states (split between a 4- and a 6-helicopter model).
        seed: RNG seed.
        reference_change: applied to the reference's parameters only (e.g. a 1 % stiffer
            cable, ``lambda p: p.with_changes(cable_stiffness=1.01 * p.cable_stiffness)``)
            — to show that the check can fail.

    Returns:
        dict with n_states, max_rel_err, per-group maxima (group → float), the relative
        errors (n_states,) per state (worst over the hook's native and Python paths),
        fractions of slack/extending cables sampled, and the hook paths checked.
    """
    rng = np.random.default_rng(seed)
    scenarios = _derivative_scenarios()
    per_state = np.zeros(n_states)
    group_max: dict[str, float] = {}
    n_slack = n_taut_ext = n_cables = 0
    for s_i, sc in enumerate(scenarios):
        count = n_states // len(scenarios) + (1 if s_i < n_states % len(scenarios) else 0)
        if count == 0:
            continue
        sim = Simulation(sc)
        m, d, idx = sim.model, sim.data, sim.idx
        hook = ForceHook(m, idx, sc.cable.length_m, sim.plant_k, sim.c, sim.aero, heli_drag=True)
        p = ref.ReferenceParams.from_scenario(sc, aero=sim.aero, heli_drag=True)
        if reference_change is not None:
            p = reference_change(p)
        groups = _groups(p.n)
        offset = sum(n_states // len(scenarios) + (1 if j < n_states % len(scenarios) else 0) for j in range(s_i))
        # Both implementations of the hook are checked: the compiled kernel (used when
        # numba is available) and the Python path (the fallback).
        paths = [True, False] if hook.native else [False]
        with passive_hook(hook):
            for k in range(count):
                x, cmd, wind_p, wind_h = _random_state(rng, p)
                a_ref = ref.derivative(p, x, cmd, wind_p, wind_h)
                cs = ref.cable_state(p, x)
                n_cables += p.n
                n_slack += int(np.sum(cs["length"] <= p.cable_length))
                n_taut_ext += int(np.sum((cs["length"] > p.cable_length) & (cs["length_rate"] > 0)))
                worst = 0.0
                for native in paths:
                    hook.native = native
                    set_mujoco_state(m, d, idx, x, cmd)
                    hook.set_wind(wind_p, wind_h)
                    mujoco.mj_forward(m, d)
                    a_mj = mujoco_derivative(d, idx)
                    for name, ix in groups:
                        e = float(np.linalg.norm(a_mj[ix] - a_ref[ix]) / max(float(np.linalg.norm(a_ref[ix])), DERIVATIVE_SCALES[name]))
                        group_max[name] = max(group_max.get(name, 0.0), e)
                        worst = max(worst, e)
                per_state[offset + k] = worst
        hook_paths = ["native", "python"] if len(paths) == 2 else ["python"]
    return {
        "n_states": int(n_states),
        "max_rel_err": float(per_state.max()) if n_states else 0.0,
        "group_max": group_max,
        "per_state": per_state,
        "fraction_slack": n_slack / max(n_cables, 1),
        "fraction_taut_extending": n_taut_ext / max(n_cables, 1),
        "hook_paths": hook_paths,
    }


# --- (2) trajectories -----------------------------------------------------------------


@dataclass(frozen=True)
class TrajectoryCase:
    """A comparison case.

    closed_loop: commands from the project's controller (`Simulation.control`) at every
    control step. Otherwise open loop: the equilibrium commands plus `ramps`, each
    (t0, helicopter (−1 = all), column (0 φ, 1 θ, 2 ψ, 3 T), slope): the command grows
    by slope·(t − t0) after t0 (rad/s for angles, fraction of the equilibrium thrust
    per second for T), evaluated at the control steps and held over each.
    """

    name: str
    scenario: str
    overrides: dict[str, Any]
    duration_s: float
    closed_loop: bool
    ramps: tuple[tuple[float, int, int, float], ...] = ()


def trajectory_cases(quick: bool) -> list[TrajectoryCase]:
    """The two cases (see module docstring for why they look like this).

    Both keep every cable taut and every cable's l̇ of one sign after the start (the
    stretching cables keep stretching), so the slack and damping gates do not switch
    mid-run; the flow angles move monotonically and cross few aero-table grid lines.
    """
    base = {"noise.enabled": False, "wind.turbulence": False}
    open_loop = TrajectoryCase(
        name="open_loop_ramps",
        scenario="hover_mc_cable_angle",
        # wind from 17°: sideslip β ≈ 17° sits inside a table cell, not on the β = 0 line
        overrides={**base, "wind.speed_mps": 8.0, "wind.from_deg": 17.0},
        duration_s=4.0 if quick else 12.0,
        closed_loop=False,
        ramps=OPEN_LOOP_RAMPS,
    )
    closed_loop = TrajectoryCase(
        name="closed_loop_climb",
        scenario="transport_4heli",
        # the climb starts at once; its acceleration rises for the first 10 s
        overrides={**base, "trajectory.settle_s": 0.0},
        duration_s=3.0 if quick else 10.0,
        closed_loop=True,
    )
    return [open_loop, closed_loop]


def _initial_reference_state(sim: Simulation) -> np.ndarray:
    init = sim.init
    n = sim.n
    z = np.zeros(3)
    return ref.StateLayout(n).pack(init.payload_pos, z, init.payload_euler, z, init.heli_pos, np.zeros((n, 3)), init.heli_euler, np.zeros((n, 3)), init.thrust)


def _equilibrium_commands(sim: Simulation) -> np.ndarray:
    return np.column_stack([sim.init.heli_euler, sim.init.thrust])


def _open_loop_commands(case: TrajectoryCase, base: np.ndarray, t: float) -> np.ndarray:
    cmd = base.copy()
    for t0, heli, col, slope in case.ramps:
        if t > t0:
            rows = slice(None) if heli < 0 else slice(heli, heli + 1)
            scale = base[rows, col] if col == 3 else 1.0
            cmd[rows, col] += slope * (t - t0) * scale
    return cmd


def _heli_wind(sim: Simulation, wind: np.ndarray) -> np.ndarray:
    # as in Simulation.run: the helicopters' drag sees the sampled wind or the mean wind
    return wind if sim.wind.apply_to_helicopters else sim.wind.mean_ned


def _reference_observation(sim: Simulation, p: ref.ReferenceParams, x: np.ndarray, t: float) -> tuple[Observation, np.ndarray]:
    lay = ref.StateLayout(p.n)
    s = lay.unpack(x)
    cs = ref.cable_state(p, x)
    R = cs["R"]
    payload = PayloadState(pos=s["pos"].copy(), vel=s["vel"].copy(), R=R, euler=frames.dcm_to_euler(R), omega=s["omega"].copy())
    obs = Observation(t=t, payload=payload, heli_pos=s["heli_pos"].copy(), heli_vel=s["heli_vel"].copy(), tension=cs["tension"].copy(), cable_force_ned=cs["force"].copy())
    return obs, R


def _commands_from_ctrl(d: mujoco.MjData, idx: ModelIndex) -> np.ndarray:
    servo = d.ctrl[idx.servo_act]  # (N, 3) ψ, θ, φ
    return np.column_stack([servo[:, 2], servo[:, 1], servo[:, 0], d.ctrl[idx.thrust_act]])


@dataclass
class _Track:
    t: np.ndarray
    pos: np.ndarray  # (K, 3) NED
    R: np.ndarray  # (K, 3, 3)
    tension: np.ndarray  # (K, N)
    min_stretch: float


def _run_mujoco(sc: Scenario, case: TrajectoryCase, dt: float) -> _Track:
    sim = Simulation(sc)
    m, d, idx, hook = sim.model, sim.data, sim.idx, sim.hook
    _prepare_rk4(m, idx, dt)
    dt_c = sc.sim.control_dt_s
    n_sub = int(round(dt_c / dt))
    if abs(n_sub * dt - dt_c) > 1e-12:
        raise ValueError(f"physics step {dt} does not divide the control step {dt_c}")
    n_ctrl = int(round(case.duration_s / dt_c))
    base = _equilibrium_commands(sim)
    sim.wind.reset(sim.init.payload_pos, np.zeros(3))
    ts, pos, Rs, ten = [], [], [], []
    min_stretch = math.inf
    with passive_hook(hook):
        for k in range(n_ctrl + 1):
            t = k * dt_c
            pq, pv = idx.payload_qpos, idx.payload_qvel
            wind = sim.wind.sample(dt_c, frames.mj_to_ned(d.qpos[pq : pq + 3]), frames.mj_to_ned(d.qvel[pv : pv + 3]))
            sim.hook_wind_heli_ned = _heli_wind(sim, wind)
            hook.set_wind(wind, sim.hook_wind_heli_ned)
            mujoco.mj_forward(m, d)  # the hook runs inside: tension of this state
            obs = sim.observe()
            ts.append(t)
            pos.append(obs.payload.pos)
            Rs.append(obs.payload.R)
            ten.append(obs.tension)
            min_stretch = min(min_stretch, float(np.min(d.ten_length[idx.cable] - sc.cable.length_m)))
            if k == n_ctrl:
                break
            if case.closed_loop:
                sim.control(obs)
            else:
                cmd = _open_loop_commands(case, base, t)
                d.ctrl[idx.servo_act] = cmd[:, [2, 1, 0]]
                d.ctrl[idx.thrust_act] = cmd[:, 3]
            for _ in range(n_sub):
                mujoco.mj_step(m, d)
            if not np.all(np.isfinite(d.qpos)):
                raise RuntimeError(f"{case.name}: MuJoCo state not finite at t = {d.time:.3f} s (dt {dt})")
    return _Track(np.array(ts), np.array(pos), np.array(Rs), np.array(ten), min_stretch)


def _run_reference(sc: Scenario, case: TrajectoryCase, h: float) -> _Track:
    sim = Simulation(sc)  # hosts the controller, trajectory and wind of the reference run
    p = ref.ReferenceParams.from_scenario(sc, aero=sim.aero, heli_drag=True)
    x = _initial_reference_state(sim)
    dt_c = sc.sim.control_dt_s
    n_ctrl = int(round(case.duration_s / dt_c))
    base = _equilibrium_commands(sim)
    sim.wind.reset(sim.init.payload_pos, np.zeros(3))
    ts, pos, Rs, ten = [], [], [], []
    min_stretch = math.inf
    for k in range(n_ctrl + 1):
        t = k * dt_c
        wind = sim.wind.sample(dt_c, x[0:3].copy(), x[3:6].copy())
        sim.hook_wind_heli_ned = _heli_wind(sim, wind)
        obs, R = _reference_observation(sim, p, x, t)
        ts.append(t)
        pos.append(obs.payload.pos)
        Rs.append(R)
        ten.append(obs.tension)
        min_stretch = min(min_stretch, float(np.min(ref.cable_state(p, x)["length"] - p.cable_length)))
        if k == n_ctrl:
            break
        if case.closed_loop:
            sim.control(obs)
            cmd = _commands_from_ctrl(sim.data, sim.idx)
        else:
            cmd = _open_loop_commands(case, base, t)
        x = ref.rk4_integrate(p, x, dt_c, h, cmd, wind, sim.hook_wind_heli_ned)
        if not np.all(np.isfinite(x)):
            raise RuntimeError(f"{case.name}: reference state not finite at t = {t + dt_c:.3f} s")
    return _Track(np.array(ts), np.array(pos), np.array(Rs), np.array(ten), min_stretch)


def _rotation_angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Angle of Raᵀ Rb, deg, for stacks (K, 3, 3); accurate for small angles."""
    dR = np.einsum("kji,kjl->kil", Ra, Rb)
    skew = 0.5 * np.stack([dR[:, 2, 1] - dR[:, 1, 2], dR[:, 0, 2] - dR[:, 2, 0], dR[:, 1, 0] - dR[:, 0, 1]], axis=1)
    cos = 0.5 * (np.trace(dR, axis1=1, axis2=2) - 1.0)
    return np.degrees(np.arctan2(np.linalg.norm(skew, axis=1), cos))


def compare_trajectory(case: TrajectoryCase, quick: bool, dts: tuple[float, ...] = TRAJECTORY_DTS) -> dict[str, Any]:
    """MuJoCo RK4 at each dt vs the fine reference; errors, orders and time series."""
    sc = load_scenario(case.scenario, case.overrides)
    h_ref = min(dts) / (REFERENCE_REFINEMENT_QUICK if quick else REFERENCE_REFINEMENT)
    t0 = time.perf_counter()
    reference_track = _run_reference(sc, case, h_ref)
    t_ref = time.perf_counter() - t0
    peak = float(np.max(np.abs(reference_track.tension)))
    pos_err, att_err, ten_err, series, stretch = [], [], [], [], [reference_track.min_stretch]
    t0 = time.perf_counter()
    for dt in dts:
        tr = _run_mujoco(sc, case, dt)
        e_pos = np.linalg.norm(tr.pos - reference_track.pos, axis=1)
        e_att = _rotation_angle_deg(tr.R, reference_track.R)
        e_ten = np.max(np.abs(tr.tension - reference_track.tension), axis=1) / peak
        pos_err.append(float(e_pos.max()))
        att_err.append(float(e_att.max()))
        ten_err.append(float(e_ten.max()))
        series.append((e_pos, e_att, e_ten))
        stretch.append(tr.min_stretch)
    t_mj = time.perf_counter() - t0

    def orders(e: list[float]) -> list[float]:
        return [math.log2(e[i] / e[i + 1]) if e[i + 1] > 0 else math.inf for i in range(len(e) - 1)]

    return {
        "case": case.name,
        "dt": [float(v) for v in dts],
        "max_pos_err_m": pos_err,
        "max_att_err_deg": att_err,
        "max_tension_rel_err": ten_err,
        "observed_order": float(min(orders(pos_err))),
        # extras for the terminal table and the plots (not in report.json)
        "_orders": {"pos": orders(pos_err), "att": orders(att_err), "tension": orders(ten_err)},
        "_t": reference_track.t,
        "_series": series,
        "_h_ref": h_ref,
        "_min_stretch_m": float(min(stretch)),
        "_peak_tension_N": peak,
        "_wall_s": {"reference": t_ref, "mujoco": t_mj},
    }


# --- (3) energy -----------------------------------------------------------------------


def _spinning_star(p: ref.ReferenceParams, spin: float, rng: np.random.Generator) -> np.ndarray:
    """Free spinning relative equilibrium (gravity off) plus perturbations.

    The helicopters sit radially outward of the attachment points in the payload's
    horizontal plane; the whole system spins at `spin` rad/s about the down axis, each
    cable stretched to carry m_h Ω² ρ. Perturbed by a payload velocity, a tilt rate and
    an extra stretch of one cable, so the cables oscillate but stay taut.
    """
    n = p.n
    pos = np.array([0.0, 0.0, -100.0])
    euler = np.array([0.0, 0.0, 0.2])
    R = ref.euler_dcm(*euler)
    attach = pos + p.attachments_body @ R.T
    radial = attach[:, :2] - pos[:2]
    e_r = np.column_stack([radial / np.linalg.norm(radial, axis=1)[:, None], np.zeros(n)])
    # radius ρ = |a_xy| + l, l = L0 + m_h Ω² ρ / k  →  solve for l
    a_xy = np.linalg.norm(radial, axis=1)
    w2 = p.heli_mass * spin**2
    length = (p.cable_length + w2 * a_xy / p.cable_stiffness) / (1.0 - w2 / p.cable_stiffness)
    length = length + np.where(np.arange(n) == 0, 0.4, 0.0)
    heli_pos = attach + length[:, None] * e_r
    spin_axis = np.array([0.0, 0.0, spin])
    heli_vel = ref._cross(np.broadcast_to(spin_axis, (n, 3)), heli_pos - pos)
    vel = np.array([0.3, -0.2, 0.15])
    omega = R.T @ spin_axis + np.array([0.05, -0.04, 0.0])
    heli_vel = heli_vel + rng.normal(0.0, 0.1, (n, 3))
    z = np.zeros((n, 3))
    return ref.StateLayout(n).pack(pos, vel, euler, omega, heli_pos, heli_vel, z, z, np.zeros(n))


def check_energy(duration_s: float, dt: float = 0.005) -> dict[str, Any]:
    """Energy drift with c = 0, no air, no thrust, gravity off; MuJoCo RK4 and reference RK4."""
    sc = load_scenario(
        "hover_mc_cable_angle",
        {"noise.enabled": False, "wind.turbulence": False, "wind.speed_mps": 0.0, "aero.enabled": False, "cable.damping_ns_per_m": 0.0},
    )
    p = ref.ReferenceParams.from_scenario(sc, aero=None, heli_drag=False, gravity=0.0)
    x0 = _spinning_star(p, spin=0.3, rng=np.random.default_rng(7))
    cmd = np.zeros((p.n, 4))  # filters at rest at 0, thrust 0
    n_steps = int(round(duration_s / dt))
    every = max(1, int(round(0.05 / dt)))
    zero_wind = np.zeros(3)

    # reference
    e_ref, x = [ref.total_energy(p, x0)], x0
    elastic = [ref.energy_terms(p, x0)["elastic"]]
    min_stretch = math.inf
    for k in range(1, n_steps + 1):
        x = ref.rk4_step(p, x, dt, cmd, zero_wind)
        if k % every == 0:
            e_ref.append(ref.total_energy(p, x))
            elastic.append(ref.energy_terms(p, x)["elastic"])
            min_stretch = min(min_stretch, float(np.min(ref.cable_state(p, x)["length"] - p.cable_length)))

    # MuJoCo: same state; the hook (c = 0, no aero, no drag) still runs at every stage
    sim = Simulation(sc)
    m, d, idx = sim.model, sim.data, sim.idx
    _prepare_rk4(m, idx, dt)
    m.opt.gravity[:] = 0.0
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    hook = ForceHook(m, idx, sc.cable.length_m, sim.plant_k, 0.0, None, heli_drag=False)
    mujoco.mj_resetData(m, d)
    set_mujoco_state(m, d, idx, x0, cmd)
    e_mj, e_mj_own = [], []

    def energy_now() -> None:
        mujoco.mj_forward(m, d)
        e_mj.append(float(d.energy[0] + d.energy[1]))  # MuJoCo's own: ½ q̇ᵀM q̇ + tendon springs
        e_mj_own.append(ref.total_energy(p, mujoco_state(d, idx)))

    with passive_hook(hook):
        energy_now()
        for k in range(1, n_steps + 1):
            mujoco.mj_step(m, d)
            if k % every == 0:
                energy_now()
                min_stretch = min(min_stretch, float(np.min(d.ten_length[idx.cable] - sc.cable.length_m)))
    e_mj_a, e_ref_a, e_own_a = np.array(e_mj), np.array(e_ref), np.array(e_mj_own)
    t = np.arange(len(e_ref_a)) * every * dt
    return {
        "max_rel_drift_mujoco": float(np.max(np.abs(e_mj_a - e_mj_a[0])) / abs(e_mj_a[0])),
        "max_rel_drift_reference": float(np.max(np.abs(e_ref_a - e_ref_a[0])) / abs(e_ref_a[0])),
        "_energy_formula_vs_mujoco": float(np.max(np.abs(e_own_a - e_mj_a)) / abs(e_mj_a[0])),
        "_t": t,
        "_mj": e_mj_a,
        "_ref": e_ref_a,
        "_min_stretch_m": min_stretch,
        "_E0": float(e_ref_a[0]),
        # how much energy the cables exchange with the motion (the check is not vacuous)
        "_elastic_swing": float((max(elastic) - min(elastic)) / e_ref_a[0]),
        "_dt": dt,
    }
