"""Mode-excitation manoeuvres and the linearisation truth they are compared with."""
import math

import numpy as np
import pytest

from lab.errors import FlightConditionError
from lab.flight.excite import MODES, aircraft_class, manoeuvre
from lab.flight.fly import fly
from lab.flight.linearise import linearise
from lab.flight.trim import trim

from conftest import C172_COND


def test_manoeuvres_per_mode_and_class():
    assert aircraft_class(850.0) == "light" and aircraft_class(6500.0) == "commuter" and aircraft_class(48000.0) == "jet"
    for cls in ("light", "commuter", "jet"):
        for m in MODES:
            man = manoeuvre(m, cls)
            (inp,) = man.inputs
            assert inp.channel == {"short_period": "elevator", "phugoid": "elevator", "dutch_roll": "rudder",
                                   "roll": "aileron", "spiral": "aileron"}[m]
            # nothing is commanded after the input ends: the rest is the free response
            t = np.linspace(man.input_end_s + 1e-6, man.duration_s, 200)
            assert np.all(inp.signal(t) == 0.0)
            assert man.duration_s > man.input_end_s
    with pytest.raises(FlightConditionError, match="unknown mode"):
        manoeuvre("tumble")


def test_turbulence_variants_are_3211s_that_end_before_the_free_response():
    from lab.flight.excite import TURBULENT, TURBULENT_SECOND, TURBULENT_SPIRAL, TURBULENT_SPIRAL_ROLL_IN

    for cls in ("light", "commuter", "jet"):
        for m in MODES:
            calm, gusty = manoeuvre(m, cls), manoeuvre(m, cls, turbulent=True)
            if m == "spiral":
                # pulses of alternating sign, each followed by the bank held on its side and released
                bank_deg, hold_s, releases, free_s = TURBULENT_SPIRAL[cls]
                (hold,) = gusty.holds
                assert len(gusty.inputs) == 2 * releases and len(hold.schedule) == releases
                # rolled in by its own pulse (the still-air spiral's, to a small bank, is smaller):
                # the pulses the campaign's turbulent records were flown with
                amp_deg, width = TURBULENT_SPIRAL_ROLL_IN[cls]
                assert (amp_deg, width) == {"light": (3.0, 1.0), "commuter": (3.0, 1.5), "jet": (2.5, 2.0)}[cls]
                assert abs(calm.inputs[0].signal.amplitude) * calm.inputs[0].signal.width_s <= math.radians(amp_deg) * width
                for k in range(releases):
                    pulse, window = gusty.inputs[2 * k], gusty.inputs[2 * k + 1]
                    t_k = 1.0 + k * (width + hold_s + free_s)
                    assert pulse.channel == window.channel == "aileron"
                    assert (pulse.signal.amplitude, pulse.signal.start_s, pulse.signal.width_s) == pytest.approx(
                        (math.radians(amp_deg) * (-1) ** k, t_k, width))
                    assert (window.signal.start_s, window.signal.end_s) == pytest.approx((t_k + width, t_k + width + hold_s))
                    assert np.all(window.signal(np.linspace(0.0, gusty.duration_s, 500)) == 0.0)
                    start, release, target = hold.schedule[k]
                    assert (start, release) == (window.signal.start_s, window.signal.end_s)
                    assert target == pytest.approx(-math.radians(bank_deg) * (-1) ** k)   # +ξ rolls left
                assert gusty.input_end_s == hold.schedule[-1][1]
                assert gusty.duration_s == pytest.approx(gusty.input_end_s + free_s)
                continue
            if m == "phugoid":
                continue                                 # its own test below
            channel, amp, unit, reps, tail = TURBULENT[cls][m]
            inp, *second = gusty.inputs
            assert inp.channel == channel and "3-2-1-1" in gusty.description
            end_first = 1.0 + (reps - 1) * (7 * unit + 2.0) + 7 * unit
            if m in TURBULENT_SECOND[cls]:
                # the second control's 3-2-1-1s follow, 2 s after the first's
                ch2, amp2, unit2, reps2 = TURBULENT_SECOND[cls][m]
                (inp2,) = second
                assert inp2.channel == ch2 != channel
                assert gusty.input_end_s == pytest.approx(end_first + 2.0 + (reps2 - 1) * (7 * unit2 + 2.0) + 7 * unit2)
                assert np.all(inp2.signal(np.linspace(0.0, end_first + 1.99, 500)) == 0.0)
                assert np.all(inp.signal(np.linspace(end_first + 1e-6, gusty.duration_s, 500)) == 0.0)
            else:
                assert not second
                assert gusty.input_end_s == pytest.approx(end_first)
            assert gusty.duration_s == pytest.approx(gusty.input_end_s + tail)
            t = np.linspace(1.0, end_first, 400001)
            u = inp.signal(t)
            assert np.max(np.abs(u)) == pytest.approx(math.radians(amp))
            # a 3-2-1-1's integral is one unit of amplitude, and repeats alternate in sign, so
            # the aircraft ends near its trim and does not drift away from it between repeats
            net = (reps % 2) * math.radians(amp) * unit
            assert np.trapezoid(u, t) == pytest.approx(net, abs=0.02 * math.radians(amp) * unit)
            after = np.linspace(gusty.input_end_s + 1e-6, gusty.duration_s, 200)
            assert all(np.all(i.signal(after) == 0.0) for i in gusty.inputs)
    two = manoeuvre("roll", "light", turbulent=True, repeats=2)
    assert two.input_end_s == pytest.approx(1.0 + 2 * 7 * 0.4 + 2.0) and "x 2" in two.description
    first, second = two.inputs[0].signal.terms
    assert first.amplitude == -second.amplitude > 0                 # the second 3-2-1-1 mirrored
    with pytest.raises(FlightConditionError, match="repeats"):
        manoeuvre("roll", "light", turbulent=True, repeats=0)


def test_phugoid_turbulence_variant_is_short_period_3211s_then_the_pulse():
    """The phugoid in turbulence, light class: TURBULENT_PHUGOID's alternating elevator 3-2-1-1s,
    2 s of free response, then the calm manoeuvre's pulse and free record, shifted. The pulse's integral
    (amplitude x width) and the record after it are the calm manoeuvre's."""
    from lab.flight.excite import TURBULENT_PHUGOID, TURBULENT_PHUGOID_HOLDS

    for cls in ("light", "commuter", "jet"):
        calm, gusty = manoeuvre("phugoid", cls), manoeuvre("phugoid", cls, turbulent=True)
        if cls not in TURBULENT_PHUGOID:
            # the commuter and jet keep their pulses (the commuter flies it wings level)
            assert (gusty.inputs, gusty.input_end_s, gusty.duration_s) == (calm.inputs, calm.input_end_s, calm.duration_s)
            assert gusty.holds == TURBULENT_PHUGOID_HOLDS.get(cls, ()) and calm.holds == ()
            continue
        amp, unit, reps = TURBULENT_PHUGOID[cls]
        (inp,) = gusty.inputs
        assert inp.channel == "elevator" and f"3-2-1-1 x {reps}" in gusty.description
        end_train = 1.0 + (reps - 1) * (7 * unit + 2.0) + 7 * unit
        calm_width = calm.input_end_s - 1.0
        assert gusty.input_end_s == pytest.approx(end_train + 2.0 + calm_width)
        assert gusty.duration_s - gusty.input_end_s == pytest.approx(calm.duration_s - calm.input_end_s)
        t = np.linspace(1.0, end_train, 200001)
        assert np.max(np.abs(inp.signal(t))) == pytest.approx(math.radians(amp))
        assert np.all(inp.signal(np.linspace(end_train + 1e-6, end_train + 1.99, 100)) == 0.0)
        tp = np.linspace(end_train + 2.0, gusty.input_end_s, 100001)
        calm_t = np.linspace(1.0, calm.input_end_s, 100001)
        assert np.trapezoid(inp.signal(tp), tp) == pytest.approx(
            np.trapezoid(calm.inputs[0].signal(calm_t), calm_t), rel=1e-3)
        assert np.all(inp.signal(np.linspace(gusty.input_end_s + 1e-6, gusty.duration_s, 200)) == 0.0)
    assert "x 3" in manoeuvre("phugoid", "light", turbulent=True, repeats=3).description
    with pytest.raises(FlightConditionError, match="repeats"):
        manoeuvre("phugoid", "light", turbulent=True, repeats=0)
    with pytest.raises(FlightConditionError, match="has no 3-2-1-1 variant"):
        manoeuvre("spiral", "light", turbulent=True, repeats=3)
    with pytest.raises(FlightConditionError, match="without turbulent=True"):
        manoeuvre("roll", "light", repeats=3)


def test_light_phugoid_in_turbulence_is_flown_wings_level(c172p):
    """The light and commuter classes' phugoid turbulence variants carry the wings-level hold (and
    the campaign flies it), the jet's does not: over 60 s of MIL-F-8785C light turbulence, three seeds, the c172p held its bank to
    0.98-1.14 deg rms and its heading within 12 deg; free, 4.3-5.3 deg rms and 47-104 deg. Bounds
    between the two (2 deg, 25 deg held; 3 deg free): the test tells a hold that acts from none."""
    from lab.flight.excite import TURBULENT_PHUGOID_HOLDS
    from lab.flight.fly import Turbulence, WingsLevelHold

    man = manoeuvre("phugoid", "light", turbulent=True)
    assert man.holds == (WingsLevelHold(),) and "wings held level" in man.description
    assert man.to_dict()["holds"] == [{"name": "WingsLevelHold", "channel": "aileron"}]
    assert manoeuvre("phugoid", "light").holds == ()
    com = manoeuvre("phugoid", "commuter", turbulent=True)
    assert com.holds == (WingsLevelHold(),) and "wings held level" in com.description
    assert "jet" not in TURBULENT_PHUGOID_HOLDS and manoeuvre("phugoid", "jet", turbulent=True).holds == ()
    for holds in (man.holds, ()):
        rec = fly(c172p, trim(c172p, C172_COND), man.inputs, 60.0, rate_hz=10, turbulence=Turbulence.level("light"),
                  seed=2, holds=holds, freeze_fuel=True)
        bank_deg = math.degrees(float(np.std(rec["phi_rad"])))
        turn_deg = math.degrees(float(np.ptp(np.unwrap(rec["psi_rad"]))))
        if holds:
            assert rec.meta["holds"] == ["WingsLevelHold"]
            assert bank_deg < 2.0 and turn_deg < 25.0, (bank_deg, turn_deg)
        else:
            assert bank_deg > 3.0, bank_deg


def test_short_period_doublet_stays_linear_and_truth_has_every_mode(c172p_trimmed):
    ac, tr = c172p_trimmed
    lin = linearise(ac.fdm)
    truth = lin.mode_truth()
    assert set(truth) == set(MODES)
    assert truth["short_period"].wn_rad_s == pytest.approx(7.0, rel=0.03)  # jsbsim-notes reference
    tr = trim(ac, C172_COND)
    man = manoeuvre("short_period", "light")
    rec = fly(ac, tr, man.inputs, man.duration_s, rate_hz=40)
    # a small-perturbation test: alpha within +-2 deg of trim and nz within 0.5 g of 1 (measured 0.59-1.40)
    assert np.degrees(np.max(np.abs(rec["alpha_rad"] - tr.state["alpha_rad"]))) < 2.0
    assert np.max(np.abs(rec["nz"] - 1.0)) < 0.5
    # and it has damped out by the end of the record (short period, zeta 0.6)
    assert np.max(np.abs(rec["q_rad_s"][rec.t_s > man.duration_s - 1.0])) < math.radians(0.2)
