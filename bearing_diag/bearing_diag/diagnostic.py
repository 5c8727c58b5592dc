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

import sys
from typing import Dict

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from bearing_common.node import (
    declare_all,
    match_logging,
    run_node,
    seconds_to_stamp,
    stamp_to_seconds,
)
from bearing_diag import messages as msgs
from bearing_diag.block_check import BlockCheck
from bearing_diag.config import PARAMS, configure
from bearing_diag.dsp.analysis import StreamDiagnoser, WindowResult
from bearing_diag.speed_arbiter import (
    PendingBlocks,
    SpeedArbiter,
    VibrationEstimator,
    node_estimator,
)
from bearing_diag.status import StatusBoard, WindowSummary, rig_id, speed_status
from bearing_msgs.msg import (
    AccelerometerBlock,
    FaultDetection,
    OrderTrack,
    ShaftState,
    Spectrum,
    Tachometer,
)


class DiagnosticNode(Node):
    """Bearing diagnostics on accelerometer streams (one StreamDiagnoser per sensor)."""

    MAX_PENDING = 200        # blocks waiting for the speed per
                             # sensor (speed_arbiter.PendingBlocks)

    def __init__(self, **kwargs):
        super().__init__('diagnostic', **kwargs)
        self.p = p = declare_all(self, PARAMS)
        c = configure(p)                                   # raises ParameterError
        self.bearing = c.bearing
        self.cfg = c.analysis
        self.hop_s = c.hop_s
        self.fault_orders = c.fault_orders
        self.sensor_filter = c.sensors
        self.channel_filter = c.channels

        qos = lambda depth: QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,  # noqa: E731
                                       history=HistoryPolicy.KEEP_LAST)
        self.pub_spec = self.create_publisher(Spectrum, 'spectrum', qos(10))
        self.pub_env = self.create_publisher(Spectrum, 'envelope_spectrum', qos(10))
        self.pub_ord = self.create_publisher(Spectrum, 'order_spectrum', qos(10))
        self.pub_env_ord = self.create_publisher(Spectrum, 'envelope_order_spectrum', qos(10))
        self.pub_track = self.create_publisher(OrderTrack, 'order_track', qos(10))
        self.pub_fault = self.create_publisher(FaultDetection, 'fault_detection', qos(50))
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', qos(10))
        # each topic under its resolved name (namespace
        # and remapping applied): the data status names it
        self.accel_topics = [self.resolve_topic_name(topic) for topic in p['accel_topics']]
        for topic, resolved in zip(p['accel_topics'], self.accel_topics):
            self.create_subscription(AccelerometerBlock, topic, lambda msg,
                                     t=resolved: self._on_block(msg, t), qos(p['queue_depth']),
                                     event_callbacks=match_logging(self, topic))
        # speed messages come ~20x as often as blocks
        # (200 Hz vs 10 Hz on the rig): keep as much time
        speed_depth = 20 * p['queue_depth']
        # their matches are logged too: a speed source
        # started after them loses no knot (docs/rig.md)
        self.create_subscription(ShaftState, 'shaft_state', self._on_shaft_state, qos(speed_depth),
                                 event_callbacks=match_logging(self, 'shaft_state'))
        self.create_subscription(Tachometer, 'tachometer', self._on_tachometer, qos(speed_depth),
                                 event_callbacks=match_logging(self, 'tachometer'))
        # /diagnostics and staleness run on the steady (wall) clock: with use_sim_time a stopped
        # /clock must not freeze the STALE report (stamps still follow the node clock).
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p['diagnostics_period_s'], self._publish_diagnostics, clock=self._steady)

        self.streams: Dict[str, StreamDiagnoser] = {}
        self.ended: set = set()          # sensors whose stream stopped and whose tail was analysed
        self.checks: Dict[str, BlockCheck] = {}
        self.arbiter = SpeedArbiter(p['shaft_speed_rpm'], self._estimator, p['stale_timeout_s'])
        self.pending = PendingBlocks(self.arbiter, self.MAX_PENDING)
        self.board = StatusBoard(self.get_fully_qualified_name(),
                                 rig_id(self.get_namespace(), p['hardware_id']),
                                 self.bearing.name, p['stale_timeout_s'], self.accel_topics)
        hop = (f'hop {self.hop_s:g} s' if self.hop_s else
               f'overlap {p["overlap"]:g}' if p['overlap'] >= 0 else 'overlap auto')
        self.get_logger().info(
            f'diagnosing bearing {self.bearing.name} on {", ".join(p["accel_topics"])}; window '
            f'{p["window_s"]:g} s, {hop}, band {p["band_mode"]}, speed: '
            f'{self.arbiter.configured()}')

    # ---------------------------------------------------------------- speed source
    def _estimator(self, sensor: str) -> VibrationEstimator:
        """The tacho-less speed source of one sensor stream (speed_arbiter.node_estimator)."""
        return node_estimator(self.p['speed_search_min_hz'], self.p['speed_search_max_hz'],
                              self.fault_orders)

    def _now(self) -> float:
        """Steady time [s] for ages and staleness (independent of /clock)."""
        return self._steady.now().nanoseconds * 1e-9

    # ---------------------------------------------------------------- speed
    def _speed_arrived(self, topic: str, first: bool) -> None:
        if first and self.arbiter.overridden():
            self.get_logger().warning(f'{topic} arrived: the speed now comes from {topic}, which '
                                      'overrides the parameter shaft_speed_rpm = '
                                      f"{self.p['shaft_speed_rpm']:g}")
        self._flush_all()

    def _on_shaft_state(self, msg: ShaftState) -> None:
        first = self.arbiter.topic_seen() is None
        if self.arbiter.add_angle(stamp_to_seconds(msg.header.stamp), msg.angle_rad, self._now()):
            self._speed_arrived('shaft_state', first)

    def _on_tachometer(self, msg: Tachometer) -> None:
        first = self.arbiter.topic_seen() is None
        self.arbiter.add_pulses(stamp_to_seconds(msg.header.stamp), msg.pulse_offsets_s,
                                msg.first_pulse_index, msg.pulses_per_revolution, self._now())
        self._speed_arrived('tachometer', first)

    # ---------------------------------------------------------------- data
    def _on_block(self, msg: AccelerometerBlock, topic: str) -> None:
        now = self._now()
        self.board.topic_block(topic, now)
        sensor = msg.sensor_id or 'unnamed'
        if self.sensor_filter and sensor not in self.sensor_filter:
            return
        self.board.block(sensor, now)
        self.ended.discard(sensor)
        fs, stamp = float(msg.sample_rate_hz), stamp_to_seconds(msg.header.stamp)
        v = self.checks.setdefault(sensor, BlockCheck()).check(
            int(msg.first_sample_index), fs, stamp, int(msg.num_samples), len(msg.channel_names),
            len(msg.channel_axes), len(msg.data))
        if v.restart:
            self.get_logger().info(f'{sensor}: stream restarted at first_sample_index '
                                   f'{msg.first_sample_index}; its analysis starts over')
            self.board.restart(sensor,
                               f'stream restarted at first_sample_index {msg.first_sample_index}')
        for text in v.warnings:            # a skipped block may repeat:
                                           # throttled; the others come once
            if v.accept:
                self.get_logger().warning(f'{sensor}: {text}')
            else:
                self.get_logger().warning(f'{sensor}: {text}', throttle_duration_sec=5.0)
            self.board.note(sensor, text, now)
        if v.accept:
            self.pending.add(sensor, (msg, v.restart), stamp + int(msg.num_samples) / fs, now)
        self._flush(sensor)

    def _flush(self, sensor: str) -> None:
        for msg, restart in self.pending.pop_ready(sensor, self._now()):
            if restart:            # windows of the old stream may have
                                   # been analysed since it arrived
                self.streams.pop(sensor, None)
                self.arbiter.reset(sensor)
                self.board.restart(sensor,
                                   'stream restarted at first_sample_index '
                                   f'{msg.first_sample_index}',
                                   notes=False)    # the notes since its arrival
                                                   # are the new stream's
            self._process_block(sensor, msg)

    def _flush_all(self) -> None:
        for sensor in self.pending.sensors():
            self._flush(sensor)

    def _process_block(self, sensor: str, msg: AccelerometerBlock) -> None:
        nch, ns = len(msg.channel_names), int(msg.num_samples)
        data = np.frombuffer(msg.data, np.float32)
        d = self.streams.get(sensor)
        if d is None:
            try:
                d = StreamDiagnoser(self.cfg, self.fault_orders, self.hop_s,
                                    self.p['kurtogram_every'],
                                    self.channel_filter, self.p['overlap'])
            except ValueError as exc:
                self.get_logger().error(str(exc))
                return
            self.streams[sensor] = d
        speed, speeds = self.arbiter.callback(sensor)
        try:
            events, out = d.push(int(msg.first_sample_index), float(msg.sample_rate_hz),
                                 list(msg.channel_names),
                                 data.reshape(nch, ns), stamp_to_seconds(msg.header.stamp), speed)
        except ValueError as exc:          # bad input, not a bearing fault: WARN
            self.board.note(sensor, f'{exc}', self._now())
            self.get_logger().error(f'{sensor}: {exc}', throttle_duration_sec=5.0)
            return
        self._publish_results(sensor, d, events, out, speeds)

    def _flush_ended(self, now: float) -> None:
        """A stream that stopped (no block for stale_timeout_s): analyse its tail once, so a
        record shorter than the window, or its last part, still gets a verdict."""
        for sensor, d in self.streams.items():
            s = self.board.sensors.get(sensor)
            if sensor in self.ended or s is None or now - s.last_rx <= self.p['stale_timeout_s']:
                continue
            self.ended.add(sensor)
            speed, speeds = self.arbiter.callback(sensor)
            events, out = d.flush(speed)
            self._publish_results(sensor, d, events, out, speeds)

    def _publish_results(self, sensor: str, d: StreamDiagnoser, events, out, speeds) -> None:
        for ev in events:
            self.get_logger().warning(f'{sensor}: {ev.message}')
            self.board.note(sensor, f'{ev.kind}: {ev.message}', self._now())
        for (res, dets), sp in zip(out, speeds):
            self._publish_window(sensor, d, res, dets, sp)

    def _publish_window(self, sensor: str, d: StreamDiagnoser, res: WindowResult, dets,
                        sp) -> None:
        stamp = seconds_to_stamp(res.t0_s)
        overlap = max(0.0, d.effective_overlap or 0.0)
        for c, ch in enumerate(d.buffer.channels):
            if self.p['publish_spectra']:
                args = (stamp, sensor, ch)
                kw = dict(res=res, window=self.p['window'], overlap=overlap)
                self.pub_spec.publish(msgs.spectrum(*args, Spectrum.KIND_AMPLITUDE,
                                                    Spectrum.AXIS_FREQUENCY,
                                                    res.freqs_hz, res.amplitude[c], **kw))
                self.pub_env.publish(msgs.spectrum(*args, Spectrum.KIND_ENVELOPE,
                                                   Spectrum.AXIS_FREQUENCY,
                                                   res.ses_freqs_hz, res.ses[c], band=True, **kw))
                if res.orders is not None:
                    self.pub_ord.publish(msgs.spectrum(*args, Spectrum.KIND_ORDER,
                                                       Spectrum.AXIS_ORDER,
                                                       res.orders, res.order_amplitude[c], **kw))
                if res.env_orders is not None:
                    self.pub_env_ord.publish(msgs.spectrum(*args, Spectrum.KIND_ENVELOPE,
                                                           Spectrum.AXIS_ORDER, res.env_orders,
                                                           res.env_order_amplitude[c], band=True,
                                                           **kw))
        if res.order_tracks:
            for c, ch in enumerate(d.buffer.channels):
                self.pub_track.publish(msgs.order_track(stamp, sensor, ch, c, res))
        detected = []
        for det in dets:
            m = msgs.fault_detection(det, stamp, self.bearing.name, sensor, res.shaft_hz)
            self.pub_fault.publish(m)
            if det.detected:
                detected.append(f'{det.fault_type}@{det.channel} ({m.measured_hz:.2f} Hz, '
                                f'{m.snr_db:.1f} dB)')
        self.board.window(sensor, WindowSummary(
            res.t0_s, tuple(detected),
            tuple(sorted({det.fault_type for det in dets if det.evidence.evidence})),
            res.band, res.shaft_hz, res.fs, res.n, res.domain, sp.source,
            self.arbiter.estimates.get(sensor) if sp.source.startswith('estimate') else None))

    # ---------------------------------------------------------------- /diagnostics
    def _publish_diagnostics(self) -> None:
        self._flush_all()                                     # blocks that waited too long
        now = self._now()
        self._flush_ended(now)
        topic = self.arbiter.topic_seen()
        speed = speed_status(self.board.name('shaft speed'), self.board.hardware_id, topic,
                             now - self.arbiter.received[topic] if topic else 0.0,
                             self.p['stale_timeout_s'],
                             self.p['shaft_speed_rpm'], self.board.last_estimate())
        arr = msgs.diagnostic_array(self.board.report(now, speed), self.get_clock().now().to_msg())
        self.pub_diag.publish(arr)


def main(args=None):
    return run_node(DiagnosticNode, args, name='diagnostic', executor='events')


if __name__ == '__main__':
    sys.exit(main())
