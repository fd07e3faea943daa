"""`stc-mujoco study` through the real command line, on real files; and the pieces it is made of."""

from __future__ import annotations

import csv
import hashlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import PAPER, ROOT, SHORT_STUDY, cli, main_cli

from stc_mujoco.analysis import orbits
from stc_mujoco.analysis import paper_values as pv
from stc_mujoco.analysis.metrics import METRIC_KEYS
from stc_mujoco.config import Plant, Study
from stc_mujoco.outputs import textio
from stc_mujoco.resolve import load_study
from stc_mujoco.study import analyses, plan
from stc_mujoco.study import run as study

SHORT = list(SHORT_STUDY)
TABLES = [f"table{i}.{ext}" for i in (4, 5, 6, 7) for ext in ("md", "csv")]
DETERMINISTIC = (
    TABLES
    + ["report.md", "metrics.csv", "control_period_sweep.csv"]
    + [
        f"beyond_{k}.csv"
        for k in (
            "lag",
            "sampling",
            "disturbance",
            "disturbance_worst",
            "effort",
            "rail",
            "erratum6",
            "roa",
            "roa_summary",
        )
    ]
)
# the paper's figures and those of every analysis it asks for (an optional one, the bench, it does not)
PNGS = [f.filename for f in plan.FIGURES if f.analysis is None or not analyses.REGISTRY[f.analysis].optional]


def _docs_digest() -> dict:
    d = ROOT / "docs"
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.glob("*"))} if d.is_dir() else {}


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_study_writes_every_file(short_study):
    out, stderr = short_study.out, short_study.stderr
    for name in PNGS:
        w, h = _png_size(out / name)
        assert w >= 800 and h >= 400, (name, w, h)
    for name in TABLES + ["report.md", "metrics.csv", "control_period_sweep.csv", "compare.rrd"]:
        assert (out / name).stat().st_size > 100, name
    st = load_study(PAPER, ["horizon=2"])
    for name in st.controllers:
        for f in ("trace.csv", "metrics.json", f"{name}.rrd"):
            assert (out / name / f).stat().st_size > 100, (name, f)
    # progress on stderr: what runs, how many of how many
    n = len(re.findall(r"^\[\s*\d+/(\d+)\]", stderr, re.M))
    total = int(re.search(r"^\[\s*\d+/(\d+)\]", stderr, re.M).group(1))
    # analytic batch + one batch per control period + a run per controller + orbits + model check
    # + every figure + compare.rrd + the batches beyond the paper (report section 6)
    batches = len(analyses.setup(st).batches)
    drawn = sum(p.drawn for p in short_study.results.figures)  # the paper's, the analyses' and the study's own
    # the paper's study runs the linear baselines, which no paper figure shows: the study's own figures do
    assert drawn == len(PNGS) + len(plan.STUDY_FIGURES)
    assert all(_png_size(out / f.filename)[0] >= 800 for f in plan.STUDY_FIGURES)
    assert n == total == 1 + len(plan.CONTROL_PERIODS) + len(st.controllers) + 2 + drawn + 1 + batches
    assert "MuJoCo: bst" in stderr and "wrote fig10_tracking_comparison.png" in stderr


def test_tables_hold_the_runs_numbers(short_study):
    out = short_study.out
    rows = {(r["controller"], r["metric"]): r for r in _rows(out / "table6.csv")}
    for name in pv.TABLE6:
        m = json.loads((out / name / "metrics.json").read_text())
        for key, p in pv.TABLE6[name].items():
            row = rows[(name, key)]
            assert row["paper"] == p.text
            if m[key] is None:  # fl needs ~4 s and smc-st ~1.1 s to reach the band: not in a 1 s run
                assert key == "reach_time" and name in ("fl", "smc-st"), (name, key)
                assert row["mujoco"] == row["analytic"] == "never (|e| > 0.0021 rad at the end)"
                continue
            assert float(row["mujoco"]) == m[key], (name, key)
            # the analytical plant is the same rigid body: same numbers to rounding
            assert float(row["analytic"]) == pytest.approx(m[key], rel=1e-6, abs=1e-12), (name, key)
    # Table 6's printed values sit beside ours in the Markdown too
    md = (out / "table6.md").read_text()
    bst_mse = json.loads((out / "bst" / "metrics.json").read_text())["mse"]
    assert re.search(
        r"\| MSE of e1 \(Eq\. 2\.11\) \(rad²\) \| 0\.0042 \| " + re.escape(textio.num(bst_mse)) + r" \|", md
    )
    t4 = {(r["controller"], r["metric"]): r for r in _rows(out / "table4.csv")}
    assert t4[("smc-st", "error_at_sliding")]["paper"] == "3.038e-6"
    # sign(s) chatters at 1 kHz: |s| never stays below 1e-4, and the table says so in words
    assert t4[("smc-sign", "sliding_time")]["mujoco"] == "never (|s| >= 1e-4 within the last 0.2 s)"
    t5 = (out / "table5.md").read_text()
    assert "did not survive the PDF extraction" in t5 and "not extracted" in t5


def test_report_has_every_paper_value_and_computed_verdicts(short_study):
    out = short_study.out
    text = (out / "report.md").read_text()
    for table, name, key, p in pv.all_values():
        assert p.text in text, (table, name, key, p.text)
    for literal in ("125.752", "3.038e-6", "< 1.4 s", "5.94e-5", "2.2e-5", "> 20 s", "0.00048", "about 5 s"):
        assert literal in text
    for claim in pv.CLAIMS.values():
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| {claim.replace('|', chr(92) + '|')} |"))
        assert re.search(r"\| \*\*(confirmed|refuted|not comparable)\*\* \|", line), line  # every one ran
    # only the horizon differs, but a 1 s run is not the paper's 20 s experiment: every claim is measured and
    # reads not comparable, saying why
    assert (
        text.startswith("# Study report: ")
        and "an experiment that is not the paper's (horizon differs: 1 vs 20)" in text
    )
    assert (
        "- fields that differ from the paper's study (`studies/paper.yaml`): `horizon` 1 (paper's study: 20)\n" in text
    )
    # the verdict on chattering follows the measured totals of variation
    sign = json.loads((out / "smc-sign" / "metrics.json").read_text())["chattering_tv"]
    st = json.loads((out / "smc-st" / "metrics.json").read_text())["chattering_tv"]
    assert sign > 100 * st
    assert re.search(
        r"removes the chattering of sign\(s\).*\| \*\*not comparable\*\* \| .*\| horizon differs: 1 vs 20; measured: ",
        text,
    )
    assert "worst absolute error" in text and "PASS" in text
    assert "mean of e1² in deg²" in text  # erratum 8, the readings of 125.752
    assert re.search(r"Does the correction matter\? The MSE changes by \d+\.\d%", text)
    assert "| eps of eps-sign" in text and "| c1 of backstepping" in text


# Every run falls, and only fl and bst run: the cheap study (half the short one's time) that
# two tests share, one of them running it a second time.
FALLS = ["horizon=0.3", "plant.force_limit=0.5", "initial.theta=1.2", "controllers=[fl, bst]"]


def _falls_args() -> list[str]:
    return [a for kv in FALLS for a in ("--set", kv)]


@pytest.fixture(scope="module")
def falls_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("falls")
    return out, cli("study", PAPER, *_falls_args(), "--out", out)


def test_study_is_deterministic_and_figure_flags_change_only_the_figures(falls_study, tmp_path):
    """A second run gives the same bytes; `--format pdf --no-titles` changes the figures and the
    report's links to them, nothing else (one run checks both; several formats at once: test_figures)."""
    out, first = falls_study
    assert first.returncode == 0, first.stderr
    proc = cli("study", PAPER, *_falls_args(), "--out", tmp_path, "--quiet", "--format", "pdf", "--no-titles")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # --quiet
    for name in DETERMINISTIC + ["fl/metrics.json", "bst/trace.csv"]:
        if name != "report.md":
            assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name
    report = (tmp_path / "report.md").read_text()
    links = re.findall(r"\]\(([^)]+\.(?:png|pdf|svg))\)", report)
    assert links and all(link.endswith(".pdf") and (tmp_path / link).is_file() for link in links)
    assert "| `fig08_bst_control.pdf` |" in report
    as_png = re.sub(r"(\]\([^)]+|`[\w]+)\.pdf([)`])", r"\1.png\2", report)
    assert as_png == (out / "report.md").read_text()
    drawn = [f.filename.removesuffix(".png") for f in plan.FIGURES if (out / f.filename).exists()]
    assert len(drawn) >= 10
    for stem in drawn:
        pdf = (tmp_path / f"{stem}.pdf").read_bytes()
        fonts = pdf.count(b"/Type /Font"), pdf.count(b"/FontFile2"), pdf.count(b"/Subtype /Type3")
        assert pdf.startswith(b"%PDF") and fonts[1] >= 1 and fonts[2] == 0, stem  # TrueType fonts embedded
        assert not (tmp_path / f"{stem}.png").exists() and not (tmp_path / f"{stem}.svg").exists()


def test_a_study_whose_runs_fall_and_miss_controllers_still_writes_every_file(falls_study):
    """Every run falls, and smc-st (and the others) did not run: every table, the report and every
    figure it can draw are written; a figure that needs a missing controller is listed as skipped."""
    tmp_path, proc = falls_study
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "report.md").read_text()
    for name in TABLES + ["report.md", "compare.rrd"]:
        assert (tmp_path / name).exists(), name
    for name in PNGS:
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| `{name}` |"))
        assert (tmp_path / name).exists() == line.endswith("| drawn |"), line
    assert "| `fig13_sliding_surfaces.png` |" in text
    assert "skipped: needs smc-st, not in the study's controllers" in text
    assert not (tmp_path / "fig13_sliding_surfaces.png").exists()
    assert not (tmp_path / "fig10_tracking_comparison.png").exists()
    assert (tmp_path / "fig08_bst_control.png").exists() and (tmp_path / "fig03_fl_states_control.png").exists()
    fell = json.loads((tmp_path / "bst" / "metrics.json").read_text())["fell"]
    assert fell is not None and 0 < fell < 0.3
    t6 = (tmp_path / "table6.md").read_text()
    assert f"fell at {fell:g} s" in t6
    rows = _rows(tmp_path / "table6.csv")
    ran = [r for r in rows if r["controller"] in ("fl", "bst")]
    assert ran and all(r["mujoco"].startswith("fell at ") for r in ran)
    premises = "plant differs: force_limit 0.5 vs none; initial differs: theta 1.2 vs 0.2; horizon differs: 0.3 vs 20"
    assert all(r["mujoco_vs_paper"] == f"not comparable ({premises})" for r in ran)
    by = {(r["controller"], r["metric"]): r for r in rows}
    assert by[("smc-st", "mse")]["mujoco"] == by[("smc-st", "mse")]["mujoco_vs_paper"] == "not run"
    assert by[("smc-st", "mse")]["paper"] == "0.0101"  # the paper's value is still shown
    assert text.startswith("# Study report: ") and f"an experiment that is not the paper's ({premises})" in text
    assert "runs that fell (|θ| reached π/2 or the state diverged): `fl` at" in text
    assert "| **not comparable** |" in text
    assert "warning: fell:" in proc.stderr
    assert re.search(r"\| \*\*not run\*\* \| bst has the lowest MSE of fl, smc-st, bst \| smc-st not run \|", text)
    assert "; not run (their claims read **not run**): `smc-sign`," in text
    for p in pv.all_values():
        assert p[3].text in text


def test_bad_study_is_a_config_error(tmp_path):
    proc = main_cli("study", PAPER, "--set", "horizon=-1", "--out", tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: --set: horizon: must be > 0 (got -1)"  # the command line's value


def _is_sweep(path) -> bool:
    doc = yaml.safe_load(path.read_text())
    return isinstance(doc, dict) and ("sweep" in doc or "base" in doc)


SHIPPED = sorted((ROOT / "studies").glob("*.yaml"))
STUDIES = [p for p in SHIPPED if not _is_sweep(p)]  # the sweeps are run by tests/test_sweep.py


def test_shipped_files_are_studies_or_sweeps():
    assert ROOT / "studies" / "paper.yaml" in STUDIES
    assert len(STUDIES) < len(SHIPPED)


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.name)
def test_every_shipped_study_runs(path, tmp_path):
    st = load_study(path)  # a study must load
    horizon = 20 * st.control_dt
    proc = main_cli("run", path, "--set", f"horizon={horizon!r}", "--out", tmp_path, "--no-record")
    assert proc.returncode == 0, proc.stderr
    for name in st.controllers:
        m = json.loads((tmp_path / name / "metrics.json").read_text())
        assert m["samples"] == 21 or m["fell"] is not None, name


# --- the pieces ----------------------------------------------------------------------------


def test_controller_batch_equals_single_runs():
    """One analytic batch of several controllers gives each controller's own single run."""
    from stc_mujoco.control import controllers
    from stc_mujoco.sim.engine import runs_of, simulate

    st = Study(horizon=0.5)
    names = ["fl", "smc-sat", "smc-st", "bst", "bst-sign"]
    batched = study.simulate_metrics(st, names, plant="analytic")
    for n in names:
        single = simulate(st, controllers.of_study(n, st), runs_of(st), plant="analytic")[0].metrics
        for k in METRIC_KEYS:
            if single[k] is None:
                assert batched[n][k] is None, (n, k)
            else:
                assert batched[n][k] == pytest.approx(single[k], rel=1e-12, abs=1e-15), (n, k)
    assert batched["smc-st"]["mse"] != batched["bst"]["mse"]


def test_open_loop_orbits_lie_on_the_analytical_level_sets():
    o = orbits.open_loop_orbits(Study(horizon=6.0), starts=((0.2, 0.1), (1.5, 0.0), (2.8, 0.3)))
    assert o.conservative
    assert max(o.energy_drift) < 1e-9
    assert max(o.level_set_error) < 1e-9
    assert all(c is not None and c < 1e-8 for c in o.closure)
    # the analytic orbit through (0.2, 0.1) turns where MuJoCo's does; theta_dot0 > 0 swings it past 0.2
    th, thd = o.level_sets[0]
    assert th.max() == pytest.approx(np.mean(o.turning[0]), abs=1e-9)
    assert 0.19 < th.min() < 0.2 and th.max() == pytest.approx(2 * math.pi - th.min(), abs=1e-12)
    verdict, _ = orbits.orbit_verdict(o)
    assert verdict.startswith("closed orbits")


def test_a_damped_plant_is_not_a_closed_orbit():
    o = orbits.open_loop_orbits(Study(horizon=6.0, plant=Plant(hinge_damping=0.02)), starts=((1.0, 0.0), (2.0, 0.0)))
    assert not o.conservative and o.level_sets == (None, None)
    assert min(o.energy_drift) > 1e-3
    verdict, _ = orbits.orbit_verdict(o)
    assert verdict.startswith("orbits are not closed")


def test_paper_values_are_the_printed_numbers():
    assert pv.TABLE6["fl"]["mse"].value == 125.752
    assert (pv.TABLE6["bst"]["reach_time"].relation, pv.TABLE6["bst"]["reach_time"].value) == ("<", 1.4)
    assert (pv.TABLE4["smc-tanh"]["sliding_time"].relation, pv.TABLE4["smc-tanh"]["sliding_time"].value) == (">", 20)
    assert pv.TABLE4["smc-st"]["error_at_sliding"].value == 3.038e-6
    assert pv.TABLE7["bst"]["error_at_sliding"].value == 5.94e-5
    assert pv.TABLE5 is None
    assert set(pv.TABLE4_LAWS.values()) == set(pv.TABLE4) == set(plan.TABLE2_LAWS)
    assert len(pv.all_values()) == 14 + 15 + 4 + 1


def test_sweep_setup_fits_the_horizon():
    s = plan.sweep_setup(load_study(PAPER))
    assert s.horizon == 5.0 and s.periods == (1e-4, 5e-4, 1e-3, 2e-3, 5e-3)
    assert s.physics_dt == (1e-4, 5e-4, 1e-3, 1e-3, 1e-3)  # min(study step, control period)
    swept = plan.sweep_study(load_study(PAPER), s, 0)
    assert (swept.ticks, swept.substeps, swept.metrics.steady_window) == (50_000, 1, 2.5)
    assert plan.sweep_study(load_study(PAPER), s, 4).substeps == 5
    assert plan.sweep_setup(load_study(PAPER, ["horizon=2"])).horizon == 2.0
    s = plan.sweep_setup(load_study(PAPER, ["controllers=[fl, smc-st]"]))
    assert s.controllers == ("smc-st",) and s.missing == ("smc-sign", "smc-sat", "bst")


def test_docs_refresh_only_for_the_default_paper_study(tmp_path):
    """Only the paper's study as shipped refreshes docs/: not an edit of its file, not a --set that changes it
    (one that changes nothing is the paper's study still), not another output directory."""
    default = ROOT / "out/study"
    paper = load_study(PAPER)
    assert study.refreshes_docs(paper, default)
    assert study.refreshes_docs(load_study(PAPER, ["horizon=20", "description=mine"]), default)
    assert not study.refreshes_docs(paper, "/tmp/elsewhere")
    assert not study.refreshes_docs(load_study(PAPER, ["horizon=2"]), default)
    edited = tmp_path / "paper.yaml"  # studies/paper.yaml edited in place: its path is the paper's, not its study
    edited.write_text(PAPER.read_text().replace("pole_mass: 0.1            # m, kg", "pole_mass: 0.2"))
    assert load_study(edited).plant.pole_mass == 0.2 and not study.refreshes_docs(load_study(edited), default)
    assert not study.refreshes_docs(load_study(PAPER, ["controllers=[bst]"]), default)
