"""Static-stability flight-test campaigns: plan, fly the stabilised test points, tabulate them.

The procedure of Cook §3.3 (Examples 3.2, 3.3), as flown: at each cg position, trim at the
reference speed with the tab set for zero stick force ("hands off"), which also fixes the power
(level-flight throttle, or idle for a glide); then, **tab and throttle held**, re-trim with the
elevator alone at each test speed and record a stabilised point — fly it for a few seconds and
average, so that measurement noise, turbulence and control-circuit friction, when switched on,
behave as in real data. Points fly in worker processes (:func:`lab.flight.batch.run_batch`);
a point that fails is reported and the campaign goes on.

The output is a table of test points in the canonical columns of :mod:`lab.static.points`, which
:func:`lab.static.reduction.reduce_static` reduces exactly as it reduces real flight-test data.
"""
from __future__ import annotations

import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from .. import units as U
from ..errors import FlightConditionError, ModelFileError, finite_number
from ..flight.aircraft import Aircraft
from ..flight.batch import run_batch
from ..flight.fly import Turbulence, fly
from ..flight.trim import FlightCondition, trim
from ..sensors import MeasurementModel
from .points import point_means

__all__ = ["StaticPlan", "StaticCampaign", "fly_campaign", "POINT_CHANNELS"]

#: Record channels averaged into each test point (their within-point std goes in ``<name>_std``).
POINT_CHANNELS = ("V_tas_m_s", "V_eas_m_s", "V_cas_m_s", "rho_kg_m3", "nz", "elevator_rad",
                  "stick_force_N", "tab_rad", "alpha_rad", "gamma_rad", "throttle", "h_m")


@dataclass(frozen=True)
class StaticPlan:
    """A static-stability campaign: aircraft, condition, cg positions, speeds and how to fly them.

    Parameters
    ----------
    aircraft : str
    altitude_m : float
        Test altitude [m].
    cg_h : sequence of float
        cg positions as fractions of c̄ [-] (at least three for the extrapolation).
    speeds_cas_m_s : sequence of float
        Test speeds [m/s CAS] at each cg.
    reference_speed_cas_m_s : float, optional
        Trim speed that sets tab and power [m/s CAS] (default: the middle test speed).
    weight_kg : float, optional
        Test mass [kg], held at every cg by moving ballast (default: as loaded).
    controls : {"fixed", "free", "both"}
        Which reductions the campaign is for (free needs a modelled stick force).
    power : {"level", "glide"}
        Throttle held at level-flight power for the reference speed (the book's test), or idle.
    tab_variant : bool
        Also re-trim the tab to zero stick force at each speed (the tab-angle-to-trim test).
    power_effects : bool, optional
        Lab models: switch the thrust-line moment and slipstream off (False) or on (True).
    friction_band_N : float
        Lab models: control-circuit friction band [N] (0: none).
    noise : {"none", "light", "moderate"}
        Measurement-noise preset (:mod:`lab.sensors`).
    turbulence : {"none", "light", "moderate"}
    settle_s, average_s : float
        Each point is flown ``settle_s + average_s`` seconds and the last ``average_s`` averaged [s].
    seed : int
        Seeds noise and turbulence (point ``k`` uses ``seed + k``).
    rate_hz : float
        Recording rate for the averaging [Hz].
    """

    aircraft: str
    altitude_m: float
    cg_h: tuple
    speeds_cas_m_s: tuple
    reference_speed_cas_m_s: float | None = None
    weight_kg: float | None = None
    controls: str = "both"
    power: str = "level"
    tab_variant: bool = False
    power_effects: bool | None = None
    friction_band_N: float = 0.0
    noise: str = "none"
    turbulence: str = "none"
    settle_s: float = 2.0
    average_s: float = 3.0
    seed: int = 0
    rate_hz: float = 20.0

    def __post_init__(self):
        E = FlightConditionError
        for k in ("cg_h", "speeds_cas_m_s"):
            v = getattr(self, k)
            if isinstance(v, (str, bytes)) or not hasattr(v, "__iter__"):
                raise E(f"{k} must be a list of numbers, got {v!r}")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("cg_h", tuple(finite_number(h, "cg_h entry", E) for h in self.cg_h))
        set_("speeds_cas_m_s", tuple(finite_number(v, "speed [m/s CAS]", E, positive=True)
                                     for v in self.speeds_cas_m_s))
        set_("altitude_m", finite_number(self.altitude_m, "altitude_m", E))
        FlightCondition(self.altitude_m, V_cas_m_s=self.speeds_cas_m_s[0] if self.speeds_cas_m_s else 50.0)
        # (the condition's own checks, the altitude's range among them, before any point is flown)
        if self.reference_speed_cas_m_s is not None:
            set_("reference_speed_cas_m_s", finite_number(self.reference_speed_cas_m_s, "reference speed", E,
                                                          positive=True))
        for k in ("settle_s", "friction_band_N"):
            set_(k, finite_number(getattr(self, k), k, E))
            if getattr(self, k) < 0:
                raise E(f"{k} must be >= 0, got {getattr(self, k)}")
        for k in ("average_s", "rate_hz"):
            set_(k, finite_number(getattr(self, k), k, E, positive=True))
        if len(self.cg_h) < 3 or len(self.speeds_cas_m_s) < 4:
            raise E(f"a static campaign needs at least 3 cg positions and 4 test speeds to find a neutral point "
                    f"(got {len(self.cg_h)} cg positions and {len(self.speeds_cas_m_s)} speeds)")
        hs = sorted(self.cg_h)
        if min(b - a for a, b in zip(hs, hs[1:])) < 0.0005:
            raise E(f"cg positions {list(self.cg_h)} are closer than 0.0005 c̄ (they would merge into one series)")
        if self.controls not in ("fixed", "free", "both"):
            raise FlightConditionError(f"controls must be fixed, free or both, got {self.controls!r}")
        if self.power not in ("level", "glide"):
            raise FlightConditionError(f"power must be 'level' (held at level-flight power) or 'glide', got {self.power!r}")
        for k in ("noise", "turbulence"):
            if getattr(self, k) not in ("none", "light", "moderate"):
                raise FlightConditionError(f"{k} must be none, light or moderate, got {getattr(self, k)!r}")

    @property
    def reference_speed(self) -> float:
        if self.reference_speed_cas_m_s is not None:
            return float(self.reference_speed_cas_m_s)
        v = sorted(self.speeds_cas_m_s)
        return v[len(v) // 2]

    @classmethod
    def from_toml(cls, path) -> "StaticPlan":
        """Read a plan file (``docs/static-plan.md``): imperial keys ``altitude_ft``, ``speeds_kcas``,
        ``reference_speed_kcas``, or SI ``altitude_m``, ``speeds_cas_m_s``; the rest as the fields."""
        p = Path(path)
        try:
            with p.open("rb") as f:
                d = tomllib.load(f)
        except FileNotFoundError:
            raise ModelFileError(f"no plan file {p}") from None
        except OSError as e:
            raise ModelFileError(f"cannot read plan file {p}: {e.strerror or e}") from None
        except tomllib.TOMLDecodeError as e:
            raise ModelFileError(f"plan file {p} is not valid TOML: {e}") from None
        d = dict(d.get("campaign", d))
        if "altitude_ft" in d:
            d["altitude_m"] = float(d.pop("altitude_ft")) * U.FT_TO_M
        if "speeds_kcas" in d:
            d["speeds_cas_m_s"] = [float(v) * U.KT_TO_M_S for v in d.pop("speeds_kcas")]
        if "reference_speed_kcas" in d:
            d["reference_speed_cas_m_s"] = float(d.pop("reference_speed_kcas")) * U.KT_TO_M_S
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(d) - known)
        if unknown:
            raise ModelFileError(f"plan file {p}: unknown key(s) {unknown}; known: {sorted(known)} "
                                 "(or altitude_ft, speeds_kcas, reference_speed_kcas)")
        missing = [k for k in ("aircraft", "altitude_m", "cg_h", "speeds_cas_m_s") if k not in d]
        if missing:
            raise ModelFileError(f"plan file {p} lacks {missing}")
        try:
            return cls(**d)
        except TypeError as e:  # a wrongly typed value (e.g. cg_h = 0.3)
            raise ModelFileError(f"plan file {p}: {e}") from None

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class _Job:
    plan: StaticPlan
    cg_h: float
    speed_cas_m_s: float
    index: int
    throttle: float | None = None  # None: the reference trim (throttle free or idle)
    tab_rad: float | None = None


@dataclass
class StaticCampaign:
    """What a flown campaign gives: the point table, the reference trims, failures, the plan."""

    plan: StaticPlan
    points: pd.DataFrame
    references: list = field(default_factory=list)
    failures: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"plan": self.plan.to_dict(), "references": self.references, "failures": self.failures,
                "points": int(len(self.points))}


def _aircraft_for(plan: StaticPlan, cg_h: float) -> Aircraft:
    ac = Aircraft.load(plan.aircraft)
    ac.set_loading(weight_kg=plan.weight_kg, cg_h=cg_h)
    if plan.power_effects is not None:
        if not ac.has("aero/power-effects-on"):
            raise FlightConditionError(f"{plan.aircraft} has no power-effects switch (aero/power-effects-on)")
        ac.configure(**{"aero/power-effects-on": 1.0 if plan.power_effects else 0.0})
    if plan.friction_band_N and not ac.has("fcs/stick-friction-band-N"):
        raise FlightConditionError(f"{plan.aircraft} models no control-circuit friction")
    return ac


def _reference_trim(job: _Job) -> dict:
    """Trim at the reference speed: tab for zero stick force (where modelled), power as planned."""
    plan = job.plan
    ac = _aircraft_for(plan, job.cg_h)
    cond = FlightCondition(plan.altitude_m, V_cas_m_s=job.speed_cas_m_s)
    tab = "hands_off" if ac.has_tab and ac.has_stick_force else None
    if plan.power == "level":
        tr = trim(ac, cond, tab=tab)
    else:
        tr = trim(ac, cond, mode="throttle_fixed", throttle=0.0, tab=tab)
    return {"cg_h": tr.cg_h, "throttle": tr.controls["throttle"], "tab_rad": tr.controls["tab_rad"],
            "trim": tr.to_dict()}


def _test_point(job: _Job) -> dict:
    """Re-trim with tab and throttle held (or the tab re-trimmed: tab variant) and record the point."""
    plan = job.plan
    ac = _aircraft_for(plan, job.cg_h)
    cond = FlightCondition(plan.altitude_m, V_cas_m_s=job.speed_cas_m_s)
    tab = job.tab_rad if job.tab_rad is not None else ("hands_off" if ac.has_tab and ac.has_stick_force else None)
    tr = trim(ac, cond, mode="throttle_fixed", throttle=job.throttle, tab=tab)
    # independent streams per (plan seed, point): seed + index would share streams across plans
    seed = int(np.random.SeedSequence([plan.seed, job.index]).generate_state(1)[0])
    meas = MeasurementModel.preset(plan.noise, seed=seed) if plan.noise != "none" else None
    turb = None if plan.turbulence == "none" else Turbulence.level(plan.turbulence)
    initial = None
    if plan.friction_band_N:
        # The trim solves the aerodynamic balance without friction; then the band (full width
        # friction_band_N) is engaged and the recorded force starts where the approach left it:
        # anywhere within the band (seeded), which is the scatter of Cook's Example 3.3.
        # (Set as initial properties, after any re-trim the flight does, so no trim ever sees friction.)
        side = np.random.default_rng(seed).uniform(-1.0, 1.0)
        initial = {"fcs/stick-friction-band-N": plan.friction_band_N,
                   "fcs/stick-force-N": ac.fdm["fcs/stick-force-aero-N"] + 0.5 * side * plan.friction_band_N}
    rec = fly(ac, tr, [], plan.settle_s + plan.average_s, rate_hz=plan.rate_hz, measurement=meas,
              turbulence=turb, seed=seed, freeze_fuel=True, initial_properties=initial)
    seg = rec.segment(plan.settle_s, rec.duration_s + 1e-9)
    row = {"series": f"h={job.cg_h:.3f}", "cg_h": tr.cg_h, "weight_N": tr.weight_N,
           "speed_cas_m_s_target": job.speed_cas_m_s, "CL_trim": tr.CL, "index": job.index,
           "tab_variant": job.tab_rad is None and tab == "hands_off"}
    row.update(point_means(seg, POINT_CHANNELS))
    if "stick_force_N" not in seg.channels:
        row["stick_force_N"] = np.nan
    return row


def fly_campaign(plan: StaticPlan, *, workers: int | None = None,
                 progress: Callable[[int, int], None] | None = None) -> StaticCampaign:
    """Fly every reference trim and test point of ``plan``; tabulate the stabilised points.

    Returns
    -------
    StaticCampaign
        ``points``: one row per successful point (canonical columns of :mod:`lab.static.points`
        plus their within-point standard deviations ``*_std``); ``failures``: the points that did
        not trim or fly, with the reason.
    """
    # refuse an unreachable loading before flying anything (CgOutOfRangeError / WeightOutOfRangeError)
    probe = Aircraft.load(plan.aircraft)
    for h in plan.cg_h:
        probe.set_loading(weight_kg=plan.weight_kg, cg_h=h)
    if plan.tab_variant and not (probe.has_tab and probe.has_stick_force):
        raise FlightConditionError(f"{plan.aircraft} has no trim tab and stick force: the tab-angle-to-trim test "
                                   "does not apply (set tab_variant = false)")
    refs_jobs = [_Job(plan, h, plan.reference_speed, i) for i, h in enumerate(plan.cg_h)]
    n_points = len(plan.cg_h) * len(plan.speeds_cas_m_s) * (2 if plan.tab_variant else 1)
    total = len(refs_jobs) + n_points
    done = [0]

    def prog(k, n):
        done[0] += 1
        if progress:
            progress(done[0], total)

    ref_out = run_batch(refs_jobs, _reference_trim, workers=workers, progress=prog)
    failures, references, jobs = [], [], []
    k = 0
    for job, o in zip(refs_jobs, ref_out):
        if not o.ok:
            failures.append({"cg_h": job.cg_h, "speed_cas_m_s": job.speed_cas_m_s, "stage": "reference trim",
                             "error": f"{o.error_type}: {o.error}"})
            continue
        references.append(o.value)
        for v in plan.speeds_cas_m_s:
            jobs.append(_Job(plan, job.cg_h, v, 1000 + k, throttle=o.value["throttle"], tab_rad=o.value["tab_rad"]))
            k += 1
            if plan.tab_variant:
                jobs.append(_Job(plan, job.cg_h, v, 1000 + k, throttle=o.value["throttle"], tab_rad=None))
                k += 1
    outs = run_batch(jobs, _test_point, workers=workers, progress=prog)
    rows = []
    for job, o in zip(jobs, outs):
        if o.ok:
            rows.append(o.value)
        else:
            failures.append({"cg_h": job.cg_h, "speed_cas_m_s": job.speed_cas_m_s, "stage": "test point",
                             "error": f"{o.error_type}: {o.error}"})
    points = pd.DataFrame(rows)
    if len(points):
        points = points.sort_values(["cg_h", "speed_cas_m_s_target"]).reset_index(drop=True)
    return StaticCampaign(plan, points, references, failures)
