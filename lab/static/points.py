"""Stabilised test points of the static-stability flight tests: the point table, its geometry and loading.

A static test (M. V. Cook, *Flight Dynamics Principles*, §3.3, Examples 3.2 and 3.3) gives one row
per stabilised point: the cg position and weight, air density and speed (so ``C_L`` follows), the
elevator angle to trim and, for the controls-free test, the stick force. This module holds

* the canonical point-table columns (:data:`POINT_COLUMNS`), SI and radians, signs as
  :mod:`lab.records` (elevator trailing edge down positive, stick force pull positive);
* :class:`StaticGeometry`: the reference areas and chords the reduction needs, from a small TOML file;
* :class:`LoadingSheet`: cg and weight per point from the fuel used, for logs that record fuel
  rather than cg;
* :func:`read_points`: a CSV in the canonical columns, or a foreign CSV through a column map
  (the ``lab.records`` format, ``docs/column-map.md``) with its unit conversion;
* :func:`prepare_points`: the checks and defaults every reduction applies to a table, however made.

No simulator here: the same table comes from :mod:`lab.static.campaign` or from real flight-test
data. The format is described in ``docs/static-data-format.md``.
"""
from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd

from lab.errors import (
    CgOutOfRangeError,
    ColumnMapError,
    InsufficientDataError,
    MissingChannelsError,
    ModelFileError,
    RecordError,
    WeightOutOfRangeError,
    finite_number,
)
from lab.records import CHANNELS, ChannelMapping, ColumnMap
from lab.records import (
    _column as _records_column,  # the records reader's column checks ...
)
from lab.records import (
    _read_table as _records_read_table,  # ... and its CSV/Parquet reader ([source] options)
)
from lab.units import G0_M_S2, UNIT_DIMENSIONS

__all__ = [
    "RHO0_KG_M3", "POINT_COLUMNS", "REQUIRED_COLUMNS", "CG_H_PLAUSIBLE", "isa_pressure_Pa", "eas_from_cas_m_s",
    "StaticGeometry", "LoadingSheet", "read_loading", "read_points",
    "prepare_points", "require_columns", "dynamic_pressure_Pa", "point_column_map", "check_angles_in_radians",
]

#: Sea-level ISA density rho_0 [kg/m^3], the reference of equivalent airspeed (V_E = V sqrt(rho/rho_0)).
RHO0_KG_M3 = 1.225

#: The canonical point-table columns: name -> (SI unit, description). ``<name>_std`` of any numeric
#: one is its within-point standard deviation from the averaging (same unit).
POINT_COLUMNS: dict[str, tuple[str, str]] = {
    "series": ("text", "label of a cg configuration (default: 'h=' + cg_h rounded to 3 decimals)"),
    "cg_h": ("1", "cg position h as a fraction of the mean aerodynamic chord from its leading edge"),
    "weight_N": ("N", "aircraft weight m g0 (or give mass_kg, or fuel_used_kg with a loading sheet)"),
    "mass_kg": ("kg", "aircraft mass; weight_N = mass_kg * g0 when weight_N is absent"),
    "fuel_used_kg": ("kg", "fuel used since the loading sheet's state; with a LoadingSheet gives mass and cg_h"),
    "rho_kg_m3": ("kg/m3", "air density (with V_tas_m_s)"),
    "V_tas_m_s": ("m/s", "true airspeed (with rho_kg_m3)"),
    "V_eas_m_s": ("m/s", "equivalent airspeed (alternative to rho and V_tas: 1/2 rho V^2 = 1/2 rho_0 V_E^2)"),
    "V_cas_m_s": ("m/s", "calibrated airspeed (indicated, position error corrected); with h_m as the pressure "
                         "altitude gives V_eas_m_s (ISA compressibility)"),
    "nz": ("g", "normal load factor, positive up (default 1: straight level flight)"),
    "elevator_rad": ("rad", "elevator angle to trim eta, positive trailing edge down"),
    "stick_force_N": ("N", "elevator stick force F_eta (3.32), positive pull"),
    "tab_rad": ("rad", "elevator trim-tab angle beta_eta, positive trailing edge down"),
    "tab_variant": ("bool", "True for points re-trimmed with the tab to zero stick force (tab-angle-to-trim test)"),
    "throttle": ("1", "throttle lever position, 0 idle .. 1 full (held within a series)"),
    "q_rad_s": ("rad/s", "pitch rate (manoeuvre tables: gives k = (V/g) dq/dn, the pitch rate per g; optional)"),
    "h_m": ("m", "pressure altitude (used only to make V_eas_m_s from V_cas_m_s)"),
    "alpha_rad": ("rad", "angle of attack (manoeuvre tables: gives n/alpha for the MIL-F-8785C stick-force rating; "
                         "optional)"),
    "load_factor_target": ("g", "the load factor a point was flown at, as the pilot set it (manoeuvre tables: the "
                                "instrument of n/alpha, which gusts in nz do not move; optional)"),
}

#: The cg positions [fraction of c̄] a point table may hold: a cg from 50 % of the chord ahead of the
#: leading edge to 150 % behind it. Beyond it the column is in another unit (% MAC read as a
#: fraction reads 25 for 0.25) or another reference (an arm from a datum).
CG_H_PLAUSIBLE = (-0.5, 1.5)

#: ISA sea level: pressure [Pa] and speed of sound [m/s] (for V_E from V_C).
_P0_PA, _A0_M_S = 101325.0, 340.294


def isa_pressure_Pa(h_m) -> np.ndarray:
    """ISA static pressure [Pa] at pressure altitude ``h_m`` [m] (troposphere, and the isothermal
    layer to 20 km)."""
    h = np.asarray(h_m, dtype=float)
    trop = _P0_PA * (1.0 - 2.25577e-5 * np.minimum(h, 11000.0)) ** 5.25588
    return np.where(h <= 11000.0, trop, 22632.06 * np.exp(-(h - 11000.0) / 6341.62))


def eas_from_cas_m_s(V_cas_m_s, h_m) -> np.ndarray:
    """Equivalent airspeed [m/s] from calibrated airspeed [m/s] at pressure altitude ``h_m`` [m]
    (subsonic, ISA): the impact pressure q_c = p0 ((1 + 0.2 (V_C/a0)²)^3.5 − 1), the Mach number
    from q_c/p, and V_E = a0 M √(p/p0). At 160 KCAS and 10 000 ft V_E is 0.4 % below V_C."""
    vc = np.asarray(V_cas_m_s, dtype=float)
    p = isa_pressure_Pa(h_m)
    qc = _P0_PA * ((1.0 + 0.2 * (vc / _A0_M_S) ** 2) ** 3.5 - 1.0)
    mach = np.sqrt(5.0 * ((qc / p + 1.0) ** (2.0 / 7.0) - 1.0))
    return _A0_M_S * mach * np.sqrt(p / _P0_PA)

#: Columns every point table needs (plus a speed: rho_kg_m3 and V_tas_m_s, or V_eas_m_s).
REQUIRED_COLUMNS: tuple[str, ...] = ("cg_h", "weight_N", "elevator_rad")

#: Point-table columns that are not in the records glossary, and the glossary channel whose unit
#: checks and conversion they share when read through a column map.
_EXTRA_AS_CHANNEL = {"fuel_used_kg": "mass_kg", "load_factor_target": "nz"}


# ------------------------------------------------------------------------------------------------
# geometry and loading

def _load_toml(path: str | os.PathLike, what: str) -> tuple[dict, Path]:
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh), p
    except FileNotFoundError:
        raise ModelFileError(f"no {what} file at {p}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(f"{what} file {p} is not valid TOML: {exc}") from None


def _positive(value, name: str, where: str) -> float:
    return finite_number(value, name, ModelFileError, where, positive=True,
                         positive_text="a finite positive number")


@dataclass(frozen=True)
class StaticGeometry:
    """Reference geometry for reducing static tests [SI].

    Parameters
    ----------
    S_m2 : float
        Wing reference area S [m^2].
    cbar_m : float
        Mean aerodynamic chord c̄ [m] (the chord ``cg_h`` is a fraction of).
    S_e_m2 : float, optional
        Elevator area aft of the hinge line S_η [m^2] (controls-free reduction only).
    cbar_e_m : float, optional
        Elevator mean chord aft of the hinge line c̄_η [m] (controls-free reduction only).
    gearing_rad_m : float, optional
        Elevator gearing g_η = dη/ds [rad/m] (controls-free reduction only), so that the stick
        force is F_η = g_η H (Cook eq 3.32).
    name : str, optional
        The aircraft.
    h_reference : str, optional
        How h is measured (e.g. ``"h = (x_cg - x_LEMAC) / cbar"``), carried for reports.

    Raises
    ------
    lab.errors.ModelFileError
        For a value that is not a finite positive number.
    """

    S_m2: float
    cbar_m: float
    S_e_m2: float | None = None
    cbar_e_m: float | None = None
    gearing_rad_m: float | None = None
    name: str | None = None
    h_reference: str | None = None

    _REQUIRED = ("S_m2", "cbar_m")
    _FREE = ("S_e_m2", "cbar_e_m", "gearing_rad_m")

    def __post_init__(self):
        for k in self._REQUIRED:
            object.__setattr__(self, k, _positive(getattr(self, k), k, " in StaticGeometry"))
        for k in self._FREE:
            if getattr(self, k) is not None:
                object.__setattr__(self, k, _positive(getattr(self, k), k, " in StaticGeometry"))

    @property
    def has_elevator(self) -> bool:
        """Whether the elevator geometry for the controls-free reduction is given."""
        return all(getattr(self, k) is not None for k in self._FREE)

    def require_elevator(self) -> None:
        """Check that the controls-free geometry is given.

        Raises
        ------
        lab.errors.InsufficientDataError
            Naming the missing keys.
        """
        missing = [k for k in self._FREE if getattr(self, k) is None]
        if missing:
            raise InsufficientDataError(
                f"the controls-free reduction (C_H = F / (g_eta 1/2 rho V^2 S_e cbar_e), Cook eq 3.32) needs the "
                f"elevator geometry {', '.join(self._FREE)}; the geometry{' of ' + self.name if self.name else ''} "
                f"lacks {', '.join(missing)}. Add them to the geometry TOML (see docs/static-data-format.md)")

    @classmethod
    def from_dict(cls, data: Mapping, origin: str | None = None) -> StaticGeometry:
        """Geometry from a dict with the TOML layout (top-level keys, or a ``[geometry]`` table).

        Raises
        ------
        lab.errors.ModelFileError
            For a missing required key (listing what is needed), an unknown key, or a bad value.
        """
        where = f" in {origin}" if origin else ""
        if not isinstance(data, Mapping):
            raise ModelFileError(f"a geometry is a table of keys, got {type(data).__name__}{where}")
        d = dict(data.get("geometry", data))
        d.pop("source", None)                                  # provenance note, free text
        valid = [f.name for f in fields(cls)]
        unknown = [k for k in d if k not in valid]
        if unknown:
            raise ModelFileError(f"unknown geometry key(s) {', '.join(map(repr, unknown))}{where}; valid keys: "
                                 f"{', '.join(valid)}, source (values SI, units in the key names)")
        missing = [k for k in cls._REQUIRED if k not in d]
        if missing:
            raise ModelFileError(
                f"the geometry{where} lacks {', '.join(missing)}; needed: S_m2 (wing area [m^2]) and cbar_m (mean "
                "aerodynamic chord [m]), and for the controls-free test S_e_m2, cbar_e_m (elevator area and mean "
                "chord aft of the hinge [m^2, m]) and gearing_rad_m (g_eta = d eta / d s [rad/m])")
        return cls(**d)

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> StaticGeometry:
        """Read a geometry TOML file (``docs/static-data-format.md``)::

            [geometry]
            name = "Jetstream 31"
            S_m2 = 25.08
            cbar_m = 1.66
            S_e_m2 = 1.40
            cbar_e_m = 0.34
            gearing_rad_m = 2.40

        Raises
        ------
        lab.errors.ModelFileError
            For a missing or malformed file, a missing key (listing what is needed) or a bad value.
        """
        data, p = _load_toml(path, "geometry")
        return cls.from_dict(data, origin=str(p))

    def to_dict(self) -> dict:
        """The geometry as a dict (the TOML keys)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class LoadingSheet:
    """A simple loading sheet: mass and cg of each point from the fuel used.

    ``mass_kg = zero_fuel_mass_kg + fuel_initial_kg - fuel_used_kg`` and the cg is the
    mass-weighted mean of the zero-fuel cg and the fuel's cg (one tank arm, as a fraction of c̄)::

        cg_h = (zero_fuel_mass_kg * zero_fuel_cg_h + fuel_kg * fuel_cg_h) / mass_kg

    Parameters
    ----------
    zero_fuel_mass_kg : float
        Mass without fuel (crew, ballast, instrumentation included) [kg].
    zero_fuel_cg_h : float
        cg of the zero-fuel mass as a fraction of c̄ [-].
    fuel_initial_kg : float
        Fuel on board when ``fuel_used_kg`` was zero [kg].
    fuel_cg_h : float
        cg of the fuel as a fraction of c̄ [-].
    name : str, optional
        A label (the flight, the configuration).
    """

    zero_fuel_mass_kg: float
    zero_fuel_cg_h: float
    fuel_initial_kg: float
    fuel_cg_h: float
    name: str | None = None

    def __post_init__(self):
        where = " in LoadingSheet"
        object.__setattr__(self, "zero_fuel_mass_kg", _positive(self.zero_fuel_mass_kg, "zero_fuel_mass_kg", where))
        for k in ("zero_fuel_cg_h", "fuel_cg_h", "fuel_initial_kg"):
            object.__setattr__(self, k, finite_number(getattr(self, k), k, ModelFileError, where))
        if self.fuel_initial_kg < 0:
            raise ModelFileError(f"fuel_initial_kg must be >= 0, got {self.fuel_initial_kg}{where}")

    def mass_and_cg(self, fuel_used_kg) -> tuple[np.ndarray, np.ndarray]:
        """Mass [kg] and cg h [-] after ``fuel_used_kg`` [kg] (array-like).

        Raises
        ------
        lab.errors.WeightOutOfRangeError
            For fuel used that is negative or more than the fuel loaded.
        """
        used = np.asarray(fuel_used_kg, dtype=float)
        bad = ~np.isfinite(used) | (used < 0) | (used > self.fuel_initial_kg)
        if bad.any():
            i = int(np.flatnonzero(bad.ravel())[0])
            raise WeightOutOfRangeError(
                f"fuel_used_kg = {float(used.ravel()[i])!r} at point {i + 1} (1 = the table's first) is outside 0 .. {self.fuel_initial_kg:g} kg (the "
                f"fuel loaded on the loading sheet{' ' + self.name if self.name else ''}); check the fuel column and its unit")
        fuel = self.fuel_initial_kg - used
        mass = self.zero_fuel_mass_kg + fuel
        cg = (self.zero_fuel_mass_kg * self.zero_fuel_cg_h + fuel * self.fuel_cg_h) / mass
        return mass, cg

    @classmethod
    def from_dict(cls, data: Mapping, origin: str | None = None) -> LoadingSheet:
        """A loading sheet from a dict (top-level keys, or a ``[loading]`` table).

        Raises
        ------
        lab.errors.ModelFileError
            For a missing or unknown key, or a bad value.
        """
        where = f" in {origin}" if origin else ""
        d = dict(data.get("loading", data))
        d.pop("source", None)
        valid = [f.name for f in fields(cls)]
        unknown = [k for k in d if k not in valid]
        if unknown:
            per = ("; [loading.series.NAME] tables (a sheet per series) are read by read_loading (flightlab static "
                   "--loading reads both)" if "series" in unknown else "")
            raise ModelFileError(f"unknown loading-sheet key(s) {', '.join(map(repr, unknown))}{where}; valid: "
                                 f"{', '.join(valid)}{per}")
        missing = [k for k in valid if k != "name" and k not in d]
        if missing:
            raise ModelFileError(f"the loading sheet{where} lacks {', '.join(missing)}; needed: zero_fuel_mass_kg [kg], "
                                 "zero_fuel_cg_h [-], fuel_initial_kg [kg], fuel_cg_h [-]")
        return cls(**d)

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> LoadingSheet:
        """Read a loading sheet from TOML (a ``[loading]`` table or top-level keys).

        Raises
        ------
        lab.errors.ModelFileError
            As :meth:`from_dict`, or for a missing or malformed file.
        """
        data, p = _load_toml(path, "loading-sheet")
        return cls.from_dict(data, origin=str(p))


def read_loading(path: str | os.PathLike) -> LoadingSheet | dict[str, LoadingSheet]:
    """A loading sheet, or one per series, from TOML.

    A test flown at several cg positions loads each with its own ballast: ``[loading]`` holds what
    the series share and ``[loading.series.<name>]`` what each changes (its ``zero_fuel_cg_h``,
    say), one table per series of the point table's ``series`` column::

        [loading]
        zero_fuel_mass_kg = 5800.0
        fuel_initial_kg = 700.0
        fuel_cg_h = 0.30
        [loading.series.FWD]
        zero_fuel_cg_h = 0.20
        [loading.series.AFT]
        zero_fuel_cg_h = 0.34

    Without ``series`` tables: one :class:`LoadingSheet` for every point.
    """
    data, p = _load_toml(path, "loading-sheet")
    d = dict(data.get("loading", data))
    per = d.pop("series", None)
    if per is None:
        return LoadingSheet.from_dict(data, origin=str(p))
    if not isinstance(per, Mapping) or not per or not all(isinstance(v, Mapping) for v in per.values()):
        raise ModelFileError(f"[loading.series] in {p} holds one table per series ([loading.series.FWD] ...)")
    return {str(name): LoadingSheet.from_dict({**d, "name": str(name), **dict(v)}, origin=f"{p} [loading.series.{name}]")
            for name, v in per.items()}


# ------------------------------------------------------------------------------------------------
# checks and defaults

def require_columns(points: pd.DataFrame, columns: Iterable[str], what: str = "the reduction") -> None:
    """Check that ``points`` has every one of ``columns``.

    Raises
    ------
    lab.errors.MissingChannelsError
        Naming the missing columns and the ones present.
    """
    missing = [c for c in columns if c not in points.columns]
    if missing:
        raise MissingChannelsError(
            f"{what} needs point-table column(s) {', '.join(missing)}; the table has: "
            f"{', '.join(map(str, points.columns)) or 'none'}. See docs/static-data-format.md for the canonical columns "
            "(map foreign names with a column map)", missing=missing)


def _has_values(points: pd.DataFrame, column: str) -> bool:
    return column in points.columns and bool(points[column].notna().any())


def _speed_source(points: pd.DataFrame) -> str:
    """``"tas"`` (rho and V_tas) or ``"eas"`` (V_eas); raise if neither is there."""
    if _has_values(points, "rho_kg_m3") and _has_values(points, "V_tas_m_s"):
        return "tas"
    if _has_values(points, "V_eas_m_s"):
        return "eas"
    missing = [c for c in ("rho_kg_m3", "V_tas_m_s") if not _has_values(points, c)]
    cas = (" (V_cas_m_s gives it with h_m, the pressure altitude)" if _has_values(points, "V_cas_m_s") else "")
    raise MissingChannelsError(
        f"the point table needs a speed: rho_kg_m3 with V_tas_m_s, or V_eas_m_s, or V_cas_m_s with h_m (pressure "
        f"altitude); it lacks {', '.join(missing)} and V_eas_m_s{cas}. It has: "
        f"{', '.join(map(str, points.columns)) or 'none'}",
        missing=[*missing, "V_eas_m_s"])


def dynamic_pressure_Pa(points: pd.DataFrame) -> np.ndarray:
    """Dynamic pressure ½ρV² of each point [Pa].

    From ``rho_kg_m3`` and ``V_tas_m_s`` where both are given, else ½ρ₀V_E² from ``V_eas_m_s``
    with ρ₀ = :data:`RHO0_KG_M3` (the two are the same quantity).

    Raises
    ------
    lab.errors.MissingChannelsError
        If the table has neither.
    """
    if _speed_source(points) == "tas":
        return 0.5 * points["rho_kg_m3"].to_numpy(float) * points["V_tas_m_s"].to_numpy(float) ** 2
    return 0.5 * RHO0_KG_M3 * points["V_eas_m_s"].to_numpy(float) ** 2


def _series_labels(cg_h: pd.Series) -> pd.Series:
    return cg_h.map(lambda h: f"h={h:.3f}")


#: The cg spread [fraction of c̄] one series (one loading, its fuel burning) may hold.
SERIES_CG_SPREAD_MAX = 0.05
#: A stabilised or manoeuvre point's normal load factor [g] beyond which the column is not in g.
NZ_PLAUSIBLE_G = (-3.0, 10.0)
#: ... and past which a table's least loaded point is not near level flight (1 g).
NZ_LOWEST_POINT_MAX_G = 3.5
#: Surface deflections [rad] no control reaches (46 deg): a column past it is in degrees.
SURFACE_PLAUSIBLE_RAD = 0.8


def _check_plausible_units(pts: pd.DataFrame, stabilised: bool = True) -> None:
    """One :class:`~lab.errors.RecordError` for a load factor or surface column whose values are
    not in the lab's units (in review a table's nz in m/s² mapped as g gave per-g gradients ten
    times too small with exit 0, and an elevator in degrees mapped as radians a table of 'rad'
    slopes 57 times too large)."""
    if "nz" in pts.columns:
        nz = pts["nz"].to_numpy(float)
        nz = nz[np.isfinite(nz)]
        if nz.size and (nz.max() > NZ_PLAUSIBLE_G[1] or nz.min() > NZ_LOWEST_POINT_MAX_G):
            lo, hi = float(nz.min()), float(nz.max())
            guess = ""
            if 0.75 * G0_M_S2 <= np.median(np.abs(nz)) <= 3.0 * G0_M_S2:
                guess = (f" {lo:.4g}-{hi:.4g} divided by g0 is {lo / G0_M_S2:.3g}-{hi / G0_M_S2:.3g} g: it looks like "
                         "m/s², so give the column unit = \"m/s2\" in the column map")
            raise RecordError(f"the load factor nz reads {lo:.4g} to {hi:.4g} g: no test point is flown past "
                              f"{NZ_PLAUSIBLE_G[1]:g} g, and a table whose least loaded point is above "
                              f"{NZ_LOWEST_POINT_MAX_G:g} g has no point near level flight (1 g);"
                              + (guess or " check the column's unit and scale"))
        if nz.size and (nz.min() < NZ_PLAUSIBLE_G[0] or (stabilised and np.median(nz) < 0) or np.all(nz < 0)):
            # a stabilised table's points are level (about +1 g); a manoeuvre table's may push over
            # below 0 g, but not all of them (review: push-overs had been refused as 'outside')
            raise RecordError(f"the load factor nz reads {float(nz.min()):.4g} to {float(nz.max()):.4g} g "
                              f"(median {float(np.median(nz)):+.3g}): "
                              + ("every point negative" if np.all(nz < 0) else
                                 (f"below {NZ_PLAUSIBLE_G[0]:g} g" if nz.min() < NZ_PLAUSIBLE_G[0] else
                                  "a stabilised table's points negative"))
                              + ", where the lab's nz is positive up, +1 in level flight: the axis looks flipped "
                              "(scale = -1 in the column map)")
    surface = (f"past the {SURFACE_PLAUSIBLE_RAD:g} rad ({math.degrees(SURFACE_PLAUSIBLE_RAD):.0f} deg) no control "
               "surface deflects")
    # an incidence past 0.8 rad (46 deg) is no stabilised or manoeuvre point either (review: α in degrees
    # mapped as radians gave n/α 0.148 g/rad and moved the MIL-F-8785C cg limits without a word)
    check_angles_in_radians(pts, {"elevator_rad": surface, "tab_rad": surface,
                                  "alpha_rad": f"no test point is flown past {SURFACE_PLAUSIBLE_RAD:g} rad of incidence"})


def check_angles_in_radians(pts: pd.DataFrame, reasons: Mapping[str, str]) -> None:
    """One :class:`~lab.errors.RecordError` for the first angle column of ``reasons`` (column -> why no
    point reaches it) whose largest value passes :data:`SURFACE_PLAUSIBLE_RAD`: degrees read as
    radians. Columns the table lacks are skipped; cells that are not numbers are ignored."""
    for col, why in reasons.items():
        if col not in pts.columns:
            continue
        x = np.abs(pd.to_numeric(pts[col], errors="coerce").to_numpy(float))
        x = x[np.isfinite(x)]
        if x.size and x.max() > SURFACE_PLAUSIBLE_RAD:
            raise RecordError(f"{col} reaches {x.max():.4g} rad ({math.degrees(x.max()):.0f} deg), {why}: the column "
                              "looks like degrees read as radians; give its unit = \"deg\" in the column map")


def prepare_points(points: pd.DataFrame, loading: LoadingSheet | None = None, *,
                   blank_nz_is_level: bool = True) -> pd.DataFrame:
    """Check a point table and fill in its defaults; return a new, canonical table.

    ``blank_nz_is_level``: a missing or blank ``nz`` is a level point, 1 g (the static tables'
    default); ``False`` leaves blanks as NaN (a manoeuvre table, where a blank is a lost reading).

    * ``weight_N`` from ``mass_kg`` (× g0) if absent; ``cg_h`` and ``weight_N`` from
      ``fuel_used_kg`` through ``loading`` if given;
    * ``nz`` = 1 where absent (straight and level points);
    * ``series`` from ``cg_h`` rounded to 3 decimals where absent (``"h=0.250"``): give it
      explicitly if the cg drifts within a configuration (fuel burn);
    * ``tab_variant`` = False where absent;
    * numeric columns as float64. Other columns are kept as they are.

    Parameters
    ----------
    points : pandas.DataFrame
        One row per stabilised point, canonical columns (:data:`POINT_COLUMNS`).
    loading : LoadingSheet, optional
        Gives ``mass_kg``, ``weight_N`` and ``cg_h`` from ``fuel_used_kg``.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    lab.errors.MissingChannelsError
        For a missing required column or speed (naming the missing and the present columns).
    lab.errors.ColumnMapError
        For a loading sheet given with a table that already has ``cg_h`` or ``weight_N`` (give one
        or the other), or a non-numeric column.
    lab.errors.InsufficientDataError
        For an empty table, or a required value that is missing (NaN) or not physical.
    """
    if not isinstance(points, pd.DataFrame):
        raise ColumnMapError(f"a point table is a pandas DataFrame, got {type(points).__name__}")
    pts = points.copy().reset_index(drop=True)
    if len(pts) == 0:
        raise InsufficientDataError("the point table is empty: no stabilised test points to reduce")
    for col in pts.columns:
        name = str(col)
        base = name.removesuffix("_std")
        if ((base in POINT_COLUMNS or base in CHANNELS) and base not in ("series", "tab_variant")
                and pts[col].dtype != np.float64):
            try:
                pts[col] = pd.to_numeric(pts[col]).astype("float64")
            except (TypeError, ValueError):
                raise ColumnMapError(f"point-table column {name} is not numeric (dtype {pts[col].dtype})") from None
    if loading is not None:
        present = [c for c in ("cg_h", "weight_N", "mass_kg") if c in pts.columns]
        if present:
            raise ColumnMapError(f"a loading sheet was given but the table already has {', '.join(present)}: give either "
                                 "fuel_used_kg with a loading sheet, or cg_h and weight_N, not both")
        require_columns(pts, ["fuel_used_kg"], "a loading sheet")
        if isinstance(loading, Mapping):          # one sheet per series
            if "series" not in pts.columns:
                raise MissingChannelsError("a loading sheet per series needs the point table's series column (map it: "
                                           "series = { column = ... })", missing=["series"])
            labels = pts["series"].astype(str).str.strip()
            lacking = sorted(set(labels) - set(loading))
            if lacking:
                raise ColumnMapError(f"the loading sheet has no [loading.series.<name>] for series {', '.join(lacking)}; "
                                     f"it has {', '.join(loading)}")
            mass, cg = np.empty(len(pts)), np.empty(len(pts))
            for name, sheet in loading.items():
                on = (labels == name).to_numpy()
                if on.any():
                    mass[on], cg[on] = sheet.mass_and_cg(pts.loc[on, "fuel_used_kg"].to_numpy(float))
        else:
            mass, cg = loading.mass_and_cg(pts["fuel_used_kg"].to_numpy(float))
        pts["mass_kg"], pts["cg_h"] = mass, cg
    if "weight_N" not in pts.columns and "mass_kg" in pts.columns:
        pts["weight_N"] = pts["mass_kg"] * G0_M_S2
    hint = ""
    if "fuel_used_kg" in pts.columns and "cg_h" not in pts.columns:
        hint = (" (the table has fuel_used_kg: give its loading sheet, --loading SHEET.toml or loading=, to derive "
                "cg_h and weight_N)")
    try:
        require_columns(pts, REQUIRED_COLUMNS, "a static-stability reduction")
    except MissingChannelsError as exc:
        raise MissingChannelsError(str(exc) + hint, missing=exc.missing) from None
    if (not _has_values(pts, "V_eas_m_s") and not (_has_values(pts, "rho_kg_m3") and _has_values(pts, "V_tas_m_s"))
            and _has_values(pts, "V_cas_m_s") and _has_values(pts, "h_m")):
        pts["V_eas_m_s"] = eas_from_cas_m_s(pts["V_cas_m_s"].to_numpy(float), pts["h_m"].to_numpy(float))
    _speed_source(pts)
    for col in ("V_eas_m_s", "V_tas_m_s", "rho_kg_m3"):
        if col in pts.columns:
            v = pts[col].to_numpy(float)
            bad = np.isfinite(v) & (v <= 0)
            if bad.any():
                rows = [int(i) + 1 for i in np.flatnonzero(bad)[:10]]
                raise InsufficientDataError(f"{col} is zero or negative at point(s) {rows} (1 = the table's first; "
                                            f"the first {v[bad][0]:g}): a "
                                            "stabilised point has a positive airspeed and density; check the column")
    if "nz" not in pts.columns:
        if blank_nz_is_level:
            pts["nz"] = 1.0
    elif blank_nz_is_level:
        pts["nz"] = pts["nz"].fillna(1.0)
    _check_plausible_units(pts, stabilised=blank_nz_is_level)
    for col in ("cg_h", "weight_N"):
        bad = ~np.isfinite(pts[col].to_numpy(float))
        if bad.any():
            raise InsufficientDataError(f"{col} is missing (NaN) at point(s) {[int(i) + 1 for i in np.flatnonzero(bad)[:10]]} "
                                        "(1 = the table's first): "
                                        "every point needs its cg and weight")
    h = pts["cg_h"].to_numpy(float)
    out = (h < CG_H_PLAUSIBLE[0]) | (h > CG_H_PLAUSIBLE[1])
    if out.any():
        i = int(np.flatnonzero(out)[0])
        # every point out of the fraction's range and in the percentage's: % MAC read as a fraction (a
        # few outliers among plausible fractions are not a unit: in review a 340 % point among 20 %
        # and 27 % ones, the column already in %, was told to give unit = "%")
        pct = bool(out.all() and np.all((h >= 100 * CG_H_PLAUSIBLE[0]) & (h <= 100 * CG_H_PLAUSIBLE[1])))
        raise CgOutOfRangeError(
            f"cg_h = {h[i]:g} at point {i + 1} (1 = the table's first) is not a cg position as a fraction of the mean chord (a point table's are "
            f"{CG_H_PLAUSIBLE[0]:g} .. {CG_H_PLAUSIBLE[1]:g}: 0.25 is a quarter chord aft of its leading edge)"
            + ("; it looks like % MAC: give the column unit = \"%\" in the column map" if pct else
               "; check the column's unit and reference (an arm from a datum needs the MAC's leading edge and chord: "
               "scale and offset in the column map)"))
    if len(h) > 1 and np.ptp(h) > 0 and np.ptp(h) < 0.005 and np.all(np.abs(h) < 0.015):
        # every cg within 0.5 % of the chord, and all at the leading edge: a fraction read as % (review: cgs
        # of 0.20-0.34 with unit = "%" reduced to h_n = 0.0037 with exit 0); no test brackets its cgs so tightly
        raise CgOutOfRangeError(
            f"the cg positions span {np.ptp(h):.4f} c̄ ({h.min():.4f} .. {h.max():.4f}), all within 1.5 % of the "
            "chord of its leading edge: no static test brackets its cgs that tightly. It looks like a fraction read "
            "as % MAC: drop unit = \"%\" from the cg column in the column map (or give the column in % MAC)")
    if (pts["weight_N"] <= 0).any():
        raise InsufficientDataError(f"weight_N must be positive; got {pts['weight_N'].min():g} N")
    if "series" not in pts.columns:
        pts["series"] = _series_labels(pts["cg_h"])
    else:
        missing = pts["series"].isna() | pts["series"].astype(str).str.strip().isin(["", "nan", "None"])
        if missing.any() and not missing.all():
            # a blank label among named series is a slip of the table, not a series of its own (review: it made
            # an 'h=0.200' series of one point, then refused that as too few points)
            rows = [int(i) + 1 for i in np.flatnonzero(missing.to_numpy())[:10]]
            raise InsufficientDataError(f"point(s) {rows} (1 = the table's first) have no series label while the "
                                        "others have one: label them, or leave the series column out (the series are "
                                        "then made from cg_h)")
        pts["series"] = pts["series"].astype(object)
        pts.loc[missing, "series"] = _series_labels(pts.loc[missing, "cg_h"])
        pts["series"] = pts["series"].astype(str)
        for lab, g in pts.groupby("series", sort=False):
            hs = g["cg_h"].to_numpy(float)
            if np.ptp(hs) > SERIES_CG_SPREAD_MAX:
                # (review: a label that held the 0.20 and the 0.34 points was reported as one cg of
                # 0.27 and "the table has 2 cg positions")
                found = sorted(set(np.round(hs, 3)))
                raise InsufficientDataError(
                    f"series {lab!r} holds points at cg {', '.join(f'{h:.3f}' for h in found[:6])}"
                    f"{', ...' if len(found) > 6 else ''} (a spread of {np.ptp(hs):.3f} c̄, past the "
                    f"{SERIES_CG_SPREAD_MAX:g} a loading's fuel burn moves it): a series is one loading, so label "
                    "each loading's points as their own series, or leave the series column out (it is then made "
                    "from cg_h)")
    if "tab_variant" not in pts.columns:
        pts["tab_variant"] = False
    else:
        tv = pts["tab_variant"]
        if tv.dtype == object or pd.api.types.is_string_dtype(tv):    # "True"/"False", "yes"/"no" text from a CSV
            tv = tv.map(lambda v: str(v).strip().lower() in ("true", "t", "1", "yes", "y", "1.0") if pd.notna(v) else False)
        pts["tab_variant"] = tv.fillna(False).astype(bool)
    return pts


# ------------------------------------------------------------------------------------------------
# reading

@dataclass(frozen=True)
class _PointMap:
    """A column map for point tables: glossary channels, point-only columns, the reader's options."""

    channels: dict[str, ChannelMapping]      # canonical point column -> mapping (unit checks via its glossary twin)
    std: dict[str, ChannelMapping]           # "<column>_std" -> mapping of <column> (factor and scale; no offset)
    series_column: str | None
    cmap: ColumnMap                          # the lab.records map (its [source] options, origin, meta)
    tab_variant_column: str | None = None    # a true/false column: the tab-angle-to-trim test's points


def point_column_map(column_map) -> _PointMap:
    """Parse a column map for a point table (the ``lab.records`` TOML format without a time base).

    ``[channels]`` may hold glossary channels (``V_tas_m_s = { column = "KTAS", unit = "kt" }``),
    and the point-table columns ``series = { column = "Config" }`` (text, no unit),
    ``fuel_used_kg = { column = "FU", unit = "lb" }`` and ``<column>_std`` for the within-point
    standard deviation of a mapped column (its unit and ``scale``, never its ``offset``). A
    ``[time]`` table, if there, is ignored: point tables have no time base.

    Parameters
    ----------
    column_map : lab.records.ColumnMap, dict or path to a TOML file

    Raises
    ------
    lab.errors.ColumnMapError
        For anything :class:`lab.records.ColumnMap` refuses (unknown channel or unit, a unit of the
        wrong kind, unknown keys), a ``*_std`` of an unmapped column, or an empty map.
    """
    if isinstance(column_map, ColumnMap):
        return _PointMap(dict(column_map.channels), {}, None, column_map)
    if isinstance(column_map, (str, os.PathLike)):
        p = Path(column_map)
        try:
            with open(p, "rb") as fh:
                data = tomllib.load(fh)
        except FileNotFoundError:
            raise ColumnMapError(f"no column map at {p}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ColumnMapError(f"column map {p} is not valid TOML: {exc}") from None
        origin = str(p)
    elif isinstance(column_map, Mapping):
        data, origin = column_map, None
    else:
        raise ColumnMapError(f"a column map is a ColumnMap, a dict or a TOML path, got {type(column_map).__name__}")
    where = f" in {origin}" if origin else ""
    channels = data.get("channels", {})
    if not isinstance(channels, Mapping):
        raise ColumnMapError(f"[channels] must be a table{where}")
    base = {k: v for k, v in data.items() if k not in ("time", "channels")}
    glossary, extras, stds, series_column, tab_column, time_maps = {}, {}, {}, None, None, {}
    for name, spec in channels.items():
        if name in ("series", "tab_variant"):
            # text columns, no unit: a cg configuration's label, and a point's tab-test flag (review: the
            # documented tab_variant column could not be mapped, "unknown canonical channel")
            spec = {"column": spec} if isinstance(spec, str) else spec
            if not isinstance(spec, Mapping) or set(spec) - {"column"} or "column" not in spec:
                what = "a text label" if name == "series" else "a true/false flag"
                raise ColumnMapError(f"[channels] {name} is {what}: {name} = {{ column = \"...\" }} (no unit){where}")
            if name == "series":
                series_column = str(spec["column"]).strip()
            else:
                tab_column = str(spec["column"]).strip()
        elif name == "windup_time_s":
            # a point's time into its wind-up turn, the instrument of its window (lab.static.reduction.
            # INSTRUMENT_COLUMN); a time unit, no glossary twin (review: refused as an unknown channel)
            spec = {"column": spec} if isinstance(spec, str) else dict(spec)
            if "column" not in spec or set(spec) - {"column", "unit", "scale", "offset"}:
                raise ColumnMapError(f"[channels] windup_time_s = {{ column = \"...\", unit = \"s\" }} (a time unit; "
                                     f"scale and offset optional){where}")
            unit = str(spec.get("unit", "s"))
            if UNIT_DIMENSIONS.get(unit) != "time":
                raise ColumnMapError(f"[channels] windup_time_s: {unit!r} is not a time unit (s, ms, min){where}")
            time_maps[name] = ChannelMapping("t_s", str(spec["column"]).strip(), unit,
                                             float(spec.get("scale", 1.0)), float(spec.get("offset", 0.0)))
        elif name.endswith("_std"):
            stds[name] = spec
        elif name in _EXTRA_AS_CHANNEL:
            extras[name] = spec
        else:
            glossary[name] = spec
    # the lab.records parser checks channel names, units and their kinds, keys, scale and offset
    dummy_time = {"sample_rate_hz": 1.0}
    if not glossary and not extras:
        raise ColumnMapError(f"the column map maps no point-table columns{where}: add a [channels] table, e.g. "
                             'V_tas_m_s = { column = "KTAS", unit = "kt" }')
    cmap = ColumnMap.from_dict({**base, "time": dummy_time, "channels": glossary or
                                {_EXTRA_AS_CHANNEL[next(iter(extras))]: next(iter(extras.values()))}}, origin=origin)
    mapped: dict[str, ChannelMapping] = dict(cmap.channels) if glossary else {}
    mapped.update(time_maps)
    for name, spec in extras.items():
        twin = _EXTRA_AS_CHANNEL[name]
        m = ColumnMap.from_dict({"time": dummy_time, "channels": {twin: spec}}, origin=origin).channels[twin]
        mapped[name] = m
    std_maps: dict[str, ChannelMapping] = {}
    for name, spec in stds.items():
        of = name[:-4]
        if of not in mapped:
            raise ColumnMapError(f"[channels] {name} is the standard deviation of {of}, which the map does not map{where}; "
                                 f"mapped: {', '.join(mapped)}")
        twin = _EXTRA_AS_CHANNEL.get(of, of)
        spec = {"column": spec} if isinstance(spec, str) else dict(spec)
        spec.setdefault("unit", mapped[of].unit)
        spec.setdefault("scale", mapped[of].scale)
        if "offset" in spec:
            raise ColumnMapError(f"[channels] {name}: a standard deviation takes no offset{where}")
        std_maps[name] = ColumnMap.from_dict({"time": dummy_time, "channels": {twin: spec}}, origin=origin).channels[twin]
    return _PointMap(mapped, std_maps, series_column, cmap, tab_column)


def read_points(path: str | os.PathLike, column_map=None, geometry: StaticGeometry | None = None,
                loading: LoadingSheet | None = None, *, blank_nz_is_level: bool = True) -> pd.DataFrame:
    """Read a table of stabilised test points (one row per point) into the canonical columns, SI.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV (or Parquet, by suffix or the map's ``[source] format``) file.
    column_map : lab.records.ColumnMap, dict or path to a TOML file, optional
        How the file's columns map onto the canonical ones, with their units (the ``lab.records``
        format, ``docs/column-map.md``; no ``[time]`` needed, see :func:`point_column_map`).
        Without one the file must use the canonical names and SI units; unmapped columns are kept
        unconverted only in that case.
    geometry : StaticGeometry, optional
        If given, ``CL`` (Cook eq 3.1, ``2 n W / (ρ V² S)``) and, where there is a stick force and
        the elevator geometry, ``hinge_moment_coeff`` (eq 3.32) are added.
    loading : LoadingSheet, optional
        Derive ``mass_kg``, ``weight_N`` and ``cg_h`` from ``fuel_used_kg``.

    Returns
    -------
    pandas.DataFrame
        The point table, as :func:`prepare_points` leaves it.

    Raises
    ------
    lab.errors.ColumnMapError
        For a malformed map, a missing file, a source column the file lacks (with the columns it
        has), or non-numeric data.
    lab.errors.MissingChannelsError
        For a required column (or a speed) that neither the file nor the map provides, naming the
        missing columns and the present ones.
    """
    frame = read_point_columns(path, column_map)
    points = prepare_points(frame, loading=loading, blank_nz_is_level=blank_nz_is_level)
    if geometry is not None:
        from lab.static.reduction import hinge_moment_coefficient, lift_coefficient

        points["CL"] = lift_coefficient(points, geometry)
        if _has_values(points, "stick_force_N") and geometry.has_elevator:
            points["hinge_moment_coeff"] = hinge_moment_coefficient(points, geometry)
    return points


#: Channels averaged as angles that wrap (their circular mean, and the spread about it).
_WRAPPING_CHANNELS = ("psi_rad",)


def point_means(rec, channels, sel=None) -> dict:
    """A stabilised point's averages from a flight record: per channel of ``channels`` the record
    holds, its mean and within-point standard deviation ``<name>_std`` (0 for one sample); the
    heading by its circular mean. ``sel`` selects the samples (a boolean mask; default all)."""
    row = {}
    for ch in channels:
        if ch not in rec.channels:
            continue
        x = np.asarray(rec[ch], float)
        if sel is not None:
            x = x[sel]
        if ch in _WRAPPING_CHANNELS:
            m = math.atan2(float(np.mean(np.sin(x))), float(np.mean(np.cos(x))))
            x, row[ch] = np.angle(np.exp(1j * (x - m))), m
        else:
            row[ch] = float(np.mean(x))
        row[f"{ch}_std"] = float(np.std(x, ddof=1)) if len(x) > 1 else 0.0
    return row


def read_point_columns(path: str | os.PathLike, column_map=None) -> pd.DataFrame:
    """A table of points in the canonical column names and SI, as the file and ``column_map`` give
    them, before any test's checks (:func:`read_points` adds the static test's; the sideslip test,
    :mod:`lab.static.sideslip`, reads its own columns from it). Raises as :func:`read_points`."""
    p = Path(path)
    if column_map is None:
        if not p.is_file():
            raise ColumnMapError(f"no point-table file at {p}")
        cmap = ColumnMap({}, sample_rate_hz=1.0, origin=None, source={"comment": "#"})   # the lab's own files' comments
        frame = _records_read_table(p, cmap)
    else:
        pm = point_column_map(column_map)
        raw = _records_read_table(p, pm.cmap)
        cols: dict[str, object] = {}
        for name, m in pm.channels.items():
            cols[name] = m.to_si(_records_column(raw, m.column, f"for {name}", p, pm.cmap))
        for name, m in pm.std.items():
            cols[name] = np.abs(m.factor * m.scale) * _records_column(raw, m.column, f"for {name}", p, pm.cmap)
        if pm.series_column is not None:
            if pm.series_column not in raw.columns:
                raise ColumnMapError(f"column {pm.series_column!r} (for series) is not in {p.name}; its columns are: "
                                     f"{', '.join(raw.columns)}{pm.cmap._where()}")
            cols["series"] = raw[pm.series_column].astype(str).str.strip().to_numpy()
        if pm.tab_variant_column is not None:
            if pm.tab_variant_column not in raw.columns:
                raise ColumnMapError(f"column {pm.tab_variant_column!r} (for tab_variant) is not in {p.name}; its columns "
                                     f"are: {', '.join(raw.columns)}{pm.cmap._where()}")
            cols["tab_variant"] = raw[pm.tab_variant_column].to_numpy(object)   # read as true/false below
        frame = pd.DataFrame(cols)
    return frame
