"""The spiral in MIL-F-8785C light turbulence: which manoeuvre and which estimator.

A study, not a pass/fail benchmark. For each seed it flies the spiral as the five-mode campaign
flies it (``lab.modes.campaign``: same condition, rates, light instrumentation, the campaign's seed
stream for the spiral, so seed S here is the campaign's seed S), either the turbulence variant
(``--manoeuvre held``: three times the pulse, the bank held at 15 deg and released, alternating
sides; ``lab.flight.excite.TURBULENT_SPIRAL``) or the pulse alone (``--manoeuvre pulse``, the
still-air default), and reads the spiral's root by

* ``free_response``: the modal method's fit of the free response (``identify_modal``), the gusts'
  wander of the bank taken as measurement noise;
* ``process_noise``: the bank's 3 s means as a first-order process the gusts drive
  (``identify_spiral_in_gusts``), what the pipeline reports in turbulence;
* ``process_noise_true_roll_gust``: the same with the simulator's own roll gust
  (``p_gust_rad_s``, which no sensor at the cg measures) as a measured disturbance: an oracle, the
  best this estimator could do if the roll gust were known;

against the linearisation as flown. Prints bias, spread, worst error, the count within 0.01 1/s,
the errors' spread in units of their standard errors and the intervals' coverage; writes JSON.

    python benchmarks/study_spiral_gusts.py [--aircraft c172p] [--seeds 30] [--first-seed 1000]
        [--manoeuvre held|pulse] [--workers 2] [--records DIR] [--out FILE]

Findings in docs/modes.md ("The spiral in turbulence").
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

#: the benchmark's test points (benchmarks/bench_modes.py CASES); the pa28 moved from 90 to 83 KCAS (its trim α
#: mid-facet: docs/modes.md, "The pa28's test point"): the pa28 numbers documented before that are at 90
CONDITIONS = {"c172p": (4000.0, 100.0), "pa28": (4000.0, 83.0), "jetstream": (10000.0, 160.0)}
ESTIMATORS = ("free_response", "process_noise", "process_noise_true_roll_gust")
_STATE: dict = {}


def _setup(aircraft: str, held: bool):
    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.excite import aircraft_class, manoeuvre
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition, trim
    from lab.modes.campaign import MODE_SIM_RATE_HZ

    alt_ft, kcas = CONDITIONS[aircraft]
    ac = Aircraft.load(aircraft)
    ac.set_sim_rate(MODE_SIM_RATE_HZ)
    cond = FlightCondition(alt_ft * U.FT_TO_M, V_cas_m_s=kcas * U.KT_TO_M_S)
    trim(ac, cond)
    truth = float(linearise(ac.fdm).mode_truth()["spiral"].eigenvalue.real)
    man = manoeuvre("spiral", aircraft_class(ac.mass_properties().mass_kg), turbulent=held)
    _STATE.update(ac=ac, cond=cond, truth=truth, man=man)


def _one(job):
    aircraft, held, seed, records = job
    from lab.errors import FlightLabError
    from lab.ident.modal import identify_modal, identify_spiral_in_gusts
    from lab.modes.campaign import NOISE_LEVELS, RECORD_RATE_HZ, _fly
    from study_mode_records import campaign_seed_sequence, kept_record

    if not _STATE:
        _setup(aircraft, held)
    preset, turb = NOISE_LEVELS["light"]
    man = _STATE["man"]
    rec = kept_record(Path(records) / f"{aircraft}-{seed}.csv" if records else None,
                      lambda: _fly(_STATE["ac"], _STATE["cond"], man, RECORD_RATE_HZ["spiral"], preset, turb,
                                   campaign_seed_sequence(seed, "spiral")))
    out = {"seed": seed, "truth": _STATE["truth"]}
    t = rec.t_s
    phi = np.degrees(np.asarray(rec["phi_rad"], float))
    # the bank at each release (held variant), or 3 s after the pulse (the pulse alone)
    releases = [h[1] for h in man.holds[0].schedule] if man.holds else [man.input_end_s + 3.0]
    out["bank_at_releases_deg"] = [float(phi[min(np.searchsorted(t, r), t.size - 1)]) for r in releases]
    for name, fn in (("free_response", lambda r: identify_modal(r, mode="spiral", channels=["phi_rad"])),
                     ("process_noise", identify_spiral_in_gusts),
                     ("process_noise_true_roll_gust",
                      lambda r: identify_spiral_in_gusts(r, disturbances=["p_gust_rad_s"]))):
        try:
            est = fn(rec)
        except FlightLabError as e:
            out[name] = {"failure": str(e)}
            continue
        lo, hi = est.eigenvalue_ci95
        out[name] = {"eigenvalue_1_s": est.eigenvalue_1_s, "se": est.eigenvalue_se, "ci95": [lo, hi],
                     "error": est.eigenvalue_1_s - _STATE["truth"], "covered": bool(lo <= _STATE["truth"] <= hi)}
    return out


def summarise(runs: list[dict]) -> dict:
    out = {}
    for name in ESTIMATORS:
        ok = [r[name] for r in runs if "error" in r.get(name, {})]
        if not ok:
            out[name] = {"n": 0}
            continue
        e = np.array([r["error"] for r in ok])
        z = np.array([r["error"] / r["se"] for r in ok if r["se"] and np.isfinite(r["se"]) and r["se"] > 0])
        out[name] = {"n": len(ok), "failures": len(runs) - len(ok), "bias_1_s": float(e.mean()),
                     "sd_1_s": float(e.std(ddof=1)) if e.size > 1 else 0.0, "worst_1_s": float(np.abs(e).max()),
                     "within_0.01": int(np.sum(np.abs(e) <= 0.01)), "covered": int(sum(r["covered"] for r in ok)),
                     "z_mean": float(z.mean()) if z.size else None, "z_spread": float(z.std()) if z.size else None}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--aircraft", default="c172p", choices=sorted(CONDITIONS))
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--manoeuvre", choices=("held", "pulse"), default="held")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--records", default=None, metavar="DIR",
                    help="keep the flown records in DIR as <aircraft>-<seed>.csv, and read them from there when present "
                         "(the same records re-read: change the estimator, not the flights)")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    if a.seeds < 1:
        ap.error(f"--seeds must be at least 1 (got {a.seeds})")
    held = a.manoeuvre == "held"
    jobs = [(a.aircraft, held, a.first_seed + k, a.records) for k in range(a.seeds)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as ex:
        runs = sorted(ex.map(_one, jobs), key=lambda r: r["seed"])
    result = {"aircraft": a.aircraft, "condition_ft_kcas": CONDITIONS[a.aircraft], "manoeuvre": a.manoeuvre,
              "seeds": [a.first_seed, a.first_seed + a.seeds - 1], "truth_1_s": runs[0]["truth"],
              "summary": summarise(runs), "runs": runs, "wall_s": time.perf_counter() - t0}
    for name, s in result["summary"].items():
        if s["n"]:
            print(f"{a.aircraft} {a.manoeuvre} {name}: {s['bias_1_s']:+.4f} +- {s['sd_1_s']:.4f} 1/s "
                  f"(worst {s['worst_1_s']:.4f}), within 0.01: {s['within_0.01']}/{s['n']}, "
                  f"z {s['z_mean']:+.2f} / {s['z_spread']:.2f}, covered {s['covered']}/{s['n']}"
                  + (f", failed {s['failures']}" if s["failures"] else ""))
    if a.out:
        from lab.io import atomic_write_text

        atomic_write_text(Path(a.out), json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
