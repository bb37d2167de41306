"""Reduced-order approximations of the modes, beside the full model's (Cook chapters 6-7).

A flight-dynamics course reads each mode from a model of two states or one, the others held or
taken as quasi-steady, and checks it against the full equations: the short period from the
``[w, q]`` equations with the speed held, the phugoid from ``[u, θ]`` with the short period settled,
the roll subsidence from the roll equation alone, the spiral with the faster motions settled and the
Dutch roll from the sideslip and yaw equations (Cook §6.3 and §7.3; theory §4). This module makes
each approximation from a concise model's matrix, so it applies to the book's models, to JSBSim's
linearisation and to an identified ``A`` alike, and states how far each is from the full model.

Two ways of leaving a state out, both exact operations on ``A`` (no derivative is dropped by hand):

* **held** (truncation): the other states are fixed at their trim values, ``ẋ_k = A_kk x_k`` over
  the kept states ``k``;
* **quasi-steady** (residualisation): the left-out states ``f`` are taken as settled, ``ẋ_f = 0``,
  so ``x_f = −A_ff⁻¹ A_fk x_k`` and ``ẋ_k = (A_kk − A_kf A_ff⁻¹ A_fk) x_k``.

The approximations are derived in wind (stability) axes, where ``W_e = 0`` and the speed and
incidence perturbations are ``u`` and ``w``. A body-axis model (JSBSim's) is first rotated into them
by its trim incidence α_e (:func:`to_stability_axes`; the eigenvalues of the full model do not
change, the approximations do by a little: holding body ``w`` is not holding the incidence).

The textbook formulas each approximation equals (concise derivatives, Cook's lower-case names:
``z_w = A[w, w]`` and so on; ``z_q`` includes ``U_e``, ``y_r`` includes ``−U_e``):

=================  ==========================================  =======================================
mode               approximation                               characteristic
=================  ==========================================  =======================================
short period       ``[w, q]``, ``u`` and ``θ`` held             ``s² − (m_q + z_w) s + (m_q z_w − m_w z_q)``
phugoid            ``[u, θ]``, ``w`` and ``q`` quasi-steady     residualised (pitching moment kept)
phugoid            ``[u, θ]``, incidence held (``w = 0``) and   ``s² − x_u s + x_θ z_u / z_q``
                   the pitching moment dropped                  (``= s² − x_u s − g z_u / U_e`` level)
phugoid            Lanchester                                  ``ω_p = √2 g / V₀`` (no damping)
roll subsidence    ``[p]``, the rest held                       ``s − l_p``: ``T_r = −1 / l_p``
spiral             ``[φ, ψ]``, ``v, p, r`` quasi-steady         residualised (its non-zero root)
Dutch roll         ``[v, r]``, ``p`` and ``φ`` held             ``s² − (y_v + n_r) s + (y_v n_r − y_r n_v)``
Dutch roll         ``[v, r]``, ``p`` quasi-steady, ``φ`` held   residualised
=================  ==========================================  =======================================

The functions take matrices only (no simulator).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from lab.errors import LinearModelError
from lab.linear.modes import analyse

__all__ = ["Approximation", "approximations", "approximation_texts", "format_approximations", "to_stability_axes",
           "held", "quasi_steady"]

_LON = ("u", "w", "q", "theta")
_LAT = ("v", "p", "r", "phi")


def held(A, keep) -> np.ndarray:
    """The truncated matrix ``A[keep, keep]``: the other states fixed at zero perturbation."""
    A = np.asarray(A, float)
    k = list(keep)
    return A[np.ix_(k, k)]


def quasi_steady(A, keep, settle) -> np.ndarray:
    """``A_kk − A_kf A_ff⁻¹ A_fk``: the states ``settle`` taken as settled (``ẋ_f = 0``).

    States in neither list are held at zero. Raises :class:`LinearModelError` when ``A_ff`` is
    singular (the settled states have no equilibrium of their own).
    """
    A = np.asarray(A, float)
    k, f = list(keep), list(settle)
    Aff = A[np.ix_(f, f)]
    if abs(np.linalg.det(Aff)) < 1e-14 * max(1.0, np.abs(Aff).max()) ** len(f):
        raise LinearModelError("the states taken as quasi-steady have a singular sub-matrix: "
                               "they cannot settle on their own")
    return A[np.ix_(k, k)] - A[np.ix_(k, f)] @ np.linalg.solve(Aff, A[np.ix_(f, k)])


def to_stability_axes(model):
    """The model in stability axes (``W_e = 0``): velocities, angular rates and attitudes rotated.

    Body axes are rotated by the trim incidence α_e (``flight_condition["alpha_e"]``, or
    ``atan2(W_e, U_e)``) about the y axis, with ``R(α) = [[cos α, sin α], [−sin α, cos α]]``:

    * ``[u_s, w_s] = R(α_e) [u, w]``, ``[p_s, r_s] = R(α_e) [p, r]``; θ is unchanged;
    * the bank and heading as the small rotation about the stability axes,
      ``[φ_s, ψ_s] = R(α_e) K⁻¹ [φ, ψ]``, where ``K`` is the model's own kinematic block
      (``[φ̇, ψ̇] = K [p, r]``, read from A): the identity in Cook's body-axis equations, whose φ
      and ψ are the small rotations about the body x and z axes (the F-4C's), and
      ``[[1, tan θ_e], [0, sec θ_e]]`` for Euler angles (JSBSim's). Then ``φ̇_s = p_s`` and
      ``ψ̇_s = r_s``, and gravity acts on the side force through ``g cos γ_e φ_s + g sin γ_e ψ_s``,
      as Cook's equations in wind axes have it (review: with the attitudes left unrotated the
      F-4C's side force kept ``g sin θ_e ψ``, and its steady turn read a roll rate).

    ``A_s = T A T⁻¹``, ``B_s = T B``, the outputs kept as they were (``C_s = C T⁻¹``): the
    eigenvalues are the model's. A lateral model without ψ has its φ left as it is. A wind-axis
    model, or one with α_e = 0, is returned as it is.

    Raises :class:`LinearModelError` for a body-axis model without its trim incidence.
    """
    from lab.linear.model import from_matrices

    if model.frame == "wind":
        return model
    fc = model.flight_condition
    if "alpha_e" in fc:
        a = float(fc["alpha_e"])
    elif "U_e" in fc and "W_e" in fc:
        a = math.atan2(float(fc["W_e"]), float(fc["U_e"]))
    else:
        raise LinearModelError(f"{model.name}: a {model.frame}-axis model without its trim incidence "
                               "(flight_condition alpha_e, or U_e and W_e): cannot rotate it into "
                               "stability axes; give the model in wind axes or with its trim")
    if a == 0.0:
        return model
    st = [x.lower() for x in model.states]
    A0 = np.asarray(model.A, float)
    T = np.eye(len(st))
    R = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    for x, z in (("u", "w"), ("p", "r")):
        if x in st and z in st:
            ix = [st.index(x), st.index(z)]
            T[np.ix_(ix, ix)] = R
    if all(x in st for x in ("p", "r", "phi", "psi")):
        ia, ir_ = [st.index("phi"), st.index("psi")], [st.index("p"), st.index("r")]
        K = A0[np.ix_(ia, ir_)]
        if abs(np.linalg.det(K)) > 1e-6:
            T[np.ix_(ia, ia)] = R @ np.linalg.inv(K)
    Ti = np.linalg.inv(T)
    A = T @ A0 @ Ti
    B = T @ np.asarray(model.B, float)
    C = np.asarray(model.C, float) @ Ti     # the outputs stay what they were (body quantities)
    V0 = float(fc.get("V0", math.hypot(fc.get("U_e", 0.0), fc.get("W_e", 0.0))))
    new_fc = dict(fc, U_e=V0, W_e=0.0, alpha_e=0.0, alpha_e_body=a,
                  theta_e=float(fc.get("theta_e", 0.0)) - a)
    return from_matrices(A, B, states=list(model.states), inputs=list(model.inputs), C=C,
                         D=np.asarray(model.D, float), outputs=list(model.outputs),
                         output_units=model.output_units, state_units=model.state_units,
                         input_units=model.input_units, name=f"{model.name} (stability axes)",
                         axes=model.axes, frame="wind", length_unit=model.length_unit,
                         flight_condition=new_fc, source=model.source, notes=model.notes)


@dataclass(frozen=True)
class Approximation:
    """One reduced-order approximation of one mode, beside the full model's value.

    Attributes
    ----------
    mode : str
        ``short_period``, ``phugoid``, ``roll``, ``spiral`` or ``dutch_roll``.
    label : str
        What was kept and how the rest was treated.
    formula : str
        The characteristic equation or closed form it equals.
    reference : str
        Where the approximation is discussed (Cook section).
    eigenvalues : tuple of complex
        The reduced model's roots [1/s].
    wn_rad_s, zeta : float or None
        For a second-order approximation, from its characteristic polynomial ``s² + a₁s + a₀``:
        ``ω_n = √a₀``, ``ζ = a₁ / (2√a₀)`` (ζ > 1 when the approximation's roots are real).
    time_constant_s, eigenvalue_1_s : float or None
        For a first-order one: ``λ`` and ``T = −1/λ`` (``None`` for λ ≥ 0).
    full : dict
        The full model's mode (:meth:`lab.linear.modes.Mode.to_dict`), ``{}`` when it has none.
    error : dict
        ``wn_rel`` (fraction), ``zeta_abs``, ``time_constant_rel``, ``eigenvalue_abs_1_s`` where both
        sides have them.
    reduced : LinearModel or None
        The reduced model itself (kept states, the full model's inputs, stability axes), for its
        responses: held, ``B_k``; quasi-steady, ``B_k − A_kf A_ff⁻¹ B_f``. ``None`` for the
        closed forms that are not a sub-model (incidence held, Lanchester).
    """

    mode: str
    label: str
    formula: str
    reference: str
    eigenvalues: tuple
    wn_rad_s: float | None = None
    zeta: float | None = None
    time_constant_s: float | None = None
    eigenvalue_1_s: float | None = None
    full: dict = field(default_factory=dict)
    error: dict = field(default_factory=dict)
    reduced: object = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        return dict(mode=self.mode, label=self.label, formula=self.formula, reference=self.reference,
                    eigenvalues_re_im_1_s=[[float(np.real(e)), float(np.imag(e))] for e in self.eigenvalues],
                    wn_rad_s=self.wn_rad_s, zeta=self.zeta, time_constant_s=self.time_constant_s,
                    eigenvalue_1_s=self.eigenvalue_1_s, full=self.full, error=self.error)


def _second_order(mode, label, formula, ref, Ar, reduced=None) -> Approximation:
    ev = np.linalg.eigvals(Ar)
    a1, a0 = -float(np.trace(Ar)), float(np.linalg.det(Ar))
    wn = math.sqrt(a0) if a0 > 0 else None
    zeta = a1 / (2 * wn) if wn else None
    ev = tuple(sorted(ev, key=lambda z: -np.imag(z)))
    return Approximation(mode, label, formula, ref, ev, wn_rad_s=wn, zeta=zeta, reduced=reduced)


def _first_order(mode, label, formula, ref, lam, reduced=None) -> Approximation:
    lam = float(np.real(lam))
    return Approximation(mode, label, formula, ref, (complex(lam),), eigenvalue_1_s=lam,
                         time_constant_s=(-1.0 / lam) if lam < 0 else None, reduced=reduced)


def _sub_model(m, keep, settle=(), label=""):
    """The reduced model over ``keep`` (indices), ``settle`` quasi-steady, the rest held."""
    from lab.linear.model import from_matrices

    A, B = np.asarray(m.A, float), np.asarray(m.B, float)
    k, f = list(keep), list(settle)
    if f:
        Ar = quasi_steady(A, k, f)
        Br = B[k] - A[np.ix_(k, f)] @ np.linalg.solve(A[np.ix_(f, f)], B[f])
    else:
        Ar, Br = held(A, k), B[k]
    return from_matrices(Ar, Br, states=[m.states[i] for i in k], inputs=list(m.inputs),
                         state_units=[m.state_units[i] for i in k], input_units=m.input_units,
                         name=f"{m.name}: {label}", axes=m.axes, frame=m.frame,
                         length_unit=m.length_unit, flight_condition=m.flight_condition,
                         source="reduced order")


def _compare(ap: Approximation, full_modes) -> Approximation:
    fm = next((m for m in full_modes if m.name == ap.mode), None)
    if fm is None:
        return ap
    full = fm.to_dict()
    err = {}
    if ap.wn_rad_s is not None and fm.wn_rad_s:
        err["wn_rel"] = ap.wn_rad_s / fm.wn_rad_s - 1.0
        if ap.zeta is not None:
            err["zeta_abs"] = ap.zeta - fm.zeta
    if ap.eigenvalue_1_s is not None and not fm.oscillatory:
        lam = float(fm.eigenvalue.real)
        err["eigenvalue_abs_1_s"] = ap.eigenvalue_1_s - lam
        if ap.time_constant_s is not None and fm.time_constant_s and lam < 0:
            err["time_constant_rel"] = ap.time_constant_s / fm.time_constant_s - 1.0
    return replace(ap, full=full, error=err)


def _indices(states, names, what):
    low = [s.lower() for s in states]
    missing = [n for n in names if n not in low]
    if missing:
        raise LinearModelError(f"the {what} approximations need the states {list(names)}; the model "
                               f"has {list(states)} (missing {missing})")
    return [low.index(n) for n in names]


def approximations(model) -> list[Approximation]:
    """Every reduced-order approximation that applies to ``model``, each beside the full mode.

    Parameters
    ----------
    model : LinearModel
        A longitudinal model with states ``u, w, q, theta`` (more states, e.g. ``h``, are held) or a
        lateral one with ``v, p, r, phi[, psi]``; a coupled model gives both sets. Body axes are
        rotated into stability axes first (:func:`to_stability_axes`).

    Returns
    -------
    list of Approximation
        Longitudinal: short period held; phugoid quasi-steady, incidence-held and Lanchester's.
        Lateral: roll held; spiral quasi-steady; Dutch roll held and with the roll quasi-steady.
    """
    m = to_stability_axes(model)
    A = np.asarray(m.A, float)
    st = [s.lower() for s in m.states]
    full = analyse(model).modes       # the full model's modes (its own axes: same eigenvalues)
    out: list[Approximation] = []
    fc = m.flight_condition
    if model.axes in ("longitudinal", "coupled") and all(x in st for x in _LON):
        iu, iw, iq, ith = _indices(st, _LON, "longitudinal")
        out.append(_second_order(
            "short_period", "[w, q]; u and θ held", "s² − (m_q + z_w) s + (m_q z_w − m_w z_q) = 0",
            "Cook §6.3", held(A, [iw, iq]), _sub_model(m, [iw, iq], label="short period, [w, q]")))
        out.append(_second_order(
            "phugoid", "[u, θ]; w and q quasi-steady (ẇ = q̇ = 0)",
            "A_kk − A_kf A_ff⁻¹ A_fk over k = [u, θ], f = [w, q]", "Cook §6.3",
            quasi_steady(A, [iu, ith], [iw, iq]),
            _sub_model(m, [iu, ith], [iw, iq], label="phugoid, [u, θ] with w, q settled")))
        Ar = np.array([[A[iu, iu], A[iu, ith]], [-A[iw, iu] / A[iw, iq], 0.0]])
        out.append(_second_order(
            "phugoid", "[u, θ]; incidence held (w = 0), pitching moment dropped",
            "s² − x_u s + x_θ z_u / z_q = 0 (level: ω_p² = −g z_u / U_e, 2ζ_p ω_p = −x_u; x_q and z_θ dropped)",
            "Cook §6.3", Ar))
        g, V0 = fc.get("g"), fc.get("V0")
        if g and V0:
            wn = math.sqrt(2.0) * float(g) / float(V0)
            out.append(Approximation("phugoid", "Lanchester (constant incidence, thrust = drag)",
                                     "ω_p = √2 g / V₀", "Cook §6.3", (complex(0.0, wn), complex(0.0, -wn)),
                                     wn_rad_s=wn))
    if model.axes in ("lateral", "coupled") and all(x in st for x in _LAT):
        iv, ip, ir, iph = _indices(st, _LAT, "lateral")
        out.append(_first_order("roll", "[p]; the rest held", "T_r = −1 / l_p", "Cook §7.3",
                                A[ip, ip], _sub_model(m, [ip], label="roll, [p]")))
        # the attitudes kept: φ, and ψ where the model has it (in stability axes ψ feeds the side force
        # through g sin γ_e, zero in level flight; a climb's or a wind-axis model's ψ column is not);
        # the reduced model's roots are then the heading's zero and the spiral's
        keep = [iph] + ([st.index("psi")] if "psi" in st else [])
        roots = np.linalg.eigvals(quasi_steady(A, keep, [iv, ip, ir]))
        out.append(_first_order("spiral", f"[{'φ, ψ' if len(keep) == 2 else 'φ'}]; v, p, r quasi-steady "
                                "(v̇ = ṗ = ṙ = 0)",
                                "A_kk − A_kf A_ff⁻¹ A_fk over k = [φ, ψ], f = [v, p, r] (its "
                                "non-zero root)", "Cook §7.3", roots[np.argmax(np.abs(roots))],
                                _sub_model(m, keep, [iv, ip, ir], label="spiral, [φ, ψ] with v, p, r settled")))
        out.append(_second_order("dutch_roll", "[v, r]; p and φ held",
                                 "s² − (y_v + n_r) s + (y_v n_r − y_r n_v) = 0", "Cook §7.3",
                                 held(A, [iv, ir]), _sub_model(m, [iv, ir], label="Dutch roll, [v, r]")))
        out.append(_second_order("dutch_roll", "[v, r]; p quasi-steady (ṗ = 0), φ held",
                                 "A_kk − A_kp A_pp⁻¹ A_pk over k = [v, r]", "Cook §7.3",
                                 quasi_steady(A, [iv, ir], [ip]),
                                 _sub_model(m, [iv, ir], [ip], label="Dutch roll, [v, r] with p settled")))
    if not out:
        raise LinearModelError(f"{model.name}: no reduced-order approximation applies to states "
                               f"{list(model.states)} (need u, w, q, theta or v, p, r, phi)")
    return [_compare(a, full) for a in out]


def approximation_texts(a) -> tuple[str, str, str]:
    """(value, the full model's value, error) of one approximation (object or dict), as text with units:
    one wording for the terminal, the linear report and the replay's index."""
    a = a.to_dict() if isinstance(a, Approximation) else a
    e, full = a.get("error") or {}, a.get("full") or {}
    val = ref = err = ""
    if a.get("wn_rad_s") is not None:
        val = f"ω_n {a['wn_rad_s']:.4g} rad/s" + (f", ζ {a['zeta']:.3f}" if a.get("zeta") is not None else "")
        if full.get("wn_rad_s") is not None:
            ref = f"ω_n {full['wn_rad_s']:.4g} rad/s, ζ {full['zeta']:.3f}"
        if "wn_rel" in e:
            err = f"{100 * e['wn_rel']:+.1f} %" + (f", ζ {e['zeta_abs']:+.3f}" if "zeta_abs" in e else "")
    elif a.get("eigenvalue_1_s") is not None:
        val = f"λ {a['eigenvalue_1_s']:+.4g} 1/s"
        if a.get("time_constant_s") is not None:
            val += f" (T {a['time_constant_s']:.4g} s)"
        if full.get("eigenvalue_re_im_1_s") is not None:
            ref = f"λ {full['eigenvalue_re_im_1_s'][0]:+.4g} 1/s"
        if "time_constant_rel" in e:
            err = f"T {100 * e['time_constant_rel']:+.1f} %"
        elif "eigenvalue_abs_1_s" in e:
            err = f"λ {e['eigenvalue_abs_1_s']:+.3g} 1/s"
    else:
        val = "no frequency (a₀ ≤ 0: real roots of both signs)"
    return val, ref, err


def format_approximations(aps) -> list[str]:
    """The approximations (objects or their dicts) as text lines: value, the full model's, error."""
    lines = ["Reduced-order approximations (Cook §6.3, §7.3; in stability axes), beside the full decoupled "
             "model's modes (the phugoid's: the [u, w, q, θ] model's, without height):"]
    for a in aps:
        d = a.to_dict() if isinstance(a, Approximation) else a
        val, ref, err = approximation_texts(d)
        lines.append(f"  {d['mode']:<12} {d['label']:<56} {val:<30} {('full ' + ref) if ref else '':<32} "
                     f"{err}".rstrip())
    return lines
