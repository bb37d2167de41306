"""Small-perturbation linear models: construction of M ẋ = A' x + B' u and the concise model.

Cook, *Flight Dynamics Principles*, chapter 4: the decoupled longitudinal equations with state
``x = [u, w, q, theta]`` and inputs ``[eta, tau]``, and the lateral-directional equations with
``x = [v, p, r, phi, psi]`` and inputs ``[xi, zeta]``, written as ``M ẋ = A' x + B' u`` (4.65) and
reduced to the concise form ``ẋ = A x + B u`` with ``A = M⁻¹ A'``, ``B = M⁻¹ B'`` (4.66).

Three ways in, one result object (:class:`LinearModel`):

* :func:`longitudinal_from_dimensional` / :func:`lateral_from_dimensional` — dimensional
  derivatives (Example 5.2 style), any consistent units;
* :func:`longitudinal_from_dimensionless` / :func:`lateral_from_dimensionless` — dimensionless
  derivatives and the flight condition (Example 4.3 normalisation by ½ρV₀S);
* :func:`from_matrices` — concise derivatives, i.e. A and B directly.

Derivative names follow the book: ``X_u, X_w, X_wdot, X_q, X_eta, X_tau, Z_..., M_...`` and
``Y_v, Y_p, Y_r, Y_xi, Y_zeta, L_..., N_...``; missing derivatives are zero. Signs are Cook's
(positive η trailing edge down, positive ξ right aileron down, positive ζ rudder trailing edge left).
This module takes numbers only — no simulator — so identified models use it unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import control
import numpy as np

from lab.errors import LinearModelError
from lab.units import UNIT_DIMENSIONS, si_unit, unit_factor

__all__ = [
    "LinearModel",
    "from_matrices",
    "longitudinal_from_dimensional",
    "longitudinal_from_dimensionless",
    "lateral_from_dimensional",
    "lateral_from_dimensionless",
    "LONGITUDINAL_STATES",
    "LATERAL_STATES",
    "LONGITUDINAL_DERIVATIVES",
    "LATERAL_DERIVATIVES",
    "default_units",
]

LONGITUDINAL_STATES = ("u", "w", "q", "theta")
LONGITUDINAL_INPUTS = ("eta", "tau")
LATERAL_STATES = ("v", "p", "r", "phi", "psi")
LATERAL_INPUTS = ("xi", "zeta")

#: Derivatives each builder understands (missing ones are zero).
LONGITUDINAL_DERIVATIVES = tuple(
    f"{f}_{v}" for f in ("X", "Z", "M") for v in ("u", "w", "wdot", "q", "eta", "tau")
)
LATERAL_DERIVATIVES = tuple(
    f"{f}_{v}" for f in ("Y", "L", "N") for v in ("v", "p", "r", "xi", "zeta")
)


def default_units(names: Sequence[str], length_unit: str = "m") -> tuple[str, ...]:
    """Units of the lab's canonical state/input/output names, for a given length unit.

    Parameters
    ----------
    names : sequence of str
        Canonical names (``u, w, v`` velocities; ``q, p, r`` rates; ``theta, phi, psi, alpha,
        beta, gamma`` and surfaces ``eta, xi, zeta`` angles; ``h`` height; ``a_z...`` accelerations;
        ``tau`` thrust; ``throttle`` normalised lever).
    length_unit : str
        ``"m"`` or ``"ft"`` [-].
    """
    L = length_unit
    table = {
        "u": f"{L}/s", "v": f"{L}/s", "w": f"{L}/s",
        "q": "rad/s", "p": "rad/s", "r": "rad/s",
        "theta": "rad", "phi": "rad", "psi": "rad", "alpha": "rad", "beta": "rad",
        "gamma": "rad", "eta": "rad", "xi": "rad", "zeta": "rad", "epsilon": "rad",
        "h": L, "hdot": f"{L}/s", "tau": "N" if L == "m" else "lbf", "throttle": "1",
        "dn": "rad/s",       # a twin's differential propeller speed (identified lateral models)
    }
    out = []
    for n in names:
        if n in table:
            out.append(table[n])
        elif n.startswith("a_") or n.startswith("az") or n.startswith("ay"):
            out.append(f"{L}/s^2")
        else:
            out.append("1")
    return tuple(out)


@dataclass(frozen=True)
class LinearModel:
    """A small-perturbation linear model: a named :class:`control.StateSpace` plus its units.

    Attributes
    ----------
    name : str
        What it is (aircraft and flight condition).
    axes : str
        ``"longitudinal"``, ``"lateral"`` or ``"coupled"``.
    frame : str
        Reference axes of the velocities: ``"body"``, ``"wind"`` (= stability axes in steady
        symmetric flight) or ``"unknown"``.
    sys : control.StateSpace
        ``ẋ = A x + B u``, ``y = C x + D u`` with named states, inputs and outputs.
    state_units, input_units, output_units : tuple of str
        One unit string per state/input/output (``"ft/s"``, ``"rad"``, …).
    M, A_prime, B_prime : ndarray or None
        The mass matrix and right-hand-side matrices of ``M ẋ = A' x + B' u`` (4.65), kept for
        teaching; ``None`` for a model given by its concise matrices.
    flight_condition : dict
        The equilibrium used (``V0``, ``U_e``, ``W_e``, ``theta_e`` [rad], ``g``, …) in the model's
        own length unit; ``length_unit`` says which.
    source : str
        How it was built (``"dimensional"``, ``"dimensionless"``, ``"concise"``, ``"jsbsim"``, …).
    """

    name: str
    axes: str
    frame: str
    sys: control.StateSpace
    state_units: tuple[str, ...]
    input_units: tuple[str, ...]
    output_units: tuple[str, ...]
    M: np.ndarray | None = None
    A_prime: np.ndarray | None = None
    B_prime: np.ndarray | None = None
    flight_condition: dict = field(default_factory=dict)
    source: str = "concise"
    length_unit: str = "m"
    notes: tuple[str, ...] = ()

    # ---- convenient views -------------------------------------------------------------------
    @property
    def A(self) -> np.ndarray:
        """Concise system matrix A = M⁻¹A' (4.66)."""
        return np.asarray(self.sys.A, dtype=float)

    @property
    def B(self) -> np.ndarray:
        """Concise input matrix B = M⁻¹B' (4.66)."""
        return np.asarray(self.sys.B, dtype=float)

    @property
    def C(self) -> np.ndarray:
        return np.asarray(self.sys.C, dtype=float)

    @property
    def D(self) -> np.ndarray:
        return np.asarray(self.sys.D, dtype=float)

    @property
    def states(self) -> tuple[str, ...]:
        return tuple(self.sys.state_labels)

    @property
    def inputs(self) -> tuple[str, ...]:
        return tuple(self.sys.input_labels)

    @property
    def outputs(self) -> tuple[str, ...]:
        return tuple(self.sys.output_labels)

    def state_index(self, name: str) -> int:
        """Index of state ``name``; raises :class:`LinearModelError` listing the states."""
        try:
            return self.states.index(name)
        except ValueError:
            raise LinearModelError(
                f"model {self.name!r} has no state {name!r}; its states are {list(self.states)}"
            ) from None

    def input_index(self, name: str) -> int:
        try:
            return self.inputs.index(name)
        except ValueError:
            raise LinearModelError(
                f"model {self.name!r} has no input {name!r}; its inputs are {list(self.inputs)}"
            ) from None

    def output_index(self, name: str) -> int:
        try:
            return self.outputs.index(name)
        except ValueError:
            raise LinearModelError(
                f"model {self.name!r} has no output {name!r}; its outputs are {list(self.outputs)}"
            ) from None

    def unit_of(self, name: str) -> str:
        """Unit of a state, input or output by name."""
        for names, units in ((self.outputs, self.output_units), (self.states, self.state_units),
                             (self.inputs, self.input_units)):
            if name in names:
                return units[names.index(name)]
        raise LinearModelError(f"model {self.name!r} has no signal {name!r}")

    def select_inputs(self, inputs: Sequence[str]) -> "LinearModel":
        """The same model driven by a subset of its inputs, in the order given."""
        idx = [self.input_index(n) for n in inputs]
        sys = control.ss(self.A, self.B[:, idx], self.C, self.D[:, idx], states=list(self.states),
                         inputs=list(inputs), outputs=list(self.outputs))
        return replace(self, sys=sys, input_units=tuple(self.input_units[i] for i in idx),
                       B_prime=None if self.B_prime is None else self.B_prime[:, idx])

    def to_si(self) -> "LinearModel":
        """The model with every state, input and output scaled to SI units (ft → m, deg → rad).

        With diagonal scalings ``x_si = Tx x``, ``u_si = Tu u``, ``y_si = Ty y``:
        ``A_si = Tx A Tx⁻¹``, ``B_si = Tx B Tu⁻¹``, ``C_si = Ty C Tx⁻¹``, ``D_si = Ty D Tu⁻¹``.
        M, A', B' are dropped (they carry mixed units); the concise model is what is scaled.
        """
        def factors(units):
            return np.array([_si_factor(u) for u in units])

        tx, tu, ty = factors(self.state_units), factors(self.input_units), factors(self.output_units)
        A = (tx[:, None] * self.A) / tx[None, :]
        B = (tx[:, None] * self.B) / tu[None, :]
        C = (ty[:, None] * self.C) / tx[None, :]
        D = (ty[:, None] * self.D) / tu[None, :]
        sys = control.ss(A, B, C, D, states=list(self.states), inputs=list(self.inputs),
                         outputs=list(self.outputs))
        fl = _si_factor(self.length_unit)
        fc = {k: (v * fl if k in _LENGTHY else v) for k, v in self.flight_condition.items()}
        return replace(self, sys=sys, state_units=tuple(_si_unit(u) for u in self.state_units),
                       input_units=tuple(_si_unit(u) for u in self.input_units),
                       output_units=tuple(_si_unit(u) for u in self.output_units),
                       M=None, A_prime=None, B_prime=None, flight_condition=fc, length_unit="m")

    def table(self):
        """The concise A and B matrices as one :class:`pandas.DataFrame` (rows: ẋ of each state)."""
        import pandas as pd

        cols = [f"{s} [{u}]" for s, u in zip(self.states, self.state_units)]
        cols += [f"{s} [{u}]" for s, u in zip(self.inputs, self.input_units)]
        data = np.hstack([self.A, self.B])
        return pd.DataFrame(data, index=[f"d{s}/dt" for s in self.states], columns=cols)

    def __repr__(self) -> str:  # pragma: no cover - cosmetic
        return (f"LinearModel({self.name!r}, axes={self.axes!r}, frame={self.frame!r}, "
                f"states={list(self.states)}, inputs={list(self.inputs)}, "
                f"outputs={list(self.outputs)})")


_LENGTHY = {"V0", "U_e", "W_e", "g", "x_p"}


def _split_unit(unit: str) -> tuple[str, str]:
    """A known unit and the SI remainder of a compound unit: ``"ft/s/rad"`` -> (``"ft"``, ``"/s/rad"``)."""
    unit = unit.strip()
    if unit in UNIT_DIMENSIONS:
        return unit, ""
    head, sep, rest = unit.partition("/")
    if head.strip() in UNIT_DIMENSIONS:
        return head.strip(), sep + rest
    raise LinearModelError(f"cannot convert unit {unit!r} to SI: its leading unit is not one of "
                           f"{', '.join(sorted(u for u in UNIT_DIMENSIONS if u))}")


def _si_factor(unit: str) -> float:
    """SI factor of a simple unit or of a ratio such as ``ft/s/rad`` (whose remainder is SI)."""
    return unit_factor(_split_unit(unit)[0])


def _si_unit(unit: str) -> str:
    """The SI unit :func:`_si_factor` converts to (``"kt"`` -> ``"m/s"``, ``"ft/s/rad"`` -> ``"m/s/rad"``)."""
    head, rest = _split_unit(unit)
    return si_unit(head) + rest


# ------------------------------------------------------------------------------------------------
def _check_matrix(name, M, shape=None):
    try:
        M = np.atleast_2d(np.asarray(M, dtype=float))
    except (TypeError, ValueError):
        raise LinearModelError(f"{name} must be a rectangular table of numbers, got {M!r}") from None
    if shape is not None and M.shape != shape:
        raise LinearModelError(f"{name} has shape {M.shape}; expected {shape}")
    if not np.all(np.isfinite(M)):
        raise LinearModelError(f"{name} contains non-finite values")
    return M


def _infer_axes(states: Sequence[str]) -> str:
    s = set(states)
    lon = {"u", "w", "alpha", "q", "theta", "h", "tau"}
    lat = {"v", "beta", "p", "r", "phi", "psi"}
    if s & lon and not s & lat:
        return "longitudinal"
    if s & lat and not s & lon:
        return "lateral"
    return "coupled"


def from_matrices(A, B, *, states: Sequence[str], inputs: Sequence[str], C=None, D=None,
                  outputs: Sequence[str] | None = None, state_units: Sequence[str] | None = None,
                  input_units: Sequence[str] | None = None,
                  output_units: Sequence[str] | None = None, name: str = "linear model",
                  axes: str | None = None, frame: str = "unknown", length_unit: str = "m",
                  flight_condition: Mapping | None = None, source: str = "concise",
                  M=None, A_prime=None, B_prime=None, notes: Sequence[str] = ()) -> LinearModel:
    """Build a :class:`LinearModel` from the concise matrices ``ẋ = A x + B u`` (4.66).

    Parameters
    ----------
    A : array_like, shape (n, n)
        Concise system matrix [units of ẋ per unit of x].
    B : array_like, shape (n, m)
        Concise input matrix.
    states, inputs : sequence of str
        Names, e.g. ``["u", "w", "q", "theta"]`` and ``["eta"]``.
    C, D : array_like, optional
        Output matrices; default ``C = I``, ``D = 0`` (outputs are the states).
    outputs : sequence of str, optional
        Output names; default the state names (required when C is given and not square identity).
    state_units, input_units, output_units : sequence of str, optional
        Units; default :func:`default_units` of the names in ``length_unit``.
    axes : str, optional
        ``"longitudinal"``, ``"lateral"`` or ``"coupled"``; inferred from the state names if omitted.
    frame : str
        ``"body"``, ``"wind"`` or ``"unknown"``.
    """
    n = len(states)
    m = len(inputs)
    A = _check_matrix("A", A, (n, n))
    B = _check_matrix("B", np.reshape(np.asarray(B, dtype=float), (n, m)) if np.size(B) == n * m
                      else B, (n, m))
    if C is None:
        C = np.eye(n)
        outputs = list(states) if outputs is None else list(outputs)
    C = _check_matrix("C", C)
    if C.shape[1] != n:
        raise LinearModelError(f"C has {C.shape[1]} columns; the model has {n} states")
    p = C.shape[0]
    if outputs is None:
        if p != n:
            raise LinearModelError("give output names when C is not n x n")
        outputs = list(states)
    if len(outputs) != p:
        raise LinearModelError(f"{len(outputs)} output names for {p} rows of C")
    D = np.zeros((p, m)) if D is None else _check_matrix("D", D, (p, m))
    for label, names in (("state", states), ("input", inputs), ("output", outputs)):
        if len(set(names)) != len(names):
            raise LinearModelError(f"duplicate {label} names in {list(names)}")
    su = tuple(state_units) if state_units is not None else default_units(states, length_unit)
    iu = tuple(input_units) if input_units is not None else default_units(inputs, length_unit)
    if output_units is None:
        lookup = dict(zip(states, su))
        ou = tuple(lookup.get(o, default_units([o], length_unit)[0]) for o in outputs)
    else:
        ou = tuple(output_units)
    for label, names, units in (("state", states, su), ("input", inputs, iu),
                                ("output", outputs, ou)):
        if len(units) != len(names):
            raise LinearModelError(f"{len(units)} {label} units for {len(names)} {label}s")
    sys = control.ss(A, B, C, D, states=list(states), inputs=list(inputs), outputs=list(outputs))
    return LinearModel(name=name, axes=axes or _infer_axes(states), frame=frame, sys=sys,
                       state_units=su, input_units=iu, output_units=ou,
                       M=None if M is None else np.asarray(M, float),
                       A_prime=None if A_prime is None else np.asarray(A_prime, float),
                       B_prime=None if B_prime is None else np.asarray(B_prime, float),
                       flight_condition=dict(flight_condition or {}), source=source,
                       length_unit=length_unit, notes=tuple(notes))


def _derivs(d: Mapping[str, float], known: Sequence[str], what: str) -> dict[str, float]:
    unknown = sorted(set(d) - set(known))
    if unknown:
        raise LinearModelError(
            f"unknown {what} derivative(s) {unknown}; known names are {list(known)}")
    out = {k: 0.0 for k in known}
    for k, v in d.items():
        try:
            out[k] = float(v)
        except (TypeError, ValueError):
            raise LinearModelError(f"derivative {k} = {v!r} is not a number") from None
    return out


def _inputs_used(d: Mapping[str, float], names: Sequence[str], forces: str,
                 inputs: Sequence[str] | None) -> list[str]:
    if inputs is not None:
        bad = [i for i in inputs if i not in names]
        if bad:
            raise LinearModelError(f"unknown input(s) {bad}; choose from {list(names)}")
        return list(inputs)
    used = [i for i in names if any(f"{f}_{i}" in d for f in forces)]
    return used or [names[0]]


def _equilibrium(V0, alpha_e, theta_e):
    if V0 is None or not np.isfinite(V0) or V0 <= 0:
        raise LinearModelError(f"the flight condition needs a positive speed V0, got {V0!r}")
    return V0 * math.cos(alpha_e), V0 * math.sin(alpha_e)


def _finish(M, Ap, Bp, *, states, inputs, name, axes, frame, length_unit, fc, source, input_units):
    try:
        A = np.linalg.solve(M, Ap)
        B = np.linalg.solve(M, Bp)
    except np.linalg.LinAlgError:
        raise LinearModelError(f"the mass matrix M of {name!r} is singular: check mass and inertia")
    return from_matrices(A, B, states=states, inputs=inputs, name=name, axes=axes, frame=frame,
                         length_unit=length_unit, flight_condition=fc, source=source, M=M,
                         A_prime=Ap, B_prime=Bp, input_units=input_units)


def longitudinal_from_dimensional(derivatives: Mapping[str, float], *, mass: float, I_y: float,
                                  V0: float, g: float, theta_e_rad: float = 0.0,
                                  alpha_e_rad: float = 0.0, inputs: Sequence[str] | None = None,
                                  name: str = "longitudinal model", length_unit: str = "m",
                                  frame: str | None = None) -> LinearModel:
    """Longitudinal model from dimensional derivatives (Cook 4.40, Example 5.2).

    ``M ẋ = A' x + B' u`` with x = [u, w, q, θ], u = [η, τ] and::

        M  = [[m, -X̊_ẇ, 0, 0], [0, m - Z̊_ẇ, 0, 0], [0, -M̊_ẇ, I_y, 0], [0, 0, 0, 1]]
        A' = [[X̊_u, X̊_w, X̊_q - m W_e, -m g cos θ_e],
              [Z̊_u, Z̊_w, Z̊_q + m U_e, -m g sin θ_e],
              [M̊_u, M̊_w, M̊_q, 0], [0, 0, 1, 0]]
        B' = [[X̊_η, X̊_τ], [Z̊_η, Z̊_τ], [M̊_η, M̊_τ], [0, 0]]

    Parameters
    ----------
    derivatives : mapping
        Dimensional derivatives by name (``X_u`` [mass/time], ``M_q`` [mass length²/time],
        ``Z_eta`` [force/rad], …) in any consistent unit system; missing ones are zero.
    mass : float
        Mass m [mass unit].
    I_y : float
        Pitch moment of inertia [mass length²].
    V0 : float
        Equilibrium speed [length/s]; ``U_e = V0 cos α_e``, ``W_e = V0 sin α_e``.
    g : float
        Gravitational acceleration [length/s²].
    theta_e_rad, alpha_e_rad : float
        Equilibrium pitch attitude and incidence of the x axis [rad] (both 0 in wind axes, level).
    inputs : sequence of str, optional
        Which of ``eta``, ``tau`` to keep; default those with a derivative given.
    length_unit : str
        ``"m"`` or ``"ft"``: labels the units of u, w [length/s].
    frame : str, optional
        ``"wind"`` or ``"body"``; default ``"wind"`` when α_e = 0, otherwise ``"body"``.
    """
    d = _derivs(derivatives, LONGITUDINAL_DERIVATIVES, "longitudinal")
    ins = _inputs_used(derivatives, LONGITUDINAL_INPUTS, "XZM", inputs)
    U_e, W_e = _equilibrium(V0, alpha_e_rad, theta_e_rad)
    m = float(mass)
    M = np.array([[m, -d["X_wdot"], 0, 0], [0, m - d["Z_wdot"], 0, 0],
                  [0, -d["M_wdot"], float(I_y), 0], [0, 0, 0, 1.0]])
    Ap = np.array([
        [d["X_u"], d["X_w"], d["X_q"] - m * W_e, -m * g * math.cos(theta_e_rad)],
        [d["Z_u"], d["Z_w"], d["Z_q"] + m * U_e, -m * g * math.sin(theta_e_rad)],
        [d["M_u"], d["M_w"], d["M_q"], 0.0],
        [0.0, 0.0, 1.0, 0.0]])
    Bp = np.array([[d[f"{f}_{i}"] for i in ins] for f in "XZM"] + [[0.0] * len(ins)])
    fc = dict(V0=V0, U_e=U_e, W_e=W_e, theta_e=theta_e_rad, alpha_e=alpha_e_rad, g=g, mass=m,
              I_y=I_y)
    return _finish(M, Ap, Bp, states=LONGITUDINAL_STATES, inputs=ins, name=name,
                   axes="longitudinal", frame=frame or ("wind" if alpha_e_rad == 0 else "body"),
                   length_unit=length_unit, fc=fc, source="dimensional",
                   input_units=default_units(ins, length_unit))


def longitudinal_from_dimensionless(derivatives: Mapping[str, float], *, V0: float, rho: float,
                                    S: float, cbar: float, mass: float, I_y: float, g: float,
                                    theta_e_rad: float = 0.0, alpha_e_rad: float = 0.0,
                                    inputs: Sequence[str] | None = None,
                                    name: str = "longitudinal model", length_unit: str = "m",
                                    frame: str | None = None) -> LinearModel:
    """Longitudinal model from dimensionless derivatives and the flight condition (Cook 4.65, Ex 4.3).

    With ``m' = m / (½ρV₀S)`` and ``I_y' = I_y / (½ρV₀S c̄)``::

        M  = [[m', -X_ẇ c̄/V₀, 0, 0], [0, m' - Z_ẇ c̄/V₀, 0, 0], [0, -M_ẇ c̄/V₀, I_y', 0], [0,0,0,1]]
        A' = [[X_u, X_w, X_q c̄ - m'W_e, -m'g cos θ_e],
              [Z_u, Z_w, Z_q c̄ + m'U_e, -m'g sin θ_e],
              [M_u, M_w, M_q c̄, 0], [0, 0, 1, 0]]
        B' = [[V₀X_η, V₀X_τ], [V₀Z_η, V₀Z_τ], [V₀M_η, V₀M_τ], [0, 0]]

    Parameters
    ----------
    derivatives : mapping
        Dimensionless derivatives (Hopkin notation) by name; missing ones are zero.
    V0 : float
        Equilibrium true airspeed [length/s].
    rho : float
        Air density [mass/length³].
    S, cbar : float
        Wing area [length²] and mean aerodynamic chord [length].
    mass, I_y : float
        Mass [mass] and pitch inertia [mass length²].
    g : float
        Gravitational acceleration [length/s²].
    theta_e_rad, alpha_e_rad : float
        Equilibrium attitude and incidence of the x axis [rad]; body axes have α_e ≠ 0.
    """
    d = _derivs(derivatives, LONGITUDINAL_DERIVATIVES, "longitudinal")
    ins = _inputs_used(derivatives, LONGITUDINAL_INPUTS, "XZM", inputs)
    U_e, W_e = _equilibrium(V0, alpha_e_rad, theta_e_rad)
    qs = 0.5 * rho * V0 * S
    if qs <= 0:
        raise LinearModelError("½ρV₀S must be positive: check rho, V0 and S")
    mp = mass / qs
    Iyp = I_y / (qs * cbar)
    M = np.array([[mp, -d["X_wdot"] * cbar / V0, 0, 0], [0, mp - d["Z_wdot"] * cbar / V0, 0, 0],
                  [0, -d["M_wdot"] * cbar / V0, Iyp, 0], [0, 0, 0, 1.0]])
    Ap = np.array([
        [d["X_u"], d["X_w"], d["X_q"] * cbar - mp * W_e, -mp * g * math.cos(theta_e_rad)],
        [d["Z_u"], d["Z_w"], d["Z_q"] * cbar + mp * U_e, -mp * g * math.sin(theta_e_rad)],
        [d["M_u"], d["M_w"], d["M_q"] * cbar, 0.0],
        [0.0, 0.0, 1.0, 0.0]])
    Bp = np.array([[V0 * d[f"{f}_{i}"] for i in ins] for f in "XZM"] + [[0.0] * len(ins)])
    fc = dict(V0=V0, U_e=U_e, W_e=W_e, theta_e=theta_e_rad, alpha_e=alpha_e_rad, g=g, mass=mass,
              I_y=I_y, rho=rho, S=S, cbar=cbar, m_prime=mp, I_y_prime=Iyp)
    return _finish(M, Ap, Bp, states=LONGITUDINAL_STATES, inputs=ins, name=name,
                   axes="longitudinal", frame=frame or ("wind" if alpha_e_rad == 0 else "body"),
                   length_unit=length_unit, fc=fc, source="dimensionless",
                   input_units=default_units(ins, length_unit))


def lateral_from_dimensional(derivatives: Mapping[str, float], *, mass: float, I_x: float,
                             I_z: float, I_xz: float, V0: float, g: float,
                             theta_e_rad: float = 0.0, alpha_e_rad: float = 0.0,
                             inputs: Sequence[str] | None = None, name: str = "lateral model",
                             length_unit: str = "m", frame: str | None = None) -> LinearModel:
    """Lateral-directional model from dimensional derivatives (Cook 4.47).

    x = [v, p, r, φ, ψ], u = [ξ, ζ]::

        M  = [[m, 0, 0, 0, 0], [0, I_x, -I_xz, 0, 0], [0, -I_xz, I_z, 0, 0], [0,0,0,1,0], [0,0,0,0,1]]
        A' = [[Y̊_v, Y̊_p + m W_e, Y̊_r - m U_e, m g cos θ_e, m g sin θ_e],
              [L̊_v, L̊_p, L̊_r, 0, 0], [N̊_v, N̊_p, N̊_r, 0, 0], [0,1,0,0,0], [0,0,1,0,0]]
        B' = [[Y̊_ξ, Y̊_ζ], [L̊_ξ, L̊_ζ], [N̊_ξ, N̊_ζ], [0, 0], [0, 0]]

    Parameters are as :func:`longitudinal_from_dimensional`, with the roll, yaw and product of
    inertia I_x, I_z, I_xz [mass length²].
    """
    d = _derivs(derivatives, LATERAL_DERIVATIVES, "lateral")
    ins = _inputs_used(derivatives, LATERAL_INPUTS, "YLN", inputs)
    U_e, W_e = _equilibrium(V0, alpha_e_rad, theta_e_rad)
    m = float(mass)
    M = _lateral_M(m, I_x, I_z, I_xz)
    Ap = np.array([
        [d["Y_v"], d["Y_p"] + m * W_e, d["Y_r"] - m * U_e, m * g * math.cos(theta_e_rad),
         m * g * math.sin(theta_e_rad)],
        [d["L_v"], d["L_p"], d["L_r"], 0, 0],
        [d["N_v"], d["N_p"], d["N_r"], 0, 0],
        [0, 1.0, 0, 0, 0], [0, 0, 1.0, 0, 0]])
    Bp = np.array([[d[f"{f}_{i}"] for i in ins] for f in "YLN"] + [[0.0] * len(ins)] * 2)
    fc = dict(V0=V0, U_e=U_e, W_e=W_e, theta_e=theta_e_rad, alpha_e=alpha_e_rad, g=g, mass=m,
              I_x=I_x, I_z=I_z, I_xz=I_xz)
    return _finish(M, Ap, Bp, states=LATERAL_STATES, inputs=ins, name=name, axes="lateral",
                   frame=frame or ("wind" if alpha_e_rad == 0 else "body"),
                   length_unit=length_unit, fc=fc, source="dimensional",
                   input_units=default_units(ins, length_unit))


def _lateral_M(m, Ix, Iz, Ixz):
    return np.array([[m, 0, 0, 0, 0], [0, Ix, -Ixz, 0, 0], [0, -Ixz, Iz, 0, 0],
                     [0, 0, 0, 1.0, 0], [0, 0, 0, 0, 1.0]])


def lateral_from_dimensionless(derivatives: Mapping[str, float], *, V0: float, rho: float,
                               S: float, b: float, mass: float, I_x: float, I_z: float,
                               I_xz: float, g: float, theta_e_rad: float = 0.0,
                               alpha_e_rad: float = 0.0, inputs: Sequence[str] | None = None,
                               name: str = "lateral model", length_unit: str = "m",
                               frame: str | None = None) -> LinearModel:
    """Lateral-directional model from dimensionless derivatives (Cook 4.70, Example 4.4).

    With ``m' = m/(½ρV₀S)`` and ``I_x' = I_x/(½ρV₀Sb)`` (likewise ``I_z'``, ``I_xz'``)::

        M  = [[m', 0, 0, 0, 0], [0, I_x', -I_xz', 0, 0], [0, -I_xz', I_z', 0, 0], [0,0,0,1,0], [0,0,0,0,1]]
        A' = [[Y_v, Y_p b + m'W_e, Y_r b - m'U_e, m'g cos θ_e, m'g sin θ_e],
              [L_v, L_p b, L_r b, 0, 0], [N_v, N_p b, N_r b, 0, 0], [0,1,0,0,0], [0,0,1,0,0]]
        B' = [[V₀Y_ξ, V₀Y_ζ], [V₀L_ξ, V₀L_ζ], [V₀N_ξ, V₀N_ζ], [0, 0], [0, 0]]

    Parameters
    ----------
    b : float
        Wing span [length]. Others as :func:`longitudinal_from_dimensionless`.
    """
    d = _derivs(derivatives, LATERAL_DERIVATIVES, "lateral")
    ins = _inputs_used(derivatives, LATERAL_INPUTS, "YLN", inputs)
    U_e, W_e = _equilibrium(V0, alpha_e_rad, theta_e_rad)
    qs = 0.5 * rho * V0 * S
    if qs <= 0:
        raise LinearModelError("½ρV₀S must be positive: check rho, V0 and S")
    mp = mass / qs
    k = qs * b
    M = _lateral_M(mp, I_x / k, I_z / k, I_xz / k)
    Ap = np.array([
        [d["Y_v"], d["Y_p"] * b + mp * W_e, d["Y_r"] * b - mp * U_e,
         mp * g * math.cos(theta_e_rad), mp * g * math.sin(theta_e_rad)],
        [d["L_v"], d["L_p"] * b, d["L_r"] * b, 0, 0],
        [d["N_v"], d["N_p"] * b, d["N_r"] * b, 0, 0],
        [0, 1.0, 0, 0, 0], [0, 0, 1.0, 0, 0]])
    Bp = np.array([[V0 * d[f"{f}_{i}"] for i in ins] for f in "YLN"] + [[0.0] * len(ins)] * 2)
    fc = dict(V0=V0, U_e=U_e, W_e=W_e, theta_e=theta_e_rad, alpha_e=alpha_e_rad, g=g, mass=mass,
              I_x=I_x, I_z=I_z, I_xz=I_xz, rho=rho, S=S, b=b, m_prime=mp, I_x_prime=I_x / k,
              I_z_prime=I_z / k, I_xz_prime=I_xz / k)
    return _finish(M, Ap, Bp, states=LATERAL_STATES, inputs=ins, name=name, axes="lateral",
                   frame=frame or ("wind" if alpha_e_rad == 0 else "body"),
                   length_unit=length_unit, fc=fc, source="dimensionless",
                   input_units=default_units(ins, length_unit))
