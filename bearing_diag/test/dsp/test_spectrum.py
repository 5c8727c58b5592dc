"""Closed-form truths for bearing_diag.dsp.spectrum."""
import numpy as np
import pytest

from bearing_diag.dsp.spectrum import amplitude_spectrum, next_pow2, refine_peak


@pytest.mark.parametrize('window', ['hann', 'boxcar', 'flattop', 'hamming'])
def test_tone_on_bin_gives_its_amplitude_on_its_bin(window):
    # 1 s at 1 kHz -> 1 Hz bins; 123 Hz is bin 123 exactly.
    fs, n, f0, amp = 1000.0, 1000, 123.0, 2.5
    t = np.arange(n) / fs
    f, a = amplitude_spectrum(amp * np.cos(2 * np.pi * f0 * t + 0.7), fs, window=window)
    assert f[1] - f[0] == pytest.approx(fs / n, rel=1e-12)
    k = int(np.argmax(a))
    assert f[k] == pytest.approx(f0, abs=1e-9)
    # Coherent-gain normalisation makes an on-bin tone exact (floating point only).
    assert a[k] == pytest.approx(amp, rel=1e-9)


def test_dc_and_multichannel():
    fs, n = 512.0, 512
    t = np.arange(n) / fs
    x = np.stack([np.full(n, 0.75), 0.3 * np.sin(2 * np.pi * 64.0 * t)])
    f, a = amplitude_spectrum(x, fs)
    assert a.shape == (2, n // 2 + 1)
    assert a[0, 0] == pytest.approx(0.75, rel=1e-12)       # DC not doubled
    assert a[1, 64] == pytest.approx(0.3, rel=1e-9)
    assert a[0, 2:].max() < 1e-12        # Hann: a constant leaks into bin 1 only

@pytest.mark.parametrize('offset_bins', [0.1, 0.25, 0.37, 0.5])
def test_refine_peak_sub_bin_accuracy(offset_bins):
    # Gaussian interpolation of a Hann peak: < 0.02 bin (Jacobsen & Kootsookos 2007);
    # with 2x zero-padding < 0.002 bin and amplitude within 0.2 %.
    fs, n, amp = 1000.0, 1000, 1.7
    f0 = 200.0 + offset_bins
    t = np.arange(n) / fs
    x = amp * np.cos(2 * np.pi * f0 * t + 0.3)
    f, a = amplitude_spectrum(x, fs)
    fp, ap = refine_peak(f, a, 200.0, 3.0)
    assert abs(fp - f0) < 0.02 * (fs / n)
    assert ap == pytest.approx(amp, rel=0.04)
    f2, a2 = amplitude_spectrum(x, fs, nfft=2 * n)
    fp2, ap2 = refine_peak(f2, a2, 200.0, 3.0)
    assert abs(fp2 - f0) < 0.002 * (fs / n)
    assert ap2 == pytest.approx(amp, rel=0.002)


def test_refine_peak_searches_only_its_range():
    fs, n = 1000.0, 1000
    t = np.arange(n) / fs
    x = 10 * np.cos(2 * np.pi * 100.0 * t) + 1.0 * np.cos(2 * np.pi * 150.3 * t)
    f, a = amplitude_spectrum(x, fs)
    fp, ap = refine_peak(f, a, 150.0, 2.0)
    assert fp == pytest.approx(150.3, abs=0.02)
    assert ap == pytest.approx(1.0, rel=0.04)
    assert np.isnan(refine_peak(f, a, 900.0, 10.0)[0])      # beyond Nyquist


def test_bad_input_is_rejected_with_a_reason():
    with pytest.raises(ValueError, match='nfft'):
        amplitude_spectrum(np.ones(16), 100.0, nfft=8)
    with pytest.raises(ValueError, match='fs'):
        amplitude_spectrum(np.ones(16), 0.0)


def test_next_pow2():
    assert [next_pow2(n) for n in (1, 2, 3, 1000, 1024, 1025)] == [1, 2, 4, 1024, 1024, 2048]
