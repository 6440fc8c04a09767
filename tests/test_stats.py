import math

import numpy as np
import pytest

from cep.runs.stats import moving_average, wilson_interval

Z = 1.959964


def test_wilson_interval_by_hand():
    lo, hi = wilson_interval(8, 10)
    centre = (0.8 + Z * Z / 20) / (1 + Z * Z / 10)
    half = Z * math.sqrt(0.8 * 0.2 / 10 + Z * Z / 400) / (1 + Z * Z / 10)
    assert (lo, hi) == pytest.approx((centre - half, centre + half))
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0) and wilson_interval(0, 10)[0] == pytest.approx(0.0)
    assert wilson_interval(10, 10)[0] == pytest.approx(10 / (10 + Z * Z))  # p = 1: lower bound n / (n + z^2)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_moving_average_is_a_trailing_mean_shorter_at_the_start():
    np.testing.assert_allclose(moving_average([1, 2, 3, 4, 5], 2), [1, 1.5, 2.5, 3.5, 4.5])
    np.testing.assert_allclose(moving_average([3.0, 0.0, 3.0], 10), [3.0, 1.5, 2.0])
