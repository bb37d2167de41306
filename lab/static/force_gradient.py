"""Stick force per g against MIL-F-8785C §3.2.2.2.1 (Table V), and the cg limits it sets.

The manoeuvre test measures the stick force per g F_s/n at each cg (:func:`lab.static.manoeuvre.per_g_slopes`).
A flight-test engineer's next step is to hold it against the specification: Table V bounds the
gradient from above (too heavy to manoeuvre; the bound falls as 1/(n/α)) and from below (too light:
the pilot can overstress the aircraft), per controller (wheel or centre stick) and level
(:func:`lab.modes.flying_qualities.stick_force_per_g_limits`). Since the gradient falls linearly as
the cg moves aft (at one speed and weight, F_s/n ∝ h_m' − h: Cook eq 3.31 along the manoeuvre, the
controls-free manoeuvre point h_m' where it vanishes), the straight line through the per-cg
gradients gives

* the cg where the gradient falls to the Level 1 (and Level 2) minimum: the **aft cg limit** the
  manoeuvring stick force sets, ahead of h_m';
* the cg where it rises to the Level 1 (and Level 2) maximum: the forward limit;
* the line's zero, a cross-check of the reduction's h_m' (which normalises by the dynamic pressure
  and C_W of each point; the line here is in newtons, so it holds for the speed and weight flown).

Each with a 95 % interval by Fieller's theorem, as the neutral points (:mod:`lab.static.reduction`):
the line is fitted by weighted least squares on the gradients' standard errors, the critical value
Student's t with the per-cg fits' pooled degrees of freedom.

n/α is measured too, from the same points: the reciprocal of the angle of attack per g at constant
speed (MIL-F-8785C's definition: the steady normal acceleration per unit angle of attack for an
incremental elevator deflection at constant speed).

The Table V values are not confirmed against the specification's text (the data file's
``[manoeuvring_force]`` says why); every rating carries that note.
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd
from scipy import stats

from lab.errors import SettingsError
from lab.modes.flying_qualities import canonical_controller as _canonical_controller

__all__ = ["n_alpha_by_cg", "assess_stick_force_per_g", "line_band", "bands_N_per_g", "weighted_line", "line_crossing",
           "pooled_standard_errors",
           "PROVENANCE_NOTE"]

#: Said beside every rating (the data file's provenance, in one sentence).
PROVENANCE_NOTE = ("MIL-F-8785C Table V as widely quoted, not confirmed against the specification's text (the "
                   "lab holds no readable copy; Level 1 is the best-attested, Levels 2-3 less so): check the limits "
                   "before quoting a rating")

#: n/α of aeroplanes [g/rad]: light aircraft at low speed about 3-5, transports at cruise 15-30, fighters
#: at high dynamic pressure up to about 60; outside this a table's incidence is in another unit.
N_ALPHA_PLAUSIBLE_G_RAD = (1.0, 100.0)


def n_alpha_by_cg(points: pd.DataFrame) -> pd.DataFrame:
    """n/α [g/rad] per series: the reciprocal of the angle of attack per g (``alpha_rad`` against
    ``nz``, the slopes of :func:`lab.static.manoeuvre.per_g_slopes`, instrumental variables for
    wind-up windows), its standard error by the delta method.

    Returns a frame with ``series``, ``h``, ``n_alpha_g_rad``, ``n_alpha_se_g_rad``, ``n`` (empty
    without an ``alpha_rad`` column); ``attrs["method"]`` says how the slopes were read."""
    from .manoeuvre import per_g_slopes

    cols = ["series", "h", "n_alpha_g_rad", "n_alpha_se_g_rad", "n"]
    if "series" not in points.columns:
        from .points import prepare_points

        points = prepare_points(points, blank_nz_is_level=False)
    if "alpha_rad" not in points.columns or not np.isfinite(pd.to_numeric(points["alpha_rad"], errors="coerce")).any():
        return pd.DataFrame(columns=cols)
    from .reduction import INSTRUMENT_COLUMN

    # pull-ups and turns flown at set load factors: the set n as the instrument (a gust moves α and
    # n_z of a point together and the two-second means carry both, which least squares of α on the
    # measured n_z would read as errors in the regressor; on the Jetstream's light seed 3 the two
    # agreed to 0.1 %, both 4-7 % off the truth per cg: the points' own scatter)
    inst = ("load_factor_target" if INSTRUMENT_COLUMN not in points.columns and "load_factor_target" in points.columns
            and np.isfinite(pd.to_numeric(points["load_factor_target"], errors="coerce")).all() else None)
    s = per_g_slopes(points, "alpha_rad", instrument=inst)
    method = ("instrumental variables on the time since the wind-up began" if INSTRUMENT_COLUMN in points.columns
              else "instrumental variables on the set load factor" if inst else
              "least squares on the measured n_z" + (" (the table's load_factor_target is incomplete)"
                                                     if "load_factor_target" in points.columns else ""))
    fell_back = [str(r["series"]) for _, r in s.iterrows() if str(r.get("method", "")).startswith("least squares (")]
    if fell_back and (inst or INSTRUMENT_COLUMN in points.columns):
        method += (f"; least squares in {', '.join(fell_back)} (the instrument does not move with n there)")
    rows = []
    for _, r in s.iterrows():
        slope, se = float(r["slope"]), float(r["se"])
        if not (math.isfinite(slope) and slope > 0):
            continue                      # α not rising with n: no n/α (a record problem, said by the caller)
        rows.append({"series": r["series"], "h": float(r["h"]), "n_alpha_g_rad": 1.0 / slope,
                     "n_alpha_se_g_rad": se / slope ** 2, "n": int(r["n"])})
    out = pd.DataFrame(rows, columns=cols)
    out.attrs["method"] = method
    return out


def line_band(line: Mapping, h) -> tuple[np.ndarray, np.ndarray]:
    """A rating's straight line against the cg (``assess_stick_force_per_g(...)["line"]``, or the
    speed stability's) at ``h`` and the half-width of its 95 % confidence band there, in the line's
    own unit (its keys: ``h_mean``, ``t_crit``, ``intercept_at_h_mean_*``, ``slope_*``,
    ``var_intercept*``, ``var_slope*``)."""
    key = lambda prefix: next(k for k in line if k.startswith(prefix))  # noqa: E731
    h = np.asarray(h, float)
    x = h - float(line["h_mean"])
    y = float(line[key("intercept_at_h_mean")]) + float(line[key("slope_")]) * x
    t = float(line["t_crit"]) if line.get("t_crit") is not None else math.nan
    v = float(line[key("var_intercept")]) + x * x * float(line[key("var_slope")])
    band = t * np.sqrt(np.maximum(v, 0.0)) if math.isfinite(t) else np.zeros_like(h)
    return y, band


def bands_N_per_g(controller: str, n_alpha: float, limit_load_factor_g: float) -> list[tuple[float, float]]:
    """Table V's bands [N/g] at n/α; without n/α (NaN) the Level 1 and 2 maxima unknown (inf)."""
    from lab.modes.flying_qualities import stick_force_per_g_limits

    if n_alpha is not None and math.isfinite(n_alpha) and n_alpha > 0:
        return stick_force_per_g_limits(controller, n_alpha, limit_load_factor_g)
    lims = stick_force_per_g_limits(controller, 1.0, limit_load_factor_g)
    return [(lo, math.inf if k < 3 else hi) for k, (lo, hi) in enumerate(lims, start=1)]


def pooled_standard_errors(se: np.ndarray, s_i: np.ndarray, nu_i: np.ndarray) -> tuple[np.ndarray, int, bool]:
    """Per-cg standard errors with the residual scatter pooled over the cgs, as the neutral points'
    (:func:`lab.static.reduction.neutral_point`): the same instruments and pilot at every cg, so each
    is the pooled scatter times its own design factor (``se_i / s_i``), with ``Σ ν_i`` degrees of
    freedom. Returns ``(se, nu, pooled)``; the standard errors as given (not pooled) where a cg's
    scatter is zero or unknown (noise-free data)."""
    se, s_i, nu_i = np.asarray(se, float), np.asarray(s_i, float), np.maximum(np.asarray(nu_i, int), 0)
    nu = int(nu_i.sum())
    s2 = float(np.sum(nu_i * s_i ** 2) / nu) if nu > 0 else math.nan
    pooled = bool(math.isfinite(s2) and s2 > 0 and np.all(s_i > 0))
    return (se / s_i * math.sqrt(s2) if pooled else se), nu, pooled


def weighted_line(h: np.ndarray, F: np.ndarray, se: np.ndarray, dof: int) -> dict:
    """Weighted straight line F = a + b (h − h̄) with its variances and critical value; ordinary
    least squares with the gradients' own scatter when a standard error is zero (noise-free)."""
    k = len(h)
    if np.all(np.isfinite(se)) and np.all(se > 0):
        w = 1.0 / se ** 2
        hbar = float(np.sum(w * h) / np.sum(w))
        x = h - hbar
        Sw, Swxx = float(np.sum(w)), float(np.sum(w * x * x))
        a, b = float(np.sum(w * F) / Sw), float(np.sum(w * x * F) / Swxx)
        v11, v22, nu, method = 1.0 / Sw, 1.0 / Swxx, dof, "weighted by the gradients' standard errors"
        chi2 = float(np.sum(w * (F - a - b * x) ** 2))
        # the straight line's lack of fit in h against F(k - 2, nu), as the neutral points' test
        lack_p = float(stats.f.sf(chi2 / (k - 2), k - 2, nu)) if k > 2 and nu > 0 else math.nan
    else:
        hbar = float(np.mean(h))
        x = h - hbar
        Sxx = float(x @ x)
        a, b = float(np.mean(F)), float(x @ (F - np.mean(F))) / Sxx
        nu = k - 2
        s2 = float(np.sum((F - a - b * x) ** 2)) / nu if nu > 0 else math.nan
        v11, v22, method, chi2 = s2 / k, s2 / Sxx, "ordinary least squares (standard errors zero)", math.nan
        lack_p = math.nan
    t = float(stats.t.ppf(0.975, nu)) if nu > 0 else math.nan
    return {"a": a, "b": b, "hbar": hbar, "v11": v11, "v22": v22, "t": t, "dof": int(nu), "method": method,
            "chi2": chi2, "lack_of_fit_p": lack_p}


def line_crossing(line: dict, target: float, h_span: tuple[float, float]) -> dict:
    """The cg where a :func:`weighted_line` reaches ``target`` (in the line's unit), with its Fieller
    95 % interval and how far beyond the tested cgs ``h_span`` it lies."""
    from .reduction import _fieller

    a, b = line["a"] - target, line["b"]
    out = {"h": None, "ci95": [None, None], "ci_kind": "undetermined", "extrapolated": None,
           "extrapolation_cg_spans": None}
    if b == 0 or not math.isfinite(b):
        return out
    h = line["hbar"] - a / b
    if math.isfinite(line["t"]) and math.isfinite(line["v11"]):
        kind, roots = _fieller(a, b, line["v11"], 0.0, line["v22"], line["t"])
        out["ci_kind"] = kind
        if kind == "bounded":
            out["ci95"] = [line["hbar"] + roots[0], line["hbar"] + roots[1]]
    lo, hi = h_span
    beyond = 0.0 if lo <= h <= hi else (lo - h if h < lo else h - hi)
    out.update({"h": float(h), "extrapolated": bool(beyond > 0),
                "extrapolation_cg_spans": float(beyond / (hi - lo)) if hi > lo else None})
    return out


def assess_stick_force_per_g(result, points: pd.DataFrame, *, controller: str, limit_load_factor_g: float,
                             truth: Mapping | None = None, geometry=None,
                             limit_load_factor_source: str | None = None) -> dict:
    """The stick force per g of a reduced manoeuvre test against Table V, per cg and along the cg.

    Parameters
    ----------
    result : lab.static.manoeuvre.ManoeuvreResult
        With ``stick_force_per_g`` (a controls-free test).
    points : pandas.DataFrame
        The test points (for n/α: ``alpha_rad`` against ``nz``; for the truth's dynamic pressure).
    controller : {"wheel", "centerstick"}
    limit_load_factor_g : float
        n_L [g].
    truth : mapping, optional
        The campaign's truth (:func:`lab.static.manoeuvre.truth_from_campaign`): its ``per_cg``
        ``dCH_dn_per_g`` and ``d_alpha_dn_rad_per_g`` give the design's F_s/n and n/α.
    geometry : lab.static.points.StaticGeometry, optional
        The elevator geometry, to turn the truth's dC_H/dn into newtons.

    Returns
    -------
    dict
        ``cg``: per cg F_s/n [N/g] with standard error and 95 % interval, n/α [g/rad], the limits
        [N/g] and the level of the estimate and the levels its interval spans; ``line``: the
        straight line through them against h and its zero; ``cg_limits``: where it meets the Level
        1 and 2 minima (aft) and maxima (forward), with 95 % intervals, at ``n_alpha_mean_g_rad``;
        ``notes``.

    Raises
    ------
    lab.errors.SettingsError
        An unknown controller, n_L not above 1 g, or a test without stick force.

    ``limit_load_factor_source`` says where n_L came from (shown beside it in the report).
    """
    from lab.modes.flying_qualities import (LEVEL_WORSE_THAN_3, stick_force_per_g_level,
                                            stick_force_per_g_limits)

    stick_force_per_g_limits(controller, 1.0, limit_load_factor_g)          # checks the arguments early
    if "series" not in points.columns:
        from .points import prepare_points

        points = prepare_points(points, blank_nz_is_level=False)
    sf = result.stick_force_per_g
    if sf is None or not len(sf):
        raise SettingsError("the stick force per g is rated from a controls-free test (stick force measured); this "
                            "test has none")
    na = n_alpha_by_cg(points)
    notes: list[str] = []
    na_by = {r["series"]: r for _, r in na.iterrows()}
    if len(na):
        na_mean = float(np.average(na["n_alpha_g_rad"], weights=np.asarray(na["n"], float)))
    else:
        na_mean = math.nan
        notes.append("n/α could not be measured (no angle of attack rising with n in the points): the gradients are "
                     "rated against the minima only (which n/α does not enter); the maxima, which fall as 1/(n/α), "
                     "are not rated, nor the forward cg limits")
    truth_by = {}
    if truth and geometry is not None and geometry.S_e_m2 and "per_cg" in truth:
        from .points import dynamic_pressure_Pa

        for t in truth["per_cg"]:
            if "dCH_dn_per_g" not in t:
                continue
            if t.get("qbar_Pa"):
                q = float(t["qbar_Pa"])                  # the trim's: the truth carries no measurement noise
            else:
                g = points[np.isclose(points["cg_h"].to_numpy(float), float(t["cg_h"]), atol=5e-4)]
                qs = dynamic_pressure_Pa(g)
                qs = qs[np.isfinite(qs)]
                if not len(qs):
                    continue
                q = float(np.mean(qs))
            F_t = float(t["dCH_dn_per_g"]) * q * geometry.S_e_m2 * geometry.cbar_e_m * geometry.gearing_rad_m
            na_t = 1.0 / float(t["d_alpha_dn_rad_per_g"]) if t.get("d_alpha_dn_rad_per_g") else None
            # the truth's g is the manoeuvre's kinematic load factor (q = g (n - 1)/V), the test's the
            # accelerometer's n_z: converted by the truth's own steady n_z (n cos α in a pull-up)
            k = float(t["d_nz_dn"]) if t.get("d_nz_dn") else None
            truth_by[round(float(t["cg_h"]), 4)] = {
                "stick_force_per_g_N": F_t / k if k else F_t,
                "n_alpha_g_rad": (na_t * k if k else na_t) if na_t else None,
                "accelerometer_g_per_g": k,
                "per_manoeuvre_g": {"stick_force_per_g_N": F_t, "n_alpha_g_rad": na_t}}
    # the residual scatter pooled over the cgs (per-cg scatter from five points each weighted the line
    # by chance: its intervals held the truth too rarely)
    sf = sf.sort_values("h")
    s_i = sf["residual_std"].to_numpy(float) if "residual_std" in sf.columns else np.full(len(sf), math.nan)
    se_all, nu, pooled = pooled_standard_errors(sf["se"].to_numpy(float), s_i, sf["n"].to_numpy(int) - 2)
    rows = []
    for i, (_, r) in enumerate(sf.iterrows()):
        F, se, n = float(r["slope"]), float(se_all[i]), int(r["n"])
        dof_F = nu if pooled else n - 2
        tcrit = float(stats.t.ppf(0.975, dof_F)) if dof_F > 0 else math.nan
        ci = [F - tcrit * se, F + tcrit * se] if math.isfinite(tcrit) and math.isfinite(se) else [None, None]
        nar = na_by.get(r["series"])
        n_alpha = float(nar["n_alpha_g_rad"]) if nar is not None else na_mean
        na_ci = None
        if nar is not None and int(nar["n"]) > 2:
            t_na = float(stats.t.ppf(0.975, int(nar["n"]) - 2))
            half = t_na * float(nar["n_alpha_se_g_rad"])
            na_ci = [float(nar["n_alpha_g_rad"]) - half, float(nar["n_alpha_g_rad"]) + half]
        row = {"h": float(r["h"]), "series": r["series"], "stick_force_per_g_N": F, "stick_force_per_g_se_N": se,
               "stick_force_per_g_ci95_N": ci, "stick_force_per_g_dof": int(dof_F), "points": n,
               "n_alpha_g_rad": n_alpha if math.isfinite(n_alpha) else None,
               "n_alpha_se_g_rad": float(nar["n_alpha_se_g_rad"]) if nar is not None else None,
               "n_alpha_ci95_g_rad": na_ci}
        lim = bands_N_per_g(controller, n_alpha, limit_load_factor_g)
        row["limits_N_per_g"] = {f"level{k}": [lo, hi if math.isfinite(hi) else None]
                                 for k, (lo, hi) in enumerate(lim, start=1)}
        row["maxima_rated"] = bool(math.isfinite(n_alpha))
        row["level"] = stick_force_per_g_level(F, lim)
        if ci[0] is not None:
            # the levels the interval spans: the best is the first band the interval meets, at the
            # n/α interval's low end (the highest maxima); the worst at the interval's ends (the
            # bands are nested, so a level is worst at an end), at n/α's high end (the lowest maxima)
            lo_na, hi_na = (na_ci if na_ci and na_ci[0] > 0 else (n_alpha, n_alpha))
            best_l, worst_l = bands_N_per_g(controller, lo_na, limit_load_factor_g), bands_N_per_g(controller, hi_na,
                                                                                     limit_load_factor_g)
            best = next((k for k, (a, b) in enumerate(best_l, start=1) if ci[0] <= b and ci[1] >= a),
                        LEVEL_WORSE_THAN_3)
            worst = max(stick_force_per_g_level(ci[0], worst_l), stick_force_per_g_level(ci[1], worst_l))
            row["level_ci95"] = [best, worst]
            row["decided"] = best == worst
        tr = truth_by.get(round(float(r["h"]), 4))
        if tr:
            row["truth"] = tr
        rows.append(row)
    out = {"paragraph": "MIL-F-8785C 3.2.2.2.1, Table V", "controller": _canonical_controller(controller),
           "limit_load_factor_g": float(limit_load_factor_g), "limit_load_factor_source": limit_load_factor_source,
           "scatter": ("pooled over the cgs" if pooled else "each cg's own"),
           "n_alpha_mean_g_rad": na_mean if math.isfinite(na_mean) else None,
           "n_alpha_method": na.attrs.get("method"), "cg": rows,
           "level_worse_than_3": LEVEL_WORSE_THAN_3, "provenance": PROVENANCE_NOTE, "notes": notes}
    if math.isfinite(na_mean) and not (N_ALPHA_PLAUSIBLE_G_RAD[0] <= na_mean <= N_ALPHA_PLAUSIBLE_G_RAD[1]):
        # (review: radians mapped as degrees read n/α 487 g/rad, degrees as radians 0.148, and the maxima and
        # the forward cg limits they set moved without a word)
        notes.append(f"n/α reads {na_mean:.3g} g/rad, outside the {N_ALPHA_PLAUSIBLE_G_RAD[0]:g}-"
                     f"{N_ALPHA_PLAUSIBLE_G_RAD[1]:g} g/rad of any aeroplane's: check the incidence column's unit "
                     "(degrees read as radians, or radians as degrees); the maxima and the forward cg limits hang on it")
    if len(rows) >= 3 and len({round(r["h"], 4) for r in rows}) < 3:
        notes.append("fewer than three distinct cg positions: no line against the cg, no cg limits")
    elif len(rows) >= 3:
        h = np.array([r["h"] for r in rows])
        F = np.array([r["stick_force_per_g_N"] for r in rows])
        se = np.array([r["stick_force_per_g_se_N"] for r in rows])
        ln = weighted_line(h, F, se, nu)
        span = (float(h.min()), float(h.max()))
        zero = line_crossing(ln, 0.0, span)
        out["line"] = {"intercept_at_h_mean_N_per_g": ln["a"], "slope_N_per_g_per_cbar": ln["b"],
                       "h_mean": ln["hbar"], "var_intercept_N2_per_g2": ln["v11"],
                       "var_slope_N2_per_g2_per_cbar2": ln["v22"], "t_crit": ln["t"], "dof": ln["dof"],
                       "method": ln["method"], "zero": zero}
        out["line"]["lack_of_fit_p"] = ln["lack_of_fit_p"]
        if ln["lack_of_fit_p"] < 0.01:
            notes.append(f"the gradients scatter about the straight line in h more than their standard errors explain "
                         f"(lack-of-fit p = {ln['lack_of_fit_p']:.2g}): variation between flights, a cg in error or "
                         "non-linearity; the cg limits' intervals may be too narrow")
        lim = bands_N_per_g(controller, na_mean, limit_load_factor_g)
        limits = {}
        for k in (1, 2):
            lo, hi = lim[k - 1]
            limits[f"aft_level{k}"] = {"at_N_per_g": lo, **line_crossing(ln, lo, span)}
            if math.isfinite(hi):
                limits[f"forward_level{k}"] = {"at_N_per_g": hi, **line_crossing(ln, hi, span)}
        out["cg_limits"] = limits                  # at n_alpha_mean_g_rad
        if truth_by and len(truth_by) >= 2:
            th = np.array(sorted(truth_by))
            tF = np.array([truth_by[x]["stick_force_per_g_N"] for x in th])
            b, a = np.polyfit(th, tF, 1)
            out["truth_line_zero_h"] = float(-a / b) if b else None
            tna = [truth_by[x]["n_alpha_g_rad"] for x in th if truth_by[x].get("n_alpha_g_rad")]
            if b and tna and "cg_limits" in out:
                tlim = stick_force_per_g_limits(controller, float(np.mean(tna)), limit_load_factor_g)
                for k in (1, 2):
                    for key, target in ((f"aft_level{k}", tlim[k - 1][0]), (f"forward_level{k}", tlim[k - 1][1])):
                        if key in out["cg_limits"]:
                            out["cg_limits"][key]["truth_h"] = float((target - a) / b)
    return out
