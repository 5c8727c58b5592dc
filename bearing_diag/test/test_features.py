"""Window features for learned classifiers: closed-form statistics and where the SES lines land."""
import math

import numpy as np
import pytest

from bearing_common.catalog import load_bearing
from bearing_diag.dsp.features import (
    ANALYSIS_RATE_HZ,
    BAND_FEATURES,
    LINE_FEATURES,
    ORDER_EDGES,
    ORDER_GRID,
    TIME_FEATURES,
    band_power_shares,
    fault_line_features,
    feature_names,
    line_over_floor_db,
    record_windows,
    ses_order_profile,
    spectral_kurtosis,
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


# ---------------------------------------------------------------- fault-line features

ORDERS = load_bearing('SKF_6205_2RS').fault_orders()
SHAFT_HZ = 29.95                         # CWRU 0 hp (1797 rpm)
IDX = {n: i for i, n in enumerate(LINE_FEATURES)}


def _impact_train(rate_hz, modulation_hz=None, depth=0.8, noise=0.3, seed=0):
    """Impacts at ``rate_hz`` with the random spacing of a real bearing (each period 1 % rms
    longer or shorter: the balls slip, Randall & Antoni, MSSP 25, 2011, section 2.1), each a
    ring-down of a 3 kHz mode with 5 % damping (decay 2 pi 3000 Hz 0.05 = 940 1/s, as the
    CWRU stand's housing mode, docs/rig_file.md), amplitude ``1 + depth cos(2 pi
    modulation_hz t)`` when modulated, in white noise of rms ``noise``."""
    rng = np.random.default_rng(seed)
    x = np.zeros(N)
    ring = np.arange(200) / FS
    h = np.exp(-2 * np.pi * 3000.0 * 0.05 * ring) * np.sin(2 * np.pi * 3000.0 * ring)
    periods = (1.0 + 0.01 * rng.normal(size=int(2 * rate_hz) + 2)) / rate_hz
    for tk in np.cumsum(periods):
        if tk >= 1.0:
            break
        i = int(tk * FS)
        a = 1.0 if modulation_hz is None else \
            1.0 + depth * math.cos(2 * np.pi * modulation_hz * tk)
        m = min(200, N - i)
        x[i:i + m] += a * h[:m]
    return x + noise * rng.normal(size=N)


def test_line_over_floor_of_a_flat_spectrum_with_one_line():
    f = np.arange(2000) * 0.5
    s = np.ones_like(f)
    s[200] = 10.0                          # 100 Hz, ten times the floor
    assert line_over_floor_db(f, s, 100.0, SHAFT_HZ) == pytest.approx(10.0, abs=1e-9)
    # no line where none is: the floor itself
    assert line_over_floor_db(f, s, 300.0, SHAFT_HZ) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('fault, order', [('BPFO_1', ORDERS['BPFO']), ('BPFI_1', ORDERS['BPFI']),
                                          ('BSF_2', 2 * ORDERS['BSF'])])
def test_impact_train_at_a_fault_order_gives_its_line_and_not_the_others(fault, order):
    v = fault_line_features(_impact_train(order * SHAFT_HZ), FS, SHAFT_HZ, ORDERS)
    own = v[IDX[f'skband_{fault}_db']]
    # 3 kHz impacts at 20 dB over the noise in their band: the line stands well over the
    # floor (noise alone: the largest of ~3 Rayleigh bins over their median, ~3 dB)
    assert own > 8.0
    for other in ('BPFO_1', 'BPFI_1', 'BSF_2'):
        if other != fault:
            assert v[IDX[f'skband_{other}_db']] < own - 6.0
    # the pre-whitened SES shows it too, weaker (the whitening lifts the noise outside 3 kHz)
    assert v[IDX[f'line_{fault}_db']] > 4.0
    # the impacts are impulsive in their band: Gaussian noise has SK 0 +- 0.05 over a band of
    # two 375 Hz bins; the ring-downs (time constant 1.1 ms) fill a band's power only part
    # of the time (one impact every 4.6-7 STFT hops of 1.3 ms)
    assert v[IDX['skband_sk']] > 0.3


def test_inner_race_modulation_gives_shaft_sidebands():
    # once-per-revolution load-zone modulation: BPFI +- 1 shaft order
    x = _impact_train(ORDERS['BPFI'] * SHAFT_HZ, modulation_hz=SHAFT_HZ, noise=0.05)
    v = fault_line_features(x, FS, SHAFT_HZ, ORDERS)
    plain = fault_line_features(_impact_train(ORDERS['BPFI'] * SHAFT_HZ, noise=0.05), FS,
                                SHAFT_HZ, ORDERS)
    assert v[IDX['line_BPFI_1_sb_shaft_db']] > plain[IDX['line_BPFI_1_sb_shaft_db']] + 4.0


def test_fault_line_features_do_not_depend_on_gain():
    x = _impact_train(ORDERS['BPFO'] * SHAFT_HZ)
    np.testing.assert_allclose(fault_line_features(1e3 * x, FS, SHAFT_HZ, ORDERS),
                               fault_line_features(x, FS, SHAFT_HZ, ORDERS), atol=1e-8)


def test_gaussian_noise_has_no_lines_and_no_spectral_kurtosis():
    v = np.array([fault_line_features(np.random.default_rng(s).normal(size=N), FS, SHAFT_HZ,
                                      ORDERS) for s in range(8)])
    lines = v[:, :-1]
    # the largest of a few Rayleigh bins over the median of their neighbours: a few dB,
    # never the 8 dB and more of a line
    assert 0.5 < float(np.mean(lines)) < 5.0 and float(np.max(lines)) < 10.0
    # SK estimator spread with ~370 segments: sqrt(4 / 370) = 0.1 per bin, less over a band
    assert abs(float(np.mean(v[:, -1]))) < 0.25
    f, sk = spectral_kurtosis(np.random.default_rng(9).normal(size=N), FS)
    assert abs(float(np.median(sk[1:-1]))) < 0.1


def test_window_features_appends_the_fault_lines():
    x = _impact_train(ORDERS['BPFO'] * SHAFT_HZ)
    v = window_features(x, FS, SHAFT_HZ, ORDERS)
    assert v.shape == (len(feature_names(fault_lines=True)),)
    np.testing.assert_array_equal(v[:len(feature_names())], window_features(x, FS, SHAFT_HZ))
    f, _ = record_windows(np.tile(x, 2), FS, SHAFT_HZ, fault_orders=ORDERS)
    assert f.shape == (2, len(feature_names(fault_lines=True)))
    with pytest.raises(ValueError, match='BPFI'):
        fault_line_features(x, FS, SHAFT_HZ, {'BPFO': 3.58})


def test_band_shares_of_white_noise_are_equal_and_of_a_tone_all_in_its_band():
    # white noise: every one of the 12 bands of 500 Hz holds 1/12 of the power (Welch with
    # 1024-sample segments on 1 s: each band's share within 10 %, log10 within 0.05)
    v = band_power_shares(np.random.default_rng(3).normal(size=N), FS)
    assert v.shape == (len(BAND_FEATURES),) == (12,)
    np.testing.assert_allclose(v, math.log10(1 / 12), atol=0.05)
    # a 3.4 kHz tone (a resonance's centre): all of it in 3-3.5 kHz; the Hann window's leakage
    # into the neighbours (> 200 Hz away, 17 bins) is below 1e-6
    t = np.arange(N) / FS
    v = band_power_shares(np.sin(2 * np.pi * 3400.0 * t), FS)
    k = BAND_FEATURES.index('band_share_3_3.5_khz')
    assert v[k] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.delete(v, k) < -6)


def test_band_shares_do_not_depend_on_gain_and_need_a_window():
    x = np.random.default_rng(4).normal(size=N) + np.sin(2 * np.pi * 1000.0 * np.arange(N) / FS)
    np.testing.assert_allclose(band_power_shares(1000.0 * x, FS), band_power_shares(x, FS),
                               atol=1e-12)
    assert np.all(band_power_shares(np.full(N, 2.0), FS) == -9.0)     # no power: the floor
    with pytest.raises(ValueError, match='shorter than the Welch segment'):
        band_power_shares(x[:500], FS)


def test_window_features_append_the_band_shares_last():
    x = _impact_train(ORDERS['BPFO'] * SHAFT_HZ)
    v = window_features(x, FS, SHAFT_HZ, ORDERS, bands=True)
    names = feature_names(fault_lines=True, bands=True)
    assert v.shape == (len(names),) and names[-len(BAND_FEATURES):] == list(BAND_FEATURES)
    np.testing.assert_array_equal(v[:-len(BAND_FEATURES)], window_features(x, FS, SHAFT_HZ,
                                                                           ORDERS))
    np.testing.assert_array_equal(v[-len(BAND_FEATURES):], band_power_shares(x, FS))
    f, _ = record_windows(np.tile(x, 2), FS, SHAFT_HZ, fault_orders=ORDERS, bands=True)
    assert f.shape == (2, len(names))
