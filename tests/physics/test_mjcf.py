"""Your own cart-pole as MJCF: conventions measured, parameters derived, the paper's controllers on it.

The models are written by `mjcf_models` in other styles than ours (hinge axis +y and -y,
other names, inertia from the geoms, a geared actuator with a ctrlrange, a general actuator
with a forcerange, armature, a pole written hanging down, a pole of two bodies, an
<include>, joint ranges).
"""

import math

import mujoco
import numpy as np
import pytest
from mjcf_models import BAD, KINDS, write_model

import stc_mujoco as stc
from stc_mujoco.config import ConfigError, ControllerModel, Plant
from stc_mujoco.control import laws
from stc_mujoco.control.controllers import of_study
from stc_mujoco.physics import analytic, mjcf
from stc_mujoco.physics.model import Indices, build_model
from stc_mujoco.physics.validate import CONTROLLER_MODEL, PRINTED, RIGID_BODY, model_form, random_states
from stc_mujoco.resolve import load_study

GOOD = list(KINDS)


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    d = tmp_path_factory.mktemp("mjcf")
    return {k: write_model(d / k / "model.xml", k) for k in GOOD}


def study_of(path, **plant):
    """3 s of the paper's study on the model at `path`, the controller knowing it (`controller_model: mjcf`)."""
    return stc.load_study({"plant": {"mjcf": str(path), **plant}, "controller_model": "mjcf", "horizon": 3.0})


def response(model, parts_dof, push=1.0):
    """(theta'', x'') at the upright (qpos 0 of the slide and the hinge) for `push` N on the slide, minus at rest."""
    hinge_dof, slide_dof, hinge_q, slide_q = parts_dof
    out = []
    for f in (push, 0.0):
        data = mujoco.MjData(model)
        data.qpos[:] = model.qpos0
        data.qpos[hinge_q] = data.qpos[slide_q] = 0.0
        data.qfrc_applied[slide_dof] = f
        mujoco.mj_forward(model, data)
        out.append(data.qacc[[hinge_dof, slide_dof]].copy())
    return out[0] - out[1]


@pytest.mark.parametrize("kind", GOOD)
def test_the_built_model_reads_theta_as_the_paper_does(models, kind):
    """Positive force: positive theta'' and x''; qpos = 0 is the pole upright; a positive command pushes +x."""
    plant = study_of(models[kind]).plant
    model = build_model(plant)
    ix = Indices.of(model)
    th, x = response(model, (ix.hinge_dof, ix.slider_dof, ix.hinge_qpos, ix.slider_qpos))
    assert th > 0 and x > 0
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    data.qpos[ix.hinge_qpos] = data.qpos[ix.slider_qpos] = 0.0
    mujoco.mj_forward(model, data)
    pole = int(model.jnt_bodyid[mjcf.of_plant(plant).parts.hinge])
    r = data.subtree_com[pole] - data.xanchor[mjcf.of_plant(plant).parts.hinge]
    up = -np.asarray(model.opt.gravity) / np.linalg.norm(model.opt.gravity)
    assert r @ up == pytest.approx(plant.pole_half_length, rel=1e-9)  # straight above the hinge, L away
    data.ctrl[ix.force] = 2.0
    mujoco.mj_forward(model, data)
    assert data.qfrc_actuator[ix.slider_dof] == pytest.approx(2.0, rel=1e-12)  # commanded in newtons


def test_a_flipped_axis_is_measured_and_not_driven_the_wrong_way(models):
    """+y and -y are the same cart-pole once normalised: the same bst run to the bit. The file as
    written with +y gives theta'' < 0 for a positive force, and the paper's law driving it as written
    (qpos[hinge] read as theta, ctrl as u) drops the pole: the flip is what keeps it up."""
    runs = {k: stc.simulate(study_of(models[k]), ["bst"])["bst"] for k in ("ours", "plus-y")}
    assert runs["ours"].fell is None and runs["ours"].metrics["steady_state_error"] < 1e-3
    np.testing.assert_array_equal(runs["ours"]["theta"], runs["plus-y"]["theta"])
    assert not mjcf.facts(str(models["ours"])).flip_hinge and mjcf.facts(str(models["plus-y"])).flip_hinge

    raw = mujoco.MjModel.from_xml_path(str(models["plus-y"]))  # as written, not normalised
    hq, hd, sd = raw.joint("pivot").qposadr[0], raw.joint("pivot").dofadr[0], raw.joint("track").dofadr[0]
    sq = raw.joint("track").qposadr[0]
    assert response(raw, (hd, sd, hq, raw.joint("track").qposadr[0]))[0] < 0
    data = mujoco.MjData(raw)
    data.qpos[hq] = 0.2
    g, c = of_study("bst", study_of(models["plus-y"])).packed
    z, fell = 0.0, None
    for k in range(3000):
        t = k * 1e-3
        xd, xd_dot, xd_ddot = laws.reference(math.pi / 30, 1.0, t)
        x1, x2, x3, x4 = data.qpos[hq], data.qvel[hd], data.qpos[sq], data.qvel[sd]
        u, z = laws.force(laws.BST, x1, x2, x3, x4, xd, xd_dot, xd_ddot, z, 1e-3, g, c)
        if abs(data.qpos[hq]) >= math.pi / 2:
            fell = t
            break
        data.ctrl[0] = u
        mujoco.mj_step(raw, data)
    assert fell is not None and fell < 1.0


def capsule_inertia(mass, radius, half):
    """A capsule's inertia (kg m^2) about its centre, across its axis: a cylinder and two hemispheres."""
    vc, vs = math.pi * radius**2 * 2 * half, 4 / 3 * math.pi * radius**3
    mc, ms = mass * vc / (vc + vs), mass * vs / (vc + vs)
    cyl = mc * (radius**2 / 4 + (2 * half) ** 2 / 12)
    caps = ms * (2 * radius**2 / 5 + half**2 + 3 * half * radius / 4)
    return cyl + caps


def test_derived_parameters_are_the_textbook_ones(models):
    """dm: a 1 m capsule of radius 0.045 (inertia from the geom) on a 1 kg cart; hanging: a rod with a ball at
    its tip, written pointing down, armature on both joints, a general actuator of 2 x -5 N per unit."""
    v = mjcf.facts(str(models["dm"])).values
    assert (v["cart_mass"], v["pole_mass"], v["gravity"]) == pytest.approx((1.0, 0.1, 9.81), rel=1e-12)
    assert v["pole_half_length"] == pytest.approx(0.5, rel=1e-12)
    J = capsule_inertia(0.1, 0.045, 0.5)
    assert v["pole_inertia_ratio"] == pytest.approx(J / (0.1 * 0.25), rel=1e-9)
    assert v["pole_inertia_ratio"] > 1 / 3 * 1.1  # a thick capsule is not the slender rod
    assert (v["force_limit"], v["rail"], v["hinge_damping"], v["slider_damping"]) == pytest.approx(
        (10, 1.8, 2e-6, 5e-4)
    )

    f = mjcf.facts(str(models["hanging"]))
    v = f.values
    m_rod, m_ball, length = 0.05, 0.1, 0.7
    m = m_rod + m_ball
    L = (m_rod * length / 2 + m_ball * length) / m
    J = (
        m_rod * (0.01**2 / 4 + length**2 / 12)
        + m_rod * (length / 2) ** 2
        + 2 / 5 * m_ball * 0.05**2
        + m_ball * length**2
    )
    assert (v["pole_mass"], v["pole_half_length"]) == pytest.approx((m, L), rel=1e-12)
    assert (1 + v["pole_inertia_ratio"]) * m * L**2 == pytest.approx(J, rel=1e-9)
    assert (v["hinge_armature"], v["slider_armature"], v["cart_mass"]) == pytest.approx((0.002, 0.25, 0.8))
    assert v["force_limit"] == 40 and v["rail"] is None and f.newtons == 10
    assert f.flip_slide and f.flip_hinge and f.upright == pytest.approx(math.pi)
    cm = ControllerModel.of_plant(Plant.model_validate(v))
    assert cm.cart_mass == pytest.approx(0.8 + 0.25)  # the slider's armature moves with the cart
    assert (1 + cm.pole_inertia_ratio) * m * L**2 == pytest.approx(J + 0.002, rel=1e-9)


@pytest.mark.parametrize("kind", GOOD)
def test_the_derived_model_equals_mujoco_within_the_reported_error(models, kind):
    study = study_of(models[kind], rail=None)
    mf = model_form(study, samples=2000, seed=4)
    rows = {r.name: r for r in mf.rows}
    # the plant's rigid body is MuJoCo's to rounding (the models hold nothing the paper's does not but a
    # second hinge, contacts and limits, which the check leaves out)
    assert rows[RIGID_BODY].hinge_rel < 1e-12 and rows[RIGID_BODY].slider_rel < 1e-12
    # the reported errors are what the models give on the same states, computed here without validate
    states = random_states(2000, np.random.default_rng(4))
    model = build_model(study.plant.model_copy(update={"force_limit": None}))
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    ix = Indices.of(model)
    data = mujoco.MjData(model)
    p = analytic.Params.of(study.controller_model)
    worst = 0.0
    for i in range(0, 2000, 97):
        data.qpos[:] = model.qpos0
        data.qpos[ix.hinge_qpos], data.qpos[ix.slider_qpos] = states["theta"][i], states["cart_x"][i]
        data.qvel[:] = 0
        data.qvel[ix.hinge_dof], data.qvel[ix.slider_dof] = states["theta_dot"][i], states["cart_v"][i]
        data.ctrl[ix.force] = states["force"][i]
        mujoco.mj_forward(model, data)
        th = (
            analytic.f(p, states["theta"][i], states["theta_dot"][i])
            + analytic.b(p, states["theta"][i]) * (states["force"][i])
        )
        worst = max(worst, abs(data.qacc[ix.hinge_dof] - th))
    assert worst <= rows[CONTROLLER_MODEL].hinge_abs * (1 + 1e-9)
    # the printed slender rod is measurably off on a pole that is not one
    if kind in ("dm", "gym", "hanging", "include"):
        assert rows[PRINTED].hinge_rel > 1e-3
    else:
        assert rows[PRINTED].hinge_rel < 1e-12


@pytest.mark.parametrize("kind", GOOD)
def test_bst_keeps_the_pole_up_on_each(models, kind):
    r = stc.simulate(study_of(models[kind], rail=None), ["bst"])["bst"]
    assert r.fell is None, (r.fell, r.fell_reason)
    assert r.metrics["steady_state_error"] < 1e-3


def test_the_rail_as_written_is_a_recorded_fall_and_null_removes_it(models):
    written = study_of(models["dm"])
    assert written.plant.rail == 1.8
    runs = stc.simulate(written, ["bst", "smc-st"])
    for r in runs.values():
        assert r.fell is not None and r.fell_reason == "angle"
        assert r.metrics["rail_hit"] is not None and r.metrics["rail_hit"] < r.fell
        assert r["cart_x"].min() > -1.8 - 0.05  # MuJoCo's end stop held the cart (soft, a few cm)
    ideal = stc.simulate(study_of(models["dm"], rail=None), ["bst"])["bst"]
    assert ideal.fell is None and ideal.metrics["rail_hit"] is None and ideal.metrics["cart_travel"] > 1.8


def test_the_analytic_plant_runs_the_derived_rigid_body(models):
    study = study_of(models["include"])
    mj = stc.simulate(study, ["bst"])["bst"].metrics["mse"]
    an = stc.simulate(study, ["bst"], plant="analytic")["bst"].metrics["mse"]
    assert an == pytest.approx(mj, rel=1e-9)
    rod = study.model_copy(update={"plant": study.plant.model_copy(update={"pole_inertia_ratio": None})})
    assert stc.simulate(rod, ["bst"])["bst"].metrics["mse"] != pytest.approx(mj, rel=1e-6)  # the inertia matters


def test_the_study_overrides_the_model(models):
    path = str(models["dm"])
    over = Plant(mjcf=path, force_limit=25.0, actuator_tau=0.01, rail=None, pole_mass=0.2, cart_mass=1.5)
    model = build_model(over)
    ix = Indices.of(model)
    assert model.actuator_ctrlrange[ix.force].tolist() == [-25.0, 25.0] and model.na == 1
    assert model.actuator_dynprm[ix.force, 0] == 0.01 and not model.jnt_limited[mjcf.of_plant(over).parts.slide]
    # the rebuilt model is the plant the fields describe: its rigid body equals MuJoCo's
    study = stc.load_study({"plant": over.model_dump(exclude_unset=True), "horizon": 1.0})  # what it was given
    mf = model_form(study, samples=500)
    assert mf.rows[0].hinge_rel < 1e-12
    assert {k for k, _, _ in mf.overrides} == {"force_limit", "actuator_tau", "rail", "pole_mass", "cart_mass"}
    longer = Plant(mjcf=str(models["hanging"]), pole_half_length=0.9, pole_inertia_ratio=0.2, hinge_damping=0.0)
    mf = model_form(stc.load_study({"plant": longer.model_dump(), "horizon": 1.0}), samples=500)
    assert mf.rows[0].hinge_rel < 1e-12  # a longer pole of another inertia, as the fields say
    with pytest.raises(ConfigError, match=r"pole_inertia_ratio: at least"):
        build_model(longer.model_copy(update={"pole_inertia_ratio": 0.001}))


def test_fields_are_the_model_s_unless_the_study_gives_them(tmp_path, monkeypatch):
    write_model(tmp_path / "models" / "gym.xml", "gym")
    study = tmp_path / "studies" / "s.yaml"
    study.parent.mkdir()
    study.write_text(
        "plant: {mjcf: ../models/gym.xml, pole_mass: 0.5}\ncontroller_model: {source: mjcf, cart_mass: 3}\n"
    )
    monkeypatch.chdir(tmp_path / "models")  # the path is the file's, not the working directory's
    s = load_study(study)
    assert s.plant.mjcf == str(tmp_path / "models" / "gym.xml")
    assert s.plant.pole_mass == 0.5 and s.plant.rail == 1.0 and s.plant.force_limit == pytest.approx(300)
    assert s.controller_model.cart_mass == 3 and s.controller_model.pole_mass == 0.5  # derived, but for M
    # a written record is taken as it is: the same study again
    again = stc.load_study(s.model_dump(mode="json"))
    assert again == s


@pytest.mark.parametrize("kind", list(BAD))
def test_not_a_cartpole_is_one_line_naming_the_file(tmp_path, kind):
    path = write_model(tmp_path / "bad.xml", kind)
    (tmp_path / "s.yaml").write_text("plant: {mjcf: bad.xml}\n")
    with pytest.raises(ConfigError) as exc:
        load_study(tmp_path / "s.yaml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"{tmp_path / 's.yaml'}: plant.") and str(path) in msg
    assert BAD[kind][1] in msg


def test_names_need_a_model():
    for field, value in (("joints", {"pole": "pivot"}), ("actuator", "drive")):
        with pytest.raises(ConfigError, match=rf"plant\.{field}: names a part of your own model: give the model in"):
            stc.load_study({"plant": {field: value}})


def test_names_pick_the_pole_where_structure_cannot(tmp_path):
    path = write_model(tmp_path / "double.xml", "two-hinges")
    doc = {"plant": {"mjcf": str(path), "joints": {"pole": "pivot"}}}
    s = stc.load_study(doc)
    assert mjcf.of_plant(s.plant).labels[1] == "'pivot'"
    assert any("'wobble'" in x for x in mjcf.of_plant(s.plant).leaves_out)
    for extra, words in (
        ({"joints": {"pole": "nope"}}, "plant.joints.pole: "),
        ({"actuator": "x"}, "plant.actuator: "),
    ):
        with pytest.raises(ConfigError, match=words):
            stc.load_study({"plant": {"mjcf": str(path), "joints": {"pole": "pivot"}} | extra})
