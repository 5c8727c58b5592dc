"""tools/sensor_bands.py: what a record holds beyond a healthy one, per band, on records whose
content is known by construction."""
import numpy as np
import pytest


def test_a_tone_over_the_healthy_floor_shows_in_its_band_only():
    import sensor_bands

    rng = np.random.default_rng(0)
    fs, n = 12000.0, 120000
    healthy = rng.normal(0.0, 0.5, n)
    t = np.arange(n) / fs
    # the same kind of floor plus a 1 kHz tone of RMS 1.2 / sqrt(2) = 0.85 m/s^2
    record = rng.normal(0.0, 0.5, n) + 1.2 * np.sin(2 * np.pi * 1000.0 * t)
    ex = sensor_bands.band_excess_rms(record, fs, healthy, fs)
    assert ex.shape == (len(sensor_bands.EDGES_HZ) - 1,)
    # tolerance: two independent floors of 0.5 m/s^2 differ by ~1 % of their band power
    # (120 000 samples), i.e. ~0.05 m/s^2 of excess RMS in a 1 kHz band
    assert ex[0] == pytest.approx(1.2 / np.sqrt(2), abs=0.05)
    assert np.all(ex[1:] < 0.1), ex


def test_the_healthy_record_at_another_rate_is_compared_band_by_band():
    """The healthy CWRU record is at 48 kHz, the fault records at 12 kHz: band powers are
    mean squares per band, so one white floor of the same density per Hz gives no excess below
    6 kHz whatever the rate."""
    import sensor_bands

    rng = np.random.default_rng(1)
    density = 0.01                                   # (m/s^2)^2 / Hz, one-sided
    x12 = rng.normal(0.0, np.sqrt(density * 6000.0), 240000)
    x48 = rng.normal(0.0, np.sqrt(density * 24000.0), 960000)
    ex = sensor_bands.band_excess_rms(x12, 12000.0, x48, 48000.0)
    # tolerance: a band of width B holds P = density B; its periodogram sums B T bins of two
    # degrees of freedom each (T = 20 s), so the two records' difference has the standard
    # deviation P sqrt(2 / (B T)); the excess stays below the RMS of 4 of those
    width = np.diff(sensor_bands.EDGES_HZ)
    bound = np.sqrt(4.0 * density * width * np.sqrt(2.0 / (width * 20.0)))
    assert np.all(ex < bound), (ex, bound)
