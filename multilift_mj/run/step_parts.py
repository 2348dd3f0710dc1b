"""One compiled control step cut at every layer boundary: its parts, the scratch that
carries a step's numbers between them, and the hand-off codes (`run.compiled`'s module
docstring has the whole step).

`begin_step` (boundary events, kinematics, wind, hook, desired state, check, top layer)
→ `middle_step` (allocation) → `formation_step` (the formation, the bottom layer's
inputs) → `bottom_step` (the helicopters' inversion and lead) → `physics_step` (noise,
d.ctrl, record, physics sub-steps); `lower_step` and `end_step` chain them. Each part
leaves its outputs in the `Scratch`, where an agent's action can stand in for a layer's
(`run.handoff.SteppedLoop`, the environments). `run.compiled._run_steps` runs the same
sequence in one body (its docstring says why).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from multilift_mj import frames
from multilift_mj.control import allocation as al
from multilift_mj.control.cone import cone_allocate
from multilift_mj.control.faulted import escape_references, line_allocate, scatter_forces, trim_desired
from multilift_mj.control.filters import update_state
from multilift_mj.control.formation import cable_geometry
from multilift_mj.control.helicopter import invert_commands, lead_terms
from multilift_mj.control.incremental import incremental_commands
from multilift_mj.control.li2014_formation import commanded_lengths, measured_formation, stretch_rate_update
from multilift_mj.control.payload import pid_update
from multilift_mj.control.speed_hold import warp_desired, warp_time
from multilift_mj.control.trajectory import sample_into
from multilift_mj.jit import njit
from multilift_mj.physics.native import MJSTATE_TIME, hook_kernel, mj_getState, mj_step1, mj_step2
from multilift_mj.physics.wind import wind_needs_noise, wind_step
from multilift_mj.run import step as st
from multilift_mj.run.recorder import record_sample, track_extremes

#: Control steps between returns to Python (progress, Ctrl-C): 5 s of simulated time.
CHUNK_STEPS = 250

# Return codes of `_run_steps` (CODE_EVENT: a fault event is due at this step boundary), and
# of the step's halves `begin_step` (CODE_READY: the top layer ran) and `end_step` (CODE_STEPPED).
CODE_CHUNK, CODE_REFILL, CODE_HANDOFF, CODE_NEED_ALLOC, CODE_FAILED, CODE_EVENT, CODE_READY, CODE_STEPPED = range(8)
#: Codes of the step's inner parts: `middle_step` answered, `formation_step` left the bottom layer's inputs.
CODE_ALLOCATED, CODE_BOTTOM_READY = 8, 9
# istate layout
I_STEP, I_NSTEPS, I_REC_K, I_STATUS, I_LAST_CHUNK, I_NEXT_EVENT = range(6)
#: I_NEXT_EVENT when no event is left.
NO_EVENT = 1 << 62


class Scratch(NamedTuple):
    """A step's observation and top-layer command, for Python to finish the step."""

    pos: np.ndarray
    vel: np.ndarray
    R: np.ndarray
    euler: np.ndarray
    omega: np.ndarray
    heli_pos: np.ndarray
    heli_vel: np.ndarray
    wind: np.ndarray
    des: np.ndarray  # (6, 3) DesiredState rows
    force: np.ndarray
    moment: np.ndarray
    wrench: np.ndarray
    acc: np.ndarray
    wdot: np.ndarray
    t: np.ndarray  # (1,) the step's time
    tension: np.ndarray  # (N,) at the step's hook evaluation
    dirn: np.ndarray  # (N, 3) the cables' directions (`frames.ned_to_mj_into` of the hook's)
    sub_min: np.ndarray  # (N,) lowest tension in the step's later physics sub-steps (inf: none)
    forces: np.ndarray  # (N, 3) the allocation's cable forces (body), or an agent's
    R_frame: np.ndarray  # (3, 3) the allocation frame
    ref_p: np.ndarray  # (N, 3) the formation's references: position, velocity, acceleration
    ref_v: np.ndarray
    ref_a: np.ndarray
    f_ff: np.ndarray  # (N, 3) the bottom layer's cable-force feed-forward (NED)
    v_air: np.ndarray  # (N, 3) the helicopters' air velocities
    filtered: np.ndarray  # (N, 4) li2014: the command filters' outputs
    acc_h: np.ndarray  # (N, 3) li2014: the measured accelerations
    cmds: np.ndarray  # (N, 4) the helicopters' commands (ψ, θ, φ, T), the bottom layer's or an agent's

    @staticmethod
    def empty(n: int) -> "Scratch":
        z3 = lambda: np.zeros(3)  # noqa: E731
        n3 = lambda: np.zeros((n, 3))  # noqa: E731
        return Scratch(z3(), z3(), np.zeros((3, 3)), z3(), z3(), n3(), n3(), z3(), np.zeros((6, 3)), z3(), z3(), np.zeros(6),
                       z3(), z3(), np.zeros(1), np.zeros(n), n3(), np.full(n, np.inf), n3(), np.zeros((3, 3)), n3(), n3(),
                       n3(), n3(), n3(), np.zeros((n, 4)), n3(), np.zeros((n, 4)))  # fmt: skip


@njit
def _mj_time(mj):
    mj_getState(mj.m_ptr, mj.d_ptr, mj.time_ptr, MJSTATE_TIME)
    return mj.time_buf[0]


@njit
def _keep_observation(scr, pos, vel, R, euler, omega, hpos, hvel, wind, des):
    scr.pos[:] = pos
    scr.vel[:] = vel
    scr.R[:, :] = R
    scr.euler[:] = euler
    scr.omega[:] = omega
    scr.heli_pos[:, :] = hpos
    scr.heli_vel[:, :] = hvel
    scr.wind[:] = wind
    scr.des[:, :] = des


@njit
def _keep_command(scr, force, moment, wrench, acc, wdot):
    scr.force[:] = force
    scr.moment[:] = moment
    scr.wrench[:] = wrench
    scr.acc[:] = acc
    scr.wdot[:] = wdot


@njit
def begin_step(p, scr, istate):  # pragma: no cover - compiled
    """The first half of control step istate[I_STEP]: at the step boundary the reasons to
    hand back to Python (a return code), else kinematics, wind, force hook, the desired
    state, the stability check and the top layer. Leaves the step's observation and
    command in `scr` and returns CODE_READY (CODE_FAILED: the observation only)."""
    mj, s, hk = p.mj, p.step, p.hook
    n = mj.heli_q.shape[0]
    step = istate[I_STEP]
    if step >= istate[I_NSTEPS]:
        return CODE_HANDOFF
    if step >= istate[I_NEXT_EVENT]:
        return CODE_EVENT
    if step - istate[I_LAST_CHUNK] >= CHUNK_STEPS:
        return CODE_CHUNK
    if wind_needs_noise(p.wind) or (s.noise_on and st.noise_needs_refill(p.noise, 4 * n)):
        return CODE_REFILL
    # ---- Simulation.begin_control_step: kinematics, wind, force hook, observation ----
    mj_step1(mj.m_ptr, mj.d_ptr)
    t = _mj_time(mj)  # MuJoCo may have reset the data, time included
    pos, vel, R, euler, omega, hpos, hvel = frames.observe_mj(mj.qpos, mj.qvel, mj.payload_qpos, mj.payload_qvel,
                                                              mj.heli_q, mj.heli_v)  # fmt: skip
    wind = wind_step(p.wind, t, mj.dt, pos, vel, s.heli_wind)
    st.set_hook_wind(wind, s.heli_wind, hk.wind_p, hk.wind_h)
    hook_kernel(hk)
    scr.t[0] = t
    scr.tension[:] = hk.out_tension
    frames.ned_to_mj_into(hk.out_dir, scr.dirn)
    des = scr.des
    tau, sig, sigd = warp_time(p.warp, t)  # = TrimmedTrajectory.sample
    sample_into(p.trajectory_kind, p.trajectory_params, tau, des)
    warp_desired(des, sig, sigd)
    trim_desired(des, p.trim, t)
    _keep_observation(scr, pos, vel, R, euler, omega, hpos, hvel, wind, des)
    # ---- Simulation.check ----
    status = st.check_state(mj.qpos, mj.qvel, mj.warning, des[0], des[3], pos, euler, s.max_pos_err_m,
                            s.max_att_err_deg)  # fmt: skip
    if status:
        istate[I_STATUS] = status
        return CODE_FAILED
    # ---- Simulation.control_top ----
    R_frame = st.allocation_frame(s.desired_frame, des[3], R)
    force, moment, wrench, acc_cmd, wdot_cmd = pid_update(p.pid, des[0], des[1], des[2], des[3], des[4], des[5], pos, vel,
                                                          euler, omega, R_frame, p.pid.rate_alpha)  # fmt: skip
    _keep_command(scr, force, moment, wrench, acc_cmd, wdot_cmd)
    return CODE_READY


@njit
def _allocate(p, wrench, forces):  # pragma: no cover - compiled
    """Simulation.allocate where compiled code can answer: False hands it to Python."""
    forces_alloc = np.empty((p.alloc_idx.shape[0], 3))  # the allocator's cables
    if p.line.on[0]:  # a support left on a line (= ReducedAllocator.allocate); Python flags an answer out of bounds
        allocated = line_allocate(p.line, wrench, forces_alloc)
    elif p.li2014:
        allocated = cone_allocate(p.cone, wrench, p.cone_alpha, forces_alloc)
    else:
        allocated = p.alloc_on and al.compiled_allocate(wrench, p.alloc, forces_alloc)
    if allocated:
        scatter_forces(forces_alloc, p.alloc_idx, forces)  # = ReducedAllocator.allocate
    return allocated


@njit
def _formation(p, forces, des, R_frame, pos, vel, R, omega, acc_cmd, wdot_cmd):  # pragma: no cover - compiled
    """Simulation.control_bottom's formation: the helicopters' references."""
    s = p.step
    if p.li2014:
        stretch_rate_update(p.formation, commanded_lengths(p.formation, forces))
        ref_p, ref_v, ref_a, _, _, _ = measured_formation(p.formation, forces, pos, vel, R, omega, acc_cmd, wdot_cmd,
                                                          p.formation.length_rate)  # fmt: skip
        return ref_p, ref_v, ref_a
    r_cg = cable_geometry(forces, s.attachments, s.cable_length_m, s.stiffness)[0]
    update_state(r_cg, p.rcg)
    rate, racc = st.limited_rates(p.rcg.rate, p.rcg.acc)
    return st.formation_references(s.desired_frame, r_cg, des[0], des[1], des[2], des[3], des[4], des[5],
                                   R_frame, pos, vel, omega, acc_cmd, wdot_cmd, rate, racc)  # fmt: skip


@njit
def middle_step(p, scr, istate):  # pragma: no cover - compiled
    """Simulation.allocate on the command in `scr` (the top layer's, or an agent's in its
    place): scr.forces. Returns CODE_ALLOCATED, or CODE_NEED_ALLOC: Python allocates
    (ProxSuite) — `multilift run` then finishes the step in Python."""
    p.line.clock[0] = scr.t[0]
    if not _allocate(p, scr.wrench, scr.forces):
        return CODE_NEED_ALLOC
    p.pid.hold[0] = False  # = control_bottom: the integrators run on a feasible answer
    return CODE_ALLOCATED


@njit
def formation_step(p, scr, istate):  # pragma: no cover - compiled
    """Simulation.control_bottom up to the helicopters' inversion, from scr.forces: the
    formation's references, heading, feed-forward and (li2014) the measured inputs, all
    left in `scr` (the bottom layer's inputs). Returns CODE_BOTTOM_READY."""
    mj, s = p.mj, p.step
    des, forces = scr.des, scr.forces
    scr.R_frame[:, :] = st.allocation_frame(s.desired_frame, des[3], scr.R)
    ref_p, ref_v, ref_a = _formation(p, forces, des, scr.R_frame, scr.pos, scr.vel, scr.R, scr.omega, scr.acc, scr.wdot)
    escape_references(p.escape, scr.t[0], des[0], des[1], des[2], ref_p, ref_v, ref_a)
    scr.ref_p[:, :] = ref_p
    scr.ref_v[:, :] = ref_v
    scr.ref_a[:, :] = ref_a
    st.hold_heading(des[1], s.heading)
    scr.v_air[:, :] = scr.heli_vel - s.heli_wind
    scr.f_ff[:, :] = st.cable_feedforward(s.measured_feedforward, s.has_cmd_force,
                                          st.cable_forces_ned(scr.tension, scr.dirn), s.cmd_force)  # fmt: skip
    st.store_commanded_forces(forces, scr.R_frame, s.cmd_force, s.has_cmd_force)
    if p.li2014:
        scr.filtered[:, :] = st.filtered_commands(mj.qpos, mj.act, mj.rotor_q, mj.thrust_actadr)
        scr.acc_h[:, :] = st.helicopter_acceleration(mj.qacc, mj.heli_v)
    return CODE_BOTTOM_READY


@njit
def bottom_step(p, scr):  # pragma: no cover - compiled
    """The helicopters' inversion and the command-filter lead on the inputs in `scr`:
    scr.cmds (ψ, θ, φ, T)."""
    s = p.step
    if p.li2014:
        phi, theta, thrust = incremental_commands(p.incremental, scr.ref_p, scr.ref_v, scr.ref_a, scr.heli_pos,
                                                  scr.heli_vel, scr.acc_h, scr.filtered)  # fmt: skip
    else:
        phi, theta, thrust = invert_commands(p.heli, scr.ref_p, scr.ref_v, scr.ref_a, scr.heli_pos, scr.heli_vel, scr.f_ff,
                                             scr.v_air, s.heading)  # fmt: skip
    cmds = st.pack_commands(s.heading, theta, phi, thrust)
    if p.heli.lead.on:  # = CommandFilterInverse.__call__
        update_state(cmds, p.heli.lead.diff)
        lead_terms(cmds, p.heli.lead.c1, p.heli.lead.c2, p.heli.lead.diff.rate, p.heli.lead.diff.acc)
    scr.cmds[:, :] = cmds


@njit
def physics_step(p, scr, istate):  # pragma: no cover - compiled
    """The step's end from scr.cmds (the bottom layer's, or an agent's in its place):
    command noise, d.ctrl, the record, the physics sub-steps. Returns CODE_STEPPED
    (istate[I_STEP] advanced); scr.sub_min: each cable's lowest tension in the sub-steps."""
    mj, hk, rs = p.mj, p.hook, p.rec
    t, des, tension = scr.t[0], scr.des, scr.tension
    if p.step.noise_on:
        st.add_command_noise(scr.cmds, p.noise, p.step.noise_std)
    st.write_controls(mj.ctrl, mj.servo_act, mj.thrust_act, scr.cmds)
    # ---- Recorder.record ----
    track_extremes(t, tension, rs.t_loss, rs.max_tension, rs.min_tension, hk.active)
    step = istate[I_STEP]
    if step % rs.every == 0:
        k = istate[I_REC_K]
        record_sample(rs, k, t, scr.pos, scr.vel, scr.euler, scr.omega, des[0], des[3], scr.heli_pos, scr.heli_vel,
                      tension, scr.wind, mj.qpos, hk.out_aero, scr.ref_p, scr.forces, scr.wrench, not p.pid.hold[0], True)  # fmt: skip
        istate[I_REC_K] = k + 1
    # ---- Simulation.physics_substeps ----
    scr.sub_min[:] = np.inf
    mj_step2(mj.m_ptr, mj.d_ptr)
    for _ in range(mj.n_sub - 1):
        mj_step1(mj.m_ptr, mj.d_ptr)
        hook_kernel(hk)
        track_extremes(_mj_time(mj), hk.out_tension, rs.t_loss, rs.max_tension, rs.min_tension, hk.active)
        np.minimum(scr.sub_min, hk.out_tension, scr.sub_min)
        mj_step2(mj.m_ptr, mj.d_ptr)
    istate[I_STEP] = step + 1
    return CODE_STEPPED


@njit
def lower_step(p, scr, istate):  # pragma: no cover - compiled
    """The step after its allocation: formation, bottom layer, physics (CODE_STEPPED)."""
    formation_step(p, scr, istate)
    bottom_step(p, scr)
    return physics_step(p, scr, istate)


@njit
def end_step(p, scr, istate):  # pragma: no cover - compiled
    """The step after its top layer: allocation, then `lower_step`. Returns CODE_STEPPED,
    or CODE_NEED_ALLOC (Python allocates and finishes the step)."""
    code = middle_step(p, scr, istate)
    if code != CODE_ALLOCATED:
        return code
    return lower_step(p, scr, istate)
