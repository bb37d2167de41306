"""Data compatibility: do a record's channels agree with the rigid body's kinematics?

A flight-test engineer checks a record before identifying from it (Klein & Morelli, *Aircraft
System Identification*, ch. 10, "data compatibility"): the attitudes must integrate the body
rates, the velocities the specific forces. Most failures are a column map's: a sign convention
(an accelerometer whose axis points the other way), a unit (a rate gyro logged in deg/s read as
rad/s, an accelerometer in g read as m/s²). The modal method does not care (a scale or sign does not
move a root), but the derivative methods (equation, instrumental-variable and output error) read a
wrong sign or scale as wrong derivatives, with tight intervals.

:func:`compatibility_problems` makes three kinds of check, each only where the record has the
channels and enough motion to tell:

* the vertical specific force's mean (body z down: about −g cos θ cos φ in 1 g flight): positive
  means the sign is flipped, about −1 means g read as m/s², below −3 g m/s² read as g;
* the attitude rates against the body rates (Cook 2.14: θ̇ = q cos φ − r sin φ,
  φ̇ = p + (q sin φ + r cos φ) tan θ, ψ̇ = (q sin φ + r cos φ)/cos θ): the slope of one on the
  other is 1 for a good record (both through the same local-line derivative, the attitude's and
  the kinematic rate's integral's);
* the specific forces' signs against the flow: lift grows with α and the side force opposes the
  sideslip, so ``az_m_s2`` falls as ``w_m_s`` (or α) rises and ``ay_m_s2`` as ``v_m_s`` (or β)
  does; a correlation of their parts faster than 5 s above :data:`MIN_SIGN_CORRELATION` is a
  flipped axis, judged where that fast part moves (:data:`SIGN_MOTION_FACTOR`,
  :data:`SIGN_FAST_SHARE`: a phugoid's lift follows the speed, not α). (The velocities' rates
  against the forces, each differentiated apart, had been no check in turbulence, the gusts' rate
  being in the air-relative velocity's: a good record's lateral slope read −3. Through one filter,
  the side velocity's derivative against that of its kinematics' integral, light turbulence reads
  0.93-1.07, and the check is made: below.)

Measured on the lab's campaign records (72: light instrumentation with and without turbulence,
noise-free; c172p, pa28, jetstream): attitude-rate slopes 1.03-1.09 on 10 Hz records; where the
sign is judged, az against w −0.89 to −1.00 (42 records), ay against v −0.92 to −0.99 (69). No
good record is flagged (144 checks); a flipped fast part is caught in every excited axis. A
flipped or deg/s-for-rad/s channel reads −1 or 0.018. Re-checked after the attitude rates went
through the same filter as the body rates (with the rate gyro's white noise taken out of the slope)
and the heading joined them (ψ̇ against r): 45 campaign records (c172p, jetstream, pa28; noise none,
calm and light; seed 7; mode records and sweeps), both axes: none of the 90 checks flagged; a
noise-free 10 Hz short period that had read 1.25 passes, and a flipped yaw gyro is caught where the
record has the heading. Without it, the side velocity's kinematics (v̇ = a_y + p W_e − r U_e +
g cos θ sin φ, the same filter) catch it: on the same 45 records, no good one flagged, a flipped r
caught in 24 of 45 and in all 9 Dutch rolls.
"""
from __future__ import annotations

import math

import numpy as np

from lab.units import G0_M_S2

__all__ = ["compatibility_problems", "ANGLE_PLAUSIBLE_RAD", "RATE_SLOPE_BAND", "MIN_CORRELATION", "MIN_SIGN_CORRELATION"]

#: |angle| [rad] past which a channel is taken for degrees read as radians (flow angles past
#: 57 deg and 40 deg, pitch past 86 deg, bank past 180 deg, surfaces past 46 deg)
ANGLE_PLAUSIBLE_RAD = {"alpha_rad": 1.0, "beta_rad": 0.7, "theta_rad": 1.5, "phi_rad": math.pi,
                       "elevator_rad": 0.8, "aileron_rad": 0.8, "rudder_rad": 0.8}
#: ... of which each axes' models read these (θ and φ enter both through the kinematics)
ANGLE_CHANNELS_OF = {"longitudinal": ("alpha_rad", "theta_rad", "phi_rad", "elevator_rad"),
                     "lateral": ("beta_rad", "phi_rad", "theta_rad", "aileron_rad", "rudder_rad")}
#: an attitude rate's slope on its kinematic body-rate combination outside this band is a problem
RATE_SLOPE_BAND = (0.8, 1.25)
#: the slope is judged only where the two correlate at least this well (enough motion to tell)
MIN_CORRELATION = 0.7
#: a specific force that correlates with its flow velocity above this has its sign flipped
MIN_SIGN_CORRELATION = 0.5
#: ... judged only where the flow velocity's fast part moves past this many times its sensor noise
SIGN_MOTION_FACTOR = 3.0
#: ... and is at least this share of its whole motion (a phugoid's free response, whose lift follows
#: the speed and not the angle, leaves a fast part of a few per cent: no judgement)
SIGN_FAST_SHARE = 0.25


def _smooth_rate(t: np.ndarray, x: np.ndarray, window_s: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """The signal's mean and derivative over a centred window (a local straight line)."""
    dt = float(np.median(np.diff(t)))
    k = max(2, int(round(window_s / dt / 2)))
    n = x.size
    if n < 2 * k + 3:
        return x, np.gradient(x, t)
    kern = np.arange(-k, k + 1, dtype=float)
    d = np.convolve(x, kern[::-1] / (np.sum(kern ** 2) * dt), mode="same")
    m = np.convolve(x, np.ones(2 * k + 1) / (2 * k + 1), mode="same")
    d[:k] = d[-k:] = np.nan
    m[:k] = m[-k:] = np.nan
    return m, d


def _integral(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Cumulative trapezoid integral of ``x`` over ``t`` from 0."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * np.diff(t))])


def _high_pass(t: np.ndarray, x: np.ndarray, window_s: float = 5.0) -> np.ndarray | None:
    """``x`` less its centred running mean over ``window_s`` (the record's ends dropped); None when
    the record is shorter than two windows."""
    dt = float(np.median(np.diff(t)))
    k = max(3, int(round(window_s / dt)) | 1)
    if x.size < 2 * k:
        return None
    m = np.convolve(x, np.ones(k) / k, mode="valid")
    h = k // 2
    return x[h:x.size - h] - m


def _slope(y: np.ndarray, x: np.ndarray) -> tuple[float, float] | None:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 20:
        return None
    x, y = x[ok] - x[ok].mean(), y[ok] - y[ok].mean()
    sxx, syy = float(x @ x), float(y @ y)
    if not (sxx > 0 and syy > 0):
        return None
    return float(x @ y) / sxx, float(x @ y) / math.sqrt(sxx * syy)


def _scale_hint(slope: float, unit_of: str) -> str:
    if slope < 0:
        return "its sign looks flipped (check the axis convention in the column map)"
    for factor, what in ((math.degrees(1.0), "in deg where rad is declared (or the other way round)"),
                         (G0_M_S2, "in m/s² where g is declared (or the other way round)")):
        if abs(math.log(abs(slope)) - math.log(factor)) < 0.25 or abs(math.log(abs(slope)) + math.log(factor)) < 0.25:
            return f"its scale looks off by {factor:.3g}: {unit_of} {what}"
    return "its sign or unit is not what the column map says"


def compatibility_problems(record, axes: str = "longitudinal") -> list[str]:
    """Problems with ``record``'s channels for the ``axes`` ("longitudinal" or "lateral") models;
    an empty list when every check that can be made passes. Each message names the channel, what
    was measured and what to check."""
    from lab.ident.output_error import input_noise_std      # the sensors' white noise, as the methods read it

    t = np.asarray(record.t_s, float)
    if t.size < 30:
        return []

    def ch(name):
        if name not in record:
            return None
        x = np.asarray(record[name], float)
        return x if np.all(np.isfinite(x)) else None

    problems = []
    # angles no flight-test record of these modes holds in radians: degrees read as radians (in
    # review an α logged in degrees and mapped as radians read the short period 0.09 rad/s by
    # equation error, which still reported it)
    for name, limit in ANGLE_PLAUSIBLE_RAD.items():
        if name not in ANGLE_CHANNELS_OF[axes]:
            continue                # another axis's channel: its model does not read it
        x = ch(name)
        if x is None or x.size == 0:
            continue
        worst = float(np.max(np.abs(x)))
        if worst > limit:
            problems.append(f"{name} reaches {worst:.4g} rad ({math.degrees(worst):.0f} deg), past the {limit:g} rad "
                            f"({math.degrees(limit):.0f} deg) a record of these modes holds: it looks like degrees read "
                            "as radians (give its unit as deg in the column map)")
    az = ch("az_m_s2")
    th, ph = ch("theta_rad"), ch("phi_rad")
    cth = np.cos(th) if th is not None else 1.0
    cph = np.cos(ph) if ph is not None else 1.0
    if az is not None:
        expect = float(np.mean(-G0_M_S2 * cth * cph))
        mean = float(np.mean(az))
        if mean > 0.5 * G0_M_S2:
            problems.append(f"az_m_s2 averages {mean:+.3g} m/s², where 1 g flight with the body z axis down gives about "
                            f"{expect:+.3g}: its sign looks flipped (check the axis convention in the column map)")
        elif mean < -3.0 * G0_M_S2:
            problems.append(f"az_m_s2 averages {mean:+.3g} m/s², where 1 g flight gives about {expect:+.3g}: it looks like "
                            "m/s² read as g (give its unit as m/s2 in the column map)")
        elif abs(mean - expect / G0_M_S2) < 0.3:
            problems.append(f"az_m_s2 averages {mean:+.3g} m/s², where 1 g flight gives about {expect:+.3g}: it looks like "
                            "a load factor in g read as m/s² (give its unit as g in the column map)")
    p, q, r = ch("p_rad_s"), ch("q_rad_s"), ch("r_rad_s")
    # the attitude rates on the body rates
    pairs = []
    if th is not None and q is not None:
        kin = q * (np.cos(ph) if ph is not None else 1.0) - (r * np.sin(ph) if (r is not None and ph is not None) else 0.0)
        pairs.append(("q_rad_s", "theta_rad", th, kin))
    if axes == "lateral" and ph is not None and p is not None:
        extra = 0.0
        if th is not None and q is not None and r is not None:
            extra = (q * np.sin(ph) + r * np.cos(ph)) * np.tan(th)
        pairs.append(("p_rad_s", "phi_rad", ph, p + extra))
    ps = ch("psi_rad")
    if axes == "lateral" and ps is not None and r is not None:
        # the heading: ψ̇ = (q sin φ + r cos φ)/cos θ (a yaw gyro's flipped sign, which the bank's
        # kinematics hardly see through tan θ, read the c172p's Dutch roll 3.66 rad/s, ζ 0.88 by
        # equation error in review, against 2.44 and 0.18)
        qs = q * np.sin(ph) if (q is not None and ph is not None) else 0.0
        pairs.append(("r_rad_s", "psi_rad", ps, (qs + r * (np.cos(ph) if ph is not None else 1.0)) / cth))
    pairs = [(rate, att, np.unwrap(a), kin, np.asarray(record[rate], float),
              f"the body-rate kinematics (Cook 2.14) made from {rate}") for rate, att, a, kin in pairs]
    v = ch("v_m_s")
    ay = ch("ay_m_s2")
    if axes == "lateral" and v is not None and ay is not None and r is not None:
        # the side velocity's rate (air-relative, from the vane): v̇ = a_y + p W_e − r U_e + g cos θ sin φ,
        # the yaw rate's term the largest in a Dutch roll: a flipped yaw gyro where the record has no
        # heading (the module notes: light turbulence reads 0.93-1.07 where the correlation reaches
        # 0.7; a flipped r −0.46 to −1.18, its correlation −0.70 to −0.98 in the Dutch roll, roll and
        # short period)
        u, V, w = ch("u_m_s"), ch("V_tas_m_s"), ch("w_m_s")
        u_e = float(np.mean(u)) if u is not None else (float(np.mean(V)) if V is not None else None)
        if u_e is not None:
            w_e = float(np.mean(w)) if w is not None else 0.0
            side = ay - r * u_e + (p * w_e if p is not None else 0.0) + G0_M_S2 * cth * (np.sin(ph) if ph is not None
                                                                                         else 0.0)
            pairs.append(("r_rad_s", "v_m_s", v, side, side,
                          "the side-force kinematics (a_y + p W_e − r U_e + g cos θ sin φ, made from r_rad_s and ay_m_s2)"))
    white_gain = None                  # a unit white sequence's variance through the filter, once
    for rate, att, a, kin, noisy, what in pairs:
        # both sides through the same filter: the attitude's local-line derivative against that of
        # the kinematic rate's integral (trapezoids). The rate's running mean against the
        # attitude's derivative had been two filters, which part at the short period's frequency
        # on a coarse record: a noise-free c172p short period at 10 Hz read 1.25 and was refused
        # (in review); the trapezoids' own error there is tan(ωΔt/2)/(ωΔt/2) − 1, 4 %.
        _, da = _smooth_rate(t, a)
        _, mk = _smooth_rate(t, _integral(t, kin))
        fit = _slope(da, mk)
        if fit is None:
            continue
        slope, corr = fit
        # the rate's white noise in the regressor attenuates the slope by var(mk)/(var(mk) − var of
        # its noise there): taken out, the noise's variance through the same filter measured on a
        # unit white sequence (the rates' noise 3 times their spread had read 0.73 on a good record)
        sig = float(input_noise_std(noisy)[0])
        if sig > 0:
            if white_gain is None:
                _, mu = _smooth_rate(t, _integral(t, np.random.default_rng(0).standard_normal(t.size)))
                white_gain = float(np.nanvar(mu))
            v_noise = sig ** 2 * white_gain
            v_mk = float(np.nanvar(mk))
            if not v_mk > 2.0 * v_noise:
                continue                  # the rate's noise is half its filtered motion: no judgement
            slope *= v_mk / (v_mk - v_noise)
        if abs(corr) >= MIN_CORRELATION and not (RATE_SLOPE_BAND[0] <= slope <= RATE_SLOPE_BAND[1]):
            problems.append(f"d({att})/dt is {slope:.3g} times {what} (correlation {corr:+.2f}), where a good "
                            f"record gives 1: {rate} or {att}: "
                            + _scale_hint(1.0 / slope if slope != 0 else -1.0, rate))
    # the aerodynamic forces' signs: lift grows with α, the side force opposes the sideslip, so the
    # body-axis specific forces fall as the air-relative w and v rise (gusts included: the vanes
    # and the forces see the same air)
    for f_name, x_name in (("az_m_s2", "w_m_s" if "w_m_s" in record else "alpha_rad"),
                           ("ay_m_s2", "v_m_s" if "v_m_s" in record else "beta_rad")):
        if (f_name == "ay_m_s2") != (axes == "lateral"):
            continue
        f, x = ch(f_name), ch(x_name)
        if f is None or x is None:
            continue
        # the flow's fast part (5 s running means removed): the phugoid moves w and the lift together
        # through the speed, not the angle of attack, and its slow correlation has either sign
        fh, xh = _high_pass(t, f), _high_pass(t, x)
        if (fh is None or not np.std(xh) > SIGN_MOTION_FACTOR * float(input_noise_std(x)[0]) or np.std(fh) == 0
                or not np.std(xh) > SIGN_FAST_SHARE * np.std(x)):
            continue
        corr = float(np.corrcoef(fh, xh)[0, 1])
        if corr > MIN_SIGN_CORRELATION:
            what = "lift" if f_name == "az_m_s2" else "side force"
            vane = {"w_m_s": "alpha_rad", "v_m_s": "beta_rad"}.get(x_name)
            made = f" (or of the {vane} vane it was made from)" if vane and vane in record else ""
            problems.append(f"{f_name} rises with {x_name} (correlation {corr:+.2f} of their parts faster than 5 s), "
                            f"where the {what} makes it fall (body axes, z down; measured on the lab's records −0.89 "
                            f"to −1.00): the sign of {f_name} or of {x_name}{made} looks flipped (check the axis "
                            "conventions in the column map)")
    return problems
