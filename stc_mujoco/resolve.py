"""A study resolved: what the schema (`config.Study`) cannot check alone, because it needs the layers above
config. Every study that runs is resolved here: a file (`load_study`), a mapping of fields (`parse_study`: the
API, the points of sweeps and tunes, `--set`), a `Study` built in code (`resolve`).

In order (the order in which a file's problems are told, the first one in one line):

- the plant's own MJCF model read (`physics.mjcf`): every plant field the study does not give defaults to what
  the model says, and the fields are then checked as the study's own (a file's problem names `plant.mjcf`, or
  the name at fault: `plant.joints.pole`, `plant.actuator`);
- the schema's checks (`config.Study`: each field, the timing, the delay and the lag against the run);
- `controller_model: mjcf` derived from the plant (`ControllerModel.of_plant`, the fields given beside it kept);
- the controllers' names expanded and checked against the registry (`control.registry`: `all`, `baselines`,
  a user's `module:attribute`, looked for in the study file's folder first; `load=False` only locates it, as
  `stc-mujoco check` does, running none of the user's code);
- each user controller's gains against its own schema (`gains.custom.<name>`, only with `load`), and the
  `gains.per_controller` blocks.

A resolved study remembers that it is (`is_resolved`); it pickles to worker processes as it is, and its dump
(metrics.json, the digests of `--resume`) is the same as before resolution existed: the resolved values.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

from pydantic import ValidationError

from stc_mujoco.config import ConfigError, ControllerModel, Gains, ParameterError, Plant, Study
from stc_mujoco.config.errors import _FieldError
from stc_mujoco.config.gains import GAIN_BLOCKS
from stc_mujoco.config.load import field_error, locate, parse, read_yaml, resolve_paths
from stc_mujoco.config.overrides import apply_overrides, split_override
from stc_mujoco.control import plugins, registry
from stc_mujoco.physics import mjcf

_PLANT_AT = list(Study.model_fields).index("plant")  # a model read fails where the plant's field is checked


def load_study(path: str | Path, overrides: list[str] | tuple[str, ...] = (), *, load: bool = True) -> Study:
    """Read, override (`--set`) and resolve a study file (`config.locate`: a shipped study by its name).

    A relative `plant.mjcf` in the file is relative to the file; one given by `--set`, to the
    working directory. Its `module:attribute` controllers are looked for beside it first; `load`
    False finds them without running their code (`check`). A problem in an override is a
    `ParameterError` of `set` (the command line says `--set`), not the file's."""
    path = locate(path)
    doc = resolve_paths(read_yaml(path), path.parent)
    if "axes" in doc and "base" in doc:
        raise ConfigError(f"{path}: a sweep file (it has base: and axes:), not a study: run it with `stc-mujoco sweep`")
    if "base" in doc and "plants" in doc:
        raise ConfigError(f"{path}: a tune file (it has base: and plants:), not a study: run it with `stc-mujoco tune`")
    pairs = [split_override(o) if isinstance(o, str) else o for o in overrides]
    try:
        doc = apply_overrides(doc, pairs, source="set")
    except ParameterError:
        raise
    except ConfigError as exc:
        raise ParameterError("set", str(exc).removeprefix("set: ")) from None
    return parse_study(doc, source=str(path), roots=(path.parent,), load=load, overrides=[f for f, _ in pairs])


def parse_study(doc: dict, *, source: str, roots=(), load: bool = True, overrides=()) -> Study:
    """The study of the mapping `doc`, resolved; its first problem a one-line `ConfigError` naming `source`.

    `roots`: the folders its `module:attribute` controllers are looked for in first; `overrides`: the
    dotted fields `set` gave, whose problems are `ParameterError`s of `set` (`config.parse`)."""
    doc, fault = _read_model(doc)
    if fault is not None:  # told where the schema checks the plant: after the fields before it
        parse(
            Study,
            {k: doc[k] for k in list(Study.model_fields)[:_PLANT_AT] if k in doc},
            source=source,
            overrides=overrides,
        )
        raise field_error(fault, source=source, overrides=overrides)
    context = {"roots": roots}
    return parse(Study, doc, source=source, context=context, overrides=overrides, then=lambda s: _finish(s, load))


def resolve(study: Study, *, load: bool = True) -> Study:
    """`study` (built in code: `Study(...)`) resolved, or itself where it already is; a problem is a
    `ConfigError` of `study`. Its fields are read again from what was given, so a plant of your own built as
    `Plant(mjcf=...)` gets what its model says."""
    if is_resolved(study) and load:
        return study
    doc = study.model_dump(exclude_unset=True)
    return parse_study(doc, source="study", roots=study.roots, load=load)


@functools.cache
def paper() -> Study:
    """The paper's study resolved (`Study()`, which `studies/paper.yaml` spells out: its controllers expanded)."""
    return resolve(Study())


def is_resolved(study: Study) -> bool:
    """Whether `study` went through this module with its user controllers loaded (not `check`'s `load=False`)."""
    return study._resolved


def _read_model(doc: dict) -> tuple[dict, _FieldError | None]:
    """`doc` with what the plant's own model says under the plant fields it gives (`physics.mjcf`),
    or the problem at the plant's field (the file, or the name at fault)."""
    plant = doc.get("plant") if isinstance(doc, dict) else None
    if isinstance(plant, Plant):  # built in code (`Plant(mjcf=...)`): what it was given, over its model
        plant = plant.model_dump(exclude_unset=True)
    if not isinstance(plant, dict) or not isinstance(plant.get("mjcf"), str):
        return doc, None  # no model, or a value the field's own check refuses
    joints = plant.get("joints") or {}
    if not isinstance(joints, dict) or not all(isinstance(v, (str, type(None))) for v in joints.values()):
        return doc, None
    path = os.path.abspath(Path(plant["mjcf"]).expanduser())
    try:
        values = mjcf.plant_values(path, joints.get("cart"), joints.get("pole"), plant.get("actuator"))
    except ConfigError as exc:
        field = getattr(exc, "field", None)
        return doc, _FieldError(("plant", *(field.split(".") if field else ("mjcf",))), str(exc))
    return {**doc, "plant": {**values, **plant, "mjcf": path}}, None


def _finish(study: Study, load: bool) -> Study:
    """What the schema leaves: the controller model of the plant, the controllers' names, the user's gains."""
    update = {}
    cm = study.controller_model
    if cm.source == "mjcf" and set(ControllerModel.model_fields) - cm.model_fields_set:  # a record has them all
        given = {k: getattr(cm, k) for k in cm.model_fields_set if k != "source"}
        try:
            update["controller_model"] = ControllerModel.of_plant(study.plant, **given)
        except ValidationError as exc:
            raise _FieldError.of(("controller_model",), exc, ControllerModel) from None
    try:
        names = registry.expand(study.controllers, roots=study.roots, load=load)
    except registry.UnknownController as exc:
        items = study.controllers
        i = items.index(exc.name) if exc.name in items else 0
        if "twice" in exc.message:
            i = len(items) - 1 - items[::-1].index(exc.name)
        raise _FieldError(("controllers", i), exc.message, exc.name) from None
    update["controllers"] = list(names)
    _check_custom_gains(study, names, load=load)
    out = study.model_copy(update=update)
    out._resolved = load
    return out


def _check_custom_gains(study: Study, names, *, load: bool) -> None:
    """The gains of every user controller against its own schema (`gains.custom.<name>.<gain>`;
    only with `load`: the schema is the user's code), and the `per_controller` blocks."""
    gains = study.gains
    for name in names:
        if not load or (":" not in name and name not in plugins.registered()):
            continue
        definition = plugins.resolve(name, study.roots)
        values = gains.custom.get(name) or {}
        if definition.gains is None:
            if values:
                raise _FieldError(("gains", "custom", name), "this controller takes no gains", values)
            continue
        known = list(definition.gains.model_fields)
        for key in values:
            if key not in known:  # unknown gains are refused, whatever the user's schema allows
                raise _FieldError(
                    ("gains", "custom", name, key),
                    f"unknown gain (expected one of: {', '.join(known)})",
                    values[key],
                )
        try:
            definition.gains.model_validate(values)
        except ValidationError as exc:
            raise _FieldError.of(("gains", "custom", name), exc, definition.gains) from None
    for name, own in gains.per_controller.items():
        if name not in names:
            raise _FieldError(("gains", "per_controller", name), "gains for a controller the study does not run", name)
        if not isinstance(own, dict):
            raise _FieldError(("gains", "per_controller", name), "expected a mapping of gain blocks", own)
        for block, values in own.items():
            schema = Gains.model_fields.get(block)
            if block in ("custom", "per_controller") or schema is None:
                raise _FieldError(
                    ("gains", "per_controller", name, block),
                    f"unknown block (expected one of: {', '.join(GAIN_BLOCKS)})",
                    block,
                )
            if values is not None and not isinstance(values, dict):
                raise _FieldError(
                    ("gains", "per_controller", name, block), "expected a mapping of gain -> value", values
                )
            try:
                schema.annotation.model_validate({**getattr(gains, block).model_dump(), **(values or {})})
            except ValidationError as exc:
                raise _FieldError.of(("gains", "per_controller", name, block), exc, schema.annotation) from None
    for name in gains.custom:
        if name not in names:
            dotted = next((n for n in names if n.startswith(f"{name}.")), None)
            hint = f' (a name with dots is quoted: gains.custom."{dotted}".GAIN)' if dotted else ""
            raise _FieldError(("gains", "custom", name), f"gains for a controller the study does not run{hint}", name)
