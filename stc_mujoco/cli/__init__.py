"""The `stc-mujoco` command line: a thin layer over the Python API.

Each command parses its arguments (`cli.parser`) and calls one function of the package
(`cli.commands`). Bad input (a study file, an option, an output directory) exits with code 2
and one line `error: ...` on stderr, before anything is simulated or written; so does a run
that cannot go on (a user's law that raises, a worker process that died, a lost Dask
scheduler: what was stored stays stored). Ctrl-C at any moment exits with 130 and one line,
SIGTERM (`docker stop`, `kill`) likewise with 143 (`cli.signals`). Domain errors name their
parameter (`ParameterError`); this package alone knows which flag sets it (`FLAGS`). Every
command that simulates says first about how long it will take (and how much it writes, where
that is large), and refuses one of more than an hour or 2 GB unless given `--yes`.
"""

from __future__ import annotations

import signal
import sys

from stc_mujoco.cli.parser import build
from stc_mujoco.cli.signals import Terminated, interrupt, on_sigterm, reset, stopped

__all__ = ["FLAGS", "Terminated", "main"]

# Domain parameters and the flags that set them (errors name the parameter; the CLI shows the flag).
FLAGS = {
    "plant": "--plant",
    "out": "--out",
    "scheduler": "--scheduler",
    "workers": "--workers",
    "controller": "--controller",
    "horizon": "--horizon",
    "engine": "--engine",
    "max_runs": "--max-runs",
    "trials": "--trials",
    "seeds": "--seeds",
    "yes": "--yes",
    "set": "--set",
}

# The modules each command needs, imported with Ctrl-C held back (see `main`).
MODULES = {
    "check": ("stc_mujoco.config",),
    "list": ("stc_mujoco.control.registry",),
    "run": ("stc_mujoco.study.runs",),
    "study": ("stc_mujoco.study.run",),
    "sweep": ("stc_mujoco.sweeps.run",),
    "tune": ("stc_mujoco.tune.run", "stc_mujoco.tune.seeds"),
    "bench": ("stc_mujoco.sim.bench",),
    "validate": ("stc_mujoco.physics.validate",),
}


def main(argv: list[str] | None = None) -> int:
    """Parse `argv`, run the command; the exit code (0, 1 for a failed check, 2 bad input, 130 Ctrl-C)."""
    reset()
    main_thread = _is_main_thread()  # signal handlers belong to the main thread (`main` called from a thread: none)
    previous = signal.signal(signal.SIGTERM, on_sigterm) if main_thread else None
    try:
        return _main(argv)
    except KeyboardInterrupt:
        word, code = stopped()
        print(word, file=sys.stderr)
        return code
    except BrokenPipeError:  # `stc-mujoco check --show | head`: the reader left; say nothing more
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:
        if interrupt(exc) is None:
            raise
        word, code = stopped()  # a signal inside a serializer (see `signals.interrupt`): the same one line
        print(word, file=sys.stderr)
        return code
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


def _is_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _main(argv) -> int:
    import importlib

    parser = build()
    args = parser.parse_args(argv)
    if args.command is None:  # bare `stc-mujoco`: what it can do
        parser.print_help(sys.stderr)
        return 2
    if args.command == "bench" and args.controller and len(args.controller) != 1:
        print("error: --controller: bench times one controller (see stc-mujoco bench --help)", file=sys.stderr)
        return 2
    # Import what the command needs with Ctrl-C held back: an interrupt in the middle of an import
    # (MuJoCo's among them) would otherwise end in a traceback or an ImportError; it is delivered
    # right after, where it is the one-line "interrupted" above.
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        from stc_mujoco.config import ConfigError, ParameterError  # pydantic: not for --help, and Ctrl-C held

        for module in MODULES.get(args.command, ()):
            importlib.import_module(module)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
    try:
        return args.func(args)
    except ParameterError as exc:
        print(f"error: {exc.cli_text(FLAGS.get(exc.param, exc.param))}", file=sys.stderr)
        return 2
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
