"""The simulation's record of the shaft speed it has received, and what it can compute from it.

The simulation is driven by the speed topic, not by its own copy of the profile: received
shaft states become knots (time [s], intermediate shaft speed [rad/s], motor speed
[rad/s]); a block [t0, t1) can be computed once knots cover it (one at or before t0, one
at or after t1). Between knots the speed is linear (exact for the piecewise-linear
profiles of :mod:`bearing_sim.rig.profiles` when the knots fall on its corners, within
``a * dt^2 / 8`` otherwise). When states stop arriving the caller may hold the last speed
(:meth:`ShaftSpeedTrack.hold_until`), as a motor would keep turning.
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np


class ShaftSpeedTrack:
    """Received speed knots of the monitored shaft, in one time base [s]."""

    def __init__(self):
        self.t = np.zeros(0)
        self.speed = np.zeros(0)
        self.motor = np.zeros(0)
        self.held_from_s = None   # time of the last real knot when holding, else None

    def __len__(self):
        return self.t.size

    @property
    def last_time_s(self) -> float:
        return float(self.t[-1]) if self.t.size else -math.inf

    def add(self, t_s: float, speed_rad_s: float, motor_speed_rad_s: float) -> bool:
        """Append a knot; returns False (and ignores it) unless it is newer than the last one
        and finite with speed >= 0."""
        if not (math.isfinite(t_s) and math.isfinite(speed_rad_s) and speed_rad_s >= 0
                and math.isfinite(motor_speed_rad_s)):
            return False
        if t_s <= self.last_time_s:
            return False
        self.t = np.append(self.t, t_s)
        self.speed = np.append(self.speed, speed_rad_s)
        self.motor = np.append(self.motor, motor_speed_rad_s)
        self.held_from_s = None
        return True

    def hold_until(self, t_s: float) -> None:
        """Extend the track to ``t_s`` with the last speed held (stale speed topic)."""
        if self.t.size and t_s > self.last_time_s:
            if self.held_from_s is None:
                self.held_from_s = self.last_time_s
            self.t = np.append(self.t, t_s)
            self.speed = np.append(self.speed, self.speed[-1])
            self.motor = np.append(self.motor, self.motor[-1])

    def covers(self, t0_s: float, t1_s: float) -> bool:
        """True when knots exist at or before ``t0_s`` and at or after ``t1_s``."""
        return bool(self.t.size) and self.t[0] <= t0_s and self.t[-1] >= t1_s

    def knots(self, t0_s: float, t1_s: float) -> Tuple[np.ndarray, np.ndarray]:
        """The knots spanning [t0_s, t1_s] (one before/at t0, one after/at t1, all between)."""
        i0 = max(int(np.searchsorted(self.t, t0_s, side='right')) - 1, 0)
        i1 = min(int(np.searchsorted(self.t, t1_s, side='left')), self.t.size - 1)
        return self.t[i0:i1 + 1], self.speed[i0:i1 + 1]

    def speed_at(self, t_s) -> np.ndarray:
        """Linearly interpolated shaft speed [rad/s] at time(s) ``t_s`` (held outside the
        knots)."""
        return np.interp(t_s, self.t, self.speed)

    def motor_ratio(self) -> float:
        """Latest motor speed / shaft speed (nan while the shaft stands still)."""
        if not self.t.size or self.speed[-1] <= 0:
            return math.nan
        return float(self.motor[-1] / self.speed[-1])

    def prune_before(self, t_s: float) -> None:
        """Forget knots no longer needed for blocks starting at or after ``t_s`` (keeps one
        before)."""
        i = int(np.searchsorted(self.t, t_s, side='right')) - 1
        if i > 0:
            self.t, self.speed, self.motor = self.t[i:], self.speed[i:], self.motor[i:]
