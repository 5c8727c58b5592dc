"""A ball spall off its rolling track: where it stops meeting the races, and what the model
gives then (the damaged bearing's defect noise, no impacts)."""

import math

import numpy as np
import pytest

from bearing_common.catalog import load_bearing
from bearing_sim.model import BearingModel, Defect, ModelConfig
from bearing_sim.model.defect_geometry import ball_spall_meets_races
from bearing_sim.model.hertz import ball_race_semi_major_coefficients
from bearing_sim.model.load_sharing import ball_loads

FS = 25600.0
LOAD = 500.0
PIT = 0.3e-3                # ER16K ball spall 0.3 mm long, 0.1 mm deep


def _semi_major_m():
    """Semi-major axis of the heaviest-loaded ER16K ball's widest race contact at LOAD."""
    from bearing_sim.model.hertz import ball_race_stiffness, series_stiffness
    b = load_bearing('ER16K')
    q, _ = ball_loads(LOAD, series_stiffness(*ball_race_stiffness(b)), b.num_elements,
                      b.radial_clearance_m)
    return max(ball_race_semi_major_coefficients(b)) * q.max() ** (1 / 3)


def _run(offset=None, **kw):
    d = None if offset is None else Defect('ball', PIT, 0.1e-3, track_offset_m=offset)
    m = BearingModel(ModelConfig(mode='reduced', output_rate_hz=FS, radial_load_n=LOAD,
                                 defect=d, **kw))
    return m, m.advance(5120, [0.0], [2 * np.pi * 20.0]).accel_m_s2


def _kurtosis(x):
    x = x - x.mean()
    return float(np.mean(x ** 4) / np.mean(x ** 2) ** 2)


def test_the_band_edge_is_the_contact_semi_major_axis_plus_half_the_pit():
    assert ball_spall_meets_races(0.0, 1e-4, 5e-4)
    assert ball_spall_meets_races(5.49e-4, 1e-4, 5e-4)
    assert not ball_spall_meets_races(5.5e-4, 1e-4, 5e-4)


def test_a_pit_off_the_track_strikes_nothing_and_one_on_its_edge_does():
    edge = _semi_major_m() + 0.5 * PIT
    _, healthy = _run()
    m_off, off = _run(1.01 * edge)
    m_in, edge_in = _run(0.99 * edge)
    _, on = _run(0.0)
    assert not m_off.defect_meets_races and m_in.defect_meets_races
    # off the track and without defect noise the bearing is the healthy one, bit for bit
    assert np.array_equal(off, healthy)
    # anywhere in the band the pit strikes as one on the track: the planar model has no
    # partial overlap, so the streams are identical; and they are impulsive (healthy ~3)
    assert np.array_equal(edge_in, on)
    assert _kurtosis(on[:, 1]) > 2 * _kurtosis(healthy[:, 1])


def test_off_the_track_the_damaged_bearing_keeps_its_defect_noise():
    edge = _semi_major_m() + 0.5 * PIT
    _, healthy = _run(defect_noise_force_n=1.0)
    _, off = _run(2 * edge, defect_noise_force_n=1.0)
    extra = off - healthy
    assert np.std(extra) > 0.0
    # Gaussian floor, no impacts: kurtosis of a white force through a linear block, 3 +- 0.3
    assert _kurtosis(extra[:, 1]) == pytest.approx(3.0, abs=0.3)


def test_track_offset_errors_name_the_field():
    with pytest.raises(ValueError, match='track_offset_m is for a ball spall only'):
        Defect('outer_race', PIT, 0.1e-3, track_offset_m=1e-3)
    with pytest.raises(ValueError, match='track_offset_m must be >= 0'):
        Defect('ball', PIT, 0.1e-3, track_offset_m=-1e-3)
    with pytest.raises(ValueError, match='track_offset_m must be finite'):
        Defect('ball', PIT, 0.1e-3, track_offset_m=math.nan)
    pole = 0.25 * math.pi * load_bearing('ER16K').element_diameter_m
    with pytest.raises(ValueError, match='quarter of its circumference'):
        BearingModel(ModelConfig(mode='reduced', output_rate_hz=FS,
                                 defect=Defect('ball', PIT, 0.1e-3,
                                               track_offset_m=1.01 * pole)))
