"""Hamrock & Brewe (1983) approximations of a ball-in-groove contact: the tests' hand computation,
independent of the exact elliptic integrals that ``bearing_sim.model.hertz`` uses.

B. J. Hamrock, D. E. Brewe, "Simplified solution for stresses and deformations", J. Lubr. Technol.
105 (1983) 171-177: ellipticity ``k = 1.0339 alpha^0.636``, elliptic integrals
``E = 1.0003 + 0.5968 / alpha``, ``F = 1.5277 + 0.6023 ln(alpha)``, ``alpha = R_y / R_x``; stated
accuracy a few per cent.
"""
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class HandContact:
    """A contact ellipse by the approximations [m]."""

    semi_major_m: float     # a, across the rolling direction
    semi_minor_m: float     # b, along it
    approach_m: float       # delta, the ball's approach to the race


def hand_contact(bearing, outer: bool, load_n: float, youngs_modulus_pa: float,
                 poisson_ratio: float) -> HandContact:
    """The contact of one ball of ``bearing`` (a catalog entry) on its inner or outer race
    under ``load_n`` [N], contact angle 0."""
    d = bearing.element_diameter_m
    d_race = bearing.outer_raceway_diameter_m if outer else bearing.inner_raceway_diameter_m
    r = bearing.outer_groove_radius_m if outer else bearing.inner_groove_radius_m
    inv_rx = 2 / d + (-2 if outer else 2) / d_race      # rolling direction
    inv_ry = 2 / d - 1 / r                               # across the groove
    rr = 1 / (inv_rx + inv_ry)
    alpha = inv_rx / inv_ry
    k = 1.0339 * alpha ** 0.636
    e_int = 1.0003 + 0.5968 / alpha
    f_int = 1.5277 + 0.6023 * math.log(alpha)
    e_prime = youngs_modulus_pa / (1 - poisson_ratio ** 2)
    q = load_n
    return HandContact(
        semi_major_m=(6 * k ** 2 * e_int * q * rr / (math.pi * e_prime)) ** (1 / 3),
        semi_minor_m=(6 * e_int * q * rr / (math.pi * k * e_prime)) ** (1 / 3),
        approach_m=f_int * (9 / (2 * e_int * rr) * (q / (math.pi * k * e_prime)) ** 2) ** (1 / 3))
