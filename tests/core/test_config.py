"""The study schema and its errors, through the real command line."""

import math

import pytest
from helpers import PAPER, ROOT

from stc_mujoco.config import ConfigError, Study
from stc_mujoco.resolve import load_study


def test_paper_study_loads_with_the_papers_values():
    s = load_study(PAPER)
    assert (s.plant.cart_mass, s.plant.pole_mass, s.plant.pole_half_length, s.plant.gravity) == (1.0, 0.1, 0.5, 9.8)
    assert s.reference.amplitude == pytest.approx(math.pi / 30, rel=1e-15)
    assert (s.initial.theta, s.initial.theta_dot, s.horizon) == (0.2, 0.1, 20.0)
    assert (s.gains.fl.k0, s.gains.fl.k1, s.gains.smc.lam, s.gains.smc.k) == (10, 10, 5, 18)
    assert (s.gains.super_twisting.alpha, s.gains.super_twisting.p, s.gains.super_twisting.omega) == (2, 0.5, 8)
    assert s.ticks == 20000 and s.substeps == 1
    # the file says what the schema defaults say
    assert s.plant == Study().plant and s.gains == Study().gains


def test_overrides_are_validated_like_the_file():
    s = load_study(PAPER, ["horizon=5", "plant.force_limit=20", "control_dt=0.002"])
    assert s.horizon == 5 and s.plant.force_limit == 20 and s.substeps == 2 and s.ticks == 2500
    with pytest.raises(ConfigError, match=r"plant\.force_limit: must be > 0 \(got -3\)"):
        load_study(PAPER, ["plant.force_limit=-3"])


def test_check_command_prints_a_summary(run_cli):
    r = run_cli("check", PAPER)
    assert r.returncode == 0, r.stderr
    assert "20000 control periods" in r.stdout and "bst-corrected" in r.stdout and "M=1 kg" in r.stdout


BAD = {
    "missing": (None, "error: {f}: no such file"),
    "empty": ("", "error: {f}: empty file, expected a mapping of study fields"),
    "not-a-mapping": ("- 1\n- 2\n", "error: {f}: expected a mapping of fields at the top level (got list)"),
    "syntax": (
        "plant: [1,\n",
        "error: {f}: YAML syntax error: line 2, column 1: expected the node content, but found '<stream end>'",
    ),
    "unknown-key": (
        "plant:\n  pole_mas: 0.1\n",
        "error: {f}: plant.pole_mas: unknown field (did you mean 'pole_mass'? expected one of: cart_mass, pole_mass,",
    ),
    "unknown-top": (
        "horizn: 3\n",
        "error: {f}: horizn: unknown field (did you mean 'horizon'? expected one of: name, description, plant,",
    ),
    "wrong-type": ("horizon: soon\n", "error: {f}: horizon: expected a number (got 'soon')"),
    "string-number": ("plant:\n  pole_mass: '0.1'\n", "error: {f}: plant.pole_mass: expected a number (got '0.1')"),
    "non-positive-dt": ("physics_dt: 0\n", "error: {f}: physics_dt: must be >= 1e-06 (got 0)"),
    "negative-dt": ("control_dt: -0.001\n", "error: {f}: control_dt: must be > 0 (got -0.001)"),
    "control-not-multiple": (
        "control_dt: 0.0015\n",
        "error: {f}: control_dt: must be a whole multiple of physics_dt (0.001) (got 0.0015)",
    ),
    "negative-mass": ("plant:\n  pole_mass: -1\n", "error: {f}: plant.pole_mass: must be >= 0.0001 (got -1)"),
    "zero-length": ("plant:\n  pole_half_length: 0\n", "error: {f}: plant.pole_half_length: must be >= 0.001 (got 0)"),
    "zero-cart": ("plant:\n  cart_mass: 0.0\n", "error: {f}: plant.cart_mass: must be >= 0.0001 (got 0.0)"),
    "bad-controller": (
        "controllers: [fl, pid]\n",
        "error: {f}: controllers[1]: unknown controller (expected one of: fl, smc-sign,",
    ),
    "nested-not-mapping": ("plant: 3\n", "error: {f}: plant: expected a mapping (got 3)"),
    "did-you-mean": ("controllers: [fl, bts]\n", "error: {f}: controllers[1]: unknown controller (did you mean 'bst'?"),
    "twice": ("controllers: [fl, bst, fl]\n", "error: {f}: controllers[2]: named twice (got 'fl')"),
    "seed-too-big": (
        "seed: 18446744073709551616\n",
        "error: {f}: seed: must be <= 4.29497e+09 (got 18446744073709551616)",
    ),
    "horizon-too-long": ("horizon: 1.0e+9\n", "error: {f}: horizon: must be at most 1,000,000 control periods"),
    "tiny-step": ("physics_dt: 1.0e-300\n", "error: {f}: physics_dt: must be >= 1e-06 (got 1e-300)"),
    "huge-delay": ("perturbation: {delay: 1000000000000}\n", "error: {f}: perturbation.delay: must be <= 10000"),
    "delay-beyond-run": (
        "horizon: 1\nperturbation: {delay: 5000}\n",
        "error: {f}: perturbation.delay: must be at most the run's 1000 control periods (got 5000)",
    ),
    "huge-cart": ("initial: {cart_x: 1.0e+308}\n", "error: {f}: initial.cart_x: must be <= 1000 (got 1e+308)"),
    "tiny-pole": ("plant: {pole_mass: 1.0e-6}\n", "error: {f}: plant.pole_mass: must be >= 0.0001 (got 1e-06)"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_study_file_is_one_line_exit_2(case, tmp_path, run_cli):
    text, expected = BAD[case]
    f = tmp_path / f"{case}.yaml"
    if text is not None:
        f.write_text(text)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = run_cli("check", f)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(expected.format(f=f)), lines[0]
    assert "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_bad_override_names_the_field(run_cli):
    r = run_cli("check", PAPER, "--set", "plant.pole_mass=-1")
    assert r.returncode == 2
    assert (
        r.stderr.strip() == "error: --set: plant.pole_mass: must be >= 0.0001 (got -1)"
    )  # the command line's, not the file's


@pytest.mark.parametrize("words", [["horizon"], ["horizon", "3"]])
def test_set_without_equals_says_how_to_write_it(run_cli, words):
    r = run_cli("check", PAPER, "--set", *words)
    assert r.returncode == 2
    assert r.stderr == (
        "error: --set: expected FIELD=VALUE, e.g. --set horizon=5 (got 'horizon') (see stc-mujoco check --help)\n"
    )


def test_package_imports_without_heavy_modules():
    import subprocess
    import sys

    heavy = ["rerun", "matplotlib", "numba", "dask", "optuna", "pandas"]
    code = (
        # CPU time, not wall time, and the package's own share: the third-party core (numpy, MuJoCo,
        # pydantic, yaml) is imported first and timed apart, so a loaded machine slows both alike
        "import sys, time; t0 = time.process_time(); import numpy, mujoco, pydantic, yaml; "
        "t1 = time.process_time(); import stc_mujoco.cli, stc_mujoco.sim.engine, stc_mujoco.study.runs; "
        f"t2 = time.process_time(); print(t1 - t0, t2 - t1, *[m in sys.modules for m in {heavy!r}])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    core, own = float(out[0]), float(out[1])
    assert dict(zip(heavy, out[2:])) == dict.fromkeys(heavy, "False")
    # measured 0.22-0.27 s own against 0.49-0.57 s core on this 2-core machine
    assert own < max(0.5, core), (own, core)


def test_a_sweep_file_is_not_a_study(run_cli):
    from helpers import ROOT

    path = ROOT / "studies" / "sweep_mass_length.yaml"
    r = run_cli("check", path)
    assert r.returncode == 2
    assert (
        r.stderr.strip()
        == f"error: {path}: a sweep file (it has base: and axes:), not a study: run it with `stc-mujoco sweep`"
    )


def test_the_schema_reference_is_what_the_schema_gives():
    from stc_mujoco.outputs.schema_doc import reference
    from stc_mujoco.sweeps.axes import ALIASES
    from stc_mujoco.sweeps.plan import SweepFile

    assert (ROOT / "docs" / "schema.md").read_text() == reference(SweepFile, ALIASES), "run `make docs`"


def test_check_show_is_a_study_file_with_its_notes(tmp_path):
    from stc_mujoco.outputs.schema_doc import annotated

    study = load_study(PAPER, ["plant.pole_mass=0.3", "perturbation.encoder_counts=4096"])
    text = annotated(study)
    assert "pole_mass: 0.3  # kg; m, the pole's mass; default 0.1  (changed)" in text
    assert "frequency: 1.0  # rad/s; angular frequency" in text and "# Hz; frequency of sine" in text
    path = tmp_path / "shown.yaml"
    path.write_text(text)
    assert load_study(path) == study  # the notes are comments: the text is the same study


# --- issue 21 items 9 and 17 ---------------------------------------------------------------------------------


@pytest.mark.parametrize("how", ["file", "--set"])
def test_a_per_controller_block_that_is_not_a_mapping_is_one_line(tmp_path, run_cli, how):
    """`gains.per_controller.bst.bst: 5` in a file or through --set: TypeError."""
    path = tmp_path / "s.yaml"
    path.write_text("controllers: [bst]\n" + ("gains: {per_controller: {bst: {bst: 5}}}\n" if how == "file" else ""))
    extra = ("--set", "gains.per_controller.bst.bst=5") if how == "--set" else ()
    r = run_cli("check", path, *extra)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    blamed = "--set" if how == "--set" else path  # an override's error is the command line's
    assert r.stderr == f"error: {blamed}: gains.per_controller.bst.bst: expected a mapping of gain -> value (got 5)\n"


def test_an_error_never_echoes_a_file_it_was_given(tmp_path, run_cli):
    """`base: /etc/shadow` printed the file's first line in the error."""
    secret = tmp_path / "shadow"
    secret.write_text("root:$6$s3cr3tHash:19000:0:99999:7:::\nbin:*:19000:0:99999:7:::\n")
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {secret}\ncontrollers: [bst]\naxes: {{pole_mass: [0.1]}}\n")
    for r in (run_cli("sweep", sweep, "--out", tmp_path / "out"), run_cli("check", secret)):
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert "s3cr3t" not in r.stderr and "root:" not in r.stderr and "19000" not in r.stderr, r.stderr
        assert f"{secret}: (top level): a key that is not a field name (expected one of: name, " in r.stderr
    typo = tmp_path / "typo.yaml"
    typo.write_text("horizn: 5\n")  # a misspelt field is still named
    r = run_cli("check", typo)
    assert r.stderr.startswith(f"error: {typo}: horizn: unknown field (did you mean 'horizon'? expected one of: name,")


@pytest.mark.parametrize(
    "what, said", [("fifo", "not a regular file"), ("dir", "a directory"), ("zero", "not a regular")]
)
def test_a_base_that_is_not_a_file_says_what_it_is(tmp_path, run_cli, what, said):
    """A FIFO, a directory or /dev/zero as `base:` read "no such study file"."""
    import os

    base = {"fifo": tmp_path / "fifo", "dir": tmp_path, "zero": "/dev/zero"}[what]
    if what == "fifo":
        os.mkfifo(base)
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {base}\ncontrollers: [bst]\naxes: {{pole_mass: [0.1]}}\n")
    r = run_cli("sweep", sweep, "--out", tmp_path / "out")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: {sweep}: base: {base}: is {said}") and "no such" not in r.stderr
    missing = tmp_path / "missing.yaml"
    sweep.write_text(f"base: {missing}\ncontrollers: [bst]\naxes: {{pole_mass: [0.1]}}\n")
    assert run_cli("sweep", sweep).stderr == f"error: {sweep}: base: {missing}: no such study file\n"
