"""The exact worst-case boundary C* of the super-twisting loop against a Lipschitz perturbation.

The loop on the sliding variable (docs/method.md section 4.2, with w = rho - z):

    s' = -alpha |s|^(1/2) sign(s) - c2 s + w,     w' = -omega sign(s) + rho'(t),     |rho'| <= C

(c2 = 0 for `smc-st`; backstepping's linear term c2 s for `bst`). Nothing here calls the simulator:
the continuous loop is solved in closed form (c2 = 0) or integrated (c2 > 0, and the sampled loop).

**The worst admissible perturbation is rho' = C sign(s').** While s > 0 and C < omega, w' <= -(omega - C)
< 0 whatever rho' does, so w decreases strictly over a half-cycle and can serve as its clock. Along it

    ds/d(-w) = s' / |w'|,    |w'| in [omega - C, omega + C].

Where s' > 0 (s growing) the largest ds/d(-w) takes the smallest |w'| = omega - C, that is rho' = +C: the
perturbation slows the decrease of w while s grows. Where s' < 0 (s returning) the least negative
ds/d(-w) takes the largest |w'| = omega + C, rho' = -C: it speeds the decrease of w while s returns. Both
are rho' = C sign(s'). The chosen right-hand side, max over the admissible |w'| of s'/|w'|, is continuous
in (s, w), so by the comparison theorem for the scalar equation s(w) every admissible trajectory from
(s = 0+, w0) stays below the worst one and reaches s = 0 at a w no more negative than the worst one's.
The worst case therefore maximises the return |w1| of every half-cycle, and it is itself admissible.

**Homogeneity makes the half-return map linear.** s -> k^2 s, w -> k w, t -> k t maps solutions to
solutions (c2 = 0), so the map from (s = 0+, w0 > 0) to the next crossing (s = 0-, w1) is w1 = -K(C) w0,
and by the symmetry (s, w) -> (-s, -w) the next half-cycle multiplies by K again: the loop converges for
every perturbation iff K(C) < 1. K grows with C (a larger C admits more perturbations) and K(0) < 1 (the
unperturbed algorithm converges), so C* is where K first reaches 1. As C -> omega, K tends to the finite
limit (2/sqrt(q)) exp(-(pi - atan(r))/r), q = alpha^2/omega, r = sqrt(16/q - 1) (`gain_at_necessary_bound`):
above 1 for q < 1.3137, and then C* < omega; for q >= 1.3137 every C < omega converges, and the necessary
condition C < omega is also sufficient.

**Closed form.** With sigma = |s|^(1/2) and the time dtau = dt / (2 sigma) each phase is linear
(Moreno and Osorio's zeta coordinates): d sigma/dtau = w - alpha sigma, dw/dtau = -2 k sigma, with
k = omega - C while s grows and k = omega + C while it returns, so sigma'' + alpha sigma' + 2 k sigma = 0.
Phase 1 starts at sigma = 0, sigma' = w0 and ends where sigma' = 0 (s' = 0), phase 2 ends at sigma = 0:

    nu_i = sqrt(8 k_i - alpha^2) / 2,   tau_1 = atan(2 nu_1 / alpha) / nu_1,
    tau_2 = (pi - atan(2 nu_2 / alpha)) / nu_2,   K = sqrt(k2 / k1) exp(-alpha (tau_1 + tau_2) / 2)

(tau_1 with atanh and nu_1 = sqrt(alpha^2 - 8 k1)/2 when 8 k1 < alpha^2, 2/alpha at equality; when
8 k2 <= alpha^2 phase 2 is overdamped, s reaches 0 without crossing and K = 0). Every tau_i depends on
k_i / alpha^2 only, so C*/omega is a function of alpha^2/omega alone (`boundary_fraction`).

**Backstepping (c2 > 0)** breaks homogeneity: s -> k^2 s, w -> k w, t -> k t turns c2 into k c2, so the
half-return ratio depends on the amplitude through c2 w0 / omega. Small amplitudes see the plain
algorithm (K -> K(C) as w0 -> 0: the boundary for convergence to s = 0 stays C*), large ones the linear
term (K -> 0). Between C* and omega the worst case has a cycle where K = 1 (`bst_cycle`): c2 s buys a
bound on the oscillation for C* < C < omega, never convergence to s = 0 there, and nothing at C >= omega.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

# --- the continuous loop: closed form -------------------------------------------------------------


def _check(alpha: float, omega: float, c: float) -> None:
    if not (math.isfinite(alpha) and alpha > 0 and math.isfinite(omega) and omega > 0):
        raise ValueError(f"return_map: alpha and omega must be > 0 (got alpha={alpha!r}, omega={omega!r})")
    if not (math.isfinite(c) and 0 <= c < omega):
        raise ValueError(f"return_map: C must be in [0, omega) (got C={c!r}, omega={omega!r})")


def _rise(alpha: float, k: float) -> float:
    """tau_1: from sigma = 0, sigma' = 1 to sigma' = 0 of sigma'' + alpha sigma' + 2 k sigma = 0."""
    d = 8.0 * k - alpha * alpha
    if d > 0:
        nu = math.sqrt(d) / 2.0
        return math.atan(2.0 * nu / alpha) / nu
    if d == 0:
        return 2.0 / alpha
    nu = math.sqrt(-d) / 2.0
    return math.atanh(2.0 * nu / alpha) / nu


def half_return_gain(alpha: float, omega: float, c: float) -> float:
    """K(C) = |w1| / w0 of the worst case (rho' = C sign(s')) over one half-cycle, in closed form (module doc).

    alpha (rad^(1/2)/s^(3/2)), omega and C (rad/s^3 for the SMC surface); 0 <= C < omega. K < 1: every
    admissible perturbation converges; K > 1: the worst one diverges.
    """
    _check(alpha, omega, c)
    k1, k2 = omega - c, omega + c
    d2 = 8.0 * k2 - alpha * alpha
    if d2 <= 0:
        return 0.0
    nu2 = math.sqrt(d2) / 2.0
    tau2 = (math.pi - math.atan(2.0 * nu2 / alpha)) / nu2
    return math.sqrt(k2 / k1) * math.exp(-alpha * (_rise(alpha, k1) + tau2) / 2.0)


def _root(f, lo: float, hi: float, *, tol: float = 1e-13) -> float:
    """The root of an increasing f on [lo, hi] (f(lo) < 0 < f(hi)), by bisection to `tol` relative."""
    flo = f(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if hi - lo <= tol * max(1.0, abs(mid)):
            break
        fm = f(mid)
        if (fm < 0) == (flo < 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def gain_at_necessary_bound(q: float) -> float:
    """lim K(C) as C -> omega, a function of q = alpha^2/omega alone: (2/sqrt(q)) exp(-(pi - atan(r))/r),
    r = sqrt(16/q - 1) (0 when q >= 16: the return is overdamped).

    As C -> omega phase 1 creeps (k1 = omega - C -> 0, tau_1 ~ ln(alpha^2/(2 k1))/alpha), so
    sqrt(k2/k1) exp(-alpha tau_1/2) -> 2 sqrt(omega)/alpha, and phase 2 runs with k2 = 2 omega. Where this
    limit is below 1 every C < omega converges: the necessary condition C < omega is then also sufficient.
    """
    if not (math.isfinite(q) and q > 0):
        raise ValueError(f"gain_at_necessary_bound: q = alpha^2/omega must be > 0 (got {q!r})")
    if q >= 16.0:
        return 0.0
    r = math.sqrt(16.0 / q - 1.0)
    return 2.0 / math.sqrt(q) * math.exp(-(math.pi - math.atan(r)) / r)


def worst_case_boundary(alpha: float, omega: float) -> float:
    """C*: the largest Lipschitz bound C = sup |rho'| for which every admissible perturbation converges.

    The root of K(C*) = 1 (`half_return_gain`) on (0, omega); omega itself where K stays below 1 up to
    C = omega (`gain_at_necessary_bound` <= 1: alpha^2/omega >= 1.3137, `NECESSARY_SUFFICES`), where the
    necessary C < omega is also sufficient. alpha = 2, omega = 8: C* = 5.8344.
    """
    _check(alpha, omega, 0.0)
    if gain_at_necessary_bound(alpha * alpha / omega) <= 1.0:
        return float(omega)
    hi = omega * (1.0 - 1e-15)
    return _root(lambda c: half_return_gain(alpha, omega, c) - 1.0, 0.0, hi)


def _necessary_suffices() -> float:
    """The q = alpha^2/omega above which C < omega suffices: the root of gain_at_necessary_bound(q) = 1."""
    return _root(lambda q: 1.0 - gain_at_necessary_bound(q), 0.05, 16.0)


NECESSARY_SUFFICES = _necessary_suffices()


def boundary_fraction(q: float) -> float:
    """C*/omega as a function of q = alpha^2/omega alone (the scaling of the module doc): C*(alpha, omega) =
    omega boundary_fraction(alpha^2/omega)."""
    if not (math.isfinite(q) and q > 0):
        raise ValueError(f"boundary_fraction: q = alpha^2/omega must be > 0 (got {q!r})")
    return worst_case_boundary(math.sqrt(q), 1.0)


# --- the continuous loop: integrated (any c2) -----------------------------------------------------


@numba.njit(cache=True, nogil=True)
def _rk4(s: float, w: float, dtau: float, alpha: float, k: float, c2: float) -> tuple[float, float]:
    """One RK4 step of d sigma/dtau = w - alpha sigma - c2 sigma^2, dw/dtau = -2 k sigma."""
    a1, b1 = w - alpha * s - c2 * s * s, -2.0 * k * s
    s2, w2 = s + 0.5 * dtau * a1, w + 0.5 * dtau * b1
    a2, b2 = w2 - alpha * s2 - c2 * s2 * s2, -2.0 * k * s2
    s3, w3 = s + 0.5 * dtau * a2, w + 0.5 * dtau * b2
    a3, b3 = w3 - alpha * s3 - c2 * s3 * s3, -2.0 * k * s3
    s4, w4 = s + dtau * a3, w + dtau * b3
    a4, b4 = w4 - alpha * s4 - c2 * s4 * s4, -2.0 * k * s4
    return s + dtau / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4), w + dtau / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)


@numba.njit(cache=True, nogil=True)
def _event(s: float, w: float, alpha: float, c2: float, phase: int) -> float:
    """Phase 1 ends where s' = w - alpha sigma - c2 sigma^2 turns negative, phase 2 where sigma does."""
    return w - alpha * s - c2 * s * s if phase == 1 else s


@numba.njit(cache=True, nogil=True)
def _phase(s, w, alpha, k, c2, phase, steps_per_unit):
    """Integrate the zeta-time system (`_rk4`) until `_event` turns negative; (True, sigma, w) at the crossing,
    found by bisection of the last step, or (False, ...) if it does not come within 1000 natural times (an
    overdamped return to 0). Compiled (numba): the disturbance analysis' bst_cycle integrates it ~80 times
    a study, seconds in plain Python."""
    rate = alpha + math.sqrt(2.0 * k)
    tau, limit = 0.0, 1000.0 / rate
    while tau < limit:
        dtau = 1.0 / (steps_per_unit * (rate + 2.0 * c2 * abs(s)))
        ys, yw = _rk4(s, w, dtau, alpha, k, c2)
        if _event(ys, yw, alpha, c2, phase) < 0:
            lo, hi = 0.0, dtau
            for _ in range(48):
                mid = 0.5 * (lo + hi)
                ms, mw = _rk4(s, w, mid, alpha, k, c2)
                if _event(ms, mw, alpha, c2, phase) < 0:
                    hi = mid
                else:
                    lo = mid
            es, ew = _rk4(s, w, 0.5 * (lo + hi), alpha, k, c2)
            return True, es, ew
        s, w, tau = ys, yw, tau + dtau
    return False, s, w


def half_return_gain_numeric(
    alpha: float, omega: float, c: float, *, c2: float = 0.0, w0: float = 1.0, steps_per_unit: float = 200.0
) -> float:
    """K = |w1| / w0 of the worst case from (s = 0+, w0), integrated in the zeta time (RK4, the module doc).

    With s = sigma^2 and dtau = dt/(2 sigma) the loop s' = -c2 s - alpha sigma + w is the smooth system
    d sigma/dtau = w - alpha sigma - c2 sigma^2, dw/dtau = -2 (omega -+ C) sigma; phase 1 ends where
    s' = 0, phase 2 where sigma = 0. With c2 = 0 it reproduces `half_return_gain` (to 1e-10 at the
    default step); with c2 > 0 it depends on c2 w0 / omega (module doc). 0 when s reaches 0 without
    crossing (an overdamped return).
    """
    _check(alpha, omega, c)
    if not (math.isfinite(c2) and c2 >= 0 and math.isfinite(w0) and w0 > 0):
        raise ValueError(f"half_return_gain_numeric: needs c2 >= 0 and w0 > 0 (got c2={c2!r}, w0={w0!r})")
    a, k1, k2, cc, n = float(alpha), float(omega - c), float(omega + c), float(c2), float(steps_per_unit)
    crossed, top_s, top_w = _phase(0.0, float(w0), a, k1, cc, 1, n)
    if not crossed:
        raise ValueError("half_return_gain_numeric: s never stopped growing")
    crossed, _, end_w = _phase(top_s, top_w, a, k2, cc, 2, n)
    return abs(end_w) / w0 if crossed else 0.0


def bst_boundary(alpha: float, omega: float, c2: float, w0: float) -> float:
    """The C at which the worst case from amplitude w0 (s = 0+, w = w0) returns exactly w0 (K = 1), with
    backstepping's c2 s: above C* (the plain boundary, its limit as c2 w0 -> 0) and below omega."""
    lo = worst_case_boundary(alpha, omega) * (1 - 1e-9)
    return _root(
        lambda c: half_return_gain_numeric(alpha, omega, c, c2=c2, w0=w0) - 1.0, lo, omega * (1 - 1e-9), tol=1e-9
    )


def bst_cycle(alpha: float, omega: float, c: float, c2: float) -> float | None:
    """The amplitude w0 (rad/s^2) of the worst case's cycle with backstepping's c2 s, where K(w0) = 1.

    For C* < C < omega the worst perturbation drives small amplitudes up (the plain algorithm, K > 1)
    and large ones down (the linear term): the half-cycles settle at this w0, an ultimate bound, not
    convergence to s = 0. None for C <= C* (every amplitude converges) or when c2 = 0.
    """
    if c2 <= 0 or c <= worst_case_boundary(alpha, omega):
        return None
    g = lambda lw: half_return_gain_numeric(alpha, omega, c, c2=c2, w0=math.exp(lw)) - 1.0  # noqa: E731
    lo, hi = math.log(omega / c2 * 1e-6), math.log(omega / c2 * 1e4)
    if g(lo) < 0 or g(hi) > 0:
        return None
    return math.exp(_root(lambda lw: -g(lw), lo, hi, tol=1e-10))


# --- the sampled loop (the project's discrete super-twisting) ------------------------------------


@dataclass(frozen=True)
class SampledReturn:
    """The half-cycles of the sampled loop under the continuous-time worst case.

    `gain`: K_h, the geometric mean of |s'| at successive crossings of s = 0 after the first (nan if
    fewer than two); `crossings`: how many were seen; `eta`: h omega / w0, the control period against
    the half-cycle's time scale (the sampled loop at amplitude w0 and period h is the loop at amplitude
    1 and period eta / omega, by the homogeneity of the module doc).
    """

    gain: np.ndarray
    crossings: np.ndarray
    eta: float


def sampled_return_gain(
    alpha: float, omega: float, c, h: float, *, w0: float = 1.0, half_cycles: int = 5
) -> SampledReturn:
    """K_h of the project's discrete super-twisting under rho' = C sign(s') applied in continuous time.

    The controller samples s_k at t_k = k h and holds u_k = alpha |s_k|^(1/2) sign(s_k) + z_k, then
    z_(k+1) = z_k + h omega sign(s_k) (docs/method.md section 4.2); the plant is s' = -u_k + rho(t).
    Between samples v = s' obeys v' = rho' = C sign(v), so v = v_k + C sign(v_k) t and s is a parabola:
    integrated exactly, crossings of s = 0 located by the parabola's root. Starts off the sliding set
    at s = 0, z = -w0, rho = 0 (s' = w0); `c` may be an array of C values (one run each, vectorized).
    The first half-cycle is left out (it starts from the initial state, not a crossing).
    """
    c = np.atleast_1d(np.asarray(c, float))
    for v in c:
        _check(alpha, omega, float(v))
    if not (h > 0 and w0 > 0 and half_cycles >= 2):
        raise ValueError(
            f"sampled_return_gain: needs h > 0, w0 > 0, half_cycles >= 2 (got {h!r}, {w0!r}, {half_cycles!r})"
        )
    n = c.size
    s = np.zeros(n)
    z = np.full(n, -float(w0))
    rho = np.zeros(n)
    count = np.zeros(n, int)
    last = np.full(n, np.nan)
    logsum = np.zeros(n)
    # a continuous half-cycle lasts less than 2 w0 max(1, K) / (omega - C): a generous horizon
    grow = max(1.0, float(np.max(half_return_gain_vec(alpha, omega, c)))) ** half_cycles
    horizon = (half_cycles + 1) * 4.0 * w0 * grow / float(np.min(omega - c))
    steps = int(math.ceil(horizon / h))
    sgn_prev = np.ones(n)  # s = 0+ at the start: the first half-cycle grows s
    for _ in range(steps):
        sg = np.sign(s)
        sg = np.where(sg == 0, sgn_prev, sg)
        u = alpha * np.sqrt(np.abs(s)) * sg + z
        v0 = rho - u
        a = c * np.sign(v0)  # s'' over the period
        s1 = s + v0 * h + 0.5 * a * h * h
        # a crossing of s = 0 inside the period: the root of s + v0 t + a t^2 / 2 in (0, h]
        cross = ((np.sign(s1) != sg) & (s1 != 0)) | (s1 == 0)  # s is monotone over a period: one root at most
        if cross.any():
            disc = np.sqrt(np.maximum(v0 * v0 - 2.0 * a * s, 0.0))
            with np.errstate(divide="ignore", invalid="ignore"):
                r1 = np.where(a != 0, (-v0 + disc) / a, -s / v0)
                r2 = np.where(a != 0, (-v0 - disc) / a, np.inf)
            r1 = np.where((r1 > 0) & (r1 <= h * (1 + 1e-12)), r1, np.inf)
            r2 = np.where((r2 > 0) & (r2 <= h * (1 + 1e-12)), r2, np.inf)
            t = np.minimum(r1, r2)
            amp = np.abs(v0 + a * np.where(np.isfinite(t), t, 0.0))
            hit = cross & np.isfinite(t) & (amp > 0)
            first = hit & (count >= 1)
            logsum = np.where(first, logsum + np.log(amp / np.where(np.isfinite(last), last, 1.0)), logsum)
            last = np.where(hit, amp, last)
            count = np.where(hit, count + 1, count)
        rho = rho + a * h  # rho' = C sign(s') over the period (s' keeps its sign within it)
        z = z + h * omega * sg
        sgn_prev = np.where(s1 != 0, np.sign(s1), sgn_prev)
        s = s1
        if np.all(count >= half_cycles):
            break
    with np.errstate(invalid="ignore", divide="ignore"):
        gain = np.where(count >= 2, np.exp(logsum / np.maximum(count - 1, 1)), np.nan)
    return SampledReturn(gain, count, h * omega / w0)


def half_return_gain_vec(alpha: float, omega: float, c) -> np.ndarray:
    """`half_return_gain` over an array of C."""
    return np.array([half_return_gain(alpha, omega, float(v)) for v in np.atleast_1d(c)])


def sampled_boundary(alpha: float, omega: float, eta: float, *, rounds: int = 3, points: int = 17) -> float:
    """The measured boundary C*_h of the sampled loop at eta = h omega / w0: where K_h crosses 1.

    A grid of C on (0.5 C*, min(1.5 C*, omega)), then `rounds` grids one step wide about the crossing,
    with linear interpolation of log K_h at the last. As eta -> 0 it tends to C* (the tests show the
    approach).
    """
    cstar = worst_case_boundary(alpha, omega)
    lo, hi = 0.5 * cstar, min(1.5 * cstar, omega * 0.999)
    h = eta / omega  # w0 = 1
    best = cstar
    for _ in range(rounds):
        grid = np.linspace(lo, hi, points)
        g = np.log(sampled_return_gain(alpha, omega, grid, h).gain)
        idx = np.flatnonzero((g[:-1] < 0) & (g[1:] >= 0))
        if idx.size == 0:
            raise ValueError(f"sampled_boundary: K_h does not cross 1 on [{lo:.4g}, {hi:.4g}] at eta = {eta:g}")
        i = int(idx[0])
        best = float(grid[i] - g[i] * (grid[i + 1] - grid[i]) / (g[i + 1] - g[i]))
        step = grid[1] - grid[0]
        lo, hi = max(grid[i] - step, 0.0), min(grid[i + 1] + step, omega * 0.999)
    return best
