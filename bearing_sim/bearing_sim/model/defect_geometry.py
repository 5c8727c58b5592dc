"""Geometry of a localized spall: how far a ball centre drops into it.

References
----------
N. Sawalhi, R. B. Randall, "Simulating gear and bearing interactions in the presence of
faults, Part I", MSSP 22 (2008) 1924-1951 (defect as a depth function of angle, limited by
the ball's curvature).
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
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


def effective_radius(ball_radius_m: float, raceway_radius_m: float, outer: bool) -> float:
    """Relative radius of curvature of ball and raceway in the rolling direction [m]."""
    inv = 1.0 / ball_radius_m + (-1.0 if outer else 1.0) / raceway_radius_m
    return 1.0 / inv
