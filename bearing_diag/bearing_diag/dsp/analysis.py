"""One analysis window of one multi-channel stream, and the stream bookkeeping around it.

This is the pipeline the diagnostic node runs at every hop, written without ROS so that
it can be tested and benchmarked directly:

* :class:`StreamBuffer` collects accelerometer blocks of one sensor, checks the
  first-sample index (a gap, repeat or reordering resets the window, never stitched),
  and hands out analysis windows every ``hop`` samples;
* :func:`analyze_window` computes, for all channels at once, the amplitude spectrum,
  the squared envelope spectrum (band from the fast kurtogram, from cepstral
  pre-whitening over the usable band, or fixed), the envelope order spectrum and the
  order spectrum when the shaft angle is known, order tracks, and the fault evidence;
* :class:`FaultTracker` applies persistence per (channel, fault type);
* :class:`StreamDiagnoser` chains them for one stream: what the node runs per sensor;
* :func:`diagnose_recording` runs that over a whole recording (offline, tests);
* :func:`plan_windows` chooses window and overlap from a known record length (batch use),
  :meth:`StreamDiagnoser.flush` analyses the tail of a stream that ended;
* :func:`tacholess_speed` is the ``speed_for_window`` callback of the tacho-less
  tracker (:class:`~bearing_diag.dsp.speed.TachoLessSpeed`).

Physical units: input in m/s^2, frequencies in Hz, orders in cycles/rev.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import scipy.fft as sfft

from .detection import RACE_FAULTS, Confirmation, DetectionConfig, FaultEvidence, detect_faults, evidence_weight
from .envelope import decimated_window, prewhiten, segment_dft, windowed_ses, windowed_squared_envelope
from .kurtogram import fast_kurtogram
from .order import COT_OVERSAMPLE, angle_at, lowpass_decimate, resample_to_angle
from .spectrum import amplitude_from_dft, next_pow2, refine_peak
from .speed import TachoLessResult, TachoLessSpeed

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
        raise ValueError(f'a record needs samples and a positive sample rate (got {n_samples} samples at {fs!r} Hz)')
    if not (0.0 <= overlap <= max_overlap < 1.0) or min_windows < 1:
        raise ValueError(f'need 0 <= overlap <= max_overlap < 1 and min_windows >= 1 '
                         f'(got {overlap}, {max_overlap}, {min_windows})')
    if n_samples < MIN_WINDOW:
        raise ValueError(f'record of {n_samples} samples ({n_samples / fs:.3g} s) is shorter than the shortest '
                         f'analysis window ({MIN_WINDOW} samples); it cannot be analysed')
    want = window_samples(window_s, fs)
    n = want
    while True:
        if n <= n_samples:
            # windows(hop) = 1 + (N - n) // hop >= min_windows  <=>  hop <= (N - n) / (min_windows - 1)
            hop_max = (n_samples - n) // (min_windows - 1) if min_windows > 1 else n
            hop = min(int(round(n * (1.0 - overlap))), hop_max)
            if hop >= max(1, int(math.ceil(n * (1.0 - max_overlap) - 1e-9))) or n // 2 < MIN_WINDOW:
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
        notes.append(f'window shortened from {want} to {n} samples ({n / fs:.3g} s, {fs / n:.3g} Hz bins): '
                     f'the record ({n_samples / fs:.3g} s) holds too few {want}-sample windows')
    if windows < min_windows:
        notes.append(f'only {windows} window(s), fewer than the {min_windows} wanted')
    return WindowPlan(n, hop, 1.0 - hop / n, windows, n / fs, '; '.join(notes))


@dataclass
class WindowResult:
    """Everything computed for one window (arrays have a leading channel axis)."""

    t0_s: float
    n: int
    fs: float
    shaft_hz: float                       # mean shaft frequency in the window (0 = unknown)
    freqs_hz: np.ndarray
    amplitude: np.ndarray                 # (C, n/2+1) [m/s^2 peak]
    band: Tuple[float, float]             # demodulation band of `ses` [Hz]
    band_kurtosis: float
    ses_freqs_hz: np.ndarray
    ses: np.ndarray                       # (C, m) [(m/s^2)^2]
    orders: Optional[np.ndarray] = None   # order axis [orders]
    order_amplitude: Optional[np.ndarray] = None    # (C, p) [m/s^2 peak]
    env_orders: Optional[np.ndarray] = None
    env_order_amplitude: Optional[np.ndarray] = None  # (C, q) [(m/s^2)^2]
    order_tracks: Dict[str, Tuple[float, np.ndarray]] = field(default_factory=dict)
    evidence: List[Dict[str, FaultEvidence]] = field(default_factory=list)   # per channel
    evidence_band: List[Dict[str, Tuple[float, float]]] = field(default_factory=list)
    domain: str = 'frequency'             # 'frequency' or 'order' (where faults were searched)
    speed: Optional['SpeedInfo'] = None   # what speed_for_window said for this window


def _merge(evs: Sequence[Dict[str, FaultEvidence]]) -> Tuple[Dict[str, FaultEvidence], Dict[str, int]]:
    """Per fault type, the evidence of the band that supports it best."""
    out, which = {}, {}
    for name in evs[0]:
        cands = [e[name] for e in evs]
        ball = [j for j, c in enumerate(cands) if c.explained_by]
        if ball:
            # a band where the ball pattern explains this race fault's lines outranks a band
            # that sees the race-fault lines without the pattern (detection step 9)
            i = ball[0]
        else:
            i = max(range(len(cands)), key=lambda j: (cands[j].evidence, cands[j].score))
        out[name], which[name] = cands[i], i
    if 'FTF' in out and (any(out[r].evidence for r in RACE_FAULTS if r in out)
                         or ('BSF' in out and out['BSF'].pattern)):
        out['FTF'].evidence = False
    return out, which


def analyze_window(x, fs: float, t0_s: float, cfg: AnalysisConfig,
                   fault_orders: Optional[Dict[str, float]] = None,
                   shaft_hz: float = 0.0,
                   angle_knots: Optional[Tuple[np.ndarray, np.ndarray]] = None,
                   band: Optional[Tuple[float, float, float]] = None,
                   speed_uncertainty: Optional[float] = None) -> WindowResult:
    """Analyse one window of a multi-channel stream.

    Parameters
    ----------
    x : array_like, shape (C, n)
        Window [m/s^2]; n should be a power of two (:func:`window_samples`).
    fs : float
        Sample rate [Hz].
    t0_s : float
        Time of the first sample [s].
    cfg : AnalysisConfig
    fault_orders : dict, optional
        Fault type -> kinematic order (:meth:`bearing_common.catalog.Bearing.fault_orders`).
        No fault search without it.
    shaft_hz : float
        Mean shaft frequency over the window [Hz] (0 = unknown). Used when
        ``angle_knots`` is None (constant speed assumed).
    angle_knots : (t_s, angle_rad), optional
        Shaft angle knots covering the window (tachometer or encoder). When given, the
        faults are searched in the envelope order spectrum (valid under varying speed)
        and the order spectrum is computed.
    band : (low_hz, high_hz, kurtosis), optional
        Band to reuse (the kurtogram is not recomputed every hop). None: computed here
        according to ``cfg.band_mode``.
    speed_uncertainty : float, optional
        Relative uncertainty of an estimated ``shaft_hz`` [-]; None for a measured or given
        speed (see :func:`~bearing_diag.dsp.detection.declarable_range`).

    Returns
    -------
    WindowResult
    """
    x = np.atleast_2d(np.asarray(x))
    n = x.shape[-1]
    # One FFT of the windowed segment (single precision) serves every spectrum below.
    X = segment_dft(x, cfg.window, dtype=np.float32)
    freqs = np.fft.rfftfreq(n, 1.0 / fs)
    amp = amplitude_from_dft(X, n, cfg.window)
    t1_s = t0_s + n / fs
    if angle_knots is not None:
        kt, ka = angle_knots
        th0, th1 = angle_at(np.array([t0_s, t1_s]), kt, ka)
        shaft_hz = float((th1 - th0) / (2 * math.pi) / (n / fs))
    f_fault = {k: v * shaft_hz for k, v in (fault_orders or {}).items()} if shaft_hz > 0 else {}
    fmax = max(f_fault.values()) if f_fault else 0.0
    usable = fs / 2.56
    # demodulation bands: (lo, hi, sk, whitened)
    bands: List[Tuple[float, float, float, bool]] = []
    if cfg.band_mode == 'fixed':
        bands.append((cfg.band_low_hz, min(cfg.band_high_hz, fs / 2), float('nan'), False))
    if cfg.band_mode in ('auto', 'kurtogram'):
        if band is None:
            kg = fast_kurtogram(x, fs, min_bandwidth_hz=cfg.min_bandwidth_factor * fmax,
                                max_high_hz=usable, X=X, window=cfg.window)
            band = (kg.best.low_hz, kg.best.high_hz, kg.best.kurtosis)
        bands.append((band[0], band[1], band[2], False))
    if cfg.band_mode in ('auto', 'whitened'):
        bands.append((2.0 * fs / n, usable, float('nan'), True))
    env = [windowed_squared_envelope(prewhiten(X) if white else X, n, fs, lo, hi, cfg.window)
           for lo, hi, _, white in bands]
    ses_f, ses = windowed_ses(*env[0])
    res = WindowResult(t0_s, n, fs, shaft_hz, freqs, amp, (bands[0][0], bands[0][1]),
                       bands[0][2], ses_f, ses)
    # order domain: low-pass the windowed segment from X, resample it and its window
    if angle_knots is not None and shaft_hz > 0:
        kt, ka = angle_knots
        smax = _max_speed_hz(kt, ka, t0_s, t1_s)
        spr = next_pow2(int(math.ceil(2.5 * cfg.order_max)))
        res.orders, res.order_amplitude = _order_spectrum_from_dft(
            X, n, fs, t0_s, kt, ka, cfg.order_max * smax * 1.2, spr, cfg.window)
        res.domain = 'order'
    # fault search
    if f_fault:
        om = max(fault_orders.values()) * (cfg.detection.harmonics + 1)
        per_band_specs = []
        for i, (e_w, w2, fs_e) in enumerate(env):
            if res.domain == 'order':
                kt, ka = angle_knots
                spr_e = next_pow2(int(math.ceil(2.5 * om)))
                ax, spec = _envelope_order_spectrum(e_w, w2, fs_e, t0_s, kt, ka, spr_e)
                if res.env_orders is None:
                    res.env_orders, res.env_order_amplitude = ax, spec
                # order axis: lines in orders, and in Hz at the window's mean speed
                per_band_specs.append((ax, spec, dict(fault_orders), 1.0, shaft_hz))
            else:
                ax, spec = (ses_f, ses) if i == 0 else windowed_ses(e_w, w2, fs_e)
                per_band_specs.append((ax, spec, f_fault, shaft_hz, 1.0))
        for c in range(x.shape[0]):
            evs = [detect_faults(ax, spec[c], targets, cfg.detection, sh, u, speed_uncertainty)
                   for ax, spec, targets, sh, u in per_band_specs]
            merged, which = _merge(evs)
            res.evidence.append(merged)
            res.evidence_band.append({k: (bands[i][0], bands[i][1]) for k, i in which.items()})
    # order tracks: shaft orders from the order spectrum, fault orders from the envelope
    if res.orders is not None:
        for h in (1, 2, 3):
            res.order_tracks[f'{h}x'] = (float(h), _track(res.orders, res.order_amplitude, h))
    if res.env_orders is not None and fault_orders:
        for name, o in fault_orders.items():
            for h in (1, 2):
                key = name if h == 1 else f'{h}x{name}'
                res.order_tracks[key] = (h * o, _track(res.env_orders, res.env_order_amplitude, h * o))
    return res


def _order_spectrum_from_dft(X, n, fs, t0_s, kt, ka, cutoff_hz, spr, window):
    """Order amplitude spectrum of the windowed segment: low-pass from its DFT, then COT.

    The window travels with the signal (resampled alongside it), and the order spectrum
    is normalised by the resampled window's sum, so a constant-order component of peak
    amplitude A shows A (the window in angle is the time window warped by the speed).
    """
    kc = min(n // 2, int(math.ceil(cutoff_hz * n / fs)))
    # COT_OVERSAMPLE x the cut-off: no interpolation image, flat pass band (order.py)
    m = min(n, next_pow2(int(math.ceil(COT_OVERSAMPLE * kc))))
    Y = np.zeros(X.shape[:-1] + (m // 2 + 1,), dtype=X.dtype)
    k = min(kc + 1, m // 2 + 1)
    Y[..., :k] = X[..., :k]
    y = sfft.irfft(Y, n=m, axis=-1) * (m / n)
    w = decimated_window(window, m)
    ya, _ = resample_to_angle(np.concatenate([y, w[None]], axis=0), fs * m / n, t0_s, kt, ka, spr)
    wa = ya[-1]
    S = np.abs(sfft.rfft(ya[:-1], axis=-1)) * (2.0 / wa.sum())
    S[..., 0] *= 0.5
    return np.fft.rfftfreq(ya.shape[-1], 1.0 / spr), S


def _envelope_order_spectrum(e_w, w2, fs_e, t0_s, kt, ka, spr):
    """Envelope order spectrum: the ``w^2``-weighted squared envelope resampled to angle."""
    stack = np.concatenate([e_w, w2[None].astype(e_w.dtype)], axis=0)
    # low-pass to the angular Nyquist at the lowest speed before resampling, and keep the
    # envelope COT_OVERSAMPLE x oversampled, so that the linear interpolation of
    # resample_to_angle leaves no image in the order band (docs/diagnostics.md: at 80
    # samples/rev onto 64, 6 x BPFO of the ER16K imaged onto BPFI at 13 % of its level)
    smin = _min_speed_hz(kt, ka, t0_s, t0_s + e_w.shape[-1] / fs_e)
    cutoff = min(0.4 * spr * max(smin, 1e-6), fs_e / 2)
    stack, fs_e = lowpass_decimate(stack, fs_e, cutoff, COT_OVERSAMPLE)
    ea, _ = resample_to_angle(stack, fs_e, t0_s, kt, ka, spr)
    return windowed_ses(ea[:-1], ea[-1], float(spr))


def _track(axis, spec, order, tol=0.03):
    d = axis[1] - axis[0]
    return np.array([refine_peak(axis, s, order, max(tol * order, 1.5 * d))[1] for s in spec])


def _min_speed_hz(kt, ka, t0, t1):
    t = np.linspace(t0, t1, 9)
    th = angle_at(t, kt, ka)
    return float(np.min(np.diff(th)) / (t[1] - t[0]) / (2 * math.pi))


def _max_speed_hz(kt, ka, t0, t1):
    t = np.linspace(t0, t1, 9)
    th = angle_at(t, kt, ka)
    return float(np.max(np.diff(th)) / (t[1] - t[0]) / (2 * math.pi))


@dataclass
class StreamEvent:
    kind: str          # 'gap', 'overlap' (repeat/reorder), 'format' (rate or channels changed),
    #                    'nonfinite', 'tail' (flush analysed the end), 'short' (record shorter than the window)
    expected_index: int
    got_index: int
    message: str


class StreamBuffer:
    """Consecutive samples of one multi-channel stream, cut into overlapping windows.

    Parameters
    ----------
    n : int
        Window length [samples].
    hop : int
        Samples between the starts of consecutive windows (1 <= hop).
    """

    def __init__(self, n: int, hop: int):
        if n < 8 or hop < 1:
            raise ValueError(f'window ({n}) must be >= 8 samples and hop ({hop}) >= 1')
        self.n, self.hop = int(n), int(hop)
        self.fs = None
        self.channels: Tuple[str, ...] = ()
        self._buf = None
        self._len = 0               # valid samples in _buf
        self._start_index = 0       # stream index of _buf[:, 0]
        self._expected = None       # next first_sample_index
        self._next_window = None    # stream index of the next window's start
        self._last_end = None       # stream index after the last window handed out (None: none yet)
        self._t_ref = (0, 0.0)      # (stream index, time [s]) of the latest block

    def reset(self) -> None:
        self._len = 0
        self._expected = None
        self._last_end = None

    def schedule(self, start_index: int) -> None:
        """Start the next window at ``start_index`` if that is earlier than planned (and its
        samples are still held); the hop continues from there."""
        if self._next_window is not None and self._start_index <= start_index < self._next_window:
            self._next_window = int(start_index)

    def push(self, first_index: int, fs: float, channels: Sequence[str], data,
             stamp_s: float) -> Tuple[List[StreamEvent], List[Tuple[np.ndarray, int, float]]]:
        """Add one block; returns (events, windows) with windows as (x (C, n), start_index, t0_s).

        Parameters
        ----------
        first_index : int
            Stream index of the block's first sample.
        fs : float
            Sample rate [Hz].
        channels : sequence of str
            Channel names (the order of the rows of ``data``).
        data : array_like, shape (C, ns)
            Samples [m/s^2].
        stamp_s : float
            Time of the block's first sample [s].
        """
        data = np.asarray(data)
        events = []
        channels = tuple(channels)
        if self.fs is not None and (fs != self.fs or channels != self.channels):
            events.append(StreamEvent('format', self._expected or 0, first_index,
                                      f'sample rate or channels changed ({self.fs} Hz {self.channels} -> '
                                      f'{fs} Hz {channels}); analysis restarted'))
            self._buf = None
            self._expected = None
        if self._buf is None:
            self.fs, self.channels = fs, channels
            self._buf = np.empty((len(channels), 2 * self.n + max(self.hop, data.shape[1])), np.float32)
            self._len = 0
        if self._expected is not None and first_index != self._expected:
            kind = 'gap' if first_index > self._expected else 'overlap'
            what = (f'{first_index - self._expected} samples missing' if kind == 'gap'
                    else f'block repeats or precedes {self._expected - first_index} samples')
            events.append(StreamEvent(kind, self._expected, first_index,
                                      f'first_sample_index {first_index}, expected {self._expected}: '
                                      f'{what}; window reset'))
            self._len = 0
        if self._len == 0:
            self._start_index = first_index
            self._next_window = first_index
            self._last_end = None
        ns = data.shape[1]
        if self._len + ns > self._buf.shape[1]:
            keep = min(self._len, self.n)
            self._buf[:, :keep] = self._buf[:, self._len - keep:self._len]
            self._start_index += self._len - keep
            self._len = keep
            if self._len + ns > self._buf.shape[1]:
                self._buf = np.concatenate([self._buf[:, :self._len],
                                            np.empty((self._buf.shape[0], ns + self.n), np.float32)], axis=1)
        self._buf[:, self._len:self._len + ns] = data
        self._len += ns
        self._expected = first_index + ns
        self._t_ref = (first_index, stamp_s)
        windows = []
        end = self._start_index + self._len
        while self._next_window + self.n <= end:
            i0 = self._next_window - self._start_index
            if i0 >= 0:
                t0 = self._t_ref[1] + (self._next_window - self._t_ref[0]) / fs
                windows.append((self._buf[:, i0:i0 + self.n].copy(), self._next_window, t0))
                self._last_end = self._next_window + self.n
            self._next_window += self.hop
        return events, windows


    def tail(self) -> Optional[Tuple[np.ndarray, int, float, bool]]:
        """The window ending at the last sample held, if its samples were not all analysed.

        Returns ``(x (C, m), start_index, t0_s, short)`` or None. ``m`` is the window length
        when at least that many samples are held (``short`` False), else the largest power
        of two held (>= ``MIN_WINDOW``; ``short`` True). None when the last window already
        ended at the last sample or too few samples are held.
        """
        if self._buf is None or self._len == 0 or self._next_window is None:
            return None
        end = self._start_index + self._len
        if self._last_end is not None and self._last_end >= end:
            return None                                         # the last window ended at the last sample
        if self._len >= self.n:
            m, short = self.n, False
        else:
            if self._len < MIN_WINDOW:
                return None
            m, short = 1 << int(math.floor(math.log2(self._len))), True
        start = end - m
        i0 = start - self._start_index
        t0 = self._t_ref[1] + (start - self._t_ref[0]) / self.fs
        self._last_end = end                                    # a second flush returns None
        return self._buf[:, i0:i0 + m].copy(), start, t0, short


class FaultTracker:
    """Confirmation of fault evidence per (channel, fault type), by accumulated evidence
    (:class:`~bearing_diag.dsp.detection.Confirmation`)."""

    def __init__(self, persistence: int, snr_db: float = DetectionConfig().snr_db):
        self._p = Confirmation(persistence)
        self.snr_db = float(snr_db)

    def update(self, channel: str, evidence: Dict[str, FaultEvidence]) -> Dict[str, Tuple[bool, int]]:
        return {k: self._p.update((channel, k), evidence_weight(ev, self.snr_db)) for k, ev in evidence.items()}

    def reset(self) -> None:
        self._p.reset()


@dataclass
class Detection:
    """The state of one fault type on one channel after one window."""

    channel: str
    fault_type: str
    detected: bool
    consecutive_windows: int
    evidence: FaultEvidence
    band: Tuple[float, float]


@dataclass
class SpeedInfo:
    """Shaft speed for one window: what the node knows about the reference shaft."""

    shaft_hz: float                                           # mean over the window [Hz]; 0 unknown
    angle_knots: Optional[Tuple[np.ndarray, np.ndarray]] = None   # (t_s, angle_rad) covering it
    source: str = 'parameter'                                 # 'shaft_state', 'tachometer', 'parameter', 'estimate'
    estimate: Optional[TachoLessResult] = None                # tacho-less state (source 'estimate')
    uncertainty: Optional[float] = None                       # relative uncertainty of shaft_hz [-];
    #                                                           None: a measured or given speed


class StreamDiagnoser:
    """The per-stream pipeline of the diagnostic node: buffer -> windows -> analysis -> persistence.

    Parameters
    ----------
    cfg : AnalysisConfig
    fault_orders : dict
        Fault type -> order (:meth:`bearing_common.catalog.Bearing.fault_orders`).
    hop_s : float
        Time between analyses [s] (> 0), or None to derive it from ``overlap``.
    overlap : float
        Overlap of consecutive windows, a fraction of the actual (power-of-two) window,
        used when ``hop_s`` is None (0 = every sample analysed once; negative =
        :func:`auto_overlap`).
    kurtogram_every : int
        The kurtogram band is recomputed every this many windows (>= 1) and reused in
        between; it changes only with the machine's state, and it is the costliest step.
        It is also recomputed at once when the window's rms changes by more than 50 % or
        its excess kurtosis by more than 1 + 50 % of its value at the last kurtogram (a new
        fault makes the signal impulsive), so a state change does not wait for the schedule.
    channels : sequence of str, optional
        Channels to analyse (names); None = all.
    confirm_early : bool
        When a window shows evidence of a fault type that no channel of the stream reports
        yet, the next window
        starts half a window later instead of one hop later (when that is sooner), so that
        a new fault is confirmed sooner; the hop resumes from there. Costs nothing in a
        steady state (healthy, or fault already detected).
    """

    def __init__(self, cfg: AnalysisConfig, fault_orders: Dict[str, float], hop_s: Optional[float] = None,
                 kurtogram_every: int = DEFAULT_KURTOGRAM_EVERY, channels: Optional[Sequence[str]] = None,
                 overlap: float = DEFAULT_OVERLAP, confirm_early: bool = True):
        cfg.validate()
        if hop_s is not None and not (hop_s > 0 and math.isfinite(hop_s)):
            raise ValueError(f'hop_s must be > 0 s (got {hop_s!r})')
        if not (overlap < 1.0):
            raise ValueError(f'overlap must be < 1 (got {overlap!r}); negative = automatic')
        self.overlap = float(overlap)
        self.effective_overlap = None
        self.confirm_early = bool(confirm_early)
        if kurtogram_every < 1:
            raise ValueError(f'kurtogram_every must be >= 1 (got {kurtogram_every})')
        self.cfg, self.fault_orders = cfg, dict(fault_orders)
        self.hop_s = None if hop_s is None else float(hop_s)
        self.kurtogram_every = int(kurtogram_every)
        self.want_channels = tuple(channels) if channels else None
        self.buffer: Optional[StreamBuffer] = None
        self.tracker = FaultTracker(cfg.detection.persistence, cfg.detection.snr_db)
        self._band = None
        self._count = 0
        self._stats = None          # (rms, kurtosis) per channel at the last kurtogram
        self.fs = None

    def reset(self) -> None:
        """Forget the buffered samples, the band and the persistence (after a gap)."""
        if self.buffer is not None:
            self.buffer.reset()
        self.tracker.reset()
        self._band = None
        self._count = 0

    def _select(self, channels: Sequence[str]) -> List[int]:
        if self.want_channels is None:
            return list(range(len(channels)))
        idx = [i for i, c in enumerate(channels) if c in self.want_channels]
        if not idx:
            raise ValueError(f'none of the channels {list(self.want_channels)} is in the stream '
                             f'(it has {list(channels)}); set the channels parameter to some of these')
        return idx

    def push(self, first_index: int, fs: float, channels: Sequence[str], data, stamp_s: float,
             speed_for_window) -> Tuple[List[StreamEvent], List[Tuple[WindowResult, List[Detection]]]]:
        """Feed one block (see :meth:`StreamBuffer.push`); returns (events, analysed windows).

        ``speed_for_window(t0_s, t1_s, x, fs) -> SpeedInfo`` supplies the shaft speed (and
        angle, if known) for a window ``x`` (C, n); the fault search is skipped when its
        ``shaft_hz`` is 0.
        """
        if not (math.isfinite(fs) and fs > 0):
            raise ValueError(f'sample_rate_hz must be a finite positive number (got {fs!r})')
        pre = []
        if self.buffer is not None and fs != self.fs:
            pre.append(StreamEvent('format', 0, first_index, f'sample rate changed {self.fs:g} -> {fs:g} Hz; '
                                   'analysis restarted'))
        if self.buffer is None or fs != self.fs:
            n = window_samples(self.cfg.window_s, fs)
            ov = self.overlap if self.overlap >= 0 else auto_overlap(len(self._select(channels)), fs)
            hop = max(1, int(round(self.hop_s * fs)) if self.hop_s is not None
                      else int(round(n * (1.0 - ov))))
            self.effective_overlap = 1.0 - hop / n
            self.buffer = StreamBuffer(n, hop)
            self.fs = fs
            self.reset()
        sel = self._select(channels)
        names = [channels[i] for i in sel]
        data = np.asarray(data)
        if len(sel) != data.shape[0]:
            data = data[sel]
        events, windows = self.buffer.push(first_index, fs, names, data, stamp_s)
        events = pre + events
        if events:
            self.tracker.reset()
            self._band = None
            self._count = 0
        out = []
        for x, start, t0 in windows:
            self._analyse(x, start, t0, names, speed_for_window, events, out)
        return events, out

    def flush(self, speed_for_window) -> Tuple[List[StreamEvent], List[Tuple[WindowResult, List[Detection]]]]:
        """Analyse the tail of a stream that ended (end of a recording, last block of a bag).

        The window ending at the last sample is analysed when the scheduled windows left
        samples after the last one (a record is rarely a whole number of hops), with a
        ``'tail'`` event. A stream shorter than one window, which :meth:`push` never
        analyses, is analysed once with the largest power-of-two window it holds
        (>= ``MIN_WINDOW`` samples, coarser resolution), with a ``'short'`` event saying so;
        a stream too short even for that gets a ``'short'`` event and no analysis.
        Returns (events, analysed windows) like :meth:`push`; a second flush without new
        samples analyses nothing.
        """
        events: List[StreamEvent] = []
        out: list = []
        b = self.buffer
        if b is None or b.fs is None:
            return events, out
        held = b._len
        tail = b.tail()
        if tail is None:
            if held > 0 and b._last_end is None:
                events.append(StreamEvent('short', b._start_index, b._start_index + held,
                                          f'stream ended after {held} samples ({held / b.fs:.3g} s), fewer than '
                                          f'the shortest analysis window ({MIN_WINDOW} samples); not analysed'))
            return events, out
        x, start, t0, short = tail
        m = x.shape[-1]
        if short:
            events.append(StreamEvent('short', start, start + m,
                                      f'stream ended after {held} samples ({held / b.fs:.3g} s), shorter than the '
                                      f'{b.n}-sample window; its last {m} samples ({m / b.fs:.3g} s) analysed with '
                                      f'a {m}-sample window ({b.fs / m:.3g} Hz bins instead of {b.fs / b.n:.3g} Hz)'))
        else:
            events.append(StreamEvent('tail', start, start + m,
                                      f'stream ended: the last {m} samples ({m / b.fs:.3g} s, ending at the last '
                                      f'sample) analysed as a final window'))
        self._analyse(x, start, t0, list(b.channels), speed_for_window, events, out)
        return events, out

    def _analyse(self, x, start, t0, names, speed_for_window, events, out) -> None:
        fs = self.fs
        if not np.all(np.isfinite(x)):
            events.append(StreamEvent('nonfinite', 0, 0, 'window holds NaN or Inf samples; skipped'))
            self.tracker.reset()
            return
        n = x.shape[-1]
        sp = speed_for_window(t0, t0 + n / fs, x, fs)
        stats = _rms_kurtosis(x)
        changed = self._stats is None or _changed(self._stats, stats)
        band = None if (changed or self._count % self.kurtogram_every == 0) else self._band
        if band is None:
            self._stats = stats
        res = analyze_window(x, fs, t0, self.cfg, self.fault_orders if sp.shaft_hz > 0 else None,
                             sp.shaft_hz, sp.angle_knots, band, sp.uncertainty)
        res.speed = sp
        self._band = (res.band[0], res.band[1], res.band_kurtosis)
        self._count += 1
        dets = []
        for c, ev in enumerate(res.evidence):
            state = self.tracker.update(names[c], ev)
            for k, (d, cnt) in state.items():
                dets.append(Detection(names[c], k, d, cnt, ev[k], res.evidence_band[c][k]))
        out.append((res, dets))
        held = {dd.fault_type for dd in dets if dd.detected}
        if self.confirm_early and any(dd.consecutive_windows >= 1 and dd.fault_type not in held for dd in dets):
            # new evidence: confirm it with a window half a window later instead of a full hop
            self.buffer.schedule(start + n // 2)


def _rms_kurtosis(x) -> Tuple[np.ndarray, np.ndarray]:
    """Per-channel rms and excess kurtosis of a window (cheap state-change detector)."""
    xc = x - x.mean(axis=-1, keepdims=True)
    x2 = xc * xc
    m2 = x2.mean(axis=-1, dtype=np.float64)
    m4 = (x2 * x2).mean(axis=-1, dtype=np.float64)
    return np.sqrt(m2), np.where(m2 > 0, m4 / np.maximum(m2 * m2, 1e-300) - 3.0, 0.0)


def _changed(old, new) -> bool:
    r0, k0 = old
    r1, k1 = new
    if r0.shape != r1.shape:
        return True
    ratio = np.where(r0 > 0, r1 / np.maximum(r0, 1e-300), np.inf)
    return bool(np.any((ratio > 1.5) | (ratio < 1 / 1.5) | (np.abs(k1 - k0) > 1.0 + 0.5 * np.abs(k0))))


def constant_speed(shaft_hz: float):
    """A ``speed_for_window`` callback for a constant, known shaft frequency [Hz]."""
    def _f(t0, t1, x=None, fs=None):
        return SpeedInfo(float(shaft_hz), None, 'parameter')
    return _f


def tacholess_speed(tracker: TachoLessSpeed):
    """A ``speed_for_window`` callback estimating the speed from each window's vibration.

    Each window updates ``tracker``; the window gets the estimate only while it is
    ``'locked'``, else ``shaft_hz`` 0 (fault search paused: a wrong speed would put the
    fault frequencies on other lines). ``SpeedInfo.estimate`` carries the tracker's result
    (state, candidates with scores, windows used) for the status message.
    """
    def _f(t0, t1, x, fs):
        r = tracker.update(x, fs)
        return SpeedInfo(r.shaft_hz if r.locked else 0.0, None, 'estimate', r, r.uncertainty)
    return _f


def diagnose_recording(x, fs: float, fault_orders: Dict[str, float], shaft_hz: Optional[float],
                       cfg: AnalysisConfig = AnalysisConfig(), hop_s: Optional[float] = 0.25,
                       block: int = 4096, channels: Sequence[str] = ('ch0',),
                       kurtogram_every: int = 4, flush: bool = False,
                       speed_range_hz: Tuple[float, float] = (1.0, 40.0),
                       overlap: float = DEFAULT_OVERLAP) -> List[Tuple[WindowResult, List[Detection]]]:
    """Run the node's pipeline over a whole recording at constant speed (offline use, tests).

    Parameters
    ----------
    x : array_like, shape (C, N) or (N,)
        Recording [m/s^2].
    fs : float
        Sample rate [Hz].
    fault_orders : dict
        Fault type -> order.
    shaft_hz : float or None
        Shaft frequency [Hz]; None: estimated from the vibration, window by window
        (:class:`~bearing_diag.dsp.speed.TachoLessSpeed` over ``speed_range_hz``, as the
        node does without a speed input).
    hop_s : float or None
        Hop [s]; None: from ``overlap`` (see :class:`StreamDiagnoser`).
    flush : bool
        Analyse the tail of the recording too (:meth:`StreamDiagnoser.flush`).

    Returns
    -------
    list of (WindowResult, [Detection, ...]) in time order.
    """
    x = np.atleast_2d(np.asarray(x))
    if len(channels) != x.shape[0]:
        channels = tuple(f'ch{i}' for i in range(x.shape[0]))
    d = StreamDiagnoser(cfg, fault_orders, hop_s, kurtogram_every, overlap=overlap)
    out = []
    speed = (constant_speed(shaft_hz) if shaft_hz is not None
             else tacholess_speed(TachoLessSpeed(speed_range_hz[0], speed_range_hz[1], fault_orders)))
    for i0 in range(0, x.shape[1], block):
        _, o = d.push(i0, fs, channels, x[:, i0:i0 + block], i0 / fs, speed)
        out.extend(o)
    if flush:
        out.extend(d.flush(speed)[1])
    return out
