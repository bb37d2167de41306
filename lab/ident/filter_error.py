"""Filter-error (maximum-likelihood with process noise) identification of a linear model.

Output error (:mod:`lab.ident.output_error`) assumes the only noise is on the measurements. In
atmospheric turbulence the aircraft is also driven by an unmeasured random input (process noise),
the output-error residuals then carry the deterministic response to the gusts, and the estimates
are biased and their bounds too small. The filter-error method (Maine & Iliff, NASA RP-1168, 1986;
Jategaonkar, *Flight Vehicle System Identification*, 2nd ed., ch. 5; Morelli & Klein, *Aircraft
System Identification*, ch. 6) models both:

    x_{k+1} = Φ x_k + Γ u_k + w_k,         w_k ~ N(0, Q_d),   Q_d = ∫₀^Δt e^{Aτ} F Fᵀ e^{Aᵀτ} dτ
    y_k     = C x_k + D u_k + b + v_k,      v_k ~ N(0, R)

with Φ, Γ the zero-order-hold discretisation of ``ẋ = A x + B u + F n(t)`` (``n`` unit white noise,
F the continuous process-noise distribution matrix, diagonal over ``process_noise_states``).
The outputs are predicted one step ahead by the steady-state Kalman predictor

    x̃_{k+1} = Φ x̃_k + Γ u_k + Φ K ν_k,   ν_k = y_k − C x̃_k − D u_k − b,   K = P Cᵀ (C P Cᵀ + R)⁻¹

(P the a-priori covariance from the discrete algebraic Riccati equation,
:func:`scipy.linalg.solve_discrete_are`), and the parameters θ = (free A, B entries, F, x₀, b)
maximise the likelihood of the innovations (cost ``½ Σ_k ν_kᵀ G⁻¹ ν_k + N/2 log det G``).

Choices, and why
----------------
Noise parameters and the likelihood
    θ is fitted together with the measurement-noise standard deviations ``√R_ii`` by minimising
    the likelihood concentrated over a common scale of the noise,
    ``Σ_k ν_kᵀ G⁻¹ ν_k · det(G)^{1/p}`` with ``G = C P Cᵀ + R`` the theoretical innovation
    covariance: ``(c F Fᵀ, c R)`` gives the same gain and innovations and scales G by c, so the
    ML c is found in closed form afterwards (the theoretical G then matches the innovations) and
    the cost is a sum of squares, ``‖det(G)^{1/2p} L⁻¹ ν‖²``, for Levenberg–Marquardt.
    Jategaonkar's two-step relaxation (Gauss–Newton with G fixed, then ``G = 1/N Σ ν νᵀ`` and
    ``R = diag(G − C P Cᵀ)``) was tried first and dropped: on outputs without measurement noise
    (the lab's ``light`` preset leaves u, w, v noise-free) the update drives R to its floor, F
    then grows without bound as the gain saturates (a dead-beat predictor); on a synthetic short
    period it returned F five orders too large, and a JSBSim short period without turbulence came
    out 28 % low in ω_n. The joint fit has no such drift.
Start
    The measurement noise from second differences of the outputs (``var(Δ²y)/6``: white noise
    dominates them at flight-test sample rates), then one common scale of F, ``F_i = c σ(x_i)``,
    chosen on a coarse grid by the cost; A, B, x₀ from the initial model.
Optimiser
    :func:`scipy.optimize.least_squares` (``method="lm"``, MINPACK) on the scaled whitened
    innovations, finite-difference sensitivities, Jacobian scaling. The predictor is
    an LTI system in ``[u, y]``, so it runs in modal form with
    :func:`lab.ident.output_error.simulate_discrete` (well under a millisecond per run).
Uncertainty
    Cramér–Rao bounds: ``covariance = M⁻¹``, ``M = Σ_k S_kᵀ G⁻¹ S_k`` with ``S = ∂ν/∂θ`` (central
    differences at the solution, G the innovations' covariance, R held at its estimate, as
    Jategaonkar: the noise-level bounds are not reported). With process noise modelled the innovations are white, so the
    bounds need no colouring correction; the Morelli–Klein corrected covariance
    (:func:`~lab.ident.equation_error.coloured_middle`) is still computed as a check
    (``covariance_corrected``, ``colouring_factor`` ≈ 1 when the model is adequate). A parameter
    with no information (typically an F entry that went to zero: its sensitivity vanishes as F²)
    is left out of the inversion and gets a NaN bound.
Modes
    As output error: Monte Carlo draws of A from ``covariance``, :func:`modes_with_intervals`.

Start from an equation-error fit with :func:`filter_error_from_equation_error`. The module takes
records and matrices only; it never touches the simulator.
"""
from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm, schur, solve_discrete_are
from scipy.optimize import least_squares

from lab.errors import InsufficientDataError, LinearModelError
from lab.ident.equation_error import (
    INPUT_CHANNELS,
    STATE_CHANNELS,
    IdentifiedMode,
    _draws,
    _lag_window,
    coloured_middle,
    find_mode,
    modes_with_intervals,
    whiteness,
)
from lab.ident.output_error import (FISHER_SINGULAR_CONDITION, _free_entries, _prepare, _typical, _x0_and_bias, discretise,
                                    simulate_discrete)
from lab.linear.model import LinearModel, from_matrices

__all__ = ["filter_error", "filter_error_from_equation_error", "FilterErrorResult", "process_noise_covariance",
           "steady_state_kalman"]

_BIG = 1e6   # residual value standing in for a failed model run (unstable filter, no Riccati solution)


# ------------------------------------------------------------------------------------------------
def process_noise_covariance(A, F, dt_s: float) -> np.ndarray:
    """Discrete process-noise covariance ``Q_d = ∫₀^Δt e^{Aτ} F Fᵀ e^{Aᵀτ} dτ`` (Van Loan 1978).

    ``F`` (n × q) distributes unit-intensity continuous white noise onto the state derivatives.
    """
    A = np.asarray(A, float)
    F = np.asarray(F, float)
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A * dt_s
    M[:n, n:] = (F @ F.T) * dt_s
    M[n:, n:] = A.T * dt_s
    E = expm(M)
    Phi = E[n:, n:].T
    Q = Phi @ E[:n, n:]
    return 0.5 * (Q + Q.T)


def steady_state_kalman(Phi, C, Q, R):
    """Steady-state Kalman filter of ``x_{k+1} = Φ x_k + w``, ``y = C x + v``.

    Returns ``(K, P, G)``: the gain ``K = P Cᵀ G⁻¹`` (filtered form, ``x̂ = x̃ + K ν``), the a-priori
    state covariance P from the discrete algebraic Riccati equation, and the theoretical innovation
    covariance ``G = C P Cᵀ + R``.
    """
    Phi = np.asarray(Phi, float)
    C = np.asarray(C, float)
    try:
        P = _dare_schur(Phi, C, Q, R)
    except np.linalg.LinAlgError:
        P = solve_discrete_are(Phi.T, C.T, Q, R)
    P = 0.5 * (P + P.T)
    G = C @ P @ C.T + R
    K = np.linalg.solve(G, C @ P).T
    return K, P, G


def _dare_schur(Phi, C, Q, R):
    """Filter Riccati equation by the ordered Schur form of its symplectic matrix (Laub 1979).

    ``P = Φ P Φᵀ − Φ P Cᵀ (C P Cᵀ + R)⁻¹ C P Φᵀ + Q``; Φ is a matrix exponential, so it is always
    invertible and the symplectic matrix exists. Five times faster than
    :func:`scipy.linalg.solve_discrete_are` (QZ with balancing) at n = 4, and agrees with it to
    round-off; that function is the fall-back when the stable subspace is not found.
    """
    n = Phi.shape[0]
    Pinv = np.linalg.inv(Phi)                     # a^{-T} of the control form a = Φᵀ
    Gm = C.T @ np.linalg.solve(R, C)
    Z = np.block([[Phi.T + Gm @ Pinv @ Q, -Gm @ Pinv], [-Pinv @ Q, Pinv]])
    _, V, sdim = schur(Z, output="real", sort="iuc")
    if sdim != n:
        raise np.linalg.LinAlgError("the symplectic matrix has no n-dimensional stable subspace")
    U1 = V[:n, :n]
    if np.linalg.cond(U1) > 1e12:
        raise np.linalg.LinAlgError("ill-conditioned stable subspace")
    P = np.linalg.solve(U1.T, V[n:, :n].T).T
    if not np.all(np.isfinite(P)):
        raise np.linalg.LinAlgError("non-finite Riccati solution")
    return P


# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FilterErrorResult:
    """Result of :func:`filter_error`; the attributes of
    :class:`~lab.ident.output_error.OutputErrorResult`, plus the noise model.

    Attributes
    ----------
    model, initial_model : LinearModel
        Identified model (C, D of the initial model) and the start.
    A, B : ndarray
        Estimates; ``A_se``, ``B_se`` the Cramér–Rao standard errors (0 where fixed; ``A_cr``,
        ``B_cr`` the same, kept for symmetry with output error).
    free_A, free_B : ndarray of bool
        Which entries were estimated.
    F, F_se : dict
        Process-noise distribution ``F_ii`` [state unit/√s] per noise state and its standard error.
    x0, x0_se : ndarray
        Initial state estimate of the filter and its standard error (NaN if not estimated).
    bias, bias_se : dict
        Output biases and standard errors.
    noise_std : dict
        Measurement-noise standard deviation ``√R_ii`` per output.
    innovation_std : dict
        ``√G_ii`` per output.
    innovation_covariance, measurement_covariance : ndarray
        G (empirical, p × p) and R (diagonal).
    kalman_gain : ndarray
        K (n × p), filtered form.
    state_covariance : ndarray
        P, the a-priori steady-state covariance.
    residuals : dict
        Per output, of the innovations: ``rms``, ``r_squared``, ``whiteness``.
    parameter_names, parameters, covariance : as output error
        ``covariance`` is the Cramér–Rao ``M⁻¹``; ``covariance_cr`` the same array;
        ``covariance_corrected`` the Morelli–Klein colouring-corrected one (a check).
    colouring_factor : float
        Median corrected / Cramér–Rao standard error (≈ 1: white innovations).
    fisher_condition : float
        Condition number of the correlation form of the Fisher matrix.
    modes : tuple of IdentifiedMode
    trim : dict
    cost : float
        ``½ Σ νᵀ G⁻¹ ν`` at the solution.
    log_likelihood : float
        ``−½ Σ νᵀ G⁻¹ ν − N/2 log det(2π G)``.
    converged : bool
        The optimiser met its tolerance (else see ``notes``).
    relaxations : int
        Always 1 (one joint fit; kept for the output-error interface).
    t_s, y_measured, y_model : ndarray
        Times, measured outputs and one-step predicted outputs (N × p) about the trim;
        ``y_filtered`` the filtered (a-posteriori) outputs.
    outputs : tuple of str
    run_time_s : float
        Wall time of the fit.
    """

    model: LinearModel
    initial_model: LinearModel
    outputs: tuple[str, ...]
    channels: dict
    A: np.ndarray
    B: np.ndarray
    A_se: np.ndarray
    B_se: np.ndarray
    A_cr: np.ndarray
    B_cr: np.ndarray
    free_A: np.ndarray
    free_B: np.ndarray
    F: dict
    F_se: dict
    x0: np.ndarray
    x0_se: np.ndarray
    bias: dict
    bias_se: dict
    noise_std: dict
    innovation_std: dict
    innovation_covariance: np.ndarray
    measurement_covariance: np.ndarray
    kalman_gain: np.ndarray
    state_covariance: np.ndarray
    residuals: dict
    parameter_names: tuple[str, ...]
    parameters: np.ndarray
    covariance: np.ndarray
    covariance_cr: np.ndarray
    covariance_corrected: np.ndarray
    colouring_factor: float
    fisher_condition: float
    modes: tuple[IdentifiedMode, ...]
    trim: dict
    cost: float
    log_likelihood: float
    converged: bool
    relaxations: int
    settings: dict
    run_time_s: float
    t_s: np.ndarray = field(repr=False)
    y_measured: np.ndarray = field(repr=False)
    y_model: np.ndarray = field(repr=False)
    y_filtered: np.ndarray = field(repr=False)
    notes: tuple[str, ...] = ()

    def mode(self, name: str) -> IdentifiedMode:
        """The first identified mode called ``name``."""
        return find_mode(self.modes, name)

    def table(self):
        """Parameters as a :class:`pandas.DataFrame`: value, Cramér–Rao and colouring-corrected errors."""
        import pandas as pd

        cr = np.sqrt(np.clip(np.diag(self.covariance), 0, None))
        corr = np.sqrt(np.clip(np.diag(self.covariance_corrected), 0, None))
        return pd.DataFrame({"value": self.parameters, "std_error": cr, "corrected": corr},
                            index=list(self.parameter_names))

    def to_dict(self) -> dict:
        """JSON-able summary."""
        def num(v):
            return None if not np.isfinite(v) else float(v)

        return dict(
            method="filter_error", states=list(self.model.states), inputs=list(self.model.inputs),
            outputs=list(self.outputs), channels=dict(self.channels), A=self.A.tolist(), B=self.B.tolist(),
            A_se=np.where(np.isfinite(self.A_se), self.A_se, -1).tolist(),
            B_se=np.where(np.isfinite(self.B_se), self.B_se, -1).tolist(),
            free_A=self.free_A.tolist(), free_B=self.free_B.tolist(),
            F={k: float(v) for k, v in self.F.items()}, F_se={k: num(v) for k, v in self.F_se.items()},
            x0=self.x0.tolist(), x0_se=[num(v) for v in self.x0_se],
            bias=dict(self.bias), bias_se={k: num(v) for k, v in self.bias_se.items()},
            noise_std=dict(self.noise_std), innovation_std=dict(self.innovation_std),
            kalman_gain=self.kalman_gain.tolist(),
            residuals={k: {"rms": v["rms"], "r_squared": v["r_squared"],
                           "fraction_outside_band": v["whiteness"]["fraction_outside_band"]}
                       for k, v in self.residuals.items()},
            colouring_factor=num(self.colouring_factor), fisher_condition=num(self.fisher_condition),
            modes=[m.to_dict() for m in self.modes], trim=dict(self.trim), cost=self.cost,
            log_likelihood=self.log_likelihood, converged=self.converged, relaxations=self.relaxations,
            run_time_s=self.run_time_s, settings=dict(self.settings), notes=list(self.notes))


# ------------------------------------------------------------------------------------------------
def _noise_from_differences(y: np.ndarray) -> np.ndarray:
    """White-noise variance per column from second differences: var(Δ²y) = 6 σ² for white noise."""
    d2 = np.diff(y, n=2, axis=0)
    return np.mean(d2 ** 2, axis=0) / 6.0


def filter_error(record, initial_model: LinearModel, *, outputs: Sequence[str] | None = None,
                 free_parameters: Sequence[str] | None = None, channels: Mapping[str, str] | None = None,
                 trim: Mapping[str, float] | None = None, trim_window_s: float | None = None,
                 estimate_bias: bool | Sequence[str] = True, estimate_initial_state: bool = True,
                 process_noise_states: Sequence[str] | None = None, process_noise: str = "diagonal",
                 input_hold: str = "zoh",
                 max_iterations: int = 200,
                 n_samples: int = 2000, confidence: float = 0.95, seed: int | None = 0,
                 name: str | None = None) -> FilterErrorResult:
    """Maximum-likelihood filter-error fit of a linear model with process and measurement noise.

    Parameters
    ----------
    record : FlightRecord
        Uniformly sampled record with the model's input channels and the output channels.
    initial_model : LinearModel
        Start values and structure (states, inputs, C, D), SI perturbation units.
    outputs : sequence of str, optional
        Model outputs to fit; default every output with a record channel.
    free_parameters : sequence of str, optional
        ``"A[w,q]"``, ``"B[q,eta]"`` entries to estimate; default the non-zero entries of A and B
        outside the kinematic rows.
    channels : dict, optional
        Extra name -> channel mapping.
    trim, trim_window_s
        Reference values, as :func:`lab.ident.equation_error.equation_error`.
    estimate_bias : bool or sequence of str
        Output biases to estimate (True: all, except ψ and h when x₀ is estimated).
    estimate_initial_state : bool
        Estimate the filter's initial state x₀ (else the first samples' mean perturbation).
    process_noise_states : sequence of str, optional
        States with a process-noise input (one diagonal F entry each); default the states whose
        rows are not kinematic (``u, w, q`` / ``v, p, r``: turbulence enters through the forces
        and moments, not through ``θ̇ = q``). ``[]`` gives output error with a filter-error cost.
    process_noise : {"diagonal", "correlated"}
        F diagonal (independent noise on each noise state), or lower-triangular over the noise
        states (correlated noise, e.g. a gust that drives both ẇ and q̇; names ``F[q,w]``).
    input_hold : {"zoh", "linear"}
        Inter-sample behaviour of the inputs in the discretisation: held (default; the lab's
        records) or linear (point samples; :func:`lab.ident.pipeline.record_surface_hold` says
        which a record needs).
    max_iterations : int
        Most Levenberg–Marquardt iterations (each costs about one predictor run per parameter,
        ~1 ms each).
    n_samples, confidence, seed
        Monte Carlo draws for the mode intervals, their probability, the seed.
    name : str, optional
        Name of the identified model.

    Returns
    -------
    FilterErrorResult

    Raises
    ------
    lab.errors.MissingChannelsError
        If the record lacks an input or output channel.
    lab.errors.InsufficientDataError
        For too short a record, no moving input, or a parameter the record does not excite.
    lab.errors.RecordError
        For NaN samples, non-uniform sampling, or a bad ``input_hold``.
    lab.errors.LinearModelError
        For a malformed ``free_parameters`` entry, unknown output or noise state, or an initial
        model whose predictor is not finite.
    """
    t_start = time.perf_counter()
    model = initial_model
    states, inputs = list(model.states), list(model.inputs)
    n, m = len(states), len(inputs)
    all_out = list(model.outputs)
    (outputs, y_ch, u_ch, C, Dm, t, dt, y, u, trim_vals, trim_note,
     still) = _prepare(record, model, outputs, channels, trim, trim_window_s, input_hold, "filter error")
    p = len(outputs)
    N = t.size

    # ---- parameters: A, B entries, F diagonal, x0, biases
    A0, B0 = model.A.copy(), model.B.copy()
    kin, free, names = _free_entries(model, free_parameters, still)
    n_ab = len(free)
    if process_noise_states is None:
        noise_idx = [i for i in range(n) if i not in kin]
    else:
        unknown = [s for s in process_noise_states if s not in states]
        if unknown:
            raise LinearModelError(f"process_noise_states names {unknown}, not states of the model {states}")
        noise_idx = [states.index(s) for s in process_noise_states]
    if process_noise not in ("diagonal", "correlated"):
        raise LinearModelError(f"process_noise must be 'diagonal' or 'correlated', got {process_noise!r}")
    # F entries (row state, noise column): the diagonal, and with "correlated" the lower triangle of a
    # Cholesky factor of the continuous noise covariance over the noise states
    f_entries = [(i, k) for k, i in enumerate(noise_idx)]
    if process_noise == "correlated":
        f_entries += [(noise_idx[j], k) for k in range(len(noise_idx)) for j in range(k + 1, len(noise_idx))]
    nf = len(f_entries)
    n_diag = len(noise_idx)
    names += [f"F[{states[i]}]" if i == noise_idx[k] else f"F[{states[i]},{states[noise_idx[k]]}]"
              for i, k in f_entries]

    x0_init, bias_out, state_out = _x0_and_bias(y, C, Dm, outputs, states, estimate_initial_state, estimate_bias)
    if estimate_initial_state:
        names += [f"x0[{s}]" for s in states]
    names += [f"bias[{outputs[k]}]" for k in bias_out]
    P_par = len(names)
    if n_ab == 0 and nf == 0 and not bias_out and not estimate_initial_state:
        raise LinearModelError("nothing to estimate: no free parameters, process noise, initial state or biases")
    if N * p < 5 * P_par or N < 20:
        raise InsufficientDataError(
            f"the record is too short for filter error: {N} samples x {p} outputs for {P_par} parameters "
            f"(needs at least 20 samples and 5 data per parameter). Use a longer record or fewer free parameters")

    # scale of each noise state, for the F start: the measured perturbation's sd (or the model's)
    x_scale = np.array([np.std(y[:, state_out[i]]) if i in state_out else 0.0 for i in range(n)])
    x_scale[x_scale <= 0] = max(float(np.max(x_scale)), 1e-6)
    i_f = n_ab
    i_x0 = i_f + nf
    i_b = i_x0 + (n if estimate_initial_state else 0)

    def unpack(th):
        A, B = A0.copy(), B0.copy()
        for val, (w, i, j) in zip(th[:n_ab], free):
            (A if w == "A" else B)[i, j] = val
        Fm = np.zeros((n, max(n_diag, 1)))
        for e, (i, k) in enumerate(f_entries):
            Fm[i, k] = th[i_f + e]
        x0 = th[i_x0:i_x0 + n] if estimate_initial_state else x0_init
        b = np.zeros(p)
        b[bias_out] = th[i_b:i_b + len(bias_out)]
        return A, B, Fm, x0, b

    def run(th, Rd, full=False):
        """Innovations (N × p) of the steady-state predictor; None if the model cannot be filtered."""
        A, B, Fm, x0, b = unpack(th)
        try:
            Phi, G0, G1 = discretise(A, B, dt, input_hold)
            Q = process_noise_covariance(A, Fm, dt)
            K, Pk, Gt = steady_state_kalman(Phi, C, Q, np.diag(Rd))
        except (np.linalg.LinAlgError, ValueError):
            return None
        if not (np.all(np.isfinite(K)) and np.all(np.isfinite(Phi))):
            return None
        Kp = Phi @ K
        Phi_f = Phi - Kp @ C
        Gin = np.hstack([G0 - Kp @ Dm, Kp])
        G1in = np.hstack([G1, np.zeros((n, p))])
        Xp = simulate_discrete(Phi_f, Gin, G1in, np.hstack([u, y - b]), x0)
        yhat = Xp @ C.T + u @ Dm.T + b
        nu = y - yhat
        if not np.all(np.isfinite(nu)):
            return None
        if full:
            return nu, dict(K=K, P=Pk, G_theory=Gt, y_filtered=yhat + nu @ (C @ K).T)
        return nu

    # ---- start: measurement noise from second differences, F by a coarse scan of the cost
    var_y = np.var(y, axis=0)
    R_floor = np.maximum(1e-10 * var_y, 1e-300)      # noise-free outputs: keep the Riccati equation regular
    rho0 = np.sqrt(np.maximum(_noise_from_differences(y), 1e-6 * var_y))
    theta0 = np.concatenate([[A0[i, j] if w == "A" else B0[i, j] for w, i, j in free], np.zeros(nf),
                             x0_init if estimate_initial_state else [], np.zeros(len(bias_out))])

    def emp_G(nu):
        G = nu.T @ nu / N
        return 0.5 * (G + G.T) + np.diag(R_floor)

    def noise_R(rho):
        return rho ** 2 + R_floor

    def concentrated(z, full=False):
        """Whitened innovations ``det(G)^{1/2p} L⁻¹ ν`` (G = L Lᵀ theoretical): their sum of squares is
        the likelihood concentrated over the common scale of (F Fᵀ, R)."""
        th, rho = z[:P_par], z[P_par:]
        res = run(th, noise_R(rho), full=True)
        if res is None:
            return None
        nu, info = res
        try:
            L = np.linalg.cholesky(info["G_theory"])
        except np.linalg.LinAlgError:
            return None
        w = np.linalg.solve(L, nu.T).T
        scale = float(np.exp(np.sum(np.log(np.diag(L))) / p))
        if full:
            return w * scale, nu, info, w
        return w * scale

    def wres(z):
        with np.errstate(all="ignore"):
            r = concentrated(z)
        if r is None or not np.all(np.isfinite(r)):
            return np.full(N * p, _BIG)
        return r.ravel()

    z0 = np.concatenate([theta0, rho0])
    if concentrated(z0) is None:
        raise LinearModelError("the initial model's predictor is not finite over the record (an unstable start "
                               "model?); start from an equation-error fit")
    if nf:
        best = None
        for c in np.logspace(-3, 1, 13):
            z = z0.copy()
            z[i_f:i_f + n_diag] = c * x_scale[noise_idx]
            with np.errstate(over="ignore"):
                cost = float(np.sum(wres(z) ** 2))
            if best is None or cost < best[0]:
                best = (cost, c)
        z0[i_f:i_f + n_diag] = best[1] * x_scale[noise_idx]

    # ---- one Levenberg–Marquardt fit of θ and the noise; MINPACK's lmder counts function calls,
    # not the finite-difference Jacobians, so max_nfev is about the number of iterations. ftol: a
    # relative cost change of 1e-8 is far below what the likelihood can tell apart; tighter only
    # crawls along flat directions (an F entry whose gain has saturated on a noise-free output).
    sol = least_squares(wres, z0, method="lm", x_scale="jac", xtol=1e-8, ftol=1e-8, gtol=1e-8,
                        max_nfev=max_iterations)
    opt_ok = sol.status > 0
    converged = opt_ok
    z = sol.x.copy()
    # fix the free scale: (c F Fᵀ, c R) leaves the gain and the innovations unchanged and scales G by c;
    # the maximum-likelihood c makes the theoretical G match the innovations
    _, nu, info, w = concentrated(z, full=True)
    c = float(np.sum(w ** 2) / (N * p))
    z[i_f:i_f + nf] *= np.sqrt(c)
    z[P_par:] *= np.sqrt(c)
    theta, rho = z[:P_par].copy(), np.abs(z[P_par:])
    R = noise_R(rho)
    relax = 1

    res = run(theta, R, full=True)
    if res is None:
        raise LinearModelError("the identified model could not be filtered at the solution")
    nu, info = res
    G = emp_G(nu)
    Linv = np.linalg.inv(np.linalg.cholesky(G))

    # ---- sensitivities (central differences) and the Cramér–Rao bounds
    S = np.empty((N, p, P_par))
    for k in range(P_par):
        h = 1e-6 * max(abs(theta[k]), 1e-3 * _typical(theta, names, k))
        tp, tm = theta.copy(), theta.copy()
        tp[k] += h
        tm[k] -= h
        nup, num_ = run(tp, R), run(tm, R)
        if nup is None or num_ is None:
            S[:, :, k] = 0.0
            continue
        S[:, :, k] = -(nup - num_) / (2 * h)          # sensitivity of the prediction
    Sw = np.einsum("op,npk->nok", Linv, S)
    Mf = np.einsum("nop,noq->pq", Sw, Sw)
    diag = np.diag(Mf).copy()
    informative = diag > 1e-12 * max(float(np.max(diag)), 1e-300)
    dead = [names[k] for k in range(P_par) if not informative[k]]
    dead_model = [d for d in dead if not d.startswith("F[")]
    if dead_model:
        raise InsufficientDataError(
            f"parameter(s) {', '.join(dead_model)} do not affect the fitted outputs over this record (zero "
            "sensitivity): the input that would reveal them does not move, or no output sees them. Excite them, "
            "add outputs, or fix them (free_parameters=)")
    ii = np.flatnonzero(informative)
    cov_cr = np.full((P_par, P_par), np.nan)
    d = 1.0 / np.sqrt(diag[ii])
    Mn = Mf[np.ix_(ii, ii)] * np.outer(d, d)
    fisher_cond = float(np.linalg.cond(Mn))
    # singular to working precision: no covariance (the pseudo-inverse would give the unidentified
    # directions zero variance), as in output error
    singular = not fisher_cond <= FISHER_SINGULAR_CONDITION
    cov_cr[np.ix_(ii, ii)] = np.nan if singular else np.linalg.pinv(Mn, rcond=1e-13) * np.outer(d, d)
    e = nu @ Linv.T
    max_lag = _lag_window(e)
    cov_corr = np.full((P_par, P_par), np.nan)
    mid = coloured_middle(Sw[:, :, ii], e, max_lag)
    cov_corr[np.ix_(ii, ii)] = cov_cr[np.ix_(ii, ii)] @ mid @ cov_cr[np.ix_(ii, ii)]
    se = np.sqrt(np.clip(np.diag(cov_cr), 0, None))
    se_corr = np.sqrt(np.clip(np.diag(cov_corr), 0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        colour = float(np.nanmedian(se_corr / se)) if ii.size and not singular else float("nan")
    cov_for_draws = np.where(np.isfinite(cov_cr), cov_cr, 0.0)

    A, B, Fm, x0, b = unpack(theta)
    A_se, B_se = np.zeros((n, n)), np.zeros((n, m))
    free_A, free_B = np.zeros((n, n), bool), np.zeros((n, m), bool)
    for k, (w, i, j) in enumerate(free):
        (A_se if w == "A" else B_se)[i, j] = se[k]
        (free_A if w == "A" else free_B)[i, j] = True
    # a noise column's sign is arbitrary: report each column with a positive diagonal
    col_sign = [1.0 if theta[i_f + k] >= 0 else -1.0 for k in range(n_diag)]
    F = {nm[2:-1]: float(col_sign[f_entries[e][1]] * theta[i_f + e]) for e, nm in enumerate(names[i_f:i_f + nf])}
    F_se = {nm[2:-1]: float(se[i_f + e]) if informative[i_f + e] else float("nan")
            for e, nm in enumerate(names[i_f:i_f + nf])}
    x0_se = se[i_x0:i_x0 + n].copy() if estimate_initial_state else np.full(n, np.nan)
    bias = {outputs[k]: float(b[k]) for k in bias_out}
    bias_se = {outputs[k]: float(se[i_b + i]) for i, k in enumerate(bias_out)}

    y_model = y - nu
    resid = {}
    for k, o in enumerate(outputs):
        ss = float(np.sum((y[:, k] - y[:, k].mean()) ** 2))
        resid[o] = dict(rms=float(np.sqrt(np.mean(nu[:, k] ** 2))),
                        r_squared=1.0 - float(nu[:, k] @ nu[:, k]) / ss if ss > 0 else float("nan"),
                        whiteness=whiteness(nu[:, k]))
    ident = from_matrices(A, B, states=states, inputs=inputs, C=model.C, D=model.D, outputs=all_out,
                          state_units=model.state_units, input_units=model.input_units,
                          output_units=model.output_units,
                          name=name or f"{model.name} (filter error)", axes=model.axes, frame=model.frame,
                          length_unit=model.length_unit, flight_condition=model.flight_condition,
                          source="filter_error", notes=(f"filter error from {model.name!r}", trim_note))
    draws = np.full((1, theta.size), np.nan) if singular else _draws(theta, cov_for_draws, int(n_samples), seed)
    A_samples = np.repeat(A[None], draws.shape[0], axis=0)
    for k, (w, i, j) in enumerate(free):
        if w == "A":
            A_samples[:, i, j] = draws[:, k]
    modes = modes_with_intervals(ident, A_samples, confidence=confidence)

    notes = []
    if not opt_ok and sol is not None:
        notes.append(f"the optimiser stopped without converging: {sol.message}")
    dead_f = [dn for dn in dead if dn.startswith("F[")]
    if dead_f:
        notes.append(f"process noise {', '.join(dead_f)} came out negligible (no information): left out of the "
                     "covariance; the record shows no process noise on those states")
    if singular:
        notes.append(f"the Fisher matrix is singular to working precision (condition {fisher_cond:.3g} > "
                     f"{FISHER_SINGULAR_CONDITION:.0e}): the record does not identify some parameter combinations; no "
                     "interval is given")
    elif fisher_cond > 1e8:
        notes.append(f"the Fisher matrix is ill-conditioned (condition {fisher_cond:.3g}): some parameters trade "
                     "off against each other; their bounds are large")
    if np.isfinite(colour) and colour > 1.5:
        notes.append(f"the innovations are coloured (corrected / Cramér-Rao bounds {colour:.2f}): the model or "
                     "its noise structure misses something; the Cramér-Rao bounds are optimistic")
    sig_R = np.sqrt(R)
    cost = float(0.5 * np.sum(e ** 2))
    loglik = float(-cost - 0.5 * N * np.linalg.slogdet(2 * np.pi * G)[1])
    settings = dict(input_hold=input_hold, sample_interval_s=dt, samples=int(N), trim=trim_note,
                    process_noise_states=[states[i] for i in noise_idx], process_noise=process_noise,
                    covariance_lags=max_lag,
                    max_iterations=max_iterations, noise_scale_correction=c,
                    n_samples=int(n_samples), confidence=confidence, seed=seed,
                    estimate_initial_state=bool(estimate_initial_state),
                    biased_outputs=[outputs[k] for k in bias_out])
    return FilterErrorResult(
        model=ident, initial_model=model, outputs=tuple(outputs),
        channels=dict(zip(outputs + inputs, y_ch + u_ch)), A=A, B=B, A_se=A_se, B_se=B_se, A_cr=A_se.copy(),
        B_cr=B_se.copy(), free_A=free_A, free_B=free_B, F=F, F_se=F_se, x0=np.asarray(x0, float), x0_se=x0_se,
        bias=bias, bias_se=bias_se, noise_std={o: float(s) for o, s in zip(outputs, sig_R)},
        innovation_std={o: float(s) for o, s in zip(outputs, np.sqrt(np.diag(G)))},
        innovation_covariance=G, measurement_covariance=np.diag(R), kalman_gain=info["K"],
        state_covariance=info["P"], residuals=resid, parameter_names=tuple(names), parameters=theta,
        covariance=cov_cr, covariance_cr=cov_cr, covariance_corrected=cov_corr, colouring_factor=colour,
        fisher_condition=fisher_cond, modes=modes, trim=trim_vals, cost=cost, log_likelihood=loglik,
        converged=bool(converged), relaxations=int(relax), settings=settings,
        run_time_s=float(time.perf_counter() - t_start), t_s=t, y_measured=y, y_model=y_model,
        y_filtered=info["y_filtered"], notes=tuple(notes))


def filter_error_from_equation_error(record, eq_result, **kwargs) -> FilterErrorResult:
    """Filter error started from an :class:`~lab.ident.equation_error.EquationErrorResult`.

    The equation-error model is the start, its estimated entries the free parameters (unless
    ``free_parameters`` is given) and its trim the reference (unless ``trim`` or ``trim_window_s``
    is given). Other keywords go to :func:`filter_error`.
    """
    if "free_parameters" not in kwargs:
        st, inp = eq_result.states, eq_result.inputs
        kwargs["free_parameters"] = (
            [f"A[{st[i]},{st[j]}]" for i, j in zip(*np.nonzero(eq_result.estimated_A))]
            + [f"B[{st[i]},{inp[j]}]" for i, j in zip(*np.nonzero(eq_result.estimated_B))])
    if "trim" not in kwargs and "trim_window_s" not in kwargs:
        kwargs["trim"] = dict(eq_result.trim)
    if "channels" not in kwargs:
        default = {**STATE_CHANNELS, **INPUT_CHANNELS}
        extra = {k: v for k, v in eq_result.channels.items() if default.get(k) != v}
        if extra:
            kwargs["channels"] = extra
    return filter_error(record, eq_result.model, **kwargs)
