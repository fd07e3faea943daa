"""The analyses beyond the paper (`study.analyses`): the registry, what each plans for a study, the
predictions they set beside the measurements, and the study at a tiny horizon writing their files."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from helpers import PAPER

from stc_mujoco.analysis import certified, describing, fronts, relay
from stc_mujoco.analysis.findings import Findings, unit_of
from stc_mujoco.config import Study
from stc_mujoco.control.laws import reference
from stc_mujoco.physics import analytic
from stc_mujoco.resolve import load_study
from stc_mujoco.study import analyses, plan
from stc_mujoco.study.analyses import (
    chattering,
    common,
    disturbance,
    effort,
    effort_mismatch,
    erratum6,
    lag,
    lag_theory,
    rail,
    sampling,
    worst_runs,
)
from stc_mujoco.study.analyses.common import Plan


def test_the_registry_holds_every_analysis_in_report_order():
    assert list(analyses.REGISTRY) == [
        "chattering",
        "erratum6",
        "lag",
        "sampling",
        "disturbance",
        "effort",
        "rail",
        "roa",
        "bench",
    ]
    for name, a in analyses.REGISTRY.items():
        assert a.figure is not None and a.figure.filename.startswith("beyond_"), name
        assert a.figure in plan.FIGURES, name
        assert a.who, name
    with pytest.raises(ValueError, match="registered twice"):
        analyses.analysis("lag", plan=lag.plan, who="x")(lambda res: None)


def test_findings_fields_carry_their_units():
    assert unit_of(lag.LagFindings, "taus") == "s" and unit_of(lag.LagFindings, "omega") == "rad/s^3"
    assert unit_of(disturbance.DisturbanceFindings, "relay_bound") == "N"
    assert unit_of(rail.RailRecord, "speed") == "m/s" and unit_of(rail.RailFindings, "rail") == "m"
    assert unit_of(lag.LagFindings, "laws") == ""
    with pytest.raises(KeyError):
        unit_of(lag.LagFindings, "nothing")
    assert issubclass(lag.LagFindings, Findings)


def test_setup_runs_what_the_study_has_and_caps_horizons():
    s = analyses.setup(load_study(PAPER))
    for name, a in analyses.REGISTRY.items():
        assert s.runs(name) != a.optional, name  # an optional one (the bench) runs only where the study asks
    assert [b.cost for b in s.batches] == sorted((b.cost for b in s.batches), reverse=True)
    assert {b.key[1] for b in s.batches} == {"erratum6", "lag", "sampling", "disturbance", "effort", "rail", "roa"}
    assert common.input_gain(load_study(PAPER)) == pytest.approx(1 / ((4 / 3) * 1.1 * 0.5 - 0.05))
    short = analyses.setup(load_study(PAPER, ["horizon=0.3"]))
    assert all(h <= 0.3 for _, h in short.plan("lag").horizons)
    assert all(h == pytest.approx(0.296) for _, h in short.plan("sampling").horizons)  # whole 8 ms periods, each case
    two = load_study(PAPER, ["controllers=[fl, bst]"])
    few = analyses.setup(two)
    assert few.laws("lag") == ("bst",) and "smc-st" in few.plan("lag").missing
    assert not few.runs("effort")  # needs smc-st and bst
    assert few.laws("rail") == ("fl", "bst", "lqr")  # the law that regulates the cart runs as the rail's test
    assert few.runs("chattering")  # reads the study's own runs: always
    figs = {p.filename: p for p in plan.plan_figures(two, plan.sweep_setup(two), few)}
    assert not figs["beyond_equal_effort.png"].drawn and figs["beyond_lag_chattering.png"].drawn
    assert figs["beyond_equal_effort.png"].note == "skipped: smc-st and bst not in the study, or no horizon"
    only = few.only("lag")
    assert only.keys("lag") == few.keys("lag") and not only.keys("rail")


def test_merge_adds_a_batch_to_its_analysis():
    beyond, parts = {}, {}  # no plan order given: the batches in the order they came
    common.merge(beyond, ("beyond", "lag", 1e-4, 0), (1, 2), parts=parts, order=())
    common.merge(beyond, ("beyond", "lag", 1e-3, 0), (3,), parts=parts, order=())
    common.merge(beyond, ("beyond", "rail"), ("r",), parts=parts, order=())
    assert beyond == {"lag": (1, 2, 3), "rail": ("r",)}
    assert Plan().runs is False and Plan(always=True).runs is True


def test_feedforward_holds_theta_on_the_reference():
    st = Study()
    t = np.linspace(0, 3, 31)
    u = common.feedforward_force(st, t)
    xd, xd_dot, xd_ddot = reference(st.reference.amplitude, st.reference.frequency, t)
    acc = analytic.f(analytic.TABLE1, xd, xd_dot) + analytic.b(analytic.TABLE1, xd) * u
    assert np.allclose(acc, xd_ddot, atol=1e-12)


def test_lag_prediction_is_the_balance_at_the_studys_gains():
    st = load_study(PAPER)
    a = lag.prediction(st, "smc-st", 0.01, 1e-4)
    loop = describing.Loop(a=lag.upright_slope(st), b=common.input_gain(st), lam=st.gains.smc.lam, tau=0.01, h=1e-4)
    (want,) = describing.super_twisting_balance(loop, 2.0, 8.0)
    assert (a.amplitude, a.frequency, a.force_amplitude) == (want.amplitude, want.frequency, want.force_amplitude)
    assert lag.prediction(load_study(PAPER, ["gains.super_twisting.omega=16"]), "smc-st", 0.01, 1e-4).amplitude > (
        3 * a.amplitude
    )  # about omega^2
    assert lag.prediction(st, "bst", 0.01, 1e-4).amplitude < a.amplitude  # c2 damps it
    assert lag.prediction(st, "smc-sat", 0.01, 1e-4) is None
    old = lag.prediction(st, "smc-st", 0.01, 1e-4, earlier=True)  # no lagged cancellation, no hold: 1/(p (tau p + 1))
    (want,) = describing.super_twisting_balance(
        describing.Loop(a=loop.a, b=loop.b, lam=loop.lam, tau=0.01, cancel_lagged=False), 2.0, 8.0
    )
    assert old.amplitude == want.amplitude and old.amplitude < 0.9 * a.amplitude


def test_lag_sign_predictions_are_the_relay_modules_at_the_studys_gains():
    st = load_study(PAPER)
    a, b, k = lag.upright_slope(st), common.input_gain(st), st.gains.smc.k
    cyc = lag_theory.relay_prediction(st, 0.02, 1e-4, 1e-3)  # the delay lengthened by the hold's h/2
    loop = describing.Loop(a=a, b=b, lam=st.gains.smc.lam, tau=0.02, delay=1e-3 + 0.5e-4)
    (want,) = describing.relay_cycle(loop, k, harmonics=lag_theory.RELAY_HARMONICS)
    assert (cyc.frequency, cyc.force_first) == (want.frequency, want.force_first)
    band, (lo, hi) = lag.swing_band(st, 0.02, 1e-3)
    assert band == relay.sign_swing(k=k, b=b, h=1e-3, tau=0.02)
    swings = [
        o.force_swing for o in relay.orbits(relay.sampled_loop(a=a, b=b, lam=st.gains.smc.lam, tau=0.02, h=1e-3, k=k))
    ]
    assert (lo, hi) == (min(swings), max(swings)) and lo < band.force_typical < hi


def test_sampling_constant_perturbation_and_the_reduced_loop_per_start():
    assert sampling.constant([1e-3, 2e-3, 4e-3], [19.3e-6, 4 * 19.3e-6, 16 * 19.3e-6], 2) == pytest.approx(19.3)
    assert sampling.constant([1e-3, 2e-3], [None, 0.0], 2) is None
    st = load_study(PAPER)
    a = sampling.perturbation_amplitude(st)  # C = b a 2 pi f at the simulated plant
    assert a * common.input_gain(st) * 2 * math.pi * sampling.PERTURBATION_HZ == pytest.approx(sampling.PERTURBATION_C)
    maps = sampling.map_constants(st)  # two coexisting steady orbits, picked by the start
    assert round(maps[sampling.REFERENCE], 1) == 19.3 and round(maps[sampling.PAPER], 1) == 39.2


def test_disturbance_bounds_scale_with_the_loop_gain_and_the_grid_straddles_them():
    st = load_study(PAPER)
    b = worst_runs.loop_bounds(st)
    assert (b.necessary, b.moreno_osorio) == (pytest.approx(8.0), pytest.approx(2.0))
    assert b.exact == pytest.approx(5.8344, abs=1e-4)
    cs = worst_runs.grid(b)
    assert b.levant in cs and b.moreno_osorio in cs
    assert any(b.moreno_osorio < c < b.exact for c in cs) and any(b.exact < c < b.necessary for c in cs)
    assert max(cs) > b.necessary
    heavy = load_study(PAPER, ["plant.pole_mass=0.3"])  # b(0) of the plant drops: the loop gain with it
    assert worst_runs.loop_bounds(heavy).necessary == pytest.approx(8.0 * common.loop_gain(heavy))
    assert common.loop_gain(heavy) < 1


def test_the_worst_case_plans_from_off_the_sliding_set():
    st = load_study(PAPER)
    labels = [lab for lab, _ in worst_runs.starts(st)]
    assert labels[0] == "x(0) = (0.2, 0.1)" and "reference" in labels and len(labels) == 3
    h, batches = worst_runs.batches(st, ("smc-st", "bst", "smc-sat"))
    assert h == worst_runs.HORIZON
    keys = [b.key[-1] for b in batches]
    assert keys == ["smc-st", "bst", "bst-half"]
    assert worst_runs.batches(load_study(PAPER, ["horizon=0.001"]), ("smc-st",))[1] != ()  # capped, not dropped


# --- the study at a tiny horizon --------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny(short_study):
    """The paper's study at a short horizon (conftest's, run once for every module that reads it)."""
    return short_study.out


def test_tiny_study_writes_every_figure_and_csv_of_the_analyses(tiny):
    for a in analyses.REGISTRY.values():
        if a.optional:  # the bench: the paper's study does not ask for it, and it leaves no file
            assert not (tiny / a.figure.filename).exists(), a.name
            continue
        head = (tiny / a.figure.filename).read_bytes()[:24]
        assert head[:8] == b"\x89PNG\r\n\x1a\n", a.name
        assert int.from_bytes(head[16:20], "big") >= 800, a.name
    for name in ("lag", "sampling", "disturbance", "effort", "rail", "erratum6", "roa", "roa_summary"):
        with open(tiny / f"beyond_{name}.csv", newline="") as fh:
            assert list(csv.DictReader(fh)), name


def test_tiny_study_numbers_sit_beside_the_predictions(tiny):
    rows = {
        (r["controller"], r["actuator_tau_s"], r["control_dt_s"]): r
        for r in csv.DictReader(open(tiny / "beyond_lag.csv"))
        if float(r["delay_s"]) == 0
    }
    st = [r for (n, _, _), r in rows.items() if n == "smc-st"]
    assert st and all(r["predicted_s_amp"] for r in st)
    for r in st:
        pred = lag.prediction(load_study(PAPER), "smc-st", float(r["actuator_tau_s"]), float(r["control_dt_s"]))
        assert float(r["h_over_tau"]) == pytest.approx(float(r["control_dt_s"]) / float(r["actuator_tau_s"]))
        assert float(r["predicted_s_amp"]) == pytest.approx(pred.amplitude, rel=1e-12)
    sat = [r for (n, _, _), r in rows.items() if n == "smc-sat"]
    assert sat and all(r["predicted_s_amp"] == "" for r in sat)
    cases = {r["case"] for r in csv.DictReader(open(tiny / "beyond_sampling.csv"))}
    assert cases == {sampling.REFERENCE, sampling.PAPER, sampling.PERTURBED}
    rail_rows = list(csv.DictReader(open(tiny / "beyond_rail.csv")))
    assert {r["controller"] for r in rail_rows} == set(load_study(PAPER).controllers) | {"lqr"}
    assert all(math.isfinite(float(r["travel"])) for r in rail_rows)
    assert not [r["controller"] for r in rail_rows if r["free_travel"]]  # lqr is the study's: its own run has no rail


# --- the analyses of issue 23: effort, chattering, erratum 6 ------------------------------------


def _run(controller, alpha, c2, start, *, u_max, rms, reach, slide, mse, fell=None):
    return effort.EffortRun(
        controller, alpha, 8.0, c2, *start, fell, u_max=u_max, rms=rms, reach_time=reach, sliding_time=slide, mse=mse
    )


def test_the_fronts_and_c2s_benefit_on_hand_made_runs():
    starts = ((0.2, 0.1), (0.3, 0.5))
    rows = []
    for a, u in ((1.0, 2.0), (2.0, 4.0)):  # smc-st: more gain, more effort, faster
        for s in starts:
            rows.append(_run("smc-st", a, None, s, u_max=u, rms=u / 2, reach=2.0 / a, slide=2.0 / a, mse=1e-3 / a))
            # bst: the same effort, 10 % faster everywhere: a benefit of +10 % at every effort
            rows.append(_run("bst", a, 5.0, s, u_max=u, rms=u / 2, reach=1.8 / a, slide=1.8 / a, mse=0.9e-3 / a))
    table = fronts.Table.of(rows, starts)
    fr = table.fronts(*table.summary(np.arange(2)))
    assert fr[("peak", "reach_time")]["smc-st"] == [(2.0, 2.0), (4.0, 1.0)]
    ben = fronts.benefits(table)
    for k, (b, lo, hi) in ben.items():
        assert b == pytest.approx(0.1) and lo == pytest.approx(0.1) and hi == pytest.approx(0.1), k
    # a run that falls makes its gain point infinitely costly: off every front
    rows[-1] = _run("bst", 2.0, 5.0, starts[1], u_max=4.0, rms=2.0, reach=None, slide=None, mse=None, fell=1.0)
    table = fronts.Table.of(rows, starts)
    effort_, median = table.summary(np.arange(2))
    assert np.isinf(effort_["peak"]).sum() == 1 and fronts.benefit([], [(1.0, 1.0)]) is None
    pts = fronts.points(table)
    slow = next(p for p in pts if p.controller == "smc-st" and p.alpha == 1.0)
    assert slow.own["reach_time"] == 2.0 and slow.low["mse"] == slow.high["mse"] == 1e-3


def test_the_effort_grid_holds_the_studys_gains_and_the_runs_reduce_to_numbers():
    st = load_study(PAPER, ["gains.super_twisting.alpha=2.5", "gains.bst.c2=3"])
    g = effort.grid_for(st)
    assert 2.5 in g.alphas and 3.0 in g.c2s and 0.0 not in g.c2s
    assert effort.starts_of(st, g)[0] == (st.initial.theta, st.initial.theta_dot)
    t = np.arange(0, 1.0, 1e-3)
    u = common.feedforward_force(st, t) + np.where(t < 0.2, 3.0, 0.5 * (t > 0.5))
    out = effort.reduce(st, {"t": t, "u": u, "s": np.where(t < 0.3, 1.0, -1e-4)})
    assert out["crossing"] == pytest.approx(0.3) and out["surge"] == pytest.approx(0.5)  # after the kick of 3 N
    du = u - common.feedforward_force(st, t)
    assert out["u0"] == pytest.approx(u[0]) and out["rms"] == pytest.approx(np.sqrt(np.mean(du * du)))
    heavy = load_study(PAPER, ["plant.pole_mass=1.6", "plant.pole_half_length=0.125"])
    b = analytic.b(analytic.Params.of(heavy.plant), 0.0)
    assert effort_mismatch.gravity_mismatch(heavy, heavy.plant) == pytest.approx(9.8 * b * (1.6 - 0.1), rel=1e-6)
    assert effort_mismatch.gravity_mismatch(st, st.plant) == pytest.approx(0.0, abs=1e-6)  # the model's own plant


def test_the_ripple_reads_what_the_law_adds_to_the_feedforward():
    st = load_study(PAPER, ["horizon=1.0", "metrics.steady_window=0.5"])
    t = np.arange(st.ticks + 1) * st.control_dt
    ff = common.feedforward_force(st, t)
    zig = 0.01 * (-1.0) ** np.arange(len(t))  # a ripple of 0.01 N at the control rate
    assert chattering.ripple(st, {"u": ff}) == pytest.approx(0.0, abs=1e-12)
    assert chattering.ripple(st, {"u": ff + zig}) == pytest.approx(0.01, rel=1e-9)  # W = 20: the mean of a zigzag is 0
    # the feedforward alone leaves its slope above the trailing mean: what u_hf_rms_steady adds to every law
    assert 0 < chattering.feedforward_hf(st, st.control_dt, st.steady_window, st.horizon) < 0.02
    z = np.cumsum(
        np.r_[0.0, 8.0 * st.control_dt * (-1.0) ** np.arange(len(t) - 1)]
    )  # z' = omega sign(s), s alternating
    b0 = analytic.b(analytic.Params.of(st.controller_model), 0.0)
    assert chattering.z_tv(st, {"z": z}) == pytest.approx(8.0 / b0)  # omega / b(0), whatever h is
    assert list(chattering.hf_residual([1.0, 2.0, 3.0, 4.0], 2)) == [0.5, 0.5, 0.5]


def test_the_certificates_starts_are_the_e1_and_s_they_name():
    st = load_study(PAPER)
    c1 = erratum6.GAINS[0]
    for e1, s in erratum6.STARTS + (erratum6.OUTSIDE,):
        ini = erratum6.start(st, e1, s, c1)
        xd, xd_dot = 0.0, st.reference.amplitude * st.reference.frequency
        got_e1, got_e1_dot = xd - ini.theta, xd_dot - ini.theta_dot
        assert got_e1 == pytest.approx(e1) and c1 * got_e1 + got_e1_dot == pytest.approx(s)
    level = certified.certified_level
    inside = [0.5 * (e * e + s * s) for e, s in erratum6.STARTS]
    assert max(inside) < level(erratum6.CERTIFIED_K)  # inside the certified region
    e, s = erratum6.OUTSIDE
    assert 0.5 * (e * e + s * s) > level(erratum6.OUTSIDE_K)
    assert certified.v2_dot(e, s, c1=c1, c2=erratum6.GAINS[1], k=erratum6.OUTSIDE_K) > 0
    laws = [c[:2] for c in erratum6.cases(st, erratum6.LAWS)]
    assert laws.count(("bst-sign", "inside")) == 1 + len(erratum6.STARTS) and ("bst-sign", "outside") in laws


def test_the_cart_swing_of_tracking_the_reference_from_the_rigid_body():
    """`rail.cart_swing` (|gamma| a from the linear model) against the full rigid body: theta = x_d exactly, the force
    that makes it so, the cart acceleration that goes with it; the first harmonic of x'' over w^2 is the cart's
    drift-free swing (the rest of x is a drift)."""
    st = load_study(PAPER)
    p = rail.controllers.of_study("lqr", st).model
    a, w = st.reference.amplitude, st.reference.frequency
    t = np.linspace(0.0, 2 * math.pi / w, 4096, endpoint=False)
    th, th_dot, th_ddot = a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)
    u = (th_ddot - analytic.f(p, th, th_dot)) / analytic.b(p, th)
    th_acc, x_acc = analytic.accelerations(p, th, th_dot, np.zeros_like(t), u)
    assert np.allclose(th_acc, th_ddot, atol=1e-9)  # the force does track x_d
    first = 2 * abs(np.fft.rfft(x_acc)[1]) / len(t)
    swing = rail.cart_swing(st)
    assert first / (w * w) == pytest.approx(swing, rel=0.01)
