"""The lower layers realise a commanded moment at the payload's attitude-mode frequencies.

This guards the controller design (README, "why the gains are what they are"): a soft
helicopter loop realises a third of a 0.5 rad/s moment command at ~90° lag.
"""

import pytest

from multilift_mj.config import load_scenario
from multilift_mj.studies.response import moment_response


def test_moment_command_is_realised_up_to_the_yaw_mode():
    for p in moment_response("transport_4heli", "yaw", omegas=(0.5, 1.0, 2.36)):
        assert 0.8 < p.gain < 1.5, p
        assert p.phase_deg > -30.0, p


def test_a_soft_helicopter_loop_fails_the_same_check():
    soft = load_scenario("transport_4heli", {"control.heli_omega": 0.6, "control.heli_zeta": 2.0, "control.formation_rate_tau_s": 0.0, "control.heli_lead_tau_s": 0.0})
    (p,) = moment_response(soft, "yaw", omegas=(0.5,))
    assert p.gain < 0.5 and p.phase_deg < -60.0


def test_bad_axis_is_rejected():
    with pytest.raises(ValueError, match="axis"):
        moment_response("transport_4heli", "sideways", omegas=(1.0,))
