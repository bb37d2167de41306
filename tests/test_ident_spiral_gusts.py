"""The spiral read from a bank record flown in turbulence (lab.ident.modal.identify_spiral_in_gusts).

Synthetic records: the bank after the release is an exact Ornstein-Uhlenbeck process
(dx = λ x dt + σ dW, sampled at 10 Hz by its exact discretisation) plus 0.1° of white sensor noise,
released from 15°, 1 s of trim before a 1 s input, 90 s of free record: the estimator's own model,
so the truth is exact. Tolerances:

* coverage of the 95 % intervals over 200 seeded records: its binomial sd is 1.5 %; the interval
  comes from ~28 pairs of 3 s means with Student's t, so 0.90 <= coverage <= 0.99 (2.5 sd below
  0.94, what was measured at λ = -0.025: 0.94; an interval 25 % too narrow covers about 0.85);
* bias: |mean error| below 0.006 1/s (five times its standard error over 200 records, sd 0.017);
* the standard errors' calibration: the errors' spread in units of the claimed standard error
  between 0.8 and 1.25 (measured 1.05).

The JSBSim test flies the campaign's turbulence variant of the spiral (three times: a pulse, the
bank held at 15°, the release; alternating sides) on the c172p in light turbulence and compares
with the linearisation as flown.
"""
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from lab.errors import FlightConditionError, InsufficientDataError, SignalError
from lab.ident.modal import SPIRAL_GUST_INTERVAL_S, identify_spiral_in_gusts
from lab.records import FlightRecord
from lab.signals import HoldWindow, signal_from_dict

DT = 0.1
INPUT = {"channel": "aileron", "kind": "pulse", "amplitude": 0.05, "start_s": 1.0, "width_s": 1.0}


def ou_record(seed, lam=-0.025, sd_deg=5.0, phi0_deg=15.0, T=92.0, noise_deg=0.1, offset_rad=0.0, meta=True):
    """Trim (0) to 1 s, a ramp to phi0 over the input, then the OU process; sensor noise on top."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, T + 1e-9, DT)
    sigma = math.radians(sd_deg) * math.sqrt(2 * abs(lam))
    a = math.exp(lam * DT)
    q = sigma**2 * (a * a - 1) / (2 * lam)
    free = t > 2.0 + 1e-9
    x = np.clip(t - 1.0, 0.0, 1.0) * math.radians(phi0_deg)
    w = math.sqrt(q) * rng.standard_normal(int(free.sum()))
    x[free] = lfilter([1.0], [1.0, -a], w, zi=[a * x[~free][-1]])[0]
    y = x + offset_rad + math.radians(noise_deg) * rng.standard_normal(t.size)
    if not meta:
        return t, y
    return FlightRecord.from_arrays(t, meta={"inputs": [INPUT]}, phi_rad=y)


def test_intervals_cover_the_truth_and_errors_match_their_standard_errors():
    lam = -0.025
    err, z, hit = [], [], 0
    for seed in range(200):
        est = identify_spiral_in_gusts(ou_record(seed, lam))
        err.append(est.eigenvalue_1_s - lam)
        z.append(err[-1] / est.eigenvalue_se)
        hit += est.eigenvalue_ci95[0] <= lam <= est.eigenvalue_ci95[1]
    assert 0.90 <= hit / 200 <= 0.99, hit
    assert abs(np.mean(err)) < 0.006, np.mean(err)
    assert 0.8 <= np.std(z) <= 1.25, np.std(z)


def test_the_segment_the_trim_and_the_curves():
    rec = ou_record(3)
    est = identify_spiral_in_gusts(rec)
    d = est.diagnostics
    # the first interval after the input is left out; the pre-input trim is the equilibrium
    assert d["start_s"] == pytest.approx(2.0 + SPIRAL_GUST_INTERVAL_S)
    assert d["trim_window_s"] == [0.0, pytest.approx(0.9)]
    assert d["equilibrium_estimated"] is False
    assert d["n_pairs"] == int((92.0 - 5.0) // SPIRAL_GUST_INTERVAL_S) - 1
    assert est.time_constant_s == pytest.approx(-1.0 / est.eigenvalue_1_s)
    assert est.mode == "spiral" and "autoregression" in est.method
    # the curves are the interval means, their one-step predictions and the free decay
    ch = "phi_rad"
    assert est.t_s.size == est.y[ch].size == est.y_fit[ch].size == est.y_mode[ch].size == d["n_pairs"] + 1
    assert np.all(np.diff(est.t_s) == pytest.approx(SPIRAL_GUST_INTERVAL_S))
    a, ref = d["autoregression_coefficient"], d["trim_offset"][ch]
    assert np.isnan(est.y_fit[ch][0])
    assert est.y_fit[ch][1:] - ref == pytest.approx(a * (est.y[ch][:-1] - ref))
    assert est.y_mode[ch][0] == pytest.approx(est.y[ch][0] - ref)
    out = est.to_dict()["identified"]
    assert set(out) == {"eigenvalue_1_s", "eigenvalue_ci95", "method"}


def test_without_a_trim_window_the_equilibrium_is_estimated():
    """A (t, arrays) pair has no inputs: the whole record is the free response and φ_e is fitted
    (2° here). The intercept costs precision for a near-neutral spiral: the check is 3 standard
    errors of the estimate, and the equilibrium within 2°."""
    lam, off = -0.05, math.radians(2.0)
    t, y = ou_record(5, lam, offset_rad=off, meta=False)
    keep = t >= 2.0
    est = identify_spiral_in_gusts((t[keep], {"phi_rad": y[keep]}))
    assert est.diagnostics["equilibrium_estimated"] is True
    assert abs(est.eigenvalue_1_s - lam) < 3 * est.eigenvalue_se
    assert est.diagnostics["equilibrium"] == pytest.approx(off, abs=math.radians(2.0))


def test_records_it_cannot_read():
    with pytest.raises(InsufficientDataError, match="pairs"):
        identify_spiral_in_gusts(ou_record(1, T=30.0))           # 8 pairs of 3 s means
    t = np.arange(0.0, 92.0, DT)
    flat = FlightRecord.from_arrays(t, meta={"inputs": [INPUT]}, phi_rad=np.zeros_like(t))
    with pytest.raises(InsufficientDataError, match="does not move"):
        identify_spiral_in_gusts(flat)
    t2 = np.arange(0.0, 200.0, 2.0)
    with pytest.raises(InsufficientDataError, match="too coarse"):
        identify_spiral_in_gusts(FlightRecord.from_arrays(t2, meta={"inputs": [INPUT]}, phi_rad=0.01 * np.sin(t2)))
    with pytest.raises(ValueError, match="interval_s"):
        identify_spiral_in_gusts(ou_record(1), interval_s=0.0)


def test_hold_window_signal_round_trips_and_is_zero():
    w = HoldWindow(2.0, 10.0, "bank held at -15 deg")
    assert w.start_s == 2.0 and w.end_s == 10.0
    assert np.all(w(np.linspace(0, 20, 41)) == 0.0)
    assert signal_from_dict(w.describe()) == w
    assert w.delayed(1.0).end_s == 11.0
    with pytest.raises(SignalError):
        HoldWindow(5.0, 1.0)


def test_bank_hold_checks_its_schedule():
    from lab.flight.fly import BankHold

    with pytest.raises(FlightConditionError, match="released after it starts"):
        BankHold(((5.0, 5.0, -0.26),))
    with pytest.raises(FlightConditionError, match="in time"):
        BankHold(((5.0, 8.0, -0.26), (7.0, 9.0, 0.26)))
    with pytest.raises(FlightConditionError, match="schedule is a sequence"):
        BankHold((5.0, 8.0))
    h = BankHold(((1.0, 3.0, -0.26), (4.0, 5.0, 0.26)))
    st = {}
    cmds = [h.command(0.0, 0.0, 50.0, 0.5, st) for _ in range(12)]    # t = 0, 0.5, ... 5.5 s
    assert cmds[0] == cmds[1] == 0.0                                   # before the first hold
    assert cmds[2] == pytest.approx(0.5 * 0.26) and cmds[5] == pytest.approx(0.5 * 0.26)
    assert cmds[6] == cmds[7] == 0.0                                   # released
    assert cmds[8] == pytest.approx(-0.5 * 0.26) and cmds[9] == pytest.approx(-0.5 * 0.26)
    assert cmds[10] == cmds[11] == 0.0


def test_several_releases_are_read_together():
    """Three 60 s OU records after three inputs (alternating sides, 8 s holds between), each
    released from 15°: the pairs come from the three stretches without input (not across the
    holds), and the estimate's standard error is about 1/sqrt(3) of one release's (the check:
    below 0.75 of it)."""
    lam, T1 = -0.025, 60.0
    parts, meta_inputs, t_off = [], [], 0.0
    for k in range(3):
        t, y = ou_record(20 + k, lam, T=T1 + 2.0, phi0_deg=15.0 * (-1) ** k, meta=False)
        keep = t >= (0.0 if k == 0 else 1.0)        # the first keeps its trim second
        parts.append((t[keep] + t_off, y[keep]))
        meta_inputs.append({**INPUT, "start_s": 1.0 + t_off})
        meta_inputs.append({"channel": "aileron", "kind": "hold", "start_s": 2.0 + t_off, "end_s": 2.0 + t_off,
                            "description": "none"})
        t_off += T1 + 2.0
    t = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    t = np.round(t / DT) * DT
    t, first = np.unique(t, return_index=True)
    rec = FlightRecord.from_arrays(t, meta={"inputs": meta_inputs}, phi_rad=y[first])
    est = identify_spiral_in_gusts(rec)
    windows = est.diagnostics["free_windows_s"]
    assert len(windows) == 3 and "3 free responses" in est.method
    for k, (a, b) in enumerate(windows):
        assert a == pytest.approx(2.0 + k * (T1 + 2.0) + SPIRAL_GUST_INTERVAL_S)
        assert b <= 1.0 + (k + 1) * (T1 + 2.0) + 1e-9          # before the next input
    assert np.sum(np.isnan(est.y["phi_rad"])) == 2             # a gap between stretches in the curves
    one = identify_spiral_in_gusts(FlightRecord.from_arrays(*[parts[0][0]], meta={"inputs": [INPUT]},
                                                            phi_rad=parts[0][1]))
    assert est.eigenvalue_se < 0.75 * one.eigenvalue_se
    assert abs(est.eigenvalue_1_s - lam) < 3 * est.eigenvalue_se


@pytest.fixture(scope="module")
def c172p_turbulent_spiral():
    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.excite import manoeuvre
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition, trim
    from lab.modes.campaign import MODE_SIM_RATE_HZ, NOISE_LEVELS, RECORD_RATE_HZ, _fly

    ac = Aircraft.load("c172p")
    ac.set_sim_rate(MODE_SIM_RATE_HZ)
    cond = FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=100 * U.KT_TO_M_S)
    trim(ac, cond)
    truth = linearise(ac.fdm).mode_truth()["spiral"].eigenvalue.real
    man = manoeuvre("spiral", "light", turbulent=True)
    preset, turb = NOISE_LEVELS["light"]
    rec = _fly(ac, cond, man, RECORD_RATE_HZ["spiral"], preset, turb, np.random.SeedSequence(1000).spawn(10)[8])
    return rec, truth, man


def test_the_turbulence_variant_holds_the_bank_and_releases_it(c172p_turbulent_spiral):
    """Each pulse rolls in, the hold keeps the bank at 15° on the pulse's side (within 5° over its
    last 4 s: the gusts move it by several degrees in light turbulence) and releases it with the
    aileron back at trim (its mean after the release within 0.2° of the trim's; the sensor noise
    is 0.05°)."""
    rec, truth, man = c172p_turbulent_spiral
    t = rec.t_s
    phi = np.degrees(np.asarray(rec["phi_rad"]))
    ail = np.degrees(np.asarray(rec["aileron_rad"]))
    (hold,) = man.holds
    trim_ail = np.mean(ail[t < 0.9])
    for k, (start, release, target) in enumerate(hold.schedule):
        assert target == pytest.approx(math.radians(-15.0) * (-1) ** k)
        assert abs(np.mean(phi[(t > release - 4.0) & (t < release)]) - math.degrees(target)) < 5.0
        nxt = hold.schedule[k + 1][0] - 1.0 if k + 1 < len(hold.schedule) else t[-1]
        assert abs(np.mean(ail[(t > release + 1.0) & (t < nxt - 0.5)]) - trim_ail) < 0.2
        assert rec.meta["inputs"][2 * k + 1]["kind"] == "hold" and rec.meta["inputs"][2 * k + 1]["end_s"] == release
    assert man.input_end_s == hold.schedule[-1][1]


def test_the_pipeline_reads_a_turbulent_spiral_as_process_noise(c172p_turbulent_spiral):
    """identify_mode on the turbulent record takes this estimator for the modal method, over the
    three releases: this seed's error must be within three of its standard errors, and the
    standard error below 0.04 1/s, a third of the free-response fit's on the pulse alone (0.12,
    same seed). Measured 0.021 here (0.011 before the turbulence's axes were put along the
    heading, which made JSBSim's yaw gust follow the side gust the other way); over the
    campaign's seeds 1000-1009 0.013-0.035, errors −0.008 ± 0.022 1/s, all within their
    intervals."""
    from lab.ident.pipeline import identify_mode

    rec, truth, man = c172p_turbulent_spiral
    m = identify_mode(rec, "spiral", methods=["modal"])
    assert m.turbulent
    est = m.results["modal"]
    assert "autoregression" in est.method
    releases = [r for _, r, _ in man.holds[0].schedule]
    assert [a for a, _ in est.diagnostics["free_windows_s"]] == pytest.approx(
        [r + SPIRAL_GUST_INTERVAL_S for r in releases], abs=0.11)
    assert m.segment["windows_s"] == est.diagnostics["free_windows_s"]
    assert est.eigenvalue_se < 0.04
    assert abs(est.eigenvalue_1_s - truth) < 3 * est.eigenvalue_se
    # not in still air: the free-response fit stays
    m_calm = identify_mode(rec, "spiral", methods=["modal"], turbulent=False)
    assert "pencil" in m_calm.results["modal"].method


def test_start_and_end_choose_the_free_response():
    """start_s gives one free response from there (no settling interval); end_s alone cuts the
    record's stretches without input."""
    rec = ou_record(4)
    est = identify_spiral_in_gusts(rec, start_s=30.0)
    assert est.diagnostics["free_windows_s"][0][0] == pytest.approx(30.0)
    est = identify_spiral_in_gusts(rec, end_s=60.0)
    (a, b), = est.diagnostics["free_windows_s"]
    assert a == pytest.approx(2.0 + SPIRAL_GUST_INTERVAL_S) and b <= 60.0


def test_an_end_before_any_free_response_is_one_clear_error():
    rec = ou_record(4)
    with pytest.raises(InsufficientDataError, match="end_s = 1 s comes before the record's first stretch"):
        identify_spiral_in_gusts(rec, end_s=1.0)


def forced_record(seed, lam=-0.025, tau_s=1.0, sd_rad_s=0.03, sd_deg=1.0, T=92.0):
    """The OU record's bank, plus a measured roll-rate disturbance d (Gauss-Markov, lag tau_s)
    integrated into it (x' = λ x + d + noise): what a roll gust the instrumentation resolved does."""
    t, y = ou_record(seed, lam, sd_deg=sd_deg, T=T, meta=False)
    rng = np.random.default_rng(10_000 + seed)
    rho = math.exp(-DT / tau_s)
    d = lfilter([math.sqrt(1 - rho * rho) * sd_rad_s], [1.0, -rho], rng.standard_normal(t.size))
    a = math.exp(lam * DT)
    forced = lfilter([(a - 1) / lam], [1.0, -a], np.where(t > 2.0 + 1e-9, d, 0.0))    # exact for d held per step
    return FlightRecord.from_arrays(t, meta={"inputs": [INPUT]}, phi_rad=y + forced, p_dist_rad_s=d)


def test_a_measured_disturbance_takes_its_part_out_of_the_innovations():
    """Over 100 seeded records whose wander is mostly a measured disturbance, regressing its interval
    means removes most of the error: the spread falls below 0.6 of the plain estimator's (measured
    0.37), the bias stays under 0.004 1/s (four standard errors of the mean: sd about 0.009 / 10) and
    the intervals still cover (>= 0.88 of 100: the binomial sd is 2.2 %); the coefficient is about
    the interval (a rate integrated over Δ = 3 s), within 0.5-1.5 of it on average."""
    lam = -0.025
    plain, forced, hit, coef = [], [], 0, []
    for seed in range(100):
        rec = forced_record(seed, lam)
        plain.append(identify_spiral_in_gusts(rec).eigenvalue_1_s - lam)
        est = identify_spiral_in_gusts(rec, disturbances=["p_dist_rad_s"])
        forced.append(est.eigenvalue_1_s - lam)
        hit += est.eigenvalue_ci95[0] <= lam <= est.eigenvalue_ci95[1]
        coef.append(est.diagnostics["disturbances"]["p_dist_rad_s"]["coefficient"])
    assert np.std(forced) < 0.6 * np.std(plain), (np.std(forced), np.std(plain))
    assert abs(np.mean(forced)) < 0.004, np.mean(forced)
    assert hit >= 88, hit
    assert 0.5 * SPIRAL_GUST_INTERVAL_S <= np.mean(coef) <= 1.5 * SPIRAL_GUST_INTERVAL_S, np.mean(coef)
    assert "measured disturbance p_dist_rad_s" in est.method


def test_a_disturbance_channel_must_be_there_and_distinct():
    from lab.errors import MissingChannelsError

    rec = forced_record(0)
    with pytest.raises(MissingChannelsError, match="r_gust_rad_s"):
        identify_spiral_in_gusts(rec, disturbances=["r_gust_rad_s"])
    with pytest.raises(ValueError, match="distinct"):
        identify_spiral_in_gusts(rec, disturbances=["phi_rad"])
