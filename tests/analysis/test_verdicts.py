"""Every verdict rule on hand-made numbers, on each side of its threshold (`analysis.verdicts`)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from helpers import PAPER, ROOT

from stc_mujoco.analysis import orbits, verdicts
from stc_mujoco.analysis import paper_values as pv
from stc_mujoco.analysis.metrics import METRIC_KEYS
from stc_mujoco.analysis.verdicts import Outcome
from stc_mujoco.config import Plant, Study
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import Result
from stc_mujoco.study import plan
from stc_mujoco.study.results import StudyResults

CONFIRMED, REFUTED, NOT_COMPARABLE, NOT_RUN = (
    Outcome.CONFIRMED,
    Outcome.REFUTED,
    Outcome.NOT_COMPARABLE,
    Outcome.NOT_RUN,
)


def _fake(metrics_by_name: dict, **fields) -> StudyResults:
    st = Study(**{"horizon": 20.0, **fields}, controllers=list(metrics_by_name))
    res = StudyResults(st, "x.yaml", ())
    for n, m in metrics_by_name.items():
        full = dict.fromkeys(METRIC_KEYS)
        full.update(m)
        res.mujoco[n] = Result(full, None, full["fell"])
    res.sweep_setup = plan.sweep_setup(st)
    return res


def _claims(res) -> dict:
    return {c.key: c for c in verdicts.claims(verdicts.Lookup(res))}


def test_outcome_words_and_the_consistency_mark():
    assert [str(o) for o in Outcome] == ["confirmed", "refuted", "not comparable", "not run"]
    assert Outcome.of(True) is CONFIRMED and Outcome.of(False) is REFUTED
    assert verdicts.undecided("smc-st not run") is NOT_RUN and verdicts.undecided("fell at 2 s") is NOT_COMPARABLE
    v = verdicts.Verdict("k", "c", "r", CONFIRMED, "e")
    assert not v.is_consistency_check
    assert verdicts.Verdict(
        "k", "c", "r", CONFIRMED, "e", consistency="homogeneity fixes the slope"
    ).is_consistency_check


# --- the paper's claims ---------------------------------------------------------------------------


BASE = {
    "fl": {"mse": 1e-3, "reach_time": 4.1},
    "smc-st": {"mse": 5e-4, "reach_time": 1.07, "sliding_time": 1.3},
    "bst": {"mse": 3e-4, "reach_time": 0.95, "sliding_time": 0.7},
}


def test_paper_claims_follow_the_numbers():
    v = {k: c.outcome for k, c in _claims(_fake(BASE)).items()}
    assert v["bst-reaches-reference-faster"] is v["bst-reaches-surface-faster"] is CONFIRMED
    assert v["bst-lowest-mse"] is CONFIRMED and v["fl-converges-5s"] is CONFIRMED
    assert v["st-chattering"] is NOT_RUN  # smc-sign not run
    v = _claims(_fake({n: BASE[n] for n in ("smc-st", "bst")}))
    assert v["bst-lowest-mse"].outcome is NOT_RUN and v["bst-lowest-mse"].evidence == "fl not run"
    assert v["bst-lowest-mse-all"].outcome is CONFIRMED  # of the controllers that ran
    slower = {**BASE, "bst": {"mse": 6e-4, "reach_time": 1.2, "sliding_time": None}}
    v = {k: c.outcome for k, c in _claims(_fake(slower)).items()}
    assert v["bst-reaches-reference-faster"] is REFUTED
    assert v["bst-reaches-surface-faster"] is REFUTED  # never on the surface
    assert v["bst-lowest-mse"] is REFUTED
    fell = {**BASE, "bst": {"mse": 1e-4, "fell": 3.2}}
    assert _claims(_fake(fell))["bst-reaches-reference-faster"].outcome is NOT_COMPARABLE


def test_fl_converges_in_about_5_s_on_both_sides_of_the_tolerance():
    edge = pv.FL_CONVERGENCE.value * (1 + pv.ABOUT_TOLERANCE)
    inside = _claims(_fake({**BASE, "fl": {"mse": 1e-3, "reach_time": edge - 0.01}}))["fl-converges-5s"]
    outside = _claims(_fake({**BASE, "fl": {"mse": 1e-3, "reach_time": edge + 0.01}}))["fl-converges-5s"]
    assert inside.outcome is CONFIRMED and outside.outcome is REFUTED
    assert _claims(_fake({**BASE, "fl": {"mse": 1e-3}}))["fl-converges-5s"].outcome is REFUTED  # never
    assert "2 % band (0.0021 rad)" in inside.evidence
    wide = _fake({**BASE, "fl": {"mse": 1e-3, "reach_time": 4.1}}, metrics={"band_fraction": 0.05})
    assert "5 % band (0.0052 rad)" in _claims(wide)["fl-converges-5s"].evidence


def test_steady_chattering_claim_uses_the_steady_window():
    def fake(sign, st):
        m = {}
        for n, (tv, hf) in (("smc-sign", sign), ("smc-st", st)):
            # the whole-run numbers say the opposite: they must not decide
            m[n] = dict(chattering_tv=1.0, chattering_rms_du=1.0, chattering_tv_steady=tv, u_hf_rms_steady=hf)
        return _claims(_fake(m))["st-chattering"]

    factor = verdicts.CHATTER_FACTOR
    assert fake((2e4, 12.0), (5.0, 0.01)).outcome is CONFIRMED
    assert fake((2e4, 12.0), (5.0, 12.0 / factor * 1.01)).outcome is REFUTED  # HF RMS just short of the factor
    assert fake((2e4, 12.0), (2e4 / factor * 1.01, 0.01)).outcome is REFUTED  # TV just short of it
    assert fake((None, None), (5.0, 0.01)).outcome is NOT_COMPARABLE
    assert "20 ms trailing mean" in fake((2e4, 12.0), (5.0, 0.01)).criterion


def test_claims_on_other_premises_are_not_comparable():
    other = _fake(BASE, plant=Plant(pole_mass=0.3), initial={"theta": 0.5})
    assert verdicts.differences(other.study) == [("plant.pole_mass", 0.3, 0.1), ("initial.theta", 0.5, 0.2)]
    premises = "plant differs: pole_mass 0.3 vs 0.1; initial differs: theta 0.5 vs 0.2"
    assert verdicts.premise_text(other.study) == premises
    v = _claims(other)
    assert v["bst-reaches-reference-faster"].outcome is NOT_COMPARABLE  # measured, on another experiment
    assert v["bst-reaches-reference-faster"].evidence.startswith(f"{premises}; measured: time to reach")
    assert v["st-chattering"].outcome is NOT_RUN
    assert verdicts.Lookup(other).agreement(pv.TABLE6["bst"]["mse"], "bst", "mse") == f"not comparable ({premises})"
    assert verdicts.differences(load_study(PAPER)) == [] and verdicts.premise_text(load_study(PAPER)) == ""


def test_the_run_settings_and_the_metric_settings_are_premises():
    """horizon, control_dt, physics_dt, integrator and the metric settings change every run's numbers."""
    for field, value in (
        ("horizon", 5.0),
        ("control_dt", 0.005),
        ("physics_dt", 0.0005),
        ("integrator", "implicitfast"),
        ("metrics", {"steady_window": 2.5}),
    ):
        other = _fake(BASE, **{field: value})
        assert verdicts.premise_text(other.study).startswith(f"{field} differs"), field
        v = _claims(other)
        assert v["bst-reaches-reference-faster"].outcome is NOT_COMPARABLE, field
        assert verdicts.Lookup(other).differs
    assert verdicts.premise_text(_fake(BASE, seed=7).study) == ""  # the seed draws nothing without noise


def test_a_controller_s_own_gains_are_its_premise_only():
    """bst's c1 changed: bst's claims and numbers are not comparable, fl's are; a user's controller and
    its gains change nothing for the paper's controllers."""
    bst_gains = _fake(BASE, gains={"bst": {"c1": 3.0}})
    ctx = verdicts.Lookup(bst_gains)
    assert ctx.premises == "" and ctx.differs
    assert ctx.premises_of("bst") == "gains of bst differ: bst.c1 3 vs 5" and ctx.premises_of("fl", "smc-st") == ""
    v = _claims(bst_gains)
    assert v["bst-reaches-reference-faster"].outcome is NOT_COMPARABLE
    assert v["bst-reaches-reference-faster"].evidence.startswith("gains of bst differ: bst.c1 3 vs 5; measured: ")
    assert v["fl-converges-5s"].outcome is not NOT_COMPARABLE
    assert ctx.agreement(pv.TABLE6["fl"]["mse"], "fl", "mse").startswith("×")
    assert ctx.agreement(pv.TABLE6["bst"]["mse"], "bst", "mse").startswith("not comparable (gains of bst")
    # a gain bst does not read (smc's rho) leaves bst the paper's
    assert verdicts.Lookup(_fake(BASE, gains={"smc": {"rho": 3.0}})).premises_of("bst") == ""
    per = _fake(BASE, gains={"per_controller": {"smc-st": {"super_twisting": {"omega": 4.0}}}})
    assert verdicts.Lookup(per).premises_of("smc-st") == "gains of smc-st differ: super_twisting.omega 4 vs 8"
    assert verdicts.Lookup(per).premises_of("bst") == ""


def test_a_study_with_a_user_controller_keeps_the_built_ins_comparable():
    """A law of one's own beside bst at the paper's settings: bst's claims and numbers are the paper's to
    compare with (they read "not comparable (gains differs: custom none vs {})" before)."""
    study = load_study(
        ROOT / "examples" / "own_controllers.yaml",
        ["horizon=20", "controllers=[fl, smc-st, bst, mylab.laws:pd_ff, mylab.laws:terminal_smc]"],
    )
    res = StudyResults(study, "x.yaml", ())
    for n, m in {**BASE, "mylab.laws:pd_ff": {"mse": 2e-3, "reach_time": 2.0}}.items():
        full = dict.fromkeys(METRIC_KEYS)
        full.update(m)
        res.mujoco[n] = Result(full, None, None)
    ctx = verdicts.Lookup(res)
    assert ctx.premises == "" and not ctx.differs and ctx.premises_of("bst", "mylab.laws:pd_ff") == ""
    v = _claims(res)
    assert v["bst-reaches-reference-faster"].outcome is CONFIRMED and v["bst-lowest-mse"].outcome is CONFIRMED
    assert v["bst-lowest-mse-all"].outcome is CONFIRMED  # bst 3e-4 below the user's law 2e-3
    assert ctx.agreement(pv.TABLE6["bst"]["mse"], "bst", "mse").startswith("×")
    # the same study at its own horizon (10 s) is another experiment for every controller
    short = StudyResults(load_study(ROOT / "examples" / "own_controllers.yaml"), "x.yaml", ())
    assert verdicts.Lookup(short).premises == "horizon differs: 10 vs 20" and verdicts.Lookup(short).differs


@pytest.mark.parametrize("name", list(verdicts.GAINS_READ))
def test_gains_read_is_what_each_law_reads(name):
    """Each gain in GAINS_READ[name] changes the law's force or surface; every other gain changes neither."""
    from stc_mujoco.control import controllers

    # x1, x2, x3, x4, xd, xd', xd'', z, dt: |s| = 0.015, inside every boundary layer (sat's phi, tanh's rho)
    state = (0.102, 0.305, 0.05, 0.2, 0.1, 0.3, -0.2, 0.7, 0.001)

    def outputs(gains):
        c = controllers.of_study(name, Study(gains=gains, controllers=[name]))
        out = c(*state)
        return repr((float(out.u), float(out.z), float(c.surface(*state[:6]))))  # repr: NaN equals NaN

    base = outputs({})
    for block, model in Study().gains:
        if block in ("custom", "per_controller"):
            continue
        for leaf, value in model:
            changed = outputs({block: {leaf: value * 0.7 if leaf != "p" else 0.6}})
            reads = f"{block}.{leaf}" in verdicts.GAINS_READ[name]
            assert (changed != base) == reads, f"{name}: {block}.{leaf}"


def test_lookup_words_for_missing_values():
    ctx = verdicts.Lookup(_fake({**BASE, "bst": {"mse": 1e-4, "fell": 3.2}}))
    assert ctx.cell("mujoco", "bst", "mse") == "fell at 3.2 s"
    assert ctx.cell("mujoco", "smc-st", "error_at_sliding") == "never (|s| >= 1e-4 within the last 0.2 s)"
    assert ctx.cell("mujoco", "fl", "sliding_time") == "n/a (no sliding surface)"
    assert ctx.cell("mujoco", "smc-sign", "mse") == "not run"
    assert verdicts.band_text(0.02) == "2 % band" and verdicts.band_text(0.05) == "5 % band"


def test_mse_readings_and_the_factor_they_come_within():
    readings, best, ratio = verdicts.mse_readings(1e-3, 20001, 1.0)
    assert best == "RMS of e1 in deg" and ratio == pytest.approx(1.8119, rel=1e-4)  # sqrt(1e-3) * 180 / pi
    assert verdicts.within_factor(ratio) and not verdicts.within_factor(2.01) and not verdicts.within_factor(0.49)
    assert verdicts.within_factor(0.5) and verdicts.within_factor(2.0)


# --- beyond the paper -------------------------------------------------------------------------------


# --- chattering (report 6.1): read by the ripple ----------------------------------------------------


def _rank(name, ripple, tv):
    return SimpleNamespace(name=name, ripple=ripple, tv=tv)


def test_st_least_chattering_reads_the_ripple_not_the_total_variation():
    laws = ["smc-sign", "smc-sat", "smc-st"]
    rule = verdicts.chattering.st_least_chattering
    # super-twisting's TV is ~omega/b at any h: by TV it comes after the boundary layer, by ripple it can come first
    first = [_rank("smc-st", 1e-6, 4.5), _rank("smc-sat", 2e-6, 0.86), _rank("smc-sign", 12.0, 2.5e4)]
    v = rule(first, laws, window_ms=20, prediction="p")
    assert v.outcome is CONFIRMED and "by total variation smc-st ranks 2" in v.evidence and v.prediction == "p"
    later = [_rank("smc-sat", 4e-6, 0.86), _rank("smc-st", 0.0098, 4.5), _rank("smc-sign", 12.0, 2.5e4)]
    v = rule(later, laws, window_ms=20)
    assert v.outcome is REFUTED and "rank 2 of 3" in v.evidence and "20 ms trailing mean" in v.criterion
    assert rule(later[1:2], laws, window_ms=20).outcome is NOT_COMPARABLE
    assert rule([_rank("smc-st", None, 4.5), later[0]], laws, window_ms=20).outcome is NOT_COMPARABLE


# --- erratum 6 (report 6.1): the certified region -----------------------------------------------------


def _cert(case, **kw):
    base = dict(
        case=case,
        fell=None,
        c1=0.2,
        c2=0.5,
        product=0.4,
        theta0=0.2,
        theta_dot0=0.1,
        k=0.5,
        level=0.125,
        v0=0.1,
        v_max=0.1,
        v_max_predicted=0.1,
        v_rate0=-0.5,
        steady_state_error=0.0102,
        cascade=0.0100,
    )
    if case == "outside":
        base.update(k=0.05, level=0.00125, v0=0.205, v_max=0.2488, v_max_predicted=0.2485, v_rate0=0.05)
    return SimpleNamespace(**{**base, **kw})


def test_certified_region_on_each_side_of_each_clause():
    rule = verdicts.erratum6.certified_region
    tol, band = verdicts.erratum6.V2_TOLERANCE, verdicts.erratum6.CASCADE_TOLERANCE
    good = [_cert("inside"), _cert("inside", v0=0.12, v_max=0.12), _cert("outside")]
    v = rule(good)
    assert v.outcome is CONFIRMED and "V2 rises to ×1.214" in v.evidence and "certified for any c1 > 0" in v.prediction
    # V2 inside the region: just under and just over the tolerance
    assert rule([_cert("inside", v_max=0.1 * (1 + tol * 0.9)), good[2]]).outcome is CONFIRMED
    v = rule([_cert("inside", v_max=0.1 * (1 + tol * 1.1)), good[2]])
    assert v.outcome is REFUTED and "V2 grows inside" in v.evidence
    # outside: V2 must rise, and as the ideal loop's does
    assert rule([good[0], _cert("outside", v_max=0.205 * (1 + tol * 0.5))]).outcome is REFUTED  # does not rise
    assert rule([good[0], _cert("outside", v_max_predicted=0.2488 / (1 + band * 1.1))]).outcome is REFUTED
    assert rule([good[0], _cert("outside", v_max_predicted=0.2488 / (1 + band * 0.9))]).outcome is CONFIRMED
    # the cascade: within the band of the ideal loop's steady |e1|, and not fallen
    assert rule([_cert("inside", steady_state_error=0.01 * (1 + band * 0.9)), good[2]]).outcome is CONFIRMED
    assert rule([_cert("inside", steady_state_error=0.01 * (1 + band * 1.1)), good[2]]).outcome is REFUTED
    assert rule([_cert("inside", fell=3.0), good[2]]).outcome is REFUTED
    assert rule(good[:2]).outcome is REFUTED  # no start outside the region: the claim's other half is untested
    assert rule(()).outcome is NOT_RUN


# --- equal effort (report 6.5) --------------------------------------------------------------------------


def test_front_position_from_the_benefit_interval():
    m = verdicts.effort.FRONT_MARGIN
    pos = verdicts.effort.position
    assert pos(m + 0.01, 0.2) == "beyond" and pos(m - 0.01, 0.2) == "on"
    assert pos(-0.2, -m - 0.01) == "behind" and pos(-0.2, -m + 0.01) == "on"
    assert pos(None, None) == "outside"


def test_beyond_front_needs_most_pairs_beyond():
    rule = verdicts.effort.beyond_front
    most = {
        ("peak |u|", "MSE"): (0.2, 0.1, 0.3),
        ("RMS force", "MSE"): (0.15, 0.08, 0.2),
        ("peak |u|", "x"): (0.0, -0.1, 0.1),
    }
    v = rule(most, starts=5)
    assert (
        v.outcome is CONFIRMED and v.evidence.startswith("2 beyond, 1 on, 0 behind of 3") and "5 initial" in v.criterion
    )
    half = {**most, ("RMS force", "MSE"): (0.03, 0.01, 0.07)}  # a few percent, not resolved beyond the margin
    assert rule(half, starts=5).outcome is REFUTED
    assert rule({("peak |u|", "MSE"): None}, starts=5).outcome is NOT_COMPARABLE


def test_bst_against_a_baseline_s_front_is_the_same_rule_either_way():
    """bst-beyond-lqr / bst-beyond-linear: bst's benefit over the baseline's front, decided by the rule of
    c2's benefit, on both sides of the margin, from made-up benefits."""
    rule = verdicts.effort.beyond_front
    ahead = {("MSE", "peak |u|"): (0.6, 0.4, 0.7), ("MSE", "RMS force"): (0.1, 0.06, 0.2)}
    v = rule(ahead, starts=5, against="lqr")
    assert v.key == "bst-beyond-lqr" and v.outcome is CONFIRMED and "1 - bst/lqr" in v.criterion
    assert "lqr" in v.claim and v.claim == verdicts.effort.CLAIMS["bst-beyond-lqr"]
    just = {**ahead, ("MSE", "RMS force"): (0.06, 0.04, 0.08)}  # 1 beyond, 1 on (4 % < the 5 % margin): not most
    assert rule(just, starts=5, against="lqr").outcome is REFUTED
    behind = {k: (-a, -c, -b) for k, (a, b, c) in ahead.items()}  # the baseline's front beyond bst's
    w = rule(behind, starts=5, against="linear")
    assert w.key == "bst-beyond-linear" and w.outcome is REFUTED and w.evidence.startswith("0 beyond, 0 on, 2 behind")
    assert rule({("reach time", "peak |u|"): None}, starts=5, against="lqr").outcome is NOT_COMPARABLE  # never there


def test_less_surge_is_a_consistency_check_where_the_start_fixes_it():
    rule = verdicts.effort.less_surge
    fixed = rule(7.04, 3.56, u0_st=-3.56, kick=(-3.48, -3.48))  # smc-st peaks at t = 0, the kick of its sign
    assert fixed.outcome is REFUTED and fixed.is_consistency_check and "-3.48 N" in fixed.consistency
    free = rule(3.0, 3.56, u0_st=2.0, kick=(-1.0, -1.0))  # smc-st peaks later: the start does not fix it
    assert free.outcome is CONFIRMED and not free.is_consistency_check
    against = rule(5.0, 3.56, u0_st=-3.56, kick=(1.44, 1.44))  # the kick opposes u(0): not fixed either
    assert against.outcome is REFUTED and not against.is_consistency_check
    assert rule(3.56, 3.56).outcome is REFUTED  # equal is not less
    assert rule(None, 3.5).outcome is NOT_COMPARABLE


def test_less_surge_after_reaching_both_ways():
    rule = verdicts.effort.less_surge_after_reaching
    m = verdicts.effort.FRONT_MARGIN
    pairs = {(0.2, 0.1): (1.28, 0.72), (-0.2, 0.5): (0.92, 0.67), (0.1, -0.5): (0.94, 0.94 * (1 - m) * 1.001)}
    v = rule(pairs)
    assert v.outcome is CONFIRMED and v.evidence.startswith("lower from 2 of 3 starts")
    pairs[(-0.2, 0.5)] = (0.92, 0.95)
    assert rule(pairs).outcome is REFUTED  # lower at 1 start of 3
    assert rule({(0.2, 0.1): (None, 0.7)}).outcome is NOT_COMPARABLE


def _mm(plant, c2, bound, tracks):
    return SimpleNamespace(plant=plant, c2=c2, bound=bound, tracks=tracks)


def test_linear_term_both_ways():
    rule = verdicts.effort.linear_term
    rows = [_mm("a", 0, 7.6, False), _mm("a", 2.5, 7.6, True), _mm("a", 10, 7.6, True)]
    rows += [_mm("b", 0, 15.0, False), _mm("b", 2.5, 15.0, False), _mm("b", 10, 15.0, True)]
    v = rule(rows, prediction="p")
    assert v.outcome is CONFIRMED and "1 of 1 runs with c2 >= the bound track" in v.evidence and v.prediction == "p"
    assert "×0.33-×0.67 of the bound" in v.evidence  # a: 2.5 / 7.6, b: 10 / 15
    above = rows[:5] + [_mm("b", 25, 15.0, False), _mm("b", 10, 15.0, True)]  # fails above its bound
    assert rule(above).outcome is REFUTED
    fewer = [_mm("a", 0, 7.6, True), _mm("a", 2.5, 7.6, False), _mm("a", 10, 7.6, True)]  # fewer at a larger c2
    v = rule(fewer)
    assert v.outcome is REFUTED and "fewer plants at c2 = 2.5" in v.evidence
    assert rule(()).outcome is NOT_RUN


# --- the cart (report 6.6) ------------------------------------------------------------------------------


def test_fits_rail_is_a_consistency_check_unless_the_law_regulates_the_cart():
    rule = verdicts.rail.fits_rail
    v = rule({"a": None, "b": None}, 1.0)
    assert v.outcome is CONFIRMED and v.claim == "the paper's runs fit on a rail of +-1 m" and v.is_consistency_check
    assert rule({"a": None}, 0.5).claim == "the paper's runs fit on a rail of +-0.5 m"  # reads the rail
    v = rule({"a": 1.2, "b": None}, 1.0)
    assert v.outcome is REFUTED and "1 of 2" in v.evidence
    assert rule({}, 1.0).outcome is NOT_COMPARABLE
    early = rule({"a": None, "b": None}, 1.0, falls={"a": 0.3, "b": 0.4})
    assert early.outcome is NOT_COMPARABLE  # both poles fell before any stop
    assert rule({"a": None, "b": None}, 1.0, falls={"a": 0.3}).outcome is CONFIRMED
    test = rule({"lqr": None}, 1.0, regulated=True)
    assert test.outcome is CONFIRMED and not test.is_consistency_check and test.key == "fits-rail-regulated"
    v = rule({"lqr": 2.5}, 1.0, regulated=True)
    assert v.outcome is REFUTED and v.evidence == "1 of 1 carts reach the stop, at 2.5 s"
    assert verdicts.rail.REGULATES_CART == ("lqr",)


# --- the paper's claims: the rules not yet on both sides ---------------------------------------------------


def test_st_tracks_best_both_ways():
    laws = {n: {"mse": 1e-3, "steady_state_error": 1e-5} for n in ("smc-sign", "smc-sat", "smc-st")}
    laws["smc-st"] = {"mse": 5e-4, "steady_state_error": 2e-5}
    v = _claims(_fake(laws))["st-tracks-best"]
    assert v.outcome is CONFIRMED and "by steady-state error smc-st ranks 3 of 3" in v.evidence
    laws["smc-sat"] = {"mse": 4e-4, "steady_state_error": 1e-6}
    assert _claims(_fake(laws))["st-tracks-best"].outcome is REFUTED
    laws["smc-st"] = {"mse": 1e-4, "fell": 2.0}
    assert _claims(_fake(laws))["st-tracks-best"].outcome is NOT_COMPARABLE


def test_bst_lowest_mse_of_every_controller_both_ways():
    v = _claims(_fake({**BASE, "bst-sign": {"mse": 2e-4}}))["bst-lowest-mse-all"]
    assert v.outcome is REFUTED and "lowest: bst-sign" in v.evidence
    assert _claims(_fake({**BASE, "bst-sign": {"mse": 4e-4}}))["bst-lowest-mse-all"].outcome is CONFIRMED


def test_reaching_the_surface_faster_names_the_first_crossing_it_does_not_test():
    res = _fake(BASE)
    t = np.arange(0, 1.0, 0.01)
    for n, t1 in (("bst", 0.24), ("smc-st", 0.36)):
        trace = {"t": t, "s": np.where(t < t1, 1.0, -1e-5)}
        res.mujoco[n] = Result(res.mujoco[n].metrics, _Trace(trace), None)
    v = _claims(res)["bst-reaches-surface-faster"]
    assert v.outcome is CONFIRMED and "first changes sign at 0.24 s (bst) and 0.36 s (smc-st)" in v.evidence
    assert "first changes sign" not in _claims(_fake(BASE))["bst-reaches-surface-faster"].evidence  # no trace


class _Trace(dict):
    def __len__(self):
        return len(self["t"])


def _orbits(drift, closures, turning):
    return SimpleNamespace(
        t=np.array([0.0, 20.0]), energy_drift=drift, closure=closures, turning=turning, conservative=False
    )


def test_the_limit_cycle_reading_on_each_side():
    closed = _orbits([1e-12, 1e-12], [1e-12, 1e-12], [[1.0, 1.0], [2.0, 2.0]])
    assert orbits.orbit_verdict(closed)[0].startswith("closed orbits")
    drifting = _orbits([1e-2, 1e-12], [1e-12, 1e-12], [[1.0, 1.0], [2.0, 2.0]])
    assert orbits.orbit_verdict(drifting)[0].startswith("orbits are not closed")
    open_ = _orbits([1e-12, 1e-12], [1e-2, 1e-12], [[1.0, 1.01], [2.0, 2.0]])
    assert orbits.orbit_verdict(open_)[0].startswith("orbits are not closed")
    same = _orbits([1e-12, 1e-12], [1e-12, 1e-12], [[1.0, 1.0], [1.0 + orbits.ORBIT_DISTINCT / 2] * 2])
    assert orbits.orbit_verdict(same)[0].endswith("limit-cycle-like")
    short = _orbits([1e-12], [None], [[1.0]])
    assert orbits.orbit_verdict(short)[0].startswith("not decided")


def test_a_printed_number_agrees_by_its_relation():
    res = _fake({**BASE, "smc-sat": {"mse": 1e-3, "sliding_time": 12.0}})
    lk = verdicts.Lookup(res)
    below = pv.PaperValue("< 2", 2.0, "<")
    assert lk.agreement(below, "smc-st", "reach_time") == "yes" and lk.agreement(below, "fl", "reach_time") == "no"
    above = pv.PaperValue("> 10", 10.0, ">")
    assert (
        lk.agreement(above, "smc-sat", "sliding_time") == "yes" and lk.agreement(above, "bst", "sliding_time") == "no"
    )
    about = pv.PaperValue("~1", 1.0, "~")
    edge = 1.0 + pv.ABOUT_TOLERANCE
    res.mujoco["fl"].metrics["reach_time"] = edge - 0.01
    assert lk.agreement(about, "fl", "reach_time").startswith("yes")
    res.mujoco["fl"].metrics["reach_time"] = edge + 0.01
    assert lk.agreement(about, "fl", "reach_time").startswith("no")
