"""Manoeuvres and recording: fly input signals from a trim and record canonical SI channels.

Inputs are :class:`lab.signals.Signal` objects applied as **increments from trim**, with amplitudes
in physical units in Cook's signs (surfaces [rad], throttle [0..1], tab [rad]). Surface increments
become command increments through the command-to-surface gain measured at the trim
(:mod:`lab.flight.controls`). The signals are pure functions of time, so the whole command history
is computed before the flight and the step loop only writes one number per active command and
reads the recorded properties: that keeps the lab close to the speed of a bare ``fdm.run()`` loop
(``benchmarks/bench_fly.py``).

The recorded JSBSim properties are converted to the canonical channels of :mod:`lab.records`
here, after the flight, vectorised: this is the one place a record's imperial values meet SI.
"""
from __future__ import annotations

import math
import operator
from array import array
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np
import pandas as pd

from .. import __version__
from .. import units as U
from ..errors import FlightConditionError, SignalError
from ..records import MAX_PROPELLER_CHANNELS, FlightRecord
from ..signals import INPUT_CHANNELS, Signal
from .aircraft import Aircraft
from .controls import (aileron_weights, angle_to_command, gain_command_increment, surface_map,
                       surface_reach_rad, total_command)
from .trim import TrimResult

__all__ = ["Input", "WingsLevelHold", "BankHold", "SpeedHold", "WindUpTurnPilot", "Turbulence", "fly",
           "RECORDED_PROPERTIES"]


@dataclass(frozen=True)
class Input:
    """A signal on one control channel (``"elevator"``, ``"aileron"``, ``"rudder"``, ``"throttle"``, ``"tab"``)."""

    channel: str
    signal: Signal

    def __post_init__(self):
        if self.channel not in INPUT_CHANNELS:
            raise SignalError(f"unknown input channel {self.channel!r}; valid: {', '.join(INPUT_CHANNELS)}")


@dataclass(frozen=True)
class WingsLevelHold:
    """Aileron hold of zero bank: Δξ = k_phi·φ + k_p·p [rad] (Cook signs: +ξ rolls left)."""

    k_phi: float = 0.5
    k_p: float = 0.15
    channel = "aileron"

    def command(self, phi_rad: float, p_rad_s: float, V_m_s: float, dt_s: float, state: dict) -> float:
        return self.k_phi * phi_rad + self.k_p * p_rad_s


@dataclass(frozen=True)
class BankHold:
    """Aileron holds of a bank, each released with the controls fixed at trim: over each
    ``(start_s, release_s, target_rad)`` of ``schedule``, Δξ = k_phi·(φ − φ_target) + k_p·p
    [rad]; 0 outside them (Cook signs: +ξ rolls left). The spiral test's "established bank and
    release"; pair each window with a :class:`lab.signals.HoldWindow` on the aileron so the record
    says when the releases were."""

    schedule: tuple
    k_phi: float = 0.5
    k_p: float = 0.15
    channel = "aileron"

    def __post_init__(self):
        try:
            sched = tuple((float(a), float(b), float(c)) for a, b, c in self.schedule)
        except (TypeError, ValueError):
            raise FlightConditionError(
                f"BankHold.schedule is a sequence of (start_s, release_s, target_rad), got {self.schedule!r}") from None
        last = -math.inf
        for a, b, c in sched:
            if not all(math.isfinite(v) for v in (a, b, c)) or not b > a or a < last:
                raise FlightConditionError(
                    f"BankHold.schedule's windows must be finite, each released after it starts and in time "
                    f"order without overlap; got {self.schedule!r}")
            last = b
        object.__setattr__(self, "schedule", sched)
        for name in ("k_phi", "k_p"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise FlightConditionError(f"BankHold.{name} must be a finite number, got {v!r}")

    def command(self, phi_rad: float, p_rad_s: float, V_m_s: float, dt_s: float, state: dict) -> float:
        t = state.get("t_s", 0.0)
        state["t_s"] = t + dt_s
        for a, b, target in self.schedule:
            if a <= t < b:
                return self.k_phi * (phi_rad - target) + self.k_p * p_rad_s
        return 0.0


@dataclass(frozen=True)
class SpeedHold:
    """Throttle PI hold of the trim true airspeed: Δthrottle = −k_p ΔV − k_i ∫ΔV dt [1/(m/s)]."""

    k_p: float = 0.05
    k_i: float = 0.01
    channel = "throttle"

    def command(self, phi_rad: float, p_rad_s: float, V_m_s: float, dt_s: float, state: dict) -> float:
        err = V_m_s - state["V0_m_s"]
        state["integral"] = state.get("integral", 0.0) + err * dt_s
        return -self.k_p * err - self.k_i * state["integral"]


@dataclass(frozen=True)
class WindUpTurnPilot:
    """A wind-up turn flown as a test pilot flies it: throttle fixed, the load factor wound up
    steadily with the elevator while the airspeed is held by letting the nose down (more bank), the
    sideslip held at zero with the rudder.

    From ``start_s`` the load factor aimed at rises linearly from ``n_start`` to ``n_end`` [g] over
    ``ramp_s`` and is held there. Three loops, increments from trim in Cook's signs [rad]:

    * elevator, the expected elevator per g as feed-forward and PI on the load factor:
      Δη = g_η (n_c − n_start) − (k_n e + k_ni ∫e dt), e = n_c − n_z [g] (pull for more n: trailing
      edge up, negative η);
    * aileron, the bank: Δξ = k_phi (φ − φ_c) + k_p p, φ_c = s (arccos(1/n_c) + c), the level turn's
      bank for the n aimed at plus a speed correction c = k_v ΔV + k_vi ∫ΔV dt − k_vd V̇ held within
      ±``bank_margin_rad`` (ΔV = V_0 − V [m/s], V through a ``tau_v_s`` filter: a pilot does not
      chase the gusts; more bank, the nose drops and the speed comes back); s = +1 to the right,
      −1 to the left;
    * rudder, PI on the sideslip through a ``tau_beta_s`` filter: Δζ = −(k_beta β + k_betai ∫β dt)
      (+ζ yaws left).

    The loops answer the gusts, so the elevator of a window carries them: the reduction reads the
    slopes by instrumental variables on the time since the wind-up began
    (:data:`lab.static.reduction.INSTRUMENT_COLUMN`), which the gusts do not move. Gains are the
    lab's for its light and commuter aircraft (the Jetstream at 160 KCAS holds its speed within 1 %
    over 1-2 g in 40 s in still air; ``tests/test_manoeuvre.py``).
    """

    n_end: float
    ramp_s: float
    start_s: float = 2.0
    n_start: float = 1.0
    direction: float = 1.0
    #: feed-forward [rad/g]: the elevator per g the pilot expects (e.g. the linearisation's), so the
    #: PI only trims the rest (review: without it the pa28's n lagged the wind-up by 0.1-0.25 g)
    elevator_per_g_rad: float = 0.0
    k_n: float = 0.02
    k_ni: float = 0.06
    k_phi: float = 0.5
    k_p: float = 0.15
    k_v: float = 0.08
    k_vi: float = 0.01
    k_vd: float = 0.3
    tau_v_s: float = 2.0
    bank_margin_rad: float = 0.26
    k_beta: float = 1.0
    k_betai: float = 0.5
    tau_beta_s: float = 0.5
    channels = ("elevator", "aileron", "rudder")

    def __post_init__(self):
        for name in ("n_end", "ramp_s", "start_s", "n_start", "direction", "elevator_per_g_rad", "k_n", "k_ni",
                     "k_phi", "k_p", "k_v", "k_vi", "k_vd", "tau_v_s", "bank_margin_rad", "k_beta", "k_betai",
                     "tau_beta_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise FlightConditionError(f"WindUpTurnPilot.{name} must be a finite number, got {v!r}")
        if not self.n_end > self.n_start >= 1.0 or not self.ramp_s > 0 or self.start_s < 0:
            raise FlightConditionError(
                f"a wind-up turn winds the load factor up from n_start >= 1 to n_end > n_start over ramp_s > 0 "
                f"from start_s >= 0; got n_start {self.n_start}, n_end {self.n_end}, ramp_s {self.ramp_s}, "
                f"start_s {self.start_s}")
        if self.direction not in (1.0, -1.0):
            raise FlightConditionError(f"WindUpTurnPilot.direction is +1 (right) or -1 (left), got {self.direction!r}")
        if not (self.tau_v_s > 0 and self.tau_beta_s > 0 and self.bank_margin_rad >= 0):
            raise FlightConditionError("WindUpTurnPilot's filter time constants must be > 0 and its bank margin >= 0")

    def load_factor_command(self, t_s):
        """n_c(t) [g]: the load factor aimed at."""
        frac = np.clip((np.asarray(t_s, float) - self.start_s) / self.ramp_s, 0.0, 1.0)
        return self.n_start + (self.n_end - self.n_start) * frac

    def commands(self, m: dict, dt_s: float, st: dict) -> tuple[float, float, float]:
        """(Δη, Δξ, Δζ) [rad] from the measurements ``m`` (SI: ``t_s``, ``nz``, ``phi_rad``,
        ``p_rad_s``, ``V_m_s``, ``beta_rad``) and the loop states ``st``."""
        t = m["t_s"]
        frac = min(max((t - self.start_s) / self.ramp_s, 0.0), 1.0)
        n_c = self.n_start + (self.n_end - self.n_start) * frac
        e = n_c - m["nz"]
        st["i_n"] = st.get("i_n", 0.0) + e * dt_s
        d_eta = self.elevator_per_g_rad * (n_c - self.n_start) - (self.k_n * e + self.k_ni * st["i_n"])
        V = m["V_m_s"]
        V0 = st.setdefault("V0_m_s", V)
        Vf = st.get("V_f", V)
        Vf_new = Vf + (V - Vf) * min(1.0, dt_s / self.tau_v_s)
        vdot = (Vf_new - Vf) / dt_s
        st["V_f"] = Vf_new
        dV = V0 - Vf_new
        st["i_v"] = st.get("i_v", 0.0) + dV * dt_s
        corr = self.k_v * dV + self.k_vi * st["i_v"] - self.k_vd * vdot
        corr = min(self.bank_margin_rad, max(-self.bank_margin_rad, corr))
        phi_c = self.direction * (math.acos(1.0 / n_c) + corr)
        d_xi = self.k_phi * (m["phi_rad"] - phi_c) + self.k_p * m["p_rad_s"]
        b = st.get("beta_f", 0.0)
        b += (m["beta_rad"] - b) * min(1.0, dt_s / self.tau_beta_s)
        st["beta_f"] = b
        st["i_b"] = st.get("i_b", 0.0) + b * dt_s
        d_zeta = -(self.k_beta * b + self.k_betai * st["i_b"])
        return d_eta, d_xi, d_zeta


#: The longest flight :func:`fly` records [s] (a 4-hour record at 120 Hz is 1.7 M rows per channel).
MAX_DURATION_S = 4 * 3600.0

_LCG_MODULUS = 2**31 - 1
#: The mean wind [ft/s] left along the flight path so that JSBSim's turbulence axes follow it
#: (:func:`_align_turbulence_axes`): a millionth of a millimetre per second.
_TURBULENCE_AXIS_WIND_FPS = 1e-9


def _align_turbulence_axes(f) -> None:
    """Point JSBSim's turbulence axes along the aircraft's heading.

    JSBSim's MIL-F-8785C model (``FGWinds::Turbulence``, Yeager's formulation) generates the gusts
    in axes whose x is the flight path: the pitch and yaw gusts are made from the rates of the
    vertical and lateral gusts (q_g from ẇ_g, r_g from v̇_g) as an aircraft flying along that x
    meets them. It points that x by the mean wind's azimuth ψ_w, rotating by −ψ_w (north
    = cos ψ_w ξ_u + sin ψ_w ξ_v, east = −sin ψ_w ξ_u + cos ψ_w ξ_v, the rotary gusts alike), so
    x lies at azimuth −ψ_w. In still air ψ_w is ``atan2`` of the round-off wind the trim leaves
    (measured −1.1e-13 north, 3e-17 east ft/s on the jetstream, −7.8e-12, 2.8e-17 on the c172p:
    ψ_w = π), and its sign set the sign of q_g against ẇ_g (records of one seed correlating +0.54
    and −0.54 with it) and of r_g against v_g: a change as small as the propeller's tables
    flipped it. Here the round-off wind is replaced by :data:`_TURBULENCE_AXIS_WIND_FPS` at
    azimuth −ψ, so that x is the heading ψ (JSBSim keeps ψ_w when the wind is exactly zero and
    resets it to 0 when it is set then: hence a wind, not zero). Measured (c172p, 30 s, one seed)
    at headings 0°, 90°, 120° and 200°: q_g correlates +0.385 with ẇ_g and r_g +0.461 with the
    lateral gust's rate, and the gusts along and across the path have rms 1.94 and 2.13 m/s, at
    every heading to the third digit (axes turned by +ψ instead, at 120°: −0.22, −0.25, 2.67 and
    1.06 m/s).

    Whether JSBSim's signs are physical is its convention, kept: the aerodynamics see q − q_g
    and r − r_g, and its q_g = +F ẇ_g/V, r_g = +F v̇_g/V take the same sign, where Etkin's
    q_g = −∂w_g/∂x, r_g = +∂v_g/∂x take opposite ones (a frozen field flown along x)."""
    psi = float(f["attitude/psi-rad"])
    f["atmosphere/wind-down-fps"] = 0.0
    f["atmosphere/wind-north-fps"] = _TURBULENCE_AXIS_WIND_FPS * math.cos(psi)
    f["atmosphere/wind-east-fps"] = -_TURBULENCE_AXIS_WIND_FPS * math.sin(psi)
    f["atmosphere/psiw-rad"] = (-psi) % (2 * math.pi)


#: Recorded surface properties (keys of :data:`RECORDED_PROPERTIES` / ``_OPTIONAL_PROPERTIES``)
#: re-timed to the record interval they act over (see :func:`fly`).
_SURFACE_KEYS = ("elev", "rud", "flap", "ail_l", "ail_r", "ail", "tab")


#: Turbulence level -> JSBSim's MIL-F-8785C probability-of-exceedance index (FGWinds: "3 = light,
#: 4 = moderate, 6 = severe"; indices 1 and 2, probabilities 2e-1 and 1e-1, are below light and
#: vanish above 7500 ft). Light at 4000 ft: sigma_u,w = 2.2 m/s (7.4 ft/s, Figure 7 of the spec).
TURBULENCE_LEVELS: dict[str, int] = {"light": 3, "moderate": 4, "severe": 6}


@dataclass(frozen=True)
class Turbulence:
    """JSBSim's MIL-F-8785C turbulence (its Dryden "milspec" form), off unless given.

    Parameters
    ----------
    wind_at_20ft_m_s : float
        Wind speed at 20 ft AGL [m/s] (sets the intensity below 1000 ft AGL; the spec's light,
        moderate and severe turbulence are 15, 30 and 45 kt).
    severity : int
        MIL-F-8785C probability-of-exceedance index (above 2000 ft AGL): 3 light, 4 moderate,
        6 severe [-] (:data:`TURBULENCE_LEVELS`; :meth:`level` builds one by name).
    """

    wind_at_20ft_m_s: float = 15.0 * U.KT_TO_M_S
    severity: int = 3

    @classmethod
    def level(cls, name: str) -> "Turbulence":
        """``light``, ``moderate`` or ``severe`` turbulence (:data:`TURBULENCE_LEVELS`)."""
        try:
            sev = TURBULENCE_LEVELS[name]
        except KeyError:
            raise FlightConditionError(f"unknown turbulence level {name!r}; levels: {', '.join(TURBULENCE_LEVELS)}") from None
        return cls(wind_at_20ft_m_s={"light": 15.0, "moderate": 30.0, "severe": 45.0}[name] * U.KT_TO_M_S, severity=sev)

    def describe(self) -> dict:
        return {"model": "MIL-F-8785C (JSBSim milspec, Dryden form)", "wind_at_20ft_m_s": self.wind_at_20ft_m_s, "severity": self.severity}


#: Raw JSBSim properties recorded each sample: (key, property). Converted after the flight.
RECORDED_PROPERTIES: tuple[tuple[str, str], ...] = (
    ("vt", "velocities/vt-fps"), ("vc", "velocities/vc-kts"), ("ve", "velocities/ve-kts"),
    ("mach", "velocities/mach"), ("alpha", "aero/alpha-rad"), ("beta", "aero/beta-rad"),
    ("u", "velocities/u-aero-fps"), ("v", "velocities/v-aero-fps"), ("w", "velocities/w-aero-fps"),
    ("p", "velocities/p-rad_sec"), ("q", "velocities/q-rad_sec"), ("r", "velocities/r-rad_sec"),
    ("phi", "attitude/phi-rad"), ("theta", "attitude/theta-rad"), ("psi", "attitude/psi-rad"),
    ("gamma", "flight-path/gamma-rad"), ("h", "position/h-sl-ft"), ("hdot", "velocities/h-dot-fps"),
    ("fbx", "forces/fbx-total-lbs"), ("fby", "forces/fby-total-lbs"), ("fbz", "forces/fbz-total-lbs"),
    ("pdot", "accelerations/pdot-rad_sec2"), ("qdot", "accelerations/qdot-rad_sec2"),
    ("rdot", "accelerations/rdot-rad_sec2"), ("rho", "atmosphere/rho-slugs_ft3"), ("qbar", "aero/qbar-psf"),
    ("elev", "fcs/elevator-pos-rad"), ("rud", "fcs/rudder-pos-rad"), ("flap", "fcs/flap-pos-rad"),
)
_OPTIONAL_PROPERTIES = (
    ("ail_l", "fcs/left-aileron-pos-rad"), ("ail_r", "fcs/right-aileron-pos-rad"), ("ail", "fcs/aileron-pos-rad"),
    ("tab", "fcs/tab-pos-rad"), ("stick", "fcs/stick-force-N"), ("ch", "fcs/hinge-moment-coeff"),
)
#: the turbulence itself, recorded (full channel set) when a flight flies turbulence: simulator truth
#: for studies of what the gusts do to an identification (``p_gust_rad_s`` ... ``gust_down_m_s``)
_GUST_PROPERTIES = (
    ("pg", "atmosphere/p-turb-rad_sec"), ("qg", "atmosphere/q-turb-rad_sec"), ("rg", "atmosphere/r-turb-rad_sec"),
    ("ug_n", "atmosphere/turb-north-fps"), ("ug_e", "atmosphere/turb-east-fps"), ("ug_d", "atmosphere/turb-down-fps"),
)
#: the properties read each step when ``channels="basic"`` (the benchmark's set): 17 reads give 26
#: channels, V, alpha and beta following exactly from the air-relative u, v, w
_BASIC = {"u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "fbx", "fby", "fbz", "elev", "rud",
          "ail_l", "ail_r"}
#: mass changes only by fuel burn: read at ~50 instants of a flight and interpolated linearly
_MASS_PROPERTY = "inertia/mass-slugs"


def _surface_channels(ac: Aircraft, raw: dict, sm) -> dict:
    out = {}
    if "elev" in raw:
        out["elevator_rad"] = sm.sign["elevator"] * raw["elev"]
    if "rud" in raw:
        out["rudder_rad"] = sm.sign["rudder"] * raw["rud"]
    if "ail_l" in raw and "ail_r" in raw:
        wl, wr = aileron_weights(ac) or (0.5, -0.5)
        out["aileron_rad"] = sm.sign["aileron"] * (wl * raw["ail_l"] + wr * raw["ail_r"])
    elif "ail_l" in raw:
        out["aileron_rad"] = sm.sign["aileron"] * raw["ail_l"]
    elif "ail" in raw:
        out["aileron_rad"] = sm.sign["aileron"] * raw["ail"]
    return out


def _convert(ac: Aircraft, raw: dict, sm) -> dict:
    """JSBSim's recorded properties -> canonical SI channels (the record boundary)."""
    ft, kt = U.FT_TO_M, U.KT_TO_M_S
    ch: dict[str, np.ndarray] = {}
    simple = {"vt": ("V_tas_m_s", ft), "vc": ("V_cas_m_s", kt), "ve": ("V_eas_m_s", kt), "mach": ("mach", 1.0),
              "alpha": ("alpha_rad", 1.0), "beta": ("beta_rad", 1.0), "u": ("u_m_s", ft), "v": ("v_m_s", ft),
              "w": ("w_m_s", ft), "p": ("p_rad_s", 1.0), "q": ("q_rad_s", 1.0), "r": ("r_rad_s", 1.0),
              "phi": ("phi_rad", 1.0), "theta": ("theta_rad", 1.0), "psi": ("psi_rad", 1.0),
              "gamma": ("gamma_rad", 1.0), "h": ("h_m", ft), "hdot": ("hdot_m_s", ft),
              "pdot": ("pdot_rad_s2", 1.0), "qdot": ("qdot_rad_s2", 1.0), "rdot": ("rdot_rad_s2", 1.0),
              "rho": ("rho_kg_m3", U.SLUG_FT3_TO_KG_M3), "qbar": ("qbar_Pa", U.PSF_TO_PA),
              "flap": ("flap_rad", 1.0), "tab": ("tab_rad", 1.0), "stick": ("stick_force_N", 1.0),
              "ch": ("hinge_moment_coeff", 1.0), "pg": ("p_gust_rad_s", 1.0), "qg": ("q_gust_rad_s", 1.0),
              "rg": ("r_gust_rad_s", 1.0), "ug_n": ("gust_north_m_s", ft), "ug_e": ("gust_east_m_s", ft),
              "ug_d": ("gust_down_m_s", ft)}
    for k, (name, fac) in simple.items():
        if k in raw:
            ch[name] = raw[k] * fac
    if "psi_rad" in ch and len(ch["psi_rad"]) > 1:
        # JSBSim's heading wraps at 0/2π: a record flown about north jumped by 6.283 rad between
        # samples (review). Recorded continuous instead, from the first sample's [0, 2π) value
        ch["psi_rad"] = np.unwrap(ch["psi_rad"])
    if "vt" not in raw and {"u", "v", "w"} <= raw.keys():
        vt = np.sqrt(raw["u"] ** 2 + raw["v"] ** 2 + raw["w"] ** 2)
        raw = {**raw, "vt": vt, "alpha": np.arctan2(raw["w"], raw["u"]),
               "beta": np.arcsin(np.clip(raw["v"] / np.where(vt > 0, vt, 1.0), -1.0, 1.0))}
        ch["V_tas_m_s"], ch["alpha_rad"], ch["beta_rad"] = raw["vt"] * ft, raw["alpha"], raw["beta"]
    if "mass" in raw:
        m_slug = raw["mass"]
        ch["mass_kg"] = m_slug * U.SLUG_TO_KG
        ch["weight_N"] = ch["mass_kg"] * U.G0_M_S2
        # specific force at the cg (what an accelerometer senses): non-gravitational force / mass
        for k, name in (("fbx", "ax_m_s2"), ("fby", "ay_m_s2"), ("fbz", "az_m_s2")):
            if k in raw:
                ch[name] = raw[k] / m_slug * ft
        if "az_m_s2" in ch:
            ch["nx"] = ch["ax_m_s2"] / U.G0_M_S2
            ch["ny"] = ch["ay_m_s2"] / U.G0_M_S2
            ch["nz"] = -ch["az_m_s2"] / U.G0_M_S2
    for e in range(MAX_PROPELLER_CHANNELS):
        if f"prop{e}" in raw:
            ch[f"prop_speed_{e}_rad_s"] = raw[f"prop{e}"] * U.RPM_TO_RAD_S
    ch.update(_surface_channels(ac, raw, sm))
    return ch


def _check_inputs_fit(ins, duration_s: float, sim_rate_hz: float) -> None:
    """Inputs the flight cannot fly as asked are refused (review: a sweep to 200 Hz at a 120 Hz
    simulation, an input starting after the flight ends or before it starts had all been accepted)."""
    for i in ins:
        d = i.signal.describe() if hasattr(i.signal, "describe") else {}
        start = d.get("start_s")
        what = f"the {d.get('kind', 'input')} on the {i.channel}"
        if start is not None and start < 0:
            raise SignalError(f"{what} starts at {start:g} s, before the flight (t = 0 is the trim): give start_s >= 0")
        if start is not None and start >= duration_s:
            raise SignalError(f"{what} starts at {start:g} s, after the {duration_s:g} s flight ends: start it earlier "
                              "or fly longer")
        freqs = [d[k] for k in ("f_start_hz", "f_end_hz") if d.get(k) is not None] + list(d.get("frequencies_hz") or [])
        if freqs and max(freqs) >= 0.5 * sim_rate_hz:
            raise SignalError(f"{what} reaches {max(freqs):g} Hz, at or above half the simulation rate "
                              f"({0.5 * sim_rate_hz:g} Hz): the simulator cannot fly it; keep it below that "
                              f"(under {0.25 * sim_rate_hz:g} Hz, a quarter of the rate, it is drawn cleanly)")


def fly(ac: Aircraft, trim_result: TrimResult, inputs: Sequence[Input] | Iterable[tuple[str, Signal]] = (),
        duration_s: float = 10.0, *, rate_hz: float | None = None, holds: Sequence = (),
        channels: str = "all", turbulence: Turbulence | None = None, measurement=None, seed: int = 0,
        freeze_fuel: bool = False, initial_properties: dict | None = None,
        progress: Callable[[float], None] | None = None) -> FlightRecord:
    """Fly ``inputs`` from the trim the aircraft is in and return the record.

    Parameters
    ----------
    ac : Aircraft
        Trimmed by :func:`lab.flight.trim.trim` with ``trim_result`` (the simulator is in that state).
    trim_result : TrimResult
    inputs : sequence of Input or (channel, Signal)
        Increments from trim; several on one channel add.
    duration_s : float
        Record length [s].
    rate_hz : float, optional
        Recording rate [Hz]; a divisor of the simulation rate (default: every step, 1/dt).
    holds : sequence of WingsLevelHold / BankHold / SpeedHold / WindUpTurnPilot
        Simple feedback holds for long records (their commands add to the inputs); a
        WindUpTurnPilot flies the elevator, aileron and rudder of a wind-up turn.
    channels : {"all", "basic"}
        ``"basic"`` records ~20 channels (the benchmark's set).
    turbulence : Turbulence, optional
        JSBSim turbulence, seeded with ``seed``. With ``channels="all"`` the record then also holds
        the gusts flown through (simulator truth: ``p_gust_rad_s``, ``q_gust_rad_s``, ``r_gust_rad_s``,
        ``gust_north_m_s``, ``gust_east_m_s``, ``gust_down_m_s``).
    measurement : lab.sensors.MeasurementModel, optional
        Applied to the truth record after the flight.
    seed : int
        Seeds turbulence (and is recorded).
    freeze_fuel : bool
        Hold the weight constant (no fuel burn).
    initial_properties : dict, optional
        JSBSim properties written just before the first step (e.g. a control-circuit friction
        state: where in its band the stick force starts).
    progress : callable(fraction), optional
        Called about 50 times during the flight.

    Returns
    -------
    FlightRecord
        Time from 0 at the trim; the first row is the trimmed state. Surface positions in each
        row are those acting over the row's interval (zero-order hold): at the full rate the
        surface read with the row (it drives the next step), in decimated rows the mean over the
        row's interval. A command acts one step late (``*_cmd_rad`` are the commands as given).
    """
    if turbulence is not None:
        # JSBSim's turbulence filters keep their state across flights: rebuild the simulator and
        # trim again, so a seed gives the same gusts whatever was flown before
        from .trim import trim as _trim

        ac.reload()
        trim_result = _trim(ac, trim_result.condition, **trim_result.request)
    f = ac.fdm
    dt = f.get_delta_t()
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise FlightConditionError(f"duration must be a positive number of seconds, got {duration_s!r}")
    if duration_s > MAX_DURATION_S:
        raise FlightConditionError(
            f"duration {duration_s:g} s is longer than one flight the lab records ({MAX_DURATION_S:g} s, "
            f"{MAX_DURATION_S / 3600:g} h: at the simulation rate its record would not fit in memory); fly shorter "
            "records (a phugoid needs minutes, not hours)")
    sim_rate = 1.0 / dt
    if rate_hz is None:
        every = 1
    else:
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
            raise FlightConditionError(f"recording rate must be a positive number of Hz, got {rate_hz!r} "
                                       f"(e.g. {sim_rate:.0f}, {sim_rate / 2:.0f}, {sim_rate / 4:.0f} Hz)")
        every = int(round(sim_rate / rate_hz))
        if every < 1 or abs(sim_rate / every - rate_hz) > 1e-6 * rate_hz:
            raise FlightConditionError(
                f"recording rate {rate_hz} Hz must divide the simulation rate {sim_rate:.6g} Hz "
                f"(e.g. {sim_rate:.0f}, {sim_rate / 2:.0f}, {sim_rate / 4:.0f} Hz)")
    n_steps = int(round(duration_s / dt))
    # command k applies during the step from k*dt to (k+1)*dt; one more point gives the command
    # in force at the last recorded instant too
    t_grid = np.arange(n_steps + 1) * dt
    ins = [i if isinstance(i, Input) else Input(*i) for i in inputs]
    _check_inputs_fit(ins, duration_s, sim_rate)
    sm = surface_map(ac)
    trim_controls = trim_result.controls

    # ---- input increments per channel (physical units, Cook signs) and command histories
    deltas: dict[str, np.ndarray] = {}
    for i in ins:
        deltas[i.channel] = deltas.get(i.channel, 0.0) + np.asarray(i.signal(t_grid), dtype=float)
    commands: dict[str, np.ndarray] = {}  # JSBSim property -> absolute command, n_steps + 1 values
    saturated = []
    for channel, delta in deltas.items():
        if channel in ("elevator", "aileron", "rudder"):
            prop = sm.command[channel]
            now = total_command(ac, sm, channel)
            raw_cmd = f[prop] + angle_to_command(sm, channel, delta, now)
            lo, hi = surface_reach_rad(sm, channel, now)
            past = (np.abs(raw_cmd) > 1.0 + 1e-12) | (delta < lo - 1e-9) | (delta > hi + 1e-9)
            if np.any(past):
                saturated.append(f"the {channel} input asks for more than the surface gives: its command is held at "
                                 f"its stop for {100 * np.mean(past):.0f} % of the flight "
                                 f"(the record's {channel}_rad is what flew, {channel}_cmd_rad what was asked)")
            commands[prop] = np.clip(raw_cmd, -1.0, 1.0)
        elif channel == "throttle":
            raw_thr = trim_controls["throttle"] + delta
            if np.any((raw_thr > 1.0 + 1e-12) | (raw_thr < -1e-12)):
                saturated.append(f"the throttle input leaves 0..1 from the trim's {trim_controls['throttle']:.3f}: it "
                                 f"is held at its stop for {100 * np.mean((raw_thr > 1) | (raw_thr < 0)):.0f} % of "
                                 "the flight (the record's throttle is what was flown)")
            hist = np.clip(raw_thr, 0.0, 1.0)
            for e in range(ac.engine_count):
                commands[f"fcs/throttle-cmd-norm[{e}]"] = hist
        elif channel == "tab":
            if not ac.has_tab:
                raise SignalError(f"{ac.name} has no trim tab: a tab input does not apply")
            commands["fcs/tab-cmd-rad"] = f["fcs/tab-cmd-rad"] + delta
    cmd_nodes = [(ac.node(p).set_double_value, h.tolist()) for p, h in commands.items()]

    # ---- environment
    if turbulence is not None:
        # JSBSim's generator is a minimal-standard LCG (modulus 2^31 - 1) that replaces a zero
        # seed by 1, so seeds 0 and 1 gave the same gusts: map every seed into 1 .. 2^31 - 2
        jsb_seed = int(seed) % (_LCG_MODULUS - 1) + 1
        f["simulation/randomseed"] = jsb_seed
        f["atmosphere/randomseed"] = jsb_seed
        f["atmosphere/turb-type"] = 3
        f["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = turbulence.wind_at_20ft_m_s * U.M_TO_FT
        f["atmosphere/turbulence/milspec/severity"] = int(turbulence.severity)
        _align_turbulence_axes(f)
    else:
        f["atmosphere/turb-type"] = 0
    if freeze_fuel:
        f["propulsion/fuel_freeze"] = 1

    # ---- recording set
    keys, props = [], []
    gusts = _GUST_PROPERTIES if turbulence is not None and channels != "basic" else ()
    # the propellers' speeds: engine states that a twin's yaw couples with (a yaw rate changes the
    # two propellers' inflow in opposite senses); recorded with the full channel set
    n_props = min(ac.engine_count, MAX_PROPELLER_CHANNELS) if channels != "basic" else 0
    props_rpm = tuple((f"prop{e}", f"propulsion/engine[{e}]/propeller-rpm") for e in range(n_props))
    for k, p in RECORDED_PROPERTIES + _OPTIONAL_PROPERTIES + gusts + props_rpm:
        if channels == "basic" and k not in _BASIC:
            continue
        if ac.has(p):
            keys.append(k)
            props.append(p)
    getters = [ac.node(p).get_double_value for p in props]
    buf = array("d")
    record_row = buf.extend
    call = operator.call
    record_row(map(call, getters))
    # surfaces read every step when rows are decimated: a row holds their mean over its interval
    srf_keys = [k for k in keys if k in _SURFACE_KEYS] if every > 1 else []
    srf_getters = [getters[keys.index(k)] for k in srf_keys]
    srf_buf = array("d")
    srf_row = srf_buf.extend
    srf_row(map(call, srf_getters))

    for prop, value in (initial_properties or {}).items():
        ac.node(prop).set_double_value(float(value))
    mass_node = ac.node(_MASS_PROPERTY).get_double_value
    mass_t, mass_v = [0.0], [mass_node()]

    # ---- the step loop (kept minimal: see the module docstring)
    run = f.run
    if holds:
        _fly_with_holds(ac, holds, commands, getters, record_row, n_steps, every, dt, trim_result, sm, progress,
                        srf_row if srf_getters else None, srf_getters)
        mass_t.append(n_steps * dt)
        mass_v.append(mass_node())
    else:
        chunk = max(1, n_steps // 50)
        i = 0
        while i < n_steps:
            j = min(n_steps, i + chunk)
            if every == 1:
                for k in range(i, j):
                    for setter, hist in cmd_nodes:
                        setter(hist[k])
                    run()
                    record_row(map(call, getters))
            elif srf_getters:
                for k in range(i, j):
                    for setter, hist in cmd_nodes:
                        setter(hist[k])
                    run()
                    srf_row(map(call, srf_getters))
                    if (k + 1) % every == 0:
                        record_row(map(call, getters))
            else:
                for k in range(i, j):
                    for setter, hist in cmd_nodes:
                        setter(hist[k])
                    run()
                    if (k + 1) % every == 0:
                        record_row(map(call, getters))
            i = j
            mass_t.append(i * dt)
            mass_v.append(mass_node())
            if progress is not None:
                progress(i / n_steps)
    if turbulence is not None:
        f["atmosphere/turb-type"] = 0
    if freeze_fuel:
        f["propulsion/fuel_freeze"] = 0

    arr = np.frombuffer(buf, dtype=float).reshape(-1, len(getters))
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise FlightConditionError(
            f"the flight of {ac.name} diverged (non-finite state) at t = {bad * every * dt:.2f} s: "
            "reduce the input amplitude or the duration")
    raw = {k: arr[:, j] for j, k in enumerate(keys)}
    t = np.arange(arr.shape[0]) * every * dt
    if srf_getters:
        # JSBSim runs the FCS after propagating, so a surface read after step k is the one that
        # drives the step from t_k to t_k+1 (measured: the as-flown model reproduces the recorded
        # pitch rate to 0.7 % rms with it, and lags it by a step with the surface read a step
        # later). A decimated row k stands for the record interval [t_k, t_k+1): it holds the mean
        # of the surfaces acting over that interval, the zero-order-hold value of the same
        # integral. Point samples instead put a step input up to one record interval late: the
        # c172p short period came out 6 % fast (ζ +0.05) at 60 Hz from 960 Hz steps.
        full = np.frombuffer(srf_buf, dtype=float).reshape(-1, len(srf_getters))
        n_rows = arr.shape[0]
        csum = np.vstack([np.zeros((1, full.shape[1])), np.cumsum(full, axis=0)])
        lo = np.arange(n_rows) * every
        hi = np.minimum(lo + every, full.shape[0])
        means = (csum[hi] - csum[lo]) / (hi - lo)[:, None]
        for j, k in enumerate(srf_keys):
            raw[k] = means[:, j]
    raw["mass"] = np.interp(t, mass_t, mass_v)
    data = _convert(ac, raw, sm)
    # the commands in force at each recorded instant (Cook signs; a speed hold's throttle as flown, the
    # surface holds' and pilot's in the surfaces' own channels, not in the *_cmd_rad ones)
    thr = commands.get("fcs/throttle-cmd-norm[0]")
    data["throttle"] = thr[::every] if thr is not None else np.full(len(t), trim_controls["throttle"])
    for channel, delta in deltas.items():
        if channel in ("elevator", "aileron", "rudder"):
            data[f"{channel}_cmd_rad"] = trim_controls[f"{channel}_rad"] + delta[::every]
    names = list(data)
    frame = pd.DataFrame(np.column_stack([data[k] for k in names]), columns=names,
                         index=pd.Index(t, name="t_s"), copy=False)
    meta = _meta(ac, trim_result, ins, duration_s, dt, every, seed, turbulence, holds, freeze_fuel)
    if saturated:
        meta["warnings"] = saturated
    rec = FlightRecord(frame, meta)
    if measurement is not None:
        rec = measurement.apply(rec)
    return rec


def _fly_with_holds(ac, holds, commands, getters, record_row, n_steps, every, dt, trim_result, sm, progress,
                    srf_row=None, srf_getters=()):
    """The step loop with feedback holds: each hold adds its command to its channel's input history
    (``srf_row``: also read the surfaces every step, for decimated rows)."""
    f = ac.fdm
    phi_n, p_n, v_n = (ac.node(p).get_double_value for p in ("attitude/phi-rad", "velocities/p-rad_sec", "velocities/vt-fps"))
    pilots = [h for h in holds if hasattr(h, "channels")]
    holds = [h for h in holds if not hasattr(h, "channels")]
    if len(pilots) > 1:
        raise SignalError("one pilot (WindUpTurnPilot) per flight: it flies the elevator, aileron and rudder")
    pilot = None
    if pilots:
        if any(h.channel == "aileron" for h in holds):
            raise SignalError("a WindUpTurnPilot flies the aileron: it cannot be combined with an aileron hold")
        pilot = _PilotLoop(ac, pilots[0], commands, n_steps, sm)
    held: dict[str, tuple] = {}  # property -> (hold, state, base history, lo, hi, surface or None)
    for h in holds:
        if h.channel == "aileron":
            props, lo, hi, surf = [sm.command["aileron"]], -1.0, 1.0, "aileron"
        elif h.channel == "throttle":
            props, lo, hi, surf = [f"fcs/throttle-cmd-norm[{e}]" for e in range(ac.engine_count)], 0.0, 1.0, None
        else:
            raise SignalError(f"unknown hold channel {h.channel!r}")
        st = {"V0_m_s": trim_result.state["V_tas_m_s"]}
        for prop in props:
            base = commands.get(prop)
            if base is None:
                base = np.full(n_steps, f[prop])
            held[prop] = (h, st, base.tolist(), lo, hi, surf)
    free = [(ac.node(p).set_double_value, hist.tolist()) for p, hist in commands.items()
            if p not in held and (pilot is None or p not in pilot.props)]
    hold_set = [(ac.node(p).set_double_value, *v) for p, v in held.items()]
    # the throttle a speed hold flies is recorded as flown (review: the record's throttle was the
    # trim's while the hold moved it); each held property's applied command, step by step
    flown = {p: [] for p in held if p.startswith("fcs/throttle-cmd-norm")}
    flown_set = [flown.get(p) for p in held]
    totals = {s_: total_command(ac, sm, s_) for s_ in ("aileron",)}       # the map's point: the trim
    chunk = max(1, n_steps // 50)
    for k in range(n_steps):
        for setter, hist in free:
            setter(hist[k])
        phi, p, V = phi_n(), p_n(), v_n() * U.FT_TO_M
        if pilot is not None:
            pilot.step(k, phi, p, V, dt)
        done = {}
        for (setter, h, st, base, lo, hi, surf), log in zip(hold_set, flown_set):
            if id(h) not in done:  # a hold on several engines integrates once per step
                done[id(h)] = h.command(phi, p, V, dt, st)
            u = done[id(h)]
            du = float(angle_to_command(sm, surf, u, totals.get(surf))) if surf else u
            cmd = min(hi, max(lo, base[k] + du))
            setter(cmd)
            if log is not None:
                log.append(cmd)
        f.run()
        if srf_row is not None:
            srf_row(map(operator.call, srf_getters))
        if (k + 1) % every == 0:
            record_row(map(operator.call, getters))
        if progress is not None and (k + 1) % chunk == 0:
            progress((k + 1) / n_steps)
    for prop, log in flown.items():
        if log:     # n_steps + 1 values like every command history: the last one held
            commands[prop] = np.asarray(log + [log[-1]], float)


class _PilotLoop:
    """A :class:`WindUpTurnPilot` in the step loop: reads the load factor and the sideslip besides the
    holds' bank, roll rate and airspeed (the one place these JSBSim properties become SI for a
    pilot), and writes its three surface commands on top of the input histories."""

    def __init__(self, ac, pilot, commands, n_steps, sm):
        f = ac.fdm
        self.pilot, self.state = pilot, {}
        self.fbz = ac.node("forces/fbz-total-lbs").get_double_value
        self.mass = ac.node("inertia/mass-slugs").get_double_value
        self.beta = ac.node("aero/beta-rad").get_double_value
        self.props = [sm.command[c] for c in pilot.channels]
        self.base = [(commands[p] if p in commands else np.full(n_steps + 1, f[p])).tolist() for p in self.props]
        self.setters = [ac.node(p).set_double_value for p in self.props]
        self.sm = sm
        self.g_ft_s2 = U.G0_M_S2 / U.FT_TO_M

    def step(self, k, phi, p, V, dt):
        m = {"t_s": k * dt, "nz": -self.fbz() / (self.mass() * self.g_ft_s2), "phi_rad": phi, "p_rad_s": p,
             "V_m_s": V, "beta_rad": self.beta()}
        for c, d, setter, base in zip(self.pilot.channels, self.pilot.commands(m, dt, self.state), self.setters,
                                      self.base):
            du = gain_command_increment(self.sm, c, float(d))      # a feedback loop: the gains suffice
            setter(min(1.0, max(-1.0, base[k] + du)))


def _meta(ac, tr, ins, duration_s, dt, every, seed, turbulence, holds, freeze_fuel) -> dict:
    return {
        "aircraft": ac.name, "source": ac.info.source, "lab_version": __version__,
        "condition": tr.condition.to_dict(), "condition_text": tr.condition.describe(),
        "weight_N": tr.weight_N, "cg_h": tr.cg_h, "h_reference": ac.geometry.h_reference,
        "trim": tr.to_dict(), "seed": int(seed), "inputs": [dict(channel=i.channel, **i.signal.describe()) for i in ins],
        "duration_s": duration_s, "sim_dt_s": dt, "record_dt_s": dt * every, "surface_sampling": "interval_mean",
        "turbulence": turbulence.describe() if turbulence else None,
        "holds": [type(h).__name__ for h in holds], "fuel_frozen": bool(freeze_fuel),
        "geometry": {"S_m2": ac.geometry.S_m2, "b_m": ac.geometry.b_m, "cbar_m": ac.geometry.cbar_m},
        "mass": ac.mass_properties().to_dict(),
    }
