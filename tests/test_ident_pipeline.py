"""identify_mode and `flightlab identify` on real JSBSim flights and on foreign CSV records."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from lab.cli import main
from lab.errors import FlightLabError, InsufficientDataError, MissingChannelsError
from lab.flight.excite import manoeuvre
from lab.flight.fly import fly
from lab.flight.trim import trim
from lab.ident.pipeline import compare_with_truth, identify_mode, moving_inputs, record_operating_point
from lab.records import ColumnMap, FlightRecord, write_foreign
from lab.units import KT_TO_M_S

from conftest import C172_COND


@pytest.fixture(scope="module")
def dutch_roll_flight():
    from lab.flight.aircraft import Aircraft

    ac = Aircraft.load("c172p")
    tr = trim(ac, C172_COND)
    man = manoeuvre("dutch_roll", "light", amplitude_deg=2.0)
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=60)
    return man, rec


def test_methods_agree_on_a_flown_dutch_roll(dutch_roll_flight):
    man, rec = dutch_roll_flight
    mi = identify_mode(rec, "dutch_roll")
    assert set(mi.estimates) == {"modal", "equation_error", "instrumental_variable", "output_error"}, mi.failures
    assert "frequency" not in mi.failures        # a doublet record: the frequency method is skipped, not failed
    assert moving_inputs(rec, ("xi", "zeta")) == ["zeta"]     # only the rudder moved
    wn = [e["wn_rad_s"] for e in mi.estimates.values()]
    zeta = [e["zeta"] for e in mi.estimates.values()]
    # the four methods fit the same noise-free flight: measured spread 0.5 % in wn and 0.006 in zeta
    # (the air-data equation error reads zeta +0.006 against the truth, modal and output error within
    # 0.001); 1 % / 0.01 leaves room for that but catches a method fitting the wrong root
    assert max(wn) / min(wn) - 1 < 0.01 and max(zeta) - min(zeta) < 0.01
    assert 2.2 < wn[0] < 2.7 and 0.1 < zeta[0] < 0.3       # the c172p's Dutch roll (jsbsim-notes: 2.44, 0.19)
    for e in mi.estimates.values():
        lo, hi = e["wn_ci95"]
        assert lo < e["wn_rad_s"] < hi
    assert mi.primary is mi.estimates["output_error"]
    assert mi.segment["start_s"] == pytest.approx(man.input_end_s, abs=0.02)
    # the uncertainty budget of the derivative methods: its linearised se is the Monte Carlo
    # one (2000 draws: ~1.6 % sampling error; measured within 2.5 % here), and the Dutch roll,
    # a yawing oscillation, owes its damping's uncertainty first to a yawing-moment derivative
    # (measured: n_r, whose exact knowledge would remove 56 % of the equation-error ζ variance)
    for meth in ("equation_error", "instrumental_variable", "output_error"):
        b = mi.estimates[meth]["uncertainty_budget"]
        assert b["wn_rad_s"]["linearised_se"] == pytest.approx(mi.estimates[meth]["wn_se"], rel=0.05), meth
        assert b["zeta"]["linearised_se"] == pytest.approx(mi.estimates[meth]["zeta_se"], rel=0.05), meth
    assert mi.estimates["equation_error"]["uncertainty_budget"]["zeta"]["terms"][0]["derivative"].startswith("n_")
    assert "uncertainty_budget" not in mi.estimates["modal"]
    assert "own instrument" not in mi.estimates["instrumental_variable"]["method"]


def test_short_period_speed_instruments_itself():
    """The short period's instrumental variables take u as its own instrument
    (lab.ident.pipeline.IV_OWN_INSTRUMENTS), and say so. On a noise-free doublet both forms of the
    estimator read the flight alike: measured ω_n within 0.001 %, ζ within 0.00002 of the plain
    instrumental variables' (7.1654 rad/s, 0.6050); bands 0.5 % / 0.005, far below the
    weak-instrument tails the change removes in turbulence (ζ 0.1-0.3), so that a change which
    broke the estimator's instruments would show."""
    from lab.flight.aircraft import Aircraft
    from lab.ident.equation_error import equation_error, find_mode

    ac = Aircraft.load("c172p")
    tr = trim(ac, C172_COND)
    man = manoeuvre("short_period", "light")
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=60)
    mi = identify_mode(rec, "short_period", methods=["instrumental_variable"])
    iv = mi.results["instrumental_variable"]
    assert iv.settings["iv_own_instruments"] == ["u"]
    assert "u its own instrument" in mi.estimates["instrumental_variable"]["method"]
    plain = equation_error(rec, states=list(iv.states), inputs=list(iv.model.inputs), translational="accelerometer",
                           window_s=iv.settings["window_s"], instruments="simulated",
                           operating_point=iv.settings["operating_point"])
    a, b = find_mode(iv.modes, "short_period"), find_mode(plain.modes, "short_period")
    assert a.wn_rad_s == pytest.approx(b.wn_rad_s, rel=0.005) and a.zeta == pytest.approx(b.zeta, abs=0.005)


def test_identify_a_foreign_csv_that_starts_mid_manoeuvre(dutch_roll_flight, tmp_path):
    man, rec = dutch_roll_flight
    ref = identify_mode(rec, "dutch_roll", methods=["modal"]).estimates["modal"]
    # a real record: starts during the doublet, carries a yaw-rate gyro offset and drift, foreign
    # names and units (deg, deg/s, kt, ft), and knows nothing of the input that was flown
    t0 = man.inputs[0].signal.start_s + 0.6
    frame = rec.segment(t0, rec.t_s[-1]).to_frame()
    t = frame.index.to_numpy()
    frame["r_rad_s"] = frame["r_rad_s"] + math.radians(0.3) + math.radians(0.02) * (t - t[0])
    seg = FlightRecord(frame, {"aircraft": "c172p"})
    cmap = ColumnMap.from_dict({"time": {"column": "TIME", "unit": "s"}, "channels": {
        "r_rad_s": {"column": "YAW_RATE", "unit": "deg/s"}, "p_rad_s": {"column": "ROLL_RATE", "unit": "deg/s"},
        "beta_rad": {"column": "AOS", "unit": "deg"}, "phi_rad": {"column": "BANK", "unit": "deg"},
        "v_m_s": {"column": "VB", "unit": "ft/s"}, "rudder_rad": {"column": "RUD", "unit": "deg"},
        "aileron_rad": {"column": "AIL", "unit": "deg"}, "V_tas_m_s": {"column": "TAS", "unit": "kt"}}})
    path = tmp_path / "flight_042.csv"
    write_foreign(seg, path, cmap)
    map_path = tmp_path / "map.toml"
    map_path.write_text('[time]\ncolumn = "TIME"\nunit = "s"\n[channels]\n'
                        'r_rad_s = { column = "YAW_RATE", unit = "deg/s" }\np_rad_s = { column = "ROLL_RATE", unit = "deg/s" }\n'
                        'beta_rad = { column = "AOS", unit = "deg" }\nphi_rad = { column = "BANK", unit = "deg" }\n'
                        'v_m_s = { column = "VB", unit = "ft/s" }\nrudder_rad = { column = "RUD", unit = "deg" }\n'
                        'aileron_rad = { column = "AIL", unit = "deg" }\nV_tas_m_s = { column = "TAS", unit = "kt" }\n')
    out = tmp_path / "out"
    code = main(["identify", str(path), "--mode", "dutch_roll", "--column-map", str(map_path),
                 "--start-s", str(man.input_end_s), "--end-s", str(rec.t_s[-1]), "--methods", "modal", "--out", str(out)])
    assert code == 0
    d = json.loads((out / "identify.json").read_text())
    # the user's record gets the figures a flight-test engineer reads first: its time history with
    # the fit overlaid, and the pole map (no truth: nothing to compare with)
    assert d["figures"] == ["dutch_roll_time_history.png", "pole_map.png"]
    for name in d["figures"]:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (out / name).stat().st_size > 20_000
    (m,) = d["modes"]
    est = m["identified"]
    # offset and drift are fitted with the modes, so the root matches the clean record's: 0.5 % / 0.005
    # (the same free response; the fit differs only by the added polynomial)
    assert est["wn_rad_s"] == pytest.approx(ref["wn_rad_s"], rel=0.005)
    assert est["zeta"] == pytest.approx(ref["zeta"], abs=0.005)
    # asked for its flying qualities: the c172p's Dutch roll (zeta 0.183 by the modal fit) is below
    # Table VI's 0.19 for Class I in Category A, so Level 2, and its chart is drawn
    out2 = tmp_path / "out-fq"
    assert main(["identify", str(path), "--mode", "dutch_roll", "--column-map", str(map_path),
                 "--start-s", str(man.input_end_s), "--methods", "modal", "--mil-class", "I",
                 "--flight-phase", "A", "--out", str(out2)]) == 0
    d2 = json.loads((out2 / "identify.json").read_text())
    (row,) = d2["flying_qualities"]["modes"]
    assert (row["mode"], row["level"], row["decided"]) == ("dutch_roll", 2, True), row
    assert "flying_qualities.png" in d2["figures"] and (out2 / "flying_qualities.png").stat().st_size > 20_000
    # a flight phase without a class is one clear error (exit 2), before any work
    assert main(["identify", str(path), "--mode", "dutch_roll", "--column-map", str(map_path),
                 "--flight-phase", "A"]) == 2


def test_records_that_cannot_support_the_mode(dutch_roll_flight, tmp_path, capsys):
    man, rec = dutch_roll_flight
    short = rec.segment(0.0, man.input_end_s + 1.0)
    with pytest.raises(InsufficientDataError, match="shorter than"):
        identify_mode(short, "dutch_roll", methods=["modal"])
    # no aileron or rudder channel at all
    frame = rec.to_frame()[["r_rad_s"]]
    with pytest.raises(MissingChannelsError):
        identify_mode(FlightRecord(frame, dict(rec.meta)), "roll", methods=["modal"])
    with pytest.raises(FlightLabError, match="unknown mode 'tumble'"):
        identify_mode(rec, "tumble")
    with pytest.raises(FlightLabError, match="unknown method"):
        identify_mode(rec, "dutch_roll", methods=["magic"])
    # the command line: a clear message and exit code 2
    path = rec.save(tmp_path / "dr.csv")
    assert main(["identify", str(path), "--mode", "phugoid"]) == 2
    err = capsys.readouterr().err
    assert "cannot identify the phugoid" in err and "dr.csv" in err
    assert main(["identify", str(tmp_path / "absent.csv"), "--mode", "roll"]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["identify", str(path), "--mode", "dutch_roll", "--trim-tas-kt", "-5"]) == 2
    assert "--trim-tas-kt -5.0 is not a test-point trim" in capsys.readouterr().err
    # a rudder doublet logged without input times is a lateral manoeuvre: no short period is read
    # from it (review: the modal fit gave 1.19 rad/s, ζ 0.61, against the c172p's 7.15 rad/s)
    bare = FlightRecord(rec.to_frame(), {"aircraft": "c172p"})
    with pytest.raises(InsufficientDataError, match="lateral manoeuvre"):
        identify_mode(bare, "short_period", methods=["modal"])
    # asked with the Dutch roll: that one is printed, the short period's failure said, exit code 4
    bare_path = bare.save(tmp_path / "dr_bare.csv")
    assert main(["identify", str(bare_path), "--mode", "dutch_roll,short_period", "--methods", "modal", "--json"]) == 4
    got = {m["name"]: m for m in json.loads(capsys.readouterr().out)["modes"]}
    assert got["dutch_roll"]["identified"]["wn_rad_s"] > 0 and got["short_period"]["identified"] is None
    assert "lateral manoeuvre" in got["short_period"]["failures"]["modal"]
    # a stabilised trim point given on the command line reaches the air-data equation error: the
    # record's own trim (its sidecar's, the default) gives the default estimate, another speed not
    from lab.ident.pipeline import record_operating_point

    op = record_operating_point(rec)
    own = identify_mode(rec, "dutch_roll", methods=["equation_error"]).estimates["equation_error"]
    for kt, same in ((op["V_tas_m_s"] / KT_TO_M_S, True), (1.1 * op["V_tas_m_s"] / KT_TO_M_S, False)):
        out = tmp_path / f"op{kt:.0f}"
        assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "equation_error", "--out", str(out),
                     "--trim-tas-kt", repr(kt), "--trim-alpha-deg", repr(math.degrees(op["alpha_rad"])),
                     "--trim-theta-deg", repr(math.degrees(op["theta_rad"]))]) == 0
        given = json.loads((out / "identify.json").read_text())["modes"][0]
        assert (given["identified"]["wn_rad_s"] == pytest.approx(own["wn_rad_s"], rel=1e-9)) is same
        # a trim speed 10 % off the record's own gets a note (a KCAS given for the TAS?); the record's none
        assert any("the trim true airspeed given" in n for n in given["notes"]) is not same


def test_identify_trim_rates_zero_reaches_the_operating_point(dutch_roll_flight, tmp_path, monkeypatch):
    """``flightlab identify --trim-rates-zero``: the test point was steady straight flight, so the
    operating point's body rates (the speed-scaled regressors' references) are zero, beside the
    other trim flags; without it none are given."""
    import lab.ident.pipeline as pipeline

    _, rec = dutch_roll_flight
    path = rec.save(tmp_path / "dr.csv")
    seen = []
    real = pipeline.identify_mode

    def spy(*a, **k):
        seen.append(k.get("operating_point"))
        return real(*a, **k)

    monkeypatch.setattr(pipeline, "identify_mode", spy)
    assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "equation_error", "--trim-rates-zero",
                 "--trim-theta-deg", "1.5"]) == 0
    assert seen[-1] == {"theta_rad": pytest.approx(math.radians(1.5)), "p_rad_s": 0.0, "q_rad_s": 0.0, "r_rad_s": 0.0}
    assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "equation_error"]) == 0
    assert seen[-1] is None


def test_the_reported_estimate_passes_over_output_error_that_identified_nothing():
    from lab.ident.pipeline import primary_method

    est = {"modal": {"wn_rad_s": 2.4}, "output_error": {"wn_rad_s": 2.5}}
    assert primary_method(est) == "output_error"
    est["output_error"]["parameters_identified"] = False       # its Fisher matrix was singular
    assert primary_method(est) == "modal"


def test_compare_with_truth_signs():
    osc = compare_with_truth("short_period", {"wn_rad_s": 7.07, "zeta": 0.6, "wn_ci95": [7.0, 7.1],
                                              "zeta_ci95": [0.55, 0.58]}, {"wn_rad_s": 7.0, "zeta": 0.61})
    assert osc["wn_rel_error"] == pytest.approx(0.01) and osc["zeta_error"] == pytest.approx(-0.01)
    assert osc["wn_covered"] is True and osc["zeta_covered"] is False
    roll = compare_with_truth("roll", {"time_constant_s": 0.15, "time_constant_ci95": None}, {"time_constant_s": 0.1})
    assert roll["time_constant_rel_error"] == pytest.approx(0.5) and roll["time_constant_covered"] is None
    sp = compare_with_truth("spiral", {"eigenvalue_1_s": 0.01, "eigenvalue_ci95": [0.0, 0.02]}, {"eigenvalue_1_s": -0.02})
    assert sp["eigenvalue_error_1_s"] == pytest.approx(0.03) and sp["eigenvalue_covered"] is False
    assert np.isfinite(sp["eigenvalue_error_1_s"])


def test_turbulent_records_report_the_air_data_equation_error(dutch_roll_flight):
    from lab.ident.pipeline import primary_method, record_turbulent

    man, rec = dutch_roll_flight
    assert not record_turbulent(rec)                  # flown in still air: meta["turbulence"] is None
    calm = identify_mode(rec, "dutch_roll", methods=["modal", "equation_error", "output_error"])
    assert not calm.turbulent and calm.primary is calm.estimates["output_error"]
    gusty = identify_mode(rec, "dutch_roll", methods=["modal", "equation_error", "output_error"], turbulent=True)
    assert gusty.turbulent and gusty.primary is gusty.estimates["equation_error"]
    assert "air-data" in gusty.primary["method"] and any("turbulence" in n for n in gusty.notes)
    # the equation-error window: from the modal fit in still air, from a first least-squares pass
    # (not the modal fit, unreliable in gusts) in turbulence; both about a quarter Dutch-roll period
    from lab.ident.pipeline import _ee_window, _named

    w_calm = calm.results["equation_error"].settings["window_s"]
    w_gusty = gusty.results["equation_error"].settings["window_s"]
    assert w_calm == pytest.approx(_ee_window("dutch_roll", calm.results["modal"].eigenvalue, rec), abs=1.5 / 60)
    pre_lam = _named(gusty.results["equation_error"], "dutch_roll").eigenvalue
    assert w_gusty == pytest.approx(_ee_window("dutch_roll", pre_lam, rec), abs=1.5 / 60)
    assert 0.3 < w_gusty <= 0.55
    full = identify_mode(rec, "dutch_roll", turbulent=True)
    assert full.primary is full.estimates["instrumental_variable"]
    assert "instrumental variables" in full.primary["method"]
    est = {m: {"eigenvalue_1_s": -0.01} for m in ("modal", "equation_error", "output_error")}
    assert primary_method(est, mode="spiral", turbulent=True) == "modal"
    # in still air too: the spiral is read from its free response first (PREFERENCE_BY_MODE)
    assert primary_method(est, mode="spiral") == "modal"
    assert primary_method({m: est[m] for m in ("equation_error", "output_error")}, mode="spiral") == "output_error"
    assert primary_method(est, mode="roll") == "output_error"
    assert record_turbulent(FlightRecord.from_arrays(rec.t_s[:3], meta={"turbulence": {"severity": 3}},
                                                     q_rad_s=np.zeros(3)))


def test_a_twins_lateral_model_holds_its_differential_propeller_speed():
    """The jetstream's yaw couples with its two propellers' speeds (their inflow parts with the yaw
    rate; the thrust difference yaws it back through the propellers' lag). A four-state lateral
    model reads a Dutch roll that moves with the rudder's amplitude (noise-free, 480 Hz: ζ −0.0022
    at 1.5°, −0.0010 at 3°); with dn = n_0 − n_1 in the model the amplitude no longer matters
    (+0.0009 at both) and ζ is within 0.0015 of the truth. Tolerances: 0.0005 between the two
    amplitudes (measured 0.00006 with dn, 0.0012 without); 0.0015 / 0.2 % against the truth
    (measured +0.0009 / −0.03 %)."""
    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition
    from lab.ident.pipeline import with_propeller_differential
    from lab.modes.campaign import MODE_SIM_RATE_HZ, mode_truth_dict

    ac = Aircraft.load("jetstream")
    ac.set_sim_rate(MODE_SIM_RATE_HZ)
    cond = FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=160 * U.KT_TO_M_S)
    trim(ac, cond)
    truth = mode_truth_dict(linearise(ac.fdm).mode_truth()["dutch_roll"])
    zeta = {}
    for amp in (1.5, 3.0):
        man = manoeuvre("dutch_roll", "commuter", turbulent=True, amplitude_deg=amp)
        rec = fly(ac, trim(ac, cond), man.inputs, man.duration_s, rate_hz=60, holds=man.holds, freeze_fuel=True)
        assert {"prop_speed_0_rad_s", "prop_speed_1_rad_s"} <= set(rec.channels)
        assert "prop_speed_diff_rad_s" in with_propeller_differential(rec)
        four = FlightRecord(rec.to_frame().drop(columns=["prop_speed_0_rad_s", "prop_speed_1_rad_s"]), rec.meta)
        for label, r in (("dn", rec), ("four", four)):
            mi = identify_mode(r, "dutch_roll", methods=["instrumental_variable"])
            assert ("dn" in mi.results["instrumental_variable"].states) == (label == "dn")
            err = compare_with_truth("dutch_roll", mi.estimates["instrumental_variable"], truth)
            zeta[label, amp] = err["zeta_error"]
            if label == "dn":
                assert any("differential propeller speed" in n for n in mi.notes)
                assert abs(err["zeta_error"]) < 0.0015 and abs(err["wn_rel_error"]) < 0.002, err
    assert abs(zeta["dn", 1.5] - zeta["dn", 3.0]) < 0.0005, zeta
    assert abs(zeta["four", 1.5] - zeta["four", 3.0]) > 0.0008, zeta      # the effect the state removes
    # a single-engine record gets no dn (the c172p: one propeller speed)
    c = Aircraft.load("c172p")
    rec1 = fly(c, trim(c, C172_COND), [], 1.0, rate_hz=30)
    assert "prop_speed_0_rad_s" in rec1 and "prop_speed_diff_rad_s" not in with_propeller_differential(rec1)


def test_a_foreign_record_without_input_times_finds_its_free_response(dutch_roll_flight):
    """A table that knows nothing of the input: the modal method starts its free response where
    the rudder last moved, not at the first sample (which is inside the doublet). On the c172p's
    noise-free doublet the detected end is the doublet's end to a sample, and the Dutch roll reads
    as from the lab record given that start (the same segment: the same fit). A
    record whose control moves to its end has no free response to detect (None)."""
    from lab.ident.pipeline import detected_input_end

    man, rec = dutch_roll_flight
    ref = identify_mode(rec, "dutch_roll", methods=["modal"]).estimates["modal"]
    t0 = man.inputs[0].signal.start_s + 0.6            # starts during the doublet
    bare = FlightRecord(rec.segment(t0, rec.t_s[-1]).to_frame(), {"aircraft": "c172p"})
    t_end, ch = detected_input_end(bare, "dutch_roll")
    assert ch == "rudder_rad" and abs(t_end - man.input_end_s) <= 1.5 / 60
    mi = identify_mode(bare, "dutch_roll", methods=["modal"])
    got = mi.estimates["modal"]
    # the same segment as the lab record given that start: the same fit (to rounding)
    same = identify_mode(rec, "dutch_roll", methods=["modal"], start_s=t_end).estimates["modal"]
    assert got["wn_rad_s"] == pytest.approx(same["wn_rad_s"], rel=1e-9)
    assert got["zeta"] == pytest.approx(same["zeta"], rel=1e-9)
    # and near the one from the input times: the surface, recorded as the mean over each row's
    # interval, still moves in the row at the command's end, so the detected start is a sample
    # later (and the order the BIC picks 7, not 8): measured 0.08 % / 0.0011
    assert got["wn_rad_s"] == pytest.approx(ref["wn_rad_s"], rel=5e-3)
    assert got["zeta"] == pytest.approx(ref["zeta"], abs=3e-3)
    assert any("no input times" in n and "rudder_rad last moved" in n for n in mi.notes)
    # a control still moving at the end: nothing detected
    frame = bare.to_frame()
    frame["rudder_rad"] = 0.01 * np.sin(2.0 * frame.index.to_numpy())
    assert detected_input_end(FlightRecord(frame, {"aircraft": "c172p"}), "dutch_roll") is None


def test_input_times_off_the_record_clock_and_a_degenerate_modal_fit(dutch_roll_flight, monkeypatch):
    """Two reviewed slips of a record brought back in. (1) A table re-timed to the logger's clock
    (t + 1234.5 s) with the lab's sidecar kept: its input times (the doublet at 1-3 s here) lie
    before its first sample, and the modal method had fitted from the record's start through the
    input (c172p short period 4.90 rad/s against 7.15). They are now left out with a note, the
    input found from the controls, and the estimate is the unshifted record's (to 1e-6: the same
    free response once the detected end is the flown one's, within a sample). (2) A free response
    that does not resolve the mode: a noise-free c172p short period at 40 Hz read from the first
    sample after the doublet had been reported as ω_n 9.7 rad/s [−63, 83]; an ω_n interval that
    reaches zero is now a failure with the reason, not an estimate."""
    _, rec = dutch_roll_flight
    frame = rec.to_frame()
    frame.index = frame.index + 1234.5
    shifted = FlightRecord(frame, dict(rec.meta))
    got = identify_mode(shifted, "dutch_roll", methods=["modal"])
    assert any("are not on its clock" in n for n in got.notes)
    plain = rec.to_frame()
    no_times = identify_mode(FlightRecord(plain, {k: v for k, v in rec.meta.items() if k != "inputs"}), "dutch_roll",
                             methods=["modal"])
    assert got.estimates["modal"]["wn_rad_s"] == pytest.approx(no_times.estimates["modal"]["wn_rad_s"], rel=1e-6)
    flown = identify_mode(rec, "dutch_roll", methods=["modal"]).estimates["modal"]
    assert got.estimates["modal"]["wn_rad_s"] == pytest.approx(flown["wn_rad_s"], rel=0.01)    # the flown record's
    assert got.estimates["modal"]["zeta"] == pytest.approx(flown["zeta"], abs=0.01)
    # a segment cut after the input keeps its clock: no note (review)
    cut = rec.segment(float(rec.t_s[0]) + 8.0, float(rec.t_s[-1]))
    assert not any("not on its clock" in n for n in identify_mode(cut, "dutch_roll", methods=["modal"]).notes)
    assert not any("not on its clock" in n for n in identify_mode(rec, "dutch_roll", methods=["modal"]).notes)

    # (2) the review's record was a CLI flight read a second after its doublet, where the noise-free
    # response has decayed; the fit it gave is stood in for here by the real fit's dict with the
    # review's interval, so that the rule is what is tested
    import lab.ident.pipeline as pipeline

    real = pipeline._modal

    class Degenerate:
        def __init__(self, est):
            self._est = est

        def __getattr__(self, name):
            return getattr(self._est, name)

        def to_dict(self):
            d = self._est.to_dict()
            d["identified"].update(wn_rad_s=9.705, wn_ci95=[-63.22, 82.64], zeta=0.812, zeta_ci95=[-1.294, 2.918])
            return d

    def degenerate(*a, **k):
        return Degenerate(real(*a, **k))

    monkeypatch.setattr(pipeline, "_modal", degenerate)
    with pytest.raises(InsufficientDataError, match=r"does not resolve the dutch_roll: ω_n 9.705 rad/s .* reaches zero"):
        identify_mode(rec, "dutch_roll", methods=["modal"])
    both = identify_mode(rec, "dutch_roll", methods=["modal", "equation_error"])
    assert "modal" not in both.estimates and "reaches zero" in both.failures["modal"]
    assert "modal" not in both.results          # nor drawn in the report as a fit
    assert "equation_error" in both.estimates


def test_a_segment_outside_the_record_is_one_clear_error(dutch_roll_flight, tmp_path, capsys):
    """Asked for times the record does not hold (another clock's, or past its end), identify says
    where the record runs instead of fitting something else (it had fitted the whole record)."""
    from lab.errors import RecordError

    man, rec = dutch_roll_flight
    t1 = float(rec.t_s[-1])
    for start, end in ((t1 + 10, t1 + 20), (-50.0, -40.0), (1.0, t1 + 30)):
        with pytest.raises(RecordError, match="outside the record: the record runs from t = 0 s to"):
            identify_mode(rec, "dutch_roll", methods=["modal"], start_s=start, end_s=end)
    path = rec.save(tmp_path / "dr.csv")
    assert main(["identify", str(path), "--mode", "dutch_roll", "--start-s", str(t1 + 10), "--end-s",
                 str(t1 + 20)]) == 2
    err = capsys.readouterr().err
    assert "--start-s" in err and "outside the record" in err and "Traceback" not in err


def test_a_jittered_record_is_resampled_on_the_command_line(dutch_roll_flight, tmp_path, capsys):
    """A logger's jitter (±20 % of the interval): equation error refuses the record and says how to
    resample it; with --resample-hz it runs (the same flight: within 1 % / 0.01 of the clean
    record's estimate, measured 0.04 % / 0.0001)."""
    man, rec = dutch_roll_flight
    frame = rec.to_frame()
    t = frame.index.to_numpy()
    jitter = 0.2 * (t[1] - t[0]) * np.random.default_rng(0).uniform(-1, 1, t.size)
    jitter[0] = 0.0
    frame.index = pd.Index(t + jitter, name="t_s")
    path = FlightRecord(frame, dict(rec.meta)).save(tmp_path / "jitter.csv")
    out = tmp_path / "out"
    args = ["identify", str(path), "--mode", "dutch_roll", "--methods", "equation_error", "--json"]
    assert main(args) == 2
    assert "--resample-hz" in capsys.readouterr().err
    assert main(args + ["--resample-hz", "60", "--out", str(out)]) == 0
    got = json.loads((out / "identify.json").read_text())["modes"][0]["identified"]
    ref = identify_mode(rec, "dutch_roll", methods=["equation_error"]).estimates["equation_error"]
    assert got["wn_rad_s"] == pytest.approx(ref["wn_rad_s"], rel=0.01)
    assert got["zeta"] == pytest.approx(ref["zeta"], abs=0.01)
    assert main(args + ["--resample-hz", "-1"]) == 2
    assert "--resample-hz must be a positive rate" in capsys.readouterr().err
    # above the record's own rate: said (interpolation hides the noise), not refused
    assert main(args + ["--resample-hz", "120"]) == 0
    assert "above the record's own" in json.loads(capsys.readouterr().out)["notes"][0]


def test_with_json_an_error_is_one_json_object_too(dutch_roll_flight, tmp_path, capsys):
    """A script reading --json gets the error as JSON on stdout (type, message, exit code) beside the
    message on stderr."""
    _, rec = dutch_roll_flight
    path = rec.save(tmp_path / "dr.csv")
    assert main(["identify", str(path), "--mode", "dutch_roll", "--start-s", "999", "--json"]) == 2
    out = capsys.readouterr()
    err = json.loads(out.out)["error"]
    assert err["type"] == "RecordError" and err["exit_code"] == 2 and "outside the record" in err["message"]
    assert "outside the record" in out.err


def test_a_foreign_record_s_gaps_in_the_control_do_not_hide_the_input(dutch_roll_flight):
    """Without input times the modal method finds where the rudder last moved; NaN samples in the
    rudder channel used to make it skip the channel and fit from the record's first sample,
    through the doublet, silently. Now the gaps are left out (the same start and root as the clean
    record's: 0.5 % / 0.005, the fit's tolerance elsewhere in this file), a rudder channel that is
    all NaN refuses the modal method (a typed error naming the channel), and a rudder that does not
    move takes the record as a free response, with a note."""
    man, rec = dutch_roll_flight
    frame = rec.to_frame()
    bare = FlightRecord(frame, {"aircraft": "c172p"})
    ref = identify_mode(bare, "dutch_roll", methods=["modal"])
    t = frame.index.to_numpy()
    gaps = frame.copy()
    k0 = int(np.searchsorted(t, man.inputs[0].signal.start_s + 0.2))
    gaps.iloc[k0:k0 + 16, gaps.columns.get_loc("rudder_rad")] = np.nan
    got = identify_mode(FlightRecord(gaps, {"aircraft": "c172p"}), "dutch_roll", methods=["modal"])
    assert got.segment["start_s"] == pytest.approx(ref.segment["start_s"], abs=1e-9)
    assert got.estimates["modal"]["wn_rad_s"] == pytest.approx(ref.estimates["modal"]["wn_rad_s"], rel=0.005)
    assert got.estimates["modal"]["zeta"] == pytest.approx(ref.estimates["modal"]["zeta"], abs=0.005)
    assert any("last moved" in n for n in got.notes)
    dead = frame.copy()
    dead["rudder_rad"] = np.nan
    dead["aileron_rad"] = np.nan
    with pytest.raises(MissingChannelsError, match="no usable rudder_rad or aileron_rad channel"):
        identify_mode(FlightRecord(dead, {"aircraft": "c172p"}), "dutch_roll", methods=["modal"])
    # the rudder still, the elevator making a 2-degree doublet: another axis's manoeuvre, refused
    # (a yaw damper's or a wing leveller's few tenths of a degree are not: OTHER_AXIS_INPUT_RAD)
    other = frame.copy()
    other["elevator_rad"] = other["rudder_rad"]
    other["rudder_rad"] = other["rudder_rad"].iloc[0]
    other["aileron_rad"] = other["aileron_rad"].iloc[0]
    with pytest.raises(InsufficientDataError, match=r"rudder_rad, aileron_rad do not move and its elevator_rad "
                                                    r"\(up to 2 deg\) does: a longitudinal manoeuvre"):
        identify_mode(FlightRecord(other, {"aircraft": "c172p"}), "dutch_roll", methods=["modal"])
    small = other.copy()
    small["elevator_rad"] = 0.1 * small["elevator_rad"]
    got = identify_mode(FlightRecord(small, {"aircraft": "c172p"}), "dutch_roll", methods=["modal"])
    assert any("do not move" in n for n in got.notes)
    free = frame[frame.index >= man.input_end_s + 0.5].copy()
    got = identify_mode(FlightRecord(free, {"aircraft": "c172p"}), "dutch_roll", methods=["modal"])
    assert any("do not move" in n and "whole record" in n for n in got.notes)
    assert got.estimates["modal"]["wn_rad_s"] == pytest.approx(ref.estimates["modal"]["wn_rad_s"], rel=0.02)


def test_a_segment_that_holds_the_input_bounds_every_method(dutch_roll_flight):
    """start_s before the input selects the segment for every method: equation error fits the
    segment alone (the same numbers as the record cut there; it used to fit from the record's first
    sample, through whatever was flown before) and the modal method fits the free response after
    the input (it used to fit from start_s, through the doublet). The record before the segment
    carries a rudder offset the aircraft never answered (a different manoeuvre, or a bad channel)."""
    man, rec = dutch_roll_flight
    t_in = man.inputs[0].signal.start_s
    frame = rec.to_frame()
    t = frame.index.to_numpy()
    frame.loc[t < t_in - 0.5, "rudder_rad"] += 0.02
    bare = FlightRecord(frame, {"aircraft": "c172p"})
    op = record_operating_point(rec)
    start = t_in - 0.4
    got = identify_mode(bare, "dutch_roll", methods=["modal", "equation_error"], start_s=start, operating_point=op)
    cut = identify_mode(bare.segment(start, float(t[-1])), "dutch_roll", methods=["equation_error"], operating_point=op)
    assert got.estimates["equation_error"]["wn_rad_s"] == pytest.approx(cut.estimates["equation_error"]["wn_rad_s"],
                                                                        rel=1e-9)
    whole = identify_mode(bare, "dutch_roll", methods=["equation_error"], operating_point=op)
    assert whole.estimates["equation_error"]["wn_rad_s"] != pytest.approx(got.estimates["equation_error"]["wn_rad_s"],
                                                                          rel=1e-6)
    clean = identify_mode(FlightRecord(rec.to_frame(), {"aircraft": "c172p"}), "dutch_roll", methods=["modal"])
    assert got.segment["start_s"] == pytest.approx(clean.segment["start_s"], abs=1e-9)
    assert got.estimates["modal"]["wn_rad_s"] == pytest.approx(clean.estimates["modal"]["wn_rad_s"], rel=1e-9)
    assert any("holds the input" in n for n in got.notes)
    # a lab record (input times in its meta): the same rule
    lab = identify_mode(rec, "dutch_roll", methods=["modal"], start_s=start)
    assert lab.segment["start_s"] == pytest.approx(man.input_end_s, abs=0.02)
    # start_s inside the input: not a segment that holds it; the derivative methods keep the record
    # from its start (a sliver of the input made their regressors collinear in review)
    inside = identify_mode(rec, "dutch_roll", methods=["equation_error"], start_s=man.input_end_s - 0.1)
    assert "equation_error" in inside.estimates and any("inside the input" in n for n in inside.notes)
    # start_s after the input: the free response alone for the modal method; the derivative
    # methods still see the input, from the record's start (said in a note)
    after = identify_mode(rec, "dutch_roll", methods=["modal", "equation_error"], start_s=man.input_end_s + 0.5)
    assert after.segment["start_s"] == pytest.approx(man.input_end_s + 0.5, abs=0.02)
    assert "equation_error" in after.estimates and any("use the record from its start" in n for n in after.notes)


def test_body_velocities_are_made_from_the_air_data(dutch_roll_flight):
    """A flight-test record has the true airspeed and the vanes' α, β, not u, v, w: the derivative
    methods make the air-relative body velocities from them (the same numbers as the simulator's
    own u, v, w, which are air-relative: ω_n within 1e-6, the float noise of the round trip), and
    say so; without β there is no v and the lateral model's error names it."""
    from lab.ident.pipeline import with_body_velocities

    _, rec = dutch_roll_flight
    own = identify_mode(rec, "dutch_roll", methods=["equation_error"]).estimates["equation_error"]
    bare = FlightRecord(rec.to_frame().drop(columns=["u_m_s", "v_m_s", "w_m_s"]), dict(rec.meta))
    got = identify_mode(bare, "dutch_roll", methods=["equation_error"])
    assert got.estimates["equation_error"]["wn_rad_s"] == pytest.approx(own["wn_rad_s"], rel=1e-6)
    assert got.estimates["equation_error"]["zeta"] == pytest.approx(own["zeta"], abs=1e-6)
    assert any("made from the air data" in n for n in got.notes)
    made, note = with_body_velocities(bare)
    for c in ("u_m_s", "v_m_s", "w_m_s"):
        np.testing.assert_allclose(made[c], rec[c], atol=1e-9)
    assert with_body_velocities(rec) == (rec, None)       # nothing missing: nothing made
    no_beta = FlightRecord(bare.to_frame().drop(columns=["beta_rad"]), dict(rec.meta))
    made, note = with_body_velocities(no_beta)
    assert "v_m_s" not in made and "u_m_s" in made and "beta_rad" not in note
    with pytest.raises(MissingChannelsError, match="v_m_s"):
        identify_mode(no_beta, "dutch_roll", methods=["equation_error"])


def test_nan_air_data_carries_into_the_made_velocities_and_the_failure_says_so(dutch_roll_flight):
    """A vane that drops three samples: u, v, w are still made (NaN where β is NaN), the note names
    the source channel and its count, and the derivative methods fail on the NaN with the hint to
    bridge it, not with "the record lacks v_m_s" (which contradicted the note, in review); bridged
    (``fill_gaps``), the same record identifies the Dutch roll."""
    from lab.ident.pipeline import with_body_velocities

    _, rec = dutch_roll_flight
    frame = rec.to_frame().drop(columns=["u_m_s", "v_m_s", "w_m_s"])
    frame.loc[frame.index[[200, 201, 450]], "beta_rad"] = np.nan
    holed = FlightRecord(frame, dict(rec.meta))
    made, note = with_body_velocities(holed)
    assert int(np.sum(np.isnan(np.asarray(made["v_m_s"], float)))) == 3
    assert int(np.sum(np.isnan(np.asarray(made["u_m_s"], float)))) == 3
    assert "beta_rad (3)" in note and "--fill-gaps-s" in note
    got = identify_mode(holed, "dutch_roll", methods=["modal", "equation_error"])
    why = got.failures["equation_error"]
    assert "NaN" in why and "--fill-gaps-s" in why and "lacks" not in why
    assert "modal" in got.estimates                    # the modal method drops the three samples
    # a vane that failed for the whole record: left out as if not logged, said (in review the modal
    # method said its segment held 0 samples, and equation error blamed the velocities it made)
    dead = rec.to_frame().drop(columns=["u_m_s", "v_m_s", "w_m_s"])
    dead["beta_rad"] = np.nan
    got_dead = identify_mode(FlightRecord(dead, dict(rec.meta)), "dutch_roll", methods=["modal", "equation_error"])
    assert any(n.startswith("beta_rad holds no finite sample") for n in got_dead.notes)
    assert "modal" in got_dead.estimates and "lacks alpha_rad" not in got_dead.failures.get("equation_error", "")
    assert "beta_rad" in got_dead.failures["equation_error"]
    # instrumental variables without the side accelerometer: the failure names it (review: it had
    # said only "(ax, az / ay)")
    no_ay = rec.to_frame().drop(columns=[c for c in ("ay_m_s2", "ny") if c in rec.channels])
    got_ay = identify_mode(FlightRecord(no_ay, dict(rec.meta)), "dutch_roll",
                           methods=["equation_error", "instrumental_variable"])
    assert "equation_error" in got_ay.estimates          # by differentiated velocities
    assert "lacks (or holds NaN in) ay_m_s2" in got_ay.failures["instrumental_variable"]
    # equation error only the start of what was asked: its reason is theirs (it had ended at "which failed: ")
    only_oe = identify_mode(holed, "dutch_roll", methods=["modal", "output_error", "instrumental_variable"])
    for m in ("output_error", "instrumental_variable"):
        assert only_oe.failures[m].startswith(f"{m.replace('_', ' ')} starts from equation error, which failed: ")
        assert "NaN" in only_oe.failures[m] and "--fill-gaps-s" in only_oe.failures[m]
    bridged, filled = holed.fill_gaps(0.1)
    assert filled == {"beta_rad": 3}
    ok = identify_mode(bridged, "dutch_roll", methods=["equation_error"])
    assert "equation_error" in ok.estimates


def test_a_flipped_axis_or_a_wrong_unit_fails_the_compatibility_check(dutch_roll_flight):
    """A column map's sign or unit mistake is caught before the derivative methods read it as wrong
    derivatives with tight intervals (a flipped ay read the Dutch roll's ζ 0.088 against 0.183 in
    review): ay flipped, p logged in deg/s but read as rad/s, az in g read as m/s². The modal
    method, which a sign or a scale does not move, still runs; the check can be skipped."""
    from lab.ident.compatibility import compatibility_problems

    _, rec = dutch_roll_flight
    assert compatibility_problems(rec, "lateral") == [] and compatibility_problems(rec, "longitudinal") == []
    for col, factor, what in (("ay_m_s2", -1.0, "ay_m_s2 rises with v_m_s"),
                              ("p_rad_s", math.degrees(1.0), "made from p_rad_s"),
                              ("r_rad_s", -1.0, "made from r_rad_s"),
                              ("beta_rad", math.degrees(1.0), "looks like degrees read as radians"),
                              ("rudder_rad", math.degrees(1.0), "rudder_rad reaches"),
                              ("elevator_rad", math.degrees(1.0), "elevator_rad reaches"),
                              ("az_m_s2", 1.0 / 9.80665, "a load factor in g read as m/s²"),
                              ("az_m_s2", 9.80665, "m/s² read as g")):
        frame = rec.to_frame()
        frame[col] = frame[col] * factor
        bad = FlightRecord(frame, dict(rec.meta))
        axes = "longitudinal" if col in ("az_m_s2", "elevator_rad") else "lateral"
        assert any(what in p for p in compatibility_problems(bad, axes)), (col, compatibility_problems(bad, axes))
    # a flipped yaw gyro in a record without the heading: the side velocity's kinematics catch it
    frame = rec.to_frame().drop(columns=["psi_rad"])
    frame["r_rad_s"] = -frame["r_rad_s"]
    got_r = compatibility_problems(FlightRecord(frame, dict(rec.meta)), "lateral")
    assert any(p.startswith("d(v_m_s)/dt is -") and "side-force kinematics" in p for p in got_r), got_r
    assert compatibility_problems(FlightRecord(rec.to_frame().drop(columns=["psi_rad"]), dict(rec.meta)),
                                  "lateral") == []
    # another axis's channel in degrees does not refuse this axis's models (review)
    frame = rec.to_frame()
    frame["rudder_rad"] = np.degrees(frame["rudder_rad"])
    assert compatibility_problems(FlightRecord(frame, dict(rec.meta)), "longitudinal") == []
    # a good record sampled coarsely passes: the attitude's derivative and the body rates go through
    # the same filter (a noise-free c172p short period at 10 Hz had read θ̇ 1.25 times q, in review)
    coarse = rec.to_frame().iloc[::6]
    coarse_rec = FlightRecord(coarse, {k: v for k, v in rec.meta.items() if k != "sample_rate_hz"})
    assert coarse_rec.sample_rate_hz == pytest.approx(10.0)
    assert compatibility_problems(coarse_rec, "lateral") == [] and compatibility_problems(coarse_rec, "longitudinal") == []
    frame = rec.to_frame()
    frame["ay_m_s2"] = -frame["ay_m_s2"]
    bad = FlightRecord(frame, dict(rec.meta))
    got = identify_mode(bad, "dutch_roll", methods=["modal", "equation_error", "output_error"])
    assert set(got.estimates) == {"modal"}
    assert "data-compatibility" in got.failures["equation_error"] and "looks flipped" in got.failures["output_error"]
    assert "equation_error" in identify_mode(bad, "dutch_roll", methods=["equation_error"],
                                             check_compatibility=False).estimates


def test_a_turbulent_record_that_does_not_say_so_gets_a_hint(dutch_roll_flight, c172p):
    """A foreign record has no sidecar to say it was flown in turbulence, and is taken as still
    air, which picks the methods that do not treat the gusts (in review: output error read the
    Dutch roll's ζ 0.313 against 0.183). The rates of the axis the manoeuvre does not excite say
    so: a note. A still-air record, or one whose sidecar says, gets none. (The threshold's
    margins, measured on 72 campaign records: still air at most 0.0038 rad/s, light turbulence at
    least 0.015, against 0.007.)"""
    from lab.flight.fly import Turbulence
    from lab.ident.pipeline import turbulence_hint

    man, rec = dutch_roll_flight
    assert turbulence_hint(FlightRecord(rec.to_frame(), {}), "dutch_roll") is None
    tr = trim(c172p, C172_COND)
    gusty = fly(c172p, tr, man.inputs, man.duration_s, rate_hz=60, turbulence=Turbulence.level("light"), seed=4)
    assert turbulence_hint(gusty, "dutch_roll") is None              # its sidecar says
    bare = FlightRecord(gusty.to_frame(), {"aircraft": "c172p"})
    hint = turbulence_hint(bare, "dutch_roll")
    assert hint and "q_rad_s" in hint and "--turbulent" in hint
    got = identify_mode(bare, "dutch_roll", methods=["modal"])
    assert hint in got.notes and not got.turbulent
    assert not any("does not say" in n for n in identify_mode(bare, "dutch_roll", methods=["modal"],
                                                              turbulent=True).notes)


def test_a_record_shorter_than_the_mode_s_period_cannot_support_it(c172p):
    """The phugoid asked of a short-period record (12 s): output error used to report a 25 s
    oscillation, ω_n 0.249 [0.18, 0.30], from it. Now a derivative method whose oscillation is longer
    than the record used is refused for it, and the command line exits 2."""
    tr = trim(c172p, C172_COND)
    man = manoeuvre("short_period", "light")
    rec = fly(c172p, tr, man.inputs, 12.0, rate_hz=60)
    with pytest.raises(InsufficientDataError, match="shorter than one period"):
        identify_mode(rec, "phugoid", methods=["equation_error", "output_error"])
    assert "output_error" in identify_mode(rec, "short_period", methods=["output_error"]).estimates   # its own mode


def test_methods_that_disagree_get_a_note():
    """Two estimates further apart than DISAGREEMENT_Z standard errors of their difference: a note
    naming both (in review a segment that held an unrelated held input read output error 5.45 rad/s
    beside the modal method's 7.19, silently); estimates within it, or without standard errors, none."""
    from lab.ident.pipeline import DISAGREEMENT_Z, disagreement_note

    est = {"modal": {"wn_rad_s": 7.19, "wn_se": 0.05, "zeta": 0.61, "zeta_se": 0.01},
           "output_error": {"wn_rad_s": 5.45, "wn_se": 0.3, "zeta": 0.88, "zeta_se": 0.1}}
    note = disagreement_note("short_period", est)
    assert note and "modal reads wn_rad_s 7.19" in note and "output error 5.45" in note
    near = {"modal": {"wn_rad_s": 7.19, "wn_se": 0.1}, "output_error": {"wn_rad_s": 7.19 + 0.9 * DISAGREEMENT_Z * 0.1 * 2 ** 0.5,
                                                                       "wn_se": 0.1}}
    assert disagreement_note("short_period", near) is None
    assert disagreement_note("roll", {"modal": {"time_constant_s": 0.1}, "output_error": {"time_constant_s": 0.5}}) is None
    # a noise-free flight's methods read 1 % apart with standard errors of a tenth of that: 14 of them,
    # but under DISAGREEMENT_FLOOR, so no note (review: the note told users to distrust good results)
    close = {"equation_error": {"wn_rad_s": 7.170, "wn_se": 0.0047}, "output_error": {"wn_rad_s": 7.252, "wn_se": 0.0035}}
    assert disagreement_note("short_period", close) is None


def test_whole_millisecond_time_stamps_are_a_uniform_record(dutch_roll_flight):
    """A 60 Hz logger stamping whole milliseconds writes intervals of 16 and 17 ms: equation error
    took that for jitter and refused the record. The stamps fit a uniform grid within their
    resolution, so the record is read at the grid's interval (the same estimate as the exact
    stamps': ω_n within 1e-4, the stamps' rounding moving the trim window by a sample at most);
    real jitter is still refused."""
    from lab.ident.equation_error import quantised_uniform_dt

    _, rec = dutch_roll_flight
    frame = rec.to_frame()
    t = frame.index.to_numpy()
    ms = frame.copy()
    ms.index = pd.Index(np.round(t * 1000.0) / 1000.0, name="t_s")
    assert quantised_uniform_dt(ms.index.to_numpy()) == pytest.approx(1 / 60, rel=1e-6)
    want = identify_mode(rec, "dutch_roll", methods=["equation_error"]).estimates["equation_error"]
    got = identify_mode(FlightRecord(ms, dict(rec.meta)), "dutch_roll", methods=["equation_error"])
    assert got.estimates["equation_error"]["wn_rad_s"] == pytest.approx(want["wn_rad_s"], rel=1e-4)
    jitter = t + 0.3 * (t[1] - t[0]) * np.random.default_rng(1).uniform(-1, 1, t.size)
    assert quantised_uniform_dt(np.sort(jitter)) is None


def test_a_record_the_modal_method_finds_too_noisy_warns_the_derivative_methods(dutch_roll_flight):
    """Sensor noise three times each lateral channel's own spread: the modal method refuses the
    record (signal-to-noise 1.2 against 3), least squares still reports (ω_n 1.8 against 2.4: noise
    in its regressors biases it low, past its interval) and now carries a note saying why not to
    trust it."""
    _, rec = dutch_roll_flight
    frame = rec.to_frame()
    rng = np.random.default_rng(0)
    for c in ("p_rad_s", "r_rad_s", "phi_rad", "beta_rad", "v_m_s", "ay_m_s2"):
        frame[c] = frame[c] + 3.0 * np.std(frame[c]) * rng.standard_normal(len(frame))
    got = identify_mode(FlightRecord(frame, dict(rec.meta)), "dutch_roll", methods=["modal", "equation_error"])
    assert "too noisy" in got.failures["modal"] and "equation_error" in got.estimates
    assert any("found the record too noisy" in n and "biases least squares" in n for n in got.notes)


def test_short_gaps_are_bridged_on_request(dutch_roll_flight, tmp_path, capsys):
    """NaN samples in a state channel stop the derivative methods (one clear error that names
    --fill-gaps-s); --fill-gaps-s bridges gaps up to S seconds by linear interpolation and says how
    many samples it filled. Three missing yaw-rate samples at 60 Hz: the estimate moves by less than
    0.2 % (a smooth signal over 67 ms); a gap longer than S is left, and still refused."""
    _, rec = dutch_roll_flight
    frame = rec.to_frame()
    k = len(frame) // 3
    frame.iloc[k:k + 3, frame.columns.get_loc("r_rad_s")] = np.nan
    gappy = FlightRecord(frame, dict(rec.meta))
    filled, n = gappy.fill_gaps(0.1)
    assert n == {"r_rad_s": 3} and np.all(np.isfinite(filled["r_rad_s"]))
    assert gappy.fill_gaps(0.05)[1] == {}                 # 4 intervals of 1/60 s: a 0.067 s gap
    path = gappy.save(tmp_path / "gappy.csv")
    args = ["identify", str(path), "--mode", "dutch_roll", "--methods", "equation_error", "--json"]
    assert main(args) == 2
    assert "--fill-gaps-s" in json.loads(capsys.readouterr().out)["error"]["message"]
    assert main(args + ["--fill-gaps-s", "0.1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["gaps_filled"] == {"max_gap_s": 0.1, "samples": {"r_rad_s": 3}}
    want = identify_mode(rec, "dutch_roll", methods=["equation_error"]).estimates["equation_error"]
    assert doc["modes"][0]["identified"]["wn_rad_s"] == pytest.approx(want["wn_rad_s"], rel=0.002)
    assert main(args + ["--fill-gaps-s", "-1"]) == 2


def test_identify_keeps_the_error_type_and_every_method_s_reason(dutch_roll_flight, tmp_path, capsys):
    """A mode no method can identify: the JSON error keeps the first method's type (not a bare
    FlightLabError) and the message lists each method's reason; an --out that is a file, or that
    cannot be made, is one clear error before any work (it was a traceback)."""
    _, rec = dutch_roll_flight
    frame = rec.to_frame().drop(columns=["ax_m_s2", "ay_m_s2", "az_m_s2", "v_m_s", "beta_rad"])
    path = FlightRecord(frame, dict(rec.meta)).save(tmp_path / "dr.csv")
    assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "equation_error,output_error",
                 "--json"]) == 2
    out = capsys.readouterr()
    err = json.loads(out.out)["error"]
    assert err["type"] == "MissingChannelsError", err
    # a result says what its numbers are
    assert main(["identify", str(rec.save(tmp_path / "ok.csv")), "--mode", "dutch_roll", "--methods", "modal",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["conventions"]["units"]["wn_rad_s"] == "rad/s" and "95 %" in doc["conventions"]["ci95"]
    assert doc["sample_rate_hz"] == 60.0
    assert "equation_error:" in err["message"] and "output_error:" in err["message"]
    full = rec.save(tmp_path / "full.csv")
    afile = tmp_path / "afile.txt"
    afile.write_text("x")
    for bad, why in ((afile, "is a file, not a directory"), (afile / "sub", "cannot be made")):
        assert main(["identify", str(full), "--mode", "dutch_roll", "--methods", "modal", "--out", str(bad)]) == 2
        assert why in capsys.readouterr().err


def test_a_spiral_read_from_a_large_bank_gets_a_note():
    """The still-air spiral's root moves with the bank it is read from (second-order terms in a
    near-cancellation): past SPIRAL_SMALL_BANK_RAD the result says so; below it, nothing."""
    from lab.ident.pipeline import SPIRAL_SMALL_BANK_RAD

    t = np.arange(0, 90, 0.1)
    meta = {"inputs": [{"channel": "aileron_rad", "kind": "pulse", "amplitude": 0.05, "start_s": 1.0,
                        "width_s": 1.0}]}
    for bank_deg, noted in ((3.0, False), (12.0, True)):
        phi = np.where(t >= 2.0, np.radians(bank_deg) * np.exp(-0.02 * np.clip(t - 2.0, 0, None)), 0.0) + 0.01
        rec = FlightRecord.from_arrays(t, meta=meta, phi_rad=phi)
        out = identify_mode(rec, "spiral", methods=["modal"])
        notes = [n for n in out.notes if "read from a bank" in n]
        assert bool(notes) is noted, (bank_deg, out.notes)
        assert out.estimates["modal"]["eigenvalue_1_s"] == pytest.approx(-0.02, rel=1e-3)
    assert f"{math.degrees(SPIRAL_SMALL_BANK_RAD):.0f}°" in notes[0] and "12°" in notes[0]


def test_an_output_directory_that_is_a_file_is_refused_before_the_flights(tmp_path, capsys):
    """--out given as a file: one clear error before any flight (it was a traceback after the
    flights, their work lost); and any file the lab cannot write is one line, exit 2."""
    afile = tmp_path / "afile.txt"
    afile.write_text("x")
    for argv in (["fly", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "100", "--out", str(afile)],
                 ["modes", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "100", "--out", str(afile)],
                 ["replay", "--out", str(afile)]):
        assert main(argv) == 2, argv
        assert "is a file, not a directory" in capsys.readouterr().err


def test_the_cli_restated_error_keeps_the_type_and_what_it_carries():
    """identify restates a method's error with the record's name: the type and its attributes stay."""
    from lab.cli import _same_kind
    from lab.errors import MissingChannelsError, TrimError

    e = TrimError("no trim", condition={"V_cas_m_s": 40.0}, residuals={"udot": 0.3}, reason="below stall")
    new = _same_kind(e, "cannot identify: no trim")
    assert type(new) is TrimError and str(new) == "cannot identify: no trim"
    assert new.condition == {"V_cas_m_s": 40.0} and new.residuals == {"udot": 0.3} and new.reason == "below stall"
    m = MissingChannelsError("lacks q", missing=["q_rad_s"])
    m.failures = {"modal": "no q"}
    new = _same_kind(m, "cannot identify the short_period: lacks q")
    assert isinstance(new, MissingChannelsError) and new.missing == ("q_rad_s",) and new.failures == {"modal": "no q"}


def test_the_turbulent_phugoid_axial_row_regresses_theta():
    """In turbulence the phugoid's least squares (the model with the height state) regresses θ in
    the axial-force row, and the note gives its coefficient and t. The pa28 (piston engine: its
    thrust lags the speed, which the truth's truncated engine states fold into A[u,theta] −9.675
    against −g cos θ_e −9.806), light turbulence, the campaign's record of seed 1000: the
    coefficient is positive (the total less negative than −g) with t ≥ 2 (measured +0.189,
    t 3.6). The trim's pitch rate (with the gyro's offset) is q's reference."""
    import numpy as np

    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.excite import aircraft_class, manoeuvre
    from lab.flight.trim import FlightCondition, trim
    from lab.modes.campaign import MODE_SIM_RATE_HZ, NOISE_LEVELS, RECORD_RATE_HZ, _fly

    ac = Aircraft.load("pa28")
    ac.set_sim_rate(MODE_SIM_RATE_HZ)
    cond = FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=90 * U.KT_TO_M_S)
    trim(ac, cond)
    man = manoeuvre("phugoid", aircraft_class(ac.mass_properties().mass_kg), turbulent=True)
    preset, turb = NOISE_LEVELS["light"]
    seq = np.random.SeedSequence(1000).spawn(10)[2]
    rec = _fly(ac, cond, man, RECORD_RATE_HZ["phugoid"], preset, turb, seq)
    ident = identify_mode(rec, "phugoid", methods=["equation_error"])
    res = ident.results["equation_error"]
    taken = [n for n in ident.notes if "axial-force row also regresses theta in the u row" in n]
    assert len(taken) == 1 and "h" in res.states
    k = list(res.parameter_names).index("A[u,theta]")
    t = res.parameters[k] / np.sqrt(res.covariance[k, k])
    assert res.parameters[k] > 0 and t >= 2.0
    assert f"t = {t:+.2g}" in taken[0]
    assert abs(res.trim["q_rad_s"]) < 1e-3 and "gyro offset" in res.settings["trim"]
    # a record where the fit with θ in the row fails (collinear, say) keeps the plain model, said
    import lab.ident.pipeline as pipeline
    from lab.errors import InsufficientDataError

    real = pipeline.equation_error

    def refuse_row_regressors(*a, **k):
        if k.get("row_regressors"):
            raise InsufficientDataError("regressors collinear (test)")
        return real(*a, **k)

    pipeline.equation_error = refuse_row_regressors
    try:
        plain = identify_mode(rec, "phugoid", methods=["equation_error"])
    finally:
        pipeline.equation_error = real
    assert "A[u,theta]" not in plain.results["equation_error"].parameter_names
    assert any("with theta in it the fit failed (regressors collinear (test))" in n for n in plain.notes)
    assert "equation_error" in plain.estimates


def test_a_table_s_surfaces_are_point_samples_read_linear_between_them():
    """A lab record's surfaces are interval means (held over the row), a data system's are point
    samples: the derivative methods read a table's linear between samples. The c172p's 2° doublet
    of instantaneous steps, flown noise-free at 120 Hz and taken every fourth row at each of the four
    phases (a 30 Hz point-sampled table): output error's mean ω_n over the phases is within 0.5 %
    of the record flown at 30 Hz read as interval means (measured −0.04 %; with the hold +0.85 %, and
    +2.8 % with light instrumentation: half a sample late on average), and the hold's mean error
    is at least 0.5 % above it (so the test fails if the table is read with the hold)."""
    from lab.flight.aircraft import Aircraft
    from lab.errors import RecordError
    from lab.flight.fly import Input
    from lab.ident.pipeline import record_surface_hold
    from lab.signals import Doublet

    ac = Aircraft.load("c172p")
    doublet = [Input("elevator", Doublet(math.radians(2.0), start_s=2.0, width_s=0.5))]
    rec = fly(ac, trim(ac, C172_COND), doublet, 10.0, rate_hz=120)
    flown = fly(ac, trim(ac, C172_COND), doublet, 10.0, rate_hz=30)
    assert record_surface_hold(flown) == ("zoh", "interval_mean")
    assert record_surface_hold(FlightRecord(flown.to_frame(), {})) == ("linear", "point")
    assert record_surface_hold(FlightRecord(flown.to_frame(), {"surface_sampling": "point"}))[0] == "linear"
    with pytest.raises(RecordError, match="interval means or point samples"):
        record_surface_hold(FlightRecord(flown.to_frame(), {"surface_sampling": "mean"}))
    ref = identify_mode(flown, "short_period", methods=["output_error"]).estimates["output_error"]["wn_rad_s"]
    err = {}
    for how in ("point", "interval_mean"):
        wn = [identify_mode(FlightRecord(rec.to_frame().iloc[k::4], {"surface_sampling": how}), "short_period",
                            methods=["output_error"]).estimates["output_error"]["wn_rad_s"] for k in range(4)]
        err[how] = float(np.mean(wn)) / ref - 1.0
    assert abs(err["point"]) < 0.005, err
    assert err["interval_mean"] > err["point"] + 0.005, err
    got = identify_mode(FlightRecord(rec.to_frame().iloc[::4], {}), "short_period", methods=["output_error"])
    assert any("point samples, linear between samples" in n for n in got.notes)
    # a map that left the pitch rate out: the modal method fits α alone, and says so
    no_q = identify_mode(FlightRecord(rec.to_frame().drop(columns=["q_rad_s"]), dict(rec.meta)), "short_period",
                         methods=["modal"])
    assert any(n.startswith("q_rad_s not in the record: the modal method fits alpha_rad alone") for n in no_q.notes)


def test_a_data_system_s_table_its_map_slips_and_its_load_factors(dutch_roll_flight, tmp_path, capsys):
    """What review found on a logger's table (semicolons, two export lines above the header, time in
    ms): each slip of the map is one error that names the fix (pandas' "Expected 1 fields in line 3"
    alone did not; a time in ms read as s made a 0.06 Hz record); load factors without the
    accelerometers give the specific forces (az = −g0 nz), so the air-data form runs."""
    from lab.ident.pipeline import with_specific_forces
    from lab.units import G0_M_S2

    man, rec = dutch_roll_flight
    made, note = with_specific_forces(FlightRecord(rec.to_frame().drop(columns=["ax_m_s2", "ay_m_s2", "az_m_s2"]),
                                                   dict(rec.meta)))
    for n, a, sign in (("nx", "ax_m_s2", 1.0), ("ny", "ay_m_s2", 1.0), ("nz", "az_m_s2", -1.0)):
        np.testing.assert_allclose(made[a], sign * G0_M_S2 * np.asarray(rec[n], float))
    assert "az = −g0 nz" in note and with_specific_forces(rec) == (rec, None)
    f = rec.to_frame()
    t = f.index.to_numpy()
    table = pd.DataFrame({"Time_ms": np.round((t + 3725.0) * 1000.0).astype(np.int64),
                          "R": np.degrees(f["r_rad_s"]), "P": np.degrees(f["p_rad_s"]), "PHI": np.degrees(f["phi_rad"]),
                          "BETA": np.degrees(f["beta_rad"]), "RUD": np.degrees(f["rudder_rad"])})
    path = tmp_path / "fti.csv"
    with open(path, "w") as fh:
        fh.write("# FTI export\n# flight 42\n")
        table.to_csv(fh, sep=";", index=False)
    chans = ('[channels]\nr_rad_s = { column = "R", unit = "deg/s" }\np_rad_s = { column = "P", unit = "deg/s" }\n'
             'phi_rad = { column = "PHI", unit = "deg" }\nbeta_rad = { column = "BETA", unit = "deg" }\n'
             'rudder_rad = { column = "RUD", unit = "deg" }\n')
    cases = {"noskip": ('[time]\ncolumn = "Time_ms"\nunit = "ms"\n[source]\ndelimiter = ";"\n', "skiprows"),
             "nodelim": ('[time]\ncolumn = "Time_ms"\nunit = "ms"\n[source]\nskiprows = 2\n', "delimiter = ';'"),
             "seconds": ('[time]\ncolumn = "Time_ms"\nunit = "s"\n[source]\ndelimiter = ";"\nskiprows = 2\n',
                         "is the time's unit right")}
    for name, (head, fix) in cases.items():
        m = tmp_path / f"{name}.toml"
        m.write_text(head + chans)
        assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "modal", "--column-map", str(m)]) == 2
        err = capsys.readouterr().err
        assert fix in err and "Traceback" not in err, (name, err)
    assert main(["identify", str(path), "--mode", "dutch_roll", "--column-map", str(tmp_path / "absent.toml")]) == 2
    assert "docs/column-map.md" in capsys.readouterr().err
    good = tmp_path / "good.toml"
    good.write_text(cases["seconds"][0].replace('unit = "s"', 'unit = "ms"') + chans)
    assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "modal", "--column-map", str(good)]) == 0


def test_an_oscillatory_fit_that_resolves_nothing_is_a_failure_not_an_estimate():
    """Review: the c172p's Dutch roll from a sweep in light turbulence read ω_n 6.954 ± 6.5e+04 rad/s with
    ζ 10 (the fit's bound) and was counted as covering the truth."""
    from lab.errors import InsufficientDataError
    from lab.ident.pipeline import _refuse_unresolved_fit

    with pytest.raises(InsufficientDataError, match="on the fit's bound"):
        _refuse_unresolved_fit("dutch_roll", {"wn_rad_s": 6.954, "zeta": 10.0, "wn_ci95": [-6.5e4, 6.5e4]}, "the fit")
    with pytest.raises(InsufficientDataError, match="reaches zero"):
        _refuse_unresolved_fit("short_period", {"wn_rad_s": 5.0, "zeta": 0.4, "wn_ci95": [-1.0, 11.0]}, "the fit")
    # a resolved estimate, and the first-order modes, pass
    _refuse_unresolved_fit("dutch_roll", {"wn_rad_s": 2.44, "zeta": 0.18, "wn_ci95": [2.40, 2.48]}, "the fit")
    _refuse_unresolved_fit("roll", {"time_constant_s": 0.15}, "the fit")


def test_identify_writes_the_identified_model_for_flightlab_linear(dutch_roll_flight, tmp_path):
    """``identify --out`` writes the reported method's model as a linear-model file: read back by
    ``flightlab linear``, its Dutch roll is the one identify reported (to 1e-6: the same matrix), with
    the reduced-order approximations beside it. The modal method, which has no model, writes none."""
    from lab.linear.modelfile import read_model_file
    from lab.linear.modes import analyse
    from lab.linear.reduced import approximations

    _, rec = dutch_roll_flight
    path = tmp_path / "dr.csv"
    rec.save(path)
    out = tmp_path / "out"
    assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "equation_error,output_error",
                 "--out", str(out)]) == 0
    d = json.loads((out / "identify.json").read_text())
    assert d["models"] == {"dutch_roll": "dutch_roll_model.toml"}
    model, _ = read_model_file(out / "dutch_roll_model.toml")
    dr = analyse(model).mode("dutch_roll")
    est = d["modes"][0]["identified"]
    assert dr.wn_rad_s == pytest.approx(est["wn_rad_s"], rel=1e-6) and dr.zeta == pytest.approx(est["zeta"], abs=1e-6)
    assert {a.mode for a in approximations(model)} == {"roll", "spiral", "dutch_roll"}
    assert model.flight_condition["alpha_e"] != 0.0           # the trim incidence kept, for the stability axes
    out2 = tmp_path / "out-modal"
    assert main(["identify", str(path), "--mode", "dutch_roll", "--methods", "modal", "--out", str(out2)]) == 0
    assert json.loads((out2 / "identify.json").read_text())["models"] == {}
