"""Identification in MIL-F-8785C light turbulence: which estimator and which input it takes.

A study, not a pass/fail benchmark: for one mode of one aircraft, fly a manoeuvre (the lab's
default, or a 3-2-1-1 of chosen amplitude, unit and number of repeats) over seeded light
turbulence with the light instrumentation, and identify it by equation error in the
differentiated-velocity and the air-data (accelerometer) forms, by instrumental variables on the
air-data form, and by output error started from it. Prints the bias, spread, worst error and
95 %-interval coverage of each against the as-flown truth (lab.flight.linearise), and writes them
as JSON.

    python benchmarks/study_turbulence_inputs.py short_period [--aircraft c172p] [--seeds 6]
        [--kind doublet|3211] [--amplitude-deg A] [--unit-s W] [--repeats N] [--tail-s T]
        [--noise light|calm|none] [--sim-rate-hz 480] [--out FILE]

Findings recorded in docs/modes.md ("Identification in turbulence").
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from lab import units as U
from lab.flight.aircraft import Aircraft
from lab.flight.excite import TURBULENT, TURBULENT_PHUGOID, TURBULENT_PHUGOID_HOLDS, Manoeuvre, aircraft_class, manoeuvre
from lab.flight.fly import Turbulence, fly
from lab.flight.linearise import linearise
from lab.flight.trim import FlightCondition, trim
from lab.ident.equation_error import equation_error
from lab.ident.filter_error import filter_error_from_equation_error
from lab.ident.output_error import output_error_from_equation_error
from lab.ident.pipeline import (AXES, EE_STATES, _named, compare_with_truth, ee_states, moving_inputs,
                                record_operating_point, summary_of)
from lab.io import atomic_write_text
from lab.modes.campaign import MODE_SIM_RATE_HZ, RECORD_RATE_HZ, _divisor_rate, mode_truth_dict
from lab.sensors import MeasurementModel

#: the benchmark's test points (benchmarks/bench_modes.py CASES); the pa28 moved from 90 to 83 KCAS (its trim α
#: mid-facet: docs/modes.md, "The pa28's test point"): the pa28 numbers documented before that are at 90
CONDITIONS = {"c172p": (4000.0, 100.0), "pa28": (4000.0, 83.0), "jetstream": (10000.0, 160.0)}
WINDOWS_S = {"short_period": 0.25, "phugoid": 0.5}   # the pipeline's in turbulence (lab.ident.pipeline._ee_window)
ESTIMATORS = ("ee_derivative", "ee_air_data", "iv_air_data", "output_error")
FILTER_ERROR = ("fe_diagonal", "fe_correlated")


def _manoeuvre(mode, cls, a) -> Manoeuvre:
    """The lab's default manoeuvre, or (``--kind 3211``) its turbulence variant with the overrides."""
    if a.kind == "3211" and mode not in TURBULENT[cls] and not (
            mode == "phugoid" and (cls in TURBULENT_PHUGOID or cls in TURBULENT_PHUGOID_HOLDS)):
        raise SystemExit(f"no 3-2-1-1 variant for the {mode}: --kind 3211 applies to {', '.join(TURBULENT[cls])}")
    return manoeuvre(mode, cls, amplitude_deg=a.amplitude_deg, width_s=a.unit_s, duration_s=a.tail_s,
                     turbulent=a.kind == "3211", repeats=a.repeats if a.kind == "3211" else None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mode", choices=("short_period", "phugoid", "dutch_roll", "roll", "spiral"))
    ap.add_argument("--aircraft", default="c172p", choices=sorted(CONDITIONS))
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--first-seed", type=int, default=0, help="seeds first-seed .. first-seed + seeds - 1")
    ap.add_argument("--kind", default="default", choices=("default", "3211"))
    ap.add_argument("--amplitude-deg", type=float)
    ap.add_argument("--unit-s", type=float, help="doublet half width / 3-2-1-1 unit [s] (the phugoid variant: its pulse's width)")
    ap.add_argument("--repeats", type=int, help="3-2-1-1s in the record (default the variant's)")
    ap.add_argument("--tail-s", type=float, help="free response recorded after the input [s]")
    ap.add_argument("--noise", default="light", choices=("light", "calm", "none"))
    ap.add_argument("--iv-iterations", type=int, default=1, help="instrumental-variable passes (default 1)")
    ap.add_argument("--iv-horizon-s", type=float, help="instrumental variables: truncate the instruments' impulse response [s]")
    ap.add_argument("--window-s", type=float, help="Savitzky-Golay window of the equation error [s] (default per mode)")
    ap.add_argument("--sim-rate-hz", type=float, default=MODE_SIM_RATE_HZ, help="JSBSim steps per second (default %(default)s)")
    ap.add_argument("--filter-error", action="store_true",
                    help="also filter error (diagonal and correlated process noise) started from the IV fit")
    ap.add_argument("--out", help="JSON file (default benchmarks/results/turbulence-<mode>-<aircraft>.json)")
    a = ap.parse_args(argv)

    alt_ft, kcas = CONDITIONS[a.aircraft]
    ac = Aircraft.load(a.aircraft)
    ac.set_sim_rate(a.sim_rate_hz)
    cond = FlightCondition(alt_ft * U.FT_TO_M, V_cas_m_s=kcas * U.KT_TO_M_S)
    trim(ac, cond)
    truth = mode_truth_dict(linearise(ac.fdm).mode_truth()[a.mode])
    man = _manoeuvre(a.mode, aircraft_class(ac.mass_properties().mass_kg), a)
    axes = AXES[a.mode]
    rate = _divisor_rate(ac, RECORD_RATE_HZ[a.mode])
    estimators = ESTIMATORS + (FILTER_ERROR if a.filter_error else ())
    errors = {k: [] for k in estimators}
    failures = {k: 0 for k in estimators}
    t0 = time.perf_counter()
    for seed in range(a.first_seed, a.first_seed + a.seeds):
        tr = trim(ac, cond)
        rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=rate,
                  turbulence=Turbulence.level("light") if a.noise == "light" else None,
                  measurement=MeasurementModel.preset("light", seed=seed) if a.noise != "none" else None,
                  seed=seed, freeze_fuel=True, holds=man.holds)
        inputs = moving_inputs(rec, ("eta",) if axes == "longitudinal" else ("xi", "zeta"))
        kw = dict(axes=axes, states=EE_STATES[axes], inputs=inputs, window_s=a.window_s or WINDOWS_S.get(a.mode, 0.5), seed=seed)
        vref = {"operating_point": record_operating_point(rec)}
        fits = {}
        air = {"translational": "accelerometer", "states": ee_states(a.mode, "accelerometer", rec, a.noise == "light"), **vref}
        for name, extra in (("ee_derivative", {}), ("ee_air_data", air),
                            ("iv_air_data", {**air, "instruments": "simulated",
                                             "iv_horizon_s": a.iv_horizon_s, "iv_iterations": a.iv_iterations})):
            try:
                fits[name] = equation_error(rec, **{**kw, **extra})
            except Exception as e:   # noqa: BLE001 - a study reports every failure and goes on
                print(f"seed {seed} {name}: {type(e).__name__}: {e}", file=sys.stderr)
        if "ee_air_data" in fits:
            try:
                fits["output_error"] = output_error_from_equation_error(rec, fits["ee_air_data"], seed=seed)
            except Exception as e:   # noqa: BLE001
                print(f"seed {seed} output_error: {type(e).__name__}: {e}", file=sys.stderr)
        if a.filter_error and "iv_air_data" in fits:
            for name, pn in (("fe_diagonal", "diagonal"), ("fe_correlated", "correlated")):
                try:
                    fits[name] = filter_error_from_equation_error(rec, fits["iv_air_data"], process_noise=pn, seed=seed)
                except Exception as e:   # noqa: BLE001
                    print(f"seed {seed} {name}: {type(e).__name__}: {e}", file=sys.stderr)
        for name in estimators:
            try:
                errors[name].append(compare_with_truth(a.mode, summary_of(a.mode, _named(fits[name], a.mode), name),
                                                       truth))
            except Exception:   # noqa: BLE001
                failures[name] += 1
    rows = {}
    for name, errs in errors.items():
        stats = {}
        if errs:
            for k in errs[0]:
                if k.endswith("covered"):
                    stats[k] = int(sum(bool(e[k]) for e in errs))
                else:
                    v = np.array([e[k] for e in errs], float)
                    stats[k] = {"bias": float(v.mean()), "spread": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                                "max_abs": float(np.max(np.abs(v)))}
        rows[name] = {"n": len(errs), "failures": failures[name], **stats}
        line = "; ".join(f"{k} {s['bias']:+.4f} +- {s['spread']:.4f} (max {s['max_abs']:.4f})"
                         for k, s in stats.items() if isinstance(s, dict))
        cov = ", ".join(f"{k} {s}/{len(errs)}" for k, s in stats.items() if not isinstance(s, dict))
        print(f"{name:>14}: {line}; covered {cov}; failures {failures[name]}")
    result = {"mode": a.mode, "aircraft": a.aircraft,
              "condition": {"altitude_ft": alt_ft, "kcas": kcas, "sim_rate_hz": ac.sim_rate_hz},
              "noise": a.noise, "manoeuvre": man.to_dict(), "seeds": a.seeds, "truth": truth, "rows": rows,
              "wall_s": time.perf_counter() - t0}
    out = Path(a.out or Path(__file__).parent / "results" / f"turbulence-{a.mode}-{a.aircraft}.json")
    atomic_write_text(out, json.dumps(result, indent=2, default=float))
    print(f"results: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
