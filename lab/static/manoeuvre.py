"""Manoeuvre points: elevator angle and stick force per g in steady pull-ups or turns, at several cg positions.

Beyond the static tests (Cook §3.3) the same machinery gives the manoeuvre points
(``docs/flight-test-theory.md`` §3, last paragraph; Cook Chapter 8). In a steady
symmetric pull-up through the horizontal at load factor ``n`` and constant speed the pitch rate
is ``q = g (n − 1)/V``; with ``C_L = n C_W`` (``C_W = m g / (½ ρ V² S)``) the pitching-moment
balance, with the pitch-damping term added to the static one, gives

    q c̄ / V = (n − 1) C_W / μ_1,            μ_1 = m / (½ ρ S c̄)
    dη/dC_L |manoeuvre = (1/C_W) dη/dn = −(h_m − h) / (V̄_T a_2)
    h_m = h_n − M_q / μ_1                     (M_q per q c̄/V, negative: h_m aft of h_n)

so the elevator angle per g, normalised by ``C_W``, falls linearly with the cg and vanishes at the
controls-fixed manoeuvre point ``h_m``; the stick force per g likewise at the controls-free
manoeuvre point ``h_m'``. The margins are ``H_m = h_m − h`` and ``H_m' = h_m' − h``.

The reduction is the static one applied along the manoeuvre: per cg, η (and C_H) against
``C_L = 2 n W / (ρ V² S)`` at one speed, where C_L now moves with ``n`` rather than with speed
(:func:`lab.static.reduction.reduce_static`), the slopes against h, the zero with its Fieller
95 % interval. Because the slopes are per C_L, points at other weights or speeds fall on the same
line. Beside it, the flight-test engineer's numbers per cg: elevator per g [rad/g] and stick force
per g [N/g], straight-line fits of η and F against n with standard errors.

:func:`fly_manoeuvre_campaign` flies the test on the simulator: per cg a hands-off level trim at the
test speed (it sets the tab and is the n = 1 point), then, tab held, the pull-up trims at each load
factor (the lab's six-axis trim, ``mode="pullup"``: q = g(n − 1)/V, the throttle re-solved so the
speed is momentarily steady), each flown for ``average_s`` with the controls fixed and averaged as a
test pilot reads the bottom of the pull-up. With ``manoeuvre="turn"`` it flies level steady turns
instead (``mode="turn"``: bank arccos(1/n), each n > 1 to the right and to the left, which cancels a
propeller's gyroscopic and slipstream asymmetries), whose pitch rate (g/V)(n − 1/n) puts their
manoeuvre point further aft (h_m = h_n − k M_q/μ_1, k ≈ 1.5 over 1-2 g). :func:`reduce_manoeuvre`
works on any table of such points, measured ones included (columns of :mod:`lab.static.points`,
``nz`` varying within a series).

Truth: the same cgs' JSBSim linearisations at the 1-g trims (:func:`lab.flight.linearise.linearise`,
the longitudinal model): the steady manoeuvre ``ẇ = q̇ = 0`` at each n flown, at the test's speed,
thrust held, with the model's aerodynamic columns and the exact kinematics (:func:`_manoeuvre_truth`;
FGLinearization's baked-in α̇ taken out), solved for α and η gives dη/dn per cg and its zero ``h_m``. For the lab's Jetstream with power
effects off, the hinge moment of its design file on that same solution gives ``h_m'``
(``C_H = b_1 α_T + b_2 η``, ``α_T`` with the downwash factor and the tail's pitch-rate incidence
``q l_T / V``).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from collections.abc import Callable

import numpy as np
import pandas as pd

from lab.errors import FlightConditionError, FlightLabError, InsufficientDataError, SettingsError, finite_number
from lab.flight.aircraft import Aircraft
from lab.flight.batch import run_batch
from lab.flight.fly import Turbulence, fly
from lab.flight.trim import FlightCondition, trim
from lab.sensors import MeasurementModel
from lab.units import G0_M_S2

from .points import StaticGeometry, dynamic_pressure_Pa, point_means, prepare_points
from .reduction import StaticResult, reduce_static

__all__ = ["ManoeuvrePlan", "ManoeuvreCampaign", "ManoeuvreResult", "fly_manoeuvre_campaign", "reduce_manoeuvre",
           "per_g_slopes", "LOAD_FACTOR_RANGE", "MANOEUVRES", "manoeuvre_kinematics", "solve_steady_manoeuvre",
           "turn_damping_factor", "pitch_rate_factor", "neutral_point_from_manoeuvres", "combined_truth",
           "combination_warnings", "K_PLAUSIBLE", "rate_stick_force_per_g"]

#: Load factors a plan may ask [g]: from level flight to 4 g (beyond, structural limits of most
#: aircraft the lab flies; the trim refuses a stall on its own).
LOAD_FACTOR_RANGE = (1.0, 4.0)

#: The manoeuvres flown: steady pull-ups through the horizontal, level steady turns, wind-up turns
#: (one continuous turn per direction, n wound up at constant speed, throttle fixed).
MANOEUVRES = ("pullup", "turn", "windup")

#: Default averaging time of a point [s] per manoeuvre (ManoeuvrePlan.average_s; a wind-up turn's
#: record is cut into consecutive windows this long).
DEFAULT_AVERAGE_S = {"pullup": 2.0, "turn": 4.0, "windup": 2.0}

#: Default rate at which a wind-up turn winds the load factor up [g/s]: 1 to 2 g in 40 s.
DEFAULT_WINDUP_RATE_G_S = 0.025
#: Allowed wind-up rates [g/s]: slower than a test pilot holds a turn, or faster than quasi-steady.
WINDUP_RATE_RANGE_G_S = (0.005, 0.1)
#: Level flight flown before a wind-up turn's ramp [s] (its first window is the 1-g point).
WINDUP_LEAD_S = 2.0

#: Channels averaged into each manoeuvre point.
_CHANNELS = ("V_tas_m_s", "V_eas_m_s", "V_cas_m_s", "rho_kg_m3", "nz", "elevator_rad", "stick_force_N", "tab_rad",
             "alpha_rad", "q_rad_s", "phi_rad", "throttle", "h_m")

#: Load factors within this [g] of a group's lowest count as one when a series' load factors are
#: counted (a turn's right and left points, a repeated point).
DISTINCT_LOAD_FACTOR_G = 0.05

#: Smallest load-factor span of a series [g] (a slope over less is mostly scatter).
MIN_LOAD_FACTOR_SPAN_G = 0.3

#: Largest speed spread within a series (max/min − 1) before the reduction warns: the manoeuvre
#: slope is taken at constant speed; a series that also moves in speed mixes in the static slope.
MAX_SPEED_SPREAD = 0.05


@dataclass(frozen=True)
class ManoeuvrePlan:
    """A manoeuvre-point campaign: steady pull-ups at one speed, several load factors, several cgs.

    Parameters
    ----------
    aircraft : str
    altitude_m : float
        Test altitude [m].
    speed_cas_m_s : float
        Test speed [m/s CAS], the same at every cg and load factor.
    cg_h : sequence of float
        cg positions [fraction of c̄] (at least three).
    load_factors : sequence of float
        Load factors n [g] at each cg (at least three; 1 is the level trim).
    weight_kg : float, optional
        Test mass [kg], held at every cg by ballast (default: as loaded).
    controls : {"fixed", "free", "both"}
    power_effects : bool, optional
        Lab models: thrust-line moment and slipstream off (False) or on (True).
    noise, turbulence : {"none", "light", "moderate"}
    average_s : float, optional
        Each point is flown this long from its trim, controls fixed, and averaged [s]. Default
        ``DEFAULT_AVERAGE_S``: 2 s for a pull-up (steady only momentarily, but the averaging is
        what beats the noise and the gusts; at 2 g and 160 KCAS the flight path climbs 12 deg in
        2 s, which moves the noise-free h_m by 0.0001), 4 s for a turn (steady: a longer window
        costs nothing; over 2 s the turns' h_m' missed the 0.02 c̄ target in light turbulence):
        benchmarks/bench_manoeuvre.py, docs/manoeuvre.md.
    seed : int
    rate_hz : float
        Recording rate of the averaging [Hz].
    manoeuvre : {"pullup", "turn", "windup"}
        Steady pull-ups through the horizontal (q = g(n − 1)/V, the default) or level steady turns
        (bank φ = arccos(1/n), q = (g/V)(n − 1/n)), each n > 1 flown to the right and to the left,
        or wind-up turns: per cg one continuous turn to the right and one to the left, the load
        factor wound up from 1 g to the largest of ``load_factors`` at ``windup_rate_g_s`` with the
        throttle fixed and the speed held by descending (:class:`lab.flight.fly.WindUpTurnPilot`),
        cut into consecutive ``average_s`` windows, each a point; the other load factors set the
        truth's line.
    windup_rate_g_s : float
        A wind-up turn's rate of winding up the load factor [g/s] (default 0.025: 1 to 2 g in 40 s).
    controller, limit_load_factor_g : optional
        The cockpit controller ("wheel" or "centerstick") and the limit load factor n_L [g] by which
        the stick force per g is rated against MIL-F-8785C Table V (:mod:`lab.static.force_gradient`);
        by default the aircraft's ``lab.toml`` ``[flying_qualities]`` (the lab Jetstream: a wheel,
        3.05 g).
    """

    aircraft: str
    altitude_m: float
    speed_cas_m_s: float
    cg_h: tuple
    load_factors: tuple = (1.0, 1.25, 1.5, 1.75, 2.0)
    weight_kg: float | None = None
    controls: str = "both"
    power_effects: bool | None = None
    noise: str = "none"
    turbulence: str = "none"
    average_s: float | None = None
    seed: int = 0
    rate_hz: float = 20.0
    manoeuvre: str = "pullup"
    windup_rate_g_s: float = DEFAULT_WINDUP_RATE_G_S
    controller: str | None = None
    limit_load_factor_g: float | None = None

    def __post_init__(self):
        E = FlightConditionError
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        for k in ("cg_h", "load_factors"):
            v = getattr(self, k)
            if isinstance(v, (str, bytes)) or not hasattr(v, "__iter__"):
                raise E(f"{k} must be a list of numbers, got {v!r}")
        set_("cg_h", tuple(finite_number(h, "cg_h entry", E) for h in self.cg_h))
        set_("load_factors", tuple(sorted(finite_number(n, "load factor [g]", E) for n in self.load_factors)))
        set_("altitude_m", finite_number(self.altitude_m, "altitude_m", E))
        set_("speed_cas_m_s", finite_number(self.speed_cas_m_s, "speed [m/s CAS]", E, positive=True))
        FlightCondition(self.altitude_m, V_cas_m_s=self.speed_cas_m_s)   # its checks before any flight
        if self.manoeuvre not in MANOEUVRES:
            raise E(f"manoeuvre must be one of {', '.join(MANOEUVRES)}, got {self.manoeuvre!r}")
        if self.average_s is None:
            set_("average_s", DEFAULT_AVERAGE_S[self.manoeuvre])
        for k in ("average_s", "rate_hz", "windup_rate_g_s"):
            set_(k, finite_number(getattr(self, k), k, E, positive=True))
        lo_r, hi_r = WINDUP_RATE_RANGE_G_S
        if self.manoeuvre == "windup" and not lo_r <= self.windup_rate_g_s <= hi_r:
            raise E(f"wind-up rate {self.windup_rate_g_s:g} g/s is outside {lo_r:g}..{hi_r:g} g/s: slower is a "
                    "turn no pilot holds, faster is not quasi-steady (the points would carry the pitch "
                    "acceleration); 0.025 g/s winds 1 to 2 g in 40 s")
        if self.manoeuvre == "windup" and self.average_s * self.windup_rate_g_s > 0.2:
            raise E(f"windows of {self.average_s:g} s at {self.windup_rate_g_s:g} g/s each span "
                    f"{self.average_s * self.windup_rate_g_s:.2f} g: make the windows shorter (average_s) or the "
                    "wind-up slower, to at most 0.2 g per window")
        lo, hi = LOAD_FACTOR_RANGE
        bad = [n for n in self.load_factors if not lo <= n <= hi]
        if bad:
            raise E(f"load factors {bad} are outside {lo:g}..{hi:g} g; a pull-up test flies n from 1 (level) "
                    "to about 2 g")
        if len(self.cg_h) < 3 or len(set(self.load_factors)) < 3:
            raise E(f"a manoeuvre-point test needs at least 3 cg positions and 3 load factors "
                    f"(got {len(self.cg_h)} cg positions and {len(set(self.load_factors))} load factors)")
        if self.load_factors[-1] - self.load_factors[0] < MIN_LOAD_FACTOR_SPAN_G:
            raise E(f"load factors {list(self.load_factors)} span less than {MIN_LOAD_FACTOR_SPAN_G} g: "
                    "the elevator per g would be mostly scatter; fly n from 1 to about 2 g")
        hs = sorted(self.cg_h)
        if min(b - a for a, b in zip(hs, hs[1:])) < 0.0005:
            raise E(f"cg positions {list(self.cg_h)} are closer than 0.0005 c̄ (they would merge into one series)")
        if self.controls not in ("fixed", "free", "both"):
            raise E(f"controls must be fixed, free or both, got {self.controls!r}")
        for k in ("noise", "turbulence"):
            if getattr(self, k) not in ("none", "light", "moderate"):
                raise E(f"{k} must be none, light or moderate, got {getattr(self, k)!r}")
        if self.controller is not None or self.limit_load_factor_g is not None:
            from lab.modes.flying_qualities import stick_force_per_g_limits

            # checked before anything is flown (a SettingsError naming what is allowed)
            stick_force_per_g_limits(self.controller or "wheel", 1.0,
                                     3.8 if self.limit_load_factor_g is None else self.limit_load_factor_g)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class ManoeuvreCampaign:
    """The flown points (one row per load factor and cg), the per-cg truth and the failures."""

    plan: ManoeuvrePlan
    points: pd.DataFrame
    truth_per_cg: list = field(default_factory=list)
    failures: list = field(default_factory=list)
    #: wind-up turns: per cg and direction the flown time history (2 Hz) for the report
    histories: list = field(default_factory=list)


@dataclass(frozen=True)
class _CgJob:
    plan: ManoeuvrePlan
    cg_h: float
    index: int


def _aircraft(plan: ManoeuvrePlan, cg_h: float) -> Aircraft:
    ac = Aircraft.load(plan.aircraft)
    ac.set_loading(weight_kg=plan.weight_kg, cg_h=cg_h)
    if plan.power_effects is not None:
        if not ac.has("aero/power-effects-on"):
            raise FlightConditionError(f"{plan.aircraft} has no power-effects switch (aero/power-effects-on)")
        ac.configure(**{"aero/power-effects-on": 1.0 if plan.power_effects else 0.0})
    return ac


def manoeuvre_kinematics(manoeuvre: str, n: float, alpha_rad: float, V_tas_m_s: float) -> tuple[float, float, float]:
    """Pitch rate q [rad/s], pitch attitude θ [rad] and bank φ [rad] of a steady manoeuvre at load
    factor ``n``, angle of attack ``alpha_rad`` and speed ``V_tas_m_s`` (no sideslip):

    * ``"pullup"`` through the horizontal: γ = 0, so θ = α; q = g(n − 1)/V; φ = 0;
    * ``"turn"``, level: cos φ = 1/n, tan θ = cos φ tan α (γ = 0), turn rate ψ̇ = g tan φ / V and
      q = ψ̇ sin φ cos θ (Cook Ex 2.3), which is (g/V)(n − 1/n) cos θ.
    """
    if manoeuvre == "pullup":
        return G0_M_S2 * (n - 1.0) / V_tas_m_s, alpha_rad, 0.0
    phi = math.acos(1.0 / n)
    theta = math.atan(math.cos(phi) * math.tan(alpha_rad))
    return G0_M_S2 * math.tan(phi) / V_tas_m_s * math.sin(phi) * math.cos(theta), theta, phi


def _manoeuvre_truth(ac: Aircraft, tr, manoeuvre: str, load_factors) -> dict:
    """dη/dn [rad/g] of the steady manoeuvre from JSBSim's linearisation at the 1-g trim ``tr``,
    thrust held (longitudinal model [u, w, q, θ] / [η, throttle], SI): linear aerodynamics, exact
    kinematics (:func:`solve_steady_manoeuvre`).

    At each load factor flown, ``ẇ = q̇ = 0`` at the test's constant true airspeed V: the angle of
    attack α sets u = V cos α and w = V sin α (so Δu, Δw), :func:`manoeuvre_kinematics` the pitch
    rate, attitude and bank; the aerodynamic and control terms are the model's columns, the
    kinematic ones exact: the ẇ row's ``q u`` and gravity ``g cos θ cos φ``, the q̇ row's inertia
    coupling (p = −ψ̇ sin θ, r = ψ̇ cos θ cos φ in a turn). Solved for α and η; the slopes dη/dn,
    dα/dn and dq/dn are the least-squares lines through the solutions against n, over the load
    factors the test flies, so the truth is a line through linear aerodynamics over the same n as
    the test's line through the aircraft's own. For a pull-up the kinematics are nearly linear in n
    (q u with u falling as α rises is 0.2 % of the load at 2 g) and the line is close to the
    small-perturbation slope at 1 g; for a turn q grows as n − 1/n (twice the pull-up's per g at
    1 g, 1.25 times at 2 g) and at 2 g the product q Δu is 2 % of the load, which a linear model
    with u held would miss. The throttle is held because the reduced model has no engine-speed
    state: its throttle column is the instantaneous effect, not the settled one a re-trimmed
    throttle has (a propeller aircraft's test, which re-trims the throttle at each n, carries that
    power effect; see the report's truth note). Left out: propeller moments (a turn test flies both
    directions to cancel their asymmetry) and the downwash-lag lift baked into the ẇ row (its
    Z_α̇, −0.61 m/s² per rad/s on the Jetstream, moves the turn's h_m by 1e-4).

    The α̇ that FGLinearization bakes into its q̇ row is taken out. JSBSim evaluates each
    perturbation after ``run_ic``, where α̇ comes from the unbalanced normal acceleration, so the
    q̇ row's u, w, q and η columns carry the downwash-lag moment M_α̇ times the α̇ of the ẇ and u̇
    rows' same columns (its θ column does not: 0 on the lab Jetstream). In a steady manoeuvre
    α̇ = 0, but there those columns' ẇ is −E, E the exact kinematic terms above (in a turn mostly
    g (cos φ − 1) < 0), so the raw q̇ row holds a spurious −M_α̇ E/U, nose-down (M_α̇ < 0): measured
    on the lab Jetstream at 10 000 ft, 160 KCAS, 0.0043 rad/s² at n = 1.25 in a turn (0.0007 rad of
    elevator); without the correction the truth of its turns over 1-1.5 g lay 0.0036 c̄ aft of the
    flight, with it 0.0013 forward, as the pull-ups' 0.0012. M_α̇ is measured at the
    trim by :func:`_m_alphadot` (0 for a model without α̇ terms)."""
    from lab.flight.linearise import linearise

    mp = ac.mass_properties()
    lin = linearise(ac.fdm, as_flown=False)   # a steady state: JSBSim's Jacobian is enough
    m_adot = _m_alphadot(ac)
    lon = lin.longitudinal
    V = float(tr.state["V_tas_m_s"])
    a_e = float(tr.state["alpha_rad"])
    out = solve_steady_manoeuvre(np.asarray(lon.A, float), np.asarray(lon.B, float), V_tas_m_s=V, alpha_rad=a_e,
                                 theta_rad=float(tr.state.get("theta_rad", a_e)), manoeuvre=manoeuvre,
                                 load_factors=load_factors, M_alphadot_1_s=m_adot,
                                 inertia_kg_m2=(mp.Ixx_kg_m2, mp.Iyy_kg_m2, mp.Izz_kg_m2, mp.Ixz_kg_m2))
    return {"cg_h": tr.cg_h, **{k: v for k, v in out.items() if k != "per_n"}, "CW": float(tr.CL), "V_tas_m_s": V,
            "qbar_Pa": float(tr.state["qbar_Pa"])}


def solve_steady_manoeuvre(A, B, *, V_tas_m_s: float, alpha_rad: float, theta_rad: float, manoeuvre: str,
                           load_factors, M_alphadot_1_s: float = 0.0, inertia_kg_m2=None) -> dict:
    """The steady manoeuvre of a longitudinal linear model ([u, w, q, θ] / [η, ...], SI, body axes,
    about level flight at ``alpha_rad``, ``theta_rad``, ``V_tas_m_s``) at each load factor, and the
    least-squares slopes against n (see :func:`_manoeuvre_truth` for the equations).

    ``M_alphadot_1_s``: the downwash-lag moment baked into the q̇ row (FGLinearization's; 0 for a
    model without it). ``inertia_kg_m2``: ``(I_xx, I_yy, I_zz, I_xz)`` as JSBSim reports them, for
    a turn's inertia coupling ``[(I_zz − I_xx) p r − I_xz (r² − p²)] / I_yy`` (JSBSim's ``ixz``
    enters its Euler equation with this sign: in the Jetstream's trimmed 1.25 g turn the aero and
    propeller moments, +16.8 N m, balance −11.4 − 5.6 N m of the two terms). Returns
    ``d_eta_dn_rad_per_g``, ``d_alpha_dn_rad_per_g``, ``d_q_dn_rad_s_per_g``, ``M_alphadot_1_s``,
    ``d_nz_dn`` (the steady accelerometer's n_z = q u/g + cos θ cos φ per g of the manoeuvre's n:
    n cos α in a pull-up, so about 0.97 on the Jetstream over 1-2 g) and ``per_n`` (n, Δα, q, Δη
    per load factor).

    Raises
    ------
    lab.errors.FlightLabError
        A load factor at which the equations do not solve (no truth at this cg).
    """
    from scipy.optimize import fsolve

    A, B = np.asarray(A, float), np.asarray(B, float)
    V, a_e, th_e, m_adot = float(V_tas_m_s), float(alpha_rad), float(theta_rad), float(M_alphadot_1_s)
    u_e, w_e = V * math.cos(a_e), V * math.sin(a_e)
    if inertia_kg_m2 is not None:
        Ixx, Iyy, Izz, Ixz = (float(x) for x in inertia_kg_m2)
        k_pr, k_xz = (Izz - Ixx) / Iyy, -Ixz / Iyy
    else:
        k_pr = k_xz = 0.0

    def rates(n, alpha):
        if n == 1.0:
            return 0.0, th_e, 0.0, 0.0
        q, th, phi = manoeuvre_kinematics(manoeuvre, n, alpha, V)
        if manoeuvre == "turn":
            psidot = G0_M_S2 * math.tan(phi) / V
            p, r = -psidot * math.sin(th), psidot * math.cos(th) * math.cos(phi)
            return q, th, phi, k_pr * p * r + k_xz * (r * r - p * p)
        return q, th, phi, 0.0

    def residual(x, n):
        alpha, deta = x
        q, th, phi, inertial = rates(n, alpha)
        u, w = V * math.cos(alpha), V * math.sin(alpha)
        du, dw = u - u_e, w - w_e
        wdot_cols = A[1, 0] * du + A[1, 1] * dw + A[1, 2] * q + B[1, 0] * deta    # the model's, θ column apart
        udot_cols = A[0, 0] * du + A[0, 1] * dw + A[0, 2] * q + B[0, 0] * deta
        wdot = wdot_cols + (u - u_e) * q + G0_M_S2 * (math.cos(th) * math.cos(phi) - math.cos(th_e))
        alphadot_baked = (u_e * wdot_cols - w_e * udot_cols) / V ** 2
        qdot = A[2, 0] * du + A[2, 1] * dw + A[2, 2] * q + B[2, 0] * deta - m_adot * alphadot_baked + inertial
        return [wdot, qdot]

    ns = np.array(sorted(set(float(n) for n in load_factors)))
    if len(ns) < 2:
        raise FlightLabError(f"a manoeuvre slope needs at least two load factors, got {list(ns)}")
    sol = []
    for n in ns:
        x, info, ok, msg = fsolve(residual, [a_e, 0.0], args=(n,), full_output=True, xtol=1e-12)
        if ok != 1 or max(abs(r) for r in residual(x, n)) > 1e-8:
            raise FlightLabError(f"the linearised {manoeuvre} at n = {n:g} did not solve ({msg.strip()}): no truth "
                                 "at this cg (the flight test itself is not affected)")
        q, th, phi, _ = rates(n, float(x[0]))
        # the steady accelerometer reading: n_z = -(Z/m)/g = (q u)/g + cos θ cos φ (ẇ = 0, v = 0)
        nz = q * V * math.cos(float(x[0])) / G0_M_S2 + math.cos(th) * math.cos(phi)
        sol.append((n, float(x[0]) - a_e, q, float(x[1]), nz))
    sol = np.array(sol)
    slope = lambda y: float(np.polyfit(ns, y, 1)[0])  # noqa: E731
    return {"d_eta_dn_rad_per_g": slope(sol[:, 3]), "d_alpha_dn_rad_per_g": slope(sol[:, 1]),
            "d_q_dn_rad_s_per_g": slope(sol[:, 2]), "d_nz_dn": slope(sol[:, 4]), "M_alphadot_1_s": m_adot,
            "per_n": [dict(zip(("n", "d_alpha_rad", "q_rad_s", "d_eta_rad"), map(float, r))) for r in sol]}


def _m_alphadot(ac: Aircraft, dphi_rad: float = 0.3) -> float:
    """M_α̇ [1/s] (pitch acceleration per unit α̇) of the model at its current (trimmed) state.

    A bank ``dphi_rad`` written into the initial conditions changes only the gravity in the ẇ
    equation: ``run_ic`` then reports an α̇ with no change of α, q or the controls, and the q̇
    that comes with it is the downwash-lag moment alone. The bank is put back afterwards (the
    caller re-trims before flying)."""
    f = ac.fdm
    phi0 = float(f["ic/phi-rad"])
    f.run_ic()
    q0, a0 = float(f["accelerations/qdot-rad_sec2"]), float(f["aero/alphadot-rad_sec"])
    try:
        f["ic/phi-rad"] = phi0 + dphi_rad
        f.run_ic()
        q1, a1 = float(f["accelerations/qdot-rad_sec2"]), float(f["aero/alphadot-rad_sec"])
    finally:
        f["ic/phi-rad"] = phi0
        f.run_ic()
    return (q1 - q0) / (a1 - a0) if abs(a1 - a0) > 1e-6 else 0.0


def _cg_job(job: _CgJob) -> dict:
    """One cg: the 1-g hands-off trim (sets the tab; the n = 1 point), the truth there, then each
    pull-up (or turn, right and left) trimmed with the tab held and flown ``average_s``."""
    plan = job.plan
    ac = _aircraft(plan, job.cg_h)
    cond = FlightCondition(plan.altitude_m, V_cas_m_s=plan.speed_cas_m_s)
    tab = "hands_off" if ac.has_tab and ac.has_stick_force else None
    tr1 = trim(ac, cond, tab=tab)
    tab_rad = tr1.controls.get("tab_rad") if tab else None
    try:
        truth = _manoeuvre_truth(ac, tr1, "turn" if plan.manoeuvre == "windup" else plan.manoeuvre,
                                 plan.load_factors)
    except FlightLabError as e:          # the truth failed, not the flight: fly the points all the same
        truth = {"cg_h": tr1.cg_h, "error": f"{type(e).__name__}: {e}"}
    turb = None if plan.turbulence == "none" else Turbulence.level(plan.turbulence)
    rows, failures = [], []
    histories = []
    if plan.manoeuvre == "windup":
        rows, failures, histories = _windup_job(ac, cond, tab, plan, job, turb, truth)
        # the truth over the load factors the wind-up reached, not the plan's (review: a plan of
        # 1.3-1.6 g and one of 1-1.6 g fly the same wind-up; their truths had differed by 0.012 c̄)
        n_flown = [r["nz"] for r in rows if np.isfinite(r.get("nz", np.nan))]
        if n_flown and "error" not in truth:
            n_hi = max(float(np.percentile(n_flown, 95)), 1.0 + MIN_LOAD_FACTOR_SPAN_G)
            try:
                tr_1g = trim(ac, cond, tab=tab)
                truth = _manoeuvre_truth(ac, tr_1g, "turn", tuple(np.linspace(1.0, n_hi, 5)))
                truth["load_factors_flown_g"] = [1.0, round(n_hi, 3)]
            except FlightLabError as e:
                truth = {"cg_h": tr1.cg_h, "error": f"{type(e).__name__}: {e}"}
    for k, n in enumerate(plan.load_factors if plan.manoeuvre != "windup" else ()):
        ways = ("right", "left") if plan.manoeuvre == "turn" and n != 1.0 else (None,)
        for j, way in enumerate(ways):
            try:
                if n == 1.0:
                    tr = trim(ac, cond, tab=tab)     # back at the 1-g trim (the linearisation moved it)
                elif way is None:
                    tr = trim(ac, cond, mode="pullup", load_factor=n, tab=tab_rad)
                else:
                    tr = trim(ac, cond, mode="turn", load_factor=n, tab=tab_rad, turn_direction=way)
                seed = int(np.random.SeedSequence([plan.seed, job.index, k] + ([j] if j else []))
                           .generate_state(1)[0])
                meas = MeasurementModel.preset(plan.noise, seed=seed) if plan.noise != "none" else None
                rec = fly(ac, tr, [], plan.average_s, rate_hz=plan.rate_hz, measurement=meas, turbulence=turb,
                          seed=seed, freeze_fuel=True)
            except FlightLabError as e:
                failures.append({"cg_h": job.cg_h, "load_factor": n, "turn_direction": way,
                                 "error": f"{type(e).__name__}: {e}"})
                continue
            row = {"series": f"h={job.cg_h:.3f}", "cg_h": tr.cg_h, "weight_N": tr.weight_N, "load_factor_target": n,
                   "CL_trim": tr.CL}
            if plan.manoeuvre == "turn":
                row["turn_direction"] = way or "level"
            row.update(point_means(rec, _CHANNELS))
            if "stick_force_N" not in rec.channels:
                row["stick_force_N"] = np.nan
            rows.append(row)
    if ac.has_stick_force and plan.aircraft == "jetstream" and plan.power_effects is False and "error" not in truth:
        truth.update(_design_hinge_truth(truth))
    return {"rows": rows, "failures": failures, "truth": truth, "histories": histories}


def windup_points(rec, *, start_s: float, ramp_s: float, average_s: float, series: str, cg_h: float,
                  turn_direction: str | None = None, lead_s: float | None = None) -> pd.DataFrame:
    """Cut a wind-up turn's record into consecutive ``average_s`` windows over the wind-up (from
    ``start_s`` for ``ramp_s``), each one manoeuvre point: the channels' means and standard
    deviations (:data:`_CHANNELS`), the mean load factor as ``load_factor_target``. With
    ``lead_s`` the level flight before the ramp (its last ``lead_s``) is the first, 1-g point.

    A wind-up turn is quasi-steady: at 0.025 g/s the pitch rate changes by 0.0005 rad/s² on the
    Jetstream at 160 KCAS, whose M_q moment is 1e-4 of the elevator's over a 2 s window."""
    t = rec.t_s
    edges = [start_s + k * average_s for k in range(int(math.floor(ramp_s / average_s + 1e-9)) + 1)]
    windows = list(zip(edges[:-1], edges[1:]))
    if lead_s:
        windows.insert(0, (max(0.0, start_s - lead_s), start_s))
    rows = []
    for a, b in windows:
        sel = (t >= a - 1e-9) & (t < b - 1e-9)
        if sel.sum() < 2:
            continue
        row = {"series": series, "cg_h": cg_h, "window_s": [round(a, 3), round(b, 3)],
               # the instrument of the reduction's slopes (lab.static.reduction.INSTRUMENT_COLUMN)
               "windup_time_s": 0.5 * (a + b) - start_s}
        row.update(point_means(rec, _CHANNELS, sel))
        if "weight_N" in rec.channels:
            row["weight_N"] = float(np.mean(np.asarray(rec["weight_N"], float)[sel]))
        if "stick_force_N" not in rec.channels:
            row["stick_force_N"] = np.nan
        row["load_factor_target"] = row.get("nz", math.nan)
        if turn_direction is not None:
            row["turn_direction"] = turn_direction if a >= start_s - 1e-9 else "level"
        rows.append(row)
    return pd.DataFrame(rows)


#: Channels of a wind-up turn's time history kept for the report (decimated to 2 Hz).
_HISTORY_CHANNELS = ("nz", "V_cas_m_s", "phi_rad", "beta_rad", "elevator_rad", "stick_force_N", "h_m")


#: A wind-up is cut where it stops being one: the elevator within this of its stop [rad], or the load
#: factor this far behind what the pilot aims at [g], over a 2 s mean (the stall, or no more elevator).
WINDUP_STOP_MARGIN_RAD = 0.0035
WINDUP_MAX_LAG_G = 0.3


def _windup_usable_end(rec, pilot, ac, start_s: float) -> tuple[float, str | None]:
    """The time the wind-up's record stops being a wind-up [s], and why (None: it ran to the end)."""
    from lab.flight.controls import surface_map, surface_reach_rad

    t = np.asarray(rec.t_s, float)
    eta = np.asarray(rec["elevator_rad"], float)
    lo, _ = surface_reach_rad(surface_map(ac), "elevator")
    n = np.asarray(rec["nz"], float)
    lag = pilot.load_factor_command(t) - n
    k = max(1, int(round(2.0 / max(float(np.median(np.diff(t))), 1e-9))))
    lag_mean = np.convolve(lag, np.ones(k) / k, mode="same")
    at_stop = np.isfinite(lo) & (eta - eta[0] <= lo + WINDUP_STOP_MARGIN_RAD)
    behind = lag_mean > WINDUP_MAX_LAG_G
    bad = (t >= start_s) & (at_stop | behind)
    if not bad.any():
        return float(t[-1]), None
    i = int(np.argmax(bad))
    why = ("the elevator reached its stop" if at_stop[i] else
           f"the load factor fell {WINDUP_MAX_LAG_G:g} g behind the wind-up (the stall, or no more elevator)")
    return float(t[i]), f"{why} at t = {t[i]:.1f} s, n = {n[i]:.2f} g"


def _windup_job(ac, cond, tab, plan: ManoeuvrePlan, job: _CgJob, turb, truth: dict | None = None):
    """One cg's wind-up turns, right then left, each from the 1-g hands-off trim (tab held there),
    flown by :class:`lab.flight.fly.WindUpTurnPilot` (its feed-forward the linearisation's elevator
    per g, where the truth has it) and cut into windows (:func:`windup_points`) up to where the record
    stops being a wind-up (:func:`_windup_usable_end`; said in the failures)."""
    from lab.flight.fly import WindUpTurnPilot

    n_top = max(plan.load_factors)
    ramp_s = (n_top - 1.0) / plan.windup_rate_g_s
    lead = max(WINDUP_LEAD_S, plan.average_s)
    rows, failures, histories = [], [], []
    for j, (way, sign) in enumerate((("right", 1.0), ("left", -1.0))):
        try:
            tr = trim(ac, cond, tab=tab)
            seed = int(np.random.SeedSequence([plan.seed, job.index, 0, j]).generate_state(1)[0])
            meas = MeasurementModel.preset(plan.noise, seed=seed) if plan.noise != "none" else None
            ff = float((truth or {}).get("d_eta_dn_rad_per_g") or 0.0)
            pilot = WindUpTurnPilot(n_end=n_top, ramp_s=ramp_s, start_s=lead, direction=sign,
                                    elevator_per_g_rad=ff if np.isfinite(ff) else 0.0)
            rec = fly(ac, tr, [], lead + ramp_s, rate_hz=plan.rate_hz, holds=[pilot], measurement=meas,
                      turbulence=turb, seed=seed, freeze_fuel=True)
        except FlightLabError as e:
            failures.append({"cg_h": job.cg_h, "load_factor": None, "turn_direction": way,
                             "error": f"{type(e).__name__}: {e}"})
            continue
        end_s, why = _windup_usable_end(rec, pilot, ac, lead)
        if why:
            failures.append({"cg_h": job.cg_h, "load_factor": None, "turn_direction": way,
                             "error": f"wind-up cut: {why}; the windows after it are left out"})
        pts = windup_points(rec, start_s=lead, ramp_s=min(ramp_s, end_s - lead), average_s=plan.average_s,
                            series=f"h={job.cg_h:.3f}", cg_h=tr.cg_h, turn_direction=way,
                            lead_s=plan.average_s if not rows else None)   # one 1-g point per cg
        pts["CL_trim"] = tr.CL
        if "weight_N" not in pts.columns:
            pts["weight_N"] = tr.weight_N
        rows += pts.to_dict("records")
        every = max(1, int(round(plan.rate_hz / 2.0)))
        histories.append({"cg_h": tr.cg_h, "turn_direction": way, "t_s": rec.t_s[::every].tolist(),
                          "n_command": pilot.load_factor_command(rec.t_s[::every]).tolist(),
                          **{ch: np.asarray(rec[ch], float)[::every].tolist()
                             for ch in _HISTORY_CHANNELS if ch in rec.channels}})
    return rows, failures, histories


def _design_hinge_truth(t: dict) -> dict:
    """dC_H/dn [1/g] of the lab Jetstream's design hinge moment on the linearisation's manoeuvre
    solution (power effects off: no slipstream factor): ``C_H = b_1 α_T + b_2 η`` (tab held), with
    ``Δα_T = (1 − dε/dα) Δα + (l_T / V) Δq``."""
    from lab.aircraft_design.jetstream import design_neutral_points, load_design

    d = load_design()
    dn = design_neutral_points(d)
    l_T = dn["tail_arm_over_mac"] * d["geometry.mac_m"]
    dalpha_T = (1 - dn["deps_dalpha"]) * t["d_alpha_dn_rad_per_g"] + l_T / t["V_tas_m_s"] * t["d_q_dn_rad_s_per_g"]
    return {"dCH_dn_per_g": float(dn["b_1"] * dalpha_T + dn["b_2"] * t["d_eta_dn_rad_per_g"]),
            "hinge_source": "design.toml b_1, b_2, dε/dα and tail arm on the linearised manoeuvre (power effects off)"}


def fly_manoeuvre_campaign(plan: ManoeuvrePlan, *, workers: int | None = None,
                           progress: Callable[[int, int], None] | None = None) -> ManoeuvreCampaign:
    """Fly every cg of ``plan`` (one worker per cg); tabulate the points.

    Raises
    ------
    lab.errors.CgOutOfRangeError, lab.errors.WeightOutOfRangeError, lab.errors.UnknownAircraftError
        Before anything is flown.
    """
    probe = Aircraft.load(plan.aircraft)
    for h in plan.cg_h:
        probe.set_loading(weight_kg=plan.weight_kg, cg_h=h)
    if plan.controls == "free" and not probe.has_stick_force:
        raise FlightConditionError(f"{plan.aircraft} models no stick force: the controls-free manoeuvre point does "
                                   "not apply (controls = fixed)")
    jobs = [_CgJob(plan, h, i) for i, h in enumerate(plan.cg_h)]
    outs = run_batch(jobs, _cg_job, workers=workers, progress=progress)
    rows, truth, failures, histories = [], [], [], []
    for job, o in zip(jobs, outs):
        if not o.ok:
            failures.append({"cg_h": job.cg_h, "load_factor": None, "error": f"{o.error_type}: {o.error}"})
            continue
        rows += o.value["rows"]
        truth.append(o.value["truth"])
        failures += o.value["failures"]
        histories += o.value.get("histories", [])
    points = pd.DataFrame(rows)
    if len(points):
        points = points.sort_values(["cg_h", "load_factor_target"], kind="stable").reset_index(drop=True)
    return ManoeuvreCampaign(plan, points, truth, failures, histories)


def _line_zero(h: np.ndarray, y: np.ndarray) -> float | None:
    if len(h) < 2 or np.ptp(h) <= 0:
        return None
    b, a = np.polyfit(h, y, 1)
    return float(-a / b) if b != 0 else None


def truth_from_campaign(campaign: ManoeuvreCampaign) -> dict:
    """The manoeuvre points of the per-cg linearisations (zero of the straight line through the
    per-cg slopes per C_L against h), and the per-cg elevator per g."""
    t = [x for x in campaign.truth_per_cg if "error" not in x]
    failed = [x for x in campaign.truth_per_cg if "error" in x]
    if len(t) < 2:
        return {"failed": failed} if failed else {}
    h = np.array([x["cg_h"] for x in t])
    out = {"h_m": _line_zero(h, np.array([x["d_eta_dn_rad_per_g"] / x["CW"] for x in t])),
           "per_cg": [{k: v for k, v in x.items() if k != "hinge_source"} for x in t],
           "source": ("JSBSim linearisation at each cg's 1-g trim (lab.flight.linearise, longitudinal model): the "
                      + ("steady pull-up wdot = qdot = 0 with q = g dn / V" if campaign.plan.manoeuvre == "pullup" else
                         ("wind-up turn's quasi-steady points taken as a " if campaign.plan.manoeuvre == "windup"
                          else "") + "level steady turn wdot = qdot = 0 with cos(phi) = 1/n, q = (g/V)(n - 1/n) cos(theta) and the "
                         "gravity term g cos(theta) cos(phi)")
                      + ", thrust held, FGLinearization's baked-in alpha-dot taken out, solved for alpha and d_eta at "
                        "each n flown; slopes per g by least squares over those n")}
    if all("dCH_dn_per_g" in x for x in t):
        out["h_m_free"] = _line_zero(h, np.array([x["dCH_dn_per_g"] / x["CW"] for x in t]))
        out["source_free"] = t[0]["hinge_source"]
    if failed:
        out["failed"] = failed
        where = ", ".join(f"{x['cg_h']:.3f}" for x in failed)
        out["source"] += (f"; no truth at cg {where} (its linearised "
                          "manoeuvre did not solve): the truth's line is through the others")
    return out


def per_g_slopes(points: pd.DataFrame, column: str, *, instrument: str | None = None) -> pd.DataFrame:
    """Per series, the straight-line slope of ``column`` against the load factor ``nz`` with its
    standard error: elevator per g [rad/g], stick force per g [N/g]; ordinary least squares, or
    instrumental variables where an instrument column is present and moves with n (below).

    Wind-up windows (the reduction's instrument column present) are read by instrumental variables
    on the time since the wind-up began; ``instrument`` names another column to use so (e.g.
    ``load_factor_target``, the load factor a pull-up was flown at, which the gusts do not move).

    Returns a frame with ``series``, ``h``, ``slope``, ``se``, ``n``, ``residual_std`` (the
    line's residual scatter) and ``method`` (``"instrumental variables"``, ``"least squares"``, or
    ``"least squares (the instrument does not move with n)"`` where a series fell back); rows of
    series with fewer than three finite points are left out."""
    from .reduction import INSTRUMENT_COLUMN

    inst = INSTRUMENT_COLUMN if instrument is None else instrument
    rows = []
    for lab, g in points.groupby("series", sort=False):
        g = g[np.isfinite(g[column].to_numpy(float)) & np.isfinite(g["nz"].to_numpy(float))]
        if len(g) < 3:
            continue
        if inst in g.columns:
            # a wind-up turn's windows: instrumental variables on the time since the wind-up began, as
            # the reduction's slopes (least squares on n would be flattened by the gusts' load factor);
            # windows without the instrument are left out, as the reduction leaves them (and warns)
            g = g[np.isfinite(pd.to_numeric(g[inst], errors="coerce").to_numpy(float))]
            if len(g) < 3:
                continue
        x, y = g["nz"].to_numpy(float), g[column].to_numpy(float)
        z = pd.to_numeric(g[inst], errors="coerce").to_numpy(float) if inst in g.columns else None
        how = "least squares"
        if z is not None:
            zc, xc = z - z.mean(), x - x.mean()
            if float(np.ptp(z)) <= 0.0 or abs(float(zc @ xc)) <= 1e-9 * float(np.linalg.norm(zc) * np.linalg.norm(xc)):
                z = None              # an instrument that does not move with n in this series: least squares
                how = "least squares (the instrument does not move with n)"
        if z is not None:
            slope = float(zc @ (y - y.mean())) / float(zc @ xc)
            r = y - y.mean() - slope * xc
            s2 = float(r @ r) / (len(x) - 2)
            se = math.sqrt(s2 * float(zc @ zc)) / abs(float(zc @ xc))
            rows.append({"series": lab, "h": float(g["cg_h"].mean()), "slope": slope, "se": se, "n": int(len(x)),
                         "residual_std": math.sqrt(s2), "method": "instrumental variables"})
            continue
        X = np.column_stack([np.ones_like(x), x])
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        r = y - X @ coef
        s2 = float(r @ r) / (len(x) - 2) if len(x) > 2 else math.nan
        cov = s2 * np.linalg.inv(X.T @ X)
        rows.append({"series": lab, "h": float(g["cg_h"].mean()), "slope": float(coef[1]),
                     "se": float(math.sqrt(max(cov[1, 1], 0.0))), "n": int(len(x)), "residual_std": math.sqrt(s2),
                     "method": how})
    return pd.DataFrame(rows, columns=["series", "h", "slope", "se", "n", "residual_std", "method"])


@dataclass
class ManoeuvreResult:
    """Manoeuvre points and per-g gradients (see the module docstring).

    ``fixed`` / ``free``: the reduction's :class:`lab.static.reduction.NeutralPointResult` of the
    manoeuvre slopes (its ``h_n`` is here the manoeuvre point h_m, h_m'; its margins H_m, H_m').
    ``elevator_per_g`` [rad/g] and ``stick_force_per_g`` [N/g]: per-series fits against n.
    """

    static: StaticResult
    elevator_per_g: pd.DataFrame
    stick_force_per_g: pd.DataFrame | None
    warnings: tuple = ()

    @property
    def fixed(self):
        return self.static.fixed

    @property
    def free(self):
        return self.static.free

    def to_dict(self) -> dict:
        def point(r):
            if r is None:
                return None
            lo, hi = r.ci95
            return {"h": r.h_n, "ci95": [lo if math.isfinite(lo) else None, hi if math.isfinite(hi) else None],
                    "se": r.se, "ci_kind": r.ci_kind}

        cg = []
        for _, s in self.static.series.iterrows():
            e = self.elevator_per_g[self.elevator_per_g["series"] == s["series"]]
            f = (self.stick_force_per_g[self.stick_force_per_g["series"] == s["series"]]
                 if self.stick_force_per_g is not None else pd.DataFrame())
            fin = lambda v: float(v) if v is not None and np.isfinite(v) else None  # noqa: E731
            cg.append({"h": float(s["h"]), "points": int(s["points"]),
                       "elevator_per_g_rad": fin(e["slope"].iloc[0]) if len(e) else None,
                       "elevator_per_g_se_rad": fin(e["se"].iloc[0]) if len(e) else None,
                       "stick_force_per_g_N": fin(f["slope"].iloc[0]) if len(f) else None,
                       "stick_force_per_g_se_N": fin(f["se"].iloc[0]) if len(f) else None,
                       "d_eta_d_CL_manoeuvre_rad": fin(s["d_eta_d_CL_rad"]),
                       "manoeuvre_margin_fixed": fin(s["static_margin_fixed"]),
                       "manoeuvre_margin_fixed_se": fin(s["static_margin_fixed_se"]),
                       "manoeuvre_margin_free": fin(s["static_margin_free"]),
                       "manoeuvre_margin_free_se": fin(s["static_margin_free_se"])})
        return {"manoeuvre_point_fixed": point(self.fixed), "manoeuvre_point_free": point(self.free), "cg": cg,
                "warnings": list(self.warnings)}


def reduce_manoeuvre(points: pd.DataFrame, geometry: StaticGeometry, *, controls: str = "both",
                     min_series: int = 3, min_points: int = 3, max_extrapolation: float = 5.0) -> ManoeuvreResult:
    """Reduce pull-up points to the manoeuvre points h_m, h_m' with 95 % intervals.

    Parameters
    ----------
    points : pandas.DataFrame
        Point table (:mod:`lab.static.points` columns) with the load factor ``nz`` varying within
        each cg series at a constant speed.
    geometry : StaticGeometry
    controls : {"fixed", "free", "both"}
    min_series, min_points, max_extrapolation
        As :func:`lab.static.reduction.reduce_static`; ``min_points`` here counts distinct load
        factors per series (points within ``DISTINCT_LOAD_FACTOR_G`` of a group's lowest counted once).

    Raises
    ------
    lab.errors.InsufficientDataError
        A series whose load factor does not vary by ``MIN_LOAD_FACTOR_SPAN_G`` (a static table: use
        ``flightlab static``), too few cgs or load factors, or the reduction's own refusals.
    lab.errors.MissingChannelsError
        No ``nz`` column, or the free test without a stick force.
    """
    from lab.errors import MissingChannelsError

    if "nz" not in points.columns or not np.isfinite(pd.to_numeric(points["nz"], errors="coerce")).any():
        raise MissingChannelsError("the manoeuvre points need the load factor 'nz' [g] of every point (pull-ups or "
                                   "turns at several n per cg); the table has "
                                   + ("no nz column" if "nz" not in points.columns else "an nz column with no values")
                                   + " (map the normal accelerometer's column to nz in the column map)")
    warn: list[str] = []
    nz_in = pd.to_numeric(points["nz"], errors="coerce").to_numpy(float)
    if not np.isfinite(nz_in).all():
        # the static tables' reader takes a blank nz as 1 g (a level point); in a manoeuvre table a
        # blank is a lost reading: drop the point, and say which
        rows = [int(i) + 1 for i in np.flatnonzero(~np.isfinite(nz_in))]
        warn.append(f"{len(rows)} point(s) without a load factor (nz blank or not a number) left out: data rows "
                    f"{rows[:10]}" + (" ..." if len(rows) > 10 else "") + " (1 = the table's first point)")
    # checked whole, then the blank-nz points dropped: the checks' point numbers are the table's
    # (review: dropped first, later points had been numbered from after the drop)
    pts = prepare_points(points, blank_nz_is_level=False)
    pts = pts[np.isfinite(pd.to_numeric(pts["nz"], errors="coerce").to_numpy(float))]
    from .reduction import INSTRUMENT_COLUMN

    if INSTRUMENT_COLUMN in pts.columns:
        z = pd.to_numeric(pts[INSTRUMENT_COLUMN], errors="coerce").to_numpy(float)
        if not np.isfinite(z).all():
            warn.append(f"{int((~np.isfinite(z)).sum())} point(s) without {INSTRUMENT_COLUMN} (the time since their "
                        "wind-up began, the instrument of the slopes) left out of the slopes")
    pts = pts[~pts["tab_variant"]] if "tab_variant" in pts.columns else pts
    for lab, g in pts.groupby("series", sort=False):
        nz = g["nz"].to_numpy(float)
        nz = nz[np.isfinite(nz)]
        if len(nz) == 0 or np.ptp(nz) < MIN_LOAD_FACTOR_SPAN_G:
            raise InsufficientDataError(
                f"series {lab!r}: the load factor spans {np.ptp(nz) if len(nz) else 0:.2f} g, less than "
                f"{MIN_LOAD_FACTOR_SPAN_G} g; the manoeuvre points need pull-ups from 1 to about 2 g at each cg "
                "(a table of 1-g points at several speeds is a static test: flightlab static)")
        distinct, start = 0, -math.inf
        for x in np.sort(nz):               # greedy: a new load factor where n passes the last start by the bin
            if x - start > DISTINCT_LOAD_FACTOR_G:
                distinct, start = distinct + 1, x
        if distinct < min_points:
            raise InsufficientDataError(
                f"series {lab!r}: {distinct} distinct load factor(s) (points within {DISTINCT_LOAD_FACTOR_G} g "
                f"counted once), "
                f"fewer than {min_points}; fly at least {min_points} load factors from 1 to about 2 g "
                "at each cg (a turn's right and left points at one n are one load factor)")
        V = np.sqrt(np.abs(dynamic_pressure_Pa(g)))    # ∝ equivalent airspeed
        V = V[np.isfinite(V) & (V > 0)]
        if len(V) and V.max() / V.min() - 1 > MAX_SPEED_SPREAD:
            warn.append(f"series {lab!r}: the equivalent airspeed varies by {100 * (V.max() / V.min() - 1):.0f} % "
                        f"(more than {100 * MAX_SPEED_SPREAD:.0f} %); the manoeuvre slope is taken at constant speed, "
                        "so the static slope is mixed into it")
    try:
        res = reduce_static(pts, geometry, controls=controls, min_series=min_series, min_points=min_points,
                            max_extrapolation=max_extrapolation, power_held=False)
    except InsufficientDataError as e:
        raise InsufficientDataError(str(e).replace("neutral point", "manoeuvre point").replace("h_n", "h_m")
                                    .replace("speeds", "load factors")) from None
    elev = per_g_slopes(pts, "elevator_rad")
    force = None
    if controls in ("free", "both") and "stick_force_N" in pts.columns and pts["stick_force_N"].notna().any():
        force = per_g_slopes(pts, "stick_force_N")
    notes = [w.replace("neutral point", "manoeuvre point").replace("static margin", "manoeuvre margin")
             .replace("h_n", "h_m") for w in res.warnings]      # (review: "controls fixed (h_n)" for h_m)
    return ManoeuvreResult(res, elev, force, tuple(warn + notes))



@dataclass
class ManoeuvreOutcome:
    """A reduced manoeuvre test: result, points, conditions, truth, failures, notes."""

    result: ManoeuvreResult
    points: pd.DataFrame
    conditions: dict
    truth: dict | None = None
    failures: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    histories: list = field(default_factory=list)
    #: the stick force per g against MIL-F-8785C Table V (:func:`lab.static.force_gradient.assess_stick_force_per_g`)
    force_gradient: dict | None = None

    def to_dict(self) -> dict:
        from lab.io import jsonable

        return jsonable({**self.result.to_dict(), "truth": self.truth, "conditions": self.conditions,
                         "failures": self.failures, "notes": self.notes,
                         "stick_force_per_g_rating": self.force_gradient})


_PROPELLER_NOTE = (
    "Propeller aircraft: the truth holds the thrust (the reduced linear model has no engine-speed state), "
    "while each point is trimmed with the throttle re-solved for a steady speed. The added power with n "
    "changes the propeller wash over the tail and the thrust line's moment, which the thrust-held truth "
    "leaves out{measured}. A genuine power effect, as in the static test, not an error of the reduction "
    "(with --power-effects off the flight test reads within a few thousandths of c̄ of the truth).")


def _propeller_note(result, truth: dict) -> str:
    """The propeller note with the side and size of this test's difference from the truth (review: it
    said 'aft' where the flight test read 0.011 c̄ forward)."""
    parts = []
    for r, key, name in ((result.fixed, "h_m", "h_m"), (result.free, "h_m_free", "h_m'")):
        t = truth.get(key) if truth else None
        if r is None or t is None or not math.isfinite(r.h_n):
            continue
        d = r.h_n - float(t)
        parts.append(f"{name} lies {abs(d):.4f} c̄ {'aft' if d > 0 else 'forward'} of it")
    return _PROPELLER_NOTE.format(measured=(": here the flight test's " + " and ".join(parts)) if parts else "")


_PROPELLER_WINDUP_NOTE = (
    "Propeller aircraft: the truth holds the thrust and so does the wind-up (throttle fixed), but the slipstream "
    "over the tail still changes with the speed and α flown, and the linearised truth has no engine-speed state; "
    "a difference of a few hundredths of c̄ between the flight test and the truth is that power effect, not an "
    "error of the reduction (the stabilised turns, whose throttle is re-trimmed at each n, differ more).")


def turn_damping_factor(load_factors) -> float:
    """k: the least-squares slope of n − 1/n against n over ``load_factors`` (a turn's pitch rate per
    g over a pull-up's; h_m(turn) = h_n − k M_q/μ_1)."""
    n = np.asarray([float(x) for x in load_factors if np.isfinite(x)], float)
    return float(np.polyfit(n, n - 1 / n, 1)[0]) if len(n) > 1 and np.ptp(n) > 0 else math.nan


def _turn_note(k: float, simulated: bool) -> str:
    return ("Turns, not pull-ups: in a level turn the pitch rate is (g/V)(n - 1/n), twice the pull-up's per g at "
            "1 g and 1.25 times at 2 g, so the pitch damping counts for more and the manoeuvre point from turns lies "
            "aft of the pull-up's: h_m(turn) = h_n - k M_q/mu_1 with k the least-squares slope of n - 1/n against the "
            f"n flown (here {k:.2f}); h_m(pull-up) = h_n + (h_m(turn) - h_n)/k, given h_n from the static test."
            + (" The truth is the linearisation's solution at the same n, so the comparison is like with like."
               if simulated else ""))


_RANGE_NOTE = (
    "The truth has linear aerodynamics (a line through the linearisation's steady solutions at the load factors "
    "flown; for a pull-up close to the small-perturbation slope at 1 g); the test's straight lines go through the "
    "aircraft's own, so an aircraft whose elevator angle curves with n reads its manoeuvre point where the "
    "curvature puts it.")

_PER_G_NOTE = (
    "Elevator and stick force per g are against the measured nz, averaged with η over each point's window. A "
    "pull-up is steady only at its bottom: flown on with the controls fixed, its n falls while η stays, so the "
    "per-g gradients steepen a little with the window (a study on the lab Jetstream: docs/manoeuvre.md), and the "
    "body-axis nz is 1-2 % below n. Per g the points also carry the speed each was flown at, which falls a little "
    "with n in a pull-up; the manoeuvre point is reduced per unit C_L = n C_W with each point's own speed, which "
    "takes that out, so it can differ slightly from a zero read off the per-g gradients.")


def _true_airspeed(g: pd.DataFrame) -> np.ndarray | None:
    """V_tas [m/s] of a point table's rows: its own, or V_eas √(ρ_0/ρ); None when neither."""
    from .points import RHO0_KG_M3

    if "V_tas_m_s" in g.columns and np.isfinite(g["V_tas_m_s"].to_numpy(float)).any():
        return g["V_tas_m_s"].to_numpy(float)
    if {"V_eas_m_s", "rho_kg_m3"} <= set(g.columns):
        return g["V_eas_m_s"].to_numpy(float) * np.sqrt(RHO0_KG_M3 / g["rho_kg_m3"].to_numpy(float))
    return None


def pitch_rate_factor(points: pd.DataFrame, manoeuvre: str) -> tuple[float, str]:
    """k = (V/g) dq/dn of a manoeuvre table [-]: its pitch rate per g over a pull-up's, so that its
    manoeuvre point is h_n − k M_q/μ_1 (1 for a pull-up; about 1.5 for turns over 1-2 g).

    From the measured pitch rate where the table has one (per series, or per cg when the table has
    no series column: the least-squares slope of ``q_rad_s`` against ``nz`` times the mean true
    airspeed over g, then the mean over series; the true airspeed is ``V_tas_m_s`` or
    ``V_eas_m_s`` √(ρ_0/ρ)), else from the kinematics (1, or :func:`turn_damping_factor` of the
    table's n). Returns ``(k, source)``; the source says which, and why a pitch rate was not used."""
    ks, why = [], ""
    if "q_rad_s" in points.columns and np.isfinite(points["q_rad_s"].to_numpy(float)).any():
        by = "series" if "series" in points.columns else "cg_h"
        for _, g in points.groupby(by, sort=False):
            V = _true_airspeed(g)
            if V is None:
                why = ("; q_rad_s not used: no true airspeed (V_tas_m_s, or V_eas_m_s with rho_kg_m3) to turn it "
                       "into k")
                break
            x, q = g["nz"].to_numpy(float), g["q_rad_s"].to_numpy(float)
            ok = np.isfinite(x) & np.isfinite(q) & np.isfinite(V)
            if ok.sum() >= 3 and np.ptp(x[ok]) > 0:
                ks.append(float(np.polyfit(x[ok], q[ok], 1)[0]) * float(np.mean(V[ok])) / G0_M_S2)
    if ks and not why:
        return float(np.mean(ks)), f"measured: (V/g) dq/dn from q_rad_s against nz, mean of {len(ks)} series"
    if manoeuvre in ("turn", "windup"):
        return (turn_damping_factor(points["nz"].to_numpy(float)),
                "kinematic: slope of n - 1/n over the n flown" + why)
    return 1.0, "kinematic: q = g (n - 1)/V" + why


#: Plausible k = (V/g) dq/dn per manoeuvre (pull-ups 1, a few per cent more when the averaging
#: window lets n fall; turns over 1-2 g about 1.5, over 1-1.5 g 1.67): outside, the pitch rate's
#: unit or the tables are likely wrong.
K_PLAUSIBLE = {"pullup": (0.9, 1.2), "turn": (1.2, 2.2), "windup": (1.2, 2.2)}


def combination_warnings(pullup_points: pd.DataFrame, k_pullup: tuple[float, str], turn_points: pd.DataFrame,
                         k_turn: tuple[float, str]) -> list[str]:
    """What would make :func:`neutral_point_from_manoeuvres` wrong, said: a k outside
    ``K_PLAUSIBLE`` (a pitch rate in deg/s read as rad/s, swapped tables), one k measured and the
    other kinematic (a pull-up's measured k is a few per cent above 1: mixing them moves h_n by
    about 0.1 (k_p error) × the damping term / (k_t − k_p)), and the two tables at different
    equivalent airspeeds, weights, altitudes or cg positions (M_q/μ_1 is per condition)."""
    from .points import dynamic_pressure_Pa

    out = []
    for name, (k, src), kind in (("pull-ups", k_pullup, "pullup"), ("turns", k_turn, "turn")):
        lo, hi = K_PLAUSIBLE[kind]
        if not lo <= k <= hi:
            out.append(f"the {name}' k = (V/g) dq/dn is {k:.3f}, outside the {lo:g}-{hi:g} a {name[:-1]} has ({src}): "
                       "check the pitch rate's unit (rad/s) and that the tables are not swapped")
    if k_pullup[1].split(":")[0] != k_turn[1].split(":")[0]:
        out.append(f"one k is measured and the other kinematic (pull-ups: {k_pullup[1]}; turns: {k_turn[1]}); "
                   "a measured pull-up k is a few per cent above 1 when n falls in the averaging window, so the "
                   "mixed pair biases h_n: give both tables q_rad_s, or neither")

    def mean(pts, col):
        return float(np.nanmean(pts[col].to_numpy(float))) if col in pts.columns else math.nan

    qp, qt = (float(np.nanmean(np.abs(dynamic_pressure_Pa(p)))) for p in (pullup_points, turn_points))
    checks = [("equivalent airspeed", math.sqrt(qp), math.sqrt(qt), 0.03, "%"),
              ("weight", mean(pullup_points, "weight_N"), mean(turn_points, "weight_N"), 0.03, "%"),
              ("altitude", mean(pullup_points, "h_m"), mean(turn_points, "h_m"), None, "m")]
    for what, a, b, rel, unit in checks:
        if not (math.isfinite(a) and math.isfinite(b)):
            continue
        if rel is not None and abs(a / b - 1) > rel:
            out.append(f"the tables' mean {what} differs by {100 * (a / b - 1):+.1f} % (more than {100 * rel:.0f} %): "
                       "the damping term M_q/mu_1 is per flight condition, so the combination assumes one")
        elif rel is None and abs(a - b) > 300.0:
            out.append(f"the tables' mean {what} differs by {a - b:+.0f} m (more than 300 m): the combination assumes "
                       "one flight condition")
    hp = sorted(set(np.round(pullup_points["cg_h"].to_numpy(float), 3)))
    ht = sorted(set(np.round(turn_points["cg_h"].to_numpy(float), 3)))
    if len(hp) != len(ht) or np.max(np.abs(np.array(hp) - np.array(ht))) > 0.01:
        out.append(f"the tables' cg positions differ (pull-ups {hp}, turns {ht}): each manoeuvre point is its own "
                   "line's zero, so the combination still holds, but check the loading")
    return out


def neutral_point_from_manoeuvres(pullup: ManoeuvreResult, k_pullup: float, turn: ManoeuvreResult,
                                  k_turn: float) -> dict:
    """The neutral points and the pitch-damping term from pull-ups and turns at the same cgs, speed,
    weight and altitude: with h_m = h_n − k M_q/μ_1 for each (k from :func:`pitch_rate_factor`),

        h_n = (k_t h_m,p − k_p h_m,t)/(k_t − k_p),     −M_q/μ_1 = (h_m,t − h_m,p)/(k_t − k_p)

    (and likewise h_n' from h_m', h_m'). Standard errors by the delta method, the two tests
    independent; 95 % intervals ± 1.96 se (normal: the Fieller intervals of the inputs are not
    carried through). Returns ``{"fixed": {...}, "free": {...} or None, "k_pullup", "k_turn"}``."""
    dk = k_turn - k_pullup
    if not (math.isfinite(dk) and abs(dk) > 0.1):
        raise InsufficientDataError(
            f"the turns' pitch rate per g (k = {k_turn:.3f}) is too close to the pull-ups' ({k_pullup:.3f}) to "
            "separate the static and damping terms; fly the turns and pull-ups over the same 1-2 g")
    out = {"k_pullup": k_pullup, "k_turn": k_turn}
    for which in ("fixed", "free"):
        p, t = getattr(pullup, which), getattr(turn, which)
        if p is None or t is None:
            out[which] = None
            continue
        h_n = (k_turn * p.h_n - k_pullup * t.h_n) / dk
        se_n = math.hypot(k_turn * p.se, k_pullup * t.se) / abs(dk)
        damp = (t.h_n - p.h_n) / dk
        se_d = math.hypot(p.se, t.se) / abs(dk)
        out[which] = {"h_n": h_n, "se": se_n, "ci95": (h_n - 1.96 * se_n, h_n + 1.96 * se_n),
                      "damping_term": damp, "damping_term_se": se_d,
                      "damping_term_ci95": (damp - 1.96 * se_d, damp + 1.96 * se_d),
                      "h_m_pullup": p.h_n, "h_m_pullup_se": p.se, "h_m_turn": t.h_n, "h_m_turn_se": t.se}
    return out


def combined_truth(pullup: ManoeuvreOutcome, turn: ManoeuvreOutcome, aircraft: str | None = None,
                   power_effects: bool | None = None) -> dict | None:
    """The truth of :func:`neutral_point_from_manoeuvres`: the same combination of the two tests'
    truth manoeuvre points, each with its truth's own k (mean over cg of (V/g) dq/dn of the
    linearised solutions); for the lab Jetstream with power effects off, the design h_n, h_n'
    beside it."""
    tp, tt = pullup.truth or {}, turn.truth or {}
    if tp.get("h_m") is None or tt.get("h_m") is None:
        return None

    def k_of(t):
        return float(np.mean([x["d_q_dn_rad_s_per_g"] * x["V_tas_m_s"] / G0_M_S2 for x in t["per_cg"]]))

    kp, kt = k_of(tp), k_of(tt)
    out = {"k_pullup": kp, "k_turn": kt}
    for which, key in (("fixed", "h_m"), ("free", "h_m_free")):
        if tp.get(key) is None or tt.get(key) is None:
            continue
        out[which] = {"h_n": (kt * tp[key] - kp * tt[key]) / (kt - kp), "damping_term": (tt[key] - tp[key]) / (kt - kp)}
    out["source"] = ("the two tests' truth manoeuvre points (JSBSim's linearisation, thrust held) combined the same "
                     "way, each with its own k")
    if aircraft == "jetstream" and power_effects is False:
        from lab.aircraft_design.jetstream import design_neutral_points

        dn = design_neutral_points()
        out["design"] = {"h_n": dn["h_n"], "h_n_free": dn["h_n_free"]}
        out["source"] += (f"; the design's power-off neutral points (eq 3.18, 3.26) are h_n {dn['h_n']:.4f}, "
                          f"h_n' {dn['h_n_free']:.4f}")
    return out


def run_manoeuvre(plan: ManoeuvrePlan, *, workers: int | None = None, progress=None) -> ManoeuvreOutcome:
    """Fly ``plan`` (:func:`fly_manoeuvre_campaign`), reduce it (:func:`reduce_manoeuvre`) and set
    the linearisation's truth beside it."""
    from lab import units as U

    from .pipeline import aircraft_geometry, controls_flown

    ac = Aircraft.load(plan.aircraft)
    geometry = aircraft_geometry(ac)
    controls, notes = controls_flown(ac, plan.controls, "manoeuvre point")
    cockpit = ac.cockpit_controller
    controller = plan.controller or cockpit.get("controller")
    n_limit = plan.limit_load_factor_g or cockpit.get("limit_load_factor_g")
    if controller and n_limit:
        from lab.modes.flying_qualities import stick_force_per_g_limits

        stick_force_per_g_limits(controller, 1.0, n_limit)      # the aircraft's lab.toml too, before flying
    camp = fly_manoeuvre_campaign(plan, workers=workers, progress=progress)
    if len(camp.points) == 0 and camp.failures:
        # no point flew: say why they failed, not what the empty table lacks (review: "no nz column")
        cgs = ", ".join(sorted({f"{f['cg_h']:.3f}" for f in camp.failures}))
        raise InsufficientDataError(f"no manoeuvre point flew: all {len(camp.failures)} failed (cg h = {cgs}); the "
                                    f"first: {camp.failures[0]['error']}")
    try:
        result = reduce_manoeuvre(camp.points, geometry, controls=controls)
    except InsufficientDataError as e:
        if not camp.failures:
            raise
        why = "; ".join(f"h = {f['cg_h']:.3f}, n = {f['load_factor']}: {f['error']}" for f in camp.failures[:3])
        raise InsufficientDataError(f"{e} ({len(camp.failures)} point(s) failed, e.g. {why})") from None
    truth = truth_from_campaign(camp)
    if plan.manoeuvre == "pullup":
        notes.append(_PER_G_NOTE)
    if plan.manoeuvre == "windup":
        notes.append(_windup_note(camp))
    if truth:
        n_for_k = (camp.points["nz"].to_numpy(float) if plan.manoeuvre == "windup" and len(camp.points)
                   else plan.load_factors)
        truth["range_note"] = _RANGE_NOTE + (" " + _turn_note(turn_damping_factor(n_for_k), True)
                                             if plan.manoeuvre in ("turn", "windup") else "")
    if any(t in ("piston", "electric", "turboprop") for t in ac.engine_types) and plan.power_effects is not False:
        truth["explanation"] = (_propeller_note(result, truth) if plan.manoeuvre != "windup"
                                else _PROPELLER_WINDUP_NOTE)
    from .pipeline import as_flown_loading

    weight_text, power_text = as_flown_loading(ac, plan.weight_kg, plan.power_effects, camp.points)
    conditions = {"aircraft": plan.aircraft, "altitude_ft": round(plan.altitude_m * U.M_TO_FT, 1),
                  "speed_kcas": round(plan.speed_cas_m_s * U.M_S_TO_KT, 2), "cg_h": list(plan.cg_h),
                  "load_factors_g": list(plan.load_factors), "weight_kg": weight_text,
                  "manoeuvre": _MANOEUVRE_TEXT[plan.manoeuvre](plan),
                  "manoeuvre_kind": plan.manoeuvre,
                  "power_effects": power_text, "noise": plan.noise, "turbulence": plan.turbulence,
                  "points_averaged_s": plan.average_s, "seed": plan.seed, "h_reference": ac.geometry.h_reference}
    if plan.manoeuvre == "windup":
        conditions["windup_rate_g_s"] = plan.windup_rate_g_s
    rating = rate_stick_force_per_g(result, camp.points, controller=controller, limit_load_factor_g=n_limit,
                                    limit_load_factor_source=(None if plan.limit_load_factor_g
                                                              else cockpit.get("limit_load_factor_source")),
                                    truth=truth, geometry=geometry, notes=notes)
    return ManoeuvreOutcome(result, camp.points, conditions, truth, camp.failures, notes, camp.histories, rating)


def rate_stick_force_per_g(result: ManoeuvreResult, points: pd.DataFrame, *, controller: str | None,
                           limit_load_factor_g: float | None, limit_load_factor_source: str | None = None,
                           truth: dict | None = None, geometry=None, notes: list | None = None) -> dict | None:
    """The stick force per g against MIL-F-8785C Table V (:mod:`lab.static.force_gradient`), or None
    (with a note in ``notes`` saying why) for a test without stick force or without the controller
    and limit load factor to rate it by."""
    from .force_gradient import assess_stick_force_per_g

    if result.stick_force_per_g is None or not len(result.stick_force_per_g):
        if controller and limit_load_factor_g and notes is not None:
            notes.append("The stick force per g is not rated against MIL-F-8785C Table V as asked: the test has no stick "
                         "force (a controls-fixed test, or no stick_force_N in the table)")
        return None
    if not controller or not limit_load_factor_g:
        if notes is not None:
            missing = [x for x, v in (("the cockpit controller (--controller wheel|centerstick)", controller),
                                      ("the limit load factor (--limit-load-factor N)", limit_load_factor_g)) if not v]
            notes.append("The stick force per g is not rated against MIL-F-8785C Table V: give "
                         + " and ".join(missing) + " (neither is known for this aircraft)" * (len(missing) == 2))
        return None
    return assess_stick_force_per_g(result, points, controller=controller, limit_load_factor_g=limit_load_factor_g,
                                    truth=truth, geometry=geometry, limit_load_factor_source=limit_load_factor_source)


_MANOEUVRE_TEXT = {
    "pullup": lambda plan: ("steady pull-up through the horizontal, q = g (n - 1)/V, tab held at its 1-g setting, "
                            "throttle re-trimmed for a steady speed"),
    "turn": lambda plan: ("level steady turn, bank arccos(1/n), q = (g/V)(n - 1/n) cos(theta), each n > 1 flown to "
                          "the right and to the left, tab held at its 1-g setting, throttle re-trimmed for a steady "
                          "speed"),
    "windup": lambda plan: (f"wind-up turn, one to the right and one to the left per cg: n wound up from 1 to "
                            f"{max(plan.load_factors):g} g at {plan.windup_rate_g_s:g} g/s, throttle fixed at the "
                            "1-g trim, speed held by descending (more bank), sideslip held at zero with the rudder, "
                            f"tab held at its 1-g setting; cut into {plan.average_s:g} s windows, each a point"),
}


def _windup_note(camp: ManoeuvreCampaign) -> str:
    """What the wind-up turns flew: their speed hold, the height they lost, their sideslip."""
    if not camp.histories:
        return "Wind-up turns: none was flown to the end (see the failures)."
    spread, lost, beta, reached = [], [], [], []
    for hst in camp.histories:
        nz = np.asarray(hst.get("nz", []), float)
        if len(nz) > 4:
            reached.append(float(np.max(np.convolve(nz, np.ones(4) / 4, mode="valid"))))   # 2 s means at 2 Hz
        t, V = np.asarray(hst["t_s"]), np.asarray(hst.get("V_cas_m_s", [math.nan]))
        ramp = np.asarray(hst["n_command"]) > 1.0 + 1e-6
        if ramp.sum() > 4 and len(V) == len(t):
            Vm = np.convolve(V[ramp], np.ones(4) / 4, mode="valid")       # 2 s means at 2 Hz, as the windows
            spread.append(100 * (np.nanmax(Vm) / np.nanmin(Vm) - 1))
        if "h_m" in hst:
            lost.append(hst["h_m"][0] - hst["h_m"][-1])
        if "beta_rad" in hst and ramp.any():
            beta.append(math.degrees(np.nanmax(np.abs(np.asarray(hst["beta_rad"])[ramp]))))
    aimed = max(camp.plan.load_factors)
    return ("Wind-up turns (throttle fixed, the speed held by descending): "
            + (f"the load factor reached {min(reached):.2f}-{max(reached):.2f} g over 2 s (aimed at {aimed:g} g); "
               if reached else "")
            + "the calibrated airspeed (2 s means) varied by "
            + (f"{max(spread):.1f} % at most over a wind-up" if spread else "(not recorded)")
            + (f", each turn lost {min(lost):.0f}-{max(lost):.0f} m of height" if lost else "")
            + (f", sideslip within {max(beta):.1f} deg" if beta else "")
            + ". Each point is a window of the continuous record, quasi-steady: its C_L and C_W are from its own "
              "speed, density and weight, and the pitch damping from its measured pitch rate (k = (V/g) dq/dn). The "
              "truth is the level turn's at the same n (the descent, a few degrees, changes cos(gamma) by under 0.5 %).")


def reduce_manoeuvre_data(path, geometry, *, column_map=None, loading=None, controls: str = "both",
                          manoeuvre: str = "pullup", controller: str | None = None,
                          limit_load_factor_g: float | None = None) -> ManoeuvreOutcome:
    """Reduce a table of measured pull-up (or steady-turn, ``manoeuvre="turn"``) points (no
    simulator): the static tables' format (``docs/static-data-format.md``) with ``nz`` varying within
    each cg series. The reduction is the same for both; ``manoeuvre`` names what the manoeuvre
    point means (a turn's lies aft of a pull-up's) in the report. With ``controller`` and
    ``limit_load_factor_g`` the stick force per g is rated against MIL-F-8785C Table V."""
    if (controller is None) != (limit_load_factor_g is None):
        raise SettingsError("the stick force per g is rated against MIL-F-8785C Table V by the cockpit controller and "
                            "the limit load factor together: give "
                            + ("--limit-load-factor N (the limit load factor n_L [g])" if controller is not None else
                               "--controller wheel|centerstick") + " as well, or neither")
    if controller is not None:
        from lab.modes.flying_qualities import stick_force_per_g_limits

        stick_force_per_g_limits(controller, 1.0, limit_load_factor_g)
    if manoeuvre not in MANOEUVRES:
        raise FlightConditionError(f"manoeuvre must be one of {', '.join(MANOEUVRES)}, got {manoeuvre!r}")
    from .pipeline import read_measured

    geo, loading, pts, controls, notes = read_measured(path, geometry, column_map=column_map, loading=loading,
                                                       controls=controls, fixed_only="manoeuvre point was",
                                                       blank_nz_is_level=False)
    result = reduce_manoeuvre(pts, geo, controls=controls)
    pts = pts[np.isfinite(pd.to_numeric(pts["nz"], errors="coerce").to_numpy(float))]   # as reduced (warned)
    conditions = {"data": str(path), "manoeuvre_kind": manoeuvre, "geometry": geo.to_dict(),
                  "column_map": None if column_map is None else str(column_map)}
    if manoeuvre in ("turn", "windup"):
        notes.append(_turn_note(turn_damping_factor(pts["nz"].to_numpy(float)), False))
    if manoeuvre == "windup":
        from .reduction import INSTRUMENT_COLUMN

        notes.append(f"Wind-up turn windows: the slopes are by instrumental variables on {INSTRUMENT_COLUMN} (the time "
                     "since each wind-up began)" if INSTRUMENT_COLUMN in pts.columns else
                     f"Wind-up turn windows without a {INSTRUMENT_COLUMN} column (the time since each wind-up began): "
                     "the slopes are least squares of η and C_H on C_L, which the gusts' load factor in each window "
                     "flattens in turbulence (on the lab's Jetstream h_m read 0.01-0.02 c̄ forward in light "
                     "turbulence); add the column to the table to have them read by instrumental variables")
    rating = rate_stick_force_per_g(result, pts, controller=controller, limit_load_factor_g=limit_load_factor_g,
                                    limit_load_factor_source="given" if limit_load_factor_g else None, notes=notes)
    return ManoeuvreOutcome(result, pts, conditions, None, [], notes, force_gradient=rating)
