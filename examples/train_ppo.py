"""Train a residual on the top layer with PPO (Stable-Baselines3) in a step gust, and plot
the learning curve. Needs the ``train`` extra (``pip install '.[train]'`` from a checkout: the ``rl`` extra plus
stable-baselines3, which pulls PyTorch; install the CPU build of torch first, see
docs/rl.md); not part of the test suite or CI.

Task: ``multilift/StepGust4-v0`` at the ``wrench`` layer (4 helicopters, 6500 kg; the 10 m/s
gust from the north moved to t = 0.5 s; 4 s episodes, 200 control steps), the same as
examples/cem_residual.py. The action is a residual on the project's top-layer wrench
(zero = the project's controller), so PPO starts from a good policy: its Gaussian policy's
initial mean is ~0, and the initial log-std is lowered (σ = e^-2 ≈ 0.14) so early
exploration does not tear the formation apart. Rewards are normalised with
``VecNormalize``; the features, O(1) by construction, are not. Every `eval_every` steps the deterministic policy is flown on held-out
seeds; the curve (with the zero-residual return, the project controller, as a line) is saved
as a PNG::

    python examples/train_ppo.py --timesteps 200000 --envs 4 --out renders/ppo

Prints the final held-out return against the zero residual's and the training time.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium
import numpy as np

import multilift_mj.gym  # noqa: F401  (registers the ids)

ENV_ID = "multilift/StepGust4-v0"
ENV_KWARGS = {"layer": "wrench", "sim.duration_s": 4.0, "wind.gust_start_s": 0.5}
EVAL_SEEDS = (3, 4, 5, 6)
GAMMA = 0.98
#: Initial log σ of the Gaussian policy: σ = e^-2 ≈ 0.14 of the residual scale.
LOG_STD_INIT = -2.0


def evaluate(policy, env: gymnasium.Env, seeds=EVAL_SEEDS) -> float:
    """Mean return of `policy(obs) -> action` over `seeds`."""
    total = []
    for s in seeds:
        obs, _ = env.reset(seed=s)
        ret, done = 0.0, False
        while not done:
            obs, r, terminated, truncated, _ = env.step(policy(obs))
            ret += r
            done = terminated or truncated
        total.append(ret)
    return float(np.mean(total))


def run(timesteps: int = 200_000, envs: int = 4, eval_every: int = 10_000, seed: int = 0, out: str | Path = "renders/ppo") -> dict:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

    torch.set_num_threads(1)  # a 64×64 MLP: the cores are better spent on the environments
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    venv = make_vec_env(ENV_ID, n_envs=envs, seed=seed, env_kwargs=ENV_KWARGS, vec_env_cls=SubprocVecEnv if envs > 1 else None)
    # The features are O(1) by construction; normalising them would blow the near-constant
    # ones (the project's command, the wind before the gust) up into noise. Rewards are
    # ~1e-3 per step: normalised.
    venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=GAMMA)
    model = PPO("MlpPolicy", venv, n_steps=1024, batch_size=256, learning_rate=1e-4, gamma=GAMMA, clip_range=0.1,
                policy_kwargs={"log_std_init": LOG_STD_INIT}, seed=seed, verbose=0)  # fmt: skip
    eval_env = gymnasium.make(ENV_ID, **ENV_KWARGS)
    zero = np.zeros(eval_env.action_space.shape, np.float32)
    baseline = evaluate(lambda o: zero, eval_env)

    def learnt(obs):
        return model.predict(obs, deterministic=True)[0]

    curve: list[tuple[int, float]] = [(0, evaluate(learnt, eval_env))]

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps - curve[-1][0] >= eval_every:
                curve.append((self.num_timesteps, evaluate(learnt, eval_env)))
                print(f"{self.num_timesteps:>8} steps: held-out return {curve[-1][1]:.4f} (project controller {baseline:.4f})", flush=True)
            return True

    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=Evaluate())
    wall = time.perf_counter() - t0
    if curve[-1][0] != model.num_timesteps:
        curve.append((model.num_timesteps, evaluate(learnt, eval_env)))
    model.save(out / "ppo_wrench_residual")
    venv.save(out / "vecnormalize.pkl")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, returns = zip(*curve)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, returns, "o-", label="PPO residual (held-out seeds)")
    ax.axhline(baseline, color="k", ls="--", label="zero residual (project controller)")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("return (−error·time integral)")
    ax.set_title(f"{ENV_ID}, wrench layer, {envs} envs")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=120)
    result = {"baseline_return": baseline, "final_return": curve[-1][1], "curve": curve, "train_wall_s": wall, "timesteps": timesteps, "envs": envs}
    (out / "result.json").write_text(json.dumps(result, indent=2))
    print(f"held-out return {baseline:.4f} (zero residual) -> {curve[-1][1]:.4f} (PPO) after {timesteps} steps, {wall:.0f} s")
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--timesteps", type=int, default=200_000)
    p.add_argument("--envs", type=int, default=4)
    p.add_argument("--eval-every", type=int, default=10_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="renders/ppo")
    a = p.parse_args()
    run(a.timesteps, a.envs, a.eval_every, a.seed, a.out)


if __name__ == "__main__":
    main()
