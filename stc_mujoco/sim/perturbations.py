"""What happens between the plant and the controller, drawn reproducibly: noise and disturbances.

Every run has its own seeded generators (`generators`): stream 0 draws the sensor noise,
stream 1 the white disturbance, so adding one perturbation never changes the draws of the
other, and a run gives the same numbers whatever batch it is in.

One disturbance depends on the state: `worst`, the worst admissible perturbation of
super-twisting (docs/theory.md section 1). It draws nothing; both engines and the plain loop
evaluate `worst_step` on the true state each control period (`Worst` for numpy, the same
function compiled in `sim.native`).
"""

from __future__ import annotations

import math

import numpy as np

from stc_mujoco.config import ParameterError
from stc_mujoco.control import laws
from stc_mujoco.control.controllers import Controller


def generators(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """(noise, disturbance) generators of a run with `seed`."""
    return tuple(np.random.default_rng([seed, stream]) for stream in (0, 1))


def disturbance(runs, t: np.ndarray, rngs) -> np.ndarray | None:
    """Disturbance force (N) of every run at the sample times t (K,): shape (B, K), or None."""
    kinds = [r.perturbation.disturbance.kind for r in runs]
    if all(k in ("none", "worst") for k in kinds):  # worst depends on the state: `Worst` adds it in the loop
        return None
    out = np.zeros((len(runs), len(t)))
    for i, r in enumerate(runs):
        d = r.perturbation.disturbance
        a = d.amplitude
        if d.kind == "constant":
            out[i] = a
        elif d.kind == "step":
            out[i] = np.where(t >= d.t0 - 1e-12, a, 0.0)
        elif d.kind == "sine":
            out[i] = a * np.sin(2.0 * math.pi * d.frequency * t)
        elif d.kind == "impulse":
            out[i] = np.where((t >= d.t0 - 1e-12) & (t < d.t0 + d.duration - 1e-12), a, 0.0)
        elif d.kind == "white":
            out[i] = a * rngs[i][1].standard_normal(len(t))
    return out


def noise(runs, K: int, rngs) -> np.ndarray | None:
    """Sensor noise on (theta, theta_dot) for K samples: shape (B, K, 2), or None."""
    sig = np.array([[r.perturbation.noise.theta, r.perturbation.noise.theta_dot] for r in runs])
    if not sig.any():
        return None
    out = np.zeros((len(runs), K, 2))
    for i in np.flatnonzero(sig.any(axis=1)):
        out[i] = rngs[i][0].standard_normal((K, 2)) * sig[i]
    return out


class Sensor:
    """What the controller measures of (theta, theta_dot) for a batch of runs.

    The true state plus the run's Gaussian noise (`noise`); with `perturbation.encoder_counts`
    the angle is quantized to multiples of 2 pi / counts (what a hinge encoder reads), and the
    rate is the backward difference of two measured angles over the control period (0 at the
    first sample, which has none before it) unless `perturbation.rate_from` is `exact`.
    """

    def __init__(self, runs, control_dt: float):
        counts = [r.perturbation.encoder_counts for r in runs]
        self.quantum = np.array([2.0 * math.pi / c if c else 0.0 for c in counts])
        self.differenced = np.array([bool(c) and r.perturbation.rate_from == "encoder" for c, r in zip(counts, runs)])
        self.active = bool(self.quantum.any())
        self.dt = control_dt
        self.previous = np.full(len(runs), np.nan)  # the last measured angle of each run

    def measure(self, rows: slice, theta, theta_dot):
        """(angle, rate) measured for the batch rows `rows` from the noisy true values (arrays or 0-d)."""
        if not self.active:
            return theta, theta_dot
        q = self.quantum[rows]
        angle = np.where(q > 0, np.round(theta / np.where(q > 0, q, 1.0)) * q, theta)
        before = self.previous[rows]
        rate = np.where(np.isnan(before), 0.0, (angle - before) / self.dt)
        rate = np.where(self.differenced[rows], rate, theta_dot)
        self.previous[rows] = angle
        if np.ndim(theta) == 0:
            return angle[0], rate[0]
        return angle, rate


# --- the worst case of super-twisting, read from the state ------------------------------------


def worst_step(law, th, thd, x, v, xd, xd_dot, s_prev, rho, bound, dt, g, c):
    """(force on the cart N, s, rho) of the `worst` disturbance at one control sample.

    The worst perturbation of super-twisting with |rho'| <= C is rho' = C sign(s') (docs/theory.md
    section 1), rho entering the controller's own s' as a matched term. Here s = `laws.surface` of
    the true state (th, thd, cart x, v) in the law's convention; its slope over the last control
    period decides the sign, rho_k = rho_(k-1) + C dt sign(s_k - s_(k-1)) (no change at the first
    sample, where s_prev is NaN), and rho_k is held over the period as the force
    F = sigma rho_k / b(th), b = cos / den of the controller's model `c` and sigma = ds/dtheta' (+1
    for e = x1 - x_d, -1 for backstepping's e1 = x_d - x1), so that the plant's s' gains exactly rho
    where the model is the plant. Written, like `laws.force`, for numpy arrays of states (one
    controller's runs: `g` and `c` its gains and model rows) and for numba scalars, with the same
    operations in both.
    """
    s = laws.surface(law, th, thd, x, v, xd, xd_dot, g)
    sigma = laws.surface(law, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, g) - laws.surface(law, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, g)
    slope = s - s_prev
    rho = rho + (bound * dt) * (1.0 * (slope > 0) - 1.0 * (slope < 0))  # a NaN slope (no previous s) moves nothing
    cos = np.cos(th)
    den = c[laws.MA] - c[laws.MML] * (cos * cos)
    return sigma * rho * den / cos, s, rho


class Worst:
    """The `worst` disturbance of a batch for the numpy engine: per run its bound C (0: another kind),
    its controller's law, gains and model, and its memory (rho, the last s).

    A run of kind `worst` needs a built-in controller with a sliding variable (`control.registry.worst_error`);
    anything else is a ParameterError naming the field.
    """

    def __init__(self, controller, runs, dt: float):
        B = len(runs)
        self.dt = dt
        self.bound = np.array(
            [r.perturbation.disturbance.lipschitz if r.perturbation.disturbance.kind == "worst" else 0.0 for r in runs]
        )
        self.active = bool(self.bound.any())
        self.rho = np.zeros(B)
        self.s_prev = np.full(B, np.nan)
        self.code = np.full(B, -1)
        self.gains = np.zeros((B, laws.NGAINS))
        self.model = np.zeros((B, 3))
        for i in np.flatnonzero(self.bound > 0):
            m = controller.member(int(i))
            if not isinstance(m, Controller) or not m.has_surface:
                raise ParameterError(
                    "perturbation.disturbance.kind",
                    f"worst reads the controller's sliding variable, and {m.name} has none the engine reads",
                    value="worst",
                )
            self.code[i] = m.code
            self.gains[i], self.model[i] = m.packed

    def force(self, rows: slice, th, thd, x, v, xd, xd_dot) -> np.ndarray:
        """The force (N) of every run of `rows` at this sample from its true state (arrays of the rows),
        0 for the runs of another kind; advances their memory."""
        idx = np.arange(rows.start, rows.stop)
        out = np.zeros(len(idx))
        on = self.bound[idx] > 0
        # one call per controller (its law, gains and model: scalars, as `laws.surface` reads them)
        keys = np.concatenate([self.code[idx, None], self.gains[idx], self.model[idx]], axis=1)
        for key in np.unique(keys[on], axis=0):
            pick = on & np.all(keys == key, axis=1)
            i = idx[pick]
            j = int(i[0])
            f, self.s_prev[i], self.rho[i] = worst_step(
                int(self.code[j]),
                th[pick],
                thd[pick],
                x[pick],
                v[pick],
                xd,
                xd_dot,
                self.s_prev[i],
                self.rho[i],
                self.bound[i],
                self.dt,
                self.gains[j],
                self.model[j],
            )
            out[pick] = f
        return out
