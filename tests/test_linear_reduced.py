"""Reduced-order approximations of the modes (``lab.linear.reduced``, Cook §6.3, §7.3).

Each approximation is checked against its closed form written out from the derivatives by name
(so a wrong row or column, or a truncation in place of a residualisation, fails), against the full
model in the limit where the modes separate exactly (the approximation error must vanish with the
coupling), and, on a JSBSim linearisation, the rotation into stability axes against the kinematics
it must produce.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from lab import units as U
from lab.errors import LinearModelError
from lab.linear.book import book_dir
from lab.linear.model import from_matrices
from lab.linear.modelfile import read_model_file
from lab.linear.reduced import approximations, held, quasi_steady, to_stability_axes


def _by(aps, mode, word):
    return next(a for a in aps if a.mode == mode and word in a.label)


@pytest.fixture(scope="module")
def f104():
    m, _ = read_model_file(book_dir() / "f104_sea_level_longitudinal.toml", source="dimensional")
    return m


def _lateral(U0=100.0, g=9.81, eps=1.0, psi_column=0.0, yp=0.0):
    """A wind-axis lateral model of a light aircraft's size; ``eps`` scales the roll-yaw coupling."""
    yv, lv, nv = -0.25, -0.30 * eps, 0.09
    lp, lr, np_, nr = -6.7, 1.4 * eps, -0.23 * eps, -0.78
    A = [[yv, yp, -U0, g, psi_column], [lv, lp, lr, 0, 0], [nv, np_, nr, 0, 0], [0, 1, 0, 0, 0],
         [0, 0, 1, 0, 0]]
    B = [[0.0, 1.0], [-30.0, 3.0], [0.2, -4.4], [0, 0], [0, 0]]
    return from_matrices(A, B, states=["v", "p", "r", "phi", "psi"], inputs=["xi", "zeta"],
                         frame="wind", flight_condition=dict(V0=U0, U_e=U0, W_e=0.0, g=g, theta_e=0.0))


def test_the_longitudinal_approximations_are_their_closed_forms(f104):
    """F-104 (Ex 5.2, wind axes). Short period: ω² = m_q z_w − m_w z_q, 2ζω = −(m_q + z_w); the
    phugoid with the short period settled: ω_p² = g (m_w z_u − m_u z_w) / (m_q z_w − m_w z_q), and
    with the incidence held: ω_p² = −g z_u / U_e, 2ζω = −x_u. Tolerance 1e-9 relative: the same
    arithmetic in another order."""
    A = f104.A
    i = {s: k for k, s in enumerate(f104.states)}
    x_u, z_u, m_u = A[i["u"], i["u"]], A[i["w"], i["u"]], A[i["q"], i["u"]]
    z_w, m_w, z_q, m_q = A[i["w"], i["w"]], A[i["q"], i["w"]], A[i["w"], i["q"]], A[i["q"], i["q"]]
    g, U0 = f104.flight_condition["g"], f104.flight_condition["U_e"]
    aps = approximations(f104)
    sp = _by(aps, "short_period", "held")
    assert sp.wn_rad_s == pytest.approx(math.sqrt(m_q * z_w - m_w * z_q), rel=1e-9)
    assert 2 * sp.zeta * sp.wn_rad_s == pytest.approx(-(m_q + z_w), rel=1e-9)
    ph = _by(aps, "phugoid", "quasi-steady")
    assert ph.wn_rad_s ** 2 == pytest.approx(g * (m_w * z_u - m_u * z_w) / (m_q * z_w - m_w * z_q), rel=1e-9)
    ph0 = _by(aps, "phugoid", "incidence held")
    assert ph0.wn_rad_s ** 2 == pytest.approx(-g * z_u / z_q, rel=1e-9)
    assert z_q == pytest.approx(U0, rel=0.01)             # the F-104's Z_q is small beside m U_e
    assert 2 * ph0.zeta * ph0.wn_rad_s == pytest.approx(-x_u, rel=1e-9)
    la = _by(aps, "phugoid", "Lanchester")
    assert la.wn_rad_s == pytest.approx(math.sqrt(2) * g / U0, rel=1e-12)
    # beside the full model: the F-104's short period and phugoid are far apart (2.2 against
    # 0.148 rad/s), so both approximations land within 0.5 % in frequency (measured 0.0 % and
    # 0.0 %); the damping of the settled phugoid is the classic overestimate (+0.011)
    assert abs(sp.error["wn_rel"]) < 0.005 and abs(sp.error["zeta_abs"]) < 0.005
    assert abs(ph.error["wn_rel"]) < 0.005 and 0.0 < ph.error["zeta_abs"] < 0.03


def test_the_lateral_approximations_are_their_closed_forms():
    """Roll T = −1/l_p; spiral λ = g (l_v n_r − l_r n_v) / det([y; l; n] over v, p, r); Dutch roll
    held: ω² = y_v n_r − y_r n_v, 2ζω = −(y_v + n_r). Tolerance 1e-9 relative."""
    m = _lateral()
    A = m.A
    (yv, _, yr), (lv, lp, lr), (nv, _, nr) = A[0, :3], A[1, :3], A[2, :3]
    aps = approximations(m)
    assert _by(aps, "roll", "held").time_constant_s == pytest.approx(-1 / lp, rel=1e-9)
    lam = _by(aps, "spiral", "quasi").eigenvalue_1_s
    assert lam == pytest.approx(9.81 * (lv * nr - lr * nv) / np.linalg.det(A[:3, :3]), rel=1e-9)
    dr = _by(aps, "dutch_roll", "p and φ held")
    assert dr.wn_rad_s ** 2 == pytest.approx(yv * nr - yr * nv, rel=1e-9)
    assert 2 * dr.zeta * dr.wn_rad_s == pytest.approx(-(yv + nr), rel=1e-9)


def test_the_dutch_roll_with_the_roll_settled_is_its_closed_form():
    """[v, r] with ṗ = 0: y' = y − y_p l/l_p, n' = n − n_p l/l_p over v and r (a side force from p,
    y_p = 0.3 m/s per rad/s, so that settling p is not holding it); ω² = y'_v n'_r − y'_r n'_v,
    2ζω = −(y'_v + n'_r). Tolerance 1e-9 relative."""
    m = _lateral(yp=0.3)
    A = m.A
    (yv, yp, yr), (lv, lp, lr), (nv, np_, nr) = A[0, :3], A[1, :3], A[2, :3]
    yv_, yr_ = yv - yp * lv / lp, yr - yp * lr / lp
    nv_, nr_ = nv - np_ * lv / lp, nr - np_ * lr / lp
    dr = _by(approximations(m), "dutch_roll", "p quasi-steady")
    assert dr.wn_rad_s ** 2 == pytest.approx(yv_ * nr_ - yr_ * nv_, rel=1e-9)
    assert 2 * dr.zeta * dr.wn_rad_s == pytest.approx(-(yv_ + nr_), rel=1e-9)
    held_ = _by(approximations(m), "dutch_roll", "p and φ held")
    assert abs(held_.wn_rad_s - dr.wn_rad_s) > 1e-3          # the two are different approximations


@pytest.fixture(scope="module")
def f4c_lateral():
    m, _ = read_model_file(book_dir() / "f4c_m06_35kft_lateral.toml", source="dimensionless")
    return m


def test_cooks_body_axis_f4c_rotated_into_stability_axes(f4c_lateral):
    """Cook's body-axis lateral equations (the F-4C at α_e = θ_e = 9.4°): φ̇ = p, ψ̇ = r and a side
    force g cos θ_e φ + g sin θ_e ψ. In stability axes, level flight: φ̇_s = p_s, ψ̇_s = r_s, the
    side force g φ_s alone (review: ψ's g sin θ_e had stayed), the rates and B rotated by α_e, the
    outputs unchanged; and the spiral approximation is its closed form in the rotated derivatives,
    g (l_v n_r − l_r n_v) / det[y; l; n] (−0.02246 1/s, a reviewer's own derivation). Tolerances:
    1e-12 absolute on the kinematics (exact arithmetic), 1e-9 relative on the rest."""
    m = f4c_lateral
    a = m.flight_condition["alpha_e"]
    assert math.degrees(a) == pytest.approx(9.4, abs=0.01)
    s_ = to_stability_axes(m)
    i = {n: k for k, n in enumerate(m.states)}
    As, Bs = s_.A, s_.B
    assert As[i["phi"]] == pytest.approx([0, 1, 0, 0, 0], abs=1e-12)
    assert As[i["psi"]] == pytest.approx([0, 0, 1, 0, 0], abs=1e-12)
    assert abs(As[i["v"], i["psi"]]) < 1e-12
    assert As[i["v"], i["phi"]] == pytest.approx(m.flight_condition["g"], rel=1e-9)
    c, sn = math.cos(a), math.sin(a)
    for col in range(Bs.shape[1]):
        assert Bs[i["p"], col] == pytest.approx(c * m.B[i["p"], col] + sn * m.B[i["r"], col], rel=1e-9, abs=1e-12)
        assert Bs[i["r"], col] == pytest.approx(-sn * m.B[i["p"], col] + c * m.B[i["r"], col], rel=1e-9, abs=1e-12)
    from lab.linear.responses import step

    t = np.linspace(0.0, 20.0, 401)                           # the outputs are the body-axis ones still
    y_b, y_s = step(m, "zeta", t), step(s_, "zeta", t)
    for o in m.outputs:
        assert y_s.outputs[o] == pytest.approx(y_b.outputs[o], rel=1e-9, abs=1e-12), o
    lam = _by(approximations(m), "spiral", "quasi").eigenvalue_1_s
    (lv, lr), (nv, nr) = (As[i["p"], i["v"]], As[i["p"], i["r"]]), (As[i["r"], i["v"]], As[i["r"], i["r"]])
    F = As[np.ix_([i["v"], i["p"], i["r"]], [i["v"], i["p"], i["r"]])]
    assert lam == pytest.approx(As[i["v"], i["phi"]] * (lv * nr - lr * nv) / np.linalg.det(F), rel=1e-9)
    assert lam == pytest.approx(-0.02246, abs=2e-5)


def test_the_steady_state_of_a_lateral_step_is_the_steady_turn(f4c_lateral):
    """The report's steady state after an aileron or rudder step (−A⁻¹B without the heading, which
    ramps) is the limit the model reaches: the response at 3000 s (50 spiral time constants, by the
    matrix exponential) within 1e-3, and no roll rate in the steady turn (review: the unrotated
    attitudes read p = 1.53 per rad of aileron)."""
    from scipy.linalg import expm

    from lab.report.linear import _steady_state

    s_ = to_stability_axes(f4c_lateral.to_si())
    ss = _steady_state(s_)
    assert ss["left_out"] == ["psi"]
    A, B = s_.A, s_.B
    n = A.shape[0]
    M = expm(np.block([[A, B], [np.zeros((B.shape[1], n + B.shape[1]))]]) * 3000.0)
    X = M[:n, n:]                                              # ∫0^T e^{Aτ} dτ B: the unit-step response at T
    for k, st in enumerate(ss["states"]):
        j = s_.states.index(st)
        for col in range(B.shape[1]):
            assert ss["per_unit_input"][k][col] == pytest.approx(X[j, col], rel=1e-3, abs=1e-9), (st, col)
    assert all(v == 0.0 for v in ss["per_unit_input"][ss["states"].index("p")])


def test_a_step_says_which_way_the_data_roll_and_yaw():
    """The step titles read the direction from B: the lab's synthetic model (Cook's signs, L_ξ < 0)
    rolls right for ξ = −1°; the F-4C's data (L_ξ > 0) roll left, said as against Cook's signs."""
    from lab.report.linear import step_direction

    m = _lateral()
    assert step_direction(m, "xi", -math.radians(1.0)) == "rolls right at first"
    assert step_direction(m, "zeta", -math.radians(1.0)) == "yaws right at first"
    f4c, _ = read_model_file(book_dir() / "f4c_m06_35kft_lateral.toml", source="dimensionless")
    assert step_direction(to_stability_axes(f4c), "xi", -math.radians(1.0)) == (
        "rolls left at first: against Cook's signs, the data's own")


def test_the_approximations_become_exact_as_the_modes_separate():
    """With the roll-yaw coupling scaled by ε (l_v, l_r, n_p), the roll, spiral and Dutch-roll
    approximations' errors vanish with it (measured: in proportion to ε below 0.3; at ε = 1 they are
    2.3 %, 3.8 % and 6.0 %). Tenfold less coupling (0.1 → 0.01), at least fivefold less error, and
    below 0.1 % at ε = 0.01. A match with the wrong full mode, or an approximation that does not
    converge, fails."""
    def errs(eps):
        aps = approximations(_lateral(eps=eps))
        return (abs(_by(aps, "roll", "held").error["time_constant_rel"]),
                abs(_by(aps, "spiral", "quasi").error["time_constant_rel"]),
                abs(_by(aps, "dutch_roll", "p and φ held").error["wn_rel"]),
                abs(_by(aps, "dutch_roll", "p and φ held").error["zeta_abs"]))
    big, small = errs(0.1), errs(0.01)
    for b, s in zip(big, small):
        assert s < b / 5, (big, small)
    assert max(small) < 1e-3, small


def test_helpers_and_errors():
    A = np.array([[-1.0, 2.0], [0.5, -3.0]])
    assert held(A, [1])[0, 0] == -3.0
    assert quasi_steady(A, [0], [1])[0, 0] == pytest.approx(-1.0 - 2.0 * 0.5 / -3.0)
    with pytest.raises(LinearModelError, match="cannot settle"):
        quasi_steady(np.array([[0.0, 1.0], [1.0, 0.0]]), [0], [1])
    body = from_matrices(np.eye(4) * -1, np.zeros((4, 1)), states=["u", "w", "q", "theta"],
                         inputs=["eta"], frame="body")
    with pytest.raises(LinearModelError, match="without its trim incidence"):
        approximations(body)
    odd = from_matrices(-np.eye(2), np.zeros((2, 1)), states=["alpha", "q"], inputs=["eta"], frame="wind")
    with pytest.raises(LinearModelError, match="no reduced-order approximation"):
        approximations(odd)


@pytest.fixture(scope="module")
def slow_c172p():
    """The c172p slow (65 KCAS at 4000 ft): a trim incidence of several degrees, so the rotation
    into stability axes is visible."""
    from lab.flight.aircraft import Aircraft
    from lab.flight.linearise import linearise
    from lab.flight.trim import FlightCondition, trim

    ac = Aircraft.load("c172p")
    trim(ac, FlightCondition(altitude_m=4000 * U.FT_TO_M, V_cas_m_s=65 * U.KT_TO_M_S))
    return linearise(ac.fdm, as_flown=False).continuous


def test_a_jsbsim_model_rotated_into_stability_axes_has_their_kinematics(slow_c172p):
    """JSBSim's body-axis model at α_e ≈ 5°: in stability axes, level flight, gravity acts on u
    alone (A[w, θ] = −g sin γ_e ≈ 0 against −g sin θ_e in body axes) and the bank rate has no
    yaw-rate part (φ̇ = p_s / cos α_e: A[φ, r] ≈ 0 against tan θ_e in body axes). Tolerances: 2 % of
    the body-axis values (the trim's γ_e is within 0.1°, its residual)."""
    lon, lat = slow_c172p.longitudinal, slow_c172p.lateral
    a = lon.flight_condition["alpha_e"]
    assert math.degrees(a) > 3.0
    s_lon, s_lat = to_stability_axes(lon), to_stability_axes(lat)
    i = lon.states.index
    assert abs(lon.A[i("w"), i("theta")]) > 0.5                # body axes: −g sin θ_e
    assert abs(s_lon.A[i("w"), i("theta")]) < 0.02 * abs(lon.A[i("w"), i("theta")])
    g_local = math.hypot(lon.A[i("u"), i("theta")], lon.A[i("w"), i("theta")])   # JSBSim's, 9.78 here
    assert s_lon.A[i("u"), i("theta")] == pytest.approx(-g_local, rel=1e-3)
    j = lat.states.index
    assert abs(lat.A[j("phi"), j("r")]) == pytest.approx(math.tan(lat.flight_condition["theta_e"]), rel=0.01)
    assert abs(s_lat.A[j("phi"), j("r")]) < 0.02 * abs(lat.A[j("phi"), j("r")])
    for m, s in ((lon, s_lon), (lat, s_lat)):                 # a similarity: the same roots
        assert np.sort_complex(np.linalg.eigvals(s.A)) == pytest.approx(
            np.sort_complex(np.linalg.eigvals(m.A)), abs=1e-9)
    # on a light aircraft with well-separated modes the short period and roll approximations are
    # within 2 % and 5 % (Cook's remark that they are good; measured at 100 KCAS 0.0 % and 1.5 %)
    aps = approximations(lon) + approximations(lat)
    assert abs(_by(aps, "short_period", "held").error["wn_rel"]) < 0.02
    assert abs(_by(aps, "roll", "held").error["time_constant_rel"]) < 0.05


def test_flightlab_linear_prints_and_returns_the_approximations():
    out = subprocess.run([sys.executable, "-m", "lab.cli", "linear",
                          str(book_dir() / "f4c_m06_35kft_lateral.toml"), "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    modes = sorted({a["mode"] for a in d["approximations"]})
    assert modes == ["dutch_roll", "roll", "spiral"]
    roll = next(a for a in d["approximations"] if a["mode"] == "roll")
    assert roll["time_constant_s"] > 0 and "time_constant_rel" in roll["error"]
    txt = subprocess.run([sys.executable, "-m", "lab.cli", "linear",
                          str(book_dir() / "f4c_m06_35kft_lateral.toml")], capture_output=True, text=True,
                         timeout=120)
    assert txt.returncode == 0 and "Reduced-order approximations" in txt.stdout


def test_the_linear_report_draws_modes_content_and_responses(tmp_path, f104):
    """``flightlab linear MODEL --out DIR``: README, results.json and the figures, each a PNG; the
    mode content says what the modes are (the phugoid an exchange of speed and attitude at nearly
    constant incidence, |α| < 5 % of |θ|; the short period incidence and attitude at nearly constant
    speed, |u/V₀| < 5 % of |α|: Cook §6.1); a re-run into the same directory with another model
    removes the figures it no longer draws."""
    out = tmp_path / "rep"
    r = subprocess.run([sys.executable, "-m", "lab.cli", "linear",
                        str(book_dir() / "f104_sea_level_longitudinal.toml"), "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert names == ["README.md", "bode.png", "mode-content.png", "poles-longitudinal.png", "results.json",
                     "step-elevator.png"]
    for p in out.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 20_000
    res = json.loads((out / "results.json").read_text())
    content = {c["mode"]: dict(zip(c["states"], c["magnitude"])) for c in res["mode_content"]}
    ph, sp = content["phugoid"], content["short_period"]
    assert ph["α = w/V₀"] < 0.05 * ph["θ"] and ph["u/V₀"] > 0.3 * ph["θ"]
    assert sp["u/V₀"] < 0.05 * sp["α = w/V₀"]
    # the steady state of an elevator step: no pitch rate, and the incidence and attitude moved
    ss = res["steady_state"][0]
    eta = ss["inputs"].index("eta")
    X = dict(zip(ss["states"], (row[eta] for row in ss["per_unit_input"])))
    assert X["q"] == 0.0 and abs(X["w"]) > 1.0
    text = (out / "README.md").read_text()
    for heading in ("## Modes", "## Reduced-order approximations", "## Mode content", "## Steady state",
                    "## Transfer functions", "![Elevator step"):
        assert heading in text, heading
    r = subprocess.run([sys.executable, "-m", "lab.cli", "linear",
                        str(book_dir() / "f4c_m06_35kft_lateral.toml"), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in out.iterdir() if p.suffix == ".png")
    assert names == ["bode.png", "mode-content.png", "poles-lateral.png", "step-aileron.png", "step-rudder.png"]
    assert "wrote " in r.stdout and "5 figures" in r.stdout
