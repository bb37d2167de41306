"""Factored transfer functions (5.51, 6.2): python-control agreement, cancellations, values."""
import math

import control
import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from lab.linear import (factored_tf, final_value, initial_value, read_model_file, steady_state,
                        transfer_function, transfer_functions, with_height,
                        with_normal_acceleration, model_from_dict, closed_form_step, step)
from lab.linear.book import book_dir


def _f104():
    return read_model_file(book_dir() / "f104_sea_level_longitudinal.toml")[0]


def _system(data, n):
    M = np.array(data.draw(st.lists(st.floats(-3, 3, allow_nan=False, allow_infinity=False),
                                    min_size=n * n, max_size=n * n))).reshape(n, n)
    shift = max(np.linalg.eigvals(M).real) + data.draw(st.floats(0.05, 2.0))
    A = M - shift * np.eye(n)
    vec = st.lists(st.floats(-2, 2, allow_nan=False), min_size=n, max_size=n)
    b = np.array(data.draw(vec))
    c = np.array(data.draw(vec))
    d = data.draw(st.sampled_from([0.0, 0.0, 0.5, -1.5]))
    return A, b, c, d


@settings(max_examples=80, deadline=None, derandomize=True)  # same examples on every CI run
@given(data=st.data(), n=st.integers(1, 5))
def test_agrees_with_python_control(data, n):
    A, b, c, d = _system(data, n)
    assume(np.linalg.norm(b) > 1e-3 and (np.linalg.norm(c) > 1e-3 or d != 0))
    # well-separated poles only: polynomials rebuilt from a k-fold root carry errors ~eps^(1/k), so
    # near-repeated poles (A = M - shift I with M ~ 0) make both algorithms legitimately differ
    # beyond 1e-6 (CI drew a near triple root: 15.50001 vs 15.50003)
    lam = np.linalg.eigvals(A)
    gaps = np.abs(lam[:, None] - lam[None, :]) + np.eye(len(lam)) * 1e9
    assume(np.min(gaps) > 1e-2)
    ours = factored_tf(A, b, c, d)
    ref = control.ss2tf(control.ss(A, b.reshape(n, 1), c.reshape(1, n), [[d]]))
    num_ref = np.atleast_1d(np.squeeze(ref.num[0][0]))
    den_ref = np.atleast_1d(np.squeeze(ref.den[0][0]))
    num_ref = num_ref / den_ref[0]
    den_ref = den_ref / den_ref[0]
    # The full numerator k*prod(s - z) (cancelled roots included) against ss2tf's numerator,
    # padded to degree n. Tolerance: 1e-6 relative to the coefficient scale (round-off of two
    # different algorithms on well-scaled random systems, entries |.| <= 3).
    num = np.zeros(n + 1)
    ours_full = ours.numerator(full=True)
    num[n + 1 - len(ours_full):] = ours_full
    ref_pad = np.zeros(n + 1)
    ref_pad[n + 1 - len(num_ref):] = num_ref
    scale = max(1.0, np.max(np.abs(ref_pad)), np.max(np.abs(num)))
    assert np.allclose(num, ref_pad, rtol=0, atol=1e-6 * scale), (num, ref_pad)
    if not np.any(np.abs(ref_pad) > 1e-9 * scale):
        # G(s) = 0 identically (e.g. A diagonal with b and c on different states): ss2tf then
        # cancels its denominator to 1, the lab keeps Delta(s) (eq 5.73); nothing more to compare
        # (found by hypothesis: A = -I, b = [0, 1], c = [1, 0])
        return
    np.testing.assert_allclose(ours.denominator(full=True), den_ref, rtol=1e-7,
                               atol=1e-7 * np.max(np.abs(den_ref)))
    # zeros against python-control's own (only when well separated: close roots are
    # ill-conditioned, and both algorithms then legitimately differ)
    z_ref = control.ss(A, b.reshape(n, 1), c.reshape(1, n), [[d]]).zeros()
    z_ours = np.concatenate([ours.zeros, ours.cancelled])
    z_ref = z_ref[np.isfinite(z_ref)]
    if len(z_ref) == len(z_ours) and len(z_ours):
        zs = np.sort_complex(z_ours)
        assume(len(zs) < 2 or np.min(np.abs(np.diff(zs))) > 1e-2)
        assume(np.max(np.abs(zs)) < 1e3)
        for z in z_ours:
            assert np.min(np.abs(z_ref - z)) < 1e-5 * max(1.0, abs(z))
    # gain k is the leading coefficient ratio
    lead = ref_pad[np.nonzero(np.abs(ref_pad) > 1e-9 * scale)[0][0]] if np.any(
        np.abs(ref_pad) > 1e-9 * scale) else 0.0
    assert ours.gain == pytest.approx(lead, rel=1e-6, abs=1e-9 * scale)


def test_f104_theta_eta_factored():
    # The book's k = -4.664 and zeros -0.135, -0.267 (eq 5.24); the lab's exact values from the
    # derivatives: k = B[q] = -4.658. Tolerance 1% on k (book: 3-4 figures).
    t = transfer_function(_f104(), "theta", "eta")
    assert t.gain == pytest.approx(-4.664, rel=0.01)
    assert t.units == "rad/rad"
    assert sorted(t.zeros.real) == pytest.approx([-0.2688, -0.1335], abs=1e-4)
    assert len(t.poles) == 4 and len(t.cancelled) == 0


def test_normal_acceleration_is_biproper_and_non_minimum_phase():
    m = with_normal_acceleration(_f104())
    t = transfer_function(m, "a_z", "eta")
    assert t.biproper and t.non_minimum_phase
    assert t.gain == pytest.approx(m.B[1, 0], rel=1e-12)  # k = D = Z_eta/m
    assert initial_value(t, "step") == pytest.approx(t.gain)
    assert math.isinf(initial_value(t, "impulse"))
    assert t.units == "ft/s^2/rad"
    # a zero at the origin (a_z settles back to 0 after a step: level flight again)
    assert np.min(np.abs(t.zeros)) == 0.0
    assert final_value(t, "step") == 0.0
    # pilot station 15 ft ahead: still biproper, D changes by -x_p B_q
    mp = with_normal_acceleration(m, 15.0)
    tp = transfer_function(mp, "a_z_pilot", "eta")
    assert tp.gain == pytest.approx(m.B[1, 0] - 15.0 * m.B[2, 0], rel=1e-12)


def test_heading_and_height_poles_cancelled():
    lat = model_from_dict(__import__("tomllib").load(
        open(book_dir() / "f4c_m06_35kft_lateral.toml", "rb")))
    tfs = {(t.output, t.input): t for t in transfer_functions(lat)}
    for out in ("v", "p", "r"):
        assert len(tfs[(out, "xi")].cancelled) == 1 and tfs[(out, "xi")].cancelled[0] == 0
    assert len(tfs[("psi", "zeta")].cancelled) == 0  # psi itself sees its integrator
    assert math.isinf(final_value(tfs[("psi", "zeta")], "step"))
    m = with_height(_f104())
    th = transfer_function(m, "theta", "eta")
    assert len(th.cancelled) == 1 and th.cancelled[0] == 0
    assert final_value(th) == pytest.approx(-1.5548, rel=2e-3)  # (5.112) from the derivatives


def test_steady_state_and_step_response_agree():
    m = _f104()
    ss = steady_state(m)
    assert ss.iloc[3, 0] == pytest.approx(-1.5548, rel=2e-3)  # book 1.5548 (eq 5.112), 0.2%
    cf = closed_form_step(transfer_function(m, "theta", "eta"))
    T = np.linspace(0, 600, 6001)
    r = step(m, "eta", T)
    # closed form and simulation agree to 1e-6 rad (both exact; simulation is ZOH-exact)
    np.testing.assert_allclose(cf(T), r.outputs["theta"], atol=1e-6)
    assert r.outputs["theta"][-1] == pytest.approx(ss.iloc[3, 0], rel=1e-3)


def test_zero_response_and_singular_steady_state():
    A = np.array([[-1.0, 0.0], [0.0, -2.0]])
    t = factored_tf(A, [1.0, 0.0], [0.0, 1.0], 0.0)
    assert t.is_zero and final_value(t) == 0.0
    lat = model_from_dict(__import__("tomllib").load(
        open(book_dir() / "f4c_m06_35kft_lateral.toml", "rb")))
    from lab.errors import LinearModelError
    with pytest.raises(LinearModelError, match="singular"):
        steady_state(lat)
