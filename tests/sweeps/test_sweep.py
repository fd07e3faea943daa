"""Robustness sweeps through the real command line: expansion, the SQLite store, resume after a
real SIGKILL, a real Dask cluster, the report's margins against the rows, and bad input."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import sqlite3
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from helpers import PAPER, ROOT, behind_the_test, main_cli

from stc_mujoco.config import ConfigError
from stc_mujoco.sweeps import plan as sweep
from stc_mujoco.sweeps.store import read_csv

# 3 controllers x 4 pole masses x 2 theta_dot noise levels x 4 seeds = 96 runs of 2 s in 32
# batches of 3: long enough to be killed part-way, short enough for a test. The rows mix
# runs that track, runs that do not (noise, fl's slow convergence, smc-st's heavy pole).
SMALL = {
    "name": "small",
    "base": str(PAPER),
    "set": {"horizon": 2.0, "metrics.steady_window": 0.5},
    "controllers": ["bst", "smc-st", "fl"],
    "axes": {"pole_mass": ["x0.5", "x1", "x4", "x16"], "noise_theta_dot": [0, 0.3]},
    "repeats": 4,
    "batch": 3,
    "tracks": {"steady_state_error": 0.005},
}
N_SMALL = 3 * 4 * 2 * 4
SHIPPED = sorted((ROOT / "studies").glob("sweep_*.yaml"))


def write(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def rows_of(directory: Path) -> list[tuple]:
    """results.csv as a sorted list of rows without the wall time (which differs run to run)."""
    return sorted(tuple(v for k, v in r.items() if k != "wall") for r in read_csv(directory / "results.csv"))


def db_count(db: Path, *, read_only: bool = True) -> int:
    """Rows committed so far (0 if the database is not there or busy). A read-only
    connection never creates the file; after a kill, open read-write so that SQLite rolls
    back the transaction the killed writer left (a read-only connection cannot)."""
    try:
        conn = sqlite3.connect(f"file:{db}?mode={'ro' if read_only else 'rw'}", uri=True)
        try:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    return write(tmp_path_factory.mktemp("sweep") / "small.yaml", SMALL)


@pytest.fixture(scope="module")
def whole(small) -> Path:
    """The small sweep run whole on the local pool."""
    out = small.parent / "whole"
    r = main_cli("sweep", small, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    return out


# --- expansion ----------------------------------------------------------------------------------


def test_expansion_is_the_grid_times_repeats_per_controller(small):
    plan = sweep.load(small)
    assert len(plan.runs) == N_SMALL and [r.run_id for r in plan.runs] == list(range(N_SMALL))
    assert [a.path for a in plan.axes] == ["plant.pole_mass", "perturbation.noise.theta_dot"]
    assert plan.axes[0].values == (0.05, 0.1, 0.4, 1.6) and plan.axes[0].nominal == 0.1
    assert plan.study.horizon == 2.0 and plan.model.m == 0.1  # controllers keep the nominal model
    first = plan.runs[:8]
    assert [(r.controller, r.point, r.repeat, r.seed) for r in first[:5]] == [
        ("bst", 0, 0, 0),
        ("bst", 0, 1, 1),
        ("bst", 0, 2, 2),
        ("bst", 0, 3, 3),
        ("bst", 1, 0, 0),
    ]
    assert first[0].run.plant.pole_mass == 0.05 and first[4].run.plant.pole_mass == 0.05
    assert plan.runs[8].run.perturbation.noise.theta_dot == 0.0
    for batch in plan.batches:
        assert len({plan.runs[i].controller for i in batch}) == 1 and len(batch) <= 3
    assert sorted(i for b in plan.batches for i in b) == list(range(N_SMALL))
    assert sweep.load(small).digest == plan.digest


def test_ranges_relative_values_and_random_points(tmp_path):
    doc = {
        "base": str(PAPER),
        "controllers": ["bst"],
        "axes": {
            "pole_half_length": {"from": "x0.25", "to": "x4", "num": 5, "scale": "log"},
            "delay": {"from": 0, "to": 3, "num": 7},
            "force_limit": [None, 5],
        },
    }
    plan = sweep.load(write(tmp_path / "grid.yaml", doc))
    assert plan.name == "grid"
    assert plan.axes[0].values == (0.125, 0.25, 0.5, 1.0, 2.0)  # exact: the nominal 0.5 is on the grid
    assert plan.axes[1].values == (0, 1, 2, 3)  # whole periods; rounding joins 0.5 -> 0 etc. (kept once)
    assert len(plan.runs) == 5 * 4 * 2 and plan.runs[1].run.plant.force_limit == 5.0
    doc = {
        "base": str(PAPER),
        "controllers": ["fl", "bst"],
        "random": {"count": 20, "seed": 3},
        "axes": {
            "pole_mass": {"from": "x0.5", "to": "x2", "scale": "log"},
            "delay": {"from": 0, "to": 5},
            "disturbance_kind": ["step", "sine"],
        },
    }
    plan = sweep.load(write(tmp_path / "rand.yaml", doc))
    masses = [p[0] for p in plan.points]
    assert len(plan.points) == 20 and len(plan.runs) == 40 and len(set(masses)) == 20
    assert all(0.05 <= m <= 0.2 for m in masses) and all(isinstance(p[1], int) and 0 <= p[1] <= 5 for p in plan.points)
    assert {p[2] for p in plan.points} == {"step", "sine"}
    assert sweep.load(tmp_path / "rand.yaml").points == plan.points  # the seed fixes the draw
    doc["random"]["seed"] = 4
    assert sweep.load(write(tmp_path / "rand.yaml", doc)).digest != plan.digest


# --- store, resume, Dask ------------------------------------------------------------------------


def test_whole_run_stores_one_row_per_run(small, whole):
    plan = sweep.load(small)
    conn = sqlite3.connect(whole / "results.sqlite")
    meta = dict(conn.execute("SELECT key, value FROM meta"))
    ids = [r[0] for r in conn.execute("SELECT run_id FROM runs ORDER BY run_id")]
    cols = [r[1] for r in conn.execute("PRAGMA table_info(runs)")]
    conn.close()
    assert meta["digest"] == plan.digest and ids == list(range(N_SMALL))
    assert cols[:9] == [
        "run_id",
        "sweep",
        "controller",
        "batch",
        "point",
        "repeat",
        "seed",
        "plant.pole_mass",
        "perturbation.noise.theta_dot",
    ]
    assert {"mse", "steady_state_error", "fell", "wall"} <= set(cols)
    csv_rows = read_csv(whole / "results.csv")
    assert len(csv_rows) == N_SMALL and csv_rows[5]["sweep"] == "small"
    assert {r["engine"] for r in csv_rows} == {"native"}  # the closed loop that ran each row
    assert (whole / "summary.md").is_file() and list((whole / "figures").glob("*.png"))


@pytest.mark.parametrize("how", ["SIGKILL", "Ctrl-C"])
def test_stopped_then_resumed_gives_the_rows_of_a_whole_run(how, small, whole, tmp_path):
    """SIGKILL of the coordinator alone (its pool workers notice and exit), or SIGINT to the
    whole process group as a terminal's Ctrl-C sends it; then --resume."""
    out = tmp_path / "stopped"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        # one worker: slow enough that a test process starved by a loaded machine still stops it part-way
        [sys.executable, "-m", "stc_mujoco", "sweep", str(small), "--out", str(out), "--workers", "1"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=behind_the_test,
    )
    deadline = time.monotonic() + 120
    while db_count(out / "results.sqlite") < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    if how == "SIGKILL":
        proc.send_signal(signal.SIGKILL)
    else:
        os.killpg(proc.pid, signal.SIGINT)
    stderr = proc.communicate(timeout=60)[1]
    at_stop = db_count(out / "results.sqlite", read_only=False)
    assert 0 < at_stop < N_SMALL, f"stopped with {at_stop} of {N_SMALL} rows: not part-way"
    assert at_stop % 3 == 0  # whole batches only
    if how == "Ctrl-C":
        assert proc.returncode == 130, stderr
        assert (
            f"interrupted: {at_stop} of {N_SMALL} runs are in {out / 'results.sqlite'}; continue with --resume"
            in stderr
        )
        assert "Traceback" not in stderr
    r = main_cli("sweep", small, "--out", out, "--resume", "--quiet")
    assert r.returncode == 0, r.stderr
    assert rows_of(out) == rows_of(whole)
    r = main_cli("sweep", small, "--out", out, "--resume")  # complete: nothing left to simulate
    assert r.returncode == 0 and f"{N_SMALL} runs (0 simulated" in r.stdout
    assert rows_of(out) == rows_of(whole)


def test_dask_local_cluster_gives_the_rows_of_a_local_run(small, whole, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None
    ) as cluster:
        out = tmp_path / "dask"
        r = main_cli("sweep", small, "--out", out, "--scheduler", cluster.scheduler_address, "--quiet")
    assert r.returncode == 0, r.stderr
    assert rows_of(out) == rows_of(whole)


# --- the report against the rows ------------------------------------------------------------------


def _value(text: str, axis):
    if text == "":
        return None
    return int(text) if axis.integer else float(text)


def _side(passes: dict, nominal, up: bool):
    """Independent reading of the margin rule: walk outward from the nominal value."""
    inf = lambda v: math.inf if v is None else v
    beyond = [
        v for v in sorted(passes, key=inf, reverse=not up) if (inf(v) > inf(nominal) if up else inf(v) < inf(nominal))
    ]
    if not beyond:
        return None
    walk = ([nominal] if nominal in passes else []) + beyond
    ok = [v for v in walk[: next((i for i, v in enumerate(walk) if not passes[v]), len(walk))]]
    bad = [v for v in walk if not passes[v]]
    show = lambda v: "none" if v is None else v
    return {"margin": show(ok[-1]) if ok else None, "fails_at": show(bad[0]) if bad else None}


def test_summary_agrees_with_results_csv(small, whole):
    plan = sweep.load(small)
    summary = json.loads((whole / "summary.json").read_text())
    md = (whole / "summary.md").read_text()
    th = SMALL["tracks"]["steady_state_error"]
    rows = read_csv(whole / "results.csv")
    for r in rows:
        r["tracks"] = r["fell"] == "" and r["steady_state_error"] != "" and float(r["steady_state_error"]) < th
    assert {r["tracks"] for r in rows} == {True, False}  # the sweep has both: the margins mean something
    for name in SMALL["controllers"]:
        mine = [r for r in rows if r["controller"] == name]
        got = summary["controllers"][name]
        assert got["runs"] == len(mine) and got["tracking"] == sum(r["tracks"] for r in mine)
        assert got["falls"] == sum(r["fell"] != "" for r in mine)
        mse = [float(r["mse"]) for r in mine if r["fell"] == ""]
        assert got["median_mse"] == pytest.approx(statistics.median(mse), rel=1e-12)
        assert got["worst_mse"] == max(mse)
        assert f"| {name} | {len(mine)} | {got['tracking']} | {100 * got['success_rate']:.1f} % |" in md
        for a in plan.axes:
            others = [b for b in plan.axes if b is not a]
            for basis in ("slice", "all"):
                sel = [r for r in mine if basis == "all" or all(_value(r[b.column], b) == b.nominal for b in others)]
                passes = {}
                for r in sel:
                    v = _value(r[a.column], a)
                    passes[v] = passes.get(v, True) and r["tracks"]
                want = {"lower": _side(passes, a.nominal, False), "upper": _side(passes, a.nominal, True)}
                assert got["margins"][a.column][basis] == want, (name, a.column, basis)
    # spelled out: bst tracks at every mass without noise, and the heavy pole stops smc-st
    bst = summary["controllers"]["bst"]["margins"]["plant.pole_mass"]["slice"]
    assert bst == {"lower": {"margin": 0.05, "fails_at": None}, "upper": {"margin": 1.6, "fails_at": None}}
    st = summary["controllers"]["smc-st"]["margins"]["plant.pole_mass"]["slice"]["upper"]
    assert st["fails_at"] is not None and st["fails_at"] > 0.1


def test_force_limit_margin_walks_down_from_no_limit():
    from stc_mujoco.sweeps.summary import side

    passes = {None: True, 20.0: True, 5.0: True, 2.0: False, 1.0: True}
    assert side(passes, None, up=False) == {"margin": 5.0, "fails_at": 2.0}
    assert side(passes, None, up=True) is None
    assert side({None: False, 5.0: True}, None, up=False) == {"margin": None, "fails_at": "none"}
    assert side({0.0: True, 1.0: True}, 0.0, up=True) == {"margin": 1.0, "fails_at": None}


# --- bad input through the command line ---------------------------------------------------------------


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


BAD = {
    "unknown-axis": ({"axes": {"pole_mas": [0.1]}}, "axes.pole_mas: unknown axis (did you mean 'pole_mass'?"),
    "unknown-perturbation": (
        {"axes": {"perturbation.noise.thetta": [0.1]}},
        "axes.perturbation.noise.thetta: unknown axis (did you mean 'perturbation.noise.theta'?",
    ),
    "empty-axis": ({"axes": {"pole_mass": []}}, "axes.pole_mass: must not be empty (got list)"),
    "empty-range": (
        {"axes": {"pole_mass": {"from": 0.1, "to": 1, "num": 0}}},
        "axes.pole_mass.num: must be >= 1 (got 0)",
    ),
    "non-positive-mass": ({"axes": {"pole_mass": [0.1, -0.2]}}, "axes.pole_mass[1]: must be >= 0.0001 (got -0.2)"),
    "zero-length": ({"axes": {"pole_half_length": ["x0"]}}, "axes.pole_half_length[0]: must be >= 0.001 (got 0.0)"),
    "negative-noise": ({"axes": {"noise_theta": [0, -0.01]}}, "axes.noise_theta[1]: must be >= 0 (got -0.01)"),
    "fractional-delay": ({"axes": {"delay": [1.5]}}, "axes.delay[0]: expected a whole number (got 1.5)"),
    "unknown-controller": (
        {"controllers": ["bst", "bts"]},
        "controllers[1]: unknown controller (did you mean 'bst'? expected one of: ",
    ),
    "relative-no-limit": (
        {"axes": {"force_limit": ["x0.5"]}},
        "axes.force_limit[0]: a relative value needs a non-zero nominal value",
    ),
    "misspelt-field": (
        {"repeat": 3},
        "repeat: unknown field (did you mean 'repeats'? expected one of: name, description, base, ",
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_sweep_file_exits_2_with_one_line_and_writes_nothing(case, tmp_path):
    change, message = BAD[case]
    doc = {"name": "bad", "base": str(PAPER), "controllers": ["bst"], "axes": {"pole_mass": ["x1"]}, **change}
    path = write(tmp_path / "bad.yaml", doc)
    out = tmp_path / "out"
    r = main_cli("sweep", path, "--out", out)
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: {path}: {message}") and r.stderr.count("\n") == 1, r.stderr
    assert not out.exists()


def test_unreachable_scheduler_exits_2_before_anything(small, tmp_path):
    out = tmp_path / "out"
    address = f"tcp://127.0.0.1:{_closed_port()}"
    r = main_cli("sweep", small, "--out", out, "--scheduler", address)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: --scheduler {address}: cannot connect to a Dask scheduler (")
    assert not out.exists()
    r = main_cli("sweep", small, "--out", out, "--scheduler", "nowhere")
    assert (
        r.returncode == 2
        and r.stderr == "error: --scheduler: expected an address such as tcp://HOST:PORT (got 'nowhere')\n"
    )


def test_database_of_another_sweep_is_never_touched(small, whole, tmp_path):
    other = write(tmp_path / "other.yaml", {**SMALL, "repeats": 1})
    db = whole / "results.sqlite"
    before = (db.read_bytes(), db.stat().st_mtime_ns)
    for extra in ([], ["--resume"]):
        r = main_cli("sweep", other, "--out", whole, *extra)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert r.stderr.startswith(f"error: {db}: holds the results of another sweep ('small' from {small}")
    assert (db.read_bytes(), db.stat().st_mtime_ns) == before


def test_loader_names_the_file_and_field():
    with pytest.raises(ConfigError, match=r"^nowhere\.yaml: no such file$"):
        sweep.load("nowhere.yaml")


# --- shipped sweeps ---------------------------------------------------------------------------------


def test_make_sweep_is_sized_for_minutes():
    plan = sweep.load(ROOT / "studies" / "sweep_mass_length.yaml")  # `make sweep`
    assert len(plan.runs) * plan.study.ticks * plan.study.substeps <= 6.5e6  # 637 runs x 10 s at 1 ms
    assert {"lqr", "linear"} <= set(plan.controllers)  # the linear baselines are in `make sweep`


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_sweep_loads_expands_and_runs_small(path, tmp_path):
    plan = sweep.load(path)
    assert len(plan.runs) == len(plan.controllers) * len(plan.points) * plan.repeats > 0
    assert plan.sampling == "grid" and len(plan.axes) >= 2
    doc = yaml.safe_load(path.read_text())
    doc["base"] = str((path.parent / doc["base"]).resolve())
    doc["set"] = {**doc.get("set", {}), "horizon": 0.5, "metrics.steady_window": 0.25}
    doc["controllers"] = list(plan.controllers[:2])
    doc["axes"] = {k: v[:2] if isinstance(v, list) else {**v, "num": 2} for k, v in doc["axes"].items()}
    doc["repeats"] = 1
    small = write(tmp_path / path.name, doc)
    r = main_cli("sweep", small, "--out", tmp_path / "out", "--quiet")
    assert r.returncode == 0, r.stderr
    assert len(read_csv(tmp_path / "out" / "results.csv")) == 2 * 2 ** len(plan.axes)
    assert "## Robustness margins" in (tmp_path / "out" / "summary.md").read_text()


def test_set_overrides_the_base_study(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        yaml.safe_dump(
            {"base": str(PAPER), "set": {"horizon": 1.0}, "controllers": ["bst"], "axes": {"pole_mass": ["x1", "x2"]}}
        )
    )
    plan = sweep.load(path, ["horizon=0.25", "control_dt=0.002"])
    assert plan.study.horizon == 0.25 and plan.study.control_dt == 0.002
    assert plan.digest != sweep.load(path).digest  # another study is another sweep
    with pytest.raises(ConfigError, match=r"set: horizon: must be > 0 \(got -1\)"):
        sweep.load(path, ["horizon=-1"])
    r = main_cli("sweep", path, "--set", "horizon=0.1", "--out", tmp_path / "out", "--quiet")
    assert r.returncode == 0, r.stderr
    rows = read_csv(tmp_path / "out" / "results.csv")
    assert len(rows) == 2 and all(float(row["samples"]) == 101 for row in rows)


def test_a_damaged_results_database_is_refused_in_one_line(small, whole, tmp_path):
    """As a tune's (issue 21 item 11): one damaged page is refused before the database is used."""
    import sqlite3

    out = tmp_path / "damaged"
    out.mkdir()
    db = out / "results.sqlite"
    db.write_bytes((whole / "results.sqlite").read_bytes())
    with sqlite3.connect(db) as conn:
        page = conn.execute("PRAGMA page_size").fetchone()[0]
        pages = conn.execute("PRAGMA page_count").fetchone()[0]
    data = bytearray(db.read_bytes())
    data[(pages - 1) * page : (pages - 1) * page + 64] = b"\xff" * 64  # the last page: rows of the runs table
    db.write_bytes(bytes(data))
    before = db.read_bytes()
    r = main_cli("sweep", small, "--out", out, "--resume", "--quiet")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: {db}: ") and "damaged" in r.stderr and "left as it is" in r.stderr
    assert db.read_bytes() == before
