"""EHL film, contact half-width, light-load traction and traction relaxation."""

import math

import numpy as np
import pytest
from hamrock_brewe import hand_contact

from bearing_common.catalog import load_bearing
from bearing_sim.model import BearingModel, ModelConfig
from bearing_sim.model import kernels as kn
from bearing_sim.model.ehl import central_film_thickness, film_coefficients
from bearing_sim.model.hertz import (
    ball_race_curvatures,
    ball_race_half_width_coefficients,
    contact_half_width_coefficient,
)

E, NU = 2.08e11, 0.3


def test_half_width_of_sphere_on_flat_is_classical_hertz():
    # circular contact: a = (3 F R / (4 E*))^(1/3), 1/E* = 2 (1 - nu^2) / E (Johnson Eq. 4.22)
    d, f = 7.9375e-3, 100.0
    e_star = E / (2 * (1 - NU ** 2))
    a = (3 * f * (d / 2) / (4 * e_star)) ** (1 / 3)
    assert (contact_half_width_coefficient(4 / d, 0.0, E, NU) * f ** (1 / 3)
            == pytest.approx(a, rel=1e-9))


@pytest.mark.parametrize('outer', [False, True])
def test_er16k_half_width_against_hamrock_brewe(outer):
    """Hamrock & Brewe (1983) approximations, b = (6 E_int Q R / (pi k E'))^(1/3); their
    accuracy is ~1-3 %: tolerance 3 %."""
    q = 100.0
    b_hand = hand_contact(load_bearing('ER16K'), outer, q, E, NU).semi_minor_m
    c_in, c_out = ball_race_half_width_coefficients(load_bearing('ER16K'))
    assert (c_out if outer else c_in) * q ** (1 / 3) == pytest.approx(b_hand, rel=0.03)


def test_film_thickness_scaling_and_magnitude():
    """Hamrock-Dowson: h ~ u^0.67 Q^-0.067; for a ball bearing in a VG68 oil at ~0.5 m/s
    the film is a few tenths of a micrometre (Harris & Kotzalas ch. 12: 0.1-1 um)."""
    args = dict(rx_m=3.2e-3, kappa=10.0, viscosity_pa_s=0.06, pressure_viscosity_pa_inv=2e-8,
                reduced_modulus_pa=E / (1 - NU ** 2))
    h = central_film_thickness(0.5, 100.0, **args)
    assert 0.1e-6 < h < 1e-6
    assert central_film_thickness(1.0, 100.0, **args) / h == pytest.approx(2 ** 0.67, rel=1e-9)
    assert central_film_thickness(0.5, 1000.0, **args) / h == pytest.approx(10 ** -0.067, rel=1e-9)


def _inner_film():
    b = load_bearing('ER16K')
    (c_h, c_p), _ = film_coefficients(b)
    return b, c_h, c_p


def test_traction_knee_limits():
    """Heavy load (p ~ 1 GPa): the catalog curve alone. Light load: the initial slope
    mu / SR equals the Newtonian film's shear stress eta(p) u_r / h over the mean pressure,
    from the film thickness and the Barus viscosity computed independently here."""
    b, c_h, c_p = _inner_film()
    lub = b.lubricant
    knee, mu = lub.traction_sr_knee, lub.traction_mu_max
    u = 0.5
    s_heavy = kn.traction_knee(knee, mu, 240.0 ** (1 / 3), u ** -0.33, c_h, c_p,
                               lub.dynamic_viscosity_pa_s, lub.pressure_viscosity_pa_inv)
    assert s_heavy == pytest.approx(knee, rel=1e-3)
    q = 1.0
    s_light = kn.traction_knee(knee, mu, q ** (1 / 3), u ** -0.33, c_h, c_p,
                               lub.dynamic_viscosity_pa_s, lub.pressure_viscosity_pa_inv)
    # independent: b and a = kappa b from Hertz, h from Hamrock-Dowson, eta from Barus
    s, f = ball_race_curvatures(b.element_diameter_m, b.inner_raceway_diameter_m,
                                b.inner_groove_radius_m, outer=False)
    from bearing_sim.model.hertz import ellipticity
    kappa = ellipticity(f)
    bb = contact_half_width_coefficient(s, f, E, NU) * q ** (1 / 3)
    p_mean = q / (math.pi * kappa * bb * bb)
    rb, ri = 0.5 * b.element_diameter_m, 0.5 * b.inner_raceway_diameter_m
    h = central_film_thickness(u, q, 1 / (1 / rb + 1 / ri), kappa, lub.dynamic_viscosity_pa_s,
                               lub.pressure_viscosity_pa_inv, E / (1 - NU ** 2))
    eta = lub.dynamic_viscosity_pa_s * math.exp(lub.pressure_viscosity_pa_inv * p_mean)
    slope_newton = eta * u / (h * p_mean)
    slope = mu / s_light
    assert 1 / slope == pytest.approx(knee / mu + 1 / slope_newton, rel=1e-6)
    assert s_light > 10 * knee      # a ball at 1 N is gripped far more softly


def test_traction_relaxation_time_is_the_transit_time():
    """Backward-Euler relaxation of the traction after a step in slip: 63 % of the step after
    tau = 2 b / u (first order, dt << tau: error < 1 %)."""
    dt, b, u = 2.5e-6, 50e-6, 0.4
    tau = 2 * b / u
    lam = kn.traction_relaxation_weight(dt, b, u)
    n = int(round(tau / dt))
    assert 1 - (1 - lam) ** n == pytest.approx(1 - math.exp(-1), rel=0.01)


def test_ball_diameters_follow_the_grade_and_the_seed():
    """Each ball's radius excess lies within +-V/4 (diameter within +-V/2, ISO 3290 lot
    variation V); the seed reproduces the set, another seed changes it; a larger ball
    starts with a larger load (static equilibrium)."""
    w = [62.8]
    def radii(seed, v=0.5e-6):
        m = BearingModel(
            ModelConfig(output_rate_hz=25600.0, seed=seed, ball_diameter_variation_m=v))
        m.advance(1, [0.0], w)
        return m._B[:, kn.B_DR].copy()
    r0 = radii(0)
    assert np.all(np.abs(r0) <= 0.25 * 0.5e-6) and np.ptp(r0) > 0
    assert np.array_equal(r0, radii(0))
    assert not np.array_equal(r0, radii(1))
    assert np.all(radii(0, 0.0) == 0.0)
    with pytest.raises(ValueError, match='ball_diameter_variation_m'):
        ModelConfig(ball_diameter_variation_m=-1e-6)


def test_tanh_fast_is_tanh_to_double_precision():
    # the fast integrator's traction law uses kernels.tanh_fast instead of libm's tanh
    x = np.concatenate([np.linspace(-30.0, 30.0, 20001), np.logspace(-12, 1.5, 2001),
                        -np.logspace(-12, 1.5, 2001), [0.0, 0.5, -0.5, 0.5 + 1e-12]])
    got = np.array([kn.tanh_fast(v) for v in x])
    ref = np.tanh(x)
    assert np.all(np.abs(got - ref) <= 2e-15 * np.abs(ref) + 1e-300)


@pytest.mark.parametrize('x', [-40.0, -3.0, -0.4, -1e-6, 0.0, 1e-6, 0.2, 2.0, 40.0])
def test_film_traction_secant_slope_opposes_the_slip(x):
    # same coefficient as the reference's film step; slope per newton mu_max lam tanh(x) /
    # (x s u) (secant through the origin), which tends to the tangent mu_max lam / (s u) at x -> 0
    scale, roll, n, mu_old, mu_max, lam = 0.02, 0.1, 200.0, 0.01, 0.06, 0.3
    slip = x * scale * roll
    f_ref, _ = kn.film_traction(slip, roll, n, mu_old, scale, mu_max, lam)
    mu, g = kn.film_traction_secant(slip, roll, mu_old, scale, mu_max, lam)
    assert mu * n == pytest.approx(f_ref, rel=1e-14, abs=1e-15)
    sec = lam * mu_max * (math.tanh(x) / x if x != 0.0 else 1.0) / (scale * roll)
    assert g == pytest.approx(sec, rel=1e-9) and g > 0.0


@pytest.mark.parametrize('r', [0.01, 0.5, 1.0, 1.5, 10.0, 1e4])
def test_film_theta_weight(r):
    # theta 1/2 up to dt = tau, then 1 - tau / (2 dt); lam = backward-Euler weight at theta dt
    b, u = 84e-6, 0.58
    dt = r * 2 * b / u
    th, ith, lam = kn.film_theta_weight(dt, b, u)
    assert th == pytest.approx(0.5 if r <= 1.0 else 1.0 - 0.5 / r, rel=1e-12)
    assert ith * th == pytest.approx(1.0, rel=1e-12)
    assert lam == pytest.approx(kn.traction_relaxation_weight(th * dt, b, u), rel=1e-12)


@pytest.mark.parametrize('r', [0.01, 0.5, 1.0, 1.5])
@pytest.mark.parametrize('x', [-3.0, -0.5, -0.2, -1e-6, 0.0, 1e-6, 0.3, 0.5, 2.0])
def test_film_step_fast_is_theta_weight_then_secant(r, x):
    # the fast kernel's fused film step (one division where theta = 1/2 and |x| <= 1/2) gives
    # the values of film_theta_weight followed by film_traction_secant, to rounding
    b, u, scale, mu_old, mu_max = 84e-6, 0.58, 0.02, 0.01, 0.06
    dt = r * 2 * b / u
    slip = x * scale * u
    th, ith, lam = kn.film_theta_weight(dt, b, u)
    mu_ref, g_ref = kn.film_traction_secant(slip, u, mu_old, scale, mu_max, lam)
    got = kn.film_step_fast(dt, b, slip, u, mu_old, scale, mu_max)
    assert got[0] == th and got[1] == ith
    assert got[2] == pytest.approx(mu_ref, rel=1e-13, abs=1e-16)
    assert got[3] == pytest.approx(g_ref, rel=1e-13)
