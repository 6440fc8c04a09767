import math

import numpy as np
import pytest

from cep.sim import checks
from cep.sim.checks import ParameterError


def test_a_parameter_error_names_the_parameter_the_value_and_the_range():
    with pytest.raises(ParameterError) as err:
        checks.number("dt", -0.1, low=0.0, low_open=True)
    assert str(err.value) == "dt=-0.1: must be a finite number > 0"
    assert (err.value.name, err.value.value) == ("dt", -0.1) and isinstance(err.value, ValueError)


@pytest.mark.parametrize("value", [math.nan, math.inf, True, "1", None])
def test_numbers_are_finite_reals_and_not_bools(value):
    with pytest.raises(ParameterError, match="must be a finite number"):
        checks.number("x", value)


def test_numbers_accept_integers_and_numpy_scalars_and_return_floats():
    assert checks.number("x", 3) == 3.0 and isinstance(checks.number("x", 3), float)
    assert checks.number("x", np.float32(0.5), low=0.0, high=1.0) == 0.5
    assert checks.positive("x", np.int64(2)) == 2.0


def test_bounds_open_and_closed():
    assert checks.number("x", 0.0, low=0.0) == 0.0
    with pytest.raises(ParameterError, match=r"in \(0, 1\]"):
        checks.number("x", 0.0, low=0.0, high=1.0, low_open=True)
    with pytest.raises(ParameterError, match="<= 5"):
        checks.number("x", 6, high=5)


def test_integers_refuse_floats_and_bools():
    assert checks.integer("n", np.int32(4), low=1) == 4
    for bad in (2.0, True, "3"):
        with pytest.raises(ParameterError, match="must be an integer"):
            checks.integer("n", bad)
    with pytest.raises(ParameterError, match=r"n=11: must be an integer in \[1, 10\]"):
        checks.integer("n", 11, low=1, high=10)


def test_choice_lists_the_options():
    assert checks.choice("mode", "a", ("a", "b")) == "a"
    with pytest.raises(ParameterError, match="mode='c': must be one of a, b"):
        checks.choice("mode", "c", ("a", "b"))
