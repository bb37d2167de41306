"""Fixed-b critical values for intervals on a lag-window (coloured-residual) covariance.

Equation error, instrumental variables and output error estimate the covariance of their
parameters from the record they fit: the middle of the sandwich is a lag-window estimate of the
scores' long-run variance, ``Ω̂ = Σ_{|l|≤L} w_l γ̂_l``. An interval built on it is neither normal
nor the Student-t of the window's spectral degrees of freedom
(:func:`lab.ident.equation_error.lag_window_dof`): the residuals are fitted, so the far lags of
their autocovariance are biased low, by an amount that grows with the bandwidth, and the
t approximation leaves that out. With the bandwidth a fraction ``b = L/N`` of the record, the
t statistic's limit depends on the lag window and ``b`` alone (Kiefer & Vogelsang 2005: "fixed-b"
asymptotics; for a regression with the scores' own autocovariance, the same as for a sample
mean), and its quantiles are the critical values an interval needs. Measured on the Bartlett
window at ``b`` = 0.1 and 95 %: 2.23, against 2.13 from t_ν and 1.96 from the normal.

The lab's middle matrix is Morelli & Klein's factored form (the residuals' correlation averaged
over the record, times the regressors' lag products), for which the statistic also depends on how
slowly the regressors vary; the table is the Newey-West form's, and an approximation for it:
within 4-5 % for regressors as slow as an aircraft's states at 10-60 Hz, wide for white ones
(``benchmarks/fixed_b_tables.py --check-factored``). The seed studies in
:mod:`lab.ident.equation_error` are what the lab's use of it rests on.

The quantiles are tabulated by simulation in :mod:`lab.ident._fixed_b_tables` (written by
``benchmarks/fixed_b_tables.py``: the sample mean of 4000 white samples, 200 000 repeats) for the
Bartlett window the lab uses, ``"bartlett"`` (``w_l = 1 − l/(L+1)``), and the plain truncation
``"none"`` (``w_l = 1``), and checked against Kiefer & Vogelsang's published Bartlett polynomial in
the tests. For the truncation the estimate is not positive definite: past ``b ≈ 0.12`` more than
5 % of its estimates are not positive, and the 95 % critical value is infinite (an interval cannot
be had from it; use the Bartlett window).

Kiefer, N. M., Vogelsang, T. J. (2005), "A new asymptotic theory for heteroskedasticity-
autocorrelation robust tests", Econometric Theory 21, 1130-1164.
"""
from __future__ import annotations

import math

import numpy as np

from lab.errors import InsufficientDataError, SettingsError
from lab.ident import _fixed_b_tables as _T

__all__ = ["critical_value", "bandwidth_fraction", "B_MAX"]

#: the largest tabulated bandwidth fraction b = L/N [-]
B_MAX = float(_T.B_GRID[-1])

_B = np.array((0.0,) + tuple(_T.B_GRID))
_LEVELS = np.array(_T.LEVELS)


def _z(level: float) -> float:
    from scipy.stats import norm

    return float(norm.ppf(0.5 * (1.0 + level)))


_Z_LEVELS = np.array([_z(c) for c in _T.LEVELS])
#: per window: the critical value over the normal one, rows b (0 first), columns LEVELS
_RATIO = {tp: np.vstack([np.ones(len(_T.LEVELS)), np.asarray(q, float) / _Z_LEVELS[None, :]])
          for tp, q in _T.QUANTILES.items()}


def bandwidth_fraction(n_samples: int, max_lag: int) -> float:
    """``b = L/N``: the lag window's bandwidth over the record's length [-]."""
    return float(max_lag) / float(max(int(n_samples), 1))


def critical_value(b: float, confidence: float = 0.95, taper: str = "bartlett") -> float:
    """Two-sided critical value at ``confidence`` of a t statistic on a lag-window variance of
    bandwidth fraction ``b = L/N`` with the lag weights ``taper`` ({"bartlett", "none"}).

    Linear in ``b`` between the tabulated points; between the tabulated levels (0.1-0.999) the
    ratio to the normal quantile is linear in the normal quantile. ``b`` = 0 gives the normal
    quantile. Outside the table raises :class:`~lab.errors.InsufficientDataError` for ``b`` above
    :data:`B_MAX` (a window longer than the record supports) and :class:`~lab.errors.SettingsError`
    for a level outside 0.1-0.999 or an unknown taper (both are ``ValueError``); ``inf`` where the
    window gives no finite critical value (the truncation past ``b ≈ 0.12`` at 95 %).
    """
    if taper not in _RATIO:
        raise SettingsError(f"no fixed-b table for the lag window {taper!r}: known are {sorted(_RATIO)}")
    b = float(b)
    if not (0.0 <= b <= B_MAX + 1e-12):
        raise InsufficientDataError(f"bandwidth fraction b = L/N = {b:.4g} is outside the fixed-b table (0 to {B_MAX:g}); "
                                    f"a lag window of more than {B_MAX:g} of the record: use a longer record or a shorter window")
    conf = float(confidence)
    if not (_LEVELS[0] - 1e-12 <= conf <= _LEVELS[-1] + 1e-12):
        raise SettingsError(f"confidence {conf:g} is outside the fixed-b table's levels "
                            f"({_LEVELS[0]:g} to {_LEVELS[-1]:g})")
    R = _RATIO[taper]
    col = np.array([_lin(b, _B, R[:, j]) for j in range(R.shape[1])])    # along b, every level
    z = _z(conf)
    return _lin(z, _Z_LEVELS, col) * z                                   # along the normal quantile


def _lin(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """Linear interpolation of ``ys`` at ``x`` (``xs`` increasing, ``x`` within them); inf when
    either neighbour is."""
    j = int(np.clip(np.searchsorted(xs, x), 1, len(xs) - 1))
    y0, y1 = float(ys[j - 1]), float(ys[j])
    if not (math.isfinite(y0) and math.isfinite(y1)):
        return math.inf
    w = min(max((x - xs[j - 1]) / (xs[j] - xs[j - 1]), 0.0), 1.0)
    return (1.0 - w) * y0 + w * y1
