"""Defect geometry through the model to the envelope spectrum: each defect kind excites its
characteristic line (model + dsp, hence a cross-package test)."""

import math

import numpy as np
import pytest

from bearing_diag.dsp.envelope import envelope_spectrum
from bearing_diag.dsp.spectrum import refine_peak
from bearing_sim.model import Defect, ModelConfig
from bearing_sim.model.run import simulate


def _ses_peak(kind, order, rpm=600.0, dur=2.0):
    cfg = ModelConfig(mode='reduced', output_rate_hz=25600.0, cage_slip=0.0,
                      defect=Defect(kind=kind))
    w = rpm * 2 * math.pi / 60
    _, acc, _ = simulate(cfg, [0.0, 10.0], [w, w], dur + 0.2, keep_states=False)
    y = acc[int(0.2 * 25600):, 1]
    f, s = envelope_spectrum(y, 25600.0, 1000.0, 8000.0)
    th = order * rpm / 60
    fp, _ = refine_peak(f, s, th, 0.05 * th)
    return fp, th


@pytest.mark.parametrize('kind,key,mult',
                         [('outer_race', 'BPFO', 1.0), ('inner_race', 'BPFI', 1.0),
                                           ('ball', 'BSF', 2.0)])
def test_defect_kind_excites_its_characteristic_frequency(kind, key, mult):
    """Reduced mode without slip: the envelope line sits at the kinematic frequency
    (ball spall: it hits both races once per spin turn, 2 x BSF). Resolution 0.5 Hz;
    tolerance 1 %."""
    from bearing_common.catalog import load_bearing
    order = mult * load_bearing('ER16K').fault_orders()[key]
    fp, th = _ses_peak(kind, order)
    assert fp == pytest.approx(th, rel=0.01)


def test_inner_race_defect_moves_with_the_inner_ring():
    """An inner-race spall passes the load zone once per shaft turn: the envelope has
    sidebands at BPFI +- shaft frequency (an outer-race spall has none)."""
    cfg = ModelConfig(mode='reduced', output_rate_hz=25600.0, cage_slip=0.0,
                      defect=Defect(kind='inner_race'))
    w = 600 * 2 * math.pi / 60
    _, acc, _ = simulate(cfg, [0.0, 10.0], [w, w], 2.2, keep_states=False)
    f, s = envelope_spectrum(acc[int(0.2 * 25600):, 1], 25600.0, 1000.0, 8000.0)
    fp, a_line = refine_peak(f, s, 54.28, 1.0)
    _, a_side = refine_peak(f, s, 54.28 - 10.0, 0.6)
    floor = np.median(s[(f > 20) & (f < 100)])
    assert a_side > 5 * floor


@pytest.mark.parametrize('bearing,kind,key,mult,tol', [
    ('ER16K', 'inner_race', 'BPFI', 1.0, 0.005),
    ('SKF_6205_2RS', 'outer_race', 'BPFO', 1.0, 0.005),
    ('SKF_6205_2RS', 'inner_race', 'BPFI', 1.0, 0.005),
])
def test_multibody_lines_from_the_dynamics(bearing, kind, key, mult, tol):
    """Multi-body mode (cage speed and ball spin from the dynamics, not imposed): the
    envelope line of each defect lies near the kinematic value (published CWRU 6205
    multiples: BPFO 3.5848, BPFI 5.4152). 2 s at 600 rpm, sub-bin peak. Tolerance 0.5 %
    (the cage's dynamic slip is < 0.3 %)."""
    from bearing_common.catalog import load_bearing
    order = mult * load_bearing(bearing).fault_orders()[key]
    cfg = ModelConfig(bearing=bearing, output_rate_hz=25600.0, defect=Defect(kind=kind))
    w = 600 * 2 * math.pi / 60
    _, acc, _ = simulate(cfg, [0.0, 10.0], [w, w], 2.2, keep_states=False)
    f, s = envelope_spectrum(acc[int(0.2 * 25600):, 1], 25600.0, 1000.0, 8000.0)
    th = order * 10.0
    fp, _ = refine_peak(f, s, th, 0.03 * th)
    assert fp == pytest.approx(th, rel=tol)


def test_ball_defect_follows_the_ball_rotation():
    """A ball spall hits the races twice per ball turn relative to the cage. An unloaded
    ball skids (oil drag, light-load Newtonian traction), so its mean rate is below the
    kinematic 2 x BSF and varies once per cage turn: the envelope is a comb
    ``2 f_rel + k FTF`` around the ball's mean relative rotation rate f_rel taken from the
    model's ball-spin state. The strongest envelope line within +-3 % of the kinematic
    2 x BSF must be one of its teeth (within 5 % of the tooth spacing FTF), and the comb's
    centre must lie below the kinematic line (skid) but within 20 % of it."""
    cfg = ModelConfig(output_rate_hz=25600.0, defect=Defect(kind='ball'))
    w = 600 * 2 * math.pi / 60
    _, acc, st = simulate(cfg, [0.0, 10.0], [w, w], 2.2)
    i0 = int(0.2 * 25600)
    f, s = envelope_spectrum(acc[i0:, 1], 25600.0, 1000.0, 8000.0)
    th = 2.0 * cfg.bearing_data.fault_orders()['BSF'] * 10.0
    fp, _ = refine_peak(f, s, th, 0.03 * th)
    rel = np.abs(st['ball_spin_rad_s'][i0:, 0] - st['cage_speed_rad_s'][i0:])
    f_pred = 2.0 * rel.mean() / (2.0 * math.pi)
    ftf = st['cage_speed_rad_s'][i0:].mean() / (2.0 * math.pi)
    k = (fp - f_pred) / ftf
    assert abs(k - round(k)) < 0.05
    assert 0.8 * th < f_pred < th
