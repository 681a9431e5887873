"""The project's small exception hierarchy.

Every message names the offending input, its value and the accepted range, so that
a CLI can print it as one line and an FMU can pass it to the host's logger.
"""


class CvtFmuError(Exception):
    """Base class of every error the project raises on purpose."""


class ParameterError(CvtFmuError, ValueError):
    """A model parameter (or a preset name) is outside its accepted range."""


class InputError(CvtFmuError, ValueError):
    """A model input at run time (torque, speed, force) is non-finite or out of range."""


class CosimulationError(CvtFmuError, RuntimeError):
    """A co-simulation could not go on (an FMU refused a step, a status was not OK)."""


def check_range(
    name: str,
    value: float,
    *,
    low: float = float("-inf"),
    high: float = float("inf"),
    low_inclusive: bool = True,
    high_inclusive: bool = True,
    unit: str = "",
    error: type[CvtFmuError] = ParameterError,
) -> float:
    """Return ``value`` as a float, or raise ``error`` naming it and the accepted range.

    NaN is always rejected. The message reads like
    ``mu0 = -0.1 is outside the accepted range [0, inf)``.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise error(f"{name} = {value!r} is not a number") from None
    ok_low = x >= low if low_inclusive else x > low
    ok_high = x <= high if high_inclusive else x < high
    # an infinite bound is never attained: +-inf is outside [0, inf) as the message says
    if x != x or x in (float("inf"), float("-inf")) or not (ok_low and ok_high):
        lb = "[" if low_inclusive and low != float("-inf") else "("
        hb = "]" if high_inclusive and high != float("inf") else ")"
        u = f" {unit}" if unit else ""
        raise error(
            f"{name} = {value!r}{u} is outside the accepted range "
            f"{lb}{_fmt(low)}, {_fmt(high)}{hb}{u}"
        )
    return x


def _fmt(x: float) -> str:
    if x == float("inf"):
        return "inf"
    if x == float("-inf"):
        return "-inf"
    return f"{x:g}"
