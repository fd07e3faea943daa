"""Every controller on MuJoCo and on the analytical plant, against its own theory."""

import json
import math

import numpy as np
import pytest
from helpers import PAPER

from stc_mujoco.config import Study
from stc_mujoco.control import controllers, laws
from stc_mujoco.physics import analytic
from stc_mujoco.resolve import load_study
from stc_mujoco.sim.engine import runs_of, simulate

NAMES = list(controllers.REGISTRY)
# The sign laws chatter at the 1 ms sample rate with k = 18: |e| swings about 1.2e-3 rad for
# smc-sign, so it cannot meet a 1e-3 rad steady-state bound (bst-sign's c2 s term damps it).
CANNOT_TRACK = {"smc-sign"}
# lqr's cart poles (-0.67 +- 0.46j at the default weights) are still settling in the steady window of a
# 10 s run; test_baselines checks that it tracks over the paper's 20 s.
SETTLES_LATER = {"lqr"}


@pytest.fixture(scope="module")
def study10():
    return load_study(PAPER, ["horizon=10"])


@pytest.fixture(scope="module")
def runs10(study10):
    out = {}
    for name in NAMES:
        ctrl = controllers.of_study(name, study10)
        out[name] = simulate(study10, ctrl, runs_of(study10))[0]
    return out


@pytest.mark.parametrize("name", NAMES)
def test_controller_tracks_the_reference(name, runs10):
    r = runs10[name]
    assert r.fell is None
    if name in CANNOT_TRACK | SETTLES_LATER:
        assert r.metrics["steady_state_error"] > 1e-3  # the documented exception is real
    else:
        assert r.metrics["steady_state_error"] < 1e-3


def test_laws_give_the_requested_theta_acceleration():
    """u from each law, fed to Eq. 2.2, gives the theta'' the law asks for (checked via s' for smc)."""
    rng = np.random.default_rng(3)
    x1, x2 = rng.uniform(-1.2, 1.2, 500), rng.uniform(-3, 3, 500)
    xd, xdd, xddd = laws.reference(math.pi / 30, 1.0, rng.uniform(0, 20, 500))
    p = analytic.TABLE1
    for name in ("fl", "smc-sat", "bst-corrected", "linear"):
        c = controllers.of_study(name, Study())
        u = c(x1, x2, np.zeros(500), np.zeros(500), xd, xdd, xddd, np.zeros(500), 1e-3).u
        acc = analytic.f(p, x1, x2) + analytic.b(p, x1) * u
        g = c.gains
        if name == "fl":
            want = xddd - g.fl.k1 * (x2 - xdd) - g.fl.k0 * (x1 - xd)
        elif name == "smc-sat":
            s = c.surface(x1, x2, 0.0, 0.0, xd, xdd)
            want = xddd - g.smc.lam * (x2 - xdd) - g.smc.k * np.clip(s / g.smc.phi, -1, 1)  # s' = -k sat(s/phi)
        elif name == "linear":  # e'' = -(lam + k/phi) e' - lam k/phi e
            kp = g.smc.k / g.smc.phi
            want = xddd - (g.smc.lam + kp) * (x2 - xdd) - g.smc.lam * kp * (x1 - xd)
        else:
            s, e1 = c.surface(x1, x2, 0.0, 0.0, xd, xdd), xd - x1
            w = g.super_twisting.alpha * np.sqrt(np.abs(s)) * np.sign(s)
            want = g.bst.c1 * (xdd - x2) + xddd + g.bst.c2 * s + w + e1  # s' = -c2 s - w - e1
        np.testing.assert_allclose(acc, want, rtol=1e-10, atol=1e-9)


@pytest.fixture(scope="module")
def study5():
    return load_study(PAPER, ["horizon=5"])


@pytest.mark.parametrize("name", NAMES)
def test_mujoco_and_analytic_closed_loops_agree(name, study5):
    ctrl = controllers.of_study(name, study5)
    mj = simulate(study5, ctrl, runs_of(study5), plant="mujoco")[0].trace
    an = simulate(study5, ctrl, runs_of(study5), plant="analytic")[0].trace
    assert len(mj) == len(an) == study5.ticks + 1
    np.testing.assert_allclose(mj["theta"], an["theta"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(mj["cart_x"], an["cart_x"], rtol=0, atol=1e-9)
    assert np.abs(mj["theta"]).max() > 0.19  # a real motion, not a trivial one


def _ds(trace, dt):
    return np.diff(trace["s"]) / dt


def test_smc_sat_sliding_variable_obeys_its_law(runs10, study10):
    tr, g = runs10["smc-sat"].trace, study10.gains.smc
    law = -g.k * np.clip(tr["s"][:-1] / g.phi, -1, 1)
    err = np.abs(_ds(tr, study10.control_dt) - law)
    # the zero-order hold leaves an O(dt) residual; a wrong gain or sign leaves O(k)
    assert err.max() < 0.05 * g.k
    assert np.abs(law).max() > 0.9 * g.k  # the law is exercised in its saturated region


@pytest.mark.parametrize("name", ["bst", "bst-corrected", "smc-st"])
def test_super_twisting_sliding_variable_obeys_its_law(name, runs10, study10):
    tr, g = runs10[name].trace, study10.gains
    s, z = tr["s"][:-1], tr["z"][:-1]
    w = g.super_twisting.alpha * np.abs(s) ** g.super_twisting.p * np.sign(s) + z
    if name == "smc-st":
        law = -w
    else:
        law = -g.bst.c2 * s - w
        if name == "bst-corrected":
            law = law - (tr["theta_ref"][:-1] - tr["theta"][:-1])
    err = np.abs(_ds(tr, study10.control_dt) - law)
    assert np.median(err) < 1e-2 and err.max() < 0.5
    assert np.abs(law).max() > 1.5  # the reaching phase (|s(0)| ~ 1) is matched too
    # the integral is the sampled z' = omega sign(s)
    np.testing.assert_allclose(np.diff(tr["z"]), study10.control_dt * g.super_twisting.omega * np.sign(s), atol=1e-15)


def test_super_twisting_removes_the_chattering_of_sign():
    study = load_study(PAPER)
    tv = {
        n: simulate(study, controllers.of_study(n, study), runs_of(study))[0].metrics["chattering_tv"]
        for n in ("smc-sign", "smc-st")
    }
    assert tv["smc-st"] * 100 <= tv["smc-sign"]


@pytest.mark.parametrize(
    "override",
    [
        ["initial.theta=1.5", "plant.force_limit=0.1"],
        ["initial.theta=1.4", "initial.theta_dot=30"],
        ["initial.theta=2.0"],
    ],
)
def test_diverging_run_is_a_result(override, tmp_path, run_cli):
    r = run_cli(
        "run",
        PAPER,
        "--controller",
        "bst",
        "--no-record",
        "--out",
        tmp_path,
        "--set",
        "horizon=3",
        *[a for o in override for a in ("--set", o)],
    )
    assert r.returncode == 0, r.stderr
    assert "warning: bst: stopped at" in r.stderr and "Traceback" not in r.stderr
    doc = json.loads((tmp_path / "bst" / "metrics.json").read_text())  # strict JSON: no NaN
    assert doc["fell"] is not None and 0 <= doc["fell"] < 3
    text = (tmp_path / "bst" / "trace.csv").read_text()
    assert "nan" not in text.lower() and "inf" not in text.lower()
    rows = text.strip().splitlines()
    assert rows[0].startswith("t,theta,")
    assert len(rows) - 1 == round(doc["fell"] / 1e-3)  # the trace stops where the pole fell
    assert doc["samples"] == len(rows) - 1


def test_run_command_writes_trace_and_metrics(tmp_path, run_cli):
    r = run_cli("run", PAPER, "--controller", "smc-st", "--no-record", "--out", tmp_path, "--set", "horizon=2")
    assert r.returncode == 0, r.stderr
    header = (tmp_path / "smc-st" / "trace.csv").read_text().splitlines()[0].split(",")
    for col in (
        "t",
        "theta",
        "theta_dot",
        "theta_ref",
        "theta_dot_ref",
        "e",
        "s",
        "u",
        "u_applied",
        "cart_x",
        "cart_v",
        "z",
    ):
        assert col in header
    doc = json.loads((tmp_path / "smc-st" / "metrics.json").read_text())
    keys = (
        "mse",
        "mse_theta_dot",
        "steady_state_error",
        "reach_time",
        "u_max",
        "u_max_steady",
        "u_peak_to_peak",
        "sliding_time",
        "error_at_sliding",
        "chattering_tv",
        "chattering_rms_du",
        "s_zero_crossing_rate",
        "cart_travel",
        "fell",
    )
    assert all(k in doc for k in keys)
    assert doc["config"]["horizon"] == 2 and doc["controller"] == "smc-st"
    # a 2 s horizon is shorter than the 5 s steady window: the window is the run's second half, said in the file
    assert doc["steady_window"] == 1.0
    rows = np.loadtxt(tmp_path / "smc-st" / "trace.csv", delimiter=",", skiprows=1)
    steady = rows[:, header.index("t")] >= 1.0 - 1e-9
    assert doc["steady_state_error"] == np.abs(rows[steady, header.index("e")]).max()
    assert doc["steady_state_error"] < 0.01 < np.abs(rows[:, header.index("e")]).max()  # not the starting error


def test_force_limit_saturates_applied_not_requested(study5):
    s = load_study(PAPER, ["horizon=1", "plant.force_limit=2"])
    tr = simulate(s, controllers.of_study("bst", s), runs_of(s))[0].trace
    assert np.abs(tr["u"]).max() > 2
    assert np.abs(tr["u_applied"]).max() == 2
    np.testing.assert_array_equal(tr["u_applied"], np.clip(tr["u"], -2, 2))


def test_list_command(run_cli):
    r = run_cli("list")
    assert r.returncode == 0
    lines = r.stdout.strip().splitlines()
    assert [line.split()[0] for line in lines] == NAMES


def test_unknown_controller_and_unwritable_out(tmp_path, run_cli):
    r = run_cli("run", PAPER, "--controller", "pid", "--out", tmp_path)
    assert r.returncode == 2 and r.stderr.startswith(
        "error: --controller pid: unknown controller (expected one of: fl,"
    )
    blocker = tmp_path / "file"
    blocker.write_text("")
    r = run_cli("run", PAPER, "--controller", "bst", "--out", blocker / "sub")
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1
    assert "output directory cannot be written" in r.stderr


def test_analytic_plant_refuses_dry_friction_before_writing(tmp_path, run_cli):
    out = tmp_path / "out"
    r = run_cli(
        "run", PAPER, "--controller", "bst", "--plant", "analytic", "--out", out, "--set", "plant.slider_friction=0.2"
    )
    assert r.returncode == 2
    assert (
        r.stderr.strip()
        == "error: --plant analytic: plant.slider_friction: dry friction needs the mujoco plant (got 0.2)"
    )
    assert not out.exists()
