"""When a recorded surface acts, and the simulation rate: the record's timing against the flown truth.

JSBSim runs the FCS after propagating, so a surface read after a step drives the next step; a
decimated row stands for its whole record interval and holds the mean of the surfaces acting over
it (lab.flight.fly). Real flights, noise-free, kept short.
"""
import numpy as np
import pytest

from lab.errors import FlightConditionError
from lab.flight.excite import manoeuvre
from lab.flight.fly import Input, fly
from lab.flight.linearise import linearise
from lab.flight.trim import trim
from lab.ident.equation_error import equation_error
from lab.ident.pipeline import _named
from lab.modes import ModesPlan
from lab.modes.campaign import mode_truth_dict
from lab.signals import Multistep3211

from conftest import C172_COND


def test_decimated_rows_hold_the_mean_of_the_surfaces_acting_over_their_interval(c172p_trimmed):
    ac, tr = c172p_trimmed
    inputs = [Input("elevator", Multistep3211(0.02, start_s=0.31, unit_width_s=0.13))]   # edges off the 30 Hz grid
    full = fly(ac, tr, inputs, 2.0)                      # every step (120 Hz)
    tr = trim(ac, C172_COND)
    coarse = fly(ac, tr, inputs, 2.0, rate_hz=30.0)      # every fourth step
    # increments from each flight's own trim (the second trim differs from the first by 4e-7 rad)
    e_full = np.asarray(full["elevator_rad"]) - full["elevator_rad"][0]
    e_coarse = np.asarray(coarse["elevator_rad"]) - coarse["elevator_rad"][0]
    n = len(e_coarse) - 1
    expected = e_full[:4 * n].reshape(n, 4).mean(axis=1)
    assert np.ptp(expected) > 0.03                      # the 3-2-1-1 is in the rows compared
    # the same input history: equal to rounding (1e-9 rad against steps of 2e-2)
    np.testing.assert_allclose(e_coarse[:n], expected, rtol=0, atol=1e-9)
    # a point sample at the row instead would differ by a whole step at each edge
    assert np.max(np.abs(e_full[:4 * n:4] - expected)) > 0.01
    # the states are point samples of the same flight (trim difference only)
    np.testing.assert_allclose(np.asarray(coarse["q_rad_s"]), np.asarray(full["q_rad_s"])[::4], atol=1e-5)


def test_short_period_from_60_hz_rows_of_a_960_hz_flight_matches_the_flown_truth(c172p):
    """Before the re-timing, point-sampled surfaces put each elevator step up to one record
    interval (16.7 ms) late and equation error read this short period 6.2 % fast, ζ +0.055; with
    it, +0.18 % and -0.001 (measured). Tolerance 1 % / 0.01: five times the measured error, a
    sixth of the error the bug made."""
    c172p.set_sim_rate(960)
    assert c172p.sim_rate_hz == pytest.approx(960.0)
    tr = trim(c172p, C172_COND)
    truth = mode_truth_dict(linearise(c172p.fdm).mode_truth()["short_period"])
    man = manoeuvre("short_period", "light", turbulent=True, amplitude_deg=1.0)
    tr = trim(c172p, C172_COND)
    rec = fly(c172p, tr, man.inputs, man.duration_s, rate_hz=60.0, freeze_fuel=True)
    assert rec.meta["sim_dt_s"] == pytest.approx(1 / 960)
    ee = equation_error(rec, axes="longitudinal", states=["u", "w", "q", "theta"], inputs=["eta"], window_s=0.25)
    m = _named(ee, "short_period")
    assert m.wn_rad_s / truth["wn_rad_s"] - 1 == pytest.approx(0.0, abs=0.01)
    assert m.zeta - truth["zeta"] == pytest.approx(0.0, abs=0.01)
    c172p.reload()                                        # the rate survives a rebuild
    assert c172p.sim_rate_hz == pytest.approx(960.0)


def test_simulation_rate_is_checked(c172p):
    for bad in (0, 10, 100.5, float("nan"), 1e5):
        with pytest.raises(FlightConditionError, match="simulation rate"):
            c172p.set_sim_rate(bad)
    with pytest.raises(FlightConditionError, match="sim_rate_hz"):
        ModesPlan("c172p", 1000.0, 50.0, sim_rate_hz=100.5)
    assert ModesPlan("c172p", 1000.0, 50.0).to_dict()["sim_rate_hz"] == 480.0


def test_setting_the_rate_rebuilds_the_simulator(c172p):
    """JSBSim's flight-control filters take the time step when the model loads, so a new rate
    rebuilds the simulator (loading and settings kept); asking for the same rate again does not."""
    old = c172p.fdm
    mass = c172p.mass_properties().mass_kg
    c172p.set_sim_rate(240)
    assert c172p.fdm is not old and c172p.sim_rate_hz == pytest.approx(240.0)
    assert c172p.mass_properties().mass_kg == pytest.approx(mass)
    same = c172p.fdm
    c172p.set_sim_rate(240)
    assert c172p.fdm is same
