"""The manoeuvre-point report: elevator angle and stick force per g, manoeuvre points and margins.

Figures (headless Agg): η and stick force against the load factor per cg with their straight
lines (the elevator and stick force per g), and the manoeuvre slope per C_L against h extrapolated
to zero (h_m, h_m') with the line's 95 % band, drawn by the static report's Fig 3.11/3.13 routine.
Every file is written atomically (:mod:`lab.io`).
"""
from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from lab.io import atomic_write_text, jsonable, record_outputs  # noqa: E402

from .static import _DEG, _RC, _cell, _cg_label, _save, _style, add_lbf_axis, draw_cg_line, plot_slope_vs_h  # noqa: E402

FIGURE_FILES = {"per_g": "per_g.png", "hm_fixed": "manoeuvre_point_fixed.png",
                "hm_free": "manoeuvre_point_free.png", "windup": "windup_turns.png",
                "force_gradient": "stick_force_per_g.png"}


def _f(x, fmt: str = ".4f") -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "—"
    return format(x, fmt) if math.isfinite(x) else "—"


def _what(manoeuvre: str) -> str:
    return {"turn": "steady turns", "windup": "wind-up turns"}.get(manoeuvre, "steady pull-ups")


def plot_per_g(points: pd.DataFrame, result, path, *, manoeuvre: str = "pullup") -> Path:
    """η [deg] (and stick force [N]) against the load factor n per cg, with the per-g lines."""
    panels = [("elevator_rad", _DEG, "elevator angle η [deg]", result.elevator_per_g, "deg/g")]
    if result.stick_force_per_g is not None and len(result.stick_force_per_g):
        panels.append(("stick_force_N", 1.0, "stick force F_η [N] (pull +)", result.stick_force_per_g, "N/g"))
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(8.5 * len(panels), 7.0))
        for k, (col, scale, ylab, fits, unit) in enumerate(panels):
            ax = fig.add_subplot(1, len(panels), k + 1)
            for i, (lab, g) in enumerate(points.groupby("series", sort=False)):
                color, marker = _style(i)
                x, y = g["nz"].to_numpy(float), g[col].to_numpy(float) * scale
                ok = np.isfinite(x) & np.isfinite(y)
                x, y = x[ok], y[ok]
                if not len(x):
                    continue
                fit = fits[fits["series"] == lab]
                h = float(g["cg_h"].mean())
                text = _cg_label(h, str(lab))
                if len(fit):
                    s, se = float(fit["slope"].iloc[0]) * scale, float(fit["se"].iloc[0]) * scale
                    xx = np.linspace(np.nanmin(x), np.nanmax(x), 20)
                    coef = np.polyfit(x, y, 1)
                    ax.plot(xx, np.polyval(coef, xx), color=color, lw=2.0)
                    text += f": {s:+.3g} ± {se:.2g} {unit}"
                ax.plot(x, y, ls="none", marker=marker, color=color, mec="k", mew=0.6, ms=9, label=text)
            ax.axhline(0.0, color="k", lw=0.8)
            ax.set_xlabel("load factor n [g]")
            ax.set_ylabel(ylab)
            if col == "stick_force_N":
                add_lbf_axis(ax, "[lbf]")
            ax.set_title(("Elevator angle" if col == "elevator_rad" else "Stick force") + f" in {_what(manoeuvre)}")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=11, framealpha=0.9)
        fig.tight_layout()
        return _save(fig, Path(path))


def plot_windup_turns(histories: Sequence[Mapping], path) -> Path:
    """The wind-up turns as flown, against time: load factor (measured, and the wind-up aimed at),
    calibrated airspeed, bank, elevator, stick force and height; one colour per cg, solid to the
    right, dashed to the left."""
    chans = [("nz", 1.0, "load factor n_z [g]"), ("V_cas_m_s", 1 / 0.514444, "V_cas [kt]"),
             ("phi_rad", _DEG, "bank φ [deg]"), ("elevator_rad", _DEG, "elevator η [deg]"),
             ("stick_force_N", 1.0, "stick force F_η [N]"), ("h_m", 1.0, "height [m]")]
    chans = [c for c in chans if any(c[0] in h for h in histories)]
    cgs = sorted({round(float(h["cg_h"]), 4) for h in histories})
    with matplotlib.rc_context(_RC):
        ncol = 2
        nrow = -(-len(chans) // ncol)
        fig = Figure(figsize=(15.0, 3.6 * nrow + 1.2))
        axes = [fig.add_subplot(nrow, ncol, i + 1) for i in range(len(chans))]
        for h in histories:
            i = cgs.index(round(float(h["cg_h"]), 4))
            color, _ = _style(i)
            ls = "-" if h.get("turn_direction") != "left" else "--"
            t = np.asarray(h["t_s"], float)
            for ax, (ch, sc, _) in zip(axes, chans):
                if ch not in h:
                    continue
                y = np.asarray(h[ch], float) * sc
                if ch == "phi_rad":
                    y = np.abs(y)                 # both ways on one axis: the bank's size
                ax.plot(t, y, color=color, ls=ls, lw=1.6,
                        label=f"h = {float(h['cg_h']):.3f}, {h.get('turn_direction', '')}")
                if ch == "nz" and "n_command" in h and i == 0 and h.get("turn_direction") != "left":
                    ax.plot(t, np.asarray(h["n_command"], float), color="k", ls=":", lw=1.4, label="wound up to")
        for ax, (_, _, lab) in zip(axes, chans):
            ax.set_ylabel(lab if lab != "bank φ [deg]" else "bank |φ| [deg]")
            ax.set_xlabel("time t [s]")
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize=10, framealpha=0.9, ncol=2)
        fig.suptitle("Wind-up turns as flown (solid: right, dashed: left)", fontsize=15)
        fig.tight_layout()
        return _save(fig, Path(path))


_LEVEL_FILL = {1: "#d8f0d2", 2: "#fbefc6", 3: "#f8d7d0"}
#: A cg limit the stick-force line reaches only further than this many tested cg spans beyond the
#: tested cgs is not given as a cg (the straight line is not known to hold so far).
MAX_LIMIT_EXTRAPOLATION_SPANS = 1.5


def plot_stick_force_per_g(rating: Mapping, path) -> Path:
    """Stick force per g [N/g] against the cg, with its 95 % intervals, the straight line through
    them (and its 95 % band), the Table V levels as bands (Level 1 green, 2 amber, 3 red, at the
    mean n/α), the cg limits where the line meets the Level 1 bounds, and the line's zero (h_m')."""
    rows = rating["cg"]
    h = np.array([r["h"] for r in rows])
    F = np.array([r["stick_force_per_g_N"] for r in rows])
    ci = np.array([[r["stick_force_per_g_ci95_N"][0] if r["stick_force_per_g_ci95_N"][0] is not None else f,
                    r["stick_force_per_g_ci95_N"][1] if r["stick_force_per_g_ci95_N"][1] is not None else f]
                   for r, f in zip(rows, F)])
    line = rating.get("line") or {}
    lims = rating.get("cg_limits") or {}
    xs = [*h]
    shown = {k: lims[k] for k in ("aft_level1", "forward_level1") if (lims.get(k) or {}).get("h") is not None
             and (lims[k].get("extrapolation_cg_spans") or 0.0) <= MAX_LIMIT_EXTRAPOLATION_SPANS}
    xs += [c["h"] for c in shown.values()]
    z = (line.get("zero") or {}).get("h")
    if z is not None and abs(z - h.mean()) < 3 * max(np.ptp(h), 0.05):
        xs.append(z)
    lo_x, hi_x = min(xs), max(xs)
    pad = 0.08 * (hi_x - lo_x + 1e-3)
    hh = np.linspace(lo_x - pad, hi_x + pad, 200)
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(12.0, 8.5))
        ax = fig.add_subplot(1, 1, 1)
        na = rating.get("n_alpha_mean_g_rad")
        from lab.static.force_gradient import bands_N_per_g

        bands = bands_N_per_g(rating["controller"], na, rating["limit_load_factor_g"])
        y_top = max(float(np.nanmax(ci)) * 1.25, bands[0][1] * 1.1 if math.isfinite(bands[0][1]) else 0.0)
        # drawn from the outside in: Level 3, then 2, then 1 over them
        for lv in (3, 2, 1):
            lo, hi = bands[lv - 1]
            ax.axhspan(lo, min(hi, y_top), color=_LEVEL_FILL[lv], zorder=0,
                       label=(f"Level {lv}: {lo:.0f}-{hi:.0f} N/g" if math.isfinite(hi) else
                              f"Level {lv}: from {lo:.0f} N/g (maximum not rated)")
                       + (f" (Level{'s 1-2' if lv == 3 else ' 1'} inside it)" if lv > 1 else ""))
        draw_cg_line(ax, line, hh, h, F, ci, unit="N/g", fmt=".0f")
        for k, ls, text in (("aft_level1", "--", "aft limit (Level 1 minimum)"),
                            ("forward_level1", ":", "forward limit (Level 1 maximum)")):
            c = shown.get(k) or {}
            if c.get("h") is not None:
                ax.axvline(c["h"], color="#333333", ls=ls, lw=1.5, label=f"{text}: h = {c['h']:.3f}")
        a1 = shown.get("aft_level1") or {}
        if a1.get("ci95") and None not in a1["ci95"]:
            lo_c, hi_c = a1["ci95"]
            ax.plot([lo_c, hi_c], [a1["at_N_per_g"]] * 2, color="#333333", lw=4, solid_capstyle="butt",
                    label=f"aft limit's 95 % interval: {lo_c:.3f}-{hi_c:.3f}")
        if z is not None and lo_x - pad <= z <= hi_x + pad:
            ax.plot([z], [0.0], marker="*", color="k", ms=16, ls="none", label=f"the line's zero: h = {z:.3f}")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlim(lo_x - pad, hi_x + pad)
        ax.set_ylim(min(0.0, float(np.nanmin(ci)) * 1.1) - 0.03 * y_top, y_top)
        ax.set_xlabel("cg position h [fraction of c̄]")
        ax.set_ylabel("stick force per g F_s/n [N/g] (pull +)")
        add_lbf_axis(ax, "[lbf/g] (Table V's unit)")
        ctl = {"wheel": "wheel", "centerstick": "centre stick"}.get(rating["controller"], rating["controller"])
        ax.set_title(f"Stick force per g against cg: MIL-F-8785C 3.2.2.2.1, {ctl}, n_L = "
                     f"{rating['limit_load_factor_g']:g} g" + (f", n/α = {na:.1f} g/rad" if na else ""))
        # the legend under the chart in three columns (review: beside it, it took 40 % of the width)
        n_entries = len(ax.get_legend_handles_labels()[0])
        fig.legend(*ax.get_legend_handles_labels(), fontsize=10, framealpha=0.95, loc="lower center", ncol=3)
        fig.tight_layout(rect=(0, 0.031 * math.ceil(n_entries / 3) + 0.01, 1, 1))
        return _save(fig, Path(path))


def _level_range_text(r: Mapping) -> str:
    from lab.modes.flying_qualities import level_text

    if "level" not in r:
        return "not rated"
    lv = r.get("level_ci95")
    text = level_text(r["level"])
    if lv and lv[0] != lv[1]:
        text += f" (interval spans {level_text(lv[0])} to {level_text(lv[1])})"
    return text


def _force_gradient_rows(rating: Mapping | None) -> list[str]:
    """The report's section on the stick force per g against Table V."""
    if not rating:
        return []
    ctl = {"wheel": "wheel", "centerstick": "centre stick"}.get(rating["controller"], rating["controller"])
    src = rating.get("limit_load_factor_source")
    L = ["", "## Stick force per g against MIL-F-8785C", "",
         f"MIL-F-8785C 3.2.2.2.1 (Table V) bounds the stick force per g at constant speed for a {ctl}: a maximum "
         "(too heavy to manoeuvre), which falls as 1/(n/α) between a floor set by the limit load factor n_L and a "
         "fixed cap, and a minimum (too light: the pilot can overstress the aircraft), set by n_L alone; here n_L = "
         f"{rating['limit_load_factor_g']:g} g" + (f" ({src})" if src else "") + ". n/α is measured from the same "
         "points (the load factor per radian of angle of attack at constant speed, the specification's definition; "
         f"{rating.get('n_alpha_method') or 'least squares'}). The gradient is the straight line through the points "
         "over the load factors flown: the specification's is the local one, and up to n_L; a force that curves "
         "with n, or beyond the n flown, is not assessed (nor the paragraph's linearity requirement).",
         "", f"**Caution.** {rating['provenance']}.", "",
         "| cg h [c̄] | F_s/n [N/g] | 95 % interval [N/g] | n/α [g/rad] | Level 1 band [N/g] ([lb/g]) | level |"
         + (" truth F_s/n [N/g] | truth n/α [g/rad] |" if any("truth" in r for r in rating["cg"]) else ""),
         "| --- | --- | --- | --- | --- | --- |" + (" --- | --- |" if any("truth" in r for r in rating["cg"]) else "")]
    from lab.modes.flying_qualities import LBF_N

    for r in rating["cg"]:
        lo, hi = r["stick_force_per_g_ci95_N"]
        na = (f"{_f(r['n_alpha_g_rad'], '.2f')} ± {_f(r['n_alpha_se_g_rad'], '.2f')}"
              if r.get("n_alpha_se_g_rad") is not None else _f(r.get("n_alpha_g_rad"), ".2f"))
        band = r.get("limits_N_per_g", {}).get("level1")
        if band and band[1] is not None:
            band_text = (f"{_f(band[0], '.0f')} – {_f(band[1], '.0f')} ({_f(band[0] / LBF_N, '.1f')} – "
                         f"{_f(band[1] / LBF_N, '.1f')})")
        elif band:
            band_text = f"from {_f(band[0], '.0f')} ({_f(band[0] / LBF_N, '.1f')}); maximum not rated"
        else:
            band_text = "—"
        row = (f"| {_f(r['h'])} | {_f(r['stick_force_per_g_N'], '.1f')} ± {_f(r['stick_force_per_g_se_N'], '.1f')} "
               f"| {_f(lo, '.1f')} – {_f(hi, '.1f')} | {na} | {band_text} | {_level_range_text(r)} |")
        if any("truth" in x for x in rating["cg"]):
            t = r.get("truth") or {}
            row += f" {_f(t.get('stick_force_per_g_N'), '.1f')} | {_f(t.get('n_alpha_g_rad'), '.2f')} |"
        L.append(row)
    dofs = sorted({r.get("stick_force_per_g_dof") for r in rating["cg"]} - {None})
    L += ["", "(± one standard error. F_s/n's standard error here has the residual scatter "
          + ("pooled over the cgs" if rating.get("scatter") == "pooled over the cgs" else "of each cg")
          + (f" ({dofs[0]} degrees of freedom)" if len(dofs) == 1 else "")
          + ", as the cg line and its limits use it; the per-cg table above gives each cg's own. n/α's has each "
          "cg's own scatter, its interval Student's t on the points less two. The level is the estimate's; where "
          "the interval spans more than one level, both are said: the test does not decide it.)"]
    lims = rating.get("cg_limits") or {}
    line = rating.get("line") or {}
    parts = []

    def where(c):
        lo, hi = c.get("ci95") or [None, None]
        ci = f" (95 % CI {_f(lo, '.3f')} – {_f(hi, '.3f')})" if lo is not None and hi is not None else \
            " (95 % interval unbounded: the gradient does not vary enough with the cg)"
        ext = (f", extrapolated {_f(c['extrapolation_cg_spans'], '.1f')} cg spans beyond the tested cgs"
               if c.get("extrapolated") and (c.get("extrapolation_cg_spans") or 0) >= 0.05 else "")
        return f"h = {_f(c['h'], '.3f')}{ci}{ext}"

    for key, what in (("aft_level1", "falls to the Level 1 minimum"), ("aft_level2", "falls to the Level 2 minimum"),
                      ("forward_level1", "rises to the Level 1 maximum"),
                      ("forward_level2", "rises to the Level 2 maximum")):
        c = lims.get(key)
        if c and c.get("h") is not None:
            if (c.get("extrapolation_cg_spans") or 0.0) > MAX_LIMIT_EXTRAPOLATION_SPANS:
                parts.append(f"- the stick force per g {what} ({_f(c['at_N_per_g'], '.0f')} N/g) only more than "
                             f"{MAX_LIMIT_EXTRAPOLATION_SPANS:g} cg spans beyond the tested cgs (the line would put it "
                             f"at h = {_f(c['h'], '.2f')}): not within the cg range this test speaks for")
            else:
                parts.append(f"- the stick force per g {what} ({_f(c['at_N_per_g'], '.0f')} N/g) at {where(c)}"
                             + (f"; truth h = {_f(c['truth_h'], '.3f')}" if c.get("truth_h") is not None else ""))
    z = line.get("zero")
    if z and z.get("h") is not None:
        parts.append(f"- it vanishes at {where(z)}: the controls-free manoeuvre point h_m' in newtons at the speed and "
                     "weight flown (the reduction's h_m' above normalises each point by its own dynamic pressure)"
                     + (f"; the truth's line vanishes at h = {_f(rating['truth_line_zero_h'], '.3f')}"
                        if rating.get("truth_line_zero_h") is not None else ""))
    if parts:
        L += ["", "Along the cg (the weighted straight line through the gradients, Fieller 95 % intervals"
              + (f", at the mean n/α {_f(rating.get('n_alpha_mean_g_rad'), '.2f')} g/rad" if lims else "")
              + "):", "", *parts]
    if any("truth" in r for r in rating["cg"]):
        k = [r["truth"].get("accelerometer_g_per_g") for r in rating["cg"] if r.get("truth")]
        k = [x for x in k if x]
        L += ["", "Truth: the design hinge moment on the linearised manoeuvre (as h_m' above) at the trim's dynamic "
                  "pressure, and n/α from the linearisation's angle of attack per g; both converted from the "
                  "manoeuvre's load factor n to the accelerometer's n_z, which the test measures, by the steady "
                  "solution's d n_z/d n (n cos α in a pull-up"
              + (f": {min(k):.3f}-{max(k):.3f} here" if k else "") + ")."]
    L += ["", "Where the limits apply: F_s/n is nearly independent of speed at one weight and altitude (∝ (W/S)(h_m' − "
              "h)), but h_m' moves forward with altitude (the pitch damping term falls with the density) and the "
              "gradient grows with the weight, so the cg limits hold for the weight and altitude flown; the critical "
              "condition (high, light, aft) is found by flying it. Turns load the pitch damping more per g than "
              "pull-ups: their F_s/n is higher, so a maximum met in pull-ups may not be met in turns, and a "
              "minimum met in turns may not be in pull-ups (`--manoeuvre windup` flies the constant-speed wind-up "
              "turn commonly used for this test)."]
    for n in rating.get("notes") or []:
        L += ["", n]
    return L


def _truth_rows(result, truth: Mapping | None) -> list[str]:
    rows = []
    if not truth:
        return rows
    for which, key, name, r in (("fixed", "h_m", "h_m", result.fixed), ("free", "h_m_free", "h_m'", result.free)):
        v = truth.get(key)
        if v is None or r is None:
            continue
        rows.append(f"| {name} | {_f(r.h_n)} | {_f(v)} | {_f(r.h_n - v, '+.4f')} | "
                    f"{'yes' if r.ci95[0] <= v <= r.ci95[1] else 'no'} |")
    return rows


#: How each test condition reads in the report (label with its unit).
_CONDITION_LABELS = {
    "aircraft": "aircraft", "altitude_ft": "altitude [ft]", "altitude_m": "altitude [m]", "speed_kcas": "speed [KCAS]",
    "cg_h": "cg positions h [c̄]", "load_factors_g": "load factors n [g]", "weight_kg": "mass [kg]",
    "manoeuvre": "manoeuvre", "manoeuvre_kind": None, "power_effects": "power effects", "noise": "instrumentation noise",
    "turbulence": "turbulence", "points_averaged_s": "each point averaged over [s]", "seed": "seed",
    "h_reference": "h measured from", "windup_rate_g_s": "wind-up rate [g/s]", "data": "data file",
    "geometry": "geometry", "column_map": "column map",
}


def _condition_value(v) -> str:
    if v is None:
        return "as loaded (the aircraft's default)"
    if isinstance(v, bool):
        return "on" if v else "off"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_condition_value(x) for x in v)
    if isinstance(v, Mapping):
        return "; ".join(f"{k} {_condition_value(x)}" for k, x in v.items())
    return str(v)


def _condition_rows(conditions: Mapping) -> list[tuple[str, str]]:
    """The test conditions as words and units (review: the table had read as raw Python, 'cg_h |
    [0.2, 0.27, 0.34]', 'power_effects | False')."""
    rows = []
    for k, v in conditions.items():
        label = _CONDITION_LABELS.get(k, k.replace("_", " "))
        if label is None:
            continue
        if k == "weight_kg" and v is None:
            v = "as loaded (the aircraft's default)"
        rows.append((label, _cell(_condition_value(v))))
    return rows


def _conclusions(d: Mapping) -> list[str]:
    """One plain paragraph: the manoeuvre points and the margins at the tested cgs."""
    parts = []
    for key, name in (("manoeuvre_point_fixed", "controls-fixed manoeuvre point h_m"),
                      ("manoeuvre_point_free", "controls-free manoeuvre point h_m'")):
        p = d.get(key)
        if p and p.get("h") is not None:
            lo, hi = p.get("ci95") or [None, None]
            ci = f" (95 % CI {_f(lo)} – {_f(hi)})" if lo is not None and hi is not None else ""
            parts.append(f"the {name} is at {_f(p['h'])} c̄{ci}")
    if not parts:
        return []
    margins = [c.get("manoeuvre_margin_fixed") for c in d.get("cg", []) if c.get("manoeuvre_margin_fixed") is not None]
    hs = [c["h"] for c in d.get("cg", []) if c.get("manoeuvre_margin_fixed") is not None]
    joined = "; ".join(parts)
    text = "**Conclusions.** " + joined[0].upper() + joined[1:] + "."
    if margins:
        text += (f" At the tested cg positions {', '.join(_f(h, '.3f') for h in hs)} the controls-fixed manoeuvre "
                 f"margin H_m is {', '.join(_f(m, '+.3f') for m in margins)} c̄: "
                 + ("positive at every tested cg (stable in manoeuvres: more pull per g is needed as n grows)."
                    if all(m > 0 for m in margins) else
                    "not positive at every tested cg: at those the aircraft needs no added pull per g (unstable in "
                    "manoeuvres)."))
    return [text, ""]


def manoeuvre_markdown(result, points: pd.DataFrame, *, title: str, conditions: Mapping,
                       truth: Mapping | None = None, failures: Sequence | None = None,
                       notes: Sequence[str] = (), figure_files: Mapping | None = None,
                       force_gradient: Mapping | None = None) -> str:
    d = result.to_dict()
    kind = conditions.get("manoeuvre_kind")
    turn = kind in ("turn", "windup")
    if turn:
        from lab.static.manoeuvre import turn_damping_factor

        k = turn_damping_factor(points["nz"].to_numpy(float)) if "nz" in points.columns else math.nan
    opening = {"turn": "Level steady turns (each n > 1 to the right and to the left)",
               "windup": ("Wind-up turns (per cg one continuous turn to the right and one to the left, the load factor "
                          "wound up steadily at constant speed with the throttle fixed, the nose let down to hold the "
                          "speed; each window of the record a point, its slopes by instrumental variables with the "
                          "time since the wind-up began as the instrument, so that the gusts' load factor in each "
                          "window does not flatten them)")}.get(kind, "Steady symmetric pull-ups")
    L = [f"# {title}", "",
         opening
         + " at one speed and several load factors, at several cg positions "
         "(Cook, *Flight Dynamics Principles*, Chapter 8: the static balance of §3.3, eqs 3.20 and 3.31, with "
         "the pitch-damping term added; derivation in the lab's docs/manoeuvre.md). The elevator angle per g, normalised "
         "by C_W, falls linearly with the cg and vanishes at the controls-fixed manoeuvre point "
         + ("(in turns, whose pitch rate (g/V)(n − 1/n) adds more damping per g than a pull-up's: "
            f"h_m = h_n − k M_q/μ_1, k = {_f(k, '.2f')} over the load factors flown)" if turn else "h_m = h_n − M_q/μ_1") +
         "; the stick force per g vanishes at the controls-free one, h_m'. The reduction is "
         "the static one along the manoeuvre: per cg, η and C_H against C_L = 2nW/(ρV²S) (C_L moving with n), "
         "the slopes against h, their zero with a Fieller 95 % interval. Margins: H_m = h_m − h, H_m' = h_m' − h.",
         ""]
    L += _conclusions(d)
    L += ["## Test conditions", "", "| item | value |", "| --- | --- |"]
    L += [f"| {k} | {v} |" for k, v in _condition_rows(conditions)]
    L += ["", "## Manoeuvre points", "", "| quantity | estimate | 95 % interval | standard error |",
          "| --- | --- | --- | --- |"]
    for key, name in (("manoeuvre_point_fixed", "controls-fixed manoeuvre point h_m [c̄]"),
                      ("manoeuvre_point_free", "controls-free manoeuvre point h_m' [c̄]")):
        p = d.get(key)
        if p:
            lo, hi = p["ci95"]
            L.append(f"| {name} | {_f(p['h'])} | {_f(lo)} – {_f(hi)} | {_f(p['se'])} |")
        else:
            L.append(f"| {name} | not reduced | | |")
    L += ["", "## Per cg", "",
          "| cg h [c̄] | points | elevator per g [deg/g] | stick force per g [N/g] | H_m [c̄] | H_m 95 % CI [c̄] | "
          "H_m' [c̄] | H_m' 95 % CI [c̄] |",
          "| --- | --- | --- | --- | --- | --- | --- | --- |"]

    def margin_ci(key, h):
        p = d.get(key) or {}
        lo, hi = (p.get("ci95") or [None, None])
        return "—" if lo is None or hi is None else f"{_f(lo - h)} – {_f(hi - h)}"

    for c in d["cg"]:
        e = (f"{_f(c['elevator_per_g_rad'] * _DEG, '+.3f')} ± {_f(c['elevator_per_g_se_rad'] * _DEG, '.3f')}"
             if c["elevator_per_g_rad"] is not None else "—")
        f = (f"{_f(c['stick_force_per_g_N'], '+.1f')} ± {_f(c['stick_force_per_g_se_N'], '.1f')}"
             if c["stick_force_per_g_N"] is not None else "—")
        hm = (f"{_f(c['manoeuvre_margin_fixed'])} ± {_f(c['manoeuvre_margin_fixed_se'])}"
              if c["manoeuvre_margin_fixed"] is not None else "—")
        hmf = (f"{_f(c['manoeuvre_margin_free'])} ± {_f(c['manoeuvre_margin_free_se'])}"
               if c["manoeuvre_margin_free"] is not None else "—")
        L.append(f"| {_f(c['h'])} | {c['points']} | {e} | {f} | {hm} | {margin_ci('manoeuvre_point_fixed', c['h'])} "
                 f"| {hmf} | {margin_ci('manoeuvre_point_free', c['h'])} |")
    L += ["", "(± one standard error; the margins' standard error and interval are the manoeuvre point's, h taken "
              "as exact.)"]
    rows = _truth_rows(result, truth)
    if rows:
        L += ["", "## Truth", "", "| quantity | flight test | truth | test − truth | truth inside the 95 % interval |",
              "| --- | --- | --- | --- | --- |", *rows, ""]
        if truth.get("source"):
            L.append(f"h_m truth: {truth['source']}.")
        if truth.get("source_free"):
            L.append(f"h_m' truth: {truth['source_free']}.")
        if truth.get("range_note"):
            L += ["", truth["range_note"]]
        if truth.get("explanation"):
            L += ["", truth["explanation"]]
    L += _force_gradient_rows(force_gradient)
    files = figure_files or {}
    if files:
        L += ["", "## Figures", ""]
        for key, cap in (("windup", "The wind-up turns as flown: load factor, speed, bank, elevator, stick force, height"),
                         ("per_g", "Elevator angle and stick force against n per cg"),
                         ("hm_fixed", "Manoeuvre slope against h, controls fixed: h_m"),
                         ("hm_free", "Stick-force slope against h, controls free: h_m'"),
                         ("force_gradient", "Stick force per g against cg, with the MIL-F-8785C levels and cg limits")):
            if key in files:
                L += [f"![{cap}]({files[key]})", ""]
    if d["warnings"]:
        L += ["", "## Warnings", ""] + [f"- {w}" for w in d["warnings"]]
    if failures:
        L += ["", "## Failed points", ""] + [
            f"- cg {_f(x.get('cg_h'))}, n {x.get('load_factor')}"
            + (f" ({x['turn_direction']} turn)" if x.get("turn_direction") else "") + f": {x.get('error')}"
            for x in failures]
    if notes:
        L += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    return "\n".join(L) + "\n"


def _plural(kind: str) -> str:
    return {"turn": "turns", "windup": "wind-up turns"}.get(kind, "pull-ups")


def write_manoeuvre_report(result, points: pd.DataFrame, out_dir, *, title: str, conditions: Mapping,
                           truth: Mapping | None = None, failures: Sequence | None = None,
                           notes: Sequence[str] = (), histories: Sequence[Mapping] | None = None,
                           force_gradient: Mapping | None = None) -> dict:
    """Write README.md, results.json, points.csv and the figures into ``out_dir``; the paths.

    ``conditions["manoeuvre_kind"]`` (``"pullup"`` or ``"turn"``) names the manoeuvre in the text
    and figures (pull-ups when absent)."""
    out = Path(out_dir)
    kind = conditions.get("manoeuvre_kind", "pullup")
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    if histories:
        plot_windup_turns(histories, out / FIGURE_FILES["windup"])
        files["windup"] = FIGURE_FILES["windup"]
    if len(points) and result.elevator_per_g is not None and len(result.elevator_per_g):
        plot_per_g(points, result, out / FIGURE_FILES["per_g"], manoeuvre=kind)
        files["per_g"] = FIGURE_FILES["per_g"]
    tr = {"linearisation": {"h_n": (truth or {}).get("h_m"), "h_n_free": (truth or {}).get("h_m_free")}} if truth else None
    if result.fixed is not None:
        plot_slope_vs_h(result.fixed, out / FIGURE_FILES["hm_fixed"], which="fixed", truth=tr, name="h_m",
                        ylabel=f"manoeuvre slope dη/dC_L along the {_plural(kind)} [deg per unit C_L]",
                        title="Manoeuvre slope dη/dC_L against cg, controls fixed: manoeuvre point h_m")
        files["hm_fixed"] = FIGURE_FILES["hm_fixed"]
    if result.free is not None:
        plot_slope_vs_h(result.free, out / FIGURE_FILES["hm_free"], which="free", truth=tr, name="h_m'",
                        ylabel=f"manoeuvre slope dC_H/dC_L along the {_plural(kind)} [-]",
                        title="Manoeuvre slope dC_H/dC_L against cg, controls free: manoeuvre point h_m'")
        files["hm_free"] = FIGURE_FILES["hm_free"]
    if force_gradient and len(force_gradient.get("cg", [])) >= 2:
        plot_stick_force_per_g(force_gradient, out / FIGURE_FILES["force_gradient"])
        files["force_gradient"] = FIGURE_FILES["force_gradient"]
    points_path = out / "points.csv"
    # the altitude under its own name: in this report h_m is the manoeuvre point (review)
    atomic_write_text(points_path, points.rename(columns={"h_m": "altitude_m", "h_m_std": "altitude_m_std"})
                      .to_csv(index=False))
    doc = {"title": title, **result.to_dict(), "truth": truth, "conditions": dict(conditions),
           "failures": list(failures or []), "notes": list(notes), "stick_force_per_g_rating": force_gradient,
           "figures": list(files.values())}
    results_path = out / "results.json"
    atomic_write_text(results_path, json.dumps(jsonable(doc), indent=2, allow_nan=False, ensure_ascii=False) + "\n")
    report_path = out / "README.md"
    atomic_write_text(report_path, manoeuvre_markdown(result, points, title=title, conditions=conditions, truth=truth,
                                                      failures=failures, notes=notes, figure_files=files,
                                                      force_gradient=force_gradient))
    written = {"report": str(report_path), "results": str(results_path), "points": str(points_path),
               "figures": [str(out / f) for f in files.values()]}
    record_outputs(out, written, writer="manoeuvre")
    return written


def plot_manoeuvre_points_vs_k(combo: Mapping, path, *, truth: Mapping | None = None) -> Path:
    """The two manoeuvre points against k = (V/g) dq/dn, with their ± 1.96 se bars, the straight
    line through them extrapolated to k = 0, where it meets h_n (its 95 % interval drawn), and
    the truth's line: h_m = h_n − k M_q/μ_1, one panel controls fixed, one free."""
    panels = [(w, n) for w, n in (("fixed", "controls fixed: h_m, h_n"), ("free", "controls free: h_m', h_n'"))
              if combo.get(w)]
    kp, kt = float(combo["k_pullup"]), float(combo["k_turn"])
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(7.5 * len(panels), 6.5))
        for i, (which, name) in enumerate(panels):
            c = combo[which]
            ax = fig.add_subplot(1, len(panels), i + 1)
            kk = np.linspace(0.0, max(kp, kt) * 1.1, 50)
            ax.plot(kk, c["h_n"] + c["damping_term"] * kk, color="C0", lw=2.0,
                    label=f"test: h = {c['h_n']:.4f} + {c['damping_term']:.4f} k")
            for k, key, lab, mk, col in ((kp, "h_m_pullup", "pull-ups", "o", "C1"), (kt, "h_m_turn", "turns", "s", "C2")):
                se = c.get(f"{key}_se")
                ax.errorbar([k], [c[key]], yerr=None if se is None else [1.96 * se], fmt=mk, ms=10, mec="k", color=col,
                            ecolor=col, capsize=5, lw=2, label=f"{lab}: {c[key]:.4f} (± 1.96 se)")
            lo, hi = c["ci95"]
            ax.errorbar([0.0], [c["h_n"]], yerr=[[max(c["h_n"] - lo, 0.0)], [max(hi - c["h_n"], 0.0)]], fmt="D",
                        ms=10, color="gold",
                        mec="k", ecolor="k", capsize=6, lw=2, label=f"h_n at k = 0: {c['h_n']:.4f} ({lo:.4f}-{hi:.4f})")
            t = (truth or {}).get(which)
            if t and t.get("h_n") is not None:
                ax.plot(kk, t["h_n"] + t["damping_term"] * kk, color="0.3", ls="--", lw=1.5,
                        label=f"truth: h = {t['h_n']:.4f} + {t['damping_term']:.4f} k")
            ax.set_xlabel("k = (V/g) dq/dn  (pitch rate per g over a pull-up's)")
            ax.set_ylabel("manoeuvre point [fraction of c̄]")
            ax.set_title(f"Manoeuvre points against k, {name}")
            ax.set_xlim(-0.08, max(kp, kt) * 1.1)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=11, framealpha=0.9, loc="upper left")
        fig.tight_layout()
        return _save(fig, Path(path))


def write_combined_report(combo: Mapping, out_dir, *, title: str, conditions: Mapping, truth: Mapping | None,
                          sub_reports: Mapping[str, str], notes: Sequence[str] = ()) -> dict:
    """README.md and results.json of a pull-ups-and-turns test: the neutral points and the damping
    term from the two manoeuvre points (:func:`lab.static.manoeuvre.neutral_point_from_manoeuvres`),
    with links to the two tests' own reports. Written atomically."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    L = [f"# {title}", "",
         "Pull-ups and level turns at the same cg positions, speed, weight and altitude. Each gives a manoeuvre "
         "point h_m = h_n − k M_q/μ_1, k = (V/g) dq/dn its pitch rate per g over a pull-up's (1 for the pull-ups, "
         "about 1.5 for turns over 1-2 g), so the two together separate the static term from the damping one:",
         "", "    h_n = (k_t h_m,p − k_p h_m,t)/(k_t − k_p),   −M_q/μ_1 = (h_m,t − h_m,p)/(k_t − k_p)", "",
         f"k_pullup = {_f(combo['k_pullup'], '.3f')}, k_turn = {_f(combo['k_turn'], '.3f')} "
         f"({conditions.get('k_source', '')}).", "",
         "| test | pull-ups' manoeuvre point | turns' manoeuvre point | neutral point (95 % CI) | −M_q/μ_1 (95 % CI) "
         "| truth neutral point | truth −M_q/μ_1 |",
         "| --- | --- | --- | --- | --- | --- | --- |"]
    for which, name in (("fixed", "controls fixed: h_m, h_n"), ("free", "controls free: h_m', h_n'")):
        c = combo.get(which)
        if not c:
            L.append(f"| {name} | not reduced (both tables need it: the free test needs a stick force in each) | "
                     "| | | | |")
            continue
        t = (truth or {}).get(which) or {}
        lo, hi = c["ci95"]
        dlo, dhi = c["damping_term_ci95"]
        L.append(f"| {name} | {_f(c['h_m_pullup'])} | {_f(c['h_m_turn'])} | {_f(c['h_n'])} ({_f(lo)} – {_f(hi)}) | "
                 f"{_f(c['damping_term'])} ({_f(dlo)} – {_f(dhi)}) | {_f(t.get('h_n'))} | {_f(t.get('damping_term'))} |")
    L += ["", "Intervals: ± 1.96 delta-method standard errors, the two tests independent (the manoeuvre points' own "
          "Fieller intervals, in the two reports, are not symmetric; these are approximate)."]
    if truth and truth.get("source"):
        L += ["", f"Truth: {truth['source']}."]
    plot_manoeuvre_points_vs_k(combo, out / "manoeuvre_points_vs_k.png", truth=truth)
    L += ["", "![Manoeuvre points against k, extrapolated to the neutral point](manoeuvre_points_vs_k.png)"]
    L += ["", "## Test conditions", "", "| item | value |", "| --- | --- |"]
    L += [f"| {k} | {v} |" for k, v in conditions.items()]
    L += ["", "## The two tests", ""] + [f"- [{name}]({path})" for name, path in sub_reports.items()]
    if notes:
        L += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    report = out / "README.md"
    atomic_write_text(report, "\n".join(L) + "\n")
    results = out / "results.json"
    atomic_write_text(results, json.dumps(jsonable({"title": title, "combined": dict(combo), "truth": truth,
                                                    "conditions": dict(conditions), "reports": dict(sub_reports),
                                                    "notes": list(notes)}),
                                          indent=2, allow_nan=False, ensure_ascii=False) + "\n")
    written = {"report": str(report), "results": str(results), "figures": [str(out / "manoeuvre_points_vs_k.png")]}
    record_outputs(out, written, writer="manoeuvre-combined")
    return written
