"""Hertz point-contact stiffness of ball-raceway contacts.

Pure functions of geometry and material; no ROS, no state.

References
----------
T. A. Harris, M. N. Kotzalas, *Essential Concepts of Bearing Technology*, 5th ed.,
Taylor & Francis, 2006, ch. 6 (curvature sum, curvature difference F(rho), dimensionless
deflection delta*, load-deflection Q = K delta^(3/2)).
"""

from __future__ import annotations

import math
from typing import Tuple

from scipy.optimize import brentq
from scipy.special import ellipe, ellipk


def curvature_difference(kappa: float) -> float:
    """Curvature difference F(rho) of a contact ellipse with ellipticity ``kappa`` = a/b.

    ``F = ((kappa^2 + 1) E - 2 K) / ((kappa^2 - 1) E)`` with the complete elliptic
    integrals K, E of parameter ``m = 1 - 1/kappa^2`` (Harris & Kotzalas Eq. 6.x).
    Returns 0 for ``kappa == 1`` (circular contact).
    """
    if kappa <= 1.0:
        return 0.0
    m = 1.0 - 1.0 / kappa ** 2
    e, k = ellipe(m), ellipk(m)
    return ((kappa ** 2 + 1.0) * e - 2.0 * k) / ((kappa ** 2 - 1.0) * e)


def ellipticity(f_rho: float) -> float:
    """Ellipticity a/b of the contact ellipse for curvature difference ``f_rho`` in [0, 1)."""
    if not 0.0 <= f_rho < 1.0:
        raise ValueError(f'curvature difference F(rho) must be in [0, 1), got {f_rho!r}')
    if f_rho < 1e-12:
        return 1.0
    return brentq(lambda k: curvature_difference(k) - f_rho, 1.0 + 1e-12, 1e4, xtol=1e-12)


def dimensionless_deflection(f_rho: float) -> float:
    """Harris' dimensionless contact deflection ``delta* = 2K/pi (pi / (2 kappa^2 E))^(1/3)``."""
    kappa = ellipticity(f_rho)
    if kappa == 1.0:
        return 1.0
    m = 1.0 - 1.0 / kappa ** 2
    return 2.0 * ellipk(m) / math.pi * (math.pi / (2.0 * kappa ** 2 * ellipe(m))) ** (1.0 / 3.0)


def hertz_point_stiffness(sum_rho_1_m: float, f_rho: float, youngs_modulus_pa: float,
                          poisson_ratio: float) -> float:
    """Load-deflection constant ``K_n`` of a point contact, ``Q = K_n delta^(3/2)``.

    Both bodies of the same material. From Harris & Kotzalas ch. 6:
    ``delta = delta* (sum_rho / 2) (3 Q eta / (2 sum_rho))^(2/3)`` with
    ``eta = 2 (1 - nu^2) / E``, solved for Q.

    Parameters
    ----------
    sum_rho_1_m : float
        Curvature sum of the contact [1/m] (> 0).
    f_rho : float
        Curvature difference [-], 0 <= F < 1.
    youngs_modulus_pa, poisson_ratio : float
        Material [Pa], [-].

    Returns
    -------
    float
        ``K_n`` [N/m^1.5].
    """
    if not sum_rho_1_m > 0:
        raise ValueError(f'curvature sum must be > 0 1/m, got {sum_rho_1_m!r}')
    eta = 2.0 * (1.0 - poisson_ratio ** 2) / youngs_modulus_pa
    d_star = dimensionless_deflection(f_rho)
    return (d_star * sum_rho_1_m / 2.0) ** -1.5 * 2.0 * sum_rho_1_m / (3.0 * eta)


def contact_half_width_coefficient(sum_rho_1_m: float, f_rho: float, youngs_modulus_pa: float,
                                   poisson_ratio: float) -> float:
    """Coefficient ``c_b`` of the contact ellipse's semi-minor axis, ``b = c_b Q^(1/3)``
    [m/N^(1/3)].

    Harris & Kotzalas ch. 6: ``b = b* (3 Q eta / (2 sum_rho))^(1/3)``, ``b* = (2 E(m) /
    (pi kappa))^(1/3)`` (kappa the ellipticity a/b, E the complete elliptic integral of the
    second kind with m = 1 - 1/kappa^2), ``eta = 2 (1 - nu^2) / E``. For a ball in a groove
    the semi-minor axis lies along the rolling direction. Arguments as
    :func:`hertz_point_stiffness`.
    """
    if not sum_rho_1_m > 0:
        raise ValueError(f'curvature sum must be > 0 1/m, got {sum_rho_1_m!r}')
    eta = 2.0 * (1.0 - poisson_ratio ** 2) / youngs_modulus_pa
    kappa = ellipticity(f_rho)
    b_star = (2.0 * ellipe(1.0 - 1.0 / kappa ** 2) / (math.pi * kappa)) ** (1.0 / 3.0)
    return b_star * (3.0 * eta / (2.0 * sum_rho_1_m)) ** (1.0 / 3.0)


def ball_race_curvatures(ball_diameter_m: float, raceway_diameter_m: float,
                         groove_radius_m: float, outer: bool) -> Tuple[float, float]:
    """Curvature sum [1/m] and difference [-] of a ball on a raceway groove, contact angle 0.

    Inner raceway: convex in the rolling direction (+2/d), concave groove (-1/r).
    Outer raceway: concave in both (-2/d, -1/r).
    """
    rho_ball = 2.0 / ball_diameter_m
    rho_roll = (-2.0 if outer else 2.0) / raceway_diameter_m
    rho_groove = -1.0 / groove_radius_m
    s = 2.0 * rho_ball + rho_roll + rho_groove
    f = (rho_roll - rho_groove) / s
    return s, abs(f)


def ball_race_stiffness(bearing) -> Tuple[float, float]:
    """Hertz constants ``(K_inner, K_outer)`` [N/m^1.5] of one ball of a catalog bearing."""
    return _per_race(bearing, hertz_point_stiffness)


def ball_race_half_width_coefficients(bearing) -> Tuple[float, float]:
    """``(c_b inner, c_b outer)`` [m/N^(1/3)]: contact half-width b = c_b Q^(1/3) along the
    rolling direction (:func:`contact_half_width_coefficient`) of a catalog bearing."""
    return _per_race(bearing, contact_half_width_coefficient)


def ball_race_semi_major_coefficients(bearing) -> Tuple[float, float]:
    """``(c_a inner, c_a outer)`` [m/N^(1/3)]: the contact ellipse's semi-major axis (across the
    rolling direction) ``a = c_a Q^(1/3) = kappa b`` of a catalog bearing."""
    return _per_race(bearing, lambda s, f, e, nu: ellipticity(f)
                     * contact_half_width_coefficient(s, f, e, nu))


def _per_race(bearing, fn) -> Tuple[float, float]:
    mat = bearing.material
    out = []
    for outer in (False, True):
        d_race = bearing.outer_raceway_diameter_m if outer else bearing.inner_raceway_diameter_m
        r_groove = bearing.outer_groove_radius_m if outer else bearing.inner_groove_radius_m
        s, f = ball_race_curvatures(bearing.element_diameter_m, d_race, r_groove, outer)
        out.append(fn(s, f, mat.youngs_modulus_pa, mat.poisson_ratio))
    return out[0], out[1]


def series_stiffness(k_a: float, k_b: float, n: float = 1.5) -> float:
    """Constant of two Hertz contacts ``K delta^n`` in series (same force through both)."""
    return (k_a ** (-1.0 / n) + k_b ** (-1.0 / n)) ** (-n)


def ball_flat_stiffness(ball_diameter_m: float, youngs_modulus_pa: float,
                        poisson_ratio: float) -> float:
    """Hertz constant of a ball against a flat (cage pocket face) [N/m^1.5]."""
    return hertz_point_stiffness(4.0 / ball_diameter_m, 0.0, youngs_modulus_pa, poisson_ratio)
