"""Outputs are whole, single-writer and never leave processes behind (issue: no wrong result, no hang)."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import PAPER, ROOT, cli, main_cli, pool_workers

from stc_mujoco.config import ConfigError
from stc_mujoco.outputs.lock import OutputLock
from stc_mujoco.outputs.textio import OutputError, directory_set, write_text

MANIFEST = ".stc-mujoco"  # the manifest of a run directory, as the README names it


def test_a_run_directory_is_replaced_as_a_whole(tmp_path):
    run = tmp_path / "bst"
    with directory_set(run) as stage:
        (stage / "trace.csv").write_text("old")
        (stage / "bst.rrd").write_text("old")
    with pytest.raises(RuntimeError), directory_set(run) as stage:  # dies half-way through the new set
        (stage / "trace.csv").write_text("new")
        raise RuntimeError
    assert sorted(p.name for p in run.iterdir()) == [MANIFEST, "bst.rrd", "trace.csv"]
    assert (run / "trace.csv").read_text() == "old"  # the old set, untouched
    (tmp_path / ".bst.stage-999").mkdir()  # a stage a killed process left: removed by the next write
    with directory_set(run) as stage:
        (stage / "trace.csv").write_text("new")
    assert sorted(p.name for p in run.iterdir()) == [MANIFEST, "trace.csv"] and (run / "trace.csv").read_text() == "new"
    assert (run / MANIFEST).read_text() == "trace.csv\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bst"]


def test_a_write_in_the_way_of_a_directory_is_one_line(tmp_path):
    (tmp_path / "metrics.json").mkdir()
    with pytest.raises(OutputError, match=r"metrics.json: cannot write \(a directory is in the way\)$"):
        write_text(tmp_path / "metrics.json", "{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


@pytest.mark.parametrize("command", ["run", "study"])
def test_what_a_user_keeps_in_a_run_directory_is_never_deleted(tmp_path, command):
    """`run --out DIR` and `study --out DIR` replaced DIR/<controller>/ wholesale: a user's DIR/bst/notes.txt
    and DIR/bst/mycode/ were deleted. A directory the tool did not write is refused, and left as it is."""
    bst = tmp_path / "bst"
    (bst / "mycode").mkdir(parents=True)
    (bst / "notes.txt").write_text("mine")
    (bst / "mycode" / "law.py").write_text("# mine")
    args = ("--controller", "bst", "--no-record") if command == "run" else ("--quiet",)
    r = main_cli(command, PAPER, "--out", tmp_path, "--set", "horizon=0.2", *args)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: {bst}: holds the ") and "which stc-mujoco did not write" in r.stderr
    assert (bst / "notes.txt").read_text() == "mine" and (bst / "mycode" / "law.py").read_text() == "# mine"
    assert sorted(p.name for p in bst.iterdir()) == ["mycode", "notes.txt"]


def test_a_run_directory_the_tool_wrote_is_replaced_and_one_of_before_too(tmp_path):
    """Its own directories (the manifest, or the files a run directory had before there was one) are replaced."""
    old = tmp_path / "fl"
    old.mkdir()
    for name in ("trace.csv", "metrics.json", "fl.rrd"):  # as an earlier version wrote it
        (old / name).write_text("old")
    r = main_cli("run", PAPER, "--controller", "fl", "--out", tmp_path, "--set", "horizon=0.2", "--no-record")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in old.iterdir()) == [MANIFEST, "metrics.json", "trace.csv"]
    r = main_cli("run", PAPER, "--controller", "fl", "--out", tmp_path, "--set", "horizon=0.2")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in old.iterdir()) == [MANIFEST, "fl.rrd", "metrics.json", "trace.csv"]


def test_a_stray_directory_in_a_run_directory_is_refused_not_replaced(tmp_path):
    (tmp_path / "bst" / "metrics.json").mkdir(parents=True)
    (tmp_path / "bst" / "metrics.json" / "inside").write_text("mine")
    r = main_cli("run", PAPER, "--controller", "bst", "--out", tmp_path, "--set", "horizon=0.2", "--no-record")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "holds the directory 'metrics.json', which stc-mujoco did not write" in r.stderr
    assert (tmp_path / "bst" / "metrics.json" / "inside").read_text() == "mine"


@pytest.mark.parametrize("blocker", ["compare.rrd", "bst"])
def test_run_with_something_in_the_way_fails_in_one_line(tmp_path, blocker):
    path = tmp_path / blocker
    path.mkdir() if blocker != "bst" else path.write_text("a file")
    r = main_cli("run", PAPER, "--controller", "bst", "--controller", "fl", "--out", tmp_path, "--set", "horizon=0.2")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.stderr.startswith(f"error: {tmp_path}") and "cannot write" in r.stderr and "Traceback" not in r.stderr


def test_a_sweep_results_file_in_the_way_fails_in_one_line(tmp_path):
    (tmp_path / "out" / "results.sqlite").mkdir(parents=True)
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {PAPER}\nset: {{horizon: 0.2}}\ncontrollers: [bst]\naxes: {{pole_mass: [0.1]}}\n")
    r = main_cli("sweep", sweep, "--out", tmp_path / "out", "--quiet")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "results.sqlite: cannot write" in r.stderr, r.stderr


def test_one_writer_per_output_directory(tmp_path):
    with OutputLock(tmp_path):
        with pytest.raises(ConfigError, match=rf"^{tmp_path}: in use by process {os.getpid()} "):
            with OutputLock(tmp_path):
                pass
    with OutputLock(tmp_path):  # released: free again
        pass


def test_a_second_sweep_on_the_same_directory_is_refused_while_the_first_runs(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {PAPER}\nset: {{horizon: 2}}\ncontrollers: all\naxes: {{pole_mass: [0.1, 0.2, 0.3]}}\n")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    first = subprocess.Popen(
        [sys.executable, "-m", "stc_mujoco", "sweep", sweep, "--out", out, "--quiet", "--workers", "1"],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not (out / "results.sqlite").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        second = main_cli("sweep", sweep, "--out", out, "--quiet")
        assert second.returncode == 2, second.stderr
        assert second.stderr.startswith(f"error: {out}: in use by process {first.pid} ")
        assert second.stderr.count("\n") == 1
    finally:
        first.kill()
        first.wait()


def _session(sid: int) -> list[int]:
    """Pids of the live (not zombie) processes of session `sid`."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == sid and fields[0] != "Z":
                out.append(int(d.name))
    return out


_STARTED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def _no_process_left():
    """Every command a test started, and its session, is gone after the test, whatever it asserted."""
    yield
    while _STARTED:
        proc = _STARTED.pop()
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def _start(*args, cwd=None) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "stc_mujoco", *map(str, args)],
        env=env,
        cwd=cwd,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _STARTED.append(proc)
    return proc


def _gone(sid: int) -> bool:
    deadline = time.monotonic() + 10
    while _session(sid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return _session(sid) == []


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_killed_study_leaves_no_process_behind(tmp_path, sig):
    """SIGTERM (as `docker stop` sends) is handled like Ctrl-C: one line, exit 143, no orphans; it was
    exit 143 with about 70 lines of the workers' BrokenPipeError tracebacks and a "leaked semaphore"."""
    proc = _start("study", PAPER, "--out", tmp_path, "--set", "horizon=2", "--quiet")
    deadline = time.monotonic() + 60
    while len(pool_workers(proc.pid)) < 2 and time.monotonic() < deadline:  # the study's pool is at work
        time.sleep(0.05)
    assert len(pool_workers(proc.pid)) >= 2
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGTERM:
        assert proc.returncode == 143 and err == "terminated\n", err
    assert _gone(proc.pid)
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp") or ".stage-" in p.name]


def _stored(db) -> int:
    import sqlite3

    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as conn:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.Error:
        return 0


def _long_sweep(tmp_path) -> Path:
    sweep = tmp_path / "long.yaml"
    sweep.write_text(
        f"base: {PAPER}\nset: {{horizon: 2}}\ncontrollers: all\nbatch: 1\naxes: {{pole_mass: [0.1, 0.15, 0.2, 0.25]}}\n"
    )
    return sweep


def _wait_for_rows(proc, db, n=1):
    deadline = time.monotonic() + 120
    while _stored(db) < n and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None and _stored(db) >= n


def test_a_sweep_worker_killed_stops_the_sweep_in_one_line_and_resume_continues(tmp_path):
    """kill -9 of one worker (as the OOM killer or a segfault would) made the sweep wait forever."""
    sweep, out = _long_sweep(tmp_path), tmp_path / "out"
    db = out / "results.sqlite"
    proc = _start("sweep", sweep, "--out", out, "--quiet", "--workers", "2", "--engine", "numpy")
    _wait_for_rows(proc, db)
    victim = pool_workers(proc.pid)[0]
    os.kill(victim, signal.SIGKILL)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 10, "it should stop within seconds"
    assert proc.returncode == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    kept = _stored(db)
    assert err.startswith(f"error: a worker process (pid {victim}) was killed by SIGKILL (by hand, or by the out-")
    assert re.search(r"(while it ran run \d+ \([\w-]+\)|, between tasks): ", err), err  # busy or idle when killed
    assert err.endswith(f": {kept} of 44 runs are in {db}; continue with --resume\n")
    assert _gone(proc.pid)
    r = main_cli("sweep", sweep, "--out", out, "--quiet", "--resume", "--engine", "numpy")
    assert r.returncode == 0, r.stderr
    assert _stored(db) == 44


BAD_WORKERS = {
    "os._exit": ("os._exit(3)", "a worker process (pid {pid}) exited with code 3 while it ran run 1 ({name}:mine)"),
    "sys.exit": ("sys.exit(0)", "controller {name}:mine: its law called sys.exit(0): user code must return"),
    "KeyboardInterrupt": ("raise KeyboardInterrupt", "controller {name}:mine: its law raised KeyboardInterrupt"),
}


@pytest.mark.parametrize("case", list(BAD_WORKERS))
def test_a_law_that_ends_its_worker_stops_the_sweep_in_one_line(tmp_path, case):
    """A law calling sys.exit, os._exit or raising KeyboardInterrupt in a `--workers 2` sweep: it hung."""
    body, message = BAD_WORKERS[case]
    name = f"lab_{case.replace('.', '_')}"
    (tmp_path / f"{name}.py").write_text(
        "import os, sys\nfrom stc_mujoco.control.controllers import define\n\n"
        "def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):\n"
        f"    if x1 > 0.3:\n        {body}\n"
        "    return 20.0 * (xd - x1) + 5.0 * (xd_dot - x2), z\n\nmine = define(law)\n"
    )
    (tmp_path / "base.yaml").write_text("horizon: 0.2\ncontrollers: [bst]\n")
    (tmp_path / "s.yaml").write_text(
        f"base: base.yaml\ncontrollers: ['{name}:mine']\nbatch: 1\naxes: {{initial.theta: [0.1, 0.5, 0.12, 0.14]}}\n"
    )
    t0 = time.monotonic()
    r = cli("sweep", "s.yaml", "--out", "out", "--quiet", "--workers", "2", cwd=tmp_path, timeout=120)
    assert time.monotonic() - t0 < 60
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    expected = re.escape(message.format(name=name, pid="PID")).replace("PID", r"\d+")
    assert re.match("error: " + expected, r.stderr), r.stderr
    assert _stored(tmp_path / "out" / "results.sqlite") <= 3


def test_a_study_worker_killed_stops_the_study_in_one_line(tmp_path):
    proc = _start("study", PAPER, "--out", tmp_path, "--set", "horizon=2", "--quiet")
    deadline = time.monotonic() + 60
    while len(pool_workers(proc.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # at work on a job
    victim = pool_workers(proc.pid)[0]
    os.kill(victim, signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"error: a worker process (pid {victim}) was killed by SIGKILL") and (
        "while it ran the job" in err or err.endswith(", between tasks\n")
    )
    assert _gone(proc.pid)


@pytest.mark.parametrize("command", ["sweep", "run"])
def test_sigterm_is_handled_like_ctrl_c(tmp_path, command):
    """SIGTERM to the command alone (`docker stop`): one line, exit 143, nothing half-written, no orphans."""
    out = tmp_path / "out"
    if command == "sweep":
        proc = _start("sweep", _long_sweep(tmp_path), "--out", out, "--quiet", "--workers", "2")
        _wait_for_rows(proc, out / "results.sqlite")
    else:
        proc = _start("run", PAPER, "--controller", "all", "--out", out, "--set", "horizon=5")
        deadline = time.monotonic() + 60
        while not list(out.glob("*/trace.csv")) and time.monotonic() < deadline:
            time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    if command == "sweep":
        kept = _stored(out / "results.sqlite")
        assert err == f"terminated: {kept} of 44 runs are in {out / 'results.sqlite'}; continue with --resume\n"
    else:
        assert err.splitlines()[-1] == "terminated" and "Traceback" not in err, err
    assert _gone(proc.pid)
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp") or ".stage-" in p.name]


def _tiny_sweep(tmp_path, name="s"):
    sweep = tmp_path / f"{name}.yaml"
    sweep.write_text(f"base: {PAPER}\nset: {{horizon: 0.1}}\ncontrollers: [bst]\naxes: {{pole_mass: [0.1]}}\n")
    return sweep


def _tiny_tune(tmp_path, name="t"):
    tune = tmp_path / f"{name}.yaml"
    tune.write_text(
        f"base: {PAPER}\nset: {{horizon: 0.1}}\ncontrollers: {{bst: {{c1: {{low: 1, high: 10}}}}}}\n"
        "plants: {axes: {pole_mass: [x1]}}\nbudget: 1\nparallel: 1\n"
    )
    return tune


@pytest.mark.parametrize("command", ["sweep", "tune"])
@pytest.mark.parametrize("where", ["a file", "a dangling link", "read-only", "/proc/self"])
def test_an_output_directory_that_cannot_be_one_is_one_line(tmp_path, command, where):
    """`tune`/`sweep --out` at a file, a dangling symlink, a read-only directory, /proc/self: tracebacks;
    `tune --out /` was accepted."""
    path = {"a file": tmp_path / "f", "a dangling link": tmp_path / "link", "read-only": tmp_path / "ro" / "out"}.get(
        where, Path(where)
    )
    if where == "a file":
        path.write_text("mine")
    elif where == "a dangling link":
        path.symlink_to(tmp_path / "nowhere")
    elif where == "read-only":
        path.parent.mkdir()
        path.parent.chmod(0o500)
    spec = (_tiny_sweep if command == "sweep" else _tiny_tune)(tmp_path)
    try:
        if where == "read-only" and os.geteuid() == 0:  # root writes anywhere: a read-only filesystem instead
            path = Path("/proc/sys/out")
        r = main_cli(command, spec, "--out", path, "--quiet")
    finally:
        if where == "read-only":
            (tmp_path / "ro").chmod(0o700)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith(f"error: {path}"), r.stderr
    assert not (tmp_path / "nowhere").exists() and (where != "a file" or path.read_text() == "mine")


def test_the_filesystem_root_is_never_an_output_directory(tmp_path):
    """`tune --out /` was accepted (it wrote tune.sqlite and the rest into /). Checked without the command
    line, so that this test, run on code that accepts it, writes nothing there."""
    from stc_mujoco.outputs.lock import check_output

    (tmp_path / "to-root").symlink_to("/")
    for path in ("/", tmp_path / "to-root", tmp_path / ".." / ".." / ".." / ".." / ".." / ".."):
        with pytest.raises(OutputError, match=r": is the filesystem's root: choose an output directory of its own$"):
            check_output(path)
    assert check_output(tmp_path / "fine") == tmp_path / "fine"


@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_a_name_too_long_for_a_directory_is_one_line(tmp_path, command):
    spec = (_tiny_sweep if command == "sweep" else _tiny_tune)(tmp_path)
    spec.write_text(f"name: {'n' * 300}\n" + spec.read_text())
    r = cli(command, spec, "--quiet", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert f"{spec}: name: expected at most 100 letters, digits" in r.stderr
    spec.with_name("ok.yaml").write_text(spec.read_text().split("\n", 1)[1])
    r = cli(command, spec.with_name("ok.yaml"), "--quiet", "--out", tmp_path / ("d" * 300), cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "more than the 255 a file name may have" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([spec.name, "ok.yaml"])


def test_a_sigterm_inside_a_pydantic_serializer_is_the_same_one_line(monkeypatch, capsys):
    """pydantic-core wraps an interrupt raised in a serializer's Python code (the study's records have
    some) in a PydanticSerializationError: the command still ends with `terminated`, exit 143."""
    import os

    from pydantic import BaseModel, model_serializer

    from stc_mujoco import cli

    class Dumped(BaseModel):
        a: int = 1

        @model_serializer(mode="wrap")
        def _record(self, handler, info):
            os.kill(os.getpid(), signal.SIGTERM)  # delivered at the next bytecode: inside the serializer
            for _ in range(1000):
                pass
            return handler(self)

    from stc_mujoco.cli import commands

    monkeypatch.setattr(commands, "check", lambda args: Dumped().model_dump(mode="json") and 0)
    assert cli.main(["check", str(PAPER)]) == 143
    assert capsys.readouterr().err == "terminated\n"
