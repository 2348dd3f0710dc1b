"""A dm_control reinforcement-learning environment: one controller layer is the action.

API
---
``env = load(scenario, layer="wrench", overrides=None, seed=None, reward=None)``
returns a :class:`dm_control.rl.control.Environment` (the ``dm_env`` interface:
``reset()``, ``step(action)``, ``action_spec()``, ``observation_spec()``). The agent's
action replaces one layer of the project's three-layer controller (SPEC §3); the layers
above it keep running and supply its reference in the observation, the layers below
it stay the project's controllers:

=======================  ==============================================  ============================
layer                    action (clipped to ``action_spec()``)            still run by the project
=======================  ==============================================  ============================
``wrench``               (6,) [F (N); M (N·m)] at the payload CG, in the  allocation, formation,
                         allocation frame ``wrench_frame`` (below)         helicopter control, lead
``cable_forces``         (N, 3) force of each cable on the payload, N,    formation, helicopter
                         allocation frame; rows scaled to ≤ T_max          control, lead
``helicopter_commands``  (N, 4) per helicopter (ψ, θ, φ, T): rad, rad,    (nothing: the actuators'
                         rad, N — the command-filter inputs (the project   command filters and the
                         controller's output after its lead)               command noise)
=======================  ==============================================  ============================

Action bounds (a box; the physical limits they stand for):

* ``wrench``: the box around every wrench N cables within ``control.tension_max_N``
  (T_max) can make: |F_x|, |F_y| ≤ N·T_max, −N·T_max ≤ F_z ≤ 0 (cables only pull up:
  FRD z is down), |M_k| ≤ N·T_max·max|g_i|.
* ``cable_forces``: |F_ix|, |F_iy| ≤ T_max, −T_max ≤ F_iz ≤ 0; a row longer than T_max
  is also scaled back to T_max (the tension limit is a ball).
* ``helicopter_commands``: ψ ∈ [−π, π]; θ, φ within ±min(2·heli_max_tilt_deg, 85°)
  (the project's controller limits its *outer-loop* tilt to ``heli_max_tilt_deg``; its
  command-filter lead goes beyond that, e.g. 31.7° for a 30° limit in 10 m/s wind);
  0 ≤ T ≤ 2·(m_h g + T_max) — an *estimate*: twice the thrust that hovers a helicopter
  with a fully loaded cable.

A non-finite action, or one of the wrong shape, raises ValueError.

The allocation frame ``wrench_frame`` is the payload body frame (FRD) the project's
top layer and formation work in: the *desired* attitude R(η_d) with the default
``control.formation_reference = "desired"``, the measured one with ``"measured"``.

Observations (an OrderedDict of float64 arrays; N helicopters; NED/FRD, SI, rad)
-------------------------------------------------------------------------------
Every layer:

=========================  ========  =====================================================
name                       shape     meaning
=========================  ========  =====================================================
payload_pos                (3,)      payload CG, NED, m
payload_vel                (3,)      payload CG velocity, NED, m/s
payload_euler              (3,)      (φ, θ, ψ), 3-2-1, rad
payload_omega              (3,)      body rates, FRD, rad/s
payload_pos_des            (3,)      trajectory reference, NED, m
payload_vel_des            (3,)      NED, m/s
payload_acc_des            (3,)      NED, m/s²
payload_euler_des          (3,)      rad
payload_euler_rate_des     (3,)      rad/s
payload_euler_acc_des      (3,)      rad/s²
heli_pos                   (N, 3)    helicopter CGs, NED, m
heli_vel                   (N, 3)    NED, m/s
heli_air_vel               (N, 3)    helicopter velocity relative to the air its drag sees, NED, m/s
cable_tension              (N,)      cable tension (spring + gated damping), N
cable_direction            (N, 3)    unit vectors payload attachment → helicopter, NED
wind                       (3,)      wind at the payload (mean + Dryden gust), NED, m/s
wrench_frame               (3, 3)    rotation FRD → NED of the allocation frame
wrench_ref                 (6,)      [F; M] the project's top layer commands, allocation frame
=========================  ========  =====================================================

``helicopter_commands`` adds the outputs of the allocation and formation layers:
``cable_force_ref`` (N, 3) allocated cable forces, allocation frame, N;
``heli_pos_ref``, ``heli_vel_ref``, ``heli_acc_ref`` (N, 3) helicopter references, NED;
``heli_heading_ref`` (N,) commanded heading ψ, rad; ``heli_cable_force_ff`` (N, 3) the
cable-force feed-forward of the project's inversion, NED, N (measured or previously
commanded, per ``control.cable_force_feedforward``).

The state arrays are those after the first physics evaluation of the control step
(the same sample ``multilift run`` records). Non-finite entries — only possible in the
final observation of an episode that ended with a non-finite state — are replaced by 0.

Reward
------
Per control step, at the state reached (e_p position error, e_η Euler-angle error,
both Euclidean norms as in SPEC §5)::

    r = −Δt_c · ( min(e_p, e_p,max)/pos_scale + min(e_η, e_η,max)/att_scale
                  + slack_penalty · n_slack )

with ``RewardConfig`` defaults pos_scale = 1 m, att_scale = 5°, slack_penalty = 10, the
stability thresholds e_p,max, e_η,max of the scenario, and n_slack the number of cables
whose tension reached 0 at any physics step of the control step after
``stability.tension_loss_after_s`` (the SPEC §5 stability-code-0.5 event). The return is
thus an error-time integral (m·s + 5°·s + 10·slack-cable·s), 0 at best. An episode that
ends unstable also gets, on its last step, the worst per-step reward for every control
step it did not fly, so ending early never pays.

Termination
-----------
Discount 0 when the state is unstable by SPEC §5 stability code 1 (non-finite state,
MuJoCo warning, position error above ``stability.max_pos_err_m``, attitude error above
``stability.max_att_err_deg``; checked every control step — ``multilift run`` looks at
MuJoCo's warnings every 25 steps); discount 1 at the time limit ``sim.duration_s``
(round(duration/Δt_c) steps, as ``multilift run``). ``env.task.exit_status`` says why
in words (:class:`multilift_mj.run.ExitStatus`).

Stepping
--------
The physics is :class:`MultiliftPhysics`, a ``dm_control.mujoco.Physics`` that wraps the
episode's :class:`~multilift_mj.run.Simulation`'s own ``MjModel``/``MjData`` (the same
objects, so the model is the one ``multilift run`` compiles, by construction). One
Simulation serves every episode: ``Simulation.reset(seed)`` returns it to the state of a
fresh build, bit for bit, keeping the MuJoCo model, so an episode costs only its steps. Each
control step is what one iteration of ``Simulation.run`` does, split at the point where
the action enters:

* ``Task.after_step`` (and ``initialize_episode``, after ``mj_step1``): sample the wind,
  run the force hook, observe, sample the trajectory, check stability, run the layers
  above the action (they own state — integrators, filters, warm starts — so they run
  exactly once per control step, here);
* ``Task.before_step``: the action and the layers below it write ``d.ctrl``;
* ``MultiliftPhysics.step(n_sub)``: ``mj_step2`` (finishing the physics step whose
  ``mj_step1`` and hook ran before the observation), then (n_sub − 1) ×
  [``mj_step1``, hook, ``mj_step2``], then ``mj_step1`` for the next control step —
  dm_control's ``legacy_step`` contract (position- and velocity-dependent fields are
  up to date after a step) with the project's force hook in every physics step.

The layers run are the Simulation's own objects: ``Simulation.control`` is called with
the replaced layer swapped for a stand-in of the same interface (``update`` /
``allocate``) that returns the action. With the project's own controller at the chosen
layer (:func:`project_policy`) an episode reproduces ``multilift run`` with the same
seed — same wind and noise draws in the same order — to the last bit (tested; with
``control.formation_reference = "measured"`` to round-off, ~1e-12 m: the formation's
feed-forward accelerations are then derived from the action through m and J). In the
``helicopter_commands`` layer the step's command noise is drawn when the observation
is formed (where ``multilift run`` draws it) and added to the action.

Episodes: episode k (0, 1, …) after ``load`` uses seed ``seed + k`` (``seed`` defaults to
``sim.seed``), so each is ``multilift run --seed`` of that number; controllers, wind and
noise start fresh each episode. ``env.task.seed_next_episode(s)`` makes the next episode
(and those after it: s + 1, …) run with seed s. Through Shimmy's Gymnasium wrapper,
``reset(seed=s)`` (which assigns ``task._random = RandomState(s)``) seeds the next episode
with a number drawn from that generator: the same s, the same episode. For Gymnasium,
:mod:`multilift_mj.gym` is native (``reset(seed=s)`` is ``multilift run --seed s``).
"""

from multilift_mj.env.layers import CABLE_FORCES, HELICOPTER_COMMANDS, LAYERS, WRENCH, action_bounds, observation_shapes
from multilift_mj.env.task import MultiliftPhysics, MultiliftTask, RewardConfig, load, project_policy

__all__ = ["CABLE_FORCES", "HELICOPTER_COMMANDS", "LAYERS", "WRENCH", "MultiliftPhysics", "MultiliftTask", "RewardConfig",
           "action_bounds", "load", "observation_shapes", "project_policy"]  # fmt: skip
