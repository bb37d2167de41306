"""The channel glossary, the flight-record type, and foreign flight-test data in and out.

One glossary (:data:`CHANNELS`) names every recorded quantity, for simulated flights and imported
real flight-test data alike, always in SI units and radians. A :class:`FlightRecord` is a table of
such channels against time plus its metadata; it saves to CSV or Parquet with a JSON sidecar.
Data from elsewhere comes in through a :class:`ColumnMap` (a small TOML file per source, see
``docs/column-map.md``) that says which foreign column is which channel and in what unit; the
conversion happens there, once, with :mod:`lab.units`.

Sign conventions (M. V. Cook, *Flight Dynamics Principles*; ``flight-test-theory.md`` section 1):

- Body axes are right-handed: x forward, y to starboard (right), z down. ``u, v, w`` and
  ``p, q, r`` are along and about them: positive ``q`` is nose-up, ``p`` right-wing-down, ``r``
  nose-right. ``phi`` is positive right wing down, ``theta`` nose up, ``psi`` nose right (clockwise
  from north). ``alpha = atan(w/u)`` is positive nose up relative to the air, ``beta = asin(v/V)``
  positive with the wind from the right. ``gamma`` is positive climbing; ``h`` is height up.
- Elevator ``eta``: positive trailing edge **down** (nose-down moment; a pull is negative).
  Aileron ``xi``: positive right aileron down / left up (a left-wing-down, negative, rolling
  moment). Rudder ``zeta``: positive trailing edge **left** (a nose-left, negative, yawing moment).
  Tab ``beta_eta``: positive trailing edge down. Flap: positive down. Throttle: 0 idle .. 1 full.
  ``*_cmd_rad`` are the demanded surface angles, same signs.
- ``ax, ay, az`` are the specific force at the cg as an accelerometer measures it, in body axes:
  level unaccelerated flight gives ``az = -g0`` (the sensed force points up, z is down).
- ``nx, ny, nz`` are load factors in g: ``nx = ax / g0``, ``ny = ay / g0``, ``nz = -az / g0`` so
  ``nz`` is **positive up** (+1 in level flight, ``L / W`` in a pull-up).
- ``stick_force_N``: the elevator stick force ``F_eta`` (3.32), positive **pull**, i.e. in the
  direction of positive stick displacement (so stick force per g in a pull-up is positive).
- ``hinge_moment_coeff``: ``C_H`` of (3.21), positive when the moment tends to move the trailing
  edge down, so that ``b_2 < 0`` is a restoring (stable) hinge moment.
- ``cg_h``: cg position as a fraction of the mean aerodynamic chord from its leading edge.
"""
from __future__ import annotations

import copy
import difflib
import json
import math
import os
import re
import tomllib
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from lab.errors import ColumnMapError, MissingChannelsError, NotATableError, RecordError, finite_number
from lab.io import atomic_path, atomic_write_text
from lab.units import G0_M_S2, UNIT_DIMENSIONS, UNIT_FACTORS

__all__ = [
    "CHANNELS", "LOAD_FACTOR_CHANNELS", "UNIT_DIMENSIONS", "channel_unit", "FlightRecord",
    "ChannelMapping", "ColumnMap", "read_foreign", "write_foreign", "RECORD_FORMAT_VERSION",
]

RECORD_FORMAT_VERSION = 1

#: Engines whose propeller speed has a canonical channel (``prop_speed_0_rad_s`` .. ``prop_speed_3_rad_s``).
MAX_PROPELLER_CHANNELS = 4

#: The canonical channels: name -> (SI unit, description). Every record uses these names.
CHANNELS: dict[str, tuple[str, str]] = {
    "t_s": ("s", "time since the start of the record"),
    # air data
    "V_tas_m_s": ("m/s", "true airspeed"),
    "V_cas_m_s": ("m/s", "calibrated airspeed"),
    "V_eas_m_s": ("m/s", "equivalent airspeed"),
    "mach": ("1", "Mach number"),
    "alpha_rad": ("rad", "angle of attack, positive nose up relative to the air"),
    "beta_rad": ("rad", "sideslip angle, positive with the relative wind from the right (v > 0)"),
    "rho_kg_m3": ("kg/m3", "air density"),
    "qbar_Pa": ("Pa", "dynamic pressure 1/2 rho V^2"),
    # body velocities and rates
    "u_m_s": ("m/s", "body-axis x (forward) velocity"),
    "v_m_s": ("m/s", "body-axis y (right) velocity"),
    "w_m_s": ("m/s", "body-axis z (down) velocity"),
    "p_rad_s": ("rad/s", "roll rate, positive right wing down"),
    "q_rad_s": ("rad/s", "pitch rate, positive nose up"),
    "r_rad_s": ("rad/s", "yaw rate, positive nose right"),
    "pdot_rad_s2": ("rad/s2", "roll acceleration"),
    "qdot_rad_s2": ("rad/s2", "pitch acceleration"),
    "rdot_rad_s2": ("rad/s2", "yaw acceleration"),
    # attitude and flight path
    "phi_rad": ("rad", "bank angle, positive right wing down"),
    "theta_rad": ("rad", "pitch attitude, positive nose up"),
    "psi_rad": ("rad", "heading, positive nose right (clockwise from north seen from above); continuous through "
                        "north in a simulated record (unwrapped, not reset at 2π)"),
    "gamma_rad": ("rad", "flight-path angle, positive climbing"),
    "h_m": ("m", "altitude above mean sea level, positive up"),
    "hdot_m_s": ("m/s", "rate of climb, positive up"),
    # accelerations
    "nx": ("g", "longitudinal load factor ax/g0, positive forward"),
    "ny": ("g", "lateral load factor ay/g0, positive right"),
    "nz": ("g", "normal load factor -az/g0, positive up: +1 in level flight"),
    "ax_m_s2": ("m/s2", "body-axis x specific force at the cg (accelerometer), positive forward"),
    "ay_m_s2": ("m/s2", "body-axis y specific force at the cg (accelerometer), positive right"),
    "az_m_s2": ("m/s2", "body-axis z specific force at the cg (accelerometer), z down: -9.81 in level flight"),
    # controls
    "elevator_rad": ("rad", "elevator angle eta, positive trailing edge down (nose-down moment)"),
    "aileron_rad": ("rad", "aileron angle xi, positive right aileron down (left-wing-down moment)"),
    "rudder_rad": ("rad", "rudder angle zeta, positive trailing edge left (nose-left moment)"),
    "tab_rad": ("rad", "elevator trim-tab angle beta_eta, positive trailing edge down"),
    "flap_rad": ("rad", "flap angle, positive down"),
    "throttle": ("1", "throttle lever position, 0 idle .. 1 full"),
    "elevator_cmd_rad": ("rad", "commanded elevator angle, sign as elevator_rad"),
    "aileron_cmd_rad": ("rad", "commanded aileron angle, sign as aileron_rad"),
    "rudder_cmd_rad": ("rad", "commanded rudder angle, sign as rudder_rad"),
    "stick_force_N": ("N", "elevator stick force F_eta (3.32), positive pull (direction of positive stick displacement)"),
    "hinge_moment_coeff": ("1", "elevator hinge-moment coefficient C_H (3.21), positive tending trailing edge down"),
    # simulator truth: the turbulence the aircraft flew through (recorded by lab.flight.fly when it flies
    # turbulence; real records do not have them, and no identification reads them)
    "p_gust_rad_s": ("rad/s", "rotary gust about body x: JSBSim's atmosphere/p-turb-rad_sec (the aerodynamics see p - p_gust)"),
    "q_gust_rad_s": ("rad/s", "rotary gust about body y: atmosphere/q-turb-rad_sec"),
    "r_gust_rad_s": ("rad/s", "rotary gust about body z: atmosphere/r-turb-rad_sec"),
    "q_gust_est_rad_s": ("rad/s", "the rotary pitch gust reconstructed from accelerometer and air data "
                                  "(lab.ident.gusts; a measured disturbance for equation error)"),
    "gust_north_m_s": ("m/s", "turbulence air velocity, north component (atmosphere/turb-north-fps)"),
    "gust_east_m_s": ("m/s", "turbulence air velocity, east component (atmosphere/turb-east-fps)"),
    "gust_down_m_s": ("m/s", "turbulence air velocity, down component (atmosphere/turb-down-fps)"),
    # propulsion, mass and balance
    "thrust_N": ("N", "total engine thrust"),
    **{f"prop_speed_{i}_rad_s": ("rad/s", f"propeller (or engine shaft) speed of engine {i} (JSBSim's engine[{i}], "
                                           "counted from 0)") for i in range(MAX_PROPELLER_CHANNELS)},
    "prop_speed_diff_rad_s": ("rad/s", "a twin's differential propeller speed, engine 0 minus engine 1 (its yaw couples "
                                       "with it; made from prop_speed_0/1_rad_s when a record has both)"),
    "mass_kg": ("kg", "aircraft mass"),
    "weight_N": ("N", "aircraft weight m g0"),
    "cg_h": ("1", "cg position h as a fraction of the mean aerodynamic chord from its leading edge"),
}

#: Load-factor channels: dimensionless multiples of g0. A source unit "g" or "1" is the identity;
#: an acceleration unit ("m/s2", "ft/s2") is divided by g0.
LOAD_FACTOR_CHANNELS: tuple[str, ...] = ("nx", "ny", "nz")

_META_DEFAULTS: dict[str, Any] = {
    "aircraft": None, "condition": None, "weight_N": None, "cg_h": None, "trim": {}, "seed": None,
    "lab_version": None, "inputs": [],
}


def channel_unit(channel: str) -> str:
    """SI unit of a canonical channel (``"g"`` for load factors, ``"1"`` for other ratios).

    Raises
    ------
    lab.errors.ColumnMapError
        For a name that is not in :data:`CHANNELS`, with the closest matches.
    """
    try:
        return CHANNELS[channel][0]
    except KeyError:
        raise ColumnMapError(_unknown_channel_message(channel)) from None


def _close_matches(name: str, options: Iterable[str], n: int = 3) -> list[str]:
    """Names in ``options`` close to ``name``, ignoring case."""
    by_lower: dict[str, str] = {}
    for o in options:
        by_lower.setdefault(str(o).lower(), str(o))
    return [by_lower[m] for m in difflib.get_close_matches(str(name).lower(), list(by_lower), n=n)]


def _unknown_channel_message(channel: str) -> str:
    close = _close_matches(channel, CHANNELS)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    return f"unknown canonical channel {channel!r}{hint}; canonical channels: {', '.join(CHANNELS)}"


def _channel_dimension(channel: str) -> str:
    return "load factor" if channel in LOAD_FACTOR_CHANNELS else UNIT_DIMENSIONS[CHANNELS[channel][0]]


def _a(noun: str) -> str:
    return ("an " if noun[:1] in "aeiou" else "a ") + noun


def _units_of(dimension: str) -> list[str]:
    if dimension == "load factor":
        return ["g", "1", *[u for u, d in UNIT_DIMENSIONS.items() if d == "acceleration" and u != "g"]]
    return [u for u, d in UNIT_DIMENSIONS.items() if d == dimension and u]


def _factor_to_si(channel: str, unit: str, where: str = "") -> float:
    """Factor from ``unit`` to the canonical unit of ``channel``, with the dimension checked."""
    unit = str(unit).strip()
    dim = _channel_dimension(channel)
    if unit not in UNIT_FACTORS:
        raise ColumnMapError(
            f"unknown unit {unit!r} for {channel}{where}; units for {_a(dim)}: {', '.join(_units_of(dim))} "
            f"(all known units: {', '.join(sorted(k for k in UNIT_FACTORS if k))})")
    unit_dim = UNIT_DIMENSIONS.get(unit)
    if dim == "load factor":
        if unit in ("g", "1", "-", "", "norm", "fraction"):
            return 1.0
        if unit_dim == "acceleration":
            return UNIT_FACTORS[unit] / G0_M_S2
    elif unit_dim is None or unit_dim == dim:     # a unit lab.units knows but this table does not yet
        return UNIT_FACTORS[unit]
    raise ColumnMapError(
        f"unit {unit!r} is {_a(unit_dim or 'unit of unknown kind')} but {channel} is {_a(dim)} [{CHANNELS[channel][0]}]{where}; "
        f"use one of: {', '.join(_units_of(dim))}")


# ------------------------------------------------------------------------------------------------
# JSON helpers

def _jsonable(obj: Any, where: str = "meta") -> Any:
    """A JSON-able copy of ``obj`` (numpy scalars and arrays, tuples, paths and signals converted)."""
    if obj is None or isinstance(obj, (bool, str, int, float)):
        return obj
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v, f"{where}[{k!r}]") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if hasattr(obj, "describe") and callable(obj.describe):
        return _jsonable(obj.describe(), where)
    raise RecordError(f"{where} holds a {type(obj).__name__} ({obj!r}) that cannot be written to JSON; store a "
                      "number, string, list or dict instead")


# ------------------------------------------------------------------------------------------------
# the record

class FlightRecord:
    """A flight record: canonical channels against time, and what was flown.

    Parameters
    ----------
    data : pandas.DataFrame
        Channels as columns, indexed by time [s] (index name ``t_s``, strictly increasing); or a
        frame with a ``t_s`` column, which becomes the index. Canonical channels (:data:`CHANNELS`)
        are stored as float64; other columns are kept but flagged by :meth:`validate`.
    meta : dict, optional
        ``aircraft``, ``condition``, ``weight_N`` [N], ``cg_h`` [-], ``trim`` (dict), ``seed``,
        ``lab_version``, ``inputs`` (list of :meth:`lab.signals.Signal.describe` dicts; signals
        given are described), plus anything else JSON-able. ``units`` (channel -> unit) is filled in
        from :data:`CHANNELS`.

    Raises
    ------
    lab.errors.RecordError
        For a time base that is missing, not finite or not strictly increasing, or a canonical
        channel that is not numeric.
    """

    def __init__(self, data: pd.DataFrame, meta: Mapping | None = None):
        self._data = self._check_frame(data)
        self.meta = self._complete_meta(meta)

    # -- construction -----------------------------------------------------------------------
    @classmethod
    def from_arrays(cls, t_s, meta: Mapping | None = None, **channels) -> FlightRecord:
        """A record from a time array [s] and one array per channel (``q_rad_s=...``)."""
        t = np.asarray(t_s, dtype=float)
        frame = pd.DataFrame({k: np.asarray(v, dtype=float) for k, v in channels.items()},
                             index=pd.Index(t, name="t_s"))
        return cls(frame, meta)

    @staticmethod
    def _check_frame(data: pd.DataFrame) -> pd.DataFrame:
        if not isinstance(data, pd.DataFrame):
            raise RecordError(f"a FlightRecord wraps a pandas DataFrame, got {type(data).__name__}")
        frame = data.copy()
        if "t_s" in frame.columns:
            if frame.index.name == "t_s":
                raise RecordError("the frame has t_s both as its index and as a column; keep one")
            frame = frame.set_index("t_s")
        elif frame.index.name != "t_s":
            raise RecordError(
                f"a flight record needs its time [s] as an index (or column) named 't_s'; the index is named "
                f"{frame.index.name!r} and the columns are {list(frame.columns)}. Rename the time column to t_s, "
                "or read foreign data with read_foreign and a column map")
        try:
            t = np.asarray(frame.index, dtype=float)
        except (TypeError, ValueError):
            raise RecordError(f"the time index t_s is not numeric (dtype {frame.index.dtype})") from None
        if not np.all(np.isfinite(t)):
            bad = int(np.flatnonzero(~np.isfinite(t))[0])
            raise RecordError(f"the time t_s has no finite value at data row {bad + 1} (1 = the first row after the "
                              f"header): {float(t[bad])!r}; drop the row(s) without a time, or fill them")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            bad = int(np.flatnonzero(np.diff(t) <= 0)[0])
            raise RecordError(f"time t_s must be strictly increasing; data row {bad + 2} ({float(t[bad + 1])!r} s) "
                              f"follows data row {bad + 1} ({float(t[bad])!r} s; 1 = the first row after the header). "
                              "Sort the data or drop duplicate samples")
        frame.index = pd.Index(t, name="t_s", dtype="float64")
        for col in frame.columns:
            if not isinstance(col, str):
                raise RecordError(f"channel names must be strings, got {col!r}")
            if col in CHANNELS and frame[col].dtype != np.float64:  # float64 columns are already fine
                try:
                    frame[col] = pd.to_numeric(frame[col]).astype("float64")
                except (TypeError, ValueError):
                    raise RecordError(f"channel {col} is not numeric (dtype {frame[col].dtype})") from None
        return frame

    def _complete_meta(self, meta: Mapping | None) -> dict:
        from lab import __version__

        out = copy.deepcopy(dict(meta)) if meta else {}
        for key, default in _META_DEFAULTS.items():
            out.setdefault(key, copy.deepcopy(default))
        if out["lab_version"] is None:
            out["lab_version"] = __version__
        out["inputs"] = [s.describe() if hasattr(s, "describe") else s for s in out["inputs"] or []]
        given_units = dict(out.get("units") or {})
        units = {}
        for col in self._data.columns:
            if col in CHANNELS:
                units[col] = CHANNELS[col][0]
            else:
                units[col] = given_units.get(col)
        out["units"] = units
        return out

    # -- access -----------------------------------------------------------------------------
    @property
    def t_s(self) -> np.ndarray:
        """Sample times [s]."""
        return self._data.index.to_numpy(dtype=float, copy=True)

    @property
    def channels(self) -> tuple[str, ...]:
        """The channel names, in column order."""
        return tuple(self._data.columns)

    @property
    def units(self) -> dict[str, str | None]:
        """Unit of each channel."""
        return dict(self.meta["units"])

    def __getitem__(self, channel: str) -> np.ndarray:
        if channel == "t_s":
            return self.t_s
        if channel not in self._data.columns:
            self.require(channel)
        return self._data[channel].to_numpy(copy=True)

    def __contains__(self, channel: str) -> bool:
        return channel == "t_s" or channel in self._data.columns

    def __len__(self) -> int:
        return len(self._data)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample [s]."""
        t = self._data.index
        return float(t[-1] - t[0]) if len(t) else 0.0

    @property
    def sample_rate_hz(self) -> float:
        """Mean sample rate (samples - 1) / duration [Hz]; NaN for fewer than two samples."""
        n = len(self._data)
        return (n - 1) / self.duration_s if n > 1 else float("nan")

    def to_frame(self) -> pd.DataFrame:
        """A copy of the data as a DataFrame indexed by ``t_s``."""
        return self._data.copy()

    def require(self, *channels: str) -> None:
        """Check that the record has every one of ``channels``.

        Raises
        ------
        lab.errors.MissingChannelsError
            Naming the missing channels and the ones present.
        """
        missing = [c for c in channels if c not in self]
        if missing:
            raise MissingChannelsError(
                f"the record lacks channel(s) {', '.join(missing)}; it has: {', '.join(self.channels) or 'none'}. "
                "For a measured table, map them in the column map (see docs/column-map.md)"
                + self._body_velocity_hint(missing)
                + "; for a lab flight, record them (add them to the flight's outputs)", missing=missing)

    def _body_velocity_hint(self, missing: Sequence[str]) -> str:
        """For missing u, v, w: what the air data they are made from lacks (identify makes them from it)."""
        if not any(c in ("u_m_s", "v_m_s", "w_m_s") for c in missing):
            return ""
        lacking = [c for c in ("V_tas_m_s", "alpha_rad", "beta_rad") if c not in self]
        if lacking:
            return ("; the body velocities u, v, w can be made from V_tas_m_s, alpha_rad and beta_rad, but the "
                    f"record lacks {', '.join(lacking)} too")
        return ("; the record has V_tas_m_s, alpha_rad and beta_rad: make u, v, w from them "
                "(lab.ident.pipeline.with_body_velocities; flightlab identify does it itself)")

    def validate(self) -> list[str]:
        """Problems that do not stop the record from being used: a list of messages (empty if none).

        Flags columns that are not canonical channels (with the closest canonical names) and
        canonical channels holding NaN.
        """
        issues = []
        for col in self._data.columns:
            if col not in CHANNELS:
                close = _close_matches(col, CHANNELS, n=2)
                hint = f" (did you mean {', '.join(close)}?)" if close else ""
                issues.append(f"column {col!r} is not a canonical channel{hint}")
            elif self._data[col].isna().any():
                issues.append(f"channel {col} has {int(self._data[col].isna().sum())} NaN sample(s)")
        return issues

    @property
    def unknown_channels(self) -> tuple[str, ...]:
        """Columns that are not canonical channels."""
        return tuple(c for c in self._data.columns if c not in CHANNELS)

    # -- derived records --------------------------------------------------------------------
    def _derived(self, frame: pd.DataFrame, **meta_updates) -> FlightRecord:
        meta = copy.deepcopy(self.meta)
        meta.update(meta_updates)
        return FlightRecord(frame, meta)

    def segment(self, start_s: float, end_s: float) -> FlightRecord:
        """The samples with ``start_s <= t <= end_s`` [s] (time not re-zeroed).

        Raises
        ------
        lab.errors.RecordError
            If no sample lies in the interval.
        """
        if not end_s >= start_s:
            raise RecordError(f"segment end_s ({end_s}) must be >= start_s ({start_s})")
        t = self._data.index
        mask = (t >= start_s) & (t <= end_s)
        if not mask.any():
            raise RecordError(f"no sample in [{start_s}, {end_s}] s; the record spans "
                              f"[{t[0] if len(t) else 'nan'}, {t[-1] if len(t) else 'nan'}] s")
        return self._derived(self._data.loc[mask], segment_s=[float(start_s), float(end_s)])

    def fill_gaps(self, max_gap_s: float) -> tuple[FlightRecord, dict[str, int]]:
        """The record with its short gaps bridged: in every numeric channel, each run of missing
        (NaN) samples between two finite ones at most ``max_gap_s`` [s] apart is linearly
        interpolated. Gaps at the record's ends and longer ones are left missing. Returns the
        record and ``{channel: samples filled}`` (the channels with any)."""
        if not (isinstance(max_gap_s, (int, float)) and math.isfinite(max_gap_s) and max_gap_s > 0):
            raise RecordError(f"max_gap_s must be a positive time [s], got {max_gap_s!r}")
        t = self._data.index.to_numpy(dtype=float)
        frame = self._data.copy()
        filled = {}
        for col in frame.columns:
            if not pd.api.types.is_numeric_dtype(frame[col]):
                continue
            x = frame[col].to_numpy(dtype=float).copy()
            ok = np.isfinite(x)
            if ok.all() or ok.sum() < 2:
                continue
            good = np.flatnonzero(ok)
            n = 0
            for a, b in zip(good[:-1], good[1:]):
                if b - a > 1 and t[b] - t[a] <= max_gap_s:
                    x[a + 1:b] = np.interp(t[a + 1:b], [t[a], t[b]], [x[a], x[b]])
                    n += b - a - 1
            if n:
                frame[col] = x
                filled[col] = n
        return FlightRecord(frame, copy.deepcopy(self.meta)), filled

    def resample(self, rate_hz: float, method: str = "linear") -> FlightRecord:
        """The record sampled at ``rate_hz`` [Hz] from its first sample to its last.

        Parameters
        ----------
        rate_hz : float
            New sample rate [Hz].
        method : {"linear", "zoh", "nearest"}
            Linear interpolation; zero-order hold (the latest sample at or before each new time, as a
            sample-and-hold would give); or the nearest sample. Non-numeric columns are always held.
        """
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise RecordError(f"rate_hz must be a positive number, got {rate_hz!r}")
        if method not in ("linear", "zoh", "nearest"):
            raise RecordError(f"resample method must be 'linear', 'zoh' or 'nearest', got {method!r}")
        t = self._data.index.to_numpy(dtype=float)
        if t.size == 0:
            raise RecordError("cannot resample an empty record")
        n = int(math.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1
        t_new = t[0] + np.arange(n) / rate_hz
        held = _hold_index(t, t_new)
        if method == "nearest":
            nxt = np.minimum(held + 1, t.size - 1)
            held = np.where(np.abs(t[nxt] - t_new) < np.abs(t_new - t[held]), nxt, held)
        cols = {}
        for col in self._data.columns:
            s = self._data[col]
            if method == "linear" and pd.api.types.is_numeric_dtype(s):
                cols[col] = np.interp(t_new, t, s.to_numpy(dtype=float))
            else:
                cols[col] = s.to_numpy()[held]
        frame = pd.DataFrame(cols, index=pd.Index(t_new, name="t_s"), columns=self._data.columns)
        return self._derived(frame)

    # -- files ------------------------------------------------------------------------------
    @staticmethod
    def sidecar_path(path: str | os.PathLike) -> Path:
        """The JSON sidecar of a record file: ``<path>.json``."""
        p = Path(path)
        return p.with_name(p.name + ".json")

    def save(self, path: str | os.PathLike) -> Path:
        """Write the record to ``path`` (``.csv`` or ``.parquet``) and its sidecar ``<path>.json``.

        Both files are written atomically. CSV floats are written so they read back exactly.

        Raises
        ------
        lab.errors.RecordError
            For another suffix, or metadata that cannot be written to JSON.
        """
        path = Path(path)
        fmt = _format_of(path)
        sidecar = {
            "format": "flightlab-record", "format_version": RECORD_FORMAT_VERSION, "data_file": path.name,
            "data_format": fmt, "index": "t_s", "columns": list(self._data.columns),
            "units": _jsonable(self.meta["units"], "units"), "meta": _jsonable(self.meta),
        }
        text = json.dumps(sidecar, indent=2)
        with atomic_path(path) as tmp:
            if fmt == "csv":
                self._data.to_csv(tmp, index=True, index_label="t_s")
            else:
                self._data.to_parquet(tmp, index=True)
        atomic_write_text(self.sidecar_path(path), text + "\n")
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> FlightRecord:
        """Read a record written by :meth:`save` (or a CSV/Parquet with a ``t_s`` column, no sidecar).

        Raises
        ------
        lab.errors.RecordError
            For a file that is absent, of another format or without a time base, or a sidecar of a
            newer format.
        """
        path = Path(path)
        fmt = _format_of(path)
        if not path.is_file():
            raise RecordError(f"no record file at {path}")
        side_path = cls.sidecar_path(path)
        sidecar = None
        if side_path.is_file():
            try:
                sidecar = json.loads(side_path.read_text(encoding="utf-8"))
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                raise _sidecar_error(f"the sidecar {side_path} is not valid JSON: {exc}") from None
            version = sidecar.get("format_version") if isinstance(sidecar, dict) else None
            if (not isinstance(sidecar, dict) or sidecar.get("format") != "flightlab-record"
                    or not isinstance(version, int) or not isinstance(sidecar.get("meta"), dict)):
                raise _sidecar_error(f"{side_path} is not a flightlab record sidecar")
            if version > RECORD_FORMAT_VERSION:
                raise _sidecar_error(f"the sidecar {side_path} has record format version {version}; this lab reads up to "
                                 f"{RECORD_FORMAT_VERSION}: update flightlab")
        _not_a_table(path, fmt)
        if fmt == "csv":
            try:
                frame = pd.read_csv(path)
            except pd.errors.EmptyDataError:
                raise RecordError(f"{path} is empty: a record needs a header row with t_s and channels") from None
            except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
                raise RecordError(f"cannot read {path} as CSV: {type(exc).__name__}: {str(exc).strip()}; for a "
                                  "table laid out otherwise (another separator, lines before the header, another "
                                  "encoding) give a column map with a [source] section (docs/column-map.md)") from None
            if "t_s" not in frame.columns:
                sep = _one_column_separator(frame.columns, (";", "\t", "|"))
                hint = (f"; the file read as one column: its separator looks like {sep!r}, so give a column map "
                        f"with [source] delimiter = {sep!r}") if sep else ""
                raise RecordError(f"{path} has no t_s column (its columns: {', '.join(map(str, frame.columns))}){hint}; "
                                  "for data from elsewhere use read_foreign with a column map (docs/column-map.md)")
            frame = frame.set_index("t_s")
        else:
            frame = _read_parquet(path)
            if frame.index.name != "t_s" and "t_s" not in frame.columns:
                raise RecordError(f"{path} has no t_s index or column; for data from elsewhere use read_foreign")
        meta = dict(sidecar["meta"]) if sidecar else {}
        if sidecar:
            meta["units"] = sidecar.get("units", meta.get("units", {}))
            for ch, unit in meta["units"].items():
                if ch in CHANNELS and unit != CHANNELS[ch][0]:
                    raise RecordError(f"{side_path} gives channel {ch} in {unit!r}, but records hold it in "
                                      f"{CHANNELS[ch][0]!r}; the file was not written by flightlab.records")
        return cls(frame, meta)

    # -- display ----------------------------------------------------------------------------
    def describe(self) -> pd.DataFrame:
        """A short table: one row per channel with its unit, min, max and mean."""
        rows = {}
        for col in self._data.columns:
            s = self._data[col]
            num = pd.api.types.is_numeric_dtype(s)
            rows[col] = {"unit": self.meta["units"].get(col), "min": s.min() if num else None,
                         "max": s.max() if num else None, "mean": s.mean() if num else None}
        return pd.DataFrame.from_dict(rows, orient="index", columns=["unit", "min", "max", "mean"])

    def __repr__(self) -> str:
        n = len(self)
        head = (f"FlightRecord({self.meta.get('aircraft') or 'unknown aircraft'}, {n} samples, "
                f"{self._data.index[0] if n else float('nan'):.3f}-{self._data.index[-1] if n else float('nan'):.3f} s"
                f" at {self.sample_rate_hz:.4g} Hz, {len(self.channels)} channels)")
        if not self.channels:
            return head
        with pd.option_context("display.max_rows", 60, "display.width", 100, "display.precision", 4):
            return head + "\n" + self.describe().to_string()


def _hold_index(t: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """Index of the latest sample of ``t`` at or before each ``t_new`` (clipped to the first)."""
    dt = np.min(np.diff(t)) if t.size > 1 else 1.0
    idx = np.searchsorted(t, t_new + 1e-9 * dt, side="right") - 1      # tolerate t_new rounding below a sample
    return np.clip(idx, 0, t.size - 1)


#: The first bytes of file types a user may hand over by mistake, and what they are.
_MAGIC = ((b"\x89PNG", "a PNG image"), (b"%PDF", "a PDF document"), (b"PK\x03\x04", "a ZIP archive (an .xlsx workbook?)"),
          (b"\xd0\xcf\x11\xe0", "an old Office document (an .xls workbook?)"), (b"\x1f\x8b", "a gzip archive"),
          (b"PAR1", "a Parquet table"), (b"\x7fELF", "a program"))


#: Suffixes pandas reads as compressed text (a .csv.gz, .csv.zip is a table).
_COMPRESSED_SUFFIXES = (".gz", ".zip", ".bz2", ".xz", ".zst", ".tar")
#: Byte-order marks of UTF-16/32 text, whose NUL bytes are text.
_WIDE_BOMS = (b"\xff\xfe", b"\xfe\xff", b"\x00\x00\xfe\xff")


def _table_kind(path: Path, encoding: str | None = None) -> str | None:
    """What the file is when it is plainly not a text table (None: it may be one): its magic bytes,
    or NUL bytes in its first 4 kB. A compressed suffix (pandas reads .csv.gz and the like), a
    UTF-16/32 byte-order mark or a given encoding (a UTF-16 export's NUL bytes are text) is not
    judged by its bytes (review: a UTF-16 CSV and a .csv.gz had been refused)."""
    if path.suffix.lower() in _COMPRESSED_SUFFIXES:
        return None
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return None
    for magic, what in _MAGIC:
        if head.startswith(magic):
            return what
    if encoding or head.startswith(_WIDE_BOMS):
        return None
    return "a binary file" if b"\x00" in head else None


def _read_parquet(path: Path, where: str = "", error=RecordError) -> pd.DataFrame:
    """``pd.read_parquet`` with one typed error for a file that is not a Parquet table."""
    try:
        return pd.read_parquet(path)
    except ImportError as exc:
        raise error(f"cannot read {path}: reading Parquet needs pyarrow ({exc}); install it "
                    f"(pip install pyarrow) or save the record as CSV{where}") from None
    except (OSError, ValueError, TypeError) as exc:          # pyarrow's ArrowInvalid is a ValueError
        kind = _table_kind(path)
        if kind and kind != "a Parquet table":
            raise NotATableError(f"{path} is not a Parquet table: it is {kind}. Give the flight record as CSV or "
                                 f"Parquet{where}") from None
        what = f"{type(exc).__name__}: {str(exc).strip()}"
        raise error(f"cannot read {path} as a Parquet table: {what}. Give the record as CSV or Parquet{where}") from None


def _not_a_table(path: Path, fmt: str, where: str = "", encoding: str | None = None) -> None:
    """Raise :class:`~lab.errors.NotATableError` when ``path`` (to be read as ``fmt``) is plainly
    another kind of file."""
    kind = _table_kind(path, encoding)
    if kind is None or (fmt == "parquet" and kind == "a Parquet table"):
        return
    if fmt == "csv" and kind == "a Parquet table":
        raise NotATableError(f"{path} is a Parquet table with a .csv name: rename it .parquet{where}")
    raise NotATableError(f"{path} is not a {'CSV' if fmt == 'csv' else 'Parquet'} table: it is {kind}. Give the flight "
                f"record as CSV (one row per sample, a header row) or Parquet{where}")


def _one_column_separator(columns, candidates) -> str | None:
    """The separator a table read as one column seems to have (the first of ``candidates`` in its
    one header), or None when it has several columns or none is found."""
    if len(columns) != 1:
        return None
    return next((c for c in candidates if c in str(columns[0])), None)


def _sidecar_error(message: str) -> RecordError:
    """A :class:`~lab.errors.RecordError` of a record's own sidecar (``error.sidecar`` is True: a
    column map is not the way to mend it)."""
    err = RecordError(message)
    err.sidecar = True
    return err


def _format_of(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".parquet", ".pq"):
        return "parquet"
    raise RecordError(f"cannot tell the format of {path}: use a .csv or .parquet suffix")


# ------------------------------------------------------------------------------------------------
# foreign records: column maps

_SECTIONS = ("time", "source", "channels", "meta")
_TIME_KEYS = ("column", "unit", "sample_rate_hz", "start_s")
_SOURCE_KEYS = ("file", "format", "delimiter", "comment", "skiprows", "header", "encoding", "decimal", "na_values")
_CHANNEL_KEYS = ("column", "unit", "scale", "offset", "file", "time_column", "time_unit", "sample_rate_hz")


@dataclass(frozen=True)
class ChannelMapping:
    """Where one canonical channel comes from in a foreign source.

    The canonical value is ``factor(unit) * (scale * raw + offset)``: ``scale`` and ``offset`` correct
    the raw value in its own unit (e.g. a sign flip, a vane offset), then the unit is converted.

    Parameters
    ----------
    channel : str
        Canonical channel name.
    column : str
        Column name in the source.
    unit : str
        The column's unit (a key of :data:`lab.units.UNIT_FACTORS`).
    scale : float
        Factor on the raw value [-], non-zero.
    offset : float
        Added to the scaled raw value [the column's unit].
    file : str, optional
        A file of its own holding this column, relative to the main file's directory; its values
        are interpolated linearly onto the main time base (NaN outside its time span).
    time_column, time_unit : str, optional
        Time column of that file and its unit (default: the main time column and unit).
    sample_rate_hz : float, optional
        Sample rate of that file if it has no time column (default: the main sample rate).
    """

    channel: str
    column: str
    unit: str
    scale: float = 1.0
    offset: float = 0.0
    file: str | None = None
    time_column: str | None = None
    time_unit: str | None = None
    sample_rate_hz: float | None = None

    @property
    def factor(self) -> float:
        """Factor from the column's unit to the channel's SI unit [-]."""
        return _factor_to_si(self.channel, self.unit)

    def to_si(self, raw: np.ndarray) -> np.ndarray:
        """Canonical values from raw ones."""
        return self.factor * (self.scale * np.asarray(raw, dtype=float) + self.offset)

    def from_si(self, values: np.ndarray) -> np.ndarray:
        """Raw values from canonical ones (the inverse of :meth:`to_si`)."""
        return (np.asarray(values, dtype=float) / self.factor - self.offset) / self.scale


@dataclass(frozen=True)
class ColumnMap:
    """How a foreign flight-test log maps onto the canonical channels (see ``docs/column-map.md``).

    Parameters
    ----------
    channels : dict of str to ChannelMapping
        One entry per canonical channel.
    time_column : str, optional
        The time column of the main file; or None with ``sample_rate_hz``.
    time_unit : str
        Unit of the time column (``"s"``, ``"ms"``, ``"min"``).
    sample_rate_hz : float, optional
        Sample rate [Hz] when there is no time column: ``t_s = start_s + i / sample_rate_hz``.
    start_s : float
        Time of the first sample [s] when there is no time column.
    source : dict
        How to read the files: ``file`` (main file, when reading a directory), ``format``
        (``"csv"``/``"parquet"``, default from the suffix), ``delimiter``, ``comment``, ``skiprows``,
        ``header``, ``encoding``, ``decimal``, ``na_values``.
    meta : dict
        Copied into the metadata of every record read.
    origin : str, optional
        Where the map came from (for messages).
    """

    channels: dict[str, ChannelMapping]
    time_column: str | None = None
    time_unit: str = "s"
    sample_rate_hz: float | None = None
    start_s: float = 0.0
    source: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    origin: str | None = None

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> ColumnMap:
        """Load a column map from a TOML file.

        Raises
        ------
        lab.errors.ColumnMapError
            For a missing or malformed file, or any entry :meth:`from_dict` refuses.
        """
        path = Path(path)
        try:
            with open(path, "rb") as fh:
                data = tomllib.load(fh)
        except FileNotFoundError:
            raise ColumnMapError(f"no column map at {path}: give the path of the map's TOML file (its format: "
                                 "docs/column-map.md; an example ships as lab/data/column_maps/example_foreign.toml)") from None
        except tomllib.TOMLDecodeError as exc:
            raise ColumnMapError(f"column map {path} is not valid TOML: {exc}") from None
        return cls.from_dict(data, origin=str(path))

    @classmethod
    def from_dict(cls, data: Mapping, origin: str | None = None) -> ColumnMap:
        """Build a column map from a dict with the TOML layout (``time``, ``source``, ``channels``, ``meta``).

        Raises
        ------
        lab.errors.ColumnMapError
            For an unknown section or key, an unknown canonical channel, an unknown unit or one of
            the wrong kind, or a time base that is missing or given twice.
        """
        where = f" in {origin}" if origin else ""
        if not isinstance(data, Mapping):
            raise ColumnMapError(f"a column map is a table (dict), got {type(data).__name__}{where}")
        _check_keys(data, _SECTIONS, "section", where)
        time = data.get("time", {})
        source = dict(data.get("source", {}))
        channels = data.get("channels", {})
        meta = dict(data.get("meta", {}))
        for name, sec in (("time", time), ("source", source), ("channels", channels), ("meta", meta)):
            if not isinstance(sec, Mapping):
                raise ColumnMapError(f"[{name}] must be a table{where}")
        _check_keys(time, _TIME_KEYS, "key in [time]", where)
        _check_keys(source, _SOURCE_KEYS, "key in [source]", where)
        if not channels:
            raise ColumnMapError(f"the column map maps no channels{where}: add a [channels] table, e.g. "
                                 'q_rad_s = { column = "PitchRate", unit = "deg/s" }')

        time_column = time.get("column")
        rate = time.get("sample_rate_hz")
        if (time_column is None) == (rate is None):
            raise ColumnMapError(f"[time] needs exactly one of column (a time column, with its unit) or "
                                 f"sample_rate_hz (no time column){where}; got {dict(time)}")
        time_unit = str(time.get("unit", "s"))
        if time_column is not None:
            _time_factor(time_unit, f"[time]{where}")
            if "start_s" in time:
                raise ColumnMapError(f"[time] start_s goes with sample_rate_hz, not with a time column{where}")
        else:
            rate = _positive_float(rate, "[time] sample_rate_hz", where)
            if "unit" in time:
                raise ColumnMapError(f"[time] unit goes with a time column, not with sample_rate_hz{where}")
        start_s = _finite_float(time.get("start_s", 0.0), "[time] start_s", where)

        mapped: dict[str, ChannelMapping] = {}
        for name, spec in channels.items():
            if name not in CHANNELS or name == "t_s":
                msg = _unknown_channel_message(name) if name != "t_s" else "t_s is the time base: map it in [time]"
                raise ColumnMapError(f"[channels] {msg}{where}")
            if isinstance(spec, str):
                spec = {"column": spec}
            if not isinstance(spec, Mapping):
                raise ColumnMapError(f"[channels] {name} must be a table like {{ column = \"...\", unit = \"...\" }}{where}")
            _check_keys(spec, _CHANNEL_KEYS, f"key for channel {name}", where)
            if "column" not in spec:
                raise ColumnMapError(f"[channels] {name} has no column (the source's column name){where}")
            unit = str(spec.get("unit", CHANNELS[name][0]))
            _factor_to_si(name, unit, where)
            scale = _finite_float(spec.get("scale", 1.0), f"[channels] {name} scale", where)
            if scale == 0.0:
                raise ColumnMapError(f"[channels] {name}: scale must be finite and non-zero, got {scale}{where}")
            offset = _finite_float(spec.get("offset", 0.0), f"[channels] {name} offset", where)
            ch_rate = spec.get("sample_rate_hz")
            if ch_rate is not None:
                ch_rate = _positive_float(ch_rate, f"[channels] {name} sample_rate_hz", where)
            ch_time_unit = spec.get("time_unit")
            if ch_time_unit is not None:
                _time_factor(str(ch_time_unit), f"[channels] {name}{where}")
            if spec.get("file") is None and any(k in spec for k in ("time_column", "time_unit", "sample_rate_hz")):
                raise ColumnMapError(f"[channels] {name}: time_column, time_unit and sample_rate_hz go with a file "
                                     f"of its own (file = ...){where}")
            mapped[name] = ChannelMapping(name, str(spec["column"]).strip(), unit, scale, offset, spec.get("file"),
                                          spec.get("time_column"), ch_time_unit, ch_rate)
        if "format" in source and source["format"] not in ("csv", "parquet"):
            raise ColumnMapError(f"[source] format must be 'csv' or 'parquet', got {source['format']!r}{where}")
        return cls(mapped, time_column=None if time_column is None else str(time_column).strip(), time_unit=time_unit,
                   sample_rate_hz=rate, start_s=start_s, source=source, meta=meta, origin=origin)

    def _where(self) -> str:
        return f" (column map {self.origin})" if self.origin else ""


def _check_keys(table: Mapping, valid: Iterable[str], what: str, where: str) -> None:
    valid = tuple(valid)
    for key in table:
        if key not in valid:
            raise ColumnMapError(f"unknown {what} {key!r}{where}; valid: {', '.join(valid)}")


def _finite_float(value, what: str, where: str) -> float:
    return finite_number(value, what, ColumnMapError, where)


def _positive_float(value, what: str, where: str) -> float:
    return finite_number(value, what, ColumnMapError, where, positive=True)


#: The time unit of a column of clock times (``12:34:56.789``: hours, minutes, seconds since
#: midnight; a record that passes midnight continues past 24 h).
CLOCK_TIME_UNIT = "hh:mm:ss"
_CLOCK = re.compile(r"^\s*(\d{1,2}):(\d{2}):(\d{2}(?:\.\d*)?)\s*$")


def _clock_seconds(values, name: str, path: Path, cmap) -> np.ndarray:
    """Seconds since midnight of a column of ``hh:mm:ss[.fff]`` strings (a midnight passed adds a day)."""
    out = np.empty(len(values))
    comma = cmap.source.get("decimal") == ","        # a decimal-comma export writes 12:34:56,250
    for i, v in enumerate(values):
        text = str(v).strip()
        m = _CLOCK.match(text.replace(",", ".") if comma else text)
        if not m:
            raise ColumnMapError(f"time column {name!r} in {path.name} is declared {CLOCK_TIME_UNIT!r}, but data row "
                                 f"{i + 1} holds {v!r} (expected hh:mm:ss or hh:mm:ss.fff"
                                 + (", or hh:mm:ss,fff with [source] decimal = \",\"" if "," in text and not comma
                                    else "") + f"){cmap._where()}")
        out[i] = 3600.0 * int(m.group(1)) + 60.0 * int(m.group(2)) + float(m.group(3))
    day = np.concatenate([[0.0], np.cumsum(np.diff(out) < -43200.0)]) * 86400.0
    return out + day


def _clock_strings(t: np.ndarray) -> list[str]:
    """``hh:mm:ss.ffffff`` of seconds since midnight (the inverse of :func:`_clock_seconds`)."""
    out = []
    for x in np.asarray(t, float):
        h, rem = divmod(float(x), 3600.0)
        m, sec = divmod(rem, 60.0)
        out.append(f"{int(h):02d}:{int(m):02d}:{sec:09.6f}")
    return out


def _time_factor(unit: str, where: str) -> float:
    if unit == CLOCK_TIME_UNIT:
        return 1.0
    if UNIT_DIMENSIONS.get(unit) != "time":
        units = [u for u, d in UNIT_DIMENSIONS.items() if d == "time"]
        raise ColumnMapError(f"unknown time unit {unit!r} {where}; time units: {', '.join(units + [CLOCK_TIME_UNIT])}")
    return UNIT_FACTORS[unit]


def _as_column_map(column_map) -> ColumnMap:
    if isinstance(column_map, ColumnMap):
        return column_map
    if isinstance(column_map, Mapping):
        return ColumnMap.from_dict(column_map)
    if isinstance(column_map, (str, os.PathLike)):
        return ColumnMap.from_toml(column_map)
    raise ColumnMapError(f"a column map is a ColumnMap, a dict or a TOML path, got {type(column_map).__name__}")


def _read_table(path: Path, cmap: ColumnMap) -> pd.DataFrame:
    fmt = cmap.source.get("format") or ("parquet" if path.suffix.lower() in (".parquet", ".pq") else "csv")
    if not path.is_file():
        raise ColumnMapError(f"no data file at {path}{cmap._where()}")
    _not_a_table(path, fmt, cmap._where(), cmap.source.get("encoding"))
    if fmt == "parquet":
        frame = _read_parquet(path, cmap._where(), ColumnMapError)
        if frame.index.name is not None or not isinstance(frame.index, pd.RangeIndex):
            frame = frame.reset_index()
    else:
        kwargs = {"skipinitialspace": True}
        src = cmap.source
        for key, arg in (("delimiter", "sep"), ("comment", "comment"), ("skiprows", "skiprows"), ("header", "header"),
                         ("encoding", "encoding"), ("decimal", "decimal"), ("na_values", "na_values")):
            if key in src:
                kwargs[arg] = src[key]
        try:
            # index_col=False: a row with one field more than the header is refused, not read with the
            # first column as the index (which shifted every column of the table, in review)
            with warnings.catch_warnings():
                warnings.simplefilter("error", pd.errors.ParserWarning)
                frame = pd.read_csv(path, index_col=False, **kwargs)
        except pd.errors.ParserWarning:
            lines_before = ("" if "skiprows" in src or "comment" in src else
                            "; or lines before the header, a title or an export note, read as the header: skip them "
                            "with [source] skiprows = N, or comment = \"#\" for commented ones")
            raise ColumnMapError(f"{path.name}: a row has more fields than the header (a stray delimiter, or a decimal "
                                 "comma in a comma-separated file: give [source] decimal = \",\" and delimiter = \";\""
                                 f"{lines_before}){cmap._where()}") from None
        except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
            hint = ""
            if isinstance(exc, pd.errors.ParserError) and "skiprows" not in src and "comment" not in src:
                hint = (" (lines before the header, a title or an export note, read as the header make this: "
                        "skip them with [source] skiprows = N, or comment = \"#\" for commented ones)")
            elif isinstance(exc, UnicodeDecodeError) and "encoding" not in src:
                hint = " (give the file's encoding: [source] encoding = \"latin-1\", say)"
            raise ColumnMapError(f"cannot read {path} as CSV with {kwargs}: {str(exc).strip()}{hint}{cmap._where()}") from None
    # a spreadsheet's byte-order mark survives a non-UTF-8 encoding as 'ï»¿' (or '\ufeff'): not part of a name
    frame.columns = [str(c).lstrip("\ufeff").removeprefix("ï»¿").strip() for c in frame.columns]
    # trailing rows with no value at all (an export's blank last lines) hold nothing: dropped. Not a
    # blank row inside the table: with a sample rate for the time it is a sample's place (review:
    # dropping it had moved every later sample a step earlier)
    if len(frame):
        filled = np.flatnonzero(frame.notna().any(axis=1).to_numpy())
        frame = frame.iloc[: int(filled[-1]) + 1] if filled.size else frame.iloc[:0]
    if len(frame) == 0:
        raise ColumnMapError(f"{path.name} has a header ({', '.join(map(str, frame.columns[:8]))}"
                             f"{', ...' if len(frame.columns) > 8 else ''}) but no data rows{cmap._where()}")
    return frame


def _column(frame: pd.DataFrame, name: str, what: str, path: Path, cmap: ColumnMap) -> np.ndarray:
    if name not in frame.columns:
        close = _close_matches(name, frame.columns)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        sep = _one_column_separator(frame.columns, (";", "\t", "|", ",", " "))
        if sep:
            hint += (f" (the file read as one column: its separator looks like {sep!r}; give [source] "
                     f"delimiter = {sep!r})")
        raise ColumnMapError(f"column {name!r} ({what}) is not in {path.name}{hint}; its columns are: "
                             f"{', '.join(frame.columns)}{cmap._where()}")
    values = pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=float)
    bad = np.isnan(values) & frame[name].notna().to_numpy()
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        hint = ""
        if i == 0 and bad.sum() == 1 and "skiprows" not in cmap.source:
            hint = (" (a units row under the header? skip it with [source] skiprows = [1], the file's line "
                    "numbers counted from 0 at the header's line when nothing is above it)")
        raise ColumnMapError(f"column {name!r} ({what}) in {path.name} is not numeric: data row {i + 1} (counting "
                             f"the first row after the header as 1) holds {frame[name].iloc[i]!r}{hint}{cmap._where()}")
    return values


def _time_of(frame, path, cmap, *, column=None, unit=None, rate=None) -> np.ndarray:
    """Time [s] of a file: from its time column, or from a sample rate."""
    if column is not None:
        unit = unit or cmap.time_unit
        if unit == CLOCK_TIME_UNIT:
            if column not in frame.columns:
                _column(frame, column, "time", path, cmap)          # its error: not in the file
            return _clock_seconds(frame[column].tolist(), column, path, cmap)
        if column in frame.columns and not pd.api.types.is_numeric_dtype(frame[column]) and frame[column].notna().any() \
                and _CLOCK.match(str(frame[column].dropna().iloc[0])):
            raise ColumnMapError(f"time column {column!r} in {path.name} holds clock times "
                                 f"({frame[column].dropna().iloc[0]!r}): declare its unit as {CLOCK_TIME_UNIT!r} in the "
                                 f"column map's [time]{cmap._where()}")
        return _column(frame, column, "time", path, cmap) * _time_factor(unit, "")
    if rate is None:
        raise ColumnMapError(f"{path.name} has no time column and no sample rate: give the channel a time_column or "
                             f"sample_rate_hz{cmap._where()}")
    return cmap.start_s + np.arange(len(frame)) / rate


#: Loggers' missing-value markers: a column that holds one of these exactly, in some samples but not
#: all, is taken for a logger's gap, not a measurement.
SENTINEL_VALUES = (-999.0, -9999.0, -99999.0, 9999.0, 99999.0, -999.9, -9.99e9)


def _check_sentinels(raw: np.ndarray, name: str, column: str, cmap) -> None:
    """One clear error when a foreign column holds a logger's missing-value marker
    (:data:`SENTINEL_VALUES`) in some of its samples: read as a number it is a spike the fits take
    for data (in review, -999 in an accelerometer column leaked overflow warnings and a misleading
    output-error reason)."""
    x = np.asarray(raw, float)
    finite = np.isfinite(x)
    for v in SENTINEL_VALUES:
        hits = int(np.sum(x[finite] == v))
        if 0 < hits < int(finite.sum()):
            # a marker stands far outside the column's other values; a whole-foot altitude near 10 000 ft
            # holds 9999 as data
            other = x[finite & (x != v)]
            med = float(np.median(other))
            mad = float(np.median(np.abs(other - med)))
            if abs(v - med) <= 10.0 * max(mad, 1e-3 * max(abs(med), 1.0)):
                continue
            raise ColumnMapError(
                f"column {column!r} (for {name}) holds {v:g} in {hits} of {x.size} samples: a logger's missing-value "
                f"marker? Declare it in the column map's [source] (na_values = [{v:g}]) so those samples read as "
                f"missing{cmap._where()}")


def read_foreign(path: str | os.PathLike, column_map, *, require: Iterable[str] = ()) -> FlightRecord:
    """Read a foreign flight-test log into a :class:`FlightRecord`, converting to SI on the way in.

    Parameters
    ----------
    path : str or os.PathLike
        The main data file (CSV, or Parquet by suffix or ``[source] format``), or a directory holding
        the map's ``[source] file`` and any per-channel files.
    column_map : ColumnMap, dict or path to a TOML file
        The mapping (see ``docs/column-map.md``).
    require : iterable of str
        Canonical channels the caller needs.

    Returns
    -------
    FlightRecord
        Canonical channels in SI; ``meta`` holds the map's ``[meta]``, ``source`` and ``column_map``.

    Raises
    ------
    lab.errors.ColumnMapError
        For a malformed map, a missing file, a source column the file lacks (listing the columns it
        has) or non-numeric data.
    lab.errors.MissingChannelsError
        If a channel in ``require`` is not mapped.
    lab.errors.RecordError
        If the time base is not strictly increasing.
    """
    cmap = _as_column_map(column_map)
    path = Path(path)
    if path.is_dir():
        base = path
        main = path / cmap.source["file"] if "file" in cmap.source else None
    else:
        base = path.parent
        main = path
    if main is None:
        if any(m.file is None for m in cmap.channels.values()):
            raise ColumnMapError(f"{path} is a directory: name the main data file in [source] file = \"...\"{cmap._where()}")
        first = next(iter(cmap.channels.values()))
        main = base / first.file
    frames: dict[Path, pd.DataFrame] = {}

    def table(p: Path) -> pd.DataFrame:
        if p not in frames:
            frames[p] = _read_table(p, cmap)
        return frames[p]

    main_frame = table(main)
    t = _time_of(main_frame, main, cmap, column=cmap.time_column, unit=cmap.time_unit, rate=cmap.sample_rate_hz)
    if cmap.time_column is not None and not np.all(np.isfinite(t)):
        rows = [int(i) + 1 for i in np.flatnonzero(~np.isfinite(t))[:10]]
        raise RecordError(f"the time column {cmap.time_column!r} of {main.name} has no value at data row(s) {rows} "
                          "(counting the first row after the header as 1): drop those rows, or fill their time, "
                          f"first{cmap._where()}")
    if cmap.time_column is not None and t.size > 1 and np.all(np.isfinite(t)) and not np.all(np.diff(t) > 0):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0])
        same = t[bad + 1] == t[bad]
        raise RecordError(
            f"the time column {cmap.time_column!r} of {main.name} must increase from sample to sample; data row "
            f"{bad + 2} (counting the first row after the header as 1) {'repeats' if same else 'goes back from'} "
            f"data row {bad + 1}'s time ({float(t[bad + 1] / _time_factor(cmap.time_unit, '')):g} after "
            f"{float(t[bad] / _time_factor(cmap.time_unit, '')):g} "
            f"{'s' if cmap.time_unit == CLOCK_TIME_UNIT else cmap.time_unit}). "
            + ("Drop the duplicated samples" if same else "Sort the table by time") + f" first{cmap._where()}")
    cols: dict[str, np.ndarray] = {}
    for name, m in cmap.channels.items():
        what = f"for {name}"
        if m.file is None or (base / m.file) == main:
            raw = _column(main_frame, m.column, what, main, cmap)
        else:
            p = base / m.file
            frame = table(p)
            if m.time_column is not None:
                tc, unit, rate = m.time_column, m.time_unit, None
            elif cmap.time_column is not None and cmap.time_column in frame.columns:
                tc, unit, rate = cmap.time_column, m.time_unit or cmap.time_unit, None
            else:
                tc, unit, rate = None, None, m.sample_rate_hz or cmap.sample_rate_hz
            t_ch = _time_of(frame, p, cmap, column=tc, unit=unit, rate=rate)
            raw_ch = _column(frame, m.column, what, p, cmap)
            order = np.argsort(t_ch, kind="stable")
            lo, hi = (float(np.nanmin(t_ch)), float(np.nanmax(t_ch))) if t_ch.size else (0.0, 0.0)
            main_span = float(t[-1] - t[0]) if t.size else 0.0
            overlap = min(hi, float(t[-1])) - max(lo, float(t[0])) if t_ch.size and t.size else 0.0
            if main_span > 0 and overlap < 0.1 * main_span:
                # a file on another clock or in another time unit meets the main record in a sliver, and every
                # method then found 'no samples' or NaN (review: a file in seconds read with the default ms)
                raise ColumnMapError(
                    f"{name} from {p.name} covers t = {lo:.6g} .. {hi:.6g} s "
                    f"({hi - lo:.3g} s), which meets the main file's t = {float(t[0]):.6g} .. {float(t[-1]):.6g} s in "
                    f"{max(overlap, 0.0):.3g} s: check that file's time column and its time_unit (read as "
                    f"{(unit or cmap.time_unit or 's') if tc else 'a sample rate of ' + str(rate) + ' Hz'}; a "
                    f"file's time column takes the main one's unit unless it gives its own){cmap._where()}")
            raw = np.interp(t, t_ch[order], raw_ch[order], left=np.nan, right=np.nan)
        _check_sentinels(raw, name, m.column, cmap)
        cols[name] = m.to_si(raw)
    frame = pd.DataFrame(cols, index=pd.Index(t, name="t_s"))
    meta = {**copy.deepcopy(cmap.meta), "source": str(path), "column_map": cmap.origin}
    record = FlightRecord(frame, meta)
    record.require(*require)
    return record


def write_foreign(record: FlightRecord, path: str | os.PathLike, column_map) -> list[Path]:
    """Write ``record`` in a foreign layout: the inverse of :func:`read_foreign`.

    Each mapped channel is converted from SI to the map's unit (undoing ``scale`` and ``offset``)
    under its foreign column name; unmapped channels are left out. Channels with a ``file`` of their
    own go to that file (relative to ``path``'s directory), with their time column if any.

    Parameters
    ----------
    record : FlightRecord
        The record.
    path : str or os.PathLike
        The main file, or a directory (then the map's ``[source] file`` names the main file).
    column_map : ColumnMap, dict or path to a TOML file
        The mapping.

    Returns
    -------
    list of pathlib.Path
        The files written, main file first.

    Raises
    ------
    lab.errors.MissingChannelsError
        If the record lacks a mapped channel.
    lab.errors.ColumnMapError
        If the map has no time column and the record is not sampled at its ``sample_rate_hz`` from
        its ``start_s``.
    """
    cmap = _as_column_map(column_map)
    record.require(*cmap.channels)
    path = Path(path)
    if path.is_dir() or (not path.suffix and "file" in cmap.source):
        if "file" not in cmap.source:
            raise ColumnMapError(f"{path} is a directory: name the main data file in [source] file = \"...\"{cmap._where()}")
        base, main = path, path / cmap.source["file"]
    else:
        base, main = path.parent, path
    t = record.t_s

    def check_rate(rate: float, what: str) -> None:
        expected = cmap.start_s + np.arange(t.size) / rate
        if not np.allclose(t, expected, rtol=0.0, atol=1e-9 * max(1.0, abs(t[-1]) if t.size else 1.0)):
            raise ColumnMapError(f"{what} has no time column, so the record must be sampled at {rate:g} Hz from "
                                 f"start_s = {cmap.start_s:g} s; it starts at {t[0] if t.size else float('nan'):g} s at "
                                 f"{record.sample_rate_hz:g} Hz. Resample it first (record.resample){cmap._where()}")

    files: dict[Path, dict[str, np.ndarray]] = {main: {}}
    if cmap.time_column is not None:
        files[main][cmap.time_column] = (_clock_strings(t) if cmap.time_unit == CLOCK_TIME_UNIT
                                         else t / _time_factor(cmap.time_unit, ""))
    else:
        check_rate(cmap.sample_rate_hz, main.name)
    for name, m in cmap.channels.items():
        p = main if m.file is None else base / m.file
        if p not in files:
            files[p] = {}
            if m.time_column is not None:
                unit = m.time_unit or cmap.time_unit
                files[p][m.time_column] = _clock_strings(t) if unit == CLOCK_TIME_UNIT else t / _time_factor(unit, "")
            elif cmap.time_column is not None:
                files[p][cmap.time_column] = t / _time_factor(m.time_unit or cmap.time_unit, "")
            else:
                check_rate(m.sample_rate_hz or cmap.sample_rate_hz, p.name)
        files[p][m.column] = m.from_si(record[name])
    written = []
    for p, cols in files.items():
        _write_table(p, pd.DataFrame(cols), cmap)
        written.append(p)
    return written


def _write_table(path: Path, frame: pd.DataFrame, cmap: ColumnMap) -> None:
    fmt = cmap.source.get("format") or ("parquet" if path.suffix.lower() in (".parquet", ".pq") else "csv")
    with atomic_path(path) as tmp:
        if fmt == "parquet":
            frame.to_parquet(tmp, index=False)
            return
        sep = cmap.source.get("delimiter", ",")
        skip = cmap.source.get("skiprows", 0)
        with open(tmp, "w", encoding=cmap.source.get("encoding", "utf-8"), newline="") as fh:
            if isinstance(skip, int):
                for i in range(skip):
                    fh.write(f"preamble line {i + 1} written by flightlab write_foreign\n")
            frame.to_csv(fh, index=False, sep=sep, decimal=cmap.source.get("decimal", "."))
