"""Response transfer functions in the book's factored form, with exact cancellations found.

Every response of a linear model to one input is ``G(s) = C (sI − A)⁻¹ B + D`` (Cook 5.51), with
the common denominator Δ(s) = |sI − A| (5.73). The lab writes each as (6.2-6.5)::

    G(s) = k (s + 1/T₁)(s² + 2ζωs + ω²)… / Δ(s)

where ``k`` is the leading numerator coefficient over the leading denominator coefficient (the
book's k: −4.664 for the F-104 θ/η). The zeros are the invariant zeros of the single-input,
single-output realisation (generalised eigenvalues of the Rosenbrock pencil), so a mode that the
output cannot see or the input cannot excite shows up as a zero exactly on a pole; such exact
pole-zero cancellations (the heading pole in v, p, r, φ responses; the height pole in every
response except h) are removed from both lists and reported in ``cancelled``. Biproper responses
(``D ≠ 0``, e.g. normal acceleration, Cook 5.47) and non-minimum-phase zeros are handled as any
other.

Pure functions of matrices: no simulator.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg


__all__ = [
    "FactoredTF",
    "factored_tf",
    "transfer_functions",
    "transfer_function",
    "factor_roots",
    "format_factors",
    "CANCEL_TOL",
]

#: Relative distance below which a zero and a pole count as an exact cancellation.
CANCEL_TOL = 1e-6


def factor_roots(roots: Sequence[complex], *, imag_tol: float = 1e-9) -> list[tuple[float, ...]]:
    """Group roots into real first-order factors and complex second-order factors.

    Returns a list of coefficient tuples: ``(1, a)`` for ``(s + a)`` (``a = 1/T``; ``a = 0`` is a
    bare ``s``) and ``(1, 2ζω, ω²)`` for a complex pair, slowest first.
    """
    out = []
    rs = [complex(r) for r in roots]
    used = [False] * len(rs)
    for i, r in enumerate(rs):
        if used[i]:
            continue
        used[i] = True
        if abs(r.imag) <= imag_tol * max(1.0, abs(r)):
            out.append((1.0, -r.real))
        else:
            # find partner
            j = min((j for j in range(len(rs)) if not used[j]),
                    key=lambda j: abs(rs[j] - r.conjugate()), default=None)
            if j is not None:
                used[j] = True
            out.append((1.0, -2 * r.real, abs(r) ** 2))
    out.sort(key=lambda f: (abs(f[-1]) ** (1.0 / (len(f) - 1)), len(f)))
    return out


def _fmt(x: float, digits: int) -> str:
    return f"{x:.{digits}g}"


def format_factors(factors: Sequence[tuple[float, ...]], digits: int = 4) -> str:
    """``[(1, 0.135), (1, 0.893, 4.884)]`` → ``"(s + 0.135)(s^2 + 0.893 s + 4.884)"``."""
    parts = []
    for f in factors:
        if len(f) == 2:
            a = f[1]
            if a == 0:
                parts.append("s")
            else:
                parts.append(f"(s {'+' if a > 0 else '-'} {_fmt(abs(a), digits)})")
        else:
            b, c = f[1], f[2]
            parts.append(f"(s^2 {'+' if b >= 0 else '-'} {_fmt(abs(b), digits)} s + "
                         f"{_fmt(c, digits)})")
    return "".join(parts) if parts else "1"


@dataclass(frozen=True)
class FactoredTF:
    """One response transfer function ``output/input`` in factored form.

    Attributes
    ----------
    output, input : str
    gain : float
        k = leading numerator coefficient / leading denominator coefficient.
    zeros, poles : ndarray of complex
        After exact cancellations have been removed.
    cancelled : ndarray of complex
        Roots that were both a zero and a pole (within :data:`CANCEL_TOL`).
    units : str
        ``"<output unit>/<input unit>"`` (e.g. ``"rad/rad"``, ``"ft/s/rad"``).
    all_poles : ndarray of complex
        The roots of Δ(s) (every pole, before cancellation).
    """

    output: str
    input: str
    gain: float
    zeros: np.ndarray
    poles: np.ndarray
    cancelled: np.ndarray
    units: str
    all_poles: np.ndarray

    @property
    def relative_degree(self) -> int:
        return len(self.poles) - len(self.zeros)

    @property
    def is_zero(self) -> bool:
        return self.gain == 0.0

    @property
    def biproper(self) -> bool:
        """Numerator of the same degree as the denominator (D ≠ 0): a direct feed-through."""
        return not self.is_zero and len(self.zeros) == len(self.poles)

    @property
    def non_minimum_phase(self) -> bool:
        return bool(np.any(self.zeros.real > 0))

    def numerator(self, full: bool = False) -> np.ndarray:
        """Numerator coefficients k·Π(s − z), highest power first (``full``: times the cancelled)."""
        z = np.concatenate([self.zeros, self.cancelled]) if full else self.zeros
        return self.gain * np.real(np.poly(z)) if len(z) else np.array([self.gain])

    def denominator(self, full: bool = False) -> np.ndarray:
        """Denominator coefficients (monic), ``full``: Δ(s) itself."""
        p = self.all_poles if full else self.poles
        return np.real(np.poly(p)) if len(p) else np.array([1.0])

    def numerator_factors(self) -> list[tuple[float, ...]]:
        return factor_roots(self.zeros)

    def denominator_factors(self) -> list[tuple[float, ...]]:
        return factor_roots(self.poles)

    def dc_gain(self) -> float:
        """G(0) after cancellation [units]: ±inf for a free integrator, nan for 0/0."""
        if self.is_zero:
            return 0.0
        num = self.gain * np.prod([-z for z in self.zeros]) if len(self.zeros) else self.gain
        den = np.prod([-p for p in self.poles]) if len(self.poles) else 1.0
        num, den = complex(num).real, complex(den).real
        if den == 0 or abs(den) < 1e-300:
            return math.copysign(math.inf, num) if num != 0 else math.nan
        return num / den

    def evaluate(self, s: complex) -> complex:
        """G(s) at a complex frequency."""
        s = complex(s)
        num = self.gain * np.prod([s - z for z in self.zeros])
        den = np.prod([s - p for p in self.poles])
        return complex(num / den)

    def to_control(self):
        """The reduced transfer function as a :class:`control.TransferFunction`."""
        import control

        return control.tf(self.numerator(), self.denominator(), inputs=[self.input],
                          outputs=[self.output])

    def to_string(self, digits: int = 4) -> str:
        """``"theta/eta = -4.664 (s + 0.135)(s + 0.267) / [(s^2 …)(s^2 …)]  rad/rad"``."""
        if self.is_zero:
            return f"{self.output}/{self.input} = 0  {self.units}"
        num = format_factors(self.numerator_factors(), digits)
        den = format_factors(self.denominator_factors(), digits)
        txt = f"{self.output}/{self.input} = {_fmt(self.gain, digits)} {num} / [{den}]  {self.units}"
        if len(self.cancelled):
            c = ", ".join(_fmt_root(z, digits) for z in self.cancelled)
            txt += f"   (pole-zero pair{'s' if len(self.cancelled) > 1 else ''} cancelled at s = {c})"
        return txt

    def to_dict(self) -> dict:
        """JSON-able form: roots as ``[re, im]`` pairs in 1/s (``*_re_im_1_s``)."""
        def pairs(r):
            return [[float(np.real(x)), float(np.imag(x))] for x in r]

        return dict(output=self.output, input=self.input, gain=float(self.gain),
                    zeros_re_im_1_s=pairs(self.zeros), poles_re_im_1_s=pairs(self.poles), units=self.units,
                    cancelled_re_im_1_s=pairs(self.cancelled), text=self.to_string())


def _fmt_root(z, digits):
    z = complex(z)
    if z.imag == 0:
        return _fmt(z.real, digits)
    return f"{_fmt(z.real, digits)}{'+' if z.imag >= 0 else '-'}{_fmt(abs(z.imag), digits)}j"


def _clean(r: np.ndarray, scale: float) -> np.ndarray:
    """Exact reals for roots with negligible imaginary part; conjugates sorted together."""
    out = []
    for x in r:
        x = complex(x)
        if abs(x) <= 1e-12 * max(1.0, scale):
            x = 0j
        if abs(x.imag) <= 1e-9 * max(1.0, abs(x), scale * 1e-3):
            x = complex(x.real, 0.0)
        out.append(x)
    return np.array(sorted(out, key=lambda z: (abs(z), z.real, z.imag)), dtype=complex)


def _invariant_zeros(A, b, c, d) -> np.ndarray:
    """Finite generalised eigenvalues of the Rosenbrock pencil [[A, b], [c, d]] − s[[I, 0], [0, 0]]."""
    n = A.shape[0]
    M = np.block([[A, b], [c, d]])
    N = np.zeros((n + 1, n + 1))
    N[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eig(M, N, right=False, homogeneous_eigvals=True)
    size = max(1.0, float(np.max(np.abs(M))))
    if np.any((np.abs(alpha) <= 1e-12 * size) & (np.abs(beta) <= 1e-12)):
        return None  # singular pencil (e.g. an identically zero response)
    fin = np.abs(beta) > 1e-10 * np.maximum(1.0, np.abs(alpha))
    return alpha[fin] / beta[fin]


def factored_tf(A, B, C, D, *, output: str = "y", input: str = "u", units: str = "",
                cancel_tol: float = CANCEL_TOL) -> FactoredTF:
    """Factored single-input single-output transfer function of ``(A, b, c, d)`` (5.51, 6.2).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n,) or (n, 1)
        The input column.
    C : array_like, shape (n,) or (1, n)
        The output row.
    D : float or array_like (1, 1)
        Feed-through.
    output, input, units : str
        Labels; ``units`` like ``"rad/rad"``.
    cancel_tol : float
        Relative tolerance for an exact pole-zero cancellation [-]: ``|z − p| ≤ tol·max(1, |p|)``.

    Returns
    -------
    FactoredTF
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    b = np.asarray(B, dtype=float).reshape(n, 1)
    c = np.asarray(C, dtype=float).reshape(1, n)
    d = np.asarray(D, dtype=float).reshape(1, 1)
    poles = np.linalg.eigvals(A) if n else np.array([], dtype=complex)
    scale = float(np.max(np.abs(poles))) if n else 1.0
    poles = _clean(poles, scale)
    # gain: first non-negligible Markov parameter d, cb, cAb, ...
    markov = [float(d[0, 0])]
    v = b.copy()
    for _ in range(n):
        markov.append(float((c @ v)[0, 0]))
        v = A @ v
    zeros = _invariant_zeros(A, b, c, d) if n else np.array([], dtype=complex)
    degenerate = zeros is None
    nz = 0 if degenerate else len(zeros)
    # relative degree from the number of finite zeros; check the Markov parameter is not noise
    r = n - nz
    ref = (np.linalg.norm(c) * np.linalg.norm(b) * max(1.0, np.linalg.norm(A)) ** max(r - 1, 0)
           + abs(d[0, 0]))
    if degenerate or r < 0 or r > n or ref == 0 or abs(markov[r]) <= 1e-12 * ref:
        # either the response is identically zero, or the pencil is degenerate: fall back
        nonzero = [k for k, m in enumerate(markov) if abs(m) > 1e-12 * max(ref, 1e-300)]
        if not nonzero:
            return FactoredTF(output, input, 0.0, np.array([], complex), poles,
                              np.array([], complex), units, poles)
        r = nonzero[0]
        # zeros from the numerator polynomial N(s) = det(sI - A + b c) - (1 - d) Δ(s)
        num = _numerator_poly(A, b, c, d)
        num = num[len(num) - (n - r) - 1:] if n - r + 1 <= len(num) else num
        zeros = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
    gain = markov[r]
    zeros = _clean(zeros, scale)
    # exact cancellations
    zl, pl, cancelled = list(zeros), list(poles), []
    for z in list(zl):
        if not pl:
            break
        j = int(np.argmin([abs(z - p) for p in pl]))
        if abs(z - pl[j]) <= cancel_tol * max(1.0, abs(pl[j])):
            cancelled.append(pl[j])
            zl.remove(z)
            pl.pop(j)
    # a cancelled complex root must cancel with its conjugate too: already symmetric as zeros
    # and poles each come in conjugate pairs.
    return FactoredTF(output=output, input=input, gain=float(gain),
                      zeros=np.array(zl, dtype=complex), poles=np.array(pl, dtype=complex),
                      cancelled=_clean(np.array(cancelled, dtype=complex), scale), units=units,
                      all_poles=poles)


def _numerator_poly(A, b, c, d) -> np.ndarray:
    """N(s) with G = N/Δ for SISO: N = det(sI − A + b c) − Δ + d Δ (matrix determinant lemma)."""
    delta = np.real(np.poly(A))
    p2 = np.real(np.poly(A - b @ c))
    return p2 - delta + d[0, 0] * delta


def transfer_function(model, output: str, input: str, **kw) -> FactoredTF:
    """The factored transfer function ``output/input`` of a :class:`LinearModel`."""
    i = model.input_index(input)
    o = model.output_index(output)
    iu = model.input_units[i]
    # per unit of a dimensionless input (a throttle's 0..1), not "m/s/1"
    units = f"{model.output_units[o]} per unit {model.inputs[i]}" if iu in ("1", "-", "") else \
        f"{model.output_units[o]}/{iu}"
    return factored_tf(model.A, model.B[:, i], model.C[o, :], model.D[o, i], output=output,
                       input=input, units=units, **kw)


def transfer_functions(model, outputs: Sequence[str] | None = None,
                       inputs: Sequence[str] | None = None, **kw) -> list[FactoredTF]:
    """Every response transfer function of a model, one per output/input pair (outputs outer)."""
    outputs = list(model.outputs) if outputs is None else list(outputs)
    inputs = list(model.inputs) if inputs is None else list(inputs)
    return [transfer_function(model, o, i, **kw) for i in inputs for o in outputs]
