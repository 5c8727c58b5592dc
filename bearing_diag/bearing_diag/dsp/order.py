"""Computed order tracking: resampling to constant shaft-angle increments, order spectra.

A signal sampled in time at a varying shaft speed smears every shaft-locked component
(orders of the shaft, bearing fault orders) over a band of frequencies. Computed order
tracking (COT) interpolates the signal at instants of constant shaft-angle increments,
so that a component at a fixed order becomes a line again on the order axis
[cycles per revolution] (Fyfe & Munck 1997). The shaft angle comes from a tachometer
(pulse times, :func:`angle_from_pulses`) or from an encoder angle sampled at known
times (ShaftState.angle_rad).

References
----------
K. R. Fyfe, E. D. S. Munck, "Analysis of computed order tracking", MSSP 11 (1997)
187-205.
P. Borghesani, R. Ricci, S. Chatterton, P. Pennacchi, "A new procedure for using
envelope analysis for rolling element bearing diagnostics in variable operating
conditions", MSSP 38 (2013) 23-35 (envelope order spectrum).
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np
import scipy.fft as sfft
from scipy.interpolate import PchipInterpolator

from .spectrum import amplitude_spectrum, next_pow2

TWO_PI = 2.0 * math.pi
#: Oversampling (rate / highest frequency) of a signal before :func:`resample_to_angle`'s
#: linear interpolation. Linear interpolation passes a component at f (rate fs) with gain
#: sinc^2(f/fs) and leaves an image at fs - f with gain sinc^2(1 - f/fs), which the
#: resampling to angle folds back into the order band: at f/fs = 1/32 the image is 0.1 %
#: of the line (-30 dB), at the former 1/2.5..1/5 it was 4-15 % (an envelope line at 6 x BPFO
#: of the ER16K imaged onto BPFI: docs/diagnostics.md, "Computed order tracking").
COT_OVERSAMPLE = 32.0


def angle_from_pulses(pulse_times_s, pulses_per_revolution: int = 1,
                      first_pulse_index: int = 0) -> Tuple[np.ndarray, np.ndarray]:
    """Shaft angle at the tachometer pulses.

    Pulse ``k`` (running index) happens when the unwrapped angle crosses
    ``2 pi k / pulses_per_revolution``.

    Parameters
    ----------
    pulse_times_s : array_like, shape (p,)
        Increasing pulse times [s].
    pulses_per_revolution : int
        Pulses per shaft revolution.
    first_pulse_index : int
        Running index of the first pulse.

    Returns
    -------
    t_s, angle_rad : ndarray, shape (p,)
        Knots for :func:`angle_at`.
    """
    t = np.asarray(pulse_times_s, dtype=np.float64)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError('need >= 2 strictly increasing pulse times')
    if pulses_per_revolution < 1:
        raise ValueError(f'pulses_per_revolution must be >= 1, got {pulses_per_revolution}')
    k = first_pulse_index + np.arange(t.size)
    return t, TWO_PI * k / pulses_per_revolution


def angle_at(t_s, knot_t_s, knot_angle_rad) -> np.ndarray:
    """Shaft angle [rad] at times ``t_s`` [s] by monotone cubic (PCHIP) interpolation.

    PCHIP keeps the angle monotone between knots (no backward rotation), and is exact
    to second order for a constant acceleration between tachometer pulses. Dense knots
    (encoder angle every <= 20 ms, as ShaftState gives) are interpolated linearly: the
    error for an acceleration a is a dt^2 / 8, below 1e-3 rad for a <= 2 pi x 3 Hz/s.
    Times outside the knots are extrapolated linearly from the end speeds.
    """
    kt = np.asarray(knot_t_s, dtype=np.float64)
    ka = np.asarray(knot_angle_rad, dtype=np.float64)
    t = np.asarray(t_s, dtype=np.float64)
    if kt.size < 2:
        raise ValueError('need at least two angle knots')
    if kt.size == 2:
        return ka[0] + (t - kt[0]) * (ka[1] - ka[0]) / (kt[1] - kt[0])
    if (kt[-1] - kt[0]) / (kt.size - 1) <= 0.02:
        out = np.interp(t, kt, ka)
    else:
        out = PchipInterpolator(kt, ka, extrapolate=False)(t)
    lo, hi = t < kt[0], t > kt[-1]
    if lo.any():
        w0 = (ka[1] - ka[0]) / (kt[1] - kt[0])
        out[lo] = ka[0] + (t[lo] - kt[0]) * w0
    if hi.any():
        w1 = (ka[-1] - ka[-2]) / (kt[-1] - kt[-2])
        out[hi] = ka[-1] + (t[hi] - kt[-1]) * w1
    return out


def lowpass_decimate(x, fs: float, cutoff_hz: float,
                     oversample: float = 2.5) -> Tuple[np.ndarray, float]:
    """Ideal (DFT) low-pass to ``cutoff_hz`` and resampling to a power-of-two multiple of fs / n.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal, n a power of two for exact decimation.
    fs : float
        Sample rate [Hz].
    cutoff_hz : float
        Cut-off [Hz].
    oversample : float
        The new rate is at least ``oversample * cutoff_hz`` (>= 2); when that is above
        ``fs`` the signal is interpolated band-limited (zero-padded DFT). Before linear
        interpolation (:func:`resample_to_angle`) use :data:`COT_OVERSAMPLE`.

    Returns
    -------
    y : ndarray, shape (..., m)
        Low-passed signal at rate ``fs * m / n``.
    fs_new : float
    """
    x = np.asarray(x)
    n = x.shape[-1]
    X = sfft.rfft(x, axis=-1)
    if not oversample >= 2.0:
        raise ValueError(f'oversample must be >= 2 (Nyquist), got {oversample!r}')
    kc = min(n // 2, int(math.ceil(cutoff_hz * n / fs)))
    m = next_pow2(max(2, int(math.ceil(oversample * kc))))    # > n: band-limited interpolation
    Y = np.zeros(X.shape[:-1] + (m // 2 + 1,), dtype=X.dtype)
    # upsampling: the input's Nyquist bin is not copied (it would be doubled)
    k = min(kc + 1, m // 2 + 1, n // 2 if m > n else n // 2 + 1)
    Y[..., :k] = X[..., :k]
    return sfft.irfft(Y, n=m, axis=-1) * (m / n), fs * m / n


def resample_to_angle(x, fs: float, t0_s: float, knot_t_s, knot_angle_rad,
                      samples_per_rev: int) -> Tuple[np.ndarray, float]:
    """Resample ``x`` at constant shaft-angle increments (computed order tracking).

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal sampled at ``fs``, band-limited well below ``samples_per_rev / 2`` orders
        times the lowest speed (low-pass first: :func:`lowpass_decimate`).
    fs : float
        Sample rate [Hz].
    t0_s : float
        Time of sample 0 [s].
    knot_t_s, knot_angle_rad : array_like
        Shaft angle knots (tachometer or encoder), see :func:`angle_at`.
    samples_per_rev : int
        Output samples per revolution (the order-domain "sample rate").

    Returns
    -------
    xa : ndarray, shape (..., p)
        Signal at angles ``theta0 + k * 2 pi / samples_per_rev``; linear interpolation
        between samples (the input should be oversampled >= 4x for < 1 % error).
    theta0_rad : float
        Angle of the first output sample [rad].
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    t = t0_s + np.arange(n) / fs
    th = angle_at(t, knot_t_s, knot_angle_rad)
    if np.any(np.diff(th) <= 0):
        raise ValueError('shaft angle must increase over the window (shaft stopped or reversed)')
    dth = TWO_PI / samples_per_rev
    k0 = math.ceil(th[0] / dth)
    k1 = math.floor(th[-1] / dth)
    grid = np.arange(k0, k1 + 1) * dth
    pos = np.interp(grid, th, np.arange(n, dtype=np.float64))    # fractional sample index
    i = np.minimum(pos.astype(np.intp), n - 2)
    frac = pos - i
    xa = x[..., i] * (1.0 - frac) + x[..., i + 1] * frac
    return xa, k0 * dth


def order_spectrum(x_angle, samples_per_rev: int, window: str = 'hann',
                   nfft=None) -> Tuple[np.ndarray, np.ndarray]:
    """Amplitude spectrum of an angle-domain signal, on an order axis.

    Parameters
    ----------
    x_angle : array_like, shape (..., p)
        Signal at constant angle increments (:func:`resample_to_angle`), unit U.
    samples_per_rev : int
        Samples per revolution.

    Returns
    -------
    orders : ndarray
        Order axis [cycles per revolution], resolution ``samples_per_rev / nfft``
        (1 / number of revolutions).
    amplitude : ndarray
        Peak amplitude [U]; a component ``A cos(o theta)`` shows ``A`` at order ``o``.
    """
    return amplitude_spectrum(x_angle, float(samples_per_rev), window=window, nfft=nfft)
