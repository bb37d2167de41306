"""The mode-identification flight test end to end on real JSBSim flights (short ones)."""
import json

import pytest

from lab import units as U
from lab.cli import main
from lab.errors import FlightConditionError
from lab.modes import ModesPlan, run_modes


def test_plan_validation():
    with pytest.raises(FlightConditionError, match="unknown mode"):
        ModesPlan("c172p", 1000.0, 50.0, modes=("tumble",))
    with pytest.raises(FlightConditionError, match="unknown noise level 'heavy'"):
        ModesPlan("c172p", 1000.0, 50.0, noise="heavy")
    with pytest.raises(FlightConditionError, match="unknown method"):
        ModesPlan("c172p", 1000.0, 50.0, methods=("guess",))
    with pytest.raises(FlightConditionError, match="V_cas_m_s must be positive"):
        ModesPlan("c172p", 1000.0, -5.0)


def test_737_yaw_damper_is_detected_and_not_called_an_identification_error():
    out = run_modes(ModesPlan("737", 30000 * U.FT_TO_M, 280 * U.KT_TO_M_S, modes=("dutch_roll",),
                              methods=("modal",), sweeps=False))
    (mt,) = out.tests
    # after the rudder doublet ends the pilot's rudder is fixed, yet the surface keeps moving
    assert mt.control_activity["rudder"]["active"]
    assert mt.control_activity["elevator"]["active"] is False
    assert "yaw damper" in mt.truth_mismatch_expected and "not an identification error" in mt.truth_mismatch_expected
    assert out.control_system["yaw_damper_declared"] and "rudder" in out.control_system["surfaces_active"]
    d = out.to_dict()["modes"][0]
    assert d["truth_mismatch_expected"] and d["identified"]["wn_rad_s"] > 0


def test_modes_command_json_shape(tmp_path, capsys):
    code = main(["modes", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "100",
                 "--modes", "roll,spiral", "--methods", "modal,output_error", "--no-sweeps",
                 "--out", str(tmp_path / "r"), "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    roll, spiral = d["modes"]
    assert roll["name"] == "roll" and spiral["name"] == "spiral"
    for key in ("time_constant_s", "time_constant_ci95", "method"):
        assert key in roll["identified"]
    assert roll["truth"]["time_constant_s"] > 0
    assert "eigenvalue_1_s" in spiral["identified"] and "eigenvalue_ci95" in spiral["identified"]
    assert spiral["truth"]["eigenvalue_1_s"] < 0          # the c172p's spiral is stable at this condition
    # the trim's facet of the α tables (the c172p's 100 KCAS trim, α +0.0067 rad, is between 0 and
    # 1 deg); noise-free the roll's and the spiral's α stay within 0.0067 of the trim's but for the
    # pulse's transient, so a few per cent at most are off
    for m in (roll, spiral):
        f = m["truth"]["facet"]
        assert f["facet_rad"] == [0.0, 0.0175] and f["on_breakpoint"] is False
        assert f["alpha_trim_rad"] == pytest.approx(0.0067, abs=0.0005)
        assert 0.0 < f["alpha_rms_rad"] < 0.005 and f["fraction_off"] < 0.05
    assert (tmp_path / "r" / "results.json").exists()
    # bad input: one clear line and exit code 2
    assert main(["modes", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "100",
                 "--modes", "roll,wobble", "--out", str(tmp_path / "x")]) == 2
    assert "unknown mode(s) wobble" in capsys.readouterr().err
    assert main(["modes", "--aircraft", "nosuchplane", "--altitude-ft", "4000", "--speed-kcas", "100",
                 "--out", str(tmp_path / "y")]) == 2


def _coarse_jetstream_root(tmp_path, monkeypatch):
    """A copy of the lab's JSBSim root whose jetstream has the propeller tables it had before
    this lab made them fine (governor J 0.1 x C_P 0.025, C_T and C_P J 0.1 x 5 deg)."""
    import shutil

    import lab.aircraft_design.jetstream as js
    from lab.paths import lab_models_root

    root = tmp_path / "models"
    shutil.copytree(lab_models_root(), root)
    with monkeypatch.context() as m:
        m.setattr(js, "GOVERNOR_TABLE_J", tuple(round(0.1 * i, 1) for i in range(26)))
        m.setattr(js, "GOVERNOR_TABLE_CP", tuple(round(0.025 * i, 3) for i in range(25)))
        m.setattr(js, "PROP_TABLE_J", tuple(round(0.1 * i, 1) for i in range(41)))
        m.setattr(js, "PROP_TABLE_BETA_STEP_DEG", 5.0)
        js.write_files(root=root)
    return root


def test_truth_neighbourhood_finds_a_faceted_phugoid(c172p, tmp_path, monkeypatch):
    """A tabulated propeller governor makes thrust piecewise linear in speed and the
    linearisation's phugoid a facet's. With the jetstream's old coarse tables, at 160 KCAS ±3 %
    the phugoid read (measured) ω_n 0.1092, 0.1119, 0.1045 rad/s and ζ 0.116, 0.0755, 0.109:
    curvatures +4.5 % and −0.037 against the limits 1 % and 0.01. With the shipped fine tables
    (measured) ω_n 0.1136, 0.1100, 0.1061 rad/s and ζ 0.0864, 0.0905, 0.0946: curvatures +0.12 %
    and −0.00002; every other jetstream and c172p mode below a tenth of the limits (c172p
    phugoid ω_n −0.06 %, ζ −0.00002). The fine phugoid is held to a quarter of the limits: its
    tables still have facets, five times smaller."""
    from lab.flight.aircraft import Aircraft
    from lab.modes.campaign import (TRUTH_CURVATURE_LIMITS, mode_truth_dict, neighbourhood_note,
                                    truth_neighbourhood)
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition, trim

    from conftest import C172_COND

    jet_cond = FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=160 * U.KT_TO_M_S)
    coarse_root = _coarse_jetstream_root(tmp_path, monkeypatch)
    monkeypatch.setenv("FLIGHTLAB_MODELS_ROOT", str(coarse_root))
    coarse = Aircraft.load("jetstream")
    monkeypatch.delenv("FLIGHTLAB_MODELS_ROOT")
    assert coarse.info.xml_path.is_relative_to(coarse_root)
    jet = Aircraft.load("jetstream")
    assert not jet.info.xml_path.is_relative_to(coarse_root)
    for ac, cond in ((coarse, jet_cond), (jet, jet_cond), (c172p, C172_COND)):
        ac.set_sim_rate(480)
        trim(ac, cond)
        at = {k: mode_truth_dict(m) for k, m in linearise(ac.fdm).mode_truth().items()}
        nb = truth_neighbourhood(ac, cond, at)
        assert set(nb) == set(at)
        for mode, row in nb.items():
            assert row["V_cas_m_s"] == pytest.approx([0.97 * cond.V_cas_m_s, cond.V_cas_m_s, 1.03 * cond.V_cas_m_s])
            share = 0.25 if (ac is jet and mode == "phugoid") else 0.1
            if ac is coarse and mode == "phugoid":
                assert not row["smooth"]
                assert row["curvature"]["wn_rad_s"] > 2 * TRUTH_CURVATURE_LIMITS["wn_rad_s"][1]
                assert row["curvature"]["zeta"] < -2 * TRUTH_CURVATURE_LIMITS["zeta"][1]
                assert "not smooth" in neighbourhood_note(row) and "155.2" in neighbourhood_note(row)
            else:
                assert row["smooth"], (ac.info.xml_path, mode, row)
                assert all(abs(c) < share * TRUTH_CURVATURE_LIMITS[q][1] for q, c in row["curvature"].items()), (
                    ac.info.xml_path, mode, row["curvature"])
                assert neighbourhood_note(row) is None
    assert "note" in truth_neighbourhood(c172p, FlightCondition(4000 * U.FT_TO_M, mach=0.15), {})
    # a neighbour below the stall (the c172p trims at 47 KCAS at 4000 ft, not at 45): a note, no rows
    slow = truth_neighbourhood(c172p, FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=47 * U.KT_TO_M_S), {"phugoid": {}})
    assert set(slow) == {"note"} and "45.59 KCAS" in slow["note"]


def test_noise_free_c172p_modes_match_the_linearisation():
    """Issue 6's noise-free accuracy, on the fast modes of one aircraft (the benchmark covers the
    rest): short period and Dutch roll ω_n within 2 % and ζ within 0.02, roll time constant within
    5 %, by the modal and the output-error methods (the issue's tolerances, unchanged)."""
    out = run_modes(ModesPlan("c172p", 4000 * U.FT_TO_M, 100 * U.KT_TO_M_S,
                              modes=("short_period", "dutch_roll", "roll"), sweeps=False,
                              methods=("modal", "equation_error", "output_error")))
    for mt in out.tests:
        assert mt.truth_mismatch_expected is None
        assert mt.truth["neighbourhood"]["smooth"] and mt.truth["neighbourhood"]["note"] is None
        for method in ("modal", "output_error"):
            err = mt.errors[method]
            if mt.mode == "roll":
                assert abs(err["time_constant_rel_error"]) < 0.05, (mt.mode, method, err)
            else:
                assert abs(err["wn_rel_error"]) < 0.02, (mt.mode, method, err)
                assert abs(err["zeta_error"]) < 0.02, (mt.mode, method, err)
    # the flying-qualities levels (MIL-F-8785C, Class I from the mass, Category B): the c172p's
    # modes are well inside Level 1, so the identified levels are the truth's and decided; the
    # short period's n/alpha from output error's [w, q] model within 2 % of the truth model's
    # steady state (measured +0.9 %; the 2 % is the noise-free omega_n tolerance, n/alpha
    # coming from the same derivatives)
    fq = out.flying_qualities
    assert (fq["mil_class"], fq["category"]) == ("I", "B")
    for row in fq["modes"]:
        assert row["level"] == row["truth_level"] == 1 and row["decided"], row
    sp = next(r for r in fq["modes"] if r["mode"] == "short_period")
    na, tna = sp["n_alpha"]["n_alpha_g_per_rad"], sp["truth_n_alpha"]["n_alpha_g_per_rad"]
    assert sp["n_alpha"]["method"].startswith("output_error") and abs(na / tna - 1) < 0.02, (na, tna)
    assert sp["quantities"]["cap_1_s2_g"]["value"] == pytest.approx(sp["quantities"]["wn_rad_s"]["value"] ** 2 / na)


def test_control_activity_ignores_the_input_and_sensor_noise_but_not_a_damper():
    import numpy as np

    from lab.modes import control_activity
    from lab.records import FlightRecord
    from lab.signals import Doublet

    t = np.arange(0, 15, 1 / 60)
    rng = np.random.default_rng(1)
    dbl = Doublet(np.radians(2.0), start_s=1.0, width_s=0.8)
    noise = lambda: 0.0005 * rng.standard_normal(t.size)      # the 'light' potentiometer noise [rad]
    damper = np.where(t > 2.6, np.radians(0.3) * np.exp(-(t - 2.6) / 3) * np.sin(2.4 * t), 0.0)
    rec = FlightRecord.from_arrays(t, rudder_rad=0.01 + dbl(t) + noise() + damper,
                                   elevator_rad=-0.03 + noise(), aileron_rad=noise())
    info = {"input_end_s": 2.6, "inputs": [dict(channel="rudder", **dbl.describe())]}
    act = control_activity(rec, info)
    assert act["rudder"]["active"] and not act["elevator"]["active"] and not act["aileron"]["active"]
    quiet = FlightRecord.from_arrays(t, rudder_rad=0.01 + dbl(t) + noise(), elevator_rad=noise(), aileron_rad=noise())
    assert not any(a["active"] for a in control_activity(quiet, info).values())
    # a small input recorded slowly (the commuter's 0.45 deg spiral pulse at 10 Hz): the half-second
    # averages of the other surfaces' noise are past the ratio to the input, but not past their own
    # noise floor; a damper of 0.05 deg rms still is
    from lab.modes.campaign import CONTROL_ACTIVITY_RATIO
    from lab.signals import Pulse

    t10 = np.arange(0, 120, 0.1)
    pulse = Pulse(np.radians(0.45), start_s=1.0, width_s=1.5)
    n10 = lambda: 0.0005 * rng.standard_normal(t10.size)
    info10 = {"input_end_s": 2.5, "inputs": [dict(channel="aileron", **pulse.describe())]}
    small = FlightRecord.from_arrays(t10, aileron_rad=pulse(t10) + n10(), elevator_rad=-0.03 + n10(), rudder_rad=n10())
    act = control_activity(small, info10)
    assert act["elevator"]["ratio"] > CONTROL_ACTIVITY_RATIO and not any(a["active"] for a in act.values()), act
    yd = np.where(t10 > 2.5, np.radians(0.07) * np.sin(0.9 * t10), 0.0)
    damped = FlightRecord.from_arrays(t10, aileron_rad=pulse(t10) + n10(), elevator_rad=-0.03 + n10(), rudder_rad=n10() + yd)
    act = control_activity(damped, info10)
    assert act["rudder"]["active"] and not act["elevator"]["active"], act


def test_control_activity_leaves_a_pilot_hold_to_the_pilot():
    """The phugoid flown wings level: the hold's aileron moves after the input (as a damper's
    rudder would) but is the pilot's, so it is reported held and not active, and the rudder of the
    same record still shows a damper (measured: before this, every held c172p phugoid was flagged
    truth_mismatch_expected and left unjudged by the benchmark)."""
    import numpy as np

    from lab.modes import control_activity
    from lab.records import FlightRecord
    from lab.signals import Pulse

    t = np.arange(0, 60, 1 / 10)
    pulse = Pulse(np.radians(-3.0), start_s=1.0, width_s=2.0)
    wander = np.where(t > 3.5, np.radians(1.0) * np.sin(0.7 * t), 0.0)
    rec = FlightRecord.from_arrays(t, elevator_rad=-0.02 + pulse(t), aileron_rad=wander, rudder_rad=wander)
    info = {"input_end_s": 3.0, "inputs": [dict(channel="elevator", **pulse.describe())]}
    free = control_activity(rec, info)
    assert free["aileron"]["active"] and "held_by" not in free["aileron"]
    held = control_activity(rec, {**info, "holds": [{"name": "WingsLevelHold", "channel": "aileron"}]})
    assert not held["aileron"]["active"] and held["aileron"]["held_by"] == "WingsLevelHold"
    assert held["aileron"]["rms_deg"] == free["aileron"]["rms_deg"]
    assert held["rudder"]["active"] and not held["elevator"]["active"]


def test_control_activity_reads_the_terms_of_repeated_inputs():
    # the turbulence variant of the short period is a sum of five 3-2-1-1s: their amplitude and
    # start are in the terms (measured: a c172p flown with it was flagged as having a control
    # system, and its short period left unjudged, before the terms were read)
    import numpy as np

    from lab.flight.excite import manoeuvre
    from lab.modes import control_activity
    from lab.records import FlightRecord

    man = manoeuvre("short_period", "light", turbulent=True)
    t = np.arange(0, man.duration_s, 1 / 60)
    rng = np.random.default_rng(2)
    rec = FlightRecord.from_arrays(t, elevator_rad=-0.02 + man.inputs[0].signal(t) + 0.0005 * rng.standard_normal(t.size))
    act = control_activity(rec, man.to_dict())
    assert not act["elevator"]["active"] and act["elevator"]["ratio"] < 0.01


def test_a_control_system_counts_on_its_own_axis_only():
    """The 737's yaw damper moves the rudder through its phugoid records in turbulence; the
    longitudinal model (the truth's) holds no rudder, so the phugoid stays judged. The lateral
    modes are flagged by the rudder, or by a declared damper; an elevator that moves by itself
    flags the longitudinal modes only."""
    from lab.modes.campaign import truth_mismatch_expected

    rudder = {"elevator": {"active": False}, "aileron": {"active": False}, "rudder": {"active": True}}
    assert truth_mismatch_expected("phugoid", rudder) is None
    assert truth_mismatch_expected("short_period", rudder, declared_damper=True) is None
    for mode in ("dutch_roll", "roll", "spiral"):
        assert "yaw damper acts" in truth_mismatch_expected(mode, rudder)
    quiet = {k: {"active": False} for k in rudder}
    assert truth_mismatch_expected("dutch_roll", quiet, declared_damper=True).startswith("the aircraft has a yaw damper")
    assert truth_mismatch_expected("dutch_roll", quiet) is None
    elevator = {**quiet, "elevator": {"active": True}}
    assert "the elevator moves without a pilot input" in truth_mismatch_expected("phugoid", elevator)
    assert truth_mismatch_expected("roll", elevator) is None


def test_truth_at_the_speed_the_record_flew():
    """The truth interpolated to the record's mean airspeed over the segment: exact for a
    quadratic through the neighbourhood's three points, clipped at its edges, and a note only when
    the change exceeds a fifth of the curvature limit (λ: 0.001 1/s)."""
    import numpy as np

    from lab.modes.campaign import truth_at_record_speed
    from lab.records import FlightRecord

    row = {"V_cas_m_s": [80.0, 82.5, 85.0], "eigenvalue_1_s": [0.0032, 0.0017, 0.0004],
           "curvature": {"eigenvalue_1_s": 0.0}}
    t = np.arange(0.0, 100.0, 0.5)
    v = np.where(t < 50.0, 82.5, 84.5)      # trim speed, then 2 m/s fast in the segment
    rec = FlightRecord.from_arrays(t, V_cas_m_s=v)
    c = np.polyfit(row["V_cas_m_s"], row["eigenvalue_1_s"], 2)
    got = truth_at_record_speed(row, rec, {"start_s": 50.0, "end_s": 99.5})
    assert got["V_cas_m_s"] == pytest.approx(84.5) and got["departure"] == pytest.approx(2.0 / 82.5)
    assert got["eigenvalue_1_s"] == pytest.approx(np.polyval(c, 84.5), abs=1e-12)
    assert "the truth there reads eigenvalue_1_s" in got["note"] and "The judged truth is the trim's" in got["note"] and "free-response" in got["note"]
    whole = truth_at_record_speed(row, rec)              # no segment: the whole record, 83.5 m/s
    assert whole["V_cas_m_s"] == pytest.approx(83.5) and whole["note"] is None       # change -0.0006 < 0.001
    fast = truth_at_record_speed(row, FlightRecord.from_arrays(t, V_cas_m_s=np.full(t.size, 90.0)))
    assert fast["eigenvalue_1_s"] == pytest.approx(0.0004) and "(the neighbourhood's edge)" in fast["note"]
    assert truth_at_record_speed({"note": "no neighbourhood"}, rec) is None
    assert truth_at_record_speed(row, FlightRecord.from_arrays(t, q_rad_s=np.zeros(t.size))) is None


def test_a_modes_flights_do_not_depend_on_the_other_modes_flown():
    """Each mode's noise and gust streams come from its place in MODES, not in the plan: the roll
    flown alone with seed 11 is the roll of a run that also flies the short period (the same
    record to the last sample: the same JSBSim flight from the same seeds)."""
    import numpy as np

    plan = dict(noise="light", seed=11, sweeps=False, methods=("modal",))
    alone = run_modes(ModesPlan("c172p", 4000 * U.FT_TO_M, 100 * U.KT_TO_M_S, modes=("roll",), **plan))
    both = run_modes(ModesPlan("c172p", 4000 * U.FT_TO_M, 100 * U.KT_TO_M_S, modes=("short_period", "roll"), **plan))
    a = alone.tests[0].record
    b = next(mt for mt in both.tests if mt.mode == "roll").record
    for ch in ("p_rad_s", "phi_rad", "aileron_rad"):
        np.testing.assert_array_equal(np.asarray(a[ch]), np.asarray(b[ch]))


def test_record_facet_counts_the_samples_off_the_trims_facet():
    """The trim's facet is the breakpoints either side of its α; the samples of the α flown beyond
    them are counted (here a sine of 0.02 rad about −0.005 rad, breakpoints at 0 and −0.035: the
    fraction above 0 is asin(0.25)'s share, 41.96 %, to the sampling's 0.5 %)."""
    import math

    import numpy as np

    from lab.modes.campaign import alpha_facet, record_facet

    bp = (-0.07, -0.035, 0.0, 0.035)
    assert alpha_facet(bp, -0.005) == (-0.035, 0.0)
    assert alpha_facet(bp, 0.0) == (0.0, 0.035) == alpha_facet(bp, -1e-7)   # on a breakpoint: the facet above
    assert alpha_facet(bp, 0.05) == (0.035, None) and alpha_facet(bp, -0.1) == (None, -0.07)
    assert alpha_facet(bp, math.nan) is None
    t = np.arange(0.0, 100.0, 0.01)
    alpha = -0.005 + 0.02 * np.sin(2 * np.pi * 0.1 * t)
    got = record_facet(bp, -0.005, alpha)
    expect = 0.5 - np.arcsin(0.25) / np.pi
    assert got["facet_rad"] == [-0.035, 0.0] and got["on_breakpoint"] is False
    assert got["fraction_off"] == pytest.approx(expect, abs=0.005)
    assert got["alpha_rms_rad"] == pytest.approx(0.02 / np.sqrt(2), rel=1e-3)
    on = record_facet(bp, 0.0, alpha + 0.005)             # the same sine about a breakpoint: half below it
    assert on["on_breakpoint"] is True and on["fraction_off"] == pytest.approx(0.5, abs=0.005)
    assert record_facet((), -0.005, alpha) is None and record_facet(bp, -0.005, None) is None
    assert record_facet(bp, math.nan, alpha) is None
    json.dumps(got)


def test_the_facet_is_the_alpha_flown_not_the_vanes():
    """The share off the facet is of the α the aircraft flew, the record before the instruments.
    The campaign's measured record is the one the instruments give when applied in flight (their
    own seed), and at the moderate level the vane's noise and 0.003 rad bias put more samples off
    (the pa28 at 90 KCAS, trimmed 0.0048 rad below a breakpoint; an 8 s doublet record)."""
    import numpy as np

    from lab.flight.aircraft import Aircraft
    from lab.flight.fly import Turbulence, fly
    from lab.flight.trim import FlightCondition, trim
    from lab.modes.campaign import MODE_SIM_RATE_HZ, NOISE_LEVELS, _fly, record_facet
    from lab.sensors import MeasurementModel
    from lab.signals import Doublet

    ac = Aircraft.load("pa28")
    ac.set_sim_rate(MODE_SIM_RATE_HZ)
    cond = FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=90 * U.KT_TO_M_S)

    class Man:
        inputs = [("elevator", Doublet(0.02, start_s=1.0, width_s=1.0))]
        duration_s = 8.0
        holds = ()

    preset, turb = NOISE_LEVELS["moderate"]
    seq = np.random.SeedSequence(5)
    rec, alpha = _fly(ac, cond, Man, 60.0, preset, turb, seq, true_alpha=True)
    seed = int(seq.generate_state(1)[0])
    tr = trim(ac, cond)
    inflight = fly(ac, tr, Man.inputs, Man.duration_s, rate_hz=60.0, turbulence=Turbulence.level(turb),
                   measurement=MeasurementModel.preset(preset, seed=seed), seed=seed, freeze_fuel=True)
    np.testing.assert_array_equal(np.asarray(rec["alpha_rad"]), np.asarray(inflight["alpha_rad"]))
    vane = np.asarray(rec["alpha_rad"])
    assert not np.allclose(vane, alpha, atol=1e-4)
    bp, a_e = ac.alpha_breakpoints_rad, float(tr.state["alpha_rad"])
    flown, measured = record_facet(bp, a_e, alpha), record_facet(bp, a_e, vane)
    assert flown["facet_rad"] == [-0.035, 0.0]
    assert measured["fraction_off"] > flown["fraction_off"] > 0.05
