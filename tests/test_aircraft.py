"""Aircraft loading, geometry and mass & balance (real JSBSim models)."""

import pytest

from lab import units as U
from lab.errors import CgOutOfRangeError, UnknownAircraftError, WeightOutOfRangeError
from lab.flight.aircraft import Aircraft, list_aircraft


def test_unknown_aircraft_lists_close_names():
    with pytest.raises(UnknownAircraftError) as e:
        Aircraft.load("c127p")
    msg = str(e.value)
    assert "c127p" in msg and "c172p" in msg and "flightlab aircraft" in msg


def test_lab_root_is_searched_first_and_loads():
    names = [a.name for a in list_aircraft()]
    lab = [a for a in list_aircraft() if a.source == "lab"]
    assert "labtest" in [a.name for a in lab]
    # lab aircraft come first in the listing
    assert names.index("labtest") < names.index("c172p")
    ac = Aircraft.load("labtest")
    assert ac.info.source == "lab"
    # geometry converted to SI from the XML's ft: S = 172 ft^2, b = 36 ft, cbar = 4.9167 ft
    g = ac.geometry
    assert g.S_m2 == pytest.approx(172 * U.FT_TO_M**2, rel=1e-9)
    assert g.b_m == pytest.approx(36 * U.FT_TO_M, rel=1e-9)
    assert g.cbar_m == pytest.approx(4.9167 * U.FT_TO_M, rel=1e-9)
    # h referenced to the lab model's own leading edge of the MAC (lab.toml), not AERORP
    assert g.x_lemac_m == pytest.approx(2.16535)
    assert "leading edge" in g.h_reference


def test_known_bad_aircraft_are_flagged():
    bad = {a.name for a in list_aircraft() if not a.trims}
    assert {"fokker50", "L410", "C130"} <= bad


def test_stock_h_reference_is_aerorp_quarter_chord(c172p):
    g = c172p.geometry
    assert g.x_lemac_m == pytest.approx(g.x_aerorp_m - 0.25 * g.cbar_m)
    assert "AERORP" in g.h_reference
    mp = c172p.mass_properties()
    assert mp.cg_h == pytest.approx(0.25 + (mp.x_cg_m - g.x_aerorp_m) / g.cbar_m)


@pytest.mark.parametrize("name", ["c172p", "737", "labtest"])
def test_set_cg_at_constant_weight_moves_mass(name):
    """With point masses (c172p, labtest) and without (737: fuel tanks), the cg lands on h to 1e-6."""
    ac = Aircraft.load(name)
    m0 = ac.mass_properties().mass_kg
    lo, hi = ac.loading_ranges()["cg_h"]
    for h in (lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo)):
        mp = ac.set_loading(cg_h=h)
        assert mp.cg_h == pytest.approx(h, abs=1e-6)
        assert mp.mass_kg == pytest.approx(m0, rel=1e-9)  # constant weight
        # JSBSim's own cg property agrees (the mass really moved)
        assert ac.fdm["inertia/cg-x-in"] * U.IN_TO_M == pytest.approx(ac.geometry.x_of_h(h), abs=1e-6)


def test_set_weight_and_cg_together(c172p):
    mp = c172p.set_loading(weight_kg=900.0, cg_h=0.30)
    assert mp.mass_kg == pytest.approx(900.0, rel=1e-9)
    assert mp.cg_h == pytest.approx(0.30, abs=1e-6)
    assert mp.weight_N == pytest.approx(900.0 * U.G0_M_S2, rel=1e-3)  # JSBSim's g0 differs by <0.1%


def test_cg_outside_reach_is_refused_with_range(c172p):
    lo, hi = c172p.loading_ranges()["cg_h"]
    with pytest.raises(CgOutOfRangeError) as e:
        c172p.set_loading(cg_h=hi + 0.2)
    msg = str(e.value)
    assert f"{lo:.3f}" in msg and f"{hi:.3f}" in msg and "reach" in msg


def test_weight_outside_reach_is_refused(b737):
    lo, hi = b737.loading_ranges()["weight_kg"]
    with pytest.raises(WeightOutOfRangeError) as e:
        b737.set_loading(weight_kg=hi + 1000.0)
    assert f"{hi:.1f}" in str(e.value)
    with pytest.raises(WeightOutOfRangeError):
        b737.set_loading(weight_kg=lo - 1000.0)


def test_inertia_in_si(c172p):
    mp = c172p.mass_properties()
    # c172p.xml: iyy = 1346 slug ft^2 empty; point masses add to it; it must be >= the empty value
    assert mp.Iyy_kg_m2 >= 1346 * U.SLUG_FT2_TO_KG_M2


def test_jsbsim_output_dir_is_removed_when_processes_end(tmp_path):
    """Each process that loads JSBSim makes a private output directory; it must not outlive the
    process, neither the main one (atexit) nor a multiprocessing worker (which skips atexit).
    Before the fix every run left one empty ``flightlab-jsbsim-*`` directory per process."""
    import os
    import subprocess
    import sys

    code = """
import multiprocessing as mp, sys
from concurrent.futures import ProcessPoolExecutor
from lab.flight import jsbsim_io as io
from lab.flight.aircraft import Aircraft

def child(_):
    Aircraft.load("c172p")
    return io._output_dir()

if __name__ == "__main__":
    # as lab.flight.batch and the benchmarks run them; forked before the parent loads, so the
    # worker makes its own directory
    with ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("fork")) as ex:
        worker_dir = ex.submit(child, 0).result()
    Aircraft.load("c172p")
    print(io._output_dir())
    print(worker_dir)
"""
    script = tmp_path / "two.py"
    script.write_text(code)
    env = dict(os.environ, TMPDIR=str(tmp_path))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    dirs = out.stdout.split()
    assert len(dirs) == 2 and dirs[0] != dirs[1]
    assert all(d.startswith(str(tmp_path)) for d in dirs)
    assert not any(os.path.exists(d) for d in dirs), f"left behind: {[d for d in dirs if os.path.exists(d)]}"


def test_alpha_breakpoints_of_one_two_and_three_dimensional_tables():
    """Every α-indexed table's breakpoints: a 1-D table's rows, a 2-D table's rows (not its
    column header) with α in degrees and the column listed first, α as a 2-D table's column (the
    header), α as a 3-D table's breakPoint; names padded with spaces; breakpoints equal to 1e-6 rad
    are one; nothing from a table indexed by something else, or by an α offset by an incidence."""
    import math
    import xml.etree.ElementTree as ET

    from lab.flight.aircraft import alpha_breakpoints_rad

    aero = ET.fromstring("""<aerodynamics><axis name="LIFT"><function name="a"><table>
        <independentVar>aero/alpha-rad</independentVar>
        <tableData> -0.1 -0.5
                     0.0  0.2
                     0.1  0.9 </tableData></table></function>
      <function name="b"><table>
        <independentVar lookup="column">fcs/flap-pos-deg</independentVar>
        <independentVar lookup="row"> aero/alpha-deg </independentVar>
        <tableData>      0.0  30.0
                     5.0  0.1  0.2
                    10.0  0.3  0.4 </tableData></table></function>
      <function name="c"><table>
        <independentVar lookup="row">aero/mach</independentVar>
        <independentVar lookup="column">aero/alpha-rad</independentVar>
        <tableData>      0.2  0.3000004
                     0.1  0.1  0.2
                     0.5  0.3  0.4 </tableData></table></function>
      <function name="d"><table>
        <independentVar lookup="row">aero/mach</independentVar>
        <independentVar lookup="column">fcs/flap-pos-deg</independentVar>
        <independentVar lookup="table">aero/alpha-rad</independentVar>
        <tableData breakPoint="-0.05">   0.0  30.0
                     0.1  0.1  0.2 </tableData>
        <tableData breakPoint="0.3">   0.0  30.0
                     0.1  0.1  0.2 </tableData></table></function>
      <function name="e"><table>
        <independentVar lookup="row">aero/beta-rad</independentVar>
        <tableData> -0.3 1.0
                     0.3 2.0 </tableData></table></function>
      <function name="f"><table>
        <independentVar>aero/alpha-wing-rad</independentVar>
        <tableData> -0.7 1.0
                     0.7 2.0 </tableData></table></function></axis></aerodynamics>""")
    got = alpha_breakpoints_rad(aero)
    assert got == pytest.approx((-0.1, -0.05, 0.0, 5 * math.pi / 180, 0.1, 10 * math.pi / 180, 0.2, 0.3), abs=1e-9)
    assert alpha_breakpoints_rad(None) == ()


def test_the_pa28s_tables_break_every_two_degrees():
    """The stock pa28's lift and drag tables are tabulated at α steps of 0.035 rad; 0 is one (the
    facet its 90 KCAS trim sits next to: docs/modes.md)."""
    bp = Aircraft.load("pa28").alpha_breakpoints_rad
    assert 0.0 in bp and 0.035 in bp and -0.035 in bp
    assert all(round(b - a, 3) in (0.035, 0.034) for a, b in zip(bp, bp[1:]))


def test_an_aircraft_that_jsbsim_cannot_initialise_is_one_clear_error_and_fleet_fixes_apply():
    """Review: fokker50, L17, Pterosaur, dr1 and fokker100 ended in a LogExceptionError traceback at run_ic
    (their XML reads FlightGear properties no JSBSim system makes). fokker50 stays unflyable (typed error);
    the fleet file now sets what the fokker100 and L17 read, and they trim."""
    from lab import units as U
    from lab.errors import AircraftLoadError
    from lab.flight.trim import FlightCondition, trim

    with pytest.raises(AircraftLoadError, match="could not initialise it.*does not exist"):
        Aircraft.load("fokker50")
    tr = trim(Aircraft.load("fokker100"), FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=250 * U.KT_TO_M_S))
    assert tr.max_residual < 1e-6
    assert {"T38", "blank", "ball", "mk82"} <= {a.name for a in list_aircraft() if not a.trims}
