"""Output-error (maximum-likelihood) identification of a linear model from a flight record.

The model ``ẋ = A x + B u``, ``y = C x + D u + b`` is discretised exactly at the record's sample
interval (zero-order hold of the inputs by default, Cook 5.51 continuous model → ``x_{k+1} = Φ x_k
+ Γ u_k``), driven by the measured inputs as perturbations about the trim, and its outputs are
fitted to the measured ones (Morelli & Klein, *Aircraft System Identification*, ch. 6):

    θ̂ = argmin ½ Σ_k v_kᵀ R⁻¹ v_k,   v_k = y_k(measured) − ŷ_k(θ),

with θ the free entries of A and B, the initial state ``x₀`` and the output biases ``b``.

Choices, and why
----------------
Optimiser
    Levenberg–Marquardt (:func:`scipy.optimize.least_squares`, ``method="lm"``, MINPACK) on the
    weighted residuals ``R^{-1/2} v`` with Jacobian scaling (the entries of A span six orders of
    magnitude); finite-difference sensitivities. The simulation is the exact discretisation run in
    modal form, so one model run costs well under a millisecond.
Noise covariance
    The relaxation algorithm: R is held fixed while θ is optimised, then re-estimated as
    ``diag(1/N Σ v_k v_kᵀ)``, until R changes by less than ``tol`` (relative) or ``max_relaxations``.
    R is diagonal (independent sensors).
Uncertainty
    The Cramér–Rao bounds ``M⁻¹`` of the Fisher information ``M = Σ_k S_kᵀ R⁻¹ S_k`` (``S`` the
    output sensitivities) assume white residuals; real residuals are coloured by model error and
    turbulence, so the reported covariance is Morelli & Klein's corrected one (*Aircraft System
    Identification*, 2006, ch. 6; Morelli & Klein, J. Aircraft 34(2), 1997), ``M⁻¹ [Σ_i Σ_j S_iᵀ R⁻¹ R_vv(i−j) R⁻¹ S_j] M⁻¹`` with the residual auto-
    and cross-correlations within a Bartlett lag window
    (:func:`~lab.ident.equation_error.coloured_middle`, which says why not over all lags);
    ``colouring_factor`` is the median ratio of the colour-corrected to the plain bounds. Both
    covariances are kept. The intervals on the corrected one use the fixed-b critical value of
    its lag window (:func:`lab.ident.fixed_b.critical_value`, ``settings["critical_value"]``).
    The model is driven by the measured inputs, whose noise the bounds do not count; its part is
    added (:func:`_input_noise_middle`, ``input_noise=True``).
Free parameters
    Default: every entry of A and B that is non-zero in the initial model, except the kinematic
    rows ``θ̇ = q``, ``φ̇ = p``, ``ψ̇ = r`` (:data:`~lab.ident.equation_error.KINEMATIC_ROWS`); plus
    ``x₀`` and a bias per output. The bias of the heading output ψ is not estimated by default when
    ψ is also estimated as an initial state: heading has an arbitrary datum and, as a near-pure
    integrator, its initial value and a bias are indistinguishable.
Modes
    As for equation error: Monte Carlo draws from the corrected covariance, eigenvalues matched to
    the nominal ones, central ``confidence`` intervals of ``ω_n``, ``ζ`` and time constants.

Start from an equation-error fit with :func:`output_error_from_equation_error`. The module takes
records and matrices only; it never touches the simulator.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm
from scipy.optimize import least_squares
from scipy.signal import lfilter

from lab.errors import InsufficientDataError, LinearModelError, RecordError
from lab.ident.fixed_b import bandwidth_fraction, critical_value
from lab.ident.equation_error import (
    INPUT_CHANNELS,
    KINEMATIC_ROWS,
    STATE_CHANNELS,
    IdentifiedMode,
    _draws,
    _lag_window,
    _resolve_channels,
    _trim_values,
    _uniform_dt,
    coloured_middle,
    find_mode,
    lag_window_dof,
    modes_with_intervals,
    whiteness,
)
from lab.linear.model import LinearModel, from_matrices

__all__ = ["output_error", "output_error_from_equation_error", "OutputErrorResult", "simulate_discrete",
           "discretise", "FISHER_SINGULAR_CONDITION"]

#: Condition number of the normalised Fisher matrix above which output error gives no covariance:
#: the record holds (next to) no information on some parameter combination. Measured: 1e3-1e6 on
#: the lab's calm and noise-free mode records, 1e13-1e18 on spirals (and a few Dutch rolls) flown in
#: turbulence, where the pseudo-inverse had given intervals 1e-10 wide.
FISHER_SINGULAR_CONDITION = 1e10


# ------------------------------------------------------------------------------------------------
def discretise(A, B, dt_s: float, hold: str = "zoh"):
    """Exact discretisation of ``ẋ = A x + B u`` over ``dt_s`` [s].

    Returns ``(Φ, Γ0, Γ1)``: ``x_{k+1} = Φ x_k + Γ0 u_k + Γ1 (u_{k+1} − u_k)``; ``Γ1`` is zero for a
    zero-order hold (``hold="zoh"``) and the first-order-hold term for ``hold="linear"``.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n, m = B.shape
    if hold == "zoh":
        M = np.zeros((n + m, n + m))
        M[:n, :n] = A * dt_s
        M[:n, n:] = B * dt_s
        E = expm(M)
        return E[:n, :n], E[:n, n:], np.zeros((n, m))
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * dt_s
    M[:n, n:n + m] = B * dt_s
    M[n:n + m, n + m:] = np.eye(m)
    E = expm(M)
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:]


def simulate_discrete(Phi, G0, G1, U, x0) -> np.ndarray:
    """States ``x_k`` (N × n) of ``x_{k+1} = Φ x_k + Γ0 u_k + Γ1 (u_{k+1} − u_k)`` from ``x_0``.

    Uses the modal form (one first-order recursion per eigenvalue, :func:`scipy.signal.lfilter`),
    or the triangular Schur form when Φ is nearly defective.
    """
    U = np.asarray(U, float)
    N = U.shape[0]
    F = U @ G0.T
    if np.any(G1):
        dU = np.zeros_like(U)
        dU[:-1] = U[1:] - U[:-1]
        F = F + dU @ G1.T
    n = Phi.shape[0]
    lam, V = np.linalg.eig(Phi)
    if np.linalg.cond(V) < 1e8:
        Vinv = np.linalg.inv(V)
        Fm = F @ Vinv.T
        z0 = Vinv @ x0
        Z = np.empty((N, n), complex)
        Z[0] = z0
        for i in range(n):
            if N > 1:
                Z[1:, i] = lfilter([1.0], [1.0, -lam[i]], Fm[:-1, i], zi=[lam[i] * z0[i]])[0]
        return np.real(Z @ V.T)
    # nearly defective: the complex Schur form Φ = Q T Qᴴ, T upper triangular, solved from the last
    # state up, each a first-order recursion driven by the ones below it (exact; a plain loop over
    # the samples cost 10-30 ms a run and made a struggling fit take minutes)
    from scipy.linalg import schur

    T, Q = schur(Phi.astype(complex), output="complex")
    G = F @ Q.conj()                       # rows: (Qᴴ f_k)ᵀ
    z0 = Q.conj().T @ np.asarray(x0, float)
    Z = np.empty((N, n), complex)
    for i in range(n - 1, -1, -1):
        drive = G[:, i] + (Z[:, i + 1:] @ T[i, i + 1:] if i + 1 < n else 0.0)
        Z[0, i] = z0[i]
        if N > 1:
            Z[1:, i] = lfilter([1.0], [1.0, -T[i, i]], drive[:-1], zi=[T[i, i] * z0[i]])[0]
    return np.real(Z @ Q.T)


# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class OutputErrorResult:
    """Result of :func:`output_error`.

    Attributes
    ----------
    model : LinearModel
        The identified model (C, D of the initial model).
    initial_model : LinearModel
        The start.
    A, B : ndarray
        Estimates; ``A_se``, ``B_se`` colouring-corrected standard errors, ``A_cr``, ``B_cr`` the
        plain Cramér–Rao bounds (0 where fixed).
    free_A, free_B : ndarray of bool
        Which entries were estimated.
    x0, x0_se : ndarray
        Initial state (perturbation) and its standard error (NaN if not estimated).
    bias, bias_se : dict
        Output biases [output unit] and standard errors, for the outputs with an estimated bias.
    noise_std : dict
        Estimated measurement-noise standard deviation ``√R_ii`` per output.
    residuals : dict
        Per output: ``rms``, ``r_squared``, ``whiteness`` (see
        :func:`lab.ident.equation_error.whiteness`).
    parameter_names : tuple of str
        ``"A[w,q]"``, ``"B[q,eta]"``, ``"x0[u]"``, ``"bias[q]"`` in the order of ``parameters``.
    parameters, covariance, covariance_cr : ndarray
        Estimates, corrected covariance and Cramér–Rao covariance ``M⁻¹``.
    colouring_factor : float
        Median of corrected / Cramér–Rao standard errors.
    fisher_condition : float
        Condition number of the correlation form of the Fisher matrix (large: parameters that
        trade off against each other). Above :data:`FISHER_SINGULAR_CONDITION` the covariance
        and the intervals are NaN / None: the record does not identify the parameters.
    modes : tuple of IdentifiedMode
        Modes with intervals.
    trim : dict
        Reference value of every channel used.
    cost : float
        ``½ Σ vᵀ R⁻¹ v`` at the solution.
    converged : bool
        The optimiser and the relaxation both converged.
    relaxations : int
        R updates used.
    t_s : ndarray
        Sample times [s].
    y_measured, y_model : ndarray
        Measured and fitted outputs (N × p), perturbations about the trim.
    outputs : tuple of str
        Output names, columns of ``y_measured``.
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
    x0: np.ndarray
    x0_se: np.ndarray
    bias: dict
    bias_se: dict
    noise_std: dict
    residuals: dict
    parameter_names: tuple[str, ...]
    parameters: np.ndarray
    covariance: np.ndarray
    covariance_cr: np.ndarray
    colouring_factor: float
    fisher_condition: float
    modes: tuple[IdentifiedMode, ...]
    trim: dict
    cost: float
    converged: bool
    relaxations: int
    settings: dict
    t_s: np.ndarray = field(repr=False)
    y_measured: np.ndarray = field(repr=False)
    y_model: np.ndarray = field(repr=False)
    notes: tuple[str, ...] = ()

    def mode(self, name: str) -> IdentifiedMode:
        """The first identified mode called ``name``."""
        return find_mode(self.modes, name)

    def table(self):
        """Parameters as a :class:`pandas.DataFrame`: value, corrected and Cramér–Rao standard errors."""
        import pandas as pd

        se = np.sqrt(np.clip(np.diag(self.covariance), 0, None))
        cr = np.sqrt(np.clip(np.diag(self.covariance_cr), 0, None))
        return pd.DataFrame({"value": self.parameters, "std_error": se, "cramer_rao": cr},
                            index=list(self.parameter_names))

    def to_dict(self) -> dict:
        """JSON-able summary."""
        return dict(
            method="output_error", states=list(self.model.states), inputs=list(self.model.inputs),
            outputs=list(self.outputs), channels=dict(self.channels), A=self.A.tolist(), B=self.B.tolist(),
            A_se=self.A_se.tolist(), B_se=self.B_se.tolist(), A_cr=self.A_cr.tolist(), B_cr=self.B_cr.tolist(),
            free_A=self.free_A.tolist(), free_B=self.free_B.tolist(),
            x0=self.x0.tolist(), x0_se=[None if not np.isfinite(v) else float(v) for v in self.x0_se],
            bias=dict(self.bias), bias_se=dict(self.bias_se), noise_std=dict(self.noise_std),
            residuals={k: {"rms": v["rms"], "r_squared": v["r_squared"],
                           "fraction_outside_band": v["whiteness"]["fraction_outside_band"]}
                       for k, v in self.residuals.items()},
            colouring_factor=self.colouring_factor, fisher_condition=self.fisher_condition,
            modes=[m.to_dict() for m in self.modes], trim=dict(self.trim), cost=self.cost,
            converged=self.converged, relaxations=self.relaxations, settings=dict(self.settings),
            notes=list(self.notes))


# ------------------------------------------------------------------------------------------------
def _kinematic_rows(states: Sequence[str]) -> set[int]:
    return {i for i, s in enumerate(states)
            if s in KINEMATIC_ROWS and all(src in states for src in KINEMATIC_ROWS[s])}


def _parse_free(free_parameters, states, inputs) -> list[tuple[str, int, int]]:
    out = []
    for p in free_parameters:
        txt = str(p).replace(" ", "")
        if len(txt) < 6 or txt[0] not in "AB" or txt[1] != "[" or txt[-1] != "]" or "," not in txt:
            raise LinearModelError(f"free parameter {p!r}: write it as 'A[row_state,col_state]' or "
                                   f"'B[row_state,input]', e.g. 'A[w,q]', 'B[q,eta]'")
        row, col = txt[2:-1].split(",", 1)
        if row not in states:
            raise LinearModelError(f"free parameter {p!r}: no state {row!r}; states are {list(states)}")
        cols = states if txt[0] == "A" else inputs
        if col not in cols:
            raise LinearModelError(f"free parameter {p!r}: no {'state' if txt[0] == 'A' else 'input'} {col!r}; "
                                   f"choose from {list(cols)}")
        out.append((txt[0], states.index(row), cols.index(col)))
    return out


def _prepare(record, model: LinearModel, outputs, channels, trim, trim_window_s, input_hold: str, what: str):
    """The record as the output- and filter-error fits use it: outputs and their channels, C and D
    rows, uniform times, perturbations ``y``, ``u`` about the trim, and the inputs that never move.

    Raises RecordError (option, NaN, sampling), InsufficientDataError (no output channel, no input
    that moves), MissingChannelsError."""
    if input_hold not in ("zoh", "linear"):
        raise RecordError(f"input_hold must be 'zoh' or 'linear', got {input_hold!r}")
    inputs = list(model.inputs)
    all_out = list(model.outputs)
    if outputs is None:
        extra = channels or {}
        outputs = [o for o in all_out if (o in extra and extra[o] in record)
                   or (o in STATE_CHANNELS and STATE_CHANNELS[o] in record)]
        if not outputs:
            raise InsufficientDataError(
                f"none of the model's outputs {all_out} has a channel in the record (channels: "
                f"{', '.join(record.channels)}); give outputs= and channels=")
    outputs = list(outputs)
    oidx = [model.output_index(o) for o in outputs]
    y_ch = _resolve_channels(outputs, STATE_CHANNELS, channels, "output")
    u_ch = _resolve_channels(inputs, INPUT_CHANNELS, channels, "input")
    record.require(*y_ch, *u_ch)
    t = record.t_s
    dt = _uniform_dt(t, what)
    Y = np.column_stack([record[c] for c in y_ch])
    U = np.column_stack([record[c] for c in u_ch])
    for arr, chs in ((Y, y_ch), (U, u_ch)):
        bad = [c for j, c in enumerate(chs) if not np.all(np.isfinite(arr[:, j]))]
        if bad:
            raise RecordError(f"channel(s) {', '.join(bad)} hold NaN or infinite samples; drop or fill them first (flightlab identify --fill-gaps-s S bridges short gaps)")
    for j, o in enumerate(outputs):
        if o == "psi":
            Y[:, j] = np.unwrap(Y[:, j])
    trim_vals, trim_note = _trim_values(t, Y, U, y_ch + u_ch, trim_window_s,
                                        {k: v for k, v in (trim or {}).items() if k in y_ch + u_ch})
    still = [inputs[j] for j in range(len(inputs)) if np.ptp(U[:, j]) <= 1e-9 * max(1.0, abs(trim_vals[u_ch[j]]))]
    if len(still) == len(inputs):
        raise InsufficientDataError(
            f"no input moves in the record ({', '.join(f'{i} ({c})' for i, c in zip(inputs, u_ch))} are constant): "
            "there is no forced response to fit, so no B entry, and no A entry beyond the free response from the "
            "initial state, can be identified. Fly an input (doublet, 3-2-1-1, sweep)")
    y = Y - np.array([trim_vals[c] for c in y_ch])
    u = U - np.array([trim_vals[c] for c in u_ch])
    return (outputs, y_ch, u_ch, model.C[oidx], model.D[oidx], t, dt, y, u, trim_vals, trim_note, still)


def _free_entries(model: LinearModel, free_parameters, still):
    """The A and B entries to estimate (``(which, row, col)``) and their names; default the
    non-zero entries outside the kinematic rows. Raises InsufficientDataError for a B entry of an
    input that never moves."""
    states, inputs = list(model.states), list(model.inputs)
    n, m = len(states), len(inputs)
    kin = _kinematic_rows(states)
    if free_parameters is None:
        free = [("A", i, j) for i in range(n) if i not in kin for j in range(n) if model.A[i, j] != 0]
        free += [("B", i, j) for i in range(n) if i not in kin for j in range(m) if model.B[i, j] != 0]
    else:
        free = _parse_free(free_parameters, states, inputs)
    names = [f"{w}[{states[i]},{(states if w == 'A' else inputs)[j]}]" for w, i, j in free]
    dead_b = [nm for nm, (w, i, j) in zip(names, free) if w == "B" and inputs[j] in still]
    if dead_b:
        raise InsufficientDataError(
            f"parameter(s) {', '.join(dead_b)} belong to input(s) {', '.join(still)} that never move in the record: "
            "they cannot be identified. Excite the input, or leave those entries out of free_parameters=")
    return kin, free, names


def _x0_and_bias(y, C, Dm, outputs, states, estimate_initial_state, estimate_bias):
    """Start of the initial state (the first five samples' mean perturbation of the outputs that
    are states), the output columns with an estimated bias, and ``{state index: output column}``
    for the outputs that are a state."""
    n, p, N = len(states), C.shape[0], y.shape[0]
    state_out = {}   # state index -> output column for outputs that are a state (C row a unit vector)
    for k in range(p):
        nz = np.flatnonzero(C[k])
        if nz.size == 1 and C[k, nz[0]] == 1.0 and not np.any(Dm[k]):
            state_out.setdefault(int(nz[0]), k)
    head = y[: min(5, N)].mean(axis=0)
    x0_init = np.array([head[state_out[i]] if i in state_out else 0.0 for i in range(n)])
    if estimate_bias is True:
        # no bias on the outputs that integrate (the heading, the height) when x0 is estimated: the
        # initial value and a constant offset are then one parameter twice (the c172p phugoid with
        # the height did not converge with both)
        bias_out = [k for k, o in enumerate(outputs) if not (o in ("psi", "h") and estimate_initial_state)]
    elif estimate_bias is False or estimate_bias is None:
        bias_out = []
    else:
        unknown = [o for o in estimate_bias if o not in outputs]
        if unknown:
            raise LinearModelError(f"estimate_bias names output(s) {unknown} that are not fitted; outputs: {outputs}")
        bias_out = [outputs.index(o) for o in estimate_bias]
    return x0_init, bias_out, state_out


def output_error(record, initial_model: LinearModel, *, outputs: Sequence[str] | None = None,
                 free_parameters: Sequence[str] | None = None, estimate_initial_state: bool = True,
                 estimate_bias: bool | Sequence[str] = True, channels: Mapping[str, str] | None = None,
                 trim_window_s: float | None = None, trim: Mapping[str, float] | None = None,
                 input_hold: str = "zoh", max_relaxations: int = 25, tol: float = 1e-3,
                 max_iterations: int = 100,
                 n_samples: int = 2000, confidence: float = 0.95, seed: int | None = 0,
                 name: str | None = None, input_noise: bool = True) -> OutputErrorResult:
    """Maximum-likelihood output-error fit of a linear model to a flight record.

    Parameters
    ----------
    record : FlightRecord
        Uniformly sampled record with the model's input channels and the output channels.
    initial_model : LinearModel
        Start values and structure (states, inputs, C, D), in SI perturbation units.
    outputs : sequence of str, optional
        Model outputs to fit; default every output with a record channel
        (:data:`~lab.ident.equation_error.STATE_CHANNELS` or ``channels``).
    free_parameters : sequence of str, optional
        Entries to estimate, ``"A[w,q]"``, ``"B[q,eta]"``; default the non-zero entries of A and B
        outside the kinematic rows.
    estimate_initial_state : bool
        Estimate ``x₀`` (else it is the mean perturbation of the first five samples of each state
        output, or 0 for a state not measured).
    estimate_bias : bool or sequence of str
        Estimate a bias on every output (True; except ψ and h, which integrate, when ``x₀`` is
        estimated), on none, or on the outputs named.
    channels : dict, optional
        Extra name -> channel mapping for inputs and outputs.
    trim_window_s, trim
        As :func:`lab.ident.equation_error.equation_error`: how the reference values are found.
    input_hold : {"zoh", "linear"}
        Inter-sample behaviour of the inputs in the discretisation: held (default; the lab's
        records) or linear (point samples; :func:`lab.ident.pipeline.record_surface_hold` says
        which a record needs).
    max_relaxations : int
        Most noise-covariance updates.
    tol : float
        Relative change in R that ends the relaxation.
    max_iterations : int
        Most Levenberg–Marquardt evaluations per optimisation (``max_iterations × (P + 1)`` as
        scipy counts them), and the fit's budget: ``max_iterations × (P + 1)²`` model runs over
        all the relaxations together, counted here (each step costs a finite-difference Jacobian
        of P runs); a fit that spends it is returned as not converged, at the best point seen.
    n_samples, confidence, seed
        Monte Carlo draws for the mode intervals, their probability, the seed.
    input_noise : bool
        Add the measured inputs' noise to the covariance (default): the model is driven by the
        *measured* surface positions, and their noise, passed through the model, moves the
        estimates by more than the Cramér-Rao bounds of the output noise say
        (:func:`_input_noise_middle`). ``settings["input_noise_std"]`` has the noise estimated per
        input, in the input's own SI unit (rad for the surfaces, 0..1 for the throttle);
        ``settings["input_noise_variance_share"]`` the median share of the parameters' variance
        it adds.

    Returns
    -------
    OutputErrorResult

    Raises
    ------
    lab.errors.MissingChannelsError
        If the record lacks an input or output channel.
    lab.errors.InsufficientDataError
        For too few samples for the number of parameters, or a parameter the record does not
        excite (zero sensitivity: an input that never moves).
    lab.errors.LinearModelError
        For a malformed ``free_parameters`` entry or an unknown output.
    """
    model = initial_model
    states, inputs = list(model.states), list(model.inputs)
    n, m = len(states), len(inputs)
    all_out = list(model.outputs)
    (outputs, y_ch, u_ch, C, Dm, t, dt, y, u, trim_vals, trim_note,
     still) = _prepare(record, model, outputs, channels, trim, trim_window_s, input_hold, "output error")
    p = len(outputs)
    N = t.size

    # ---- parameters
    A0, B0 = model.A.copy(), model.B.copy()
    kin, free, names = _free_entries(model, free_parameters, still)
    n_ab = len(free)
    x0_init, bias_out, state_out = _x0_and_bias(y, C, Dm, outputs, states, estimate_initial_state, estimate_bias)
    if estimate_initial_state:
        names += [f"x0[{s}]" for s in states]
    names += [f"bias[{outputs[k]}]" for k in bias_out]
    P = len(names)
    if P == 0:
        raise LinearModelError("nothing to estimate: no free parameters, initial state or biases")
    if N * p < 5 * P or N < 10:
        raise InsufficientDataError(
            f"the record is too short for output error: {N} samples x {p} outputs for {P} parameters "
            f"(needs at least 5 data per parameter). Use a longer record or fewer free parameters")

    theta0 = np.concatenate([[A0[i, j] if w == "A" else B0[i, j] for w, i, j in free],
                             x0_init if estimate_initial_state else [], np.zeros(len(bias_out))])

    def unpack(th):
        A, B = A0.copy(), B0.copy()
        for val, (w, i, j) in zip(th[:n_ab], free):
            (A if w == "A" else B)[i, j] = val
        k = n_ab
        if estimate_initial_state:
            x0 = th[k:k + n]
            k += n
        else:
            x0 = x0_init
        b = np.zeros(p)
        b[bias_out] = th[k:k + len(bias_out)]
        return A, B, x0, b

    def predict(th):
        A, B, x0, b = unpack(th)
        with np.errstate(over="ignore", invalid="ignore"):
            Phi, G0, G1 = discretise(A, B, dt, input_hold)
            if not (np.all(np.isfinite(Phi)) and np.all(np.isfinite(G0)) and np.all(np.isfinite(G1))):
                # a trial step of the optimiser into a wildly unstable model: no response, the
                # residual weighting below turns it into a large penalty
                return np.full((N, p), np.nan)
            X = simulate_discrete(Phi, G0, G1, u, x0)
            return X @ C.T + u @ Dm.T + b

    def residual(th):
        return y - predict(th)

    # ---- relaxation: optimise θ with R fixed, then update R
    v = residual(theta0)
    if not np.all(np.isfinite(v)):
        raise LinearModelError("the initial model's response is not finite over the record (an unstable start "
                               "model?); start from an equation-error fit")
    # floor on R: a noise-free record would otherwise weight its residuals without bound
    R_floor = np.maximum((1e-8 * np.sqrt(np.mean(y ** 2, axis=0))) ** 2, 1e-300)
    R = np.maximum(np.mean(v ** 2, axis=0), R_floor)
    theta = theta0
    converged = False
    opt_ok = True
    relax = 0
    # one budget of model runs over all the relaxations, counted here (what scipy's "lm" counts in
    # nfev, with or without the finite-difference Jacobian's runs, depends on its version): a fit
    # that cannot settle (a drifting gyro the model has no term for) had spent a fresh one in every
    # relaxation, minutes on one record. The best point seen is kept when it runs out.
    runs = {"left": max_iterations * (P + 1) ** 2}

    class _Spent(Exception):
        pass

    for relax in range(1, max_relaxations + 1):
        sig = np.sqrt(R)

        def wres(th, sig=sig):
            if runs["left"] <= 0:
                raise _Spent
            runs["left"] -= 1
            r = np.nan_to_num(residual(th) / sig, nan=1e6, posinf=1e6, neginf=-1e6).ravel()
            with np.errstate(over="ignore"):      # a diverging trial's huge finite residuals: cost inf, not kept
                cost = float(r @ r)
            if cost < runs["best"][0]:
                runs["best"] = (cost, np.array(th, float))
            return r

        runs["best"] = (np.inf, theta)
        try:
            sol = least_squares(wres, theta, method="lm", x_scale="jac", xtol=1e-10, ftol=1e-10, gtol=1e-10,
                                max_nfev=max_iterations * (P + 1))
            opt_ok = sol.status > 0
            theta = sol.x
        except _Spent:
            opt_ok = False
            theta = runs["best"][1]
            sol = None
        v = residual(theta)
        R_new = np.maximum(np.mean(v ** 2, axis=0), R_floor)
        change = float(np.max(np.abs(R_new - R) / R))
        R = R_new
        if change < tol:
            converged = opt_ok
            break
        if not opt_ok:
            break                          # the optimiser's budget is spent: not converged

    # ---- sensitivities at the solution (central differences) and the covariances
    sig = np.sqrt(R)
    S = np.empty((N, p, P))
    for k in range(P):
        h = 1e-6 * max(abs(theta[k]), 1e-3 * _typical(theta, names, k))
        tp, tm = theta.copy(), theta.copy()
        tp[k] += h
        tm[k] -= h
        S[:, :, k] = (predict(tp) - predict(tm)) / (2 * h)
    Sw = S / sig[None, :, None]
    Mf = np.einsum("nop,noq->pq", Sw, Sw)
    dead = [names[k] for k in range(P) if not Mf[k, k] > 1e-300 * max(1.0, np.max(np.diag(Mf)))]
    if dead:
        raise InsufficientDataError(
            f"parameter(s) {', '.join(dead)} do not affect the fitted outputs over this record (zero sensitivity): "
            "the input that would reveal them does not move, or no output sees them. Excite them, add outputs, "
            "or fix them (free_parameters=)")
    d = 1.0 / np.sqrt(np.diag(Mf))
    Mn = Mf * np.outer(d, d)
    fisher_cond = float(np.linalg.cond(Mn))
    Mn_inv = np.linalg.pinv(Mn, rcond=1e-13)
    cov_cr = Mn_inv * np.outer(d, d)
    e = v / sig
    max_lag = _lag_window(e)
    middle = coloured_middle(Sw, e, max_lag)
    cov = cov_cr @ middle @ cov_cr
    cov_coloured = cov
    in_sd, middle_in, cov_in = {}, None, None
    if input_noise:
        A_, B_, _x0, _b = unpack(theta)
        in_sd, middle_in = _input_noise_middle(A_, B_, C, Dm, dt, input_hold, u, Sw, sig)
        if middle_in is not None:
            cov_in = cov_cr @ middle_in @ cov_cr
            cov = cov + cov_in
    singular = not fisher_cond <= FISHER_SINGULAR_CONDITION
    if singular:
        # the pseudo-inverse drops the directions the record holds no information on, and so gives
        # them zero variance: intervals 1e-10 wide on a spiral in turbulence (condition 1e17-1e18).
        # Those parameters are not identified; say so rather than claim a precision
        cov = np.full_like(cov, np.nan)
        cov_cr = np.full_like(cov_cr, np.nan)
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    cr = np.sqrt(np.clip(np.diag(cov_cr), 0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        input_share = (float("nan") if singular or cov_in is None
                       else float(np.nanmedian(np.clip(np.diag(cov_in), 0, None) / np.diag(cov))))
    with np.errstate(divide="ignore", invalid="ignore"):
        colour = (float("nan") if singular else
                  float(np.nanmedian(np.sqrt(np.clip(np.diag(cov_coloured), 0, None)) / cr)))

    A, B, x0, b = unpack(theta)
    A_se, B_se, A_cr, B_cr = (np.zeros((n, n)), np.zeros((n, m)), np.zeros((n, n)), np.zeros((n, m)))
    free_A, free_B = np.zeros((n, n), bool), np.zeros((n, m), bool)
    for k, (w, i, j) in enumerate(free):
        (A_se if w == "A" else B_se)[i, j] = se[k]
        (A_cr if w == "A" else B_cr)[i, j] = cr[k]
        (free_A if w == "A" else free_B)[i, j] = True
    x0_se = np.full(n, np.nan)
    if estimate_initial_state:
        x0_se = se[n_ab:n_ab + n].copy()
    kb = n_ab + (n if estimate_initial_state else 0)
    bias = {outputs[k]: float(b[k]) for k in bias_out}
    bias_se = {outputs[k]: float(se[kb + i]) for i, k in enumerate(bias_out)}

    y_model = y - v
    resid = {}
    for k, o in enumerate(outputs):
        ss = float(np.sum((y[:, k] - y[:, k].mean()) ** 2))
        resid[o] = dict(rms=float(np.sqrt(np.mean(v[:, k] ** 2))),
                        r_squared=1.0 - float(v[:, k] @ v[:, k]) / ss if ss > 0 else float("nan"),
                        whiteness=whiteness(v[:, k]))

    ident = from_matrices(A, B, states=states, inputs=inputs, C=model.C, D=model.D, outputs=all_out,
                          state_units=model.state_units, input_units=model.input_units,
                          output_units=model.output_units,
                          name=name or f"{model.name} (output error)", axes=model.axes, frame=model.frame,
                          length_unit=model.length_unit, flight_condition=model.flight_condition,
                          source="output_error", notes=(f"output error from {model.name!r}", trim_note))
    # the coloured middle is a lag-window estimate from this record: fixed-b critical values
    # (lab.ident.fixed_b; lag_window_dof is the spectral degrees of freedom, reported)
    cov_dof = lag_window_dof(e.shape[0], max_lag)
    cov_b = bandwidth_fraction(e.shape[0], max_lag)
    crit = critical_value(cov_b, confidence, "bartlett")
    # (no covariance: no draws, and the modes come without intervals)
    draws = np.full((1, theta.size), np.nan) if singular else _draws(theta, cov, int(n_samples), seed)
    A_samples = np.repeat(A[None], draws.shape[0], axis=0)
    for k, (w, i, j) in enumerate(free):
        if w == "A":
            A_samples[:, i, j] = draws[:, k]
    modes = modes_with_intervals(ident, A_samples, confidence=confidence, critical_value=crit)

    notes = []
    if not opt_ok:
        notes.append("the optimiser stopped without converging: "
                     + (sol.message if sol is not None else
                        f"its budget of {max_iterations * (P + 1) ** 2} model runs is spent"))
    if not converged and opt_ok:
        notes.append(f"the noise covariance was still changing after {max_relaxations} relaxations")
    # the least-determined combination of the (normalised) parameters: who trades off with whom
    ev, V = np.linalg.eigh(Mn)
    lead = np.abs(V[:, 0])
    weakest = [names[k] for k in np.argsort(-lead) if lead[k] >= 0.3 * lead.max()]
    if singular:
        notes.append(f"the Fisher matrix is singular to working precision (condition {fisher_cond:.3g} > "
                     f"{FISHER_SINGULAR_CONDITION:.0e}): some combinations of the parameters do not affect the outputs "
                     f"over this record (the least determined: {', '.join(weakest)}), so they are not identified and "
                     "no interval is given. Excite the mode more, or fix parameters (free_parameters=)")
    elif fisher_cond > 1e8:
        notes.append(f"the Fisher matrix is ill-conditioned (condition {fisher_cond:.3g}): some parameters trade "
                     f"off against each other (the least determined combination: {', '.join(weakest)}); their "
                     "bounds are large")
    settings = dict(input_hold=input_hold, sample_interval_s=dt, samples=int(N), trim=trim_note,
                    fisher_weakest=weakest,
                    covariance_lags=max_lag, covariance_dof=cov_dof, covariance_bandwidth_fraction=cov_b, critical_value=crit, max_relaxations=max_relaxations, tol=tol, max_iterations=max_iterations, n_samples=int(n_samples), confidence=confidence,
                    seed=seed, estimate_initial_state=bool(estimate_initial_state),
                    biased_outputs=[outputs[k] for k in bias_out],
                    input_noise=bool(input_noise),
                    input_noise_std={inputs[i]: v for i, v in in_sd.items()},
                    input_noise_variance_share=input_share)
    return OutputErrorResult(
        model=ident, initial_model=model, outputs=tuple(outputs),
        channels=dict(zip(outputs + inputs, y_ch + u_ch)), A=A, B=B, A_se=A_se, B_se=B_se, A_cr=A_cr,
        B_cr=B_cr, free_A=free_A, free_B=free_B, x0=np.asarray(x0, float), x0_se=x0_se, bias=bias,
        bias_se=bias_se, noise_std={o: float(s) for o, s in zip(outputs, sig)}, residuals=resid,
        parameter_names=tuple(names), parameters=theta, covariance=cov, covariance_cr=cov_cr,
        colouring_factor=colour, fisher_condition=fisher_cond, modes=modes, trim=trim_vals,
        cost=float(0.5 * np.sum((v / sig) ** 2)), converged=bool(converged), relaxations=int(relax),
        settings=settings, t_s=t, y_measured=y, y_model=y_model, notes=tuple(notes))


def input_noise_std(u: np.ndarray) -> np.ndarray:
    """White-noise standard deviation of each input column, from its second differences.

    ``σ = 1.4826 · MAD(Δ²u) / √6``: a second difference of white noise has variance 6σ², a smooth
    input's (a pilot's, sampled fast) is near zero, and the median ignores the few samples at a
    step's edges, so a pulse or a 3-2-1-1 reads its noise, not its steps. Zero for a noise-free
    record. Not for every record: a resampled (interpolated) input's noise is no longer white and
    reads low (0.001 read 0.0005 after linear resampling to 60 Hz), a quantised one with noise
    below a step reads 0, and a fast input's own curvature reads as noise (a 2 Hz sine sampled at
    50 Hz: 2.6 % of its amplitude) — the covariance term is then low or high in proportion."""
    u = np.atleast_2d(np.asarray(u, float).T).T
    if u.shape[0] < 5:
        return np.zeros(u.shape[1])
    d2 = np.diff(u, n=2, axis=0)
    mad = np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0)
    return 1.4826 * mad / np.sqrt(6.0)


def _input_noise_middle(A, B, C, Dm, dt, input_hold, u, Sw, sig):
    """The inputs' measurement noise as a covariance middle: ``({input: σ}, Σ_i σ_i² H_i H_iᵀ)``.

    Output error drives the model with the measured inputs ``u + n``. At the estimate the weighted
    residual then holds ``−G n / σ_y`` (G the model's response to the inputs), and the estimate
    moves by ``δθ = M⁻¹ Sᵀ R^{-1/2} (G n / σ_y)``: with white input noise of variance σ_i² its
    covariance is ``M⁻¹ [Σ_i σ_i² H_i H_iᵀ] M⁻¹``, ``H_i[j, m] = Σ_k Σ_o S_w[k, o, j] g_i[k − m, o]``
    (``g_i`` the weighted impulse response of input i). Cramér-Rao bounds count the output noise
    only; the input noise is what they miss where the model amplifies an input (measured on the
    jetstream's phugoid in still air with the light instrumentation: the estimates spread 0.30 %
    in ω_n where the bounds said 0.05 %, and 0.016 % with the surfaces' noise switched off). The
    residual-based middle sees part of the same term when the lag window spans the model's
    response; the sum errs on the wide side. ``None`` for a noise-free input."""
    from scipy.signal import fftconvolve

    sd = input_noise_std(u)
    out = {i: float(v) for i, v in enumerate(sd)}
    if not np.any(sd > 0):
        return out, None
    N, p, P = Sw.shape
    n, m = B.shape
    Phi, G0, G1 = discretise(A, B, dt, input_hold)
    middle = np.zeros((P, P))
    for i in range(m):
        if not sd[i] > 0:
            continue
        # the impulse at sample 1 of N + 1: with a first-order hold a sample acts on the step before
        # it too (Γ1), which an impulse at sample 0 would drop
        imp = np.zeros((N + 1, m))
        imp[1, i] = 1.0
        g = ((simulate_discrete(Phi, G0, G1, imp, np.zeros(n)) @ C.T + imp @ Dm.T) / sig[None, :])[1:]
        H = np.zeros((P, N))
        for o in range(p):
            if not np.any(g[:, o]):
                continue
            # H[j, m] = Σ_k Sw[k, o, j] g[k - m, o]: the correlation of the sensitivity with the response
            full = fftconvolve(Sw[:, o, :], g[::-1, o][:, None], axes=0)
            H += full[N - 1:, :].T
        if np.any(G1):
            # the first sample has no step before it for its first-order-hold term: its own response
            g0 = (simulate_discrete(Phi, G0, G1, imp[1:], np.zeros(n)) @ C.T + imp[1:] @ Dm.T) / sig[None, :]
            H[:, 0] = np.einsum("kop,ko->p", Sw, g0)
        middle += sd[i] ** 2 * (H @ H.T)
    return out, middle


def _typical(theta: np.ndarray, names: Sequence[str], k: int) -> float:
    """A typical magnitude for the finite-difference step of parameter k (same kind of parameter)."""
    kind = names[k].split("[", 1)[0]
    vals = [abs(theta[i]) for i, nm in enumerate(names) if nm.split("[", 1)[0] == kind and theta[i] != 0]
    return float(np.median(vals)) if vals else 1.0


def output_error_from_equation_error(record, eq_result, **kwargs) -> OutputErrorResult:
    """Output error started from an :class:`~lab.ident.equation_error.EquationErrorResult`.

    The equation-error model is the start, its estimated entries are the free parameters (unless
    ``free_parameters`` is given) and its trim the reference (unless ``trim`` or
    ``trim_window_s`` is given). Other keywords go to :func:`output_error`.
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
    return output_error(record, eq_result.model, **kwargs)
