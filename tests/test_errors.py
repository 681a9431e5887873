"""Error messages name the input, its value and the accepted range."""

import math

import pytest

from cvt_fmu.dynamic import Port
from cvt_fmu.errors import InputError, ParameterError, check_range


def test_check_range_accepts_values_inside_and_returns_floats():
    assert check_range("mu0", 1) == 1.0
    assert check_range("b", 0.5, low=0.0, low_inclusive=False) == 0.5


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf])
def test_check_range_message(bad):
    with pytest.raises(ParameterError) as info:
        check_range("mu0", bad, low=0.0, high=2.0)
    assert str(info.value).startswith(f"mu0 = {bad!r} is outside the accepted range [0, 2]")


def test_open_bounds_are_shown_as_such():
    with pytest.raises(ParameterError, match=r"range \(0, inf\) m/s"):
        check_range("b_m_s", 0.0, low=0.0, low_inclusive=False, unit="m/s")


def test_non_numbers_are_named():
    with pytest.raises(ParameterError, match="k_N_m = 'stiff' is not a number"):
        check_range("k_N_m", "stiff")


def test_port_check_refuses_non_finite_and_out_of_range():
    port = Port("F_s", "N", "secondary clamping force", low=0.0, high=1e5)
    assert port.check(2e4) == 2e4
    for bad in (-1.0, math.nan, -math.inf, 1e9):
        with pytest.raises(InputError, match=r"^F_s = .* N is outside the accepted range"):
            port.check(bad)


@pytest.mark.parametrize(("value", "low", "high", "shown"), [
    (math.inf, 0.0, math.inf, "[0, inf)"),
    (-math.inf, -math.inf, 5.0, "(-inf, 5]"),
    (math.inf, -math.inf, math.inf, "(-inf, inf)"),
])
def test_an_infinite_value_is_outside_a_range_open_at_infinity(value, low, high, shown):
    """The message says the infinite bound is open, so the check must refuse it too."""
    with pytest.raises(ParameterError) as info:
        check_range("x", value, low=low, high=high)
    assert str(info.value) == f"x = {value!r} is outside the accepted range {shown}"


def test_a_finite_value_at_a_closed_bound_is_accepted():
    assert check_range("x", 0.0, low=0.0) == 0.0
    assert check_range("x", 1e308, low=0.0) == 1e308
