"""The compiled closed loop (`sim.native`) against the numpy engine, its oracle."""

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from helpers import ROOT, main_cli

from stc_mujoco.config import Disturbance, Gains, Initial, Noise, OuterGains, Perturbation, Plant, Study
from stc_mujoco.control import controllers
from stc_mujoco.physics.model import build_model
from stc_mujoco.resolve import load_study
from stc_mujoco.sim import native
from stc_mujoco.sim.engine import Run, runs_of, simulate

STUDY = Study(horizon=0.6, control_dt=0.002, physics_dt=0.001)  # two physics steps per control period
CHUNK = 100  # several chunks per run: the memory carried between them is tested

MIXED = [
    Run(),
    Run(plant=Plant(pole_mass=0.3, pole_half_length=0.8, cart_mass=1.7)),
    Run(plant=Plant(hinge_damping=0.02, slider_damping=0.5, hinge_friction=0.01, slider_friction=0.3)),
    Run(plant=Plant(gain=0.7, force_limit=3.0), perturbation=Perturbation(delay=3)),
    Run(
        perturbation=Perturbation(disturbance=Disturbance(kind="impulse", amplitude=2e10, t0=0.3, duration=2e-3))
    ),  # the runs after it share its MjData
    Run(
        perturbation=Perturbation(
            noise=Noise(theta=1e-3, theta_dot=1e-2), disturbance=Disturbance(kind="white", amplitude=2.0)
        ),
        seed=11,
    ),
    Run(perturbation=Perturbation(encoder_counts=2048, noise=Noise(theta=1e-3)), seed=3),
    Run(initial=Initial(theta=1.3, theta_dot=4.0), plant=Plant(force_limit=0.2)),
]
REASONS = [None] * 4 + ["unstable", None, None, "angle"]
# The analytic plant has neither dry friction nor an end stop; it has the lag as one more state.
ANALYTIC = MIXED[:2] + [Run(plant=Plant(hinge_damping=0.02, slider_damping=0.5))] + MIXED[3:]
ANALYTIC += [Run(plant=Plant(actuator_tau=0.01), initial=Initial(theta=0.2))]
EXAMPLES = ROOT / "examples"


def _check_same(numpy_result, native_result, exact: bool):
    a, b = numpy_result, native_result
    assert (a.fell, a.fell_reason) == (b.fell, b.fell_reason)
    assert a.trace.columns == b.trace.columns and len(a.trace) == len(b.trace)
    for c in a.trace.columns:
        if exact:
            np.testing.assert_array_equal(a.trace[c], b.trace[c], err_msg=c)
        else:  # within 1e-12 of the signal's scale
            scale = np.abs(a.trace[c]).max()
            np.testing.assert_allclose(a.trace[c], b.trace[c], rtol=0, atol=1e-12 * scale, err_msg=c)
    if exact:
        assert a.metrics == b.metrics
    for k, v in a.metrics.items():
        assert v == (b.metrics[k] if v is None or isinstance(v, str) else pytest.approx(b.metrics[k], rel=1e-9)), k


@pytest.mark.parametrize("name", list(controllers.REGISTRY))
def test_native_equals_numpy_for_every_controller(name):
    """Bit-identical for every law, the tanh ones included (`laws.tanh` is the C library's in both engines;
    with numpy's own vectorised tanh an encoder turned its few ulp into a whole quantisation level)."""
    ctrl = controllers.of_study(name, STUDY)
    assert native.unsupported(ctrl, MIXED, "mujoco") is None
    oracle = simulate(STUDY, ctrl, MIXED, threads=2, chunk=CHUNK, engine="numpy")
    compiled = simulate(STUDY, ctrl, MIXED, threads=2, chunk=CHUNK, engine="native")
    assert [r.fell_reason for r in compiled] == REASONS
    for a, b in zip(oracle, compiled):
        _check_same(a, b, exact=True)


@pytest.mark.parametrize("name", ["bst", "smc-tanh", "fl", "lqr"])
def test_the_analytic_plant_native_equals_numpy(name):
    """RK4 of Eq. 2.2 compiled (`analytic.rk4_period`, the function numpy runs) in a mixed batch with a
    lagged run, and as a batch of one (which numpy integrates on floats): the same bits."""
    ctrl = controllers.of_study(name, STUDY)
    oracle = simulate(STUDY, ctrl, ANALYTIC, plant="analytic", threads=2, chunk=CHUNK, engine="numpy")
    compiled = simulate(STUDY, ctrl, ANALYTIC, plant="analytic", threads=2, chunk=CHUNK, engine="native")
    assert {r.engine for r in compiled} == {"native"}
    assert [r.fell_reason for r in compiled] == REASONS + [None]
    for a, b in zip(oracle, compiled):
        _check_same(a, b, exact=True)
    assert not np.array_equal(oracle[-1].trace["u"], oracle[-1].trace["u_applied"])  # the lag is there
    for run in (ANALYTIC[1], ANALYTIC[-1]):
        one = [simulate(STUDY, ctrl, [run], plant="analytic", chunk=CHUNK, engine=e)[0] for e in ("numpy", "native")]
        _check_same(*one, exact=True)


# The outer cart-position loop (gains.outer) on a rail, with the reference's swing (gamma x_d) and a lag.
OUTER = Study(horizon=0.6, control_dt=0.002, physics_dt=0.001, gains=Gains(outer=OuterGains(kp=0.1, kd=0.15)))
ON_RAIL = [
    Run(plant=Plant(rail=0.4, force_limit=10.0, slider_friction=0.3)),
    Run(plant=Plant(rail=0.4), initial=Initial(theta=0.2, cart_x=0.3, cart_v=0.5)),
    Run(perturbation=Perturbation(encoder_counts=4096, delay=2), initial=Initial(cart_x=-0.2)),
]


@pytest.mark.parametrize("name", ["bst", "smc-sat", "fl", "linear", "lqr"])
def test_native_equals_numpy_with_the_outer_loop(name):
    """The outer loop reads the cart in `laws.force` (compiled with `laws.outer_reference`): the same bits on
    both engines, and it changes every pole-only law's force (not lqr's, which regulates the cart itself)."""
    ctrl = controllers.of_study(name, OUTER)
    oracle = simulate(OUTER, ctrl, ON_RAIL, threads=2, chunk=CHUNK, engine="numpy")
    compiled = simulate(OUTER, ctrl, ON_RAIL, threads=2, chunk=CHUNK, engine="native")
    for a, b in zip(oracle, compiled):
        _check_same(a, b, exact=True)
    plain = simulate(OUTER, controllers.of_study(name, STUDY), ON_RAIL[:1])
    same = np.array_equal(plain[0].trace["u"], compiled[0].trace["u"])
    assert same == (name == "lqr")


def test_a_bank_with_a_lagged_actuator_and_one_thread():
    """A batch of mixed controllers (each run its own law and gains), one with an actuator lag."""
    runs = MIXED[:3] + [Run(plant=Plant(actuator_tau=0.01), initial=Initial(theta=0.2))]
    bank = controllers.Bank(tuple(controllers.of_study(n, STUDY) for n in ("bst", "smc-sat", "fl", "smc-st")))
    oracle = simulate(STUDY, bank, runs, chunk=CHUNK, engine="numpy")
    for a, b in zip(oracle, simulate(STUDY, bank, runs, threads=1, chunk=CHUNK, engine="native")):
        _check_same(a, b, exact=True)
    assert not np.array_equal(oracle[3].trace["u"], oracle[3].trace["u_applied"])  # the lag is there


def test_the_clock_aliases_mjdata_time():
    """The probed offset of mjData.time: the array reads what MuJoCo writes."""
    model = build_model()
    data = mujoco.MjData(model)
    t = native.clock(data)
    data.time = 0.25
    assert t[0] == 0.25
    mujoco.mj_step(model, data)
    assert t[0] == data.time == pytest.approx(0.251)


def test_a_user_law_runs_compiled_with_the_numbers_of_numpy(monkeypatch):
    """The oracle test of a user's law: the native engine compiles it (sim.user_laws) and gives numpy's
    trace bit for bit, for a law without and one with a surface of its own."""
    monkeypatch.syspath_prepend(str(EXAMPLES))
    study = load_study(EXAMPLES / "own_controllers.yaml", ["horizon=0.5"])
    for name in ("mylab.laws:pd_ff", "mylab.laws:terminal_smc"):
        own = controllers.of_study(name, study)
        assert native.unsupported(own, runs_of(study), "mujoco") is None, name
        a, b = (simulate(study, own, runs_of(study), engine=e)[0] for e in ("numpy", "native"))
        assert b.engine == "native" and a.engine == "numpy"
        for column in ("u", "theta", "theta_dot", "cart_x"):
            np.testing.assert_array_equal(a.trace[column], b.trace[column], err_msg=f"{name} {column}")
        assert a.metrics == b.metrics
    assert native.unsupported(controllers.of_study("bst", study), runs_of(study), "analytic") is None
    with pytest.raises(ValueError, match="engine must be one of numpy, native"):
        simulate(study, own, runs_of(study), engine="c")


def test_the_compiled_code_is_cached_on_disk():
    """A fresh process loads the compiled loop from numba's cache: no compilation."""
    code = (
        "from stc_mujoco.config import Study; from stc_mujoco.control import controllers;"
        "from stc_mujoco.sim import native; from stc_mujoco.sim.engine import runs_of, simulate;"
        "s = Study(horizon=0.01); simulate(s, controllers.of_study('bst', s), runs_of(s), engine='native');"
        "print(sum(native._chunk.stats.cache_hits.values()), sum(native._chunk.stats.cache_misses.values()))"
    )
    simulate(STUDY, controllers.of_study("bst", STUDY), [Run()], engine="native")  # compiled here at the latest
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.split() == ["1", "0"], out.stderr


def test_the_default_engine_is_native_and_the_environment_plays_no_part(monkeypatch):
    calls = []
    monkeypatch.setattr(native, "simulate", lambda *a, **kw: calls.append(1) or [])
    monkeypatch.setenv("STC_MUJOCO_ENGINE", "numpy")  # what the command line once wrote: read by nothing now
    simulate(STUDY, controllers.of_study("bst", STUDY), [Run()])
    assert calls == [1]
    simulate(STUDY, controllers.of_study("bst", STUDY), [Run()], engine="numpy")
    assert calls == [1]


def test_each_result_names_the_engine_that_ran_it_and_metrics_json_records_it(tmp_path):
    from helpers import PAPER

    study = load_study(PAPER, ["horizon=0.2"])
    ctrl = controllers.of_study("bst", study)
    assert [r.engine for r in simulate(study, ctrl, runs_of(study), engine="native")] == ["native"]
    assert [r.engine for r in simulate(study, ctrl, runs_of(study), engine="numpy")] == ["numpy"]
    assert simulate(study, ctrl, runs_of(study), plant="analytic", engine="native")[0].engine == "native"
    for engine in ("native", "numpy"):
        r = main_cli(
            "run",
            PAPER,
            "--controller",
            "bst",
            "--set",
            "horizon=0.2",
            "--no-record",
            "--out",
            tmp_path / engine,
            "--engine",
            engine,
        )
        assert r.returncode == 0, r.stderr
        assert json.loads((tmp_path / engine / "bst" / "metrics.json").read_text())["engine"] == engine


def test_native_does_not_import_the_numpy_engine():
    """The compiled loop uses the public recorder and the plant objects, not the engine: no import cycle."""
    code = "import sys, stc_mujoco.sim.native; print('stc_mujoco.sim.engine' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.split() == ["False"], out.stderr
