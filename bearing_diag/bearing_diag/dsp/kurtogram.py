"""Spectral kurtosis and the fast kurtogram: choosing the demodulation band.

The kurtogram maps the spectral kurtosis (SK) of band-passed complex envelopes over a
dyadic grid of bands (Antoni 2007): level ``k`` splits ``[0, fs/2]`` into ``2**k``
bands, the intermediate level ``k + log2(3) - 1`` into ``3 * 2**k`` bands. Impulsive
fault signals (repetitive transients exciting a resonance) have a large SK in the
bands that hold the resonance; stationary Gaussian noise has SK = 0 in every band.

The filters here are ideal DFT-domain band-passes (see
:func:`bearing_diag.dsp.envelope.analytic_band`) instead of Antoni's quasi-analytic
FIR tree; the grid of bands and the SK estimator are his.

References
----------
J. Antoni, "Fast computation of the kurtogram for the detection of transient faults",
MSSP 21 (2007) 108-124, Eq. (2) (SK of a complex envelope) and Fig. 2 (the grid).
J. Antoni, R. B. Randall, "The spectral kurtosis: application to the vibratory
surveillance and diagnostics of rotating machines", MSSP 20 (2006) 308-331.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional

import numpy as np
import scipy.fft as sfft

from .envelope import decimated_window, segment_dft
from .spectrum import next_pow2


@dataclass
class KurtogramBand:
    """The band with the largest spectral kurtosis."""

    low_hz: float
    high_hz: float
    level: float            # kurtogram level (k or k + log2(3) - 1)
    kurtosis: float         # spectral kurtosis of the band's complex envelope [-]


@dataclass
class Kurtogram:
    levels: List[float]               # one per row
    band_edges_hz: List[np.ndarray]   # per row, shape (nbands + 1,)
    kurtosis: List[np.ndarray]        # per row, shape (..., nbands)
    best: KurtogramBand


def spectral_kurtosis_of_bands(X, n: int, starts, nb: int, segments: int = 1,
                               window: str = 'hann') -> np.ndarray:
    """SK of the complex envelopes of equal-width bands ``[s, s + nb)`` (bins).

    Parameters
    ----------
    X : ndarray, complex, shape (..., n // 2 + 1)
        rfft of the windowed segment (:func:`~bearing_diag.dsp.envelope.segment_dft`).
    n : int
        Segment length [samples].
    starts : array_like of int, shape (b,)
        First bin of each band.
    nb : int
        Bins per band (>= 2).
    segments : int
        The envelope is split into this many equal parts, the SK estimated in each and
        the median returned. A fault repeats its impacts in every part; a single
        spike (electrical glitch, knock) lifts one part only, so the median ignores it.
    window : str
        Analysis window of ``X``; the envelope is divided by it where it exceeds 1/2
        (so the amplitude weighting does not count as non-stationarity) and the rest
        is not used.

    Returns
    -------
    ndarray, shape (..., b)
        ``E|z|^4 / (E|z|^2)^2 - 2`` per band (0 for complex Gaussian noise).
    """
    starts = np.asarray(starts, dtype=np.intp)
    m = min(n, next_pow2(2 * nb))
    idx = starts[:, None] + np.arange(nb)[None, :]
    Z = np.zeros(X.shape[:-1] + (starts.size, m), dtype=X.dtype)
    Z[..., :nb] = X[..., idx]
    z = sfft.ifft(Z, axis=-1, overwrite_x=True)
    w2 = decimated_window(window, m) ** 2
    keep = w2 >= 0.25
    e = (z.real ** 2 + z.imag ** 2)[..., keep] / w2[keep].astype(z.real.dtype)
    seg = max(1, min(int(segments), e.shape[-1] // 16))
    L = e.shape[-1] // seg
    e = e[..., :seg * L].reshape(e.shape[:-1] + (seg, L))
    m2 = e.mean(axis=-1)
    m4 = (e * e).mean(axis=-1)
    with np.errstate(invalid='ignore', divide='ignore'):
        sk = np.where(m2 > 0, m4 / (m2 * m2) - 2.0, 0.0)
    return np.median(sk, axis=-1)


def kurtogram_levels(max_level: int) -> List[tuple]:
    """(level, number of bands) of the 1/3-binary grid up to ``max_level``."""
    rows = [(0.0, 1)]
    for k in range(0, max_level):
        rows.append((math.log2(3 * 2 ** k), 3 * 2 ** k))   # levels 1.6, 2.6, ...
        rows.append((float(k + 1), 2 ** (k + 1)))
    rows.sort()
    return rows


def fast_kurtogram(x, fs: float, max_level: Optional[int] = None,
                   min_bandwidth_hz: float = 0.0, min_low_hz: float = 0.0,
                   max_high_hz: Optional[float] = None, segments: int = 8,
                   X=None, window: str = 'hann') -> Kurtogram:
    """Fast kurtogram of ``x`` and the band of maximal spectral kurtosis.

    Parameters
    ----------
    x : array_like, shape (n,) or (c, n)
        Signal [m/s^2]. With several channels the SK is averaged over channels to
        choose one common band (row ``kurtosis`` keeps the channel axis).
    fs : float
        Sample rate [Hz].
    max_level : int, optional
        Deepest binary level. Default ``floor(log2(n)) - 7`` (Antoni 2007), so that the
        narrowest band's envelope still has >= 128 samples.
    min_bandwidth_hz : float
        Bands narrower than this are not candidates [Hz]. A band must be wider than
        the highest envelope frequency to be resolved (harmonics x fault frequency,
        plus shaft sidebands), else the fault lines are filtered away.
    min_low_hz : float
        Bands starting below this are not candidates [Hz] (keeps the shaft and gear
        mesh region out of the demodulation band).
    max_high_hz : float, optional
        Bands ending above this are not candidates [Hz]. Default ``fs / 2.56``, the
        usable bandwidth of an anti-aliased acquisition (the analyser convention: the
        anti-alias filter's transition band lies between fs/2.56 and fs/2).
    segments : int
        Robust SK: median over this many parts of the window (see
        :func:`spectral_kurtosis_of_bands`); 1 gives Antoni's plain estimator.
    X : ndarray, optional
        Precomputed :func:`~bearing_diag.dsp.envelope.segment_dft` of ``x``.
    window : str
        Analysis window of ``X``.

    Returns
    -------
    Kurtogram
        The SK grid (NaN for bands outside the constraints, which are not computed;
        rows narrower than ``min_bandwidth_hz`` are left out) and ``best`` (a
        :class:`KurtogramBand`). When no band meets the constraints, ``best`` is the
        full usable band ``[0, max_high_hz]``.
    """
    x = np.asarray(x)
    n = x.shape[-1]
    if X is None:
        X = segment_dft(x, window)
    if max_level is None:
        max_level = max(1, int(math.floor(math.log2(n))) - 7)
    if max_high_hz is None:
        max_high_hz = fs / 2.56
    half = n // 2
    levels, edges_all, sk_all = [], [], []
    best = KurtogramBand(0.0, fs / 2.0, 0.0, -np.inf)
    for level, nbands in kurtogram_levels(max_level):
        nb = half // nbands
        bw = nb * fs / n
        if nb < 4 or bw < min_bandwidth_hz:
            continue
        starts = np.round(np.arange(nbands) * half / nbands).astype(np.intp)
        edges = np.append(starts, starts[-1] + nb) * fs / n
        ok = (edges[:-1] >= min_low_hz) & (edges[1:] <= max_high_hz + 0.5 * fs / n)
        sk = np.full(X.shape[:-1] + (nbands,), np.nan)
        if ok.any():          # only the candidate bands are computed
            sk[..., ok] = spectral_kurtosis_of_bands(X, n, starts[ok], nb, segments, window)
        levels.append(level)
        edges_all.append(edges)
        sk_all.append(sk)
        if ok.any():
            score = np.where(ok, sk.reshape(-1, nbands).mean(axis=0), -np.inf)
            i = int(np.argmax(score))
            if score[i] > best.kurtosis:
                best = KurtogramBand(float(edges[i]), float(edges[i] + bw), level, float(score[i]))
    if not np.isfinite(best.kurtosis):
        best = KurtogramBand(0.0, min(fs / 2.0, max_high_hz), 0.0, 0.0)
    return Kurtogram(levels, edges_all, sk_all, best)
