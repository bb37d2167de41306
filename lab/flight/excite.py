"""Mode-excitation manoeuvres, one per mode, as a flight-test engineer flies them.

Each returns the inputs (increments from trim, Cook's signs) and the record length; amplitudes and
timings default by aircraft class (light, commuter, jet; by mass) and can be overridden.

- short period: elevator doublet, then the free response;
- phugoid: elevator pulse (a pull, then release) and a long free record;
- Dutch roll: rudder doublet;
- roll subsidence: aileron pulse (a short step and release);
- spiral: aileron pulse to establish a bank, then controls fixed (free, long record).

And, for the frequency-domain method, :func:`sweep`: a logarithmic frequency sweep of the mode's
control over the band that brackets the mode (short period: elevator; Dutch roll: rudder; roll:
aileron), amplitudes kept small so that the aircraft stays near trim for the whole sweep.

The input ends at :attr:`Manoeuvre.input_end_s`; identification uses the free response after it.

In turbulence (``manoeuvre(..., turbulent=True)``) the short period, Dutch roll and roll are
flown as repeated 3-2-1-1 multisteps of alternating sign instead (:data:`TURBULENT`: twelve, three
and ten of them): the gusts drive the aircraft as hard as a small doublet does, and the richer,
longer input is what lets the air-data methods separate the response from them (c172p in
MIL-F-8785C light turbulence, 10 seeds, ``benchmarks/study_turbulence_inputs.py``: Dutch roll by
instrumental variables from +1.3 +- 1.7 % / ζ worst 0.061 with the doublet (8 seeds, 120 Hz) to
-0.1 +- 1.1 % / ζ worst 0.021; short period from +2.3 +- 8.0 % to +0.8 +- 0.7 %; roll from
+5.7 +- 34 % to +1.5 +- 3.3 %). The light class's phugoid variant flies short-period 3-2-1-1s
before its pulse (:data:`TURBULENT_PHUGOID`) and is flown with the wings held level
(:data:`TURBULENT_PHUGOID_HOLDS`). The spiral's variant (:data:`TURBULENT_SPIRAL`) rolls in
with its pulse, holds the bank (:class:`lab.flight.fly.BankHold`) and releases it, three times,
alternating sides: the gusts otherwise set the bank the release starts from, and one release
carries too little of the spiral.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import FlightConditionError
from ..signals import Doublet, HoldWindow, Multistep3211, Pulse, Signal, SumSignal, Sweep
from .fly import BankHold, Input, WingsLevelHold

__all__ = ["MODES", "SWEEP_MODES", "TURBULENT", "TURBULENT_SECOND", "TURBULENT_PHUGOID", "TURBULENT_PHUGOID_HOLDS",
           "TURBULENT_SPIRAL", "TURBULENT_SPIRAL_ROLL_IN", "Manoeuvre", "aircraft_class", "manoeuvre", "sweep"]

MODES = ("short_period", "phugoid", "dutch_roll", "roll", "spiral")

_DEG = math.pi / 180.0

# class -> mode -> (channel, kind, amplitude [deg], width [s], record length [s]). Small-perturbation
# amplitudes: a 4 deg rudder doublet on the c172p gave a Dutch-roll damping 0.02 low (amplitude-
# dependent, i.e. nonlinear); 2 deg reproduces the linearisation within 0.001. The spiral is
# released from a small bank (c172p 2.9 deg, pa28 1.2 deg, jetstream 2.2 deg): its root is a
# near-cancellation (L_v N_r − L_r N_v) that second-order terms in the bank move. The jetstream's
# (+0.0017 1/s) read −0.0010 1/s off by the modal method from the 13 deg a 3 deg, 1.5 s pulse banks
# it to (−0.0003 at 7 deg, −0.00006 at 2.2 deg, noise-free); in still air (instrumentation, 10 seeds)
# −0.0011 ± 0.00001 with intervals 0/10, against −0.00001 ± 0.00006, 10/10 from the 0.45 deg pulse.
# The c172p's from 13.5 deg: +0.0001 ± 0.0025 (worst 0.0042), 6/10, against −0.0004 ± 0.0006
# (0.0013), 10/10 from 2.9 deg. The model-based methods need the larger bank (their derivatives
# come from the roll and yaw the pulse excites): from the small one they are shown, not preferred
# (lab.ident.pipeline.PREFERENCE_BY_MODE).
_DEFAULTS = {
    "light": {"short_period": ("elevator", "doublet", 2.0, 0.5, 8.0),
              "phugoid": ("elevator", "pulse", -3.0, 2.0, 120.0),
              "dutch_roll": ("rudder", "doublet", 2.0, 0.8, 15.0),
              "roll": ("aileron", "pulse", 4.0, 1.0, 5.0),
              "spiral": ("aileron", "pulse", 0.75, 1.0, 90.0)},
    "commuter": {"short_period": ("elevator", "doublet", 1.5, 0.8, 10.0),
                 "phugoid": ("elevator", "pulse", -1.5, 2.0, 180.0),
                 "dutch_roll": ("rudder", "doublet", 2.0, 1.0, 20.0),
                 "roll": ("aileron", "pulse", 4.0, 1.5, 6.0),
                 "spiral": ("aileron", "pulse", 0.45, 1.5, 120.0)},
    "jet": {"short_period": ("elevator", "doublet", 1.0, 1.0, 12.0),
            "phugoid": ("elevator", "pulse", -1.5, 4.0, 300.0),
            "dutch_roll": ("rudder", "doublet", 2.0, 1.5, 25.0),
            "roll": ("aileron", "pulse", 3.0, 1.5, 6.0),
            "spiral": ("aileron", "pulse", 2.5, 2.0, 150.0)},
}


#: class -> mode -> (channel, amplitude [deg], 3-2-1-1 unit [s], repeats, free response [s]) flown
#: in turbulence, the repeats alternating in sign. Measured with
#: ``benchmarks/study_turbulence_inputs.py`` (MIL-F-8785C light turbulence, light instrumentation,
#: 480 Hz, 10 seeds; instrumental variables unless said), the light class on the c172p and the
#: commuter on the jetstream: short period 12 repeats (c172p +0.8 +- 0.7 %, worst 2.1 %, ζ worst
#: 0.033, intervals 9/10; five repeats left 1.8 % spread, jetstream at 2.25 deg ζ worst 0.052);
#: Dutch roll three, then the aileron (TURBULENT_SECOND; c172p -0.1 +- 1.1 %, ζ worst 0.021,
#: 9/10; one rudder 3-2-1-1 left a 9 % seed); roll ten,
#: with the lateral regressors scaled by the speed (lab.ident.equation_error, ``speed_scaling``):
#: c172p 6 deg, 20 seeds, -0.7 +- 1.9 %, worst 3.5 %, intervals 20/20 (banks to 55 deg, +11 %
#: speed; six repeats: +0.0 +- 2.7 %, worst 5.4 %, banks to 46 deg); jetstream 8 deg, 20 seeds,
#: -1.5 +- 1.4 %, worst 3.9 %, 18/20 (banks to 37 deg; six: -1.4 +- 2.2 %, worst 5.7 %) (files:
#: benchmarks/results/turbulence-<mode>-<aircraft>.json). On the c172p 10 deg reads better than
#: 6 (six repeats: 0.0 +- 2.3 %, worst 4.0 %) but banks to 84 deg and gains 21 % speed, which is
#: not a roll-mode test; shorter units lose the roll rate to the gusts.
#: The jet class is scaled from the commuter's and not studied.
TURBULENT = {
    "light": {"short_period": ("elevator", 3.0, 0.25, 12, 4.0), "dutch_roll": ("rudder", 3.0, 0.6, 3, 12.0),
              "roll": ("aileron", 6.0, 0.4, 10, 6.0)},
    "commuter": {"short_period": ("elevator", 3.0, 0.4, 12, 6.0), "dutch_roll": ("rudder", 3.0, 0.75, 3, 16.0),
                 "roll": ("aileron", 8.0, 0.6, 10, 8.0)},
    "jet": {"short_period": ("elevator", 2.0, 0.5, 12, 8.0), "dutch_roll": ("rudder", 3.0, 1.1, 3, 20.0),
            "roll": ("aileron", 6.0, 0.6, 10, 8.0)},
}


#: class -> mode -> (channel, amplitude [deg], 3-2-1-1 unit [s], repeats) of a second control flown
#: after the first's 3-2-1-1s in turbulence: the Dutch roll's aileron, without which the lateral
#: model's roll row is left to the gusts (c172p, light turbulence: one seed in ten read the roll
#: mode at -1.2 1/s and the Dutch roll 9 % / ζ 0.22 off by instrumental variables).
TURBULENT_SECOND = {
    "light": {"dutch_roll": ("aileron", 6.0, 0.4, 2)},
    "commuter": {"dutch_roll": ("aileron", 8.0, 0.6, 2)},
    "jet": {"dutch_roll": ("aileron", 6.0, 0.6, 2)},
}


#: The phugoid's turbulence variant, light class only: (amplitude [deg], unit [s], number) of
#: alternating elevator 3-2-1-1s flown before the pulse. The decoupled longitudinal model holds the
#: short period as well; c172p, light turbulence, 20 seeds, least squares (0.5 s window): from
#: the pulse alone ω_n +0.7 ± 1.3 % (worst 3.6 %), ζ −0.008 ± 0.005 (intervals holding it 12
#: times), with eight short-period 3-2-1-1s first +0.9 ± 1.4 % (3.5 %), ζ −0.002 ± 0.004 (19).
#: Not the commuter class: the jetstream read +3.6 ± 3.0 % (worst 8.1 %) with them (3° or 1.5°),
#: +1.4 ± 2.2 % (4.2 %) from its pulse alone, which was not explained; the jet class unstudied.
TURBULENT_PHUGOID = {"light": (3.0, 0.25, 8)}

#: The pilot's holds flown with the phugoid's turbulence variant, per class: the wings held level by
#: the aileron (:class:`lab.flight.fly.WingsLevelHold`), as a test pilot flies a phugoid. Left free,
#: the gusts bank the aircraft into a wandering turn over the long record; c172p, light turbulence
#: and instrumentation, 30 campaign seeds (1000-1029), least squares: free, bank 6.7 deg rms and
#: the heading through 183 deg on average, ω_n +1.49 ± 1.72 % (worst 5.2 %), the error
#: correlating 0.65 with the heading change; held, bank 1.1 deg rms, heading 15 deg,
#: +0.53 ± 1.03 % (worst 2.6 %), ζ +0.001 ± 0.004. The commuter class keeps its pulse and is held
#: too: with the jetstream's fine propeller tables (its truth no longer one facet's slope), study
#: seeds 0-9 read free +2.47 ± 1.76 % (worst 4.5 %), ζ −0.017 ± 0.009, and held
#: +0.74 ± 0.78 % (1.7 %), ζ −0.005 ± 0.003 (docs/modes.md, "The turn the gusts fly it into").
TURBULENT_PHUGOID_HOLDS = {"light": (WingsLevelHold(),), "commuter": (WingsLevelHold(),)}


#: The spiral's turbulence variant, per class: (bank [deg], held for [s] after each pulse,
#: releases, free record after each [s]). Each pulse rolls the aircraft in, alternating sides;
#: :class:`lab.flight.fly.BankHold` holds the bank and releases it with the controls at trim.
#: Two reasons. The gusts otherwise set the bank the release starts from: from the pulse alone, on
#: the jetstream's campaign records (light turbulence, seeds 1000-1029), it was 4.8-16° five
#: seconds after the pulse, and the two seeds with the least bank (4.8°, 9.2°) read the spiral
#: 0.11 and 0.07 1/s off, outside their intervals. And one release carries too little: the
#: spiral's information is the released bank's decay plus the gusts' wander (both decay at its
#: rate), and a 90 s record leaves a standard error of about 0.02 1/s on the c172p
#: (:func:`lab.ident.modal.identify_spiral_in_gusts`); the first time constant of each release
#: holds most of the decay's part, so several shorter releases carry more than one long one.
#: Measured, median standard error of one record (30 campaign seeds): c172p 0.0215 1/s from the
#: pulse alone, 0.0194 from one held release, 0.0155 from three; jetstream 0.0084, 0.0068, 0.0055
#: (docs/modes.md, "The spiral in turbulence").
TURBULENT_SPIRAL = {"light": (15.0, 8.0, 3, 45.0), "commuter": (15.0, 8.0, 3, 60.0), "jet": (15.0, 10.0, 3, 60.0)}
#: The aileron pulse [deg, s] that rolls the turbulence variant in, towards the held bank (the
#: still-air spiral's own pulse, to a small bank, is smaller: :data:`_DEFAULTS`).
TURBULENT_SPIRAL_ROLL_IN = {"light": (3.0, 1.0), "commuter": (3.0, 1.5), "jet": (2.5, 2.0)}


#: class -> mode -> (channel, amplitude [deg], f_start [Hz], f_end [Hz], sweep length [s]).
#: The band spans about a decade around the mode (light short period ~1.1 Hz, jet ~0.3 Hz);
#: the length gives the low end several cycles and the Welch estimate several averages.
_SWEEPS = {
    "light": {"short_period": ("elevator", 1.0, 0.1, 3.0, 60.0),
              "dutch_roll": ("rudder", 2.0, 0.08, 2.0, 60.0),
              "roll": ("aileron", 1.5, 0.1, 3.0, 40.0)},
    "commuter": {"short_period": ("elevator", 0.8, 0.05, 2.0, 80.0),
                 "dutch_roll": ("rudder", 1.5, 0.05, 1.5, 80.0),
                 "roll": ("aileron", 1.5, 0.08, 2.5, 50.0)},
    "jet": {"short_period": ("elevator", 0.5, 0.03, 1.5, 100.0),
            "dutch_roll": ("rudder", 1.0, 0.04, 1.5, 100.0),
            "roll": ("aileron", 1.0, 0.05, 2.0, 60.0)},
}
SWEEP_MODES = ("short_period", "dutch_roll", "roll")


@dataclass(frozen=True)
class Manoeuvre:
    """A mode-excitation manoeuvre: inputs, when they end, how long to record, and the pilot's
    holds flown with it (:class:`lab.flight.fly.WingsLevelHold`; :func:`lab.flight.fly.fly`'s
    ``holds``)."""

    mode: str
    inputs: tuple
    input_end_s: float
    duration_s: float
    description: str
    holds: tuple = ()

    def to_dict(self) -> dict:
        return {"mode": self.mode, "input_end_s": self.input_end_s, "duration_s": self.duration_s,
                "description": self.description,
                "inputs": [dict(channel=i.channel, **i.signal.describe()) for i in self.inputs],
                "holds": [{"name": type(h).__name__, "channel": h.channel} for h in self.holds]}


def aircraft_class(mass_kg: float) -> str:
    """``"light"`` (< 2000 kg), ``"commuter"`` (< 15 000 kg) or ``"jet"``: sets the default manoeuvres."""
    return "light" if mass_kg < 2000.0 else ("commuter" if mass_kg < 15000.0 else "jet")


def manoeuvre(mode: str, aircraft_cls: str = "light", *, amplitude_deg: float | None = None,
              width_s: float | None = None, duration_s: float | None = None, start_s: float = 1.0,
              turbulent: bool = False, repeats: int | None = None) -> Manoeuvre:
    """The default excitation of ``mode`` for an aircraft class, with optional overrides.

    ``turbulent=True``: the turbulence variant (:data:`TURBULENT`) where the mode has one; then
    ``width_s`` is the 3-2-1-1 unit, ``repeats`` the number of 3-2-1-1s and ``duration_s`` the free
    response after the last one. The phugoid's variant (:data:`TURBULENT_PHUGOID`, light class)
    flies ``repeats`` short-period 3-2-1-1s before its pulse (``amplitude_deg``, ``width_s`` and
    ``duration_s`` are the pulse's and the free record's).

    Raises
    ------
    FlightConditionError
        For an unknown mode or class.
    """
    if mode not in MODES:
        raise FlightConditionError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
    if aircraft_cls not in _DEFAULTS:
        raise FlightConditionError(f"unknown aircraft class {aircraft_cls!r}; classes: {', '.join(_DEFAULTS)}")
    if repeats is not None and (int(repeats) != repeats or repeats < 1):
        raise FlightConditionError(f"repeats is a number of 3-2-1-1s (1 or more), got {repeats!r}")
    has_variant = mode in TURBULENT[aircraft_cls] or (mode == "phugoid" and aircraft_cls in TURBULENT_PHUGOID)
    if repeats is not None and not (turbulent and has_variant):
        raise FlightConditionError(
            f"repeats ({repeats}) sets the 3-2-1-1s of a turbulence variant, and the {aircraft_cls} class's {mode} "
            + ("is asked without turbulent=True" if has_variant else "has no 3-2-1-1 variant")
            + ": drop repeats, or ask for the variant")
    if turbulent and mode in TURBULENT[aircraft_cls]:
        channel, amp, unit, reps, tail = TURBULENT[aircraft_cls][mode]
        amp = amplitude_deg if amplitude_deg is not None else amp
        unit = width_s if width_s is not None else unit
        tail = duration_s if duration_s is not None else tail
        if repeats is not None:
            reps = int(repeats)
        # alternate the signs: a 3-2-1-1's mean is a seventh of its amplitude, and five of one sign
        # trim the aircraft away (c172p, noise-free, 3 deg: short period +2.3 % with one sign,
        # +0.2 % alternating; +0.7 %/deg, first order in the amplitude, as a drift is)
        sig_t, end = _alternating_3211s(amp, start_s, unit, reps)
        desc = (f"{channel} 3-2-1-1{f' x {reps} (alternating signs)' if reps > 1 else ''}, {amp:g} deg, unit {unit:g} s "
                "(the turbulence variant)")
        inputs = [Input(channel, sig_t)]
        extra = TURBULENT_SECOND.get(aircraft_cls, {}).get(mode)
        if extra is not None:
            # a second control's 3-2-1-1s after the first's, so that the whole decoupled model is
            # excited (the lateral model's roll row from the aileron, not from the gusts alone)
            ch2, amp2, unit2, reps2 = extra
            sig2, end = _alternating_3211s(amp2, end + 2.0, unit2, reps2)
            inputs.append(Input(ch2, sig2))
            desc += f"; then {ch2} 3-2-1-1{f' x {reps2}' if reps2 > 1 else ''}, {amp2:g} deg, unit {unit2:g} s"
        return Manoeuvre(mode, tuple(inputs), end, end + tail, desc)
    channel, kind, amp, width, dur = _DEFAULTS[aircraft_cls][mode]
    amp = amplitude_deg if amplitude_deg is not None else amp
    width = width_s if width_s is not None else width
    dur = duration_s if duration_s is not None else dur
    sig: Signal
    if turbulent and mode == "phugoid" and aircraft_cls in TURBULENT_PHUGOID:
        # the short-period 3-2-1-1s, then the pulse and the long record
        amp1, unit1, reps1 = TURBULENT_PHUGOID[aircraft_cls]
        reps1 = int(repeats) if repeats is not None else reps1
        train, t_end = _alternating_3211s(amp1, start_s, unit1, reps1)
        t_pulse = t_end + 2.0
        sig = SumSignal((train, Pulse(amp * _DEG, start_s=t_pulse, width_s=width)))
        holds = TURBULENT_PHUGOID_HOLDS.get(aircraft_cls, ())
        desc = (f"elevator 3-2-1-1 x {reps1} (alternating signs), {amp1:g} deg, unit {unit1:g} s, then {channel} "
                f"pulse, {amp:g} deg, {width:g} s" + ("; wings held level by the aileron" if holds else "")
                + " (the turbulence variant)")
        return Manoeuvre(mode, (Input(channel, sig),), t_pulse + width, t_pulse + width + dur, desc, holds)
    if turbulent and mode == "spiral" and aircraft_cls in TURBULENT_SPIRAL:
        bank_deg, hold_s, releases, free_s = TURBULENT_SPIRAL[aircraft_cls]
        amp = amplitude_deg if amplitude_deg is not None else TURBULENT_SPIRAL_ROLL_IN[aircraft_cls][0]
        width = width_s if width_s is not None else TURBULENT_SPIRAL_ROLL_IN[aircraft_cls][1]
        if duration_s is not None:
            free_s = duration_s
        ins, sched, t = [], [], start_s
        for k in range(releases):
            sign = 1.0 if k % 2 == 0 else -1.0
            end_pulse = t + width
            release = end_pulse + hold_s
            # Cook's signs: a positive aileron rolls left, to a negative bank
            target = -math.copysign(bank_deg, sign * amp) * _DEG
            ins += [Input(channel, Pulse(sign * amp * _DEG, start_s=t, width_s=width)),
                    Input(channel, HoldWindow(end_pulse, release, f"bank held at {math.degrees(target):g} deg"))]
            sched.append((end_pulse, release, target))
            t = release + free_s
        desc = (f"{channel} pulse, {amp:g} deg, {width:g} s, then the bank held at {bank_deg:g} deg for {hold_s:g} s "
                f"and released, controls fixed for {free_s:g} s; {releases} times, alternating sides "
                "(the turbulence variant)")
        # the input ends at the last release; the identification uses every stretch between them
        return Manoeuvre(mode, tuple(ins), sched[-1][1], t, desc, (BankHold(tuple(sched)),))
    if kind == "doublet":
        sig = Doublet(amp * _DEG, start_s=start_s, width_s=width)
        end = start_s + 2 * width
    else:
        sig = Pulse(amp * _DEG, start_s=start_s, width_s=width)
        end = start_s + width
    desc = f"{channel} {kind}, {amp:g} deg, {width:g} s" + (" each way" if kind == "doublet" else "")
    holds = TURBULENT_PHUGOID_HOLDS.get(aircraft_cls, ()) if (turbulent and mode == "phugoid") else ()
    if holds:
        desc += "; wings held level by the aileron (in turbulence)"
    return Manoeuvre(mode, (Input(channel, sig),), end, end + dur, desc, holds)


def _alternating_3211s(amp_deg: float, start_s: float, unit_s: float, reps: int) -> tuple[Signal, float]:
    """``reps`` 3-2-1-1s of alternating sign, 2 s of free response between them; the signal and
    the end of the last [s]."""
    gap = 7 * unit_s + 2.0                      # each 3-2-1-1 lasts 7 units
    steps = [Multistep3211((-1) ** k * amp_deg * _DEG, start_s=start_s + k * gap, unit_width_s=unit_s)
             for k in range(reps)]
    return (steps[0] if reps == 1 else SumSignal(tuple(steps))), start_s + (reps - 1) * gap + 7 * unit_s


def sweep(mode: str, aircraft_cls: str = "light", *, amplitude_deg: float | None = None,
          f_start_hz: float | None = None, f_end_hz: float | None = None, duration_s: float | None = None,
          start_s: float = 5.0, tail_s: float = 8.0) -> Manoeuvre:
    """A logarithmic frequency sweep of the mode's control (:data:`SWEEP_MODES`), tapered 2 s at
    each end, after ``start_s`` of steady trim and followed by ``tail_s`` of free response (so the
    record starts and ends near trim, as the whole-record Fourier estimate wants).

    Raises
    ------
    FlightConditionError
        For a mode without a sweep (phugoid, spiral: too slow for a sweep of practical length) or
        an unknown class.
    """
    if mode not in SWEEP_MODES:
        raise FlightConditionError(f"no frequency sweep for the {mode!r}; sweeps exist for {', '.join(SWEEP_MODES)} "
                                   "(the phugoid and spiral are too slow: use their free responses)")
    if aircraft_cls not in _SWEEPS:
        raise FlightConditionError(f"unknown aircraft class {aircraft_cls!r}; classes: {', '.join(_SWEEPS)}")
    channel, amp, f0, f1, dur = _SWEEPS[aircraft_cls][mode]
    amp = amplitude_deg if amplitude_deg is not None else amp
    f0 = f_start_hz if f_start_hz is not None else f0
    f1 = f_end_hz if f_end_hz is not None else f1
    dur = duration_s if duration_s is not None else dur
    sig = Sweep(amp * _DEG, f_start_hz=f0, f_end_hz=f1, duration_s=dur, start_s=start_s, kind="log",
                taper_s=min(2.0, dur / 4))
    end = start_s + dur
    desc = f"{channel} log sweep {f0:g}-{f1:g} Hz, {amp:g} deg, {dur:g} s"
    return Manoeuvre(mode, (Input(channel, sig),), end, end + tail_s, desc)
