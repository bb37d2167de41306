"""The rotary pitch gust, reconstructed from the record: a measured disturbance for equation error.

In turbulence the air-data form of equation error (:mod:`lab.ident.equation_error`) regresses the
specific force on the *air-relative* velocities, so the linear gusts no longer bias it. What is
left is the rotary gust: the gust's gradient along the aircraft, which the pitch damping sees as a
pitch rate ``q_g`` that no sensor at the cg measures. In the MIL-F-8785C model (Dryden form, as
JSBSim flies it; MIL-F-8785C §3.7.3, and Etkin, *Dynamics of Atmospheric Flight*, §13.5) it is the
vertical gust's rate over the airspeed, lagged by 4b/(πV), the time the air takes to travel 4/π
spans:

    q_g(s) = (s / V) / (1 + (4 b / (π V)) s) · w_g(s).

The vertical gust's rate ``ẇ_g`` *is* measured, as the difference of two accelerations: the
aircraft's own, from the accelerometer and the kinematics (``ẇ = f_z + g cos θ cos φ + q u − p v``,
body axes, z down), and that of the air-relative velocity the vanes give (``d/dt (V α)``). So

    q̂_g = F(s) (ẇ_inertial − ẇ_air) / V,   F(s) = 1 / (1 + (4 b / (π V)) s),

from the record alone (the span ``b`` from the record's geometry or given). Measured on the
campaign's phugoid records in light turbulence (480 Hz flown, 10 Hz recorded): correlation with
JSBSim's own ``q_g`` 0.86-0.92 in magnitude, regression gain 0.84-0.94 (flown at 120 Hz the
correlation is 0.65). Its sign is JSBSim's since the lab points the turbulence's axes along the
heading (:func:`lab.flight.fly._align_turbulence_axes`; measured +0.87, gain +0.97 on the c172p);
before, it followed the sign of the trim's round-off wind and differed between the aircraft.

Regressed as a measured disturbance (``equation_error(..., disturbances=["q_g"])``; its
coefficients are not part of the model) it takes out much of the rotary gust's effect on the
phugoid — and yet it is **not** the pipeline's default, because the intervals shrink faster than
the errors. Least squares on the campaign's records, seeds from 1000:

* jetstream, turbulence alone (10 seeds): ω_n +0.98 ± 0.97 %, ζ −0.0027 ± 0.0038 without it;
  +0.37 ± 0.84 %, ζ −0.0041 ± 0.0031 with it; with JSBSim's true ``q_g``, +0.37 ± 0.82 %;
* jetstream, light (instrumentation too, 60 seeds): +0.81 ± 1.04 %, ζ −0.0032 ± 0.0038, intervals
  52/60; with it +0.50 ± 0.97 %, ζ −0.0045 ± 0.0032, **29/60**;
* c172p, light (60 seeds): +0.39 ± 0.95 %, ζ +0.0008 ± 0.0035, 48/60; with it +0.44 ± 0.68 %,
  ζ +0.0013 ± 0.0034, 44/60 (true ``q_g``: +0.45 ± 0.61 %, 38/60).

(Those were flown with the turbulence's axes as the round-off left them: against the heading on
the c172p, along it on the jetstream. With them along the heading, seeds 1000-1029: c172p
+0.76 ± 1.08 %, 22/30 without it, +0.41 ± 1.06 %, 21/30 with it, +0.31 ± 1.06 %, 20/30 with the
true ``q_g``; jetstream with its refined propeller tables +0.59 ± 0.91 %, 27/30, +0.23 ± 0.90 %,
21/30 and −0.12 ± 1.06 %, 20/30.)

Pure numpy/scipy: no simulator.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter, savgol_filter

from lab.errors import InsufficientDataError, RecordError
from lab.ident.equation_error import _uniform_dt
from lab.units import G0_M_S2

__all__ = ["ROTARY_PITCH_GUST_CHANNEL", "ROTARY_PITCH_GUST_NEEDS", "rotary_pitch_gust_estimate",
           "with_rotary_pitch_gust", "record_span_m", "GUST_RATE_WINDOW_S"]

#: Canonical channel of the reconstructed rotary pitch gust [rad/s].
ROTARY_PITCH_GUST_CHANNEL = "q_gust_est_rad_s"
#: Channels the reconstruction needs (``p_rad_s``, ``v_m_s`` and ``phi_rad`` are used when present).
ROTARY_PITCH_GUST_NEEDS = ("az_m_s2", "theta_rad", "q_rad_s", "u_m_s", "w_m_s", "V_tas_m_s")
#: Savitzky-Golay window (cubic) of the air-relative ẇ [s]; at least five samples.
GUST_RATE_WINDOW_S = 0.5


def record_span_m(record) -> float | None:
    """The wing span [m] in the record's metadata (``geometry.b_m``, as the lab's records carry
    it), or None."""
    meta = getattr(record, "meta", None) or {}
    b = (meta.get("geometry") or {}).get("b_m") if isinstance(meta, dict) else None
    try:
        b = float(b)
    except (TypeError, ValueError):
        return None
    return b if math.isfinite(b) and b > 0 else None


def rotary_pitch_gust_estimate(record, span_m: float, *, window_s: float = GUST_RATE_WINDOW_S) -> np.ndarray:
    """The rotary pitch gust ``q̂_g`` [rad/s] at each sample of ``record`` (module notes).

    ``span_m``: the wing span [m], for the gust-gradient lag ``4 b / (π V)``. Needs the channels
    :data:`ROTARY_PITCH_GUST_NEEDS`, uniformly sampled."""
    for what, value in (("the wing span span_m [m]", span_m), ("the ẇ window window_s [s]", window_s)):
        try:
            ok = math.isfinite(float(value)) and float(value) > 0
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise RecordError(f"the rotary gust's reconstruction needs {what}, finite and positive; got {value!r}")
    span_m, window_s = float(span_m), float(window_s)
    record.require(*ROTARY_PITCH_GUST_NEEDS)
    t = np.asarray(record.t_s, float)
    if t.size < 5:
        raise InsufficientDataError(f"the rotary gust's reconstruction needs at least 5 samples, the record has {t.size}")
    dt = _uniform_dt(t, "the rotary gust's reconstruction")

    def ch(name, default=0.0):
        if name not in record:
            return np.full(t.size, default)
        x = np.asarray(record[name], float)
        if not np.all(np.isfinite(x)):
            raise RecordError(f"channel {name} holds NaN or infinite samples: the rotary gust cannot be reconstructed "
                              "through them (take a segment without them)")
        return x

    V = ch("V_tas_m_s")
    if np.min(V) <= 0:
        raise RecordError("V_tas_m_s holds non-positive samples: the rotary gust's reconstruction divides by the airspeed")
    wdot_inertial = (ch("az_m_s2") + G0_M_S2 * np.cos(ch("theta_rad")) * np.cos(ch("phi_rad"))
                     + ch("q_rad_s") * ch("u_m_s") - ch("p_rad_s") * ch("v_m_s"))
    win = max(5, int(round(window_s / dt)) | 1)
    if win > t.size:
        win = t.size if t.size % 2 else t.size - 1
    wdot_air = savgol_filter(ch("w_m_s"), win, 3, deriv=1, delta=dt)
    x = (wdot_inertial - wdot_air) / V
    tau = 4.0 * span_m / (math.pi * float(np.mean(V)))
    a = 1.0 - math.exp(-dt / tau)
    y, _ = lfilter([a], [1.0, -(1.0 - a)], x, zi=[(1.0 - a) * x[0]])
    return y


def with_rotary_pitch_gust(record, span_m: float | None = None):
    """``record`` with :data:`ROTARY_PITCH_GUST_CHANNEL` added (``span_m`` default: the record's
    geometry). Returned unchanged when it already has the channel; None when the span is not known
    or a needed channel is missing (the caller says so)."""
    if ROTARY_PITCH_GUST_CHANNEL in record:
        return record
    b = span_m if span_m is not None else record_span_m(record)
    if b is None or any(c not in record for c in ROTARY_PITCH_GUST_NEEDS):
        return None
    frame = record.to_frame()
    frame[ROTARY_PITCH_GUST_CHANNEL] = rotary_pitch_gust_estimate(record, b)
    return type(record)(frame, record.meta)
