"""Static stability: flight-test plans and their reduction to neutral points (Cook §3.3).

* :mod:`lab.static.points` — the table of stabilised test points (canonical columns, SI), the
  reference geometry and loading sheet, reading real or simulated point tables;
* :mod:`lab.static.reduction` — pure data reduction: C_L and C_H per point, trim slopes per cg,
  neutral points with Fieller confidence intervals, static margins;
* :mod:`lab.static.campaign` — flying the test points in JSBSim (imports the simulator);
* :mod:`lab.static.truth` — the flying model's own neutral points, to compare with.

Only the first two are imported here, so ``import lab.static`` never loads JSBSim.
"""
from lab.static.points import (
    POINT_COLUMNS,
    RHO0_KG_M3,
    LoadingSheet,
    StaticGeometry,
    dynamic_pressure_Pa,
    eas_from_cas_m_s,
    prepare_points,
    read_loading,
    read_points,
)
from lab.static.reduction import (
    STABLE_SIGN,
    NeutralPointResult,
    SeriesFit,
    StaticResult,
    fit_trim_slopes,
    hinge_moment_coefficient,
    lift_coefficient,
    neutral_point,
    neutral_point_vs_CL,
    reduce_static,
)

__all__ = [
    "POINT_COLUMNS", "RHO0_KG_M3", "LoadingSheet", "StaticGeometry", "dynamic_pressure_Pa", "prepare_points",
    "read_points", "read_loading", "eas_from_cas_m_s", "STABLE_SIGN", "NeutralPointResult", "SeriesFit", "StaticResult", "fit_trim_slopes",
    "hinge_moment_coefficient", "lift_coefficient", "neutral_point", "neutral_point_vs_CL", "reduce_static",
]
