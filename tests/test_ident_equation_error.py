"""Equation-error identification on synthetic linear flights (no simulator).

Truth: the book's F-104 sea-level longitudinal model (Cook Ex 5.2) and F-4C lateral model (Cook
Ex 4.4), in SI, simulated exactly (zero-order hold, scipy.signal.lsim) at 50 Hz from trim with a
3-2-1-1 elevator input or aileron and rudder doublets.
"""
import json

import numpy as np
import pytest
import scipy.signal as ss

from lab.errors import InsufficientDataError, MissingChannelsError, RecordError
from lab.ident.equation_error import equation_error
from lab.linear.book import book_dir
from lab.linear.model import from_matrices
from lab.linear.modelfile import read_model_file
from lab.linear.modes import analyse
from lab.records import FlightRecord
from lab.signals import Doublet, Multistep3211

CHANNEL = {"u": "u_m_s", "w": "w_m_s", "q": "q_rad_s", "theta": "theta_rad", "alpha": "alpha_rad",
           "v": "v_m_s", "p": "p_rad_s", "r": "r_rad_s", "phi": "phi_rad", "psi": "psi_rad",
           "eta": "elevator_rad", "xi": "aileron_rad", "zeta": "rudder_rad"}
LON_NOISE = {"u_m_s": 0.05, "w_m_s": 0.05, "q_rad_s": np.deg2rad(0.2), "theta_rad": np.deg2rad(0.1)}
LAT_NOISE = {"v_m_s": 0.05, "p_rad_s": np.deg2rad(0.2), "r_rad_s": np.deg2rad(0.2), "phi_rad": np.deg2rad(0.1),
             "psi_rad": np.deg2rad(0.1)}
TRIM = {"u_m_s": 92.9, "theta_rad": 0.05, "elevator_rad": -0.02, "psi_rad": 1.0}


def book_model(name):
    return read_model_file(book_dir() / name)[0].to_si()


def fly(model, signals, *, duration_s=30.0, dt_s=0.02, noise=None, seed=None, trim=TRIM):
    t = np.arange(int(round(duration_s / dt_s)) + 1) * dt_s
    U = np.column_stack([s(t) for s in signals])
    n = len(model.states)
    _, _, x = ss.lsim((model.A, model.B, np.eye(n), np.zeros((n, U.shape[1]))), U, t, interp=False)
    rng = np.random.default_rng(seed)
    ch = {}
    for j, s in enumerate(model.states):
        c = CHANNEL[s]
        ch[c] = x[:, j] + trim.get(c, 0.0) + (noise[c] * rng.standard_normal(t.size) if noise else 0.0)
    for j, s in enumerate(model.inputs):
        ch[CHANNEL[s]] = U[:, j] + trim.get(CHANNEL[s], 0.0)
    return FlightRecord.from_arrays(t, meta={"aircraft": "synthetic"}, **ch)


LON_INPUT = [Multistep3211(np.deg2rad(1.0), 2.0, 0.6)]
LAT_INPUT = [Doublet(np.deg2rad(2.0), 2.0, 1.0), Doublet(np.deg2rad(2.0), 8.0, 1.0)]


@pytest.fixture(scope="module")
def f104():
    return book_model("f104_sea_level_longitudinal.toml")


@pytest.fixture(scope="module")
def f4c():
    return book_model("f4c_m06_35kft_lateral.toml")


def _row_scaled_error(est, true_A, true_B):
    """Largest error of each estimated element relative to the largest |entry| of its row of [A B]."""
    T = np.hstack([true_A, true_B])
    E = np.hstack(est)
    scale = np.max(np.abs(T), axis=1, keepdims=True)
    return float(np.max(np.abs(E - T) / scale))


def test_noise_free_longitudinal_recovers_derivatives_and_modes(f104):
    rec = fly(f104, LON_INPUT)
    r = equation_error(rec)
    # consistent Savitzky-Golay filtering makes equation error exact for a linear system up to the
    # quadrature of the regressor filter: measured 0.06 % of the row scale; allow 0.3 %
    assert _row_scaled_error((r.A, r.B), f104.A, f104.B) < 3e-3
    assert r.A[3].tolist() == [0.0, 0.0, 1.0, 0.0]          # kinematic row fixed
    assert not r.estimated_A[3].any()
    truth = {m.name: m for m in analyse(f104).modes}
    for name in ("short_period", "phugoid"):
        m = r.mode(name)
        assert m.wn_rad_s == pytest.approx(truth[name].wn_rad_s, rel=1e-3)
        assert m.zeta == pytest.approx(truth[name].zeta, rel=2e-3)
    assert min(r.r_squared.values()) > 0.9999
    assert r.trim["u_m_s"] == pytest.approx(92.9) and r.trim["elevator_rad"] == pytest.approx(-0.02)
    assert r.model.source == "equation_error" and r.model.states == ("u", "w", "q", "theta")
    json.dumps(r.to_dict())
    assert set(r.table().index) == set(r.parameter_names)


def test_noise_free_lateral_recovers_derivatives_and_modes(f4c):
    rec = fly(f4c, LAT_INPUT)
    r = equation_error(rec, axes="lateral")
    assert r.inputs == ("xi", "zeta")
    assert _row_scaled_error((r.A, r.B), f4c.A, f4c.B) < 3e-3
    truth = {m.name: m for m in analyse(f4c).modes}
    dr = r.mode("dutch_roll")
    assert dr.wn_rad_s == pytest.approx(truth["dutch_roll"].wn_rad_s, rel=1e-3)
    assert dr.zeta == pytest.approx(truth["dutch_roll"].zeta, rel=5e-3)
    assert r.mode("roll").time_constant_s == pytest.approx(truth["roll"].time_constant_s, rel=2e-3)
    # the spiral (T = 58 s) in a 30 s record: 1 %
    assert r.mode("spiral").time_constant_s == pytest.approx(truth["spiral"].time_constant_s, rel=1e-2)


def test_alpha_form_and_estimated_kinematics(f104):
    V0 = f104.flight_condition["V0"]
    T = np.diag([1.0, 1.0 / V0, 1.0, 1.0])                 # [u, w, q, theta] -> [u, alpha, q, theta]
    alpha_model = from_matrices(T @ f104.A @ np.linalg.inv(T), T @ f104.B, states=["u", "alpha", "q", "theta"],
                                inputs=["eta"])
    rec = fly(alpha_model, LON_INPUT)
    r = equation_error(rec, states=["u", "alpha", "q", "theta"], kinematics="estimated")
    assert _row_scaled_error((r.A, r.B), alpha_model.A, alpha_model.B) < 3e-3
    assert r.estimated_A[3].all() and r.A[3, 2] == pytest.approx(1.0, abs=1e-3)


def test_plain_differentiation_is_limited_by_the_smoothing(f104):
    """Without the consistent regressor filter the derivative's blur of the input steps biases the fit."""
    rec = fly(f104, LON_INPUT)
    exact = analyse(f104).mode("short_period").zeta
    err = {f: abs(equation_error(rec, regressor_filter=f, window_s=0.5).mode("short_period").zeta - exact)
           for f in ("consistent", "none")}
    assert err["none"] > 20 * err["consistent"] and err["none"] > 0.01 * exact


def test_spline_smoothing_runs_and_is_close(f104):
    r = equation_error(fly(f104, LON_INPUT, dt_s=0.04), smoothing="spline")      # 25 Hz keeps the GCV quick
    # the spline blurs the input steps: a few per cent on the short period
    assert r.mode("short_period").wn_rad_s == pytest.approx(analyse(f104).mode("short_period").wn_rad_s, rel=0.05)


def test_noisy_intervals_cover_the_truth(f104, f4c):
    """50 seeded noisy flights per axis; count how often the 95 % intervals hold the true value.

    Noise: 0.05 m/s on u, v, w; 0.2 deg/s on p, q, r; 0.1 deg on attitudes. A calibrated 95 %
    interval covers 47.5 of 50 on average (binomial sd 1.5). Equation error keeps an
    errors-in-variables bias (noise in the regressors attenuates the derivatives; about -0.7 sd on
    the short-period frequency, which alone lowers the expected cover to about 45), so the band is
    >= 40 of 50 (about -2.4 sd of that).
    """
    t_sp = analyse(f104).mode("short_period")
    t_dr = analyse(f4c).mode("dutch_roll")
    hits = {"sp_wn": 0, "sp_zeta": 0, "dr_wn": 0, "dr_zeta": 0}
    for k in range(50):
        lon = equation_error(fly(f104, LON_INPUT, noise=LON_NOISE, seed=k), n_samples=200, seed=k)
        sp = lon.mode("short_period")
        hits["sp_wn"] += sp.wn_ci_rad_s[0] <= t_sp.wn_rad_s <= sp.wn_ci_rad_s[1]
        hits["sp_zeta"] += sp.zeta_ci[0] <= t_sp.zeta <= sp.zeta_ci[1]
        lat = equation_error(fly(f4c, LAT_INPUT, noise=LAT_NOISE, seed=1000 + k), axes="lateral", n_samples=200,
                             seed=k)
        dr = lat.mode("dutch_roll")
        hits["dr_wn"] += dr.wn_ci_rad_s[0] <= t_dr.wn_rad_s <= dr.wn_ci_rad_s[1]
        hits["dr_zeta"] += dr.zeta_ci[0] <= t_dr.zeta <= dr.zeta_ci[1]
    assert min(hits.values()) >= 40, hits
    # and the intervals are informative, not just wide: short-period frequency within +-3 %
    assert sp.wn_ci_rad_s[1] - sp.wn_ci_rad_s[0] < 0.06 * t_sp.wn_rad_s


def test_too_short_record(f104):
    rec = fly(f104, LON_INPUT).segment(2.0, 3.0)
    with pytest.raises(InsufficientDataError, match="too short"):
        equation_error(rec)


def test_unexcited_input(f104):
    rec = fly(f104, [Multistep3211(0.0, 2.0, 0.6)])
    with pytest.raises(InsufficientDataError, match="eta"):
        equation_error(rec)


def test_collinear_regressors_are_named(f104):
    rec = fly(f104, LON_INPUT)
    frame = rec.to_frame()
    frame["w_m_s"] = 50.0 * (frame["theta_rad"] - 0.05)     # w a multiple of theta: no independent information
    with pytest.raises(InsufficientDataError) as err:
        equation_error(FlightRecord(frame))
    msg = str(err.value)
    assert "condition number" in msg and "w" in msg and "theta" in msg


def test_missing_channel_and_bad_sampling(f104):
    rec = fly(f104, LON_INPUT)
    frame = rec.to_frame().drop(columns=["q_rad_s"])
    with pytest.raises(MissingChannelsError, match="q_rad_s"):
        equation_error(FlightRecord(frame))
    frame = rec.to_frame().iloc[np.r_[0:600, 601:1501]]     # one dropped sample
    with pytest.raises(RecordError, match="resample"):
        equation_error(FlightRecord(frame))
    with pytest.raises(RecordError, match="axes"):
        equation_error(rec, axes="vertical")


def test_intervals_are_t_intervals_with_the_lag_windows_degrees_of_freedom():
    """The coloured covariance is a lag-window estimate from one record: ν = N / Σ w_l² equivalent
    degrees of freedom (N/(2L+1) truncated; N/(1 + 2 Σ (1 - l/(L+1))²) Bartlett), and a mode's
    interval is widened about the draws' median by t_ν/z while its standard deviation is not."""
    from scipy.stats import norm, t as student_t

    from lab.ident.equation_error import lag_window_dof, modes_with_intervals
    from lab.linear import from_matrices

    assert lag_window_dof(2100, 10, "none") == pytest.approx(100.0)
    bart = 1 + 2 * sum((1 - j / 4) ** 2 for j in range(1, 4))
    assert lag_window_dof(300, 3, "bartlett") == pytest.approx(300 / bart)
    # a first-order model x' = a x: the draws of a give the real root's interval directly
    model = from_matrices(np.array([[-2.0]]), np.array([[1.0]]), states=["p"], inputs=["xi"], axes="lateral")
    rng = np.random.default_rng(3)
    A_s = (-2.0 + 0.1 * rng.standard_normal(20000))[:, None, None]
    plain = modes_with_intervals(model, A_s)[0]
    wide = modes_with_intervals(model, A_s, dof=12.0)[0]
    k = student_t.ppf(0.975, 12) / norm.ppf(0.975)            # 1.112
    med = float(np.median(A_s[:, 0, 0]))
    for (lo, hi), (lo_w, hi_w) in ((plain.real_ci_1_s, wide.real_ci_1_s),):
        assert lo_w == pytest.approx(med - k * (med - lo), rel=1e-12)
        assert hi_w == pytest.approx(med + k * (hi - med), rel=1e-12)
    assert (wide.real_ci_1_s[1] - wide.real_ci_1_s[0]) / (plain.real_ci_1_s[1] - plain.real_ci_1_s[0]) == pytest.approx(k)
    assert wide.time_constant_std_s == plain.time_constant_std_s     # the spread is not widened
    # and no dof: the normal interval (within the Monte Carlo's own ±1 %: 0.1 · 1.96 · 2 wide)
    assert plain.real_ci_1_s[1] - plain.real_ci_1_s[0] == pytest.approx(2 * 1.96 * 0.1, rel=0.02)
