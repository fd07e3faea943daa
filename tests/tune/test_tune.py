"""Tuning through the real command line: a tiny tune against its defaults, resume after a real
SIGKILL, a real Dask cluster, the tuned study file through `run`, another tune's database, and bad
tune files. Kept short (2 controllers x 6 trials x 2 plants x 0.5 s)."""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import PAPER, ROOT, behind_the_test, cli, main_cli

from stc_mujoco.config import ConfigError, Gains
from stc_mujoco.control import controllers
from stc_mujoco.physics.analytic import TABLE1
from stc_mujoco.resolve import load_study
from stc_mujoco.tune import plan as tune

TINY = {
    "name": "tiny",
    "base": str(PAPER),
    "set": {"horizon": 0.5, "metrics.steady_window": 0.25},
    "controllers": {
        "fl": {"k0": {"low": 10, "high": 400, "scale": "log"}, "k1": {"low": 10, "high": 60, "scale": "log"}},
        "bst": {"c1": {"low": 5, "high": 30, "scale": "log"}, "c2": {"low": 0, "high": 30}},
    },
    "plants": {"axes": {"pole_mass": ["x1", "x2"]}},
    "objective": {"metric": "mse", "over": "worst"},
    "constraints": {"steady_state_error": 1.0},
    "budget": 6,
    "parallel": 2,
    "seed": 3,
}
N_TRIALS = 2 * 6


def write(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def trials_of(directory: Path) -> list[dict]:
    with open(directory / "trials.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def complete(db: Path, *, read_only: bool = True) -> int:
    try:
        conn = sqlite3.connect(f"file:{db}?mode={'ro' if read_only else 'rw'}", uri=True)
        try:
            return conn.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return write(tmp_path_factory.mktemp("tune") / "tiny.yaml", TINY)


@pytest.fixture(scope="module")
def whole(tiny) -> Path:
    """The tiny tune run whole on the local pool."""
    out = tiny.parent / "whole"
    r = main_cli("tune", tiny, "--out", out)
    assert r.returncode == 0, r.stderr
    return out


# --- what is tuned ----------------------------------------------------------------------------------


def test_the_gains_of_a_controller_are_exactly_the_gains_its_law_reads():
    """Changing a listed gain changes the force or the memory; changing any other leaves both as they were."""
    from stc_mujoco.tune.gains import gains_of

    rng = np.random.default_rng(0)
    x1, x2, x3, x4, xd, xd_dot, xd_ddot, z = rng.uniform(-0.3, 0.3, (8, 64))
    base = Gains().model_dump()
    fields = [f"{family}.{k}" for family in base for k in base[family]]
    for name in controllers.REGISTRY:
        ref = controllers.make(name, Gains(), model=TABLE1).at(1e-3, 1.0)(x1, x2, x3, x4, xd, xd_dot, xd_ddot, z, 1e-3)
        read = set()
        for f in fields:
            family, k = f.split(".")
            doc = Gains().model_dump()
            doc[family][k] = 0.7 * doc[family][k] + 0.01
            ctrl = controllers.make(name, Gains.model_validate(doc), model=TABLE1).at(1e-3, 1.0)
            out = ctrl(x1, x2, x3, x4, xd, xd_dot, xd_ddot, z, 1e-3)
            if not (np.array_equal(out.u, ref.u) and np.array_equal(out.z, ref.z)):
                read.add(f)
        # the outer cart loop (gains.outer) wraps every pole-only law, lqr regulates the cart itself: a tune
        # tunes the law's own gains (the bench's outer gains follow a rule: docs/method.md)
        outer = {f for f in fields if f.startswith("outer.")}
        assert read & outer == (set() if name == "lqr" else outer), name
        assert read - outer == set(gains_of(name).values()), name


def test_expansion_reuses_the_sweep_axes_and_scores_against_the_criteria(tiny):
    plan = tune.load(tiny)
    assert plan.controllers == ("fl", "bst") and plan.budget == 6 and len(plan.runs) == 2
    assert [r.plant.pole_mass for r in plan.runs] == [0.1, 0.2]  # x1, x2 of the nominal 0.1 kg
    assert all(m.m == 0.1 for m in plan.models)  # the controller keeps the nominal model
    bst = plan.candidate("bst")
    assert [(g.field, g.low, g.high, g.log) for g in bst.gains] == [
        ("bst.c1", 5.0, 30.0, True),
        ("bst.c2", 0, 30, False),
    ]
    assert tune.load(tiny, trials=50).digest == plan.digest  # the budget is not part of the digest
    assert tune.load(tiny, ["horizon=0.25"]).digest != plan.digest
    ok = {"mse": 0.01, "steady_state_error": 0.1, "u_max": 3.0, "fell": None, "chattering_tv_steady": 1.0}
    s = plan.score([ok, {**ok, "mse": 0.03}])
    assert s.feasible and s.value == s.data["objective"] == 0.03  # the worst case
    fell = {**ok, "fell": 0.25, "steady_state_error": None}
    s = plan.score([ok, fell])
    assert not s.feasible and s.data["broken"] == {"fell": 1} and s.value == tune.PENALTY * (1 + 15.0 / 2)


# --- tuning, resuming, Dask ------------------------------------------------------------------------------


def test_a_tiny_tune_finds_gains_no_worse_than_the_defaults(tiny, whole):
    summary = json.loads((whole / "summary.json").read_text())
    rows = trials_of(whole)
    assert len(rows) == N_TRIALS
    for name in ("fl", "bst"):
        mine = [r for r in rows if r["controller"] == name]
        assert [int(r["trial"]) for r in mine] == list(range(6))  # numbered by slot
        c = summary["controllers"][name]
        best = min((float(r["objective"]), int(r["trial"])) for r in mine if r["feasible"] == "1")
        assert c["tuned"]["objective"] == best[0] and c["best_trial"] == best[1]
        assert c["tuned"]["feasible"] and c["defaults"]["feasible"]
        assert c["tuned"]["objective"] <= c["defaults"]["objective"], name
    md = (whole / "summary.md").read_text()
    assert "## Ranking" in md and "| fl |" in md and "binding constraints" in md
    assert {p.name for p in (whole / "figures").glob("*.png")} == {"history.png", "comparison.png"}
    conn = sqlite3.connect(whole / "tune.sqlite")
    names = [r[0] for r in conn.execute("SELECT study_name FROM studies ORDER BY study_id")]
    digests = {
        json.loads(r[0])
        for r in conn.execute("SELECT value_json FROM study_user_attributes WHERE key = ?", ("stc_tune_digest",))
    }
    conn.close()
    assert names == ["tiny/fl", "tiny/bst"] and digests == {tune.load(tiny).digest}


def test_tuned_study_file_round_trips_through_run(tiny, whole, tmp_path):
    """`run tuned.yaml` gives, on the nominal plant, the metrics the best trial had on it."""
    summary = json.loads((whole / "summary.json").read_text())
    study = load_study(whole / "tuned.yaml")
    assert study.controllers == ["fl", "bst"] and summary["tuned_yaml"]["controllers"] == ["fl", "bst"]
    r = main_cli("run", whole / "tuned.yaml", "--no-record", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    rows = trials_of(whole)
    for name in ("fl", "bst"):
        c = summary["controllers"][name]
        metrics = json.loads((tmp_path / name / "metrics.json").read_text())
        for g in c["gains"]:
            family, field = g["field"].split(".")
            assert metrics["gains"][family][field] == g["tuned"]  # the gains the run used
        best = next(r for r in rows if r["controller"] == name and int(r["trial"]) == c["best_trial"])
        assert all(float(best[g["field"]]) == g["tuned"] for g in c["gains"])
        db = sqlite3.connect(whole / "tune.sqlite")
        scores = [  # the COMPLETE trials in order: the slot is the position
            json.loads(v)
            for (v,) in db.execute(
                "SELECT a.value_json FROM trial_user_attributes a JOIN trials t ON t.trial_id = a.trial_id "
                "JOIN studies s ON s.study_id = t.study_id WHERE s.study_name = ? AND t.state = 'COMPLETE' "
                "AND a.key = 'score' ORDER BY t.number",
                (f"tiny/{name}",),
            )
        ]
        score = scores[c["best_trial"]]
        db.close()
        assert metrics["mse"] == pytest.approx(score["runs"]["mse"][0], rel=1e-12)  # plant 0 is the nominal x1
        assert metrics["u_max"] == pytest.approx(score["runs"]["u_max"][0], rel=1e-12)
    for name in ("fl", "bst"):
        assert load_study(whole / "tuned" / f"{name}.yaml").controllers == [name]


def _stop_part_way(tiny, out: Path, *, at_least: int, how: str, extra=()) -> tuple[int, str, int]:
    """Start the tune, stop it once `at_least` trials are stored: SIGKILL of the coordinator alone
    (its workers notice and exit) or SIGINT to the whole process group as a terminal's Ctrl-C."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        # one worker unless told: slow enough that a starved test process still stops it part-way
        [
            sys.executable,
            "-m",
            "stc_mujoco",
            "tune",
            str(tiny),
            "--out",
            str(out),
            *extra,
            *(() if "--workers" in extra else ("--workers", "1")),
        ],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=behind_the_test,
    )
    deadline = time.monotonic() + 120
    while complete(out / "tune.sqlite") < at_least and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    if how == "SIGKILL":
        proc.send_signal(signal.SIGKILL)
    else:
        os.killpg(proc.pid, signal.SIGINT)
    stderr = proc.communicate(timeout=60)[1]
    stored = complete(out / "tune.sqlite", read_only=False)
    assert at_least <= stored < N_TRIALS, f"stopped with {stored} of {N_TRIALS} trials: not part-way"
    return stored, stderr, proc.returncode


def test_interrupted_killed_then_resumed_gives_the_trials_of_a_whole_run(tiny, whole, tmp_path):
    """Ctrl-C part-way (exit 130, one line), then --resume SIGKILLed part-way, then --resume: every
    controller ends with its budget of trials, and they are the trials of an uninterrupted run."""
    out = tmp_path / "stopped"
    db = out / "tune.sqlite"
    stored, stderr, code = _stop_part_way(tiny, out, at_least=2, how="Ctrl-C")
    assert code == 130 and "Traceback" not in stderr, stderr
    assert stderr.endswith(f"interrupted: {stored} of {N_TRIALS} trials are in {db}; continue with --resume\n")
    _stop_part_way(tiny, out, at_least=stored + 2, how="SIGKILL", extra=["--resume"])
    r = main_cli("tune", tiny, "--out", out, "--resume", "--quiet")
    assert r.returncode == 0, r.stderr
    assert complete(db) == N_TRIALS
    assert trials_of(out) == trials_of(whole)
    done, fresh = (json.loads((d / "summary.json").read_text()) for d in (out, whole))
    for name in ("fl", "bst"):
        assert done["controllers"][name]["tuned"]["value"] == fresh["controllers"][name]["tuned"]["value"]


def test_dask_local_cluster_gives_the_trials_of_a_local_run(tiny, whole, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None
    ) as cluster:
        out = tmp_path / "dask"
        r = main_cli("tune", tiny, "--out", out, "--scheduler", cluster.scheduler_address, "--quiet")
    assert r.returncode == 0, r.stderr
    assert trials_of(out) == trials_of(whole)


def test_database_of_another_tune_is_never_touched(tiny, whole, tmp_path):
    other = write(tmp_path / "other.yaml", {**TINY, "seed": 4})
    db = whole / "tune.sqlite"
    before = (db.read_bytes(), db.stat().st_mtime_ns)
    for extra in ([], ["--resume"]):
        r = main_cli("tune", other, "--out", whole, *extra)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert r.stderr.startswith(f"error: {db}: holds the trials of another tune ('tiny' from {tiny}")
    assert (db.read_bytes(), db.stat().st_mtime_ns) == before


# --- bad tune files ---------------------------------------------------------------------------------------

BAD = {
    "unknown-gain": (
        {"controllers": {"bst": {"alfa": {"low": 1, "high": 2}}}},
        "controllers.bst.alfa: not a gain of bst (did you mean 'alpha'? expected one of: c1, c2, alpha, p, omega, or their "
        "fields bst.c1, bst.c2, super_twisting.alpha, super_twisting.p, super_twisting.omega)",
    ),
    "not-read-by-the-law": (
        {"controllers": {"bst": {"k": {"low": 1, "high": 2}}}},
        "controllers.bst.k: not a gain of bst (expected one of: c1, c2, alpha, p, omega,",
    ),
    "reversed": (
        {"controllers": {"fl": {"k0": {"low": 20, "high": 10}}}},
        "controllers.fl.k0: low must be below high (got low 20, high 10)",
    ),
    "log-non-positive": (
        {"controllers": {"fl": {"k0": {"low": 0, "high": 10, "scale": "log"}}}},
        "controllers.fl.k0.low: scale log needs low > 0 (got 0)",
    ),
    "outside-the-schema": (
        {"controllers": {"smc-sat": {"phi": {"low": 0.1, "high": 2}}}},
        "controllers.smc-sat.phi.high: must be < 1 (got 2.0)",
    ),
    "no-free-gain": ({"controllers": {"fl": {}}}, "controllers.fl: must name at least one free gain"),
    "unknown-controller": (
        {"controllers": {"bts": {"c1": {"low": 1, "high": 2}}}},
        "controllers.bts: unknown controller (did you mean 'bst'?",
    ),
    "empty-plant-set": ({"plants": {"axes": {}}}, "plants: axes: must name at least one axis (got an empty mapping)"),
    "empty-axis": ({"plants": {"axes": {"pole_mass": []}}}, "plants: axes.pole_mass: must not be empty (got list)"),
    "no-random-draw": (
        {"plants": {"axes": {"pole_mass": {"from": "x0.5", "to": "x2"}}, "random": {"count": 0}}},
        "plants.random.count: must be > 0 (got 0)",
    ),
    "budget-0": ({"budget": 0}, "budget: must be >= 1 (got 0)"),
    "objective": ({"objective": {"metric": "fell"}}, "objective.metric: expected one of "),
    "cmaes-one-gain": (
        {"sampler": "cmaes", "controllers": {"fl": {"k0": {"low": 1, "high": 2}}}},
        "sampler: cmaes needs at least two free gains per controller (controllers.fl has 1;",
    ),
    "misspelt-field": (
        {"budjet": 3},
        "budjet: unknown field (did you mean 'budget'? expected one of: name, description, base, ",
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_tune_file_is_one_line_naming_the_field(case, tmp_path):
    change, message = BAD[case]
    path = write(tmp_path / "bad.yaml", {**TINY, **change})
    with pytest.raises(ConfigError) as err:
        tune.load(path)
    text = str(err.value)
    assert text.startswith(f"{path}: {message}") and "\n" not in text, text


def test_bad_tune_file_exits_2_and_writes_nothing(tmp_path):
    path = write(tmp_path / "bad.yaml", {**TINY, "budget": 0})
    out = tmp_path / "out"
    r = main_cli("tune", path, "--out", out)
    assert r.returncode == 2 and r.stderr == f"error: {path}: budget: must be >= 1 (got 0)\n"
    assert not out.exists()
    r = main_cli("tune", PAPER, "--out", out)
    assert r.returncode == 2 and "a study file (it has no base:), not a tune file" in r.stderr
    assert not out.exists()


# --- the shipped tune ---------------------------------------------------------------------------------------


def test_shipped_tune_loads_and_is_sized_for_make_tune():
    plan = tune.load(ROOT / "studies" / "tune_equal_effort.yaml")
    assert plan.controllers == ("smc-sat", "smc-tanh-rho", "smc-st", "bst", "fl", "lqr", "linear")
    assert len(plan.runs) == 9 and plan.constraints.u_max == 10 and plan.constraints.chattering_tv_steady == 50
    masses = sorted({r.plant.pole_mass for r in plan.runs})
    lengths = sorted({r.plant.pole_half_length for r in plan.runs})
    assert masses[0] == pytest.approx(0.05) and masses[-1] == pytest.approx(0.4)
    assert lengths == [0.25, 0.5, 1.0]
    # 7 controllers x (budget + the defaults) x 9 plants x 10 s: one seed of `make tune` (README: its time)
    steps = len(plan.controllers) * (plan.budget + 1) * len(plan.runs) * plan.study.ticks
    assert steps <= 4e7


def test_sqlalchemy_logs_nothing_on_stderr(tmp_path):
    """A Ctrl-C that cuts one of optuna's fetches short makes sqlalchemy log "Error closing cursor"
    with a traceback (seen in CI); the tune reports the interrupt in one line, so that log is silenced."""
    code = (
        "import logging, sys; from pathlib import Path; from stc_mujoco.tune.database import storage; "
        f"storage(Path({str(tmp_path / 'tune.sqlite')!r})); "
        "logging.getLogger('sqlalchemy.pool.impl.QueuePool').error('Error closing cursor', exc_info=ValueError('x'))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and r.stderr == "", r.stderr


# --- issue 21: what a second audit broke --------------------------------------------------------------------


def test_feasibility_is_a_flag_never_the_size_of_a_value(tiny, tmp_path):
    """Objective chattering_tv with u_max <= 20000: feasible objectives above 1e6 scored worse than the
    penalty 1e6 (1 + violation) of an infeasible trial, and summary.md said "no feasible trial" beside
    "feasible trials 1/2" while tuned.yaml took the gains that break u_max."""
    from stc_mujoco.tune import summary

    path = write(
        tmp_path / "big.yaml", {**TINY, "objective": {"metric": "chattering_tv"}, "constraints": {"u_max": 20000}}
    )
    plan = tune.load(path)
    ok = {"chattering_tv": 5e6, "u_max": 100.0, "fell": None, "steady_state_error": 0.001, "chattering_tv_steady": 1.0}
    feasible = plan.score([ok, ok])
    infeasible = plan.score([ok, {**ok, "u_max": 30000.0, "chattering_tv": 1e3}])
    assert feasible.feasible and not infeasible.feasible
    assert feasible.objective == 5e6 and feasible.value < tune.PENALTY < infeasible.value  # the optimiser's order
    assert tune.told(2e5) < tune.told(5e6) < tune.told(1e12) <= tune.told(1e300) <= 2 * tune.CAP  # order kept, bounded
    assert tune.told(1e-3) == 1e-3 and tune.told(tune.CAP) == tune.CAP  # below CAP: the objective itself
    params = {"fl": ({"fl.k0": 20.0, "fl.k1": 20.0}, {"fl.k0": 30.0, "fl.k1": 30.0})}
    params["bst"] = ({"bst.c1": 6.0, "bst.c2": 1.0}, {"bst.c1": 7.0, "bst.c2": 2.0})
    results = {
        name: {
            "trials": [
                {"slot": 0, "params": bad, "score": infeasible.data},
                {"slot": 1, "params": good, "score": feasible.data},
            ],
            "baseline": infeasible.data,
        }
        for name, (bad, good) in params.items()
    }
    out = tmp_path / "out"
    doc = summary.write(out, plan, results)
    for name in params:
        c = doc["controllers"][name]
        assert c["best_trial"] == 1 and c["tuned"]["feasible"] and c["tuned"]["objective"] == 5e6
        assert c["feasible_trials"] == 1
    md = (out / "summary.md").read_text()
    assert "no feasible trial" not in md and "| fl | 5e+06 | yes |" in md
    tuned = load_study(out / "tuned.yaml")
    assert tuned.gains.of("fl").fl.k0 == 30.0 and tuned.gains.of("bst").bst.c1 == 7.0


def test_a_damaged_database_is_refused_in_one_line(tiny, whole, tmp_path):
    """One damaged page of tune.sqlite passed the check, and --resume died in optuna's StorageInternalError."""
    out = tmp_path / "damaged"
    out.mkdir()
    db = out / "tune.sqlite"
    db.write_bytes((whole / "tune.sqlite").read_bytes())
    with sqlite3.connect(db) as conn:
        page = conn.execute("PRAGMA page_size").fetchone()[0]
        root = conn.execute("SELECT rootpage FROM sqlite_master WHERE name = 'trial_params'").fetchone()[0]
    data = bytearray(db.read_bytes())
    data[(root - 1) * page : (root - 1) * page + 64] = b"\xff" * 64  # the page of the trials' parameters
    db.write_bytes(bytes(data))
    before = db.read_bytes()
    r = main_cli("tune", tiny, "--out", out, "--resume", "--quiet")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: {db}: ") and "damaged" in r.stderr and "left as it is" in r.stderr
    assert db.read_bytes() == before


def test_trials_are_numbered_by_slot_the_same_after_a_kill_inside_ask(tiny, whole, tmp_path):
    """A kill inside optuna's ask leaves a trial without its gains: it is marked FAIL and its slot asked
    again, which takes another optuna number. The tune numbers trials by slot, so trials.csv and the
    summaries are those of an uninterrupted run (make test once failed on the optuna numbers)."""
    import optuna

    out = tmp_path / "asked"
    r = main_cli("tune", tiny, "--out", out, "--trials", "2", "--quiet")  # one generation: a multiple of parallel
    assert r.returncode == 0, r.stderr
    storage = optuna.storages.RDBStorage(f"sqlite:///{out / 'tune.sqlite'}")
    optuna.load_study(study_name="tiny/fl", storage=storage).ask()  # RUNNING, no parameter stored: killed in ask
    storage.engine.dispose()
    r = main_cli("tune", tiny, "--out", out, "--resume", "--quiet")
    assert r.returncode == 0, r.stderr
    assert trials_of(out) == trials_of(whole)
    mine, fresh = (json.loads((d / "summary.json").read_text()) for d in (out, whole))
    assert mine["controllers"] == fresh["controllers"]


def test_own_controllers_are_tuned_as_the_readme_says(tmp_path):
    """The README said tune files accept `module:attribute` controllers, and they were refused."""
    path = write(
        tmp_path / "own.yaml",
        {
            **TINY,
            "base": str(ROOT / "examples" / "own_controllers.yaml"),
            "controllers": {
                "mylab.laws:pd_ff": {"kp": {"low": 10, "high": 80, "scale": "log"}, "custom.kd": {"low": 4, "high": 20}}
            },
            "budget": 2,
        },
    )
    plan = tune.load(path)
    (cand,) = plan.candidates
    assert [(g.name, g.field) for g in cand.gains] == [("kp", "custom.kp"), ("custom.kd", "custom.kd")]
    out = tmp_path / "out"
    r = cli("tune", path, "--out", out, "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    c = summary["controllers"]["mylab.laws:pd_ff"]
    assert [g["default"] for g in c["gains"]] == [40.0, 12.0]  # the base study's gains.custom
    tuned = load_study(out / "tuned.yaml")
    values = tuned.gains.custom["mylab.laws:pd_ff"]
    assert values == {"kp": c["gains"][0]["tuned"], "kd": c["gains"][1]["tuned"]}
    assert (out / "tuned" / "mylab.laws.pd_ff.yaml").is_file()
    bad = write(tmp_path / "bad.yaml", {**TINY, "controllers": {"mylab.laws:pd_ff": {"kp": {"low": -1, "high": 2}}}})
    bad.write_text(bad.read_text().replace(str(PAPER), str(ROOT / "examples" / "own_controllers.yaml")))
    with pytest.raises(ConfigError, match=r"controllers.mylab.laws:pd_ff.kp.low: Input should be greater than 0"):
        tune.load(bad)


def test_a_tune_estimated_over_an_hour_is_refused_without_yes(tiny, tmp_path, capsys):
    """`tune --trials 10000` printed no estimate; over an hour it now refuses without --yes (nothing written)."""
    from stc_mujoco.cli import main
    from stc_mujoco.parallel import cores
    from stc_mujoco.tune import run as tune_run

    # beneath a file: code that would not refuse fails at once on the output path, not after hours
    (tmp_path / "a-file").write_text("mine")
    out = tmp_path / "a-file" / "out"
    code = main(["tune", str(tiny), "--out", str(out), "--trials", "10000", "--set", "horizon=20"])
    err = capsys.readouterr().err
    steps = (2 * 10_000 + 2) * 2 * 20_000
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(
        "error: --yes: tune tiny: 20,000 trials to simulate (2 controllers x 10000 trials, each 2 runs of 20 s): "
        "would take about "
    ) and err.endswith("; confirm to start it\n")
    assert steps / (1e5 * cores()) > 3600  # the estimate the line gives is over an hour
    assert (tmp_path / "a-file").read_text() == "mine"
    small = tune_run.estimate(tune.load(tiny), 0, workers=1)
    assert small.seconds < 3600 and small.line().startswith("tune tiny: 12 trials to simulate")
    small.check(False)  # below the limit: no confirmation needed


@pytest.mark.parametrize("how", ["a worker killed", "SIGTERM"])
def test_a_dead_worker_or_sigterm_stops_the_tune_in_one_line_and_resume_gives_a_whole_run(tiny, whole, tmp_path, how):
    """kill -9 of a worker made `tune` wait forever; SIGTERM printed worker tracebacks. Now: one line naming
    what was in flight (exit 2) or saying what is kept (exit 143), and --resume ends as an uninterrupted run."""
    from helpers import pool_workers, session_left

    out = tmp_path / "out"
    db = out / "tune.sqlite"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "stc_mujoco", "tune", str(tiny), "--out", str(out), "--workers", "2", "--quiet"],
        cwd=ROOT,
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while complete(db) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        assert proc.poll() is None
        if how == "SIGTERM":
            proc.send_signal(signal.SIGTERM)
        else:
            victim = pool_workers(proc.pid)[0]
            os.kill(victim, signal.SIGKILL)
        err = proc.communicate(timeout=60)[1]
        assert session_left(proc.pid) == []  # no orphan
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
    stored = complete(db, read_only=False)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    if how == "SIGTERM":
        assert (
            proc.returncode == 143
            and err == f"terminated: {stored} of {N_TRIALS} trials are in {db}; continue with --resume\n"
        )
    else:
        assert proc.returncode == 2, err
        assert re.match(
            rf"error: a worker process \(pid {victim}\) was killed by SIGKILL .*(while it ran (a trial of \w+ \(optuna "
            rf"trial \d+\)|the default gains of \w+)|, between tasks): {stored} of {N_TRIALS} trials are in "
            rf"{re.escape(str(db))}; "
            "continue with --resume\n$",
            err,
        ), err
    r = main_cli("tune", tiny, "--out", out, "--resume", "--quiet")
    assert r.returncode == 0, r.stderr
    assert trials_of(out) == trials_of(whole)


def test_a_resumed_tune_of_a_changed_law_is_refused(tmp_path):
    """As a sweep's (issue 21 item 2): the trials of one version of a user's law are never mixed with another's."""
    import shutil

    shutil.copytree(ROOT / "examples" / "mylab", tmp_path / "mylab")
    shutil.copy(ROOT / "examples" / "own_controllers.yaml", tmp_path / "base.yaml")
    path = write(
        tmp_path / "own.yaml",
        {
            **TINY,
            "base": "base.yaml",
            "controllers": {"mylab.laws:pd_ff": {"kp": {"low": 10, "high": 80}}},
            "budget": 2,
        },
    )
    out = tmp_path / "out"
    assert cli("tune", path, "--out", out, "--quiet", "--trials", "1", cwd=tmp_path).returncode == 0
    laws = tmp_path / "mylab" / "laws.py"
    laws.write_text(laws.read_text().replace("(acc - f) / b, z", "1.1 * (acc - f) / b, z", 1))
    before = (out / "tune.sqlite").read_bytes()
    r = cli("tune", path, "--out", out, "--quiet", "--resume", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "its trials of mylab.laws:pd_ff were simulated with other source than there is now" in r.stderr
    assert (out / "tune.sqlite").read_bytes() == before
