"""Loading: a file located (`locate`, `SHIPPED`: the studies shipped with the package), read
(`read_yaml`), its relative paths resolved and validated against a schema (`parse`: the first problem
in one line). A study is read by `stc_mujoco.resolve.load_study`, which also resolves it (its model,
its controllers: the layers above config)."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from pydantic import BaseModel, ValidationError

from stc_mujoco import yamlio
from stc_mujoco.config.errors import (
    _FIELD_NAME,
    _NOTHING,
    ConfigError,
    ParameterError,
    _describe,
    _FieldError,
    _fields_at,
    _loc,
    _show,
)
from stc_mujoco.config.overrides import field_parts

# The study, sweep and tune files shipped with the package (package data; `studies/` of a checkout).
SHIPPED = Path(str(resources.files("stc_mujoco") / "studies"))


def locate(path: str | Path, *, relative_to: Path | None = None) -> Path:
    """The file `path` names (relative to `relative_to`, else the working directory): itself where
    it is a file; else, for a bare name (`paper`, `paper.yaml`) or the checkout's spelling
    `studies/NAME.yaml`, the file of that name shipped with the package; else ConfigError."""
    given = Path(path)
    full = given if relative_to is None or given.is_absolute() else relative_to / given
    if full.is_file() or full.exists():
        return full
    parts = given.parts
    if len(parts) == 1 or (len(parts) == 2 and parts[0] == "studies"):
        for name in (parts[-1], parts[-1] + ".yaml"):
            if (SHIPPED / name).is_file():
                return SHIPPED / name
    raise ConfigError(f"{full}: no such file")


def resolve_paths(doc: dict, relative_to: Path) -> dict:
    """`doc` (a study's fields, or a file's `set:` of dotted fields) with a relative `plant.mjcf` made
    relative to `relative_to`, the folder of the file that names it."""

    def absolute(value):
        if isinstance(value, str) and value and not Path(value).expanduser().is_absolute():
            return os.path.abspath(relative_to / value)
        return value

    out = dict(doc)
    if isinstance(out.get("plant"), dict) and "mjcf" in out["plant"]:
        out["plant"] = {**out["plant"], "mjcf": absolute(out["plant"]["mjcf"])}
    if "plant.mjcf" in out:
        out["plant.mjcf"] = absolute(out["plant.mjcf"])
    return out


def read_yaml(path: str | Path) -> dict:
    """The top-level mapping of a YAML file (read by `yamlio`, bounded), or ConfigError naming the file."""
    text = yamlio.read_text_bounded(path)
    doc = yamlio.load(text, source=str(path))
    if doc is None:
        raise ConfigError(f"{path}: empty file, expected a mapping of study fields")
    if not isinstance(doc, dict):
        raise ConfigError(f"{path}: expected a mapping of fields at the top level (got {type(doc).__name__})")
    return doc


def parse(schema: type[BaseModel], doc: dict, *, source: str, context: dict | None = None, overrides=(), then=None):
    """Validate `doc` against `schema`; the first problem becomes a one-line ConfigError.

    `context` (a `Study`): `roots`, the folders its `module:attribute` controllers are looked
    for in first (the study file's). `overrides`: the dotted fields that `set` gave (`--set`): a
    problem inside one of them is a `ParameterError` of `set`, not the file's. `then`: what is done
    with the validated record (`resolve` resolves a study), its `_FieldError` told the same way."""
    try:
        out = schema.model_validate(doc, context=context)
        return out if then is None else then(out)
    except _FieldError as inner:
        raise field_error(inner, source=source, overrides=overrides) from None
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        inner = (err.get("ctx") or {}).get("error")
        if isinstance(inner, _FieldError):  # raised by a validator of the block at err["loc"] (() for the top)
            raise field_error(inner, source=source, overrides=overrides, at=err["loc"]) from None
        loc = err["loc"]
        if err["type"] == "extra_forbidden" and not _FIELD_NAME.match(str(loc[-1])):
            # a key no field could have (a line of some other file): never echo a file's content
            known = _fields_at(schema, loc)
            expected = f" (expected one of: {', '.join(known)})" if known else ""
            raise _fail(loc[:-1], f"a key that is not a field name{expected}", source, overrides) from None
        raise _fail(loc, _describe(err, schema), source, overrides) from None
    except (ArithmeticError, RecursionError) as exc:  # a validator that is not robust: still one line
        raise ConfigError(f"{source}: a value out of range ({exc.__class__.__name__}: {exc})") from None


def field_error(inner: _FieldError, *, source: str, overrides=(), at: tuple = ()) -> ConfigError:
    """A `_FieldError` (under the block at `at`) as the one-line error of `source` (or of `set`)."""
    got = "" if inner.got is _NOTHING else f" (got {_show(inner.got)})"
    return _fail((*at, *inner.loc), f"{inner.msg}{got}", source, overrides)


def _fail(loc: tuple, text: str, source: str, overrides) -> ConfigError:
    blamed = [tuple(field_parts(f) or ()) for f in overrides]
    where = tuple(loc)
    if any(p and (where[: len(p)] == p or p[: len(where)] == where) for p in blamed):
        return ParameterError("set", f"{_loc(loc)}: {text}")
    return ConfigError(f"{source}: {_loc(loc)}: {text}")
