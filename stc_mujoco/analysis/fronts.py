"""Pareto fronts of performance against effort over a set of initial states, and how sure they are.

The runs of a gain grid (`study.analyses.effort.EffortRun`: a controller at gains (alpha, omega, c2), or a
linear baseline at its effort knob, from one start) as arrays (`Table`), summarised over a set of starts:
effort (the largest peak |u|, the mean RMS of u - u_ff) and the median of each objective, each law's
Pareto front of the median against the effort, and one law's benefit over another's front at equal
effort with a bootstrap interval over resamples of the starts. Plain numpy; nothing simulates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BOOTSTRAP = 200  # resamples of the starts for the benefit's interval
SEED = 0
EFFORT_POINTS = 25  # efforts (log-spaced over both fronts' common range) where the fronts are compared
OBJECTIVES = {"reach_time": "reach time (s)", "sliding_time": "sliding time (s)", "mse": "MSE (rad²)"}
EFFORTS = {"peak": "peak |u|, largest over the starts (N)", "rms": "RMS of u - u_ff, mean over the starts (N)"}


LAWS = ("smc-st", "bst", "lqr", "linear")  # the laws whose fronts are drawn, in the figure's order
BASELINES = ("lqr", "linear")  # bst's front is compared with each of these too


@dataclass(frozen=True)
class Point:
    """A gain point over the starts: its effort (peak: the largest peak |u|; rms: the mean RMS of u - u_ff) and
    per objective the median, the smallest and largest (None where a run never got there or fell: counted as
    infinitely slow), and the value from the study's own start. alpha, omega and c2 are 0 for a baseline, whose
    gain point is its `knob` (0 for the super-twisting laws: `EffortRun.knob`)."""

    controller: str
    alpha: float
    omega: float
    c2: float
    knob: float
    effort: dict  # "peak" / "rms" -> N
    median: dict  # objective -> median over the starts
    low: dict
    high: dict
    own: dict  # objective -> the value from the study's x(0)


def _value(r, key: str) -> float:
    v = None if r.fell is not None else getattr(r, key)
    return np.inf if v is None else float(v)


@dataclass(frozen=True)
class Table:
    """The runs as arrays, one row per gain point (`keys`: controller, alpha, omega, c2) and one column per start:
    what the fronts and their bootstrap read (a fallen run, or one that never got there, is infinitely slow)."""

    keys: tuple
    starts: tuple
    fell: np.ndarray  # bool
    u_max: np.ndarray
    rms: np.ndarray
    objective: dict  # objective -> array

    @classmethod
    def of(cls, rows, starts) -> Table:
        keys = sorted({_key(r) for r in rows})
        row, col = {k: i for i, k in enumerate(keys)}, {s: j for j, s in enumerate(starts)}
        shape = (len(keys), len(starts))
        fell, u, rms = np.ones(shape, bool), np.full(shape, np.inf), np.full(shape, np.inf)
        obj = {o: np.full(shape, np.inf) for o in OBJECTIVES}
        for r in rows:
            i, j = row[_key(r)], col.get((r.theta0, r.theta_dot0))
            if j is None:
                continue
            fell[i, j] = r.fell is not None
            if not fell[i, j]:
                u[i, j], rms[i, j] = r.u_max, r.rms
            for o in OBJECTIVES:
                obj[o][i, j] = _value(r, o)
        return cls(tuple(keys), tuple(starts), fell, u, rms, obj)

    def summary(self, idx) -> tuple[dict, dict]:
        """(effort -> per gain point, objective -> median per gain point) over the starts `idx` (repeats allowed)."""
        lost = self.fell[:, idx].any(axis=1)
        effort = {
            "peak": np.where(lost, np.inf, self.u_max[:, idx].max(axis=1)),
            "rms": np.where(lost, np.inf, self.rms[:, idx].mean(axis=1)),
        }
        return effort, {o: np.median(v[:, idx], axis=1) for o, v in self.objective.items()}

    def fronts(self, effort: dict, median: dict) -> dict:
        """(effort, objective) -> {law: front} for each law of `LAWS` with gain points: its Pareto front of the
        median objective, [(effort, objective)] by effort."""
        laws = np.array([k[0] for k in self.keys])
        have = [n for n in LAWS if (laws == n).any()]
        out = {}
        for e in EFFORTS:
            for o in OBJECTIVES:
                out[(e, o)] = {}
                for n in have:
                    x, y = effort[e][laws == n], median[o][laws == n]
                    order = np.lexsort((y, x))
                    front, best = [], np.inf
                    for xi, yi in zip(x[order], y[order]):
                        if np.isfinite(xi) and yi < best:
                            front.append((float(xi), float(yi)))
                            best = yi
                    out[(e, o)][n] = front
        return out


def points(table: Table) -> list[Point]:
    """Every gain point over every start: its effort, the median, smallest and largest of each objective, and each
    objective from the study's own start (the first)."""
    effort, median = table.summary(np.arange(len(table.starts)))
    out = []
    for i, (n, a, w, c2, knob) in enumerate(table.keys):
        out.append(
            Point(
                n,
                a,
                w,
                c2,
                knob,
                {e: float(v[i]) for e, v in effort.items()},
                {o: float(v[i]) for o, v in median.items()},
                {o: float(v[i].min()) for o, v in table.objective.items()},
                {o: float(v[i].max()) for o, v in table.objective.items()},
                {o: float(v[i, 0]) for o, v in table.objective.items()},
            )
        )
    return out


def _at(front, effort):
    """The best objective the front reaches with at most `effort` (an array of efforts; inf where none)."""
    xs = np.array([x for x, _ in front])
    ys = np.minimum.accumulate(np.array([y for _, y in front]))
    k = np.searchsorted(xs, effort, side="right") - 1
    return np.where(k >= 0, ys[np.maximum(k, 0)], np.inf)


def benefit(st_front, bst_front) -> float | None:
    """The median over EFFORT_POINTS log-spaced efforts of 1 - bst's front / smc-st's (positive: bst does
    better at that effort), over the efforts both fronts reach; None where they do not overlap."""
    if not st_front or not bst_front:
        return None
    lo = max(st_front[0][0], bst_front[0][0])
    hi = max(st_front[-1][0], bst_front[-1][0])
    if not (lo > 0 and hi >= lo):
        return None
    e = np.geomspace(lo, hi, EFFORT_POINTS)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = 1 - _at(bst_front, e) / _at(st_front, e)
    r = r[np.isfinite(r)]
    return float(np.median(r)) if len(r) else None


def benefits(table: Table, against: tuple[str, ...] = ("smc-st",), law: str = "bst") -> dict:
    """(other, effort, objective) -> (`law`'s benefit over `other`'s front over every start, 5th and 95th
    percentiles over BOOTSTRAP resamples of the starts) for each law of `against`, None where the fronts do not
    overlap (or `other` has no gain point). With the default, `law` = bst against smc-st: c2's benefit. One
    set of resamples serves every `other`."""
    n = len(table.starts)

    def each(fr: dict) -> dict:
        return {(o, *k): benefit(v.get(o, []), v.get(law, [])) for k, v in fr.items() for o in against}

    full = each(table.fronts(*table.summary(np.arange(n))))
    rng = np.random.default_rng(SEED)
    boot = {k: [] for k in full}
    for _ in range(BOOTSTRAP):
        for k, b in each(table.fronts(*table.summary(rng.integers(0, n, n)))).items():
            if b is not None:
                boot[k].append(b)
    return {
        k: None
        if b is None or not boot[k]
        else (b, float(np.percentile(boot[k], 5)), float(np.percentile(boot[k], 95)))
        for k, b in full.items()
    }


def _key(r) -> tuple:
    """A run's gain point: (controller, alpha, omega, c2, knob), 0 for what it does not have."""
    return (r.controller, r.alpha or 0.0, r.omega or 0.0, r.c2 or 0.0, r.knob or 0.0)
