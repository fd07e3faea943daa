"""The region-of-attraction analysis (`study.analyses.roa`): its grids, the plant it runs on, real runs from a
tiny grid on both engines, its findings, CSVs and report section."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from helpers import PAPER

from stc_mujoco.analysis import attraction
from stc_mujoco.config import load_study
from stc_mujoco.physics.analytic import Params
from stc_mujoco.study.analyses import roa


def test_grids_span_theory_and_keep_the_cart_inside_the_rail():
    st = load_study(PAPER, ["roa.points=5", "roa.cart_points=3"])
    span_t, span_r = roa.spans(st)
    assert span_t == pytest.approx(roa.SPAN * attraction.saddle(Params.of(st.plant), roa.FORCE_LIMIT))
    rate = roa.grid(st, "rate")
    cart = roa.grid(st, "cart")
    assert len(rate) == 25 and len(cart) == 15
    assert max(abs(t) for t, _, _ in rate) == pytest.approx(span_t) and max(
        abs(w) for _, w, _ in rate
    ) == pytest.approx(span_r)
    assert (0.0, 0.0, 0.0) in rate and all(x == 0 for _, _, x in rate) and all(w == 0 for _, w, _ in cart)
    r = roa.RAIL
    assert sorted({x for *_, x in cart}) == pytest.approx([-r / 2, 0.0, r / 2])  # strictly inside the rail
    narrow = load_study(PAPER, ["roa.cart_points=3", "plant.rail=0.4"])
    assert max(x for *_, x in roa.grid(narrow, "cart")) == pytest.approx(0.2)


def test_force_limit_and_plant_kind():
    assert roa.force_limit(load_study(PAPER)) == roa.FORCE_LIMIT
    strong = load_study(PAPER, ["plant.force_limit=25"])
    assert roa.force_limit(strong) == 25 and roa.spans(strong)[0] > roa.spans(load_study(PAPER))[0]
    assert roa.kind_for(load_study(PAPER).plant) == "analytic"
    assert roa.kind_for(load_study(PAPER, ["plant.rail=1"]).plant) == "analytic"  # the rail is read from the travel
    assert roa.kind_for(load_study(PAPER, ["plant.slider_friction=0.5"]).plant) == "mujoco"


def test_plan_runs_the_study_and_the_baselines_on_two_grids():
    st = load_study(PAPER, ["controllers=[fl, bst]"])
    p = roa.plan(st)
    assert p.laws == ("fl", "bst", "lqr", "linear") and [b.key for b in p.batches] == [
        ("beyond", "roa", "rate"),
        ("beyond", "roa", "cart"),
    ]
    assert p.horizon() == roa.HORIZON
    assert roa.window(st, 1.0) == 0.5 and roa.window(st, 4.0) == roa.WINDOW


@pytest.fixture(scope="module")
def tiny():
    """bst and lqr from a 3 x 3 and a 3 x 1 grid, 1 s: the runs on both engines."""
    st = load_study(PAPER, ["controllers=[bst]", "roa.points=3", "roa.cart_points=1", "horizon=1"])
    names = roa.laws_of(st)[:2]
    points = {
        engine: tuple(p for which in roa.GRIDS for p in roa.task(st, names, which, 1.0, engine=engine))
        for engine in ("native", "numpy")
    }
    return st, names, points


def test_runs_from_the_grid_follow_theory(tiny):
    st, names, points = tiny
    assert names == ("bst", "lqr")
    pts = points["native"]
    assert len(pts) == 2 * (9 + 3)
    span_t = roa.spans(st)[0]
    limit = attraction.saddle(Params.of(st.plant), roa.force_limit(st))
    assert span_t > limit
    for p in pts:
        if p.theta_dot0 == 0 and abs(p.theta0) > limit:  # beyond theta* from rest: no law holds it
            assert p.fell is not None and p.outcome in (attraction.FELL, attraction.LEFT), p  # (the cart may be first)
            assert p.grid == "cart" or p.outcome == attraction.FELL, p  # the pole's plane has no rail here
        if p.theta0 == 0 and p.theta_dot0 == 0:  # on the upright: bst is on the reference within 0.5 s, lqr is not
            assert p.fell is None and (p.outcome == attraction.RECOVERED) == (p.error < roa.TOL), p
            assert p.controller == "lqr" or p.outcome == attraction.RECOVERED, p
    # the cart's plane reads the rail from the cart's travel
    for p in pts:
        if p.grid == "cart":
            assert (p.outcome == attraction.LEFT) == (p.travel >= roa.RAIL), p


def test_both_engines_agree(tiny):
    _, _, points = tiny
    a, b = points["native"], points["numpy"]
    assert [p.outcome for p in a] == [p.outcome for p in b]
    for p, q in zip(a, b):
        assert (p.fell is None) == (q.fell is None)
        if p.error is not None:
            assert p.error == pytest.approx(q.error, rel=1e-6, abs=1e-9)


def test_findings_rows_csv_and_verdicts(tiny):
    st, names, points = tiny
    f = roa.findings_of(st, points["native"])
    assert [r.controller for r in f.rows] == list(names)
    for r in f.rows:
        mine = [p for p in points["native"] if p.controller == r.controller and p.grid == "rate"]
        assert sum(r.counts_rate) == len(mine) == 9
        assert r.fraction_rate == pytest.approx(r.counts_rate[0] / 9)
        ok = [abs(p.theta0) for p in mine if p.outcome == attraction.RECOVERED]
        assert r.largest == (max(ok) if ok else None)
        assert r.outside == 0
    lq = f.row("lqr")
    assert lq.theory_inside is not None and lq.theory_recovered <= lq.theory_inside
    assert f.row("bst").theory_inside is None  # theory has no region for bst
    assert {v.key for v in f.verdicts} == {"roa-capture", "roa-certified-bst-sign", "roa-lqr-ellipsoid"}
    by = {v.key: v for v in f.verdicts}
    assert by["roa-certified-bst-sign"].outcome.value == "not run"  # bst-sign is not in the study
    runs, summary = f.records()
    assert runs.name == "beyond_roa.csv" and len(runs.rows) == len(points["native"])
    assert all(len(row) == len(summary.header) for row in summary.rows)
    assert f.saddle < roa.spans(st)[0] and f.capture[0][0] < -1.5
    assert 0 < f.capturable < 1 and all(r.fraction_rate <= f.capturable for r in f.rows)
    assert f.ellipse_rate is not None and len(f.ellipse_rate[0]) > 10
    assert f.force_limit == roa.FORCE_LIMIT and not f.limit_from_plant and f.window == 0.5


def test_study_writes_its_csv_and_section(short_study):
    out = short_study.out
    rows = list(csv.DictReader(open(out / "beyond_roa_summary.csv")))
    st = load_study(PAPER)
    assert [r["controller"] for r in rows] == list(roa.laws_of(st))
    runs = list(csv.DictReader(open(out / "beyond_roa.csv")))
    assert len(runs) == len(rows) * (st.roa.points**2 + st.roa.points * st.roa.cart_points)
    assert {r["outcome"] for r in runs} <= set(attraction.OUTCOMES)
    report = (out / "report.md").read_text()
    assert "### 6.7 The region of attraction under the force limit" in report
    fl = next(r for r in rows if r["controller"] == "fl")
    assert f"| feedback linearization (`fl`) | {float(fl['fraction_rate']) * 100:.3g} %" in report
    assert "![region of attraction](beyond_roa.png)" in report
    assert np.isfinite(float(fl["fraction_cart"]))
