"""Compile everything numba compiles, once, into its cache on disk: `python -m stc_mujoco.sim.warmup`.

numba compiles a function on its first call in a process and keeps the machine code on disk
(`cache=True`), so later processes load it in a fraction of a second. Right after an install
the cache is empty, and every process that starts at once (the study's two workers, the test
workers and the processes they start) compiles the same functions side by side: measured on a
clean clone, `make test` spent 87 CPU-s more than with a warm cache. `make venv` runs this once
after installing (a few seconds), so nothing after it compiles what the package ships.
"""

from __future__ import annotations

import sys
import time

from stc_mujoco.analysis import return_map
from stc_mujoco.config import Disturbance, Perturbation, Study
from stc_mujoco.control import controllers
from stc_mujoco.sim.engine import Run, simulate


def warm() -> float:
    """Call each compiled function of the package once (the native loop on both plants, with the worst-case
    perturbation, the built-in laws, and the theory's return map); the seconds it took."""
    t0 = time.perf_counter()
    study = Study(horizon=0.004, control_dt=0.002, physics_dt=0.001)
    worst = Perturbation(disturbance=Disturbance(kind="worst", lipschitz=1.0))
    for plant in ("mujoco", "analytic"):
        simulate(study, controllers.of_study("bst", study), [Run(), Run(perturbation=worst)], plant=plant)
    return_map.half_return_gain_numeric(2.0, 8.0, 4.0, c2=1.0)
    return time.perf_counter() - t0


def main() -> int:
    seconds = warm()
    print(f"compiled code cached ({seconds:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
