"""Streaming contract, numerics (step refinement), slip, health switch, anti-aliasing."""

import math

import numpy as np
import pytest
from scipy.signal import freqz

from bearing_sim.model import BearingModel, Defect, ModelConfig, ModelDivergedError
from bearing_sim.model.antialias import PASS_EDGE, STOP_DB, STOP_EDGE, design_decimator

FS = 25600.0
W600 = 600 * 2 * math.pi / 60


@pytest.mark.parametrize('mode', ['multibody', 'reduced'])
def test_block_size_does_not_change_the_output(mode):
    """One 0.1 s block or 0.03 + 0.07 s blocks: the same samples (carried state)."""
    cfg = ModelConfig(mode=mode, output_rate_hz=FS, defect=Defect())
    a = BearingModel(cfg).advance(2560, [0.0, 1.0], [W600, W600])
    m = BearingModel(cfg)
    b1 = m.advance(768, [0.0, 1.0], [W600, W600])
    b2 = m.advance(1792, [0.0, 1.0], [W600, W600])
    assert b2.first_sample_index == 768 and b2.t0_s == pytest.approx(768 / FS)
    assert m.sample_index == 2560 and m.time_s == pytest.approx(0.1)
    joined = np.concatenate([b1.accel_m_s2, b2.accel_m_s2])
    assert a.accel_m_s2.shape == (2560, 2) and a.accel_m_s2.dtype == np.float64
    np.testing.assert_allclose(joined, a.accel_m_s2, rtol=1e-9, atol=1e-9)
    for k in ('cage_speed_rad_s', 'max_contact_force_n', 'cage_slip'):
        np.testing.assert_allclose(np.concatenate([b1.states[k], b2.states[k]]), a.states[k],
                                   rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize('integrator', ['fast', 'reference'])
def test_step_refinement_converges(integrator):
    """Both integrators converge: the inner-ring displacement after 50 ms (a smooth state)
    approaches the finest solution as the step is halved, and the reference's default step
    is within 1 % of it (relative to the static deflection)."""
    res = {}
    for dt in (5e-6, 2.5e-6, 1.25e-6, 0.625e-6):
        m = BearingModel(ModelConfig(output_rate_hz=FS, max_step_s=dt, defect=Defect(),
                                     integrator=integrator))
        blk = m.advance(1280, [0.0, 1.0], [W600, W600])
        res[dt] = blk.states['inner_ring_xy_m'][:, 1]
    ref = res[0.625e-6]
    scale = np.ptp(ref) + abs(ref.mean())
    err = {dt: np.max(np.abs(res[dt] - ref)) / scale for dt in (5e-6, 2.5e-6, 1.25e-6)}
    assert err[5e-6] > err[2.5e-6] > err[1.25e-6]
    assert err[2.5e-6] < 0.01


def test_cage_speed_close_to_ftf_with_slip_reported():
    """Multi-body: the cage speed comes out of the dynamics; over 0.5 s at 600 rpm its mean
    is within 0.5 % of the kinematic FTF speed, and the reported slip agrees with it."""
    cfg = ModelConfig(output_rate_hz=FS)
    m = BearingModel(cfg)
    wc, sl = [], []
    for _ in range(5):
        blk = m.advance(2560, [0.0, 1.0], [W600, W600])
        wc.append(blk.states['cage_speed_rad_s'])
        sl.append(blk.states['cage_slip'])
    ftf = cfg.bearing_data.fault_orders()['FTF'] * W600
    wc_mean = np.mean(np.concatenate(wc))
    assert wc_mean == pytest.approx(ftf, rel=0.005)
    assert np.mean(np.concatenate(sl)) == pytest.approx(1 - wc_mean / ftf, abs=1e-9)
    spin = blk.states['ball_spin_rad_s']
    assert spin.shape == (2560, 9)
    # loaded balls roll: |spin| ~ BSF-related kinematic spin = FTF * dm / Dw (world frame)
    b = cfg.bearing_data
    kin = ftf * b.pitch_diameter_m / b.element_diameter_m
    assert np.median(np.abs(spin)) == pytest.approx(kin, rel=0.05)


def test_health_switch_takes_effect_at_run_time():
    cfg = ModelConfig(mode='reduced', output_rate_hz=FS)
    healthy, switched = BearingModel(cfg), BearingModel(cfg)
    a1 = healthy.advance(2560, [0.0, 1.0], [W600, W600]).accel_m_s2
    b1 = switched.advance(2560, [0.0, 1.0], [W600, W600]).accel_m_s2
    np.testing.assert_array_equal(a1, b1)
    switched.set_defect(Defect())
    a2 = healthy.advance(2560, [0.0, 1.0], [W600, W600]).accel_m_s2
    b2 = switched.advance(2560, [0.0, 1.0], [W600, W600]).accel_m_s2
    assert np.std(b2[:, 1]) > 10 * np.std(a2[:, 1])
    with pytest.raises(ValueError, match='defect.diameter_m'):
        switched.set_defect(Defect(diameter_m=0.1))


def test_speed_ramp_follows_the_knots():
    m = BearingModel(ModelConfig(mode='reduced', output_rate_hz=FS))
    blk = m.advance(2560, [0.0, 0.1], [10.0, 20.0])
    w = blk.states['shaft_speed_rad_s']
    assert w[0] == pytest.approx(10.0) and w[-1] == pytest.approx(10.0 + 10.0 * 2559 / 2560)


@pytest.mark.parametrize('integrator', ['fast', 'reference'])
def test_blow_up_is_raised_not_published(integrator):
    """The longest step (one per output sample, 39 us: 16x the reference's, 6x the fast one's)
    at 20 kN makes the explicit parts (cage pockets, rings) explode: ModelDivergedError,
    never NaN in the output. (At 5 kN the fast integrator survives that step since its
    secant-slope film step.)"""
    m = BearingModel(ModelConfig(output_rate_hz=FS, max_step_s=1e-4, radial_load_n=20000.0,
                                 integrator=integrator))
    with pytest.raises(ModelDivergedError, match='diverged'):
        for _ in range(20):
            m.advance(2560, [0.0, 10.0], [W600, W600])


@pytest.mark.parametrize('factor', [4, 8, 16])
def test_antialias_filter_meets_its_spec(factor):
    """Pass band flat to 0.4 fs_out (< 0.01 dB), everything from 0.6 fs_out (which would
    alias into the published band [0, 0.4 fs_out]) >= 80 dB down (-0.5 dB design margin)."""
    taps, delay = design_decimator(factor, 1.0)
    assert len(taps) == 2 * delay + 1 and delay % factor == 0
    w, h = freqz(taps, worN=1 << 16, fs=factor)
    g = 20 * np.log10(np.maximum(np.abs(h), 1e-300))
    assert np.max(np.abs(g[w <= PASS_EDGE])) < 0.01
    assert np.max(g[w >= STOP_EDGE]) < -STOP_DB + 0.5


@pytest.mark.parametrize('factor', [1, 2, 3, 6, 16])
def test_fir_decimate_is_the_filter_at_the_kept_samples(factor):
    """The decimating FIR kernel against scipy's full convolution, every factor-th output
    kept (an independent evaluation): equal to rounding (1e-12 of the peak), both channels."""
    from scipy.signal import fftconvolve

    from bearing_sim.model.antialias import fir_decimate
    taps, delay = design_decimator(factor, FS)
    n = 700
    x = np.random.default_rng(factor).standard_normal(((n - 1) * factor + len(taps), 2))
    out = np.empty((n, 2))
    fir_decimate(x, taps[::-1].copy(), factor, n, out)
    for c in range(2):
        ref = fftconvolve(x[:, c], taps, 'valid')[::factor]
        assert ref.shape == (n,)
        np.testing.assert_allclose(out[:, c], ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_tone_above_nyquist_does_not_alias():
    """End to end through the decimator: a 20 kHz tone fed to a 25.6 kHz stream would
    alias to 5.6 kHz; it comes out >= 80 dB down."""
    from bearing_sim.model.antialias import StreamingDecimator
    R = 16
    dec = StreamingDecimator(R, FS, channels=1)
    n_out = 4096
    t = np.arange(n_out * R + dec.delay) / (R * FS)
    dec.push(np.sin(2 * np.pi * 20000.0 * t)[:, None])
    y = dec.pull(0, n_out)[dec.delay // R + 64:, 0]
    assert np.max(np.abs(y)) < 10 ** (-80 / 20)


def test_long_call_equals_blocks():
    """A 2.5 s call (integrated internally in 1 s pieces) equals 25 blocks of 0.1 s."""
    cfg = ModelConfig(mode='reduced', output_rate_hz=FS, defect=Defect())
    one = BearingModel(cfg).advance(64000, [0.0, 10.0], [W600, W600])
    m = BearingModel(cfg)
    blocks = [m.advance(2560, [0.0, 10.0], [W600, W600]) for _ in range(25)]
    np.testing.assert_array_equal(one.accel_m_s2, np.concatenate([b.accel_m_s2 for b in blocks]))
    assert one.states['max_contact_force_n'].shape == (64000,) and one.first_sample_index == 0
