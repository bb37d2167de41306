"""Modal identification from free responses (lab.ident.modal) on synthetic records.

No JSBSim: the responses are sums of damped exponentials with known roots, so the truth is exact.
Tolerances:

* noise-free records: the roots are recovered to 1e-6 (relative) — the pencil is exact for a sum
  of exponentials plus offset and trend, and the least-squares refinement polishes to round-off;
* noisy records, 95 % intervals, 200 seeded repeats: binomial sd of the coverage is
  sqrt(.95 * .05 / 200) = 1.5 %. White noise: 0.88 <= coverage <= 0.99 (about 4.5 sd below,
  to leave room for the linearisation at finite N, and still catching an interval that is too
  narrow by 20 % or too wide by 40 %). Coloured (AR(1), phi = 0.8: correlation time 9 samples, so
  a 400-sample record holds ~45 independent noise samples and the noise model is itself estimated):
  0.85 <= coverage <= 0.99. Without the autocorrelation correction the coloured case covers ~60 %.
"""
import json
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from lab.errors import InsufficientDataError, MissingChannelsError
from lab.ident import ModalEstimate, identify_modal
from lab.records import FlightRecord


def pair(wn, zeta):
    return -zeta * wn, wn * math.sqrt(1 - zeta**2)


def damped(t, wn, zeta, amp, phase):
    s, wd = pair(wn, zeta)
    return amp * np.exp(s * t) * np.cos(wd * t + phase)


SP = dict(wn=3.0, zeta=0.35)
PH = dict(wn=0.15, zeta=0.05)


def short_period_plus_phugoid(t):
    """q [rad/s]: short period, a slow phugoid, an offset and a trend."""
    return (damped(t, SP["wn"], SP["zeta"], 0.05, 0.3) + damped(t, PH["wn"], PH["zeta"], 0.01, 1.0)
            + 0.002 + 0.0005 * t)


# ------------------------------------------------------------------------------------------------
# noise-free: exact

def test_noise_free_short_period_with_phugoid_offset_and_trend_is_exact():
    t = np.arange(0, 10, 0.02)
    est = identify_modal((t, {"q_rad_s": short_period_plus_phugoid(t)}), mode="short_period")
    assert isinstance(est, ModalEstimate)
    assert est.wn_rad_s == pytest.approx(SP["wn"], rel=1e-6)
    assert est.zeta == pytest.approx(SP["zeta"], rel=1e-6)
    assert est.wd_rad_s == pytest.approx(pair(**SP)[1], rel=1e-6)
    d = est.diagnostics
    assert d["order"] == 4                      # two pairs; offset and trend are separate terms
    assert d["order_by_gap"] == 4
    assert d["r2"] > 1 - 1e-12
    assert d["cycles"] == pytest.approx(d["duration_s"] * pair(**SP)[1] / (2 * math.pi), rel=1e-6)
    assert est.wn_ci95[0] <= est.wn_rad_s <= est.wn_ci95[1]
    # the fitted curve reproduces the record, the mode's component is the short period alone
    np.testing.assert_allclose(est.y_fit["q_rad_s"], est.y["q_rad_s"], atol=1e-10)
    np.testing.assert_allclose(est.y_mode["q_rad_s"], damped(est.t_s, SP["wn"], SP["zeta"], 0.05, 0.3), atol=1e-9)


def test_noise_free_phugoid_from_a_long_record_with_the_short_period():
    t = np.arange(0, 120, 0.05)
    theta = 0.5 * damped(t, SP["wn"], SP["zeta"], 0.02, 0.0) + damped(t, PH["wn"], PH["zeta"], 0.03, 0.4) + 0.05
    est = identify_modal((t, {"theta_rad": theta}), mode="phugoid")
    assert est.wn_rad_s == pytest.approx(PH["wn"], rel=1e-6)
    assert est.zeta == pytest.approx(PH["zeta"], rel=1e-6)


def test_record_segment_starts_after_the_input_and_removes_the_pre_input_trim():
    t = np.arange(0, 12, 0.02)
    free = t >= 3.0
    q = np.full(t.size, 0.01)                   # trim: 0.01 rad/s before the input
    q[(t >= 2) & (t < 3)] = np.nan              # during the doublet: not a free response (and NaN)
    q[free] += damped(t[free] - 3.0, SP["wn"], SP["zeta"], 0.04, -0.5)
    meta = {"inputs": [{"channel": "elevator_rad", "kind": "doublet", "amplitude": 0.02,
                        "start_s": 2.0, "width_s": 0.5}]}
    rec = FlightRecord.from_arrays(t, meta=meta, q_rad_s=q)
    est = identify_modal(rec, mode="short_period")
    d = est.diagnostics
    assert d["start_s"] == pytest.approx(3.0)
    assert d["input_window_s"] == pytest.approx([2.0, 3.0])
    assert d["trim_offset"]["q_rad_s"] == pytest.approx(0.01)
    assert est.wn_rad_s == pytest.approx(SP["wn"], rel=1e-6)
    assert est.zeta == pytest.approx(SP["zeta"], rel=1e-6)
    # a user-given start overrides the inputs
    late = identify_modal(rec, mode="short_period", start_s=4.0)
    assert late.diagnostics["start_s"] == pytest.approx(4.0)
    assert late.wn_rad_s == pytest.approx(SP["wn"], rel=1e-6)


def test_multichannel_fit_shares_the_roots():
    t = np.arange(0, 8, 0.02)
    q = damped(t, SP["wn"], SP["zeta"], 0.05, 0.3) + 0.001 * t
    alpha = damped(t, SP["wn"], SP["zeta"], 0.012, -1.2) + 0.06
    est = identify_modal((t, {"q_rad_s": q, "alpha_rad": alpha}), mode="short_period",
                         channels=["q_rad_s", "alpha_rad"])
    assert est.channels == ("q_rad_s", "alpha_rad")
    assert est.characteristic_channel == "q_rad_s"
    assert est.wn_rad_s == pytest.approx(SP["wn"], rel=1e-6)
    assert est.zeta == pytest.approx(SP["zeta"], rel=1e-6)
    np.testing.assert_allclose(est.y_fit["alpha_rad"], alpha, atol=1e-10)


def test_multichannel_noisy_fit_is_tighter_than_one_channel():
    # same noise-to-amplitude ratio in both channels: the joint fit has ~2x the information
    rng = np.random.default_rng(3)
    t = np.arange(0, 8, 0.02)
    q = damped(t, SP["wn"], SP["zeta"], 0.05, 0.3) + 0.003 * rng.standard_normal(t.size)
    alpha = damped(t, SP["wn"], SP["zeta"], 0.01, -1.2) + 0.0006 * rng.standard_normal(t.size)
    one = identify_modal((t, {"q_rad_s": q}), mode="short_period")
    both = identify_modal((t, {"q_rad_s": q, "alpha_rad": alpha}), mode="short_period",
                          channels=["q_rad_s", "alpha_rad"])
    assert both.wn_se < 0.85 * one.wn_se
    assert abs(both.wn_rad_s - SP["wn"]) < 4 * both.wn_se
    # residual weighting: each channel weighted by its own noise
    w = both.diagnostics["channel_weights"]
    assert w["alpha_rad"] / w["q_rad_s"] == pytest.approx(5.0, rel=0.2)


def test_dutch_roll_in_yaw_rate_with_roll_and_spiral_content():
    t = np.arange(0, 20, 0.05)
    r = damped(t, 1.8, 0.12, 0.03, 0.2) + 0.01 * np.exp(-2.5 * t) + 0.004 * np.exp(-0.02 * t)
    est = identify_modal((t, {"r_rad_s": r}), mode="dutch_roll")
    assert est.wn_rad_s == pytest.approx(1.8, rel=1e-6)
    assert est.zeta == pytest.approx(0.12, rel=1e-6)


# ------------------------------------------------------------------------------------------------
# real roots

def test_roll_subsidence_time_constant():
    t = np.arange(0, 6, 0.02)
    p = 0.2 * np.exp(-2.5 * t) + 0.5 * damped(t, 1.8, 0.12, 0.02, 1.0) + 0.003
    est = identify_modal((t, {"p_rad_s": p}), mode="roll")
    assert est.eigenvalue_1_s == pytest.approx(-2.5, rel=1e-6)
    assert est.time_constant_s == pytest.approx(0.4, rel=1e-6)
    assert est.wn_rad_s is None and est.zeta is None
    lo, hi = est.time_constant_ci95
    assert lo <= est.time_constant_s <= hi
    out = est.to_dict()
    assert out["name"] == "roll"
    assert set(out["identified"]) == {"time_constant_s", "time_constant_ci95", "method"}
    json.dumps(out)


@pytest.mark.parametrize("lam", [0.04, -0.06])
def test_spiral_root_either_sign(lam):
    t = np.arange(0, 60, 0.05)
    phi = 0.05 * np.exp(lam * t) - 0.03 * np.exp(-2.5 * t) + 0.2 * damped(t, 1.8, 0.12, 0.01, 0.0)
    est = identify_modal((t, {"phi_rad": phi}), mode="spiral")
    assert est.eigenvalue_1_s == pytest.approx(lam, rel=1e-6)
    assert est.time_constant_s == pytest.approx(-1 / lam, rel=1e-6)
    assert ("time_to_double_s" in est.diagnostics) == (lam > 0)
    out = est.to_dict()
    assert set(out["identified"]) == {"eigenvalue_1_s", "eigenvalue_ci95", "method"}
    assert out["identified"]["eigenvalue_1_s"] == pytest.approx(lam, rel=1e-6)


def test_spiral_with_trim_window_fits_no_polynomial():
    t = np.arange(0, 50, 0.05)
    phi = np.full(t.size, 0.01)
    after = t >= 2.0
    phi[after] += 0.05 * np.exp(0.05 * (t[after] - 2.0)) - 0.05 * np.exp(-3.0 * (t[after] - 2.0))
    meta = {"inputs": [{"channel": "aileron_rad", "kind": "pulse", "amplitude": 0.05, "start_s": 1.0,
                        "width_s": 1.0}]}
    est = identify_modal(FlightRecord.from_arrays(t, meta=meta, phi_rad=phi), mode="spiral")
    assert est.diagnostics["polynomial"] == []
    assert est.eigenvalue_1_s == pytest.approx(0.05, rel=1e-6)


# ------------------------------------------------------------------------------------------------
# uncertainty: coverage of the 95 % intervals

def _coverage(noise, n_rep=200, seed=11, max_order=8):
    rng = np.random.default_rng(seed)
    t = np.arange(0, 8, 0.02)
    clean = damped(t, SP["wn"], SP["zeta"], 0.05, 0.3) + 0.002 + 0.0005 * t
    hits_wn = hits_z = 0
    for _ in range(n_rep):
        est = identify_modal((t, {"q_rad_s": clean + noise(rng, t.size)}), mode="short_period",
                             max_order=max_order)
        hits_wn += est.wn_ci95[0] <= SP["wn"] <= est.wn_ci95[1]
        hits_z += est.zeta_ci95[0] <= SP["zeta"] <= est.zeta_ci95[1]
    return hits_wn / n_rep, hits_z / n_rep


def test_intervals_cover_truth_with_white_noise():
    cov_wn, cov_z = _coverage(lambda rng, n: 0.003 * rng.standard_normal(n))
    assert 0.88 <= cov_wn <= 0.99, cov_wn
    assert 0.88 <= cov_z <= 0.99, cov_z


def test_intervals_cover_truth_with_coloured_noise():
    def ar1(rng, n, phi=0.8):
        return 0.001 * math.sqrt(1 - phi**2) * lfilter([1.0], [1.0, -phi], rng.standard_normal(n))
    cov_wn, cov_z = _coverage(ar1, max_order=4)   # orders 1-4 searched: keeps the test ~15 s
    assert 0.85 <= cov_wn <= 0.99, cov_wn
    assert 0.85 <= cov_z <= 0.99, cov_z


def test_standard_error_matches_scatter_and_diagnostics_are_sane():
    rng = np.random.default_rng(5)
    t = np.arange(0, 8, 0.02)
    y = damped(t, SP["wn"], SP["zeta"], 0.05, 0.3) + 0.003 * rng.standard_normal(t.size)
    est = identify_modal((t, {"q_rad_s": y}), mode="short_period")
    d = est.diagnostics
    assert d["residual_rms"]["q_rad_s"] == pytest.approx(0.003, rel=0.15)
    assert d["snr"] > 10
    assert 0.5 < d["r2"] < 1
    assert d["noise_ar_order"]["q_rad_s"] <= 2
    assert 0.7 < d["se_hac_ratio"] < 1.3       # whitened residual is white: sandwich ~ GLS
    assert d["n_eff"]["q_rad_s"] > 300
    assert est.wn_se / est.wn_rad_s < 0.05


# ------------------------------------------------------------------------------------------------
# the result

def test_to_dict_json_shape_and_table():
    t = np.arange(0, 10, 0.02)
    est = identify_modal((t, {"q_rad_s": short_period_plus_phugoid(t)}), mode="short_period")
    out = est.to_dict()
    assert out["name"] == "short_period"
    assert set(out["identified"]) == {"wn_rad_s", "zeta", "wn_ci95", "zeta_ci95", "method"}
    assert len(out["identified"]["wn_ci95"]) == 2
    assert "matrix pencil" in out["identified"]["method"]
    full = est.to_dict(full=True)
    json.dumps(full)
    assert full["identified"]["diagnostics"]["order"] == 4
    tab = est.table()
    assert list(tab["quantity"]) == ["wn_rad_s", "zeta", "wd_rad_s"]


# ------------------------------------------------------------------------------------------------
# errors

def test_too_short_for_the_band():
    t = np.arange(0, 0.5, 0.01)
    with pytest.raises(InsufficientDataError, match="too short to identify the short_period"):
        identify_modal((t, {"q_rad_s": damped(t, 3.0, 0.3, 0.05, 0.0)}), mode="short_period")


def test_too_short_for_the_mode_found():
    t = np.arange(0, 2.5, 0.02)   # 1.1 periods of a 2.8 rad/s oscillation
    with pytest.raises(InsufficientDataError, match=r"periods of the short_period found.*at least 1.5"):
        identify_modal((t, {"q_rad_s": damped(t, 3.0, 0.1, 0.05, 0.0)}), mode="short_period")


def test_too_few_samples():
    t = np.arange(0, 5, 0.5)
    with pytest.raises(InsufficientDataError, match="at least 20 samples"):
        identify_modal((t, {"q_rad_s": damped(t, 3.0, 0.3, 0.05, 0.0)}), mode="short_period")


def test_too_noisy():
    rng = np.random.default_rng(2)
    t = np.arange(0, 8, 0.02)
    y = damped(t, 3.0, 0.35, 0.005, 0.3) + 0.05 * rng.standard_normal(t.size)
    with pytest.raises(InsufficientDataError, match="too noisy"):
        identify_modal((t, {"q_rad_s": y}), mode="short_period")


def test_no_root_in_the_band():
    # a clean phugoid-like oscillation asked for as a short period
    rng = np.random.default_rng(4)
    t = np.arange(0, 60, 0.05)
    y = damped(t, 0.3, 0.1, 0.02, 0.0) + 1e-5 * rng.standard_normal(t.size)
    with pytest.raises(InsufficientDataError, match=r"no root in the band of the short_period \(ω_n band 0.8-15"):
        identify_modal((t, {"q_rad_s": y}), mode="short_period")


def test_missing_channel_in_arrays_and_record():
    t = np.arange(0, 8, 0.02)
    with pytest.raises(MissingChannelsError, match="theta_rad") as err:
        identify_modal((t, {"q_rad_s": np.zeros_like(t)}), mode="phugoid")
    assert err.value.missing == ("theta_rad",)
    rec = FlightRecord.from_arrays(t, q_rad_s=np.zeros_like(t))
    with pytest.raises(MissingChannelsError, match="alpha_rad"):
        identify_modal(rec, mode="short_period", channels=["q_rad_s", "alpha_rad"])


def test_unknown_mode():
    t = np.arange(0, 8, 0.02)
    with pytest.raises(ValueError, match="unknown mode"):
        identify_modal((t, {"q_rad_s": np.zeros_like(t)}), mode="shortperiod")


def test_noise_free_flight_whose_residual_is_its_own_non_linearity():
    """A real noise-free flight: the jetstream's phugoid after a +1 deg elevator pulse at 10 000 ft,
    160 KCAS. No sum of exponentials fits its 180 s of free response to round-off (the aircraft
    is non-linear over a 7 m/s excursion), and the AR model of that smooth residual predicts it
    almost exactly (innovation variance 0.001 of the residual's): whitened by it, every order
    fitted alike and the information criterion took order 1, whose fit left the response in its
    residual, and the record was refused as "too noisy". Measured with the fix: ω_n 0.1104 rad/s,
    ζ 0.0858 against the linearisation's 0.1100, 0.0900 (this pulse's excursion averages the
    derivatives over the speed; 0.25 deg reads 0.1101, 0.0879). Tolerance: the issue's
    noise-free 2 % and 0.02 on the truth."""
    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.excite import aircraft_class, manoeuvre
    from lab.flight.fly import fly
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition, trim

    ac = Aircraft.load("jetstream")
    cond = FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=160 * U.KT_TO_M_S)
    trim(ac, cond)
    truth = linearise(ac.fdm).mode_truth()["phugoid"]
    tr = trim(ac, cond)
    man = manoeuvre("phugoid", aircraft_class(ac.mass_properties().mass_kg), amplitude_deg=1.0)
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=60)
    est = identify_modal(rec, mode="phugoid")
    assert est.wn_rad_s == pytest.approx(truth.wn_rad_s, rel=0.02)
    assert est.zeta == pytest.approx(truth.zeta, abs=0.02)


def test_spiral_interval_holds_the_trim_windows_own_error():
    """The spiral's offset is the pre-input window's mean, not fitted: its error (10 samples of
    0.002 rad noise: 0.0006 rad) moves a decaying spiral's root by more than the free response's
    noise does, and the interval must hold it. 100 records; binomial: 95 % intervals cover fewer
    than 88 of 100 with probability 0.15 %. Measured: 96 of 100, scatter / claimed 0.96; without the
    trim term 45 of 100, 4.0."""
    rng = np.random.default_rng(5)
    t = np.arange(0, 91, 0.1)
    lam = -0.025
    after = t >= 2.0
    clean = np.full(t.size, 0.01)
    tau = t[after] - 2.0
    clean[after] += 0.2 * np.exp(lam * tau) - 0.02 * np.exp(-3.0 * tau)
    meta = {"inputs": [{"channel": "aileron_rad", "kind": "pulse", "amplitude": 0.05, "start_s": 1.0,
                        "width_s": 1.0}]}
    hits, errs, ses, trim_se = 0, [], [], []
    for _ in range(100):
        rec = FlightRecord.from_arrays(t, meta=meta, phi_rad=clean + 0.002 * rng.standard_normal(t.size))
        est = identify_modal(rec, mode="spiral", order=2)
        lo, hi = est.eigenvalue_ci95
        hits += lo <= lam <= hi
        errs.append(est.eigenvalue_1_s - lam)
        ses.append(est.eigenvalue_se)
        trim_se.append(est.diagnostics["trim_offset_se"]["phi_rad"])
    assert 88 <= hits <= 100, hits
    # the standard error claimed against the scatter seen (sampling sd of 100 draws: ±7 %; 25 %)
    assert 0.8 <= np.std(errs) / np.mean(ses) <= 1.25, (np.std(errs), np.mean(ses))
    # the trim window holds 10 samples (t = 0 … 0.9 s): 0.002/√10 = 0.00063 rad
    assert np.median(trim_se) == pytest.approx(0.002 / math.sqrt(10), rel=0.2)


def test_whole_millisecond_stamps_are_read_on_their_uniform_grid():
    """A 60 Hz (or 120 Hz) logger stamping whole milliseconds writes intervals of 16/17 (8/9) ms: the
    modal fit reads the same samples on their uniform grid, so it gives what the exact stamps give (to
    1e-5: the grid's interval is the least-squares slope of the rounded stamps, within 1e-6 of the
    logger's; review: 7.398 ± 0.42 rad/s against 7.257 ± 0.004 on the rounded stamps), and equation error's
    grid test takes the 120 Hz logger too (it was refused: 1 ms is 12 % of its interval)."""
    from lab.ident.equation_error import quantised_uniform_dt

    for rate in (60.0, 120.0):
        t = np.arange(int(6 * rate)) / rate
        lam = complex(-4.3, 5.5)
        rng = np.random.default_rng(3)
        y = np.exp(lam.real * t) * np.sin(lam.imag * t) + 1e-3 * rng.standard_normal(t.size)
        exact = identify_modal((t, {"q_rad_s": y}), mode="short_period", start_s=0.0)
        t_ms = np.round(t * 1000.0) / 1000.0
        assert quantised_uniform_dt(t_ms) == pytest.approx(1.0 / rate, rel=1e-4)
        rounded = identify_modal((t_ms, {"q_rad_s": y}), mode="short_period", start_s=0.0)
        assert rounded.wn_rad_s == pytest.approx(exact.wn_rad_s, rel=1e-5)
        assert rounded.zeta == pytest.approx(exact.zeta, abs=1e-5)
        assert exact.wn_rad_s == pytest.approx(abs(lam), rel=0.01)
