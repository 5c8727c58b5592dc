"""Geometry of a localized spall: how far a ball centre drops into it.

References
----------
N. Sawalhi, R. B. Randall, "Simulating gear and bearing interactions in the presence of
faults, Part I", MSSP 22 (2008) 1924-1951 (defect as a depth function of angle, limited by
the ball's curvature).
A. M. Ahmadi, D. Petersen, C. Howard, "A nonlinear dynamic vibration model of defective
bearings - the importance of modelling the finite size of rolling elements", MSSP 52-53
(2015) 309-326 (a pit comparable with the contact is not felt as a point would feel it).
K. L. Johnson, *Contact Mechanics*, Cambridge University Press, 1985, ch. 4 (Hertz pressure
of an elliptical contact, ``p = p0 sqrt(1 - x^2/b^2 - y^2/a^2)``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Gauss-Legendre nodes on [-1, 1] with the weights of the Hertz line load along the rolling
# direction, 3/4 (1 - u^2) (the elliptical pressure integrated across the contact): the
# weights sum to 1, so a drop constant over the contact is returned unchanged
_N_CONTACT = 32
_U, _W = np.polynomial.legendre.leggauss(_N_CONTACT)
_W = _W * 0.75 * (1.0 - _U * _U)
_W = _W / _W.sum()

# inline='always' (numba IR inlining into each caller), not a separately compiled callee: a
# callee's cached machine code is the one the first caller compiled, in that caller's fast-math
# context, and the model kernels linked whichever copy the cache held (a contact_drop first
# compiled under fastmath=True changed the kernels' bits; test_cache_state.py)


@njit(cache=True, inline='always')
def spall_drop(s_m, half_length_m, depth_m, r_eff_m):
    """Drop [m] of the ball centre at arc position ``s_m`` from the spall's centre.

    A ball of effective (relative) radius ``r_eff`` over a pit of length
    ``2 half_length`` and depth ``depth`` rests on the nearer edge, so its centre sits
    ``r_eff - sqrt(r_eff^2 - d^2)`` lower, ``d = half_length - |s|`` being the distance to
    that edge, and never lower than the pit bottom.

    Parameters
    ----------
    s_m : float
        Arc length along the raceway from the spall's centre to the contact [m].
    half_length_m, depth_m : float
        Half the spall length in the rolling direction, pit depth [m].
    r_eff_m : float
        Relative radius of curvature of ball and raceway in the rolling direction [m]:
        ``1/r_eff = 1/R_ball + 1/r_inner`` (inner race), ``1/R_ball - 1/r_outer`` (outer).

    Returns
    -------
    float
        Drop >= 0 [m]; 0 outside the spall, largest at its centre.
    """
    a = abs(s_m)
    if a >= half_length_m:
        return 0.0
    d = half_length_m - a
    if d >= r_eff_m:
        return depth_m
    drop = r_eff_m - math.sqrt(r_eff_m * r_eff_m - d * d)
    return drop if drop < depth_m else depth_m


@njit(cache=True, inline='always')
def contact_drop(s_m, half_length_m, depth_m, r_eff_m, b_m):
    """Drop [m] felt by a Hertz contact of half-width ``b_m`` centred at ``s_m``.

    The point drop :func:`spall_drop` averaged over the contact's line load along the
    rolling direction, ``w(x) = 3/(4b) (1 - x^2/b^2)`` for ``|x| < b``. A contact wider
    than the pit bridges it: the averaged drop is about ``h^3 / (4 r_eff b)`` (``h`` the
    pit's half length) instead of ``h^2 / (2 r_eff)``, and the switch from the entry to the
    exit edge is spread over the contact's width instead of being a kink. For a spall many
    contact widths long the result is the point drop except within ``b`` of its edges and
    its centre.

    Parameters
    ----------
    s_m, half_length_m, depth_m, r_eff_m : float
        As :func:`spall_drop` [m].
    b_m : float
        Semi-axis of the contact ellipse along the rolling direction [m]
        (:func:`bearing_sim.model.hertz.contact_half_width_coefficient`); ``<= 0`` gives the
        point drop.

    Returns
    -------
    float
        Drop >= 0 [m]; 0 when the contact does not reach the spall.
    """
    if b_m <= 0.0:
        return spall_drop(s_m, half_length_m, depth_m, r_eff_m)
    if abs(s_m) >= half_length_m + b_m:
        return 0.0
    acc = 0.0
    for i in range(_N_CONTACT):
        acc += _W[i] * spall_drop(s_m + b_m * _U[i], half_length_m, depth_m, r_eff_m)
    return acc


def effective_radius(ball_radius_m: float, raceway_radius_m: float, outer: bool) -> float:
    """Relative radius of curvature of ball and raceway in the rolling direction [m]."""
    inv = 1.0 / ball_radius_m + (-1.0 if outer else 1.0) / raceway_radius_m
    return 1.0 / inv


def ball_spall_meets_races(track_offset_m: float, spall_width_m: float,
                           contact_semi_major_m: float) -> bool:
    """Whether a spall on a ball reaches under the ball's race contacts.

    A ball touches its races on its rolling track, the great circle normal to its rolling
    axis, over a band as wide as the contact ellipse's major axis (across the rolling
    direction, ``2 a``). A pit whose centre lies ``track_offset_m`` from that circle reaches
    into the band while ``offset < a + w/2``; farther off, the ball rolls past it and no race
    ever meets it. The axis is not fixed to the ball (it drifts under the cage's and the
    races' friction), which is why ball faults come and go, and why most of the CWRU stand's
    ball-fault records show no ball signature (W. A. Smith, R. B. Randall, "Rolling element
    bearing diagnostics using the Case Western Reserve University data: a benchmark study",
    MSSP 64-65 (2015) 100-131).

    Parameters
    ----------
    track_offset_m : float
        Distance on the ball's surface from the pit's centre to the rolling track [m], >= 0.
    spall_width_m : float
        The pit's extent across the rolling direction [m].
    contact_semi_major_m : float
        Semi-major axis ``a`` of the widest race contact the ball makes [m] (Hertz, at the
        heaviest-loaded ball's static load:
        :func:`~bearing_sim.model.hertz.ball_race_semi_major_coefficients`).

    Returns
    -------
    bool
    """
    return track_offset_m < contact_semi_major_m + 0.5 * spall_width_m
