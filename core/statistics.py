"""Paired statistics of two experiments run over the same seeds.

For one metric measured in experiment A (``before``) and B (``after``) on the
same seeds, :func:`paired_comparison` gives each side's mean ± sample
standard deviation, the wins / losses / ties of B (a *win* is a seed where B
is better, i.e. lower for a metric where lower is better), the median of the
paired differences and the two-sided Wilcoxon signed-rank p-value
(``scipy.stats.wilcoxon``, zero differences dropped; 1.0 when every pair is
a tie). :func:`saturated` flags a metric pinned at a cap of the generator in
more than half of the runs: such a metric cannot tell two experiments apart.
:func:`judge` states a claim from the comparisons of its primary metrics.
"""

from __future__ import annotations

import math
import statistics as _stats
from dataclasses import asdict, dataclass

import numpy as np

#: Differences at most this large (absolute) are ties.
TIE_TOLERANCE = 1e-9

#: Significance level of the verdict.
ALPHA = 0.05


def summarise(values) -> dict:
    """Mean, sample standard deviation (n − 1), min, max and count of the defined values."""
    defined = [float(value) for value in values if value is not None]
    if not defined:
        return {"mean": None, "std": None, "min": None, "max": None, "count": 0}
    return {
        "mean": _stats.fmean(defined),
        "std": _stats.stdev(defined) if len(defined) > 1 else 0.0,
        "min": min(defined),
        "max": max(defined),
        "count": len(defined),
    }


@dataclass(frozen=True)
class PairedComparison:
    """One metric, experiment A vs B over the same seeds.

    Attributes:
        metric: Metric name.
        n: Number of pairs.
        mean_before: Mean in A.
        sd_before: Sample standard deviation in A.
        mean_after: Mean in B.
        sd_after: Sample standard deviation in B.
        wins: Seeds where B is better than A.
        losses: Seeds where B is worse.
        ties: Seeds with equal values (within :data:`TIE_TOLERANCE`).
        median_difference: Median of ``after − before``.
        p_value: Two-sided Wilcoxon signed-rank p-value (1.0 when all ties).
        lower_is_better: Direction of "better".
    """

    metric: str
    n: int
    mean_before: float
    sd_before: float
    mean_after: float
    sd_after: float
    wins: int
    losses: int
    ties: int
    median_difference: float
    p_value: float
    lower_is_better: bool = True

    @property
    def improves(self) -> bool:
        """B better than A: more wins than losses and a significant Wilcoxon test."""
        return self.wins > self.losses and self.p_value < ALPHA

    def as_dict(self) -> dict:
        """JSON-ready fields plus ``improves``."""
        return {**asdict(self), "improves": self.improves}


def wilcoxon_p(before, after) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired samples (zeros dropped; 1.0 if all tie)."""
    from scipy.stats import wilcoxon

    difference = np.asarray(after, dtype=float) - np.asarray(before, dtype=float)
    difference = difference[np.abs(difference) > TIE_TOLERANCE]
    if len(difference) == 0:
        return 1.0
    return float(wilcoxon(difference, zero_method="wilcox", alternative="two-sided").pvalue)


def paired_comparison(metric: str, before, after, lower_is_better: bool = True) -> PairedComparison:
    """Compare one metric of A (``before``) and B (``after``), seed by seed.

    Args:
        metric: Name.
        before: Values in A, one per seed.
        after: Values in B, same seeds in the same order.
        lower_is_better: Whether a lower value is a win.

    Raises:
        ValueError: Different lengths or no pair.
    """
    a = np.asarray(before, dtype=float)
    b = np.asarray(after, dtype=float)
    if a.shape != b.shape or a.ndim != 1 or len(a) == 0:
        raise ValueError(f"paired samples need equal non-empty lengths, got {a.shape} and {b.shape}")
    difference = b - a
    sign = -1.0 if lower_is_better else 1.0
    better = sign * difference

    def sd(x: np.ndarray) -> float:
        return float(np.std(x, ddof=1)) if len(x) > 1 else 0.0

    return PairedComparison(
        metric=metric, n=len(a), mean_before=float(np.mean(a)), sd_before=sd(a),
        mean_after=float(np.mean(b)), sd_after=sd(b),
        wins=int(np.sum(better > TIE_TOLERANCE)), losses=int(np.sum(better < -TIE_TOLERANCE)),
        ties=int(np.sum(np.abs(difference) <= TIE_TOLERANCE)),
        median_difference=float(np.median(difference)), p_value=wilcoxon_p(a, b),
        lower_is_better=lower_is_better)


def saturated(values, cap: float, share: float = 0.5, tolerance: float = 1e-3) -> bool:
    """Whether more than ``share`` of the values sit at ``cap`` (within ``tolerance`` relative).

    A metric bounded by a limit of the generator that it reaches in most runs
    measures the limit, not the walk.
    """
    values = np.asarray([v for v in values if v is not None], dtype=float)
    if len(values) == 0 or not math.isfinite(cap):
        return False
    at_cap = np.abs(values - cap) <= tolerance * max(abs(cap), 1e-12)
    return bool(np.mean(at_cap) > share)


def _number(value: float) -> str:
    return f"{value:.2f}" if abs(value) >= 0.1 or value == 0.0 else f"{value:.3f}"


def describe(comparison: PairedComparison, unit: str = "") -> str:
    """``name a → b unit (wins/losses of n, p = …)``."""
    c = comparison
    suffix = f" {unit}" if unit else ""
    return (f"{c.metric} {_number(c.mean_before)} → {_number(c.mean_after)}{suffix} "
            f"(better in {c.wins}/{c.n}, worse in {c.losses}, Wilcoxon p = {c.p_value:.2g})")


def judge(claim: str, comparisons: list[PairedComparison], units: dict[str, str] | None = None) -> dict:
    """The verdict on a claim from the comparisons of its primary metrics.

    The claim *holds* when B improves every primary metric (more wins than
    losses and p < :data:`ALPHA`), *partly holds* when it improves some and
    worsens none significantly, and *does not hold* otherwise.

    Returns:
        ``{"verdict": "holds" | "partly holds" | "does not hold", "sentence": str,
        "alpha": float}``; the sentence names every number it rests on.
    """
    units = units or {}
    improved = [c for c in comparisons if c.improves]
    worse = [c for c in comparisons if c.losses > c.wins and c.p_value < ALPHA]
    if comparisons and len(improved) == len(comparisons):
        verdict = "holds"
    elif improved and not worse:
        verdict = "partly holds"
    else:
        verdict = "does not hold"
    details = "; ".join(describe(c, units.get(c.metric, "")) for c in comparisons)
    sentence = f"{claim}: **{verdict}** (α = {ALPHA}): {details}."
    return {"verdict": verdict, "sentence": sentence, "alpha": ALPHA}
