"""stc-mujoco: the backstepping super-twisting cart-pole study, reproduced and stress-tested in MuJoCo.

The public API (see `stc_mujoco.api`), loaded on first use so that `import stc_mujoco` and the
command line start fast:

    load_study(source, set=...)          a validated Study from a file, a mapping or a Study
    simulate(study, controllers, ...)    Responses by name: named signals, metrics, to_pandas(), plot()
    sweep(path, ...)                     run a sweep file; its summary and rows
    tune(path, ...)                      run a tune file; its summary (best gains, objectives)
    define(law, gains=..., surface=...)  a controller of your own (see README "Your own controller")
    control_model_terms(x1, x2, c)       Eq. 2.2's f and b from the controller's model, for a law
    register(name, definition)           a controller of your own known by a plain name in this process
    Study, ConfigError                   the schema's root record (its fields; `load_study(Study(...))`
                                         resolves it: its controllers named, its own model read) and its error
"""

__version__ = "0.2.0"

_API = {
    "load_study": "stc_mujoco.api",
    "simulate": "stc_mujoco.api",
    "sweep": "stc_mujoco.api",
    "tune": "stc_mujoco.api",
    "Response": "stc_mujoco.api",
    "Responses": "stc_mujoco.api",
    "SweepResult": "stc_mujoco.api",
    "define": "stc_mujoco.control.controllers",
    "control_model_terms": "stc_mujoco.control.controllers",
    "register": "stc_mujoco.control.registry",
    "Study": "stc_mujoco.config",
    "ConfigError": "stc_mujoco.config",
}
__all__ = ["__version__", *_API]

# `tune` is both a function of the API and a subpackage: importing a subpackage for the first time
# binds its name in this package, over the function. The subpackage (an empty __init__) is imported
# here and its name dropped, so `stc_mujoco.tune` is the function however often it is called.
__import__("stc_mujoco.tune")
del globals()["tune"]


def __dir__() -> list[str]:
    """The API's names beside what is loaded (`dir(stc_mujoco)`, a notebook's completion)."""
    return sorted({*globals(), *_API})


def __getattr__(name: str):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'stc_mujoco' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
