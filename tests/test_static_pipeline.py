"""Static tests end to end: the shipped example data set, the command line, the replay."""
import json
import subprocess
import sys

import pytest

from lab.static.example import example_dir
from lab.static.pipeline import reduce_data

EX = example_dir()


def test_shipped_example_reduces_to_its_expected_result():
    exp = json.loads((EX / "jetstream_static_expected.json").read_text())
    got = reduce_data(EX / "jetstream_static_points.csv", EX / "jetstream_geometry.toml",
                      column_map=EX / "jetstream_static_points.map.toml").to_dict()
    for key in ("neutral_point_fixed", "neutral_point_free"):
        # same file, same code: equal to rounding of the JSON (1e-12)
        assert got[key]["h"] == pytest.approx(exp[key]["h"], abs=1e-12)
        lo, hi = got[key]["ci95"]
        # the noisy, friction-scattered data still bracket the model's noise-free flight-test result
        truth = exp["flight_test_expectation"]["h_n" if key.endswith("fixed") else "h_n_free"]
        assert lo <= truth <= hi
        assert abs(got[key]["h"] - truth) < 0.02  # the accuracy with noise, turbulence, friction on


def test_cli_static_on_real_data(tmp_path):
    out = subprocess.run([sys.executable, "-m", "lab.cli", "static", "--data", str(EX / "jetstream_static_points.csv"),
                          "--aircraft-geometry", str(EX / "jetstream_geometry.toml"),
                          "--column-map", str(EX / "jetstream_static_points.map.toml"),
                          "--out", str(tmp_path / "r"), "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    # the shipped points reduce to 0.3693 (se 0.0025); noise-free the plan reads 0.3710
    assert d["neutral_point_fixed"]["h"] == pytest.approx(0.3710, abs=0.005)
    assert len(d["cg"]) == 3 and all(c["points"] == 9 for c in d["cg"])
    for f in ("README.md", "results.json", "points.csv"):
        assert (tmp_path / "r" / f).is_file()


def test_cli_static_stock_aircraft_says_free_test_does_not_apply(tmp_path):
    out = subprocess.run([sys.executable, "-m", "lab.cli", "static", "--aircraft", "737", "--altitude-ft", "15000",
                          "--cg-h", "0.10", "0.20", "0.30", "--speeds-kcas", "200:300:20", "--reference-kcas", "250",
                          "--out", str(tmp_path / "s"), "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["neutral_point_free"] is None and "stick force" in d["truth"]["free"]
    # stock jet: the trim-gradient result within 0.02 cbar of the frozen-state truth (measured 0.019)
    assert d["neutral_point_fixed"]["h"] == pytest.approx(d["truth"]["frozen_state"]["h_n"], abs=0.02)


def test_cli_static_errors():
    out = subprocess.run([sys.executable, "-m", "lab.cli", "static", "--aircraft", "737", "--altitude-ft", "15000",
                          "--cg-h", "0.10", "0.20", "--speeds-kcas", "200:300:20", "--controls", "fixed",
                          "--out", "/tmp/flightlab-should-not-exist"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 2 and "at least 3 cg positions" in out.stderr and "Traceback" not in out.stderr
    out = subprocess.run([sys.executable, "-m", "lab.cli", "static", "--data", "points.csv"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2 and "--aircraft-geometry" in out.stderr


def test_replay_writes_the_static_manoeuvre_and_modes_reports(tmp_path):
    out = subprocess.run([sys.executable, "-m", "lab.cli", "replay", "--out", str(tmp_path / "replay"), "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    # the book's Jetstream: h_n = 0.37, h_n' = 0.44 (issue 4's band, +-0.03)
    assert d["static"]["neutral_point_fixed"]["h"] == pytest.approx(0.37, abs=0.03)
    assert d["static"]["neutral_point_free"]["h"] == pytest.approx(0.44, abs=0.03)
    index = (tmp_path / "replay" / "README.md").read_text()
    assert "static/README.md" in index
    # each result beside its truth, and whether its interval holds it (review: only the book's value was given)
    assert "| the same test noise-free | aerodynamic, power off (design) |" in index
    assert index.count("95 % CI)") >= 4 and "| truth in 95 % CI |" in index
    figs = sorted(p.name for p in (tmp_path / "replay" / "static").glob("*.png"))
    assert len(figs) == 5 and "stick_force_vs_speed.png" in figs      # Cook's Figs 3.10-3.13 and the speed curve
    # the manoeuvre part (Jetstream pull-ups 1-2 g, light noise and turbulence): each manoeuvre point
    # within 3 of its standard errors of the linearisation's truth, after the 0.0030 / 0.0033 c̄ that
    # the noise-free test reads aft of it over 1-2 g (benchmarks/bench_manoeuvre.py). The run is seeded,
    # so this is one draw, the worst of seeds 0-9 (1.7 and 1.9 se): a change that biased the reduction
    # or broke its intervals would move it past 3 se
    assert "## Manoeuvre points" in index and "manoeuvre/README.md" in index
    # the stick force against speed (14 CFR 25.173): every cg stable and meeting 1 lb per 6 kt, the zero of
    # the gradients' line beside h_n' (the same points, normalised otherwise: measured 0.444 against 0.4405 in
    # the replay's seed; asked within 0.03 c̄, the static reduction's own band above)
    ss = d["static"]["extras"]["speed_stability"]
    assert [r["verdict"] for r in ss["cg"]] == ["meets"] * 3 and all(r["wrong_sign_points"] == 0 for r in ss["cg"])
    assert abs(ss["line"]["zero"]["h"] - d["static"]["neutral_point_free"]["h"]) < 0.03
    assert all(r["free_return"]["meets"] for r in ss["cg"])        # the replay's 8 N friction band
    assert "Stick force against speed (14 CFR 25.173(c)" in index
    # 14 CFR 25.175(b)'s range: 50 kt (more than 15 % of 150 KCAS) plus the cg's free return either side of
    # the trim; the replay's 120-200 KCAS plan falls about 20 kt short of its low end, and the index says so
    for r in ss["cg"]:
        rng, fr = r["speed_range"], r["free_return"]["range_kt"]
        assert rng["paragraph"] == "25.175(b)" and rng["covered"] is False
        assert rng["required_kt"] == pytest.approx([fr[0] - 50.0, fr[1] + 50.0], abs=1e-6)
        assert 15.0 < rng["short_kt"]["below"] < 25.0
    assert "14 CFR 25.175(b) asks the slope over" in index and "kt short of a cg's range" in index
    # the steady-heading sideslips (light noise and turbulence, seeded): rudder and aileron gradients stable and
    # their intervals holding the linearisation's (20/20 over seeds 1000-1019: benchmarks/bench_sideslip.py)
    side = d["sideslip"]
    for key in ("d_rudder_d_beta", "d_aileron_d_beta"):
        g = side["gradients"][key]
        assert g["verdict"] == "stable" and g["ci95"][0] <= side["truth"][key] <= g["ci95"][1], (key, g)
    assert "## Steady-heading sideslips" in index and (tmp_path / "replay" / "sideslip" / "README.md").exists()
    # flown out to the AMC's 10.8 deg at 160 KCAS (nine points to ±11 deg), so the rule is read over its range
    assert side["rule"]["range_reached"] and side["rule"]["meets"] is True
    assert (tmp_path / "replay" / "static" / "stick_force_vs_speed.png").stat().st_size > 10_000
    man = d["manoeuvre"]
    for key, tkey, secant in (("manoeuvre_point_fixed", "h_m", 0.0030), ("manoeuvre_point_free", "h_m_free", 0.0033)):
        p = man[key]
        assert abs(p["h"] - secant - man["truth"][tkey]) <= 3 * p["se"], (key, p, man["truth"][tkey])
    assert sorted(p.name for p in (tmp_path / "replay" / "manoeuvre").glob("*.png")) == [
        "manoeuvre_point_fixed.png", "manoeuvre_point_free.png", "per_g.png", "stick_force_per_g.png"]
    # the stick force per g rated (MIL-F-8785C Table V, the Jetstream's wheel and n_L) in the index too
    assert [c["level"] for c in man["stick_force_per_g_rating"]["cg"]] == [1, 1, 1]
    assert "Stick force per g (wheel, n_L 3.05 g, MIL-F-8785C 3.2.2.2.1)" in index
    # the modes part: every mode identified with an interval and the truth beside it
    assert "## Modes" in index and "modes/report.md" in index
    names = [m["name"] for m in d["modes"]["modes"]]
    assert names == ["short_period", "phugoid", "dutch_roll", "roll", "spiral"]
    for m in d["modes"]["modes"]:
        assert m["identified"] is not None and m["truth"], m
        # the lab aircraft's design model beside the as-flown truth (within 5 % on every mode's
        # frequency or eigenvalue at this condition: tests/test_jetstream_design_linear.py)
        design = m["truth"]["design"]
        key = "wn_rad_s" if "wn_rad_s" in design else "eigenvalue_1_s"
        assert design[key] == pytest.approx(m["truth"][key], rel=0.05), m["name"]
    assert "design model" in (tmp_path / "replay" / "modes" / "report.md").read_text()
    assert (tmp_path / "replay" / "modes" / "results.json").exists()
    assert (tmp_path / "replay" / "modes" / "pole_map.png").exists()
    # and their flying qualities: the Jetstream as Class II-L in cruise, every mode at the truth's
    # level (Level 1), said in the index and charted in the modes report
    fq = d["modes"]["flying_qualities"]
    assert (fq["mil_class"], fq["category"]) == ("II-L", "B")
    assert [(r["mode"], r["level"], r["truth_level"]) for r in fq["modes"]] == [(n, 1, 1) for n in names]
    assert "Flying qualities (MIL-F-8785C, Class II-L, Category B" in index
    assert (tmp_path / "replay" / "modes" / "flying_qualities.png").exists()
    # the linear model the mode tests take as truth, with its reduced-order approximations: the
    # Jetstream's short period from [w, q] within 1 % (measured −0.1 %), its roll from l_p within 5 %
    # (+2.0 %), and its Lanchester phugoid far off (+36 %: docs/reduced-order.md)
    assert "## The linear model" in index and "linear/README.md" in index
    aps = {(a["mode"], a["label"].split(";")[0]): a["error"] for a in d["linear"]["approximations"]}
    assert abs(aps[("short_period", "[w, q]")]["wn_rel"]) < 0.01
    assert abs(aps[("roll", "[p]")]["time_constant_rel"]) < 0.05
    assert aps[("phugoid", "Lanchester (constant incidence, thrust = drag)")]["wn_rel"] > 0.2
    assert sorted(p.name for p in (tmp_path / "replay" / "linear").glob("*.png")) == [
        "bode.png", "mode-content.png", "poles-lateral.png", "poles-longitudinal.png", "step-aileron.png",
        "step-elevator.png", "step-rudder.png"]


def test_example_data_set_regenerates(tmp_path):
    """The shipped example is what the lab flies today (seeded noise, turbulence and friction).

    Bit for bit on the platform that made it. Elsewhere a few stabilised points fly differently:
    on an AMD EPYC with glibc 2.36 (numpy, scipy, pandas, JSBSim the same) 5 of the 28 points
    read their airspeed, height, load factor and stick force differently (EAS up to 4 % off),
    the trims and the rest bit-identical; the last-bit differences of the platform's maths
    library grow through 60 s of turbulent flight with a stick that sticks and breaks out of its
    friction band. So: the files that hold no flight, the loading and trim columns, and at least
    three quarters of the points exactly; and the regenerated points reduce to neutral points
    inside the shipped result's 95 % intervals (shipped: 0.3693 [0.3644, 0.3746] and 0.4365
    [0.4265, 0.4478], regenerated when the propeller's tables were refined a second time, to
    J 0.004 and 0.2° over the envelope, and the turbulence's axes were put along the heading
    (lab.flight.fly._align_turbulence_axes); the set before it read 0.3696 [0.3636, 0.3762] and 0.4385
    [0.4246, 0.4549]; the set before the first refinement, regenerated there, read 0.3710 and
    0.4366 against its 0.3712 [0.3661, 0.3768] and 0.4383 [0.4263, 0.4520])."""
    import pandas as pd

    from lab.static.example import make_example
    make_example(tmp_path)
    for name in ("jetstream_static_points.map.toml", "jetstream_geometry.toml"):
        assert (tmp_path / name).read_text() == (EX / name).read_text(), name
    new_text = (tmp_path / "jetstream_static_points.csv").read_text().splitlines()
    old_text = (EX / "jetstream_static_points.csv").read_text().splitlines()
    assert [ln for ln in new_text if ln.startswith("#")] == [ln for ln in old_text if ln.startswith("#")]
    new = pd.read_csv(tmp_path / "jetstream_static_points.csv", comment="#")
    old = pd.read_csv(EX / "jetstream_static_points.csv", comment="#")
    assert list(new.columns) == list(old.columns) and len(new) == len(old)
    for col in ("Config", "CG_pctMAC", "GW_lb", "Elev_deg", "Tab_deg"):
        assert new[col].tolist() == old[col].tolist(), col
    same = (new == old).all(axis=1)
    assert same.mean() >= 0.75, f"only {int(same.sum())} of {len(same)} points regenerate exactly"
    shipped = reduce_data(EX / "jetstream_static_points.csv", EX / "jetstream_geometry.toml",
                          column_map=EX / "jetstream_static_points.map.toml").to_dict()
    again = reduce_data(tmp_path / "jetstream_static_points.csv", EX / "jetstream_geometry.toml",
                        column_map=EX / "jetstream_static_points.map.toml").to_dict()
    for key in ("neutral_point_fixed", "neutral_point_free"):
        lo, hi = shipped[key]["ci95"]
        assert lo <= again[key]["h"] <= hi, key


def test_plan_errors_are_typed(tmp_path):
    from lab.errors import CgOutOfRangeError, ModelFileError
    from lab.static.campaign import StaticPlan, fly_campaign
    p = tmp_path / "plan.toml"
    p.write_text('[campaign]\naircraft = "jetstream"\naltitude_ft = 10000\ncg_h = [0.2, 0.3, 0.4]\n'
                 'speeds_kcas = [120, 140, 160, 180]\nspeed_kcas = 150\n')
    with pytest.raises(ModelFileError, match="unknown key"):
        StaticPlan.from_toml(p)
    plan = StaticPlan("jetstream", 3048.0, (0.2, 0.3, 0.9), (62.0, 72.0, 82.0, 92.0))
    with pytest.raises(CgOutOfRangeError, match="reachable"):
        fly_campaign(plan, workers=1)


def test_measured_tables_that_are_wrong_say_how(tmp_path):
    """Review of `static --data` on a logger's tables: each slip either stops with what to fix or
    reaches the report as a note. % MAC read as a fraction (the neutral point had come out 36.9),
    a zero speed (C_L inf), a row with one field too many (it had shifted every column), repeated
    rows (they narrowed the interval from ±0.0051 to ±0.0033), speeds in m/s labelled kt (C_L 3.9:
    the same neutral point, no word), points without stick force (left out, counted)."""
    import numpy as np
    import pandas as pd

    from lab.errors import CgOutOfRangeError, ColumnMapError, InsufficientDataError

    src = (EX / "jetstream_static_points.csv").read_text().splitlines()
    head, rows = src[:2], src[2:]
    cmap = (EX / "jetstream_static_points.map.toml").read_text()
    geo = EX / "jetstream_geometry.toml"

    def red(name, lines, mapping=cmap):
        (tmp_path / f"{name}.csv").write_text("\n".join(lines) + "\n")
        (tmp_path / f"{name}.toml").write_text(mapping)
        return reduce_data(tmp_path / f"{name}.csv", geo, column_map=tmp_path / f"{name}.toml")

    with pytest.raises(CgOutOfRangeError, match='looks like % MAC: give the column unit = "%"'):
        red("fraction", head + rows, cmap.replace('unit = "%"', 'unit = "1"'))
    zero = rows[:4] + [",".join(v if i != 3 else "0" for i, v in enumerate(rows[4].split(",")))] + rows[5:]
    with pytest.raises(InsufficientDataError, match=r"V_eas_m_s is zero or negative at point\(s\) \[5\] \(1 = the table"):
        red("zero", head + zero)
    with pytest.raises(ColumnMapError, match="more fields than the header"):
        red("extra", head + [rows[0] + ",19"] + rows[1:])
    base = red("base", head + rows)
    assert base.notes == []
    dup = red("dup", head + rows + rows[:5])
    assert any("5 point(s) repeat an earlier one" in n for n in dup.notes)
    in_ms = [",".join(f"{float(v) * 0.514444:.3f}" if i == 3 else v for i, v in enumerate(r.split(","))) for r in rows]
    ms = red("ms", head + in_ms)
    assert any(n.startswith("C_L = ") and "units" in n for n in ms.notes)
    # the unit error does not move the neutral point (to the 1 mm/s the values were rounded to): hence the note
    assert ms.to_dict()["neutral_point_fixed"]["h"] == pytest.approx(base.to_dict()["neutral_point_fixed"]["h"], abs=1e-5)
    holes = [",".join(v if i != 7 else "" for i, v in enumerate(r.split(","))) if k % 9 == 3 else r
             for k, r in enumerate(rows)]
    got = red("holes", head + holes)
    assert "3 of 27 points have no stick_force_N and are left out of the controls-free test" in got.notes
    no_speed = [",".join(v if i != 3 else "" for i, v in enumerate(r.split(","))) if k == 5 else r
                for k, r in enumerate(rows)]
    assert any(n.startswith("1 of 27 points have no C_L") for n in red("nospeed", head + no_speed).notes)
    # the canonical table without a map: the '#' line above the header is a comment
    pts = pd.read_csv(EX / "jetstream_static_points.csv", comment="#")
    canon = pd.DataFrame({"series": pts["Config"], "cg_h": pts["CG_pctMAC"] / 100, "mass_kg": pts["GW_lb"] * 0.45359237,
                          "V_eas_m_s": pts["EAS_kt"] * 0.514444, "elevator_rad": np.radians(pts["Elev_deg"])})
    (tmp_path / "canon.csv").write_text("# the canonical columns, SI\n" + canon.to_csv(index=False))
    got = reduce_data(tmp_path / "canon.csv", geo)
    assert got.to_dict()["neutral_point_fixed"]["h"] == pytest.approx(base.to_dict()["neutral_point_fixed"]["h"], abs=2e-3)
    assert any("no stick force" in n for n in got.notes)
    # units the table's values cannot have (review, later stop): nz in m/s² mapped as g had given
    # per-g gradients ten times too small with exit 0, an elevator in degrees mapped as radians
    # 'rad' slopes 57 times too large, and a 340 % cg among 20-34 % ones was told to give the
    # unit "%" that its column already had
    from lab.errors import RecordError

    with pytest.raises(RecordError, match=r"nz reads 9\.3\d+ to 9\.9\d+ g.*it looks like m/s², so give the column unit = \"m/s2\""):
        red("nz_ms2", head + rows, cmap.replace('nz = { column = "Nz_g", unit = "g" }',
                                                'nz = { column = "Nz_g", unit = "g", scale = 9.80665 }'))
    with pytest.raises(RecordError, match=r"elevator_rad reaches 7\.653 rad .* looks like degrees read as radians"):
        red("elev_rad", head + rows, cmap.replace('elevator_rad = { column = "Elev_deg", unit = "deg" }',
                                                  'elevator_rad = { column = "Elev_deg" }'))
    with pytest.raises(RecordError, match=r"nz reads -1\.0\d+ to -0\.9\d+ g.*positive up"):
        red("nz_neg", head + rows, cmap.replace('nz = { column = "Nz_g", unit = "g" }',
                                                'nz = { column = "Nz_g", unit = "g", scale = -1 }'))
    # push-overs below 0 g are manoeuvre points; every point negative, or a stabilised table's median,
    # is a flipped axis (review: the first rule had refused a push-over table as "outside" its range)
    import pandas as pd

    from lab.static.points import _check_plausible_units

    _check_plausible_units(pd.DataFrame({"nz": [1.0, 0.2, -0.2, -0.5]}), stabilised=False)
    _check_plausible_units(pd.DataFrame({"nz": [1.0, 3.0, 5.0, 6.0]}), stabilised=False)      # aerobatic pull-ups
    with pytest.raises(RecordError, match="every point negative"):
        _check_plausible_units(pd.DataFrame({"nz": [-0.2, -0.5]}), stabilised=False)
    odd = rows[:-1] + [",".join(v if i != 1 else "340" for i, v in enumerate(rows[-1].split(",")))]
    with pytest.raises(CgOutOfRangeError, match="cg_h = 3.4 .*check the column's unit") as info:
        red("cg340", head + odd)
    assert "give the column unit" not in str(info.value)
    relabelled = [r.replace("h=0.340", "h=0.200", 1) for r in rows]
    with pytest.raises(InsufficientDataError, match=r"series 'h=0.200' holds points at cg 0.200, 0.340"):
        red("mislabel", head + relabelled)


def test_calibrated_airspeed_and_a_loading_sheet_per_series(tmp_path):
    """A test team logs KCAS and the pressure altitude: V_E from V_C by the ISA compressibility
    (the same V_C at sea level; at 10 000 ft 160 KCAS reads 0.4 % less; the inverse, written here
    independently, returns V_C to 1e-9). And each cg series has its own ballast: one loading sheet
    per series ([loading.series.NAME]), the shared keys above."""
    import numpy as np
    import pandas as pd

    from lab.static.points import eas_from_cas_m_s, isa_pressure_Pa, prepare_points, read_loading

    assert eas_from_cas_m_s(80.0, 0.0) == pytest.approx(80.0, rel=1e-12)
    ve = float(eas_from_cas_m_s(160 * 0.514444, 3048.0))
    assert ve / (160 * 0.514444) == pytest.approx(0.9960, abs=0.001)
    p, p0, a0 = float(isa_pressure_Pa(3048.0)), 101325.0, 340.294
    mach = ve / (a0 * np.sqrt(p / p0))
    qc = p * ((1 + 0.2 * mach**2) ** 3.5 - 1)
    assert a0 * np.sqrt(5 * ((qc / p0 + 1) ** (2 / 7) - 1)) == pytest.approx(160 * 0.514444, rel=1e-9)
    assert float(isa_pressure_Pa(3048.0)) == pytest.approx(69682.0, rel=2e-4)     # ISA at 10 000 ft
    sheet = tmp_path / "loading.toml"
    sheet.write_text("[loading]\nzero_fuel_mass_kg = 5800.0\nfuel_initial_kg = 700.0\nfuel_cg_h = 0.30\n"
                     "[loading.series.FWD]\nzero_fuel_cg_h = 0.20\n[loading.series.AFT]\nzero_fuel_cg_h = 0.34\n"
                     "zero_fuel_mass_kg = 5850.0\n")
    sheets = read_loading(sheet)
    assert set(sheets) == {"FWD", "AFT"}
    pts = pd.DataFrame({"series": ["FWD", "FWD", "AFT"], "fuel_used_kg": [0.0, 100.0, 50.0],
                        "V_cas_m_s": [70.0, 72.0, 74.0], "h_m": [3048.0] * 3, "elevator_rad": [-0.1, -0.09, -0.08]})
    got = prepare_points(pts, loading=sheets)
    assert got["cg_h"].tolist() == pytest.approx([(5800 * 0.20 + 700 * 0.30) / 6500, (5800 * 0.20 + 600 * 0.30) / 6400,
                                                  (5850 * 0.34 + 650 * 0.30) / 6500])
    assert got["V_eas_m_s"].tolist() == pytest.approx(list(eas_from_cas_m_s([70.0, 72.0, 74.0], 3048.0)))
    from lab.errors import ColumnMapError
    with pytest.raises(ColumnMapError, match="no \\[loading.series.<name>\\] for series MID"):
        prepare_points(pd.DataFrame({**pts.to_dict("list"), "series": ["FWD", "MID", "AFT"]}), loading=sheets)


def test_failed_points_are_said_on_the_console_grouped_by_reason(capsys):
    """A campaign's failed points reach the console, not only the report (review: six points below the
    stall printed nothing): one line per reason's head, with where it struck and its first full text."""
    from lab.cli import _print_failures

    fails = [{"cg_h": h, "speed_cas_m_s": 80 * 0.514444, "error": f"TrimError: trim failed ... Likely reason: below "
              f"stall speed: the trim needs C_L = 2.45 but the aircraft gives at most {m} (at alpha 19 deg)."}
             for h, m in ((0.2, 1.78), (0.27, 1.82))]
    fails.append({"cg_h": 0.34, "load_factor": 2.0, "error": "FlightConditionError: altitude out of range"})
    _print_failures(fails, "test point")
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "warning: 3 test point(s) failed and are not in the reduction:"
    assert out[1].startswith("  2 at 80 KCAS, h 0.200; 80 KCAS, h 0.270: below stall speed: the trim needs C_L = 2.45")
    assert out[2] == "  1 at h 0.340, n 2: FlightConditionError: altitude out of range"


def test_a_measured_table_in_the_wrong_units_is_refused_or_read(tmp_path, capsys):
    """Measured static tables as data systems give them (review of the --data paths):
    - a CAS log with one blank pressure altitude reduces, the point left out (it crashed drawing the
      stick-force curve: a finite speed with a NaN dynamic pressure);
    - a cg already a fraction but mapped as % is refused (it read h_n = 0.0037 with exit 0)."""
    import numpy as np
    import pandas as pd
    from scipy.optimize import brentq

    from lab.cli import main
    from lab.static.points import eas_from_cas_m_s

    d = pd.read_csv(EX / "jetstream_static_points.csv", comment="#")
    mp = (EX / "jetstream_static_points.map.toml").read_text()
    kt = 1852.0 / 3600.0
    h = d["Alt_ft"] * 0.3048
    d["CAS_kt"] = [brentq(lambda vc: eas_from_cas_m_s([vc], [hh])[0] - ve * kt, 10, 300) / kt
                   for ve, hh in zip(d["EAS_kt"], h)]
    cas = d.drop(columns="EAS_kt")
    cas.loc[4, "Alt_ft"] = np.nan
    cas.to_csv(tmp_path / "cas.csv", index=False)
    (tmp_path / "cas.toml").write_text(mp.replace('V_eas_m_s = { column = "EAS_kt", unit = "kt" }',
                                                  'V_cas_m_s = { column = "CAS_kt", unit = "kt" }'))
    geo = str(EX / "jetstream_geometry.toml")
    assert main(["static", "--data", str(tmp_path / "cas.csv"), "--aircraft-geometry", geo, "--column-map",
                 str(tmp_path / "cas.toml"), "--out", str(tmp_path / "r1")]) == 0
    out = capsys.readouterr().out
    assert "1 of 27 points have no C_L" in out and (tmp_path / "r1" / "stick_force_vs_speed.png").exists()
    frac = d.assign(CG_pctMAC=d["CG_pctMAC"] / 100.0)
    frac.to_csv(tmp_path / "frac.csv", index=False)
    assert main(["static", "--data", str(tmp_path / "frac.csv"), "--aircraft-geometry", geo, "--column-map",
                 str(EX / "jetstream_static_points.map.toml"), "--out", str(tmp_path / "r2")]) == 2
    assert "a fraction read as % MAC" in capsys.readouterr().err



def test_an_incidence_in_degrees_read_as_radians_is_refused():
    """A manoeuvre table's α in degrees mapped as radians (4-10 'rad') gave n/α 0.148 g/rad and moved the
    MIL-F-8785C cg limits without a word; past 0.8 rad it is one clear error now."""
    import pandas as pd

    from lab.errors import RecordError
    from lab.static.points import _check_plausible_units

    with pytest.raises(RecordError, match="alpha_rad reaches 10.26 rad .*degrees read as radians"):
        _check_plausible_units(pd.DataFrame({"alpha_rad": [4.1, 10.26]}))
    _check_plausible_units(pd.DataFrame({"alpha_rad": [0.07, 0.18]}))       # radians: accepted


def test_a_column_map_gives_the_tab_test_flag(tmp_path):
    """tab_variant, a documented point-table column, maps through a column map as a true/false text column
    (it was refused as 'unknown canonical channel'); "yes"/"no" text is read as the flag, not as True for any
    non-empty string (pandas 3 reads text as its str dtype)."""
    import pandas as pd

    from lab.static.points import read_points

    d = pd.read_csv(EX / "jetstream_static_points.csv", comment="#")
    d["Retrim"] = ["no"] * (len(d) - 3) + ["yes"] * 3
    d.to_csv(tmp_path / "tv.csv", index=False)
    (tmp_path / "tv.toml").write_text((EX / "jetstream_static_points.map.toml").read_text()
                                      + '\ntab_variant = { column = "Retrim" }\n')
    pts = read_points(tmp_path / "tv.csv", tmp_path / "tv.toml")
    assert pts["tab_variant"].dtype == bool and list(pts["tab_variant"]) == [False] * (len(d) - 3) + [True] * 3


def test_a_blank_series_label_among_named_ones_is_said_as_such(tmp_path):
    """A blank cell in the series column names the point, not a series 'h=0.200' of one point (which was
    then refused as 'fly more test speeds at this cg')."""
    import pandas as pd

    from lab.errors import InsufficientDataError
    from lab.static.points import read_points

    d = pd.read_csv(EX / "jetstream_static_points.csv", comment="#")
    d.loc[2, "Config"] = None
    d.to_csv(tmp_path / "b.csv", index=False)
    with pytest.raises(InsufficientDataError, match=r"point\(s\) \[3\] .* have no series label while the others"):
        read_points(tmp_path / "b.csv", EX / "jetstream_static_points.map.toml")


def test_a_column_map_gives_the_windup_instrument(tmp_path):
    """windup_time_s, the documented instrument column of a wind-up table, maps through a column map with a
    time unit (it was refused as an unknown channel); a unit that is not a time is one clear error."""
    import numpy as np
    import pandas as pd

    from lab.errors import ColumnMapError
    from lab.static.points import read_point_columns

    d = pd.read_csv(EX / "jetstream_static_points.csv", comment="#")
    d["T_ms"] = np.arange(len(d)) * 1500.0
    d.to_csv(tmp_path / "w.csv", index=False)
    base = (EX / "jetstream_static_points.map.toml").read_text()
    (tmp_path / "w.toml").write_text(base + '\nwindup_time_s = { column = "T_ms", unit = "ms" }\n')
    f = read_point_columns(tmp_path / "w.csv", tmp_path / "w.toml")
    assert f["windup_time_s"].to_numpy() == pytest.approx(1.5 * np.arange(len(d)))
    (tmp_path / "bad.toml").write_text(base + '\nwindup_time_s = { column = "T_ms", unit = "deg" }\n')
    with pytest.raises(ColumnMapError, match="not a time unit"):
        read_point_columns(tmp_path / "w.csv", tmp_path / "bad.toml")
