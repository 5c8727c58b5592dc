"""Cage pocket compliance: the bar stiffness and the Hertz contact in series with it."""

import math

import pytest
from scipy.optimize import brentq

from bearing_common.catalog import load_bearing
from bearing_sim.model.cage import (
    bearing_cage_pocket_stiffness,
    cage_bar_length,
    cage_pocket_stiffness,
)
from bearing_sim.model.hertz import ball_flat_stiffness
from bearing_sim.model.kernels import series_hertz_deflection, series_hertz_deflection_from

E = 2.08e11


def test_two_cantilevers_in_parallel_deflect_as_roark():
    # Roark Table 8.1 case 1a: end deflection of a cantilever y = F L^3 / (3 E I)
    w, t, bar = 3e-3, 0.6e-3, 5.5e-3
    L = bar / 2
    i = w * t ** 3 / 12
    y_one = 1.0 * L ** 3 / (3 * E * i)          # 1 N on one bar
    k = cage_pocket_stiffness(E, w, t, bar)
    assert 1.0 / k == pytest.approx(y_one / 2, rel=1e-12)      # two strips share the load
    # the laws a user can check by hand: k ~ t^3, ~ w, ~ L^-3
    assert cage_pocket_stiffness(E, w, 2 * t, bar) == pytest.approx(8 * k, rel=1e-12)
    assert cage_pocket_stiffness(E, 2 * w, t, bar) == pytest.approx(2 * k, rel=1e-12)
    assert cage_pocket_stiffness(E, w, t, 2 * bar) == pytest.approx(k / 8, rel=1e-12)


def test_er16k_bar_and_stiffness_from_the_catalog():
    b = load_bearing('ER16K')
    bar = cage_bar_length(b.pitch_diameter_m, b.element_diameter_m, b.num_elements)
    assert bar == pytest.approx(math.pi * 38.51e-3 / 9 - 7.9375e-3, rel=1e-12)   # 5.50 mm
    k = bearing_cage_pocket_stiffness(b)
    assert 1e6 < k < 1e7          # a pressed-steel pocket: far softer than steel-on-steel Hertz
    kc = ball_flat_stiffness(b.element_diameter_m, E, 0.3)
    hertz_local_at_1n = 1.5 * kc ** (2 / 3) * 1.0 ** (1 / 3)      # dF/ddelta of K d^1.5 at 1 N
    assert k < hertz_local_at_1n


@pytest.mark.parametrize('force_n', [0.01, 1.0, 30.0, 1000.0])
def test_series_deflection_against_an_independent_root(force_n):
    b = load_bearing('ER16K')
    kc = ball_flat_stiffness(b.element_diameter_m, E, 0.3)
    kw = bearing_cage_pocket_stiffness(b)
    # total deflection of the pair under force F: Hertz part + bar part
    x_true = (force_n / kc) ** (2 / 3)
    delta = x_true + force_n / kw
    x = series_hertz_deflection(delta, kc / kw)
    assert x == pytest.approx(x_true, rel=1e-9)
    # and against a bracketing root finder on the force balance
    f = brentq(lambda q: (q / kc) ** (2 / 3) + q / kw - delta, 0.0, 10 * force_n + 1.0, xtol=1e-15)
    assert kc * x ** 1.5 == pytest.approx(f, rel=1e-8)


def test_rigid_cage_is_the_plain_hertz_contact():
    assert series_hertz_deflection(2e-6, 0.0) == 2e-6


@pytest.mark.parametrize('arg', ['bar_width_m', 'sheet_thickness_m', 'bar_length_m'])
def test_bad_geometry_names_the_parameter(arg):
    kw = dict(youngs_modulus_pa=E, bar_width_m=3e-3, sheet_thickness_m=0.6e-3, bar_length_m=5e-3)
    kw[arg] = float('nan') if arg == 'bar_width_m' else 0.0
    with pytest.raises(ValueError, match=arg):
        cage_pocket_stiffness(**kw)


def test_no_room_for_a_bar_is_an_error():
    with pytest.raises(ValueError, match='no cage bar'):
        cage_bar_length(38.5e-3, 13.5e-3, 9)


@pytest.mark.parametrize('start', [0.0, 0.2, 0.9, 1.1, 3.0])
def test_warm_started_series_root_is_the_root(start):
    # the fast integrator starts the Hertz-bar Newton from the previous step's root; from
    # below or above the root (start x the root; 0 = cold start) it lands on the root
    ratio = 9.6e9 / 3.2e6       # ER16K: pocket Hertz constant / bar stiffness [m^-1/2]
    for delta in (1e-9, 1e-7, 3e-6, 5e-5):
        root = brentq(lambda x, d=delta: x + ratio * x ** 1.5 - d, 0.0, delta, xtol=1e-22,
                      rtol=1e-15)
        warm = series_hertz_deflection_from(delta, ratio, start * root)
        assert warm == pytest.approx(root, rel=1e-9), delta
