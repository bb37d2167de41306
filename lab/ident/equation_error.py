"""Equation-error identification of the concise decoupled models from a flight record.

Each state equation of the concise model ``ẋ = A x + B u`` (Cook 4.66) is a linear regression:
the measured state derivative ``ẋ_i`` on the measured states and inputs (plus a bias),

    ẋ_i(t_k) = Σ_j a_ij x_j(t_k) + Σ_l b_il u_l(t_k) + c_i + v_i(t_k),

solved by least squares row by row (Morelli & Klein, *Aircraft System Identification*, ch. 5).
States and inputs are perturbations about the trim (the mean of a quiet window before the input,
or values given). The state sets are Cook's: longitudinal ``x = [u, w, q, θ]``, inputs ``η`` (and
``throttle`` when the record has it and it moves); lateral ``x = [v, p, r, φ, ψ]``, inputs
``ξ, ζ``. The α/β forms (``[u, alpha, q, theta]``, ``[beta, p, r, phi, psi]``) and any other set
of mapped channels are chosen with ``states=`` / ``inputs=``.

Choices, and why
----------------
Differentiation
    ``smoothing="savgol"`` (default): the Savitzky–Golay derivative, a local least-squares cubic
    (``polyorder=3``) over ``window_s`` (default 1 s), as one FIR filter ``g`` applied to the
    uniformly sampled state. Its −3 dB cut-off is about ``(polyorder+1) / (3.2 M − 4.6)`` cycles per
    sample for a window of ``2M+1`` samples (Schafer 2011): ≈ 2.7 Hz for 1 s at 50 Hz, above the
    rigid-body modes (< 1 Hz) and below most sensor noise. With the consistent regressor filter
    (below) the window sets only how much noise is rejected, not a bias: a wider window lowers the
    errors-in-variables bias from noisy regressors but keeps less of the record's information (1 s
    was the best compromise for the short period and Dutch roll in the tests). The half window at
    each end of the
    record, where the filter is not centred, is dropped.
    ``smoothing="spline"``: a cubic smoothing spline per channel (smoothing from generalised
    cross-validation, :func:`scipy.interpolate.make_smoothing_spline`), differentiated
    analytically; ``window_s`` is then unused.
Regressors
    A smoothed derivative set against raw states is inconsistent: the derivative filter blurs the
    jumps in ``ẇ`` and ``q̇`` a step input makes, the raw regressors do not, and the mismatch biases
    the estimates (the classical limit of equation error, set by the numerical differentiation).
    With ``regressor_filter="consistent"`` (default for Savitzky–Golay) the states and inputs are
    filtered with the kernel ``k`` whose derivative is ``g`` (``k(τ) = ∫ g``, a parabolic bump of
    unit area): then ``g * x = k * ẋ = A (k * x) + B (k * u)`` exactly for a linear system — the
    *modulating-function* (Shinbrot) form of equation error — and the noise-free estimates are
    limited only by the quadrature of ``k * x`` (trapezoidal for the states; for the inputs, a hold
    from each sample to the next, ``input_hold="zoh"``, or linear, ``"linear"``: a step between two
    samples is otherwise a quadrature error of about ``jump · dt · max k``). ``"smooth"`` uses the Savitzky–Golay
    smoother of the same window on the regressors; ``"none"`` the measured values.
Translational equations: the air-data form
    ``translational="derivative"`` (default) regresses the differentiated velocities ``u̇, ẇ, v̇``.
    In turbulence those hold the gust: the vanes and airspeed measure the velocities relative to the
    air, the aircraft moves relative to the ground, and the difference is an unmeasured input that
    biases every row it enters. ``translational="accelerometer"`` uses instead what the
    accelerometers sense, the specific force ``f`` (aerodynamic and thrust force over mass), which
    depends on the *air-relative* velocities the vanes measure: ``Δf`` is regressed on the
    air-relative velocities, the body rates and the controls (no attitudes: gravity is known), and
    the gravity and kinematic terms of the linearised body-axis equations (Cook 4.20 about
    wings-level trim) are added as known (:func:`_accelerometer_form`). The rows ``θ̇, φ̇, ψ̇`` are
    then the exact linearised kinematics (``φ̇ = p + tan θ_e r``, ``ψ̇ = r / cos θ_e``). Gusts
    no longer bias the force rows; what remains is the rotary gust (JSBSim's MIL-F-8785C
    ``p_g, q_g, r_g``), which enters the aerodynamic damping and no sensor at the cg measures.
Instrumental variables
    ``instruments="simulated"``: after the least-squares fit, the regressors are replaced as
    *instruments* by those of the identified model simulated from the measured inputs alone
    (``iv_iterations`` passes), ``θ = (WᵀZ)⁻¹ Wᵀ y`` (Söderström & Stoica 1983). The inputs do
    not see the turbulence, so the estimate is consistent under process noise such as the rotary
    gusts, at the price of using only the input-driven part of the response (a larger variance).
    The covariance is the same coloured-residual sandwich with ``W`` in place of ``Z``.
Measured disturbances
    ``disturbances=["q_g"]`` regresses a measured disturbance in every estimated row beside the
    states and inputs, with coefficients of its own (``D``) that are not part of the model: the
    rotary pitch gust, which the air-data form leaves in the pitch row, reconstructed from the
    accelerometer and the air data (:mod:`lab.ident.gusts`). Not used by
    :func:`lab.ident.pipeline.identify_mode`: on the phugoid it lowers the scatter of ω_n but the
    intervals shrink faster (numbers in :mod:`lab.ident.gusts`).
Kinematic rows
    ``kinematics="fixed"`` (default): the rows ``θ̇ = q``, ``φ̇ = p``, ``ψ̇ = r`` are not estimated
    but set as in the lab's linear models (Cook 4.65; the small ``r tan θ_e`` and ``sec θ_e`` terms of
    the exact body-axis kinematics are not modelled, so with a large ``θ_e`` in body axes prefer
    ``"estimated"``). ``"estimated"`` regresses them like the others.
Standard errors
    Equation-error residuals are coloured (smoothing, model and sensor error, and in turbulence the
    unmeasured gusts), so ``σ² (XᵀX)⁻¹`` is optimistic. The covariance is Morelli & Klein's (2006,
    ch. 5; Morelli & Klein 1997) correction using the residual autocorrelation, taken within a
    Bartlett lag window (see :func:`coloured_middle` for why not over all lags),
    ``Cov(θ̂) = (XᵀX)⁻¹ [Σ_i Σ_j x_i R_vv(i − j) x_jᵀ] (XᵀX)⁻¹``, extended across equations with the
    residual cross-correlations so that the parameters of different rows are correlated as they
    should be (needed for the eigenvalue uncertainty). The residual correlation ``R_vv(l)`` is
    averaged over the record and multiplied by the regressors' own lag products (Morelli & Klein's
    factored form), not the scores' ``x_i v_i`` autocovariance of Newey & West. The window is long:
    eight times the lag at which the residuals' autocorrelation first enters its noise band
    (:data:`COVARIANCE_LOBES`; at least one differentiation window, at most N/4 and
    :data:`COVARIANCE_LONGEST_LAG`), and the intervals use the fixed-b critical value of a window
    of that length (:mod:`lab.ident.fixed_b`). That value is exact for the Newey-West form; for the
    factored one it is an approximation whose quality depends on how slowly the regressors vary
    (one regressor, AR(0.9) residuals, b = 0.15: the factored form's 95 % value is 2.27 for an
    AR(0.98) regressor and 2.47 for an AR(0.995) one, against the table's 2.375; 2.00 for a white
    one: ``benchmarks/fixed_b_tables.py --check-factored``). What supports the change is the seed
    study below. The ratio of the corrected to the white standard error is reported per equation
    as ``colouring_factor``.

    Measured (instrumental variables, jetstream in light turbulence, seeds 1030-1199, which the
    benchmark does not judge; intervals holding the truth of 170, in both ω_n and ζ, or in T):

    ==========================================  ========================  ====
    window, critical value                      Dutch roll (ω_n, ζ)       roll
    ==========================================  ========================  ====
    truncated, 2 first crossings, t_ν (was)     155 (166, 159)            160
    truncated, 2, fixed-b                       158 (166, 162)            --
    Bartlett, 4, fixed-b                        154 (166, 158)            159
    Bartlett, 6, fixed-b                        158 (166, 162)            160
    Bartlett, 8, fixed-b (kept)                 159 (166, 163)            164
    Bartlett, 12, fixed-b                       163 (167, 166)            165
    ==========================================  ========================  ====

    The rule: the shortest window whose intervals held the truth alone in at least 95 % of these
    seeds (161.5 of 170) in every quantity. It was written after a first run of these windows had
    been seen (with the published polynomial's critical values, about 1.5 % wider), so the choice
    is not blind; with the table's values eight is the shortest (six: T 160).
    The truncation was kept before because the smoothing's colour has a finite support; with a
    window this long the Bartlett weights over that support are above 0.9, and the truncation
    has no fixed-b critical value past b = L/N ≈ 0.12: it is not positive definite (--: not
    measured, the study stopped on an error in that run). When the residuals stay correlated over
    the window's cap (a noise-free record: its residuals are model error) the covariance cannot be
    estimated from the record, and a note says so.
Modes
    ``ω_n``, ``ζ`` and time constants of :func:`lab.linear.modes.analyse` of the identified model,
    with intervals from Monte Carlo sampling of the parameter covariance (``n_samples`` draws,
    seeded): each draw's eigenvalues are matched to the nominal ones (optimal assignment), a pair
    gives ``ω_n² = λ₁λ₂`` and ``2ζω_n = −(λ₁ + λ₂)`` (so a pair that splits into two real roots in a
    draw still has a value), and the interval is the central ``confidence`` percentile range, widened
    about the draws' median by c/z, c the fixed-b critical value of the lag window
    (``settings["critical_value"]``, with ``settings["covariance_bandwidth_fraction"]`` b = L/N and,
    for comparison, the window's spectral degrees of freedom ``settings["covariance_dof"]``,
    :func:`lag_window_dof`): the covariance is estimated from the one record. Standard errors are
    not widened.

The module takes records and arrays only; it never touches the simulator.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.signal import savgol_coeffs

from lab.errors import InsufficientDataError, RecordError
from lab.ident.fixed_b import bandwidth_fraction, critical_value
from lab.units import G0_M_S2
from lab.linear.model import LinearModel, default_units, from_matrices
from lab.linear.modes import analyse

__all__ = [
    "equation_error",
    "EquationErrorResult",
    "IdentifiedMode",
    "modes_with_intervals",
    "find_mode",
    "coloured_middle",
    "lag_window_dof",
    "whiteness",
    "STATE_CHANNELS",
    "INPUT_CHANNELS",
    "KINEMATIC_ROWS",
    "LONGITUDINAL_STATES",
    "LATERAL_STATES",
]

#: Model state name -> canonical record channel.
STATE_CHANNELS: dict[str, str] = {
    "u": "u_m_s", "v": "v_m_s", "w": "w_m_s",
    "p": "p_rad_s", "q": "q_rad_s", "r": "r_rad_s",
    "theta": "theta_rad", "phi": "phi_rad", "psi": "psi_rad",
    "alpha": "alpha_rad", "beta": "beta_rad", "h": "h_m",
    # a twin's differential propeller speed (engine state; lab.ident.pipeline adds it to the lateral model)
    "dn": "prop_speed_diff_rad_s",
}
#: Measured disturbance name -> canonical record channel: regressed in the estimated rows like an
#: input, but not part of the model (``disturbances=``). ``q_g``: the rotary pitch gust
#: reconstructed from the record (:mod:`lab.ident.gusts`).
DISTURBANCE_CHANNELS: dict[str, str] = {"q_g": "q_gust_est_rad_s"}
#: Model input name -> canonical record channel (Cook's η, ξ, ζ; the throttle lever 0..1).
INPUT_CHANNELS: dict[str, str] = {
    "eta": "elevator_rad", "xi": "aileron_rad", "zeta": "rudder_rad", "throttle": "throttle",
}
#: Kinematic rows fixed when ``kinematics="fixed"``: state -> {state it integrates: coefficient}.
KINEMATIC_ROWS: dict[str, dict[str, float]] = {"theta": {"q": 1.0}, "phi": {"p": 1.0}, "psi": {"r": 1.0}}

LONGITUDINAL_STATES = ("u", "w", "q", "theta")
LATERAL_STATES = ("v", "p", "r", "phi", "psi")
_ANGLES_TO_UNWRAP = ("psi",)
#: lag weights of the coloured-residual covariance (see "Standard errors" above)
COVARIANCE_TAPER = "bartlett"
#: its bandwidth in first crossings of the residuals' autocorrelation (:func:`_lag_window`)
COVARIANCE_LOBES = 8.0
#: and at most this many samples (besides N/4)
COVARIANCE_LONGEST_LAG = 1600


# ------------------------------------------------------------------------------------------------
# identified modes with intervals (shared with output error)
@dataclass(frozen=True)
class IdentifiedMode:
    """One identified mode with its uncertainty.

    Attributes
    ----------
    name : str
        As :func:`lab.linear.modes.analyse` names it (``short_period``, ``dutch_roll`` …).
    eigenvalue : complex
        λ [1/s] of the identified model, Im λ ≥ 0.
    oscillatory : bool
        A complex pair.
    wn_rad_s, zeta : float or None
        Undamped natural frequency [rad/s] and damping ratio [-] (pairs only).
    time_constant_s : float or None
        ``1/|λ|`` [s] (real roots only; ``None`` for a zero root).
    wn_ci_rad_s, zeta_ci, time_constant_ci_s, real_ci_1_s : tuple of float or None
        Central ``confidence`` intervals (low, high) from the Monte Carlo draws; ``real_ci_1_s`` is
        that of Re λ [1/s].
    wn_std_rad_s, zeta_std, time_constant_std_s : float or None
        Standard deviations of the draws.
    confidence : float
        Interval probability, e.g. 0.95.
    n_samples : int
        Monte Carlo draws used.
    description : str
        Why the root got its name.
    """

    name: str
    eigenvalue: complex
    oscillatory: bool
    wn_rad_s: float | None
    zeta: float | None
    time_constant_s: float | None
    wn_ci_rad_s: tuple[float, float] | None
    zeta_ci: tuple[float, float] | None
    time_constant_ci_s: tuple[float, float] | None
    real_ci_1_s: tuple[float, float] | None
    wn_std_rad_s: float | None
    zeta_std: float | None
    time_constant_std_s: float | None
    confidence: float
    n_samples: int
    description: str = ""

    def to_dict(self) -> dict:
        """JSON-able summary (eigenvalue as ``eigenvalue_re_im_1_s``: ``[re, im]`` in 1/s)."""
        def pair(v):
            return None if v is None else [float(v[0]), float(v[1])]

        return dict(name=self.name, eigenvalue_re_im_1_s=[float(self.eigenvalue.real), float(self.eigenvalue.imag)],
                    oscillatory=bool(self.oscillatory), wn_rad_s=self.wn_rad_s, zeta=self.zeta,
                    time_constant_s=self.time_constant_s, wn_ci_rad_s=pair(self.wn_ci_rad_s),
                    zeta_ci=pair(self.zeta_ci), time_constant_ci_s=pair(self.time_constant_ci_s),
                    real_ci_1_s=pair(self.real_ci_1_s), wn_std_rad_s=self.wn_std_rad_s,
                    zeta_std=self.zeta_std, time_constant_std_s=self.time_constant_std_s,
                    confidence=self.confidence, n_samples=self.n_samples, description=self.description)


def find_mode(modes: Sequence[IdentifiedMode], name: str) -> IdentifiedMode:
    """The first of ``modes`` called ``name`` (the result classes' ``mode()``); KeyError naming
    the modes there are otherwise."""
    for m in modes:
        if m.name == name:
            return m
    raise KeyError(f"no {name} mode; identified: {[m.name for m in modes]}")


def _interval(x: np.ndarray, confidence: float, widen: float = 1.0):
    x = x[np.isfinite(x)]
    if x.size < 2:
        return None, None
    lo, hi = np.percentile(x, [50 * (1 - confidence), 50 * (1 + confidence)])
    if widen != 1.0:
        mid = float(np.median(x))
        lo, hi = mid - widen * (mid - lo), mid + widen * (hi - mid)
    return (float(lo), float(hi)), float(np.std(x, ddof=1))


def _t_widening(confidence: float, dof: float | None) -> float:
    """t_ν / z at ``confidence`` (1 without a finite ``dof``)."""
    if dof is None or not np.isfinite(dof) or dof <= 0:
        return 1.0
    from scipy.stats import norm, t as student_t

    q = 0.5 * (1.0 + confidence)
    return float(student_t.ppf(q, dof) / norm.ppf(q))


def _z_widening(confidence: float, critical_value: float) -> float:
    """critical value / z at ``confidence``."""
    from scipy.stats import norm

    return float(critical_value) / float(norm.ppf(0.5 * (1.0 + confidence)))


def modes_with_intervals(model: LinearModel, A_samples: np.ndarray, *, confidence: float = 0.95,
                         dof: float | None = None, critical_value: float | None = None) -> tuple[IdentifiedMode, ...]:
    """Modes of ``model`` with intervals from Monte Carlo draws of its A matrix.

    Parameters
    ----------
    model : LinearModel
        The identified model (its modes are named by :func:`lab.linear.modes.analyse`).
    A_samples : ndarray, shape (S, n, n)
        Draws of A from the parameter distribution [model units].
    confidence : float
        Interval probability [-].
    dof : float, optional
        Equivalent degrees of freedom of the covariance the draws come from
        (:func:`lag_window_dof`): each interval is widened about the draws' median by
        t_ν / z (the Student-t quantile over the normal one) — the covariance is estimated from
        the record, and an interval on it is a t interval. The standard deviations stay those of
        the draws. Default: normal intervals.
    critical_value : float, optional
        The interval's critical value in place of t_ν: each interval is widened about the draws'
        median by ``critical_value / z`` (the fixed-b value of :func:`lab.ident.fixed_b.critical_value`,
        which equation error and output error give; ``inf`` gives unbounded intervals). Overrides
        ``dof``.

    Returns
    -------
    tuple of IdentifiedMode
        In the order of ``analyse(model).modes``.
    """
    analysis = analyse(model)
    widen = _t_widening(confidence, dof) if critical_value is None else _z_widening(confidence, critical_value)
    lam_nom = np.asarray(analysis.eigenvalues, dtype=complex)
    A_samples = np.asarray(A_samples, dtype=float)
    S = A_samples.shape[0]
    finite = np.all(np.isfinite(A_samples.reshape(S, -1)), axis=1)
    lam_s = np.full((S, lam_nom.size), np.nan + 0j)
    if finite.any():
        lam_s[finite] = np.linalg.eigvals(A_samples[finite])
    # order each draw's eigenvalues like the nominal ones (optimal assignment on |Δλ|)
    matched = np.full_like(lam_s, np.nan + 0j)
    for s in np.flatnonzero(finite):
        cost = np.abs(lam_nom[:, None] - lam_s[s][None, :])
        rows, cols = linear_sum_assignment(cost)
        matched[s, rows] = lam_s[s, cols]
    out = []
    used: set[int] = set()
    for mode in analysis.modes:
        lam = complex(mode.eigenvalue)
        order = np.argsort(np.abs(lam_nom - lam))
        i = next(int(k) for k in order if int(k) not in used)
        used.add(i)
        wn_ci = zeta_ci = tc_ci = None
        wn_sd = zeta_sd = tc_sd = None
        if mode.oscillatory:
            j = next(int(k) for k in np.argsort(np.abs(lam_nom - lam.conjugate())) if int(k) not in used)
            used.add(j)
            prod = np.real(matched[:, i] * matched[:, j])
            ssum = np.real(matched[:, i] + matched[:, j])
            with np.errstate(invalid="ignore", divide="ignore"):
                wn = np.sqrt(np.where(prod > 0, prod, np.nan))
                zeta = -ssum / (2 * wn)
            wn_ci, wn_sd = _interval(wn, confidence, widen)
            zeta_ci, zeta_sd = _interval(zeta, confidence, widen)
            real = 0.5 * ssum
        else:
            real = np.real(matched[:, i])
            if mode.time_constant_s is not None:
                with np.errstate(divide="ignore"):
                    tc = 1.0 / np.abs(real)
                tc_ci, tc_sd = _interval(tc, confidence, widen)
        real_ci, _ = _interval(real, confidence, widen)
        out.append(IdentifiedMode(
            name=mode.name, eigenvalue=lam, oscillatory=bool(mode.oscillatory), wn_rad_s=mode.wn_rad_s,
            zeta=mode.zeta, time_constant_s=mode.time_constant_s, wn_ci_rad_s=wn_ci, zeta_ci=zeta_ci,
            time_constant_ci_s=tc_ci, real_ci_1_s=real_ci, wn_std_rad_s=wn_sd, zeta_std=zeta_sd,
            time_constant_std_s=tc_sd, confidence=float(confidence), n_samples=int(S),
            description=mode.description))
    return tuple(out)


def _draws(mean: np.ndarray, cov: np.ndarray, n: int, seed) -> np.ndarray:
    """Gaussian draws from a (possibly semi-definite) covariance, via its eigen-decomposition."""
    rng = np.random.default_rng(seed)
    cov = 0.5 * (cov + cov.T)
    w, V = np.linalg.eigh(cov)
    L = V * np.sqrt(np.clip(w, 0.0, None))
    return mean[None, :] + rng.standard_normal((n, mean.size)) @ L.T


def lag_window_dof(n_samples: int, max_lag: int, taper: str = "bartlett") -> float:
    """Equivalent degrees of freedom ν of a lag-window (coloured-residual) covariance.

    The middle matrix is a lag-window estimate of the scores' spectrum at frequency zero from one
    record, and is itself uncertain: its variance is 2/ν of its square, ν = N / Σ_{|l|≤L} w_l²
    (the equivalent degrees of freedom of a lag-window spectral estimate, Priestley 1981, §6.2.3,
    at frequency zero: N/(2L+1) for the plain truncation). Reported beside the intervals
    (``settings["covariance_dof"]``), which no longer use it: a Student-t interval on ν counts the
    estimate's scatter but not its bias from the fitted residuals, which grows with the window; the
    intervals take the fixed-b critical value instead (:mod:`lab.ident.fixed_b`). Measured when
    they used it: over seeds 1000-1199 of the jetstream in light turbulence (truncated window of
    two first crossings, ν 12-18, instrumental variables) the normal intervals held the truth in
    181 (roll) and 165 (Dutch roll) of 200, the t intervals in 184 and 177.
    """
    L = int(max_lag)
    s = 1.0 + 2.0 * sum(_lag_weight(j, L, taper) ** 2 for j in range(1, L + 1))
    return float(n_samples) / s


# ------------------------------------------------------------------------------------------------
# helpers shared with output error: channels, sampling, trim, coloured-residual covariance
def _resolve_channels(names: Sequence[str], table: Mapping[str, str], extra: Mapping[str, str] | None,
                      what: str) -> list[str]:
    out = []
    for n in names:
        if extra and n in extra:
            out.append(extra[n])
        elif n in table:
            out.append(table[n])
        else:
            raise RecordError(f"no record channel for {what} {n!r}: known {what}s are {sorted(table)}; "
                              f"give channels={{{n!r}: '<channel>'}} to map it")
    return out


def quantised_uniform_dt(t: np.ndarray) -> float | None:
    """The sample interval [s] of a uniformly sampled record whose time stamps were rounded (a
    60 Hz logger stamping whole milliseconds writes intervals of 16 and 17 ms): the least-squares
    slope of t on the sample number, when every stamp is within 0.75 of the stamps' resolution
    (the step between the distinct intervals, at most a fifth of the interval; at most three
    distinct intervals) of that grid. None for a record that is not so (gaps, jitter)."""
    if t.size < 3:
        return None
    d = np.diff(t)
    # to the microsecond: stamps on an absolute clock (1.7e9 s) carry float noise of 1e-7 s
    uniq = np.unique(np.round(d, 6))
    if not 2 <= uniq.size <= 3:
        return None
    res = float(np.min(np.diff(uniq)))
    k = np.arange(t.size, dtype=float)
    slope, icpt = np.polyfit(k, t, 1)
    # a resolution of up to a fifth of the interval: whole milliseconds at 120 Hz (8 and 9 ms) are 12 % of it
    # (review: refused at the tenth this had been, while the same logger at 60 Hz was read)
    if not (slope > 0 and res <= 0.2 * slope):
        return None
    if np.max(np.abs(t - (icpt + slope * k))) > 0.75 * res:
        return None
    return float(slope)


def _uniform_dt(t: np.ndarray, what: str) -> float:
    """The record's sample interval [s]; one RecordError naming the worst step when it is not uniform.

    Within 1 % of the median step, or a uniform record with rounded time stamps
    (:func:`quantised_uniform_dt`). The one check for every method that needs uniform samples.
    """
    if t.size < 2:
        raise InsufficientDataError(f"{what} needs a record of several samples; it has {t.size}")
    d = np.diff(t)
    dt = float(np.median(d))
    if np.max(np.abs(d - dt)) > 0.01 * dt:
        q = quantised_uniform_dt(t)
        if q is not None:          # a uniform record with rounded time stamps
            return q
        i = int(np.argmax(np.abs(d - dt)))
        raise RecordError(f"{what} needs uniformly sampled data; the sample interval varies from "
                          f"{d.min():.6g} s to {d.max():.6g} s (median {dt:.6g} s; worst at t = {t[i]:.6g} s). "
                          "Resample the record first (record.resample(rate_hz); flightlab identify --resample-hz)")
    return dt


def _input_start_index(U: np.ndarray) -> int:
    """First sample at which any input leaves its initial value (by > 1 % of its range)."""
    if U.size == 0:
        return 0
    dev = np.abs(U - U[0])
    tol = np.maximum(0.01 * np.ptp(U, axis=0), 1e-9)
    moved = np.any(dev > tol, axis=1)
    return int(np.argmax(moved)) if moved.any() else U.shape[0]


def _trim_values(t: np.ndarray, X: np.ndarray, U: np.ndarray, names: Sequence[str],
                 trim_window_s: float | None, trim: Mapping[str, float] | None):
    """Trim values of the columns of [X, U] and a note of how they were found."""
    data = np.hstack([X, U])
    if trim_window_s is not None:
        if not (np.isfinite(trim_window_s) and trim_window_s > 0):
            raise InsufficientDataError(f"trim_window_s must be a positive time [s], got {trim_window_s!r}")
        mask = t <= t[0] + trim_window_s
        values = data[mask].mean(axis=0)
        how = f"mean of the first {trim_window_s:g} s ({int(mask.sum())} samples)"
    else:
        k = _input_start_index(U)
        if k >= 2:
            values = data[:k].mean(axis=0)
            how = f"mean of the {k} samples before the input starts at t = {t[k] if k < t.size else t[-1]:.3f} s"
        else:
            values = data[0].copy()
            how = "first sample (the input starts at once: no quiet window before it)"
    values = dict(zip(names, (float(v) for v in values)))
    if trim:
        for key, v in trim.items():
            if key not in values:
                raise RecordError(f"trim given for {key!r}, which is not one of the identification channels "
                                  f"{list(values)}")
            values[key] = float(v)
        how += f"; given for {', '.join(trim)}"
    return values, how


def _lag_cap(n_samples: int, longest: int) -> int:
    """The longest lag window [samples] :func:`_lag_window` gives: N/4, at most ``longest``."""
    return int(max(1, min(int(n_samples) // 4, longest)))


def _lag_window(e: np.ndarray, minimum: int = 1, lobes: float = 2.0, longest: int = 400) -> int:
    """Bandwidth L [samples] of the lag window for the coloured-residual covariance.

    ``lobes`` times the largest lag at which a residual's autocorrelation first enters the
    ±1.96/√N band (twice: the first negative lobe is included), at least ``minimum``, at most N/4
    and ``longest``.
    """
    e = np.atleast_2d(np.asarray(e, float).T).T
    N = e.shape[0]
    band = 1.96 / math.sqrt(N)
    cap = _lag_cap(N, longest)
    first = 1
    for j in range(e.shape[1]):
        rho = _autocorrelation(e[:, j], cap)
        inside = np.flatnonzero(np.abs(rho[1:]) < band)
        first = max(first, int(inside[0]) + 1 if inside.size else cap)
    return int(min(max(int(round(lobes * first)), minimum), cap))


def _lag_weight(lag: int, max_lag: int, taper: str) -> float:
    return 1.0 if taper == "none" else 1.0 - lag / (max_lag + 1.0)


def coloured_middle(S: np.ndarray, e: np.ndarray, max_lag: int, taper: str = "bartlett") -> np.ndarray:
    """Middle matrix ``Σ_l w_l Σ_i S_iᵀ R_vv(l) S_{i+l}`` of the coloured-residual covariance.

    Morelli & Klein's correction ``Cov = M⁻¹ [Σ_i Σ_j S_iᵀ R_vv(i−j) S_j] M⁻¹`` with the residual
    auto- and cross-correlation ``R_vv(l) = (1/N) Σ_k v_k v_{k+l}ᵀ`` taken over ``|l| ≤ max_lag`` with
    Bartlett weights ``w_l = 1 − |l|/(max_lag+1)`` (Newey & West 1987; ``taper="none"``: a plain
    truncation, which holds a colour of known finite support, such as a FIR smoothing filter's, at
    full weight, but is not positive definite and has no fixed-b interval past b = L/N ≈ 0.12:
    :mod:`lab.ident.fixed_b`).
    Summing over *all* lags, as
    the book writes it, is biased low: fitted residuals are orthogonal to the sensitivities, and
    the far lags then cancel the near ones (with white residuals it came out 25 % below the
    Cramér–Rao bound in the tests); the lag window keeps the bound right for white residuals and
    the colour within ``max_lag``.

    Parameters
    ----------
    S : ndarray, shape (N, p, P)
        Sensitivities of the p residual channels to the P parameters (regressors for equation
        error, zero outside each equation's own block), already weighted.
    e : ndarray, shape (N, p)
        Residuals, weighted alike.
    max_lag : int
        Bandwidth L [samples].
    taper : {"bartlett", "none"}
        Lag weights.
    """
    N, p, P = S.shape
    L = int(max_lag)
    nfft = 1 << int(math.ceil(math.log2(N + L + 1)))
    # R_vv(l)[a, b] = (1/N) Σ_k e_{k,a} e_{k+l,b} for every lag, by FFT (no loop over lags)
    E = np.fft.rfft(e, nfft, axis=0)
    R_all = np.fft.irfft(np.conj(E)[:, :, None] * E[:, None, :], nfft, axis=0) / N   # (nfft, p, p)
    r = np.zeros((nfft, p, p))
    r[0] = R_all[0]
    for lag in range(1, L + 1):
        w = _lag_weight(lag, L, taper)
        r[lag] = w * R_all[lag].T
        r[nfft - lag] = w * R_all[lag]
    # Σ_i Σ_j S_iᵀ r(i−j) S_j as one sum over frequencies (one matrix product, whatever L is)
    Psi = np.fft.fft(r, axis=0)
    F = np.fft.fft(S, nfft, axis=0)
    G = np.einsum("fab,fbk->fak", Psi, F)
    out = np.real(np.conj(F).reshape(-1, P).T @ G.reshape(-1, P)) / nfft
    return 0.5 * (out + out.T)


def _coloured_middle_shared_regressors(Z: np.ndarray, e: np.ndarray, max_lag: int, taper: str) -> np.ndarray:
    """:func:`coloured_middle` when every equation has the same regressors Z (N × k): Σ_l w_l R(l) ⊗ C_Z(l)."""
    N, k = Z.shape
    p = e.shape[1]
    out = np.zeros((p * k, p * k))
    for lag in range(int(max_lag) + 1):
        R = e[:N - lag].T @ e[lag:] / N
        Cz = Z[:N - lag].T @ Z[lag:]
        M = np.kron(R, Cz)
        out += M if lag == 0 else _lag_weight(lag, max_lag, taper) * (M + M.T)
    return 0.5 * (out + out.T)


def _autocorrelation(e: np.ndarray, max_lag: int) -> np.ndarray:
    e = e - e.mean()
    N = e.size
    nfft = 1 << int(math.ceil(math.log2(2 * N)))
    F = np.fft.rfft(e, nfft)
    r = np.fft.irfft(np.abs(F) ** 2, nfft)[: max_lag + 1]
    return r / r[0] if r[0] > 0 else np.zeros(max_lag + 1)


def whiteness(e: np.ndarray, max_lag: int = 50) -> dict:
    """Residual whiteness: autocorrelation out to ``max_lag`` samples and the share outside ±1.96/√N.

    White residuals have about 5 % of lags outside the band; strongly coloured ones most of them.
    """
    max_lag = int(min(max_lag, e.size - 1))
    rho = _autocorrelation(np.asarray(e, float), max_lag)
    band = 1.96 / math.sqrt(e.size)
    outside = float(np.mean(np.abs(rho[1:]) > band)) if max_lag > 0 else 0.0
    return dict(autocorrelation=rho.tolist(), band=band, fraction_outside_band=outside, max_lag=max_lag)


# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EquationErrorResult:
    """Result of :func:`equation_error`.

    Attributes
    ----------
    model : LinearModel
        The identified concise model ``ẋ = A x + B u`` in perturbations (SI, radians).
    states, inputs : tuple of str
        Model names; ``channels`` maps each to its record channel.
    A, B : ndarray
        Estimates; ``A_se``, ``B_se`` their standard errors (colouring-corrected; 0 where fixed).
    estimated_A, estimated_B : ndarray of bool
        Which entries were estimated (False: kinematic rows fixed).
    bias, bias_se : ndarray
        Equation biases ``c_i`` [state unit/s] (NaN for fixed rows) and their standard errors.
    r_squared : dict
        Coefficient of determination of each estimated equation (state name -> R²).
    colouring_factor : dict
        Corrected / white standard error ratio per equation (≥ 1 means coloured residuals).
    condition_number : float
        Of the column-normalised regressor matrix.
    parameter_names : tuple of str
        ``"A[w,q]"``, ``"B[q,eta]"``, ``"bias[w]"`` … in the order of ``covariance``.
    parameters, covariance : ndarray
        Estimated parameters and their (colouring-corrected) covariance.
    trim : dict
        Trim (reference) value of every channel used [channel unit].
    modes : tuple of IdentifiedMode
        Modes with intervals.
    residual_whiteness : dict
        :func:`whiteness` of each estimated equation's residual.
    settings : dict
        Smoothing, window, regressor filter, kinematics, samples used, trim note.
    disturbances : tuple of str
        Measured disturbances regressed (``disturbances=``); ``D``, ``D_se`` their coefficients
        and standard errors per state row (n x len(disturbances); zero in the fixed rows).
    t_s : ndarray
        Times of the samples used in the regression [s].
    input_delay_s : dict
        ``"<state>,<input>"`` -> (delay τ [s], its standard error [s]) for each input of
        ``input_delays=`` in each estimated row (positive: the input acts later than recorded).
    """

    model: LinearModel
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    channels: dict
    A: np.ndarray
    B: np.ndarray
    A_se: np.ndarray
    B_se: np.ndarray
    estimated_A: np.ndarray
    estimated_B: np.ndarray
    bias: np.ndarray
    bias_se: np.ndarray
    r_squared: dict
    colouring_factor: dict
    condition_number: float
    parameter_names: tuple[str, ...]
    parameters: np.ndarray
    covariance: np.ndarray
    trim: dict
    modes: tuple[IdentifiedMode, ...]
    residual_whiteness: dict
    settings: dict
    t_s: np.ndarray = field(repr=False)
    notes: tuple[str, ...] = ()
    disturbances: tuple[str, ...] = ()
    D: np.ndarray | None = field(default=None, repr=False)
    D_se: np.ndarray | None = field(default=None, repr=False)
    input_delay_s: dict = field(default_factory=dict)

    def mode(self, name: str) -> IdentifiedMode:
        """The first identified mode called ``name``."""
        return find_mode(self.modes, name)

    def table(self):
        """Parameters as a :class:`pandas.DataFrame`: value, standard error, |t| = |value|/se."""
        import pandas as pd

        se = np.sqrt(np.clip(np.diag(self.covariance), 0, None))
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.abs(self.parameters) / se
        return pd.DataFrame({"value": self.parameters, "std_error": se, "abs_t": t},
                            index=list(self.parameter_names))

    def to_dict(self) -> dict:
        """JSON-able summary."""
        return dict(
            method="equation_error", states=list(self.states), inputs=list(self.inputs),
            channels=dict(self.channels), state_units=list(self.model.state_units),
            input_units=list(self.model.input_units), A=self.A.tolist(), B=self.B.tolist(),
            A_se=self.A_se.tolist(), B_se=self.B_se.tolist(),
            estimated_A=self.estimated_A.tolist(), estimated_B=self.estimated_B.tolist(),
            bias=[None if not np.isfinite(b) else float(b) for b in self.bias],
            bias_se=[None if not np.isfinite(b) else float(b) for b in self.bias_se],
            r_squared=dict(self.r_squared), colouring_factor=dict(self.colouring_factor),
            condition_number=self.condition_number, trim=dict(self.trim),
            modes=[m.to_dict() for m in self.modes],
            residual_whiteness={k: {kk: vv for kk, vv in v.items() if kk != "autocorrelation"}
                                for k, v in self.residual_whiteness.items()},
            settings=dict(self.settings), notes=list(self.notes),
            **({"input_delay_s": {k: {"delay_s": v[0], "std_error_s": v[1]} for k, v in self.input_delay_s.items()}}
               if self.input_delay_s else {}))


# ------------------------------------------------------------------------------------------------
def _sg_kernels(window: int, polyorder: int, dt: float):
    """Savitzky–Golay derivative kernel g and the kernel w of k = ∫g (trapezoidal), both for np.convolve."""
    g = savgol_coeffs(window, polyorder, deriv=1, delta=dt, use="conv")
    s0 = savgol_coeffs(window, polyorder, deriv=0, use="conv")
    # convolution form: y_n = Σ_j g[j+M] x_{n-j}, j = -M..M. k(τ) = Σ_{i<=j} g_i on [j dt, (j+1) dt).
    K = np.cumsum(g)                         # K_j for j = -M..M (K_M = 0 up to round-off)
    K[-1] = 0.0
    Kprev = np.concatenate([[0.0], K[:-1]])
    w = 0.5 * dt * (K + Kprev)               # weight of x_{n-m}, m = -M..M (trapezoid)
    w_zoh = dt * Kprev                       # an input held from each sample to the next
    return g, s0, w, w_zoh


#: The largest input delay, in sample intervals, that ``input_delays``' first-order term is left
#: to absorb for an input that moves in steps, as the lab's manoeuvres and most flight-test
#: multisteps do: past it the other channels are aligned to the inputs (``input_alignment_passes``)
#: and, if the passes run out, a note says so. The c172p's roll records (60 Hz, light turbulence,
#: order-6 prewhitened instrumental variables, seeds 1000-1029, unskewed −0.21 ± 1.32 % with the
#: simulator's own −0.16 ms): the aileron shifted by linear interpolation (which also smooths it)
#: by 0.02 of a sample moved T by −0.6 % with the first-order delay alone (−1.6 % without it), by
#: 0.1 −2.4 % (−7.0 %), by 0.5 +6.2 % (−14.5 %; the delay read 11.7 ms of 8.3). With the other
#: channels shifted instead (a cubic spline) and aligned back: 2 and −3 samples (33 and 50 ms,
#: exact shifts) read −0.03 ± 1.30 % and −0.33 ± 1.31 %, the delay 33.57 and 49.89 ms; 0.2 and 0.5
#: of a sample +1.4 % and +3.2 % (the test's own interpolation and the alignment's, twice).
INPUT_DELAY_FIRST_ORDER_SAMPLES = 0.05


def _is_count(value, lo: int, hi: int | None) -> bool:
    """Whether ``value`` is a whole number in [lo, hi] (``hi`` None: no upper bound)."""
    try:
        ok = int(value) == value
    except (TypeError, ValueError):
        return False
    return bool(ok) and value >= lo and (hi is None or value <= hi)


def _aligned_to_inputs(record, shift_s: float, keep: Sequence[str]):
    """``record`` with every channel but ``keep`` (the inputs) shifted ``shift_s`` earlier,
    x(t) -> x(t + shift_s), by cubic-spline interpolation (held at the ends): an input that acts
    ``shift_s`` later than recorded then acts when recorded. The smooth channels are shifted,
    not the stepped input, whose interpolation would smooth its edges; a cubic spline, not a
    straight line, because linear interpolation half a sample off is a two-point average."""
    from scipy.interpolate import CubicSpline

    from lab.records import FlightRecord

    frame = record.to_frame()
    t = record.t_s
    for c in record.channels:
        if c in keep:
            continue
        x = frame[c].to_numpy()
        if not np.issubdtype(x.dtype, np.number):
            continue
        x = x.astype(float)
        tq = np.clip(t + shift_s, t[0], t[-1])
        if c == "psi_rad":                       # a heading wraps at ±π: shift it unwrapped
            frame[c] = np.angle(np.exp(1j * CubicSpline(t, np.unwrap(x))(tq)))
        elif np.all(np.isfinite(x)):
            frame[c] = CubicSpline(t, x)(tq)
    return FlightRecord(frame, dict(record.meta))


def _yule_walker_polynomial(e: np.ndarray, order: int) -> np.ndarray | None:
    """a(q⁻¹) = [1, a_1 … a_k] of the order-``order`` autoregression of ``e`` by Yule-Walker (the
    biased autocovariance, so the polynomial is stable), for :func:`_conv_valid` as a causal filter
    (y_n = Σ a_i x_{n-i}); None when ``e`` is too short or degenerate."""
    from scipy.linalg import solve_toeplitz

    e = np.asarray(e, float) - np.mean(e)
    if e.size <= 4 * order:
        return None
    r = np.array([e[:e.size - k] @ e[k:] for k in range(order + 1)]) / e.size
    if not r[0] > 0:
        return None
    try:
        phi = solve_toeplitz(r[:-1], r[1:])
    except np.linalg.LinAlgError:
        return None
    a = np.concatenate([[1.0], -phi])
    return a if np.all(np.isfinite(a)) else None


def _conv_valid(X: np.ndarray, h: np.ndarray) -> np.ndarray:
    return np.column_stack([np.convolve(X[:, j], h, mode="valid") for j in range(X.shape[1])]) \
        if X.shape[1] else np.zeros((X.shape[0] - h.size + 1, 0))


def _collinear_message(Zn: np.ndarray, names: Sequence[str], cond: float, max_condition: float) -> str:
    _, s, Vt = np.linalg.svd(Zn, full_matrices=False)
    groups = []
    for k in range(s.size - 1, -1, -1):
        if s[0] / max(s[k], 1e-300) <= max_condition:
            break
        v = np.abs(Vt[k])
        members = [names[i] for i in np.flatnonzero(v > 0.25 * v.max())]
        groups.append("{" + ", ".join(members) + "}")
    return (f"the regressors are nearly collinear: condition number {cond:.3g} of the column-normalised "
            f"regressor matrix exceeds {max_condition:.3g}; collinear group(s): {'; '.join(groups)}. "
            "The record has too little independent excitation of these; fly a richer input (3-2-1-1, "
            "several surfaces, longer record), drop a state or input, or fix the derivative")


def _simulated_instruments(A, B, dU, dt, regressor_filter, smoothing, win, w, s0, horizon_s=None):
    """The model's state response to the inputs alone (zero initial perturbation, zero-order hold,
    :func:`lab.ident.output_error.simulate_discrete`), filtered as the regressors are; None when it
    diverges (grows past 1e6 or non-finite). With ``horizon_s``, the response to the last
    ``horizon_s`` seconds of input only (the impulse response truncated there)."""
    from lab.ident.output_error import discretise, simulate_discrete   # output_error imports this module

    with np.errstate(over="ignore", invalid="ignore"):
        Phi, G0, G1 = discretise(A, B, dt, "zoh")
        if not np.all(np.isfinite(Phi)):
            return None
        if horizon_s is None:
            X = simulate_discrete(Phi, G0, G1, dU, np.zeros(A.shape[0]))
        else:
            from scipy.signal import fftconvolve

            H = max(2, int(round(horizon_s / dt)) + 1)   # h[0] = 0: H taps hold (H - 1) dt of memory
            n, m = B.shape
            h = np.empty((H, n, m))               # h[j] = Φ^(j-1) Γ0 for j >= 1, h[0] = 0
            h[0] = 0.0
            P = G0.copy()
            for j in range(1, H):
                h[j] = P
                P = Phi @ P
            N = dU.shape[0]
            X = np.zeros((N, n))
            for a in range(n):
                for b in range(m):
                    X[:, a] += fftconvolve(dU[:, b], h[:, a, b])[:N]
    if not np.all(np.isfinite(X)) or np.max(np.abs(X)) > 1e6:
        return None                               # diverging: the instruments would be useless
    N = dU.shape[0]
    if smoothing != "savgol":
        return X
    if regressor_filter == "consistent":
        return _conv_valid(X, w)
    if regressor_filter == "smooth":
        return _conv_valid(X, s0)
    return X[win // 2:N - win // 2]


#: Translational state -> accelerometer channel of its equation (``translational="accelerometer"``).
ACCELEROMETER_CHANNELS: dict[str, str] = {"u": "ax_m_s2", "w": "az_m_s2", "v": "ay_m_s2"}
_ATTITUDE_STATES = ("theta", "phi", "psi")


#: The keys of an operating point (:func:`equation_error`'s ``operating_point``).
OPERATING_POINT_KEYS = ("V_tas_m_s", "alpha_rad", "theta_rad", "p_rad_s", "q_rad_s", "r_rad_s")
#: the operating point's body rates at trim (0 in steady straight flight) [rad/s]
OPERATING_POINT_RATES = ("p_rad_s", "q_rad_s", "r_rad_s")
#: largest body rate an operating point takes [rad/s]: a steady test point's (a 2 g level turn
#: at 50 m/s pitches at 0.34 rad/s)
OPERATING_POINT_MAX_RATE_RAD_S = 1.0
_SURFACE_INPUTS = ("eta", "xi", "zeta")


def operating_point_value_ok(key: str, value: float) -> bool:
    """Whether ``value`` can be the operating point's ``key``: a finite positive true airspeed
    [m/s], a finite angle within ±90° [rad], or a finite body rate within
    ±:data:`OPERATING_POINT_MAX_RATE_RAD_S` [rad/s]."""
    if not math.isfinite(value):
        return False
    if key == "V_tas_m_s":
        return value > 0
    if key in OPERATING_POINT_RATES:
        return abs(value) <= OPERATING_POINT_MAX_RATE_RAD_S
    return abs(value) < math.pi / 2


def operating_point_value_wanted(key: str) -> str:
    """What :func:`operating_point_value_ok` accepts for ``key``, for an error message."""
    if key == "V_tas_m_s":
        return "a positive true airspeed [m/s]"
    if key in OPERATING_POINT_RATES:
        return f"a body rate within ±{OPERATING_POINT_MAX_RATE_RAD_S:g} rad/s (0 in steady straight flight)"
    return "an angle within ±90° [rad]"


def _running_mean(x: np.ndarray, half: int) -> np.ndarray:
    """Centred running mean of ``x`` over ``2 half + 1`` samples, the window shrinking at the ends."""
    cs = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.arange(x.size)
    lo, hi = np.maximum(idx - half, 0), np.minimum(idx + half + 1, x.size)
    return (cs[hi] - cs[lo]) / (hi - lo)


def check_operating_point(op: Mapping[str, float] | None) -> dict:
    """The checked ``operating_point`` of :func:`equation_error` (absent keys None).

    Raises
    ------
    lab.errors.RecordError
        For an unknown key, a non-positive speed or an angle outside ±90°.
    """
    op = dict(op or {})
    unknown = [k for k in op if k not in OPERATING_POINT_KEYS]
    if unknown:
        raise RecordError(f"operating_point has unknown key(s) {', '.join(map(repr, unknown))}; it takes "
                          f"{', '.join(OPERATING_POINT_KEYS)}")
    out = {}
    for k in OPERATING_POINT_KEYS:
        v = op.get(k)
        if v is None:
            out[k] = None
            continue
        try:
            v = float(v)
        except (TypeError, ValueError):
            v = float("nan")
        if not operating_point_value_ok(k, v):
            raise RecordError(f"operating_point[{k!r}] must be {operating_point_value_wanted(k)}, got {op.get(k)!r}")
        out[k] = v
    return out


def _accelerometer_form(record, t, U, states, x_ch, trim_vals, fixed_rows, op=None) -> dict:
    """The air-data (accelerometer) form of the translational equations.

    Linearised about wings-level trim (no sideslip velocity, φ_e = 0; Cook 4.20 and the body-axis
    kinematics; U_e, W_e, θ_e from ``op`` when given, else the means before the input),
    with f the specific force the accelerometers sense:

        Δu̇ = Δf_x − W_e Δq − g cos θ_e Δθ,   Δẇ = Δf_z + U_e Δq − g sin θ_e Δθ,
        Δv̇ = Δf_y + W_e Δp − U_e Δr + g cos θ_e Δφ,
        Δθ̇ = Δq,   Δφ̇ = Δp + tan θ_e Δr,   Δψ̇ = Δr / cos θ_e,
        Δḣ = sin θ_e Δu − cos θ_e Δw + (U_e cos θ_e + W_e sin θ_e) Δθ.

    The aerodynamic and thrust part ``Δf`` is regressed on the air-relative velocities, the body
    rates and the controls (no attitudes: gravity is known), the kinematic and gravity terms are
    added as known. Returns the filtered-to-be specific-force perturbations, the coupling matrix,
    the exact kinematic rows and the columns regressed.
    """
    bad = [s for s in states if s in ("alpha", "beta")]
    if bad:
        raise RecordError(f"translational='accelerometer' is written for the body-axis velocity states u, w, v; "
                          f"the states include {', '.join(bad)}. Use u/w/v (or translational='derivative')")
    force = [i for i, s in enumerate(states) if s in ACCELEROMETER_CHANNELS]
    if not force:
        raise RecordError("translational='accelerometer' needs a translational state (u, w or v) among the states")
    f_ch = [ACCELEROMETER_CHANNELS[states[i]] for i in force]
    need = list(f_ch) + [c for c in ("u_m_s", "w_m_s", "theta_rad") if c not in x_ch]
    record.require(*need)
    k = _input_start_index(U)
    quiet = slice(0, k) if k >= 2 else slice(0, 1)

    def trim_of(channel):
        if channel in trim_vals:
            return float(trim_vals[channel])
        return float(np.mean(np.asarray(record[channel], float)[quiet]))

    U_e, W_e, th_e = trim_of("u_m_s"), trim_of("w_m_s"), trim_of("theta_rad")
    op = op or {}
    if op.get("V_tas_m_s") is not None or op.get("alpha_rad") is not None:
        # the test point's trim, known better than a second of gusty samples shows it
        V = op["V_tas_m_s"] if op.get("V_tas_m_s") is not None else math.hypot(U_e, W_e)
        a = op["alpha_rad"] if op.get("alpha_rad") is not None else math.atan2(W_e, U_e)
        U_e, W_e = V * math.cos(a), V * math.sin(a)
    if op.get("theta_rad") is not None:
        th_e = op["theta_rad"]
    F = np.column_stack([np.asarray(record[c], float) for c in f_ch])
    if not np.all(np.isfinite(F)):
        raise RecordError(f"accelerometer channel(s) {', '.join(f_ch)} hold NaN or infinite samples; drop or fill "
                          "them before identification")
    dF = F - F[quiet].mean(axis=0)
    n = len(states)
    idx = {s: i for i, s in enumerate(states)}
    C = np.zeros((n, n))
    g, ct, st = G0_M_S2, math.cos(th_e), math.sin(th_e)
    terms = {"u": {"q": -W_e, "theta": -g * ct}, "w": {"q": U_e, "theta": -g * st},
             "v": {"p": W_e, "r": -U_e, "phi": g * ct}}
    for i in force:
        for col, c in terms[states[i]].items():
            if col in idx:
                C[i, idx[col]] = c
    exact = {"theta": {"q": 1.0}, "phi": {"p": 1.0, "r": math.tan(th_e)}, "psi": {"r": 1.0 / ct},
             # the height rate, ḣ = u sin θ − w cos θ (wings level): the phugoid's density-gradient coupling
             "h": {"u": st, "w": -ct, "theta": U_e * ct + W_e * st}}
    rows = {}
    for i, s in enumerate(states):
        if s in exact:
            rows[i] = {idx[src]: c for src, c in exact[s].items() if src in idx}
    rows.update({i: r for i, r in fixed_rows.items() if i not in rows})
    reg = [j for j, s in enumerate(states) if s not in _ATTITUDE_STATES]
    note = (f"translational equations from the accelerometers ({', '.join(f_ch)}), regressed on the air-relative "
            f"velocities, rates and controls; known terms added with U_e = {U_e:.4g} m/s, W_e = {W_e:.4g} m/s, "
            f"theta_e = {math.degrees(th_e):.4g} deg")
    return dict(dF=dF, coupling=C, fixed_rows=rows, regressor_states=reg,
                force_rows={i: k for k, i in enumerate(force)}, note=note,
                trim={"U_e_m_s": U_e, "W_e_m_s": W_e, "theta_e_rad": th_e})


def _gyro_offsets(record, t: np.ndarray, channel_of: Mapping[str, str]) -> dict:
    """Each rate gyro's offset [rad/s] as the attitudes show it over the record: the record's mean
    of the Euler-angle rate the body rates imply (Cook 2.14) against the attitude's change over it.
    Keys ``p``, ``q``, ``r`` where the record has the rate and the attitude it integrates to
    (``phi``, ``theta``, ``psi``; a missing bank is taken level, a missing other rate zero)."""
    def ch(name, default):
        c = channel_of.get(name, default)
        return np.asarray(record[c], float) if c in record else None

    p, q, r = ch("p", "p_rad_s"), ch("q", "q_rad_s"), ch("r", "r_rad_s")
    phi, th, psi = ch("phi", "phi_rad"), ch("theta", "theta_rad"), ch("psi", "psi_rad")
    n = t.size
    if n < 3:
        return {}
    k = max(1, min(n // 10, int(round(0.5 / max(float(np.median(np.diff(t))), 1e-9)))))
    # The attitude's change is read between its means over the first and the last k samples (the
    # attitude's noise averaged), which is the sum of its steps weighted by c_j: 0 → 1 across the
    # first window, 1 between, 1 → 0 across the last. The Euler-angle rates are averaged with
    # the same weights (trapezoids between samples): a noise-free record then reads no offset
    # whatever its rates at the ends (the uniform mean read the jetstream's roll record, ending
    # mid-roll, +0.0017 rad/s on p and +0.0011 on r).
    j = np.arange(n - 1)
    c = (np.minimum(k, n - 1 - j) - np.maximum(0, k - 1 - j)) / k
    cdt = c * np.diff(t)
    span = float(np.sum(cdt))
    if span <= 0:
        return {}

    def mean_w(y):
        return float(np.sum(cdt * 0.5 * (y[1:] + y[:-1]))) / span

    def rate_of(x):
        return float(np.sum(c * np.diff(np.unwrap(x)))) / span

    zero = np.zeros(n)
    sphi, cphi = (np.sin(phi), np.cos(phi)) if phi is not None else (zero, zero + 1.0)
    qz, rz = (q if q is not None else zero), (r if r is not None else zero)
    out = {}
    if q is not None and th is not None:
        out["q"] = (mean_w(q * cphi - rz * sphi) - rate_of(th)) / mean_w(cphi)
    if p is not None and phi is not None and th is not None:
        out["p"] = mean_w(p + (qz * sphi + rz * cphi) * np.tan(th)) - rate_of(phi)
    if r is not None and psi is not None and th is not None:
        ct = np.cos(th)
        out["r"] = (mean_w((qz * sphi + r * cphi) / ct) - rate_of(psi)) / mean_w(cphi / ct)
    # (an attitude channel with gaps gives no offset, and its rate keeps the quiet window's reference)
    return {k: v for k, v in out.items() if math.isfinite(v)}


def equation_error(record, *, axes: str = "longitudinal", states: Sequence[str] | None = None,
                   inputs: Sequence[str] | None = None, smoothing: str = "savgol", window_s: float = 1.0,
                   polyorder: int = 3, regressor_filter: str | None = None, input_hold: str = "zoh",
                   kinematics: str = "fixed", translational: str = "derivative",
                   instruments: str = "none", iv_iterations: int = 1, iv_horizon_s: float | None = None,
                   iv_own_instruments: Sequence[str] = (),
                   prewhiten_order: int = 0, prewhiten_state: str | None = None,
                   input_delays: Sequence[str] = (), input_alignment_passes: int = 6,
                   _input_alignment_s: float = 0.0,
                   speed_scaling: bool | None = None, operating_point: Mapping[str, float] | None = None,
                   trim_window_s: float | None = None, trim: Mapping[str, float] | None = None,
                   channels: Mapping[str, str] | None = None, disturbances: Sequence[str] | None = None,
                   max_condition: float = 1e3, row_regressors: Mapping[str, Sequence[str]] | None = None,
                   n_samples: int = 2000, confidence: float = 0.95, seed: int | None = 0,
                   name: str | None = None) -> EquationErrorResult:
    """Identify the concise derivatives of a decoupled model by equation error (least squares).

    Parameters
    ----------
    record : FlightRecord
        Uniformly sampled record with the state and input channels (``u_m_s, w_m_s, q_rad_s,
        theta_rad, elevator_rad`` …).
    axes : {"longitudinal", "lateral"}
        Picks the default state and input sets (Cook): ``[u, w, q, theta]`` / ``[eta(, throttle)]``
        or ``[v, p, r, phi, psi]`` / ``[xi, zeta]``.
    states, inputs : sequence of str, optional
        Model names to use instead, e.g. ``["u", "alpha", "q", "theta"]``, ``["beta", "p", "r", "phi"]``.
        Names map to channels by :data:`STATE_CHANNELS` / :data:`INPUT_CHANNELS` (or ``channels``).
    smoothing : {"savgol", "spline"}
        Numerical differentiation (see the module notes).
    window_s : float
        Savitzky–Golay window [s] (rounded to an odd number of samples); default 1 s.
    polyorder : int
        Savitzky–Golay polynomial order; default 3.
    regressor_filter : {"consistent", "smooth", "none"}, optional
        How the regressors are filtered; default ``"consistent"`` for Savitzky–Golay and
        ``"smooth"`` (spline values) for the spline.
    input_hold : {"zoh", "linear"}
        What the inputs do between samples, for the consistent filter's quadrature: held from each
        sample to the next (default, as the discrete output-error model assumes, and right for the
        lab's records, whose surfaces are interval means) or linear (a data system's point
        samples; :func:`lab.ident.pipeline.identify_mode` chooses by the record,
        :func:`lab.ident.pipeline.record_surface_hold`).
    kinematics : {"fixed", "estimated"}
        Fix the rows ``θ̇ = q``, ``φ̇ = p``, ``ψ̇ = r`` (default) or estimate them.
    translational : {"derivative", "accelerometer"}
        How the translational equations (``u``, ``w``, ``v``) are formed: from the differentiated
        velocities (default), or from the accelerometers (the air-data form, see the module notes:
        unbiased in turbulence). ``"accelerometer"`` needs ``ax_m_s2, az_m_s2`` (``ay_m_s2``),
        the velocity states ``u, w`` / ``v`` (not α, β) and the ``theta_rad`` channel.
    disturbances : sequence of str, optional
        Measured disturbances regressed in every estimated row beside the states and inputs
        (:data:`DISTURBANCE_CHANNELS`, or ``channels``), e.g. ``["q_g"]``, the rotary pitch gust
        reconstructed by :func:`lab.ident.gusts.with_rotary_pitch_gust`. Their coefficients are
        in the result's ``D`` / ``D_se`` and not in the model (they are not controls): the modes
        are those of A. Filtered like the states (the trapezoidal kernel), scaled like the rates by
        the speed scaling; with instruments, each is its own instrument.
    instruments : {"none", "simulated"}
        ``"simulated"``: after least squares, ``iv_iterations`` passes of instrumental variables
        with the identified model's response to the measured inputs as instruments (see the
        module notes): consistent under process noise (turbulence), at the price of variance.
    iv_iterations : int
        Instrumental-variable passes (each re-simulates with the previous estimate); default 1.
        More passes do not settle in turbulence: on a c172p short period in light turbulence one
        pass read +0.3 % / ζ +0.016, three -0.6 % / +0.028, five -3.7 % / +0.067, and over ten
        campaign seeds three passes left one seed at -6.2 % / +0.093 (one pass: worst 3.7 % /
        0.016).
    speed_scaling : bool, optional
        Regress the accelerometer form's aerodynamic terms with the air-relative velocities and the
        rates scaled by V/V_e and the control surfaces by (V/V_e)² (not the throttle: thrust does not
        grow with q̄): the aerodynamic coefficients, not the
        dimensional derivatives, are constant when the speed drifts (a force ∝ q̄ C_β β ∝ V v,
        q̄ C_p p b/2V ∝ V p, q̄ C_ξ ξ ∝ V² ξ). The speed perturbation ``u`` itself is not scaled
        (its linear term is the trim force's change with q̄). The estimates are the derivatives at
        V_e. Default: on for the accelerometer form when the record has ``V_tas_m_s``. Repeated
        rolls speed the c172p up 7 % and read its roll time constant 3 % short without it; in light
        turbulence the airspeed wanders by 1.5-5 m/s rms over a 48 s short-period record, and over 20
        seeds the instrumental-variable short period read +1.07 ± 0.84 % without it, +0.07 ± 1.04 %
        with it (V_e the trim speed). The speed is the 2 s running mean of ``V_tas_m_s``: the drift,
        not the gusts. With a ``rho_kg_m3`` channel the scaling holds the density too (ρV/(ρ_e V_e),
        ρV²/(ρ_e V_e²)): ten c172p rolls in light turbulence lose 116 m, and over 20 seeds the
        roll time constant read −0.8 ± 1.7 % with the speed alone, −0.3 ± 1.6 % with the density.
    operating_point : dict, optional
        The trim the test point was flown at, when it is known better than the record's samples
        before the input show it: ``V_tas_m_s`` [m/s], ``alpha_rad``, ``theta_rad`` (each
        optional). The air-data form takes its known kinematic and gravity terms from it
        (U_e = V cos α_e, W_e = V sin α_e, θ_e) and the speed scaling its V_e
        (:func:`lab.ident.pipeline.identify_mode` passes a lab record's trim), and the body rates
        at trim ``p_rad_s``, ``q_rad_s``, ``r_rad_s`` (0 in steady straight flight). A rate given
        sets that rate's trim reference (the perturbations' zero; the speed scaling multiplies it),
        plus the gyro's offset the attitudes show over the record, unless ``trim`` names its
        channel. Default:
        the means before the input, which in turbulence carry the gust of that second: σ_w
        2.2 m/s puts a 1 s mean of α 2° off. Over 20 c172p short periods in light turbulence the
        instrumental-variable ω_n read −0.02 ± 1.13 % with V_e from the pre-input mean,
        +0.07 ± 1.04 % with the trim's speed as V_e and +0.15 ± 1.00 % with the whole trim
        (intervals holding the truth 17, 19 and 18 times).
    iv_own_instruments : sequence of str
        States whose regressor is its own instrument in the instrumental-variable passes (treated
        as exogenous): for a state the inputs hardly drive in the record, whose simulated response
        would be a weak instrument (heavy-tailed estimates). Default none; the pipeline's per mode
        in :data:`lab.ident.pipeline.IV_OWN_INSTRUMENTS` (the short period's u). A state that is
        not a regressor (an attitude in the air-data form) is ignored; a name that is not a state
        raises :class:`~lab.errors.RecordError`.
    prewhiten_order : int
        Order k of an autoregressive prewhitening filter (default 0: none). The first
        (least-squares) pass's residual of ``prewhiten_state``'s row is fitted by an AR(k) model
        a(q⁻¹) e = white, and a(q⁻¹) is applied to every row's target, regressors and instruments
        before the passes that follow (least squares again when there are no instruments; the
        instrumental-variable passes when there are). One fixed filter on both sides keeps the
        estimate consistent and the sandwich covariance valid (on the filtered residuals); it
        weights the bands where the residual is small, where the record has the most information
        per unit of process noise. It also weights the inputs' edges, where the timing of the
        input against the states counts: pair it with ``input_delays``. ``settings["prewhiten"]``
        holds the filter. It is for instrumental variables: least squares under process noise
        that drives the regressors stays biased, the filter being fitted to a biased fit's
        residual (a synthetic roll in a 0.03 rad/s roll gust: L_p −29 % plain, −22 %
        prewhitened; instrumental variables −3 ± 4 % and −2 ± 3 %, tests/test_ident_prewhiten.py).
    prewhiten_state : str, optional
        The state whose row's residual sets the filter; default the first estimated row.
    input_delays : sequence of str
        Inputs whose delay against the states is estimated in every estimated row: the input's
        rate (the time derivative of its regressor) is regressed beside it, as a first-order
        delay, b ξ(t − τ) ≈ b ξ(t) − b τ ξ̇(t), its coefficient −b τ; with instruments, its own
        instrument. For a record whose channels are skewed by a fraction of a sample (a real
        record's sensors and surface positions, or a simulator's step against the record's
        sampling). ``input_delay_s`` in the result: τ [s] and its standard error per row.
    input_alignment_passes : int
        With ``input_delays``: when a delay read is past first order's reach
        (:data:`INPUT_DELAY_FIRST_ORDER_SAMPLES` of a sample), every channel but the inputs is
        shifted by it (linear interpolation of the smooth channels, not of the stepped input) and
        the record identified again, up to this many times (default 4; 0: first order only). The
        delay is read in the row that times it best (the smallest standard error);
        ``input_delay_s`` then holds the whole delay, ``settings["input_alignment_s"]`` the shift.
        The c172p's roll records (light turbulence, seeds 1000-1029) with the smooth channels
        shifted 0.5 and 2 samples against the aileron: T +17.5 % and +23.7 % after the first-order
        pass, +0.19 % and +0.26 % after three alignments (unskewed: −0.21 % unaligned, +0.18 %
        aligned by its own 0.16 ms).
    iv_horizon_s : float, optional
        Build the instruments from the last ``iv_horizon_s`` seconds of input only (the model's
        impulse response truncated there), so that a slow or unstable mode of the estimate cannot
        make them drift over a long record; default the whole record.
    trim_window_s : float, optional
        Average the first ``trim_window_s`` [s] for the trim; default the samples before any input
        moves (by > 1 % of its range), or the first sample if it moves at once.
    trim : dict, optional
        Trim values given per channel name (override the averages), e.g. ``{"theta_rad": 0.05}``.
    channels : dict, optional
        Extra model-name -> channel mapping, e.g. ``{"eta": "elevator_cmd_rad"}``.
    row_regressors : mapping of state -> sequence of states, optional
        Further states regressed in one estimated row only, beside the regressors every row shares
        (their coefficients are added to that row of A). The use: ``{"u": ("theta",)}`` in the
        accelerometer form, whose force rows leave the attitudes out (gravity is known): a
        propeller's thrust lags the speed (the engine's own states, which the model does not
        have), and a lagging force is in phase with u̇, which in the phugoid is −g θ; θ in the
        axial row takes it (see :data:`lab.ident.pipeline.PHUGOID_ROW_REGRESSORS`). Each named row
        must be estimated, and each regressor a state no row shares.
    max_condition : float
        Largest acceptable condition number of the column-normalised regressor matrix.
    n_samples, confidence, seed
        Monte Carlo draws for the mode intervals, their probability, and the random seed.
    name : str, optional
        Model name; default from the record's aircraft.

    Returns
    -------
    EquationErrorResult

    Raises
    ------
    lab.errors.MissingChannelsError
        If the record lacks a channel the state/input set needs.
    lab.errors.InsufficientDataError
        For a record too short for the window and the number of parameters, an input or state that
        never moves, or nearly collinear regressors (with the condition number and the groups).
    lab.errors.RecordError
        For non-uniform sampling, NaN in a channel or an unknown option.
    """
    call_args = {k: v for k, v in locals().items() if k not in ("record", "_input_alignment_s")}
    record_given = record                 # an alignment pass shifts this one, once, by the whole shift
    if axes not in ("longitudinal", "lateral"):
        raise RecordError(f"axes must be 'longitudinal' or 'lateral', got {axes!r}")
    if not _is_count(input_alignment_passes, 0, None):
        raise RecordError(f"input_alignment_passes is a number of passes (0 or more), got {input_alignment_passes!r}")
    if smoothing not in ("savgol", "spline"):
        raise RecordError(f"smoothing must be 'savgol' or 'spline', got {smoothing!r}")
    if regressor_filter is None:
        regressor_filter = "consistent" if smoothing == "savgol" else "smooth"
    if regressor_filter not in ("consistent", "smooth", "none"):
        raise RecordError(f"regressor_filter must be 'consistent', 'smooth' or 'none', got {regressor_filter!r}")
    if regressor_filter == "consistent" and smoothing != "savgol":
        raise RecordError("regressor_filter='consistent' needs smoothing='savgol' (a linear filter)")
    if input_hold not in ("zoh", "linear"):
        raise RecordError(f"input_hold must be 'zoh' or 'linear', got {input_hold!r}")
    if kinematics not in ("fixed", "estimated"):
        raise RecordError(f"kinematics must be 'fixed' or 'estimated', got {kinematics!r}")
    if isinstance(iv_own_instruments, str):
        iv_own_instruments = (iv_own_instruments,)
    iv_own_instruments = tuple(iv_own_instruments)
    if instruments not in ("none", "simulated"):
        raise RecordError(f"instruments must be 'none' or 'simulated', got {instruments!r}")
    if iv_horizon_s is not None and not (np.isfinite(iv_horizon_s) and iv_horizon_s > 0):
        raise RecordError(f"iv_horizon_s must be a positive time [s], got {iv_horizon_s!r}")
    if translational not in ("derivative", "accelerometer"):
        raise RecordError(f"translational must be 'derivative' or 'accelerometer', got {translational!r}")
    if isinstance(input_delays, str):
        input_delays = (input_delays,)
    input_delays = tuple(input_delays)
    if not _is_count(prewhiten_order, 0, 20):
        raise RecordError(f"prewhiten_order is an autoregression's order, 0 (no filter) to 20, got {prewhiten_order!r}")
    prewhiten_order = int(prewhiten_order)

    states = list(states) if states is not None else list(
        LONGITUDINAL_STATES if axes == "longitudinal" else LATERAL_STATES)
    if inputs is None:
        if axes == "longitudinal":
            inputs = ["eta"]
            thr = (channels or {}).get("throttle", "throttle")
            if thr in record and np.ptp(np.nan_to_num(record[thr])) > 1e-6:
                inputs.append("throttle")
        else:
            inputs = ["xi", "zeta"]
    inputs = list(inputs)
    if not states or not inputs:
        raise RecordError("equation error needs at least one state and one input")
    unknown_own = [x for x in iv_own_instruments if x not in states]
    if unknown_own:
        raise RecordError(f"iv_own_instruments names {', '.join(map(repr, unknown_own))}, not states of the model "
                          f"({', '.join(states)}): name states whose regressor should instrument itself")
    bad_delay = [x for x in input_delays if x not in inputs]
    if bad_delay or len(set(input_delays)) != len(input_delays):
        raise RecordError(f"input_delays names {', '.join(map(repr, input_delays))}: each must be one of the model's "
                          f"inputs ({', '.join(inputs)}), once")
    if prewhiten_state is not None and prewhiten_state not in states:
        raise RecordError(f"prewhiten_state {prewhiten_state!r} is not a state of the model ({', '.join(states)})")
    x_ch = _resolve_channels(states, STATE_CHANNELS, channels, "state")
    u_ch = _resolve_channels(inputs, INPUT_CHANNELS, channels, "input")
    disturbances = list(disturbances or ())
    d_ch = _resolve_channels(disturbances, DISTURBANCE_CHANNELS, channels, "disturbance")
    record.require(*x_ch, *u_ch, *d_ch)
    if _input_alignment_s:
        record = _aligned_to_inputs(record, _input_alignment_s, u_ch)

    t = record.t_s
    dt = _uniform_dt(t, "equation error")
    X = np.column_stack([record[c] for c in x_ch])
    U = np.column_stack([record[c] for c in u_ch])
    Dm = np.column_stack([record[c] for c in d_ch]) if d_ch else np.zeros((t.size, 0))
    for arr, chs in ((X, x_ch), (U, u_ch), (Dm, d_ch)):
        bad = [c for j, c in enumerate(chs) if not np.all(np.isfinite(arr[:, j]))]
        if bad:
            raise RecordError(f"channel(s) {', '.join(bad)} hold NaN or infinite samples (flightlab identify --fill-gaps-s S bridges short gaps); drop or fill them "
                              "(or take a segment without them) before identification")
    for j, s in enumerate(states):
        if s in _ANGLES_TO_UNWRAP:
            X[:, j] = np.unwrap(X[:, j])

    n, m, md = len(states), len(inputs), len(disturbances)
    trim_vals, trim_note = _trim_values(t, X, U, x_ch + u_ch, trim_window_s, trim)
    dX = X - np.array([trim_vals[c] for c in x_ch])
    dU = U - np.array([trim_vals[c] for c in u_ch])
    dD = Dm - Dm.mean(axis=0)                  # (the bias column takes any offset)

    # which rows are estimated
    fixed_rows: dict[int, dict[int, float]] = {}
    if kinematics == "fixed":
        for i, s in enumerate(states):
            if s in KINEMATIC_ROWS and all(src in states for src in KINEMATIC_ROWS[s]):
                fixed_rows[i] = {states.index(src): c for src, c in KINEMATIC_ROWS[s].items()}
    accel = None
    op = check_operating_point(operating_point)
    if translational == "accelerometer":
        accel = _accelerometer_form(record, t, U, states, x_ch, trim_vals, fixed_rows, op)
        fixed_rows = accel["fixed_rows"]
        # the body rates' references (regressors the speed scaling multiplies) from the operating
        # point's rates when it gives them, plus each gyro's offset as the attitudes show it: a
        # reference off by δ puts δ·(ρV/ρ_e V_e − 1), a copy of the speed's drift, into the
        # regression, and the quiet second before the input carries that second's gust (c172p
        # phugoid, light turbulence, seeds 1000-1029: ω_n ± 1.14 % with the quiet window's q,
        # ± 0.92 % with the trim's). Not w's: V sin α_e would miss a vane's offset (0.003 rad, the
        # "moderate" instrumentation's, is 0.16 m/s at 55 m/s; through the product 2.5 % of the
        # c172p's Z_u and 6.5 % of its M_u)
        given = set(trim or ())
        offsets = (_gyro_offsets(record, t, {s_: x_ch[j] for j, s_ in enumerate(states)})
                   if any(op.get(r_) is not None for r_ in OPERATING_POINT_RATES) else {})
        moved = []
        for j, s_ in enumerate(states):
            rate = f"{s_}_rad_s"
            if rate in OPERATING_POINT_RATES and op.get(rate) is not None and x_ch[j] not in given and s_ in offsets:
                trim_vals[x_ch[j]] = float(op[rate]) + offsets[s_]
                dX[:, j] = X[:, j] - trim_vals[x_ch[j]]
                moved.append(f"{x_ch[j]} {trim_vals[x_ch[j]]:+.3g} (the gyro's offset {offsets[s_]:+.2g})")
        if moved:
            trim_note += "; from the operating point's rate and the gyro offset the attitudes show over the record: " \
                + ", ".join(moved)
    est_rows = [i for i in range(n) if i not in fixed_rows]
    #: columns of A estimated in every estimated row (the accelerometer form leaves the attitudes out)
    reg_cols = list(range(n)) if accel is None else accel["regressor_states"]
    own_cols = [c for c, j in enumerate(reg_cols) if states[j] in iv_own_instruments]   # regressors instrumenting themselves
    # regressors of one row only, after the shared ones: extra_cols their states, row_active per
    # estimated row which of them it regresses
    if row_regressors is not None and not (isinstance(row_regressors, Mapping) and all(
            isinstance(v, (list, tuple)) for v in row_regressors.values())):
        raise RecordError(f"row_regressors is a mapping of row state -> sequence of states, e.g. "
                          f"{{'u': ('theta',)}}; got {row_regressors!r}")
    row_regressors = {str(k): tuple(str(x) for x in v) for k, v in (row_regressors or {}).items()}
    extra_cols: list[int] = []
    for row_state, extra in row_regressors.items():
        if row_state not in states or states.index(row_state) not in est_rows:
            raise RecordError(f"row_regressors names the row {row_state!r}, which is not an estimated row of the model "
                              f"({', '.join(states[i] for i in est_rows)})")
        for x in extra:
            if x not in states or states.index(x) in reg_cols:
                raise RecordError(f"row_regressors gives the {row_state} row {x!r}: it must be a state of the model "
                                  f"that the rows do not already share (shared: {', '.join(states[j] for j in reg_cols)})")
            if states.index(x) not in extra_cols:
                extra_cols.append(states.index(x))
    ne = len(extra_cols)
    # regressors: the perturbations, or with speed scaling the aerodynamic ones scaled by V/V_e
    dXr, dUr, dDr = dX, dU, dD
    if speed_scaling is None:
        speed_scaling = accel is not None and "V_tas_m_s" in record
    speed_note = None
    # the speed perturbation u itself is not scaled: its linear term is the trim force's change with q̄
    scaled_cols = [j for j in reg_cols if states[j] not in ("u", "h")]
    if speed_scaling:
        if accel is None:
            raise RecordError("speed_scaling applies to the accelerometer form (translational='accelerometer'), whose "
                              "regressors are aerodynamic only")
        record.require("V_tas_m_s")
        V = np.asarray(record["V_tas_m_s"], float)
        if not np.all(np.isfinite(V)) or np.min(V) <= 0:
            raise RecordError("V_tas_m_s holds non-positive or non-finite samples: speed scaling needs the true airspeed")
        k0 = _input_start_index(U)
        # the drift, not the gusts and the sensor's noise: a centred 2 s running mean of V
        # (shrinking at the ends), and V_e the mean before the input (or its first value)
        Vs = _running_mean(V, max(1, int(round(1.0 / dt))))
        if op.get("V_tas_m_s") is not None:
            V_e = op["V_tas_m_s"]
        else:
            V_e = float(np.mean(Vs[:k0])) if k0 >= 2 else float(Vs[0])
        sc = Vs / V_e
        # and the density, when the record has it (a climb or descent of 100 m moves it 1 %)
        dens = np.ones_like(sc)
        rho = np.asarray(record["rho_kg_m3"], float) if "rho_kg_m3" in record else None
        if rho is not None and not (np.all(np.isfinite(rho)) and np.min(rho) > 0):
            rho = None                            # a broken density channel: hold the density
        if rho is not None:
            rs = _running_mean(rho, max(1, int(round(1.0 / dt))))
            dens = rs / (float(np.mean(rs[:k0])) if k0 >= 2 else float(rs[0]))
        sc_x = sc * dens
        dXr = dX.copy()
        dXr[:, scaled_cols] = dX[:, scaled_cols] * sc_x[:, None]
        # the control surfaces' forces grow with q̄; the throttle's (thrust) do not
        surf = np.isin(inputs, _SURFACE_INPUTS)
        dUr = dU.copy()
        dUr[:, surf] = dU[:, surf] * (sc ** 2 * dens)[:, None]
        dDr = dD * sc_x[:, None]                # a disturbance acts like a rate (or velocity)
        speed_note = (f"aerodynamic regressors scaled by ρV/(ρ_e V_e) (control surfaces by ρV²/(ρ_e V_e²)), "
                      f"V_e = {V_e:.4g} m/s; the speed varied {100 * (sc.min() - 1):+.1f} .. {100 * (sc.max() - 1):+.1f} %"
                      + (f", the density {100 * (dens.min() - 1):+.1f} .. {100 * (dens.max() - 1):+.1f} %"
                         if rho is not None else " (no usable rho_kg_m3 channel: density held)"))
    nr = len(reg_cols)
    delay_idx = [inputs.index(x) for x in input_delays]
    mr = len(delay_idx)
    k_par = nr + m + md + mr + 1 + ne          # per row: shared regressors, bias, then the row-only ones
    nb = nr + m + md + mr                        # the bias's place in a row's parameters
    #: per estimated row, which of its k_par parameters it estimates (the row-only ones of other rows are 0)
    active = {i: np.array([True] * (nb + 1) + [states[j] in row_regressors.get(states[i], ()) for j in extra_cols])
              for i in est_rows}
    k_row = {i: int(np.sum(a)) for i, a in active.items()}
    N = t.size

    # ---- derivatives and regressors
    if smoothing == "savgol":
        if not (np.isfinite(window_s) and window_s > 0):
            raise RecordError(f"window_s must be a positive time [s], got {window_s!r}")
        win = int(round(window_s / dt))
        win += 1 - win % 2
        win = max(win, polyorder + 2 + (polyorder % 2 == 0))
        if win % 2 == 0:
            win += 1
        n_used = N - win + 1
        if n_used < max(5 * k_par, 2 * win):
            raise InsufficientDataError(
                f"the record is too short for equation error: {N} samples ({record.duration_s:.2f} s) leave "
                f"{max(n_used, 0)} after the {win}-sample ({win * dt:.2f} s) differentiation window, fewer than "
                f"{max(5 * k_par, 2 * win)} (5 x {k_par} parameters per equation, and two windows). Use a "
                "longer record (or, in the Python API, a shorter window_s)")
        g, s0, w, w_zoh = _sg_kernels(win, polyorder, dt)
        Xd = _conv_valid(dX, g)
        if regressor_filter == "consistent":
            Xr, Ur = _conv_valid(dXr, w), _conv_valid(dUr, w_zoh if input_hold == "zoh" else w)
            Dr = _conv_valid(dDr, w)
        elif regressor_filter == "smooth":
            Xr, Ur, Dr = _conv_valid(dXr, s0), _conv_valid(dUr, s0), _conv_valid(dDr, s0)
        else:
            half = win // 2
            Xr, Ur, Dr = dXr[half:N - half], dUr[half:N - half], dDr[half:N - half]
        if accel is not None:
            # the specific force is the translational equations' "derivative": filtered like the
            # states (k * f), so that k * f = A (k * x) + B (k * u) holds as the rotational rows' g * x does
            dF = accel["dF"]
            Fr = (_conv_valid(dF, w) if regressor_filter == "consistent" else _conv_valid(dF, s0)
                  if regressor_filter == "smooth" else dF[win // 2:N - win // 2])
        t_used = t[win // 2: N - win // 2]
        window_used = win * dt
    else:
        from scipy.interpolate import make_smoothing_spline

        if N < 5 * k_par:
            raise InsufficientDataError(
                f"the record is too short for equation error: {N} samples, fewer than 5 x {k_par} parameters "
                "per equation")
        Xd = np.empty_like(dX)
        Xr = np.empty_like(dX)
        for j in range(n):
            spl = make_smoothing_spline(t, dX[:, j])
            Xr[:, j] = spl(t) * (sc_x if speed_scaling and j in scaled_cols else 1.0)
            Xd[:, j] = spl.derivative()(t)
        if regressor_filter == "none":
            Xr = dXr.copy()
        Ur = dUr.copy()
        Dr = dDr.copy()
        if accel is not None:
            dF = accel["dF"]
            Fr = dF.copy() if regressor_filter == "none" else np.column_stack(
                [make_smoothing_spline(t, dF[:, j])(t) for j in range(dF.shape[1])])
        t_used = t
        window_used = None

    # an input's delay, to first order: the rate of its own regressor (the filter's derivative)
    Rr = np.gradient(Ur[:, delay_idx], dt, axis=0) if mr else np.zeros((Ur.shape[0], 0))
    reg_names = [*(states[j] for j in reg_cols), *inputs, *disturbances, *(f"d{x}/dt" for x in input_delays), "bias",
                 *(states[j] for j in extra_cols)]
    Z = np.hstack([Xr[:, reg_cols], Ur, Dr, Rr, np.ones((Xr.shape[0], 1)), Xr[:, extra_cols]])
    Nu = Z.shape[0]
    norms = np.linalg.norm(Z, axis=0)
    scale_ref = np.max(norms[:nb]) if nb else 1.0
    reg_ch = [x_ch[j] for j in reg_cols] + u_ch + d_ch
    trim_ref = {**trim_vals, **{c: 0.0 for c in d_ch}}
    checked = list(range(nr + m + md)) + list(range(nb + 1, k_par))
    reg_ch = reg_ch + [None] * (mr + 1) + [x_ch[j] for j in extra_cols]
    dead = [reg_names[j] for j in checked if norms[j] <= 1e-12 * max(scale_ref, 1e-300)
            or np.ptp(Z[:, j]) <= 1e-12 * max(abs(trim_ref[reg_ch[j]]), 1.0)]
    if dead:
        raise InsufficientDataError(
            f"regressor(s) {', '.join(dead)} do not move in the record (constant after removing the trim): "
            "there is no excitation to identify their derivatives. Excite them, or leave them out of "
            "states=/inputs=")
    Zn = Z / norms
    sv = np.linalg.svd(Zn, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    if not cond <= max_condition:
        raise InsufficientDataError(_collinear_message(Zn, reg_names, cond, max_condition))

    # ---- least squares, row by row; with instruments="simulated", then instrumental variables:
    # the regressors' part driven by the inputs alone (the model simulated from the inputs) is
    # uncorrelated with turbulence and other process noise, and so is the estimate it gives
    Wn = Zn
    iv_note = None
    A = B = None   # set by the first (least-squares) pass, which the instrumental passes start from
    passes = 1 + (int(iv_iterations) if instruments == "simulated" else 0)
    ar = None      # the prewhitening polynomial a(q⁻¹), fitted after the first pass
    resid: list[np.ndarray] = []                          # each pass's residuals (the first's set the filter)
    exog = np.hstack([Ur, Dr, Rr, np.ones((Nu, 1))])       # the regressors that instrument themselves
    if prewhiten_order and instruments != "simulated":
        passes += 1                               # least squares again, on the filtered rows
    pw_row = est_rows[0] if prewhiten_state is None else states.index(prewhiten_state)
    if prewhiten_order and pw_row not in est_rows:
        raise RecordError(f"prewhiten_state {states[pw_row]!r} has a fixed (kinematic) row: name an estimated state")
    for it in range(passes):
        if it == 1 and prewhiten_order:
            # the first pass's residual of the chosen row sets one filter for every row (Yule-Walker:
            # a stable polynomial), applied to the targets, regressors and instruments alike
            e0 = resid[est_rows.index(pw_row)]
            ar = _yule_walker_polynomial(e0, prewhiten_order)
            if ar is None:
                raise InsufficientDataError(
                    f"the prewhitening autoregression of order {prewhiten_order} cannot be fitted to the "
                    f"{states[pw_row]} row's residual (zero or degenerate); lower prewhiten_order or leave it 0")
            Xd = _conv_valid(Xd, ar)
            if accel is not None:
                Fr = _conv_valid(Fr, ar)
            Z = _conv_valid(Z, ar)
            exog = _conv_valid(exog, ar)
            t_used = t_used[ar.size - 1:]
            Nu = Z.shape[0]
            norms = np.linalg.norm(Z, axis=0)
            Zn = Z / norms
            Wn = Zn
        if it > 0 and instruments == "simulated":
            sim = _simulated_instruments(A + (0.0 if accel is None else accel["coupling"]), B, dU, dt,
                                         regressor_filter, smoothing, win if smoothing == "savgol" else 1,
                                         w if smoothing == "savgol" else None, s0 if smoothing == "savgol" else None,
                                         iv_horizon_s)
            Wz = None
            if sim is None:
                iv_note = ("instrumental variables skipped: the least-squares model's simulated response diverges "
                           "over the record; the least-squares estimate is kept")
            else:
                Ws = sim[:, reg_cols] if ar is None else _conv_valid(sim[:, reg_cols], ar)
                We = sim[:, extra_cols] if ar is None else _conv_valid(sim[:, extra_cols], ar)
                Wz = np.hstack([Ws, exog, We]) / norms
                Wz[:, own_cols] = Zn[:, own_cols]
                if np.linalg.matrix_rank(Wz.T @ Zn) < k_par:
                    iv_note = "instrumental variables skipped: the simulated instruments are rank deficient"
                    Wz = None
            if Wz is None:
                if ar is None:
                    break                         # the least-squares pass stands as it is
                Wn = Zn                           # least squares on the filtered rows, then stop
                iv_note = iv_note.replace("the least-squares estimate is kept", "least squares on the prewhitened "
                                          "rows is kept")
            else:
                Wn = Wz
        WtZ = Wn.T @ Zn
        ZtZ_inv = {}                              # per row: its (WᵀZ)⁻¹ on its own columns, zero elsewhere
        for i in est_rows:
            K = np.zeros((k_par, k_par))
            a_ = active[i]
            K[np.ix_(a_, a_)] = np.linalg.inv(WtZ[np.ix_(a_, a_)])
            ZtZ_inv[i] = K
        A = np.zeros((n, n))
        B = np.zeros((n, m))
        Dg = np.zeros((n, md))
        Rg = np.zeros((n, mr))
        bias = np.full(n, np.nan)
        theta_rows, resid, r2, white = [], [], {}, {}
        for i, row in fixed_rows.items():
            for j, c in row.items():
                A[i, j] = c
        for i in est_rows:
            y = Xd[:, i] if accel is None or i not in accel["force_rows"] else Fr[:, accel["force_rows"][i]]
            th_n = ZtZ_inv[i] @ (Wn.T @ y)
            th = th_n / norms
            v = y - Z @ th
            theta_rows.append(th)
            resid.append(v)
            A[i, reg_cols] = th[:nr]
            A[i, extra_cols] += th[nb + 1:]
            B[i] = th[nr:nr + m]
            Dg[i] = th[nr + m:nr + m + md]
            Rg[i] = th[nr + m + md:nr + m + md + mr]
            bias[i] = th[nb]
            ss = float(np.sum((y - y.mean()) ** 2))
            r2[states[i]] = 1.0 - float(v @ v) / ss if ss > 0 else float("nan")
            white[states[i]] = whiteness(v)
        if iv_note is not None:
            break
    if instruments == "simulated" and passes > 1 and iv_note is None:
        iv_note = (f"instrumental variables ({passes - 1} passes): instruments are the regressors of the model "
                   "simulated from the measured inputs alone"
                   + "".join(f"; {states[reg_cols[c]]} instruments itself" for c in own_cols))

    # ---- covariance: coloured-residual sandwich over all estimated rows (Morelli & Klein 5.73);
    # for instrumental variables (WᵀZ)⁻¹ [Σ w_i R_vv w_jᵀ] (ZᵀW)⁻¹
    dof = Nu / max(Nu - max(k_row.values(), default=k_par), 1)
    WtW = Wn.T @ Wn
    E_res = np.column_stack(resid) if resid else np.zeros((Nu, 0))
    max_lag = _lag_window(E_res, minimum=win if smoothing == "savgol" else 1, lobes=COVARIANCE_LOBES,
                          longest=COVARIANCE_LONGEST_LAG) if resid else 0
    middle_n = _coloured_middle_shared_regressors(Wn, E_res, max_lag, COVARIANCE_TAPER) * dof
    P = len(est_rows) * k_par
    Ginv_blk = np.zeros((P, P))
    for b in range(len(est_rows)):
        sl = slice(b * k_par, (b + 1) * k_par)
        Ginv_blk[sl, sl] = ZtZ_inv[est_rows[b]]
    cov_n = Ginv_blk @ middle_n @ Ginv_blk.T
    D = np.concatenate([1.0 / norms for _ in est_rows])
    cov = cov_n * np.outer(D, D)
    colour = {}
    for b, i in enumerate(est_rows):
        v = resid[b]
        s2 = float(v @ v) / max(Nu - k_row[i], 1)
        K = ZtZ_inv[i]
        white_se = np.sqrt(s2 * np.diag(K @ WtW @ K.T) / norms ** 2)     # white covariance, original scaling
        sl = slice(b * k_par, (b + 1) * k_par)
        corr_se = np.sqrt(np.clip(np.diag(cov[sl, sl]), 0, None))
        with np.errstate(divide="ignore", invalid="ignore"):
            colour[states[i]] = float(np.nanmedian(corr_se / white_se))
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    A_se = np.zeros((n, n))
    B_se = np.zeros((n, m))
    D_se = np.zeros((n, md))
    bias_se = np.full(n, np.nan)
    par_names = []
    for b, i in enumerate(est_rows):
        sl = se[b * k_par:(b + 1) * k_par]
        A_se[i, reg_cols] = sl[:nr]
        A_se[i, extra_cols] = np.where(active[i][nb + 1:], sl[nb + 1:], A_se[i, extra_cols])
        B_se[i] = sl[nr:nr + m]
        D_se[i] = sl[nr + m:nr + m + md]
        bias_se[i] = sl[nb]
        par_names += [f"A[{states[i]},{states[j]}]" for j in reg_cols] + [f"B[{states[i]},{u}]" for u in inputs] \
            + [f"D[{states[i]},{d}]" for d in disturbances] + [f"B[{states[i]},d{x}/dt]" for x in input_delays] \
            + [f"bias[{states[i]}]"] + [f"A[{states[i]},{states[j]}]" for j in extra_cols]
    # the delays: tau = -c / b per row and input (first order), its standard error by the delta method
    input_delay_s, timed = {}, {}
    for b, i in enumerate(est_rows):
        for jr, ii in enumerate(delay_idx):
            kb, kc = b * k_par + nr + ii, b * k_par + nr + m + md + jr
            bb, cc = float(B[i, ii]), float(Rg[i, jr])
            if bb == 0.0:
                continue
            J = np.array([cc / bb ** 2, -1.0 / bb])
            sub = cov[np.ix_([kb, kc], [kb, kc])]
            key = f"{states[i]},{inputs[ii]}"
            input_delay_s[key] = (-cc / bb, float(np.sqrt(max(J @ sub @ J, 0.0))))
            if abs(bb) > 10.0 * B_se[i, ii]:      # a row where the input hardly acts cannot time it
                timed[key] = input_delay_s[key]
    # per input, the row that times it best (the smallest standard error); the best of all decides
    # on an alignment
    best_row = {}
    for key, v in timed.items():
        row, x = key.split(",")
        if x not in best_row or v[1] < timed[f"{best_row[x]},{x}"][1]:
            best_row[x] = row
    best = min(timed, key=lambda k: timed[k][1]) if timed else None
    late = {best: timed[best]} if best and abs(timed[best][0]) > INPUT_DELAY_FIRST_ORDER_SAMPLES * dt else {}
    if late and input_alignment_passes > 0:
        # past first order: shift the smooth channels by that row's delay and fit again
        shift = late[best][0]
        return equation_error(record_given, **{**call_args, "input_alignment_passes": input_alignment_passes - 1},
                              _input_alignment_s=_input_alignment_s + shift)
    if _input_alignment_s:          # the delays read are what is left after the shift: report the whole
        input_delay_s, timed, late = ({k: (v[0] + _input_alignment_s, v[1]) for k, v in d.items()}
                                      for d in (input_delay_s, timed, late))
    params = np.concatenate(theta_rows) if theta_rows else np.zeros(0)
    # the parameters estimated (a row-only regressor of another row is not one of its parameters)
    keep = np.concatenate([active[i] for i in est_rows]) if est_rows else np.zeros(0, bool)
    est_A = np.zeros((n, n), bool)
    est_B = np.zeros((n, m), bool)
    est_A[np.ix_(est_rows, reg_cols)] = True
    for i in est_rows:
        est_A[i, [j for j, a_ in zip(extra_cols, active[i][nb + 1:]) if a_]] = True
    est_B[est_rows] = True
    if accel is not None:
        # the known kinematic and gravity terms of the translational rows (added to the estimates)
        A += accel["coupling"]

    # ---- model and modes
    su = default_units(states)
    iu = default_units(inputs)
    fc = _flight_condition(record, trim_vals, x_ch, known=None if accel is None else accel["trim"], op=op)
    aircraft = record.meta.get("aircraft") if hasattr(record, "meta") else None
    model = from_matrices(A, B, states=states, inputs=inputs, state_units=su, input_units=iu,
                          name=name or f"{aircraft or 'aircraft'} {axes} (equation error)", axes=axes,
                          frame="body", flight_condition=fc, source="equation_error",
                          notes=(f"equation error, {smoothing} differentiation", trim_note))
    cov_dof = lag_window_dof(Nu, max_lag, COVARIANCE_TAPER) if resid else None
    cov_b = bandwidth_fraction(Nu, max_lag) if resid else None
    crit = critical_value(cov_b, confidence, COVARIANCE_TAPER) if resid else None
    draws = np.zeros((int(n_samples) if params.size else 0, params.size))
    if params.size:
        draws[:, keep] = _draws(params[keep], cov[np.ix_(keep, keep)], int(n_samples), seed)
    A_samples = np.repeat(A[None], draws.shape[0], axis=0)
    for b, i in enumerate(est_rows):
        A_samples[:, i, reg_cols] = draws[:, b * k_par: b * k_par + nr] + (
            0.0 if accel is None else accel["coupling"][i, reg_cols])
        if ne:
            A_samples[:, i, extra_cols] = draws[:, b * k_par + nb + 1:(b + 1) * k_par] + (
                0.0 if accel is None else accel["coupling"][i, extra_cols])
    params, cov = params[keep], cov[np.ix_(keep, keep)]
    par_names = [nm for nm, k_ in zip(par_names, keep) if k_]
    modes = modes_with_intervals(model, A_samples, confidence=confidence, critical_value=crit)

    notes = []
    if resid and max_lag >= _lag_cap(Nu, COVARIANCE_LONGEST_LAG):
        notes.append(f"the residuals stay correlated over the covariance's whole lag window ({max_lag} samples, "
                     f"{max_lag * dt:.3g} s, its cap of a quarter of the record or {COVARIANCE_LONGEST_LAG} samples): "
                     "the covariance cannot be estimated from this record (a noise-free record's residuals are "
                     "model error), and the intervals are indicative only")
    if fixed_rows:
        notes.append("kinematic rows fixed: " + ", ".join(
            f"d{states[i]}/dt = " + " + ".join(f"{c:.6g} {states[j]}" for j, c in row.items())
            for i, row in fixed_rows.items()))
    if accel is not None:
        notes.append(accel["note"])
    if speed_note:
        notes.append(speed_note)
    if iv_note:
        notes.append(iv_note)
    if ar is not None:
        notes.append(f"prewhitened: the {states[pw_row]} row's first-pass residual fitted by an autoregression of order "
                     f"{ar.size - 1}, whose polynomial ({', '.join(f'{c:.4g}' for c in ar)}) filters every row's target, "
                     "regressors and instruments")
    if input_delay_s:
        notes.append("input delay(s) estimated (the input's rate regressed beside it, to first order"
                     + (f"; every other channel first aligned to the inputs by {1e3 * _input_alignment_s:+.4g} ms"
                        if _input_alignment_s else "") + "): " + ("; ".join(
                            f"{k.split(',')[1]} in the {k.split(',')[0]} row {1e3 * v[0]:+.3g} ± {1e3 * v[1]:.2g} ms"
                            for k, v in timed.items())
                            or "no row's input coefficient is large enough to time it (|b| > 10 se)"))
        if late:
            notes.append("input delay(s) past first order's reach (more than "
                         f"{INPUT_DELAY_FIRST_ORDER_SAMPLES:g} of a sample, {1e3 * INPUT_DELAY_FIRST_ORDER_SAMPLES * dt:.3g} ms"
                         + (" after the alignment passes" if _input_alignment_s else "") + "): "
                         + ", ".join(f"{k.split(',')[1]} in the {k.split(',')[0]} row {1e3 * v[0]:+.3g} ms" for k, v in late.items())
                         + " (for an input that moves in steps); the estimates may still carry part of the skew. Align "
                         "the channels (shift the input by the delay read) and identify again")
    if disturbances:
        notes.append(f"measured disturbance(s) {', '.join(f'{d} ({c})' for d, c in zip(disturbances, d_ch))} regressed "
                     "in the estimated rows; their coefficients (D) are not part of the model")
    settings = dict(disturbances=tuple(disturbances), translational=translational, speed_scaling=bool(speed_scaling),
                    operating_point={k: v for k, v in op.items() if v is not None} or None,
                    instruments=instruments if passes > 1 and Wn is not Zn else "none",
                    iv_own_instruments=[states[reg_cols[c]] for c in own_cols] if passes > 1 and Wn is not Zn else [],
                    prewhiten=None if ar is None else {"order": int(ar.size - 1), "state": states[pw_row],
                                                        "polynomial": [float(c) for c in ar]},
                    input_delays=list(input_delays), input_alignment_s=float(_input_alignment_s),
                    input_delay_rows=best_row,
                    smoothing=smoothing, window_s=window_used, input_hold=input_hold, covariance_lags=max_lag, polyorder=polyorder if smoothing == "savgol" else None,
                    regressor_filter=regressor_filter, kinematics=kinematics, samples_used=int(Nu),
                    covariance_dof=cov_dof, covariance_bandwidth_fraction=cov_b, critical_value=crit,
                    sample_interval_s=dt, trim=trim_note, max_condition=max_condition,
                    n_samples=int(n_samples), confidence=confidence, seed=seed)
    return EquationErrorResult(
        model=model, states=tuple(states), inputs=tuple(inputs),
        channels=dict(zip(states + inputs, x_ch + u_ch)), A=A, B=B, A_se=A_se, B_se=B_se,
        estimated_A=est_A, estimated_B=est_B, bias=bias, bias_se=bias_se, r_squared=r2,
        colouring_factor=colour, condition_number=cond, parameter_names=tuple(par_names),
        parameters=params, covariance=cov, trim=trim_vals, modes=modes, residual_whiteness=white,
        settings=settings, t_s=t_used, notes=tuple(notes), disturbances=tuple(disturbances), D=Dg, D_se=D_se,
        input_delay_s=input_delay_s)


def _flight_condition(record, trim_vals: Mapping[str, float], x_ch: Sequence[str],
                      known: Mapping[str, float] | None = None, op: Mapping[str, float] | None = None) -> dict:
    """V0, theta_e (and U_e, W_e when known) for the model's flight condition: the operating point's
    where it gives them (``op``; and ``known``, the U_e, W_e, θ_e the air-data form's kinematic terms
    used), else the trim values (the means before the input). The model's U_e is the speed of its
    derived quantities (n/α = U² q/(g w), :func:`lab.modes.flying_qualities.n_alpha_from_model`):
    the jetstream's short period in light turbulence (seed 1000) had U_e from the quiet second
    before the input, 0.33 % below the trim's, and n/α 0.65 % low from it alone."""
    fc = {}
    op = op or {}
    if op.get("V_tas_m_s") is not None:
        fc["V0"] = float(op["V_tas_m_s"])
    elif "V_tas_m_s" in record:
        fc["V0"] = float(np.mean(record["V_tas_m_s"][: max(2, len(record) // 50)]))
    elif "u_m_s" in trim_vals:
        V = math.sqrt(sum(trim_vals.get(c, 0.0) ** 2 for c in ("u_m_s", "v_m_s", "w_m_s")))
        if V > 0:
            fc["V0"] = V
    for c, key in (("u_m_s", "U_e"), ("w_m_s", "W_e")):
        if c in trim_vals:
            fc[key] = trim_vals[c]
    if "theta_rad" in trim_vals:
        fc["theta_e"] = trim_vals["theta_rad"]
    elif "theta_rad" in record:
        fc["theta_e"] = float(record["theta_rad"][0])
    if known and (op.get("V_tas_m_s") is not None or op.get("alpha_rad") is not None):
        fc["U_e"], fc["W_e"] = float(known["U_e_m_s"]), float(known["W_e_m_s"])
    if known and op.get("theta_rad") is not None:
        fc["theta_e"] = float(known["theta_e_rad"])
    return {k: v for k, v in fc.items() if np.isfinite(v)}
