"""Eigenvalue sensitivities and the mode error budget (lab.ident.budget) against finite
differences and Monte Carlo."""
import numpy as np
import pytest

from lab.ident.budget import (budget_of, budget_text, concise_name, eigenvalue_sensitivity, mode_budget,
                              quantity_gradients)

# Cook's Example 4.x-like longitudinal matrix [u, w, q, theta]: a short period and a phugoid pair
A_LON = np.array([[-0.0453, 0.0363, 0.0, -0.183],
                  [-0.3717, -2.0354, 1.0, 0.0],
                  [0.3398, -7.0301, -2.9767, 0.0],
                  [0.0, 0.0, 1.0, 0.0]])
# a lateral one with real roll and spiral roots [v, p, r, phi]
A_LAT = np.array([[-0.1008, 0.0, -1.0, 0.1764],
                  [-5.6, -4.0, 0.8, 0.0],
                  [1.8, -0.1, -0.35, 0.0],
                  [0.0, 1.0, 0.0, 0.0]])


def _root(A, near):
    ev = np.linalg.eigvals(A)
    return ev[np.argmin(abs(ev - near))]


@pytest.mark.parametrize("A", [A_LON, A_LAT])
def test_sensitivity_is_the_finite_difference(A):
    h = 1e-7
    for lam0 in np.linalg.eigvals(A):
        if lam0.imag < 0:
            continue
        lam, S = eigenvalue_sensitivity(A, lam0)
        for i in range(4):
            for j in range(4):
                Ap = A.copy()
                Ap[i, j] += h
                fd = (_root(Ap, lam) - lam) / h
                # forward difference: truncation O(h) ~ 1e-7, rounding ~ 1e-16 / h ~ 1e-9
                assert abs(fd - S[i, j]) < 1e-5 * max(1.0, abs(S[i, j])), (lam, i, j)


def test_quantity_gradients_match_wn_zeta_and_time_constant():
    h = 1e-7
    lam, S = eigenvalue_sensitivity(A_LON, complex(-2.5, 2.6))       # the short period
    g = quantity_gradients(lam, S)
    Ap = A_LON.copy()
    Ap[2, 1] += h
    lp = _root(Ap, lam)
    assert (abs(lp) - abs(lam)) / h == pytest.approx(g["wn_rad_s"][2, 1], rel=1e-5)
    assert ((-lp.real / abs(lp)) - (-lam.real / abs(lam))) / h == pytest.approx(g["zeta"][2, 1], rel=1e-5)
    lam, S = eigenvalue_sensitivity(A_LAT, -4.0)                      # the roll root
    g = quantity_gradients(lam, S)
    assert set(g) == {"eigenvalue_1_s", "time_constant_s"}
    Ap = A_LAT.copy()
    Ap[1, 1] += h
    lp = _root(Ap, lam).real
    assert (-1 / lp + 1 / lam.real) / h == pytest.approx(g["time_constant_s"][1, 1], rel=1e-5)


def test_budget_matches_monte_carlo_and_its_shares_add_up():
    rng = np.random.default_rng(3)
    names = [f"A[{r},{c}]" for r in ("u", "w", "q") for c in ("u", "w", "q")] + ["B[q,eta]", "bias[q]"]
    states = ["u", "w", "q", "theta"]
    cells = [(i, j) for i in range(3) for j in range(3)]
    theta = np.array([A_LON[c] for c in cells] + [-10.0, 0.0])
    L = rng.normal(size=(11, 11)) * 0.002
    C = L @ L.T                                                  # a correlated covariance
    b = mode_budget(A_LON, states, complex(-2.5, 2.6), names, theta, C)
    # Monte Carlo of the short period's wn over the same covariance: linearised se within 3 %
    # (20000 draws: 0.5 % sampling error; the rest is the eigenvalue's curvature at this size)
    draws = rng.multivariate_normal(theta, C, size=20000)
    roots = []
    for d in draws:
        Ad = A_LON.copy()
        for k, c in enumerate(cells):
            Ad[c] = d[k]
        roots.append(_root(Ad, b.eigenvalue))
    roots = np.array(roots)
    assert b.quantities["wn_rad_s"]["linearised_se"] == pytest.approx(np.std(abs(roots)), rel=0.03)
    assert b.quantities["zeta"]["linearised_se"] == pytest.approx(np.std(-roots.real / abs(roots)), rel=0.03)
    for q in ("wn_rad_s", "zeta"):
        terms = b.quantities[q]["terms"]
        assert sum(t["share"] for t in terms) == pytest.approx(1.0, abs=1e-9)
        # B and the bias move no eigenvalue (sensitivity 0) but, correlated with A here, are listed
        # for the variance their exact knowledge would remove
        for t in terms:
            assert (t["sensitivity"] == 0.0) == (t["parameter"] in ("B[q,eta]", "bias[q]"))
        assert [t["explained"] for t in terms] == sorted((t["explained"] for t in terms), reverse=True)
        # the explained fraction is the variance lost by conditioning on the parameter: check the
        # first against the Gaussian conditional variance computed directly
        t0 = terms[0]
        k = names.index(t0["parameter"])
        g = np.zeros(len(names))
        for t in terms:
            g[names.index(t["parameter"])] = t["sensitivity"]
        keep = [i for i in range(len(names)) if i != k]
        C_cond = C[np.ix_(keep, keep)] - np.outer(C[keep, k], C[k, keep]) / C[k, k]
        var, var_cond = g @ C @ g, g[keep] @ C_cond @ g[keep]
        assert t0["explained"] == pytest.approx(1 - var_cond / var, rel=1e-9)
        assert 0.0 <= min(t["explained"] for t in terms) and max(t["explained"] for t in terms) <= 1.0 + 1e-12
    assert b.top("zeta", 1)[0]["derivative"] == concise_name(b.top("zeta", 1)[0]["parameter"])
    assert budget_text(b, "wn_rad_s").endswith("%") and budget_text(b, "wn_rad_s").count(",") == 2
    with pytest.raises(ValueError, match="covariance"):
        mode_budget(A_LON, states, complex(-2.5, 2.6), names, theta, C[:5, :5])


def test_concise_names():
    assert concise_name("A[q,u]") == "m_u"
    assert concise_name("B[q,eta]") == "m_eta"
    assert concise_name("A[alpha,q]") == "A[alpha,q]"       # an α-form row is not Cook's z row
    assert concise_name("A[w,q]") == "z_q"
    assert concise_name("A[p,v]") == "l_v"
    assert concise_name("A[r,r]") == "n_r"
    assert concise_name("A[theta,q]") == "A[theta,q]"      # a kinematic row keeps its matrix name
    assert concise_name("bias[q]") == "bias[q]"


def test_budget_of_a_real_root_matches_monte_carlo():
    # the roll root of A_LAT, its time constant T = -1/λ, with l_p and n_r uncertain
    names, states = ["A[p,p]", "A[r,r]", "B[p,xi]"], ["v", "p", "r", "phi"]
    C = np.diag([0.2, 0.05, 0.1]) ** 2
    b = mode_budget(A_LAT, states, -4.0, names, np.array([-4.0, -0.35, 1.0]), C)
    assert set(b.quantities) == {"eigenvalue_1_s", "time_constant_s"}
    rng = np.random.default_rng(5)
    T = []
    for lp, nr in rng.normal([-4.0, -0.35], [0.2, 0.05], size=(20000, 2)):
        Ad = A_LAT.copy()
        Ad[1, 1], Ad[2, 2] = lp, nr
        T.append(-1.0 / _root(Ad, b.eigenvalue).real)
    assert b.quantities["time_constant_s"]["linearised_se"] == pytest.approx(np.std(T), rel=0.03)
    tc = b.quantities["time_constant_s"]["terms"]
    assert tc[0]["derivative"] == "l_p" and tc[0]["explained"] > 0.9     # the roll is its damping's
    assert "B[p,xi]" not in [t["parameter"] for t in tc]                # uncorrelated, moves nothing
    assert b.condition >= 1.0


def test_broken_covariance_and_repeated_roots_give_no_budget():
    names, states = ["A[p,p]"], ["v", "p", "r", "phi"]
    b = mode_budget(A_LAT, states, -4.0, names, np.array([-4.0]), np.array([[np.nan]]))
    assert b.quantities["time_constant_s"]["linearised_se"] is None and b.quantities["time_constant_s"]["terms"] == []
    jordan = np.array([[-1.0, 1.0], [0.0, -1.0 + 1e-14]])
    with pytest.raises(ValueError, match="repeated"):
        eigenvalue_sensitivity(jordan, -1.0)

    class Result:                      # budget_of on a result whose mode root is repeated: None, no error
        parameter_names = ("A[u,u]",)
        parameters = np.array([-1.0])
        covariance = np.array([[1e-4]])

        class model:
            A = -np.eye(2)
            states = ("u", "w")

    class Mode:
        eigenvalue = -1.0

    assert budget_of(Result, Mode) is None
