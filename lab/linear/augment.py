"""Derived outputs and augmented states (Cook 5.5, 5.7; Example 5.8).

Each function takes a :class:`~lab.linear.model.LinearModel` and returns a new one:

* :func:`with_output` — any output ``y = c x + c_dot ẋ`` (and so ``+ c_dot B u``) by state names;
* :func:`with_normal_acceleration` — ``a_z = ẇ − U_e q − x_p q̇`` at the cg or at a pilot station
  ``x_p`` ahead of it (5.47): biproper and non-minimum phase;
* :func:`with_alpha` — incidence α replacing w as a state, ``α = (U_e w − W_e u)/V₀²``
  (= w/V₀ in wind axes);
* :func:`with_beta` — sideslip β = v/V₀ replacing v;
* :func:`with_height` — height h as a state, ``ḣ = u sin θ_e − w cos θ_e + (U_e cos θ_e + W_e sin
  θ_e) θ`` (= U_e θ − w in wind axes, level flight);
* :func:`with_flight_path_angle` — output γ = θ − α;
* :func:`with_engine_lag` — thrust τ as a state driven by the throttle ε through a first-order lag
  ``τ̇ = (k_τ/T_τ) ε − τ/T_τ`` (2.34, 5.132).

The equilibrium (``V0``, ``U_e``, ``W_e``, ``theta_e``) is taken from the model's
``flight_condition`` unless given.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Mapping

import control
import numpy as np

from lab.errors import LinearModelError

__all__ = [
    "with_output",
    "with_normal_acceleration",
    "with_alpha",
    "with_beta",
    "with_height",
    "with_flight_path_angle",
    "with_engine_lag",
    "state_combination",
]


def _eq(model, key, given=None):
    if given is not None:
        return float(given)
    fc = model.flight_condition
    if key in fc and fc[key] is not None:
        return float(fc[key])
    if key in ("U_e", "W_e") and "V0" in fc:
        a = fc.get("alpha_e", 0.0)
        return fc["V0"] * (math.cos(a) if key == "U_e" else math.sin(a))
    if key in ("theta_e", "alpha_e"):
        return 0.0
    raise LinearModelError(f"model {model.name!r} does not record {key} in its flight condition; "
                           f"pass it explicitly")


def state_combination(model, coeffs: Mapping[str, float]) -> np.ndarray:
    """Row vector r such that r·x equals Σ coeffs[name]·name, in the model's states.

    Canonical names missing from the model are rewritten through the model's own states where
    the lab knows the relation: ``w`` via α (``w = (V₀² α + W_e u)/U_e``), ``v`` via β (``v = V₀ β``),
    ``alpha`` via w and u, ``beta`` via v.
    """
    row = np.zeros(len(model.states))
    for name, c in coeffs.items():
        if c == 0:
            continue
        if name in model.states:
            row[model.state_index(name)] += c
        elif name == "w" and "alpha" in model.states:
            V0, U_e, W_e = _eq(model, "V0"), _eq(model, "U_e"), _eq(model, "W_e")
            row += state_combination(model, {"alpha": c * V0 ** 2 / U_e, "u": c * W_e / U_e})
        elif name == "alpha" and "w" in model.states:
            V0, U_e, W_e = _eq(model, "V0"), _eq(model, "U_e"), _eq(model, "W_e")
            row += state_combination(model, {"w": c * U_e / V0 ** 2, "u": -c * W_e / V0 ** 2})
        elif name == "v" and "beta" in model.states:
            row += state_combination(model, {"beta": c * _eq(model, "V0")})
        elif name == "beta" and "v" in model.states:
            row += state_combination(model, {"v": c / _eq(model, "V0")})
        else:
            raise LinearModelError(f"model {model.name!r} cannot form {name!r} from its states "
                                   f"{list(model.states)}")
    return row


def _rebuild(model, A, B, C, D, states, inputs, outputs, state_units, input_units, output_units,
             notes=(), keep_prime=False, flight_condition=None):
    sys = control.ss(A, B, C, D, states=list(states), inputs=list(inputs), outputs=list(outputs))
    return replace(model, sys=sys, state_units=tuple(state_units), input_units=tuple(input_units),
                   output_units=tuple(output_units),
                   M=model.M if keep_prime else None,
                   A_prime=model.A_prime if keep_prime else None,
                   B_prime=model.B_prime if keep_prime else None,
                   notes=tuple(model.notes) + tuple(notes),
                   flight_condition=dict(flight_condition or model.flight_condition))


def with_output(model, name: str, c: Mapping[str, float] | None = None,
                c_dot: Mapping[str, float] | None = None, *, unit: str) -> "LinearModel":  # noqa: F821
    """Append the output ``y = c·x + c_dot·ẋ`` (so ``C_y = c + c_dot A``, ``D_y = c_dot B``).

    Parameters
    ----------
    name : str
        Output name (must be new).
    c, c_dot : mapping of state name → coefficient
        Coefficients on the states and on their derivatives.
    unit : str
        Unit of the output.
    """
    if name in model.outputs:
        raise LinearModelError(f"model {model.name!r} already has an output {name!r}")
    r = state_combination(model, c or {})
    rd = state_combination(model, c_dot or {})
    Crow = r + rd @ model.A
    Drow = rd @ model.B
    C = np.vstack([model.C, Crow])
    D = np.vstack([model.D, Drow])
    return _rebuild(model, model.A, model.B, C, D, model.states, model.inputs,
                    model.outputs + (name,), model.state_units, model.input_units,
                    model.output_units + (unit,), keep_prime=True)


def with_normal_acceleration(model, x_p: float = 0.0, *, name: str | None = None,
                             U_e: float | None = None) -> "LinearModel":  # noqa: F821
    """Add the normal acceleration ``a_z = ẇ − U_e q − x_p q̇`` [length/s², positive down] (5.47).

    Parameters
    ----------
    x_p : float
        Distance of the station ahead of the cg [model length unit]; 0 for the cg.
    name : str, optional
        Default ``"a_z"`` at the cg, ``"a_z_pilot"`` otherwise.
    """
    U = _eq(model, "U_e", U_e)
    nm = name or ("a_z" if x_p == 0 else "a_z_pilot")
    c_dot = {"w": 1.0}
    if x_p:
        c_dot["q"] = -float(x_p)
    return with_output(model, nm, {"q": -U}, c_dot, unit=f"{model.length_unit}/s^2")


def _transform(model, T, new_states, new_units, notes):
    """States x_new = T x: A' = T A T⁻¹, B' = T B, C' = C T⁻¹ (outputs kept as they were)."""
    Ti = np.linalg.inv(T)
    A = T @ model.A @ Ti
    B = T @ model.B
    identity_outputs = (model.outputs == model.states and np.allclose(model.C[: len(model.states)],
                                                                       np.eye(len(model.states))))
    C = model.C @ Ti
    outputs = list(model.outputs)
    out_units = list(model.output_units)
    if identity_outputs:
        n = len(model.states)
        C[:n] = np.eye(n)
        outputs[:n] = list(new_states)
        out_units[:n] = list(new_units)
    return _rebuild(model, A, B, C, model.D, new_states, model.inputs, outputs, new_units,
                    model.input_units, out_units, notes=notes)


def with_alpha(model, *, V0: float | None = None) -> "LinearModel":  # noqa: F821
    """Replace the state w by the incidence perturbation α = (U_e w − W_e u)/V₀² [rad] (Ex 5.8)."""
    if "w" not in model.states:
        raise LinearModelError(f"model {model.name!r} has no state w to replace")
    V = _eq(model, "V0", V0)
    U_e, W_e = _eq(model, "U_e"), _eq(model, "W_e")
    n = len(model.states)
    T = np.eye(n)
    iw = model.state_index("w")
    T[iw, :] = 0
    T[iw, iw] = U_e / V ** 2
    if "u" in model.states:
        T[iw, model.state_index("u")] = -W_e / V ** 2
    states = list(model.states)
    states[iw] = "alpha"
    units = list(model.state_units)
    units[iw] = "rad"
    return _transform(model, T, states, units, ("w replaced by alpha = (U_e w - W_e u)/V0^2",))


def with_beta(model, *, V0: float | None = None) -> "LinearModel":  # noqa: F821
    """Replace the state v by the sideslip perturbation β = v/V₀ [rad] (Cook 4.4)."""
    if "v" not in model.states:
        raise LinearModelError(f"model {model.name!r} has no state v to replace")
    V = _eq(model, "V0", V0)
    n = len(model.states)
    T = np.eye(n)
    iv = model.state_index("v")
    T[iv, iv] = 1.0 / V
    states = list(model.states)
    states[iv] = "beta"
    units = list(model.state_units)
    units[iv] = "rad"
    return _transform(model, T, states, units, ("v replaced by beta = v/V0",))


def with_height(model) -> "LinearModel":  # noqa: F821
    """Append the height perturbation h [length, positive up] as a state (Ex 5.8).

    ``ḣ = u sin θ_e − w cos θ_e + (U_e cos θ_e + W_e sin θ_e) θ``; in wind axes, level flight,
    ``ḣ = U_e θ − w``. h feeds nothing back, so Δ(s) gains a root at s = 0.
    """
    if "h" in model.states:
        raise LinearModelError(f"model {model.name!r} already has the state h")
    th, U_e, W_e = _eq(model, "theta_e"), _eq(model, "U_e"), _eq(model, "W_e")
    row = state_combination(model, {"u": math.sin(th), "w": -math.cos(th),
                                    "theta": U_e * math.cos(th) + W_e * math.sin(th)})
    n = len(model.states)
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = model.A
    A[n, :n] = row
    B = np.vstack([model.B, np.zeros((1, len(model.inputs)))])
    C = np.hstack([model.C, np.zeros((model.C.shape[0], 1))])
    outputs = list(model.outputs)
    out_units = list(model.output_units)
    Crow = np.zeros((1, n + 1))
    Crow[0, n] = 1.0
    C = np.vstack([C, Crow])
    D = np.vstack([model.D, np.zeros((1, len(model.inputs)))])
    outputs.append("h")
    out_units.append(model.length_unit)
    return _rebuild(model, A, B, C, D, model.states + ("h",), model.inputs, outputs,
                    model.state_units + (model.length_unit,), model.input_units, out_units,
                    notes=("height h added as a state",))


def with_flight_path_angle(model) -> "LinearModel":  # noqa: F821
    """Add the output γ = θ − α [rad] (Ex 5.8)."""
    return with_output(model, "gamma", {"theta": 1.0, "alpha": -1.0}, unit="rad")


def with_engine_lag(model, T_tau_s: float, k_tau: float = 1.0, *, throttle: str = "epsilon",
                    throttle_unit: str = "rad") -> "LinearModel":  # noqa: F821
    """Make the thrust τ a state driven by the throttle through a lag (2.34, 5.132).

    ``τ̇ = (k_τ / T_τ) ε − τ / T_τ``; the model's input ``tau`` becomes the state ``tau`` and a
    new input ``throttle`` (default ``epsilon``) takes its place.

    Parameters
    ----------
    T_tau_s : float
        Engine time constant [s], positive.
    k_tau : float
        Steady-state thrust per unit throttle [thrust unit / throttle unit].
    """
    if "tau" not in model.inputs:
        raise LinearModelError(f"model {model.name!r} has no input tau to replace by a lag")
    if not T_tau_s > 0:
        raise LinearModelError(f"the engine time constant must be positive, got {T_tau_s!r}")
    it = model.input_index("tau")
    n = len(model.states)
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = model.A
    A[:n, n] = model.B[:, it]
    A[n, n] = -1.0 / T_tau_s
    B = np.zeros((n + 1, len(model.inputs)))
    B[:n] = model.B
    B[:n, it] = 0.0
    B[n, it] = k_tau / T_tau_s
    C = np.hstack([model.C, np.zeros((model.C.shape[0], 1))])
    D = model.D.copy()
    D[:, it] = 0.0
    Crow = np.zeros((1, n + 1))
    Crow[0, n] = 1.0
    C = np.vstack([C, Crow])
    D = np.vstack([D, np.zeros((1, len(model.inputs)))])
    inputs = list(model.inputs)
    inputs[it] = throttle
    in_units = list(model.input_units)
    tau_unit = in_units[it]
    in_units[it] = throttle_unit
    return _rebuild(model, A, B, C, D, model.states + ("tau",), inputs,
                    model.outputs + ("tau",), model.state_units + (tau_unit,), in_units,
                    model.output_units + (tau_unit,),
                    notes=(f"engine lag T_tau = {T_tau_s} s, k_tau = {k_tau}",))
