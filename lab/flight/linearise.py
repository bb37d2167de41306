"""JSBSim's own linearisation at a trim point, reduced to the book's decoupled concise models.

``jsbsim.FGLinearization(fdm)`` differentiates the trimmed aircraft numerically and returns
A, B (and C, D) in JSBSim's states ``Vt [ft/s], Alpha, Theta [rad], Q [rad/s], Rpm0.., Beta, Phi,
P, Psi, R [rad, rad/s], Latitude, Longitude [rad], Alt [ft]`` and inputs ``ThtlCmd, DaCmd, DeCmd,
DrCmd`` (normalised commands). :func:`linearise` handles the traps measured in
``../shared/docs/jsbsim-notes.md``:

* the call leaves the time step at 0 — it is saved and restored after every call;
* the first call in a process can be wrong on turbine aircraft — it is called twice (by
  default) and the second result is used; the change between calls is reported;
* ``Rpm`` is not a true state, and C, D are not the identity / zero — the Rpm, Latitude and
  Longitude states are dropped and only the A and B blocks are used;
* JSBSim's inputs are normalised commands — each is converted to a surface angle in radians
  with the command-to-surface gain *measured* on the aircraft (``fcs/elevator-pos-rad`` etc.
  read after a ±step of the command, run with dt = 0 so that nothing moves), with Cook's signs:
  η positive trailing edge down, ξ positive right aileron down (left up), ζ positive rudder
  trailing edge left. Signs are checked against the physical effect in B (positive η, ξ, ζ
  give negative pitching, rolling and yawing accelerations).

States are converted at the trim point to SI body axes, ``u = V cos α cos β``,
``v = V sin β``, ``w = V sin α cos β`` (linearised), so the decoupled models have the book's
state order ``[u, w, q, θ]`` and ``[v, p, r, φ, ψ]``. This is the only module of the linear
work that imports :mod:`jsbsim`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lab.errors import FlightLabError
from lab.linear.model import LinearModel, from_matrices
from lab.linear.modes import ModalAnalysis, analyse
from lab.units import DEG_TO_RAD, FT_TO_M, G0_M_S2

__all__ = ["JSBSimLinearisation", "linearise", "ControlGain"]


@dataclass(frozen=True)
class ControlGain:
    """Measured command-to-surface gain of one JSBSim input, in Cook's sign convention.

    ``surface_rad = gain_rad_per_cmd · command`` (perturbations); ``property`` is what was read,
    ``surface_reading_rad_per_cmd`` the raw derivative of that reading, ``effect`` the sign
    check from B (``True`` when the Cook-positive surface gives the negative moment Cook says).
    """

    input: str
    jsbsim_input: str
    gain_rad_per_cmd: float
    property: str
    surface_reading_rad_per_cmd: float
    effect_consistent: bool | None
    note: str = ""


@dataclass(frozen=True)
class JSBSimLinearisation:
    """JSBSim's linearisation at a trim point, raw and reduced.

    Attributes
    ----------
    A, B : ndarray
        The full matrices as JSBSim gives them (second call), all states and inputs.
    state_names, state_units, input_names, input_units : tuple of str
        JSBSim's names and units.
    x0, u0 : ndarray
        Trim state and inputs (JSBSim units).
    full : LinearModel
        Coupled SI model ``[u, w, q, theta, h, v, p, r, phi, psi]``, inputs
        ``[eta, throttle, xi, zeta]`` (Rpm, Latitude, Longitude dropped).
    longitudinal, lateral : LinearModel
        Decoupled concise models ``[u, w, q, theta]`` / ``[eta, throttle]`` and
        ``[v, p, r, phi, psi]`` / ``[xi, zeta]`` in SI.
    longitudinal_with_height : LinearModel
        ``[u, w, q, theta, h]``: keeps the density-gradient coupling that moves the phugoid.
    gains : dict of str → ControlGain
    call_change : float
        Largest relative change of an eigenvalue between the first and the last call.
    first_call_eigenvalues : ndarray
    dt_s : float
        The time step restored after the calls [s].
    """

    A: np.ndarray
    B: np.ndarray
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    input_names: tuple[str, ...]
    input_units: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    full: LinearModel
    longitudinal: LinearModel
    lateral: LinearModel
    longitudinal_with_height: LinearModel
    gains: dict
    call_change: float
    first_call_eigenvalues: np.ndarray
    dt_s: float
    notes: tuple[str, ...] = field(default=())

    def mode_truth(self) -> dict:
        """Each mode from the decoupled model it belongs to: short period from the longitudinal
        model, phugoid from the one that keeps height (the density gradient matters at altitude),
        roll, spiral and Dutch roll from the lateral model. ``{name: Mode}`` for the modes found."""
        out = {}
        for model, names in ((self.longitudinal, ("short_period",)),
                             (self.longitudinal_with_height, ("phugoid",)),
                             (self.lateral, ("roll", "spiral", "dutch_roll"))):
            an = analyse(model)
            for n in names:
                found = an.all(n)
                if found:
                    out[n] = found[0]
        return out

    def full_modes(self) -> ModalAnalysis:
        """Modes of the full JSBSim A (Rpm kept out; navigation roots named ``other``)."""
        return analyse(self.full)

    def cross_check(self) -> list[dict]:
        """Each decoupled mode against the nearest eigenvalue of the full model.

        Returns rows ``{model, mode, decoupled: [re, im], full: [re, im], rel_diff}``.
        """
        full_eigs = np.linalg.eigvals(self.full.A)
        rows = []
        for label, model in (("longitudinal", self.longitudinal),
                             ("longitudinal_with_height", self.longitudinal_with_height),
                             ("lateral", self.lateral)):
            for m in analyse(model).modes:
                lam = m.eigenvalue
                near = full_eigs[np.argmin(np.abs(full_eigs - lam))]
                rows.append(dict(model=label, mode=m.name, decoupled=[lam.real, lam.imag],
                                 full=[near.real, near.imag],
                                 rel_diff=float(abs(near - lam) / max(abs(lam), 1e-12))))
        return rows


def _get(fdm, name):
    return float(fdm[name])


def _has(fdm, name) -> bool:
    try:
        return bool(fdm.get_property_manager().hasNode(name))
    except Exception:  # pragma: no cover - older bindings
        try:
            fdm[name]
            return True
        except KeyError:
            return False


def _measure(fdm, cmd, props, dt, step=0.02):
    """d(surface)/d(command) by a central ±step with dt = 0 (nothing integrates)."""
    c0 = _get(fdm, cmd)
    fdm.set_dt(0.0)
    try:
        vals = []
        for d in (+step, -step):
            fdm[cmd] = c0 + d
            fdm.run()
            vals.append([_get(fdm, p) for p in props])
        fdm[cmd] = c0
        fdm.run()
    finally:
        fdm.set_dt(dt)
    return [(a - b) / (2 * step) for a, b in zip(*vals)]


def _surface_gain(fdm, dt, cmd, candidates):
    for props, factor in candidates:
        if all(_has(fdm, p) for p in props):
            g = _measure(fdm, cmd, props, dt)
            return props, [x * factor for x in g]
    return None, None


def _state_transform(names, x0):
    """Rows mapping JSBSim perturbations to SI [u, w, q, theta, h, v, p, r, phi, psi]."""
    ix = {n: i for i, n in enumerate(names)}
    n = len(names)
    V, a, b = x0[ix["Vt"]], x0[ix["Alpha"]], x0[ix["Beta"]]
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    J = {  # d(u, v, w)/d(Vt, Alpha, Beta), V in ft/s
        "u": (ca * cb, -V * sa * cb, -V * ca * sb),
        "v": (sb, 0.0, V * cb),
        "w": (sa * cb, V * ca * cb, -V * sa * sb),
    }
    order = ["u", "w", "q", "theta", "h", "v", "p", "r", "phi", "psi"]
    T = np.zeros((len(order), n))
    for k, s in enumerate(order):
        if s in J:
            for src, d in zip(("Vt", "Alpha", "Beta"), J[s]):
                T[k, ix[src]] = d * FT_TO_M
        else:
            src = {"q": "Q", "theta": "Theta", "h": "Alt", "p": "P", "r": "R", "phi": "Phi",
                   "psi": "Psi"}[s]
            T[k, ix[src]] = FT_TO_M if s == "h" else 1.0
    return order, T


def linearise(fdm, *, calls: int = 2) -> JSBSimLinearisation:
    """Linearise an already-trimmed ``jsbsim.FGFDMExec`` and reduce it to the book's models.

    Parameters
    ----------
    fdm : jsbsim.FGFDMExec
        Trimmed (e.g. ``fdm['simulation/do_simple_trim'] = 1`` or the lab's trim).
    calls : int
        Number of ``FGLinearization`` calls; the last is used (default 2: the first call in a
        process can be wrong on turbine aircraft).

    Returns
    -------
    JSBSimLinearisation

    Raises
    ------
    FlightLabError
        If the time step is 0 (not initialised), or the states JSBSim returns are not the
        expected set.
    """
    import jsbsim

    dt = float(fdm.get_delta_t())
    if not dt > 0:
        raise FlightLabError("the FDM's time step is 0: initialise and trim it before linearising")
    if calls < 1:
        raise FlightLabError("calls must be at least 1")
    # Trap (measured here, JSBSim 1.3.3): FGLinearization perturbs each state by writing it into the
    # initial conditions and re-initialising (FGStateSpace). What an IC write keeps constant depends
    # on what was written last: after the lab's trim (ic/vc-kts, then ic/gamma-rad) an altitude
    # perturbation held CAS instead of TAS, and restoring theta after an alpha perturbation moved
    # alpha again (gamma held). The c172p came out with a phugoid of 0.256 rad/s and a spiral of
    # -0.0229 1/s, against 0.242 and -0.024 flown. Writing the current TAS and pitch attitude
    # back makes TAS and theta the held quantities, as FGStateSpace assumes (0.2437 and -0.0242, as
    # after JSBSim's own trim); the state does not change.
    fdm["ic/vt-fps"] = fdm["velocities/vt-fps"]
    fdm["ic/theta-rad"] = fdm["attitude/theta-rad"]
    results = []
    for _ in range(calls):
        lin = jsbsim.FGLinearization(fdm)
        fdm.set_dt(dt)  # trap: FGLinearization leaves dt = 0
        results.append((np.array(lin.system_matrix, dtype=float),
                        np.array(lin.input_matrix, dtype=float), lin))
    A_all, B_all, lin = results[-1]
    e_first = np.linalg.eigvals(results[0][0])
    e_last = np.linalg.eigvals(A_all)
    change = 0.0
    for lam in e_last:
        if abs(lam) > 1e-6:
            near = e_first[np.argmin(np.abs(e_first - lam))]
            change = max(change, float(abs(near - lam) / abs(lam)))
    x_names = tuple(lin.x_names)
    u_names = tuple(lin.u_names)
    x0 = np.array(lin.x0, dtype=float)
    u0 = np.array(lin.u0, dtype=float)
    need = {"Vt", "Alpha", "Theta", "Q", "Beta", "Phi", "P", "Psi", "R", "Alt"}
    missing = need - set(x_names)
    if missing:
        raise FlightLabError(f"FGLinearization returned states {x_names}; missing {sorted(missing)}")
    order, T = _state_transform(x_names, x0)
    # keep only the states T uses (drops Rpm*, Latitude, Longitude)
    keep = [i for i in range(len(x_names)) if np.any(T[:, i] != 0)]
    Tk = T[:, keep]
    Ak = A_all[np.ix_(keep, keep)]
    Bk = B_all[keep, :]
    Ti = np.linalg.inv(Tk)
    A_si = Tk @ Ak @ Ti
    B_si_cmd = Tk @ Bk
    notes = [f"FGLinearization called {calls}x; largest eigenvalue change between the first and "
             f"last call {change:.2g}", "dropped states: "
             + ", ".join(x_names[i] for i in range(len(x_names)) if i not in keep)]

    # command-to-surface gains, measured
    idx = {s: k for k, s in enumerate(order)}
    gains = {}
    cols = {}
    specs = [
        ("eta", "DeCmd", "fcs/elevator-cmd-norm",
         [(("fcs/elevator-pos-rad",), 1.0), (("fcs/elevator-pos-deg",), DEG_TO_RAD)],
         lambda g: g[0], "q"),
        ("xi", "DaCmd", "fcs/aileron-cmd-norm",
         [(("fcs/left-aileron-pos-rad", "fcs/right-aileron-pos-rad"), 1.0),
          (("fcs/left-aileron-pos-deg", "fcs/right-aileron-pos-deg"), DEG_TO_RAD),
          (("fcs/aileron-pos-rad",), 1.0)],
         lambda g: 0.5 * (g[1] - g[0]) if len(g) == 2 else -g[0], "p"),
        ("zeta", "DrCmd", "fcs/rudder-cmd-norm",
         [(("fcs/rudder-pos-rad",), 1.0), (("fcs/rudder-pos-deg",), DEG_TO_RAD)],
         lambda g: g[0], "r"),
    ]
    for name, jin, cmd, cands, combine, rate in specs:
        if jin not in u_names:
            continue
        j = u_names.index(jin)
        props, g = _surface_gain(fdm, dt, cmd, cands)
        b = B_si_cmd[idx[rate], j]
        if props is None or abs(combine(g)) < 1e-9:
            raise FlightLabError(f"cannot measure the {cmd} → surface gain: none of "
                                 f"{[c[0] for c in cands]} responds on this aircraft")
        reading = combine(g)
        mag = abs(reading)
        # Cook: positive eta/xi/zeta give negative pitch/roll/yaw acceleration
        sign = -1.0 if b > 0 else 1.0
        gain = sign * mag
        if name == "zeta":
            consistent = None  # JSBSim defines no sign for rudder-pos; the effect decides
            note = ("sign from the effect in B (positive ζ must give negative yaw acceleration); "
                    "JSBSim's rudder-pos sign is not defined by convention")
        else:
            consistent = bool(np.sign(reading) == np.sign(gain))
            note = ("surface reading and effect agree with Cook's convention" if consistent else
                    "surface reading sign disagrees with the effect in B; the effect was used")
        gains[name] = ControlGain(name, jin, gain, ",".join(props), reading, consistent, note)
        cols[name] = B_si_cmd[:, j] / gain
        notes.append(f"{name}: {gain:+.4g} rad per unit {cmd} ({note})")
    if "ThtlCmd" in u_names:
        cols["throttle"] = B_si_cmd[:, u_names.index("ThtlCmd")]
    inputs = [i for i in ("eta", "throttle", "xi", "zeta") if i in cols]
    B_si = np.column_stack([cols[i] for i in inputs])
    ixn = {n: i for i, n in enumerate(x_names)}
    V0 = x0[ixn["Vt"]] * FT_TO_M
    alpha_e = x0[ixn["Alpha"]]
    theta_e = x0[ixn["Theta"]]
    fc = dict(V0=V0, U_e=V0 * math.cos(alpha_e), W_e=V0 * math.sin(alpha_e), theta_e=theta_e,
              alpha_e=alpha_e, g=G0_M_S2, altitude_m=x0[ixn["Alt"]] * FT_TO_M)
    iu = {"eta": "rad", "xi": "rad", "zeta": "rad", "throttle": "1"}
    name = f"{fdm.get_model_name()} (JSBSim linearisation)"
    full = from_matrices(A_si, B_si, states=order, inputs=inputs, name=name, axes="coupled",
                         frame="body", flight_condition=fc, source="jsbsim",
                         input_units=[iu[i] for i in inputs], notes=notes)

    def sub(states, ins, label, axes):
        si = [order.index(s) for s in states]
        ii = [inputs.index(i) for i in ins if i in inputs]
        return from_matrices(A_si[np.ix_(si, si)], B_si[np.ix_(si, ii)], states=states,
                             inputs=[inputs[i] for i in ii], name=f"{name}, {label}", axes=axes,
                             frame="body", flight_condition=fc, source="jsbsim",
                             input_units=[iu[inputs[i]] for i in ii], notes=notes)

    lon = sub(["u", "w", "q", "theta"], ["eta", "throttle"], "longitudinal", "longitudinal")
    lonh = sub(["u", "w", "q", "theta", "h"], ["eta", "throttle"], "longitudinal with height",
               "longitudinal")
    lat = sub(["v", "p", "r", "phi", "psi"], ["xi", "zeta"], "lateral", "lateral")
    return JSBSimLinearisation(A=A_all, B=B_all, state_names=x_names,
                               state_units=tuple(lin.x_units), input_names=u_names,
                               input_units=tuple(lin.u_units), x0=x0, u0=u0, full=full,
                               longitudinal=lon, lateral=lat, longitudinal_with_height=lonh,
                               gains=gains, call_change=change, first_call_eigenvalues=e_first,
                               dt_s=dt, notes=tuple(notes))


