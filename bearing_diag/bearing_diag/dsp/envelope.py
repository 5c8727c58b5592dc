"""Band-limited analytic signals and the squared envelope spectrum (SES).

The band-pass filter is an ideal (brick-wall) filter applied to the DFT of the windowed
segment (the same single FFT that gives the amplitude spectrum), and the band is
shifted to base band and inverse transformed at a reduced length. The result is the
complex envelope of the band, decimated to the smallest power-of-two rate that holds its
squared magnitude without aliasing. Squaring the magnitude is invariant to the frequency
shift, so ``|z|^2`` is exactly the squared envelope of the band-passed signal. This is
the same operation as the filter bank of the fast kurtogram (:mod:`bearing_diag.dsp.kurtogram`), so
both share it.

References
----------
R. B. Randall, J. Antoni, "Rolling element bearing diagnostics -- A tutorial",
MSSP 25 (2011) 485-520, Sec. 3.2-3.4 (squared envelope spectrum).
J. Antoni, "Fast computation of the kurtogram for the detection of transient faults",
MSSP 21 (2007) 108-124.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Tuple

import numpy as np
import scipy.fft as sfft
from scipy.signal.windows import tukey

from .spectrum import _window, next_pow2, windowed_dft

#: Fraction of the segment tapered (half at each end) by :func:`squared_envelope` before
#: its circular band-pass, so that the ideal filter sees no jump at the segment edges.
#: (Spectra use the analysis window for the same purpose, see :func:`segment_dft`.)
TAPER_ALPHA = 0.1


@lru_cache(maxsize=16)
def _taper(n: int) -> np.ndarray:
    w = tukey(n, TAPER_ALPHA, sym=False)
    w.setflags(write=False)
    return w


def segment_dft(x, window: str = 'hann', dtype=np.float64) -> np.ndarray:
    """DFT (rfft) of the windowed, mean-free segment: the input of :func:`analytic_band`.

    The analysis window ``w`` makes the circular ideal band-pass see no jump at the
    segment edges; the complex envelope of the band then carries ``w`` as an amplitude
    weighting, ``|z|^2 = w^2 |z_0|^2``, accounted for by :func:`windowed_ses` (SES with
    the window ``w^2``) and by the spectral kurtosis (which divides it out).

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal(s), unit U; last axis time.
    window : str
        :func:`scipy.signal.get_window` name, periodic.
    dtype : numpy dtype
        ``np.float32`` for speed (see :func:`~bearing_diag.dsp.spectrum.windowed_dft`).

    Returns
    -------
    ndarray, complex, shape (..., n // 2 + 1)
    """
    x = np.asarray(x, dtype=dtype)
    return windowed_dft(x - x.mean(axis=-1, keepdims=True), window, dtype=dtype)


def decimated_window(window: str, m: int) -> np.ndarray:
    """The analysis window at the decimated envelope's sample times (length ``m``).

    For the periodic windows of :func:`scipy.signal.get_window` the window of length
    ``n`` sampled every ``n / m`` samples is the window of length ``m``.
    """
    return _window(window, m)


def prewhiten(X) -> np.ndarray:
    """Cepstral pre-whitening (CPW) of a DFT: unit magnitude, phase kept.

    Setting the real cepstrum to zero (except at quefrency 0) is the same as dividing
    the spectrum by its magnitude (Sawalhi & Randall 2011). Discrete lines (shaft,
    gear mesh) and resonance colouring are flattened, so that the impulsive part of
    the signal dominates the envelope over the whole band. The unit is lost: the
    envelope of a whitened signal is dimensionless (relative).

    Parameters
    ----------
    X : ndarray, complex
        rfft of a segment (:func:`segment_dft`).

    Returns
    -------
    ndarray, complex, same shape: ``X / |X|`` (bins with ``|X| == 0`` stay 0).

    References
    ----------
    N. Sawalhi, R. B. Randall, "Signal pre-whitening using cepstrum editing (liftering)
    to enhance fault detection in rolling element bearings", COMADEM 2011.
    P. Borghesani et al., "Application of cepstrum pre-whitening for the diagnosis of
    bearing faults under variable speed conditions", MSSP 36 (2013) 370-384.
    """
    mag = np.abs(X)
    out = np.zeros_like(X)
    np.divide(X, mag, out=out, where=mag > 0)
    return out


def band_bins(n: int, fs: float, low_hz: float, high_hz: float) -> Tuple[int, int]:
    """Half-open DFT bin range ``[k_lo, k_hi)`` of the band ``[low_hz, high_hz)`` for length
    ``n``."""
    if not (0.0 <= low_hz < high_hz):
        raise ValueError(f'band must satisfy 0 <= low < high, got [{low_hz}, {high_hz}] Hz')
    k_lo = max(1, int(round(low_hz * n / fs)))                 # never DC
    k_hi = min(n // 2 + 1, int(round(high_hz * n / fs)))
    if k_hi - k_lo < 2:
        raise ValueError(f'band [{low_hz:g}, {high_hz:g}] Hz is narrower than two bins '
                         f'({fs / n:g} Hz) or outside [0, {fs / 2:g}] Hz; widen it')
    return k_lo, k_hi


def analytic_band(X, n: int, k_lo: int, k_hi: int) -> Tuple[np.ndarray, int]:
    """Complex envelope of the bins ``[k_lo, k_hi)`` of a real signal's rfft, decimated.

    Parameters
    ----------
    X : ndarray, complex, shape (..., n // 2 + 1)
        rfft of the windowed segment of length ``n`` (see :func:`segment_dft`).
    n : int
        Length of the segment [samples].
    k_lo, k_hi : int
        Half-open bin range of the band.

    Returns
    -------
    z : ndarray, complex, shape (..., m)
        Complex envelope: the analytic signal of the band-passed segment shifted down by
        ``k_lo * fs / n`` Hz, at the decimated rate ``fs * m / n``. For a tone of
        amplitude A inside the band, ``|z| == A`` times the analysis window.
    m : int
        Decimated length, ``next_pow2(2 * (k_hi - k_lo))`` capped at ``n``.
    """
    nb = k_hi - k_lo
    m = min(n, next_pow2(2 * nb))
    Z = np.zeros(X.shape[:-1] + (m,), dtype=X.dtype)
    Z[..., :nb] = X[..., k_lo:k_hi]
    z = sfft.ifft(Z, axis=-1, overwrite_x=True)
    z *= 2.0 * m / n
    return z, m


def squared_envelope(x, fs: float, low_hz: float, high_hz: float) -> Tuple[np.ndarray, float]:
    """Squared envelope ``|analytic(bandpass(x))|^2`` of the band ``[low_hz, high_hz)``.

    Circular (boxcar) DFT band-pass with a 10 % Tukey taper: exact for a periodic
    segment, with the taper's ends deviating. For spectra use :func:`envelope_spectrum`.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal(s), unit U (m/s^2).
    fs : float
        Sample rate [Hz].
    low_hz, high_hz : float
        Demodulation band [Hz].

    Returns
    -------
    env2 : ndarray, shape (..., m)
        Squared envelope [U^2] at the decimated rate.
    fs_env : float
        Rate of ``env2`` [Hz] (``fs * m / n``).
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    k_lo, k_hi = band_bins(n, fs, low_hz, high_hz)
    z, m = analytic_band(np.fft.rfft(x * _taper(n), axis=-1), n, k_lo, k_hi)
    return np.abs(z) ** 2, fs * m / n


def windowed_squared_envelope(X, n: int, fs: float, low_hz: float, high_hz: float,
                              window: str = 'hann') -> Tuple[np.ndarray, np.ndarray, float]:
    """Squared envelope of a band from the windowed DFT, with its window weighting.

    Returns
    -------
    e_w : ndarray, shape (..., m)
        ``|z|^2``, the squared envelope weighted by ``w^2`` [U^2].
    w2 : ndarray, shape (m,)
        ``w^2`` at the envelope's samples.
    fs_env : float
        Envelope rate [Hz].
    """
    k_lo, k_hi = band_bins(n, fs, low_hz, high_hz)
    z, m = analytic_band(X, n, k_lo, k_hi)
    w = decimated_window(window, m).astype(z.real.dtype, copy=False)
    return z.real ** 2 + z.imag ** 2, w * w, fs * m / n


def windowed_ses(e_w, w2, fs_env: float) -> Tuple[np.ndarray, np.ndarray]:
    """SES from a ``w^2``-weighted squared envelope: window ``w^2``, amplitude-correct.

    The weighted mean ``sum(e_w) / sum(w2)`` is removed as ``mean * w2`` (so the DC of
    the envelope does not leak through the window), and the DFT is divided by the
    coherent gain ``sum(w2)`` and doubled: a component ``B cos(2 pi f t)`` of the squared
    envelope shows as ``B`` at ``f``.
    """
    w2s = float(w2.sum())
    s = e_w - (e_w.sum(axis=-1, keepdims=True) / w2s) * w2
    S = np.abs(sfft.rfft(s, axis=-1))
    S *= 2.0 / w2s
    S[..., 0] *= 0.5
    return np.fft.rfftfreq(e_w.shape[-1], 1.0 / fs_env), S


def envelope_spectrum(x, fs: float, low_hz: float, high_hz: float,
                      X=None, window: str = 'hann') -> Tuple[np.ndarray, np.ndarray]:
    """Squared envelope spectrum (SES) of the band ``[low_hz, high_hz)``.

    One FFT of the windowed segment, an ideal band-pass on it, the decimated complex
    envelope, and the amplitude spectrum of its squared magnitude with the window
    ``w^2`` (:func:`windowed_ses`). A squared-envelope component ``B cos(2 pi f t)``
    shows as ``B`` at ``f``. Example: an AM signal
    ``(1 + mu cos(2 pi fm t)) cos(2 pi fc t)`` has squared envelope
    ``1 + mu^2/2 + 2 mu cos(2 pi fm t) + mu^2/2 cos(4 pi fm t)``: lines ``2 mu`` at fm
    and ``mu^2 / 2`` at 2 fm.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal(s), unit U (m/s^2).
    fs : float
        Sample rate [Hz].
    low_hz, high_hz : float
        Demodulation band [Hz]; it should hold a structural resonance excited by the
        impacts (choose it with :func:`bearing_diag.dsp.kurtogram.fast_kurtogram`).
    X : ndarray, optional
        Precomputed :func:`segment_dft` of ``x`` with the same ``window`` (saves the
        forward FFT when several bands or a kurtogram are computed on one segment).
    window : str
        Analysis window.

    Returns
    -------
    freqs_hz : ndarray, shape (m // 2 + 1,)
        Envelope frequencies [Hz]; resolution ``fs / n`` (that of the segment).
    ses : ndarray, shape (..., m // 2 + 1)
        SES amplitude [U^2].
    """
    x = np.asarray(x)
    n = x.shape[-1]
    if X is None:
        X = segment_dft(x, window)
    e_w, w2, fs_e = windowed_squared_envelope(X, n, fs, low_hz, high_hz, window)
    return windowed_ses(e_w, w2, fs_e)
