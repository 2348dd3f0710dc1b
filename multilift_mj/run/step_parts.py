"""The compiled control step, written once: its stages, the scratch that carries a
step's numbers across a hand-off, and the hand-off codes (`run.compiled`'s module
docstring has the whole step).

`run_stages` sequences the stages: top (boundary events, kinematics, wind, hook, desired
state, check, top layer) → middle (`_allocate`) → formation (`_references` and the bottom
layer's inputs) → bottom (`_bottom`: the helicopters' inversion and lead) → physics
(`_physics`: noise, d.ctrl, record, physics sub-steps). Between stages a step's numbers
are locals; a call that starts at a later stage reads them from the `Scratch`, one that
stops early leaves them there, where an agent's action can stand in for a layer's
(`run.handoff.SteppedLoop`, the environments). `multilift run` runs whole steps
(`run.compiled._run_steps`). `run_stages` itself is inlined into its callers (the run
loop, `run.handoff.held_stages`, the vector environment's kernel): a call boundary costs
~11-13 µs of passing the parts' ~150 arrays, more than most stages' work (measured on the
hover, `docs/rl.md`). The stage kernels are inlined into `run_stages` (numba IR):
measured on transport_4heli, ~8 % slower than the former hand-written loop body (stages
that each took the loop's whole `LoopParts` ran it at half speed: a reference count per
array per call).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from multilift_mj import frames
from multilift_mj.control import allocation as al
from multilift_mj.control import ground_phases as gp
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
from multilift_mj.estimation.estimator import estimate_step
from multilift_mj.jit import njit, njit_inline
from multilift_mj.physics.native import MJSTATE_TIME, hook_kernel, mj_getState, mj_step1, mj_step2
from multilift_mj.physics.wind import wind_needs_noise, wind_step
from multilift_mj.run import step as st
from multilift_mj.run.recorder import record_sample, track_extremes

#: Control steps between returns to Python (progress, Ctrl-C): 5 s of simulated time.
CHUNK_STEPS = 250

# Return codes of `run_stages` (CODE_EVENT: a fault event is due at this step boundary;
# CODE_READY: the top layer ran; CODE_STEPPED: the step ended).
CODE_CHUNK, CODE_REFILL, CODE_HANDOFF, CODE_NEED_ALLOC, CODE_FAILED, CODE_EVENT, CODE_READY, CODE_STEPPED = range(8)
#: Codes of the step's inner stages: allocated, the bottom layer's inputs ready, the commands ready.
CODE_ALLOCATED, CODE_BOTTOM_READY, CODE_COMMANDED = 8, 9, 10
# istate layout
I_STEP, I_NSTEPS, I_REC_K, I_STATUS, I_LAST_CHUNK, I_NEXT_EVENT = range(6)
#: I_NEXT_EVENT when no event is left.
NO_EVENT = 1 << 62


class Scratch(NamedTuple):
    """A step's numbers across a hand-off: the observation, the top layer's command, the
    allocation, the bottom layer's inputs and the commands (`run_stages`)."""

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
    # What the controllers read of the payload (`estimation.mode`: the estimate; else the truth above)
    c_pos: np.ndarray
    c_vel: np.ndarray
    c_R: np.ndarray
    c_euler: np.ndarray
    c_omega: np.ndarray

    @staticmethod
    def empty(n: int) -> "Scratch":
        z3 = lambda: np.zeros(3)  # noqa: E731
        n3 = lambda: np.zeros((n, 3))  # noqa: E731
        return Scratch(z3(), z3(), np.zeros((3, 3)), z3(), z3(), n3(), n3(), z3(), np.zeros((6, 3)), z3(), z3(), np.zeros(6),
                       z3(), z3(), np.zeros(1), np.zeros(n), n3(), np.full(n, np.inf), n3(), np.zeros((3, 3)), n3(), n3(),
                       n3(), n3(), n3(), np.zeros((n, 4)), n3(), np.zeros((n, 4)), z3(), z3(), np.zeros((3, 3)), z3(),
                       z3())  # fmt: skip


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


#: The step's stages, in order (`run_stages` runs a range of them).
ST_TOP, ST_MIDDLE, ST_FORMATION, ST_BOTTOM, ST_PHYSICS = range(5)


@njit_inline
def _boundary(s, wind_state, noise, n, istate):  # pragma: no cover - compiled
    """The step boundary's reasons to hand back to Python: a return code, or -1."""
    step = istate[I_STEP]
    if step >= istate[I_NSTEPS]:
        return CODE_HANDOFF
    if step >= istate[I_NEXT_EVENT]:
        return CODE_EVENT
    if step - istate[I_LAST_CHUNK] >= CHUNK_STEPS:
        return CODE_CHUNK
    if wind_needs_noise(wind_state) or (s.noise_on and st.noise_needs_refill(noise, 4 * n)):
        return CODE_REFILL
    return -1


@njit_inline
def _observe(mj, s, hk, wind_state, warp, trajectory_kind, trajectory_params, gparams, trim,
             scr):  # pragma: no cover - compiled
    """Simulation.begin_control_step: kinematics, wind, the force hook (scr.tension,
    scr.dirn), the desired state (scr.des); returns the time and the observation."""
    mj_step1(mj.m_ptr, mj.d_ptr)
    t = _mj_time(mj)  # MuJoCo may have reset the data, time included
    pos, vel, R, euler, omega, hpos, hvel = frames.observe_mj(mj.qpos, mj.qvel, mj.payload_qpos, mj.payload_qvel,
                                                              mj.heli_q, mj.heli_v)  # fmt: skip
    wind = wind_step(wind_state, t, mj.dt, pos, vel, s.heli_wind)
    st.set_hook_wind(wind, s.heli_wind, hk.wind_p, hk.wind_h)
    hook_kernel(hk)
    scr.tension[:] = hk.out_tension
    frames.ned_to_mj_into(hk.out_dir, scr.dirn)
    des = scr.des
    tau, sig, sigd = warp_time(warp, t)  # = TrimmedTrajectory.sample
    if trajectory_kind == gp.KIND_GROUND:  # = GroundTrajectory.sample
        gp.ground_sample_into(trajectory_params, gparams, tau, des)
    else:
        sample_into(trajectory_kind, trajectory_params, tau, des)
    warp_desired(des, sig, sigd)
    trim_desired(des, trim, t)
    return t, pos, vel, R, euler, omega, hpos, hvel, wind


@njit_inline
def _allocate(line, li2014, cone, cone_alpha, alloc_on, alloc, alloc_idx, t, wrench, forces_alloc,
              forces):  # pragma: no cover - compiled
    """Simulation.allocate on `wrench` into `forces` (body; `forces_alloc`: the allocator's
    cables); False: Python allocates."""
    line.clock[0] = t
    if line.on[0]:  # a support left on a line (= ReducedAllocator.allocate); Python flags an answer out of bounds
        allocated = line_allocate(line, wrench, forces_alloc)
    elif li2014:
        allocated = cone_allocate(cone, wrench, cone_alpha, forces_alloc)
    else:
        allocated = alloc_on and al.compiled_allocate(wrench, alloc, forces_alloc)
    if allocated:
        scatter_forces(forces_alloc, alloc_idx, forces)  # = ReducedAllocator.allocate
    return allocated


@njit_inline
def _references(s, li2014, formation, rcg, escape, t, des, forces, pos, vel, R, omega, R_frame, acc,
                wdot):  # pragma: no cover - compiled
    """Simulation.control_bottom's formation: the helicopters' references (p, v, a)."""
    if li2014:
        stretch_rate_update(formation, commanded_lengths(formation, forces))
        ref_p, ref_v, ref_a, _, _, _ = measured_formation(formation, forces, pos, vel, R, omega, acc, wdot,
                                                          formation.length_rate)  # fmt: skip
    else:
        r_cg = cable_geometry(forces, s.attachments, s.cable_length_m, s.stiffness)[0]
        update_state(r_cg, rcg)
        rate, racc = st.limited_rates(rcg.rate, rcg.acc)
        ref_p, ref_v, ref_a = st.formation_references(s.desired_frame, r_cg, des[0], des[1], des[2], des[3], des[4], des[5],
                                                      R_frame, pos, vel, omega, acc, wdot, rate, racc)  # fmt: skip
    escape_references(escape, t, des[0], des[1], des[2], ref_p, ref_v, ref_a)
    return ref_p, ref_v, ref_a


@njit_inline
def _bottom(s, li2014, heli, incremental, ref_p, ref_v, ref_a, hpos, hvel, f_ff, v_air, filtered,
            acc_h):  # pragma: no cover - compiled
    """The helicopters' inversion and the command-filter lead: the commands (ψ, θ, φ, T)."""
    if li2014:
        phi, theta, thrust = incremental_commands(incremental, ref_p, ref_v, ref_a, hpos, hvel, acc_h, filtered)
    else:
        phi, theta, thrust = invert_commands(heli, ref_p, ref_v, ref_a, hpos, hvel, f_ff, v_air, s.heading)
    cmds = st.pack_commands(s.heading, theta, phi, thrust)
    lead = heli.lead
    if lead.on:  # = CommandFilterInverse.__call__
        update_state(cmds, lead.diff)
        lead_terms(cmds, lead.c1, lead.c2, lead.diff.rate, lead.diff.acc)
    return cmds


@njit_inline
def _physics(mj, s, hk, rs, noise, integrating, scr, istate, t, pos, vel, euler, omega, hpos, hvel, wind, ref_p,
             forces, wrench, cmds, track_min, ground_on, gk):  # pragma: no cover - compiled
    """The step's end: command noise, d.ctrl, the record, the physics sub-steps (with
    `track_min`, scr.sub_min: each cable's lowest tension in the later ones, for an agent's
    reward; `ground_on`: the ground phases' tension extremes and, after them, the contact
    force, = GroundPhases.track and after_physics); istate[I_STEP] advanced."""
    des, tension = scr.des, scr.tension
    if s.noise_on:
        st.add_command_noise(cmds, noise, s.noise_std)
    st.write_controls(mj.ctrl, mj.servo_act, mj.thrust_act, cmds)
    # ---- Recorder.record ----
    track_extremes(t, tension, rs.t_loss, rs.max_tension, rs.min_tension, hk.active)
    if ground_on:
        gp.ground_track(gk, tension, hk.active)
    step = istate[I_STEP]
    if step % rs.every == 0:
        k = istate[I_REC_K]
        record_sample(rs, k, t, pos, vel, euler, omega, des[0], des[3], hpos, hvel, tension, wind, mj.qpos, hk.out_aero,
                      ref_p, forces, wrench, integrating, True)  # fmt: skip
        istate[I_REC_K] = k + 1
    # ---- Simulation.physics_substeps ----
    sub_min = scr.sub_min
    sub_min[:] = np.inf
    mj_step2(mj.m_ptr, mj.d_ptr)
    for _ in range(mj.n_sub - 1):
        mj_step1(mj.m_ptr, mj.d_ptr)
        hook_kernel(hk)
        track_extremes(_mj_time(mj), hk.out_tension, rs.t_loss, rs.max_tension, rs.min_tension, hk.active)
        if ground_on:
            gp.ground_track(gk, hk.out_tension, hk.active)
        if track_min:
            for i in range(sub_min.shape[0]):
                sub_min[i] = min(sub_min[i], hk.out_tension[i])
        mj_step2(mj.m_ptr, mj.d_ptr)
    if ground_on:
        gp.set_contact(gk.ps, mj.sensordata[mj.touch_adr])
    istate[I_STEP] = step + 1


@njit_inline
def _keep_view(scr, cv):  # pragma: no cover - compiled
    """What the controllers read of the payload (pos, vel, R, euler, omega) into `scr`."""
    scr.c_pos[:] = cv[0]
    scr.c_vel[:] = cv[1]
    scr.c_R[:, :] = cv[2]
    scr.c_euler[:] = cv[3]
    scr.c_omega[:] = cv[4]


@njit_inline
def _keep_top(scr, t, pos, vel, R, euler, omega, hpos, hvel, wind, cv, R_frame, force, moment, wrench, acc,
              wdot):  # pragma: no cover - compiled
    """The step's observation, the controllers' view of the payload (`cv`) and the top
    layer's command into `scr`, for a hand-off."""
    scr.t[0] = t
    _keep_observation(scr, pos, vel, R, euler, omega, hpos, hvel, wind, scr.des)
    _keep_view(scr, cv)
    scr.R_frame[:, :] = R_frame
    _keep_command(scr, force, moment, wrench, acc, wdot)


@njit_inline
def _keep_lower(scr, ref_p, ref_v, ref_a, f_ff, v_air, filtered, acc_h):  # pragma: no cover - compiled
    """The bottom layer's inputs into `scr`, for a hand-off."""
    scr.ref_p[:, :] = ref_p
    scr.ref_v[:, :] = ref_v
    scr.ref_a[:, :] = ref_a
    scr.f_ff[:, :] = f_ff
    scr.v_air[:, :] = v_air
    scr.filtered[:, :] = filtered
    scr.acc_h[:, :] = acc_h


@njit_inline
def run_stages(p, scr, istate, first, last, loop):  # pragma: no cover - compiled
    """The compiled control step, written once: its stages `first`…`last` (ST_*), then,
    with `loop`, whole steps until a return code. Between stages the step's numbers are
    locals; a stage range that starts late reads them from `scr`, one that stops early
    leaves them there (where an agent's action may stand in for a layer's).

    Returns CODE_READY (after ST_TOP), CODE_ALLOCATED (ST_MIDDLE), CODE_BOTTOM_READY
    (ST_FORMATION), CODE_COMMANDED (ST_BOTTOM), CODE_STEPPED (ST_PHYSICS), or a hand-off:
    a step-boundary reason (CODE_HANDOFF, CODE_EVENT, CODE_CHUNK, CODE_REFILL), a failed
    check (CODE_FAILED) or an allocation for Python (CODE_NEED_ALLOC)."""
    mj, s, hk, pid, li2014 = p.mj, p.step, p.hook, p.pid, p.li2014
    n = mj.heli_q.shape[0]
    des, tension, dirn, forces = scr.des, scr.tension, scr.dirn, scr.forces
    forces_alloc = np.empty((p.alloc_idx.shape[0], 3))  # the allocator's cables
    while True:
        code = -1
        if first <= ST_TOP:
            code = _boundary(s, p.wind, p.noise, n, istate)
            if code >= 0:
                return code
            t, pos, vel, R, euler, omega, hpos, hvel, wind = _observe(mj, s, hk, p.wind, p.warp, p.trajectory_kind,
                                                                      p.trajectory_params, p.ground.gparams, p.trim,
                                                                      scr)  # fmt: skip
            if p.est_on:  # = Simulation.estimate: what the controllers read of the payload
                cpos, cvel, cR, ceuler, comega = estimate_step(p.est, istate[I_STEP], pos, vel, R)
            else:
                cpos, cvel, cR, ceuler, comega = pos, vel, R, euler, omega
            status = st.check_state(mj.qpos, mj.qvel, mj.warning, des[0], des[3], pos, euler, s.max_pos_err_m,
                                    s.max_att_err_deg)  # fmt: skip
            if status:  # = Simulation.check
                _keep_observation(scr, pos, vel, R, euler, omega, hpos, hvel, wind, des)
                _keep_view(scr, (cpos, cvel, cR, ceuler, comega))
                istate[I_STATUS] = status
                return CODE_FAILED
            # = GroundPhases.control: a phase that sets the cable forces itself (top layer, allocator idle)
            phase_forces = p.ground_on and gp.force_driven(gp.ground_control(p.ground, t, mj.dt, tension, cpos, cvel,
                                                                             ceuler, p.trim.on))  # fmt: skip
            if phase_forces:
                f = p.ground.ps.fstate
                R_frame = frames.euler_to_dcm_one(f[gp.F_ANCHOR + 3 : gp.F_ANCHOR + 6])  # the anchor's attitude
                force, moment, wrench, acc, wdot = np.zeros(3), np.zeros(3), np.zeros(6), np.zeros(3), np.zeros(3)
                code = CODE_ALLOCATED  # (the environments refuse [ground]: a loop run's step goes on)
            else:
                R_frame = st.allocation_frame(s.desired_frame, des[3], cR)  # = Simulation.control_top
                force, moment, wrench, acc, wdot = pid_update(pid, des[0], des[1], des[2], des[3], des[4], des[5], cpos,
                                                              cvel, ceuler, comega, R_frame, pid.rate_alpha)  # fmt: skip
                code = CODE_READY
        else:
            phase_forces = False
            t, pos, vel, R, euler, omega, hpos, hvel, wind = scr.t[0], scr.pos, scr.vel, scr.R, scr.euler, scr.omega, \
                scr.heli_pos, scr.heli_vel, scr.wind  # fmt: skip
            R_frame, force, moment, wrench, acc, wdot = scr.R_frame, scr.force, scr.moment, scr.wrench, scr.acc, scr.wdot
            cpos, cvel, cR, ceuler, comega = scr.c_pos, scr.c_vel, scr.c_R, scr.c_euler, scr.c_omega
        if code < 0 and first <= ST_MIDDLE or code == CODE_READY and last > ST_TOP:
            if not _allocate(p.line, li2014, p.cone, p.cone_alpha, p.alloc_on, p.alloc, p.alloc_idx, t, wrench, forces_alloc,
                             forces):
                code = CODE_NEED_ALLOC
            else:
                pid.hold[0] = False  # = control_bottom: the integrators run on a feasible answer
                code = CODE_ALLOCATED
        if code == CODE_READY or code == CODE_NEED_ALLOC or code == CODE_ALLOCATED and last == ST_MIDDLE:
            if first <= ST_TOP:
                _keep_top(scr, t, pos, vel, R, euler, omega, hpos, hvel, wind, (cpos, cvel, cR, ceuler, comega), R_frame,
                          force, moment, wrench, acc, wdot)  # fmt: skip
            return code
        if first <= ST_FORMATION:  # = Simulation.control_bottom up to the inversion
            if phase_forces:  # = GroundPhases._force_driven_step
                ref_p, ref_v, ref_a = gp.ground_references(p.ground, s.attachments, R_frame, forces)
                escape_references(p.escape, t, des[0], des[1], des[2], ref_p, ref_v, ref_a)
            else:
                ref_p, ref_v, ref_a = _references(s, li2014, p.formation, p.rcg, p.escape, t, des, forces, cpos, cvel, cR,
                                                  comega, R_frame, acc, wdot)  # fmt: skip
            st.hold_heading(des[1], s.heading)
            v_air = hvel - s.heli_wind
            f_ff = st.cable_feedforward(s.measured_feedforward, s.has_cmd_force, st.cable_forces_ned(tension, dirn),
                                        s.cmd_force)  # fmt: skip
            st.store_commanded_forces(forces, R_frame, s.cmd_force, s.has_cmd_force)
            filtered, acc_h = scr.filtered, scr.acc_h
            if li2014:
                filtered = st.filtered_commands(mj.qpos, mj.act, mj.rotor_q, mj.thrust_actadr)
                acc_h = st.helicopter_acceleration(mj.qacc, mj.heli_v)
        else:
            ref_p, ref_v, ref_a, f_ff, v_air = scr.ref_p, scr.ref_v, scr.ref_a, scr.f_ff, scr.v_air
            filtered, acc_h = scr.filtered, scr.acc_h
        if first <= ST_BOTTOM and last > ST_FORMATION:
            cmds = _bottom(s, li2014, p.heli, p.incremental, ref_p, ref_v, ref_a, hpos, hvel, f_ff, v_air, filtered, acc_h)
        else:
            cmds = scr.cmds
        if last < ST_PHYSICS:
            if first <= ST_TOP:
                _keep_top(scr, t, pos, vel, R, euler, omega, hpos, hvel, wind, (cpos, cvel, cR, ceuler, comega), R_frame,
                          force, moment, wrench, acc, wdot)  # fmt: skip
            if first <= ST_FORMATION:
                _keep_lower(scr, ref_p, ref_v, ref_a, f_ff, v_air, filtered, acc_h)
            if last == ST_FORMATION:
                return CODE_BOTTOM_READY
            scr.cmds[:, :] = cmds
            return CODE_COMMANDED
        _physics(mj, s, hk, p.rec, p.noise, phase_forces or not pid.hold[0], scr, istate, t, pos, vel, euler, omega, hpos,
                 hvel, wind, ref_p, forces, wrench, cmds, not loop, p.ground_on, p.ground)  # fmt: skip
        if not loop:
            if first <= ST_TOP:
                _keep_top(scr, t, pos, vel, R, euler, omega, hpos, hvel, wind, (cpos, cvel, cR, ceuler, comega), R_frame,
                          force, moment, wrench, acc, wdot)  # fmt: skip
            if first <= ST_FORMATION:
                _keep_lower(scr, ref_p, ref_v, ref_a, f_ff, v_air, filtered, acc_h)
            if first <= ST_BOTTOM:
                scr.cmds[:, :] = cmds
            return CODE_STEPPED
        first = ST_TOP
