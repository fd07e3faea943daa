"""The Python API: load a study, simulate controllers, get responses with named signals.

    import stc_mujoco as stc

    study = stc.load_study("studies/paper.yaml", set={"horizon": 5, "plant.pole_mass": 0.3})
    runs = stc.simulate(study, ["bst", "smc-st"])          # MuJoCo by default; plant="analytic"
    bst = runs["bst"]
    bst.time, bst["theta"], bst.metrics["mse"], bst.fell   # numpy arrays, floats, None
    runs.metrics()                                          # {name: metrics}
    bst.to_pandas(); runs.to_pandas()                       # pandas (the `pandas` extra)
    bst.plot(); runs.plot("theta")                          # matplotlib axes

Responses are modelled on python-control's time responses: a response knows its signals by
name (`columns`), exports itself, and plots itself. `sweep` and `tune` run a sweep or a
tune file as their commands do and return what they wrote. The command line is a thin
layer over the same functions, and every argument is checked by the same rules: a bad one
raises `ConfigError` (a value: `trials: must be from 1 to 10,000 (got 0)`) or `TypeError`
(a type), each one line, before anything is simulated or written.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stc_mujoco.analysis.trace import UNITS, Trace
from stc_mujoco.config import ConfigError, ParameterError, Study, apply_overrides
from stc_mujoco.control import controllers as ctl
from stc_mujoco.control import registry
from stc_mujoco.outputs import palette
from stc_mujoco.parallel import MAX_WORKERS, check_workers
from stc_mujoco.physics.analytic import Params
from stc_mujoco.resolve import is_resolved, parse_study, resolve
from stc_mujoco.resolve import load_study as _load_file
from stc_mujoco.sim.engine import check_engine, runs_of
from stc_mujoco.sim.engine import simulate as run_engine
from stc_mujoco.sweeps import plan as sweep_plan
from stc_mujoco.sweeps import run as sweep_run
from stc_mujoco.sweeps.store import read_rows
from stc_mujoco.tune import plan as tune_plan
from stc_mujoco.tune import run as tune_run

PLANTS = ("mujoco", "analytic")


def _kind(value) -> str:
    return type(value).__name__


def _pairs(fn: str, value) -> list:
    """`set=` as (dotted field, value) pairs or FIELD=VALUE strings; TypeError for anything else."""
    if value is None:
        return []
    if isinstance(value, Mapping):
        return list(value.items())
    if isinstance(value, (list, tuple)) and all(
        isinstance(v, str) or (isinstance(v, tuple) and len(v) == 2) for v in value
    ):
        return list(value)
    raise TypeError(
        f"{fn}: set: expected a mapping of dotted fields to values, e.g. {{'horizon': 5}}, or a list of "
        f"'FIELD=VALUE' strings (got {_kind(value)})"
    )


def _path(fn: str, name: str, value) -> Path:
    if not isinstance(value, (str, Path)):
        raise TypeError(f"{fn}: {name}: expected a file path (str or pathlib.Path) (got {_kind(value)})")
    return Path(value)


def _flag(fn: str, name: str, value) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"{fn}: {name}: expected True or False (got {_kind(value)})")
    return value


def _whole(name: str, value, lo: int, hi: int, *, what: str) -> int | None:
    """None, or a whole number from `lo` to `hi` (the command line's rule for the same option)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name}: expected a whole number of {what} (got {_kind(value)} {value!r})")
    if not lo <= value <= hi:
        raise ParameterError(name, f"must be from {lo:,} to {hi:,} (got {value:,})")
    return value


def _common(fn: str, *, out, scheduler, resume, quiet, yes, engine) -> None:
    if out is not None:
        _path(fn, "out", out)
    if scheduler is not None and not isinstance(scheduler, str):
        raise TypeError(f"{fn}: scheduler: expected an address such as 'tcp://HOST:8786' (got {_kind(scheduler)})")
    for name, v in (("resume", resume), ("quiet", quiet), ("yes", yes)):
        _flag(fn, name, v)
    check_engine(engine)


def load_study(source: str | Path | Mapping | Study = "studies/paper.yaml", *, set=None) -> Study:
    """A validated study from a YAML file, a mapping of fields, or a Study, with overrides.

    `set` is a mapping of dotted fields to values (`{"horizon": 5}`) or `FIELD=VALUE`
    strings, applied after the source, with the same checks as a file: a bad value raises
    `ConfigError` whose message is the one line the command line prints. A file's own
    `module:attribute` controllers are looked for beside it first, a mapping's in the working
    directory (a Study keeps where it was loaded from).
    """
    pairs = _pairs("load_study", set)
    if isinstance(source, Study):
        roots = source.roots
        if not pairs:
            return resolve(source)  # itself where it is resolved; a Study built in code, resolved
        doc = apply_overrides(source.model_dump(exclude_unset=not is_resolved(source)), pairs, source="study")
        return parse_study(doc, source="study", roots=roots)
    if isinstance(source, Mapping):
        return parse_study(apply_overrides(dict(source), pairs, source="study"), source="study")
    if not isinstance(source, (str, Path)):
        raise TypeError(
            f"load_study: source: expected a study file path, a mapping of study fields or a Study (got {_kind(source)})"
        )
    return _load_file(source, pairs)


@dataclass(frozen=True)
class Response:
    """One simulated run: its named signals (numpy arrays, shape (n,)), metrics and outcome."""

    name: str
    study: Study
    metrics: dict
    trace: Trace | None
    fell: float | None
    fell_reason: str | None
    plant: str

    def __repr__(self) -> str:  # one line: the dataclass's own repr prints every sample of the trace
        n = 0 if self.trace is None else len(self.time)
        mse = self.metrics.get("mse")
        what = f"fell at {self.fell:g} s" if self.fell is not None else f"mse {mse:.4g}" if mse is not None else "ran"
        return f"Response({self.name!r}, {self.plant}, {n} samples, {what})"

    @property
    def columns(self) -> list[str]:
        """The signal names this run has (t, theta, theta_ref, e, s, u, u_applied, cart_x, ...)."""
        return [] if self.trace is None else self.trace.columns

    @property
    def time(self) -> np.ndarray:
        """Sample times (s), shape (n,)."""
        return self["t"]

    def __getitem__(self, signal: str) -> np.ndarray:
        """The signal `signal`, shape (n,); its unit is `units[signal]`."""
        if self.trace is None:
            raise KeyError(f"{self.name}: no trace kept (simulate with keep_traces=True)")
        if signal not in self.trace:
            raise KeyError(f"{self.name}: no signal {signal!r} (has: {', '.join(self.columns)})")
        return self.trace[signal]

    @property
    def units(self) -> dict[str, str]:
        return {c: UNITS[c] for c in self.columns}

    def to_pandas(self):
        """The signals as a pandas DataFrame indexed by t (needs pandas: `pip install stc-mujoco[pandas]`)."""
        pd = _pandas()
        frame = pd.DataFrame({c: self[c] for c in self.columns if c != "t"}, index=pd.Index(self.time, name="t"))
        frame.attrs.update(name=self.name, units=self.units, metrics=self.metrics)
        return frame

    def plot(self, signals: Iterable[str] = ("theta", "theta_ref"), *, ax=None):
        """Plot `signals` against time on `ax` (a new figure if None); returns the axes."""
        plt = _pyplot()
        ax = ax or plt.figure(figsize=(7, 3.2), layout="constrained").subplots()
        for signal in signals:
            ax.plot(self.time, self[signal], label=f"{self.name} {signal}", **_style(self.name, signal))
        ax.set_xlabel("t (s)")
        ax.set_ylabel(", ".join(f"{s} ({UNITS[s]})" for s in signals))
        ax.legend(loc="best")
        ax.grid(True, alpha=0.3)
        return ax


class Responses(Mapping):
    """The runs of one `simulate` call, by controller name, in the order asked."""

    def __init__(self, runs: dict[str, Response]):
        self._runs = runs

    def __getitem__(self, name: str) -> Response:
        return self._runs[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._runs)

    def __len__(self) -> int:
        return len(self._runs)

    def __repr__(self) -> str:
        return f"Responses({', '.join(repr(r) for r in self._runs.values())})"

    def metrics(self) -> dict[str, dict]:
        """{controller: metrics dict}."""
        return {n: r.metrics for n, r in self._runs.items()}

    def to_pandas(self):
        """The metrics as a DataFrame, one row per controller."""
        pd = _pandas()
        return pd.DataFrame.from_dict(self.metrics(), orient="index").rename_axis("controller")

    def plot(self, signal: str = "theta", *, ax=None, reference: bool = True):
        """`signal` of every run against time on one axes (with the reference for theta)."""
        plt = _pyplot()
        ax = ax or plt.figure(figsize=(7, 3.2), layout="constrained").subplots()
        first = next(iter(self._runs.values()), None)
        if reference and first is not None and signal == "theta":
            ax.plot(first.time, first["theta_ref"], color="0.5", linestyle="--", label="reference")
        for n, r in self._runs.items():
            ax.plot(r.time, r[signal], label=n, **_style(n, None))
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{signal} ({UNITS[signal]})")
        ax.legend(loc="best")
        ax.grid(True, alpha=0.3)
        return ax


def simulate(
    study: Study | str | Path | Mapping,
    controllers: str | Iterable[str] | None = None,
    *,
    plant: str = "mujoco",
    keep_traces: bool = True,
    threads: int | None = None,
    engine: str = "native",
) -> Responses:
    """Run `controllers` (names, `all`, `module:attribute`, or laws as objects: a function
    `law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c) -> (u, z_new)` or `stc_mujoco.define(...)`, which run
    under their function's name or the definition's `name`; default: the study's) on the study's plant.

    Every controller runs the study's own run (plant, initial state, perturbation, seed) in
    one engine batch; each keeps the study's `controller_model`. `plant` is `mujoco` or
    `analytic`; `engine` `native` (compiled) or `numpy`; `threads` (default: all cores) the
    engine's threads. Returns the responses by name.
    """
    if not isinstance(study, (Study, str, Path, Mapping)):
        raise TypeError(f"simulate: study: expected a Study, a study file path or a mapping (got {_kind(study)})")
    if controllers is None or isinstance(controllers, str):
        pass
    elif callable(controllers) or isinstance(controllers, ctl.Definition):
        controllers = [controllers]
    elif not isinstance(controllers, Iterable) or isinstance(controllers, Mapping):
        raise TypeError(
            f"simulate: controllers: expected a name, e.g. 'bst', or a list of names (got {_kind(controllers)})"
        )
    else:
        controllers = list(controllers)
        bad = next((c for c in controllers if not isinstance(c, (str, ctl.Definition)) and not callable(c)), None)
        if bad is not None:
            raise TypeError(
                f"simulate: controllers: expected names (str), laws or stc_mujoco.define(...) (got {_kind(bad)} {bad!r})"
            )
    if plant not in PLANTS:
        raise ParameterError("plant", f"expected one of {', '.join(PLANTS)} (got {plant!r})")
    _flag("simulate", "keep_traces", keep_traces)
    _whole("threads", threads, 1, MAX_WORKERS, what="engine threads")
    check_engine(engine)
    study = load_study(study)  # a Study built in code is resolved too
    given = (
        list(study.controllers)
        if controllers is None
        else [controllers]
        if isinstance(controllers, str)
        else controllers
    )
    objects = {_law_name(c): c for c in given if not isinstance(c, str)}  # laws given as objects (a notebook's)
    try:
        names = [
            n
            for c in given
            for n in ([_law_name(c)] if not isinstance(c, str) else registry.expand([c], roots=study.roots))
        ]
    except registry.UnknownController as exc:
        raise ConfigError(f"controllers: {exc.message} (got {exc.name!r})") from None
    run = runs_of(study)[0]
    if not keep_traces:
        from dataclasses import replace

        run = replace(run, keep_trace=False)
    bank = ctl.Bank(tuple(_own(n, objects[n], study) if n in objects else ctl.of_study(n, study) for n in names))
    own = [c for c in bank.members if isinstance(c, ctl.UserController)]
    if own and engine == "native":
        import warnings

        from stc_mujoco.sim import user_laws  # numba: only where a law of the user's is compiled

        for line in user_laws.notes(study, [c.name for c in own], own):
            warnings.warn(user_laws.NativeFallback(line), stacklevel=2)
    results = run_engine(study, bank, [run] * len(names), plant=plant, threads=threads, engine=engine)
    return Responses(
        {n: Response(n, study, r.metrics, r.trace, r.fell, r.fell_reason, plant) for n, r in zip(names, results)}
    )


def _law_name(obj) -> str:
    """The name a law given as an object runs under: its definition's `name`, else its function's name."""
    law = obj.law if isinstance(obj, ctl.Definition) else obj
    return (obj.name if isinstance(obj, ctl.Definition) else "") or getattr(law, "__name__", type(law).__name__)


def _own(name: str, obj, study: Study):
    """A law given as an object (a function, or `define(...)`), as the study configures a user's controller:
    its gains from `gains.custom.<name>` (else its schema's defaults) and the study's `controller_model`."""
    definition = obj if isinstance(obj, ctl.Definition) else ctl.define(obj, name=name)
    values = tuple(sorted((study.gains.custom.get(name) or {}).items()))
    return ctl.UserController(name, definition, values, Params.of(study.controller_model))


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: where it was written, its summary (summary.json) and its rows (results.sqlite)."""

    out: Path
    summary: dict
    rows: list[dict]

    def __repr__(self) -> str:  # one line: the rows and the summary are data to read, not to print
        return f"SweepResult(out={str(self.out)!r}, {len(self.rows)} rows, summary keys: {', '.join(self.summary)})"

    def to_pandas(self):
        """The rows as a DataFrame, one per run."""
        return _pandas().DataFrame(self.rows)


def sweep(
    path: str | Path,
    *,
    set=(),
    out: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = True,
    max_runs: int | None = None,
    engine: str = "native",
    yes: bool = False,
) -> SweepResult:
    """Run the sweep file `path` as `stc-mujoco sweep` does; the summary and rows it wrote.
    A sweep estimated at more than an hour or 2 GB of output needs `yes=True`, as `--yes`."""
    import json

    path = _path("sweep", "path", path)
    pairs = _pairs("sweep", set)
    _common("sweep", out=out, scheduler=scheduler, resume=resume, quiet=quiet, yes=yes, engine=engine)
    check_workers(workers)
    _whole("max_runs", max_runs, 1, 10**9, what="runs")
    p = sweep_plan.load(path, pairs, max_runs=max_runs)
    out = Path(out) if out is not None else sweep_run.default_out(p)
    sweep_run.run(p, out=out, workers=workers, scheduler=scheduler, resume=resume, quiet=quiet, engine=engine, yes=yes)
    return SweepResult(out, json.loads((out / "summary.json").read_text()), read_rows(out / "results.sqlite"))


def tune(
    path: str | Path,
    *,
    set=(),
    out: str | Path | None = None,
    trials: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = True,
    engine: str = "native",
    yes: bool = False,
) -> dict:
    """Run the tune file `path` as `stc-mujoco tune` does; its summary (summary.json, with every
    controller's best gains and objective). The tuned study file is `out/tuned.yaml`. A tune
    estimated at more than an hour needs `yes=True`, as `--yes`."""
    path = _path("tune", "path", path)
    pairs = _pairs("tune", set)
    _common("tune", out=out, scheduler=scheduler, resume=resume, quiet=quiet, yes=yes, engine=engine)
    check_workers(workers)
    tune_plan.check_trials(trials)
    p = tune_plan.load(path, pairs, trials=trials)
    out = Path(out) if out is not None else tune_run.default_out(p)
    return tune_run.run(
        p, out=out, workers=workers, scheduler=scheduler, resume=resume, quiet=quiet, engine=engine, yes=yes
    )


def _style(name: str, signal: str | None) -> dict:
    """Colour and line style of a controller (or of a signal within one run) from the one palette."""
    if signal is not None and signal in getattr(palette, "SERIES_COLORS", {}):
        return {"color": palette.SERIES_COLORS[signal]}
    return {"color": palette.color(name), "linestyle": palette.linestyle(name)}


def _pandas():
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("to_pandas needs pandas: pip install 'stc-mujoco[pandas]'") from None
    return pd


def _pyplot():
    import matplotlib.pyplot as plt

    return plt
