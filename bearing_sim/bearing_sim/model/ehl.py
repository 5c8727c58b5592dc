"""EHL film of a ball-race contact: central film thickness and mean Hertz pressure.

Used by the traction law of the multi-body kernel (``kernels.traction_knee``): at light load
the film is Newtonian and its shear stress ``eta(p) u_s / h`` is far below the limiting
traction; only at the loads of the load zone's centre does the traction reach the
limiting (regularised) curve.
"""

from __future__ import annotations

import math
from typing import Tuple

from .hertz import ball_race_curvatures, contact_half_width_coefficient, ellipticity


def central_film_thickness(speed_m_s: float, load_n: float, rx_m: float, kappa: float,
                           viscosity_pa_s: float, pressure_viscosity_pa_inv: float,
                           reduced_modulus_pa: float) -> float:
    """Central EHL film thickness of a point contact, Hamrock & Dowson (1977) [m].

    ``h_c = 2.69 R_x U^0.67 G^0.53 W^-0.067 (1 - 0.61 exp(-0.73 k))`` with
    ``U = eta0 u / (E' R_x)``, ``G = alpha E'``, ``W = Q / (E' R_x^2)``.

    Parameters
    ----------
    speed_m_s : float
        Mean entrainment (rolling) speed u of the two surfaces [m/s].
    load_n : float
        Normal load Q [N].
    rx_m : float
        Reduced radius of curvature in the rolling direction [m].
    kappa : float
        Ellipticity a/b of the contact (Hamrock & Dowson's k) [-].
    viscosity_pa_s, pressure_viscosity_pa_inv : float
        Ambient viscosity eta0 [Pa s] and Barus pressure-viscosity coefficient alpha [1/Pa].
    reduced_modulus_pa : float
        E' = E / (1 - nu^2) for two bodies of the same material [Pa].

    References
    ----------
    B. J. Hamrock, D. Dowson, J. Lubr. Technol. 99 (1977) 264-276; Harris & Kotzalas,
    Essential Concepts of Bearing Technology (2007), ch. 12.
    """
    u = viscosity_pa_s * speed_m_s / (reduced_modulus_pa * rx_m)
    g = pressure_viscosity_pa_inv * reduced_modulus_pa
    w = load_n / (reduced_modulus_pa * rx_m ** 2)
    return (2.69 * rx_m * u ** 0.67 * g ** 0.53 * w ** -0.067
            * (1.0 - 0.61 * math.exp(-0.73 * kappa)))


def film_coefficients(bearing) -> Tuple[Tuple[float, float], Tuple[float, float]]:
    """Per race ``(c_h, c_p)`` such that ``h_c = c_h u^0.67 Q^-0.067`` [m] and the mean Hertz
    pressure ``p_mean = Q / (pi a b) = c_p Q^(1/3)`` [Pa], for (inner, outer).

    ``c_h`` is :func:`central_film_thickness` at u = 1 m/s, Q = 1 N; ``a = kappa b``,
    ``b = c_b Q^(1/3)`` (:func:`~.hertz.contact_half_width_coefficient`).
    """
    mat, lub = bearing.material, bearing.lubricant
    e_red = mat.youngs_modulus_pa / (1.0 - mat.poisson_ratio ** 2)
    rb = 0.5 * bearing.element_diameter_m
    out = []
    for outer in (False, True):
        d_race = bearing.outer_raceway_diameter_m if outer else bearing.inner_raceway_diameter_m
        r_groove = bearing.outer_groove_radius_m if outer else bearing.inner_groove_radius_m
        s, f = ball_race_curvatures(bearing.element_diameter_m, d_race, r_groove, outer)
        kappa = ellipticity(f)
        c_b = contact_half_width_coefficient(s, f, mat.youngs_modulus_pa, mat.poisson_ratio)
        rr = 0.5 * d_race
        rx = 1.0 / (1.0 / rb - 1.0 / rr) if outer else 1.0 / (1.0 / rb + 1.0 / rr)
        c_h = central_film_thickness(1.0, 1.0, rx, kappa, lub.dynamic_viscosity_pa_s,
                                     lub.pressure_viscosity_pa_inv, e_red)
        out.append((c_h, 1.0 / (math.pi * kappa * c_b ** 2)))
    return out[0], out[1]
