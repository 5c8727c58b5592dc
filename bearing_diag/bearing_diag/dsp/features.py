"""Feature vectors of 1 s windows for learned classifiers: time statistics and the SES in orders.

Every feature is dimensionless, so a classifier trained on one rig's simulated records can be
applied to another measurement chain whose gain is not known (the CWRU stand's accelerometer
path is not calibrated in the simulation):

* time statistics of the window: kurtosis, skewness, crest factor, impulse factor, shape factor;
* the squared envelope spectrum (SES) of the cepstrally pre-whitened window
  (:func:`~bearing_diag.dsp.envelope.prewhiten`, the diagnostic node's ``whitened`` band over
  ``[2 fs / n, fs / 2.56]``), divided by the squared envelope's mean (so each line is a
  modulation depth), on an axis of shaft orders, max-pooled onto a fixed order grid
  (:data:`ORDER_GRID`) and taken as log10. Pre-whitening removes the structural path's
  colouring (resonances), which is the part of a simulated rig least like the real one; the
  grid is the same for every bearing and speed, so the classifier has to learn where the
  fault lines are.

Windows at other sample rates are resampled to :data:`ANALYSIS_RATE_HZ` first, so a 48 kHz and
a 12 kHz record give comparable statistics (the same bandwidth).
"""

from __future__ import annotations

from fractions import Fraction
from typing import List, Tuple

import numpy as np

from .envelope import prewhiten, segment_dft, windowed_ses, windowed_squared_envelope

__all__ = ['ANALYSIS_RATE_HZ', 'ORDER_GRID', 'TIME_FEATURES', 'feature_names', 'time_statistics',
           'ses_order_profile', 'window_features', 'record_windows']

#: Sample rate the features are computed at [Hz] (CWRU's 12 kHz DAQ rate).
ANALYSIS_RATE_HZ = 12000.0
#: Edges of the order grid of the SES profile [orders of the shaft]: 0.2 .. 11.0 in steps of
#: 0.1 (the fundamental and second harmonic of every CWRU fault order, with shaft sidebands).
ORDER_EDGES = np.round(np.arange(0.2, 11.0 + 1e-9, 0.1), 6)
#: Centres of the grid cells [orders].
ORDER_GRID = np.round(0.5 * (ORDER_EDGES[1:] + ORDER_EDGES[:-1]), 6)
TIME_FEATURES = ('kurtosis', 'skewness', 'crest_factor', 'impulse_factor', 'shape_factor')
#: Floor of the modulation depth before the log10 [-].
DEPTH_FLOOR = 1e-5


def feature_names() -> List[str]:
    """Names of the entries of :func:`window_features`, in order."""
    return list(TIME_FEATURES) + [f'ses_order_{o:.2f}' for o in ORDER_GRID]


def time_statistics(x) -> np.ndarray:
    """Dimensionless statistics of a window (the order of :data:`TIME_FEATURES`).

    Parameters
    ----------
    x : array_like, shape (n,)
        Window [any unit].

    Returns
    -------
    ndarray, shape (5,)
        Kurtosis (3 for a Gaussian), skewness, crest factor (peak / rms), impulse factor
        (peak / mean |x|), shape factor (rms / mean |x|), of the mean-free window.
    """
    x = np.asarray(x, dtype=np.float64)
    x = x - x.mean()
    rms = float(np.sqrt(np.mean(x * x)))
    if rms == 0.0:
        return np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    z = x / rms
    peak = float(np.max(np.abs(z)))
    mabs = float(np.mean(np.abs(z)))
    return np.array(
        [float(np.mean(z ** 4)), float(np.mean(z ** 3)), peak, peak / mabs, 1.0 / mabs])


def ses_order_profile(x, fs: float, shaft_hz: float) -> np.ndarray:
    """Pre-whitened SES as modulation depth per order cell, log10 (:data:`ORDER_GRID`).

    Parameters
    ----------
    x : array_like, shape (n,)
        Window [any unit].
    fs : float
        Sample rate [Hz].
    shaft_hz : float
        Mean shaft frequency over the window [Hz] (> 0).

    Returns
    -------
    ndarray, shape (len(ORDER_GRID),)
        log10 of the largest SES line in each order cell divided by the squared envelope's mean
        [-] (floored at :data:`DEPTH_FLOOR`).
    """
    if not shaft_hz > 0:
        raise ValueError(f'shaft_hz {shaft_hz}: give the window\'s shaft frequency in Hz (> 0)')
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    X = prewhiten(segment_dft(x))
    e_w, w2, fs_e = windowed_squared_envelope(X, n, fs, 2.0 * fs / n, fs / 2.56)
    f, s = windowed_ses(e_w, w2, fs_e)
    mean = float(e_w.sum() / w2.sum())
    depth = s / mean if mean > 0 else np.zeros_like(s)
    orders = f / shaft_hz
    cell = np.searchsorted(ORDER_EDGES, orders, side='right') - 1
    keep = (cell >= 0) & (cell < ORDER_GRID.size)
    out = np.full(ORDER_GRID.size, DEPTH_FLOOR)
    np.maximum.at(out, cell[keep], depth[keep])
    return np.log10(np.maximum(out, DEPTH_FLOOR))


def _to_analysis_rate(x: np.ndarray, fs: float) -> np.ndarray:
    if abs(fs - ANALYSIS_RATE_HZ) < 1e-6:
        return x
    from scipy.signal import resample_poly
    r = Fraction(ANALYSIS_RATE_HZ / fs).limit_denominator(1000)
    if abs(float(r) * fs - ANALYSIS_RATE_HZ) > 1e-3:
        raise ValueError(f'sample rate {fs:g} Hz has no small rational ratio to '
                         f'{ANALYSIS_RATE_HZ:g} Hz')
    return resample_poly(x, r.numerator, r.denominator, axis=-1)


def window_features(x, fs: float, shaft_hz: float) -> np.ndarray:
    """Feature vector of one window (:func:`feature_names`): time statistics, then the SES profile.

    Parameters
    ----------
    x : array_like, shape (n,)
        Window at :data:`ANALYSIS_RATE_HZ` [any unit] (see :func:`record_windows`).
    fs : float
        Its sample rate [Hz].
    shaft_hz : float
        Shaft frequency [Hz].
    """
    return np.concatenate([time_statistics(x), ses_order_profile(x, fs, shaft_hz)])


def record_windows(x, fs: float, shaft_hz: float,
                   window_s: float = 1.0) -> Tuple[np.ndarray, np.ndarray]:
    """Features of the non-overlapping windows of a record, resampled to :data:`ANALYSIS_RATE_HZ`.

    Parameters
    ----------
    x : array_like, shape (n,)
        One channel [any unit].
    fs : float
        Its sample rate [Hz].
    shaft_hz : float
        Shaft frequency [Hz] (constant over the record).
    window_s : float
        Window length [s].

    Returns
    -------
    features : ndarray, shape (windows, len(feature_names()))
    t0_s : ndarray, shape (windows,)
        Start of each window [s].
    """
    y = _to_analysis_rate(np.asarray(x, dtype=np.float64), float(fs))
    n = int(round(window_s * ANALYSIS_RATE_HZ))
    k = y.size // n
    feats = [window_features(y[i * n:(i + 1) * n], ANALYSIS_RATE_HZ, shaft_hz) for i in range(k)]
    return (np.array(feats).reshape(k, len(feature_names())), np.arange(k) * window_s)
