"""The shipped example data set: the lab aircraft's static tests as a flight-test data system
would export them (knots, feet, degrees, pounds, lbf, foreign column names), with noise,
turbulence and control-circuit friction on.

``python -m lab.static.example [DIR]`` regenerates it (default: ``lab/data/examples``):
``jetstream_static_points.csv`` (the points), ``jetstream_static_points.map.toml`` (the column
map), ``jetstream_geometry.toml`` (the reduction geometry) and ``jetstream_static_expected.json``
(what the reduction of the shipped CSV gives, and the noise-free expectation of the same plan).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import units as U
from ..io import atomic_write_text
from .campaign import StaticPlan

__all__ = ["EXAMPLE_PLAN", "COLUMN_MAP_TOML", "GEOMETRY_TOML", "example_dir", "make_example"]

#: The example's plan: the book's test on the lab aircraft, with the data-quality effects on.
EXAMPLE_PLAN = StaticPlan("jetstream", 10000 * U.FT_TO_M, (0.20, 0.27, 0.34),
                          tuple(v * U.KT_TO_M_S for v in range(120, 205, 10)),
                          reference_speed_cas_m_s=150 * U.KT_TO_M_S, weight_kg=6500.0, controls="both",
                          noise="light", turbulence="light", friction_band_N=8.0, seed=2024)

COLUMN_MAP_TOML = '''# Column map of the example static-test export (docs/static-data-format.md, docs/column-map.md)
[source]
comment = "#"

[channels]
series = { column = "Config" }
cg_h = { column = "CG_pctMAC", unit = "%" }
mass_kg = { column = "GW_lb", unit = "lb" }
V_eas_m_s = { column = "EAS_kt", unit = "kt" }
h_m = { column = "Alt_ft", unit = "ft" }
nz = { column = "Nz_g", unit = "g" }
elevator_rad = { column = "Elev_deg", unit = "deg" }
stick_force_N = { column = "Fstick_lbf", unit = "lbf" }
tab_rad = { column = "Tab_deg", unit = "deg" }
'''

GEOMETRY_TOML = '''# Reduction geometry of the lab's Jetstream-class aircraft (jsbsim_models/aircraft/jetstream/design.toml)
[geometry]
name = "jetstream (flightlab teaching model)"
S_m2 = {S}
cbar_m = {c}
S_e_m2 = {Se}
cbar_e_m = {ce}
gearing_rad_m = {g}
h_reference = "h = (x_cg - x_LEMAC) / cbar, x_LEMAC = 6.10 m"
'''


def example_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "data" / "examples"


def make_example(out_dir: str | Path | None = None, workers: int | None = None) -> dict:
    """Fly the example plan and write the four example files; returns their paths and the result."""
    import pandas as pd

    from ..flight.aircraft import Aircraft
    from .pipeline import aircraft_geometry, reduce_data, run_static

    out = Path(out_dir) if out_dir is not None else example_dir()
    outcome = run_static(EXAMPLE_PLAN, workers=workers)
    p = outcome.points
    export = pd.DataFrame({
        "Config": p["series"], "CG_pctMAC": (p["cg_h"] * 100).round(2),
        "GW_lb": (p["weight_N"] / U.G0_M_S2 * U.KG_TO_LB).round(1),
        "EAS_kt": (p["V_eas_m_s"] * U.M_S_TO_KT).round(2), "Alt_ft": (p["h_m"] * U.M_TO_FT).round(0),
        "Nz_g": p["nz"].round(4), "Elev_deg": (p["elevator_rad"] * U.RAD_TO_DEG).round(3),
        "Fstick_lbf": (p["stick_force_N"] * U.N_TO_LBF).round(2), "Tab_deg": (p["tab_rad"] * U.RAD_TO_DEG).round(3),
    })
    g = aircraft_geometry(Aircraft.load("jetstream"))
    paths = {"points": out / "jetstream_static_points.csv", "column_map": out / "jetstream_static_points.map.toml",
             "geometry": out / "jetstream_geometry.toml", "expected": out / "jetstream_static_expected.json"}
    atomic_write_text(paths["points"], "# flightlab example: static-stability test points of the jetstream "
                      "(light noise, light turbulence, 8 N friction; seed 2024)\n" + export.to_csv(index=False))
    atomic_write_text(paths["column_map"], COLUMN_MAP_TOML)
    atomic_write_text(paths["geometry"], GEOMETRY_TOML.format(S=g.S_m2, c=g.cbar_m, Se=g.S_e_m2, ce=g.cbar_e_m,
                                                              g=g.gearing_rad_m))
    reduced = reduce_data(paths["points"], paths["geometry"], column_map=paths["column_map"]).to_dict()
    expected = {"neutral_point_fixed": reduced["neutral_point_fixed"], "neutral_point_free": reduced["neutral_point_free"],
                "flight_test_expectation": outcome.truth.get("flight_test_expectation"),
                "design_power_off": outcome.truth.get("design"),
                "plan": EXAMPLE_PLAN.to_dict()}
    atomic_write_text(paths["expected"], json.dumps(expected, indent=2))
    return {**{k: str(v) for k, v in paths.items()}, "expected": expected}


if __name__ == "__main__":
    res = make_example(sys.argv[1] if len(sys.argv) > 1 else None)
    print(json.dumps(res["expected"], indent=2))
