"""The run loop as one compiled kernel: `Simulation.run` without the interpreter.

`sim.Simulation` is the readable definition of a control step (observe → wind → hook →
check → payload PID → allocation → formation → helicopter inversion → lead → noise →
d.ctrl → record → physics sub-steps). This module performs the same steps, calling the
same compiled kernels of each concept (frames, wind, hooks, trajectory, payload,
allocation, formation, helicopter, filters) on the same state arrays, and MuJoCo's
``mj_step1``/``mj_step2`` through its C API, so a whole stretch of control steps costs
one call from Python. Results equal the Python loop's to round-off (tested).

Python keeps what it does better, handed over at step boundaries (or mid-step with the
step's observation in `scratch`):

* step 0 (it starts every filter, the allocator's linearisation and the QP state);
* an allocation the unconstrained shortcut cannot answer (a constraint is active, or a
  fallback): ProxSuite through `CableForceAllocator.allocate`, then the rest of that
  step in Python;
* drawing the next block of normals (wind, command noise);
* every `CHUNK_STEPS` steps: progress callbacks and Ctrl-C (a signal handler runs only
  between kernel calls, so an interrupt never lands inside compiled code);
* the last step, an interrupted one and a failed stability check (final sample).

The MjModel/MjData pointers come from the bindings (`_address`); the C functions are
resolved by name in the libmujoco the bindings loaded (`physics.native`). Nothing here
allocates MuJoCo memory or changes the model.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from multilift_mj import frames
from multilift_mj.constants import THRUST_TIME_CONSTANT_S
from multilift_mj.control import allocation as al
from multilift_mj.control.filters import _update as filtered_derivative_update
from multilift_mj.control.formation import _reference_kinematics, cable_geometry
from multilift_mj.control.helicopter import _thrust_demand, invert_thrust
from multilift_mj.control.payload import PayloadCommand, _pid_step
from multilift_mj.control.trajectory import DesiredState, sample_into
from multilift_mj.jit import njit
from multilift_mj.physics.native import hook_kernel, mj_step1, mj_step2
from multilift_mj.physics.wind import _NOISE_POS, _wind_sample
from multilift_mj.recorder import track_extremes
from multilift_mj.sim import _clip_norm, _errors

#: Control steps between returns to Python (progress, Ctrl-C): 5 s of simulated time.
CHUNK_STEPS = 250

# Return codes of `_run_steps`.
CODE_CHUNK, CODE_REFILL, CODE_HANDOFF, CODE_NEED_ALLOC, CODE_FAILED = range(5)
# Failed-check codes (istate[I_STATUS]) → sim.ExitStatus names.
_FAIL_NAMES = {1: "NONFINITE", 2: "MUJOCO_WARNING", 3: "POSITION_ERROR", 4: "ATTITUDE_ERROR"}
# istate layout
I_STEP, I_NSTEPS, I_REC_K, I_STATUS, I_LAST_CHUNK = range(5)


@njit
def _hook(h, wind_p_mj, wind_h_mj):
    """native.hook_kernel with the argument tuple of `ForceHook.kernel_args`."""
    hook_kernel(
        h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8], h[9], h[10], h[11], h[12], h[13], h[14], h[15], h[16],
        wind_p_mj, wind_h_mj, h[19], h[20], h[21], h[22], h[23], h[24], h[25], h[26], h[27], h[28], h[29], h[30],
        h[31], h[32], h[33], h[34], h[35], h[36],
    )  # fmt: skip


@njit
def _scratch_obs(scr, pos, vel, R, euler, omega, hpos, hvel, wind, des):
    """The step's observation into `scratch` (Python finishes the step from it)."""
    scr[0][:] = pos
    scr[1][:] = vel
    scr[2][:, :] = R
    scr[3][:] = euler
    scr[4][:] = omega
    scr[5][:, :] = hpos
    scr[6][:, :] = hvel
    scr[7][:] = wind
    scr[8][:, :] = des


@njit
def _scratch_cmd(scr, force, moment, wrench, acc, wdot):
    """The step's top-layer command into `scratch`."""
    scr[9][:] = force
    scr[10][:] = moment
    scr[11][:] = wrench
    scr[12][:] = acc
    scr[13][:] = wdot


@njit
def _run_steps(mj, hk, wd, tr, pc, ac, fm, hc, nz, rc, stab, scr, istate):  # pragma: no cover - compiled
    """Control steps from istate[I_STEP] on, until a return code (module docstring)."""
    (m_ptr, d_ptr, time, qpos, qvel, ctrl, warning, pq, pv, heli_q, heli_v, servo_act, thrust_act, n_sub, dt) = mj
    (tension_buf, dir_buf, aero6, wind_p_mj, wind_h_mj) = hk[0], hk[1], hk[2], hk[3], hk[4]
    hargs = hk[5]
    (turb, mean, fallback, dst, dnoise, W20, floor, heli_turb, last) = wd
    (kind, tparams) = tr
    (max_pos, max_att_deg, t_loss) = stab
    (mass, J, gains, vel_f, omega_f, int_p, int_a, rate_alpha, hold, desired_frame) = pc
    (alloc_on, aargs) = ac
    (g, L0, kc, rcg_on, rcg_prev, rcg_rate, rcg_acc, rcg_a, no_angle, rate_lim, acc_lim, heading, hold_speed) = fm
    (m_h, kp_h, kd_h, max_tilt, half_rho_fe, lead_on, c1, c2, lead_prev, lead_rate, lead_acc, lead_a, lead_angle,
     measured_ff, cmd_force, has_cmd_force) = hc  # fmt: skip
    (noise_on, nbuf, npos, nstd) = nz
    (every, b_t, b_pos, b_pos_des, b_vel, b_eul, b_eul_des, b_hpos, b_hpos_des, b_ten, b_fcmd, b_wcmd, b_wind, b_qpos,
     b_omega, b_hvel, b_feas, b_aero, max_t, min_t) = rc  # fmt: skip
    n = heli_q.shape[0]
    kp_p, kd_p, ki_p, kp_a, kd_a, ki_a, lim_p, lim_a = gains[0], gains[1], gains[2], gains[3], gains[4], gains[5], gains[6], gains[7]
    des = np.empty((6, 3))
    heli_w = np.empty((n, 3))
    forces = np.empty((n, 3))
    cmds = np.empty((n, 4))
    dir_ned = np.empty((n, 3))
    zeros_n3 = np.zeros((n, 3))
    while True:
        step = istate[I_STEP]
        # ---- step boundary: reasons to hand back to Python ----
        if step >= istate[I_NSTEPS]:
            return CODE_HANDOFF
        if step - istate[I_LAST_CHUNK] >= CHUNK_STEPS:
            return CODE_CHUNK
        if (turb and dst[_NOISE_POS] + 5 > dnoise.size) or (noise_on and npos[0] + 4 * n > nbuf.size):
            return CODE_REFILL
        # ---- begin_control_step: kinematics, wind, force hook, observation ----
        mj_step1(m_ptr, d_ptr)
        t = time[0]  # d.time (MuJoCo may have reset the data)
        pos, vel, R, euler, omega, hpos, hvel = frames.observe_mj(qpos, qvel, pq, pv, heli_q, heli_v)
        if turb:
            _wind_sample(mean, fallback, dst, dnoise, dt, pos, vel, W20, floor, last)
            wind = last.copy()
        else:
            wind = mean.copy()
        src = last if heli_turb else mean
        for i in range(n):
            for j in range(3):
                heli_w[i, j] = src[j]
        frames.ned_to_mj_into(wind, wind_p_mj)
        frames.ned_to_mj_into(heli_w, wind_h_mj)
        _hook(hargs, wind_p_mj, wind_h_mj)
        tension = tension_buf.copy()
        frames.ned_to_mj_into(dir_buf, dir_ned)
        sample_into(kind, tparams, t, des)
        # ---- Simulation._check ----
        status = 0
        if not (math.isfinite(qpos.sum()) and math.isfinite(qvel.sum())):
            status = 1
        elif warning.any():
            status = 2
        else:
            pos_err, att_err = _errors(des[0], pos, des[3], euler)
            if pos_err > max_pos:
                status = 3
            elif math.degrees(att_err) > max_att_deg:
                status = 4
        if status:
            _scratch_obs(scr, pos, vel, R, euler, omega, hpos, hvel, wind, des)
            istate[I_STATUS] = status
            return CODE_FAILED
        # ---- top layer ----
        R_d = frames.euler_to_dcm_one(des[3])
        R_frame = R_d if desired_frame else R
        force, moment, wrench, acc_cmd, wdot_cmd = _pid_step(
            des[0], des[1], des[2], des[3], des[4], des[5], pos, vel, euler, omega, R_frame,
            vel_f, omega_f, int_p, int_a, rate_alpha, dt, not hold[0],
            mass, J, kp_p, kd_p, ki_p, kp_a, kd_a, ki_a, lim_p, lim_a,
        )  # fmt: skip
        # ---- allocation (Python answers what the shortcut cannot) ----
        if not (alloc_on and al.compiled_allocate(wrench, aargs, forces)):
            _scratch_obs(scr, pos, vel, R, euler, omega, hpos, hvel, wind, des)
            _scratch_cmd(scr, force, moment, wrench, acc_cmd, wdot_cmd)
            return CODE_NEED_ALLOC
        hold[0] = False
        # ---- formation ----
        r_cg = cable_geometry(forces, g, L0, kc)[0]
        if rcg_on:
            filtered_derivative_update(r_cg, rcg_prev, rcg_rate, rcg_acc, rcg_a, dt, no_angle)
            rate = _clip_norm(rcg_rate, rate_lim)
            racc = _clip_norm(rcg_acc, acc_lim)
        else:
            rate = zeros_n3
            racc = zeros_n3
        if desired_frame:
            w_d = frames.euler_rates_to_body_rates(des[3], des[4])
            wd_d = frames.euler_rates_to_body_rates(des[3], des[5])
            ref_p, ref_v, ref_a = _reference_kinematics(r_cg, des[0], des[1], R_d, w_d, des[2], wd_d, rate, racc)
        else:
            ref_p, ref_v, ref_a = _reference_kinematics(r_cg, pos, vel, R, omega, acc_cmd, wdot_cmd, rate, racc)
        # ---- helicopters ----
        if math.hypot(des[1, 0], des[1, 1]) > hold_speed:
            hd = math.atan2(des[1, 1], des[1, 0])
            for i in range(n):
                heading[i] = hd
        v_air = hvel - heli_w
        if measured_ff or not has_cmd_force[0]:
            f_ff = np.empty((n, 3))
            for i in range(n):
                for j in range(3):
                    f_ff[i, j] = tension[i] * dir_ned[i, j]
        else:
            f_ff = cmd_force.copy()
        for i in range(n):
            for j in range(3):
                cmd_force[i, j] = forces[i, 0] * R_frame[j, 0] + forces[i, 1] * R_frame[j, 1] + forces[i, 2] * R_frame[j, 2]
        has_cmd_force[0] = True
        f_th = _thrust_demand(ref_p, ref_v, ref_a, hpos, hvel, f_ff, v_air, m_h, kp_h, kd_h, half_rho_fe)
        phi, theta, thrust = invert_thrust(f_th, heading, max_tilt)
        for i in range(n):
            cmds[i, 0], cmds[i, 1], cmds[i, 2], cmds[i, 3] = heading[i], theta[i], phi[i], thrust[i]
        if lead_on:  # = CommandFilterInverse
            filtered_derivative_update(cmds, lead_prev, lead_rate, lead_acc, lead_a, dt, lead_angle)
            for i in range(n):
                for j in range(3):
                    cmds[i, j] += c1[0, j] * lead_rate[i, j] + c2[0, j] * lead_acc[i, j]
                cmds[i, 3] += THRUST_TIME_CONSTANT_S * lead_rate[i, 3]
        if noise_on:
            k0 = npos[0]
            for i in range(n):
                for j in range(4):
                    cmds[i, j] = cmds[i, j] + nbuf[k0 + 4 * i + j] * nstd[j]
            npos[0] = k0 + 4 * n
        for i in range(n):
            for j in range(3):
                ctrl[servo_act[i, j]] = cmds[i, j]
            ctrl[thrust_act[i]] = cmds[i, 3]
        # ---- Recorder.record ----
        track_extremes(t, tension, t_loss, max_t, min_t)
        if step % every == 0:
            k = istate[I_REC_K]
            b_t[k] = t
            for j in range(3):
                b_pos[k, j] = pos[j]
                b_vel[k, j] = vel[j]
                b_eul[k, j] = euler[j]
                b_omega[k, j] = omega[j]
                b_pos_des[k, j] = des[0, j]
                b_eul_des[k, j] = des[3, j]
                b_wind[k, j] = wind[j]
                b_aero[k, j] = aero6[j]
            for i in range(n):
                b_ten[k, i] = tension[i]
                for j in range(3):
                    b_hpos[k, i, j] = hpos[i, j]
                    b_hvel[k, i, j] = hvel[i, j]
                    b_hpos_des[k, i, j] = ref_p[i, j]
                    b_fcmd[k, i, j] = forces[i, j]
            for j in range(6):
                b_wcmd[k, j] = wrench[j]
            for j in range(qpos.size):
                b_qpos[k, j] = qpos[j]
            b_feas[k] = True
            istate[I_REC_K] = k + 1
        # ---- finish_control_step: the physics sub-steps ----
        mj_step2(m_ptr, d_ptr)
        for _ in range(n_sub - 1):
            mj_step1(m_ptr, d_ptr)
            _hook(hargs, wind_p_mj, wind_h_mj)
            track_extremes(time[0], tension_buf, t_loss, max_t, min_t)
            mj_step2(m_ptr, d_ptr)
        istate[I_STEP] = step + 1


def _compile_expected() -> bool:
    """Whether the next call of `_run_steps` compiles it (not loaded in this process,
    no valid on-disk cache). Uses numba's cache index; False when that is unknown."""
    if _run_steps.signatures:
        return False
    try:
        return not _run_steps._cache._cache_file._load_index()
    except Exception:  # pragma: no cover - numba internals moved
        return False


class FastLoop:
    """Runs a Simulation's control steps 1…n_steps through `_run_steps` (step 0 has run).

    Everything the kernel touches is an array owned by the simulation's parts (their
    state is the kernel's state), gathered once here; Python resumes exactly where the
    kernel stopped.
    """

    def __init__(self, sim, rec, n_steps: int) -> None:
        self.sim, self.rec, self.n_steps = sim, rec, n_steps
        m, d, idx, sc = sim.model, sim.data, sim.idx, sim.sc
        i64 = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
        self.mj = (
            np.uint64(m._address), np.uint64(d._address), sim.time_view, d.qpos, d.qvel, d.ctrl, d.warning.number,
            int(idx.payload_qpos), int(idx.payload_qvel), i64(sim._heli_q), i64(sim._heli_v),
            i64(idx.servo_act), i64(idx.thrust_act), int(sim.n_sub), float(sim.dt_c),
        )  # fmt: skip
        hook = sim.hook
        self.hk = (hook._tension_buf, hook._dir_buf, hook._aero6, hook.wind_payload_mj, hook.wind_heli_mj, hook.kernel_args(d))
        w = sim.wind
        gen = w.dryden
        self.wd = (w.turbulence, np.asarray(w.mean_ned, float), w._fallback, gen.state, gen.noise, gen.W20_mps,
                   gen.airspeed_floor_mps, w.apply_to_helicopters, w._last)  # fmt: skip
        self.tr = (int(sim.trajectory.kind), sim.trajectory.params)
        pc = sim.payload_ctrl
        gains = np.array([pc.kp_p, pc.kd_p, pc.ki_p, pc.kp_a, pc.kd_a, pc.ki_a, pc.lim_p, pc.lim_a], dtype=float)
        desired = sc.control.formation_reference == "desired"
        self.pc = (pc.m, pc.J, gains, pc.vel_f, pc.omega_f, pc.int_p, pc.int_a, float(pc.rate_alpha), pc.hold, desired)
        a = sim.allocator
        self.ac = (a._alpha == sim.alpha, a.kernel_args())
        from multilift_mj.sim import FORMATION_ACC_LIMIT_MPS2, FORMATION_RATE_LIMIT_MPS, HEADING_HOLD_SPEED_MPS

        rd = sim._rcg_diff
        z3 = np.zeros((sim.n, 3))
        self.fm = (sim.g, float(sc.cable.length_m), float(sim.k), rd is not None,
                   rd.prev if rd else z3, rd.rate if rd else z3, rd.acc if rd else z3, rd.a if rd else 1.0,
                   rd.angle if rd else np.zeros(3, np.bool_), FORMATION_RATE_LIMIT_MPS, FORMATION_ACC_LIMIT_MPS2,
                   sim.heading, HEADING_HOLD_SPEED_MPS)  # fmt: skip
        hc = sim.heli_ctrl
        from multilift_mj.constants import AIR_DENSITY, HELI_FLAT_PLATE_AREA_M2

        lead = hc.lead
        z4 = np.zeros((sim.n, 4))
        self.hc = (float(hc.m), float(hc.kp), float(hc.kd), float(hc.max_tilt), 0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2,
                   lead is not None, lead.c1 if lead else np.zeros((1, 3)), lead.c2 if lead else np.zeros((1, 3)),
                   lead.diff.prev if lead else z4, lead.diff.rate if lead else z4, lead.diff.acc if lead else z4,
                   lead.diff.a if lead else 1.0, lead.diff.angle if lead else np.zeros(4, np.bool_),
                   sc.control.cable_force_feedforward == "measured", sim._cmd_force_ned, sim._has_cmd_force)  # fmt: skip
        self.nz = (bool(sim.noise_on), sim.cmd_noise.buf, sim.cmd_noise.pos, sim._noise_std)
        b = rec.buf
        self.rc = (int(rec.every), b["t"], b["payload_pos"], b["payload_pos_des"], b["payload_vel"], b["payload_euler"],
                   b["payload_euler_des"], b["heli_pos"], b["heli_pos_des"], b["tension"], b["cable_force_cmd"],
                   b["wrench_cmd"], b["wind"], b["qpos"], b["payload_omega"], b["heli_vel"], b["alloc_feasible"],
                   b["aero_force_body"], rec.max_tension, rec.min_tension)  # fmt: skip
        self.stab = (float(sc.stability.max_pos_err_m), float(sc.stability.max_att_err_deg), float(rec.t_loss))
        n = sim.n
        self.scr = (np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros(3), np.zeros(3), np.zeros((n, 3)),
                    np.zeros((n, 3)), np.zeros(3), np.zeros((6, 3)),
                    np.zeros(3), np.zeros(3), np.zeros(6), np.zeros(3), np.zeros(3))  # fmt: skip
        self.istate = np.zeros(5, dtype=np.int64)
        self.istate[I_LAST_CHUNK] = 0  # the step progress last ran at (chunk boundaries)

    def _kernel(self, step: int) -> int:
        ist = self.istate
        ist[I_STEP], ist[I_NSTEPS], ist[I_REC_K] = step, self.n_steps, self.rec.k
        code = int(_run_steps(self.mj, self.hk, self.wd, self.tr, self.pc, self.ac, self.fm, self.hc, self.nz, self.rc,
                              self.stab, self.scr, ist))  # fmt: skip
        self.rec.k = int(ist[I_REC_K])
        return code

    def _observation(self):
        """The step's observation (and wind, desired state) the kernel left in `scr`."""
        from multilift_mj.control.payload import PayloadState
        from multilift_mj.sim import Observation

        s, sim = [a.copy() for a in self.scr], self.sim
        pos, vel, R, euler, omega, hpos, hvel, wind, des = s[:9]
        tension = sim.hook.tension.copy()
        obs = Observation(t=sim.data.time, payload=PayloadState(pos=pos, vel=vel, R=R, euler=euler, omega=omega),
                          heli_pos=hpos, heli_vel=hvel, tension=tension,
                          cable_force_ned=tension[:, None] * sim.hook.direction_ned)  # fmt: skip
        sim.hook_wind_heli_ned = sim.wind.helicopter_wind_ned(sim.n)
        return obs, wind, DesiredState(*(des[i].copy() for i in range(6))), PayloadCommand(*s[9:])

    def run(self, progress):
        from multilift_mj.sim import ExitStatus

        sim, rec = self.sim, self.rec
        if sys.stderr.isatty() and _compile_expected():
            print("multilift: compiling the run loop with numba (once per installation, ~15 s)", file=sys.stderr, flush=True)
        step = 1
        while True:
            code = self._kernel(step)
            step = int(self.istate[I_STEP])
            if code == CODE_REFILL:
                sim.wind.dryden.ensure_noise()
                sim.cmd_noise.ensure()
            elif code == CODE_CHUNK:
                self.istate[I_LAST_CHUNK] = step
                if progress is not None:
                    progress(sim.data.time)
            elif code == CODE_FAILED:
                obs, wind, _, _ = self._observation()
                rec.record(step, obs, None, wind)
                return ExitStatus[_FAIL_NAMES[int(self.istate[I_STATUS])]]
            elif code == CODE_NEED_ALLOC:
                # The top layer ran; Python allocates and finishes the step (progress too).
                obs, wind, des, cmd = self._observation()
                sim.finish_step_from(rec, step, obs, des, wind, cmd, progress)
                step += 1
            # At a step boundary now. The last step, or a stop request (Ctrl-C or a
            # callback): the Python step, which records the final sample.
            if code == CODE_HANDOFF or step >= self.n_steps or sim._stop_requested:
                status = sim.python_step(rec, step, self.n_steps, progress)
                if status is not None:
                    return status
                step += 1
