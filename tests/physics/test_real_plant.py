"""The plant a real bench is: actuator lag, a finite rail, an encoder (through MuJoCo itself)."""

import math

import mujoco
import numpy as np
import pytest
from helpers import PAPER, main_cli

from stc_mujoco.config import ConfigError, ControllerModel, Perturbation, Plant, Study
from stc_mujoco.control import controllers
from stc_mujoco.physics import analytic
from stc_mujoco.physics.analytic import Params
from stc_mujoco.physics.model import Indices, build_model
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import Run, runs_of, simulate
from stc_mujoco.sim.loop import simulate_loop
from stc_mujoco.sim.perturbations import Sensor


def _step_response(integrator: str, tau=0.01, h=1e-3, n=100):
    model = build_model(Plant(actuator_tau=tau), physics_dt=h, integrator=integrator)
    data = mujoco.MjData(model)
    ix = Indices.of(model)
    data.ctrl[ix.force] = 1.0
    err = 0.0
    for _ in range(n):
        mujoco.mj_step(model, data)
        err = max(err, abs(data.act[ix.act] - (1 - math.exp(-data.time / tau))))
    return err


def test_the_actuator_lag_is_a_first_order_filter_within_the_integrators_accuracy():
    """A unit step at tau = 10 ms, h = 1 ms: RK4 integrates MuJoCo's `filter` to O(h^4), about 3e-7
    (its `filterexact` would be off by 0.019: the exact update applied at every RK4 stage); under
    Euler and implicitfast `filterexact` is the exact update, to rounding."""
    assert _step_response("RK4") < 1e-6
    assert _step_response("Euler") < 1e-12
    assert _step_response("implicitfast") < 1e-12


def test_a_lag_faster_than_rk4_resolves_is_refused_and_would_be_a_false_fall():
    """Below h/tau = 2.79 RK4's explicit filter diverges: the run would "fall" for the integrator's
    sake. Such a lag is refused everywhere (a study, a sweep point, `build_model`); the exact filter of
    Euler takes it; at tau = h, RK4 is within 2 % of the exact step."""
    h = 1e-3
    assert abs((1 - 1 + 1 / 2 - 1 / 6 + 1 / 24) - math.exp(-1)) / math.exp(-1) < 0.02  # RK4's R(-1) vs e^-1
    with pytest.raises(ConfigError, match="at least physics_dt"):
        load_study(PAPER, [f"plant.actuator_tau={h / 3}"])
    with pytest.raises(ConfigError, match="plant.actuator_tau: must be 0 or at least physics_dt"):
        build_model(Plant(actuator_tau=h / 3), physics_dt=h, integrator="RK4")
    euler = load_study(PAPER, [f"plant.actuator_tau={h / 3}", "integrator=Euler", "horizon=1"])
    assert _step_response("Euler", tau=h / 3) < 1e-12
    assert simulate(euler, controllers.of_study("bst", euler), runs_of(euler, 1))[0].fell is None
    # what the refusal prevents: RK4 on MuJoCo's filter at h/tau = 3 grows without bound
    model = build_model(Plant(actuator_tau=h), physics_dt=h, integrator="RK4")
    model.actuator_dynprm[0, 0] = h / 3
    data = mujoco.MjData(model)
    data.ctrl[0] = 1.0
    for _ in range(50):
        mujoco.mj_step(model, data)
    assert not abs(data.act[0]) < 1e3


def test_a_sweep_point_with_a_lag_rk4_cannot_resolve_is_refused_in_one_line(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {PAPER}\ncontrollers: [bst]\naxes:\n  actuator_tau: [0.0, 0.0001]\n")
    r = main_cli("sweep", sweep, "--out", tmp_path / "out")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: {sweep}: point {{'actuator_tau': 0.0001}}: plant.actuator_tau: must be 0 or")
    assert not (tmp_path / "out").exists()


def test_applied_force_lags_the_command_on_both_plants_and_they_agree():
    study = Study(horizon=1.0, plant=Plant(actuator_tau=0.01))
    ctrl = controllers.of_study("smc-st", study)
    mj = simulate(study, ctrl, runs_of(study))[0].trace
    an = simulate(study, ctrl, runs_of(study), plant="analytic")[0].trace
    lo = simulate_loop(study, ctrl, runs_of(study)[0]).trace
    u, ua = mj["u"], mj["u_applied"]
    assert ua[0] == 0.0 and abs(u[0]) > 1.0  # the actuator starts at rest
    k = 10  # one time constant: the applied force has made about 1 - 1/e of the way
    assert 0.3 < ua[k] / u[0] < 0.8
    np.testing.assert_allclose(mj["u_applied"], lo["u_applied"], rtol=0, atol=1e-12)  # engine == plain loop
    # the analytical plant integrates the same lag as one more RK4 state: the two closed loops agree to the
    # integrators' rounding, amplified by the closed loop over 1000 periods
    np.testing.assert_allclose(mj["theta"], an["theta"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(mj["u_applied"], an["u_applied"], rtol=0, atol=1e-6)


def test_a_mixed_batch_of_lagged_and_direct_actuators_gives_each_its_own_result():
    study = Study(horizon=0.5)
    ctrl = controllers.of_study("bst", study)
    runs = [Run(), Run(plant=Plant(actuator_tau=0.005)), Run()]
    batch = simulate(study, ctrl, runs)
    for run, b in zip(runs, batch):
        alone = simulate(study, ctrl, [run])[0]
        np.testing.assert_array_equal(b.trace["theta"], alone.trace["theta"])


def _push(rail, steps=2000, force=2.0):
    """Cart x (m) under a constant force on the cart, every 1 ms, in MuJoCo (the pole swings freely)."""
    model = build_model(Plant(rail=rail))
    data = mujoco.MjData(model)
    ix = Indices.of(model)
    data.ctrl[ix.force] = force
    xs = np.empty(steps)
    for k in range(steps):
        mujoco.mj_step(model, data)
        xs[k] = data.qpos[ix.slider_qpos]
    return xs


def test_a_constant_push_hits_the_rail_when_the_free_cart_would_and_stays_at_the_stop():
    free, railed = _push(None), _push(0.3)
    k_free, k_rail = np.argmax(free >= 0.3), np.argmax(railed >= 0.3)
    assert free[k_free] >= 0.3 and abs(int(k_free) - int(k_rail)) <= 1  # the same time, to a step
    # MuJoCo's end stop is a soft constraint (default solref: 0.02 s time constant): the cart, arriving at
    # about 0.8 m/s, goes 8 mm past the limit on impact, then settles within 0.1 mm of it, pushed with 2 N
    assert railed.max() <= 0.3 + 0.01
    assert np.all(np.abs(railed[k_rail + 300 :] - 0.3) < 1e-3)


def test_the_engine_records_when_the_cart_reaches_the_end_stop():
    study = Study(horizon=2.0, plant=Plant(rail=0.2))
    r = simulate(study, controllers.of_study("bst", study), runs_of(study))[0]
    hit = r.metrics["rail_hit"]
    assert hit is not None and 0 < hit < 2
    x = r.trace["cart_x"]
    assert np.abs(x[r.trace["t"] < hit - 1e-9]).max() < 0.2 <= abs(x[np.argmax(r.trace["t"] >= hit - 1e-9)])


def test_the_encoder_reads_multiples_of_its_quantum_and_differences_them():
    runs = [
        Run(perturbation=Perturbation(encoder_counts=1000)),
        Run(perturbation=Perturbation(encoder_counts=1000, rate_from="exact")),
    ]
    sensor = Sensor(runs, control_dt=0.01)
    q = 2 * math.pi / 1000
    a1, r1 = sensor.measure(slice(0, 2), np.array([0.2, 0.2]), np.array([0.1, 0.1]))
    a2, r2 = sensor.measure(slice(0, 2), np.array([0.2134, 0.2134]), np.array([0.1, 0.1]))
    for a in (a1, a2):
        np.testing.assert_allclose(a / q, np.round(a / q), atol=1e-9)  # whole counts
    assert r1.tolist() == [0.0, 0.1]  # no angle before the first: the differenced rate starts at 0
    assert r2[0] == pytest.approx((a2[0] - a1[0]) / 0.01) and r2[1] == 0.1
    assert abs(a2[0] - 0.2134) <= q / 2


def test_an_encoder_run_in_the_engine_equals_the_plain_loop():
    study = Study(horizon=0.5)
    ctrl = controllers.of_study("smc-sat", study)
    run = Run(perturbation=Perturbation(encoder_counts=4096), plant=Plant(rail=0.05))
    b, lo = simulate(study, ctrl, [run, Run()])[0], simulate_loop(study, ctrl, run)
    for c in b.trace.columns:
        np.testing.assert_allclose(b.trace[c], lo.trace[c], rtol=0, atol=1e-12, err_msg=c)
    assert b.metrics["rail_hit"] == lo.metrics["rail_hit"] is not None


def test_with_c2_zero_backstepping_super_twisting_is_super_twisting_smc():
    """bst with c2 = 0 and smc-st with lambda = c1 are one law (docs/method.md section 6)."""
    study = load_study(PAPER, ["horizon=4", "gains.bst.c2=0", "gains.bst.c1=5", "gains.smc.lam=5"])
    bst, st = (simulate(study, controllers.of_study(n, study), runs_of(study))[0] for n in ("bst", "smc-st"))
    np.testing.assert_allclose(bst.trace["theta"], st.trace["theta"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(bst.trace["s"], -st.trace["s"], rtol=0, atol=1e-12)  # e1 = -e: opposite sign
    for k, v in st.metrics.items():
        if isinstance(v, float):
            assert bst.metrics[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k


def test_a_plant_change_with_a_fixed_controller_model_is_a_mismatch():
    study = load_study(PAPER, ["plant.pole_mass=0.3"])
    assert study.controller_model == ControllerModel()  # the controller still assumes Table 1
    ctrl = controllers.of_study("bst", study)
    assert ctrl.model == analytic.TABLE1 and Params.of(study.plant) != ctrl.model
    x1, x2 = 0.3, -0.5
    plant = Params.of(study.plant)
    assert analytic.f(plant, x1, x2) != pytest.approx(analytic.f(ctrl.model, x1, x2))  # f and b differ
    assert analytic.b(plant, x1) != pytest.approx(analytic.b(ctrl.model, x1))
    matched = load_study(PAPER, ["plant.pole_mass=0.3", "controller_model.pole_mass=0.3"])
    assert controllers.of_study("bst", matched).model == plant


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("plant.actuator_tau", "-0.01", "plant.actuator_tau: must be >= 0 (got -0.01)"),
        ("plant.rail", "0", "plant.rail: must be > 0 (got 0)"),
        ("perturbation.encoder_counts", "1", "perturbation.encoder_counts: must be >= 2 (got 1)"),
        ("perturbation.rate_from", "guess", "perturbation.rate_from: expected one of 'encoder' or 'exact'"),
    ],
)
def test_new_fields_are_refused_in_one_line(field, value, message):
    r = main_cli("check", PAPER, "--set", f"{field}={value}")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert r.stderr.startswith(f"error: --set: {message}"), r.stderr  # the value came from the command line


def test_run_with_a_lag_writes_both_forces_and_the_steady_chattering(tmp_path):
    r = main_cli(
        "run",
        PAPER,
        "--controller",
        "smc-st",
        "--set",
        "plant.actuator_tau=0.01",
        "--set",
        "horizon=2",
        "--out",
        tmp_path,
        "--no-record",
    )
    assert r.returncode == 0, r.stderr
    import json

    m = json.loads((tmp_path / "smc-st" / "metrics.json").read_text())
    for key in ("chattering_tv_steady", "u_hf_rms_steady", "s_amp_steady", "s_dot_amp_steady", "osc_freq_steady"):
        assert m[key] is not None and m[key] > 0, key
    rows = np.loadtxt(tmp_path / "smc-st" / "trace.csv", delimiter=",", skiprows=1)
    head = (tmp_path / "smc-st" / "trace.csv").read_text().splitlines()[0].split(",")
    u, ua = rows[:, head.index("u")], rows[:, head.index("u_applied")]
    assert ua[0] == 0.0 and not np.allclose(u, ua)
