"""The static-stability report: neutral points, margins and Cook's Figs 3.10-3.13 from a reduction.

Draws a :class:`lab.static.reduction.StaticResult` and the point table it was reduced from (it flies
nothing and fits nothing new: every line, band and interval comes from the result). The figures are
those of M. V. Cook, *Flight Dynamics Principles*, §3.3 (Examples 3.2 and 3.3):

* Fig 3.10, elevator angle to trim η against C_L per cg, points and fitted lines;
* Fig 3.11, dη/dC_L against h, the straight line extrapolated to zero at the controls-fixed
  neutral point h_n, with its 95 % confidence band and the Fieller interval of h_n;
* Fig 3.12, hinge-moment coefficient C_H (and the stick force) against C_L per cg;
* Fig 3.13, dC_H/dC_L against h extrapolated to the controls-free neutral point h_n'.

Signs as the lab's (``flight-test-theory.md`` §1): η positive trailing edge down, stick force
positive pull, C_H positive tending the trailing edge down. Headless (matplotlib Agg); every file
is written atomically (:mod:`lab.io`).
"""
from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import FlightLabError
from ..io import atomic_path, atomic_write_text, record_outputs
from ..io import jsonable as _jsonable
from ..static.points import StaticGeometry, dynamic_pressure_Pa, prepare_points
from ..static.reduction import StaticResult, hinge_moment_coefficient, lift_coefficient
from ..units import N_TO_LBF as LBF_PER_N

__all__ = [
    "FIGURE_FILES",
    "plot_elevator_to_trim",
    "plot_hinge_moment_to_trim",
    "plot_slope_vs_h",
    "static_markdown",
    "write_static_report",
]

_DEG = 180.0 / math.pi
_DPI = 110

#: File name of each figure (Cook's figure numbers).
FIGURE_FILES: dict[str, str] = {
    "eta_vs_CL": "fig_3_10_eta_vs_CL.png",
    "slope_vs_h": "fig_3_11_slope_vs_h.png",
    "CH_vs_CL": "fig_3_12_CH_vs_CL.png",
    "CH_slope_vs_h": "fig_3_13_CH_slope_vs_h.png",
    "speed_stability": "stick_force_vs_speed.png",
}

# big, readable-at-a-glance fonts (applied per figure, the global rcParams are left alone)
_RC = {"font.size": 13, "axes.titlesize": 14, "axes.labelsize": 14, "xtick.labelsize": 12,
       "ytick.labelsize": 12, "legend.fontsize": 11.5, "lines.linewidth": 2.0, "lines.markersize": 8,
       "axes.grid": True, "grid.alpha": 0.35, "axes.axisbelow": True}
_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
           "#7f7f7f", "#bcbd22")
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h")
_NP_TEXT = {"fixed": "h_n", "free": "h_n'"}
_TRUTH_KEY = {"fixed": "h_n", "free": "h_n_free"}
_TRUTH_STYLE = (("--", "#555555"), (":", "#8c564b"), ("-.", "#9467bd"))


# ------------------------------------------------------------------------------------------------
# small formatting helpers

def _f(x, fmt: str = ".4f") -> str:
    """A number for the report ("—" for None or NaN)."""
    if x is None:
        return "—"
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(x):
        return "—" if math.isnan(x) else ("+∞" if x > 0 else "−∞")
    return format(x, fmt)


def _signed(x, fmt: str = "+.4f") -> str:
    return _f(x, fmt)


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _value_text(v) -> str:
    """A condition's value as table text."""
    if isinstance(v, bool) or v is None:
        return {True: "yes", False: "no", None: "—"}[v]
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return _f(v, ".5g")
    if isinstance(v, Mapping):
        return ", ".join(f"{k} = {_value_text(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple, np.ndarray)):
        return ", ".join(_value_text(x) for x in v)
    return str(v)


def _cg_label(h: float, series: str) -> str:
    """Legend text of one cg: ``h = 0.200`` (with the series label when it says more)."""
    text = f"h = {h:.3f}"
    if series and not series.replace(" ", "").startswith("h="):
        text += f" ({series})"
    return text


def _style(i: int) -> tuple[str, str]:
    return _COLORS[i % len(_COLORS)], _MARKERS[i % len(_MARKERS)]


def _truth_sources(truth: Mapping | None) -> list[tuple[str, Mapping]]:
    """The truth entries that hold neutral points: [(label, {"h_n": .., "h_n_free": ..})]."""
    out = []
    for key, val in (truth or {}).items():
        if hasattr(val, "to_dict") and not isinstance(val, Mapping):
            val = val.to_dict()
        if isinstance(val, Mapping) and any(k in val for k in _TRUTH_KEY.values()):
            out.append((str(key).replace("_", " "), val))
    return out


def _truth_value(src: Mapping, which: str) -> float | None:
    v = src.get(_TRUTH_KEY[which])
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _why_no_test(which: str, points: pd.DataFrame, geometry: StaticGeometry) -> str:
    """Plain words for why a test was not reduced."""
    if which == "free":
        has_force = "stick_force_N" in points.columns and np.isfinite(
            pd.to_numeric(points["stick_force_N"], errors="coerce").to_numpy(float)).any()
        if not has_force:
            why = ("the point table has no stick_force_N column" if "stick_force_N" not in points.columns
                   else "its stick_force_N is all NaN")
            return (f"the points carry no stick force ({why}: the aircraft models none, or none was measured): the "
                    "controls-free test does not apply — no "
                    "hinge-moment coefficient C_H (eq 3.32), so no dC_H/dC_L and no controls-free neutral point h_n'.")
        if not geometry.has_elevator:
            missing = [k for k in ("S_e_m2", "cbar_e_m", "gearing_rad_m") if getattr(geometry, k) is None]
            return (f"the geometry lacks the elevator geometry ({', '.join(missing)}) that turns the stick force into "
                    "C_H (eq 3.32): the controls-free test was not reduced.")
        return "the controls-free test was not reduced (only the controls-fixed reduction was asked for)."
    return "the controls-fixed test was not reduced (only the controls-free reduction was asked for)."


def _test_points(points: pd.DataFrame, geometry: StaticGeometry) -> pd.DataFrame:
    """The fixed/free test points (not the tab-variant ones) with C_L, and C_H where it can be formed."""
    pts = prepare_points(points)
    pts = pts[~pts["tab_variant"]].reset_index(drop=True)
    pts["CL"] = lift_coefficient(pts, geometry)
    if ("stick_force_N" in pts.columns and np.isfinite(pts["stick_force_N"].to_numpy(float)).any()
            and geometry.has_elevator):
        pts["hinge_moment_coeff"] = hinge_moment_coefficient(pts, geometry)
    return pts


# ------------------------------------------------------------------------------------------------
# figures (drawing only)

def _save(fig: Figure, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=_DPI, format="png")
    return path


def _CL_span(fits) -> tuple[float, float]:
    lo = min(f.CL_min for f in fits)
    hi = max(f.CL_max for f in fits)
    pad = 0.05 * (hi - lo)
    return lo - pad, hi + pad


def _draw_trim_curves(ax, fits, scale: float, slope_text: str, slope_unit: str) -> None:
    lo, hi = _CL_span(fits)
    for i, f in enumerate(fits):
        color, marker = _style(i)
        cl = np.linspace(f.CL_min, f.CL_max, 50)
        ax.plot(cl, f.line(cl) * scale, color=color, lw=2.0)
        ax.plot(f.CL, f.values * scale, ls="none", marker=marker, color=color, mec="k", mew=0.6,
                label=f"{_cg_label(f.h, f.series)}: {slope_text} = {f.slope * scale:+.3g}{slope_unit}")
    ax.set_xlim(lo, hi)
    ax.axhline(0.0, color="k", lw=0.9)


def plot_elevator_to_trim(result: StaticResult, path, *, title: str | None = None) -> Path:
    """Fig 3.10: elevator angle to trim η [deg] against C_L per cg, points and fitted lines."""
    fits = result.fits_fixed
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(9.0, 6.4))
        ax = fig.add_subplot(1, 1, 1)
        _draw_trim_curves(ax, fits, _DEG, "dη/dC_L", "°")
        ax.set_xlabel("lift coefficient C_L [-]")
        ax.set_ylabel("elevator angle to trim η [deg]\n(+ trailing edge down)")
        ax.set_title(title or "Elevator angle to trim against C_L (Cook Fig 3.10)")
        ax.legend(loc="best", title="cg position (fraction of c̄)", framealpha=0.9)
        fig.tight_layout()
        return _save(fig, Path(path))


def plot_hinge_moment_to_trim(result: StaticResult, points: pd.DataFrame, geometry: StaticGeometry, path, *,
                              title: str | None = None) -> Path:
    """Fig 3.12: C_H against C_L per cg (points and fitted lines); stick force [N] below when recorded."""
    fits = result.fits_free
    pts = _test_points(points, geometry)
    has_force = "stick_force_N" in pts.columns and np.isfinite(pts["stick_force_N"].to_numpy(float)).any()
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(9.0, 10.5 if has_force else 6.4))
        ax = fig.add_subplot(2 if has_force else 1, 1, 1)
        _draw_trim_curves(ax, fits, 1.0, "dC_H/dC_L", "")
        ax.set_ylabel("hinge-moment coefficient C_H [-]\n(+ tending trailing edge down)")
        ax.set_title(title or "Hinge moment to trim against C_L (Cook Fig 3.12)")
        ax.legend(loc="best", title="cg position (fraction of c̄)", framealpha=0.9)
        if not has_force:
            ax.set_xlabel("lift coefficient C_L [-]")
        else:
            ax2 = fig.add_subplot(2, 1, 2, sharex=ax)
            by_series = {f.series: (i, f) for i, f in enumerate(fits)}
            for label, grp in pts.groupby("series", sort=False):
                if str(label) not in by_series:
                    continue
                i, f = by_series[str(label)]
                color, marker = _style(i)
                g = grp.sort_values("CL")
                ok = np.isfinite(g["stick_force_N"].to_numpy(float))
                ax2.plot(g["CL"][ok], g["stick_force_N"][ok], color=color, marker=marker, mec="k", mew=0.6, lw=1.2,
                         label=_cg_label(f.h, f.series))
            ax2.axhline(0.0, color="k", lw=0.9)
            ax2.set_xlabel("lift coefficient C_L [-]")
            ax2.set_ylabel("stick force to trim F_η [N]\n(+ pull)")
            add_lbf_axis(ax2, "[lbf]")
            ax2.set_title("Stick force as measured (tab held at its reference trim)")
            ax2.legend(loc="best", framealpha=0.9)
        fig.tight_layout()
        return _save(fig, Path(path))


def plot_slope_vs_h(np_result, path, *, which: str = "fixed", truth: Mapping | None = None,
                    title: str | None = None, name: str | None = None, ylabel: str | None = None) -> Path:
    """Figs 3.11 / 3.13: the trim slope against h, its line extrapolated to zero, band and interval.

    The line ``m(h) = A + B h`` and its 95 % band ``± t √var(A + B h)`` come from the result's
    ``A``, ``B``, ``cov_AB`` and ``t_crit``; where the band crosses zero is the Fieller interval of
    the neutral point, marked on the zero axis. Error bars are ±1 standard error per cg.
    """
    r = np_result
    scale = _DEG if which == "fixed" else 1.0
    ylab = ylabel or ("dη/dC_L [deg per unit C_L]" if which == "fixed" else "dC_H/dC_L [-]")
    name = name or _NP_TEXT[which]
    s = r.slopes
    h = s["h"].to_numpy(float)
    span = float(np.ptp(h)) or 0.1
    ci = [c for c in r.ci95 if math.isfinite(c)]
    truths = [(lab, _truth_value(src, which)) for lab, src in _truth_sources(truth)]
    truths = [(lab, v) for lab, v in truths if v is not None]
    marks = [float(v) for v in (h.min(), h.max(), r.h_n, *ci, *(v for _, v in truths)) if math.isfinite(v)]
    lo, hi = min(marks) - 0.12 * span, max(marks) + 0.12 * span
    hh = np.linspace(lo, hi, 300)
    line = (r.A + r.B * hh) * scale
    cov = np.asarray(r.cov_AB, float)
    var = cov[0, 0] + 2 * hh * cov[0, 1] + hh * hh * cov[1, 1]
    band = r.t_crit * np.sqrt(np.maximum(var, 0.0)) * scale if math.isfinite(r.t_crit) else None
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(9.5, 8.4))
        ax = fig.add_subplot(1, 1, 1)
        ax.axhline(0.0, color="k", lw=1.1)
        if band is not None:
            ax.fill_between(hh, line - band, line + band, color="#1f77b4", alpha=0.18, lw=0,
                            label=f"{r.level:.0%} confidence band of the line")
        inside = (hh >= h.min()) & (hh <= h.max())
        ax.plot(hh[inside], line[inside], color="#1f77b4", lw=2.2, label="fitted line (weighted least squares)")
        ax.plot(hh[hh >= h.max()], line[hh >= h.max()], color="#1f77b4", lw=2.0, ls="--",
                label="extrapolation to zero slope")
        ax.plot(hh[hh <= h.min()], line[hh <= h.min()], color="#1f77b4", lw=2.0, ls="--")
        for i, row in enumerate(s.itertuples()):
            color, marker = _style(i)
            ax.errorbar([row.h], [row.slope * scale], yerr=[row.slope_se * scale], ls="none", marker=marker,
                        color=color, mec="k", mew=0.6, ms=9, capsize=5, elinewidth=1.6, zorder=5,
                        label=f"{_cg_label(row.h, str(row.series))} (± 1 se)")
        # truths within 0.002 c̄ of one another are one line on the chart: drawn once, named together
        # (review: the design's 0.3986 and the frozen state's 0.3985 overlapped into one line of two entries)
        groups: list[list] = []
        for lab, v in truths:
            for g in groups:
                if abs(g[0][1] - v) < 0.002:
                    g.append((lab, v))
                    break
            else:
                groups.append([(lab, v)])
        for k, g in enumerate(groups):
            ls, col = _TRUTH_STYLE[k % len(_TRUTH_STYLE)]
            text = (f"truth ({g[0][0]}): {name} = {g[0][1]:.4f}" if len(g) == 1 else
                    "truths (" + ", ".join(lab for lab, _ in g) + f"): {name} = " +
                    ", ".join(f"{v:.4f}" for _, v in g))
            ax.axvline(g[0][1], color=col, ls=ls, lw=1.6, label=text)
        if math.isfinite(r.h_n):
            if len(ci) == 2:
                # max(0, ...): exact data gives a zero-width interval whose ends round past h_n
                ax.errorbar([r.h_n], [0.0], xerr=[[max(r.h_n - ci[0], 0.0)], [max(ci[1] - r.h_n, 0.0)]], ls="none",
                            marker="D", ms=11,
                            color="k", mfc="gold", mew=1.2, capsize=7, elinewidth=3.0, zorder=6,
                            label=f"{name} = {r.h_n:.4f}, {r.level:.0%} CI {ci[0]:.4f}–{ci[1]:.4f} (Fieller)")
            else:
                ax.plot([r.h_n], [0.0], ls="none", marker="D", ms=11, color="k", mfc="gold", zorder=6,
                        label=f"{name} = {r.h_n:.4f} (interval not bounded)")
        ax.set_xlim(lo, hi)
        ax.set_xlabel("cg position h [fraction of c̄]")
        ax.set_ylabel(ylab)
        fig_no = "3.11" if which == "fixed" else "3.13"
        test = "controls fixed" if which == "fixed" else "controls free"
        ax.set_title(title or f"Trim slope against cg, {test} (Cook Fig {fig_no})")
        if math.isfinite(r.h_n):
            ax.annotate(f"{name} = {r.h_n:.4f}", xy=(r.h_n, 0.0), xytext=(0, 16), textcoords="offset points",
                        ha="center", va="bottom", fontsize=13, fontweight="bold",
                        bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.6", "alpha": 0.9}, zorder=7)
        handles, labels = ax.get_legend_handles_labels()
        leg = fig.legend(handles, labels, loc="lower center", ncol=2, framealpha=0.9, fontsize=11,
                         bbox_to_anchor=(0.5, 0.005))
        canvas = FigureCanvasAgg(fig)            # measure the legend, then fit the axes above it
        frac = leg.get_window_extent(canvas.get_renderer()).height / fig.bbox.height
        fig.tight_layout(rect=(0.0, frac + 0.01, 1.0, 1.0))
        return _save(fig, Path(path))


def add_lbf_axis(ax, label: str, *, per_N: float | None = None):
    """A right-hand axis reading ``ax``'s newton-based values in pounds force (the unit of the US
    rules and of most flight-test cards): ``label`` its title, ``per_N`` the factor from the left
    axis's value to the right's (default N to lbf)."""
    k = LBF_PER_N if per_N is None else per_N
    sec = ax.secondary_yaxis("right", functions=(lambda v: v * k, lambda v: v / k))
    sec.set_ylabel(label)
    return sec


def draw_cg_line(ax, line: Mapping | None, hh, h, y, ci, *, unit: str, fmt: str) -> None:
    """A rating's straight line against the cg with its 95 % band (:func:`lab.static.force_gradient.line_band`)
    and each cg's value with its 95 % interval, on ``ax``."""
    from lab.static.force_gradient import line_band

    if line:
        yl, yb = line_band(line, hh)
        ax.plot(hh, yl, color="k", lw=1.8, label="straight line through the cgs")
        ax.fill_between(hh, yl - yb, yl + yb, color="k", alpha=0.12, lw=0, label="line's 95 % band")
    for i, (x, v, (a, b)) in enumerate(zip(h, y, ci)):
        color, marker = _style(i)
        ok = bool(np.isfinite([a, b]).all())
        ax.errorbar([x], [v], yerr=[[v - a], [b - v]] if ok else None, fmt=marker, color=color, mec="k", mew=0.6,
                    ms=10, capsize=5, lw=1.6,
                    label=f"h = {x:.3f}: {format(v, fmt)} {unit}" + (f", 95 % {format(a, fmt)}-{format(b, fmt)}" if ok else ""))


def plot_stick_force_vs_speed(points: pd.DataFrame, ss: Mapping, path) -> Path:
    """Stick force against speed per cg (the certification test's curve: pull + below the trim speed,
    push above), Cook's F = A + B ½ρV² fitted through each cg's points, the 14 CFR 25.173(c)
    minimum average gradient (1 lb per 6 kt) drawn through each trim speed; and beside it the
    average gradient against the cg with its straight line, 95 % band, the minimum and the aft limit."""
    from lab.static.speed_stability import MIN_AVERAGE_GRADIENT_N_PER_KT, speed_axis_kt

    pts = points if "series" in points.columns else prepare_points(points)
    if "tab_variant" in pts.columns:
        pts = pts[~pts["tab_variant"].fillna(False).astype(bool)]
    rows = [r for r in ss["cg"] if "average_gradient_N_per_kt" in r]
    lrows = [r for r in rows if "below" in (r.get("sides") or {})]      # the line's: the low-speed side
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(16.5, 7.2))
        ax = fig.add_subplot(1, 2, 1)
        ax2 = fig.add_subplot(1, 2, 2)
        for i, r in enumerate(rows):
            color, marker = _style(i)
            g = pts[pts["series"] == r["series"]]
            V, _ = speed_axis_kt(g, ss.get("speed_axis"))
            F = g["stick_force_N"].to_numpy(float)
            ok = np.isfinite(V) & np.isfinite(F)
            ax.plot(V[ok], F[ok], ls="none", marker=marker, color=color, mec="k", mew=0.6, ms=9,
                    label=f"{_cg_label(r['h'], r['series'])}: {r['average_gradient_N_per_kt']:.2f} N/kt "
                          f"(worse side, {r.get('judged_side', '')} trim)")
            from lab.static.points import dynamic_pressure_Pa

            # the smooth curve through the points that have a dynamic pressure too (review: a CAS log with one
            # blank pressure altitude had a finite speed and a NaN q, and polyfit crashed)
            qa = np.asarray(dynamic_pressure_Pa(g), float)
            okq = ok & np.isfinite(qa)
            if okq.sum() >= 3:
                q = qa[okq]
                cq = np.polyfit(q, F[okq], 1)                  # Cook's F = A + B ½ρV², drawn smooth in V
                vg = np.linspace(V[okq].min(), V[okq].max(), 60)
                qg = np.polyval(np.polyfit(V[okq], q, 2 if okq.sum() >= 4 else 1), vg)
                ax.plot(vg, np.polyval(cq, qg), color=color, lw=1.8)
            vt = r.get("trim_speed_kt")
            if vt and i == 0:
                vv = np.array([vt - 25.0, vt + 25.0])
                ax.plot(vv, -MIN_AVERAGE_GRADIENT_N_PER_KT * (vv - vt), color="0.3", ls=":", lw=1.8)
                ax.axvline(vt, color="0.45", lw=1.0, ls="-.", label=f"trim speed {vt:.0f} kt")
        ax.plot([], [], color="0.3", ls=":", lw=1.8, label="the minimum gradient, 1 lb per 6 kt, through the trim")
        ax.axhline(0.0, color="k", lw=0.9)
        if ss.get("friction_band_N"):
            ax.axhspan(-0.5 * ss["friction_band_N"], 0.5 * ss["friction_band_N"], color="0.85", zorder=0,
                       label=f"friction band ± {0.5 * ss['friction_band_N']:g} N")
        ax.set_xlabel(f"{ss.get('speed_axis', 'calibrated')} airspeed [kt]")
        ax.set_ylabel("stick force F_η [N] (pull +)")
        add_lbf_axis(ax, "[lbf]")
        ax.set_title("Stick force against speed, tab and throttle held (14 CFR 25.173)")
        # the cgs' entries first, then the trim speeds and the references (review: a trim speed's entry sat
        # between the cgs')
        hs_, ls_ = ax.get_legend_handles_labels()
        order = sorted(range(len(ls_)), key=lambda i: (not ls_[i].startswith("h = "), i))
        ax.legend([hs_[i] for i in order], [ls_[i] for i in order], fontsize=10, framealpha=0.92)
        h = np.array([r["h"] for r in lrows])
        G = np.array([r["sides"]["below"]["average_gradient_N_per_kt"] for r in lrows])
        ci = np.array([r["sides"]["below"]["ci95_N_per_kt"] for r in lrows], dtype=float)
        line = ss.get("line")
        marks = list(h) or [0.25]
        for c in (_ss_aft(ss), _ss_zero(ss)):
            if c.get("h") is not None and (c.get("extrapolation_cg_spans") or 0) <= 1.5:
                marks.append(c["h"])
        lo_x, hi_x = min(marks), max(marks)
        pad = 0.08 * (hi_x - lo_x + 1e-3)
        hh = np.linspace(lo_x - pad, hi_x + pad, 200)
        draw_cg_line(ax2, line, hh, h, G, ci, unit="N/kt", fmt=".2f")
        ax2.axhline(MIN_AVERAGE_GRADIENT_N_PER_KT, color="#d62728", ls="--", lw=1.6,
                    label=f"25.173(c) minimum {MIN_AVERAGE_GRADIENT_N_PER_KT:.3f} N/kt (1 lb per 6 kt)")
        ax2.axhline(0.0, color="k", lw=0.9)
        a1 = _ss_aft(ss)
        if a1.get("h") is not None and (a1.get("extrapolation_cg_spans") or 0) <= 1.5:
            ax2.axvline(a1["h"], color="#333333", ls="--", lw=1.4, label=f"aft limit: h = {a1['h']:.3f}")
            if a1.get("ci95") and None not in a1["ci95"]:
                ax2.plot(a1["ci95"], [MIN_AVERAGE_GRADIENT_N_PER_KT] * 2, color="#333333", lw=4, solid_capstyle="butt",
                         label=f"its 95 % interval {a1['ci95'][0]:.3f}-{a1['ci95'][1]:.3f}")
        z = _ss_zero(ss)
        if z.get("h") is not None and (z.get("extrapolation_cg_spans") or 0) <= 1.5:
            ax2.plot([z["h"]], [0.0], marker="*", color="k", ms=16, ls="none", label=f"the line's zero: h = {z['h']:.3f}")
        ax2.set_xlim(lo_x - pad, hi_x + pad)
        ax2.set_xlabel("cg position h [fraction of c̄]")
        ax2.set_ylabel("average gradient below trim, −ΔF_η/ΔV [N/kt] (stable +)")
        add_lbf_axis(ax2, "[lbf per 6 kt]", per_N=6.0 * LBF_PER_N)
        ax2.set_title("Average stick-force gradient below trim against cg")
        ax2.legend(fontsize=10, framealpha=0.92)
        fig.tight_layout()
        return _save(fig, Path(path))


def _speed_figure_drawn(ss: Mapping | None) -> bool:
    """Whether the stick-force-against-speed figure has anything to draw (a cg with a gradient)."""
    return bool(ss) and any("average_gradient_N_per_kt" in r for r in ss.get("cg", []))


def _interval(lo, hi, fmt=".2f") -> str:
    return "—" if lo is None or hi is None else f"{_f(lo, fmt)} to {_f(hi, fmt)}"


def _speed_stability_section(ss: Mapping, expectation: Mapping | None = None) -> list[str]:
    """The report's section on the stick force against speed (14 CFR 25.173)."""
    from lab.modes.flying_qualities import LBF_N

    m = ss["minimum_average_gradient_N_per_kt"]
    from lab.static.speed_stability import FREE_RETURN_FRACTION

    phase = ss.get("flight_phase", "cruise")
    allowed = 100 * FREE_RETURN_FRACTION[phase]
    L = ["**Stick force against speed (14 CFR 25.173, transport category; CS 25.173 alike).** The controls-free "
         "points are the certification test's curve: trimmed hands-off, then tab and throttle held, (a) a pull must "
         "be needed below the trim speed and a push above it; (b) with the force slowly released the speed must "
         f"return to within {allowed:g} % of the trim speed ({phase}), read here as the speeds over which the curve "
         f"lies inside the friction band; (c) the average gradient of the stable slope may not be less than 1 lb per "
         f"6 kt, {m:.3f} N/kt. The average gradient is taken on each side of the trim speed, from it to the last "
         "speed flown on that side, on Cook's curve F = A + B ½ρV² fitted through the cg's points (its scatter, "
         "not the curve's bend, sets the interval: delta method, Student's t on the points less two); (c) is judged "
         "on both sides, the worse deciding. The trim speed is the "
         + ("specified one (the plan's reference speed, or --reference-kcas)" if ss.get("trim_speed_kt")
            else "curve's zero (give the speed the points were trimmed at with --reference-kcas)")
         + f"; speeds are {ss.get('speed_axis', 'calibrated')} airspeeds. The number judged is §25.173's; other "
         "categories' rules word (c) differently. The speeds the slope must be shown over are §25.175's, checked "
         "below against the speeds flown.", "",
         "| cg h [c̄] | below trim [N/kt] | 95 % interval | above trim [N/kt] | 95 % interval | (c) ≥ "
         f"{m:.3f} N/kt | trim speed [kt] | curve's zero [kt]; local gradient there [N/kt] | (a) wrong-sign points | "
         "(b) free return |",
         "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in ss["cg"]:
        if "error" in r:
            L.append(f"| {_f(r['h'])} | {r['error']} | | | | | | | | |")
            continue
        sd = r.get("sides") or {}

        def side(k):
            v = sd.get(k)
            if not v:
                return "not flown", "—"
            return (f"{_f(v['average_gradient_N_per_kt'], '.2f')} ± {_f(v['se_N_per_kt'], '.2f')} "
                    f"({_f(v['average_gradient_N_per_kt'] / LBF_N * 6, '.2f')} lb/6 kt, to {v['to_speed_kt']:.0f} kt)",
                    _interval(*v["ci95_N_per_kt"]))

        (b_txt, b_ci), (a_txt, a_ci) = side("below"), side("above")
        fr = r.get("free_return")
        if not fr:
            fr_text = "friction band not given"
        elif "fraction_of_trim_speed" in fr:
            fr_text = (f"{fr['range_kt'][0]:.1f}-{fr['range_kt'][1]:.1f} kt, ±{100 * fr['fraction_of_trim_speed']:.1f} % "
                       f"({'meets' if fr['meets'] else 'does not meet'} {100 * fr['allowed_fraction']:g} %)")
        else:
            fr_text = f"does not meet: {fr.get('why', '')}"
        tt = (f"{_f(r.get('trim_speed_kt'), '.1f')} ({'specified' if r.get('trim_speed_source') == 'specified' else 'zero'})"
              if r.get("trim_speed_kt") else "—")
        z = (f"{_f(r.get('zero_force_speed_kt'), '.1f')} ± {_f(r.get('zero_force_speed_se_kt'), '.1f')}; "
             f"{_f(r.get('local_gradient_at_zero_N_per_kt'), '.2f')} ± {_f(r.get('local_gradient_se_N_per_kt'), '.2f')}"
             if r.get("zero_force_speed_kt") else "none")
        L.append(f"| {_f(r['h'])} | {b_txt} | {b_ci} | {a_txt} | {a_ci} | {r.get('verdict', '—')} | {tt} | {z} | "
                 f"{r.get('wrong_sign_points', '—')} | {fr_text} |")
    L += ["", "(± one standard error. (a) counts points on the wrong side of the trim speed by more than twice the "
              "curve's scatter.)"]
    for r in ss["cg"]:
        for n in r.get("notes") or []:
            L += ["", f"h = {_f(r['h'], '.3f')}: {n}"]
    L += _speed_range_lines(ss)
    a, z = _ss_aft(ss), _ss_zero(ss)

    def where(c):
        lo, hi = c.get("ci95") or [None, None]
        ci = f" (95 % CI {_f(lo, '.3f')} – {_f(hi, '.3f')})" if lo is not None and hi is not None else \
            " (95 % interval unbounded)"
        ext = (f", {_f(c['extrapolation_cg_spans'], '.1f')} cg spans beyond the tested cgs" if c.get("extrapolated") and (c.get("extrapolation_cg_spans") or 0) >= 0.05
               else "")
        return f"h = {_f(c['h'], '.3f')}{ci}{ext}"

    if a.get("h") is not None:
        L += ["", f"Along the cg (the weighted straight line through the low-speed side's average gradients, the "
                  f"shallower side of a stable curve; pooled scatter, Fieller 95 % intervals): it falls to the "
                  f"minimum of (c) at {where(a)}, the aft cg limit this rule sets at the weight, altitude, power, trim "
                  "speed and speeds flown; it vanishes at "
              + (f"{where(z)}, near the controls-free neutral point (beside h_n' above)"
                 if z.get("h") is not None else "no cg in reach") + "."]
        if expectation and expectation.get("aft_limit_h") is not None:
            L[-1] += (f" The same plan flown without noise, turbulence or friction reads the aft limit at "
                      f"h = {_f(expectation['aft_limit_h'], '.3f')} and the zero at {_f(expectation.get('zero_h'), '.3f')}.")
    for n in ss.get("notes") or []:
        L += ["", n]
    return L + [""]


def _ss_aft(ss: Mapping) -> dict:
    """The speed stability's aft cg limit (``cg_limits["aft"]``), or {}."""
    return (ss.get("cg_limits") or {}).get("aft") or {}


def _ss_zero(ss: Mapping) -> dict:
    """The zero of the speed stability's gradient line (``line["zero"]``), or {}."""
    return (ss.get("line") or {}).get("zero") or {}


def _speed_range_lines(ss: Mapping) -> list[str]:
    """§25.175's speed range per cg against the speeds flown (a table), with its notes said once."""
    rows = [(r["h"], r["speed_range"]) for r in ss["cg"] if r.get("speed_range")]
    if not rows:
        return []
    par = rows[0][1].get("paragraph")
    if par is None:
        return ["", "Speed range: " + rows[0][1]["notes"][0] + "."]
    lim = ss.get("speed_limits_kt") or {}
    names = {"vsr_kt": "V_SR", "vsw_kt": "V_SW", "vmax_kt": "the top speed"}
    given = ", ".join(f"{names.get(k, k)} {v:.1f} kt" for k, v in lim.items()) or "none"
    landing = any("landing_force_max_N" in rr for _, rr in rows)
    L = ["", f"**Speed range (14 CFR {par}).** The stable slope must be shown at every speed of the range the rule "
             f"sets; a point within {rows[0][1]['reach_tolerance_kt']:g} kt of an end counts as reaching it. Bounding "
             f"speeds given: {given}. The curve is measured only where it was flown: a range not reached is a test "
             "to extend, not a stable slope shown.", "",
         "| cg h [c̄] | required [kt] | low end set by | high end set by | flown [kt] | reached | short below / above [kt] |"
         + (" landing force max [N] (≤ 80 lb) |" if landing else ""),
         "| --- | --- | --- | --- | --- | --- | --- |" + (" --- |" if landing else "")]
    for h, r in rows:
        lo, hi = r["required_kt"]
        req = f"{_f(lo, '.1f')}-{_f(hi, '.1f')}" if lo is not None and hi is not None else \
            f"{_f(lo, '.1f') if lo is not None else '?'}-{_f(hi, '.1f') if hi is not None else '?'}"
        cov = ("not judged (the speeds given leave no range)" if r.get("consistent") is False
               else {True: "yes", False: "no", None: "not known"}[r.get("covered")])
        sh = r.get("short_kt") or {}
        short = f"{_f(sh.get('below'), '.1f') if 'below' in sh else '—'} / {_f(sh.get('above'), '.1f') if 'above' in sh else '—'}"
        line = (f"| {_f(h)} | {req} | {r['clipped_by'].get('below', '—')} | {r['clipped_by'].get('above', '—')} | "
                f"{r['flown_kt'][0]:.1f}-{r['flown_kt'][1]:.1f} | {cov} | {short} |")
        if landing:
            fm = r.get("landing_force_max_N")
            line += (f" {_f(fm, '.0f')} ({'within' if r.get('landing_force_within_limit') else 'over'}) |"
                     if fm is not None else " — |")
        L.append(line)
    seen = []
    for _, r in rows:
        for n in r.get("notes") or []:
            if n not in seen:
                seen.append(n)
    if seen:
        t = "; ".join(seen)
        L += ["", t[:1].upper() + t[1:] + "."]
    return L


# ------------------------------------------------------------------------------------------------
# the reading of the figures, from the numbers

def _pooled_std(fits) -> float:
    dof = np.array([f.dof for f in fits], float)
    s = np.array([f.residual_std for f in fits], float)
    return float(math.sqrt(np.sum(dof * s * s) / np.sum(dof))) if np.sum(dof) > 0 else float("nan")


def _curvature(fits) -> list[str]:
    """Series whose trim curve is measurably curved: local slope change across the C_L range."""
    out = []
    for f in fits:
        if f.local_degree < 2 or f.local_dof < 1 or not math.isfinite(f.local_residual_std):
            continue
        d, _ = f.slope_at(np.array([f.CL_min, f.CL_max]))
        change = float(d[1] - d[0])
        coef_se = f.local_residual_std * math.sqrt(max(float(f.local_cov_unit[2, 2]), 0.0))
        t = abs(float(f.local_coef[2])) / coef_se if coef_se > 0 else math.inf
        if abs(change) > 0.1 * max(abs(f.slope), 1e-12) and t > 3.0:
            out.append(f"h = {f.h:.3f} ({100 * change / abs(f.slope):+.0f} %)")
    return out


#: Beyond this many tested cg spans past the nearest tested cg, a neutral point is flagged as an
#: extrapolation (the reduction refuses past ``max_extrapolation``, 5 spans from the mean).
EXTRAPOLATION_WARN_SPANS = 1.0


def report_warnings(result: StaticResult, points) -> list[str]:
    """What the reading says that a reader of the warnings should not miss (review: the warnings read
    "None" beside an extrapolation of 1.16 cg spans and trim curves curved by 44 %): a neutral point
    more than :data:`EXTRAPOLATION_WARN_SPANS` past the tested cgs, measurably curved trim curves (the
    neutral point then depends on C_L), and a noise-free record's interval (it holds the lines'
    misfit, not scatter)."""
    out = []
    try:
        noise_free = ("elevator_rad_std" in points.columns and len(points) > 0
                      and float(np.nanmax(points["elevator_rad_std"].to_numpy(float))) < 1e-9)
    except (TypeError, ValueError):
        noise_free = False
    for which, r, fits in (("fixed", result.fixed, result.fits_fixed), ("free", result.free, result.fits_free)):
        if r is None:
            continue
        h = np.sort(r.slopes["h"].to_numpy(float))
        span = float(h[-1] - h[0]) if len(h) else 0.0
        if span > 0 and math.isfinite(r.h_n):
            past = max(r.h_n - h[-1], h[0] - r.h_n)
            if past > EXTRAPOLATION_WARN_SPANS * span:
                out.append(f"{_NP_TEXT[which]} = {r.h_n:.4f} lies {past / span:.2f} tested cg spans beyond the tested cg "
                           f"positions: an extrapolation of straight lines; a test cg nearer it would check it")
        curved = _curvature(fits or [])
        if curved:
            out.append(f"the {'trim' if which == 'fixed' else 'C_H'} curves are measurably curved at "
                       f"{', '.join(curved)}: the straight-line slopes, and {_NP_TEXT[which]}, depend on the C_L range "
                       "flown (the table of local neutral points against C_L shows how)")
    if noise_free and out:
        out.append("the points carry no scatter (a noise-free record): the 95 % intervals then hold the straight "
                   "lines' misfit to the curves, not random error")
    return out


def _reading_slopes(r, which: str) -> str:
    """'slopes become less negative as the cg moves aft, crossing zero at h_n = ...'."""
    name = _NP_TEXT[which]
    s = r.slopes.sort_values("h")
    h = s["h"].to_numpy(float)
    m = s["slope"].to_numpy(float)
    scale, unit = (_DEG, "°") if which == "fixed" else (1.0, "")
    qty = "dη/dC_L" if which == "fixed" else "dC_H/dC_L"
    if r.B > 0:
        trend = "less negative" if np.all(m < 0) else "more positive" if np.all(m > 0) else "larger"
    else:
        trend = "less positive" if np.all(m > 0) else "more negative" if np.all(m < 0) else "smaller"
    text = (f"{qty} goes from {m[0] * scale:+.4g}{unit} at h = {h[0]:.3f} to {m[-1] * scale:+.4g}{unit} at "
            f"h = {h[-1]:.3f}: the slopes become {trend} as the cg moves aft, ")
    ci = r.ci95
    ci_text = (f" (95 % CI {ci[0]:.4f}–{ci[1]:.4f})" if all(math.isfinite(c) for c in ci) else
               f" (the {r.level:.0%} interval is {r.ci_kind})")
    if not math.isfinite(r.h_n):
        return text + "and the line does not cross zero."
    text += f"and the straight line through them crosses zero at {name} = {r.h_n:.4f}{ci_text}, "
    span = float(h[-1] - h[0])
    if r.h_n > h[-1]:
        d = r.h_n - h[-1]
        text += (f"which is {d:.4f} c̄ aft of the aft-most test cg (h = {h[-1]:.3f}) — an extrapolation of "
                 f"{d / span:.2f} tested cg spans" if span > 0 else f"which is {d:.4f} c̄ aft of the aft-most test cg")
    elif r.h_n < h[0]:
        text += (f"which is {h[0] - r.h_n:.4f} c̄ forward of the forward-most test cg (h = {h[0]:.3f}): the aircraft "
                 "was statically unstable at every tested cg")
    else:
        unstable = [f"{x:.3f}" for x in h if x > r.h_n]
        text += (f"inside the tested cg range ({h[0]:.3f}–{h[-1]:.3f}), found by interpolation: the aircraft is "
                 f"statically unstable {'controls fixed' if which == 'fixed' else 'controls free'} at h = "
                 f"{', '.join(unstable)}")
    return text + "."


def _reading(result: StaticResult, points: pd.DataFrame) -> list[str]:
    out = []
    if result.fixed is not None and result.fits_fixed:
        fits = result.fits_fixed
        slopes = np.array([f.slope for f in fits])
        if np.all(slopes < 0):
            sign = ("at every cg the elevator goes more trailing-edge-up (η more negative) as C_L rises, i.e. as the "
                    "speed falls: statically stable controls fixed at every tested cg")
        elif np.all(slopes > 0):
            sign = "at every cg η becomes more positive as C_L rises: statically unstable at every tested cg"
        else:
            sign = "η falls with C_L at the forward cgs and rises at the aft ones: the neutral point lies among them"
        line = (f"**Fig 3.10** — {sign}; the lines are steeper the further forward the cg. Scatter of the points about "
                f"their lines: {_pooled_std(fits) * _DEG:.3g}° rms (pooled).")
        curved = _curvature(fits)
        if curved:
            line += (f" The trim curves are measurably curved at {', '.join(curved)} (change of the local slope across "
                     "the C_L range): power effects or non-linear aerodynamics; the straight-line slopes average over "
                     "it, and the neutral point then depends on C_L.")
        else:
            line += " The points lie on straight lines within their scatter (no significant curvature)."
        out.append(line)
        out.append("**Fig 3.11** — " + _reading_slopes(result.fixed, "fixed"))
    if result.free is not None and result.fits_free:
        fits = result.fits_free
        slopes = np.array([f.slope for f in fits])
        sign = ("C_H rises with C_L at every cg (dC_H/dC_L > 0, b_2 < 0): statically stable controls free"
                if np.all(slopes > 0) else "dC_H/dC_L changes sign among the tested cgs"
                if np.any(slopes > 0) else "C_H falls with C_L at every cg: statically unstable controls free")
        line = (f"**Fig 3.12** — {sign}. Scatter of C_H about the lines: {_pooled_std(fits):.3g} rms at unit weight "
                "(C_H weighted by q², so the slow high-C_L points count for less).")
        if "stick_force_N_std" in points.columns:
            sd = pd.to_numeric(points["stick_force_N_std"], errors="coerce").to_numpy(float)
            if np.isfinite(sd).any():
                line += f" Within-point stick-force standard deviation: {np.nanmean(sd):.3g} N on average."
        curved = _curvature(fits)
        if curved:
            line += f" The C_H curves are measurably curved at {', '.join(curved)}."
        out.append(line)
        out.append("**Fig 3.13** — " + _reading_slopes(result.free, "free"))
    if result.fixed is not None and result.free is not None:
        d = result.free.h_n - result.fixed.h_n
        out.append(f"The controls-free neutral point lies {abs(d):.4f} c̄ {'aft' if d > 0 else 'forward'} of the "
                   f"controls-fixed one (h_n' − h_n = {d:+.4f}): freeing the elevator "
                   f"{'adds to' if d > 0 else 'takes from'} the static stability.")
    return out


# ------------------------------------------------------------------------------------------------
# Markdown

def _np_rows(result: StaticResult, truth_srcs) -> list[str]:
    head = "| test | neutral point | 95 % CI (Fieller) | se (delta) | line fit | dof |"
    sep = "| --- | --- | --- | --- | --- | --- |"
    for lab, _ in truth_srcs:
        head += f" truth: {_cell(lab)} | result − truth | truth in CI |"
        sep += " --- | --- | --- |"
    rows = [head, sep]
    for which, r in (("fixed", result.fixed), ("free", result.free)):
        if r is None:
            continue
        test = "controls fixed" if which == "fixed" else "controls free"
        ci = (f"{_f(r.ci95[0])} – {_f(r.ci95[1])}" if r.bounded else f"{r.ci_kind}")
        row = (f"| {test} | **{_NP_TEXT[which]} = {_f(r.h_n)}** | {ci} | {_f(r.se)} | {_cell(r.method)} | "
               f"{r.dof} |")
        for _, src in truth_srcs:
            v = _truth_value(src, which)
            if v is None:
                row += " — | — | — |"
            else:
                inside = r.bounded and r.ci95[0] <= v <= r.ci95[1]
                row += f" {_f(v)} | {_signed(r.h_n - v)} | {'yes' if inside else '**no**'} |"
        rows.append(row)
    return rows


#: The test-point table's columns: (column, heading, scale, format); a column the table lacks is left out.
_POINT_COLUMNS = (("V_cas_m_s", "V_cas [kt]", 1 / 0.514444, ".1f"), ("h_m", "altitude [ft]", 1 / 0.3048, ".0f"),
                  ("weight_N", "W [N]", 1.0, ".0f"), ("nz", "n_z [g]", 1.0, ".3f"), ("CL", "C_L", 1.0, ".3f"),
                  ("elevator_rad", "η [deg]", _DEG, "+.3f"), ("stick_force_N", "F [N]", 1.0, "+.1f"),
                  ("tab_rad", "tab [deg]", _DEG, "+.2f"), ("throttle", "throttle", 1.0, ".3f"))


def _points_table(points, geometry: StaticGeometry | None = None) -> list[str]:
    """The stabilised test points as flown (review: only in points.csv): per point the speed, height,
    weight, load factor, C_L, elevator, stick force, tab and throttle, with ± the standard deviation
    over the point's averaging window where the table has it."""
    if points is None or not len(points):
        return []
    try:
        pts = points.copy()
        if "CL" not in pts.columns and geometry is not None:
            # the C_L the reduction used, from the point's measured n_z, weight and airspeed (review: the
            # table showed the trim's target CL_trim, 1.093 against the reduced 1.071)
            try:
                pts = prepare_points(points)
                pts["CL"] = lift_coefficient(pts, geometry)
            except FlightLabError:
                pts = points.copy()
        if "CL" not in pts.columns and "CL_trim" in pts.columns:
            pts["CL"] = pts["CL_trim"]
        cols = [c for c in _POINT_COLUMNS if c[0] in pts.columns and np.isfinite(
            pd.to_numeric(pts[c[0]], errors="coerce").to_numpy(float)).any()]
        if not cols:
            return []
        head = "| series | h [c̄] | " + " | ".join(c[1] for c in cols) + " |"
        L = ["## Test points", "",
             "Each stabilised point as averaged (± the standard deviation over its window where recorded; every column "
             "in SI with its unit in points.csv).", "", head, "|" + " --- |" * (2 + len(cols))]
        for _, r in pts.iterrows():
            cells = [_cell(r.get("series", "")), f"{float(r.get('cg_h', float('nan'))):.3f}"]
            for col, _, sc, fmt in cols:
                v = pd.to_numeric(r.get(col), errors="coerce")
                sd = pd.to_numeric(r.get(f"{col}_std"), errors="coerce") if f"{col}_std" in pts.columns else None
                if v is None or not np.isfinite(v):
                    cells.append("—")
                    continue
                txt = format(float(v) * sc, fmt)
                if sd is not None and np.isfinite(sd) and sd > 0:
                    sd_txt = format(abs(float(sd) * sc), fmt.lstrip("+"))
                    if float(sd_txt) != 0:          # not "± 0.000" on a noise-free point
                        txt += f" ± {sd_txt}"
                cells.append(txt)
            L.append("| " + " | ".join(cells) + " |")
        return L + [""]
    except (KeyError, TypeError, ValueError):
        return []


def _cg_rows(result: StaticResult) -> list[str]:
    s = result.series
    has_fixed, has_free = result.fixed is not None, result.free is not None
    head = "| series | h | points |"
    sep = "| --- | --- | --- |"
    if has_fixed:
        head += (" dη/dC_L ± se [rad per unit C_L] | dη/dC_L [deg per unit C_L] | K_n = h_n − h ± se [c̄] | "
                 "K_n 95 % CI [c̄] |")
        sep += " --- | --- | --- | --- |"
    if has_free:
        head += " dC_H/dC_L ± se [-] | K_n' = h_n' − h ± se [c̄] | K_n' 95 % CI [c̄] |"
        sep += " --- | --- | --- |"
    rows = [head, sep]
    marg = {w: (r.margins.set_index("series") if r is not None else None)
            for w, r in (("fixed", result.fixed), ("free", result.free))}
    pooled = {w: (r.slopes.set_index("series")["slope_se"] if r is not None else None)
              for w, r in (("fixed", result.fixed), ("free", result.free))}
    se = lambda w, lab, own: (pooled[w].get(lab, own) if pooled[w] is not None else own)  # noqa: E731
    for row in s.itertuples():
        line = f"| {_cell(row.series)} | {row.h:.4f} | {int(row.points)} |"
        if has_fixed:
            mrow = marg["fixed"].loc[row.series] if row.series in marg["fixed"].index else None
            ci = "—" if mrow is None else f"{_f(mrow['K_ci95_lo'])} – {_f(mrow['K_ci95_hi'])}"
            line += (f" {_f(row.d_eta_d_CL_rad, '+.5f')} ± {_f(se('fixed', row.series, row.d_eta_d_CL_se), '.2g')} | "
                     f"{_f(row.d_eta_d_CL_rad * _DEG, '+.4f')} | "
                     f"{_f(row.static_margin_fixed)} ± {_f(row.static_margin_fixed_se, '.2g')} | {ci} |")
        if has_free:
            mrow = marg["free"].loc[row.series] if row.series in marg["free"].index else None
            ci = "—" if mrow is None else f"{_f(mrow['K_ci95_lo'])} – {_f(mrow['K_ci95_hi'])}"
            line += (f" {_f(row.dCH_dCL, '+.5f')} ± {_f(se('free', row.series, row.dCH_dCL_se), '.2g')} | "
                     f"{_f(row.static_margin_free)} ± {_f(row.static_margin_free_se, '.2g')} | {ci} |")
        rows.append(line)
    return rows


def _failure_rows(failures: Sequence) -> list[str]:
    dicts = [f if isinstance(f, Mapping) else {"failure": f} for f in failures]
    keys: list[str] = []
    for d in dicts:
        keys += [k for k in d if k not in keys]
    rows = ["| " + " | ".join(map(_cell, keys)) + " |", "|" + " --- |" * len(keys)]
    for d in dicts:
        rows.append("| " + " | ".join(_cell(_value_text(d.get(k))) for k in keys) + " |")
    return rows


def _extras_section(extras: Mapping) -> list[str]:
    """"Beyond the book": neutral point against C_L, the tab-angle-to-trim test, power on vs glide."""
    L = ["## Beyond the book", ""]
    vs = extras.get("np_vs_CL")
    if vs:
        L += ["**Controls-fixed neutral point against C_L** (from the local slopes of each series' quadratic "
              "fit; only C_L covered by every series):", "",
              "| C_L | h_n | 95 % CI | se |", "| --- | --- | --- | --- |"]
        for row in vs:
            L.append(f"| {row['CL']:.3f} | {_f(row['h_n'])} | {_f(row['ci95_lo'])}–{_f(row['ci95_hi'])} | "
                     f"{_f(row['se'])} |")
        L.append("")
    tab = extras.get("tab")
    if tab:
        L += [f"**Tab angle to trim** (re-trimmed to zero stick force at each speed, eq 3.28): controls-free "
              f"neutral point from dβ_η/dC_L = {_f(tab['h'])} (95 % CI {_f(tab['ci95'][0])}–{_f(tab['ci95'][1])}), "
              "beside the stick-force result above.", ""]
    ss = extras.get("speed_stability")
    if ss:
        L += _speed_stability_section(ss, extras.get("speed_stability_expectation"))
        if _speed_figure_drawn(ss):
            L += [f"![Stick force against speed]({FIGURE_FILES['speed_stability']})", ""]
    glide = extras.get("glide")
    if glide:
        L += ["**Power on against glide** (the same plan flown at idle):", "",
              "| test | power on (level-flight throttle held) | glide (idle) | difference |", "| --- | --- | --- | --- |"]
        for key, label in (("fixed", "h_n"), ("free", "h_n'")):
            on, off = glide.get(f"power_{key}"), glide.get(f"glide_{key}")
            if on is not None and off is not None:
                L.append(f"| {label} | {_f(on)} | {_f(off)} | {_signed(on - off)} |")
        L += ["", "With power held the thrust-line moment and the slipstream over the tail move the neutral "
              "points; gliding removes them (Cook §3.3).", ""]
    return L if len(L) > 2 else []


def static_markdown(result: StaticResult, points: pd.DataFrame, geometry: StaticGeometry, *, title: str,
                    conditions: Mapping, truth: Mapping | None = None, failures: Sequence | None = None,
                    notes: Sequence[str] = (), figure_files: Mapping[str, str] | None = None,
                    extras: Mapping | None = None) -> str:
    """The report as Markdown text (see :func:`write_static_report`)."""
    figure_files = dict(figure_files or {})
    truth_srcs = _truth_sources(truth)
    pts = _test_points(points, geometry)
    L = [f"# {title}", ""]
    summary = []
    for which, r in (("fixed", result.fixed), ("free", result.free)):
        if r is not None:
            ci = f"95 % CI {_f(r.ci95[0])}–{_f(r.ci95[1])}" if r.bounded else f"interval {r.ci_kind}"
            summary.append(f"{_NP_TEXT[which]} = **{_f(r.h_n)} c̄** ({ci}, fractions of c̄)")
    L += ["Static longitudinal stability from stabilised trim points (M. V. Cook, *Flight Dynamics Principles*, "
          "§3.3, Examples 3.2 and 3.3): " + ("; ".join(summary) if summary else "no neutral point") + ".", ""]
    concl = []
    for which, r, K in (("fixed", result.fixed, "K_n"), ("free", result.free, "K_n'")):
        if r is None or not math.isfinite(r.h_n):
            continue
        m = r.margins.sort_values("h")
        ks = m["K"].to_numpy(float)
        concl.append(f"the controls-{which} static margin {K} = {_NP_TEXT[which]} − h is "
                     + ", ".join(f"{k:+.3f}" for k in ks) + " c̄ at h = " + ", ".join(f"{h:.3f}" for h in m["h"])
                     + (" (stable at every tested cg)" if np.all(ks > 0) else
                        " (not positive at every tested cg: unstable aft of " + f"{_NP_TEXT[which]})"))
    if concl:
        txt = "; ".join(concl)
        L += ["**Conclusions.** " + txt[0].upper() + txt[1:] + ".", ""]

    L += ["## Test conditions", "", "| condition | value |", "| --- | --- |"]
    for k, v in conditions.items():
        L.append(f"| {_cell(k)} | {_cell(_value_text(v))} |")
    if geometry.name and not any(str(k).lower() in ("aircraft", "aeroplane", "airplane") for k in conditions):
        L.append(f"| aircraft (geometry) | {_cell(geometry.name)} |")
    if geometry.h_reference and not any("reference" in str(k).lower() for k in conditions):
        L.append(f"| h reference | {_cell(geometry.h_reference)} |")
    geo = f"S = {geometry.S_m2:.4g} m², c̄ = {geometry.cbar_m:.4g} m"
    if geometry.has_elevator:
        geo += (f", S_η = {geometry.S_e_m2:.4g} m², c̄_η = {geometry.cbar_e_m:.4g} m, "
                f"g_η = {geometry.gearing_rad_m:.4g} rad/m")
    L.append(f"| reduction geometry | {_cell(geo)} |")
    cgs = sorted(pts.groupby("series")["cg_h"].mean())
    L.append(f"| test points | {len(pts)} at {len(cgs)} cg positions (h = {', '.join(f'{h:.3f}' for h in cgs)}) |")
    L.append(f"| C_L range | {pts['CL'].min():.3f} – {pts['CL'].max():.3f} |")
    L.append("")

    L += ["## Neutral points", ""]
    L += _np_rows(result, truth_srcs)
    L.append("")
    if truth and truth.get("explanation"):
        L += [f"Truth: {truth['explanation']}", ""]
    elif truth_srcs:
        L += [("Truth: the neutral points the model was built with or evaluated at, beside the flight-test "
               "result; *result − truth* in fractions of c̄."), ""]
    for which, r in (("fixed", result.fixed), ("free", result.free)):
        if r is None:
            why = _why_no_test(which, points, geometry)
            figs = "3.12 and 3.13" if which == "free" else "3.10 and 3.11"
            L += [(f"**Controls {'free' if which == 'free' else 'fixed'}: not reduced.** {why[0].upper()}{why[1:]} "
                   f"Figures {figs} are not drawn."), ""]

    L += _points_table(points, geometry)
    L += ["## Trim slopes and static margins per cg", "",
          ("Slopes ± the standard errors the neutral-point fit weighs them with (the trim curves' residual scatter "
           "pooled over the series, as Fig 3.11's bars; results.json also gives each series' own-scatter one); "
           "margins ± the neutral point's standard "
           "error (h taken as exact), with the 95 % interval that follows from the Fieller interval of the neutral "
           "point. A stable aircraft has dη/dC_L < 0 (Cook eq 3.20) and dC_H/dC_L > 0 (eq 3.31)."), ""]
    L += _cg_rows(result)
    L.append("")

    L += ["## What the figures show", ""]
    for para in _reading(result, points):
        L += [para, ""]

    L += ["## Warnings", ""]
    warns = list(dict.fromkeys(result.warnings)) + report_warnings(result, points)
    L += [f"- {_cell(w)}" for w in warns] if warns else ["None: every check of the reduction passed."]
    L.append("")
    L += ["## Failures", ""]
    if failures:
        L += [f"{len(failures)} test point(s) or trims failed and are not in the table:", ""]
        L += _failure_rows(failures)
    else:
        L.append("None." if failures is not None else "None reported.")
    L.append("")
    if notes:
        L += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    if extras:
        L += _extras_section(extras)

    L += ["## Figures", ""]
    captions = {
        "eta_vs_CL": "Fig 3.10 — elevator angle to trim against C_L per cg: points and fitted straight lines "
                     "(η positive trailing edge down).",
        "slope_vs_h": "Fig 3.11 — dη/dC_L against h (± 1 se per cg), the weighted line extrapolated to zero slope "
                      "with its 95 % confidence band; h_n and its Fieller interval on the zero axis.",
        "CH_vs_CL": "Fig 3.12 — hinge-moment coefficient to trim against C_L per cg (and the measured stick force, "
                    "positive pull).",
        "CH_slope_vs_h": "Fig 3.13 — dC_H/dC_L against h extrapolated to zero at h_n', with its 95 % band and "
                         "Fieller interval.",
    }
    for key, cap in captions.items():
        if key in figure_files:
            L += [f"![{cap.split(' — ')[0]}]({figure_files[key]})", "", cap, ""]
    for which, figs in (("fixed", "3.10 and 3.11 (controls fixed)"), ("free", "3.12 and 3.13 (controls free)")):
        if getattr(result, which) is None:
            L += [f"Figures {figs} are not drawn: {_why_no_test(which, points, geometry)}", ""]

    L += ["## Method", "", result.method, "",
          "Files: `results.json` (the numbers), `points.csv` (the point table, with C_L"
          + (", C_H" if "hinge_moment_coeff" in pts.columns else "") + " and q per point).", ""]
    return "\n".join(L)


# ------------------------------------------------------------------------------------------------
# the report

def write_static_report(result: StaticResult, points: pd.DataFrame, geometry: StaticGeometry, out_dir, *, title: str,
                        conditions: dict, truth: dict | None = None, failures: list | None = None,
                        notes: list[str] = (), extras: dict | None = None) -> dict:
    """Write the static-stability report: Markdown, JSON, the point table and Cook's Figs 3.10-3.13.

    Parameters
    ----------
    result : StaticResult
        From :func:`lab.static.reduction.reduce_static`.
    points : pandas.DataFrame
        The table of stabilised test points it was reduced from.
    geometry : StaticGeometry
        The geometry it was reduced with.
    out_dir : str or os.PathLike
        Directory to write into (created).
    title : str
        The report's heading.
    conditions : dict
        Test conditions to tabulate (aircraft, altitude, weight, speeds, power rule, noise,
        turbulence and friction settings, h reference ...), values as they should read.
    truth : dict, optional
        Known neutral points to set beside the result, e.g. ``{"design": {"h_n": .., "h_n_free": ..},
        "frozen_state": {"h_n": .., "h_n_free": .. or None}, "explanation": "text"}`` (any subset;
        every entry holding ``h_n`` / ``h_n_free`` becomes a column). None for real data.
    failures : list, optional
        Test points or trims that failed (dicts, e.g. a campaign's ``failures``).
    notes : list of str
        Free text appended to the report.

    Returns
    -------
    dict
        ``{"report": README.md, "results": results.json, "points": points.csv, "figures": [PNG paths]}``
        (paths as strings). ``fig_3_12`` and ``fig_3_13`` only when the controls-free test was
        reduced (``result.free``); the README then says why they are missing.

    Notes
    -----
    Every file is written atomically (:mod:`lab.io`). Figures are headless (Agg), 110 dpi.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures: list[str] = []
    files: dict[str, str] = {}
    if result.fixed is not None and result.fits_fixed:
        plot_elevator_to_trim(result, out / FIGURE_FILES["eta_vs_CL"])
        plot_slope_vs_h(result.fixed, out / FIGURE_FILES["slope_vs_h"], which="fixed", truth=truth)
        files["eta_vs_CL"] = FIGURE_FILES["eta_vs_CL"]
        files["slope_vs_h"] = FIGURE_FILES["slope_vs_h"]
    if result.free is not None and result.fits_free:
        plot_hinge_moment_to_trim(result, points, geometry, out / FIGURE_FILES["CH_vs_CL"])
        plot_slope_vs_h(result.free, out / FIGURE_FILES["CH_slope_vs_h"], which="free", truth=truth)
        files["CH_vs_CL"] = FIGURE_FILES["CH_vs_CL"]
        files["CH_slope_vs_h"] = FIGURE_FILES["CH_slope_vs_h"]
    if extras and _speed_figure_drawn(extras.get("speed_stability")):
        plot_stick_force_vs_speed(points, extras["speed_stability"], out / FIGURE_FILES["speed_stability"])
        files["speed_stability"] = FIGURE_FILES["speed_stability"]
    figures = [str(out / name) for name in files.values()]

    # the point table, with the per-point coefficients the reduction formed
    table = points.copy()
    try:
        pts = prepare_points(points)
        if "CL" not in table.columns:
            table["CL"] = lift_coefficient(pts, geometry)
        if ("hinge_moment_coeff" not in table.columns and "stick_force_N" in pts.columns
                and np.isfinite(pts["stick_force_N"].to_numpy(float)).any() and geometry.has_elevator):
            table["hinge_moment_coeff"] = hinge_moment_coefficient(pts, geometry)
        if "q_Pa" not in table.columns:
            table["q_Pa"] = dynamic_pressure_Pa(pts)
    except Exception:          # noqa: BLE001 - the table is written as given if it cannot be extended
        table = points.copy()
    points_path = out / "points.csv"
    atomic_write_text(points_path, table.to_csv(index=False))

    differences = {}
    for lab, src in _truth_sources(truth):
        d = {}
        for which, r in (("fixed", result.fixed), ("free", result.free)):
            v = _truth_value(src, which)
            if r is not None and v is not None:
                d[_TRUTH_KEY[which]] = r.h_n - v
        differences[lab.replace(" ", "_")] = d
    doc = {"title": title, **result.to_dict(),
           "detail": {w: (r.describe() if r is not None else None) for w, r in (("fixed", result.fixed),
                                                                                  ("free", result.free))},
           "free_not_reduced": None if result.free is not None else _why_no_test("free", points, geometry),
           "truth": truth, "result_minus_truth": differences, "conditions": conditions,
           "geometry": geometry.to_dict(), "failures": list(failures) if failures is not None else None,
           "notes": list(notes), "figures": list(files.values()), "extras": extras}
    results_path = out / "results.json"
    atomic_write_text(results_path, json.dumps(_jsonable(doc), indent=2, allow_nan=False, ensure_ascii=False) + "\n")

    md = static_markdown(result, points, geometry, title=title, conditions=conditions, truth=truth,
                         failures=failures, notes=notes, figure_files=files, extras=extras)
    report_path = out / "README.md"
    atomic_write_text(report_path, md)
    written = {"report": str(report_path), "results": str(results_path), "points": str(points_path),
               "figures": figures}
    record_outputs(out, written, writer="static")      # an earlier run's figures not drawn now go
    return written
