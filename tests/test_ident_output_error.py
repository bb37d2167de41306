"""Output-error identification on synthetic linear flights (no simulator).

Truth as in ``test_ident_equation_error.py``: the book's F-104 and F-4C models simulated exactly
with a zero-order hold, which the output-error model also assumes, so a noise-free fit is exact to
the optimiser's tolerance.
"""
import json

import numpy as np
import pytest
import scipy.signal as ss

from lab.errors import InsufficientDataError, LinearModelError, MissingChannelsError
from lab.ident.equation_error import equation_error
from lab.ident.output_error import (
    discretise,
    output_error,
    output_error_from_equation_error,
    simulate_discrete,
)
from lab.linear.book import book_dir
from lab.linear.model import from_matrices
from lab.linear.modelfile import read_model_file
from lab.linear.modes import analyse
from lab.records import FlightRecord
from lab.signals import Doublet, Multistep3211

CHANNEL = {"u": "u_m_s", "w": "w_m_s", "q": "q_rad_s", "theta": "theta_rad", "v": "v_m_s", "p": "p_rad_s",
           "r": "r_rad_s", "phi": "phi_rad", "psi": "psi_rad", "eta": "elevator_rad", "xi": "aileron_rad",
           "zeta": "rudder_rad"}
LON_NOISE = {"u_m_s": 0.05, "w_m_s": 0.05, "q_rad_s": np.deg2rad(0.2), "theta_rad": np.deg2rad(0.1)}
TRIM = {"u_m_s": 92.9, "theta_rad": 0.05, "elevator_rad": -0.02, "psi_rad": 1.0}
LON_INPUT = [Multistep3211(np.deg2rad(1.0), 2.0, 0.6)]
LAT_INPUT = [Doublet(np.deg2rad(2.0), 2.0, 1.0), Doublet(np.deg2rad(2.0), 8.0, 1.0)]


def book_model(name):
    return read_model_file(book_dir() / name)[0].to_si()


def fly(model, signals, *, duration_s=30.0, dt_s=0.02, noise=None, seed=None, trim=TRIM):
    t = np.arange(int(round(duration_s / dt_s)) + 1) * dt_s
    U = np.column_stack([s(t) for s in signals])
    n = len(model.states)
    _, _, x = ss.lsim((model.A, model.B, np.eye(n), np.zeros((n, U.shape[1]))), U, t, interp=False)
    rng = np.random.default_rng(seed)
    ch = {}
    for j, s in enumerate(model.states):
        c = CHANNEL[s]
        ch[c] = x[:, j] + trim.get(c, 0.0) + (noise[c] * rng.standard_normal(t.size) if noise else 0.0)
    for j, s in enumerate(model.inputs):
        ch[CHANNEL[s]] = U[:, j] + trim.get(CHANNEL[s], 0.0)
    return FlightRecord.from_arrays(t, meta={"aircraft": "synthetic"}, **ch)


@pytest.fixture(scope="module")
def f104():
    return book_model("f104_sea_level_longitudinal.toml")


@pytest.fixture(scope="module")
def f4c():
    return book_model("f4c_m06_35kft_lateral.toml")


def test_simulation_matches_lsim(f4c):
    t = np.arange(501) * 0.02
    U = np.column_stack([s(t) for s in LAT_INPUT])
    x0 = np.array([1.0, 0.01, -0.02, 0.03, 0.0])
    _, _, x = ss.lsim((f4c.A, f4c.B, np.eye(5), np.zeros((5, 2))), U, t, X0=x0, interp=False)
    X = simulate_discrete(*discretise(f4c.A, f4c.B, 0.02), U, x0)
    assert np.max(np.abs(X - x)) < 1e-9 * np.max(np.abs(x))


@pytest.mark.parametrize("axes", ["longitudinal", "lateral"])
def test_noise_free_fit_from_equation_error_is_exact(axes, f104, f4c):
    truth, inputs = (f104, LON_INPUT) if axes == "longitudinal" else (f4c, LAT_INPUT)
    rec = fly(truth, inputs)
    r = output_error_from_equation_error(rec, equation_error(rec, axes=axes, n_samples=10), n_samples=100)
    # the model class holds the truth exactly: every element to 1e-6 of its row scale (measured ~1e-11)
    T = np.hstack([truth.A, truth.B])
    scale = np.max(np.abs(T), axis=1, keepdims=True)
    assert np.max(np.abs(np.hstack([r.A, r.B]) - T) / scale) < 1e-6
    for m in analyse(truth).modes:
        if m.oscillatory:
            got = r.mode(m.name)
            assert got.wn_rad_s == pytest.approx(m.wn_rad_s, rel=1e-6)
            assert got.zeta == pytest.approx(m.zeta, rel=1e-6)
    assert r.converged
    assert min(v["r_squared"] for v in r.residuals.values()) > 1 - 1e-9
    assert r.model.source == "output_error"
    json.dumps(r.to_dict())


def test_converges_from_a_perturbed_model(f104):
    rec = fly(f104, LON_INPUT)
    A0 = f104.A.copy()
    A0[:3] *= 1.15                                            # aerodynamic and gravity rows 15 % off
    start = from_matrices(A0, f104.B * 0.85, states=f104.states, inputs=f104.inputs, axes="longitudinal",
                          flight_condition=f104.flight_condition)
    r = output_error(rec, start, n_samples=50)
    assert r.free_B[:, 0].tolist() == [False, True, True, False]   # zero X_eta stays fixed by default
    assert np.max(np.abs(r.A - f104.A)) < 1e-6 * np.max(np.abs(f104.A))
    assert r.x0 == pytest.approx(np.zeros(4), abs=1e-8)


def test_noisy_intervals_cover_the_truth(f104):
    """20 seeded noisy 3-2-1-1 flights; count how often the 95 % intervals hold the true value.

    Noise as the equation-error test. The output-error residuals are white here, the covariance is
    calibrated (the colouring factor comes out ~1.0 and the normalised errors have sd ~1.0), so the
    expected cover is 19 of 20 (binomial sd 1.0): the band is >= 17 of 20 (-2 sd). 20 repeats,
    not 50, keep the test near 6 s (one fit of 23 parameters is ~0.3 s).
    """
    truth = analyse(f104).mode("short_period")
    hits = {"wn": 0, "zeta": 0}
    factors = []
    for k in range(20):
        rec = fly(f104, LON_INPUT, noise=LON_NOISE, seed=k)
        r = output_error_from_equation_error(rec, equation_error(rec, n_samples=10), n_samples=300, seed=k)
        sp = r.mode("short_period")
        hits["wn"] += sp.wn_ci_rad_s[0] <= truth.wn_rad_s <= sp.wn_ci_rad_s[1]
        hits["zeta"] += sp.zeta_ci[0] <= truth.zeta <= sp.zeta_ci[1]
        factors.append(r.colouring_factor)
    assert min(hits.values()) >= 17, hits
    assert 0.8 < np.median(factors) < 1.25
    # the fitted noise is the simulated noise (relaxation algorithm): 5 %
    assert r.noise_std["q"] == pytest.approx(LON_NOISE["q_rad_s"], rel=0.05)
    assert r.residuals["q"]["whiteness"]["fraction_outside_band"] < 0.2


def test_error_paths(f104):
    rec = fly(f104, LON_INPUT)
    with pytest.raises(LinearModelError, match="A\\[row_state"):
        output_error(rec, f104, free_parameters=["Mq"])
    with pytest.raises(LinearModelError, match="no state"):
        output_error(rec, f104, free_parameters=["A[x,q]"])
    with pytest.raises(MissingChannelsError, match="elevator_rad"):
        output_error(FlightRecord(rec.to_frame().drop(columns=["elevator_rad"])), f104)
    with pytest.raises(InsufficientDataError, match="too short"):
        output_error(rec.segment(3.6, 4.0), f104)         # the input moves, but 21 samples for 23 parameters
    quiet = fly(f104, [Multistep3211(0.0, 2.0, 0.6)])
    with pytest.raises(InsufficientDataError, match="no input moves"):
        output_error(quiet, f104)


def test_a_record_that_does_not_identify_the_parameters_gets_no_interval(f4c):
    # aileron and rudder flown as one and the same doublet: only the sum of each row's two control
    # derivatives reaches the outputs, so the Fisher matrix is singular (not merely ill-conditioned).
    # The pseudo-inverse had given those directions zero variance, i.e. intervals of zero width
    same = Doublet(np.deg2rad(2.0), 2.0, 1.0)
    rec = fly(f4c, [same, same])
    r = output_error(rec, f4c, n_samples=50)
    assert r.fisher_condition > 1e10
    assert np.all(np.isnan(r.covariance)) and np.all(np.isnan(r.A_se[r.free_A]))
    dr = r.mode("dutch_roll")
    assert dr.wn_ci_rad_s is None and dr.zeta_ci is None
    assert any("singular" in n and "no interval" in n for n in r.notes)
    # a record that separates the two controls is identified as before
    r2 = output_error(fly(f4c, LAT_INPUT), f4c, n_samples=50)
    assert r2.fisher_condition < 1e10 and r2.mode("dutch_roll").wn_ci_rad_s is not None


def test_input_noise_is_in_the_intervals(f104):
    """Output error drives its model with the *measured* inputs. 20 seeded 3-2-1-1 flights with
    the outputs' noise at a fifth of the other tests' and white noise of 0.002 rad on the measured
    elevator (a ninth of the 3-2-1-1's amplitude): the Cramér-Rao bounds of the output noise alone
    are too narrow (the short period's ω_n errors spread 2.0 of their standard errors, 13/20
    intervals held the truth, when measured); with the inputs' noise in the covariance (the
    default) 0.92 and 20/20. Bands: the z-spread of 20 draws has a relative sd of about 0.16, so
    0.6-1.5 with the term (2.5 sd either side of 1) and above 1.4 without it (1.9 sd below 2.0,
    2.5 sd above a calibrated 1.0; the records are seeded, so the test does not flake); coverage
    >= 16/20 with it. The noise estimate from the second differences within 10 % of 0.002."""
    truth = analyse(f104).mode("short_period")
    noise = {k: 0.2 * v for k, v in LON_NOISE.items()}
    z = {True: [], False: []}
    hits, sd_est = 0, []
    for k in range(20):
        rec = fly(f104, LON_INPUT, noise=noise, seed=k)
        df = rec.to_frame()
        df["elevator_rad"] = df["elevator_rad"] + 0.002 * np.random.default_rng(100 + k).standard_normal(len(df))
        rec = FlightRecord(df, meta=dict(rec.meta))
        ee = equation_error(rec, n_samples=10)
        for flag in (True, False):
            r = output_error_from_equation_error(rec, ee, n_samples=200, seed=k, input_noise=flag)
            sp = r.mode("short_period")
            z[flag].append((sp.wn_rad_s - truth.wn_rad_s) / sp.wn_std_rad_s)
            if flag:
                hits += sp.wn_ci_rad_s[0] <= truth.wn_rad_s <= sp.wn_ci_rad_s[1]
                sd_est.append(r.settings["input_noise_std"]["eta"])
                assert 0 < r.settings["input_noise_variance_share"] < 1
    assert 0.6 < np.std(z[True]) < 1.5, np.std(z[True])
    assert np.std(z[False]) > 1.4, np.std(z[False])
    assert hits >= 16, hits
    assert np.median(sd_est) == pytest.approx(0.002, rel=0.1)


def test_input_noise_estimate_reads_the_noise_not_the_steps():
    """σ from the second differences: a noise-free pulse or 3-2-1-1 reads 0 (its edges are a few
    samples the median ignores), the same with 0.001 of white noise reads 0.001 within 5 % (a MAD of
    3000 samples has a relative sd of about 2 %), a smooth sine sampled at 50 Hz under 1e-4 of its amplitude."""
    from lab.ident.output_error import input_noise_std

    t = np.arange(3000) * 0.02
    steps = Multistep3211(0.05, 2.0, 0.6)(t)
    assert input_noise_std(steps)[0] == 0.0
    noisy = steps + 0.001 * np.random.default_rng(0).standard_normal(t.size)
    assert input_noise_std(noisy)[0] == pytest.approx(0.001, rel=0.05)
    assert input_noise_std(0.05 * np.sin(0.5 * t))[0] < 1e-4 * 0.05     # measured 4e-5 of the amplitude


def test_simulation_of_a_defective_map_matches_the_recursion():
    """A Jordan block (no eigenvector basis: the triangular Schur path) and a nearly defective map
    simulate as the plain recursion does, to rounding (measured 1e-15 relative)."""
    rng = np.random.default_rng(0)
    for Phi in (np.array([[0.99, 1.0, 0.0], [0.0, 0.99, 1.0], [0.0, 0.0, 0.99]]),
                np.diag([0.9, 0.9 + 1e-12, 0.5]) + 1e-3 * np.eye(3, k=1)):
        G0, U, x0 = rng.standard_normal((3, 2)), rng.standard_normal((400, 2)), rng.standard_normal(3)
        X = np.empty((400, 3))
        x = x0.copy()
        for k in range(400):
            X[k] = x
            x = Phi @ x + G0 @ U[k]
        got = simulate_discrete(Phi, G0, np.zeros((3, 2)), U, x0)
        assert np.max(np.abs(got - X)) < 1e-10 * np.max(np.abs(X))
        G1 = rng.standard_normal((3, 2))              # a first-order hold's term too
        X1 = np.empty((400, 3))
        x = x0.copy()
        for k in range(400):
            X1[k] = x
            x = Phi @ x + G0 @ U[k] + (G1 @ (U[k + 1] - U[k]) if k + 1 < 400 else 0.0)
        got1 = simulate_discrete(Phi, G0, G1, U, x0)
        assert np.max(np.abs(got1[:-1] - X1[:-1])) < 1e-10 * np.max(np.abs(X1))


@pytest.mark.parametrize("hold", ["zoh", "linear"])
def test_the_input_noise_middle_is_the_brute_force_sum(hold):
    """H from the correlation of the sensitivities with the impulse response equals, sample by
    sample, the response to a unit input at each sample (both holds: with a first-order hold a
    sample acts on the step before it too), to rounding (measured 1e-14)."""
    from lab.ident.output_error import _input_noise_middle

    rng = np.random.default_rng(1)
    A = np.array([[-0.5, 1.0], [-2.0, -0.8]])
    B = np.array([[0.2], [1.5]])
    C, Dm = np.eye(2), np.zeros((2, 1))
    N, P, dt = 40, 3, 0.05
    Sw, sig = rng.standard_normal((N, 2, P)), np.array([0.5, 2.0])
    u = 0.01 * rng.standard_normal((N, 1))
    sd, middle = _input_noise_middle(A, B, C, Dm, dt, hold, u, Sw, sig)
    Phi, G0, G1 = discretise(A, B, dt, hold)
    Hb = np.zeros((P, N))
    for m in range(N):
        e = np.zeros((N, 1))
        e[m, 0] = 1.0
        y = simulate_discrete(Phi, G0, G1, e, np.zeros(2)) @ C.T / sig
        Hb[:, m] = np.einsum("kop,ko->p", Sw, y)
    assert middle == pytest.approx(sd[0] ** 2 * Hb @ Hb.T, rel=1e-10, abs=1e-14 * np.abs(middle).max())
