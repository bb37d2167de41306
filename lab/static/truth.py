"""Truth beside the flight-test result: frozen-state neutral points of the flying model.

At a trim, the aerodynamic pitching-moment and lift coefficients are evaluated at α ± 0.5° with
the rest of the state frozen (``run_ic``), and ``h_n = h − dC_m/dC_L`` (Cook eq 3.14-3.18). Two
traps (``jsbsim-notes.md``, "Truth for static stability"): ``run_ic`` leaves a non-zero α̇ from the
unbalanced normal acceleration, so the model's α̇ terms are subtracted; and a propeller aircraft's
elevator power depends on the slipstream, so the trim-gradient (flight-test) neutral point
differs from this aerodynamic one — a real power effect, reported beside it.

For a model with a floating elevator (``fcs/elevator-float-rad``) the controls-free point holds the
elevator at its C_H = 0 angle at each α.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from ..flight.aircraft import Aircraft
from ..flight.controls import angle_to_command, surface_map, total_command

__all__ = ["FrozenNeutralPoints", "frozen_neutral_points"]

_DALPHA_RAD = math.radians(0.5)


@dataclass(frozen=True)
class FrozenNeutralPoints:
    """Frozen-state neutral points [fraction of c̄] at one trim, with what they were taken at."""

    h: float
    h_n: float
    h_n_free: float | None
    CL: float
    alpha_rad: float
    power_effects: bool | None
    subtracted: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"h": self.h, "h_n": self.h_n, "h_n_free": self.h_n_free, "CL": self.CL,
                "alpha_rad": self.alpha_rad, "power_effects": self.power_effects,
                "alphadot_terms_subtracted": list(self.subtracted),
                "method": "frozen state: C_m and C_L at alpha +- 0.5 deg (run_ic), alpha-dot terms removed"}


def _alphadot_terms(ac: Aircraft) -> tuple[list[str], list[str]]:
    """Properties of the LIFT and PITCH axis functions that carry an α̇ term (by name)."""
    root = ET.parse(ac.info.xml_path).getroot()
    lift, pitch = [], []
    for axis in root.iter("axis"):
        name = (axis.get("name") or "").upper()
        for fn in axis.iter("function"):
            n = fn.get("name", "")
            if "adot" in n.lower() or "alphadot" in n.lower():
                if name == "LIFT" and ac.has(n):
                    lift.append(n)
                elif name == "PITCH" and ac.has(n):
                    pitch.append(n)
    return lift, pitch


def _coefficients(ac: Aircraft, lift_terms, pitch_terms) -> tuple[float, float]:
    f = ac.fdm
    q, S, c = f["aero/qbar-psf"], f["metrics/Sw-sqft"], f["metrics/cbarw-ft"]
    m = f["moments/m-aero-lbsft"] - sum(f[p] for p in pitch_terms)
    L = f["forces/fwz-aero-lbs"] - sum(f[p] for p in lift_terms)
    return m / (q * S * c), L / (q * S)


def frozen_neutral_points(ac: Aircraft, *, power_effects: bool | None = None) -> FrozenNeutralPoints:
    """Frozen-state controls-fixed (and, where modelled, controls-free) neutral points at the
    aircraft's current trim (call right after :func:`lab.flight.trim.trim`).

    Parameters
    ----------
    power_effects : bool, optional
        For lab models with the ``aero/power-effects-on`` switch: evaluate with power effects on or
        off (the design formulae are power off). Restored afterwards.

    The simulator is left at the trim (``ic/`` restored, ``run_ic``).
    """
    f = ac.fdm
    lift_terms, pitch_terms = _alphadot_terms(ac)
    switch = "aero/power-effects-on"
    pe_before = f[switch] if ac.has(switch) else None
    if power_effects is not None and pe_before is not None:
        f[switch] = 1.0 if power_effects else 0.0
    a0 = f["ic/alpha-rad"]
    h = ac.mass_properties().cg_h
    sm = surface_map(ac)
    elev_cmd = sm.command["elevator"]
    cmd0 = f[elev_cmd]
    has_float = ac.has("fcs/elevator-float-rad")
    status = f.get_trim_status()
    f.set_trim_status(True)
    try:
        fixed, free = [], []
        for da in (-_DALPHA_RAD, _DALPHA_RAD):
            f["ic/alpha-rad"] = a0 + da
            f[elev_cmd] = cmd0
            f.run_ic()
            fixed.append(_coefficients(ac, lift_terms, pitch_terms))
            if has_float:
                for _ in range(3):  # the command-to-angle map is linear; 3 passes reach 1e-12 rad
                    err = f["fcs/elevator-float-rad"] - sm.sign["elevator"] * f["fcs/elevator-pos-rad"]
                    f[elev_cmd] = f[elev_cmd] + float(angle_to_command(sm, "elevator", err,
                                                                       total_command(ac, sm, "elevator")))
                    f.run_ic()
                free.append(_coefficients(ac, lift_terms, pitch_terms))
        f["ic/alpha-rad"] = a0
        f[elev_cmd] = cmd0
        if pe_before is not None:
            f[switch] = pe_before
        f.run_ic()
        f.get_propulsion().get_steady_state()
        f.run_ic()
        cl0 = _coefficients(ac, lift_terms, pitch_terms)[1]
    finally:
        f.set_trim_status(status)
    (cm1, cl1), (cm2, cl2) = fixed
    h_n = h - (cm2 - cm1) / (cl2 - cl1)
    h_n_free = None
    if free:
        (fm1, fl1), (fm2, fl2) = free
        h_n_free = h - (fm2 - fm1) / (fl2 - fl1)
    pe = None if pe_before is None else bool(pe_before if power_effects is None else power_effects)
    return FrozenNeutralPoints(h, h_n, h_n_free, cl0, a0, pe, tuple(lift_terms + pitch_terms))
