"""One mode from one record, by every method that applies: the identification a test point ends in.

:func:`identify_mode` runs, on a flight record (simulated or imported), the methods of this package
that suit the mode and the record, and puts their estimates in one shape:

- **modal** (:func:`lab.ident.modal.identify_modal`) on the free response after the input, fitted
  jointly on the mode's channels (:data:`MODAL_CHANNELS`). The segment is chosen in two passes:
  first the whole free response; then, for the short period and Dutch roll, a segment of
  :data:`SEGMENT_TIME_CONSTANTS` time constants of the mode found (at least
  :data:`SEGMENT_MIN_PERIODS` periods), so that slower modes that a short record cannot resolve do
  not bias it. A record too noisy for the whole segment is retried on shorter ones. The spiral
  flown in turbulence is read instead from the bank's interval means as a first-order process the
  gusts drive (:func:`lab.ident.modal.identify_spiral_in_gusts`).
- **equation error** (:func:`lab.ident.equation_error.equation_error`) on the decoupled model of
  the mode's axis, with the inputs that actually move in the record (a rudder doublet does not
  identify aileron derivatives), the differentiation window scaled to the mode's period, in the
  air-data form (forces from the accelerometers) when the record has them
  (:func:`translational_form`).
- **output error** (:func:`lab.ident.output_error.output_error_from_equation_error`) started from
  the equation-error model.
- **frequency domain** (:mod:`lab.ident.frequency`) when the input is a sweep or a multisine: the
  frequency response of the mode's characteristic output to its control, with coherence, and a
  low-order equivalent-system fit (:data:`FREQUENCY_FORMS`).

Every estimate is reported as ``{"wn_rad_s", "zeta", "wn_ci95", "zeta_ci95", "method"}`` for the
oscillatory modes, ``{"time_constant_s", "time_constant_ci95", ...}`` for the roll and
``{"eigenvalue_1_s", "eigenvalue_ci95", ...}`` (positive when divergent) for the spiral. A method
that cannot work on the record says why in ``failures`` instead of guessing.

Pure numpy/scipy/pandas: no simulator.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from lab.errors import FlightLabError, InsufficientDataError, MissingChannelsError, RecordError
from lab.ident.budget import budget_of
from lab.ident.equation_error import (INPUT_CHANNELS, OPERATING_POINT_KEYS, check_operating_point, equation_error,
                                     operating_point_value_ok)
from lab.ident.compatibility import compatibility_problems
from lab.units import G0_M_S2, KT_TO_M_S
from lab.ident.modal import MODE_BANDS, OSCILLATORY_MODES, identify_modal, identify_spiral_in_gusts
from lab.ident.output_error import FISHER_SINGULAR_CONDITION, output_error_from_equation_error

__all__ = ["METHODS", "MODAL_CHANNELS", "FREQUENCY_FORMS", "ModeIdentification", "identify_mode",
           "summary_of", "compare_with_truth", "primary_estimate", "primary_method", "moving_inputs",
           "translational_form", "record_turbulent", "record_operating_point", "ee_states", "PREFERENCE",
           "with_body_velocities", "with_specific_forces", "record_surface_hold", "SURFACE_HOLDS", "PHUGOID_ROW_REGRESSORS",
           "PREFERENCE_BY_MODE", "TURBULENT_PREFERENCE"]

METHODS = ("modal", "equation_error", "instrumental_variable", "output_error", "frequency")

#: Channels fitted jointly by the modal method (same roots, own amplitudes).
MODAL_CHANNELS: dict[str, list[str]] = {
    "short_period": ["q_rad_s", "alpha_rad"],
    "phugoid": ["theta_rad"],
    "dutch_roll": ["r_rad_s"],
    "roll": ["p_rad_s"],
    "spiral": ["phi_rad"],
}

#: The decoupled model each mode belongs to.
AXES = {"short_period": "longitudinal", "phugoid": "longitudinal", "dutch_roll": "lateral",
        "roll": "lateral", "spiral": "lateral"}

#: States of the decoupled models fitted by equation and output error: Cook's four-state models
#: (heading leaves the lateral one: it is a pure integrator, and a free ψ row only blurs the
#: naming of the spiral).
EE_STATES = {"longitudinal": ["u", "w", "q", "theta"], "lateral": ["v", "p", "r", "phi"]}

#: The phugoid's model in turbulence adds the height (air-data form; ḣ = u sin θ − w cos θ known,
#: the density gradient's X_h, Z_h, M_h estimated), as its truth does (the longitudinal-with-height
#: model): the jetstream's phugoid at 10 000 ft is 2.6 % faster with it. Noise-free its Z_u came
#: out 6 % off without it (−0.153 against −0.1445 1/s; with it −0.1447), and in light turbulence
#: (20 seeds, least squares) the jetstream phugoid read +1.5 ± 2.6 % (worst 6.0 %), ζ
#: +0.005 ± 0.005 without it, +1.4 ± 2.2 % (4.2 %), ζ −0.001 ± 0.008 with it. Not in still air:
#: there output error (the reported method) starts from this model, and with the height it was
#: ill-conditioned (Fisher condition 5e17; c172p, light instrumentation: ω_n +5 %, ζ +0.08).
PHUGOID_STATES = ["u", "w", "q", "theta", "h"]


#: The phugoid's row-only regressors in the accelerometer form (:func:`lab.ident.equation_error.equation_error`'s
#: ``row_regressors``): θ in the axial-force row, for the turbulent phugoid (the model with the
#: height state). A propeller's thrust lags the speed through the engine's own states (propeller
#: speed, manifold pressure), which the model does not hold; a lagging force is in phase with u̇,
#: −g θ in the phugoid, and the force rows regress no attitude. Light turbulence, the campaign's
#: records, seeds 1000-1029, least squares: the pa28's phugoid ω_n +0.62 ± 0.61 % without it, the
#: c172p's +0.76 ± 1.08 %, the jetstream's +0.59 ± 0.91 % (docs/modes.md, "The phugoid's bias,
#: looked for once more"). Always regressed: an entry test (|t| >= 2) left it out in the records
#: where it was weak, and those read the ω_n about one standard error high (c172p: z-mean +1.10 in
#: the 14 records without it, +0.05 in the 16 with it), the pretest's bias.
PHUGOID_ROW_REGRESSORS = {"u": ("theta",)}


def ee_states(mode: str, form: str, record, turbulent: bool = False) -> list[str]:
    """The states equation and output error fit for ``mode`` (:data:`EE_STATES`; in turbulence the
    phugoid's :data:`PHUGOID_STATES` in the air-data form when the record has a finite height; a
    twin's lateral model with its differential propeller speed ``dn`` when the record holds it,
    :func:`with_propeller_differential`)."""
    if (turbulent and mode == "phugoid" and form == "accelerometer" and "h_m" in record
            and np.all(np.isfinite(np.asarray(record["h_m"], float)))):
        return list(PHUGOID_STATES)
    states = list(EE_STATES[AXES[mode]])
    if mode in PROPELLER_DIFFERENTIAL_MODES and _propeller_differential_moves(record):
        states.append("dn")
    return states


#: mode -> states whose regressor instruments itself in instrumental variables
#: (:func:`lab.ident.equation_error.equation_error`'s ``iv_own_instruments``). The short period's
#: record (twelve 3-2-1-1s, 25 s) barely moves the speed: the model's simulated u is a weak
#: instrument for u, and weak instruments give IV estimates heavy tails. Light turbulence, the
#: campaign's records, seeds 1100-1299 (which the benchmark does not judge): with the simulated u
#: the c172p's short-period ζ read −0.003 ± 0.017 (worst 0.106; three seeds past 0.04, their
#: intervals 20-50 times the usual width) and the jetstream's +0.003 ± 0.024 (worst 0.31); with u
#: as its own instrument −0.003 ± 0.013 (worst 0.042) and +0.001 ± 0.008 (0.028), ω_n worst 2.1 %
#: and 2.0 % (were 1.9 % and 4.0 %), intervals holding both 190 and 185 of 200 (were 193, 193;
#: z-spreads ζ 0.88 and 0.89). The u column's derivatives (X_u, Z_u, M_u) then carry the gusts'
#: correlation with u, which hardly moves the short period. The roll's v as its own instrument
#: changed nothing (T worst 5.3 % and 4.5 % either way).
IV_OWN_INSTRUMENTS: dict[str, tuple[str, ...]] = {"short_period": ("u",)}

#: mode -> (state whose row's residual sets the filter, autoregression order) of the prewhitening
#: in instrumental variables (``prewhiten_state``, ``prewhiten_order`` of
#: :func:`lab.ident.equation_error.equation_error`), and mode -> inputs whose delay is estimated
#: beside the derivatives (``input_delays``). The roll's: its p row's residual is the roll gust's
#: L_p p_g, coloured (MIL-F-8785C: τ_p about 0.37 s), and the filter weights the bands where it is
#: small; weighted so, the estimate hangs on the aileron's timing against the gyro, which the
#: first-order delay absorbs (a simulator's Euler step places it about 0.2 ms off; a real
#: record's skews are larger). Light turbulence and instrumentation, the campaign's roll records
#: at 480 Hz, seeds 1100-1199 (which the benchmark does not judge; docs/modes.md, "The roll,
#: prewhitened"): c172p T −0.35 ± 2.20 % (worst 5.31 %) plain, −0.75 ± 1.14 % (3.09 %) with the
#: filter alone, −0.08 ± 1.21 % (3.44 %) with the filter and the delay, intervals 99, 91 and
#: 98/100; jetstream −0.30 ± 1.71 % (4.31 %), −0.13 ± 1.21 % (3.16 %), −0.10 ± 1.26 % (3.56 %),
#: 97, 97 and 97/100. Orders 2, 4 and 8 with the delay: c172p ± 1.46, 1.23, 1.20 %, jetstream
#: ± 1.37, 1.33, 1.28 %. Noise-free −0.09 % and +0.11 % (plain −0.34 %, +0.01 %). In turbulence
#: only (a record the pipeline takes as turbulent): in still air the campaign's roll is one aileron
#: pulse, which times the aileron to ± 1-2 ms, and the c172p's calm seeds 1000-1002 read T +1.5,
#: +0.3, −0.6 % plain against +2.8, −1.0, −1.2 % prewhitened and timed.
IV_PREWHITEN: dict[str, tuple[str, int]] = {"roll": ("p", 6)}
IV_INPUT_DELAYS: dict[str, tuple[str, ...]] = {"roll": ("xi",)}

#: Lateral modes whose model holds a twin's differential propeller speed (:func:`with_propeller_differential`).
#: Not the roll: its root moves 0.02 % with the propellers (jetstream: −2.7304 with their speeds
#: frozen, −2.7309 free), and the state's five more parameters cost precision. Over seeds 1000-1199
#: in light turbulence (instrumental variables) the roll time constant read −0.25 ± 1.81 % (worst
#: 4.4 %) without it, −0.41 ± 2.88 % (worst 9.0 %) with it. The Dutch roll's ζ moves 0.0017
#: (frozen 0.1424, free 0.1407) and the spiral root changes sign (−0.0017 frozen, +0.0017 free).
PROPELLER_DIFFERENTIAL_MODES = ("dutch_roll", "spiral")

#: A differential propeller speed that moves less than this (rms about its mean) is not a state of
#: the model: a governor that holds both propellers exactly leaves nothing to regress on [rad/s].
PROPELLER_DIFFERENTIAL_MIN_RMS_RAD_S = 1e-4


def with_propeller_differential(record):
    """``record`` with ``prop_speed_diff_rad_s`` (engine 0 minus engine 1) added when it is a twin's:
    it has ``prop_speed_0_rad_s`` and ``prop_speed_1_rad_s``, finite, and no third engine's.

    A twin's yaw rate changes its two propellers' inflow in opposite senses (Δu = ∓ r y_e), their
    speeds part, and the thrust difference yaws it back a second later (the propellers' own lag):
    an engine state in the lateral dynamics. The lateral truth holds it (the linearisation's
    rigid-body roots are those of the airframe with its engines), a four-state lateral model cannot:
    on the jetstream (r → Δn 30 rpm per rad/s, Δn time constant 1.04 s) noise-free the Dutch roll's ζ
    read −0.0010 at the 3° rudder 3-2-1-1 and −0.0030 at 0.375° (the estimate moved with the
    amplitude), with ``dn`` in the model +0.0009 to +0.0011 at every amplitude from 0.375° to 6°;
    in light turbulence (seeds 1000-1199, instrumental variables) ζ −0.0017 ± 0.0047 without it,
    +0.0001 ± 0.0052 with it, and the intervals held the truth in 177 and 181 of 200.

    Real records: map the propeller (N_p) channels to ``prop_speed_0_rad_s`` and
    ``prop_speed_1_rad_s`` (unit ``rpm`` is known), or give the difference as
    ``prop_speed_diff_rad_s``. A record whose speeds hold NaN is returned unchanged (no ``dn``)."""
    if "prop_speed_diff_rad_s" in record or not ("prop_speed_0_rad_s" in record and "prop_speed_1_rad_s" in record):
        return record
    if "prop_speed_2_rad_s" in record:
        return record
    n0 = np.asarray(record["prop_speed_0_rad_s"], float)
    n1 = np.asarray(record["prop_speed_1_rad_s"], float)
    if not (np.all(np.isfinite(n0)) and np.all(np.isfinite(n1))):
        return record
    frame = record.to_frame()
    frame["prop_speed_diff_rad_s"] = n0 - n1
    return type(record)(frame, record.meta)


def with_body_velocities(record) -> tuple[object, str | None]:
    """``record`` with the body-axis air-relative velocities made from the air data when it lacks
    them, and a note saying so (None when nothing was made).

    A flight-test record measures the true airspeed and the flow angles (a boom's vanes), not the
    body velocities; the air-data form of equation and output error regresses on exactly these
    air-relative velocities: ``u = V cos α cos β``, ``v = V sin β``, ``w = V sin α cos β``
    (``V_tas_m_s``, ``alpha_rad``, ``beta_rad``; without ``beta_rad`` β = 0 for u and w, and no v).
    Only missing channels are made. A NaN in the air data carries into them, and the note names
    the source channels with how many samples they miss, so a method that cannot use NaN says so
    (and points to ``--fill-gaps-s``) instead of reporting the made channels missing."""
    if "V_tas_m_s" not in record:
        return record, None
    V = np.asarray(record["V_tas_m_s"], float)
    a = np.asarray(record["alpha_rad"], float) if "alpha_rad" in record else None
    b = np.asarray(record["beta_rad"], float) if "beta_rad" in record else None
    made = {}
    cb = np.cos(b) if b is not None else 1.0
    if a is not None:
        if "u_m_s" not in record:
            made["u_m_s"] = V * np.cos(a) * cb
        if "w_m_s" not in record:
            made["w_m_s"] = V * np.sin(a) * cb
    if b is not None and "v_m_s" not in record:
        made["v_m_s"] = V * np.sin(b)
    if not made:
        return record, None
    frame = record.to_frame()
    for k, v in made.items():
        frame[k] = v
    src = "V_tas_m_s, " + ", ".join(c for c in ("alpha_rad", "beta_rad") if c in record)
    note = (f"{', '.join(made)} made from the air data ({src}): u = V cos α cos β, v = V sin β, "
            "w = V sin α cos β")
    gaps = {c: int(np.sum(~np.isfinite(x))) for c, x in (("V_tas_m_s", V), ("alpha_rad", a), ("beta_rad", b))
            if x is not None}
    gaps = {c: n for c, n in gaps.items() if n}
    if gaps:
        note += ("; the NaN samples of " + ", ".join(f"{c} ({n})" for c, n in gaps.items())
                 + " carry into them (flightlab identify --fill-gaps-s S bridges short gaps)")
    return type(record)(frame, record.meta), note


def with_specific_forces(record) -> tuple[object, str | None]:
    """``record`` with the accelerometers' specific forces made from the load factors when it has
    those and not these, and a note saying so (None when nothing was made): a flight-test record
    often logs ``nx, ny, nz`` [g], and the air-data form of equation error (and instrumental
    variables, which run on it) reads ``ax, ay, az`` [m/s²]: ``ax = g0 nx``, ``ay = g0 ny``,
    ``az = −g0 nz`` (:data:`lab.records.CHANNELS`: nz is positive up, az along body z, down)."""
    made = {}
    for n, a, sign in (("nx", "ax_m_s2", 1.0), ("ny", "ay_m_s2", 1.0), ("nz", "az_m_s2", -1.0)):
        if n in record and a not in record:
            made[a] = sign * G0_M_S2 * np.asarray(record[n], float)
    if not made:
        return record, None
    frame = record.to_frame()
    for k, v in made.items():
        frame[k] = v
    return type(record)(frame, record.meta), (f"{', '.join(made)} made from the load factors: ax = g0 nx, "
                                              "ay = g0 ny, az = −g0 nz")


def _propeller_differential_moves(record) -> bool:
    if "prop_speed_diff_rad_s" not in record:
        return False
    d = np.asarray(record["prop_speed_diff_rad_s"], float)
    return bool(np.all(np.isfinite(d)) and np.std(d) > PROPELLER_DIFFERENTIAL_MIN_RMS_RAD_S)

#: Frequency-domain method: (input channel, output channel, transfer-function form) per mode.
FREQUENCY_FORMS: dict[str, tuple[str, str, str]] = {
    "short_period": ("elevator_rad", "q_rad_s", "short_period_q"),
    "dutch_roll": ("rudder_rad", "r_rad_s", "dutch_roll_r"),
    "roll": ("aileron_rad", "p_rad_s", "roll_p"),
}

#: Spectral estimator of the frequency method: the whole-record Fourier ratio, unbiased on a sweep
#: flown from trim back to trim (Welch's segment averaging biases short sweeps near the record
#: ends without the coherence showing it; measured 8 % low in ω_n on a 40 s sweep).
FREQUENCY_ESTIMATOR = "fourier"

#: Modes given the second modal pass. Not the roll: a segment of a few roll time constants leaves
#: the Dutch roll (in p through the roll-yaw coupling) unresolved, and with light instrumentation
#: noise the roll time constant came out 20-35 % long on the c172p (the whole free response,
#: Dutch roll fitted with it: within 3 %).
SECOND_PASS_MODES = ("short_period", "dutch_roll")
#: Second modal pass: segment length in time constants 1/|Re λ| of the mode found ...
SEGMENT_TIME_CONSTANTS = 8.0
#: ... but never fewer than this many periods of it.
SEGMENT_MIN_PERIODS = 2.0

#: Order in which a mode's single "identified" estimate is chosen among the methods that worked.
PREFERENCE = ("output_error", "modal", "frequency", "equation_error", "instrumental_variable")

#: Still-air exceptions to :data:`PREFERENCE`. The spiral's root is read from its free response
#: first: the bank's decay (or growth) is the root itself, where the model-based methods get it
#: as a near-cancellation of derivatives (L_v N_r − L_r N_v), each with its own error, that the
#: small bank the spiral is released from (``lab.flight.excite``) barely excites. Still air,
#: instrumentation, 10 seeds: c172p modal −0.0004 ± 0.0006 1/s (worst 0.0013), intervals 10/10,
#: output error +0.0075 ± 0.0078 (0.024), 8/10; jetstream modal −0.00001 ± 0.00006, 10/10,
#: output error's Fisher matrix singular (no interval).
PREFERENCE_BY_MODE = {"spiral": ("modal", "output_error", "equation_error", "instrumental_variable")}

#: The same in turbulence. Output error and the modal method assume that only the controls drive
#: the aircraft; gusts break that. The air-data equation error's force equations use the measured
#: air-relative velocities, so the translational gusts do not bias it, but the rotary gusts do;
#: instrumental variables on it are consistent under them, with intervals to match (bench_modes,
#: c172p, light turbulence, 10 seeds: Dutch roll +0.3 +- 1.3 %, worst 2.1 %, against least
#: squares +1.6 +- 1.2 %, intervals 2/10, and output error +1.8 +- 7.1 %). Two exceptions: the
#: phugoid, where the long gust-driven record leaves the instruments weak (instrumental variables
#: worst 13 %, least squares 4.7 %), and the spiral, whose free response the modal method reads best.
TURBULENT_PREFERENCE = ("instrumental_variable", "equation_error", "frequency", "output_error", "modal")
TURBULENT_PREFERENCE_BY_MODE = {"spiral": ("modal", "instrumental_variable", "equation_error", "output_error"),
                                "phugoid": ("equation_error", "instrumental_variable", "output_error", "modal")}

#: An input moves when its range exceeds this many times its sample-to-sample noise estimate.
MOVING_INPUT_RATIO = 10.0


@dataclass
class ModeIdentification:
    """All the estimates of one mode from one record.

    Attributes
    ----------
    mode : str
    estimates : dict
        method -> summary (the ``identified`` shape of the module docstring).
    results : dict
        method -> the method's own result object (ModalEstimate, EquationErrorResult,
        OutputErrorResult, (FrequencyResponse, TransferFunctionFit)), for plots and detail.
    failures : dict
        method -> why it gave nothing on this record.
    segment : dict
        ``start_s``, ``end_s`` of the free response used by the modal method.
    notes : list of str
    operating_point : dict or None
        The test point's trim the identification used (the record's, with any given over it key
        by key), or None when neither gave one.
    """

    mode: str
    estimates: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict, repr=False)
    failures: dict = field(default_factory=dict)
    segment: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    turbulent: bool = False
    operating_point: dict | None = field(default=None, repr=False)

    @property
    def primary(self) -> dict | None:
        """The preferred estimate (:data:`PREFERENCE` with its per-mode exceptions, or
        :data:`TURBULENT_PREFERENCE` when the record was flown in turbulence), or None when every
        method failed."""
        return primary_estimate(self.estimates, mode=self.mode, turbulent=self.turbulent)

    def to_dict(self) -> dict:
        return {"name": self.mode, "identified": self.primary, "methods": dict(self.estimates),
                "failures": dict(self.failures), "segment": dict(self.segment), "notes": list(self.notes),
                "turbulent": self.turbulent}


def primary_method(estimates: dict, *, mode: str | None = None, turbulent: bool = False) -> str | None:
    """The method whose estimate is reported as *the* identified value (:data:`PREFERENCE` and
    :data:`PREFERENCE_BY_MODE`, or in turbulence :data:`TURBULENT_PREFERENCE` and its per-mode
    table; an output-error fit that did not converge, or whose
    record did not identify its parameters (no interval), is passed over)."""
    order = (TURBULENT_PREFERENCE_BY_MODE.get(mode, TURBULENT_PREFERENCE) if turbulent
             else PREFERENCE_BY_MODE.get(mode, PREFERENCE))
    for m in order:
        if m in estimates and estimates[m].get("converged", True) and estimates[m].get("parameters_identified", True):
            return m
    return next(iter(estimates), None)


def primary_estimate(estimates: dict, *, mode: str | None = None, turbulent: bool = False) -> dict | None:
    m = primary_method(estimates, mode=mode, turbulent=turbulent)
    return None if m is None else estimates[m]


def record_turbulent(record) -> bool:
    """Whether the record says it was flown in turbulence (``meta["turbulence"]``, as
    :func:`lab.flight.fly.fly` writes it, or ``true`` in a foreign record's sidecar)."""
    t = (getattr(record, "meta", None) or {}).get("turbulence")
    return bool(t) and str(t).lower() not in ("none", "off", "false", "0", "calm")


#: Off-axis body-rate wander [rad/s] (0.5 s means, trend removed) past which a record that does not
#: say it was flown in turbulence gets a note that it looks turbulent (and past 4 times its sensor
#: noise), over the record's last quarter. Measured on the lab's campaign records: still air
#: 0.0005-0.0038 rad/s (noise-free and light instrumentation, the pa28's short period and the
#: jetstream's Dutch roll), light turbulence 0.015-0.054 (those and the c172p's phugoid, the
#: jetstream's spiral: 65 of 65 records).
TURBULENCE_HINT_RATE_RAD_S = 0.007


def turbulence_hint(record, mode: str) -> str | None:
    """A note when ``record`` does not say it was flown in turbulence but looks it: the rates of the
    axis the manoeuvre does not excite (p and r for a longitudinal mode, q for a lateral one) wander
    over the record's last quarter past :data:`TURBULENCE_HINT_RATE_RAD_S` and four times their
    sensor noise; the decoupled axes stay quiet in still air once the input's coupling has gone.
    None otherwise (or when the record says)."""
    from lab.ident.output_error import input_noise_std

    if "turbulence" in (getattr(record, "meta", None) or {}):
        return None
    t = np.asarray(record.t_s, float)
    if t.size < 40:
        return None
    k = max(1, int(round(0.5 / float(np.median(np.diff(t))))))
    worst = None
    for ch in (("p_rad_s", "r_rad_s") if AXES[mode] == "longitudinal" else ("q_rad_s",)):
        if ch not in record:
            continue
        x = np.asarray(record[ch], float)[int(0.75 * t.size):]        # the last quarter: the input's coupling gone
        if not np.all(np.isfinite(x)) or x.size < 4 * k:
            continue
        sm = np.convolve(x, np.ones(k) / k, mode="valid")
        i = np.arange(sm.size, dtype=float)
        wander = float(np.std(sm - np.polyval(np.polyfit(i, sm, 1), i)))
        noise = float(input_noise_std(x)[0])
        if wander > TURBULENCE_HINT_RATE_RAD_S and wander > 4.0 * noise and (worst is None or wander > worst[1]):
            worst = (ch, wander, noise)
    if worst is None:
        return None
    ch, wander, noise = worst
    return (f"the record does not say whether it was flown in turbulence, and it looks it: {ch}, an axis the "
            f"{mode} does not excite, wanders {wander:.3g} rad/s rms over the record's last quarter (0.5 s means; its "
            f"sensor noise {noise:.2g}), where "
            "still air leaves it under 0.004. It was taken as still air: if it was turbulent, give turbulent=True "
            "(--turbulent), which chooses the methods that treat the gusts")


# ------------------------------------------------------------------------------------------------
def summary_of(mode: str, ident, method: str) -> dict:
    """The common summary of an :class:`~lab.ident.equation_error.IdentifiedMode` (equation or
    output error) for ``mode``."""
    if mode in OSCILLATORY_MODES:
        if not ident.oscillatory:
            raise InsufficientDataError(f"the {method} model's {mode} is not oscillatory ({ident.eigenvalue:.4g})")
        return {"wn_rad_s": float(ident.wn_rad_s), "zeta": float(ident.zeta),
                "wn_ci95": _pair(ident.wn_ci_rad_s), "zeta_ci95": _pair(ident.zeta_ci),
                "wn_se": ident.wn_std_rad_s, "zeta_se": ident.zeta_std, "method": method}
    lam = float(ident.eigenvalue.real)
    lo, hi = _pair(ident.real_ci_1_s) or (None, None)
    if mode == "roll":
        ci = None if lo is None or hi is None or hi >= 0 else [-1.0 / lo, -1.0 / hi]
        return {"time_constant_s": -1.0 / lam, "time_constant_ci95": ci,
                "time_constant_se": ident.time_constant_std_s, "eigenvalue_1_s": lam, "method": method}
    return {"eigenvalue_1_s": lam, "eigenvalue_ci95": None if lo is None else [lo, hi],
            "time_constant_s": -1.0 / lam if lam != 0 else None, "method": method}


def _pair(v):
    return None if v is None else [float(v[0]), float(v[1])]


def compare_with_truth(mode: str, estimate: dict, truth: dict) -> dict:
    """Errors of an estimate against the truth: ``wn_rel_error`` [-], ``zeta_error`` [-] and whether
    each 95 % interval covers the truth (oscillatory); ``time_constant_rel_error`` (roll);
    ``eigenvalue_error_1_s`` (spiral)."""
    def covers(ci, x):
        return None if ci is None or x is None else bool(ci[0] <= x <= ci[1])

    if mode in OSCILLATORY_MODES:
        return {"wn_rel_error": estimate["wn_rad_s"] / truth["wn_rad_s"] - 1.0,
                "zeta_error": estimate["zeta"] - truth["zeta"],
                "wn_covered": covers(estimate.get("wn_ci95"), truth["wn_rad_s"]),
                "zeta_covered": covers(estimate.get("zeta_ci95"), truth["zeta"])}
    if mode == "roll":
        return {"time_constant_rel_error": estimate["time_constant_s"] / truth["time_constant_s"] - 1.0,
                "time_constant_covered": covers(estimate.get("time_constant_ci95"), truth["time_constant_s"])}
    return {"eigenvalue_error_1_s": estimate["eigenvalue_1_s"] - truth["eigenvalue_1_s"],
            "eigenvalue_covered": covers(estimate.get("eigenvalue_ci95"), truth["eigenvalue_1_s"])}


def record_operating_point(record) -> dict | None:
    """The trim the record's meta gives for its test point (a lab flight's ``meta["trim"]``):
    ``{"V_tas_m_s", "alpha_rad", "theta_rad"}`` with the finite ones, or None when it gives none."""
    trim = record.meta.get("trim") if hasattr(record, "meta") else None
    if not isinstance(trim, dict):
        return None
    out = {}
    for k in OPERATING_POINT_KEYS:
        try:
            v = float(trim[k])
        except (KeyError, TypeError, ValueError):
            continue
        if operating_point_value_ok(k, v):
            out[k] = v
    return out or None


def moving_inputs(record, names=("eta", "xi", "zeta", "throttle")) -> list[str]:
    """The model inputs whose channel moves in the record: range above :data:`MOVING_INPUT_RATIO`
    times a noise estimate (sd of the first differences / √2) and above 1e-5 (rad or lever)."""
    out = []
    for n in names:
        ch = INPUT_CHANNELS[n]
        if ch not in record:
            continue
        x = np.asarray(record[ch], float)
        x = x[np.isfinite(x)]
        if x.size < 3:
            continue
        noise = float(np.std(np.diff(x)) / math.sqrt(2.0))
        rng = float(np.ptp(x))
        if rng > 1e-5 and rng > MOVING_INPUT_RATIO * noise:
            out.append(n)
    return out


#: How a record's control-surface samples are read between samples, by what they are
#: (``meta["surface_sampling"]``): ``"interval_mean"`` (the lab's records: each row holds the mean
#: of the surface over its interval, the position acting over it) is a zero-order hold; ``"point"``
#: (a data system's sample of the position at the sample time) is linear between samples. A step
#: between two point samples is otherwise timed, by the hold, half a sample late on average: the
#: c172p's short period (a 2° doublet of instantaneous steps, a 120 Hz record taken every fourth row
#: at its four phases, output error; flown at 30 Hz: 7.211 rad/s, ζ 0.593) read ω_n +1.0 ± 1.2 %,
#: ζ +0.010 ± 0.009 with the hold and +0.0 ± 0.8 %, +0.003 ± 0.006 linear; with light
#: instrumentation (seeds 1-2) +2.8 ± 2.3 %, +0.045 ± 0.043 against −0.6 ± 1.3 %, −0.013 ± 0.052.
#: (Steps that sharp at 30 Hz leave ζ to the edges' phase either way; a real actuator's are smoother.)
SURFACE_HOLDS = {"interval_mean": "zoh", "point": "linear"}


def record_surface_hold(record) -> tuple[str, str]:
    """The input hold for the derivative methods (``"zoh"`` or ``"linear"``) and what it rests on:
    the record's ``meta["surface_sampling"]`` (:data:`SURFACE_HOLDS`), else a lab flight's own
    (a record with the lab's flight meta: interval means), else point samples (a table from
    elsewhere)."""
    how = record.meta.get("surface_sampling")
    if how is not None:
        if how not in SURFACE_HOLDS:
            raise RecordError(f"meta surface_sampling {how!r} is not one of {', '.join(SURFACE_HOLDS)}: say whether the "
                              "record's surface positions are interval means or point samples")
        return SURFACE_HOLDS[how], how
    if "sim_dt_s" in record.meta and "lab_version" in record.meta:
        return "zoh", "interval_mean"
    return "linear", "point"


def translational_form(record, axes: str) -> str:
    """``"accelerometer"`` when the record has the accelerometers and air-relative velocities the
    air-data form of equation error needs for ``axes`` (``ax, az`` / ``ay``, and ``u, w, theta``),
    else ``"derivative"``. The air-data form regresses the measured specific forces on the measured
    air-relative velocities, so gusts do not bias its force equations, and it was as good or better
    in still air (c172p, four seeds of light instrumentation noise: spiral -0.0008 +- 0.0035 1/s
    against -0.031 +- 0.010 by differentiated velocities; roll time constant +0.06 +- 0.56 % against
    +1.2 +- 1.2 %)."""
    return "derivative" if air_data_missing(record, axes) else "accelerometer"


def air_data_missing(record, axes: str) -> list[str]:
    """The channels of the air-data form of equation error for ``axes`` that ``record`` lacks or
    holds NaN in (:func:`translational_form`)."""
    need = ("ax_m_s2", "az_m_s2") if axes == "longitudinal" else ("ay_m_s2",)
    need += ("u_m_s", "w_m_s", "theta_rad")
    return [c for c in need if not (c in record and np.all(np.isfinite(np.asarray(record[c], float))))]


def _is_frequency_input(record, input_channel: str) -> bool:
    """Whether the record's ``meta["inputs"]`` (as :func:`lab.flight.fly.fly` writes them) hold a
    sweep or a multisine on the control whose surface channel is ``input_channel``."""
    for entry in record.meta.get("inputs") or []:
        if (isinstance(entry, dict) and entry.get("kind") in ("sweep", "multisine")
                and input_channel.startswith(str(entry.get("channel", "")) + "_")):
            return True
    return False


# ------------------------------------------------------------------------------------------------
def _modal(record, mode, start_s, end_s, channels, turbulent=False):
    if mode == "spiral" and turbulent:
        # the gusts' wander of the bank decays at the spiral's rate too: read it as process noise
        # (lab.ident.modal.identify_spiral_in_gusts) instead of as measurement noise about a free
        # decay. The campaign's records (light turbulence and instrumentation, seeds 1000-1029,
        # three releases; benchmarks/study_spiral_gusts.py): c172p -0.0054 +- 0.017 1/s (worst
        # 0.052), intervals 30/30; jetstream -0.0037 +- 0.0053 (0.019), 27/30. The free-response
        # fit on the same records: -0.044 +- 0.081 (8 of 30 refused) and -0.002 +- 0.019, its
        # intervals 13/22 and 14/30 (before its interval held the trim window's error).
        return identify_spiral_in_gusts(record, start_s=start_s, end_s=end_s)
    chans = [c for c in (channels or MODAL_CHANNELS[mode]) if c in record] or [MODAL_CHANNELS[mode][0]]
    est = None
    try:
        est = identify_modal(record, mode=mode, channels=chans, start_s=start_s, end_s=end_s)
    except InsufficientDataError as first:
        # too noisy or too weak over the whole free response: the mode may have died out long
        # before the end (a well-damped short period in a long record). Try shorter segments.
        t = record.t_s
        t0 = start_s if start_s is not None else _free_start(record)
        t1 = end_s if end_s is not None else float(t[-1])
        length = (t1 - t0) / 2.0
        while est is None and length > 0:
            try:
                est = identify_modal(record, mode=mode, channels=chans, start_s=t0, end_s=t0 + length)
            except InsufficientDataError as e:
                length /= 2.0
                if "shorter than" in str(e) or "samples" in str(e):
                    break
        if est is None:
            # the whole segment's reason: the shorter tries' messages name segments nobody asked for
            raise first from None
    # second pass on a segment matched to the mode found
    lam = est.eigenvalue
    if mode in SECOND_PASS_MODES and lam.real < 0:
        seg0 = est.diagnostics["start_s"]
        length = SEGMENT_TIME_CONSTANTS / abs(lam.real)
        if lam.imag > 0:
            length = max(length, SEGMENT_MIN_PERIODS * 2 * math.pi / lam.imag)
        if seg0 + length < est.diagnostics["end_s"] - 1e-9:
            try:
                est2 = identify_modal(record, mode=mode, channels=chans, start_s=seg0, end_s=seg0 + length)
                est2.diagnostics["segment_pass"] = 2
                est = est2
            except InsufficientDataError:
                pass
    return est


#: The control channels whose last movement ends a mode's excitation (:func:`detected_input_end`).
MODE_INPUT_CHANNELS = {"short_period": ("elevator_rad",), "phugoid": ("elevator_rad",),
                       "dutch_roll": ("rudder_rad", "aileron_rad"), "roll": ("aileron_rad",),
                       "spiral": ("aileron_rad",)}


def check_segment(record, start_s: float | None, end_s: float | None) -> None:
    """A segment (``start_s``, ``end_s`` [s]) inside ``record``'s own time span, or one clear
    :class:`~lab.errors.RecordError` saying where the record runs."""
    t = np.asarray(record.t_s, float)
    if t.size == 0:
        raise RecordError("the record has no samples: nothing to identify")
    t0, t1 = float(t[0]), float(t[-1])
    half = 0.5 * float(np.median(np.diff(t))) if t.size > 1 else 0.0
    span = (f"the record runs from t = {t0:.6g} s to {t1:.6g} s (times are on the record's own clock, "
            "from its first sample's time): give times within it")
    for name, v in (("start_s", start_s), ("end_s", end_s)):
        if v is None:
            continue
        if isinstance(v, bool) or not (isinstance(v, numbers.Real) and math.isfinite(float(v))):
            raise RecordError(f"{name} must be a time [s], got {v!r}")
    if start_s is not None and not (t0 - half <= float(start_s) < t1):
        raise RecordError(f"the segment asked starts at start_s = {float(start_s):.6g} s, outside the record: {span}")
    if end_s is not None and not (t0 < float(end_s) <= t1 + half):
        raise RecordError(f"the segment asked ends at end_s = {float(end_s):.6g} s, outside the record: {span}")
    if start_s is not None and end_s is not None and not float(end_s) > float(start_s):
        raise RecordError(f"end_s ({float(end_s):.6g} s) must be after start_s ({float(start_s):.6g} s)")


def _input_window(record) -> tuple[float, float] | None:
    """The record's input times from its meta (``(first start, last end)`` [s]), or None."""
    from lab.ident.modal import _input_times
    try:
        return _input_times((getattr(record, "meta", None) or {}).get("inputs"))
    except (TypeError, ValueError, KeyError, AttributeError):
        return None


def _without_empty_channels(record):
    """``(record, note)``: the record without its channels that hold no finite sample (a failed
    sensor, an empty column a map named), and a note naming them; else ``(record, None)``. In
    review an α vane all NaN had the modal method say the segment held 0 samples and equation error
    blame the u, w it made from the air data."""
    from lab.records import FlightRecord

    frame = getattr(record, "_data", None)
    if frame is None:
        return record, None
    empty = [c for c in frame.columns if pd.api.types.is_numeric_dtype(frame[c]) and not np.isfinite(
        frame[c].to_numpy(float)).any()]
    if not empty:
        return record, None
    return FlightRecord(frame.drop(columns=empty), dict(record.meta)), (
        f"{', '.join(empty)} {'holds' if len(empty) == 1 else 'hold'} no finite sample (a failed sensor, or an empty "
        "column): left out, as if not logged"
        + (f"; drop {'it' if len(empty) == 1 else 'them'} from the column map to silence this"
           if (record.meta or {}).get("column_map") else ""))


def _inputs_on_record_clock(record):
    """``(record, note)``: the record without its ``meta["inputs"]`` when their times are not on its
    clock (the whole input window before its first sample or after its last: a table re-timed, say
    to the logger's clock, with the lab's sidecar kept), and a note saying so; else ``(record, None)``.
    In review such a record (time shifted by 1234.5 s, the doublet still at 3-4 s) had the modal
    method fit from the record's start, through the doublet: ω_n 4.90 rad/s against 7.15."""
    win = _input_window(record)
    t = np.asarray(getattr(record, "t_s", ()), float)
    if win is None or t.size < 2 or "segment_s" in (record.meta or {}):
        # (a segment cut from a record keeps its clock: input times before it are the record's; review)
        return record, None
    dt = float(np.median(np.diff(t)))
    if win[1] >= t[0] - dt and win[0] <= t[-1] + dt:
        return record, None
    from lab.records import FlightRecord

    meta = dict(record.meta)
    meta.pop("inputs", None)
    return FlightRecord(record._data, meta), (
        f"the record's input times ({win[0]:.6g}-{win[1]:.6g} s, from its sidecar) are not on its clock "
        f"({t[0]:.6g}-{t[-1]:.6g} s): they were left out, and where the excitation ends is found from the controls")


def detected_input_end(record, mode: str, *, end_s: float | None = None) -> tuple[float, str] | None:
    """When a record without input times (a foreign table) ends its excitation: ``(t [s], channel)``.

    For each of the mode's controls (:data:`MODE_INPUT_CHANNELS`) in the record: its rest value is
    the median of the record's last quarter (up to ``end_s``), its noise σ from the second
    differences (:func:`lab.ident.output_error.input_noise_std`); it moves where it departs from the
    rest by more than 5 σ and 2 % of its largest departure (σ at least the channel's smallest step
    when it steps in more than 5 % of its samples: a quantised channel's flicker). The time is the
    sample after the last such movement of any control that moves at all (largest departure over
    :data:`MOVING_INPUT_RATIO` σ). A channel's missing (NaN) samples are left out. None when no
    control moves, or one is still moving in the record's last tenth (no free response after it: a
    sweep, a pilot on the controls): :func:`input_end_status` says which."""
    status = input_end_status(record, mode, end_s=end_s)
    return (status["t_s"], status["channel"]) if status["status"] == "detected" else None


def input_end_status(record, mode: str, *, end_s: float | None = None, only: str | None = None) -> dict:
    """:func:`detected_input_end` with the reason when it finds no end: ``{"status", "t_s",
    "channel", "channels"}``, status ``detected``, ``still_moving`` (a control moves in the record's
    last tenth), ``no_motion`` (the controls in the record do not move: a free response alone) or
    ``no_control`` (no usable control channel of the mode: none in the record, or all NaN);
    ``channels`` the controls looked at; ``t_first_s`` where a control first moves and
    ``departure`` its largest departure from rest (the channel's unit), when one moves. ``only``:
    look at that channel alone."""
    from lab.ident.output_error import input_noise_std

    t_all = np.asarray(record.t_s, float)
    keep = t_all <= float(end_s) if end_s is not None else np.ones(t_all.size, bool)
    best, looked, moving_late, first, departure = None, [], None, None, 0.0
    for ch in MODE_INPUT_CHANNELS.get(mode, ()):
        if ch not in record or (only is not None and ch != only):
            continue
        u_all = np.asarray(record[ch], float)
        ok = keep & np.isfinite(u_all)
        t, u = t_all[ok], u_all[ok]
        if t.size < 20:
            continue
        looked.append(ch)
        rest = float(np.median(u[-max(5, u.size // 4):]))
        dev = np.abs(u - rest)
        sd = float(input_noise_std(u)[0])
        steps = np.abs(np.diff(u))
        steps = steps[steps > 0]
        if steps.size > 0.05 * u.size:      # a quantised channel flickers: its noise is a quantum
            sd = max(sd, float(np.min(steps)))
        big = float(dev.max())
        if not big > MOVING_INPUT_RATIO * max(sd, 1e-12):
            continue
        moving = np.flatnonzero(dev > max(5.0 * sd, 0.02 * big))
        first = float(t[moving[0]]) if first is None else min(first, float(t[moving[0]]))
        departure = max(departure, big)
        k = int(moving[-1])
        t0, t1 = float(t_all[keep][0]), float(t_all[keep][-1])
        if t[k] > t0 + 0.9 * (t1 - t0):
            moving_late = ch
            continue
        t_end = float(t[min(k + 1, t.size - 1)])
        if best is None or t_end > best[0]:
            best = (t_end, ch)
    extra = {"t_first_s": first, "departure": departure}
    if moving_late is not None:
        return {"status": "still_moving", "t_s": None, "channel": moving_late, "channels": looked, **extra}
    if best is not None:
        return {"status": "detected", "t_s": best[0], "channel": best[1], "channels": looked, **extra}
    return {"status": "no_motion" if looked else "no_control", "t_s": None, "channel": None, "channels": looked,
            **extra}


#: Another axis's control departing more than this from its rest [rad] makes a manoeuvre of the
#: record (:func:`_other_axis_inputs`): a pilot's doublet is 2-5 deg; a yaw damper's or a wing
#: leveller's wander in light turbulence a few tenths.
OTHER_AXIS_INPUT_RAD = math.radians(1.0)


def _other_axis_inputs(record, mode: str, end_s: float | None) -> list[tuple[str, float]]:
    """The other axis's controls that move in the record as a pilot's input does, each on its own
    (:func:`input_end_status` of that channel alone, and a departure past
    :data:`OTHER_AXIS_INPUT_RAD`): ``[(channel, largest departure [rad])]``."""
    out = []
    for m, chs in MODE_INPUT_CHANNELS.items():
        if AXES[m] == AXES[mode]:
            continue
        for c in chs:
            if c not in record or any(c == o for o, _ in out):
                continue
            st = input_end_status(record, m, end_s=end_s, only=c)
            if st["status"] in ("detected", "still_moving") and st.get("departure", 0.0) > OTHER_AXIS_INPUT_RAD:
                out.append((c, float(st["departure"])))
    return out


def _free_start(record) -> float:
    w = _input_window(record)
    return float(w[1]) if w is not None and math.isfinite(w[1]) else float(record.t_s[0])


#: Largest bank [rad] from which the modal method's spiral is read as the small-perturbation root
#: without a note. The spiral's root is a near-cancellation (L_v N_r − L_r N_v), and terms of
#: second order in the bank move it: the jetstream's, noise-free, read −0.00006, −0.0003 and
#: −0.0010 1/s from the linearisation's +0.0017 at 2.2°, 7° and 13° of bank (docs/modes.md).
SPIRAL_SMALL_BANK_RAD = math.radians(5.0)


def _spiral_bank_note(est) -> str | None:
    """A note when the spiral's free response (the modal fit's measured bank, about its trim) was
    read from a bank beyond :data:`SPIRAL_SMALL_BANK_RAD`; None without a bank channel in the fit."""
    if "phi_rad" not in est.y:
        return None
    off = float((est.diagnostics.get("trim_offset") or {}).get("phi_rad", 0.0))
    bank = float(np.max(np.abs(np.asarray(est.y["phi_rad"], float) - off)))
    if not bank > SPIRAL_SMALL_BANK_RAD:
        return None
    return (f"the spiral was read from a bank of up to {math.degrees(bank):.0f}°: its rate there is the aircraft's at that "
            f"bank, which may differ from the small-perturbation root (second-order terms in the bank move a near-neutral "
            f"spiral's most: the lab's Jetstream, noise-free, reads 0.0007 1/s from 13° against 0.0017 1/s from 2°); release from "
            f"{math.degrees(SPIRAL_SMALL_BANK_RAD):.0f}° or less to compare with a linear model")


def identify_mode(record, mode: str, *, methods=None, start_s: float | None = None,
                  end_s: float | None = None, channels: list[str] | None = None,
                  seed: int | None = 0, turbulent: bool | None = None,
                  operating_point: dict | None = None, input_delays: bool | None = None,
                  check_compatibility: bool = True) -> ModeIdentification:
    """Identify ``mode`` from ``record`` by the methods that apply (default all of :data:`METHODS`).

    Parameters
    ----------
    record : FlightRecord
        Canonical channels (SI, radians); a foreign table read through a column map works.
    mode : str
        ``short_period``, ``phugoid``, ``dutch_roll``, ``roll`` or ``spiral``.
    methods : sequence of str, optional
        Subset of :data:`METHODS`.
    start_s, end_s : float, optional
        The segment of the record to use [s], within the record's own time span
        (:func:`check_segment`). When the mode's whole input is in it (``start_s`` before the input
        starts: the record's input times, else where the mode's control moves, at rest at the
        segment's start, :func:`input_end_status`) every method uses the segment: equation and
        output error all of it, the modal method the free response after the input. When it is not
        (``start_s`` inside the input or after it) the modal method fits from ``start_s`` and
        equation and output error use the record from its start up to ``end_s`` (the input
        included), with a note saying which. By default the modal method's free response
        starts at the input's end (the record's input times, else where the mode's control last
        moved, said in the notes).
    channels : list of str, optional
        Modal channels (default :data:`MODAL_CHANNELS`).
    turbulent : bool, optional
        The record was flown in turbulence: the reported estimate is then chosen by
        :data:`TURBULENT_PREFERENCE`. Default: what the record's meta says (:func:`record_turbulent`).
    operating_point : dict, optional
        The test point's trim (``V_tas_m_s``, ``alpha_rad``, ``theta_rad``, and the body rates
        ``p_rad_s``, ``q_rad_s``, ``r_rad_s``, 0 in steady straight flight): the air-data equation
        error's known terms, speed reference and the body rates' references (``operating_point`` of
        :func:`~lab.ident.equation_error.equation_error`), key by key over the record's trim
        (:func:`record_operating_point`); a key neither gives comes from the means before the input.
    input_delays : bool, optional
        Estimate the inputs' delays against the states in instrumental variables (``input_delays``
        of :func:`~lab.ident.equation_error.equation_error`, aligning the channels when a delay is
        past first order): ``True`` every moving input of the model, ``False`` none; default
        :data:`IV_INPUT_DELAYS` for the mode (the roll's aileron) in turbulence. For a real record
        whose surface and sensor channels are skewed: the jetstream's Dutch roll (seeds 1100-1129,
        light) with its smooth channels shifted 33 ms against the controls read ζ +0.0132 ± 0.0063
        (intervals 20/30) plain and +0.0016 ± 0.0062 (25/30) with the delays; unskewed
        +0.0017 ± 0.0056 (26/30) and ± 0.0062 (25/30): a little precision for the skew.

    check_compatibility : bool
        Check the channels the derivative methods use against the rigid body's kinematics and the
        aerodynamic forces' signs first (:func:`lab.ident.compatibility.compatibility_problems`: a
        flipped axis, a rate in deg/s read as rad/s, a load factor read as m/s²); a record that
        fails gets a :class:`~lab.errors.RecordError` for equation, instrumental-variable and
        output error (the modal method, which a sign or scale does not move, still runs).
        ``False`` skips the check.

    Returns
    -------
    ModeIdentification
        ``failures`` holds one message per method that gave nothing; if all fail the error of the
        first is raised instead.

    Raises
    ------
    lab.errors.InsufficientDataError, lab.errors.MissingChannelsError, lab.errors.RecordError
        When no method can identify the mode from the record (the first method's reason; the
        error's ``failures`` attribute holds every method's).
    """
    if mode not in MODE_BANDS:
        raise FlightLabError(f"unknown mode {mode!r}; modes: {', '.join(MODE_BANDS)}")
    methods = list(methods) if methods is not None else list(METHODS)
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise FlightLabError(f"unknown method(s) {', '.join(bad)}; methods: {', '.join(METHODS)}")
    check_segment(record, start_s, end_s)          # a segment outside the record: one clear error, before any fit
    record, clock_note = _inputs_on_record_clock(record)
    record, empty_note = _without_empty_channels(record)
    if operating_point is not None:
        check_operating_point(operating_point)     # a bad one is one clear error, before any fit
    # the given values over the record's own trim (its sidecar's), key by key
    op = {**(record_operating_point(record) or {}), **(operating_point or {})} or None
    out = ModeIdentification(mode, turbulent=record_turbulent(record) if turbulent is None else bool(turbulent),
                             operating_point=dict(op) if op else None)
    tas_note = _trim_speed_note(record, operating_point)
    if tas_note:
        out.notes.append(tas_note)
    if clock_note:
        out.notes.append(clock_note)
    if empty_note:
        out.notes.append(empty_note)
    if turbulent is None and not out.turbulent:
        hint = turbulence_hint(record, mode)
        if hint:
            out.notes.append(hint)
    if out.turbulent:
        out.notes.append("flown in turbulence: the reported estimate is the first of "
                         + ", ".join(TURBULENT_PREFERENCE_BY_MODE.get(mode, TURBULENT_PREFERENCE))
                         + " that worked (the gusts are an input that output error and the modal method do not model)")
    first_error: Exception | None = None

    def fail(method, e):
        nonlocal first_error
        out.failures[method] = str(e)
        if first_error is None:
            first_error = e

    modal_start = start_s
    modal_refused = None
    # a segment given: the methods that need the input use it from start_s when the whole input is
    # in it (start_s before the input starts); start_s inside the input or after it keeps the record
    # from its start for them
    ee_from = None
    if start_s is not None:
        t0 = float(start_s)
        hi = float(end_s) if end_s is not None else math.inf
        win = _input_window(record)
        where = None                     # why the segment does not hold the input, for the note
        if win is not None:
            if t0 <= win[0] and win[1] <= hi:
                modal_start, ee_from = float(win[1]), t0
                out.notes.append(f"the segment from t = {t0:.6g} s holds the input: the modal method's free "
                                 f"response starts where it ends, t = {win[1]:.6g} s")
            elif win[0] < t0 < win[1]:
                where = f"t = {t0:.6g} s is inside the input ({win[0]:.6g}-{win[1]:.6g} s)"
            elif win[0] > hi or win[1] > hi:
                where = f"the input ({win[0]:.6g}-{win[1]:.6g} s) is not within the segment"
            else:
                where = f"the input ({win[0]:.6g}-{win[1]:.6g} s) is before t = {t0:.6g} s"
        else:
            seg = record.segment(t0, float(end_s) if end_s is not None else float(record.t_s[-1]))
            status = input_end_status(seg, mode)
            at_rest = status.get("t_first_s") is not None and status["t_first_s"] > float(seg.t_s[0]) + 3 * (
                float(seg.t_s[1] - seg.t_s[0]) if seg.t_s.size > 1 else 0.0)
            if status["status"] == "detected" and at_rest:
                modal_start, ee_from = status["t_s"], t0
                out.notes.append(f"the segment from t = {t0:.6g} s holds the input: the modal method's free "
                                 f"response starts at t = {status['t_s']:.6g} s, where {status['channel']} last "
                                 "moved (detected)")
            elif status["status"] == "still_moving":
                out.notes.append(f"{status['channel']} still moves in the segment's last tenth (a control system, or "
                                 f"a pilot on the controls): the modal method fits from t = {t0:.6g} s as asked, "
                                 "through whatever the control does there")
                where = "the control moves to the segment's end"
            elif status["status"] == "detected":
                where = f"t = {t0:.6g} s is inside the input ({status['channel']} moves from the segment's start)"
            else:
                where = f"no input moves after t = {t0:.6g} s"
        if where is not None:
            out.notes.append(f"{where}: equation and output error use the record from its start"
                             + (f" to t = {hi:.6g} s" if math.isfinite(hi) else "") + ", the input included")
    if start_s is None and "modal" in methods and _input_window(record) is None:
        status = input_end_status(record, mode, end_s=end_s)
        controls = " or ".join(MODE_INPUT_CHANNELS.get(mode, ())) or "control"
        if status["status"] == "detected":
            t_end, ch = status["t_s"], status["channel"]
            modal_start = t_end
            out.notes.append(f"the record carries no input times: the modal method's free response starts at "
                             f"t = {t_end:.6g} s, where {ch} last moved (detected; give start_s / --start-s to "
                             "choose the segment)")
        elif status["status"] == "still_moving":
            modal_refused = InsufficientDataError(
                f"the record carries no input times and {status['channel']} still moves in its last tenth: no free "
                f"response to fit after the excitation. Give start_s / --start-s where the {mode}'s free response "
                "starts (and end_s / --end-s before the next input)")
        elif status["status"] == "no_control":
            modal_refused = MissingChannelsError(
                f"the record carries no input times and no usable {controls} channel (missing, or all NaN), so "
                f"where the excitation ends cannot be found: give start_s / --start-s where the {mode}'s free "
                "response starts", missing=MODE_INPUT_CHANNELS.get(mode, ()))
        else:
            # another axis's control making a manoeuvre of it instead: a fit would be that axis's mode
            # (a c172p rudder doublet read as a "short period" of 1.19 rad/s, ζ 0.61, in review: the
            # flown one is 7.15 rad/s). Refused; a segment given says the user knows where it is.
            big = _other_axis_inputs(record, mode, end_s)
            if big:
                other = 'longitudinal' if AXES[mode] == 'lateral' else 'lateral'
                modal_refused = InsufficientDataError(
                    f"the record carries no input times, its {', '.join(status['channels'])} "
                    f"{'does' if len(status['channels']) == 1 else 'do'} not move and its "
                    f"{', '.join(f'{c} (up to {math.degrees(d):.2g} deg)' for c, d in big)} does: a {other} "
                    f"manoeuvre, whose response is not the {mode}'s. Identify the {other} mode from it, or give "
                    f"start_s / --start-s (and end_s) where the {mode}'s free response is, if it was excited otherwise")
            else:
                out.notes.append(f"the record carries no input times and its {', '.join(status['channels'])} "
                                 f"{'does' if len(status['channels']) == 1 else 'do'} not move: the modal method takes the whole record as the free response (give "
                                 "start_s / --start-s to choose the segment)")
    modal_est = None
    if "modal" in methods and modal_refused is not None:
        fail("modal", modal_refused)
    elif "modal" in methods:
        absent = [c for c in MODAL_CHANNELS[mode] if c not in record] if channels is None else []
        if absent and len(absent) < len(MODAL_CHANNELS[mode]):
            # a map that left out the pitch rate: the fit on α alone read the c172p's short period
            # 15 % low in review, and only the method's text said which channel it used
            out.notes.append(f"{', '.join(absent)} not in the record: the modal method fits "
                             f"{', '.join(c for c in MODAL_CHANNELS[mode] if c in record)} alone (map "
                             f"{', '.join(absent)} if it was logged: one channel reads the {mode} less surely)")
        try:
            modal_est = _modal(record, mode, modal_start, end_s, channels, out.turbulent)
            est = modal_est.to_dict()["identified"]
            # the standard errors beside the intervals, as the other methods give them
            for k, v in (("wn_se", modal_est.wn_se), ("zeta_se", modal_est.zeta_se),
                         ("time_constant_se", modal_est.time_constant_se), ("eigenvalue_se", modal_est.eigenvalue_se)):
                if v is not None and (k in ("wn_se", "zeta_se")) == (mode in OSCILLATORY_MODES):
                    est[k] = float(v)
            if mode in ("roll", "spiral"):
                est.setdefault("eigenvalue_1_s", modal_est.eigenvalue_1_s)
                est.setdefault("time_constant_s", modal_est.time_constant_s)
            wn_ci = est.get("wn_ci95") if mode in OSCILLATORY_MODES else None
            if wn_ci is not None and wn_ci[0] is not None and np.isfinite(wn_ci[0]) and wn_ci[0] <= 0:
                # a degenerate fit (in review: ω_n 9.7 rad/s [−63, 83], ζ 0.81 [−1.3, 2.9] from the free
                # response of a noise-free c172p short period at 40 Hz, reported as the estimate when
                # output error did not converge): an interval through zero frequency resolves nothing
                d = modal_est.diagnostics
                modal_est = None
                raise InsufficientDataError(
                    f"the free response ({d.get('start_s', float('nan')):.6g}-{d.get('end_s', float('nan')):.6g} s) "
                    f"does not resolve the {mode}: ω_n {est['wn_rad_s']:.4g} rad/s with a 95 % interval "
                    f"[{wn_ci[0]:.4g}, {wn_ci[1]:.4g}] rad/s that reaches zero. Give a segment with more of "
                    "the free response (--start-s / --end-s)"
                    + ("; the phugoid's needs minutes of record" if mode == "phugoid" else
                       ", or a record sampled faster"))
            out.results["modal"] = modal_est
            out.estimates["modal"] = est
            out.segment = {"start_s": modal_est.diagnostics["start_s"], "end_s": modal_est.diagnostics["end_s"]}
            if "free_windows_s" in modal_est.diagnostics:      # a spiral read over several releases
                out.segment["windows_s"] = modal_est.diagnostics["free_windows_s"]
            elif mode == "spiral":
                note = _spiral_bank_note(modal_est)
                if note:
                    out.notes.append(note)
        except FlightLabError as e:
            fail("modal", e)

    rec_ee = record
    if end_s is not None or start_s is not None:
        t = record.t_s
        lo = ee_from if ee_from is not None else float(t[0])
        hi = float(end_s) if end_s is not None else float(t[-1])
        rec_ee = record.segment(lo, hi)

    ee = None
    ee_start_error: Exception | None = None       # equation error's failure when it was only the start
    if {"equation_error", "output_error", "instrumental_variable"} & set(methods):
        axes = AXES[mode]
        for make in (with_body_velocities, with_specific_forces):
            rec_ee, made_note = make(rec_ee)
            if made_note:
                out.notes.append(made_note)
        if axes == "lateral":
            rec_ee = with_propeller_differential(rec_ee)
        inputs = moving_inputs(rec_ee, ("eta", "throttle") if axes == "longitudinal" else ("xi", "zeta"))
        problems = compatibility_problems(rec_ee, axes) if (check_compatibility and inputs) else []
        if problems:
            e = RecordError("the record fails the data-compatibility check, and the derivative methods would read "
                            "it as wrong derivatives: " + "; ".join(problems)
                            + (". Fix the column map" if (getattr(record, "meta", None) or {}).get("column_map")
                               else ". Check the record's channels (their signs, units and conventions: docs/column-map.md "
                                    "reads a table laid out otherwise)")
                            + " (or give check_compatibility=False / --no-compatibility-check if the record is right)")
            for m in ("equation_error", "instrumental_variable", "output_error"):
                if m in methods:
                    fail(m, e)
        elif not inputs:
            e = InsufficientDataError(f"no {axes} control moves in the record: equation and output error need an "
                                      f"input ({'elevator' if axes == 'longitudinal' else 'aileron or rudder'})")
            for m in ("equation_error", "instrumental_variable", "output_error"):
                if m in methods:
                    fail(m, e)
        else:
            form = translational_form(rec_ee, axes)
            hold, sampling = record_surface_hold(rec_ee)
            if sampling == "point":
                out.notes.append("the surface positions are read as point samples, linear between samples (a lab "
                                 "record's are interval means; say which with meta surface_sampling, or "
                                 "flightlab identify --surface-sampling)")
            ee_kw = dict(axes=axes, states=ee_states(mode, form, rec_ee, out.turbulent), inputs=inputs,
                         translational=form, seed=seed, operating_point=op if form == "accelerometer" else None,
                         input_hold=hold)
            # (with the height state only: without it the density gradient's part lands in the other
            # derivatives, and θ in the axial row takes some of it: still air, light instrumentation,
            # c172p seeds 1000-1009, ω_n −1.02 ± 0.36 % with it against −0.26 ± 0.40 % without)
            if mode == "phugoid" and form == "accelerometer" and "h" in ee_kw["states"] and all(
                    r in ee_kw["states"] and all(x in ee_kw["states"] for x in v) for r, v in PHUGOID_ROW_REGRESSORS.items()):
                ee_kw["row_regressors"] = PHUGOID_ROW_REGRESSORS
            if "dn" in ee_kw["states"]:
                out.notes.append("the lateral model holds the twin's differential propeller speed dn (engine 0 minus "
                                 "engine 1, rad/s) as a state: its yaw couples with the propellers' speeds")
            if operating_point and form != "accelerometer":
                out.notes.append("the operating point given is used by the air-data form of equation error only, "
                                 "and the record has no accelerometers: it was not used")
            if modal_est is not None and not out.turbulent:
                window = _ee_window(mode, modal_est.eigenvalue, rec_ee)
            else:
                # in turbulence the modal fit of the free response is unreliable (c172p, light: roll
                # time constant +97 +- 380 %), and a window set from it varied from seed to seed:
                # take the eigenvalue of a first least-squares pass with the band's window instead
                # (also when there is no modal fit: not asked for, or it failed)
                # (not for a mode whose every root in the band gives the same window: the phugoid
                # and the spiral, at the 0.5 s cap)
                window = _ee_window(mode, None, rec_ee)
                if not _band_window_fixed(mode, rec_ee):
                    try:
                        pre = equation_error(rec_ee, **ee_kw, window_s=window, n_samples=10)
                        window = _ee_window(mode, _named(pre, mode).eigenvalue, rec_ee)
                    except (FlightLabError, np.linalg.LinAlgError, ValueError, KeyError):
                        pass
            try:
                if "row_regressors" in ee_kw:
                    try:
                        ee = equation_error(rec_ee, **ee_kw, window_s=window)
                    except (FlightLabError, np.linalg.LinAlgError) as e:
                        # (θ too collinear with the shared regressors in this record, say): the plain model
                        del ee_kw["row_regressors"]
                        out.notes.append(f"the axial-force row regresses no attitude: with theta in it the fit failed ({e})")
                        ee = None
                if ee is None:
                    ee = equation_error(rec_ee, **ee_kw, window_s=window)
                out.results["equation_error"] = ee
                if "row_regressors" in ee_kw:
                    names, cov = list(ee.parameter_names), np.asarray(ee.covariance, float)
                    shown = []
                    for r, xs in ee_kw["row_regressors"].items():
                        for x in xs:
                            k = names.index(f"A[{r},{x}]")
                            tval = float(ee.parameters[k]) / math.sqrt(max(float(cov[k, k]), 1e-300))
                            shown.append(f"{x} in the {r} row ({float(ee.parameters[k]):+.4g}, t = {tval:+.2g})")
                    out.notes.append("the axial-force row also regresses " + ", ".join(shown) + ": a thrust that "
                                     "lags the speed (the engine's own states, which the model does not hold) is a "
                                     "force in phase with du/dt")
                if "equation_error" in methods:
                    out.estimates["equation_error"] = _with_budget(summary_of(
                        mode, _named(ee, mode), "equation error "
                        f"({'air-data form, forces from the accelerometers' if form == 'accelerometer' else 'differentiated velocities'}; "
                        f"Savitzky-Golay {window:.2g} s; inputs {', '.join(inputs)})"), ee, mode)
            except (FlightLabError, KeyError, np.linalg.LinAlgError) as e:
                if "equation_error" in methods:
                    fail("equation_error", e)
                else:
                    # the start of the methods asked, not asked itself: its reason is theirs (in review
                    # "output error starts from equation error, which failed: " ended there)
                    ee_start_error = e
            if ee is not None and "instrumental_variable" in methods:
                if form != "accelerometer":
                    gone = air_data_missing(rec_ee, axes)
                    fail("instrumental_variable", InsufficientDataError(
                        "instrumental variables are run on the air-data form of equation error, which needs the "
                        "accelerometers (ax, az / ay) and the air-relative u, w, theta channels; the record "
                        f"lacks (or holds NaN in) {', '.join(gone) or 'none of them'} (map the accelerometers, or "
                        "the load factors nx, ny, nz, which make them)"))
                else:
                    try:
                        # the prewhitening and the delay in turbulence only: the gusts are the coloured
                        # noise the filter whitens, and a still-air record (one pulse) times its input poorly
                        pw_state, pw_order = IV_PREWHITEN.get(mode, (None, 0)) if out.turbulent else (None, 0)
                        if input_delays is None:
                            delays = [x for x in IV_INPUT_DELAYS.get(mode, ()) if x in inputs] if out.turbulent else []
                        else:
                            delays = list(inputs) if input_delays else []
                        iv = equation_error(rec_ee, **ee_kw, window_s=window, instruments="simulated",
                                            iv_own_instruments=IV_OWN_INSTRUMENTS.get(mode, ()),
                                            prewhiten_order=pw_order, prewhiten_state=pw_state, input_delays=delays)
                        out.results["instrumental_variable"] = iv
                        own_text = "".join(f"; {x} its own instrument" for x in iv.settings["iv_own_instruments"])
                        pw = iv.settings.get("prewhiten")
                        if pw:
                            own_text += f"; prewhitened (order-{pw['order']} autoregression of the {pw['state']} row's residual)"
                        shift = iv.settings.get("input_alignment_s") or 0.0
                        for x in iv.settings.get("input_delays", ()):
                            row = iv.settings["input_delay_rows"].get(x)     # the row that times x best
                            tau = iv.input_delay_s.get(f"{row},{x}") if row else None
                            own_text += f"; the {x} delay estimated" + (
                                f" ({1e3 * tau[0]:+.3g} ± {1e3 * tau[1]:.2g} ms in the {row} row"
                                + (f"; the other channels aligned to it by {1e3 * shift:+.3g} ms" if shift else "")
                                + ")" if tau else "")
                        out.estimates["instrumental_variable"] = _with_budget(summary_of(
                            mode, _named(iv, mode), "instrumental variables (air-data equation error, instruments "
                            f"from the model's response to the inputs alone{own_text}; Savitzky-Golay {window:.2g} s; "
                            f"inputs {', '.join(inputs)})"), iv, mode)
                    except (FlightLabError, KeyError, np.linalg.LinAlgError) as e:
                        fail("instrumental_variable", e)
            if ee is not None and "output_error" in methods:
                try:
                    oe = output_error_from_equation_error(rec_ee, ee, seed=seed, input_hold=hold)
                    out.results["output_error"] = oe
                    out.estimates["output_error"] = _with_budget(summary_of(
                        mode, _named(oe, mode), "output error (maximum likelihood, started from equation error; "
                        f"inputs {', '.join(inputs)}{'' if oe.converged else '; NOT converged'})"), oe, mode)
                    if not oe.converged:
                        out.notes.append("output error did not converge; its estimate is shown but not preferred")
                        out.estimates["output_error"]["converged"] = False
                    if not oe.fisher_condition <= FISHER_SINGULAR_CONDITION:
                        weak = oe.settings.get("fisher_weakest") or []
                        out.notes.append(f"output error: the Fisher matrix is singular (condition {oe.fisher_condition:.2g}): "
                                         "the record does not identify its parameters"
                                         + (f" (the least determined combination: {', '.join(weak)})" if weak else "")
                                         + "; its estimate is shown without an interval and not preferred")
                        out.estimates["output_error"]["parameters_identified"] = False
                except (FlightLabError, KeyError, np.linalg.LinAlgError) as e:
                    fail("output_error", e)
            elif ee is None:
                for m in ("instrumental_variable", "output_error"):
                    if m in methods:
                        # its reason once: said in full under equation error when that was asked too
                        why = ("see equation_error" if "equation_error" in methods
                               else out.failures.get("equation_error") or str(ee_start_error or "")
                               or "no reason given")
                        fail(m, InsufficientDataError(
                            f"{m.replace('_', ' ')} starts from equation error, which failed: {why}"))

    if "frequency" in methods:
        if mode not in FREQUENCY_FORMS:
            if methods != list(METHODS):
                fail("frequency", InsufficientDataError(
                    f"the frequency-domain method has no low-order form for the {mode}: it is a slow mode "
                    "whose response a sweep of practical length does not resolve; use modal or output error"))
        else:
            u_ch, y_ch, form = FREQUENCY_FORMS[mode]
            if not _is_frequency_input(record, u_ch) and methods == list(METHODS):
                pass   # a pulse or doublet record: the frequency method is for sweeps, skip it quietly
            else:
                try:
                    from lab.ident.frequency import fit_transfer_function, frequency_response
                    fr = frequency_response(rec_ee, input=u_ch, output=y_ch, method=FREQUENCY_ESTIMATOR)
                    band, why = _frequency_band(mode, fr, rec_ee, u_ch)
                    fit = fit_transfer_function(fr, form=form, w_min_rad_s=band[0], w_max_rad_s=band[1])
                    est = fit.to_dict()["identified"]
                    _refuse_unresolved_fit(mode, est, f"the low-order fit ({form}) to the frequency response")
                    out.results["frequency"] = (fr, fit)
                    if why:
                        est["method"] += f"; band: {why}"
                    out.estimates["frequency"] = est
                except FlightLabError as e:
                    fail("frequency", e)

    # a derivative method's oscillation longer than the record it came from: not the mode
    if mode in OSCILLATORY_MODES:
        span = float(rec_ee.t_s[-1] - rec_ee.t_s[0])
        for m in ("equation_error", "instrumental_variable", "output_error"):
            est = out.estimates.get(m)
            if not est or not est.get("wn_rad_s") or est.get("zeta") is None or not abs(est["zeta"]) < 1:
                continue
            period = 2 * math.pi / (est["wn_rad_s"] * math.sqrt(1 - est["zeta"] ** 2))
            if span < period:
                del out.estimates[m]
                fail(m, InsufficientDataError(
                    f"the record used ({span:.3g} s) is shorter than one period ({period:.3g} s) of the {mode} the "
                    f"{m.replace('_', ' ')} model reads (ω_n {est['wn_rad_s']:.3g} rad/s): it cannot support the "
                    f"{mode}. Fly or select a record of several periods (is it the mode the record was flown for?)"))
    if "too noisy" in out.failures.get("modal", "") and out.estimates:
        out.notes.append("the modal method found the record too noisy for the " + mode + "; the derivative methods' "
                         "estimates from it are reported, but noise in their regressors biases least squares towards "
                         "smaller derivatives, past what their intervals hold: a cleaner record (a larger input, "
                         "calmer air, filtered sensors) is the remedy")
    # (in still air: in turbulence the methods part by design, least squares and output error biased
    # by the gusts, the modal fit taking them for noise)
    note = None if out.turbulent else disagreement_note(mode, out.estimates)
    if note:
        out.notes.append(note)
    if not out.estimates:
        assert first_error is not None
        # every method's reason travels with the first one's (typed) error
        first_error.failures = dict(out.failures)
        raise first_error
    return out


#: A given trim true airspeed this far (relative) from the record's own before the input gets a note.
TRIM_SPEED_NOTE_FRACTION = 0.05


def _trim_speed_note(record, operating_point) -> str | None:
    """A note when the trim true airspeed given differs from the record's measured one (its median
    before the input, or over the record) by more than :data:`TRIM_SPEED_NOTE_FRACTION`: a
    calibrated airspeed given for the true one, a knot for a metre per second. The air-data
    equation error's known terms and speed reference are taken from it (in review a KCAS given as
    --trim-tas-kt moved the estimates 6 %)."""
    if not operating_point or operating_point.get("V_tas_m_s") is None or "V_tas_m_s" not in record:
        return None
    V = np.asarray(record["V_tas_m_s"], float)
    t = np.asarray(record.t_s, float)
    win = _input_window(record)
    pre = V[(t < win[0]) & np.isfinite(V)] if win is not None else V[np.isfinite(V)]
    if pre.size < 3:
        pre = V[np.isfinite(V)]
    if pre.size == 0:
        return None
    measured, given = float(np.median(pre)), float(operating_point["V_tas_m_s"])
    if not (math.isfinite(measured) and measured > 0) or abs(given / measured - 1.0) <= TRIM_SPEED_NOTE_FRACTION:
        return None
    return (f"the trim true airspeed given, {given:.4g} m/s ({given / KT_TO_M_S:.4g} kt), is "
            f"{100 * (given / measured - 1):+.0f} % from the record's own {measured:.4g} m/s ({measured / KT_TO_M_S:.4g} kt; "
            "V_tas_m_s' median" + (" before the input" if win is not None else "") + "): the air-data equation error "
            "takes its known terms and speed reference from the given one. A calibrated airspeed given for the true "
            "one?")


#: Two methods' estimates further apart than this many standard errors of their difference, and
#: than :data:`DISAGREEMENT_FLOOR`, get a note (:func:`disagreement_note`).
DISAGREEMENT_Z = 4.0
#: The smallest difference worth a note, per quantity (relative for ω_n and T): the methods read a
#: noise-free flight 0.5-1 % apart (a 3-2-1-1's amplitude, the models' structure), where their
#: standard errors are a tenth of that.
DISAGREEMENT_FLOOR = {"wn_rad_s": 0.03, "zeta": 0.03, "time_constant_s": 0.05, "eigenvalue_1_s": 0.01}


def disagreement_note(mode: str, estimates: dict) -> str | None:
    """A note when two methods' estimates of the mode differ by more than :data:`DISAGREEMENT_Z`
    standard errors of their difference (each method's own standard error; a method without one is
    not compared) and by more than :data:`DISAGREEMENT_FLOOR`: a segment that holds more than the
    manoeuvre, a record too noisy for one of them, or a model that does not fit. None when they
    agree."""
    keys = ("wn_rad_s", "zeta") if mode in OSCILLATORY_MODES else ("time_constant_s",) if mode == "roll" else ("eigenvalue_1_s",)
    se_keys = {"wn_rad_s": "wn_se", "zeta": "zeta_se", "time_constant_s": "time_constant_se", "eigenvalue_1_s": "eigenvalue_se"}
    worst = None
    names = [m for m in estimates if isinstance(estimates[m], dict)]
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            for k in keys:
                xa, xb = estimates[a].get(k), estimates[b].get(k)
                sa, sb = estimates[a].get(se_keys[k]), estimates[b].get(se_keys[k])
                if None in (xa, xb, sa, sb) or not (np.isfinite(sa) and np.isfinite(sb)) or sa + sb <= 0:
                    continue
                z = abs(xa - xb) / math.hypot(sa, sb)
                diff = abs(xa - xb) / max(abs(xa), abs(xb), 1e-300) if k in ("wn_rad_s", "time_constant_s") else abs(xa - xb)
                if z > DISAGREEMENT_Z and diff > DISAGREEMENT_FLOOR[k] and (worst is None or z > worst[0]):
                    worst = (z, a, b, k, xa, xb)
    if worst is None:
        return None
    z, a, b, k, xa, xb = worst
    return (f"the methods disagree: {a.replace('_', ' ')} reads {k} {xa:.4g} and {b.replace('_', ' ')} {xb:.4g}, "
            f"{z:.1f} standard errors apart. Check the segment (one manoeuvre, its free response), the record's "
            "noise and whether it was flown in turbulence before trusting either")


def _peak_rad_s(fr, min_coherence: float = 0.6) -> float | None:
    ok = np.isfinite(fr.H) & (fr.coherence >= min_coherence)
    if not ok.any():
        return None
    return float(fr.w_rad_s[ok][np.argmax(np.abs(fr.H[ok]))])


#: The damping ratio's bounds in the frequency-domain fit (lab.ident.frequency): an estimate on one
#: is where the optimiser stopped, not the mode.
_ZETA_FIT_BOUNDS = (-0.99, 10.0)


def _refuse_unresolved_fit(mode: str, est: dict, what: str) -> None:
    """An oscillatory mode's estimate that resolves nothing is a failure, not an estimate: ω_n's
    95 % interval reaching zero frequency, or ζ on the fit's bound (review: the c172p's Dutch roll in
    light turbulence read ω_n 6.954 ± 6.5e+04 rad/s, ζ 10 ± 9.3e+04 and was counted as covering the
    truth)."""
    if mode not in OSCILLATORY_MODES:
        return
    wn, z, ci = est.get("wn_rad_s"), est.get("zeta"), est.get("wn_ci95") or [None, None]
    why = None
    if z is not None and np.isfinite(z) and min(abs(z - b) for b in _ZETA_FIT_BOUNDS) < 1e-6:
        why = f"ζ {z:.4g} is on the fit's bound ({_ZETA_FIT_BOUNDS[0]:g} .. {_ZETA_FIT_BOUNDS[1]:g})"
    elif ci[0] is not None and np.isfinite(ci[0]) and ci[0] <= 0:
        why = f"ω_n {wn:.4g} rad/s has a 95 % interval [{ci[0]:.4g}, {ci[1]:.4g}] rad/s that reaches zero"
    if why:
        raise InsufficientDataError(
            f"{what} does not resolve the {mode.replace('_', ' ')}: {why}. The response is too noisy or its "
            "band misses the mode's peak: a longer sweep, more coherent points about the peak, or another method")


def _frequency_band(mode: str, fr, record, input_channel: str):
    """The band of the low-order fit [rad/s] and why. A second-order LOES of r/ζ or p/ξ holds one
    mode; the others in the lateral response (roll and spiral in r/ζ, the Dutch-roll dipole in
    p/ξ) bias it unless the band excludes them:

    - Dutch roll: ±60 % about the peak of |r/ζ|;
    - roll: above twice the Dutch-roll frequency, taken from the peak of |r/ξ| in the same record
      (adverse yaw excites it); the whole coherent band when there is no yaw-rate channel;
    - short period: the whole coherent band (its q/η form already has the right order)."""
    if mode == "dutch_roll":
        pk = _peak_rad_s(fr)
        if pk is not None:
            return (pk / 1.6, pk * 1.6), f"{pk / 1.6:.3g}-{pk * 1.6:.3g} rad/s, +-60 % about the |r/zeta| peak"
    if mode == "roll" and "r_rad_s" in record:
        from lab.ident.frequency import frequency_response

        try:
            fr_r = frequency_response(record, input=input_channel, output="r_rad_s", method=FREQUENCY_ESTIMATOR)
            pk = _peak_rad_s(fr_r)
        except FlightLabError:
            pk = None
        if pk is not None:
            return (2.0 * pk, None), f"above {2 * pk:.3g} rad/s, twice the Dutch-roll peak of |r/xi| at {pk:.3g} rad/s"
    return (None, None), ""


def _with_budget(est: dict, result, mode: str) -> dict:
    """``est`` with ``uncertainty_budget``: which derivatives the mode's uncertainty comes from
    (:func:`lab.ident.budget.budget_of`; per quantity the four parameters whose exact knowledge
    would remove most of its variance)."""
    b = budget_of(result, _named(result, mode))
    if b is not None:
        est["uncertainty_budget"] = b.to_dict(top=4)
    return est


def _named(result, mode):
    try:
        return result.mode(mode)
    except KeyError:
        raise InsufficientDataError(
            f"the identified model has no {mode}: its roots are "
            + ", ".join(f"{m.name} {m.eigenvalue:.4g}" for m in result.modes)) from None


def _ee_window(mode: str, lam, record) -> float:
    """Savitzky-Golay window: about a quarter period of the mode (half its time constant for the
    real modes; from the mode's band without an eigenvalue ``lam``), between 5 samples and 2 s.

    The lateral modes' window is at most 0.5 s (the lateral model holds the faster roll and Dutch
    roll as well), and so is the phugoid's: the longitudinal model holds the short period, and a
    quarter phugoid period smooths it away. c172p phugoid with the light instrumentation in still
    air: with the 2 s window the model's short period came out unstable (M_q +3.0 1/s) and output
    error, started from it, read the phugoid 11 % fast (ζ +0.07); with 0.5 s, three seeds within
    0.4 % / 0.002. In light turbulence (20 seeds, least squares, the turbulence variant flown) the
    2 s window read the phugoid ζ 0.022 ± 0.008 low, 0.5 s 0.002 ± 0.004 low."""
    dt = 1.0 / record.sample_rate_hz
    if lam is not None:
        lam = complex(lam)
        scale = (2 * math.pi / lam.imag) / 4.0 if lam.imag > 0 else 1.0 / max(abs(lam.real), 1e-3) / 2.0
    else:
        lo, hi = MODE_BANDS[mode]
        scale = (2 * math.pi / max(math.sqrt(lo * hi), 1e-3)) / 4.0
    if mode in ("roll", "dutch_roll", "spiral", "phugoid"):
        scale = min(scale, 0.5)
    return float(min(max(scale, 5 * dt), 2.0))


def _band_window_fixed(mode: str, record) -> bool:
    """Whether every root in the mode's band (:data:`MODE_BANDS`) gives one window, so that no
    estimate of the root can change it."""
    lo, hi = MODE_BANDS[mode]
    root = (lambda w: complex(0.0, w)) if mode in OSCILLATORY_MODES else (lambda w: complex(-w, 0.0))
    return _ee_window(mode, root(lo), record) == _ee_window(mode, root(hi), record)
