"""A controller of one's own, without editing the package: examples/mylab through the CLI and a sweep;
where its module is found, what may run it, and a law that misbehaves (each one line, nothing written)."""

import csv
import json
import sys
import textwrap
import uuid

import numpy as np
import pytest
from helpers import ROOT, cli

from stc_mujoco.cli import main
from stc_mujoco.config import ConfigError, Study
from stc_mujoco.control import controllers, plugins, registry
from stc_mujoco.physics.analytic import Params
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import Run, runs_of, simulate

EXAMPLES = ROOT / "examples"


def own_module(folder, body: str, *, name: str | None = None) -> str:
    """Write a module of one's own into `folder` (a unique name, so that tests in one process never
    share it); its name."""
    name = name or f"lab_{uuid.uuid4().hex[:10]}"
    (folder / f"{name}.py").write_text(
        "import numpy as np\nfrom stc_mujoco.control.controllers import define\n" + textwrap.dedent(body)
    )
    return name


def own_study(folder, controllers_: list[str], **fields) -> str:
    path = folder / "mine.yaml"
    doc = {"horizon": 0.05, "controllers": controllers_, **fields}
    path.write_text(json.dumps(doc))
    return path


def run_main(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


# --- the examples, from the repository's root --------------------------------------------------------


def test_own_controllers_run_through_the_real_command_line_from_the_root(tmp_path):
    """The study file's own folder is searched first: `stc-mujoco run examples/own_controllers.yaml`
    works from the repository's root (before: only from examples/)."""
    r = cli("run", "examples/own_controllers.yaml", "--out", tmp_path, "--set", "horizon=2", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    # Rerun's "WARN re_log_types::app_id: Application ID requires migration" for a name with ":" and ".";
    # and the user's laws compile (no note that they run on numpy)
    assert "WARN" not in r.stderr and "\x1b" not in r.stderr and "numpy engine" not in r.stderr, r.stderr
    for name, slug in (
        ("mylab.laws:pd_ff", "mylab.laws.pd_ff"),
        ("mylab.laws:terminal_smc", "mylab.laws.terminal_smc"),
    ):
        m = json.loads((tmp_path / slug / "metrics.json").read_text())
        assert m["controller"] == name and m["fell"] is None and m["steady_state_error"] < 0.01
        assert (tmp_path / slug / f"{slug}.rrd").stat().st_size > 1000
    header = (tmp_path / "mylab.laws.pd_ff" / "trace.csv").read_text().splitlines()[0].split(",")
    assert "s" not in header  # no surface of its own: no s column
    header = (tmp_path / "mylab.laws.terminal_smc" / "trace.csv").read_text().splitlines()[0].split(",")
    assert "s" in header
    assert (tmp_path / "compare.rrd").exists()


def test_own_controllers_run_in_a_sweep_on_two_worker_processes(tmp_path):
    """The worker processes find the module where the coordinator did (the study's folder travels with each task)."""
    r = cli(
        "sweep",
        EXAMPLES / "sweep_own.yaml",
        "--out",
        tmp_path,
        "--workers",
        "2",
        "--quiet",
        "--set",
        "horizon=1",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    rows = (tmp_path / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * 4 and sum("mylab.laws:terminal_smc" in row for row in rows) == 4
    # each row names the closed loop that ran it: a user's law compiled (sim.user_laws) as the built-in ones
    engines = {(r["controller"], r["engine"]) for r in csv.DictReader(rows)}
    assert engines == {(c, "native") for c, _ in engines} and len(engines) == 3, engines


def test_the_law_is_the_one_the_file_names_with_its_own_gains():
    study = load_study(EXAMPLES / "own_controllers.yaml", ["horizon=1"])
    assert study.roots == (str(EXAMPLES),)
    ctrl = controllers.of_study("mylab.laws:pd_ff", study)
    assert ctrl.packed[0].kp == 40.0 and ctrl.packed[0].kd == 12.0
    # the law: theta'' = xd'' + kp (xd - x1) + kd (xd' - x2) through the model's f and b
    from stc_mujoco.physics import analytic

    x1, x2 = np.array([0.1, -0.2]), np.array([0.3, 0.0])
    u = ctrl(x1, x2, 0.0, 0.0, 0.0, 0.0, 0.0, np.zeros(2), 1e-3).u  # the cart (x3, x4) is not the law's
    acc = analytic.f(analytic.TABLE1, x1, x2) + analytic.b(analytic.TABLE1, x1) * u
    np.testing.assert_allclose(acc, 40.0 * (0 - x1) + 12.0 * (0 - x2), rtol=1e-12)
    r = simulate(study, ctrl, runs_of(study))[0]
    assert r.fell is None and r.metrics["sliding_time"] is None  # no surface: no sliding metrics


@pytest.mark.parametrize(
    "override, message",
    [
        ("controllers=[mylab.laws:nowhere]", "controllers[0]: module 'mylab.laws' has no attribute 'nowhere' ("),
        ("controllers=[nolab.laws:pd]", "controllers[0]: cannot find module 'nolab.laws' (looked in "),
        (
            'gains.custom={"mylab.laws:nope": {kp: 1}}',
            'gains.custom."mylab.laws:nope": gains for a controller the study',
        ),
    ],
)
def test_check_finds_what_is_wrong_with_a_reference_without_importing_it(override, message):
    r = cli("check", "examples/own_controllers.yaml", "--set", override, cwd=ROOT)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: --set: {message}"), r.stderr  # the override is wrong, not the file


@pytest.mark.parametrize(
    "override, message",
    [
        ('gains.custom={"mylab.laws:pd_ff": {kp: -1}}', 'gains.custom."mylab.laws:pd_ff".kp: must be > 0 (got -1)'),
        (
            'gains.custom={"mylab.laws:pd_ff": {kq: 1}}',
            'gains.custom."mylab.laws:pd_ff".kq: unknown gain (expected one of: kp, kd) (got 1)',
        ),
    ],
)
def test_the_gains_of_an_own_controller_are_checked_when_the_study_runs(override, message, tmp_path):
    """Its gains schema is its code: checked by `run` (one line, exit 2, nothing written), not by `check`."""
    r = cli("run", "examples/own_controllers.yaml", "--set", override, "--out", tmp_path / "out", cwd=ROOT)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr == f"error: --set: {message}\n"
    assert not (tmp_path / "out").exists()
    assert cli("check", "examples/own_controllers.yaml", "--set", override, cwd=ROOT).returncode == 0


def test_register_gives_a_plain_name(monkeypatch):
    pd_ff = plugins.resolve("mylab.laws:pd_ff", [EXAMPLES])

    monkeypatch.setattr(plugins, "_REGISTERED", {})
    registry.register("pd-ff", pd_ff)
    assert "pd-ff" in registry.names() and registry.check("pd-ff") == "pd-ff"
    with pytest.raises(registry.UnknownController):
        registry.register("bst", pd_ff)  # a built-in name is taken
    with pytest.raises(ConfigError, match="did you mean 'pd-ff'"):
        load_study(ROOT / "studies" / "paper.yaml", ["controllers=[pd-fff]"])


# --- what a study file may run (issue 21 item 7) --------------------------------------------------------


def test_check_runs_none_of_the_code_a_study_names(tmp_path):
    """`check` finds the module and says that running the study imports it; only `run` runs its code."""
    name = own_module(
        tmp_path,
        """
        import pathlib
        pathlib.Path(__file__).with_name("imported").write_text("yes")

        def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):
            return 0.0 * x1, z

        mine = define(law)
        """,
    )
    study = own_study(tmp_path, [f"{name}:mine"])
    r = cli("check", study, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert f"runs code        {name} ({tmp_path / name}.py): run, study, sweep and tune import it" in r.stdout
    assert not (tmp_path / "imported").exists()
    r = cli("run", study, "--no-record", "--out", tmp_path / "out", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "imported").read_text() == "yes"


def test_check_of_a_module_that_would_do_something_does_nothing(tmp_path):
    """`venv.__main__:x` made `check` create a virtualenv (it imported the module, which runs venv)."""
    study = own_study(tmp_path, ["venv.__main__:x"])
    before = sorted(p.name for p in tmp_path.iterdir())
    r = cli("check", study, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "controllers[0]: module 'venv.__main__' has no attribute 'x'" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_no_module_of_the_working_directory_stands_in_for_a_library(tmp_path):
    """A `./optuna.py` or `./matplotlib.py` beside the files ran during `tune` and `sweep` (the working
    directory was put first on sys.path for the rest of the process); now nothing is added to it."""
    for lib in ("optuna", "matplotlib"):
        (tmp_path / f"{lib}.py").write_text(
            f"import pathlib\npathlib.Path(__file__).with_name('{lib}-ran').write_text('yes')\n"
        )
    name = own_module(
        tmp_path,
        """
        def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):
            return -20.0 * (x1 - xd) - 5.0 * (x2 - xd_dot), z

        mine = define(law)
        """,
    )
    (tmp_path / "base.yaml").write_text("horizon: 0.2\ncontrollers: [bst]\n")
    (tmp_path / "s.yaml").write_text(f"base: base.yaml\ncontrollers: ['{name}:mine']\naxes: {{pole_mass: [0.1]}}\n")
    r = cli("sweep", "s.yaml", "--out", "out", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / "figures").is_dir()  # matplotlib drew the figures: the real one
    assert not (tmp_path / "optuna-ran").exists() and not (tmp_path / "matplotlib-ran").exists()
    assert str(tmp_path) not in sys.path


def test_a_module_is_looked_for_beside_the_file_then_in_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "here").mkdir()
    (tmp_path / "there").mkdir()
    body = "def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):\n    return 0.0 * x1, z\n\nmine = define(law)\n"
    name = own_module(tmp_path / "there", body)
    monkeypatch.chdir(tmp_path / "there")
    assert plugins.locate(f"{name}:mine", [tmp_path / "here"]).root == tmp_path / "there"  # the working directory
    own_module(tmp_path / "here", body, name=name)
    assert plugins.locate(f"{name}:mine", [tmp_path / "here"]).root == tmp_path / "here"  # the file's folder first
    path = list(sys.path)
    plugins.resolve(f"{name}:mine", [tmp_path / "here"])
    assert sys.path == path and sys.modules[name].__file__ == str(tmp_path / "here" / f"{name}.py")


# --- laws that misbehave (issue 21 items 3, 4, 8, 12, 17) -------------------------------------------------------


def _law(fn, **kw) -> controllers.UserController:
    return controllers.UserController("mine", controllers.define(fn, **kw), (), Params())


def test_a_law_without_gains_runs():
    """`define(law)` without gains (documented as optional), or with an empty gains model: it failed at the
    first step with `ValueError: Field names cannot start with an underscore`."""
    from pydantic import BaseModel

    class Nothing(BaseModel):
        pass

    def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):
        assert tuple(g) == ()
        return -30.0 * (x1 - xd) - 8.0 * (x2 - xd_dot), z

    study = Study(horizon=0.2)
    for ctrl in (_law(law), _law(law, gains=Nothing)):
        r = simulate(study, ctrl, runs_of(study))[0]
        assert r.fell is None and ctrl.gain_values == {}


def test_a_law_that_writes_to_its_arguments_changes_nothing_else():
    """In a batch x1, x2 and z were views of the engine's own arrays: `x1 *= 0.5` rewrote the plant's
    state (mse 0.00382 alone, 0.00649 in a sweep). Now the law gets copies: a batch gives each run
    what it gives alone, and what a law that writes nothing gives."""

    def writes(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):
        x1 *= 0.5
        x2 *= 0.5
        z += 1.0
        return -30.0 * (x1 - xd) - 8.0 * (x2 - xd_dot), z - 1.0

    def copies(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):
        x1, x2 = 0.5 * x1, 0.5 * x2
        return -30.0 * (x1 - xd) - 8.0 * (x2 - xd_dot), z

    study = Study(horizon=1.0)
    runs = [Run(seed=0), Run(seed=1), Run(seed=2)]
    batch = simulate(study, _law(writes), runs, engine="numpy")
    alone = simulate(study, _law(writes), runs[:1], engine="numpy")[0]
    clean = simulate(study, _law(copies), runs, engine="numpy")
    assert [r.metrics for r in batch] == [alone.metrics] * 3 == [r.metrics for r in clean]
    np.testing.assert_array_equal(batch[0].trace["theta"], clean[0].trace["theta"])
    with pytest.raises(
        controllers.UserCodeError, match="its law raised ValueError: assignment destination is read-only"
    ):
        _law(lambda x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c: (c.__setitem__(0, 1.0), z))(
            np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), 0.0, 0.0, 0.0, np.zeros(2), 1e-3
        )


BAD_LAWS = {
    "raises": ("return 1 / 0, z", "its law raised ZeroDivisionError: division by zero"),
    "exits": ("import sys; sys.exit(0)", "its law called sys.exit(0): user code must return, not exit"),
    "interrupts": ("raise KeyboardInterrupt", None),  # in the coordinator: as a Ctrl-C (exit 130)
    "three values": ("return 0.0 * x1, z, z", "its law returned a tuple of 3, expected a pair (u, z_new)"),
    "not a pair": ("return 'u'", "its law returned a str, expected a pair (u, z_new)"),
    "a string force": ("return 'u', z", "its law returned a str as u, expected real numbers (float)"),
    "complex force": ("return (1 + 2j) * x1, z", "its law returned complex numbers as u, expected real numbers"),
    "wrong shape": ("return np.zeros(3), z", "its law returned u of shape (3,) for a batch of shape ()"),
}


@pytest.mark.parametrize("case", list(BAD_LAWS))
def test_a_law_that_misbehaves_is_one_line_naming_it_and_nothing_is_written(case, tmp_path, capsys):
    body, message = BAD_LAWS[case]
    name = own_module(
        tmp_path,
        f"""
        def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):
            {body}

        mine = define(law)
        """,
    )
    out = tmp_path / "out"
    code, stdout, err = run_main(capsys, "run", own_study(tmp_path, [f"{name}:mine"]), "--out", out, "--no-record")
    *notes, estimate, last = err.splitlines()  # why it runs on numpy (if so), what it would take, what stopped it
    for note in notes:  # a law numba cannot compile: one line saying why, and the numpy engine runs it
        assert note.startswith(f"note: {name}:mine runs on the numpy engine: numba cannot compile its law ("), err
    assert estimate.startswith("run: 1 controller x 50 control periods of 0.05 s: about ")
    if message is None:
        assert code == 130 and last == "interrupted"
    else:
        assert code == 2 and last.startswith(f"error: controller {name}:mine: {message}"), err
        assert "Traceback" not in err, err
    assert stdout == "" and (not out.exists() or list(out.iterdir()) == [])


def test_a_module_that_exits_on_import_is_an_error(tmp_path, capsys):
    """A module calling sys.exit(0) at import ended the command with exit 0 and nothing written."""
    name = own_module(tmp_path, "import sys\nsys.exit(0)\nmine = None\n")
    code, _, err = run_main(capsys, "run", own_study(tmp_path, [f"{name}:mine"]), "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1
    assert f"controllers[0]: importing {name!r} called sys.exit(0): a module must not exit" in err


def test_a_changed_law_is_not_mixed_into_a_resumed_sweep(tmp_path):
    """Interrupt a sweep of a user's law, edit the module, resume: the rows came from two laws, exit 0.
    The database records the source's fingerprint; a resume with other source is refused in one line."""
    import sqlite3

    law = "def law(x1, x2, xd, xd_dot, xd_ddot, z, dt, g, c):\n    return {k} * (xd - x1) + 8.0 * (xd_dot - x2), z\n"
    name = own_module(tmp_path, law.format(k=30.0) + "mine = define(law)\n")
    (tmp_path / "base.yaml").write_text("horizon: 0.2\ncontrollers: [bst]\n")
    (tmp_path / "s.yaml").write_text(
        f"base: base.yaml\ncontrollers: ['{name}:mine']\nbatch: 1\naxes: {{pole_mass: [0.1, 0.2, 0.3, 0.4]}}\n"
    )
    db = tmp_path / "out" / "results.sqlite"
    assert cli("sweep", "s.yaml", "--out", "out", "--quiet", "--workers", "1", cwd=tmp_path).returncode == 0
    with sqlite3.connect(db) as conn:  # as a kill part-way leaves it: the first two batches stored
        conn.execute("DELETE FROM runs WHERE run_id >= 2")
    (tmp_path / f"{name}.py").write_text(
        "import numpy as np\nfrom stc_mujoco.control.controllers import define\n"
        + law.format(k=60.0)
        + "mine = define(law)\n"
    )
    before = db.read_bytes()
    r = cli("sweep", "s.yaml", "--out", "out", "--quiet", "--resume", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert f"its rows were simulated with other source of {name}:mine than there is now" in r.stderr
    assert db.read_bytes() == before
    r = cli("sweep", "s.yaml", "--out", "out", "--quiet", cwd=tmp_path)  # without --resume: every row anew
    assert r.returncode == 0, r.stderr
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 4


def test_set_reaches_a_user_controller_s_gains_through_a_quoted_name():
    """`--set gains.custom."mylab.laws:pd_ff".kp=30`: a name with dots and a colon is one part in quotes;
    unquoted, the dots split it and the error says how to quote it."""
    study = load_study(EXAMPLES / "own_controllers.yaml", ['gains.custom."mylab.laws:pd_ff".kp=30'])
    assert study.gains.custom["mylab.laws:pd_ff"] == {"kp": 30.0, "kd": 12.0}
    assert controllers.of_study("mylab.laws:pd_ff", study).packed[0].kp == 30.0
    with pytest.raises(ConfigError) as err:
        load_study(EXAMPLES / "own_controllers.yaml", ["gains.custom.mylab.laws:pd_ff.kp=30"])
    assert str(err.value).startswith("set: gains.custom.mylab: gains for a controller the study does not run")
    assert 'quoted: gains.custom."mylab.laws:pd_ff".GAIN' in str(err.value)
