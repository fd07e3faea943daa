"""Running a sweep: its batches on local processes or a Dask cluster, into the results store.

`run` executes the batches of a `plan.Plan` not yet stored (`execute`), inserts each
finished batch in one transaction (`store.Store`), and at the end exports results.csv
and writes the summary and the figures (`summary`, `figures`). A sweep stopped at any
moment (Ctrl-C, SIGTERM, a kill, a dead worker) and rerun with `resume=True` simulates only
the missing batches: batches are fixed by the expansion and the engine's result for a run
does not depend on its batch or thread count, so the rows equal those of an uninterrupted
run (wall time aside). The database records the fingerprint of every user controller's
source; a resume with other code is refused (it would mix two laws in one table).

Every column of the results table is defined once (`COLUMNS`, then one per axis, then
one per metric): its name, its SQLite type and how its value is read from a finished run.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stc_mujoco.analysis.metrics import METRIC_KEYS
from stc_mujoco.config import ParameterError
from stc_mujoco.control import plugins
from stc_mujoco.outputs import progress as estimates
from stc_mujoco.outputs.lock import OutputLock, check_output, ensure_writable
from stc_mujoco.outputs.progress import Progress
from stc_mujoco.outputs.textio import short
from stc_mujoco.parallel import WorkerLost, check_workers
from stc_mujoco.physics import analytic
from stc_mujoco.sim.engine import check_engine
from stc_mujoco.sweeps import execute, summary
from stc_mujoco.sweeps.plan import Plan, SweepRun
from stc_mujoco.sweeps.store import Store


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: `stored` of `total` runs are in `db`, and resuming continues from there."""

    def __init__(self, stored: int, total: int, db: Path):
        super().__init__(stored, total, db)
        self.stored, self.total, self.db = stored, total, db


@dataclass(frozen=True)
class Finished:
    """One finished run as a row is made of it: the plan, the run, its metrics and its batch."""

    plan: Plan
    run: SweepRun
    metrics: dict
    batch: int
    wall: float  # s, the run's share of its batch's wall time


@dataclass(frozen=True)
class Column:
    """A column of the results table: name, SQLite type, and its value for a finished run."""

    name: str
    sqltype: str
    value: Callable[[Finished], Any]


COLUMNS = (
    Column("run_id", "INTEGER PRIMARY KEY", lambda f: f.run.run_id),  # position in the expanded sweep
    Column("sweep", "TEXT NOT NULL", lambda f: f.plan.name),
    Column("controller", "TEXT NOT NULL", lambda f: f.run.controller),
    Column("batch", "INTEGER NOT NULL", lambda f: f.batch),
    Column("point", "INTEGER NOT NULL", lambda f: f.run.point),  # index of the axis values
    Column("repeat", "INTEGER NOT NULL", lambda f: f.run.repeat),
    Column("seed", "INTEGER NOT NULL", lambda f: f.run.seed),
)
WALL = Column("wall", "REAL", lambda f: f.wall)  # s: the batch's wall time divided by its runs
FELL_REASON = Column("fell_reason", "TEXT", lambda f: f.metrics.get("fell_reason"))  # sim.falls.REASONS, NULL: ran
ENGINE = Column("engine", "TEXT", lambda f: f.metrics.get("engine"))  # the closed loop that ran it: native or numpy
MODEL_FIELDS = tuple((field, symbol) for symbol, field in analytic.SYMBOLS.items())


def columns(plan: Plan) -> list[Column]:
    """Every column of the results table, in order: `COLUMNS`, one per axis (its dotted path;
    NULL = no force limit), the controller model of the run, every metric of `metrics.METRIC_KEYS`
    (fell: fall time in s, NULL = did not fall), `FELL_REASON`, `ENGINE` and `WALL`."""
    axes = [Column(a.column, "", lambda f, i=i: f.plan.points[f.run.point][i]) for i, a in enumerate(plan.axes)]
    swept = {a.column for a in plan.axes}
    model = [  # what the controller assumed in the run (an axis column already says it where it is swept)
        Column(f"controller_model.{field}", "REAL", lambda f, attr=attr: getattr(f.run.model, attr))
        for field, attr in MODEL_FIELDS
        if f"controller_model.{field}" not in swept
    ]
    metrics = [Column(k, "INTEGER" if k == "samples" else "REAL", lambda f, k=k: f.metrics[k]) for k in METRIC_KEYS]
    return [*COLUMNS, *axes, *model, *metrics, FELL_REASON, ENGINE, WALL]


def default_out(plan: Plan) -> Path:
    """out/sweeps/<name>, relative to the working directory."""
    return Path("out") / "sweeps" / plan.name


def run(
    plan: Plan,
    *,
    out: Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = False,
    figures=None,
    engine: str = "native",
    yes: bool = False,
) -> Path:
    """Run every pending batch of `plan` into `out/results.sqlite`, then write CSV, summary and figures
    (`figures`: `outputs.style.FigureOptions`, default PNG at 150 dpi with titles). `engine` runs
    every batch (`native` or `numpy`; each row records the one that ran it).

    Checks come first (the arguments, the output directory, an existing database of another
    sweep or of other code, the scheduler, the estimate: a sweep of more than an hour or 2 GB
    needs `yes`), so bad input stops before anything is simulated or written. Returns the
    output directory.
    """
    check_workers(workers)
    check_engine(engine)
    if scheduler is not None and workers is not None:
        raise ParameterError("workers", "not used with a scheduler (the Dask workers run the batches)")
    out = check_output(out)
    db = out / "results.sqlite"
    cols = columns(plan)
    code = plugins.code_digests(plan.controllers, plan.study.roots)
    Store.inspect(db, digest=plan.digest, name=plan.name, source=str(plan.source), code=code if resume else None)
    tasks = _tasks(plan, engine, code, Store.stored(db) if resume else set())
    where = None if scheduler is not None else execute.layout(tasks, workers)
    pending = sum(len(t.run_ids) for t in tasks)
    guess = estimate(plan, pending, layout=where, engine=engine)
    guess.check(yes)
    client = execute.connect(scheduler) if scheduler is not None else None
    try:
        with OutputLock(out):
            existing = Store.inspect(
                db, digest=plan.digest, name=plan.name, source=str(plan.source), code=code if resume else None
            )
            ensure_writable(out)
            if existing and not resume:
                print(
                    f"note: {db}: replacing the {existing} earlier runs of this sweep (resume keeps them)",
                    file=sys.stderr,
                )
            if not quiet and pending:
                print(guess.line(), file=sys.stderr)
            rows, pending, wall = _execute(
                plan, cols, db, client, tasks, code, workers=workers, resume=resume, quiet=quiet
            )
            result = summary.write(out, plan, rows, figures=figures)
    finally:
        if client is not None:
            execute.close(client)
    if not quiet:
        rate = f", {pending / wall:.1f} runs/s" if pending and wall > 0 else ""
        print(f"sweep {plan.name}: {len(plan.runs)} runs ({pending} simulated in {wall:.1f} s{rate}) -> {out}")
        for name in plan.controllers:
            c = result["controllers"][name]
            print(
                f"  {name:<15} tracks {c['tracking']:>5}/{c['runs']:<5} ({100 * c['success_rate']:5.1f} %)  "
                f"falls {c['falls']:>5}  median mse {short(c['median_mse'])} rad^2"
            )
        print(f"  -> {out / 'summary.md'}")
    return out


def estimate(plan: Plan, pending: int, *, layout: tuple[int, int] | None, engine: str = "native"):
    """What a sweep will take (`outputs.progress.Estimate`): how many runs, how long each, about how
    long in all, where. `layout`: (processes, threads each) of a local run (`execute.layout`), None
    on Dask (at one worker's pace)."""
    steps = plan.study.ticks * plan.study.substeps
    dask = layout is None
    processes, threads = layout or (1, 1)
    if dask:
        where = "on the Dask cluster at one worker's pace"
    elif processes == 1:
        where = f"in this process on {threads} thread{'s' if threads > 1 else ''}"
    else:
        where = f"on {processes} worker processes"
    own = any(":" in c for c in plan.controllers)
    seconds = estimates.simulation_seconds(pending * steps, "numpy" if own else engine, processes * threads)
    what = (
        f"sweep {plan.name}: {pending:,} of {len(plan.runs):,} runs to simulate, {plan.study.horizon:g} s each "
        f"({steps:,} physics steps)"
    )
    return estimates.Estimate(what, seconds, len(plan.runs) * estimates.ROW_BYTES, where)


def _tasks(plan: Plan, engine: str, code: dict, done: set[int]) -> list[execute.Task]:
    """The engine tasks of the batches not (wholly) in `done`."""
    return [_task(plan, i, engine, code) for i, batch in enumerate(plan.batches) if not set(batch) <= done]


def _execute(plan: Plan, cols, db: Path, client, tasks, code: dict, *, workers, resume: bool, quiet: bool):
    """Simulate the batches not yet in `db`, one transaction per batch; (every row, runs simulated, wall s)."""
    store = Store.open(db, columns=[(c.name, c.sqltype) for c in cols], meta=_meta(plan, code), fresh=not resume)
    try:
        done = store.done()
        tasks = [t for t in tasks if not set(t.run_ids) <= done]
        pending = sum(len(t.run_ids) - len(set(t.run_ids) & done) for t in tasks)
        t0 = time.perf_counter()
        progress = Progress(
            len(plan.runs), done=len(plan.runs) - pending, label=plan.name, enabled=not quiet and pending > 0
        )
        try:
            stream = execute.on_dask(client, tasks) if client is not None else execute.local(tasks, workers=workers)
            try:
                for res in stream:
                    rows = _rows(plan, cols, res, done)
                    store.insert(rows)
                    progress.advance(len(rows))
            finally:
                stream.close()
        except KeyboardInterrupt:
            raise Interrupted(store.count(), len(plan.runs), db) from None
        except (execute.SchedulerLost, WorkerLost) as exc:
            raise type(exc)(
                f"{exc}: {store.count()} of {len(plan.runs)} runs are in {db}; continue with --resume"
            ) from None
        finally:
            progress.close()
        wall = time.perf_counter() - t0
        store.export_csv(db.parent / "results.csv")
        return store.rows(), pending, wall
    finally:
        store.close()


def _task(plan: Plan, index: int, engine: str = "native", code: dict | None = None) -> execute.Task:
    """The engine task of batch `index`: one controller, its runs in run-id order, the engine."""
    runs = [plan.runs[i] for i in plan.batches[index]]
    ids = plan.batches[index]
    controller = runs[0].controller
    return execute.Task(
        batch=index,
        study=plan.study,
        controller=controller,
        models=tuple(r.model for r in runs),
        run_ids=ids,
        runs=tuple(r.run for r in runs),
        engine=engine,
        label=f"batch {index} ({controller}, runs {ids[0]}-{ids[-1]})"
        if len(ids) > 1
        else f"run {ids[0]} ({controller})",
        code=((controller, code[controller]),) if code and controller in code else (),
    )


def _rows(plan: Plan, cols: list[Column], res: execute.BatchResult, done: set[int]) -> list[tuple]:
    """Database rows of one finished batch (run ids already stored are left out)."""
    share = res.wall / max(1, len(res.run_ids))
    return [
        tuple(c.value(Finished(plan, plan.runs[run_id], metrics, res.batch, share)) for c in cols)
        for run_id, metrics in zip(res.run_ids, res.metrics)
        if run_id not in done
    ]


def _meta(plan: Plan, code: dict) -> dict:
    return {
        "name": plan.name,
        "digest": plan.digest,
        "source": str(plan.source),
        "runs": str(len(plan.runs)),
        "definition": json.dumps(plan.definition(), sort_keys=True, allow_nan=False),
        "code": json.dumps(code, sort_keys=True),  # reference -> sha256 of its source (`plugins.fingerprint`)
    }
