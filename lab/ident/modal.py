"""Modal identification from a free response: damped complex exponentials fitted to a record.

After the input of a test point ends, the aircraft's response is (small perturbations, Cook 5.32)
a sum of its modes,

    y_c(τ) = Σ_k e^{σ_k τ} (a_ck cos ω_k τ + b_ck sin ω_k τ) + Σ_r a_cr e^{λ_r τ} + c_c + d_c τ,

τ = t − t_0 the time since the start of the segment, the same roots in every channel c and the
amplitudes per channel. Each pair λ = σ ± jω gives ω_n = |λ|, ζ = −σ/|λ|, ω_d = ω; each real
root a time constant T = −1/λ (flight-test-theory.md §4-5). ``c + d τ`` is a trim offset and
drift fitted with the modes (never subtracted blindly), so a pre-input window that misjudges the
trim, a step input's new steady state or a slow drift do not bias the roots.

The method (:func:`identify_modal`):

1. **Segment.** From the end of the recorded input (``meta["inputs"]``, rebuilt with
   :func:`lab.signals.signal_from_dict`; or ``start_s``) to the end of the record (or ``end_s``).
   The mean of the pre-input window, when the record has one, is removed as the trim offset.
2. **Initial roots: matrix pencil** (Hua & Sarkar 1990), all channels at once: one Hankel matrix
   per channel (pencil parameter L = N/3, at most :data:`MAX_PENCIL`), each projected onto the
   orthogonal complement of the polynomial ``[1, τ]`` (which removes the offset and trend
   exactly, since they only enter the Hankel's column space), stacked, SVD; the roots of order m
   are the eigenvalues of ``V_1⁺ V_2`` from the first m right singular vectors. Channels are
   scaled to equal rms (later to equal residual rms).
3. **Refinement: separable nonlinear least squares** (variable projection, Golub & Pereyra 1973):
   :func:`scipy.optimize.least_squares` over the roots only, the amplitudes, offsets and trends
   solved linearly inside; on the recorded sample times (which need not be uniform).
4. **Order** m (number of real exponentials; a pair counts 2), unless given: the order in
   1..``max_order`` minimising the Bayesian information criterion (Schwarz; MDL)
   ``N ln(RSS/N) + k ln N`` of the refined fit, with the RSS floored at 10⁻⁹ of the signal so
   that noise-free data stop at the true order. The singular-value gap order is reported too.
   This is done twice: (a) with white-noise weights and a quasi-likelihood BIC (penalty scaled by
   the residual's integrated autocorrelation time τ_int, so coloured noise is not fitted as extra
   modes); (b) after a noise model: each channel's residual from (a) is fitted by an AR model
   (Yule-Walker, order by BIC, up to 20 lags), and every order is refitted as a prediction-error
   fit — residuals whitened by the AR filter, its coefficients estimated jointly with the roots,
   channels weighted by their innovation sd — with the ordinary BIC. White residuals select AR
   order 0 and skip (b) for one channel; noise-free records skip it.
5. **Which root is the mode.** Oscillatory modes: the complex pair with ω_n in the mode's band
   (:data:`MODE_BANDS`) carrying the largest energy Σ y_k² in the characteristic channel
   (:data:`MODE_CHANNELS`); roll: the real root with |λ| in the band and the largest energy in
   ``p_rad_s``; spiral: the real root with |λ| < 0.3 s⁻¹ (either sign) and the largest energy in
   ``phi_rad``. If the chosen order has no such root, the best-BIC order that has one standing
   out of the noise is used.
6. **Uncertainty.** The linearised (Gauss-Newton) covariance of all parameters — roots, AR
   coefficients, amplitudes, offsets, trends — at the optimum of the whitened problem,
   ``s² (J_wᵀ J_w)⁻¹``, so coloured residuals are accounted for through the noise model rather
   than assumed white. ``s²`` takes n_eff − P degrees of freedom, n_eff = N / τ_int of the
   unwhitened residual (the effective sample size: a record with correlated noise holds fewer
   independent samples), and the 95 % intervals use Student's t with those degrees of freedom
   (1.96 for long white records). Standard errors of ω_n, ζ, ω_d follow by the delta method; for
   T, the λ interval is mapped through −1/λ. As a check, the autocorrelation-robust sandwich
   ``(JᵀJ)⁻¹ JᵀR̂J (JᵀJ)⁻¹`` (R̂: Toeplitz autocovariance of the whitened residual, Sokal's window)
   is reported relative to it (``se_hac_ratio``, ≈ 1 when the whitening worked).

Spiral: a slow real root is itself nearly a constant plus a trend over a record, so for the spiral
the trend is not fitted, nor the offset when a pre-input trim window exists. The window's mean is
then a measurement with an error of its own, which moves the roots: the interval adds it (the
roots' sensitivity to the offset times the mean's variance, with Welch-Satterthwaite degrees of
freedom).

Checks (:class:`lab.errors.InsufficientDataError`, each saying what to do): too few samples; a
segment shorter than 1.5 periods (oscillatory modes; first of the fastest mode in the band, then
of the identified one), 2 time constants (roll) or 1 time constant (spiral, unless the free record lasts 60 s or more: a near-neutral spiral is then reported as an eigenvalue near zero with its interval); a record whose
fitted response does not stand out of its residual (peak/rms < ``min_snr``); no root in the
band. Missing channels raise :class:`lab.errors.MissingChannelsError`.

Pure numpy/scipy: runs unchanged on imported flight-test records.

References
----------
Y. Hua, T. K. Sarkar, "Matrix pencil method for estimating parameters of exponentially
damped/undamped sinusoids in noise", IEEE Trans. ASSP 38 (1990) 814-824.
G. H. Golub, V. Pereyra, "The differentiation of pseudo-inverses and nonlinear least squares
problems whose variables separate", SIAM J. Numer. Anal. 10 (1973) 413-432.
L. Ljung, *System Identification: Theory for the User*, 2nd ed. (1999), ch. 7, 9
(prediction-error methods with an AR noise model and their asymptotic covariance).
W. K. Newey, K. D. West, "A simple, positive semi-definite, heteroskedasticity and
autocorrelation consistent covariance matrix", Econometrica 55 (1987) 703-708.
C. S. Bretherton et al., "The effective number of spatial degrees of freedom of a time-varying
field", J. Climate 12 (1999) 1990-2009 (effective sample size of autocorrelated records).
A. D. Sokal, "Monte Carlo methods in statistical mechanics" (1996), §3 (automatic windowing).
E. A. Morelli, V. Klein, *Aircraft System Identification*, 2nd ed., ch. 6 (residual colouring).
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import linalg as sla
from scipy import optimize
from scipy.signal import fftconvolve, lfilter
from scipy.stats import t as student_t

from lab.ident.equation_error import quantised_uniform_dt
from lab.errors import (
    InsufficientDataError,
    MissingChannelsError,
    RecordError,
    SignalError,
)

__all__ = [
    "MODE_BANDS",
    "MODE_CHANNELS",
    "OSCILLATORY_MODES",
    "REAL_MODES",
    "ModalEstimate",
    "identify_modal",
    "identify_spiral_in_gusts",
    "SPIRAL_GUST_INTERVAL_S",
]

#: Plausible band of each mode: ω_n [rad/s] for the oscillatory modes, |λ| [1/s] for the real
#: ones (conventional-aircraft ranges, wide on purpose: they only tell the mode from its
#: neighbours; pass ``band=`` for anything unusual).
MODE_BANDS: dict[str, tuple[float, float]] = {
    "short_period": (0.8, 15.0),
    "phugoid": (0.02, 0.8),
    "dutch_roll": (0.5, 8.0),
    "roll": (0.3, 30.0),
    "spiral": (0.0, 0.3),
}

#: The characteristic channel of each mode: default channel fitted, and the channel whose modal
#: energy picks the root.
MODE_CHANNELS: dict[str, str] = {
    "short_period": "q_rad_s",
    "phugoid": "theta_rad",
    "dutch_roll": "r_rad_s",
    "roll": "p_rad_s",
    "spiral": "phi_rad",
}

OSCILLATORY_MODES = ("short_period", "phugoid", "dutch_roll")
REAL_MODES = ("roll", "spiral")

#: Shortest usable segment: periods of an oscillatory mode, time constants of a real one.
MIN_PERIODS = 1.5
MIN_TIME_CONSTANTS = {"roll": 2.0, "spiral": 1.0}
#: A spiral slower than one time constant per record is still identified (as an eigenvalue near
#: zero, its interval saying how well: the time constant is then not resolved) when the free
#: record lasts at least this long [s]: a near-neutral spiral has no time constant a test could wait out.
NEAR_NEUTRAL_SPIRAL_RECORD_S = 60.0
#: Fewest samples in a segment.
MIN_SAMPLES = 20
#: Largest pencil parameter L (bounds the SVD; L = N/3 below it).
MAX_PENCIL = 300
#: Fewest pre-input samples to take their mean as the trim offset.
MIN_TRIM_SAMPLES = 5

_RSS_FLOOR = 1e-9       # relative floor of the residual rms in the information criterion


# ------------------------------------------------------------------------------------------------
# result

@dataclass(frozen=True)
class ModalEstimate:
    """One identified mode with its uncertainty and fit.

    Attributes
    ----------
    mode : str
        ``short_period``, ``phugoid``, ``dutch_roll``, ``roll`` or ``spiral``.
    eigenvalue : complex
        λ [1/s] (Im λ ≥ 0).
    wn_rad_s, zeta, wd_rad_s : float or None
        Undamped natural frequency [rad/s], damping ratio [-], damped frequency [rad/s]
        (oscillatory modes; ``None`` for real modes).
    time_constant_s : float or None
        T = −1/λ [s] (real modes; negative for a divergent spiral).
    eigenvalue_1_s : float or None
        The real root λ [1/s] (real modes; positive when divergent).
    wn_se, zeta_se, wd_se, time_constant_se, eigenvalue_se : float or None
        Standard errors, same units.
    wn_ci95, zeta_ci95, wd_ci95, time_constant_ci95, eigenvalue_ci95 : tuple or None
        95 % confidence intervals ``(lo, hi)``.
    method : str
        How it was identified.
    channels : tuple of str
        Channels fitted; ``characteristic_channel`` the one that picked the root.
    diagnostics : dict
        ``r2`` (weighted, all channels) and ``r2_per_channel``, ``residual_rms`` per channel
        [channel unit], ``snr`` (peak of the mode's component / residual rms in the
        characteristic channel) and ``snr_rms``, ``cycles`` (ω_d T_rec / 2π) or
        ``time_constants_in_record``, ``order`` and ``order_by_gap``, ``order_selection``,
        ``bic`` per order, ``singular_values``, ``roots`` (all fitted, ``[re, im]``), segment
        ``start_s``/``end_s``/``duration_s``, ``n_samples``, ``trim_offset`` per channel and,
        when the offset is not fitted (the spiral with a pre-input window), ``trim_offset_se``
        (the window mean's standard error, whose effect on the roots the interval holds),
        ``polynomial`` terms fitted, ``noise_ar_order`` (order of the whitening AR model per
        channel), ``tau_int`` (integrated autocorrelation time of the residual [samples]) and
        ``n_eff`` = N / tau_int per channel, ``whitened_tau_int``, ``se_hac_ratio`` (the standard
        error of ω_n or λ from the autocorrelation-robust sandwich on the whitened residual over
        the fit's own, both without the trim term: near 1 when the whitening worked), ``dof``.
    t_s : ndarray
        Segment times [s].
    y, y_fit, y_mode : dict of ndarray
        Per channel: measured, fitted (all terms), and the identified mode's component, in the
        channel's units (trim offset added back to ``y`` and ``y_fit``).
    y_baseline : dict of ndarray
        Per channel: what the mode's component rides on, in the channel's units: the pre-input
        window's mean plus the fitted offset (and trend) when the record has no such window
        (``y_mode + y_baseline`` is the mode alone, on the record's own level).
    """

    mode: str
    eigenvalue: complex
    wn_rad_s: float | None
    zeta: float | None
    wd_rad_s: float | None
    time_constant_s: float | None
    eigenvalue_1_s: float | None
    wn_se: float | None
    zeta_se: float | None
    wd_se: float | None
    time_constant_se: float | None
    eigenvalue_se: float | None
    wn_ci95: tuple[float, float] | None
    zeta_ci95: tuple[float, float] | None
    wd_ci95: tuple[float, float] | None
    time_constant_ci95: tuple[float, float] | None
    eigenvalue_ci95: tuple[float, float] | None
    method: str
    channels: tuple[str, ...]
    characteristic_channel: str
    diagnostics: dict = field(repr=False)
    t_s: np.ndarray = field(repr=False)
    y: dict = field(repr=False)
    y_fit: dict = field(repr=False)
    y_mode: dict = field(repr=False)
    y_baseline: dict = field(default_factory=dict, repr=False)

    @property
    def oscillatory(self) -> bool:
        return self.mode in OSCILLATORY_MODES

    def to_dict(self, full: bool = False) -> dict:
        """JSON-able summary: ``{"name": mode, "identified": {...}}``.

        Oscillatory modes give ``wn_rad_s``, ``zeta``, ``wn_ci95``, ``zeta_ci95``; roll
        ``time_constant_s``, ``time_constant_ci95``; spiral ``eigenvalue_1_s``,
        ``eigenvalue_ci95``; all ``method``. ``full=True`` adds the standard errors and the
        scalar diagnostics.
        """
        if self.oscillatory:
            ident = {"wn_rad_s": self.wn_rad_s, "zeta": self.zeta,
                     "wn_ci95": list(self.wn_ci95), "zeta_ci95": list(self.zeta_ci95)}
            se = {"wn_se": self.wn_se, "zeta_se": self.zeta_se, "wd_rad_s": self.wd_rad_s, "wd_se": self.wd_se}
        elif self.mode == "roll":
            ident = {"time_constant_s": self.time_constant_s, "time_constant_ci95": list(self.time_constant_ci95)}
            se = {"time_constant_se": self.time_constant_se, "eigenvalue_1_s": self.eigenvalue_1_s,
                  "eigenvalue_se": self.eigenvalue_se}
        else:
            ident = {"eigenvalue_1_s": self.eigenvalue_1_s, "eigenvalue_ci95": list(self.eigenvalue_ci95)}
            se = {"eigenvalue_se": self.eigenvalue_se, "time_constant_s": self.time_constant_s}
        ident["method"] = self.method
        if full:
            ident.update(se)
            ident["diagnostics"] = {k: _plain(v) for k, v in self.diagnostics.items()}
        return {"name": self.mode, "identified": _plain(ident)}

    def table(self):
        """The estimates as a :class:`pandas.DataFrame`: quantity, value, se, ci95_lo, ci95_hi, unit."""
        import pandas as pd

        if self.oscillatory:
            rows = [("wn_rad_s", self.wn_rad_s, self.wn_se, self.wn_ci95, "rad/s"),
                    ("zeta", self.zeta, self.zeta_se, self.zeta_ci95, "1"),
                    ("wd_rad_s", self.wd_rad_s, self.wd_se, self.wd_ci95, "rad/s")]
        else:
            rows = [("eigenvalue_1_s", self.eigenvalue_1_s, self.eigenvalue_se, self.eigenvalue_ci95, "1/s"),
                    ("time_constant_s", self.time_constant_s, self.time_constant_se, self.time_constant_ci95, "s")]
        return pd.DataFrame([dict(quantity=q, value=v, se=s, ci95_lo=c[0], ci95_hi=c[1], unit=u)
                             for q, v, s, c, u in rows])


def _plain(obj):
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# ------------------------------------------------------------------------------------------------
# the segment

def _input_times(inputs) -> tuple[float, float] | None:
    """(first start, last end) [s] of a record's ``meta["inputs"]``, or None if none."""
    spans = _input_intervals(inputs)
    if not spans:
        return None
    return min(s for s, _ in spans), max(e for _, e in spans)


def _input_intervals(inputs) -> list[tuple[float, float]]:
    """(start, end) [s] of each input in a record's ``meta["inputs"]`` (zero inputs left out)."""
    from lab.signals import signal_from_dict

    starts, ends = [], []
    for entry in inputs or []:
        if not isinstance(entry, Mapping) or entry.get("kind") == "zero":
            continue
        desc = {k: v for k, v in entry.items() if k != "channel"}
        try:
            sig = signal_from_dict(desc)
            s, e = float(sig.start_s), float(sig.end_s)
        except (SignalError, TypeError, ValueError, KeyError):
            s = entry.get("start_s")
            if s is None:
                continue
            s = float(s)
            if "end_s" in entry:
                e = float(entry["end_s"])
            elif "duration_s" in entry:
                e = s + float(entry["duration_s"])
            elif "width_s" in entry:
                e = s + float(entry["width_s"]) * (2.0 if entry.get("kind") == "doublet" else 1.0)
            elif "unit_width_s" in entry:
                e = s + 7.0 * float(entry["unit_width_s"])
            else:
                e = s
        starts.append(s)
        ends.append(e)
    return list(zip(starts, ends))


def _gather(data, channels: list[str]):
    """(t, {channel: array}, meta) from a FlightRecord or a (t_s, dict) pair."""
    if hasattr(data, "t_s") and hasattr(data, "meta") and hasattr(data, "require"):
        data.require(*channels)
        return data.t_s, {c: np.asarray(data[c], dtype=float) for c in channels}, dict(data.meta)
    if isinstance(data, Sequence) and len(data) == 2 and isinstance(data[1], Mapping):
        t = np.asarray(data[0], dtype=float)
        arrays = data[1]
        missing = [c for c in channels if c not in arrays]
        if missing:
            raise MissingChannelsError(
                f"identify_modal needs channel(s) {', '.join(missing)}; the arrays given have: "
                f"{', '.join(map(str, arrays)) or 'none'}. Pass them in the dict, or choose channels=[...]",
                missing=missing)
        out = {}
        for c in channels:
            y = np.asarray(arrays[c], dtype=float)
            if y.shape != t.shape:
                raise RecordError(f"channel {c} has shape {y.shape} but t_s has shape {t.shape}")
            out[c] = y
        if t.ndim != 1 or (t.size > 1 and not np.all(np.diff(t) > 0)):
            raise RecordError("t_s must be a 1-D, strictly increasing array of times [s]")
        return t, out, {}
    raise TypeError("identify_modal takes a FlightRecord or a (t_s, {channel: array}) pair, "
                    f"got {type(data).__name__}")


# ------------------------------------------------------------------------------------------------
# the model: roots -> basis

def _basis(theta, kinds, tau, n_poly):
    cols = []
    i = 0
    for k in kinds:
        if k == 1:
            cols.append(np.exp(theta[i] * tau))
            i += 1
        else:
            e = np.exp(theta[i] * tau)
            cols.append(e * np.cos(theta[i + 1] * tau))
            cols.append(e * np.sin(theta[i + 1] * tau))
            i += 2
    if n_poly >= 1:
        cols.append(np.ones_like(tau))
    if n_poly >= 2:
        cols.append(tau)
    return np.column_stack(cols) if cols else np.zeros((tau.size, 0))


def _roots(theta, kinds) -> list[complex]:
    out, i = [], 0
    for k in kinds:
        if k == 1:
            out.append(complex(theta[i], 0.0))
            i += 1
        else:
            out.append(complex(theta[i], theta[i + 1]))
            i += 2
    return out


# ------------------------------------------------------------------------------------------------
# matrix pencil

def _pencil_svd(t, Y, n_poly):
    """Right singular vectors and singular values of the stacked, polynomial-free Hankel matrices."""
    n = t.size
    dt = float(np.median(np.diff(t)))
    uniform = np.allclose(np.diff(t), dt, rtol=1e-3, atol=0.0)
    if uniform:
        Yu = Y
    else:   # interpolate to a uniform grid for the pencil only (the refinement uses the true times)
        tu = t[0] + dt * np.arange(math.floor((t[-1] - t[0]) / dt) + 1)
        Yu = np.column_stack([np.interp(tu, t, Y[:, c]) for c in range(Y.shape[1])])
        n = tu.size
    L = max(2, min(n // 3, MAX_PENCIL))
    rows = n - L
    blocks = []
    Q = None
    if n_poly:
        P = np.column_stack([np.ones(rows), np.arange(rows, dtype=float)][:n_poly])
        Q, _ = np.linalg.qr(P)
    for c in range(Yu.shape[1]):
        H = sla.hankel(Yu[:rows, c], Yu[rows - 1:, c])
        if Q is not None:
            H = H - Q @ (Q.T @ H)
        blocks.append(H)
    _, s, Vt = np.linalg.svd(np.vstack(blocks), full_matrices=False)
    return s, Vt, dt


def _pencil_roots(Vt, m, dt, duration):
    """Initial (kinds, theta) of order m from the pencil's right singular vectors."""
    V = Vt[:m].T
    z = np.linalg.eigvals(np.linalg.lstsq(V[:-1], V[1:], rcond=None)[0])
    kinds, theta = [], []
    for zi in z:
        if abs(zi) < 1e-3 or (zi.imag == 0 and zi.real <= 0):
            continue    # decays within a sample, or a Nyquist artefact: not a mode
        lam = np.log(zi) / dt
        if lam.imag < 0:
            continue    # the conjugate of a pair already kept
        sig = float(np.clip(lam.real, -3.0 / dt, 20.0 / duration))
        if lam.imag == 0:
            kinds.append(1)
            theta.append(sig)
        else:
            kinds.append(2)
            theta.extend([sig, float(lam.imag)])
    return kinds, np.array(theta, dtype=float)


def _gap_order(s, max_order):
    s = s[: max_order + 1]
    if s.size < 2 or s[0] <= 0:
        return 1
    ratio = s[:-1] / np.maximum(s[1:], s[0] * 1e-300)
    return int(np.argmax(ratio)) + 1


# ------------------------------------------------------------------------------------------------
# refinement: variable projection with a per-channel AR whitening filter

@dataclass
class _Problem:
    """What every fit shares: times, trimmed data, polynomial terms, channel weights, noise filters."""

    tau: np.ndarray
    Y: np.ndarray             # (N, C), trim removed, channel units
    n_poly: int
    w: np.ndarray             # (C,) channel weights [1/unit]
    filters: list             # per channel: prediction-error filter a (a[0] = 1), or None
    dt: float
    duration: float

    def whiten(self, X, c):
        a = self.filters[c]
        if a is None or len(a) < 2:
            return X
        return lfilter(a, [1.0], X, axis=0)[len(a) - 1:]

    @property
    def n_rows(self) -> int:
        return sum(self.tau.size - (0 if a is None else len(a) - 1) for a in self.filters)


@dataclass
class _Fit:
    order: int
    kinds: list
    theta: np.ndarray
    coef: np.ndarray          # (p_lin, C), channel units
    resid: np.ndarray         # (N, C) unwhitened, channel units
    rss_w: float              # weighted, whitened
    bic: float
    ok: bool
    filters: list = None      # per channel AR prediction-error filter used (fitted jointly if ar_p)
    ar_p: list = None         # per channel number of AR coefficients fitted jointly


def _projection(Phi_c):
    """Orthonormal basis U of the column space of Phi_c, and S with coefficients = S @ (U.T @ y)."""
    nrm = np.linalg.norm(Phi_c, axis=0)
    nrm[~(nrm > 0)] = 1.0
    U, s, Vt = np.linalg.svd(Phi_c / nrm, full_matrices=False)
    keep = s > (s[0] if s.size else 0.0) * 1e-12 * max(Phi_c.shape)
    return U[:, keep], (Vt[keep].T / s[keep]) / nrm[:, None]


def _refine(pb: _Problem, kinds, theta0, order, quasi=False, joint_noise=False):
    """Fit the roots (and, with ``joint_noise``, the AR noise coefficients of ``pb.filters``: a
    prediction-error fit) by variable projection; amplitudes, offsets and trends solved linearly."""
    lb, ub = [], []
    for k in kinds:
        lb.append(-3.0 / pb.dt)
        ub.append(20.0 / pb.duration)
        if k == 2:
            lb.append(0.0)
            ub.append(math.pi / pb.dt)
    n_th = len(lb)
    C = pb.Y.shape[1]
    ar_p = [0 if (a is None or not joint_noise) else len(a) - 1 for a in pb.filters]
    x0 = [np.asarray(theta0, dtype=float)]
    for c in range(C):
        if ar_p[c]:
            x0.append(np.asarray(pb.filters[c][1:], dtype=float))
            lb += [-np.inf] * ar_p[c]
            ub += [np.inf] * ar_p[c]
    lb, ub = np.array(lb), np.array(ub)
    x0 = np.concatenate(x0)
    fin_l, fin_u = np.isfinite(lb), np.isfinite(ub)
    x0 = np.where(fin_l, np.maximum(x0, np.where(fin_l, lb + 1e-9 * (1 + np.abs(np.where(fin_l, lb, 0))), 0)), x0)
    x0 = np.where(fin_u, np.minimum(x0, np.where(fin_u, ub - 1e-9 * (1 + np.abs(np.where(fin_u, ub, 0))), 0)), x0)
    offs = np.cumsum([n_th] + ar_p)

    def filters_of(x):
        if not joint_noise:
            return pb.filters
        return [np.concatenate([[1.0], x[offs[c]:offs[c + 1]]]) if ar_p[c] else pb.filters[c] for c in range(C)]

    cache: dict = {}

    def evaluate(x):
        key = x.tobytes()
        if cache.get("key") != key:
            q = _Problem(pb.tau, pb.Y, pb.n_poly, pb.w, filters_of(x), pb.dt, pb.duration)
            Phi = _basis(x[:n_th], kinds, pb.tau, pb.n_poly)
            parts = []
            for c in range(C):
                U, solve = _projection(q.whiten(Phi, c))
                yw = q.whiten(pb.Y[:, c], c) * pb.w[c]
                parts.append((U, solve, yw, yw - U @ (U.T @ yw)))
            cache.update(key=key, q=q, Phi=Phi, parts=parts)
        return cache

    def fun(x):
        return np.concatenate([p[3] for p in evaluate(x)["parts"]])

    def jac(x):   # Kaufman's approximation to the variable-projection Jacobian
        ev = evaluate(x)
        q, Phi = ev["q"], ev["Phi"]
        blocks = []
        for c, (U, solve, yw, r) in enumerate(ev["parts"]):
            coef = solve @ (U.T @ (yw - r))
            Jc = np.zeros((r.size, x.size))
            Dw = q.whiten(_dmodel(x[:n_th], kinds, pb.tau, coef), c)
            Jc[:, :n_th] = -(Dw - U @ (U.T @ Dw))
            if ar_p[c]:
                u = (pb.Y[:, c] * pb.w[c] - Phi @ coef)
                n = u.size
                S = np.column_stack([u[ar_p[c] - j: n - j] for j in range(1, ar_p[c] + 1)])
                Jc[:, offs[c]:offs[c + 1]] = S - U @ (U.T @ S)
            blocks.append(Jc)
        return np.vstack(blocks)

    ok = True
    x = x0
    if x0.size:
        try:
            tol = 1e-9 if joint_noise else 1e-12   # noisy records need no round-off precision
            sol = optimize.least_squares(fun, x0, jac=jac, bounds=(lb, ub), method="trf", x_scale="jac",
                                         ftol=tol, xtol=tol, gtol=tol, max_nfev=50 * (x0.size + 2))
            x = sol.x
        except (ValueError, np.linalg.LinAlgError):
            ok = False
    theta = x[:n_th]
    q = _Problem(pb.tau, pb.Y, pb.n_poly, pb.w, filters_of(x), pb.dt, pb.duration)
    Phi = _basis(theta, kinds, pb.tau, pb.n_poly)
    coef = np.zeros((Phi.shape[1], C))
    rss = 0.0
    for c in range(C):
        Pc = q.whiten(Phi, c)
        U, solve = _projection(Pc)
        yc = q.whiten(pb.Y[:, c], c)
        coef[:, c] = solve @ (U.T @ yc)
        rss += float(np.sum(((yc - Pc @ coef[:, c]) * pb.w[c]) ** 2))
    resid = pb.Y - Phi @ coef
    if not (np.all(np.isfinite(resid)) and math.isfinite(rss)):
        ok = False
        rss = math.inf
    n_rows = q.n_rows
    k = x.size + Phi.shape[1] * C
    scale = float(np.sqrt(np.mean((pb.Y * pb.w) ** 2)))
    floor = n_rows * (_RSS_FLOOR * scale) ** 2
    tau_int = 1.0
    if quasi and rss > floor and ok:   # correlated residuals: each sample carries 1/tau_int of one
        tau_int = max(1.0, max(_window(_acov(resid[:, c] * pb.w[c]))[1] for c in range(C)))
    bic = (n_rows * math.log(max(rss, floor) / n_rows) + k * tau_int * math.log(n_rows / tau_int)
           if math.isfinite(rss) else math.inf)
    return _Fit(order, list(kinds), theta, coef, resid, rss, bic, ok, q.filters, ar_p)


def _dmodel(theta, kinds, tau, coef):
    """d(model)/d(theta) for one channel's coefficients: (N, n_theta)."""
    D = np.zeros((tau.size, theta.size))
    i = col = 0
    for k in kinds:
        e = np.exp(theta[i] * tau)
        if k == 1:
            D[:, i] = tau * e * coef[col]
            i += 1
            col += 1
        else:
            cs, sn = np.cos(theta[i + 1] * tau), np.sin(theta[i + 1] * tau)
            D[:, i] = tau * e * (coef[col] * cs + coef[col + 1] * sn)
            D[:, i + 1] = tau * e * (-coef[col] * sn + coef[col + 1] * cs)
            i += 2
            col += 2
    return D


def _components(fit, tau):
    """Per root: (root, its (N, C) component, index in theta, first coefficient row)."""
    out, i, col = [], 0, 0
    for k in fit.kinds:
        if k == 1:
            b = np.exp(fit.theta[i] * tau)[:, None]
            comp = b * fit.coef[col][None, :]
            out.append((complex(fit.theta[i], 0.0), comp, i, col))
            i += 1
            col += 1
        else:
            e = np.exp(fit.theta[i] * tau)
            c_, s_ = e * np.cos(fit.theta[i + 1] * tau), e * np.sin(fit.theta[i + 1] * tau)
            comp = c_[:, None] * fit.coef[col][None, :] + s_[:, None] * fit.coef[col + 1][None, :]
            out.append((complex(fit.theta[i], fit.theta[i + 1]), comp, i, col))
            i += 2
            col += 2
    return out


# ------------------------------------------------------------------------------------------------
# noise model and covariance

def _acov(r):
    n = r.size
    nfft = 1 << math.ceil(math.log2(2 * n))
    f = np.fft.rfft(r, nfft)
    return np.fft.irfft(f * np.conj(f), nfft)[:n] / n


def _window(acov):
    """Sokal's automatic window: smallest K with K >= 5 tau_int(K); flat to K, linear to 0 at 2K."""
    n = acov.size
    if not acov[0] > 0:
        return np.array([1.0]), 1.0, 0
    rho = acov / acov[0]
    kmax = max(1, n // 4)
    tau = 1.0 + 2.0 * np.cumsum(rho[1:kmax + 1])
    ks = np.arange(1, tau.size + 1)
    hit = np.flatnonzero(ks >= 5.0 * tau)
    K = int(ks[hit[0]]) if hit.size else kmax
    tau_int = float(max(tau[K - 1], 1.0 / n))
    lags = np.arange(min(2 * K, n - 1) + 1)
    w = np.clip(2.0 - lags / K, 0.0, 1.0)
    return w, tau_int, K


def _ar_noise(r, p_max):
    """Prediction-error filter of the AR model of ``r`` (Yule-Walker by Levinson-Durbin, order by
    BIC up to p_max): (a with a[0] = 1, innovation variance, order)."""
    n = r.size
    g = _acov(r)
    if not g[0] > 0:
        return None, 0.0, 0
    a = np.array([1.0])
    e = g[0]
    best = (n * math.log(e), np.array([1.0]), e, 0)
    for k in range(1, p_max + 1):
        acc = g[k] + np.dot(a[1:k], g[k - 1:0:-1])
        kk = -acc / e
        a = np.concatenate([a, [0.0]])
        a[1:k + 1] = a[1:k + 1] + kk * a[k - 1::-1][:k]
        e *= 1.0 - kk * kk
        if not e > 0:
            break
        bic = n * math.log(e) + k * math.log(n)
        if bic < best[0]:
            best = (bic, a.copy(), e, k)
    return (best[1] if best[3] > 0 else None), best[2], best[3]


def _covariance(pb: _Problem, fit: _Fit):
    """Linearised covariance of the roots: ``s² (J_wᵀ J_w)⁻¹`` on the whitened problem (AR
    coefficients included as parameters), the sandwich with the whitened residual's
    autocovariance (a check that whitening worked), per-channel (tau_int, K) of the whitened
    residual, the degrees of freedom n_eff - P, and the roots' sensitivity (n_nl, C) to the trim
    offset taken off each channel (``dθ/dc = (JᵀJ)⁻¹ Jᵀ ∂y/∂c``, the data moving by −1 per unit of
    trim: the Gauss-Newton step a shifted trim would make)."""
    N, C = fit.resid.shape
    pb = _Problem(pb.tau, pb.Y, pb.n_poly, pb.w, fit.filters if fit.filters is not None else pb.filters,
                  pb.dt, pb.duration)
    ar_p = fit.ar_p or [0] * C
    Phi = _basis(fit.theta, fit.kinds, pb.tau, pb.n_poly)
    p_lin = Phi.shape[1]
    n_nl = fit.theta.size
    n_ar = int(sum(ar_p))
    P = n_nl + n_ar + C * p_lin
    blocks, res, shifts = [], [], []
    a_off = n_nl
    for c in range(C):
        Jc = np.zeros((N, P))
        Jc[:, :n_nl] = _dmodel(fit.theta, fit.kinds, pb.tau, fit.coef[:, c])
        lin0 = n_nl + n_ar + c * p_lin
        Jc[:, lin0:lin0 + p_lin] = Phi
        Jw = pb.whiten(Jc, c) * pb.w[c]
        if ar_p[c]:
            u = fit.resid[:, c] * pb.w[c]
            # d(whitened model)/d(a_j) = -u[t - j]: the same sign convention as the model columns
            Jw[:, a_off:a_off + ar_p[c]] = -np.column_stack([u[ar_p[c] - j: N - j] for j in range(1, ar_p[c] + 1)])
            a_off += ar_p[c]
        blocks.append(Jw)
        res.append(pb.whiten(fit.resid[:, c], c) * pb.w[c])
        shifts.append(-pb.whiten(np.ones(N), c) * pb.w[c])
    J = np.vstack(blocks)
    D = np.linalg.norm(J, axis=0)
    D[~(D > 0)] = 1.0
    Js = J / D
    _, s, Vt = np.linalg.svd(Js, full_matrices=False)
    keep = s > s[0] * 1e-10
    Binv = (Vt[keep].T / s[keep] ** 2) @ Vt[keep]
    n_rows = J.shape[0]
    # small-sample correction: the record holds n_eff = N / tau_int independent samples of its
    # (unwhitened) residual, P parameters are fitted, so s² gets n_eff / (n_eff - P) degrees of
    # freedom (for white residuals n_eff = N and this is the usual N / (N - P))
    tau_raw = max(max(_window(_acov(fit.resid[:, c]))[1], 1.0) for c in range(C))
    n_eff = n_rows / tau_raw
    dof = max(n_eff - P, 1.0)
    s2 = float(sum(r @ r for r in res)) / n_rows * n_eff / dof
    cov_gls = Binv * s2
    meat = np.zeros((P, P))
    noise = []
    row = 0
    for c in range(C):
        r = res[c]
        Jsc = Js[row:row + r.size]
        row += r.size
        g = _acov(r)
        win, tau_int, K = _window(g)
        kern = g[: win.size] * win
        full = np.concatenate([kern[:0:-1], kern])
        RJ = fftconvolve(Jsc, full[:, None], mode="same", axes=0) if full.size > 1 else Jsc * kern[0]
        meat += Jsc.T @ RJ
        noise.append((tau_int, K))
    cov_hac = Binv @ meat @ Binv * n_rows / max(n_rows - P, 1)
    Dinv = 1.0 / D
    cov_gls = (cov_gls * np.outer(Dinv, Dinv))[:n_nl, :n_nl]
    cov_hac = (cov_hac * np.outer(Dinv, Dinv))[:n_nl, :n_nl]
    d_trim = np.zeros((n_nl, C))
    row = 0
    for c in range(C):
        dy = np.zeros(n_rows)
        dy[row:row + shifts[c].size] = shifts[c]
        row += shifts[c].size
        d_trim[:, c] = (Dinv * (Binv @ (Js.T @ dy)))[:n_nl]
    return cov_gls, cov_hac, noise, dof, d_trim


# ------------------------------------------------------------------------------------------------
# the public function

def identify_modal(record_or_arrays, *, mode: str, channels: list[str] | None = None,
                   start_s: float | None = None, end_s: float | None = None, order: int | None = None,
                   max_order: int = 8, detrend: bool = True, band: tuple[float, float] | None = None,
                   min_snr: float = 3.0) -> ModalEstimate:
    """Identify one mode's root from the free response after an input.

    Parameters
    ----------
    record_or_arrays : FlightRecord or (array, dict)
        A :class:`lab.records.FlightRecord` (its ``meta["inputs"]`` give the segment start and the
        pre-input trim window), or ``(t_s, {channel: array})`` with times [s] and channel arrays
        in their canonical units (no trim window: the offset is fitted).
    mode : str
        ``"short_period"``, ``"phugoid"``, ``"dutch_roll"``, ``"roll"`` or ``"spiral"``.
    channels : list of str, optional
        Channels fitted together (common roots, own amplitudes); default the mode's
        characteristic channel (:data:`MODE_CHANNELS`). The characteristic channel picks the root
        if it is among them, else the first channel does.
    start_s, end_s : float, optional
        Segment [s]; default from the end of the recorded input (or the first sample) to the
        last sample.
    order : int, optional
        Number of real exponentials in the model (a complex pair counts 2); default chosen by BIC.
    max_order : int
        Largest order tried (default 8: e.g. short period + phugoid + two spare pairs).
    detrend : bool
        Fit an offset and a linear trend ``c + d τ`` per channel with the modes (default). Without
        it the offset is fitted only when no pre-input trim window exists. Not used for the spiral.
    band : (float, float), optional
        Override of :data:`MODE_BANDS` [rad/s or 1/s].
    min_snr : float
        Smallest ratio of the mode's peak amplitude to the residual rms [-].

    Returns
    -------
    ModalEstimate

    Raises
    ------
    lab.errors.MissingChannelsError
        A channel asked for is not in the record.
    lab.errors.InsufficientDataError
        Too few samples, too short a segment, too noisy a record, or no root in the mode's band.
    """
    if mode not in MODE_BANDS:
        raise ValueError(f"unknown mode {mode!r}; identify_modal knows {', '.join(MODE_BANDS)}")
    lo, hi = (float(band[0]), float(band[1])) if band is not None else MODE_BANDS[mode]
    if not 0 <= lo < hi:
        raise ValueError(f"a band is (lo, hi) with 0 <= lo < hi, got {band!r}")
    oscillatory = mode in OSCILLATORY_MODES
    channels = list(channels) if channels else [MODE_CHANNELS[mode]]
    if not channels or len(set(channels)) != len(channels):
        raise ValueError(f"channels must be distinct channel names, got {channels!r}")
    char = MODE_CHANNELS[mode] if MODE_CHANNELS[mode] in channels else channels[0]
    ic = channels.index(char)
    if order is not None and not (isinstance(order, (int, np.integer)) and order >= 1):
        raise ValueError(f"order is a number of exponentials >= 1, got {order!r}")
    if max_order < 1:
        raise ValueError(f"max_order must be >= 1, got {max_order!r}")

    t_all, arrays, meta = _gather(record_or_arrays, channels)
    # a uniform record whose stamps were rounded (whole milliseconds at 60 or 120 Hz: intervals of 16 and
    # 17 ms) is read on its uniform grid, as equation error reads it (review: fitted on the rounded stamps
    # the modal short period read 7.398 ± 0.42 rad/s against the same samples' 7.257 ± 0.004)
    q_dt = quantised_uniform_dt(np.asarray(t_all, float))
    if q_dt is not None:
        t_all = t_all[0] + q_dt * np.round((t_all - t_all[0]) / q_dt)
    Y_all = np.column_stack([arrays[c] for c in channels])
    try:
        window = _input_times(meta.get("inputs"))
    except (TypeError, ValueError, KeyError, AttributeError):   # unreadable: fall back to start_s
        window = None
    if window is not None and not math.isfinite(window[1]) and start_s is None:
        raise InsufficientDataError(
            f"the record's input never ends (end at {window[1]}), so it has no free response to identify "
            f"the {mode} from; give start_s (and end_s) for the segment to use")
    t0 = float(start_s) if start_s is not None else (window[1] if window is not None else float(t_all[0]))
    t1 = float(end_s) if end_s is not None else float(t_all[-1])
    in_seg = (t_all >= t0) & (t_all <= t1)
    finite = np.all(np.isfinite(Y_all), axis=1)
    sel = in_seg & finite
    n_dropped = int(np.sum(in_seg & ~finite))
    t = t_all[sel]
    Y = Y_all[sel]

    # trim offset from the pre-input window
    trim = np.zeros(len(channels))
    trim_window = None
    if window is not None:
        pre = (t_all < window[0]) & finite
        if np.sum(pre) >= MIN_TRIM_SAMPLES:
            trim = Y_all[pre].mean(axis=0)
            trim_window = [float(t_all[pre][0]), float(t_all[pre][-1])]
    Y = Y - trim

    # -- checks before fitting
    what = f"the {mode} ({'ω_n' if oscillatory else '|λ|'} band {lo:g}-{hi:g} {'rad/s' if oscillatory else '1/s'})"
    if t.size < MIN_SAMPLES:
        raise InsufficientDataError(
            f"identifying {what} needs at least {MIN_SAMPLES} samples in the segment "
            f"[{t0:g}, {t1:g}] s; it has {t.size}. Record longer after the input, or sample faster")
    duration = float(t[-1] - t[0])
    if oscillatory:
        need = MIN_PERIODS * 2 * math.pi / hi
        unit = f"{MIN_PERIODS:g} periods of the fastest {mode} in the band"
    else:
        need = MIN_TIME_CONSTANTS[mode] / hi
        unit = f"{MIN_TIME_CONSTANTS[mode]:g} time constants of the fastest {mode} in the band"
    if duration < need:
        raise InsufficientDataError(
            f"the segment [{t[0]:g}, {t[-1]:g}] s lasts {duration:.3g} s, shorter than {unit} ({need:.3g} s): "
            f"too short to identify {what}. Record longer after the input")

    if mode == "spiral":
        n_poly = 0 if trim_window is not None else 1
    elif detrend:
        n_poly = 2
    else:
        n_poly = 0 if trim_window is not None else 1
    poly_names = ["offset", "trend"][:n_poly]

    tau = t - t[0]
    dt = float(np.median(np.diff(t)))
    n = t.size
    C = len(channels)
    max_order = int(min(max_order, max(1, (n - n_poly * C) // (2 * C + 2) - 1)))
    spread = Y - Y.mean(axis=0)
    rms0 = np.sqrt(np.mean(spread**2, axis=0))
    if not np.all(rms0 > 0):
        flat = [c for c, r in zip(channels, rms0) if not r > 0]
        raise InsufficientDataError(f"channel(s) {', '.join(flat)} are constant over the segment "
                                    f"[{t[0]:g}, {t[-1]:g}] s: no response to identify {what} from")
    w = 1.0 / rms0
    s_vals, Vt, dt_u = _pencil_svd(t, Y * w, n_poly)
    gap = _gap_order(s_vals, max_order)

    pencil = {m: _pencil_roots(Vt, m, dt_u, duration) for m in range(1, max_order + 1)}
    orders = [int(order)] if order is not None else list(range(1, max_order + 1))

    def select(pb, quasi, joint=False):
        fits = {m: _refine(pb, *pencil[m], m, quasi=quasi, joint_noise=joint) for m in orders}
        good = {m: f for m, f in fits.items() if f.ok} or fits
        return fits, good, min(good, key=lambda m: good[m].bic)

    # stage 1: white-noise weights, quasi-BIC; stage 2: each channel whitened by an AR model of its
    # stage-1 residual (and weighted by its innovation sd), ordinary BIC on the whitened residual
    def residual_rms(fit):
        return float(np.sqrt(np.mean(fit.resid[:, ic] ** 2)))

    def snr_of(fit, comp):
        res = max(residual_rms(fit), _RSS_FLOOR * rms0[ic])
        return float(np.max(np.abs(comp[:, ic])) / res)

    def record_snr_of(fit):
        """The fit's whole modal response against its own residual, in the characteristic channel."""
        if not fit.kinds:
            return 0.0
        return snr_of(fit, sum((c[1] for c in _components(fit, tau)), np.zeros_like(Y)))

    def explains(fit):
        return record_snr_of(fit) >= min_snr

    pb = _Problem(tau, Y, n_poly, w, [None] * C, dt, duration)
    fits, good, best = select(pb, quasi=True)
    stage1 = (pb, fits, good, best, w)
    p_max = int(min(20, n // 10))
    filters, w_noise, ar_orders = [], np.empty(C), []
    for c in range(C):
        a_c, var_c, p_c = _ar_noise(good[best].resid[:, c], p_max)
        filters.append(a_c)
        ar_orders.append(p_c)
        w_noise[c] = 1.0 / math.sqrt(max(var_c, (_RSS_FLOOR * rms0[c]) ** 2))
    exact = np.all(np.sqrt(np.mean(good[best].resid ** 2, axis=0)) < 1e3 * _RSS_FLOOR * rms0)
    if not exact and (any(ar_orders) or C > 1):   # (a noise-free fit has no noise to model)
        pb = _Problem(tau, Y, n_poly, w_noise, filters, dt, duration)
        fits, good, best = select(pb, quasi=False, joint=True)
        w = w_noise
        if explains(stage1[2][stage1[3]]) and not explains(good[best]):
            # A residual that is the record's own smooth non-linearity, not noise (a noise-free
            # record that no sum of exponentials fits to round-off), has an AR model that predicts
            # it almost exactly: whitened by it, every order fits equally well and the information
            # criterion takes the fewest parameters, a fit that leaves the response in its
            # residual (jetstream, noise-free 1 deg phugoid pulse: order 1, residual 0.019 rad,
            # against order 4's 0.0003 rad). Among the whitened fits only those that still explain
            # the record compete; when none does, the white-noise stage stands.
            explaining = {m: f for m, f in good.items() if explains(f)}
            if explaining:
                good, best = explaining, min(explaining, key=lambda m: explaining[m].bic)
            else:
                pb, fits, good, best, w = stage1

    def candidates(fit):
        out = []
        for lam, comp, i, col in _components(fit, tau):
            if oscillatory:
                if lam.imag <= 0:
                    continue
                wn = abs(lam)
                if not (lo <= wn <= hi and -lam.real / wn < 1.0):
                    continue
            else:
                if lam.imag != 0 or not (lo <= abs(lam.real) <= hi) or (mode == "roll" and lam.real == 0):
                    continue
            out.append((float(np.sum(comp[:, ic] ** 2)), lam, comp, i, col))
        return sorted(out, key=lambda x: -x[0])

    # the record as a whole must stand out of its residual
    fb = good[best]
    record_snr = record_snr_of(fb)
    if record_snr < min_snr:
        raise InsufficientDataError(
            f"the record is too noisy to identify {what}: the fitted response in {char} peaks at only "
            f"{record_snr:.2g} times the residual rms ({residual_rms(fb):.3g}; signal-to-noise needed >= {min_snr:g}). "
            "Use a larger input, a longer record, a less noisy sensor, or filter the data first")

    selection = "bic"
    chosen = best
    cands = candidates(fb)
    if not cands:
        others = []
        for m in sorted(good, key=lambda m: good[m].bic):
            cs = [c for c in candidates(good[m]) if snr_of(good[m], c[2]) >= min_snr]
            if cs and m != best:
                others.append(m)
        if others:
            chosen, selection = others[0], "bic among orders with a root in the band"
            cands = candidates(good[chosen])
    if not cands:
        found = ", ".join(_fmt_root(lam) for lam in _roots(fb.theta, fb.kinds)) or "none"
        raise InsufficientDataError(
            f"no root in the band of {what} was found in {char}: the fit (order {fb.order}) has roots {found}. "
            f"Check the mode was excited and the segment [{t[0]:g}, {t[-1]:g}] s covers its free response, "
            "or widen the band with band=(lo, hi)")

    fit = good[chosen]
    _, lam, comp, i_nl, _ = cands[0]
    snr = snr_of(fit, comp)
    if snr < min_snr:
        raise InsufficientDataError(
            f"the {mode} root found ({_fmt_root(lam)}) is too weak to trust: its response in {char} peaks at "
            f"{snr:.2g} times the residual rms (signal-to-noise needed >= {min_snr:g}). Use a larger input "
            "or a less noisy record")

    # -- segment long enough for what was found
    if oscillatory:
        period = 2 * math.pi / lam.imag
        cycles = duration / period
        if cycles < MIN_PERIODS:
            raise InsufficientDataError(
                f"the segment [{t[0]:g}, {t[-1]:g}] s lasts {duration:.3g} s = {cycles:.2g} periods of the {mode} found "
                f"(ω_d = {lam.imag:.3g} rad/s, period {period:.3g} s); at least {MIN_PERIODS:g} periods "
                f"({MIN_PERIODS * period:.3g} s) are needed. Record longer after the input")
    else:
        tc = 1.0 / abs(lam.real)
        n_tc = duration / tc
        near_neutral = mode == "spiral" and duration >= NEAR_NEUTRAL_SPIRAL_RECORD_S
        if n_tc < MIN_TIME_CONSTANTS[mode] and not near_neutral:
            raise InsufficientDataError(
                f"the segment [{t[0]:g}, {t[-1]:g}] s lasts {duration:.3g} s = {n_tc:.2g} time constants of the "
                f"{mode} root found (λ = {lam.real:.3g} 1/s, |T| = {tc:.3g} s); at least "
                f"{MIN_TIME_CONSTANTS[mode]:g} ({MIN_TIME_CONSTANTS[mode] * tc:.3g} s) are needed. Record longer")

    # -- uncertainty
    cov, cov_hac, noise, dof, d_trim = _covariance(pb, fit)
    idx = [i_nl, i_nl + 1] if oscillatory else [i_nl]
    Sig_h = cov_hac[np.ix_(idx, idx)]       # the whitening check compares the fit's own terms
    Sig_fit = cov[np.ix_(idx, idx)]
    trim_se = None
    if pb.n_poly == 0 and trim_window is not None:
        # The offset is not fitted: the pre-input window's mean is taken off, and its own error
        # moves the roots (a slow spiral's most of all: the c172p's in still air, 1 s of trim at
        # 10 Hz, read 0.0005 1/s off with intervals a third that wide before this term). Its
        # variance is the window mean's: the samples' scatter over their number, times their
        # correlation time when the window is long enough to measure it (20 samples or more;
        # a shorter one is taken as white noise, as the lab's sensors are), propagated by dθ/dc.
        # The interval's degrees of freedom combine the fit's and the window's (n − 1) by
        # Welch-Satterthwaite on the root's real part. (``pre``: the trim window's samples, above.)
        n_pre = int(np.sum(pre))
        var_c = np.empty(C)
        for c in range(C):
            x = Y_all[pre, c] - Y_all[pre, c].mean()
            tau_c = min(max(_window(_acov(x))[1], 1.0), float(n_pre)) if n_pre >= 20 else 1.0
            var_c[c] = float(np.var(x, ddof=1)) * tau_c / n_pre
        add = (d_trim * var_c) @ d_trim.T
        v_fit, v_trim = float(cov[i_nl, i_nl]), float(add[i_nl, i_nl])
        if v_trim > 0 and n_pre >= 2:
            dof = (v_fit + v_trim) ** 2 / (v_fit ** 2 / dof + v_trim ** 2 / (n_pre - 1))
        cov = cov + add
        trim_se = {ch: float(math.sqrt(v)) for ch, v in zip(channels, var_c)}
    z95 = float(student_t.ppf(0.975, dof))
    Sig = cov[np.ix_(idx, idx)]
    def ci(x, se):
        return (float(x - z95 * se), float(x + z95 * se))
    sig, wd = lam.real, lam.imag
    est: dict[str, Any] = dict(wn_rad_s=None, zeta=None, wd_rad_s=None, time_constant_s=None,
                               eigenvalue_1_s=None, wn_se=None, zeta_se=None, wd_se=None,
                               time_constant_se=None, eigenvalue_se=None, wn_ci95=None, zeta_ci95=None,
                               wd_ci95=None, time_constant_ci95=None, eigenvalue_ci95=None)
    if oscillatory:
        wn = math.hypot(sig, wd)
        zeta = -sig / wn
        g_wn = np.array([sig / wn, wd / wn])
        g_z = np.array([-wd**2 / wn**3, sig * wd / wn**3])
        se_wn = float(math.sqrt(g_wn @ Sig @ g_wn))
        se_z = float(math.sqrt(g_z @ Sig @ g_z))
        se_wd = float(math.sqrt(Sig[1, 1]))
        est.update(wn_rad_s=wn, zeta=zeta, wd_rad_s=wd, wn_se=se_wn, zeta_se=se_z, wd_se=se_wd,
                   wn_ci95=ci(wn, se_wn), zeta_ci95=ci(zeta, se_z), wd_ci95=ci(wd, se_wd))
        inflation = math.sqrt(max(g_wn @ Sig_h @ g_wn, 0.0) / max(g_wn @ Sig_fit @ g_wn, 1e-300))
    else:
        se_l = float(math.sqrt(Sig[0, 0]))
        lam_ci = ci(sig, se_l)
        T = -1.0 / sig
        T_ci = _time_constant_ci(lam_ci, mode)
        est.update(eigenvalue_1_s=sig, eigenvalue_se=se_l, eigenvalue_ci95=lam_ci, time_constant_s=T,
                   time_constant_se=se_l / sig**2, time_constant_ci95=(float(T_ci[0]), float(T_ci[1])))
        inflation = math.sqrt(max(Sig_h[0, 0], 0.0) / max(Sig_fit[0, 0], 1e-300))

    # -- diagnostics and curves
    Phi = _basis(fit.theta, fit.kinds, tau, n_poly)
    Yfit = Phi @ fit.coef
    # the fitted offset (and trend): the basis' last n_poly columns
    base = Phi[:, Phi.shape[1] - n_poly:] @ fit.coef[fit.coef.shape[0] - n_poly:] if n_poly else np.zeros_like(Yfit)
    Yw_res = fit.resid * w
    raw_tau = [max(_window(_acov(fit.resid[:, c]))[1], 1.0) for c in range(C)]
    tss = np.sum((spread * w) ** 2)
    r2_ch = 1.0 - np.sum(fit.resid**2, axis=0) / np.sum(spread**2, axis=0)
    res_rms = np.sqrt(np.mean(fit.resid**2, axis=0))
    diagnostics = {
        "r2": float(1.0 - np.sum(Yw_res**2) / tss),
        "r2_per_channel": {c: float(r) for c, r in zip(channels, r2_ch)},
        "residual_rms": {c: float(r) for c, r in zip(channels, res_rms)},
        "snr": snr,
        "snr_rms": float(np.sqrt(np.mean(comp[:, ic] ** 2)) / max(res_rms[ic], 1e-300)),
        "record_snr": record_snr,
        "order": int(fit.order),
        "order_by_gap": int(gap),
        "order_selection": "given" if order is not None else selection,
        "bic": {int(m): float(f.bic) for m, f in fits.items()},
        "singular_values": [float(v) for v in s_vals[: max_order + 2]],
        "roots": [[r.real, r.imag] for r in _roots(fit.theta, fit.kinds)],
        "start_s": float(t[0]),
        "end_s": float(t[-1]),
        "duration_s": duration,
        "n_samples": int(n),
        "n_dropped_nonfinite": n_dropped,
        "sample_interval_s": dt,
        "input_window_s": list(window) if window is not None else None,
        "trim_window_s": trim_window,
        "trim_offset": {c: float(v) for c, v in zip(channels, trim)},
        "trim_offset_se": trim_se,
        "polynomial": poly_names,
        "channel_weights": {c: float(v) for c, v in zip(channels, w)},
        "noise_ar_order": {c: int(k) for c, k in zip(channels, ar_orders)},
        "tau_int": {c: float(v) for c, v in zip(channels, raw_tau)},
        "n_eff": {c: float(n / v) for c, v in zip(channels, raw_tau)},
        "whitened_tau_int": {c: float(tn) for c, (tn, _) in zip(channels, noise)},
        "se_hac_ratio": float(inflation),
        "dof": float(dof),
        "t_quantile": z95,
        "band": [lo, hi],
    }
    if oscillatory:
        diagnostics["cycles"] = float(duration * wd / (2 * math.pi))
    else:
        _real_root_diagnostics(diagnostics, sig, duration)
    method = (f"matrix pencil (Hua & Sarkar) + variable-projection least squares on {', '.join(channels)}; "
              f"order {fit.order} ({diagnostics['order_selection']}); "
              f"{'offset + trend' if n_poly == 2 else 'offset' if n_poly == 1 else 'no polynomial'}; "
              "HAC (autocorrelation-corrected) linearised covariance")
    return ModalEstimate(
        mode=mode, eigenvalue=complex(lam), method=method, channels=tuple(channels),
        characteristic_channel=char, diagnostics=diagnostics, t_s=t,
        y={c: Y[:, j] + trim[j] for j, c in enumerate(channels)},
        y_fit={c: Yfit[:, j] + trim[j] for j, c in enumerate(channels)},
        y_mode={c: comp[:, j] for j, c in enumerate(channels)},
        y_baseline={c: base[:, j] + trim[j] for j, c in enumerate(channels)},
        **est)


def _time_constant_ci(lam_ci, mode: str) -> tuple[float, float]:
    """The interval of T = −1/λ from λ's: unbounded when λ's straddles (or touches) zero
    (both ends for the spiral, whose root may be either sign; above for the roll)."""
    if lam_ci[0] < 0 < lam_ci[1] or lam_ci[0] == 0 or lam_ci[1] == 0:
        return (-math.inf, math.inf) if mode == "spiral" else (-1.0 / lam_ci[0], math.inf)
    lo, hi = sorted((-1.0 / lam_ci[0], -1.0 / lam_ci[1]))
    return float(lo), float(hi)


def _real_root_diagnostics(diagnostics: dict, lam: float, duration_s: float) -> None:
    """Time constants in the record, and the time to double or to half, of a real root λ [1/s]."""
    diagnostics["time_constants_in_record"] = float(duration_s * abs(lam))
    if lam > 0:
        diagnostics["time_to_double_s"] = math.log(2) / lam
    elif lam < 0:
        diagnostics["time_to_half_s"] = math.log(2) / -lam


def _fmt_root(lam: complex) -> str:
    if lam.imag > 0:
        wn = abs(lam)
        return f"{lam.real:.3g} ± {lam.imag:.3g}j (ω_n {wn:.3g} rad/s, ζ {-lam.real / wn:.2g})"
    return f"{lam.real:.3g} (real)"


# ------------------------------------------------------------------------------------------------
# the spiral in turbulence: the bank as a first-order process driven by the gusts

#: Interval of the bank's means in :func:`identify_spiral_in_gusts` [s]: long beside the roll
#: subsidence and the Dutch roll's decay (their part of the bank averages out and leaves the
#: means' errors nearly independent), short beside the spiral. Measured on the campaign's c172p
#: spiral records in light turbulence (seeds 1000-1029): 2, 3 and 4 s read −0.0016 ± 0.016,
#: −0.0006 ± 0.014 and −0.0018 ± 0.017 1/s, intervals holding the truth in 29, 29 and 30 of 30.
SPIRAL_GUST_INTERVAL_S = 3.0
#: Fewest (mean, next mean) pairs the regression takes.
MIN_SPIRAL_PAIRS = 10


def _free_windows(spans, t_first: float, t_last: float) -> list[tuple[float, float]]:
    """The record's stretches with no input: after each (merged) input to the next one's start,
    and after the last to the end of the record [s]."""
    merged: list[list[float]] = []
    for a, b in sorted(spans):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    out = []
    for k, (_, b) in enumerate(merged):
        nxt = merged[k + 1][0] if k + 1 < len(merged) else t_last
        if nxt > b:
            out.append((b, nxt))
    return out or [(t_first, t_last)]


def identify_spiral_in_gusts(record_or_arrays, *, start_s: float | None = None, end_s: float | None = None,
                             interval_s: float = SPIRAL_GUST_INTERVAL_S, channel: str = "phi_rad",
                             disturbances: Sequence[str] = ()) -> ModalEstimate:
    """The spiral's root from a bank record flown in turbulence (controls fixed after each release).

    Over times long beside the roll subsidence and the Dutch roll the bank follows the spiral
    alone, and the gusts drive it as a random input (process noise):

        φ(t) − φ_e = x(t),   dx = λ x dt + σ dW,

    so the bank's means over successive intervals Δ (:data:`SPIRAL_GUST_INTERVAL_S`) follow a
    first-order autoregression ``x_{k+1} = a x_k + e_k`` with ``a = e^{λΔ}`` and e_k independent
    of x_k. Least squares on the pairs gives a, and λ = ln(a)/Δ. Unlike a fit of the free
    response (:func:`identify_modal`), which must treat the gusts' wander of the bank as
    measurement noise, this uses the wander itself: it decays at the spiral's rate too.

    Every stretch of the record without an input is used (a test that releases the bank several
    times, :data:`lab.flight.excite.TURBULENT_SPIRAL`): the pairs are taken within each stretch,
    from one interval after its input ends (the roll subsidence and the Dutch roll's start) to
    the next input. The equilibrium φ_e is the mean bank before the first input (the trim) when
    the record has a pre-input window, else it is estimated (an intercept in the regression:
    much less precise for a near-neutral spiral). The standard error is the regression's, with
    the lag-1 autocorrelation correction (Newey-West) for the interval means' overlap of the fast
    modes, floored at the ordinary one; the 95 % interval uses Student's t.

    Parameters
    ----------
    record_or_arrays : FlightRecord or (array, dict)
        As :func:`identify_modal`; ``channel`` must be in it.
    start_s, end_s : float, optional
        ``start_s``: one free response [s] from there (to ``end_s``, or the record's end) instead
        of the record's stretches without input; ``end_s`` alone: those stretches up to it.
    interval_s : float
        Δ [s].
    disturbances : sequence of str
        Channels of a *measured* disturbance (a gust the aircraft's instrumentation resolves, e.g.
        the simulator's own roll gust ``p_gust_rad_s`` in a study): each one's mean over the
        intervals k and k+1 are further regressors, ``x_{k+1} = a x_k + Σ_j (b_j d_j,k + c_j d_j,k+1)
        + e_k`` (the change from one interval's mean to the next integrates the forcing over both),
        taking their part out of the innovations. ``diagnostics["disturbances"]`` has the
        coefficients and their standard errors (the wider of the ordinary and the Newey-West ones, as
        for a); their sum is the
        bank's change over one interval per unit of a steady disturbance. The equilibrium stays the
        trim's: a disturbance's mean is part of its forcing. Default none: the gusts are all
        process noise.

    Returns
    -------
    ModalEstimate
        ``t_s`` the intervals' mid-times; ``y`` the interval means, ``y_fit`` their one-step
        predictions (NaN for each stretch's first), ``y_mode`` the free decay from each
        stretch's first mean (trim removed); NaN between stretches.

    Raises
    ------
    lab.errors.InsufficientDataError
        Fewer than :data:`MIN_SPIRAL_PAIRS` pairs of means, a bank that does not move, or means
        that do not follow a first-order decay (a ≤ 0).
    """
    if not (isinstance(interval_s, (int, float)) and math.isfinite(interval_s) and interval_s > 0):
        raise ValueError(f"interval_s must be a positive time [s], got {interval_s!r}")
    if disturbances is None:
        disturbances = []
    elif isinstance(disturbances, str):
        disturbances = [disturbances]
    disturbances = [str(d) for d in disturbances]
    if channel in disturbances or len(set(disturbances)) != len(disturbances):
        raise ValueError(f"disturbances must be distinct channels other than {channel!r}, got {disturbances!r}")
    t_all, arrays, meta = _gather(record_or_arrays, [channel, *disturbances])
    y_all = arrays[channel]
    finite = np.isfinite(y_all)
    for d in disturbances:
        finite &= np.isfinite(arrays[d])
    try:
        spans = _input_intervals(meta.get("inputs"))
    except (TypeError, ValueError, KeyError, AttributeError):
        spans = []
    if any(not math.isfinite(b) for _, b in spans) and start_s is None:
        raise InsufficientDataError(
            "the record's input never ends, so it has no free response to identify the spiral from; "
            "give start_s (and end_s) for the segment to use")
    t_first, t_last = float(t_all[0]), float(t_all[-1])
    if start_s is not None:
        windows = [(float(start_s), float(end_s) if end_s is not None else t_last)]
        settle = 0.0
    else:
        windows = _free_windows(spans, t_first, t_last) if spans else [(t_first, t_last)]
        settle = interval_s if spans else 0.0
        if end_s is not None:       # the stretches without input, up to end_s
            windows = [(a, min(b, float(end_s))) for a, b in windows if a < float(end_s)]
            if not windows:
                span = (f"the inputs span {min(a for a, _ in spans):g}-{max(b for _, b in spans):g} s" if spans
                        else f"the record starts at {t_first:g} s")
                raise InsufficientDataError(
                    f"end_s = {float(end_s):g} s comes before the record's first stretch without input ({span}): "
                    "there is no free response to identify the spiral from. Give a later end_s, or start_s for "
                    "the segment")
    trim, trim_window = None, None
    if spans:
        pre = (t_all < min(a for a, _ in spans)) & finite
        if np.sum(pre) >= MIN_TRIM_SAMPLES:
            trim = float(np.mean(y_all[pre]))
            trim_window = [float(t_all[pre][0]), float(t_all[pre][-1])]
    dt = float(np.median(np.diff(t_all))) if t_all.size > 1 else math.inf
    if not interval_s >= 2 * dt:
        raise InsufficientDataError(
            f"the record is sampled every {dt:.3g} s: too coarse for the spiral's {interval_s:g} s interval means "
            "(two samples each at least). Sample faster, or give a longer interval_s")
    ref = trim if trim is not None else 0.0
    segs = []     # per stretch: (interval edges, means - ref)
    dist_means = []   # per stretch: (n_blocks, n_disturbances) interval means of the disturbances
    for w0, w1 in windows:
        t0 = w0 + settle
        n_blocks = int(math.floor((w1 - t0 + 0.5 * dt) / interval_s))
        if n_blocks < 2:
            continue
        edges = t0 + interval_s * np.arange(n_blocks + 1)
        means = np.full(n_blocks, np.nan)
        dmeans = np.full((n_blocks, len(disturbances)), np.nan)
        for k in range(n_blocks):
            sel = (t_all >= edges[k] - 0.5 * dt) & (t_all < edges[k + 1] - 0.5 * dt) & finite
            if np.sum(sel) >= 2:
                means[k] = np.mean(y_all[sel])
                for j, d in enumerate(disturbances):
                    dmeans[k, j] = np.mean(arrays[d][sel])
        segs.append((edges, means - ref))
        dist_means.append(dmeans)
    pair_ok = [np.isfinite(x[:-1]) & np.isfinite(x[1:]) for _, x in segs]
    x0 = np.concatenate([x[:-1][ok] for (_, x), ok in zip(segs, pair_ok)]) if segs else np.empty(0)
    x1 = np.concatenate([x[1:][ok] for (_, x), ok in zip(segs, pair_ok)]) if segs else np.empty(0)
    # each disturbance's means over both intervals of a pair: the bank's change from one interval's
    # mean to the next integrates the forcing over both (a triangular weight)
    d01 = (np.concatenate([np.hstack([dm[:-1], dm[1:]])[ok] for dm, ok in zip(dist_means, pair_ok)]) if segs
           else np.empty((0, 2 * len(disturbances))))
    n_pairs = int(x0.size)
    intercept = trim is None
    n_dist = 2 * len(disturbances)
    n_par = (2 if intercept else 1) + n_dist
    where = ", ".join(f"[{a + settle:g}, {b:g}] s" for a, b in windows)
    if n_pairs < MIN_SPIRAL_PAIRS + n_par - 1:
        raise InsufficientDataError(
            f"identifying the spiral in turbulence needs at least {MIN_SPIRAL_PAIRS + n_par - 1} pairs of "
            f"{interval_s:g} s bank means in the free response; {where} give{'s' if len(windows) == 1 else ''} "
            f"{n_pairs}. Record longer after the input (at least {(MIN_SPIRAL_PAIRS + n_par + 1) * interval_s:.0f} s)")
    if not np.any(np.abs(x0) > 0):
        raise InsufficientDataError(
            f"the bank does not move over {where}: no spiral response to identify. Establish a bank "
            "before the release (a larger aileron input)")
    X = np.column_stack([x0, *([np.ones_like(x0)] if intercept else []), *d01.T])
    try:
        XtX_inv = np.linalg.inv(X.T @ X)
    except np.linalg.LinAlgError:
        raise InsufficientDataError(
            "the bank means are constant over the free response: no spiral response to identify") from None
    coef = XtX_inv @ (X.T @ x1)
    a = float(coef[0])
    e = x1 - X @ coef
    dof = n_pairs - n_par
    s2 = float(e @ e) / dof
    if not a > 0:
        raise InsufficientDataError(
            f"the bank's {interval_s:g} s means do not follow a first-order decay (autoregression coefficient "
            f"{a:.3g} <= 0): the record is too noisy for the spiral, or the interval is too long for this aircraft")
    cov_ls = s2 * XtX_inv
    g = X * e[:, None]
    middle = g.T @ g + 0.5 * (g[1:].T @ g[:-1] + g[:-1].T @ g[1:])
    cov_hac = XtX_inv @ middle @ XtX_inv * (n_pairs / dof)
    var_a = max(float(cov_ls[0, 0]), float(cov_hac[0, 0]))
    lam = math.log(a) / interval_s
    se_l = math.sqrt(var_a) / (a * interval_s)
    z95 = float(student_t.ppf(0.975, dof))
    lam_ci = (lam - z95 * se_l, lam + z95 * se_l)
    T_ci = _time_constant_ci(lam_ci, "spiral")
    c = float(coef[1]) if intercept else 0.0
    b_dist = coef[n_par - n_dist:]       # per disturbance: (interval k, interval k+1)
    blk = slice(n_par - n_dist, n_par)
    # the wider of the two covariances of the block, as for a (one matrix, not an elementwise max)
    cov_b = ((cov_hac if np.trace(cov_hac[blk, blk]) >= np.trace(cov_ls[blk, blk]) else cov_ls)[blk, blk]
             if n_dist else np.zeros((0, 0)))
    se_dist = np.sqrt(np.maximum(np.diag(cov_b), 0.0))
    nd = len(disturbances)
    phi_e = ref + (c / (1.0 - a) if intercept and a != 1.0 else 0.0)

    # curves per stretch: interval mid-times, means, one-step predictions, the free decay from the
    # stretch's first mean; a NaN between stretches
    T_, Y_, P_, F_ = [], [], [], []
    for j, (edges, x) in enumerate(segs):
        mid = 0.5 * (edges[:-1] + edges[1:])
        keep = np.isfinite(x)
        if not np.any(keep):
            continue
        tk, xk = mid[keep], x[keep]
        dm = dist_means[j][keep]
        forced = np.hstack([dm[:-1], dm[1:]]) @ b_dist if disturbances else 0.0
        pred = np.concatenate([[np.nan], a * xk[:-1] + c + forced])     # the first mean has no prediction
        free = (xk[0] - (phi_e - ref)) * np.exp(lam * (tk - tk[0])) + (phi_e - ref)
        if T_:
            gap = 0.5 * (T_[-1][-1] + tk[0])
            T_.append(np.array([gap]))
            for L in (Y_, P_, F_):
                L.append(np.array([np.nan]))
        T_.append(tk), Y_.append(xk), P_.append(pred), F_.append(free)
    tk, xk, pred, free = (np.concatenate(L) for L in (T_, Y_, P_, F_))
    duration = float(sum(edges[-1] - edges[0] for edges, _ in segs))
    res_rms = float(np.sqrt(np.mean(e ** 2)))
    r2 = 1.0 - float(e @ e) / max(float(np.sum((x1 - x1.mean()) ** 2)), 1e-300)
    r1 = float(np.corrcoef(e[:-1], e[1:])[0, 1]) if e.size > 2 and np.std(e) > 0 else 0.0
    diagnostics = {
        "model": "first-order autoregression of the bank's interval means (gusts as process noise)",
        "interval_s": float(interval_s), "n_pairs": n_pairs, "autoregression_coefficient": a,
        "innovation_sd": math.sqrt(s2),
        "process_noise_sd_per_sqrt_s": (math.sqrt(s2 * 2 * abs(lam) / max(abs(1 - a * a), 1e-300)) if lam != 0
                                        else math.sqrt(s2 / interval_s)),
        "equilibrium": phi_e, "equilibrium_estimated": intercept,
        "disturbances": {d: {"coefficient_interval_k": float(b_dist[j]), "se_interval_k": float(se_dist[j]),
                             "coefficient_interval_k1": float(b_dist[nd + j]), "se_interval_k1": float(se_dist[nd + j]),
                             "coefficient": float(b_dist[j] + b_dist[nd + j]),
                             "se": math.sqrt(max(float(cov_b[j, j] + cov_b[nd + j, nd + j] + 2 * cov_b[j, nd + j]),
                                                 0.0))}
                         for j, d in enumerate(disturbances)},
        "free_windows_s": [[float(edges[0]), float(edges[-1])] for edges, _ in segs],
        "r2": r2, "r2_per_channel": {channel: r2}, "residual_rms": {channel: res_rms},
        "residual_lag1_correlation": r1,
        "se_hac_ratio": math.sqrt(max(float(cov_hac[0, 0]), 0.0) / max(float(cov_ls[0, 0]), 1e-300)),
        "start_s": float(segs[0][0][0]), "end_s": float(segs[-1][0][-1]), "duration_s": duration,
        "n_samples": int(sum(np.sum((t_all >= ed[0]) & (t_all <= ed[-1])) for ed, _ in segs)),
        "sample_interval_s": dt,
        "input_window_s": [min(a_ for a_, _ in spans), max(b for _, b in spans)] if spans else None,
        "trim_window_s": trim_window, "trim_offset": {channel: ref}, "dof": float(dof), "t_quantile": z95,
    }
    _real_root_diagnostics(diagnostics, lam, duration)
    method = (f"bank {interval_s:g} s means as a first-order autoregression (the spiral with the gusts as process "
              f"noise){'; measured disturbance ' + ', '.join(disturbances) if disturbances else ''}; {n_pairs} pairs from {len(segs)} free response{'s' if len(segs) != 1 else ''}; equilibrium "
              f"{'estimated' if intercept else 'the pre-input trim'}; Newey-West (lag 1) standard error")
    return ModalEstimate(
        mode="spiral", eigenvalue=complex(lam, 0.0), wn_rad_s=None, zeta=None, wd_rad_s=None,
        time_constant_s=-1.0 / lam if lam != 0 else math.inf, eigenvalue_1_s=lam, wn_se=None, zeta_se=None,
        wd_se=None, time_constant_se=se_l / lam ** 2 if lam != 0 else math.inf, eigenvalue_se=se_l,
        wn_ci95=None, zeta_ci95=None, wd_ci95=None,
        time_constant_ci95=(float(T_ci[0]), float(T_ci[1])), eigenvalue_ci95=(float(lam_ci[0]), float(lam_ci[1])),
        method=method, channels=(channel,), characteristic_channel=channel, diagnostics=diagnostics,
        t_s=tk, y={channel: xk + ref}, y_fit={channel: pred + ref}, y_mode={channel: free},
        y_baseline={channel: np.full_like(free, ref)})
