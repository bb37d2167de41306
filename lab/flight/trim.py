"""Flight condition and trim: the lab's own trim solver over JSBSim's computed accelerations.

JSBSim's ``FGTrim`` offers no custom trim axes from Python and says little when it fails. The lab
therefore trims itself: it sets the initial-condition properties, the controls and the throttle,
calls ``run_ic()`` and the engines' steady state, reads the six body-axis accelerations and drives
them to zero with :func:`scipy.optimize.least_squares` (recipe in ``jsbsim-notes.md``, "A trim of
our own works"). Every trim reports its residuals; a failure raises :class:`~lab.errors.TrimError`
with the condition and the likely reason, and leaves the simulator usable.

Trim modes
----------
``"level"``
    Steady straight flight at the given flight-path angle (level or climb); throttle free.
``"throttle_fixed"``
    Throttle held where it is given; the flight path is free (elevator sets the speed). This is the
    re-trim of the static-stability tests (Cook §3.3).
``"pullup"``
    Symmetric steady pull-up through the horizontal at load factor n: q = g(n − 1)/V (JSBSim mode 3).
``"turn"``
    Level coordinated steady turn at load factor n: tan φ = √(n² − 1), turn rate g tan φ / V
    (JSBSim mode 5; Cook Ex 2.3 for the body rates); to the right (φ > 0) unless
    ``turn_direction="left"``.

Units: SI and radians; JSBSim's imperial properties are converted here.
"""
from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field, asdict

import numpy as np
from scipy.optimize import least_squares

from .. import units as U
from ..errors import FlightConditionError, TrimError
from .aircraft import Aircraft

__all__ = ["FlightCondition", "TrimResult", "trim", "TRIM_MODES", "start_engines", "read_state"]

TRIM_MODES = ("level", "throttle_fixed", "pullup", "turn")
_G = U.G0_M_S2


@dataclass(frozen=True)
class FlightCondition:
    """Where and how fast: altitude, one speed, flight path, configuration.

    Parameters
    ----------
    altitude_m : float
        Height above sea level [m].
    V_cas_m_s, V_eas_m_s, V_tas_m_s, mach : float, optional
        Exactly one airspeed: calibrated, equivalent, true [m/s] or Mach number [-].
    gamma_rad : float
        Flight-path angle [rad] (level/climb trims; the initial guess for throttle-fixed).
    flaps : float
        Flap command, 0 (up) to 1 (full) [-].
    gear_down : bool
    psi_rad : float
        Heading [rad].
    """

    altitude_m: float
    V_cas_m_s: float | None = None
    V_eas_m_s: float | None = None
    V_tas_m_s: float | None = None
    mach: float | None = None
    gamma_rad: float = 0.0
    flaps: float = 0.0
    gear_down: bool = False
    psi_rad: float = 0.0

    def __post_init__(self):
        speeds = {k: v for k, v in (("V_cas_m_s", self.V_cas_m_s), ("V_eas_m_s", self.V_eas_m_s),
                                    ("V_tas_m_s", self.V_tas_m_s), ("mach", self.mach)) if v is not None}
        if len(speeds) != 1:
            raise FlightConditionError(
                f"give exactly one airspeed (V_cas_m_s, V_eas_m_s, V_tas_m_s or mach); got {sorted(speeds) or 'none'}")
        (k, v), = speeds.items()
        # in the units asked as well as SI (review: "--speed-kcas -100" read "got -51.44444444444445")
        if not (math.isfinite(v) and v > 0):
            asked = f"{v!r}" if k == "mach" else f"{v:.6g} m/s ({v / 0.514444:.6g} kt)"
            raise FlightConditionError(f"airspeed {k} must be a positive number, got {asked}")
        if not (-500.0 <= self.altitude_m <= 30000.0):
            raise FlightConditionError(f"altitude {self.altitude_m:.0f} m ({self.altitude_m / 0.3048:.0f} ft) is outside "
                                       "-500..30000 m (-1640..98425 ft)")
        if not (-0.6 < self.gamma_rad < 0.6):
            raise FlightConditionError(f"flight-path angle {self.gamma_rad:.3f} rad ({math.degrees(self.gamma_rad):.1f} deg) "
                                       "is outside ±0.6 rad (±34.4 deg)")
        if not (0.0 <= self.flaps <= 1.0):
            raise FlightConditionError(f"flaps must be a fraction 0..1 of full flap, got {self.flaps}")

    def speed(self) -> tuple[str, float]:
        """(name, value) of the airspeed that was given."""
        for k in ("V_cas_m_s", "V_eas_m_s", "V_tas_m_s", "mach"):
            v = getattr(self, k)
            if v is not None:
                return k, v
        raise AssertionError

    def describe(self) -> str:
        k, v = self.speed()
        sp = f"Mach {v:.3f}" if k == "mach" else f"{v * U.M_S_TO_KT:.1f} K{k[2:5].upper()}"
        return f"{self.altitude_m * U.M_TO_FT:.0f} ft, {sp}, gamma {math.degrees(self.gamma_rad):.1f} deg"

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class TrimResult:
    """A trimmed flight condition: state, controls, lift coefficient and residuals [SI].

    ``CL`` is 2nW/(ρV²S) with the aircraft weight W, the trim load factor n, air density ρ, true
    airspeed V and wing area S (Cook §3.3).
    """

    aircraft: str
    mode: str
    condition: FlightCondition
    state: dict
    controls: dict
    CL: float
    load_factor: float
    weight_N: float
    cg_h: float
    residuals: dict
    evaluations: int
    solve_time_s: float
    unknowns: dict = field(default_factory=dict)
    request: dict = field(default_factory=dict)  # the trim() keyword arguments, to trim again

    @property
    def max_residual(self) -> float:
        return max(abs(v) for v in self.residuals.values())

    def to_dict(self) -> dict:
        """Flat JSON-able dict (the ``flightlab trim --json`` object)."""
        s, c = self.state, self.controls
        return {
            "aircraft": self.aircraft, "mode": self.mode, "cg_h": self.cg_h, "weight_N": self.weight_N,
            "altitude_m": s["h_m"], "V_tas_m_s": s["V_tas_m_s"], "V_cas_m_s": s["V_cas_m_s"],
            "V_eas_m_s": s["V_eas_m_s"], "mach": s["mach"], "rho_kg_m3": s["rho_kg_m3"],
            "qbar_Pa": s["qbar_Pa"], "CL": self.CL, "load_factor": self.load_factor,
            "alpha_rad": s["alpha_rad"], "beta_rad": s["beta_rad"], "theta_rad": s["theta_rad"],
            "phi_rad": s["phi_rad"], "gamma_rad": s["gamma_rad"],
            "p_rad_s": s["p_rad_s"], "q_rad_s": s["q_rad_s"], "r_rad_s": s["r_rad_s"],
            "elevator_rad": c["elevator_rad"], "aileron_rad": c["aileron_rad"], "rudder_rad": c["rudder_rad"],
            "throttle": c["throttle"], "elevator_cmd_norm": c["elevator_cmd_norm"],
            "aileron_cmd_norm": c["aileron_cmd_norm"], "rudder_cmd_norm": c["rudder_cmd_norm"],
            "stick_force_N": c.get("stick_force_N"), "tab_rad": c.get("tab_rad"),
            "hinge_moment_coefficient": c.get("hinge_moment_coefficient"),
            "elevator_mode": c.get("elevator_mode"),
            "residuals": self.residuals, "max_residual": self.max_residual,
            "evaluations": self.evaluations, "solve_time_s": self.solve_time_s,
            "condition": self.condition.to_dict(),
        }


# --------------------------------------------------------------------------- engines
def start_engines(ac: Aircraft, throttle: float) -> None:
    """Start every engine the right way for its type and set all throttles [0..1].

    Pistons: mixture rich, magnetos both, starter; turbines: cutoff off, starter; then JSBSim's
    ``propulsion/set-running = -1`` runs them all (``jsbsim-notes.md``).
    """
    f = ac.fdm
    n = ac.engine_count
    for i in range(n):
        f[f"fcs/throttle-cmd-norm[{i}]"] = throttle
        if ac.has(f"fcs/mixture-cmd-norm[{i}]") or i == 0 and ac.has("fcs/mixture-cmd-norm"):
            f[f"fcs/mixture-cmd-norm[{i}]"] = 1.0
    types = set(ac.engine_types)
    if "piston" in types:
        f["propulsion/magneto_cmd"] = 3
    if ac.has("propulsion/starter_cmd"):
        f["propulsion/starter_cmd"] = 1
    if ac.has("propulsion/cutoff_cmd"):
        f["propulsion/cutoff_cmd"] = 0
    f["propulsion/set-running"] = -1


def _set_throttle(ac: Aircraft, throttle: float) -> None:
    for i in range(ac.engine_count):
        ac.fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle


def _total_thrust_N(ac: Aircraft) -> float:
    return sum(ac.fdm[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(ac.engine_count)) * U.LBF_TO_N


# --------------------------------------------------------------------------- state read-out
def read_state(ac: Aircraft) -> dict:
    """The current aircraft state in SI (the one place trim reads JSBSim's imperial state)."""
    f = ac.fdm
    return {
        "h_m": f["position/h-sl-ft"] * U.FT_TO_M,
        "V_tas_m_s": f["velocities/vt-fps"] * U.FT_TO_M,
        "V_cas_m_s": f["velocities/vc-kts"] * U.KT_TO_M_S,
        "V_eas_m_s": f["velocities/ve-kts"] * U.KT_TO_M_S,
        "mach": f["velocities/mach"],
        "rho_kg_m3": f["atmosphere/rho-slugs_ft3"] * U.SLUG_FT3_TO_KG_M3,
        "qbar_Pa": f["aero/qbar-psf"] * U.PSF_TO_PA,
        "alpha_rad": f["aero/alpha-rad"], "beta_rad": f["aero/beta-rad"],
        "theta_rad": f["attitude/theta-rad"], "phi_rad": f["attitude/phi-rad"], "psi_rad": f["attitude/psi-rad"],
        "gamma_rad": f["flight-path/gamma-rad"],
        "p_rad_s": f["velocities/p-rad_sec"], "q_rad_s": f["velocities/q-rad_sec"], "r_rad_s": f["velocities/r-rad_sec"],
        "u_m_s": f["velocities/u-aero-fps"] * U.FT_TO_M, "v_m_s": f["velocities/v-aero-fps"] * U.FT_TO_M,
        "w_m_s": f["velocities/w-aero-fps"] * U.FT_TO_M,
        "thrust_N": _total_thrust_N(ac),
    }


def _accelerations(ac: Aircraft) -> np.ndarray:
    f = ac.fdm
    return np.array([
        f["accelerations/udot-ft_sec2"] * U.FT_TO_M, f["accelerations/vdot-ft_sec2"] * U.FT_TO_M,
        f["accelerations/wdot-ft_sec2"] * U.FT_TO_M, f["accelerations/pdot-rad_sec2"],
        f["accelerations/qdot-rad_sec2"], f["accelerations/rdot-rad_sec2"],
    ])


_RESIDUAL_NAMES = ("udot_m_s2", "vdot_m_s2", "wdot_m_s2", "pdot_rad_s2", "qdot_rad_s2", "rdot_rad_s2")
# rotational accelerations weighted x10 against the translational ones (jsbsim-notes.md)
_RESIDUAL_WEIGHTS = np.array([1.0, 1.0, 1.0, 10.0, 10.0, 10.0])
_STICK_FORCE_WEIGHT = 0.1  # 10 N of stick force counts like 1 m/s^2


# --------------------------------------------------------------------------- the solver
@dataclass
class _Unknown:
    name: str
    lo: float
    hi: float
    guess: float


# Absolute Jacobian steps: scipy's relative ``diff_step`` collapses for unknowns near zero
# (β, aileron, rudder), and steps much smaller than these drown in the engine model's iteration noise.
_STEPS = {"alpha_rad": 1e-3, "beta_rad": 1e-3, "phi_rad": 1e-3, "elevator_cmd_norm": 5e-3, "aileron_cmd_norm": 5e-3,
          "rudder_cmd_norm": 5e-3, "throttle": 5e-3, "gamma_rad": 1e-3, "tab_rad": 1e-3}


class _Problem:
    """Maps the unknown vector to JSBSim initial conditions and controls, and back to residuals."""

    def __init__(self, ac: Aircraft, cond: FlightCondition, mode: str, throttle: float | None,
                 load_factor: float, tab: float | str | None, elevator: str, turn_sign: float = 1.0,
                 sideslip_rad: float = 0.0):
        self.ac, self.cond, self.mode = ac, cond, mode
        self.sideslip_rad = float(sideslip_rad)   # straight flight held at this sideslip (a steady-heading sideslip)
        self.n = load_factor
        self.turn_sign = turn_sign
        self.throttle = throttle
        # A free (floating) elevator trims where its hinge moment is zero: the same equilibrium as the
        # stick-held elevator with zero stick force, with the tab as the trim control. The lab solves
        # it that way (the model's float lag would otherwise advance one step per run_ic) and then
        # releases the elevator (see trim()).
        if elevator == "free":
            if not (ac.has_tab and ac.has_stick_force):
                raise FlightConditionError(f"{ac.name} has no trim tab and stick force: it cannot trim elevator-free")
            if tab not in (None, "hands_off"):
                raise FlightConditionError("an elevator-free trim sets the tab itself: do not also fix --tab-rad")
            tab = "hands_off"
        self.evaluations = 0
        self._last: tuple[np.ndarray, np.ndarray, float | None] | None = None  # (x, accelerations, stick force)
        self.has_pitch_trim = ac.has("fcs/pitch-trim-cmd-norm")
        unk = [_Unknown("alpha_rad", math.radians(-15), math.radians(30), 0.05),
               # straight flight is trimmed symmetric (beta = 0, Cook's steady reference flight, as
               # JSBSim's own full trim does) with a small bank balancing any propeller torque and
               # side force; a turn has its bank set by n and trims the sideslip instead.
               # (FGLinearization of the c172p also never returns from a sideslipping trim.)
               (_Unknown("beta_rad", -0.35, 0.35, 0.0) if mode == "turn" else
                _Unknown("phi_rad", -0.35, 0.35, 0.0)),
               _Unknown("elevator_cmd_norm", -1.0, 1.0, 0.0),
               _Unknown("aileron_cmd_norm", -1.0, 1.0, 0.0), _Unknown("rudder_cmd_norm", -1.0, 1.0, 0.0)]
        if mode == "throttle_fixed":
            unk.append(_Unknown("gamma_rad", -0.5, 0.5, cond.gamma_rad))
        else:
            unk.append(_Unknown("throttle", 0.0, 1.0, 0.6 if throttle is None else throttle))
        self.hands_off = tab == "hands_off"
        if self.hands_off:
            if not ac.has_stick_force:
                raise FlightConditionError(f"{ac.name} models no stick force: a hands-off (zero-force) trim needs one")
            unk.append(_Unknown("tab_rad", -0.5, 0.5, 0.0))
        self.unknowns = unk
        self.names = [u.name for u in unk]
        self.steps = np.array([_STEPS[n] for n in self.names])
        self.lo = np.array([u.lo for u in unk])
        self.hi = np.array([u.hi for u in unk])
        self.fixed_tab = tab if isinstance(tab, (int, float)) and not isinstance(tab, bool) else None
        if self.fixed_tab is not None and not ac.has_tab:
            raise FlightConditionError(f"{ac.name} has no trim tab (fcs/tab-cmd-rad): --tab-rad does not apply")

    # -- mapping
    def apply(self, x: np.ndarray) -> None:
        """Put the simulator at ``x``: initial conditions, controls, engines in steady state."""
        self._last = None
        ac, f, c = self.ac, self.ac.fdm, self.cond
        v = dict(zip(self.names, x))
        f["ic/h-sl-ft"] = c.altitude_m * U.M_TO_FT
        k, val = c.speed()
        if k == "V_cas_m_s":
            f["ic/vc-kts"] = val * U.M_S_TO_KT
        elif k == "V_eas_m_s":
            f["ic/ve-kts"] = val * U.M_S_TO_KT
        elif k == "V_tas_m_s":
            f["ic/vt-kts"] = val * U.M_S_TO_KT
        else:
            f["ic/mach"] = val
        gamma = v.get("gamma_rad", c.gamma_rad if self.mode in ("level", "throttle_fixed") else 0.0)
        alpha, beta = v["alpha_rad"], v.get("beta_rad", self.sideslip_rad)
        phi = self.turn_sign * math.acos(1.0 / self.n) if self.mode == "turn" else v["phi_rad"]
        p = q = r = 0.0
        f["ic/psi-true-rad"] = c.psi_rad
        f["ic/alpha-rad"] = alpha
        f["ic/beta-rad"] = beta
        f["ic/phi-rad"] = phi
        f["ic/gamma-rad"] = gamma
        V = f["ic/vt-fps"] * U.FT_TO_M
        if self.mode == "pullup":
            q = _G * (self.n - 1.0) / V
        elif self.mode == "turn":
            # level turn: theta from gamma = 0 (wind to body), then Cook Ex 2.3 body rates
            th = math.atan2(math.sin(beta) * math.sin(phi) + math.sin(alpha) * math.cos(beta) * math.cos(phi),
                            math.cos(alpha) * math.cos(beta))
            psidot = _G * math.tan(phi) / V
            p, q, r = -psidot * math.sin(th), psidot * math.sin(phi) * math.cos(th), psidot * math.cos(phi) * math.cos(th)
        f["ic/p-rad_sec"] = p
        f["ic/q-rad_sec"] = q
        f["ic/r-rad_sec"] = r
        if "elevator_cmd_norm" in v:
            if self.has_pitch_trim:
                f["fcs/pitch-trim-cmd-norm"] = v["elevator_cmd_norm"]
                f["fcs/elevator-cmd-norm"] = 0.0
            else:
                f["fcs/elevator-cmd-norm"] = v["elevator_cmd_norm"]
        f["fcs/aileron-cmd-norm"] = v["aileron_cmd_norm"]
        f["fcs/rudder-cmd-norm"] = v["rudder_cmd_norm"]
        if ac.has_tab:
            if "tab_rad" in v:
                f["fcs/tab-cmd-rad"] = v["tab_rad"]
            elif self.fixed_tab is not None:
                f["fcs/tab-cmd-rad"] = self.fixed_tab
        _set_throttle(ac, v.get("throttle", self.throttle))
        f.run_ic()
        f.get_propulsion().get_steady_state()
        # the accelerations of that run_ic used the engines' previous state: evaluate them again
        # with the steady-state thrust (else every evaluation lags the throttle by one)
        f.run_ic()

    def _evaluate(self, x: np.ndarray) -> tuple[np.ndarray, float | None]:
        """Body accelerations [SI] and stick force [N] at ``x``; the last point is remembered, since
        the solver asks for the point a Jacobian is taken at twice (once as ``fun``, once in ``jac``)."""
        if self._last is not None and np.array_equal(self._last[0], x):
            return self._last[1], self._last[2]
        self.evaluations += 1
        self.apply(x)
        acc = _accelerations(self.ac)
        force = float(self.ac.fdm["fcs/stick-force-N"]) if self.hands_off else None
        self._last = (x.copy(), acc, force)
        return acc, force

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Weighted residual vector (see ``_RESIDUAL_WEIGHTS``, ``_STICK_FORCE_WEIGHT``)."""
        acc, force = self._evaluate(x)
        r = acc * _RESIDUAL_WEIGHTS
        if force is not None:
            r = np.append(r, force * _STICK_FORCE_WEIGHT)
        if not np.all(np.isfinite(r)):
            return np.full(r.shape, 1e3)
        return r

    def jacobian(self, x: np.ndarray, sub: list[int] | None = None, rows=None) -> np.ndarray:
        """Forward-difference Jacobian with absolute steps (stepping inward at an upper bound)."""
        idx = range(len(x)) if sub is None else sub
        r0 = self.residual(x)
        cols = []
        for i in idx:
            h = self.steps[i] if x[i] + self.steps[i] <= self.hi[i] else -self.steps[i]
            xx = x.copy()
            xx[i] += h
            cols.append((self.residual(xx) - r0) / h)
        J = np.column_stack(cols)
        return J if rows is None else J[rows]

    def solve(self, x0: np.ndarray, sub: list[int] | None = None, rows=None, max_nfev: int = 200):
        """least_squares over the unknowns ``sub`` (all by default), the others held at ``x0``."""
        sub = list(range(len(x0))) if sub is None else sub
        base = x0.copy()

        def fun(z):
            x = base.copy()
            x[sub] = z
            r = self.residual(x)
            return r if rows is None else r[rows]

        def jac(z):
            x = base.copy()
            x[sub] = z
            return self.jacobian(x, sub, rows)

        lo, hi = self.lo[sub], self.hi[sub]
        s = least_squares(fun, np.clip(x0[sub], lo, hi), jac=jac, bounds=(lo, hi), x_scale="jac",
                          xtol=1e-12, ftol=1e-14, gtol=1e-14, max_nfev=max_nfev)
        x = base.copy()
        x[sub] = s.x
        return x, s

    def residual_dict(self, x: np.ndarray) -> dict:
        """Unweighted residuals by name [m/s², rad/s², N]."""
        acc, force = self._evaluate(x)
        out = dict(zip(_RESIDUAL_NAMES, map(float, acc)))
        if force is not None:
            out["stick_force_N"] = force
        return out


def _lift_coefficient(ac: Aircraft) -> float:
    """Aerodynamic C_L from JSBSim's wind-axis force (positive lift in 1.3.3) [-]."""
    f = ac.fdm
    qS = f["aero/qbar-psf"] * f["metrics/Sw-sqft"]
    return f["forces/fwz-aero-lbs"] / qS if qS > 0 else float("nan")


def _cl_max(prob: _Problem, x: np.ndarray) -> tuple[float, float]:
    """Frozen-state C_L max and its α over an α sweep at the trim's other unknowns."""
    i = prob.names.index("alpha_rad")
    best = (-math.inf, 0.0)
    for a in np.radians(np.arange(-2.0, 30.1, 1.0)):
        xx = x.copy()
        xx[i] = a
        prob.apply(xx)
        cl = _lift_coefficient(prob.ac)
        if cl > best[0]:
            best = (cl, float(a))
    return best


def _diagnose(prob: _Problem, x: np.ndarray, CL_req: float) -> str:
    """The likely reason a trim failed, in words."""
    ac = prob.ac
    reasons = []
    v = dict(zip(prob.names, x))
    # engines: not running, or running but out of thrust (e.g. a fixed-pitch propeller windmilling)
    # (electric engines report set-running = 0 even when turning: only fuel-burning engines are checked)
    not_running = [i for i in range(ac.engine_count)
                   if i < len(ac.engine_types) and ac.engine_types[i] in ("piston", "turbine", "turboprop")
                   and ac.has(f"propulsion/engine[{i}]/set-running") and ac.fdm[f"propulsion/engine[{i}]/set-running"] < 0.5]
    if not_running:
        reasons.append(f"engine(s) {not_running} not running: start them (the lab starts every engine "
                       "before trimming; a model that will not start cannot trim with power)")
    elif "throttle" in prob.names:
        xx = x.copy()
        xx[prob.names.index("throttle")] = 1.0
        prob.apply(xx)
        if _total_thrust_N(ac) <= 1.0:
            if ac.engine_count == 0:
                reasons.append("the aircraft has no engine: level or climbing flight needs thrust; trim a glide "
                               "(a negative flight-path angle) or a throttle-fixed descent instead")
            elif any(t in ("piston", "turboprop", "electric") for t in ac.engine_types):
                reasons.append("beyond power available: at full throttle the engines give no thrust at this speed "
                               "(a fixed-pitch propeller windmills); fly slower")
            else:
                reasons.append("beyond power available: at full throttle the engines give no thrust at this "
                               f"speed and altitude (engine types: {', '.join(sorted(set(ac.engine_types))) or '?'})")
    clmax, a_max = _cl_max(prob, x)
    if CL_req > clmax:
        reasons.append(f"below stall speed: the trim needs C_L = {CL_req:.2f} but the aircraft gives at most "
                       f"{clmax:.2f} (at alpha {math.degrees(a_max):.0f} deg); fly faster or lighter")
    elif v["alpha_rad"] > a_max:
        reasons.append(f"the solver went past the stall (alpha {math.degrees(v['alpha_rad']):.1f} deg beyond the "
                       f"C_L max at {math.degrees(a_max):.0f} deg): likely below or near stall speed")
    if "throttle" in v and v["throttle"] >= 0.999 and not any("beyond power" in r for r in reasons):
        reasons.append("beyond power available: full throttle cannot balance the drag at this speed, altitude "
                       "and flight path")
    if "gamma_rad" in v and abs(v["gamma_rad"]) >= 0.499:
        reasons.append("the fixed throttle cannot hold this speed within ±0.5 rad of flight path")
    for u in prob.unknowns:
        if u.name.endswith("cmd_norm") and abs(v[u.name]) >= 0.999:
            reasons.append(f"{u.name.replace('_cmd_norm', '')} saturated at {v[u.name]:+.2f}: the control cannot "
                           "trim this condition/cg")
    known = ac.fleet_entry
    if known.get("trims") is False and known.get("note"):
        # the lab's fleet list knows this model (`flightlab aircraft` flags it)
        reasons.append(f"the lab's fleet list says {ac.name} {known['note']}")
    if not reasons:
        reasons.append("no single cause found; the residuals above say which axis would not balance")
    return "; ".join(reasons)


def trim(ac: Aircraft, condition: FlightCondition, *, mode: str = "level", throttle: float | None = None,
         load_factor: float = 1.0, tab: float | str | None = None, elevator: str = "fixed",
         tolerance: float = 1e-3, max_evaluations: int = 400, turn_direction: str = "right",
         sideslip_rad: float = 0.0, guess: dict | None = None) -> TrimResult:
    """Trim ``ac`` at ``condition`` and leave the simulator in that trimmed state.

    Parameters
    ----------
    ac : Aircraft
    condition : FlightCondition
    mode : {"level", "throttle_fixed", "pullup", "turn"}
    throttle : float, optional
        Throttle [0..1]: required for ``"throttle_fixed"``; the initial guess otherwise.
    load_factor : float
        Target n [-] for ``"pullup"`` and ``"turn"`` (> 1); must be 1 otherwise.
    tab : float or "hands_off" or None
        Trim-tab angle [rad] to hold, or ``"hands_off"`` to trim it for zero stick force (models with
        a tab and stick force only).
    elevator : {"fixed", "free"}
        Stick held, or released with the elevator floating (then the tab trims).
    turn_direction : {"right", "left"}
        ``"turn"`` only: bank to the right (φ > 0, the default) or the left.
    sideslip_rad : float
        ``"level"`` and ``"throttle_fixed"``: hold straight flight at this sideslip β [rad] (a
        steady-heading sideslip: aileron, rudder and bank trimmed to it; 0, the symmetric trim, by
        default).
    guess : dict, optional
        A starting point for the solver by unknown name (``TrimResult.unknowns`` of a neighbouring
        trim, e.g. the last sideslip of a series), tried before the default starts.
    tolerance : float
        Largest accepted residual: body accelerations [m/s²]; rotational ones [rad/s²] weighted x10
        (so 1e-4 rad/s²); stick force [N] x0.1.

    Returns
    -------
    TrimResult

    Raises
    ------
    TrimError
        With the condition, the residuals and the likely reason (below stall, beyond power available,
        engine not running, control saturated). The simulator stays usable.
    FlightConditionError
        For an ill-posed request (unknown mode, missing throttle, n < 1...).
    """
    if mode not in TRIM_MODES:
        raise FlightConditionError(f"unknown trim mode {mode!r}; choose one of {', '.join(TRIM_MODES)}")
    if elevator not in ("fixed", "free"):
        raise FlightConditionError(f"elevator must be 'fixed' or 'free', got {elevator!r}")
    if mode == "throttle_fixed":
        if throttle is None or not (0.0 <= throttle <= 1.0):
            raise FlightConditionError("a throttle-fixed trim needs throttle in 0..1 (e.g. --throttle-fixed 0.6)")
    elif throttle is not None and not (0.0 <= throttle <= 1.0):
        raise FlightConditionError(f"throttle must be in 0..1, got {throttle}")
    if turn_direction not in ("right", "left"):
        raise FlightConditionError(f"turn_direction must be 'right' or 'left', got {turn_direction!r}")
    if mode in ("pullup", "turn"):
        if not load_factor > 1.0:
            raise FlightConditionError(f"a {mode} needs a load factor n > 1, got {load_factor}")
    elif load_factor != 1.0:
        raise FlightConditionError(f"load factor {load_factor} applies only to 'pullup' and 'turn' trims")
    if not (isinstance(sideslip_rad, (int, float)) and math.isfinite(sideslip_rad) and abs(sideslip_rad) <= 0.35):
        raise FlightConditionError(f"sideslip {sideslip_rad!r} rad: give a finite angle within ±0.35 rad (20 deg)")
    if sideslip_rad and mode not in ("level", "throttle_fixed"):
        raise FlightConditionError(f"a sideslip is trimmed in straight flight ('level' or 'throttle_fixed'), not in a {mode}")
    if ac.has("fcs/elevator-free"):
        ac.fdm["fcs/elevator-free"] = 0.0  # solved stick-held; released after convergence if free
    elif elevator == "free":
        raise FlightConditionError(f"{ac.name} has no free-elevator mode (fcs/elevator-free)")

    t0 = time.perf_counter()
    f = ac.fdm
    _check_numeric_state(ac)
    f["fcs/flap-cmd-norm"] = condition.flaps
    if ac.retractable_gear:  # a fixed gear (c172p, pa28) stays down: its drag is part of the aircraft
        gear = 1.0 if condition.gear_down else 0.0
        for prop in ("gear/gear-cmd-norm", "gear/gear-pos-norm"):
            if ac.has(prop):
                f[prop] = gear
    if ac.has("fcs/flap-pos-norm"):
        f["fcs/flap-pos-norm"] = condition.flaps
    prob = _Problem(ac, condition, mode, throttle, load_factor, tab, elevator,
                    turn_sign=-1.0 if turn_direction == "left" else 1.0, sideslip_rad=sideslip_rad)
    start_engines(ac, throttle if throttle is not None else 0.6)
    f.set_trim_status(True)
    try:
        W = ac.mass_properties().weight_N
        prob.apply(np.array([u.guess for u in prob.unknowns]))
        limit = ac.max_mach
        if limit is not None and f["ic/mach"] > limit[0]:
            # a model flown past its data trims to numbers that mean nothing (review: the lab's
            # Jetstream "trimmed" at Mach 47)
            _recover(ac)
            raise FlightConditionError(
                f"{condition.describe()} is Mach {f['ic/mach']:.3f}, beyond {ac.name}'s modelled envelope "
                f"(Mach {limit[0]:g}: {limit[1]}); fly slower")
        rho = f["atmosphere/rho-slugs_ft3"] * U.SLUG_FT3_TO_KG_M3
        V = f["ic/vt-fps"] * U.FT_TO_M
        CL_req = 2.0 * load_factor * W / (rho * V**2 * ac.geometry.S_m2)
        x0 = np.array([u.guess for u in prob.unknowns])
        x0[0] = min(max(CL_req / 5.0, -0.05), 0.25)  # alpha guess from a typical lift slope of 5 /rad
        warm = None
        if guess:
            warm = x0.copy()
            for k, v in guess.items():
                if k in prob.names and v is not None and math.isfinite(v):
                    i = prob.names.index(k)
                    warm[i] = min(max(float(v), prob.lo[i]), prob.hi[i])
        best = None
        starts = _starts(prob, x0) if warm is None else itertools.chain([warm], _starts(prob, x0))
        for x_start in starts:
            x_try, s = prob.solve(x_start, max_nfev=max_evaluations // 4)
            if best is None or s.cost < best[1].cost:
                best = (x_try, s)
            if np.max(np.abs(s.fun)) < tolerance:
                break
        x = best[0]
        ok = np.max(np.abs(prob.residual(x))) < tolerance
        res = prob.residual_dict(x)
        if ok:
            # reject a solution on the back of the lift curve
            a_i = prob.names.index("alpha_rad")
            xp, xm = x.copy(), x.copy()
            xp[a_i] += math.radians(0.5)
            xm[a_i] -= math.radians(0.5)
            prob.apply(xp)
            clp = _lift_coefficient(ac)
            prob.apply(xm)
            clm = _lift_coefficient(ac)
            if clp <= clm:
                ok = False
        if not ok:
            reason = _diagnose(prob, x, CL_req)
            worst = max(res, key=lambda k: abs(res[k]))
            _recover(ac)
            raise TrimError(
                f"trim failed for {ac.name} at {condition.describe()} (mode {mode}"
                f"{', throttle %.3f' % throttle if mode == 'throttle_fixed' else ''}"
                f"{', n %.2f' % load_factor if load_factor != 1 else ''}"
                f"{', sideslip %.1f deg' % math.degrees(sideslip_rad) if sideslip_rad else ''}): "
                f"largest residual {worst} = {res[worst]:.3g} after {prob.evaluations} evaluations. "
                f"Likely reason: {reason}.",
                condition=condition, residuals=res, reason=reason)
        prob.apply(x)
        if elevator == "free":
            # release the stick: the elevator floats at the angle it holds (C_H = 0); let the model's
            # float lag settle from there and check the residuals again
            f["fcs/elevator-free"] = 1.0
            for _ in range(3):
                f.run_ic()
            res = dict(zip(_RESIDUAL_NAMES, map(float, _accelerations(ac))))
            res["stick_force_N"] = float(f["fcs/stick-force-N"])
            if max(abs(v) for k, v in res.items() if k != "stick_force_N") > 10 * tolerance:
                raise TrimError(f"trim failed for {ac.name} at {condition.describe()}: the elevator released at "
                                f"its zero-hinge-moment angle does not stay balanced (residuals {res})",
                                condition=condition, residuals=res, reason="free-elevator model inconsistent")
        state = read_state(ac)
    finally:
        f.set_trim_status(False)
    controls = read_controls(ac)
    if prob.fixed_tab is not None and controls.get("tab_rad") is not None and \
            abs(controls["tab_rad"] - prob.fixed_tab) > 1e-4:
        # the model's tab stops short of the angle asked (review: --tab-rad 5 was flown at its 15 deg stop
        # without a word, and the trim's stick force was that of another tab)
        raise FlightConditionError(
            f"tab {prob.fixed_tab:.4g} rad ({math.degrees(prob.fixed_tab):.1f} deg) is beyond {ac.name}'s tab "
            f"travel: it stops at {controls['tab_rad']:.4g} rad ({math.degrees(controls['tab_rad']):.1f} deg); "
            "give a tab angle inside its travel (in radians)")
    mp = ac.mass_properties()
    CL = 2.0 * load_factor * mp.weight_N / (state["rho_kg_m3"] * state["V_tas_m_s"]**2 * ac.geometry.S_m2)
    return TrimResult(
        aircraft=ac.name, mode=mode, condition=condition, state=state, controls=controls, CL=CL,
        load_factor=load_factor, weight_N=mp.weight_N, cg_h=mp.cg_h, residuals=res,
        evaluations=prob.evaluations, solve_time_s=time.perf_counter() - t0,
        unknowns=dict(zip(prob.names, map(float, x))),
        request=dict(mode=mode, throttle=throttle, load_factor=load_factor, tab=tab, elevator=elevator,
                     tolerance=tolerance, max_evaluations=max_evaluations,
                     **({"turn_direction": turn_direction} if mode == "turn" else {}),
                     **({"sideslip_rad": float(sideslip_rad)} if sideslip_rad else {})),
    )


def _starts(prob: _Problem, x0: np.ndarray):
    """Starting points: a longitudinal-only solve from the C_L-based guess, then variants of it."""
    lon = [i for i, n in enumerate(prob.names) if n in ("alpha_rad", "elevator_cmd_norm", "tab_rad", "throttle", "gamma_rad")]
    rows = [0, 2, 4] + ([6] if prob.hands_off else [])
    x1, _ = prob.solve(x0, lon, rows, max_nfev=60)
    yield x1
    for a_deg in (2.0, 8.0, -2.0):
        x2 = x1.copy()
        x2[0] = math.radians(a_deg)
        x2, _ = prob.solve(x2, lon, rows, max_nfev=60)
        yield x2


def _check_numeric_state(ac: Aircraft) -> None:
    if not math.isfinite(ac.fdm["velocities/vt-fps"]) or not math.isfinite(ac.fdm["attitude/theta-rad"]):
        ac.reload()


def _recover(ac: Aircraft) -> None:
    """Leave the simulator usable after a failed trim (rebuild it if the state holds NaNs)."""
    ac.fdm.set_trim_status(False)
    _check_numeric_state(ac)


def read_controls(ac: Aircraft) -> dict:
    """Control positions in Cook's sign convention [rad], commands [-] and, where modelled, stick force [N].

    Cook: positive elevator trailing edge down (nose-down moment); positive aileron gives a negative
    (left-wing-down) rolling moment; positive rudder a negative (nose-left) yawing moment. The surface
    signs relative to JSBSim's are measured per aircraft by :func:`lab.flight.controls.surface_map`.
    """
    from .controls import surface_map, surface_angles_rad

    f = ac.fdm
    sm = surface_map(ac)
    ang = surface_angles_rad(ac, sm)
    elev_cmd = f["fcs/elevator-cmd-norm"] + (f["fcs/pitch-trim-cmd-norm"] if ac.has("fcs/pitch-trim-cmd-norm") else 0.0)
    out = {
        "elevator_rad": ang["elevator_rad"], "aileron_rad": ang["aileron_rad"], "rudder_rad": ang["rudder_rad"],
        "elevator_cmd_norm": elev_cmd, "aileron_cmd_norm": f["fcs/aileron-cmd-norm"],
        "rudder_cmd_norm": f["fcs/rudder-cmd-norm"], "throttle": f["fcs/throttle-cmd-norm[0]"],
        "stick_force_N": f["fcs/stick-force-N"] if ac.has("fcs/stick-force-N") else None,
        "tab_rad": f["fcs/tab-pos-rad"] if ac.has("fcs/tab-pos-rad") else (f["fcs/tab-cmd-rad"] if ac.has_tab else None),
        "hinge_moment_coefficient": f["fcs/hinge-moment-coeff"] if ac.has("fcs/hinge-moment-coeff") else None,
        "elevator_mode": ("free" if f["fcs/elevator-free"] >= 0.5 else "fixed") if ac.has("fcs/elevator-free") else "fixed",
    }
    return out
