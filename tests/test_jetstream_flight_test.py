"""The lab aircraft flown as the book's static tests were, through the lab's own trim solver.

Issue 4's known answers: the trim-gradient (flight-test) neutral points with power on, throttle
held at level-flight power for the reference speed and tab at its hands-off setting, close to the
book's Jetstream results (h_n = 0.37, h_n' = 0.44, each within +-0.03, the issue's band); with power
effects off the elevator-to-trim curves are straight in C_L and the neutral points are the design
values.
"""
import numpy as np
import pytest

from lab import units as U
from lab.flight.aircraft import Aircraft
from lab.flight.trim import FlightCondition, trim
from lab.static.campaign import StaticPlan, fly_campaign
from lab.static.truth import frozen_neutral_points

SPEEDS_KCAS = (120, 135, 150, 165, 180, 195)
CG = (0.20, 0.27, 0.34)
ALT_M = 10000 * U.FT_TO_M


def _plan(**kw):
    return StaticPlan("jetstream", ALT_M, CG, tuple(v * U.KT_TO_M_S for v in SPEEDS_KCAS),
                      reference_speed_cas_m_s=150 * U.KT_TO_M_S, weight_kg=6500.0, **kw)


def _slopes(points, S_m2, y):
    """Straight-line slope of y against C_L = 2nW/(rho V^2 S) per cg, and the zero of slope vs h."""
    CL = 2 * points.nz * points.weight_N / (points.rho_kg_m3 * points.V_tas_m_s ** 2 * S_m2)
    hs, slopes, curv = [], [], []
    for h, idx in points.groupby("cg_h").groups.items():
        hs.append(h)
        slopes.append(np.polyfit(CL[idx], y[idx], 1)[0])
        curv.append(np.polyfit(CL[idx], y[idx], 2)[0])
    m, b = np.polyfit(hs, slopes, 1)
    return -b / m, np.array(slopes), np.array(curv)


@pytest.fixture(scope="module")
def geometry():
    return Aircraft.load("jetstream").geometry


@pytest.fixture(scope="module")
def power_on():
    return fly_campaign(_plan(), workers=2)


@pytest.fixture(scope="module")
def power_off():
    return fly_campaign(_plan(power_effects=False), workers=2)


def _ch(points):
    """C_H = F / (g_eta qbar S_eta cbar_eta), eq 3.32, with the elevator data of lab.toml."""
    c = Aircraft.load("jetstream").meta["controls"]
    qbar = 0.5 * points.rho_kg_m3 * points.V_tas_m_s ** 2
    return points.stick_force_N / (c["gearing_rad_m"] * qbar * c["elevator_area_m2"] * c["elevator_chord_m"])


def test_flight_test_neutral_points_power_on(power_on, geometry):
    assert not power_on.failures
    h_n, s_fixed, _ = _slopes(power_on.points, geometry.S_m2, power_on.points.elevator_rad)
    h_n_free, s_free, _ = _slopes(power_on.points, geometry.S_m2, _ch(power_on.points))
    assert np.all(s_fixed < 0) and np.all(s_free > 0)  # stable at every tested cg (Cook 3.20, 3.31)
    assert h_n == pytest.approx(0.37, abs=0.03)       # measured 0.3712 (0.3715 with 5x coarser propeller tables)
    assert h_n_free == pytest.approx(0.44, abs=0.03)  # measured 0.4417 (0.4420)


def test_power_off_is_linear_in_CL_and_gives_the_design_points(power_off, power_on, geometry):
    from lab.aircraft_design.jetstream import design_neutral_points, load_design
    NP = design_neutral_points(load_design())
    h_n, s_off, _ = _slopes(power_off.points, geometry.S_m2, power_off.points.elevator_rad)
    h_n_free, _, _ = _slopes(power_off.points, geometry.S_m2, _ch(power_off.points))
    _, s_on, _ = _slopes(power_on.points, geometry.S_m2, power_on.points.elevator_rad)
    pts = power_off.points
    CL = 2 * pts.nz * pts.weight_N / (pts.rho_kg_m3 * pts.V_tas_m_s ** 2 * geometry.S_m2)
    for h, idx in pts.groupby("cg_h").groups.items():
        fit = np.polyfit(CL[idx], pts.elevator_rad[idx], 1)
        resid = pts.elevator_rad[idx] - np.polyval(fit, CL[idx])
        # straight in C_L to well inside an elevator transducer's 0.1 deg (measured rms 0.017 deg)
        assert np.degrees(np.sqrt(np.mean(resid ** 2))) < 0.05, h
    # the switch changes the trim curves: power on flattens every slope (thrust line and slipstream)
    assert np.all(np.abs(s_on) < 0.85 * np.abs(s_off))
    # trim gradients power off = design formulae (0.3986 / 0.4648) within 0.005 cbar (the issue's)
    assert h_n == pytest.approx(NP["h_n"], abs=0.005)
    assert h_n_free == pytest.approx(NP["h_n_free"], abs=0.005)


@pytest.mark.parametrize("weight_kg", [5000.0, 6950.0])
@pytest.mark.parametrize("cg_h", [0.15, 0.40])
def test_trims_across_speed_cg_and_weight(weight_kg, cg_h):
    ac = Aircraft.load("jetstream")
    ac.set_loading(weight_kg=weight_kg, cg_h=cg_h)
    for v in (110.0, 165.0, 220.0):
        tr = trim(ac, FlightCondition(ALT_M, V_cas_m_s=v * U.KT_TO_M_S), tab="hands_off")
        assert tr.max_residual < 1e-6 and abs(tr.controls["stick_force_N"]) < 1.0


def test_frozen_state_points_equal_design_through_the_lab(geometry):
    from lab.aircraft_design.jetstream import design_neutral_points, load_design
    NP = design_neutral_points(load_design())
    ac = Aircraft.load("jetstream")
    ac.set_loading(cg_h=0.27)
    ac.fdm["aero/power-effects-on"] = 0.0
    trim(ac, FlightCondition(ALT_M, V_cas_m_s=160 * U.KT_TO_M_S), tab="hands_off")
    fz = frozen_neutral_points(ac)
    # 0.005 cbar (the issue's); measured 0.0001-0.0002
    assert fz.h_n == pytest.approx(NP["h_n"], abs=0.005)
    assert fz.h_n_free == pytest.approx(NP["h_n_free"], abs=0.005)
