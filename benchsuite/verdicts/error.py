"""The family-wise error rate of a report, held over its comparisons and over the looks at the
data that rounds of seeds take.

Over the looks: a spending function fixed before the first look gives the share of alpha
spent by the information fraction t (the seeds run over the design's most), Lan and DeMets'
O'Brien-Fleming type by default (little early, most at the end) or Pocock's type (evenly);
each look's tests are held to the alpha it spends, the increment. Adding the increments, as
Bonferroni does, ignores that the looks share their seeds: exact group-sequential boundaries
would decide slightly more, with the same error.

Over the comparisons of a look: Holm's step-down on the exact p values. With an equivalence
margin a comparison holds two hypotheses, "no difference" and "a difference of at least
delta", of which at most one can be true: each step divides by the comparisons with a
hypothesis left, not by the hypotheses left (Shaffer 1986).
"""

import math

import scipy.stats

SPENDINGS = ("obrien-fleming", "pocock")


def spent(fraction: float, alpha: float, spending: str = "obrien-fleming") -> float:
    """The alpha spent by information fraction `fraction` (0 to 1)."""
    if fraction <= 0.0:
        return 0.0
    fraction = min(1.0, fraction)
    if spending == "obrien-fleming":
        z = scipy.stats.norm.isf(alpha / 2.0)
        return float(2.0 * scipy.stats.norm.sf(z / math.sqrt(fraction)))
    if spending == "pocock":
        return alpha * math.log(1.0 + (math.e - 1.0) * fraction)
    raise ValueError(f"unknown spending {spending!r} (known: {', '.join(SPENDINGS)})")


def look_alphas(counts: list[int], alpha: float, spending: str = "obrien-fleming") -> list[float]:
    """The alpha each look spends, the looks taken at `counts` seeds out of the last's."""
    most = counts[-1]
    cumulative = [spent(count / most, alpha, spending) for count in counts]
    return [b - a for a, b in zip([0.0, *cumulative], cumulative, strict=False)]


def step_down(p_values: list[list[float]], alpha: float) -> list[list[float]]:
    """Holm's step-down (Shaffer's, for comparisons of two hypotheses): `p_values[i]` holds
    comparison i's p values (one, or two with an equivalence margin); returns their adjusted p
    values, each to be held to `alpha`: rejected where at most alpha."""
    ranked = sorted((p, i, j) for i, ps in enumerate(p_values) for j, p in enumerate(ps))
    left = {i: len(ps) for i, ps in enumerate(p_values)}
    adjusted = [[1.0] * len(ps) for ps in p_values]
    running = 0.0
    for p, i, j in ranked:
        divisor = sum(1 for count in left.values() if count > 0)
        running = max(running, min(1.0, divisor * p))
        adjusted[i][j] = running
        left[i] -= 1
    return adjusted
