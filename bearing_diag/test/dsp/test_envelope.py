"""Closed-form truths for bearing_diag.dsp.envelope."""
import numpy as np
import pytest

from bearing_diag.dsp.envelope import (
    band_bins,
    envelope_spectrum,
    prewhiten,
    segment_dft,
    squared_envelope,
)
from bearing_diag.dsp.spectrum import refine_peak


def test_am_signal_gives_its_envelope_lines():
    # x = A (1 + mu cos(2 pi fm t)) cos(2 pi fc t): squared envelope
    # A^2 (1 + mu^2/2 + 2 mu cos(wm t) + mu^2/2 cos(2 wm t))
    # -> SES lines 2 mu A^2 at fm, mu^2 A^2 / 2 at 2 fm.
    fs, n = 8192.0, 8192
    t = np.arange(n) / fs
    A, mu, fm, fc = 3.0, 0.4, 37.0, 2000.0
    x = A * (1 + mu * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t)
    f, ses = envelope_spectrum(x, fs, 1500.0, 2500.0)
    assert f[1] - f[0] == pytest.approx(fs / n)              # resolution of the segment
    k = int(np.argmax(ses[5:])) + 5
    assert f[k] == pytest.approx(fm, abs=1e-9)
    # On-bin lines are exact up to float rounding (coherent gain of the w^2 window).
    assert ses[k] == pytest.approx(2 * mu * A ** 2, rel=1e-6)
    assert ses[int(round(2 * fm))] == pytest.approx(mu ** 2 * A ** 2 / 2, rel=1e-6)
    # nothing else above 0.5 % of the main line outside the Hann^2 main lobes (+/- 2 bins)
    mask = np.ones_like(ses, bool)
    for c in (0, k, 2 * k):
        mask[max(0, c - 2):c + 3] = False
    assert ses[mask].max() < 0.005 * ses[k]


def test_squared_envelope_of_a_tone_is_its_squared_amplitude():
    fs, n = 4096.0, 4096
    t = np.arange(n) / fs
    e, fs_e = squared_envelope(2.0 * np.sin(2 * np.pi * 1000.0 * t), fs, 900.0, 1100.0)
    mid = e[len(e) // 4: 3 * len(e) // 4]                   # away from the tapered ends
    # rtol 1e-4: the taper's spectral skirt cut by the brick-wall band leaves a ~1e-5 ripple
    np.testing.assert_allclose(mid, 4.0, rtol=1e-4)
    assert fs_e < fs                                        # decimated


def test_impulse_train_through_resonance_gives_ses_peak_within_one_bin():
    # Impacts at 97.3 Hz excite a 3 kHz, 2 % damped resonance; white noise at SNR ~ 0 dB.
    rng = np.random.default_rng(1)
    fs, n = 25600.0, 32768
    fr, zeta, rate = 3000.0, 0.02, 97.3
    h_t = np.arange(int(0.01 * fs)) / fs
    h = np.exp(-zeta * 2 * np.pi * fr * h_t) * np.sin(2 * np.pi * fr * h_t)
    x = np.zeros(n)
    idx = np.round(np.arange(0, n / fs, 1 / rate) * fs).astype(int)
    x[idx[idx < n]] = 1.0
    x = np.convolve(x, h)[:n]
    x += rng.normal(0, x.std(), n)
    f, ses = envelope_spectrum(x, fs, 2000.0, 4000.0)
    df = fs / n
    k = int(np.argmax(ses[int(50 / df):int(150 / df)])) + int(50 / df)
    assert abs(f[k] - rate) <= df
    fp, _ = refine_peak(f, ses, rate, 2.0)
    assert abs(fp - rate) <= 0.25 * df                        # sub-bin after interpolation


def test_prewhiten_keeps_phase_and_sets_unit_magnitude():
    rng = np.random.default_rng(0)
    X = segment_dft(rng.normal(size=1024))
    W = prewhiten(X)
    np.testing.assert_allclose(np.abs(W), 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.angle(W), np.angle(X), atol=1e-12)


def test_band_outside_the_spectrum_is_rejected_with_the_fix():
    with pytest.raises(ValueError, match='widen'):
        band_bins(1024, 1024.0, 600.0, 700.0)                # above Nyquist
    with pytest.raises(ValueError, match='low < high'):
        band_bins(1024, 1024.0, 300.0, 200.0)
