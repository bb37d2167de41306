"""Measurement models: what flight-test instrumentation would have recorded of a true flight.

A :class:`MeasurementModel` turns a truth :class:`~lab.records.FlightRecord` (as flown by the
simulator) into a measured one. Per channel, in this order:

1. a first-order lag ``tau y' + y = x`` (sensor and anti-alias filter dynamics), applied exactly on
   the truth's own time base — discretised for an input that is linear between samples, starting
   in steady state (``y(t0) = x(t0)``, a trimmed start);
2. a constant bias;
3. sampling at ``sample_rate_hz`` by zero-order hold (the latest truth sample at or before each new
   sample time, as a sample-and-hold would) — or the truth's own samples if ``None``;
4. white Gaussian noise of the given standard deviation, independent from sample to sample.

Everything is in the channel's SI unit (:data:`lab.records.CHANNELS`; load factors in g). The noise
is seeded per channel from ``(seed, channel name)``, so the same seed gives the same record and
adding a channel to the model does not change the noise of the others. Models are off by default
(no noise, bias or lag).
"""
from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy import signal as sps

from lab.errors import RecordError
from lab.records import CHANNELS, FlightRecord

__all__ = ["MeasurementModel", "MEASUREMENT_PRESETS", "first_order_lag"]

_RATES = ("p_rad_s", "q_rad_s", "r_rad_s")
_ANGLES = ("phi_rad", "theta_rad", "psi_rad")
_FLOW = ("alpha_rad", "beta_rad")
_SPEEDS = ("V_tas_m_s", "V_cas_m_s", "V_eas_m_s")
#: Body-axis air velocities, as a flight-test system derives them from airspeed and the vanes
#: (u = V cos α cos β, v = V sin β, w = V sin α cos β): their noise is about V σ_vane.
_BODY_VELOCITIES = ("u_m_s", "v_m_s", "w_m_s")
_LOAD = ("nx", "ny", "nz")
_ACCEL = ("ax_m_s2", "ay_m_s2", "az_m_s2")
_SURFACES = ("elevator_rad", "aileron_rad", "rudder_rad", "tab_rad")

#: Instrumentation levels (1-sigma noise, bias, lag time constant) in SI per channel. Typical of a
#: light research aircraft's flight-test instrumentation: MEMS rate gyros and AHRS attitudes, vane
#: alpha/beta, pitot-static air data with tubing lag, strain-gauge stick force, surface potentiometers.
#: "moderate" adds a vane misalignment and a gyro offset, the biases flight-test analysts most often
#: have to estimate.
MEASUREMENT_PRESETS: dict[str, dict[str, dict[str, float]]] = {
    "none": {"noise_std": {}, "bias": {}, "lag_s": {}},
    "light": {
        "noise_std": {
            **dict.fromkeys(_RATES, 0.002), **dict.fromkeys(_ANGLES, 0.002), **dict.fromkeys(_FLOW, 0.002),
            **dict.fromkeys(_SPEEDS, 0.3), **dict.fromkeys(_BODY_VELOCITIES, 0.15), "mach": 0.001, "h_m": 1.0,
            "hdot_m_s": 0.2,
            **dict.fromkeys(_LOAD, 0.005), **dict.fromkeys(_ACCEL, 0.05),
            **dict.fromkeys(_SURFACES, 0.0005), "throttle": 0.002, "stick_force_N": 1.0,
        },
        "bias": {},
        "lag_s": {**dict.fromkeys(_SPEEDS, 0.05), "h_m": 0.1, "hdot_m_s": 0.2, **dict.fromkeys(_FLOW, 0.02)},
    },
    "moderate": {
        "noise_std": {
            **dict.fromkeys(_RATES, 0.005), **dict.fromkeys(_ANGLES, 0.005), **dict.fromkeys(_FLOW, 0.005),
            **dict.fromkeys(_SPEEDS, 0.5), **dict.fromkeys(_BODY_VELOCITIES, 0.4), "mach": 0.002, "h_m": 3.0,
            "hdot_m_s": 0.5,
            **dict.fromkeys(_LOAD, 0.01), **dict.fromkeys(_ACCEL, 0.1),
            **dict.fromkeys(_SURFACES, 0.001), "throttle": 0.005, "stick_force_N": 2.0,
        },
        "bias": {"alpha_rad": 0.003, "beta_rad": -0.002, "q_rad_s": 0.001, "p_rad_s": -0.001},
        "lag_s": {**dict.fromkeys(_SPEEDS, 0.1), "h_m": 0.2, "hdot_m_s": 0.5, **dict.fromkeys(_FLOW, 0.05)},
    },
}


def first_order_lag(t_s: np.ndarray, x: np.ndarray, tau_s: float) -> np.ndarray:
    """Exact response of ``tau y' + y = x`` to ``x`` sampled at ``t_s``, linear between samples.

    With ``a = exp(-dt / tau)`` and ``c = tau (1 - a) / dt``, each step is exactly
    ``y[k] = a y[k-1] + (1 - c) x[k] + (c - a) x[k-1]``; the filter starts in steady state,
    ``y[0] = x[0]``.

    Parameters
    ----------
    t_s : ndarray
        Sample times [s], strictly increasing (need not be uniform).
    x : ndarray
        Input samples [any unit].
    tau_s : float
        Time constant [s], >= 0 (0 returns ``x``).

    Returns
    -------
    ndarray
        The lagged samples, same unit as ``x``.
    """
    t = np.asarray(t_s, dtype=float)
    x = np.asarray(x, dtype=float)
    if tau_s == 0 or x.size < 2:
        return x.copy()
    dt = np.diff(t)
    if np.allclose(dt, dt[0], rtol=1e-9, atol=0.0):
        a = math.exp(-dt[0] / tau_s)
        c = -math.expm1(-dt[0] / tau_s) * tau_s / dt[0]
        b = np.array([1.0 - c, c - a])
        zi = sps.lfiltic(b, [1.0, -a], y=[x[0]], x=[x[0]])
        y, _ = sps.lfilter(b, [1.0, -a], x, zi=zi)
        return y
    a = np.exp(-dt / tau_s)
    c = -np.expm1(-dt / tau_s) * tau_s / dt
    y = np.empty_like(x)
    y[0] = x[0]
    for k in range(1, x.size):
        y[k] = a[k - 1] * y[k - 1] + (1 - c[k - 1]) * x[k] + (c[k - 1] - a[k - 1]) * x[k - 1]
    return y


def _frozen(d: Mapping | None, what: str, *, allow_negative: bool) -> Mapping[str, float]:
    out = {}
    for ch, v in (d or {}).items():
        if ch not in CHANNELS or ch == "t_s":
            raise RecordError(f"measurement model {what}: {ch!r} is not a canonical channel; channels: "
                              f"{', '.join(c for c in CHANNELS if c != 't_s')}")
        v = float(v)
        if not math.isfinite(v) or (v < 0 and not allow_negative):
            raise RecordError(f"measurement model {what}[{ch}] must be a finite{'' if allow_negative else ', >= 0'} "
                              f"number, got {v!r}")
        out[ch] = v
    return MappingProxyType(out)


@dataclass(frozen=True)
class MeasurementModel:
    """Noise, bias, lag and sampling of flight-test instrumentation (off by default).

    Parameters
    ----------
    noise_std : dict of str to float
        1-sigma white noise per channel [channel SI unit].
    bias : dict of str to float
        Constant offset per channel [channel SI unit].
    lag_s : dict of str to float
        First-order lag time constant per channel [s].
    sample_rate_hz : float, optional
        Output sample rate [Hz] (zero-order hold of the lagged truth); None keeps the truth's samples.
    seed : int
        Noise seed.
    """

    noise_std: Mapping[str, float] = field(default_factory=dict)
    bias: Mapping[str, float] = field(default_factory=dict)
    lag_s: Mapping[str, float] = field(default_factory=dict)
    sample_rate_hz: float | None = None
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "noise_std", _frozen(self.noise_std, "noise_std", allow_negative=False))
        object.__setattr__(self, "bias", _frozen(self.bias, "bias", allow_negative=True))
        object.__setattr__(self, "lag_s", _frozen(self.lag_s, "lag_s", allow_negative=False))
        if self.sample_rate_hz is not None:
            rate = float(self.sample_rate_hz)
            if not (math.isfinite(rate) and rate > 0):
                raise RecordError(f"sample_rate_hz must be > 0 or None, got {self.sample_rate_hz!r}")
            object.__setattr__(self, "sample_rate_hz", rate)
        object.__setattr__(self, "seed", int(self.seed))

    @classmethod
    def preset(cls, name: str, seed: int = 0, sample_rate_hz: float | None = None) -> MeasurementModel:
        """A model from :data:`MEASUREMENT_PRESETS`: ``"none"``, ``"light"`` or ``"moderate"``.

        Raises
        ------
        lab.errors.RecordError
            For an unknown preset name, listing the known ones.
        """
        try:
            p = MEASUREMENT_PRESETS[name]
        except KeyError:
            raise RecordError(f"unknown measurement preset {name!r}; presets: {', '.join(MEASUREMENT_PRESETS)}") from None
        return cls(p["noise_std"], p["bias"], p["lag_s"], sample_rate_hz=sample_rate_hz, seed=seed)

    @property
    def channels(self) -> tuple[str, ...]:
        """Channels the model changes."""
        return tuple(sorted(set(self.noise_std) | set(self.bias) | set(self.lag_s)))

    def describe(self) -> dict:
        """A JSON-able description (stored in the measured record's ``meta["measurement"]``)."""
        return {"noise_std": dict(self.noise_std), "bias": dict(self.bias), "lag_s": dict(self.lag_s),
                "sample_rate_hz": self.sample_rate_hz, "seed": self.seed}

    def _rng(self, channel: str) -> np.random.Generator:
        return np.random.default_rng([self.seed, zlib.crc32(channel.encode())])

    def apply(self, record: FlightRecord, *, strict: bool = False) -> FlightRecord:
        """The measured record: lag, bias, sampling and noise applied to ``record``.

        Parameters
        ----------
        record : FlightRecord
            The truth.
        strict : bool
            If True, every channel of the model must be in the record; otherwise channels the record
            lacks are skipped and listed in ``meta["measurement"]["skipped_channels"]``.

        Returns
        -------
        FlightRecord
            A new record; channels the model does not name are sampled but otherwise unchanged.

        Raises
        ------
        lab.errors.MissingChannelsError
            With ``strict``, for model channels the record lacks.
        """
        if strict:
            record.require(*self.channels)
        skipped = [c for c in self.channels if c not in record]
        t = record.t_s
        frame = record.to_frame()
        for ch in self.lag_s:
            if ch in frame.columns and self.lag_s[ch] > 0:
                frame[ch] = first_order_lag(t, frame[ch].to_numpy(dtype=float), self.lag_s[ch])
        for ch, b in self.bias.items():
            if ch in frame.columns:
                frame[ch] = frame[ch].to_numpy(dtype=float) + b
        meta = dict(record.meta)
        meta["measurement"] = {**self.describe(), "skipped_channels": skipped}
        measured = FlightRecord(frame, meta)
        if self.sample_rate_hz is not None:
            measured = measured.resample(self.sample_rate_hz, method="zoh")
        frame = measured.to_frame()
        for ch in sorted(self.noise_std):
            if ch in frame.columns and self.noise_std[ch] > 0:
                frame[ch] = frame[ch].to_numpy(dtype=float) + self._rng(ch).normal(0.0, self.noise_std[ch], len(frame))
        return FlightRecord(frame, measured.meta)

