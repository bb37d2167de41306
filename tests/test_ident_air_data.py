"""Equation error in the air-data (accelerometer) form and with instrumental variables.

Synthetic records of book models made physical (gravity and kinematic rows as the accelerometer
form writes them, Cook 4.20 linearised about wings-level trim), flown with and without gusts:
the aerodynamic forces act on the air-relative velocities, which are what vanes and airspeed
measure; the accelerometers sense those forces. Both forms must be exact noise-free; in gusts the
accelerometer form stays unbiased where the differentiated-velocity form does not; and with an
unmeasured disturbance in the moment equation (a rotary gust) instrumental variables remove the
least-squares bias.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as ss

from lab.errors import MissingChannelsError, RecordError
from lab.ident.equation_error import equation_error
from lab.linear.book import book_dir
from lab.linear.modelfile import read_model_file
from lab.linear.modes import analyse
from lab.records import FlightRecord
from lab.signals import Doublet, Multistep3211

G = 9.80665
U_E, W_E, TH_E = 92.9, 3.0, 0.05
CH = {"u": "u_m_s", "w": "w_m_s", "q": "q_rad_s", "theta": "theta_rad", "v": "v_m_s", "p": "p_rad_s",
      "r": "r_rad_s", "phi": "phi_rad", "psi": "psi_rad", "eta": "elevator_rad", "xi": "aileron_rad",
      "zeta": "rudder_rad"}
ACC = {"u": "ax_m_s2", "w": "az_m_s2", "v": "ay_m_s2"}


def _physical(name):
    """A book model with the gravity and kinematic terms of the accelerometer form at (U_E, W_E, TH_E)."""
    m = read_model_file(book_dir() / name)[0].to_si()
    A = m.A.copy()
    st = list(m.states)
    i = {s: k for k, s in enumerate(st)}
    C = np.zeros_like(A)
    if "u" in i:
        C[i["u"], i["q"]], C[i["u"], i["theta"]] = -W_E, -G * math.cos(TH_E)
        C[i["w"], i["q"]], C[i["w"], i["theta"]] = U_E, -G * math.sin(TH_E)
        A[i["u"], i["theta"]], A[i["w"], i["theta"]] = C[i["u"], i["theta"]], C[i["w"], i["theta"]]
    else:
        C[i["v"], i["p"]], C[i["v"], i["r"]], C[i["v"], i["phi"]] = W_E, -U_E, G * math.cos(TH_E)
        A[i["v"], i["phi"]] = C[i["v"], i["phi"]]
        A[i["v"], i["psi"]] = 0.0          # the book's g sin(theta_e) psi term is not body-axis gravity
        A[i["phi"]] = 0.0
        A[i["phi"], i["p"]], A[i["phi"], i["r"]] = 1.0, math.tan(TH_E)
        A[i["psi"]] = 0.0
        A[i["psi"], i["r"]] = 1.0 / math.cos(TH_E)
    return st, list(m.inputs), A, m.B.copy(), C


def _fly(model, signals, *, gust=None, moment_noise=None, duration_s=30.0, dt_s=0.02, seed=0):
    """Simulate ẋ = A x + B u − A_air g(t) + d(t): the aerodynamic part A_air = A − C acts on the
    air-relative velocities x − g; records air-relative u, w / v, inertial rates and attitudes,
    and the accelerometers f = A_air (x − g) + B u (the specific force of the translational rows)."""
    st, inp, A, B, C = model
    n = len(st)
    t = np.arange(int(round(duration_s / dt_s)) + 1) * dt_s
    U = np.column_stack([s(t) for s in signals])
    rng = np.random.default_rng(seed)
    gvec = np.zeros((t.size, n))
    trans = [k for k, s in enumerate(st) if s in ACC]
    if gust is not None:
        b, a = ss.butter(1, 0.3, fs=1 / dt_s)          # gusts below ~0.3 Hz, sd `gust` m/s
        for k in trans:
            x = ss.lfilter(b, a, rng.standard_normal(t.size))
            gvec[:, k] = gust * x / np.std(x)
    d = np.zeros((t.size, n))
    if moment_noise is not None:
        for s, sd in moment_noise.items():
            b, a = ss.butter(1, 1.0, fs=1 / dt_s)
            x = ss.lfilter(b, a, rng.standard_normal(t.size))
            d[:, st.index(s)] = sd * x / np.std(x)
    A_air = A - C
    Ad = np.hstack([B, -A_air, np.eye(n)])
    drive = np.hstack([U, gvec, d])
    _, _, x = ss.lsim((A, Ad, np.eye(n), np.zeros((n, drive.shape[1]))), drive, t, interp=False)
    f = (A_air @ (x - gvec).T).T + (B @ U.T).T
    ch = {}
    for k, s in enumerate(st):
        air = x[:, k] - gvec[:, k]
        ch[CH[s]] = air + {"u": U_E, "w": W_E, "theta": TH_E}.get(s, 0.0)
    for k in trans:
        ch[ACC[st[k]]] = f[:, k] + (-G if st[k] == "w" else 0.0)
    for k, s in enumerate(inp):
        ch[CH[s]] = U[:, k]
    if moment_noise is not None and "q" in moment_noise:
        # the pitching-moment disturbance as a measured channel (as lab.ident.gusts reconstructs the
        # rotary gust), in units of a pitch rate through a damping of -2 1/s
        ch["q_gust_est_rad_s"] = d[:, st.index("q")] / -2.0
    ch.setdefault("u_m_s", np.full(t.size, U_E))
    ch.setdefault("w_m_s", np.full(t.size, W_E))
    ch.setdefault("theta_rad", np.full(t.size, TH_E))
    return FlightRecord.from_arrays(t, meta={"aircraft": "synthetic"}, **ch), A


LON = [Multistep3211(np.deg2rad(1.0), 2.0, 0.6)]
LAT = [Doublet(np.deg2rad(2.0), 2.0, 1.0), Doublet(np.deg2rad(2.0), 8.0, 1.0)]


@pytest.fixture(scope="module")
def f104():
    return _physical("f104_sea_level_longitudinal.toml")


@pytest.fixture(scope="module")
def f4c():
    return _physical("f4c_m06_35kft_lateral.toml")


def _modes(A, states, inputs):
    from lab.linear.model import from_matrices
    return {m.name: m for m in analyse(from_matrices(A, np.zeros((len(states), len(inputs))), states=states,
                                                     inputs=inputs, axes="longitudinal" if "u" in states
                                                     else "lateral")).modes}


def test_noise_free_accelerometer_form_is_exact(f104, f4c):
    for model, sig, axes in ((f104, LON, "longitudinal"), (f4c, LAT, "lateral")):
        st, inp, A, B, _ = model
        rec, _ = _fly(model, sig)
        r = equation_error(rec, axes=axes, states=st, inputs=inp, translational="accelerometer")
        # the consistent filter makes it exact up to the regressor quadrature (measured 0.05 % of the
        # row scale, as for the derivative form); allow 0.3 %
        T = np.hstack([A, B])
        err = np.max(np.abs(np.hstack([r.A, r.B]) - T) / np.max(np.abs(T), axis=1, keepdims=True))
        assert err < 3e-3, axes
        # gravity and attitude columns are not estimated, the kinematic rows are exact
        for s in ("theta", "phi", "psi"):
            if s in st:
                assert not r.estimated_A[:, st.index(s)].any()
        assert r.settings["translational"] == "accelerometer"
        assert any("accelerometers" in note for note in r.notes)


def test_gusts_bias_the_derivative_form_not_the_accelerometer_form(f104):
    st, inp, A, B, _ = f104
    truth = _modes(A, st, inp)["short_period"]
    for seed in range(3):
        rec, _ = _fly(f104, LON, gust=1.0, seed=seed)
        der = equation_error(rec, states=st, inputs=inp, seed=seed).mode("short_period")
        acc = equation_error(rec, states=st, inputs=inp, translational="accelerometer",
                             seed=seed).mode("short_period")
        # measured over six seeds: the derivative form reads the damping 0.085-0.155 low (the gust
        # is an unmeasured input of its u and w rows); the accelerometer form regresses the forces
        # on the measured air-relative velocities, within 0.6 % and 0.004 (quadrature only)
        assert der.zeta - truth.zeta < -0.05
        assert abs(acc.wn_rad_s / truth.wn_rad_s - 1) < 0.01
        assert abs(acc.zeta - truth.zeta) < 0.01


def test_instrumental_variables_remove_the_process_noise_bias(f104):
    st, inp, A, B, _ = f104
    truth = _modes(A, st, inp)["short_period"]
    steps = [Multistep3211(np.deg2rad(1.0), t0, 0.6) for t0 in (2.0, 20.0, 40.0)]
    signal = [lambda t: sum(s(t) for s in steps)]
    ls, iv, cov_iv = [], [], 0
    for seed in range(8):
        # an unmeasured pitching-moment disturbance (0.02 rad/s2 below 1 Hz, a rotary gust's part)
        rec, _ = _fly(f104, signal, moment_noise={"q": 0.02}, seed=seed, duration_s=60.0)
        r_ls = equation_error(rec, states=st, inputs=inp, translational="accelerometer", seed=seed)
        r_iv = equation_error(rec, states=st, inputs=inp, translational="accelerometer", instruments="simulated",
                              seed=seed)
        assert r_iv.settings["instruments"] == "simulated" and r_ls.settings["instruments"] == "none"
        ls.append(r_ls.mode("short_period").zeta - truth.zeta)
        m = r_iv.mode("short_period")
        iv.append(m.zeta - truth.zeta)
        cov_iv += m.zeta_ci[0] <= truth.zeta <= m.zeta_ci[1]
    # measured: least squares reads the damping low in every seed (mean -0.034; its intervals hold
    # the truth 4 of 8 times); instrumental variables, whose instruments (the model's response to
    # the input alone) do not see the disturbance: mean -0.005, intervals 8 of 8
    assert max(ls) < 0 and np.mean(ls) < -0.02
    assert abs(np.mean(iv)) < 0.3 * abs(np.mean(ls))
    assert cov_iv >= 7


def test_a_measured_disturbance_removes_the_least_squares_bias(f104):
    """The same disturbance as above, now measured (the rotary gust reconstructed, lab.ident.gusts)
    and regressed as a disturbance: least squares is then unbiased and the disturbance's coefficient
    is recovered (the record's channel is d_q / -2: D[q, q_g] = -2).

    Measured over the 8 seeds: ζ error -0.0002 .. -0.0011 (what is left is the regressor filter's
    quadrature, as noise-free; least squares without the disturbance: mean -0.034), ω_n within
    0.1 %, D[q, q_g] -1.996 .. -2.000. Bands: ζ within 0.002 in every seed (a seventeenth of the
    bias without it), D within 1 %. The intervals are not judged: with the disturbance measured the
    residual is the quadrature's alone, not noise."""
    st, inp, A, B, _ = f104
    truth = _modes(A, st, inp)["short_period"]
    steps = [Multistep3211(np.deg2rad(1.0), t0, 0.6) for t0 in (2.0, 20.0, 40.0)]
    signal = [lambda t: sum(s(t) for s in steps)]
    err = []
    for seed in range(8):
        rec, _ = _fly(f104, signal, moment_noise={"q": 0.02}, seed=seed, duration_s=60.0)
        r = equation_error(rec, states=st, inputs=inp, translational="accelerometer", disturbances=["q_g"],
                           seed=seed)
        assert r.disturbances == ("q_g",) and r.settings["disturbances"] == ("q_g",)
        assert r.D[st.index("q"), 0] == pytest.approx(-2.0, rel=0.01)
        assert r.D[st.index("theta"), 0] == 0.0 and r.D_se[st.index("theta"), 0] == 0.0   # a fixed row
        assert "D[q,q_g]" in r.parameter_names
        assert r.model.inputs == tuple(inp)                 # not a control of the model
        err.append(r.mode("short_period").zeta - truth.zeta)
        assert r.mode("short_period").wn_rad_s == pytest.approx(truth.wn_rad_s, rel=0.002)
    assert max(abs(e) for e in err) < 0.002
    with pytest.raises(RecordError, match="disturbance 'w_g'"):
        equation_error(rec, states=st, inputs=inp, translational="accelerometer", disturbances=["w_g"])


def test_instrument_horizon(f104):
    """Truncating the instruments' impulse response: a horizon longer than the record changes
    nothing (to rounding), and a short one still gives consistent instruments (noise-free: exact)."""
    st, inp, A, B, _ = f104
    truth = _modes(A, st, inp)["short_period"]
    rec, _ = _fly(f104, LON)
    kw = dict(states=st, inputs=inp, translational="accelerometer", instruments="simulated")
    full = equation_error(rec, **kw)
    long = equation_error(rec, **kw, iv_horizon_s=100.0)
    short = equation_error(rec, **kw, iv_horizon_s=3.0)
    np.testing.assert_allclose(long.model.A, full.model.A, rtol=1e-9, atol=1e-12)
    for r in (full, short):
        m = r.mode("short_period")
        assert abs(m.wn_rad_s / truth.wn_rad_s - 1) < 1e-3 and abs(m.zeta - truth.zeta) < 1e-3


def test_own_instruments(f104):
    """A regressor as its own instrument: with every state so, the instrumental-variable pass is
    least squares (to rounding); with u alone, under the pitching-moment disturbance above, the
    short period stays instrumental variables' and the setting and note say which state
    instruments itself. Measured over 4 seeds: ζ error by least squares −0.021 .. −0.047, by
    instrumental variables −0.023 .. +0.017, with u its own instrument within 0.0008 of those in
    each seed (60 s of three 3-2-1-1s drive u well, so its simulated instrument was not weak).
    Bands: within 0.003 of instrumental variables in each seed, and least squares' mean bias
    below −0.02 (the disturbance is there to be removed)."""
    st, inp, A, B, _ = f104
    truth = _modes(A, st, inp)["short_period"]
    steps = [Multistep3211(np.deg2rad(1.0), t0, 0.6) for t0 in (2.0, 20.0, 40.0)]
    signal = [lambda t: sum(s(t) for s in steps)]
    kw = dict(states=st, inputs=inp, translational="accelerometer")
    ls = []
    for seed in range(4):
        rec, _ = _fly(f104, signal, moment_noise={"q": 0.02}, seed=seed, duration_s=60.0)
        r_ls = equation_error(rec, **kw, seed=seed)
        every = equation_error(rec, **kw, instruments="simulated", iv_own_instruments=st, seed=seed)
        np.testing.assert_allclose(every.model.A, r_ls.model.A, rtol=1e-7, atol=1e-9)
        r_iv = equation_error(rec, **kw, instruments="simulated", seed=seed)
        r_u = equation_error(rec, **kw, instruments="simulated", iv_own_instruments="u", seed=seed)
        assert r_u.settings["iv_own_instruments"] == ["u"] and r_iv.settings["iv_own_instruments"] == []
        assert any("u instruments itself" in n for n in r_u.notes)
        ls.append(r_ls.mode("short_period").zeta - truth.zeta)
        assert r_u.mode("short_period").zeta == pytest.approx(r_iv.mode("short_period").zeta, abs=0.003)
    assert np.mean(ls) < -0.02
    with pytest.raises(RecordError, match="iv_own_instruments names 'beta'"):
        equation_error(rec, **kw, instruments="simulated", iv_own_instruments=["beta"])


def test_accelerometer_form_errors(f104):
    st, inp, *_ = f104
    rec, _ = _fly(f104, LON)
    with pytest.raises(RecordError, match="u, w, v"):
        equation_error(rec, states=["u", "alpha", "q", "theta"], inputs=inp, translational="accelerometer",
                       channels={"alpha": "w_m_s"})
    with pytest.raises(MissingChannelsError):
        frame = rec.to_frame()
        no_az = FlightRecord.from_arrays(rec.t_s, **{c: frame[c].to_numpy() for c in rec.channels if c != "az_m_s2"})
        equation_error(no_az, states=st, inputs=inp, translational="accelerometer")
    with pytest.raises(RecordError, match="translational"):
        equation_error(rec, translational="gps")
    with pytest.raises(RecordError, match="instruments"):
        equation_error(rec, instruments="lagged")


def test_jsbsim_dutch_roll_in_light_turbulence(c172p_trimmed):
    """A c172p rudder doublet in MIL-F-8785C light turbulence (sigma 2.2 m/s at 4000 ft) with the
    light instrumentation: the air-data form against the differentiated velocities.

    Over seeds 0-3: accelerometer form ζ −0.014 ± 0.016 (max 0.034), differentiated velocities
    ζ −0.127 ± 0.056 (the side gust, unmeasured in v̇, reads as damping). Both read ω_n low (air
    data −6 to −15 %, this seed −14.8 %): the yaw gust r_g, which JSBSim makes from the side
    gust's rate, is unmeasured in the yaw row and one doublet does not outweigh it (with the
    turbulence's axes along the heading; before, r_g followed the side gust with the other sign
    and the air-data form read ω_n +2.1 ± 0.7 %). That is why the campaign flies 3-2-1-1s in
    turbulence and reports instrumental variables. Bands: the issue's 0.04 in ζ for the air-data
    form; the derivative form must be off by more than twice that (it is by 200 times here);
    ω_n low in both, by more than 5 % (the bias this record shows, not a tolerance).
    """
    from lab.flight.excite import manoeuvre
    from lab.flight.fly import Turbulence, fly
    from lab.flight.linearise import linearise
    from lab.ident.pipeline import translational_form
    from lab.sensors import MeasurementModel

    ac, tr = c172p_trimmed
    truth = linearise(ac.fdm).mode_truth()["dutch_roll"]
    man = manoeuvre("dutch_roll", "light")
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=60, turbulence=Turbulence.level("light"),
              measurement=MeasurementModel.preset("light", seed=0), seed=0)
    assert translational_form(rec, "lateral") == "accelerometer"
    kw = dict(axes="lateral", states=["v", "p", "r", "phi"], inputs=["zeta"], window_s=0.5, n_samples=200)
    acc = equation_error(rec, translational="accelerometer", **kw).mode("dutch_roll")
    der = equation_error(rec, translational="derivative", **kw).mode("dutch_roll")
    assert acc.zeta == pytest.approx(truth.zeta, abs=0.04)
    assert der.zeta - truth.zeta < -0.08
    assert acc.wn_rad_s < 0.95 * truth.wn_rad_s and der.wn_rad_s < 0.95 * truth.wn_rad_s


def test_speed_scaling_removes_the_drift_of_repeated_rolls(c172p):
    """Eight alternating 14° aileron 3-2-1-1s, noise-free (the light-turbulence roll variant at 14°
    instead of its 6°, to make the drift plain): the banks speed the c172p up 8.8 %, and its roll
    damping with it. Measured: roll time constant −4.0 % from the dimensional regressors, +0.1 %
    with them scaled by the speed. Bands: within 2 % with the scaling; worse than −3 % without (the
    test sees the drift, not noise). (Until the surfaces flew the angle asked, six 10° inputs had
    flown 11 % larger one way than the other and drifted 21 %: the drift was partly that.)"""
    from lab.flight.excite import manoeuvre
    from lab.flight.fly import fly
    from lab.flight.linearise import linearise
    from lab.flight.trim import trim

    from conftest import C172_COND

    c172p.set_sim_rate(480)
    trim(c172p, C172_COND)
    truth = linearise(c172p.fdm).mode_truth()["roll"]
    tr = trim(c172p, C172_COND)
    man = manoeuvre("roll", "light", turbulent=True, amplitude_deg=14.0, repeats=8)
    rec = fly(c172p, tr, man.inputs, man.duration_s, rate_hz=60, freeze_fuel=True)
    V = np.asarray(rec["V_tas_m_s"])
    assert V.max() / V[0] - 1 > 0.05                      # the drift is there
    kw = dict(axes="lateral", states=["v", "p", "r", "phi"], inputs=["xi"], window_s=0.5, n_samples=100,
              translational="accelerometer")
    scaled = equation_error(rec, **kw)                   # on by default for the air-data form
    plain = equation_error(rec, **kw, speed_scaling=False)
    assert scaled.settings["speed_scaling"] and not plain.settings["speed_scaling"]
    assert any("scaled by ρV/(ρ_e V_e)" in n for n in scaled.notes)
    t_true = truth.time_constant_s
    assert scaled.mode("roll").time_constant_s / t_true - 1 == pytest.approx(0.0, abs=0.02)
    assert plain.mode("roll").time_constant_s / t_true - 1 < -0.03
    with pytest.raises(RecordError, match="speed_scaling applies to the accelerometer form"):
        equation_error(rec, **{**kw, "translational": "derivative"}, speed_scaling=True)


def test_turbulence_levels_are_the_spec_s():
    from lab.errors import FlightConditionError
    from lab.flight.fly import TURBULENCE_LEVELS, Turbulence

    # JSBSim FGWinds: "3 = light, 4 = moderate, 6 = severe"; MIL-F-8785C 15 / 30 / 45 kt at 20 ft
    assert TURBULENCE_LEVELS == {"light": 3, "moderate": 4, "severe": 6}
    t = Turbulence.level("moderate")
    assert t.severity == 4 and t.wind_at_20ft_m_s == pytest.approx(30 * 0.514444, rel=1e-4)
    assert Turbulence().severity == 3
    with pytest.raises(FlightConditionError, match="levels: light, moderate, severe"):
        Turbulence.level("choppy")


def test_operating_point_is_the_speed_reference_and_the_known_terms(c172p_trimmed):
    """Longitudinal air-data form, a noise-free elevator doublet: speed scaling is on by default;
    ``w``, ``q`` are scaled by V/V_e and the elevator by (V/V_e)², ``u`` is not. With the
    operating point's speed at 1.05 V_trim the w- and q-column estimates therefore come out
    exactly 1.05 times and the elevator's 1.05² times those at V_trim, the u column unchanged
    (1e-9: an algebraic identity of the regression, which fails if a column is scaled that should
    not be or the operating point is ignored), and the known kinematic term of the w row is
    U_e = V cos α_e of the operating point. The pipeline takes the record's trim, and a given
    operating point over it key by key; a bad one is one error before any fit."""
    from lab.flight.excite import manoeuvre
    from lab.flight.fly import fly
    from lab.ident.pipeline import identify_mode, record_operating_point

    ac, tr = c172p_trimmed
    man = manoeuvre("short_period", "light")
    rec = fly(ac, tr, man.inputs, 8.0, rate_hz=60)
    op = record_operating_point(rec)
    assert op == pytest.approx({k: tr.state[k] for k in ("V_tas_m_s", "alpha_rad", "theta_rad", "p_rad_s", "q_rad_s",
                                                         "r_rad_s")}, rel=1e-12)
    V, a = op["V_tas_m_s"], op["alpha_rad"]
    # (w's reference held, so that it does not move with the operating point's speed: the identity
    # is the scaling's alone)
    kw = dict(axes="longitudinal", states=["u", "w", "q", "theta"], inputs=["eta"], window_s=0.25,
              n_samples=10, translational="accelerometer", trim={"w_m_s": V * math.sin(a)})
    at_trim = equation_error(rec, **kw, operating_point=op)
    above = equation_error(rec, **kw, operating_point={**op, "V_tas_m_s": 1.05 * V})
    assert at_trim.settings["speed_scaling"]
    p0 = dict(zip(at_trim.parameter_names, at_trim.parameters))
    p1 = dict(zip(above.parameter_names, above.parameters))
    for row in ("w", "q"):
        assert p1[f"A[{row},u]"] == pytest.approx(p0[f"A[{row},u]"], rel=1e-9)
        for col in ("w", "q"):
            assert p1[f"A[{row},{col}]"] == pytest.approx(1.05 * p0[f"A[{row},{col}]"], rel=1e-9)
        assert p1[f"B[{row},eta]"] == pytest.approx(1.05 ** 2 * p0[f"B[{row},eta]"], rel=1e-9)
    i_w, i_q = 1, 2
    assert at_trim.A[i_w, i_q] - p0["A[w,q]"] == pytest.approx(V * math.cos(a), rel=1e-12)
    assert above.A[i_w, i_q] - p1["A[w,q]"] == pytest.approx(1.05 * V * math.cos(a), rel=1e-12)
    # the model's flight condition is the operating point's too (its U_e is the speed of n/α =
    # U² q/(g w); it had been the quiet window's mean whatever the operating point said)
    fc = above.model.flight_condition
    assert (fc["V0"], fc["U_e"], fc["W_e"]) == pytest.approx((1.05 * V, 1.05 * V * math.cos(a), 1.05 * V * math.sin(a)),
                                                             rel=1e-12)
    assert fc["theta_e"] == pytest.approx(op["theta_rad"], rel=1e-12)
    with pytest.raises(RecordError, match=r"operating_point\['V_tas_m_s'\] must be a positive"):
        equation_error(rec, **kw, operating_point={"V_tas_m_s": -1.0})
    with pytest.raises(RecordError, match="unknown key"):
        equation_error(rec, **kw, operating_point={"V_cas_m_s": 50.0})
    # the pipeline takes the record's trim (its sidecar's), and a given value over it key by key
    import copy

    moved = copy.deepcopy(rec)
    moved.meta["trim"]["V_tas_m_s"] = 1.05 * V
    ident = identify_mode(moved, "short_period", methods=["equation_error"])
    used = ident.results["equation_error"].settings["operating_point"]
    assert used == {"V_tas_m_s": 1.05 * V, "alpha_rad": a, "theta_rad": op["theta_rad"], "p_rad_s": 0.0,
                    "q_rad_s": 0.0, "r_rad_s": 0.0}
    assert any(f"V_e = {1.05 * V:.4g} m/s" in n for n in ident.results["equation_error"].notes)
    given = identify_mode(moved, "short_period", methods=["equation_error"], operating_point={"alpha_rad": 0.01})
    assert given.results["equation_error"].settings["operating_point"] == {**used, "alpha_rad": 0.01}
    with pytest.raises(RecordError, match="operating_point"):
        identify_mode(rec, "short_period", methods=["modal", "equation_error"], operating_point={"theta_rad": 2.0})


def test_operating_point_sets_the_pitch_rate_reference(c172p_trimmed):
    """The air-data form takes the pitch rate's trim reference from the operating point's rate
    plus the gyro's offset the attitudes show over the record, because a reference off by δ puts
    δ (ρV/ρ_e V_e − 1), a copy of the speed's drift, into the regression: on a noise-free 40 s
    phugoid record a reference 0.01 rad/s off moves each row's u column by +A[row,q] δ / V_e
    (within 15 %: the speed scale is a 2 s running mean and holds the density, so the copy is not
    exactly u / V_e). A gyro offset of 0.001 rad/s is read back to 1e-6 rad/s and leaves every
    estimate as it was (1e-9 relative); w keeps the quiet window's reference (a vane's offset is
    in it). ``trim`` given by name overrides the operating point; a rate past 1 rad/s is refused."""
    from lab.flight.excite import manoeuvre
    from lab.flight.fly import fly
    from lab.ident.pipeline import record_operating_point

    ac, tr = c172p_trimmed
    rec = fly(ac, tr, manoeuvre("phugoid", "light").inputs, 40.0, rate_hz=20)
    op = record_operating_point(rec)
    assert op["q_rad_s"] == 0.0
    kw = dict(axes="longitudinal", states=["u", "w", "q", "theta"], inputs=["eta"], window_s=1.0,
              n_samples=10, translational="accelerometer", operating_point=op)
    at_op = equation_error(rec, **kw)
    # noise-free, the gyro's offset from the Euler rates is the Earth's rotation at most (7.3e-5 rad/s)
    assert abs(at_op.trim["q_rad_s"]) < 1e-4
    assert "q_rad_s" in at_op.settings["trim"] and "gyro" in at_op.settings["trim"]
    assert "w_m_s" not in at_op.settings["trim"].split(";", 1)[1]
    # a gyro offset: read back, and the estimates do not move
    frame = rec.to_frame().copy()
    frame["q_rad_s"] += 0.001
    biased = equation_error(type(rec)(frame, meta=rec.meta), **kw)
    assert biased.trim["q_rad_s"] - at_op.trim["q_rad_s"] == pytest.approx(0.001, abs=1e-6)
    np.testing.assert_allclose(biased.parameters, at_op.parameters, rtol=1e-9, atol=1e-12)
    # a reference off by δ: the u columns take A[row,q] δ / V_e
    delta = 0.01
    off = equation_error(rec, **kw, trim={"q_rad_s": at_op.trim["q_rad_s"] + delta})
    assert "gyro" not in off.settings["trim"]
    p0 = dict(zip(at_op.parameter_names, at_op.parameters))
    p1 = dict(zip(off.parameter_names, off.parameters))
    for row in ("w", "q"):
        predicted = p0[f"A[{row},q]"] * delta / op["V_tas_m_s"]
        assert p1[f"A[{row},u]"] - p0[f"A[{row},u]"] == pytest.approx(predicted, rel=0.15)
    with pytest.raises(RecordError, match=r"operating_point\['q_rad_s'\] must be a body rate within"):
        equation_error(rec, **{**kw, "operating_point": {**op, "q_rad_s": 2.0}})


def test_phugoid_model_holds_the_height():
    """The jetstream's phugoid at 10 000 ft, 160 KCAS, noise-free pulse: its truth is the
    longitudinal-with-height model (2.6 % faster than without h). In turbulence the pipeline fits
    the air-data [u, w, q, θ, h] (ḣ = sin θ_e u − cos θ_e w + (U_e cos θ_e + W_e sin θ_e) θ
    known); measured Z_u −0.1447 1/s against the truth's −0.1445, and −0.153 without the height.
    Bands: within 1.5 % with it, more than 4 % off without (the missing density gradient lands
    in Z_u); the known row to 1e-9 of the operating point's."""
    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.excite import manoeuvre
    from lab.flight.fly import fly
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition, trim
    from lab.ident.pipeline import PHUGOID_STATES, ee_states

    ac = Aircraft.load("jetstream")
    ac.set_sim_rate(480)
    cond = FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=160 * U.KT_TO_M_S)
    trim(ac, cond)
    Zu_true = linearise(ac.fdm).longitudinal_with_height.A[1, 0]
    tr = trim(ac, cond)
    man = manoeuvre("phugoid", "commuter")
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=10, freeze_fuel=True)
    assert ee_states("phugoid", "accelerometer", rec, turbulent=True) == PHUGOID_STATES
    assert ee_states("phugoid", "accelerometer", rec) == ["u", "w", "q", "theta"]     # still air: 4 states
    assert ee_states("short_period", "accelerometer", rec, turbulent=True) == ["u", "w", "q", "theta"]
    kw = dict(axes="longitudinal", inputs=["eta"], window_s=2.0, n_samples=10, translational="accelerometer")
    with_h = equation_error(rec, states=PHUGOID_STATES, **kw)
    without = equation_error(rec, states=["u", "w", "q", "theta"], **kw)
    i_h = PHUGOID_STATES.index("h")
    assert not with_h.estimated_A[i_h].any()
    V, a, th = tr.state["V_tas_m_s"], tr.state["alpha_rad"], tr.state["theta_rad"]
    known = equation_error(rec, states=PHUGOID_STATES, **kw, operating_point={"V_tas_m_s": V, "alpha_rad": a,
                                                                               "theta_rad": th})
    U_e, W_e = V * math.cos(a), V * math.sin(a)
    assert known.A[i_h, :4] == pytest.approx([math.sin(th), -math.cos(th), 0.0, U_e * math.cos(th) + W_e * math.sin(th)],
                                             rel=1e-9, abs=1e-12)
    assert with_h.A[1, 0] == pytest.approx(Zu_true, rel=0.015)
    assert abs(without.A[1, 0] / Zu_true - 1) > 0.04


def test_a_row_only_regressor_takes_a_lagging_thrust(f104):
    """``row_regressors={"u": ("theta",)}``: θ regressed in the axial-force row alone. The record's
    aerodynamic X force carries a term in θ (what a thrust lagging the speed looks like in a
    phugoid, −0.13 m/s² per rad: the pa28's truncated truth reads A[u,θ] −9.675 against −g): the
    plain fit cannot take it and misses the row; with the row-only regressor the whole model is
    exact (the noise-free band of the accelerometer form, 0.3 % of each row's scale), and the
    other rows are the plain fit's to rounding (each row is its own least squares on the shared
    regressors). The parameter is the u row's only; errors for rows and regressors it cannot take."""
    st, inp, A, B, C = f104
    A = A.copy()
    iu, ith = st.index("u"), st.index("theta")
    A[iu, ith] += 0.13                     # an aerodynamic force in theta: A - C carries it
    model = (st, inp, A, B, C)
    rec, _ = _fly(model, LON, duration_s=60.0)
    kw = dict(states=st, inputs=inp, translational="accelerometer", n_samples=200)
    plain = equation_error(rec, **kw)
    row = equation_error(rec, **kw, row_regressors={"u": ("theta",)})
    T = np.hstack([A, B])
    scale = np.max(np.abs(T), axis=1, keepdims=True)
    assert np.max(np.abs(np.hstack([row.A, row.B]) - T) / scale) < 3e-3
    assert np.max(np.abs(np.hstack([plain.A, plain.B]) - T)[iu] / scale[iu]) > 3e-3
    others = [i for i in range(len(st)) if i != iu]
    np.testing.assert_allclose(row.A[others], plain.A[others], rtol=1e-9, atol=1e-12)
    names = list(row.parameter_names)
    assert names.count("A[u,theta]") == 1 and not any(n.startswith("A[w,theta]") or n.startswith("A[q,theta]")
                                                       for n in names)
    assert len(names) == len(plain.parameter_names) + 1 == row.covariance.shape[0] == np.size(row.parameters)
    assert row.estimated_A[iu, ith] and not row.estimated_A[st.index("w"), ith] and row.A_se[iu, ith] > 0
    iv = equation_error(rec, **kw, row_regressors={"u": ("theta",)}, instruments="simulated")
    assert abs(iv.A[iu, ith] - A[iu, ith]) < 3e-3 * scale[iu, 0]
    with pytest.raises(RecordError, match="not an estimated row"):
        equation_error(rec, **kw, row_regressors={"theta": ("u",)})
    with pytest.raises(RecordError, match="do not already share"):
        equation_error(rec, **kw, row_regressors={"u": ("w",)})
    with pytest.raises(RecordError, match="mapping of row state"):
        equation_error(rec, **kw, row_regressors={"u": "theta"})


def test_gyro_offsets_skip_an_attitude_with_gaps():
    """An attitude channel with a gap gives no gyro offset (the rate keeps the quiet window's
    reference) rather than a NaN reference; a clean one reads a constant offset back to the
    trapezoids' error (1e-6 rad/s), also when the record ends mid-manoeuvre: the Euler rate is
    averaged with the weights the attitude's end-window means give its steps (a uniform mean of
    the rate read this record's pitch, ending at 0.15 rad/s, 0.0058 rad/s off)."""
    from lab.ident.equation_error import _gyro_offsets
    from lab.records import FlightRecord

    t = np.arange(0.0, 60.0, 0.1)
    th = 0.05 * np.sin(0.2 * t)
    rec = FlightRecord.from_arrays(t, theta_rad=th, q_rad_s=0.01 * np.cos(0.2 * t) + 0.002)
    assert _gyro_offsets(rec, t, {})["q"] == pytest.approx(0.002, abs=1e-6)
    t2 = np.arange(0.0, 13.0, 1 / 60)
    th2 = 0.3 * np.sin(0.5 * t2)                       # ends with the attitude still moving
    q2 = 0.15 * np.cos(0.5 * t2)
    rec2 = FlightRecord.from_arrays(t2, theta_rad=th2, q_rad_s=q2 + 0.002)
    assert _gyro_offsets(rec2, t2, {})["q"] == pytest.approx(0.002, abs=1e-6)
    k = 30
    uniform = np.mean(q2) - (th2[-k:].mean() - th2[:k].mean()) / (t2[-k:].mean() - t2[:k].mean())
    assert abs(uniform) > 1e-3                         # what the uniform mean would have read as an offset
    th_gap = th.copy()
    th_gap[100] = np.nan
    assert _gyro_offsets(FlightRecord.from_arrays(t, theta_rad=th_gap, q_rad_s=np.zeros_like(t)), t, {}) == {}
