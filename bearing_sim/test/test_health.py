"""Health parameters -> model defect (bearing_sim.health), by table."""
import math

import pytest

from bearing_common.catalog import load_bearing
from bearing_sim.health import defect_fields, health_defect, updated_health

ER16K = load_bearing('ER16K')
H0 = {'condition': 'healthy', 'defect_diameter_m': 2e-3, 'defect_depth_m': 0.2e-3,
      'defect_width_m': 0.0, 'defect_angle_rad': -math.pi / 2}


def test_healthy_has_no_defect_and_zero_fields():
    assert health_defect(H0, ER16K) is None
    assert set(defect_fields(H0).values()) == {0.0}


def test_damaged_width_zero_means_the_diameter():
    h = updated_health(H0, [('condition', 'outer_race'), ('unrelated', 1)])
    d = health_defect(h, ER16K)
    assert d.kind == 'outer_race' and d.diameter_m == 2e-3 and d.depth_m == 0.2e-3
    assert defect_fields(h)['defect_width_m'] == 2e-3


@pytest.mark.parametrize('changes, text', [
    ([('condition', 'cracked')], "condition 'cracked' is not one of"),
    ([('defect_depth_m', math.nan)], 'defect_depth_m must be a finite number'),
])
def test_invalid_changes_name_the_parameter(changes, text):
    with pytest.raises(ValueError, match=text):
        updated_health(H0, changes)


def test_a_spall_deeper_than_the_ring_names_the_defect_parameters():
    h = updated_health(H0, [('condition', 'outer_race'), ('defect_depth_m', 0.009)])
    with pytest.raises(ValueError, match='parameters condition/defect_'):
        health_defect(h, ER16K)
