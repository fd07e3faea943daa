"""The command line follows the tool's rules: one-line errors, exit codes, conventions of the field."""

import re

import pytest
from helpers import PAPER, ROOT, main_cli, sigint_default

from stc_mujoco import __version__
from stc_mujoco.cli import main
from stc_mujoco.resolve import load_study

PAPER_COUNT = len(load_study(PAPER).controllers)  # the paper's eleven and the two baselines


def run_main(capsys, *argv):
    """(exit code, stdout, stderr) of `main(argv)` in this process."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own exits (--help, --version, usage errors)
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["run", PAPER, "--plant", "mujo"],
            "error: --plant: invalid choice: 'mujo' (choose from 'mujoco', 'analytic')",
        ),
        (["run", PAPER, "--controller", "bts"], "error: --controller bts: unknown controller (did you mean 'bst'?"),
        (["run", PAPER, "--controller", "bst", "bst"], "error: --controller bst: named twice"),
        (["run", PAPER, "--out", ""], "error: --out: expected a directory (got an empty path)"),
        (["bench", "--horizon", "0"], "error: --horizon: must be a number of seconds > 0 and <= 1000 (got 0)"),
        (["bench", "--horizon", "nan"], "error: --horizon: must be a number of seconds > 0 and <= 1000 (got nan)"),
        (["bench", "--horizon", "-1"], "error: --horizon: must be a number of seconds > 0 and <= 1000 (got -1)"),
        (["validate", "--seed", "-1"], "error: --seed: must be from 0 to 4,294,967,295 (got -1)"),
        (["validate", "--samples", "1e11"], "error: --samples: expected a whole number (got '1e11')"),
        (["validate", "--samples", "100000000000"], "error: --samples: must be from 1 to 10,000,000"),
        (["sweep"], "error: the following arguments are required: sweep"),
        (
            ["runn"],
            "error: COMMAND: invalid choice: 'runn' (choose from 'check', 'list', 'run', 'study', 'sweep', "
            "'tune', 'bench', 'validate'); did you mean 'run'?",
        ),
    ],
)
def test_bad_arguments_are_one_line(capsys, argv, message):
    code, out, err = run_main(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith(message), err


def test_version_and_help(capsys):
    code, out, _ = run_main(capsys, "--version")
    assert code == 0 and out == f"stc-mujoco {__version__}\n"
    code, out, _ = run_main(capsys, "run", "--help")
    assert code == 0
    assert "examples:" in out and "(default: mujoco)" in out and "main()" not in out
    code, out, _ = run_main(capsys, "--help")
    assert code == 0 and "Reproduce and stress-test" in out


def test_controllers_as_one_list_repeated_or_all(tmp_path):
    r = main_cli(
        "run",
        PAPER,
        "--controller",
        "fl",
        "smc-st",
        "--controller",
        "bst",
        "--no-record",
        "--out",
        tmp_path,
        "--set",
        "horizon=0.2",
    )
    assert r.returncode == 0, r.stderr
    assert [line.split(":")[0] for line in r.stdout.splitlines()] == ["fl", "smc-st", "bst"]
    r = main_cli("run", PAPER, "--controller", "all", "--no-record", "--out", tmp_path, "--set", "horizon=0.1")
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 11, r.stderr


def test_a_sweep_too_big_is_refused_before_expanding(tmp_path, capsys):
    sweep = tmp_path / "big.yaml"
    sweep.write_text(
        f"base: {PAPER}\ncontrollers: all\naxes:\n  pole_mass: {{from: 0.05, to: 1, num: 1000}}\n"
        "  pole_half_length: {from: 0.1, to: 1, num: 1000}\n"
    )
    code, out, err = run_main(capsys, "sweep", sweep, "--out", tmp_path / "out")
    assert code == 2 and err == (
        f"error: --max-runs: {sweep}: the sweep is 11,000,000 runs (11 controllers x 1,000,000 points x 1 repeats), "
        "more than 100,000: raise the limit to run it\n"
    )
    assert not (tmp_path / "out").exists()


def test_ctrl_c_during_start_up_is_one_line(tmp_path):
    """SIGINT lands while the command loads MuJoCo: exit 130, one line, no traceback.

    The signal is sent as soon as MuJoCo's library appears in the process's memory map, that
    is, in the middle of the imports. (In the first tens of milliseconds, before Python has
    loaded the package at all, Ctrl-C is the interpreter's own: no code of the package runs there.)
    """
    import os
    import signal
    import subprocess
    import sys
    import time

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "stc_mujoco",
            "run",
            PAPER,
            "--no-record",
            "--out",
            tmp_path,
        ],  # 20 s: alive when the signal lands
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=sigint_default,
    )
    maps = f"/proc/{proc.pid}/maps"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if "libmujoco" in open(maps).read():
                break
        except OSError:
            pass
        time.sleep(0.002)
    assert proc.poll() is None, "the command ended before the signal could be sent"
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip() == "interrupted", err


def test_study_file_given_to_sweep_says_so(capsys):
    code, _, err = run_main(capsys, "sweep", PAPER)
    assert code == 2 and re.match(r"error: .*paper\.yaml: a study file \(it has no base: and no axes:\)", err)


# --- say before spending (issue 21 item 16) -------------------------------------------------------------------


def test_a_sweep_of_days_is_refused_without_yes_in_one_line(tmp_path, capsys):
    """A 99,000-run sweep of 10^7 physics steps each printed "about 82500.0 min" and started."""
    sweep = tmp_path / "huge.yaml"
    sweep.write_text(
        f"base: {PAPER}\nset: {{horizon: 10000, control_dt: 0.01}}\ncontrollers: all\n"
        "axes:\n  pole_mass: {from: 0.05, to: 1, num: 90}\n  pole_half_length: {from: 0.1, to: 1, num: 100}\n"
    )
    # beneath a file: code that would not refuse fails at once on the output path, not after hours
    (tmp_path / "a-file").write_text("mine")
    out = tmp_path / "a-file" / "out"
    code, stdout, err = run_main(capsys, "sweep", sweep, "--out", out, "--max-runs", "100000", "--workers", "2")
    assert code == 2 and stdout == "" and err.count("\n") == 1, err
    assert err.startswith(
        "error: --yes: sweep huge: 99,000 of 99,000 runs to simulate, 10000 s each (10,000,000 physics steps): "
        "would take about "
    ), err
    assert " days on 2 worker processes; confirm to start it\n" in err
    assert (tmp_path / "a-file").read_text() == "mine"


@pytest.mark.parametrize(
    "argv, what",
    [
        (
            ["run", PAPER, "--controller", "all", "--set", "horizon=1000"],
            "run: 11 controllers x 1,000,000 control periods of 1000 s: would take about ",
        ),
        (
            ["study", PAPER, "--set", "horizon=1000"],
            f"study paper: {PAPER_COUNT} controllers x 1,000,000 control periods, and",
        ),
    ],
)
def test_a_run_or_study_that_would_write_gigabytes_is_refused_without_yes(tmp_path, capsys, argv, what):
    """`run --controller all` at 10^6 periods wrote 8.1 GB without a word; `study --set horizon=1000` said nothing."""
    # beneath a file: code that would not refuse fails at once on the output path, not after hours
    (tmp_path / "a-file").write_text("mine")
    out = tmp_path / "a-file" / "out"
    code, _, err = run_main(capsys, *argv, "--out", out)
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"error: --yes: {what}") and " GB of output; confirm to start it\n" in err, err
    assert (tmp_path / "a-file").read_text() == "mine"


def test_every_command_says_what_it_will_take_before_it_starts(tmp_path):
    r = main_cli("run", PAPER, "--controller", "bst", "--no-record", "--out", tmp_path, "--set", "horizon=0.2")
    assert r.returncode == 0 and r.stderr == "run: 1 controller x 200 control periods of 0.2 s: about 1 s\n", r.stderr
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {PAPER}\nset: {{horizon: 0.2}}\ncontrollers: [bst]\naxes: {{pole_mass: [0.1, 0.2]}}\n")
    r = main_cli("sweep", sweep, "--out", tmp_path / "sweep", "--workers", "1")
    assert r.returncode == 0, r.stderr
    assert "sweep s: 2 of 2 runs to simulate, 0.2 s each (200 physics steps): about 1 s in this process" in r.stderr


def test_the_limits_of_an_estimate_on_both_sides():
    from stc_mujoco.config import ParameterError
    from stc_mujoco.outputs.progress import MAX_BYTES, MAX_SECONDS, Estimate

    for seconds, size in ((MAX_SECONDS, 0), (1, MAX_BYTES)):
        Estimate("x", seconds, size).check(False)  # at the limits: no confirmation needed
    for seconds, size, said in ((MAX_SECONDS + 1, 0, "about 60 min"), (1, MAX_BYTES + 1, "about 2.0 GB of output")):
        with pytest.raises(ParameterError, match=f"x: would take {said}; confirm to start it"):
            Estimate("x", seconds, size).check(False)
        Estimate("x", seconds, size).check(True)  # --yes


# --- SIGTERM and the engine (issue 21 item 13, issue 22) ---------------------------------------------------------


def test_the_command_line_writes_no_environment_variable(tmp_path, monkeypatch, capsys):
    """The engine was passed to the workers through STC_MUJOCO_ENGINE, which the command line wrote."""
    import os

    monkeypatch.delenv("STC_MUJOCO_ENGINE", raising=False)
    code, out, err = run_main(
        capsys, "run", PAPER, "--controller", "fl", "--no-record", "--engine", "numpy", "--out", tmp_path,
        "--set", "horizon=0.1",
    )  # fmt: skip
    assert code == 0, err
    assert "STC_MUJOCO_ENGINE" not in os.environ
    import json

    assert json.loads((tmp_path / "fl" / "metrics.json").read_text())["engine"] == "numpy"


@pytest.mark.parametrize("command", ["study", "sweep", "tune", "bench"])
def test_help_says_each_default_once(capsys, command):
    """`(default: png) (default: None)` was printed for --format; --max-runs had no default."""
    code, out, _ = run_main(capsys, command, "--help")
    assert code == 0 and "(default: None)" not in out
    for option in re.split(r"\n  (?=-)", out)[1:]:
        assert option.count("(default:") <= 1, option
    if command == "sweep":
        assert "(default: 100,000)" in " ".join(out.split())


def test_bare_command_names_the_commands(capsys):
    code, out, err = run_main(capsys)
    assert code == 2 and out == ""
    for name in ("check", "list", "run", "study", "sweep", "tune", "bench", "validate"):
        assert re.search(rf"^\s+{name}\s", err, re.M), name


def test_the_unknown_axis_error_names_controller_model(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {PAPER}\ncontrollers: [bst]\naxes:\n  controler_model.pole_mass: [0.1]\n")
    r = main_cli("sweep", sweep, "--out", tmp_path / "out")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and not (tmp_path / "out").exists(), r.stderr
    assert (
        "did you mean 'controller_model.pole_mass'? expected a dotted path into plant, perturbation, initial or controller_model"
        in r.stderr
    )
