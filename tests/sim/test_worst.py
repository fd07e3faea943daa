"""The `worst` disturbance (rho' = C sign(s'), `sim.perturbations`): both engines and the plain loop, its rule,
and what it refuses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import PAPER, main_cli

from stc_mujoco.config import ConfigError, Disturbance, Initial, ParameterError, Perturbation, Study
from stc_mujoco.control import controllers, laws
from stc_mujoco.control.registry import worst_error
from stc_mujoco.sim import perturbations
from stc_mujoco.sim.engine import Run, simulate
from stc_mujoco.sim.loop import simulate_loop

STUDY = Study(horizon=0.6, control_dt=0.002, physics_dt=0.001)
OFF = Initial(theta=0.2, theta_dot=0.1)  # the paper's x(0): off the sliding set


def worst(c: float, **kw) -> Run:
    return Run(initial=OFF, perturbation=Perturbation(disturbance=Disturbance(kind="worst", lipschitz=c)), **kw)


MIXED = [
    worst(6.0),
    Run(initial=OFF),
    worst(2.0),
    Run(perturbation=Perturbation(disturbance=Disturbance(kind="sine", amplitude=1.0, frequency=2.0))),
    worst(12.0),
]


@pytest.mark.parametrize("name", ["smc-st", "bst", "smc-sat"])
def test_native_equals_numpy_and_the_plain_loop(name):
    """The compiled `worst_step` against numpy's (the oracle): the same bits, in a batch mixed with other kinds."""
    ctrl = controllers.of_study(name, STUDY)
    a = simulate(STUDY, ctrl, MIXED, threads=2, chunk=100, engine="numpy")
    b = simulate(STUDY, ctrl, MIXED, threads=2, chunk=100, engine="native")
    if name == "smc-st":  # and on the analytic plant
        an = simulate(STUDY, ctrl, MIXED[:2], plant="analytic", chunk=100, engine="numpy")
        bn = simulate(STUDY, ctrl, MIXED[:2], plant="analytic", chunk=100, engine="native")
        np.testing.assert_array_equal(an[0].trace["s"], bn[0].trace["s"])
        assert not np.array_equal(an[0].trace["s"], an[1].trace["s"])
    for ra, rb in zip(a, b):
        assert (ra.fell, ra.fell_reason) == (rb.fell, rb.fell_reason)
        for c in ra.trace.columns:
            np.testing.assert_array_equal(ra.trace[c], rb.trace[c], err_msg=c)
        assert ra.metrics == rb.metrics
    looped = simulate_loop(STUDY, ctrl, MIXED[0])
    np.testing.assert_allclose(looped.trace["s"], a[0].trace["s"], rtol=0, atol=1e-12)
    assert not np.array_equal(a[0].trace["s"], a[1].trace["s"])  # it acts
    late = [np.abs(r.trace["s"][len(r.trace["s"]) // 2 :]).max() for r in (a[2], a[4])]
    assert late[1] > late[0]  # and more with a larger C


def test_the_step_moves_rho_by_c_h_along_the_slope_of_s():
    ctrl = controllers.of_study("smc-st", STUDY)
    g, c = ctrl.packed
    code, C, h = ctrl.code, 6.0, 1e-3
    args = (0.2, 0.1, 0.0, 0.0, 0.0, 0.1)
    s0 = laws.surface(code, *args, g)
    f, s, rho = perturbations.worst_step(code, *args, math.nan, 0.5, C, h, g, c)
    assert s == s0 and rho == 0.5  # no slope at the first sample: rho stays
    f, s, rho = perturbations.worst_step(code, *args, s0 - 1e-6, 0.5, C, h, g, c)  # s grows
    assert rho == pytest.approx(0.5 + C * h)
    b = math.cos(0.2) / (c[laws.MA] - c[laws.MML] * math.cos(0.2) ** 2)
    assert f == pytest.approx(rho / b)  # the force that adds rho to s'' of the model
    _, _, rho = perturbations.worst_step(code, *args, s0 + 1e-6, 0.5, C, h, g, c)  # s falls
    assert rho == pytest.approx(0.5 - C * h)
    bst = controllers.of_study("bst", STUDY)
    fb, _, rb = perturbations.worst_step(bst.code, *args, -math.inf, 0.5, C, h, *bst.packed)
    assert fb == pytest.approx(-rb / b)  # e1 = x_d - x1: s' gains rho through -theta''


def test_worst_is_refused_where_there_is_no_sliding_variable(tmp_path):
    assert worst_error(["smc-st", "bst", "smc-sat"], "worst") is None
    assert "fl has none" in worst_error(["smc-st", "all"], "worst")  # a group is read through
    assert worst_error(["fl"], "sine") is None  # only the worst kind reads a surface
    with pytest.raises(ParameterError, match="sliding variable"):
        simulate(STUDY, controllers.of_study("fl", STUDY), [worst(1.0)], engine="numpy")
    p = main_cli(
        "run",
        PAPER,
        "--controller",
        "lqr",
        "--set",
        "perturbation.disturbance.kind=worst",
        "--set",
        "horizon=0.1",
        "--out",
        tmp_path / "o",
    )
    assert p.returncode == 2 and p.stderr.startswith("error: ") and "Traceback" not in p.stderr
    assert "sliding variable" in p.stderr and not (tmp_path / "o").exists()
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        f"name: s\nbase: {PAPER}\ncontrollers: [fl]\nset: {{horizon: 0.1}}\n"
        "axes:\n  perturbation.disturbance.kind: [none, worst]\n"
    )
    from stc_mujoco.sweeps import plan

    with pytest.raises(ConfigError, match="sliding variable"):
        plan.load(sweep)
