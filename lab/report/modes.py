"""The mode-identification flight-test report: every mode's estimates beside the truth, with figures.

Draws a :class:`lab.modes.campaign.ModesOutcome` (it flies nothing and fits nothing new: every
curve, root and interval comes from the outcome's records and identification results). Per mode:

* a table *method | estimate ± half-width (95 % CI) | truth | error* — ω_n [rad/s] and ζ [-]
  for the short period, phugoid and Dutch roll; the time constant T [s] for the roll subsidence;
  the root λ [1/s] (positive = divergent) for the spiral — and for the phugoid Lanchester's
  approximation (Cook 6.26-6.27) beside it;
* the manoeuvre flown, the free-response segment the modal fit used, every method that failed
  and why, and a prominent note where a control system (yaw damper) makes the linearised truth
  differ from the flown aircraft (``truth_mismatch_expected``);
* a time history (:func:`plot_time_history`): the input, the measured characteristic channels
  with the modal fit and the output-error model response overlaid, and the residuals;
* a Bode plot (:func:`plot_bode`) for modes identified from a frequency sweep: measured response
  and coherence with the fitted low-order equivalent system;

and one s-plane pole map (:func:`plot_pole_map`) of every identified root with its 95 % interval
and the truth eigenvalue, with zoomed panels for the slow modes near the origin.

Angles and rates are *displayed* in degrees (deg, deg/s); every identified quantity is in SI
(rad/s, s, 1/s). Headless (matplotlib Agg, ``Figure`` + ``FigureCanvasAgg``); every file is written
atomically (:mod:`lab.io`).
"""
from __future__ import annotations

import json
import math
import posixpath
import textwrap
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..ident.budget import budget_text
from ..modes.flying_qualities import CAP_KEY
from ..ident.pipeline import PREFERENCE
from ..io import atomic_path, atomic_write_text, record_outputs
from ..io import jsonable as _jsonable

__all__ = [
    "MODE_TITLES",
    "plot_flying_qualities",
    "flying_qualities_panels",
    "flying_qualities_rows",
    "figure_files",
    "modes_markdown",
    "modes_markdown_section",
    "modes_results",
    "plot_bode",
    "plot_pole_map",
    "plot_time_history",
    "write_modes_figures",
    "write_modes_report",
]

_DEG = 180.0 / math.pi
_DPI = 110

# big, readable-at-a-glance fonts (applied per figure, the global rcParams are left alone)
_RC = {"font.size": 13, "axes.titlesize": 14, "axes.labelsize": 13.5, "xtick.labelsize": 12,
       "ytick.labelsize": 12, "legend.fontsize": 11, "lines.linewidth": 2.0, "lines.markersize": 8,
       "axes.grid": True, "grid.alpha": 0.35, "axes.axisbelow": True}

MODE_TITLES = {"short_period": "Short period", "phugoid": "Phugoid", "dutch_roll": "Dutch roll",
               "roll": "Roll subsidence", "spiral": "Spiral"}
_MODE_ORDER = ("short_period", "phugoid", "dutch_roll", "roll", "spiral")
_LONGITUDINAL = ("short_period", "phugoid")
_LATERAL = ("dutch_roll", "roll", "spiral")
_SLOW = ("phugoid", "spiral")
_MODE_COLORS = {"short_period": "#1f77b4", "phugoid": "#2ca02c", "dutch_roll": "#d62728", "roll": "#9467bd",
                "spiral": "#ff7f0e"}

_METHOD_ORDER = PREFERENCE          # tables list the methods in the order the estimate is chosen
_METHOD_NAMES = {"modal": "modal (free response)", "equation_error": "equation error",
                 "instrumental_variable": "instrumental variables",
                 "output_error": "output error", "frequency": "frequency domain (sweep)", "all": "all methods"}
_METHOD_STYLE = {"modal": ("o", "#d62728"), "equation_error": ("s", "#2ca02c"),
                 "output_error": ("D", "#1f77b4"), "frequency": ("^", "#9467bd"),
                 "instrumental_variable": ("v", "#8c564b")}

#: Channels drawn in a mode's time history beside the modal ones (where the record has them).
_EXTRA_CHANNELS = {"phugoid": ["u_m_s"], "dutch_roll": ["p_rad_s"]}
_FALLBACK_MODAL_CHANNELS = {"short_period": ["q_rad_s", "alpha_rad"], "phugoid": ["theta_rad"],
                            "dutch_roll": ["r_rad_s"], "roll": ["p_rad_s"], "spiral": ["phi_rad"]}

#: channel -> (label, display scale, display unit)
_CHANNEL_DISPLAY = {
    "q_rad_s": ("pitch rate q", _DEG, "deg/s"), "p_rad_s": ("roll rate p", _DEG, "deg/s"),
    "r_rad_s": ("yaw rate r", _DEG, "deg/s"), "alpha_rad": ("angle of attack α", _DEG, "deg"),
    "beta_rad": ("sideslip β", _DEG, "deg"), "theta_rad": ("pitch attitude θ", _DEG, "deg"),
    "phi_rad": ("bank angle φ", _DEG, "deg"), "psi_rad": ("heading ψ", _DEG, "deg"),
    "u_m_s": ("axial velocity u", 1.0, "m/s"), "v_m_s": ("side velocity v", 1.0, "m/s"),
    "w_m_s": ("normal velocity w", 1.0, "m/s"), "V_tas_m_s": ("true airspeed", 1.0, "m/s"),
    "h_m": ("height h", 1.0, "m"), "elevator_rad": ("elevator η", _DEG, "deg"),
    "aileron_rad": ("aileron ξ", _DEG, "deg"), "rudder_rad": ("rudder ζ", _DEG, "deg"),
    "throttle": ("throttle", 1.0, "-"),
}
_SYMBOL = {"elevator_rad": "η", "aileron_rad": "ξ", "rudder_rad": "ζ", "q_rad_s": "q", "p_rad_s": "p",
           "r_rad_s": "r", "alpha_rad": "α", "beta_rad": "β", "theta_rad": "θ", "phi_rad": "φ", "u_m_s": "u"}


# ------------------------------------------------------------------------------------------------
# small helpers

def _float(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _f(x, fmt: str = ".4g") -> str:
    """A number for the report ("—" for None or NaN)."""
    if x is None:
        return "—"
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(v):
        return "—" if math.isnan(v) else ("+∞" if v > 0 else "−∞")
    return format(v, fmt)


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _display(channel: str) -> tuple[str, float, str]:
    if channel in _CHANNEL_DISPLAY:
        return _CHANNEL_DISPLAY[channel]
    if channel.endswith("_rad_s"):
        return channel[:-6], _DEG, "deg/s"
    if channel.endswith("_rad"):
        return channel[:-4], _DEG, "deg"
    if channel.endswith("_m_s"):
        return channel[:-4], 1.0, "m/s"
    return channel, 1.0, "-"


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=_DPI, format="png")
    return path


def _summary(est) -> dict:
    """An estimate in the common summary shape (a frequency-domain ``fit.to_dict()`` holds it under
    ``identified``; its cost and form are kept beside it)."""
    if not isinstance(est, Mapping):
        return {}
    if isinstance(est.get("identified"), Mapping):
        out = dict(est["identified"])
        for k in ("form", "cost", "good_fit", "tau_s", "band_rad_s", "eigenvalue_re_im_1_s"):
            if k in est and k not in out:
                out[k] = est[k]
        return out
    return dict(est)


def _methods_in_order(estimates: Mapping) -> list[str]:
    keys = list(estimates)
    return sorted(keys, key=lambda k: (_METHOD_ORDER.index(k) if k in _METHOD_ORDER else len(_METHOD_ORDER), k))


def _primary(mt) -> str | None:
    try:
        from ..ident.pipeline import primary_method
        return primary_method({k: _summary(v) for k, v in _estimates(mt).items()}, mode=getattr(mt, "mode", None),
                              turbulent=bool(getattr(mt, "turbulent", False)))
    except Exception:          # noqa: BLE001
        est = _estimates(mt)
        return next((m for m in _METHOD_ORDER if m in est), next(iter(est), None))


def _estimates(mt) -> dict:
    try:
        return dict(mt.estimates)
    except Exception:          # noqa: BLE001 - a hand-built test without identification objects
        return {}


def _failures(mt) -> dict:
    try:
        return dict(mt.failures)
    except Exception:          # noqa: BLE001
        return {"all": mt.failure} if getattr(mt, "failure", None) else {}


def _result(ident, key):
    """The method's fitted result, if the method gave an estimate (review: the Jetstream spiral's
    output-error model was drawn while the report listed that method under its failures)."""
    if ident is None:
        return None
    try:
        estimates = getattr(ident, "estimates", None)
        if estimates is not None and key not in estimates:
            return None
        return ident.results.get(key)
    except AttributeError:
        return None


# ------------------------------------------------------------------------------------------------
# quantities per mode: (key, symbol, unit, ci key, relative error?)

def _quantities(mode: str) -> list[tuple[str, str, str, str, bool]]:
    if mode == "roll":
        return [("time_constant_s", "T_R", "s", "time_constant_ci95", True)]
    if mode == "spiral":
        return [("eigenvalue_1_s", "λ_s", "1/s", "eigenvalue_ci95", False)]
    return [("wn_rad_s", "ω_n", "rad/s", "wn_ci95", True), ("zeta", "ζ", "-", "zeta_ci95", False)]


def _eigenvalue_of(mode: str, est: Mapping) -> complex | None:
    """The root λ [1/s] (Im ≥ 0) of an estimate in the summary shape."""
    if mode in ("roll", "spiral"):
        lam = _float(est.get("eigenvalue_1_s"))
        if lam is None:
            T = _float(est.get("time_constant_s"))
            lam = -1.0 / T if T else None
        return None if lam is None else complex(lam, 0.0)
    wn, z = _float(est.get("wn_rad_s")), _float(est.get("zeta"))
    if wn is None or z is None:
        return None
    return complex(-z * wn, wn * math.sqrt(max(1.0 - z * z, 0.0)))


def _eigenvalue_box(mode: str, est: Mapping) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """((Re lo, Re hi), (Im lo, Im hi)) of the root from the 95 % intervals (the corners of the
    ω_n × ζ box; Re λ = −ζ ω_n and Im λ = ω_n √(1 − ζ²) are monotonic in each)."""
    if mode == "spiral":
        ci = est.get("eigenvalue_ci95")
        if ci and _float(ci[0]) is not None and _float(ci[1]) is not None:
            return (min(ci), max(ci)), (0.0, 0.0)
        return None
    if mode == "roll":
        ci = est.get("time_constant_ci95")
        if ci and all(_float(c) not in (None, 0.0) for c in ci):
            re = sorted((-1.0 / float(ci[0]), -1.0 / float(ci[1])))
            return (re[0], re[1]), (0.0, 0.0)
        return None
    wci, zci = est.get("wn_ci95"), est.get("zeta_ci95")
    if not (wci and zci) or any(_float(c) is None for c in (*wci, *zci)):
        return None
    res, ims = [], []
    for w in wci:
        for z in zci:
            w, z = float(w), float(z)
            res.append(-z * w)
            ims.append(w * math.sqrt(max(1.0 - z * z, 0.0)))
    return (min(res), max(res)), (min(ims), max(ims))


def _truth_eigenvalue(mt) -> complex | None:
    ev = (mt.truth or {}).get("eigenvalue_re_im_1_s")
    if ev is None:
        return None
    if isinstance(ev, complex):
        return complex(ev.real, abs(ev.imag))
    try:
        return complex(float(ev[0]), abs(float(ev[1])))
    except (TypeError, ValueError, IndexError):
        return None


# ------------------------------------------------------------------------------------------------
# figure 1: time history

def _input_channels(mt) -> list[str]:
    rec = mt.record
    out = []
    for inp in (mt.manoeuvre or {}).get("inputs", []):
        ch = str(inp.get("channel", ""))
        for cand in (ch, f"{ch}_rad"):
            if rec is not None and cand in rec and cand not in out:
                out.append(cand)
                break
    return out


def _oe_series(oe, channel: str):
    """(t, model, residual) of an output-error result for ``channel`` (absolute values), or None."""
    try:
        outputs = list(oe.outputs)
        chans = dict(oe.channels)
        trim = dict(oe.trim)
        t = np.asarray(oe.t_s, float)
        ym = np.asarray(oe.y_model, float)
        yv = np.asarray(oe.y_measured, float)
    except (AttributeError, TypeError, ValueError):
        return None
    for i, name in enumerate(outputs):
        if chans.get(name, name) == channel or name == channel:
            ref = float(trim.get(channel, trim.get(name, 0.0)))
            return t, ref + ym[:, i], yv[:, i] - ym[:, i]
    return None


#: In turbulence a derivative model simulated from the inputs alone wanders away from the record
#: (the gusts drive the aircraft, not the inputs), so it is re-started from the measured state
#: every this many of the mode's characteristic times (the period, or the time constant of a real
#: root; at least 2 s, at most 20 s).
RESTART_PERIODS = 0.5
RESTART_LIMITS_S = (2.0, 20.0)


def restart_interval_s(mode: str, res) -> float | None:
    """The re-start interval [s] for ``mode`` from the identified root (None when there is none)."""
    from lab.ident.equation_error import find_mode

    try:
        lam = complex(find_mode(res.modes, mode).eigenvalue)
    except (AttributeError, KeyError, TypeError, ValueError):      # no such mode: the inputs alone
        return None
    if not (math.isfinite(lam.real) and math.isfinite(lam.imag)) or lam == 0:
        return None
    char = 2 * math.pi / abs(lam.imag) if lam.imag else 1.0 / abs(lam.real)
    lo, hi = RESTART_LIMITS_S
    return float(min(max(RESTART_PERIODS * char, lo), hi))


def _ee_series(res, rec, channel: str, restart_s: float | None = None, starts_s=()):
    """(t, model, residual) of an equation-error / instrumental-variable model simulated from the
    record's inputs for the state ``channel``: from a zero initial perturbation, or (``restart_s``)
    re-started from the measured state every ``restart_s`` seconds and at each of ``starts_s``
    (the modal segments' starts; a NaN at each re-start, so the pieces are drawn apart). None
    when the result lacks what that needs or the simulation diverges."""
    from lab.ident.output_error import discretise, simulate_discrete

    try:
        states, inputs = list(res.states), list(res.inputs)
        chans, trim = dict(res.channels), dict(res.trim)
        A, B = np.asarray(res.model.A, float), np.asarray(res.model.B, float)
        state_ch = [chans.get(st, st) for st in states]
        i = state_ch.index(channel)
        t = np.asarray(rec.t_s, float)
        U = np.column_stack([np.asarray(rec[chans[u]], float) - float(trim[chans[u]]) for u in inputs])
        y_meas = np.asarray(rec[channel], float)
        ref = float(trim[channel])
        Xm = (np.column_stack([np.asarray(rec[c], float) - float(trim[c]) for c in state_ch])
              if restart_s is not None else None)
    except (AttributeError, TypeError, ValueError, KeyError, IndexError):
        if restart_s is None:
            return None
        return _ee_series(res, rec, channel)       # a state not recorded: from the inputs alone
    if t.size < 2:
        return None
    with np.errstate(all="ignore"):
        Phi, G0, G1 = discretise(A, B, float(t[1] - t[0]), "zoh")
        if Xm is None:
            y = ref + simulate_discrete(Phi, G0, G1, U, np.zeros(A.shape[0]))[:, i]
        else:
            n = max(int(round(restart_s / float(t[1] - t[0]))), 2)
            marks = sorted({int(k) for k in np.searchsorted(t, [float(x) for x in starts_s]) if 0 < k < t.size - 1}
                           | {0})
            ks = []
            for a, b in zip(marks, marks[1:] + [t.size]):
                ks += list(range(a, b, n))
            y = np.full(t.size, np.nan)
            for k0, k1 in zip(ks, ks[1:] + [t.size]):
                x0 = Xm[k0]
                if not np.all(np.isfinite(x0)):
                    continue
                y[k0 + 1:k1] = ref + simulate_discrete(Phi, G0, G1, U[k0:k1], x0)[1:, i]
    span = float(np.ptp(y_meas[np.isfinite(y_meas)])) if np.any(np.isfinite(y_meas)) else 1.0
    finite = np.isfinite(y)
    if (not np.any(finite) or (Xm is None and not np.all(finite))
            or np.max(np.abs(y[finite] - ref)) > 20 * (span or 1.0)):
        return None                                   # an unstable estimate diverges: nothing to draw
    return t, y, y_meas - y


_EE_MODEL_NAMES = {"instrumental_variable": "instrumental-variable", "equation_error": "equation-error"}


def _turbulent_model(mt) -> str | None:
    """In turbulence, the equation-error-type result drawn over the record: the reported one
    (the phugoid's least squares, the others' instrumental variables), or instrumental variables
    when the reported estimate is another method's (the spiral's modal fit)."""
    ident = mt.identification
    if not getattr(ident, "turbulent", False):
        return None
    key = getattr(mt, "identified_by", None)
    if key in _EE_MODEL_NAMES and _result(ident, key) is not None:
        return key
    return "instrumental_variable" if _result(ident, "instrumental_variable") is not None else None


def _legend_above_data(ax, *, ncol: int = 1, fontsize=None, headroom: float = 0.45) -> None:
    """The legend in a band of head-room added above the data, so it covers no trace (review: the q and
    p panels' legends hid the peaks)."""
    lo, hi = ax.get_ylim()
    n_rows = -(-len([ln for ln in ax.get_lines() if not str(ln.get_label()).startswith("_")]) // max(ncol, 1))
    ax.set_ylim(lo, hi + (hi - lo) * headroom * max(1, n_rows) / 2.0)
    ax.legend(loc="upper right", framealpha=0.9, ncol=ncol, fontsize=fontsize)


def _time_window(t, rec, inputs, seg) -> tuple[float, float]:
    """The time axis's span: the whole record, or, when the identification used well under it (a
    user's long record: review, a 2 s short period squashed into the first sixth of 30 s), the input
    and the segment with a margin each side."""
    t0, t1 = float(t[0]), float(t[-1])
    lo = seg.get("start_s")
    hi = seg.get("end_s")
    if seg.get("windows_s"):
        lo, hi = seg["windows_s"][0][0], seg["windows_s"][-1][1]
    if lo is None or hi is None:
        return t0, t1
    lo, hi = float(lo), float(hi)
    for ch in inputs:
        x = np.asarray(rec[ch], float)
        moved = np.flatnonzero(np.abs(x - x[0]) > 1e-3 * max(1e-9, float(np.nanmax(np.abs(x - x[0])))))
        if moved.size:
            lo = min(lo, float(t[moved[0]]))
    span = hi - lo
    if span <= 0 or span > 0.6 * (t1 - t0):
        return t0, t1
    return max(t0, lo - 0.15 * span), min(t1, hi + 0.15 * span)


def plot_time_history(mt, path, *, title: str | None = None) -> Path:
    """One mode's record: input, measured characteristic channels with the modal fit and the
    output-error model response overlaid (modal segment shaded), and the residuals below. In
    turbulence the reported equation-error-type model (:func:`_turbulent_model`) is drawn instead
    of output error's, re-started from the measured state at each segment start and every
    :func:`restart_interval_s` (half the mode's period or time constant, 2-20 s): from the inputs
    alone it would drift with the gusts' part of the response."""
    rec = mt.record
    if rec is None:
        raise ValueError(f"the {mt.mode} has no record to draw")
    ident = mt.identification
    modal = _result(ident, "modal")
    oe = _result(ident, "output_error")
    ee_key = _turbulent_model(mt)
    ee_res = _result(ident, ee_key) if ee_key else None
    if ee_res is not None:
        what = _EE_MODEL_NAMES[ee_key]
        restart = restart_interval_s(mt.mode, ee_res)
        try:
            chans_ee = dict(ee_res.channels)
            if not all(chans_ee.get(st, st) in rec for st in ee_res.states):
                restart = None                        # a state not recorded: the inputs alone
        except (AttributeError, TypeError, ValueError):
            restart = None
        seg0 = (ident.segment if ident is not None else None) or {}
        starts = ([a for a, _ in (seg0.get("windows_s") or [])]
                  or ([seg0["start_s"]] if seg0.get("start_s") is not None else []))
        series = lambda ch: _ee_series(ee_res, rec, ch, restart, starts)      # noqa: E731
        model_label = (f"{what} model (from the measured state every {restart:.2g} s)" if restart
                       else f"{what} model (inputs only)")
        model_resid = what
    else:
        series, model_label, model_resid = (lambda ch: _oe_series(oe, ch) if oe is not None else None), \
            "output-error model" + ("" if getattr(oe, "converged", True) else " (NOT converged)"), "output error"
    mode_channels = list(getattr(modal, "channels", None) or _FALLBACK_MODAL_CHANNELS.get(mt.mode, []))
    chans = [c for c in mode_channels + _EXTRA_CHANNELS.get(mt.mode, []) if c in rec]
    chans = list(dict.fromkeys(chans))
    inputs = _input_channels(mt)
    char = getattr(modal, "characteristic_channel", None) or (mode_channels[0] if mode_channels else None)
    has_resid = ident is not None and (modal is not None or oe is not None or ee_res is not None) and char is not None
    t = np.asarray(rec.t_s, float)
    n_rows = (1 if inputs else 0) + len(chans) + (1 if has_resid else 0)
    heights = ([1.4] if inputs else []) + [2.2] * len(chans) + ([1.6] if has_resid else [])
    seg = (ident.segment if ident is not None else None) or {}
    with matplotlib.rc_context(_RC):
        fig_h = 1.9 * sum(heights) / 1.6 + 1.9
        fig = Figure(figsize=(11.5, fig_h))
        gs = fig.add_gridspec(n_rows, 1, height_ratios=heights, hspace=0.12)
        axes = []
        row = 0

        def new_ax():
            nonlocal row
            ax = fig.add_subplot(gs[row, 0], sharex=axes[0] if axes else None)
            axes.append(ax)
            row += 1
            return ax

        def shade(ax):
            for a, b in seg.get("windows_s") or ([(seg["start_s"], seg["end_s"])] if seg.get("start_s") is not None
                                                  and seg.get("end_s") is not None else []):
                ax.axvspan(a, b, color="#ffd54f", alpha=0.18, lw=0)

        if inputs:
            ax = new_ax()
            for i, ch in enumerate(inputs):
                _, sc, unit = _display(ch)
                ax.plot(t, np.asarray(rec[ch], float) * sc, color=("k", "#8c564b", "#7f7f7f")[i % 3], lw=1.8,
                        label=f"{_display(ch)[0]} [{unit}]")
            ax.set_ylabel(f"input\n[{_display(inputs[0])[2]}]")
            _legend_above_data(ax, ncol=len(inputs))
            shade(ax)
        for ch in chans:
            ax = new_ax()
            label, sc, unit = _display(ch)
            shade(ax)
            ax.plot(t, np.asarray(rec[ch], float) * sc, color="0.15", lw=1.6, label="measured")
            if modal is not None and ch in getattr(modal, "y_fit", {}):
                tm = np.asarray(modal.t_s, float)
                ar = "autoregression" in str((getattr(modal, "diagnostics", None) or {}).get("model", ""))
                ax.plot(tm, np.asarray(modal.y_fit[ch], float) * sc, color="#d62728", ls="--", lw=2.2,
                        marker="o" if ar else None, ms=4,
                        label="modal: one-step predictions of the interval means" if ar else "modal fit (all terms)")
                base = getattr(modal, "y_baseline", {}).get(ch)
                if ch in getattr(modal, "y_mode", {}) and base is not None:
                    ax.plot(tm, (np.asarray(modal.y_mode[ch], float) + np.asarray(base, float)) * sc, color="#ff7f0e",
                            ls=":", lw=2.0, label="modal: the mode alone (+ offset)")
            s = series(ch)
            if s is not None:
                ax.plot(s[0], s[1] * sc, color="#1f77b4", lw=1.6, alpha=0.9, label=model_label)
            ax.set_ylabel(f"{label}\n[{unit}]")
            many = len(ax.get_lines()) > 3
            _legend_above_data(ax, ncol=2 if len(ax.get_lines()) > 1 else 1, fontsize=10.5 if many else None)
        if has_resid:
            ax = new_ax()
            label, sc, unit = _display(char)
            shade(ax)
            # a long noisy record's residuals of two methods are the same noise drawn twice (review: red and
            # blue could not be told apart): each drawn faint as sampled, and its moving mean over a hundredth of
            # the record bold, which shows a misfit that the noise hides
            def resid(tr, r, color, name):
                r = np.asarray(r, float)
                n = max(1, len(r) // 100)
                rms = f"rms {np.sqrt(np.nanmean(r * r)):.3g} {unit}"
                if n < 5:
                    ax.plot(tr, r, color=color, lw=1.3, alpha=0.9, label=f"{name} ({rms})")
                    return
                ax.plot(tr, r, color=color, lw=0.8, alpha=0.3)
                k = np.ones(n) / n
                ax.plot(tr, np.convolve(np.nan_to_num(r), k, mode="same"), color=color, lw=2.2,
                        label=f"{name} ({rms}; bold: {n * float(np.median(np.diff(tr))):.2g} s mean)")

            if modal is not None and char in getattr(modal, "y_fit", {}) and char in getattr(modal, "y", {}):
                tm = np.asarray(modal.t_s, float)
                resid(tm, (np.asarray(modal.y[char], float) - np.asarray(modal.y_fit[char], float)) * sc, "#d62728",
                      "modal")
            s = series(char)
            if s is not None:
                resid(np.asarray(s[0], float), s[2] * sc, "#1f77b4", model_resid)
            ax.axhline(0.0, color="k", lw=0.8)
            ax.set_ylabel(f"residual {_SYMBOL.get(char, label)}\n[{unit}]")
            _legend_above_data(ax, ncol=2)
        for ax in axes[:-1]:
            ax.tick_params(labelbottom=False)
        if axes:
            axes[-1].set_xlabel("time t [s]")
            axes[0].set_xlim(*_time_window(t, rec, inputs, seg))
        name = MODE_TITLES.get(mt.mode, mt.mode)
        head = title or f"{name}: {(mt.manoeuvre or {}).get('description', 'record')}"
        if ident is None:
            head += "  (identification FAILED)"
        sub = ("measured and fitted" if ident is not None else "measured, no fit") + \
            " (angles and rates shown in degrees)"
        if seg.get("start_s") is not None:
            if seg.get("windows_s"):
                w = seg["windows_s"]
                sub += f"; shaded: the {len(w)} modal segments ({_time_span(w[0][0], w[-1][1])})"
            else:
                sub += f"; shaded: modal segment {_time_span(seg['start_s'], seg['end_s'])}"
        head = textwrap.fill(head, 100)              # long manoeuvre descriptions wrap, not clip
        axes[0].set_title(f"{head}\n{sub}", fontsize=13.5)
        fig.subplots_adjust(left=0.11, right=0.98, top=1.0 - (0.85 + 0.3 * head.count("\n")) / fig_h,
                            bottom=0.65 / fig_h)
        return _save(fig, Path(path))


# ------------------------------------------------------------------------------------------------
# figure 2: pole map

def _pole_points(tests, modes) -> list[dict]:
    """Per mode and method: the root, its interval box and the truth."""
    out = []
    for mt in tests:
        if mt.mode not in modes:
            continue
        for meth, est in _estimates(mt).items():
            s = _summary(est)
            lam = _eigenvalue_of(mt.mode, s)
            if lam is None:
                continue
            out.append({"mode": mt.mode, "method": meth, "lam": lam, "box": _eigenvalue_box(mt.mode, s)})
        tl = _truth_eigenvalue(mt)
        if tl is not None:
            out.append({"mode": mt.mode, "method": "truth", "lam": tl, "box": None})
    return out


#: Real roots are drawn staggered off the real axis by method (in units of ``stagger``), so that
#: estimates on top of each other stay legible.
_STAGGER = {"modal": 1, "output_error": 2, "equation_error": -1, "frequency": -2, "instrumental_variable": 3}


def _draw_poles(ax, pts, *, xlim=None, ylim=None) -> None:
    ax.axhline(0.0, color="k", lw=0.9)
    ax.axvline(0.0, color="k", lw=0.9)
    stagger = 0.045 * (ylim[1] - ylim[0]) if ylim is not None else 0.0
    staggered = False
    for p in pts:
        lam, color = p["lam"], _MODE_COLORS.get(p["mode"], "k")
        if lam.imag == 0.0 and p["method"] != "truth" and stagger:
            lam = complex(lam.real, _STAGGER.get(p["method"], 0) * stagger)
            staggered = True
        if p["method"] == "truth":
            ax.plot([lam.real], [lam.imag], ls="none", marker="*", ms=19, mfc="none", mec="k", mew=1.6, zorder=6)
            ax.plot([lam.real], [lam.imag], ls="none", marker="*", ms=17, mfc=color, mec="none", alpha=0.35,
                    zorder=5)
            continue
        marker, _ = _METHOD_STYLE.get(p["method"], ("o", "k"))
        xerr = yerr = None
        if p["box"] is not None:
            (r0, r1), (i0, i1) = p["box"]
            xerr = [[max(lam.real - r0, 0.0)], [max(r1 - lam.real, 0.0)]]
            if i1 > i0:
                yerr = [[max(lam.imag - i0, 0.0)], [max(i1 - lam.imag, 0.0)]]
        ax.errorbar([lam.real], [lam.imag], xerr=xerr, yerr=yerr, ls="none", marker=marker, ms=8, color=color,
                    mec="k", mew=0.7, capsize=4, elinewidth=1.6, zorder=7)
    if xlim is not None:
        ax.set_xlim(*xlim)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if staggered:
        ax.text(0.02, 0.98, "real roots drawn off the axis by method, for legibility", transform=ax.transAxes,
                fontsize=10, color="0.3", va="top", ha="left")
    ax.set_xlabel("Re λ [1/s]")
    ax.set_ylabel("Im λ [rad/s]")


def _span(values, pad_frac=0.12, min_span=1e-3, include_zero=True):
    v = [float(x) for x in values if x is not None and math.isfinite(x)]
    if include_zero:
        v.append(0.0)
    lo, hi = min(v), max(v)
    span = max(hi - lo, min_span)
    return lo - pad_frac * span, hi + pad_frac * span


def _limits(pts, part: str, *, min_span: float, reach: float = 0.6, include_zero: bool = True, pad_frac=0.12):
    """Axis limits for the roots' ``part`` ("re" or "im"): the roots (and zero) padded, widened to
    the intervals only up to ``reach`` times the roots' own span on each side, so that one very
    wide interval does not squash every root into a corner. Returns (lo, hi, clipped): ``clipped``
    when an interval runs past the limits."""
    vals = [p["lam"].real if part == "re" else p["lam"].imag for p in pts]
    lo, hi = _span(vals, pad_frac=pad_frac, min_span=min_span, include_zero=include_zero)
    ends = [v for v in _box_extents(pts, part) if math.isfinite(v)]
    if not ends:
        return lo, hi, False
    span = hi - lo
    lo2, hi2 = max(min(min(ends), lo), lo - reach * span), min(max(max(ends), hi), hi + reach * span)
    lo2, hi2 = _span([lo2, hi2], pad_frac=0.03, min_span=min_span, include_zero=False)
    return lo2, hi2, min(ends) < lo2 or max(ends) > hi2


def _box_extents(pts, part: str):
    out = []
    for p in pts:
        out.append(p["lam"].real if part == "re" else p["lam"].imag)
        if p["box"] is not None:
            out += list(p["box"][0] if part == "re" else p["box"][1])
    return out


def plot_pole_map(outcome, path, *, title: str | None = None) -> Path:
    """The s-plane (upper half; the conjugates are not drawn): every identified root per method,
    with its 95 % interval as error bars in Re and Im, and the truth eigenvalue; longitudinal and
    lateral panels, and zoomed panels near the origin for the phugoid and the spiral."""
    flown = [t.mode for t in outcome.tests]
    groups = [(name, modes) for name, modes in (("Longitudinal", _LONGITUDINAL), ("Lateral-directional", _LATERAL))
              if any(m in flown for m in modes)]
    if not groups:
        raise ValueError("no modes to draw")
    zooms = [(name, modes, [m for m in modes if m in _SLOW and m in flown]) for name, modes in groups]
    has_zoom = any(z for _, _, z in zooms)
    ncol = len(groups)
    nrow = 2 if has_zoom else 1
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(7.4 * ncol + 0.6, 6.0 * nrow + 1.6))
        for j, (name, modes, slow) in enumerate(zooms):
            pts = _pole_points(outcome.tests, modes)
            ax = fig.add_subplot(nrow, ncol, j + 1)
            *xl, x_clip = _limits(pts, "re", min_span=1e-3)
            *yl, y_clip = _limits(pts, "im", min_span=0.5)
            has_real = any(p["lam"].imag == 0.0 for p in pts)
            yl = (min(yl[0], -(0.14 if has_real else 0.05) * (yl[1] - yl[0])), yl[1])
            _draw_poles(ax, pts, xlim=xl, ylim=yl)
            if x_clip or y_clip:
                ax.text(0.98, 0.02, "an interval running off the panel is wider than drawn", transform=ax.transAxes,
                        fontsize=10, color="0.3", va="bottom", ha="right")
            ax.set_title(f"{name}: all roots")
            if slow and has_zoom:
                zp = [p for p in pts if p["mode"] in slow]
                axz = fig.add_subplot(nrow, ncol, ncol + j + 1)
                if zp:
                    *zx, zx_clip = _limits(zp, "re", min_span=0.004, include_zero=False, pad_frac=0.3)
                    *zy, zy_clip = _limits(zp, "im", min_span=0.004, include_zero=False, pad_frac=0.3)
                    if all(p["lam"].imag == 0 for p in zp):   # real roots: a band about the axis
                        h = 0.35 * (zx[1] - zx[0])
                        zy = (-h, h)
                    _draw_poles(axz, [p for p in pts if zx[0] <= p["lam"].real <= zx[1]
                                      and zy[0] <= p["lam"].imag <= zy[1]], xlim=zx, ylim=zy)
                    if zx_clip or (zy_clip and not all(p["lam"].imag == 0 for p in zp)):
                        axz.text(0.98, 0.02, "an interval running off the panel is wider than drawn",
                                 transform=axz.transAxes, fontsize=10, color="0.3", va="bottom", ha="right")
                    axz.set_title(f"Zoom: {', '.join(MODE_TITLES[m].lower() for m in slow)} (near the origin)")
                else:
                    axz.set_axis_off()
            elif has_zoom:
                fig.add_subplot(nrow, ncol, ncol + j + 1).set_axis_off()
        # legend: modes by colour, methods by marker, truth
        handles = []
        for m in _MODE_ORDER:
            if m in flown:
                handles.append(Line2D([], [], ls="none", marker="o", ms=11, color=_MODE_COLORS[m],
                                      label=MODE_TITLES[m]))
        used = {p["method"] for p in _pole_points(outcome.tests, _MODE_ORDER)}
        for meth in _METHOD_ORDER:
            if meth in used:
                mk, _ = _METHOD_STYLE[meth]
                handles.append(Line2D([], [], ls="none", marker=mk, ms=9, mfc="0.75", mec="k",
                                      label=_METHOD_NAMES[meth]))
        if "truth" in used:
            handles.append(Line2D([], [], ls="none", marker="*", ms=17, mfc="none", mec="k", mew=1.6,
                                  label="truth (JSBSim linearisation)"))
        # two columns on a one-panel map (review: three clipped "truth (JSBSim linearisation)" at the right edge)
        lcols = min(len(handles), 5 if ncol > 1 else 2)
        fig.legend(handles=handles, loc="lower center", ncol=lcols, framealpha=0.95, fontsize=11.5)
        fig.suptitle(textwrap.fill(title or "Pole map (s-plane, upper half; conjugates not drawn): identified roots with "
                                   "95 % intervals, and the truth", 60 if ncol == 1 else 120), fontsize=14.5)
        rows_legend = math.ceil(len(handles) / lcols)
        fig.subplots_adjust(left=0.08 if ncol > 1 else 0.14, right=0.98, top=1 - 1.0 / fig.get_figheight(),
                            bottom=(0.55 + 0.32 * rows_legend + 0.55) / fig.get_figheight(),
                            hspace=0.32, wspace=0.22)
        return _save(fig, Path(path))


# ------------------------------------------------------------------------------------------------
# figure 3: Bode plot

_FR_ATTRS = ("w_rad_s", "H", "coherence", "magnitude_db", "phase_deg")
_FIT_ATTRS = ("evaluate", "form")


def _bode_data(mt):
    """(fr, fit, None) when the mode has a drawable frequency-domain result, else (None, None, why)
    — ``why`` None when no sweep was asked for the mode (nothing to say)."""
    sid = getattr(mt, "sweep_identification", None)
    if sid is None:
        if getattr(mt, "sweep_manoeuvre", None):
            return None, None, "the sweep was flown but not identified"
        return None, None, None
    res = _result(sid, "frequency")
    if res is None:
        why = (getattr(sid, "failures", {}) or {}).get("frequency")
        return None, None, f"the frequency-domain method gave no result ({why})" if why else \
            "the frequency-domain method gave no result"
    try:
        fr, fit = res
    except (TypeError, ValueError):
        return None, None, "the frequency-domain result is not a (response, fit) pair"
    missing = [a for a in _FR_ATTRS if not hasattr(fr, a)] + [f"fit.{a}" for a in _FIT_ATTRS if not hasattr(fit, a)]
    if missing:
        return None, None, f"the frequency-domain result lacks {', '.join(missing)}"
    return fr, fit, None


def plot_bode(mt, path, *, title: str | None = None) -> Path:
    """Measured frequency response (magnitude dB, phase deg) and coherence of a sweep, with the
    fitted low-order equivalent system; the fitted natural frequency or break and the truth marked."""
    fr, fit, why = _bode_data(mt)
    if fr is None:
        raise ValueError(why or f"the {mt.mode} has no frequency-domain result")
    w = np.asarray(fr.w_rad_s, float)
    mag = np.asarray(fr.magnitude_db, float)
    ph = np.asarray(fr.phase_deg, float)
    coh = np.asarray(fr.coherence, float)
    used = np.asarray(getattr(fit, "used", np.ones_like(w, bool)), bool)
    if used.shape != w.shape:
        used = np.ones_like(w, bool)
    ok = np.isfinite(w) & (w > 0)
    wd = np.geomspace(w[ok].min(), w[ok].max(), 400)
    Hf = np.asarray(fit.evaluate(wd), complex)
    mag_f = 20.0 * np.log10(np.abs(Hf))
    ph_f = np.degrees(np.unwrap(np.angle(Hf)))
    # the fit's phase by whole turns onto the measured one at the most coherent point
    k = int(np.nanargmax(np.where(ok, coh, -np.inf)))
    ph_f += 360.0 * round((ph[k] - np.interp(w[k], wd, ph_f)) / 360.0)
    # each measured point on the fit's branch (review: unwrapped through incoherent points, the measured
    # phase ran 800-1400° beside a fit at 100-230°; the fit uses the complex ratio, so only the display moves)
    with np.errstate(invalid="ignore"):
        ph_at = np.interp(w, wd, ph_f)
        ph = np.where(np.isfinite(ph), ph_at + ((ph - ph_at + 180.0) % 360.0 - 180.0), ph)
    u_in = getattr(fr, "input", None) or getattr(fit, "input", "input")
    u_out = getattr(fr, "output", None) or getattr(fit, "output", "output")
    uo, ui = getattr(fr, "output_unit", None), getattr(fr, "input_unit", None)
    unit = f"({uo})/{ui}" if uo and ui and "/" in uo else (getattr(fr, "unit", None) or getattr(fit, "unit", ""))
    ratio = f"{_SYMBOL.get(u_out, u_out)}/{_SYMBOL.get(u_in, u_in)}"
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(10.5, 10.0))
        gs = fig.add_gridspec(3, 1, height_ratios=[2.2, 2.0, 1.1], hspace=0.1)
        a1 = fig.add_subplot(gs[0, 0])
        a2 = fig.add_subplot(gs[1, 0], sharex=a1)
        a3 = fig.add_subplot(gs[2, 0], sharex=a1)
        lab_fit = f"LOES fit ({getattr(fit, 'form', '?')}"
        cost = _float(getattr(fit, "cost", None))
        lab_fit += f", J = {cost:.3g})" if cost is not None else ")"
        for ax, y, yf in ((a1, mag, mag_f), (a2, ph, ph_f)):
            ax.plot(w[used & ok], y[used & ok], ls="none", marker="o", ms=5, color="0.15", label="measured (fitted)")
            if (~used & ok).any():
                ax.plot(w[~used & ok], y[~used & ok], ls="none", marker="o", ms=5, mfc="none", color="0.5",
                        label="measured (not fitted)")
            ax.plot(wd, yf, color="#d62728", lw=2.2, label=lab_fit)
        a3.plot(w[ok], coh[ok], color="#1f77b4", lw=1.8, marker=".", label="coherence γ²")
        a3.axhline(0.6, color="#7f7f7f", ls="--", lw=1.4, label="γ² = 0.6")
        a3.set_ylim(0.0, 1.05)
        marks = []
        wn_fit = _float(getattr(fit, "wn_rad_s", None))
        T_fit = _float(getattr(fit, "time_constant_s", None))
        if wn_fit:
            marks.append((wn_fit, "#d62728", "--", f"fit ω_n = {wn_fit:.4g} rad/s"))
        elif T_fit:
            marks.append((1.0 / T_fit, "#d62728", "--", f"fit 1/T = {1.0 / T_fit:.4g} rad/s"))
        tr = mt.truth or {}
        if _float(tr.get("wn_rad_s")):
            marks.append((float(tr["wn_rad_s"]), "k", ":", f"truth ω_n = {float(tr['wn_rad_s']):.4g} rad/s"))
        elif _float(tr.get("time_constant_s")):
            marks.append((1.0 / float(tr["time_constant_s"]), "k", ":",
                          f"truth 1/T = {1.0 / float(tr['time_constant_s']):.4g} rad/s"))
        for ax in (a1, a2, a3):
            for i, (x, c, ls, lab) in enumerate(marks):
                ax.axvline(x, color=c, ls=ls, lw=1.5, label=lab if ax is a1 else None)
            ax.set_xscale("log")
        a1.set_ylabel(f"|{ratio}| [dB re 1 {unit}]")
        a2.set_ylabel(f"phase ∠{ratio} [deg]")
        a3.set_ylabel("coherence γ² [-]")
        a3.set_xlabel("frequency ω [rad/s]")
        a1.legend(loc="best", framealpha=0.9, fontsize=10.5)
        a3.legend(loc="lower left", framealpha=0.9, fontsize=10.5, ncol=2)
        for ax in (a1, a2):
            ax.tick_params(labelbottom=False)
        name = MODE_TITLES.get(mt.mode, mt.mode)
        desc = (mt.sweep_manoeuvre or {}).get("description", "frequency sweep")
        a1.set_title(title or f"{name}: frequency response {ratio} from the sweep\n({desc})", fontsize=13.5)
        fig.subplots_adjust(left=0.12, right=0.97, top=0.92, bottom=0.07)
        return _save(fig, Path(path))


# ------------------------------------------------------------------------------------------------
# which figures, and writing them

def assessed_mode(fq: Mapping | None, mode: str) -> Mapping | None:
    return next((r for r in (fq or {}).get("modes", []) if r.get("mode") == mode and r.get("level") is not None), None)


def _fq_point(ax, q: Mapping, xkey: str, ykey: str, *, x_of=None, label: str) -> None:
    """The estimate with its 95 % intervals as error bars, and the truth (star)."""
    x, y = q[xkey], q[ykey]
    xci, yci = x.get("ci95"), y.get("ci95")
    xv, yv = x["value"], y["value"]
    xerr = [[max(xv - xci[0], 0.0)], [max(xci[1] - xv, 0.0)]] if xci else None
    yerr = [[max(yv - yci[0], 0.0)], [max(yci[1] - yv, 0.0)]] if yci else None
    if x.get("truth") is not None and y.get("truth") is not None:
        ax.plot([x["truth"]], [y["truth"]], "*", color="#c0392b", markersize=20, label="truth", zorder=5)
    ax.errorbar([xv], [yv], xerr=xerr, yerr=yerr, fmt="o", color="#1f4e9c", ecolor="#1f4e9c", capsize=5,
                markersize=7, mfc="white", mew=2.0, label=f"{label} (95 % CI)", zorder=6)


def flying_qualities_panels(fq: Mapping | None) -> list[tuple[str, Mapping]]:
    """The charts :func:`plot_flying_qualities` draws: ``("sp", row)`` when the short period's CAP
    was assessed (an identified n/α and CAP), ``("dr", row)`` when the Dutch roll was."""
    out = []
    sp = assessed_mode(fq, "short_period")
    if sp is not None and sp.get("n_alpha") and ((sp.get("quantities") or {}).get(CAP_KEY) or {}).get("value") is not None:
        out.append(("sp", sp))
    dr = assessed_mode(fq, "dutch_roll")
    if dr is not None:
        out.append(("dr", dr))
    return out


def plot_flying_qualities(fq: Mapping, path, *, title: str | None = None) -> Path:
    """The MIL-F-8785C charts a flight-test report shows: the short period's ω_sp against n/α
    (log-log) with the CAP bands of Figures 1-3 and the minimum ω_sp, and the Dutch roll's ω_d
    against ζ_d with Table VI's limits; the estimate with its 95 % intervals, the truth, the
    Level 1 region shaded. Panels for the modes that were assessed."""
    from ..modes.flying_qualities import numeric_limits

    cls, cat = fq["mil_class"], fq["category"]
    panels = flying_qualities_panels(fq)
    if not panels:
        raise ValueError("neither the short period's CAP nor the Dutch roll was assessed")
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(7.2 * len(panels) + 0.6, 6.6))
        for j, (kind, row) in enumerate(panels):
            ax = fig.add_subplot(1, len(panels), j + 1)
            q = row["quantities"]
            if kind == "sp":
                lim = numeric_limits("short_period", cls, cat)
                na = row["n_alpha"]
                tna = (row.get("truth_n_alpha") or {}).get("n_alpha_g_per_rad")
                pts = {"n_alpha": {"value": na["n_alpha_g_per_rad"], "ci95": na.get("ci95"), "truth": tna},
                       "wn_rad_s": q["wn_rad_s"]}
                ax.set_xscale("log")
                ax.set_yscale("log")
                xs_pts = [v for v in (na["n_alpha_g_per_rad"], tna, *(na.get("ci95") or [])) if v and v > 0]
                ys_pts = [v for v in (q["wn_rad_s"]["value"], q["wn_rad_s"].get("truth"),
                                      *(q["wn_rad_s"].get("ci95") or [])) if v and v > 0]
                x_lo, x_hi = min(1.0, 0.7 * min(xs_pts)), max(100.0, 1.4 * max(xs_pts))
                ax.set_xlim(x_lo, x_hi)
                ax.set_ylim(min(0.3, 0.7 * min(ys_pts)), max(30.0, 1.4 * max(ys_pts)))
                xs = np.geomspace(x_lo, x_hi, 200)
                c = lim["cap"]
                lo1, hi1 = np.sqrt(c[0] * xs), np.sqrt(c[1] * xs)
                if lim["wn_min"]:
                    lo1 = np.maximum(lo1, lim["wn_min"][0])
                ax.fill_between(xs, lo1, hi1, color="#2e8b57", alpha=0.13, label="Level 1")
                ax.plot(xs, np.sqrt(c[0] * xs), color="#2e8b57", lw=1.8, label="Level 1 limits")
                ax.plot(xs, np.sqrt(c[1] * xs), color="#2e8b57", lw=1.8)
                ax.plot(xs, np.sqrt(c[2] * xs), color="#d68910", lw=1.6, ls="--", label="Level 2 limits")
                ax.plot(xs, np.sqrt(c[3] * xs), color="#d68910", lw=1.6, ls="--")
                if lim["wn_min"]:
                    ax.axhline(lim["wn_min"][0], color="#2e8b57", lw=1.4, ls=":")
                    ax.axhline(lim["wn_min"][1], color="#d68910", lw=1.4, ls=":")
                _fq_point(ax, pts, "n_alpha", "wn_rad_s", label="identified")
                ax.set_xlabel("n/α [g/rad]")
                ax.set_ylabel("ω_sp [rad/s]")
                ax.set_title(f"Short period: CAP {q[CAP_KEY]['value']:.3g} 1/(s² g) — {row['level_text']}", fontsize=12.5)
                for cap_v in (c[0], c[1]):
                    ax.annotate(f"CAP {cap_v:g}", (0.8 * x_hi, np.sqrt(cap_v * 0.8 * x_hi)), fontsize=10.5, color="#2e8b57",
                                ha="right", va="bottom")
            else:
                rows = numeric_limits("dutch_roll", cls, cat)["rows"]
                wmax = max(3.0, 1.4 * q["wn_rad_s"]["value"], 1.2 * (q["wn_rad_s"].get("truth") or 0.0))
                zmax = max(0.5, 1.4 * q["zeta"]["value"])
                zs = np.linspace(1e-3, zmax, 300)
                colours = ("#2e8b57", "#d68910", "#8e44ad")
                z1, zw1, w1 = rows[0]
                ax.fill_between(zs, np.maximum(w1, zw1 / zs), wmax, where=zs >= z1, color=colours[0], alpha=0.13,
                                label="Level 1")
                for k, (zm, zwm, wm) in enumerate(rows):
                    lab = f"Level {k + 1} limits"
                    ax.axvline(zm, color=colours[k], lw=1.6, ls="-" if k == 0 else "--", label=lab)
                    ax.axhline(wm, color=colours[k], lw=1.2, ls=":")
                    if zwm > 0:
                        ax.plot(zs, zwm / zs, color=colours[k], lw=1.6, ls="-" if k == 0 else "--")
                _fq_point(ax, q, "zeta", "wn_rad_s", label="identified")
                ax.set_ylim(0.0, wmax)
                ax.set_xlim(min(-0.05, 1.2 * min(q["zeta"]["value"], *(q["zeta"].get("ci95") or [0.0]))), zmax)
                ax.set_xlabel("Dutch-roll damping ratio ζ_d")
                ax.set_ylabel("Dutch-roll natural frequency ω_n,d [rad/s]")
                ax.set_title(f"Dutch roll: ζω {q['zeta_wn_rad_s']['value']:.3f} rad/s — {row['level_text']}", fontsize=12.5)
            ax.legend(loc="upper left", framealpha=0.9)
        fig.suptitle(title or f"Flying qualities, MIL-F-8785C Class {cls}, Category {cat}", fontsize=15)
        fig.tight_layout(rect=(0, 0, 1, 0.95))
        return _save(fig, Path(path))


def figure_files(outcome) -> dict:
    """The figures a report of ``outcome`` draws: key -> file name (``pole_map``,
    ``<mode>_time_history``, ``<mode>_bode``)."""
    out = {}
    if any(_pole_points([t], (t.mode,)) for t in outcome.tests):
        out["pole_map"] = "pole_map.png"
    for mt in outcome.tests:
        if mt.record is not None:
            out[f"{mt.mode}_time_history"] = f"{mt.mode}_time_history.png"
        if _bode_data(mt)[0] is not None:
            out[f"{mt.mode}_bode"] = f"{mt.mode}_bode.png"
    if flying_qualities_panels(getattr(outcome, "flying_qualities", None)):
        out["flying_qualities"] = "flying_qualities.png"
    return out


def write_modes_figures(outcome, out_dir) -> tuple[dict, dict]:
    """Draw every figure of :func:`figure_files` into ``out_dir``.

    Returns
    -------
    (figures, skipped) : (dict, dict)
        key -> path written; key -> why a figure was not drawn (a Bode plot a sweep could not
        give, or a drawing error, which is reported rather than stopping the report).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures, skipped = {}, {}
    planned = figure_files(outcome)
    for key, name in planned.items():
        try:
            if key == "pole_map":
                plot_pole_map(outcome, out / name)
            elif key.endswith("_time_history"):
                plot_time_history(outcome.test(key[: -len("_time_history")]), out / name)
            elif key.endswith("_bode"):
                plot_bode(outcome.test(key[: -len("_bode")]), out / name)
            elif key == "flying_qualities":
                plot_flying_qualities(outcome.flying_qualities, out / name)
            figures[key] = str(out / name)
        except Exception as e:  # noqa: BLE001 - one figure must not lose the whole report
            skipped[key] = f"{type(e).__name__}: {e}"
    for mt in outcome.tests:
        key = f"{mt.mode}_bode"
        if key not in planned:
            why = _bode_data(mt)[2]
            if why:
                skipped[key] = why
    return figures, skipped


# ------------------------------------------------------------------------------------------------
# markdown

def _est_text(est: Mapping, key: str, ci_key: str) -> tuple[str, str]:
    """("value ± half-width", "lo – hi") of one quantity."""
    v = _float(est.get(key))
    ci = est.get(ci_key)
    lo = hi = None
    if ci is not None:
        try:
            lo, hi = _float(ci[0]), _float(ci[1])
        except (TypeError, IndexError):
            lo = hi = None
    if v is None:
        return "—", "—"
    if lo is not None and hi is not None:
        return f"{v:.4g} ± {(hi - lo) / 2:.2g}", f"{lo:.4g} – {hi:.4g}"
    return f"{v:.4g}", "—"


def _error_text(est: Mapping, truth: Mapping, key: str, unit: str, relative: bool) -> tuple[str, str]:
    """("error", "CI covers truth") of one quantity."""
    v, tv = _float(est.get(key)), _float((truth or {}).get(key))
    if v is None or tv is None:
        return "—", "—"
    d = v - tv
    u = "" if unit == "-" else f" {unit}"
    text = f"{d:+.3g}{u}"
    if relative and tv != 0:
        text += f" ({100.0 * d / tv:+.2f} %)"
    cov = "—"
    ci = est.get(_quantity_ci(key))
    if ci is not None:
        try:
            lo, hi = float(ci[0]), float(ci[1])
            cov = "yes" if lo <= tv <= hi else "no"
        except (TypeError, ValueError, IndexError):
            pass
    return text, cov


def _quantity_ci(key: str) -> str:
    return {"wn_rad_s": "wn_ci95", "zeta": "zeta_ci95", "time_constant_s": "time_constant_ci95",
            "eigenvalue_1_s": "eigenvalue_ci95"}.get(key, key + "_ci95")


def _mode_table(mt) -> list[str]:
    est = {k: _summary(v) for k, v in _estimates(mt).items()}
    truth = mt.truth or {}
    prim = _primary(mt)
    L = ["| method | quantity | estimate ± half-width of 95 % CI | 95 % CI | truth | error (estimate − truth) "
         "| CI covers truth |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for meth in _methods_in_order(est):
        e = est[meth]
        name = _METHOD_NAMES.get(meth, meth)
        if meth == prim:
            name = f"**{name}** (primary)"
        if e.get("converged") is False:
            name += " — NOT converged"
        for key, sym, unit, ci_key, rel in _quantities(mt.mode):
            val, ci = _est_text(e, key, ci_key)
            err, cov = _error_text(e, truth, key, unit, rel)
            L.append(f"| {_cell(name)} | {sym} [{unit}] | {val} | {ci} | {_f(truth.get(key))} | {_cell(err)} | {cov} |")
    if not est:
        for key, sym, unit, _, _ in _quantities(mt.mode):
            L.append(f"| — (identification failed) | {sym} [{unit}] | — | — | {_f(truth.get(key))} | — | — |")
    return L


def _truth_line(mt) -> str:
    tr = mt.truth or {}
    if not tr:
        return "Truth: none (the linearisation has no such mode at this condition)."
    ev = tr.get("eigenvalue_re_im_1_s")
    parts = []
    if ev is not None:
        try:
            parts.append(f"λ = {float(ev[0]):.4g} {'+' if float(ev[1]) >= 0 else '−'} {abs(float(ev[1])):.4g}j 1/s")
        except (TypeError, ValueError, IndexError):
            pass
    if tr.get("wn_rad_s") is not None:
        parts.append(f"ω_n = {_f(tr['wn_rad_s'])} rad/s, ζ = {_f(tr.get('zeta'))}, period "
                     f"{_f(tr.get('period_s'))} s")
    elif tr.get("eigenvalue_1_s") is not None:
        lam = _float(tr["eigenvalue_1_s"])
        parts.append(f"T = −1/λ = {_f(tr.get('time_constant_s'))} s")
        if lam is not None and lam != 0:
            parts.append(("divergent, time to double " if lam > 0 else "convergent, time to half ")
                         + f"{math.log(2) / abs(lam):.4g} s")
    text = f"Truth ({tr.get('source', 'linearisation')}): " + "; ".join(parts) + "."
    for key, label in (("fglinearization", "JSBSim's FGLinearization (continuous)"),
                       ("design", "The design model (design.toml derivatives, continuous, propellers settled)")):
        other = tr.get(key)
        if not other:
            continue
        if other.get("wn_rad_s") is not None:
            text += f" {label}: ω_n = {_f(other['wn_rad_s'])} rad/s, ζ = {_f(other.get('zeta'))}."
        elif other.get("eigenvalue_1_s") is not None:
            text += f" {label}: λ = {_f(other['eigenvalue_1_s'])} 1/s."
        if key == "fglinearization":
            text += _step_effect_note(tr, other)
    return text


def _step_effect_note(tr, cont) -> str:
    """Said when the as-flown truth and the continuous one differ past 1 % in ω_n or 0.01 in ζ (review: at
    100 Hz the Jetstream's short-period ζ read 0.469 against 0.490 at 480 Hz, unflagged)."""
    w, wc = _float(tr.get("wn_rad_s")), _float(cont.get("wn_rad_s"))
    z, zc = _float(tr.get("zeta")), _float(cont.get("zeta"))
    if w is None or wc is None or not wc:
        return ""
    dw = w / wc - 1.0
    dz = (z - zc) if z is not None and zc is not None else 0.0
    if abs(dw) <= 0.01 and abs(dz) <= 0.01:
        return ""
    return (f" The as-flown truth is {100 * dw:+.1f} % in ω_n and {dz:+.3f} in ζ from the continuous one: the "
            "simulation's time step changes the dynamics the records fly (the records are compared with the "
            "as-flown truth; a finer --sim-rate-hz brings the two together).")


def _time_span(t0_s: float, t1_s: float) -> str:
    """``t0–t1 s`` with the decimals that tell the ends apart on any clock (a record logged on a
    time of day, 3725.2 s, reads 3725.2–3737.0 s, not 3.73e+03–3.74e+03)."""
    span = abs(float(t1_s) - float(t0_s))
    dec = 0 if span >= 100 else 1 if span >= 1 else 2
    return f"{float(t0_s):.{dec}f}–{float(t1_s):.{dec}f} s"


def _lanchester_rows(mt) -> list[str]:
    lan = (mt.truth or {}).get("lanchester")
    if not lan:
        return []
    prim = _primary(mt)
    est = _summary(_estimates(mt).get(prim)) if prim else {}
    tr = mt.truth or {}
    L = ["Lanchester's phugoid check (Cook eq 6.26-6.27: ω_n = √2 g / V, ζ = 1 / (√2 L/D)"
         + (f", L/D = {_f(lan.get('lift_to_drag'))}" if lan.get("lift_to_drag") else "") + "):", "",
         "| quantity | Lanchester | identified" + (f" ({_METHOD_NAMES.get(prim, prim)})" if prim else "")
         + " | truth | Lanchester / identified |", "| --- | --- | --- | --- | --- |"]
    for key, sym, unit in (("wn_rad_s", "ω_n", "rad/s"), ("zeta", "ζ", "-")):
        la, ide = _float(lan.get(key)), _float(est.get(key))
        ratio = f"{la / ide:.3f}" if la is not None and ide else "—"
        L.append(f"| {sym} [{unit}] | {_f(la)} | {_f(ide)} | {_f(tr.get(key))} | {ratio} |")
    L += ["", "Lanchester's approximation (constant incidence, thrust balancing drag, no compressibility) is an "
          "order-of-magnitude check on the identification, not a truth.", ""]
    return L


def _manoeuvre_text(man: Mapping | None) -> str:
    if not man:
        return "—"
    parts = [str(man.get("description", "?"))]
    starts = [float(i["start_s"]) for i in man.get("inputs", []) or [] if _float(i.get("start_s")) is not None]
    if starts:
        parts.append(f"input from t = {min(starts):.3g} s")
    if _float(man.get("input_end_s")) is not None:
        parts.append(f"ends at {float(man['input_end_s']):.3g} s")
    if _float(man.get("duration_s")) is not None:
        parts.append(f"recorded for {float(man['duration_s']):.4g} s")
    return "; ".join(parts)


def _figure_ref(key: str, figures: Mapping, rel_dir: str) -> str | None:
    if key not in figures:
        return None
    name = Path(str(figures[key])).name
    return posixpath.join(rel_dir, name) if rel_dir not in ("", ".") else name


def _mode_section(mt, figures: Mapping, skipped: Mapping, rel_dir: str, h: str) -> list[str]:
    name = MODE_TITLES.get(mt.mode, mt.mode)
    L = [f"{h} {name}", ""]
    ident = mt.identification
    prim = _primary(mt)
    if ident is None and not _estimates(mt):
        L += [f"> **IDENTIFICATION FAILED.** {_cell(mt.failure or 'no method gave an estimate')}", ""]
    if mt.truth_mismatch_expected:
        L += [f"> **⚠ Truth mismatch expected — not an identification error.** {_cell(mt.truth_mismatch_expected)}",
              ""]
    nb_note = ((mt.truth or {}).get("neighbourhood") or {}).get("note")
    if nb_note:
        L += [f"> **⚠ Truth sensitive to the operating point.** {_cell(nb_note[0].upper() + nb_note[1:])}", ""]
    sp_note = ((mt.truth or {}).get("at_record_speed") or {}).get("note")
    if sp_note:
        L += [f"> **Truth at the speed flown.** {_cell(sp_note[0].upper() + sp_note[1:])}", ""]
    L += [f"- **Manoeuvre flown:** {_cell(_manoeuvre_text(mt.manoeuvre))}"]
    if mt.sweep_manoeuvre:
        L.append(f"- **Frequency sweep:** {_cell(_manoeuvre_text(mt.sweep_manoeuvre))}")
    seg = (ident.segment if ident is not None else None) or {}
    if seg.get("start_s") is not None:
        L.append(f"- **Segment used (modal free response):** {float(seg['start_s']):.4g} s – "
                 f"{float(seg['end_s']):.4g} s ({float(seg['end_s']) - float(seg['start_s']):.4g} s)")
    else:
        L.append("- **Segment used:** —")
    if prim:
        L.append(f"- **Identified by:** {_METHOD_NAMES.get(prim, prim)} (the preferred method that worked)")
    facet = (mt.truth or {}).get("facet") or {}
    if _float(facet.get("fraction_off")) is not None:
        rms = _float(facet.get("alpha_rms_rad"))
        L.append(f"- **α off the trim's table facet:** {100 * float(facet['fraction_off']):.0f} % of the record as "
                 f"flown (α rms about the trim {_f(rms * _DEG if rms is not None else None, '.2f')} deg); what is off "
                 "it flew other slopes than the truth's"
                 + ("; the trim is on a breakpoint, where the truth itself mixes two facets" if facet.get("on_breakpoint") else ""))
    active = [s for s, a in (mt.control_activity or {}).items() if isinstance(a, Mapping) and a.get("active")]
    if active:
        L.append("- **Surfaces moving without a pilot input:** " + ", ".join(
            f"{s} (rms {_f(mt.control_activity[s].get('rms_deg'), '.3g')} deg)" for s in active))
    held = [s for s, a in (mt.control_activity or {}).items() if isinstance(a, Mapping) and a.get("held_by")]
    if held:
        L.append("- **Surfaces the pilot's hold moved:** " + ", ".join(
            f"{s} by {mt.control_activity[s]['held_by']} (rms {_f(mt.control_activity[s].get('rms_deg'), '.3g')} deg)"
            for s in held))
    L += ["", _truth_line(mt), ""]
    L += _mode_table(mt) + [""]
    if mt.mode == "spiral":
        L += ["λ_s > 0 is a divergent spiral (time to double ln 2 / λ_s), λ_s < 0 a convergent one.", ""]
    L += _lanchester_rows(mt)
    est = _estimates(mt)
    if est:
        L += ["Methods:", ""]
        for meth in _methods_in_order(est):
            s = _summary(est[meth])
            extra = ""
            if meth == "frequency" and s.get("cost") is not None and "cost" not in str(s.get("method", "")):
                extra = f" (LOES cost J = {_f(s['cost'], '.3g')}; J ≤ 100 a good fit)"
            L.append(f"- {_METHOD_NAMES.get(meth, meth)}: {_cell(s.get('method', ''))}{extra}")
        L.append("")
    pe = est.get(prim) if est and prim else None
    bud = pe.get("uncertainty_budget") if isinstance(pe, Mapping) else None
    if bud:
        parts = [f"{label} [{unit}] (linearised se {_f(bud[key].get('linearised_se'), '.2g')}): " + budget_text(bud, key)
                 for key, label, unit, _ci, _rel in _quantities(mt.mode) if (bud.get(key) or {}).get("terms")]
        if parts:
            L += [f"Uncertainty budget of the {_METHOD_NAMES.get(prim, prim)} estimate (the fraction of each "
                  "quantity's variance that knowing the parameter exactly would remove, largest first, concise "
                  "derivatives by Cook's names; the fractions of correlated parameters overlap; lab.ident.budget): "
                  + "; ".join(parts) + ".", ""]
    fails = _failures(mt)
    if fails:
        L += ["Failures:", ""] + [f"- **{_METHOD_NAMES.get(k, k)}** → {_cell(v)}" for k, v in fails.items()] + [""]
    notes = list(getattr(ident, "notes", []) or []) if ident is not None else []
    if notes:
        L += ["Notes:", ""] + [f"- {_cell(n)}" for n in notes] + [""]
    ee_key = _turbulent_model(mt)
    fitted = (f"the {_EE_MODEL_NAMES[ee_key]} model simulated from the measured inputs, re-started from the "
              "measured state every half period or time constant (2-20 s) and at each segment start, so that the "
              "gusts' part of the response moves it only within each piece" if ee_key else "the output-error model")
    th_cap = (f"{name}: input, measured response with the modal fit and {fitted}, and residuals "
              "(angles and rates in degrees; the modal segment shaded)." if ident is not None else
              f"{name}: input and measured response (angles and rates in degrees); no fit: the identification failed.")
    for key, cap in ((f"{mt.mode}_time_history", th_cap),
                     (f"{mt.mode}_bode",
                      f"{name}: frequency response from the sweep (magnitude, phase, coherence) with the fitted "
                      "low-order equivalent system.")):
        ref = _figure_ref(key, figures, rel_dir)
        if ref:
            L += [f"![{cap.split(':')[0]} — {key.split('_')[-1].replace('history', 'time history')}]({ref})", "",
                  f"*{cap}*", ""]
        elif key in skipped:
            L += [f"*Figure `{key}` not drawn: {_cell(skipped[key])}.*", ""]
    return L


def _summary_rows(outcome) -> list[str]:
    L = ["| mode | quantity | identified ± half-width of 95 % CI | 95 % CI | identified by | truth | error |",
         "| --- | --- | --- | --- | --- | --- | --- |"]
    for mt in outcome.tests:
        prim = _primary(mt)
        est = _summary(_estimates(mt).get(prim)) if prim else {}
        name = MODE_TITLES.get(mt.mode, mt.mode)
        if mt.truth_mismatch_expected:
            name += " ⚠"
        for key, sym, unit, ci_key, rel in _quantities(mt.mode):
            if prim:
                val, ci = _est_text(est, key, ci_key)
                err, _ = _error_text(est, mt.truth or {}, key, unit, rel)
                by = _METHOD_NAMES.get(prim, prim)
            else:
                val, ci, err, by = "FAILED", "—", "—", "—"
            L.append(f"| {name} | {sym} [{unit}] | {val} | {ci} | {by} | {_f((mt.truth or {}).get(key))} | "
                     f"{_cell(err)} |")
    return L


#: How each flying-qualities quantity is shown: symbol, unit, format.
_FQ_QUANTITIES = {"zeta": ("ζ", "", ".3f"), "wn_rad_s": ("ω_n", "rad/s", ".4g"),
                  "zeta_wn_rad_s": ("ζω_n", "rad/s", ".3f"), CAP_KEY: ("CAP", "1/(s² g)", ".3g"),
                  "sigma_1_s": ("σ = −ζω_n", "1/s", ".4f"), "time_constant_s": ("T_R", "s", ".4g"),
                  "eigenvalue_1_s": ("λ_s", "1/s", ".4f"), "time_to_double_s": ("time to double T_2", "s", ".4g")}


def flying_qualities_rows(fq: Mapping, h: str = "##") -> list[str]:
    """The flying-qualities part of a report (:mod:`lab.modes.flying_qualities`): per mode the
    requirement, the quantities read (identified [95 % CI]; truth), the level of the estimate with
    the range its intervals span, and the truth's level."""
    from ..modes.flying_qualities import level_text

    L = [f"{h} Flying qualities (MIL-F-8785C, Class {fq.get('mil_class')}, Category {fq.get('category')})", "",
         "The level each identified mode meets (1 best; *worse than Level 3* past Level 3's limits), and the "
         "levels its 95 % intervals span: where they span two, the record does not decide the level. "
         f"Limits from {_cell(fq.get('specification', 'MIL-F-8785C'))}; the class and category are the "
         "test's (`--mil-class`, `--flight-phase`), not the aircraft's certification basis.", "",
         "| mode | paragraph; limits (Level 1) | quantities: identified [95 % CI] (truth) | level | truth's level |",
         "| --- | --- | --- | --- | --- |"]
    notes = []
    for row in fq.get("modes", []):
        parts = []
        for q, d in (row.get("quantities") or {}).items():
            sym, unit, fmt = _FQ_QUANTITIES.get(q, (q, "", ".4g"))
            u = f" {unit}" if unit else ""
            val = "—" if d.get("value") is None else format(d["value"], fmt)
            ci = d.get("ci95")
            ci_t = (f" [{format(ci[0], fmt) if _float(ci[0]) is not None else '−∞'}, "
                    f"{format(ci[1], fmt) if _float(ci[1]) is not None else '∞'}]") if ci else ""
            tr = f" ({format(d['truth'], fmt)})" if d.get("truth") is not None else ""
            parts.append(f"{sym} {val}{ci_t}{tr}{u}")
        name = MODE_TITLES.get(row["mode"], row["mode"])
        lv = row.get("level_text") or level_text(row.get("level"))
        if row.get("decided") is False:
            lv = f"**{lv}**"
        req = (row.get("requirement") or "").replace("MIL-F-8785C ", "").split(" (")[0]
        lim = [t for t in row.get("limits", []) if not t.startswith(("Level 2", "Level 3"))]
        req += ("; " + "; ".join(lim)) if lim else ""
        L.append(f"| {name} | {_cell(req)} | {_cell('; '.join(parts)) or '—'} | {_cell(lv)} | "
                 f"{level_text(row.get('truth_level')) if row.get('truth_level') is not None else '—'} |")
        na, tna = row.get("n_alpha"), row.get("truth_n_alpha")
        if na or tna:
            txt = "n/α for the CAP: "
            if na:
                ci = na.get("ci95") or [None, None]
                span = (f"95 % interval {ci[0]:.4g}-{ci[1]:.4g}" if None not in ci else
                        f"± {na.get('critical_value', 1.96) * na['se']:.2g} (95 %)")
                txt += f"{na['n_alpha_g_per_rad']:.4g} g/rad, {span}; {_cell(na.get('method', ''))}"
            if tna:
                txt += f"{'; ' if na else ''}truth {tna['n_alpha_g_per_rad']:.4g} g/rad"
            notes.append(txt)
        notes += [f"{name}: {n}" for n in row.get("notes", [])]
    L.append("")
    L += [f"- {_cell(n)}" for n in notes]
    if fq.get("not_modelled"):
        L += ["- Not modelled: " + "; ".join(_cell(n) for n in fq["not_modelled"]) + "."]
    return L


def _primary_rule_text(outcome) -> str:
    """Which method's estimate the summary reports, as the pipeline chose it (still air or gusts)."""
    from ..ident.pipeline import PREFERENCE, PREFERENCE_BY_MODE, TURBULENT_PREFERENCE, TURBULENT_PREFERENCE_BY_MODE

    def order(seq):
        return ", else ".join(_METHOD_NAMES.get(m, m) for m in seq)

    def rule(base, by_mode, tests):
        """The order, then the exceptions of the modes among ``tests`` that have one."""
        special = sorted({t.mode for t in tests if t.mode in by_mode})
        return order(base) + "".join(f"; the {MODE_TITLES.get(m, m).lower()}: {order(by_mode[m])}" for m in special)

    tests = list(getattr(outcome, "tests", []) or [])
    turbulent = [t for t in tests if getattr(t, "turbulent", False)]
    still_air = rule(PREFERENCE, PREFERENCE_BY_MODE, [t for t in tests if not getattr(t, "turbulent", False)])
    if not turbulent:
        return f"The primary estimate of each mode ({still_air}) beside the truth."
    gusts = rule(TURBULENT_PREFERENCE, TURBULENT_PREFERENCE_BY_MODE, turbulent)
    if len(turbulent) < len(tests):
        still = ", ".join(MODE_TITLES.get(t.mode, t.mode).lower() for t in tests if not getattr(t, "turbulent", False))
        return (f"The primary estimate of each mode beside the truth: in still air ({still}) {still_air}; "
                f"the modes flown in turbulence chosen for the gusts ({gusts}).")
    return f"The primary estimate of each mode beside the truth; flown in turbulence, so chosen for the gusts ({gusts})."


def modes_markdown_section(outcome, figures_rel_dir: str = ".", *, figures: Mapping | None = None,
                           skipped: Mapping | None = None, level: int = 2) -> str:
    """The per-mode part of the report as Markdown, for embedding in another report.

    Parameters
    ----------
    outcome : ModesOutcome
    figures_rel_dir : str
        Where the figures are, relative to the Markdown file (``"."`` beside it).
    figures : dict, optional
        key -> path of the figures drawn (:func:`write_modes_figures`); by default the figures
        :func:`figure_files` plans, assumed drawn into ``figures_rel_dir``.
    skipped : dict, optional
        key -> why a figure was not drawn.
    level : int
        Heading level of the section's own headings (modes one level below).
    """
    figures = dict(figure_files(outcome) if figures is None else figures)
    skipped = dict(skipped or {})
    if not skipped:
        for mt in outcome.tests:
            why = _bode_data(mt)[2]
            if why and f"{mt.mode}_bode" not in figures:
                skipped[f"{mt.mode}_bode"] = why
    h = "#" * level
    L = [f"{h} Summary of the modes", "",
         _primary_rule_text(outcome) + " ω_n in rad/s, ζ dimensionless, T_R in s, λ_s in 1/s (positive = divergent). "
         "The 95 % intervals are statistical: they hold the instrumentation noise and the gusts (corrected for "
         "coloured residuals), not the model-structure error, the linear model's departure from the aircraft "
         "over the test's excursion (`docs/modes.md`)."
         + (" ⚠: truth mismatch expected (control system)." if any(t.truth_mismatch_expected for t in outcome.tests)
            else ""), ""]
    L += _summary_rows(outcome) + [""]
    if getattr(outcome, "flying_qualities", None):
        L += flying_qualities_rows(outcome.flying_qualities, h) + [""]
        ref = _figure_ref("flying_qualities", figures, figures_rel_dir)
        if ref:
            L += [f"![Flying qualities]({ref})", "",
                  "*MIL-F-8785C charts: the short period's ω_sp against n/α with the CAP bands (solid Level 1, "
                  "dashed Level 2; dotted the minimum ω_sp), and the Dutch roll's ω_d against ζ_d with the minimum "
                  "ζ, ζω (curves) and ω (dotted) of each level; the identified point with its 95 % intervals, the "
                  "truth a star, the Level 1 region shaded.*", ""]
    ref = _figure_ref("pole_map", figures, figures_rel_dir)
    if ref:
        L += [f"![Pole map]({ref})", "",
              "*Pole map: every identified root (the upper half-plane and the real axis; conjugates not drawn) by method, with error bars spanning "
              "its 95 % interval in Re λ and Im λ, and the truth eigenvalue (star); the lower panels zoom in on the "
              "slow modes near the origin.*", ""]
    elif "pole_map" in skipped:
        L += [f"*Pole map not drawn: {_cell(skipped['pole_map'])}.*", ""]
    for mt in sorted(outcome.tests, key=lambda t: _MODE_ORDER.index(t.mode) if t.mode in _MODE_ORDER else 99):
        L += _mode_section(mt, figures, skipped, figures_rel_dir, h + "#")
    return "\n".join(L)


def _noise_text(noise) -> str:
    if noise is None:
        return "—"
    try:
        from ..modes.campaign import NOISE_LEVELS
        from ..flight.fly import TURBULENCE_LEVELS
        preset, turbulence = NOISE_LEVELS[noise]
    except (ImportError, KeyError, TypeError, ValueError):
        return str(noise)
    if preset is None and turbulence is None:
        return f"{noise} (the simulator's exact record, no turbulence)"
    return (f"{noise} (instrumentation preset {preset!r}"
            + (f", MIL-F-8785C {turbulence} turbulence (probability-of-exceedance index "
               f"{TURBULENCE_LEVELS[turbulence]})" if turbulence else ", no turbulence") + ")")


def _condition_rows(outcome) -> list[str]:
    c, p = outcome.condition or {}, outcome.plan
    alt = _float(c.get("altitude_m", getattr(p, "altitude_m", None)))
    cas = _float(c.get("V_cas_m_s", getattr(p, "V_cas_m_s", None)))
    tas = _float(c.get("V_tas_m_s"))
    kt = 0.514444444444
    rows = [("aircraft", c.get("aircraft", getattr(p, "aircraft", "?"))),
            ("altitude", f"{alt / 0.3048:.0f} ft ({alt:.1f} m)" if alt is not None else "—"),
            ("calibrated airspeed", f"{cas / kt:.1f} KCAS ({cas:.2f} m/s)" if cas is not None else "—"),
            ("true airspeed", f"{tas / kt:.1f} KTAS ({tas:.2f} m/s)" if tas is not None else "—")]
    if _float(c.get("mach")) is not None:
        rows.append(("Mach number", f"{float(c['mach']):.3f}"))
    if _float(c.get("rho_kg_m3")) is not None:
        rows.append(("air density", f"{float(c['rho_kg_m3']):.4f} kg/m³"))
    if _float(c.get("mass_kg")) is not None:
        rows.append(("mass", f"{float(c['mass_kg']):.1f} kg" + (f" (weight {float(c['weight_N']):.0f} N)"
                                                                if _float(c.get("weight_N")) else "")))
    if _float(c.get("cg_h")) is not None:
        rows.append(("cg position h", f"{float(c['cg_h']):.4f} (fraction of c̄)"))
    rows.append(("aircraft class", c.get("aircraft_class", "—")))
    for k, lab, unit in (("alpha_rad", "trim angle of attack", "deg"), ("elevator_rad", "trim elevator η", "deg")):
        if _float(c.get(k)) is not None:
            rows.append((lab, f"{float(c[k]) * _DEG:.3f} {unit}"))
    # how the elevator was trimmed (review: a stick-fixed trim holding 63.5 N read like the hands-off one)
    if _float(c.get("tab_rad")) is not None:
        rows.append(("trim tab", f"{float(c['tab_rad']) * _DEG:.3f} deg"))
    if _float(c.get("stick_force_N")) is not None:
        F = float(c["stick_force_N"])
        rows.append(("stick force at trim", f"{F:+.1f} N, stick held (positive a pull)" if abs(F) >= 0.5 else
                     f"{F:+.2f} N (hands off: the tab trims the force out)"))
    facet = c.get("alpha_facet_rad")
    if isinstance(facet, (list, tuple)) and len(facet) == 2 and any(_float(b) is not None for b in facet):
        lo, hi = (_float(b) for b in facet)
        where = (f"α from {lo * _DEG:.3f} deg to {hi * _DEG:.3f} deg" if lo is not None and hi is not None else
                 f"α below the first breakpoint, {hi * _DEG:.3f} deg" if lo is None else
                 f"α above the last breakpoint, {lo * _DEG:.3f} deg")
        rows.append(("aerodynamic tables' facet at the trim", f"{where} (the tables' α breakpoints either side: the "
                     "derivatives are the facet's slope, the truth is linearised on it)"))
    if _float(c.get("throttle")) is not None:
        rows.append(("trim throttle", f"{float(c['throttle']):.3f} (0–1)"))
    if _float(c.get("lift_to_drag")) is not None:
        rows.append(("lift/drag at trim", f"{float(c['lift_to_drag']):.2f}"))
    if _float(c.get("sim_rate_hz")) is not None:
        rows.append(("JSBSim simulation rate", f"{float(c['sim_rate_hz']):.0f} Hz (flights and truth)"))
    rows += [("noise level", _noise_text(getattr(p, "noise", None))), ("seed", getattr(p, "seed", "—")),
             ("methods", ", ".join(_METHOD_NAMES.get(m, m) for m in getattr(p, "methods", ()))),
             ("frequency sweeps", "yes" if getattr(p, "sweeps", False) else "no")]
    return ["| condition | value |", "| --- | --- |"] + [f"| {_cell(k)} | {_cell(v)} |" for k, v in rows]


#: The report's terms of art, in plain words (review: a flight-test engineer would not follow them unexplained).
MODES_TERMS = (
    ("modal (free response)", "a sum of damped oscillations and decays fitted to the motion after the input "
     "ends (matrix pencil); it sees the mode, not the derivatives behind it"),
    ("equation error (least squares)", "the state derivatives regressed on the states and inputs, row by row: "
     "fast, but biased when the regressors carry noise or gusts"),
    ("instrumental variables (IV)", "the same regression with each regressor paired with an instrument "
     "correlated with it but not with the noise or gusts (here the regressors of the identified model simulated "
     "from the measured inputs alone), which removes that bias"),
    ("output error", "the linear model's simulated response fitted to the measured one by maximum likelihood; "
     "the still-air reference"),
    ("frequency domain", "the frequency response from a sweep (with its coherence, how much of the output the "
     "input explains, 0-1) fitted by a low-order transfer function"),
    ("95 % interval", "the estimate ± its standard error times a critical value; with residuals that are "
     "coloured (correlated in time, as the gusts make them) the standard error is a sandwich estimate over a lag "
     "window and the critical value the fixed-b one of that window (2.2-2.7 instead of 1.96), so that the "
     "interval holds the truth 95 % of the time"),
    ("truth", "JSBSim's linearisation at the same trim as flown at the simulator's step (the as-flown step map), "
     "decoupled into the mode's axis; for the lab's Jetstream also its design model"),
    ("facet", "the stretch of α between two breakpoints of the aircraft's aerodynamic tables, over which the "
     "tables are linear: the truth's derivatives are that facet's, and a record that flies off it sees others"),
    ("spiral as a gust-driven process", "in turbulence the bank's 3 s means after each release are fitted as a "
     "first-order autoregression, whose coefficient is e^(λΔt): the gusts' wander decays at the spiral's rate too"),
    ("uncertainty budget", "which derivatives an estimate's variance comes from, by their entries of the "
     "identified model's matrices (A[q,u] is the q row's u column, Cook's concise m_u) and their share of it"),
)


def modes_markdown(outcome, *, title: str | None = None, figures: Mapping | None = None,
                   skipped: Mapping | None = None) -> str:
    """The whole report as Markdown (see :func:`write_modes_report`)."""
    p = outcome.plan
    aircraft = (outcome.condition or {}).get("aircraft", getattr(p, "aircraft", "?"))
    title = title or f"Mode identification flight test — {aircraft}"
    L = [f"# {title}", "",
         "Dynamic-stability flight test: each mode is excited by its manoeuvre from a fresh trim, identified from the "
         "record by every method that applies, and compared with the truth (M. V. Cook, *Flight Dynamics "
         "Principles*, ch. 6-7; estimates with 95 % confidence intervals).", ""]
    L += ["## Test condition", ""] + _condition_rows(outcome) + [""]
    ts = outcome.truth_source or {}
    L += ["## Truth", "", f"{_cell(ts.get('source', '—'))}.", ""]
    models = ts.get("models") or {}
    if models:
        L += ["| mode | truth model |", "| --- | --- |"]
        L += [f"| {MODE_TITLES.get(k, k)} | {_cell(v)} |" for k, v in models.items()] + [""]
    if ts.get("notes"):
        L += ["Linearisation notes:", ""] + [f"- {_cell(n)}" for n in ts["notes"]] + [""]
    cs = outcome.control_system or {}
    flagged = [t for t in outcome.tests if t.truth_mismatch_expected]
    if flagged or cs.get("yaw_damper_declared") or cs.get("surfaces_active"):
        L += ["## Control system", "",
              f"> **⚠ {len(flagged)} mode(s) flagged *truth mismatch expected*: "
              f"{', '.join(MODE_TITLES.get(t.mode, t.mode) for t in flagged) or 'none'}.** "
              f"Yaw damper declared: {'yes' if cs.get('yaw_damper_declared') else 'no'}; surfaces moving without a "
              f"pilot input: {', '.join(cs.get('surfaces_active') or []) or 'none'}. {_cell(cs.get('note', '')).rstrip('.')}.",
              ""]
    L.append(modes_markdown_section(outcome, ".", figures=figures, skipped=skipped, level=2))
    L.append("")
    if outcome.notes:
        L += ["## Notes", ""] + [f"- {_cell(n)}" for n in outcome.notes] + [""]
    tm = outcome.timing_s or {}
    L += ["## Terms used", ""] + [f"- **{k}**: {v}" for k, v in MODES_TERMS] + [""]
    L += ["## Files", "", "`results.json` holds every number of this report (`outcome.to_dict()`); the figures are "
          "PNG beside this file; `records/` holds each flight's record (`<mode>.csv`, a sweep's `<mode>-sweep.csv`, "
          "each with its `.json` sidecar), which `flightlab identify records/<mode>.csv --mode <mode>` reads "
          "back." + (f" Test flown and identified in {float(tm['total']):.1f} s."
                                     if _float(tm.get("total")) is not None else ""), ""]
    return "\n".join(L)


def modes_results(outcome) -> dict:
    """``outcome.to_dict()`` made JSON-safe (numpy scalars, NaN/inf -> null, complex -> [re, im])."""
    return _jsonable(outcome.to_dict())


# ------------------------------------------------------------------------------------------------
# the report

def write_modes_report(outcome, out_dir, *, title: str | None = None) -> dict:
    """Write the mode-identification report of ``outcome`` into ``out_dir`` (created).

    Files: ``report.md`` (the flight-test report), ``results.json`` (:func:`modes_results`), the
    figures of :func:`figure_files` (``pole_map.png``, ``<mode>_time_history.png``,
    ``<mode>_bode.png``) and the flown records (:func:`write_mode_records`, in ``records/``). Every
    file is written atomically.

    Returns
    -------
    dict
        ``{"markdown": path, "results": path, "figures": {key: path}, "skipped": {key: why},
        "records": {name: path}}`` (paths as strings).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures, skipped = write_modes_figures(outcome, out)
    results_path = out / "results.json"
    atomic_write_text(results_path, json.dumps(modes_results(outcome), indent=2, allow_nan=False,
                                               ensure_ascii=False) + "\n")
    records = write_mode_records(outcome, out / "records")
    md_path = out / "report.md"
    atomic_write_text(md_path, modes_markdown(outcome, title=title, figures=figures, skipped=skipped))
    written = {"markdown": str(md_path), "results": str(results_path), "figures": figures, "skipped": skipped,
               "records": records}
    # an earlier run's figures and records of modes not flown (or not drawn) this time go, with their sidecars
    record_outputs(out, [str(md_path), str(results_path), figures,
                         [[p, p + ".json"] for p in records.values()]], writer="modes")
    return written


def write_mode_records(outcome, out_dir) -> dict:
    """Each mode test's flown record (and its sweep's) as ``<mode>.csv`` / ``<mode>-sweep.csv``
    with its sidecar (:meth:`lab.records.FlightRecord.save`): the data behind the report, which
    ``flightlab identify`` reads back. Returns ``{name: path}``."""
    out = Path(out_dir)
    paths = {}
    for t in outcome.tests:
        for name, rec in ((t.mode, getattr(t, "record", None)), (f"{t.mode}-sweep", getattr(t, "sweep_record", None))):
            if rec is None or not hasattr(rec, "save"):
                continue
            out.mkdir(parents=True, exist_ok=True)
            paths[name] = str(rec.save(out / f"{name}.csv"))
    return paths
