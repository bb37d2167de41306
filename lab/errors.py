"""The lab's typed errors.

Every error says what was asked, what was wrong and what to do. They all derive from
:class:`FlightLabError`, so a caller (and the command line) can catch the family at once.
"""
from __future__ import annotations

import math

__all__ = [
    "FlightLabError",
    "UnknownAircraftError",
    "AircraftLoadError",
    "UnsupportedAircraftError",
    "CgOutOfRangeError",
    "WeightOutOfRangeError",
    "TrimError",
    "FlightConditionError",
    "RecordError",
    "MissingChannelsError",
    "ColumnMapError",
    "SignalError",
    "InsufficientDataError",
    "SettingsError",
    "ModelFileError",
    "LinearModelError",
    "finite_number",
]


class FlightLabError(Exception):
    """Base class of every error the lab raises on purpose."""


class UnknownAircraftError(FlightLabError, LookupError):
    """An aircraft name that is neither a lab model nor a shipped JSBSim aircraft."""


class AircraftLoadError(FlightLabError):
    """JSBSim could not load an aircraft that exists on disk."""


class UnsupportedAircraftError(FlightLabError, ValueError):
    """An aircraft the lab loads but cannot fly or read as asked: a control surface whose position
    JSBSim does not report as an angle, or that does not respond to its command."""


class CgOutOfRangeError(FlightLabError, ValueError):
    """A cg position the aircraft cannot reach by moving its ballast or fuel."""


class WeightOutOfRangeError(FlightLabError, ValueError):
    """A weight the aircraft cannot be loaded to."""


class FlightConditionError(FlightLabError, ValueError):
    """A flight condition that is malformed or physically impossible (e.g. below stall)."""


class TrimError(FlightLabError):
    """A trim that did not converge. Carries the condition, residuals and the likely reason."""

    def __init__(self, message: str, *, condition=None, residuals=None, reason: str | None = None):
        super().__init__(message)
        self.condition = condition
        self.residuals = residuals
        self.reason = reason


class RecordError(FlightLabError, ValueError):
    """A flight record that is malformed."""


class NotATableError(RecordError):
    """A file handed over as a record or table that is another kind of file (an image, a workbook)."""


class MissingChannelsError(RecordError):
    """A record or table lacks channels the analysis asked for."""

    def __init__(self, message: str, missing=()):
        super().__init__(message)
        self.missing = tuple(missing)


class ColumnMapError(RecordError):
    """A foreign-record column map that is malformed or does not fit its data."""


class SignalError(FlightLabError, ValueError):
    """An input signal specification that is malformed."""


class InsufficientDataError(FlightLabError, ValueError):
    """Too few points, too short or too noisy a record for the analysis asked."""


class SettingsError(FlightLabError, ValueError):
    """An analysis setting outside what the method supports (a confidence level, a lag window)."""


class ModelFileError(FlightLabError, ValueError):
    """A linear-model or parameter file that is malformed."""


class LinearModelError(FlightLabError, ValueError):
    """A linear model specified inconsistently: matrix shapes, unknown derivative or state names,
    a missing flight-condition quantity, or an output the model cannot form."""


def finite_number(value, what: str, error: type[FlightLabError] = FlightLabError, where: str = "", *,
                  positive: bool = False, positive_text: str = "> 0") -> float:
    """``float(value)``, or one ``error`` saying which input (``what``, ``where``) was not a finite
    (and, with ``positive``, > 0) number."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise error(f"{what} must be a number, got {value!r}{where}") from None
    if not math.isfinite(out):
        raise error(f"{what} must be finite, got {value!r}{where}")
    if positive and not out > 0:
        raise error(f"{what} must be {positive_text}, got {value!r}{where}")
    return out
