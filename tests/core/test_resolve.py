"""`stc_mujoco.resolve`: what the schema leaves to the layers above it (the plant's own model, the controllers'
names, a user's gains), for every way a study is made, with the schema's errors in the schema's order."""

from __future__ import annotations

import pickle

import pytest
from mjcf_models import write_model

import stc_mujoco as stc
from stc_mujoco.config import ConfigError, Plant, Study
from stc_mujoco.control import registry
from stc_mujoco.physics import mjcf
from stc_mujoco.resolve import is_resolved, paper, parse_study, resolve


@pytest.fixture(scope="module")
def gym(tmp_path_factory):
    return str(write_model(tmp_path_factory.mktemp("resolve") / "gym.xml", "gym"))


def error(doc) -> str:
    with pytest.raises(ConfigError) as exc:
        parse_study(doc, source="f.yaml")
    return str(exc.value)


def test_the_schema_alone_names_nothing_and_resolving_expands_and_checks():
    assert Study().controllers == ["all", "baselines"] and not is_resolved(Study())
    groups = registry.GROUPS[registry.ALL] + registry.GROUPS[registry.BASELINES]
    assert paper().controllers == list(groups) and is_resolved(paper())
    bad = Study(controllers=["fl", "nope"])  # the schema alone does not know the registry
    with pytest.raises(ConfigError, match=r"^study: controllers\[1\]: unknown controller"):
        resolve(bad)
    with pytest.raises(ConfigError, match=r"^study: controllers\[1\]: unknown controller"):
        stc.simulate(bad)  # the API resolves a Study built in code before it runs
    assert resolve(paper()) is paper()  # a resolved study is itself


def test_a_resolved_study_pickles_as_it_is(tmp_path):
    s = parse_study({"controllers": ["bst"]}, source="t", roots=(tmp_path,))
    back = pickle.loads(pickle.dumps(s))
    assert back == s and is_resolved(back) and back.roots == (str(tmp_path.resolve()),)
    assert back.model_dump(mode="json") == s.model_dump(mode="json")


def test_a_plant_built_in_code_reads_its_model_where_the_study_is_resolved(gym):
    values = mjcf.plant_values(gym)
    assert values["pole_mass"] != Plant().pole_mass  # the model is not Table 1: the test tells them apart
    own = Plant(mjcf=gym, force_limit=30.0)
    assert own.pole_mass == Plant().pole_mass  # the schema alone: its defaults
    plant = resolve(Study(plant=own, horizon=1.0)).plant
    assert plant.pole_mass == values["pole_mass"] and plant.force_limit == 30.0  # the model's, under the given
    assert mjcf.of_model(own) == plant and mjcf.of_model(plant) is plant
    doc = resolve(Study(plant=own, horizon=1.0, controller_model="mjcf")).controller_model
    assert doc.pole_mass == values["pole_mass"]  # derived from the plant as its model says


def test_a_model_that_cannot_be_read_is_told_where_the_plant_is_checked(tmp_path):
    missing = str(tmp_path / "nope.xml")
    assert error({"plant": {"mjcf": missing}}).startswith(f"f.yaml: plant.mjcf: {missing}: no such file")
    # a field before the plant is told first; one after it, and the timing, after
    assert error({"name": "x" * 201, "plant": {"mjcf": missing}}).startswith("f.yaml: name: ")
    assert error({"plant": {"mjcf": missing}, "horizon": -1}).startswith("f.yaml: plant.mjcf: ")
    assert error({"plant": {"mjcf": missing}, "control_dt": 0.0015}).startswith("f.yaml: plant.mjcf: ")
    assert error({"horizon": -1}).startswith("f.yaml: horizon: must be > 0")


def test_the_schema_s_checks_come_before_the_registry_s(gym):
    # the timing (the schema) before an unknown controller (the registry)
    assert error({"control_dt": 0.0015, "controllers": ["nope"]}).startswith("f.yaml: control_dt: ")
    assert error({"controllers": ["nope"]}).startswith("f.yaml: controllers[0]: unknown controller")
    assert error({"controllers": ["fl", "fl"]}).startswith("f.yaml: controllers[1]: named twice")
    # a plant of your own model is checked against the timing as any plant
    doc = {"plant": {"mjcf": gym, "actuator_tau": 0.0005}}
    assert error(doc).startswith("f.yaml: plant.actuator_tau: must be 0 or at least physics_dt")
