"""Harmonic balance behind an actuator (`analysis.describing`) against independent simulations in numpy.

The linear part is checked against the frequency response of a simulated linear loop (RK4, with and
without the hold); the super-twisting balance against a direct simulation of the reduced loop (Eq. 2.2's
pole, the sampled law with its Euler z, a first-order lag), and the relay's exact cycle against a direct
simulation with a delay.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stc_mujoco.analysis import describing as df

M, MP, L, G = 1.0, 0.1, 0.5, 9.8  # Table 1 (docs/method.md section 1)
DEN0 = 4 / 3 * (M + MP) * L - MP * L
A_UP, B_UP = (M + MP) * G / DEN0, 1.0 / DEN0  # df/dtheta and b at the upright


def _fb(theta, theta_dot):
    den = 4 / 3 * (M + MP) * L - MP * L * math.cos(theta) ** 2
    f = ((M + MP) * G * math.sin(theta) - MP * L * theta_dot**2 * math.sin(theta) * math.cos(theta)) / den
    return f, math.cos(theta) / den


def _harmonic(t, y, f0):
    """(frequency, first-harmonic amplitude) of y: least squares of a cubic trend plus a sine and cosine,
    the frequency refined on grids about f0 (Hz)."""
    x = (t - t.mean()) / np.ptp(t)
    trend = np.stack([x**i for i in range(4)], axis=1)

    def amp(f):
        w = 2 * math.pi * f * t
        basis = np.concatenate([trend, np.sin(w)[:, None], np.cos(w)[:, None]], axis=1)
        coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
        return math.hypot(coef[4], coef[5])

    lo, hi = 0.7 * f0, 1.3 * f0
    for _ in range(4):
        grid = np.linspace(lo, hi, 31)
        best = grid[int(np.argmax([amp(f) for f in grid]))]
        step = grid[1] - grid[0]
        lo, hi = best - step, best + step
    return best, amp(best)


def _crossing_frequency(t, y):
    x = (t - t.mean()) / np.ptp(t)
    trend = np.stack([x**i for i in range(4)], axis=1)
    r = y - trend @ np.linalg.lstsq(trend, y, rcond=None)[0]
    flips = np.flatnonzero(np.signbit(r[1:]) != np.signbit(r[:-1]))
    return (len(flips) - 1) / (2 * (t[flips[-1]] - t[flips[0]]))


def _rk4(rhs, x, dt):
    """One RK4 step of x' = rhs(x) on a tuple of floats (plain floats: a few times faster than small arrays)."""
    k1 = rhs(x)
    k2 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(x, k1)))
    k3 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(x, k2)))
    k4 = rhs(tuple(a + dt * b for a, b in zip(x, k3)))
    return tuple(a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))


def _simulate_st(*, law, tau, h, horizon, alpha=2.0, omega=8.0, lam=5.0, c2=5.0):
    """The reduced loop: Eq. 2.2's pole (RK4 at the control period), a first-order lag, the sampled law
    (docs/method.md sections 4.2, 4.3) with its Euler z, from the reference. Returns t, s, applied force."""
    amp = math.pi / 30
    n = int(round(horizon / h))
    th, thd, ua, z = 0.0, amp, 0.0, 0.0
    ts, ss, us = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        t = k * h
        xd, xdd, xddd = amp * math.sin(t), amp * math.cos(t), -amp * math.sin(t)
        f, b = _fb(th, thd)
        if law == "smc-st":
            s = (thd - xdd) + lam * (th - xd)
            w = alpha * math.sqrt(abs(s)) * math.copysign(1.0, s) * (s != 0) + z
            u = -(lam * (thd - xdd) + f - xddd + w) / b
        else:  # bst: e1 = x_d - theta, s = c1 e1 + e1', u = (-f + c1 e1' + x_d'' + c2 s + w)/b
            e1, e1d = xd - th, xdd - thd
            s = lam * e1 + e1d
            w = alpha * math.sqrt(abs(s)) * math.copysign(1.0, s) * (s != 0) + z
            u = (-f + lam * e1d + xddd + c2 * s + w) / b
        z += h * omega * ((s > 0) - (s < 0))
        ts[k], ss[k], us[k] = t, s, ua

        def rhs(x, u=u):
            fx, bx = _fb(x[0], x[1])
            return (x[1], fx + bx * x[2], (u - x[2]) / tau)

        th, thd, ua = _rk4(rhs, (th, thd, ua), h)
    return ts, ss, us


def test_the_linear_part_in_closed_form():
    """First-order lag, no hold: W(p) = (p + lambda) / (p (tau p^2 + p + lambda - tau a)); without the
    lagged cancellation 1/(p (tau p + 1))."""
    tau, lam = 0.02, 5.0
    loop = df.Loop(a=A_UP, b=B_UP, lam=lam, tau=tau)
    old = df.Loop(a=A_UP, b=B_UP, lam=lam, tau=tau, cancel_lagged=False)
    for w in (1.0, 10.0, 33.0, 300.0):
        p = 1j * w
        assert loop.W(p) == pytest.approx((p + lam) / (p * (tau * p * p + p + lam - tau * A_UP)), rel=1e-12)
        assert old.W(p) == pytest.approx(1 / (p * (tau * p + 1)), rel=1e-12)
    # the hold adds its half period of lag, the delay its own
    held = df.Loop(a=A_UP, b=B_UP, lam=lam, tau=tau, h=1e-3, delay=2e-3)
    p = 1j * 33.0
    ratio = held.actuator(p) / loop.actuator(p)
    assert abs(ratio) == pytest.approx(math.sin(33e-3 / 2) / (33e-3 / 2), rel=1e-12)
    assert np.angle(ratio) == pytest.approx(-33.0 * (0.5e-3 + 2e-3), rel=1e-12)


@pytest.mark.parametrize("h", [0.0, 1e-3])
@pytest.mark.parametrize("freq", [5.0, 20.0])
def test_the_linear_part_against_a_simulated_frequency_response(h, freq):
    """Drive the linearised loop (theta'' = a theta + b u_a, u_a' = (u - u_a)/tau, u = -(lambda theta' +
    a theta + v)/b, held at h when h > 0) with v = sin(W t) and fit s's first harmonic: s/(-v) = W(jW)
    within 0.5 % (the hold's first-harmonic model leaves out the aliases, which the lag filters)."""
    tau, lam = 0.02, 5.0
    w = 2 * math.pi * freq
    dt = 5e-5
    per = 2 * math.pi / w
    settle = 1.6  # s: the loop's slow pole (about -4.7 1/s) has decayed to 5e-4
    n = int(round((settle + 6 * per) / dt))
    sub = max(1, int(round(h / dt))) if h > 0 else 1
    x = (0.0, 0.0, 0.0, 0.0)  # theta, theta', u_a and the time (so that the law sees t at each stage)
    ts, ss = [], []
    u = 0.0
    for k in range(n):
        t = k * dt
        if k % sub == 0:
            u = -(lam * x[1] + A_UP * x[0] + math.sin(w * t)) / B_UP

        def rhs(xx, u=u):
            uu = -(lam * xx[1] + A_UP * xx[0] + math.sin(w * xx[3])) / B_UP if h == 0 else u
            return (xx[1], A_UP * xx[0] + B_UP * xx[2], (uu - xx[2]) / tau, 1.0)

        x = _rk4(rhs, x[:3] + (t,), dt)
        if t > settle:
            ts.append(t + dt)
            ss.append(lam * x[0] + x[1])
    t, s = np.array(ts), np.array(ss)
    basis = np.stack([np.ones_like(t), t, np.sin(w * t), np.cos(w * t)], axis=1)
    c = np.linalg.lstsq(basis, s, rcond=None)[0]
    measured = -(c[2] + 1j * c[3])  # s = Im[(c2 + j c3) e^(j w t)] against v = Im[e^(j w t)]
    predicted = df.Loop(a=A_UP, b=B_UP, lam=lam, tau=tau, h=h).W(1j * w)
    assert abs(measured) == pytest.approx(abs(predicted), rel=5e-3)
    assert np.angle(measured / predicted) == pytest.approx(0.0, abs=5e-3)


def test_kappa_of_the_square_root_term_by_hand():
    """kappa = (2/sqrt(pi)) Gamma(5/4)/Gamma(7/4): Gamma(5/4) = 0.9064024771, Gamma(7/4) = 0.9190625268,
    2/sqrt(pi) = 1.1283791671, so kappa = 1.112836 (Boiko and Fridman 2005)."""
    assert df.KAPPA_HALF == pytest.approx(1.1283791671 * 0.9064024771 / 0.9190625268, rel=1e-9)
    assert df.KAPPA_HALF == pytest.approx(1.112836, abs=2e-6)


def test_without_the_lagged_cancellation_and_the_hold_it_is_the_earlier_closed_form():
    """alpha = 2, omega = 8, tau = 10 ms, c2 = 0, W = 1/(p (tau p + 1)): the balance is closed-form,
    A = (4 omega tau/(pi alpha kappa))^2 = (0.32/6.992153)^2 = 2.09449e-3 rad/s, Omega = sqrt(4 omega/(pi A))
    = 69.737 rad/s (11.099 Hz), force A Omega / b = 0.146063 / 1.4634146 = 0.0998095 N; A ~ tau^2, Omega ~ 1/tau;
    with c2 = 5, c2 A + alpha kappa A^(1/2) = 4 omega tau/pi."""
    loop = df.Loop(a=A_UP, b=B_UP, lam=5.0, tau=0.01, cancel_lagged=False)
    (o,) = df.super_twisting_balance(loop, 2.0, 8.0)
    assert o.amplitude == pytest.approx(2.09449e-3, rel=2e-5)
    assert o.omega == pytest.approx(69.737, rel=2e-5) and o.frequency == pytest.approx(11.099, rel=1e-4)
    assert o.force_amplitude == pytest.approx(0.0998095, rel=2e-5)
    (q,) = df.super_twisting_balance(df.Loop(a=A_UP, b=B_UP, lam=5.0, tau=0.04, cancel_lagged=False), 2.0, 8.0)
    assert q.amplitude / o.amplitude == pytest.approx(16.0, rel=1e-6) and q.omega / o.omega == pytest.approx(0.25)
    (c,) = df.super_twisting_balance(loop, 2.0, 8.0, c2=5.0)
    lhs = 5.0 * c.amplitude + 2.0 * df.KAPPA_HALF * math.sqrt(c.amplitude)
    assert lhs == pytest.approx(4 * 8.0 * 0.01 / math.pi, rel=1e-6) and c.amplitude < o.amplitude


@pytest.mark.parametrize("law, c2", [("smc-st", 0.0), ("bst", 5.0)])
def test_balance_against_a_direct_simulation_of_the_reduced_loop(law, c2):
    """tau = 20 ms, h = 0.1 ms (h/tau = 0.005), the study's gains: the balance with the lagged cancellation
    and the hold predicts the simulated first harmonics of s and of the force within 4 % and the frequency
    within 3 %; today's loop (no lagged cancellation) misses |s| by more than 12 %."""
    tau, h = 0.02, 1e-4
    t, s, u = _simulate_st(law=law, tau=tau, h=h, horizon=2.0)
    keep = t > 1.0  # five periods of the oscillation: a first harmonic needs several
    f0 = _crossing_frequency(t[keep], s[keep])
    f, s1 = _harmonic(t[keep], s[keep], f0)
    _, u1 = _harmonic(t[keep], u[keep], f)
    (o,) = df.super_twisting_balance(df.Loop(a=A_UP, b=B_UP, lam=5.0, tau=tau, h=h), 2.0, 8.0, c2=c2)
    assert o.h_over_tau == pytest.approx(0.005)
    assert o.amplitude == pytest.approx(s1, rel=0.04)
    assert o.frequency == pytest.approx(f, rel=0.03)
    assert o.force_amplitude == pytest.approx(u1, rel=0.04)
    (old,) = df.super_twisting_balance(df.Loop(a=A_UP, b=B_UP, lam=5.0, tau=tau, cancel_lagged=False), 2.0, 8.0, c2=c2)
    assert abs(old.amplitude / s1 - 1) > 0.12


def test_relay_has_no_cycle_behind_a_first_order_lag_and_one_with_a_delay():
    lag = df.Loop(a=A_UP, b=B_UP, lam=5.0, tau=0.02)
    assert df.relay_balance(lag, 18.0) == [] and df.relay_cycle(lag, 18.0, harmonics=301) == []
    delayed = df.Loop(a=A_UP, b=B_UP, lam=5.0, tau=0.02, delay=1e-3)
    (dfc,) = df.relay_balance(delayed, 18.0)
    (exact,) = df.relay_cycle(delayed, 18.0, harmonics=1001)
    assert exact.frequency == pytest.approx(dfc.frequency, rel=0.15)
    # a second-order actuator gives a cycle too
    second = df.Loop(a=A_UP, b=B_UP, lam=5.0, act_omega=100.0, act_zeta=0.7)
    assert len(df.relay_cycle(second, 18.0, harmonics=1001)) == 1
    assert len(df.super_twisting_balance(second, 2.0, 8.0)) == 1


def test_relay_cycle_against_a_direct_simulation_with_a_delay():
    """k sign(s) behind tau = 20 ms with a 1 ms delay, continuous (simulated at 10 us): Tsypkin's exact cycle
    gives the frequency within 1 % and max |s| within 5 % (the simulation's relay is sampled at 10 us)."""
    tau, d, k, lam, dt = 0.02, 1e-3, 18.0, 5.0, 1e-5
    (cyc,) = df.relay_cycle(df.Loop(a=A_UP, b=B_UP, lam=lam, tau=tau, delay=d), k, harmonics=2001)
    nd = int(round(d / dt))
    buf = [0.0] * nd
    x = (0.01, 0.0, 0.0)
    n = int(round(0.6 / dt))
    ts, ss = [], []
    for i in range(n):
        s = lam * x[0] + x[1]
        buf.append(-(lam * x[1] + A_UP * x[0] + k * ((s > 0) - (s < 0))) / B_UP)
        u = buf.pop(0)
        x = _rk4(lambda xx, u=u: (xx[1], A_UP * xx[0] + B_UP * xx[2], (u - xx[2]) / tau), x, dt)
        if i * dt > 0.3:
            ts.append(i * dt)
            ss.append(lam * x[0] + x[1])
    t, s = np.array(ts), np.array(ss)
    assert _crossing_frequency(t, s) == pytest.approx(cyc.frequency, rel=0.01)
    assert float(np.max(np.abs(s - s.mean()))) == pytest.approx(cyc.s_peak, rel=0.05)
