"""Static load sharing (Stribeck) and its dynamic counterpart in the multi-body model."""

import math

import numpy as np
import pytest

from bearing_sim.model import BearingModel, ModelConfig
from bearing_sim.model.load_sharing import ball_loads


def test_stribeck_zero_clearance():
    # Stribeck: Q_max ~ 4.37 F_r / Z; 9 discrete balls, one at the bottom:
    # F_r = Q_max (1 + 2 cos(40)^2.5 + 2 cos(80)^2.5) -> Q_max Z / F_r = 4.385
    loads, e = ball_loads(1000.0, 1e10, 9)
    expected = 9 / (1 + 2 * math.cos(math.radians(40)) ** 2.5
                    + 2 * math.cos(math.radians(80)) ** 2.5)
    assert loads.max() * 9 / 1000.0 == pytest.approx(expected, rel=1e-6)
    assert loads.max() * 9 / 1000.0 == pytest.approx(4.37, rel=0.01)
    # deflection of the bottom ball: Q = K delta^1.5
    assert e == pytest.approx((loads.max() / 1e10) ** (2 / 3), rel=1e-6)


def test_clearance_narrows_the_load_zone():
    l0, _ = ball_loads(1000.0, 1e10, 9, 0.0)
    l1, _ = ball_loads(1000.0, 1e10, 9, 10e-6)
    assert np.count_nonzero(l1) < np.count_nonzero(l0)
    assert l1.max() > l0.max()


def test_dynamic_model_shares_load_like_stribeck():
    """Multi-body model turning slowly (10 rpm), 2 kN: the largest ball-race force of the
    first 20 ms, when ball 0 sits at the bottom, equals the static value within 3 %."""
    cfg = ModelConfig(radial_load_n=2000.0, output_rate_hz=25600.0)
    m = BearingModel(cfg)
    w = 10 * 2 * math.pi / 60
    blk = m.advance(512, [0.0, 1.0], [w, w])
    f_total = 2000.0 + (cfg.bearing_data.inner_ring_mass_kg + cfg.shaft_mass_kg) * 9.80665
    q_static = f_total / 9 * 9 / (1 + 2 * math.cos(math.radians(40)) ** 2.5
                                  + 2 * math.cos(math.radians(80)) ** 2.5)
    assert np.median(blk.states['max_contact_force_n']) == pytest.approx(q_static, rel=0.03)
