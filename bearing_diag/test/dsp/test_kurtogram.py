"""Closed-form truths for bearing_diag.dsp.kurtogram."""
import numpy as np
import pytest

from bearing_diag.dsp.envelope import segment_dft
from bearing_diag.dsp.kurtogram import fast_kurtogram, kurtogram_levels, spectral_kurtosis_of_bands


def transients(fs, n, fr, rate, q=10.0, amp=1.0, seed=0):
    """Impacts at ``rate`` [Hz] (1 % random spacing, as slip gives) ringing a resonance at ``fr``
    (quality q)."""
    from scipy.signal import iirpeak, lfilter
    rng = np.random.default_rng(seed)
    x = np.zeros(n)
    times = np.cumsum(rng.normal(1 / rate, 0.01 / rate, int(n / fs * rate) + 2))
    idx = (times * fs).astype(int)
    x[idx[idx < n]] = amp
    b, a = iirpeak(fr, q, fs=fs)            # 2nd-order band-pass: zeros at DC and Nyquist
    y = lfilter(b, a, x)
    return y / y.std()                       # unit RMS


def test_kurtogram_picks_the_band_of_injected_transients():
    fs, n = 25600.0, 32768
    rng = np.random.default_rng(3)
    fr = 7000.0
    x = transients(fs, n, fr, 40.0) + rng.normal(0, 0.5, n)
    x += 3.0 * np.sin(2 * np.pi * 1200.0 * np.arange(n) / fs)   # a strong stationary
                                                                # tone elsewhere
    kg = fast_kurtogram(x, fs)
    assert kg.best.low_hz <= fr <= kg.best.high_hz
    assert kg.best.high_hz - kg.best.low_hz <= fs / 4       # not the whole band
    assert kg.best.kurtosis > 2.0                            # impulsive (Gaussian noise: 0)


def test_gaussian_noise_has_zero_spectral_kurtosis():
    # SK of a complex Gaussian envelope is 0; the estimator's spread over 8 x 500 samples
    # is ~ sqrt(4/500) ~ 0.1 (Antoni 2006), so |SK| < 0.3 everywhere.
    rng = np.random.default_rng(5)
    n = 65536
    X = segment_dft(rng.normal(size=n))
    sk = spectral_kurtosis_of_bands(X, n, np.arange(16) * 2048, 2048, segments=8)
    assert np.all(np.abs(sk) < 0.3)


def test_one_spike_does_not_win_over_repetitive_transients():
    fs, n = 25600.0, 32768
    rng = np.random.default_rng(2)
    x = transients(fs, n, 3000.0, 60.0) + rng.normal(0, 0.5, n)
    spike = np.zeros(n)
    spike[n // 3] = 1.0
    from scipy.signal import iirpeak, lfilter
    x += lfilter(*iirpeak(10000.0, 10.0, fs=fs), 150 * spike)    # one big knock ringing at 10 kHz
    best = fast_kurtogram(x, fs, segments=8).best
    assert best.low_hz <= 3000.0 <= best.high_hz
    plain = fast_kurtogram(x, fs, max_high_hz=fs / 2, segments=1).best
    assert plain.low_hz <= 10000.0 <= plain.high_hz           # Antoni's plain SK is fooled by it


def test_constraints_are_honoured():
    fs, n = 25600.0, 32768
    x = transients(fs, n, 7000.0, 40.0) + np.random.default_rng(0).normal(0, 0.5, n)
    best = fast_kurtogram(x, fs, min_bandwidth_hz=3000.0, max_high_hz=6000.0).best
    assert best.high_hz - best.low_hz >= 3000.0
    assert best.high_hz <= 6000.0 + fs / n


def test_grid_is_antoni_one_third_binary():
    rows = kurtogram_levels(3)
    assert [nb for _, nb in rows] == [1, 2, 3, 4, 6, 8, 12]
    assert rows[2][0] == pytest.approx(np.log2(3))
