"""JSBSim's FGLinearization reduced to the book's models (lab/flight/linearise.py).

Trims with the lab's own solver (lab.flight.trim).
Reference modes (second call) from jsbsim-notes.md, compared within 3% (the notes give 2-3
figures). The 737 reference phugoid (0.063 rad/s, zeta 0.036) is the gear-up aircraft with the
height state kept: the 4-state decoupled phugoid misses the density-gradient coupling.
"""
import control
import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from lab.flight.linearise import linearise  # noqa: E402
from lab.linear import analyse  # noqa: E402


def _trim(name):
    """Trim with the lab's own solver (gear up, wings level, gamma = 0) and return the FDM."""
    from lab import units as U
    from lab.flight.aircraft import Aircraft
    from lab.flight.trim import FlightCondition, trim

    if name == "c172p":
        cond = FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=100 * U.KT_TO_M_S)
    else:  # the reference is the clean (gear-up) aircraft
        cond = FlightCondition(30000 * U.FT_TO_M, mach=0.76)
    ac = Aircraft.load(name)
    trim(ac, cond)
    return ac.fdm


@pytest.fixture(scope="module")
def c172p():
    fdm = _trim("c172p")
    return fdm, linearise(fdm)


@pytest.fixture(scope="module")
def b737():
    fdm = _trim("737")
    return fdm, linearise(fdm)


def _pair(mode):
    return mode.wn_rad_s, mode.zeta


def test_traps_handled(c172p):
    fdm, lin = c172p
    assert fdm.get_delta_t() == pytest.approx(1 / 120)  # FGLinearization leaves dt = 0
    assert "Rpm0" in lin.state_names
    assert lin.full.states == ("u", "w", "q", "theta", "h", "v", "p", "r", "phi", "psi")
    assert lin.longitudinal.states == ("u", "w", "q", "theta")
    assert lin.longitudinal.inputs == ("eta", "throttle")
    assert lin.lateral.states == ("v", "p", "r", "phi", "psi")
    assert lin.lateral.inputs == ("xi", "zeta")
    # u0 = V cos(alpha): the conversion at the trim point
    V = lin.x0[lin.state_names.index("Vt")] * 0.3048
    assert lin.longitudinal.flight_condition["V0"] == pytest.approx(V)
    # measured command-to-surface gains: elevator cmd +1 -> +0.40 rad trailing edge down
    g = lin.gains
    assert g["eta"].gain_rad_per_cmd == pytest.approx(0.40135, rel=1e-4)
    assert g["eta"].effect_consistent and g["xi"].effect_consistent
    # Cook's signs: positive eta, xi, zeta give negative pitch, roll and yaw acceleration
    assert lin.longitudinal.B[2, 0] < 0
    assert lin.lateral.B[1, 0] < 0 and lin.lateral.B[2, 1] < 0


def test_c172p_reference_modes(c172p):
    _, lin = c172p
    full = lin.full_modes()
    lon, lonh, lat = analyse(lin.longitudinal), analyse(lin.longitudinal_with_height), \
        analyse(lin.lateral)
    for an in (full, lon):
        assert _pair(an.mode("short_period")) == pytest.approx((7.0, 0.61), rel=0.03)
    for an in (full, lonh):
        assert _pair(an.mode("phugoid")) == pytest.approx((0.244, 0.11), rel=0.03)
    for an in (full, lat):
        assert _pair(an.mode("dutch_roll")) == pytest.approx((2.44, 0.19), rel=0.03)
        assert an.mode("roll").eigenvalue.real == pytest.approx(-6.8, rel=0.03)
        assert an.mode("spiral").eigenvalue.real == pytest.approx(-0.024, rel=0.03)


def test_737_reference_modes(b737):
    _, lin = b737
    full = lin.full_modes()
    assert _pair(full.mode("short_period")) == pytest.approx((1.73, 0.39), rel=0.03)
    assert _pair(full.mode("phugoid")) == pytest.approx((0.063, 0.036), rel=0.03)
    assert _pair(full.mode("dutch_roll")) == pytest.approx((2.07, 0.34), rel=0.03)
    assert _pair(analyse(lin.longitudinal).mode("short_period")) == pytest.approx((1.73, 0.39),
                                                                                  rel=0.03)
    assert _pair(analyse(lin.longitudinal_with_height).mode("phugoid")) == pytest.approx(
        (0.063, 0.036), rel=0.03)
    assert _pair(analyse(lin.lateral).mode("dutch_roll")) == pytest.approx((2.07, 0.34), rel=0.03)
    # the 4-state phugoid is NOT the aircraft's: the height coupling matters at FL300
    wn4 = analyse(lin.longitudinal).mode("phugoid").wn_rad_s
    assert abs(wn4 - 0.063) / 0.063 > 0.10


def test_decoupled_modes_against_full_eigenvalues(c172p, b737):
    # Decoupling drops the lon-lat coupling (propeller torque on the c172p): within 1% for the
    # short period, Dutch roll and roll; the phugoid with height kept within 1%.
    for _, lin in (c172p, b737):
        rows = {(r["model"], r["mode"]): r for r in lin.cross_check()}
        for key in (("longitudinal", "short_period"), ("lateral", "dutch_roll"),
                    ("lateral", "roll"), ("longitudinal_with_height", "phugoid")):
            assert rows[key]["rel_diff"] < 0.01, (key, rows[key])


def test_first_and_second_call(b737):
    _, lin = b737
    # measured here: both calls agree on the 737 after a full trim (the notes' first-call error
    # was not reproduced); the change is reported either way
    assert lin.call_change < 1e-3


def _doublet(fdm, lin, amplitude_cmd=0.05, half_s=0.5, duration_s=4.0):
    dt = fdm.get_delta_t()
    n = int(round(duration_s / dt))
    q0 = fdm["velocities/q-rad_sec"]
    e0 = fdm["fcs/elevator-cmd-norm"]
    t = np.arange(n + 1) * dt
    cmd = np.where(t < half_s, amplitude_cmd, np.where(t < 2 * half_s, -amplitude_cmd, 0.0))
    q = [0.0]
    for k in range(n):
        fdm["fcs/elevator-cmd-norm"] = e0 + cmd[k]
        fdm.run()
        q.append(fdm["velocities/q-rad_sec"] - q0)
    fdm["fcs/elevator-cmd-norm"] = e0
    # JSBSim applies cmd[k] over the step from t_k to t_k+1: a zero-order hold of cmd[k]
    eta = lin.gains["eta"].gain_rad_per_cmd * cmd
    sys = lin.longitudinal.select_inputs(["eta"]).sys
    d = control.c2d(sys, dt, method="zoh")
    y = control.forced_response(d, t, eta).outputs[2]
    return np.array(q), y


@pytest.mark.parametrize("aircraft", ["c172p", "737"])
def test_flown_doublet_peak_pitch_rate(aircraft):
    # 5% on the peak pitch rate (issue 3); a fresh trim, since linearising perturbs the FDM.
    fdm = _trim(aircraft)
    lin = linearise(fdm, calls=2)
    fdm = _trim(aircraft)
    q_flown, q_lin = _doublet(fdm, lin)
    peak_f = np.max(np.abs(q_flown))
    peak_l = np.max(np.abs(q_lin))
    assert peak_l == pytest.approx(peak_f, rel=0.05), (peak_f, peak_l)
    # and the shape: the same sign at the peak
    assert np.sign(q_flown[np.argmax(np.abs(q_flown))]) == np.sign(q_lin[np.argmax(np.abs(q_lin))])
