"""Window features for learned classifiers: closed-form statistics and where the SES lines land."""
import math

import numpy as np
import pytest

from bearing_diag.dsp.features import (
    ANALYSIS_RATE_HZ,
    ORDER_EDGES,
    ORDER_GRID,
    TIME_FEATURES,
    feature_names,
    record_windows,
    ses_order_profile,
    time_statistics,
    window_features,
)

FS = ANALYSIS_RATE_HZ
N = int(FS)                  # 1 s


def test_gaussian_noise_statistics():
    x = np.random.default_rng(1).normal(0.0, 2.0, N)
    k, s, crest, impulse, shape = time_statistics(x)
    # estimator spread at n = 12000: kurtosis sqrt(24/n) = 0.045, skewness sqrt(6/n) = 0.022
    assert k == pytest.approx(3.0, abs=0.2)
    assert s == pytest.approx(0.0, abs=0.1)
    # rms / mean|x| of a Gaussian
    assert shape == pytest.approx(math.sqrt(math.pi / 2), abs=0.01)
    assert crest > 3.0 and impulse == pytest.approx(crest * shape, rel=1e-12)


def test_sine_statistics():
    t = np.arange(N) / FS
    k, s, crest, impulse, shape = time_statistics(3.0 * np.sin(2 * np.pi * 50.0 * t))
    assert k == pytest.approx(1.5, abs=1e-6)
    assert crest == pytest.approx(math.sqrt(2), abs=1e-4)
    assert shape == pytest.approx(math.pi / (2 * math.sqrt(2)), abs=1e-3)   # 240 samples a period


def _impacts(rate_hz, rng, f_res=3000.0, zeta=0.05, snr=20.0):
    """Decaying resonance bursts at ``rate_hz`` in white noise (an outer-race fault's signal)."""
    t = np.arange(N) / FS
    x = np.zeros(N)
    tau = np.arange(int(0.01 * FS)) / FS
    burst = np.exp(-zeta * 2 * np.pi * f_res * tau) * np.sin(2 * np.pi * f_res * tau)
    for t0 in np.arange(0.0, 1.0, 1.0 / rate_hz):
        i = int(round(t0 * FS))
        x[i:i + burst.size] += burst[:N - i]
    return x * snr + rng.normal(0.0, 1.0, t.size)


def test_ses_profile_puts_the_impact_rate_in_its_order_cell():
    shaft_hz, order = 29.95, 3.5848                 # CWRU 0 hp, SKF 6205 BPFO
    p = ses_order_profile(_impacts(order * shaft_hz, np.random.default_rng(2)), FS, shaft_hz)
    cell = int(np.searchsorted(ORDER_EDGES, order, side='right') - 1)
    assert ORDER_GRID[cell] == pytest.approx(3.55)
    assert int(np.argmax(p)) == cell
    # the line stands well above the median cell (log10 0.45 measured: the comb of harmonics raises
    # the median too); the highest cell of white noise alone stands less high
    q = ses_order_profile(np.random.default_rng(3).normal(size=N), FS, shaft_hz)
    assert p[cell] - np.median(p) > 0.4 > q.max() - np.median(q)


def test_features_are_scale_free_and_rates_comparable():
    rng = np.random.default_rng(4)
    x = _impacts(107.4, rng)
    f = window_features(x, FS, 29.95)
    assert len(f) == len(feature_names()) == len(TIME_FEATURES) + ORDER_GRID.size
    np.testing.assert_allclose(window_features(1000.0 * x, FS, 29.95), f, atol=1e-9)
    # the same signal resampled to 48 kHz comes back to 12 kHz: two windows, the same kurtosis
    from scipy.signal import resample_poly
    x48 = resample_poly(np.concatenate([x, x]), 4, 1)
    f48, t0 = record_windows(x48, 4 * FS, 29.95)
    assert f48.shape == (2, f.size) and list(t0) == [0.0, 1.0]
    assert f48[0, 0] == pytest.approx(f[0], rel=0.1)          # kurtosis


def test_ses_profile_needs_a_speed():
    with pytest.raises(ValueError, match='shaft_hz'):
        ses_order_profile(np.ones(N), FS, 0.0)
