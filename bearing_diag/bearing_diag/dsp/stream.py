"""The stream bookkeeping around the window analysis: what the node runs per sensor (no ROS).

* :class:`StreamBuffer` collects accelerometer blocks of one sensor, checks the
  first-sample index (a gap, repeat or reordering resets the window, never stitched),
  and hands out analysis windows every ``hop`` samples;
* :class:`FaultTracker` applies persistence per (channel, fault type);
* :class:`StreamDiagnoser` chains them with :func:`~bearing_diag.dsp.window.analyze_window`
  for one stream; :meth:`StreamDiagnoser.flush` analyses the tail of a stream that ended.

Physical units: input in m/s^2, frequencies in Hz, orders in cycles/rev.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .detection import Confirmation, DetectionConfig, FaultEvidence, evidence_weight
from .plan import (
    DEFAULT_KURTOGRAM_EVERY,
    DEFAULT_OVERLAP,
    MIN_WINDOW,
    AnalysisConfig,
    auto_overlap,
    window_samples,
)
from .window import WindowResult, analyze_window

__all__ = ['StreamEvent', 'StreamBuffer', 'FaultTracker', 'Detection', 'StreamDiagnoser']


@dataclass
class StreamEvent:
    kind: str          # 'gap', 'overlap' (repeat/reorder), 'format' (rate or channels changed),
    #                    'nonfinite', 'tail' (flush analysed the end),
    #                    'short' (record shorter than the window)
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
        self._last_end = None       # stream index after the last window
                                    # handed out (None: none yet)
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
                                      f'sample rate or channels changed ({self.fs} Hz '
                                      f'{self.channels} -> {fs} Hz {channels}); analysis '
                                      'restarted'))
            self._buf = None
            self._expected = None
        if self._buf is None:
            self.fs, self.channels = fs, channels
            self._buf = np.empty((len(channels), 2 * self.n + max(self.hop, data.shape[1])),
                                 np.float32)
            self._len = 0
        if self._expected is not None and first_index != self._expected:
            kind = 'gap' if first_index > self._expected else 'overlap'
            what = (f'{first_index - self._expected} samples missing' if kind == 'gap'
                    else f'block repeats or precedes {self._expected - first_index} samples')
            events.append(StreamEvent(kind, self._expected, first_index,
                                      f'first_sample_index {first_index}, expected '
                                      f'{self._expected}: {what}; window reset'))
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
                                            np.empty((self._buf.shape[0], ns + self.n),
                                                     np.float32)], axis=1)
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
            return None                                         # the last window ended
                                                                # at the last sample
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

    def update(self, channel: str,
               evidence: Dict[str, FaultEvidence]) -> Dict[str, Tuple[bool, int]]:
        return {k: self._p.update((channel, k), evidence_weight(ev, self.snr_db)) for k,
                ev in evidence.items()}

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


class StreamDiagnoser:
    """The per-stream pipeline of the diagnostic node: buffer -> windows -> analysis ->
    persistence.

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

    def __init__(self, cfg: AnalysisConfig, fault_orders: Dict[str, float],
                 hop_s: Optional[float] = None, kurtogram_every: int = DEFAULT_KURTOGRAM_EVERY,
                 channels: Optional[Sequence[str]] = None,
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
                             f'(it has {list(channels)}); set the channels parameter to some of '
                             'these')
        return idx

    def push(self, first_index: int, fs: float, channels: Sequence[str], data, stamp_s: float,
             speed_for_window) -> Tuple[List[StreamEvent],
                                        List[Tuple[WindowResult, List[Detection]]]]:
        """Feed one block (see :meth:`StreamBuffer.push`); returns (events, analysed windows).

        ``speed_for_window(t0_s, t1_s, x, fs) -> SpeedInfo`` supplies the shaft speed (and
        angle, if known) for a window ``x`` (C, n); the fault search is skipped when its
        ``shaft_hz`` is 0.
        """
        if not (math.isfinite(fs) and fs > 0):
            raise ValueError(f'sample_rate_hz must be a finite positive number (got {fs!r})')
        pre = []
        if self.buffer is not None and fs != self.fs:
            pre.append(StreamEvent('format', 0, first_index, f'sample rate changed {self.fs:g} '
                                   f'-> {fs:g} Hz; analysis restarted'))
        if self.buffer is None or fs != self.fs:
            n = window_samples(self.cfg.window_s, fs)
            ov = self.overlap if self.overlap >= 0 else auto_overlap(len(self._select(channels)),
                                                                     fs)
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

    def flush(self, speed_for_window) -> Tuple[List[StreamEvent],
                                               List[Tuple[WindowResult, List[Detection]]]]:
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
                                          f'stream ended after {held} samples ({held / b.fs:.3g} '
                                          's), fewer than the shortest analysis window '
                                          f'({MIN_WINDOW} samples); not analysed'))
            return events, out
        x, start, t0, short = tail
        m = x.shape[-1]
        if short:
            events.append(StreamEvent('short', start, start + m,
                                      f'stream ended after {held} samples ({held / b.fs:.3g} s), '
                                      f'shorter than the {b.n}-sample window; its last {m} '
                                      f'samples ({m / b.fs:.3g} s) analysed with a {m}-sample '
                                      f'window ({b.fs / m:.3g} Hz bins instead of '
                                      f'{b.fs / b.n:.3g} Hz)'))
        else:
            events.append(StreamEvent('tail', start, start + m,
                                      f'stream ended: the last {m} samples ({m / b.fs:.3g} s, '
                                      'ending at the last sample) analysed as a final window'))
        self._analyse(x, start, t0, list(b.channels), speed_for_window, events, out)
        return events, out

    def _analyse(self, x, start, t0, names, speed_for_window, events, out) -> None:
        fs = self.fs
        if not np.all(np.isfinite(x)):
            events.append(
                StreamEvent('nonfinite', 0, 0, 'window holds NaN or Inf samples; skipped'))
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
        if self.confirm_early and any(
                dd.consecutive_windows >= 1 and dd.fault_type not in held for dd in dets):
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
    return bool(
        np.any((ratio > 1.5) | (ratio < 1 / 1.5) | (np.abs(k1 - k0) > 1.0 + 0.5 * np.abs(k0))))
