"""The simulated plant (`Plant`, with the `Joints` of your own MJCF model) and what the controllers' model
assumes of it (`ControllerModel`)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, Field, model_validator

from stc_mujoco.config.base import Strict, _field, _Recorded
from stc_mujoco.config.errors import _FieldError


class Joints(Strict):
    """The joints of your own model by name, where its structure alone does not tell them apart."""

    cart: str | None = Field(
        None, description="the slide joint the cart moves on (null: found by structure)", max_length=1000
    )
    pole: str | None = Field(
        None, description="the hinge joint of the pole, on the cart (null: found by structure)", max_length=1000
    )


class Plant(_Recorded):
    """The simulated plant. Defaults are Table 1 with no perturbation.

    The physical ranges are those over which MuJoCo compiles the cart-pole (every corner of
    them is tested); outside them the model is not a rigid body MuJoCo accepts. With `mjcf`
    (your own model), every other field defaults to what the model says (measured by MuJoCo:
    `physics.mjcf.of_model`, where the study is resolved: `stc_mujoco.resolve`); a field given in
    the study replaces it.
    """

    _SINCE_DEFAULT = ("mjcf", "joints", "actuator", "pole_inertia_ratio", "hinge_armature", "slider_armature")

    cart_mass: float = _field(1.0, "kg", "M, the cart's mass", ge=1e-4, le=1e6)
    pole_mass: float = _field(0.1, "kg", "m, the pole's mass", ge=1e-4, le=1e4)
    pole_half_length: float = _field(
        0.5, "m", "L: the pole's centre of mass is L above the hinge, the pole 2L long", ge=1e-3, le=1e3
    )
    gravity: float = _field(9.8, "m/s^2", "g", gt=0, le=1e3)
    hinge_damping: float = _field(0.0, "N m s/rad", "viscous friction of the hinge", ge=0, le=1e6)
    slider_damping: float = _field(0.0, "N s/m", "viscous friction of the slider", ge=0, le=1e6)
    hinge_friction: float = _field(0.0, "N m", "dry friction of the hinge (MuJoCo frictionloss)", ge=0, le=1e6)
    slider_friction: float = _field(0.0, "N", "dry friction of the slider (MuJoCo frictionloss)", ge=0, le=1e6)
    gain: float = _field(1.0, "", "actuator gain: applied force = gain * command (1 = no gain error)", gt=0, le=1e6)
    force_limit: float | None = _field(
        None, "N", "actuator saturation: commands clamped to +-limit (null = none)", gt=0
    )
    actuator_tau: float = _field(
        0.0,
        "s",
        "first-order lag from the commanded to the applied force (0 = none; under RK4 at least physics_dt)",
        ge=0,
        le=1.0,
    )
    rail: float | None = _field(
        None, "m", "half-length of the rail: the end stops are at +-rail (null = endless)", gt=0, le=1e3
    )
    pole_inertia_ratio: float | None = _field(
        None,
        "",
        "the pole's moment of inertia about its centre of mass, across the hinge, over m L^2 (null: the paper's "
        "slender rod, 1/3; a capsule of radius r adds about r^2 / (4 L^2) and its caps)",
        gt=0,
        le=1e3,
    )
    hinge_armature: float = _field(0.0, "kg m^2", "inertia added to the hinge (MuJoCo armature: a rotor)", ge=0, le=1e6)
    slider_armature: float = _field(0.0, "kg", "inertia added to the slider (MuJoCo armature)", ge=0, le=1e6)
    mjcf: str | None = Field(
        None,
        description="your own cart-pole as an MJCF file, relative to the file that names it (null: the paper's, "
        "Table 1); every field above then defaults to what the model says",
        max_length=4096,
    )
    joints: Joints = Field(Joints(), description="the cart's and the pole's joints by name (mjcf only)")
    actuator: str | None = Field(
        None,
        description="the force actuator on the cart by name (mjcf only; null: found by structure)",
        max_length=1000,
    )

    @model_validator(mode="after")
    def _names_need_a_model(self):
        if self.mjcf is None:
            for name in ("joints", "actuator"):
                value = getattr(self, name)
                if value != type(self).model_fields[name].default:
                    shown = value.model_dump(exclude_none=True) if isinstance(value, BaseModel) else value
                    raise _FieldError((name,), "names a part of your own model: give the model in plant.mjcf", shown)
        return self

    @property
    def force_bound(self) -> float:
        """The force limit as a number (N): +inf when there is none."""
        return math.inf if self.force_limit is None else self.force_limit


class ControllerModel(_Recorded):
    """What the controller's model (Eq. 2.2 inside every law) assumes of the plant.

    It is fixed by the study and never follows `plant`: a study whose plant differs from its
    controller model is a model-mismatch test. The default is Table 1. `controller_model: mjcf`
    derives it from the plant the study names (exact model knowledge: `of_plant`).
    """

    _SINCE_DEFAULT = ("source", "pole_inertia_ratio")

    cart_mass: float = _field(1.0, "kg", "M the controller assumes", ge=1e-4, le=1e6)
    pole_mass: float = _field(0.1, "kg", "m the controller assumes", ge=1e-4, le=1e4)
    pole_half_length: float = _field(0.5, "m", "L the controller assumes", ge=1e-3, le=1e3)
    gravity: float = _field(9.8, "m/s^2", "g the controller assumes", gt=0, le=1e3)
    pole_inertia_ratio: float | None = _field(
        None,
        "",
        "the pole's inertia about its centre of mass over m L^2 the controller assumes (null: the paper's slender "
        "rod, 1/3)",
        gt=0,
        le=1e3,
    )
    source: Literal["given", "mjcf"] = Field(
        "given",
        description="given: the numbers above; mjcf: derived from the plant's MuJoCo model (`controller_model: "
        "mjcf`: its masses, centre of mass and inertia, armature folded in), fields given beside it kept",
    )

    @classmethod
    def of_plant(cls, plant: Plant, **given) -> ControllerModel:
        """The rigid body of `plant` as Eq. 2.2's parameters: M with the slider's armature (it moves with the
        cart), the pole's inertia with the hinge's (it turns with the pole); fields in `given` kept."""
        m, L = plant.pole_mass, plant.pole_half_length
        ratio = plant.pole_inertia_ratio
        if plant.hinge_armature:
            ratio = (1.0 / 3.0 if ratio is None else ratio) + plant.hinge_armature / (m * L * L)
        derived = {
            "cart_mass": plant.cart_mass + plant.slider_armature,
            "pole_mass": m,
            "pole_half_length": L,
            "pole_inertia_ratio": ratio,
            "gravity": plant.gravity,
        }
        return cls.model_validate({**derived, **given, "source": "mjcf"})
