"""Formation layouts (issue 22): helicopters that keep 26 m apart by design on the study's
50 m cables, with one commanded cable angle per cable carried by both allocators, and the
20 ft ISO container payload."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multilift_mj.config import ConfigError, load_scenario
from multilift_mj.constants import GRAVITY, ISO20_SIZE_M, box_inertia
from multilift_mj.control.allocation import CableForceAllocator
from multilift_mj.control.allocation.settings import AllocatorSettings
from multilift_mj.control.cone import ConeAllocator
from multilift_mj.geometry import attachment_points, geometry_matrix
from multilift_mj.layout import formation_layout, helicopter_positions, smallest_separation

A37 = math.radians(37.0)
BOUNDS = (math.radians(10.0), math.radians(60.0))


def _layout(kind: str, n: int, payload: str = "conex", length: float = 50.0):
    return formation_layout(kind, n, payload, A37, length, 26.0, 1.15, *BOUNDS)


def _hover_wrench(mass_kg: float) -> np.ndarray:
    return np.array([0.0, 0.0, -mass_kg * GRAVITY, 0.0, 0.0, 0.0])


def test_existing_scenarios_keep_the_plain_ring():
    for name, n in (("transport_4heli", 4), ("transport_6heli", 6), ("hover_mc_cable_angle", 4), ("step_gust_4heli", 4)):
        lay = load_scenario(name).formation_layout()
        assert lay.kind == "ring" and lay.uniform
        assert np.array_equal(lay.attachments, attachment_points(n)) and np.all(lay.angles_rad == A37)
    assert load_scenario("transport_4heli").formation_layout().separation_m == pytest.approx(43.49, abs=0.01)


def test_ring_of_eight_on_50m_is_too_close_and_auto_picks_two_rings():
    ring = _layout("ring", 8)
    # neighbours 45° apart on a ring of radius ≈ 50 sin 37° = 30.1 m: 2·30.8·sin 22.5° ≈ 23.5 m
    assert ring.separation_m == pytest.approx(23.5, abs=0.2) and ring.separation_m < 26.0
    lay = _layout("auto", 8)
    assert lay.kind == "two_rings" and lay.separation_m >= 1.15 * 26.0 - 1e-9
    inner, outer = lay.angles_rad[0::2], lay.angles_rad[1::2]
    assert np.all(inner == inner[0]) and np.all(outer == outer[0])
    assert BOUNDS[0] <= inner[0] < A37 < outer[0] <= BOUNDS[1]
    # the separation is the predicted positions' (recomputed independently here)
    g, a = lay.attachments, lay.angles_rad
    beta = np.arctan2(g[:, 1], g[:, 0])
    r = g + 50.0 * np.column_stack([np.sin(a) * np.cos(beta), np.sin(a) * np.sin(beta), -np.cos(a)])
    d = min(np.linalg.norm(r[i] - r[j]) for i in range(8) for j in range(i + 1, 8))
    assert d == pytest.approx(lay.separation_m, abs=1e-9)


@pytest.mark.parametrize("n, payload, least", [(12, "iso20", 1.15 * 26.0), (12, "conex", 1.15 * 26.0), (16, "iso20", 26.0)])
def test_optimised_layouts_keep_the_separation_and_balance(n, payload, least):
    lay = _layout("auto", n, payload)
    assert lay.kind == "optimised" and lay.separation_m >= least * (1 - 1e-6)
    assert np.all(lay.angles_rad >= BOUNDS[0] - 1e-9) and np.all(lay.angles_rad <= BOUNDS[1] + 1e-9)
    assert smallest_separation(helicopter_positions(lay.attachments, lay.angles_rad, 50.0)) == pytest.approx(lay.separation_m)
    beta = np.arctan2(lay.attachments[:, 1], lay.attachments[:, 0])
    # equal vertical shares make no horizontal force (and, radial cables, no moment)
    assert abs(np.sum(np.cos(beta))) < 1e-6 and abs(np.sum(np.sin(beta))) < 1e-6
    assert abs(np.sum(np.tan(lay.angles_rad) * np.cos(beta))) < 1e-6 and abs(np.sum(np.tan(lay.angles_rad) * np.sin(beta))) < 1e-6
    assert np.linalg.matrix_rank(geometry_matrix(lay.attachments)) == 6


def _settings(n_cables: int) -> AllocatorSettings:
    return AllocatorSettings(cable_length_m=50.0, cable_stiffness_N_per_m=38604.0)


@pytest.mark.parametrize("n, payload", [(8, "iso20"), (12, "iso20"), (16, "iso20")])
def test_both_allocators_hold_each_cable_at_its_own_angle(n, payload):
    lay = _layout("auto", n, payload)
    w = _hover_wrench(12000.0)
    soft = CableForceAllocator(lay.attachments, _settings(n))
    for _ in range(5):
        res = soft.allocate(w, lay.angles_rad)
    G = geometry_matrix(lay.attachments)
    assert res.status == "ok" and np.max(np.abs(G @ res.forces_body.reshape(-1) - w)) < 1e-9 * 12000.0 * GRAVITY
    theta = np.arctan2(np.hypot(res.forces_body[:, 0], res.forces_body[:, 1]), -res.forces_body[:, 2])
    assert np.max(np.abs(np.degrees(theta - lay.angles_rad))) < 0.1  # soft angle term (w = 1000)
    assert np.all(res.forces_body[:, 2] < 0)  # a cable never pushes
    cone = ConeAllocator(lay.attachments, _settings(n))
    res_c = cone.allocate(w, lay.angles_rad)
    assert res_c.status == "ok" and res_c.angle_residual_deg < 1e-6  # hard: every cable on its own cone
    assert np.max(np.abs(G @ res_c.forces_body.reshape(-1) - w)) < 1e-9 * 12000.0 * GRAVITY
    # the helicopters the forces put in place keep the layout's separation (rows not needed)
    for F in (res.forces_body, res_c.forces_body):
        t = np.linalg.norm(F, axis=1)
        r = lay.attachments + ((50.0 + t / 38604.0) / t)[:, None] * F
        assert smallest_separation(r) > 26.0


def test_scalar_angle_is_broadcast_bit_for_bit():
    """One angle and the same angle per cable build the same rows, bit for bit (the plain
    ring's runs are unchanged), and the allocator does not rebuild between the two forms."""
    g = attachment_points(6)
    w = _hover_wrench(9500.0) + np.array([300.0, -200.0, 0.0, 1500.0, -800.0, 400.0])
    a, b = CableForceAllocator(g), CableForceAllocator(g)
    a.allocate(w, A37)
    b.allocate(w, np.full(6, A37))
    ka, kb = a.kernel_state(), b.kernel_state()
    for field in ("R", "rhs", "Rblk", "ca_sw", "e2_ratio", "H", "K"):
        assert np.array_equal(getattr(ka, field), getattr(kb, field)), field
    a.allocate(w, np.full(6, A37))
    assert a.kernel_state() is ka  # same angles: nothing rebuilt
    assert np.array_equal(a.cable_angle_rad, np.full(6, A37))
    assert CableForceAllocator(g).allocate(w, np.full(5, A37)).status == "fallback_invalid_input"  # wrong shape, no exception


def test_iso20_payload_geometry_inertia_and_aero():
    from multilift_mj.physics.aero import ContainerAero
    from multilift_mj.run.assembly import make_aero

    assert tuple(ISO20_SIZE_M) == (6.058, 2.438, 2.591)
    corners = attachment_points(4, "iso20")
    assert np.allclose(np.abs(corners), [[2.929, 1.119, 1.2955]] * 4)
    sc = load_scenario("transport_8heli")
    assert sc.payload.kind == "iso20" and sc.helicopters.count == 8
    J = sc.payload.inertia()
    assert J == pytest.approx(12000.0 / 12 * np.array([2.438**2 + 2.591**2, 6.058**2 + 2.591**2, 6.058**2 + 2.438**2]))
    assert J[1] == pytest.approx(43_413, abs=1) and np.allclose(box_inertia(2000.0), [1178.1, 1689.9, 1689.9], atol=0.1)
    iso, conex = make_aero(sc), ContainerAero.default()
    # head-on drag by the end faces (2.438·2.591 against 1.88·1.88), broadside by the sides
    v = np.array([10.0, 0.0, 0.0])
    assert iso.force_moment_body(v)[0][0] / conex.force_moment_body(v)[0][0] == pytest.approx(2.438 * 2.591 / 1.88**2, rel=1e-12)
    v = np.array([0.0, 10.0, 0.0])
    assert iso.force_moment_body(v)[0][1] / conex.force_moment_body(v)[0][1] == pytest.approx(6.058 * 2.591 / (2.57 * 1.88), rel=1e-12)
    assert iso.force_moment_body(v)[0][1] == pytest.approx(-0.5 * 1.225 * 100.0 * 1.05 * 6.058 * 2.591, rel=1e-9)


def test_iso20_model_is_drawn_at_its_size():
    from multilift_mj import frames, names
    from multilift_mj.run import Simulation

    sim = Simulation(load_scenario("transport_8heli", {"sim.duration_s": 0.1}))
    assert np.allclose(sim.model.geom(names.PAYLOAD_GEOM).size, ISO20_SIZE_M / 2)
    lay = load_scenario("transport_8heli").formation_layout()
    for i in range(8):  # the attachment sites are the layout's points (FLU in MuJoCo)
        assert np.allclose(sim.model.site(names.attach_site(i + 1)).pos, frames.frd_to_flu(lay.attachments[i]))


@pytest.mark.parametrize(
    "overrides, key",
    [
        ({"formation.layout": "rings"}, "formation.layout = 'rings'"),
        ({"formation.angle_max_deg": 5.0}, "formation.angle_max_deg = 5.0"),
        ({"formation.separation_margin": 0.5}, "formation.separation_margin = 0.5"),
        ({"formation.layout": "two_rings", "helicopters.count": 7}, "formation.layout = 'two_rings'"),
        ({"payload.kind": "iso40"}, "payload.kind = 'iso40'"),
        ({"helicopters.count": 16, "formation.angle_max_deg": 40.0, "formation.layout": "optimised"}, "formation.layout = 'optimised'"),
    ],
)
def test_bad_formation_input_names_the_key(overrides, key):
    with pytest.raises(ConfigError) as e:
        load_scenario("hover_12heli", overrides)
    msg = str(e.value)
    assert key in msg and "hover_12heli" in msg and "\n" not in msg
