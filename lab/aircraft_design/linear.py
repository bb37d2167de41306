"""The jetstream's *design* linear model: small-perturbation derivatives from ``design.toml``.

A second truth for mode identification, beside JSBSim's linearisation
(:func:`lab.flight.linearise.linearise`): the book's decoupled linear models (M. V. Cook, *Flight
Dynamics Principles*, eq 4.65 longitudinal and 4.70 lateral, built by
:func:`lab.linear.model.longitudinal_from_dimensionless` and
:func:`~lab.linear.model.lateral_from_dimensionless`) with every derivative derived from the design
file by the same formulae that :func:`lab.aircraft_design.jetstream.generate_xml` writes into the
aircraft XML. Nothing is fitted and nothing is read from JSBSim but the flight condition.

Aerodynamic model mirrored (generate_xml; Cook eq 3.7-3.12)
-----------------------------------------------------------
With ``α_T = α(1 − dε/dα) + (dε/dα) α_0 + i_T + q l_T/V`` (``i_T`` = setting − α_0, the XML's
incidence), ``C_LT = a_1 α_T + a_2 η + a_3 β_η`` (the book's effective values, power-off q_T/q
folded in), ``k_s = 1 + f_s (T_0 + T_1)/(2 q̄ A_disk)`` (slipstream factor, 1 power off) and
``C_Lwb = a (α − α_0)`` (linear range; the stall round-off is zero there)::

    C_L = C_Lwb + (S_T/S) k_s [C_LT + a_1 (dε/dα) α̇ l_T/V] (+ flap)
    C_D = C_D0 + k C_Lwb² + C_Dβ β² (+ flap, gear)
    C_m,RP = C_m0 − V_T k_s [C_LT + a_1 (dε/dα) α̇ l_T/V] + C_mq,wb q c̄/(2V) (+ flap)
             + T Δz/(q̄ S c̄)   (thrust line Δz below the cg, power effects on)
    C_Y = C_Yβ β + (b/2V)(C_Yp p + C_Yr r) + C_Yζ ζ          (wind axes)
    C_l = C_lβ β + (b/2V)(C_lp p + (C_lr + C_lr,CL C_Lwb) r) + C_lδa δa + C_lζ ζ
    C_n = C_nβ β + (b/2V)(C_np,CL C_Lwb p + C_nr r) + (C_nδa + C_nδa,CL C_Lwb) δa + C_nζ ζ

Lift, drag and side force are wind-axis forces acting at the aerodynamic reference point (the
wing-body aerodynamic centre h_0); JSBSim turns them into body axes with its wind-to-body matrix
and adds ``r × F`` about the cg (arm ``(h − h_0) c̄`` forward, every mass and the AERORP at z = 0).
So, exactly as JSBSim computes them, the body-axis coefficients about the cg are::

    C_X = C_L sin α − C_D cos α + T/(q̄S),   C_Z = −(C_L cos α + C_D sin α),
    C_Y,body = C_Y − C_D β,                 C_m = C_m,RP + (h − h_0)(C_L cos α + C_D sin α),
    C_l = C_l,RP,                           C_n = C_n,RP + (h − h_0)(c̄/b) C_Y,body

— the last two terms are what put the cg into the derivatives: ``M_w`` carries the static margin
and ``N_v`` loses ``(h − h_0)(c̄/b)|C_Yβ − C_D|`` (about 10 % of C_nβ at the nominal cg).

Derivatives (Hopkin/Cook dimensionless, body axes unless ``axes="wind"``)
------------------------------------------------------------------------
Dimensional derivatives are formed first (``X̊_u = ∂X/∂u`` …, with ``∂V/∂u = cos α_e``,
``∂α/∂u = −sin α_e/V``, ``∂V/∂w = sin α_e``, ``∂α/∂w = cos α_e/V``, ``∂α̇/∂ẇ = cos α_e/V``) and
normalised as Cook does (Example 4.3/4.4, the builders' eq 4.65/4.70): forces by ``½ρVS`` and
moments by ``½ρVSc̄`` (``½ρVSb`` lateral) for velocities, one more ``c̄`` (``b``) for rates,
``½ρSc̄`` (``½ρSc̄²``) for ẇ, ``½ρV²S`` (``·c̄``, ``·b``) for controls. So, with
``C_A = C_L sin α − C_D cos α`` and the thrust T(u) apart::

    X_u = 2 C_A cos α_e + V ∂C_A/∂V cos α_e − ∂C_A/∂α sin α_e + (∂X/∂T) (dT/du)/(½ρVS)
    X_w = 2 C_A sin α_e + V ∂C_A/∂V sin α_e + ∂C_A/∂α cos α_e        (likewise Z with −C_N, M)

(``∂/∂V`` only through ``k_s``). In wind axes (α_e = 0) these are the textbook forms
``X_u = −2C_D + …``, ``Z_w = −(C_Lα + C_D)``, ``M_w = C_mα`` (Cook ch. 13), and
``h_n − h = M_w/(Z_w + C_D) = −C_mα/C_Lα`` (Cook eq 3.14-3.18).

**Factors of 2.** JSBSim and ``design.toml`` give rate coefficients per ``q c̄/(2V)``,
``p b/(2V)``, ``r b/(2V)``; Cook's Hopkin derivatives are per ``q c̄/V``, ``p b/V``, ``r b/V``
(and ẇ per ``ẇ c̄/V²``). Hence::

    M_q = ½ C_mq,wb − k_s V_T a_1 (l_T/c̄) + (h − h_0)(S_T/S) k_s a_1 (l_T/c̄) cos α_e
    Z_q = −(S_T/S) k_s a_1 (l_T/c̄) cos α_e,         X_q = (S_T/S) k_s a_1 (l_T/c̄) sin α_e
    M_ẇ = [−V_T + (h − h_0)(S_T/S) cos α_e] k_s a_1 (dε/dα)(l_T/c̄) cos α_e
    Y_p = ½ C_Yp,   Y_r = ½ C_Yr,   L_p = ½ C_lp,   L_r = ½ (C_lr + C_lr,CL C_Lwb)
    N_p = ½ [C_np,CL C_Lwb + (h − h_0)(c̄/b) C_Yp],  N_r = ½ [C_nr + (h − h_0)(c̄/b) C_Yr] + propellers
    Y_v = C_Yβ − C_D,  L_v = C_lβ,  N_v = C_nβ + (h − h_0)(c̄/b)(C_Yβ − C_D)

— the tail's pitch damping carries no ½ because the XML writes it as ``q l_T/V`` in α_T (its
``2 (l_T/c̄) · q c̄/(2V)``); the wing-body share ``C_mq,wb`` is per ``q c̄/(2V)`` and is halved.

Signs are Cook's: η positive trailing edge down (= JSBSim's ``fcs/elevator-pos-rad``), ξ
positive right aileron down (= −``fcs/aileron-pos-rad``, so ``L_ξ = −C_lδa``), ζ positive
trailing edge left (= ``fcs/rudder-pos-rad``). The thrust input τ is the total thrust [N].

Choices where JSBSim holds more than a derivative model can (listed in ``notes``)
-------------------------------------------------------------------------------
* **Propellers.** The electric engines deliver constant power; the FCS governor schedules the
  blade angle from the cg's ``u`` (ideal constant-speed unit); each propeller's speed is a
  dynamic state (JSBSim's 120 kg m² effective inertia: a 1-1.7 s time constant). The derivative
  model takes the propellers quasi-steady (speed settled), as FGLinearization does: thrust from the
  same C_T/C_P tables and governor table the XML carries (bilinear, as JSBSim interpolates), so
  ``X_u`` holds the governed ``dT/du`` (≈ −T/V: constant power), the slipstream's ``k_s(T(u), V)``
  and the thrust-line moment. Yaw rate changes each propeller's axial speed by ``∓ r y_e`` with
  the blade angle held (the governor reads the cg's ``u``): the differential thrust gives an
  ``N_r`` share and the changing shaft speed a (tiny) torque ``L_r`` share. Alternatives:
  ``thrust_model="constant_power"`` (``T = P/u`` per engine) or ``"constant_thrust"``.
* **α̇ through u̇.** In body axes JSBSim's ``α̇ = (u ẇ − w u̇)/(u² + w²)`` also holds
  ``−(sin α_e/V) u̇``; the book's model has no u̇ derivatives, so ``X_u̇, Z_u̇, M_u̇`` are
  reported (``omitted``) but left out. ``axes="wind"`` is exact (α_e = 0).
* **Height.** ``longitudinal_with_height`` adds h with the ISA density gradient (forces ∝ ρ,
  thrust at constant power), the coupling that moves the phugoid at altitude; the 4-state
  ``longitudinal`` has none.
* **Mach, stall.** The XML has no Mach terms; a trim beyond the linear lift range is refused.
* **Gravity.** ``g_m_s2`` (default g₀); :func:`design_linear_models_at_trim` takes the apparent
  gravity JSBSim trimmed against (its WGS84 gravity less the Earth-rotation centrifugal term).

Measured against JSBSim (tests/test_jetstream_design_linear.py, 10000 ft, 160 KCAS): the model
is FGLinearization's continuous Jacobian derivative for derivative (lateral to 1e-8), except the
q and θ columns where FGLinearization misses the FCS-computed tail incidence. Against the
aircraft *as flown* at dt = 1/120 s: roll −1.2 % (JSBSim's Euler-integrated rates:
``ln(1 + λ dt)/dt`` closes it to 0.03 %), short-period ζ +4.6 % (the one-frame FCS delay of α_T,
``tail_delay_s``, plus Euler close it to 0.1 %), Dutch roll ω_n +0.4 %, ζ −2 %, phugoid ζ +2 %
(propeller-speed dynamics), spiral −0.1 %.

Inertias are JSBSim's convention when given (``Ixz`` = the XML's ``<ixz>`` = the
``inertia/ixz-slugs_ft2`` property = ``MassProperties.Ixz_kg_m2`` = −∫xz dm in body axes, as
JSBSim's ``FGMassBalance`` uses it); Cook's ``I_xz = ∫xz dm`` is its negative. Without them the
design's empty inertias plus the point masses (ballast, payload, fuel) are used, as JSBSim adds
them about the cg.

Units: SI and radians throughout.
"""
from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any
from collections.abc import Mapping

import numpy as np

from lab.errors import FlightConditionError, FlightLabError, finite_number
from lab.linear.model import (from_matrices, lateral_from_dimensionless,
                              longitudinal_from_dimensionless)
from lab.units import G0_M_S2

__all__ = [
    "THRUST_MODELS",
    "DesignModelError",
    "design_linear_models",
    "design_linear_models_at_trim",
]

#: How the thrust varies with the perturbations (see the module docstring).
THRUST_MODELS = ("propeller", "constant_power", "constant_thrust")

_R_AIR = 287.05287          # J/(kg K), ISA
_ISA_LAPSE = 0.0065         # K/m, troposphere
_ISA_T0 = 288.15            # K
_ISA_RHO0 = 1.225           # kg/m3
_R_EARTH = 6356766.0        # m, the ISA's geopotential radius


class DesignModelError(FlightLabError, ValueError):
    """A design linear model asked of an aircraft or a state the design does not describe."""


# --------------------------------------------------------------------------------------------
# The propeller, as the XML carries it
# --------------------------------------------------------------------------------------------

def _bilinear(rows, cols, table, x, y) -> float:
    """JSBSim's FGTable 2-D lookup: bilinear, clamped at the table's edges."""
    def locate(keys, v):
        if v <= keys[0]:
            return 1, 0.0
        if v >= keys[-1]:
            return len(keys) - 1, 1.0
        i = bisect_right(keys, v)
        return i, (v - keys[i - 1]) / (keys[i] - keys[i - 1])

    r, fr = locate(rows, x)
    c, fc = locate(cols, y)
    a = table[r - 1][c - 1] + fr * (table[r][c - 1] - table[r - 1][c - 1])
    b = table[r - 1][c] + fr * (table[r][c] - table[r - 1][c])
    return a + fc * (b - a)


@dataclass(frozen=True)
class _Propeller:
    """The generated propeller: C_T, C_P tables and the governor's blade-angle table (rounded as
    written to the XML), and the engine power [W], rpm, diameter [m]."""

    J: tuple
    beta: tuple
    ct: tuple
    cp: tuple
    gov_J: tuple
    gov_cp: tuple
    gov_beta: tuple
    power_W: float
    n_rps: float
    D_m: float

    def blade_angle(self, u_cg: float, rho: float, throttle: float) -> float:
        """Governor (FCS ``Propeller Governor`` channel): blade angle [deg] from the cg's u."""
        J = max(0.0, u_cg / (self.n_rps * self.D_m))
        cp_req = throttle * self.power_W / (rho * self.n_rps ** 3 * self.D_m ** 5)
        return _bilinear(self.gov_J, self.gov_cp, self.gov_beta, J, cp_req)

    def coefficients(self, J: float, beta_deg: float) -> tuple[float, float]:
        return (_bilinear(self.J, self.beta, self.ct, J, beta_deg),
                _bilinear(self.J, self.beta, self.cp, J, beta_deg))

    def settled(self, u_axial: float, rho: float, throttle: float, beta_deg: float,
                n_guess: float | None = None) -> tuple[float, float]:
        """(thrust [N], shaft speed [rps]) once the shaft speed has settled where the propeller
        absorbs the engine's power (JSBSim's steady state), at blade angle ``beta_deg``."""
        P = throttle * self.power_W
        D = self.D_m

        def excess(n):
            return self.coefficients(u_axial / (n * D), beta_deg)[1] * rho * n ** 3 * D ** 5 - P

        n = n_guess or self.n_rps
        for _ in range(60):  # Newton with a numerical slope; the tables are piecewise bilinear
            f = excess(n)
            h = 1e-6 * n
            df = (excess(n + h) - excess(n - h)) / (2 * h)
            if df <= 0:
                raise DesignModelError("the propeller tables give no stable shaft speed at this "
                                       "power and speed")
            step = f / df
            n -= step
            if abs(step) < 1e-12 * n:
                break
        ct, _ = self.coefficients(u_axial / (n * D), beta_deg)
        return ct * rho * n * n * D ** 4, n

    def thrust(self, u_cg: float, rho: float, throttle: float,
               u_axial: float | None = None) -> tuple[float, float, float]:
        """(thrust [N], shaft speed [rps], blade angle [deg]) of one engine, settled."""
        beta = self.blade_angle(u_cg, rho, throttle)
        T, n = self.settled(u_cg if u_axial is None else u_axial, rho, throttle, beta)
        return T, n, beta


@lru_cache(maxsize=4)
def _propeller_cached(key: tuple) -> _Propeller:
    from lab.aircraft_design import jetstream as js
    d = js.Design({k: {"value": v, "unit": "", "source": ""} for k, v in key})
    Js = tuple(js.PROP_TABLE_J)
    exact = js.prop_table_betas(d)
    dg = js.PROP_TABLE_DIGITS
    # rounded as the XML writes them (generate_propeller_xml, _governor_channel)
    betas = tuple(round(float(b), dg["beta"]) for b in exact)
    ct_a, cp_a = js.prop_tables(d)
    ct = tuple(tuple(round(float(v), dg["coefficient"]) for v in row) for row in ct_a)
    cp = tuple(tuple(round(float(v), dg["coefficient"]) for v in row) for row in cp_a)
    gov = tuple(tuple(round(float(v), dg["governor_beta"]) for v in row) for row in js.governor_table(d))
    return _Propeller(Js, betas, ct, cp, tuple(js.GOVERNOR_TABLE_J), tuple(js.GOVERNOR_TABLE_CP), gov,
                      d["propulsion.power_W"], d["propulsion.prop_rpm"] / 60.0,
                      d["propulsion.prop_diameter_m"])


def _propeller(d) -> _Propeller:
    return _propeller_cached(tuple(sorted((k, float(v["value"])) for k, v in d.entries.items()
                                          if k.startswith("propulsion."))))


# --------------------------------------------------------------------------------------------
# Design parameters and the longitudinal force model
# --------------------------------------------------------------------------------------------

def _params(d) -> dict[str, float]:
    S, b, c = d["geometry.wing_area_m2"], d["geometry.wing_span_m"], d["geometry.mac_m"]
    ST, lT = d["tail.area_m2"], d["tail.arm_m"]
    R = 0.5 * d["propulsion.prop_diameter_m"]
    return dict(
        S=S, b=b, c=c, sr=ST / S, VT=ST * lT / (S * c), lT=lT, lT_c=lT / c,
        a_wb=d["wing_body.a_per_rad"], a0=d["wing_body.alpha0_rad"], h0=d["wing_body.h0"],
        cm0=d["wing_body.cm0"], cd0=d["wing_body.cd0"], k_ind=d["wing_body.k_induced"],
        cm_q=d["wing_body.cm_q_per_rad"], cl_lin=d["wing_body.cl_linear_max"],
        a1=d["tail.a1_per_rad"], a2=d["tail.a2_per_rad"], a3=d["tail.a3_per_rad"],
        de=d["tail.deps_dalpha"], iT=d["tail.setting_rad"] - d["wing_body.alpha0_rad"],
        eta_max=d["elevator.max_rad"], tab_max=d["tab.max_rad"],
        dcl_flap=d["flaps.dcl_per_deg"], dcm_flap=d["flaps.dcm_per_deg"],
        dcd_flap=d["flaps.dcd_per_deg"], dcd_gear=d["gear.dcd"],
        dz=d["power_effects.thrust_line_below_cg_m"],
        slip_k=d["power_effects.slipstream_tail_fraction"] / (2.0 * math.pi * R * R),
        y_eng=d["propulsion.engine_y_m"], n_eng=2,
        cy_b=d["lateral.cy_beta_per_rad"], cy_p=d["lateral.cy_p_per_rad"],
        cy_r=d["lateral.cy_r_per_rad"], cl_b=d["lateral.cl_beta_per_rad"],
        cl_p=d["lateral.cl_p_per_rad"], cl_r=d["lateral.cl_r_per_rad"],
        cl_r_cl=d["lateral.cl_r_cl_per_rad"], cn_b=d["lateral.cn_beta_per_rad"],
        cn_p_cl=d["lateral.cn_p_cl_per_rad"], cn_r=d["lateral.cn_r_per_rad"],
        cl_da=d["ailerons.cl_da_per_rad"], cn_da=d["ailerons.cn_da_per_rad"],
        cn_da_cl=d["ailerons.cn_da_cl_per_rad"], cy_dr=d["rudder.cy_dr_per_rad"],
        cl_dr=d["rudder.cl_dr_per_rad"], cn_dr=d["rudder.cn_dr_per_rad"],
    )


def _slipstream(p, T, qbar, power_effects) -> tuple[float, float]:
    """(k_s, d k_s / d(T/q̄)) as the XML's ``Slipstream Factor`` (clipped to 0.5..3)."""
    if not power_effects:
        return 1.0, 0.0
    k = 1.0 + p["slip_k"] * T / max(qbar, 1.0 * 47.880258889)  # the XML's max(qbar, 1 psf)
    if k < 0.5 or k > 3.0:
        return min(max(k, 0.5), 3.0), 0.0
    return k, p["slip_k"]


def _coefficients(p, *, V, rho, alpha, eta, tab, T, h, power_effects, flap_deg=0.0, gear=0.0,
                  q=0.0, alphadot=0.0):
    """Wind-axis C_L, C_D and the pitching moment about the cg C_m (without the thrust line),
    and intermediates, exactly as the XML computes them (linear lift range)."""
    qbar = 0.5 * rho * V * V
    ks, _ = _slipstream(p, T, qbar, power_effects)
    alpha_T = alpha * (1 - p["de"]) + p["de"] * p["a0"] + p["iT"] + q * p["lT"] / V
    c_lt = p["a1"] * alpha_T + p["a2"] * eta + p["a3"] * tab
    c_ad = p["a1"] * p["de"] * alphadot * p["lT"] / V
    c_lwb = p["a_wb"] * (alpha - p["a0"])
    CL = c_lwb + p["sr"] * ks * (c_lt + c_ad) + p["dcl_flap"] * flap_deg
    CD = p["cd0"] + p["k_ind"] * c_lwb ** 2 + p["dcd_flap"] * flap_deg + p["dcd_gear"] * gear
    cm_rp = (p["cm0"] + p["dcm_flap"] * flap_deg - p["VT"] * ks * (c_lt + c_ad)
             + p["cm_q"] * q * p["c"] / (2 * V))
    CN = CL * math.cos(alpha) + CD * math.sin(alpha)
    Cm = cm_rp + (h - p["h0"]) * CN
    return dict(qbar=qbar, ks=ks, alpha_T=alpha_T, C_LT=c_lt, C_Lwb=c_lwb, CL=CL, CD=CD, Cm=Cm,
                CN=CN, CA=CL * math.sin(alpha) - CD * math.cos(alpha))


def _body_forces(p, *, V, rho, alpha, eta, tab, T, h, power_effects, flap_deg=0.0, gear=0.0,
                 q=0.0, alphadot=0.0):
    """Body-axis X, Z [N] and pitching moment M [N m] about the cg: aerodynamics + thrust."""
    k = _coefficients(p, V=V, rho=rho, alpha=alpha, eta=eta, tab=tab, T=T, h=h,
                      power_effects=power_effects, flap_deg=flap_deg, gear=gear, q=q,
                      alphadot=alphadot)
    qS = k["qbar"] * p["S"]
    X = qS * k["CA"] + T
    Z = -qS * k["CN"]
    M = qS * p["c"] * k["Cm"] + (T * p["dz"] if power_effects else 0.0)
    return X, Z, M, k


def _solve_trim(p, *, V, rho, mass, g, h, theta, gamma, tab, power_effects, flap_deg, gear):
    """The design's own trim in steady straight flight: (alpha, eta, T) with X, Z, M balanced."""
    from scipy.optimize import fsolve

    W = mass * g
    qS = 0.5 * rho * V * V * p["S"]
    a_guess = p["a0"] + W / (qS * p["a_wb"])

    def resid(x):
        a, e, T = x
        th = theta if theta is not None else a + gamma
        X, Z, M, _ = _body_forces(p, V=V, rho=rho, alpha=a, eta=e, tab=tab, T=T, h=h,
                                  power_effects=power_effects, flap_deg=flap_deg, gear=gear)
        return [(X - W * math.sin(th)) / W, (Z + W * math.cos(th)) / W, M / (W * p["c"])]

    x0 = [a_guess, 0.0, qS * p["cd0"] + W * math.sin(gamma if theta is None else theta)]
    x, _, ok, msg = fsolve(resid, x0, full_output=True, xtol=1e-13)
    if ok != 1 or max(abs(r) for r in resid(x)) > 1e-9:
        raise FlightConditionError(f"the design model does not trim at V = {V:.2f} m/s, "
                                   f"rho = {rho:.4f} kg/m3, m = {mass:.0f} kg, h = {h:.3f}: {msg}")
    return float(x[0]), float(x[1]), float(x[2])


# --------------------------------------------------------------------------------------------
# Mass properties
# --------------------------------------------------------------------------------------------

def _design_inertia(d, mass_kg: float, cg_h: float) -> dict[str, float]:
    """JSBSim-convention inertias [kg m²] of the design loaded to ``mass_kg`` at ``cg_h``: empty
    aircraft, fuel tanks (default contents) and payload at the nominal cg, ballast moved to set
    the cg; parallel-axis terms about the cg as JSBSim's FGMassBalance adds them."""
    c, x_le = d["geometry.mac_m"], d["geometry.x_lemac_m"]
    x_cg = x_le + cg_h * c
    x_nom = x_le + d["mass.nominal_cg_h"] * c
    x_e = x_le + d["mass.empty_cg_h"] * c
    m_e, m_b = d["mass.empty_kg"], d["mass.ballast_kg"]
    m_f = d["mass.fuel_default_kg"]
    y_f = d["mass.fuel_tank_y_m"]
    m_p = mass_kg - m_e - m_b - 2 * m_f
    if m_p < -1e-6:
        raise FlightConditionError(f"mass {mass_kg:.1f} kg is below the design's lightest loading "
                                   f"{m_e + m_b + 2 * m_f:.1f} kg (empty + ballast + fuel)")
    x_b = (mass_kg * x_cg - m_e * x_e - (m_p + 2 * m_f) * x_nom) / m_b
    travel = d["mass.ballast_travel_m"]
    if abs(x_b - x_nom) > travel + 1e-9:
        raise FlightConditionError(f"cg h = {cg_h:.3f} at {mass_kg:.0f} kg needs the ballast "
                                   f"{x_b - x_nom:+.2f} m from the nominal cg; it moves ±{travel:g} m")
    items = [(m_e, x_e, 0.0), (m_b, x_b, 0.0), (m_p, x_nom, 0.0), (m_f, x_nom, -y_f),
             (m_f, x_nom, y_f)]
    Ixx = d["mass.ixx_empty_kg_m2"] + sum(m * y * y for m, _, y in items)
    Iyy = d["mass.iyy_empty_kg_m2"] + sum(m * (x - x_cg) ** 2 for m, x, _ in items)
    Izz = d["mass.izz_empty_kg_m2"] + sum(m * ((x - x_cg) ** 2 + y * y) for m, x, y in items)
    return dict(Ixx=Ixx, Iyy=Iyy, Izz=Izz, Ixz=d["mass.ixz_empty_kg_m2"])


def _inertia_arg(I_kg_m2) -> dict[str, float]:
    if hasattr(I_kg_m2, "Ixx_kg_m2"):  # lab.flight.aircraft.MassProperties
        I_kg_m2 = I_kg_m2.to_dict()
    if not isinstance(I_kg_m2, Mapping):
        raise FlightConditionError(f"I_kg_m2 must be a mapping with Ixx, Iyy, Izz, Ixz [kg m2], "
                                   f"got {I_kg_m2!r}")
    out = {}
    for k in ("Ixx", "Iyy", "Izz", "Ixz"):
        v = I_kg_m2.get(k, I_kg_m2.get(f"{k}_kg_m2"))
        if v is None:
            raise FlightConditionError(f"I_kg_m2 lacks {k} (give Ixx, Iyy, Izz, Ixz in kg m2, "
                                       f"JSBSim's convention); got keys {sorted(I_kg_m2)}")
        out[k] = finite_number(v, f"I_kg_m2[{k!r}]", FlightConditionError,
                               positive=k != "Ixz")
    return out


# --------------------------------------------------------------------------------------------
# The models
# --------------------------------------------------------------------------------------------

def _isa_gradient(rho: float, altitude_m: float | None) -> tuple[float, float]:
    """(1/ρ dρ/dh [1/m], altitude used [m]) in the ISA troposphere (JSBSim's standard day)."""
    n = G0_M_S2 / (_R_AIR * _ISA_LAPSE)
    if altitude_m is None:
        T = _ISA_T0 * (rho / _ISA_RHO0) ** (1.0 / (n - 1.0))
        hg = (_ISA_T0 - T) / _ISA_LAPSE
        altitude_m = hg * _R_EARTH / (_R_EARTH - hg)
    hg = altitude_m * _R_EARTH / (_R_EARTH + altitude_m)
    if hg > 11000.0:
        raise FlightConditionError(f"altitude {altitude_m:.0f} m is above the troposphere: the "
                                   "design model's density gradient is the ISA troposphere's")
    T = _ISA_T0 - _ISA_LAPSE * hg
    dgeo = (_R_EARTH / (_R_EARTH + altitude_m)) ** 2
    return -(n - 1.0) * _ISA_LAPSE / T * dgeo, altitude_m


def _rot(a: float) -> np.ndarray:
    """Components of a body-axis (x, z) vector in axes turned by a about y: wind axes for a = α_e."""
    ca, sa = math.cos(a), math.sin(a)
    return np.array([[ca, sa], [-sa, ca]])


def design_linear_models(design=None, *, V_tas_m_s: float, rho_kg_m3: float, mass_kg: float,
                         cg_h: float, theta_e_rad: float | None = None,
                         alpha_e_rad: float | None = None, gamma_rad: float = 0.0,
                         I_kg_m2: Mapping | Any | None = None, thrust_N: float | None = None,
                         eta_e_rad: float | None = None, tab_rad: float = 0.0,
                         flap_deg: float = 0.0, gear_down: float | bool = False,
                         power_effects: bool = True, g_m_s2: float = G0_M_S2,
                         thrust_model: str = "propeller", axes: str = "body",
                         altitude_m: float | None = None, tail_delay_s: float = 0.0,
                         name: str | None = None) -> dict:
    """The design's decoupled linear models at a steady straight flight condition.

    The trim (α_e, η_e, T_e) is solved from the design itself (C_L from the weight, α from the lift
    curve, η from C_m = 0, thrust from the X balance); any of ``alpha_e_rad``, ``eta_e_rad``,
    ``thrust_N`` given replaces the solved value (e.g. the simulator's trim) and the difference is
    noted. The derivatives at that point are formed from the XML's formulae (module docstring) and
    the models are Cook's eq 4.65 and 4.70 (:func:`lab.linear.model.longitudinal_from_dimensionless`,
    :func:`~lab.linear.model.lateral_from_dimensionless`).

    Parameters
    ----------
    design : Design, optional
        Default: the ``jetstream`` design file.
    V_tas_m_s : float
        True airspeed [m/s].
    rho_kg_m3 : float
        Air density [kg/m³].
    mass_kg : float
        Mass [kg].
    cg_h : float
        cg position, fraction of c̄ aft of the leading edge of the MAC [-].
    theta_e_rad : float, optional
        Body pitch attitude θ_e [rad]; default ``α_e + gamma_rad`` (level flight: θ_e = α_e).
    alpha_e_rad : float, optional
        Body incidence α_e [rad]; default the design's trim.
    gamma_rad : float
        Flight-path angle [rad] when θ_e is not given.
    I_kg_m2 : mapping or MassProperties, optional
        ``Ixx, Iyy, Izz, Ixz`` [kg m²] in JSBSim's convention (``Ixz`` = −∫xz dm, as
        :meth:`lab.flight.aircraft.Aircraft.mass_properties` reports it); default the design's
        loading at ``mass_kg``, ``cg_h``.
    thrust_N : float, optional
        Total thrust at the trim [N]; default the design's trim (thrust = drag + weight component).
    eta_e_rad, tab_rad : float
        Elevator (default: trimmed) and trim-tab angle [rad], trailing edge down positive.
    flap_deg : float
        Flap angle [deg]; gear_down: gear position 0..1 (its drag only).
    power_effects : bool
        The XML's ``aero/power-effects-on`` (slipstream factor and thrust-line moment).
    g_m_s2 : float
        Gravity [m/s²].
    thrust_model : {"propeller", "constant_power", "constant_thrust"}
        How thrust varies with speed (module docstring).
    axes : {"body", "wind"}
        Body axes (as JSBSim and :func:`lab.flight.linearise.linearise`) or wind (stability) axes.
    altitude_m : float, optional
        For the density gradient of ``longitudinal_with_height``; default the ISA altitude of ρ.
    tail_delay_s : float
        Delay of the tail incidence α_T [s]; 0 for the design (continuous) aircraft. JSBSim's FCS,
        where the XML computes α_T (and the downwash), runs before FGAuxiliary updates α and q, so
        the flown tail sees them one frame late: pass the simulator's dt to mirror that. As
        derivatives, ``α_T(t − τ) ≈ α_T − τ(1 − dε/dα) α̇ − τ (l_T/V) q̇``: the α̇ part adds to
        Z_ẇ, M_ẇ (it lowers the short-period damping); the q̇ part cannot be held and is omitted.
    name : str, optional
        Model name.

    Returns
    -------
    dict
        ``longitudinal`` (x = [u, w, q, θ], u = [η, τ]), ``lateral`` (x = [v, p, r, φ, ψ],
        u = [ξ, ζ]), ``longitudinal_with_height`` (adds h) — :class:`LinearModel`, SI;
        ``derivatives`` — Cook's dimensionless derivatives by name (``X_u`` … ``N_zeta``) as the
        models use them; ``dimensional`` — the same in SI (``X_u`` [kg/s], ``M_q`` [kg m²/s] …);
        ``omitted`` — derivatives the book's model cannot hold (u̇ terms, body axes);
        ``trim`` — the trim point and its coefficients (α, θ, η, T, C_L, C_D, k_s, throttle, shaft
        speed, …); ``static`` — C_Lα, C_mα and the static margin they imply;
        ``inertia`` — what was used (JSBSim and Cook conventions); ``notes`` — the choices made.

    Raises
    ------
    FlightConditionError
        For a non-physical or out-of-model condition (non-positive speed, density or mass; α
        beyond the linear lift range; a loading the ballast cannot reach; no trim).
    DesignModelError
        For an unknown ``thrust_model`` or ``axes``.
    """
    from lab.aircraft_design.jetstream import load_design

    d = design if design is not None else load_design()
    p = _params(d)
    V = finite_number(V_tas_m_s, "V_tas_m_s", FlightConditionError, positive=True)
    rho = finite_number(rho_kg_m3, "rho_kg_m3", FlightConditionError, positive=True)
    m = finite_number(mass_kg, "mass_kg", FlightConditionError, positive=True)
    h = finite_number(cg_h, "cg_h", FlightConditionError)
    g = finite_number(g_m_s2, "g_m_s2", FlightConditionError, positive=True)
    gamma = finite_number(gamma_rad, "gamma_rad", FlightConditionError)
    tab = finite_number(tab_rad, "tab_rad", FlightConditionError)
    flap = finite_number(flap_deg, "flap_deg", FlightConditionError)
    gear = float(gear_down)
    if thrust_model not in THRUST_MODELS:
        raise DesignModelError(f"unknown thrust_model {thrust_model!r}; choose one of "
                               f"{', '.join(THRUST_MODELS)}")
    if axes not in ("body", "wind"):
        raise DesignModelError(f"axes must be 'body' or 'wind', got {axes!r}")
    pe = bool(power_effects)
    tau_d = finite_number(tail_delay_s, "tail_delay_s", FlightConditionError)
    if tau_d < 0:
        raise FlightConditionError(f"tail_delay_s must be >= 0, got {tail_delay_s!r}")
    theta_given = None if theta_e_rad is None else finite_number(theta_e_rad, "theta_e_rad",
                                                                 FlightConditionError)
    notes: list[str] = []

    # ---- the trim point ------------------------------------------------------------------
    a_d, e_d, T_d = _solve_trim(p, V=V, rho=rho, mass=m, g=g, h=h, theta=theta_given,
                                gamma=gamma, tab=tab, power_effects=pe, flap_deg=flap, gear=gear)
    alpha = a_d if alpha_e_rad is None else finite_number(alpha_e_rad, "alpha_e_rad",
                                                          FlightConditionError)
    eta = e_d if eta_e_rad is None else finite_number(eta_e_rad, "eta_e_rad", FlightConditionError)
    T = T_d if thrust_N is None else finite_number(thrust_N, "thrust_N", FlightConditionError)
    theta = theta_given if theta_given is not None else alpha + gamma
    for label, given, own, unit in (("alpha_e", alpha_e_rad, a_d, "rad"),
                                    ("eta_e", eta_e_rad, e_d, "rad"), ("thrust", thrust_N, T_d, "N")):
        if given is not None:
            notes.append(f"{label} given {float(given):.6g} {unit}; the design's own trim has "
                         f"{own:.6g} {unit} (difference {float(given) - own:+.3g})")
    k = _coefficients(p, V=V, rho=rho, alpha=alpha, eta=eta, tab=tab, T=T, h=h, power_effects=pe,
                      flap_deg=flap, gear=gear)
    if not (-0.6 * p["cl_lin"] <= k["C_Lwb"] <= p["cl_lin"]):
        raise FlightConditionError(
            f"the trim needs C_Lwb = {k['C_Lwb']:.3f} (alpha {math.degrees(alpha):.1f} deg), beyond "
            f"the linear lift range (up to {p['cl_lin']:.2f}): the derivative model does not hold "
            "the stall round-off; fly faster")
    if abs(eta) > p["eta_max"]:
        notes.append(f"the trim elevator {math.degrees(eta):.1f} deg is beyond its travel "
                     f"±{math.degrees(p['eta_max']):.0f} deg (JSBSim would saturate)")
    if T <= 0:
        raise FlightConditionError(f"the trim needs thrust {T:.0f} N <= 0: the design's propellers "
                                   "give no drag (windmilling is not modelled)")

    qbar, ks = k["qbar"], k["ks"]
    S, c, b = p["S"], p["c"], p["b"]
    qS = qbar * S
    _, dks = _slipstream(p, T, qbar, pe)       # d k_s / d(T/qbar)
    ks_T = dks / qbar                          # per N
    ks_V = -2.0 * dks * T / (qbar * V)         # per m/s, at constant T
    sa, ca = math.sin(alpha), math.cos(alpha)
    CL, CD, C_LT = k["CL"], k["CD"], k["C_LT"]
    sr, VT, a1, de = p["sr"], p["VT"], p["a1"], p["de"]
    dh = h - p["h0"]

    # ---- thrust: the propellers (quasi-steady) ----------------------------------------------
    u_e = V * ca
    prop = _propeller(d)
    n_e = p["n_eng"]
    T_each = T / n_e
    throttle = rpm = blade = None
    if thrust_model == "propeller":
        from scipy.optimize import brentq
        def f_thr(th):
            return prop.thrust(u_e, rho, th)[0] - T_each

        if f_thr(1.0) < 0:
            raise FlightConditionError(f"the trim needs {T:.0f} N of thrust; the design's "
                                       f"propellers give {2 * prop.thrust(u_e, rho, 1.0)[0]:.0f} N "
                                       "at full throttle")
        throttle = brentq(f_thr, 1e-4, 1.0, xtol=1e-12)
        _, n_rps, blade = prop.thrust(u_e, rho, throttle)
        rpm = 60.0 * n_rps
        du = 1e-5 * V          # inside one cell of the tables (J 0.004 is 0.29 m/s), as FGLinearization's step
        T_u = n_e * (prop.thrust(u_e + du, rho, throttle)[0]
                     - prop.thrust(u_e - du, rho, throttle)[0]) / (2 * du)
        drho = 1e-4 * rho
        T_rho = n_e * (prop.thrust(u_e, rho + drho, throttle)[0]
                       - prop.thrust(u_e, rho - drho, throttle)[0]) / (2 * drho)
        # one engine, blade angle held (the governor reads the cg's u), its axial speed changed
        Tp, n_p = prop.settled(u_e + du, rho, throttle, blade, n_rps)
        Tm, n_m = prop.settled(u_e - du, rho, throttle, blade, n_rps)
        T_ax = (Tp - Tm) / (2 * du)            # N per m/s, one engine
        n_ax = (n_p - n_m) / (2 * du)          # rps per m/s
        P_shaft = throttle * prop.power_W
        notes.append(
            f"propellers quasi-steady (shaft speed settled, as FGLinearization): dT/du = "
            f"{T_u:.4g} N s/m for both (governed; -T/u = {-T / u_e:.4g}), one propeller at fixed "
            f"blade angle {T_ax:.4g} N s/m and {60 * n_ax:.4g} rpm per m/s; JSBSim flies each "
            f"shaft speed as a state (1-1.7 s time constant), which the derivative model cannot "
            f"hold: it moves the flown Dutch-roll and phugoid damping by a few per cent")
    elif thrust_model == "constant_power":
        T_u = -T / u_e
        T_rho = 0.0
        T_ax, n_ax, P_shaft = -T_each / u_e, 0.0, 0.0
        notes.append("thrust at constant power per engine: T = P/u (dT/du = -T/u), no density effect")
    else:
        T_u = T_rho = T_ax = n_ax = P_shaft = 0.0
        notes.append("thrust constant: dT/du = 0")

    # ---- longitudinal: partial derivatives of the coefficients -------------------------------
    # wrt alpha (V, T, q, alphadot fixed)
    CLwb_a = p["a_wb"]
    CL_a = CLwb_a + sr * ks * a1 * (1 - de)
    CD_a = 2 * p["k_ind"] * k["C_Lwb"] * CLwb_a
    CA_a = CL_a * sa + CL * ca - CD_a * ca + CD * sa
    CN_a = CL_a * ca - CL * sa + CD_a * sa + CD * ca
    Cm_a = -VT * ks * a1 * (1 - de) + dh * CN_a
    # wrt V through the slipstream factor (constant T)
    CL_V = sr * ks_V * C_LT
    CA_V, CN_V = CL_V * sa, CL_V * ca
    Cm_V = -VT * ks_V * C_LT + dh * CN_V
    # wrt T through the slipstream factor
    CL_T = sr * ks_T * C_LT
    CA_T, CN_T = CL_T * sa, CL_T * ca
    Cm_T = -VT * ks_T * C_LT + dh * CN_T
    # wrt q [rad/s] and alphadot [rad/s]
    CL_q = sr * ks * a1 * p["lT"] / V
    Cm_q = -VT * ks * a1 * p["lT"] / V + p["cm_q"] * c / (2 * V) + dh * CL_q * ca
    ad_T = de * p["lT"] / V - (1 - de) * tau_d  # d(alpha_T)/d(alphadot) [s]: downwash lag, delay
    CL_ad = sr * ks * a1 * ad_T
    Cm_ad = -VT * ks * a1 * ad_T + dh * CL_ad * ca
    # wrt eta
    CL_e = sr * ks * p["a2"]
    Cm_e = -VT * ks * p["a2"] + dh * CL_e * ca
    # the aerodynamic C_m at the trim (it balances the thrust-line moment)
    Cm_e0 = k["Cm"]

    # dimensional partials: X = qS C_A + T, Z = -qS C_N, M = qS c C_m + T dz
    rVS = rho * V * S
    X_V, X_al, X_T = rVS * k["CA"] + qS * CA_V, qS * CA_a, 1.0 + qS * CA_T
    Z_V, Z_al, Z_T = -rVS * k["CN"] - qS * CN_V, -qS * CN_a, -qS * CN_T
    M_V = rVS * c * Cm_e0 + qS * c * Cm_V
    M_al, M_T = qS * c * Cm_a, qS * c * Cm_T + (p["dz"] if pe else 0.0)
    # body perturbations: dV = ca du + sa dw, dalpha = (-sa du + ca dw)/V, dT = T_u du
    D = {}
    for F, (FV, Fa, FT) in (("X", (X_V, X_al, X_T)), ("Z", (Z_V, Z_al, Z_T)),
                            ("M", (M_V, M_al, M_T))):
        D[f"{F}_u"] = FV * ca - Fa * sa / V + FT * T_u
        D[f"{F}_w"] = FV * sa + Fa * ca / V
        D[f"{F}_tau"] = FT
    D["X_q"], D["Z_q"], D["M_q"] = qS * CL_q * sa, -qS * CL_q * ca, qS * c * Cm_q
    # alphadot = (u wdot - w udot)/V^2: d/dwdot = ca/V, d/dudot = -sa/V
    Fad = {"X": qS * CL_ad * sa, "Z": -qS * CL_ad * ca, "M": qS * c * Cm_ad}
    for F, v in Fad.items():
        D[f"{F}_wdot"] = v * ca / V
        D[f"{F}_udot"] = -v * sa / V
    D["X_eta"], D["Z_eta"], D["M_eta"] = qS * CL_e * sa, -qS * CL_e * ca, qS * c * Cm_e
    # density (height) partials at fixed V, alpha, eta: aerodynamic forces ∝ rho, k_s via qbar,
    # thrust via the propeller's power coefficient
    ks_rho = -dks * T / (qbar * rho)
    dks_coef = {"X": sr * C_LT * sa, "Z": -sr * C_LT * ca,            # d(force)/d(k_s) / (qS)
                "M": c * (-VT * C_LT + dh * sr * C_LT * ca)}
    base = {"X": qS * k["CA"], "Z": -qS * k["CN"], "M": qS * c * Cm_e0}
    dT_force = {"X": X_T, "Z": Z_T, "M": M_T}
    D_rho = {F: base[F] / rho + qS * dks_coef[F] * ks_rho + dT_force[F] * T_rho for F in "XZM"}

    # ---- lateral --------------------------------------------------------------------------
    CYb = p["cy_b"] - CD                          # body-axis side force (JSBSim's wind-to-body)
    arm = dh * c / b                              # (h - h0) cbar / b
    Clr = p["cl_r"] + p["cl_r_cl"] * k["C_Lwb"]
    Cnp = p["cn_p_cl"] * k["C_Lwb"]
    Cnda = p["cn_da"] + p["cn_da_cl"] * k["C_Lwb"]
    qSb = qS * b
    hb = b / (2 * V)
    L = {
        "Y_v": qS * CYb / V, "Y_p": qS * hb * p["cy_p"], "Y_r": qS * hb * p["cy_r"],
        "Y_xi": 0.0, "Y_zeta": qS * p["cy_dr"],
        "L_v": qSb * p["cl_b"] / V, "L_p": qSb * hb * p["cl_p"], "L_r": qSb * hb * Clr,
        "L_xi": -qSb * p["cl_da"], "L_zeta": qSb * p["cl_dr"],
        "N_v": qSb * (p["cn_b"] + arm * CYb) / V, "N_p": qSb * hb * (Cnp + arm * p["cy_p"]),
        "N_r": qSb * hb * (p["cn_r"] + arm * p["cy_r"]),
        "N_xi": -qSb * Cnda, "N_zeta": qSb * (p["cn_dr"] + arm * p["cy_dr"]),
    }
    # propellers: axial speed u -/+ r y_e (left engine at -y_e), blade angle held
    ye = p["y_eng"]
    N_r_prop = n_e * ye * ye * T_ax
    L_r_prop = (n_e * ye * P_shaft / (2 * math.pi * n_rps ** 2) * n_ax
                if thrust_model == "propeller" else 0.0)
    L["N_r"] += N_r_prop
    L["L_r"] += L_r_prop
    if thrust_model != "constant_thrust":
        notes.append(f"yaw rate: differential thrust N_r share {N_r_prop:.4g} N m s "
                     f"({100 * N_r_prop / (L['N_r'] - N_r_prop):+.2f} % of the aerodynamic), shaft "
                     f"torque L_r share {L_r_prop:.3g} N m s")

    # ---- inertia ---------------------------------------------------------------------------
    if I_kg_m2 is None:
        I = _design_inertia(d, m, h)
        notes.append("inertias from the design's loading (empty + point masses about the cg)")
    else:
        I = _inertia_arg(I_kg_m2)
    I_xz_cook = -I["Ixz"]  # JSBSim's ixz is -∫xz dm; Cook's I_xz = ∫xz dm

    # ---- axes -------------------------------------------------------------------------------
    U_e, W_e = V * ca, V * sa
    if axes == "wind":
        R = _rot(alpha)
        lon_vel = np.array([[D["X_u"], D["X_w"]], [D["Z_u"], D["Z_w"]]])
        lon_vel = R @ lon_vel @ R.T
        D["X_u"], D["X_w"], D["Z_u"], D["Z_w"] = lon_vel.ravel()
        D["M_u"], D["M_w"] = np.array([D["M_u"], D["M_w"]]) @ R.T
        dot = R @ np.array([[D["X_udot"], D["X_wdot"]], [D["Z_udot"], D["Z_wdot"]]]) @ R.T
        D["X_udot"], D["X_wdot"], D["Z_udot"], D["Z_wdot"] = dot.ravel()
        D["M_udot"], D["M_wdot"] = np.array([D["M_udot"], D["M_wdot"]]) @ R.T
        for key in ("q", "eta", "tau"):
            D[f"X_{key}"], D[f"Z_{key}"] = R @ np.array([D[f"X_{key}"], D[f"Z_{key}"]])
        D_rho["X"], D_rho["Z"] = R @ np.array([D_rho["X"], D_rho["Z"]])
        # lateral: rates and moments (x, z components) turn, v and Y do not
        for key in ("v", "xi", "zeta"):
            L[f"L_{key}"], L[f"N_{key}"] = R @ np.array([L[f"L_{key}"], L[f"N_{key}"]])
        mom_rates = R @ np.array([[L["L_p"], L["L_r"]], [L["N_p"], L["N_r"]]]) @ R.T
        L["L_p"], L["L_r"], L["N_p"], L["N_r"] = mom_rates.ravel()
        L["Y_p"], L["Y_r"] = np.array([L["Y_p"], L["Y_r"]]) @ R.T
        J = R @ np.array([[I["Ixx"], -I_xz_cook], [-I_xz_cook, I["Izz"]]]) @ R.T
        Ix, Iz, Ixz_c = J[0, 0], J[1, 1], -J[0, 1]
        alpha_m, theta_m = 0.0, theta - alpha
        U_e, W_e = V, 0.0
    else:
        Ix, Iz, Ixz_c = I["Ixx"], I["Izz"], I_xz_cook
        alpha_m, theta_m = alpha, theta
    D = {k_: float(v) for k_, v in D.items()}
    L = {k_: float(v) for k_, v in L.items()}

    # ---- Hopkin normalisation (Cook Ex 4.3, 4.4) ----------------------------------------------
    q1 = 0.5 * rho * V * S
    q2 = 0.5 * rho * V * V * S
    lon_scale = {"u": q1, "w": q1, "q": q1 * c, "wdot": 0.5 * rho * S * c, "udot": 0.5 * rho * S * c,
                 "eta": q2, "tau": q2}
    lon = {}
    for key, v in D.items():
        F, var = key.split("_", 1)
        lon[key] = v / (lon_scale[var] * (c if F == "M" else 1.0))
    lat_scale = {"v": q1, "p": q1 * b, "r": q1 * b, "xi": q2, "zeta": q2}
    lat = {key: v / (lat_scale[key.split("_", 1)[1]] * (1.0 if key[0] == "Y" else b))
           for key, v in L.items()}
    omitted = {k_: lon.pop(k_) for k_ in ("X_udot", "Z_udot", "M_udot")}
    dim_omitted = {k_: D.pop(k_) for k_ in ("X_udot", "Z_udot", "M_udot")}
    if axes == "body":
        notes.append("body axes: the alpha-dot term's u-dot part (X_udot, Z_udot, M_udot = "
                     + ", ".join(f"{v:.3g}" for v in omitted.values())
                     + ", dimensionless) is not in the book's model and is left out")
    else:
        notes.append("wind axes: exact (u-dot derivatives vanish: "
                     + ", ".join(f"{v:.1g}" for v in omitted.values()) + ")")

    label = name or (f"{d.meta.get('name', 'design')} design model, V {V:.1f} m/s, "
                     f"rho {rho:.4f} kg/m3, {m:.0f} kg, h {h:.3f}")
    longitudinal = longitudinal_from_dimensionless(
        lon, V0=V, rho=rho, S=S, cbar=c, mass=m, I_y=I["Iyy"], g=g, theta_e_rad=theta_m,
        alpha_e_rad=alpha_m, inputs=["eta", "tau"], name=f"{label}, longitudinal",
        frame=axes)
    lateral = lateral_from_dimensionless(
        lat, V0=V, rho=rho, S=S, b=b, mass=m, I_x=Ix, I_z=Iz, I_xz=Ixz_c, g=g,
        theta_e_rad=theta_m, alpha_e_rad=alpha_m, inputs=["xi", "zeta"],
        name=f"{label}, lateral", frame=axes)

    # ---- with height: the density gradient (forces at fixed V, alpha) -----------------------
    grad, alt = _isa_gradient(rho, altitude_m)
    col = np.array([D_rho["X"] / q1, D_rho["Z"] / q1, D_rho["M"] / (q1 * c), 0.0]) * rho * grad
    Mm = longitudinal.M
    A5 = np.zeros((5, 5))
    A5[:4, :4] = longitudinal.A
    A5[:4, 4] = np.linalg.solve(Mm, col)
    A5[4, :4] = [math.sin(theta_m), -math.cos(theta_m), 0.0,
                 U_e * math.cos(theta_m) + W_e * math.sin(theta_m)]
    B5 = np.vstack([longitudinal.B, np.zeros((1, longitudinal.B.shape[1]))])
    fc = dict(longitudinal.flight_condition, drho_dh_over_rho=grad, altitude_m=alt)
    with_height = from_matrices(A5, B5, states=["u", "w", "q", "theta", "h"],
                                inputs=list(longitudinal.inputs),
                                name=f"{label}, longitudinal with height", axes="longitudinal",
                                frame=axes, flight_condition=fc, source="dimensionless",
                                input_units=list(longitudinal.input_units))
    if tau_d > 0:
        notes.append(f"tail incidence delayed {tau_d:.4g} s (JSBSim's FCS frame): alpha-dot "
                     f"derivatives include -(1 - deps/dalpha) tau; its q-dot part "
                     f"({sr * ks * a1 * p['lT'] / V * tau_d * V / c:.3g} per q-dot cbar/V in C_L) omitted")
    notes.append(f"height: ISA density gradient (1/rho) drho/dh = {grad:.4g} 1/m at {alt:.0f} m")
    notes.append("propeller gyroscopic and torque moments cancel (handed propellers); Mach "
                 "effects: none in the XML; stall round-off: zero in the linear lift range")
    notes.append("lateral kinematics as Cook eq 4.70 (phi-dot = p, psi-dot = r, g sin theta_e psi in "
                 "Y); JSBSim's Euler-angle rates carry tan/sec theta_e terms instead, with the same modes")

    dim = dict(D)
    dim.update(L)
    derivatives = dict(lon)
    derivatives.update(lat)
    C_La_wind = CL_a  # dC_L/dalpha at fixed V, T (wind-axis lift)
    static = dict(
        CL_alpha=CL_a, Cm_alpha=Cm_a, CD_alpha=CD_a,
        static_margin=-Cm_a / CL_a, h_n=h - Cm_a / C_La_wind,
        note="C_m per alpha about the cg with its JSBSim transfer (C_L cos α + C_D sin α); "
             "h_n = h − C_mα/C_Lα (Cook eq 3.14-3.18)")
    trim = dict(alpha_rad=alpha, theta_rad=theta, gamma_rad=theta - alpha, eta_rad=eta,
                tab_rad=tab, thrust_N=T, C_L=CL, C_D=CD, C_Lwb=k["C_Lwb"], C_LT=C_LT,
                alpha_T_rad=k["alpha_T"], k_s=ks, C_T=T / qS, qbar_Pa=qbar, V_tas_m_s=V,
                rho_kg_m3=rho, mass_kg=m, cg_h=h, g_m_s2=g, throttle=throttle,
                propeller_rpm=rpm, blade_angle_deg=blade, dT_du_N_s_m=T_u,
                design_alpha_rad=a_d, design_eta_rad=e_d, design_thrust_N=T_d,
                power_effects=pe, flap_deg=flap, gear=gear)
    inertia = dict(I, Ixz_cook=I_xz_cook, model_axes=axes, I_x_model=Ix, I_z_model=Iz,
                   I_xz_model=Ixz_c)
    return {"longitudinal": longitudinal, "lateral": lateral,
            "longitudinal_with_height": with_height, "derivatives": derivatives,
            "dimensional": dim, "omitted": omitted, "omitted_dimensional": dim_omitted,
            "trim": trim, "static": static, "inertia": inertia, "notes": notes}


# --------------------------------------------------------------------------------------------
# From a trimmed simulator
# --------------------------------------------------------------------------------------------

def design_linear_models_at_trim(ac, trim_result, *, thrust_model: str = "propeller",
                                 axes: str = "body", tail_delay_s: float = 0.0,
                                 design=None) -> dict:
    """The design linear models at a JSBSim trim of the jetstream (or another aircraft built from
    a ``design.toml`` by :func:`lab.aircraft_design.jetstream.generate_xml`).

    From ``trim_result.state``: ``V_tas_m_s``, ``rho_kg_m3``, ``alpha_rad``, ``theta_rad``,
    ``thrust_N``, ``h_m``; from ``trim_result.controls``: ``elevator_rad``, ``tab_rad``; from the
    aircraft (still at the trim): mass, cg h and inertias (:meth:`Aircraft.mass_properties`,
    JSBSim's convention), flap and gear positions, the power-effects switch, and the apparent
    gravity the trim balanced (the aerodynamic and propulsive force over the mass: JSBSim's
    gravity less the Earth-rotation term). The design's own trim is solved too and its differences
    from the simulator's noted (they agree to rounding when the XML is the design's).

    Parameters
    ----------
    ac : lab.flight.aircraft.Aircraft
        The loaded aircraft, left at the trim by :func:`lab.flight.trim.trim`.
    trim_result : lab.flight.trim.TrimResult
    thrust_model, axes, tail_delay_s
        As :func:`design_linear_models` (``tail_delay_s = ac.fdm.get_delta_t()`` mirrors the
        simulator's one-frame FCS delay of the tail incidence).
    design : Design, optional
        Default: the ``design.toml`` beside the aircraft's XML.

    Raises
    ------
    DesignModelError
        If the aircraft has no ``design.toml`` (not a lab design aircraft), the trim is of another
        aircraft or is not steady straight flight (pull-up, turn), the elevator is free, or the
        simulator has moved from the trim.
    """
    from lab.aircraft_design.jetstream import generate_xml, load_design
    from lab.units import FT_TO_M, LBF_TO_N

    info = getattr(ac, "info", None)
    xml_path = Path(getattr(info, "xml_path", "")) if info is not None else None
    design_path = xml_path.parent / "design.toml" if xml_path else None
    if design is None:
        if (info is None or getattr(info, "source", None) != "lab" or design_path is None
                or not design_path.is_file()):
            raise DesignModelError(
                f"aircraft {getattr(ac, 'name', ac)!r} has no design file (design.toml beside its "
                "XML): the design linear model exists only for the lab's own design aircraft "
                "(the jetstream)")
        design = load_design(design_path)
    if trim_result.aircraft != ac.name:
        raise DesignModelError(f"the trim is of {trim_result.aircraft!r}, the aircraft is "
                               f"{ac.name!r}")
    if trim_result.mode not in ("level", "throttle_fixed") or trim_result.load_factor != 1.0:
        raise DesignModelError(f"the design linear model is for steady straight flight; this trim "
                               f"is mode {trim_result.mode!r} at n = {trim_result.load_factor:g}")
    s, ctl = trim_result.state, trim_result.controls
    if abs(s.get("phi_rad", 0.0)) > 0.02 or abs(s.get("beta_rad", 0.0)) > 0.02:
        raise DesignModelError("the trim is not symmetric (bank or sideslip beyond 0.02 rad)")
    if ctl.get("elevator_mode") == "free":
        raise DesignModelError("the trim has the elevator free: the design linear model is "
                               "stick-fixed (the free elevator adds its own dynamics)")
    f = ac.fdm
    V_now = f["velocities/vt-fps"] * FT_TO_M
    if abs(V_now - s["V_tas_m_s"]) > 1e-3 * s["V_tas_m_s"]:
        raise DesignModelError(f"the simulator is no longer at the trim (V {V_now:.2f} m/s, the "
                               f"trim {s['V_tas_m_s']:.2f} m/s): trim again before asking")
    mp = ac.mass_properties()
    if abs(mp.weight_N - trim_result.weight_N) > 1e-6 * trim_result.weight_N:
        raise DesignModelError("the aircraft's loading changed after the trim: trim again")
    F = [sum(f[f"forces/fb{ax}-{src}-lbs"] for src in ("aero", "prop")) * LBF_TO_N
         for ax in "xyz"]
    g_app = math.sqrt(sum(x * x for x in F)) / mp.mass_kg

    notes = []
    try:
        if Path(ac.info.xml_path).read_text(encoding="utf-8") != generate_xml(design):
            notes.append("WARNING: the aircraft XML is not what generate_xml writes for this "
                         "design (regenerate it): JSBSim flies another aircraft than this model")
    except OSError:
        pass
    pe = bool(f["aero/power-effects-on"] >= 0.5) if ac.has("aero/power-effects-on") else True
    flap = f["fcs/flap-pos-deg"] if ac.has("fcs/flap-pos-deg") else 0.0
    gear = f["gear/gear-pos-norm"] if ac.has("gear/gear-pos-norm") else 0.0
    tab = ctl.get("tab_rad") or 0.0
    out = design_linear_models(
        design, V_tas_m_s=s["V_tas_m_s"], rho_kg_m3=s["rho_kg_m3"], mass_kg=mp.mass_kg,
        cg_h=mp.cg_h, theta_e_rad=s["theta_rad"], alpha_e_rad=s["alpha_rad"],
        I_kg_m2=mp, thrust_N=s["thrust_N"], eta_e_rad=ctl["elevator_rad"], tab_rad=tab,
        flap_deg=flap, gear_down=gear, power_effects=pe, g_m_s2=g_app,
        thrust_model=thrust_model, axes=axes, altitude_m=s.get("h_m"), tail_delay_s=tail_delay_s,
        name=f"{ac.name} design model at {trim_result.condition.describe()}")
    notes.append(f"flight condition from the JSBSim trim ({trim_result.condition.describe()}); "
                 f"apparent gravity {g_app:.5g} m/s2, inertias from the simulator")
    out["notes"] = notes + out["notes"]
    if out["trim"]["throttle"] is not None and ctl.get("throttle") is not None:
        out["notes"].append(f"throttle for the trim thrust from the design's propeller tables "
                            f"{out['trim']['throttle']:.5f}; JSBSim's {ctl['throttle']:.5f}")
    return out
