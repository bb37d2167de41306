"""Steady-heading sideslips: the static lateral-directional stability test.

The flight test: from a trim in straight, level flight at the test speed, the pilot holds the
heading and the speed (pitch) while feeding in rudder and opposing aileron to stabilised sideslip
angles either side, power held, and records at each the sideslip β, the aileron ξ and rudder ζ to
hold it and the bank φ that balances the side force. At each point the aircraft is in equilibrium
with p = r = 0, so the rolling and yawing moments balance (Cook's lateral equations, §4.3, with the
rates and their derivatives zero):

    L_v v + L_ξ ξ + L_ζ ζ = 0,     N_v v + N_ξ ξ + N_ζ ζ = 0,     v = V sin β,

and the control angles per unit sideslip measure the aircraft's static stability through its
control powers: positive directional ("weathercock") stability, N_v > 0, asks rudder with the
sideslip (dζ/dβ > 0 in Cook's signs, positive rudder yawing to the left), and a positive dihedral
effect, L_v < 0, asks the aileron against it (dξ/dβ < 0, positive aileron rolling to the left).
The bank per sideslip dφ/dβ > 0 balances the side force Y_v v (Y_v < 0).

:func:`reduce_sideslips` fits the straight lines of ξ, ζ and φ against β (least squares, Student's
t 95 % intervals on the points less two) and says, per gradient, whether its interval lies wholly on
the stable side; a curvature check says whether the relation is linear over the range flown (the
certification wording's "substantially proportional"). It works on a table of measured points as
on the lab's. The lab's flights (:func:`fly_sideslips`) trim each point with the lab's own six-axis
trim at a set sideslip (:func:`lab.flight.trim.trim`, ``sideslip_rad``), power held at the
zero-sideslip trim's, and fly a few seconds with the noise and turbulence asked, averaged.
:func:`sideslip_truth` gives the same gradients from JSBSim's linearisation at the zero-sideslip
trim (the steady solution of the lateral model with p = r = 0), the truth beside the estimates.

Neither the JSBSim fleet nor the lab aircraft models the rudder-pedal or aileron-wheel force, so
the forces a certification test also reads are not here. SI and radians inside; degrees per degree
(rad/rad) for the gradients.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np
import pandas as pd
from scipy import stats

from .. import units as U
from ..errors import InsufficientDataError, MissingChannelsError, SettingsError, TrimError, finite_number
from ..flight.aircraft import Aircraft
from ..flight.batch import run_batch
from ..flight.fly import Turbulence, fly
from ..flight.trim import FlightCondition, trim
from ..sensors import MeasurementModel
from .points import point_means

__all__ = ["SideslipPlan", "SIDESLIP_CHANNELS", "GRADIENTS", "fly_sideslips", "reduce_sideslips",
           "sideslip_truth", "DEFAULT_SIDESLIPS_DEG", "judge_sideslips", "rule_text", "run_sideslips",
           "reduce_sideslip_data", "appropriate_sideslip_deg", "planned_sideslips_deg"]

#: Record channels averaged into each stabilised sideslip point (their std in ``<name>_std``).
SIDESLIP_CHANNELS = ("beta_rad", "phi_rad", "aileron_rad", "rudder_rad", "elevator_rad", "alpha_rad", "V_cas_m_s",
                     "V_tas_m_s", "V_eas_m_s", "rho_kg_m3", "ny", "p_rad_s", "r_rad_s", "psi_rad", "gamma_rad",
                     "throttle", "h_m")
#: A fixed set of sideslips [deg], −8 … 8° by 2°: the benchmark's and the messages' example (a plan
#: given none is planned for its aircraft: :func:`planned_sideslips_deg`).
DEFAULT_SIDESLIPS_DEG = (-8.0, -6.0, -4.0, -2.0, 0.0, 2.0, 4.0, 6.0, 8.0)
#: The gradients read against β: column, key, the stable sign in Cook's conventions, what it shows.
GRADIENTS = (("rudder_rad", "d_rudder_d_beta", +1.0, "directional stability (rudder with the sideslip)"),
             ("aileron_rad", "d_aileron_d_beta", -1.0, "dihedral effect (aileron against the sideslip)"),
             ("phi_rad", "d_phi_d_beta", +1.0, "side force balanced by bank (usually into the sideslip's wind)"))
#: Fewest points and distinct sideslips for a gradient with an interval.
MIN_POINTS = 4
#: Fewest points for the cubic that tests "substantially proportional" (four terms and two degrees
#: of freedom: with fewer, the proportionality is not tested and the rule is not decided).
MIN_POINTS_CUBIC = 6
#: The trim walks out to a sideslip in steps of at most this [rad] (3 deg).
TRIM_STEP_RAD = math.radians(3.0)
#: A sideslip larger than this [rad] (30 deg) in a table is taken for degrees read as radians.
MAX_PLAUSIBLE_SIDESLIP_RAD = math.radians(30.0)
#: A point whose mean roll or yaw rate exceeds this [rad/s] (1 deg/s) was not steady.
STEADY_RATE_RAD_S = math.radians(1.0)
#: The sideslips flown reach the AMC's range when within this of it [deg] (a point is flown to
#: about half a degree).
RANGE_REACH_TOLERANCE_DEG = 0.5
#: "Substantially proportional" read as: the gradient at the largest sideslip flown (the cubic's)
#: within this factor of the gradient at zero, the same sign (a lightening to half, or a stiffening
#: to twice, is flagged; the certification text puts no number on it).
PROPORTIONAL_RATIO = (0.5, 2.0)


@dataclass(frozen=True)
class SideslipPlan:
    """A steady-heading-sideslip test: aircraft, condition, the sideslips and how to fly them.

    Parameters
    ----------
    aircraft : str
    altitude_m : float
        Test altitude [m].
    speed_cas_m_s : float
        Test speed [m/s CAS].
    sideslips_rad : sequence of float, optional
        Stabilised sideslips to fly [rad] (Cook's sign: positive with the wind from the right).
        Default: nine, zero and four each way, out to the larger of the sideslip AMC 25.177(c) calls
        appropriate and the sideslip of half the rudder's travel (through the linearisation's
        rudder gradient), rounded up to a degree (:func:`planned_sideslips_deg`).
    cg_h : float, optional
        cg position [fraction of c̄] (default: as loaded).
    weight_kg : float, optional
        Test mass [kg] (default: as loaded).
    noise : {"none", "light"}
        Measurement noise (:class:`lab.sensors.MeasurementModel` preset).
    turbulence : {"none", "light", "moderate"}
    settle_s, average_s : float
        Each point is flown ``settle_s`` then averaged over ``average_s`` [s].
    seed : int
    rate_hz : float
        Record rate [Hz].
    """

    aircraft: str
    altitude_m: float
    speed_cas_m_s: float
    sideslips_rad: tuple | None = None
    cg_h: float | None = None
    weight_kg: float | None = None
    noise: str = "none"
    turbulence: str = "none"
    settle_s: float = 2.0
    average_s: float = 3.0
    seed: int = 0
    rate_hz: float = 20.0

    def __post_init__(self):
        finite_number(self.altitude_m, "altitude_m")
        if not (finite_number(self.speed_cas_m_s, "speed_cas_m_s") > 0):
            raise SettingsError(f"the test speed {self.speed_cas_m_s!r} m/s must be positive")
        if self.sideslips_rad is None:
            b = tuple(math.radians(x) for x in DEFAULT_SIDESLIPS_DEG)     # checked as a stand-in; chosen at flight
        else:
            b = tuple(float(x) for x in self.sideslips_rad)
            object.__setattr__(self, "sideslips_rad", b)
        if len(b) < MIN_POINTS or len({round(x, 6) for x in b}) < MIN_POINTS:
            raise SettingsError(f"{len(set(b))} distinct sideslip(s): fly at least {MIN_POINTS}, both sides of zero "
                                f"(e.g. {', '.join(f'{x:g}' for x in DEFAULT_SIDESLIPS_DEG)} deg)")
        if not all(math.isfinite(x) and abs(x) <= math.radians(20.0) for x in b):
            raise SettingsError("sideslips must be finite and within ±20 deg")
        if not (min(b) < 0.0 < max(b)):
            raise SettingsError("fly sideslips on both sides of zero (left and right): the gradient is read through "
                                "the trim, and a one-sided test mixes an asymmetry into it")
        if self.noise not in ("none", "light", "moderate"):
            raise SettingsError(f"noise {self.noise!r}: 'none', 'light' or 'moderate'")
        if self.turbulence not in ("none", "light", "moderate"):
            raise SettingsError(f"turbulence {self.turbulence!r}: 'none', 'light' or 'moderate'")
        if not (self.settle_s >= 0 and self.average_s > 0 and self.rate_hz > 0):
            raise SettingsError("settle_s >= 0, average_s > 0 and rate_hz > 0")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["sideslips_deg"] = None if self.sideslips_rad is None else [math.degrees(x) for x in self.sideslips_rad]
        return d


@dataclass(frozen=True)
class _Job:
    plan: SideslipPlan
    beta_rad: float
    index: int
    throttle: float | None = None


def _aircraft_for(plan: SideslipPlan) -> Aircraft:
    ac = Aircraft.load(plan.aircraft)
    if plan.cg_h is not None or plan.weight_kg is not None:
        ac.set_loading(weight_kg=plan.weight_kg, cg_h=plan.cg_h)
    return ac


def _reference(plan: SideslipPlan) -> tuple[Aircraft, object]:
    ac = _aircraft_for(plan)
    return ac, trim(ac, FlightCondition(plan.altitude_m, V_cas_m_s=plan.speed_cas_m_s))


def _point(job: _Job) -> dict:
    """Trim at the sideslip with the power held, fly the settle and averaging time, average."""
    plan = job.plan
    ac = _aircraft_for(plan)
    cond = FlightCondition(plan.altitude_m, V_cas_m_s=plan.speed_cas_m_s)
    # walk out from zero sideslip in steps, each trim started from the last (as the pilot feeds the
    # rudder in): from the default start the solver missed trims the aircraft has (review: the
    # c172p's 10-12 deg at 100 KCAS)
    n_steps = max(1, math.ceil(abs(job.beta_rad) / TRIM_STEP_RAD))
    guess = None
    for k in range(1, n_steps + 1):
        beta = job.beta_rad * k / n_steps
        tries = ([guess] if guess is not None else []) + [None]   # warm, then cold (a warm start can lead astray)
        for n, start in enumerate(tries):
            try:
                tr = trim(ac, cond, mode="throttle_fixed", throttle=job.throttle, sideslip_rad=beta, guess=start)
                break
            except TrimError as e:
                if n + 1 < len(tries):
                    continue
                if k < n_steps:
                    raise TrimError(f"on the way out to {math.degrees(job.beta_rad):+.1f} deg, at "
                                    f"{math.degrees(beta):+.1f} deg: {e}", condition=e.condition,
                                    residuals=e.residuals, reason=e.reason) from None
                raise
        guess = tr.unknowns
    seed = int(np.random.SeedSequence([plan.seed, job.index]).generate_state(1)[0])
    meas = MeasurementModel.preset(plan.noise, seed=seed) if plan.noise != "none" else None
    turb = None if plan.turbulence == "none" else Turbulence.level(plan.turbulence)
    rec = fly(ac, tr, [], plan.settle_s + plan.average_s, rate_hz=plan.rate_hz, measurement=meas,
              turbulence=turb, seed=seed, freeze_fuel=True)
    seg = rec.segment(plan.settle_s, rec.duration_s + 1e-9)
    row = {"beta_target_rad": job.beta_rad, "cg_h": tr.cg_h, "weight_N": tr.weight_N, "index": job.index}
    row.update(point_means(seg, SIDESLIP_CHANNELS))      # the heading by its circular mean
    return row


def fly_sideslips(plan: SideslipPlan, *, workers: int | None = None,
                  progress: Callable[[int, int], None] | None = None) -> tuple[pd.DataFrame, list[dict], dict]:
    """Fly ``plan``: the zero-sideslip trim (power for level flight), then each sideslip, power held.

    Returns ``(points, failures, reference)``: one row per stabilised point (the averaged
    :data:`SIDESLIP_CHANNELS`, their ``*_std``, ``beta_target_rad``), the points that did not trim
    or fly with the reason, and the reference trim (``trim``: its dict; ``throttle``;
    ``sideslips_deg`` flown; the linearisation's ``truth`` there, :func:`sideslip_truth`; the
    rudder's ``rudder_reach_rad`` from it, :func:`_rudder_reach_rad`), each made once.

    Raises
    ------
    lab.errors.TrimError
        If the zero-sideslip reference does not trim (nothing else can be flown).
    """
    ac, ref = _reference(plan)
    thr = float(ref.controls["throttle"])
    reach, truth = _rudder_reach_rad(ac), sideslip_truth(ac)
    betas = plan.sideslips_rad
    if betas is None:
        betas = tuple(math.radians(b) for b in planned_sideslips_deg(ac, plan.speed_cas_m_s * U.M_S_TO_KT,
                                                                     truth=truth, reach_rad=reach))
    jobs = [_Job(plan, b, 1000 + k, thr) for k, b in enumerate(betas)]
    out = run_batch(jobs, _point, workers=workers, progress=progress)
    rows, failures = [], []
    for job, o in zip(jobs, out):
        if o.ok:
            rows.append(o.value)
        else:
            failures.append({"beta_deg": math.degrees(job.beta_rad), "error": f"{o.error_type}: {o.error}"})
    return pd.DataFrame(rows), failures, {"trim": ref.to_dict(), "throttle": thr,
                                          "sideslips_deg": [math.degrees(b) for b in betas], "truth": truth,
                                          "rudder_reach_rad": reach}


# ------------------------------------------------------------------------------------------------
def _line(x: np.ndarray, y: np.ndarray) -> dict:
    """Least-squares line y = a + b x, its 95 % interval, and a quadratic term's significance."""
    n = len(x)
    X = np.column_stack([np.ones(n), x])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    dof = n - 2
    s2 = float(r @ r) / dof
    cov = s2 * np.linalg.inv(X.T @ X)
    se = math.sqrt(max(cov[1, 1], 0.0))
    t = float(stats.t.ppf(0.975, dof))
    out = {"gradient": float(coef[1]), "se": se, "ci95": [float(coef[1] - t * se), float(coef[1] + t * se)],
           "at_zero_rad": float(coef[0]), "residual_std_rad": math.sqrt(s2), "dof": dof}
    # "substantially proportional": a quadratic term (the sideslip's asymmetry) and a cubic one (the
    # gradient changing with |β|); with fewer than MIN_POINTS_CUBIC points, or sideslips that do not
    # determine a cubic, it is not tested
    Xc = np.column_stack([np.ones(n), x, x ** 2, x ** 3])
    if n >= MIN_POINTS_CUBIC and len(np.unique(np.round(x, 6))) >= 4 and np.linalg.matrix_rank(Xc) == 4:
        cc, *_ = np.linalg.lstsq(Xc, y, rcond=None)
        rc = y - Xc @ cc
        dc = n - 4
        s2c = float(rc @ rc) / dc
        bmax = float(np.max(np.abs(x)))
        # the gradient at zero and at the largest |β| flown, from the cubic: the change the line hides
        g0, gmax = float(cc[1]), float(cc[1] + 3 * cc[3] * bmax ** 2)
        cvc = s2c * np.linalg.inv(Xc.T @ Xc)
        out["nonlinearity"] = {"p_value": float(_f_test(r, rc, dof, dc)) if s2c > 0 else 0.0,
                               "gradient_at_zero": g0, "gradient_at_max_beta": gmax, "max_beta_rad": bmax,
                               "quadratic_t": float(cc[2] / math.sqrt(cvc[2, 2])) if cvc[2, 2] > 0 else math.nan}
    return out


def _f_test(r_small, r_big, dof_small, dof_big) -> float:
    """p of the extra terms (the nested models' F test)."""
    ss_s, ss_b = float(r_small @ r_small), float(r_big @ r_big)
    k = dof_small - dof_big
    if k <= 0:
        return math.nan
    if ss_b <= 0:
        return 0.0 if ss_s > 0 else 1.0
    F = ((ss_s - ss_b) / k) / (ss_b / dof_big)
    return float(stats.f.sf(F, k, dof_big))


def reduce_sideslips(points: pd.DataFrame) -> dict:
    """The gradients of rudder, aileron and bank against sideslip, with 95 % intervals and verdicts.

    Parameters
    ----------
    points : pandas.DataFrame
        One row per stabilised point: ``beta_rad`` and ``rudder_rad``, ``aileron_rad`` (Cook's
        signs: positive rudder yaws left, positive aileron rolls left), optionally ``phi_rad``,
        ``V_cas_m_s``; SI. A table through a column map (:func:`lab.static.points.read_points`
        with ``blank_nz_is_level``) arrives in these names.

    Returns
    -------
    dict
        ``gradients``: per quantity (``d_rudder_d_beta`` …) the gradient [rad/rad], its standard
        error and 95 % interval, the residual scatter, the stable sign, ``verdict`` ("stable",
        "unstable" or "undecided": the interval's side of zero), and ``nonlinearity`` (F-test p of
        quadratic and cubic terms; the cubic's gradient at zero and at the largest sideslip);
        ``points``, ``beta_range_deg``, ``speed_kcas`` (mean, where given), ``notes``.

    Raises
    ------
    lab.errors.MissingChannelsError
        Without ``beta_rad`` or both control columns.
    lab.errors.InsufficientDataError
        Fewer than four points with a sideslip, or sideslips not on both sides of zero.
    """
    if "beta_rad" not in points.columns:
        raise MissingChannelsError(f"a sideslip table needs beta_rad (the sideslip angle, rad); it has "
                                   f"{', '.join(map(str, points.columns))}")
    have = [c for c, *_ in GRADIENTS if c in points.columns]
    if not {"rudder_rad", "aileron_rad"} & set(have):
        raise MissingChannelsError("a sideslip table needs rudder_rad or aileron_rad (rad, Cook's signs); it has "
                                   f"{', '.join(map(str, points.columns))}")
    beta = pd.to_numeric(points["beta_rad"], errors="coerce").to_numpy(float)
    notes = []
    out = {"gradients": {}, "notes": notes}
    ok_b = np.isfinite(beta)
    if ok_b.sum() < MIN_POINTS or len(np.unique(np.round(beta[ok_b], 4))) < 3:
        raise InsufficientDataError(f"{int(ok_b.sum())} point(s) with a sideslip at "
                                    f"{len(np.unique(np.round(beta[ok_b], 4)))} sideslip(s): the gradients need at "
                                    f"least {MIN_POINTS} points at three sideslips or more; fly more")
    if not (beta[ok_b].min() < 0 < beta[ok_b].max()):
        raise InsufficientDataError("the sideslips are all on one side of zero: fly them left and right, the "
                                    "gradient is read through the trim")
    bad_cells = int(points["beta_rad"].notna().sum() - np.isfinite(beta).sum())
    if bad_cells:
        notes.append(f"{bad_cells} sideslip cell(s) are not numbers and were left out")
    if float(np.max(np.abs(beta[ok_b]))) > MAX_PLAUSIBLE_SIDESLIP_RAD:
        raise InsufficientDataError(f"sideslips up to {float(np.max(np.abs(beta[ok_b]))):.3g} rad "
                                    f"({math.degrees(float(np.max(np.abs(beta[ok_b])))):.0f} deg): more than "
                                    f"{math.degrees(MAX_PLAUSIBLE_SIDESLIP_RAD):.0f} deg, not a steady sideslip; are "
                                    "the angles in degrees? give beta_rad in radians, or map the column with its unit "
                                    "(docs/column-map.md)")
    for col in ("p_rad_s", "r_rad_s"):
        if col in points.columns:
            rate = pd.to_numeric(points[col], errors="coerce").to_numpy(float)
            unsteady = int(np.sum(ok_b & np.isfinite(rate) & (np.abs(rate) > STEADY_RATE_RAD_S)))
            if unsteady:
                notes.append(f"{unsteady} point(s) with a mean {col.split('_')[0]} beyond "
                             f"{math.degrees(STEADY_RATE_RAD_S):g} deg/s: not steady (turbulence, or the point not "
                             "stabilised); their controls are not the equilibrium's")
    out["points"] = int(ok_b.sum())
    out["beta_range_deg"] = [math.degrees(float(beta[ok_b].min())), math.degrees(float(beta[ok_b].max()))]
    if "V_cas_m_s" in points.columns:
        v = pd.to_numeric(points["V_cas_m_s"], errors="coerce").to_numpy(float)
        if np.isfinite(v).any():
            out["speed_kcas"] = float(np.nanmean(v)) * U.M_S_TO_KT
            spread = float(np.nanmax(v) - np.nanmin(v)) * U.M_S_TO_KT
            if spread > 0.05 * out["speed_kcas"]:
                notes.append(f"the speed varied by {spread:.0f} kt over the points: the gradients scale with the "
                             "dynamic pressure's effect on the control powers; hold the speed")
    for col, key, sign, what in GRADIENTS:
        if col not in points.columns:
            continue
        y = pd.to_numeric(points[col], errors="coerce").to_numpy(float)
        ok = ok_b & np.isfinite(y)
        if ok.sum() < MIN_POINTS or len(np.unique(np.round(beta[ok], 4))) < 3 or not (beta[ok].min() < 0 < beta[ok].max()):
            notes.append(f"{col}: {int(ok.sum())} point(s) with a value, at sideslips that do not give a gradient "
                         f"through the trim (at least {MIN_POINTS} points, three sideslips, both sides of zero): "
                         "no gradient")
            continue
        g = _line(beta[ok], y[ok])
        lo, hi = g["ci95"]
        s_lo, s_hi = sorted((sign * lo, sign * hi))
        # the bank's sign is not a stability: it says which way the side force lies ("usual": Y_v < 0)
        words = ("stable", "unstable") if col != "phi_rad" else ("usual sign", "unusual sign")
        g.update({"stable_sign": "+" if sign > 0 else "-", "shows": what,
                  "verdict": words[0] if s_lo > 0 else words[1] if s_hi < 0 else "undecided"})
        nl = g.get("nonlinearity")
        if nl and nl["p_value"] < 0.01 and nl["gradient_at_zero"]:
            ratio = nl["gradient_at_max_beta"] / nl["gradient_at_zero"]
            nl["ratio_max_to_zero"] = ratio
            said = (f"its gradient is {nl['gradient_at_zero']:.3f} at zero and {nl['gradient_at_max_beta']:.3f} at "
                    f"{math.degrees(nl['max_beta_rad']):.0f} deg (the cubic through the points; p = {nl['p_value']:.2g})")
            if not PROPORTIONAL_RATIO[0] <= ratio <= PROPORTIONAL_RATIO[1]:
                nl["substantially_proportional"] = False
                notes.append(f"{col} is not substantially proportional to the sideslip over the range flown: {said}")
            else:
                nl["substantially_proportional"] = True
                if abs(ratio - 1.0) > 0.10:
                    notes.append(f"{col}'s gradient changes by {100 * (ratio - 1):+.0f} % over the range flown: {said}")
        elif nl:
            nl["substantially_proportional"] = True
        if not nl:
            g["nonlinearity"] = {"substantially_proportional": None,
                                 "why": f"fewer than {MIN_POINTS_CUBIC} points (or sideslips that do not determine a "
                                        "cubic): the proportionality is not tested"}
        out["gradients"][key] = g
    return out


def sideslip_truth(ac: Aircraft) -> dict:
    """The gradients from JSBSim's linearisation at ``ac``'s current (zero-sideslip) trim.

    The lateral model ``[v, p, r, φ, ψ]`` / ``[ξ, ζ]`` (:func:`lab.flight.linearise.linearise`,
    FGLinearization's Jacobian) held steady with p = r = 0: its v̇, ṗ and ṙ rows give φ, ξ and ζ per
    unit v, times V for per unit sideslip (v = V sin β ≈ V β). Returns ``{key: gradient}`` for the
    keys of :data:`GRADIENTS`, with ``V_tas_m_s`` and ``source``.
    """
    from ..flight.linearise import linearise

    lin = linearise(ac.fdm, as_flown=False)
    lat = lin.continuous.lateral
    st = [s.lower() for s in lat.states]
    ins = [s.lower() for s in lat.inputs]
    A, B = np.asarray(lat.A, float), np.asarray(lat.B, float)
    iv, ip, ir, iphi = (st.index(k) for k in ("v", "p", "r", "phi"))
    ixi, izeta = ins.index("xi"), ins.index("zeta")
    rows = [iv, ip, ir]
    M = np.column_stack([A[rows, iphi], B[rows, ixi], B[rows, izeta]])
    sol = np.linalg.solve(M, -A[rows, iv])           # per unit v [rad per m/s]
    V = float(ac.fdm["velocities/vt-fps"]) * U.FT_TO_M
    phi_v, xi_v, zeta_v = (float(x) * V for x in sol)
    return {"d_rudder_d_beta": zeta_v, "d_aileron_d_beta": xi_v, "d_phi_d_beta": phi_v, "V_tas_m_s": V,
            "source": "JSBSim FGLinearization at the zero-sideslip trim, lateral model held steady (p = r = 0)"}


# ------------------------------------------------------------------------------------------------
#: AMC 25.177(c) 2.1: the sideslip appropriate to a transport's operation, that of a 30 kt
#: crosswind, β = arcsin(30 / V[KCAS]), with 15° "generally appropriate" as the most.
AMC_CROSSWIND_KT = 30.0
AMC_MAX_SIDESLIP_DEG = 15.0


def planned_sideslips_deg(ac, speed_kcas: float, *, truth: dict | None = None,
                          reach_rad: tuple[float, float] | None = None) -> tuple[float, ...]:
    """Nine sideslips for ``ac`` trimmed at zero sideslip [deg]: zero and four each way, out to the
    larger of the AMC's (:func:`appropriate_sideslip_deg`) and that of half the rudder's travel
    through the linearisation's rudder gradient (the rule's own bound), rounded up to a degree and
    at most 20 deg and not past full rudder. The test plans from the prediction, as a flight-test
    engineer does. ``truth`` and ``reach_rad``: :func:`sideslip_truth` and :func:`_rudder_reach_rad`
    of ``ac`` if already made."""
    top = appropriate_sideslip_deg(speed_kcas)
    cap = 20.0
    lo, hi = _rudder_reach_rad(ac) if reach_rad is None else reach_rad
    if math.isfinite(lo) and math.isfinite(hi):
        g = (truth or sideslip_truth(ac))["d_rudder_d_beta"]
        if g > 0:
            top = max(top, math.degrees(0.5 * min(-lo, hi) / g), math.degrees(0.5 * max(-lo, hi) / g))
            cap = min(cap, math.degrees(min(-lo, hi) / g))       # not past full rudder (review: ±15 on the c172p)
    top = min(cap, max(4.0, float(math.ceil(top - 1e-9))))
    top = math.floor(top) if top == cap else top
    return tuple(float(x) for x in np.linspace(-top, top, 9))


def appropriate_sideslip_deg(speed_kcas: float) -> float:
    """The sideslip AMC 25.177(c) takes as appropriate at ``speed_kcas`` [deg]: arcsin(30 kt / V), at most 15°."""
    return min(math.degrees(math.asin(min(1.0, AMC_CROSSWIND_KT / speed_kcas))), AMC_MAX_SIDESLIP_DEG)


def _crossing(beta: np.ndarray, dz: np.ndarray, target: float, side: int) -> float | None:
    """The sideslip [rad] on ``side`` (+1, −1) at which the rudder's travel ``dz`` first reaches
    ``target`` going out from zero (linear between points), or None if it never does."""
    sel = side * beta >= 0
    order = np.argsort(side * beta[sel])
    b, z = beta[sel][order], dz[sel][order]
    for k in range(len(b)):
        if side * z[k] >= side * target:
            if k == 0 or side * z[k - 1] >= side * target:
                return float(b[k])
            f = (target - z[k - 1]) / (z[k] - z[k - 1])
            return float(b[k - 1] + f * (b[k] - b[k - 1]))
    return None


def _rudder_keeps_growing(points: pd.DataFrame, grad: dict) -> dict:
    """25.177(d) on the rudder's movements: going out from zero each way, more rudder for more sideslip
    at every point (a step back larger than three times the points' noise counts as a reversal: the
    noise read from the second differences along the sideslip, robustly, so that the curve's own bend
    does not count as noise; at least 0.1 deg, a rudder transducer's resolution); the forces, which
    (d) also reads, are not modelled."""
    b = pd.to_numeric(points["beta_rad"], errors="coerce").to_numpy(float)
    z = pd.to_numeric(points["rudder_rad"], errors="coerce").to_numpy(float)
    ok = np.isfinite(b) & np.isfinite(z)
    b, z = b[ok], z[ok]
    zs = z[np.argsort(b)]
    d2 = np.diff(zs, 2)
    noise = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0) if len(d2) >= 3 else 0.0
    margin = max(3.0 * noise, math.radians(0.1))
    out = {"rule": "14 CFR 25.177(d), rudder movements only", "reversal_margin_deg": math.degrees(margin),
           "noise_deg": math.degrees(noise)}
    for side, name in ((+1, "positive"), (-1, "negative")):
        sel = side * b > 0
        order = np.argsort(side * b[sel])
        zz = side * z[sel][order]
        steps = np.diff(np.concatenate([[side * float(grad["at_zero_rad"])], zz]))
        worst = int(np.argmin(steps)) if len(steps) else None
        out[name] = {"points": int(sel.sum()),
                     "to_deg": side * math.degrees(float(np.max(side * b[sel]))) if sel.any() else None,
                     "increasing": bool(len(steps) and steps.min() >= -margin),
                     "smallest_step_deg": math.degrees(float(steps[worst])) if worst is not None else None}
    out["increasing"] = bool(out["positive"]["increasing"] and out["negative"]["increasing"])
    return out


def _movements(g: dict, why: list) -> tuple[dict, bool | None]:
    """Per control: the stable sense and the proportionality; and both together (the rule reads both)."""
    rows = {}
    for key in ("d_rudder_d_beta", "d_aileron_d_beta"):
        if key not in g:
            why.append(f"no {key.split('_')[1]} gradient: the rule reads both the aileron and the rudder")
            continue
        v = g[key]
        prop = (v.get("nonlinearity") or {}).get("substantially_proportional")
        rows[key] = {"stable_sense": v["verdict"], "substantially_proportional": prop,
                     "meets": (False if v["verdict"] == "unstable" or prop is False else
                               True if v["verdict"] == "stable" and prop is True else None)}
    both = (False if any(r["meets"] is False for r in rows.values()) else
            True if len(rows) == 2 and all(r["meets"] for r in rows.values()) else None)
    return rows, both


def judge_sideslips(reduced: dict, rudder_reach_rad: tuple[float, float] | None = None,
                    points: pd.DataFrame | None = None) -> dict:
    """14 CFR 25.177(c) read on the reduced gradients: the rudder and aileron "substantially
    proportional to the angle of sideslip in a stable sense" (each gradient's interval on its stable
    side, and the cubic's gradient at the largest sideslip within :data:`PROPORTIONAL_RATIO` of the
    one at zero) over the range of sideslips the rule asks. The forces, which the rule reads too, are
    not modelled; the factor of proportionality's "limits found necessary for safe operation" are
    the applicant's, not the rule's, and are not judged.

    The range has two bounds, both needed for "met": the one AMC 25.177(c) calls appropriate
    (:func:`appropriate_sideslip_deg`, from the table's speed; capped at the sideslip of full rudder
    where that is less), and the rule's own, the sideslips of half the available rudder
    (``rudder_reach_rad``: the rudder's travel from the trim each way, [negative, positive] rad,
    Cook's sign; the 180 lb of pedal force that may come first is not modelled). With ``points``
    (the table) the half-rudder bound is read on the rudder the points measured, and a test flown
    well beyond the range (25.177(d)'s larger sideslips) is judged within it: beyond it the rule
    asks only that more rudder is needed for more sideslip (``larger_sideslips``, on the movements).

    Returns ``controls`` (per control), ``meets_over_sideslips_flown``, ``meets`` (True only when
    both bounds are known and reached; False wherever a control fails; None otherwise), the bounds
    and whether each was reached, and ``notes`` saying what was not known or not reached."""
    g = reduced["gradients"]
    why: list[str] = []
    lo_f, hi_f = reduced["beta_range_deg"]
    tol = RANGE_REACH_TOLERANCE_DEG
    out = {"rule": "14 CFR 25.177(c) (Amdt. 25-135), control movements only", "sideslip_flown_deg": [lo_f, hi_f],
           "range_reach_tolerance_deg": tol, "notes": why}
    g_r = (g.get("d_rudder_d_beta") or {}).get("gradient")
    reach_ok = bool(rudder_reach_rad) and all(math.isfinite(x) for x in rudder_reach_rad) and bool(g_r and g_r > 0)
    full = None
    if reach_ok:
        lo_r, hi_r = rudder_reach_rad
        out["rudder_reach_deg"] = [math.degrees(lo_r), math.degrees(hi_r)]
        full = [math.degrees(lo_r / g_r), math.degrees(hi_r / g_r)]
        out["full_rudder_sideslip_deg"] = full
        out["half_rudder_sideslip_deg"] = [0.5 * full[0], 0.5 * full[1]]
    # the AMC's bound
    need = None
    v = reduced.get("speed_kcas")
    if v and v > 0:
        need = appropriate_sideslip_deg(v)
        out["appropriate_sideslip_amc_deg"] = need
        if full and need > min(-full[0], full[1]):
            need = min(-full[0], full[1])
            why.append(f"the AMC's {out['appropriate_sideslip_amc_deg']:.1f} deg is beyond the sideslip of full rudder "
                       f"({need:.1f} deg): the appropriate range is taken to full rudder")
        out["appropriate_sideslip_deg"] = need
    else:
        why.append("no speed in the table: the sideslip range the AMC calls appropriate is not known")
    # half the rudder, read on the rudder the points flew: the sideslip each way where its travel from the
    # trim crosses half the available (review: the line's gradient credited a lightening rudder)
    measured_half = None
    if reach_ok and points is not None and "rudder_rad" in points.columns:
        bb = pd.to_numeric(points["beta_rad"], errors="coerce").to_numpy(float)
        zz = pd.to_numeric(points["rudder_rad"], errors="coerce").to_numpy(float) - float(g["d_rudder_d_beta"]["at_zero_rad"])
        ok = np.isfinite(bb) & np.isfinite(zz)
        measured_half = [_crossing(bb[ok], zz[ok], 0.5 * rudder_reach_rad[0], -1),
                         _crossing(bb[ok], zz[ok], 0.5 * rudder_reach_rad[1], +1)]
        out["rudder_flown_deg"] = [math.degrees(float(zz[ok].min())), math.degrees(float(zz[ok].max()))]
        out["half_rudder_sideslip_deg"] = [math.degrees(m) if m is not None else pred
                                           for m, pred in zip(measured_half, out["half_rudder_sideslip_deg"])]
        out["half_rudder_sideslip_source"] = ("where the rudder flown crossed it" if None not in measured_half else
                                              "through the rudder's gradient where the points do not reach it")
    # the range to judge within, and the gradients there
    if need is not None and full is not None and points is not None:
        h_ = out["half_rudder_sideslip_deg"]
        r_lo, r_hi = min(-need, h_[0]), max(need, h_[1])
        if lo_f < r_lo - 1.0 or hi_f > r_hi + 1.0:
            b = np.degrees(pd.to_numeric(points["beta_rad"], errors="coerce").to_numpy(float))
            inside = points[(b >= r_lo - tol) & (b <= r_hi + tol)]
            try:
                g = reduce_sideslips(inside)["gradients"]
                out["judged_within_deg"] = [r_lo - tol, r_hi + tol]
                why.append(f"judged within the rule's range, {r_lo:+.1f} … {r_hi:+.1f} deg ({len(inside)} points); beyond "
                           "it, 25.177(d) asks only that more rudder is needed for more sideslip (read on the rudder's movements)")
            except (InsufficientDataError, MissingChannelsError):
                why.append("too few points within the rule's range to judge it there: judged over every sideslip flown")
    if points is not None and "rudder_rad" in points.columns and "d_rudder_d_beta" in reduced["gradients"]:
        out["larger_sideslips"] = _rudder_keeps_growing(points, reduced["gradients"]["d_rudder_d_beta"])
    rows, movements = _movements(g, why)
    out["controls"] = rows
    out["meets_over_sideslips_flown"] = movements
    amc_reached = None
    if need is not None:
        amc_reached = bool(min(-lo_f, hi_f) >= need - tol)
        if not amc_reached:
            why.append(f"the sideslips flown (to {min(-lo_f, hi_f):.1f} deg both ways) fall short of the {need:.1f} deg "
                       "AMC 25.177(c) calls appropriate")
    out["range_reached"] = amc_reached
    half_reached = None
    if reach_ok:
        h = out["half_rudder_sideslip_deg"]
        if measured_half is not None:
            # reached where the rudder flown crossed half the available (within the tolerance's worth of rudder)
            slack = g_r * math.radians(tol)
            fl = [math.radians(x) for x in out["rudder_flown_deg"]]
            half_reached = bool(fl[1] >= 0.5 * rudder_reach_rad[1] - slack and fl[0] <= 0.5 * rudder_reach_rad[0] + slack)
        else:
            half_reached = bool(lo_f <= h[0] + tol and hi_f >= h[1] - tol)
        if not half_reached:
            why.append(f"the sideslips flown do not reach those of half the available rudder ({h[0]:+.1f} … {h[1]:+.1f} "
                       "deg), which the rule's range must include (unless 180 lb of pedal force comes first: not "
                       "modelled)")
    else:
        why.append("the rudder's travel is not known: the rule's own bound, half the available rudder, is not read")
    out["half_rudder_range_reached"] = half_reached
    out["meets"] = (False if movements is False else
                    True if movements and amc_reached and half_reached else None)
    return out


def rule_text(rule: dict) -> str:
    """The 25.177(c) reading in words (stdout, report, replay)."""
    names = {"d_rudder_d_beta": "rudder", "d_aileron_d_beta": "aileron"}
    if rule["meets"] is True:
        return ("met on the control movements over the range the AMC calls appropriate and the sideslips of half the "
                "available rudder")
    if rule["meets"] is False:
        bad = [k for k, r in rule["controls"].items() if r["meets"] is False]
        how = ["gradient is not on the stable side" if rule["controls"][k]["stable_sense"] == "unstable"
               else "movement is not substantially proportional" for k in bad]
        return "not met: " + "; ".join(f"the {names[k]}'s {h}" for k, h in zip(bad, how))
    if rule.get("meets_over_sideslips_flown"):
        return ("undecided: the control movements meet it over the sideslips flown, but the rule's range is not shown ("
                + "; ".join(n for n in rule.get("notes") or [] if "reach" in n or "short" in n or "not known" in n
                            or "not read" in n) + ")")
    return "undecided" + (f": {'; '.join(rule['notes'])}" if rule.get("notes") else
                          ": an interval spans zero, or the proportionality is not tested")


@dataclass
class SideslipOutcome:
    """A reduced steady-heading-sideslip test: points, gradients, the rule's reading, the truth."""

    points: pd.DataFrame
    reduced: dict
    judged: dict
    truth: dict | None
    conditions: dict
    failures: list
    notes: list

    def to_dict(self) -> dict:
        return {"gradients": self.reduced["gradients"], "points": self.reduced["points"],
                "beta_range_deg": self.reduced["beta_range_deg"], "speed_kcas": self.reduced.get("speed_kcas"),
                "rule": self.judged, "truth": self.truth, "conditions": self.conditions,
                "failures": list(self.failures), "notes": list(self.reduced["notes"]) + list(self.notes)}


def _rudder_reach_rad(ac) -> tuple[float, float]:
    """The rudder's travel from the (zero-sideslip) trim to the ends of its command map, each way
    [rad, Cook's sign: (negative, positive)]: the stops where the map found them, else full command.
    ``(nan, nan)`` without a map."""
    from ..flight.controls import surface_map

    lad = (surface_map(ac).ladder or {}).get("rudder")
    if lad is None:
        return math.nan, math.nan
    cs, angles, c0, *_ = lad
    sign = surface_map(ac).sign["rudder"]
    a0 = float(np.interp(c0, cs, angles))
    ends = sorted(sign * (float(a) - a0) for a in (angles[0], angles[-1]))
    return (ends[0], ends[1]) if ends[0] < 0 < ends[1] else (math.nan, math.nan)


def run_sideslips(plan: SideslipPlan, *, workers: int | None = None, progress=None) -> SideslipOutcome:
    """Fly ``plan``, reduce it, judge it, with the linearisation at the zero-sideslip trim for the truth
    (an unreachable loading is refused by that trim's loading, before any point flies)."""
    pts, failures, ref = fly_sideslips(plan, workers=workers, progress=progress)
    if not len(pts):
        why = "; ".join(f"{f['beta_deg']:+.1f} deg: {f['error']}" for f in failures[:3])
        raise InsufficientDataError(f"no sideslip point flew ({why})")
    try:
        reduced = reduce_sideslips(pts)
    except InsufficientDataError as e:
        if not failures:
            raise
        why = "; ".join(f"{f['beta_deg']:+.1f} deg: {f['error']}" for f in failures[:4])
        raise InsufficientDataError(f"{e} ({len(failures)} point(s) did not trim or fly: {why})") from None
    reach, truth = ref["rudder_reach_rad"], ref["truth"]
    notes = []
    if failures:
        notes.append(f"{len(failures)} sideslip point(s) did not trim or fly (listed under failures, with the trim's "
                     "reason)")
    conditions = {"aircraft": plan.aircraft, "altitude_m": plan.altitude_m, "altitude_ft": plan.altitude_m * U.M_TO_FT,
                  "speed_kcas": plan.speed_cas_m_s * U.M_S_TO_KT, "cg_h": ref["trim"].get("cg_h"),
                  "weight_N": ref["trim"].get("weight_N"), "throttle": ref["throttle"], "noise": plan.noise,
                  "turbulence": plan.turbulence, "seed": plan.seed, "settle_s": plan.settle_s,
                  "average_s": plan.average_s, "sideslips_deg": ref["sideslips_deg"],
                  "sideslips_chosen": "given" if plan.sideslips_rad is not None else
                  "planned: to the larger of the AMC's sideslip and half the rudder's (planned_sideslips_deg)"}
    known = all(map(math.isfinite, reach))
    if known:
        conditions["rudder_reach_deg"] = [math.degrees(x) for x in reach]
    else:
        notes.append("the rudder's travel is not known from its command map: the rule's half-rudder sideslips are not "
                     "known")
    return SideslipOutcome(pts, reduced, judge_sideslips(reduced, reach if known else None, pts),
                           truth, conditions, failures, notes)


def reduce_sideslip_data(path, *, column_map=None, rudder_travel_rad: float | None = None) -> SideslipOutcome:
    """Reduce a table of measured steady-heading-sideslip points (CSV; canonical names and SI, or a
    column map as for the static points: ``docs/column-map.md``). No simulator, no truth.
    ``rudder_travel_rad``: the rudder's travel from the trim each way [rad], for the rule's
    half-rudder sideslips."""
    from .points import check_angles_in_radians, read_point_columns

    if rudder_travel_rad is not None and not (math.isfinite(rudder_travel_rad)
                                              and math.radians(2.0) <= rudder_travel_rad <= math.radians(60.0)):
        raise SettingsError(f"rudder travel {math.degrees(rudder_travel_rad):g} deg: give the rudder's travel from the "
                            "trim each way, 2 to 60 deg (in degrees: a value below 2 is likely radians)")
    pts = read_point_columns(path, column_map)
    check_angles_in_radians(pts, {col: f"no steady-heading sideslip point holds that much {what}" for col, what in
                                  (("rudder_rad", "rudder"), ("aileron_rad", "aileron"), ("beta_rad", "sideslip"),
                                   ("phi_rad", "bank"))})
    reduced = reduce_sideslips(pts)
    # a measured table whose control reads unstable is more often a sign convention than an aeroplane (review:
    # a right-pedal-positive rudder read dζ/dβ −1.10, 'unstable', and 25.177(c) not met, without a word)
    for key, col, what, conv in (("d_rudder_d_beta", "rudder_rad", "rudder",
                                  "positive rudder trailing edge left, yawing the nose left"),
                                 ("d_aileron_d_beta", "aileron_rad", "aileron",
                                  "positive aileron right aileron down, rolling left")):
        g = (reduced.get("gradients") or {}).get(key) or {}
        if g.get("verdict") == "unstable":
            reduced.setdefault("notes", []).append(
                f"the {what} reads unstable ({key} {g['gradient']:+.3f} deg/deg): check the data system's sign "
                f"convention first (the lab's is Cook's: {conv}, sideslip positive with the wind from the right); "
                f"a {what} positive the other way needs scale = -1 on {col} in the column map")
    reach = (-rudder_travel_rad, rudder_travel_rad) if rudder_travel_rad else None
    cond = {"data": str(path), "column_map": None if column_map is None else str(column_map)}
    if reach:
        cond["rudder_reach_deg"] = [math.degrees(x) for x in reach]
    return SideslipOutcome(pts, reduced, judge_sideslips(reduced, reach, pts), None, cond, [], [])
