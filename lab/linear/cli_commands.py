"""Functions behind ``flightlab linear`` and ``flightlab book`` (the CLI prints; these return dicts).

``linear_command`` returns one JSON-able object::

    {"modes": [{"name", "eigenvalue_re_im_1_s": [re, im], "wn_rad_s", "zeta", "wd_rad_s",
                "time_constant_s", ...}],
     "transfer_functions": [{"output", "input", "gain", "zeros_re_im_1_s", "poles_re_im_1_s", "units",
                             "cancelled_re_im_1_s", "text"}],
     "models": [...], "approximations": [{"mode", "label", "formula", "wn_rad_s", "zeta",
                                          "eigenvalue_1_s", "time_constant_s", "full", "error",
                                          "model"}], "source": ...}

with ``gain`` the book's k (leading numerator over leading denominator coefficient) and one
transfer-function entry per output/input pair. :func:`format_linear_text` renders it as the
modes table and factored transfer functions for the terminal.
"""
from __future__ import annotations

import numpy as np

from pathlib import Path

from lab.errors import FlightLabError
from lab.linear.book import reproduce_book
from lab.linear.modelfile import read_model_file
from lab.linear.modes import analyse
from lab.linear.reduced import approximations, format_approximations
from lab.linear.tf import transfer_functions

__all__ = ["linear_command", "book_command", "format_linear_text", "model_summary"]


def model_summary(model) -> dict:
    """Modes and every transfer function of one model, as JSON-able dicts."""
    an = analyse(model)
    modes = []
    for m in an.modes:
        d = m.to_dict()
        d["model"] = model.name
        modes.append(d)
    tfs = []
    for t in transfer_functions(model):
        d = t.to_dict()
        d["model"] = model.name
        tfs.append(d)
    try:
        aps = [dict(a.to_dict(), model=model.name) for a in approximations(model)]
    except FlightLabError:
        aps = []        # states the approximations do not know (e.g. alpha in place of w)
    return dict(modes=modes, transfer_functions=tfs, approximations=aps,
                model=dict(name=model.name, axes=model.axes, frame=model.frame,
                           A=np.asarray(model.A, float).tolist(), B=np.asarray(model.B, float).tolist(),
                           states=list(model.states), state_units=list(model.state_units),
                           inputs=list(model.inputs), input_units=list(model.input_units),
                           outputs=list(model.outputs), source=model.source,
                           characteristic_polynomial=[float(c) for c in
                                                      an.characteristic_polynomial]))


def linear_command(model_path: str | Path | None = None, *, fdm=None, source: str | None = None,
                   model: str = "continuous", out_dir: str | Path | None = None, trim: dict | None = None) -> dict:
    """``flightlab linear MODEL.toml`` or, for a trimmed aircraft, its JSBSim linearisation.

    Parameters
    ----------
    model_path : path, optional
        A linear-model TOML file (see ``docs/linear-model-format.md``).
    fdm : jsbsim.FGFDMExec, optional
        A trimmed FDM (the command line trims with :func:`lab.flight.trim.trim` and passes
        ``Aircraft.fdm``).
    source : str, optional
        For model files: ``dimensional``, ``dimensionless`` or ``concise``.
    model : {"continuous", "as-flown"}
        For an aircraft: JSBSim's FGLinearization (continuous time, Cook's form; the default) or the
        lab's as-flown step-map fit (what a flown record at JSBSim's step identifies).
    out_dir : path, optional
        Write the report there (:func:`lab.report.linear.write_linear_report`: README.md,
        results.json, pole maps, step responses, mode content, Bode plots); the paths written are
        returned under ``"written"``.
    trim : dict, optional
        The trim the aircraft was linearised at (``Trim.to_dict()``), kept under ``"trim"``.

    Returns
    -------
    dict
        ``{"modes": [...], "transfer_functions": [...], "models": [...], "source": str, ...}``.
    """
    if (model_path is None) == (fdm is None):
        raise FlightLabError("give either a model file or a trimmed aircraft, not both and not neither")
    if model_path is not None:
        model, meta = read_model_file(model_path, source=source)
        s = model_summary(model)
        res = dict(modes=s["modes"], transfer_functions=s["transfer_functions"],
                   approximations=s["approximations"], models=[s["model"]],
                   source=f"model file {meta['path']} ({meta['source']})")
        return _with_report(res, [model], out_dir)
    from lab.flight.linearise import linearise

    if model not in ("continuous", "as-flown"):
        raise FlightLabError(f"model must be 'continuous' or 'as-flown', got {model!r}")
    lin = linearise(fdm, as_flown=(model == "as-flown"))
    ms = lin.continuous if model == "continuous" else lin._set("flown")
    out_modes, out_tfs, models, aps = [], [], [], []
    for m in (ms.longitudinal, ms.lateral):
        s = model_summary(m)
        out_modes += s["modes"]
        out_tfs += s["transfer_functions"]
        aps += s["approximations"]
        models.append(s["model"])
    # the phugoid from the model that keeps the height (the density gradient: the 737 at 30 000 ft
    # read ω_n 0.0536 rad/s from [u, w, q, θ] against 0.0629 with h, which is the full model's)
    notes = []
    ph = [x for x in model_summary(ms.longitudinal_with_height)["modes"] if x["name"] == "phugoid"]
    if ph:
        for i, x in enumerate(out_modes):
            if x["name"] == "phugoid":
                ph[0]["model"] = ms.longitudinal_with_height.name
                if x.get("wn_rad_s") and ph[0].get("wn_rad_s"):
                    d = ph[0]["wn_rad_s"] / x["wn_rad_s"] - 1
                    notes.append(f"phugoid from the longitudinal model with height: ω_n {ph[0]['wn_rad_s']:.4g} rad/s "
                                 f"against {x['wn_rad_s']:.4g} without it ({100 * d:+.1f} %), the density "
                                 "gradient's part; the transfer functions' denominators are the four-state model's")
                out_modes[i] = ph[0]
    if model == "continuous":
        source = (f"JSBSim FGLinearization (continuous-time Jacobian, Cook's state-space form) of "
                  f"{fdm.get_model_name()}")
    else:
        source = (f"the lab's as-flown linearisation of {fdm.get_model_name()} (the step map JSBSim flies at "
                  f"dt = {lin.dt_s:.4g} s, made continuous: the truth of identification from flown records; its "
                  f"transfer functions carry far zeros near 2/dt = {2 / lin.dt_s:.0f} rad/s from the step)")
    full = [m.to_dict() for m in ms.full_modes().modes]
    res = dict(modes=out_modes, transfer_functions=out_tfs, approximations=aps, models=models,
               source=source, full_model_modes=full, cross_check=ms.cross_check(),
               control_gains={k: dict(rad_per_cmd=g.gain_rad_per_cmd, jsbsim_input=g.jsbsim_input,
                                      property=g.property, note=g.note)
                              for k, g in lin.gains.items()},
               notes=notes + list(lin.notes))
    if trim is not None:
        res["trim"] = trim
    return _with_report(res, [ms.longitudinal, ms.lateral], out_dir)


def _with_report(res: dict, models, out_dir) -> dict:
    if out_dir is not None:
        from lab.report.linear import write_linear_report

        res["written"] = write_linear_report(res, [m for m in models if m.axes != "coupled"], out_dir)
    return res


def _f(x, fmt="{:.4g}"):
    return "—" if x is None else fmt.format(x)


def format_linear_text(result: dict, *, matrices: bool = False) -> str:
    """The modes table and the factored transfer functions, as plain text for the terminal."""
    lines = [result.get("source", ""), ""]
    lines.append(f"{'mode':<14}{'eigenvalue [1/s]':>24}{'wn [rad/s]':>12}{'zeta':>9}"
                 f"{'wd [rad/s]':>12}{'period [s]':>12}{'T [s]':>10}{'t½/t2 [s]':>11}  model")
    for m in result["modes"]:
        re, im = m["eigenvalue_re_im_1_s"]
        ev = f"{re:.5g}" + (f" ± {im:.5g}j" if im else "")
        th = m.get("time_to_half_s") or m.get("time_to_double_s")
        lines.append(f"{m['name']:<14}{ev:>24}{_f(m['wn_rad_s']):>12}{_f(m['zeta'], '{:.3f}'):>9}"
                     f"{_f(m['wd_rad_s']):>12}{_f(m.get('period_s')):>12}{_f(m['time_constant_s']):>10}{_f(th):>11}  "
                     f"{m.get('model', '')}")
    lines.append("(T: a real root's time constant 1/|λ|; period 2π/ω_d of an oscillatory one; t½ the time to half "
                 "amplitude, t2 to double when unstable)")
    if result.get("approximations"):
        lines += [""] + format_approximations(result["approximations"])
    lines += ["", "Transfer functions (k (s + 1/T)(s^2 + 2 zeta w s + w^2) / Delta(s)):"]
    for t in result["transfer_functions"]:
        lines.append("  " + t["text"])
    if matrices:
        for m in result.get("models", []):
            if "A" not in m:
                continue
            lines += ["", f"{m['name']}: x = [{', '.join(f'{a} [{u}]' for a, u in zip(m['states'], m['state_units']))}], "
                          f"u = [{', '.join(f'{a} [{u}]' for a, u in zip(m['inputs'], m['input_units']))}]", "A ="]
            lines += ["  " + " ".join(f"{v:>12.5g}" for v in row) for row in m["A"]]
            lines += ["B ="] + ["  " + " ".join(f"{v:>12.5g}" for v in row) for row in m["B"]]
    own = [n for n in result.get("notes", []) if n.startswith("phugoid from")]
    if own:
        lines += [""] + [f"Note: {n}" for n in own]
    return "\n".join(lines) + "\n"


def book_command(out_dir: str | Path = "reports/book") -> dict:
    """``flightlab book [--out DIR]``: reproduce every worked example and write the report.

    Returns
    -------
    dict
        ``{"report": path, "figures": [paths], "rows": n, "counts": {...}, "all_matched": bool,
        "worst_rel_diff": float, "worst": str, "discrepancies": [...]}``.
    """
    from lab.report.book import write_book_report

    comp = reproduce_book()
    written = write_book_report(comp, out_dir)
    s = comp.summary()
    s.update(written)
    s["discrepancies"] = [f"{r.example}: {r.quantity}: {r.note}"
                          for r in comp.by_status("discrepancy")]
    s["mismatches"] = [f"{r.example}: {r.quantity}: book {r.book}, lab {r.lab}"
                       for r in comp.by_status("MISMATCH")]
    return s
