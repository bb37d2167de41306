"""MIL-F-8785C levels of identified modes (lab.modes.flying_qualities): the limits as the
specification's tables give them, intervals that straddle a boundary, and n/α from a model.

The limit values asserted are the specification's (paragraph in each test), read back through the
package data file, so a mistyped limit or a class or category routed to the wrong row fails here.
"""
import math
from types import SimpleNamespace

import control
import numpy as np
import pytest

from lab.errors import SettingsError
from lab.modes.flying_qualities import (LEVEL_WORSE_THAN_3, assess_mode, assess_modes, default_mil_class,
                                        n_alpha_from_model, requirements, steady_n_alpha)


def osc(wn, zeta, wn_ci=None, zeta_ci=None):
    return {"wn_rad_s": wn, "zeta": zeta, "wn_ci95": wn_ci, "zeta_ci95": zeta_ci}


def test_the_data_file_keeps_its_provenance_and_every_table():
    req = requirements()
    assert "MIL-F-8785C" in req["source"]
    for mode in ("phugoid", "short_period", "dutch_roll", "roll", "spiral"):
        assert mode in req
    assert req["not_modelled"]["notes"]


def test_phugoid_levels_3_2_1_2():
    assert assess_mode("phugoid", osc(0.2, 0.05))["level"] == 1
    assert assess_mode("phugoid", osc(0.2, 0.03))["level"] == 2          # 0 <= zeta < 0.04
    # divergent: Level 3 while the time to double is at least 55 s (sigma <= ln2/55 = 0.0126 1/s)
    assert assess_mode("phugoid", osc(0.2, -0.05))["level"] == 3         # sigma 0.010
    assert assess_mode("phugoid", osc(0.2, -0.07))["level"] == LEVEL_WORSE_THAN_3   # sigma 0.014


def test_short_period_damping_table_iv_and_cap_figures_1_to_3():
    na = {"n_alpha_g_per_rad": 10.0, "ci95": [10.0, 10.0]}
    # zeta 0.32: Level 2 in Category A (Level 1 from 0.35), Level 1 in Category B (from 0.30)
    assert assess_mode("short_period", osc(5.0, 0.32), category="A", n_alpha=na)["level"] == 2
    assert assess_mode("short_period", osc(5.0, 0.32), category="B", n_alpha=na)["level"] == 1
    # CAP = 25/10 = 2.5: Level 1 (0.28-3.6 in A); omega 7 gives CAP 4.9: Level 2 (up to 10)
    assert assess_mode("short_period", osc(5.0, 0.7), category="A", n_alpha=na)["quantities"]["cap_1_s2_g"]["value"] == 2.5
    assert assess_mode("short_period", osc(7.0, 0.7), category="A", n_alpha=na)["level"] == 2
    # Category B's Level 1 CAP reaches down to 0.085; Category A's to 0.28
    slow = osc(1.2, 0.7)                                             # CAP 0.144
    assert assess_mode("short_period", slow, category="B", n_alpha=na)["level"] == 1
    assert assess_mode("short_period", slow, category="A", n_alpha=na)["level"] == 3   # below Level 2's 0.16
    # Category A's minimum omega_sp (1.0 Level 1, 0.6 Level 2), whatever the CAP
    assert assess_mode("short_period", osc(0.8, 0.7), category="A",
                       n_alpha={"n_alpha_g_per_rad": 1.0, "ci95": [1.0, 1.0]})["level"] == 2
    # no n/alpha: the CAP is not assessed, and the report says so
    r = assess_mode("short_period", osc(5.0, 0.7))
    assert r["level"] == 1 and "cap_1_s2_g" not in r["quantities"] and any("CAP not assessed" in n for n in r["notes"])
    assert assess_mode("short_period", osc(5.0, 0.1))["level"] == LEVEL_WORSE_THAN_3   # below 0.15


def test_dutch_roll_table_vi_by_class_and_category():
    dr = osc(2.4, 0.18)                         # zeta*omega 0.43
    assert assess_mode("dutch_roll", dr, mil_class="I", category="A")["level"] == 2   # needs zeta 0.19
    assert assess_mode("dutch_roll", dr, mil_class="I", category="B")["level"] == 1   # needs 0.08
    slow = osc(0.7, 0.25)                       # omega below Class I's 1.0 in A and C; zeta*omega 0.175
    assert assess_mode("dutch_roll", slow, mil_class="I", category="C")["level"] == 2
    assert assess_mode("dutch_roll", slow, mil_class="II-L", category="C")["level"] == 1
    assert assess_mode("dutch_roll", slow, mil_class="II-C", category="C")["level"] == 2
    # Category C's zeta*omega minimum: 0.15 for Classes I, II-C and IV, 0.10 for II-L and III
    mid = osc(1.2, 0.1)                         # zeta*omega 0.12
    assert assess_mode("dutch_roll", mid, mil_class="III", category="C")["level"] == 1
    assert assess_mode("dutch_roll", mid, mil_class="I", category="C")["level"] == 2
    assert assess_mode("dutch_roll", osc(2.0, 0.03), category="B")["level"] == 2      # zeta*omega 0.06 >= 0.05
    assert assess_mode("dutch_roll", osc(2.0, 0.01), category="B")["level"] == 3
    assert assess_mode("dutch_roll", osc(2.0, -0.01), category="B")["level"] == LEVEL_WORSE_THAN_3


def test_roll_table_vii_and_spiral_table_viii():
    assert assess_mode("roll", {"time_constant_s": 1.2}, mil_class="I", category="A")["level"] == 2
    assert assess_mode("roll", {"time_constant_s": 1.2}, mil_class="III", category="A")["level"] == 1
    assert assess_mode("roll", {"time_constant_s": 1.2}, mil_class="I", category="B")["level"] == 1
    assert assess_mode("roll", {"time_constant_s": 12.0})["level"] == LEVEL_WORSE_THAN_3
    ln2 = math.log(2)
    # a stable spiral meets every level; a divergent one by its time to double
    assert assess_mode("spiral", {"eigenvalue_1_s": -0.02})["level"] == 1
    t2_15 = {"eigenvalue_1_s": ln2 / 15.0}
    # Table VIII is by flight-phase category, for every class: A and C 12 s, B 20 s
    assert assess_mode("spiral", t2_15, mil_class="I", category="A")["level"] == 1
    assert assess_mode("spiral", t2_15, mil_class="III", category="A")["level"] == 1
    assert assess_mode("spiral", t2_15, mil_class="II-L", category="C")["level"] == 1
    assert assess_mode("spiral", t2_15, mil_class="I", category="B")["level"] == 2
    assert assess_mode("spiral", t2_15, mil_class="III", category="B")["level"] == 2
    assert assess_mode("spiral", {"eigenvalue_1_s": ln2 / 5.0})["level"] == 3
    assert assess_mode("spiral", {"eigenvalue_1_s": ln2 / 3.0})["level"] == LEVEL_WORSE_THAN_3


def test_an_interval_across_a_boundary_does_not_decide_the_level():
    r = assess_mode("dutch_roll", osc(2.4, 0.185, [2.3, 2.5], [0.17, 0.20]), mil_class="I", category="A")
    assert r["level"] == 2 and r["level_ci95"] == [1, 2] and r["decided"] is False
    assert "interval Level 1 to Level 2" in r["level_text"]
    inside = assess_mode("spiral", {"eigenvalue_1_s": -0.01, "eigenvalue_ci95": [-0.02, 0.01]})
    assert inside["level_ci95"] == [1, 1] and inside["decided"]
    # a two-sided band spanned from below to above (zeta 0.2-2.5 in Category A): Level 1 inside,
    # past Level 2's 2.0 above and below Level 2's 0.25 beneath
    wide = assess_mode("short_period", osc(5.0, 0.8, [4.9, 5.1], [0.2, 2.5]), category="A")
    assert wide["level"] == 1 and wide["level_ci95"] == [1, 3]
    # a truth beside the estimate gets its own level
    assert assess_mode("roll", {"time_constant_s": 0.9}, mil_class="I", category="A",
                       truth={"time_constant_s": 1.1})["truth_level"] == 2


def test_bad_class_or_category_is_one_clear_error():
    with pytest.raises(SettingsError, match="class 'V'.*I \\(small, light\\)"):
        assess_mode("roll", {"time_constant_s": 0.5}, mil_class="V")
    with pytest.raises(SettingsError, match="category 'D'"):
        assess_modes([], mil_class="I", category="D")
    assert default_mil_class("light") == "I" and default_mil_class("commuter") == "II-L"
    assert default_mil_class("jet") == "III"


def _model(A, B, U):
    sys = control.ss(A, B, np.eye(4), np.zeros((4, 1)), states=["u", "w", "q", "theta"], inputs=["eta"])
    return SimpleNamespace(sys=sys, flight_condition={"U_e": U})


def test_steady_n_alpha_is_the_elevator_steps_steady_state():
    U, g = 60.0, 9.80665
    Zw, Mw, Mq, Meta = -2.0, -0.05, -3.0, -10.0
    # without the elevator's and the pitch rate's lift the steady state is the partial -Z_w U/g
    A = np.array([[-0.02, 0.05, 0.0, -g], [-0.3, Zw, U, 0.0], [0.0, Mw, Mq, 0.0], [0.0, 0.0, 1.0, 0.0]])
    B = np.array([[0.0], [0.0], [Meta], [0.0]])
    assert steady_n_alpha(A, B, ["u", "w", "q", "theta"], ["eta"], U) == pytest.approx(-Zw * U / g, rel=1e-12)
    # with Z_eta: solve the two steady equations by hand
    Zeta = -5.0
    B2 = np.array([[0.0], [Zeta], [Meta], [0.0]])
    w, q = np.linalg.solve([[Zw, U], [Mw, Mq]], [-Zeta, -Meta])
    assert steady_n_alpha(A, B2, ["u", "w", "q", "theta"], ["eta"], U) == pytest.approx(U * U * q / (g * w), rel=1e-12)
    assert U * U * q / (g * w) < -Zw * U / g        # the elevator's download takes some of the lift


def test_n_alpha_standard_error_agrees_with_monte_carlo():
    """The delta-method standard error against the spread of n/α over 4000 draws from the same
    covariance (the map is smooth at 2 % parameter errors, so they agree within 5 %, the Monte
    Carlo's own sampling error being 1.1 %)."""
    U, g = 60.0, 9.80665
    A = np.array([[-0.02, 0.05, 0.0, -g], [-0.3, -2.0, U, 0.0], [0.0, -0.05, -3.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    B = np.array([[0.0], [-5.0], [-10.0], [0.0]])
    names = ["A[w,w]", "A[w,q]", "A[q,w]", "A[q,q]", "B[w,eta]", "B[q,eta]"]
    p = np.array([A[1, 1], A[1, 2], A[2, 1], A[2, 2], B[1, 0], B[2, 0]])
    sd = 0.02 * np.abs(p)
    corr = np.eye(6)
    corr[0, 2] = corr[2, 0] = 0.5                                    # correlated Z_w and M_w
    cov = corr * np.outer(sd, sd)
    res = SimpleNamespace(model=_model(A, B, U), A=A, B=B, parameter_names=tuple(names), covariance=cov)
    na = n_alpha_from_model(res, method="test")
    rng = np.random.default_rng(7)
    draws = rng.multivariate_normal(p, cov, size=4000)
    vals = []
    for d in draws:
        A2, B2 = A.copy(), B.copy()
        A2[1, 1], A2[1, 2], A2[2, 1], A2[2, 2], B2[1, 0], B2[2, 0] = d
        vals.append(steady_n_alpha(A2, B2, ["u", "w", "q", "theta"], ["eta"], U))
    assert na["n_alpha_g_per_rad"] == pytest.approx(steady_n_alpha(A, B, ["u", "w", "q", "theta"], ["eta"], U))
    assert na["se"] == pytest.approx(np.std(vals), rel=0.05)
    # the interval takes the fit's own critical value: z without a lag window, the fixed-b value
    # of the window's bandwidth fraction with one (it had been 1.96 whatever the fit's intervals took)
    assert na["ci95"] == pytest.approx([na["n_alpha_g_per_rad"] - 1.959964 * na["se"],
                                        na["n_alpha_g_per_rad"] + 1.959964 * na["se"]], rel=1e-6)
    from lab.ident.fixed_b import critical_value

    windowed = n_alpha_from_model(SimpleNamespace(**{**vars(res), "settings": {"covariance_bandwidth_fraction": 0.1}}))
    c = critical_value(0.1, 0.95, "bartlett")
    assert c > 2.2 and windowed["critical_value"] == pytest.approx(c)
    assert windowed["ci95"][1] - windowed["n_alpha_g_per_rad"] == pytest.approx(c * na["se"], rel=1e-9)
    # a model without w or eta gives no n/alpha
    lat = SimpleNamespace(model=SimpleNamespace(sys=control.ss(-np.eye(2), np.ones((2, 1)), np.eye(2), 0,
                                                                 states=["p", "r"], inputs=["xi"]),
                                                flight_condition={"U_e": U}),
                          A=-np.eye(2), B=np.ones((2, 1)), parameter_names=("A[p,p]",), covariance=np.eye(1))
    assert n_alpha_from_model(lat) is None


def test_derived_quantities_take_interval_arithmetic_and_say_what_has_no_interval():
    # the phugoid's sigma = -zeta*omega over the box: zeta [-0.2, 0.05] with omega exact reaches
    # sigma 0.04 1/s, past Level 3's ln2/55 = 0.0126, so the worst level is worse than Level 3
    ph = assess_mode("phugoid", osc(0.2, 0.02, None, [-0.2, 0.05]))
    assert ph["level"] == 2 and ph["level_ci95"] == [1, LEVEL_WORSE_THAN_3]
    assert ph["decided"] is None and any("no finite 95 % interval for wn_rad_s" in n for n in ph["notes"])
    assert ph["quantities"]["sigma_1_s"]["ci95"] is None               # its omega factor has none
    # a NaN interval is no interval: not "decided"
    r = assess_mode("roll", {"time_constant_s": 0.5, "time_constant_ci95": [float("nan"), float("nan")]})
    assert r["level"] == 1 and r["decided"] is None
    # a negative time constant (a divergent roll mode) meets no level
    assert assess_mode("roll", {"time_constant_s": -2.0})["level"] == LEVEL_WORSE_THAN_3
    # the Dutch roll's zeta*omega interval from its factors' (all four corner products)
    dr = assess_mode("dutch_roll", osc(2.0, 0.1, [1.8, 2.2], [-0.05, 0.2]))
    assert dr["quantities"]["zeta_wn_rad_s"]["ci95"] == pytest.approx([-0.11, 0.44])
    assert dr["level_ci95"] == [1, LEVEL_WORSE_THAN_3] and dr["decided"] is False


def test_cap_interval_and_a_non_positive_n_alpha():
    sp = osc(4.0, 0.6, [3.8, 4.2], [0.55, 0.65])
    r = assess_mode("short_period", sp, n_alpha={"n_alpha_g_per_rad": 8.0, "ci95": [7.0, 9.0]})
    assert r["quantities"]["cap_1_s2_g"]["value"] == pytest.approx(2.0)
    assert r["quantities"]["cap_1_s2_g"]["ci95"] == pytest.approx([3.8 ** 2 / 9.0, 4.2 ** 2 / 7.0])   # 1.60-2.52
    assert r["level_ci95"] == [1, 1] and r["decided"]
    # n/alpha's interval reaching 0: the CAP's has no upper bound, said, and spans to Level 3
    wide = assess_mode("short_period", sp, n_alpha={"n_alpha_g_per_rad": 8.0, "ci95": [-1.0, 17.0]})
    assert wide["quantities"]["cap_1_s2_g"]["ci95"][1] is None and wide["level_ci95"] == [1, 3]
    assert any("no upper bound" in n for n in wide["notes"])
    # n/alpha not positive: no CAP, and the reason is the n/alpha, not a missing method
    neg = assess_mode("short_period", sp, n_alpha={"n_alpha_g_per_rad": -5.0, "ci95": [-7.0, -3.0]})
    assert "cap_1_s2_g" not in neg["quantities"] and any("is not positive" in n for n in neg["notes"])
    assert not any("no derivative method" in n for n in neg["notes"]) and "(CAP not assessed)" in neg["level_text"]
    zero = assess_mode("short_period", sp, n_alpha={"n_alpha_g_per_rad": 0.0, "ci95": [-1.0, 1.0]})
    assert "cap_1_s2_g" not in zero["quantities"] and any("is not positive" in n for n in zero["notes"])
    # the Level-3 note is the CAP's: a Table IV zeta at Level 3 does not raise it
    low_z = assess_mode("short_period", osc(4.0, 0.18), n_alpha={"n_alpha_g_per_rad": 8.0, "ci95": [8.0, 8.0]})
    assert low_z["level"] == 3 and not any("CAP band" in n for n in low_z["notes"])
    high_cap = assess_mode("short_period", osc(12.0, 0.6), n_alpha={"n_alpha_g_per_rad": 8.0, "ci95": [8.0, 8.0]})
    assert high_cap["level"] == 3 and any("CAP band" in n for n in high_cap["notes"])   # CAP 18 > 10


def test_class_and_category_are_read_in_either_case():
    assert assess_mode("roll", {"time_constant_s": 1.2}, mil_class="ii-l", category="a")["level"] == 1
    assert assess_modes([], mil_class="iii", category="c")["mil_class"] == "III"


def test_the_chart_draws_what_was_assessed(tmp_path):
    from lab.report.modes import flying_qualities_panels, plot_flying_qualities

    sp = {"name": "short_period", "identified": osc(4.0, 0.6, [3.8, 4.2], [0.55, 0.65]),
          "truth": osc(4.1, 0.62)}
    dr = {"name": "dutch_roll", "identified": osc(2.0, 0.15, [1.9, 2.1], [0.13, 0.17]), "truth": osc(2.05, 0.15)}
    # a short period without an identified n/alpha (the truth's alone): no short-period chart, and
    # the Dutch roll's is still drawn
    fq = assess_modes([sp, dr], mil_class="I", category="B", truth_n_alpha={"n_alpha_g_per_rad": 8.0})
    assert [k for k, _ in flying_qualities_panels(fq)] == ["dr"]
    plot_flying_qualities(fq, tmp_path / "dr.png")
    fq2 = assess_modes([sp, dr], mil_class="I", category="A", n_alpha={"n_alpha_g_per_rad": 8.0, "ci95": [7.0, 9.0]},
                       truth_n_alpha={"n_alpha_g_per_rad": 8.2})
    assert [k for k, _ in flying_qualities_panels(fq2)] == ["sp", "dr"]
    plot_flying_qualities(fq2, tmp_path / "both.png")
    for name in ("dr.png", "both.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert flying_qualities_panels(assess_modes([], mil_class="I")) == []
    with pytest.raises(ValueError, match="neither"):
        plot_flying_qualities(assess_modes([], mil_class="I"), tmp_path / "none.png")


def test_n_alpha_comes_from_a_fit_the_pipeline_would_report():
    """An output-error fit that did not converge is passed over for n/α as the pipeline passes it
    over for the estimate; in turbulence instrumental variables come first."""
    from lab.modes.campaign import identified_n_alpha

    U, g = 60.0, 9.80665
    A = np.array([[-0.02, 0.05, 0.0, -g], [-0.3, -2.0, U, 0.0], [0.0, -0.05, -3.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    names = ("A[w,w]", "A[w,q]", "A[q,w]", "A[q,q]", "B[w,eta]", "B[q,eta]")

    def fit(zeta_eta):
        B = np.array([[0.0], [zeta_eta], [-10.0], [0.0]])
        return SimpleNamespace(model=_model(A, B, U), A=A, B=B, parameter_names=names, covariance=1e-6 * np.eye(6))

    results = {"output_error": fit(-1.0), "instrumental_variable": fit(-2.0), "equation_error": fit(-3.0)}
    est = {"output_error": {"converged": False}, "instrumental_variable": {}, "equation_error": {}, "modal": {}}
    still = SimpleNamespace(results=results, estimates=est, turbulent=False)
    # still air: the pipeline's order output error, least squares, instrumental variables
    assert identified_n_alpha(still, "modal")["method"].startswith("equation_error")
    est["output_error"] = {"converged": True}
    assert identified_n_alpha(still, "modal")["method"].startswith("output_error")
    gusty = SimpleNamespace(results=results, estimates=est, turbulent=True)
    assert identified_n_alpha(gusty, "modal")["method"].startswith("instrumental_variable")
    assert identified_n_alpha(gusty, "equation_error")["method"].startswith("equation_error")
    assert identified_n_alpha(None, None) is None
    # the speed of n/α = U² q/(g w): the test point's trim when the identification had one, whatever
    # the model's flight condition says (its U_e here 60 m/s), else the model's; n/α goes as U²
    plain = identified_n_alpha(gusty, "modal")
    assert plain["U_e_m_s"] == 60.0 and plain["speed_reference"] == "the record's mean before the input"
    trimmed = SimpleNamespace(results=results, estimates=est, turbulent=True,
                              operating_point={"V_tas_m_s": 63.0, "alpha_rad": 0.1})
    na = identified_n_alpha(trimmed, "modal")
    assert na["U_e_m_s"] == pytest.approx(63.0 * math.cos(0.1), rel=1e-12)
    assert na["speed_reference"].startswith("the test point's trim speed")
    assert na["n_alpha_g_per_rad"] == pytest.approx(plain["n_alpha_g_per_rad"] * (63.0 * math.cos(0.1) / 60.0) ** 2,
                                                    rel=1e-9)


def test_a_divergent_spiral_is_also_given_as_its_time_to_double():
    """MIL-F-8785C 3.3.1.3 states the spiral in its time to double (review: the report gave only λ)."""
    from lab.modes.flying_qualities import assess_mode

    r = assess_mode("spiral", {"eigenvalue_1_s": 0.00166, "eigenvalue_ci95": [0.00155, 0.00177]}, mil_class="II-L",
                    truth={"eigenvalue_1_s": 0.00169})
    t2 = r["quantities"]["time_to_double_s"]
    assert t2["value"] == pytest.approx(math.log(2) / 0.00166)
    assert t2["ci95"] == pytest.approx([math.log(2) / 0.00177, math.log(2) / 0.00155])
    assert t2["truth"] == pytest.approx(math.log(2) / 0.00169)
    stable = assess_mode("spiral", {"eigenvalue_1_s": -0.02, "eigenvalue_ci95": [-0.03, -0.01]}, mil_class="I")
    assert "time_to_double_s" not in stable["quantities"]
