"""Execution of sweep batches: in this process, on a local process pool, or on a Dask cluster.

A `Task` is one batch for the engine: one controller, its runs. `run_batch` simulates it
and returns the metrics; it is the only function that runs on workers, and workers
never write anything: the coordinator stores what comes back. Each executor is a
generator of `BatchResult` in completion order; closing it (or Ctrl-C) stops the workers.

Local: `workers` processes each simulate one batch at a time with
`threads = cores // workers` engine threads; `workers = 1` runs in this process with
every core as engine threads. The default (`layout`) depends on the engine:

- every batch on the native engine: this process, every core a thread. The compiled loop
  releases the GIL for a whole chunk, so threads share the cores as processes would, and no
  pool starts (its fork server, imports and numba cache load, about 2 s), and no core idles
  at the end while the other finishes the last batch. Measured (`make sweep`, 539 runs of
  10 s, while the machine was loaded): 56.0 s of simulation in-process against 61.5 s on two
  processes, 69.9 s against 75.8 s in all;
- else (the numpy engine, a user's controller): one process per core. There the controller
  and the bookkeeping are Python and numpy every control period, which threads cannot share
  (the GIL): two processes of one thread 31 runs/s, one process of two threads 15.6 runs/s.

The Dask tasks use one thread each.

Every task carries what it needs, explicitly: the engine (`native` or `numpy`; what ran is
recorded in each row), the study (whose `roots` say where a user's `module:attribute` is
looked for) and the fingerprint of the user's code it was planned with. A worker that dies
(a local process killed, out of memory, a law calling `os._exit`; a Dask worker lost, or
the last one gone) stops the run within seconds with one `WorkerLost` line naming the
task in flight; what was stored stays stored.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import re
import time
import uuid
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from stc_mujoco.config import ConfigError, ParameterError, Study
from stc_mujoco.control import controllers
from stc_mujoco.control.registry import UnknownController
from stc_mujoco.parallel import NotStarted, ProcessPool, WorkerLost, cores
from stc_mujoco.physics.analytic import Params
from stc_mujoco.sim.engine import Run, simulate

CONNECT_TIMEOUT = 5.0  # s, to reach a Dask scheduler (every failure to connect is reported within it)
POLL = 0.5  # s between looks at a Dask cluster's workers while waiting for results
NO_WORKER_GRACE = 5.0  # s a Dask cluster may have no worker at all before the run stops
SCHEMES = ("tcp", "tls")
_LOGGERS = ("distributed", "distributed.client", "distributed.comm", "distributed.core", "distributed.batched")
_ADDRESS = re.compile(
    r"^(?:(?P<scheme>[a-z][a-z0-9+.-]*)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+):(?P<port>\d{1,5})$"
)


@dataclass(frozen=True)
class Task:
    """One batch: the study (timing, reference, gains), a controller name, the model it assumes in each run,
    the runs, the engine that runs them, what the batch is called in a message, and the fingerprints
    of the user's code it was planned with (`control.plugins.fingerprint`; empty for built-ins)."""

    batch: int
    study: Study
    controller: str
    models: tuple[Params, ...]  # one per run (the same but along controller_model axes)
    run_ids: tuple[int, ...]
    runs: tuple[Run, ...]
    engine: str = "native"
    label: str = ""  # e.g. "batch 3 (bst, runs 12-15)"
    code: tuple[tuple[str, str], ...] = ()  # (reference, sha256) of the user's controller

    @property
    def name(self) -> str:
        return self.label or f"batch {self.batch} ({self.controller})"


@dataclass(frozen=True)
class BatchResult:
    """What a worker sends back: the metrics dict of each run (in run_ids order, with the `engine` that ran
    it) and the batch wall time (s)."""

    batch: int
    run_ids: tuple[int, ...]
    metrics: tuple[dict, ...]
    wall: float


def controller_of(task: Task):
    """The task's controller: one, or a `Bank` where the runs assume different models."""
    gains = task.study.gains.of(task.controller)
    code = dict(task.code)
    made = {
        m: controllers.make(task.controller, gains, model=m, roots=task.study.roots, code=code)
        for m in set(task.models)
    }
    return made[task.models[0]] if len(made) == 1 else controllers.Bank(tuple(made[m] for m in task.models))


def run_batch(task: Task, threads: int | None = 1) -> BatchResult:
    """Simulate one batch with `threads` engine threads (None: all cores). A controller this process
    cannot make (a user's module missing here, or other source than planned) is a one-line ConfigError
    naming the process."""
    try:
        ctrl = controller_of(task)
    except UnknownController as exc:
        import socket

        where = f"the worker process {os.getpid()} on {socket.gethostname()}"
        raise ConfigError(f"{task.controller}: {exc.message} ({where}, running {task.name})") from None
    t0 = time.perf_counter()
    results = simulate(task.study, ctrl, list(task.runs), threads=threads, engine=task.engine)
    metrics = tuple({**r.metrics, "engine": r.engine} for r in results)  # which closed loop ran it
    return BatchResult(task.batch, task.run_ids, metrics, time.perf_counter() - t0)


# --- local -------------------------------------------------------------------------------------


def layout(tasks: list[Task], workers: int | None = None) -> tuple[int, int]:
    """(processes, engine threads per process) of a local run: `workers` processes if given, else
    see the module docstring (this process where every batch runs native, else one per core)."""
    n = cores()
    if workers is None:
        workers = 1 if all(_compiled(t) for t in tasks) else n
    workers = min(workers, max(1, len(tasks)))
    return workers, n if workers == 1 else max(1, n // workers)


def _compiled(task: Task) -> bool:
    """Whether the native engine runs this batch (the task asks for it, and `native.unsupported` agrees)."""
    if task.engine != "native":
        return False
    from stc_mujoco.sim import native  # numba: imported (and the loop loaded) where a batch runs compiled

    return native.unsupported(controller_of(task), list(task.runs), "mujoco") is None


def local(tasks: Iterable[Task], *, workers: int | None = None) -> Iterator[BatchResult]:
    """Results of `tasks` on local processes (`layout`: one of them this one, or one per core)."""
    tasks = list(tasks)
    workers, threads = layout(tasks, workers)
    if workers == 1:
        for task in tasks:
            yield run_batch(task, threads=threads)
        return
    with ProcessPool(workers, preload=("stc_mujoco.sim.engine", "stc_mujoco.sim.native")) as pool:
        futures = {pool.submit(run_batch, t, threads): t for t in tasks}
        for fut in cf.as_completed(futures):
            try:
                yield fut.result()
            except NotStarted:  # the worker's death itself came first (as_completed keeps the order)
                raise
            except WorkerLost as exc:
                raise WorkerLost(f"{exc} while it ran {futures[fut].name}") from None


# --- Dask -------------------------------------------------------------------------------------


def parse_address(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of `tcp://HOST:PORT`, `tls://HOST:PORT`, `HOST:PORT` (tcp) or `tcp://[::1]:PORT`."""
    m = _ADDRESS.match(address or "")
    if not m:
        raise ParameterError("scheduler", f"expected an address such as tcp://HOST:PORT (got {address!r})")
    scheme = m["scheme"] or "tcp"
    if scheme not in SCHEMES:
        raise ParameterError("scheduler", f"expected the scheme tcp:// or tls:// (got {address!r})")
    port = int(m["port"])
    if not 0 < port < 65536:
        raise ParameterError("scheduler", f"expected a port from 1 to 65535 (got {address!r})")
    return scheme, m["host"].strip("[]"), port


def connect(address: str):
    """A `distributed.Client` on the scheduler at `address`, or a one-line ParameterError within
    `CONNECT_TIMEOUT` s: a bad address, no dask, nothing listening, or something there that is
    not a Dask scheduler (probed with Dask's own `identity` request before any Client exists, so
    a failed attempt leaves no half-made Client behind to complain when it is collected)."""
    import asyncio
    import logging
    import socket

    scheme, host, port = parse_address(address)
    try:
        from distributed import Client
        from distributed.comm import connect as comm_connect
    except ImportError:
        raise ParameterError("scheduler", "needs the dask extra: pip install -e '.[dask]'") from None
    url = f"{scheme}://{'[' + host + ']' if ':' in host else host}:{port}"
    fail = lambda why: ParameterError("scheduler", f"cannot connect to a Dask scheduler ({why})", value=address)
    t0 = time.monotonic()
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT).close()  # refused: at once, not in 5 s
    except OSError as exc:
        raise fail(exc.strerror or type(exc).__name__) from None

    async def identity():
        comm = await comm_connect(url, timeout=CONNECT_TIMEOUT)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            comm.abort()

    # Dask logs its reconnection attempts and a lost scheduler as tracebacks on stderr: while a
    # sweep talks to the cluster its loggers are silenced, and what matters is said in one line.
    quiet = [logging.getLogger(n) for n in _LOGGERS]
    levels = [q.level for q in quiet]
    for q in quiet:
        q.setLevel(logging.CRITICAL)
    ok = False
    try:
        left = max(0.1, CONNECT_TIMEOUT - (time.monotonic() - t0) - 0.3)
        try:
            who = asyncio.run(asyncio.wait_for(identity(), left))
        except (asyncio.TimeoutError, TimeoutError):
            raise fail(f"no answer within {CONNECT_TIMEOUT:g} s: is something else listening there?") from None
        except Exception:  # a comm error, garbage from another server
            raise fail("something else answered: not a Dask scheduler") from None
        if not isinstance(who, dict) or who.get("type") != "Scheduler":
            raise fail("something else answered: not a Dask scheduler")
        try:
            client = Client(url, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except Exception as exc:
            raise fail((str(exc).splitlines() or [type(exc).__name__])[0]) from None
        client._stc_log_levels = levels  # restored by `close`
        client.loop.asyncio_loop.set_exception_handler(_quiet_abandoned_gather)
        ok = True
        return client
    finally:
        if not ok:
            for q, level in zip(quiet, levels):
                q.setLevel(level)


class SchedulerLost(ConfigError):
    """The Dask scheduler (or the connection to it) went away during a sweep; stored rows are kept."""


def _quiet_abandoned_gather(loop, context) -> None:
    """The client's event loop's exception handler: `result` waits in steps (`fut.result(timeout=POLL)`), and a
    step that times out leaves the gather's waiters behind, which end with distributed's AllExit once the
    sweep cancels its futures; asyncio would print that as "Task exception was never retrieved" with a
    traceback on stderr. Everything else goes to asyncio's own handler."""
    if type(context.get("exception")).__name__ == "AllExit":
        return
    loop.default_exception_handler(context)


def close(client) -> None:
    """Close `client` quietly and in bounded time, even when its scheduler is gone."""
    import logging

    try:
        client.close(timeout=2)
    except Exception:  # the scheduler is gone: nothing to release there
        pass
    for name, level in zip(_LOGGERS, getattr(client, "_stc_log_levels", ())):
        logging.getLogger(name).setLevel(level)


def on_dask(client, tasks: Iterable[Task]) -> Iterator[BatchResult]:
    """Results of `tasks` on the cluster of `client`; one task per batch, one rollout thread each."""
    tag = uuid.uuid4().hex[:12]
    futures = {}
    for t in tasks:
        fut = submit(client, t, f"stc-sweep-{tag}-batch-{t.batch}")
        futures[fut.key] = (fut, t)
    watch = Watch(client, {k: t for k, (_f, t) in futures.items()})
    try:
        pending = {f for f, _t in futures.values()}
        while pending:
            done, pending = watch.wait(pending)
            for fut in done:
                yield result(fut, futures[fut.key][1], watch, frozenset(f.key for f in pending))
    finally:
        try:
            client.cancel([f for f, _t in futures.values()])
        except Exception:  # the scheduler is gone
            pass


def submit(client, task: Task, key: str):
    """`run_batch(task, 1)` on the cluster, under `key`."""
    try:
        return client.submit(run_batch, task, 1, pure=False, key=key)
    except (OSError, TimeoutError) as exc:
        raise SchedulerLost(f"the Dask scheduler went away ({type(exc).__name__})") from None


def result(fut, task: Task, watch: Watch, others: frozenset = frozenset()) -> BatchResult:
    """The finished `fut`'s result; a cluster that lost it is one line naming `task`. A result lives on the
    worker that computed it: a worker killed after finishing, before the result is fetched, sends the task
    back to be computed again, and `fut.result()` would wait for a worker forever where none is left. So the
    wait is in steps of `POLL` s, the cluster looked at (`watch.look`) between them for the keys `others` of
    the tasks not finished yet (a worker gone with one of them is named by it; `fut`'s own task finished, and
    Dask computes it again where a worker is left)."""
    while True:
        try:
            return fut.result(timeout=POLL)
        except TimeoutError:  # not fetched yet: is there still a cluster to compute it?
            watch.look(others)  # WorkerLost after NO_WORKER_GRACE s with no worker; SchedulerLost
        except OSError as exc:  # CommClosedError is an OSError
            raise SchedulerLost(f"the Dask scheduler went away ({type(exc).__name__})") from None
        except Exception as exc:
            if type(exc).__name__ == "KilledWorker":
                raise WorkerLost(f"the Dask workers that ran {task.name} died each time (KilledWorker)") from None
            if type(exc).__module__.startswith("distributed"):  # FutureCancelledError, ...: the cluster lost it
                raise SchedulerLost(f"the Dask cluster lost the work ({type(exc).__name__})") from None
            raise


class Watch:
    """Waits for Dask futures while watching the cluster's workers: a worker that goes away while it
    runs one of our tasks, or a cluster left with no worker for `NO_WORKER_GRACE` s, is a `WorkerLost`
    naming the task in flight (Dask would otherwise wait for a worker forever, or rerun the task
    on the next worker until every one has died)."""

    def __init__(self, client, tasks: dict):
        self.client, self.tasks = client, tasks  # future key -> Task
        self.running: dict[str, set] = {}  # worker address -> our keys it was processing, at the last look
        self.empty_since: float | None = None

    def wait(self, pending: set) -> tuple[set, set]:
        """(done, not done) after at most `POLL` s; raises WorkerLost or SchedulerLost (see the class)."""
        deadline = time.monotonic() + POLL
        while True:
            done = {f for f in pending if f.done()}  # the client's own view, kept current by its event loop
            if done or time.monotonic() >= deadline:
                break
            time.sleep(0.01)
        rest = set(pending) - done
        if not done:
            self.look({f.key for f in rest})
        return done, rest

    def look(self, pending: set) -> None:
        """Compare the cluster's workers with the last look; `pending`: the keys not yet finished."""
        try:
            processing = self.client.processing()
        except (OSError, TimeoutError) as exc:
            raise SchedulerLost(f"the Dask scheduler went away ({type(exc).__name__})") from None
        ours = {w: {k for k in keys if k in self.tasks} for w, keys in processing.items()}
        for worker, keys in self.running.items():
            lost = sorted(k for k in keys if k in pending)
            if lost and worker not in processing:
                names = ", ".join(self.tasks[k].name for k in lost)
                held = f"while it ran {names}" if len(lost) == 1 else f"while it had {names} in hand"
                raise WorkerLost(f"the Dask worker {worker} went away {held}")
        self.running = ours
        if processing:
            self.empty_since = None
        elif self.empty_since is None:
            self.empty_since = time.monotonic()
        elif time.monotonic() - self.empty_since > NO_WORKER_GRACE:
            raise WorkerLost(f"the Dask cluster has had no worker for {NO_WORKER_GRACE:g} s")
