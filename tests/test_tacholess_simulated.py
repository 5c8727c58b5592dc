"""Tacho-less speed on simulated records of the CWRU stand (config/rigs/cwru_stand.yaml,
bearing_sim's simulate_recording, multibody model, 3 s after 0.5 s settling, seed 0): the
node's pipeline once with the speed given and once without any speed input. Cross-package
(bearing_sim's records through bearing_diag.dsp), so it lives in tests/.

Tolerance of a speed: 1.5 x the uncertainty the estimator states for the window
(``SpeedInfo.uncertainty``: half a bin per line, or the fit's scatter, propagated through
the comb's or the sideband fit; plus the cage slip's half range for the ball). The model's
shaft speed is exact."""
import math

import pytest

from bearing_common.catalog import load_bearing
from bearing_common.units import INCH_M
from bearing_diag.dsp.analysis import detected_fault_types, diagnose_with_and_without_speed
from bearing_sim.record import RecordSettings, simulate_recording
from bearing_sim.rig.rig_file import load_rig


def _run(condition, load, diameter_in=None, rate_hz=None, bearing='', clock=None):
    rig = load_rig('cwru_stand')
    s = RecordSettings(condition=condition, load=load, duration_s=3.0, seed=0, bearing=bearing,
                       defect_clock=clock,
                       defect_diameter_m=None if diameter_in is None else diameter_in * INCH_M,
                       rates_hz={} if rate_hz is None else {'uniaxial': rate_hz},
                       # a ball pit on its rolling track, which strikes (the rig file puts the
                       # stand's off it: docs/rig_file.md, cwru_stand)
                       defect_track_offset_m=0.0 if condition == 'ball' else None)
    rec = simulate_recording(rig, s)
    st = rec.streams[0]
    orders = load_bearing(rec.bearing).fault_orders()
    shaft = rec.shaft_speed_rad_s / (2 * math.pi)
    given, est = diagnose_with_and_without_speed(st.data_m_s2, st.sample_rate_hz, orders, shaft)
    return orders, shaft, given, est


def _locked_errors(est, shaft):
    """(|error|, stated uncertainty) of every window that proceeded on an estimate."""
    return [(abs(r.speed.shaft_hz / shaft - 1), r.speed.uncertainty)
            for r, _ in est if r.speed.shaft_hz > 0]


@pytest.mark.parametrize('load,diameter_in,rate_hz', [
    ('0 hp', None, None), ('3 hp', None, None), ('2 hp', 0.021, 48000.0)])
def test_inner_race_verdict_without_a_tachometer_equals_the_one_with_it(
        load, diameter_in, rate_hz):
    """Inner race, 0.007 in at 0 and 3 hp (12 kHz) and 0.021 in at 2 hp (48 kHz): the speed
    from the shaft comb (the rig file's fitted order lines) and BPFI's shaft-rate sidebands.
    BPFI with and without the speed, the
    speed within its tolerance in every window that proceeds, most windows proceeding. The
    stated uncertainty is at most half a 0.73 Hz bin of one line (1.3 % at 28.8 Hz: a window
    carried on by a comb hypothesis with only its fundamental standing)."""
    orders, shaft, given, est = _run('inner_race', load, diameter_in, rate_hz)
    assert 'BPFI' in detected_fault_types(given)
    assert detected_fault_types(est) == detected_fault_types(given)
    errs = _locked_errors(est, shaft)
    assert len(errs) >= 2 and len(errs) >= len(est) - 1, (len(errs), len(est))
    for e, u in errs:
        assert 0 < u < 0.013 and e <= 1.5 * u, (e, u)


def test_healthy_record_gives_nothing_either_way():
    orders, shaft, given, est = _run('healthy', '1 hp')
    assert detected_fault_types(given) == detected_fault_types(est) == []
    assert all(e <= 1.5 * u for e, u in _locked_errors(est, shaft))


@pytest.mark.parametrize('load', ['0 hp', '2 hp'])
def test_outer_race_verdict_without_a_tachometer_equals_the_one_with_it(load):
    """An outer-race spall sits in the load zone: its impacts are not modulated, so the speed
    comes from the raw shaft harmonics alone, the rig file's order lines fitted to the real
    healthy record over a floor fitted with them. BPFO with and without the speed, every
    window proceeding on the shaft comb, each within its tolerance."""
    orders, shaft, given, est = _run('outer_race', load)
    assert 'BPFO' in detected_fault_types(given)
    assert detected_fault_types(est) == detected_fault_types(given)
    errs = _locked_errors(est, shaft)
    assert len(errs) == len(est), (len(errs), len(est))
    assert all(e <= 1.5 * u for e, u in errs), errs
    assert all(r.speed.estimate.source.startswith('comb') for r, _ in est)


def test_ball_speed_from_the_cage_sidebands_within_its_tolerance():
    """Ball spall at 3 hp: the windows that proceed do so on the shaft comb (the rig file's
    order lines) or the cage modulation of 2 x BSF (comb+BSF, BSF sidebands), never on a
    BPFI reading of the cage sidebands, each within its tolerance (which holds the cage slip
    where the cage gave the speed). The cage sidebands alone, without shaft lines:
    bearing_diag/test/dsp/test_speed.py."""
    orders, shaft, given, est = _run('ball', '3 hp')
    errs = _locked_errors(est, shaft)
    assert errs
    for e, u in errs:
        assert e <= 1.5 * u, (e, u)
    assert all(r.speed.estimate.source in ('comb', 'comb+BSF', 'BSF sidebands')
               for r, _ in est if r.speed.shaft_hz > 0), \
        [r.speed.estimate.source for r, _ in est]


def test_ball_cage_sidebands_do_not_override_the_shaft_comb():
    """Ball spall at 2 hp: 2 x BSF carries FTF sidebands, a pattern that read as BPFI's
    shaft-rate sidebands gives a shaft at FTF x the speed (0.40 x, 60 % off). The shaft comb
    (the rig file's order lines) locks on the true speed; the pattern must not override it:
    every window within its tolerance, BSF with and without the speed."""
    orders, shaft, given, est = _run('ball', '2 hp')
    assert detected_fault_types(given) == detected_fault_types(est) == ['BSF']
    errs = _locked_errors(est, shaft)
    assert len(errs) == len(est)
    for e, u in errs:
        assert e <= 1.5 * u, (e, u)


@pytest.mark.parametrize('load', ['0 hp', '3 hp'])
def test_a_striking_ball_pit_is_found_without_a_tachometer(load):
    """The drive end's 0.021 in ball pit on its track rings long (mount damping 0.04) and
    strikes both races: its SES holds 2 x BSF - FTF, which is 2 x BPFI of a shaft at the cage
    rate, among its strongest lines while 2 x BSF itself is not, and its raw spectrum holds
    lines every FTF, 5 / 10 FTF within a bin of 2 / 4 x the shaft. Before: 'BPFI sidebands'
    put the shaft at 0.4 x the speed (3 hp) or the comb, pulled 1.2 % (0 hp), missed the
    ball; the comb+BSF windows were up to 1.6 x their stated uncertainty off. Now: BSF with
    and without the speed, every window that proceeds within its tolerance."""
    orders, shaft, given, est = _run('ball', load, 0.021)
    assert detected_fault_types(given) == detected_fault_types(est) == ['BSF'], (
        detected_fault_types(given), detected_fault_types(est))
    errs = _locked_errors(est, shaft)
    assert len(errs) >= 2
    for e, u in errs:
        assert e <= 1.5 * u, (e, u)


@pytest.mark.parametrize('bearing,condition,load,diameter_in,clock,want', [
    ('fan_end', 'ball', '0 hp', 0.007, None, ['BSF']),
    ('fan_end', 'ball', '3 hp', 0.021, None, ['BSF']),
    ('fan_end', 'outer_race', '0 hp', 0.021, None, ['BPFO']),
    ('fan_end', 'inner_race', '3 hp', 0.014, None, ['BPFI']),
    ('drive_end', 'ball', '1 hp', 0.014, None, ['BSF']),
    ('drive_end', 'outer_race', '3 hp', 0.021, None, ['BPFO']),
    ('drive_end', 'outer_race', '1 hp', 0.021, 3.0, ['BPFO'])])
def test_every_size_and_either_bearing_gives_the_defect_alone_either_way(
        bearing, condition, load, diameter_in, clock, want):
    """The fan-end SKF 6203 (fault orders near integers: BPFO 3.053, BPFI 4.947, 2 BSF 3.988)
    and the drive-end SKF 6205, 0.007-0.021 in: exactly the defect's fault type with the speed
    given and without any speed. Before: the 6203's balls, spinning 7.3-8.4 % slow in the
    model, showed FTF (2 BSF outside the -7 % then declarable); its 0.021 in outer race showed
    BPFI beside BPFO (2 BPFO - 3 FTF lies 0.3 % above BPFI); its 0.014 in inner race at 3 hp a
    BPFO, with the speed given only, made of BPFI's shaft sidebands; and, once the ball's
    range reached -9 %, the drive end's 0.021 in outer race at 3 o'clock (1 hp) a BSF beside
    BPFO: its "2 BSF" is BPFO + 2 FTF, 7.1 % below kinematic, while BPFO sits at -0.02 %."""
    orders, shaft, given, est = _run(condition, load, diameter_in, bearing=bearing, clock=clock)
    assert detected_fault_types(given) == detected_fault_types(est) == want, (
        detected_fault_types(given), detected_fault_types(est))
    assert all(e <= 1.5 * u for e, u in _locked_errors(est, shaft))
