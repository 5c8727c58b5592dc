"""A simulated ball spall through the diagnostic pipeline: reported as BSF, never as an inner-
or outer-race fault (model + dsp, hence a cross-package test)."""

import math

import pytest

from bearing_common.catalog import load_bearing
from bearing_common.units import INCH_M
from bearing_diag.dsp.analysis import diagnose_recording
from bearing_sim.model import Defect, ModelConfig
from bearing_sim.model.run import simulate


def test_simulated_ball_defect_is_bsf_not_bpfi():
    """bearing_sim reduced model, SKF 6205, ball spall, 1797 rpm, 25.6 kHz, 2.2 s (first
    0.2 s dropped), speed given, the node's defaults with a 0.25 s hop. Before the ball
    pattern rule (bearing_diag.dsp.detection, step 9) BPFI was detected in every window
    but the first: 2 BSF + 2 FTF, slipped 1.5 %, lies in BPFI's slip range."""
    orders = load_bearing('SKF_6205_2RS').fault_orders()
    cfg = ModelConfig(bearing='SKF_6205_2RS', mode='reduced', output_rate_hz=25600.0,
                      defect=Defect(kind='ball'))
    w = 1797 * 2 * math.pi / 60
    _, acc, _ = simulate(cfg, [0.0, 10.0], [w, w], 2.2, keep_states=False)
    x = acc[int(0.2 * 25600):].T
    out = diagnose_recording(x, 25600.0, orders, 1797 / 60)
    det = {k: sum(any(d.detected for d in dets if d.fault_type == k) for _, dets in out)
           for k in orders}
    assert det['BSF'] >= len(out) - 1
    assert det['BPFI'] == 0 and det['BPFO'] == 0, det


def test_multibody_ball_defect_is_bsf_not_bpfi():
    """bearing_sim multibody model (ball dynamics, cage, contact), SKF 6205, ball spall, 1797
    rpm, 25.6 kHz, 2.2 s (first 0.2 s dropped), speed given, the node's defaults with a 0.25 s
    hop: 3 windows. Its balls spin 3.7-4 % slower than kinematic while the cage is 1.8 % slow,
    so 2 x BSF lies outside the race faults' 3 % slip range; the ball pattern is searched
    down to twice that (detection.BALL_SPIN_SLIP). Before: BPFI in 2 of 3 windows (2 BSF +
    2 FTF), FTF in 2, BSF in none. The persistence needs 2 windows, so BSF can be detected in
    at most 2 of the 3."""
    orders = load_bearing('SKF_6205_2RS').fault_orders()
    cfg = ModelConfig(bearing='SKF_6205_2RS', mode='multibody', output_rate_hz=25600.0,
                      defect=Defect(kind='ball'))
    w = 1797 * 2 * math.pi / 60
    _, acc, _ = simulate(cfg, [0.0, 10.0], [w, w], 2.2, keep_states=False)
    x = acc[int(0.2 * 25600):].T
    out = diagnose_recording(x, 25600.0, orders, 1797 / 60)
    det = {k: sum(any(d.detected for d in dets if d.fault_type == k) for _, dets in out)
           for k in orders}
    assert len(out) == 3
    assert det['BSF'] == 2, det
    assert det['BPFI'] == 0 and det['BPFO'] == 0 and det['FTF'] == 0, det


@pytest.mark.parametrize('size_in,load', [(0.007, '1 hp'), (0.014, '3 hp'), (0.021, '0 hp')])
def test_cwru_stand_ball_defect_is_bsf_with_the_speed_given(size_in, load):
    """simulate_record's library (bearing_sim.record), the cwru_stand rig, multibody model, a
    ball spall of a CWRU size at a CWRU load, 3 s at 12 kHz, the drive-end channel, speed given,
    the node's defaults. The model's balls spin 5.4-6.2 % slower than kinematic on the stand's
    light loads while the cage is within 0.3 % (detection.BALL_SPIN_SLIP), and its envelope
    carries 2 x BSF with +/- 1, 2 FTF sidebands at 15-22 dB. Before the cage-modulation rules
    these records read BPFO (0.007 in at 1 hp: a ball line 2 BSF - 2 FTF near BPFO), BPFI
    (0.021 in at 0 hp: 2 BSF + 2 FTF, modulated at FTF, not at the shaft rate) or FTF (the
    cage modulation taken for a cage fault). BSF is detected in every window after the first
    (persistence 2), no other fault in any."""
    from bearing_sim.record import RecordSettings, simulate_recording
    from bearing_sim.rig.rig_file import load_rig
    # the pit on the ball's rolling track, so that it strikes (the rig file puts the stand's
    # off it, where it strikes nothing: docs/rig_file.md, cwru_stand)
    rec = simulate_recording(load_rig('cwru_stand'), RecordSettings(
        condition='ball', defect_diameter_m=size_in * INCH_M, load=load, duration_s=3.0,
        defect_track_offset_m=0.0))
    st = rec.streams[0]
    x = st.data_m_s2[st.channel_names.index('drive_end')]
    orders = load_bearing('SKF_6205_2RS').fault_orders()
    out = diagnose_recording(x, st.sample_rate_hz, orders, rec.shaft_hz, hop_s=None, flush=True)
    det = {k: [any(d.detected for d in dets if d.fault_type == k) for _, dets in out]
           for k in orders}
    assert len(out) >= 6
    assert all(det['BSF'][1:]), det['BSF']
    assert not any(det['BPFO'] + det['BPFI'] + det['FTF']), det
