"""The paired test and the interval over seeds, against values computed by hand."""

from math import comb

import numpy as np
import pytest

from cep.analysis.significance import mcnemar_exact, paired, seed_interval


@pytest.mark.parametrize("b, c", [(0, 5), (2, 10), (7, 7), (1, 0), (30, 12)])
def test_mcnemars_exact_p_is_the_two_sided_binomial_tail(b, c):
    n, k = b + c, min(b, c)
    tail = sum(comb(n, i) for i in range(k + 1)) / 2**n
    assert mcnemar_exact(b, c) == pytest.approx(min(1.0, 2 * tail), rel=1e-12)


def test_no_discordant_pair_is_no_evidence():
    assert mcnemar_exact(0, 0) == 1.0
    result = paired([True] * 10, [True] * 10)
    assert (result.only_policy, result.only_baseline, result.p, result.verdict) == (0, 0, 1.0, "tied")


def test_the_verdicts_need_p_below_005_in_the_direction_of_the_larger_count():
    above = paired([True] * 6 + [False] * 4, [False] * 6 + [False] * 4)  # b = 6, c = 0: p = 2 / 64
    assert (above.only_policy, above.only_baseline, above.verdict) == (6, 0, "above") and above.p == 2 / 64
    five = paired([True] * 5, [False] * 5)  # p = 2 / 32 = 0.0625: not enough
    assert five.verdict == "tied"
    below = paired([False] * 6, [True] * 6)
    assert below.verdict == "below" and below.episodes == 6


def test_only_paired_episodes_are_compared():
    with pytest.raises(ValueError, match="different seeds"):
        paired([True, False], [True, True], seeds=[1, 2], baseline_seeds=[1, 3])
    with pytest.raises(ValueError, match="2 episodes against 3"):
        paired([True, False], [True, True, False])
    assert paired([True, False], [False, False], seeds=[4, 5], baseline_seeds=[4, 5]).only_policy == 1


def test_the_interval_over_seeds_holds_the_mean_and_repeats():
    scores = np.array([[90.0, 92.0, 80.0], [95.0, 99.0, 70.0], [85.0, 93.0, 75.0]])
    mean, low, high = seed_interval(scores, reps=2000)
    assert mean == pytest.approx(scores.mean()) and low < mean < high
    # each cell's seeds are resampled (stratified): the bounds lie within the cells' lowest and highest seeds
    assert scores.min(axis=0).mean() <= low and high <= scores.max(axis=0).mean()
    assert seed_interval(scores, reps=2000) == (mean, low, high)
    state = np.random.get_state()[1].copy()
    seed_interval(scores, reps=200)
    assert np.array_equal(np.random.get_state()[1], state)  # NumPy's global generator is left as it was
    assert seed_interval(scores[:1]) == (pytest.approx(scores[0].mean()),) * 3
    with pytest.raises(ValueError, match="a \\(seeds, cells\\) matrix"):
        seed_interval(np.array([1.0, 2.0]))
