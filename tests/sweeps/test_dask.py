"""A Dask scheduler that is not there, not Dask, or goes away: one line, in bounded time, rows kept."""

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
from helpers import PAPER, ROOT, cli

from stc_mujoco.config import ParameterError
from stc_mujoco.sweeps import execute

pytest.importorskip("distributed")


@pytest.fixture
def silent_port():
    """A TCP port where something listens and never answers (tried for 300 s before: it hung)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    held = []
    threading.Thread(target=lambda: [held.append(srv.accept()[0]) for _ in iter(int, 1)], daemon=True).start()
    yield srv.getsockname()[1]
    srv.close()


def test_a_silent_server_is_refused_within_the_connect_timeout(silent_port, monkeypatch):
    monkeypatch.setattr(execute, "CONNECT_TIMEOUT", 1.0)
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match=r"no answer within 1 s: is something else listening there\?"):
        execute.connect(f"tcp://127.0.0.1:{silent_port}")
    assert time.monotonic() - t0 <= 1.0 + 0.2


@pytest.mark.parametrize(
    "address, message",
    [
        ("", "expected an address such as tcp://HOST:PORT (got '')"),
        ("udp://127.0.0.1:8786", "expected the scheme tcp:// or tls:// (got 'udp://127.0.0.1:8786')"),
        ("tcp://127.0.0.1:99999", "expected a port from 1 to 65535 (got 'tcp://127.0.0.1:99999')"),
    ],
)
def test_bad_addresses_are_refused_at_once(address, message):
    with pytest.raises(ParameterError) as err:
        execute.connect(address)
    assert err.value.message == message


def test_ipv6_addresses_are_understood():
    assert execute.parse_address("tcp://[::1]:8786") == ("tcp", "::1", 8786)
    assert execute.parse_address("127.0.0.1:8786") == ("tcp", "127.0.0.1", 8786)
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match="cannot connect to a Dask scheduler"):  # nothing there: refused at once
        execute.connect("tcp://[::1]:1")
    assert time.monotonic() - t0 < 1.0


def test_an_empty_scheduler_does_not_silently_run_locally(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {PAPER}\nset: {{horizon: 0.2}}\ncontrollers: [bst]\naxes: {{pole_mass: [0.1]}}\n")
    r = cli("sweep", sweep, "--out", tmp_path / "out", "--scheduler", "")
    assert (
        r.returncode == 2 and r.stderr == "error: --scheduler: expected an address such as tcp://HOST:PORT (got '')\n"
    )
    assert not (tmp_path / "out").exists()


def _stored(db) -> int:
    import sqlite3

    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as conn:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.Error:
        return 0


def test_a_scheduler_killed_mid_sweep_ends_in_one_line_and_keeps_the_rows(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    sched = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--dashboard-address",
            ":0",
            "--no-show",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    worker = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_worker",
            f"tcp://127.0.0.1:{port}",
            "--nthreads",
            "1",
            "--nworkers",
            "1",
            "--no-dashboard",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        sweep = tmp_path / "s.yaml"
        sweep.write_text(
            f"base: {PAPER}\nset: {{horizon: 5}}\ncontrollers: all\nbatch: 1\n"
            "axes: {pole_mass: [0.1, 0.12, 0.14, 0.16, 0.18, 0.2]}\n"
        )
        out = tmp_path / "out"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:  # wait for the scheduler to answer
            try:
                execute.close(execute.connect(f"tcp://127.0.0.1:{port}"))
                break
            except ParameterError:
                time.sleep(0.3)
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "stc_mujoco",
                "sweep",
                sweep,
                "--out",
                out,
                "--quiet",
                "--scheduler",
                f"tcp://127.0.0.1:{port}",
            ],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        while _stored(out / "results.sqlite") < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(sched.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 2, err
        assert err.count("\n") == 1 and "Traceback" not in err
        assert "went away" in err or "lost the work" in err
        assert "continue with --resume" in err
        assert 1 <= _stored(out / "results.sqlite") < 66  # what was stored before the scheduler died is kept
    finally:
        for p in (sched, worker):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()


# --- a real local cluster: the engine every task carries, workers that die, a module a worker lacks ----------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A Dask scheduler and workers in processes of their own (as `dask scheduler` and `dask worker` run)."""

    def __init__(self, workers: int = 1, *, nanny: bool = True, env: dict | None = None):
        self.env = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
        port = _free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        self.procs = [
            self._start(
                "distributed.cli.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--dashboard-address",
                ":0",
                "--no-show",
            )
        ]
        self.workers = [
            self._start(
                "distributed.cli.dask_worker",
                self.address,
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                *(() if nanny else ("--no-nanny",)),
            )
            for _ in range(workers)
        ]
        self.procs += self.workers
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:  # the scheduler answers and every worker has joined
            try:
                client = execute.connect(self.address)
            except ParameterError:
                time.sleep(0.3)
                continue
            try:
                if len(client.scheduler_info()["workers"]) == workers:
                    break
            finally:
                execute.close(client)
            time.sleep(0.3)

    def _start(self, module, *args):
        return subprocess.Popen(
            [sys.executable, "-m", module, *args],
            env=self.env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )

    def close(self):
        for p in self.procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()


@pytest.fixture
def cluster():
    made = []

    def make(*args, **kw) -> Cluster:
        made.append(Cluster(*args, **kw))
        return made[-1]

    yield make
    for c in made:
        c.close()


def _rows(db) -> list[dict]:
    from stc_mujoco.sweeps.store import read_rows

    return read_rows(db)


def test_the_engine_travels_with_every_task_to_the_dask_workers(cluster, tmp_path):
    """`--engine numpy` never reached the Dask workers (an environment variable the workers did not have)."""
    c = cluster(2)
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {PAPER}\nset: {{horizon: 0.3}}\ncontrollers: [bst, fl]\naxes: {{pole_mass: [0.1, 0.2]}}\n")
    for engine in ("numpy", "native"):
        out = tmp_path / engine
        r = cli("sweep", sweep, "--out", out, "--quiet", "--scheduler", c.address, "--engine", engine)
        assert r.returncode == 0, r.stderr
        assert {row["engine"] for row in _rows(out / "results.sqlite")} == {engine}


def test_the_last_dask_worker_gone_stops_the_sweep_in_one_line_and_resume_continues(cluster, tmp_path):
    """The last Dask worker gone: the sweep waited forever. Now it stops within seconds, rows kept."""
    c = cluster(1, nanny=False)
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        f"base: {PAPER}\nset: {{horizon: 3}}\ncontrollers: all\nbatch: 1\naxes: {{pole_mass: [0.1, 0.15, 0.2]}}\n"
    )
    out = tmp_path / "out"
    db = out / "results.sqlite"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "stc_mujoco", "sweep", sweep, "--out", out, "--quiet", "--scheduler", c.address],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    c.procs.append(proc)  # killed with the cluster, whatever the test asserts
    deadline = time.monotonic() + 120
    while _stored(db) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None
    os.killpg(c.workers[0].pid, signal.SIGKILL)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 20
    assert proc.returncode == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert "went away while it ran" in err or "has had no worker for" in err, err
    kept = _stored(db)
    assert 1 <= kept < 33 and err.endswith(f": {kept} of 33 runs are in {db}; continue with --resume\n")
    r = cli("sweep", sweep, "--out", out, "--quiet", "--resume")  # on this machine's processes instead
    assert r.returncode == 0, r.stderr
    assert _stored(db) == 33


def test_a_result_lost_with_its_worker_before_it_is_fetched_is_one_line_not_a_wait(cluster):
    """A finished task's result lives on its worker: that worker killed after the task finished and before
    the result was fetched, Dask computes it again, and with no worker left `fut.result()` waited forever
    (the test above timed out one run in three). Now the cluster is watched while the result is fetched."""
    from stc_mujoco.config import Study
    from stc_mujoco.physics.analytic import Params
    from stc_mujoco.sim.engine import Run

    c = cluster(1, nanny=False)
    client = execute.connect(c.address)
    try:
        study = Study(horizon=0.01)
        task = execute.Task(0, study, "bst", (Params.of(study.controller_model),), (0,), (Run(),))
        fut = execute.submit(client, task, "stc-test-lost-result")
        deadline = time.monotonic() + 60
        while not fut.done() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert fut.done() and fut.status == "finished"
        os.killpg(c.workers[0].pid, signal.SIGKILL)
        c.workers[0].wait(timeout=10)
        t0 = time.monotonic()
        with pytest.raises(execute.WorkerLost, match=f"no worker for {execute.NO_WORKER_GRACE:g} s"):
            execute.result(fut, task, execute.Watch(client, {fut.key: task}))
        assert time.monotonic() - t0 < execute.NO_WORKER_GRACE + 10
    finally:
        execute.close(client)


def test_a_law_that_kills_its_dask_worker_stops_the_sweep_in_one_line(cluster, tmp_path):
    """A law calling os._exit on a Dask worker (its nanny restarts it, and Dask reruns the task there)."""
    c = cluster(1)
    (tmp_path / "lab_exit.py").write_text(
        "import os\nfrom stc_mujoco.control.controllers import define\n\n"
        "def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):\n"
        "    if x1 > 0.3:\n        os._exit(3)\n"
        "    return 20.0 * (xd - x1) + 5.0 * (xd_dot - x2), z\n\nmine = define(law)\n"
    )
    (tmp_path / "base.yaml").write_text("horizon: 0.2\ncontrollers: [bst]\n")
    (tmp_path / "s.yaml").write_text(
        "base: base.yaml\ncontrollers: ['lab_exit:mine']\nbatch: 1\naxes: {initial.theta: [0.1, 0.5, 0.12]}\n"
    )
    t0 = time.monotonic()
    r = cli("sweep", "s.yaml", "--out", "out", "--quiet", "--scheduler", c.address, cwd=tmp_path, timeout=120)
    assert time.monotonic() - t0 < 60
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    # seen at once (the worker's address gone), or once Dask gave up rerunning it (its nanny restarts it)
    seen = r"went away while it (ran|had) (run \d \(lab_exit:mine\), )?run 1 \(lab_exit:mine\)"
    rerun = r"the Dask workers that ran run 1 \(lab_exit:mine\) died each time \(KilledWorker\)"
    assert re.search(f"{seen}|{rerun}", r.stderr), r.stderr
    assert "continue with --resume" in r.stderr


def test_a_module_a_dask_worker_cannot_import_is_one_line(cluster, tmp_path):
    """A user's module that imports on this machine but not on the worker (a dependency missing there)."""
    c = cluster(1, env={"STC_TEST_ON_A_WORKER": "1"})
    (tmp_path / "lab_dep.py").write_text(
        "import os\nif os.environ.get('STC_TEST_ON_A_WORKER'):\n    import a_dependency_only_this_machine_has\n"
        "from stc_mujoco.control.controllers import define\n\n"
        "def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):\n    return 20.0 * (xd - x1), z\n\nmine = define(law)\n"
    )
    (tmp_path / "base.yaml").write_text("horizon: 0.2\ncontrollers: [bst]\n")
    (tmp_path / "s.yaml").write_text("base: base.yaml\ncontrollers: ['lab_dep:mine']\naxes: {pole_mass: [0.1]}\n")
    r = cli("sweep", "s.yaml", "--out", "out", "--quiet", "--scheduler", c.address, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith(
        "error: lab_dep:mine: cannot import 'lab_dep' (ModuleNotFoundError: No module named "
        "'a_dependency_only_this_machine_has') (the worker process "
    ), r.stderr
