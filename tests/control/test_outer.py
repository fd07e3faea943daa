"""The outer cart-position loop (`gains.outer`, `laws.outer_reference`): what it does to a pole-only law on a rail."""

import json

import numpy as np
import pytest
from helpers import PAPER

from stc_mujoco.config import ConfigError
from stc_mujoco.control import controllers, laws
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import runs_of, simulate

# A bench-sized rail: end stops at +-0.4 m, a 10 N actuator, the pole held upright from the paper's x(0).
BENCH = {"horizon": 4.0, "plant.rail": 0.4, "plant.force_limit": 10.0, "reference.amplitude": 0.0}
SLOW_PD = {"gains.outer.kp": 0.1, "gains.outer.kd": 0.15}  # x'' + g kd x' + g kp x = 0: about 1 rad/s


def _run(name: str, **extra):
    st = load_study(PAPER, [f"{k}={v}" for k, v in {**BENCH, **extra}.items()])
    return simulate(st, controllers.of_study(name, st), runs_of(st))[0]


@pytest.mark.parametrize("name", ["smc-sat", "bst-sign"])
def test_a_pole_only_law_leaves_the_rail_without_the_outer_loop_and_stays_with_it(name):
    without = _run(name)
    assert without.metrics["rail_hit"] is not None and without.fell is not None  # the stop, then the fall
    held = _run(name, **SLOW_PD)
    assert held.fell is None and held.metrics["rail_hit"] is None
    assert held.metrics["cart_travel"] < 0.4 and held.metrics["steady_state_error"] < 0.01


def test_lqr_ignores_the_outer_loop():
    a, b = _run("lqr"), _run("lqr", **SLOW_PD)
    assert a.metrics == b.metrics


def test_the_outer_reference_leans_the_pole_to_pull_the_cart_back():
    """A pole leaning at theta > 0 drives the cart towards -x (x'' = -g theta): a cart at x > 0, or moving
    towards +x, raises the pole's reference; with 0 gains it is the reference itself."""
    st = load_study(PAPER, [f"{k}={v}" for k, v in SLOW_PD.items()])
    g = controllers.of_study("bst", st).packed[0]
    xd, xd_dot = 0.05, 0.1
    ref0 = laws.outer_reference(0.0, 0.0, xd, xd_dot, g)
    gamma = g[laws.GAMMA]
    assert laws.outer_reference(gamma * xd, gamma * xd_dot, xd, xd_dot, g) == pytest.approx((xd, xd_dot))
    right = laws.outer_reference(gamma * xd + 0.1, gamma * xd_dot, xd, xd_dot, g)
    moving = laws.outer_reference(gamma * xd, gamma * xd_dot + 0.1, xd, xd_dot, g)
    assert right[0] > xd and moving[0] > xd and moving[1] > xd_dot
    assert ref0 != pytest.approx((xd, xd_dot))  # the cart at 0 is off its swing gamma x_d
    off = controllers.of_study("bst", load_study(PAPER)).packed[0]
    assert np.all(off[[laws.OUTER_KP, laws.OUTER_KD]] == 0)


def test_the_study_refuses_a_negative_gain_and_records_the_block_only_when_set():
    with pytest.raises(ConfigError, match=r"gains\.outer\.kp: must be >= 0 \(got -0\.1\)"):
        load_study(PAPER, ["gains.outer.kp=-0.1"])
    assert "outer" not in json.loads(load_study(PAPER).model_dump_json())["gains"]
    doc = json.loads(load_study(PAPER, ["gains.outer.kd=0.2"]).model_dump_json())["gains"]
    assert doc["outer"] == {"kp": 0.0, "kd": 0.2}
