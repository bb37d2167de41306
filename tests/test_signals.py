"""Input signals: shapes, spectra, composition, descriptions and command-line specs."""
import json

import numpy as np
import pytest

from lab.errors import SignalError
from lab.signals import (
    INPUT_CHANNELS, Doublet, Multisine, Multistep3211, Pulse, ScaledSignal, Signal, Step, SumSignal, Sweep, Zero,
    parse_input_spec, signal_from_dict,
)
from lab.units import DEG_TO_RAD

# Piecewise-constant signals are evaluated with exact comparisons: they only ever return
# 0, +a or -a, so any tolerance would hide an off-by-one-block error.


def test_call_keeps_shape_and_scalar():
    s = Doublet(0.1, 1.0, 0.5)
    assert isinstance(s(1.2), float)
    t = np.linspace(0, 3, 12).reshape(3, 4)
    assert s(t).shape == (3, 4) and s(t).dtype == float


def test_step():
    s = Step(0.2, start_s=1.0)
    assert s(np.array([0.0, 0.999, 1.0, 5.0, 1e6])).tolist() == [0.0, 0.0, 0.2, 0.2, 0.2]
    assert (s.start_s, s.end_s) == (1.0, 1.0)


def test_pulse_half_open():
    s = Pulse(-0.05, 2.0, 0.5)
    assert s(np.array([1.99, 2.0, 2.49, 2.5, 3.0])).tolist() == [0.0, -0.05, -0.05, 0.0, 0.0]
    assert s.end_s == 2.5


def test_doublet_shape_and_zero_integral():
    s = Doublet(0.1, 1.0, 0.5)
    assert s(np.array([0.9, 1.0, 1.25, 1.5, 1.75, 2.0, 3.0])).tolist() == [0, 0.1, 0.1, -0.1, -0.1, 0, 0]
    assert (s.start_s, s.end_s) == (1.0, 2.0)
    # midpoint rule on a grid aligned with the block edges integrates a piecewise constant
    # exactly; only the summation rounding (~1e-16 per term) remains
    dt = 1e-3
    t = np.arange(0, 3, dt) + dt / 2
    assert abs(np.sum(s(t)) * dt) < 1e-12


def test_3211_blocks():
    a, u = 0.03, 0.5
    s = Multistep3211(a, 1.0, u)
    mids = 1.0 + u * np.array([0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5])
    assert s(mids).tolist() == [a, a, a, -a, -a, a, -a]
    assert s.end_s == 1.0 + 7 * u
    assert s(np.array([0.99, 4.5, 10.0])).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("law", ["linear", "log"])
def test_sweep_instantaneous_frequency(law):
    s = Sweep(1.0, 0.2, 2.0, 20.0, start_s=1.0, kind=law)
    dt = 1e-4
    t = np.arange(1.0, 21.0, dt)
    y = s(t)
    # upward and downward zero crossings, located by linear interpolation between samples
    i = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    tz = t[i] - y[i] * dt / (y[i + 1] - y[i])
    f_est = 0.5 / np.diff(tz)                  # half a period between successive crossings
    t_mid = 0.5 * (tz[1:] + tz[:-1])
    f_true = s.instantaneous_frequency_hz(t_mid)
    # 0.2 %: the half-period average of f differs from f at the midpoint by O((df/dt * T/2)^2 / f),
    # < 0.05 % here for the log sweep (zero for linear), plus the interpolated-crossing error
    # O(dt^2 f^2) ~ 1e-7; 0.2 % still catches a phase law off by a factor (e.g. a missing 1/2)
    np.testing.assert_allclose(f_est, f_true, rtol=2e-3)
    assert s.instantaneous_frequency_hz(1.0) == pytest.approx(0.2, rel=1e-12)
    assert s.instantaneous_frequency_hz(21.0) == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize("law", ["linear", "log"])
def test_sweep_spectrum_covers_band(law):
    f0, f1 = 0.2, 2.0
    s = Sweep(1.0, f0, f1, 40.0, kind=law, taper_s=2.0)
    fs = 50.0
    t = np.arange(0, 40.0, 1 / fs)
    spec = np.abs(np.fft.rfft(s(t), 8 * t.size)) ** 2
    f = np.fft.rfftfreq(8 * t.size, 1 / fs)
    in_band = (f >= f0) & (f <= f1)
    # a chirp's energy lies in its band up to spectral leakage at the ends, a few % at most
    # with the taper; 95 % is well clear of a sweep that stops short or overshoots the band
    assert spec[in_band].sum() / spec.sum() > 0.95
    # ... and spread over the whole band: the sweep spends equal time in each tenth of the band,
    # linear tenths for a linear law, geometric tenths for a log law, so each holds ~10 % of the
    # energy (a little more, as the tapers lower the total). The interior tenths must hold
    # 8-14 % each (measured 10.6-12.1 %: the bounds catch a skipped or doubled part of the band).
    # The two end tenths are shaped by the 2 s tapers (half of their 4 s at a mean power of 3/8)
    # and lose about half their bandwidth's leakage out of band: measured 4-7 %, require 3 %
    edges = np.linspace(f0, f1, 11) if law == "linear" else np.geomspace(f0, f1, 11)
    shares = np.array([spec[(f >= a) & (f < b)].sum() for a, b in zip(edges[:-1], edges[1:])]) / spec.sum()
    assert np.all((shares[1:-1] > 0.08) & (shares[1:-1] < 0.14))
    assert shares[0] > 0.03 and shares[-1] > 0.03


def test_sweep_zero_outside_and_continuous_start():
    s = Sweep(0.1, 0.5, 1.0, 10.0, start_s=2.0, taper_s=1.0)
    assert s(np.array([0.0, 1.999, 12.001, 50.0])).tolist() == [0.0, 0.0, 0.0, 0.0]
    assert s(2.0) == 0.0
    # taper: near the ends the envelope rises from zero; 1e-6 is well above rounding (1e-17)
    assert abs(s(2.001)) < 1e-6 and abs(s(11.9999)) < 1e-6
    with pytest.raises(SignalError, match="taper_s"):
        Sweep(1.0, 0.1, 1.0, 10.0, taper_s=6.0)
    with pytest.raises(SignalError, match="linear' or 'log"):
        Sweep(1.0, 0.1, 1.0, 10.0, kind="cubic")


def _one_period(ms: Multisine, n: int) -> np.ndarray:
    return ms(ms.start_s + np.arange(n) * ms.duration_s / n)


@pytest.mark.parametrize("phases", ["schroeder", "min_peak_factor"])
def test_multisine_spectrum_period_peak(phases):
    T = 20.0
    ms = Multisine.band(0.05, 0.1, 1.5, T, start_s=1.0, phases=phases)
    k = np.rint(np.array(ms.frequencies_hz) * T).astype(int)
    assert k.tolist() == list(range(2, 31))          # every harmonic of 0.05 Hz in [0.1, 1.5] Hz
    n = 4096
    X = np.abs(np.fft.rfft(_one_period(ms, n))) / (n / 2)
    # energy only at the chosen harmonics: everything else is FFT rounding, ~1e-16 of the
    # component amplitude; 1e-10 leaves room while failing on any leakage or stray harmonic
    others = np.ones(X.size, bool)
    others[k] = False
    assert X[others].max() < 1e-10 * ms.component_amplitude
    np.testing.assert_allclose(X[k], ms.component_amplitude, rtol=1e-9)   # equal amplitudes, same rounding
    # periodic over the duration (exactly, up to the cosine rounding ~1e-16)
    tt = np.linspace(0, 7.3, 50)
    np.testing.assert_allclose(ms.periodic(tt + T), ms.periodic(tt), atol=1e-13)
    # peak = amplitude: a dense grid (40 000 points, ~1300 per period of the top harmonic) can
    # only undershoot the true peak, by at most ~(pi f dt)^2/2 * peak ~ 3e-6 relative
    y = ms(np.linspace(1.0, 1.0 + T, 40001))
    assert np.abs(y).max() <= 0.05 * (1 + 1e-12)
    assert np.abs(y).max() >= 0.05 * (1 - 1e-5)
    assert abs(ms(1.0)) < 1e-12                        # starts at a zero crossing: no jump
    assert ms(0.999) == 0.0 and ms(21.001) == 0.0


def test_multisine_min_peak_factor_beats_schroeder():
    kw = dict(amplitude=1.0, f_min_hz=0.1, f_max_hz=1.5, duration_s=20.0)
    schroeder = Multisine.band(**kw, phases="schroeder")
    optimised = Multisine.band(**kw, phases="min_peak_factor")
    assert optimised.relative_peak_factor < schroeder.relative_peak_factor
    # Schroeder's phases give ~1.35 for 29 flat components; the clipping iteration is known to
    # reach ~1.0-1.1 (Morelli & Klein ch. 9): demand a clear gain, not just a rounding one
    assert optimised.relative_peak_factor < 0.9 * schroeder.relative_peak_factor
    single = Multisine(1.0, [0.5], 10.0)
    assert single.relative_peak_factor == pytest.approx(1.0, rel=1e-9)   # a single sinusoid: exactly 1


def test_multisine_checks_harmonics():
    with pytest.raises(SignalError, match="whole multiple of 1/duration_s = 0.05 Hz"):
        Multisine(1.0, [0.1, 0.125], 20.0)
    with pytest.raises(SignalError, match="no harmonic"):
        Multisine.band(1.0, 0.11, 0.12, 10.0)
    with pytest.raises(SignalError, match="phases must be one of"):
        Multisine(1.0, [0.1], 20.0, phases="flat")


def test_multisine_given_phases_and_seed():
    ms = Multisine(2.0, [0.1, 0.2, 0.3], 10.0, phases=[0.0, 1.0, 2.0])
    np.testing.assert_array_equal(ms.phases_rad, [0.0, 1.0, 2.0])
    a = Multisine(1.0, [0.1, 0.2, 0.3], 10.0, phases="random", seed=1)
    b = Multisine(1.0, [0.1, 0.2, 0.3], 10.0, phases="random", seed=1)
    c = Multisine(1.0, [0.1, 0.2, 0.3], 10.0, phases="random", seed=2)
    np.testing.assert_array_equal(a.phases_rad, b.phases_rad)
    assert not np.allclose(a.phases_rad, c.phases_rad)


def test_sum_scale_negate_delay():
    a, b = Step(1.0, 1.0), Doublet(0.5, 2.0, 1.0)
    t = np.linspace(0, 6, 601)
    total = a + b
    assert isinstance(total, SumSignal)
    np.testing.assert_array_equal(total(t), a(t) + b(t))
    np.testing.assert_array_equal((3.0 * b)(t), 3.0 * b(t))
    np.testing.assert_array_equal((b * 3.0)(t), 3.0 * b(t))
    np.testing.assert_array_equal((-b)(t), -b(t))
    np.testing.assert_array_equal((a - b)(t), a(t) - b(t))
    assert (total.start_s, total.end_s) == (1.0, 4.0)
    d = total.delayed(1.5)
    # shifted evaluation times are not exact binary fractions: 1e-12 s on the grid, well below the 0.01 s spacing
    np.testing.assert_array_equal(d(t + 1.5), total(t))
    assert (d.start_s, d.end_s) == (2.5, 5.5)
    assert (2.0 * (3.0 * b)).gain == 6.0 and isinstance(2.0 * (3.0 * b), ScaledSignal)
    assert sum([a, b]) == a + b
    assert (Zero() + a) == SumSignal((a,))
    assert Zero()(t).tolist() == [0.0] * t.size


def test_signals_are_immutable_and_hashable():
    s = Doublet(0.1, 1.0, 0.5)
    with pytest.raises(AttributeError):
        s.amplitude = 0.2
    assert hash(s) == hash(Doublet(0.1, 1.0, 0.5))


@pytest.mark.parametrize("signal", [
    Zero(), Step(0.1, 2.0), Pulse(0.1, 1.0, 0.3), Doublet(-0.02, 1.0, 0.7), Multistep3211(0.05, 0.5, 0.4),
    Sweep(0.02, 0.1, 2.0, 20.0, start_s=1.0, kind="log", taper_s=1.5),
    Multisine.band(0.03, 0.1, 1.0, 10.0, start_s=1.0, phases="min_peak_factor", seed=3),
    Multisine(0.03, [0.1, 0.3], 10.0, phases=[0.5, 1.5]),
    Step(0.1) + 2.0 * Doublet(0.1, 3.0, 1.0).delayed(0.5) - Pulse(0.2, 1.0, 1.0),
])
def test_describe_round_trip(signal):
    d = json.loads(json.dumps(signal.describe()))
    rebuilt = signal_from_dict(d)
    assert rebuilt == signal
    t = np.linspace(-1, 25, 2001)
    np.testing.assert_array_equal(rebuilt(t), signal(t))      # same floats in, same arithmetic: exact


def test_signal_from_dict_errors():
    with pytest.raises(SignalError, match="known kinds: .*doublet"):
        signal_from_dict({"kind": "wobble"})
    with pytest.raises(SignalError, match="it takes: amplitude, start_s, width_s"):
        signal_from_dict({"kind": "doublet", "amplitude": 1.0})


# ---- command-line specs ------------------------------------------------------------------

def test_parse_doublet_deg():
    ch, s = parse_input_spec("doublet:elevator:amplitude_deg=2,width_s=1")
    assert ch == "elevator"
    assert s == Doublet(2 * DEG_TO_RAD, 1.0, 1.0)      # start_s defaults to 1 s


def test_parse_step_throttle_fraction():
    assert parse_input_spec("step:throttle:amplitude=0.1,start_s=2") == ("throttle", Step(0.1, 2.0))


def test_parse_3211_and_rad():
    ch, s = parse_input_spec("3211:rudder:amplitude_deg=3,unit_width_s=0.5,start_s=1")
    assert (ch, s) == ("rudder", Multistep3211(3 * DEG_TO_RAD, 1.0, 0.5))
    assert parse_input_spec("pulse:aileron:amplitude_rad=0.01")[1] == Pulse(0.01, 1.0, 1.0)
    assert parse_input_spec(" doublet : tab : amplitude=0.02 ")[1] == Doublet(0.02, 1.0, 1.0)


def test_parse_sweep_log():
    ch, s = parse_input_spec("sweep:elevator:amplitude_deg=1,f_start_hz=0.1,f_end_hz=2,duration_s=20,kind=log")
    assert s == Sweep(DEG_TO_RAD, 0.1, 2.0, 20.0, start_s=1.0, kind="log")


def test_parse_multisine_band():
    ch, s = parse_input_spec("multisine:aileron:amplitude_deg=2,f_min_hz=0.1,f_max_hz=1.5,duration_s=20")
    assert ch == "aileron" and isinstance(s, Multisine)
    assert s.amplitude == pytest.approx(2 * DEG_TO_RAD, rel=1e-15)
    assert s.frequencies_hz[0] == pytest.approx(0.1) and s.frequencies_hz[-1] == pytest.approx(1.5)
    assert s.start_s == 1.0 and s.phases == "min_peak_factor"
    _, s2 = parse_input_spec("multisine:rudder:amplitude=0.01,frequencies_hz=0.1;0.2;0.35,duration_s=20,phases=schroeder")
    assert s2.frequencies_hz == (0.1, 0.2, 0.35)


@pytest.mark.parametrize("spec, message", [
    ("wiggle:elevator:amplitude=1", "unknown signal kind 'wiggle'.*valid kinds: step, pulse, doublet, 3211, sweep, multisine"),
    ("doublet:canard:amplitude=1", "unknown input channel 'canard'.*valid channels: elevator, aileron, rudder, throttle, tab"),
    ("doublet:elevator:amplitude=1,widht_s=1", "unknown key 'widht_s'.*valid keys: amplitude, amplitude_rad, amplitude_deg, start_s, width_s"),
    ("doublet:elevator:width_s=1", "exactly one amplitude key"),
    ("doublet:elevator:amplitude=1,amplitude_deg=2", "exactly one amplitude key"),
    ("step:throttle:amplitude_deg=2", "throttle amplitude is a fraction"),
    ("doublet:elevator:amplitude=abc", "not a number"),
    ("doublet:elevator:amplitude", "not key=value"),
    ("doublet", "must look like kind:channel"),
    ("doublet:elevator:amplitude=0.1,width_s=-1", "width_s must be > 0"),
    ("sweep:elevator:amplitude=0.1,kind=cubic", "'linear' or 'log'"),
    ("multisine:elevator:amplitude=0.1,f_min_hz=0.11,f_max_hz=0.12,duration_s=10", "no harmonic"),
    # a surface moved by more than 0.8 rad (46 deg) is a unit slip; a bare amplitude is radians
    ("doublet:elevator:amplitude=2", r"beyond any control surface's travel.*did you mean amplitude_deg=2"),
    ("doublet:rudder:amplitude_deg=60", r"1.0472 rad \(60 deg\).*beyond any control surface's travel"),
    ("step:throttle:amplitude=1.5", r"more than its full travel"),
])
def test_parse_errors(spec, message):
    with pytest.raises(SignalError, match=message):
        parse_input_spec(spec)


def test_channels_vocabulary():
    assert INPUT_CHANNELS == ("elevator", "aileron", "rudder", "throttle", "tab")
    assert all(isinstance(parse_input_spec(f"step:{c}:amplitude=0.1")[1], Signal) for c in INPUT_CHANNELS)


def test_malformed_signal_arguments_give_signal_errors():
    from lab.signals import Multisine, ScaledSignal, signal_from_dict
    with pytest.raises(SignalError, match="frequencies_hz"):
        Multisine(1.0, ["a"], 10.0)
    with pytest.raises(SignalError, match="seed"):
        Multisine(1.0, [0.1], 10.0, seed="x")
    with pytest.raises(SignalError, match="terms"):
        signal_from_dict({"kind": "sum", "terms": 5})
    with pytest.raises(SignalError, match="scales a Signal"):
        ScaledSignal(3, 2.0)
