"""Equation error's prewhitening filter and first-order input delay (``prewhiten_order``,
``input_delays``), and the roll's use of both in the pipeline's instrumental variables.

Synthetic records are a first-order roll, ṗ = L_p (p − p_g) + L_ξ ξ(t − τ), simulated at 4800 Hz
(exact discretisation) and sampled at 100 Hz, with a smooth multisine aileron (0.2-3 Hz) and a
Gauss-Markov roll gust p_g (τ 0.4 s) as the coloured process noise.
"""
from __future__ import annotations

import numpy as np
import pytest

from lab.errors import RecordError
from lab.ident.equation_error import equation_error
from lab.records import FlightRecord

L_P, L_XI = -6.8, 25.0
KW = dict(axes="lateral", states=["p"], inputs=["xi"], window_s=0.21, input_hold="linear", n_samples=50)


def _roll(seed: int, *, delay_s: float = 0.0, gust_rms_rad_s: float = 0.0, duration_s: float = 30.0,
          rate_hz: float = 100.0, sub: int = 48) -> FlightRecord:
    rng = np.random.default_rng(seed)
    dtf = 1.0 / (rate_hz * sub)
    n = int(duration_s / dtf)
    t = np.arange(n) * dtf
    f_hz, ph = rng.uniform(0.2, 3.0, 8), rng.uniform(0.0, 2 * np.pi, 8)

    def xi(tt):
        return 0.01 * np.sum(np.sin(2 * np.pi * f_hz[:, None] * tt[None] + ph[:, None]), 0) * (tt > 1.0)

    u = xi(t - delay_s)                                  # what acts on the aircraft
    a_g = np.exp(-dtf / 0.4)
    drive = rng.standard_normal(n) * gust_rms_rad_s * np.sqrt(1 - a_g ** 2)
    pg = np.zeros(n)
    a, p = np.exp(L_P * dtf), np.zeros(n)
    b = (a - 1) / L_P
    for k in range(1, n):
        pg[k] = a_g * pg[k - 1] + drive[k]
        p[k] = a * p[k - 1] + b * (L_XI * u[k - 1] - L_P * pg[k - 1])
    idx = np.arange(0, n, sub)
    return FlightRecord.from_arrays(t[idx], meta={"aircraft": "synthetic"}, p_rad_s=p[idx], aileron_rad=xi(t[idx]))


def test_input_delay_is_estimated_and_absorbed():
    """A 4 ms lag of the aileron (0.4 of a sample; the roll time constant is 147 ms), noise-free,
    first order only (``input_alignment_passes=0``). Measured: L_p 6.4 % off without the delay,
    0.02 % with it, the delay 4.07 ms. Bands: 0.2 % and 0.3 ms (the first-order delay's neglected
    τ² ξ̈ / 2 on this 3 Hz input); the plain fit must be more than 3 % off (the test sees the
    delay). Past 0.05 of a sample the note says the first order may not hold (for a stepped input)."""
    rec = _roll(0, delay_s=0.004)
    plain = equation_error(rec, **KW)
    timed = equation_error(rec, **KW, input_delays=["xi"], input_alignment_passes=0)
    assert abs(plain.A[0, 0] / L_P - 1) > 0.03
    assert timed.A[0, 0] / L_P - 1 == pytest.approx(0.0, abs=0.002)
    tau, tau_se = timed.input_delay_s["p,xi"]
    assert tau == pytest.approx(0.004, abs=3e-4) and 0 < tau_se < 1e-4
    assert "B[p,dxi/dt]" in timed.parameter_names and timed.settings["input_delays"] == ["xi"]
    assert timed.settings["input_alignment_s"] == 0.0
    assert any("xi in the p row +4.07 ± " in n for n in timed.notes)
    assert any(n.startswith("input delay(s) past first order's reach") for n in timed.notes)
    assert timed.to_dict()["input_delay_s"]["p,xi"]["delay_s"] == pytest.approx(tau)
    # the model is unchanged by the nuisance column: B holds xi's coefficient, not its rate's
    assert timed.B[0, 0] == pytest.approx(L_XI, rel=2e-3)
    small = equation_error(_roll(0, delay_s=0.0003), **KW, input_delays=["xi"])
    assert small.settings["input_alignment_s"] == 0.0
    assert not any("past first order's reach" in n for n in small.notes)


def test_a_long_input_delay_is_aligned():
    """25 ms (2.5 samples): the other channels are shifted to the aileron by the delay read and
    the record fitted again (default, up to six passes). Measured: L_p +0.17 %, the delay
    25.11 ms, the alignment 25.11 ms; without the delay regressed L_p is far off. Bands: 0.5 %
    (the cubic spline's shift of the smooth channels), 0.3 ms."""
    rec = _roll(0, delay_s=0.025)
    plain = equation_error(rec, **KW)
    timed = equation_error(rec, **KW, input_delays=["xi"])
    assert abs(plain.A[0, 0] / L_P - 1) > 0.1
    assert timed.A[0, 0] / L_P - 1 == pytest.approx(0.0, abs=0.005)
    assert timed.input_delay_s["p,xi"][0] == pytest.approx(0.025, abs=3e-4)
    assert timed.settings["input_alignment_s"] == pytest.approx(0.025, abs=1e-3)
    assert any("every other channel first aligned to the inputs by +25" in n for n in timed.notes)
    assert not any("past first order's reach" in n for n in timed.notes)
    with pytest.raises(RecordError, match="input_alignment_passes is a number of passes"):
        equation_error(rec, **KW, input_delays=["xi"], input_alignment_passes=-1)


def test_prewhitened_instrumental_variables_stay_consistent():
    """Coloured process noise (a 0.03 rad/s Gauss-Markov roll gust), eight seeds of 30 s.
    The filter is fitted to the first pass's residual and applied to both sides, so the
    instrumental-variable estimate stays consistent. Measured: L_p −3.3 ± 3.9 % plain,
    −2.3 ± 3.0 % prewhitened (order 4); the residual's lag-1 autocorrelation 0.994-0.997 plain,
    0.53-0.91 prewhitened (the Savitzky-Golay filter's own colour is left). Bands: the mean
    within 3 standard errors of the mean of zero; lag-1 correlation below 0.95 / above 0.99."""
    errs, lag1 = {0: [], 4: []}, {0: [], 4: []}
    for seed in range(8):
        rec = _roll(seed, gust_rms_rad_s=0.03)
        for order in (0, 4):
            r = equation_error(rec, **KW, instruments="simulated", prewhiten_order=order)
            errs[order].append(r.A[0, 0] / L_P - 1)
            lag1[order].append(r.residual_whiteness["p"]["autocorrelation"][1])
            if order:
                pw = r.settings["prewhiten"]
                assert pw["order"] == 4 and pw["state"] == "p" and pw["polynomial"][0] == 1.0
                assert np.all(np.abs(np.roots(pw["polynomial"])) < 1.0)      # Yule-Walker: stable
                assert r.settings["instruments"] == "simulated"
                assert r.t_s.size == rec.t_s.size - 21 + 1 - 4            # the window, then the filter's taps
            else:
                assert r.settings["prewhiten"] is None
    for order in (0, 4):
        e = np.array(errs[order])
        assert abs(e.mean()) < 3 * e.std(ddof=1) / np.sqrt(e.size)
    assert max(lag1[4]) < 0.95 and min(lag1[0]) > 0.99


def test_prewhitened_least_squares_refits_on_the_filtered_rows():
    """Without instruments the filter is applied and least squares run again on the filtered rows
    (one more pass). Noise-free, the filter does not move an exact fit: L_p within 0.2 %."""
    rec = _roll(1, delay_s=0.0)
    r = equation_error(rec, **KW, prewhiten_order=2)
    assert r.settings["prewhiten"]["order"] == 2 and r.settings["instruments"] == "none"
    assert any(n.startswith("prewhitened: the p row's first-pass residual") for n in r.notes)
    lin = equation_error(rec, **KW)
    assert r.A[0, 0] == pytest.approx(lin.A[0, 0], rel=2e-3)


@pytest.mark.parametrize("kw, match", [
    ({"prewhiten_order": -1}, "prewhiten_order is an autoregression's order"),
    ({"prewhiten_order": 2.5}, "prewhiten_order is an autoregression's order"),
    ({"prewhiten_order": None}, "prewhiten_order is an autoregression's order"),
    ({"input_alignment_passes": "two"}, "input_alignment_passes is a number of passes"),
    ({"prewhiten_order": 2, "prewhiten_state": "q"}, "prewhiten_state 'q' is not a state"),
    ({"input_delays": ["eta"]}, "input_delays names 'eta'"),
    ({"input_delays": ["xi", "xi"]}, "each must be one of the model's inputs"),
])
def test_bad_prewhitening_and_delay_options(kw, match):
    rec = _roll(2)
    with pytest.raises(RecordError, match=match):
        equation_error(rec, **{**KW, **kw})


def test_prewhitening_a_fixed_row_is_refused():
    rec = _roll(3)
    frame = rec.to_frame()
    frame["phi_rad"] = np.cumsum(frame["p_rad_s"].to_numpy()) * 0.01
    rec2 = FlightRecord(frame, dict(rec.meta))
    with pytest.raises(RecordError, match="has a fixed \\(kinematic\\) row"):
        equation_error(rec2, **{**KW, "states": ["p", "phi"]}, prewhiten_order=2, prewhiten_state="phi")


def test_flown_roll_in_light_turbulence_is_prewhitened_and_timed(c172p, tmp_path, capsys):
    """The campaign's roll record (ten alternating 6° aileron 3-2-1-1s, 480 Hz, light
    instrumentation and MIL-F-8785C light turbulence, seed 1100). The pipeline's instrumental
    variables prewhiten the p row (order 6) and time the aileron. Measured: T −2.4 % against the
    linearisation, its interval 0.1386-0.1452 s about the truth's 0.1451 s (plain instrumental
    variables −1.4 %; over seeds 1100-1199 the spreads are 1.2 % and 2.2 %: docs/modes.md), the
    aileron's delay in the p row −0.14 ± 0.12 ms (the simulator's Euler step). Bands: 5 % (the
    issue's accuracy); the delay within 1 ms of zero."""
    from lab.flight.excite import manoeuvre
    from lab.flight.linearise import linearise
    from lab.flight.trim import trim
    from lab.ident import pipeline as P
    from lab.ident.pipeline import identify_mode
    from lab.modes.campaign import MODE_SIM_RATE_HZ, RECORD_RATE_HZ, _fly

    from conftest import C172_COND

    c172p.set_sim_rate(MODE_SIM_RATE_HZ)
    trim(c172p, C172_COND)
    t_true = linearise(c172p.fdm).mode_truth()["roll"].time_constant_s
    man = manoeuvre("roll", "light", turbulent=True)
    seeds = np.random.SeedSequence(1100).spawn(10)[2 * 3]
    rec = _fly(c172p, C172_COND, man, RECORD_RATE_HZ["roll"], "light", "light", seeds)
    mi = identify_mode(rec, "roll", methods=["instrumental_variable"])
    est = mi.estimates["instrumental_variable"]
    assert "prewhitened (order-6 autoregression of the p row's residual)" in est["method"]
    assert "the xi delay estimated (" in est["method"] and "ms in the p row)" in est["method"]
    iv = mi.results["instrumental_variable"]
    assert iv.settings["prewhiten"]["order"] == P.IV_PREWHITEN["roll"][1] == 6
    tau, tau_se = iv.input_delay_s["p,xi"]
    assert abs(tau) < 1e-3 and tau_se < 1e-3
    assert est["time_constant_s"] / t_true - 1 == pytest.approx(0.0, abs=0.05)
    lo, hi = est["time_constant_ci95"]
    assert lo < est["time_constant_s"] < hi
    # a record taken as still air is not prewhitened (its noise is the sensors', not the gusts')
    calm = identify_mode(rec, "roll", methods=["instrumental_variable"], turbulent=False)
    assert calm.results["instrumental_variable"].settings["prewhiten"] is None
    assert "prewhitened" not in calm.estimates["instrumental_variable"]["method"]
    assert calm.results["instrumental_variable"].settings["input_delays"] == []
    # the delays asked for or refused, whatever the air (identify_mode's input_delays, the CLI's flag)
    timed = identify_mode(rec, "roll", methods=["instrumental_variable"], turbulent=False, input_delays=True)
    assert timed.results["instrumental_variable"].settings["input_delays"] == ["xi"]
    assert "the xi delay estimated (" in timed.estimates["instrumental_variable"]["method"]
    untimed = identify_mode(rec, "roll", methods=["instrumental_variable"], input_delays=False)
    assert untimed.results["instrumental_variable"].settings["input_delays"] == []
    assert untimed.results["instrumental_variable"].settings["prewhiten"]["order"] == 6
    import json

    from lab.cli import main

    path = tmp_path / "roll.csv"
    rec.save(path)
    assert main(["identify", str(path), "--mode", "roll", "--methods", "instrumental_variable",
                 "--no-input-delays", "--json"]) == 0
    method = json.loads(capsys.readouterr().out)["modes"][0]["identified"]["method"]
    assert "prewhitened" in method and "delay estimated" not in method
