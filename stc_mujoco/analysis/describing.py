"""Harmonic balance of super-twisting and sign(s) behind a real actuator, with what the law cancels lagged too.

**The loop's linear part, exactly.** Near the upright the pole is theta'' = a theta + b u_a (Eq. 2.2
linearised: a = (M+m) g / den(0) = 15.78 1/s^2, b = b(0) = 1.463 rad/s^2 per N at Table 1), u_a the
applied force. `smc-*` commands u = -(g + v)/b with g = lambda e' + f - x_d'' (the model's
cancellation, docs/method.md section 4.2) and v the switching term (k sign(s), or c2 s + w of
super-twisting). The command reaches the plant through the actuator and the hold:
b u_a = L(p) [b u], L(p) = H(p) e^(-p d) A(p), where A(p) = 1/(tau p + 1) (first order) or
w_a^2/(p^2 + 2 zeta w_a p + w_a^2) (second order), H(p) = (1 - e^(-p h))/(p h) the zero-order hold of
period h (its first-harmonic gain; 1 when h = 0) and d a computation delay. With s = e' + lambda e,

    s' = g + b u_a = g - L (g + v) = (1 - L) g - L v,      g = G(p) s,   G(p) = (lambda p + a)/(p + lambda)

(the oscillating part of g: lambda e' + a e, since f ~ a theta; the reference's slow part is left
out), so the linear part from -v to s is

    W(p) = L(p) / (p - (1 - L(p)) G(p)),

with a first-order lag and no hold W = (p + lambda) / (p (tau p^2 + p + lambda - tau a)); without
the lagged cancellation (L = 1 in front of g) it is today's 1/(p (tau p + 1)). `bst` has the same
W with lambda = c1 (s = e1' + c1 e1, g = c1 e1' + a e1 + x_d'' - f) and v = c2 s + w. The applied force
of the oscillation is b u_a = s' - g = (p - G(p)) s.

**The describing functions.** Super-twisting (Boiko and Fridman 2005):
N(A, W) = c2 + alpha kappa A^(-1/2) + (4 omega / (pi A)) I(j W), kappa = 1.1128 (`KAPPA_HALF`),
I the integrator of z: 1/(j W) in continuous time, h / (e^(j W h) - 1) for the project's explicit
Euler z_(k+1) = z_k + h omega sign(s_k) (an extra half period of lag). The relay k sign(s):
N = 4 k / (pi A). Harmonic balance 1 + N W(j W) = 0.

Assumptions: the loop filters the higher harmonics (the approximation of any describing function);
the hold's and the sampled nonlinearity's aliases are left out (fine while W h << pi); the
cancellation uses the plant's own model (no mismatch); the oscillation is about s = 0. For the
relay, `relay_cycle` gives the exact continuous-time periodic solution (Tsypkin's locus, every
harmonic), which exists only with a delay or an actuator of second order; the sampled relay behind
a first-order lag is `analysis.relay`.

Sources: Boiko, I. and Fridman, L. (2005), "Analysis of chattering in continuous sliding-mode
controllers", IEEE Trans. Automatic Control 50(9), 1442-1446; Tsypkin, Ya. Z. (1984), "Relay control
systems", Cambridge University Press (the exact symmetric periodic solution of a relay loop from the
frequency response); Perez-Ventura, U. and Fridman, L. (2017), arXiv:1705.09711 (harmonic balance of
first-order SMC against super-twisting behind a first-order actuator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KAPPA_HALF = 2.0 / math.sqrt(math.pi) * math.gamma(1.25) / math.gamma(1.75)  # 1.1128: |s|^(1/2) sign(s)


@dataclass(frozen=True)
class Loop:
    """The linear part of the loop (module doc): plant constants, surface slope, actuator, hold, delay.

    `a` (1/s^2) df/dtheta at the upright, `b` (rad/s^2 per N) b(0); `lam` lambda of `smc-*` or c1 of
    `bst` (1/s); `tau` the first-order lag (s, 0: none); `act_omega`, `act_zeta` a second-order actuator
    instead (rad/s, -); `h` the control period (s, 0: continuous); `delay` (s) between the sample and the
    command; `cancel_lagged`: the cancellation g passes through the actuator (True: what the law does;
    False: the earlier loop model, s' = -L v).
    """

    a: float
    b: float
    lam: float
    tau: float = 0.0
    h: float = 0.0
    delay: float = 0.0
    act_omega: float | None = None
    act_zeta: float = 0.7
    cancel_lagged: bool = True

    def __post_init__(self):
        for name in ("a", "tau", "h", "delay"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"Loop: {name} must be >= 0 (got {v!r})")
        for name in ("b", "lam"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"Loop: {name} must be > 0 (got {v!r})")
        if self.act_omega is not None and not (self.act_omega > 0 and self.act_zeta > 0):
            raise ValueError(f"Loop: act_omega and act_zeta must be > 0 (got {self.act_omega!r}, {self.act_zeta!r})")

    # L, G, W and the force gain take a complex p or an array of them (numpy's exp): the root searches
    # below evaluate their grids in one call.

    def actuator(self, p):
        """L(p): actuator, hold and delay, from the commanded to the applied force."""
        if self.act_omega is not None:
            wa = self.act_omega
            act = wa * wa / (p * p + 2 * self.act_zeta * wa * p + wa * wa)
        else:
            act = 1.0 / (self.tau * p + 1.0)
        hold = 1.0 if self.h == 0 else (1.0 - np.exp(-p * self.h)) / (p * self.h)
        return act * hold * np.exp(-p * self.delay)

    def cancellation(self, p):
        """G(p) = (lambda p + a)/(p + lambda): the cancellation term g over s."""
        return (self.lam * p + self.a) / (p + self.lam)

    def W(self, p):  # noqa: N802 (the transfer function's name)
        """W(p) = s / (-v) (module doc)."""
        lag = self.actuator(p)
        if not self.cancel_lagged:
            return lag / p
        return lag / (p - (1.0 - lag) * self.cancellation(p))

    def force_gain(self, p):
        """Applied force per unit s (N per rad/s): (p - G(p)) / b; p / b without the lagged cancellation."""
        return (p - (self.cancellation(p) if self.cancel_lagged else 0.0)) / self.b


def integrator(w, h: float):
    """The integrator of z at angular frequency w (rad/s, or an array): 1/(j w), or h/(e^(j w h) - 1) for Euler
    at period h."""
    return 1.0 / (1j * w) if h == 0 else h / (np.exp(1j * w * h) - 1.0)


@dataclass(frozen=True)
class Oscillation:
    """A periodic motion s = A sin(W t) from harmonic balance.

    `amplitude` A of s (rad/s), `omega` W (rad/s), `frequency` (Hz), `rate_amplitude` A W of s'
    (rad/s^2), `force_amplitude` of the applied force (N, first harmonic), `h_over_tau` the control
    period over the lag (nan without one): the describing function's hold is trustworthy while small.
    """

    amplitude: float
    omega: float
    frequency: float
    rate_amplitude: float
    force_amplitude: float
    h_over_tau: float


def _oscillation(loop: Loop, amp: float, w: float) -> Oscillation:
    lag = loop.tau if loop.act_omega is None else 1.0 / loop.act_omega
    return Oscillation(
        amp,
        w,
        w / (2 * math.pi),
        amp * w,
        amp * float(abs(loop.force_gain(1j * w))),
        loop.h / lag if lag > 0 else math.nan,
    )


def _roots(f, lo: float, hi: float, points: int = 2000) -> list[float]:
    """Sign changes of f on a log grid of [lo, hi], each refined by bisection (nan values skipped). `f` takes
    the whole grid (an array) and each bisection point (a float)."""
    grid = np.geomspace(lo, hi, points)
    vals = np.asarray(f(grid), dtype=float)
    a, b = vals[:-1], vals[1:]
    with np.errstate(invalid="ignore"):
        change = np.isfinite(a) & np.isfinite(b) & ((a < 0) != (b < 0))
    out = []
    for i in np.flatnonzero(change):
        x0, x1, f0 = grid[i], grid[i + 1], vals[i]
        for _ in range(80):
            m = math.sqrt(x0 * x1)
            fm = float(f(m))
            if not math.isfinite(fm):
                break
            if (fm < 0) == (f0 < 0):
                x0, f0 = m, fm
            else:
                x1 = m
        else:
            out.append(math.sqrt(x0 * x1))
    return out


def _frequency_range(loop: Loop) -> tuple[float, float]:
    """Below the Nyquist frequency pi/h of the hold and below pi/d of the delay: the delay's phase wraps past
    it and gives a ladder of further balances 2 pi/d apart, not the loop's oscillation."""
    lag = loop.tau if loop.act_omega is None else 1.0 / loop.act_omega
    top = 1e4 / max(lag, 1e-9)
    if loop.h > 0:
        top = min(top, math.pi / loop.h)
    if loop.delay > 0:
        top = min(top, math.pi / loop.delay)
    return 1e-3, 0.999 * top


def super_twisting_balance(loop: Loop, alpha: float, omega: float, *, c2: float = 0.0) -> list[Oscillation]:
    """Every solution of 1 + N(A, W) W(jW) = 0 for super-twisting (module doc), by frequency.

    For each W, N = -1/W(jW) =: R is linear in X^2 and X with X = A^(-1/2):
    c2 + alpha kappa X + (4 omega/pi) X^2 I(jW) = R. Its imaginary part gives X^2 = Im R / ((4 omega/pi) Im I),
    its real part is then one equation in W, solved on a log grid of W and refined by bisection. The
    Euler integrator (at the loop's h) is used when h > 0. Empty when no balance exists.
    """
    if not (alpha > 0 and omega > 0 and c2 >= 0):
        raise ValueError(
            f"super_twisting_balance: needs alpha, omega > 0 and c2 >= 0 (got {alpha!r}, {omega!r}, {c2!r})"
        )
    beta = 4.0 * omega / math.pi

    def x_of(w):  # X = A^(-1/2) (nan where no amplitude balances the imaginary part), R and I at w
        r = -1.0 / loop.W(1j * w)
        i = integrator(w, loop.h)
        x2 = r.imag / (beta * i.imag)
        with np.errstate(invalid="ignore"):
            return np.sqrt(np.where(x2 > 0, x2, np.nan)), r, i

    def residual(w):
        x, r, i = x_of(w)
        return c2 + alpha * KAPPA_HALF * x + beta * x * x * i.real - r.real  # nan where x is

    out = []
    for w in _roots(residual, *_frequency_range(loop)):
        x = float(x_of(w)[0])
        out.append(_oscillation(loop, 1.0 / (x * x), w))
    return out


def relay_balance(loop: Loop, k: float) -> list[Oscillation]:
    """The describing-function cycles of k sign(s): Im W(jW) = 0 with Re W < 0, A = -4 k W / pi.

    None exists behind a first-order lag in continuous time (the phase of W never reaches -180 degrees at
    a finite frequency); a delay or a second-order actuator gives one. Approximate: `relay_cycle` is exact.
    """
    out = []
    for w in _roots(lambda w: loop.W(1j * w).imag, *_frequency_range(loop)):
        wv = complex(loop.W(1j * w))
        if wv.real < 0:
            out.append(_oscillation(loop, -4.0 * k * wv.real / math.pi, w))
    return out


@dataclass(frozen=True)
class RelayCycle:
    """The exact symmetric periodic solution of k sign(s) in continuous time (Tsypkin's locus).

    `omega` (rad/s), `frequency` (Hz), `s_peak` max |s| (rad/s), `s_first` the first harmonic of s,
    `force_peak` and `force_first` the applied force's (N), `harmonics` how many odd harmonics were summed.
    """

    omega: float
    frequency: float
    s_peak: float
    s_first: float
    force_peak: float
    force_first: float
    harmonics: int


def relay_cycle(loop: Loop, k: float, *, harmonics: int = 4001) -> list[RelayCycle]:
    """Exact symmetric cycles of v = k sign(s) with s = -W v, from the frequency response (no sampling: h = 0).

    The relay output is k sq(W t) = (4k/pi) sum over odd n of sin(n W t)/n, so
    s(t) = -(4k/pi) sum (1/n) Im[W(j n W) e^(j n W t)]. The relay switches up at t = 0 exactly when
    s(0) = -(4k/pi) sum Im W(j n W)/n = 0 (Tsypkin's locus crosses the real axis) with s > 0 over the
    half-period that follows (checked on a grid). Exact up to the truncation of the series (terms fall
    as n^-3 for a loop of relative degree two).
    """
    if loop.h != 0:
        raise ValueError("relay_cycle: continuous time only (h = 0); the sampled relay is analysis.relay")
    n = np.arange(1, 2 * harmonics, 2, dtype=float)

    def wn(w):
        return loop.W(1j * w * n)

    def locus(w):  # at one w or a grid of them: a row of harmonics each, 32 rows (4 MB) at a time
        ws = np.atleast_1d(np.asarray(w, dtype=float))
        rows = [
            np.sum(loop.W(1j * np.multiply.outer(ws[i : i + 32], n)).imag / n, axis=1) for i in range(0, ws.size, 32)
        ]
        return np.concatenate(rows) if np.ndim(w) else float(rows[0][0])

    out = []
    lo, hi = _frequency_range(loop)
    for w in _roots(locus, lo, hi, points=400):
        wv = wn(w)
        t = np.linspace(0.0, math.pi / w, 401)[1:-1]
        phase = np.exp(1j * np.outer(t * w, n))
        s = -(4 * k / math.pi) * np.sum((wv / n) * phase, axis=1).imag
        if not np.all(s > 0):
            continue
        fg = loop.force_gain(1j * w * n)
        force = -(4 * k / math.pi) * np.sum((wv * fg / n) * phase, axis=1).imag
        s_first = float(4 * k / math.pi * abs(wv[0]))
        out.append(
            RelayCycle(
                w,
                w / (2 * math.pi),
                float(np.max(np.abs(s))),
                s_first,
                float(np.max(np.abs(force))),
                float(s_first * abs(fg[0])),
                harmonics,
            )
        )
    return out
