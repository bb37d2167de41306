"""Static-stability exercises end to end: fly (or read) the points, reduce, put truth beside, report.

``run_static(plan)`` flies a campaign and reduces it; ``reduce_data(path, geometry)`` reduces a table
of measured points with no simulator. Both return a :class:`StaticOutcome`, which
:func:`write_outcome` turns into the report of :mod:`lab.report.static`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .. import units as U
from .campaign import StaticPlan, fly_campaign
from .points import LoadingSheet, StaticGeometry, read_loading, read_points
from ..errors import FlightLabError, InsufficientDataError
from .reduction import reduce_static

__all__ = ["StaticOutcome", "aircraft_geometry", "static_truth", "run_static", "reduce_data", "write_outcome"]


@dataclass
class StaticOutcome:
    """A reduced static test: result, point table, truth beside it, and how it was obtained."""

    result: object
    points: pd.DataFrame
    geometry: StaticGeometry
    conditions: dict
    truth: dict | None = None
    failures: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    extras: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = self.result.to_dict()
        d["extras"] = self.extras
        d["truth"] = self.truth
        d["conditions"] = self.conditions
        d["failures"] = self.failures
        d["notes"] = list(self.notes)
        return d


def aircraft_geometry(ac) -> StaticGeometry:
    """Reduction geometry of a loaded aircraft: wing from JSBSim, elevator from the lab model's lab.toml."""
    c = ac.meta.get("controls", {})
    g = ac.geometry
    if {"elevator_area_m2", "elevator_chord_m", "gearing_rad_m"} <= c.keys():
        return StaticGeometry(g.S_m2, g.cbar_m, c["elevator_area_m2"], c["elevator_chord_m"], c["gearing_rad_m"],
                              name=ac.name, h_reference=g.h_reference)
    return StaticGeometry(g.S_m2, g.cbar_m, name=ac.name, h_reference=g.h_reference)


def controls_flown(ac, controls: str, what: str, free_hint: str = "") -> tuple[str, list[str]]:
    """The controls a test on ``ac`` can reduce, and the note when that is less than asked: an
    aircraft without a stick force gives the controls-fixed ``what`` only; asked for the free one
    alone, :class:`lab.errors.InsufficientDataError` (``free_hint`` added to what to do)."""
    if controls in ("free", "both") and not ac.has_stick_force:
        if controls == "free":
            raise InsufficientDataError(f"{ac.name} models no stick force: the controls-free {what} cannot be "
                                        f"flown; use controls = fixed{free_hint}")
        return "fixed", [f"{ac.name} models no stick force: only the controls-fixed {what} was reduced."]
    return controls, []


def static_truth(plan: StaticPlan) -> dict:
    """What the result should be, from the model itself.

    Lab models with a design file: the design neutral points (eq 3.18, 3.26, power off) and the
    frozen-state points of the flying model at the middle cg. Stock aircraft: the frozen-state
    aerodynamic neutral point at the middle cg and reference speed, and why a trim-gradient result
    may differ from it.
    """
    from ..flight.aircraft import Aircraft
    from ..flight.trim import FlightCondition, trim
    from .truth import frozen_neutral_points

    truth: dict = {}
    if plan.aircraft == "jetstream":
        from ..aircraft_design.jetstream import design_neutral_points, load_design
        np_ = design_neutral_points(load_design())
        truth["design"] = {"h_n": np_["h_n"], "h_n_free": np_["h_n_free"],
                           "source": "design.toml, eq 3.18 and 3.26 (power effects off)"}
    h_mid = sorted(plan.cg_h)[len(plan.cg_h) // 2]
    ac = Aircraft.load(plan.aircraft)
    ac.set_loading(weight_kg=plan.weight_kg, cg_h=h_mid)
    tab = "hands_off" if ac.has_tab and ac.has_stick_force else None
    cond = FlightCondition(plan.altitude_m, V_cas_m_s=plan.reference_speed)
    if plan.power == "glide":  # at the test's own power state
        trim(ac, cond, mode="throttle_fixed", throttle=0.0, tab=tab)
    else:
        trim(ac, cond, tab=tab)
    has_switch = ac.has("aero/power-effects-on")
    fz = frozen_neutral_points(ac, power_effects=False if has_switch else None)
    truth["frozen_state"] = {"h_n": fz.h_n, "h_n_free": fz.h_n_free, "at_cg_h": fz.h, "CL": fz.CL,
                             "power_effects": fz.power_effects, "method": fz.to_dict()["method"]}
    if has_switch:
        truth["explanation"] = (
            "The design and frozen-state values are the aerodynamic (power-off) neutral points. A test flown "
            "with power on (throttle held at level-flight power) includes the thrust-line moment and the "
            "slipstream over the tail, which move the trim-gradient neutral points forward (Cook §3.3): "
            "fly the plan with power_effects = false to compare like with like.")
    elif any(t == "piston" or t == "electric" for t in ac.engine_types):
        truth["explanation"] = (
            "Propeller aircraft: the frozen-state value is aerodynamic, while the flight test's trim "
            "gradients include the propeller wash over the tail, which changes elevator power with "
            "speed and power (for the c172p it moves the trim-gradient point well aft): a genuine power "
            "effect, not an error of the reduction.")
    else:
        truth["explanation"] = ("Jet without propeller wash: the trim-gradient and frozen-state controls-fixed "
                                "neutral points agree to about 0.01-0.02 c̄ (speed and thrust-line effects).")
    if not ac.has_stick_force:
        truth["free"] = f"{plan.aircraft} models no stick force: the controls-free test does not apply"
    return truth


def _extras(points: pd.DataFrame, geometry: StaticGeometry) -> dict:
    """Neutral point against C_L (where every series covers it) and the tab-angle-to-trim test."""
    import numpy as np

    from ..errors import FlightLabError as _E
    from .reduction import fit_trim_slopes, lift_coefficient, neutral_point, neutral_point_vs_CL

    out: dict = {}
    base = points[~points["tab_variant"]] if "tab_variant" in points.columns else points
    CL = pd.Series(lift_coefficient(base, geometry), index=base.index)
    lo = max(CL[idx].min() for idx in base.groupby("cg_h").groups.values())
    hi = min(CL[idx].max() for idx in base.groupby("cg_h").groups.values())
    if hi > lo:
        try:
            t = neutral_point_vs_CL(base, geometry, "fixed", list(np.linspace(lo, hi, 5)))
            out["np_vs_CL"] = t[["CL", "h_n", "ci95_lo", "ci95_hi", "se"]].to_dict("records")
        except (_E, ValueError):
            pass
    if "tab_variant" in points.columns and points["tab_variant"].any():
        tab_pts = points[points["tab_variant"]]
        out["tab"] = neutral_point(fit_trim_slopes(tab_pts, geometry, y="tab_rad"), which="tab").to_dict()
    return out


def _unused_speed_limits(speed_limits_kt, extras) -> list[str]:
    """A note when 14 CFR 25.175's bounding speeds were given but no stick force against speed was
    judged (the controls-fixed test only, or an aircraft without a stick force)."""
    if speed_limits_kt and any(v is not None for v in speed_limits_kt.values()) and "speed_stability" not in extras:
        return ["the bounding speeds given for 14 CFR 25.175 (--vsr-kcas, --vsw-kcas, --vmax-kcas) were not used: no "
                "stick force against speed was judged (no controls-free points with a stick force)"]
    return []


def run_static(plan: StaticPlan, *, workers: int | None = None, progress=None, with_truth: bool = True,
               compare_glide: bool = False, flight_phase: str = "cruise",
               speed_limits_kt: dict | None = None) -> StaticOutcome:
    """Fly ``plan`` and reduce it (controls fixed, free or both as the plan says).

    ``compare_glide`` also flies the plan at idle power and reports both neutral points side by side.
    ``flight_phase`` and ``speed_limits_kt`` go to
    :func:`~lab.static.speed_stability.assess_speed_stability` (14 CFR 25.173 and 25.175).
    """
    from ..flight.aircraft import Aircraft

    ac = Aircraft.load(plan.aircraft)
    geometry = aircraft_geometry(ac)
    controls, notes = controls_flown(ac, plan.controls, "test", ", or the lab aircraft (jetstream)")
    camp = fly_campaign(plan, workers=workers, progress=progress)
    try:
        result = reduce_static(camp.points, geometry, controls=controls)
    except InsufficientDataError as e:
        if not camp.failures:
            raise
        why = "; ".join(f"h = {f['cg_h']:.3f}, {f['speed_cas_m_s'] * U.M_S_TO_KT:.0f} KCAS: {f['error']}"
                        for f in camp.failures[:3])
        raise InsufficientDataError(f"{e} ({len(camp.failures)} point(s) failed to fly, e.g. {why})") from None
    extras = _extras(camp.points, geometry)
    if controls in ("free", "both"):
        from .speed_stability import assess_speed_stability

        ss = assess_speed_stability(camp.points, friction_band_N=plan.friction_band_N or None,
                                    trim_speed_kt=plan.reference_speed * U.M_S_TO_KT, flight_phase=flight_phase,
                                    speed_limits_kt=speed_limits_kt)
        if ss:
            extras["speed_stability"] = ss
    notes += _unused_speed_limits(speed_limits_kt, extras)
    if compare_glide and plan.power == "level":
        from dataclasses import replace
        gcamp = fly_campaign(replace(plan, power="glide", tab_variant=False), workers=workers)
        camp.failures.extend({**f, "stage": f"glide {f['stage']}"} for f in gcamp.failures)
        try:
            g = reduce_static(gcamp.points, geometry, controls=controls)
            extras["glide"] = {"power_fixed": result.fixed.h_n if result.fixed else None,
                               "power_free": result.free.h_n if result.free else None,
                               "glide_fixed": g.fixed.h_n if g.fixed else None,
                               "glide_free": g.free.h_n if g.free else None}
        except FlightLabError as e:
            notes.append(f"glide comparison not reduced: {e}")
    weight_text, power_effects_text = as_flown_loading(ac, plan.weight_kg, plan.power_effects, camp.points)
    conditions = {
        "aircraft": plan.aircraft, "altitude_m": plan.altitude_m, "altitude_ft": plan.altitude_m * U.M_TO_FT,
        "weight_kg": weight_text, "cg_h": list(plan.cg_h),
        "speeds_kcas": [round(v * U.M_S_TO_KT, 2) for v in plan.speeds_cas_m_s],
        "reference_speed_kcas": plan.reference_speed * U.M_S_TO_KT, "power": plan.power,
        "power_effects": power_effects_text, "noise": plan.noise, "turbulence": plan.turbulence,
        "friction_band_N": plan.friction_band_N, "seed": plan.seed, "h_reference": ac.geometry.h_reference,
        "points_averaged_s": plan.average_s,
    }
    truth = static_truth(plan) if with_truth else None
    if with_truth and (plan.noise != "none" or plan.turbulence != "none" or plan.friction_band_N):
        from dataclasses import replace
        clean = replace(plan, noise="none", turbulence="none", friction_band_N=0.0, tab_variant=False)
        clean_points = fly_campaign(clean, workers=workers).points
        ref = reduce_static(clean_points, geometry, controls=controls).to_dict()
        truth["flight_test_expectation"] = {
            "h_n": (ref["neutral_point_fixed"] or {}).get("h"), "h_n_free": (ref["neutral_point_free"] or {}).get("h"),
            "source": "the same plan flown without noise, turbulence or friction"}
        if "speed_stability" in extras:
            from .speed_stability import assess_speed_stability

            ref_ss = assess_speed_stability(clean_points, trim_speed_kt=plan.reference_speed * U.M_S_TO_KT)
            if ref_ss:
                extras["speed_stability_expectation"] = {
                    "aft_limit_h": ((ref_ss.get("cg_limits") or {}).get("aft") or {}).get("h"),
                    "zero_h": ((ref_ss.get("line") or {}).get("zero") or {}).get("h"),
                    "average_gradient_N_per_kt": [r.get("average_gradient_N_per_kt") for r in ref_ss["cg"]],
                    "source": "the same plan flown without noise, turbulence or friction"}
    return StaticOutcome(result, camp.points, geometry, conditions, truth, camp.failures, notes, extras)


#: C_L a stabilised point can hold (Cook 3.1, 2 n W / (ρ V² S)): beyond it the speed, weight or wing
#: area is in another unit, or the point was flown below the stall.
CL_PLAUSIBLE = (0.05, 2.5)


def data_notes(pts, controls: str) -> list[str]:
    """What a user should know of a measured point table before reading its neutral points: the
    points each test leaves out (no elevator or stick force), rows that repeat another exactly (each
    counts as a point and narrows the intervals), and lift coefficients no trimmed wing gives."""
    notes = []
    if "CL" in pts.columns:
        no_cl = ~np.isfinite(pts["CL"].to_numpy(float))
        if "nz" in pts.columns:
            # a blank load factor (a manoeuvre table's, left as NaN) is said by its reduction: not here
            # with a wrong cause (review)
            no_cl &= np.isfinite(pts["nz"].to_numpy(float))
        n = int(no_cl.sum())
        if n:
            notes.append(f"{n} of {len(pts)} points have no C_L (their speed, density or pressure altitude is missing) "
                         "and are left out of every test")
    for col, test, on in (("elevator_rad", "controls-fixed", True), ("stick_force_N", "controls-free", controls != "fixed")):
        if on and col in pts.columns:
            n = int(pts[col].isna().sum())
            if n:
                notes.append(f"{n} of {len(pts)} points have no {col} and are left out of the {test} test")
    num = pts.select_dtypes("number")
    dup = num.duplicated(keep="first").to_numpy()
    if dup.any():
        rows = [int(i) + 1 for i in np.flatnonzero(dup)[:10]]
        notes.append(f"{int(dup.sum())} point(s) repeat an earlier one in every number (rows {rows}, 1 = the table's "
                     "first): each counts as a "
                     "point and narrows the intervals; drop them if they are copies")
    if "CL" in pts.columns:
        cl = pts["CL"].to_numpy(float)
        bad = np.isfinite(cl) & ((cl < CL_PLAUSIBLE[0]) | (cl > CL_PLAUSIBLE[1]))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            notes.append(f"C_L = {cl[i]:.3g} at point {i + 1} (1 = the table's first; {int(bad.sum())} point(s) outside {CL_PLAUSIBLE[0]:g} .. "
                         f"{CL_PLAUSIBLE[1]:g}, the range a trimmed wing holds): check the speed's, the weight's and the "
                         "wing area's units, or whether the point was flown below the stall")
    return notes


def read_measured(path, geometry, *, column_map=None, loading=None, controls: str = "both",
                  fixed_only: str = "test was", **read_kw):
    """A measured point table made ready for a reduction (static or manoeuvre): the geometry (a
    :class:`~lab.static.points.StaticGeometry` or its TOML), the loading sheet(s) (read from TOML
    when a path), the points (:func:`~lab.static.points.read_points`, ``read_kw`` passed on), the
    controls asked made ``"fixed"`` when the table has no stick force (said: "only the
    controls-fixed <fixed_only> reduced"), and :func:`data_notes`.

    Returns ``(geometry, loading, points, controls, notes)``."""
    geo = geometry if isinstance(geometry, StaticGeometry) else StaticGeometry.from_toml(geometry)
    if loading is not None and not isinstance(loading, (LoadingSheet, dict)):
        loading = read_loading(loading)
    pts = read_points(path, column_map=column_map, geometry=geo, loading=loading, **read_kw)
    notes = []
    if controls == "both" and ("stick_force_N" not in pts.columns or pts["stick_force_N"].isna().all()):
        controls = "fixed"
        notes.append("the table has no stick force (stick_force_N absent or empty): only the controls-fixed "
                     f"{fixed_only} reduced")
    notes += data_notes(pts, controls)
    return geo, loading, pts, controls, notes


def reduce_data(path, geometry: StaticGeometry | str | Path, *, column_map=None, loading=None,
                controls: str = "both", friction_band_N: float | None = None, trim_speed_kt: float | None = None,
                flight_phase: str = "cruise", speed_limits_kt: dict | None = None) -> StaticOutcome:
    """Reduce a table of measured test points (no simulator). ``loading`` is a
    :class:`~lab.static.points.LoadingSheet`, a dict of them by series, or the path of their TOML
    file (:func:`~lab.static.points.read_loading`)."""
    geo, loading, pts, controls, notes = read_measured(path, geometry, column_map=column_map, loading=loading,
                                                       controls=controls, fixed_only="test was")
    result = reduce_static(pts, geo, controls=controls)
    extras = {}
    if controls in ("free", "both"):
        from .speed_stability import assess_speed_stability

        ss = assess_speed_stability(pts, friction_band_N=friction_band_N, trim_speed_kt=trim_speed_kt,
                                    flight_phase=flight_phase, speed_limits_kt=speed_limits_kt)
        if ss:
            extras["speed_stability"] = ss
    notes = list(notes) + _unused_speed_limits(speed_limits_kt, extras)
    conditions = {"data": str(path), "geometry": geo.to_dict(), "column_map": None if column_map is None else str(column_map)}
    if loading is not None:
        conditions["loading"] = (", ".join(loading) if isinstance(loading, dict)
                                 else str(getattr(loading, "name", None) or "given"))
    return StaticOutcome(result, pts, geo, conditions, None, [], notes, extras)


def as_flown_loading(ac, weight_kg, power_effects, points) -> tuple:
    """The test mass and power effects as flown, for a report's conditions, not a plan's "as loaded"
    ``None`` (review: reports read weight "—" and power effects "as loaded" while every point had its
    weight and the lab model its power effects on)."""
    if weight_kg is not None:
        weight_text = weight_kg
    elif points is not None and len(points) and "weight_N" in points.columns:
        weight_text = f"{float(np.nanmean(points['weight_N'])) / U.G0_M_S2:.1f} (as loaded)"
    else:
        weight_text = "as loaded"
    if power_effects is not None:
        power_text = "on" if power_effects else "off"
    elif ac.has("aero/power-effects-on"):
        power_text = ("on" if ac.fdm["aero/power-effects-on"] else "off") + " (the model's default)"
    else:
        power_text = "as modelled (no switch)"
    return weight_text, power_text


def write_outcome(outcome: StaticOutcome, out_dir, *, title: str) -> dict:
    """Write the static report (Markdown, figures, results.json, points.csv) for ``outcome``."""
    from ..report.static import write_static_report

    return write_static_report(outcome.result, outcome.points, outcome.geometry, Path(out_dir), title=title,
                               conditions=outcome.conditions, truth=outcome.truth, failures=outcome.failures,
                               notes=outcome.notes, extras=outcome.extras)
