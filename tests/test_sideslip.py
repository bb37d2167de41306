"""Steady-heading sideslips (lab.static.sideslip): the lab's trim at a set sideslip, the reduction's
gradients and verdicts on exact lines, real JSBSim flights against the linearisation, the command
line on a measured table, and the refusals."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from lab.errors import InsufficientDataError, MissingChannelsError, SettingsError
from lab.static.sideslip import SideslipPlan, judge_sideslips, reduce_sideslips, rule_text, run_sideslips
from lab import units as U

D = math.radians


def _table(k_rudder=1.1, k_aileron=-0.54, k_phi=0.7, betas_deg=(-8, -6, -4, -2, 0, 2, 4, 6, 8), cubic=0.0,
           noise=0.0, seed=0):
    """Exact lines (plus an optional cubic in the rudder and seeded scatter), Cook's signs, SI."""
    rng = np.random.default_rng(seed)
    b = np.radians(np.array(betas_deg, float))
    e = (lambda: noise * rng.standard_normal(len(b)))
    return pd.DataFrame({"beta_rad": b, "rudder_rad": k_rudder * b + cubic * b ** 3 + e(),
                         "aileron_rad": k_aileron * b + e(), "phi_rad": k_phi * b + e(),
                         "V_cas_m_s": np.full(len(b), 160.0 * U.KT_TO_M_S)})


def test_exact_lines_give_their_gradients_and_the_stable_verdicts():
    d = reduce_sideslips(_table())
    g = d["gradients"]
    assert g["d_rudder_d_beta"]["gradient"] == pytest.approx(1.1, abs=1e-12)
    assert g["d_aileron_d_beta"]["gradient"] == pytest.approx(-0.54, abs=1e-12)
    assert g["d_phi_d_beta"]["gradient"] == pytest.approx(0.7, abs=1e-12)
    assert [g[k]["verdict"] for k in ("d_rudder_d_beta", "d_aileron_d_beta", "d_phi_d_beta")] == [
        "stable", "stable", "usual sign"]          # the bank's sign is the side force's, not a stability
    # a side force of the unusual sign (the pa28 in JSBSim reads dφ/dβ −0.19) is said so, not "unstable"
    assert reduce_sideslips(_table(k_phi=-0.2))["gradients"]["d_phi_d_beta"]["verdict"] == "unusual sign"
    assert d["speed_kcas"] == pytest.approx(160.0) and d["points"] == 9
    j = judge_sideslips(d)
    assert j["meets_over_sideslips_flown"] is True
    # AMC 25.177(c): arcsin(30/160) = 10.8 deg, more than the 8 deg flown: the rule's range is not shown,
    # so the rule is not called met (review: "met" had been printed over a range short of it)
    assert j["appropriate_sideslip_deg"] == pytest.approx(math.degrees(math.asin(30 / 160))) and not j["range_reached"]
    assert j["meets"] is None and "not shown" in rule_text(j)
    # flown to ±11 deg (nine points) the AMC's range is reached; the rule's own bound (half the rudder) needs
    # the rudder's travel, and without it the rule is not called met (review: one bound had sufficed)
    t = _table(betas_deg=tuple(np.linspace(-11, 11, 9)))
    j = judge_sideslips(reduce_sideslips(t))
    assert j["range_reached"] and j["half_rudder_range_reached"] is None and j["meets"] is None
    assert rule_text(j).startswith("undecided") and "travel is not known" in rule_text(j)
    j = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(20), D(20)), points=t)
    assert j["half_rudder_range_reached"] and j["meets"] is True
    # the wrong sense: an aircraft that asks rudder against the sideslip is directionally unstable
    bad = reduce_sideslips(_table(k_rudder=-0.3, noise=D(0.05)))
    assert bad["gradients"]["d_rudder_d_beta"]["verdict"] == "unstable" and judge_sideslips(bad)["meets"] is False


def test_a_gradient_that_fades_at_large_sideslip_is_not_substantially_proportional():
    # rudder 1.1 β − 60 β³: its gradient 1.1 at zero and 1.1 − 180 β² = −0.07 at 8 deg (lightening to reversal)
    d = reduce_sideslips(_table(cubic=-60.0, noise=D(0.01), seed=2))
    nl = d["gradients"]["d_rudder_d_beta"]["nonlinearity"]
    assert nl["gradient_at_zero"] == pytest.approx(1.1, rel=0.02)
    assert nl["gradient_at_max_beta"] == pytest.approx(1.1 - 180 * D(8) ** 2, abs=0.05)
    assert nl["substantially_proportional"] is False and any("not substantially proportional" in n for n in d["notes"])
    assert judge_sideslips(d)["controls"]["d_rudder_d_beta"]["meets"] is False
    # a mild bend (+15 % at 8 deg) is said but still proportional
    d = reduce_sideslips(_table(cubic=1.1 * 0.05 / D(8) ** 2, noise=D(0.002), seed=3))
    nl = d["gradients"]["d_rudder_d_beta"]["nonlinearity"]
    assert nl["substantially_proportional"] is True and nl["ratio_max_to_zero"] == pytest.approx(1.15, abs=0.03)


def test_the_tables_that_cannot_give_gradients_are_refused():
    with pytest.raises(MissingChannelsError, match="beta_rad"):
        reduce_sideslips(_table().drop(columns="beta_rad"))
    with pytest.raises(MissingChannelsError, match="rudder_rad or aileron_rad"):
        reduce_sideslips(_table().drop(columns=["rudder_rad", "aileron_rad"]))
    with pytest.raises(InsufficientDataError, match="one side of zero"):
        reduce_sideslips(_table(betas_deg=(0, 2, 4, 6, 8)))
    with pytest.raises(InsufficientDataError, match="at least 4"):
        reduce_sideslips(_table(betas_deg=(-4, 0, 4)))
    with pytest.raises(SettingsError, match="both sides of zero"):
        SideslipPlan("jetstream", 3000.0, 80.0, tuple(D(b) for b in (1, 2, 3, 4)))
    with pytest.raises(SettingsError, match="at least 4"):
        SideslipPlan("jetstream", 3000.0, 80.0, (D(-2), D(0), D(2)))


def test_the_jetstreams_sideslips_flown_read_the_linearisations_gradients():
    # real JSBSim flights, noise-free, five sideslips over ±6 deg (a short test: 0.5 s settle, 1 s mean).
    # Measured: rudder and aileron lines within 0.05 % of the linearisation's, the bank 0.3 %; asked
    # within 1 % and 3 % (the line over ±6 deg carries the small bend the cubic shows)
    plan = SideslipPlan("jetstream", 10000 * U.FT_TO_M, 160 * U.KT_TO_M_S, tuple(D(b) for b in (-6, -3, 0, 3, 6)),
                        settle_s=0.5, average_s=1.0)
    o = run_sideslips(plan, workers=1)
    g, t = o.reduced["gradients"], o.truth
    assert g["d_rudder_d_beta"]["gradient"] == pytest.approx(t["d_rudder_d_beta"], rel=0.01)
    assert g["d_aileron_d_beta"]["gradient"] == pytest.approx(t["d_aileron_d_beta"], rel=0.01)
    assert g["d_phi_d_beta"]["gradient"] == pytest.approx(t["d_phi_d_beta"], rel=0.03)
    # and the truth is what a stable aircraft has: rudder with the sideslip, aileron against it
    assert t["d_rudder_d_beta"] > 0 > t["d_aileron_d_beta"] and t["d_phi_d_beta"] > 0
    assert o.judged["meets_over_sideslips_flown"] is None and not o.failures    # five points: proportionality untested
    json.dumps(o.to_dict(), allow_nan=False)


def test_the_command_line_reduces_a_measured_table_through_a_column_map(tmp_path, capsys):
    from lab.cli import main

    t = _table(noise=D(0.05), seed=5)
    foreign = pd.DataFrame({"SSA_deg": np.degrees(t["beta_rad"]), "RUD_deg": np.degrees(t["rudder_rad"]),
                            "AIL_deg": np.degrees(t["aileron_rad"]), "ROLL_deg": np.degrees(t["phi_rad"]),
                            "KCAS": t["V_cas_m_s"] * U.M_S_TO_KT})
    foreign.to_csv(tmp_path / "ss.csv", index=False)
    (tmp_path / "map.toml").write_text(
        '[channels]\nbeta_rad = { column = "SSA_deg", unit = "deg" }\nrudder_rad = { column = "RUD_deg", unit = "deg" }\n'
        'aileron_rad = { column = "AIL_deg", unit = "deg" }\nphi_rad = { column = "ROLL_deg", unit = "deg" }\n'
        'V_cas_m_s = { column = "KCAS", unit = "kt" }\n')
    assert main(["sideslip", "--data", str(tmp_path / "ss.csv"), "--column-map", str(tmp_path / "map.toml"),
                 "--out", str(tmp_path / "r"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["gradients"]["d_rudder_d_beta"]["gradient"] == pytest.approx(1.1, abs=0.02)
    assert d["speed_kcas"] == pytest.approx(160.0) and d["truth"] is None
    readme = (tmp_path / "r" / "README.md").read_text()
    assert "14 CFR 25.177(c)" in readme and (tmp_path / "r" / "sideslip_gradients.png").stat().st_size > 10_000
    # simulator flags with a table do nothing: one clear error
    assert main(["sideslip", "--data", str(tmp_path / "ss.csv"), "--aircraft", "jetstream"]) == 2
    assert "flies nothing" in capsys.readouterr().err
    # a range that starts with a minus sign is a value, not an option (argparse had said "expected one argument")
    assert main(["sideslip", "--data", str(tmp_path / "ss.csv"), "--sideslips-deg", "-6:6:3"]) == 2
    err = capsys.readouterr().err
    assert "--sideslips-deg would do nothing" in err and "expected one argument" not in err
    # a rudder positive the other way (right pedal) reads unstable: the result says to check the sign
    # convention first (review: 'unstable' and 25.177(c) not met, without a word)
    foreign.assign(RUD_deg=-foreign["RUD_deg"]).to_csv(tmp_path / "flip.csv", index=False)
    assert main(["sideslip", "--data", str(tmp_path / "flip.csv"), "--column-map", str(tmp_path / "map.toml"),
                 "--out", str(tmp_path / "f"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["gradients"]["d_rudder_d_beta"]["verdict"] == "unstable"
    assert any("check the data system's sign convention" in n and "scale = -1 on rudder_rad" in n for n in d["notes"])
    # degrees read as radians (the map's unit dropped) is one clear error, not a gradient of 1.1 rad per rad
    (tmp_path / "bad.toml").write_text((tmp_path / "map.toml").read_text().replace(
        'rudder_rad = { column = "RUD_deg", unit = "deg" }', 'rudder_rad = { column = "RUD_deg", unit = "rad" }'))
    assert main(["sideslip", "--data", str(tmp_path / "ss.csv"), "--column-map", str(tmp_path / "bad.toml")]) == 2
    assert "looks like degrees read as radians" in capsys.readouterr().err
    from lab.cli import _sideslips_deg
    assert _sideslips_deg("-6:6:3") == [-6.0, -3.0, 0.0, 3.0, 6.0] and _sideslips_deg("-4,0,4") == [-4.0, 0.0, 4.0]


def test_the_trim_holds_a_set_sideslip_in_straight_flight_and_refuses_it_elsewhere():
    from lab.errors import FlightConditionError
    from lab.flight.aircraft import Aircraft
    from lab.flight.trim import FlightCondition, trim

    ac = Aircraft.load("c172p")
    cond = FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=100 * U.KT_TO_M_S)
    tr = trim(ac, cond, sideslip_rad=D(5))
    # the sideslip held, the rates zero, a stable aircraft's controls (rudder with, aileron against it)
    assert ac.fdm["aero/beta-rad"] == pytest.approx(D(5), abs=1e-6) and tr.request["sideslip_rad"] == D(5)
    assert tr.controls["rudder_rad"] > 0 > tr.controls["aileron_rad"] and tr.state["phi_rad"] > 0
    assert max(abs(v) for k, v in tr.residuals.items()) < 1e-3
    with pytest.raises(FlightConditionError, match="straight flight"):
        trim(ac, cond, mode="pullup", load_factor=1.5, sideslip_rad=D(2))
    with pytest.raises(FlightConditionError, match="within ±0.35 rad"):
        trim(ac, cond, sideslip_rad=0.5)


def test_review_cases_the_rule_is_not_called_met_on_less_than_it_reads():
    """Review: five points had passed "substantially proportional" untested; one control had met the
    rule alone; degrees read as radians passed; per-control subsets went unchecked; an exact cubic fit
    read as "too few points"."""
    # five points: no cubic, the proportionality not tested, the rule undecided (not met)
    five = reduce_sideslips(_table(betas_deg=(-10, -5, 0, 5, 10)))
    assert five["gradients"]["d_rudder_d_beta"]["nonlinearity"]["substantially_proportional"] is None
    j = judge_sideslips(five)
    assert j["controls"]["d_rudder_d_beta"]["meets"] is None and j["meets"] is None
    # one control only: the rule reads both
    j = judge_sideslips(reduce_sideslips(_table(betas_deg=tuple(np.linspace(-11, 11, 9))).drop(columns="rudder_rad")))
    assert j["meets"] is None and any("no rudder gradient" in n for n in j["notes"])
    # degrees in a radians column: refused with the likely cause
    t = _table()
    with pytest.raises(InsufficientDataError, match="are the angles in degrees"):
        reduce_sideslips(t.assign(beta_rad=np.degrees(t["beta_rad"])))
    # a control whose values are on one side only after its gaps: no gradient for it, said
    t = _table()
    t.loc[t["beta_rad"] < 0, "aileron_rad"] = np.nan
    d = reduce_sideslips(t)
    assert "d_aileron_d_beta" not in d["gradients"] and any("aileron_rad" in n for n in d["notes"])
    # repeated sideslips (two points at each of three) determine a line
    d = reduce_sideslips(_table(betas_deg=(-4, -4, 0, 0, 4, 4), noise=D(0.01)))
    assert d["gradients"]["d_rudder_d_beta"]["gradient"] == pytest.approx(1.1, abs=0.01)
    assert d["gradients"]["d_rudder_d_beta"]["nonlinearity"]["substantially_proportional"] is None
    # an exact line: the cubic fits it exactly and the proportionality is tested, not "too few points"
    nl = reduce_sideslips(_table())["gradients"]["d_aileron_d_beta"]["nonlinearity"]
    assert nl["substantially_proportional"] is True and nl["gradient_at_zero"] == pytest.approx(-0.54)
    # a negative decimal after --sideslips-deg is a value too
    from lab.cli import main
    assert main(["sideslip", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "-100",
                 "--sideslips-deg", "-.5,0,.5,1"]) == 2


def test_the_planned_sideslips_reach_the_amcs_and_half_the_rudders():
    # the Jetstream at 160 KCAS: the AMC's arcsin(30/160) = 10.8 deg; its rudder's ±25 deg travel at the
    # linearisation's 1.103 deg/deg gives 11.3 deg for half of it: the plan goes to 12 deg, nine points
    from lab.static.sideslip import _reference, planned_sideslips_deg
    ac, _ = _reference(SideslipPlan("jetstream", 10000 * U.FT_TO_M, 160 * U.KT_TO_M_S))
    b = planned_sideslips_deg(ac, 160.0)
    assert len(b) == 9 and b[0] == -12.0 and b[-1] == 12.0 and 0.0 in b


def test_the_rules_half_rudder_bound():
    # rudder travel ±20 deg at 1.1 deg/deg: half of it is ±9.09 deg of sideslip, which ±8 does not reach
    # (the AMC's 10.8 at 160 KCAS neither); ±11 reaches both
    j = judge_sideslips(reduce_sideslips(_table()), rudder_reach_rad=(-D(20), D(20)))
    assert j["half_rudder_sideslip_deg"] == pytest.approx([-10 / 1.1, 10 / 1.1]) and not j["half_rudder_range_reached"]
    t = _table(betas_deg=tuple(np.linspace(-11, 11, 9)))
    j = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(20), D(20)), points=t)
    assert j["half_rudder_range_reached"] and j["meets"] is True and "half the available rudder" in rule_text(j)
    assert j["rudder_flown_deg"] == pytest.approx([-12.1, 12.1])        # 1.1 x 11 deg, read on the rudder flown
    # a rudder that lightens (gradient 0.56 of its zero-sideslip value at 11 deg) is read on what it flew:
    # 10.3 deg, short of half a ±21.6 deg travel, though the line's gradient put half of it at 10.6 deg of sideslip
    # (review: the line had credited it)
    t = _table(betas_deg=tuple(np.linspace(-11, 11, 9)), cubic=-4.4, noise=D(0.01), seed=4)
    j = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(21.6), D(21.6)), points=t)
    assert j["half_rudder_range_reached"] is False and j["meets"] is None
    # a table flown far beyond the rule's range (to ±20 deg at 300 KCAS, the rudder fading past 10 deg) is judged
    # within it: AMC 5.7 deg, half the ±20 deg rudder 9.1 deg (review: the fade beyond had read "not met")
    b = np.radians(np.linspace(-20, 20, 17))
    rud = np.where(np.abs(b) <= D(10), 1.1 * b, np.sign(b) * (1.1 * D(10) + 0.22 * (np.abs(b) - D(10))))
    t = pd.DataFrame({"beta_rad": b, "rudder_rad": rud, "aileron_rad": -0.54 * b, "V_cas_m_s": 300 * U.KT_TO_M_S})
    j = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(20), D(20)), points=t)
    assert j["judged_within_deg"] == pytest.approx([-9.59, 9.59], abs=0.02) and j["meets"] is True
    # at 300 KCAS the AMC asks 5.7 deg, which ±8 reaches; half the rudder (±9.1) is not: not shown
    t = _table().assign(V_cas_m_s=300 * U.KT_TO_M_S)
    j = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(20), D(20)), points=t)
    assert j["range_reached"] and j["meets"] is None and "half the available rudder" in rule_text(j)
    # the AMC's angle beyond full rudder (c172p-like: 15 deg asked, travel ±16 deg at 1.1 deg/deg = 14.5 deg):
    # the appropriate range is taken to full rudder
    t = _table(betas_deg=tuple(np.linspace(-15, 15, 9))).assign(V_cas_m_s=100 * U.KT_TO_M_S)
    j = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(16), D(16)), points=t)
    assert j["appropriate_sideslip_amc_deg"] == pytest.approx(15.0)
    assert j["appropriate_sideslip_deg"] == pytest.approx(16 / 1.1) and j["range_reached"]


def test_trim_and_fly_take_a_sideslip_from_the_command_line(tmp_path, capsys):
    from lab.cli import main

    assert main(["trim", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "100", "--sideslip-deg", "-5",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["beta_rad"] == pytest.approx(D(-5), abs=1e-6) and d["rudder_rad"] < 0 < d["aileron_rad"]
    # a release from the steady sideslip, controls held: the record starts at the sideslip
    assert main(["fly", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "100", "--sideslip-deg", "4",
                 "--duration-s", "1", "--out", str(tmp_path)]) == 0
    rec = pd.read_csv(next(tmp_path.glob("*.csv")), comment="#")
    assert rec["beta_rad"].iloc[0] == pytest.approx(D(4), abs=D(0.05))


def test_a_trim_guess_is_clipped_ignored_where_unknown_and_changes_nothing_without_one():
    from lab.flight.aircraft import Aircraft
    from lab.flight.trim import FlightCondition, trim

    ac = Aircraft.load("jetstream")
    cond = FlightCondition(10000 * U.FT_TO_M, V_cas_m_s=160 * U.KT_TO_M_S)
    cold = trim(ac, cond, sideslip_rad=D(6))
    again = trim(ac, cond, sideslip_rad=D(6), guess={})
    assert again.unknowns == pytest.approx(cold.unknowns, abs=1e-9)            # an empty guess: the default starts
    warm = trim(ac, cond, sideslip_rad=D(6), guess={**cold.unknowns, "no_such_unknown": 1.0, "rudder_cmd_norm": 9.0})
    assert warm.unknowns["rudder_cmd_norm"] == pytest.approx(cold.unknowns["rudder_cmd_norm"], abs=1e-4)
    assert warm.evaluations < cold.evaluations          # started near the answer (clipped 9 -> 1 still converges)


def test_25_177_d_more_rudder_for_more_sideslip():
    # the fading rudder above keeps growing (0.22 deg/deg past 10 deg): (d) holds; one that reverses past
    # 12 deg (rudder lock's signature) does not
    b = np.radians(np.linspace(-20, 20, 17))
    rud = np.where(np.abs(b) <= D(10), 1.1 * b, np.sign(b) * (1.1 * D(10) + 0.22 * (np.abs(b) - D(10))))
    t = pd.DataFrame({"beta_rad": b, "rudder_rad": rud, "aileron_rad": -0.54 * b, "V_cas_m_s": 300 * U.KT_TO_M_S})
    d = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(20), D(20)), points=t)["larger_sideslips"]
    assert d["increasing"] and d["positive"]["to_deg"] == pytest.approx(20.0) and d["negative"]["to_deg"] == pytest.approx(-20.0)
    rev = np.where(np.abs(b) <= D(12), 1.1 * b, np.sign(b) * (1.1 * D(12) - 0.5 * (np.abs(b) - D(12))))
    t = t.assign(rudder_rad=rev)
    d = judge_sideslips(reduce_sideslips(t), rudder_reach_rad=(-D(20), D(20)), points=t)["larger_sideslips"]
    assert not d["increasing"] and d["positive"]["smallest_step_deg"] == pytest.approx(-1.25, abs=0.01)
