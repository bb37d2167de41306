"""The mode benchmark's calibration statistics (benchmarks/bench_modes.py): z-scores of the
errors in units of the claimed standard error, and the exact interval of a coverage."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "bench_modes", Path(__file__).resolve().parents[1] / "benchmarks" / "bench_modes.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def test_z_score_is_the_error_in_claimed_standard_errors():
    # a 95 % interval of half-width 1.96 claims a standard error of 1: an error of 0.5 is z = 0.5
    est = {"wn_rad_s": 2.5, "wn_ci95": [0.54, 4.46], "zeta": 0.30, "zeta_ci95": [0.10, 0.30]}
    z = bench.z_scores("short_period", est, {"wn_rad_s": 2.0, "zeta": 0.25})
    assert z["wn"] == pytest.approx(0.5, rel=1e-12)
    assert z["zeta"] == pytest.approx(0.05 / (0.10 / 1.96), rel=1e-12)


def test_z_score_roll_and_spiral_and_missing_intervals():
    z = bench.z_scores("roll", {"time_constant_s": 0.5, "time_constant_ci95": [0.3, 0.5]}, {"time_constant_s": 0.4})
    assert z["roll"] == pytest.approx(0.1 / (0.1 / 1.96))
    z = bench.z_scores("spiral", {"eigenvalue_1_s": -0.01, "eigenvalue_ci95": [-0.03, 0.01]},
                       {"eigenvalue_1_s": -0.02})
    assert z["spiral"] == pytest.approx(0.01 / (0.02 / 1.96))
    # no interval, or a zero-width one: no score (rather than an infinite one)
    assert bench.z_scores("roll", {"time_constant_s": 0.5, "time_constant_ci95": None}, {"time_constant_s": 0.4}) == {}
    assert bench.z_scores("spiral", {"eigenvalue_1_s": -0.01, "eigenvalue_ci95": [-0.01, -0.01]},
                          {"eigenvalue_1_s": -0.02}) == {}


def test_coverage_interval_is_clopper_pearson():
    # textbook values: 9 of 10 -> [0.5550, 0.9975]; 10 of 10 -> [0.6915, 1]; 0 of 10 -> [0, 0.3085]
    assert bench.coverage_interval(9, 10) == pytest.approx([0.5550, 0.9975], abs=1e-4)
    assert bench.coverage_interval(10, 10) == pytest.approx([0.6915, 1.0], abs=1e-4)
    assert bench.coverage_interval(0, 10) == pytest.approx([0.0, 0.3085], abs=1e-4)
    # and it holds the truth as often as it says: p = 0.9, n = 30, over all outcomes (exact: >= 95 %)
    from scipy.stats import binom

    n, p = 30, 0.9
    hold = sum(binom.pmf(k, n, p) for k in range(n + 1)
               if bench.coverage_interval(k, n)[0] <= p <= bench.coverage_interval(k, n)[1])
    assert hold >= 0.95


def test_summarise_reports_calibration():
    # two seeds of one method: errors +1 and -1 claimed standard error -> z_mean 0, z_spread sqrt(2)
    def run(seed, wn, zeta_covered=True):
        est = {"wn_rad_s": wn, "wn_ci95": [wn - 1.96 * 0.1, wn + 1.96 * 0.1], "zeta": 0.3, "zeta_ci95": [0.2, 0.4]}
        err = {"wn_rel_error": wn / 2.0 - 1, "zeta_error": 0.0, "wn_covered": True, "zeta_covered": zeta_covered}
        return {"aircraft": "c172p", "noise": "light", "seed": seed, "modes": [
            {"name": "short_period", "truth": {"wn_rad_s": 2.0, "zeta": 0.3},
             "methods": [{"method": "modal", "estimate": est, "error": err}]}]}
    runs = [run(0, 2.1), run(1, 1.9)]
    rows = bench.summarise(runs)
    seeds = bench.per_seed(runs)
    assert [(p["seed"], p["method"]) for p in seeds] == [(0, "modal"), (1, "modal")]
    assert seeds[0]["z"]["wn"] == pytest.approx(1.0) and seeds[1]["error"]["wn_rel_error"] == pytest.approx(-0.05)
    (row,) = rows
    assert row["stats"]["wn"]["z_mean"] == pytest.approx(0.0, abs=1e-9)
    assert row["stats"]["wn"]["z_spread"] == pytest.approx(np.sqrt(2.0))
    assert row["coverage"] == 1.0 and row["coverage_ci95"] == pytest.approx([0.1581, 1.0], abs=1e-4)
    # the judged coverage is joint (both intervals of a seed); each quantity's own is in its stats
    (row,) = bench.summarise([run(0, 2.1), run(1, 1.9, zeta_covered=False)])
    assert row["coverage"] == 0.5
    assert row["stats"]["wn"]["coverage"] == 1.0 and row["stats"]["zeta"]["coverage"] == 0.5


def test_mode_records_study_summary():
    # benchmarks/study_mode_records.py: bias, spread and worst of each error, z mean/spread, and a
    # run counted covered only when every interval of it covers the truth
    spec = importlib.util.spec_from_file_location(
        "study_mode_records", Path(__file__).resolve().parents[1] / "benchmarks" / "study_mode_records.py")
    study = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(study)
    runs = [{"seed": 1, "iv": {"error": {"wn_rel_error": 0.01, "zeta_error": -0.02, "wn_covered": True,
                                         "zeta_covered": True}, "z": {"wn": 1.0, "zeta": -1.0}}},
            {"seed": 2, "iv": {"error": {"wn_rel_error": -0.03, "zeta_error": 0.00, "wn_covered": True,
                                         "zeta_covered": False}, "z": {"wn": -3.0, "zeta": 0.0}}},
            {"seed": 3, "failure": "no estimate"}]
    s = study.summarise(runs, ["iv", "output_error"])
    assert set(s) == {"iv"}                      # a method that never gave an estimate is left out
    iv = s["iv"]
    assert iv["n"] == 2 and iv["covered"] == 1
    assert iv["wn_rel_error"]["bias"] == pytest.approx(-0.01)
    assert iv["wn_rel_error"]["sd"] == pytest.approx(np.std([0.01, -0.03], ddof=1))
    assert iv["wn_rel_error"]["worst"] == pytest.approx(0.03)
    assert iv["z_wn"]["mean"] == pytest.approx(-1.0) and iv["z_wn"]["spread"] == pytest.approx(np.std([1.0, -3.0], ddof=1))


def test_errors_against_the_truth_at_the_speed_flown():
    """The diagnostic beside the judged error: the same estimate against truth.at_record_speed
    (relative for ω_n and T, absolute for ζ and λ), with its own coverage; absent without it."""
    est = {"wn_rad_s": 0.2436, "wn_ci95": [0.2411, 0.2462], "zeta": 0.103, "zeta_ci95": [0.098, 0.109]}
    truth = {"wn_rad_s": 0.2426, "zeta": 0.112,
             "at_record_speed": {"V_cas_m_s": 51.1, "wn_rad_s": 0.2436, "zeta": 0.110}}
    at = bench.error_at_record_speed("phugoid", est, truth)
    assert at["wn"] == {"error": pytest.approx(0.0), "covered": True}
    assert at["zeta"]["error"] == pytest.approx(-0.007) and at["zeta"]["covered"] is False
    sp = bench.error_at_record_speed("spiral", {"eigenvalue_1_s": -0.0019, "eigenvalue_ci95": [-0.0146, 0.0109]},
                                     {"eigenvalue_1_s": 0.0017, "at_record_speed": {"eigenvalue_1_s": 0.0002}})
    assert sp["spiral"]["error"] == pytest.approx(-0.0021) and sp["spiral"]["covered"]
    assert bench.error_at_record_speed("roll", {"time_constant_s": 0.14}, {"time_constant_s": 0.145}) is None

    def run(seed):
        err = {"wn_rel_error": 0.0041, "zeta_error": -0.009, "wn_covered": True, "zeta_covered": False}
        return {"aircraft": "c172p", "noise": "light", "seed": seed, "modes": [
            {"name": "phugoid", "truth": truth, "methods": [{"method": "equation_error", "estimate": est,
                                                            "error": err}]}]}
    (row,) = bench.summarise([run(0), run(1)])
    assert row["coverage"] == 0.0                       # judged: against the trim's truth, ζ missed
    assert row["at_record_speed"]["coverage"] == 0.0 and row["at_record_speed"]["n"] == 2
    assert row["at_record_speed"]["stats"]["wn"]["coverage"] == 1.0
    assert row["at_record_speed"]["stats"]["zeta"]["bias"] == pytest.approx(-0.007)
