"""A tune over several seeds (`--seeds`) and the shipped variants: the summary over seeds is the
per-seed tunes' results, each seed is the ordinary tune of that seed, Ctrl-C and --resume keep every
seed; the saturated variant really saturates (and super-twisting winds up), the steady-window
objective leaves the transient out. Kept short (2 controllers x 4 trials x 2 plants x 0.5 s)."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import sqlite3
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import PAPER, ROOT, behind_the_test, main_cli

from stc_mujoco.config import ParameterError
from stc_mujoco.control import controllers
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import runs_of, simulate
from stc_mujoco.sweeps import execute
from stc_mujoco.tune import plan as tune
from stc_mujoco.tune import run as tune_run
from stc_mujoco.tune import seeds as multi

TINY = {
    "name": "tiny",
    "base": str(PAPER),
    "set": {"horizon": 0.5, "metrics.steady_window": 0.25},
    "controllers": {
        "smc-st": {"lam": {"low": 1, "high": 30, "scale": "log"}, "alpha": {"low": 0.5, "high": 20, "scale": "log"}},
        "bst": {"c1": {"low": 5, "high": 30, "scale": "log"}, "c2": {"low": 0, "high": 30}},
    },
    "plants": {"axes": {"pole_mass": ["x1", "x2"]}},
    "objective": {"metric": "mse", "over": "worst"},
    "constraints": {"steady_state_error": 1.0},
    "budget": 4,
    "parallel": 2,
    "seed": 3,
}
SEEDS = (3, 5)
PER_SEED = 2 * 4


def write(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return write(tmp_path_factory.mktemp("seeds") / "tiny.yaml", TINY)


@pytest.fixture(scope="module")
def over_seeds(tiny) -> Path:
    out = tiny.parent / "over"
    r = main_cli("tune", tiny, "--seeds", "3,5", "--out", out)
    assert r.returncode == 0, r.stderr
    return out


# --- --seeds --------------------------------------------------------------------------------------


def test_seeds_are_read_as_ranges_and_lists():
    assert multi.parse("0-4") == (0, 1, 2, 3, 4)
    assert multi.parse("0,2,7") == (0, 2, 7) and multi.parse("0-2, 5") == (0, 1, 2, 5) and multi.parse("3") == (3,)
    for bad, why in (
        ("4-2", "a range must go up"),
        ("a", "expected seeds as 0-4 or 0,2,7"),
        ("", "expected seeds as 0-4 or 0,2,7"),
        ("1,0-2", "a seed is named twice"),
        ("0-100", "at most 100 seeds"),
    ):
        with pytest.raises(ParameterError, match=why):
            multi.parse(bad)
    assert len(multi.parse("0-99")) == 100  # the limit itself is allowed


def test_bad_seeds_are_one_line_and_write_nothing(tiny, tmp_path):
    out = tmp_path / "out"
    r = main_cli("tune", tiny, "--seeds", "4-2", "--out", out)
    assert r.returncode == 2 and r.stderr == "error: --seeds: a range must go up, 4-2 does not (got '4-2')\n"
    assert not out.exists()


def test_the_summary_over_seeds_is_the_per_seed_tunes(tiny, over_seeds, tmp_path):
    """Each seed-N is the ordinary tune of seed N, and seeds.json is computed from their summaries."""
    for s in SEEDS:  # the tune of the file with `seed: N` (its digest fixes the trials: test_tune's resumes)
        alone = tune.load(write(tmp_path / f"seed{s}.yaml", {**TINY, "seed": s}))
        assert json.loads((over_seeds / f"seed-{s}" / "summary.json").read_text())["digest"] == alone.digest
    assert rows(over_seeds / "seed-3" / "trials.csv") != rows(over_seeds / "seed-5" / "trials.csv")
    per = [json.loads((over_seeds / f"seed-{s}" / "summary.json").read_text()) for s in SEEDS]
    assert [p["seed"] for p in per] == list(SEEDS)
    got = json.loads((over_seeds / "seeds.json").read_text())
    assert got == multi.summarize(per) and got["seeds"] == list(SEEDS)
    for name in ("smc-st", "bst"):
        c = got["controllers"][name]
        objective = [p["controllers"][name]["tuned"]["objective"] for p in per]
        assert all(p["controllers"][name]["tuned"]["feasible"] for p in per)
        assert c["objective"]["per_seed"] == objective
        assert c["objective"]["median"] == pytest.approx(statistics.median(objective), rel=1e-15)
        assert (c["objective"]["min"], c["objective"]["max"]) == (min(objective), max(objective))
        rank = [p["ranking"]["tuned"].index(name) + 1 for p in per]
        assert c["rank"]["per_seed"] == rank and sum(c["rank"]["counts"].values()) == len(SEEDS)
        for g in c["gains"].values():
            assert g["per_seed"] == [
                next(x["tuned"] for x in p["controllers"][name]["gains"] if x["field"] == g["field"]) for p in per
            ]
    wins = got["wins"]
    assert wins["bst"]["smc-st"] + wins["smc-st"]["bst"] == len(SEEDS)  # a ranking has no ties
    md = (over_seeds / "seeds.md").read_text()
    assert md.startswith("# Tune `tiny` over 2 seeds") and "| bst | 2: c1 c2 |" in md and md.endswith("\n")


def _summary(seed: int, objectives: dict) -> dict:
    """A seed's summary.json as `tune.summary.summarize` writes it, cut to what the summary over seeds reads;
    an objective of None: no feasible trial."""

    def brief(v):
        return {"objective": v, "feasible": v is not None, "broken": {} if v is not None else {"u_max": 2}}

    order = sorted(objectives, key=lambda n: (objectives[n] is None, objectives[n] or 0))
    return {
        "name": "t",
        "source": "t.yaml",
        "digest": f"d{seed}",
        "seed": seed,
        "budget": 4,
        "sampler": "tpe",
        "parallel": 2,
        "objective": {"metric": "mse", "over": "worst", "unit": "rad^2"},
        "constraints": {},
        "plants": {},
        "controllers": {
            n: {
                "gains": [{"name": "k", "field": "smc.k", "default": 1.0, "tuned": 2.0 + seed, "at_bound": None}],
                "tuned": {**brief(v), "binding": {"u_max": {"binds": v is not None and v < 2}}},
                "defaults": brief(5.0),
            }
            for n, v in objectives.items()
        },
        "ranking": {"tuned": order},
    }


def test_an_infeasible_seed_counts_as_worse_than_every_feasible_one():
    got = multi.summarize([_summary(0, {"a": 1.0, "b": 2.0}), _summary(1, {"a": None, "b": 4.0})])
    a, b = got["controllers"]["a"], got["controllers"]["b"]
    assert b["objective"] == {"per_seed": [2.0, 4.0], "median": 3.0, "min": 2.0, "max": 4.0, "spread": 1.0}
    assert a["objective"]["median"] is None and a["objective"]["max"] is None and a["objective"]["min"] == 1.0
    assert a["feasible_seeds"] == 1 and b["feasible_seeds"] == 2
    assert a["rank"]["per_seed"] == [1, 2] and a["rank"]["counts"] == {"1": 1, "2": 1}
    assert got["wins"] == {"a": {"b": 1}, "b": {"a": 1}} and a["binds"] == {"u_max": 1}
    three = multi.summarize([_summary(s, {"a": v}) for s, v in ((0, 1.0), (1, None), (2, 3.0))])
    assert three["controllers"]["a"]["objective"]["median"] == 3.0  # the middle of 1, 3, infeasible
    assert three["controllers"]["a"]["gains"]["k"]["median"] == 3.0  # 2, 3, 4
    assert "| a | 1: k | 3 | 1 - infeasible | n/a | 2/3 |" in multi.markdown(three)
    other = _summary(1, {"a": 1.0})
    other["budget"] = 8
    with pytest.raises(ValueError, match="seed 1 has another budget than seed 0"):
        multi.summarize([_summary(0, {"a": 1.0}), other])


def _complete(db: Path) -> int:
    try:
        conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def test_ctrl_c_over_seeds_counts_every_seed_and_resume_ends_as_a_whole_run(tiny, over_seeds, tmp_path):
    out = tmp_path / "stopped"
    second = out / "seed-5" / "tune.sqlite"
    proc = subprocess.Popen(
        [sys.executable, "-m", "stc_mujoco", "tune", str(tiny), "--seeds", "3,5", "--out", str(out)]
        + ["--workers", "1"],
        cwd=ROOT,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=behind_the_test,
    )
    deadline = time.monotonic() + 180
    while _complete(second) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGINT)
    err = proc.communicate(timeout=60)[1]
    stored = _complete(out / "seed-3" / "tune.sqlite") + _complete(second)
    assert PER_SEED + 2 <= stored < 2 * PER_SEED, f"stopped with {stored} trials: not in the second seed"
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert err.endswith(f"interrupted: {stored} of {2 * PER_SEED} trials are in {out}; continue with --resume\n")
    assert not (out / "seeds.json").exists()
    r = main_cli("tune", tiny, "--seeds", "3,5", "--out", out, "--resume", "--quiet")
    assert r.returncode == 0, r.stderr
    for s in SEEDS:
        assert rows(out / f"seed-{s}" / "trials.csv") == rows(over_seeds / f"seed-{s}" / "trials.csv")
    got, whole = (json.loads((d / "seeds.json").read_text()) for d in (out, over_seeds))
    assert got["controllers"] == whole["controllers"]


def test_the_estimate_covers_every_seed(tiny, tmp_path):
    plan = tune.load(tiny)
    one = tune_run.estimate(plan, 0, workers=1)
    five = multi.estimate(plan, (0, 1, 2, 3, 4), tmp_path, resume=False, workers=1, engine="native")
    assert five.seconds == pytest.approx(5 * one.seconds) and "over 5 seeds" in five.line()


# --- the shipped variants -------------------------------------------------------------------------

SHORT = ["horizon=1", "metrics.steady_window=0.5"]
VARIANTS = ("tune_equal_effort", "tune_saturated", "tune_steady_mse")


def test_the_variants_tune_the_same_controllers_and_gains_on_the_same_plants():
    plans = [tune.load(ROOT / "studies" / f"{v}.yaml") for v in VARIANTS]
    first = plans[0]
    assert first.controllers == ("smc-sat", "smc-tanh-rho", "smc-st", "bst", "fl", "lqr", "linear")
    for p in plans[1:]:
        assert p.candidates == first.candidates and p.runs != () and p.points == first.points
        assert (p.budget, p.sampler, p.seed, p.parallel) == (first.budget, first.sampler, first.seed, first.parallel)
    # the super-twisting pair searches as many gains; linear and lqr tune their whole design
    count = {c.name: len(c.gains) for c in first.candidates}
    assert count["smc-st"] == count["bst"] == 4 and count["lqr"] == 4 and count["linear"] == count["fl"] == 2
    eq, sat, steady = plans
    assert eq.study.plant.force_limit is None and eq.constraints.u_max == 10
    assert {r.plant.force_limit for r in sat.runs} == {10.0} and sat.constraints.u_max is None
    assert (eq.objective.metric, sat.objective.metric, steady.objective.metric) == ("mse", "mse", "mse_steady")
    assert steady.constraints == eq.constraints and steady.study.plant == eq.study.plant


def _trial(plan, name: str, params: dict) -> list[dict]:
    cand = plan.candidate(name)
    fields = {g.name: g.field for g in cand.gains}
    gains = cand.gains_with(plan.study.gains, {fields[k]: v for k, v in params.items()})
    task = tune_run._task(plan, name, gains, 0, engine="native", label="a test trial", code={})
    return list(execute.run_batch(task).metrics)


def test_the_saturated_variant_clamps_the_force_where_the_constrained_one_refuses_it():
    sat = tune.load(ROOT / "studies" / "tune_saturated.yaml", SHORT)
    eq = tune.load(ROOT / "studies" / "tune_equal_effort.yaml", SHORT)
    hard = {"lam": 20.0, "alpha": 30.0, "omega": 50.0, "p": 0.5}  # asks for about 30 N from x(0)
    clamped, free = _trial(sat, "smc-st", hard), _trial(eq, "smc-st", hard)
    assert all(m["u_max"] == 10.0 for m in clamped)  # applied force on the bound on every plant
    assert all(m["u_max"] > 15.0 for m in free)
    assert "u_max" in eq.score(free).data["broken"] and "u_max" not in sat.score(clamped).data["broken"]
    gentle = {"lam": 5.0, "alpha": 2.0, "omega": 8.0, "p": 0.5}  # the defaults: 3.6 N, below the bound
    assert all(m["u_max"] < 10.0 for m in _trial(sat, "smc-st", gentle))
    assert [m["mse"] for m in _trial(sat, "smc-st", gentle)] == [m["mse"] for m in _trial(eq, "smc-st", gentle)]


def test_under_saturation_super_twisting_keeps_integrating():
    """Windup: while the actuator is on its bound, z still moves by omega dt every sample, as without it."""
    sat = tune.load(ROOT / "studies" / "tune_saturated.yaml", SHORT)
    gains = sat.study.gains
    study = sat.study.model_copy(
        update={
            "gains": gains.model_copy(
                update={"super_twisting": gains.super_twisting.model_copy(update={"alpha": 30.0})}
            )
        }
    )
    ctrl = controllers.of_study("smc-st", study)
    trace = simulate(study, ctrl, runs_of(study))[0].trace
    u, applied, z = (np.asarray(trace[k]) for k in ("u", "u_applied", "z"))
    cut = np.abs(u) > 10.0 + 1e-9
    assert cut.sum() >= 20 and np.all(np.abs(applied[cut]) == 10.0)  # saturated, for a while
    assert np.all(np.abs(applied[~cut] - u[~cut]) <= 1e-12)  # unsaturated: applied as asked
    step = study.gains.super_twisting.omega * study.control_dt
    dz = np.abs(np.diff(z))[cut[:-1]]
    assert np.allclose(dz, step, rtol=1e-9)  # no anti-windup: the integral runs at full rate


def test_the_steady_objective_leaves_the_transient_out():
    steady = tune.load(ROOT / "studies" / "tune_steady_mse.yaml", SHORT)
    eq = tune.load(ROOT / "studies" / "tune_equal_effort.yaml", SHORT)
    ok = {"steady_state_error": 1e-3, "u_max": 3.0, "fell": None, "chattering_tv_steady": 1.0}
    a = {**ok, "mse": 1e-3, "mse_steady": 1e-7}
    b = {**a, "mse": 5e-3}  # a larger transient
    c = {**a, "mse_steady": 2e-7}  # a larger steady error
    assert steady.score([a]).objective == steady.score([b]).objective == 1e-7
    assert steady.score([c]).objective == 2e-7 and eq.score([b]).objective == 5e-3
    # on a real run it is the mean of e^2 over the window alone, far below the whole run's
    study = steady.study
    res = simulate(study, controllers.of_study("smc-st", study), runs_of(study))[0]
    t, e = np.asarray(res.trace["t"]), np.asarray(res.trace["e"])
    window = t >= study.horizon - study.metrics.steady_window - 1e-12
    assert res.metrics["mse_steady"] == pytest.approx(float(np.mean(e[window] ** 2)), rel=1e-12)
    assert res.metrics["mse_steady"] < res.metrics["mse"] / 10  # the first 0.5 s: 0.2 rad from x(0)
    assert math.isclose(res.metrics["mse"], float(np.mean(e**2)), rel_tol=1e-12)


def test_make_tune_runs_through_the_command_line_with_the_linear_baselines(tmp_path):
    """The shipped tune_equal_effort.yaml as `make tune` runs it, cut to one trial of 0.3 s: each of its
    seven controllers (lqr and linear among them) gets its trial and its defaults on the nine plants, and
    tuned.yaml gives each the gains of its best trial."""
    out = tmp_path / "out"
    path = ROOT / "studies" / "tune_equal_effort.yaml"
    short = ("--set", "horizon=0.3", "--set", "metrics.steady_window=0.1")
    r = main_cli("tune", path, "--trials", "1", *short, "--out", out, "--quiet")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    plan = tune.load(path, ["horizon=0.3", "metrics.steady_window=0.1"], trials=1)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["digest"] == plan.digest and summary["budget"] == 1
    assert list(summary["controllers"]) == list(plan.controllers)
    assert {"lqr", "linear"} <= set(summary["ranking"]["tuned"]) and len(summary["ranking"]["tuned"]) == 7
    trials = {row["controller"]: row for row in rows(out / "trials.csv")}
    assert sorted(trials) == sorted(plan.controllers) and len(rows(out / "trials.csv")) == 7
    tuned = load_study(out / "tuned.yaml")
    for name in ("lqr", "linear", "smc-st", "bst"):
        c = summary["controllers"][name]
        assert c["trials"] == 1 and c["defaults"]["objective"] is not None
        assert [g["name"] for g in c["gains"]] == [g.name for g in plan.candidate(name).gains]
        for g in c["gains"]:  # the trial's gains, as the database stored them, are the tuned ones
            assert float(trials[name][g["field"]]) == g["tuned"]
            block, field = g["field"].split(".")
            assert tuned.gains.per_controller[name][block][field] == g["tuned"]
    assert [g["name"] for g in summary["controllers"]["lqr"]["gains"]] == ["q_theta", "q_theta_dot", "q_x", "q_v"]
