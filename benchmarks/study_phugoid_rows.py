"""Where the phugoid's error in turbulence sits: row by row against the linearisation.

A study, not a pass/fail benchmark. For one aircraft it flies the phugoid as the mode campaign
flies it (``lab.modes.run_modes``: the same manoeuvre, noise level, record rate and per-flight
seeds, so seed 1000 here is seed 1000 of ``benchmarks/bench_modes.py``), identifies each record by
least squares (the method reported in turbulence) and prints the ω_n / ζ error

* as identified;
* with one row (or rows) of the identified A replaced by the linearisation's (``--swap``): the
  row whose substitution removes the bias is the row that holds it;
* and each derivative's first-order contribution to the ω_n error, (∂ω_n/∂A_ij) ΔA_ij / ω_n
  (``lab.ident.budget.eigenvalue_sensitivity``), mean and sd over the seeds.

    python benchmarks/study_phugoid_rows.py [--aircraft c172p] [--seeds 10] [--first-seed 1000]
        [--noise light] [--out FILE]

Experiments on the aircraft itself run on a copy of its JSBSim model in a root of your own,
``FLIGHTLAB_MODELS_ROOT=/tmp/root`` (``aircraft/c172p/`` copied from the jsbsim package, its
``engine`` and ``systems`` folders linked). The ones recorded in docs/modes.md ("The phugoid's bias
is in its pitch row") replaced in ``c172p.xml``: ``velocities/q-aero-rad_sec`` by
``velocities/q-rad_sec`` (no rotary gust in the pitch damping), ``aero/function/qbar-induced-psf``
by ``aero/qbar-psf`` (no slipstream on the elevator), ``<property>aero/alphadot-rad_sec</property>``
by ``<value>0.0</value>`` (no α̇ terms).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from lab import units as U
from lab.flight.aircraft import Aircraft
from lab.flight.excite import MODES, aircraft_class, manoeuvre
from lab.flight.linearise import linearise
from lab.flight.trim import FlightCondition, trim
from lab.ident.budget import eigenvalue_sensitivity
from lab.ident.pipeline import identify_mode
from lab.io import atomic_write_text
from lab.modes.campaign import MODE_SIM_RATE_HZ, NOISE_LEVELS, RECORD_RATE_HZ, _fly

#: the benchmark's test points (benchmarks/bench_modes.py CASES); the pa28 moved from 90 to 83 KCAS (its trim α
#: mid-facet: docs/modes.md, "The pa28's test point"): the pa28 numbers documented before that are at 90
CONDITIONS = {"c172p": (4000.0, 100.0), "pa28": (4000.0, 83.0), "jetstream": (10000.0, 160.0)}
ROWS = {"u": [0], "w": [1], "q": [2], "u,w": [0, 1], "theta,h": [3, 4]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--aircraft", default="c172p", choices=sorted(CONDITIONS))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--noise", default="light", choices=("calm", "light", "moderate"))
    ap.add_argument("--out", help="also write the rows as JSON here")
    a = ap.parse_args(argv)

    alt_ft, kcas = CONDITIONS[a.aircraft]
    ac = Aircraft.load(a.aircraft)
    ac.set_sim_rate(MODE_SIM_RATE_HZ)
    cond = FlightCondition(alt_ft * U.FT_TO_M, V_cas_m_s=kcas * U.KT_TO_M_S)
    trim(ac, cond)
    lin = linearise(ac.fdm)
    # the campaign's truth: the as-flown linearisation when it was made (lab.flight.linearise)
    truth_model = (lin.flown if lin.truth_source == "flown" else lin.continuous).longitudinal_with_height
    At, names = truth_model.A, list(truth_model.states)
    lam_all = np.linalg.eigvals(At)
    osc = [lam for lam in lam_all if lam.imag > 0]
    lam_t = complex(min(osc, key=abs))                      # the slower pair: the phugoid
    _, dlam = eigenvalue_sensitivity(At, lam_t)
    sens_wn = np.real(np.conj(lam_t) * dlam) / abs(lam_t) ** 2      # relative ω_n per unit A_ij
    preset, turbulence = NOISE_LEVELS[a.noise]
    man = manoeuvre("phugoid", aircraft_class(ac.mass_properties().mass_kg), turbulent=turbulence is not None)
    k = MODES.index("phugoid")

    errors = {"identified": []} | {f"truth {r} row" + ("s" if "," in r else ""): [] for r in ROWS}
    contrib = []
    for seed in range(a.first_seed, a.first_seed + a.seeds):
        seq = np.random.SeedSequence(seed).spawn(2 * len(MODES))[2 * k]
        rec = _fly(ac, cond, man, RECORD_RATE_HZ["phugoid"], preset, turbulence, seq)
        res = identify_mode(rec, "phugoid", methods=["equation_error"]).results["equation_error"]
        st = list(res.states)
        missing = [n for n in names if n not in st]
        if missing:
            raise SystemExit(f"the identified model has no {missing} state (the height is fitted in turbulence only)")
        idx = [st.index(n) for n in names]
        Ae = res.A[np.ix_(idx, idx)]
        for label, rows in [("identified", [])] + [(lb, ROWS[r]) for lb, r in zip(list(errors)[1:], ROWS)]:
            H = Ae.copy()
            H[rows] = At[rows]
            ev = np.linalg.eigvals(H)
            lam = ev[np.argmin(np.abs(ev - lam_t))]
            errors[label].append((abs(lam) / abs(lam_t) - 1.0, -lam.real / abs(lam) + lam_t.real / abs(lam_t)))
        contrib.append(sens_wn * (Ae - At))
        print(f"seed {seed}: ω_n {100 * errors['identified'][-1][0]:+.2f} %", file=sys.stderr)

    out = {"aircraft": a.aircraft, "noise": a.noise, "seeds": [a.first_seed, a.first_seed + a.seeds - 1],
           "manoeuvre": man.description, "truth": {"wn_rad_s": abs(lam_t), "zeta": -lam_t.real / abs(lam_t)},
           "rows": {}, "contributions_to_wn": []}
    for label, v in errors.items():
        v = np.array(v)
        out["rows"][label] = {"wn_rel_error": {"bias": float(v[:, 0].mean()), "spread": float(v[:, 0].std(ddof=1)),
                                               "max_abs": float(np.abs(v[:, 0]).max())},
                              "zeta_error": {"bias": float(v[:, 1].mean()), "spread": float(v[:, 1].std(ddof=1))}}
        print(f"{label:>18}: ω_n {100 * v[:, 0].mean():+.2f} ± {100 * v[:, 0].std(ddof=1):.2f} % "
              f"(worst {100 * np.abs(v[:, 0]).max():.2f} %), ζ {v[:, 1].mean():+.4f} ± {v[:, 1].std(ddof=1):.4f}")
    C = np.array(contrib)
    m, s = C.mean(0), C.std(0, ddof=1)
    print("first-order contributions to the ω_n error (mean ± sd over the seeds), the larger ones:")
    for i, j in sorted(np.ndindex(m.shape), key=lambda ij: -(abs(m[ij]) + s[ij])):
        if abs(m[i, j]) + s[i, j] < 0.002:
            break
        out["contributions_to_wn"].append({"cell": f"A[{names[i]},{names[j]}]", "truth": float(At[i, j]),
                                           "mean": float(m[i, j]), "sd": float(s[i, j])})
        print(f"  A[{names[i]},{names[j]}] (truth {At[i, j]:+.4g}): {100 * m[i, j]:+.2f} ± {100 * s[i, j]:.2f} %")
    if a.out:
        atomic_write_text(Path(a.out), json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
