"""The full grids of report section 6.5 (equal effort): `make effort`.

    .venv/bin/python -m tools.effort_grid [STUDY] [--out out/effort] [--workers N]

Runs `study.analyses.effort.FULL` (alpha x omega x c2 from every initial state of its set, and bst over
c2 on every plant of `make sweep`'s pole mass x half-length grid) through the analysis' own tasks and
findings, its batches on `--workers` processes (default: one per core), and writes to `--out`:
`beyond_effort.csv` and `beyond_effort_mismatch.csv` (every run), `effort.md` (subsection 6.5 of the
report on the full grids) and `beyond_equal_effort.png`. `make study` runs the smaller `GRID`; a sweep
file cannot hold these grids, since a sweep's axes move the plant, not the gains.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from stc_mujoco.outputs import beyond_figures
from stc_mujoco.outputs.report import render
from stc_mujoco.outputs.tables import records_csv
from stc_mujoco.outputs.textio import write_text
from stc_mujoco.report import effort as section
from stc_mujoco.report.model import Image, S
from stc_mujoco.resolve import load_study
from stc_mujoco.study.analyses import effort


def _run(batch):
    return batch.fn(*batch.args)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", nargs="?", default="studies/paper.yaml", help="the study whose gains and plant it reads")
    ap.add_argument("--out", default="out/effort", help="output directory")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: one per core)")
    args = ap.parse_args(argv)
    study = load_study(args.study)
    grid = effort.grid_for(study, effort.FULL)
    batches = sorted(effort.batches(study, grid), key=lambda b: -b.cost)
    t0 = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(max(1, args.workers)) as pool:
        for i, got in enumerate(pool.map(_run, batches), 1):
            rows += got
            print(f"\r{i}/{len(batches)} batches ({time.perf_counter() - t0:.0f} s)", end="", file=sys.stderr)
    print(file=sys.stderr)
    runs = [r for r in rows if isinstance(r, effort.EffortRun)]
    mismatch = [r for r in rows if isinstance(r, effort.MismatchRun)]
    found = effort.findings_of(study, grid, runs, mismatch)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for rec in found.records():
        write_text(out / rec.name, records_csv(rec))
    beyond_figures.equal_effort(out / effort.FIGURE.filename, findings=found)
    image = Image("equal effort", effort.FIGURE.filename)
    write_text(out / "effort.md", render(S("Equal effort on the full grids", section.blocks(found, image))))
    print(f"{len(runs)} grid runs, {len(mismatch)} mismatch runs in {time.perf_counter() - t0:.0f} s -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
