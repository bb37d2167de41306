"""Accuracy, robustness and speed of the mode-identification flight test (``lab.modes.run_modes``).

For each aircraft at its test condition (:data:`CASES`) the five-mode test is flown and identified
(modal, equation error, output error, and the frequency method from sweeps), repeated over seeded
noise levels — ``none`` (one run: it is deterministic), ``light`` and ``moderate`` (``--repeats``
seeds each; instrumentation preset plus MIL-F-8785C turbulence of that level) — in parallel worker
processes. Every estimate is compared with the truth (JSBSim's linearisation at the same trim,
decoupled). Reported per aircraft × mode × method × noise level:

* ``bias`` and ``spread`` (mean and standard deviation over the seeds) of the error: relative error
  of ω_n, absolute error of ζ (oscillatory modes), relative error of the roll time constant,
  absolute error of the spiral eigenvalue [1/s];
* ``coverage``: the fraction of seeds whose 95 % interval covers the truth (both ω_n's and ζ's
  for an oscillatory mode: two calibrated 95 % intervals, about independent, hold jointly in
  about 90 %; each quantity's own is ``stats[q]["coverage"]``), with
  ``coverage_ci95``, its exact (Clopper-Pearson) 95 % interval: ten seeds cannot tell 95 % from
  80 % coverage (exact 95 % intervals cover fewer than 9 of 10 seeds 8.6 % of the time);
* ``z_mean`` and ``z_spread`` per quantity: mean and standard deviation over the seeds of
  (estimate - truth) / (half the interval / 1.96), i.e. the error in units of the standard error
  the interval claims, half the interval's width taken as 1.96 of them (the Monte Carlo
  intervals are nearly symmetric; the roll's, in T = −1/λ, a little skewed). Calibrated intervals
  give ``z_spread`` near 1 (a bias shows in ``z_mean``); at 1.3 the scatter is 30 % wider than the
  intervals claim;
* ``failures``: seeds where the method gave no estimate;
* ``at_record_speed`` (not judged): the same estimates against the truth at the mean airspeed each
  record flew (``truth.at_record_speed``, interpolated through the truth's ±3 % neighbourhood):
  bias, spread, worst and coverage per quantity, and the joint coverage. A record does not hold
  the trim's speed (the c172p's phugoid records fly 0.6 % slow, the jetstream's spiral records
  3 % fast), and the judged truth is the trim's. It is the comparison for the free-response
  methods (modal, the spiral's autoregression); least squares and IV in the air-data form scale
  their regressors by the speed and read the trim speed's derivatives;
* ``per_seed``: every seed's errors and z-scores (aircraft, noise, seed, mode, method), for
  statistics over any subset of the seeds (``--first-seed`` flies a set of seeds elsewhere than
  1000; ``--merge-into`` replaces a saved file's levels, it does not add seeds to them).

Targets (issue 6), checked and printed as ``pass``/``FAIL``:

* noise-free: short period, phugoid, Dutch roll |ω_n error| <= 2 % and |ζ error| <= 0.02 by the
  modal and output-error methods; roll time constant within 5 %; spiral eigenvalue within
  0.01 1/s;
* light noise: within 5 % / 0.04 (and 5 %, 0.01 1/s) in every seed, and the 95 % intervals
  covering truth in at least 9 of 10 seeds; judged both for ``calm`` (the instrumentation alone,
  still air) and ``light`` (plus MIL-F-8785C light turbulence), for every method; a mode meets
  the target at a level when at least one method does (``mode_verdicts``);
* one full five-mode run for one aircraft under 60 s (the noise-free c172p run, serial).

Modes where the aircraft's control system has dynamics that the linearisation leaves out (the
737's yaw damper) are reported but not judged (``judged: false``, with the reason). The 737 is
judged on its longitudinal modes only.

    python benchmarks/bench_modes.py [--quick] [--repeats N] [--first-seed S] [--workers W] [--aircraft a,b]
        [--noise none,calm,light] [--out FILE]
        [--merge-into SAVED.json]       # replace the run's noisy levels in a saved campaign
    python benchmarks/bench_modes.py --rejudge SAVED.json   # re-apply the targets

``--quick``: 3 seeds, c172p only. Results go to ``benchmarks/results/modes.json`` (atomic) and a
table to stdout.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from lab import units as U
from lab.io import atomic_write_text

#: aircraft -> (altitude [ft], KCAS, modes judged)
CASES = {
    "c172p": (4000.0, 100.0, ("short_period", "phugoid", "dutch_roll", "roll", "spiral")),
    "pa28": (4000.0, 83.0, ("short_period", "phugoid", "dutch_roll", "roll", "spiral")),
    "jetstream": (10000.0, 160.0, ("short_period", "phugoid", "dutch_roll", "roll", "spiral")),
    "737": (30000.0, 280.0, ("short_period", "phugoid")),
}
#: methods judged per noise level: noise-free, the issue names modal and output error; with noise
#: every method is judged, and a mode meets the target at a level when at least one method does
#: (:func:`mode_verdicts`)
JUDGED_METHODS = {"none": ("modal", "output_error")}
JUDGED_WITH_NOISE = ("modal", "equation_error", "instrumental_variable", "output_error", "frequency")
TARGETS = {"none": {"wn": 0.02, "zeta": 0.02, "roll": 0.05, "spiral": 0.01},
           "calm": {"wn": 0.05, "zeta": 0.04, "roll": 0.05, "spiral": 0.01},
           "light": {"wn": 0.05, "zeta": 0.04, "roll": 0.05, "spiral": 0.01}}
COVERAGE_TARGET = 0.9
TIME_TARGET_S = 60.0


def _one(job):
    """One run (worker process): returns the outcome dict with its timing, or the error."""
    aircraft, noise, seed, alt, kcas = job
    from lab.modes import ModesPlan, run_modes

    t0 = time.perf_counter()
    try:
        out = run_modes(ModesPlan(aircraft, alt * U.FT_TO_M, kcas * U.KT_TO_M_S, noise=noise, seed=seed))
        d = out.to_dict()
    except Exception as e:   # noqa: BLE001 - a benchmark reports every failure and goes on
        return {"aircraft": aircraft, "noise": noise, "seed": seed, "error": f"{type(e).__name__}: {e}"}
    return {"aircraft": aircraft, "noise": noise, "seed": seed, "wall_s": time.perf_counter() - t0,
            "modes": d["modes"], "condition": {k: d["condition"].get(k) for k in ("V_tas_m_s", "altitude_m", "mass_kg")}}


def _metrics(mode: str, err: dict) -> dict:
    """Errors per quantity, ``covered`` (every quantity's interval holds the truth: the judged
    coverage) and ``covered_each`` (per quantity)."""
    if "wn_rel_error" in err:
        each = {"wn": bool(err.get("wn_covered")), "zeta": bool(err.get("zeta_covered"))}
        return {"wn": err["wn_rel_error"], "zeta": err["zeta_error"], "covered": all(each.values()),
                "covered_each": each}
    if "time_constant_rel_error" in err:
        c = bool(err.get("time_constant_covered"))
        return {"roll": err["time_constant_rel_error"], "covered": c, "covered_each": {"roll": c}}
    c = bool(err.get("eigenvalue_covered"))
    return {"spiral": err["eigenvalue_error_1_s"], "covered": c, "covered_each": {"spiral": c}}


#: quantity -> (estimate key, interval key, truth key); the spiral's error is absolute
_Z_KEYS = {"wn": ("wn_rad_s", "wn_ci95", "wn_rad_s"), "zeta": ("zeta", "zeta_ci95", "zeta"),
           "roll": ("time_constant_s", "time_constant_ci95", "time_constant_s"),
           "spiral": ("eigenvalue_1_s", "eigenvalue_ci95", "eigenvalue_1_s")}


def z_scores(mode: str, estimate: dict, truth: dict) -> dict:
    """(estimate - truth) / (interval half-width / 1.96) per quantity of ``mode`` that has an
    interval and a truth (a zero-width interval gives no score)."""
    qs = ("wn", "zeta") if "wn_rad_s" in truth and mode not in ("roll", "spiral") else (
        ("roll",) if mode == "roll" else ("spiral",))
    out = {}
    for q in qs:
        ek, ck, tk = _Z_KEYS[q]
        x, ci, tx = estimate.get(ek), estimate.get(ck), truth.get(tk)
        if x is None or tx is None or not ci or ci[0] is None or ci[1] is None:
            continue
        half = 0.5 * (float(ci[1]) - float(ci[0]))
        if half > 0 and np.isfinite(half):
            out[q] = (float(x) - float(tx)) / (half / 1.96)
    return out


def coverage_interval(covered: int, n: int, confidence: float = 0.95) -> list[float]:
    """Exact (Clopper-Pearson) interval of a coverage probability from ``covered`` of ``n`` seeds."""
    from scipy.stats import beta

    a = 1.0 - confidence
    lo = 0.0 if covered == 0 else float(beta.ppf(a / 2, covered, n - covered + 1))
    hi = 1.0 if covered == n else float(beta.ppf(1 - a / 2, covered + 1, n - covered))
    return [lo, hi]


def per_seed(runs: list) -> list:
    """Each run's errors and z-scores, compact (aircraft, noise, seed, mode, method -> error, z),
    for statistics over any subset of a saved campaign's seeds (:func:`summarise` needs the full
    runs; this keeps what the statistics use)."""
    out = []
    for run in runs:
        if "error" in run:
            continue
        for m in run["modes"]:
            for entry in m["methods"]:
                if entry.get("error") is None:
                    continue
                out.append({"aircraft": run["aircraft"], "noise": run["noise"], "seed": run["seed"], "mode": m["name"],
                            "method": entry["method"], "error": entry["error"],
                            "z": z_scores(m["name"], entry.get("estimate") or {}, m.get("truth") or {})})
    return out


def error_at_record_speed(mode: str, estimate: dict, truth: dict) -> dict | None:
    """The estimate's error against the truth at the speed the record flew
    (``truth["at_record_speed"]``, :func:`lab.modes.campaign.truth_at_record_speed`): per quantity
    (ω_n and T relative, ζ and λ absolute) and whether its interval holds that truth; None without
    it. A diagnostic beside the judged error, which is against the trim's truth."""
    at = (truth or {}).get("at_record_speed") or {}
    out = {}
    for q in (("wn", "zeta") if mode not in ("roll", "spiral") else ((("roll",) if mode == "roll" else ("spiral",)))):
        ek, ck, tk = _Z_KEYS[q]
        x, ci, tx = estimate.get(ek), estimate.get(ck), at.get(tk)
        if x is None or tx is None:
            continue
        err = float(x) / float(tx) - 1.0 if q in ("wn", "roll") else float(x) - float(tx)
        held = bool(ci and ci[0] is not None and ci[1] is not None and float(ci[0]) <= float(tx) <= float(ci[1]))
        out[q] = {"error": err, "covered": held}
    return out or None


def summarise(runs: list) -> list:
    rows = {}
    for run in runs:
        if "error" in run:
            continue
        judged_modes = CASES[run["aircraft"]][2]
        for m in run["modes"]:
            for entry in m["methods"]:
                key = (run["aircraft"], m["name"], entry["method"], run["noise"])
                r = rows.setdefault(key, {"aircraft": key[0], "mode": key[1], "method": key[2], "noise": key[3],
                                          "values": [], "covered": [], "z": {}, "failures": 0,
                                          "judged": m["name"] in judged_modes and not m.get("truth_mismatch_expected"),
                                          "why_not_judged": m.get("truth_mismatch_expected")
                                          or (None if m["name"] in judged_modes else "not in the judged modes")})
                if entry.get("error") is None:
                    r["failures"] += 1
                    continue
                mt = _metrics(m["name"], entry["error"])
                r["covered"].append(mt.pop("covered"))
                for q, c in mt.pop("covered_each").items():
                    r.setdefault("covered_each", {}).setdefault(q, []).append(c)
                r["values"].append(mt)
                at = error_at_record_speed(m["name"], entry.get("estimate") or {}, m.get("truth") or {})
                if at:
                    r.setdefault("at_speed", []).append(at)
                for q, z in z_scores(m["name"], entry.get("estimate") or {}, m.get("truth") or {}).items():
                    r["z"].setdefault(q, []).append(z)
            for meth in m.get("failures") or {}:
                key = (run["aircraft"], m["name"], meth, run["noise"])
                if key in rows:
                    rows[key]["failures"] += 1
    out = []
    for r in rows.values():
        stats = {}
        for q in ("wn", "zeta", "roll", "spiral"):
            v = [x[q] for x in r["values"] if q in x]
            if v:
                stats[q] = {"bias": float(np.mean(v)), "spread": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
                            "max_abs": float(np.max(np.abs(v))), "n": len(v)}
                each = r.get("covered_each", {}).get(q)
                if each:
                    stats[q]["coverage"] = float(np.mean(each))     # this quantity's interval alone
                z = r["z"].get(q, [])
                if len(z) > 1:
                    stats[q].update(z_mean=float(np.mean(z)), z_spread=float(np.std(z, ddof=1)), z_n=len(z))
        cov = float(np.mean(r["covered"])) if r["covered"] else None
        res = {k: r[k] for k in ("aircraft", "mode", "method", "noise", "failures", "judged", "why_not_judged")}
        res.update(stats=stats, coverage=cov, n=len(r["values"]))
        if r["covered"]:
            res["coverage_ci95"] = coverage_interval(int(sum(r["covered"])), len(r["covered"]))
        if r.get("at_speed"):
            # not judged: the same estimates against the truth at the speed each record flew
            sp = {}
            for q in ("wn", "zeta", "roll", "spiral"):
                v = [a[q]["error"] for a in r["at_speed"] if q in a]
                if v:
                    sp[q] = {"bias": float(np.mean(v)), "spread": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
                             "max_abs": float(np.max(np.abs(v))), "n": len(v),
                             "coverage": float(np.mean([a[q]["covered"] for a in r["at_speed"] if q in a]))}
            both = [all(x["covered"] for x in a.values()) for a in r["at_speed"]]
            res["at_record_speed"] = {"stats": sp, "coverage": float(np.mean(both)), "n": len(both)}
        _judge(res)
        out.append(res)
    return sorted(out, key=lambda x: (x["aircraft"], list(CASES[x["aircraft"]][2] + ("dutch_roll", "roll", "spiral")).index(x["mode"]),
                                      x["noise"], x["method"]))


def _judge(res: dict) -> None:
    """Set ``target`` and ``pass`` on a summary row (in place) when its method is judged at its level."""
    res.pop("target", None)
    res.pop("pass", None)
    tgt = TARGETS.get(res["noise"])
    stats, cov = res["stats"], res["coverage"]
    if res["judged"] and tgt and res["method"] in JUDGED_METHODS.get(res["noise"], JUDGED_WITH_NOISE):
        ok = res["failures"] == 0 and all(s["max_abs"] <= tgt[q] for q, s in stats.items())
        if res["noise"] != "none" and cov is not None:
            ok = ok and cov >= COVERAGE_TARGET
        res["target"] = {q: tgt[q] for q in stats}
        res["pass"] = bool(ok) and bool(stats)


def rejudge(path: Path) -> dict:
    """Re-apply the current targets and judged methods to a saved results file (atomic rewrite)."""
    result = json.loads(Path(path).read_text())
    for r in result["rows"]:
        _judge(r)
    result["mode_verdicts"] = mode_verdicts(result["rows"])
    judged = [r for r in result["rows"] if "pass" in r]
    result["all_judged_pass"] = all(r["pass"] for r in judged) and not result.get("run_errors")
    atomic_write_text(Path(path), json.dumps(result, indent=2))
    return result


def merge_levels(into: Path, new: dict) -> dict:
    """Replace the rows of ``new``'s noisy levels in the saved results ``into`` (the other levels kept),
    re-judge and rewrite it atomically: a re-run of some levels updates a campaign without re-flying it all."""
    old = json.loads(Path(into).read_text())
    moved = {a: (old["cases"][a], pt) for a, pt in new.get("cases", {}).items()
             if a in old.get("cases", {}) and [float(x) for x in old["cases"][a]] != [float(x) for x in pt]}
    if moved:
        raise SystemExit(f"--merge-into {into}: this run flew " + "; ".join(
            f"{a} at {pt[0]:g} ft, {pt[1]:g} KCAS, the saved file at {was[0]:g} ft, {was[1]:g} KCAS"
            for a, (was, pt) in moved.items()) + ": their rows would be mixed. Write a new file (--out) instead")
    levels = [lvl for lvl in new["noise_levels"] if lvl != "none"]
    old["rows"] = [r for r in old["rows"] if r["noise"] not in levels] + [r for r in new["rows"] if r["noise"] in levels]
    old["noise_levels"] = [lvl for lvl in ("none", "calm", "light", "moderate")
                           if lvl in old["noise_levels"] or lvl in levels]
    old["run_errors"] = [e for e in old.get("run_errors", []) if e["noise"] not in levels] + [
        e for e in new.get("run_errors", []) if e["noise"] in levels]
    old["per_seed"] = [p for p in old.get("per_seed", []) if p["noise"] not in levels] + [
        p for p in new.get("per_seed", []) if p["noise"] in levels]
    old["timing"] = new["timing"]
    history = old.get("merged") or []
    old["merged"] = ([history] if isinstance(history, dict) else list(history)) + [
        {"levels": levels, "note": "these levels from a later run"}]
    atomic_write_text(Path(into), json.dumps(old, indent=2))
    return rejudge(Path(into))


def mode_verdicts(rows: list) -> list:
    """Per aircraft x mode x noise level: the judged methods that pass, and whether any does."""
    out = {}
    for r in rows:
        if "pass" not in r:
            continue
        v = out.setdefault((r["aircraft"], r["mode"], r["noise"]),
                           {"aircraft": r["aircraft"], "mode": r["mode"], "noise": r["noise"], "passing": [], "judged": []})
        v["judged"].append(r["method"])
        if r["pass"]:
            v["passing"].append(r["method"])
    for v in out.values():
        v["met"] = bool(v["passing"])
    return list(out.values())


def _fmt(res: dict) -> str:
    parts = []
    for q, s in res["stats"].items():
        unit = "%" if q in ("wn", "roll") else ""
        scale = 100 if unit else 1
        parts.append(f"{q} {scale * s['bias']:+.3g}{unit}±{scale * s['spread']:.2g} (max {scale * s['max_abs']:.3g}{unit})"
                     + (f" z {s['z_mean']:+.2f}±{s['z_spread']:.2f}" if "z_spread" in s else ""))
    cov = "" if res["coverage"] is None else f" cover {res['coverage']:.2f}"
    verdict = {True: " pass", False: " FAIL"}.get(res.get("pass"), "")
    nj = "" if res["judged"] else f" [not judged: {res['why_not_judged'][:60]}]"
    sp = res.get("at_record_speed")
    at = ""
    if sp and sp["stats"]:
        at = " | at the speed flown: " + "; ".join(
            f"{q} {(100 if q in ('wn', 'roll') else 1) * v['bias']:+.3g}{'%' if q in ('wn', 'roll') else ''}"
            for q, v in sp["stats"].items()) + f" cover {sp['coverage']:.2f}"
    return (f"{res['aircraft']:>9} {res['mode']:>12} {res['noise']:>8} {res['method']:>14}: " + "; ".join(parts)
            + cov + (f" failures {res['failures']}" if res["failures"] else "") + verdict + nj + at)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1000, help="seeds first-seed .. first-seed + repeats - 1 (default %(default)s)")
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--aircraft", default=None)
    ap.add_argument("--noise", default="none,calm,light,moderate")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "modes.json"))
    ap.add_argument("--merge-into", metavar="FILE", help="also merge this run's noisy levels into a saved results file")
    ap.add_argument("--rejudge", metavar="FILE", help="re-apply the targets to a saved results file and print it")
    ap.add_argument("--test-point", action="append", default=[], metavar="AC=FT,KCAS",
                    help="fly AC at FT feet and KCAS knots instead of its CASES point (repeatable)")
    args = ap.parse_args(argv)
    points = {a: CASES[a][:2] for a in CASES}
    for spec in args.test_point:
        try:
            name, rest = (x.strip() for x in spec.split("="))
            ft, kt = (float(x) for x in rest.split(","))
        except ValueError:
            ap.error(f"--test-point {spec!r}: expected AC=FT,KCAS, e.g. pa28=4000,83")
        if not (np.isfinite(ft) and ft >= 0 and np.isfinite(kt) and kt > 0):
            ap.error(f"--test-point {spec!r}: the altitude must be a finite height >= 0 ft and the speed > 0 KCAS")
        if name not in CASES:
            ap.error(f"--test-point {spec!r}: no benchmark case {name!r} (cases: {', '.join(CASES)})")
        points[name] = (ft, kt)
    if args.rejudge:
        result = rejudge(Path(args.rejudge))
        for r in result["rows"]:
            print(_fmt(r))
        for v in result["mode_verdicts"]:
            print(f"{v['aircraft']:>9} {v['mode']:>12} {v['noise']:>8}: "
                  f"target {'met by ' + ', '.join(v['passing']) if v['met'] else 'NOT met'}")
        return 0 if result["all_judged_pass"] else 1
    aircraft = args.aircraft.split(",") if args.aircraft else (["c172p"] if args.quick else list(CASES))
    repeats = 3 if args.quick else args.repeats
    levels = args.noise.split(",")

    # timing: one serial noise-free five-mode run of the c172p (the target), measured first
    t0 = time.perf_counter()
    timing_run = _one(("c172p", "none", 0, *points["c172p"]))
    five_mode_s = time.perf_counter() - t0

    jobs = [(a, "none", 0, *points[a]) for a in aircraft if not (a == "c172p" and "none" in levels)] if "none" in levels else []
    for lvl in levels:
        if lvl != "none":
            jobs += [(a, lvl, args.first_seed + k, *points[a]) for a in aircraft for k in range(repeats)]
    t1 = time.perf_counter()
    runs = [timing_run] if "c172p" in aircraft and "none" in levels else []
    partial = Path(args.out).with_suffix(".partial.json")
    with ProcessPoolExecutor(max_workers=args.workers) as ex:
        futures = [ex.submit(_one, j) for j in jobs]
        for fut in as_completed(futures):
            runs.append(fut.result())
            # every finished run is kept: a long campaign cut short still leaves its results
            atomic_write_text(partial, json.dumps({"runs_done": len(runs), "runs_total": len(jobs) + 1,
                                                   "rows": summarise(runs)}, indent=2))
    batch_s = time.perf_counter() - t1
    rows = summarise(runs)
    errors = [{k: r[k] for k in ("aircraft", "noise", "seed", "error")} for r in runs if "error" in r]
    judged = [r for r in rows if "pass" in r]
    verdicts = mode_verdicts(rows)
    result = {"cases": {a: points[a] for a in aircraft}, "repeats": repeats, "first_seed": args.first_seed,
              "noise_levels": levels,
              "workers": args.workers, "cpu_count": os.cpu_count(),
              "timing": {"five_mode_run_s": five_mode_s, "target_s": TIME_TARGET_S, "pass": five_mode_s < TIME_TARGET_S,
                         "batch_wall_s": batch_s, "runs": len(runs),
                         "run_wall_s_median": float(np.median([r["wall_s"] for r in runs if "wall_s" in r]))},
              "rows": rows, "mode_verdicts": verdicts, "run_errors": errors, "per_seed": per_seed(runs),
              "all_judged_pass": all(r["pass"] for r in judged) and not errors}
    atomic_write_text(Path(args.out), json.dumps(result, indent=2))
    if args.merge_into:
        merged = merge_levels(Path(args.merge_into), result)
        print(f"merged the {', '.join(lv for lv in levels if lv != 'none')} rows into {args.merge_into}")
        rows, verdicts = merged["rows"], merged["mode_verdicts"]
        judged = [r for r in rows if "pass" in r]
    for r in rows:
        print(_fmt(r))
    for e in errors:
        print(f"RUN ERROR {e}")
    print(f"five-mode c172p run: {five_mode_s:.1f} s (target < {TIME_TARGET_S:.0f} s)"
          f" {'pass' if five_mode_s < TIME_TARGET_S else 'FAIL'}; {len(runs)} runs in {batch_s:.0f} s on {args.workers} workers")
    for v in verdicts:
        print(f"{v['aircraft']:>9} {v['mode']:>12} {v['noise']:>8}: target {'met by ' + ', '.join(v['passing']) if v['met'] else 'NOT met'}")
    print(f"judged rows: {sum(r['pass'] for r in judged)}/{len(judged)} pass; modes meeting the target: "
          f"{sum(v['met'] for v in verdicts)}/{len(verdicts)}; results: {args.out}")
    return 0 if result["all_judged_pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
