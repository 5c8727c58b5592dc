"""Closed-form truths for bearing_diag.dsp.record_stats."""
import math

import numpy as np
import pytest

from bearing_diag.dsp.envelope import envelope_spectrum
from bearing_diag.dsp.record_stats import (
    BANDS_HZ,
    G,
    band_powers,
    crest_factor,
    kurtosis,
    record_statistics,
    rms,
    ses_lines_db,
)


def test_sine_has_its_textbook_rms_crest_and_kurtosis():
    # A sin: rms A / sqrt(2), crest sqrt(2), kurtosis 3/2 (E[sin^4] / E[sin^2]^2 = (3/8) / (1/4)).
    fs, n, a = 12000.0, 120000, 2.5
    x = 0.7 + a * np.sin(2 * np.pi * 100.0 * np.arange(n) / fs)     # the offset is removed
    assert rms(x) == pytest.approx(a / math.sqrt(2), rel=1e-9)
    assert crest_factor(x) == pytest.approx(math.sqrt(2), rel=1e-6)
    assert kurtosis(x) == pytest.approx(1.5, rel=1e-9)


def test_gaussian_noise_kurtosis_is_three_within_its_sampling_error():
    # The standard error of the sample kurtosis of n
    # Gaussian samples is sqrt(24 / n): 5 of them here.
    n = 200000
    x = np.random.default_rng(1).normal(0.0, 3.0, n)
    assert kurtosis(x) == pytest.approx(3.0, abs=5 * math.sqrt(24 / n))
    assert rms(x) == pytest.approx(3.0, rel=0.01)


def test_impulse_train_kurtosis_is_its_inverse_duty_cycle():
    # Unit impulses every m samples (mean removed):
    # kurtosis -> m for large m (to first order in 1/m).
    m, n = 100, 100000
    x = np.zeros(n)
    x[::m] = 1.0
    assert kurtosis(x) == pytest.approx(m, rel=0.05)


def test_band_powers_put_each_tone_in_its_band_and_add_up():
    # Tones on bins: their mean square a^2 / 2 lands in their band exactly (Parseval).
    fs, n = 12000.0, 12000
    t = np.arange(n) / fs
    x = (2.0 * np.sin(2 * np.pi * 300.0 * t) + 1.0 * np.sin(2 * np.pi * 3000.0 * t)
         + 0.5 * np.sin(2 * np.pi * 5000.0 * t))
    power, share = band_powers(x, fs)
    assert power == pytest.approx([2.0, 0.0, 0.0, 0.5, 0.0, 0.125], abs=1e-9)
    assert share.sum() == pytest.approx(1.0, rel=1e-12)           # the bands cover 0..fs/2 here
    assert share[0] == pytest.approx(2.0 / 2.625, rel=1e-9)


def test_band_powers_share_counts_power_above_the_last_band():
    fs, n = 48000.0, 48000
    t = np.arange(n) / fs
    x = np.sin(2 * np.pi * 1000.0 * t) + np.sin(2 * np.pi * 10000.0 * t)
    power, share = band_powers(x, fs)
    assert share[1] == pytest.approx(0.5, rel=1e-9)
    assert share.sum() == pytest.approx(0.5, rel=1e-9)


def test_band_edges_must_increase():
    with pytest.raises(ValueError, match='increasing'):
        band_powers(np.ones(10) + np.arange(10), 100.0, (0.0, 50.0, 20.0))


def test_ses_lines_of_an_am_carrier_stand_over_the_noise_floor_by_theory():
    # x = A (1 + mu cos(2 pi fm t)) cos(2 pi fc t) + white
    # noise: SES line 2 mu A^2 at fm, mu^2 A^2 / 2 at 2 fm,
    # nothing at 3 fm. The floor: carrier x noise and noise
    # x noise terms of the squared envelope, i.e. the
    # median SES of an unmodulated carrier of the same
    # power plus the same noise; the lines over it are
    # the ratio to within the floor's spread (medians
    # of a few hundred exponential bins: +/- 1.5 dB).
    fs, n = 12000.0, 120000
    rng = np.random.default_rng(3)
    t = np.arange(n) / fs
    A, mu, fm, fc = 1.0, 0.5, 107.0, 3000.0
    noise = rng.normal(0.0, 0.3, n)
    x = A * (1 + mu * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t) + noise
    lines = ses_lines_db(x, fs, fm * 1.005)             # a line 0.5 % below the
                                                        # kinematic one (slip)
    assert [f for f, _ in lines[:2]] == pytest.approx([fm, 2 * fm], abs=0.02)
    carrier = A * math.sqrt(1 + mu ** 2 / 2) * np.cos(2 * np.pi * fc * t)
    f, s_ref = envelope_spectrum(carrier + noise, fs, 500.0, 6000.0)
    floor = np.median(s_ref[(f > 80) & (f < 350)])
    want = [10 * math.log10(2 * mu * A ** 2 / floor),
            10 * math.log10(mu ** 2 * A ** 2 / 2 / floor)]
    assert [db for _, db in lines[:2]] == pytest.approx(want, abs=1.5)
    assert lines[2][1] < 8.0                            # no line at 3 fm: noise
                                                        # (largest of ~10 bins)


def test_record_statistics_reports_g_and_every_key():
    fs, n = 12000.0, 24000
    x = G * np.sin(2 * np.pi * 50.0 * np.arange(n) / fs)
    st = record_statistics(x, fs, fault_hz=107.0)
    assert st['rms_g'] == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    assert len(st['band_share']) == len(BANDS_HZ) - 1 and len(st['ses_line_db']) == 3
    assert 'ses_line_db' not in record_statistics(x, fs)


def test_non_finite_input_is_refused():
    with pytest.raises(ValueError, match='finite'):
        rms([1.0, float('nan'), 2.0])
