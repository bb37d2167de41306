"""Measurement models: noise, bias, lag and sampling applied to a truth record."""
import math

import numpy as np
import pytest

from lab.errors import MissingChannelsError, RecordError
from lab.records import FlightRecord
from lab.sensors import MEASUREMENT_PRESETS, MeasurementModel, first_order_lag


def _truth(n=20001, dt=1e-3) -> FlightRecord:
    t = np.arange(n) * dt
    return FlightRecord.from_arrays(
        t, meta={"aircraft": "truth", "seed": 1},
        q_rad_s=np.where(t >= 1.0, 0.1, 0.0),            # a step at a sample time
        alpha_rad=0.05 + 0.01 * np.sin(2 * np.pi * 0.5 * t),
        nz=np.ones(n), V_tas_m_s=np.full(n, 70.0),
    )


def test_default_model_is_identity():
    truth = _truth()
    out = MeasurementModel().apply(truth)
    np.testing.assert_array_equal(out.to_frame().to_numpy(), truth.to_frame().to_numpy())
    np.testing.assert_array_equal(out.t_s, truth.t_s)
    assert out.meta["measurement"]["noise_std"] == {} and out.meta["aircraft"] == "truth"
    assert MeasurementModel.preset("none").apply(truth).to_frame().equals(truth.to_frame())


def test_noise_std_within_statistical_tolerance():
    truth = _truth()
    sigma = {"nz": 0.01, "V_tas_m_s": 0.5}
    out = MeasurementModel(noise_std=sigma, seed=11).apply(truth)
    n = len(truth)
    for ch, s in sigma.items():
        e = out[ch] - truth[ch]
        # the sample std of n Gaussian draws has relative standard error 1/sqrt(2(n-1)) = 0.5 %
        # for n = 20001: 4 sigma (2 %) is a false-alarm rate of ~6e-5 per check
        assert np.std(e, ddof=1) == pytest.approx(s, rel=4 / math.sqrt(2 * (n - 1)))
        # and the mean of the noise is zero within 4 standard errors s / sqrt(n)
        assert abs(np.mean(e)) < 4 * s / math.sqrt(n)
    # channels the model does not name are untouched
    np.testing.assert_array_equal(out["q_rad_s"], truth["q_rad_s"])


def test_seeds():
    truth = _truth(2001)
    m = dict(noise_std={"nz": 0.01, "alpha_rad": 0.003})
    a = MeasurementModel(**m, seed=5).apply(truth)
    b = MeasurementModel(**m, seed=5).apply(truth)
    c = MeasurementModel(**m, seed=6).apply(truth)
    np.testing.assert_array_equal(a["nz"], b["nz"])
    assert not np.allclose(a["nz"], c["nz"])
    # noise is seeded per channel: adding a channel to the model leaves the others' noise alone
    d = MeasurementModel(noise_std={"nz": 0.01}, seed=5).apply(truth)
    np.testing.assert_array_equal(a["nz"], d["nz"])
    # and channels are independent of each other
    assert abs(np.corrcoef(a["nz"] - 1.0, a["alpha_rad"] - truth["alpha_rad"])[0, 1]) < 0.1


def test_bias_exact():
    truth = _truth(101)
    out = MeasurementModel(bias={"alpha_rad": 0.003, "nz": -0.02}).apply(truth)
    # a bias is a single float addition per sample: exactly the truth plus the bias
    np.testing.assert_array_equal(out["alpha_rad"], truth["alpha_rad"] + 0.003)
    np.testing.assert_array_equal(out["nz"], truth["nz"] - 0.02)


@pytest.mark.parametrize("uniform", [True, False])
def test_lag_step_response(uniform):
    tau = 0.2
    dt = 1e-3
    t = np.arange(3001) * dt
    if not uniform:                                        # jitter the clock (not on the step)
        t = t + np.where((t > 0.01) & (np.abs(t - 1.0) > 0.002), 3e-4 * np.sin(37 * t), 0.0)
    truth = FlightRecord.from_arrays(t, q_rad_s=np.where(t >= 1.0, 1.0, 0.0))
    y = MeasurementModel(lag_s={"q_rad_s": tau}).apply(truth)["q_rad_s"]
    assert y[t < 1.0 - dt].max() == 0.0                    # starts in steady state, no response before the step
    # the samples treat the step as a ramp over the one sample interval before it (the input is
    # taken linear between samples), whose exact response after the ramp ends at t1 = 1 s is
    #   y = 1 - (tau/dt) (1 - e^(-dt/tau)) e^(-(t - t1)/tau)
    after = t >= 1.0
    k = np.searchsorted(t, 1.0)
    dt_step = t[k] - t[k - 1]
    exact = 1 + (tau / dt_step) * math.expm1(-dt_step / tau) * np.exp(-(t[after] - 1.0) / tau)
    # the discretisation is exact for that input: only rounding remains (1e-12)
    np.testing.assert_allclose(y[after], exact, rtol=0, atol=1e-12)
    # hence 63.2 % (1 - 1/e) one time constant after the step, to within the half-sample ramp
    # delay, e^-1 dt / (2 tau) = 9.2e-4, plus the linear interpolation to t = 1 + tau between
    # samples, dt^2/8 |y''| ~ 1e-6: allow 1e-3
    y_tau = np.interp(1.0 + tau, t, y)
    assert y_tau == pytest.approx(1 - math.exp(-1), abs=1e-3)


def test_lag_of_a_ramp_is_exact():
    # for an input linear between samples the recursion is the exact solution, so a ramp x = t
    # from rest (y(0) = x(0) = 0) must give y = t - tau (1 - e^(-t/tau)) to rounding (1e-13),
    # on a grid far too coarse (dt/tau = 1/60) for an approximate discretisation to pass
    tau, t = 0.3, np.linspace(0, 2, 401)
    y = first_order_lag(t, t, tau)
    np.testing.assert_allclose(y, t - tau * (1 - np.exp(-t / tau)), rtol=0, atol=1e-13)


def test_resample_zero_order_hold():
    truth = _truth(2001)          # 1 kHz, 2 s
    out = MeasurementModel(sample_rate_hz=64.0).apply(truth)
    assert len(out) == 128 + 1 and out.sample_rate_hz == pytest.approx(64.0, rel=1e-12)
    t_new = np.arange(129) / 64.0
    np.testing.assert_allclose(out.t_s, t_new, rtol=0, atol=1e-15)
    # each new sample is the latest truth sample at or before its time (a sample-and-hold)
    idx = np.floor(t_new * 1000 + 1e-9).astype(int)
    np.testing.assert_array_equal(out["alpha_rad"], truth["alpha_rad"][idx])
    assert out.meta["measurement"]["sample_rate_hz"] == 64.0


def test_order_lag_then_sample_then_noise():
    truth = _truth(2001)
    lagged = MeasurementModel(lag_s={"alpha_rad": 0.1}).apply(truth)
    sampled = MeasurementModel(lag_s={"alpha_rad": 0.1}, sample_rate_hz=50.0).apply(truth)
    # the lag runs on the 1 kHz truth, then the 50 Hz samples are taken: exactly every 20th
    np.testing.assert_array_equal(sampled["alpha_rad"], lagged["alpha_rad"][::20])


def test_presets_and_meta():
    assert set(MEASUREMENT_PRESETS) == {"none", "light", "moderate"}
    light, moderate = MeasurementModel.preset("light", seed=3), MeasurementModel.preset("moderate", seed=3)
    # levels typical of flight-test instrumentation (brief): rates 0.002-0.005 rad/s, angles
    # 0.002-0.005 rad, airspeed 0.3-0.5 m/s, nz 0.005-0.01 g, stick force 1-2 N, altitude 1-3 m
    for m, lvl in ((light, 0), (moderate, 1)):
        assert m.noise_std["q_rad_s"] == (0.002, 0.005)[lvl]
        assert m.noise_std["theta_rad"] == (0.002, 0.005)[lvl]
        assert m.noise_std["V_tas_m_s"] == (0.3, 0.5)[lvl]
        assert m.noise_std["nz"] == (0.005, 0.01)[lvl]
        assert m.noise_std["stick_force_N"] == (1.0, 2.0)[lvl]
        assert m.noise_std["h_m"] == (1.0, 3.0)[lvl]
    out = moderate.apply(_truth(501))
    meas = out.meta["measurement"]
    assert meas["seed"] == 3 and meas["noise_std"]["nz"] == 0.01
    assert "stick_force_N" in meas["skipped_channels"]      # the truth has no stick force
    assert out.meta["seed"] == 1                            # the flight's own seed is kept
    with pytest.raises(RecordError, match="unknown measurement preset 'heavy'; presets: none, light, moderate"):
        MeasurementModel.preset("heavy")


def test_model_errors():
    with pytest.raises(RecordError, match="'q_rads' is not a canonical channel"):
        MeasurementModel(noise_std={"q_rads": 0.01})
    with pytest.raises(RecordError, match=r"lag_s\[alpha_rad\] must be a finite, >= 0"):
        MeasurementModel(lag_s={"alpha_rad": -0.1})
    with pytest.raises(MissingChannelsError, match="lacks channel\\(s\\) stick_force_N"):
        MeasurementModel(noise_std={"stick_force_N": 1.0}).apply(_truth(11), strict=True)
    m = MeasurementModel(noise_std={"nz": 0.1})
    with pytest.raises(TypeError):
        m.noise_std["nz"] = 0.0          # immutable
