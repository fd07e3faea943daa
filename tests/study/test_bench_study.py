"""The bench analysis (`study.analyses.bench`): when it runs, what it runs, what it finds on the real
bench plant (short runs), its figure and its report section."""

from __future__ import annotations

from dataclasses import replace

import pytest
from helpers import PAPER, ROOT

from stc_mujoco.analysis.verdicts import Outcome
from stc_mujoco.analysis.verdicts import bench as rules
from stc_mujoco.control import controllers
from stc_mujoco.report import bench as report_bench
from stc_mujoco.report.common import Context
from stc_mujoco.report.model import Table, numbers, walk
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import runs_of, simulate
from stc_mujoco.study import analyses, plan
from stc_mujoco.study.analyses import bench
from stc_mujoco.study.results import StudyResults

BENCH = ROOT / "studies" / "bench.yaml"
SHORT = ["horizon=2", "controllers=[smc-sat, bst, lqr]"]


def test_it_runs_where_the_study_gives_an_outer_loop_and_leaves_no_trace_elsewhere():
    paper, st = load_study(PAPER), load_study(BENCH)
    assert not bench.enabled(paper) and bench.enabled(st)
    assert bench.enabled(load_study(PAPER, ["gains.per_controller={bst: {outer: {kp: 0.1}}}"]))
    assert not bench.enabled(load_study(PAPER, ["gains.outer.kp=0.1", "controllers=[lqr]"]))  # lqr reads none
    s = analyses.setup(paper)
    assert not s.runs("bench") and not analyses.asked(analyses.REGISTRY["bench"], s)
    figs = [p.filename for p in plan.plan_figures(paper, plan.sweep_setup(paper), s)]
    assert "beyond_bench.png" not in figs and "beyond_cart_rail.png" in figs  # no row at all, not "skipped"
    sb = analyses.setup(st)
    assert sb.runs("bench") and sb.laws("bench") == tuple(st.controllers)
    assert [p.drawn for p in plan.plan_figures(st, plan.sweep_setup(st), sb) if p.filename == "beyond_bench.png"] == [
        True
    ]


def test_without_the_outer_loop_is_the_same_study_with_none():
    st = load_study(BENCH, ["gains.per_controller={bst: {outer: {kp: 0.3}, bst: {c2: 1.0}}}"])
    off = bench.without_outer(st)
    assert not bench.enabled(off) and off.gains.of("bst").bst.c2 == 1.0
    assert off.plant == st.plant and off.perturbation == st.perturbation and off.initial == st.initial
    (batch,) = bench.plan(st).batches
    assert batch.args[0] == off and batch.key == ("beyond", "bench")


@pytest.fixture(scope="module")
def short_results():
    """The bench study at 2 s for smc-sat, bst and lqr: the study's runs (with the loop) and the analysis' batch."""
    st = load_study(BENCH, SHORT)
    res = StudyResults(st, str(BENCH), tuple(SHORT))
    res.beyond_setup = analyses.setup(st)
    names = list(st.controllers)
    ran = simulate(st, controllers.Bank(tuple(controllers.of_study(n, st) for n in names)), runs_of(st) * len(names))
    res.mujoco = dict(zip(names, ran))
    (batch,) = res.beyond_setup.plan("bench").batches
    res.beyond = {"bench": batch.fn(*batch.args)}
    return res


def test_on_the_bench_the_outer_loop_keeps_smc_sat_on_the_rail_and_not_bst(short_results):
    f = bench.summarize(short_results)
    assert f.rail == 0.4 and f.force_limit == 10.0 and (f.kp, f.kd) == (0.1, 0.15)
    assert f.omega_n == pytest.approx((9.8 * 0.1) ** 0.5) and f.zeta == pytest.approx(9.8 * 0.15 / (2 * f.omega_n))
    assert f.paper_laws == ("smc-sat", "bst")
    sat, sat_on = f.run("smc-sat", False), f.run("smc-sat", True)
    assert sat.status == rules.LEAVES_RAIL and sat.rail_hit < 1.0 and sat.travel >= 0.4
    assert sat_on.status == rules.SURVIVES and sat_on.travel < 0.4 and sat_on.steady_error is not None
    assert f.run("bst", True).status == rules.LEAVES_RAIL
    a, b = f.run("lqr", False), f.run("lqr", True)
    assert replace(a, outer=True, trace=None) == replace(b, trace=None)  # lqr reads no outer loop
    assert [v.outcome for v in f.verdicts] == [Outcome.REFUTED, Outcome.REFUTED]
    (rec,) = f.records()
    assert rec.name == "beyond_bench.csv" and len(rec.rows) == 6 and rec.rows[1][:3] == ("smc-sat", "with", "survives")


def test_its_figure_and_section_read_the_findings(short_results, tmp_path):
    data = bench.FIGURE.data(short_results)
    assert set(data["without"]) == {"smc-sat", "bst", "lqr"} and data["fell"][True]["smc-sat"] is None
    bench.FIGURE.draw(tmp_path / "bench.png", **data)
    assert (tmp_path / "bench.png").stat().st_size > 10_000
    f = bench.summarize(short_results)
    ctx = Context(short_results, None, {"bench": f}, None, None)
    sec = report_bench.section(ctx)
    values = [n.value for n in numbers(sec)]
    assert 0.4 in values and 10.0 in values and f.run("smc-sat", True).travel in values
    (table,) = [b for b in walk(sec) if isinstance(b, Table) and ("outer loop",) in b.header]
    assert len(table.rows) == 6


def test_the_tuned_gains_commented_in_the_bench_file_are_a_valid_study(tmp_path):
    """bench.yaml carries `make tune`'s gains commented out; uncommented, they are a study (they cannot rot)."""
    lines = BENCH.read_text().splitlines()
    out = [
        ln.replace("  # per_controller:", "  per_controller:", 1).replace("  #   ", "    ", 1)
        if ln.startswith(("  # per_controller:", "  #   "))
        else ln
        for ln in lines
    ]
    (tmp_path / "tuned.yaml").write_text("\n".join(out) + "\n")
    st = load_study(tmp_path / "tuned.yaml")
    assert set(st.gains.per_controller) == {"smc-sat", "smc-tanh-rho", "smc-st", "bst", "fl"}
    assert st.gains.of("bst").bst.c2 == 2.723 and st.gains.of("smc-sign").smc == load_study(BENCH).gains.smc
