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
* :class:`FaultTracker` applies persistence per (channel, fault type).

Physical units: input in m/s^2, frequencies in Hz, orders in cycles/rev.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .detection import DetectionConfig, FaultEvidence, Persistence, RACE_FAULTS, detect_faults
from .envelope import analytic_band, band_bins, prewhiten, segment_dft
from .kurtogram import fast_kurtogram
from .order import angle_at, lowpass_decimate, order_spectrum, resample_to_angle
from .spectrum import amplitude_spectrum, next_pow2, refine_peak

BAND_MODES = ('auto', 'kurtogram', 'whitened', 'fixed')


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


def _squared_envelope(X, n, fs, lo, hi):
    k_lo, k_hi = band_bins(n, fs, lo, hi)
    z, m = analytic_band(X, n, k_lo, k_hi)
    e = z.real ** 2 + z.imag ** 2
    e -= e.mean(axis=-1, keepdims=True)
    return e, fs * m / n


def _ses(e, fs_e):
    return amplitude_spectrum(e, fs_e, window='hann')


def _merge(evs: Sequence[Dict[str, FaultEvidence]]) -> Tuple[Dict[str, FaultEvidence], Dict[str, int]]:
    """Per fault type, the evidence of the band that supports it best."""
    out, which = {}, {}
    for name in evs[0]:
        cands = [e[name] for e in evs]
        i = max(range(len(cands)), key=lambda j: (cands[j].evidence, cands[j].score))
        out[name], which[name] = cands[i], i
    if any(out[r].evidence for r in RACE_FAULTS if r in out) and 'FTF' in out:
        out['FTF'].evidence = False
    return out, which


def analyze_window(x, fs: float, t0_s: float, cfg: AnalysisConfig,
                   fault_orders: Optional[Dict[str, float]] = None,
                   shaft_hz: float = 0.0,
                   angle_knots: Optional[Tuple[np.ndarray, np.ndarray]] = None,
                   band: Optional[Tuple[float, float, float]] = None) -> WindowResult:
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
        Fault type -> kinematic order (:meth:`bearing_diag.bearing.Bearing.fault_orders`).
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

    Returns
    -------
    WindowResult
    """
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    n = x.shape[-1]
    x = x - x.mean(axis=-1, keepdims=True)
    freqs, amp = amplitude_spectrum(x, fs, window=cfg.window)
    X = segment_dft(x)
    t1_s = t0_s + n / fs
    if angle_knots is not None:
        kt, ka = angle_knots
        th0, th1 = angle_at(np.array([t0_s, t1_s]), kt, ka)
        shaft_hz = float((th1 - th0) / (2 * math.pi) / (n / fs))
    f_fault = {k: v * shaft_hz for k, v in (fault_orders or {}).items()} if shaft_hz > 0 else {}
    fmax = max(f_fault.values()) if f_fault else 0.0
    usable = fs / 2.56
    # demodulation bands
    bands: List[Tuple[float, float, float, bool]] = []     # (lo, hi, sk, whitened)
    if cfg.band_mode == 'fixed':
        bands.append((cfg.band_low_hz, min(cfg.band_high_hz, fs / 2), float('nan'), False))
    if cfg.band_mode in ('auto', 'kurtogram'):
        if band is None:
            kg = fast_kurtogram(x, fs, min_bandwidth_hz=cfg.min_bandwidth_factor * fmax,
                                max_high_hz=usable, X=X)
            band = (kg.best.low_hz, kg.best.high_hz, kg.best.kurtosis)
        bands.append((band[0], band[1], band[2], False))
    if cfg.band_mode in ('auto', 'whitened'):
        bands.append((2.0 * fs / n, usable, float('nan'), True))
    env = []
    Xw = None
    for lo, hi, _, white in bands:
        if white and Xw is None:
            Xw = prewhiten(X)
        e, fs_e = _squared_envelope(Xw if white else X, n, fs, lo, hi)
        env.append((e, fs_e))
    e0, fs_e0 = env[0]
    ses_f, ses = _ses(e0, fs_e0)
    res = WindowResult(t0_s, n, fs, shaft_hz, freqs, amp, (bands[0][0], bands[0][1]),
                       bands[0][2], ses_f, ses)
    # order domain
    if angle_knots is not None and shaft_hz > 0:
        kt, ka = angle_knots
        smin = _min_speed_hz(kt, ka, t0_s, t1_s)
        xl, fs_l = lowpass_decimate(x, fs, cfg.order_max * max(shaft_hz, smin) * 1.2)
        spr = next_pow2(int(math.ceil(2.5 * cfg.order_max)))
        xa, _ = resample_to_angle(xl, fs_l, t0_s, kt, ka, spr)
        res.orders, res.order_amplitude = order_spectrum(xa, spr)
        res.domain = 'order'
    # fault search
    if f_fault:
        om = max(fault_orders.values()) * (cfg.detection.harmonics + 1)
        per_band_specs = []
        for (lo, hi, _, white), (e, fs_e) in zip(bands, env):
            if res.domain == 'order':
                kt, ka = angle_knots
                el, fs_el = lowpass_decimate(e, fs_e, om * shaft_hz * 1.5)
                spr_e = next_pow2(int(math.ceil(2.5 * om)))
                ea, _ = resample_to_angle(el, fs_el, t0_s, kt, ka, spr_e)
                ea -= ea.mean(axis=-1, keepdims=True)
                ax, spec = order_spectrum(ea, spr_e)
                if res.env_orders is None:
                    res.env_orders, res.env_order_amplitude = ax, spec
                per_band_specs.append((ax, spec, dict(fault_orders), 1.0))
            else:
                ax, spec = (ses_f, ses) if e is e0 else _ses(e, fs_e)
                per_band_specs.append((ax, spec, f_fault, shaft_hz))
        for c in range(x.shape[0]):
            evs = [detect_faults(ax, spec[c], targets, cfg.detection, sh) for ax, spec, targets, sh in per_band_specs]
            merged, which = _merge(evs)
            res.evidence.append(merged)
            res.evidence_band.append({k: (bands[i][0], bands[i][1]) for k, i in which.items()})
            if res.domain == 'order':          # report in Hz at the window's mean speed
                for ev in merged.values():
                    ev.expected_hz *= shaft_hz
                    for ln in ev.lines:
                        ln.expected_hz *= shaft_hz
                        ln.measured_hz *= shaft_hz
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


def _track(axis, spec, order, tol=0.03):
    d = axis[1] - axis[0]
    return np.array([refine_peak(axis, s, order, max(tol * order, 1.5 * d))[1] for s in spec])


def _min_speed_hz(kt, ka, t0, t1):
    t = np.linspace(t0, t1, 9)
    th = angle_at(t, kt, ka)
    return float(np.min(np.diff(th)) / (t[1] - t[0]) / (2 * math.pi))


@dataclass
class StreamEvent:
    kind: str          # 'gap', 'overlap' (repeat/reorder), 'format' (rate or channels changed)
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
        self._t_ref = (0, 0.0)      # (stream index, time [s]) of the latest block

    def reset(self) -> None:
        self._len = 0
        self._expected = None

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
                windows.append((self._buf[:, i0:i0 + self.n].astype(np.float64), self._next_window, t0))
            self._next_window += self.hop
        return events, windows


class FaultTracker:
    """Persistence of fault evidence per (channel, fault type)."""

    def __init__(self, persistence: int):
        self._p = Persistence(persistence)

    def update(self, channel: str, evidence: Dict[str, FaultEvidence]) -> Dict[str, Tuple[bool, int]]:
        return {k: self._p.update((channel, k), ev.evidence) for k, ev in evidence.items()}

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


class StreamDiagnoser:
    """The per-stream pipeline of the diagnostic node: buffer -> windows -> analysis -> persistence.

    Parameters
    ----------
    cfg : AnalysisConfig
    fault_orders : dict
        Fault type -> order (:meth:`bearing_diag.bearing.Bearing.fault_orders`).
    hop_s : float
        Time between analyses [s] (> 0).
    kurtogram_every : int
        The kurtogram band is recomputed every this many windows (>= 1) and reused in
        between; it changes only with the machine's state, and it is the costliest step.
    channels : sequence of str, optional
        Channels to analyse (names); None = all.
    """

    def __init__(self, cfg: AnalysisConfig, fault_orders: Dict[str, float], hop_s: float,
                 kurtogram_every: int = 4, channels: Optional[Sequence[str]] = None):
        cfg.validate()
        if not (hop_s > 0 and math.isfinite(hop_s)):
            raise ValueError(f'hop_s must be > 0 s (got {hop_s!r})')
        if kurtogram_every < 1:
            raise ValueError(f'kurtogram_every must be >= 1 (got {kurtogram_every})')
        self.cfg, self.fault_orders, self.hop_s = cfg, dict(fault_orders), float(hop_s)
        self.kurtogram_every = int(kurtogram_every)
        self.want_channels = tuple(channels) if channels else None
        self.buffer: Optional[StreamBuffer] = None
        self.tracker = FaultTracker(cfg.detection.persistence)
        self._band = None
        self._count = 0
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

        ``speed_for_window(t0_s, t1_s) -> SpeedInfo`` supplies the shaft speed (and angle,
        if known) for a window; the fault search is skipped when its ``shaft_hz`` is 0.
        """
        if not (math.isfinite(fs) and fs > 0):
            raise ValueError(f'sample_rate_hz must be a finite positive number (got {fs!r})')
        if self.buffer is None or fs != self.fs:
            n = window_samples(self.cfg.window_s, fs)
            hop = max(1, int(round(self.hop_s * fs)))
            self.buffer = StreamBuffer(n, hop)
            self.fs = fs
            self.reset()
        sel = self._select(channels)
        names = [channels[i] for i in sel]
        data = np.asarray(data)
        if len(sel) != data.shape[0]:
            data = data[sel]
        events, windows = self.buffer.push(first_index, fs, names, data, stamp_s)
        if events:
            self.tracker.reset()
            self._band = None
            self._count = 0
        out = []
        for x, _, t0 in windows:
            if not np.all(np.isfinite(x)):
                events.append(StreamEvent('nonfinite', 0, 0, 'window holds NaN or Inf samples; skipped'))
                self.tracker.reset()
                continue
            n = x.shape[-1]
            sp = speed_for_window(t0, t0 + n / fs)
            band = self._band if (self._count % self.kurtogram_every) else None
            res = analyze_window(x, fs, t0, self.cfg, self.fault_orders if sp.shaft_hz > 0 else None,
                                 sp.shaft_hz, sp.angle_knots, band)
            self._band = (res.band[0], res.band[1], res.band_kurtosis)
            self._count += 1
            dets = []
            for c, ev in enumerate(res.evidence):
                state = self.tracker.update(names[c], ev)
                for k, (d, cnt) in state.items():
                    dets.append(Detection(names[c], k, d, cnt, ev[k], res.evidence_band[c][k]))
            out.append((res, dets))
        return events, out


def constant_speed(shaft_hz: float):
    """A ``speed_for_window`` callback for a constant, known shaft frequency [Hz]."""
    def _f(t0, t1):
        return SpeedInfo(float(shaft_hz), None, 'parameter')
    return _f


def diagnose_recording(x, fs: float, fault_orders: Dict[str, float], shaft_hz: float,
                       cfg: AnalysisConfig = AnalysisConfig(), hop_s: float = 0.25,
                       block: int = 4096, channels: Sequence[str] = ('ch0',),
                       kurtogram_every: int = 4) -> List[Tuple[WindowResult, List[Detection]]]:
    """Run the node's pipeline over a whole recording at constant speed (offline use, tests).

    Parameters
    ----------
    x : array_like, shape (C, N) or (N,)
        Recording [m/s^2].
    fs : float
        Sample rate [Hz].
    fault_orders : dict
        Fault type -> order.
    shaft_hz : float
        Shaft frequency [Hz].

    Returns
    -------
    list of (WindowResult, [Detection, ...]) in time order.
    """
    x = np.atleast_2d(np.asarray(x))
    if len(channels) != x.shape[0]:
        channels = tuple(f'ch{i}' for i in range(x.shape[0]))
    d = StreamDiagnoser(cfg, fault_orders, hop_s, kurtogram_every)
    out = []
    speed = constant_speed(shaft_hz)
    for i0 in range(0, x.shape[1], block):
        _, o = d.push(i0, fs, channels, x[:, i0:i0 + block], i0 / fs, speed)
        out.extend(o)
    return out
