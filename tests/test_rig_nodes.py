"""The rig nodes refuse what would silently give a wrong rig, and start a ramp at its start.

Each test starts the real executables as separate processes on an isolated domain:
- a second /clock owner is refused (exit 2) by ``simulation fast_clock:=true``;
- speed_profile and simulation with different ``gear_teeth`` (one shaft_state ratio, another
  gearbox): the simulation refuses (exit 2) instead of streaming mesh lines of a gearbox the
  speed does not come from;
- an invalid rig parameter is named by the library field it feeds, mapped 1:1 to the
  node's own parameter (not a list of candidates);
- started in the documented order (speed_profile first, real time), a seed ramp stream starts
  near the ramp's first state: within 1 s of it (16.7 rpm of the 160 rpm ramp), not the
  simulation's start-up into it;
- speed_profile on /clock (this test owns the clock): a subscriber that matched after the
  first state was sent gets that state when the clock is re-sent at profile time 0 (the
  simulation in /clock mode waits for it and would never move the clock otherwise); once the
  clock has moved, a repeated clock sends nothing again.
"""
import math
import time

import pytest

from bearing_common.node import ns_to_stamp, stamp_to_ns
from rigtest import Collector, spin_until, wait_matched

pytestmark = pytest.mark.integration
MATCH_LAG_S = 1.0      # bound on DDS's reader-side match delay on a loaded machine [s]



def _t(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def _exit_code(proc, timeout=300.0):     # an upper bound: start-up is slow on a loaded machine
    proc.proc.wait(timeout=timeout)
    return proc.proc.returncode


def test_second_clock_owner_is_refused(start_node, rclpy_node):
    from rosgraph_msgs.msg import Clock
    other = rclpy_node.create_publisher(Clock, '/clock', 10)
    other.publish(Clock())
    sim = start_node('bearing_sim', 'simulation', '--ros-args', '-p', 'fast_clock:=true')
    assert _exit_code(sim) == 2, sim.output()[-2000:]
    out = sim.output()
    assert 'another node publishes /clock' in out and rclpy_node.get_name() in out, out[-2000:]
    assert 'parameter fast_clock' in out


def test_gear_teeth_mismatch_between_the_nodes_is_refused(start_node, rclpy_node):
    # speed_profile on a 3:1 first stage, the simulation on the default 80/32 = 2.5:1.
    start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'preset:=seed_600rpm',
               '-p', 'gear_teeth:=[30, 90, 48, 72]')
    sim = start_node('bearing_sim', 'simulation', '--ros-args')
    assert _exit_code(sim) == 2, sim.output()[-2000:]
    out = sim.output()
    assert ('parameter gear_teeth' in out and '[32, 80, 48, 72]' in out
            and 'speed_profile' in out), out[-2000:]


def test_same_gear_teeth_from_the_shared_config_run(start_node, rclpy_node):
    """Positive control of the refusal: both nodes on one gearbox other than the default stream."""
    from bearing_msgs.msg import AccelerometerBlock
    got = Collector()
    rclpy_node.create_subscription(AccelerometerBlock, 'accel/uniaxial', got, 50)
    teeth = 'gear_teeth:=[30, 90, 48, 72]'
    start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'preset:=seed_600rpm', '-p',
               teeth)
    sim = start_node('bearing_sim', 'simulation', '--ros-args', '-p', teeth)
    assert spin_until(rclpy_node, lambda: len(got) >= 3, timeout=90.0), sim.output()[-2000:]
    assert sim.alive()


@pytest.mark.parametrize('exe, value, name', [
    # does not divide 51.2 kHz
    ('simulation', 'triaxial_rate_hz:=20000.0', 'triaxial_rate_hz'),
    ('simulation', 'block_duration_s:=0.10001', 'block_duration_s'),     # not whole samples
    ('simulation', 'housing_damping_ratios:=[0.03, 1.5]', 'housing_damping_ratios'),
    ('simulation', 'shaft_1x_m_s2:=[0.2, 0.3]', 'shaft_1x_m_s2'),
    ('simulation', 'gear_teeth:=[32, 80, 48]', 'gear_teeth'),
    ('speed_profile', 'gear_teeth:=[32, 80, 48]', 'gear_teeth'),
])
def test_invalid_rig_parameter_is_named_exactly(start_node, exe, value, name):
    p = start_node('bearing_sim', exe, '--ros-args', '-p', value)
    assert _exit_code(p, 60.0) == 2, p.output()[-2000:]
    fatal = [ln for ln in p.output().splitlines() if 'FATAL' in ln]
    assert (fatal and f'parameter {name}: ' in fatal[0]
            and 'parameters ' not in fatal[0]), p.output()[-2000:]


def test_real_time_ramp_stream_starts_at_the_ramp_start(start_node, rclpy_node):
    """speed_profile first (docs/rig.md), then the simulation: the profile waits for its consumer,
    so the stream's first block is the ramp's start, not the speed ~2 s (the simulation's start-up)
    into it. The profile's time 0 is the stamp of its first tachometer message (pulse 0)."""
    from bearing_msgs.msg import AccelerometerBlock, Tachometer
    tach, blocks = Collector(), Collector()
    rclpy_node.create_subscription(Tachometer, 'tachometer', tach, 100)
    rclpy_node.create_subscription(AccelerometerBlock, 'accel/triaxial', blocks, 50)
    start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'preset:=seed_ramp')
    assert spin_until(rclpy_node, lambda: rclpy_node.count_publishers('tachometer') >= 1,
                      timeout=30.0)
    spin_until(rclpy_node, lambda: len(tach) > 0, timeout=1.0)
    assert len(tach) == 0, 'the profile started before anything subscribed to shaft_state'
    sim = start_node('bearing_sim', 'simulation', '--ros-args')
    assert spin_until(rclpy_node, lambda: len(blocks) >= 3 and len(tach) > 0,
                      timeout=90.0), sim.output()[-2000:]
    first_tach = tach.msgs()[0]
    assert first_tach.first_pulse_index == 0
    origin = _t(first_tach.header.stamp)
    # the stream's start from any block by the message contract (stamp = start + index / rate):
    # this test's own subscription may match after the first blocks left (the simulation here
    # does not wait for subscribers), and the first block it receives need not be block 0
    b0 = blocks.msgs()[0]
    start = _t(b0.header.stamp) - b0.first_sample_index / b0.sample_rate_hz
    # The profile starts when it sees the simulation's subscription; the simulation's side of
    # that match can complete later (DDS, hundreds of ms on a loaded machine) and the states
    # before it are lost to the simulation, whose stream starts on the first state it receives
    # (docs/rig.md, Timing). The bound is what the test is about: at most MATCH_LAG_S into the
    # ramp (16.7 rpm of its 160), not the simulation's whole start-up (warm-up, seconds).
    assert 0.0 <= start - origin <= MATCH_LAG_S, (start - origin, sim.output()[-2000:])


def test_cwru_stand_rig_file_runs_both_nodes(start_node, rclpy_node):
    """rig:=cwru_stand on both nodes: speed_profile runs the 2 hp setting's 1750 rpm on the direct
    drive (shaft = motor), the simulation streams the stand's one uniaxial stream (drive_end,
    fan_end, base at 12 kHz, labelled as bag_convert labels the real records), and a parameter
    given explicitly (seed) still applies."""
    import math

    from bearing_msgs.msg import AccelerometerBlock, ShaftState
    blocks, states = Collector(), Collector()
    rclpy_node.create_subscription(AccelerometerBlock, 'accel/uniaxial', blocks, 50)
    state_sub = rclpy_node.create_subscription(ShaftState, 'shaft_state', states, 100)
    rig = ['-p', 'rig:=cwru_stand', '-p', 'load:=2 hp']
    # the profile first, for two consumers (the simulation and this test), and this side of the
    # test's subscription matched before the simulation can move /clock: a fast 0.5 s run is
    # over in well under a second, so a late match would miss every state
    speed = start_node('bearing_sim', 'speed_profile', '--ros-args', *rig,
                       '-p', 'use_sim_time:=true', '-p', 'wait_for_subscribers:=2')
    assert wait_matched(rclpy_node, [state_sub]), speed.output()[-2000:]
    sim = start_node('bearing_sim', 'simulation', '--ros-args', *rig, '-p', 'fast_clock:=true',
                     '-p', 'seed:=3', '-p', 'duration_s:=0.5', '-p', 'start_after_subscribers:=1',
                     '-p', 'model_mode:=reduced')
    assert spin_until(rclpy_node, lambda: len(blocks) >= 5, timeout=90.0), sim.output()[-3000:]
    b = blocks.msgs()[0]
    assert (list(b.channel_names) == ['drive_end', 'fan_end', 'base']
            and list(b.channel_axes) == ['+z'] * 3)
    assert b.sample_rate_hz == 12000.0 and b.num_samples == 1200 and b.header.frame_id == 'housing'
    s = states.msgs()[0]
    assert s.speed_rad_s == pytest.approx(1750 * 2 * math.pi / 60, rel=1e-9)
    assert s.ratio_to_motor == 1.0 and s.shaft_id == 'motor'
    out = sim.output()
    assert ('rig cwru_stand' in out and "load '2 hp'" in out
            and 'overridden by parameters:' in out), out[-2000:]
    assert 'seed' in out.split('overridden by parameters:')[1].split(';')[0]


@pytest.mark.parametrize('exe, args, words', [
    ('simulation', ['rig:=cwru'],
     ['parameter rig', 'unknown rig name', 'cwru_stand', 'seed_gearbox']),
    ('speed_profile', ['rig:=cwru'], ['parameter rig', 'unknown rig name', 'cwru_stand']),
    ('simulation', ['rig:=cwru_stand', 'load:=5 hp'], ['parameter load', "'3 hp'"]),
    ('simulation', ['rig:=cwru_stand', 'triaxial_rate_hz:=25600.0'],
     ['parameter triaxial_rate_hz', 'no stream']),
])
def test_rig_file_errors_exit_2_naming_the_parameter(start_node, exe, args, words):
    p = start_node('bearing_sim', exe, '--ros-args', *[x for a in args for x in ('-p', a)])
    assert _exit_code(p, 60.0) == 2, p.output()[-2000:]
    fatal = [ln for ln in p.output().splitlines() if 'FATAL' in ln]
    assert fatal and all(w in fatal[0] for w in words), p.output()[-2000:]


def test_speed_profile_resends_the_first_state_while_the_clock_stands_at_its_start(start_node,
                                                                                   rclpy_node):
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock

    from bearing_msgs.msg import ShaftState
    early, late = Collector(), Collector()
    subs = [
        rclpy_node.create_subscription(ShaftState, 'shaft_state', early, QoSProfile(depth=100))]
    clock = rclpy_node.create_publisher(Clock, '/clock', 10)
    speed = start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'use_sim_time:=true',
                       '-p', 'profile:=constant', '-p', 'motor_speed_rpm:=1500.0')
    assert wait_matched(rclpy_node, subs), speed.output()[-2000:]

    def clock_until(t_ns, pred, timeout=60.0):     # /clock at t_ns, re-sent as the simulation does
        end = time.monotonic() + timeout
        while time.monotonic() < end and not pred():
            clock.publish(Clock(clock=ns_to_stamp(t_ns)))
            spin_until(rclpy_node, pred, 0.05)
        return pred()
    # profile time 0 at the first clock speed_profile takes (once it counts a subscriber)
    assert clock_until(0, lambda: len(early) > 0), speed.output()[-2000:]
    # a subscriber whose side of the match completes after that state was sent never got it
    subs.append(
        rclpy_node.create_subscription(ShaftState, 'shaft_state', late, QoSProfile(depth=100)))
    assert wait_matched(rclpy_node, subs[1:]), speed.output()[-2000:]
    assert clock_until(0, lambda: len(late) > 0), (len(early), speed.output()[-2000:])
    assert all(stamp_to_ns(m.header.stamp) == 0 for m in early.msgs() + late.msgs())
    m = late.msgs()[0]
    # motor 1500 rpm, 80/32
    assert m.speed_rad_s == pytest.approx(2 * math.pi * 1500.0 / 60.0 / 2.5)
    # the clock moves: states up to it; repeated clocks at a time past 0 send nothing again
    for _ in range(3):
        clock.publish(Clock(clock=ns_to_stamp(30_000_000)))
    assert clock_until(60_000_000,
                       lambda: any(stamp_to_ns(m.header.stamp) == 60_000_000 for m in late.msgs()))
    stamps = [t for t in (stamp_to_ns(m.header.stamp) for m in late.msgs()) if t > 0]
    assert stamps == sorted(set(stamps)) and stamps[-1] == 60_000_000, stamps
