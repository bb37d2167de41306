"""Fixed-b critical values of the lag-window intervals (lab.ident.fixed_b)."""
import math

import numpy as np
import pytest

from lab.errors import InsufficientDataError, SettingsError
from lab.ident.fixed_b import B_MAX, critical_value


def _abs_t(rng, T: int, w: np.ndarray, chunks: int = 10, chunk: int = 4000) -> np.ndarray:
    """|t| of the sample mean of T white samples, the long-run variance γ̂_0 + 2 Σ_l w_l γ̂_l from
    the demeaned samples (lags 1..len(w)); inf where it is not positive. chunks × chunk repeats."""
    L = len(w)
    nfft = 1 << int(math.ceil(math.log2(2 * T)))
    ts = []
    for _ in range(chunks):
        e = rng.standard_normal((chunk, T))
        m = e.mean(axis=1)
        F = np.fft.rfft(e - m[:, None], nfft, axis=1)
        g = np.fft.irfft(np.abs(F) ** 2, nfft, axis=1)[:, :L + 1] / T
        om = g[:, 0] + 2 * (w * g[:, 1:]).sum(axis=1)
        ts.append(np.where(om > 0, np.abs(math.sqrt(T) * m) / np.sqrt(np.abs(om)), np.inf))
    return np.concatenate(ts)


def test_bartlett_table_matches_kiefer_vogelsang():
    """The simulated Bartlett table against Kiefer & Vogelsang's (2005) published fit of the 97.5 %
    quantile, 1.9600 + 2.9694 b + 0.4160 b² − 0.5324 b³ with their b = M/T = (L+1)/N.

    Tolerance 2.5 %: the table's own simulation error is 0.3 % (200 000 repeats), the published
    polynomial is a fit over b up to 1 of their simulation; the two agree to 1.0-1.8 % at b ≤ 0.3
    (the table lower). The t_ν approximation it replaces is 4-6 % below at b = 0.1-0.3, so a
    table of the wrong statistic fails.
    """
    N = 4000
    for L in (40, 100, 200, 400, 800, 1000):
        b_kv = (L + 1) / N
        kv = 1.96 + 2.9694 * b_kv + 0.4160 * b_kv ** 2 - 0.5324 * b_kv ** 3
        assert critical_value(L / N) == pytest.approx(kv, rel=0.025), L


def test_limits_and_shape():
    assert critical_value(0.0) == pytest.approx(1.959964, abs=1e-6)
    assert critical_value(0.0, 0.9) == pytest.approx(1.644854, abs=1e-6)
    grid = np.linspace(0.0, B_MAX, 40)
    for taper in ("bartlett", "none"):
        v = [critical_value(b, 0.95, taper) for b in grid]
        assert all(b >= a for a, b in zip(v, v[1:])), taper          # wider with the window
    assert critical_value(0.1, 0.9) < critical_value(0.1, 0.95) < critical_value(0.1, 0.99)
    # the truncation is not positive definite: past b ≈ 0.12 no finite 95 % value
    assert math.isinf(critical_value(0.2, 0.95, "none"))
    assert critical_value(0.05, 0.95, "none") > critical_value(0.05, 0.95, "bartlett")


def test_bad_requests_are_refused():
    """Typed errors (both ``ValueError``s): a window too long for the record is the record's
    shortfall, a level or taper outside the table a setting's."""
    with pytest.raises(InsufficientDataError, match="outside the fixed-b table"):
        critical_value(0.5)
    with pytest.raises(SettingsError, match="levels"):
        critical_value(0.1, 0.9999)
    with pytest.raises(SettingsError, match="no fixed-b table"):
        critical_value(0.1, 0.95, "parzen")


def test_truncated_table_against_an_independent_simulation():
    """A fresh simulation (another seed and length, 40 000 repeats) of the truncated window's |t|
    quantile at b = 0.05. Tolerance 0.06: the quantile's standard error at this many repeats is
    about 0.015 (density of |t| near 0.08 at 2.44), and a finite length of 500 against the table's
    4000 moves it by less than 0.02 (measured at 500, 1000, 4000)."""
    T, L = 500, 25
    q = float(np.quantile(_abs_t(np.random.default_rng(7), T, np.ones(L)), 0.95))
    assert critical_value(L / T, 0.95, "none") == pytest.approx(q, abs=0.06)


def test_off_grid_values_against_a_direct_simulation():
    """Between grid points and levels the table is interpolated (linear in b; the ratio to z linear
    in z). A direct simulation of the Bartlett statistic at b = 0.1613 (off the 0.0025 grid) and at
    the levels 0.93 and 0.985 (between tabulated ones): T 1000, 40 000 repeats. Tolerance 2 %: the
    simulated quantiles' standard error is about 0.6 % (0.93) to 1 % (0.985), the interpolation's
    error under 1 % (measured against 100 000 repeats), and a finite T of 1000 moves them by
    under 0.5 %."""
    T = 1000
    L = 161
    t = _abs_t(np.random.default_rng(11), T, 1.0 - np.arange(1, L + 1) / (L + 1.0))
    for level in (0.93, 0.985):
        assert critical_value(L / T, level) == pytest.approx(float(np.quantile(t, level)), rel=0.02), level


def test_equation_error_intervals_use_the_fixed_b_value():
    """The wiring: the result reports b = L/N and the critical value of its window, and a mode's
    interval is its draws' percentile interval widened about their median by exactly c/z."""
    from scipy.stats import norm

    from lab.ident import equation_error
    from lab.ident.equation_error import COVARIANCE_TAPER, modes_with_intervals
    from lab.linear import from_matrices

    from test_ident_equation_error import LON_INPUT, LON_NOISE, book_model, fly

    res = equation_error(fly(book_model("f104_sea_level_longitudinal.toml"), LON_INPUT, noise=LON_NOISE, seed=4),
                         n_samples=200, seed=4)
    st = res.settings
    b = st["covariance_lags"] / st["samples_used"]
    assert st["covariance_bandwidth_fraction"] == pytest.approx(b)
    assert st["critical_value"] == pytest.approx(critical_value(b, st["confidence"], COVARIANCE_TAPER))
    assert st["critical_value"] > norm.ppf(0.975)
    # the widening itself, on draws of a first-order model
    model = from_matrices(np.array([[-2.0]]), np.array([[1.0]]), states=["p"], inputs=["xi"], axes="lateral")
    A_s = (-2.0 + 0.1 * np.random.default_rng(3).standard_normal(20000))[:, None, None]
    plain = modes_with_intervals(model, A_s)[0].real_ci_1_s
    c = 2.5
    wide = modes_with_intervals(model, A_s, critical_value=c, dof=5.0)[0].real_ci_1_s     # c overrides dof
    k = c / norm.ppf(0.975)
    med = float(np.median(A_s[:, 0, 0]))
    assert wide[0] == pytest.approx(med - k * (med - plain[0]), rel=1e-12)
    assert wide[1] == pytest.approx(med + k * (plain[1] - med), rel=1e-12)
