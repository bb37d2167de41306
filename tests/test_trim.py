"""The lab's trim solver on real JSBSim aircraft: steadiness, modes, cg effect and failures."""
import math

import numpy as np
import pytest

from lab import units as U
from lab.errors import FlightConditionError, TrimError
from lab.flight.aircraft import Aircraft
from lab.flight.fly import fly
from lab.flight.trim import FlightCondition, trim

from conftest import B737_COND, C172_COND


def _drift(ac, tr, seconds=30.0):
    rec = fly(ac, tr, [], seconds, rate_hz=10)
    V, gam, phi, h = rec["V_tas_m_s"], rec["gamma_rad"], rec["phi_rad"], rec["h_m"]
    return {"dV": np.max(np.abs(V - V[0])), "dgamma_deg": np.degrees(np.max(np.abs(gam - gam[0]))),
            "phi_deg": np.degrees(np.max(np.abs(phi))), "dh": np.max(np.abs(h - h[0]))}


def test_c172p_trim_is_steady_for_30s(c172p):
    tr = trim(c172p, C172_COND)
    assert tr.max_residual < 1e-6
    d = _drift(c172p, tr)
    # bounds: a six-axis trim of residual < 1e-6 m/s^2 leaves only the slow fuel-burn drift:
    # measured |dV| 0.003 m/s, |dgamma| 0.003 deg, |phi| 0.002 deg, |dh| 0.04 m over 30 s
    assert d["dV"] < 0.05 and d["dgamma_deg"] < 0.05 and d["phi_deg"] < 0.05 and d["dh"] < 0.5, d


def test_737_trim_is_steady_for_30s(b737):
    tr = trim(b737, B737_COND)
    assert tr.max_residual < 1e-6
    d = _drift(b737, tr)
    # bounds: measured |dV| 0.20 m/s, |dgamma| 0.08 deg, |dh| 4.8 m in 30 s; about half of it is
    # fuel burn (lighter aircraft climbs), the rest the slow phugoid excited by it
    assert d["dV"] < 0.5 and d["dgamma_deg"] < 0.2 and d["phi_deg"] < 0.05 and d["dh"] < 10.0, d


def test_trim_result_fields(c172p):
    tr = trim(c172p, C172_COND)
    d = tr.to_dict()
    for k in ("aircraft", "cg_h", "weight_N", "altitude_m", "V_tas_m_s", "V_cas_m_s", "rho_kg_m3", "CL",
              "alpha_rad", "theta_rad", "elevator_rad", "throttle", "stick_force_N", "tab_rad"):
        assert k in d
    assert d["stick_force_N"] is None and d["tab_rad"] is None  # stock aircraft model neither
    assert d["V_cas_m_s"] == pytest.approx(100 * U.KT_TO_M_S, rel=1e-6)
    assert d["altitude_m"] == pytest.approx(4000 * U.FT_TO_M, abs=0.01)
    # C_L = 2 n W / (rho V^2 S) by definition
    assert d["CL"] == pytest.approx(2 * d["weight_N"] / (d["rho_kg_m3"] * d["V_tas_m_s"] ** 2 * c172p.geometry.S_m2))
    # ...and it matches the aerodynamic lift coefficient JSBSim computes within the thrust's share
    # of lift (T sin(alpha) / W < 1% here)
    cl_aero = c172p.fdm["forces/fwz-aero-lbs"] / (c172p.fdm["aero/qbar-psf"] * c172p.fdm["metrics/Sw-sqft"])
    assert cl_aero == pytest.approx(d["CL"], rel=0.02)


def test_throttle_fixed_retrim_changes_flight_path_not_throttle(c172p):
    tr0 = trim(c172p, C172_COND)
    thr = tr0.controls["throttle"]
    slow = FlightCondition(C172_COND.altitude_m, V_cas_m_s=85 * U.KT_TO_M_S)
    tr1 = trim(c172p, slow, mode="throttle_fixed", throttle=thr)
    assert tr1.controls["throttle"] == pytest.approx(thr, abs=1e-12)
    # same power, lower speed: less drag at 85 than at 100 KCAS on this side of the drag curve ->
    # the surplus climbs: gamma > +0.5 deg (measured +2.1 deg)
    assert math.degrees(tr1.state["gamma_rad"]) > 0.5
    assert tr1.state["V_cas_m_s"] == pytest.approx(85 * U.KT_TO_M_S, rel=1e-6)
    # and the elevator moved nose-up (negative increment) to fly slower
    assert tr1.controls["elevator_rad"] < tr0.controls["elevator_rad"]


def _elevator_effectiveness(ac, tr):
    """Frozen-state dC_m/d(eta) [1/rad] at the trim: elevator command perturbed +-, run_ic."""
    from lab.flight.controls import surface_map
    f = ac.fdm
    sm = surface_map(ac)
    prop = "fcs/pitch-trim-cmd-norm"
    c0 = f[prop]
    qSc = f["aero/qbar-psf"] * f["metrics/Sw-sqft"] * f["metrics/cbarw-ft"]
    vals = []
    f.set_trim_status(True)
    for dc in (+0.02, -0.02):
        f[prop] = c0 + dc
        f.run_ic()
        vals.append((sm.sign["elevator"] * f["fcs/elevator-pos-rad"], f["moments/m-aero-lbsft"] / qSc))
    f[prop] = c0
    f.run_ic()
    f.set_trim_status(False)
    (e1, m1), (e2, m2) = vals
    return (m1 - m2) / (e1 - e2)


def test_aft_cg_needs_less_nose_up_elevator_sign_and_size():
    """Cook eq 3.13: moving the cg aft by dh adds C_L dh of nose-up moment, which the elevator
    cancels with d(eta) = -C_L dh / C_m_eta (> 0: less nose-up elevator)."""
    ac = Aircraft.load("737")
    ac.set_loading(cg_h=0.15)
    fwd = trim(ac, B737_COND)
    cm_eta = _elevator_effectiveness(ac, fwd)
    ac.set_loading(cg_h=0.30)
    aft = trim(ac, B737_COND)
    assert aft.weight_N == pytest.approx(fwd.weight_N, rel=1e-9)
    d_eta = aft.controls["elevator_rad"] - fwd.controls["elevator_rad"]
    assert d_eta > 0  # sign: less nose-up (less negative) elevator
    expected = -0.5 * (fwd.CL + aft.CL) * 0.15 / cm_eta
    # size: within 15%; the simple moment balance ignores the tail-lift share of C_L and the
    # thrust-line moment change, measured together at ~5% on the 737
    assert d_eta == pytest.approx(expected, rel=0.15)


def test_pullup_and_turn_trims(c172p):
    n = 1.5
    pu = trim(c172p, C172_COND, mode="pullup", load_factor=n)
    V = pu.state["V_tas_m_s"]
    assert pu.state["q_rad_s"] == pytest.approx(U.G0_M_S2 * (n - 1) / V, rel=1e-9)
    # the flown record shows the load factor (first 0.1 s, before the pull-up geometry changes);
    # 0.01 g: the accelerometer's nz also carries the thrust's normal component (~0.3%)
    rec = fly(c172p, pu, [], 0.1)
    assert rec["nz"][0] == pytest.approx(n, abs=0.01)
    lvl = trim(c172p, C172_COND)
    assert pu.controls["elevator_rad"] < lvl.controls["elevator_rad"]  # more nose-up elevator per g
    # 1e-5: the 0.1 s flight in between burnt a little fuel
    assert pu.CL == pytest.approx(n * lvl.CL, rel=1e-5)
    tu = trim(c172p, C172_COND, mode="turn", load_factor=1.2)
    phi = tu.state["phi_rad"]
    assert math.cos(phi) == pytest.approx(1 / 1.2, rel=1e-9)
    psidot = U.G0_M_S2 * math.tan(phi) / tu.state["V_tas_m_s"]
    th = tu.state["theta_rad"]
    # Cook Ex 2.3 body rates of a steady turn
    assert tu.state["q_rad_s"] == pytest.approx(psidot * math.sin(phi) * math.cos(th), rel=1e-6)
    assert tu.state["r_rad_s"] == pytest.approx(psidot * math.cos(phi) * math.cos(th), rel=1e-6)


def test_below_stall_fails_with_reason_and_simulator_stays_usable(c172p):
    slow = FlightCondition(C172_COND.altitude_m, V_cas_m_s=35 * U.KT_TO_M_S)
    with pytest.raises(TrimError) as e:
        trim(c172p, slow)
    msg = str(e.value)
    assert "below stall" in msg and "35.0 KCAS" in msg and "residual" in msg
    assert e.value.residuals and e.value.reason
    tr = trim(c172p, C172_COND)  # usable afterwards
    assert tr.max_residual < 1e-6


def test_beyond_power_available_fails_with_reason(c172p):
    fast = FlightCondition(C172_COND.altitude_m, V_cas_m_s=170 * U.KT_TO_M_S)
    with pytest.raises(TrimError) as e:
        trim(c172p, fast)
    assert "beyond power available" in str(e.value)


def test_a_lab_aircraft_is_not_trimmed_past_its_modelled_envelope_or_its_tab_stop():
    """The lab Jetstream's aerodynamics are low-Mach (lab.toml [envelope] max_mach 0.55): Mach 0.94
    "trimmed" before (throttle 0.57, and Mach 47 too); now one FlightConditionError naming the limit,
    and the simulator still trims inside it."""
    ac = Aircraft.load("jetstream")
    with pytest.raises(FlightConditionError, match=r"Mach 0\.940, beyond jetstream's modelled envelope \(Mach 0\.55"):
        trim(ac, FlightCondition(3048.0, V_tas_m_s=600 * U.KT_TO_M_S), tab="hands_off")
    tr = trim(ac, FlightCondition(3048.0, V_cas_m_s=160 * U.KT_TO_M_S), tab="hands_off")
    assert tr.max_residual < 1e-6 and tr.state["mach"] < 0.55
    # a tab asked beyond its stop is refused (it was flown at the stop, 15 deg, without a word)
    with pytest.raises(FlightConditionError, match=r"beyond jetstream's tab travel: it stops at 0\.262 rad"):
        trim(ac, FlightCondition(3048.0, V_cas_m_s=160 * U.KT_TO_M_S), tab=5.0)


def test_bad_conditions_are_refused():
    with pytest.raises(FlightConditionError, match="exactly one airspeed"):
        FlightCondition(1000.0, V_cas_m_s=50.0, mach=0.2)
    with pytest.raises(FlightConditionError, match="exactly one airspeed"):
        FlightCondition(1000.0)
    with pytest.raises(FlightConditionError, match="positive"):
        FlightCondition(1000.0, V_cas_m_s=-3.0)


def test_bad_trim_requests_are_refused(c172p):
    with pytest.raises(FlightConditionError, match="throttle"):
        trim(c172p, C172_COND, mode="throttle_fixed")
    with pytest.raises(FlightConditionError, match="load factor"):
        trim(c172p, C172_COND, mode="pullup", load_factor=1.0)
    with pytest.raises(FlightConditionError, match="unknown trim mode"):
        trim(c172p, C172_COND, mode="loop")
    with pytest.raises(FlightConditionError, match="no trim tab"):
        trim(c172p, C172_COND, tab=0.01)
    with pytest.raises(FlightConditionError, match="stick force"):
        trim(c172p, C172_COND, tab="hands_off")


def test_lab_root_aircraft_trims_and_flies():
    ac = Aircraft.load("labtest")
    ac.set_loading(cg_h=0.25)
    tr = trim(ac, C172_COND)
    assert tr.max_residual < 1e-6 and tr.cg_h == pytest.approx(0.25, abs=1e-6)
    rec = fly(ac, tr, [], 10.0, rate_hz=10)
    assert np.max(np.abs(rec["V_tas_m_s"] - rec["V_tas_m_s"][0])) < 0.05
