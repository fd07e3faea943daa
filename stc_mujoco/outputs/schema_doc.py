"""The study schema in words, generated from the schema itself (so it cannot drift from it).

- `annotated(study)`: the resolved study as YAML, every field with its unit, default and
  description as a comment (`stc-mujoco check --show`);
- `reference(SweepFile, ALIASES)`: docs/schema.md, every field of a study file and of a sweep file with its
  type, unit, default, bounds and description (`make docs` writes it; a test checks the
  committed file is what the schema gives).
"""

from __future__ import annotations

import math
import types
import typing
from typing import Literal, get_args, get_origin

from pydantic import BaseModel

from stc_mujoco.config import Study
from stc_mujoco.outputs.textio import write_text

INDENT = "  "


def _is_model(tp) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _unit(field) -> str:
    extra = field.json_schema_extra
    return extra.get("unit", "") if isinstance(extra, dict) else ""


def _scalar(value) -> str:
    """A value as YAML writes it (floats round-trip, None is null)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, str):
        plain = (
            value
            and value.strip() == value
            and not any(c in value for c in ":#{}[],&*!|>'\"%@`")
            and (value.lower() not in ("null", "true", "false", "~", "yes", "no", "on", "off"))
        )
        try:
            float(value)
            plain = False
        except ValueError:
            pass
        return value if plain else '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    return str(value)


def _bounds(field) -> str:
    words = []
    for meta in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(meta, attr, None)
            if v is not None:
                words.append(f"{sym} {v:g}" if isinstance(v, (int, float)) else f"{sym} {v}")
        if getattr(meta, "min_length", None) is not None:
            words.append(f"at least {meta.min_length} item(s)")
    return ", ".join(words)


def _type(tp) -> str:
    origin = get_origin(tp)
    if origin is Literal:
        return " | ".join(repr(a) for a in get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " | ".join("null" if a is type(None) else _type(a) for a in get_args(tp))
    if origin is list:
        return f"list of {_type(get_args(tp)[0])}"
    if origin is dict:
        return "mapping"
    if tp is float:
        return "number"
    if tp is int:
        return "whole number"
    if tp is str:
        return "text"
    if tp is bool:
        return "true | false"
    if _is_model(tp):
        return "mapping"
    return str(tp)


def _comment(field) -> str:
    parts = []
    unit = _unit(field)
    if unit:
        parts.append(unit)
    if field.description:
        parts.append(field.description)
    if not _is_model(field.annotation):
        parts.append(f"default {_scalar(field.default)}")
    return "  # " + "; ".join(parts) if parts else ""


def annotated(model: BaseModel, depth: int = 0) -> str:
    """`model` (a study, or any block of it) as YAML with each field's unit, default and description."""
    lines = []
    pad = INDENT * depth
    if depth == 0 and model.__doc__:
        lines.append("# " + model.__doc__.strip().splitlines()[0])
    for name, field in type(model).model_fields.items():
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            doc = (type(value).__doc__ or "").strip().splitlines()
            lines.append(f"{pad}{name}:" + (f"  # {doc[0]}" if doc else ""))
            lines.append(annotated(value, depth + 1))
        else:
            mark = "" if value == field.default else "  (changed)"
            lines.append(f"{pad}{name}: {_scalar(value)}{_comment(field)}{mark}")
    return "\n".join(lines)


def _rows(schema: type[BaseModel], prefix: str, out: list) -> None:
    for name, field in schema.model_fields.items():
        path = f"{prefix}{name}"
        sub = [a for a in (get_args(field.annotation) or (field.annotation,)) if _is_model(a)]
        if sub:
            _rows(sub[0], path + ".", out)
            continue
        out.append(
            [
                f"`{path}`",
                _type(field.annotation).replace("|", "or"),
                _unit(field),
                f"`{_scalar(field.default)}`",
                _bounds(field),
                (field.description or "").replace("|", "\\|"),
            ]
        )


def table(schema: type[BaseModel], prefix: str = "") -> str:
    """A Markdown table of every leaf field of `schema`."""
    rows: list[list[str]] = []
    _rows(schema, prefix, rows)
    head = "| field | type | unit | default | bounds | meaning |\n|---|---|---|---|---|---|\n"
    return head + "".join("| " + " | ".join(r) + " |\n" for r in rows)


def reference(sweep_file: type[BaseModel], aliases: dict[str, str]) -> str:
    """docs/schema.md: the study file and the sweep file (`sweeps.plan.SweepFile`, its short axis names
    `sweeps.axes.ALIASES`: given by the caller, the sweeps sit above this layer), field by field."""
    SweepFile, ALIASES = sweep_file, aliases  # noqa: N806 (the names the text below reads)
    alias_rows = "".join(f"| `{k}` | `{v}` |\n" for k, v in ALIASES.items())
    return (
        "# The file formats, field by field\n\n"
        "Generated from the schema by `make docs` (`stc_mujoco.outputs.schema_doc`); a test checks that this file "
        "is what the schema gives. `stc-mujoco check FILE --show` prints a study with the same notes beside its "
        "values. Every field is optional (its default applies); an unknown field, a wrong type or a value out of "
        "its bounds is refused with one line naming the file and the field. Numbers are read as YAML 1.2 writes "
        "them (`1e-3` is a number); only `true` and `false` are booleans.\n\n"
        "Units: frequencies are named in their unit: `reference.frequency` is an angular frequency in rad/s "
        "(x_d = A sin(frequency t)), `perturbation.disturbance.frequency` a frequency in Hz (A sin(2 pi "
        "frequency t)).\n\n"
        "## A study file\n\n" + table(Study) + "\n"
        "## A sweep file\n\n"
        "A sweep file names a base study (a path relative to the sweep file), optional `set:` overrides of its "
        "fields (dotted paths, as `--set`), the controllers, and the axes. An axis is a dotted path into the run "
        "(`plant.*`, `perturbation.*`, `initial.*`, `controller_model.*`) or one of the short names below; its "
        "values are a list, or a range `{from, to, num, scale: linear | log}`; a value is absolute (`0.3`) or a "
        "factor of the base study's value (`x1.5`). Axes make a full grid, or `random: {count, seed}` draws "
        "points.\n\n" + table(SweepFile) + "\n"
        "Short axis names:\n\n| short name | field |\n|---|---|\n" + alias_rows
    )


def write_reference(path, sweep_file: type[BaseModel], aliases: dict[str, str]) -> None:
    """Write `reference(sweep_file, aliases)` to `path` atomically."""
    write_text(path, reference(sweep_file, aliases))
