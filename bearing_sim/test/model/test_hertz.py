"""Hertz contact constants against closed forms and an independent approximation."""

import math

import pytest
from hamrock_brewe import hand_contact

from bearing_common.catalog import load_bearing
from bearing_sim.model.hertz import (
    ball_flat_stiffness,
    ball_race_curvatures,
    ball_race_semi_major_coefficients,
    ball_race_stiffness,
    curvature_difference,
    dimensionless_deflection,
    ellipticity,
    hertz_point_stiffness,
    series_stiffness,
)

E, NU = 2.08e11, 0.3


def test_sphere_on_flat_equals_classical_hertz():
    # F = 4/3 E* sqrt(R) delta^1.5, 1/E* = 2 (1 - nu^2) / E (Johnson, Contact Mechanics, Eq. 4.22)
    d = 7.9375e-3
    e_star = E / (2 * (1 - NU ** 2))
    assert ball_flat_stiffness(d, E, NU) == pytest.approx(4 / 3 * e_star * math.sqrt(d / 2),
                                                          rel=1e-9)


def test_ellipticity_round_trip():
    for f in (0.1, 0.5, 0.9, 0.95):
        assert curvature_difference(ellipticity(f)) == pytest.approx(f, abs=1e-9)
    assert dimensionless_deflection(0.0) == 1.0


@pytest.mark.parametrize('outer', [False, True])
def test_er16k_k_n_against_hamrock_brewe_hand_computation(outer):
    """Hand computation with the Hamrock & Brewe (1983) approximations of the contact
    ellipse, independent of the exact elliptic integrals used by the model (their stated
    accuracy is a few per cent on the deflection): tolerance 4 % on K_n."""
    q = 100.0
    k_hand = q / hand_contact(load_bearing('ER16K'), outer, q, E, NU).approach_m ** 1.5
    k_in, k_out = ball_race_stiffness(load_bearing('ER16K'))
    assert (k_out if outer else k_in) == pytest.approx(k_hand, rel=0.04)


def test_harris_steel_constant():
    """Harris & Kotzalas for steel: K = 2.15e5 (sum rho)^-1/2 (delta*)^-3/2 N/mm^1.5."""
    b = load_bearing('ER16K')
    s, f = ball_race_curvatures(b.element_diameter_m, b.inner_raceway_diameter_m,
                                b.inner_groove_radius_m, outer=False)
    k_harris = 2.15e5 * (s / 1000) ** -0.5 * dimensionless_deflection(f) ** -1.5 * 1000 ** 1.5
    assert hertz_point_stiffness(s, f, E, NU) == pytest.approx(k_harris, rel=0.005)


def test_series_of_two_equal_contacts():
    # same force, deflections add: delta = 2 (F/K)^(2/3) -> K_total = K / 2^1.5
    assert series_stiffness(1e10, 1e10) == pytest.approx(1e10 / 2 ** 1.5, rel=1e-12)


def test_bad_curvature_is_rejected():
    with pytest.raises(ValueError, match='curvature'):
        hertz_point_stiffness(-1.0, 0.5, E, NU)
    with pytest.raises(ValueError, match='F\\(rho\\)'):
        ellipticity(1.2)


@pytest.mark.parametrize('outer', [False, True])
def test_6205_contact_semi_major_axis_against_hamrock_brewe(outer):
    """The contact ellipse's semi-major axis (across the rolling direction), which decides
    whether a ball spall off its rolling track meets a race, against the Hamrock & Brewe
    (1983) approximation a = (6 k^2 E_int Q R / (pi E'))^(1/3), independent of the exact
    elliptic integrals: 4 %."""
    b = load_bearing('SKF_6205_2RS')
    q = 195.0                              # the heaviest ball of a 6205 under 400 N
    a_hand = hand_contact(b, outer, q, b.material.youngs_modulus_pa,
                          b.material.poisson_ratio).semi_major_m
    c_in, c_out = ball_race_semi_major_coefficients(b)
    assert (c_out if outer else c_in) * q ** (1 / 3) == pytest.approx(a_hand, rel=0.04)
