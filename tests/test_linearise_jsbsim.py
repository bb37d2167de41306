"""Linear models at a trim point (lab/flight/linearise.py): as flown, and JSBSim's FGLinearization.

Trims with the lab's own solver (lab.flight.trim).

Two sets of reference numbers:

* FGLinearization's continuous model (``lin.continuous``) against jsbsim-notes.md (second call),
  within 3 % (the notes give 2-3 figures). The 737 reference phugoid (0.063 rad/s, zeta 0.036) is
  the gear-up aircraft with the height state kept: the 4-state decoupled phugoid misses the
  density-gradient coupling.
* The truth (``lin.mode_truth()``, the flown models) against what the aircraft flies: modes
  identified (lab.ident.identify_modal) from noise-free JSBSim flights at the lab's dt = 1/120 s
  with small inputs. Measured here: c172p at 4000 ft, 100 KCAS short period 7.16 rad/s, zeta
  0.595 (0.5 deg doublet; 7.15-7.17, 0.595-0.60 for 0.1-2 deg), roll -7.045 1/s, Dutch roll
  2.43-2.44, 0.175, phugoid 0.2428, 0.1116 (free response to a 0.15-1 m/s u perturbation;
  0.2422, 0.110 after the elevator-pulse manoeuvre); 737 at FL300, M0.76 short period 1.737,
  0.386, Dutch roll 2.082, 0.330, phugoid 0.0629, 0.0358; jetstream at 10000 ft, 140 KCAS short
  period 1.835, 0.475, Dutch roll 1.7365, 0.144, phugoid 0.1289, 0.0685 (a 0.25 deg elevator
  pulse; 0.1284, 0.0717 after 1.5 deg, whose 10 m/s excursion averages the derivatives over
  the speed; 0.1277, 0.0838 with the propeller tables that were five times coarser, whose
  facets gave the phugoid a slope's, not the aircraft's). FGLinearization's
  continuous Jacobian misses these by up to 3 % (5 % on the Dutch-roll damping) on the c172p: the
  flight is discretised (JSBSim's rectangular-Euler rates at 1/120 s), see the module docstring.
"""
import control
import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from lab.errors import FlightLabError  # noqa: E402
from lab.flight.linearise import linearise  # noqa: E402
from lab.linear import analyse  # noqa: E402


def _cond(name):
    from lab import units as U
    from lab.flight.trim import FlightCondition

    if name == "c172p":
        return FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=100 * U.KT_TO_M_S)
    if name == "jetstream":
        return FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=140 * U.KT_TO_M_S)
    # the 737 reference is the clean (gear-up) aircraft
    return FlightCondition(30000 * U.FT_TO_M, mach=0.76)


def _aircraft(name):
    """Trim with the lab's own solver (gear up, wings level, gamma = 0); the Aircraft and trim."""
    from lab.flight.aircraft import Aircraft
    from lab.flight.trim import trim

    ac = Aircraft.load(name)
    return ac, trim(ac, _cond(name))


def _trim(name):
    return _aircraft(name)[0].fdm


@pytest.fixture(scope="module")
def c172p():
    fdm = _trim("c172p")
    return fdm, linearise(fdm)


@pytest.fixture(scope="module")
def b737():
    fdm = _trim("737")
    return fdm, linearise(fdm)


@pytest.fixture(scope="module")
def jetstream():
    fdm = _trim("jetstream")
    return fdm, linearise(fdm)


def _pair(mode):
    return mode.wn_rad_s, mode.zeta


def test_traps_handled(c172p):
    fdm, lin = c172p
    assert fdm.get_delta_t() == pytest.approx(1 / 120)  # FGLinearization leaves dt = 0
    assert "Rpm0" in lin.state_names
    assert lin.truth_source == "flown"
    for models in (lin, lin.flown, lin.continuous):
        assert models.full.states == ("u", "w", "q", "theta", "h", "v", "p", "r", "phi", "psi")
        assert models.longitudinal.states == ("u", "w", "q", "theta")
        assert models.longitudinal.inputs == ("eta", "throttle")
        assert models.lateral.states == ("v", "p", "r", "phi", "psi")
        assert models.lateral.inputs == ("xi", "zeta")
        # Cook's signs: positive eta, xi, zeta give negative pitch, roll and yaw acceleration
        assert models.longitudinal.B[2, 0] < 0
        assert models.lateral.B[1, 0] < 0 and models.lateral.B[2, 1] < 0
    assert lin.longitudinal is lin.flown.longitudinal
    # u0 = V cos(alpha): the conversion at the trim point
    V = lin.x0[lin.state_names.index("Vt")] * 0.3048
    assert lin.longitudinal.flight_condition["V0"] == pytest.approx(V)
    # measured command-to-surface gains: elevator cmd +1 -> +0.40 rad trailing edge down
    g = lin.gains
    assert g["eta"].gain_rad_per_cmd == pytest.approx(0.40135, rel=1e-4)
    assert g["eta"].effect_consistent and g["xi"].effect_consistent


def test_c172p_fglinearization_reference_modes(c172p):
    _, lin = c172p
    c = lin.continuous
    full = lin.full_modes("continuous")
    lon, lonh, lat = analyse(c.longitudinal), analyse(c.longitudinal_with_height), \
        analyse(c.lateral)
    for an in (full, lon):
        assert _pair(an.mode("short_period")) == pytest.approx((7.0, 0.61), rel=0.03)
    for an in (full, lonh):
        assert _pair(an.mode("phugoid")) == pytest.approx((0.244, 0.11), rel=0.03)
    for an in (full, lat):
        assert _pair(an.mode("dutch_roll")) == pytest.approx((2.44, 0.19), rel=0.03)
        assert an.mode("roll").eigenvalue.real == pytest.approx(-6.8, rel=0.03)
        assert an.mode("spiral").eigenvalue.real == pytest.approx(-0.024, rel=0.03)


def test_c172p_truth_is_the_flown_aircraft(c172p):
    # the flown references of the module docstring: 0.5 % on frequencies and real roots, 1 % on
    # damping ratios (the spread of the identifications themselves)
    _, lin = c172p
    t = lin.mode_truth()
    assert t["short_period"].wn_rad_s == pytest.approx(7.16, rel=0.005)
    assert t["short_period"].zeta == pytest.approx(0.597, rel=0.01)
    assert t["roll"].eigenvalue.real == pytest.approx(-7.045, rel=0.005)
    assert t["dutch_roll"].wn_rad_s == pytest.approx(2.435, rel=0.005)
    assert t["dutch_roll"].zeta == pytest.approx(0.175, rel=0.01)
    assert t["phugoid"].wn_rad_s == pytest.approx(0.2428, rel=0.005)
    assert t["phugoid"].zeta == pytest.approx(0.1116, rel=0.01)
    assert t["spiral"].eigenvalue.real == pytest.approx(-0.0236, rel=0.02)
    # and the same from the full coupled model
    full = lin.full_modes()
    assert full.mode("short_period").wn_rad_s == pytest.approx(7.16, rel=0.005)
    assert full.mode("roll").eigenvalue.real == pytest.approx(-7.045, rel=0.005)
    # FGLinearization's continuous model is what the flight is not (2-5 % off): the reason
    rows = {r["mode"]: r for r in lin.mode_comparison()}
    assert rows["short_period"]["rel_diff_wn"] == pytest.approx(-0.020, abs=0.004)
    assert rows["roll"]["rel_diff_eigenvalue"] == pytest.approx(-0.029, abs=0.004)
    assert rows["dutch_roll"]["rel_diff_zeta"] == pytest.approx(0.054, abs=0.01)
    assert any(n.startswith("as flown vs FGLinearization") for n in lin.notes)


def test_flown_fit_diagnostics(c172p):
    _, lin = c172p
    fit = lin.flown_fit
    assert fit.ok and fit.reason == ""
    assert fit.dt_s == pytest.approx(1 / 120) and fit.window_s == pytest.approx(0.25)
    assert fit.max_residual < 1e-4  # noise-free: the step map is linear in what is recorded
    assert fit.ic_error < 1e-6
    # the piston engine's own states: propeller speed and manifold pressure, one complex pair
    assert fit.states[10:] == ("propulsion/engine[0]/propeller-rpm",
                               "propulsion/engine[0]/map-pa")
    assert len(fit.engine_eigenvalues) == 2
    assert fit.engine_eigenvalues[0] == pytest.approx(np.conj(fit.engine_eigenvalues[1]))
    assert fit.A.shape == (12, 12)
    # the rigid-body eigenvalues of the augmented model are exactly those of the 10-state one
    aug = np.linalg.eigvals(fit.A)
    for lam in np.linalg.eigvals(lin.full.A):
        assert np.min(np.abs(aug - lam)) < 1e-6 * max(1.0, abs(lam))


def test_discretisation_is_the_cause():
    # Flown at dt = 1/1200 s the aircraft is (to 0.1 dt-order) the continuous Jacobian: the gap
    # between FGLinearization and the flight at 1/120 s scales with dt.
    fdm = _trim("c172p")
    fdm.set_dt(1 / 1200)
    lin = linearise(fdm, calls=1)
    assert fdm.get_delta_t() == pytest.approx(1 / 1200)
    rows = {r["mode"]: r for r in lin.mode_comparison()}
    assert abs(rows["short_period"]["rel_diff_wn"]) < 0.003
    assert abs(rows["short_period"]["rel_diff_zeta"]) < 0.003
    assert abs(rows["roll"]["rel_diff_eigenvalue"]) < 0.005
    assert abs(rows["dutch_roll"]["rel_diff_zeta"]) < 0.01


def test_737_reference_modes(b737):
    _, lin = b737
    for source, ref in (("continuous", dict(sp=(1.73, 0.39), ph=(0.063, 0.036), dr=(2.07, 0.34))),
                        ("flown", dict(sp=(1.737, 0.386), ph=(0.0629, 0.0358),
                                       dr=(2.082, 0.330)))):
        tol = 0.03 if source == "continuous" else 0.01
        models = lin.continuous if source == "continuous" else lin.flown
        full = lin.full_modes(source)
        assert _pair(full.mode("short_period")) == pytest.approx(ref["sp"], rel=tol)
        assert _pair(full.mode("phugoid")) == pytest.approx(ref["ph"], rel=tol)
        assert _pair(full.mode("dutch_roll")) == pytest.approx(ref["dr"], rel=tol)
        assert _pair(analyse(models.longitudinal).mode("short_period")) == pytest.approx(
            ref["sp"], rel=tol)
        assert _pair(analyse(models.longitudinal_with_height).mode("phugoid")) == pytest.approx(
            ref["ph"], rel=tol)
        assert _pair(analyse(models.lateral).mode("dutch_roll")) == pytest.approx(ref["dr"],
                                                                                 rel=tol)
        # the 4-state phugoid is NOT the aircraft's: the height coupling matters at FL300
        wn4 = analyse(models.longitudinal).mode("phugoid").wn_rad_s
        assert abs(wn4 - 0.063) / 0.063 > 0.10
    assert lin.flown_fit.ok and lin.flown_fit.states[10:] == ()  # turbines: no engine state


def test_jetstream_truth_and_what_fglinearization_misses(jetstream):
    _, lin = jetstream
    t = lin.mode_truth()
    assert _pair(t["short_period"]) == pytest.approx((1.835, 0.475), rel=0.005)
    assert _pair(t["dutch_roll"]) == pytest.approx((1.7365, 0.144), rel=0.005)
    # measured 0.1282, 0.0720 with the propeller's tables at J 0.004 and 0.2°; 0.1289, 0.0685 at
    # J 0.02 and 1°: the linearisation reads one facet of the tabulated thrust (docs/modes.md)
    assert _pair(t["phugoid"]) == pytest.approx((0.1282, 0.0720), rel=0.01)
    # two propellers, each its own (slow, 1.1-1.3 s) speed state: measured -0.885 and -0.787 1/s
    # (-0.787 and -0.792 with the coarser tables; the two read different facets of C_P)
    assert len(lin.flown_fit.engine_eigenvalues) == 2
    assert all(-0.95 < lam.real < -0.6 for lam in lin.flown_fit.engine_eigenvalues)
    # FGLinearization's Alpha row is Getadot() of the previous internal run, in which the FCS
    # (where the jetstream computes its tail angle of attack from q) had not seen the
    # perturbation: d(alphadot)/dq is exactly the kinematic 1, i.e. Z_q = 0
    xn = list(lin.state_names)
    assert lin.A[xn.index("Alpha"), xn.index("Q")] == pytest.approx(1.0, abs=1e-6)
    U_e = lin.full.flight_condition["U_e"]
    assert abs(lin.continuous.longitudinal.A[1, 2] - U_e) < 0.05
    # flown: Z_q = -0.42 m/s/rad (-0.77 continuous with the FCS converged, the rest is the
    # discretisation at 1/120 s)
    assert lin.flown.longitudinal.A[1, 2] - U_e < -0.3
    # and its quasi-steady propellers damp the Dutch roll 3-4 % too little
    assert lin.mode_truth("continuous")["dutch_roll"].zeta < 0.97 * t["dutch_roll"].zeta


def test_decoupled_modes_against_full_eigenvalues(c172p, b737, jetstream):
    # Decoupling drops the lon-lat coupling (propeller torque on the c172p): within 1% for the
    # short period, Dutch roll and roll; the phugoid with height kept within 1%.
    for _, lin in (c172p, b737, jetstream):
        for source in ("flown", "continuous"):
            rows = {(r["model"], r["mode"]): r for r in lin.cross_check(source)}
            for key in (("longitudinal", "short_period"), ("lateral", "dutch_roll"),
                        ("lateral", "roll"), ("longitudinal_with_height", "phugoid")):
                assert rows[key]["rel_diff"] < 0.01, (source, key, rows[key])


def test_first_and_second_call(b737):
    _, lin = b737
    # measured here: both calls agree on the 737 after a full trim (the notes' first-call error
    # was not reproduced); the change is reported either way
    assert lin.call_change < 1e-3


def test_without_the_flown_fit():
    fdm = _trim("c172p")
    lin = linearise(fdm, calls=1, as_flown=False)
    assert lin.truth_source == "continuous" and lin.flown is None and lin.flown_fit is None
    assert lin.longitudinal is lin.continuous.longitudinal
    assert lin.mode_comparison() == []
    assert lin.mode_truth()["short_period"].wn_rad_s == pytest.approx(7.006, rel=1e-3)
    with pytest.raises(FlightLabError, match="no flown linearisation"):
        lin.mode_truth("flown")


@pytest.mark.parametrize("aircraft, mode, amplitude_deg, channels, tol_wn, tol_zeta", [
    ("c172p", "short_period", 0.5, ["q_rad_s", "alpha_rad"], 0.005, 0.01),
    ("c172p", "roll", 0.5, ["p_rad_s"], 0.005, None),
    ("737", "dutch_roll", 1.0, ["r_rad_s", "beta_rad"], 0.005, 0.01),
    ("jetstream", "dutch_roll", 2.0, ["r_rad_s", "beta_rad", "p_rad_s", "phi_rad"], 0.005, 0.01),
])
def test_truth_matches_identification_from_flight(aircraft, mode, amplitude_deg, channels,
                                                  tol_wn, tol_zeta):
    # the lab's use of the truth: identification from a flown (noise-free) record is judged
    # against it. 0.5 % on the frequency / real root, 1 % on the damping.
    from lab.flight.excite import aircraft_class, manoeuvre
    from lab.flight.fly import fly
    from lab.flight.trim import trim
    from lab.ident import identify_modal

    ac, _ = _aircraft(aircraft)
    truth = linearise(ac.fdm).mode_truth()[mode]
    tr = trim(ac, _cond(aircraft))
    cls = aircraft_class(ac.mass_properties().weight_N / 9.80665)
    kw = dict(width_s=0.25) if aircraft == "c172p" and mode == "short_period" else {}
    man = manoeuvre(mode, cls, amplitude_deg=amplitude_deg, **kw)
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=60)
    end = dict(end_s=man.input_end_s + 5) if mode == "short_period" else {}
    est = identify_modal(rec, mode=mode, channels=channels, **end)
    if truth.wn_rad_s is not None:
        assert est.wn_rad_s == pytest.approx(truth.wn_rad_s, rel=tol_wn)
        assert est.zeta == pytest.approx(truth.zeta, rel=tol_zeta)
    else:
        assert est.eigenvalue.real == pytest.approx(truth.eigenvalue.real, rel=tol_wn)


def _doublet(fdm, lin, amplitude_cmd=0.05, half_s=0.5, duration_s=4.0):
    dt = fdm.get_delta_t()
    n = int(round(duration_s / dt))
    q0 = fdm["velocities/q-rad_sec"]
    e0 = fdm["fcs/elevator-cmd-norm"]
    t = np.arange(n + 1) * dt
    cmd = np.where(t < half_s, amplitude_cmd, np.where(t < 2 * half_s, -amplitude_cmd, 0.0))
    q = [0.0]
    for k in range(n):
        fdm["fcs/elevator-cmd-norm"] = e0 + cmd[k]
        fdm.run()
        q.append(fdm["velocities/q-rad_sec"] - q0)
    fdm["fcs/elevator-cmd-norm"] = e0
    # JSBSim applies cmd[k] over the step from t_k to t_k+1: a zero-order hold of cmd[k]
    eta = lin.gains["eta"].gain_rad_per_cmd * cmd
    sys = lin.longitudinal.select_inputs(["eta"]).sys
    d = control.c2d(sys, dt, method="zoh")
    y = control.forced_response(d, t, eta).outputs[2]
    return np.array(q), y


@pytest.mark.parametrize("aircraft", ["c172p", "737"])
def test_flown_doublet_peak_pitch_rate(aircraft):
    # 5% on the peak pitch rate (issue 3); a fresh trim, since linearising perturbs the FDM.
    fdm = _trim(aircraft)
    lin = linearise(fdm, calls=2)
    fdm = _trim(aircraft)
    q_flown, q_lin = _doublet(fdm, lin)
    peak_f = np.max(np.abs(q_flown))
    peak_l = np.max(np.abs(q_lin))
    assert peak_l == pytest.approx(peak_f, rel=0.05), (peak_f, peak_l)
    # and the shape: the same sign at the peak
    assert np.sign(q_flown[np.argmax(np.abs(q_flown))]) == np.sign(q_lin[np.argmax(np.abs(q_lin))])
    # The flown model (B is the zero-order-hold equivalent at dt) is the flight sample by sample
    # once JSBSim's one step of command delay is allowed for (the FCS output of step k is
    # integrated at step k+1): measured 0.25 % (c172p) and 0.1 % (737) of the peak, rms.
    q_del = np.concatenate([[0.0], q_lin[:-1]])
    assert np.sqrt(np.mean((q_del - q_flown) ** 2)) < 0.01 * peak_f
