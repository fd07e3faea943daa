"""`stc-mujoco study`: every figure, table and the report of the paper from one study file.

`run_study` runs the jobs of the plan (`study.plan`) in a pool of worker processes (one
per core):

- every controller of the study on the MuJoCo plant, each written to its run directory
  `OUT/NAME/{trace.csv, metrics.json, NAME.rrd}` by `study.runs.run_controllers`;
- every controller on the analytical plant (metrics only: the controllers share one
  batch, one row each: a `controllers.Bank`);
- the control-period sweep beyond the paper (`SWEEP_CONTROLLERS` x `CONTROL_PERIODS`,
  horizon min(study horizon, `SWEEP_HORIZON`), one MuJoCo batch per period);
- the analyses beyond the paper of `study.analyses` (actuator lag, sampling accuracy, matched
  disturbances, equal effort, erratum 6's gain condition, the rail), each a few batches;
- the open-loop orbits of Figure 2 (MuJoCo) against their analytical level sets, and
  the MuJoCo-vs-Eq. 2.2 acceleration check;

then the figures (`outputs.figures`, `outputs.lag_figures`, `outputs.beyond_figures`), `compare.rrd`, the tables and
`report.md` (`study.write`: findings, then the report model, then Markdown). Each job is a typed record: the function a worker runs, its
arguments (or how to build them once the results it needs are in), the result key it
provides and the step that stores its value. Tables and report hold no wall time: two runs
with the same arguments write byte-identical tables and report.

The engine (`native` or `numpy`) is an argument of every simulating job (the analyses'
batches get it where their function takes an `engine`). A worker that dies stops the study
within seconds with one line naming the job it ran (`parallel.WorkerLost`); Ctrl-C and
SIGTERM stop it with the pool's workers, and every file written is whole. A run directory
the tool did not write is refused before any job starts.
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import re
import shutil
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, replace
from pathlib import Path

from stc_mujoco.analysis.orbits import open_loop_orbits
from stc_mujoco.config import SHIPPED, ConfigError, Study
from stc_mujoco.control import controllers
from stc_mujoco.control.registry import slug
from stc_mujoco.outputs import style
from stc_mujoco.outputs.lock import OutputLock, ensure_writable
from stc_mujoco.outputs.progress import Progress
from stc_mujoco.outputs.textio import check_replaceable, write_text
from stc_mujoco.parallel import NotStarted, ProcessPool, WorkerLost, check_workers, cores
from stc_mujoco.physics.validate import TOLERANCE, check_accelerations, model_form
from stc_mujoco.resolve import paper
from stc_mujoco.sim.engine import check_engine, runs_of, simulate
from stc_mujoco.study import analyses, write
from stc_mujoco.study.plan import VALIDATE_SAMPLES, plan_figures, sweep_periods, sweep_setup, sweep_study
from stc_mujoco.study.results import StudyResults
from stc_mujoco.study.runs import RUN_FILES, config_text, recording_options, run_controllers

REPO = Path(__file__).resolve().parents[2]  # the checkout, when the package runs from one
DEFAULT_OUT = Path("out/study")  # the paper's study; another study writes to out/studies/<name>


def default_out(study: Study) -> Path:
    """Where `stc-mujoco study` writes without `--out`: out/study for the paper's study (`name: paper`),
    out/studies/<name> for any other, so a second study never replaces the paper's outputs."""
    if study.name == "paper":
        return DEFAULT_OUT
    safe = re.sub(r"[^\w.-]+", "-", study.name).strip(".-") or "study"  # one folder, never above out/studies
    return Path("out") / "studies" / safe


PAPER_STUDY = (SHIPPED / "paper.yaml").resolve()  # package data; `studies/paper.yaml` of a checkout links to it
DOCS = REPO / "docs"
# Files `make study` copies into docs/ for the README (see `refreshes_docs`).
DOCS_FILES = ("fig10_tracking_comparison.png", "table6.md")
# Modules the fork server imports once for every worker (not rerun: it starts threads at import).
PRELOAD = (
    "stc_mujoco.sim.engine",
    "stc_mujoco.sim.native",
    "stc_mujoco.study.runs",
    "stc_mujoco.physics.validate",
    "stc_mujoco.outputs.figures",
    "stc_mujoco.outputs.lag_figures",
    "stc_mujoco.outputs.beyond_figures",
    "stc_mujoco.study.analyses",
)


# --- worker tasks (top level: they are pickled to the pool) --------------------------------


def simulate_metrics(
    study: Study, names: list[str], *, plant: str = "analytic", threads: int | None = None, engine: str = "native"
) -> dict[str, dict]:
    """Metrics of each controller in `names` on `plant`: one engine batch, one row each
    (a `controllers.Bank`), no traces kept. One batch is ~4x cheaper than separate runs on
    the analytical plant and ~25 % on MuJoCo, with the same numbers."""
    ctrls = [controllers.of_study(n, study) for n in names]
    run = replace(runs_of(study)[0], keep_trace=False)
    bank = controllers.Bank(tuple(ctrls))
    results = simulate(study, bank, [run] * len(ctrls), plant=plant, threads=threads, engine=engine)
    return {n: r.metrics for n, r in zip(names, results)}


def _task_mujoco(study: Study, name: str, out: Path, engine: str = "native"):
    return run_controllers(study, [name], out=out, plant="mujoco", record=True, quiet=True, engine=engine)[0].result


def _task_analytic(study: Study, names: list[str], engine: str = "native"):
    try:
        return simulate_metrics(study, names, plant="analytic", engine=engine)
    except ConfigError as exc:  # e.g. dry friction: the analytical plant has none
        return str(exc)


def _task_sweep(study: Study, names: list[str], engine: str = "native"):
    """Metrics of each controller at the study's control period, on this process's thread only."""
    return simulate_metrics(study, names, plant="mujoco", threads=1, engine=engine)


def _task_validate(samples: int, study: Study):
    return check_accelerations(samples=samples), TOLERANCE, model_form(study, samples=samples)


def _task_figure(draw: Callable, path: Path, data: dict, options=None, title: str | None = None):
    """Draw one figure of the plan in the formats of `options` (`style.FigureOptions`), with
    the plan's `title` unless `options.titles` is False; the names of the files written."""
    options = options or style.DEFAULT
    with style.using(options, title=title):
        draw(path, **data)
    return ", ".join(p.name for p in options.paths(path))


def _with_figure_options(jobs: list, res: StudyResults, options) -> list:
    """The figure jobs of `jobs` given `options` and their plan's title (other jobs as they are)."""
    titles = {p.filename: p.title for p in res.figures}
    for job in jobs:
        if job.fn is _task_figure and job.build is not None:
            name = job.key[1]
            title = titles.get(name)
            job.build = lambda r, build=job.build, title=title: (*build(r), options, title)
            if not options.is_default:
                job.label = "wrote " + ", ".join(p.name for p in options.paths(name))
    return jobs


def _relink_report(out: Path, res: StudyResults, options) -> None:
    """Point report.md's figure links at the primary format when it is not PNG (the plan's
    file names are the PNG names); nothing changes with PNG first."""
    if options.primary_suffix == ".png" or not (out / "report.md").is_file():
        return
    text = (out / "report.md").read_text()
    for p in res.figures:
        new = options.primary(p.filename).name
        text = text.replace(f"]({p.filename})", f"]({new})").replace(f"`{p.filename}`", f"`{new}`")
    write_text(out / "report.md", text)


def _task_compare(path: Path, traces: dict, metrics: dict, study: Study):
    from stc_mujoco.outputs.recording import write_comparison  # rerun: imported where a recording is written

    write_comparison(
        path,
        traces,
        pole_half_length=study.plant.pole_half_length,
        metrics=metrics,
        config_text=config_text(study),
        **recording_options(study),
    )
    return path.name


# --- store steps -----------------------------------------------------------------------------


def _store_mujoco(name: str):
    def store(res: StudyResults, value) -> None:
        res.mujoco[name] = value

    return store


def _store_analytic(res: StudyResults, value) -> None:
    if isinstance(value, str):
        res.analytic_note = value
    else:
        res.analytic.update(value)


def _store_sweep(period: float):
    def store(res: StudyResults, value) -> None:
        for name, metrics in value.items():
            res.sweep[(name, period)] = metrics

    return store


def _store_orbits(res: StudyResults, value) -> None:
    res.orbits = value


def _store_validate(res: StudyResults, value) -> None:
    res.accel, res.accel_tolerance, res.model_form = value


def _store_nothing(res: StudyResults, value) -> None:
    pass


def _store_beyond(key: tuple):
    def store(res: StudyResults, value) -> None:
        order = [b.key for b in res.beyond_setup.batches] if res.beyond_setup is not None else []
        analyses.merge(res.beyond, key, value, parts=res.beyond_parts, order=order)

    return store


@dataclass
class Job:
    """One unit of work for the pool.

    `key` is the result it provides (others wait for it), `store` puts its value into the
    results. A job with `needs` is built (`build(results) -> args`) once those keys are in.
    `simulation` jobs are the ones the tables and the report need.
    """

    label: str
    fn: Callable
    key: Hashable
    store: Callable[[StudyResults, object], None]
    args: tuple = ()
    needs: tuple = ()
    build: Callable[[StudyResults], tuple] | None = None
    simulation: bool = True
    first: bool = False  # goes to the front of the queue when ready (the slowest figure)


def _with_engine(fn: Callable, engine: str):
    """`fn` with its `engine` keyword set (a picklable partial)."""
    return functools.partial(fn, engine=engine)


def plan_jobs(res: StudyResults, out: Path, engine: str = "native") -> list[Job]:
    """Every job of the study, longest first among those ready at the start; `engine` runs every
    simulation (each analysis' batch function takes it as its `engine` keyword)."""
    study, names, setup = res.study, res.names, res.sweep_setup
    periods = sweep_periods(setup)

    def sweep_job(i: int) -> Job:
        c = setup.periods[i]
        return Job(
            f"control period {c * 1e3:g} ms: {', '.join(setup.controllers)}",
            _task_sweep,
            ("sweep", c),
            _store_sweep(c),
            (sweep_study(study, setup, i), list(setup.controllers), engine),
        )

    jobs = [
        Job(
            f"analytical plant: {len(names)} controllers",
            _task_analytic,
            ("analytic",),
            _store_analytic,
            (study, names, engine),
        )
    ]
    # beyond the paper (`study.analyses`), longest first: they are most of the study's simulation
    jobs += [
        Job(b.label, _with_engine(b.fn, engine), b.key, _store_beyond(b.key), b.args) for b in res.beyond_setup.batches
    ]
    jobs += [sweep_job(i) for i in periods if setup.periods[i] < 1e-3]
    jobs += [Job(f"MuJoCo: {n}", _task_mujoco, ("mujoco", n), _store_mujoco(n), (study, n, out, engine)) for n in names]
    jobs += [
        Job("Figure 2 open-loop orbits", open_loop_orbits, ("orbits",), _store_orbits, (study,)),
        Job(
            f"model check, {VALIDATE_SAMPLES} samples per parameter set",
            _task_validate,
            ("validate",),
            _store_validate,
            (VALIDATE_SAMPLES, study),
        ),
    ]
    jobs += [sweep_job(i) for i in periods if setup.periods[i] >= 1e-3]
    for plan in res.figures:
        if plan.drawn:
            fig = plan.figure
            jobs.append(
                Job(
                    f"wrote {fig.filename}",
                    _task_figure,
                    ("figure", fig.filename),
                    _store_nothing,
                    needs=fig.keys(res),
                    simulation=False,
                    first=fig.filename == "table3_laws.png",
                    build=lambda r, fig=fig: (fig.draw, out / fig.filename, fig.data(r)),
                )
            )
    jobs.append(
        Job(
            "wrote compare.rrd",
            _task_compare,
            ("compare",),
            _store_nothing,
            needs=tuple(("mujoco", n) for n in names),
            simulation=False,
            build=lambda r: (
                out / "compare.rrd",
                {slug(n): r.mujoco[n].trace for n in names},
                {slug(n): r.mujoco[n].metrics for n in names},
                study,
            ),
        )
    )
    return jobs


def run_study(
    study: Study,
    *,
    out: Path,
    source: str = "",
    overrides=(),
    quiet: bool = False,
    workers: int | None = None,
    figures=None,
    engine: str = "native",
) -> StudyResults:
    """Simulate, draw and write everything of the study under `out` (see the module docstring).

    `figures` (`outputs.style.FigureOptions`, default PNG at 150 dpi with titles) gives the
    formats, resolution and titles of the figures; `engine` runs every simulation.

    Jobs go to the pool in plan order, at most one per worker at a time, so a figure starts
    as soon as its runs are in and a worker is free; the tables and the report are written
    as soon as every simulation is in.
    """
    check_workers(workers)
    check_engine(engine)
    out = ensure_writable(Path(out))
    for name in study.controllers:  # a run directory the tool did not write is refused before any work
        check_replaceable(out / slug(name), RUN_FILES)
    workers = workers or cores()
    res = StudyResults(study, source, tuple(overrides), accel_samples=VALIDATE_SAMPLES)
    res.sweep_setup = sweep_setup(study)
    res.beyond_setup = analyses.setup(study)
    res.figures = plan_figures(study, res.sweep_setup, res.beyond_setup)
    figures = figures or style.DEFAULT
    jobs = _with_figure_options(plan_jobs(res, out, engine), res, figures)
    ready = [j for j in jobs if not j.needs]
    waiting = [j for j in jobs if j.needs]
    sim_keys = {j.key for j in jobs if j.simulation}
    progress = Progress(len(jobs), label=f"study {study.name}", unit="jobs", enabled=not quiet)
    t0 = time.perf_counter()
    n_sweep = sum(1 for j in jobs if j.key[0] == "sweep") * len(res.sweep_setup.controllers)
    progress.write(
        f"study {study.name!r}: {len(res.names)} controllers on MuJoCo and on the analytical plant, "
        f"{n_sweep} control-period runs, {len(res.beyond_setup.batches)} batches beyond the paper, "
        f"{sum(1 for j in jobs if not j.simulation) - 1} figures, "
        f"{workers} worker processes -> {out}"
    )
    have: set = set()
    written = False
    try:
        with OutputLock(out), ProcessPool(workers, preload=PRELOAD) as pool:
            running: dict[cf.Future, Job] = {}
            while ready or waiting or running:
                for job in [j for j in waiting if all(k in have for k in j.needs)]:
                    waiting.remove(job)
                    job.args = job.build(res)
                    ready.insert(0, job) if job.first else ready.append(job)
                while ready and len(running) < workers:
                    job = ready.pop(0)
                    running[pool.submit(job.fn, *job.args)] = job
                if not written and sim_keys <= have:
                    write.write_all(res, out)  # the tables and the report need every run, not the figures
                    written = True
                    continue
                if not running:
                    raise RuntimeError(f"study: jobs wait for results that never come: {[j.label for j in waiting]}")
                done, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: isinstance(f.exception(), NotStarted)):
                    job = running.pop(fut)
                    try:
                        value = fut.result()
                    except NotStarted:
                        raise
                    except WorkerLost as exc:
                        raise WorkerLost(f"{exc} while it ran the job {job.label!r}") from None
                    job.store(res, value)
                    have.add(job.key)
                    label = job.label
                    if job.key[0] == "mujoco" and res.mujoco[job.key[1]].fell is not None:
                        label += f", fell at {res.mujoco[job.key[1]].fell:g} s"
                    progress.advance(1, note=label)
                    progress.write(f"[{progress.done:>2}/{progress.total}] {label} ({time.perf_counter() - t0:.1f} s)")
    finally:
        progress.close()
    if not written:
        write.write_all(res, out)
    _relink_report(out, res, figures)
    return res


def in_checkout() -> bool:
    """Does the package run from the repository's checkout (an editable install), not an installed copy?
    Only a checkout has docs/ to refresh: an installed package never writes beside itself."""
    return (REPO / "pyproject.toml").is_file() and DOCS.is_dir() and PAPER_STUDY.parents[1] == REPO / "stc_mujoco"


def is_paper_study(study: Study) -> bool:
    """Whether `study` runs the paper's study unmodified: every field as `Study()` resolved (which
    `studies/paper.yaml` spells out), its name and description aside."""
    words = {"name": "", "description": ""}
    return {**study.model_dump(), **words} == {**paper().model_dump(), **words}


def refreshes_docs(study: Study, out: str | Path) -> bool:
    """True when `make study` should refresh docs/: in a checkout, the paper's study unmodified (not
    only its file: an edit of `studies/paper.yaml` or a `--set` that changes it refreshes nothing),
    written to the default output directory of the checkout."""
    return in_checkout() and is_paper_study(study) and Path(out).resolve() == (REPO / DEFAULT_OUT).resolve()


def refresh_docs(out: Path) -> list[str]:
    """Copy `DOCS_FILES` from the study output `out` into the repository's docs/; the names copied."""
    DOCS.mkdir(exist_ok=True)
    copied = []
    for name in DOCS_FILES:
        if (out / name).exists():
            shutil.copyfile(out / name, DOCS / name)
            copied.append(name)
    return copied
