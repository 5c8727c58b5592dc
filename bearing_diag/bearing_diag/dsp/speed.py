"""Tacho-less shaft speed estimation from the vibration itself.

Shaft-locked excitations (unbalance, misalignment, coupling) put a harmonic series
``h * f_shaft`` into the acceleration spectrum. The estimate is the fundamental of the
strongest harmonic series in a search range: the amplitude spectrum is whitened by its
running median (so that resonances do not dominate), and for every candidate
fundamental ``f`` the score is ``sum_h log(max(1, S(h f)))`` over ``h = 1..H``, with
``S`` the whitened spectrum maximised over +/- 1 bin. A sub-harmonic ``f/2`` collects
only half of the lines and loses; the fundamental must itself stand out (octave check
against ``2 f``). The winner is refined below one bin on its harmonics.

This is a harmonic-sum pitch estimator (Hermes 1988) applied to the shaft series, the
spectral-comb form of the tacho-less methods reviewed by Leclere et al. (2016).

References
----------
D. J. Hermes, "Measurement of pitch by subharmonic summation", JASA 83 (1988) 257-264.
Q. Leclere, H. Andre, J. Antoni, "A multi-order probabilistic approach for
Instantaneous Angular Speed tracking", MSSP 81 (2016) 375-386.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d, median_filter

from .spectrum import refine_peak


@dataclass
class SpeedEstimate:
    shaft_hz: float        # estimated shaft frequency [Hz]
    score: float           # harmonic-sum score of the winner [-]
    margin: float          # winner score / best score outside +/- 5 % of it [-] (> 1.3: clear)


def whiten_median(amplitude, width_bins: int) -> np.ndarray:
    """Spectrum divided by its running median over ``width_bins`` (>= 3) bins."""
    a = np.asarray(amplitude, dtype=np.float64)
    med = median_filter(a, size=max(3, int(width_bins) | 1), mode='nearest')
    return a / np.maximum(med, np.finfo(float).tiny)


def estimate_shaft_hz(freqs, amplitude, f_min_hz: float, f_max_hz: float,
                      harmonics: int = 6) -> SpeedEstimate:
    """Shaft frequency [Hz] from the harmonic series in an amplitude spectrum.

    Parameters
    ----------
    freqs : array_like, shape (m,)
        Equally spaced frequencies [Hz] from 0.
    amplitude : array_like, shape (m,)
        Amplitude spectrum (any unit), e.g. from
        :func:`~bearing_diag.dsp.spectrum.amplitude_spectrum` (average over channels
        for a multi-channel sensor).
    f_min_hz, f_max_hz : float
        Search range of the shaft frequency [Hz] (the machine's speed range).
    harmonics : int
        Harmonics summed.

    Returns
    -------
    SpeedEstimate
    """
    f = np.asarray(freqs, dtype=np.float64)
    a = np.asarray(amplitude, dtype=np.float64)
    df = f[1] - f[0]
    if not (0 < f_min_hz < f_max_hz) or harmonics * f_max_hz > f[-1]:
        f_max_hz = min(f_max_hz, f[-1] / harmonics)
        if not (0 < f_min_hz < f_max_hz):
            raise ValueError(f'speed search range [{f_min_hz}, {f_max_hz}] Hz is empty or beyond the '
                             f'spectrum (max {f[-1]:g} Hz / {harmonics} harmonics)')
    # the fundamental must lie >= 8 bins from DC: below, the whitening median is biased by
    # the spectrum's rise towards DC and sub-harmonics win
    f_min_hz = max(f_min_hz, 8.0 * df)
    if f_min_hz >= f_max_hz:
        raise ValueError(f'speed search range [{f_min_hz:g}, {f_max_hz:g}] Hz is empty at this resolution '
                         f'({df:g} Hz bins); lengthen the window or raise speed_search_max_hz')
    width = max(9, int(round(0.5 * f_min_hz / df)) * 2 + 1)
    s = maximum_filter1d(np.log(np.maximum(whiten_median(a, width), 1.0)), size=3, mode='nearest')
    cand = np.arange(max(1, int(math.ceil(f_min_hz / df))), int(f_max_hz / df) + 1)
    score = np.zeros(cand.size)
    for h in range(1, harmonics + 1):
        score += s[np.minimum(np.round(cand * h).astype(np.intp), s.size - 1)]
    fund = s[cand]
    score = np.where(fund > math.log(3.0), score, 0.0)   # the fundamental itself must stand out (>= 3 x floor)
    i = int(np.argmax(score))
    best = score[i]
    far = np.abs(cand - cand[i]) > 0.05 * cand[i]
    margin = float(best / max(score[far].max(), 1e-12)) if far.any() else float('inf')
    # refine: fundamental first, then each clear harmonic at h x the running estimate
    est = float(cand[i] * df)
    f1, _ = refine_peak(f, a, est, 1.0 * df)
    if math.isfinite(f1):
        est = f1
    num, den = est, 1.0            # h = 1 term of sum(h f_h), sum(h^2)
    for h in range(2, harmonics + 1):
        fh, _ = refine_peak(f, a, h * est, 1.0 * df)
        if math.isfinite(fh) and s[int(round(fh / df))] > math.log(3.0):     # line >= 3 x floor
            num += h * fh           # least squares through the origin: sum(h f_h) / sum(h^2)
            den += h * h
            est = num / den
    shaft = est
    return SpeedEstimate(shaft, float(best), margin)


class AngleHistory:
    """Shaft-angle knots from an encoder (ShaftState) or a tachometer, for order tracking.

    Keeps ``(t [s], unwrapped angle [rad])`` knots of the last ``keep_s`` seconds and
    answers, for an analysis window ``[t0, t1]``, the knots that cover it. A window may
    extend past the newest knot by ``max_extrapolation_s`` (the speed message of the
    window's end may arrive after the accelerometer block); beyond that the speed is
    stale and the window gets no speed.
    """

    def __init__(self, keep_s: float = 120.0, max_extrapolation_s: float = 0.5):
        self.keep_s = float(keep_s)
        self.max_extrapolation_s = float(max_extrapolation_s)
        self._t: list = []
        self._a: list = []

    def __len__(self) -> int:
        return len(self._t)

    @property
    def latest_t(self) -> float:
        return self._t[-1] if self._t else float('-inf')

    def add(self, t_s: float, angle_rad: float) -> bool:
        """Add one knot; knots must come in time order with non-decreasing angle.

        Returns False (knot ignored) for an out-of-order or backwards knot.
        """
        if not (math.isfinite(t_s) and math.isfinite(angle_rad)):
            return False
        if self._t and (t_s <= self._t[-1] or angle_rad < self._a[-1]):
            if t_s < self._t[-1] - 1.0 or angle_rad < self._a[-1] - 1e-9:
                self.clear()          # time jumped back (bag looped, rig restarted): start over
            else:
                return False
        self._t.append(float(t_s))
        self._a.append(float(angle_rad))
        cut = 0
        while cut < len(self._t) and self._t[cut] < self._t[-1] - self.keep_s:
            cut += 1
        if cut:
            del self._t[:cut]
            del self._a[:cut]
        return True

    def add_pulses(self, t_ref_s: float, offsets_s, first_pulse_index: int, ppr: int) -> None:
        """Tachometer pulses: pulse k at ``t_ref + offsets[k]`` has angle 2 pi (first + k) / ppr."""
        for k, off in enumerate(offsets_s):
            self.add(t_ref_s + float(off), 2.0 * math.pi * (first_pulse_index + k) / max(1, ppr))

    def clear(self) -> None:
        self._t.clear()
        self._a.clear()

    def knots_for(self, t0_s: float, t1_s: float):
        """``(t, angle)`` arrays covering ``[t0_s, t1_s]``, or None when they do not."""
        if (len(self._t) < 2 or self._t[0] > t0_s + self.max_extrapolation_s
                or self._t[-1] < t1_s - self.max_extrapolation_s):
            return None
        t = np.asarray(self._t)
        i0 = max(0, int(np.searchsorted(t, t0_s)) - 2)
        i1 = min(t.size, int(np.searchsorted(t, t1_s)) + 2)
        if i1 - i0 < 2:
            return None
        return t[i0:i1], np.asarray(self._a[i0:i1])
