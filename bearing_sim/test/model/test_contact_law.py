"""Seed Eq. 1: Hertz contact with Lankarani-Nikravesh dissipation."""


import pytest

from bearing_sim.model.kernels import hertz_damped_force


def test_static_part_is_hertz():
    assert hertz_damped_force(1e-5, 0.0, 1e10, 0.5, 0.27) == pytest.approx(1e10 * 1e-5 ** 1.5)
    assert hertz_damped_force(1e-5, -10.0, 1e10, 0.5, 0.27) == 0.0        # no adhesion


def _bounce(ce, v_in=0.3, m=2e-3, k=1e10):
    """Ball of mass m hitting a Hertz wall at v_in: exit speed / entry speed."""
    dfac = 3 * (1 - ce ** 2) / 4
    x, v = 0.0, v_in            # x = penetration, v = d x / d t (> 0 approaching)
    dt = 1e-9
    while True:
        f = hertz_damped_force(x, v, k, v_in, dfac) if x > 0 else 0.0
        v -= dt * f / m
        x += dt * v
        if x < 0 and v < 0:
            return -v / v_in


@pytest.mark.parametrize('ce,tol', [(0.95, 0.01), (0.9, 0.02), (0.8, 0.07)])
def test_impact_restitution(ce, tol):
    """Lankarani-Nikravesh's damping is derived for c_e near 1 (energy balance at low
    dissipation) and dissipates too little for lower c_e (Flores et al., Nonlinear Dyn. 2011):
    the simulated restitution matches c_e within 1 % at 0.95, 2 % at 0.9, and lies above it
    by less than 7 % at 0.8 (the model's default: 0.85 results)."""
    e = _bounce(ce)
    assert e == pytest.approx(ce, rel=tol)
    assert ce <= e < 1.0
