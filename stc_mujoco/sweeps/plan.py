"""A robustness sweep file: its schema, read, validated and expanded into runs and batches.

A sweep file names a base study (a path relative to the sweep file) with optional `set:`
overrides, the controllers, and axes. Each axis is a dotted path into an engine `Run`
(`plant.*`, `perturbation.*`, `initial.*`; short names in `ALIASES`) with either a list of
values or a range; a value is absolute (`0.3`) or relative to the nominal (`x1.5`, the base
study's value after `set`). Axes combine as a full grid (the default) or are drawn at
random (`random: {count, seed}`); every point runs `repeats` times with seeds
`seed, seed + 1, ...` (the same seeds at every point and for every controller: common
random numbers, so controllers face the same noise).

    name: mass_length
    base: paper.yaml
    set: {horizon: 10}
    controllers: all
    axes:
      pole_mass: [x0.5, x1, x2]
      pole_half_length: {from: x0.5, to: x2, num: 5, scale: log}
    tracks: {steady_state_error: 0.01}

Every controller keeps the model the base study gives it (`controller_model`, Table 1
unless the study says otherwise) while the axes perturb the simulated plant; an axis on
`controller_model.*` perturbs what the controller believes instead (mismatch the other way). The expansion is deterministic: run ids are positions in the expanded list
(controller, then point, then repeat), batches are consecutive runs of one controller, and
the digest of the expanded definition keys the results database (`results.Store`).

The axes (paths, short names, values, points) are read by `sweeps.axes`. `sweeps.run` executes
the plan; this module only reads, validates and expands it.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from pydantic import Field

from stc_mujoco.analysis.criteria import Criteria
from stc_mujoco.config import (
    SEED_MAX,
    ConfigError,
    ParameterError,
    Strict,
    Study,
    apply_overrides,
    locate,
    parse,
    read_yaml,
    resolve_paths,
    split_override,
)
from stc_mujoco.control import registry
from stc_mujoco.physics.analytic import Params
from stc_mujoco.resolve import parse_study
from stc_mujoco.sim.engine import Run
from stc_mujoco.sweeps.axes import ALIASES as ALIASES  # re-exported: the schema's short names beside SweepFile
from stc_mujoco.sweeps.axes import MAX_RUNS, Axis, RandomSampling, draw_points, n_points, nominals, read_axes, run_parts
from stc_mujoco.yamlio import show

FORMAT = 1  # version of the expanded definition (part of the digest)
MAX_REPEATS = 10_000
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
MAX_NAME = 100  # characters of a sweep's name (its output directory)


# --- the sweep file schema ----------------------------------------------------------------


class SweepFile(Strict):
    """The top level of a sweep file; `axes` and `controllers` are checked by `expand`."""

    name: str | None = Field(None, description="default: the file name without .yaml")
    description: str = ""
    base: str = Field(description="base study, relative to the sweep file")
    set: dict[str, Any] = Field(default_factory=dict, description="dotted study fields -> values")
    controllers: Any = Field(None, description="a list of names, or 'all'; default: the base study's")
    axes: dict[str, Any]
    random: RandomSampling | None = None
    repeats: int = Field(1, ge=1, le=MAX_REPEATS)
    seed: int | None = Field(None, ge=0, le=SEED_MAX, description="seed of repeat 0; default: the base study's seed")
    tracks: Criteria = Criteria()
    batch: int = Field(64, ge=1, le=10_000, description="runs per batch (one controller each)")


# --- the expanded sweep ---------------------------------------------------------------------


@dataclass(frozen=True)
class SweepRun:
    """One run of the expanded sweep."""

    run_id: int
    controller: str
    point: int  # index into Plan.points
    repeat: int
    seed: int
    run: Run
    model: Params  # what the controller assumes (the study's controller_model unless an axis moves it)


@dataclass(frozen=True)
class Plan:
    """A sweep file expanded: the study, the axes, every point, every run, the batches."""

    name: str
    source: Path
    description: str
    study: Study  # the base study after `set`: timing, reference, gains, nominal run
    model: Params  # the nominal model every controller keeps
    controllers: tuple[str, ...]
    axes: tuple[Axis, ...]
    points: tuple[tuple, ...]  # one value per axis
    runs: tuple[SweepRun, ...]
    batches: tuple[tuple[int, ...], ...]  # run ids; each batch has one controller
    sampling: str  # "grid" or "random"
    repeats: int
    tracks: Criteria

    def definition(self) -> dict:
        """What determines the rows (json-safe): its sha256 is `digest`. `tracks` is report-only."""
        return {
            "format": FORMAT,
            "name": self.name,
            "study": self.study.model_dump(mode="json"),
            "controllers": list(self.controllers),
            "axes": [
                {
                    "name": a.name,
                    "path": a.path,
                    "nominal": a.nominal,
                    "values": None if a.values is None else list(a.values),
                }
                for a in self.axes
            ],
            "sampling": self.sampling,
            "repeats": self.repeats,
            "points": [list(p) for p in self.points],
            "seeds": sorted({r.seed for r in self.runs}),
            "batches": [list(b) for b in self.batches],
        }

    @cached_property
    def warnings(self) -> tuple[str, ...]:
        """One line each, for the command line and summary.md: `repeats` above 1 where no run
        draws anything at random (the seed drives only sensor noise and a white disturbance),
        so that every repeat of a point is an identical copy."""
        if self.repeats <= 1 or any(_noisy(r.run) for r in self.runs):
            return ()
        return (
            f"repeats: {self.repeats}, but no run has sensor noise or a white disturbance (the only random "
            f"inputs): the {self.repeats} repeats of each point are identical copies; set repeats: 1 or sweep "
            "a noise axis",
        )

    @cached_property
    def digest(self) -> str:
        """sha256 (hex) of the canonical JSON of `definition()`."""
        text = json.dumps(self.definition(), sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()


def _noisy(run: Run) -> bool:
    """Does `run` draw random numbers (sensor noise, or a white disturbance of non-zero amplitude)?"""
    p = run.perturbation
    white = p.disturbance.kind == "white" and p.disturbance.amplitude != 0
    return p.noise.theta > 0 or p.noise.theta_dot > 0 or white


def load(path: str | Path, overrides: list[str] | tuple[str, ...] = (), *, max_runs: int | None = None) -> Plan:
    """Read, validate and expand a sweep file; every problem is a one-line ConfigError.

    `overrides` (`--set FIELD=VALUE` strings or (field, value) pairs) are study fields, applied
    after the file's `set:`. A
    sweep of more than `max_runs` runs (default `MAX_RUNS`) is refused before anything is
    expanded.
    """
    path = locate(path)  # a shipped file by its name too
    src = str(path)
    doc = read_yaml(path)
    if "base" in doc and "plants" in doc and "axes" not in doc:
        raise ConfigError(f"{src}: a tune file (it has base: and plants:), not a sweep: run it with `stc-mujoco tune`")
    if "base" not in doc and "axes" not in doc and {"plant", "gains", "horizon", "controllers"} & set(doc):
        raise ConfigError(
            f"{src}: a study file (it has no base: and no axes:), not a sweep: run it with "
            "`stc-mujoco study` or `stc-mujoco run`"
        )
    spec = parse(SweepFile, doc, source=src)
    spec_set = {
        **resolve_paths(spec.set, path.parent),
        **dict(o if isinstance(o, tuple) else split_override(o) for o in overrides),
    }
    name = spec.name if spec.name is not None else path.stem
    if not _NAME.match(name) or len(name) > MAX_NAME:
        raise ConfigError(
            f"{src}: name: expected at most {MAX_NAME} letters, digits, '_', '-' or '.' (a directory name) "
            f"(got {show(name)})"
        )
    study = _base_study(base_path(spec.base, path, source=src), spec_set, source=src)
    study = study.located(path.parent)  # the sweep file's own modules, then the base study's
    names = _controllers(spec.controllers, study, source=src)
    nominal = nominals(study)
    axes = read_axes(spec.axes, nominal, random=spec.random is not None, source=src)
    count = n_points(axes, spec.random)
    total = len(names) * count * spec.repeats
    limit = MAX_RUNS if max_runs is None else max_runs
    if total > limit:
        raise ParameterError(
            "max_runs",
            f"{src}: the sweep is {total:,} runs ({len(names)} controllers x {count:,} points x {spec.repeats} "
            f"repeats), more than {limit:,}: raise the limit to run it",
        )
    points = draw_points(axes, spec.random)
    parts = [run_parts(axes, p, nominal, study, source=src) for p in points]
    for p, (_plant, _initial, pert, _model) in zip(points, parts):
        why = registry.worst_error(names, pert.disturbance.kind)
        if why:
            where = f"{src}: point {dict(zip([a.name for a in axes], p))}"
            raise ConfigError(f"{where}: perturbation.disturbance.kind: {why} (got {pert.disturbance.kind})")
    seed0 = study.seed if spec.seed is None else spec.seed
    runs, batches = [], []
    for ctrl in names:
        first = len(runs)
        for i, (plant, initial, pert, model) in enumerate(parts):
            for r in range(spec.repeats):
                run = Run(plant, initial, pert, seed0 + r, keep_trace=False)
                runs.append(SweepRun(len(runs), ctrl, i, r, seed0 + r, run, Params.of(model)))
        batches += [tuple(range(k, min(k + spec.batch, len(runs)))) for k in range(first, len(runs), spec.batch)]
    return Plan(
        name=name,
        source=path,
        description=spec.description,
        study=study,
        model=Params.of(study.controller_model),
        controllers=names,
        axes=axes,
        points=tuple(points),
        runs=tuple(runs),
        batches=tuple(batches),
        sampling="grid" if spec.random is None else "random",
        repeats=spec.repeats,
        tracks=spec.tracks,
    )


def base_path(base: str, path: Path, *, source: str) -> Path:
    """The base study a sweep or tune file at `path` names: relative to that file, or shipped (`config.locate`)."""
    try:
        return locate(base, relative_to=path.parent)
    except ConfigError:
        raise ConfigError(f"{source}: base: {path.parent / base}: no such study file") from None


def _base_study(base: Path, overrides: dict, *, source: str) -> Study:
    if not base.exists():
        raise ConfigError(f"{source}: base: {base}: no such study file")
    if not base.is_file():
        what = "a directory" if base.is_dir() else "not a regular file (a device, FIFO or socket)"
        raise ConfigError(f"{source}: base: {base}: is {what}, expected a study file")
    doc = resolve_paths(read_yaml(base), base.parent)
    roots = (base.parent,)  # its own module:attribute controllers are looked for beside it
    parse_study(doc, source=str(base), roots=roots)  # the base file alone must be valid: its errors name it
    pairs = list(overrides.items())  # (dotted field, value) as data, not text parsed again
    return parse_study(apply_overrides(doc, pairs, source=f"{source}: set"), source=f"{source}: set", roots=roots)


def _controllers(raw, study: Study, *, source: str) -> tuple[str, ...]:
    """The sweep's controllers (the registry's `expand`: names, `all`, module:attribute; none twice)."""
    if raw is None:
        return tuple(study.controllers)
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list):
        raise ConfigError(f"{source}: controllers: expected a list of names or 'all' (got {type(raw).__name__})")
    try:
        return registry.expand(raw, roots=study.roots)
    except registry.UnknownController as exc:
        where = f"controllers[{raw.index(exc.name)}]" if exc.name in raw else "controllers"
        got = f" (got {exc.name!r})" if exc.name is not None else " (got list)"
        raise ConfigError(f"{source}: {where}: {exc.message}{got}") from None


# --- public for tune files (`tune.plan`): the same study reading (its axes: `sweeps.axes.expand_axes`) ---


def base_study(base: Path, overrides: dict, *, source: str) -> Study:
    """The base study at `base` with the (dotted field -> value) `overrides` of a file's `set:`."""
    return _base_study(base, overrides, source=source)
