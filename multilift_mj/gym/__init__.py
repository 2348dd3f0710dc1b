"""Gymnasium environments: one controller layer of a scenario, as a residual on the
project's own controller (needs ``gymnasium``: the ``dev`` extra, or ``pip install gymnasium``).

Importing this package registers the ids (``gymnasium.make("multilift_mj.gym:multilift/
Hover-v0")`` imports it for you)::

    import gymnasium, multilift_mj.gym
    env = gymnasium.make("multilift/Hover-v0", layer="wrench", sim__duration_s=20.0)
    obs, info = env.reset(seed=3)          # exactly `multilift run hover_mc_cable_angle --seed 3`
    obs, r, terminated, truncated, info = env.step(env.action_space.sample())

==========================  ==========================  =============================================
id                          scenario                    what it is
==========================  ==========================  =============================================
``multilift/Hover-v0``      ``hover_mc_cable_angle``    4 helicopters hold 2000 kg in 10 m/s wind +
                                                        Dryden turbulence, command noise; 120 s
``multilift/StepGust4-v0``  ``step_gust_4heli``         4 helicopters, 6500 kg; 10 m/s step gust at 20 s
``multilift/Transport4-v0`` ``transport_4heli``         4 helicopters carry 6500 kg 3225 m north; 520 s
``multilift/Transport6-v0`` ``transport_6heli``         6 helicopters carry 9500 kg 3225 m north; 520 s
==========================  ==========================  =============================================

Keyword arguments of `MultiliftEnv` (and of ``gymnasium.make``): ``layer`` (``wrench`` |
``cable_forces`` | ``helicopter_commands``), ``overrides`` / scenario keys as keywords,
``seed``, ``residual_scale``, ``observation`` (``features`` | ``dict``), ``reward``,
``render_mode`` (None | ``rgb_array``), ``render_size``, ``camera``.

Action: a flat ``Box(-1, 1)`` float32 — 6, 3N or 4N entries — a *residual* on the
project's own command at that layer, ``c = c_project + f·u ⊙ a`` (scales in
`multilift_mj.gym.residual`; f = ``residual_scale`` = 0.1: ±10 % of the payload's weight
per wrench force axis, …). Action 0 is the project's controller: zero actions reproduce
``multilift run --seed`` bit for bit.

Observation: flat float32 task features (errors in the allocation frame, rates, wind,
tensions, the project's command), or ``observation="dict"``: the dm_env observation in
physical units (`multilift_mj.gym.observation`).

Reward: the dm_env task's (`multilift_mj.env`): per control step
−Δt·(min(e_p, e_p,max)/1 m + min(e_η, e_η,max)/5° + 10·slack cables), and on an unstable
ending the worst per-step reward for each step not flown. The return is minus an
error-time integral (m·s + 5°·s + 10·slack-cable·s), 0 at best.

Episodes end ``terminated`` on the stability check (SPEC §5 code 1: non-finite state,
MuJoCo warning, position error > ``stability.max_pos_err_m``, attitude error >
``stability.max_att_err_deg``; ``info["exit_status"]`` says which) and ``truncated`` at
``sim.duration_s`` (``gymnasium.make(..., max_episode_steps=k)`` truncates earlier).

Seeding: ``reset(seed=s)`` runs the episode with scenario seed s (wind, turbulence and
command noise), ``multilift run --seed s``; ``reset()`` draws the next episode's seed from
a generator seeded by the last s (before any seed: ``sim.seed``, then draws), so
``reset(seed=s)`` twice replays an episode exactly and vector environments (seeded s,
s + 1, …) never replay each other. ``info["episode_seed"]`` is the seed flown. Resets keep
the MuJoCo model (`Simulation.reset`): an episode costs only its steps.

Vector environments: `multilift_mj.gym.vector.MultiliftVectorEnv` (``gymnasium.make_vec(id,
K, vectorization_mode="vector_entry_point")``) steps K copies of the ``wrench`` layer in one
compiled call per step, equal to K `MultiliftEnv`s step by step (``features``
observations); other layers and ``dict`` observations: ``gymnasium.vector.SyncVectorEnv`` /
``AsyncVectorEnv`` of ``lambda: MultiliftEnv(...)``.
"""

from __future__ import annotations

from multilift_mj.gym.registration import ENV_IDS, register_envs
from multilift_mj.lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {"MultiliftEnv": "core", "MultiliftVectorEnv": "vector", "EpisodeSeeds": "residual",
                                                "ResidualStepper": "residual"}, globals())

register_envs()

__all__ = ["ENV_IDS", "EpisodeSeeds", "MultiliftEnv", "MultiliftVectorEnv", "ResidualStepper", "register_envs"]
