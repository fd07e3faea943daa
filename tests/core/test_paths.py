"""Where files are found: shipped studies by name, `base:` and `mjcf:` relative to the file naming them."""

import json

import pytest
from helpers import PAPER, ROOT
from mjcf_models import write_model

from stc_mujoco.config import SHIPPED, ConfigError, Study, locate
from stc_mujoco.resolve import load_study, parse_study, resolve
from stc_mujoco.study import run as study_run
from stc_mujoco.sweeps import plan as sweep_plan


def test_the_checkout_s_studies_are_the_shipped_package_data():
    assert (ROOT / "studies").resolve() == SHIPPED.resolve() and PAPER.resolve() == SHIPPED / "paper.yaml"
    assert (ROOT / "models" / "cartpole.xml").resolve() == (ROOT / "stc_mujoco" / "models" / "cartpole.xml")


def test_a_shipped_study_by_name_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("paper", "paper.yaml", "studies/paper.yaml"):
        assert locate(name) == SHIPPED / "paper.yaml"
        assert load_study(name) == load_study(PAPER)
    assert sweep_plan.load("sweep_mass_length").study.horizon == 10.0
    (tmp_path / "paper.yaml").write_text("name: mine\n")  # a file of the user's wins over the shipped one
    assert load_study("paper.yaml").name == "mine" and load_study("paper").name == "paper"
    with pytest.raises(ConfigError, match=r"^nowhere: no such file$"):
        load_study("nowhere")
    with pytest.raises(ConfigError, match=r"^elsewhere/paper\.yaml: no such file$"):
        load_study("elsewhere/paper.yaml")  # only a bare name or studies/NAME falls back


def test_base_and_mjcf_resolve_against_the_file_that_names_them(tmp_path, monkeypatch):
    write_model(tmp_path / "lab" / "models" / "cart.xml", "dm")
    (tmp_path / "lab" / "base.yaml").write_text("plant: {mjcf: models/cart.xml}\nhorizon: 1.0\n")
    sweeps = tmp_path / "lab" / "sweeps"
    sweeps.mkdir()
    (sweeps / "mine.yaml").write_text("base: ../base.yaml\ncontrollers: [bst]\naxes: {pole_mass: [x1, x2]}\n")
    (sweeps / "shipped.yaml").write_text("base: paper\ncontrollers: [bst]\naxes: {pole_mass: [x1]}\n")
    (sweeps / "set.yaml").write_text(
        "base: paper\nset: {plant.mjcf: ../models/cart.xml}\ncontrollers: [bst]\naxes: {pole_mass: [x1]}\n"
    )
    model = str((tmp_path / "lab" / "models" / "cart.xml").absolute())
    monkeypatch.chdir(tmp_path)
    plan = sweep_plan.load(sweeps / "mine.yaml")
    assert plan.study.plant.mjcf == model
    assert [r.run.plant.pole_mass for r in plan.runs] == [pytest.approx(0.1), pytest.approx(0.2)]
    assert all(r.run.plant.mjcf == model for r in plan.runs)
    assert sweep_plan.load(sweeps / "shipped.yaml").study.plant.mjcf is None
    assert sweep_plan.load(sweeps / "set.yaml").study.plant.mjcf == model
    # --set is read from the command line: relative to the working directory
    monkeypatch.chdir(tmp_path / "lab")
    assert load_study(PAPER, ["plant.mjcf=models/cart.xml"]).plant.mjcf == model
    with pytest.raises(ConfigError, match=r"sweeps/none\.yaml: base: .*nothing\.yaml: no such study file$"):
        (sweeps / "none.yaml").write_text("base: nothing.yaml\naxes: {pole_mass: [x1]}\n")
        sweep_plan.load(sweeps / "none.yaml")


def test_fields_for_your_model_are_written_only_where_used():
    """The paper's records (metrics.json, the study in a recording, sweep and tune digests) read as before."""
    doc = Study().model_dump(mode="json")
    for key in ("mjcf", "joints", "actuator", "pole_inertia_ratio", "hinge_armature", "slider_armature"):
        assert key not in doc["plant"]
    assert set(doc["controller_model"]) == {"cart_mass", "pole_mass", "pole_half_length", "gravity"}
    full = parse_study({"plant": {"hinge_armature": 0.01}, "controller_model": "mjcf"}, source="test")
    doc = json.loads(json.dumps(full.model_dump(mode="json")))
    assert doc["plant"]["hinge_armature"] == 0.01 and doc["controller_model"]["source"] == "mjcf"
    assert Study.model_validate(doc) == full
    assert "mjcf" in Study().model_dump()["plant"]  # python dumps (sweep axes' nominal values) hold every field


def test_controller_model_mjcf_is_the_plant_s_rigid_body():
    s = parse_study({"plant": {"pole_mass": 0.3, "slider_armature": 0.5}, "controller_model": "mjcf"}, source="t")
    cm = s.controller_model
    assert (cm.cart_mass, cm.pole_mass, cm.source) == (1.5, 0.3, "mjcf") and cm.pole_inertia_ratio is None
    given = resolve(Study(plant={"pole_mass": 0.3}, controller_model={"source": "mjcf", "gravity": 9.0}))
    assert given.controller_model.pole_mass == 0.3 and given.controller_model.gravity == 9.0
    assert Study.model_validate({"plant": {"pole_mass": 0.3}}).controller_model.pole_mass == 0.1  # never follows


def test_docs_are_refreshed_only_from_a_checkout(tmp_path, monkeypatch):
    out = study_run.REPO / study_run.DEFAULT_OUT
    assert study_run.in_checkout() and study_run.refreshes_docs(load_study(PAPER), out)
    monkeypatch.setattr(study_run, "REPO", tmp_path)  # an installed copy: no pyproject.toml, no docs/ beside it
    monkeypatch.setattr(study_run, "DOCS", tmp_path / "docs")
    assert not study_run.in_checkout() and not study_run.refreshes_docs(
        load_study(PAPER), tmp_path / study_run.DEFAULT_OUT
    )
