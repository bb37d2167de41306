"""One mode's campaign records over many seeds, flown once and re-read: change the estimator, not the flights.

A study, not a pass/fail benchmark. For each seed it flies the record that the five-mode campaign
(``lab.modes.campaign.run_modes``, light instrumentation and MIL-F-8785C light turbulence;
``--noise`` the gusts or the instrumentation alone, the manoeuvre the turbulence variant at every level) flies
for ``--mode``: the same condition, simulation and recording rates, manoeuvre (the turbulence
variant) and seed stream (``SeedSequence(seed).spawn(10)[2 k]`` for the k-th of the five modes), so
seed S here is the campaign's seed S. With ``--records DIR`` the records are kept as
``<aircraft>-<mode>-<seed>.csv`` and read back when present. Each record is identified by
``lab.ident.pipeline.identify_mode`` with ``--methods`` and every estimate is compared with the
truth (the linearisation as flown at the trim, decoupled): bias, spread and worst of the error,
the errors' mean and spread in units of the standard error the interval claims (``z``; calibrated
intervals give a spread near 1) and the intervals' coverage.

    python benchmarks/study_mode_records.py --aircraft jetstream --mode roll [--seeds 30]
        [--first-seed 1000] [--methods instrumental_variable,equation_error] [--noise light]
        [--repeats N] [--sim-rate-hz R] [--input-delays on|off] [--workers 2] [--records DIR] [--out FILE]

To fly a changed model, point ``FLIGHTLAB_MODELS_ROOT`` at an edited copy of ``jsbsim_models``
(and keep its records in their own ``--records`` directory). Findings and the files in
``benchmarks/results/mode-records/``: docs/modes.md, "Where the excess scatter comes from".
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
from bench_modes import CASES, z_scores  # noqa: E402

_STATE: dict = {}


def _setup(aircraft: str, mode: str, repeats: int | None = None, sim_rate_hz: float | None = None):
    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.excite import aircraft_class, manoeuvre
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition, trim
    from lab.modes.campaign import MODE_SIM_RATE_HZ, mode_truth_dict

    alt_ft, kcas, _ = CASES[aircraft]
    ac = Aircraft.load(aircraft)
    ac.set_sim_rate(sim_rate_hz or MODE_SIM_RATE_HZ)
    cond = FlightCondition(alt_ft * U.FT_TO_M, V_cas_m_s=kcas * U.KT_TO_M_S)
    trim(ac, cond)
    truth = mode_truth_dict(linearise(ac.fdm).mode_truth()[mode])
    man = manoeuvre(mode, aircraft_class(ac.mass_properties().mass_kg), turbulent=True, repeats=repeats)
    _STATE.update(key=(aircraft, mode, repeats, sim_rate_hz), ac=ac, cond=cond, truth=truth, man=man)


#: --noise: (instrumentation preset, turbulence level); "light" is the campaign's
NOISE = {"light": ("light", "light"), "turbulence": (None, "light"), "calm": ("light", None), "none": (None, None)}


def campaign_seed_sequence(seed: int, mode: str):
    """The seed stream ``run_modes`` flies ``mode`` with in a five-mode campaign of ``seed``
    (``SeedSequence(seed).spawn(2 * 5)[2 k]``, k the mode's index in :data:`lab.flight.excite.MODES`)."""
    from lab.flight.excite import MODES

    return np.random.SeedSequence(seed).spawn(2 * len(MODES))[2 * MODES.index(mode)]


def kept_record(path: Path | None, fly):
    """The record kept at ``path`` when there is one; else ``fly()``'s, kept there (``path`` None:
    flown, not kept)."""
    from lab.records import FlightRecord

    if path is not None and path.exists():
        return FlightRecord.load(path)
    rec = fly()
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        rec.save(path)
    return rec


def record(aircraft: str, mode: str, seed: int, records: str | None, noise: str = "light",
           repeats: int | None = None, sim_rate_hz: float | None = None):
    """The campaign's record of ``mode`` for ``seed`` at ``noise`` (:data:`NOISE`; flown, or read
    from ``records``); ``repeats``: the turbulence variant's 3-2-1-1s other than the campaign's;
    ``sim_rate_hz``: JSBSim's rate other than the campaign's (the record's rate unchanged)."""
    from lab.modes.campaign import RECORD_RATE_HZ, _fly

    if _STATE.get("key") != (aircraft, mode, repeats, sim_rate_hz):      # one process may be asked for another case
        _setup(aircraft, mode, repeats, sim_rate_hz)
    tag = (("" if noise == "light" else f"-{noise}") + ("" if repeats is None else f"-x{repeats}")
           + ("" if sim_rate_hz is None else f"-{sim_rate_hz:g}hz"))
    preset, turb = NOISE[noise]
    return kept_record(Path(records) / f"{aircraft}-{mode}{tag}-{seed}.csv" if records else None,
                       lambda: _fly(_STATE["ac"], _STATE["cond"], _STATE["man"], RECORD_RATE_HZ[mode], preset, turb,
                                    campaign_seed_sequence(seed, mode)))


def _one(job):
    aircraft, mode, seed, records, methods, noise, repeats, sim_rate_hz, input_delays = job
    from lab.errors import FlightLabError
    from lab.ident.pipeline import compare_with_truth, identify_mode

    rec = record(aircraft, mode, seed, records, noise, repeats, sim_rate_hz)
    truth = _STATE["truth"]
    out = {"seed": seed, "truth": truth}
    try:
        ident = identify_mode(rec, mode, methods=methods, input_delays=input_delays)
    except FlightLabError as e:
        out["failure"] = str(e)
        return out
    for m, est in ident.estimates.items():
        err = compare_with_truth(mode, est, truth)
        out[m] = {"error": err, "z": z_scores(mode, est, truth)}
        settings = getattr(ident.results.get(m), "settings", None) or {}
        for k in ("covariance_lags", "samples_used", "sample_interval_s", "window_s"):
            if k in settings:
                out[m][k] = settings[k]
    out["failures"] = dict(ident.failures)
    return out


def summarise(runs: list[dict], methods) -> dict:
    out = {}
    for m in methods:
        ok = [r[m] for r in runs if m in r]
        if not ok:
            continue
        s = {"n": len(ok)}
        keys = [k for k in ok[0]["error"] if not k.endswith("covered")]
        for k in keys:
            e = np.array([r["error"][k] for r in ok], float)
            s[k] = {"bias": float(e.mean()), "sd": float(e.std(ddof=1)) if e.size > 1 else 0.0,
                    "worst": float(np.abs(e).max())}
        for q in ok[0]["z"]:
            z = np.array([r["z"][q] for r in ok if q in r["z"]], float)
            s[f"z_{q}"] = {"mean": float(z.mean()), "spread": float(z.std(ddof=1)) if z.size > 1 else 0.0}
        s["covered"] = int(sum(all(v for k, v in r["error"].items() if k.endswith("covered")) for r in ok))
        out[m] = s
    return out


def main(argv=None) -> int:
    from lab.flight.excite import MODES
    from lab.ident.pipeline import METHODS

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--aircraft", default="c172p", choices=sorted(CASES))
    ap.add_argument("--mode", required=True, choices=MODES)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--methods", default="equation_error,instrumental_variable",
                    help=f"comma-separated, of {', '.join(METHODS)}")
    ap.add_argument("--noise", default="light", choices=sorted(NOISE),
                    help="light: the campaign's (instrumentation and turbulence); turbulence: the gusts alone, "
                         "recorded without instrumentation; calm: the instrumentation alone; none: neither (one seed is enough)")
    ap.add_argument("--repeats", type=int, default=None,
                    help="the turbulence variant's 3-2-1-1s (default the campaign's, lab.flight.excite.TURBULENT)")
    ap.add_argument("--sim-rate-hz", type=float, default=None,
                    help="JSBSim's simulation rate (default the campaign's, lab.modes.campaign.MODE_SIM_RATE_HZ)")
    ap.add_argument("--input-delays", choices=("on", "off"), default=None,
                    help="identify_mode(input_delays=True / False): the controls' delays estimated in the "
                         "instrumental variables (and the channels aligned), or refused; default the pipeline's per mode")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--records", default=None, metavar="DIR")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    if a.seeds < 1:
        ap.error(f"--seeds must be at least 1 (got {a.seeds})")
    methods = [m for m in a.methods.split(",") if m]
    delays = None if a.input_delays is None else a.input_delays == "on"
    jobs = [(a.aircraft, a.mode, a.first_seed + k, a.records, methods, a.noise, a.repeats, a.sim_rate_hz, delays)
            for k in range(a.seeds)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as ex:
        runs = sorted(ex.map(_one, jobs), key=lambda r: r["seed"])
    summary = summarise(runs, methods)
    for m, s in summary.items():
        parts = [f"{k} {v['bias']:+.4f} +- {v['sd']:.4f} (worst {v['worst']:.4f})" for k, v in s.items()
                 if isinstance(v, dict) and "bias" in v]
        parts += [f"{k} {v['mean']:+.2f} / {v['spread']:.2f}" for k, v in s.items() if k.startswith("z_")]
        print(f"{a.aircraft} {a.mode} {m}: " + "; ".join(parts) + f"; covered {s['covered']}/{s['n']}")
    if a.out:
        from lab.io import atomic_write_text

        atomic_write_text(Path(a.out), json.dumps({
            "aircraft": a.aircraft, "mode": a.mode, "noise": a.noise, "repeats": a.repeats, "sim_rate_hz": a.sim_rate_hz,
            "input_delays": a.input_delays, "seeds": [a.first_seed, a.first_seed + a.seeds - 1],
            "methods": methods, "summary": summary, "runs": runs, "wall_s": time.perf_counter() - t0}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
