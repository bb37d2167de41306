"""Filter-error identification: synthetic linear flights with known process and measurement noise,
one real JSBSim flight in turbulence, and the error paths.

The synthetic truth is a two-state short period (w, q) simulated exactly as the filter-error model
assumes: zero-order-hold discretisation, discrete process noise of covariance
``Q_d = ∫ e^{Aτ} F Fᵀ e^{Aᵀτ} dτ`` and white measurement noise, so the only errors are statistical.
"""
import json

import numpy as np
import pytest
from scipy.linalg import expm, solve_discrete_are

from lab.errors import InsufficientDataError, LinearModelError, MissingChannelsError, RecordError
from lab.ident.filter_error import (
    _dare_schur,
    filter_error,
    filter_error_from_equation_error,
    process_noise_covariance,
    steady_state_kalman,
)
from lab.ident.output_error import discretise, output_error
from lab.linear.model import from_matrices
from lab.linear.modes import analyse
from lab.records import FlightRecord
from lab.signals import Multistep3211

A_TRUE = np.array([[-2.4, 51.0], [-0.62, -6.5]])      # c172p-like short period: ω_n 6.87 rad/s, ζ 0.648
B_TRUE = np.array([[-6.0], [-30.0]])
F_TRUE = (0.6, 0.02)                                   # process noise on ẇ [m/s/√s] and q̇ [rad/s/√s]
NOISE = (0.05, 0.002)                                  # measurement noise on w [m/s] and q [rad/s]
TRIM = {"w_m_s": 5.0, "q_rad_s": 0.0, "elevator_rad": -0.02}
TRUTH = from_matrices(A_TRUE, B_TRUE, states=["w", "q"], inputs=["eta"], axes="longitudinal")
START = from_matrices(A_TRUE * 1.1, B_TRUE * 0.9, states=["w", "q"], inputs=["eta"], axes="longitudinal")


def synthetic_flight(seed, *, f=F_TRUE, sigma=NOISE, duration_s=10.0, dt_s=0.02):
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s / dt_s)) + 1) * dt_s
    u = Multistep3211(np.deg2rad(1.0), 1.0, 0.3)(t)[:, None]
    Phi, G0, _ = discretise(A_TRUE, B_TRUE, dt_s)
    w, V = np.linalg.eigh(process_noise_covariance(A_TRUE, np.diag(f), dt_s))
    L = V * np.sqrt(np.clip(w, 0.0, None))
    x = np.zeros(2)
    X = np.empty((t.size, 2))
    for k in range(t.size):
        X[k] = x
        x = Phi @ x + G0 @ u[k] + L @ rng.standard_normal(2)
    Y = X + rng.standard_normal(X.shape) * np.array(sigma)
    return FlightRecord.from_arrays(t, meta={"aircraft": "synthetic"}, w_m_s=Y[:, 0] + TRIM["w_m_s"],
                                    q_rad_s=Y[:, 1], elevator_rad=u[:, 0] + TRIM["elevator_rad"])


# ------------------------------------------------------------------------------------------------
def test_process_noise_covariance_and_riccati():
    A = np.array([[-0.03, 0.1, 0.0, -9.8], [-0.6, -2.4, 51.0, -0.5], [0.004, -0.6, -6.5, 0.0], [0, 0, 1.0, 0]])
    F = np.diag([0.1, 0.6, 0.05, 0.0])
    dt = 1 / 60
    # Van Loan against a 2000-point trapezoidal quadrature of the integral (error ~ 1e-7 relative)
    tau = np.linspace(0.0, dt, 2001)
    vals = np.array([expm(A * s) @ F @ F.T @ expm(A * s).T for s in tau])
    Q_quad = np.trapezoid(vals, tau, axis=0)
    Q = process_noise_covariance(A, F, dt)
    assert np.max(np.abs(Q - Q_quad)) < 1e-6 * np.max(np.abs(Q))
    Phi, _, _ = discretise(A, np.zeros((4, 1)), dt)
    for C, R in ((np.eye(4), np.diag([1e-3, 1e-3, 4e-6, 4e-6])),            # all states measured
                 (np.eye(4)[[2, 3]], np.diag([4e-6, 4e-6])),                # q and θ only
                 (np.eye(4), np.diag([1e-12, 1e-12, 4e-6, 4e-6]))):         # two noise-free outputs
        P_ref = solve_discrete_are(Phi.T, C.T, Q, R)
        # the Schur solver agrees with SciPy's QZ solver to round-off (measured 1e-15 .. 1e-10)
        assert np.max(np.abs(_dare_schur(Phi, C, Q, R) - P_ref)) < 1e-8 * np.max(np.abs(P_ref))
        K, P, G = steady_state_kalman(Phi, C, Q, R)
        assert np.allclose(G, C @ P @ C.T + R)
        assert np.allclose(K @ G, P @ C.T)


def test_noise_free_fit_is_exact():
    """No noise at all: the one-step predictor fits exactly, A and B come back to the optimiser's
    tolerance (measured 1e-7 relative; 1e-4 allows for the F entries wandering to zero)."""
    rec = synthetic_flight(0, f=(0.0, 0.0), sigma=(0.0, 0.0))
    r = filter_error(rec, START, trim=TRIM, n_samples=100)
    T = np.hstack([A_TRUE, B_TRUE])
    assert np.max(np.abs(np.hstack([r.A, r.B]) - T) / np.abs(T)) < 1e-4
    assert r.mode("short_period").wn_rad_s == pytest.approx(analyse(TRUTH).mode("short_period").wn_rad_s,
                                                            rel=1e-4)


def test_recovers_noise_and_covers_where_output_error_is_biased():
    """12 seeded flights in strong process noise (F twice the default: the gust response is about
    as large as the forced response in w; the record is 10 s, as a flight-test manoeuvre).

    Measured over these seeds (filter error / output error): rms error in ω_n 10 % / 14 %, in ζ
    15 % / 39 %; mean ζ error −11 % / −32 %; ω_n and ζ 95 % intervals holding the truth 23 / 10 of
    24 (output error once split the pair into two real roots, counted as two misses); rms of the normalised parameter errors 1.09 for filter error's Cramér–Rao bounds, 3.8 for
    output error's plain (white-residual) Cramér–Rao bounds. Each band below sits between the two
    methods, at about half-way or with at least 2 binomial sd of margin.
    """
    f = (1.2, 0.04)
    wt = analyse(TRUTH).mode("short_period")
    truth_par = np.r_[A_TRUE.ravel(), B_TRUE.ravel()]
    err = {"fe": [], "oe": []}
    hits = {"fe": 0, "oe": 0}
    z = {"fe": [], "oe_cr": []}
    F_est, sig_est, white = [], [], {"fe": [], "oe": []}
    for seed in range(12):
        rec = synthetic_flight(seed, f=f)
        fe = filter_error(rec, START, trim=TRIM, n_samples=400, seed=seed)
        oe = output_error(rec, START, trim=TRIM, n_samples=400, seed=seed)
        assert fe.converged, fe.notes
        for key, r in (("fe", fe), ("oe", oe)):
            m = r.mode("short_period")
            if m.wn_rad_s is None:      # output error once split the pair into two real roots: a miss
                assert key == "oe"
                continue
            err[key].append((m.wn_rad_s / wt.wn_rad_s - 1, m.zeta / wt.zeta - 1))
            hits[key] += ((m.wn_ci_rad_s[0] <= wt.wn_rad_s <= m.wn_ci_rad_s[1])
                          + (m.zeta_ci[0] <= wt.zeta <= m.zeta_ci[1]))
            white[key].append(max(v["whiteness"]["fraction_outside_band"] for v in r.residuals.values()))
        z["fe"].append((fe.parameters[:6] - truth_par) / np.sqrt(np.diag(fe.covariance)[:6]))
        z["oe_cr"].append((oe.parameters[:6] - truth_par) / np.sqrt(np.diag(oe.covariance_cr)[:6]))
        F_est.append([fe.F["w"], fe.F["q"]])
        sig_est.append([fe.noise_std["w"], fe.noise_std["q"]])
    rms = {k: np.sqrt(np.mean(np.square(v), axis=0)) for k, v in err.items()}
    mean = {k: np.mean(v, axis=0) for k, v in err.items()}
    assert rms["fe"][0] < 0.15 and rms["fe"][1] < 0.6 * rms["oe"][1], rms
    assert mean["oe"][1] < -0.2 and abs(mean["fe"][1]) < 0.15, mean      # output error biased low in ζ
    # 24 interval checks at 95 %: expect 22.8 (sd 1.1), at least 20; output error well below (10)
    assert hits["fe"] >= 20 and hits["oe"] <= 16, hits
    assert np.sqrt(np.mean(np.square(z["fe"]))) < 1.4                   # calibrated (1.0 ideal)
    assert np.sqrt(np.mean(np.square(z["oe_cr"]))) > 2.5                # white-residual bounds too small
    # the noise model: 12-seed means within 10 % (F; one estimate scatters 5-8 %, so the mean ~2 %)
    # and 20 % (measurement noise; one estimate scatters 20-35 %)
    assert np.mean(F_est, axis=0) == pytest.approx(f, rel=0.10)
    assert np.mean(sig_est, axis=0) == pytest.approx(NOISE, rel=0.20)
    # innovations white (5 % of lags outside the ±1.96/√N band ideally; measured 4 %), output-error
    # residuals coloured by the gust response (measured 77 %)
    assert np.median(white["fe"]) < 0.15 and np.median(white["oe"]) > 0.5


def test_result_interface():
    rec = synthetic_flight(3)
    r = filter_error(rec, START, trim=TRIM, n_samples=100)
    assert r.outputs == ("w", "q")
    assert r.y_model.shape == r.y_measured.shape == (rec.t_s.size, 2)
    assert r.parameter_names[-2:] == ("bias[w]", "bias[q]")
    assert {"F[w]", "F[q]", "x0[w]", "A[q,w]", "B[q,eta]"} <= set(r.parameter_names)
    assert r.table().shape[0] == len(r.parameters)
    assert r.model.source == "filter_error"
    d = r.to_dict()
    json.dumps(d)
    assert d["method"] == "filter_error"
    assert r.channels["eta"] == "elevator_rad"
    # no process noise states: the cost is output error's, and so are the estimates (to 1 %: the
    # noise weights differ slightly, measurement noise of the two fits estimated independently)
    r0 = filter_error(rec, START, trim=TRIM, process_noise_states=[], n_samples=50)
    oe = output_error(rec, START, trim=TRIM, n_samples=50)
    assert r0.A == pytest.approx(oe.A, rel=0.01)


def test_non_convergence_is_reported():
    r = filter_error(synthetic_flight(1), START, trim=TRIM, max_iterations=2, n_samples=50)
    assert not r.converged
    assert any("without converging" in n for n in r.notes)


def test_error_paths():
    rec = synthetic_flight(0)
    with pytest.raises(MissingChannelsError, match="elevator_rad"):
        filter_error(FlightRecord(rec.to_frame().drop(columns=["elevator_rad"])), START)
    with pytest.raises(InsufficientDataError, match="too short"):
        filter_error(rec.segment(1.6, 2.0), START)    # 21 samples x 2 outputs for 10 parameters
    quiet = FlightRecord.from_arrays(rec.t_s, w_m_s=rec["w_m_s"], q_rad_s=rec["q_rad_s"],
                                     elevator_rad=np.zeros(rec.t_s.size))
    with pytest.raises(InsufficientDataError, match="no input moves"):
        filter_error(quiet, START)
    with pytest.raises(LinearModelError, match="process_noise_states"):
        filter_error(rec, START, process_noise_states=["u"])
    with pytest.raises(LinearModelError, match="A\\[row_state"):
        filter_error(rec, START, free_parameters=["Mq"])
    with pytest.raises(RecordError, match="input_hold"):
        filter_error(rec, START, input_hold="cubic")
    bad = rec.to_frame()
    bad.iloc[5, bad.columns.get_loc("q_rad_s")] = np.nan
    with pytest.raises(RecordError, match="NaN"):
        filter_error(FlightRecord(bad), START)


# ------------------------------------------------------------------------------------------------
def test_jsbsim_short_period_in_turbulence(c172p_trimmed):
    """One c172p elevator doublet in MIL-F-8785C turbulence of probability-of-exceedance index 1
    (0.2: below the spec's light, index 3) with light instrumentation noise.

    Over seeds 1..10 filter error gave ω_n +5.7 % ± 6.5 % and ζ +6 % ± 2.7 % about the linearised
    truth, the 95 % intervals holding it 7 of 10 times (report of the module's author). This seed is
    a typical one (ω_n −2.5 %, ζ +6 %, both inside the intervals); the bands are ω_n 6 % and ζ 10 %
    (about one campaign sd beyond the measured error), and the innovations must be white (measured
    5 % of lags outside the band; output-error residuals 60-90 %).
    """
    from lab.flight.excite import manoeuvre
    from lab.flight.fly import Turbulence, fly
    from lab.flight.linearise import linearise
    from lab.ident import equation_error
    from lab.sensors import MeasurementModel

    ac, tr = c172p_trimmed
    truth = linearise(ac.fdm).mode_truth()["short_period"]
    man = manoeuvre("short_period", "light")
    seed = 1
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=60, turbulence=Turbulence(severity=1),
              measurement=MeasurementModel.preset("light", seed=seed), seed=seed)
    ee = equation_error(rec, axes="longitudinal", states=["u", "w", "q", "theta"], inputs=["eta"],
                        window_s=0.25, n_samples=50)
    fe = filter_error_from_equation_error(rec, ee, n_samples=500)
    sp = fe.mode("short_period")
    assert fe.converged, fe.notes
    assert sp.wn_rad_s == pytest.approx(truth.wn_rad_s, rel=0.06)
    assert sp.zeta == pytest.approx(truth.zeta, rel=0.10)
    assert sp.wn_ci_rad_s[0] <= truth.wn_rad_s <= sp.wn_ci_rad_s[1]
    assert sp.zeta_ci[0] <= truth.zeta <= sp.zeta_ci[1]
    # output-error residuals in turbulence: most lags outside the band (measured 0.7-1.0); the
    # filter-error innovations: few (measured < 0.1)
    assert np.mean([v["whiteness"]["fraction_outside_band"] for v in fe.residuals.values()]) < 0.2
    # the noise model: turbulence as process noise where the gusts enter, the air-relative w
    # (measured 0.12-0.19 m/s/√s over seeds 1-3), and the light preset's sensors: 0.002 rad (/s) on
    # q and θ, 0.15 m/s on the air-data u and w (measured 0.0018-0.0021 and 0.148-0.159: 25 % band)
    assert fe.F["w"] > 0.05
    assert fe.noise_std["q"] == pytest.approx(0.002, rel=0.25)
    assert fe.noise_std["theta"] == pytest.approx(0.002, rel=0.25)
    assert fe.noise_std["u"] == pytest.approx(0.15, rel=0.25)
    assert fe.noise_std["w"] == pytest.approx(0.15, rel=0.25)
