"""Amplitude spectra and sub-bin peak estimation.

All functions are pure numpy; inputs are sampled signals in their physical unit
(m/s^2 on the rig's topics) and sample rates in Hz.

References
----------
G. Heinzel, A. Ruediger, R. Schilling, "Spectrum and spectral density estimation by
the Discrete Fourier transform (DFT)", Max-Planck-Institut fuer Gravitationsphysik, 2002
(amplitude normalisation by the window's coherent gain, Sec. 9).
E. Jacobsen, P. Kootsookos, "Fast, accurate frequency estimators", IEEE Signal
Processing Magazine 24(3), 2007, 123-125 (parabolic interpolation of log magnitude).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Optional, Tuple

import numpy as np
import scipy.fft as sfft
from scipy.signal import get_window


@lru_cache(maxsize=32)
def _window(name: str, n: int) -> np.ndarray:
    """Periodic (DFT-even) window of length ``n``, cached and read-only."""
    w = get_window(name, n, fftbins=True).astype(np.float64)
    w.setflags(write=False)
    return w


def next_pow2(n: int) -> int:
    """Smallest power of two >= ``n`` (n >= 1)."""
    return 1 << max(0, int(np.ceil(np.log2(max(1, int(n))))))


def windowed_dft(x, window: str = 'hann', nfft: Optional[int] = None,
                 dtype=np.float64) -> np.ndarray:
    """Rfft of the windowed segment(s): the one FFT a window's analysis needs.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal(s); last axis time.
    window : str
        :func:`scipy.signal.get_window` name (periodic form).
    nfft : int, optional
        FFT length >= n; default n.
    dtype : numpy dtype
        ``np.float32`` halves the cost (pocketfft single precision; ~1e-7 relative
        error, 140 dB dynamic range, ample for vibration); default double.

    Returns
    -------
    ndarray, complex, shape (..., nfft // 2 + 1)
    """
    x = np.asarray(x, dtype=dtype)
    n = x.shape[-1]
    w = _window(window, n).astype(dtype, copy=False)
    return sfft.rfft(x * w, n=nfft, axis=-1)


def amplitude_from_dft(X, n: int, window: str = 'hann', nfft: Optional[int] = None) -> np.ndarray:
    """Single-sided peak amplitude from :func:`windowed_dft` output (coherent-gain corrected)."""
    nfft = n if nfft is None else int(nfft)
    spec = np.abs(X)
    spec *= 2.0 / _window(window, n).sum()
    spec[..., 0] *= 0.5
    if nfft % 2 == 0:
        spec[..., -1] *= 0.5
    return spec


def amplitude_spectrum(x, fs: float, window: str = 'hann',
                       nfft: Optional[int] = None,
                       dtype=np.float64) -> Tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum, amplitude-correct for a tone.

    A tone ``A cos(2 pi f t + phi)`` whose frequency falls on a bin gives a peak of
    ``A`` at that bin (in the unit of ``x``), whatever the window: the DFT is divided by
    the window's coherent gain ``sum(w)``, and bins other than DC (and Nyquist for even
    ``nfft``) are doubled.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal(s), unit U (e.g. m/s^2). The last axis is time; leading axes (channels)
        are processed at once.
    fs : float
        Sample rate [Hz].
    window : str
        Window name understood by :func:`scipy.signal.get_window` (``'hann'``,
        ``'boxcar'``, ``'flattop'``...). Periodic form.
    nfft : int, optional
        FFT length >= n (zero-padding interpolates the spectrum; it does not add
        resolution). Default ``n``.
    dtype : numpy dtype
        Computation precision (see :func:`windowed_dft`).

    Returns
    -------
    freqs_hz : ndarray, shape (nfft // 2 + 1,)
        Bin frequencies [Hz], spacing ``fs / nfft``.
    amplitude : ndarray, shape (..., nfft // 2 + 1)
        Peak amplitude [U].
    """
    x = np.asarray(x)
    if x.shape[-1] < 2:
        raise ValueError(f'need at least 2 samples, got {x.shape[-1]}')
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f'fs must be a finite positive sample rate in Hz, got {fs!r}')
    n = x.shape[-1]
    nfft = n if nfft is None else int(nfft)
    if nfft < n:
        raise ValueError(f'nfft ({nfft}) must be >= the number of samples ({n})')
    X = windowed_dft(x, window, nfft, dtype)
    return np.fft.rfftfreq(nfft, 1.0 / fs), amplitude_from_dft(X, n, window, nfft)


def _parabolic(ym1: float, y0: float, yp1: float) -> Tuple[float, float]:
    """Vertex (offset in bins, value) of the parabola through three equally spaced points."""
    den = ym1 - 2.0 * y0 + yp1
    if den >= 0.0:            # not a maximum (flat or concave-up): keep the centre bin
        return 0.0, y0
    p = 0.5 * (ym1 - yp1) / den
    p = min(0.5, max(-0.5, p))
    return p, y0 - 0.25 * (ym1 - yp1) * p


def refine_peak(freqs, spectrum, f_guess: float, search_hz: float) -> Tuple[float, float]:
    """Highest peak of ``spectrum`` within ``f_guess +/- search_hz``, located below one bin.

    The largest bin in the search range is refined by a parabola through the logarithm
    of the magnitudes at that bin and its two neighbours (Gaussian interpolation,
    Jacobsen & Kootsookos 2007). For a Hann-windowed tone the frequency error is below
    2 % of a bin and the amplitude error below 4 % without zero-padding; with
    ``nfft = 2 n`` in :func:`amplitude_spectrum` both drop below 0.2 %. The amplitude returned is
    the interpolated peak height (scallop loss corrected for a tone).

    Parameters
    ----------
    freqs : array_like, shape (m,)
        Equally spaced bin frequencies [Hz] (or orders).
    spectrum : array_like, shape (m,)
        Magnitudes (amplitude or power) at ``freqs``, >= 0.
    f_guess : float
        Centre of the search range [Hz].
    search_hz : float
        Half width of the search range [Hz]; at least one bin is always searched.

    Returns
    -------
    f_peak_hz : float
        Interpolated peak frequency [Hz]. ``nan`` when the range lies outside ``freqs``.
    amplitude : float
        Interpolated peak magnitude, unit of ``spectrum``; ``nan`` likewise.
    """
    f = np.asarray(freqs, dtype=np.float64)
    s = np.asarray(spectrum, dtype=np.float64)
    if f.shape != s.shape or f.ndim != 1 or f.size < 3:
        raise ValueError('freqs and spectrum must be 1-D arrays of the same length >= 3')
    df = f[1] - f[0]
    lo = int(np.ceil((f_guess - search_hz - f[0]) / df - 1e-9))
    hi = int(np.floor((f_guess + search_hz - f[0]) / df + 1e-9))
    if hi < lo:               # search range narrower than a bin: take the nearest bin
        lo = hi = int(round((f_guess - f[0]) / df))
    lo, hi = max(lo, 0), min(hi, f.size - 1)
    if hi < lo:
        return float('nan'), float('nan')
    k = lo + int(np.argmax(s[lo:hi + 1]))
    if k == 0 or k == f.size - 1:
        return float(f[k]), float(s[k])
    tiny = np.finfo(np.float64).tiny
    lm1, l0, lp1 = np.log(np.maximum(s[k - 1:k + 2], tiny))
    p, lpk = _parabolic(lm1, l0, lp1)
    return float(f[k] + p * df), float(np.exp(lpk))
