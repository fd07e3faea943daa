"""Where a tune's trials are simulated: this process, local worker processes, or a Dask cluster.

A trial is one `sweeps.execute.Task` (one controller with the trial's gains, every run of
the plant set) and `sweeps.execute.run_batch` simulates it: the same function and the
same workers as a sweep's batches. Workers only simulate and send the metrics back; the
coordinator alone asks the sampler, scores and writes the optuna database.

Every executor has `submit(task)` (returns at once) and `next()` (blocks for the next
finished task, in completion order); the coordinator decides what is asked next, so the
trials do not depend on which executor ran them or in which order they finished.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import uuid

from stc_mujoco.parallel import NotStarted, ProcessPool, WorkerLost, cores
from stc_mujoco.sweeps import execute


class Here:
    """`workers = 1`: each task in this process, every core stepping MuJoCo (engine threads)."""

    def __init__(self):
        self._queue: collections.deque = collections.deque()

    def submit(self, task: execute.Task) -> None:
        self._queue.append(task)

    def next(self) -> execute.BatchResult:
        return execute.run_batch(self._queue.popleft(), threads=cores())

    def close(self) -> None:
        self._queue.clear()


class Local:
    """`workers` local processes (`parallel.ProcessPool`), `cores // workers` engine threads each."""

    def __init__(self, workers: int):
        self.threads = max(1, cores() // workers)
        self._pool = ProcessPool(workers, preload=("stc_mujoco.sim.engine", "stc_mujoco.sim.native"))
        self._futures: dict[cf.Future, execute.Task] = {}

    def submit(self, task: execute.Task) -> None:
        self._futures[self._pool.submit(execute.run_batch, task, self.threads)] = task

    def next(self) -> execute.BatchResult:
        done, _ = cf.wait(self._futures, return_when=cf.FIRST_COMPLETED)
        fut = min(done, key=lambda f: isinstance(f.exception(), NotStarted))  # a worker's death before its fallout
        task = self._futures.pop(fut)
        try:
            return fut.result()
        except NotStarted:
            raise
        except WorkerLost as exc:
            raise WorkerLost(f"{exc} while it ran {task.name}") from None

    def close(self) -> None:
        self._pool.close()


class Dask:
    """The workers of a Dask cluster (`sweeps.execute.connect`), one rollout thread per task; a lost
    worker, or a cluster with none left, is a `WorkerLost` naming the trial (`sweeps.execute.Watch`)."""

    def __init__(self, client):
        self.client = client
        self._tag = uuid.uuid4().hex[:12]
        self._tasks: dict[str, execute.Task] = {}  # future key -> task
        self._futures: dict[str, object] = {}  # future key -> future, not yet returned
        self._watch = execute.Watch(client, self._tasks)

    def submit(self, task: execute.Task) -> None:
        fut = execute.submit(self.client, task, f"stc-tune-{self._tag}-trial-{task.batch}")
        self._tasks[fut.key] = task
        self._futures[fut.key] = fut

    def next(self) -> execute.BatchResult:
        while True:
            done, _ = self._watch.wait(set(self._futures.values()))
            if done:
                fut = next(iter(done))
                del self._futures[fut.key]
                return execute.result(fut, self._tasks[fut.key], self._watch, frozenset(self._futures))

    def close(self) -> None:
        try:
            self.client.cancel(list(self._futures.values()))
        except Exception:  # the scheduler is gone
            pass


def executor(*, workers: int | None, client, most: int):
    """The executor for `workers` local processes (None: one per core) or the Dask `client`;
    never more processes than `most` tasks can be in flight at once."""
    if client is not None:
        return Dask(client)
    n = min(workers or cores(), max(1, most))
    return Here() if n == 1 else Local(n)
