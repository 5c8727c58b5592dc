"""The rig on the network: speed_profile and simulation as separate processes over DDS.

What is asserted, and where the numbers come from:
- continuity: next.first_sample_index == this.first_sample_index + num_samples (message contract);
- stamps: stamp = stamp_0 + first_sample_index / rate to 1 us, i.e. no drift (message contract);
- rates: the stage-1 gear-mesh line must sit at z2 x shaft frequency = 80 x 10 Hz = 800 Hz when
  the spectrum uses the declared sample rate (physics of the gearbox, default teeth 32/80);
- fault: in the squared envelope spectrum (computed here) of a damaged outer ring at 600 rpm the
  strongest line of 5-100 Hz is BPFO: within 1 % of the line the slipping cage gives,
  (1 - cage_slip) x BPFO (BPFO from the catalog, bearing_diag/bearing.py), and within 2 % of the
  kinematic BPFO (real bearings slip 1-2 %); >= 20 dB above the median of that band. Healthy: no
  line within +-1 % of BPFO reaches 10 dB above the median (chi-square noise: P ~ 1e-3).
"""
import math
import signal as os_signal
import time

import numpy as np
import pytest
from scipy import signal

from bearing_common.catalog import load_bearing
from rigtest import ROOT, Collector, spin_until, wait_matched

pytestmark = pytest.mark.integration

SHAFT_HZ = 10.0          # seed preset seed_600rpm: motor 1500 rpm / 2.5
CAGE_SLIP = 0.01         # the simulation's default cage_slip
BLOCK_S = 0.1
PARAMS = ROOT / 'bearing_sim' / 'config' / 'rig.yaml'


def _subscribe(node, ns=''):
    from rclpy.qos import DurabilityPolicy, QoSProfile

    from bearing_msgs.msg import AccelerometerBlock, BearingHealth
    got = {'triaxial': Collector(), 'uniaxial': Collector(), 'health': Collector()}
    subs = [node.create_subscription(AccelerometerBlock, f'{ns}accel/{sid}', got[sid],
                                     QoSProfile(depth=200))
            for sid in ('triaxial', 'uniaxial')]
    node.create_subscription(BearingHealth, f'{ns}bearing_health', got['health'],
                             QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    return got, subs


def _wait_matched(node, subs, sim):
    """Until this side of every accel subscription has matched the simulation's publisher.

    The simulation starts when it sees its subscribers (start_after_subscribers), which can
    be hundreds of ms before a subscriber has matched it on its side (under load: 5 blocks
    lost in a CI run); a volatile subscription drops what it gets before that. So the speed
    profile, without which no block is computed, is started only after this.
    """
    assert wait_matched(node, subs, 60.0), sim.output()[-3000:]


def _t(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def _check_stream(msgs, sid, rate, n_ch, names):
    assert msgs, f'no {sid} blocks'
    n = int(round(rate * BLOCK_S))
    for m in msgs:
        assert m.sensor_id == sid and m.sample_rate_hz == rate and m.num_samples == n
        assert list(m.channel_names) == names and len(m.data) == n_ch * n
    idx = [m.first_sample_index for m in msgs]
    assert (idx[0] == 0
            and all(b - a == n for a, b in zip(idx, idx[1:]))), f'{sid}: gap/overlap in {idx}'
    t0 = _t(msgs[0].header.stamp)
    err = [abs(_t(m.header.stamp) - (t0 + m.first_sample_index / rate)) for m in msgs]
    assert max(err) < 1e-6, f'{sid}: stamps drift from t0 + index/rate by up to {max(err)} s'


def _channel(msgs, name):
    c = list(msgs[0].channel_names).index(name)
    n = msgs[0].num_samples
    return np.concatenate([np.frombuffer(m.data, np.float32).reshape(-1, n)[c]
                           for m in msgs]).astype(float)


def _envelope_spectrum(x, fs):
    """Squared envelope spectrum (Randall & Antoni 2011): band-pass 0.5-10 kHz, |analytic|^2,
    Hann."""
    sos = signal.butter(4, [500.0, 10000.0], 'bandpass', fs=fs, output='sos')
    e = np.abs(signal.hilbert(signal.sosfiltfilt(sos, x))) ** 2
    e -= e.mean()
    spec = np.abs(np.fft.rfft(e * np.hanning(e.size))) ** 2
    return np.fft.rfftfreq(e.size, 1.0 / fs), spec


def _run_fast(start_node, rclpy_node, condition, duration_s=6.0, model_mode=None):
    from rosgraph_msgs.msg import Clock
    got, subs = _subscribe(rclpy_node)
    got['clock'] = Collector()
    rclpy_node.create_subscription(Clock, '/clock', got['clock'], 100)
    sim = start_node('bearing_sim', 'simulation', '--ros-args', '-p', 'fast_clock:=true',
                     '-p', f'condition:={condition}', '-p', f'duration_s:={duration_s}',
                     '-p', 'start_after_subscribers:=1',
                     *(['-p', f'model_mode:={model_mode}'] if model_mode else []))
    _wait_matched(rclpy_node, subs, sim)
    start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'use_sim_time:=true',
               '-p', 'preset:=seed_600rpm')
    n_blocks = int(round(duration_s / BLOCK_S))
    ok = spin_until(rclpy_node,
                    lambda: len(got['triaxial']) >= n_blocks and len(got['uniaxial']) >= n_blocks,
                    timeout=90.0)
    assert ok, f'got {len(got["triaxial"])}/{len(got["uniaxial"])} of {n_blocks} blocks; ' \
               f'simulation log:\n{sim.output()[-3000:]}'
    spin_until(rclpy_node, lambda: False, timeout=0.5)      # anything beyond duration_s
                                                            # would show up now
    return got, sim, n_blocks


@pytest.mark.parametrize('condition, model_mode',
                         [('outer_race', None), ('healthy', None), ('outer_race', 'reduced')])
def test_fast_clock_rig_at_600_rpm(start_node, rclpy_node, condition, model_mode):
    """The default model (multibody) and the reduced one, each through the whole rig chain."""
    got, sim, n_blocks = _run_fast(start_node, rclpy_node, condition, model_mode=model_mode)
    assert f'ER16K {model_mode or "multibody"} model at' in sim.output(), sim.output()[-2000:]
    tri, uni = got['triaxial'].msgs(), got['uniaxial'].msgs()
    # Deterministic sample count in /clock mode: exactly duration_s worth of blocks, no more.
    assert len(tri) == n_blocks and len(uni) == n_blocks
    _check_stream(tri, 'triaxial', 25600.0, 3, ['x', 'y', 'z'])
    _check_stream(uni, 'uniaxial', 51200.0, 2, ['uniaxial_a', 'uniaxial_b'])
    assert _t(tri[0].header.stamp) == _t(uni[0].header.stamp)        # both streams start together
    health = got['health'].msgs()
    assert (health and health[0].condition == condition
            and list(health[0].first_sample_indices) == [0, 0])
    # /clock (owned by the simulation) only moves forward and has passed the end of every block.
    clock = [_t(c.clock) for c in got['clock'].msgs()]
    assert clock and all(b >= a for a, b in zip(clock, clock[1:]))
    assert clock[-1] >= _t(tri[-1].header.stamp) + BLOCK_S

    # Declared rate vs content: stage-1 mesh line at 80 x 10 Hz = 800 Hz (1/6 Hz bins; +-0.5 Hz).
    x = _channel(tri, 'x')
    f = np.fft.rfftfreq(x.size, 1 / 25600.0)
    a = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    band = (f > 700) & (f < 900)
    assert f[band][np.argmax(a[band])] == pytest.approx(80 * SHAFT_HZ, abs=0.5)

    bpfo = load_bearing('ER16K').fault_orders()['BPFO'] * SHAFT_HZ      # 35.72 Hz
    fe, ses = _envelope_spectrum(_channel(uni, 'uniaxial_a'), 51200.0)
    band = (fe > 5) & (fe < 100)
    floor = np.median(ses[band])
    near = (fe > 0.99 * bpfo) & (fe < 1.01 * bpfo)
    if condition == 'healthy':
        assert 10 * np.log10(ses[near].max() / floor) < 10.0
        return
    i = np.flatnonzero(band)[np.argmax(ses[band])]
    # Sub-bin line frequency: parabola through the log spectrum at the peak.
    y0, y1, y2 = np.log(ses[i - 1:i + 2])
    f_line = fe[i] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) * (fe[1] - fe[0])
    assert 10 * np.log10(ses[i] / floor) >= 20.0
    assert f_line == pytest.approx(bpfo, rel=0.02)
    if model_mode == 'reduced':     # the imposed slip puts the line 1 % below the kinematic BPFO
        assert f_line == pytest.approx((1 - CAGE_SLIP) * bpfo, rel=0.005)
    else:   # multibody: the slip comes out of the dynamics
            # and is a few 0.1 % (README, cage slip sign)
        assert f_line == pytest.approx(bpfo, rel=0.005)


def test_real_time_rig_in_a_namespace_switches_health_at_run_time(start_node, rclpy_node):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from bearing_msgs.msg import ShaftState, Tachometer
    got, subs = _subscribe(rclpy_node, '/rig2/')
    other, _ = _subscribe(rclpy_node, '/')          # the un-namespaced topics must stay silent
    states, tach = Collector(), Collector()
    rclpy_node.create_subscription(ShaftState, '/rig2/shaft_state', states, 100)
    rclpy_node.create_subscription(Tachometer, '/rig2/tachometer', tach, 100)
    # The shipped parameter file (preset seed_600rpm) applies in any namespace (/** keys).
    sim = start_node('bearing_sim', 'simulation', '--ros-args', '-r', '__ns:=/rig2',
                     '--params-file', str(PARAMS), '-p', 'start_after_subscribers:=1')
    _wait_matched(rclpy_node, subs, sim)
    sp = start_node('bearing_sim', 'speed_profile', '--ros-args', '-r', '__ns:=/rig2',
                    '--params-file', str(PARAMS))
    assert spin_until(rclpy_node, lambda: len(got['triaxial']) >= 5,
                      timeout=60.0), sim.output()[-3000:]
    client = AsyncParameterClient(rclpy_node, '/rig2/simulation')
    assert client.wait_for_services(timeout_sec=10.0)

    def set_params(**kw):
        fut = client.set_parameters_atomically([Parameter(k, value=v) for k, v in kw.items()])
        assert spin_until(rclpy_node, fut.done, timeout=10.0)
        return fut.result().result

    # A spall deeper than the outer ring is thick is rejected, naming the parameter.
    r = set_params(condition='outer_race', defect_depth_m=0.009)
    assert not r.successful and 'defect_depth_m' in r.reason
    # Read-only parameters cannot change at run time.
    assert not set_params(uniaxial_rate_hz=12800.0).successful
    n_before = len(got['uniaxial'])
    t_request = time.time()
    assert set_params(condition='outer_race', defect_depth_m=0.2e-3).successful
    assert spin_until(rclpy_node,
                      lambda: any(h.condition == 'outer_race' for h in got['health'].msgs()),
                      timeout=10.0), sim.output()[-3000:]
    assert spin_until(rclpy_node, lambda: len(got['uniaxial']) >= n_before + 5, timeout=10.0)
    h = [h for h in got['health'].msgs() if h.condition == 'outer_race'][0]
    uni = got['uniaxial'].msgs()
    tri = got['triaxial'].msgs()
    _check_stream(uni, 'uniaxial', 51200.0, 2, ['uniaxial_a', 'uniaxial_b'])
    _check_stream(tri, 'triaxial', 25600.0, 3, ['x', 'y', 'z'])
    # The switch is at a sample boundary after the request, published with that sample per stream,
    # and its stamp is the time of that sample.
    first = dict(zip(h.sensor_ids, h.first_sample_indices))
    assert first['uniaxial'] >= n_before * 5120
    t0 = _t(uni[0].header.stamp)
    assert _t(h.header.stamp) == pytest.approx(t0 + first['uniaxial'] / 51200.0, abs=1 / 51200.0)
    assert _t(h.header.stamp) == pytest.approx(t0 + first['triaxial'] / 25600.0, abs=1 / 25600.0)
    # Never retroactive: the first damaged sample is not older than the request (same machine
    # clock; 1 ms for the float resolution of wall-clock seconds and clock reads).
    assert _t(h.header.stamp) >= t_request - 1e-3
    # Real-time pacing: a block never describes the future (its end is before it arrives).
    wall_minus_mono = time.time() - time.monotonic()
    for rx, m in got['uniaxial'].items:
        assert _t(m.header.stamp) + BLOCK_S <= rx + wall_minus_mono + 1e-3
    assert len(other['triaxial']) == 0 and len(other['uniaxial']) == 0
    # shaft_state: a 50 Hz grid (20 ms apart, exact; the default publish_rate_hz), 600 rpm =
    # 62.83 rad/s, angle advancing by speed x 20 ms, motor 2.5 x faster.
    # (the stream may have started within a second of the profile: wait for enough of both)
    assert spin_until(rclpy_node, lambda: len(states) > 25 and
                      sum(len(m.pulse_offsets_s) for m in tach.msgs()) > 10, timeout=10.0)
    st = states.msgs()
    ts_ns = np.array([m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for m in st],
                     dtype=np.int64)
    assert len(st) > 25 and np.all(np.abs(np.diff(ts_ns) - 20_000_000) <= 1), (len(st),
                                                                               np.diff(ts_ns)[:20])
    assert all(m.shaft_id == 'intermediate' and m.speed_rad_s == pytest.approx(20 * math.pi) and
               m.motor_speed_rad_s == pytest.approx(50 * math.pi) for m in st)
    np.testing.assert_allclose(np.diff([m.angle_rad for m in st]), 20 * math.pi * 0.020, rtol=1e-9)
    # tachometer: one pulse per revolution = every 0.1 s, running index continuous over messages.
    tm = tach.msgs()
    # relative: ns resolution
    pulses = np.concatenate([(m.header.stamp.sec - tm[0].header.stamp.sec)
                             + (m.header.stamp.nanosec - tm[0].header.stamp.nanosec) * 1e-9
                             + np.asarray(m.pulse_offsets_s) for m in tm])
    idx = np.concatenate([m.first_pulse_index + np.arange(len(m.pulse_offsets_s)) for m in tm])
    assert pulses.size > 10 and np.all(np.diff(idx) == 1)
    np.testing.assert_allclose(np.diff(pulses), 0.1, atol=1e-8)
    # Clean shutdown on SIGTERM.
    assert sim.stop(os_signal.SIGTERM) == 0 and sp.stop(os_signal.SIGTERM) == 0


@pytest.mark.parametrize('exe, args, name', [
    ('simulation', ['-p', 'bearing:=NOPE6205'], 'bearing'),
    ('simulation', ['-p', 'condition:=cracked'], 'condition'),
    ('simulation', ['-p', 'defect_diameter_m:=.nan'], 'defect_diameter_m'),
    ('speed_profile', ['-p', 'motor_speed_rpm:=-100.0'], 'motor_speed_rpm'),
    ('speed_profile', ['-p', 'preset:=seed_999rpm'], 'preset'),
])
def test_bad_parameters_exit_non_zero_naming_the_parameter(start_node, exe, args, name):
    p = start_node('bearing_sim', exe, '--ros-args', *args)
    p.proc.wait(timeout=120)     # an upper bound: start-up (numba,
                                 # rclpy) is slow on a loaded machine
    assert p.proc.returncode not in (0, None)
    assert name in p.output(), p.output()


def test_fast_clock_keeps_its_final_time_for_a_late_subscriber(start_node, rclpy_node):
    """/clock is volatile and a /clock-mode rig can end within a second: a monitor that matches
    it after the last block must still learn where the clock stopped (the simulation re-sends
    the final time once per second; make demo's monitor waited for it in vain once under load)."""
    from rosgraph_msgs.msg import Clock
    got, sim, _n = _run_fast(start_node, rclpy_node, 'healthy', duration_s=1.0)
    end = max(_t(m.header.stamp) for m in got['triaxial'].msgs()) + BLOCK_S
    assert sim.wait_for_output('streaming stopped', 30.0), sim.output()[-2000:]
    late = Collector()
    rclpy_node.create_subscription(Clock, '/clock', late, 10)      # after the end of the stream
    assert spin_until(rclpy_node, lambda: any(_t(c.clock) >= end - 1e-9 for c in late.msgs()),
                      15.0), \
        ([_t(c.clock) for c in late.msgs()], end, sim.output()[-2000:])


def test_fast_clock_runs_are_deterministic(start_node, rclpy_node):
    """Same parameters and seed -> the same samples, bit for bit: in /clock mode nothing depends on
    wall time (sample counts come from the clock, speed knots from the clock's grid)."""
    runs = []
    for _ in range(2):
        got, sim, _n = _run_fast(start_node, rclpy_node, 'outer_race', duration_s=1.0)
        runs.append([bytes(m.data) for m in got['uniaxial'].msgs()] + [
            bytes(m.data) for m in got['triaxial'].msgs()])
        sim.stop()
        for c in got.values():
            c.items.clear()
    assert len(runs[0]) == 20 and runs[0] == runs[1]
