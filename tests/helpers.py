"""What the tests share: the repository's paths and the real command line.

Imported by the test modules as `from helpers import ...` (`tests/` is on pytest's `pythonpath`).
"""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "studies" / "paper.yaml"
SHORT_STUDY = ("--set", "horizon=1")  # the paper's study, short: every figure, table and analysis


def examples(n: int) -> int:
    """`n` hypothesis examples in the thorough profile (hypothesis' default, 100 a test), a fifth of them
    under `--hypothesis-profile=fast` (tests/conftest.py; `make test` uses it, `make test-slow` does not)."""
    from hypothesis import settings

    return max(5, n * settings.default.max_examples // 100)


def cli(*args, cwd=None, timeout=300):
    """Run the real command line (`python -m stc_mujoco ...`) and return the CompletedProcess."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(
        [sys.executable, "-m", "stc_mujoco", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=timeout,
    )


def main_cli(*args, cwd=None, timeout=None):
    """The command line run in this process (`stc_mujoco.cli.main`), its output captured: a
    CompletedProcess like `cli`'s, without the second or two a new interpreter costs. A `cwd` or a
    `timeout` (a run that must end in bounded time) runs `cli` in a child instead."""
    import contextlib
    import io

    if cwd is not None or timeout is not None:
        return cli(*args, cwd=cwd, timeout=timeout or 300)
    from stc_mujoco.cli import main

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code if isinstance(exc.code, int) else 2
    return subprocess.CompletedProcess(["stc-mujoco", *argv], code, out.getvalue(), err.getvalue())


def sigint_default() -> None:
    """`preexec_fn` for a child that a test interrupts with SIGINT: a shell that starts a job in
    the background without job control (`make test &`) leaves SIGINT ignored, the child would
    inherit that and never see the test's Ctrl-C; a terminal's Ctrl-C finds it at its default."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def behind_the_test() -> None:
    """`preexec_fn` for a child that a test stops part-way (`sigint_default`, and niced by 10): the
    test polls every few ms for the moment to stop it, and on a loaded machine a child at the same
    priority could finish all its work between two polls of a starved test ("stopped with 12 of 12
    trials"). Niced, it gets about a tenth of a core's share against the test; it does the same work."""
    import os

    sigint_default()
    os.nice(10)


def processes() -> dict[int, tuple[int, str]]:
    """pid -> (parent pid, state) of every process (Linux /proc)."""
    out = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            out[int(d.name)] = (int(fields[1]), fields[0])
    return out


def pool_workers(pid: int) -> list[int]:
    """The live worker processes of the command `pid`: forked by its fork server (a child of it)."""
    procs = processes()
    children = {p for p, (parent, _) in procs.items() if parent == pid}
    return sorted(p for p, (parent, state) in procs.items() if parent in children and state != "Z")


def session_left(sid: int, wait: float = 10.0) -> list[int]:
    """The live processes still in session `sid` after at most `wait` s (none: no orphan)."""
    import time

    def live() -> list[int]:
        out = []
        for d in Path("/proc").iterdir():
            if d.name.isdigit():
                try:
                    fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
                except OSError:
                    continue
                if int(fields[3]) == sid and fields[0] != "Z":
                    out.append(int(d.name))
        return out

    deadline = time.monotonic() + wait
    while live() and time.monotonic() < deadline:
        time.sleep(0.1)
    return live()
