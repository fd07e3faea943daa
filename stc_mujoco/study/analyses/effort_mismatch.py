"""Equal effort's last panel: bst over c2 on plants of other pole mass and length than its model (report 6.5).

Each run is bst at one c2 on one mismatched plant from the study's start; whether it tracks is `TRACKS`,
`make sweep`'s criteria, beside the generalized super-twisting's bound on the linear term
(`analysis.backstepping.linear_term_bound`) computed from the plant's loop gain and the gravity the model's
cancellation misses (`gravity_mismatch`). `study.analyses.effort` plans these runs and summarizes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from stc_mujoco.analysis import backstepping, criteria
from stc_mujoco.analysis.findings import quantity
from stc_mujoco.config import Plant, Study
from stc_mujoco.control import controllers
from stc_mujoco.physics import analytic
from stc_mujoco.study.analyses.common import derive, loop_gain, run_batch, run_of

if TYPE_CHECKING:  # the grid is effort's, which imports this module
    from stc_mujoco.study.analyses.effort import Grid

TRACKS = criteria.Criteria(
    steady_state_error=0.01, chattering_tv_steady=50.0
)  # `make sweep`'s (sweep_mass_length.yaml)


@dataclass(frozen=True)
class MismatchRun:
    """bst at a c2 on a plant of other pole mass (kg) and half-length (m): steady max |e| (rad), steady TV of u
    (N/s), the loop gain g = b/b_model, the missed gravity gain kappa (1/s^2, `gravity_mismatch`), the linear
    term's bound (`backstepping.linear_term_bound`), and whether it tracks (TRACKS)."""

    mass: float
    length: float
    c2: float
    fell: float | None
    steady_state_error: float | None = None
    chattering_tv_steady: float | None = None
    loop_gain: float | None = None
    kappa: float | None = quantity("1/s^2", None)
    bound: float | None = None
    tracks: bool = False

    @property
    def plant(self) -> str:
        return f"m = {self.mass:.3g} kg, L = {self.length:.3g} m"


def gains_at(g, alpha: float, omega: float, c2: float | None):
    """The study's gains `g` with super-twisting's alpha and omega and bst's c2 (0 for None: smc-st)."""
    st = g.super_twisting.model_copy(update={"alpha": alpha, "omega": omega})
    return g.model_copy(update={"super_twisting": st, "bst": g.bst.model_copy(update={"c2": c2 or 0.0})})


def mismatch_task(
    study: Study, grid: Grid, plants, horizon: float, *, engine: str = "native"
) -> tuple[MismatchRun, ...]:
    """bst at every c2 of the grid on each (pole mass, half-length) factor pair of `plants`, from the study's start."""
    st = derive(study, horizon=horizon)
    model = analytic.Params.of(st.controller_model)
    cm = st.controller_model
    todo = []
    for fm, fl in plants:
        plant = Plant.model_validate(
            {**st.plant.model_dump(), "pole_mass": fm * cm.pole_mass, "pole_half_length": fl * cm.pole_half_length}
        )
        for c2 in grid.mismatch_c2s:
            todo.append(
                (
                    plant,
                    c2,
                    controllers.make(
                        "bst",
                        gains_at(st.gains, st.gains.super_twisting.alpha, st.gains.super_twisting.omega, c2),
                        model=model,
                    ),
                )
            )
    runs = [run_of(st, p, st.initial, st.perturbation, False) for p, _, _ in todo]
    out = []
    for (p, c2, _), r in zip(todo, run_batch(st, [x[2] for x in todo], runs, engine=engine)):
        g, kappa = loop_gain(st.model_copy(update={"plant": p})), gravity_mismatch(st, p)
        out.append(
            MismatchRun(
                p.pole_mass,
                p.pole_half_length,
                c2,
                r.fell,
                r.metrics.get("steady_state_error"),
                r.metrics.get("chattering_tv_steady"),
                g,
                kappa,
                backstepping.linear_term_bound(st.gains.bst.c1, g, kappa),
                criteria.tracks({**r.metrics, "fell": r.fell}, TRACKS),
            )
        )
    return tuple(out)


def gravity_mismatch(study: Study, plant: Plant, step: float = 1e-6) -> float:
    """kappa = d(f - g f_model)/d theta at the upright (1/s^2), g the loop gain: the gravity the model's
    cancellation misses on `plant` (g_grav b (m - m_model) for Eq. 2.2), by a central difference."""
    p, m = analytic.Params.of(plant), analytic.Params.of(study.controller_model)
    g = float(analytic.b(p, 0.0) / analytic.b(m, 0.0))
    d = lambda th: float(analytic.f(p, th, 0.0) - g * analytic.f(m, th, 0.0))  # noqa: E731
    return (d(step) - d(-step)) / (2 * step)
