"""Manoeuvres and records from real (short) JSBSim flights."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from lab import units as U
from lab.errors import SignalError
from lab.flight.batch import TestPoint, fly_point, run_batch
from lab.flight.fly import Input, SpeedHold, Turbulence, WingsLevelHold, fly
from lab.flight.trim import FlightCondition, trim
from lab.records import FlightRecord, read_foreign, write_foreign
from lab.sensors import MeasurementModel
from lab.signals import Doublet, Pulse, Step

from conftest import C172_COND


def test_positive_elevator_step_pitches_nose_down(c172p_trimmed):
    """Theory notes §1: positive eta (trailing edge down) gives a nose-down moment: q < 0."""
    ac, tr = c172p_trimmed
    rec = fly(ac, tr, [Input("elevator", Step(math.radians(1.0), start_s=0.5))], 2.0)
    t, q = rec.t_s, rec["q_rad_s"]
    assert np.all(np.abs(q[t < 0.5]) < 1e-5)
    assert q[(t > 0.8) & (t < 1.5)].mean() < -0.01  # measured about -0.03 rad/s
    # the surface moved by the asked amplitude, in Cook's sign, from its trim angle
    eta = rec["elevator_rad"]
    assert eta[-1] - eta[0] == pytest.approx(math.radians(1.0), rel=1e-6)


def test_aileron_and_rudder_signs(c172p_trimmed):
    """Positive xi gives a negative (left-wing-down) roll; positive zeta a negative (nose-left) yaw."""
    ac, tr = c172p_trimmed
    rec = fly(ac, tr, [Input("aileron", Step(math.radians(2.0), start_s=0.2))], 1.0)
    assert rec["p_rad_s"][-1] < -0.01
    tr = trim(ac, C172_COND)
    rec = fly(ac, tr, [Input("rudder", Step(math.radians(2.0), start_s=0.2))], 0.6)
    assert rec["r_rad_s"][-1] < -0.002


def test_record_units_are_consistent(c172p_trimmed):
    ac, tr = c172p_trimmed
    rec = fly(ac, tr, [Input("elevator", Doublet(math.radians(2.0), start_s=0.5, width_s=0.7)),
                       Input("rudder", Doublet(math.radians(2.0), start_s=1.0, width_s=0.7))], 4.0)
    u, v, w = rec["u_m_s"], rec["v_m_s"], rec["w_m_s"]
    # alpha = atan(w/u), beta = asin(v/V), V = |(u, v, w)| from the same air-relative velocities
    np.testing.assert_allclose(np.arctan2(w, u), rec["alpha_rad"], atol=1e-9)
    np.testing.assert_allclose(np.arcsin(v / rec["V_tas_m_s"]), rec["beta_rad"], atol=1e-9)
    np.testing.assert_allclose(np.sqrt(u**2 + v**2 + w**2), rec["V_tas_m_s"], rtol=1e-9)
    # nz = -az/g0, about 1 at trim; theta integrates theta_dot = q cos(phi) - r sin(phi) (Euler
    # kinematics) to 2% of its excursion over 4 s (trapezoidal rule at 120 Hz)
    assert rec["nz"][0] == pytest.approx(1.0, abs=0.01)
    np.testing.assert_allclose(rec["nz"], -rec["az_m_s2"] / U.G0_M_S2)
    dt = np.diff(rec.t_s)
    thdot = rec["q_rad_s"] * np.cos(rec["phi_rad"]) - rec["r_rad_s"] * np.sin(rec["phi_rad"])
    theta_int = rec["theta_rad"][0] + np.concatenate([[0], np.cumsum(0.5 * (thdot[1:] + thdot[:-1]) * dt)])
    assert np.max(np.abs(theta_int - rec["theta_rad"])) < 0.02 * np.ptp(rec["theta_rad"]) + 1e-4
    # height rate agrees with the height channel (central differences, 1%)
    hdot = np.gradient(rec["h_m"], rec.t_s)
    assert np.max(np.abs(hdot[5:-5] - rec["hdot_m_s"][5:-5])) < 0.01 * np.ptp(rec["hdot_m_s"]) + 1e-3
    assert rec.meta["aircraft"] == "c172p" and rec.meta["cg_h"] == pytest.approx(tr.cg_h)
    assert rec.meta["inputs"][0]["channel"] == "elevator"


def test_recording_rate(c172p_trimmed):
    ac, tr = c172p_trimmed
    rec = fly(ac, tr, [], 2.0, rate_hz=20)
    assert rec.sample_rate_hz == pytest.approx(20.0)
    assert len(rec) == 41
    with pytest.raises(Exception, match="divide the simulation rate"):
        fly(ac, tr, [], 1.0, rate_hz=7)


def test_flown_record_round_trips_csv_parquet_and_foreign(tmp_path, c172p_trimmed):
    ac, tr = c172p_trimmed
    rec = fly(ac, tr, [Input("elevator", Doublet(math.radians(1.0), start_s=0.2, width_s=0.5))], 2.0, rate_hz=60)
    for suffix in ("csv", "parquet"):
        p = rec.save(tmp_path / f"rec.{suffix}")
        back = FlightRecord.load(p)
        np.testing.assert_allclose(back.to_frame().values, rec.to_frame().values, rtol=1e-12)
        assert back.meta["trim"]["aircraft"] == "c172p"
    # the same record re-labelled into a flight-test log's names and units, then read back
    cmap = {"time": {"column": "TIME_MS", "unit": "ms"},
            "channels": {"q_rad_s": {"column": "PITCH_RATE", "unit": "deg/s"},
                         "V_tas_m_s": {"column": "TAS", "unit": "kt"},
                         "h_m": {"column": "ALT", "unit": "ft"},
                         "nz": {"column": "NZ", "unit": "g"},
                         "alpha_rad": {"column": "AOA", "unit": "deg"},
                         "elevator_rad": {"column": "DE", "unit": "deg", "scale": -1.0}}}
    write_foreign(rec, tmp_path / "log.csv", cmap)
    header = (tmp_path / "log.csv").read_text().splitlines()[0]
    assert "PITCH_RATE" in header and "q_rad_s" not in header
    got = read_foreign(tmp_path / "log.csv", cmap)
    for ch in ("q_rad_s", "V_tas_m_s", "h_m", "nz", "alpha_rad", "elevator_rad"):
        np.testing.assert_allclose(got[ch], rec[ch], rtol=1e-9, atol=1e-12)


def test_holds_keep_wings_level_and_speed(c172p_trimmed):
    ac, tr = c172p_trimmed
    rec = fly(ac, tr, [Input("rudder", Doublet(math.radians(3.0), start_s=1.0, width_s=1.0))], 30.0,
              rate_hz=20, holds=[WingsLevelHold(), SpeedHold()])
    t = rec.t_s
    # without the holds this doublet leaves a slow spiral/phugoid; with them the bank is back
    # under 0.1 deg and the speed within 0.3 m/s of trim by t = 25 s
    late = t > 25
    assert np.max(np.abs(np.degrees(rec["phi_rad"][late]))) < 0.1
    assert np.max(np.abs(rec["V_tas_m_s"][late] - tr.state["V_tas_m_s"])) < 0.3
    # the record's throttle is the one the speed hold flew (it was the trim's, constant): it moves,
    # stays in 0..1, and starts at the trim's
    thr = rec["throttle"]
    assert np.ptp(thr) > 0.01 and 0.0 <= thr.min() and thr.max() <= 1.0
    assert thr[0] == pytest.approx(tr.controls["throttle"], abs=0.01)


def test_turbulence_and_noise_are_seeded(c172p):
    outs = []
    for seed in (1, 1, 2):
        tr = trim(c172p, C172_COND)
        rec = fly(c172p, tr, [], 3.0, rate_hz=30, turbulence=Turbulence(severity=3), seed=seed,
                  measurement=MeasurementModel.preset("light", seed=seed))
        outs.append(rec["q_rad_s"])
    np.testing.assert_array_equal(outs[0], outs[1])
    assert np.max(np.abs(outs[0] - outs[2])) > 1e-4
    # JSBSim's generator treats seed 0 as 1: the lab maps seeds so that their gusts differ
    gusts = [fly(c172p, trim(c172p, C172_COND), [], 3.0, rate_hz=30, turbulence=Turbulence(severity=3),
                 seed=seed)["q_rad_s"] for seed in (0, 1)]
    assert np.max(np.abs(gusts[0] - gusts[1])) > 1e-4
    # turbulence really moves the aircraft (q std well above the light noise preset's level)
    assert np.std(outs[0]) > 0.005


def test_input_errors(c172p_trimmed):
    ac, tr = c172p_trimmed
    with pytest.raises(SignalError, match="valid"):
        Input("flaperon", Step(0.1))
    with pytest.raises(SignalError, match="tab"):
        fly(ac, tr, [Input("tab", Step(0.01))], 1.0)


def _bad_or_good(point):
    return fly_point(point).trim.controls["elevator_rad"]


def test_batch_parallel_equals_serial_and_survives_a_failing_point():
    good = [TestPoint("c172p", FlightCondition(C172_COND.altitude_m, V_cas_m_s=v * U.KT_TO_M_S))
            for v in (90.0, 110.0)]
    bad = TestPoint("c172p", FlightCondition(C172_COND.altitude_m, V_cas_m_s=30 * U.KT_TO_M_S))
    unknown = TestPoint("nonesuch", C172_COND)
    points = [good[0], bad, unknown, good[1]]
    par = run_batch(points, _bad_or_good, workers=2)
    ser = run_batch(points, _bad_or_good, workers=1)
    assert [o.ok for o in par] == [True, False, False, True]
    assert par[1].error_type == "TrimError" and "below stall" in par[1].error
    assert par[2].error_type == "UnknownAircraftError"
    assert [o.value for o in par] == [o.value for o in ser]  # deterministic: identical, not close


def test_cli_trim_json_is_clean_and_complete(tmp_path):
    out = subprocess.run([sys.executable, "-m", "lab.cli", "trim", "--aircraft", "c172p", "--altitude-ft", "4000",
                          "--speed-kcas", "100", "--json"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)  # stdout is exactly one JSON object: no JSBSim chatter
    for k in ("aircraft", "cg_h", "weight_N", "altitude_m", "V_tas_m_s", "V_cas_m_s", "rho_kg_m3", "CL",
              "alpha_rad", "theta_rad", "elevator_rad", "throttle", "stick_force_N", "tab_rad"):
        assert k in d
    assert out.stderr == ""
    assert list(tmp_path.iterdir()) == []  # the working directory stays clean


def test_cli_fly_writes_record_sidecar_and_png(tmp_path):
    out = subprocess.run([sys.executable, "-m", "lab.cli", "fly", "--aircraft", "labtest", "--altitude-ft", "4000",
                          "--speed-kcas", "100", "--input", "doublet:elevator:amplitude_deg=2,width_s=1",
                          "--duration-s", "5", "--out", str(tmp_path / "o")], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    files = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert files == ["labtest-record.csv", "labtest-record.csv.json", "labtest-record.png"]
    rec = FlightRecord.load(tmp_path / "o" / "labtest-record.csv")
    assert rec.duration_s == pytest.approx(5.0)


def test_cli_errors_are_one_clear_line():
    out = subprocess.run([sys.executable, "-m", "lab.cli", "trim", "--aircraft", "c127p", "--altitude-ft", "4000",
                          "--speed-kcas", "100"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "c172p" in out.stderr and "Traceback" not in out.stderr
    out = subprocess.run([sys.executable, "-m", "lab.cli", "trim", "--aircraft", "c172p", "--altitude-ft", "4000",
                          "--speed-kcas", "35"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 3 and "below stall" in out.stderr and "Traceback" not in out.stderr


def test_turbulent_records_carry_the_gusts_flown_through(c172p):
    """Simulator truth for studies: with turbulence the record holds JSBSim's rotary gusts and
    turbulence velocities (SI), and the same seed gives the same gusts; a calm flight has none.
    The aerodynamics see p - p_gust: the gust's rms is tens of mrad/s in severity 3 (measured
    0.02-0.05), far above zero and below the aircraft's own rates' scale (1 rad/s)."""
    tr = trim(c172p, C172_COND)
    rec = fly(c172p, tr, [], 3.0, rate_hz=30, turbulence=Turbulence(severity=3), seed=5)
    gust = ["p_gust_rad_s", "q_gust_rad_s", "r_gust_rad_s", "gust_north_m_s", "gust_east_m_s", "gust_down_m_s"]
    assert set(gust) <= set(rec.channels)
    assert 0.005 < np.std(rec["p_gust_rad_s"]) < 1.0
    assert 0.05 < np.std(rec["gust_down_m_s"]) < 10.0
    again = fly(c172p, trim(c172p, C172_COND), [], 3.0, rate_hz=30, turbulence=Turbulence(severity=3), seed=5)
    np.testing.assert_array_equal(rec["p_gust_rad_s"], again["p_gust_rad_s"])
    calm = fly(c172p, trim(c172p, C172_COND), [], 1.0, rate_hz=30)
    assert not set(gust) & set(calm.channels)
    # the propeller's speed is recorded in rad/s (the c172p's 2000-2700 rpm: 210-285 rad/s)
    assert 150 < np.mean(calm["prop_speed_0_rad_s"]) < 320


@pytest.mark.parametrize("heading_deg", [0.0, 120.0, 200.0])
def test_turbulence_axes_follow_the_heading(heading_deg):
    """JSBSim makes the pitch and yaw gusts from the rates of the vertical and lateral gusts as an
    aircraft flying along its turbulence axes meets them, and points those axes at the mean
    wind's azimuth, which in still air was the round-off wind the trim leaves (ψ_w = π on both
    the c172p and the jetstream, for no reason but a sign: q_g then correlated −0.52 with ẇ_g on
    the c172p, +0.54 on the jetstream with coarser propeller tables). With the axes along the
    heading, q_g rises with ẇ_g and r_g with the rate of the gust along the body's y axis, at
    any heading, and the longitudinal and lateral gusts keep their own rms (JSBSim turns its axes
    by −ψ_w: x at azimuth −ψ_w). Measured here (30 s, seed 3) at 0°, 120° and 200°: q_g +0.385,
    r_g +0.461, the lateral gust's rms 2.13 m/s, the same at each heading to the third digit (at
    120° with the axes turned the other way: q_g −0.22, rms 1.06 m/s). Bands: the signs, with a
    margin for a short record (above +0.15), and the lateral rms within 20 % of 2.13 m/s."""
    from lab.flight.aircraft import Aircraft
    from lab.modes.campaign import MODE_SIM_RATE_HZ

    ac = Aircraft.load("c172p")
    ac.set_sim_rate(MODE_SIM_RATE_HZ)
    cond = FlightCondition(C172_COND.altitude_m, V_cas_m_s=C172_COND.V_cas_m_s, psi_rad=math.radians(heading_deg))
    tr = trim(ac, cond)
    rec = fly(ac, tr, [], 30.0, rate_hz=20, turbulence=Turbulence.level("light"), seed=3)
    psi = math.radians(heading_deg)
    # the trimmed heading, 5e-6 rad from the one asked (measured)
    assert math.remainder(ac.fdm["atmosphere/psiw-rad"] + psi, 2 * math.pi) == pytest.approx(0.0, abs=1e-4)
    t = rec.t_s
    w_dot = np.gradient(np.asarray(rec["gust_down_m_s"]), t)
    v_lat = -math.sin(psi) * np.asarray(rec["gust_north_m_s"]) + math.cos(psi) * np.asarray(rec["gust_east_m_s"])
    v_dot = np.gradient(v_lat, t)
    assert np.corrcoef(rec["q_gust_rad_s"], w_dot)[0, 1] > 0.15
    assert np.corrcoef(rec["r_gust_rad_s"], v_dot)[0, 1] > 0.15
    assert np.std(v_lat) == pytest.approx(2.13, rel=0.2)


def test_usage_errors_are_json_with_json_and_verbose_goes_after_the_subcommand(tmp_path):
    """Review: an argparse error printed only the usage on stderr under --json; --verbose after the
    subcommand was an unrecognised argument; a 1e9 s flight ended in a MemoryError traceback."""
    out = subprocess.run([sys.executable, "-m", "lab.cli", "trim", "--aircraft", "c172p", "--altitude-ft", "abc",
                          "--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    err = json.loads(out.stdout)["error"]
    assert err["type"] == "UsageError" and "invalid float value: 'abc'" in err["message"]
    out = subprocess.run([sys.executable, "-m", "lab.cli", "fly", "--aircraft", "c172p", "--altitude-ft", "4000",
                          "--speed-kcas", "100", "--duration-s", "1e9", "--out", str(tmp_path / "o"), "--verbose"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "longer than one flight the lab records" in out.stderr
    assert "JSBSim" in out.stdout + out.stderr      # the verbose banner: --verbose was taken after the subcommand


def test_verbose_is_parsed_in_its_place(capsys):
    """Review: --verbose was lifted out of the command line wherever it stood, so "--out --verbose" took
    the next word as the directory; now it is an option of every subcommand."""
    from lab.cli import build_parser, main

    p = build_parser()
    assert [p.parse_args(a).verbose for a in (["aircraft"], ["--verbose", "aircraft"], ["aircraft", "--verbose"])] == [
        False, True, True]
    with pytest.raises(SystemExit) as e:
        main(["fly", "--aircraft", "c172p", "--out", "--verbose", "--duration-s", "1"])
    assert e.value.code == 2 and "argument --out: expected one argument" in capsys.readouterr().err


def test_a_refused_or_failed_fly_leaves_no_directory_and_the_name_stays_in_out(tmp_path):
    """Review: every failed fly left an empty --out directory; --name ../x wrote outside --out."""
    base = [sys.executable, "-m", "lab.cli", "fly", "--aircraft", "c172p", "--altitude-ft", "4000", "--duration-s", "1"]
    out = subprocess.run(base + ["--speed-kcas", "10", "--out", str(tmp_path / "stall")], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 3 and not (tmp_path / "stall").exists()
    out = subprocess.run(base + ["--speed-kcas", "100", "--out", str(tmp_path / "o"), "--name", "../escaped"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "must be a file stem" in out.stderr and not list(tmp_path.iterdir())


def test_surfaces_fly_the_angle_asked_across_a_kink_of_the_command_map(c172p_trimmed):
    """Review: the c172p's aileron gain changes at zero command (0.291 → 0.349 rad per unit), and a 2° pulse
    from its trim (−0.5°) flew 2.23° with the ±0.05 gains. The measured command ladder is inverted: 2.0° to 1e-4
    relative, either sign, on every surface."""
    from dataclasses import replace

    ac, tr = c172p_trimmed
    # at the first trim and, re-trimmed, at other speeds (review: the map measured at the first trim was
    # applied about its command, and a 2° pulse after a re-trim at 30 m/s flew 2.43°; the c172p's pitch trim
    # moves the elevator's map, which is held against the total command), up to -20° near the elevator's stop
    for cond in (C172_COND, replace(C172_COND, V_cas_m_s=30.0), replace(C172_COND, V_cas_m_s=70.0)):
        for channel, amps in (("aileron", (2.0, -2.0, 5.0)), ("elevator", (2.0, -2.0, 5.0, -10.0, -20.0)),
                              ("rudder", (2.0, -2.0, 5.0))):
            for amp_deg in amps:
                tr = trim(ac, cond)
                rec = fly(ac, tr, [Input(channel, Step(math.radians(amp_deg), start_s=0.05))], 0.2)
                x = rec[f"{channel}_rad"]
                if "warnings" in rec.meta:           # past a stop: flown to it, and said
                    assert abs(x[-1] - x[0]) < abs(math.radians(amp_deg)), (cond, channel, amp_deg)
                    continue
                assert x[-1] - x[0] == pytest.approx(math.radians(amp_deg), rel=1e-4), (cond, channel, amp_deg)


def test_an_input_past_the_surface_stop_is_flown_to_the_stop_and_said(c172p_trimmed):
    ac, tr = c172p_trimmed
    rec = fly(ac, tr, [Input("elevator", Step(2.0, start_s=0.1))], 0.3)        # 2 rad: far past the stop
    assert "held at its stop" in rec.meta["warnings"][0]
    assert np.max(np.abs(rec["elevator_rad"])) < math.radians(40)
    tr = trim(ac, C172_COND)
    assert "warnings" not in fly(ac, tr, [Input("elevator", Step(0.01, start_s=0.1))], 0.3).meta


@pytest.mark.parametrize("signal, message", [
    (Step(0.01, start_s=5.0), "after the 1 s flight ends"),
    (Step(0.01, start_s=-1.0), "before the flight"),
])
def test_inputs_the_flight_cannot_fly_are_refused(c172p_trimmed, signal, message):
    ac, tr = c172p_trimmed
    with pytest.raises(SignalError, match=message):
        fly(ac, tr, [Input("elevator", signal)], 1.0)


def test_a_sweep_past_half_the_simulation_rate_is_refused(c172p_trimmed):
    from lab.signals import Sweep

    ac, tr = c172p_trimmed
    with pytest.raises(SignalError, match="half the simulation rate"):
        fly(ac, tr, [Input("elevator", Sweep(0.01, 0.1, 200.0, 0.5))], 1.0)


def test_a_heading_flown_through_north_is_recorded_continuous(c172p):
    """JSBSim's ψ wraps at 0/2π; a record's heading does not (review: 6.283 rad jumps between samples).
    Flown at heading 359.5° with a small right turn, it passes north: no step larger than the turn
    makes in a sample (a tenth of a degree at 20 Hz), and it ends past 2π."""
    ac = c172p
    cond = FlightCondition(C172_COND.altitude_m, V_cas_m_s=C172_COND.V_cas_m_s, psi_rad=math.radians(359.5))
    tr = trim(ac, cond)
    rec = fly(ac, tr, [Input("aileron", Pulse(-math.radians(2.0), start_s=0.5, width_s=1.0))], 8.0, rate_hz=20)
    psi = rec["psi_rad"]
    assert np.max(np.abs(np.diff(psi))) < math.radians(1.0)
    assert psi[-1] > 2 * math.pi
