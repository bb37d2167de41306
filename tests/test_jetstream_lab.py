"""The lab aircraft through the lab's own trim solver: hands-off, tab fixed, elevator free."""
import tomllib
from pathlib import Path

import numpy as np
import pytest

from lab import units as U
from lab.flight.aircraft import Aircraft
from lab.flight.fly import fly
from lab.flight.trim import FlightCondition, trim

ROOT = Path(__file__).resolve().parents[1] / "jsbsim_models" / "aircraft" / "jetstream"
COND = FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=160 * U.KT_TO_M_S)


def test_lab_toml_mirrors_design_toml():
    design = tomllib.loads((ROOT / "design.toml").read_text())
    lab = tomllib.loads((ROOT / "lab.toml").read_text())
    flat = {k: v for sec in design.values() if isinstance(sec, dict) for k, v in sec.items()}
    assert lab["reference"]["x_lemac_m"] == pytest.approx(flat["x_lemac_m"]["value"])
    assert lab["mass_balance"]["max_mass_kg"] == pytest.approx(flat["mtow_kg"]["value"])
    ctl = lab["controls"]
    assert ctl["elevator_area_m2"] == pytest.approx(design["elevator"]["area_m2"]["value"])
    assert ctl["elevator_chord_m"] == pytest.approx(design["elevator"]["chord_m"]["value"])
    assert ctl["gearing_rad_m"] == pytest.approx(design["elevator"]["gearing_rad_m"]["value"])


def test_weight_beyond_mtow_is_refused():
    from lab.errors import WeightOutOfRangeError
    ac = Aircraft.load("jetstream")
    with pytest.raises(WeightOutOfRangeError, match="6950"):
        ac.set_loading(weight_kg=7200.0)


@pytest.fixture(scope="module")
def jet():
    ac = Aircraft.load("jetstream")
    ac.set_loading(cg_h=0.25)
    return ac


def test_hands_off_trim_and_stable_stick_force_gradient(jet):
    tr = trim(jet, COND, tab="hands_off")
    assert abs(tr.controls["stick_force_N"]) < 1.0  # hands off: the tab trims the force away
    tab = tr.controls["tab_rad"]
    # tab held, re-trimmed slower with the elevator: a stable aircraft needs a pull (positive force)
    slow = trim(jet, FlightCondition(COND.altitude_m, V_cas_m_s=140 * U.KT_TO_M_S), tab=tab)
    fast = trim(jet, FlightCondition(COND.altitude_m, V_cas_m_s=180 * U.KT_TO_M_S), tab=tab)
    assert slow.controls["stick_force_N"] > 5.0 and fast.controls["stick_force_N"] < -5.0
    assert slow.controls["tab_rad"] == pytest.approx(tab, abs=1e-12)


@pytest.mark.parametrize("elevator", ["fixed", "free"])
def test_jetstream_steady_for_30s(jet, elevator):
    tr = trim(jet, COND, elevator=elevator, tab="hands_off" if elevator == "fixed" else None)
    assert tr.controls["elevator_mode"] == elevator
    rec = fly(jet, tr, [], 30.0, rate_hz=10)
    V, gam = rec["V_tas_m_s"], rec["gamma_rad"]
    # bounds: the hands-off trim leaves |dV| < 0.2 m/s and |dgamma| < 0.2 deg over 30 s
    # (measured about 0.1 m/s / 0.1 deg in either mode; the free elevator floats at C_H = 0)
    assert np.max(np.abs(V - V[0])) < 0.2
    assert np.degrees(np.max(np.abs(gam - gam[0]))) < 0.2
    if elevator == "free":
        assert np.max(np.abs(rec["stick_force_N"])) < 1.0


def test_cli_lists_jetstream_first_and_trims_it_hands_off():
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "lab.cli", "aircraft", "--json"], capture_output=True, text=True,
                         timeout=120)
    rows = json.loads(out.stdout)
    assert rows[0]["name"] == "jetstream" and rows[0]["description"]
    out = subprocess.run([sys.executable, "-m", "lab.cli", "trim", "--aircraft", "jetstream", "--cg-h", "0.25",
                          "--altitude-ft", "10000", "--speed-kcas", "160", "--json"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    for k in ("tab_rad", "stick_force_N", "elevator_rad", "CL", "rho_kg_m3", "V_tas_m_s", "cg_h", "weight_N",
              "hinge_moment_coefficient"):
        assert d[k] is not None, k
    assert abs(d["stick_force_N"]) < 1.0  # hands off by default
