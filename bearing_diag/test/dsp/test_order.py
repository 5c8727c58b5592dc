"""Closed-form truths for bearing_diag.dsp.order (computed order tracking)."""

import numpy as np
import pytest

from bearing_diag.dsp.order import (
    angle_at,
    angle_from_pulses,
    lowpass_decimate,
    order_spectrum,
    resample_to_angle,
)
from bearing_diag.dsp.spectrum import amplitude_spectrum, refine_peak


def ramp(fs, T, f0, f1):
    """Shaft angle [rad] of a linear speed ramp f0 -> f1 [Hz] over T [s]."""
    t = np.arange(int(T * fs)) / fs
    a = (f1 - f0) / T
    return t, 2 * np.pi * (f0 * t + 0.5 * a * t * t)


def test_chirp_with_tachometer_gives_a_constant_order():
    # A component at order 7.3 of a shaft ramping 4 -> 6.67 Hz (240 -> 400 rpm) over 9.6 s
    # is a chirp in time. With once-per-rev tachometer pulses, COT makes it one line.
    fs, T, order, amp = 2048.0, 9.6, 7.3, 1.5
    t, th = ramp(fs, T, 4.0, 400 / 60)
    x = amp * np.cos(order * th)
    a = (400 / 60 - 4.0) / T
    k = np.arange(1, int(th[-1] / (2 * np.pi)) + 1)
    pulses = (-4.0 + np.sqrt(16.0 + 2 * a * k)) / a             # exact crossing times of 2 pi k
    kt, ka = angle_from_pulses(pulses, 1, first_pulse_index=1)
    xa, th0 = resample_to_angle(x, fs, 0.0, kt, ka, samples_per_rev=64)
    o, spec = order_spectrum(xa, 64)
    revs = xa.size / 64
    assert o[1] - o[0] == pytest.approx(1 / revs, rel=1e-9)
    op, ap = refine_peak(o, spec, order, 0.5)
    assert abs(op - order) < 0.1 * (o[1] - o[0])                 # a tenth of an order bin
    assert ap == pytest.approx(amp, rel=0.04)                   # Hann sub-bin amplitude (< 4 %)
    # In time the same component smears over 29-49 Hz: no line holds 1/2 of the amplitude.
    f, s = amplitude_spectrum(x, fs)
    assert s.max() < 0.5 * amp


def test_angle_interpolation_is_exact_for_constant_acceleration_at_the_knots():
    t = np.linspace(0, 2, 21)
    th = 2 * np.pi * (3 * t + 0.5 * 1.0 * t * t)
    tq = np.linspace(0.05, 1.95, 50)
    exact = 2 * np.pi * (3 * tq + 0.5 * tq * tq)
    # PCHIP on 0.1 s knots of a parabola: error < 1e-3 rad (<< 2 pi / 64 samples/rev)
    assert np.max(np.abs(angle_at(tq, t, th) - exact)) < 1e-3


def test_lowpass_decimate_keeps_inband_and_removes_outband():
    fs, n = 8192.0, 8192
    t = np.arange(n) / fs
    x = np.cos(2 * np.pi * 50 * t) + np.cos(2 * np.pi * 2000 * t)
    y, fs2 = lowpass_decimate(x, fs, 100.0)
    assert fs2 >= 250.0 and fs2 < fs
    f, a = amplitude_spectrum(y, fs2, window='boxcar')
    assert a[np.argmin(np.abs(f - 50))] == pytest.approx(1.0, rel=1e-9)
    assert a.sum() - a.max() < 1e-9



def test_lowpass_decimate_interpolates_band_limited_when_oversampling_asks_for_more_samples():
    # 256 samples of a 10 Hz tone at 256 Hz, cut-off 40 Hz, 32x oversampled: 1280 Hz -> 2048
    # samples (power of two). The zero-padded DFT is the exact band-limited interpolation of a
    # tone on its bin: the tone at the new instants to 1e-9; a bad factor is refused.
    fs, n = 256.0, 256
    x = np.cos(2 * np.pi * 10 * np.arange(n) / fs + 0.3)
    y, fs2 = lowpass_decimate(x, fs, 40.0, oversample=32.0)
    assert y.size == 2048 and fs2 == pytest.approx(2048.0)
    np.testing.assert_allclose(y, np.cos(2 * np.pi * 10 * np.arange(y.size) / fs2 + 0.3),
                               atol=1e-9)
    with pytest.raises(ValueError, match='oversample'):
        lowpass_decimate(x, fs, 40.0, oversample=1.5)


def test_reversing_shaft_is_rejected():
    with pytest.raises(ValueError, match='increase'):
        resample_to_angle(np.ones(100), 100.0, 0.0, [0.0, 0.5, 1.0], [0.0, 1.0, 0.5], 16)
    with pytest.raises(ValueError, match='increasing'):
        angle_from_pulses([0.0, 0.0, 1.0])
