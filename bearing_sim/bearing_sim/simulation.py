"""simulation node: the instrumented gearbox, streaming its housing accelerometers.

Driven by ``shaft_state`` (not by its own copy of the profile), it runs the bearing model
(:mod:`bearing_sim.model`) and the rig's signal chain (:mod:`bearing_sim.rig.chain`:
shaft and gear-mesh lines, housing modes, accelerometer models, DAQ decimation) block by
block and publishes

- ``accel/triaxial``: bearing_msgs/AccelerometerBlock, 3 channels (x, y, z), 25.6 kHz;
- ``accel/uniaxial``: 2 channels (uniaxial_a, uniaxial_b), 51.2 kHz;
- ``bearing_health``: bearing_msgs/BearingHealth (transient_local) at start and on every
  health switch, with the first sample index per stream that carries the new state.

Timing. The stream starts at the stamp ``t_s`` of the first shaft state received. Block
``k`` covers ``[t_s + k T, t_s + (k + 1) T)``; it is computed when the clock has passed its
end and the received shaft states cover it (the model runs ``lookahead_s`` ahead of the
stream time to absorb the DAQ filter delay, so states must reach ``t_end + lookahead_s``).
Every due block is published, however many ticks were missed; indices and stamps follow
from ``k`` alone, so there is no gap, overlap or drift. If states stop arriving for
``shaft_state_timeout_s``, the last speed is held (with a throttled warning), as the motor
would keep turning.

Fast mode (``fast_clock:=true``). The node owns ``/clock``: it sets the clock to
``t_end + lookahead_s`` of the next block, waits for a shaft state stamped at or after
that (speed_profile with ``use_sim_time:=true`` publishes one), computes and publishes the
block, and moves the clock on. Sample counts and content depend only on the clock, never
on wall time; nothing is held or extrapolated, so a missing speed_profile only pauses
the rig (warned).

Health switch: set ``condition`` (healthy, outer_race, inner_race, ball) and
``defect_*`` at run time; the change is validated, takes effect at the next block
boundary, and is logged and published on ``bearing_health``.
"""

from __future__ import annotations

import array
import dataclasses
import math
import sys
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock

from bearing_common.catalog import CatalogError, bearing_names, load_bearing
from bearing_common.node import ParameterError, declare, ns_to_stamp, run_node
from bearing_common.units import NS_PER_S, rpm_to_rad_s
from bearing_msgs.msg import AccelerometerBlock, BearingHealth, ShaftState
from bearing_sim.model import BearingModel, Defect, ModelConfig, ModelDivergedError
from bearing_sim.rig.chain import RigChain, RigConfig, default_streams
from bearing_sim.rig.gearbox import Gearbox
from bearing_sim.rig.sensors import SENSOR_MODELS
from bearing_sim.rig.speed_track import ShaftSpeedTrack

CONDITIONS = ('healthy', 'outer_race', 'inner_race', 'ball')
HEALTH_PARAMS = ('condition', 'defect_diameter_m', 'defect_depth_m', 'defect_width_m', 'defect_angle_rad')
NS = NS_PER_S


class SimulationNode(Node):
    """Runs the bearing model and the rig's signal chain and streams the accelerometers."""

    def __init__(self):
        super().__init__('simulation')
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        self.bearing = d('bearing', 'ER16K', 'catalog name of the monitored bearing: ' + ', '.join(bearing_names()))
        try:
            self.bearing_data = load_bearing(self.bearing)
        except CatalogError as exc:
            raise ParameterError(f'parameter bearing: {exc}') from None
        h = {
            'condition': d('condition', 'healthy', 'health state: ' + ', '.join(CONDITIONS), read_only=False,
                           choices=CONDITIONS),
            'defect_diameter_m': d('defect_diameter_m', 2.0e-3, 'spall length along the rolling direction [m]',
                                   1e-6, 0.05, read_only=False),
            'defect_depth_m': d('defect_depth_m', 0.2e-3, 'spall depth [m]', 1e-6, 0.01, read_only=False),
            'defect_width_m': d('defect_width_m', 0.0, 'spall width across the raceway [m]; 0 = diameter',
                                0.0, 0.05, read_only=False),
            'defect_angle_rad': d('defect_angle_rad', -math.pi / 2,
                                  'spall position, counter-clockwise from +x [rad]; -pi/2 = load zone (races)',
                                  -2 * math.pi, 2 * math.pi, read_only=False),
        }
        self.radial_load_n = d('radial_load_n', 500.0, 'radial load on the shaft, acting in -y [N]', 0.0, 1e5)
        cage_slip = d('cage_slip', 0.01, 'reduced model: cage speed = (1 - cage_slip) x kinematic cage speed '
                      '(real bearings slip 1-2 %, so fault lines sit that much below the kinematic value)',
                      0.0, 0.2)
        self.model_mode = d('model_mode', 'reduced', "bearing model: 'reduced' (keeps up in real time) or "
                            "'multibody' (full Newton-Euler, slower than real time)", choices=('reduced', 'multibody'))
        self.model_rate_hz = d('model_rate_hz', 51200.0, 'internal rate of the model and signal chain [Hz]; '
                               'every stream rate must divide it', 1000.0, 400000.0)
        tri_rate = d('triaxial_rate_hz', 25600.0, 'triaxial stream sample rate [Hz]', 100.0, 400000.0)
        uni_rate = d('uniaxial_rate_hz', 51200.0, 'uniaxial stream sample rate [Hz]', 100.0, 400000.0)
        self.block_s = d('block_duration_s', 0.1, 'duration of one published block [s]', 0.001, 10.0)
        self.fast = d('fast_clock', False, 'own /clock and run as fast as the model computes')
        self.duration_s = d('duration_s', 0.0, 'stop streaming after this much stream time [s]; 0 = never',
                            0.0, 1e9)
        self.min_subs = d('start_after_subscribers', 0, 'start the stream (fast_clock: the /clock) only once '
                          'every accel topic has this many subscribers, so a batch run or test loses no block',
                          0, 1000)
        self.timeout_s = d('shaft_state_timeout_s', 0.5, 'shaft_state older than this is stale [s]', 0.01, 60.0)
        seed = d('seed', 0, 'seed of every random generator (noise, phases, ball spacing)', 0, 2 ** 31 - 1)
        teeth = d('gear_teeth', [32, 80, 48, 72], 'teeth z1 (input pinion), z2 (intermediate gear), '
                  'z3 (intermediate pinion), z4 (output gear); z2/z1 = first stage ratio')
        shaft_1x = d('shaft_1x_m_s2', [0.2, 0.3, 0.15], '1x line of the input, intermediate, output '
                     'shafts at the reference speed [m/s^2 peak]; harmonic h has 1/h of it')
        shaft_h = d('shaft_harmonics', 3, 'harmonics per shaft', 0, 20)
        mesh = d('mesh_m_s2', [2.0, 1.2], 'first gear-mesh harmonic of stage 1, 2 at the reference speed '
                 '[m/s^2 peak]')
        mesh_h = d('mesh_harmonics', 3, 'harmonics per gear mesh', 0, 10)
        mesh_mod = d('mesh_modulation', 0.2, 'amplitude modulation depth of each mesh by each of its shafts',
                     0.0, 0.5)
        ref_rpm = d('reference_shaft_speed_rpm', 600.0, 'intermediate shaft speed at which the drivetrain '
                    'amplitudes are given [rpm]; they scale with (speed/reference)^2', 1.0, 1e5)
        modes = d('housing_modes_hz', [5600.0, 9300.0], 'structural modes of the gearbox casing [Hz] (the '
                  "bearing block's own support mode is in the model)")
        damp = d('housing_damping_ratios', [0.03, 0.02], 'damping ratio of each casing mode')
        part = d('housing_participation', [0.25, 0.1], 'effective-mass share of each casing mode (sum <= 1)')
        snoise = d('structural_noise_m_s2', 0.3, 'broadband structure-borne noise at the reference speed '
                   '[m/s^2 rms]', 0.0, 100.0)
        sensor_noise = d('sensor_noise', True, 'add the electrical noise of the accelerometers')
        tri_model = d('triaxial_sensor_model', 'PCB_356A17', 'triaxial accelerometer model',
                      choices=tuple(SENSOR_MODELS))
        uni_model = d('uniaxial_sensor_model', 'IMI_608A11', 'uniaxial accelerometer model',
                      choices=tuple(SENSOR_MODELS))
        tri_err = d('triaxial_sensitivity_error', 0.0, 'real/nominal sensitivity - 1 of the triaxial', -0.5, 0.5)
        uni_err = d('uniaxial_sensitivity_error', 0.0, 'real/nominal sensitivity - 1 of the uniaxials', -0.5, 0.5)
        uni_angles = d('uniaxial_angles_rad', [math.pi / 2, 0.0], 'radial mounting angle of each uniaxial, '
                       'counter-clockwise from +x [rad] (pi/2 = vertical)')

        # -- cross-parameter validation, each error naming its parameter -------------------
        def need(cond, msg):
            if not cond:
                raise ParameterError(msg)
        need(len(teeth) == 4, f'parameter gear_teeth = {list(teeth)}: give 4 teeth counts [z1, z2, z3, z4]')
        need(len(shaft_1x) == 3 and min(shaft_1x) >= 0, f'parameter shaft_1x_m_s2 = {list(shaft_1x)}: '
             'give 3 amplitudes >= 0 (input, intermediate, output shaft)')
        need(len(mesh) == 2 and min(mesh) >= 0, f'parameter mesh_m_s2 = {list(mesh)}: give 2 amplitudes >= 0')
        need(len(modes) == len(damp) == len(part), 'parameters housing_modes_hz, housing_damping_ratios, '
             'housing_participation must have the same length')
        need(all(0 < f < 0.5 * self.model_rate_hz for f in modes), f'parameter housing_modes_hz = {list(modes)}: '
             f'each mode must lie between 0 and model_rate_hz/2 = {0.5 * self.model_rate_hz} Hz')
        need(all(0 < z < 1 for z in damp), f'parameter housing_damping_ratios = {list(damp)}: each in (0, 1)')
        need(all(0 <= p <= 1 for p in part) and sum(part) <= 1, f'parameter housing_participation = '
             f'{list(part)}: each in [0, 1], sum <= 1')
        need(len(uni_angles) >= 1, 'parameter uniaxial_angles_rad: give at least one mounting angle')
        try:
            gearbox = Gearbox(*[int(z) for z in teeth])
        except ValueError as exc:
            raise ParameterError(f'parameter gear_teeth: {exc}') from None
        tri, uni = default_streams(tri_rate, uni_rate, uni_angles)
        tri = dataclasses.replace(tri, sensor_model=tri_model, sensitivity_error=tri_err)
        uni = dataclasses.replace(uni, sensor_model=uni_model, sensitivity_error=uni_err)
        self.streams = (tri, uni)
        try:
            self.chain = RigChain(RigConfig(
                model_rate_hz=self.model_rate_hz, block_duration_s=self.block_s, streams=self.streams,
                gearbox=gearbox, shaft_1x_m_s2=tuple(shaft_1x), shaft_harmonics=shaft_h, mesh_m_s2=tuple(mesh),
                mesh_harmonics=mesh_h, mesh_modulation=mesh_mod, reference_speed_rad_s=rpm_to_rad_s(ref_rpm),
                housing_modes_hz=tuple(modes), housing_damping=tuple(damp), housing_participation=tuple(part),
                structural_noise_m_s2=snoise, sensor_noise=sensor_noise, seed=seed))
        except ValueError as exc:
            raise ParameterError(f'parameters model_rate_hz / triaxial_rate_hz / uniaxial_rate_hz / '
                                 f'block_duration_s: {exc}') from None
        self.health = dict(h)
        defect = self._defect(self.health)       # raises ParameterError naming the parameter
        try:
            self.model = BearingModel(ModelConfig(bearing=self.bearing, radial_load_n=self.radial_load_n,
                                                  defect=defect, mode=self.model_mode,
                                                  output_rate_hz=self.model_rate_hz, seed=seed,
                                                  cage_slip=cage_slip))
        except ValueError as exc:
            raise ParameterError(f'bearing model parameters: {exc}') from None
        self.gearbox = gearbox
        self._warm_up(seed, cage_slip, defect)

        # -- streaming state -----------------------------------------------------------------
        self.block_ns = self.block_s * NS
        self.n_model = self.chain.n_model
        self.lookahead_s = self.chain.lookahead_s
        self.k = 0                       # next block to compute
        self.t_start_ns = None           # stamp of the first sample of block 0
        self.track = ShaftSpeedTrack()   # knots in stream time (s since t_start)
        self.pending_health = None
        self.last_state_wall = None
        self.any_state = False
        self.late_blocks = 0
        self.done = False
        self.max_blocks = int(math.ceil(self.duration_s / self.block_s - 1e-9)) if self.duration_s > 0 else None
        # Index offset of the first sample carrying a health switch made at a block boundary:
        # the model runs lookahead_s ahead, so the switch reaches the streams that much later.
        self.switch_offset = {s.sensor_id: int(math.ceil(self.lookahead_s * s.rate_hz - 1e-9)) for s in self.streams}

        qos_accel = QoSProfile(depth=50)
        self.pubs = {s.sensor_id: self.create_publisher(AccelerometerBlock, f'accel/{s.sensor_id}', qos_accel)
                     for s in self.streams}
        self.pub_health = self.create_publisher(
            BearingHealth, 'bearing_health', QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.create_subscription(ShaftState, 'shaft_state', self._on_shaft_state, QoSProfile(depth=100))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        wall = RclClock(clock_type=ClockType.STEADY_TIME)
        if self.fast:
            self.clock_ns = 0
            self.pub_clock = self.create_publisher(Clock, '/clock', QoSProfile(depth=10))
            self.last_progress_wall = time.monotonic()
            self.clock_started = False
            self.create_timer(0.05, self._fast_keepalive, clock=wall)
            self._fast_keepalive()
        else:
            self.create_timer(min(0.01, self.block_s / 4), self._on_timer)
        self.get_logger().info(
            f'{self.bearing} {self.model_mode} model at {self.model_rate_hz:g} Hz, condition '
            f'{self.health["condition"]}; streams: ' + ', '.join(
                f'accel/{s.sensor_id} {len(s.channel_names)} ch at {s.rate_hz:g} Hz ({s.sensor_model})'
                for s in self.streams)
            + f'; blocks of {self.block_s:g} s; gear teeth {list(teeth)}; '
            + ('fast /clock mode' if self.fast else 'real-time pacing')
            + f'; DAQ filter delay compensated ({self.lookahead_s * 1e3:.2f} ms lookahead)')

    def failure_text(self, exc) -> str:
        """run_node's message for a failure in a callback."""
        if isinstance(exc, ModelDivergedError):
            return (f'bearing model diverged at block {self.k}: {exc}; nothing of that block was '
                    'published. Lower defect_depth_m or radial_load_n, or use model_mode reduced')
        import traceback
        return f'{type(exc).__name__}: {exc}\n{traceback.format_exc()}'

    def _warm_up(self, seed, cage_slip, defect) -> None:
        """Run one throw-away block through a scratch model and chain, so JIT compilation and
        first-call costs are paid before the stream starts, not by its first blocks."""
        t = time.monotonic()
        scratch = BearingModel(ModelConfig(bearing=self.bearing, radial_load_n=self.radial_load_n,
                                           defect=defect, mode=self.model_mode,
                                           output_rate_hz=self.model_rate_hz, seed=seed, cage_slip=cage_slip))
        w = 2 * math.pi * 10.0
        blk = scratch.advance(self.chain.n_model, [0.0], [w])
        RigChain(self.chain.cfg).process(blk.accel_m_s2, np.full(self.chain.n_model, w))
        self.get_logger().info(f'warm-up block computed in {time.monotonic() - t:.2f} s')

    # -- health ------------------------------------------------------------------------------
    def _defect(self, h: dict):
        if h['condition'] == 'healthy':
            return None
        try:
            dfx = Defect(kind=h['condition'], diameter_m=h['defect_diameter_m'], depth_m=h['defect_depth_m'],
                         width_m=h['defect_width_m'] or None, angle_rad=h['defect_angle_rad'])
            dfx.check_fits(self.bearing_data)
        except ValueError as exc:
            raise ParameterError(f'parameters condition/defect_*: {exc}'.replace('defect.', 'defect_')) from None
        return dfx

    def _on_set_parameters(self, params):
        new = dict(self.pending_health[0] if self.pending_health is not None else self.health)
        touched = False
        for p in params:
            if p.name in HEALTH_PARAMS:
                touched = True
                v = p.value
                if p.name == 'condition' and v not in CONDITIONS:
                    return SetParametersResult(successful=False, reason=f'condition {v!r} is not one of '
                                               f'{", ".join(CONDITIONS)}')
                if isinstance(v, float) and not math.isfinite(v):
                    return SetParametersResult(successful=False, reason=f'{p.name} must be a finite number')
                new[p.name] = v
        if not touched:
            return SetParametersResult(successful=True)
        try:
            defect = self._defect(new)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if self.t_start_ns is None:       # not streaming yet: block 0 starts with it
            self.health = new
            self.model.set_defect(defect)
            return SetParametersResult(successful=True)
        now_ns = self.clock_ns if self.fast else self.get_clock().now().nanoseconds
        request_s = (now_ns - self.t_start_ns) * 1e-9
        self.pending_health = (new, defect, request_s)
        self.get_logger().info(f'health switch requested at stream time {request_s:.6f} s: '
                               f'{self._health_text(new)}; effective at the first block boundary after it')
        return SetParametersResult(successful=True)

    @staticmethod
    def _health_text(h):
        if h['condition'] == 'healthy':
            return 'healthy'
        return (f'{h["condition"]} spall {h["defect_diameter_m"] * 1e3:.3g} mm long, '
                f'{h["defect_depth_m"] * 1e3:.3g} mm deep')

    def _publish_health(self, block_k: int) -> None:
        h = self.health
        m = BearingHealth()
        first = {s.sensor_id: block_k * self.chain.n_stream[s.sensor_id] + (self.switch_offset[s.sensor_id]
                                                                            if block_k > 0 else 0)
                 for s in self.streams}
        t_ns = self.t_start_ns + int(round(block_k * self.block_ns)) + (
            int(round(self.lookahead_s * NS)) if block_k > 0 else 0)
        ns_to_stamp(t_ns, m.header.stamp)
        m.header.frame_id = 'housing'
        m.bearing = self.bearing
        m.condition = h['condition']
        healthy = h['condition'] == 'healthy'
        m.defect_diameter_m = 0.0 if healthy else float(h['defect_diameter_m'])
        m.defect_depth_m = 0.0 if healthy else float(h['defect_depth_m'])
        m.defect_width_m = 0.0 if healthy else float(h['defect_width_m'] or h['defect_diameter_m'])
        m.defect_angle_rad = 0.0 if healthy else float(h['defect_angle_rad'])
        m.sensor_ids = [s.sensor_id for s in self.streams]
        m.first_sample_indices = [int(first[s.sensor_id]) for s in self.streams]
        self.pub_health.publish(m)
        self.get_logger().info(f'bearing_health: {self._health_text(h)} from t = {t_ns * 1e-9:.6f} s, '
                               + ', '.join(f'{k} sample {v}' for k, v in first.items()))

    def _subscribers_ready(self) -> bool:
        """start_after_subscribers: True once every accel topic has that many subscribers."""
        counts = {k: p.get_subscription_count() for k, p in self.pubs.items()}
        if min(counts.values()) >= self.min_subs:
            return True
        self.get_logger().info(f'waiting for {self.min_subs} subscriber(s) on every accel topic before '
                               f'starting the stream (now {counts})', throttle_duration_sec=5.0)
        return False

    # -- speed input -----------------------------------------------------------------------
    def _on_shaft_state(self, msg: ShaftState) -> None:
        t_ns = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        self.any_state = True
        if self.t_start_ns is None:
            if not (math.isfinite(msg.speed_rad_s) and msg.speed_rad_s >= 0):
                return
            if not self._subscribers_ready():
                return
            if not self.fast and self.get_clock().now().nanoseconds - t_ns > self.block_ns:
                return      # a backlog from start-up: start the stream on a current state, not a stale one
            self.t_start_ns = t_ns
            self.get_logger().info(f'first shaft_state at t = {t_ns * 1e-9:.6f} s '
                                   f'({msg.speed_rad_s:.3f} rad/s): stream starts here')
            if self.fast and abs(t_ns - self.clock_ns) > NS:
                self.get_logger().warning(
                    f'shaft_state is stamped {t_ns * 1e-9:.3f} s but /clock is {self.clock_ns * 1e-9:.3f} s: '
                    'run speed_profile with use_sim_time:=true, or the rig will only run in real time')
            self._publish_health(0)
        if not self.track.add((t_ns - self.t_start_ns) * 1e-9, msg.speed_rad_s, msg.motor_speed_rad_s):
            if not (math.isfinite(msg.speed_rad_s) and msg.speed_rad_s >= 0):
                self.get_logger().warning(f'ignoring shaft_state with speed {msg.speed_rad_s!r} rad/s '
                                          '(must be finite and >= 0)', throttle_duration_sec=5.0)
            return
        self.last_state_wall = time.monotonic()
        ratio = self.track.motor_ratio()
        if math.isfinite(ratio) and abs(ratio / self.gearbox.first_stage_ratio - 1) > 1e-3:
            self.get_logger().warning(
                f'shaft_state says motor/shaft = {ratio:.4g} but gear_teeth give z2/z1 = '
                f'{self.gearbox.first_stage_ratio:.4g}: make first_stage_ratio (speed_profile) and '
                'gear_teeth (simulation) agree', throttle_duration_sec=10.0)
        if self.fast and self.clock_started:
            self._fast_advance()
        elif not self.fast:
            self._on_timer()        # the state that completes a due block's coverage: compute it now

    # -- block production ---------------------------------------------------------------------
    def _window(self, k: int):
        """Stream time [s] of the model window of block k: [start, end]."""
        t0 = k * self.block_s + self.lookahead_s
        return t0, t0 + self.block_s

    def _compute_block(self) -> None:
        k = self.k
        a, b = self._window(k)
        # A health switch takes effect at the first block boundary at or after the request (the
        # model's first new sample is at stream time a), never retroactively.
        if self.pending_health is not None and a >= self.pending_health[2]:
            self.health, defect, _ = self.pending_health
            self.pending_health = None
            self.model.set_defect(defect)
            self._publish_health(k)
        kt, kw = self.track.knots(a, b)
        inner = (kt > a) & (kt < b)
        kt = np.concatenate([[a], kt[inner], [b]])
        kw = np.concatenate([[self.track.speed_at(a)], kw[inner], [self.track.speed_at(b)]])
        # Model time 0 = stream time lookahead_s (model sample m is at stream time m/fs + lookahead).
        blk = self.model.advance(self.n_model, kt - self.lookahead_s, kw)
        w = self.track.speed_at(a + np.arange(self.n_model) / self.model_rate_hz)
        out = self.chain.process(blk.accel_m_s2, w)
        t_ns = self.t_start_ns + int(round(k * self.block_ns))
        for s in self.streams:
            n = self.chain.n_stream[s.sensor_id]
            m = AccelerometerBlock()
            ns_to_stamp(t_ns, m.header.stamp)
            m.header.frame_id = s.frame_id
            m.sensor_id = s.sensor_id
            m.sample_rate_hz = float(s.rate_hz)
            m.first_sample_index = k * n
            m.num_samples = n
            m.channel_names = list(s.channel_names)
            m.channel_axes = s.channel_axes
            m.data = array.array('f', out[s.sensor_id].tobytes())
            self.pubs[s.sensor_id].publish(m)
        self.k += 1
        self.track.prune_before(self._window(self.k)[0])
        if self.max_blocks is not None and self.k >= self.max_blocks:
            self.done = True
            self.get_logger().info(f'duration_s reached: {self.k} blocks '
                                   f'({self.k * self.block_s:g} s) published; streaming stopped')

    def _state_age_s(self) -> float:
        return math.inf if self.last_state_wall is None else time.monotonic() - self.last_state_wall

    def _on_timer(self) -> None:
        """Real-time pacing: publish every block whose end the clock has passed."""
        if self.t_start_ns is None or self.done:
            if self.t_start_ns is None and not self.any_state:
                self.get_logger().warning('no shaft_state received yet: is speed_profile running (same '
                                          'namespace)?', throttle_duration_sec=5.0)
            return
        now_ns = self.get_clock().now().nanoseconds
        for _ in range(20):     # bounded, so subscriptions get served between bursts
            if self.done:
                return
            t_end_ns = self.t_start_ns + int(round((self.k + 1) * self.block_ns))
            if now_ns < t_end_ns:
                return
            a, b = self._window(self.k)
            if not self.track.covers(a, b):
                # Stale = the block is overdue AND no state has arrived for the timeout: states
                # that arrive late but keep coming (a busy machine) are waited for, not replaced.
                late_s = (now_ns - t_end_ns) * 1e-9
                if late_s > self.timeout_s and self._state_age_s() > self.timeout_s:
                    self.get_logger().warning(
                        f'shaft_state stale: last state at stream time {self.track.last_time_s:.3f} s, '
                        f'block needs {b:.3f} s; holding {float(self.track.speed[-1]):.3f} rad/s. Check that '
                        'speed_profile is running', throttle_duration_sec=5.0)
                    self.track.hold_until(b)
                else:
                    return
            t_wall = time.monotonic()
            self._compute_block()
            # Report real-time misses (the block left more than one block period after its end),
            # with where the time went, so a user can tell a busy machine from a slow model.
            late_s = (self.get_clock().now().nanoseconds - t_end_ns) * 1e-9
            if late_s > self.block_s:
                self.late_blocks += 1
                self.get_logger().warning(
                    f'block {self.k - 1} published {late_s * 1e3:.0f} ms after its end (computing it took '
                    f'{(time.monotonic() - t_wall) * 1e3:.0f} ms; the rest was waiting for the CPU or for '
                    f'shaft_state); {self.late_blocks} late so far', throttle_duration_sec=5.0)

    # -- fast /clock mode ------------------------------------------------------------------------
    def _publish_clock(self, t_ns: int) -> None:
        self.clock_ns = int(t_ns)
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(self.clock_ns, NS)
        self.pub_clock.publish(c)

    def _fast_advance(self) -> None:
        progressed = False
        while not self.done:
            a, b = self._window(self.k)
            if not self.track.covers(a, b):
                # 1 ns beyond the window end, so float rounding of the state's stream time can't
                # leave the window uncovered.
                target = self.t_start_ns + int(math.ceil(b * NS)) + 1
                if target > self.clock_ns:
                    self._publish_clock(target)
                break
            self._compute_block()
            progressed = True
        if progressed:
            self.last_progress_wall = time.monotonic()

    def _fast_keepalive(self) -> None:
        """Re-send the clock when nothing moved for a while (a lost /clock message must not
        stall the rig); warn when shaft states do not come."""
        if self.done:
            return
        if not self.clock_started:
            if not self._subscribers_ready():
                return
            self.clock_started = True
            self.last_progress_wall = time.monotonic()
            self._publish_clock(0)
            return
        if time.monotonic() - self.last_progress_wall > 0.05:
            self._publish_clock(self.clock_ns)
        if time.monotonic() - self.last_progress_wall > max(self.timeout_s, 1.0):
            self.get_logger().warning(
                f'waiting for shaft_state at /clock {self.clock_ns * 1e-9:.3f} s: run speed_profile with '
                'use_sim_time:=true in the same namespace', throttle_duration_sec=5.0)


def main(args=None):
    return run_node(SimulationNode, args, name='simulation')


if __name__ == '__main__':
    sys.exit(main())
