"""Attachment geometry: conditioning of the least-norm cable-force allocation (SPEC §7).

`geometry_study` writes CSV + PNG into a folder and returns its headline numbers as a
JSON-serialisable dict (``multilift analyze geometry`` calls it; notebooks can too),
built on small pure functions.

Conventions (all vectors payload body frame FRD, metres; angles in radians except
in CSV columns and on plots, which use degrees):

**Geometry.** The least-norm allocation of SPEC §3.2 is F_LN = P w with
P = Gᵀ(GGᵀ)⁻¹ (3N × 6), the Moore–Penrose pseudo-inverse of the wrench map G. Its
2-norm condition number is σ_max(P)/σ_min(P) over the six non-zero singular values
(P has full column rank 6; σ(P) = 1/σ(G), so cond P = cond G). It is *not* unit-free:
G's force rows are dimensionless while its moment rows carry metres, so the number
depends on the length unit. We report it in SI (moments in N·m, lengths in m);
``moment_scale_m`` divides the moment rows by a reference length ℓ
(moments in units of N·ℓ) for a scale-free comparison.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from multilift_mj.constants import ATTACHMENTS_6, CONTAINER_SIZE_M  # noqa: E402
from multilift_mj.geometry import geometry_matrix  # noqa: E402
from multilift_mj.storage import save_figure  # noqa: E402
from multilift_mj.studies._output import FIGURE_DPI, write_summary, write_table  # noqa: E402

GEOMETRY_CSV = "geometry.csv"
GEOMETRY_MIN_PLOT = "geometry_min_cond.png"
GEOMETRY_MAP_PLOT = "geometry_map.png"


@dataclass(frozen=True)
class Container:
    """A box payload: external size (length x, width y, height z), m, body FRD."""

    name: str
    size_m: tuple[float, float, float]
    source: str

    def __post_init__(self) -> None:
        if len(self.size_m) != 3 or min(self.size_m) <= 0.0:
            raise ValueError(f"container {self.name!r}: size_m must be three positive lengths, got {self.size_m}")

    @property
    def top_face_g_z(self) -> float:
        """g_z of the top face (FRD, z down: negative), m."""
        return -0.5 * self.size_m[2]


CONEX = Container("conex", tuple(float(x) for x in CONTAINER_SIZE_M), "SPEC §2.1")
#: 20 ft ISO container (ISO 668 type 1C nominal external size 20 ft × 8 ft × 8 ft 6 in).
ISO_20FT = Container("iso_20ft", (6.06, 2.44, 2.59), "ISO 668 1C nominal external dimensions")


# --- geometry -----------------------------------------------------------------------


def symmetric_attachments(g_x: float, g_y: float, g_z: float) -> np.ndarray:
    """Four points (±g_x, ±g_y, g_z), (4, 3) FRD, m, in the SPEC §2.1 order
    (−,−), (−,+), (+,+), (+,−)."""
    a, b = abs(float(g_x)), abs(float(g_y))
    return np.array([[-a, -b, g_z], [-a, b, g_z], [a, b, g_z], [a, -b, g_z]], dtype=float)


def _scaled_geometry_matrix(attachments: np.ndarray, moment_scale_m: float) -> np.ndarray:
    if moment_scale_m <= 0.0:
        raise ValueError(f"moment_scale_m must be > 0, got {moment_scale_m}")
    G = geometry_matrix(attachments)
    G[3:6] /= moment_scale_m
    return G


def least_norm_map(attachments: np.ndarray, moment_scale_m: float = 1.0) -> np.ndarray:
    """P = Gᵀ(GGᵀ)⁻¹, (3N, 6): the least-norm cable forces per unit wrench (SPEC §3.2).

    Raises ``numpy.linalg.LinAlgError`` when G has rank < 6.
    """
    G = _scaled_geometry_matrix(attachments, moment_scale_m)
    return np.linalg.solve(G @ G.T, G).T  # GGᵀ is symmetric


def pseudo_inverse_condition(attachments: np.ndarray, moment_scale_m: float = 1.0) -> float:
    """2-norm condition number σ_max/σ_min of Gᵀ(GGᵀ)⁻¹ (equal to cond G).

    attachments: (N, 3) FRD, m. With the default ``moment_scale_m = 1`` the moment
    rows are in N·m (SI; the number depends on the length unit). Returns ``inf`` for
    a degenerate layout (rank G < 6, e.g. g_x = 0 for the four symmetric points).
    """
    G = _scaled_geometry_matrix(attachments, moment_scale_m)
    if np.linalg.matrix_rank(G) < 6:
        return float("inf")
    P = np.linalg.solve(G @ G.T, G).T
    s = np.linalg.svd(P, compute_uv=False)
    return float(s[0] / s[-1])


def symmetric_condition_grid(
    g_x: np.ndarray, g_y: np.ndarray, g_z: float, moment_scale_m: float = 1.0
) -> np.ndarray:
    """cond Gᵀ(GGᵀ)⁻¹ of (±g_x, ±g_y, g_z) on a grid, (len(g_x), len(g_y)).

    g_x and g_y must be non-zero: with g_x = 0 (or g_y = 0) the x-force and the
    y-moment act on the same line (M_y = g_z F_x) and G loses rank.
    """
    gx, gy = np.asarray(g_x, dtype=float), np.asarray(g_y, dtype=float)
    if np.any(gx == 0.0) or np.any(gy == 0.0):
        raise ValueError("g_x and g_y must be non-zero (G is singular on the axes)")
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    G = np.stack(
        [_scaled_geometry_matrix(symmetric_attachments(x, y, g_z), moment_scale_m) for x, y in zip(X.ravel(), Y.ravel())]
    )
    P = np.swapaxes(np.linalg.solve(G @ np.swapaxes(G, 1, 2), G), 1, 2)
    s = np.linalg.svd(P, compute_uv=False)
    return (s[:, 0] / s[:, -1]).reshape(X.shape)


# --- geometry study -----------------------------------------------------------------


def geometry_study(
    out_dir: Path,
    *,
    containers: tuple[Container, ...] = (CONEX, ISO_20FT),
    n_grid: int = 50,
    g_z_fractions: np.ndarray | None = None,
    moment_scale_m: float = 1.0,
) -> dict:
    """Condition number of Gᵀ(GGᵀ)⁻¹ for (±g_x, ±g_y, g_z) (``multilift analyze geometry``).

    For each container: g_x ∈ (0, L/2], g_y ∈ (0, W/2] on an ``n_grid`` × ``n_grid``
    grid (k/n of the half-size, k = 1…n: the axes g_x = 0, g_y = 0 are singular and
    left out; the sign of g_x, g_y does not matter, the four points are the same set),
    and g_z = −f·H/2 for f in ``g_z_fractions`` (default 0, 0.125, …, 1.5: from the
    CG plane through the top face, f = 1, to rigging points above it). cond depends
    on g_z only through g_z², so g_z > 0 mirrors these.

    Writes out_dir/geometry.csv (container, g_x, g_y, g_z, cond), geometry_min_cond.png,
    geometry_map.png (each container at its top face) and geometry_summary.json.
    Returns the summary: per container and g_z the minimum cond and where; cond of
    the SPEC's 4 and 6 attachment points.
    """
    if n_grid < 2:
        raise ValueError(f"n_grid must be >= 2, got {n_grid}")
    fractions = np.linspace(0.0, 1.5, 13) if g_z_fractions is None else np.asarray(g_z_fractions, dtype=float)
    if not np.any(np.isclose(fractions, 1.0)):
        fractions = np.sort(np.append(fractions, 1.0))  # the map needs the top face
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    k = np.arange(1, n_grid + 1) / n_grid

    rows: list[list] = []
    summary: dict = {
        "units": "SI: forces in N, moments in N*m"
        if moment_scale_m == 1.0
        else f"moments divided by {moment_scale_m} m",
        "moment_scale_m": moment_scale_m,
        "grid": f"{n_grid} x {n_grid} over g_x in (0, L/2], g_y in (0, W/2]",
        "spec_4_point_cond": pseudo_inverse_condition(ATTACHMENTS_6[:4], moment_scale_m),
        "spec_6_point_cond": pseudo_inverse_condition(ATTACHMENTS_6, moment_scale_m),
        "containers": {},
    }
    maps = {}
    for box in containers:
        half_l, half_w, half_h = (0.5 * s for s in box.size_m)
        gx, gy = half_l * k, half_w * k
        per_gz = []
        for f in fractions:
            g_z = 0.0 - float(f) * half_h  # "0.0 -" so the CG plane is written 0, not -0
            cond = symmetric_condition_grid(gx, gy, g_z, moment_scale_m)
            i, j = np.unravel_index(np.argmin(cond), cond.shape)
            step = max(half_l, half_w) / n_grid
            per_gz.append(_refine_minimum(g_z, gx[i], gy[j], half_l, half_w, step, float(cond[i, j]), moment_scale_m))
            for a in range(len(gx)):
                for b in range(len(gy)):
                    rows.append([box.name, float(gx[a]), float(gy[b]), g_z, float(cond[a, b])])
            if np.isclose(f, 1.0):
                maps[box.name] = (gx, gy, cond, per_gz[-1])
        best = min(per_gz, key=lambda r: r["min_cond"])
        summary["containers"][box.name] = {
            "size_m": list(box.size_m),
            "size_source": box.source,
            "top_face_g_z": box.top_face_g_z,
            "top_face_min": maps[box.name][3],
            "overall_min": best,
            "min_cond_per_g_z": per_gz,
        }

    csv_path = out_dir / GEOMETRY_CSV
    write_table(csv_path, ["container", "g_x", "g_y", "g_z", "cond"], rows)
    _plot_geometry_min(out_dir / GEOMETRY_MIN_PLOT, containers, summary)
    _plot_geometry_maps(out_dir / GEOMETRY_MAP_PLOT, containers, maps, summary)
    summary["files"] = [GEOMETRY_CSV, GEOMETRY_MIN_PLOT, GEOMETRY_MAP_PLOT, "geometry_summary.json"]
    write_summary(out_dir / "geometry_summary.json", summary)
    return summary


def _refine_minimum(
    g_z: float, g_x0: float, g_y0: float, half_l: float, half_w: float, step: float, grid_cond: float,
    moment_scale_m: float,
) -> dict:
    """Polish the grid minimum inside the top-face rectangle by successive zoomed grids
    (cond is only piecewise smooth — a max/min of eigenvalues — so no gradients)."""
    x, y, value, h = float(g_x0), float(g_y0), grid_cond, step
    for _ in range(5):
        xs = np.unique(np.clip(np.linspace(x - h, x + h, 21), 1e-3 * half_l, half_l))
        ys = np.unique(np.clip(np.linspace(y - h, y + h, 21), 1e-3 * half_w, half_w))
        cond = symmetric_condition_grid(xs, ys, g_z, moment_scale_m)
        i, j = np.unravel_index(np.argmin(cond), cond.shape)
        if cond[i, j] <= value:
            x, y, value = float(xs[i]), float(ys[j]), float(cond[i, j])
        h /= 5.0
    return {"g_z": g_z, "g_x": x, "g_y": y, "min_cond": value, "grid_min_cond": grid_cond}


def _plot_geometry_min(path: Path, containers: tuple[Container, ...], summary: dict) -> None:
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 7.5), sharex=True, height_ratios=[3, 2])
    for n, box in enumerate(containers):
        colour = f"C{n}"
        rec = summary["containers"][box.name]["min_cond_per_g_z"]
        h = np.array([-r["g_z"] for r in rec])
        size = "×".join(f"{s:g}" for s in box.size_m)
        ax.plot(h, [r["min_cond"] for r in rec], "o-", color=colour, label=f"{box.name} ({size} m)")
        ax2.plot(h, [r["g_x"] for r in rec], "o-", color=colour, label=f"{box.name}: best g_x")
        ax2.plot(h, [r["g_y"] for r in rec], "x--", color=colour, ms=8, label=f"{box.name}: best g_y")
        ax2.axhline(0.5 * box.size_m[1], color=colour, ls=":", lw=1)
        ax2.annotate(f"{box.name} half-width", (h[-1], 0.5 * box.size_m[1]), xytext=(-4, 3),
                     textcoords="offset points", ha="right", fontsize=7, color=colour)
        for a in (ax, ax2):
            a.axvline(-box.top_face_g_z, color=colour, ls=":", lw=1)
        ax.annotate(f"{box.name} top face", (-box.top_face_g_z, 1.45), color=colour, rotation=90,
                    xytext=(3, 0), textcoords="offset points", fontsize=8, va="bottom")
    ax.plot([-ATTACHMENTS_6[0, 2]], [summary["spec_4_point_cond"]], "k*", ms=12,
            label=f"SPEC points 1–4 (±0.4654, ±0.4654, −0.94): {summary['spec_4_point_cond']:.2f}")
    ax.annotate("g_z = 0: cond = √2 along the whole\nvalley g_x = g_y ∈ [0.71, 1] m", (0.0, np.sqrt(2.0)),
                xytext=(0.05, 2.6), fontsize=8, arrowprops=dict(arrowstyle="->", lw=0.8))
    ax.set_ylabel("min over (g_x, g_y) of cond Gᵀ(GGᵀ)⁻¹  (–)")
    ax.set_title("Least-norm allocation conditioning, four points (±g_x, ±g_y, g_z):\n"
                 "best over the top-face rectangle; SI units (moments in N·m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax2.set_xlabel("height of the attachment plane above the CG, −g_z (m)")
    ax2.set_ylabel("best |g_x|, |g_y| (m)")
    ax2.set_title("the best layout is a square (g_x = g_y), capped by the half-width", fontsize=9)
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7, ncol=2, loc="lower right")
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)


#: Top corner fittings of a 20 ft ISO container: aperture centres 5853 mm × 2259 mm
#: apart (ISO 1161, nominal), at the top face.
ISO_20FT_CORNER_FITTINGS_M = (5.853 / 2.0, 2.259 / 2.0)


def _plot_geometry_maps(path: Path, containers: tuple[Container, ...], maps: dict, summary: dict) -> None:
    fig, axes = plt.subplots(len(containers), 1, figsize=(8, 3.8 * len(containers)), squeeze=False)
    for ax, box in zip(axes[:, 0], containers):
        gx, gy, cond, best = maps[box.name]
        vmax = min(float(cond.max()), 30.0 * best["min_cond"])
        mesh = ax.pcolormesh(gx, gy, cond.T, shading="nearest", cmap="viridis_r",
                             norm=LogNorm(vmin=best["min_cond"], vmax=vmax))
        levels = best["min_cond"] * np.array([1.05, 1.25, 1.5, 2.0, 3.0, 5.0])
        cs = ax.contour(gx, gy, cond.T, levels=levels[levels < vmax], colors="w", linewidths=0.6)
        ax.clabel(cs, fmt="%.3g", fontsize=7)
        ax.plot(best["g_x"], best["g_y"], "r*", ms=15, mec="k", clip_on=False, zorder=5,
                label=f"minimum {best['min_cond']:.3g} at g = (±{best['g_x']:.2f}, ±{best['g_y']:.2f}) m")
        if box.name == CONEX.name:
            ax.plot(ATTACHMENTS_6[2, 0], ATTACHMENTS_6[2, 1], "wo", mec="k", zorder=5,
                    label=f"SPEC points 1–4: {summary['spec_4_point_cond']:.3g}")
        if box.name == ISO_20FT.name:
            cx, cy = ISO_20FT_CORNER_FITTINGS_M
            c_cond = pseudo_inverse_condition(symmetric_attachments(cx, cy, box.top_face_g_z))
            ax.plot(cx, cy, "ws", mec="k", zorder=5, label=f"top corner fittings (ISO 1161): {c_cond:.3g}")
        ax.set_aspect("equal")
        ax.set_xlim(0.0, 0.5 * box.size_m[0])
        ax.set_ylim(0.0, 0.5 * box.size_m[1])
        ax.set_xlabel("g_x (m)   [points at ±g_x; one quadrant shown, the set is symmetric]")
        ax.set_ylabel("g_y (m)   [±g_y]")
        ax.set_title(f"{box.name}: cond Gᵀ(GGᵀ)⁻¹ over the top face, g_z = {box.top_face_g_z:.3f} m (SI)", pad=12)
        ax.legend(fontsize=8, loc="lower right", framealpha=0.85)
        fig.colorbar(mesh, ax=ax, label="condition number (–)")
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)
