"""The arguments of `stc-mujoco`: one argparse parser, its types and its one-line errors.

The only module that knows flag names, with `cli.FLAGS` (a domain error names its parameter;
`cli.main` shows the flag). Help shows a default only where there is one to show.
"""

from __future__ import annotations

import argparse
import math

import stc_mujoco.cli.commands as commands
from stc_mujoco import __version__


def _formats(text: str) -> list[str]:
    from stc_mujoco.outputs.style import FORMATS  # numpy: only where --formats is given, not for --help

    names = [f.strip().lower().lstrip(".") for f in text.split(",") if f.strip()]
    bad = [f for f in names if f not in FORMATS]
    if not names or bad:
        raise argparse.ArgumentTypeError(
            f"expected {', '.join(FORMATS)} or several joined by commas, e.g. pdf,png (got {text!r})"
        )
    return names


def _int_in(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number (got {text!r})") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be from {lo:,} to {hi:,} (got {value:,})")
        return value

    return parse


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds (got {text!r})") from None
    if not (math.isfinite(value) and 0 < value <= 1000):
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0 and <= 1000 (got {text})")
    return value


def _directory(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a directory (got an empty path)")
    return text


def _field_value(text: str) -> str:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected FIELD=VALUE, e.g. --set horizon=5 (got {text!r})")
    return text


class _Parser(argparse.ArgumentParser):
    """argparse with the tool's one-line errors: `error: --flag: what was wrong`, exit code 2."""

    def error(self, message: str):
        import difflib
        import re

        message = message.replace("argument ", "", 1)
        m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)$", message)
        if m:
            choices = re.findall(r"'([^']*)'", m[2])
            near = difflib.get_close_matches(m[1], choices, n=1)
            if near:
                message += f"; did you mean {near[0]!r}?"
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


class _Help(argparse.RawDescriptionHelpFormatter):
    """The help with each option's default where it has one to show: none for a flag, an empty list,
    or an option whose help already says what happens without it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "(default" in text or "%(default)" in text or action.default in (None, False, [], argparse.SUPPRESS):
            return text
        return f"{text} (default: %(default)s)"


def build() -> argparse.ArgumentParser:
    """The parser of every command (each sets `func`: its function in `cli.commands`)."""
    parser = _Parser(
        prog="stc-mujoco",
        description="Reproduce and stress-test the backstepping super-twisting sliding-mode controller of Rabbani & "
        "Kardehi Moghaddam (2025) on a MuJoCo cart-pole: run controllers, regenerate the paper's figures and "
        "tables, sweep model mismatch.",
        epilog="examples:\n  stc-mujoco study studies/paper.yaml\n  stc-mujoco run studies/paper.yaml --controller bst"
        " smc-st --set horizon=5\n  stc-mujoco sweep studies/sweep_mass_length.yaml --workers 2\n\n"
        "Run `stc-mujoco COMMAND --help` for a command's options.",
        formatter_class=_Help,
    )
    parser.add_argument("--version", action="version", version=f"stc-mujoco {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)  # none: `main` shows help

    def command(name, help_, examples=()):
        epilog = ("examples:\n" + "\n".join(f"  stc-mujoco {name} {e}" for e in examples)) if examples else None
        return sub.add_parser(name, help=help_, description=help_, epilog=epilog, formatter_class=_Help)

    def with_study(p):
        p.add_argument("study", help="study YAML file (see docs/schema.md)")
        p.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="FIELD=VALUE",
            type=_field_value,
            help="override a study field by its dotted path, e.g. --set horizon=5 (repeatable); a part with dots in "
            "double quotes: --set 'gains.custom.\"mylab.laws:pd_ff\".kp=30'",
        )
        return p

    def with_figures(p):
        p.add_argument(
            "--format",
            dest="formats",
            action="extend",
            type=_formats,
            default=None,
            metavar="FORMAT",
            help="figure formats: png, pdf, svg; several by commas or repeated (--format pdf,png); each figure is "
            "written once per format, the first is the one the report links (default: png)",
        )
        p.add_argument("--dpi", type=_int_in(30, 1200), default=150, help="resolution of the PNG figures")
        p.add_argument("--no-titles", action="store_true", help="figures without titles (for a paper's own captions)")

    def with_engine(p):
        p.add_argument(
            "--engine",
            choices=("native", "numpy"),
            default="native",
            help="the closed loop: native (compiled with numba, MuJoCo's own speed) or numpy (the oracle, the same "
            "results); a law of your own runs compiled too where numba compiles it, else on numpy (a note says why)",
        )
        p.add_argument(
            "--yes",
            action="store_true",
            help="start even when the estimate is more than an hour or 2 GB of output (refused without it)",
        )

    def with_controllers(p, help_):
        p.add_argument("--controller", nargs="+", action="extend", metavar="NAME", help=help_)

    p = with_study(
        command(
            "check",
            "load and validate a study file, print what it runs; simulate nothing",
            ["studies/paper.yaml", "studies/paper.yaml --show", "studies/paper.yaml --set plant.pole_mass=0.3"],
        )
    )
    p.add_argument(
        "--show",
        action="store_true",
        help="print the resolved study as YAML, each field with its unit, default and meaning",
    )
    p.set_defaults(func=commands.check)

    command("list", "the controllers, one line each").set_defaults(func=commands.list_controllers)

    p = with_study(
        command(
            "run",
            "simulate controllers of a study; write trace.csv, metrics.json and NAME.rrd",
            [
                "studies/paper.yaml --controller bst",
                "studies/paper.yaml --controller all --no-record",
                "studies/paper.yaml --controller smc-st --set plant.actuator_tau=0.01",
            ],
        )
    )
    with_controllers(p, "controllers to run (names, `all`, or module:attribute; repeatable; default: the study's)")
    p.add_argument(
        "--plant",
        choices=("mujoco", "analytic"),
        default="mujoco",
        help="the MuJoCo rigid body or RK4 of the analytical model",
    )
    p.add_argument("--out", default="out", type=_directory, help="output directory")
    p.add_argument("--no-record", action="store_true", help="do not write the Rerun recordings")
    with_engine(p)
    p.set_defaults(func=commands.run)

    p = with_study(
        command(
            "study",
            "regenerate every figure and table of the paper, and the report",
            [
                "studies/paper.yaml",
                "studies/paper.yaml --out out/mine --set horizon=10",
                "studies/paper.yaml --out out/paper --format pdf,png --no-titles",
            ],
        )
    )
    p.add_argument(
        "--out",
        default=None,
        type=_directory,
        help="output directory (default: out/study for the paper's study, out/studies/<name> for another)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    with_figures(p)
    with_engine(p)
    p.set_defaults(func=commands.study)

    p = command(
        "sweep",
        "model-mismatch robustness sweep into SQLite, with a summary and figures",
        [
            "studies/sweep_mass_length.yaml",
            "studies/sweep_mass_length.yaml --resume",
            "studies/sweep_mass_length.yaml --scheduler tcp://127.0.0.1:8786",
        ],
    )
    p.add_argument("sweep", help="sweep YAML file (see docs/schema.md)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        type=_field_value,
        help="override a field of the base study after the file's set:, e.g. --set horizon=2",
    )
    p.add_argument("--out", default=None, type=_directory, help="output directory (default: out/sweeps/<name>)")
    p.add_argument(
        "--workers", type=_int_in(1, 1024), default=None, help="local worker processes (default: one per core)"
    )
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://HOST:8786")
    p.add_argument("--resume", action="store_true", help="continue an interrupted sweep in --out")
    p.add_argument(
        "--max-runs",
        type=_int_in(1, 10**9),
        default=None,
        metavar="N",
        help="the most runs the sweep may have (default: 100,000): a larger sweep is refused before it starts",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    with_figures(p)
    with_engine(p)
    p.set_defaults(func=commands.sweep)

    p = command(
        "tune",
        "tune every controller of a tune file with the same budget, for the same plants and limits (optuna)",
        [
            "studies/tune_equal_effort.yaml",
            "studies/tune_equal_effort.yaml --trials 100 --resume",
            "studies/tune_equal_effort.yaml --seeds 0-4 --yes",
            "studies/tune_equal_effort.yaml --scheduler tcp://127.0.0.1:8786",
        ],
    )
    p.add_argument("tune", help="tune YAML file (see README: Fair comparisons)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        type=_field_value,
        help="override a field of the base study after the file's set:, e.g. --set horizon=5",
    )
    p.add_argument("--out", default=None, type=_directory, help="output directory (default: out/tune/<name>)")
    p.add_argument(
        "--trials",
        type=_int_in(1, 10_000),
        default=None,
        metavar="N",
        help="trials per controller, instead of the file's budget (with --resume: continue a finished tune)",
    )
    p.add_argument(
        "--workers", type=_int_in(1, 1024), default=None, help="local worker processes (default: one per core)"
    )
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://HOST:8786")
    p.add_argument(
        "--seeds",
        default=None,
        metavar="SEEDS",
        help="tune once per seed (0-4, or 0,2,7) into --out/seed-N and write seeds.md: medians, ranges and ranks",
    )
    p.add_argument("--resume", action="store_true", help="continue an interrupted tune in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    with_engine(p)
    p.set_defaults(func=commands.tune)

    p = command(
        "bench",
        "env-steps per second: bare rollout, the batched engine, the plain loop",
        ["", "--plants 1", "--integrator Euler"],
    )
    p.add_argument("--batch", type=_int_in(1, 100_000), default=512, help="runs in the batch")
    p.add_argument("--threads", type=_int_in(1, 1024), default=None, help="engine threads (default: all cores)")
    p.add_argument("--horizon", type=_seconds, default=2.0, help="simulated seconds per run")
    p.add_argument(
        "--integrator", choices=("RK4", "Euler", "implicit", "implicitfast"), default="RK4", help="MuJoCo's integrator"
    )
    with_controllers(p, "the controller to time (one)")
    p.add_argument("--loop-runs", type=_int_in(1, 10_000), default=8, help="runs timed for the plain loop")
    p.add_argument(
        "--plants",
        type=_int_in(1, 100_000),
        default=None,
        help="distinct plant parameter sets in the batch (default: one per run)",
    )
    p.set_defaults(func=commands.bench)

    p = command(
        "validate",
        "check MuJoCo's dynamics against the analytical model (exit 1 on a failure); with a study naming your own "
        "model (plant.mjcf), also the model-form error of the paper's model on it",
        ["", "--samples 100000 --seed 3", "examples/own_model.yaml"],
    )
    p.add_argument("study", nargs="?", default=None, help="a study whose plant.mjcf to measure too (optional)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        type=_field_value,
        help="override a field of the study, e.g. --set plant.pole_mass=0.2 (repeatable)",
    )
    p.add_argument("--samples", type=_int_in(1, 10_000_000), default=10_000, help="random states per parameter set")
    p.add_argument("--seed", type=_int_in(0, 2**32 - 1), default=0, help="seed of the random states")
    p.set_defaults(func=commands.validate)
    return parser
