"""Control surfaces: JSBSim's surface properties mapped onto Cook's sign convention, and back to commands.

Cook (theory notes §1): positive elevator η is trailing edge down and gives a nose-down pitching
moment; positive aileron ξ gives a negative (left-wing-down) rolling moment; positive rudder ζ a
negative (nose-left) yawing moment. JSBSim aircraft differ in their own conventions, so the lab
does not assume: :func:`surface_map` measures, at a trimmed (frozen) state, the sign of each
surface's aerodynamic moment and the local command-to-surface gain on each side of trim. The mean
aileron angle is (left − right)/2 of JSBSim's positions (differential ailerons averaged), or
(left + right)/2 on the aircraft that give both the same sign (:func:`aileron_weights`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SurfaceMap", "surface_map", "surface_angles_rad", "angle_to_command", "aileron_weights",
           "surface_reach_rad", "total_command", "trim_offset", "TRIM_COMMAND", "gain_command_increment"]

_DELTA_CMD = 0.05
#: Command offsets about trim at which the command-to-surface map is measured (clipped to ±1).
_LADDER = (-2.0, -1.0, -0.6, -0.4, -0.3, -0.2, -0.15, -0.1, -0.07, -0.05, -0.03, -0.02, -0.01, -0.005, 0.0,
           0.005, 0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4, 0.6, 1.0, 2.0)


@dataclass(frozen=True)
class SurfaceMap:
    """Per surface: Cook sign s (Cook angle = s × JSBSim angle) and gains d(JSBSim angle)/d(command).

    Attributes
    ----------
    sign : dict[str, float]
        +1 or −1 per surface ("elevator", "aileron", "rudder").
    gain_up_rad, gain_down_rad : dict[str, float]
        Slope of the JSBSim surface angle [rad] per unit command, measured for an increasing and a
        decreasing command about the trim command.
    command : dict[str, str]
        The command property an input increment is added to.
    """

    sign: dict
    gain_up_rad: dict
    gain_down_rad: dict
    command: dict
    #: per surface ``(total commands, angles, total trim command, stop_low, stop_high)``: the JSBSim angle
    #: [rad] against the surface's total command (its command plus its trim command, e.g. the c172p's
    #: pitch trim: the FCS sums them), measured once at the first trim over the whole range ±1
    #: about trim (frozen steps), increasing in command; :func:`angle_to_command` inverts it, so an
    #: input crossing a kink of the FCS's command-to-surface map is flown as asked (review: the
    #: c172p's aileron gain changes at zero command, 0.291 → 0.349 rad per unit, and a 2° pulse
    #: from trim flew 2.23° with the ±0.05 gains alone)
    ladder: dict | None = None


_AILERON_PAIR = ("fcs/left-aileron-pos-rad", "fcs/right-aileron-pos-rad")


def aileron_weights(ac) -> tuple[float, float] | None:
    """How the left and right aileron positions make the mean aileron angle, ``w_l l + w_r r``
    (None: the aircraft has no left/right pair; its ``fcs/aileron-pos-rad`` is read).

    Measured once per loaded aircraft from a ±0.05 command about the current one (``run_ic``, a
    frozen step): (½, −½) when the two move in opposite senses (most of JSBSim's fleet), (½, ½) when
    in the same sense (the A4, F4N, f104, global5000 and 787-8 give the right aileron the left's
    sign: (left − right)/2 read zero on them), (1, 0) or (0, 1) when only one side moves."""
    cached = getattr(ac, "_aileron_weights", "unset")
    if cached != "unset":
        return cached
    if not (ac.has(_AILERON_PAIR[0]) and ac.has(_AILERON_PAIR[1])):
        ac._aileron_weights = None
        return None
    f = ac.fdm
    cmd = _COMMAND["aileron"]
    c0 = f[cmd]
    prev = f.get_trim_status()
    f.set_trim_status(True)
    try:
        d = []
        for dc in (+_DELTA_CMD, -_DELTA_CMD):
            f[cmd] = c0 + dc
            f.run_ic()
            d.append((f[_AILERON_PAIR[0]], f[_AILERON_PAIR[1]]))
        f[cmd] = c0
        f.run_ic()
    finally:
        f.set_trim_status(prev)
    dl, dr = d[0][0] - d[1][0], d[0][1] - d[1][1]
    tiny = 1e-9
    if abs(dl) > tiny and abs(dr) > tiny:
        w = (0.5, -0.5) if dl * dr < 0 else (0.5, 0.5)
    elif abs(dl) > tiny:
        w = (1.0, 0.0)
    elif abs(dr) > tiny:
        w = (0.0, 1.0)
    else:
        w = (0.5, -0.5)     # neither moves here: surface_map says so
    ac._aileron_weights = w
    return w


def _jsb_angle(ac, surface: str) -> float:
    f = ac.fdm
    if surface == "elevator":
        return f["fcs/elevator-pos-rad"]
    if surface == "rudder":
        return f["fcs/rudder-pos-rad"]
    w = aileron_weights(ac)
    if w is not None:
        return w[0] * f[_AILERON_PAIR[0]] + w[1] * f[_AILERON_PAIR[1]]
    if ac.has("fcs/left-aileron-pos-rad"):
        return f["fcs/left-aileron-pos-rad"]
    return f["fcs/aileron-pos-rad"]


#: The angle properties read per surface (one of them must exist and respond to the command).
_ANGLE_PROPERTIES = {"elevator": ("fcs/elevator-pos-rad",), "rudder": ("fcs/rudder-pos-rad",),
                     "aileron": _AILERON_PAIR + ("fcs/aileron-pos-rad",)}


def _unreadable(ac, surface: str) -> str:
    have = [p for p in _ANGLE_PROPERTIES[surface] if ac.has(p)]
    norm = f"fcs/{surface}-pos-norm"
    return (f"{ac.name}'s {surface} does not move its angle property "
            + (f"({', '.join(have)}" if have else f"(it has none of {', '.join(_ANGLE_PROPERTIES[surface])}")
            + (f"; its FCS moves {norm}, a normalised position, not an angle" if ac.has(norm) else "") + ") "
            + f"when {_COMMAND[surface]} moves, so the lab cannot read or command its {surface} in radians. "
              "Choose another aircraft (flightlab aircraft lists the fleet)")


_MOMENT = {"elevator": "moments/m-aero-lbsft", "aileron": "moments/l-aero-lbsft", "rudder": "moments/n-aero-lbsft"}
_COMMAND = {"elevator": "fcs/elevator-cmd-norm", "aileron": "fcs/aileron-cmd-norm", "rudder": "fcs/rudder-cmd-norm"}


#: Each surface's trim command, which JSBSim's FCS adds to its command before the surface's map.
TRIM_COMMAND = {"elevator": "fcs/pitch-trim-cmd-norm", "aileron": "fcs/roll-trim-cmd-norm",
                "rudder": "fcs/yaw-trim-cmd-norm"}


def trim_offset(ac, surface: str) -> float:
    """The surface's trim command now (0 when the aircraft has none)."""
    p = TRIM_COMMAND[surface]
    return float(ac.fdm[p]) if ac.has(p) else 0.0


def _measure_ladder(ac, s: str, cmd: str):
    """The JSBSim angle of surface ``s`` at commands ``c0 + _LADDER`` (clipped to ±1), refined where
    the map bends between two rungs (a kink of the FCS's gain, or a stop it clips at: each interval
    whose midpoint departs from the straight line by more than 1e-7 rad is halved, to 2^-14 of its
    width), and the rungs beyond a stop dropped (review: the c172p's elevator stop fell between two
    rungs, and 20° asked near it flew 21.9° unsaid). Returns ``(commands, angles, c0, stop_low,
    stop_high)``, commands increasing; a stop flag says the ladder's end is the surface's stop (no
    angle lies beyond it)."""
    f = ac.fdm
    c0 = f[cmd]

    def angle(c):
        f[cmd] = c
        f.run_ic()
        return _jsb_angle(ac, s)

    pts = {c: angle(c) for c in sorted({min(1.0, max(-1.0, c0 + d)) for d in _LADDER})}
    cs = sorted(pts)
    work = [(cs[i], cs[i + 1], 0) for i in range(len(cs) - 1)]
    while work:
        lo, hi, depth = work.pop()
        if depth >= 14:
            continue
        mid = 0.5 * (lo + hi)
        a_mid = angle(mid)
        pts[mid] = a_mid
        lin = pts[lo] + (pts[hi] - pts[lo]) * (mid - lo) / (hi - lo)
        if abs(a_mid - lin) > 1e-7:
            work += [(lo, mid, depth + 1), (mid, hi, depth + 1)]
    f[cmd] = c0
    off = trim_offset(ac, s)
    cs = sorted(pts)
    angles = [pts[c] for c in cs]
    cs = [c + off for c in cs]           # total command (the FCS sums command and trim command)
    c0 = c0 + off
    tol = 1e-10
    stop_lo = stop_hi = False
    while len(cs) > 2 and abs(angles[1] - angles[0]) <= tol:       # a plateau at the low end: its stop
        cs, angles, stop_lo = cs[1:], angles[1:], True
    while len(cs) > 2 and abs(angles[-1] - angles[-2]) <= tol:
        cs, angles, stop_hi = cs[:-1], angles[:-1], True
    return np.array(cs), np.array(angles), c0, stop_lo, stop_hi


def total_command(ac, sm: SurfaceMap, surface: str) -> float:
    """The surface's total command now: its command plus its trim command."""
    return float(ac.fdm[sm.command[surface]]) + trim_offset(ac, surface)


def surface_reach_rad(sm: SurfaceMap, surface: str, total_now: float | None = None) -> tuple[float, float]:
    """The smallest and largest increment [rad, Cook sign] the surface can reach from its total
    command ``total_now`` (default the first trim's): its stops where the map found them, else ±inf."""
    lad = (sm.ladder or {}).get(surface)
    if lad is None:
        return -math.inf, math.inf
    cs, angles, c0, stop_lo, stop_hi = lad
    if total_now is not None:
        c0 = float(total_now)
    a0 = float(np.interp(c0, cs, angles))
    lo, hi = -math.inf, math.inf
    for a_end, stop in ((angles[0], stop_lo), (angles[-1], stop_hi)):
        if stop:
            inc = sm.sign[surface] * (float(a_end) - a0)
            if inc < 0:
                lo = inc
            elif inc > 0:
                hi = inc
    return lo, hi


def surface_map(ac) -> SurfaceMap:
    """Measure (once per loaded aircraft) the Cook signs and command gains at the current state.

    Call at a trimmed, flying state (the trim does): the moments need dynamic pressure. The state is
    restored with ``run_ic`` afterwards (the ``ic/`` properties still hold the trim).
    """
    cached = getattr(ac, "_surface_map", None)
    if cached is not None:
        return cached
    f = ac.fdm
    prev_status = f.get_trim_status()
    f.set_trim_status(True)
    sign, gu, gd = {}, {}, {}
    try:
        for s, cmd in _COMMAND.items():
            c0 = f[cmd]
            f.run_ic()
            a0, m0 = _jsb_angle(ac, s), f[_MOMENT[s]]
            f[cmd] = c0 + _DELTA_CMD
            f.run_ic()
            a1, m1 = _jsb_angle(ac, s), f[_MOMENT[s]]
            f[cmd] = c0 - _DELTA_CMD
            f.run_ic()
            a2 = _jsb_angle(ac, s)
            f[cmd] = c0
            da = a1 - a0
            if abs(da) < 1e-9 or abs(m1 - m0) < 1e-9:
                # no measurable effect (e.g. no airspeed yet): assume JSBSim's usual convention
                sign[s] = 1.0 if s == "elevator" else -1.0
            else:
                sign[s] = -math.copysign(1.0, (m1 - m0) / da)
            gu[s] = da / _DELTA_CMD if abs(da) > 1e-9 else math.nan
            gd[s] = (a0 - a2) / _DELTA_CMD if abs(a0 - a2) > 1e-9 else gu[s]
        ladder = {s_: _measure_ladder(ac, s_, cmd) for s_, cmd in _COMMAND.items()}
        f.run_ic()
        f.get_propulsion().get_steady_state()
    finally:
        f.set_trim_status(prev_status)
    ok = lambda g: math.isfinite(g) and g != 0      # noqa: E731
    for s in _COMMAND:
        if not (ok(gu[s]) or ok(gd[s])):
            from ..errors import UnsupportedAircraftError

            raise UnsupportedAircraftError(_unreadable(ac, s))
        if not ok(gu[s]):       # a command at its stop on one side: the other side's gain
            gu[s] = gd[s]
        if not ok(gd[s]):
            gd[s] = gu[s]
    sm = SurfaceMap(sign, gu, gd, dict(_COMMAND), ladder)
    if all(abs(np.nan_to_num(g)) > 0 for g in gu.values()):
        ac._surface_map = sm
    return sm


def surface_angles_rad(ac, sm: SurfaceMap | None = None) -> dict:
    """Current elevator, aileron and rudder angles in Cook's convention [rad]."""
    sm = sm or surface_map(ac)
    return {f"{s}_rad": sm.sign[s] * _jsb_angle(ac, s) for s in ("elevator", "aileron", "rudder")}


def angle_to_command(sm: SurfaceMap, surface: str, delta_rad, total_now: float | None = None):
    """Command increment [-] that moves ``surface`` by ``delta_rad`` (Cook sign) from its position
    now, ``total_now`` the surface's total command now (command plus trim command:
    :func:`total_command`; default the first trim's, where the map was measured).

    Inverts the command-to-angle map measured over the whole command range (kinks and stops
    included); without it, the gain measured on the side of trim the increment goes to.
    """
    d_jsb = sm.sign[surface] * np.asarray(delta_rad, dtype=float)
    lad = (sm.ladder or {}).get(surface)
    if lad is not None:
        cs, angles, c0, stop_lo, stop_hi = lad
        if total_now is not None:
            c0 = float(total_now)
        a = angles - float(np.interp(c0, cs, angles))
        # the ladder inverted where the angle moves monotonically with the command. Beyond a stop
        # the command goes to the stop (fly says so, surface_reach_rad); beyond an end that is not a
        # stop (the command's own ±1) the end gains extend it and fly's clip at ±1 says so
        da = np.diff(a)
        if len(a) >= 2 and (np.all(da > 0) or np.all(da < 0)):
            c_rel = cs - c0
            if da[0] < 0:                       # angle falls with the command: sort by angle
                a, c_rel, stop_lo, stop_hi = a[::-1], c_rel[::-1], stop_hi, stop_lo
            out = np.interp(d_jsb, a, c_rel)
            lo_g = (c_rel[1] - c_rel[0]) / (a[1] - a[0])
            hi_g = (c_rel[-1] - c_rel[-2]) / (a[-1] - a[-2])
            out = np.where(d_jsb < a[0], c_rel[0] + (0.0 if stop_lo else (d_jsb - a[0]) * lo_g), out)
            out = np.where(d_jsb > a[-1], c_rel[-1] + (0.0 if stop_hi else (d_jsb - a[-1]) * hi_g), out)
            return out
    return gain_command_increment(sm, surface, delta_rad)


def gain_command_increment(sm: SurfaceMap, surface: str, delta_rad):
    """Command increment [-] for ``delta_rad`` (Cook sign) from the gains measured at the first trim
    on the side the increment goes to: :func:`angle_to_command` without the measured map, and the
    feedback loops' fast scalar form (a float in, a float out)."""
    gu, gd = sm.gain_up_rad[surface], sm.gain_down_rad[surface]
    if not (math.isfinite(gu) and math.isfinite(gd)) or gu == 0 or gd == 0:
        raise ValueError(f"the {surface} does not respond to its command on this aircraft")
    if isinstance(delta_rad, float):
        d = sm.sign[surface] * delta_rad
        return d / gu if (d >= 0) == (gu >= 0) else d / gd
    d_jsb = sm.sign[surface] * np.asarray(delta_rad, dtype=float)
    # an increasing command moves the JSBSim angle by gu per unit (gu may be negative)
    up = np.sign(d_jsb) == np.sign(gu)
    return np.where(up, d_jsb / gu, d_jsb / gd)
