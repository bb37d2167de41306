"""The linear-model report of ``flightlab linear ... --out DIR``: modes, mode content, responses.

What a flight-dynamics course draws from a small-perturbation model (Cook chapters 5-7):

* ``poles-<axes>.png`` — the s-plane: the full model's roots by mode, its reduced-order
  approximations beside them (:mod:`lab.linear.reduced`), lines of constant damping; a second
  panel zoomed on the slow roots (phugoid, spiral) that the first cannot show;
* ``step-elevator.png`` — a 1° elevator step, trailing edge up: incidence and pitch rate over the
  short period's time, speed and pitch attitude over the phugoid's, each with its approximation;
* ``step-aileron.png``, ``step-rudder.png`` — −1° aileron and rudder steps, the direction they roll
  or yaw the model read from its B (:func:`step_direction`): roll rate with the roll-subsidence
  approximation, sideslip and yaw rate with the Dutch roll's;
* ``mode-content.png`` — each oscillatory mode's eigenvector as phasors (Examples 5.7, 6.1), the
  velocities as angles (``u/V₀``, ``α = w/V₀``, ``β = v/V₀``) so that they compare with θ, φ, ψ;
* ``bode.png`` — q/η and r/ζ, the mode frequencies marked;
* ``README.md`` (every number with its unit) and ``results.json``.

The responses, mode content and steady states are drawn from the models rotated into stability
axes (``u`` the speed, ``w/V₀`` the incidence perturbation, ``p_s``, ``r_s`` and the bank about the
velocity vector; :func:`lab.linear.reduced.to_stability_axes`), in SI; steady states per degree. Headless (matplotlib Agg); every file is
written atomically and a re-run into the same directory removes what it no longer writes.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import control  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..io import atomic_write_text, jsonable, record_outputs  # noqa: E402
from ..linear.modes import analyse  # noqa: E402
from ..linear.reduced import approximation_texts, approximations, to_stability_axes  # noqa: E402
from .modes import _MODE_COLORS, _RC, MODE_TITLES, _cell, _f, _save  # noqa: E402

__all__ = ["write_linear_report", "linear_markdown"]

_DEG = 180.0 / math.pi
_COLORS = dict(_MODE_COLORS, heading="0.4", other="0.6")
_TITLES = dict(MODE_TITLES, heading="Heading", other="Other")
_APPROX_STYLE = ("--", ":", "-.")


def _prep(model):
    """The model in SI and stability axes, its modes, and its approximations there."""
    m = to_stability_axes(model.to_si())
    return m, analyse(m), approximations(m)


def _idx(m, name):
    low = [s.lower() for s in m.states]
    return low.index(name) if name in low else None


def _simulate(A, B, T, amp):
    n = A.shape[0]
    sys = control.ss(A, np.reshape(B, (n, 1)) * amp, np.eye(n), np.zeros((n, 1)))
    return np.atleast_2d(control.forced_response(sys, T, np.ones((1, len(T)))).states)


def _zeta_rays(ax, radius):
    for z in (0.1, 0.3, 0.5, 0.7):
        th = math.acos(z)
        ax.plot([0, -radius * z], [0, radius * math.sin(th)], color="0.8", lw=0.8, zorder=0)
        ax.plot([0, -radius * z], [0, -radius * math.sin(th)], color="0.8", lw=0.8, zorder=0)
        ax.annotate(f"ζ {z}", (-radius * z * 0.92, radius * math.sin(th) * 0.92), color="0.55", fontsize=9)


def plot_poles(an, aps, title):
    """Full-model roots by mode (×) and the approximations' (hollow markers), two zooms."""
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(13, 5.6))
        axes = fig.subplots(1, 2)
        ev = np.array([m.eigenvalue for m in an.modes])
        slow = [m for m in an.modes if m.name in ("phugoid", "spiral", "heading")]
        rmax = max(1e-3, float(np.max(np.abs(ev)))) * 1.15
        rslow = max([abs(m.eigenvalue) for m in slow if abs(m.eigenvalue) > 0] + [1e-3]) * 2.5
        markers = ("o", "s", "D", "^")
        for k, (ax, R) in enumerate(zip(axes, (rmax, rslow))):
            _zeta_rays(ax, R)
            ax.axhline(0, color="0.5", lw=0.8)
            ax.axvline(0, color="0.5", lw=0.8)
            seen = set()
            for md in an.modes:
                lam = md.eigenvalue
                c = _COLORS.get(md.name, "0.5")
                lab = _TITLES.get(md.name, md.name) if md.name not in seen else None
                seen.add(md.name)
                ax.plot([lam.real] * (2 if lam.imag else 1), [lam.imag, -lam.imag][: 2 if lam.imag else 1],
                        "x", color=c, ms=11, mew=2.5, label=lab)
            counts = {}
            for a in aps:
                j = counts.get(a.mode, 0)
                counts[a.mode] = j + 1
                c = _COLORS.get(a.mode, "0.5")
                for e in a.eigenvalues:
                    ax.plot([e.real], [e.imag], markers[j % 4], mfc="none", color=c, ms=10, mew=1.6,
                            label=(f"{_TITLES.get(a.mode, a.mode)}: {a.label}" if k == 0 and e == a.eigenvalues[0]
                                   else None))
                    if e.imag:
                        ax.plot([e.real], [-e.imag], markers[j % 4], mfc="none", color=c, ms=10, mew=1.6)
            if k == 0:     # every root, the approximations' too, inside the frame
                pts = np.concatenate([ev, np.concatenate([np.asarray(a.eigenvalues) for a in aps])
                                      if aps else np.zeros(0)])
                xr = max(1e-3, float(np.max(-pts.real, initial=0.0))) * 1.15
                yr = max(0.5 * xr, float(np.max(np.abs(pts.imag), initial=0.0)) * 1.15)
                ax.set_xlim(-xr, max(0.25 * xr, 1.15 * float(np.max(pts.real, initial=0.0))))
                ax.set_ylim(-yr, yr)
            else:
                ax.set_xlim(-R, 0.25 * R)
                ax.set_ylim(-R * 0.75, R * 0.75)
            ax.set_xlabel("real part [1/s]")
            ax.set_ylabel("imaginary part [rad/s]")
            ax.set_title("all roots" if k == 0 else "slow roots (zoom)")
        h, lab = axes[0].get_legend_handles_labels()
        fig.legend(h, lab, loc="lower center", ncol=2, fontsize=9.5, frameon=False)
        fig.suptitle(f"{title}: roots (×) and reduced-order approximations (hollow)")
        fig.tight_layout(rect=(0, 0.2, 1, 0.95))
    return fig


def _panel(ax, T, series, ylabel, title):
    for y, lab, style, color in series:
        ax.plot(T, y, style, color=color, label=lab)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=12)
    ax.legend(fontsize=9.5, loc="best")


def _window(an, names, n_periods, floor, cap):
    for nm in names:
        for md in an.modes:
            if md.name == nm:
                if md.wd_rad_s:
                    return float(np.clip(n_periods * 2 * math.pi / md.wd_rad_s, floor, cap))
                if md.eigenvalue.real < 0:
                    return float(np.clip(n_periods * 2.5 / -md.eigenvalue.real, floor, cap))
    return float(floor)


def _approx_series(aps, mode, state, scale, T, amp, inp):
    out = []
    for j, a in enumerate(x for x in aps if x.mode == mode and x.reduced is not None):
        r = a.reduced
        if state not in [s.lower() for s in r.states] or inp not in r.inputs:
            continue
        X = _simulate(r.A, r.B[:, r.inputs.index(inp)], T, amp)
        k = [s.lower() for s in r.states].index(state)
        out.append((X[k] * scale, f"{a.label}", _APPROX_STYLE[j % 3], _COLORS.get(mode, "0.3")))
    return out


def plot_elevator_step(m, an, aps, amp_rad=-math.radians(1.0)):
    """Short-term α, q with the short period's approximation; long-term u, θ with the phugoid's."""
    V0 = float(m.flight_condition["V0"])
    iu, iw, iq, ith = (_idx(m, s) for s in ("u", "w", "q", "theta"))
    ie = m.inputs.index("eta")
    Ts = np.linspace(0, _window(an, ["short_period"], 2.5, 3.0, 20.0), 1200)
    Tl = np.linspace(0, _window(an, ["phugoid"], 2.0, 60.0, 600.0), 3000)
    Xs, Xl = _simulate(m.A, m.B[:, ie], Ts, amp_rad), _simulate(m.A, m.B[:, ie], Tl, amp_rad)
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(13, 8.5))
        ax = fig.subplots(2, 2)
        full = ("full model", "-", "k")
        _panel(ax[0, 0], Ts, [(Xs[iw] / V0 * _DEG, *full)] +
               _approx_series(aps, "short_period", "w", _DEG / V0, Ts, amp_rad, "eta"),
               "incidence α = w/V₀ [deg]", "incidence, short term")
        _panel(ax[0, 1], Ts, [(Xs[iq] * _DEG, *full)] +
               _approx_series(aps, "short_period", "q", _DEG, Ts, amp_rad, "eta"),
               "pitch rate q [deg/s]", "pitch rate, short term")
        _panel(ax[1, 0], Tl, [(Xl[iu], *full)] + _approx_series(aps, "phugoid", "u", 1.0, Tl, amp_rad, "eta"),
               "speed u [m/s]", "speed, long term")
        _panel(ax[1, 1], Tl, [(Xl[ith] * _DEG, *full)] +
               _approx_series(aps, "phugoid", "theta", _DEG, Tl, amp_rad, "eta"),
               "pitch attitude θ [deg]", "pitch attitude, long term")
        fig.suptitle(f"Elevator step η = {amp_rad * _DEG:+.0f}° (trailing edge up), perturbations from trim\n"
                     "short period approximation: [w, q]; phugoid: [u, θ] with the short period settled",
                     fontsize=13)
        fig.tight_layout(rect=(0, 0, 1, 0.93))
    return fig


def plot_lateral_step(m, an, aps, inp, amp_rad):
    """Roll rate, bank, sideslip and yaw rate after an aileron or rudder step."""
    V0 = float(m.flight_condition["V0"])
    iv, ip, ir, iph = (_idx(m, s) for s in ("v", "p", "r", "phi"))
    k = m.inputs.index(inp)
    if inp == "xi":
        T = np.linspace(0, max(_window(an, ["roll"], 4.0, 4.0, 30.0), _window(an, ["dutch_roll"], 2.0, 4.0, 30.0)),
                        1500)
        what = f"Aileron step ξ = {amp_rad * _DEG:+.0f}°"
    else:
        T = np.linspace(0, _window(an, ["dutch_roll"], 4.0, 8.0, 40.0), 1500)
        what = f"Rudder step ζ = {amp_rad * _DEG:+.0f}°"
    X = _simulate(m.A, m.B[:, k], T, amp_rad)
    what += f" ({step_direction(m, inp, amp_rad)})"
    full = ("full model", "-", "k")
    # each input's overlay is the approximation of the mode it is flown to excite
    roll = _approx_series(aps, "roll", "p", _DEG, T, amp_rad, inp) if inp == "xi" else []
    dr_v = _approx_series(aps, "dutch_roll", "v", _DEG / V0, T, amp_rad, inp) if inp == "zeta" else []
    dr_r = _approx_series(aps, "dutch_roll", "r", _DEG, T, amp_rad, inp) if inp == "zeta" else []
    sub = ("roll-subsidence approximation: [p], the rest held" if inp == "xi" else
           "Dutch-roll approximations: [v, r], p held or settled, φ held")
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(13, 8.5))
        ax = fig.subplots(2, 2)
        _panel(ax[0, 0], T, [(X[ip] * _DEG, *full)] + roll, "roll rate p_s [deg/s]", "roll rate (stability axes)")
        _panel(ax[0, 1], T, [(X[iph] * _DEG, *full)], "bank angle φ_s [deg]", "bank about the velocity vector")
        _panel(ax[1, 0], T, [(X[iv] / V0 * _DEG, *full)] + dr_v, "sideslip β = v/V₀ [deg]", "sideslip")
        _panel(ax[1, 1], T, [(X[ir] * _DEG, *full)] + dr_r, "yaw rate r_s [deg/s]", "yaw rate (stability axes)")
        fig.suptitle(f"{what}, perturbations from trim\n{sub}", fontsize=13)
        fig.tight_layout(rect=(0, 0, 1, 0.93))
    return fig


def step_direction(m, inp: str, amp_rad: float) -> str:
    """Which way a step of ``amp_rad`` in ``inp`` rolls or yaws the model at first, read from its B
    (review: "rolls right" was written on the F-4C's, whose data roll left for a negative ξ: its
    L_ξ is positive, against the sign convention the lab states, Cook's)."""
    row, turn = ("p", ("rolls right", "rolls left")) if inp == "xi" else ("r", ("yaws right", "yaws left"))
    b = float(m.B[[s.lower() for s in m.states].index(row), m.inputs.index(inp)]) * amp_rad
    return f"{turn[0] if b > 0 else turn[1]} at first" + ("" if (b > 0) == (amp_rad < 0) else
                                                          ": against Cook's signs, the data's own")


def mode_content(m, an) -> list[dict]:
    """Each mode's eigenvector with the velocities as angles: magnitude (largest 1) and phase [deg]."""
    V0 = float(m.flight_condition["V0"])
    names = {"u": "u/V₀", "w": "α = w/V₀", "v": "β = v/V₀", "q": "q", "p": "p", "r": "r", "theta": "θ",
             "phi": "φ", "psi": "ψ", "h": "h/V₀"}
    rows = []
    for md in an.modes:
        if md.name == "heading" or abs(md.eigenvalue) == 0:
            continue
        v = np.array(md.eigenvector, complex)
        st = [s.lower() for s in md.states]
        scale = np.array([1.0 / V0 if s in ("u", "v", "w", "h") else 1.0 for s in st])
        v = v * scale
        # rates are λ × their angle; the heading is a free integrator (large in the slow modes'
        # vectors, and no reference for them): the reference is the largest other angle
        ang = [i for i, s in enumerate(st) if s not in ("q", "p", "r", "psi", "h")]
        ref = max(ang, key=lambda i: abs(v[i]))
        v = v / v[ref]
        rows.append(dict(mode=md.name, eigenvalue_re_im_1_s=[float(md.eigenvalue.real), float(md.eigenvalue.imag)],
                         states=[names.get(s, s) for s in st],
                         magnitude=[float(abs(x)) for x in v], phase_deg=[float(np.angle(x, deg=True)) for x in v],
                         reference=names.get(st[ref], st[ref])))
    return rows


def plot_mode_content(content):
    """Phasor diagrams of the oscillatory modes (angles and angle-like velocities only)."""
    osc = [c for c in content if c["eigenvalue_re_im_1_s"][1] != 0]
    if not osc:
        return None
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(5.4 * len(osc), 6.2))
        for k, c in enumerate(osc):
            ax = fig.add_subplot(1, len(osc), k + 1, projection="polar")
            for s, mag, ph in zip(c["states"], c["magnitude"], c["phase_deg"]):
                if s in ("q", "p", "r"):
                    continue
                th = math.radians(ph)
                ax.annotate("", xy=(th, mag), xytext=(0, 0),
                            arrowprops=dict(arrowstyle="-|>", lw=2.2, color=_COLORS.get(c["mode"], "k")))
                # a small phasor's label sits out along its direction, clear of the others at the centre; a
                # phasor along the real axis has its label above the arrowhead, not on it
                r_lab = max(mag, 0.3) + 0.12
                th_lab = th + (0.12 if abs(math.sin(th)) < 0.2 else 0.0)
                ax.annotate(f"{s}\n{mag:.3g}", xy=(th_lab, r_lab), fontsize=11, ha="center",
                            va="center", bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8))
            ax.set_ylim(0, 1.35)
            ax.set_yticklabels([])
            ax.set_title(f"{_TITLES.get(c['mode'], c['mode'])}\n(relative to {c['reference']})", fontsize=12.5,
                         pad=18)
        fig.suptitle("Mode content: eigenvector phasors, velocities as angles", fontsize=13)
        fig.tight_layout(rect=(0, 0.03, 1, 0.92))
    return fig


def plot_bode(pairs):
    """Bode plots of (model, output, input, modes) pairs: magnitude [dB of unit/unit] and phase."""
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(6.5 * len(pairs), 8))
        ax = fig.subplots(2, len(pairs), squeeze=False)
        for j, (m, out, inp, an, label) in enumerate(pairs):
            io_, ii = [s.lower() for s in m.states].index(out), m.inputs.index(inp)
            w = np.logspace(-3, 2, 800)
            sys = control.ss(m.A, m.B[:, [ii]], np.eye(len(m.states))[[io_]], np.zeros((1, 1)))
            H = np.array([complex(np.squeeze(sys(1j * x))) for x in w])
            mag = 20 * np.log10(np.maximum(np.abs(H), 1e-300))
            ph = np.degrees(np.unwrap(np.angle(H)))
            ax[0, j].semilogx(w, mag, "k")
            ax[1, j].semilogx(w, ph, "k")
            for md in an.modes:
                wn = md.wn_rad_s or (abs(md.eigenvalue.real) if md.eigenvalue.real else None)
                if wn and 1e-3 < wn < 1e2:
                    for a in ax[:, j]:
                        a.axvline(wn, color=_COLORS.get(md.name, "0.5"), ls="--", lw=1.3,
                                  label=f"{_TITLES.get(md.name, md.name)} {wn:.3g} rad/s")
            unit = f"({m.state_units[io_]})/({m.input_units[ii]})"
            ax[0, j].set_ylabel(f"|{label}| [dB re 1 {unit}]")
            ax[1, j].set_ylabel(f"phase of {label} [deg]")
            ax[1, j].set_xlabel("frequency [rad/s]")
            ax[0, j].set_title(label)
            ax[0, j].legend(fontsize=9, loc="lower left")
        fig.suptitle("Frequency responses of the full models (mode frequencies dashed)", fontsize=13)
        fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


def _steady_state(m):
    """−A⁻¹B per input (the Final Value Theorem, 5.33), or None where A is singular."""
    keep = [i for i, s in enumerate(m.states) if s.lower() not in ("psi", "h")]
    drop = [i for i in range(len(m.states)) if i not in keep]
    A_all = np.asarray(m.A, float)
    A = A_all[np.ix_(keep, keep)]
    if abs(np.linalg.det(A)) < 1e-12 * max(1.0, np.abs(A).max()) ** len(keep):
        return None
    if drop and np.abs(A_all[np.ix_(keep, drop)]).max() > 1e-9 * max(1.0, np.abs(A).max()):
        return None         # the heading (or height) feeds back (a climb's g sin γ ψ): no steady state
    dropped = [m.states[i] for i in drop]
    X = -np.linalg.solve(A, np.asarray(m.B, float)[keep])
    # round-off of a zero (the roll rate in a steady turn) shown as the zero it is
    X[np.abs(X) < 1e-9 * max(1.0, float(np.abs(X).max()))] = 0.0
    return dict(states=[m.states[i] for i in keep], units=[m.state_units[i] for i in keep],
                inputs=list(m.inputs), input_units=list(m.input_units), per_unit_input=X.tolist(),
                left_out=dropped)


def linear_markdown(result: dict, content: list[dict], steady: list[dict], figures: dict) -> str:
    """The report's text."""
    L = ["# Linear model report", "", f"Source: {result.get('source', '')}.", ""]
    tr = result.get("trim")
    if tr:
        keys = [("altitude_m", "altitude", "m"), ("V_tas_m_s", "true airspeed", "m/s"),
                ("V_cas_m_s", "calibrated airspeed", "m/s"), ("alpha_rad", "incidence α", "rad"),
                ("theta_rad", "pitch attitude θ", "rad"), ("elevator_rad", "elevator η", "rad"),
                ("throttle", "throttle", "(0-1)"), ("weight_N", "weight", "N"), ("cg_h", "cg h", "c̄")]
        cond = [f"{lab} {_f(tr.get(k))} {u}" + (f" ({_f(tr[k] * _DEG, '.3g')}°)" if u == "rad" else "")
                for k, lab, u in keys if tr.get(k) is not None]
        if cond:
            L += ["Trim: " + ", ".join(cond) + ".", ""]
    L += ["## Modes", "",
          "| mode | eigenvalue [1/s] | ω_n [rad/s] | ζ | period [s] | T [s] | t½ or t₂ [s] | model |",
          "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for md in result["modes"]:
        re, im = md["eigenvalue_re_im_1_s"]
        ev = f"{re:.5g}" + (f" ± {abs(im):.5g}j" if im else "")
        th = md.get("time_to_half_s") or md.get("time_to_double_s")
        tt = "" if th is None else (" (t₂)" if md.get("time_to_double_s") else "")
        L.append(f"| {_TITLES.get(md['name'], md['name'])} | {ev} | {_f(md.get('wn_rad_s'))} | "
                 f"{_f(md.get('zeta'), '.3f')} | {_f(md.get('period_s'))} | {_f(md.get('time_constant_s'))} | "
                 f"{_f(th)}{tt} | {_cell(md.get('model', ''))} |")
    aps = result.get("approximations") or []
    if aps:
        L += ["", "## Reduced-order approximations (Cook §6.3, §7.3)", "",
              "Each beside the full decoupled model's mode (the phugoid's: the [u, w, q, θ] model's), "
              "in stability axes (`docs/reduced-order.md`).", "",
              "| mode | approximation | equals | approximation | full model | error |",
              "| --- | --- | --- | --- | --- | --- |"]
        for a in aps:
            val, ref, err = approximation_texts(a)
            L.append(f"| {_TITLES.get(a['mode'], a['mode'])} | {_cell(a['label'])} | {_cell(a['formula'])} | {val} | "
                     f"{ref or '—'} | {err or '—'} |")
    if content:
        L += ["", "## Mode content (eigenvectors; Examples 5.7, 6.1)", "",
              "Magnitude and phase of each state relative to the mode's largest angle (velocities as angles, "
              "divided by V₀; stability axes). Rates are λ times their angle.", ""]
        for c in content:
            L += [f"**{_TITLES.get(c['mode'], c['mode'])}** (relative to {c['reference']}): " +
                  ", ".join(f"{s} {mag:.3g} ∠{ph:+.0f}°" for s, mag, ph in
                            zip(c["states"], c["magnitude"], c["phase_deg"])), ""]
    if steady:
        L += ["## Steady state after a step (Final Value Theorem, 5.33): per degree of a surface", ""]
        for s in steady:
            out = {"psi": "the heading", "h": "the height"}
            left = " and ".join(out.get(x, x) for x in s.get("left_out") or [])
            # per degree of a surface (per unit of a throttle): the numbers a reader compares with a test
            per = [(math.pi / 180.0, f"per 1° of {i}") if u == "rad" else (1.0, f"per unit {i} [{u}]")
                   for i, u in zip(s["inputs"], s["input_units"])]
            n_left = len(s.get("left_out") or [])
            note = f" ({left} left out: {'it ramps' if n_left == 1 else 'they ramp'})" if left else ""
            L += [f"{_cell(s['model'])}, in stability axes{note}:", "",
                  "| state | " + " | ".join(p[1] for p in per) + " |", "| --- |" + " --- |" * len(per)]
            for k, (st, u) in enumerate(zip(s["states"], s["units"])):
                L.append(f"| {st} [{u}] | " + " | ".join(_f(row * f) for row, (f, _) in zip(s["per_unit_input"][k], per))
                         + " |")
            L.append("")
    L += ["## Transfer functions (factored; k (s + 1/T)(s² + 2ζωs + ω²) / Δ(s))", ""]
    L += [f"- `{t['text']}`" for t in result.get("transfer_functions", [])]
    if figures:
        L += ["", "## Figures", ""]
        for key, (name, caption) in figures.items():
            L += [f"**{caption}**", "", f"![{caption}]({name})", ""]
    notes = result.get("notes") or []
    if notes:
        L += ["## Notes", ""] + [f"- {_cell(n)}" for n in notes]
    return "\n".join(L).rstrip() + "\n"


def write_linear_report(result: dict, models, out_dir) -> dict:
    """Write README.md, results.json and the figures for ``models`` (the decoupled longitudinal and
    lateral ones ``linear_command`` analysed) into ``out_dir``; return the paths written."""
    out = Path(out_dir)
    figures: dict[str, tuple[str, str]] = {}
    content, steady, bode = [], [], []
    paths = []

    def save(fig, key, name, caption):
        if fig is None:
            return
        paths.append(str(_save(fig, out / name)))
        figures[key] = (name, caption)

    for model in models:
        m, an, aps = _prep(model)
        low = [s.lower() for s in m.states]
        axes = "longitudinal" if "u" in low else "lateral"
        save(plot_poles(an, aps, f"{model.name}"), f"poles-{axes}", f"poles-{axes}.png",
             f"{axes.capitalize()} roots and their approximations")
        content += mode_content(m, an)
        ss = _steady_state(m)
        if ss:
            steady.append(dict(ss, model=model.name))
        if axes == "longitudinal" and "eta" in m.inputs and all(_idx(m, s) is not None for s in ("u", "w", "q", "theta")):
            save(plot_elevator_step(m, an, aps), "step-elevator", "step-elevator.png",
                 "Elevator step: short and long term, with the approximations")
            bode.append((m, "q", "eta", an, "q/η"))
        if axes == "lateral" and all(_idx(m, s) is not None for s in ("v", "p", "r", "phi")):
            if "xi" in m.inputs:
                save(plot_lateral_step(m, an, aps, "xi", -math.radians(1.0)), "step-aileron", "step-aileron.png",
                     "Aileron step, with the roll approximation")
            if "zeta" in m.inputs:
                save(plot_lateral_step(m, an, aps, "zeta", -math.radians(1.0)), "step-rudder", "step-rudder.png",
                     "Rudder step, with the Dutch-roll approximations")
                bode.append((m, "r", "zeta", an, "r/ζ"))
    save(plot_mode_content(content), "mode-content", "mode-content.png", "Mode content of the oscillatory modes")
    if bode:
        save(plot_bode(bode), "bode", "bode.png", "Frequency responses")
    md = linear_markdown(result, content, steady, figures)
    readme = atomic_write_text(out / "README.md", md)
    res = dict(result, mode_content=content, steady_state=steady,
               figures={k: v[0] for k, v in figures.items()})
    js = atomic_write_text(out / "results.json", json.dumps(jsonable(res), indent=2, ensure_ascii=False))
    written = {"report": str(readme), "results": str(js), "figures": paths}
    record_outputs(out, written, writer="linear")
    return written
