"""The study schema: a YAML file parsed into typed, validated, frozen records.

Every command that reads a study goes through `stc_mujoco.resolve.load_study` (which also resolves what
needs the layers above config: the plant's own model, the controllers' names). Unknown keys, wrong
types and out-of-range values fail at load time with a `ConfigError` whose
message names the file, the field path, what was expected and what was given:

    studies/x.yaml: plant.pole_mass: must be > 0 (got -1)

The YAML itself is read by `yamlio` (bounded size, depth and alias expansion; YAML 1.2
numbers; duplicate keys refused): see its docstring for the limits.

The modules, each imported only by those after it (every name is re-exported here:
`from stc_mujoco.config import Study`):

- `errors`: `ConfigError`, `ParameterError`, `_FieldError` (a validator's error at a field) and
  pydantic's errors in the tool's words (`_describe`, did-you-mean);
- `base`: `Strict` (the base of every file schema), `_field` and `unit_of` (units as field
  metadata), `_Recorded` (fields recorded only off their defaults), the size limits `MAX_*`, `SEED_MAX`;
- `plant`: `Joints`, `Plant`, `ControllerModel`;
- `gains`: the gain blocks (`FLGains` ... `LQRGains`, `OuterGains`), `Gains`, `GAIN_BLOCKS`;
- `perturbation`: `Noise`, `Disturbance`, `Perturbation`;
- `checks`: what `Study` and every sweep point check of a run (`run_fault`, `lag_error`);
- `study`: `Study` and its own blocks (`Reference`, `Initial`, `Metrics`, `Attraction`), its validators
  (the study as it is resolved is `stc_mujoco.resolve`'s);
- `overrides`: `--set` (`field_parts`, `split_override`, `apply_overrides`);
- `load`: `SHIPPED`, `locate`, `resolve_paths`, `read_yaml`, `parse`, `field_error`.
"""

from stc_mujoco.config.base import MAX_DELAY, MAX_PHYSICS_STEPS, MAX_TICKS, SEED_MAX, Strict, unit_of
from stc_mujoco.config.checks import lag_error, run_fault
from stc_mujoco.config.errors import ConfigError, ParameterError
from stc_mujoco.config.gains import (
    GAIN_BLOCKS,
    BSTGains,
    FLGains,
    Gains,
    LQRGains,
    OuterGains,
    SMCGains,
    STGains,
)
from stc_mujoco.config.load import SHIPPED, field_error, locate, parse, read_yaml, resolve_paths
from stc_mujoco.config.overrides import apply_overrides, field_parts, split_override
from stc_mujoco.config.perturbation import Disturbance, Noise, Perturbation
from stc_mujoco.config.plant import ControllerModel, Joints, Plant
from stc_mujoco.config.study import Attraction, Initial, Metrics, Reference, Study

__all__ = [
    "GAIN_BLOCKS",
    "MAX_DELAY",
    "MAX_PHYSICS_STEPS",
    "MAX_TICKS",
    "SEED_MAX",
    "SHIPPED",
    "Attraction",
    "BSTGains",
    "ConfigError",
    "ControllerModel",
    "Disturbance",
    "FLGains",
    "Gains",
    "Initial",
    "Joints",
    "LQRGains",
    "Metrics",
    "Noise",
    "OuterGains",
    "ParameterError",
    "Perturbation",
    "Plant",
    "Reference",
    "SMCGains",
    "STGains",
    "Strict",
    "Study",
    "apply_overrides",
    "field_parts",
    "lag_error",
    "field_error",
    "locate",
    "parse",
    "read_yaml",
    "resolve_paths",
    "run_fault",
    "split_override",
    "unit_of",
]
