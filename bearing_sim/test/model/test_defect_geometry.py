"""Spall depth function and where the defect's excitation shows up."""

import math

import numpy as np
import pytest

from bearing_sim.model.defect_geometry import contact_drop, effective_radius, spall_drop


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


def test_contact_wider_than_the_pit_bridges_it():
    # 0.007 in EDM pit on a 6205 outer race (r_eff 4.78 mm) under a contact of half-width
    # 106 um (about 220 N on one ball): averaged over the line load 3/(4b) (1 - x^2/b^2), the
    # parabolic drop (h - |x|)^2 / (2 r) gives h^3 / (4 r b) (1 - h^2 / (10 b^2)) at the
    # centre (the parabola is the exact circle to 0.02 % here; 32-point quadrature, 1 %)
    r, half, b, depth = 4.78e-3, 89e-6, 106e-6, 279e-6
    point = spall_drop(0.0, half, depth, r)
    wide = contact_drop(0.0, half, depth, r, b)
    assert point == pytest.approx(half ** 2 / (2 * r), rel=1e-3)
    assert wide == pytest.approx(half ** 3 / (4 * r * b) * (1 - half ** 2 / (10 * b ** 2)),
                                 rel=0.01)
    assert wide < 0.45 * point
    # the contact feels the pit before its centre reaches it, and not beyond h + b
    assert contact_drop(half + 0.5 * b, half, depth, r, b) > 0.0
    assert contact_drop(half + b, half, depth, r, b) == 0.0
    # no kink at the centre: the slope goes through zero smoothly
    ds = 1e-6
    slope = (contact_drop(ds, half, depth, r, b) - contact_drop(-ds, half, depth, r, b)) / (2 * ds)
    assert abs(slope) < 1e-6 * half / r


def test_contact_on_a_long_spall_is_the_point_drop():
    r, half, b = 4e-3, 1e-3, 100e-6
    assert contact_drop(0.3e-3, half, 1e-3, r, 0.0) == spall_drop(0.3e-3, half, 1e-3, r)
    # a quadratic drop averaged with the line load's variance b^2/5 gains b^2 / (10 r)
    s = 0.5e-3
    assert contact_drop(s, half, 1e-3, r, b) == pytest.approx(
        spall_drop(s, half, 1e-3, r) + b ** 2 / (10 * r), rel=2e-3)
    # a shallow pit the ball bottoms in: the weights sum to one
    assert contact_drop(0.0, half, 20e-6, r, b) == pytest.approx(20e-6, rel=1e-12)
