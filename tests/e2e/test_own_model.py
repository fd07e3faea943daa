"""The commands on your own model: the README's example, a sweep and a tune whose axes move its parameters."""

import json

import pytest
from helpers import ROOT, main_cli
from mjcf_models import write_model

import stc_mujoco as stc
from stc_mujoco import api

EXAMPLE = ROOT / "examples" / "own_model.yaml"


def test_the_readme_example_falls_on_its_rail_and_tracks_without(tmp_path):
    """As written the track's end stops every run (a recorded fall, exit 0, the rail named); `plant.rail=null`
    and the same laws track to 1e-6 rad."""
    r = main_cli("run", EXAMPLE, "--controller", "bst", "--set", "horizon=2.5", "--no-record", "--out", tmp_path / "a")
    assert r.returncode == 0, r.stderr
    assert "pi/2, where no force can control it (b = 0), after the cart reached the end of the rail at" in r.stderr
    m = json.loads((tmp_path / "a/bst/metrics.json").read_text())
    assert m["fell_reason"] == "angle" and 0 < m["rail_hit"] < m["fell"] and m["config"]["plant"]["rail"] == 1.8
    r = main_cli(
        "run",
        EXAMPLE,
        "--controller",
        "bst",
        "smc-st",
        "--set",
        "plant.rail=null",
        "--set",
        "horizon=4",
        "--no-record",
        "--out",
        tmp_path / "b",
    )
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr
    for name in ("bst", "smc-st"):
        m = json.loads((tmp_path / "b" / name / "metrics.json").read_text())
        assert m["fell"] is None and m["steady_state_error"] < 1e-4 and m["rail_hit"] is None


@pytest.fixture(scope="module")
def own(tmp_path_factory):
    d = tmp_path_factory.mktemp("own")
    write_model(d / "model.xml", "hanging")
    (d / "own.yaml").write_text("plant: {mjcf: model.xml}\ncontroller_model: mjcf\nhorizon: 0.5\n")
    return d


def test_a_sweep_moves_the_model_s_parameters(own, tmp_path):
    (own / "sweep.yaml").write_text(
        "base: own.yaml\ncontrollers: [bst]\n"
        "axes:\n  pole_mass: [x1, x2]\n  pole_half_length: [x1, x1.5]\n  hinge_damping: [x1, x20]\n"
        "  actuator_tau: [0, 0.01]\n"
    )
    result = stc.sweep(own / "sweep.yaml", out=tmp_path)
    rows = result.rows
    assert len(rows) == 16 and all(r["fell"] is None for r in rows)
    assert sorted({r["plant.pole_mass"] for r in rows}) == [pytest.approx(0.15), pytest.approx(0.3)]
    # every axis changes the run (the controller keeps the model the study derived)
    for axis in ("plant.pole_mass", "plant.pole_half_length", "plant.hinge_damping", "plant.actuator_tau"):
        lo, hi = sorted({r[axis] for r in rows})
        pair = [
            next(r["mse"] for r in rows if r[axis] == v and all(r[a] == min(x[a] for x in rows) for a in others))
            for v in (lo, hi)
            for others in [[a for a in ("plant.pole_mass", "plant.pole_half_length") if a != axis]]
        ]
        assert pair[0] != pair[1], axis


def test_a_tune_on_the_model(own, tmp_path):
    (own / "tune.yaml").write_text(
        "base: own.yaml\ncontrollers: {bst: {c1: {low: 2, high: 10}, c2: {low: 0, high: 10}}}\n"
        "plants: {axes: {pole_mass: [x1, x1.5]}}\nobjective: {metric: mse, over: worst}\nbudget: 2\nparallel: 2\n"
    )
    # api.tune, not stc.tune: once stc_mujoco.tune (the subpackage) is imported, it shadows the package's
    # lazy `tune` attribute (a bug of the API's names, left to its owner)
    summary = api.tune(own / "tune.yaml", out=tmp_path, workers=1)
    assert summary["controllers"]["bst"]["trials"] == 2 and summary["controllers"]["bst"]["tuned"]["objective"] > 0
    tuned = stc.load_study(tmp_path / "tuned.yaml")
    assert tuned.plant.mjcf == str(own / "model.xml") and tuned.controller_model.source == "mjcf"
