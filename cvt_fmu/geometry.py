r"""Geometry of an open belt or chain drive: wrap angles, pitch length, running radii.

Two pulleys at centre distance ``a``: the primary (the driver), on which the belt runs
at radius ``r_p``, and the secondary (the driven), radius ``r_s``; the geometric ratio
is ``i = r_s / r_p``. The free strands are straight and leave the pulleys at the angle
``eps`` to the normal of the line of centres (Srivastava's 3.2.1, eqs. 10 and 11 with
the strand curvature ``phi = 0``):

.. math::

    \sin\varepsilon = \frac{r_s - r_p}{a}, \qquad
    \alpha_p = \pi - 2\varepsilon, \quad \alpha_s = \pi + 2\varepsilon        \qquad (11)

    L = \alpha_p r_p + \alpha_s r_s + 2 a \cos\varepsilon                    \qquad (10)

``dL/dt = alpha_p r_p_dot + alpha_s r_s_dot`` exactly (eq. 31): the rates of the wrap
angles cancel that of the free strands. At a ratio ``i`` the length fixes ``r_p``
(:func:`primary_radius_m`).

Every function is plain scalar float math marked with numba's ``register_jitable``:
called from Python it runs as the Python it reads as; called from a numba kernel
(``variator_kernels``, ``belt_variator``, ``controller``) it is compiled into that
kernel. Each relation is written once, and ``tests/test_geometry.py`` holds the two
executions equal to the last bit. numba caches a caller's machine code with these
functions compiled into it and checks only the caller's own source file: after a change
here, delete the callers' cached ``*.nbi`` / ``*.nbc`` files (``__pycache__``), as for
:mod:`cvt_fmu.friction.kernels`.
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

__all__ = [
    "strand_angle_rad",
    "wrap_angles_rad",
    "primary_wrap_rate_rad_s",
    "strand_length_m",
    "open_belt_length_m",
    "primary_radius_m",
    "primary_radius_newton_m",
    "other_radius_m",
]


@register_jitable
def strand_angle_rad(r_p_m, r_s_m, centre_distance_m):
    """Angle ``eps`` of the free strands, ``sin(eps) = (r_s - r_p) / a`` [rad], eq. 11.

    Positive where the secondary is the larger pulley (underdrive).
    """
    return math.asin((r_s_m - r_p_m) / centre_distance_m)


@register_jitable
def wrap_angles_rad(r_p_m, r_s_m, centre_distance_m):
    """Wrap angles ``(alpha_p, alpha_s) = (pi - 2 eps, pi + 2 eps)`` [rad], eq. 11."""
    eps = strand_angle_rad(r_p_m, r_s_m, centre_distance_m)
    return math.pi - 2.0 * eps, math.pi + 2.0 * eps


@register_jitable
def primary_wrap_rate_rad_s(r_p_m, r_s_m, r_p_dot_m_s, r_s_dot_m_s, centre_distance_m):
    """``d alpha_p / dt = -2 (r_s_dot - r_p_dot) / (a cos(eps))`` [rad/s], eq. 11
    differentiated (``d alpha_s / dt`` is its negative)."""
    cos_eps = math.sqrt(1.0 - ((r_s_m - r_p_m) / centre_distance_m) ** 2)
    return -2.0 * (r_s_dot_m_s - r_p_dot_m_s) / (centre_distance_m * cos_eps)


@register_jitable
def strand_length_m(r_p_m, r_s_m, centre_distance_m):
    """Length of one free strand, ``a cos(eps) = sqrt(a^2 - (r_s - r_p)^2)`` [m]."""
    return math.sqrt(centre_distance_m * centre_distance_m - (r_s_m - r_p_m) ** 2)


@register_jitable
def open_belt_length_m(r_p_m, r_s_m, centre_distance_m):
    """Pitch length of the open belt (or chain) on running radii ``r_p``, ``r_s`` [m].

    Eq. 10 with ``phi = 0``, ``alpha_p r_p + alpha_s r_s + 2 a cos(eps)``, grouped as
    ``2 a cos(eps) + pi (r_p + r_s) + 2 eps (r_s - r_p)`` (the grouping the variator
    presets' lengths were computed with: they stay where they were to the last bit).
    """
    eps = strand_angle_rad(r_p_m, r_s_m, centre_distance_m)
    return (
        2.0 * centre_distance_m * math.cos(eps)
        + math.pi * (r_p_m + r_s_m)
        + 2.0 * eps * (r_s_m - r_p_m)
    )


@register_jitable
def primary_radius_newton_m(ratio_geom, belt_length_m, centre_distance_m, r_p_start_m):
    """Primary radius at ``ratio_geom = r_s / r_p`` on a belt of ``belt_length_m`` [m],
    by Newton's method from ``r_p_start_m``.

    The residual is :func:`open_belt_length_m` at ``r_s = i r_p`` less the length, with
    ``r_s - r_p`` and ``r_p + r_s`` written as ``(i - 1) r_p`` and ``(1 + i) r_p``: that
    is the form the variator's kernels have always solved, kept so that every running
    radius stays where it was to the last bit (``open_belt_length_m``'s grouping moves
    about 40 % of the roots by an ulp). ``dL/dr_p = alpha_p + i alpha_s`` at fixed ``i``
    (the strand terms cancel); ``L`` is monotone in ``r_p``, and from a start within
    10 % the iteration converges in 3-5 steps.
    """
    ratio, length, a, r_p = ratio_geom, belt_length_m, centre_distance_m, r_p_start_m
    for _ in range(30):
        d = (ratio - 1.0) * r_p
        eps = math.asin(d / a)
        f = 2.0 * a * math.cos(eps) + math.pi * (1.0 + ratio) * r_p + 2.0 * eps * d - length
        # dL/dr_p: the derivatives of the cos and eps terms cancel but for 2 eps (i - 1)
        step = f / (math.pi * (1.0 + ratio) + 2.0 * eps * (ratio - 1.0))
        r_p -= step
        if abs(step) < 1e-15 + 1e-13 * r_p:
            break
    return r_p


@register_jitable
def primary_radius_m(ratio_geom, belt_length_m, centre_distance_m):
    """Primary radius at ``ratio_geom = r_s / r_p`` on a belt of ``belt_length_m`` [m]
    (the secondary's is ``ratio_geom`` times it): :func:`primary_radius_newton_m` from
    the radius of equal wraps, ``(L - 2 a) / (pi (1 + i))``."""
    start = (belt_length_m - 2.0 * centre_distance_m) / (math.pi * (1.0 + ratio_geom))
    return primary_radius_newton_m(ratio_geom, belt_length_m, centre_distance_m, start)


@register_jitable
def other_radius_m(r_known_m, belt_length_m, centre_distance_m, r_other_start_m,
                   known_is_primary):
    """The other running radius on a belt of ``belt_length_m`` when one is ``r_known_m``
    [m], by Newton's method from ``r_other_start_m``.

    ``known_is_primary`` says which pulley ``r_known_m`` is on. Along the length
    ``dL/dr_s = alpha_s`` and ``dL/dr_p = alpha_p`` (eq. 31).
    """
    r_other = r_other_start_m
    for _ in range(30):
        if known_is_primary:
            r_p, r_s = r_known_m, r_other
        else:
            r_p, r_s = r_other, r_known_m
        f = open_belt_length_m(r_p, r_s, centre_distance_m) - belt_length_m
        alpha_p, alpha_s = wrap_angles_rad(r_p, r_s, centre_distance_m)
        step = f / (alpha_s if known_is_primary else alpha_p)
        r_other -= step
        if abs(step) < 1e-15 + 1e-13 * r_other:
            break
    return r_other
