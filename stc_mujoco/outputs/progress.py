"""The one progress line of `study`, `sweep` and `tune`, on stderr (tqdm).

On a terminal it is a bar that redraws in place: done of total, the rate, the time left,
and a short note (the last finished job, the best objective so far). Where stderr is not
a terminal (a log, CI) the bar is left out and only `write` lines appear, one per event,
so logs stay readable. The rate counts only what is done in this session (a resumed sweep
starts with what it found stored).
"""

from __future__ import annotations

import sys

from tqdm import tqdm

from stc_mujoco.config import ParameterError


class Progress:
    """`advance(n, note=...)` after each unit of work; `write(line)` for a log line; `close()` at the end."""

    def __init__(
        self, total: int, *, done: int = 0, label: str = "", unit: str = "runs", enabled: bool = True, stream=None
    ):
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.total, self.done = total, done
        bar = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self._bar = tqdm(
            total=total,
            initial=done,
            desc=label,
            unit=f" {unit}",
            file=self.stream,
            disable=not bar,
            dynamic_ncols=True,
            smoothing=0.1,
            leave=True,
        )

    def advance(self, n: int = 1, *, note: str | None = None) -> None:
        self.done += n
        if note is not None:
            self._bar.set_postfix_str(note, refresh=False)
        self._bar.update(n)

    def write(self, line: str) -> None:
        """A line above the bar (or alone, without a terminal)."""
        if self.enabled:
            self._bar.write(line, file=self.stream)

    def close(self) -> None:
        self._bar.close()


# --- what a command will take, said before it starts --------------------------------------------

# Physics steps one core simulates per second, closed loop, RK4: native measured with `make sweep`
# (539 runs x 10,000 steps simulated in 26.6 s on 2 cores), numpy with `make tune` (300 trials x 9
# runs x 10,000 steps in 216 s on 2 cores). Only for the estimates below.
STEPS_PER_CORE_SECOND = {"native": 1.0e5, "numpy": 6.0e4}
# Bytes written per control sample of a kept run: trace.csv, its NAME.rrd, and its share of
# compare.rrd (measured on 20 s runs of bst, smc-st and fl: 259, 325 and 304 bytes).
TRACE_BYTES, RECORDING_BYTES, COMPARE_BYTES = 260, 330, 310
ROW_BYTES = 2_000  # a sweep row in results.sqlite and results.csv, or a tune trial in tune.sqlite
# `study`'s work besides one run per controller and plant (the analyses beyond the paper, the
# control-period sweep, the orbits, the figures: capped horizons), in core-seconds at physics_dt
# 1 ms, from `make study` (22.9 s on 2 cores, of which the paper's runs about 2 s).
STUDY_FIXED_CORE_SECONDS = 42.0
MAX_SECONDS = 3600.0  # beyond this a command refuses to start without --yes
MAX_BYTES = 2e9  # likewise for what it would write


def duration(seconds: float) -> str:
    """`seconds` as a person reads a duration: about 40 s, 12 min, 3.5 h, 9 days."""
    if seconds < 90:
        return f"{max(1, round(seconds))} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    if seconds < 48 * 3600:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:,.0f} days"


def size(n: float) -> str:
    """A number of bytes: 120 MB, 8.1 GB."""
    return f"{n / 1e9:.1f} GB" if n >= 1e9 else f"{max(1, round(n / 1e6))} MB"


class Estimate:
    """What a command will take: `what` it runs, about how many `seconds`, how many `bytes` it
    writes, `where` (on which processes). `line()` says it; `check(yes)` refuses a command of
    more than `MAX_SECONDS` or `MAX_BYTES` unless `yes`."""

    def __init__(self, what: str, seconds: float, bytes_: float = 0.0, where: str = ""):
        self.what, self.seconds, self.bytes, self.where = what, seconds, bytes_, where

    def line(self) -> str:
        disk = f", about {size(self.bytes)} written" if self.bytes >= 1e8 else ""
        return f"{self.what}: about {duration(self.seconds)}{disk}" + (f" {self.where}" if self.where else "")

    def check(self, yes: bool) -> None:
        """ParameterError(`yes`) in one line saying what it would take, when over the limits and not `yes`."""
        big = []
        if self.seconds > MAX_SECONDS:
            big.append(f"about {duration(self.seconds)}" + (f" {self.where}" if self.where else ""))
        if self.bytes > MAX_BYTES:
            big.append(f"about {size(self.bytes)} of output")
        if big and not yes:
            raise ParameterError("yes", f"{self.what}: would take {' and '.join(big)}; confirm to start it")


def simulation_seconds(steps: float, engine: str, cores: int) -> float:
    """About how long `steps` physics steps take on `cores` cores with `engine`."""
    return steps / (STEPS_PER_CORE_SECOND.get(engine, STEPS_PER_CORE_SECOND["numpy"]) * max(1, cores))


def run_estimate(study, names, *, record: bool, engine: str = "native") -> Estimate:
    """What `run` will take: each controller one run after the other, its trace and recordings written."""
    n = len(names)
    samples = study.ticks + 1
    per = TRACE_BYTES + ((RECORDING_BYTES + (COMPARE_BYTES if n > 1 else 0)) if record else 0)
    seconds = simulation_seconds(n * study.ticks * study.substeps, engine, 1)
    what = f"run: {n} controller{'s' if n > 1 else ''} x {study.ticks:,} control periods of {study.horizon:g} s"
    return Estimate(what, seconds, n * samples * per)


def study_estimate(study, *, engine: str = "native", cores: int = 1) -> Estimate:
    """What `study` will take: every controller on MuJoCo (trace and recordings written) and on the
    analytical plant, and the rest of the study (`STUDY_FIXED_CORE_SECONDS`, at most, scaled by the
    physics step), on `cores` worker processes."""
    names = study.controllers
    n = len(names)
    steps = 2 * n * study.ticks * study.substeps
    fixed = STUDY_FIXED_CORE_SECONDS * max(1.0, 1e-3 / study.physics_dt)
    seconds = simulation_seconds(steps, engine, cores) + fixed / max(1, cores)
    written = n * (study.ticks + 1) * (TRACE_BYTES + RECORDING_BYTES + COMPARE_BYTES)
    what = f"study {study.name}: {n} controllers x {study.ticks:,} control periods, and the analyses"
    return Estimate(what, seconds, written, f"on {cores} worker process{'es' if cores > 1 else ''}")
