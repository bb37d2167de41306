"""Control surfaces: JSBSim's surface properties mapped onto Cook's sign convention, and back to commands.

Cook (theory notes §1): positive elevator η is trailing edge down and gives a nose-down pitching
moment; positive aileron ξ gives a negative (left-wing-down) rolling moment; positive rudder ζ a
negative (nose-left) yawing moment. JSBSim aircraft differ in their own conventions, so the lab
does not assume: :func:`surface_map` measures, at a trimmed (frozen) state, the sign of each
surface's aerodynamic moment and the local command-to-surface gain on each side of trim. The mean
aileron angle is (left − right)/2 of JSBSim's positions (differential ailerons averaged).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SurfaceMap", "surface_map", "surface_angles_rad", "angle_to_command"]

_DELTA_CMD = 0.05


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


def _jsb_angle(ac, surface: str) -> float:
    f = ac.fdm
    if surface == "elevator":
        return f["fcs/elevator-pos-rad"]
    if surface == "rudder":
        return f["fcs/rudder-pos-rad"]
    if ac.has("fcs/left-aileron-pos-rad") and ac.has("fcs/right-aileron-pos-rad"):
        return 0.5 * (f["fcs/left-aileron-pos-rad"] - f["fcs/right-aileron-pos-rad"])
    if ac.has("fcs/left-aileron-pos-rad"):
        return f["fcs/left-aileron-pos-rad"]
    return f["fcs/aileron-pos-rad"]


_MOMENT = {"elevator": "moments/m-aero-lbsft", "aileron": "moments/l-aero-lbsft", "rudder": "moments/n-aero-lbsft"}
_COMMAND = {"elevator": "fcs/elevator-cmd-norm", "aileron": "fcs/aileron-cmd-norm", "rudder": "fcs/rudder-cmd-norm"}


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
        f.run_ic()
        f.get_propulsion().get_steady_state()
    finally:
        f.set_trim_status(prev_status)
    sm = SurfaceMap(sign, gu, gd, dict(_COMMAND))
    if all(abs(np.nan_to_num(g)) > 0 for g in gu.values()):
        ac._surface_map = sm
    return sm


def surface_angles_rad(ac, sm: SurfaceMap | None = None) -> dict:
    """Current elevator, aileron and rudder angles in Cook's convention [rad]."""
    sm = sm or surface_map(ac)
    return {f"{s}_rad": sm.sign[s] * _jsb_angle(ac, s) for s in ("elevator", "aileron", "rudder")}


def angle_to_command(sm: SurfaceMap, surface: str, delta_rad):
    """Command increment [-] that moves ``surface`` by ``delta_rad`` (Cook sign) from trim.

    Uses the gain measured on the side of trim the increment goes to.
    """
    d_jsb = sm.sign[surface] * np.asarray(delta_rad, dtype=float)
    gu, gd = sm.gain_up_rad[surface], sm.gain_down_rad[surface]
    if not (math.isfinite(gu) and math.isfinite(gd)) or gu == 0 or gd == 0:
        raise ValueError(f"the {surface} does not respond to its command on this aircraft")
    # an increasing command moves the JSBSim angle by gu per unit (gu may be negative)
    up = np.sign(d_jsb) == np.sign(gu)
    return np.where(up, d_jsb / gu, d_jsb / gd)
