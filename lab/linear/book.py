"""Reproduce every worked example in ``lab/data/book`` from its *inputs* (derivatives or matrices).

Each number the book prints becomes a :class:`BookRow`: the book's value, the lab's value, the
relative difference, the tolerance and why, and a status:

``match``
    within tolerance;
``erratum``
    a documented erratum (``[errata]`` in the file): the lab's value matches the *corrected* value
    and differs from the printed one by the documented amount (both checked);
``discrepancy``
    outside tolerance, but the book contradicts itself and the lab agrees with the book's other
    statement of the same quantity (reported, and named in the report; not hidden);
``reference``
    reference data that another part of the lab reproduces (Jetstream neutral points);
``MISMATCH``
    anything else — a failure.

Tolerances: the one a file states for a quantity; otherwise 1 % (the book rounds to 3-4
figures, ``README.md``) or half a unit in the last printed digit, whichever is larger; for the
roots of a polynomial, also the root shift that a 1 % change in the polynomial's coefficients
allows (``|δz| = 0.01 Σ|c_k||z|^k / |p'(z)|``: close roots are ill-conditioned); for an exact
zero, an absolute 1e-9. This module computes; :mod:`lab.report.book` draws and writes.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Sequence

import numpy as np

from lab.linear import augment as aug
from lab.linear.modelfile import model_from_dict, parse_flight_condition
from lab.linear.modes import analyse
from lab.linear.responses import closed_form_step, step
from lab.linear.tf import factor_roots, transfer_function

__all__ = ["BookRow", "BookComparison", "reproduce_book", "book_dir", "steady_turn_rates",
           "loop_accelerations", "BookFigure"]


def book_dir() -> Path:
    """The packaged copy of the book data (``lab/data/book``)."""
    return Path(str(resources.files("lab.data") / "book"))


@dataclass(frozen=True)
class BookRow:
    """One number of the book compared with the lab."""

    example: str
    quantity: str
    book: float | None
    lab: float | None
    expected: float | None
    rel_diff: float | None
    tolerance: float | None
    status: str
    basis: str = ""
    note: str = ""
    absolute: bool = False

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class BookFigure:
    """Data for one of the book's figures (drawn by :mod:`lab.report.book`)."""

    key: str
    title: str
    time_s: np.ndarray
    value: np.ndarray
    ylabel: str
    note: str = ""


@dataclass
class BookComparison:
    """Every book number with the lab's, plus the figure data."""

    rows: list[BookRow] = field(default_factory=list)
    figures: list[BookFigure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def compared(self) -> list[BookRow]:
        return [r for r in self.rows if r.status in ("match", "erratum", "discrepancy",
                                                     "MISMATCH")]

    def worst(self, statuses: Sequence[str] = ("match", "erratum")) -> BookRow | None:
        """Row with the largest relative difference among ``statuses`` (absolute rows excluded)."""
        rows = [r for r in self.rows if r.status in statuses and r.rel_diff is not None
                and not r.absolute]
        return max(rows, key=lambda r: r.rel_diff) if rows else None

    @property
    def all_matched(self) -> bool:
        return not any(r.status == "MISMATCH" for r in self.rows)

    def by_status(self, status: str) -> list[BookRow]:
        return [r for r in self.rows if r.status == status]

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame([r.to_dict() for r in self.rows])

    def summary(self) -> dict:
        w = self.worst()
        counts: dict[str, int] = {}
        for r in self.rows:
            counts[r.status] = counts.get(r.status, 0) + 1
        return dict(rows=len(self.rows), counts=counts, all_matched=self.all_matched,
                    worst_rel_diff=None if w is None else w.rel_diff,
                    worst=None if w is None else f"{w.example}: {w.quantity}")


# ---- tolerance rules ---------------------------------------------------------------------------
def _decimals(printed: str) -> int:
    s = printed.strip().lower().lstrip("+-")
    if "e" in s:
        mant, exp = s.split("e")
        d = len(mant.split(".")[1]) if "." in mant else 0
        return d - int(exp)
    return len(s.split(".")[1]) if "." in s else 0


def _half_ulp(book: float, printed: str | None) -> float:
    p = printed if printed is not None else repr(float(book))
    return 0.5 * 10.0 ** (-_decimals(p))


def _root_tol(root: float, poly_roots: Sequence[complex]) -> float:
    """Relative root shift allowed by 1 % on each coefficient of the polynomial with these roots."""
    c = np.real(np.poly(poly_roots))
    z = complex(root)
    num = 0.01 * sum(abs(ck) * abs(z) ** (len(c) - 1 - k) for k, ck in enumerate(c))
    dp = np.polyval(np.polyder(c), z)
    if abs(z) == 0 or dp == 0:
        return 0.01
    return float(num / abs(dp) / abs(z))


class _Collector:
    def __init__(self):
        self.rows: list[BookRow] = []

    def add(self, example, quantity, book, lab, *, tol=None, basis=None, printed=None,
            expected=None, status=None, note="", root_of=None, erratum_printed_ratio=None):
        """Compare ``lab`` with ``expected`` (default ``book``) and record the row."""
        exp = book if expected is None else expected
        lab = None if lab is None else float(np.real(lab))
        absolute = exp == 0
        if absolute:
            rel = abs(lab) if lab is not None else None
            t = 1e-9 if tol is None else tol
            b = "exact zero: absolute 1e-9" if basis is None else basis
        else:
            rel = abs(lab - exp) / abs(exp) if lab is not None else None
            if tol is None:
                t = max(0.01, _half_ulp(exp, printed) / abs(exp))
                b = "1% (book rounds to 3-4 figures) or half a unit of the last printed digit"
                if root_of is not None:
                    rt = _root_tol(exp, root_of)
                    if rt > t:
                        t = rt
                        b = "root shift allowed by 1% on each polynomial coefficient"
            else:
                t = tol
                b = basis or "stated in the book file"
        ok = rel is not None and rel <= t
        if status is None:
            st = "match" if ok else "MISMATCH"
        elif status == "erratum":
            printed_ok = True
            if erratum_printed_ratio is not None and book not in (None, 0):
                ratio = lab / book
                printed_ok = abs(ratio - erratum_printed_ratio) <= 0.01 * abs(erratum_printed_ratio)
            st = "erratum" if ok and printed_ok else "MISMATCH"
        elif status == "discrepancy":
            st = "discrepancy" if ok else "MISMATCH"
        else:
            st = status
        self.rows.append(BookRow(example, quantity, None if book is None else float(book), lab,
                                 None if exp is None else float(exp), rel, t, st, b, note,
                                 absolute))
        return st


# ---- small examples ----------------------------------------------------------------------------
def steady_turn_rates(V_m_s: float, bank_rad: float, g_m_s2: float = 9.81) -> dict[str, float]:
    """Body rates in a level coordinated turn (Cook Ex 2.3).

    ``ψ̇ = g tan φ / V``, ``p = 0``, ``q = ψ̇ sin φ``, ``r = ψ̇ cos φ`` [rad/s].
    """
    psidot = g_m_s2 * math.tan(bank_rad) / V_m_s
    return dict(turn_rate=psidot, p=0.0, q=psidot * math.sin(bank_rad),
                r=psidot * math.cos(bank_rad))


def loop_accelerations(period_s: float, V_m_s: float, x_seat_m: float, z_seat_m: float,
                       g_m_s2: float = 9.81) -> dict[str, float]:
    """Load factor and normal acceleration at a seat in a steady loop (Cook Ex 4.1).

    Constant pitch rate ``q = 2π/period``; the cg accelerates towards the loop centre by ``V q``;
    a seat at (x, z) from the cg (z positive down) adds ``−q² z`` along the body normal
    (``q̇ = 0``, so x contributes only along the body axis). The normal specific force at the
    top is ``a − g``, at the bottom ``a + g`` [m/s²]; ``n = a_z / g``.
    """
    q = 2 * math.pi / period_s
    a = V_m_s * q + q * q * z_seat_m  # towards the centre (body −z); z_seat < 0 is above the cg
    top = a - g_m_s2
    bottom = a + g_m_s2
    return dict(q=q, az_top=top, az_bottom=bottom, n_top=top / g_m_s2, n_bottom=bottom / g_m_s2)


# ---- the examples ------------------------------------------------------------------------------
def _load(directory: Path, name: str) -> dict:
    with open(directory / name, "rb") as fh:
        return tomllib.load(fh)


def _poly_coeff_rows(c: _Collector, ex, label, book_coeffs, lab_coeffs, tol=None, basis=None,
                     printed=None):
    powers = len(book_coeffs) - 1
    for k, (b, l) in enumerate(zip(book_coeffs, lab_coeffs)):
        if k == 0 and b == 1.0:
            continue
        c.add(ex, f"{label}: coefficient of s^{powers - k}", b, l, tol=tol, basis=basis,
              printed=None if printed is None else printed[k])


def _quad_factors(roots) -> list[tuple[float, ...]]:
    return [f for f in factor_roots(roots) if len(f) == 3]


def _real_roots(roots) -> list[float]:
    return [-f[1] for f in factor_roots(roots) if len(f) == 2]


def _match_real(lab_reals, target):
    return min(lab_reals, key=lambda z: abs(z - target)) if lab_reals else None


def _tf_rows(c: _Collector, ex, label, tf, gain, zeros_real=(), quads=(), *, printed=None,
             poly_roots=None, cancel_expected=(), status=None, note="", expected_zeros=None,
             alt_quads=(), alt_where=""):
    """Gain, real zeros and quadratic factors of one transfer function."""
    c.add(ex, f"{label}: gain k", gain, tf.gain, printed=printed, status=status, note=note)
    lab_reals = _real_roots(tf.zeros)
    roots_all = list(zeros_real) + [r for q in quads for r in np.roots(q)]
    for i, z in enumerate(zeros_real):
        lz = _match_real(lab_reals, z if expected_zeros is None else expected_zeros[i])
        c.add(ex, f"{label}: zero {z:g}", z, lz, root_of=poly_roots or roots_all,
              expected=None if expected_zeros is None else expected_zeros[i], status=status,
              note=note)
    lab_q = _quad_factors(tf.zeros)
    for q in quads:
        if not lab_q:
            c.add(ex, f"{label}: quadratic zero factor", q[1], None)
            continue
        lq = min(lab_q, key=lambda f: abs(f[2] - q[2]))
        for k, what in ((1, "s coefficient"), (2, "constant")):
            qn = f"{label}: zero factor s^2 + {q[1]:g} s + {q[2]:g}, {what}"
            if c.add(ex, qn, q[k], lq[k]) == "MISMATCH" and alt_quads:
                aq = min(alt_quads, key=lambda f: abs(f[2] - q[2]))
                c.rows.pop()
                c.add(ex, qn, q[k], lq[k], expected=aq[k], status="discrepancy",
                      note=(f"the book contradicts itself: here it prints {q[k]:g}, {alt_where} "
                            f"prints {aq[k]:g} for the same factor; the lab ({lq[k]:.4g}) agrees "
                            "with the latter. Not in the file's [errata]"))
    for z in cancel_expected:
        lab_c = min(tf.cancelled, key=lambda p: abs(p - z), default=None)
        c.add(ex, f"{label}: cancelled pole-zero at s = {z:g}", z,
              None if lab_c is None else lab_c.real,
              note="the book keeps the factor in numerator and Δ(s); the lab reports it cancelled")


def _f104(c: _Collector, doc: dict, figures: list[BookFigure], notes: list[str]):
    e = doc["expected"]
    m_der = model_from_dict(doc, source="dimensional")
    m_con = model_from_dict(doc, source="concise")
    # Concise matrix of Ex 5.7 from the dimensional derivatives of Ex 5.2
    A_b = np.array(doc["concise"]["A"])
    B_b = np.array(doc["concise"]["B"])
    st = m_der.states
    for i in range(4):
        for j in range(4):
            c.add("F-104 (Ex 5.7, eq 5.103)", f"A[{st[i]}, {st[j]}] from the derivatives",
                  A_b[i, j], m_der.A[i, j])
        c.add("F-104 (Ex 5.7, eq 5.103)", f"B[{st[i]}, eta] from the derivatives", B_b[i, 0],
              m_der.B[i, 0])
    # characteristic polynomial and its factors (5.23, 5.24), from the derivatives
    an = analyse(m_der)
    _poly_coeff_rows(c, "F-104 (Ex 5.3, eq 5.23)", "Δ(s)", e["characteristic_polynomial"],
                     an.characteristic_polynomial, tol=0.01, basis="1% per coefficient (file)")
    quads = {round(f[2], 6): f for f in _quad_factors(an.eigenvalues)}
    ph = min(quads.values(), key=lambda f: f[2])
    sp = max(quads.values(), key=lambda f: f[2])
    _poly_coeff_rows(c, "F-104 (Ex 5.3, eq 5.24)", "phugoid factor", e["phugoid_factor"], ph,
                     tol=0.01, basis="1% per coefficient (file)")
    _poly_coeff_rows(c, "F-104 (Ex 5.3, eq 5.24)", "short-period factor", e["short_period_factor"],
                     sp, tol=0.01, basis="1% per coefficient (file)")
    # transfer functions (5.24, 5.46, 5.47), from the derivatives
    th = transfer_function(m_der, "theta", "eta")
    _tf_rows(c, "F-104 (Ex 5.3, eq 5.24)", "theta/eta", th, e["theta_eta_gain"],
             e["theta_eta_zeros"])
    w = transfer_function(m_der, "w", "eta")
    _tf_rows(c, "F-104 (Ex 5.4, eq 5.46)", "w/eta", w, e["w_eta_gain"], e["w_eta_zeros_real"],
             quads=[(1.0, 0.035, 0.022)])
    m_az = aug.with_normal_acceleration(m_der)
    az = transfer_function(m_az, "a_z", "eta")
    # Ex 5.8 gives the same numerator: a_z = -hddot, so N_az = -s N_h = -22.121 s(s+0.036)(s-4.636)(s+5.085)
    alt = [0.0, -0.036, 4.636, -5.085]
    c.add("F-104 (Ex 5.4, eq 5.47)", "a_z/eta: gain k", e["az_eta_gain"], az.gain)
    lab_all = list(_real_roots(np.concatenate([az.zeros, az.cancelled])))
    for z, z58 in zip(e["az_eta_zeros"], alt):
        lz = _match_real(lab_all, z)
        row_status = c.add("F-104 (Ex 5.4, eq 5.47)", f"a_z/eta: zero {z:g}", z, lz,
                           root_of=e["az_eta_zeros"])
        if row_status == "MISMATCH":
            c.rows.pop()
            c.add("F-104 (Ex 5.4, eq 5.47)", f"a_z/eta: zero {z:g}", z, lz, expected=z58,
                  status="discrepancy", root_of=alt,
                  note=(f"the book contradicts itself: eq 5.47 prints {z:g}, Ex 5.8 (a_z = -d²h/dt², "
                        f"N_az = -s N_h) gives {z58:g}; the lab agrees with Ex 5.8. Not in the "
                        "file's [errata]: an undocumented inconsistency"))
    # eigenvalues (5.105) from the printed concise matrix
    an_c = analyse(m_con)
    for key, name in (("eigenvalues_short_period", "short_period"), ("eigenvalues_phugoid",
                                                                     "phugoid")):
        mo = an_c.mode(name)
        c.add("F-104 (Ex 5.7, eq 5.105)", f"{name} eigenvalue, real part", e[key][0],
              mo.eigenvalue.real, tol=0.005, basis="0.5% on real and imaginary parts (file)")
        c.add("F-104 (Ex 5.7, eq 5.105)", f"{name} eigenvalue, imaginary part", e[key][1],
              mo.eigenvalue.imag, tol=0.005, basis="0.5% on real and imaginary parts (file)")
        c.add("F-104 (Ex 5.7, eq 5.105)", f"{name} damped frequency ω_d [rad/s]", e[key][1],
              mo.wd_rad_s, tol=0.005, basis="0.5% (file)")
    # errata: natural frequency and damping (file [errata] natural_frequency)
    sp_m, ph_m = an_c.mode("short_period"), an_c.mode("phugoid")
    for label, printed, correct, lab in (
            ("short-period ω_n [rad/s]", 2.1644, 2.21, sp_m.wn_rad_s),
            ("short-period ζ", 0.206, 0.202, sp_m.zeta),
            ("phugoid ω_n [rad/s]", 0.1474, 0.1483, ph_m.wn_rad_s),
            ("phugoid ζ", 0.1126, 0.112, ph_m.zeta)):
        c.add("F-104 (Ex 5.7, errata)", label, printed, lab, expected=correct, status="erratum",
              note="the book quotes ω_d = Im λ as the undamped natural frequency; ω_n = |λ| "
                   "([errata] natural_frequency)")
    # steady state (5.112), printed concise
    Ainvb = np.linalg.solve(m_con.A, m_con.B)[:, 0]
    for s_, b, l in zip(m_con.states, e["A_inv_b"], Ainvb):
        c.add("F-104 (Ex 5.7, eq 5.112)", f"A⁻¹b [{s_}]", b, l, tol=0.01 if b != 0 else None,
              basis="1% (file: the printed A is rounded)" if b != 0 else None)
    c.add("F-104 (Ex 5.7, eq 5.112)", "theta step steady state [deg/deg]",
          e["theta_step_steady_state_deg_per_deg"], -Ainvb[3], tol=0.01,
          basis="1% (file: the printed A is rounded)")
    # closed-form pitch attitude step response (5.113), printed concise
    th_c = transfer_function(m_con, "theta", "eta")
    cf = closed_form_step(th_c)
    ph_t, sp_t = cf.terms[0], cf.terms[1]
    ex5113 = "F-104 (Ex 5.7, eq 5.113)"
    for label, printed, lab in (
            ("steady state", "-1.553", cf.steady),
            ("phugoid amplitude", "0.667", ph_t.amplitude),
            ("phugoid exponent σ", "-0.017", ph_t.sigma),
            ("phugoid frequency ω", "0.148", ph_t.omega),
            ("phugoid sine ratio", "-3.469", ph_t.sin_ratio),
            ("short-period amplitude", "0.891", sp_t.amplitude),
            ("short-period exponent σ", "-0.447", sp_t.sigma),
            ("short-period frequency ω", "2.164", sp_t.omega),
            ("short-period sine ratio", "0.389", sp_t.sin_ratio)):
        c.add(ex5113, f"θ(t): {label}", float(printed), lab, printed=printed)
    # Ex 5.8: augmented model [u, alpha, q, theta, h] with gamma, from the derivatives
    m58 = aug.with_flight_path_angle(aug.with_alpha(aug.with_height(m_der)))
    an58 = analyse(m58)
    ex58 = "F-104 (Ex 5.8)"
    zero_root = min(an58.eigenvalues, key=abs)
    c.add(ex58, "Δ(s) root at s = 0 (height)", 0.0, abs(zero_root))
    q58 = sorted(_quad_factors(an58.eigenvalues), key=lambda f: f[2])
    for (b1, b0), f in zip(((0.033, 0.022), (0.892, 4.883)), q58):
        c.add(ex58, f"Δ(s) factor s^2 + {b1:g} s + {b0:g}: s coefficient", b1, f[1])
        c.add(ex58, f"Δ(s) factor s^2 + {b1:g} s + {b0:g}: constant", b0, f[2])
    h = transfer_function(m58, "h", "eta")
    _tf_rows(c, ex58, "h/eta (N_h)", h, e["h_eta_gain"], e["h_eta_zeros"])
    g = transfer_function(m58, "gamma", "eta")
    _tf_rows(c, ex58, "gamma/eta (N_gamma)", g, 0.073, [-0.036, 4.636, -5.085], printed="0.073",
             cancel_expected=[0.0])
    a = transfer_function(m58, "alpha", "eta")
    _tf_rows(c, ex58, "alpha/eta (N_alpha)", a, -0.073, [-64.675], quads=[(1.0, 0.035, 0.023)],
             printed="-0.073", cancel_expected=[0.0], alt_quads=[(1.0, 0.035, 0.022)],
             alt_where="eq 5.46 (w/eta = V0 alpha/eta)")
    u = transfer_function(m58, "u", "eta")
    _tf_rows(c, ex58, "u/eta (N_u)", u, -2.367, [4.215, -5.519], cancel_expected=[0.0])
    # figures 5.2 and 5.3: 1 deg elevator step
    T = np.linspace(0.0, 300.0, 6001)
    one_deg = math.pi / 180
    r = step(m_con, "eta", T, amplitude=one_deg)
    figures.append(BookFigure("fig_5_2_theta_step", "F-104 pitch attitude, 1° elevator step "
                              "(Cook Fig 5.2)", T, np.degrees(r.outputs["theta"]), "θ [deg]",
                              note=f"steady state {np.degrees(-Ainvb[3] * one_deg):.3f} deg"))
    T2 = np.linspace(0.0, 10.0, 2001)
    r2 = step(m_az, "eta", T2, amplitude=one_deg)
    figures.append(BookFigure("fig_5_3_az_step", "F-104 normal acceleration at the cg, 1° "
                              "elevator step (Cook Fig 5.3)", T2, r2.outputs["a_z"],
                              "a_z [ft/s², positive down]",
                              note="initial jump = k·η (biproper); right-half-plane zero "
                                   "s = +4.64 (non-minimum phase)"))


def _f4c_long(c: _Collector, doc: dict, notes: list[str]):
    ex = "F-4C longitudinal (Ex 4.2, 4.3)"
    e = doc["expected"]
    m = model_from_dict(doc, source="dimensionless")
    fc = m.flight_condition
    c.add(ex, "U_e [m/s]", e["U_e_m_s"], fc["U_e"])
    c.add(ex, "W_e [m/s]", e["W_e_m_s"], fc["W_e"])
    M, Ap, Bp = m.M, m.A_prime, m.B_prime
    exm = "F-4C longitudinal (Ex 4.3, eq 4.65)"
    for (i, j), printed in (((0, 0), "10.569"), ((1, 1), "10.580"), ((2, 1), "0.0162")):
        c.add(exm, f"M[{i},{j}]", float(printed), M[i, j], printed=printed)
    c.add(exm, "M[2,2] = I_y' = I_y/(½ρV₀Sc̄)", 2.03, M[2, 2], expected=20.30, status="erratum",
          erratum_printed_ratio=10.0, note="Ex 4.3 prints 2.03; it is 20.30 ([errata] control_terms)")
    for (i, j), printed in (((0, 0), "0.0076"), ((0, 1), "0.0483"), ((0, 2), "-307.26"),
                            ((0, 3), "-102.29"), ((1, 0), "-0.7273"), ((1, 1), "-3.1245"),
                            ((1, 2), "1850.10"), ((1, 3), "-16.934"), ((2, 0), "0.034"),
                            ((2, 1), "-0.2169"), ((2, 2), "-6.2247")):
        c.add(exm, f"A'[{i},{j}]", float(printed), Ap[i, j], printed=printed)
    for i, printed in enumerate(("11.00", "-66.5898", "-99.341")):
        c.add(exm, f"B'[{i},eta]", float(printed), Bp[i, 0], printed=printed)
    st = m.states
    A_b, B_b = np.array(e["A"]), np.array(e["B"])
    for i in range(4):
        for j in range(4):
            b = A_b[i, j]
            c.add("F-4C longitudinal (Ex 4.3, concise)", f"A[{st[i]}, {st[j]}]", b, m.A[i, j],
                  tol=0.01 if b != 0 else None,
                  basis="1% per nonzero element (file)" if b != 0 else None)
        c.add("F-4C longitudinal (Ex 4.3, concise)", f"B[{st[i]}, eta]", B_b[i, 0], m.B[i, 0],
              tol=0.01 if B_b[i, 0] != 0 else None,
              basis="1% per nonzero element (file)" if B_b[i, 0] != 0 else None)
    # errata: the dimensional control terms of Ex 4.2 are a factor cbar too small
    raw, _ = parse_flight_condition(doc["flight_condition"])
    qS = 0.5 * raw["rho"] * raw["V0"] ** 2 * raw["S"]
    d = doc["dimensionless_derivatives"]
    cbar = raw["cbar"]
    note = "Ex 4.2 prints the dimensional control terms a factor c̄ = 4.889 too small ([errata] control_terms)"
    dims = {"X": qS * d["X_eta"], "Z": qS * d["Z_eta"], "M": qS * cbar * d["M_eta"]}
    for f, printed in (("X", 3755.77), ("Z", -22735.15), ("M", -165822.03)):
        c.add("F-4C longitudinal (Ex 4.2, errata)", f"dimensional {f}_eta [N/rad or N m/rad]",
              printed, dims[f], expected=printed * cbar, status="erratum",
              erratum_printed_ratio=cbar, note=note)
    divided = {"X": dims["X"] / raw["mass"], "Z": m.B[1, 0], "M": dims["M"] / raw["I_y"]}
    for f, printed in (("X", 0.2129), ("Z", -1.2874), ("M", -1.0010)):
        c.add("F-4C longitudinal (Ex 4.2, errata)", f"divided equation, {f} control term",
              printed, divided[f], expected=printed * cbar, status="erratum",
              erratum_printed_ratio=cbar, note=note)


def _f4c_lat(c: _Collector, doc: dict, notes: list[str]):
    ex = "F-4C lateral (Ex 4.4, concise)"
    e = doc["expected"]
    m = model_from_dict(doc, source="dimensionless")
    st, ins = m.states, m.inputs
    A_b, B_b = np.array(e["A"]), np.array(e["B"])
    for i in range(5):
        for j in range(5):
            b = A_b[i, j]
            q = f"A[{st[i]}, {st[j]}]"
            if (st[i], st[j]) == ("r", "v"):
                c.add(ex, q, b, m.A[i, j], tol=0.015,
                      basis="1.5% ([errata] signs: the data give 9.31e-3, printed 9.218e-3)",
                      note="compared at 1.5% as the file's errata direct")
            elif (st[i], st[j]) == ("p", "r"):
                c.add(ex, q, b, m.A[i, j], tol=0.01, basis="1% per nonzero element (file)")
                c.add("F-4C lateral (Ex 4.4, errata)", f"{q} as printed", -0.2996, m.A[i, j],
                      expected=b, status="erratum", erratum_printed_ratio=-1.0,
                      note="the book prints -0.2996; the data give +0.2996 ([errata] signs)")
            else:
                c.add(ex, q, b, m.A[i, j], tol=0.01 if b != 0 else None,
                      basis="1% per nonzero element (file)" if b != 0 else None)
        for j in range(2):
            b = B_b[i, j]
            c.add(ex, f"B[{st[i]}, {ins[j]}]", b, m.B[i, j], tol=0.01 if b != 0 else None,
                  basis="1% per nonzero element (file)" if b != 0 else None)


def _small(c: _Collector, doc: dict):
    t = doc["steady_turn"]
    r = steady_turn_rates(t["V_m_s"], math.radians(t["bank_deg"]), t["g_m_s2"])
    ex = "Steady turn (Ex 2.3)"
    c.add(ex, "turn rate ψ̇ [rad/s]", t["expected_turn_rate_rad_s"], r["turn_rate"])
    c.add(ex, "p [rad/s]", t["expected_p_rad_s"], r["p"])
    c.add(ex, "q [rad/s]", t["expected_q_rad_s"], r["q"])
    c.add(ex, "r [rad/s]", t["expected_r_rad_s"], r["r"])
    lp = doc["loop"]
    la = loop_accelerations(lp["period_s"], lp["V_m_s"], lp["x_seat_m"], lp["z_seat_m"])
    ex = "Loop (Ex 4.1)"
    c.add(ex, "load factor at the top", lp["expected_n_top"], la["n_top"])
    c.add(ex, "load factor at the bottom", lp["expected_n_bottom"], la["n_bottom"])
    c.add(ex, "seat normal acceleration at the top [m/s²]", lp["expected_az_top_m_s2"],
          la["az_top"])
    c.add(ex, "seat normal acceleration at the bottom [m/s²]", lp["expected_az_bottom_m_s2"],
          la["az_bottom"])
    j = doc["jetstream_flight_test"]
    for key, label in (("controls_fixed_neutral_point", "controls-fixed neutral point h_n"),
                       ("controls_free_neutral_point", "controls-free neutral point h_n'"),
                       ("aft_cg_limit", "aft cg limit")):
        c.add("Jetstream flight test (Ex 3.2, 3.3)", label, j[key], None, status="reference",
              note="reference, reproduced by `flightlab static`")


def reproduce_book(directory: str | Path | None = None) -> BookComparison:
    """Recompute every number in the book files and compare (see the module docstring).

    Parameters
    ----------
    directory : path, optional
        A folder with the four book files; default the packaged ``lab/data/book``.
    """
    d = Path(directory) if directory is not None else book_dir()
    c = _Collector()
    figures: list[BookFigure] = []
    notes: list[str] = []
    _f104(c, _load(d, "f104_sea_level_longitudinal.toml"), figures, notes)
    _f4c_long(c, _load(d, "f4c_m06_35kft_longitudinal.toml"), notes)
    _f4c_lat(c, _load(d, "f4c_m06_35kft_lateral.toml"), notes)
    _small(c, _load(d, "small_examples.toml"))
    notes.append("F-104: Δ(s), transfer functions and Ex 5.8 are computed from the dimensional "
                 "derivatives of Ex 5.2; eigenvalues, A⁻¹b and the closed-form step response "
                 "(eqs 5.105-5.113) from the printed concise matrix of Ex 5.7, as the book does.")
    return BookComparison(rows=c.rows, figures=figures, notes=notes)
