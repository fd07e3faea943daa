"""Wall time of one 20 s run at 1 kHz (simulate + trace.csv + metrics.json), with and without
its Rerun recording, best (and median) of N interleaved repeats in one process; each repeat
runs the two in a shuffled order (seeded), so neither always follows the other.

    .venv/bin/python benchmarks/run_and_record.py [--repeat N] [--controller NAME]

Prints both times and the recording's overhead as a ratio, in wall time and in CPU time of
the process (all threads: rerun encodes chunks on background threads). CPU time is the
steadier of the two on a shared machine: other processes slow the wall clock of both runs,
not by the same amount. `import rerun` (about 0.45 s, once per process) is paid before
timing and reported separately; so is the write of one recording alone.
"""

from __future__ import annotations

import argparse
import random
import statistics
import tempfile
import time
from pathlib import Path

from stc_mujoco.resolve import load_study
from stc_mujoco.study.runs import run_controllers

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--controller", default="bst")
    args = ap.parse_args()
    study = load_study(ROOT / "studies" / "paper.yaml")
    t0 = time.perf_counter()
    import rerun  # noqa: F401  (import cost, once per process)

    from stc_mujoco.outputs import recording

    print(f"import rerun: {time.perf_counter() - t0:.3f} s (once per process)")
    wall: dict[bool, list[float]] = {False: [], True: []}
    cpu: dict[bool, list[float]] = {False: [], True: []}
    order = random.Random(0)
    with tempfile.TemporaryDirectory() as tmp:
        out = run_controllers(study, [args.controller], out=Path(tmp), record=True, quiet=True)  # warm-up
        for i in range(args.repeat):
            for record in order.sample((False, True), 2):
                t, c = time.perf_counter(), time.process_time()
                run_controllers(study, [args.controller], out=Path(tmp) / f"{i}-{record}", record=record, quiet=True)
                wall[record].append(time.perf_counter() - t)
                cpu[record].append(time.process_time() - c)
        trace = out[0].result.trace
        alone = float("inf")
        for i in range(args.repeat):
            t = time.perf_counter()
            recording.write_recording(Path(tmp) / f"alone{i}.rrd", trace, pole_half_length=0.5)
            alone = min(alone, time.perf_counter() - t)
    best = {k: min(v) for k, v in wall.items()}
    mid = {k: statistics.median(v) for k, v in wall.items()}
    best_cpu = {k: min(v) for k, v in cpu.items()}
    print(f"run without recording: {best[False]:.3f} s wall (median {mid[False]:.3f}), {best_cpu[False]:.3f} s CPU")
    print(f"run with recording:    {best[True]:.3f} s wall (median {mid[True]:.3f}), {best_cpu[True]:.3f} s CPU")
    print(
        f"recording overhead:    {best[True] / best[False] - 1:+.1%} wall (median {mid[True] / mid[False] - 1:+.1%}), "
        f"{best_cpu[True] / best_cpu[False] - 1:+.1%} CPU"
    )
    print(f"write_recording alone: {alone * 1e3:.1f} ms wall ({len(trace)} samples)")


if __name__ == "__main__":
    main()
