"""Linear-model files: TOML in, :class:`~lab.linear.model.LinearModel` out (and back).

The format is documented in ``docs/linear-model-format.md``; the book's worked examples in
``lab/data/book/*.toml`` are instances of it. A file gives a name, the axes, a flight condition
whose keys carry their units (``rho_kg_m3``, ``U_e_ft_s``, ``theta_e_deg`` …), and one or more of
``[dimensional_derivatives]``, ``[dimensionless_derivatives]``, ``[concise]``. Extra tables
(``[expected]``, ``[errata]``) are returned in the metadata untouched.

Like pvlib's readers, :func:`read_model_file` returns ``(model, meta)``.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from lab.errors import LinearModelError, ModelFileError, finite_number
from lab.io import atomic_write_text
from lab.units import DEG_TO_RAD
from lab.linear import augment as _aug
from lab.linear import model as _m

__all__ = ["read_model_file", "model_from_dict", "write_model_file", "parse_flight_condition",
           "SOURCES"]

SOURCES = ("dimensional", "dimensionless", "concise")

# canonical quantity -> accepted keys (value, unit system)
_FC_KEYS: dict[str, dict[str, tuple[str, float]]] = {
    "rho": {"rho_kg_m3": ("m", 1.0), "rho_slug_ft3": ("ft", 1.0)},
    "V0": {"V0_m_s": ("m", 1.0), "V0_ft_s": ("ft", 1.0), "U_e_m_s": ("m", 1.0),
           "U_e_ft_s": ("ft", 1.0), "V_m_s": ("m", 1.0), "V_ft_s": ("ft", 1.0)},
    "mass": {"mass_kg": ("m", 1.0), "mass_slug": ("ft", 1.0)},
    "I_x": {"I_x_kg_m2": ("m", 1.0), "I_x_slug_ft2": ("ft", 1.0)},
    "I_y": {"I_y_kg_m2": ("m", 1.0), "I_y_slug_ft2": ("ft", 1.0)},
    "I_z": {"I_z_kg_m2": ("m", 1.0), "I_z_slug_ft2": ("ft", 1.0)},
    "I_xz": {"I_xz_kg_m2": ("m", 1.0), "I_xz_slug_ft2": ("ft", 1.0)},
    "S": {"S_m2": ("m", 1.0), "S_ft2": ("ft", 1.0)},
    "cbar": {"cbar_m": ("m", 1.0), "cbar_ft": ("ft", 1.0)},
    "b": {"b_m": ("m", 1.0), "b_ft": ("ft", 1.0)},
    "g": {"g_m_s2": ("m", 1.0), "g_ft_s2": ("ft", 1.0)},
    "theta_e": {"theta_e_rad": ("", 1.0), "theta_e_deg": ("", DEG_TO_RAD)},
    "alpha_e": {"alpha_e_rad": ("", 1.0), "alpha_e_deg": ("", DEG_TO_RAD)},
    "gamma_e": {"gamma_e_rad": ("", 1.0), "gamma_e_deg": ("", DEG_TO_RAD)},
}


def parse_flight_condition(fc: dict, *, where: str = "flight_condition") -> tuple[dict, str]:
    """Map unit-suffixed keys to canonical quantities; return ``(values, length_unit)``.

    Angles are returned in radians; lengths, masses and inertias stay in the file's consistent
    unit system (``"m"``: SI, ``"ft"``: ft-slug-s), which must be the same for every key.
    """
    out: dict[str, float] = {}
    systems = set()
    known = {k for keys in _FC_KEYS.values() for k in keys}
    unknown = sorted(set(fc) - known)
    if unknown:
        raise ModelFileError(f"[{where}] has unknown key(s) {unknown}; known keys: {sorted(known)}")
    for q, keys in _FC_KEYS.items():
        given = [k for k in keys if k in fc]
        if len(given) > 1:
            raise ModelFileError(f"[{where}] gives {q} twice: {given}")
        if given:
            k = given[0]
            system, f = keys[k]
            v = fc[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ModelFileError(f"[{where}] {k} = {v!r} is not a number (give it without quotes)")
            if not math.isfinite(float(v)):
                raise ModelFileError(f"[{where}] {k} = {v!r} must be finite")
            out[q] = float(v) * f
            if q in _POSITIVE_FC and not out[q] > 0:
                raise ModelFileError(f"[{where}] {k} = {v!r} must be > 0")
            if k.endswith("_rad") and abs(float(v)) > math.pi / 2:
                raise ModelFileError(f"[{where}] {k} = {v!r} is more than 90 degrees in radians: an angle in degrees "
                                     f"goes under {k[:-4]}_deg")
            if system:
                systems.add(system)
    if len(systems) > 1:
        raise ModelFileError(f"[{where}] mixes SI and ft-slug keys; use one consistent system")
    # theta_e = gamma_e + alpha_e when only two are given
    if "theta_e" not in out:
        out["theta_e"] = out.get("gamma_e", 0.0) + out.get("alpha_e", 0.0)
    out.setdefault("alpha_e", 0.0)
    return out, (systems.pop() if systems else "m")


#: Flight-condition quantities that are positive by their nature.
_POSITIVE_FC = {"V0", "rho", "mass", "I_x", "I_y", "I_z", "S", "cbar", "b", "g"}

#: The top-level keys and tables of a model file (docs/linear-model-format.md); ``expected`` and
#: ``errata`` are the book files' provenance tables.
_TOP_KEYS = {"name", "axes", "frame", "reference", "length_unit", "inputs", "flight_condition",
             "dimensional_derivatives", "dimensionless_derivatives", "concise", "augment", "expected", "errata"}


def _check_document(doc: dict) -> None:
    """Unknown top-level keys or tables, a length unit that is not m or ft, and derivative values
    that are not finite numbers: one error naming the key (review: a misspelt table was silently
    ignored, ``M_q = true`` read as 1.0, ``M_q = "-18135"`` accepted, a NaN reported only as "A
    contains non-finite values")."""
    unknown = sorted(set(doc) - _TOP_KEYS)
    if unknown:
        import difflib

        hints = [f"{u!r} (did you mean {difflib.get_close_matches(u, sorted(_TOP_KEYS), 1)[0]!r}?)"
                 if difflib.get_close_matches(u, sorted(_TOP_KEYS), 1) else repr(u) for u in unknown]
        raise ModelFileError(f"the model file has unknown top-level key(s) or table(s) {', '.join(hints)}; known: "
                             f"{sorted(_TOP_KEYS)} (docs/linear-model-format.md)")
    if "length_unit" in doc and doc["length_unit"] not in ("m", "ft"):
        raise ModelFileError(f"length_unit must be 'm' or 'ft', got {doc['length_unit']!r}")
    for table in ("dimensional_derivatives", "dimensionless_derivatives"):
        d = doc.get(table)
        if d is None:
            continue
        if not isinstance(d, dict):
            raise ModelFileError(f"[{table}] must be a table of derivative = number")
        for k, v in d.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ModelFileError(f"[{table}] {k} = {v!r} is not a number (give it without quotes)")
            if not math.isfinite(float(v)):
                raise ModelFileError(f"[{table}] {k} = {v!r} must be finite")
    c = doc.get("concise")
    if isinstance(c, dict):
        for key in ("A", "B", "C", "D"):
            m = c.get(key)
            if m is None:
                continue
            rows = m if isinstance(m, list) else None
            if rows is None or not all(isinstance(r, list) for r in rows):
                raise ModelFileError(f"[concise] {key} must be a list of rows (lists of numbers)")
            for i, r in enumerate(rows):
                for j, v in enumerate(r):
                    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                        raise ModelFileError(f"[concise] {key}[{i}][{j}] = {v!r} is not a finite number")


def _need(fc, keys, what):
    missing = [k for k in keys if k not in fc]
    if missing:
        raise ModelFileError(f"{what} needs flight-condition quantities {missing} (e.g. "
                             + ", ".join(sorted(_FC_KEYS[k])[0] for k in missing) + ")")


def model_from_dict(doc: dict, *, source: str | None = None, name: str | None = None):
    """Build a :class:`LinearModel` from a parsed model document (see the format doc).

    Parameters
    ----------
    doc : dict
        The parsed TOML.
    source : {"dimensional", "dimensionless", "concise"}, optional
        Which table to build from; default the first present of dimensional, dimensionless,
        concise (derivatives carry more digits than a printed concise matrix).
    """
    _check_document(doc)
    axes = doc.get("axes")
    if axes not in ("longitudinal", "lateral", "coupled", None):
        raise ModelFileError(f"axes must be 'longitudinal', 'lateral' or 'coupled', got {axes!r}")
    present = [s for s in SOURCES if f"{s}_derivatives" in doc or (s == "concise" and "concise" in doc)]
    if source is None:
        if not present:
            raise ModelFileError("the model file has none of [dimensional_derivatives], "
                                 "[dimensionless_derivatives], [concise]")
        source = present[0]
    elif source not in present:
        raise ModelFileError(f"source {source!r} is not in the file; it has {present}")
    nm = name or doc.get("name", "linear model")
    fc_raw = doc.get("flight_condition", {})
    fc, L = parse_flight_condition(fc_raw)
    L = doc.get("length_unit", L)
    frame = doc.get("frame")
    try:
        if source == "concise":
            c = doc["concise"]
            for k in ("states", "inputs", "A", "B"):
                if k not in c:
                    raise ModelFileError(f"[concise] needs {k}")
            for k in ("states", "inputs"):
                if not (isinstance(c[k], list) and all(isinstance(n, str) for n in c[k])):
                    raise ModelFileError(f"[concise] {k} must be a list of names, e.g. [\"u\", \"w\", \"q\", \"theta\"]; "
                                         f"got {c[k]!r}")
            fcm = {}
            if "V0" in fc:
                fcm = dict(V0=fc["V0"], U_e=fc["V0"] * math.cos(fc["alpha_e"]),
                           W_e=fc["V0"] * math.sin(fc["alpha_e"]), theta_e=fc["theta_e"],
                           alpha_e=fc["alpha_e"])
                if "g" in fc:
                    fcm["g"] = fc["g"]
            model = _m.from_matrices(
                c["A"], c["B"], states=c["states"], inputs=c["inputs"], C=c.get("C"),
                D=c.get("D"), outputs=c.get("outputs"), state_units=c.get("state_units"),
                input_units=c.get("input_units"), output_units=c.get("output_units"), name=nm,
                axes=axes, frame=frame or ("unknown" if not fcm else
                                           "wind" if fc["alpha_e"] == 0 else "body"),
                length_unit=L, flight_condition=fcm, source="concise")
        else:
            d = doc[f"{source}_derivatives"]
            if axes not in ("longitudinal", "lateral"):
                raise ModelFileError("derivative tables need axes = 'longitudinal' or 'lateral'")
            common = dict(theta_e_rad=fc["theta_e"], alpha_e_rad=fc["alpha_e"], name=nm,
                          length_unit=L, frame=frame, inputs=doc.get("inputs"))
            if source == "dimensional":
                _need(fc, ["V0", "mass", "g"], "a dimensional model")
                if axes == "longitudinal":
                    _need(fc, ["I_y"], "a longitudinal model")
                    model = _m.longitudinal_from_dimensional(d, mass=fc["mass"], I_y=fc["I_y"],
                                                             V0=fc["V0"], g=fc["g"], **common)
                else:
                    _need(fc, ["I_x", "I_z"], "a lateral model")
                    model = _m.lateral_from_dimensional(d, mass=fc["mass"], I_x=fc["I_x"],
                                                        I_z=fc["I_z"], I_xz=fc.get("I_xz", 0.0),
                                                        V0=fc["V0"], g=fc["g"], **common)
            else:
                _need(fc, ["V0", "rho", "S", "mass", "g"], "a dimensionless model")
                if axes == "longitudinal":
                    _need(fc, ["cbar", "I_y"], "a longitudinal model")
                    model = _m.longitudinal_from_dimensionless(
                        d, V0=fc["V0"], rho=fc["rho"], S=fc["S"], cbar=fc["cbar"],
                        mass=fc["mass"], I_y=fc["I_y"], g=fc["g"], **common)
                else:
                    _need(fc, ["b", "I_x", "I_z"], "a lateral model")
                    model = _m.lateral_from_dimensionless(
                        d, V0=fc["V0"], rho=fc["rho"], S=fc["S"], b=fc["b"], mass=fc["mass"],
                        I_x=fc["I_x"], I_z=fc["I_z"], I_xz=fc.get("I_xz", 0.0), g=fc["g"],
                        **common)
    except LinearModelError as e:
        raise ModelFileError(f"model {nm!r}: {e}") from e
    return _apply_augment(model, doc.get("augment", {}))


def _apply_augment(model, aug: dict):
    known = {"height", "alpha", "beta", "gamma", "normal_acceleration", "pilot_station",
             "engine_lag_s", "engine_gain"}
    bad = sorted(set(aug) - known)
    if bad:
        raise ModelFileError(f"[augment] has unknown key(s) {bad}; known: {sorted(known)}")
    try:
        if aug.get("height"):
            model = _aug.with_height(model)
        if aug.get("alpha"):
            model = _aug.with_alpha(model)
        if aug.get("beta"):
            model = _aug.with_beta(model)
        if aug.get("gamma"):
            model = _aug.with_flight_path_angle(model)
        if aug.get("normal_acceleration"):
            model = _aug.with_normal_acceleration(model)
        if "pilot_station" in aug:
            model = _aug.with_normal_acceleration(model, _number(aug["pilot_station"], "[augment] pilot_station"))
        if "engine_lag_s" in aug:
            model = _aug.with_engine_lag(model, _number(aug["engine_lag_s"], "[augment] engine_lag_s"),
                                         _number(aug.get("engine_gain", 1.0), "[augment] engine_gain"))
    except LinearModelError as e:
        raise ModelFileError(f"[augment]: {e}") from e
    return model


def _number(value, what: str) -> float:
    """A finite number from a model file, or a ModelFileError naming the key."""
    return finite_number(value, what, ModelFileError)


def read_model_file(path, *, source: str | None = None):
    """Read a linear-model TOML file.

    Returns
    -------
    model : LinearModel
    meta : dict
        ``path``, ``reference``, ``source`` used, and any extra tables (``expected``, ``errata``).
    """
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise ModelFileError(f"no model file {str(p)!r}") from None
    except OSError as e:
        raise ModelFileError(f"cannot read model file {str(p)!r}: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ModelFileError(f"{p}: not valid TOML ({e})") from None
    try:
        model = model_from_dict(doc, source=source)
    except ModelFileError as e:
        raise ModelFileError(f"{p}: {e}") from e
    meta = {k: v for k, v in doc.items() if k not in ("concise", "dimensional_derivatives",
                                                       "dimensionless_derivatives",
                                                       "flight_condition")}
    meta["path"] = str(p)
    meta["source"] = model.source
    return model, meta


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating, np.integer)):
        return repr(float(v))
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        if v and isinstance(v[0], (list, tuple, np.ndarray)):
            return "[" + ",\n     ".join(_toml_value(r) for r in v) + "]"
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ModelFileError(f"cannot write {type(v).__name__} to TOML")


def write_model_file(model, path) -> Path:
    """Write a model's concise form (with units and outputs) as a model file, atomically."""
    L = model.length_unit
    lines = [f"name = {_toml_value(model.name)}", f"axes = {_toml_value(model.axes)}",
             f"frame = {_toml_value(model.frame)}", f"length_unit = {_toml_value(L)}",
             f"reference = {_toml_value('written by flightlab from a ' + model.source + ' model')}",
             ""]
    fc = model.flight_condition
    if "V0" in fc:
        suffix = "m_s" if L == "m" else "ft_s"
        lines.append("[flight_condition]")
        lines.append(f"V0_{suffix} = {_toml_value(fc['V0'])}")
        lines.append(f"theta_e_rad = {_toml_value(fc.get('theta_e', 0.0))}")
        alpha = fc.get("alpha_e")
        if alpha is None and "U_e" in fc and "W_e" in fc:
            alpha = math.atan2(float(fc["W_e"]), float(fc["U_e"]))    # an identified model's trim
        lines.append(f"alpha_e_rad = {_toml_value(float(alpha or 0.0))}")
        if "g" in fc:
            lines.append(f"g_{'m_s2' if L == 'm' else 'ft_s2'} = {_toml_value(fc['g'])}")
        lines.append("")
    lines += ["[concise]", f"states = {_toml_value(list(model.states))}",
              f"state_units = {_toml_value(list(model.state_units))}",
              f"inputs = {_toml_value(list(model.inputs))}",
              f"input_units = {_toml_value(list(model.input_units))}",
              f"outputs = {_toml_value(list(model.outputs))}",
              f"output_units = {_toml_value(list(model.output_units))}",
              f"A = {_toml_value(model.A)}", f"B = {_toml_value(model.B)}",
              f"C = {_toml_value(model.C)}", f"D = {_toml_value(model.D)}", ""]
    p = Path(path)
    atomic_write_text(p, "\n".join(lines))
    return p
