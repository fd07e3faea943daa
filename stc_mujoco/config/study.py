"""`Study`, one closed-loop study, with its own blocks (the reference, the initial state, how the metrics
read a run, the region-of-attraction grid) and its validators: each field, the timing, the delay and the lag
against the run. What needs the layers above config (the plant's own model read, the controller model derived
from it, the controllers' names, the gains of a user's controller) is `stc_mujoco.resolve`'s: every study that
runs goes through it."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from pydantic import (
    Field,
    PrivateAttr,
    ValidationInfo,
    model_serializer,
    model_validator,
)

from stc_mujoco.config.base import MAX_PHYSICS_STEPS, MAX_TICKS, SEED_MAX, Strict, _field
from stc_mujoco.config.checks import run_fault
from stc_mujoco.config.errors import _FieldError
from stc_mujoco.config.gains import Gains
from stc_mujoco.config.perturbation import Perturbation
from stc_mujoco.config.plant import ControllerModel, Plant


class Reference(Strict):
    """x_d(t) = amplitude sin(frequency t)."""

    amplitude: float = _field(math.pi / 30, "rad", "amplitude of the reference angle", ge=0, le=1.5)
    frequency: float = _field(1.0, "rad/s", "angular frequency of the reference (rad/s, not Hz)", ge=0, le=1e4)


class Initial(Strict):
    """Initial state; the cart starts at rest unless said."""

    theta: float = _field(0.2, "rad", "pole angle from upright", ge=-2 * math.pi, le=2 * math.pi)
    theta_dot: float = _field(0.1, "rad/s", "pole rate", ge=-1e3, le=1e3)
    cart_x: float = _field(0.0, "m", "cart position", ge=-1e3, le=1e3)
    cart_v: float = _field(0.0, "m/s", "cart velocity", ge=-1e3, le=1e3)


class Metrics(Strict):
    """How the metrics read a run."""

    band_fraction: float = _field(0.02, "", "reach band as a fraction of the reference amplitude", gt=0, le=10)
    s_tol: float = _field(1e-4, "rad/s", "|s| below this counts as on the surface", gt=0)
    steady_window: float = _field(
        5.0,
        "s",
        "the steady state is the last window of the horizon (at most half the horizon: a shorter run "
        "uses its second half)",
        gt=0,
    )


class Attraction(Strict):
    """The grids of initial states of the region-of-attraction analysis (report 6.7; `study.analyses.roa`):
    theta(0) by theta'(0) with the cart at rest at 0, and theta(0) by cart_x(0) with the pole at rest, each
    across 1.25 times theory's extent (theta* of the force limit, the capturable rate at theta = 0; the cart
    strictly inside the rail). Runs: (controllers + baselines) x (points^2 + points x cart_points)."""

    points: int = _field(
        9, "", "initial states along theta(0) and along theta'(0) (odd: 0 is one of them)", ge=3, le=201
    )
    cart_points: int = _field(5, "", "initial states along cart_x(0), inside the rail", ge=1, le=201)


class Study(Strict):
    """One closed-loop study: plant, controller model, reference, initial state, timing, gains, what to run."""

    name: str = Field("study", description="the study's name (titles, recordings)", max_length=200)
    description: str = Field("", description="free text", max_length=10_000)
    plant: Plant = Field(Plant(), description="the simulated plant")
    controller_model: ControllerModel = Field(
        ControllerModel(), description="what every controller's model assumes (Table 1 unless said)"
    )
    reference: Reference = Field(Reference(), description="the reference x_d(t)")
    initial: Initial = Field(Initial(), description="the initial state")
    horizon: float = _field(20.0, "s", "length of a run", gt=0)
    physics_dt: float = _field(0.001, "s", "MuJoCo time step", ge=1e-6, le=0.1)
    control_dt: float = _field(0.001, "s", "controller period (zero-order hold), a whole multiple of physics_dt", gt=0)
    integrator: Literal["RK4", "Euler", "implicit", "implicitfast"] = Field("RK4", description="MuJoCo's integrator")
    seed: int = Field(0, ge=0, le=SEED_MAX, description="seed of the noise and white disturbance generators")
    gains: Gains = Field(Gains(), description="the controllers' gains")
    perturbation: Perturbation = Field(Perturbation(), description="delay, sensor and disturbance")
    metrics: Metrics = Field(Metrics(), description="how the metrics read a run")
    roa: Attraction = Field(Attraction(), description="the region-of-attraction analysis' grid of initial states")
    controllers: list[str] = Field(
        ["all", "baselines"],  # the paper's study's (studies/paper.yaml): its eleven and the linear baselines
        min_length=1,
        max_length=1000,
        description="controllers to run: names, all (the paper's), baselines (lqr, linear), or module:attribute",
    )
    # The folders a `module:attribute` controller is looked for in before the working directory
    # (the study file's; see `control.plugins`): not a field, it travels with the study (copies,
    # pickles to worker processes) and never into its dump.
    _roots: tuple[str, ...] = PrivateAttr(default=())
    # Whether `stc_mujoco.resolve` resolved it (its model read, its controllers expanded and checked): a
    # study built here alone is only its fields, checked one by one and against the timing.
    _resolved: bool = PrivateAttr(default=False)

    @model_serializer(mode="wrap")
    def _dump(self, handler, info):
        # `roa` came with the region-of-attraction analysis: left out of JSON dumps (metrics.json, sweep and
        # tune digests) at its defaults, so the records of every study before it stay byte-identical.
        doc = handler(self)
        if info.mode == "json" and self.roa == Attraction():
            doc.pop("roa", None)
        return doc

    def __eq__(self, other) -> bool:  # the fields: where a study was loaded from is not part of what it is
        return type(other) is type(self) and self.__dict__ == other.__dict__

    @property
    def roots(self) -> tuple[str, ...]:
        """The folders (absolute) where the study's own `module:attribute` controllers are looked for first."""
        return self._roots

    def located(self, *folders) -> Study:
        """This study with `folders` (those of a sweep or tune file that names controllers of its own)
        searched first, then its own."""
        out = self.model_copy()
        out._roots = tuple(dict.fromkeys((*(str(Path(f).resolve()) for f in folders), *self._roots)))
        return out

    @model_validator(mode="before")
    @classmethod
    def _model_of_plant(cls, data):
        """`controller_model: mjcf` is the block `{source: mjcf}`: derived from the plant where the study is resolved."""
        if isinstance(data, dict) and data.get("controller_model") == "mjcf":
            data = {**data, "controller_model": {"source": "mjcf"}}
        return data

    @model_validator(mode="after")
    def _timing(self, info: ValidationInfo):
        # Both ratios are bounded before they are rounded: 0.001 / 5e-324 is inf, and a ratio
        # beyond 2**53 is no longer a meaningful "whole multiple".
        ratio = self.control_dt / self.physics_dt
        if not ratio <= MAX_PHYSICS_STEPS:
            raise _FieldError(("control_dt",), f"must be at most {MAX_PHYSICS_STEPS:,} physics steps", self.control_dt)
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            raise _FieldError(
                ("control_dt",), f"must be a whole multiple of physics_dt ({self.physics_dt:g})", self.control_dt
            )
        ticks = self.horizon / self.control_dt
        if not ticks <= MAX_TICKS:
            raise _FieldError(
                ("horizon",),
                f"must be at most {MAX_TICKS:,} control periods of {self.control_dt:g} s "
                f"({MAX_TICKS * self.control_dt:g} s)",
                self.horizon,
            )
        if abs(ticks - round(ticks)) > 1e-6 * max(1.0, ticks) or round(ticks) < 1:
            raise _FieldError(
                ("horizon",), f"must be a whole multiple of control_dt ({self.control_dt:g})", self.horizon
            )
        steps = round(ticks) * round(ratio)
        if steps > MAX_PHYSICS_STEPS:
            raise _FieldError(
                ("horizon",),
                f"must be at most {MAX_PHYSICS_STEPS:,} physics steps of {self.physics_dt:g} s "
                f"({MAX_PHYSICS_STEPS * self.physics_dt:g} s)",
                self.horizon,
            )
        fault = run_fault(self, self.plant, self.perturbation)
        if fault:
            raise _FieldError(*fault)
        self._roots = tuple(str(Path(r).resolve()) for r in (info.context or {}).get("roots", ()))
        return self

    @property
    def reach_band(self) -> float:
        """The band of |e| (rad) that "time to reach the desired value" waits for: a fraction of the amplitude."""
        return self.metrics.band_fraction * self.reference.amplitude

    @property
    def steady_window(self) -> float:
        """The steady-state window (s) the metrics use: `metrics.steady_window`, at most half the horizon."""
        return min(self.metrics.steady_window, 0.5 * self.horizon)

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_dt / self.physics_dt))

    @property
    def ticks(self) -> int:
        """Control periods in the horizon; the trace has ticks + 1 samples."""
        return int(round(self.horizon / self.control_dt))
