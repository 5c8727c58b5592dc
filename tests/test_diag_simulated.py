"""Diagnostics on data from the bearing model (bearing_sim.model, reduced mode).

The model's outer-race spall makes impacts at the ball pass frequency of its cage speed.
With ``cage_slip = 0`` that is the kinematic BPFO of the catalog (seed Eq. 11), the
"theory" of the seed's Tables 2-3; with the default 1 % slip it is 1 % lower. Each record
is 60 shaft turns (the seed's test length: 36/18/9/6 s) analysed as one window.
Tolerance 0.5 % (the Table 2 goal); the resolution is 1/60 of the shaft order, i.e. 0.47 % of
BPFO per bin, so this also checks the sub-bin peak estimate.
"""
import numpy as np
import pytest

from bearing_common.catalog import load_bearing
from bearing_diag.dsp.analysis import AnalysisConfig, analyze_window

FS = 25600.0
ER16K = load_bearing('ER16K').fault_orders()


def simulate(speed_t_s, speed_rpm, duration_s, cage_slip=0.0, defect=True):
    from bearing_sim.model import BearingModel, Defect, ModelConfig
    cfg = ModelConfig(bearing='ER16K', radial_load_n=500.0, mode='reduced', output_rate_hz=FS,
                      seed=1, cage_slip=cage_slip,
                      defect=(Defect(kind='outer_race', diameter_m=2e-3, depth_m=0.2e-3) if defect
                              else None))
    m = BearingModel(cfg)
    blk = m.advance(int(round(duration_s * FS)), speed_t_s, np.asarray(speed_rpm) * 2 * np.pi / 60)
    x = blk.accel_m_s2.T                                      # (2, n): x horizontal,
                                                              # y vertical (load)
    # What a sensor records: the rig's PCB 356A17 electrical noise (datasheet resolution).
    from bearing_sim.rig.sensors import sensor_model, white_noise_rms
    return x + np.random.default_rng(7).normal(0.0, white_noise_rms(sensor_model('PCB_356A17'),
                                                                    FS), x.shape)


@pytest.mark.parametrize('rpm', [100, 200, 400, 600])
def test_bpfo_and_2x_bpfo_within_half_a_percent_of_theory(rpm):
    shaft_hz = rpm / 60.0
    x = simulate([0.0], [rpm], 60 / shaft_hz)
    res = analyze_window(x, FS, 0.0, AnalysisConfig(), ER16K, shaft_hz)
    ev = res.evidence[1]                                      # vertical channel (load direction)
    assert ev['BPFO'].evidence and not ev['BPFI'].evidence
    theory = ER16K['BPFO'] * shaft_hz
    h1, h2 = ev['BPFO'].lines[0], ev['BPFO'].lines[1]
    assert h1.found and h2.found
    assert h1.measured_hz == pytest.approx(theory, rel=0.005)
    assert h2.measured_hz == pytest.approx(2 * theory, rel=0.005)


def test_slip_of_the_cage_shows_as_a_lower_line():
    # Default model slip 1 %: the line follows the cage, 1 % under kinematic theory.
    x = simulate([0.0], [600], 6.0, cage_slip=0.01)
    res = analyze_window(x, FS, 0.0, AnalysisConfig(), ER16K, 10.0)
    f = res.evidence[1]['BPFO'].lines[0].measured_hz
    assert f == pytest.approx(ER16K['BPFO'] * 10.0 * 0.99, rel=0.002)


def test_bpoo_within_half_a_percent_on_the_240_to_400_rpm_ramp():
    # Seed ramp: motor 600 -> 1000 rpm in 9.6 s = shaft 240 -> 400 rpm. Angle from the profile.
    T = 9.6
    x = simulate([0.0, T], [240, 400], T)
    w0, w1 = 240 / 60, 400 / 60
    kt = np.linspace(0.0, T, 961)
    ka = 2 * np.pi * (w0 * kt + 0.5 * (w1 - w0) / T * kt ** 2)
    res = analyze_window(x, FS, 0.0, AnalysisConfig(), ER16K, angle_knots=(kt, ka))
    assert res.domain == 'order'
    ev = res.evidence[1]['BPFO']
    assert ev.evidence
    bpoo = ev.lines[0].measured_hz / res.shaft_hz
    assert bpoo == pytest.approx(ER16K['BPFO'], rel=0.005)              # 3.572
    assert ev.lines[1].measured_hz / res.shaft_hz == pytest.approx(2 * ER16K['BPFO'], rel=0.005)


def rig_streams(rpm, duration_s, defect=None):
    """The default rig streams (triaxial 25.6 kHz, uniaxial 51.2 kHz) from the model through the
    rig's signal chain (shaft and gear-mesh lines, housing modes, structural and sensor noise)."""
    from bearing_sim.model import BearingModel, ModelConfig
    from bearing_sim.rig.chain import RigChain, RigConfig
    chain = RigChain(RigConfig())
    m = BearingModel(ModelConfig(bearing='ER16K', radial_load_n=500.0, mode='reduced',
                                 output_rate_hz=chain.cfg.model_rate_hz, seed=2, defect=defect))
    w = rpm * 2 * np.pi / 60
    out = {}
    for _ in range(int(round(duration_s / chain.cfg.block_duration_s))):
        b = m.advance(chain.n_model, [0.0], [w])
        for k, v in chain.process(b.accel_m_s2, np.full(chain.n_model, w)).items():
            out.setdefault(k, []).append(v)
    return {s.sensor_id: (s.rate_hz, np.concatenate(out[s.sensor_id], axis=1))
            for s in chain.cfg.streams}


def test_healthy_rig_raises_no_fault_and_damaged_rig_shows_bpfo():
    # The bare model's healthy vibration is its varying-compliance lines at BPFO (0.01 m/s^2
    # rms) over an empty floor; on the rig they sit under gear mesh, structural and sensor
    # noise, as on a real machine. 4 s windows at 600 rpm, every channel of both sensors.
    from bearing_sim.model import Defect
    for defect in (None, Defect(kind='outer_race', diameter_m=2e-3, depth_m=0.2e-3)):
        streams = rig_streams(600, 4.2, defect)
        found = []
        for sensor, (fs, x) in streams.items():
            n = int(4.0 * fs)
            res = analyze_window(x[:, :n], fs, 0.0, AnalysisConfig(window_s=4.0), ER16K, 10.0)
            found += [(sensor, c, k) for c, ch in enumerate(res.evidence) for k,
                      e in ch.items() if e.evidence]
        if defect is None:
            assert found == []
        else:
            assert {k for _, _, k in found} == {'BPFO'}
            assert len(found) >= 2                     # at least the load-direction
                                                       # channel of each sensor
