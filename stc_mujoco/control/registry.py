"""The one registry of controller names: the paper's controllers and the user's own.

Every place that takes a controller name (study files, sweep and tune files, `--controller`)
goes through `check` or `expand`, so "unknown controller" is one message with a "did you
mean" everywhere. A name is either a built-in (`controllers.REGISTRY`), one added with
`register`, or a reference `module:attribute` to a definition in the user's own module (see
`control.plugins`), looked for in `roots` (the folders of the files that name it), then the
working directory, then the Python path. `load=False` only finds the module (`check` runs no
code of the user's); `load=True` imports it.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from stc_mujoco.control import controllers, plugins
from stc_mujoco.control.plugins import UnknownController

ALL = "all"  # in a list of names: every controller of the paper
BASELINES = "baselines"  # in a list of names: the linear baselines (lqr, linear), opt-in until they join `all`


def slug(name: str) -> str:
    """`name` as a file and entity name: `mylab.laws:pd_ff` -> `mylab.laws.pd_ff` (built-ins unchanged)."""
    return name.replace(":", ".")


def builtin() -> tuple[str, ...]:
    """The names of the built-in controllers (the paper's, then the baselines), in the order the study reports them."""
    return tuple(controllers.REGISTRY)


GROUPS = {
    ALL: tuple(n for n, s in controllers.REGISTRY.items() if not s.baseline),
    BASELINES: tuple(n for n, s in controllers.REGISTRY.items() if s.baseline),
}


def register(name: str, definition) -> None:
    """Make `definition` (a `controllers.Definition`) known as `name` in this process."""
    if not isinstance(definition, controllers.Definition):
        raise TypeError(f"register: expected a controllers.Definition for {name!r}, got {type(definition).__name__}")
    if name in controllers.REGISTRY or ":" in name or not name:
        raise UnknownController(name, f"cannot register {name!r}: a built-in name or not a plain name")
    plugins.store(name, definition)


def names() -> tuple[str, ...]:
    """Every name a study can use without a `module:attribute` reference."""

    return builtin() + tuple(n for n in plugins.registered() if n not in controllers.REGISTRY)


def check(name, *, roots=(), load: bool = True) -> str:
    """`name` if the registry knows it (a built-in, registered, or a `module:attribute` that is found:
    imported with `load`, else only located), else `UnknownController` with the closest known names."""
    if not isinstance(name, str):
        raise UnknownController(name, f"expected a controller name (got {type(name).__name__})")
    known = names()
    if name in known:
        return name
    if ":" in name:
        (plugins.resolve if load else plugins.locate)(name, roots)  # its own error says what is wrong
        return name
    near = difflib.get_close_matches(name, known, n=3, cutoff=0.5)
    hint = f"did you mean {' or '.join(repr(n) for n in near)}? " if near else ""
    raise UnknownController(
        name,
        f"unknown controller ({hint}expected one of: {', '.join(known)}, {', '.join(GROUPS)}, or module:attribute)",
    )


def expand(items: Iterable, *, roots=(), load: bool = True) -> tuple[str, ...]:
    """A list of names with the groups expanded (`all`: the paper's controllers, `baselines`), each checked
    (`check`), none twice."""
    out: list[str] = []
    for item in items:
        for name in (
            GROUPS[item] if isinstance(item, str) and item in GROUPS else (check(item, roots=roots, load=load),)
        ):
            if name in out:
                raise UnknownController(name, "named twice")
            out.append(name)
    if not out:
        raise UnknownController(None, "expected at least one controller")
    return tuple(out)


def worst_error(names, kind: str) -> str | None:
    """Why the disturbance `kind` cannot drive the controllers `names` (groups such as `all` included), or None.

    `worst` reads the controller's own sliding variable (`sim.perturbations.worst_step`): every
    controller must be a built-in law with one (not fl or lqr, nor a user's law, whose surface the
    engine does not compile). Checked where the controllers of a run are known (`run`, a sweep's
    points, the engine), not by `Study`, whose controllers `--controller` may replace."""
    if kind != "worst":
        return None
    for name in names:
        for n in GROUPS.get(name, (name,)):
            spec = controllers.REGISTRY.get(n)
            if spec is None or spec.family in ("fl", "lqr"):
                return (
                    f"worst reads the controller's sliding variable, and {n} has none the engine reads (run it with "
                    "the SMC and backstepping laws only)"
                )
    return None
