"""Time responses of a linear model: step, impulse, forced; steady state, initial and final values.

* steady state of a unit step, ``y_ss = −C A⁻¹ B + D`` (Final Value Theorem, Cook 5.33, 5.112);
* initial and final values of step and impulse responses from the factored transfer function
  (5.33-5.34), saying when the Final Value Theorem does not apply (an unstable or free-integrator
  pole);
* the closed-form step response as a sum of modal terms (5.32, 5.113):
  ``y(t) = y_ss + Σ a e^{σt}(cos ωt + b sin ωt) + Σ c e^{λt}``;
* :func:`step`, :func:`impulse`, :func:`forced` simulations returning a :class:`Response`.

Pure functions of matrices: no simulator.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from lab.errors import LinearModelError

__all__ = [
    "Response",
    "step",
    "impulse",
    "forced",
    "steady_state",
    "initial_value",
    "final_value",
    "closed_form_step",
    "ModalTerm",
    "ClosedFormStep",
]


@dataclass(frozen=True)
class Response:
    """A simulated response: time [s], one array per output and per input, with units."""

    time_s: np.ndarray
    outputs: dict[str, np.ndarray]
    output_units: dict[str, str]
    inputs: dict[str, np.ndarray]
    input_units: dict[str, str]
    kind: str
    model_name: str = ""

    def to_pandas(self):
        """One column per signal, named ``name [unit]``, indexed by ``time [s]``."""
        import pandas as pd

        data = {f"{k} [{self.input_units[k]}]": v for k, v in self.inputs.items()}
        data.update({f"{k} [{self.output_units[k]}]": v for k, v in self.outputs.items()})
        return pd.DataFrame(data, index=pd.Index(self.time_s, name="time [s]"))

    def peak(self, output: str) -> tuple[float, float]:
        """(time [s], value) of the largest |output|."""
        y = self.outputs[output]
        i = int(np.argmax(np.abs(y)))
        return float(self.time_s[i]), float(y[i])


def _time(T, model, n=2000):
    if T is None:
        poles = model.sys.poles()
        slow = [abs(p.real) for p in poles if p.real < -1e-9]
        tmax = 5.0 / min(slow) if slow else 100.0
        T = np.linspace(0, min(tmax, 1e4), n)
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or len(T) < 2 or np.any(np.diff(T) <= 0):
        raise LinearModelError("the time vector must be 1-D, increasing, with at least 2 points")
    return T


def forced(model, T, U: dict[str, np.ndarray] | np.ndarray, *, X0=None,
           kind: str = "forced") -> Response:
    """Response to input histories (``control.forced_response``, linear interpolation).

    Parameters
    ----------
    model : LinearModel
    T : array_like
        Time [s].
    U : dict or ndarray
        ``{input name: array}`` in the model's input units (missing inputs are zero), or an
        array of shape (m, len(T)).
    X0 : array_like, optional
        Initial perturbation state [state units].
    """
    T = _time(T, model)
    m = len(model.inputs)
    if isinstance(U, dict):
        bad = [k for k in U if k not in model.inputs]
        if bad:
            raise LinearModelError(f"unknown input(s) {bad}; the model's inputs are "
                                   f"{list(model.inputs)}")
        Ua = np.zeros((m, len(T)))
        for k, v in U.items():
            Ua[model.input_index(k)] = np.broadcast_to(np.asarray(v, float), T.shape)
    else:
        Ua = np.asarray(U, dtype=float).reshape(m, len(T))
    res = control.forced_response(model.sys, T, Ua, X0=0 if X0 is None else X0)
    Y = np.atleast_2d(res.outputs)
    return Response(time_s=T, outputs={o: Y[k] for k, o in enumerate(model.outputs)},
                    output_units=dict(zip(model.outputs, model.output_units)),
                    inputs={i: Ua[k] for k, i in enumerate(model.inputs)},
                    input_units=dict(zip(model.inputs, model.input_units)), kind=kind,
                    model_name=model.name)


def step(model, input: str, T=None, amplitude: float = 1.0) -> Response:
    """Response to a step of ``amplitude`` [input units] in ``input`` at t = 0 (5.4)."""
    model.input_index(input)
    T = _time(T, model)
    return forced(model, T, {input: np.full(T.shape, float(amplitude))}, kind="step")


def impulse(model, input: str, T=None, amplitude: float = 1.0) -> Response:
    """Response to an impulse of area ``amplitude`` [input units · s] in ``input``.

    Computed exactly as the free response from ``x(0+) = B u`` plus, for biproper outputs, the
    feed-through impulse is not representable and is omitted (its area is reported by
    :func:`initial_value`).
    """
    i = model.input_index(input)
    T = _time(T, model)
    x0 = model.B[:, i] * amplitude
    res = control.initial_response(model.sys, T, X0=x0)
    Y = np.atleast_2d(res.outputs)
    zero = {k: np.zeros_like(T) for k in model.inputs}
    return Response(time_s=T, outputs={o: Y[k] for k, o in enumerate(model.outputs)},
                    output_units=dict(zip(model.outputs, model.output_units)), inputs=zero,
                    input_units=dict(zip(model.inputs, model.input_units)), kind="impulse",
                    model_name=model.name)


def steady_state(model) -> "pandas.DataFrame":  # noqa: F821
    """Steady-state response to a unit step in each input: ``−C A⁻¹ B + D`` (5.33, 5.112).

    Raises
    ------
    LinearModelError
        If A is singular (a free integrator such as ψ or h): the step response then ramps; use
        :func:`final_value` per transfer function, which reports which outputs settle.
    """
    import pandas as pd

    A = model.A
    try:
        X = -np.linalg.solve(A, model.B)
    except np.linalg.LinAlgError:
        raise LinearModelError(
            f"A of {model.name!r} is singular (a zero root: heading or height), so −C A⁻¹ B does "
            "not exist; outputs driven by that integrator ramp. Use final_value() per transfer "
            "function.") from None
    if np.linalg.cond(A) > 1e14:
        raise LinearModelError(f"A of {model.name!r} is numerically singular (condition "
                               f"{np.linalg.cond(A):.2g}); see final_value()")
    Y = model.C @ X + model.D
    idx = [f"{o} [{u}]" for o, u in zip(model.outputs, model.output_units)]
    cols = [f"{i} [{u}]" for i, u in zip(model.inputs, model.input_units)]
    return pd.DataFrame(Y, index=idx, columns=cols)


def _fvt_applies(tf, kind):
    """Poles after cancellation must be in the open left half plane (one at 0 allowed for step)."""
    p = tf.poles
    tol = 1e-9 * max(1.0, float(np.max(np.abs(p))) if len(p) else 1.0)
    at0 = [x for x in p if abs(x) <= tol]
    rest = [x for x in p if abs(x) > tol]
    return all(x.real < 0 for x in rest), len(at0)


def final_value(tf, kind: str = "step") -> float:
    """Final value of the step or impulse response, lim s→0 s·G(s)·U(s) (5.33).

    Returns ``±inf`` when a free integrator makes the response ramp, and ``nan`` when the Final
    Value Theorem does not apply (an uncancelled pole in the right half plane or on the imaginary
    axis away from zero).
    """
    if tf.is_zero:
        return 0.0
    ok, n0 = _fvt_applies(tf, kind)
    if not ok:
        return math.nan
    if kind == "step":
        if n0 == 0:
            return tf.dc_gain()
        g = _gain_without_origin_poles(tf)
        return math.copysign(math.inf, g) if n0 >= 1 else g
    if kind == "impulse":
        if n0 == 0:
            return 0.0
        if n0 == 1:
            return _gain_without_origin_poles(tf)
        return math.copysign(math.inf, _gain_without_origin_poles(tf))
    raise LinearModelError(f"kind must be 'step' or 'impulse', got {kind!r}")


def _gain_without_origin_poles(tf):
    tol = 1e-9 * max(1.0, float(np.max(np.abs(tf.poles))) if len(tf.poles) else 1.0)
    p = [x for x in tf.poles if abs(x) > tol]
    num = tf.gain * np.prod([-z for z in tf.zeros]) if len(tf.zeros) else tf.gain
    den = np.prod([-x for x in p]) if p else 1.0
    return float(np.real(num / den))


def initial_value(tf, kind: str = "step") -> float:
    """Initial value y(0+) of the step or impulse response, lim s→∞ s·G(s)·U(s) (5.34).

    Step: k for a biproper response (immediate jump, e.g. normal acceleration), else 0.
    Impulse: k when the relative degree is 1, 0 when higher, ``±inf`` for a biproper response.
    """
    if tf.is_zero:
        return 0.0
    r = tf.relative_degree
    if kind == "step":
        return float(tf.gain) if r == 0 else 0.0
    if kind == "impulse":
        if r == 0:
            return math.copysign(math.inf, tf.gain)
        return float(tf.gain) if r == 1 else 0.0
    raise LinearModelError(f"kind must be 'step' or 'impulse', got {kind!r}")


@dataclass(frozen=True)
class ModalTerm:
    """One term of a closed-form response: ``a e^{σt}(cos ωt + b sin ωt)`` or ``c e^{λt}``."""

    sigma: float
    omega: float
    amplitude: float
    sin_ratio: float

    def __call__(self, t):
        t = np.asarray(t, float)
        if self.omega == 0:
            return self.amplitude * np.exp(self.sigma * t)
        return self.amplitude * np.exp(self.sigma * t) * (np.cos(self.omega * t)
                                                           + self.sin_ratio * np.sin(self.omega * t))


@dataclass(frozen=True)
class ClosedFormStep:
    """Closed-form unit-step response ``y(t) = steady + Σ terms`` (5.32, 5.113)."""

    steady: float
    terms: tuple[ModalTerm, ...] = field(default=())

    def __call__(self, t):
        t = np.asarray(t, float)
        return self.steady + sum((term(t) for term in self.terms), np.zeros_like(t))

    def to_string(self, digits: int = 4) -> str:
        parts = [f"{self.steady:.{digits}g}"]
        for m in self.terms:
            if m.omega == 0:
                parts.append(f"{m.amplitude:+.{digits}g} e^({m.sigma:.{digits}g} t)")
            else:
                parts.append(f"{m.amplitude:+.{digits}g} e^({m.sigma:.{digits}g} t)"
                             f"(cos {m.omega:.{digits}g}t {m.sin_ratio:+.{digits}g} sin "
                             f"{m.omega:.{digits}g}t)")
        return " ".join(parts)


def closed_form_step(tf) -> ClosedFormStep:
    """Partial-fraction (residue) expansion of G(s)/s for distinct, stable-or-not poles (5.32).

    A pair p = σ ± jω with residue r gives ``2 Re r · e^{σt}(cos ωt − (Im r / Re r) sin ωt)``.

    Raises
    ------
    LinearModelError
        For repeated poles or a pole at the origin (not a case the book's closed form covers).
    """
    p = list(tf.poles)
    if any(abs(x) < 1e-12 for x in p):
        raise LinearModelError("closed_form_step needs no pole at the origin (cancel it first)")
    for i in range(len(p)):
        for j in range(i + 1, len(p)):
            if abs(p[i] - p[j]) < 1e-9 * max(1.0, abs(p[i])):
                raise LinearModelError("closed_form_step needs distinct poles")
    num = lambda s: tf.gain * np.prod([s - z for z in tf.zeros])  # noqa: E731
    steady = float(np.real(num(0.0) / np.prod([-x for x in p]))) if p else float(tf.gain)
    terms = []
    for i, pi in enumerate(p):
        if pi.imag < 0:
            continue
        others = [pj for j, pj in enumerate(p) if j != i]
        r = num(pi) / (pi * np.prod([pi - pj for pj in others]))
        if pi.imag == 0:
            terms.append(ModalTerm(sigma=pi.real, omega=0.0, amplitude=float(np.real(r)),
                                   sin_ratio=0.0))
        else:
            a = 2 * r.real
            b = -r.imag / r.real if r.real != 0 else math.inf
            terms.append(ModalTerm(sigma=pi.real, omega=pi.imag, amplitude=float(a),
                                   sin_ratio=float(b)))
    terms.sort(key=lambda m: abs(complex(m.sigma, m.omega)))
    return ClosedFormStep(steady=steady, terms=tuple(terms))
