"""Experiment runner: a study and controller names in, run directories out.

`run_controllers` simulates each named controller as a batch of one through the engine
and writes `DIR/NAME/trace.csv`, `DIR/NAME/metrics.json` and (unless told not to)
`DIR/NAME/NAME.rrd`, plus `DIR/compare.rrd` with every run when there are several.
Writers are sinks: nothing they produce feeds back. A run directory is replaced only if the
tool wrote it (`textio.check_replaceable`: a user's file or folder in it is refused, before
anything is simulated).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from stc_mujoco.config import ParameterError, Study
from stc_mujoco.control import controllers, registry
from stc_mujoco.outputs.lock import ensure_writable
from stc_mujoco.outputs.textio import OutputError, check_replaceable, directory_set, write_json
from stc_mujoco.physics import geometry
from stc_mujoco.physics.model import WARNINGS
from stc_mujoco.physics.plant import Kind
from stc_mujoco.physics.plants import cached_model, check_plants, kind_of
from stc_mujoco.sim import falls
from stc_mujoco.sim.engine import Result, check_engine, runs_of, simulate


@dataclass(frozen=True)
class RunOutput:
    """One finished run: where it was written, its result and its wall time (s)."""

    name: str
    directory: Path
    result: Result
    wall: float


def recording_options(study: Study) -> dict:
    """What a recording shows of the plant beyond the trace: the rail's end stops, the actuator lag, and
    the shapes of a model of yours (`plant.mjcf`)."""
    options = {"rail": study.plant.rail, "actuator_tau": study.plant.actuator_tau or None}
    if study.plant.mjcf is not None:
        options["geometry"] = geometry.of_plant(study.plant)
    return options


def config_text(study: Study) -> str:
    """The study as YAML, as the run used it (after overrides)."""
    return yaml.safe_dump(study.model_dump(mode="json"), sort_keys=False)


# The files of a run directory written before directories had a manifest (they may be replaced).
RUN_FILES = ("trace.csv", "metrics.json", "*.rrd")


def run_controllers(
    study: Study,
    names: list[str],
    *,
    out: Path,
    plant: str = "mujoco",
    record: bool = True,
    quiet: bool = False,
    engine: str = "native",
    before=None,
) -> list[RunOutput]:
    """Simulate each controller in `names` on `plant` with `engine` and write its run directory under `out`.
    Every check comes first (the names, the plant, the output directory, the user's modules); then
    `before()`, if given (the command line says what the run will take), then the runs."""
    check_engine(engine)
    try:
        names = list(registry.expand(names, roots=study.roots))
    except registry.UnknownController as exc:
        raise ParameterError("controller", exc.message, value=exc.name) from None
    why = registry.worst_error(names, study.perturbation.disturbance.kind)
    if why:
        raise ParameterError("controller", f"perturbation.disturbance.kind: {why}", value=", ".join(names))
    check_plants(plant, [study.plant])
    if kind_of(plant) is Kind.MUJOCO:  # a plant MuJoCo refuses is one line, before the line of the estimate
        cached_model(study.plant, study.physics_dt, study.integrator)
    out = ensure_writable(Path(out))
    for name in names:
        check_replaceable(out / registry.slug(name), RUN_FILES)
    compare = out / "compare.rrd"
    if record and len(names) > 1 and compare.is_dir():
        raise OutputError(f"{compare}: cannot write (a directory is in the way)")
    made = [controllers.of_study(name, study) for name in names]  # the user's modules, imported before any run
    if before is not None:
        before()
    outputs = []
    for name, ctrl in zip(names, made):
        directory = out / registry.slug(name)
        t0 = time.perf_counter()
        WARNINGS.clear()
        result = simulate(study, ctrl, runs_of(study), plant=plant, engine=engine)[0]
        write_run(directory, study, ctrl, result, plant=plant, record=record)
        wall = time.perf_counter() - t0
        if result.fell is not None and not quiet:
            said = f" (MuJoCo: {WARNINGS[-1]})" if WARNINGS and result.fell_reason == "unstable" else ""
            hit = result.metrics.get("rail_hit")
            said += f", after the cart reached the end of the rail at {hit:g} s" if hit is not None else ""
            print(
                f"warning: {name}: stopped at {result.fell:g} s: {falls.MEANING[result.fell_reason]}{said}; "
                "the run is a result: its metrics describe what ran",
                file=sys.stderr,
            )
        outputs.append(RunOutput(name, directory, result, wall))
    if record and len(outputs) > 1:
        from stc_mujoco.outputs import recording  # rerun (0.4 s to import): where a recording is written

        recording.write_comparison(
            compare,
            {registry.slug(o.name): o.result.trace for o in outputs},
            pole_half_length=study.plant.pole_half_length,
            metrics={registry.slug(o.name): o.result.metrics for o in outputs},
            config_text=config_text(study),
            **recording_options(study),
        )
    return outputs


def write_run(
    directory: Path, study: Study, ctrl: controllers.Controller, result: Result, *, plant: str, record: bool
) -> None:
    """trace.csv, metrics.json and NAME.rrd of one run, written as one set (`textio.directory_set`)."""
    with directory_set(directory, legacy=RUN_FILES) as stage:
        _write_run_files(stage, study, ctrl, result, plant=plant, record=record)


def _write_run_files(directory: Path, study: Study, ctrl, result: Result, *, plant: str, record: bool) -> None:
    result.trace.to_csv(directory / "trace.csv")
    doc = {
        "controller": ctrl.name,
        "description": ctrl.spec.description,
        "plant": plant,
        "engine": result.engine,
        "controller_model": study.controller_model.model_dump(mode="json"),
        "gains": ctrl.gain_values,
        "steady_window": study.steady_window,
        **result.metrics,
        "config": study.model_dump(mode="json"),
    }
    write_json(directory / "metrics.json", doc)
    if record:
        from stc_mujoco.outputs import recording  # rerun, as above

        recording.write_recording(
            directory / f"{registry.slug(ctrl.name)}.rrd",
            result.trace,
            pole_half_length=study.plant.pole_half_length,
            config_text=config_text(study),
            metrics=result.metrics,
            **recording_options(study),
        )
