"""The checks of a run's fields that `Study` and every sweep point share: the delay and the actuator
lag against the timing (`run_fault`, `lag_error`). The worst-case disturbance against the controllers
is the registry's (`control.registry.worst_error`)."""

from __future__ import annotations

from stc_mujoco.config.perturbation import Perturbation
from stc_mujoco.config.plant import Plant


def run_fault(study, plant: Plant, perturbation: Perturbation) -> tuple[tuple, str, object] | None:
    """(field path, why, value) where a run's plant or perturbation does not fit the study's timing,
    or None: the checks of `Study` that read a run's fields, also applied to every sweep point."""
    ticks = round(study.horizon / study.control_dt)
    if perturbation.delay > ticks:
        return ("perturbation", "delay"), f"must be at most the run's {ticks} control periods", perturbation.delay
    lag = lag_error(plant.actuator_tau, study.physics_dt, study.integrator)
    if lag:
        return ("plant", "actuator_tau"), lag, plant.actuator_tau
    return None


def lag_error(tau: float, physics_dt: float, integrator: str) -> str | None:
    """Why an actuator lag `tau` cannot be simulated at `physics_dt` by `integrator`, or None.

    RK4 integrates the lag's filter explicitly: at h/tau = 2.79 it stops decaying and beyond it
    diverges (a fall that is the integrator's, not the plant's); at h/tau <= 1 one step is within
    2 % of exp(-h/tau). Euler and the implicit integrators use MuJoCo's exact filter (any tau)."""
    if integrator == "RK4" and 0 < tau < physics_dt:
        return (
            f"must be 0 or at least physics_dt ({physics_dt:g} s) under RK4, which cannot resolve a faster lag "
            "(use a smaller physics_dt, or integrator: Euler, whose filter is exact)"
        )
    return None
