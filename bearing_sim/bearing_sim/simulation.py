"""simulation node: the instrumented gearbox, streaming its housing accelerometers.

Driven by ``shaft_state``, it publishes ``accel/triaxial`` (3 channels, 25.6 kHz),
``accel/uniaxial`` (2 channels, 51.2 kHz) and ``bearing_health`` (transient_local; at start and
on every health switch). What it computes is :class:`bearing_sim.emulator.RigEmulator`'s (the
bearing model and the rig's signal chain block by block, the block timing, the health
switches); when a block is due, :mod:`bearing_sim.pacing`'s: real time, or ``fast_clock:=true``
owning ``/clock`` and running as fast as the model computes (refused when another node already
publishes ``/clock``). Whether the stream keeps up is :class:`bearing_sim.timing.StreamTiming`'s,
published as ``<node>: stream timing`` on ``/diagnostics``. This file wires them to ROS;
docs/rig.md has the details.
"""

from __future__ import annotations

import array
import gc
import math
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock

from bearing_common.node import ns_to_stamp, refuse_unknown_parameters, run_node, stamp_to_ns
from bearing_common.status import diagnostic_array
from bearing_msgs.msg import AccelerometerBlock, BearingHealth, ShaftState
from bearing_sim.emulator import RigEmulator
from bearing_sim.health import HEALTH_PARAMS, defect_fields, health_text
from bearing_sim.model import ModelDivergedError
from bearing_sim.overlap import ModelOverlap
from bearing_sim.pacing import CLOCK_DISCOVERY_S, ClockOwnerCheck, FastClock, real_time_step
from bearing_sim.parameters import SIMULATION, declare_rig_parameters, rig_defaults
from bearing_sim.timing import StreamTiming, late_text, status_names


class SimulationNode(Node):
    """Runs the bearing model and the rig's signal chain and streams the accelerometers."""

    def __init__(self):
        super().__init__('simulation')
        t_created = time.monotonic()
        # the rig file gives the defaults; parameters given explicitly override them
        rig, p, given = declare_rig_parameters(self, SIMULATION, rig_defaults)
        refuse_unknown_parameters(self)      # before the model warm-up, which takes seconds
        self.emu = RigEmulator(p, rig, given)
        self.bearing, self.block_s = p['bearing'], p['block_duration_s']
        self.fast, self.min_subs = p['fast_clock'], p['start_after_subscribers']
        self.streams = self.emu.streams
        self._warm_up()
        self.sched, self.track = self.emu.sched, self.emu.track
        self.last_state_wall = None
        self.any_state = False
        self._ahead = (0.0, 0.0)     # wall, CPU [s] spent on the next block ahead (precompute)
        self.pubs = {s.sensor_id: self.create_publisher(AccelerometerBlock, f'accel/{s.sensor_id}',
                                                        QoSProfile(depth=50))
                     for s in self.streams}
        self.pub_health = self.create_publisher(
            BearingHealth, 'bearing_health',
            QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.create_subscription(ShaftState, 'shaft_state', self._on_shaft_state,
                                 QoSProfile(depth=100))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # does the stream keep up: /diagnostics once a second on the steady clock
        self.timing = StreamTiming(self.block_s, real_time=not self.fast)
        self.timing_ids = status_names(self.get_fully_qualified_name(), self.get_namespace())
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics',
                                              QoSProfile(depth=10))
        self.create_timer(1.0, self._publish_timing,
                          clock=RclClock(clock_type=ClockType.STEADY_TIME))
        if self.fast:
            self.owner_check = ClockOwnerCheck((self.get_namespace(), self.get_name()))
            # exit 2 if taken
            self.owner_check.watch(self._clock_publishers, t_created + CLOCK_DISCOVERY_S)
            self.pub_clock = self.create_publisher(Clock, '/clock', QoSProfile(depth=10))
            self.fast_clock = FastClock(time.monotonic())
            # each block's model on a worker thread, beside the chain of the block before
            self.overlap = ModelOverlap(self.emu)
            self.create_timer(0.05, self._fast_keepalive,
                              clock=RclClock(clock_type=ClockType.STEADY_TIME))
            self._fast_keepalive()
        else:
            # states drive the blocks; this covers their absence
            self.create_timer(self.block_s / 4, self._on_timer)
        self.get_logger().info(self.emu.describe(self.fast))

    def destroy_node(self):
        overlap = getattr(self, 'overlap', None)      # /clock mode
        if overlap is not None:
            overlap.close()
        super().destroy_node()

    def failure_text(self, exc) -> str:
        """run_node's message for a failure in a callback."""
        if isinstance(exc, ModelDivergedError):
            return self.emu.diverged_text(exc)
        import traceback
        return f'{type(exc).__name__}: {exc}\n{traceback.format_exc()}'

    def _warm_up(self) -> None:
        t = time.monotonic()
        self.emu.warm_up()
        # Start-up objects (modules, compiled kernels) never die: move them out of the
        # collector's reach, so a full collection in the stream does not walk them (a 100 ms
        # stall at block ~9 made real-time blocks late).
        gc.collect()
        gc.freeze()
        self.get_logger().info(f'warm-up block computed in {time.monotonic() - t:.2f} s')

    def _clock_publishers(self):
        """(namespace, node name) of every publisher of /clock
        (bearing_sim.pacing.ClockOwnerCheck)."""
        return [
            (i.node_namespace, i.node_name) for i in self.get_publishers_info_by_topic('/clock')]

    # -- health ------------------------------------------------------------------------------
    def _on_set_parameters(self, params):
        changes = [(p.name, p.value) for p in params if p.name in HEALTH_PARAMS]
        if not changes:
            return SetParametersResult(successful=True)
        now_ns = self.fast_clock.clock_ns if self.fast else self.get_clock().now().nanoseconds
        try:        # not streaming yet: at once (block 0 starts with it), else at a boundary
            request_s = self.emu.request_health(changes, now_ns)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if request_s is not None:
            self.get_logger().info(
                f'health switch requested at stream time {request_s:.6f} s: '
                f'{health_text(self.emu.pending_health[0])}; effective at the first block '
                'boundary after it')
        return SetParametersResult(successful=True)

    def _publish_health(self, k: int) -> None:
        first, t_ns = self.sched.health_first_indices(k), self.sched.health_stamp_ns(k)
        health = self.emu.health
        m = BearingHealth(bearing=self.bearing, condition=health['condition'],
                          sensor_ids=list(first),
                          first_sample_indices=[int(v) for v in first.values()],
                          **defect_fields(health))
        ns_to_stamp(t_ns, m.header.stamp)
        m.header.frame_id = 'housing'
        self.pub_health.publish(m)
        self.get_logger().info(f'bearing_health: {health_text(health)} from t = '
                               f'{t_ns * 1e-9:.6f} s, '
                               + ', '.join(f'{s} sample {v}' for s, v in first.items()))

    def _subscribers_ready(self) -> bool:
        """start_after_subscribers: True once every accel topic has that many subscribers."""
        counts = {k: p.get_subscription_count() for k, p in self.pubs.items()}
        if min(counts.values()) >= self.min_subs:
            return True
        seen = {k: sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                          for i in self.get_subscriptions_info_by_topic(p.topic_name))
                for k, p in self.pubs.items()}
        self.get_logger().info(f'waiting for {self.min_subs} subscriber(s) on every accel topic '
                               f'before starting the stream (now {counts}; discovered: {seen})',
                               throttle_duration_sec=5.0)
        return False

    # -- speed input -----------------------------------------------------------------------
    def _on_shaft_state(self, msg: ShaftState) -> None:
        t_ns = stamp_to_ns(msg.header.stamp)
        self.any_state = True
        self.emu.check_ratio(msg.ratio_to_motor)
        if not self.sched.started:
            if (not (math.isfinite(msg.speed_rad_s) and msg.speed_rad_s >= 0)
                or not self._subscribers_ready()):
                return
            if not self.sched.accepts_start(t_ns, self.get_clock().now().nanoseconds,
                                            real_time=not self.fast):
                return      # a backlog from start-up: start the stream
                            # on a current state, not a stale one
            self.sched.start(self.sched.start_ns_for(t_ns, real_time=not self.fast))
            self.get_logger().info(f'first shaft_state at t = {t_ns * 1e-9:.6f} s '
                                   f'({msg.speed_rad_s:.3f} rad/s): stream starts at '
                                   f'{self.sched.t_start_ns * 1e-9:.6f} s')
            if self.fast and abs(t_ns - self.fast_clock.clock_ns) > 10 ** 9:
                self.get_logger().warning(
                    f'shaft_state is stamped {t_ns * 1e-9:.3f} s but /clock is '
                    f'{self.fast_clock.clock_ns * 1e-9:.3f} s: run speed_profile with '
                    'use_sim_time:=true, or the rig will only run in real time')
            self._publish_health(0)
        if not self.track.add(self.sched.stream_time_s(t_ns), msg.speed_rad_s,
                              msg.motor_speed_rad_s):
            if not (math.isfinite(msg.speed_rad_s) and msg.speed_rad_s >= 0):
                self.get_logger().warning(f'ignoring shaft_state with speed {msg.speed_rad_s!r} '
                                          'rad/s (must be finite and >= '
                                          '0)', throttle_duration_sec=5.0)
            return
        self.last_state_wall = time.monotonic()
        self.sched.state_received()
        if self.fast and self.fast_clock.started:
            self._fast_advance()
        elif not self.fast:
            self._on_timer()        # the state that completes a due
                                    # block's coverage: compute it now
            self._precompute()

    # -- block production ---------------------------------------------------------------------
    def _compute_block(self) -> None:
        """Real time: the next block, computed and published."""
        k = self.sched.k
        if self.emu.take_health_switch():
            self._publish_health(k)
        self._publish_block(k, self.emu.compute())
        self.emu.advance()
        self._log_if_done()

    def _publish_block(self, k: int, out) -> None:
        sched = self.sched
        for s in self.streams:
            data = array.array('f')
            data.frombytes(memoryview(np.ascontiguousarray(out[s.sensor_id],
                                                           dtype=np.float32)).cast('B'))
            m = AccelerometerBlock(sensor_id=s.sensor_id, sample_rate_hz=float(s.rate_hz),
                                   first_sample_index=sched.first_sample_index(k, s.sensor_id),
                                   num_samples=self.emu.chain.n_stream[s.sensor_id],
                                   channel_names=list(s.channel_names),
                                   channel_axes=s.channel_axes, data=data)
            ns_to_stamp(sched.stamp_ns(k), m.header.stamp)
            m.header.frame_id = s.frame_id
            self.pubs[s.sensor_id].publish(m)

    def _log_if_done(self) -> None:
        sched = self.sched
        if sched.done:
            self.get_logger().info(f'duration_s reached: {sched.k} blocks '
                                   f'({sched.k * self.block_s:g} s) published; streaming stopped')

    def _precompute(self) -> None:
        """Real time: the next block's model samples as far as the states received allow
        (:meth:`RigEmulator.precompute`), so that only the rest is left when the block is due;
        the time it takes counts to that block's compute (stream timing)."""
        t_wall, t_cpu = time.monotonic(), time.thread_time()
        k = self.sched.k
        if self.emu.precompute():
            self._publish_health(k)
        self._ahead = (self._ahead[0] + time.monotonic() - t_wall,
                       self._ahead[1] + time.thread_time() - t_cpu)

    def _on_timer(self) -> None:
        """Real-time pacing: publish every block whose end the clock has passed."""
        if not self.sched.started:
            if not self.any_state:
                self.get_logger().warning('no shaft_state received yet: is speed_profile running '
                                          '(same namespace)?', throttle_duration_sec=5.0)
            return
        now_ns = self.get_clock().now().nanoseconds
        for _ in range(20):     # bounded, so subscriptions get served between bursts
            k = self.sched.k
            age = (math.inf if self.last_state_wall is None
                   else time.monotonic() - self.last_state_wall)
            compute, warning = real_time_step(self.sched, self.track, now_ns, age)
            if warning:
                self.get_logger().warning(warning, throttle_duration_sec=5.0)
            if not compute:
                return
            t_wall, t_cpu = time.monotonic(), time.thread_time()
            self._compute_block()
            late_s = self.sched.late_s(k, self.get_clock().now().nanoseconds)
            # the block's compute includes what was done ahead of it
            self._timed(time.monotonic() - t_wall + self._ahead[0],
                        time.thread_time() - t_cpu + self._ahead[1], late_s)
            self._ahead = (0.0, 0.0)
            if late_s > self.block_s:       # a real-time miss, with where the time went
                self.get_logger().warning(
                    late_text(k, late_s, time.monotonic() - t_wall, self.timing.late),
                    throttle_duration_sec=5.0)

    def _timed(self, wall_s: float, cpu_s: float, late_s: float) -> None:
        """A block computed in ``wall_s`` [s] (``cpu_s`` of CPU), ``late_s`` [s] after its
        end: into the stream timing; its warning, if any, logged and on /diagnostics now."""
        warning = self.timing.block(wall_s, cpu_s, late_s, time.monotonic())
        if warning:
            self.get_logger().warning(warning)
            self._publish_timing()

    def _publish_timing(self) -> None:
        st = self.timing.status(*self.timing_ids, time.monotonic(), started=self.sched.started)
        self.pub_diag.publish(diagnostic_array([st], self.get_clock().now().to_msg()))

    # -- fast /clock mode (bearing_sim.pacing) ----------------------------------------------
    def _publish_clock(self) -> None:
        self.pub_clock.publish(Clock(clock=ns_to_stamp(self.fast_clock.clock_ns)))

    def _fast_advance(self) -> None:
        progressed = False
        sched = self.sched
        while not sched.done:
            if not self.track.covers(*sched.window(sched.k)):
                if self.fast_clock.move_to(sched.clock_target_ns(sched.k)):
                    self._publish_clock()
                break
            # the clock of the next block goes out before this one is computed, so that
            # speed_profile makes its states while this block computes (the same clock values
            # as one at a time, hence the same states and samples)
            if (sched.max_blocks is None or sched.k + 1 < sched.max_blocks) \
                    and self.fast_clock.move_to(sched.clock_target_ns(sched.k + 1)):
                self._publish_clock()
            k = sched.k
            switched, before = self.overlap.next_block()    # block k's model on the worker
            self._publish_finished(before)                  # the block before, meanwhile
            if switched:
                self._publish_health(k)
            progressed = True
        if sched.done and self.overlap.pending:     # the last block: nothing left to overlap
            self._publish_finished(self.overlap.flush())
            self._log_if_done()
        if progressed:
            self.fast_clock.progressed(time.monotonic())

    def _publish_finished(self, block) -> None:
        """/clock mode: a block from the model overlap (bearing_sim.overlap), if any, out."""
        if block is not None:
            t_wall, t_cpu = time.monotonic(), time.thread_time()
            self._publish_block(block.k, block.samples)
            self._timed(block.wall_s + time.monotonic() - t_wall,
                        block.cpu_s + time.thread_time() - t_cpu, 0.0)

    def _fast_keepalive(self) -> None:
        """The keep-alive tick (:meth:`FastClock.tick`); until the first block is out, also a
        look for another /clock owner (once per tick: a callback must not sleep)."""
        if not self.sched.done and self.sched.k == 0:
            self.owner_check.look(self._clock_publishers(), time.monotonic())
        if self.overlap.integrated:     # the next block's states are late: out with this one
            self._publish_finished(self.overlap.flush())
        t_ns, warn = self.fast_clock.tick(time.monotonic(), self.sched.done,
                                          self._subscribers_ready, self.sched.timeout_s)
        if t_ns is not None:
            self._publish_clock()
        if warn:
            self.get_logger().warning(
                f'waiting for shaft_state at /clock {self.fast_clock.clock_ns * 1e-9:.3f} s: run '
                'speed_profile with use_sim_time:=true in the same '
                'namespace', throttle_duration_sec=5.0)


def main(args=None):
    return run_node(SimulationNode, args, name='simulation', executor='events')


if __name__ == '__main__':
    sys.exit(main())
