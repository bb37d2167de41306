"""Modes: parameters (5.25-5.27), classification, eigenvector content; ordering invariance."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lab.linear import analyse, modal_analysis, mode_parameters, model_from_dict
from lab.linear.book import book_dir
from lab.linear.modelfile import read_model_file


def test_mode_parameters_of_a_pair_and_a_real_root():
    p = mode_parameters(complex(-0.4459, 2.1644))
    assert p["wn_rad_s"] == pytest.approx(math.hypot(0.4459, 2.1644), rel=1e-12)
    assert p["zeta"] == pytest.approx(0.4459 / math.hypot(0.4459, 2.1644), rel=1e-12)
    assert p["wd_rad_s"] == 2.1644 and p["period_s"] == pytest.approx(2 * math.pi / 2.1644)
    assert p["time_to_half_s"] == pytest.approx(math.log(2) / 0.4459)
    r = mode_parameters(0.05)
    assert r["time_constant_s"] == pytest.approx(20.0) and r["time_to_double_s"] == pytest.approx(
        math.log(2) / 0.05) and not r["stable"]


def test_f104_modes_and_errata_values():
    m, _ = read_model_file(book_dir() / "f104_sea_level_longitudinal.toml")
    an = analyse(m)
    sp, ph = an.mode("short_period"), an.mode("phugoid")
    # the errata's corrected values, printed to 3 figures: 0.5%
    assert sp.wn_rad_s == pytest.approx(2.21, rel=5e-3)
    assert sp.zeta == pytest.approx(0.202, rel=5e-3)
    assert ph.wn_rad_s == pytest.approx(0.1483, rel=5e-3)
    # the book's "2.1644" is the damped frequency
    assert sp.wd_rad_s == pytest.approx(2.1644, rel=5e-3)
    # mode content: the phugoid is mostly u, the short period mostly w (ft/s vs rad)
    assert max(ph.content(), key=ph.content().get) == "u"


def test_lateral_modes_named():
    m = model_from_dict(__import__("tomllib").load(open(book_dir() / "f4c_m06_35kft_lateral.toml",
                                                        "rb")))
    names = sorted(x.name for x in analyse(m).modes)
    assert names == ["dutch_roll", "heading", "roll", "spiral"]
    assert analyse(m).mode("heading").eigenvalue == 0


def _stable_matrix(data, n):
    M = np.array(data.draw(st.lists(st.floats(-3, 3, allow_nan=False), min_size=n * n,
                                    max_size=n * n))).reshape(n, n)
    shift = max(np.linalg.eigvals(M).real) + data.draw(st.floats(0.05, 2.0))
    return M - shift * np.eye(n)


@settings(max_examples=60, deadline=None, derandomize=True)  # same examples on every CI run
@given(data=st.data(), axes=st.sampled_from(["longitudinal", "lateral"]))
def test_classification_invariant_to_state_order(data, axes):
    states = ["u", "w", "q", "theta"] if axes == "longitudinal" else ["v", "p", "r", "phi", "psi"]
    n = len(states)
    A = _stable_matrix(data, n)
    perm = data.draw(st.permutations(list(range(n))))
    P = np.eye(n)[perm]
    a1 = modal_analysis(A, states)
    a2 = modal_analysis(P @ A @ P.T, [states[i] for i in perm])

    def key(an):
        return sorted((m.name, round(m.eigenvalue.real, 6), round(m.eigenvalue.imag, 6))
                      for m in an.modes)

    k1, k2 = key(a1), key(a2)
    # eigenvalues of permuted matrices agree to round-off; names must be identical
    assert [k[0] for k in k1] == [k[0] for k in k2]
    for (n1, r1, i1), (n2, r2, i2) in zip(k1, k2):
        assert abs(r1 - r2) < 1e-5 and abs(i1 - i2) < 1e-5
    # and the content per named state is the same
    for m1 in a1.modes:
        m2 = min((m for m in a2.modes if m.name == m1.name),
                 key=lambda m: abs(m.eigenvalue - m1.eigenvalue))
        c1, c2 = m1.content(), m2.content()
        if abs(m1.eigenvalue - m2.eigenvalue) < 1e-8 and len([x for x in a1.eigenvalues
                                                              if abs(x - m1.eigenvalue) < 1e-6]) == 1:
            for s in states:
                assert c1[s] == pytest.approx(c2[s], abs=1e-6)


def test_coupled_model_split_into_axes():
    lon = model_from_dict(__import__("tomllib").load(
        open(book_dir() / "f4c_m06_35kft_longitudinal.toml", "rb")))
    lat = model_from_dict(__import__("tomllib").load(
        open(book_dir() / "f4c_m06_35kft_lateral.toml", "rb")))
    A = np.zeros((9, 9))
    A[:4, :4] = lon.A
    A[4:, 4:] = lat.A
    an = modal_analysis(A, list(lon.states) + list(lat.states), velocity_scale=178.0)
    names = sorted(m.name for m in an.modes)
    assert names == sorted(["short_period", "phugoid", "roll", "spiral", "dutch_roll", "heading"])


def test_an_added_engine_state_keeps_its_own_root_out_of_the_lateral_names():
    """A twin's differential propeller speed dn has a real root between the spiral and the roll
    (jetstream: -0.96 1/s). Named by size alone it was called the spiral (and the spiral 'other');
    the root the added state owns (participation over half) is set aside first. Numbers: the
    jetstream's flown lateral model at 10 000 ft, 160 KCAS (SI; dn in rad/s), its propeller
    couplings r -> dn 3.19 and dn -> r 0.0079 from the flown linearisation."""
    A = np.array([
        [-0.1041, 1.8018, -28.9157, 9.7522, 0.0026],
        [-0.2236, -2.7207, 0.6876, 0.0007, -0.0001],
        [0.1093, -0.1069, -0.4461, 0.0043, 0.0079],
        [0.0, 1.0028, 0.0620, 0.0, 0.0],
        [0.0010, -0.0322, 3.1928, 0.0, -0.9611],
    ])
    an = modal_analysis(A, ["v", "p", "r", "phi", "dn"], axes="lateral")
    by = {m.name: m for m in an.modes}
    assert set(by) == {"roll", "spiral", "dutch_roll", "other"}
    assert by["other"].eigenvalue.real == pytest.approx(-0.96, abs=0.05)
    assert abs(by["spiral"].eigenvalue) < 0.05 and by["roll"].eigenvalue.real < -2.0
    # without the added state the same airframe names the same three modes
    base = {m.name for m in modal_analysis(A[:4, :4], ["v", "p", "r", "phi"], axes="lateral").modes}
    assert base == {"roll", "spiral", "dutch_roll"}
