"""Augmented states and derived outputs (Ex 5.8, 5.7; 2.34)."""
import numpy as np
import pytest

from lab.linear import (analyse, read_model_file, transfer_function, with_alpha, with_beta,
                        with_engine_lag, with_flight_path_angle, with_height, from_matrices,
                        model_from_dict)
from lab.linear.book import book_dir


def _f104():
    return read_model_file(book_dir() / "f104_sea_level_longitudinal.toml")[0]


def test_alpha_replacing_w_keeps_the_dynamics():
    m = _f104()
    ma = with_alpha(m)
    assert ma.states == ("u", "alpha", "q", "theta") and ma.state_units[1] == "rad"
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ma.A)),
                               np.sort_complex(np.linalg.eigvals(m.A)), rtol=1e-10)
    ta = transfer_function(ma, "alpha", "eta")
    tw = transfer_function(m, "w", "eta")
    assert ta.gain == pytest.approx(tw.gain / 305.0, rel=1e-12)  # alpha = w / V0


def test_ex_5_8_augmented_model():
    m = with_flight_path_angle(with_alpha(with_height(_f104())))
    assert m.states == ("u", "alpha", "q", "theta", "h") and m.outputs[-1] == "gamma"
    an = analyse(m)
    assert sorted(x.name for x in an.modes) == ["other", "phugoid", "short_period"]
    h = transfer_function(m, "h", "eta")
    assert h.gain == pytest.approx(22.121, rel=1e-3)  # book 22.121 (Ex 5.8)
    assert sorted(h.zeros.real) == pytest.approx([-5.085, -0.036, 4.636], abs=1e-3)
    g = transfer_function(m, "gamma", "eta")
    # gamma = theta - alpha and hdot = V0 gamma (wind axes): N_h = V0 N_gamma / s
    assert g.gain * 305.0 == pytest.approx(h.gain, rel=1e-9)


def test_beta_and_body_axes_alpha():
    lat = model_from_dict(__import__("tomllib").load(
        open(book_dir() / "f4c_m06_35kft_lateral.toml", "rb")))
    mb = with_beta(lat)
    assert mb.states[0] == "beta"
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(mb.A)),
                               np.sort_complex(np.linalg.eigvals(lat.A)), rtol=1e-9, atol=1e-12)


def test_engine_lag_adds_the_root_minus_one_over_T():
    A = np.array([[-0.02, 0.1, 0, -9.81], [-0.2, -0.8, 100, 0], [0, -0.05, -1.0, 0], [0, 0, 1, 0]])
    B = np.array([[0.0, 1e-3], [-5.0, 0.0], [-8.0, 1e-5], [0, 0]])
    m = from_matrices(A, B, states=["u", "w", "q", "theta"], inputs=["eta", "tau"],
                      flight_condition=dict(V0=100.0))
    ml = with_engine_lag(m, 2.0, 5000.0)
    assert ml.states[-1] == "tau" and ml.inputs == ("eta", "epsilon")
    eig = np.linalg.eigvals(ml.A)
    assert np.min(np.abs(eig + 0.5)) < 1e-12
    # steady-state thrust per unit throttle = k_tau
    t = transfer_function(ml, "tau", "epsilon")
    assert t.dc_gain() == pytest.approx(5000.0, rel=1e-12)
    assert [x.name for x in analyse(ml).modes].count("other") == 1
