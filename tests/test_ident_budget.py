"""Eigenvalue sensitivities and the mode error budget (lab.ident.budget) against finite
differences and Monte Carlo."""
import numpy as np
import pytest

from lab.ident.budget import (budget_text, concise_name, eigenvalue_sensitivity, mode_budget,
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
                # central-free forward difference: O(h) = 1e-7 relative, plus rounding ~1e-8/1e-7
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
    wn = []
    for d in draws:
        Ad = A_LON.copy()
        for k, c in enumerate(cells):
            Ad[c] = d[k]
        wn.append(abs(_root(Ad, b.eigenvalue)))
    assert b.quantities["wn_rad_s"]["linearised_se"] == pytest.approx(np.std(wn), rel=0.03)
    for q in ("wn_rad_s", "zeta"):
        terms = b.quantities[q]["terms"]
        assert sum(t["share"] for t in terms) == pytest.approx(1.0, abs=1e-9)
        assert {t["parameter"] for t in terms} <= set(names[:9])       # B and the bias move no eigenvalue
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
    assert concise_name("A[w,q]") == "z_q"
    assert concise_name("A[p,v]") == "l_v"
    assert concise_name("A[r,r]") == "n_r"
    assert concise_name("A[theta,q]") == "A[theta,q]"      # a kinematic row keeps its matrix name
    assert concise_name("B[q,eta]") == "B[q,eta]"
