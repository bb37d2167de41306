"""How often the flight test decides the MIL-F-8785C level of each mode, and how well it reads n/α.

For each aircraft at the benchmark's test condition (``bench_modes.CASES``) the five-mode test is
flown at a noise level over seeded repeats (two worker processes), and the flying-qualities part
of each outcome (``lab.modes.flying_qualities``) is compared with the truth's:

* per mode: how many seeds give the truth's level, how many decide it (the 95 % intervals span one
  level), and how many decide a level other than the truth's (the failure that matters: a level
  claimed with confidence and wrong);
* the short period's n/α [g/rad] (MIL's steady-state definition, from the identified [w, q]
  derivatives): error against the truth model's, bias ± sd (worst), and how many 95 % intervals
  hold it; and the CAP's.

    python benchmarks/study_flying_qualities.py [--aircraft c172p,jetstream] [--noise light]
        [--seeds 10] [--first-seed 1000] [--mil-class I] [--flight-phase B] [--out FILE]

Results: ``benchmarks/results/flying-qualities-<noise>.json`` (atomic) and a table on stdout.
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
from bench_modes import CASES  # noqa: E402

from lab import units as U  # noqa: E402
from lab.io import atomic_write_text  # noqa: E402
from lab.modes.flying_qualities import CAP_KEY  # noqa: E402


def _one(job):
    aircraft, noise, seed, mil_class, phase = job
    from lab.modes import ModesPlan, run_modes

    alt, kcas, modes = CASES[aircraft]
    t0 = time.perf_counter()
    try:
        out = run_modes(ModesPlan(aircraft, alt * U.FT_TO_M, kcas * U.KT_TO_M_S, modes=modes, noise=noise,
                                  seed=seed, mil_class=mil_class, flight_phase=phase))
        fq = out.flying_qualities
    except Exception as e:  # noqa: BLE001 - a study reports every failure and goes on
        return {"aircraft": aircraft, "seed": seed, "error": f"{type(e).__name__}: {e}"}
    return {"aircraft": aircraft, "seed": seed, "wall_s": time.perf_counter() - t0, "flying_qualities": fq}


def summarise(runs: list[dict]) -> dict:
    by_ac: dict = {}
    for r in runs:
        if "error" in r:
            by_ac.setdefault(r["aircraft"], {"errors": []}).setdefault("errors", []).append(r["error"])
            continue
        acc = by_ac.setdefault(r["aircraft"], {"errors": []})
        fq = r["flying_qualities"]
        acc["mil_class"], acc["category"] = fq["mil_class"], fq["category"]
        for row in fq["modes"]:
            m = acc.setdefault(row["mode"], {"seeds": 0, "truth_level": [], "level": [], "agree": 0, "decided": 0,
                                              "decided_wrong": 0, "not_assessed": 0})
            m["seeds"] += 1
            m["truth_level"].append(row["truth_level"])
            m["level"].append(row["level"])
            if row["level"] is None:
                m["not_assessed"] += 1
                continue
            m["agree"] += int(row["level"] == row["truth_level"])
            if row["decided"]:
                m["decided"] += 1
                m["decided_wrong"] += int(row["level"] != row["truth_level"])
            if row["mode"] == "short_period" and row.get("n_alpha") and row.get("truth_n_alpha"):
                na, t = row["n_alpha"], row["truth_n_alpha"]["n_alpha_g_per_rad"]
                m.setdefault("n_alpha_rel_error", []).append(na["n_alpha_g_per_rad"] / t - 1)
                lo, hi = na["ci95"]
                m.setdefault("n_alpha_covered", []).append(bool(lo <= t <= hi))
                cap = row["quantities"].get(CAP_KEY) or {}
                if cap.get("value") is not None and cap.get("truth"):
                    m.setdefault("cap_rel_error", []).append(cap["value"] / cap["truth"] - 1)
                    ci = cap.get("ci95")
                    if ci:
                        m.setdefault("cap_covered", []).append(bool(ci[0] <= cap["truth"] <= ci[1]))
    for acc in by_ac.values():
        for m in acc.values():
            if not isinstance(m, dict):
                continue
            for k in ("n_alpha_rel_error", "cap_rel_error"):
                if k in m:
                    e = np.asarray(m[k])
                    m[k + "_stats"] = {"bias": float(e.mean()), "sd": float(e.std(ddof=1)) if e.size > 1 else 0.0,
                                       "worst": float(np.max(np.abs(e)))}
    return by_ac


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aircraft", default="c172p,jetstream")
    ap.add_argument("--noise", default="light")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--mil-class", default=None)
    ap.add_argument("--flight-phase", default="B")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    if a.seeds < 1:
        ap.error("--seeds must be at least 1")
    aircraft = [x.strip() for x in a.aircraft.split(",") if x.strip()]
    unknown = [x for x in aircraft if x not in CASES]
    if unknown:
        ap.error(f"unknown aircraft {', '.join(unknown)}; the benchmark's cases: {', '.join(CASES)}")
    jobs = [(ac, a.noise, s, a.mil_class, a.flight_phase) for ac in aircraft
            for s in range(a.first_seed, a.first_seed + a.seeds)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=a.workers) as ex:
        runs = list(ex.map(_one, jobs))
    summary = summarise(runs)
    doc = {"noise": a.noise, "seeds": a.seeds, "first_seed": a.first_seed, "flight_phase": a.flight_phase,
           "wall_s": time.perf_counter() - t0, "summary": summary, "runs": runs}
    out = Path(a.out or Path(__file__).parent / "results" / f"flying-qualities-{a.noise}.json")
    atomic_write_text(out, json.dumps(doc, indent=1, default=float))
    for ac, acc in summary.items():
        print(f"{ac} (Class {acc.get('mil_class')}, Category {acc.get('category')}); errors: {len(acc['errors'])}")
        for mode, m in acc.items():
            if not isinstance(m, dict):
                continue
            line = (f"  {mode:>12}: truth levels {sorted(set(x for x in m['truth_level'] if x is not None))}; "
                    f"agree {m['agree']}/{m['seeds']}, decided {m['decided']}, decided wrong {m['decided_wrong']}")
            if "n_alpha_rel_error_stats" in m:
                s = m["n_alpha_rel_error_stats"]
                line += (f"; n/alpha {100 * s['bias']:+.2f} ± {100 * s['sd']:.2f} % (worst {100 * s['worst']:.2f} %), "
                         f"covered {sum(m['n_alpha_covered'])}/{len(m['n_alpha_covered'])}")
            if "cap_rel_error_stats" in m:
                s = m["cap_rel_error_stats"]
                line += (f"; CAP {100 * s['bias']:+.2f} ± {100 * s['sd']:.2f} % (worst {100 * s['worst']:.2f} %), "
                         f"covered {sum(m.get('cap_covered', []))}/{len(m.get('cap_covered', []))}")
            print(line)
    print(f"wall {doc['wall_s']:.0f} s; {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
