"""Tuning and verification script for the lab's `jetstream` (not part of the lab's API).

Flies the book's static-stability test (Cook, Examples 3.2 and 3.3) on the JSBSim model and
reports the flight-test neutral points, plus the frozen-state (aerodynamic) neutral points, a trim
envelope check and the linearised modes. Results go to stdout as JSON; TUNING.md quotes them.

    /work/venv/bin/python jsbsim_models/aircraft/jetstream/tune.py flight-test [--power-off]
    /work/venv/bin/python jsbsim_models/aircraft/jetstream/tune.py frozen
    /work/venv/bin/python jsbsim_models/aircraft/jetstream/tune.py envelope
    /work/venv/bin/python jsbsim_models/aircraft/jetstream/tune.py modes

Flight-test procedure (as the book's test was flown): at each cg, trim at the reference speed
(JSBSim full trim) and set the tab for zero hinge moment (re-trimming until C_H = 0); then hold
throttle and tab and re-trim at each test speed with the elevator only — a private fixed-throttle
least-squares trim with unknowns alpha, gamma, elevator, aileron, rudder, beta and the six body
accelerations as residuals. eta and C_H are fitted against C_L = W/(qbar S); the slopes against h
give h_n and h_n' at their zero crossings.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

import jsbsim

ROOT = Path(__file__).resolve().parents[2]          # jsbsim_models/
sys.path.insert(0, str(ROOT.parent))
from lab.aircraft_design.jetstream import design_neutral_points, load_design, write_files  # noqa: E402
from lab.units import IN_TO_M, KG_TO_LB  # noqa: E402

D = load_design()
MODEL_ROOT = ROOT        # replaced by a temporary root when --set overrides the design
CBAR_IN = D["geometry.mac_m"] / IN_TO_M
XLE_IN = D["geometry.x_lemac_m"] / IN_TO_M
ETA_MAX = D["elevator.max_rad"]


def make_fdm():
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(MODEL_ROOT))
    fdm.set_output_path(tempfile.mkdtemp(prefix="jetstream-tune-"))
    fdm.set_debug_level(0)
    if not fdm.load_model("jetstream"):
        raise RuntimeError("could not load jetstream")
    return fdm


def h_of(fdm) -> float:
    return (fdm["inertia/cg-x-in"] - XLE_IN) / CBAR_IN


def set_loading(fdm, h: float, mass_kg: float) -> None:
    """Payload sets the weight, ballast sets the cg (both at z = 0)."""
    empty_like = D["mass.empty_kg"] + 2 * D["mass.fuel_default_kg"] + D["mass.ballast_kg"]
    payload = mass_kg - empty_like
    if payload < 0:
        raise ValueError(f"{mass_kg} kg is below the lightest loading {empty_like} kg")
    fdm["inertia/pointmass-weight-lbs[1]"] = payload * KG_TO_LB
    x_nom_in = (D["geometry.x_lemac_m"] + D["mass.nominal_cg_h"] * D["geometry.mac_m"]) / IN_TO_M
    dx_in = (h - D["mass.nominal_cg_h"]) * CBAR_IN * mass_kg / D["mass.ballast_kg"]
    if abs(dx_in) * IN_TO_M > D["mass.ballast_travel_m"] + 1e-9:
        raise ValueError(f"cg h={h} at {mass_kg} kg needs ballast {dx_in * IN_TO_M:+.2f} m off nominal")
    fdm["inertia/pointmass-location-X-inches[0]"] = x_nom_in + dx_in


def start(fdm, vc_kt: float, alt_ft: float = 10000.0, throttle: float = 0.5) -> None:
    fdm["ic/h-sl-ft"] = alt_ft
    fdm["ic/vc-kts"] = vc_kt
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm.run_ic()
    for i in (0, 1):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle
    fdm["propulsion/set-running"] = -1
    fdm["gear/gear-cmd-norm"] = 0
    fdm["gear/gear-pos-norm"] = 0
    fdm.run()


def jsbsim_trim(fdm) -> None:
    fdm["simulation/do_simple_trim"] = 1


def hinge(fdm) -> float:
    return fdm["fcs/hinge-moment-coeff"]


def trim_reference(fdm, vc_kt: float, alt_ft: float = 10000.0) -> None:
    """JSBSim full trim at the reference speed, tab set for zero hinge moment."""
    start(fdm, vc_kt, alt_ft)
    jsbsim_trim(fdm)
    for _ in range(8):
        ch = hinge(fdm)
        if abs(ch) < 1e-6:
            break
        k = fdm["aero/slipstream-factor"]
        fdm["fcs/tab-cmd-rad"] = fdm["fcs/tab-cmd-rad"] - ch / (k * D["elevator.b3_per_rad"])
        jsbsim_trim(fdm)


UNKNOWNS = ("ic/alpha-deg", "ic/gamma-deg", "fcs/pitch-trim-cmd-norm", "fcs/aileron-cmd-norm",
            "fcs/rudder-cmd-norm", "ic/beta-deg")
RESID = ("accelerations/udot-ft_sec2", "accelerations/vdot-ft_sec2", "accelerations/wdot-ft_sec2",
         "accelerations/pdot-rad_sec2", "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2")


def _evaluate(fdm, x, vc_kt, alt_ft):
    fdm["ic/h-sl-ft"] = alt_ft
    fdm["ic/vc-kts"] = vc_kt
    fdm["ic/phi-deg"] = 0.0
    for name, v in zip(UNKNOWNS, x):
        fdm[name] = v
    fdm.run_ic()
    fdm.get_propulsion().get_steady_state()
    fdm.run_ic()
    r = np.array([fdm[n] for n in RESID])
    r[3:] *= 10.0
    return r


def fixed_throttle_trim(fdm, vc_kt, x0, alt_ft=10000.0):
    sol = least_squares(lambda x: _evaluate(fdm, x, vc_kt, alt_ft), x0, diff_step=1e-4,
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    r = _evaluate(fdm, sol.x, vc_kt, alt_ft)
    return sol.x, float(np.max(np.abs(r)))


def current_x(fdm):
    return np.array([fdm["aero/alpha-deg"], fdm["flight-path/gamma-deg"], fdm["fcs/pitch-trim-cmd-norm"],
                     fdm["fcs/aileron-cmd-norm"], fdm["fcs/rudder-cmd-norm"], fdm["aero/beta-deg"]])


def record(fdm):
    q, S = fdm["aero/qbar-psf"], fdm["metrics/Sw-sqft"]
    return {
        "vc_kt": fdm["velocities/vc-kts"], "h": h_of(fdm),
        "CL_weight": fdm["inertia/weight-lbs"] / (q * S),
        "CL_aero": fdm["forces/fwz-aero-lbs"] / (q * S),
        "eta_rad": fdm["fcs/elevator-pos-rad"], "C_H": fdm["fcs/hinge-moment-coeff"],
        "stick_force_N": fdm["fcs/stick-force-N"], "tab_rad": fdm["fcs/tab-pos-rad"],
        "gamma_deg": fdm["flight-path/gamma-deg"], "throttle": fdm["fcs/throttle-cmd-norm[0]"],
        "alpha_deg": fdm["aero/alpha-deg"], "k_s": fdm["aero/slipstream-factor"],
    }


def flight_test(cgs=(0.15, 0.22, 0.29, 0.36), mass_kg=6500.0, v_ref=150.0,
                speeds=(120, 130, 140, 150, 160, 175, 190, 205), power_on=True, alt_ft=10000.0):
    per_cg = []
    for h in cgs:
        fdm = make_fdm()
        fdm["aero/power-effects-on"] = 1.0 if power_on else 0.0
        set_loading(fdm, h, mass_kg)
        trim_reference(fdm, v_ref, alt_ft)
        ref = record(fdm)
        x_ref = current_x(fdm)
        pts = []
        # continuation in speed from the reference point, down and then up
        for branch in (sorted([v for v in speeds if v <= v_ref], reverse=True),
                       sorted([v for v in speeds if v > v_ref])):
            x0 = x_ref
            for v in branch:
                x, res = fixed_throttle_trim(fdm, v, x0, alt_ft)
                rec = record(fdm)
                rec["max_residual"] = res
                rec["converged"] = bool(res < 1e-6 and abs(rec["eta_rad"]) < 0.99 * ETA_MAX)
                if rec["converged"]:
                    x0 = x
                    pts.append(rec)
        pts.sort(key=lambda p: p["vc_kt"])
        CL = np.array([p["CL_weight"] for p in pts])
        eta = np.array([p["eta_rad"] for p in pts])
        ch = np.array([p["C_H"] for p in pts])
        s_eta = np.polyfit(CL, eta, 1)[0]
        s_ch = np.polyfit(CL, ch, 1)[0]
        # local slopes at the reference C_L from a quadratic fit (non-linearity indicator)
        q_eta = np.polyfit(CL, eta, 2)
        per_cg.append({"h": h_of(fdm), "ref": ref, "points": pts, "deta_dCL": s_eta, "dCH_dCL": s_ch,
                       "eta_quadratic": q_eta.tolist()})
    hs = np.array([c["h"] for c in per_cg])
    se = np.array([c["deta_dCL"] for c in per_cg])
    sc = np.array([c["dCH_dCL"] for c in per_cg])
    pe = np.polyfit(hs, se, 1)
    pc = np.polyfit(hs, sc, 1)
    return {"power_on": power_on, "mass_kg": mass_kg, "v_ref_kcas": v_ref, "alt_ft": alt_ft,
            "h_n_flight_test": float(-pe[1] / pe[0]), "h_n_free_flight_test": float(-pc[1] / pc[0]),
            "per_cg": per_cg}


def frozen(h=0.275, mass_kg=6500.0, vc_kt=160.0, alt_ft=10000.0, power_on=False):
    """Frozen-state neutral points: C_m and C_L at alpha0 +- 0.5 deg, alpha-dot terms removed."""
    fdm = make_fdm()
    fdm["aero/power-effects-on"] = 1.0 if power_on else 0.0
    set_loading(fdm, h, mass_kg)
    start(fdm, vc_kt, alt_ft)
    jsbsim_trim(fdm)
    a0 = fdm["aero/alpha-deg"]
    hh = h_of(fdm)

    def cmcl():
        q, S, c = fdm["aero/qbar-psf"], fdm["metrics/Sw-sqft"], fdm["metrics/cbarw-ft"]
        m = fdm["moments/m-aero-lbsft"] - fdm["aero/coefficient/Cm_alphadot_tail"]
        L = fdm["forces/fwz-aero-lbs"] - fdm["aero/coefficient/CL_alphadot_tail"]
        return m / (q * S * c), L / (q * S)

    fixed = []
    for da in (-0.5, 0.5):
        fdm["ic/alpha-deg"] = a0 + da
        fdm.run_ic()
        fixed.append(cmcl())
    cmd0 = fdm["fcs/pitch-trim-cmd-norm"] + fdm["fcs/elevator-cmd-norm"]
    free = []
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    for da in (-0.5, 0.5):
        fdm["ic/alpha-deg"] = a0 + da
        fdm["fcs/elevator-cmd-norm"] = cmd0
        fdm.run_ic()
        fdm["fcs/elevator-cmd-norm"] = fdm["fcs/elevator-float-rad"] / ETA_MAX
        fdm.run_ic()
        free.append(cmcl())
    hn = hh - (fixed[1][0] - fixed[0][0]) / (fixed[1][1] - fixed[0][1])
    hnf = hh - (free[1][0] - free[0][0]) / (free[1][1] - free[0][1])
    return {"h": hh, "h_n_frozen": hn, "h_n_free_frozen": hnf, "power_on": power_on}


def envelope(cgs=(0.15, 0.40), masses=(5000.0, 6950.0), speeds=(110, 165, 220), alt_ft=10000.0,
             fly_s=30.0):
    out = []
    for m in masses:
        for h in cgs:
            for v in speeds:
                fdm = make_fdm()
                set_loading(fdm, h, m)
                row = {"mass_kg": m, "h": h, "vc_kt": v}
                try:
                    start(fdm, v, alt_ft)
                    jsbsim_trim(fdm)
                    row.update(trim="ok", eta_deg=math.degrees(fdm["fcs/elevator-pos-rad"]),
                               alpha_deg=fdm["aero/alpha-deg"], throttle=fdm["fcs/throttle-cmd-norm[0]"],
                               stick_force_N=fdm["fcs/stick-force-N"])
                    v0, g0 = fdm["velocities/vc-kts"], fdm["flight-path/gamma-deg"]
                    for _ in range(int(fly_s * 120)):
                        fdm.run()
                    row.update(dV_kt=fdm["velocities/vc-kts"] - v0,
                               dgamma_deg=fdm["flight-path/gamma-deg"] - g0,
                               phi_deg=fdm["attitude/phi-deg"])
                except Exception as exc:  # report, keep going
                    row.update(trim=f"FAILED: {exc}")
                out.append(row)
    return out


def _modes(A, names):
    ev = np.linalg.eigvals(A)
    res = []
    for lam in ev:
        if abs(lam.imag) > 1e-6:
            if lam.imag > 0:
                wn = abs(lam)
                res.append({"type": "oscillatory", "wn_rad_s": wn, "zeta": -lam.real / wn})
        else:
            res.append({"type": "real", "lambda_1_s": lam.real,
                        "time_constant_s": (-1 / lam.real) if lam.real != 0 else math.inf})
    return res


def modes(vc_kt=180.0, alt_ft=10000.0, h=0.275, mass_kg=6500.0):
    fdm = make_fdm()
    set_loading(fdm, h, mass_kg)
    start(fdm, vc_kt, alt_ft)
    jsbsim_trim(fdm)
    dt = fdm.get_delta_t()
    lin = jsbsim.FGLinearization(fdm)      # first call can be off (jsbsim-notes); use the second
    fdm.set_dt(dt)
    lin = jsbsim.FGLinearization(fdm)
    fdm.set_dt(dt)
    names = list(lin.x_names)
    A = np.array(lin.system_matrix)
    lon = [names.index(n) for n in ("Vt", "Alpha", "Q", "Theta")]
    lat = [names.index(n) for n in ("Beta", "P", "R", "Phi")]
    return {"vc_kt": vc_kt, "alt_ft": alt_ft, "h": h_of(fdm), "mass_kg": mass_kg, "states": names,
            "longitudinal": _modes(A[np.ix_(lon, lon)], lon),
            "lateral": _modes(A[np.ix_(lat, lat)], lat)}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["flight-test", "frozen", "envelope", "modes", "design"])
    ap.add_argument("--power-off", action="store_true")
    ap.add_argument("--brief", action="store_true", help="omit per-point records")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="override a design value (the XML goes to a temporary root)")
    args = ap.parse_args(argv)
    if args.set:
        global D, MODEL_ROOT
        D = D.replace(**{k.replace(".", "__"): float(v) for k, v in (a.split("=") for a in args.set)})
        MODEL_ROOT = Path(tempfile.mkdtemp(prefix="jetstream-root-"))
        write_files(D, MODEL_ROOT)
    if args.what == "flight-test":
        r = flight_test(power_on=not args.power_off)
        if args.brief:
            for c in r["per_cg"]:
                c.pop("points")
    elif args.what == "frozen":
        r = [frozen(h=h) for h in (0.15, 0.275, 0.40)]
    elif args.what == "envelope":
        r = envelope()
    elif args.what == "modes":
        r = [modes(vc_kt=v) for v in (140.0, 200.0)]
    else:
        r = design_neutral_points(D)
    print(json.dumps(r, indent=1, default=float))


if __name__ == "__main__":
    main()
