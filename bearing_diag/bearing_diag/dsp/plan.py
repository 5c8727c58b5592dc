"""Configuration and window planning of the analysis (no ROS).

* :class:`AnalysisConfig` -- the analysis settings of one stream (window, band, detection);
* :func:`auto_overlap` -- the node's automatic overlap for a stream's channels and rate;
* :func:`window_samples`, :func:`plan_windows` -- window length and overlap, also from a
  known record length (batch use).

Physical units: frequencies in Hz, times in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .detection import DetectionConfig
from .spectrum import next_pow2

__all__ = ['BAND_MODES', 'DEFAULT_OVERLAP', 'DEFAULT_KURTOGRAM_EVERY', 'AUTO_OVERLAP_BUDGET_SPS',
           'auto_overlap', 'AnalysisConfig', 'window_samples', 'MIN_WINDOW', 'WindowPlan',
           'plan_windows']

BAND_MODES = ('auto', 'kurtogram', 'whitened', 'fixed')
#: Node defaults (justified in docs/diagnostics.md): automatic overlap (none for the rig's
#: streams, so that their 5 channels at 179 kS/s run at >= 50x real time), and the
#: kurtogram every 8th window (10 s) or at once on a change of rms/kurtosis.
DEFAULT_OVERLAP = -1.0          # < 0: auto_overlap()
DEFAULT_KURTOGRAM_EVERY = 8
#: Sample rate (channels x fs) whose analysis without overlap is the per-stream budget of
#: auto_overlap: one 48 kS/s channel. Slower streams get overlap up to 0.75 for the same cost.
AUTO_OVERLAP_BUDGET_SPS = 48000.0


def auto_overlap(channels: int, fs: float) -> float:
    """Overlap that keeps a stream's cost at that of one 48 kS/s channel without overlap.

    ``overlap = clip(1 - channels * fs / 48 kS/s, 0, 0.75)``: the rig's streams (3 x 25.6 and
    2 x 51.2 kHz) get 0, every sample analysed once; a single 12 kHz channel (CWRU) gets 0.75,
    i.e. a window every 0.34 s, for more windows per record and a faster confirmation.
    """
    return float(min(0.75, max(0.0, 1.0 - channels * fs / AUTO_OVERLAP_BUDGET_SPS)))


@dataclass(frozen=True)
class AnalysisConfig:
    """Settings of one analysis window (node parameters map 1:1 onto these)."""

    window_s: float = 1.0            # requested window [s]; n = next power of two of window_s * fs
    window: str = 'hann'             # window of the amplitude spectrum
    band_mode: str = 'auto'          # see BAND_MODES and docs/diagnostics.md
    band_low_hz: float = 0.0         # fixed band (band_mode 'fixed')
    band_high_hz: float = 0.0
    min_bandwidth_factor: float = 3.5  # kurtogram bands >= factor x highest fault frequency
    order_max: float = 40.0          # highest order of the order spectrum [orders]
    detection: DetectionConfig = field(default_factory=DetectionConfig)

    def validate(self) -> None:
        if not (self.window_s > 0 and math.isfinite(self.window_s)):
            raise ValueError(f'window_s must be > 0 s (got {self.window_s!r})')
        if self.band_mode not in BAND_MODES:
            raise ValueError(f'band_mode {self.band_mode!r} is not one of {", ".join(BAND_MODES)}')
        if self.band_mode == 'fixed' and not (0 <= self.band_low_hz < self.band_high_hz):
            raise ValueError('band_mode fixed needs 0 <= band_low_hz < band_high_hz '
                             f'(got {self.band_low_hz}, {self.band_high_hz})')
        self.detection.validate()


def window_samples(window_s: float, fs: float) -> int:
    """Analysis window length [samples]: the power of two nearest above ``window_s * fs``."""
    return next_pow2(int(math.ceil(window_s * fs - 1e-9)))


#: Shortest window :func:`plan_windows` and :meth:`StreamDiagnoser.flush` go down to [samples].
MIN_WINDOW = 1024


@dataclass(frozen=True)
class WindowPlan:
    """Window length and overlap chosen for a record of known length (:func:`plan_windows`)."""

    n: int                 # window [samples], a power of two
    hop: int               # samples between window starts
    overlap: float         # 1 - hop / n
    windows: int           # windows the record holds
    window_s: float        # n / fs [s]: pass as AnalysisConfig.window_s
    note: str              # '' or why the plan differs from the requested window/overlap


def plan_windows(n_samples: int, fs: float, window_s: float = 1.0, overlap: float = 0.0,
                 min_windows: int = 3, max_overlap: float = 0.75) -> WindowPlan:
    """Window and overlap for a record of ``n_samples`` at ``fs`` [Hz], for batch analysis.

    The requested window (:func:`window_samples` of ``window_s``) is kept when the
    record holds ``min_windows`` of it at an overlap between ``overlap`` and
    ``max_overlap`` (the smallest such overlap is taken: fewer, more independent windows);
    otherwise the window is halved (coarser resolution, ``fs / n``) until it does, down to
    ``MIN_WINDOW`` samples; a record shorter than that is an error. ``min_windows`` should
    be ``persistence + 1``, so that a fault can be confirmed and then seen once more.

    Examples: MFPT, 146 484 samples at 48 828 Hz, 1 s -> 65 536 samples, overlap 0.5, 3
    windows (2 without overlap); IMS, 20 480 samples at 20 kHz -> 8 192 samples (0.41 s,
    2.4 Hz bins), overlap 0.25, 3 windows (the 1 s window, 32 768 samples, is longer than
    the record).
    """
    n_samples, fs = int(n_samples), float(fs)
    if not (fs > 0 and math.isfinite(fs)) or n_samples < 1:
        raise ValueError(f'a record needs samples and a positive sample rate (got {n_samples} '
                         f'samples at {fs!r} Hz)')
    if not (0.0 <= overlap <= max_overlap < 1.0) or min_windows < 1:
        raise ValueError(f'need 0 <= overlap <= max_overlap < 1 and min_windows >= 1 '
                         f'(got {overlap}, {max_overlap}, {min_windows})')
    if n_samples < MIN_WINDOW:
        raise ValueError(f'record of {n_samples} samples ({n_samples / fs:.3g} s) is shorter '
                         f'than the shortest analysis window ({MIN_WINDOW} samples); it cannot '
                         'be analysed')
    want = window_samples(window_s, fs)
    n = want
    while True:
        if n <= n_samples:
            # windows(hop) = 1 + (N - n) // hop >= min_windows
            # <=>  hop <= (N - n) / (min_windows - 1)
            hop_max = (n_samples - n) // (min_windows - 1) if min_windows > 1 else n
            hop = min(int(round(n * (1.0 - overlap))), hop_max)
            if (hop >= max(1, int(math.ceil(n * (1.0 - max_overlap) - 1e-9)))
                or n // 2 < MIN_WINDOW):
                hop = max(1, hop)
                break
        if n // 2 < MIN_WINDOW:
            n = min(n, 1 << int(math.floor(math.log2(n_samples))))
            hop = max(1, n_samples - n) if n < n_samples else n
            break
        n //= 2
    windows = 1 + (n_samples - n) // hop
    notes = []
    if n < want:
        notes.append(f'window shortened from {want} to {n} samples ({n / fs:.3g} s, {fs / n:.3g} '
                     f'Hz bins): the record ({n_samples / fs:.3g} s) holds too few {want}-sample '
                     'windows')
    if windows < min_windows:
        notes.append(f'only {windows} window(s), fewer than the {min_windows} wanted')
    return WindowPlan(n, hop, 1.0 - hop / n, windows, n / fs, '; '.join(notes))
