"""How well the lower layers realise a commanded moment: a frequency response.

The payload's attitude is controlled only through the cable forces, and at the study's
cable angles (α ≈ α_g) a moment needs the cables to swing, i.e. the helicopters to
move. `moment_response` measures, for a sinusoidal moment added to the top layer's
command, the moment the cables actually put on the payload — the gain and phase of
allocation → formation → helicopter loop → cable mechanics. The payload's inertia is
raised a thousandfold so that it barely rotates, and the attitude PID is turned down
(its gains scale with J and it would answer the probe): what is measured is the
actuation path, not the payload's own response. This is the measurement behind the controller
design notes in the README (a soft helicopter loop realises a fraction of the moment
at a large phase lag, and the attitude modes at 2–5 rad/s then ring).

    multilift analyze moment-response [--scenario S] [--axis yaw] [--out DIR]
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from multilift_mj import frames
from multilift_mj.config import Scenario, load_scenario
from multilift_mj.geometry import cross_rows
from multilift_mj.run import Simulation, StepProbe

AXES = {"roll": 0, "pitch": 1, "yaw": 2}
#: Default probe frequencies, rad/s: below, at and above the payload's yaw (≈2.4) and
#: roll (≈4.6) modes in the four-helicopter transport case.
DEFAULT_OMEGAS = (0.25, 0.5, 1.0, 2.36, 4.56)
INERTIA_FACTOR = 1e3


@dataclass(frozen=True)
class ResponsePoint:
    omega_rad_s: float
    gain: float  # |realised| / |commanded|
    phase_deg: float  # realised relative to commanded (negative = lag)


def _calm(sc: Scenario) -> Scenario:
    J = sc.payload.inertia() * INERTIA_FACTOR
    return sc.replace(**{
        "noise.enabled": False, "wind.turbulence": False, "wind.speed_mps": 0.0, "aero.enabled": False,
        "trajectory.kind": "hover", "payload.inertia_kgm2": [float(x) for x in J],
        # the attitude PID (its gains scale with J) would otherwise answer the probe
        "control.att_omega": 1e-3,
    })  # fmt: skip


def moment_response(
    scenario: str | Path | Scenario = "transport_4heli",
    axis: str = "yaw",
    omegas: Sequence[float] = DEFAULT_OMEGAS,
    amplitude_Nm: float = 500.0,
    settle_periods: float = 2.0,
    measure_periods: float = 4.0,
) -> list[ResponsePoint]:
    """Gain and phase of the realised cable moment about `axis` (body FRD) for a
    sinusoidal moment command of `amplitude_Nm` at each frequency (rad/s)."""
    if axis not in AXES:
        raise ValueError(f"axis = {axis!r}: must be one of {', '.join(AXES)}")
    base = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    sc = _calm(base)
    k = AXES[axis]
    points = []
    for w in omegas:
        if not w > 0:
            raise ValueError(f"omega = {w!r}: must be > 0")
        period = 2 * np.pi / w
        settle, measure = settle_periods * period, measure_periods * period
        def probe_moment(sim, obs, des, cmd, _w=w):
            cmd.wrench_body[3 + k] += amplitude_Nm * np.sin(_w * sim.data.time)
            return cmd

        sim = Simulation(sc.replace(**{"sim.duration_s": float(settle + measure)}), probe=StepProbe(top=probe_moment))
        ts = sim.run().timeseries
        t = ts["t"]
        R = frames.euler_to_dcm(ts["payload_euler"])
        att = ts["payload_pos"][:, None, :] + np.einsum("kij,nj->kni", R, sim.layout.attachments)  # the plant's
        u = ts["heli_pos"] - att
        u /= np.linalg.norm(u, axis=2, keepdims=True)
        f_body = np.einsum("kji,knj->kni", R, ts["tension"][:, :, None] * u)
        m = cross_rows(np.broadcast_to(sim.layout.attachments, f_body.shape), f_body).sum(axis=1)[:, k]
        sel = t >= settle
        x = m[sel] - m[sel].mean()
        c = (x * np.exp(-1j * w * t[sel])).mean() * 2j  # complex amplitude relative to sin(ωt)
        points.append(ResponsePoint(float(w), float(abs(c) / amplitude_Nm), float(np.degrees(np.angle(c)))))
    return points


def moment_response_study(out_dir: Path, scenario: str = "transport_4heli") -> dict:
    """All three axes: out_dir/moment_response.csv (axis, omega_rad_s, gain, phase_deg) and a Bode plot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from multilift_mj.storage import save_figure, write_text

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    res = {ax: moment_response(scenario, ax) for ax in AXES}
    buf = io.StringIO()
    wr = csv.writer(buf)  # default dialect: "\r\n" line ends (storage.write_csv writes "\n")
    wr.writerow(["axis", "omega_rad_s", "gain", "phase_deg"])
    for ax, pts in res.items():
        for p in pts:
            wr.writerow([ax, f"{p.omega_rad_s:g}", f"{p.gain:.6g}", f"{p.phase_deg:.3f}"])
    write_text(out_dir / "moment_response.csv", buf.getvalue())
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, constrained_layout=True)
    for ax, pts in res.items():
        w = [p.omega_rad_s for p in pts]
        a1.semilogx(w, [p.gain for p in pts], "o-", label=ax)
        a2.semilogx(w, [p.phase_deg for p in pts], "o-", label=ax)
    a1.axhline(1.0, color="k", lw=0.8)
    a1.set(ylabel="realised / commanded moment (–)", title=f"Moment realisation by the lower layers ({scenario}, payload held)")
    a2.axhline(0.0, color="k", lw=0.8)
    a2.set(xlabel="frequency ω (rad/s)", ylabel="phase (deg)")
    a1.legend()
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    save_figure(fig, out_dir / "moment_response.png", dpi=110)
    return {ax: [p.__dict__ for p in pts] for ax, pts in res.items()}
