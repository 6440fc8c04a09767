"""Paired significance: a policy against a baseline on the same episodes, and intervals over training seeds.

Every policy of a cell plays the same seed bank, so each episode is a pair (policy escaped?, baseline escaped?).
Only the discordant pairs tell them apart: ``b`` episodes that only the policy escaped, ``c`` that only the baseline
did. McNemar's exact test asks whether b and c could be two halves of ``b + c`` fair coin flips (a two-sided
binomial test, scipy's ``binomtest``). A policy is *strictly above* the baseline in a cell when b > c with p < 0.05,
*strictly below* when c > b with p < 0.05, and *tied* otherwise: a tie at 100% is a tie, not a win.

Across training seeds, an aggregate (the mean escape over Table 1) gets a 95% stratified bootstrap interval over the
seeds, rliable's (Agarwal et al. 2021): the runs of each cell are resampled with replacement.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from cep.agents.buffers import numpy_global_state

#: the level of the paired test's verdicts
ALPHA = 0.05
VERDICTS = ("above", "tied", "below")


def mcnemar_exact(b: int, c: int) -> float:
    """McNemar's exact two-sided p for ``b`` and ``c`` discordant pairs (1.0 when there are none)."""
    from scipy.stats import binomtest

    if b + c == 0:
        return 1.0
    return float(binomtest(int(b), int(b + c), 0.5).pvalue)


@dataclass(frozen=True)
class Paired:
    """A policy against a baseline on the same episodes: the discordant pairs, McNemar's exact p, the verdict."""

    episodes: int
    only_policy: int  # b: escaped by the policy, not by the baseline
    only_baseline: int  # c: escaped by the baseline, not by the policy
    p: float
    verdict: str  # above | tied | below (p < ALPHA in the direction of the larger count, else tied)


def paired(policy: Sequence[bool], baseline: Sequence[bool], seeds: Sequence[int] | None = None,
           baseline_seeds: Sequence[int] | None = None) -> Paired:
    """:class:`Paired` of two outcome sequences, episode by episode; ``seeds`` (both or neither) must match, so that
    only paired episodes are compared (ValueError otherwise)."""
    if len(policy) != len(baseline):
        raise ValueError(f"{len(policy)} episodes against {len(baseline)}: a paired test needs the same episodes")
    if (seeds is None) != (baseline_seeds is None) or (seeds is not None and list(seeds) != list(baseline_seeds)):
        raise ValueError("the two policies played different seeds: their episodes are not pairs")
    ours, theirs = np.asarray(policy, dtype=bool), np.asarray(baseline, dtype=bool)
    b, c = int((ours & ~theirs).sum()), int((~ours & theirs).sum())
    p = mcnemar_exact(b, c)
    verdict = "tied" if p >= ALPHA or b == c else ("above" if b > c else "below")
    return Paired(len(ours), b, c, p, verdict)


def seed_interval(scores: np.ndarray, reps: int = 10_000, seed: int = 0) -> tuple[float, float, float]:
    """(mean, low, high): the mean over every seed and cell of a (seeds, cells) score matrix, with rliable's 95%
    stratified bootstrap interval: the seeds (runs) resampled within each cell (stratum), so it is an interval over
    runs and cells, not over the seeds' means (one seed: the interval is the point)."""
    from cep.sim.extras import require

    require("rliable", "the headline's interval (rliable's stratified bootstrap)")
    from rliable import library as rly
    from rliable import metrics

    scores = np.asarray(scores, dtype=float)
    if scores.ndim != 2 or scores.shape[0] == 0:
        raise ValueError(f"a (seeds, cells) matrix is needed, got shape {scores.shape}")
    point = float(metrics.aggregate_mean(scores))
    if scores.shape[0] == 1:
        return point, point, point
    # rliable's bootstrap draws from NumPy's global generator: a generator of our own there, so the interval repeats
    with numpy_global_state(np.random.RandomState(seed)):
        _, intervals = rly.get_interval_estimates({"x": scores}, lambda x: np.array([metrics.aggregate_mean(x)]),
                                                  reps=reps)
    low, high = intervals["x"][:, 0]
    return point, float(low), float(high)
