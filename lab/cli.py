"""The ``flightlab`` command: argument parsing, progress display and exit codes — nothing else.

Every subcommand is a thin layer over the public Python API; the library below never prints.
Exit codes: 0 success, 2 bad input (a clear error message on stderr), 3 trim failure, 4 ``identify``
asked for several modes and some were not identified (the others are printed; each failure says why).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from . import __version__
from . import units as U
from .errors import FlightLabError, MissingChannelsError, NotATableError, RecordError, TrimError

__all__ = ["main", "build_parser"]


def _json_default(o):
    import numpy as np

    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    if hasattr(o, "to_dict"):
        return o.to_dict()
    raise TypeError(f"not JSON-able: {type(o).__name__}")


def _flying_qualities_line(fq: dict) -> str:
    """One line of the MIL-F-8785C levels (lab.modes.flying_qualities) for the console."""
    return (f"flying qualities (MIL-F-8785C, Class {fq['mil_class']}, Category {fq['category']}): "
            + "; ".join(f"{r['mode']} {r['level_text']}" for r in fq["modes"]))


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, default=_json_default, allow_nan=True))


def _progress_bar(label: str):
    """A terminal progress bar callback (fraction 0..1); silent when stderr is not a terminal."""
    if not sys.stderr.isatty():
        return None

    def cb(frac: float) -> None:
        n = int(30 * frac)
        sys.stderr.write(f"\r{label} [{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return cb


# --------------------------------------------------------------------------- shared options
def _add_condition_args(p: argparse.ArgumentParser, *, aircraft_required: bool = True) -> None:
    p.add_argument("--aircraft", required=aircraft_required, help="aircraft name (see `flightlab aircraft`)")
    p.add_argument("--altitude-ft", type=float, required=aircraft_required, help="pressure altitude [ft]")
    sp = p.add_mutually_exclusive_group(required=False)
    sp.add_argument("--speed-kcas", type=float, help="calibrated airspeed [kt]")
    sp.add_argument("--speed-keas", type=float, help="equivalent airspeed [kt]")
    sp.add_argument("--speed-ktas", type=float, help="true airspeed [kt]")
    sp.add_argument("--mach", type=float, help="Mach number")
    p.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle [deg] (default 0: level)")
    p.add_argument("--flaps", type=float, default=0.0, help="flap setting, 0 (up) .. 1 (full)")
    p.add_argument("--gear-down", action="store_true", help="gear down (default up)")
    p.add_argument("--cg-h", type=float, help="cg position as a fraction of the mean chord, h")
    p.add_argument("--weight-kg", type=float, help="total mass [kg]")
    p.add_argument("--throttle-fixed", type=float, metavar="X",
                   help="hold the throttle at X (0..1) and let the flight path float (static-test re-trim)")
    p.add_argument("--mode", choices=("level", "pullup", "turn"), default="level",
                   help="trim mode: level/climb (default), steady pull-up or steady turn at --load-factor")
    p.add_argument("--load-factor", type=float, default=None, help="target load factor n for pullup/turn")
    p.add_argument("--sideslip-deg", type=float, default=0.0,
                   help="straight flight held at this sideslip [deg] (a steady-heading sideslip: aileron, rudder and "
                        "bank trimmed to it; + wind from the right)")
    p.add_argument("--tab-rad", type=float, help="hold the trim tab at this angle [rad] (lab aircraft with a tab)")
    p.add_argument("--elevator", choices=("fixed", "free"), default="fixed",
                   help="stick held (fixed) or released (free: the elevator floats, the tab trims)")


def _condition(args):
    from .flight.trim import FlightCondition

    speeds = {"V_cas_m_s": args.speed_kcas, "V_eas_m_s": args.speed_keas, "V_tas_m_s": args.speed_ktas}
    kw = {k: v * U.KT_TO_M_S for k, v in speeds.items() if v is not None}
    if args.mach is not None:
        kw["mach"] = args.mach
    if not kw:
        raise FlightLabError("give an airspeed: --speed-kcas, --speed-keas, --speed-ktas or --mach")
    return FlightCondition(altitude_m=args.altitude_ft * U.FT_TO_M, gamma_rad=math.radians(args.gamma_deg),
                           flaps=args.flaps, gear_down=args.gear_down, **kw)


def _seed(text: str) -> int:
    """A ``--seed``: a non-negative integer (numpy's SeedSequence takes no negative entropy)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"the seed must be a whole number, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"the seed must be 0 or more, got {v} (any non-negative integer names "
                                         "one reproducible draw of noise and turbulence)")
    return v


def _record_time(text: str) -> float:
    """A time on a record's clock [s]: seconds, or ``hh:mm:ss[.fff]`` (a clock-time record runs in seconds
    since midnight: review, a user had to work out that 12:34:56 is t = 45296 s)."""
    t = text.strip()
    if ":" in t:
        parts = t.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            h, m, sec = int(parts[0]), int(parts[1]), float(parts[2].replace(",", "."))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: give seconds, or a clock time hh:mm:ss[.fff]") from None
        return 3600.0 * h + 60.0 * m + sec
    try:
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give seconds, or a clock time hh:mm:ss[.fff]") from None


def _trim_from_args(args):
    from .flight.aircraft import Aircraft
    from .flight.trim import trim

    ac = Aircraft.load(args.aircraft)
    if args.cg_h is not None or args.weight_kg is not None:
        ac.set_loading(weight_kg=args.weight_kg, cg_h=args.cg_h)
    cond = _condition(args)
    mode = args.mode
    n = args.load_factor if args.load_factor is not None else 1.0
    if mode in ("pullup", "turn") and args.load_factor is None:
        raise FlightLabError(f"--mode {mode} needs --load-factor n (> 1)")
    if args.throttle_fixed is not None:
        if mode != "level":
            raise FlightLabError("--throttle-fixed applies to straight flight only (not with --mode pullup/turn)")
        mode = "throttle_fixed"
    tab = args.tab_rad
    if tab is None and args.elevator == "fixed" and ac.has_tab and ac.has_stick_force:
        tab = "hands_off"  # lab aircraft: trim the tab for zero stick force
    tr = trim(ac, cond, mode=mode, throttle=args.throttle_fixed, load_factor=n, tab=tab, elevator=args.elevator,
              sideslip_rad=math.radians(args.sideslip_deg))
    return ac, tr


# --------------------------------------------------------------------------- subcommands
def cmd_aircraft(args) -> int:
    from .flight.aircraft import list_aircraft

    rows = list_aircraft()
    if args.json:
        _print_json([{"name": a.name, "source": a.source, "trims": a.trims, "description": a.description}
                     for a in rows])
        return 0
    print(f"{'aircraft':<18} {'source':<7} {'trims':<6} description")
    for a in rows:
        flag = "yes" if a.trims else "NO"
        print(f"{a.name:<18} {a.source:<7} {flag:<6} {a.description}")
    return 0


def cmd_trim(args) -> int:
    ac, tr = _trim_from_args(args)
    d = tr.to_dict()
    d["h_reference"] = ac.geometry.h_reference
    if args.json:
        _print_json(d)
        return 0
    print(f"{tr.aircraft}: trimmed ({tr.mode}) at {tr.condition.describe()}, h = {tr.cg_h:.3f}, "
          f"W = {tr.weight_N:.0f} N")
    level = tr.mode in ("level", "throttle_fixed")
    for k, unit in (("V_tas_m_s", "m/s"), ("V_cas_m_s", "m/s"), ("rho_kg_m3", "kg/m^3"), ("load_factor", "g"),
                    ("CL", "-"), ("alpha_rad", "rad"), ("beta_rad", "rad"), ("theta_rad", "rad"), ("phi_rad", "rad"),
                    ("gamma_rad", "rad"), ("p_rad_s", "rad/s"), ("q_rad_s", "rad/s"), ("r_rad_s", "rad/s"),
                    ("elevator_rad", "rad"), ("aileron_rad", "rad"), ("rudder_rad", "rad"),
                    ("throttle", "0..1"), ("tab_rad", "rad"), ("stick_force_N", "N"),
                    ("hinge_moment_coefficient", "-")):
        v = d.get(k)
        if k in ("load_factor", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad") and level and not (v and abs(v - (
                1.0 if k == "load_factor" else 0.0)) > 1e-9):
            continue            # straight and level: n = 1 and no rates or bank, not worth a line each
        if v is not None:
            deg = (f"  ({math.degrees(v):.3f} deg)" if unit == "rad" else
                   f"  ({math.degrees(v):.3f} deg/s)" if unit == "rad/s" else "")
            print(f"  {k:<26} {v:12.6g} {unit}{deg}")
    print(f"  max residual {tr.max_residual:.2e} after {tr.evaluations} evaluations ({tr.solve_time_s * 1e3:.0f} ms)")
    return 0


def cmd_fly(args) -> int:
    from .flight.fly import Input, SpeedHold, Turbulence, WingsLevelHold, fly
    from .report.record_plot import plot_record
    from .sensors import MeasurementModel
    from .signals import parse_input_spec

    _writable_dir(args.out, "--out")            # before the flight, not after it
    if args.name is not None and (not args.name.strip() or Path(args.name).name != args.name
                                  or args.name in (".", "..")):
        raise FlightLabError(f"--name {args.name!r} must be a file stem (no directory part): the files go in --out")

    inputs = [Input(*parse_input_spec(s)) for s in (args.input or [])]
    holds = []
    for h in (args.hold or "").split(","):
        h = h.strip()
        if not h:
            continue
        if h == "wings-level":
            holds.append(WingsLevelHold())
        elif h == "speed":
            holds.append(SpeedHold())
        else:
            raise FlightLabError(f"unknown hold {h!r}; choose wings-level and/or speed")
    ac, tr = _trim_from_args(args)
    turb = None
    if args.turbulence != "none":
        turb = Turbulence.level(args.turbulence)
    meas = MeasurementModel.preset(args.noise, seed=args.seed) if args.noise != "none" else None
    rec = fly(ac, tr, inputs, args.duration_s, rate_hz=args.rate_hz, holds=holds, turbulence=turb,
              measurement=meas, seed=args.seed, progress=_progress_bar("flying"))
    out = Path(args.out)
    name = args.name or f"{ac.name}-record"
    data_path = rec.save(out / f"{name}.{args.format}")
    png = plot_record(rec, out / f"{name}.png")
    summary = {"record": str(data_path), "sidecar": str(rec.sidecar_path(data_path)), "plot": str(png),
               "samples": len(rec), "duration_s": rec.duration_s, "channels": list(rec.channels),
               "trim": tr.to_dict()}
    summary["warnings"] = list(rec.meta.get("warnings", []))
    for w in summary["warnings"]:
        print(f"flightlab: warning: {w}", file=sys.stderr)
    if args.json:
        _print_json(summary)
    else:
        print(f"wrote {data_path} ({len(rec)} samples, {len(rec.channels)} channels), its sidecar and {png}")
    return 0


def cmd_linear(args) -> int:
    from .linear.cli_commands import format_linear_text, linear_command

    if args.model is not None:
        if args.aircraft is not None:
            raise FlightLabError("give either MODEL.toml or --aircraft, not both")
        # every aircraft flag not at its default (review: --speed-kcas, --weight-kg, --mode ... had been ignored)
        defaults = {"gamma_deg": 0.0, "flaps": 0.0, "gear_down": False, "mode": "level", "elevator": "fixed",
                    "model_kind": "continuous"}
        keys = ("altitude_ft", "speed_kcas", "speed_keas", "speed_ktas", "mach", "gamma_deg", "flaps", "gear_down",
                "cg_h", "weight_kg", "throttle_fixed", "mode", "load_factor", "tab_rad", "elevator", "model_kind")
        given = ["--" + k.replace("_", "-") for k in keys if getattr(args, k, None) != defaults.get(k)]
        if given:
            raise FlightLabError(f"{', '.join(given)} {'applies' if len(given) == 1 else 'apply'} to --aircraft, not "
                                 "to a model file: the file's [flight_condition] sets its condition")
        if args.out:
            _writable_dir(args.out, "--out")
        res = linear_command(args.model, out_dir=args.out)
    else:
        if args.aircraft is None or args.altitude_ft is None:
            raise FlightLabError("flightlab linear needs MODEL.toml, or --aircraft A --altitude-ft H --speed-kcas V")
        if args.out:
            _writable_dir(args.out, "--out")        # before the trim
        ac, tr = _trim_from_args(args)
        res = linear_command(fdm=ac.fdm, model=args.model_kind, out_dir=args.out, trim=tr.to_dict())
    if args.json:
        _print_json(res)
    else:
        print(format_linear_text(res, matrices=args.matrices))
        if res.get("written"):
            w = res["written"]
            print(f"wrote {w['report']}, {Path(w['results']).name} and {len(w['figures'])} figures")
    return 0


def cmd_book(args) -> int:
    from .linear.cli_commands import book_command

    res = book_command(args.out)
    if args.json:
        _print_json(res)
    else:
        print(f"wrote {res.get('report')}: {res.get('rows')} numbers compared, worst relative difference "
              f"{res.get('worst_rel_diff', float('nan')):.2e} ({res.get('worst')}); all matched: {res.get('all_matched')}")
        for m in res.get("mismatches", []):
            print(f"  MISMATCH {m}")
    return 0 if res.get("all_matched", False) else 1


def _value_list(text: str, flag: str, example: str, what: str, most: int, digits: int | None = None) -> list[float]:
    """``START:STOP:STEP`` (STOP inclusive, never exceeded) or a comma list -> floats; ``most`` values
    at most (``what`` names them in the message); ``digits`` rounds the range's values."""
    try:
        if ":" in text:
            a, b, step = (float(x) for x in text.split(":"))
            if not (step > 0 and b >= a and math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            n = int(math.floor((b - a) / step + 1e-9)) + 1
            if n > most:
                raise FlightLabError(f"{flag} {text!r} gives {n} {what}; {most} at most")
            vals = [a + i * step for i in range(n)]
            return vals if digits is None else [round(v, digits) for v in vals]
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise FlightLabError(f"{flag} {text!r}: give START:STOP:STEP (e.g. {example}) or a comma list") from None


def _speeds_kcas(text: str) -> list[float]:
    """``120:200:10`` (inclusive) or ``120,140,160`` -> list of speeds [kt]."""
    return _value_list(text, "--speeds-kcas", "120:200:10", "speeds (a static test flies a few dozen)", 200)


#: Flags of the simulated tests that a measured table's reduction (--data) does not use (a flag
#: at its parser default was not given: the defaults are the parser's, ``args._defaults``).
_SIMULATOR_FLAGS = ("plan", "aircraft", "altitude_ft", "cg_h", "speeds_kcas", "speed_kcas",
                    "weight_kg", "power", "power_effects", "noise", "turbulence", "seed", "tab_variant",
                    "compare_glide", "load_factors", "average_s")
# (static's --reference-kcas and --friction-n also serve --data: the speed the table's points were
# trimmed at and the aircraft's friction band, for the 14 CFR 25.173 reading)
#: ... and the flags that only a measured table's reduction uses.
_DATA_FLAGS = ("aircraft_geometry", "column_map", "loading", "turn_data")


def _check_data_flags(args, command: str) -> None:
    """One error for flags that do nothing in the mode asked: the simulator's with ``--data`` (in
    review ``--aircraft c17p --noise`` beside ``--data`` ran with exit 0, the unknown aircraft
    unsaid), a table's without it."""
    flag = lambda k: "--" + k.replace("_", "-")   # noqa: E731
    if getattr(args, "data", None):
        defaults = getattr(args, "_defaults", {})
        given = [flag(k) for k in _SIMULATOR_FLAGS if k in defaults and getattr(args, k) != defaults[k]]
        if given:
            raise FlightLabError(f"flightlab {command} --data reduces the measured table and flies nothing: "
                                 f"{', '.join(given)} {'is' if len(given) == 1 else 'are'} for the simulated test "
                                 "and would do nothing; leave "
                                 f"{'it' if len(given) == 1 else 'them'} out (the aircraft's geometry comes from "
                                 "--aircraft-geometry, the cg and weight from the table or --loading)")
    else:
        given = [flag(k) for k in _DATA_FLAGS if getattr(args, k, None)]
        if given:
            raise FlightLabError(f"{', '.join(given)} {'goes' if len(given) == 1 else 'go'} with --data POINTS.csv "
                                 f"(a measured table); the simulated {command} test does not use "
                                 f"{'it' if len(given) == 1 else 'them'}")


def _counter_bar(label: str):
    bar = _progress_bar(label)
    return None if bar is None else (lambda done, total: bar(done / total))


#: --flight-phase to the phase of 14 CFR 25.173(b)'s free-return allowance and 25.175's speed range
#: ("climb-approach-landing": the 10 % allowance alone, no range).
_FLIGHT_PHASE = {"cruise": "cruise", "climb": "climb", "approach": "approach", "landing": "landing",
                 "climb-approach-landing": "climb, approach or landing"}


def _speed_limits(args) -> dict | None:
    """--vsr-kcas, --vsw-kcas, --vmax-kcas as 14 CFR 25.175's bounding speeds [kt], or None if none given."""
    lim = {"vsr_kt": args.vsr_kcas, "vsw_kt": args.vsw_kcas, "vmax_kt": args.vmax_kcas}
    given = {k: v for k, v in lim.items() if v is not None}
    for k, v in given.items():                    # before any point is flown (review: after the campaign)
        if not (math.isfinite(v) and v > 0):
            raise FlightLabError(f"--{k[:-3].replace('_', '-')}-kcas {v:g}: give a positive number of knots (calibrated "
                                 "airspeed; equivalent for a table without one)")
    if given and args.controls == "fixed":
        raise FlightLabError("--vsr-kcas, --vsw-kcas and --vmax-kcas bound 14 CFR 25.175's speed range for the stick "
                             "force against speed, which needs the controls-free points: drop them, or use "
                             "--controls free or both")
    return given or None


def cmd_static(args) -> int:
    from .static.campaign import StaticPlan
    from .static.pipeline import reduce_data, run_static, write_outcome

    _check_data_flags(args, "static")
    if args.out:
        _writable_dir(args.out, "--out")        # before the test points are flown
    if args.data:
        if not args.aircraft_geometry:
            raise FlightLabError("--data needs --aircraft-geometry GEOM.toml (wing area, chord, elevator, gearing)")
        outcome = reduce_data(args.data, args.aircraft_geometry, column_map=args.column_map, loading=args.loading,
                              controls=args.controls, friction_band_N=args.friction_n or None,
                              trim_speed_kt=args.reference_kcas, flight_phase=_FLIGHT_PHASE[args.flight_phase],
                              speed_limits_kt=_speed_limits(args))
        title = f"Static stability from measured data: {Path(args.data).name}"
        out = args.out or "reports/static-data"
    else:
        if args.plan:
            plan = StaticPlan.from_toml(args.plan)
        else:
            if not (args.aircraft and args.altitude_ft is not None and args.cg_h and args.speeds_kcas):
                raise FlightLabError("flightlab static needs --plan FILE, or --aircraft, --altitude-ft, --cg-h and "
                                     "--speeds-kcas (or --data POINTS.csv --aircraft-geometry GEOM.toml)")
            speeds = [v * U.KT_TO_M_S for v in _speeds_kcas(args.speeds_kcas)]
            plan = StaticPlan(
                args.aircraft, args.altitude_ft * U.FT_TO_M, tuple(args.cg_h), tuple(speeds),
                reference_speed_cas_m_s=None if args.reference_kcas is None else args.reference_kcas * U.KT_TO_M_S,
                weight_kg=args.weight_kg, controls=args.controls, power=args.power,
                power_effects=None if args.power_effects is None else args.power_effects == "on",
                friction_band_N=args.friction_n, noise=args.noise,
                turbulence=args.turbulence, tab_variant=args.tab_variant, seed=args.seed)
        outcome = run_static(plan, progress=_counter_bar("flying test points"), compare_glide=args.compare_glide,
                             flight_phase=_FLIGHT_PHASE[args.flight_phase], speed_limits_kt=_speed_limits(args))
        title = f"Static stability flight test: {plan.aircraft}"
        out = args.out or f"reports/static-{plan.aircraft}"
    written = write_outcome(outcome, out, title=title)
    if args.json:
        _print_json({**outcome.to_dict(), "report": written})
    else:
        d = outcome.to_dict()
        for key, label in (("neutral_point_fixed", "controls-fixed neutral point h_n "),
                           ("neutral_point_free", "controls-free neutral point h_n'")):
            npd = d.get(key)
            if npd:
                lo, hi = npd["ci95"]
                print(f"{label} = {npd['h']:.4f} c̄  (95% CI {lo if lo is None else round(lo, 4)} .. "
                      f"{hi if hi is None else round(hi, 4)}; fractions of the mean chord aft of its leading edge)")
        from .report.static import report_warnings

        # what the report's Warnings and Failures say, on the console too (review: a campaign with six
        # points below the stall, or h_n extrapolated 3.3 cg spans, printed only its neutral points)
        for w in dict.fromkeys([*d.get("warnings", []), *report_warnings(outcome.result, outcome.points)]):
            print(f"warning: {w}")
        _print_failures(d.get("failures") or [], "test point")
        for n in d.get("notes", []):
            print(f"note: {n}")
        print(f"report: {written['report']}")
    return 0


def _print_failures(failures: list, what: str) -> None:
    """One console line per distinct failure reason (the speeds or cgs it hit), the rest in the report."""
    if not failures:
        return
    by_reason: dict[str, list] = {}     # head of the reason -> [its first full text, where]
    for f in failures:
        err = str(f.get("error", "?"))
        reason = err.split("Likely reason: ", 1)[-1].rstrip(".") if "Likely reason: " in err else err
        where = []
        if f.get("speed_cas_m_s") is not None:
            where.append(f"{f['speed_cas_m_s'] / U.KT_TO_M_S:.0f} KCAS")
        if f.get("cg_h") is not None:
            where.append(f"h {f['cg_h']:.3f}")
        if f.get("load_factor") is not None:
            where.append(f"n {f['load_factor']:g}")
        # grouped by the reason's head ("below stall speed"), its first full text as the example
        key = reason.split(":", 1)[0]
        first, places = by_reason.setdefault(key, [reason, []])
        places.append(", ".join(where))
    print(f"warning: {len(failures)} {what}(s) failed and are not in the reduction:")
    for first, where in by_reason.values():
        print(f"  {len(where)} at {'; '.join(where[:6])}{' …' if len(where) > 6 else ''}: {first}")


def _load_factors(text: str) -> list[float]:
    """``START:STOP:STEP`` (inclusive) or a comma list of load factors [g]."""
    return _value_list(text, "--load-factors", "1:2:0.25, or 1,1.5,2 [g]", "load factors (a manoeuvre test flies a few)",
                       50, digits=10)


def _manoeuvre_both(args, plan=None) -> int:
    """``flightlab manoeuvre --manoeuvre both``: the pull-ups and the turns (flown from ``plan``, or
    read from ``--data`` and ``--turn-data``), each reported, and the neutral points and damping
    term from the two manoeuvre points."""
    from dataclasses import replace

    from .report.manoeuvre import write_combined_report, write_manoeuvre_report
    from .static.manoeuvre import (combination_warnings, combined_truth, neutral_point_from_manoeuvres,
                                   pitch_rate_factor, reduce_manoeuvre_data, run_manoeuvre)

    outs, written = {}, {}
    if plan is not None:
        out = Path(args.out or f"reports/manoeuvre-{plan.aircraft}")
        tplan = replace(plan, manoeuvre="turn", average_s=args.average_s, seed=plan.seed + 1)
        for key, p, what in (("pullup", plan, "pull-ups"), ("turn", tplan, "steady turns")):
            outs[key] = run_manoeuvre(p, progress=_counter_bar(f"flying the {what}"))
        titles = {k: f"Manoeuvre points flight test ({w}): {plan.aircraft}"
                  for k, w in (("pullup", "pull-ups"), ("turn", "steady turns"))}
        label = plan.aircraft
    else:
        out = Path(args.out or "reports/manoeuvre-data")
        a, b = Path(args.data), Path(args.turn_data)
        if a.is_file() and b.is_file() and (a.resolve() == b.resolve() or a.read_bytes() == b.read_bytes()):
            # (in review the same table given twice read −M_q/μ_1 = 0.0000 ± 0.0253 with exit 0)
            raise FlightLabError(f"--data and --turn-data are the same table ({a.name}): the combination needs the "
                                 "pull-ups' table and the turns' (their pitch rates per g differ by about half, which "
                                 "is what separates the damping term from the neutral point)")
        for key, path in (("pullup", args.data), ("turn", args.turn_data)):
            outs[key] = reduce_manoeuvre_data(path, args.aircraft_geometry, column_map=args.column_map,
                                              loading=args.loading, controls=args.controls, manoeuvre=key,
                                              controller=args.controller, limit_load_factor_g=args.limit_load_factor_g)
        titles = {"pullup": f"Manoeuvre points from measured pull-ups: {Path(args.data).name}",
                  "turn": f"Manoeuvre points from measured turns: {Path(args.turn_data).name}"}
        label = f"{Path(args.data).name} and {Path(args.turn_data).name}"
    for key, sub in (("pullup", "pullups"), ("turn", "turns")):
        o = outs[key]
        written[key] = write_manoeuvre_report(o.result, o.points, out / sub, title=titles[key],
                                              conditions=o.conditions, truth=o.truth, failures=o.failures,
                                              notes=o.notes, force_gradient=o.force_gradient)
    (kp, sp), (kt, st) = (pitch_rate_factor(outs[k].points, k) for k in ("pullup", "turn"))
    combo = neutral_point_from_manoeuvres(outs["pullup"].result, kp, outs["turn"].result, kt)
    warnings = combination_warnings(outs["pullup"].points, (kp, sp), outs["turn"].points, (kt, st))
    if plan is not None:
        truth = combined_truth(outs["pullup"], outs["turn"], plan.aircraft, plan.power_effects)
        conditions = {k: v for k, v in outs["pullup"].conditions.items()
                      if k not in ("manoeuvre", "manoeuvre_kind", "points_averaged_s", "seed")}
        conditions.update({"pullups_averaged_s": plan.average_s, "turns_averaged_s": tplan.average_s,
                           "seeds": [plan.seed, tplan.seed]})
    else:
        truth = None
        conditions = {"pull-up data": str(args.data), "turn data": str(args.turn_data),
                      "column_map": None if args.column_map is None else str(args.column_map)}
    conditions["k_source"] = sp if sp == st else f"pull-ups {sp}; turns {st}"
    rep = write_combined_report(combo, out, title=f"Neutral points from pull-ups and turns: {label}",
                                conditions=conditions, truth=truth,
                                sub_reports={"pull-ups": "pullups/README.md", "steady turns": "turns/README.md"},
                                notes=[*(f"warning: {w}" for w in warnings),
                                       *(f"pull-ups: {n}" for n in outs["pullup"].notes),
                                       *(f"turns: {n}" for n in outs["turn"].notes)])
    if args.json:
        _print_json({"combined": combo, "truth": truth, "warnings": warnings, "pullup": outs["pullup"].to_dict(),
                     "turn": outs["turn"].to_dict(), "report": rep, "reports": written})
        return 0
    print(f"k = (V/g) dq/dn: pull-ups {kp:.3f} ({sp}); turns {kt:.3f} ({st})")
    for which, lab in (("fixed", "h_n "), ("free", "h_n'")):
        c = combo.get(which)
        if c:
            print(f"{lab} = {c['h_n']:.4f} c̄ (95% CI {c['ci95'][0]:.4f} .. {c['ci95'][1]:.4f}); "
                  f"-M_q/mu_1 = {c['damping_term']:.4f} ± {c['damping_term_se']:.4f} "
                  f"(h_m pull-ups {c['h_m_pullup']:.4f}, turns {c['h_m_turn']:.4f})")
    for w in warnings:
        print(f"warning: {w}")
    print(f"report: {rep['report']}")
    return 0


def _replay_speed_stability(extras) -> list[str]:
    """The replay index's line on the stick force against speed (14 CFR 25.173)."""
    ss = (extras or {}).get("speed_stability")
    if not ss:
        return []
    cg = ", ".join(f"{r['average_gradient_N_per_kt']:.2f} N/kt at h = {r['h']:.2f} ({r['verdict'].split(' (')[0]})"
                   for r in ss["cg"] if "average_gradient_N_per_kt" in r)
    text = ("Stick force against speed (14 CFR 25.173(c), at least 1 lb per 6 kt = 0.741 N/kt): average gradient "
            f"from the trim speed, the worse side, {cg}.")
    a = (ss.get("cg_limits") or {}).get("aft") or {}
    lo, hi = a.get("ci95") or [None, None]
    if a.get("h") is not None:
        text += (f" It falls to the minimum at h = {a['h']:.3f}" + (f" (95 % CI {lo:.3f} – {hi:.3f})" if lo is not None
                                                                   and hi is not None else "")
                 + ": the aft cg limit that rule sets here (static/README.md).")
    rngs = [r["speed_range"] for r in ss["cg"] if (r.get("speed_range") or {}).get("covered") is not None]
    if rngs:
        lo = min(r["required_kt"][0] for r in rngs)
        hi = max(r["required_kt"][1] for r in rngs)
        flo, fhi = min(r["flown_kt"][0] for r in rngs), max(r["flown_kt"][1] for r in rngs)
        short = max(max(r["short_kt"].values()) for r in rngs)
        text += (f" 14 CFR {rngs[0]['paragraph']} asks the slope over {lo:.0f}-{hi:.0f} kt at the widest (each cg's "
                 f"range carries its own free return); the points flew {flo:.0f}-{fhi:.0f} kt, "
                 + ("reaching every cg's range." if all(r["covered"] for r in rngs)
                    else f"up to {short:.0f} kt short of a cg's range: the speeds of a Cook exercise, not a "
                         "certification test's."))
    return [text, ""]


def _replay_force_gradient(rating, report: str = "manoeuvre/README.md") -> list[str]:
    """The replay index's lines on the stick force per g against MIL-F-8785C Table V."""
    if not rating:
        return []
    from .modes.flying_qualities import level_text

    cg = ", ".join(f"{r['stick_force_per_g_N']:.0f} N/g at h = {r['h']:.2f} ({level_text(r.get('level'))})"
                   for r in rating["cg"])
    aft = (rating.get("cg_limits") or {}).get("aft_level1") or {}
    lo, hi = aft.get("ci95") or [None, None]
    ctl = {"centerstick": "centre stick"}.get(rating["controller"], rating["controller"])
    text = f"Stick force per g ({ctl}, n_L {rating['limit_load_factor_g']:g} g, MIL-F-8785C 3.2.2.2.1): {cg}."
    if aft.get("h") is not None:
        text += (f" It falls to the Level 1 minimum of {aft['at_N_per_g']:.0f} N/g at h = {aft['h']:.3f}"
                 + (f" (95 % CI {lo:.3f} – {hi:.3f})" if lo is not None and hi is not None else "")
                 + ": the aft cg limit the manoeuvring stick force sets.")
    return [text + f" (Table V is not confirmed against the specification's text: {report}.)", ""]


def _sideslips_deg(text: str) -> list[float]:
    """``-8:8:2`` (inclusive) or ``-6,-3,0,3,6`` -> sideslips [deg]."""
    return _value_list(text, "--sideslips-deg", "-8:8:2, or -6,-3,0,3,6", "sideslips (a test flies a dozen or so)", 100)


def cmd_sideslip(args) -> int:
    from .report.sideslip import write_sideslip_report
    from .static.sideslip import SideslipPlan, reduce_sideslip_data, run_sideslips

    if args.out:
        _writable_dir(args.out, "--out")
    if args.data:
        given = [f for f, v in (("--aircraft", args.aircraft), ("--altitude-ft", args.altitude_ft),
                                ("--speed-kcas", args.speed_kcas), ("--cg-h", args.cg_h),
                                ("--weight-kg", args.weight_kg), ("--noise", None if args.noise == "none" else args.noise),
                                ("--sideslips-deg", args.sideslips_deg), ("--seed", args.seed),
                                ("--turbulence", args.turbulence != "none" or None)) if v is not None]
        if given:
            raise FlightLabError(f"flightlab sideslip --data reduces the measured table and flies nothing: "
                                 f"{', '.join(given)} would do nothing; leave them out")
        outcome = reduce_sideslip_data(args.data, column_map=args.column_map,
                                       rudder_travel_rad=None if args.rudder_travel_deg is None
                                       else math.radians(args.rudder_travel_deg))
        title = f"Steady-heading sideslips from measured data: {Path(args.data).name}"
        out = args.out or "reports/sideslip-data"
    else:
        if args.column_map or args.rudder_travel_deg is not None:
            raise FlightLabError("--column-map and --rudder-travel-deg go with --data POINTS.csv (the simulated test "
                                 "measures the rudder's travel itself)")
        if not (args.aircraft and args.altitude_ft is not None and args.speed_kcas is not None):
            raise FlightLabError("flightlab sideslip needs --aircraft, --altitude-ft and --speed-kcas (or --data "
                                 "POINTS.csv)")
        if not (math.isfinite(args.speed_kcas) and args.speed_kcas > 0):
            raise FlightLabError(f"--speed-kcas {args.speed_kcas:g}: give the test speed, a positive number of knots")
        betas = (tuple(math.radians(b) for b in _sideslips_deg(args.sideslips_deg)) if args.sideslips_deg
                 else None)                        # None: planned from the aircraft (planned_sideslips_deg)
        plan = SideslipPlan(args.aircraft, args.altitude_ft * U.FT_TO_M, args.speed_kcas * U.KT_TO_M_S,
                            betas, cg_h=args.cg_h,
                            weight_kg=args.weight_kg, noise=args.noise,
                            turbulence=args.turbulence, seed=args.seed or 0)
        outcome = run_sideslips(plan, progress=_counter_bar("flying sideslips"))
        title = f"Steady-heading sideslips: {plan.aircraft}"
        out = args.out or f"reports/sideslip-{plan.aircraft}"
    written = write_sideslip_report(outcome, out, title=title)
    if args.json:
        _print_json({**outcome.to_dict(), "report": written})
        return 0
    d = outcome.to_dict()
    names = {"d_rudder_d_beta": "rudder per sideslip dζ/dβ", "d_aileron_d_beta": "aileron per sideslip dξ/dβ",
             "d_phi_d_beta": "bank per sideslip dφ/dβ"}
    for key, g in d["gradients"].items():
        t = (d.get("truth") or {}).get(key)
        print(f"{names[key]:<28} {g['gradient']:+.4f} deg/deg (95 % CI {g['ci95'][0]:+.4f} … {g['ci95'][1]:+.4f}), "
              f"{g['verdict']}" + (f"; linearisation {t:+.4f}" if t is not None else ""))
    from .static.sideslip import rule_text

    print(f"14 CFR 25.177(c): {rule_text(d['rule'])}")
    for n in d["notes"]:
        print(f"note: {n}")
    print(f"report: {written['report']}")
    return 0


def cmd_manoeuvre(args) -> int:
    from .report.manoeuvre import write_manoeuvre_report
    from .static.manoeuvre import ManoeuvrePlan, reduce_manoeuvre_data, run_manoeuvre

    if args.windup_rate_g_s is not None and (args.manoeuvre != "windup" or args.data):
        raise FlightLabError("--windup-rate-g-s goes with --manoeuvre windup, flown (not with --data)")
    if args.turn_data and not (args.data and args.manoeuvre == "both"):
        raise FlightLabError("--turn-data goes with --manoeuvre both --data PULLUPS.csv (the pull-ups' table) and "
                             "--aircraft-geometry GEOM.toml")
    _check_data_flags(args, "manoeuvre")
    if args.out:
        _writable_dir(args.out, "--out")
    if args.data:
        if not args.aircraft_geometry:
            raise FlightLabError("--data needs --aircraft-geometry GEOM.toml (wing area, chord, elevator, gearing)")
        if args.manoeuvre == "both":
            if not args.turn_data:
                raise FlightLabError("--manoeuvre both with --data PULLUPS.csv also needs --turn-data TURNS.csv (the "
                                     "turns at the same cgs, speed, weight and altitude)")
            return _manoeuvre_both(args)
        outcome = reduce_manoeuvre_data(args.data, args.aircraft_geometry, column_map=args.column_map,
                                        loading=args.loading, controls=args.controls, manoeuvre=args.manoeuvre,
                                        controller=args.controller, limit_load_factor_g=args.limit_load_factor_g)
        title = f"Manoeuvre points from measured data: {Path(args.data).name}"
        out = args.out or "reports/manoeuvre-data"
    else:
        if not (args.aircraft and args.altitude_ft is not None and args.cg_h and args.speed_kcas):
            raise FlightLabError("flightlab manoeuvre needs --aircraft, --altitude-ft, --speed-kcas and --cg-h "
                                 "(or --data POINTS.csv --aircraft-geometry GEOM.toml)")
        plan = ManoeuvrePlan(args.aircraft, args.altitude_ft * U.FT_TO_M, args.speed_kcas * U.KT_TO_M_S,
                             tuple(args.cg_h), tuple(_load_factors(args.load_factors)), weight_kg=args.weight_kg,
                             controls=args.controls,
                             power_effects=None if args.power_effects is None else args.power_effects == "on",
                             noise=args.noise, turbulence=args.turbulence,
                             average_s=args.average_s, seed=args.seed,
                             manoeuvre="pullup" if args.manoeuvre == "both" else args.manoeuvre,
                             controller=args.controller, limit_load_factor_g=args.limit_load_factor_g,
                             **({"windup_rate_g_s": args.windup_rate_g_s} if args.windup_rate_g_s is not None else {}))
        if args.manoeuvre == "both":
            return _manoeuvre_both(args, plan)
        what = {"turn": "steady turns", "windup": "wind-up turns"}.get(plan.manoeuvre, "pull-ups")
        outcome = run_manoeuvre(plan, progress=_counter_bar(f"flying the {what}"))
        title = f"Manoeuvre points flight test ({what}): {plan.aircraft}"
        out = args.out or f"reports/manoeuvre-{plan.aircraft}"
    written = write_manoeuvre_report(outcome.result, outcome.points, out, title=title, conditions=outcome.conditions,
                                     truth=outcome.truth, failures=outcome.failures, notes=outcome.notes,
                                     histories=outcome.histories, force_gradient=outcome.force_gradient)
    if args.json:
        _print_json({**outcome.to_dict(), "report": written})
        return 0
    d = outcome.result.to_dict()
    for key, label in (("manoeuvre_point_fixed", "controls-fixed manoeuvre point h_m "),
                       ("manoeuvre_point_free", "controls-free manoeuvre point h_m'")):
        p = d.get(key)
        if p:
            lo, hi = p["ci95"]
            print(f"{label} = {p['h']:.4f} c̄  (95% CI {lo if lo is None else round(lo, 4)} .. "
                  f"{hi if hi is None else round(hi, 4)}; fractions of the mean chord aft of its leading edge)")
    for c in d["cg"]:
        e = c["elevator_per_g_rad"]
        f = c["stick_force_per_g_N"]
        print(f"  h = {c['h']:.3f}: elevator per g {math.degrees(e):+.3f} deg/g" if e is not None else
              f"  h = {c['h']:.3f}", end="")
        print(f", stick force per g {f:+.1f} N/g" if f is not None else "")
    for line in _replay_force_gradient(outcome.force_gradient, report="the report")[:1]:
        print(line)
    for w in d.get("warnings", []):
        print(f"warning: {w}")
    for n in (outcome.force_gradient or {}).get("notes", []):
        if n.startswith("n/α reads"):            # an incidence in the wrong unit: on the console too
            print(f"warning: {n}")
    _print_failures(d.get("failures") or [], "point")
    for n in outcome.notes:
        print(f"note: {n}")
    print(f"report: {written['report']}")
    return 0


def cmd_replay(args) -> int:
    """The book's Jetstream exercises (Examples 3.2, 3.3), replayed, with the manoeuvre points and the
    mode tests beyond them: reports under reports/replay/."""
    from .io import atomic_write_text
    from .modes.flying_qualities import level_text
    from .static.pipeline import run_static, write_outcome

    from dataclasses import replace

    from .static.example import EXAMPLE_PLAN

    out = _writable_dir(args.out, "--out")      # before the flights
    plan = replace(EXAMPLE_PLAN, tab_variant=True, seed=args.seed)  # the example data set's settings
    outcome = run_static(plan, progress=_counter_bar("flying the Jetstream test points"), compare_glide=True)
    written = write_outcome(outcome, out / "static",
                            title="Replay of Cook Examples 3.2 and 3.3: Jetstream static stability, controls fixed and free")
    d = outcome.to_dict()
    fixed, free = d["neutral_point_fixed"], d["neutral_point_free"]

    def np_text(npd):
        if not npd:
            return "not reduced"
        lo, hi = npd["ci95"]
        ci = f"95% CI {lo:.3f} .. {hi:.3f}" if lo is not None and hi is not None else "interval unbounded"
        return f"{npd['h']:.3f} c̄ ({ci})"

    st_truth = outcome.truth or {}

    def truth_cell(which):
        v = (st_truth.get("flight_test_expectation") or {}).get("h_n" if which == "fixed" else "h_n_free")
        npd = fixed if which == "fixed" else free
        if v is None:
            return "—"
        inside = bool(npd) and None not in npd["ci95"] and npd["ci95"][0] <= v <= npd["ci95"][1]
        return f"{v:.3f} c̄ ({'in' if inside else 'NOT in'} 95 % CI)"

    def design_cell(which):
        v = (st_truth.get("design") or {}).get("h_n" if which == "fixed" else "h_n_free")
        return "—" if v is None else f"{v:.3f} c̄"

    index = "\n".join([
        "# flightlab replay: the book's flight-test exercises", "",
        "Cook, *Flight Dynamics Principles*, Examples 3.2 and 3.3, flown on the lab's Jetstream-class aircraft",
        "(a teaching model from public figures) with light measurement noise, light turbulence and 8 N of",
        "control-circuit friction, and reduced as the book does.", "",
        "| part | result | book | the same test noise-free | aerodynamic, power off (design) | report |",
        "| --- | --- | --- | --- | --- | --- |",
        f"| controls-fixed neutral point h_n | {np_text(fixed)} | 0.37 | {truth_cell('fixed')} | "
        f"{design_cell('fixed')} | [static/README.md](static/README.md) |",
        f"| controls-free neutral point h_n' | {np_text(free)} | 0.44 | {truth_cell('free')} | "
        f"{design_cell('free')} | [static/README.md](static/README.md) |", "",
        "The test is flown as the book's, power on (throttle at level-flight power): the thrust line and the "
        "slipstream over the tail move the trim-gradient neutral points forward of the aerodynamic (power-off) "
        "ones, so the flight test is compared with the same plan flown without noise, turbulence or friction; "
        "\"in 95 % CI\" says whether the interval holds it (docs/static-plan.md).", "",
        *_replay_speed_stability(outcome.extras)])
    man_d, man_written = None, None
    if not args.no_manoeuvre:
        from .report.manoeuvre import write_manoeuvre_report
        from .static.manoeuvre import ManoeuvrePlan, run_manoeuvre

        mp = ManoeuvrePlan("jetstream", REPLAY_MODES_ALTITUDE_FT * U.FT_TO_M, REPLAY_MODES_KCAS * U.KT_TO_M_S,
                           plan.cg_h, weight_kg=plan.weight_kg, controls="both", power_effects=False,
                           noise="light", turbulence="light", seed=args.seed)
        mout = run_manoeuvre(mp, progress=_counter_bar("flying the Jetstream pull-ups"))
        man_written = write_manoeuvre_report(
            mout.result, mout.points, out / "manoeuvre",
            title=(f"Manoeuvre points: the lab's Jetstream at {REPLAY_MODES_ALTITUDE_FT:.0f} ft, {REPLAY_MODES_KCAS:.0f} "
                   "KCAS, steady pull-ups 1-2 g (power effects off; light noise and turbulence)"),
            conditions=mout.conditions, truth=mout.truth, failures=mout.failures, notes=mout.notes,
            force_gradient=mout.force_gradient)
        man_d = mout.to_dict()
        truth = man_d.get("truth") or {}

        def t_text(key):
            v = truth.get(key)
            npd = man_d.get("manoeuvre_point_fixed" if key == "h_m" else "manoeuvre_point_free") or {}
            ci = npd.get("ci95") or [None, None]
            if v is None:
                return "—"
            inside = None not in ci and ci[0] <= v <= ci[1]
            return f"{v:.3f} c̄ ({'in' if inside else 'NOT in'} 95 % CI)"

        index += "\n".join([
            "", "## Manoeuvre points", "",
            f"Beyond the book's exercises: steady symmetric pull-ups at 1 to 2 g by 0.25 at the same three cg "
            f"positions, {REPLAY_MODES_ALTITUDE_FT:.0f} ft and {REPLAY_MODES_KCAS:.0f} KCAS, tab held at each cg's "
            "hands-off 1-g trim, power effects off (so the design hinge moment gives the controls-free truth), light "
            "noise and turbulence; reduced along the manoeuvre (elevator and hinge moment against C_L = n C_W, "
            "docs/manoeuvre.md). Truth: JSBSim's linearisation at each cg's 1-g trim, thrust held.", "",
            "| part | result | truth | report |", "| --- | --- | --- | --- |",
            f"| controls-fixed manoeuvre point h_m | {np_text(man_d.get('manoeuvre_point_fixed'))} | {t_text('h_m')} "
            "| [manoeuvre/README.md](manoeuvre/README.md) |",
            f"| controls-free manoeuvre point h_m' | {np_text(man_d.get('manoeuvre_point_free'))} | "
            f"{t_text('h_m_free')} | [manoeuvre/README.md](manoeuvre/README.md) |", "",
            "A 95 % interval misses its truth one time in twenty; besides, the same plan flown without noise or "
            "turbulence reads h_m and h_m' about 0.003 c̄ aft of the linearisation's truth (its linear aerodynamics "
            "against the aircraft's own over 1-2 g: docs/manoeuvre.md).", "", *_replay_force_gradient(mout.force_gradient)])
    side_d, side_written = None, None
    if not args.no_sideslip:
        from .report.sideslip import write_sideslip_report
        from .static.sideslip import SideslipPlan, run_sideslips

        splan = SideslipPlan("jetstream", REPLAY_MODES_ALTITUDE_FT * U.FT_TO_M, REPLAY_MODES_KCAS * U.KT_TO_M_S,
                             weight_kg=plan.weight_kg, noise="light", turbulence="light", seed=args.seed)
        sout = run_sideslips(splan, progress=_counter_bar("flying the Jetstream sideslips"))
        side_written = write_sideslip_report(
            sout, out / "sideslip", title=(f"Steady-heading sideslips: the lab's Jetstream at "
                                           f"{REPLAY_MODES_ALTITUDE_FT:.0f} ft, {REPLAY_MODES_KCAS:.0f} KCAS "
                                           "(light noise and turbulence)"))
        side_d = sout.to_dict()
        index += "\n".join(["", "## Steady-heading sideslips", "", _replay_sideslip_text(side_d), ""])
    lin_d, lin_written = None, None
    if not args.no_linear:
        from .flight.aircraft import Aircraft
        from .flight.trim import FlightCondition, trim as _trim
        from .linear.cli_commands import linear_command

        lac = Aircraft.load("jetstream")
        ltr = _trim(lac, FlightCondition(REPLAY_MODES_ALTITUDE_FT * U.FT_TO_M, V_cas_m_s=REPLAY_MODES_KCAS * U.KT_TO_M_S),
                    tab="hands_off" if (lac.has_tab and lac.has_stick_force) else None)
        lin_d = linear_command(fdm=lac.fdm, out_dir=out / "linear", trim=ltr.to_dict())
        lin_written = lin_d["written"]
        index += "\n".join(["", "## The linear model", "", _replay_linear_text(lin_d), ""])
    modes_d, modes_written, modes_rows = None, None, []
    if not args.no_modes:
        from .modes import ModesPlan, run_modes
        from .report.modes import write_modes_report

        bar = _progress_bar("flying the Jetstream mode tests")
        mplan = ModesPlan("jetstream", REPLAY_MODES_ALTITUDE_FT * U.FT_TO_M, REPLAY_MODES_KCAS * U.KT_TO_M_S,
                          noise="calm", seed=args.seed)
        done = []

        def tick(msg):
            if ": done in " in msg:
                done.append(msg)
                if bar:
                    bar(len(done) / len(mplan.modes))

        moutcome = run_modes(mplan, progress=tick)
        modes_written = write_modes_report(
            moutcome, out / "modes", title=(f"Mode identification: the lab's Jetstream at {REPLAY_MODES_ALTITUDE_FT:.0f} ft, "
                                            f"{REPLAY_MODES_KCAS:.0f} KCAS (light instrumentation noise, calm air)"))
        modes_d = moutcome.to_dict()
        for m in modes_d["modes"]:
            err = m.get("error") or {}
            cov = [v for k, v in err.items() if k.endswith("_covered")]
            cov_text = "—" if not cov else ("yes" if all(cov) else "no: " + ", ".join(
                k[:-len("_covered")] for k, v in err.items() if k.endswith("_covered") and not v))
            modes_rows.append(f"| {m['name'].replace('_', ' ')} | {_estimate_text(m['name'], m.get('identified'))}"
                              f" ({m.get('identified_by') or 'none'}) | {_estimate_text(m['name'], m.get('truth'))} "
                              f"| {cov_text} | [modes/report.md](modes/report.md) |")
    if modes_rows:
        index += "\n".join([
            "", "## Modes", "",
            f"Each mode excited as a flight-test engineer flies it (doublets, pulses, bank and release, and frequency "
            f"sweeps), at {REPLAY_MODES_ALTITUDE_FT:.0f} ft and {REPLAY_MODES_KCAS:.0f} KCAS with light instrumentation "
            "noise in calm air, identified by modal, equation-error, instrumental-variable, output-error and "
            "frequency-domain "
            "methods; truth is "
            "JSBSim's linearisation at the same trim. Intervals are 95 %.", "",
            "| mode | identified | truth (linearisation) | truth in 95 % CI | report |",
            "| --- | --- | --- | --- | --- |", *modes_rows,
            "", "The intervals are statistical (noise): they do not hold the model-structure error, so a miss of a "
            "few tenths of a per cent in still air is the linear model's departure, not scatter "
            "([modes/report.md](modes/report.md), per method).", ""])
        fq = (modes_d or {}).get("flying_qualities")
        if fq:
            index += "\n".join([
                f"Flying qualities (MIL-F-8785C, Class {fq['mil_class']}, Category {fq['category']}; "
                "[modes/report.md](modes/report.md), \"Flying qualities\"): "
                + "; ".join(f"{r['mode'].replace('_', ' ')} {r['level_text']} (truth "
                            f"{level_text(r.get('truth_level')) if r.get('truth_level') is not None else '—'})"
                            for r in fq["modes"]) + ".", ""])
    atomic_write_text(out / "README.md", index)
    # a part left out this time (--no-modes, --no-manoeuvre, --no-sideslip, --no-linear) leaves no earlier run's
    # report behind
    from .io import OUTPUTS_MANIFEST, record_outputs

    parts = [(out / sub, w) for sub, w in (("static", written), ("manoeuvre", man_written),
                                           ("sideslip", side_written), ("linear", lin_written),
                                           ("modes", modes_written)) if w is not None]
    record_outputs(out, [str(out / "README.md")] + [
        [w, str(d_ / OUTPUTS_MANIFEST)] + ([[p + ".json" for p in w.get("records", {}).values()]]
                                          if isinstance(w, dict) else []) for d_, w in parts], writer="replay")
    if args.json:
        _print_json({"static": d, "manoeuvre": man_d, "sideslip": side_d, "linear": lin_d, "modes": modes_d,
                     "report": str(out / "README.md"), "static_report": written, "manoeuvre_report": man_written,
                     "sideslip_report": side_written, "linear_report": lin_written, "modes_report": modes_written})
    else:
        print(f"h_n = {np_text(fixed)} (book 0.37), h_n' = {np_text(free)} (book 0.44)")
        if man_d:
            print(f"h_m = {np_text(man_d.get('manoeuvre_point_fixed'))}, "
                  f"h_m' = {np_text(man_d.get('manoeuvre_point_free'))}")
        if side_d:
            g = side_d["gradients"]
            parts = [f"{what} {g[k]['gradient']:+.3f} deg/deg ({g[k]['verdict']})"
                     for k, what in (("d_rudder_d_beta", "rudder per sideslip"), ("d_aileron_d_beta", "aileron per sideslip"))
                     if g.get(k)]
            from .static.sideslip import rule_text

            print("sideslips: " + ", ".join(parts) + f"; 14 CFR 25.177(c) {rule_text(side_d['rule'])}")
        if lin_d:
            sp = next((a for a in lin_d.get("approximations") or [] if a["mode"] == "short_period"), None)
            if sp and sp.get("error", {}).get("wn_rel") is not None:
                print(f"linear model: short-period approximation [w, q] {100 * sp['error']['wn_rel']:+.1f} % in ω_n "
                      "(the reduced-order approximations in linear/README.md)")
        if modes_d:
            for m in modes_d["modes"]:
                print(f"{m['name']:>12}: {_estimate_text(m['name'], m.get('identified'))}; truth "
                      f"{_estimate_text(m['name'], m.get('truth'))}")
            fq = modes_d.get("flying_qualities")
            if fq:
                print(_flying_qualities_line(fq))
        print(f"report: {out / 'README.md'}")
    return 0


def _replay_sideslip_text(d: dict) -> str:
    """The replay index's paragraph on the steady-heading sideslips."""
    g, t = d["gradients"], d.get("truth") or {}

    def cell(key, what):
        v = g.get(key)
        if not v:
            return f"{what}: not measured"
        tv = t.get(key)
        inside = tv is not None and v["ci95"][0] <= tv <= v["ci95"][1]
        return (f"{what} {v['gradient']:+.3f} deg/deg (95 % CI {v['ci95'][0]:+.3f} … {v['ci95'][1]:+.3f}; "
                f"{v['verdict']})" + (f" against the linearisation's {tv:+.3f} ({'in' if inside else 'NOT in'} CI)"
                                      if tv is not None else ""))

    from .static.sideslip import rule_text

    verdict = rule_text(d["rule"])
    return (f"Beyond the book: sideslips {d['beta_range_deg'][0]:+.0f} … {d['beta_range_deg'][1]:+.0f} deg at "
            f"{REPLAY_MODES_ALTITUDE_FT:.0f} ft and {REPLAY_MODES_KCAS:.0f} KCAS, power held, light noise and "
            f"turbulence: {cell('d_rudder_d_beta', 'rudder per sideslip')}, "
            f"{cell('d_aileron_d_beta', 'aileron per sideslip')}; 14 CFR 25.177(c) "
            f"{verdict} ([sideslip/README.md](sideslip/README.md), docs/sideslip.md).")


def _replay_linear_text(d: dict) -> str:
    """The replay index's paragraph on the Jetstream's linear model and its approximations."""
    def full_text(m):
        if m.get("wn_rad_s") is not None:
            return f"ω_n {m['wn_rad_s']:.4g} rad/s, ζ {m['zeta']:.3f}"
        lam = m["eigenvalue_re_im_1_s"][0]
        return f"λ {lam:+.4g} 1/s" + (f" (T {m['time_constant_s']:.3g} s)" if lam < 0 and m.get("time_constant_s")
                                      else "")

    rows = []
    for m in d["modes"]:
        if m["name"] in ("heading", "other"):
            continue
        from .linear.reduced import approximation_texts

        errs = [(a["label"], approximation_texts(a)[2]) for a in d.get("approximations") or [] if a["mode"] == m["name"]]
        aps = [f"{label}: {err}" for label, err in errs if err]
        full = full_text(m)
        four = next((a["full"] for a in d.get("approximations") or [] if a["mode"] == m["name"] and a.get("full")),
                    None)
        if four and "with height" in str(m.get("model", "")):
            full = f"{full_text(four)} (with height: {full})"
        rows.append(f"| {m['name'].replace('_', ' ')} | {full} | {'; '.join(aps) or '—'} |")
    return "\n".join([
        f"JSBSim's linearisation of the Jetstream at {REPLAY_MODES_ALTITUDE_FT:.0f} ft and {REPLAY_MODES_KCAS:.0f} "
        "KCAS (the mode tests' truth), in Cook's form, beside each mode's reduced-order approximation (Cook §6.3, §7.3; "
        "docs/reduced-order.md); pole maps, step responses, mode content and Bode plots in "
        "[linear/README.md](linear/README.md).", "",
        "| mode | full model | reduced-order approximations (error) |", "| --- | --- | --- |", *rows])


#: The replay's mode-identification test point (the Jetstream's mid-envelope cruise).
REPLAY_MODES_ALTITUDE_FT = 10000.0
REPLAY_MODES_KCAS = 160.0


def _csv_list(text: str | None, valid, what: str) -> tuple:
    if text is None:
        return tuple(valid)
    items = tuple(x.strip() for x in text.split(",") if x.strip())
    bad = [x for x in items if x not in valid]
    if bad or not items:
        raise FlightLabError(f"unknown {what} {', '.join(bad) or '(none given)'}; choose from {', '.join(valid)} "
                             "(comma-separated)")
    return items


def _estimate_text(mode: str, est: dict | None) -> str:
    if not est:
        return "not identified"

    def ci(key):
        v = est.get(key)
        return "" if not v or v[0] is None or v[1] is None else f" [{v[0]:.4g}, {v[1]:.4g}]"

    if "wn_rad_s" in est and mode not in ("roll", "spiral"):
        return (f"wn = {est['wn_rad_s']:.4g} rad/s{ci('wn_ci95')}, zeta = {est['zeta']:.3f}{ci('zeta_ci95')}")
    if mode == "roll":
        return f"T = {est['time_constant_s']:.4g} s{ci('time_constant_ci95')}"
    return f"lambda = {est['eigenvalue_1_s']:+.4g} 1/s{ci('eigenvalue_ci95')}"


def cmd_modes(args) -> int:
    from .flight.excite import MODES
    from .ident.pipeline import METHODS
    from .modes import ModesPlan, run_modes

    if args.speed_kcas is None:
        raise FlightLabError("flightlab modes needs --speed-kcas (calibrated airspeed of the test point, kt)")
    if args.turbulence is not None:
        raise FlightLabError(f"flightlab modes sets the turbulence with --noise: --noise light (or moderate) flies "
                             f"instrumentation noise and MIL-F-8785C turbulence of that level, --noise calm the noise "
                             f"in still air; drop --turbulence {args.turbulence}")
    if args.out:
        _writable_dir(args.out, "--out")        # before the flights
    plan = ModesPlan(args.aircraft, args.altitude_ft * U.FT_TO_M, args.speed_kcas * U.KT_TO_M_S,
                     modes=_csv_list(args.modes, MODES, "mode(s)"), noise=args.noise, seed=args.seed,
                     methods=_csv_list(args.methods, METHODS, "method(s)"), sweeps=not args.no_sweeps,
                     mass_kg=args.weight_kg, cg_h=args.cg_h, mil_class=args.mil_class,
                     flight_phase=args.flight_phase,
                     **({} if args.sim_rate_hz is None else {"sim_rate_hz": args.sim_rate_hz}))
    say = None if args.json else (lambda msg: print(msg, file=sys.stderr))
    outcome = run_modes(plan, progress=say)
    out = Path(args.out or f"reports/modes-{plan.aircraft}")
    written = _write_modes(outcome, out)
    d = outcome.to_dict()
    if args.json:
        _print_json({**d, "report": written})
        return 0
    for m in d["modes"]:
        truth = m.get("truth") or {}
        line = f"{m['name']:>12}: {_estimate_text(m['name'], m.get('identified'))}"
        if m.get("identified_by"):
            line += f" ({m['identified_by']})"
        if truth:
            line += f"; truth {_estimate_text(m['name'], truth)}"
        print(line)
        if m.get("truth_mismatch_expected"):
            print(f"{'':>14}note: {m['truth_mismatch_expected']}")
        if not m.get("identified"):
            for meth, why in (m.get("failures") or {}).items():
                print(f"{'':>14}{meth}: {why}")
    fq = d.get("flying_qualities")
    if fq:
        print(_flying_qualities_line(fq))
    print(f"report: {written.get('markdown', out)}")
    return 0


def _write_modes(outcome, out: Path) -> dict:
    from .report.modes import write_modes_report

    return {k: (str(v) if isinstance(v, Path) else v) for k, v in write_modes_report(outcome, out).items()}


#: What the numbers of ``flightlab identify --json`` are: units by key (the key's suffix says it
#: too) and the uncertainty fields, for a reader who has only the JSON.
IDENTIFY_CONVENTIONS = {
    "units": {"wn_rad_s": "rad/s", "wd_rad_s": "rad/s", "zeta": "1 (damping ratio)",
              "time_constant_s": "s", "eigenvalue_1_s": "1/s (positive: divergent)", "duration_s": "s",
              "sample_rate_hz": "Hz"},
    "ci95": "central 95 % confidence interval [low, high] of the quantity it is named after",
    "se": "standard error of the quantity (wn_se, zeta_se, time_constant_se, eigenvalue_se), its unit",
    "identified": "the reported estimate: the first method of the mode's preference that worked "
                  "(still air, or turbulence when the record says so or --turbulent)",
    "uncertainty_budget": {
        "eigenvalue_re_im_1_s": "the identified root [re, im], 1/s",
        "condition": "the root's condition number (1: insensitive; large: the first-order budget is rough)",
        "linearised_se": "first-order standard error of the quantity from the parameters' covariance, its unit",
        "correlation_factor": "sqrt(sum of alone^2) / linearised_se: well above 1 when correlated errors cancel",
        "terms": {"derivative": "Cook's concise derivative (x_u, m_q ...)", "value": "its estimate, SI",
                  "se": "its standard error, SI", "sensitivity": "d quantity / d derivative",
                  "explained": "fraction of the quantity's variance that knowing the derivative exactly would "
                               "remove (ranked by it; correlated derivatives' fractions overlap)",
                  "alone": "|sensitivity| x se: the quantity's se were this the only uncertain derivative",
                  "share": "additive share of the variance (sums to 1; correlated terms cancel)"}},
}


def _same_kind(e: FlightLabError, message: str) -> FlightLabError:
    """A new error of ``e``'s type saying ``message``, with every attribute ``e`` carries (a
    MissingChannelsError's channels, a TrimError's condition and residuals, the methods' failures);
    a FlightLabError when the type cannot be made from a message."""
    try:
        new = type(e)(message, missing=e.missing) if isinstance(e, MissingChannelsError) else type(e)(message)
    except TypeError:
        new = FlightLabError(message)
    for k, v in vars(e).items():
        setattr(new, k, v)
    return new


def _writable_dir(value: str, flag: str) -> Path:
    """``value`` as an output directory: one clear error, before any work, when it is a file or
    cannot be made or written. A missing directory is not made here (the writers make it when they
    write): a run refused later, or a trim that fails, leaves no empty directory behind (review)."""
    d = Path(value)
    if d.exists() and not d.is_dir():
        raise FlightLabError(f"{flag} {d} is a file, not a directory: give a directory for the results")
    probe = d
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise FlightLabError(f"{flag} {d} cannot be made: {probe} is a file. Give a directory you can write to")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise FlightLabError(f"{flag} {d} " + ("is not writable" if probe == d else f"cannot be made in {probe}")
                             + ": give a directory you can write to")
    return d


def _identify_figures(identified, record, path: Path, out_dir: Path, fq: dict | None = None) -> list[str]:
    """``flightlab identify --out``: per identified mode its time history with the fits overlaid
    (``<mode>_time_history.png``), and the pole map of every method's roots (``pole_map.png``);
    the file names written (listed in identify.json). A figure that cannot be drawn is said on
    stderr, and the rest, and identify.json, are still written."""
    from types import SimpleNamespace

    from .modes.campaign import MODE_SURFACES, ModeTest
    from .report.modes import flying_qualities_panels, plot_flying_qualities, plot_pole_map, plot_time_history

    def drawn(mode):        # the mode's axis's controls the record holds, drawn as its inputs
        return {"description": f"record {path.name}",
                "inputs": [{"channel": c} for c in MODE_SURFACES.get(mode, ()) if f"{c}_rad" in record]}

    tests = [ModeTest(mode, drawn(mode), record, mi) for mode, mi in identified]
    written = []
    jobs = [(f"{mt.mode}_time_history.png",
             lambda mt=mt: plot_time_history(mt, out_dir / f"{mt.mode}_time_history.png")) for mt in tests]
    if tests:
        jobs.append(("pole_map.png", lambda: plot_pole_map(
            SimpleNamespace(tests=tests), out_dir / "pole_map.png",
            title=f"Roots identified from {path.name} (Im λ ≥ 0), 95 % intervals")))
    if flying_qualities_panels(fq):
        jobs.append(("flying_qualities.png", lambda: plot_flying_qualities(fq, out_dir / "flying_qualities.png")))
    for name, draw in jobs:
        try:
            draw()
            written.append(name)
        except (ValueError, OSError, FlightLabError) as e:
            print(f"flightlab identify: {name} not drawn: {e}", file=sys.stderr)
    return written


def _identify_models(identified, out_dir: Path) -> dict:
    """``flightlab identify --out``: each mode's identified model (the reported method's, where it is a
    model: equation or output error, instrumental variables) as a linear-model file,
    ``<mode>_model.toml``, for ``flightlab linear`` (its modes, reduced-order approximations and
    responses); ``{mode: file name}``."""
    from .ident.pipeline import primary_method
    from .linear.modelfile import write_model_file

    out = {}
    for mode, mi in identified:
        method = primary_method(mi.estimates, mode=mode, turbulent=mi.turbulent)
        model = getattr(mi.results.get(method), "model", None)
        if model is None:
            continue
        if "g" not in model.flight_condition and model.length_unit == "m":
            from dataclasses import replace

            model = replace(model, flight_condition={**model.flight_condition, "g": U.G0_M_S2})
        name = f"{mode}_model.toml"
        try:
            write_model_file(model, out_dir / name)
            out[mode] = name
        except (OSError, FlightLabError) as e:
            print(f"flightlab identify: {name} not written: {e}", file=sys.stderr)
    return out


#: The sample intervals [s] `flightlab identify` takes a record at: a data system's 10 kHz to 0.5 Hz
#: (a time column in the wrong unit reads a 60 Hz log at 0.06 Hz or 60 kHz).
IDENTIFY_SAMPLE_INTERVAL_S = (1e-4, 2.0)


#: Fewer samples than this are no record of a mode (the modal method's own minimum is 20 in its segment).
IDENTIFY_MIN_SAMPLES = 20


def cmd_identify(args) -> int:
    from .flight.excite import MODES
    from .ident.equation_error import operating_point_value_ok
    from .ident.budget import MODE_QUANTITIES, budget_text
    from .ident.pipeline import METHODS, identify_mode
    from .records import FlightRecord, read_foreign

    modes = _csv_list(args.mode, MODES, "mode(s)")
    methods = _csv_list(args.methods, METHODS, "method(s)")
    if args.flight_phase and not args.mil_class:
        raise FlightLabError(f"--flight-phase {args.flight_phase} asks for the flying-qualities levels, which need the "
                             "aircraft's MIL-F-8785C class: add --mil-class (I, II-L, II-C, III or IV)")
    path = Path(args.record)
    if not path.exists():
        raise FlightLabError(f"record {path} does not exist")
    out_dir = _writable_dir(args.out, "--out") if args.out else None
    if args.column_map:
        record = read_foreign(path, args.column_map)
    else:
        try:
            record = FlightRecord.load(path)
        except NotATableError:
            raise
        except RecordError as e:
            if getattr(e, "sidecar", False):     # the lab's own sidecar is broken: a column map is not the way
                raise
            raise RecordError(f"{e}. On the command line: give --column-map MAP.toml for a table with other "
                              "column names or units") from e
    if len(record) < IDENTIFY_MIN_SAMPLES:
        raise RecordError(f"{path.name} holds {len(record)} sample(s): a mode's record holds hundreds (seconds to "
                          "minutes of flight at 10-100 Hz); is it the whole file?")
    dt_s = 1.0 / record.sample_rate_hz if record.sample_rate_hz > 0 else math.inf
    if not IDENTIFY_SAMPLE_INTERVAL_S[0] <= dt_s <= IDENTIFY_SAMPLE_INTERVAL_S[1]:
        raise RecordError(f"{path.name} is sampled every {dt_s:.3g} s ({record.sample_rate_hz:.3g} Hz), outside the "
                          f"{IDENTIFY_SAMPLE_INTERVAL_S[0]:g}-{IDENTIFY_SAMPLE_INTERVAL_S[1]:g} s a flight-test record "
                          "is sampled at: is the time's unit right (a time in ms read as s, or s as ms)? Check the "
                          "column map's [time] unit")
    if args.surface_sampling is not None:
        record = type(record)(record.to_frame(), {**record.meta, "surface_sampling": args.surface_sampling.replace("-", "_")})
    filled = {}
    if args.fill_gaps_s is not None:
        if not (math.isfinite(args.fill_gaps_s) and args.fill_gaps_s > 0):
            raise FlightLabError(f"--fill-gaps-s must be a positive time [s], got {args.fill_gaps_s!r}")
        record, filled = record.fill_gaps(args.fill_gaps_s)
    top_notes = []
    if args.resample_hz is not None:
        if not (math.isfinite(args.resample_hz) and args.resample_hz > 0):
            raise FlightLabError(f"--resample-hz must be a positive rate [Hz], got {args.resample_hz!r}")
        native = record.sample_rate_hz
        if math.isfinite(native) and args.resample_hz > 1.05 * native:
            top_notes.append(f"--resample-hz {args.resample_hz:g} is above the record's own {native:.4g} Hz: the "
                             "interpolated samples make its noise look smaller than it is (a control's noise then "
                             "reads as movement, and the input-noise terms of the covariance read low). Resample at "
                             "the record's own rate to remove jitter")
        record = record.resample(args.resample_hz)
    from .ident.pipeline import check_segment
    try:
        check_segment(record, args.start_s, args.end_s)
    except RecordError as e:
        raise RecordError(str(e).replace("start_s", "--start-s").replace("end_s", "--end-s")) from None
    op = {}
    for key, val, scale, what in (("V_tas_m_s", args.trim_tas_kt, U.KT_TO_M_S, "--trim-tas-kt"),
                                  ("alpha_rad", args.trim_alpha_deg, math.pi / 180, "--trim-alpha-deg"),
                                  ("theta_rad", args.trim_theta_deg, math.pi / 180, "--trim-theta-deg")):
        if val is not None:
            if not operating_point_value_ok(key, val * scale):
                raise FlightLabError(f"{what} {val!r} is not a test-point trim: give "
                                     + ("a positive true airspeed [kt]" if key == "V_tas_m_s" else
                                        "an angle within ±90° [deg]"))
            op[key] = val * scale
    if args.trim_rates_zero:
        op.update(p_rad_s=0.0, q_rad_s=0.0, r_rad_s=0.0)
    results, identified = [], []
    for mode in modes:
        try:
            mi = identify_mode(record, mode, methods=methods, start_s=args.start_s, end_s=args.end_s,
                               turbulent=args.turbulent, operating_point=op or None,
                               input_delays=args.input_delays, check_compatibility=args.compatibility_check)
            results.append(mi.to_dict())
            identified.append((mode, mi))
        except FlightLabError as e:
            failures = getattr(e, "failures", None) or {"all": str(e)}
            if len(modes) == 1:
                why = "; ".join(f"{m}: {w}" for m, w in failures.items()) if len(failures) > 1 else str(e)
                raise _same_kind(e, f"cannot identify the {mode} from {path.name}: {why}") from e
            results.append({"name": mode, "identified": None, "failures": failures})
    d = {"record": str(path), "duration_s": round(record.duration_s, 9), "sample_rate_hz": round(record.sample_rate_hz, 9),
         "modes": results, "conventions": IDENTIFY_CONVENTIONS}
    if args.fill_gaps_s is not None:
        d["gaps_filled"] = {"max_gap_s": args.fill_gaps_s, "samples": filled}
    if top_notes:
        d["notes"] = top_notes
    if args.mil_class:
        from .ident.pipeline import primary_method
        from .modes.campaign import identified_n_alpha
        from .modes.flying_qualities import assess_modes

        sp = next((mi for m, mi in identified if m == "short_period"), None)
        na = (identified_n_alpha(sp, primary_method(sp.estimates, mode="short_period", turbulent=sp.turbulent))
              if sp is not None else None)
        d["flying_qualities"] = assess_modes(results, mil_class=args.mil_class, category=args.flight_phase or "B",
                                             n_alpha=na)
        if na is not None and sp.turbulent:
            from .modes.campaign import N_ALPHA_SPEED_NOTE, N_ALPHA_TURBULENCE_NOTE

            for row in d["flying_qualities"]["modes"]:
                if row["mode"] == "short_period":
                    row["notes"].append(N_ALPHA_TURBULENCE_NOTE)
                    if na.get("speed_reference", "").startswith("the record's mean"):
                        row["notes"].append(N_ALPHA_SPEED_NOTE.format(U=na["U_e_m_s"]))
    if args.out:
        from .io import atomic_write_text

        d["figures"] = _identify_figures(identified, record, path, out_dir, d.get("flying_qualities"))
        d["models"] = _identify_models(identified, out_dir)
        try:
            atomic_write_text(out_dir / "identify.json", json.dumps(d, indent=2, default=_json_default))
            from .io import record_outputs

            record_outputs(out_dir, [str(out_dir / "identify.json")] + [str(out_dir / n) for n in d["figures"]]
                           + [str(out_dir / n) for n in d["models"].values()], writer="identify")
        except OSError as e:
            raise FlightLabError(f"could not write {out_dir / 'identify.json'}: {e.strerror or e}. Give --out a "
                                 "directory you can write to") from None
    # several modes asked, some not identified: the others are printed, and a script can tell
    status = 4 if any(m.get("identified") is None for m in results) else 0
    if args.json:
        _print_json(d)
        return status
    for m in results:
        print(f"{m['name']:>12}: {_estimate_text(m['name'], m.get('identified'))}"
              + (f" ({m['identified']['method']})" if m.get("identified") else ""))
        for meth, est in (m.get("methods") or {}).items():
            print(f"{'':>14}{meth}: {_estimate_text(m['name'], est)}")
            bud = est.get("uncertainty_budget") if isinstance(est, dict) else None
            for q in MODE_QUANTITIES.get(m["name"], ()):
                if bud and (bud.get(q) or {}).get("terms"):
                    print(f"{'':>16}{q} uncertainty from: {budget_text(bud, q)}")
        for meth, why in (m.get("failures") or {}).items():
            print(f"{'':>14}{meth} gave nothing: {why}")
        for note in m.get("notes") or ():
            print(f"{'':>14}note: {note}")
    for note in top_notes:
        print(f"note: {note}")
    fq = d.get("flying_qualities")
    if fq:
        print(_flying_qualities_line(fq))
    if filled:
        print("gaps bridged by linear interpolation (--fill-gaps-s): "
              + ", ".join(f"{c} {n} sample{'s' if n != 1 else ''}" for c, n in filled.items()))
    if results:
        print("(intervals: 95 % confidence"
              + ("; \"uncertainty from\": the share of the quantity's variance that knowing each derivative exactly "
                 "would remove, so correlated derivatives' shares overlap" if any(
                     (est.get("uncertainty_budget") if isinstance(est, dict) else None)
                     for m in results for est in (m.get("methods") or {}).values()) else "") + ")")
    return status


# --------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="flightlab", description="A JSBSim-backed flight-test laboratory.")
    p.add_argument("--version", action="version", version=f"flightlab {__version__}")
    p.add_argument("--verbose", action="store_true", help="show JSBSim's own console messages")
    sub = p.add_subparsers(dest="command", required=True)

    a = sub.add_parser("aircraft", help="list the lab's and JSBSim's aircraft (flags the ones known not to trim)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=cmd_aircraft)

    t = sub.add_parser("trim", help="trim an aircraft at a flight condition")
    _add_condition_args(t)
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=cmd_trim)

    f = sub.add_parser("fly", help="trim, fly input signals and write the record, its sidecar and a PNG")
    _add_condition_args(f)
    f.add_argument("--input", action="append", metavar="SPEC",
                   help="kind:channel:key=value,... e.g. doublet:elevator:amplitude_deg=2,width_s=1 (repeatable)")
    f.add_argument("--duration-s", type=float, default=30.0, help="record length [s]")
    f.add_argument("--rate-hz", type=float, help="recording rate [Hz] (a divisor of the 120 Hz simulation rate)")
    f.add_argument("--hold", help="comma-separated holds: wings-level, speed")
    f.add_argument("--noise", choices=("none", "light", "moderate"), default="none", help="measurement noise")
    f.add_argument("--turbulence", choices=("none", "light", "moderate", "severe"), default="none")
    f.add_argument("--seed", type=_seed, default=0)
    f.add_argument("--format", choices=("csv", "parquet"), default="csv")
    f.add_argument("--name", help="file stem (default AIRCRAFT-record)")
    f.add_argument("--out", required=True, help="output directory")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=cmd_fly)

    st = sub.add_parser("static", help="static-stability flight test: fly (or read) trim points, neutral points, report")
    st.add_argument("--plan", help="campaign plan TOML (see docs/static-data-format.md)")
    st.add_argument("--aircraft")
    st.add_argument("--altitude-ft", type=float)
    st.add_argument("--cg-h", type=float, nargs="+", help="cg positions, fractions of the mean chord")
    st.add_argument("--speeds-kcas", help="START:STOP:STEP (inclusive) or a comma list [kt CAS]")
    st.add_argument("--reference-kcas", type=float,
                    help="trim speed that sets tab and power (default: middle speed); with --data, the speed the "
                         "table's points were trimmed at (14 CFR 25.173 measures from it; default the curve's zero)")
    st.add_argument("--weight-kg", type=float)
    st.add_argument("--controls", choices=("fixed", "free", "both"), default="both")
    st.add_argument("--power", choices=("level", "glide"), default="level",
                    help="throttle held at level-flight power for the reference speed (the book's test), or idle")
    st.add_argument("--power-effects", choices=("on", "off"), help="lab aircraft: thrust-line and slipstream effects")
    st.add_argument("--noise", nargs="?", const="light", default="none", choices=("none", "light", "moderate"),
                    help="measurement noise: --noise alone is light (as `fly --noise light`)")
    st.add_argument("--turbulence", choices=("none", "light", "moderate"), default="none")
    st.add_argument("--friction-n", type=float, default=0.0,
                    help="lab aircraft: control-circuit friction band [N]; with --data, the band of the aircraft "
                         "that flew the table, for 14 CFR 25.173(b)'s free return")
    st.add_argument("--flight-phase", choices=tuple(_FLIGHT_PHASE), default="cruise",
                    help="14 CFR 25.173(b)'s free-return allowance (7.5 %% of the trim speed in cruise, the default; "
                         "10 %% otherwise) and 25.175's speed range the speeds flown are checked against: cruise "
                         "(b) ±max(15 %%, 50 kt) plus the free return; climb (a) 85-115 %%; approach (c) V_SW to "
                         "1.7 V_SR1; landing (d) V_SW to 1.7 V_SR0; climb-approach-landing: the allowance, no range")
    st.add_argument("--vsr-kcas", type=float, help="14 CFR 25.175: the reference stall speed V_SR1 (landing: V_SR0) "
                    "[kt, the table's speed axis]; the cruise range stops at 1.3 V_SR1")
    st.add_argument("--vsw-kcas", type=float, help="14 CFR 25.175(c)/(d): the stall-warning speed V_SW [kt]")
    st.add_argument("--vmax-kcas", type=float, help="14 CFR 25.175(b): the top of the cruise range (V_FC/M_FC, or "
                    "V_LE with the gear down) [kt]")
    st.add_argument("--seed", type=_seed, default=0)
    st.add_argument("--tab-variant", action="store_true", help="also re-trim the tab to zero force at each speed")
    st.add_argument("--compare-glide", action="store_true", help="also fly the plan at idle and compare")
    st.add_argument("--data", help="reduce a table of measured points instead (CSV)")
    st.add_argument("--aircraft-geometry", help="with --data: geometry TOML")
    st.add_argument("--column-map", help="with --data: column map TOML (foreign names and units)")
    st.add_argument("--loading", help="with --data: loading sheet TOML (cg and weight from fuel used; [loading.series.NAME] tables for one per cg series)")
    st.add_argument("--out", help="report directory (default reports/static-<aircraft>)")
    st.add_argument("--json", action="store_true")
    st.set_defaults(func=cmd_static, _defaults={a.dest: a.default for a in st._actions})

    mn = sub.add_parser("manoeuvre", help="manoeuvre-point flight test: elevator angle and stick force per g in "
                                          "steady pull-ups or turns at several cg, h_m and h_m' with 95%% intervals, report")
    mn.add_argument("--aircraft")
    mn.add_argument("--altitude-ft", type=float)
    mn.add_argument("--speed-kcas", type=float, help="test speed [kt CAS], the same for every pull-up")
    mn.add_argument("--cg-h", type=float, nargs="+", help="cg positions, fractions of the mean chord")
    mn.add_argument("--load-factors", default="1:2:0.25", help="START:STOP:STEP (inclusive) or a comma list [g] "
                                                                "(default 1:2:0.25)")
    mn.add_argument("--manoeuvre", choices=("pullup", "turn", "windup", "both"), default="pullup",
                    help="steady pull-ups through the horizontal (default), level steady turns (each n flown right "
                         "and left), wind-up turns (one continuous turn each way per cg, n wound up at constant speed, "
                         "throttle fixed, read in windows), or both pull-ups and turns, which also gives the neutral "
                         "points and the damping term; with --data: what the table's points are")
    mn.add_argument("--average-s", type=float,
                    help="each point is flown this long from its trim and averaged [s] (default 2 for pull-ups, "
                         "4 for turns; a wind-up turn's windows, default 2)")
    mn.add_argument("--windup-rate-g-s", type=float, default=None,
                    help="wind-up turns: how fast n is wound up [g/s] (default 0.025: 1 to 2 g in 40 s)")
    mn.add_argument("--weight-kg", type=float)
    mn.add_argument("--controls", choices=("fixed", "free", "both"), default="both")
    mn.add_argument("--controller", choices=("wheel", "centerstick"),
                    help="the cockpit controller by which the stick force per g is rated against MIL-F-8785C Table V "
                         "(default: the aircraft's lab.toml; the lab Jetstream: wheel)")
    mn.add_argument("--limit-load-factor", type=float, dest="limit_load_factor_g", metavar="N_L",
                    help="the limit load factor n_L [g] of that rating (default: the aircraft's lab.toml; the lab "
                         "Jetstream: 3.05, FAR 23.337 at its maximum take-off mass)")
    mn.add_argument("--power-effects", choices=("on", "off"), help="lab aircraft: thrust-line and slipstream effects")
    mn.add_argument("--noise", nargs="?", const="light", default="none", choices=("none", "light", "moderate"),
                    help="measurement noise: --noise alone is light (as `fly --noise light`)")
    mn.add_argument("--turbulence", choices=("none", "light", "moderate"), default="none")
    mn.add_argument("--seed", type=_seed, default=0)
    mn.add_argument("--data", help="reduce a table of measured pull-up points instead (CSV, docs/static-data-format.md)")
    mn.add_argument("--turn-data", help="with --manoeuvre both --data PULLUPS.csv: the turns' table (same format)")
    mn.add_argument("--aircraft-geometry", help="with --data: geometry TOML")
    mn.add_argument("--column-map", help="with --data: column map TOML (foreign names and units)")
    mn.add_argument("--loading", help="with --data: loading sheet TOML")
    mn.add_argument("--out", help="report directory (default reports/manoeuvre-<aircraft>)")
    mn.add_argument("--json", action="store_true")
    mn.set_defaults(func=cmd_manoeuvre, _defaults={a.dest: a.default for a in mn._actions})

    ss = sub.add_parser("sideslip", help="steady-heading sideslips: rudder, aileron and bank against sideslip, "
                                         "directional stability and dihedral effect, 14 CFR 25.177(c)")
    ss.add_argument("--aircraft")
    ss.add_argument("--altitude-ft", type=float)
    ss.add_argument("--speed-kcas", type=float, help="test speed [kt CAS]")
    ss.add_argument("--sideslips-deg", default=None,
                    help="START:STOP:STEP (inclusive) or a comma list [deg], both sides of zero (default: nine "
                         "out to the larger of the sideslip AMC 25.177(c) calls appropriate, arcsin(30 kt / V) at "
                         "most 15 deg, and that of half the rudder's travel, as the linearisation predicts it)")
    ss.add_argument("--cg-h", type=float, help="cg position, fraction of the mean chord (default: as loaded)")
    ss.add_argument("--weight-kg", type=float)
    ss.add_argument("--noise", nargs="?", const="light", default="none", choices=("none", "light", "moderate"),
                    help="measurement noise: --noise alone is light (as `fly --noise light`)")
    ss.add_argument("--turbulence", choices=("none", "light", "moderate"), default="none")
    ss.add_argument("--seed", type=_seed, default=None, help="noise and turbulence seed (default 0)")
    ss.add_argument("--data", help="reduce a table of measured sideslip points instead (CSV: beta_rad, rudder_rad, "
                                   "aileron_rad, phi_rad, V_cas_m_s; Cook's signs)")
    ss.add_argument("--column-map", help="with --data: column map TOML (foreign names and units)")
    ss.add_argument("--rudder-travel-deg", type=float,
                    help="with --data: the rudder's travel from the trim each way [deg], for 14 CFR 25.177(c)'s "
                         "half-rudder sideslips")
    ss.add_argument("--out", help="report directory (default reports/sideslip-<aircraft>)")
    ss.add_argument("--json", action="store_true")
    ss.set_defaults(func=cmd_sideslip)

    rp = sub.add_parser("replay", help="the book's Jetstream static exercises, replayed, then the Jetstream's "
                                       "manoeuvre points and mode tests; writes reports/replay/")
    rp.add_argument("--out", default="reports/replay")
    rp.add_argument("--seed", type=_seed, default=0)
    rp.add_argument("--no-modes", action="store_true", help="only the static exercises (skip the mode tests)")
    rp.add_argument("--no-manoeuvre", action="store_true", help="skip the manoeuvre-point pull-ups")
    rp.add_argument("--no-sideslip", action="store_true", help="skip the steady-heading sideslips")
    rp.add_argument("--no-linear", action="store_true", help="skip the linear-model report")
    rp.add_argument("--json", action="store_true")
    rp.set_defaults(func=cmd_replay)

    li = sub.add_parser("linear", help="modes and factored transfer functions of a linear model file or a "
                                       "trimmed aircraft (JSBSim linearisation)")
    li.add_argument("model", nargs="?", help="linear-model TOML file (docs/linear-model-format.md)")
    _add_condition_args(li, aircraft_required=False)
    li.add_argument("--model-kind", choices=("continuous", "as-flown"), default="continuous",
                    help="for --aircraft: JSBSim's FGLinearization in continuous time, Cook's form (default), or the "
                         "lab's as-flown step-map fit, the truth of identification from flown records (its transfer "
                         "functions carry far zeros near 2/dt)")
    li.add_argument("--matrices", action="store_true",
                    help="also print each model's A and B (SI for an aircraft; a model file's in its own units)")
    li.add_argument("--out", help="also write a report there: README.md, results.json, pole maps with the "
                                  "reduced-order approximations, elevator/aileron/rudder step responses, mode "
                                  "content phasors, Bode plots")
    li.add_argument("--json", action="store_true", help="print one JSON object (the models' A and B included)")
    li.set_defaults(func=cmd_linear)

    bk = sub.add_parser("book", help="reproduce the book's worked examples and write the comparison report")
    bk.add_argument("--out", default="reports/book", help="output directory (default reports/book)")
    bk.add_argument("--json", action="store_true")
    bk.set_defaults(func=cmd_book)

    mo = sub.add_parser("modes", help="mode-identification flight test: fly each mode's excitation, identify it "
                                      "by modal, equation-error, output-error and frequency methods, compare with truth")
    mo.add_argument("--aircraft", required=True)
    mo.add_argument("--altitude-ft", type=float, required=True, help="pressure altitude [ft]")
    mo.add_argument("--speed-kcas", type=float, required=True, help="calibrated airspeed [kt]")
    mo.add_argument("--modes", help="comma list (default short_period,phugoid,dutch_roll,roll,spiral)")
    mo.add_argument("--methods", help="comma list (default modal,equation_error,instrumental_variable,output_error,frequency)")
    mo.add_argument("--noise", choices=("none", "calm", "light", "moderate"), default="none",
                    help="none; calm (light instrumentation noise, still air); light or moderate (instrumentation "
                         "noise and MIL-F-8785C turbulence of that level). Default none")
    # the other flight tests take --turbulence beside --noise; here one level sets both: said, not "unrecognized"
    mo.add_argument("--turbulence", default=None, help=argparse.SUPPRESS)
    mo.add_argument("--seed", type=_seed, default=0)
    mo.add_argument("--no-sweeps", action="store_true", help="skip the frequency sweeps (and the frequency method)")
    mo.add_argument("--weight-kg", type=float, help="total mass [kg]")
    mo.add_argument("--cg-h", type=float, help="cg position as a fraction of the mean chord")
    mo.add_argument("--sim-rate-hz", type=float, default=None,
                    help="JSBSim steps per second for the flights and the truth (default 480, "
                         "lab.modes.campaign.MODE_SIM_RATE_HZ: JSBSim's 120 Hz Euler integration shifts the "
                         "short-period damping by 0.01)")
    mo.add_argument("--mil-class", choices=("I", "II-L", "II-C", "III", "IV"), default=None,
                    help="MIL-F-8785C class for the flying-qualities levels (default from the mass: under 2000 kg "
                         "I, under 15 000 kg II-L, else III)")
    mo.add_argument("--flight-phase", choices=("A", "B", "C"), default="B",
                    help="MIL-F-8785C flight-phase category: A rapid manoeuvring or precise tracking, B climb, "
                         "cruise and descent (default), C take-off, approach and landing")
    mo.add_argument("--out", help="report directory (default reports/modes-<aircraft>)")
    mo.add_argument("--json", action="store_true", help="print one JSON object")
    mo.set_defaults(func=cmd_modes)

    idn = sub.add_parser("identify", help="identify a mode from a flight record you bring (CSV/Parquet)")
    idn.add_argument("record", help="record file: the lab's CSV/Parquet, or any table with --column-map")
    idn.add_argument("--mode", required=True, help="mode(s), comma list: short_period, phugoid, dutch_roll, roll, spiral")
    idn.add_argument("--methods", help="comma list (default all that apply)")
    idn.add_argument("--column-map", help="column map TOML: which foreign column is which channel, in what unit")
    idn.add_argument("--start-s", type=_record_time, help="start of the segment to use [s], or hh:mm:ss[.fff] on a record "
                     "whose time is a clock (before the input: every method uses the segment; after it: the free "
                     "response, for the modal method)")
    idn.add_argument("--end-s", type=_record_time, help="end of the segment [s], or hh:mm:ss[.fff]")
    idn.add_argument("--mil-class", choices=("I", "II-L", "II-C", "III", "IV"), default=None,
                     help="assess the identified modes' MIL-F-8785C flying-qualities levels for this class")
    idn.add_argument("--flight-phase", choices=("A", "B", "C"), default=None,
                     help="MIL-F-8785C flight-phase category with --mil-class (default B: climb, cruise, descent)")
    idn.add_argument("--fill-gaps-s", type=float, metavar="S",
                     help="bridge missing (NaN) samples by linear interpolation where the gap is at most S seconds")
    idn.add_argument("--no-compatibility-check", dest="compatibility_check", action="store_false",
                     help="skip the data-compatibility check (signs and units against the kinematics) before the "
                          "derivative methods")
    idn.add_argument("--resample-hz", type=float, help="resample the record to this rate first [Hz] (linear "
                     "interpolation): for a record whose sample interval varies (a logger's jitter)")
    idn.add_argument("--turbulent", action=argparse.BooleanOptionalAction, default=None,
                     help="the record was flown in turbulence: report instrumental variables first (the air-data "
                          "equation error for the phugoid, the modal fit for the spiral; default: what the record's "
                          "sidecar says)")
    idn.add_argument("--surface-sampling", choices=("interval-mean", "point"), default=None,
                     help="what the record's surface positions are: point samples (a data system's; read linear "
                          "between samples) or interval means (the lab's own records; held over the interval). "
                          "Default: the record's sidecar, else point")
    idn.add_argument("--input-delays", action=argparse.BooleanOptionalAction, default=None,
                     help="estimate the controls' delays against the sensors in instrumental variables, and align "
                          "the channels when a delay is past 0.05 of a sample (for a record whose channels are skewed; "
                          "default: the roll's aileron in turbulence)")
    for flag, what in (("--trim-tas-kt", "true airspeed [kt]"), ("--trim-alpha-deg", "angle of attack [deg]"),
                       ("--trim-theta-deg", "pitch attitude [deg]")):
        idn.add_argument(flag, type=float, help=f"the test point's trimmed {what}, when known better than the "
                         "samples before the input show it (a stabilised trim point; in turbulence a second of "
                         "samples carries the gust): the air-data equation error's reference (default: the record's "
                         "sidecar trim, else the pre-input means)")
    idn.add_argument("--trim-rates-zero", action="store_true",
                     help="the test point was trimmed in steady straight flight: its body rates p, q, r are zero (with "
                          "each gyro's offset read from the attitudes, the rates' references in the air-data equation "
                          "error; default: the record's sidecar trim, else the pre-input means, which in turbulence "
                          "carry that second's gust)")
    idn.add_argument("--out", help="also write identify.json here, with each mode's time history (the fits overlaid) "
                                  "and the pole map as PNGs, and each identified model as <mode>_model.toml "
                                  "(for flightlab linear)")
    idn.add_argument("--json", action="store_true", help="print one JSON object")
    idn.set_defaults(func=cmd_identify)
    # --verbose is the program's flag, taken after the subcommand too: an option of every subcommand
    # (its default suppressed, so the program's stands when it is not given there), parsed in its place,
    # so that "--out --verbose" is a missing value, not a directory called --verbose (review)
    for cmd in sub.choices.values():
        cmd.add_argument("--verbose", action="store_true", default=argparse.SUPPRESS,
                         help="show JSBSim's own console messages")
    return p


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error also one JSON object on stdout when ``--json`` was asked (review:
    a bad ``--altitude-ft abc --json`` printed only the usage, on stderr)."""

    argv: list = []          # the command line being parsed (main sets it)

    def error(self, message):
        if "--json" in _Parser.argv:
            print(json.dumps({"error": {"type": "UsageError", "message": f"{self.prog}: {message}", "exit_code": 2}}))
        super().error(message)


#: Options whose value may start with a minus sign (a range or list of angles).
_NEGATIVE_VALUE_FLAGS = ("--sideslips-deg",)


def main(argv=None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    # a value that starts with a minus sign (--sideslips-deg -8:8:2) is not an option: argparse would
    # take it for one ("expected one argument"), so it is joined to its flag
    joined, i = [], 0
    while i < len(argv):
        if (argv[i] in _NEGATIVE_VALUE_FLAGS and i + 1 < len(argv) and argv[i + 1][:1] == "-"
                and argv[i + 1][1:2] in tuple("0123456789.")):
            joined.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
            continue
        joined.append(argv[i])
        i += 1
    argv = joined
    _Parser.argv = argv
    args = parser.parse_args(argv)
    from .flight import jsbsim_io

    jsbsim_io.set_verbose(args.verbose)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        err = FlightLabError("interrupted (files already written are complete: every write is atomic)")
        print(f"flightlab: {err}", file=sys.stderr)
        _json_error(args, err, 130)
        return 130
    except TrimError as exc:
        print(f"flightlab: trim failed: {exc}", file=sys.stderr)
        _json_error(args, exc, 3)
        return 3
    except FlightLabError as exc:
        print(f"flightlab: error: {exc}", file=sys.stderr)
        _json_error(args, exc, 2)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as exc:        # a file the lab could not read or write: one line, not a traceback
        err = FlightLabError(f"{exc.filename or 'a file'}: {exc.strerror or exc}. Check the path and its permissions")
        print(f"flightlab: error: {err}", file=sys.stderr)
        _json_error(args, err, 2)
        return 2


def _json_error(args, exc: Exception, code: int) -> None:
    """With ``--json`` the error is also one JSON object on stdout, for a script that reads it:
    ``{"error": {"type": ..., "message": ..., "exit_code": ...}}``."""
    if getattr(args, "json", False):
        print(json.dumps({"error": {"type": type(exc).__name__, "message": str(exc), "exit_code": code}}))


if __name__ == "__main__":
    sys.exit(main())
