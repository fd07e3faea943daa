"""The linear baselines `lqr` and `linear` against their design: linearisation, poles, tracking."""

import json

import numpy as np
import pytest
from helpers import PAPER

from stc_mujoco.control import controllers, laws, lqr, registry
from stc_mujoco.physics import analytic
from stc_mujoco.physics.analytic import Params
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import runs_of, simulate


@pytest.fixture(scope="module")
def study10():
    return load_study(PAPER, ["horizon=10"])


def test_the_linearisation_is_the_rigid_bodys_jacobian_at_the_upright():
    """A, B against central differences of `analytic.rigid_body` (the equations MuJoCo is checked against)."""
    for p in (analytic.TABLE1, Params(M=1.7, m=0.3, L=0.8, g=9.81), Params(J=0.05)):
        A, B = lqr.linearised(p)

        def xdot(x, u, p=p):
            th_acc, x_acc = analytic.rigid_body(p.M, p.m, p.L, p.g, p.inertia, 0.0, 0.0, x[0], x[1], x[3], u)
            return np.array([x[1], th_acc, x[3], x_acc])

        h = 1e-6
        J = np.column_stack([(xdot(h * e, 0.0) - xdot(-h * e, 0.0)) / (2 * h) for e in np.eye(4)])
        np.testing.assert_allclose(A, J, rtol=0, atol=1e-8)
        np.testing.assert_allclose(B[:, 0], (xdot(np.zeros(4), h) - xdot(np.zeros(4), -h)) / (2 * h), atol=1e-8)


def test_lqr_closes_a_stable_loop_and_is_optimal_for_its_cost():
    p, q, r, dt = analytic.TABLE1, (100.0, 1.0, 1.0, 1.0), 1.0, 1e-3
    K = lqr.gain(p, q, r, dt)
    Ad, Bd = lqr.discretised(*lqr.linearised(p), dt)
    radius = np.abs(np.linalg.eigvals(Ad - Bd @ K[None, :]))
    assert radius.max() < 1.0  # stable
    assert np.abs(np.linalg.eigvals(Ad)).max() > 1.0  # the upright is not: the check can fail
    assert (lqr.closed_loop_poles(p, K, dt).real < 0).all()

    def cost(gain, steps=20000):  # the quadratic cost from x(0) of the linear sampled loop
        x, total = np.array([0.2, 0.1, 0.0, 0.0]), 0.0
        Q = np.diag(q)
        for _ in range(steps):
            u = -gain @ x
            total += x @ Q @ x + r * u * u
            x = Ad @ x + Bd[:, 0] * u
        return total

    best = cost(K)
    for i in range(4):  # any change of the gain costs more
        for f in (0.9, 1.1):
            other = K.copy()
            other[i] *= f
            assert cost(other) > best


def test_lqr_is_designed_from_the_controller_model_and_the_loop():
    study = load_study(PAPER, ["horizon=1"])
    a = controllers.of_study("lqr", study)
    g = a.gains.lqr
    want = lqr.gain(Params.of(study.controller_model), (g.q_theta, g.q_theta_dot, g.q_x, g.q_v), g.r, 1e-3)
    np.testing.assert_array_equal(a.packed[0][laws.LQR_K : laws.LQR_K + 4], want)
    assert a.packed[0][laws.GAMMA] == pytest.approx(10.4667, rel=1e-4)  # docs/method.md 4.5
    heavier = controllers.of_study("lqr", load_study(PAPER, ["horizon=1", "controller_model.pole_mass=0.3"]))
    assert not np.array_equal(heavier.packed[0], a.packed[0])
    plant = controllers.of_study("lqr", load_study(PAPER, ["horizon=1", "plant.pole_mass=0.3"]))
    np.testing.assert_array_equal(plant.packed[0], a.packed[0])  # never the plant
    slower = controllers.of_study("lqr", load_study(PAPER, ["horizon=1", "control_dt=0.01"]))
    assert not np.array_equal(slower.packed[0], a.packed[0])  # discrete for the loop's period
    made = controllers.make("lqr", study.gains, model=Params.of(study.controller_model))
    with pytest.raises(ValueError, match="designed for a control period"):
        made.packed  # noqa: B018
    assert simulate(study, made, runs_of(study))[0].metrics == simulate(study, a, runs_of(study))[0].metrics


def test_lqr_keeps_the_cart_bounded_and_tracks_from_the_papers_initial_state():
    study = load_study(PAPER)  # 20 s: the cart's poles (-0.67 +- 0.46j) take about 10 s to settle
    gamma = lqr.cart_ratio(Params.of(study.controller_model), study.reference.frequency)
    swing = gamma * study.reference.amplitude  # 1.10 m
    runs = {n: simulate(study, controllers.of_study(n, study), runs_of(study))[0] for n in ("lqr", "smc-sat")}
    tr = runs["lqr"].trace
    assert runs["lqr"].fell is None
    assert runs["lqr"].metrics["steady_state_error"] < 1e-3
    steady = tr["t"] >= 15.0
    assert np.abs(tr["cart_x"][steady]).max() < 1.05 * swing  # the swing the reference forces, no drift
    np.testing.assert_allclose(tr["cart_x"][steady], gamma * tr["theta_ref"][steady], atol=0.01)  # about 0
    # a law that does not regulate the cart lets it run away on the same run
    assert np.abs(runs["smc-sat"].trace["cart_x"][steady]).max() > 10 * swing


def _fitted_poles(trace, dt, t_end=1.0):
    """Roots of s^2 + a1 s + a0 fitted to the run's error: e'' = -a1 e' - a0 e (forward differences)."""
    n = int(round(t_end / dt))
    e = trace["theta"][: n + 1] - trace["theta_ref"][: n + 1]
    e_dot = trace["theta_dot"][: n + 1] - trace["theta_dot_ref"][: n + 1]
    e_ddot = np.diff(e_dot) / dt
    (a1, a0), *_ = np.linalg.lstsq(np.column_stack([e_dot[:-1], e[:-1]]), -e_ddot, rcond=None)
    return np.sort(np.roots([1.0, a1, a0]).real)


def _matches(poles, designed, rel=0.01):
    return bool(np.all(np.abs(poles - np.sort(designed)) <= rel * np.abs(np.sort(designed))))


def test_the_linear_laws_error_has_its_designed_poles(study10):
    g = study10.gains.smc
    designed = np.array([-g.lam, -g.k / g.phi])  # -5, -180
    r = simulate(study10, controllers.of_study("linear", study10), runs_of(study10))[0]
    poles = _fitted_poles(r.trace, study10.control_dt)
    assert _matches(poles, designed), poles
    # a placement the law does not have fails the same check: phi = 0.2 moves the fast pole to -90
    moved = load_study(PAPER, ["horizon=10", "gains.smc.phi=0.2"])
    r2 = simulate(moved, controllers.of_study("linear", moved), runs_of(moved))[0]
    poles2 = _fitted_poles(r2.trace, moved.control_dt)
    assert not _matches(poles2, designed)
    assert _matches(poles2, np.array([-5.0, -90.0])), poles2


def test_linear_is_smc_sat_inside_the_boundary_layer_and_not_outside():
    study = load_study(PAPER)
    lin, sat = (controllers.of_study(n, study) for n in ("linear", "smc-sat"))
    rng = np.random.default_rng(7)
    x1, x2 = rng.uniform(-1.0, 1.0, 2000), rng.uniform(-3.0, 3.0, 2000)
    xd, xd_dot, xd_ddot = laws.reference(study.reference.amplitude, 1.0, rng.uniform(0, 20, 2000))
    zero = np.zeros(2000)
    s = sat.surface(x1, x2, zero, zero, xd, xd_dot)
    np.testing.assert_array_equal(s, lin.surface(x1, x2, zero, zero, xd, xd_dot))
    u_lin, u_sat = (c(x1, x2, zero, zero, xd, xd_dot, xd_ddot, zero, 1e-3).u for c in (lin, sat))
    inside = np.abs(s) < study.gains.smc.phi
    assert inside.sum() > 20 and (~inside).sum() > 20
    np.testing.assert_array_equal(u_lin[inside], u_sat[inside])
    assert (u_lin[~inside] != u_sat[~inside]).all()


def test_the_baselines_are_opt_in_and_listed(run_cli, tmp_path):
    assert set(registry.GROUPS["baselines"]) == {"lqr", "linear"}
    assert not set(registry.GROUPS["all"]) & {"lqr", "linear"}
    assert registry.expand(["all", "baselines"]) == registry.builtin()
    listed = {line.split()[0]: line for line in run_cli("list").stdout.splitlines()}
    assert "LQR" in listed["lqr"] and "linear" in listed["linear"]
    r = run_cli("run", PAPER, "--controller", "lqr", "bst", "--set", "horizon=0.2", "--no-record", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    lqr_doc, bst_doc = (json.loads((tmp_path / n / "metrics.json").read_text()) for n in ("lqr", "bst"))
    assert lqr_doc["gains"]["lqr"] == {"q_theta": 100.0, "q_theta_dot": 1.0, "q_x": 1.0, "q_v": 1.0, "r": 1.0}
    assert "lqr" not in bst_doc["gains"] and "lqr" not in bst_doc["config"]["gains"]  # at its defaults
    r = run_cli(
        "run", PAPER, "--controller", "bst", "--set", "horizon=0.2", "--set", "gains.lqr.r=2", "--no-record",
        "--out", tmp_path / "set",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "set" / "bst" / "metrics.json").read_text())["config"]["gains"]["lqr"]["r"] == 2.0
