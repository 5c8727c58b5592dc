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

With the bearing's kinematic fault orders given, the vector goes on with the *fault-line*
features (:func:`fault_line_features`, :data:`LINE_FEATURES`): the height of the SES line at
each fault order, its harmonics and its modulation sidebands, each over the SES's own local
floor (the median around it), in dB, in the pre-whitened SES and in the SES of the band of
highest spectral kurtosis. A ratio of two parts of the same spectrum does not depend on the
measurement chain's gain, on the level of the structural path or on how the resonances colour
it -- the parts a simulation of an uncalibrated rig cannot know -- and the median floor
follows a broadband background, so what is left is the physics: whether the impacts repeat at
the defect's order.

With ``bands``, the vector ends with the window's *spectral shape*
(:func:`band_power_shares`, :data:`BAND_FEATURES`): the log10 share of its power in 500 Hz bands
from 0 to 6 kHz. A share is a ratio within one spectrum, so it does not depend on the chain's
gain either; it is what tells a damaged bearing excited at random (a ball pit off its rolling
track: its bearing block's mode is fed, but nothing repeats) from a healthy one, which every
other feature here sees alike. It is tied to the rig's resonances in Hz, so a classifier that
uses it holds for the rig it was trained on (with its modes randomised).

Windows at other sample rates are resampled to :data:`ANALYSIS_RATE_HZ` first, so a 48 kHz and
a 12 kHz record give comparable statistics (the same bandwidth).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Dict, List, Optional, Tuple

import numpy as np

from .envelope import prewhiten, segment_dft, windowed_ses, windowed_squared_envelope

__all__ = ['ANALYSIS_RATE_HZ', 'ORDER_GRID', 'TIME_FEATURES', 'LINE_FEATURES', 'BAND_EDGES_HZ',
           'BAND_FEATURES', 'feature_names', 'time_statistics', 'ses_order_profile',
           'line_over_floor_db', 'spectral_kurtosis', 'fault_line_features',
           'band_power_shares', 'window_features', 'record_windows']

#: Sample rate the features are computed at [Hz] (CWRU's 12 kHz DAQ rate).
ANALYSIS_RATE_HZ = 12000.0
#: Edges of the order grid of the SES profile [orders of the shaft]: 0.2 .. 11.0 in steps of
#: 0.1 (the fundamental and second harmonic of every CWRU fault order, with shaft sidebands).
ORDER_EDGES = np.round(np.arange(0.2, 11.0 + 1e-9, 0.1), 6)
#: Centres of the grid cells [orders].
ORDER_GRID = np.round(0.5 * (ORDER_EDGES[1:] + ORDER_EDGES[:-1]), 6)
TIME_FEATURES = ('kurtosis', 'skewness', 'crest_factor', 'impulse_factor', 'shape_factor')
#: Edges of the bands of :func:`band_power_shares` [Hz]: 500 Hz wide, 0 .. 6 kHz (the analysis
#: rate's Nyquist frequency).
BAND_EDGES_HZ = np.arange(0.0, 6000.0 + 1e-9, 500.0)
BAND_FEATURES = tuple(f'band_share_{lo / 1e3:g}_{hi / 1e3:g}_khz'
                      for lo, hi in zip(BAND_EDGES_HZ[:-1], BAND_EDGES_HZ[1:]))
#: Welch segment of :func:`band_power_shares` [samples]: 11.7 Hz resolution at 12 kHz.
BAND_SEGMENT = 1024
#: Floor of a band's share before the log10 [-].
SHARE_FLOOR = 1e-9
#: Floor of the modulation depth before the log10 [-].
DEPTH_FLOOR = 1e-5
#: The SES lines of :func:`fault_line_features`: (name, fault order, multiple, sideband order).
#: Outer race: a fixed defect struck at BPFO, unmodulated (its place in the load zone does not
#: move). Inner race: BPFI, amplitude-modulated once per revolution as the defect turns
#: through the load zone, so sidebands at +-1 shaft order. Ball: a spalled ball strikes both
#: races once per spin revolution, at 2 x BSF, carried round the load zone by the cage, so
#: sidebands at +-FTF; BSF itself is where one race's strikes show. Shaft 1x and 2x and the
#: cage (FTF) are in every class (Randall & Antoni, MSSP 25, 2011, section 2.1 and Fig. 3).
_LINES = (('BPFO_1', 'BPFO', 1, None), ('BPFO_2', 'BPFO', 2, None), ('BPFO_3', 'BPFO', 3, None),
          ('BPFI_1', 'BPFI', 1, None), ('BPFI_2', 'BPFI', 2, None), ('BPFI_3', 'BPFI', 3, None),
          ('BPFI_1_sb_shaft', 'BPFI', 1, 'shaft'),
          ('BSF_1', 'BSF', 1, None), ('BSF_2', 'BSF', 2, None), ('BSF_4', 'BSF', 4, None),
          ('BSF_2_sb_FTF', 'BSF', 2, 'FTF'),
          ('FTF_1', 'FTF', 1, None), ('shaft_1', 'shaft', 1, None), ('shaft_2', 'shaft', 2, None))
#: The lines of the band of highest spectral kurtosis (fault fundamentals only).
_SK_LINES = ('BPFO_1', 'BPFI_1', 'BSF_2')
#: Names of the fault-line features, in order: the pre-whitened SES's lines, then the
#: spectral-kurtosis band's lines and its SK.
LINE_FEATURES = tuple(f'line_{n[0]}_db' for n in _LINES) + \
    tuple(f'skband_{n}_db' for n in _SK_LINES) + ('skband_sk',)
#: Relative tolerance of a line's frequency [-]: the cage of a real bearing slips 1-2 %
#: (Randall & Antoni 2011, section 2.1), and the speed in a record's header is nominal.
LINE_TOLERANCE = 0.02
#: Half width of the local floor around a line [shaft orders], the line's own tolerance
#: and that of its neighbours at +-1 order excluded by the median.
FLOOR_HALF_WIDTH_ORDERS = 0.5
#: STFT segment of the spectral kurtosis [samples at ANALYSIS_RATE_HZ]: 32 (2.7 ms, 375 Hz
#: bins). A band's SK is high only while its segments hold an impact some of the time and none
#: the rest, so the segment has to be at most half the shortest period between impacts (BPFI
#: of a 6205 at 1797 rpm: 162 Hz, 6.2 ms) and longer than a ring-down (~1-2 ms at a 3 kHz
#: resonance with a few % damping).
SK_SEGMENT = 32


def feature_names(fault_lines: bool = False, bands: bool = False) -> List[str]:
    """Names of the entries of :func:`window_features`, in order (with the fault-line features
    when ``fault_lines``, then the band shares when ``bands``)."""
    return list(TIME_FEATURES) + [f'ses_order_{o:.2f}' for o in ORDER_GRID] + \
        (list(LINE_FEATURES) if fault_lines else []) + (list(BAND_FEATURES) if bands else [])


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


def _check_shaft(shaft_hz: float) -> None:
    if not shaft_hz > 0:
        raise ValueError(f'shaft_hz {shaft_hz}: give the window\'s shaft frequency in Hz (> 0)')


def _whitened_ses(X, n: int, fs: float):
    """(frequencies [Hz], SES, mean of the squared envelope) of the pre-whitened window over
    the diagnostic node's ``whitened`` band ``[2 fs / n, fs / 2.56]``, from its DFT ``X``."""
    e_w, w2, fs_e = windowed_squared_envelope(prewhiten(X), n, fs, 2.0 * fs / n, fs / 2.56)
    f, s = windowed_ses(e_w, w2, fs_e)
    return f, s, float(e_w.sum() / w2.sum())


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
    _check_shaft(shaft_hz)
    x = np.asarray(x, dtype=np.float64)
    f, s, mean = _whitened_ses(segment_dft(x), x.shape[-1], fs)
    depth = s / mean if mean > 0 else np.zeros_like(s)
    orders = f / shaft_hz
    cell = np.searchsorted(ORDER_EDGES, orders, side='right') - 1
    keep = (cell >= 0) & (cell < ORDER_GRID.size)
    out = np.full(ORDER_GRID.size, DEPTH_FLOOR)
    np.maximum.at(out, cell[keep], depth[keep])
    return np.log10(np.maximum(out, DEPTH_FLOOR))


def line_over_floor_db(f, s, line_hz: float, shaft_hz: float,
                       tolerance: float = LINE_TOLERANCE,
                       floor_half_width_hz: float = None) -> float:
    """Height of a spectrum's line over its local floor [dB].

    Parameters
    ----------
    f : ndarray, shape (m,)
        Frequency axis [Hz], uniform.
    s : ndarray, shape (m,)
        Magnitude spectrum (an SES) [any unit].
    line_hz : float
        Expected frequency of the line [Hz].
    shaft_hz : float
        Shaft frequency [Hz]: the floor spans ``FLOOR_HALF_WIDTH_ORDERS`` orders either side.
    tolerance : float
        The line is the largest value within ``line_hz * (1 +- tolerance)``, and at least one
        bin either side [-].
    floor_half_width_hz : float, optional
        Half width of the floor band [Hz] (default ``FLOOR_HALF_WIDTH_ORDERS * shaft_hz``).

    Returns
    -------
    float
        ``10 log10(line / median of the band outside the line's tolerance)`` [dB]; 0 for a
        flat spectrum, about 2.6 dB on average for noise alone (the largest of a few
        Rayleigh-distributed bins over their median); nan when the line lies outside ``f``.
    """
    df = float(f[1] - f[0])
    half = max(tolerance * line_hz, 1.01 * df)
    band = FLOOR_HALF_WIDTH_ORDERS * shaft_hz if floor_half_width_hz is None \
        else floor_half_width_hz
    near = np.abs(f - line_hz)
    on = near <= half
    floor = (near <= band) & ~on & (f >= 2 * df)
    if not on.any() or floor.sum() < 3:
        return math.nan
    fl = float(np.median(s[floor]))
    peak = float(s[on].max())
    if fl <= 0:
        return 0.0 if peak <= 0 else 60.0
    return 10.0 * math.log10(max(peak, 1e-300) / fl)


def _lines_db(f, s, shaft_hz: float, orders: Dict[str, float], lines) -> List[float]:
    out = []
    for _name, fam, mult, sb in lines:
        centre = mult * orders[fam] * shaft_hz
        if sb is None:
            out.append(line_over_floor_db(f, s, centre, shaft_hz))
        else:
            d = orders[sb] * shaft_hz
            out.append(0.5 * (line_over_floor_db(f, s, centre - d, shaft_hz)
                              + line_over_floor_db(f, s, centre + d, shaft_hz)))
    return out


def spectral_kurtosis(x, fs: float, nperseg: int = SK_SEGMENT) -> Tuple[np.ndarray, np.ndarray]:
    """Spectral kurtosis of a window from its short-time Fourier transform (Antoni, MSSP 20,
    2006, Eq. 9 with the STFT estimator).

    Parameters
    ----------
    x : array_like, shape (n,)
        Window [any unit].
    fs : float
        Sample rate [Hz].
    nperseg : int
        Hann segment length [samples], 50 % overlap.

    Returns
    -------
    f : ndarray
        Frequencies [Hz].
    sk : ndarray
        ``<|X|^4> / <|X|^2>^2 - 2`` per frequency [-]: 0 for stationary Gaussian noise, -1
        for a steady tone, large where the band holds repeated transients. Independent of the
        gain and of the colouring of the path (each band is normalised by its own power).
    """
    from scipy.signal import stft
    f, _t, Z = stft(np.asarray(x, dtype=np.float64), fs, nperseg=nperseg, noverlap=nperseg // 2,
                    boundary=None, padded=False)
    p = np.abs(Z) ** 2
    m2 = p.mean(axis=-1)
    m4 = (p * p).mean(axis=-1)
    with np.errstate(invalid='ignore', divide='ignore'):
        sk = np.where(m2 > 0, m4 / np.maximum(m2, 1e-300) ** 2 - 2.0, 0.0)
    return f, sk


def fault_line_features(x, fs: float, shaft_hz: float, fault_orders: Dict[str, float]
                        ) -> np.ndarray:
    """Fault-line features of a window (:data:`LINE_FEATURES`): SES lines over their floor.

    Parameters
    ----------
    x : array_like, shape (n,)
        Window [any unit].
    fs : float
        Sample rate [Hz].
    shaft_hz : float
        Shaft frequency [Hz] (> 0).
    fault_orders : dict
        ``BPFO``, ``BPFI``, ``BSF``, ``FTF`` [orders]
        (:meth:`bearing_common.catalog.Bearing.fault_orders`).

    Returns
    -------
    ndarray, shape (len(LINE_FEATURES),)
        For each line of the pre-whitened SES (as :func:`ses_order_profile` uses), its height
        over the local floor [dB] (:func:`line_over_floor_db`; a sideband pair: the mean of the
        two); then the same for the fault fundamentals in the SES of the band of highest
        spectral kurtosis (1/8 of the analysed band wide, centred between ``fs / 32`` and
        ``fs / 2.56``: the band where the impacts excite a resonance best, Antoni & Randall,
        MSSP 20, 2006), and that band's mean spectral kurtosis [-].
    """
    _check_shaft(shaft_hz)
    missing = [k for k in ('BPFO', 'BPFI', 'BSF', 'FTF') if k not in fault_orders]
    if missing:
        raise ValueError(f'fault_orders lacks {", ".join(missing)}: give the bearing\'s '
                         'Bearing.fault_orders()')
    orders = dict(fault_orders, shaft=1.0)
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    X = segment_dft(x)
    f, s, _mean = _whitened_ses(X, n, fs)
    out = _lines_db(f, s, shaft_hz, orders, _LINES)
    # the band of highest spectral kurtosis
    fk, sk = spectral_kurtosis(x, fs)
    bw = (fs / 2.56) / 8.0
    lo_c, hi_c = fs / 32.0 + bw / 2, fs / 2.56 - bw / 2
    centres = fk[(fk >= lo_c) & (fk <= hi_c)]
    band_sk = [float(sk[np.abs(fk - c) <= bw / 2].mean()) for c in centres]
    c = float(centres[int(np.argmax(band_sk))])
    e_w, w2, fs_e = windowed_squared_envelope(X, n, fs, c - bw / 2, c + bw / 2)
    f, s = windowed_ses(e_w, w2, fs_e)
    by = {ln[0]: ln for ln in _LINES}
    out += _lines_db(f, s, shaft_hz, orders, [by[k] for k in _SK_LINES])
    out.append(float(max(band_sk)))
    return np.nan_to_num(np.array(out), nan=0.0)


def band_power_shares(x, fs: float) -> np.ndarray:
    """log10 of the share of a window's power in each band of :data:`BAND_EDGES_HZ`.

    Parameters
    ----------
    x : array_like, shape (n,)
        Window [any unit], n >= :data:`BAND_SEGMENT`.
    fs : float
        Its sample rate [Hz] (bands above fs/2 hold nothing: :data:`SHARE_FLOOR`).

    Returns
    -------
    ndarray, shape (len(BAND_FEATURES),)
        ``log10(P_band / P_total + SHARE_FLOOR)`` [-], the PSD by Welch's method (Hann,
        :data:`BAND_SEGMENT` samples, half overlap) of the mean-removed window; a band's power is
        the sum of the PSD bins in ``[lo, hi)``. A constant (or silent) window gives the floor
        in every band.
    """
    from scipy.signal import welch
    x = np.asarray(x, dtype=np.float64)
    if x.size < BAND_SEGMENT:
        raise ValueError(f'band_power_shares: a window of {x.size} samples is shorter than the '
                         f'Welch segment ({BAND_SEGMENT}); give a longer window')
    f, p = welch(x - x.mean(), fs, nperseg=BAND_SEGMENT)
    total = float(p.sum())
    if not total > 0:
        return np.full(len(BAND_FEATURES), math.log10(SHARE_FLOOR))
    return np.array([math.log10(float(p[(f >= lo) & (f < hi)].sum()) / total + SHARE_FLOOR)
                     for lo, hi in zip(BAND_EDGES_HZ[:-1], BAND_EDGES_HZ[1:])])


def _to_analysis_rate(x: np.ndarray, fs: float) -> np.ndarray:
    if abs(fs - ANALYSIS_RATE_HZ) < 1e-6:
        return x
    from scipy.signal import resample_poly
    r = Fraction(ANALYSIS_RATE_HZ / fs).limit_denominator(1000)
    if abs(float(r) * fs - ANALYSIS_RATE_HZ) > 1e-3:
        raise ValueError(f'sample rate {fs:g} Hz has no small rational ratio to '
                         f'{ANALYSIS_RATE_HZ:g} Hz')
    return resample_poly(x, r.numerator, r.denominator, axis=-1)


def window_features(x, fs: float, shaft_hz: float,
                    fault_orders: Optional[Dict[str, float]] = None,
                    bands: bool = False) -> np.ndarray:
    """Feature vector of one window (:func:`feature_names`): time statistics, the SES profile,
    with ``fault_orders`` the fault-line features (:func:`fault_line_features`), with ``bands``
    the band shares (:func:`band_power_shares`).

    Parameters
    ----------
    x : array_like, shape (n,)
        Window at :data:`ANALYSIS_RATE_HZ` [any unit] (see :func:`record_windows`).
    fs : float
        Its sample rate [Hz].
    shaft_hz : float
        Shaft frequency [Hz].
    fault_orders : dict, optional
        The bearing's fault orders (:meth:`bearing_common.catalog.Bearing.fault_orders`).
    bands : bool
        Append :func:`band_power_shares`.
    """
    parts = [time_statistics(x), ses_order_profile(x, fs, shaft_hz)]
    if fault_orders is not None:
        parts.append(fault_line_features(x, fs, shaft_hz, fault_orders))
    if bands:
        parts.append(band_power_shares(x, fs))
    return np.concatenate(parts)


def record_windows(x, fs: float, shaft_hz: float, window_s: float = 1.0,
                   fault_orders: Optional[Dict[str, float]] = None, bands: bool = False
                   ) -> Tuple[np.ndarray, np.ndarray]:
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
    fault_orders : dict, optional
        The bearing's fault orders: the fault-line features are appended.
    bands : bool
        Append the band shares (:func:`band_power_shares`).

    Returns
    -------
    features : ndarray, shape (windows, len(feature_names()))
    t0_s : ndarray, shape (windows,)
        Start of each window [s].
    """
    y = _to_analysis_rate(np.asarray(x, dtype=np.float64), float(fs))
    n = int(round(window_s * ANALYSIS_RATE_HZ))
    k = y.size // n
    feats = [window_features(y[i * n:(i + 1) * n], ANALYSIS_RATE_HZ, shaft_hz, fault_orders,
                             bands) for i in range(k)]
    return (np.array(feats).reshape(k, len(feature_names(fault_orders is not None, bands))),
            np.arange(k) * window_s)
