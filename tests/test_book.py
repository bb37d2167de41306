"""`flightlab book`: every number in lab/data/book reproduced from the files' inputs.

Tolerances are those the files state (1% per polynomial coefficient and concise-matrix element,
0.5% on eigenvalues, 1.5% for the F-4C (r, v) element); where a file states none, 1% or half a
unit of the last printed digit, and for polynomial roots the shift 1% on the coefficients allows
(see lab/linear/book.py). Errata are asserted as errata.
"""
import math
import tomllib

import pytest

from lab.linear.book import (_half_ulp, _root_tol, book_dir, loop_accelerations, reproduce_book,
                             steady_turn_rates)
from lab.linear.cli_commands import book_command


@pytest.fixture(scope="module")
def comp():
    return reproduce_book()


def test_every_example_matched(comp):
    bad = [r for r in comp.rows if r.status == "MISMATCH"]
    assert not bad, "\n".join(f"{r.example}: {r.quantity}: book {r.book} lab {r.lab} "
                              f"rel {r.rel_diff} tol {r.tolerance}" for r in bad)
    assert comp.all_matched
    for r in comp.rows:
        if r.status in ("match", "erratum", "discrepancy"):
            assert r.rel_diff is not None and r.rel_diff <= r.tolerance


def test_every_expected_key_is_compared(comp):
    """No number in an [expected] table is skipped."""
    f104 = tomllib.load(open(book_dir() / "f104_sea_level_longitudinal.toml", "rb"))["expected"]
    quantities = " | ".join(r.quantity for r in comp.rows)
    for needle in ("Δ(s): coefficient", "phugoid factor", "short-period factor", "theta/eta: gain",
                   "theta/eta: zero -0.135", "theta/eta: zero -0.267", "w/eta: gain",
                   "w/eta: zero -64.675", "a_z/eta: gain", "a_z/eta: zero 4.673",
                   "short_period eigenvalue, real", "phugoid eigenvalue, imaginary", "A⁻¹b [u]",
                   "theta step steady state", "h/eta (N_h): gain", "h/eta (N_h): zero 4.636"):
        assert needle in quantities, needle
    assert len([r for r in comp.rows if r.quantity.startswith("Δ(s): coefficient")]) == \
        len(f104["characteristic_polynomial"]) - 1
    f4c = [r for r in comp.rows if r.example.startswith("F-4C longitudinal (Ex 4.3, concise)")]
    assert len(f4c) == 20
    lat = [r for r in comp.rows if r.example.startswith("F-4C lateral (Ex 4.4, concise)")]
    assert len(lat) == 35


def test_errata_asserted_as_errata(comp):
    err = {r.quantity: r for r in comp.by_status("erratum")}
    # F-104: the printed "natural frequency" 2.1644 is the damped one; omega_n = 2.21
    r = err["short-period ω_n [rad/s]"]
    assert r.book == 2.1644 and r.lab == pytest.approx(2.21, rel=5e-3)
    assert (r.lab - r.book) / r.book == pytest.approx(0.0215, abs=0.003)  # documented: 2.21 vs 2.1644
    # F-4C: I_y' printed 2.03, is 20.30 (factor 10)
    r = err["M[2,2] = I_y' = I_y/(½ρV₀Sc̄)"]
    assert r.lab / r.book == pytest.approx(10.0, rel=1e-3)
    # F-4C: the dimensional control terms of Ex 4.2 are a factor cbar too small
    for f in ("X", "Z", "M"):
        r = err[f"dimensional {f}_eta [N/rad or N m/rad]"]
        assert r.lab / r.book == pytest.approx(4.889, rel=1e-3)
    # F-4C lateral: the (p, r) sign
    r = err["A[p, r] as printed"]
    assert r.book == -0.2996 and r.lab == pytest.approx(0.2996, rel=1e-3)
    assert len(err) == 12


def test_book_self_contradictions_are_reported_not_hidden(comp):
    d = comp.by_status("discrepancy")
    assert sorted(r.quantity for r in d) == [
        "a_z/eta: zero -0.037",
        "alpha/eta (N_alpha): zero factor s^2 + 0.035 s + 0.023, constant"]
    f104 = tomllib.load(open(book_dir() / "f104_sea_level_longitudinal.toml", "rb"))["expected"]
    printed_tol = {  # the tolerance the printed value itself would get (module docstring rules)
        "a_z/eta: zero -0.037": max(0.01, _root_tol(-0.037, f104["az_eta_zeros"])),
        "alpha/eta (N_alpha): zero factor s^2 + 0.035 s + 0.023, constant":
            max(0.01, _half_ulp(0.023, None) / 0.023),
    }
    for r in d:
        assert "contradicts itself" in r.note
        # the printed value is outside its tolerance (else it would be a match) ...
        assert abs(r.lab - r.book) / abs(r.book) > printed_tol[r.quantity]
        # ... and the lab matches the book's other statement of the same quantity
        assert abs(r.lab - r.expected) / abs(r.expected) <= r.tolerance


def test_jetstream_is_reference_only(comp):
    ref = comp.by_status("reference")
    assert len(ref) == 3 and all("flightlab static" in r.note for r in ref)


def test_small_examples_physics():
    """Ex 2.3 and 4.1 straight from the physics functions, against the book's printed values.
    Tolerance: half a unit in the last printed digit (the book gives 2-4 figures)."""
    doc = tomllib.load(open(book_dir() / "small_examples.toml", "rb"))
    st, lo = doc["steady_turn"], doc["loop"]
    t = steady_turn_rates(st["V_m_s"], math.radians(st["bank_deg"]), st["g_m_s2"])
    for k in ("turn_rate", "q", "r"):
        assert t[k] == pytest.approx(st[f"expected_{k}_rad_s"], abs=0.0005)
    assert t["p"] == 0.0
    lp = loop_accelerations(lo["period_s"], lo["V_m_s"], lo["x_seat_m"], lo["z_seat_m"], 9.81)
    assert lp["n_top"] == pytest.approx(lo["expected_n_top"], abs=0.005)
    assert lp["n_bottom"] == pytest.approx(lo["expected_n_bottom"], abs=0.005)


def test_worst_relative_difference_reported(comp):
    w = comp.worst()
    compared = [r.rel_diff for r in comp.rows
                if r.status in ("match", "erratum") and r.rel_diff is not None and not r.absolute]
    assert w is not None and w.rel_diff == max(compared)
    s = comp.summary()
    assert s["worst_rel_diff"] == w.rel_diff


def test_book_command_writes_report(tmp_path):
    out = book_command(tmp_path / "book")
    md = (tmp_path / "book" / "README.md").read_text()
    assert out["all_matched"] and "worst relative difference" in md
    for f in out["figures"]:
        data = open(f, "rb").read()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert len(out["figures"]) == 2
    assert not list((tmp_path / "book").glob(".*.tmp*"))  # lab.io's temporary names
