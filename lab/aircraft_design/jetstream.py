"""The lab's own aircraft, ``jetstream``: design file, XML generator and design neutral points.

The single source of truth is ``jsbsim_models/aircraft/jetstream/design.toml``: every coefficient
with its unit and provenance. From it this module

* writes the JSBSim files (aircraft XML, electric engine, constant-speed propeller) —
  :func:`generate_files`, :func:`generate_xml`, :func:`write_files`;
* computes the book's design neutral points (M. V. Cook, *Flight Dynamics Principles*,
  eq 3.18 and 3.26) and their intermediates — :func:`design_neutral_points`.

Run ``python -m lab.aircraft_design.jetstream`` to regenerate the XML (atomically).

Pitching-moment model (Cook eq 3.7-3.12), as implemented in the XML with the aerodynamic reference
point (AERORP) placed at the wing-body aerodynamic centre ``h_0`` so that JSBSim's own transfer of
the total lift to the cg supplies the ``C_L (h - h_0)`` term exactly::

    C_m  = C_m0 + C_L (h - h_0) - V_T k_s C_LT - (alpha-dot and pitch-damping terms)
    C_LT = a_1 alpha_T + a_2 eta + a_3 beta_eta
    alpha_T = alpha - eps + eta_T + q l_T / V,      eps = (d eps/d alpha) (alpha - alpha_0)
    C_H  = k_s (b_0 + b_1 alpha_T + b_2 eta + b_3 beta_eta)                    (3.21)
    F    = g_eta * (1/2 rho V^2) * S_eta * cbar_eta * C_H      [N, positive = pull]

``k_s`` is the slipstream factor (1 with power effects off). ``V_T`` uses the tail arm from the
wing-body aerodynamic centre, and ``C_L`` is the aircraft's total lift coefficient.
"""
from __future__ import annotations

import math
import os
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lab.errors import ModelFileError
from lab.io import atomic_write_text
from lab.paths import lab_models_root
from lab.units import FT_TO_M, IN_TO_M, LBF_TO_N, M_TO_FT, PSF_TO_PA, SLUG_FT2_TO_KG_M2

__all__ = [
    "DESIGN_PATH",
    "AIRCRAFT_XML_RELPATH",
    "ENGINE_XML_RELPATH",
    "PROPELLER_XML_RELPATH",
    "Design",
    "load_design",
    "generate_xml",
    "generate_engine_xml",
    "generate_propeller_xml",
    "generate_files",
    "write_files",
    "design_neutral_points",
    "GOVERNOR_TABLE_J",
    "GOVERNOR_TABLE_CP",
    "models_root",
    "main",
]


def models_root() -> Path:
    """The lab's JSBSim root folder (:func:`lab.paths.lab_models_root`)."""
    return lab_models_root()


DESIGN_PATH = models_root() / "aircraft" / "jetstream" / "design.toml"
AIRCRAFT_XML_RELPATH = "aircraft/jetstream/jetstream.xml"
ENGINE_NAME = "jetstream_electric_700kW"
PROPELLER_NAME = "jetstream_prop"
ENGINE_XML_RELPATH = f"engine/{ENGINE_NAME}.xml"
PROPELLER_XML_RELPATH = f"engine/{PROPELLER_NAME}.xml"



# --------------------------------------------------------------------------------------------
# The design file
# --------------------------------------------------------------------------------------------

@dataclass
class Design:
    """A parsed design file: values by ``"section.key"``, with units and sources.

    Parameters
    ----------
    entries : dict
        ``{"section.key": {"value": float, "unit": str, "source": str}}``.
    meta : dict
        The ``[meta]`` table.
    path : Path or None
        Where it was read from.
    """

    entries: dict[str, dict[str, Any]]
    meta: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None

    def __getitem__(self, key: str) -> float:
        try:
            return float(self.entries[key]["value"])
        except KeyError:
            raise KeyError(f"design parameter {key!r} is not in {self.path or 'the design'}; "
                           f"known: {', '.join(sorted(self.entries))}") from None

    def unit(self, key: str) -> str:
        return str(self.entries[key]["unit"])

    def source(self, key: str) -> str:
        return str(self.entries[key]["source"])

    def replace(self, **values: float) -> "Design":
        """A copy with some values replaced, keys written ``section__key`` (for tuning)."""
        entries = {k: dict(v) for k, v in self.entries.items()}
        for k, v in values.items():
            key = k.replace("__", ".")
            if key not in entries:
                raise KeyError(f"design parameter {key!r} does not exist")
            entries[key]["value"] = float(v)
        return Design(entries, dict(self.meta), self.path)

    def to_table(self) -> list[tuple[str, float, str, str]]:
        """Rows ``(key, value, unit, source)`` for reports."""
        return [(k, float(v["value"]), str(v["unit"]), str(v["source"]))
                for k, v in self.entries.items()]


def load_design(path: str | os.PathLike | None = None) -> Design:
    """Read a design TOML file (default: the ``jetstream`` one).

    Raises
    ------
    ModelFileError
        If the file is missing, not TOML, or an entry lacks ``value``, ``unit`` or ``source``.
    """
    p = Path(path) if path is not None else DESIGN_PATH
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ModelFileError(f"design file {p} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(f"design file {p} is not valid TOML: {exc}") from None
    meta = raw.pop("meta", {})
    entries: dict[str, dict[str, Any]] = {}
    for section, table in raw.items():
        if not isinstance(table, dict):
            raise ModelFileError(f"{p}: top-level key {section!r} must be a table")
        for key, entry in table.items():
            full = f"{section}.{key}"
            if not isinstance(entry, dict) or not {"value", "unit", "source"} <= set(entry):
                raise ModelFileError(f"{p}: {full} must be an inline table with value, unit and "
                                     f"source (e.g. {{ value = 1.0, unit = \"m\", source = \"...\" }})")
            if not isinstance(entry["value"], (int, float)) or isinstance(entry["value"], bool):
                raise ModelFileError(f"{p}: {full}.value must be a number, got {entry['value']!r}")
            entries[full] = entry
    return Design(entries, meta, p)


# --------------------------------------------------------------------------------------------
# Derived quantities and the design neutral points
# --------------------------------------------------------------------------------------------

def _derived(d: Design) -> dict[str, float]:
    S, b, c = d["geometry.wing_area_m2"], d["geometry.wing_span_m"], d["geometry.mac_m"]
    ST, lT = d["tail.area_m2"], d["tail.arm_m"]
    x_lemac = d["geometry.x_lemac_m"]
    R = 0.5 * d["propulsion.prop_diameter_m"]
    return {
        "aspect_ratio": b * b / S,
        "tail_area_ratio": ST / S,
        "tail_volume": ST * lT / (S * c),
        "tail_arm_over_mac": lT / c,
        "x_ac_m": x_lemac + d["wing_body.h0"] * c,
        "x_nominal_cg_m": x_lemac + d["mass.nominal_cg_h"] * c,
        "x_empty_cg_m": x_lemac + d["mass.empty_cg_h"] * c,
        "prop_disk_area_m2": math.pi * R * R,
    }


def design_neutral_points(design: Design | None = None) -> dict[str, float]:
    """Design neutral points of the power-off aircraft and the quantities they come from.

    Controls fixed, eq 3.18, and controls free, eq 3.26::

        h_n  = h_0 + V_T (a_1 / a) (1 - d eps/d alpha)
        h_n' = h_n - V_T (a_2 b_1 / (a b_2)) (1 - d eps/d alpha)

    The book takes ``a`` as the wing-body lift slope because it neglects the tail's share of the
    total lift. Our model puts the tail lift into the total lift (which is what a flight test or a
    frozen-state evaluation measures), so the exact neutral points of *this* model follow from the
    same formulae with ``a`` the aircraft's total lift slope: with the elevator fixed for eq 3.18
    (``a = a_wb + (S_T/S) a_1 (1 - d eps/d alpha)``) and with it floating for eq 3.26
    (``a' = a_wb + (S_T/S) (a_1 - a_2 b_1/b_2) (1 - d eps/d alpha)``, eq 3.26 rewritten with
    3.18 substituted). These exact values are ``h_n`` and ``h_n_free``; the book's approximation
    (``a = a_wb`` in both) is reported as ``h_n_book`` and ``h_n_free_book``.

    Parameters
    ----------
    design : Design, optional
        Default: the ``jetstream`` design file.

    Returns
    -------
    dict
        ``h_0, h_n, h_n_free, h_n_book, h_n_free_book, tail_volume`` [-],
        ``a, a_free, a_wb, a_1, a_2, a_3`` [1/rad], ``b_0`` [-], ``b_1, b_2, b_3`` [1/rad],
        ``deps_dalpha`` [-], ``tail_area_ratio`` [-], ``tail_arm_over_mac`` [-],
        ``float_slope`` (d eta_float / d alpha_T) [-], ``cm_q_tail`` (per q cbar/2V) [1/rad].
    """
    d = design or load_design()
    g = _derived(d)
    VT, sr = g["tail_volume"], g["tail_area_ratio"]
    a_wb = d["wing_body.a_per_rad"]
    a1, a2, a3 = d["tail.a1_per_rad"], d["tail.a2_per_rad"], d["tail.a3_per_rad"]
    b0, b1 = d["elevator.b0"], d["elevator.b1_per_rad"]
    b2, b3 = d["elevator.b2_per_rad"], d["elevator.b3_per_rad"]
    de = d["tail.deps_dalpha"]
    h0 = d["wing_body.h0"]
    a_fixed = a_wb + sr * a1 * (1 - de)
    a1_free = a1 - a2 * b1 / b2
    a_free = a_wb + sr * a1_free * (1 - de)
    h_n = h0 + VT * (a1 / a_fixed) * (1 - de)                                   # 3.18
    h_n_free = h0 + VT * (a1 / a_free) * (1 - de) - VT * (a2 * b1 / (a_free * b2)) * (1 - de)  # 3.26
    h_n_book = h0 + VT * (a1 / a_wb) * (1 - de)
    h_n_free_book = h_n_book - VT * (a2 * b1 / (a_wb * b2)) * (1 - de)
    return {
        "h_0": h0, "h_n": h_n, "h_n_free": h_n_free,
        "h_n_book": h_n_book, "h_n_free_book": h_n_free_book,
        "tail_volume": VT, "tail_area_ratio": sr, "tail_arm_over_mac": g["tail_arm_over_mac"],
        "a": a_fixed, "a_free": a_free, "a_wb": a_wb, "a_1": a1, "a_2": a2, "a_3": a3,
        "b_0": b0, "b_1": b1, "b_2": b2, "b_3": b3, "deps_dalpha": de,
        "float_slope": -b1 / b2,
        "cm_q_tail": -2.0 * VT * a1 * g["tail_arm_over_mac"],
    }


# --------------------------------------------------------------------------------------------
# XML helpers
# --------------------------------------------------------------------------------------------

def _f(x: float) -> str:
    """A number for XML: 10 significant digits, no exponent noise for ordinary values."""
    s = f"{x:.10g}"
    return "0" if s in ("-0", "0") else s


def _loc(x: float, y: float, z: float, indent: str, name: str | None = None) -> str:
    nm = f' name="{name}"' if name else ""
    return (f'{indent}<location{nm} unit="M">\n'
            f"{indent}  <x> {_f(x)} </x>\n{indent}  <y> {_f(y)} </y>\n{indent}  <z> {_f(z)} </z>\n"
            f"{indent}</location>")


def _p(name: str) -> str:
    return f"<property>{name}</property>"


def _v(x: float) -> str:
    return f"<value>{_f(x)}</value>"


def _coef(name: str, description: str, *factors: str, indent: str = "      ") -> str:
    """An aero ``<function>`` that is the product of its factors."""
    body = "\n".join(f"{indent}      {f}" for f in factors)
    return (f'{indent}<function name="{name}">\n{indent}  <description>{description}</description>\n'
            f"{indent}  <product>\n{body}\n{indent}  </product>\n{indent}</function>")


def _stall_table(d: Design) -> list[tuple[float, float]]:
    """Delta C_L (beyond the linear wing-body lift) against alpha [rad]: zero in the linear range."""
    a, a0 = d["wing_body.a_per_rad"], d["wing_body.alpha0_rad"]
    cl_lin, cl_max = d["wing_body.cl_linear_max"], d["wing_body.cl_max"]
    al_lin = a0 + cl_lin / a
    al_max = al_lin + 2.0 * (cl_max - cl_lin) / a       # quadratic round-off, zero slope at cl_max
    cl_lin_n, cl_max_n = -0.6 * cl_lin, -0.6 * cl_max    # weaker negative stall
    al_lin_n = a0 + cl_lin_n / a
    al_max_n = al_lin_n + 2.0 * (cl_max_n - cl_lin_n) / a

    def cl_true(al: float) -> float:
        lin = a * (al - a0)
        if al_lin_n <= al <= al_lin:
            return lin
        if al > al_lin:
            if al <= al_max:
                t = al - al_lin
                return cl_lin + a * t - a * t * t / (2.0 * (al_max - al_lin))
            return max(cl_max - 3.0 * (al - al_max), 0.55 * cl_max)   # post-stall drop
        if al >= al_max_n:
            t = al - al_lin_n
            return cl_lin_n + a * t - a * t * t / (2.0 * (al_max_n - al_lin_n))
        return min(cl_max_n - 3.0 * (al - al_max_n), 0.55 * cl_max_n)

    pts = sorted({-0.6, -0.4, al_max_n - 0.1, al_max_n - 0.04, al_lin_n, 0.0, al_lin,
                  al_max, al_max + 0.04, al_max + 0.1, 0.6, 1.2}
                 | {al_lin + (al_max - al_lin) * k / 6 for k in range(1, 6)}
                 | {al_lin_n + (al_max_n - al_lin_n) * k / 4 for k in range(1, 4)})
    return [(al, cl_true(al) - a * (al - a0)) for al in pts]


# --------------------------------------------------------------------------------------------
# Engine and propeller
# --------------------------------------------------------------------------------------------

def generate_engine_xml(d: Design) -> str:
    """Electric 'turboprop' stand-in: constant shaft power per throttle, no spool dynamics."""
    P = d["propulsion.power_W"]
    return f"""<?xml version="1.0"?>
<!-- GENERATED by `python -m lab.aircraft_design.jetstream` from
     jsbsim_models/aircraft/jetstream/design.toml - do not edit by hand.

     Shaft-power stand-in for a TPE331-class turboprop: JSBSim's electric engine delivers
     throttle x {_f(P / 1000)} kW to the propeller at any speed and altitude (no lapse, no spool lag,
     no fuel burn), which makes the lab's aircraft start and trim deterministically. -->
<electric_engine name="{ENGINE_NAME}">
  <power unit="WATTS"> {_f(P)} </power>
</electric_engine>
"""


def _prop_coefficients(d: Design, J, beta_deg):
    """C_T, C_P of a one-station (0.75 R) blade-element propeller [-] (J, blade angle [deg]:
    scalars or broadcasting arrays)."""
    X = 0.75 * math.pi
    J = np.asarray(J, float)
    phi = np.arctan2(J, X)
    ab = np.radians(beta_deg) - phi
    cla, clmax = d["propulsion.prop_cl_alpha_per_rad"], d["propulsion.prop_cl_max"]
    cl = clmax * np.tanh(cla * ab / clmax)
    a_stall = clmax / cla
    cd = d["propulsion.prop_cd0"] + 0.012 * cl * cl + 1.8 * np.maximum(0.0, np.abs(ab) - a_stall) ** 2
    sigma = 0.2 * d["propulsion.prop_blades"] * d["propulsion.prop_chord_ratio"]
    w2 = J * J + X * X
    ct = sigma * w2 * (cl * np.cos(phi) - cd * np.sin(phi)) * d["propulsion.prop_induced_eff"]
    cp = sigma * w2 * (cl * np.sin(phi) + cd * np.cos(phi)) * X
    return ct, cp


def _blade_angle_for_power(d: Design, J, cp):
    """Blade angle [deg] at which the propeller absorbs power coefficient ``cp`` at advance ratio J
    (scalars or broadcasting arrays; bisection between the pitch stops, which it returns when the
    power is outside their range)."""
    J, cp = np.broadcast_arrays(np.asarray(J, float), np.asarray(cp, float))
    lo = np.full(J.shape, float(d["propulsion.prop_pitch_min_deg"]))
    hi = np.full(J.shape, float(d["propulsion.prop_pitch_max_deg"]))
    at_lo = _prop_coefficients(d, J, lo)[1] >= cp
    at_hi = _prop_coefficients(d, J, hi)[1] <= cp
    lo0, hi0 = lo.copy(), hi.copy()
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        low = _prop_coefficients(d, J, mid)[1] < cp
        lo = np.where(low, mid, lo)
        hi = np.where(low, hi, mid)
    return np.where(at_lo, lo0, np.where(at_hi, hi0, 0.5 * (lo + hi)))


#: The propeller's tables (C_THRUST, C_POWER): advance ratio rows, blade-angle columns [deg].
#: The governor's table: advance ratio rows, power-coefficient columns. JSBSim interpolates
#: them bilinearly, so thrust is piecewise linear in speed and the linearisation's derivatives
#: are one facet's slopes. Along the governed path (fixed power: J and the blade angle rise
#: together) thrust's slope is the small difference of two large ones (∂C_T/∂J and
#: ∂C_T/∂β dβ/dJ), so each lookup's interpolation error is magnified in it:
#:
#: * J steps of 0.1, C_P steps of 0.025 and 5° of blade angle: the phugoid ζ read 0.064-0.115
#:   over 150-170 KCAS, non-monotonic (docs/modes.md);
#: * J 0.02 and 1° everywhere: thrust's slope along the path at 160 KCAS, 10 000 ft swung ±18 %
#:   about the smooth model's with a period of ΔJ = 0.02 (1.5 % of the speed), and the phugoid's
#:   ζ in a sawtooth 0.079-0.095 of that period (the linearisation at the test point 0.0905, the
#:   sawtooth's mean about 0.086; the noise-free modal and output-error fits read that mean);
#: * the steps below (J 0.004 and 0.2° over the flight envelope, and more digits, without which
#:   the rounding of the finer cells brings the error back): ±3 % of the slope.
#:
#: The fine band covers the lab's flight tests (J 1.0-2.0 is 120-240 KCAS at 10 000 ft); outside
#: it the steps stay J 0.02 and 1°.
PROP_TABLE_J_STEP = 0.02
PROP_TABLE_J_FINE = (0.9, 2.1, 0.004)          # from, to, step
PROP_TABLE_BETA_STEP_DEG = 1.0
PROP_TABLE_BETA_FINE_DEG = (20.0, 48.0, 0.2)    # from, to, step [deg]
#: Digits written: the tables' J and blade-angle keys, C_T and C_P, the governor's blade angles.
PROP_TABLE_DIGITS = {"J": 3, "beta": 2, "coefficient": 7, "governor_beta": 5}


def _graded(lo: float, hi: float, step: float, fine, digits: int) -> tuple:
    """Keys from ``lo`` to ``hi`` at ``step``, with ``fine`` = (from, to, step) inside (None: none)."""
    def run(a, b, h):
        n = max(1, int(round((b - a) / h)))
        return [a + (b - a) * k / n for k in range(n + 1)]
    keys = run(lo, hi, step)
    if fine is not None and fine[0] < hi and fine[1] > lo:
        f0, f1 = max(fine[0], lo), min(fine[1], hi)
        keys = [k for k in keys if k < f0 - 1e-9 or k > f1 + 1e-9] + run(f0, f1, fine[2])
    return tuple(sorted({round(k, digits) for k in keys}))


PROP_TABLE_J = _graded(0.0, 4.0, PROP_TABLE_J_STEP, PROP_TABLE_J_FINE, PROP_TABLE_DIGITS["J"])
#: The governor's table (blade angle for the power): advance-ratio rows, power-coefficient columns.
GOVERNOR_TABLE_J = _graded(0.0, 2.5, PROP_TABLE_J_STEP, PROP_TABLE_J_FINE, PROP_TABLE_DIGITS["J"])
GOVERNOR_TABLE_CP = tuple(round(0.005 * i, 3) for i in range(0, 121))


def prop_table_betas(d: Design) -> list[float]:
    """Blade-angle columns of the propeller's tables [deg], pitch stop to pitch stop
    (:data:`PROP_TABLE_BETA_STEP_DEG`, finer over :data:`PROP_TABLE_BETA_FINE_DEG`)."""
    pmin, pmax = d["propulsion.prop_pitch_min_deg"], d["propulsion.prop_pitch_max_deg"]
    return list(_graded(pmin, pmax, PROP_TABLE_BETA_STEP_DEG, PROP_TABLE_BETA_FINE_DEG, PROP_TABLE_DIGITS["beta"]))


def governor_table(d: Design) -> np.ndarray:
    """The governor's blade angles [deg] over (:data:`GOVERNOR_TABLE_J`, :data:`GOVERNOR_TABLE_CP`), unrounded."""
    return _blade_angle_for_power(d, np.asarray(GOVERNOR_TABLE_J)[:, None], np.asarray(GOVERNOR_TABLE_CP)[None, :])


def prop_tables(d: Design) -> tuple[np.ndarray, np.ndarray]:
    """C_T and C_P over (:data:`PROP_TABLE_J`, :func:`prop_table_betas`), unrounded."""
    return _prop_coefficients(d, np.asarray(PROP_TABLE_J)[:, None], np.asarray(prop_table_betas(d))[None, :])


def _governor_channel(d: Design) -> str:
    """FCS channel that schedules the blade angle of an ideal constant-speed propeller."""
    n = d["propulsion.prop_rpm"] / 60.0
    D_ft = d["propulsion.prop_diameter_m"] * M_TO_FT
    P_ftlbs = d["propulsion.power_W"] / (LBF_TO_N * FT_TO_M)     # W -> ft lbf/s
    head = "           " + " " * (PROP_TABLE_DIGITS["J"] + 3) + "".join(f"{c:{PROP_TABLE_DIGITS['governor_beta'] + 6}.3f}" for c in GOVERNOR_TABLE_CP)
    gov = governor_table(d)
    jd, bd = PROP_TABLE_DIGITS["J"], PROP_TABLE_DIGITS["governor_beta"]
    rows = "\n".join(f"          {J:{jd + 3}.{jd}f} " + "".join(f"{b:{bd + 6}.{bd}f}" for b in gov[i])
                     for i, J in enumerate(GOVERNOR_TABLE_J))
    out = [f"""    <channel name="Propeller Governor">
      <!-- An ideal constant-speed unit: JSBSim's propeller runs in manual-pitch mode and this
           channel sets the blade angle that absorbs the engine's power at {_f(d["propulsion.prop_rpm"])} rpm for the
           current advance ratio (inverse of the propeller's C_POWER table). It acts the same at
           dt = 0 (trim, linearisation) as in flight, so the rpm needs no governor transient. -->
      <fcs_function name="Prop Advance Ratio Governed">
        <function><max><value>0</value><quotient>{_p("velocities/u-aero-fps")}{_v(n * D_ft)}</quotient></max></function>
        <output> fcs/prop-advance-ratio-governed </output>
      </fcs_function>"""]
    for i in (0, 1):
        out.append(f"""      <fcs_function name="Prop Power Coefficient Required {i}">
        <function><quotient><product>{_p(f"fcs/throttle-pos-norm[{i}]")}{_v(P_ftlbs)}</product>
          <product>{_p("atmosphere/rho-slugs_ft3")}{_v(n ** 3 * D_ft ** 5)}</product></quotient></function>
        <output> fcs/prop-cp-required-{i} </output>
      </fcs_function>
      <fcs_function name="Prop Blade Angle {i}">
        <function><table>
          <independentVar lookup="row"> fcs/prop-advance-ratio-governed </independentVar>
          <independentVar lookup="column"> fcs/prop-cp-required-{i} </independentVar>
          <tableData>
{head}
{rows}
          </tableData>
        </table></function>
        <output> propulsion/engine[{i}]/blade-angle </output>
      </fcs_function>""")
    out.append("    </channel>")
    return "\n".join(out)


def generate_propeller_xml(d: Design) -> str:
    """Constant-speed propeller (JSBSim governor between minrpm and maxrpm)."""
    pmin, pmax = d["propulsion.prop_pitch_min_deg"], d["propulsion.prop_pitch_max_deg"]
    betas = prop_table_betas(d)
    tables = prop_tables(d)
    rpm = d["propulsion.prop_rpm"]
    ixx_slugft2 = d["propulsion.prop_ixx_kg_m2"] / SLUG_FT2_TO_KG_M2

    def table(idx: int) -> str:
        jd, bd, cd = PROP_TABLE_DIGITS["J"], PROP_TABLE_DIGITS["beta"], PROP_TABLE_DIGITS["coefficient"]
        head = "       " + " " * (jd + 5) + "".join(f"{b:{cd + 5}.{bd}f}" for b in betas)
        rows = [f"       {J:{jd + 3}.{jd}f}  " + "".join(f"{c:{cd + 5}.{cd}f}" for c in tables[idx][i])
                for i, J in enumerate(PROP_TABLE_J)]
        return "\n".join([head] + rows)

    return f"""<?xml version="1.0"?>
<!-- GENERATED by `python -m lab.aircraft_design.jetstream` from
     jsbsim_models/aircraft/jetstream/design.toml - do not edit by hand.

     Four-blade variable-pitch propeller, {_f(d["propulsion.prop_diameter_m"])} m, in JSBSim's manual-pitch mode:
     the aircraft's FCS ("Propeller Governor" channel) schedules the blade angle that absorbs the
     engine power at {_f(rpm)} rpm for the current advance ratio, an ideal constant-speed unit that
     behaves the same in trim (dt = 0) and in flight.
     C_THRUST and C_POWER (rows: advance ratio J, columns: blade angle at 0.75 R [deg]) come from a
     one-station blade-element model: section lift slope {_f(d["propulsion.prop_cl_alpha_per_rad"])}/rad,
     cl_max {_f(d["propulsion.prop_cl_max"])}, cd0 {_f(d["propulsion.prop_cd0"])}, induced efficiency
     {_f(d["propulsion.prop_induced_eff"])} on thrust. A teaching estimate, not a manufacturer's map. -->
<propeller name="{PROPELLER_NAME}">
  <ixx unit="SLUG*FT2"> {_f(ixx_slugft2)} </ixx>
  <diameter unit="M"> {_f(d["propulsion.prop_diameter_m"])} </diameter>
  <numblades> {int(d["propulsion.prop_blades"])} </numblades>
  <gearratio> 1.0 </gearratio>
  <minpitch> {_f(pmin)} </minpitch>
  <maxpitch> {_f(pmax)} </maxpitch>

  <table name="C_THRUST" type="internal">
    <tableData>
{table(0)}
    </tableData>
  </table>

  <table name="C_POWER" type="internal">
    <tableData>
{table(1)}
    </tableData>
  </table>
</propeller>
"""


# --------------------------------------------------------------------------------------------
# The aircraft
# --------------------------------------------------------------------------------------------

def generate_xml(design: Design | None = None) -> str:
    """The ``jetstream.xml`` aircraft file for a design [text].

    Properties the lab relies on (see the aircraft README for the full list and signs):
    ``fcs/elevator-cmd-norm``, ``fcs/pitch-trim-cmd-norm``, ``fcs/tab-cmd-rad``,
    ``fcs/elevator-free``, ``fcs/elevator-pos-rad``, ``fcs/tab-pos-rad``,
    ``fcs/hinge-moment-coeff``, ``fcs/stick-force-N``, ``fcs/stick-friction-band-N``,
    ``aero/power-effects-on``, ``aero/alpha-tail-rad``, ``aero/downwash-rad``.
    """
    d = design or load_design()
    g = _derived(d)
    npd = design_neutral_points(d)
    S, b, c = d["geometry.wing_area_m2"], d["geometry.wing_span_m"], d["geometry.mac_m"]
    x_lemac = d["geometry.x_lemac_m"]
    VT, sr, lT_c = g["tail_volume"], g["tail_area_ratio"], g["tail_arm_over_mac"]
    a_wb, a0 = d["wing_body.a_per_rad"], d["wing_body.alpha0_rad"]
    a1, a2, a3 = d["tail.a1_per_rad"], d["tail.a2_per_rad"], d["tail.a3_per_rad"]
    b0, b1, b2, b3 = (d["elevator.b0"], d["elevator.b1_per_rad"], d["elevator.b2_per_rad"],
                      d["elevator.b3_per_rad"])
    de = d["tail.deps_dalpha"]
    iT = d["tail.setting_rad"] - a0     # incidence to the fuselage datum; the book's eta_T is alpha_T at C_L_wb = 0
    eta_max, tab_max = d["elevator.max_rad"], d["tab.max_rad"]
    Se, ce, geta = d["elevator.area_m2"], d["elevator.chord_m"], d["elevator.gearing_rad_m"]
    Ie, De = d["elevator.inertia_kg_m2"], d["elevator.damping_N_m_s"]
    ail_max, rud_max = d["ailerons.max_rad"], d["rudder.max_rad"]
    x_cg = g["x_nominal_cg_m"]
    x_ac = g["x_ac_m"]
    ball_lo = x_cg - d["mass.ballast_travel_m"]
    ball_hi = x_cg + d["mass.ballast_travel_m"]
    dz_ft = d["power_effects.thrust_line_below_cg_m"] * M_TO_FT
    disk_ft2 = g["prop_disk_area_m2"] * M_TO_FT ** 2
    slip_k = d["power_effects.slipstream_tail_fraction"] / (2.0 * disk_ft2)  # per (T0+T1)/qbar
    hinge_to_N = geta * PSF_TO_PA * Se * ce     # F [N] = this * qbar[psf] * C_H
    omega2_k = PSF_TO_PA * Se * ce * (-b2) / Ie  # omega^2 = this * qbar[psf] * k_s
    ex, ey = d["propulsion.engine_x_m"], d["propulsion.engine_y_m"]
    fy = d["mass.fuel_tank_y_m"]
    fuel_cap, fuel0 = d["mass.fuel_tank_capacity_kg"], d["mass.fuel_default_kg"]
    gz = d["gear.z_m"]
    stall = _stall_table(d)
    stall_rows = "\n".join(f"              {_f(al):>14}  {_f(dcl):>14}" for al, dcl in stall)
    I = "      "

    lift = "\n".join([
        _coef("aero/coefficient/CL_wb", "Wing-body lift: a (alpha - alpha_0) + stall round-off",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("aero/wing-body-lift-coeff")),
        _coef("aero/coefficient/CL_tail",
              "Tail lift (S_T/S) k_s C_LT, C_LT = a_1 alpha_T + a_2 eta + a_3 beta_eta (3.12)",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _v(sr), _p("aero/tail-lift-coeff")),
        _coef("aero/coefficient/CL_alphadot_tail",
              "Tail lift from the downwash lag (alpha-dot effect); subtract in frozen-state evaluations",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _v(sr), _p("aero/alphadot-tail-coeff")),
        _coef("aero/coefficient/CL_flap", "Lift increment from flaps",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("fcs/flap-pos-deg"),
              _v(d["flaps.dcl_per_deg"])),
    ])
    drag = "\n".join([
        _coef("aero/coefficient/CD0", "Zero-lift drag", _p("aero/qbar-psf"), _p("metrics/Sw-sqft"),
              _v(d["wing_body.cd0"])),
        _coef("aero/coefficient/CD_induced", "Induced drag k C_L_wb^2", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _v(d["wing_body.k_induced"]), _p("aero/wing-body-lift-coeff"),
              _p("aero/wing-body-lift-coeff")),
        _coef("aero/coefficient/CD_flap", "Drag from flaps", _p("aero/qbar-psf"), _p("metrics/Sw-sqft"),
              _p("fcs/flap-pos-deg"), _v(d["flaps.dcd_per_deg"])),
        _coef("aero/coefficient/CD_gear", "Drag from the landing gear", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("gear/gear-pos-norm"), _v(d["gear.dcd"])),
        _coef("aero/coefficient/CD_beta", "Drag due to sideslip", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("aero/beta-rad"), _p("aero/beta-rad"),
              _v(d["wing_body.cd_beta_per_rad2"])),
    ])
    side = "\n".join([
        _coef("aero/coefficient/CY_beta", "Side force due to sideslip", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("aero/beta-rad"), _v(d["lateral.cy_beta_per_rad"])),
        _coef("aero/coefficient/CY_p", "Side force due to roll rate", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("aero/bi2vel"), _p("velocities/p-aero-rad_sec"),
              _v(d["lateral.cy_p_per_rad"])),
        _coef("aero/coefficient/CY_r", "Side force due to yaw rate", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("aero/bi2vel"), _p("velocities/r-aero-rad_sec"),
              _v(d["lateral.cy_r_per_rad"])),
        _coef("aero/coefficient/CY_dr", "Side force due to rudder", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("fcs/rudder-pos-rad"), _v(d["rudder.cy_dr_per_rad"])),
    ])
    roll = "\n".join([
        _coef("aero/coefficient/Cl_beta", "Rolling moment due to sideslip (dihedral effect)",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("metrics/bw-ft"), _p("aero/beta-rad"),
              _v(d["lateral.cl_beta_per_rad"])),
        _coef("aero/coefficient/Cl_p", "Roll damping", _p("aero/qbar-psf"), _p("metrics/Sw-sqft"),
              _p("metrics/bw-ft"), _p("aero/bi2vel"), _p("velocities/p-aero-rad_sec"),
              _v(d["lateral.cl_p_per_rad"])),
        (f'{I}<function name="aero/coefficient/Cl_r">\n{I}  <description>Rolling moment due to yaw rate'
         f' (c0 + c1 C_L_wb)</description>\n{I}  <product>\n{I}      {_p("aero/qbar-psf")}\n'
         f'{I}      {_p("metrics/Sw-sqft")}\n{I}      {_p("metrics/bw-ft")}\n{I}      {_p("aero/bi2vel")}\n'
         f'{I}      {_p("velocities/r-aero-rad_sec")}\n{I}      <sum>{_v(d["lateral.cl_r_per_rad"])}'
         f'<product>{_v(d["lateral.cl_r_cl_per_rad"])}{_p("aero/wing-body-lift-coeff")}</product></sum>\n'
         f"{I}  </product>\n{I}</function>"),
        _coef("aero/coefficient/Cl_da", "Rolling moment due to aileron (positive = roll right)",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("metrics/bw-ft"),
              _p("fcs/aileron-pos-rad"), _v(d["ailerons.cl_da_per_rad"])),
        _coef("aero/coefficient/Cl_dr", "Rolling moment due to rudder", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("metrics/bw-ft"), _p("fcs/rudder-pos-rad"),
              _v(d["rudder.cl_dr_per_rad"])),
    ])
    pitch = "\n".join([
        (f'{I}<function name="aero/coefficient/Cm0_wb">\n{I}  <description>Wing-body moment about its'
         f" aerodynamic centre C_m0 (+ flaps)</description>\n{I}  <product>\n"
         f'{I}      {_p("aero/qbar-psf")}\n{I}      {_p("metrics/Sw-sqft")}\n{I}      {_p("metrics/cbarw-ft")}\n'
         f'{I}      <sum>{_v(d["wing_body.cm0"])}<product>{_v(d["flaps.dcm_per_deg"])}'
         f'{_p("fcs/flap-pos-deg")}</product></sum>\n{I}  </product>\n{I}</function>'),
        _coef("aero/coefficient/Cm_tail",
              "Tail moment about the wing-body a.c.: -V_T k_s C_LT (3.7); includes pitch damping via alpha_T",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("metrics/cbarw-ft"), _v(-VT),
              _p("aero/tail-lift-coeff")),
        _coef("aero/coefficient/Cm_alphadot_tail",
              "Tail moment from the downwash lag (alpha-dot effect); subtract in frozen-state evaluations",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("metrics/cbarw-ft"), _v(-VT),
              _p("aero/alphadot-tail-coeff")),
        _coef("aero/coefficient/Cm_q_wb", "Wing-body share of pitch damping", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("metrics/cbarw-ft"), _p("aero/ci2vel"),
              _p("velocities/q-aero-rad_sec"), _v(d["wing_body.cm_q_per_rad"])),
        (f'{I}<function name="aero/coefficient/Cm_thrust_offset">\n{I}  <description>Power effect:'
         f" thrust-line offset moment (T0 + T1) dz [lbf ft], thrust line {_f(d['power_effects.thrust_line_below_cg_m'])} m"
         f" below the cg (nose-up); off with aero/power-effects-on = 0</description>\n{I}  <product>\n"
         f'{I}      {_p("aero/power-effects-on")}\n{I}      <sum>{_p("propulsion/engine[0]/thrust-lbs")}'
         f'{_p("propulsion/engine[1]/thrust-lbs")}</sum>\n{I}      {_v(dz_ft)}\n{I}  </product>\n{I}</function>'),
    ])
    yaw = "\n".join([
        _coef("aero/coefficient/Cn_beta", "Yawing moment due to sideslip (weathercock stability)",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("metrics/bw-ft"), _p("aero/beta-rad"),
              _v(d["lateral.cn_beta_per_rad"])),
        _coef("aero/coefficient/Cn_p", "Yawing moment due to roll rate (c1 C_L_wb)", _p("aero/qbar-psf"),
              _p("metrics/Sw-sqft"), _p("metrics/bw-ft"), _p("aero/bi2vel"),
              _p("velocities/p-aero-rad_sec"), _p("aero/wing-body-lift-coeff"),
              _v(d["lateral.cn_p_cl_per_rad"])),
        _coef("aero/coefficient/Cn_r", "Yaw damping", _p("aero/qbar-psf"), _p("metrics/Sw-sqft"),
              _p("metrics/bw-ft"), _p("aero/bi2vel"), _p("velocities/r-aero-rad_sec"),
              _v(d["lateral.cn_r_per_rad"])),
        (f'{I}<function name="aero/coefficient/Cn_da">\n{I}  <description>Yawing moment due to aileron'
         f" (adverse yaw, grows with C_L)</description>\n{I}  <product>\n{I}      {_p('aero/qbar-psf')}\n"
         f"{I}      {_p('metrics/Sw-sqft')}\n{I}      {_p('metrics/bw-ft')}\n{I}      {_p('fcs/aileron-pos-rad')}\n"
         f'{I}      <sum>{_v(d["ailerons.cn_da_per_rad"])}<product>{_v(d["ailerons.cn_da_cl_per_rad"])}'
         f'{_p("aero/wing-body-lift-coeff")}</product></sum>\n{I}  </product>\n{I}</function>'),
        _coef("aero/coefficient/Cn_dr", "Yawing moment due to rudder (positive rudder -> nose left)",
              _p("aero/qbar-psf"), _p("metrics/Sw-sqft"), _p("metrics/bw-ft"), _p("fcs/rudder-pos-rad"),
              _v(d["rudder.cn_dr_per_rad"])),
    ])

    def engine(i: int, y: float) -> str:
        # handed propellers (left clockwise from behind, right counter-clockwise): torque and
        # gyroscopic moments cancel in symmetric flight
        return f"""    <engine file="{ENGINE_NAME}">
      <feed> {i} </feed>
      <thruster file="{PROPELLER_NAME}">
        <sense> {1 if i == 0 else -1} </sense>
{_loc(ex, y, 0.0, "        ")}
        <orient unit="DEG"> <roll> 0 </roll> <pitch> 0 </pitch> <yaw> 0 </yaw> </orient>
      </thruster>
    </engine>"""

    def tank(y: float) -> str:
        return f"""    <tank type="FUEL">
{_loc(x_cg, y, 0.0, "      ")}
      <capacity unit="KG"> {_f(fuel_cap)} </capacity>
      <contents unit="KG"> {_f(fuel0)} </contents>
    </tank>"""

    def gear(name: str, x: float, y: float, spring: float, damp: float, steer: float,
             brake: str) -> str:
        return f"""    <contact type="BOGEY" name="{name}">
{_loc(x, y, gz, "      ")}
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.02 </rolling_friction>
      <spring_coeff unit="LBS/FT"> {_f(spring)} </spring_coeff>
      <damping_coeff unit="LBS/FT/SEC"> {_f(damp)} </damping_coeff>
      <max_steer unit="DEG"> {_f(steer)} </max_steer>
      <brake_group> {brake} </brake_group>
      <retractable> 1 </retractable>
    </contact>"""

    def structure(name: str, x: float, y: float, z: float) -> str:
        return f"""    <contact type="STRUCTURE" name="{name}">
{_loc(x, y, z, "      ")}
      <static_friction> 1 </static_friction>
      <dynamic_friction> 1 </dynamic_friction>
      <spring_coeff unit="LBS/FT"> 40000 </spring_coeff>
      <damping_coeff unit="LBS/FT/SEC"> 8000 </damping_coeff>
    </contact>"""

    def hinge_sum(eta_prop: str) -> str:
        return (f"<sum>{_v(b0)}<product>{_v(b1)}{_p('aero/alpha-tail-rad')}</product>"
                f"<product>{_v(b2)}{_p(eta_prop)}</product>"
                f"<product>{_v(b3)}{_p('fcs/tab-pos-rad')}</product></sum>")

    h_lo = d["mass.nominal_cg_h"] - d["mass.ballast_kg"] * d["mass.ballast_travel_m"] / (d["mass.mtow_kg"] * c)
    h_hi = d["mass.nominal_cg_h"] + d["mass.ballast_kg"] * d["mass.ballast_travel_m"] / (d["mass.mtow_kg"] * c)

    return f"""<?xml version="1.0"?>
<!-- GENERATED by `python -m lab.aircraft_design.jetstream` from
     jsbsim_models/aircraft/jetstream/design.toml - do not edit by hand; edit design.toml and
     regenerate (tests/test_jetstream_model.py checks that this file matches the design).

     flightlab `jetstream`: a Jetstream-31-class twin turboprop for flight-test teaching. A TEACHING
     MODEL built from public figures and textbook estimates, NOT a manufacturer's data pack.

     Reference geometry (structural frame: x aft from the nose datum, z up) [m]:
       x_LEMAC = {_f(x_lemac)} m   cbar = {_f(c)} m   =>  h = (x_cg - x_LEMAC) / cbar
       x_LEMAC = {_f(x_lemac / IN_TO_M)} in   cbar = {_f(c / IN_TO_M)} in
       AERORP at the wing-body aerodynamic centre h_0 = {_f(d["wing_body.h0"])}: x = {_f(x_ac)} m
       nominal cg h = {_f(d["mass.nominal_cg_h"])}: x = {_f(x_cg)} m; every mass, the AERORP and the thrust
       line in the structure sit at z = 0, so the thrust-line offset is a named, switchable moment.
     Design neutral points (power off): h_n = {_f(round(npd["h_n"], 4))} (eq 3.18), h_n' = {_f(round(npd["h_n_free"], 4))} (eq 3.26).
     Ballast pointmass[0] may move over x = {_f(ball_lo)} .. {_f(ball_hi)} m; at {_f(d["mass.mtow_kg"])} kg that
     moves the cg over h = {_f(round(h_lo, 3))} .. {_f(round(h_hi, 3))} (more at lighter weights).
-->
<fdm_config name="jetstream" version="2.0" release="ALPHA"
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">

  <fileheader>
    <author> flightlab </author>
    <filecreationdate> 2024-01-01 </filecreationdate>
    <version> {d.meta.get("version", "1.0")} </version>
    <description> {d.meta.get("title", "flightlab jetstream")} </description>
    <note> Teaching model from public figures (span, area, masses, power, speeds) and textbook
      estimates; not a manufacturer's data pack. Aerodynamics as a component build-up after
      M. V. Cook, Flight Dynamics Principles, eq 3.7-3.12 and 3.21. See README.md. </note>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> {_f(S)} </wingarea>
    <wingspan unit="M"> {_f(b)} </wingspan>
    <chord unit="M"> {_f(c)} </chord>
    <htailarea unit="M2"> {_f(d["tail.area_m2"])} </htailarea>
    <htailarm unit="M"> {_f(d["tail.arm_m"])} </htailarm>
    <vtailarea unit="M2"> 3.8 </vtailarea>
    <vtailarm unit="M"> 6.0 </vtailarm>
{_loc(x_ac, 0.0, 0.0, "    ", "AERORP")}
{_loc(d["geometry.eyepoint_x_m"], 0.0, d["geometry.eyepoint_z_m"], "    ", "EYEPOINT")}
{_loc(x_cg, 0.0, 0.0, "    ", "VRP")}
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2"> {_f(d["mass.ixx_empty_kg_m2"])} </ixx>
    <iyy unit="KG*M2"> {_f(d["mass.iyy_empty_kg_m2"])} </iyy>
    <izz unit="KG*M2"> {_f(d["mass.izz_empty_kg_m2"])} </izz>
    <ixy unit="KG*M2"> 0 </ixy>
    <ixz unit="KG*M2"> {_f(d["mass.ixz_empty_kg_m2"])} </ixz>
    <iyz unit="KG*M2"> 0 </iyz>
    <emptywt unit="KG"> {_f(d["mass.empty_kg"])} </emptywt>
{_loc(g["x_empty_cg_m"], 0.0, 0.0, "    ", "CG")}
    <pointmass name="ballast">
      <description> Movable ballast: the lab moves it with inertia/pointmass-location-X-inches[0]
        (x = {_f(ball_lo)} .. {_f(ball_hi)} m) to set the cg at constant weight. </description>
      <weight unit="KG"> {_f(d["mass.ballast_kg"])} </weight>
{_loc(x_cg, 0.0, 0.0, "      ")}
    </pointmass>
    <pointmass name="payload">
      <description> Payload at the nominal cg: the lab sets inertia/pointmass-weight-lbs[1] to set the weight. </description>
      <weight unit="KG"> {_f(d["mass.payload_default_kg"])} </weight>
{_loc(x_cg, 0.0, 0.0, "      ")}
    </pointmass>
  </mass_balance>

  <ground_reactions>
{gear("NOSE", d["gear.nose_x_m"], 0.0, 12000, 4000, 30, "NONE")}
{gear("LEFT_MAIN", d["gear.main_x_m"], -d["gear.main_y_m"], 40000, 8000, 0, "LEFT")}
{gear("RIGHT_MAIN", d["gear.main_x_m"], d["gear.main_y_m"], 40000, 8000, 0, "RIGHT")}
{structure("TAIL_BUMPER", d["geometry.fuselage_length_m"] - 1.2, 0.0, -0.7)}
{structure("LEFT_WING_TIP", d["gear.main_x_m"], -0.5 * b, 0.2)}
{structure("RIGHT_WING_TIP", d["gear.main_x_m"], 0.5 * b, 0.2)}
{structure("NOSE_TIP", 0.0, 0.0, 0.0)}
  </ground_reactions>

  <propulsion>
{engine(0, -ey)}
{engine(1, ey)}
{tank(-fy)}
{tank(fy)}
  </propulsion>

  <flight_control name="jetstream FCS">
    <!-- Lab interface properties (written by the lab, read here). -->
    <property value="0"> fcs/tab-cmd-rad </property>
    <property value="0"> fcs/elevator-free </property>
    <property value="0"> fcs/stick-friction-band-N </property>
    <property value="1"> aero/power-effects-on </property>
    <property value="0"> fcs/stick-force-N </property>

    <channel name="Pitch">
      <summer name="Pitch Trim Sum">
        <input> fcs/elevator-cmd-norm </input>
        <input> fcs/pitch-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
        <output> fcs/pitch-trim-sum </output>
      </summer>
      <pure_gain name="Elevator Command">
        <description> Stick-held elevator angle eta [rad], positive trailing edge down </description>
        <input> fcs/pitch-trim-sum </input>
        <gain> {_f(eta_max)} </gain>
        <output> fcs/elevator-cmd-rad </output>
      </pure_gain>
      <pure_gain name="Tab Position">
        <description> Trim tab beta_eta [rad], positive trailing edge down </description>
        <input> fcs/tab-cmd-rad </input>
        <gain> 1 </gain>
        <clipto> <min> {_f(-tab_max)} </min> <max> {_f(tab_max)} </max> </clipto>
        <output> fcs/tab-pos-rad </output>
      </pure_gain>
      <fcs_function name="Downwash">
        <description> eps = (d eps/d alpha)(alpha - alpha_0) [rad], quasi-static (lag term: CL/Cm_alphadot_tail) </description>
        <function><product>{_v(de)}<difference>{_p("aero/alpha-rad")}{_v(a0)}</difference></product></function>
        <output> aero/downwash-rad </output>
      </fcs_function>
      <fcs_function name="Alpha Tail">
        <description> alpha_T = alpha - eps + eta_T + q l_T / V [rad] (3.11 plus pitch rate) </description>
        <function><sum>
          {_p("aero/alpha-rad")}
          <product><value>-1</value>{_p("aero/downwash-rad")}</product>
          {_v(iT)}
          <product>{_v(2.0 * lT_c)}{_p("velocities/q-aero-rad_sec")}{_p("aero/ci2vel")}</product>
        </sum></function>
        <output> aero/alpha-tail-rad </output>
      </fcs_function>
      <fcs_function name="Slipstream Factor">
        <description> Power effect: k_s = 1 + f_s (T0 + T1)/(2 qbar A_disk) (momentum theory), 1 when off </description>
        <function><sum><value>1</value><product>{_p("aero/power-effects-on")}{_v(slip_k)}
          <quotient><sum>{_p("propulsion/engine[0]/thrust-lbs")}{_p("propulsion/engine[1]/thrust-lbs")}</sum>
            <max>{_p("aero/qbar-psf")}<value>1</value></max></quotient></product></sum></function>
        <clipto> <min> 0.5 </min> <max> 3 </max> </clipto>
        <output> aero/slipstream-factor </output>
      </fcs_function>
      <fcs_function name="Elevator Float">
        <description> Free-elevator float angle where C_H = 0: (b0 + b1 alpha_T + b3 beta)/(-b2) [rad] </description>
        <function><quotient><sum>{_v(b0)}<product>{_v(b1)}{_p("aero/alpha-tail-rad")}</product><product>{_v(b3)}{_p("fcs/tab-pos-rad")}</product></sum>{_v(-b2)}</quotient></function>
        <clipto> <min> {_f(-eta_max)} </min> <max> {_f(eta_max)} </max> </clipto>
        <output> fcs/elevator-float-rad </output>
      </fcs_function>
      <switch name="Elevator Target">
        <default value="fcs/elevator-float-rad"/>
        <test value="fcs/elevator-cmd-rad"> fcs/elevator-free lt 0.5 </test>
        <output> fcs/elevator-target-rad </output>
      </switch>
      <lag_filter name="Elevator Free Lag">
        <input> fcs/elevator-target-rad </input>
        <c1> {_f(1.0 / d["elevator.float_lag_s"])} </c1>
        <output> fcs/elevator-free-lag-rad </output>
      </lag_filter>
      <fcs_function name="Elevator Omega2">
        <description> Free elevator natural frequency squared: qbar S_e c_e (-b2) k_s / I_e [rad2/s2] </description>
        <function><max><product>{_v(omega2_k)}{_p("aero/qbar-psf")}{_p("aero/slipstream-factor")}</product><value>1</value></max></function>
        <output> fcs/elevator-omega2-rad2_s2 </output>
      </fcs_function>
      <second_order_filter name="Elevator Free Dynamics">
        <description> I_e eta'' + D_e eta' = H(eta): second order about the float angle </description>
        <input> fcs/elevator-target-rad </input>
        <c1> 0 </c1>
        <c2> 0 </c2>
        <c3> fcs/elevator-omega2-rad2_s2 </c3>
        <c4> 1 </c4>
        <c5> {_f(De / Ie)} </c5>
        <c6> fcs/elevator-omega2-rad2_s2 </c6>
        <clipto> <min> {_f(-eta_max)} </min> <max> {_f(eta_max)} </max> </clipto>
        <output> fcs/elevator-free-dyn-rad </output>
      </second_order_filter>
      <switch name="Elevator Position">
        <description> fcs/elevator-free: 0 fixed (stick held), 1 free quasi-static, 2 free with dynamics </description>
        <default value="fcs/elevator-cmd-rad"/>
        <test value="fcs/elevator-free-dyn-rad"> fcs/elevator-free ge 1.5 </test>
        <test value="fcs/elevator-free-lag-rad"> fcs/elevator-free ge 0.5 </test>
        <output> fcs/elevator-pos-rad </output>
      </switch>
      <pure_gain name="Elevator Position Normalized">
        <input> fcs/elevator-pos-rad </input>
        <gain> {_f(1.0 / eta_max)} </gain>
        <output> fcs/elevator-pos-norm </output>
      </pure_gain>
      <fcs_function name="Hinge Moment Coefficient">
        <description> C_H = k_s (b0 + b1 alpha_T + b2 eta + b3 beta_eta) (3.21), free-stream referred </description>
        <function><product>{_p("aero/slipstream-factor")}{hinge_sum("fcs/elevator-pos-rad")}</product></function>
        <output> fcs/hinge-moment-coeff </output>
      </fcs_function>
      <fcs_function name="Stick Force Aero">
        <description> F = g_eta qbar S_e c_e C_H [N], positive = pull (holds negative eta) </description>
        <function><product>{_v(hinge_to_N)}{_p("aero/qbar-psf")}{_p("fcs/hinge-moment-coeff")}</product></function>
        <output> fcs/stick-force-aero-N </output>
      </fcs_function>
      <fcs_function name="Stick Force Friction">
        <description> Recorded stick force: play operator of width fcs/stick-friction-band-N about the
          aerodynamic force (control-circuit friction); equals it when the band is 0 </description>
        <function><max>
          <difference>{_p("fcs/stick-force-aero-N")}<product><value>0.5</value>{_p("fcs/stick-friction-band-N")}</product></difference>
          <min><sum>{_p("fcs/stick-force-aero-N")}<product><value>0.5</value>{_p("fcs/stick-friction-band-N")}</product></sum>{_p("fcs/stick-force-N")}</min>
        </max></function>
        <output> fcs/stick-force-N </output>
      </fcs_function>
    </channel>

    <channel name="Roll">
      <summer name="Roll Trim Sum">
        <input> fcs/aileron-cmd-norm </input>
        <input> fcs/roll-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
        <output> fcs/roll-trim-sum </output>
      </summer>
      <pure_gain name="Left Aileron">
        <input> fcs/roll-trim-sum </input>
        <gain> {_f(ail_max)} </gain>
        <output> fcs/left-aileron-pos-rad </output>
      </pure_gain>
      <pure_gain name="Right Aileron">
        <input> fcs/roll-trim-sum </input>
        <gain> {_f(-ail_max)} </gain>
        <output> fcs/right-aileron-pos-rad </output>
      </pure_gain>
      <pure_gain name="Aileron Mean">
        <description> (left - right)/2 [rad]: positive = left trailing edge down = roll right (JSBSim sign) </description>
        <input> fcs/roll-trim-sum </input>
        <gain> {_f(ail_max)} </gain>
        <output> fcs/aileron-pos-rad </output>
      </pure_gain>
    </channel>

    <channel name="Yaw">
      <summer name="Yaw Trim Sum">
        <input> fcs/rudder-cmd-norm </input>
        <input> fcs/yaw-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
        <output> fcs/yaw-trim-sum </output>
      </summer>
      <pure_gain name="Rudder">
        <description> positive = trailing edge left = nose left (Cook's zeta) </description>
        <input> fcs/yaw-trim-sum </input>
        <gain> {_f(rud_max)} </gain>
        <output> fcs/rudder-pos-rad </output>
      </pure_gain>
    </channel>

{_governor_channel(d)}

    <channel name="Flaps and gear">
      <kinematic name="Flaps Control">
        <input> fcs/flap-cmd-norm </input>
        <traverse>
          <setting> <position> 0 </position> <time> 0 </time> </setting>
          <setting> <position> {_f(d["flaps.max_deg"])} </position> <time> {_f(d["flaps.full_travel_s"])} </time> </setting>
        </traverse>
        <output> fcs/flap-pos-deg </output>
      </kinematic>
      <kinematic name="Gear Control">
        <input> gear/gear-cmd-norm </input>
        <traverse>
          <setting> <position> 0 </position> <time> 0 </time> </setting>
          <setting> <position> 1 </position> <time> 6 </time> </setting>
        </traverse>
        <output> gear/gear-pos-norm </output>
      </kinematic>
    </channel>
  </flight_control>

  <aerodynamics>
    <function name="aero/wing-body-lift-coeff">
      <description> C_L_wb = a (alpha - alpha_0) + stall round-off (zero in the linear range) </description>
      <sum>
        <product>{_v(a_wb)}<difference>{_p("aero/alpha-rad")}{_v(a0)}</difference></product>
        <table>
          <independentVar lookup="row"> aero/alpha-rad </independentVar>
          <tableData>
{stall_rows}
          </tableData>
        </table>
      </sum>
    </function>
    <function name="aero/tail-lift-coeff">
      <description> k_s C_LT = k_s (a_1 alpha_T + a_2 eta + a_3 beta_eta), free-stream referred (3.12) </description>
      <product>{_p("aero/slipstream-factor")}<sum>
        <product>{_v(a1)}{_p("aero/alpha-tail-rad")}</product>
        <product>{_v(a2)}{_p("fcs/elevator-pos-rad")}</product>
        <product>{_v(a3)}{_p("fcs/tab-pos-rad")}</product>
      </sum></product>
    </function>
    <function name="aero/alphadot-tail-coeff">
      <description> Tail lift from the downwash lag: k_s a_1 (d eps/d alpha) alpha-dot l_T / V </description>
      <product>{_p("aero/slipstream-factor")}{_v(a1 * de * 2.0 * lT_c)}{_p("aero/ci2vel")}{_p("aero/alphadot-rad_sec")}</product>
    </function>

    <axis name="LIFT">
{lift}
    </axis>

    <axis name="DRAG">
{drag}
    </axis>

    <axis name="SIDE">
{side}
    </axis>

    <axis name="ROLL">
{roll}
    </axis>

    <axis name="PITCH">
{pitch}
    </axis>

    <axis name="YAW">
{yaw}
    </axis>
  </aerodynamics>
</fdm_config>
"""


def generate_files(design: Design | None = None) -> dict[str, str]:
    """All generated files, keyed by their path relative to the JSBSim root [text]."""
    d = design or load_design()
    return {
        AIRCRAFT_XML_RELPATH: generate_xml(d),
        ENGINE_XML_RELPATH: generate_engine_xml(d),
        PROPELLER_XML_RELPATH: generate_propeller_xml(d),
    }


def write_files(design: Design | None = None, root: str | os.PathLike | None = None) -> list[Path]:
    """Write the generated files under ``root`` (default: the lab's JSBSim root), atomically.

    Returns
    -------
    list of Path
        The files written.
    """
    base = Path(root) if root is not None else models_root()
    out = []
    for rel, text in generate_files(design).items():
        p = base / rel
        atomic_write_text(p, text)
        out.append(p)
    return out


def main(argv: list[str] | None = None) -> int:
    """Regenerate the jetstream XML from its design file (``python -m lab.aircraft_design.jetstream``)."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m lab.aircraft_design.jetstream", description=main.__doc__)
    ap.add_argument("--design", default=None, help="design TOML (default: the packaged one)")
    ap.add_argument("--root", default=None, help="JSBSim root to write into (default: jsbsim_models/)")
    ap.add_argument("--check", action="store_true", help="only check that the files are up to date")
    args = ap.parse_args(argv)
    d = load_design(args.design)
    base = Path(args.root) if args.root else models_root()
    if args.check:
        stale = [rel for rel, text in generate_files(d).items()
                 if not (base / rel).exists() or (base / rel).read_text(encoding="utf-8") != text]
        for rel in stale:
            print(f"out of date: {base / rel}", file=sys.stderr)
        return 1 if stale else 0
    for p in write_files(d, base):
        print(f"wrote {p}")
    npd = design_neutral_points(d)
    print(f"design neutral points (power off): h_n = {npd['h_n']:.4f} (3.18), "
          f"h_n' = {npd['h_n_free']:.4f} (3.26)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
