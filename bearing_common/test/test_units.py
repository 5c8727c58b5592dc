"""bearing_common.units: conversions against their definitions."""

import math

import numpy as np
import pytest

from bearing_common.units import (
    STANDARD_GRAVITY_M_S2,
    g_to_m_s2,
    ns_to_seconds,
    rad_s_to_rpm,
    rpm_to_rad_s,
    seconds_to_ns,
)


def test_rpm_conversion():
    assert rpm_to_rad_s(60.0) == pytest.approx(2 * math.pi)       # 1 rev/s
    assert isinstance(rpm_to_rad_s(60.0), float)
    w = rpm_to_rad_s(np.array([0.0, 600.0]))
    assert w.shape == (2,) and w[1] == pytest.approx(20 * math.pi)
    assert rad_s_to_rpm(rpm_to_rad_s(1234.5)) == pytest.approx(1234.5, rel=1e-15)


def test_standard_gravity_is_the_cgpm_value():
    assert STANDARD_GRAVITY_M_S2 == 9.80665                       # exact by definition (CGPM 1901)
    assert g_to_m_s2(np.array([2.0]))[0] == pytest.approx(19.6133)


def test_nanoseconds():
    assert seconds_to_ns(1.5) == 1_500_000_000
    assert seconds_to_ns(0.1 + 0.2) == 300_000_000                  # rounded, not truncated
    # epoch-scale times to the ns (float64 x 1e9 gives 1700000000249999872)
    assert seconds_to_ns(1700000000.25) == 1_700_000_000_250_000_000
    assert ns_to_seconds(2_000_000_001) == pytest.approx(2.000000001, abs=1e-12)


def test_imperial_units_against_their_definitions():
    from bearing_common.units import HP_W, INCH_M, LBF_N, RAD_S_PER_RPM
    assert INCH_M == 0.0254                                       # exact since 1959
    assert LBF_N == pytest.approx(0.45359237 * STANDARD_GRAVITY_M_S2, rel=1e-15)
    assert HP_W == pytest.approx(550 * 0.3048 * LBF_N, rel=1e-13)   # 550 ft lbf / s
    assert RAD_S_PER_RPM == 2 * math.pi / 60


def test_conditions_are_the_bearing_health_message_constants():
    from bearing_common.catalog import CONDITIONS
    from bearing_msgs.msg import BearingHealth
    assert CONDITIONS == tuple(getattr(BearingHealth, n) for n in
                               ('CONDITION_HEALTHY', 'CONDITION_OUTER_RACE',
                                'CONDITION_INNER_RACE', 'CONDITION_BALL'))
    assert sorted(CONDITIONS) == sorted(getattr(BearingHealth, n) for n in dir(BearingHealth)
                                        if n.startswith('CONDITION_'))
