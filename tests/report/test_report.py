"""The report as data: the model (`report.model`), its Markdown (`outputs.report`), the builder
(`report.build`) on a real study's results, and labels that read the values they name."""

from __future__ import annotations

import ast
import copy
import re
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers import PAPER, ROOT

from stc_mujoco.analysis.findings import Findings
from stc_mujoco.analysis.verdicts import Outcome, Verdict
from stc_mujoco.outputs import style
from stc_mujoco.outputs.report import render
from stc_mujoco.report import beyond, build
from stc_mujoco.report.common import outcome_cell, verdict_table
from stc_mujoco.report.model import (
    Bullets,
    Code,
    Image,
    Number,
    P,
    Report,
    S,
    Strong,
    T,
    Table,
    numbers,
    plain,
    section,
)
from stc_mujoco.resolve import load_study
from stc_mujoco.study import analyses
from stc_mujoco.study.run import run_study

TWO_PERCENT = re.compile(r"(?<![\d.])2 %")


# --- the renderer -------------------------------------------------------------------------------


def test_render_writes_the_model_in_markdown():
    doc = Report(
        ("Title",),
        (
            P("a ", Number(0.000123456), " and ", Number(1e-4, "tol"), ", ", Number(0.1234, ".1%"), " ", Code("bst")),
            Bullets((("one",), ("two", Number(3, unit="s")))),
            S(
                "1. Part",
                P("|s| in words", Strong(("bold",))),
                T(["|u| (N)", "b"], [[Number(2.5, "g", "N"), (Code("x"), "|y|")]]),
                S("Deeper", Bullets((("first",), ("second",)), numbers=(1, 2)), Image("alt", "f.png")),
            ),
        ),
    )
    assert render(doc) == (
        "# Title\n\na 0.0001235 and 1e-4, 12.3% `bst`\n\n- one\n- two3 s\n\n## 1. Part\n\n|s| in words**bold**\n\n"
        "| \\|u\\| (N) | b |\n|---|---|\n| 2.5 N | `x`\\|y\\| |\n\n### Deeper\n\n1. first\n\n2. second\n\n"
        "![alt](f.png)\n"
    )
    assert render(S("Table", P("x"))) == "# Table\n\nx\n"  # a section alone: its title a level-1 heading
    assert [n.value for n in numbers(doc)] == [0.000123456, 1e-4, 0.1234, 3, 2.5]
    assert plain(section(doc, "Deeper").title) == "Deeper"


def test_a_consistency_check_says_so_in_the_verdict_table():
    claim = Verdict("k", "the claim", "the rule", Outcome.CONFIRMED, "measured")
    check = Verdict("k", "the claim", "the rule", Outcome.CONFIRMED, "measured", consistency="homogeneity fixes it")
    assert "| **confirmed** |" in render(S("t", verdict_table([claim])))
    assert "| **confirmed** (consistency check: homogeneity fixes it) |" in render(S("t", verdict_table([check])))


def test_the_renderer_imports_only_the_model_and_the_number_formatter():
    tree = ast.parse((ROOT / "stc_mujoco" / "outputs" / "report.py").read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert imported == {"__future__", "stc_mujoco.report.model", "stc_mujoco.outputs.textio"}


# --- a real study with a wider reach band -----------------------------------------------------


@pytest.fixture(scope="module")
def short(short_study):
    """The shared short study (tests/conftest.py): (results, its findings, out)."""
    return short_study.results, analyses.summarize_all(short_study.results), short_study.out


@pytest.fixture(scope="module")
def wide(tmp_path_factory):
    """A short study with `metrics.band_fraction: 0.05`, run in this process: (results, its findings, out)."""
    out = tmp_path_factory.mktemp("wide")
    sets = ["horizon=0.3", "metrics.band_fraction=0.05", "controllers=[fl, smc-st, bst, bst-sign]"]
    st = load_study(PAPER, sets)
    res = run_study(st, out=out, source=str(PAPER), overrides=sets, quiet=True)
    return res, analyses.summarize_all(res), out


def _texts(fig) -> list[str]:
    """Every text matplotlib draws on `fig`: titles, labels, legends, annotations."""
    out = [t.get_text() for t in fig.texts]
    if fig._suptitle is not None:
        out.append(fig._suptitle.get_text())
    for leg in fig.legends:
        out += [t.get_text() for t in leg.get_texts()]
    for ax in fig.axes:
        out += [ax.get_title(loc) for loc in ("left", "center", "right")]
        out += [ax.get_xlabel(), ax.get_ylabel()] + [t.get_text() for t in ax.texts]
        if ax.get_legend() is not None:
            out += [t.get_text() for t in ax.get_legend().get_texts()]
    return out


def test_a_wider_band_is_named_in_the_figures_and_the_report(wide, tmp_path, monkeypatch):
    res, findings, out = wide
    drawn = []

    def save(fig, path, options=None, **kw):  # the text is set before saving: no need to write the file
        drawn.append((Path(path).name, _texts(fig)))
        return []

    monkeypatch.setattr(style, "save", save)
    for p in res.figures:
        if p.drawn:
            p.figure.draw(tmp_path / p.filename, **p.figure.data(res))
    texts = {name: t for name, t in drawn}
    assert {"fig04_fl_error_x1.png", "fig12_tracking_errors.png", "beyond_erratum6.png"} <= set(texts)
    for name in ("fig04_fl_error_x1.png", "fig12_tracking_errors.png", "beyond_erratum6.png"):
        assert any("5 % band" in t for t in texts[name]), name
    assert not [(n, t) for n, ts in drawn for t in ts if TWO_PERCENT.search(t)]
    report = (out / "report.md").read_text()
    assert report.count("5 % band") >= 4 and not TWO_PERCENT.search(report)
    assert "5 % band" in (out / "table6.md").read_text()


def test_the_report_model_holds_the_findings_numbers(short):
    res, findings, _ = short
    doc = build.report(res, findings)
    rail = findings["rail"]
    cart = section(doc, "6.6 The cart")
    assert rail.time_constant in [n.value for n in numbers(cart)]
    assert {r.fall_predicted for r in rail.rows if r.fall_predicted is not None} <= {n.value for n in numbers(cart)}
    e6 = section(doc, "Erratum 6")
    assert {r.mse for r in findings["erratum6"].table()} <= {n.value for n in numbers(e6)}
    params = section(doc, "5. What the paper")
    band = [n for n in numbers(params) if n.fmt == ".0%"]
    assert band[0].value == res.study.metrics.band_fraction
    wider = copy.copy(res)  # the band is read from the study, not written in: 5 % where the study says so
    wider.study = res.study.model_copy(update={"metrics": res.study.metrics.model_copy(update={"band_fraction": 0.05})})
    assert [n.value for n in numbers(section(build.report(wider, findings), "5. What the paper")) if n.fmt == ".0%"][
        0
    ] == 0.05
    check = section(doc, "1. The model check")
    assert build.context(res, findings).check.worst.worst_abs in [n.value for n in numbers(check)]
    assert render(doc) == render(build.report(res, findings))  # the same results, the same words
    assert plain(doc.title) == "Study report: paper"  # how the metrics read a run is a premise of its numbers


@dataclass(frozen=True, kw_only=True)
class ToyFindings(Findings):
    value: float


def test_a_new_analysis_gets_a_section_of_its_own(short):
    res, findings, _ = short
    toy = Verdict("toy-claim", "a toy claim", "value above 1", Outcome.of(2.0 > 1), "value 2")
    doc = build.report(res, {**findings, "toy": ToyFindings(value=2.0, verdicts=(toy,))})
    built = sum(all(n in findings for n in names) for names, _ in beyond.SECTIONS)  # the subsections with a builder
    sub = section(doc, f"6.{built + 1} toy")  # after them
    assert "a toy claim" in render(S("x", sub.blocks))
    assert "| a toy claim | **confirmed** |" in render(S("x", *[b for b in section(doc, "The verdicts").blocks]))


def test_every_verdict_of_the_analyses_is_in_the_verdict_table(short):
    res, findings, _ = short
    table = section(build.report(res, findings), "The verdicts").blocks[0]
    rows = {plain(r[0]): r for r in table.rows}
    verdicts = [v for f in findings.values() for v in f.verdicts]
    assert len(verdicts) == len(table.rows) >= 15
    for v in verdicts:
        row = rows[v.claim]
        assert row[1] == outcome_cell(v) and plain(row[3]) == v.evidence, v.key
        assert ("consistency check" in plain(row[1])) == bool(v.consistency), v.key
    assert any(v.consistency for v in verdicts)  # the sine from the sliding set (6.4) is one
    marked = {v.key for v in verdicts if v.is_consistency_check}
    assert {
        "st-second-order",
        "sign-first-order",
        "df-slopes",
        "fits-rail",
        "st-necessary-sine",
        "roa-capture",
    } <= marked  # what homogeneity, no law or the start fixes
    tests = {"bst-sign-gain-condition", "st-least-chattering", "bst-less-surge-after-reaching", "df-prediction"}
    assert not marked & (tests | {"st-second-order-perturbed", "threshold-per-start"})


def test_the_sections_of_the_new_findings_hold_their_numbers(short):
    res, findings, _ = short
    doc = build.report(res, findings)
    ef = findings["effort"]
    effort = section(doc, "6.5 Equal effort")
    got = {n.value for n in numbers(effort)}
    assert {100 * b[0] for b in ef.benefits.values() if b} <= got  # c2's benefit, each pair
    assert {r.bound for r in ef.mismatch} <= got  # the linear term's bound per plant
    ch = findings["chattering"]
    steady = section(doc, "Chattering in the steady window")
    assert {r.ripple for r in ch.ranking if r.ripple is not None} <= {n.value for n in numbers(steady)}
    assert ch.z_tv_predicted in {n.value for n in numbers(steady)}
    e6 = section(doc, "Erratum 6")
    assert {r.v0 for r in findings["erratum6"].certificate()} <= {n.value for n in numbers(e6)}
    errata = render(section(doc, "4. Errata"))
    assert "V2 < k²/2 is a certified region of attraction" in errata and "4 c1 c2 > 1" in errata


# --- the linear baselines in Table 6 and on the equal-effort fronts ----------------------------


def _cell_rows(section_, name: str) -> list:
    """The rows of the table of `section_` from controller `name`'s first row to the next controller's."""
    (table,) = [b for b in section_.blocks if isinstance(b, Table)]
    out, mine = [], False
    for r in table.rows:
        if plain(r[0]):
            mine = f"`{name}`" in render(S("x", P(r[0])))
        if mine:
            out.append(r)
    return out


def test_table6_has_the_baselines_rows_from_their_own_runs(short):
    """lqr and linear under "ours" on both plants, the numbers of their runs, "not in the paper" where the
    printed value and the comparison would be; a study that does not run them has no such rows."""
    import dataclasses

    from stc_mujoco.analysis import paper_values as pv
    from stc_mujoco.analysis.verdicts import Lookup
    from stc_mujoco.report import tables

    res, findings, out = short
    t6 = tables.table6(Lookup(res))
    for name in ("lqr", "linear"):
        rows = _cell_rows(t6.section, name)
        csv = [r for r in t6.csv_rows if r[0] == name]
        assert [r[1] for r in csv] == list(tables.TABLE6_KEYS) and len(rows) == len(csv)
        for r, c in zip(rows, csv):
            assert plain(r[2]) == plain(r[5]) == c[3] == c[6] == pv.NOT_IN_PAPER
            for plant, col, cc in (("mujoco", 3, 4), ("analytic", 4, 5)):
                v = res.mujoco[name].metrics[c[1]] if plant == "mujoco" else res.analytic[name][c[1]]
                if v is None:
                    assert plain(r[col]).startswith("never") and c[cc].startswith("never")
                else:
                    assert float(c[cc]) == v and float(plain(r[col])) == pytest.approx(v, rel=1e-3)
    mse = {n: float(next(r[4] for r in t6.csv_rows if r[0] == n and r[1] == "mse")) for n in ("bst", "lqr", "linear")}
    assert len(set(mse.values())) == 3  # each row its own run
    assert "not in the paper" in (out / "table6.md").read_text()
    regulated = next(v for v in findings["rail"].verdicts if v.key == "fits-rail-regulated")
    travel = res.mujoco["lqr"].metrics["cart_travel"]  # the study runs lqr: its travel with no rail is its own run's
    assert f"with no rail lqr's cart travels {travel:.3g} m" in regulated.prediction
    without = dataclasses.replace(res, mujoco={n: r for n, r in res.mujoco.items() if n not in ("lqr", "linear")})
    assert not [r for r in tables.table6(Lookup(without)).csv_rows if r[0] in ("lqr", "linear")]


def test_the_equal_effort_findings_hold_the_baselines_fronts(short):
    """Each baseline over its knob from every start: lqr's peak force falls as r grows, linear's rises with its
    pole (what makes them effort knobs), their fronts and bst's benefit over each, in the report and the CSV."""
    import csv as csv_

    res, findings, out = short
    ef = findings["effort"]
    assert ef.baselines == ("lqr", "linear")
    for n, knobs in (("lqr", ef.grid.lqr_rs), ("linear", ef.grid.linear_poles)):
        pts = sorted(ef.points_of(n), key=lambda p: p.knob)
        assert [p.knob for p in pts] == sorted(knobs) and all(p.alpha == p.c2 == 0 for p in pts)
        peaks = [p.effort["peak"] for p in pts]
        assert peaks == sorted(peaks, reverse=(n == "lqr")) and len(set(peaks)) == len(peaks)
        assert all(n in ef.fronts[k] for k in ef.fronts)
    assert {k[0] for k in ef.baseline_benefits} == {"lqr", "linear"}
    assert set(ef.baseline_positions) == set(ef.baseline_benefits)
    assert {"bst-beyond-lqr", "bst-beyond-linear"} <= {v.key for v in ef.verdicts}
    doc = build.report(res, findings)
    got = {n.value for n in numbers(section(doc, "6.5 Equal effort"))}
    assert {100 * b[0] for b in ef.baseline_benefits.values() if b} <= got
    rows = list(csv_.DictReader(open(out / "beyond_effort.csv")))
    lqr = [r for r in rows if r["controller"] == "lqr"]
    assert len(lqr) == len(ef.grid.lqr_rs) * len(ef.starts) and {float(r["lqr_r"]) for r in lqr} == set(ef.grid.lqr_rs)
    assert all(r["alpha"] == r["linear_pole"] == "" for r in lqr)
