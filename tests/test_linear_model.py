"""Model construction (Cook 4.65-4.66): dimensional, dimensionless, concise; model files."""
import math
import tomllib

import numpy as np
import pytest

from lab.errors import LinearModelError, ModelFileError
from lab.linear import (from_matrices, longitudinal_from_dimensional,
                        longitudinal_from_dimensionless, model_from_dict, read_model_file,
                        write_model_file)
from lab.linear.book import book_dir


def _doc(name):
    with open(book_dir() / name, "rb") as fh:
        return tomllib.load(fh)


def test_f104_dimensional_gives_the_printed_concise_matrix():
    # Tolerance: the printed concise matrix (Ex 5.7) is rounded to 4 figures: 0.5% per element,
    # absolute 1e-12 for the structural zeros.
    doc = _doc("f104_sea_level_longitudinal.toml")
    fc = doc["flight_condition"]
    m = longitudinal_from_dimensional(doc["dimensional_derivatives"], mass=fc["mass_slug"],
                                      I_y=fc["I_y_slug_ft2"], V0=fc["U_e_ft_s"], g=fc["g_ft_s2"],
                                      length_unit="ft")
    A_b = np.array(doc["concise"]["A"])
    B_b = np.array(doc["concise"]["B"])
    np.testing.assert_allclose(m.A, A_b, rtol=5e-3, atol=1e-12)
    np.testing.assert_allclose(m.B, B_b, rtol=5e-3, atol=1e-12)
    assert m.states == ("u", "w", "q", "theta") and m.inputs == ("eta",)
    assert m.state_units == ("ft/s", "ft/s", "rad/s", "rad")
    # M, A', B' kept for teaching, and A = M^-1 A' exactly
    np.testing.assert_allclose(m.M @ m.A, m.A_prime, rtol=1e-12, atol=1e-9)
    assert m.frame == "wind" and m.source == "dimensional"


def test_f4c_dimensionless_normalisation_of_ex_4_3():
    # Ex 4.3's M and A' values are printed rounded: half a unit of the last printed digit.
    m = model_from_dict(_doc("f4c_m06_35kft_longitudinal.toml"), source="dimensionless")
    assert m.M[0, 0] == pytest.approx(10.569, abs=5e-4)
    assert m.M[1, 1] == pytest.approx(10.580, abs=5e-4)
    assert m.M[2, 1] == pytest.approx(0.0162, abs=5e-5)
    assert m.M[2, 2] == pytest.approx(20.30, abs=5e-3)  # the book's 2.03 is an erratum
    assert m.A_prime[1, 2] == pytest.approx(1850.10, abs=5e-2)
    assert m.A_prime[0, 3] == pytest.approx(-102.29, abs=5e-3)
    assert m.frame == "body"
    assert m.flight_condition["U_e"] == pytest.approx(175.61, rel=1e-4)


def test_lateral_dimensionless_structure():
    m = model_from_dict(_doc("f4c_m06_35kft_lateral.toml"))
    assert m.states == ("v", "p", "r", "phi", "psi") and m.inputs == ("xi", "zeta")
    # kinematic rows are exact
    np.testing.assert_array_equal(m.A[3], [0, 1, 0, 0, 0])
    np.testing.assert_array_equal(m.A[4], [0, 0, 1, 0, 0])
    # g cos(theta_e) term: exact to round-off
    assert m.A[0, 3] == pytest.approx(9.81 * math.cos(math.radians(9.4)), rel=1e-12)


def test_missing_derivatives_are_zero_and_unknown_ones_raise():
    base = dict(V0=100.0, rho=1.2, S=20.0, cbar=2.0, mass=5000.0, I_y=2e4, g=9.81)
    m = longitudinal_from_dimensionless({"Z_w": -4.0, "M_q": -10.0, "M_eta": -1.0}, **base)
    assert m.A[0, 0] == 0.0
    with pytest.raises(LinearModelError, match="unknown longitudinal derivative"):
        longitudinal_from_dimensionless({"Z_alpha": -4.0}, **base)
    with pytest.raises(LinearModelError, match="positive speed"):
        longitudinal_from_dimensionless({"Z_w": -4.0}, **{**base, "V0": 0.0})


def test_from_matrices_checks_shapes_and_names():
    with pytest.raises(LinearModelError, match="shape"):
        from_matrices(np.eye(3), np.zeros((3, 1)), states=["u", "w", "q", "theta"], inputs=["eta"])
    with pytest.raises(LinearModelError, match="duplicate"):
        from_matrices(np.eye(2), np.zeros((2, 1)), states=["u", "u"], inputs=["eta"])
    m = from_matrices(-np.eye(2), [[1.0], [0.0]], states=["q", "theta"], inputs=["eta"])
    assert m.outputs == ("q", "theta") and m.axes == "longitudinal"


def test_to_si_scales_feet():
    doc = _doc("f104_sea_level_longitudinal.toml")
    m = model_from_dict(doc, source="dimensional")
    si = m.to_si()
    assert si.state_units[0] == "m/s"
    # eigenvalues do not depend on units (exact to round-off)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(si.A)),
                               np.sort_complex(np.linalg.eigvals(m.A)), rtol=1e-10)
    # the w row of B scales by 0.3048 (ft/s^2/rad -> m/s^2/rad)
    assert si.B[1, 0] == pytest.approx(0.3048 * m.B[1, 0], rel=1e-12)


def test_model_file_round_trip(tmp_path):
    m, meta = read_model_file(book_dir() / "f104_sea_level_longitudinal.toml")
    assert meta["source"] == "dimensional" and "errata" in meta
    p = write_model_file(m, tmp_path / "f104.toml")
    m2, _ = read_model_file(p)
    np.testing.assert_allclose(m2.A, m.A, rtol=1e-15)
    np.testing.assert_allclose(m2.B, m.B, rtol=1e-15)
    assert m2.states == m.states and m2.state_units == m.state_units


def test_model_file_errors(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('name = "x"\naxes = "longitudinal"\n[flight_condition]\nrho_kg_m3 = 1.2\n'
                 'V0_ft_s = 100.0\n[dimensionless_derivatives]\nZ_w = -1.0\n')
    with pytest.raises(ModelFileError, match="mixes SI and ft-slug"):
        read_model_file(p)
    p.write_text('name = "x"\naxes = "longitudinal"\n[flight_condition]\nrho_kg_m3 = 1.2\n'
                 '[dimensionless_derivatives]\nZ_w = -1.0\n')
    with pytest.raises(ModelFileError, match="needs flight-condition quantities"):
        read_model_file(p)
    with pytest.raises(ModelFileError, match="no model file"):
        read_model_file(tmp_path / "missing.toml")


def test_augment_table_in_model_file(tmp_path):
    doc = _doc("f104_sea_level_longitudinal.toml")
    doc["augment"] = {"height": True, "alpha": True, "gamma": True, "normal_acceleration": True}
    m = model_from_dict(doc)
    assert m.states == ("u", "alpha", "q", "theta", "h")
    assert m.outputs[-2:] == ("gamma", "a_z")


def test_to_si_labels_match_the_conversion():
    """Regression: to_si() scaled a 'kt' state to m/s but kept the label 'kt' ('ft/min' became 'm/min')."""
    from lab.linear import from_matrices
    m = from_matrices([[-0.5, 0.0], [0.0, -1.0]], [[1.0], [0.0]], states=["V", "hdot"], inputs=["eta"],
                      state_units=["kt", "ft/min"], input_units=["rad"], length_unit="ft")
    si = m.to_si()
    assert si.state_units == ("m/s", "m/s")
    # a state scaled by k has its input column scaled by k too: B[0] = 1 kt/s/rad = 0.5144 m/s/s/rad
    assert si.B[0, 0] == pytest.approx(1852.0 / 3600.0)


def test_malformed_model_files_give_model_file_errors(tmp_path):
    from lab.errors import ModelFileError
    from lab.linear.modelfile import read_model_file
    cases = {
        "ragged": 'axes = "longitudinal"\n[concise]\nstates = ["u", "w"]\ninputs = ["eta"]\nA = [[1, 2], [3]]\nB = [[0], [1]]\n',
        "text": 'axes = "longitudinal"\n[concise]\nstates = ["u", "w"]\ninputs = ["eta"]\nA = [[1, "a"], [3, 4]]\nB = [[0], [1]]\n',
        "string states": 'axes = "longitudinal"\n[concise]\nstates = "uw"\ninputs = ["eta"]\nA = [[1, 2], [3, 4]]\nB = [[0], [1]]\n',
    }
    for label, text in cases.items():
        p = tmp_path / f"{label.replace(' ', '_')}.toml"
        p.write_text(text)
        with pytest.raises(ModelFileError):
            read_model_file(p)
    with pytest.raises(ModelFileError, match="cannot read"):
        read_model_file(tmp_path)  # a directory


@pytest.mark.parametrize("change, message", [
    (lambda d: d["dimensional_derivatives"].update(M_q=True), "M_q = True is not a number"),
    (lambda d: d["dimensional_derivatives"].update(M_q="-18135"), "M_q = '-18135' is not a number"),
    (lambda d: d["dimensional_derivatives"].update(M_q=float("nan")), "M_q = nan must be finite"),
    (lambda d: d.update(dimensional_derivative=d.pop("dimensional_derivatives")), "did you mean 'dimensional_derivatives'"),
    (lambda d: d.update(refrence="x"), "did you mean 'reference'"),
    (lambda d: d.update(length_unit="furlong"), "length_unit must be 'm' or 'ft'"),
    (lambda d: d["flight_condition"].update({k: -abs(v) for k, v in d["flight_condition"].items() if k.startswith("mass")}),
     "must be > 0"),
    (lambda d: d["flight_condition"].update({k: float("inf") for k in d["flight_condition"] if k.startswith("I_y")}),
     "must be finite"),
])
def test_model_file_values_are_checked_and_named(change, message):
    """Review of the linear paths: each of these had been accepted (a boolean as 1.0, a quoted number, a
    misspelt table silently ignored, a negative mass, an infinite inertia) or reported without its key."""
    doc = _doc("f104_sea_level_longitudinal.toml")
    change(doc)
    with pytest.raises(ModelFileError, match=message.replace("(", r"\(").replace(")", r"\)")):
        model_from_dict(doc, source="dimensional" if "dimensional_derivatives" in doc else None)
