"""Unit conversions: the one place where imperial and degree quantities meet the lab's SI.

Inside the lab everything is SI and radians. JSBSim's properties (ft, lbs, slug, knots, deg) and
foreign flight-test logs are converted here and nowhere else.
"""
from __future__ import annotations

import math

__all__ = [
    "FT_TO_M", "M_TO_FT", "KT_TO_M_S", "M_S_TO_KT", "LBF_TO_N", "N_TO_LBF", "LB_TO_KG", "KG_TO_LB",
    "SLUG_TO_KG", "IN_TO_M", "SLUG_FT3_TO_KG_M3", "SLUG_FT2_TO_KG_M2", "PSF_TO_PA", "G0_M_S2",
    "DEG_TO_RAD", "RAD_TO_DEG", "UNIT_FACTORS", "UNIT_DIMENSIONS", "SI_UNITS", "to_si", "from_si",
    "unit_factor", "si_unit",
]

FT_TO_M = 0.3048
M_TO_FT = 1.0 / FT_TO_M
IN_TO_M = 0.0254
KT_TO_M_S = 1852.0 / 3600.0
M_S_TO_KT = 1.0 / KT_TO_M_S
LB_TO_KG = 0.45359237
KG_TO_LB = 1.0 / LB_TO_KG
G0_M_S2 = 9.80665
LBF_TO_N = LB_TO_KG * G0_M_S2
N_TO_LBF = 1.0 / LBF_TO_N
SLUG_TO_KG = LBF_TO_N / FT_TO_M          # 14.5939 kg
SLUG_FT3_TO_KG_M3 = SLUG_TO_KG / FT_TO_M**3
SLUG_FT2_TO_KG_M2 = SLUG_TO_KG * FT_TO_M**2
PSF_TO_PA = LBF_TO_N / FT_TO_M**2
DEG_TO_RAD = math.pi / 180.0
RAD_TO_DEG = 180.0 / math.pi

#: Multiplicative factor from a unit to the lab's SI unit of the same dimension.
#: revolutions per minute -> rad/s (propeller and engine speeds)
RPM_TO_RAD_S = 2 * math.pi / 60.0

UNIT_FACTORS: dict[str, float] = {
    # angle
    "rad": 1.0, "deg": DEG_TO_RAD,
    # angular rate
    "rad/s": 1.0, "deg/s": DEG_TO_RAD, "rpm": RPM_TO_RAD_S,
    "rad/s2": 1.0, "rad/s^2": 1.0, "deg/s2": DEG_TO_RAD, "deg/s^2": DEG_TO_RAD,
    # length
    "m": 1.0, "ft": FT_TO_M, "in": IN_TO_M, "km": 1000.0, "nmi": 1852.0,
    # speed
    "m/s": 1.0, "ft/s": FT_TO_M, "kt": KT_TO_M_S, "kts": KT_TO_M_S, "knot": KT_TO_M_S,
    "km/h": 1000.0 / 3600.0, "ft/min": FT_TO_M / 60.0, "fpm": FT_TO_M / 60.0,
    # acceleration
    "m/s2": 1.0, "m/s^2": 1.0, "ft/s2": FT_TO_M, "ft/s^2": FT_TO_M, "g": G0_M_S2,
    # force
    "N": 1.0, "lbf": LBF_TO_N, "daN": 10.0, "kN": 1000.0,
    # mass
    "kg": 1.0, "lb": LB_TO_KG, "lbs": LB_TO_KG, "slug": SLUG_TO_KG,
    # density, pressure
    "kg/m3": 1.0, "kg/m^3": 1.0, "slug/ft3": SLUG_FT3_TO_KG_M3, "slug/ft^3": SLUG_FT3_TO_KG_M3,
    "Pa": 1.0, "hPa": 100.0, "psf": PSF_TO_PA, "lbf/ft2": PSF_TO_PA,
    # time
    "s": 1.0, "ms": 1e-3, "min": 60.0,
    # dimensionless
    "1": 1.0, "-": 1.0, "": 1.0, "norm": 1.0, "%": 0.01, "fraction": 1.0,
}


#: Physical dimension of every unit in :data:`UNIT_FACTORS` (to refuse, say, a speed mapped onto an
#: angle channel, and to name the SI unit a value was converted to).
UNIT_DIMENSIONS: dict[str, str] = {
    **dict.fromkeys(("rad", "deg"), "angle"),
    **dict.fromkeys(("rad/s", "deg/s", "rpm"), "angular rate"),
    **dict.fromkeys(("rad/s2", "rad/s^2", "deg/s2", "deg/s^2"), "angular acceleration"),
    **dict.fromkeys(("m", "ft", "in", "km", "nmi"), "length"),
    **dict.fromkeys(("m/s", "ft/s", "kt", "kts", "knot", "km/h", "ft/min", "fpm"), "speed"),
    **dict.fromkeys(("m/s2", "m/s^2", "ft/s2", "ft/s^2", "g"), "acceleration"),
    **dict.fromkeys(("N", "lbf", "daN", "kN"), "force"),
    **dict.fromkeys(("kg", "lb", "lbs", "slug"), "mass"),
    **dict.fromkeys(("kg/m3", "kg/m^3", "slug/ft3", "slug/ft^3"), "density"),
    **dict.fromkeys(("Pa", "hPa", "psf", "lbf/ft2"), "pressure"),
    **dict.fromkeys(("s", "ms", "min"), "time"),
    **dict.fromkeys(("1", "-", "", "norm", "%", "fraction"), "dimensionless ratio"),
}

#: The lab's SI unit of each dimension.
SI_UNITS: dict[str, str] = {
    "angle": "rad", "angular rate": "rad/s", "angular acceleration": "rad/s^2", "length": "m",
    "speed": "m/s", "acceleration": "m/s^2", "force": "N", "mass": "kg", "density": "kg/m^3",
    "pressure": "Pa", "time": "s", "dimensionless ratio": "1",
}


def si_unit(unit: str) -> str:
    """The SI unit that :func:`unit_factor` converts ``unit`` to (``"kt"`` -> ``"m/s"``).

    Raises
    ------
    ValueError
        For a unit the lab does not know.
    """
    u = unit.strip()
    if u not in UNIT_DIMENSIONS:
        unit_factor(u)  # raises with the list of known units
    return SI_UNITS[UNIT_DIMENSIONS[u]]


def unit_factor(unit: str) -> float:
    """Factor that converts a value in ``unit`` to the lab's SI unit [-].

    Raises
    ------
    ValueError
        For a unit the lab does not know, listing the ones it does.
    """
    try:
        return UNIT_FACTORS[unit.strip()]
    except KeyError:
        known = ", ".join(sorted(k for k in UNIT_FACTORS if k))
        raise ValueError(f"unknown unit {unit!r}; known units: {known}") from None


def to_si(value, unit: str):
    """Convert ``value`` given in ``unit`` to SI (degrees Celsius and the like are not supported)."""
    return value * unit_factor(unit)


def from_si(value, unit: str):
    """Convert an SI ``value`` into ``unit``."""
    return value / unit_factor(unit)
