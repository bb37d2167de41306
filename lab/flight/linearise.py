"""Linear models at a trim point: the aircraft *as flown* by JSBSim, and JSBSim's own linearisation.

Two linearisations are made at the trim, both reduced to the book's decoupled concise models.

**As flown** — the default source of :attr:`JSBSimLinearisation.full`, ``longitudinal``,
``lateral``, ``longitudinal_with_height`` and of :meth:`~JSBSimLinearisation.mode_truth`, i.e.
what identification from flown records is judged against. The lab perturbs each state (and each
command) of the trimmed aircraft by a small ± step through the initial conditions, flies JSBSim
for 0.25 s at its own time step with the controls fixed (fuel frozen, engines reset to their trim
state before each flight), and fits the discrete step map ``y[k+1] = Φ y[k] + Γ u`` to the central
differences of the recorded responses. The records are noise-free, so the fit is exact to
rounding and nonlinearity, and its residual is reported and checked. ``y`` is the rigid-body
state ``[u, w, q, θ, h, v, p, r, φ, ψ]`` plus the engines' own dynamic states where they exist:
``propeller-rpm``, and ``map-pa`` (manifold pressure) on a piston engine. ``logm`` of the
augmented step map gives the continuous model whose zero-order-hold discretisation at dt *is*
the flight. B is therefore the ZOH equivalent at dt, not the instantaneous control derivative:
on the c172p its Z_η is about half FGLinearization's, because U₀·M_η·dt/2 is as large as Z_η.
The engine modes are then removed by modal truncation, which keeps the rigid-body eigenvalues
and eigenvectors exactly. A command acts one step late in JSBSim (the FCS output of step k is
integrated at step k+1), so a flown record lags these models by dt.

Why FGLinearization alone is not the truth (measured, JSBSim 1.3.3):

* It is the Jacobian of the *continuous* equations. JSBSim integrates the body rates and the
  attitude with rectangular Euler (the velocities with Adams-Bashforth 2) at dt = 1/120 s, an
  error of first order in λ·dt. c172p at 4000 ft, 100 KCAS, flown: short period ω_n 7.15 rad/s,
  ζ 0.597, roll −7.04 1/s, Dutch-roll ζ 0.175; FGLinearization: 7.006, 0.609, −6.84, 0.185.
  Flown at dt = 1/1200 s the same aircraft gives 7.00, 0.611, −6.86, 0.184: the gap scales with
  dt — it is the integrator, not nonlinearity, and not α̇ (the c172p's α̇ terms are converged).
* Its ``Alpha`` (``Beta``) row is ``FGAuxiliary::Getadot()`` (``Getbdot()``), computed from the
  accelerations of the previous internal run, in which the flight-control system (it runs before
  FGAuxiliary) had not seen the perturbed state. Aerodynamics computed in the FCS are missed: the
  lab's jetstream builds its tail angle of attack from q there, and FGLinearization's ∂α̇/∂q is
  exactly 1 (Z_q = 0; −0.77 m/s/rad with the FCS converged). In flight the same ordering makes the
  jetstream's tail see α and q one frame late, which lowers its short-period damping by about
  3 % (ζ 0.474 flown against 0.495 from the design derivatives; with a one-frame tail delay and
  the Euler map the design model gives 0.473: :mod:`lab.aircraft_design.linear`) — there the
  gap is mostly this delay, not the integrator.
* It settles the engines at every perturbation (quasi-steady propeller speed). The jetstream's
  propellers have a 1.4 s speed time constant: its flown Dutch-roll ζ is 0.144 against 0.139,
  its phugoid ζ 0.084 against 0.079.

FGLinearization's result is kept in :attr:`JSBSimLinearisation.continuous` (the same four
models), the raw matrices in :attr:`~JSBSimLinearisation.A` / ``B``;
:meth:`~JSBSimLinearisation.mode_comparison` and the last note give the difference mode by mode.
If the flown fit fails its checks (an unrecorded dynamic state, e.g. an FCS filter or a
constant-speed propeller governor, shows as a residual) on the full window and on its first half,
the continuous models are the truth and the notes say why.

The FGLinearization traps measured in ``docs/jsbsim-notes.md`` are handled:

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
  give negative pitching, rolling and yawing accelerations). The same gains convert the flown B.

States are SI body axes, ``u = V cos α cos β``, ``v = V sin β``, ``w = V sin α cos β``
(linearised), so the decoupled models have the book's state order ``[u, w, q, θ]`` and
``[v, p, r, φ, ψ]``. This is the only module of the linear work that imports :mod:`jsbsim`.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from lab.errors import FlightLabError
from lab.linear.model import LinearModel, from_matrices
from lab.linear.modes import ModalAnalysis, analyse
from lab.units import DEG_TO_RAD, FT_TO_M, G0_M_S2

__all__ = ["ControlGain", "FlownFit", "JSBSimLinearisation", "ModelSet", "linearise"]

#: Order of the lab's coupled SI state vector.
STATE_ORDER = ("u", "w", "q", "theta", "h", "v", "p", "r", "phi", "psi")

# The flown linearisation: what is read and written, in STATE_ORDER (JSBSim units).
_READ = ("velocities/u-fps", "velocities/w-fps", "velocities/q-rad_sec", "attitude/theta-rad",
         "position/h-sl-ft", "velocities/v-fps", "velocities/p-rad_sec", "velocities/r-rad_sec",
         "attitude/phi-rad", "attitude/psi-rad")
_IC = ("ic/u-fps", "ic/w-fps", "ic/q-rad_sec", "ic/theta-rad", "ic/h-sl-ft", "ic/v-fps",
       "ic/p-rad_sec", "ic/r-rad_sec", "ic/phi-rad", "ic/psi-true-rad")
# height and attitude first, then the body velocities (held by later writes), then the rates
_IC_ORDER = (4, 8, 3, 9, 0, 5, 1, 6, 2, 7)
_ANGLES = (3, 8, 9)
_TO_SI = np.array([FT_TO_M, FT_TO_M, 1, 1, FT_TO_M, FT_TO_M, 1, 1, 1, 1], dtype=float)
#: Engine quantities that are dynamic states of JSBSim's engine models (read-only properties).
ENGINE_STATE_PROPERTIES = ("propeller-rpm", "map-pa")
_SURFACE_CMDS = (("DeCmd", "fcs/elevator-cmd-norm"), ("DaCmd", "fcs/aileron-cmd-norm"),
                 ("DrCmd", "fcs/rudder-cmd-norm"))
#: A flown fit whose worst one-step residual (relative to the step increments) exceeds this is
#: rejected (measured: 2e-5 .. 7e-5 on the c172p, 737 and jetstream; a dynamic state left out
#: shows as 2e-3 .. 2e-2, e.g. the c172p without map-pa or the c310's propellers).
FIT_TOLERANCE = 2e-3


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
class ModelSet:
    """The four reduced models of one linearisation (``source`` ``"flown"`` or ``"continuous"``).

    ``full`` is coupled ``[u, w, q, theta, h, v, p, r, phi, psi]`` with inputs
    ``[eta, throttle, xi, zeta]``; ``longitudinal`` ``[u, w, q, theta]`` / ``[eta, throttle]``;
    ``longitudinal_with_height`` adds ``h`` (density-gradient coupling of the phugoid);
    ``lateral`` ``[v, p, r, phi, psi]`` / ``[xi, zeta]``. SI units.
    """

    source: str
    full: LinearModel
    longitudinal: LinearModel
    lateral: LinearModel
    longitudinal_with_height: LinearModel

    def mode_truth(self) -> dict:
        """Each mode from the decoupled model it belongs to: short period from the longitudinal
        model, phugoid from the one that keeps height, roll, spiral and Dutch roll from the
        lateral model. ``{name: Mode}`` for the modes found."""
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
        return analyse(self.full)

    def cross_check(self) -> list[dict]:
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


@dataclass(frozen=True)
class FlownFit:
    """The lab's linearisation of the aircraft as JSBSim flies it (see the module docstring).

    Attributes
    ----------
    ok : bool
        The fit passed its checks (else ``reason`` says which failed and it is not used).
    dt_s, window_s : float
        Simulation step and the length of each perturbation flight used by the fit [s] (the
        requested window, or its first half when the whole window failed); ``skip_steps``
        initial steps of each flight are left out (start-up of the multistep integrators and of
        JSBSim's one-step α̇ lag after run_ic).
    states : tuple of str
        Recorded vector: ``STATE_ORDER`` then the engine-state properties.
    inputs : tuple of str
        ``DeCmd, DaCmd, DrCmd`` and one throttle per engine (normalised commands).
    A, B : ndarray
        Augmented continuous model (JSBSim units: ft, ft/s, rad, rpm, Pa), before the engine
        modes are removed; ``B`` per unit command.
    engine_eigenvalues : tuple of complex
        The modes removed (largest participation of the engine states) [1/s].
    residuals : dict
        One-step fit residual per recorded state, relative to the step increments.
    max_residual, ic_error : float
        Worst residual; largest error of the perturbation actually set by the initial
        conditions (relative to the step).
    runs : int
        Perturbation flights made; ``time_s`` their wall time [s].
    """

    ok: bool
    reason: str
    dt_s: float
    window_s: float
    skip_steps: int
    states: tuple
    inputs: tuple
    A: np.ndarray | None
    B: np.ndarray | None
    engine_eigenvalues: tuple
    residuals: dict
    max_residual: float
    ic_error: float
    runs: int
    time_s: float


@dataclass(frozen=True)
class JSBSimLinearisation:
    """Linear models at a trim point: as flown (default) and JSBSim's FGLinearization.

    Attributes
    ----------
    A, B : ndarray
        FGLinearization's full matrices as JSBSim gives them (second call), all states and inputs.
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
    truth_source : str
        ``"flown"`` or ``"continuous"``: which linearisation ``full`` … and ``mode_truth()`` are.
    flown : ModelSet or None
        The aircraft as flown at ``dt_s`` (None if not made or rejected).
    continuous : ModelSet
        FGLinearization's continuous-time Jacobian, reduced the same way.
    flown_fit : FlownFit or None
        How the flown models were made.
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
    truth_source: str = "continuous"
    flown: ModelSet | None = None
    continuous: ModelSet | None = None
    flown_fit: FlownFit | None = None

    def _set(self, source: str | None) -> ModelSet:
        source = source or self.truth_source
        if source == "flown":
            if self.flown is None:
                raise FlightLabError("no flown linearisation: "
                                     + (self.flown_fit.reason if self.flown_fit else "not made"))
            return self.flown
        if source == "continuous":
            return self.continuous
        raise FlightLabError(f"unknown source {source!r}: 'flown' or 'continuous'")

    def mode_truth(self, source: str | None = None) -> dict:
        """Each mode from the decoupled model it belongs to: short period from the longitudinal
        model, phugoid from the one that keeps height (the density gradient matters at altitude),
        roll, spiral and Dutch roll from the lateral model. ``{name: Mode}`` for the modes found.

        ``source``: ``"flown"`` (default when available: what JSBSim flies at its time step,
        the reference for identification from flown records) or ``"continuous"``
        (FGLinearization's)."""
        return self._set(source).mode_truth()

    def full_modes(self, source: str | None = None) -> ModalAnalysis:
        """Modes of the full A (Rpm kept out; navigation roots named ``other``)."""
        return self._set(source).full_modes()

    def cross_check(self, source: str | None = None) -> list[dict]:
        """Each decoupled mode against the nearest eigenvalue of the full model.

        Returns rows ``{model, mode, decoupled: [re, im], full: [re, im], rel_diff}``.
        """
        return self._set(source).cross_check()

    def mode_comparison(self) -> list[dict]:
        """Flown against continuous (FGLinearization), mode by mode.

        Rows ``{mode, flown: [re, im], continuous: [re, im], wn/zeta (oscillatory) or
        eigenvalue (real) of each, rel_diff_wn, rel_diff_zeta / rel_diff_eigenvalue}``.
        Empty when there is no flown linearisation."""
        if self.flown is None:
            return []
        fl, co = self.flown.mode_truth(), self.continuous.mode_truth()
        rows = []
        for name in fl:
            if name not in co:
                continue
            a, b = fl[name], co[name]
            row = dict(mode=name, flown=[a.eigenvalue.real, a.eigenvalue.imag],
                       continuous=[b.eigenvalue.real, b.eigenvalue.imag])
            if a.wn_rad_s is not None and b.wn_rad_s is not None:
                row.update(flown_wn=a.wn_rad_s, flown_zeta=a.zeta, continuous_wn=b.wn_rad_s,
                           continuous_zeta=b.zeta, rel_diff_wn=b.wn_rad_s / a.wn_rad_s - 1,
                           rel_diff_zeta=b.zeta / a.zeta - 1 if a.zeta else float("nan"))
            else:
                ra, rb = a.eigenvalue.real, b.eigenvalue.real
                row.update(flown_eigenvalue=ra, continuous_eigenvalue=rb,
                           rel_diff_eigenvalue=rb / ra - 1 if ra else float("nan"))
            rows.append(row)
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
    """The first candidate property set that exists and responds to ``cmd`` (review: the first that
    existed was taken, responding or not), its gains; (None, None) when none does."""
    for props, factor in candidates:
        if all(_has(fdm, p) for p in props):
            g = [x * factor for x in _measure(fdm, cmd, props, dt)]
            if any(abs(x) > 1e-9 for x in g):
                return props, g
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
    order = list(STATE_ORDER)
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


# --------------------------------------------------------------------------- the flown fit
def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _flown_fit(fdm, dt: float, window_s: float, skip: int = 3):
    """Fit JSBSim's step map at the trim; returns ``(FlownFit, A_si, Bcols_si_cmd)``.

    ``A_si`` is the 10-state SI model (engine modes removed), ``Bcols_si_cmd`` maps FGLinearization
    input names (``DeCmd, DaCmd, DrCmd, ThtlCmd``) to SI columns per unit command.
    """
    t_start = time.perf_counter()
    f = fdm
    n_eng = int(f.get_propulsion().get_num_engines())
    eng_props = tuple(f"propulsion/engine[{i}]/{p}" for i in range(n_eng)
                      for p in ENGINE_STATE_PROPERTIES if _has(f, f"propulsion/engine[{i}]/{p}"))
    n_x, n_e = len(_READ), len(eng_props)
    ny = n_x + n_e
    throttles = tuple(f"fcs/throttle-cmd-norm[{i}]" for i in range(n_eng)
                      if _has(f, f"fcs/throttle-cmd-norm[{i}]"))
    cmds = [(n, p) for n, p in _SURFACE_CMDS if _has(f, p)]
    cmds += [(f"Thtl{i}", p) for i, p in enumerate(throttles)]
    cmd0 = np.array([_get(f, p) for _, p in cmds])
    x0 = np.array([_get(f, p) for p in _READ])
    V = _get(f, "velocities/vt-fps")
    steps = np.array([2e-4 * V, 2e-4 * V, 1e-3, 1e-3, 1.0, 2e-4 * V, 1e-3, 1e-3, 1e-3, 1e-3])
    du = 0.01
    n_steps = max(round(window_s / dt), skip + 12)
    runs = 0
    ic_err = 0.0

    def read():
        return np.array([_get(f, p) for p in _READ] + [_get(f, p) for p in eng_props])

    def set_state(x):
        for i in _IC_ORDER:
            f[_IC[i]] = float(x[i])
        f.run_ic()

    def set_cmds(c):
        for (_, p), v in zip(cmds, c):
            f[p] = float(v)

    def restore():
        set_cmds(cmd0)
        set_state(x0)
        if n_eng:
            f.get_propulsion().get_steady_state()  # the engines back to their trim state

    def flight(x, c):
        nonlocal runs
        runs += 1
        restore()
        set_cmds(c)
        set_state(x)
        out = np.empty((n_steps + 1, ny))
        out[0] = read()
        for k in range(n_steps):
            f.run()
            out[k + 1] = read()
        return out

    def pair(xp, xm, cp, cm, h):
        d = flight(xp, cp) - flight(xm, cm)
        d[:, list(_ANGLES)] = _wrap(d[:, list(_ANGLES)])
        return d / (2 * h)

    def fail(reason):
        return FlownFit(False, reason, dt, n_steps * dt, skip, tuple(STATE_ORDER) + eng_props,
                        tuple(n for n, _ in cmds), None, None, (), {}, float("nan"), ic_err, runs,
                        time.perf_counter() - t_start), None, None

    # Fuel must not burn between flights: the − flight would start lighter than the + flight and
    # the difference would read as a response (on the 737 it moved the phugoid damping by 4 %).
    freeze = _has(f, "propulsion/fuel_freeze")
    frozen0 = _get(f, "propulsion/fuel_freeze") if freeze else 0.0
    if freeze:
        f["propulsion/fuel_freeze"] = 1
    try:
        state_runs = []
        for j in range(n_x):
            xp, xm = x0.copy(), x0.copy()
            xp[j] += steps[j]
            xm[j] -= steps[j]
            d = pair(xp, xm, cmd0, cmd0, steps[j])
            e = np.zeros(ny)
            e[j] = 1.0
            ic_err = max(ic_err, float(np.max(np.abs(d[0, :n_x] - e[:n_x]))))
            state_runs.append(d)
        input_runs = []
        for j, (name, _) in enumerate(cmds):
            # central ±du, or one-sided where the command is within du of its limit
            lo, hi = (0.0, 1.0) if name.startswith("Thtl") else (-1.0, 1.0)
            cp, cm = cmd0.copy(), cmd0.copy()
            if cmd0[j] + du > hi:
                cm[j] -= du
                input_runs.append(pair(x0, x0, cp, cm, du / 2))
            elif cmd0[j] - du < lo:
                cp[j] += du
                input_runs.append(pair(x0, x0, cp, cm, du / 2))
            else:
                cp[j] += du
                cm[j] -= du
                input_runs.append(pair(x0, x0, cp, cm, du))
    finally:
        restore()
        f.run_ic()
        if freeze:
            f["propulsion/fuel_freeze"] = frozen0

    if ic_err > 1e-3:
        return fail(f"the initial conditions did not set the perturbation (error {ic_err:.2g})")
    # Fit the whole window; if a state that is not recorded shows (residual), try the first half
    # of each flight, over which a slow hidden state has moved less. The first fit that passes
    # every check is used.
    first = None
    for n_use in dict.fromkeys((n_steps, max(n_steps // 2, skip + 12))):
        out = _fit_step_map([r[:n_use + 1] for r in state_runs],
                            [r[:n_use + 1] for r in input_runs], cmds, eng_props, dt, skip)
        if out[0] is None:
            fit = FlownFit(True, "", dt, n_use * dt, skip, tuple(STATE_ORDER) + eng_props,
                           tuple(n for n, _ in cmds), out[3], out[4], out[5], out[6], out[7],
                           ic_err, runs, time.perf_counter() - t_start)
            return fit, out[1], out[2]
        if first is None:
            first = (n_use, out)
    n_use, out = first
    return FlownFit(False, out[0], dt, n_use * dt, skip, tuple(STATE_ORDER) + eng_props,
                    tuple(n for n, _ in cmds), out[3], out[4], (), out[6], out[7], ic_err, runs,
                    time.perf_counter() - t_start), None, None


def _fit_step_map(state_runs, input_runs, cmds, eng_props, dt, skip):
    """Least-squares step map, its continuous equivalent and the engine-mode truncation.

    Returns ``(reason or None, A_si, Bcols_si_cmd, A_aug, B_aug, engine_eigenvalues, residuals,
    max_residual)``.
    """
    from scipy.linalg import expm, logm

    n_x, n_e = len(STATE_ORDER), len(eng_props)
    ny, nu = n_x + n_e, len(cmds)
    names = list(STATE_ORDER) + list(eng_props)

    def stack(runs_, cols):
        Y0 = np.concatenate([r[skip:-1] for r in runs_]).T
        Y1 = np.concatenate([r[skip + 1:] for r in runs_]).T
        U = np.concatenate([np.tile(c, (len(r) - skip - 1, 1)) for r, c in zip(runs_, cols)]).T
        return Y0, Y1, U

    def fail(reason, residuals=None, max_res=float("nan"), A=None, B=None):
        return reason, None, None, A, B, (), residuals or {}, max_res

    # Φ from the state flights (and the throttle flights, which excite the engine states, when
    # there are engine states); Γ of the surfaces afterwards with Φ fixed, so that an actuator's
    # own dynamics can bias B but not the modes.
    thr = [j for j, (n, _) in enumerate(cmds) if n.startswith("Thtl")] if n_e else []
    fit_runs = list(state_runs) + [input_runs[j] for j in thr]
    fit_cols = [np.zeros(nu)] * len(state_runs) + [np.eye(nu)[j] for j in thr]
    Y0, Y1, U = stack(fit_runs, fit_cols)
    scale = np.sqrt(np.mean(Y0 ** 2, axis=1))
    if np.any(scale <= 0):
        return fail("a recorded state never moved: " + ", ".join(
            names[i] for i in np.nonzero(scale <= 0)[0]))
    Z = np.vstack([Y0 / scale[:, None], U[thr]]) if thr else Y0 / scale[:, None]
    M, *_ = np.linalg.lstsq(Z.T, (Y1 / scale[:, None]).T, rcond=None)
    M = M.T
    Phi = M[:, :ny] * scale[:, None] / scale[None, :]
    Gam = np.zeros((ny, nu))
    if thr:
        Gam[:, thr] = M[:, ny:] * scale[:, None]
    for j in range(nu):
        if j in thr:
            continue
        r = input_runs[j]
        Gam[:, j] = np.mean(r[skip + 1:].T - Phi @ r[skip:-1].T, axis=1)
    # residuals over every flight, relative to the increments; every recorded state counts
    # (a poorly fitted engine state would bias the phugoid)
    Y0a, Y1a, Ua = stack(list(state_runs) + list(input_runs),
                         [np.zeros(nu)] * len(state_runs) + list(np.eye(nu)))
    inc = np.linalg.norm(Y1a - Y0a, axis=1)
    res = np.linalg.norm(Y1a - Phi @ Y0a - Gam @ Ua, axis=1) / np.where(inc > 0, inc, 1.0)
    residuals = {n: float(v) for n, v in zip(names, res)}
    max_res = float(np.max(res))
    if max_res > FIT_TOLERANCE:
        worst = names[int(np.argmax(res))]
        return fail(f"the step map is not linear in the recorded states (residual {max_res:.2g} "
                    f"in {worst}): a dynamic state is not recorded", residuals, max_res)
    z = np.linalg.eigvals(Phi)
    if np.any(np.abs(z) < 0.05) or np.any((np.abs(z.imag) < 1e-12) & (z.real < 0)):
        return fail("the step map has an eigenvalue near zero or on the negative real axis "
                    "(no continuous equivalent)", residuals, max_res)
    big = np.zeros((ny + nu, ny + nu))
    big[:ny, :ny] = Phi
    big[:ny, ny:] = Gam
    big[ny:, ny:] = np.eye(nu)
    L = logm(big)
    err = float(np.linalg.norm(expm(np.real(L)) - big) / np.linalg.norm(big))
    if not np.all(np.isfinite(L)) or err > 1e-9 or np.max(np.abs(np.imag(L))) > 1e-8:
        return fail(f"matrix logarithm inaccurate (relative error {err:.2g})", residuals, max_res)
    L = np.real(L) / dt
    A_aug, B_aug = L[:ny, :ny].copy(), L[:ny, ny:]
    A_aug[:, STATE_ORDER.index("psi")] = 0.0      # no state depends on the heading (see _model_set)

    # remove the engine modes (modal truncation: the rigid-body eigenvalues stay exact)
    lam, Vec = np.linalg.eig(A_aug)
    eng_lam = ()
    if n_e:
        W = np.linalg.inv(Vec)
        P = np.abs(Vec * W.T)
        share = P[n_x:, :].sum(axis=0) / P.sum(axis=0)
        drop = []
        for i in np.argsort(-share):
            if len(drop) >= n_e:
                break
            if i in drop:
                continue
            drop.append(int(i))
            if abs(lam[i].imag) > 1e-9:
                c = int(np.argmin(np.abs(lam - lam[i].conj()) + (np.arange(len(lam)) == i)))
                drop.append(c)
        if len(drop) != n_e:
            return fail("the engine modes could not be separated (a complex pair straddles "
                        "the rigid and engine modes)", residuals, max_res, A_aug, B_aug)
        keep = [i for i in range(ny) if i not in drop]
        Vr = Vec[:n_x, keep]
        if np.linalg.cond(Vr) > 1e8:
            return fail("the rigid-body modes are not independent once the engine states are "
                        "removed", residuals, max_res, A_aug, B_aug)
        A_x = np.real(Vr @ np.diag(lam[keep]) @ np.linalg.inv(Vr))
        B_x = np.real(Vr @ (W[keep, :] @ B_aug))
        eng_lam = tuple(complex(lam[i]) for i in drop)
    else:
        A_x, B_x = A_aug, B_aug
    A_si = _TO_SI[:, None] * A_x / _TO_SI[None, :]
    B_si = _TO_SI[:, None] * B_x
    cols = {n: B_si[:, j] for j, (n, _) in enumerate(cmds) if not n.startswith("Thtl")}
    thr_all = [j for j, (n, _) in enumerate(cmds) if n.startswith("Thtl")]
    if thr_all:
        cols["ThtlCmd"] = B_si[:, thr_all].sum(axis=1)
    return None, A_si, cols, A_aug, B_aug, eng_lam, residuals, max_res


# --------------------------------------------------------------------------- models
def _model_set(source, A_si, cols_cmd, gains, fc, name, notes) -> ModelSet:
    """The four book models from an SI A and B columns per unit command (FGLinearization names)."""
    cols = {}
    for n, jin in (("eta", "DeCmd"), ("xi", "DaCmd"), ("zeta", "DrCmd")):
        if n in gains and jin in cols_cmd:
            cols[n] = cols_cmd[jin] / gains[n].gain_rad_per_cmd
    if "ThtlCmd" in cols_cmd:
        cols["throttle"] = cols_cmd["ThtlCmd"]
    inputs = [i for i in ("eta", "throttle", "xi", "zeta") if i in cols]
    B_si = np.column_stack([cols[i] for i in inputs]) if inputs else np.zeros((len(STATE_ORDER), 0))
    iu = {"eta": "rad", "xi": "rad", "zeta": "rad", "throttle": "1"}
    order = list(STATE_ORDER)
    # no state depends on the heading in still air (Cook's A has a zero ψ column); JSBSim's
    # Jacobian holds 1e-5-size numerical residue there (its geodetic Earth), which put a heading
    # root of +3e-5 1/s ("time to double 2.2e4 s") and uncancelled near-zero zeros in the lateral
    # transfer functions (review)
    A_si = np.array(A_si, float, copy=True)
    A_si[:, order.index("psi")] = 0.0
    src = "jsbsim-flown" if source == "flown" else "jsbsim"
    label = "as flown" if source == "flown" else "FGLinearization"
    full_name = f"{name} ({label})"
    full = from_matrices(A_si, B_si, states=order, inputs=inputs, name=full_name, axes="coupled",
                         frame="body", flight_condition=fc, source=src,
                         input_units=[iu[i] for i in inputs], notes=notes)

    def sub(states, ins, sublabel, axes):
        si = [order.index(s) for s in states]
        ii = [inputs.index(i) for i in ins if i in inputs]
        return from_matrices(A_si[np.ix_(si, si)], B_si[np.ix_(si, ii)], states=states,
                             inputs=[inputs[i] for i in ii], name=f"{full_name}, {sublabel}",
                             axes=axes, frame="body", flight_condition=fc, source=src,
                             input_units=[iu[inputs[i]] for i in ii], notes=notes)

    lon = sub(["u", "w", "q", "theta"], ["eta", "throttle"], "longitudinal", "longitudinal")
    lonh = sub(["u", "w", "q", "theta", "h"], ["eta", "throttle"], "longitudinal with height",
               "longitudinal")
    lat = sub(["v", "p", "r", "phi", "psi"], ["xi", "zeta"], "lateral", "lateral")
    return ModelSet(source, full, lon, lat, lonh)


def linearise(fdm, *, calls: int = 2, as_flown: bool = True,
              window_s: float = 0.25) -> JSBSimLinearisation:
    """Linearise an already-trimmed ``jsbsim.FGFDMExec`` and reduce it to the book's models.

    Parameters
    ----------
    fdm : jsbsim.FGFDMExec
        Trimmed (e.g. ``fdm['simulation/do_simple_trim'] = 1`` or the lab's trim).
    calls : int
        Number of ``FGLinearization`` calls; the last is used (default 2: the first call in a
        process can be wrong on turbine aircraft).
    as_flown : bool
        Also make the flown linearisation (default) and use it as the truth; ``False`` gives
        FGLinearization's continuous models only (the behaviour before the flown fit).
    window_s : float
        Length of each perturbation flight of the flown fit [s].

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
    specs = [
        ("eta", "DeCmd", "fcs/elevator-cmd-norm",
         [(("fcs/elevator-pos-rad",), 1.0), (("fcs/elevator-pos-deg",), DEG_TO_RAD)],
         lambda g: g[0], "q"),
        ("xi", "DaCmd", "fcs/aileron-cmd-norm",
         [(("fcs/left-aileron-pos-rad", "fcs/right-aileron-pos-rad"), 1.0),
          (("fcs/left-aileron-pos-deg", "fcs/right-aileron-pos-deg"), DEG_TO_RAD),
          (("fcs/aileron-pos-rad",), 1.0)],
         # the pair in opposite senses (most aircraft) or the same sense (A4, F4N, f104, ...:
         # (left − right)/2 read zero there); the magnitude is what counts, the sign is the effect's
         # one side alone moving: that side, whole (lab.flight.controls.aileron_weights' rule)
         lambda g: ((g[1] if abs(g[0]) < 1e-12 else -g[0] if abs(g[1]) < 1e-12 else
                     0.5 * (g[1] - g[0]) if g[0] * g[1] < 0 else -0.5 * (g[0] + g[1])) if len(g) == 2 else -g[0]),
         "p"),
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
            from lab.errors import UnsupportedAircraftError

            raise UnsupportedAircraftError(
                f"cannot measure the {cmd} → surface gain: none of {[c[0] for c in cands]} responds on this "
                "aircraft (its surface position is not reported as an angle), so its linear model cannot be put in "
                "Cook's control units. Choose another aircraft (flightlab aircraft lists the fleet)")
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
        notes.append(f"{name}: {gain:+.4g} rad per unit {cmd} ({note})")
    cols_fglin = {n: B_si_cmd[:, u_names.index(n)] for n in ("DeCmd", "DaCmd", "DrCmd", "ThtlCmd")
                  if n in u_names}
    ixn = {n: i for i, n in enumerate(x_names)}
    V0 = x0[ixn["Vt"]] * FT_TO_M
    alpha_e = x0[ixn["Alpha"]]
    theta_e = x0[ixn["Theta"]]
    fc = dict(V0=V0, U_e=V0 * math.cos(alpha_e), W_e=V0 * math.sin(alpha_e), theta_e=theta_e,
              alpha_e=alpha_e, g=G0_M_S2, altitude_m=x0[ixn["Alt"]] * FT_TO_M)
    model_name = fdm.get_model_name()

    continuous = _model_set("continuous", A_si, cols_fglin, gains, fc, model_name,
                            [*notes, ("FGLinearization: continuous-time Jacobian (see "
                                      "lab.flight.linearise for what it leaves out)")])
    flown = fit = None
    if as_flown:
        fit, A_fl, cols_fl = _flown_fit(fdm, dt, window_s)
        if fit.ok:
            fl_notes = [
                f"as flown: JSBSim's step map at dt = {dt:.6g} s fitted over {fit.runs} "
                f"perturbation flights of {fit.window_s:.3g} s (worst one-step residual "
                f"{fit.max_residual:.2g}); engine states "
                + (", ".join(fit.states[len(STATE_ORDER):]) or "none")
                + (" — engine modes removed: " + ", ".join(f"{complex(l):.4g}" for l in
                                                            fit.engine_eigenvalues)
                   if fit.engine_eigenvalues else "")]
            for name, jin, rate in (("eta", "DeCmd", "q"), ("xi", "DaCmd", "p"),
                                    ("zeta", "DrCmd", "r")):
                if name in gains and jin in cols_fl and jin in cols_fglin:
                    a, b = cols_fl[jin][idx[rate]], cols_fglin[jin][idx[rate]]
                    if np.sign(a) != np.sign(b):
                        fl_notes.append(f"{name}: the flown control effect has the opposite sign "
                                        f"to FGLinearization's ({a:.3g} against {b:.3g})")
            flown = _model_set("flown", A_fl, cols_fl, gains, fc, model_name,
                               notes + fl_notes)
            notes += fl_notes
        else:
            notes.append(f"as flown: fit rejected ({fit.reason}); the truth is FGLinearization's "
                         "continuous model")
    source = "flown" if flown is not None else "continuous"
    primary = flown if flown is not None else continuous
    out = JSBSimLinearisation(A=A_all, B=B_all, state_names=x_names,
                              state_units=tuple(lin.x_units), input_names=u_names,
                              input_units=tuple(lin.u_units), x0=x0, u0=u0, full=primary.full,
                              longitudinal=primary.longitudinal, lateral=primary.lateral,
                              longitudinal_with_height=primary.longitudinal_with_height,
                              gains=gains, call_change=change, first_call_eigenvalues=e_first,
                              dt_s=dt, notes=tuple(notes), truth_source=source, flown=flown,
                              continuous=continuous, flown_fit=fit)
    if flown is not None:
        diffs = []
        for row in out.mode_comparison():
            if "rel_diff_wn" in row:
                diffs.append(f"{row['mode']} ω_n {row['flown_wn']:.4g} vs {row['continuous_wn']:.4g}"
                             f" ({100 * row['rel_diff_wn']:+.1f} %), ζ {row['flown_zeta']:.3g} vs "
                             f"{row['continuous_zeta']:.3g} ({100 * row['rel_diff_zeta']:+.1f} %)")
            else:
                diffs.append(f"{row['mode']} λ {row['flown_eigenvalue']:.4g} vs "
                             f"{row['continuous_eigenvalue']:.4g} "
                             f"({100 * row['rel_diff_eigenvalue']:+.1f} %)")
        object.__setattr__(out, "notes", out.notes + (
            "as flown vs FGLinearization (continuous): " + "; ".join(diffs),))
    return out
