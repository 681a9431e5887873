r"""Where the links start: the open path round the two pulleys and the initial layout.

Appendix C's ``ArrangeCVTInitialPosition``: the links laid evenly along the path of two
arcs at the reference radii and two tangent strands (docs/chain.md, "Choices": the 34
links of 30 mm on a 1.6 m path start pretensioned), link 0 at the driver's entrance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..geometry import strand_angle_rad, strand_length_m, wrap_angles_rad

if TYPE_CHECKING:  # params imports this module for the path length
    from .params import ChainCVTParameters

__all__ = ["ChainConfiguration", "arrange_initial_position", "path_length_m"]


def path_length_m(r1_m: float, r2_m: float, d_m: float) -> float:
    """Length [m] of the open path round a driver of radius ``r1_m`` and a driven pulley
    of ``r2_m`` at the centre distance ``d_m``: eq. 10, ``alpha_1 r_1 + alpha_2 r_2 +
    2 a cos(eps)``, with the wrap angles and strand of :mod:`cvt_fmu.geometry`.

    Summed in that order, not as :func:`cvt_fmu.geometry.open_belt_length_m`'s grouping,
    which is 1 ulp (2.2e-16 m) shorter at Appendix C's radii: the pitch is the path over
    the links, so that ulp would move every link and every figure of the chain.
    """
    wrap1, wrap2 = wrap_angles_rad(r1_m, r2_m, d_m)
    return r1_m * wrap1 + r2_m * wrap2 + 2 * strand_length_m(r1_m, r2_m, d_m)


@dataclass(frozen=True)
class ChainConfiguration:
    """The initial configuration: links laid on the two arcs and the two free strands.

    Attributes
    ----------
    q
        Link centres and axis angles ``(x, y, theta)``, shape (n, 3) [m, m, rad].
    v
        Link velocities, shape (n, 3) [m/s, m/s, rad/s].
    pitch_m
        Path length per link (the "calculated link length"): the force elements start
        stretched by ``pitch - link_length`` (the pretension).
    entry_angle_rad
        Polar angle of each wrap's entrance, about each pulley's centre (driver, driven).
    pulley_speed_rad_s
        Initial pulley speeds (driver, driven).
    """

    q: np.ndarray
    v: np.ndarray
    pitch_m: float
    entry_angle_rad: tuple[float, float]
    pulley_speed_rad_s: tuple[float, float]


def arrange_initial_position(
    p: ChainCVTParameters, *, driver_speed_rad_s: float = 0.0
) -> ChainConfiguration:
    """Lay the links evenly along the belt path, link 0 at the driver's entrance.

    The driver turns counter-clockwise; the chain enters it from the upper strand
    (the tight side under drive torque) and leaves into the lower strand. Link centres
    sit at the reference radii (the bolts just touch), each link's axis along the path.
    With ``driver_speed_rad_s`` the links move along the path at the driver's surface
    speed and the driven pulley turns at the matching speed (no slip).
    """
    r1, r2, d = p.driver_radius_m, p.driven_radius_m, p.centre_distance_m
    psi, strand = strand_angle_rad(r1, r2, d), strand_length_m(r1, r2, d)
    wrap1, wrap2 = wrap_angles_rad(r1, r2, d)
    n = int(p.n_links)
    pitch = path_length_m(r1, r2, d) / n
    a_in1 = 0.5 * math.pi + psi
    a_in2 = -0.5 * math.pi - psi
    exit1 = np.array([r1 * math.cos(a_in1 + wrap1), r1 * math.sin(a_in1 + wrap1)])
    exit2 = np.array([d + r2 * math.cos(a_in2 + wrap2), r2 * math.sin(a_in2 + wrap2)])
    entry1 = np.array([r1 * math.cos(a_in1), r1 * math.sin(a_in1)])
    entry2 = np.array([d + r2 * math.cos(a_in2), r2 * math.sin(a_in2)])
    lower_dir = math.atan2(*(entry2 - exit1)[::-1])
    upper_dir = math.atan2(*(entry1 - exit2)[::-1])
    seg = np.cumsum([0.0, r1 * wrap1, strand, r2 * wrap2])
    speed = driver_speed_rad_s * r1
    q = np.empty((n, 3))
    v = np.zeros((n, 3))
    for k in range(n):
        s = k * pitch
        if s < seg[1]:
            a = a_in1 + s / r1
            q[k] = (r1 * math.cos(a), r1 * math.sin(a), a + 0.5 * math.pi)
            v[k, 2] = speed / r1
        elif s < seg[2]:
            t = s - seg[1]
            q[k] = (exit1[0] + t * math.cos(lower_dir), exit1[1] + t * math.sin(lower_dir),
                    lower_dir)
        elif s < seg[3]:
            a = a_in2 + (s - seg[2]) / r2
            q[k] = (d + r2 * math.cos(a), r2 * math.sin(a), a + 0.5 * math.pi)
            v[k, 2] = speed / r2
        else:
            t = s - seg[3]
            q[k] = (exit2[0] + t * math.cos(upper_dir), exit2[1] + t * math.sin(upper_dir),
                    upper_dir)
        v[k, 0] = speed * math.cos(q[k, 2])
        v[k, 1] = speed * math.sin(q[k, 2])
    return ChainConfiguration(
        q=q, v=v, pitch_m=pitch, entry_angle_rad=(a_in1, a_in2),
        pulley_speed_rad_s=(driver_speed_rad_s, speed / r2),
    )

