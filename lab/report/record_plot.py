"""Time-history figure of a flight record: the channels a flight-test engineer looks at first.

Drawing only: takes a :class:`lab.records.FlightRecord`, flies nothing. Headless (Agg).
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io import atomic_path  # noqa: E402

__all__ = ["plot_record"]

_DEG = 180.0 / math.pi

# (title, [(channel, label, scale)], unit)
_PANELS_LON = [
    ("Airspeed", [("V_tas_m_s", "V TAS", 1.0), ("V_cas_m_s", "V CAS", 1.0)], "m/s"),
    ("Incidence and attitude", [("alpha_rad", "α", _DEG), ("theta_rad", "θ", _DEG), ("gamma_rad", "γ", _DEG)], "deg"),
    ("Pitch rate", [("q_rad_s", "q", _DEG)], "deg/s"),
    ("Normal load factor", [("nz", "n_z", 1.0)], "g"),
    ("Height", [("h_m", "h", 1.0)], "m"),
]
_PANELS_LAT = [
    ("Sideslip and bank", [("beta_rad", "β", _DEG), ("phi_rad", "φ", _DEG)], "deg"),
    ("Roll and yaw rate", [("p_rad_s", "p", _DEG), ("r_rad_s", "r", _DEG)], "deg/s"),
]
_PANEL_CONTROLS = ("Controls (Cook signs)", [("elevator_rad", "η", _DEG), ("aileron_rad", "ξ", _DEG),
                                              ("rudder_rad", "ζ", _DEG), ("tab_rad", "β_η", _DEG)], "deg")


def _moves(x: np.ndarray) -> bool:
    return x.size > 1 and float(np.nanmax(x) - np.nanmin(x)) > 1e-6


def plot_record(record, path: str | Path, *, title: str | None = None) -> Path:
    """Draw the main channels of ``record`` against time and write a PNG atomically.

    Lateral panels are added when the lateral channels move; the stick force when modelled.
    """
    panels = list(_PANELS_LON)
    if any(c in record.channels and _moves(record[c]) for c in ("p_rad_s", "r_rad_s", "phi_rad", "beta_rad")):
        panels += _PANELS_LAT
    panels.append(_PANEL_CONTROLS)
    if "stick_force_N" in record.channels:
        panels.append(("Stick force (+ pull)", [("stick_force_N", "F_η", 1.0)], "N"))
    if "throttle" in record.channels:
        panels.append(("Throttle", [("throttle", "throttle", 1.0)], "0..1"))
    t = record.t_s
    n = len(panels)
    ncols = 2
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(12, 2.3 * nrows + 0.8), sharex=True, squeeze=False)
    for ax, (ptitle, chans, unit) in zip(axes.flat, panels):
        drawn = False
        for ch, label, scale in chans:
            if ch in record.channels:
                y = record[ch] * scale
                if ptitle.startswith("Controls") and not _moves(y) and ch != "elevator_rad":
                    continue
                ax.plot(t, y, lw=1.3, label=label)
                drawn = True
        ax.set_title(ptitle, fontsize=10, loc="left")
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
        # the controls' legend always (review: with one surface moving, which one it was went unsaid)
        if drawn and (len(ax.lines) > 1 or ptitle.startswith("Controls")):
            ax.legend(fontsize=8, loc="best", ncol=len(ax.lines))
        ax.ticklabel_format(axis="y", useOffset=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    # the lowest panel drawn in each column carries the time axis (review: with an odd number of panels
    # the right column's bottom slot is empty, and its last panel had no time labels)
    for col in range(ncols):
        shown = [axes[r, col] for r in range(nrows) if r * ncols + col < n]
        if shown:
            shown[-1].set_xlabel("time [s]")
            shown[-1].xaxis.set_tick_params(labelbottom=True)
    meta = record.meta
    sup = title or (f"{meta.get('aircraft', '')} — {meta.get('condition_text', '')}, "
                    f"h = {meta.get('cg_h', float('nan')):.3f} c̄, W = {meta.get('weight_N', float('nan')) / 1000:.1f} kN")
    fig.suptitle(sup, fontsize=11)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
