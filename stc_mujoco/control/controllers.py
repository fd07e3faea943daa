"""Every controller of the paper, as data, and the user's own: one record and one law each.

A controller is its gains plus a function from (measured state, reference, memory) to
(force, new memory). All arrays share a leading batch axis (B,) — or any shape: everything
broadcasts — and the super-twisting integral `z` is memory passed in and returned, so runs
can be replayed and batched. Controllers never touch MuJoCo.

The paper's laws and the linear baselines are `laws.force` (one plain function, numpy or
numba; lqr's gain row is designed once by `control.lqr`); a user's own
controller is a `Definition` (see `define`): its law in the same plain-function form, its
gains schema, its sliding variable (or none) and whether it has memory.

Error conventions (docs/method.md section 4): feedback linearization, SMC and `linear` use
e = x1 - x_d, s = e' + lambda e; the backstepping controllers use e1 = x_d - x1,
s = c1 e1 + e1'. Each keeps its own. The measured state is (x1 rad, x2 rad/s, x3 m, x4 m/s):
the pole's angle and rate, the cart's position and velocity.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
from pydantic import BaseModel

from stc_mujoco.config import ConfigError, Gains
from stc_mujoco.control import laws
from stc_mujoco.control.plugins import Definition, own_interrupt, resolve  # noqa: F401 (Definition: re-exported)
from stc_mujoco.physics.analytic import Params


@dataclass(frozen=True)
class Spec:
    """What a registry name means: a family, a reaching law and its options."""

    family: str  # "fl", "smc", "bst", "lqr", or "user"
    # "sign", "eps-sign", "sat", "tanh", "tanh-delta", "tanh-rho", "st" (super-twisting), "linear", or None
    law: str | None
    corrected: bool  # bst only: add e1 to cancel the cross term (erratum 6)
    description: str
    baseline: bool = False  # a linear baseline, not a controller of the paper: not in `all` (registry.BASELINES)


# What each law code of `laws.CODES` means; the registry's names and order are `laws.CODES`'s
# (the laws compare codes: the order is theirs), so the names are written once.
_SPECS = {
    laws.FL: Spec("fl", None, False, "feedback linearization, tracking form (Eq. 2.3-2.5): e'' + k1 e' + k0 e = 0"),
    laws.SMC_SIGN: Spec("smc", "sign", False, "sliding mode, u_sw = k sign(s) (Table 2 row 1)"),
    laws.SMC_EPS_SIGN: Spec("smc", "eps-sign", False, "sliding mode, k s / (|s| + eps)"),
    laws.SMC_SAT: Spec("smc", "sat", False, "sliding mode, k sat(s / phi) boundary layer"),
    laws.SMC_TANH: Spec("smc", "tanh", False, "sliding mode, k tanh(s)"),
    laws.SMC_TANH_DELTA: Spec("smc", "tanh-delta", False, "sliding mode, k tanh(s / delta)"),
    laws.SMC_TANH_RHO: Spec("smc", "tanh-rho", False, "sliding mode, k tanh(rho s)"),
    laws.SMC_ST: Spec("smc", "st", False, "super-twisting SMC: alpha |s|^p sign(s) + z, z' = omega sign(s)"),
    laws.BST: Spec("bst", "st", False, "backstepping super-twisting SMC, the paper's proposal (Theorem 2.2)"),
    laws.BST_SIGN: Spec("bst", "sign", False, "backstepping SMC as printed in Eq. 2.12: k sign(s)"),
    laws.BST_CORRECTED: Spec(
        "bst", "st", True, "backstepping super-twisting with the e1 cross-term cancelled (erratum 6)"
    ),
    laws.LINEAR: Spec(
        "smc",
        "linear",
        False,
        "linear baseline: smc-sat's law inside its layer everywhere, e'' = -(lam + k/phi) e' - lam k/phi e",
        baseline=True,
    ),
    laws.LQR: Spec(
        "lqr",
        None,
        False,
        "linear baseline: discrete LQR on (theta, theta', x, x') at the upright, cart regulated, with feedforward",
        baseline=True,
    ),
}
REGISTRY: dict[str, Spec] = {name: _SPECS[code] for name, code in laws.CODES.items()}


class Output(NamedTuple):
    """One controller evaluation; arrays of the batch shape (a NamedTuple: cheap per sample)."""

    u: np.ndarray  # N, requested force
    z: np.ndarray  # memory after this sample (super-twisting integral; unchanged otherwise)


class _Rows:
    """What a Controller and a Bank share: the controller of a row range and of one row."""

    def rows(self, sl: slice) -> Controller | Bank:
        return self

    def member(self, i: int) -> Controller:
        return self

    def at(self, control_dt: float, frequency: float):
        """This controller for a loop of period `control_dt` (s) tracking a reference of `frequency` (rad/s)."""
        return self


@dataclass(frozen=True)
class Controller(_Rows):
    """A named controller of the paper (or a linear baseline) with its gains and the model it assumes
    (`controller_model`). lqr's gain is designed for the loop's control period and reference
    (`control_dt` s, `frequency` rad/s), and the outer loop's cart swing follows the reference: `at` sets
    them (`of_study` and the engine do)."""

    name: str
    spec: Spec
    gains: Gains
    model: Params
    control_dt: float | None = None
    frequency: float | None = None

    @property
    def outer(self) -> bool:
        """Whether the outer cart-position loop runs around this law (its gains not 0; never for lqr)."""
        return self.spec.family != "lqr" and self.gains.outer.active

    def at(self, control_dt: float, frequency: float) -> Controller:
        designed = self.spec.family == "lqr" or self.outer
        if not designed or (control_dt, frequency) == (self.control_dt, self.frequency):
            return self
        return replace(self, control_dt=float(control_dt), frequency=float(frequency))

    @property
    def gain_values(self) -> dict:
        """The gains this controller runs with, by block (json-safe)."""
        doc = self.gains.model_dump(mode="json", exclude={"custom", "per_controller"})
        if self.spec.family == "lqr":  # always written for lqr (JSON dumps omit the block at its defaults)
            doc["lqr"] = self.gains.lqr.model_dump(mode="json")
        return doc

    @property
    def code(self) -> int:
        """The law's code in `laws.CODES`."""
        return laws.CODES[self.name]

    @property
    def has_memory(self) -> bool:
        """True for the super-twisting laws, whose integral z is state."""
        return self.spec.law == "st"

    @property
    def has_surface(self) -> bool:
        return self.spec.family not in ("fl", "lqr")

    @property
    def has_lyapunov(self) -> bool:
        return self.spec.family == "bst"

    @cached_property
    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """(gains, model) as the float64 arrays `laws.force` reads; for lqr the gains hold its designed row."""
        g = laws.pack_gains(self.gains)
        if self.spec.family == "lqr":
            if self.control_dt is None:
                raise ValueError(f"{self.name}: designed for a control period: use .at(control_dt, frequency)")
            from stc_mujoco.control import lqr  # scipy.linalg (0.35 s to import) only where an lqr is designed

            w = self.gains.lqr
            g[laws.LQR_K : laws.LQR_K + 4] = lqr.gain(
                self.model, (w.q_theta, w.q_theta_dot, w.q_x, w.q_v), w.r, self.control_dt
            )
            g[laws.GAMMA] = lqr.cart_ratio(self.model, self.frequency)
            g[laws.OUTER_KP] = g[laws.OUTER_KD] = 0.0  # it regulates the cart itself: no outer loop
        elif self.outer:  # the cart's swing on the reference, which the outer loop leaves alone
            if self.frequency is None:
                raise ValueError(f"{self.name}: its outer loop follows the reference: use .at(control_dt, frequency)")
            from stc_mujoco.control import lqr  # as above

            g[laws.GAMMA] = lqr.cart_ratio(self.model, self.frequency)
        return g, laws.pack_model(self.model)

    def surface(self, x1, x2, x3, x4, xd, xd_dot):
        """The sliding variable s in this controller's own convention (NaN for fl and lqr)."""
        if not self.has_surface:
            return np.full(np.shape(x1), np.nan)
        return laws.surface(self.code, x1, x2, x3, x4, xd, xd_dot, self.packed[0])

    def lyapunov(self, x1, x2, x3, x4, xd, xd_dot):
        """V2 = e1^2/2 + s^2/2 of Theorem 2.2 (NaN where the controller has none), on the reference the law
        tracks (with the outer loop's correction, which reads the cart x3, x4)."""
        if not self.has_lyapunov:
            return np.full(np.shape(x1), np.nan)
        g = self.packed[0]
        s = laws.surface(self.code, x1, x2, x3, x4, xd, xd_dot, g)
        if self.outer:
            xd, _ = laws.outer_reference(x3, x4, xd, xd_dot, g)
        e1 = xd - x1
        return 0.5 * e1 * e1 + 0.5 * s * s

    def __call__(self, x1, x2, x3, x4, xd, xd_dot, xd_ddot, z, dt: float) -> Output:
        """Force for the measured state (x1 rad, x2 rad/s, cart x3 m, x4 m/s), reference (rad, rad/s,
        rad/s^2), memory z.

        `dt` is the controller period (s): z is integrated over it (explicit Euler, sampled).
        Arrays broadcast; the result has their common shape (`laws.force`).
        """
        g, c = self.packed
        return Output(*laws.force(self.code, x1, x2, x3, x4, xd, xd_dot, xd_ddot, z, dt, g, c))


# --- the user's own controllers ------------------------------------------------------------------


class UserCodeError(ConfigError):
    """A user's controller that raised, exited or returned something that is not a force; str(err)
    is one line naming the controller and what it did."""


def define(
    law: Callable,
    *,
    gains: type[BaseModel] | None = None,
    surface: Callable | None = None,
    memory: bool = False,
    description: str = "",
    name: str = "",
) -> Definition:
    """A controller of your own for study, sweep and tune files (by `module:attribute`) or `register`.

    `law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c) -> (u, z_new)`: the force (N) from the measured
    angle and rate (rad, rad/s), the reference and its two derivatives, the memory z and the control
    period dt (s). `g` holds the gains by name (`g.kp`: the fields of the pydantic model `gains`,
    defaults from it, values from the study's `gains.custom.<reference>`); `c` = (A, mL, Mg) is the
    controller's model (`control_model_terms` turns it into Eq. 2.2's f and b). Written with numpy
    functions on plain numbers (np.sin, np.tanh, np.sign, ...), the law runs on arrays in the numpy
    engine, and the native engine compiles it with numba.
    `surface(x1, x2, xd, xd_dot, g) -> s` (optional) is the sliding variable the metrics read;
    `memory=True` when the law keeps z between samples.
    """
    return Definition(law, gains, surface, memory, description or (law.__doc__ or "").strip().split("\n")[0], name)


def control_model_terms(x1, x2, c):
    """(f, b) of Eq. 2.2 for the controller's model c = (A, mL, Mg) (numpy or numba)."""
    cos = np.cos(x1)
    den = c[0] - c[1] * (cos * cos)
    return np.sin(x1) * (c[2] - c[1] * (x2 * x2) * cos) / den, cos / den


@dataclass(frozen=True)
class UserController(_Rows):
    """A user's controller: its definition, its gains (by name) and the model it assumes."""

    name: str
    definition: Definition
    values: tuple = ()  # the study's gains for it, as sorted (field, value) pairs
    model: Params = field(default_factory=Params)

    @property
    def spec(self) -> Spec:
        return Spec("user", None, False, self.definition.description or self.name)

    @property
    def has_memory(self) -> bool:
        return self.definition.memory

    @property
    def has_surface(self) -> bool:
        return self.definition.surface is not None

    has_lyapunov = False

    @property
    def gain_values(self) -> dict:
        """The gains this controller runs with, by name (json-safe)."""
        return dict(self.packed[0]._asdict()) if self.definition.gains is not None else {}

    @cached_property
    def packed(self) -> tuple[Any, np.ndarray]:
        """(gains, model): the gains as the named tuple the law reads, the model read-only (a law
        cannot change what the next sample sees)."""
        from pydantic import ValidationError

        try:
            gains = self.definition.parameters(dict(self.values))
        except ValidationError as exc:
            err = exc.errors(include_url=False)[0]
            where = ".".join(str(p) for p in err["loc"])
            raise UserCodeError(f"gains.custom.{self.name}.{where}: {err['msg']}") from None
        model = laws.pack_model(self.model)
        model.setflags(write=False)
        return gains, model

    def surface(self, x1, x2, x3, x4, xd, xd_dot):
        if not self.has_surface:
            return np.full(np.shape(x1), np.nan)
        s = self._guarded("surface", self.definition.surface, (_own(x1), _own(x2), xd, xd_dot, self.packed[0]))
        return _real(self.name, "surface", "s", s, np.shape(x1))  # a user's surface reads no cart

    def lyapunov(self, x1, x2, x3, x4, xd, xd_dot):
        return np.full(np.shape(x1), np.nan)

    def __call__(self, x1, x2, x3, x4, xd, xd_dot, xd_ddot, z, dt: float) -> Output:
        """As `Controller.__call__`. The law gets copies of the state and memory arrays (writing to
        them changes nothing else); what it raises, an exit, or a result that is not (u, z_new) of
        real numbers of the batch's shape is a `UserCodeError` naming it. The cart (x3, x4) is not
        passed: a user's law has its documented signature."""
        g, c = self.packed
        out = self._guarded("law", self.definition.law, (_own(x1), _own(x2), xd, xd_dot, xd_ddot, _own(z), dt, g, c))
        if not isinstance(out, (tuple, list)) or len(out) != 2:
            raise UserCodeError(f"controller {self.name}: its law returned {_what(out)}, expected a pair (u, z_new)")
        shape = np.shape(x1)
        return Output(_real(self.name, "law", "u", out[0], shape), _real(self.name, "law", "z_new", out[1], shape))

    def _guarded(self, what: str, fn, args):
        """`fn(*args)`, the user's code: what it raises, or an exit, becomes one line naming the controller."""
        try:
            return fn(*args)
        except KeyboardInterrupt:
            if not own_interrupt():
                raise  # Ctrl-C, or SIGTERM, in the coordinator
            raise UserCodeError(f"controller {self.name}: its {what} raised KeyboardInterrupt") from None
        except SystemExit as exc:
            raise UserCodeError(
                f"controller {self.name}: its {what} called sys.exit({exc.code!r}): user code must return, not exit"
            ) from None
        except Exception as exc:
            why = (str(exc).splitlines() or [""])[0]
            raise UserCodeError(
                f"controller {self.name}: its {what} raised {type(exc).__name__}" + (f": {why}" if why else "")
            ) from None


def _own(a):
    """A copy of an array argument (numbers are immutable already)."""
    return a.copy() if isinstance(a, np.ndarray) else a


def _what(x) -> str:
    """A value a user's law returned, as an error names it: its type (and shape), never its content."""
    if isinstance(x, np.ndarray):
        return f"an array of shape {x.shape} ({x.dtype})"
    if isinstance(x, (tuple, list)):
        return f"a {type(x).__name__} of {len(x)}"
    return f"a {type(x).__name__}"


def _real(name: str, what: str, label: str, value, shape: tuple):
    """`value` as real float64 numbers of the batch's `shape` (a number broadcasts), or UserCodeError."""
    if type(value) is np.float64 or type(value) is float:  # what a law returns on one run: no more to check
        return value
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape:  # on a batch
        return value
    arr = np.asarray(value) if isinstance(value, (np.ndarray, np.generic, int, float, complex)) else None
    if arr is None or arr.dtype.kind not in "fiu":
        kind = "complex numbers" if arr is not None and arr.dtype.kind == "c" else _what(value)
        raise UserCodeError(
            f"controller {name}: its {what} returned {kind} as {label}, expected real numbers (float) of the batch's "
            f"shape {shape}"
        )
    if arr.shape != shape:
        try:
            ok = np.broadcast_shapes(arr.shape, shape) == shape
        except ValueError:
            ok = False
        if not ok:
            raise UserCodeError(
                f"controller {name}: its {what} returned {label} of shape {arr.shape} for a batch of shape {shape}"
            )
    if arr.dtype != np.float64:
        arr = arr.astype(np.float64)
    return arr[()] if arr.ndim == 0 else arr


# --- batches ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Bank:
    """Several controllers driving one batch: row i of every array is run by `members[i]`.

    Each distinct controller is evaluated once per call on all of its rows (vectorized),
    so a study can run every controller in one batch of the engine.
    """

    members: tuple

    @cached_property
    def _parts(self) -> list[tuple[Controller, np.ndarray]]:
        rows: dict = {}
        for i, c in enumerate(self.members):
            rows.setdefault(c, []).append(i)
        return [(c, np.array(ix)) for c, ix in rows.items()]

    @property
    def name(self) -> str:
        return "+".join(c.name for c, _ in self._parts)

    def rows(self, sl: slice) -> Controller | Bank:
        """The controller(s) of the rows `sl`: a plain Controller where they are all one."""
        sub = self.members[sl]
        return sub[0] if all(c == sub[0] for c in sub) else Bank(sub)

    def member(self, i: int) -> Controller:
        return self.members[i]

    def at(self, control_dt: float, frequency: float) -> Bank:
        """Every member `at` the loop's period and reference."""
        return Bank(tuple(c.at(control_dt, frequency) for c in self.members))

    def __call__(self, x1, x2, x3, x4, xd, xd_dot, xd_ddot, z, dt: float) -> Output:
        """As `Controller.__call__`, with a leading row axis of len(members)."""
        u, z_next = np.empty(np.shape(x1)), np.empty(np.shape(x1))
        for c, ix in self._parts:
            out = c(x1[ix], x2[ix], x3[ix], x4[ix], xd, xd_dot, xd_ddot, z[ix], dt)
            u[ix], z_next[ix] = out.u, out.z
        return Output(u, z_next)

    def surface(self, x1, x2, x3, x4, xd, xd_dot):
        """s of every row in its own controller's convention; x1 .. x4 shape (B, ...)."""
        out = np.empty(np.shape(x1))
        for c, ix in self._parts:
            out[ix] = c.surface(x1[ix], x2[ix], x3[ix], x4[ix], xd, xd_dot)
        return out


def make(name: str, gains: Gains, *, model: Params, roots=(), code: dict | None = None):
    """The controller `name` (a built-in, registered, or `module:attribute`) with the study's gains and
    the model it assumes (its `controller_model`, through `analytic.Params.of`): both explicit.

    A `module:attribute` is looked for in `roots` first (`control.plugins`); `code` maps it to the
    fingerprint of the source it was planned with (a worker's task), which the module must have."""
    if name in REGISTRY:
        return Controller(name, REGISTRY[name], gains, model)
    definition = resolve(name, roots, expect=(code or {}).get(name))
    values = tuple(sorted((gains.custom.get(name) or {}).items()))
    return UserController(name, definition, values, model)


def of_study(name: str, study):
    """The controller `name` as the study `study` configures it: its gains, its `controller_model`, and the
    loop it runs in (the control period and the reference's frequency); a `module:attribute` is looked for
    beside the study file first (`Study.roots`)."""
    ctrl = make(name, study.gains.of(name), model=Params.of(study.controller_model), roots=study.roots)
    return ctrl.at(study.control_dt, study.reference.frequency)
