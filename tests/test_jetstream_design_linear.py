"""The jetstream's design linear model (lab/aircraft_design/linear.py) against JSBSim.

At the replay's mode-identification point (10000 ft, 160 KCAS, default loading 6500 kg, h 0.275),
measured here (JSBSim 1.3.3, dt = 1/120 s) — design model | as flown (``mode_truth()``) |
FGLinearization (``mode_truth("continuous")``):

    short period  ω_n 2.0662 | 2.0789 | 2.0739   ζ 0.4953 | 0.4736 | 0.4940
    phugoid (h)   ω_n 0.1121 | 0.1119 | 0.1116   ζ 0.0767 | 0.0750 | 0.0788
    Dutch roll    ω_n 1.9337 | 1.9262 | 1.9337   ζ 0.1318 | 0.1347 | 0.1318
    roll          λ −2.7218 | −2.7539 | −2.7218 1/s
    spiral        λ +0.001725 | +0.001726 | +0.001725 1/s

The design model *is* FGLinearization's continuous model (lateral A and B to 1e-8; longitudinal
columns u, w, h to 2e-5) except where FGLinearization is known to be wrong on this aircraft (its
α̇ row misses the FCS-computed tail incidence: the q and θ columns; lab.flight.linearise). The gaps
to the as-flown truth are JSBSim's discrete flight, and each is explained to a fraction of a percent:

* roll: JSBSim integrates the rates with rectangular Euler; ``ln(1 + λ dt)/dt`` of the design's
  root is −2.7532 (flown −2.7539, −0.03 %);
* short period: the XML computes α_T in the FCS, which runs before FGAuxiliary updates α and q,
  so the flown tail sees them one frame late (an extra −(1 − dε/dα) dt α̇ in α_T, −29 % of the
  downwash-lag M_ẇ). With ``tail_delay_s = dt`` and the Euler map the design gives ω_n 2.0753,
  ζ 0.4730 (flown 2.0789, 0.4736: −0.17 %, −0.1 %);
* Dutch roll, phugoid: each propeller's speed is a dynamic state in JSBSim (≈1 s); the design
  model (like FGLinearization) takes it settled. Measured with the shaft speed frozen instead
  (differential thrust under yaw rate −254 N s/m per propeller against −29 settled) the Dutch-roll
  ζ would be 0.144; flown lies between, less the Euler shift. At 140 KCAS the phugoid ζ gap is
  −10 % (0.0755 against 0.0840; FGLinearization 0.0786) — not tested here, stated in the notes.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from lab import units as U  # noqa: E402
from lab.aircraft_design.jetstream import design_neutral_points, load_design  # noqa: E402
from lab.aircraft_design.linear import (  # noqa: E402
    DesignModelError,
    design_linear_models,
    design_linear_models_at_trim,
)
from lab.errors import FlightConditionError, FlightLabError  # noqa: E402
from lab.flight.aircraft import Aircraft  # noqa: E402
from lab.flight.linearise import linearise  # noqa: E402
from lab.flight.trim import FlightCondition, trim  # noqa: E402
from lab.linear.model import from_matrices  # noqa: E402
from lab.linear.modes import analyse  # noqa: E402
from lab.static.truth import frozen_neutral_points  # noqa: E402

COND = FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=160 * U.KT_TO_M_S)
D = load_design()


def _modes(out):
    """Short period from the 4-state model, phugoid with height, lateral modes (as mode_truth)."""
    r = {}
    for model, names in ((out["longitudinal"], ("short_period",)),
                         (out["longitudinal_with_height"], ("phugoid",)),
                         (out["lateral"], ("roll", "spiral", "dutch_roll"))):
        an = analyse(model)
        for n in names:
            r[n] = an.mode(n)
    return r


def _euler(lam, dt):
    """The root a rectangular-Euler step of dt flies for the continuous root λ (fitted back)."""
    return complex(np.log(1 + complex(lam) * dt) / dt)


@pytest.fixture(scope="module")
def replay():
    ac = Aircraft.load("jetstream")
    tr = trim(ac, COND)
    dt = ac.fdm.get_delta_t()
    design = design_linear_models_at_trim(ac, tr)
    delayed = design_linear_models_at_trim(ac, tr, tail_delay_s=dt)
    wind = design_linear_models_at_trim(ac, tr, axes="wind")
    f = ac.fdm
    sim = {"rpm": f["propulsion/engine[0]/propeller-rpm"],
           "blade": f["propulsion/engine[0]/blade-angle"],
           "k_s": f["aero/slipstream-factor"], "alpha_T": f["aero/alpha-tail-rad"]}
    lin = linearise(ac.fdm)
    frozen_on = frozen_neutral_points(ac)  # power on, as trimmed
    return SimpleNamespace(ac=ac, tr=tr, dt=dt, design=design, delayed=delayed, wind=wind,
                           lin=lin, flown=lin.mode_truth(), cont=lin.mode_truth("continuous"),
                           frozen_on=frozen_on, sim=sim)


# ------------------------------------------------------------------------------------ (a) builds
def test_builds_at_the_replay_condition(replay):
    out = replay.design
    lon, lat, lonh = out["longitudinal"], out["lateral"], out["longitudinal_with_height"]
    assert lon.states == ("u", "w", "q", "theta") and lon.inputs == ("eta", "tau")
    assert lat.states == ("v", "p", "r", "phi", "psi") and lat.inputs == ("xi", "zeta")
    assert lonh.states == ("u", "w", "q", "theta", "h")
    assert lon.frame == lat.frame == "body" and lon.source == "dimensionless"
    assert all(math.isfinite(v) for v in out["derivatives"].values())
    assert set(out["derivatives"]) >= {"X_u", "Z_w", "M_q", "M_wdot", "Y_v", "L_p", "N_r", "N_zeta"}
    assert out["notes"] and all(isinstance(n, str) for n in out["notes"])
    t, s = out["trim"], replay.tr.state
    # the design trims where JSBSim trims (the XML is the design's): alpha, eta, thrust
    # (measured 2e-10 rad, 2e-9 rad, 4e-9 relative)
    assert t["design_alpha_rad"] == pytest.approx(s["alpha_rad"], abs=1e-7)
    assert t["design_eta_rad"] == pytest.approx(replay.tr.controls["elevator_rad"], abs=1e-7)
    assert t["design_thrust_N"] == pytest.approx(s["thrust_N"], rel=1e-6)
    # the mirrored propeller tables and governor give JSBSim's own steady state (measured to
    # 1e-6 rpm, 1e-6 deg, 7e-8 throttle)
    assert t["propeller_rpm"] == pytest.approx(replay.sim["rpm"], abs=0.01)
    assert t["blade_angle_deg"] == pytest.approx(replay.sim["blade"], abs=1e-3)
    assert t["throttle"] == pytest.approx(replay.tr.controls["throttle"], abs=1e-5)
    assert t["k_s"] == pytest.approx(replay.sim["k_s"], rel=1e-9)
    assert t["alpha_T_rad"] == pytest.approx(replay.sim["alpha_T"], abs=1e-9)
    # the inertias are the simulator's, with Cook's I_xz = -(JSBSim's ixz)
    mp = replay.ac.mass_properties()
    assert out["inertia"]["Ixz_cook"] == pytest.approx(-mp.Ixz_kg_m2)
    assert lat.flight_condition["I_xz"] == pytest.approx(-mp.Ixz_kg_m2)


def test_factors_of_two_and_the_tail_terms():
    """Cook's rate derivatives per (p b/V), (q cbar/V) from the XML's per (p b/2V), (q cbar/2V)."""
    out = design_linear_models(V_tas_m_s=95.0, rho_kg_m3=0.905, mass_kg=6500.0, cg_h=0.30,
                               thrust_model="constant_thrust")
    d, t = out["derivatives"], out["trim"]
    g = {k: D[k] for k in D.entries}
    S, b, c = g["geometry.wing_area_m2"], g["geometry.wing_span_m"], g["geometry.mac_m"]
    sr, lT_c = g["tail.area_m2"] / S, g["tail.arm_m"] / c
    VT = sr * lT_c
    ks, a1, de, ca = t["k_s"], g["tail.a1_per_rad"], g["tail.deps_dalpha"], math.cos(t["alpha_rad"])
    arm = (t["cg_h"] - g["wing_body.h0"]) * c / b
    assert d["L_p"] == pytest.approx(g["lateral.cl_p_per_rad"] / 2, rel=1e-12)
    assert d["Y_p"] == pytest.approx(g["lateral.cy_p_per_rad"] / 2, rel=1e-12)
    assert d["Y_r"] == pytest.approx(g["lateral.cy_r_per_rad"] / 2, rel=1e-12)
    assert d["L_r"] == pytest.approx(
        (g["lateral.cl_r_per_rad"] + g["lateral.cl_r_cl_per_rad"] * t["C_Lwb"]) / 2, rel=1e-12)
    assert d["N_p"] == pytest.approx(
        (g["lateral.cn_p_cl_per_rad"] * t["C_Lwb"] + arm * g["lateral.cy_p_per_rad"]) / 2, rel=1e-12)
    assert d["N_r"] == pytest.approx(
        (g["lateral.cn_r_per_rad"] + arm * g["lateral.cy_r_per_rad"]) / 2, rel=1e-12)
    # sideslip: JSBSim's wind-to-body turn adds -C_D to the body side force; the side force at the
    # aerodynamic centre, ahead of the cg, takes ~10 % off the weathercock stability
    assert d["Y_v"] == pytest.approx(g["lateral.cy_beta_per_rad"] - t["C_D"], rel=1e-12)
    assert d["N_v"] == pytest.approx(g["lateral.cn_beta_per_rad"] + arm * d["Y_v"], rel=1e-12)
    # pitch damping: the wing-body share per (q cbar/2V) halves; the tail's q l_T/V does not
    M_q = (g["wing_body.cm_q_per_rad"] / 2 - ks * VT * a1 * lT_c
           + (t["cg_h"] - g["wing_body.h0"]) * sr * ks * a1 * lT_c * ca)
    assert d["M_q"] == pytest.approx(M_q, rel=1e-12)
    assert d["Z_q"] == pytest.approx(-sr * ks * a1 * lT_c * ca, rel=1e-12)
    M_wdot = (-VT + (t["cg_h"] - g["wing_body.h0"]) * sr * ca) * ks * a1 * de * lT_c * ca
    assert d["M_wdot"] == pytest.approx(M_wdot, rel=1e-12)
    # Cook's xi is minus JSBSim's aileron-pos-rad
    assert d["L_xi"] == pytest.approx(-g["ailerons.cl_da_per_rad"], rel=1e-12)


# ------------------------------------------------------------------- (b) modes against the truth
def test_modes_against_the_as_flown_truth(replay):
    de, fl = _modes(replay.design), replay.flown

    def rel(a, b):
        return a / b - 1

    sp, ph, dr = de["short_period"], de["phugoid"], de["dutch_roll"]
    # short period: measured -0.61 % in ω_n, +4.6 % in ζ; the ζ gap is the FCS frame delay of the
    # tail incidence plus Euler (next test), not a modelling error
    assert abs(rel(sp.wn_rad_s, fl["short_period"].wn_rad_s)) < 0.015
    assert 0.0 < rel(sp.zeta, fl["short_period"].zeta) < 0.06
    # Dutch roll: measured +0.39 %, -2.2 % (propeller-speed dynamics raise the flown ζ, Euler
    # lowers it)
    assert abs(rel(dr.wn_rad_s, fl["dutch_roll"].wn_rad_s)) < 0.01
    assert abs(rel(dr.zeta, fl["dutch_roll"].zeta)) < 0.04
    # roll: measured -1.16 %, JSBSim's Euler-integrated rates (next test)
    assert abs(rel(de["roll"].eigenvalue.real, fl["roll"].eigenvalue.real)) < 0.02
    # spiral: +0.001725 against +0.001726 1/s (-0.06 %); the slow root is sensitive to every
    # lateral derivative, so 3 % still catches a wrong one
    assert de["spiral"].eigenvalue.real > 0
    assert abs(rel(de["spiral"].eigenvalue.real, fl["spiral"].eigenvalue.real)) < 0.03
    # phugoid (density gradient kept, as mode_truth): measured +0.14 %, +2.2 %; its damping
    # follows the propellers' speed dynamics (flown vs FGLinearization differ by 5 % here)
    assert abs(rel(ph.wn_rad_s, fl["phugoid"].wn_rad_s)) < 0.01
    assert abs(rel(ph.zeta, fl["phugoid"].zeta)) < 0.05


def test_the_gaps_are_jsbsims_discrete_flight(replay):
    fl, dt = replay.flown, replay.dt
    de = _modes(replay.design)
    # roll: ln(1 + λ dt)/dt of the design root is what Euler flies (measured -0.03 %)
    lam = _euler(de["roll"].eigenvalue, dt)
    assert lam.real == pytest.approx(fl["roll"].eigenvalue.real, rel=0.002)
    # short period: one-frame tail delay + Euler map: ω_n -0.17 %, ζ -0.1 % measured
    sp = _euler(analyse(replay.delayed["longitudinal"]).mode("short_period").eigenvalue, dt)
    assert abs(sp) == pytest.approx(fl["short_period"].wn_rad_s, rel=0.005)
    assert -sp.real / abs(sp) == pytest.approx(fl["short_period"].zeta, rel=0.005)
    # the delay alone lowers the short-period damping by 3 % (0.4953 -> 0.4797)
    z0 = de["short_period"].zeta
    z1 = analyse(replay.delayed["longitudinal"]).mode("short_period").zeta
    assert 0.02 < 1 - z1 / z0 < 0.045


def test_design_is_fglinearization_without_its_alphadot_trap(replay):
    """The same aircraft as FGLinearization's continuous Jacobian, derivative for derivative."""
    de, co, lin = replay.design, replay.cont, replay.lin
    # lateral: A (v, p, r rows and columns) and B to rounding (measured 8e-9 relative); the
    # kinematic rows differ by convention only (Cook's phi-dot = p against Euler-angle rates)
    Ad, Ac = de["lateral"].A, lin.continuous.lateral.A
    assert np.allclose(Ad[:3, :4], Ac[:3, :4], rtol=1e-6, atol=1e-8)
    assert np.allclose(de["lateral"].B[:3], lin.continuous.lateral.B[:3], rtol=1e-6, atol=1e-8)
    # roots: Dutch roll and roll to 1e-8 measured; the spiral, a near-cancellation of the
    # kinematic terms that the two conventions write differently, to 2.5e-5
    for n, tol in (("dutch_roll", 1e-6), ("roll", 1e-6), ("spiral", 1e-4)):
        assert _modes(de)[n].eigenvalue == pytest.approx(co[n].eigenvalue, rel=tol), n
    # longitudinal: the u, w and h columns (measured 1.7e-5 absolute); FGLinearization's q and
    # theta columns miss the tail's q term (its alpha-dot row is computed before the FCS sees the
    # perturbation): with them put in, the design's phugoid is FGLinearization's
    Ah, Ach = de["longitudinal_with_height"].A, lin.continuous.longitudinal_with_height.A
    assert np.allclose(Ah[:, [0, 1, 4]], Ach[:, [0, 1, 4]], atol=1e-4)
    A2 = Ah.copy()
    A2[:, [2, 3]] = Ach[:, [2, 3]]
    m2 = from_matrices(A2, de["longitudinal_with_height"].B, states=["u", "w", "q", "theta", "h"],
                       inputs=["eta", "tau"], frame="body")
    ph = analyse(m2).mode("phugoid")
    assert ph.wn_rad_s == pytest.approx(co["phugoid"].wn_rad_s, rel=1e-3)
    assert ph.zeta == pytest.approx(co["phugoid"].zeta, rel=2e-3)
    # and the design's Z_q is what linearise's docstring measured with the FCS converged
    # (-0.77 m/s/rad there, at 140 KCAS; -0.88 here)
    U_e = de["longitudinal"].flight_condition["U_e"]
    assert -1.0 < de["longitudinal"].A[1, 2] - U_e < -0.7


def test_wind_axes_are_the_same_aircraft(replay):
    b, w = replay.design, replay.wind
    assert w["longitudinal"].frame == "wind"
    eb, ew = (np.sort_complex(np.linalg.eigvals(m["lateral"].A)) for m in (b, w))
    assert np.allclose(eb, ew, atol=1e-9)
    # wind axes are exact; body axes leave out the alpha-dot term's u-dot part (measured 3e-4
    # on the short-period root)
    assert all(abs(v) < 1e-12 for v in w["omitted"].values())
    for n in ("short_period", "phugoid"):
        lb = analyse(b["longitudinal"]).mode(n).eigenvalue
        lw = analyse(w["longitudinal"]).mode(n).eigenvalue
        assert abs(lb - lw) / abs(lw) < 2e-3


# -------------------------------------------------------------- (c) static margin from M_w, Z_w
def test_static_margin_from_the_derivatives(replay):
    """h_n − h = M_w/(Z_w + C_D) in wind axes (M_w = C_mα, Z_w = −(C_Lα + C_D); Cook eq 3.14-3.18)."""
    NP = design_neutral_points(D)
    t = replay.tr
    mp = replay.ac.mass_properties()
    off = design_linear_models(V_tas_m_s=t.state["V_tas_m_s"], rho_kg_m3=t.state["rho_kg_m3"],
                               mass_kg=mp.mass_kg, cg_h=mp.cg_h, I_kg_m2=mp, power_effects=False,
                               axes="wind")

    def h_n(out):
        d = out["derivatives"]
        return out["trim"]["cg_h"] + d["M_w"] / (d["Z_w"] + out["trim"]["C_D"])

    # power off against the design formula (3.18 with the total lift slope): measured 0.39816
    # against 0.39858. The 4e-4 is JSBSim's moment transfer, (h - h_0)(C_L cos α + C_D sin α)
    # where eq 3.18 has (h - h_0) C_L: (h - h_0)(1 - C_Nα/C_Lα) = -4.5e-4 at α = 3.6 deg.
    assert h_n(off) == pytest.approx(NP["h_n"], abs=1e-3)
    assert h_n(off) == pytest.approx(off["static"]["h_n"], abs=2e-5)
    # power on (as trimmed) against JSBSim's frozen-state point: measured 0.40372 against 0.40418
    # (frozen_neutral_points does not subtract the transfer of the alpha-dot tail lift, ~3e-4)
    on = h_n(replay.wind)
    assert on == pytest.approx(replay.frozen_on.h_n, abs=1e-3)
    # the slipstream (k_s = 1.021) moves the point aft: +0.0056 cbar measured
    assert 0.004 < on - h_n(off) < 0.008
    # Cook's approximation M_w/Z_w (C_D neglected) is 0.0011 forward of it
    d = replay.wind["derivatives"]
    assert 0.0005 < on - (mp.cg_h + d["M_w"] / d["Z_w"]) < 0.002


def test_design_inertias_follow_the_loading():
    """Without I_kg_m2 the design's loading gives JSBSim's inertias (measured to 1e-4: JSBSim's
    kg m2 -> slug ft2 constant differs from the lab's in the 5th figure)."""
    ac = Aircraft.load("jetstream")
    mp = ac.set_loading(weight_kg=6950.0, cg_h=0.20)
    out = design_linear_models(V_tas_m_s=95.0, rho_kg_m3=0.905, mass_kg=mp.mass_kg, cg_h=mp.cg_h)
    inertia = out["inertia"]
    for k in ("Ixx", "Iyy", "Izz", "Ixz"):
        assert inertia[k] == pytest.approx(getattr(mp, f"{k}_kg_m2"), rel=3e-4), k


# ------------------------------------------------------------------------------- (d) bad input
def test_an_aircraft_without_a_design_file_is_refused(replay):
    with pytest.raises(DesignModelError, match="no design file"):
        design_linear_models_at_trim(Aircraft.load("c172p"), replay.tr)


@pytest.mark.parametrize("kw, error, match", [
    ({"V_tas_m_s": -10.0}, FlightConditionError, "V_tas_m_s"),
    ({"rho_kg_m3": 0.0}, FlightConditionError, "rho_kg_m3"),
    ({"V_tas_m_s": 35.0}, FlightConditionError, "linear lift range"),
    ({"mass_kg": 4000.0}, FlightConditionError, "lightest loading"),
    ({"thrust_model": "jet"}, DesignModelError, "thrust_model"),
    ({"I_kg_m2": {"Ixx": 1.0}}, FlightConditionError, "Iyy"),
])
def test_bad_input_raises_a_lab_error(kw, error, match):
    args = {"V_tas_m_s": 95.0, "rho_kg_m3": 0.905, "mass_kg": 6500.0, "cg_h": 0.275, **kw}
    with pytest.raises(error, match=match) as info:
        design_linear_models(**args)
    assert isinstance(info.value, FlightLabError)
