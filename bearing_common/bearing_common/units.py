"""SI units and constants used across the suite (no ROS imports).

Topics carry SI units (m/s^2, rad/s, Hz); people give speeds in rpm and datasheets give
acceleration in g; data sets give fault sizes in inch, loads in lbf and hp. Every
conversion lives here, once.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.constants import g as STANDARD_GRAVITY_M_S2  # 9.80665 m/s^2 (CGPM 1901, exact)

__all__ = ['STANDARD_GRAVITY_M_S2', 'NS_PER_S', 'RAD_S_PER_RPM', 'INCH_M', 'LBF_N', 'HP_W',
           'rpm_to_rad_s', 'rad_s_to_rpm', 'g_to_m_s2', 'seconds_to_ns', 'ns_to_seconds']

#: Nanoseconds per second (ROS time stamps are integer nanoseconds).
NS_PER_S = 1_000_000_000
#: rad/s per rpm (one revolution per minute).
RAD_S_PER_RPM = 2.0 * math.pi / 60.0
#: One inch [m] (exact, international inch of 1959): CWRU fault sizes are in mils.
INCH_M = 0.0254
#: One pound-force [N] (exact: 0.45359237 kg x g_n): MFPT loads.
LBF_N = 4.4482216152605
#: One mechanical horsepower [W] (550 ft lbf/s): CWRU motor loads.
HP_W = 745.69987158227


def rpm_to_rad_s(rpm):
    """Revolutions per minute -> rad/s (scalar or array, returned as float / float64 array)."""
    w = np.asarray(rpm, dtype=np.float64) * RAD_S_PER_RPM
    return float(w) if w.ndim == 0 else w


def rad_s_to_rpm(w):
    """rad/s -> revolutions per minute (scalar or array)."""
    rpm = np.asarray(w, dtype=np.float64) * (60.0 / (2.0 * math.pi))
    return float(rpm) if rpm.ndim == 0 else rpm


def g_to_m_s2(x_g):
    """Acceleration in standard gravities [g] -> [m/s^2] (g_n = 9.80665 m/s^2)."""
    return np.asarray(x_g, dtype=np.float64) * STANDARD_GRAVITY_M_S2


def seconds_to_ns(t_s: float) -> int:
    """Time [s] -> integer nanoseconds, rounded to the nearest ns.

    Exact for the decimal value the float prints as (``1700000000.25`` ->
    ``1700000000250000000``): ``t_s * 1e9`` in float64 would be off by up to ~128 ns at
    epoch-scale times (2^-52 relative).
    """
    from decimal import ROUND_HALF_EVEN, Decimal
    return int((Decimal(repr(float(t_s))) * NS_PER_S).to_integral_value(ROUND_HALF_EVEN))


def ns_to_seconds(t_ns: int) -> float:
    """Integer nanoseconds -> time [s]."""
    return int(t_ns) / NS_PER_S
