"""The rig's compiled kernels against the numpy/scipy arithmetic they replace."""
import numpy as np
import pytest
from scipy import signal

from bearing_sim.rig.gearbox import (
    Gearbox,
    drivetrain_table,
    drivetrain_vibration,
    number_of_phases,
)
from bearing_sim.rig.housing import HousingModes, second_order_highpass_sos
from bearing_sim.rig.kernels import sincos
from bearing_sim.rig.resample import DaqDecimator, daq_fir
from bearing_sim.rig.sensors import Accelerometer, sensor_model

FS = 51200.0


@pytest.mark.parametrize('span', [1.0, 1e3, 1.6e6])
def test_sincos_is_within_one_ulp_of_the_c_library(span):
    x = np.concatenate([np.random.default_rng(0).uniform(-span, span, 20000),
                        np.arange(-8, 9) * np.pi / 4, [0.0, -0.0, 1e-300]])
    s, c = np.array([sincos(v) for v in x]).T
    # 1 ulp of the result (of 1 where the result is near 0: the absolute error of sin near a
    # multiple of pi is that of the argument's reduction, ~1e-16)
    assert np.all(np.abs(s - np.sin(x)) <= np.spacing(np.maximum(np.abs(np.sin(x)), 0.5)))
    assert np.all(np.abs(c - np.cos(x)) <= np.spacing(np.maximum(np.abs(np.cos(x)), 0.5)))


def test_drivetrain_lines_equal_the_complex_exponentials_they_replace():
    """Each line c_h exp(i h order theta), summed as the module docstring says. Tolerance: the
    reference's own rounding of its argument, order x theta ~ 80 x 1.3e3 rad (ulp 1.5e-11 rad),
    times up to 3 harmonics of a few m/s^2: 1e-9 m/s^2."""
    g = Gearbox()
    n = int(FS)
    w = 2 * np.pi * (10.0 + 3.0 * np.sin(np.arange(n) / FS))
    theta = 1234.5 + np.cumsum(w) / FS
    ph = np.random.default_rng(1).uniform(0, 2 * np.pi, number_of_phases(3, 2))
    x = drivetrain_vibration(theta, w, g, (0.2, 0.3, 0.15), 3, (2.0, 1.2), 2, 0.2, 62.8, ph)
    orders, coef, mesh_shafts, mesh_dirs = drivetrain_table(g, (0.2, 0.3, 0.15), 3, (2.0, 1.2), 2,
                                                            ph)
    z = np.exp(1j * orders[:, None] * theta[None, :])
    line = [sum(coef[k, h] * z[k] ** (h + 1) for h in range(coef.shape[1])) for k in range(5)]
    scale = (w / 62.8) ** 2
    rot = (line[0] + line[1] + line[2]) * scale
    ref = np.stack([rot.real, rot.imag, 0.3 * rot.imag], axis=1)
    for m in range(2):
        am = 1 + 0.2 * (z[mesh_shafts[m, 0]].real + z[mesh_shafts[m, 1]].real)
        ref += (line[3 + m].real * am * scale)[:, None] * mesh_dirs[m][None, :]
    np.testing.assert_allclose(x, ref, rtol=0, atol=1e-9)


def test_housing_modes_are_scipy_sosfilt_bit_for_bit():
    modes, zeta, p = (5600.0, 9300.0), (0.03, 0.02), (0.25, 0.1)
    h = HousingModes(modes, zeta, p, FS, 3)
    x = np.random.default_rng(2).normal(0, 5, (3 * 5120, 3))
    zi = [np.zeros((1, 2, 3)) for _ in modes]
    for a in range(0, x.shape[0], 5120):
        blk = x[a:a + 5120]
        ref = blk.copy()
        for i, (f, z, pi) in enumerate(zip(modes, zeta, p)):
            r, zi[i] = signal.sosfilt(second_order_highpass_sos(f, z, FS), blk, axis=0, zi=zi[i])
            ref -= pi * r
        assert np.array_equal(h.process(blk), ref)


@pytest.mark.parametrize('name', ['PCB_356A17', 'IMI_608A11'])
def test_accelerometer_is_scipy_sosfilt_bit_for_bit(name):
    """Projection (summed in axis order), sosfilt, gain, noise and clipping, as numpy would."""
    axes = [(1.0, 0.0, 0.0), (np.cos(2.0), np.sin(2.0), 0.0)]
    acc = Accelerometer(sensor_model(name), axes, FS, sensitivity_error=0.03, noise=True, seed=7)
    rng = np.random.default_rng(7)
    x = np.random.default_rng(3).normal(0, 40, (2 * 5120, 3))
    p, zi = acc.projection, np.zeros((acc.sos.shape[0], 2, 2))
    for a in range(0, x.shape[0], 5120):
        blk = x[a:a + 5120]
        y, zi = signal.sosfilt(acc.sos,
                               blk[:, :1] * p[:, 0] + blk[:, 1:2] * p[:, 1] + blk[:, 2:] * p[:, 2],
                               axis=0, zi=zi)
        y = np.clip(y * acc.gain + rng.normal(0.0, acc.noise_rms, y.shape), -acc.model.range_m_s2,
                    acc.model.range_m_s2)
        assert np.array_equal(acc.process(blk), y)


@pytest.mark.parametrize('factor', [1, 2])
def test_daq_fir_by_fft_equals_the_direct_convolution(factor):
    d = DaqDecimator(factor, 203, 2)
    x = np.random.default_rng(4).normal(0, 1, (4 * 5120, 2))
    y = np.concatenate([d.process(x[a:a + 5120]) for a in range(0, x.shape[0], 5120)])
    h = daq_fir(factor, 203)
    ref = np.stack([np.convolve(x[:, c], h)[:x.shape[0]:factor] for c in range(2)], axis=1)
    np.testing.assert_allclose(y, ref, rtol=0, atol=1e-13)
