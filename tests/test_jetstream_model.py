"""The lab's own aircraft, `jetstream`: design file, generated XML and the flying model.

Real (short) JSBSim flights. Every tolerance says why it is what it is.
"""
from __future__ import annotations


import pytest

jsbsim = pytest.importorskip("jsbsim")

from lab.aircraft_design import jetstream as js  # noqa: E402
from lab.aircraft_design.jetstream import (  # noqa: E402
    design_neutral_points,
    generate_files,
    load_design,
    models_root,
)
from lab.errors import ModelFileError  # noqa: E402
from lab.units import FT_TO_M, IN_TO_M, PSF_TO_PA  # noqa: E402

D = load_design()
NP = design_neutral_points(D)
CBAR_IN = D["geometry.mac_m"] / IN_TO_M
XLE_IN = D["geometry.x_lemac_m"] / IN_TO_M
ETA_MAX = D["elevator.max_rad"]
LB_PER_KG = 1 / 0.45359237

CONTRACT = [
    "fcs/elevator-cmd-norm", "fcs/pitch-trim-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
    "fcs/throttle-cmd-norm[0]", "fcs/throttle-cmd-norm[1]", "fcs/flap-cmd-norm", "gear/gear-cmd-norm",
    "fcs/elevator-pos-rad", "fcs/left-aileron-pos-rad", "fcs/right-aileron-pos-rad",
    "fcs/aileron-pos-rad", "fcs/rudder-pos-rad", "fcs/flap-pos-deg",
    "fcs/tab-cmd-rad", "fcs/tab-pos-rad", "fcs/elevator-free", "fcs/hinge-moment-coeff",
    "fcs/stick-force-N", "fcs/stick-friction-band-N", "aero/power-effects-on",
    "aero/alpha-tail-rad", "aero/downwash-rad", "aero/coefficient/Cm_alphadot_tail",
    "aero/coefficient/CL_alphadot_tail", "inertia/pointmass-location-X-inches[0]",
    "inertia/pointmass-weight-lbs[0]", "inertia/pointmass-weight-lbs[1]",
]


# ------------------------------------------------------------------------------------------
# helpers (the flying layer proper lives in lab/flight; these are the minimum to fly a test)
# ------------------------------------------------------------------------------------------

def make_fdm(tmp_path):
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(models_root()))
    fdm.set_output_path(str(tmp_path))
    fdm.set_debug_level(0)
    assert fdm.load_model("jetstream")
    return fdm


def h_of(fdm):
    return (fdm["inertia/cg-x-in"] - XLE_IN) / CBAR_IN


def set_loading(fdm, h, mass_kg):
    fixed = D["mass.empty_kg"] + 2 * D["mass.fuel_default_kg"] + D["mass.ballast_kg"]
    fdm["inertia/pointmass-weight-lbs[1]"] = (mass_kg - fixed) * LB_PER_KG
    x_nom_in = (D["geometry.x_lemac_m"] + D["mass.nominal_cg_h"] * D["geometry.mac_m"]) / IN_TO_M
    dx_in = (h - D["mass.nominal_cg_h"]) * CBAR_IN * mass_kg / D["mass.ballast_kg"]
    fdm["inertia/pointmass-location-X-inches[0]"] = x_nom_in + dx_in
    return dx_in * IN_TO_M


def start(fdm, vc_kt=160.0, alt_ft=10000.0, throttle=0.5):
    fdm["ic/h-sl-ft"] = alt_ft
    fdm["ic/vc-kts"] = vc_kt
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm.run_ic()
    for i in (0, 1):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle
    fdm["propulsion/set-running"] = -1
    fdm["gear/gear-cmd-norm"] = 0
    fdm["gear/gear-pos-norm"] = 0
    fdm.run()


def trimmed(tmp_path, h=0.275, mass_kg=6500.0, vc_kt=160.0, power_on=True, tab_rad=0.0):
    fdm = make_fdm(tmp_path)
    fdm["aero/power-effects-on"] = 1.0 if power_on else 0.0
    fdm["fcs/tab-cmd-rad"] = tab_rad
    set_loading(fdm, h, mass_kg)
    start(fdm, vc_kt)
    fdm["simulation/do_simple_trim"] = 1
    return fdm


def cm_cl_frozen(fdm):
    """Pitching-moment and lift coefficients of the current IC, alpha-dot terms removed."""
    q, S, c = fdm["aero/qbar-psf"], fdm["metrics/Sw-sqft"], fdm["metrics/cbarw-ft"]
    m = fdm["moments/m-aero-lbsft"] - fdm["aero/coefficient/Cm_alphadot_tail"]
    L = fdm["forces/fwz-aero-lbs"] - fdm["aero/coefficient/CL_alphadot_tail"]
    return m / (q * S * c), L / (q * S)


# ------------------------------------------------------------------------------------------
# design file and generated XML
# ------------------------------------------------------------------------------------------

def test_generated_files_match_design_toml():
    """The XML on disk is exactly what design.toml generates (regenerate: python -m lab.aircraft_design.jetstream)."""
    root = models_root()
    for rel, text in generate_files(D).items():
        on_disk = (root / rel).read_text(encoding="utf-8")
        assert on_disk == text, f"{rel} is stale: run `python -m lab.aircraft_design.jetstream`"


def test_generator_follows_the_design():
    """A changed coefficient reaches the XML (the comparison above is not vacuous)."""
    changed = D.replace(wing_body__h0=D["wing_body.h0"] + 0.05)
    assert js.generate_xml(changed) != js.generate_xml(D)
    x_old = (D["geometry.x_lemac_m"] + D["wing_body.h0"] * D["geometry.mac_m"])
    x_new = x_old + 0.05 * D["geometry.mac_m"]
    assert f"<x> {js._f(x_new)} </x>" in js.generate_xml(changed)


def test_every_design_entry_has_unit_and_source():
    assert len(D.entries) > 80
    for key, e in D.entries.items():
        assert str(e["source"]).strip(), key
        assert "unit" in e, key
    assert D.unit("geometry.wing_area_m2") == "m2"


def test_malformed_design_file_raises(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[wing]\narea = 25.0\n', encoding="utf-8")
    with pytest.raises(ModelFileError, match="value, unit and"):
        load_design(p)


def test_xml_comment_carries_lemac_and_mac():
    xml = js.generate_xml(D)
    assert f"x_LEMAC = {js._f(D['geometry.x_lemac_m'])} m   cbar = {js._f(D['geometry.mac_m'])} m" in xml


def test_design_neutral_points_are_the_book_formulae():
    """Eq 3.18 and 3.26 with this model's total lift slopes; the book's a_wb variant beside them.

    Tolerance 1e-12: pure arithmetic on the same inputs.
    """
    VT, de = NP["tail_volume"], NP["deps_dalpha"]
    assert NP["tail_volume"] == pytest.approx(
        D["tail.area_m2"] * D["tail.arm_m"] / (D["geometry.wing_area_m2"] * D["geometry.mac_m"]), abs=1e-12)
    assert NP["a"] == pytest.approx(NP["a_wb"] + NP["tail_area_ratio"] * NP["a_1"] * (1 - de), abs=1e-12)
    assert NP["h_n"] == pytest.approx(NP["h_0"] + VT * NP["a_1"] / NP["a"] * (1 - de), abs=1e-12)
    assert NP["h_n_free_book"] - NP["h_n_book"] == pytest.approx(
        -VT * NP["a_2"] * NP["b_1"] / (NP["a_wb"] * NP["b_2"]) * (1 - de), abs=1e-12)
    # the design the issue asks for: the free neutral point aft of the fixed one (b_1 > 0)
    assert NP["h_0"] < NP["h_n"] < NP["h_n_free"]


# ------------------------------------------------------------------------------------------
# the flying model
# ------------------------------------------------------------------------------------------

def test_loads_trims_and_flies_steady(tmp_path):
    """Full JSBSim trim at 160 KCAS / 10000 ft, then 20 s hands-off.

    Tolerances 0.5 kt and 0.3 deg: what the project's reference aircraft hold after a trim
    (jsbsim-notes), well above integration drift, far below any real departure.
    """
    fdm = trimmed(tmp_path)
    for name in CONTRACT:
        fdm[name]  # raises KeyError if the model lacks a contract property
    v0, g0 = fdm["velocities/vc-kts"], fdm["flight-path/gamma-deg"]
    assert fdm["propulsion/engine[0]/thrust-lbs"] > 100
    for _ in range(20 * 120):
        fdm.run()
    assert abs(fdm["velocities/vc-kts"] - v0) < 0.5
    assert abs(fdm["flight-path/gamma-deg"] - g0) < 0.3
    assert abs(fdm["attitude/phi-deg"]) < 1.0


@pytest.mark.parametrize("h, mass_kg", [(0.15, 6950.0), (0.40, 6950.0), (0.15, 5000.0), (0.40, 5000.0)])
def test_cg_and_weight_reachable_with_ballast(tmp_path, h, mass_kg):
    """h = (x_cg - x_LEMAC)/cbar is exact for this aircraft: tolerance 1e-6 (float round-off)."""
    fdm = make_fdm(tmp_path)
    dx = set_loading(fdm, h, mass_kg)
    assert abs(dx) <= D["mass.ballast_travel_m"]
    start(fdm, 150.0)
    assert h_of(fdm) == pytest.approx(h, abs=1e-6)
    assert fdm["inertia/weight-lbs"] / LB_PER_KG == pytest.approx(mass_kg, abs=1e-3)


@pytest.mark.parametrize("h", [0.15, 0.40])
def test_frozen_state_neutral_points_equal_design_power_off(tmp_path, h):
    """Controls fixed and free neutral points of the flying model equal eq 3.18 / 3.26.

    Frozen state: C_m and C_L at alpha_trim +- 0.5 deg (run_ic, q = 0), alpha-dot terms
    subtracted; for the free case the elevator is held at the model's own C_H = 0 float angle.
    Tolerance 0.005 cbar (the issue's): JSBSim transfers the body-axis normal force rather than
    the lift to the cg, which the book's formula ignores (measured difference ~2e-4).
    """
    fdm = trimmed(tmp_path, h=h, power_on=False)
    hh = h_of(fdm)
    a0 = fdm["aero/alpha-deg"]
    fixed = []
    for da in (-0.5, 0.5):
        fdm["ic/alpha-deg"] = a0 + da
        fdm.run_ic()
        fixed.append(cm_cl_frozen(fdm))
    h_n = hh - (fixed[1][0] - fixed[0][0]) / (fixed[1][1] - fixed[0][1])
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    free = []
    for da in (-0.5, 0.5):
        fdm["ic/alpha-deg"] = a0 + da
        fdm.run_ic()
        fdm["fcs/elevator-cmd-norm"] = fdm["fcs/elevator-float-rad"] / ETA_MAX
        fdm.run_ic()
        assert abs(fdm["fcs/hinge-moment-coeff"]) < 1e-9
        free.append(cm_cl_frozen(fdm))
    h_n_free = hh - (free[1][0] - free[0][0]) / (free[1][1] - free[0][1])
    assert h_n == pytest.approx(NP["h_n"], abs=0.005)
    assert h_n_free == pytest.approx(NP["h_n_free"], abs=0.005)


def test_stick_force_sign_pull_is_positive(tmp_path):
    """Stick held at a nose-up (negative) elevator -> C_H > 0 -> positive (pull) force, and
    F = g_eta qbar S_eta cbar_eta C_H. Tolerance 1e-9 relative: the same arithmetic in XML."""
    fdm = trimmed(tmp_path, h=0.15, vc_kt=150.0, tab_rad=0.0)
    assert fdm["fcs/elevator-pos-rad"] < 0
    ch, F = fdm["fcs/hinge-moment-coeff"], fdm["fcs/stick-force-N"]
    assert ch > 0 and F > 0
    q_pa = fdm["aero/qbar-psf"] * PSF_TO_PA
    k = fdm["aero/slipstream-factor"]
    expect_ch = k * (D["elevator.b0"] + D["elevator.b1_per_rad"] * fdm["aero/alpha-tail-rad"]
                     + D["elevator.b2_per_rad"] * fdm["fcs/elevator-pos-rad"]
                     + D["elevator.b3_per_rad"] * fdm["fcs/tab-pos-rad"])
    assert ch == pytest.approx(expect_ch, rel=1e-9)
    g = D["elevator.gearing_rad_m"]
    assert F == pytest.approx(g * q_pa * D["elevator.area_m2"] * D["elevator.chord_m"] * ch, rel=1e-9)
    # pushing (more positive eta) reduces the pull
    fdm["fcs/elevator-cmd-norm"] = 0.05
    fdm.run_ic()
    assert fdm["fcs/stick-force-N"] < F
    # a tab trailing edge down trims a pull force out (b3 < 0)
    fdm["fcs/elevator-cmd-norm"] = 0.0
    fdm["fcs/tab-cmd-rad"] = 0.05
    fdm.run_ic()
    assert fdm["fcs/stick-force-N"] < F


def test_stick_force_to_trim_rises_as_speed_falls(tmp_path):
    """Stable controls free (h < h_n'): with the tab fixed, flying slower needs more pull (3.31)."""
    forces = []
    for v in (170.0, 140.0):
        fdm = trimmed(tmp_path, h=0.20, vc_kt=v, tab_rad=0.05)
        forces.append(fdm["fcs/stick-force-N"])
    assert forces[1] > forces[0] + 5.0


@pytest.mark.parametrize("mode, settle_s, tol_rad", [(1, 0.5, 1e-4), (2, 3.0, 2e-3)])
def test_elevator_mode_switch(tmp_path, mode, settle_s, tol_rad):
    """Free modes float the elevator to C_H = 0; mode 0 brings back the stick-held angle.

    Tolerances: mode 1 is a 0.05 s lag, 10 time constants give 1e-4 rad; mode 2 is a lightly
    damped second-order follower of a float angle that moves with the aircraft, 2e-3 rad.
    """
    fdm = trimmed(tmp_path, h=0.275, vc_kt=160.0, tab_rad=0.0)
    eta_held = fdm["fcs/elevator-pos-rad"]
    assert abs(fdm["fcs/elevator-float-rad"] - eta_held) > 0.01   # untrimmed hinge moment
    fdm["fcs/elevator-free"] = mode
    for _ in range(int(settle_s * 120)):
        f_prev = fdm["fcs/elevator-float-rad"]
        fdm.run()
    # released, the aircraft pitches and the float angle moves: a follower of time constant T
    # lags a ramp by T * rate (T = lag for mode 1, D_e/(I_e omega^2) for mode 2)
    rate = abs(fdm["fcs/elevator-float-rad"] - f_prev) * 120.0
    T = (D["elevator.float_lag_s"] if mode == 1 else
         D["elevator.damping_N_m_s"] / D["elevator.inertia_kg_m2"] / fdm["fcs/elevator-omega2-rad2_s2"])
    err = abs(fdm["fcs/elevator-pos-rad"] - fdm["fcs/elevator-float-rad"])
    assert err <= 1.5 * T * rate + tol_rad
    # C_H = k_s b_2 (eta - eta_float)
    k = fdm["aero/slipstream-factor"]
    assert fdm["fcs/hinge-moment-coeff"] == pytest.approx(-k * abs(D["elevator.b2_per_rad"]) * (
        fdm["fcs/elevator-pos-rad"] - fdm["fcs/elevator-float-rad"]), abs=1e-9)
    fdm["fcs/elevator-free"] = 0
    fdm.run()
    assert fdm["fcs/elevator-pos-rad"] == pytest.approx(eta_held, abs=1e-12)


def test_power_effects_switch_changes_pitching_moment(tmp_path):
    """aero/power-effects-on = 0 removes the thrust-line moment and the slipstream factor.

    Tolerance 1e-6 relative on the thrust-line moment: it is (T0 + T1) dz, computed in the XML.
    """
    fdm = trimmed(tmp_path, vc_kt=130.0)
    fdm["ic/alpha-deg"] = fdm["aero/alpha-deg"]     # do_simple_trim leaves ic/ untouched
    fdm.run_ic()
    fdm.run_ic()                                    # second pass: FCS sees this frame's thrust
    T = fdm["propulsion/engine[0]/thrust-lbs"] + fdm["propulsion/engine[1]/thrust-lbs"]
    dz_ft = D["power_effects.thrust_line_below_cg_m"] / FT_TO_M
    assert T > 500
    assert fdm["aero/coefficient/Cm_thrust_offset"] == pytest.approx(T * dz_ft, rel=1e-6)
    assert fdm["aero/slipstream-factor"] > 1.01
    m_on = fdm["moments/m-aero-lbsft"] - fdm["aero/coefficient/Cm_alphadot_tail"]
    fdm["aero/power-effects-on"] = 0
    fdm.run_ic()
    fdm.run_ic()
    assert fdm["aero/coefficient/Cm_thrust_offset"] == 0.0
    assert fdm["aero/slipstream-factor"] == 1.0
    m_off = fdm["moments/m-aero-lbsft"] - fdm["aero/coefficient/Cm_alphadot_tail"]
    assert abs(m_off - m_on) > 0.5 * T * dz_ft
    # on again: the same moment comes back (same state, same thrust)
    fdm["aero/power-effects-on"] = 1
    fdm.run_ic()
    fdm.run_ic()
    m_again = fdm["moments/m-aero-lbsft"] - fdm["aero/coefficient/Cm_alphadot_tail"]
    assert m_again == pytest.approx(m_on, rel=1e-6, abs=1e-3 * T * dz_ft)


def test_friction_band_scatters_recorded_force_by_approach_direction(tmp_path):
    """With a band B the recorded force stays within B/2 of the aerodynamic one and depends on
    the direction it was approached from; with B = 0 they are equal (tolerance 1e-9 N)."""
    fdm = trimmed(tmp_path, h=0.2, vc_kt=150.0)
    assert fdm["fcs/stick-force-N"] == pytest.approx(fdm["fcs/stick-force-aero-N"], abs=1e-9)
    band = 20.0
    fdm["fcs/stick-friction-band-N"] = band
    cmd0 = fdm["fcs/elevator-cmd-norm"]
    recorded = []
    for approach in (+0.1, -0.1):
        fdm["fcs/elevator-cmd-norm"] = cmd0 + approach
        fdm.run_ic()
        fdm["fcs/elevator-cmd-norm"] = cmd0
        fdm.run_ic()
        aero = fdm["fcs/stick-force-aero-N"]
        rec = fdm["fcs/stick-force-N"]
        assert abs(rec - aero) <= band / 2 + 1e-9
        recorded.append(rec)
    assert recorded[1] - recorded[0] == pytest.approx(band, abs=1e-6)
