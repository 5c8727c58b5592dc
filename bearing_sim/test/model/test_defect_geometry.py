"""Spall depth function and where the defect's excitation shows up."""

import math

import numpy as np
import pytest

from bearing_sim.model.defect_geometry import effective_radius, spall_drop


def test_drop_profile_of_a_2mm_spall():
    r, half = 4e-3, 1e-3
    assert spall_drop(1.0e-3, half, 1e-3, r) == 0.0          # edge
    assert spall_drop(-1.5e-3, half, 1e-3, r) == 0.0         # outside
    # centre: ball rests on both edges -> r - sqrt(r^2 - (L/2)^2) = 4 - sqrt(15) mm
    assert spall_drop(0.0, half, 1e-3, r) == pytest.approx(4e-3 - math.sqrt(15e-6), rel=1e-12)
    assert spall_drop(0.0, half, 50e-6, r) == 50e-6           # shallow pit: its depth
    s = np.linspace(-1e-3, 0, 50)
    d = np.array([spall_drop(x, half, 1e-3, r) for x in s])
    assert np.all(np.diff(d) >= 0)                            # deepens towards the centre
    assert spall_drop(0.3e-3, half, 1e-3, r) == spall_drop(-0.3e-3, half, 1e-3, r)


def test_effective_radius():
    assert effective_radius(4e-3, 20e-3, outer=True) == pytest.approx(1 / (1 / 4e-3 - 1 / 20e-3))
    assert effective_radius(4e-3, 15e-3, outer=False) == pytest.approx(1 / (1 / 4e-3 + 1 / 15e-3))
