"""Mode-excitation manoeuvres, one per mode, as a flight-test engineer flies them.

Each returns the inputs (increments from trim, Cook's signs) and the record length; amplitudes and
timings default by aircraft class (light, commuter, jet; by mass) and can be overridden.

- short period: elevator doublet, then the free response;
- phugoid: elevator pulse (a pull, then release) and a long free record;
- Dutch roll: rudder doublet;
- roll subsidence: aileron pulse (a short step and release);
- spiral: aileron pulse to establish a bank, then controls fixed (free, long record).

The input ends at :attr:`Manoeuvre.input_end_s`; identification uses the free response after it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import FlightConditionError
from ..signals import Doublet, Pulse, Signal
from .fly import Input

__all__ = ["MODES", "Manoeuvre", "aircraft_class", "manoeuvre"]

MODES = ("short_period", "phugoid", "dutch_roll", "roll", "spiral")

_DEG = math.pi / 180.0

# class -> mode -> (channel, kind, amplitude [deg], width [s], record length [s])
_DEFAULTS = {
    "light": {"short_period": ("elevator", "doublet", 2.0, 0.5, 8.0),
              "phugoid": ("elevator", "pulse", -3.0, 2.0, 120.0),
              "dutch_roll": ("rudder", "doublet", 4.0, 0.8, 15.0),
              "roll": ("aileron", "pulse", 4.0, 1.0, 5.0),
              "spiral": ("aileron", "pulse", 3.0, 1.0, 90.0)},
    "commuter": {"short_period": ("elevator", "doublet", 1.5, 0.8, 10.0),
                 "phugoid": ("elevator", "pulse", -1.5, 2.0, 180.0),
                 "dutch_roll": ("rudder", "doublet", 3.0, 1.0, 20.0),
                 "roll": ("aileron", "pulse", 4.0, 1.5, 6.0),
                 "spiral": ("aileron", "pulse", 3.0, 1.5, 120.0)},
    "jet": {"short_period": ("elevator", "doublet", 1.0, 1.0, 12.0),
            "phugoid": ("elevator", "pulse", -1.5, 4.0, 300.0),
            "dutch_roll": ("rudder", "doublet", 2.0, 1.5, 25.0),
            "roll": ("aileron", "pulse", 3.0, 1.5, 6.0),
            "spiral": ("aileron", "pulse", 2.5, 2.0, 150.0)},
}


@dataclass(frozen=True)
class Manoeuvre:
    """A mode-excitation manoeuvre: inputs, when they end, how long to record."""

    mode: str
    inputs: tuple
    input_end_s: float
    duration_s: float
    description: str

    def to_dict(self) -> dict:
        return {"mode": self.mode, "input_end_s": self.input_end_s, "duration_s": self.duration_s,
                "description": self.description,
                "inputs": [dict(channel=i.channel, **i.signal.describe()) for i in self.inputs]}


def aircraft_class(mass_kg: float) -> str:
    """``"light"`` (< 2000 kg), ``"commuter"`` (< 15 000 kg) or ``"jet"``: sets the default manoeuvres."""
    return "light" if mass_kg < 2000.0 else ("commuter" if mass_kg < 15000.0 else "jet")


def manoeuvre(mode: str, aircraft_cls: str = "light", *, amplitude_deg: float | None = None,
              width_s: float | None = None, duration_s: float | None = None, start_s: float = 1.0) -> Manoeuvre:
    """The default excitation of ``mode`` for an aircraft class, with optional overrides.

    Raises
    ------
    FlightConditionError
        For an unknown mode or class.
    """
    if mode not in MODES:
        raise FlightConditionError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
    if aircraft_cls not in _DEFAULTS:
        raise FlightConditionError(f"unknown aircraft class {aircraft_cls!r}; classes: {', '.join(_DEFAULTS)}")
    channel, kind, amp, width, dur = _DEFAULTS[aircraft_cls][mode]
    amp = amplitude_deg if amplitude_deg is not None else amp
    width = width_s if width_s is not None else width
    dur = duration_s if duration_s is not None else dur
    sig: Signal
    if kind == "doublet":
        sig = Doublet(amp * _DEG, start_s=start_s, width_s=width)
        end = start_s + 2 * width
    else:
        sig = Pulse(amp * _DEG, start_s=start_s, width_s=width)
        end = start_s + width
    desc = f"{channel} {kind}, {amp:g} deg, {width:g} s" + (" each way" if kind == "doublet" else "")
    return Manoeuvre(mode, (Input(channel, sig),), end, end + dur, desc)
