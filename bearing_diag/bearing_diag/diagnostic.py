"""The diagnostic node: rolling spectra, envelope analysis, order tracking, fault detection.

A thin ROS 2 shell around :mod:`bearing_diag.dsp` (all the signal processing lives there).
Subscribes to accelerometer blocks (any sensors, channels and rates) and, when they
exist, to ``shaft_state`` and ``tachometer``; publishes ``spectrum``,
``envelope_spectrum``, ``order_spectrum``, ``order_track``, ``fault_detection`` and
REP-107 ``/diagnostics``. See docs/diagnostics.md for the parameters and the method.

Run: ``rig-run bearing_diag diagnostic --ros-args -p bearing:=ER16K``
(``ros2 run bearing_diag diagnostic ...`` on a ROS 2 install).
"""

from __future__ import annotations

import array
import math
import sys
from collections import deque
from typing import Dict, Optional

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from bearing_common.catalog import CatalogError, load_bearing
from bearing_common.node import ParameterError, run_node, seconds_to_stamp, stamp_to_seconds
from bearing_diag.dsp.analysis import (
    BAND_MODES,
    DEFAULT_KURTOGRAM_EVERY,
    DEFAULT_OVERLAP,
    AnalysisConfig,
    SpeedInfo,
    StreamDiagnoser,
    WindowResult,
)
from bearing_diag.dsp.detection import DetectionConfig
from bearing_diag.dsp.spectrum import amplitude_spectrum
from bearing_diag.dsp.speed import AngleHistory, estimate_shaft_hz
from bearing_msgs.msg import AccelerometerBlock, FaultDetection, OrderTrack, ShaftState, Spectrum, Tachometer

TWO_PI = 2.0 * math.pi


def _f32(a) -> array.array:
    """float32[] field from a numpy array without the element-wise copy of rclpy."""
    return array.array('f', np.asarray(a).astype(np.float32, copy=False).tobytes())


def _byte(level: bytes) -> bytes:
    return level if isinstance(level, bytes) else bytes([level])


# name: (default, description, range (lo, hi) or None, extra)
PARAMS = {
    'bearing': ('ER16K', 'catalog name of the monitored bearing (bearing_diag/catalog/bearings.yaml)', None),
    'shaft_speed_rpm': (0.0, 'constant shaft speed [rpm] used when no shaft_state/tachometer arrives; '
                        '0 = not given (then the speed is estimated from the vibration)', (0.0, 100000.0)),
    'accel_topics': (['accel/triaxial', 'accel/uniaxial'], 'AccelerometerBlock topics to analyse', None),
    'sensors': ([''], 'sensor_id values to analyse; empty = all', None),
    'channels': ([''], 'channel names to analyse (e.g. drive_end); empty = all', None),
    'window_s': (1.0, 'analysis window [s]; rounded up to a power-of-two number of samples', (0.05, 120.0)),
    'overlap': (DEFAULT_OVERLAP, 'overlap of consecutive windows (0..0.95) as a fraction of the actual '
                '(power-of-two) window, hop = window * (1 - overlap); -1 = automatic: '
                'clip(1 - channels x fs / 48 kS/s, 0, 0.75) per stream', (-1.0, 0.95)),
    'hop_s': (0.0, 'time between analyses [s]; 0 = from the window and overlap', (0.0, 600.0)),
    'window': ('hann', 'window of the amplitude spectrum (scipy.signal.get_window name)', None),
    'band_mode': ('auto', 'envelope band: auto (kurtogram + pre-whitened, best evidence), kurtogram, '
                  'whitened, fixed', None),
    'band_low_hz': (0.0, 'fixed demodulation band, low edge [Hz] (band_mode fixed)', (0.0, 1e6)),
    'band_high_hz': (0.0, 'fixed demodulation band, high edge [Hz] (band_mode fixed)', (0.0, 1e6)),
    'kurtogram_every': (DEFAULT_KURTOGRAM_EVERY, 'recompute the kurtogram band every N windows (and at once '
                        'when rms or kurtosis change)', (1, 1000)),
    'snr_db': (8.0, 'fault line over local median floor of the SES [dB]', (0.0, 60.0)),
    'harmonics': (3, 'harmonics of each fault frequency searched', (1, 10)),
    'min_harmonics': (2, 'harmonics found (fundamental included) for evidence', (1, 10)),
    'slip_tolerance': (0.03, 'relative search below the kinematic frequency (slip) [-]', (0.001, 0.19)),
    'persistence': (2, 'consecutive windows with evidence before a fault is reported', (1, 100)),
    'order_max': (40.0, 'highest order of the order spectrum [orders]', (1.0, 500.0)),
    'speed_search_min_hz': (1.0, 'tacho-less speed estimate: lowest shaft frequency [Hz]', (0.1, 1000.0)),
    'speed_search_max_hz': (40.0, 'tacho-less speed estimate: highest shaft frequency [Hz] (keep mains '
                            'and 2-pole motor lines at 50/60 Hz out when the shaft is slower)', (0.2, 2000.0)),
    'stale_timeout_s': (2.0, 'data or speed older than this is STALE on /diagnostics [s]', (0.1, 600.0)),
    'diagnostics_period_s': (1.0, 'period of /diagnostics [s]', (0.05, 60.0)),
    'queue_depth': (200, 'subscription depth of each accel topic [blocks]; deep enough that a long analysis '
                    'window never makes the node drop blocks of a faster-than-real-time stream', (1, 100000)),
    'publish_spectra': (True, 'publish spectrum/envelope_spectrum/order_spectrum (off: detections only)', None),
}


def _descriptor(name, default, desc, rng) -> ParameterDescriptor:
    d = ParameterDescriptor(name=name, description=desc, read_only=False)
    if rng is not None and isinstance(default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]), to_value=float(rng[1]), step=0.0)]
    elif rng is not None and isinstance(default, int) and not isinstance(default, bool):
        d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=1)]
    if isinstance(default, list):
        d.type = ParameterType.PARAMETER_STRING_ARRAY
    return d


class DiagnosticNode(Node):
    """Bearing diagnostics on accelerometer streams (one StreamDiagnoser per sensor)."""

    def __init__(self, **kwargs):
        super().__init__('diagnostic', **kwargs)
        for name, (default, desc, rng) in PARAMS.items():
            self.declare_parameter(name, default, _descriptor(name, default, desc, rng))
        self.p = {name: self.get_parameter(name).value for name in PARAMS}
        self._configure()                                  # raises ParameterError
        self.add_on_set_parameters_callback(self._on_set_parameters)

        qos = lambda depth: QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,  # noqa: E731
                                       history=HistoryPolicy.KEEP_LAST)
        self.pub_spec = self.create_publisher(Spectrum, 'spectrum', qos(10))
        self.pub_env = self.create_publisher(Spectrum, 'envelope_spectrum', qos(10))
        self.pub_ord = self.create_publisher(Spectrum, 'order_spectrum', qos(10))
        self.pub_env_ord = self.create_publisher(Spectrum, 'envelope_order_spectrum', qos(10))
        self.pub_track = self.create_publisher(OrderTrack, 'order_track', qos(10))
        self.pub_fault = self.create_publisher(FaultDetection, 'fault_detection', qos(50))
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', qos(10))
        for topic in self.p['accel_topics']:
            self.create_subscription(AccelerometerBlock, topic, self._on_block, qos(self.p['queue_depth']))
        # speed messages come ~20x as often as blocks (200 Hz vs 10 Hz on the rig): keep as much time
        speed_depth = 20 * self.p['queue_depth']
        self.create_subscription(ShaftState, 'shaft_state', self._on_shaft_state, qos(speed_depth))
        self.create_subscription(Tachometer, 'tachometer', self._on_tachometer, qos(speed_depth))
        # /diagnostics and staleness run on the steady (wall) clock: with use_sim_time a stopped
        # /clock must not freeze the STALE report (stamps still follow the node clock).
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.p['diagnostics_period_s'], self._publish_diagnostics, clock=self._steady)

        self.streams: Dict[str, StreamDiagnoser] = {}
        self.last_rx: Dict[str, float] = {}          # node-clock time of the last block [s]
        self.stream_note: Dict[str, list] = {}       # sensor -> [(level, message, until steady time)]
        self.last_state: Dict[str, dict] = {}        # sensor -> summary of the last window
        self.encoder = AngleHistory()
        self.tacho = AngleHistory()
        self.speed_rx = {'shaft_state': None, 'tachometer': None}   # node time of last message
        self.speed_estimate: Dict[str, tuple] = {}   # sensor -> (shaft_hz, margin, windows used)
        self.speed_history: Dict[str, list] = {}     # sensor -> last (shaft_hz, margin) per window
        self.pending: Dict[str, deque] = {}          # sensor -> blocks waiting for the speed
        self.start_time = self._now()
        p = self.p
        hop = (f'hop {self.hop_s:g} s' if self.hop_s else
               f'overlap {p["overlap"]:g}' if p['overlap'] >= 0 else 'overlap auto')
        speed = f'{p["shaft_speed_rpm"]:.1f} rpm parameter' if p['shaft_speed_rpm'] > 0 else 'topics or estimate'
        self.get_logger().info(
            f'diagnosing bearing {self.bearing.name} on {", ".join(p["accel_topics"])}; '
            f'window {p["window_s"]:g} s, {hop}, band {p["band_mode"]}, speed: {speed}')

    # ---------------------------------------------------------------- parameters
    def _configure(self) -> None:
        p = self.p
        try:
            self.bearing = load_bearing(p['bearing'])
        except CatalogError as exc:
            raise ParameterError(f"parameter 'bearing': {exc}") from None
        from scipy.signal import get_window
        try:
            get_window(p['window'], 8)
        except (ValueError, TypeError):
            raise ParameterError(f"parameter 'window': {p['window']!r} is not a scipy.signal window; "
                                 "use e.g. hann, hamming, flattop, boxcar") from None
        if p['band_mode'] not in BAND_MODES:
            raise ParameterError(f"parameter 'band_mode': {p['band_mode']!r}; use one of {', '.join(BAND_MODES)}")
        if p['band_mode'] == 'fixed' and not (p['band_low_hz'] < p['band_high_hz']):
            raise ParameterError("parameters 'band_low_hz'/'band_high_hz': band_mode fixed needs "
                                 f"band_low_hz < band_high_hz (got {p['band_low_hz']}, {p['band_high_hz']})")
        if p['min_harmonics'] > p['harmonics']:
            raise ParameterError(f"parameter 'min_harmonics' ({p['min_harmonics']}) must not exceed "
                                 f"'harmonics' ({p['harmonics']})")
        if p['speed_search_min_hz'] >= p['speed_search_max_hz']:
            raise ParameterError("parameters 'speed_search_min_hz' < 'speed_search_max_hz' required")
        if not p['accel_topics'] or not all(p['accel_topics']):
            raise ParameterError("parameter 'accel_topics': give at least one topic name")
        self.hop_s = p['hop_s'] if p['hop_s'] > 0 else None       # None: from overlap, per stream
        det = DetectionConfig(harmonics=p['harmonics'], min_harmonics=p['min_harmonics'],
                              snr_db=p['snr_db'], slip_tolerance=p['slip_tolerance'],
                              persistence=p['persistence'])
        self.cfg = AnalysisConfig(window_s=p['window_s'], window=p['window'], band_mode=p['band_mode'],
                                  band_low_hz=p['band_low_hz'], band_high_hz=p['band_high_hz'],
                                  order_max=p['order_max'], detection=det)
        try:
            self.cfg.validate()
        except ValueError as exc:
            raise ParameterError(f'parameter {exc}') from None
        self.sensor_filter = {s for s in p['sensors'] if s}
        self.channel_filter = [c for c in p['channels'] if c] or None
        self.fault_orders = self.bearing.fault_orders()

    def _on_set_parameters(self, params) -> SetParametersResult:
        return SetParametersResult(successful=False,
                                   reason='parameters are read at start-up; restart the node '
                                          '(or load them with --ros-args --params-file)')

    # ---------------------------------------------------------------- clock
    def _now(self) -> float:
        """Steady time [s] for ages and staleness (independent of /clock)."""
        return self._steady.now().nanoseconds * 1e-9

    # ---------------------------------------------------------------- speed
    def _on_shaft_state(self, msg: ShaftState) -> None:
        if self.encoder.add(stamp_to_seconds(msg.header.stamp), msg.angle_rad):
            self.speed_rx['shaft_state'] = self._now()
            self._flush_all()

    def _on_tachometer(self, msg: Tachometer) -> None:
        self.tacho.add_pulses(stamp_to_seconds(msg.header.stamp), msg.pulse_offsets_s, msg.first_pulse_index,
                              msg.pulses_per_revolution)
        self.speed_rx['tachometer'] = self._now()
        self._flush_all()

    # Blocks wait for the speed: shaft_state and the accelerometer blocks travel on separate
    # topics, and a fast /clock (or a busy machine) can deliver the data ahead of the speed.
    # A block is analysed once the live speed source covers its end; after stale_timeout_s
    # of waiting (steady clock), or beyond MAX_PENDING blocks, it is analysed anyway (and
    # its windows get no speed: STALE).
    MAX_PENDING = 200

    def _speed_covers(self, t_end: float) -> bool:
        src = self._speed_source_seen()
        if src is None or self._now() - self.speed_rx[src] > self.p['stale_timeout_s']:
            return True                                       # no live speed topic: do not wait
        hist = self.encoder if src == 'shaft_state' else self.tacho
        return hist.latest_t >= t_end - hist.max_extrapolation_s

    def _flush(self, sensor: str) -> None:
        q = self.pending.get(sensor)
        now = self._now()
        while q:
            msg, t_end, t_rx = q[0]
            if not (self._speed_covers(t_end) or now - t_rx > self.p['stale_timeout_s']
                    or len(q) > self.MAX_PENDING):
                return
            q.popleft()
            self._process_block(sensor, msg)

    def _flush_all(self) -> None:
        for sensor in list(self.pending):
            self._flush(sensor)

    def _speed_source_seen(self) -> Optional[str]:
        for name in ('shaft_state', 'tachometer'):
            if self.speed_rx[name] is not None:
                return name
        return None

    def _speed_for(self, sensor: str):
        def speed(t0, t1, x, fs) -> SpeedInfo:
            for name, hist in (('shaft_state', self.encoder), ('tachometer', self.tacho)):
                knots = hist.knots_for(t0, t1)
                if knots is not None:
                    return SpeedInfo(1.0, knots, name)      # mean speed computed from the angle
            if self._speed_source_seen() is not None:
                return SpeedInfo(0.0, None, 'stale')       # topic existed but does not cover the window
            if self.p['shaft_speed_rpm'] > 0:
                return SpeedInfo(self.p['shaft_speed_rpm'] / 60.0, None, 'parameter')
            f, a = amplitude_spectrum(x.mean(axis=0) if x.shape[0] > 1 else x[0], fs, dtype=np.float32)
            e = estimate_shaft_hz(f, a, self.p['speed_search_min_hz'], self.p['speed_search_max_hz'])
            hist = self.speed_history.setdefault(sensor, [])
            hist.append((e.shaft_hz, e.margin))
            del hist[:-5]
            # median of the last 5 window estimates: one window locking on another series
            # (a fault line, mains) does not move the speed used
            hz = float(np.median([h for h, _ in hist]))
            margin = float(np.median([m for _, m in hist]))
            recent = [h for h, _ in hist[-3:]]
            stable = len(recent) >= 3 and max(recent) <= 1.01 * min(recent)
            self.speed_estimate[sensor] = (hz, margin, len(hist), stable)
            # an unstable estimate (windows disagree by > 1 %) pauses the fault search: a wrong
            # speed would put the fault frequencies on other lines
            return SpeedInfo(hz if stable else 0.0, None, 'estimate')
        return speed

    # ---------------------------------------------------------------- data
    def _note(self, sensor: str, level: bytes, message: str, hold_s: float = 5.0) -> None:
        """Keep ``message`` on the sensor's /diagnostics status for ``hold_s`` (last 3 kept)."""
        notes = [n for n in self.stream_note.get(sensor, []) if n[1] != message]
        notes.append((level, message, self._now() + hold_s))
        self.stream_note[sensor] = notes[-3:]

    def _on_block(self, msg: AccelerometerBlock) -> None:
        sensor = msg.sensor_id or 'unnamed'
        if self.sensor_filter and sensor not in self.sensor_filter:
            return
        now = self._now()
        self.last_rx[sensor] = now
        fs = float(msg.sample_rate_hz)
        t_end = stamp_to_seconds(msg.header.stamp) + (int(msg.num_samples) / fs if fs > 0 else 0.0)
        self.pending.setdefault(sensor, deque()).append((msg, t_end, now))
        self._flush(sensor)

    def _process_block(self, sensor: str, msg: AccelerometerBlock) -> None:
        nch, ns = len(msg.channel_names), int(msg.num_samples)
        data = np.frombuffer(msg.data, np.float32)
        if nch == 0 or ns == 0 or data.size != nch * ns:
            self._note(sensor, DiagnosticStatus.WARN,
                       f'malformed block: {data.size} samples for {nch} channels x {ns}; block skipped')
            return
        d = self.streams.get(sensor)
        if d is None:
            try:
                d = StreamDiagnoser(self.cfg, self.fault_orders, self.hop_s, self.p['kurtogram_every'],
                                    self.channel_filter, self.p['overlap'])
            except ValueError as exc:
                self.get_logger().error(str(exc))
                return
            self.streams[sensor] = d
        try:
            events, out = d.push(int(msg.first_sample_index), float(msg.sample_rate_hz),
                                 list(msg.channel_names), data.reshape(nch, ns), stamp_to_seconds(msg.header.stamp),
                                 self._speed_for(sensor))
        except ValueError as exc:
            self._note(sensor, DiagnosticStatus.ERROR, f'{exc}')
            self.get_logger().error(f'{sensor}: {exc}', throttle_duration_sec=5.0)
            return
        for ev in events:
            self.get_logger().warn(f'{sensor}: {ev.message}')
            self._note(sensor, DiagnosticStatus.WARN, f'{ev.kind}: {ev.message}')
        for res, dets in out:
            self._publish_window(sensor, d, res, dets)

    def _publish_window(self, sensor: str, d: StreamDiagnoser, res: WindowResult, dets) -> None:
        names = list(d.buffer.channels)
        stamp = seconds_to_stamp(res.t0_s)
        shaft_rad_s = TWO_PI * res.shaft_hz
        if self.p['publish_spectra']:
            for c, ch in enumerate(names):
                self.pub_spec.publish(self._spectrum(stamp, sensor, ch, Spectrum.KIND_AMPLITUDE,
                                                     Spectrum.AXIS_FREQUENCY, res.freqs_hz, res.amplitude[c],
                                                     res, shaft_rad_s))
                env = self._spectrum(stamp, sensor, ch, Spectrum.KIND_ENVELOPE, Spectrum.AXIS_FREQUENCY,
                                     res.ses_freqs_hz, res.ses[c], res, shaft_rad_s)
                env.band_low_hz, env.band_high_hz = float(res.band[0]), float(res.band[1])
                self.pub_env.publish(env)
                if res.orders is not None:
                    o = self._spectrum(stamp, sensor, ch, Spectrum.KIND_ORDER, Spectrum.AXIS_ORDER,
                                       res.orders, res.order_amplitude[c], res, shaft_rad_s)
                    self.pub_ord.publish(o)
                if res.env_orders is not None:
                    eo = self._spectrum(stamp, sensor, ch, Spectrum.KIND_ENVELOPE, Spectrum.AXIS_ORDER,
                                        res.env_orders, res.env_order_amplitude[c], res, shaft_rad_s)
                    eo.band_low_hz, eo.band_high_hz = float(res.band[0]), float(res.band[1])
                    self.pub_env_ord.publish(eo)
        if res.order_tracks:
            for c, ch in enumerate(names):
                m = OrderTrack(header=self._header(stamp), sensor_id=sensor, channel_name=ch,
                               shaft_speed_rad_s=shaft_rad_s)
                m.order_names = list(res.order_tracks)
                m.orders = [float(v[0]) for v in res.order_tracks.values()]
                m.amplitudes = _f32([v[1][c] for v in res.order_tracks.values()])
                self.pub_track.publish(m)
        detected = []
        for det in dets:
            ev = det.evidence
            m = FaultDetection(header=self._header(stamp), fault_type=det.fault_type, bearing=self.bearing.name,
                               sensor_id=sensor, channel_name=det.channel, detected=bool(det.detected),
                               consecutive_windows=int(det.consecutive_windows), shaft_speed_rad_s=shaft_rad_s,
                               expected_hz=float(ev.expected_hz))
            mhz = ev.measured_hz if ev.harmonics_found else 0.0
            m.measured_hz = float(mhz)
            m.error_pct = float(100.0 * (mhz - ev.expected_hz) / ev.expected_hz) if mhz and ev.expected_hz else 0.0
            m.harmonics_searched = len(ev.lines)
            m.harmonics_found = ev.harmonics_found
            fund = ev.lines[0] if ev.lines else None
            m.amplitude = float(fund.amplitude) if fund else 0.0
            m.snr_db = float(fund.snr_db) if fund and math.isfinite(fund.snr_db) else 0.0
            m.confidence = float(ev.confidence)
            m.band_low_hz, m.band_high_hz = float(det.band[0]), float(det.band[1])
            self.pub_fault.publish(m)
            if det.detected:
                detected.append(f'{det.fault_type}@{det.channel} ({m.measured_hz:.2f} Hz, {m.snr_db:.1f} dB)')
        self.last_state[sensor] = {
            'stamp': res.t0_s, 'detected': detected,
            'evidence': sorted({det.fault_type for det in dets if det.evidence.evidence}),
            'band': res.band, 'shaft_hz': res.shaft_hz, 'fs': res.fs, 'n': res.n, 'domain': res.domain,
            'speed_source': self._last_source(sensor, res),
        }

    def _last_source(self, sensor, res) -> str:
        if res.domain == 'order':
            return 'shaft_state' if self.encoder.knots_for(res.t0_s, res.t0_s + res.n / res.fs) is not None \
                else 'tachometer'
        if res.shaft_hz == 0:
            if self._speed_source_seen():
                return 'stale'
            return 'estimate_unstable' if sensor in self.speed_estimate else 'none'
        return 'parameter' if self.p['shaft_speed_rpm'] > 0 and self._speed_source_seen() is None else \
            ('estimate' if sensor in self.speed_estimate else 'parameter')

    def _header(self, stamp):
        from std_msgs.msg import Header
        return Header(stamp=stamp, frame_id='')

    def _spectrum(self, stamp, sensor, ch, kind, axis, ax, values, res: WindowResult, shaft_rad_s):
        m = Spectrum(header=self._header(stamp), kind=kind, axis=axis, sensor_id=sensor, channel_name=ch)
        m.axis_start = float(ax[0])
        m.axis_resolution = float(ax[1] - ax[0])
        m.values = _f32(values)
        m.window = self.p['window'] if kind == Spectrum.KIND_AMPLITUDE else 'hann'
        m.window_duration_s = float(res.n / res.fs)
        m.averages = 1
        d = self.streams.get(sensor)
        m.overlap = float(max(0.0, d.effective_overlap if d is not None and d.effective_overlap is not None
                              else 0.0))
        m.shaft_speed_rad_s = float(shaft_rad_s)
        return m

    # ---------------------------------------------------------------- /diagnostics
    def _publish_diagnostics(self) -> None:
        self._flush_all()                                     # blocks that waited too long
        now = self._now()
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        stale = self.p['stale_timeout_s']
        if not self.last_rx:
            st = DiagnosticStatus(level=DiagnosticStatus.STALE, name='bearing_diag: data',
                                  message='no accelerometer data received yet', hardware_id=self.bearing.name)
            st.values = [KeyValue(key='topics', value=', '.join(self.p['accel_topics']))]
            arr.status.append(st)
        for sensor, t_rx in sorted(self.last_rx.items()):
            st = DiagnosticStatus(name=f'bearing_diag: {sensor}', hardware_id=sensor)
            s = self.last_state.get(sensor)
            notes = [n for n in self.stream_note.get(sensor, []) if now <= n[2]]
            if now - t_rx > stale:
                st.level, st.message = DiagnosticStatus.STALE, f'no data for {now - t_rx:.1f} s'
            elif s is None:
                st.level, st.message = DiagnosticStatus.OK, 'collecting the first window'
            elif s['speed_source'] in ('stale', 'none'):
                st.level = DiagnosticStatus.STALE
                st.message = 'shaft speed stopped arriving; fault search paused'
            elif s['speed_source'] == 'estimate_unstable':
                st.level = DiagnosticStatus.WARN
                st.message = ('speed estimated from the vibration is unstable (windows disagree by > 1 %); '
                              'fault search paused; set shaft_speed_rpm or publish shaft_state')
            elif s['detected']:
                st.level = DiagnosticStatus.ERROR
                st.message = 'bearing fault: ' + ', '.join(s['detected'])
            elif s['evidence']:
                st.level = DiagnosticStatus.WARN
                st.message = 'fault evidence, not yet persistent: ' + ', '.join(s['evidence'])
            else:
                st.level, st.message = DiagnosticStatus.OK, 'no bearing fault'
            for level, text, _ in notes:
                # a recent gap/malformed block raises OK to WARN (or ERROR); never lowers a level
                if _byte(level)[0] > _byte(st.level)[0] and _byte(st.level) != _byte(DiagnosticStatus.STALE):
                    st.level = level
                st.message = f'{st.message}; {text}'
            st.level = _byte(st.level)
            vals = [('bearing', self.bearing.name), ('data_age_s', f'{now - t_rx:.2f}')]
            if s is not None:
                vals += [('window_start_s', f"{s['stamp']:.3f}"), ('sample_rate_hz', f"{s['fs']:g}"),
                         ('window_samples', str(s['n'])), ('shaft_speed_rpm', f"{60 * s['shaft_hz']:.2f}"),
                         ('speed_source', s['speed_source']), ('analysis_domain', s['domain']),
                         ('band_hz', f"{s['band'][0]:.0f}-{s['band'][1]:.0f}")]
                est = self.speed_estimate.get(sensor)
                if s['speed_source'].startswith('estimate') and est is not None:
                    vals += [('speed_estimate_rpm', f'{60 * est[0]:.1f}'),
                             ('speed_estimate_margin', f'{est[1]:.2f}')]
            st.values = [KeyValue(key=k, value=v) for k, v in vals]
            arr.status.append(st)
        arr.status.append(self._speed_status(now))
        self.pub_diag.publish(arr)

    def _speed_status(self, now: float) -> DiagnosticStatus:
        st = DiagnosticStatus(name='bearing_diag: shaft speed', hardware_id=self.bearing.name)
        src = self._speed_source_seen()
        if src is not None:
            age = now - self.speed_rx[src]
            if age > self.p['stale_timeout_s']:
                st.level, st.message = DiagnosticStatus.STALE, f'{src} stopped {age:.1f} s ago'
            else:
                st.level, st.message = DiagnosticStatus.OK, f'from {src}'
        elif self.p['shaft_speed_rpm'] > 0:
            st.level, st.message = DiagnosticStatus.OK, f"parameter shaft_speed_rpm = {self.p['shaft_speed_rpm']:g}"
        elif self.speed_estimate:
            hz, margin, _, stable = next(iter(self.speed_estimate.values()))
            ok = margin >= 1.3 and stable
            st.level = DiagnosticStatus.OK if ok else DiagnosticStatus.WARN
            st.message = (f'estimated from the vibration: {60 * hz:.1f} rpm'
                          + ('' if ok else ' (ambiguous or unstable; give shaft_speed_rpm)'))
        else:
            st.level, st.message = DiagnosticStatus.OK, 'no speed yet'
        st.level = _byte(st.level)
        return st


def main(args=None):
    return run_node(DiagnosticNode, args, name='diagnostic')


if __name__ == '__main__':
    sys.exit(main())
