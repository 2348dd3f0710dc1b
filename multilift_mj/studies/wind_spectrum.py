"""The `multilift wind` command: a Dryden gust series checked against the theory.

Generates a series with `multilift_mj.physics.wind.DrydenTurbulence`, writes it to
wind.npz and plots its Welch PSD against the MIL-F-8785C spectrum (wind_psd.png).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from multilift_mj.physics.wind import DrydenTurbulence, dryden_psd, dryden_scales
from multilift_mj.storage import atomic_path, save_figure

__all__ = ["wind_command"]


def wind_command(
    W20_mps: float,
    altitude_m: float,
    airspeed_mps: float,
    duration_s: float,
    dt_s: float,
    seed: int,
    out_dir: str | os.PathLike[str],
) -> Path:
    """Generate a Dryden gust series and check it against the theory, on disk.

    Writes `out_dir/wind.npz` (arrays t (K,) s; u, v, w (K,) m/s in the gust axes;
    scalars W20_mps, altitude_m, airspeed_mps (floored), dt_s, seed, L_u_m, L_v_m,
    L_w_m, sigma_u, sigma_v, sigma_w) and `out_dir/wind_psd.png` (time series and the
    one-sided Welch PSD of u, v, w against 2π Φ(2π f)). Both are written atomically.

    Returns:
        Path of wind.npz.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import welch

    if not (duration_s > 0 and dt_s > 0 and duration_s >= 2 * dt_s):
        raise ValueError(f"need duration_s >= 2 dt_s > 0, got duration_s={duration_s!r}, dt_s={dt_s!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    gen = DrydenTurbulence(W20_mps, seed)
    V = max(float(airspeed_mps), gen.airspeed_floor_mps)
    n = int(round(duration_s / dt_s))
    gusts = np.empty((n, 3))
    gusts[0] = gen.reset(altitude_m, V)
    for k in range(1, n):
        gusts[k] = gen.step(dt_s, altitude_m, V)
    t = np.arange(n) * dt_s
    sc = dryden_scales(altitude_m, W20_mps)

    npz_path = out / "wind.npz"
    with atomic_path(npz_path) as tmp, open(tmp, "wb") as fh:
        np.savez(
            fh, t=t, u=gusts[:, 0], v=gusts[:, 1], w=gusts[:, 2],
            W20_mps=W20_mps, altitude_m=altitude_m, airspeed_mps=V, dt_s=dt_s, seed=seed,
            L_u_m=sc.L_u_m, L_v_m=sc.L_v_m, L_w_m=sc.L_w_m,
            sigma_u=sc.sigma_u, sigma_v=sc.sigma_v, sigma_w=sc.sigma_w,
        )  # fmt: skip

    # Welch segments: a power of two spanning ≥ 20 L_u/V (resolves the slowest corner
    # ω = V/L_u), but at most n/8 so that at least ~8 segments are averaged.
    wanted = 2 ** math.ceil(math.log2(max(256.0, 20.0 * sc.L_u_m / V / dt_s)))
    nperseg = max(min(wanted, n // 8), min(n, 16))
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    names = ("u", "v", "w")
    sigmas = (sc.sigma_u, sc.sigma_v, sc.sigma_w)
    for i, name in enumerate(names):
        ax = axes[0, i]
        ax.plot(t, gusts[:, i], lw=0.6)
        ax.axhline(sigmas[i], color="k", ls="--", lw=0.8)
        ax.axhline(-sigmas[i], color="k", ls="--", lw=0.8, label="±σ")
        ax.set(xlabel="t (s)", ylabel=f"{name} (m/s)",
               title=f"{name}: std {gusts[:, i].std():.3f} vs σ {sigmas[i]:.3f} m/s")  # fmt: skip
        ax.legend(loc="upper right")
        f, P = welch(gusts[:, i], fs=1.0 / dt_s, nperseg=nperseg)
        f, P = f[1:], P[1:]
        theory = 2.0 * math.pi * dryden_psd(2.0 * math.pi * f, sc, V)[i]
        ax = axes[1, i]
        ax.loglog(f, P, lw=0.8, label="Welch (one-sided)")
        ax.loglog(f, theory, "k--", lw=1.0, label="2π Φ(2πf), MIL-F-8785C")
        ax.set(xlabel="f (Hz)", ylabel=f"PSD {name} ((m/s)²/Hz)")
        ax.legend(loc="lower left")
    fig.suptitle(
        f"Dryden turbulence: W20 = {W20_mps:g} m/s, h = {altitude_m:g} m, V = {V:g} m/s, "
        f"dt = {dt_s:g} s, seed {seed}"
    )
    save_figure(fig, out / "wind_psd.png", dpi=110)
    return npz_path
