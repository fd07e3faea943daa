"""Running a tune: one optuna study per controller in one SQLite database, asked and told here.

The coordinator (this process) owns the database: it asks each controller's study for a
trial (`Study.ask` with the candidate's fixed distributions), sends the trial to a worker
as one batch of the engine over the plant set (`tune.workers`), scores what comes back
(`Plan.score`) and tells the study. Workers never touch the database.

Trials go in generations of `parallel` per controller: the trials of a generation are all
asked before any of them is told, and told in trial order once all are back. Each ask uses
a sampler seeded from (seed, controller, slot), where slot is the trial's place in the
controller's sequence. So what a trial samples depends only on the trials before its
generation (and, with TPE's constant liar, on the ones asked before it in its own
generation), never on timing: one process, `--workers N` and a Dask cluster give the
same trials.

Resume: a database is only ever reopened by the tune with the same digest (`database.inspect`).
Trials a killed coordinator left RUNNING with every parameter stored are evaluated again
with those parameters and told (the engine is deterministic, so they get the values they
would have got); a trial killed before its parameters were all stored is marked FAIL and
its slot asked again. The run ends when every controller has `budget` COMPLETE trials; a
resumed run gives the trials of an uninterrupted one (see README: what is reproducible).

The database (one SQLite file, checked before it is used, its errors one line naming it) is
`tune.database`.

A trial is identified by its slot (its place in the controller's sequence, from 0), which
is the same after any number of kills and resumes; optuna's own trial number is not (a
trial killed while it was asked is marked FAIL and takes a number).
"""

from __future__ import annotations

import hashlib
import itertools
import sys
import time
from pathlib import Path

from stc_mujoco.config import ParameterError
from stc_mujoco.control import plugins
from stc_mujoco.outputs import progress as estimates
from stc_mujoco.outputs.lock import OutputLock, check_output, ensure_writable
from stc_mujoco.outputs.progress import Progress
from stc_mujoco.outputs.textio import short
from stc_mujoco.parallel import WorkerLost, check_workers, cores
from stc_mujoco.sim.engine import check_engine
from stc_mujoco.sweeps import execute
from stc_mujoco.tune import database, summary
from stc_mujoco.tune import workers as executors
from stc_mujoco.tune.gains import Candidate
from stc_mujoco.tune.plan import Plan, Score


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a tune: `done` of `total` trials are in `db`, and resuming continues from there."""

    def __init__(self, done: int, total: int, db: Path):
        super().__init__(done, total, db)
        self.done, self.total, self.db = done, total, db


def default_out(plan: Plan) -> Path:
    """out/tune/<name>, relative to the working directory."""
    return Path("out") / "tune" / plan.name


def run(
    plan: Plan,
    *,
    out: Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = False,
    engine: str = "native",
    yes: bool = False,
) -> dict:
    """Tune every controller of `plan` into `out/tune.sqlite`, then write the summary, the tuned
    study files and the figures. Returns the summary (`tune.summary.summarize`). `engine` runs
    every trial (`native` or `numpy`).

    Checks come first (the arguments, the output directory, a database of another tune or of
    other code, the scheduler, the estimate: a tune of more than an hour needs `yes`), so bad
    input stops before anything is simulated or written.
    """
    check_workers(workers)
    check_engine(engine)
    if scheduler is not None and workers is not None:
        raise ParameterError("workers", "not used with a scheduler (the Dask workers run the trials)")
    out = check_output(out)
    db = out / database.DB
    code = plugins.code_digests(plan.controllers, plan.study.roots)
    existing = database.inspect(db, plan, code=code if resume else None)
    guess = estimate(plan, (existing or 0) if resume else 0, workers=None if scheduler else workers, engine=engine)
    guess.check(yes)
    client = execute.connect(scheduler) if scheduler is not None else None
    try:
        with OutputLock(out):
            existing = database.inspect(db, plan, code=code if resume else None)
            ensure_writable(out)
            if existing and not resume:
                print(
                    f"note: {db}: replacing the {existing} earlier trials of this tune (resume keeps them)",
                    file=sys.stderr,
                )
            if not resume:
                database.remove(db)
            if not quiet:
                print(guess.line(), file=sys.stderr)
            storage = database.storage(db)
            try:
                with database.errors(db):
                    streams = [Stream(plan, c, storage, code) for c in plan.candidates]
                    t0 = time.perf_counter()
                    simulated = _optimise(
                        plan, streams, client, workers=workers, db=db, quiet=quiet, engine=engine, code=code
                    )
                    wall = time.perf_counter() - t0
                    results = {s.candidate.name: s.results() for s in streams}
            finally:
                storage.engine.dispose()  # closes the connections: the WAL is checkpointed into the database
            try:
                result = summary.write(out, plan, results)
            except KeyboardInterrupt:  # every trial is stored: a resume only writes the outputs
                raise Interrupted(database.stored(db, plan), plan.budget * len(streams), db) from None
    finally:
        if client is not None:
            execute.close(client)
    if not quiet:
        _report(plan, result, out, simulated, wall)
    return result


def estimate(plan: Plan, stored: int, *, workers: int | None, engine: str = "native"):
    """What the tune will take (`outputs.progress.Estimate`): the trials left, each a batch of the
    plant set, with every controller's default gains once; on `workers` processes (None: every core,
    or the Dask cluster at one worker's pace)."""
    left = max(0, plan.budget * len(plan.candidates) - stored) + len(plan.candidates)
    steps = left * len(plan.runs) * plan.study.ticks * plan.study.substeps
    own = any(":" in c for c in plan.controllers)
    n = workers or cores()
    seconds = estimates.simulation_seconds(steps, "numpy" if own else engine, n)
    what = (
        f"tune {plan.name}: {left - len(plan.candidates):,} trials to simulate ({len(plan.candidates)} controllers x "
        f"{plan.budget} trials, each {len(plan.runs)} runs of {plan.study.horizon:g} s)"
    )
    return estimates.Estimate(what, seconds, left * estimates.ROW_BYTES, f"on {n} core{'s' if n > 1 else ''}")


def _report(plan: Plan, result: dict, out: Path, simulated: int, wall: float) -> None:
    metric = f"{plan.objective.over} {plan.objective.metric}"
    print(
        f"tune {plan.name}: {len(plan.candidates)} controllers x {plan.budget} trials on {len(plan.runs)} plants "
        f"({simulated} trials simulated in {wall:.1f} s) -> {out}"
    )
    for name in plan.controllers:
        c = result["controllers"][name]
        t, d = c["tuned"], c["defaults"]
        feas = lambda s: "" if s["feasible"] else f", breaks {', '.join(s['broken'])}"  # noqa: E731
        binds = [k for k, b in t["binding"].items() if b["binds"]]
        print(
            f"  {name:<15} {metric} {short(t['objective'])}{feas(t)} (defaults {short(d['objective'])}{feas(d)})"
            + (f"; binds {', '.join(binds)}" if binds else "")
        )
    print(f"  -> {out / 'summary.md'}, {out / 'tuned.yaml'}")


def sampler(plan: Plan, controller: str, slot: int):
    """A fresh sampler for the trial at `slot` of `controller`, seeded from (seed, controller, slot)."""
    import optuna

    seed = int.from_bytes(hashlib.sha256(f"{plan.seed}:{controller}:{slot}".encode()).digest()[:4], "little")
    if plan.sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if plan.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(
            seed=seed, independent_sampler=optuna.samplers.RandomSampler(seed=seed), warn_independent_sampling=False
        )
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=plan.startup_trials)


class Stream:
    """One controller's optuna study, advanced a generation at a time (see the module docstring)."""

    def __init__(self, plan: Plan, candidate: Candidate, storage, code: dict | None = None):
        import optuna
        from optuna.distributions import FloatDistribution
        from optuna.trial import TrialState

        self.plan, self.candidate, self.storage = plan, candidate, storage
        self.name = f"{plan.name}/{candidate.name}"
        self.study = optuna.create_study(
            storage=storage, study_name=self.name, direction="minimize", load_if_exists=True
        )
        self.study_id = storage.get_study_id_from_name(self.name)
        if database.DIGEST not in self.study.user_attrs:
            self.study.set_user_attr("stc_tune_name", plan.name)
            self.study.set_user_attr("stc_tune_source", str(plan.source))
            self.study.set_user_attr("controller", candidate.name)
            self.study.set_user_attr(database.CODE, {k: v for k, v in (code or {}).items() if k == candidate.name})
            self.study.set_user_attr(database.DIGEST, plan.digest)
        self.dists = {g.field: FloatDistribution(g.low, g.high, log=g.log) for g in candidate.gains}
        self.pending: dict[int, dict] = {}  # trial number -> params: the generation being evaluated
        self.scores: dict[int, Score] = {}  # results of the pending generation so far
        self.rerun: list[tuple[int, dict]] = []
        live = []
        for t in self.study.get_trials(deepcopy=False):
            if t.state == TrialState.RUNNING and t.distributions == self.dists:
                self.rerun.append((t.number, dict(t.params)))  # killed while evaluated: evaluate again
            elif t.state in (TrialState.RUNNING, TrialState.WAITING):
                # killed while asked (not every parameter stored): its slot is asked again
                trial_id = storage.get_trial_id_from_study_id_trial_number(self.study_id, t.number)
                storage.set_trial_state_values(trial_id, TrialState.FAIL)
                continue
            if t.state in (TrialState.COMPLETE, TrialState.RUNNING):
                live.append(t)
        self.rerun = [(n, p) for n, p in self.rerun if self._slot(live, n) < plan.budget]
        done = [t for t in live if t.state == TrialState.COMPLETE][: plan.budget]
        self.done = len(done)
        scores = [t.user_attrs.get("score", {}) for t in done]
        feasible = [sc["objective"] for sc in scores if sc.get("feasible")]
        self.best = min(feasible) if feasible else None  # the best objective of a feasible trial

    @staticmethod
    def _slot(live, number: int) -> int:
        return next(i for i, t in enumerate(live) if t.number == number)

    @property
    def baseline(self) -> dict | None:
        """The score of the base study's (default) gains on the plant set, once evaluated."""
        return self.study.user_attrs.get("baseline")

    def store_baseline(self, score: Score) -> None:
        self.study.set_user_attr("baseline", score.data)

    def next_generation(self) -> list[tuple[int, dict]]:
        """The trials to evaluate next, (number, params), all asked before any is told: the ones a
        killed run left running, then new asks up to the end of the generation."""
        from optuna.trial import TrialState

        if self.pending:
            return []
        budget, width = self.plan.budget, self.plan.parallel
        live = self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.RUNNING))
        complete = sum(t.state == TrialState.COMPLETE for t in live)
        todo, self.rerun = list(self.rerun), []
        if complete < budget:
            end = min((complete // width + 1) * width, budget)  # the generation that holds slot `complete`
            for slot in range(len(live), end):
                self.study.sampler = sampler(self.plan, self.candidate.name, slot)
                trial = self.study.ask(fixed_distributions=self.dists)
                todo.append((trial.number, dict(trial.params)))
        self.pending = dict(todo)
        return todo

    def finished(self, number: int, score: Score) -> list[int]:
        """Record the score of trial `number`; when its generation is complete, tell every trial of
        it in trial order and return their numbers (else [])."""
        self.scores[number] = score
        if set(self.scores) != set(self.pending):
            return []
        told = sorted(self.pending)
        for n in told:
            s = self.scores[n]
            trial_id = self.storage.get_trial_id_from_study_id_trial_number(self.study_id, n)
            self.storage.set_trial_user_attr(trial_id, "score", s.data)
            self.study.tell(n, s.value)
            self.done += 1
            if s.feasible and (self.best is None or s.objective < self.best):
                self.best = s.objective
        self.pending, self.scores = {}, {}
        return told

    def results(self) -> dict:
        """The first `budget` COMPLETE trials (number, slot, params, score) and the baseline's score."""
        from optuna.trial import TrialState

        done = self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        trials = [
            {"slot": i, "params": dict(t.params), "score": t.user_attrs["score"]}
            for i, t in enumerate(t for t in done if "score" in t.user_attrs)
        ][: self.plan.budget]
        return {"trials": trials, "baseline": self.baseline}


def _task(plan: Plan, name: str, gains, key: int, *, engine: str, label: str, code: dict) -> execute.Task:
    """One trial (or the baseline) as an engine batch: the controller with `gains` on every plant of the set."""
    return execute.Task(
        batch=key,
        study=plan.study.model_copy(update={"gains": gains}),
        controller=name,
        models=plan.models,
        run_ids=tuple(range(len(plan.runs))),
        runs=plan.runs,
        engine=engine,
        label=label,
        code=((name, code[name]),) if name in code else (),
    )


def _optimise(
    plan: Plan, streams: list[Stream], client, *, workers: int | None, db: Path, quiet: bool, engine: str, code: dict
) -> int:
    """Ask, evaluate and tell until every stream has its budget; returns the trials simulated here."""
    keys = itertools.count()
    inflight: dict[int, tuple[Stream, int | None]] = {}  # task key -> (stream, trial number; None: the baseline)
    queue: list[execute.Task] = []

    def add(stream: Stream, number: int | None, gains) -> None:
        key = next(keys)
        inflight[key] = (stream, number)
        name = stream.candidate.name
        label = f"the default gains of {name}" if number is None else f"a trial of {name} (optuna trial {number})"
        queue.append(_task(plan, name, gains, key, engine=engine, label=label, code=code))

    def generation(stream: Stream) -> None:
        for number, params in stream.next_generation():
            add(stream, number, stream.candidate.gains_with(plan.study.gains, params))

    total = plan.budget * len(streams)
    done = lambda: sum(s.done for s in streams)  # noqa: E731
    stored = lambda: database.stored(db, plan)  # noqa: E731  (what a commit made durable, whatever the interrupt cut)
    try:
        for s in streams:
            if s.baseline is None:
                add(s, None, plan.study.gains)
            generation(s)
        if not inflight:
            return 0
        most = len(streams) * (plan.parallel + 1)
        pool = executors.executor(workers=workers, client=client, most=most)
        progress = Progress(total, done=done(), label=f"tune {plan.name}", unit="trials", enabled=not quiet)
        simulated = 0
        try:
            while inflight:
                for task in queue:
                    pool.submit(task)
                queue.clear()
                res = pool.next()
                stream, number = inflight.pop(res.batch)
                score = plan.score(list(res.metrics))
                if number is None:
                    stream.store_baseline(score)
                    continue
                simulated += 1
                told = stream.finished(number, score)
                if told:
                    best = "none feasible" if stream.best is None else short(stream.best)
                    progress.advance(len(told), note=f"{stream.candidate.name} best {best}")
                    generation(stream)
        finally:
            pool.close()
            progress.close()
        return simulated
    except KeyboardInterrupt:
        raise Interrupted(stored(), total, db) from None
    except (execute.SchedulerLost, WorkerLost) as exc:
        raise type(exc)(f"{exc}: {stored()} of {total} trials are in {db}; continue with --resume") from None
