"""Input signals for flight-test manoeuvres: steps, pulses, doublets, 3-2-1-1, sweeps, multisines.

Every signal is an immutable object and a pure function of time: ``signal(t_s)`` gives the input at
``t_s`` [s] (a float for a scalar, an array of the same shape for an array). Signals compose:
``a + b`` (a :class:`SumSignal`), ``2.0 * a``, ``-a`` (a :class:`ScaledSignal`) and
``a.delayed(dt_s)``. ``describe()`` gives a JSON-able dict that :func:`signal_from_dict` turns back
into an equal signal, so a record's metadata says exactly what was flown.

Amplitudes are in the physical unit of the channel the signal drives: [rad] for control surfaces
(elevator, aileron, rudder, tab, as perturbations from trim with the lab's sign conventions, see
:mod:`lab.records`) and a fraction of full travel [-] for the throttle.

Intervals are half-open: a pulse of width ``w`` starting at ``s`` is on for ``s <= t < s + w``.

References
----------
E. A. Morelli, V. Klein, *Aircraft System Identification: Theory and Practice*, 2nd ed., ch. 9
(input design: doublets, 3-2-1-1, sweeps, multisines).
M. R. Schroeder, "Synthesis of low-peak-factor signals and binary sequences with low
autocorrelation", IEEE Trans. Inf. Theory 16 (1970) 85-89.
E. Van der Ouderaa, J. Schoukens, J. Renneboog, "Peak factor minimization using a time-frequency
domain swapping algorithm", IEEE Trans. Instrum. Meas. 37 (1988) 145-147.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from scipy import optimize

from lab.errors import SignalError, finite_number
from lab.units import DEG_TO_RAD

__all__ = [
    "Signal", "Zero", "Step", "Pulse", "Doublet", "Multistep3211", "Sweep", "Multisine",
    "SumSignal", "ScaledSignal", "HoldWindow", "signal_from_dict",
    "INPUT_CHANNELS", "INPUT_CHANNEL_UNITS", "SIGNAL_KINDS", "parse_input_spec",
]

#: The control inputs a manoeuvre can drive.
INPUT_CHANNELS: tuple[str, ...] = ("elevator", "aileron", "rudder", "throttle", "tab")

#: Physical unit of a signal's amplitude on each input channel.
INPUT_CHANNEL_UNITS: dict[str, str] = {
    "elevator": "rad", "aileron": "rad", "rudder": "rad", "throttle": "1", "tab": "rad",
}

_REGISTRY: dict[str, type[Signal]] = {}


def _finite(name: str, value: Any) -> float:
    return finite_number(value, name, SignalError)


def _positive(name: str, value: Any) -> float:
    return finite_number(value, name, SignalError, positive=True)


class Signal:
    """An input signal: an immutable, pure function of time.

    Subclasses implement ``_eval(t)`` on a float ndarray, ``start_s``, ``end_s`` and ``describe``.

    Attributes
    ----------
    start_s : float
        Time [s] before which the signal is identically zero.
    end_s : float
        Time [s] after which the signal is identically zero or constant (``math.inf`` if never).
    """

    #: The ``kind`` key of :meth:`describe` and :func:`signal_from_dict`.
    signal_kind: ClassVar[str] = ""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        name = cls.__dict__.get("signal_kind")
        if name:
            _REGISTRY[name] = cls

    # -- evaluation -------------------------------------------------------------------------
    def __call__(self, t_s):
        """Value of the signal at ``t_s`` [s]: a float for a scalar, else an array of its shape."""
        t = np.asarray(t_s, dtype=float)
        y = np.asarray(self._eval(np.atleast_1d(t)), dtype=float).reshape(t.shape)
        return float(y) if t.ndim == 0 else y

    def _eval(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- composition ------------------------------------------------------------------------
    def __add__(self, other):
        if isinstance(other, Signal):
            return SumSignal((self, other))
        return NotImplemented

    def __radd__(self, other):
        if isinstance(other, (int, float)) and other == 0:   # lets sum() work
            return self
        return NotImplemented

    def __sub__(self, other):
        if isinstance(other, Signal):
            return SumSignal((self, -other))
        return NotImplemented

    def __mul__(self, gain):
        if isinstance(gain, Signal) or not np.isscalar(gain):
            return NotImplemented
        return ScaledSignal(self, gain)

    __rmul__ = __mul__

    def __neg__(self):
        return ScaledSignal(self, -1.0)

    def delayed(self, dt_s: float) -> Signal:
        """The same signal ``dt_s`` [s] later (negative: earlier)."""
        dt = _finite("dt_s", dt_s)
        return dataclasses.replace(self, start_s=self.start_s + dt)

    # -- description ------------------------------------------------------------------------
    def describe(self) -> dict:
        """A JSON-able dict with ``kind`` and the constructor arguments; see :func:`signal_from_dict`."""
        out: dict[str, Any] = {"kind": self.signal_kind}
        for f in dataclasses.fields(self):
            if f.init:
                value = getattr(self, f.name)
                out[f.name] = list(value) if isinstance(value, tuple) else value
        return out


def signal_from_dict(d: dict) -> Signal:
    """Rebuild a signal from its :meth:`Signal.describe` dict.

    Raises
    ------
    lab.errors.SignalError
        For an unknown ``kind`` or arguments the signal does not take.
    """
    if not isinstance(d, dict) or "kind" not in d:
        raise SignalError(f"a signal description is a dict with a 'kind' key, got {d!r}")
    args = dict(d)
    kind = args.pop("kind")
    try:
        cls = _REGISTRY[kind]
    except KeyError:
        raise SignalError(f"unknown signal kind {kind!r}; known kinds: {', '.join(sorted(_REGISTRY))}") from None
    return cls._from_args(args)


@dataclass(frozen=True)
class Zero(Signal):
    """The zero input."""

    signal_kind: ClassVar[str] = "zero"

    @property
    def start_s(self) -> float:
        return 0.0

    @property
    def end_s(self) -> float:
        return 0.0

    def _eval(self, t):
        return np.zeros_like(t)

    def delayed(self, dt_s):
        _finite("dt_s", dt_s)
        return self

    @classmethod
    def _from_args(cls, args):
        return _construct(cls, args)


@dataclass(frozen=True)
class HoldWindow(Signal):
    """The time a pilot's feedback hold flies a channel (:class:`lab.flight.fly.BankHold`): zero
    itself (the hold's command is added by :func:`lab.flight.fly.fly`), it records in the flight's
    ``meta["inputs"]`` when the pilot's input starts and ends, so that the free response after it
    is found as after any other input.

    Parameters
    ----------
    start_s, end_s : float
        When the hold takes and releases the channel [s].
    description : str
        What the hold does (e.g. ``"bank held at 15 deg"``).
    """

    start_s: float
    end_s: float
    description: str = ""
    signal_kind: ClassVar[str] = "hold"

    def __post_init__(self):
        object.__setattr__(self, "start_s", _finite("start_s", self.start_s))
        object.__setattr__(self, "end_s", _finite("end_s", self.end_s))
        if not self.end_s >= self.start_s:
            raise SignalError(f"a hold window ends after it starts, got [{self.start_s}, {self.end_s}] s")

    def _eval(self, t):
        return np.zeros_like(t)

    def delayed(self, dt_s):
        dt = _finite("dt_s", dt_s)
        return dataclasses.replace(self, start_s=self.start_s + dt, end_s=self.end_s + dt)

    @classmethod
    def _from_args(cls, args):
        return _construct(cls, args)


def _construct(cls, args: dict):
    try:
        return cls(**args)
    except TypeError as exc:
        names = [f.name for f in dataclasses.fields(cls) if f.init]
        raise SignalError(f"bad arguments for a {cls.signal_kind!r} signal ({exc}); it takes: {', '.join(names)}") from None


class _Primitive(Signal):
    @classmethod
    def _from_args(cls, args):
        return _construct(cls, args)


@dataclass(frozen=True)
class Step(_Primitive):
    """A step of ``amplitude`` at ``start_s``.

    Parameters
    ----------
    amplitude : float
        Step height [channel unit: rad, or fraction for the throttle].
    start_s : float
        Time of the step [s].
    """

    amplitude: float
    start_s: float = 0.0
    signal_kind: ClassVar[str] = "step"

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _finite("amplitude", self.amplitude))
        object.__setattr__(self, "start_s", _finite("start_s", self.start_s))

    @property
    def end_s(self) -> float:
        return self.start_s

    def _eval(self, t):
        return np.where(t >= self.start_s, self.amplitude, 0.0)


@dataclass(frozen=True)
class _Blocks(_Primitive):
    """Piecewise-constant signal: consecutive blocks of ``levels[i] * amplitude`` of ``widths[i] * unit``."""

    def _blocks_widths(self) -> tuple[tuple[tuple[float, float], ...], float]:  # pragma: no cover
        """((level, width in units), ...), unit width [s]."""
        raise NotImplementedError

    @property
    def end_s(self) -> float:
        levels, unit = self._blocks_widths()
        return self.start_s + sum(w for _, w in levels) * unit

    def _eval(self, t):
        out = np.zeros_like(t)
        blocks, unit = self._blocks_widths()
        edge = self.start_s
        for level, width in blocks:
            nxt = edge + width * unit
            out[(t >= edge) & (t < nxt)] = level * self.amplitude
            edge = nxt
        return out


@dataclass(frozen=True)
class Pulse(_Blocks):
    """A rectangular pulse: ``amplitude`` for ``start_s <= t < start_s + width_s``.

    Parameters
    ----------
    amplitude : float
        Pulse height [channel unit].
    start_s : float
        Start [s].
    width_s : float
        Duration [s], > 0.
    """

    amplitude: float
    start_s: float
    width_s: float
    signal_kind: ClassVar[str] = "pulse"

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _finite("amplitude", self.amplitude))
        object.__setattr__(self, "start_s", _finite("start_s", self.start_s))
        object.__setattr__(self, "width_s", _positive("width_s", self.width_s))

    def _blocks_widths(self):
        return ((1.0, 1.0),), self.width_s


@dataclass(frozen=True)
class Doublet(_Blocks):
    """A doublet: ``+amplitude`` for ``width_s``, then ``-amplitude`` for ``width_s``.

    Its integral is zero, so it leaves the aircraft near its trim state. Best excites a mode of
    natural frequency about ``1.5 / (2 width_s)`` [Hz] (Morelli & Klein, ch. 9).

    Parameters
    ----------
    amplitude : float
        Height of each half [channel unit].
    start_s : float
        Start [s].
    width_s : float
        Duration of each half [s], > 0.
    """

    amplitude: float
    start_s: float
    width_s: float
    signal_kind: ClassVar[str] = "doublet"

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _finite("amplitude", self.amplitude))
        object.__setattr__(self, "start_s", _finite("start_s", self.start_s))
        object.__setattr__(self, "width_s", _positive("width_s", self.width_s))

    def _blocks_widths(self):
        return ((1.0, 1.0), (-1.0, 1.0)), self.width_s


@dataclass(frozen=True)
class Multistep3211(_Blocks):
    """The 3-2-1-1 multistep: +a for 3 units, -a for 2, +a for 1, -a for 1 (7 units in all).

    Parameters
    ----------
    amplitude : float
        Height of each step [channel unit].
    start_s : float
        Start [s].
    unit_width_s : float
        Duration of one unit [s], > 0.
    """

    amplitude: float
    start_s: float
    unit_width_s: float
    signal_kind: ClassVar[str] = "3211"

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _finite("amplitude", self.amplitude))
        object.__setattr__(self, "start_s", _finite("start_s", self.start_s))
        object.__setattr__(self, "unit_width_s", _positive("unit_width_s", self.unit_width_s))

    def _blocks_widths(self):
        return ((1.0, 3.0), (-1.0, 2.0), (1.0, 1.0), (-1.0, 1.0)), self.unit_width_s


@dataclass(frozen=True)
class Sweep(_Primitive):
    """A phase-continuous frequency sweep (chirp) ``a w(tau) sin(phi(tau))``, ``tau = t - start_s``.

    Linear: ``f(tau) = f0 + (f1 - f0) tau / T``, ``phi = 2 pi (f0 tau + (f1 - f0) tau^2 / (2 T))``.
    Log (exponential): ``f(tau) = f0 k^(tau/T)`` with ``k = f1 / f0``,
    ``phi = 2 pi f0 T (k^(tau/T) - 1) / ln k``. The sweep starts at zero (``phi(0) = 0``) and is
    zero outside ``start_s <= t <= start_s + duration_s``. ``w`` is a raised-cosine taper over the
    first and last ``taper_s`` seconds (1 in between; no taper if ``taper_s = 0``).

    Parameters
    ----------
    amplitude : float
        Peak value [channel unit].
    f_start_hz, f_end_hz : float
        Frequency at the start and at the end [Hz], > 0 (either order: a sweep may go down).
    duration_s : float
        Sweep duration T [s], > 0.
    start_s : float
        Start [s].
    kind : {"linear", "log"}
        Frequency law.
    taper_s : float
        Length of the cosine taper at each end [s], ``0 <= taper_s <= duration_s / 2``.
    """

    amplitude: float
    f_start_hz: float
    f_end_hz: float
    duration_s: float
    start_s: float = 0.0
    kind: str = "linear"
    taper_s: float = 0.0
    signal_kind: ClassVar[str] = "sweep"

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _finite("amplitude", self.amplitude))
        object.__setattr__(self, "f_start_hz", _positive("f_start_hz", self.f_start_hz))
        object.__setattr__(self, "f_end_hz", _positive("f_end_hz", self.f_end_hz))
        object.__setattr__(self, "duration_s", _positive("duration_s", self.duration_s))
        object.__setattr__(self, "start_s", _finite("start_s", self.start_s))
        object.__setattr__(self, "taper_s", _finite("taper_s", self.taper_s))
        if self.kind not in ("linear", "log"):
            raise SignalError(f"sweep kind must be 'linear' or 'log', got {self.kind!r}")
        if not 0.0 <= self.taper_s <= self.duration_s / 2:
            raise SignalError(f"taper_s must be in [0, duration_s / 2 = {self.duration_s / 2:g}] s, got {self.taper_s!r}")

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    def describe(self) -> dict:
        # the frequency law is written as "law": "kind" names the signal type in every description
        out = super().describe()
        out["kind"] = self.signal_kind
        out["law"] = self.kind
        return out

    @classmethod
    def _from_args(cls, args):
        args = dict(args)
        if "law" in args:
            args["kind"] = args.pop("law")
        return _construct(cls, args)

    def instantaneous_frequency_hz(self, t_s):
        """Instantaneous frequency ``dphi/dt / (2 pi)`` [Hz] at ``t_s`` [s] (NaN outside the sweep)."""
        t = np.asarray(t_s, dtype=float)
        tau = t - self.start_s
        x = tau / self.duration_s
        if self.kind == "linear":
            f = self.f_start_hz + (self.f_end_hz - self.f_start_hz) * x
        else:
            f = self.f_start_hz * (self.f_end_hz / self.f_start_hz) ** x
        f = np.where((tau >= 0) & (tau <= self.duration_s), f, np.nan)
        return float(f) if t.ndim == 0 else f

    def _phase_rad(self, tau):
        f0, f1, T = self.f_start_hz, self.f_end_hz, self.duration_s
        if self.kind == "linear":
            return 2 * np.pi * (f0 * tau + (f1 - f0) * tau**2 / (2 * T))
        k = f1 / f0
        if math.isclose(k, 1.0, rel_tol=0.0, abs_tol=1e-12):
            return 2 * np.pi * f0 * tau
        return 2 * np.pi * f0 * T * np.expm1(tau / T * math.log(k)) / math.log(k)

    def _eval(self, t):
        tau = t - self.start_s
        inside = (tau >= 0) & (tau <= self.duration_s)
        tau_c = np.clip(tau, 0.0, self.duration_s)
        y = self.amplitude * np.sin(self._phase_rad(tau_c))
        if self.taper_s > 0:
            edge = np.minimum(tau_c, self.duration_s - tau_c)
            w = np.where(edge < self.taper_s, 0.5 * (1 - np.cos(np.pi * edge / self.taper_s)), 1.0)
            y = y * w
        return np.where(inside, y, 0.0)


_PHASE_METHODS = ("schroeder", "min_peak_factor", "random")


@dataclass(frozen=True)
class Multisine(_Primitive):
    """A sum of harmonic cosines with equal amplitudes and low peak factor (Morelli & Klein, ch. 9).

    ``x(tau) = A sum_k cos(2 pi f_k tau + phi_k)`` for ``0 <= tau = t - start_s <= duration_s`` and 0
    outside. Each ``f_k`` must be a whole multiple of ``1 / duration_s`` so the signal is periodic over
    the duration; the scale ``A`` makes ``max |x|`` over the period equal to ``amplitude``.

    Phases:

    - ``"schroeder"``: ``phi_k = -pi k (k - 1) / N``, k = 1..N (Schroeder 1970), a low peak factor in
      closed form;
    - ``"min_peak_factor"``: starting from Schroeder's phases (and two random sets drawn with
      ``seed``), the time-frequency clipping iteration of Van der Ouderaa et al. (as used by Morelli),
      then a gradient polish of a high p-norm of the signal; keeps the best, which is never worse than
      Schroeder's;
    - ``"random"``: uniform random phases drawn with ``seed``;
    - an array of N phases [rad], used as given.

    For the computed phases, the signal is finally shifted in time (each phase advanced by
    ``2 pi f_k tau_0``) so that it starts at a zero crossing: the input then begins without a jump;
    the shift changes neither the spectrum's magnitude nor the peak factor.

    Parameters
    ----------
    amplitude : float
        Peak of the sum, ``max |x|`` [channel unit].
    frequencies_hz : sequence of float
        The N component frequencies [Hz], distinct, > 0, whole multiples of ``1 / duration_s``.
    duration_s : float
        Period and duration T [s].
    start_s : float
        Start [s].
    phases : {"schroeder", "min_peak_factor", "random"} or sequence of float
        Phase choice, see above.
    seed : int
        Seed for ``"random"`` and the random restarts of ``"min_peak_factor"``.
    resolved_phases_rad : sequence of float, optional
        Precomputed phases for a named ``phases`` method, as written by :meth:`describe`, so that
        rebuilding a signal does not optimise again. Not checked against the method.
    """

    amplitude: float
    frequencies_hz: tuple[float, ...]
    duration_s: float
    start_s: float = 0.0
    phases: Any = "schroeder"
    seed: int = 0
    resolved_phases_rad: tuple[float, ...] | None = field(default=None, compare=False, repr=False)
    _harmonics: np.ndarray = field(init=False, compare=False, repr=False)
    _phases_rad: np.ndarray = field(init=False, compare=False, repr=False)
    _scale: float = field(init=False, compare=False, repr=False)
    signal_kind: ClassVar[str] = "multisine"

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("amplitude", _finite("amplitude", self.amplitude))
        set_("duration_s", _positive("duration_s", self.duration_s))
        set_("start_s", _finite("start_s", self.start_s))
        try:
            set_("seed", int(self.seed))
        except (TypeError, ValueError):
            raise SignalError(f"seed must be an integer, got {self.seed!r}") from None
        try:
            freqs = np.atleast_1d(np.asarray(self.frequencies_hz, dtype=float))
        except (TypeError, ValueError):
            raise SignalError(f"frequencies_hz must be a list of numbers [Hz], got {self.frequencies_hz!r}") from None
        if freqs.ndim != 1 or freqs.size == 0:
            raise SignalError("frequencies_hz must be a non-empty list of frequencies [Hz]")
        if not np.all(np.isfinite(freqs)) or np.any(freqs <= 0):
            raise SignalError(f"frequencies_hz must be finite and > 0, got {freqs.tolist()}")
        harmonics = np.rint(freqs * self.duration_s).astype(int)
        bad = np.abs(freqs * self.duration_s - harmonics) > 1e-6 * np.maximum(1, harmonics)
        if np.any(bad):
            f = freqs[bad][0]
            raise SignalError(
                f"multisine frequency {f:g} Hz is not a whole multiple of 1/duration_s = {1 / self.duration_s:g} Hz, so "
                f"the signal would not be periodic over {self.duration_s:g} s; nearest: "
                f"{max(1, round(f * self.duration_s)) / self.duration_s:g} Hz (Multisine.band picks them for you)")
        if np.any(harmonics < 1) or len(set(harmonics.tolist())) != harmonics.size:
            raise SignalError(f"multisine frequencies must be distinct harmonics >= 1/duration_s, got {freqs.tolist()}")
        set_("frequencies_hz", tuple(float(f) for f in freqs))
        set_("_harmonics", harmonics)
        n = harmonics.size

        if isinstance(self.phases, str):
            if self.phases not in _PHASE_METHODS:
                raise SignalError(f"multisine phases must be one of {', '.join(_PHASE_METHODS)} or an array of "
                                  f"{n} phases [rad], got {self.phases!r}")
            if self.resolved_phases_rad is not None:
                phases = np.asarray(self.resolved_phases_rad, dtype=float)
                if phases.shape != (n,):
                    raise SignalError(f"resolved_phases_rad needs {n} phases, got {phases.shape}")
            else:
                phases = _design_phases(harmonics, self.phases, self.seed)
            set_("resolved_phases_rad", tuple(float(p) for p in phases))
        else:
            phases = np.asarray(self.phases, dtype=float)
            if phases.shape != (n,) or not np.all(np.isfinite(phases)):
                raise SignalError(f"multisine phases array must hold {n} finite phases [rad], got {self.phases!r}")
            set_("phases", tuple(float(p) for p in phases))
            set_("resolved_phases_rad", None)
        set_("_phases_rad", phases)
        peak = _peak_abs(harmonics, phases)
        set_("_scale", self.amplitude / peak)

    @classmethod
    def band(cls, amplitude: float, f_min_hz: float, f_max_hz: float, duration_s: float, start_s: float = 0.0,
             phases: Any = "min_peak_factor", seed: int = 0) -> Multisine:
        """A multisine with every harmonic of ``1 / duration_s`` in ``[f_min_hz, f_max_hz]`` [Hz].

        Raises
        ------
        lab.errors.SignalError
            If the band holds no harmonic (widen it or lengthen ``duration_s``).
        """
        T = _positive("duration_s", duration_s)
        lo, hi = _positive("f_min_hz", f_min_hz), _positive("f_max_hz", f_max_hz)
        if hi < lo:
            raise SignalError(f"f_max_hz ({hi:g}) must be >= f_min_hz ({lo:g})")
        k = np.arange(math.ceil(lo * T - 1e-9), math.floor(hi * T + 1e-9) + 1)
        k = k[k >= 1]
        if k.size == 0:
            raise SignalError(f"no harmonic of 1/duration_s = {1 / T:g} Hz lies in [{lo:g}, {hi:g}] Hz; widen the band "
                              "or lengthen duration_s")
        return cls(amplitude, tuple(k / T), T, start_s=start_s, phases=phases, seed=seed)

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    @property
    def phases_rad(self) -> np.ndarray:
        """The phases in use [rad], one per frequency."""
        return self._phases_rad.copy()

    @property
    def component_amplitude(self) -> float:
        """Amplitude of each cosine component [channel unit]."""
        return self._scale

    @property
    def relative_peak_factor(self) -> float:
        """``max |x| / (rms(x) sqrt 2)`` over the period [-]: 1 for a single sinusoid."""
        rms = self._scale * math.sqrt(self._harmonics.size / 2.0)
        return abs(self.amplitude) / (rms * math.sqrt(2.0)) if self.amplitude else float("nan")

    def periodic(self, t_s):
        """The unbounded periodic extension of the signal at ``t_s`` [s] (not zero outside)."""
        t = np.asarray(t_s, dtype=float)
        y = self._scale * _synth(self._harmonics, self._phases_rad, (t - self.start_s) / self.duration_s)
        return float(y) if t.ndim == 0 else y

    def _eval(self, t):
        tau = t - self.start_s
        inside = (tau >= 0) & (tau <= self.duration_s)
        y = self._scale * _synth(self._harmonics, self._phases_rad, tau / self.duration_s)
        return np.where(inside, y, 0.0)

    def describe(self) -> dict:
        out = {"kind": self.signal_kind, "amplitude": self.amplitude, "frequencies_hz": list(self.frequencies_hz),
               "duration_s": self.duration_s, "start_s": self.start_s,
               "phases": self.phases if isinstance(self.phases, str) else list(self.phases), "seed": self.seed}
        if self.resolved_phases_rad is not None:
            out["resolved_phases_rad"] = list(self.resolved_phases_rad)
        return out


def _synth(harmonics: np.ndarray, phases: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``sum_k cos(2 pi h_k x + phi_k)`` with ``x`` the time in periods; chunks to bound memory."""
    x = np.asarray(x, dtype=float)
    flat = x.reshape(-1)
    out = np.empty_like(flat)
    step = max(1, 2_000_000 // max(1, harmonics.size))
    for i in range(0, flat.size, step):
        xs = flat[i:i + step, None]
        # reduce h*x mod 1 first so that large times keep full precision
        arg = np.mod(harmonics[None, :] * xs, 1.0)
        out[i:i + step] = np.cos(2 * np.pi * arg + phases[None, :]).sum(axis=1)
    return out.reshape(x.shape)


def _grid_size(harmonics: np.ndarray) -> int:
    return int(2 ** math.ceil(math.log2(max(256, 32 * int(harmonics.max())))))


def _grid(harmonics: np.ndarray, phases: np.ndarray, n: int) -> np.ndarray:
    """``sum_k cos(2 pi h_k m / n + phi_k)`` for m = 0..n-1, by inverse FFT."""
    spec = np.zeros(n // 2 + 1, dtype=complex)
    spec[harmonics] = np.exp(1j * phases) * (n / 2.0)
    return np.fft.irfft(spec, n)


def _peak_abs(harmonics: np.ndarray, phases: np.ndarray) -> float:
    """``max |x|`` over one period of the unit-amplitude sum, refined beyond the grid."""
    n = _grid_size(harmonics)
    x = np.abs(_grid(harmonics, phases, n))
    best = float(x.max())
    candidates = np.argsort(x)[-8:]
    f = lambda s: -abs(float(_synth(harmonics, phases, np.array([s]))[0]))  # noqa: E731
    for m in candidates:
        if x[m] < 0.95 * best:
            continue
        res = optimize.minimize_scalar(f, bounds=((m - 1) / n, (m + 1) / n), method="bounded",
                                       options={"xatol": 1e-12 / n})
        best = max(best, -float(res.fun))
    return best


def _crest(harmonics, phases, n) -> float:
    return float(np.abs(_grid(harmonics, phases, n)).max())


def _schroeder_phases(n: int) -> np.ndarray:
    k = np.arange(1, n + 1)
    return np.mod(-np.pi * k * (k - 1) / n, 2 * np.pi)


def _clip_iteration(harmonics, phases, n_grid, iterations=120):
    """Van der Ouderaa's time-frequency swapping: clip the peaks, keep the new phases."""
    best, best_peak = phases, _crest(harmonics, phases, n_grid)
    for i in range(iterations):
        x = _grid(harmonics, phases, n_grid)
        peak = np.abs(x).max()
        level = peak * (0.9 if i < iterations // 2 else 0.97)
        phases = np.angle(np.fft.rfft(np.clip(x, -level, level))[harmonics])
        p = _crest(harmonics, phases, n_grid)
        if p < best_peak:
            best, best_peak = phases, p
    return best


def _pnorm_polish(harmonics, phases, n_grid, p_values=(16, 64, 256)):
    """Minimise log(mean(x^p))/p (a smooth stand-in for max |x|) over the phases, gradient by FFT."""
    for p in p_values:
        def fun(ph):
            x = _grid(harmonics, ph, n_grid)
            peak = np.abs(x).max()
            xn = x / peak
            s = np.mean(xn**p)
            g = np.fft.fft(xn ** (p - 1))[harmonics]
            # d x[m] / d phi_k = -sin(2 pi h_k m / n + phi_k); sum_m g[m] sin(..) = Im(e^{j phi} conj G_k)
            grad = -np.imag(np.exp(1j * ph) * np.conj(g)) / (peak * n_grid * s)
            return math.log(s) / p + math.log(peak), grad
        res = optimize.minimize(fun, phases, jac=True, method="L-BFGS-B", options={"maxiter": 300})
        phases = res.x
    return phases


def _shift_to_zero_crossing(harmonics, phases) -> np.ndarray:
    """Advance the phases so the signal starts at an upward zero crossing."""
    n = _grid_size(harmonics)
    x = _grid(harmonics, phases, n)
    ups = np.nonzero((x[:-1] <= 0) & (x[1:] > 0))[0]
    if ups.size == 0:           # pragma: no cover - a zero-mean periodic signal always crosses
        return phases
    m = ups[0]
    f = lambda s: float(_synth(harmonics, phases, np.array([s]))[0])  # noqa: E731
    s0 = optimize.brentq(f, m / n, (m + 1) / n, xtol=1e-15) if x[m] < 0 else m / n
    return np.mod(phases + 2 * np.pi * harmonics * s0, 2 * np.pi)


def _design_phases(harmonics: np.ndarray, method: str, seed: int) -> np.ndarray:
    n = harmonics.size
    rng = np.random.default_rng(seed)
    if method == "schroeder":
        phases = _schroeder_phases(n)
    elif method == "random":
        phases = rng.uniform(0, 2 * np.pi, n)
    else:
        n_grid = _grid_size(harmonics)
        starts = [_schroeder_phases(n)] + [rng.uniform(0, 2 * np.pi, n) for _ in range(2)]
        best, best_peak = starts[0], _peak_abs(harmonics, starts[0])
        schroeder_peak = best_peak
        if n > 1:
            for start in starts:
                cand = _pnorm_polish(harmonics, _clip_iteration(harmonics, start, n_grid), n_grid)
                peak = _peak_abs(harmonics, cand)
                if peak < best_peak:
                    best, best_peak = cand, peak
        assert best_peak <= schroeder_peak
        phases = best
    return _shift_to_zero_crossing(harmonics, np.mod(phases, 2 * np.pi))


@dataclass(frozen=True)
class ScaledSignal(Signal):
    """``gain * signal``.

    Parameters
    ----------
    signal : Signal
        The signal scaled.
    gain : float
        The factor [-].
    """

    signal: Signal
    gain: float
    signal_kind: ClassVar[str] = "scaled"

    def __post_init__(self):
        if not isinstance(self.signal, Signal):
            raise SignalError(f"a scaled signal scales a Signal, got {type(self.signal).__name__}")
        object.__setattr__(self, "gain", _finite("gain", self.gain))
        if isinstance(self.signal, ScaledSignal):      # flatten k1 * (k2 * s)
            object.__setattr__(self, "gain", self.gain * self.signal.gain)
            object.__setattr__(self, "signal", self.signal.signal)

    @property
    def start_s(self) -> float:
        return self.signal.start_s

    @property
    def end_s(self) -> float:
        return self.signal.end_s

    def _eval(self, t):
        return self.gain * self.signal._eval(t)

    def delayed(self, dt_s):
        return ScaledSignal(self.signal.delayed(dt_s), self.gain)

    def describe(self):
        return {"kind": self.signal_kind, "gain": self.gain, "signal": self.signal.describe()}

    @classmethod
    def _from_args(cls, args):
        if set(args) != {"gain", "signal"}:
            raise SignalError(f"a 'scaled' signal takes exactly gain and signal, got {sorted(args)}")
        return cls(signal_from_dict(args["signal"]), args["gain"])


@dataclass(frozen=True)
class SumSignal(Signal):
    """The sum of several signals (zero terms dropped, nested sums flattened).

    Parameters
    ----------
    terms : tuple of Signal
        The signals added.
    """

    terms: tuple[Signal, ...]
    signal_kind: ClassVar[str] = "sum"

    def __post_init__(self):
        flat: list[Signal] = []
        for s in self.terms:
            if not isinstance(s, Signal):
                raise SignalError(f"a sum adds signals, got {s!r}")
            if isinstance(s, SumSignal):
                flat.extend(s.terms)
            elif not isinstance(s, Zero):
                flat.append(s)
        object.__setattr__(self, "terms", tuple(flat))

    @property
    def start_s(self) -> float:
        return min((s.start_s for s in self.terms), default=0.0)

    @property
    def end_s(self) -> float:
        return max((s.end_s for s in self.terms), default=0.0)

    def _eval(self, t):
        out = np.zeros_like(t)
        for s in self.terms:
            out = out + s._eval(t)
        return out

    def delayed(self, dt_s):
        return SumSignal(tuple(s.delayed(dt_s) for s in self.terms))

    def describe(self):
        return {"kind": self.signal_kind, "terms": [s.describe() for s in self.terms]}

    @classmethod
    def _from_args(cls, args):
        if set(args) != {"terms"} or not isinstance(args["terms"], (list, tuple)):
            raise SignalError(f"a 'sum' signal takes exactly terms, a list of signal descriptions; got {args!r}")
        return cls(tuple(signal_from_dict(d) for d in args["terms"]))


# ------------------------------------------------------------------------------------------------
# command-line input specs

#: Signal kinds for :func:`parse_input_spec`: every key besides the amplitude, with its default
#: (``None``: optional, no default).
SIGNAL_KINDS: dict[str, dict[str, Any]] = {
    "step": {"start_s": 1.0},
    "pulse": {"start_s": 1.0, "width_s": 1.0},
    "doublet": {"start_s": 1.0, "width_s": 1.0},
    "3211": {"start_s": 1.0, "unit_width_s": 0.5},
    "sweep": {"start_s": 1.0, "f_start_hz": 0.1, "f_end_hz": 2.0, "duration_s": 20.0, "kind": "linear",
              "taper_s": 0.0},
    "multisine": {"start_s": 1.0, "f_min_hz": 0.1, "f_max_hz": 1.5, "duration_s": 20.0,
                  "frequencies_hz": None, "phases": "min_peak_factor", "seed": 0},
}
_KIND_ALIASES = {"multistep3211": "3211", "3-2-1-1": "3211", "chirp": "sweep"}
_AMPLITUDE_KEYS = ("amplitude", "amplitude_rad", "amplitude_deg")
_STRING_KEYS = {"kind", "phases"}


def parse_input_spec(spec: str) -> tuple[str, Signal]:
    """Parse a command-line input spec ``kind:channel:key=value,...`` into ``(channel, signal)``.

    Examples: ``doublet:elevator:amplitude_deg=2,width_s=1``, ``step:throttle:amplitude=0.1,start_s=2``,
    ``3211:rudder:amplitude_deg=3,unit_width_s=0.5,start_s=1``,
    ``sweep:elevator:amplitude_deg=1,f_start_hz=0.1,f_end_hz=2,duration_s=20,kind=log``,
    ``multisine:aileron:amplitude_deg=2,f_min_hz=0.1,f_max_hz=1.5,duration_s=20``.

    The amplitude is given by exactly one of ``amplitude_deg`` (converted to rad), ``amplitude_rad``
    or ``amplitude`` (taken as is: rad for a surface, a fraction of full travel for the throttle, for
    which the angle keys are refused). Other keys and their defaults are in :data:`SIGNAL_KINDS`
    (``start_s`` defaults to 1 s). A multisine takes either the band ``f_min_hz``/``f_max_hz`` (every
    harmonic of ``1/duration_s`` inside it) or ``frequencies_hz=f1;f2;...`` (quote it in a shell).

    Returns
    -------
    channel : str
        One of :data:`INPUT_CHANNELS`.
    signal : Signal
        The input, amplitude in the channel's unit.

    Raises
    ------
    lab.errors.SignalError
        For an unknown kind, channel or key, a missing amplitude or a malformed value; the message
        lists the valid choices.
    """
    if not isinstance(spec, str):
        raise SignalError(f"an input spec is a string kind:channel:key=value,..., got {spec!r}")
    parts = spec.strip().split(":", 2)
    if len(parts) < 2:
        raise SignalError(f"input spec {spec!r} must look like kind:channel:key=value,... "
                          f"(e.g. doublet:elevator:amplitude_deg=2,width_s=1); kinds: {', '.join(SIGNAL_KINDS)}")
    kind = _KIND_ALIASES.get(parts[0].strip().lower(), parts[0].strip().lower())
    channel = parts[1].strip().lower()
    body = parts[2].strip() if len(parts) == 3 else ""
    if kind not in SIGNAL_KINDS:
        raise SignalError(f"unknown signal kind {parts[0]!r} in {spec!r}; valid kinds: {', '.join(SIGNAL_KINDS)}")
    if channel not in INPUT_CHANNELS:
        raise SignalError(f"unknown input channel {parts[1]!r} in {spec!r}; valid channels: {', '.join(INPUT_CHANNELS)}")

    defaults = SIGNAL_KINDS[kind]
    valid = list(_AMPLITUDE_KEYS) + list(defaults)
    given: dict[str, str] = {}
    for item in filter(None, (p.strip() for p in body.split(","))):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not value:
            raise SignalError(f"{item!r} in {spec!r} is not key=value")
        if key not in valid:
            raise SignalError(f"unknown key {key!r} for a {kind} signal in {spec!r}; valid keys: {', '.join(valid)}")
        if key in given:
            raise SignalError(f"key {key!r} given twice in {spec!r}")
        given[key] = value

    amp_keys = [k for k in _AMPLITUDE_KEYS if k in given]
    if len(amp_keys) != 1:
        raise SignalError(f"{spec!r} needs exactly one amplitude key (one of {', '.join(_AMPLITUDE_KEYS)}), "
                          f"got {amp_keys or 'none'}")
    amp_key = amp_keys[0]
    if channel == "throttle" and amp_key != "amplitude":
        raise SignalError(f"the throttle amplitude is a fraction of full travel: use amplitude=..., not {amp_key} "
                          f"(in {spec!r})")
    amplitude = _number(spec, amp_key, given.pop(amp_key))
    if amp_key == "amplitude_deg":
        amplitude *= DEG_TO_RAD
    if channel == "throttle" and abs(amplitude) > 1.0:
        raise SignalError(f"a throttle amplitude of {amplitude:g} is more than its full travel (0..1) in {spec!r}")
    if channel != "throttle" and abs(amplitude) > 0.8:
        # a control surface moved by more than 46 deg is a unit slip, not a test input (review:
        # amplitude=2 was flown as 2 rad, 115 deg); the static data path refuses the same
        hint = f"; amplitude= is in radians: did you mean amplitude_deg={amplitude:g}?" if amp_key == "amplitude" else ""
        raise SignalError(f"the {channel} amplitude of {amplitude:g} rad ({amplitude / DEG_TO_RAD:.0f} deg) in {spec!r} "
                          f"is beyond any control surface's travel (at most 0.8 rad){hint}")

    args: dict[str, Any] = {}
    for key, default in defaults.items():
        if key in given:
            raw = given[key]
            if key in _STRING_KEYS:
                args[key] = raw
            elif key == "frequencies_hz":
                args[key] = [_number(spec, key, v) for v in raw.split(";") if v.strip()]
            elif key == "seed":
                try:
                    args[key] = int(raw)
                except ValueError:
                    raise SignalError(f"seed in {spec!r} must be an integer, got {raw!r}") from None
            else:
                args[key] = _number(spec, key, raw)
        else:
            args[key] = default

    s = args.pop("start_s")
    if kind == "step":
        return channel, Step(amplitude, s)
    if kind == "pulse":
        return channel, Pulse(amplitude, s, args["width_s"])
    if kind == "doublet":
        return channel, Doublet(amplitude, s, args["width_s"])
    if kind == "3211":
        return channel, Multistep3211(amplitude, s, args["unit_width_s"])
    if kind == "sweep":
        return channel, Sweep(amplitude, args["f_start_hz"], args["f_end_hz"], args["duration_s"], start_s=s,
                              kind=args["kind"], taper_s=args["taper_s"])
    # multisine
    if args["frequencies_hz"] is not None:
        if "f_min_hz" in given or "f_max_hz" in given:
            raise SignalError(f"{spec!r}: give either frequencies_hz or f_min_hz/f_max_hz, not both")
        return channel, Multisine(amplitude, args["frequencies_hz"], args["duration_s"], start_s=s,
                                  phases=args["phases"], seed=args["seed"])
    return channel, Multisine.band(amplitude, args["f_min_hz"], args["f_max_hz"], args["duration_s"], start_s=s,
                                   phases=args["phases"], seed=args["seed"])


def _number(spec: str, key: str, raw: str) -> float:
    try:
        value = float(raw)
    except ValueError:
        raise SignalError(f"{key}={raw!r} in {spec!r} is not a number") from None
    if not math.isfinite(value):
        raise SignalError(f"{key}={raw!r} in {spec!r} must be finite")
    return value
