"""Your own cart-pole as MJCF: read, measured by MuJoCo, normalised to the tool's conventions, rebuilt for a plant.

A model is any MJCF file with a slide joint carrying a hinge joint and a force actuator on
the slide (`physics.cartpole` finds them, or the names the study gives). `facts` reads it
once and measures, with MuJoCo, the conventions the file uses instead of assuming ours:

- which way a positive command pushes the cart (gear and gain signs) and how many newtons
  one unit of `ctrl` is (gear x gain): the tool commands newtons (ctrl = u / gear);
- whether a positive force on the cart gives a positive theta'' at the upright (the hinge
  axis sign: ours is -y, dm_control's and Gymnasium's +y): measured by `mj_forward`
  with a force on the slide at the upright;
- where the pole is upright (the hinge angle at which the pole's centre of mass is straight
  above the hinge, against gravity);
- the cart's and the pole's masses, the pole's centre of mass and inertia about the hinge
  (MuJoCo's own body inertias, from geoms with `inertiafromgeom` or as written), damping,
  armature and frictionloss of both joints, the gravity, the force limit (gear x
  `ctrlrange`, `forcerange`), a first-order actuator filter (the lag), the slide's `range`
  (the rail).

Then every build (`build`) normalises the file through `mujoco.MjSpec` (`physics.normalise`):
the slide axis and the hinge axis flipped where they run the other way, a hinge `ref` so that
qpos = 0 is the pole upright, the actuator commanded in newtons, the bodies' inertias written out (so masses and
lengths can be changed), warm start and automatic reset off (as in the paper's model); so
the plant, the engine and the compiled loop read qpos[hinge] as theta with no further
convention. The plant's fields are applied over what the model says: a mass scales the
pole's (or adds to the cart's) bodies, a length scales the pole's bodies and geoms about the
hinge, and damping, friction, armature, gain, force limit, lag and rail replace the model's.
`Facts.notes` says what was normalised, `Facts.leaves_out` what the paper's model does not
have (joint springs, contacts, other degrees of freedom, ...).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass, field

import mujoco
import numpy as np

from stc_mujoco.config import ConfigError, Plant
from stc_mujoco.physics import cartpole, normalise
from stc_mujoco.physics.cartpole import WARNINGS, NotCartpole, Parts  # noqa: F401 (WARNINGS: for physics.model)
from stc_mujoco.physics.normalise import INTEGRATORS, ModelError  # noqa: F401 (INTEGRATORS: for physics.model)

ALIGNED = 1e-6  # |cos| below which two axes count as perpendicular (a horizontal rail, a level hinge)
_J, _A, _B = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_BODY


@dataclass(frozen=True)
class Facts:
    """What one MJCF file says, measured with MuJoCo (see the module docstring)."""

    path: str
    parts: Parts  # ids in the compiled model (normalising changes no id)
    labels: tuple[str, str, str]  # the slide joint, the hinge joint, the actuator, as the file names them
    flip_slide: bool  # a positive command pushed the cart towards -axis
    flip_hinge: bool  # a positive force gave theta'' < 0 at the upright
    upright: float  # the hinge's qpos as written at which the pole is upright (rad)
    newtons: float  # |gear x gain|: newtons per unit of ctrl as written
    down: tuple[float, float, float]  # the unit vector of gravity
    values: dict  # `config.Plant` fields -> what the model says
    own_ratio: float  # the pole bodies' own inertias about their centres, across the hinge, over m L^2
    spread_ratio: float  # their centres' spread about the pole's centre of mass, over m L^2
    timestep: float  # s, as written
    integrator: str  # as written
    notes: tuple[str, ...] = field(default=())  # what was normalised
    leaves_out: tuple[str, ...] = field(default=())  # what the paper's model does not have


def plant_values(path: str, cart: str | None = None, pole: str | None = None, actuator: str | None = None) -> dict:
    """The `config.Plant` fields the model at `path` gives (see `facts`)."""
    return dict(facts(path, cart, pole, actuator).values)


def facts(path: str, cart: str | None = None, pole: str | None = None, actuator: str | None = None) -> Facts:
    """The facts of the model at `path` (absolute), measured once per version of the file."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise ModelError(f"{path}: no such file") from None
    except OSError as exc:
        raise ModelError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return _facts(path, st.st_mtime_ns, st.st_size, cart, pole, actuator)


def of_model(plant: Plant) -> Plant:
    """`plant` (with `mjcf`) with what its model says under the fields it was given (`model_fields_set`): the
    plant a study of yours runs (`stc_mujoco.resolve`). A plant that has every field already is itself."""
    if plant.mjcf is None:
        return plant
    path = os.path.abspath(os.path.expanduser(plant.mjcf))
    values = plant_values(path, plant.joints.cart, plant.joints.pole, plant.actuator)
    if plant.mjcf == path and set(values) <= plant.model_fields_set:
        return plant
    given = {k: getattr(plant, k) for k in plant.model_fields_set}
    return Plant.model_validate({**values, **given, "mjcf": path})


def of_plant(plant: Plant) -> Facts:
    """The facts of the model a plant with `mjcf` names."""
    return facts(plant.mjcf, plant.joints.cart, plant.joints.pole, plant.actuator)


# --- reading and measuring ----------------------------------------------------------------------


def _at_upright(model: mujoco.MjModel, parts: Parts, *, push: float = 0.0) -> mujoco.MjData:
    """`mj_forward` at qpos = the model's qpos0 with the slide and the hinge at 0, at rest, `push` N on the slide."""
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    data.qpos[model.jnt_qposadr[parts.slide]] = 0.0
    data.qpos[model.jnt_qposadr[parts.hinge]] = 0.0
    data.qfrc_applied[model.jnt_dofadr[parts.slide]] = push
    mujoco.mj_forward(model, data)
    return data


@functools.lru_cache(maxsize=64)
def _facts(path, _mtime, _size, cart, pole, actuator) -> Facts:
    spec = normalise.load(path)
    model = normalise.compile_quietly(spec, path)
    try:
        parts = cartpole.find(model, cart, pole, actuator)
    except NotCartpole as exc:
        raise NotCartpole(f"{path}: {exc.message}", exc.field) from None
    labels = (
        cartpole.label(model, _J, parts.slide),
        cartpole.label(model, _J, parts.hinge),
        cartpole.label(model, _A, parts.actuator),
    )
    where = f"{path}: "
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # the model as written, at qpos0
    gravity = np.array(model.opt.gravity, dtype=float)
    g = float(np.linalg.norm(gravity))
    if not g > 0:
        raise ModelError(where + "no gravity (option gravity is 0): the pole has nothing to balance against")
    down = gravity / g
    up = -down
    slide_axis, hinge_axis = data.xaxis[parts.slide].copy(), data.xaxis[parts.hinge].copy()
    if abs(slide_axis @ up) > ALIGNED:
        raise ModelError(
            where + f"the slide joint {labels[0]} is not horizontal (axis {_vec(slide_axis)} in the world)"
        )
    if abs(hinge_axis @ up) > ALIGNED or abs(hinge_axis @ slide_axis) > ALIGNED:
        raise ModelError(
            where + f"the hinge joint {labels[1]} (axis {_vec(hinge_axis)}) does not turn the pole in the vertical "
            f"plane of the rail (axis {_vec(slide_axis)}): a cart-pole's hinge is level and across the rail"
        )
    pole_body = int(model.jnt_bodyid[parts.hinge])
    r = data.subtree_com[pole_body] - data.xanchor[parts.hinge]
    r -= (r @ hinge_axis) * hinge_axis
    L = float(np.linalg.norm(r))
    if not L > 1e-9:
        raise ModelError(where + f"the pole's centre of mass is on the hinge axis of {labels[1]}: nothing to balance")
    phi = math.atan2(float(hinge_axis @ np.cross(r, up)), float(r @ up))  # turn about the axis from r to up
    ref = float(model.qpos0[model.jnt_qposadr[parts.hinge]])
    _refuse_unsupported(spec, model, parts, labels, where)
    a = parts.actuator
    newtons = abs(float(model.actuator_gear[a, 0] * model.actuator_gainprm[a, 0]))
    # a positive command, measured: the generalized force it puts on the slide
    probe = mujoco.MjData(model)
    probe.qpos[:] = model.qpos0
    probe.ctrl[a] = min(1.0, model.actuator_ctrlrange[a, 1]) if model.actuator_ctrllimited[a] else 1.0
    if model.actuator_actadr[a] >= 0:
        probe.act[model.actuator_actadr[a]] = probe.ctrl[a]
    mujoco.mj_forward(model, probe)
    pushed = float(probe.qfrc_actuator[model.jnt_dofadr[parts.slide]])
    if not pushed != 0:
        raise NotCartpole(where + f"a command on actuator {labels[2]} puts no force on the cart")
    trial = Facts(
        path, parts, labels, pushed < 0, False, ref + phi, newtons, tuple(map(float, down)), {}, 0.0, 0.0, 0.0, ""
    )
    # does a positive force on the cart give theta'' > 0 at the upright? Measured with the hinge as written.
    norm = _normalised(trial)
    d = _at_upright(norm, parts, push=1.0).qacc - _at_upright(norm, parts).qacc
    response = float(d[norm.jnt_dofadr[parts.hinge]])
    if not response != 0:
        raise ModelError(where + "a force on the cart does not turn the pole (theta'' = 0 at the upright)")
    if response < 0:
        trial = dataclasses.replace(trial, flip_hinge=True)
        norm = _normalised(trial)
    return _measured(trial, model, norm, g, phi)


def _refuse_unsupported(spec, model, parts, labels, where) -> None:
    a = parts.actuator
    act = {x.id: x for x in spec.actuators}[a]
    if act.delay > 0 or act.armature > 0 or np.any(np.asarray(act.damping) != 0):
        raise NotCartpole(
            where + f"actuator {labels[2]} has a delay, armature or damping of its own: put armature and damping on "
            "the slide joint, a delay in perturbation.delay"
        )
    lo, hi = model.actuator_ctrlrange[a]
    if model.actuator_ctrllimited[a] and not (lo < 0 < hi and math.isclose(-lo, hi, rel_tol=1e-12)):
        raise ModelError(
            where + f"actuator {labels[2]} has a ctrlrange [{lo:g}, {hi:g}] not symmetric about 0: the force limit is "
            "+-force_limit (set plant.force_limit)"
        )
    lo, hi = model.actuator_forcerange[a]
    if model.actuator_forcelimited[a] and not (lo < 0 < hi and math.isclose(-lo, hi, rel_tol=1e-12)):
        raise ModelError(
            where + f"actuator {labels[2]} has a forcerange [{lo:g}, {hi:g}] not symmetric about 0 (set "
            "plant.force_limit)"
        )
    lo, hi = model.jnt_range[parts.slide]
    if model.jnt_limited[parts.slide] and not math.isclose(-lo, hi, rel_tol=1e-12):
        raise ModelError(
            where + f"the slide joint {labels[0]} has a range [{lo:g}, {hi:g}] not symmetric about 0: the rail is "
            "+-rail (set plant.rail)"
        )


def _measured(f: Facts, written: mujoco.MjModel, norm: mujoco.MjModel, g: float, phi: float) -> Facts:
    """`f` with the values, the inertia split, the notes and what the paper's model leaves out."""
    p, where = f.parts, f"{f.path}: "
    data = _at_upright(norm, p)
    hd, sd = int(norm.jnt_dofadr[p.hinge]), int(norm.jnt_dofadr[p.slide])
    pole_body, cart_body = int(norm.jnt_bodyid[p.hinge]), int(norm.jnt_bodyid[p.slide])
    axis = data.xaxis[p.hinge]
    anchor = data.xanchor[p.hinge]
    m = float(norm.body_subtreemass[pole_body])
    total = float(norm.body_subtreemass[cart_body])
    r = data.subtree_com[pole_body] - anchor
    r -= (r @ axis) * axis
    L = float(np.linalg.norm(r))
    up = -np.array(f.down)
    if not r @ up > L * (1 - 1e-9):
        raise ModelError(where + "could not place the pole upright at qpos = 0 (internal)")
    own = spread = 0.0
    for b in _subtree(norm, pole_body):
        R = data.ximat[b].reshape(3, 3)
        own += float(axis @ R @ np.diag(norm.body_inertia[b]) @ R.T @ axis)
        d = data.xipos[b] - data.subtree_com[pole_body]
        d -= (d @ axis) * axis
        spread += float(norm.body_mass[b] * (d @ d))
    mL2 = m * L * L
    # the hinge's diagonal of the mass matrix is the pole's inertia about the hinge plus the armature
    M = np.zeros((norm.nv, norm.nv))
    mujoco.mj_fullM(norm, data, M)
    J = own + spread + mL2
    if not math.isclose(M[hd, hd], J + norm.dof_armature[hd], rel_tol=1e-9) or not math.isclose(
        M[sd, hd], -m * L, rel_tol=1e-9
    ):
        raise ModelError(where + "the pole's inertia about the hinge is not what its bodies give (internal)")
    a = p.actuator
    limits = []
    if written.actuator_ctrllimited[a]:
        limits.append(f.newtons * float(written.actuator_ctrlrange[a, 1]))
    if written.actuator_forcelimited[a]:
        limits.append(float(written.actuator_forcerange[a, 1]))
    if written.jnt_actfrclimited[p.slide]:
        limits.append(float(written.jnt_actfrcrange[p.slide, 1]))
    filtered = int(written.actuator_dyntype[a]) in cartpole.FORCE_DYNAMICS[1:]
    values = {
        "cart_mass": _short(total - m),
        "pole_mass": _short(m),
        "pole_half_length": _short(L),
        "pole_inertia_ratio": _short((own + spread) / mL2),
        "gravity": g,
        "hinge_damping": float(norm.dof_damping[hd]),
        "slider_damping": float(norm.dof_damping[sd]),
        "hinge_friction": float(norm.dof_frictionloss[hd]),
        "slider_friction": float(norm.dof_frictionloss[sd]),
        "hinge_armature": float(norm.dof_armature[hd]),
        "slider_armature": float(norm.dof_armature[sd]),
        "gain": 1.0,
        "force_limit": _short(min(limits)) if limits else None,
        "actuator_tau": float(written.actuator_dynprm[a, 0]) if filtered else 0.0,
        "rail": float(written.jnt_range[p.slide, 1]) if written.jnt_limited[p.slide] else None,
    }
    integrator = mujoco.mjtIntegrator(written.opt.integrator).name.removeprefix("mjINT_")
    names = {"RK4": "RK4", "EULER": "Euler", "IMPLICIT": "implicit", "IMPLICITFAST": "implicitfast"}
    return dataclasses.replace(
        f,
        values=values,
        own_ratio=own / mL2,
        spread_ratio=spread / mL2,
        timestep=float(written.opt.timestep),
        integrator=names.get(integrator, integrator),
        notes=_notes(f, written, phi),
        leaves_out=_leaves_out(written, p, f.labels),
    )


def _short(x: float) -> float:
    """`x` to 13 significant digits: a value the model's sums give as 0.5000000000000002 reads 0.5 (the
    change is below 1e-13 relative, far below any physical meaning)."""
    return float(f"{x:.13g}")


def _notes(f: Facts, written, phi: float) -> tuple[str, ...]:
    slide, hinge, act = f.labels
    notes = []
    if f.flip_slide:
        notes.append(f"slide joint {slide}: axis reversed (a positive command pushed the cart towards -axis)")
    if f.flip_hinge:
        notes.append(
            f"hinge joint {hinge}: axis reversed, so that a positive force on the cart gives a positive theta'' at "
            "the upright (as written it gave a negative one)"
        )
    if abs(phi) > 1e-12:
        notes.append(
            f"hinge joint {hinge}: ref set so that qpos = 0 is the pole upright ({f.upright:.6g} rad as written)"
        )
    if f.newtons != 1:
        notes.append(
            f"actuator {act}: {f.newtons:g} N per unit of ctrl (gear x gain): the force is commanded in newtons "
            f"(ctrl = u / {f.newtons:g})"
        )
    return tuple(notes)


def _leaves_out(model, p: Parts, labels) -> tuple[str, ...]:
    out = []
    others = [j for j in range(model.njnt) if j not in (p.slide, p.hinge)]
    if others:
        names = ", ".join(cartpole.label(model, _J, j) for j in others)
        joints = "joint" if len(others) == 1 else "joints"
        out.append(f"{len(others)} more {joints} ({names}): degrees of freedom the paper's model does not have")
    for j, name in ((p.slide, labels[0]), (p.hinge, labels[1])):
        if model.jnt_stiffness[j]:
            out.append(f"joint {name} has a spring (stiffness {model.jnt_stiffness[j]:g})")
    if model.jnt_limited[p.hinge]:
        lo, hi = model.jnt_range[p.hinge]
        out.append(f"the hinge joint {labels[1]} has a range [{lo:g}, {hi:g}] (a limit on the pole)")
    contact = not model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    colliding = int(np.count_nonzero((model.geom_contype != 0) | (model.geom_conaffinity != 0)))
    if contact and colliding > 1:
        out.append(f"contacts are on ({colliding} geoms can collide)")
    if model.opt.density or model.opt.viscosity or np.any(model.opt.wind):
        out.append("fluid forces (option density, viscosity or wind)")
    if model.ntendon or model.neq:
        out.append("tendons or equality constraints")
    if np.any(model.body_gravcomp):
        out.append("gravity compensation on some bodies")
    return tuple(out)


def _subtree(model, body: int) -> list[int]:
    return [b for b in range(model.nbody) if b == body or body in _ancestry(model, b)]


def _ancestry(model, b: int) -> list[int]:
    out = []
    while b > 0:
        b = int(model.body_parentid[b])
        out.append(b)
    return out


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:.3g}" for x in np.round(v, 12) + 0.0) + ")"


# --- building -------------------------------------------------------------------------------


def _normalised(f: Facts) -> mujoco.MjModel:
    spec = normalise.load(f.path)
    normalise.normalise(spec, f)
    return normalise.compile_quietly(spec, f.path)


def build(plant: Plant, *, physics_dt: float, integrator: str) -> mujoco.MjModel:
    """The normalised model of `plant.mjcf` with the plant's fields applied (`physics.normalise`), compiled
    (a plant built in code, `Plant(mjcf=...)`, with what its model says under its own fields: `of_model`)."""
    plant = of_model(plant)
    f = of_plant(plant)
    spec = normalise.load(f.path)
    ids, written = normalise.normalise(spec, f)
    pole = int(written.jnt_bodyid[f.parts.hinge])
    cart = int(written.jnt_bodyid[f.parts.slide])
    normalise.apply(spec, ids, f, plant, _subtree(written, pole), cart, physics_dt=physics_dt, integrator=integrator)
    try:
        return spec.compile()
    except ValueError as exc:
        raise ConfigError(f"plant: MuJoCo cannot compile {f.path} for this plant ({normalise.one_line(exc)})") from None
