"""Equal effort (report 6.5): is backstepping's c2 s just more gain, does it surge less, and what is it for?

The rules read `study.analyses.effort`'s findings: c2's benefit at equal effort with its bootstrap
interval over the initial states (`beyond_front`), and bst's against each linear baseline's front by the
same rule (`beyond_front(..., against="lqr")`), the force at the start and after the reaching
phase (`less_surge`, `less_surge_after_reaching`), and the mass-mismatch runs against the linear
term's bound of the generalized super-twisting (`linear_term`).
"""

from __future__ import annotations

from stc_mujoco.analysis.verdicts.outcome import Outcome, Verdict
from stc_mujoco.outputs.textio import num

FRONT_MARGIN = 0.05  # beyond / on / behind a front: better or worse than it by more than this fraction
CLAIMS = {
    "bst-beyond-front": "backstepping's c2 s term buys more than more gain: over the same alpha x omega grid, "
    "bst's Pareto front (c2 > 0) lies beyond super-twisting's at equal effort",
    "bst-beyond-lqr": "the nonlinear law buys more than a linear one: at equal effort, bst's Pareto front (every "
    "alpha, omega, c2) lies beyond lqr's (over its control weight r)",
    "bst-beyond-linear": "the nonlinear law buys more than a linear one: at equal effort, bst's Pareto front lies "
    "beyond that of the linear law on the same surface (over its reaching pole k/phi)",
    "bst-less-surge": "backstepping super-twisting has less surge than super-twisting SMC (Fig. 8 text), read as "
    "peak |u| from the paper's x(0)",
    "bst-less-surge-after-reaching": "backstepping super-twisting surges less than super-twisting SMC once the "
    "reaching kick is past: max |u - u_ff| after s first changes sign",
    "bst-c2-mismatch": "c2 s is the linear term of the generalized super-twisting: it dominates the perturbations a "
    "mismatched model leaves, which grow linearly with the tracking state, so bst tracks wherever c2 >= "
    "max(c1 (1/g - 1), kappa / (g c1)), and more plants the larger c2",
}


def position(lo: float | None, hi: float | None, *, margin: float = FRONT_MARGIN) -> str:
    """Where bst's front lies against smc-st's from the interval [lo, hi] of c2's benefit (1 - bst/smc-st):
    "beyond" when all of it exceeds the margin, "behind" when all of it is below -margin, else "on"
    (within the margin, or not resolved); "outside" without an interval."""
    if lo is None or hi is None:
        return "outside"
    if lo > margin:
        return "beyond"
    if hi < -margin:
        return "behind"
    return "on"


def beyond_front(benefits: dict, *, starts: int, margin: float = FRONT_MARGIN, against: str = "smc-st") -> Verdict:
    """`benefits[(effort, objective)]` = (bst's benefit over `against`'s front over every start, 5th, 95th
    percentile over bootstrap resamples of the starts) or None where the fronts do not overlap: confirmed when
    bst's front lies beyond the other's for most pairs (against smc-st: c2's benefit, bst-beyond-front; against
    a baseline: bst-beyond-lqr or bst-beyond-linear)."""
    crit = (
        f"bst's front beyond {against}'s by more than {margin:.0%} (the whole 90 % bootstrap interval of "
        f"1 - bst/{against} over the {starts} initial states above {margin:.0%}) for most pairs of effort and objective"
    )
    key = "bst-beyond-front" if against == "smc-st" else f"bst-beyond-{against}"
    pos = {k: position(*(v[1:] if v else (None, None)), margin=margin) for k, v in benefits.items()}
    comp = {k: p for k, p in pos.items() if p != "outside"}
    if not comp:
        return Verdict(key, CLAIMS[key], crit, Outcome.NOT_COMPARABLE, "the fronts do not overlap in effort")
    count = {w: sum(1 for p in comp.values() if p == w) for w in ("beyond", "on", "behind")}
    parts = [
        f"{obj} at equal {eff}: {benefits[(eff, obj)][0]:+.1%} ({benefits[(eff, obj)][1]:+.1%} to "
        f"{benefits[(eff, obj)][2]:+.1%}, {p})"
        for (eff, obj), p in comp.items()
    ]
    ev = f"{count['beyond']} beyond, {count['on']} on, {count['behind']} behind of {len(comp)}; " + "; ".join(parts)
    return Verdict(key, CLAIMS[key], crit, Outcome.of(count["beyond"] * 2 > len(comp)), ev)


def less_surge(
    u_bst: float | None, u_st: float | None, *, u0_st: float | None = None, kick=None, prediction=""
) -> Verdict:
    """Is bst's peak |u| below smc-st's from the paper's x(0)? `u0_st`: smc-st's u(0) (N); `kick`: (measured
    u_bst(0) - u_st(0), predicted c2 s(0)/b(theta(0))) in N. Where smc-st peaks at t = 0 and the kick has
    the sign of its u(0), more surge follows for any c2 > 0: the verdict is then a consistency check."""
    key = "bst-less-surge"
    crit = "peak |u| over the run of bst below smc-st's, from the paper's x(0) at the study's gains"
    if u_bst is None or u_st is None:
        return Verdict(key, CLAIMS[key], crit, Outcome.NOT_COMPARABLE, "bst or smc-st not run or fell", prediction)
    ev = f"peak |u|: bst {num(u_bst)} N, smc-st {num(u_st)} N (×{u_bst / u_st:.3g})"
    why = ""
    if kick is not None and u0_st is not None:
        measured, predicted = kick
        ev += f"; u(0) of bst - u(0) of smc-st = {num(measured)} N"
        if abs(u0_st) >= u_st * (1 - 1e-9) and predicted * u0_st > 0:
            why = (
                f"at t = 0 the two laws differ by c2 s(0)/b(θ(0)) = {num(predicted)} N (s in bst's convention), of the sign of smc-st's u(0) "
                f"= {num(u0_st)} N, its peak: from this x(0) any c2 > 0 raises the peak by c2 |s(0)|/b(θ(0))"
            )
    return Verdict(key, CLAIMS[key], crit, Outcome.of(u_bst < u_st), ev, prediction, why)


def less_surge_after_reaching(pairs: dict, *, margin: float = FRONT_MARGIN) -> Verdict:
    """`pairs[start]` = (smc-st's, bst's max |u - u_ff| after s first changes sign, N; None: fell or never):
    confirmed when bst's is lower by more than the margin at most starts."""
    key = "bst-less-surge-after-reaching"
    crit = (
        f"at the study's gains, bst's max |u - u_ff| after s first changes sign lower than smc-st's by more than "
        f"{margin:.0%} from most initial states"
    )
    both = {k: v for k, v in pairs.items() if v[0] is not None and v[1] is not None}
    if not both:
        return Verdict(
            key, CLAIMS[key], crit, Outcome.NOT_COMPARABLE, "smc-st or bst not run, fell, or never reached s = 0"
        )
    lower = [k for k, (a, b) in both.items() if b < a * (1 - margin)]
    st, bs = sorted(a for a, _ in both.values()), sorted(b for _, b in both.values())
    ev = (
        f"lower from {len(lower)} of {len(both)} starts; smc-st {num(st[0])}-{num(st[-1])} N, bst "
        f"{num(bs[0])}-{num(bs[-1])} N"
    )
    return Verdict(key, CLAIMS[key], crit, Outcome.of(len(lower) * 2 > len(both)), ev)


def linear_term(rows, *, prediction: str = "") -> Verdict:
    """`rows`: the mismatch runs, each with `c2`, `bound` (`backstepping.linear_term_bound`),
    `tracks` (bool) and a `plant` label: every run with c2 >= its bound tracks, and the number of plants bst
    tracks does not fall as c2 grows."""
    key = "bst-c2-mismatch"
    crit = (
        "every mismatched plant tracks where c2 >= max(c1 (1/g - 1), kappa / (g c1)), and the plants tracked never "
        "fewer at a larger c2"
    )
    if not rows:
        return Verdict(key, CLAIMS[key], crit, Outcome.NOT_RUN, "bst not run on the mismatched plants", prediction)
    c2s = sorted({r.c2 for r in rows})
    plants = sorted({r.plant for r in rows})
    count = {c: sum(1 for r in rows if r.c2 == c and r.tracks) for c in c2s}
    above = [r for r in rows if r.c2 >= r.bound]
    missed = [r for r in above if not r.tracks]
    drops = [b for a, b in zip(c2s, c2s[1:]) if count[b] < count[a]]
    ev = "plants tracked: " + ", ".join(f"{count[c]} of {len(plants)} at c2 = {c:g}" for c in c2s)
    ev += f"; {len(above) - len(missed)} of {len(above)} runs with c2 >= the bound track"
    least = {}
    for r in rows:
        if r.tracks and r.bound > 0:
            least[r.plant] = min(least.get(r.plant, r.c2), r.c2)
    ratios = [least[p] / next(r.bound for r in rows if r.plant == p) for p in least]
    if ratios:
        ev += f"; the smallest c2 of the grid that tracks is ×{min(ratios):.2g}-×{max(ratios):.2g} of the bound"
    if missed:
        ev += "; not tracking above the bound: " + ", ".join(f"{r.plant} at c2 = {r.c2:g}" for r in missed[:4])
    if drops:
        ev += "; fewer plants at c2 = " + ", ".join(f"{c:g}" for c in drops)
    return Verdict(key, CLAIMS[key], crit, Outcome.of(not missed and not drops), ev, prediction)
