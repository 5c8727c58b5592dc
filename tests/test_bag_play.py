"""The player as a process: a foreign (rosbags-written) bag and a converted CWRU bag replay
over DDS with their timing, /clock, topic selection and offset; broken files are refused."""
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest

from rigtest import ROOT, Collector, ros_env, spin_until

pytestmark = pytest.mark.integration
CWRU_OR = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru' / '12k_Drive_End_OR007@6_0_130.mat'


def _qos():
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)


def _measured_rate(wall_s, bag_s) -> float:
    """Bag seconds per wall second: the inverse least-squares slope of the arrival times
    against the messages' bag times (every message counts, so one late arrival barely moves it)."""
    return 1.0 / np.polyfit(np.asarray(bag_s, float), np.asarray(wall_s, float), 1)[0]


def _rosbags_bag(path: Path, n: int = 200):
    """A bag written by rosbags (an independent producer), CDR by rosbags' serializer."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from bearing_bag.schema import SEPARATOR, msg_definition
    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(get_types_from_msg(msg_definition('bearing_msgs/msg/AccelerometerBlock')
                                   .split(SEPARATOR)[0], 'bearing_msgs/msg/AccelerometerBlock'))
    Block = ts.types['bearing_msgs/msg/AccelerometerBlock']
    Header = ts.types['std_msgs/msg/Header']
    Time = ts.types['builtin_interfaces/msg/Time']
    samples = []
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection('/accel/uniaxial', 'bearing_msgs/msg/AccelerometerBlock',
                                typestore=ts)
        for k in range(n):
            t_ns = 5_000_000_000 + k * 25_000_000          # 40 blocks/s from t = 5 s
            data = np.random.default_rng(k).normal(size=2 * 256).astype(np.float32)
            samples.append(data)
            msg = Block(Header(Time(t_ns // 10**9, t_ns % 10**9), 'housing'), 'uniaxial',
                        10240.0, k * 256, 256, ['a', 'b'], ['+x', '+y'], data)
            w.write(conn, t_ns, ts.serialize_cdr(msg, Block.__msgtype__))
    return samples


def test_foreign_rosbags_bag_replays_with_timing_and_clock(rclpy_node, start_node, tmp_path):
    from rosgraph_msgs.msg import Clock

    from bearing_msgs.msg import AccelerometerBlock
    bag = tmp_path / 'foreign'
    samples = _rosbags_bag(bag)
    blocks, clocks = Collector(), Collector()
    rclpy_node.create_subscription(AccelerometerBlock, '/accel/uniaxial', blocks, _qos())
    rclpy_node.create_subscription(Clock, '/clock', clocks, 100)
    player = start_node('bearing_bag', 'player', str(bag), '--ros-args', '-p', 'rate:=2.0',
                        '-p', 'wait_for_subscribers:=1', '-p', 'delay_s:=0.5')
    n = len(samples)
    assert spin_until(rclpy_node, lambda: len(blocks) >= n, timeout=30), player.output()
    spin_until(rclpy_node, lambda: not player.alive(), timeout=10)
    assert player.proc.returncode == 0, player.output()
    got = blocks.msgs()
    assert [m.first_sample_index for m in got] == [k * 256 for k in range(n)]
    for m, ref in zip(got, samples):
        np.testing.assert_array_equal(np.frombuffer(m.data, np.float32), ref)
    # Original timing at rate 2: 199 intervals of 25 ms of bag time in 2.49 s of wall time.
    # The rate measured at this subscriber within 2 +- 0.1 (5 %): 2.5 or 1.6 (a 25 % pacing
    # error) fail; the receive jitter of a loaded machine (tens of ms) moves a fit over 200
    # arrivals in 2.5 s by about 1 %.
    t = [ts for ts, _ in blocks.items]
    assert _measured_rate(t, [k * 0.025 for k in range(n)]) == pytest.approx(2.0, abs=0.1)
    c = [m.clock.sec + m.clock.nanosec * 1e-9 for m in clocks.msgs()]
    assert len(c) >= 10 and all(b >= a for a, b in zip(c, c[1:]))
    assert 5.0 <= c[0] and c[-1] <= 5.0 + (n - 1) * 0.025 + 0.02


def test_cwru_bag_topic_selection_offset_and_rate(rclpy_node, start_node, tmp_path):
    from bearing_msgs.msg import AccelerometerBlock, ShaftState
    bag = tmp_path / 'cwru'
    conv = subprocess.run([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), 'bearing_bag',
                           'bag_convert', str(CWRU_OR), '-o', str(bag)], env=ros_env(),
                          capture_output=True, text=True, timeout=60)
    assert conv.returncode == 0, conv.stderr
    from rosgraph_msgs.msg import Clock
    blocks, shafts, clock = Collector(), Collector(), Collector()
    rclpy_node.create_subscription(AccelerometerBlock, '/accel/uniaxial', blocks, _qos())
    rclpy_node.create_subscription(ShaftState, '/shaft_state', shafts, _qos())
    rclpy_node.create_subscription(Clock, '/clock', clock, 100)
    player = start_node('bearing_bag', 'player', '--ros-args', '-p', f'bag:={bag}',
                        '-p', 'rate:=5.0', '-p', 'topics:=[accel/uniaxial]',
                        '-p', 'start_offset_s:=2.0', '-p', 'wait_for_subscribers:=1',
                        '-p', 'delay_s:=0.5')
    # Blocks from 2.0 s to the end (10.17 s): indices 24000 .. 121200 step 1200 = 82 blocks.
    assert spin_until(rclpy_node, lambda: len(blocks) >= 82, timeout=30), \
        (len(blocks), player.output())
    spin_until(rclpy_node, lambda: not player.alive(), timeout=10)
    assert player.proc.returncode == 0, player.output()
    got = blocks.msgs()
    assert [m.first_sample_index for m in got] == list(range(24000, 121991, 1200))
    assert len(shafts) == 0                             # not selected
    # 8.1 s of bag in 1.62 s of wall time at rate 5: measured at this subscriber within
    # 5 +- 0.4 (8 %), so 6.25 (a 25 % pacing error) fails.
    t = [ts for ts, _ in blocks.items]
    assert (_measured_rate(t, [m.first_sample_index / 12000 for m in got])
            == pytest.approx(5.0, abs=0.4))
    # The bag starts at the recording's date (MAT-file header: Mon Jan 31 13:59:43 2000),
    # so /clock runs from there + the 2 s offset, never from 0 ("time not set").
    start_s = datetime(2000, 1, 31, 13, 59, 43, tzinfo=timezone.utc).timestamp()
    c = [m.clock.sec + m.clock.nanosec * 1e-9 for m in clock.msgs()]
    assert c and start_s + 2.0 - 0.2 <= c[0] <= start_s + 2.0 + 0.2, c[:3]
    assert got[0].header.stamp.sec + got[0].header.stamp.nanosec * 1e-9 == \
        pytest.approx(start_s + 24000 / 12000, abs=1e-6)


def _player_error(path):
    res = subprocess.run([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), 'bearing_bag',
                          'player', str(path)], env=ros_env(), capture_output=True, text=True,
                         timeout=60)
    return res.returncode, res.stderr


def test_broken_files_are_refused_with_a_clear_error(tmp_path):
    from mcap.writer import Writer

    from bearing_bag.writer import BagWriter
    w = BagWriter(tmp_path / 'ok', chunk_size=4096)
    w.add_topic('/shaft_state', 'bearing_msgs/msg/ShaftState')
    for i in range(300):
        w.write('/shaft_state', bytes(64), i * 10**7)
    w.close()
    data = (tmp_path / 'ok' / 'ok_0.mcap').read_bytes()
    (tmp_path / 'truncated.mcap').write_bytes(data[:len(data) * 2 // 3])
    (tmp_path / 'text.mcap').write_text('hello')
    with open(tmp_path / 'protobuf.mcap', 'wb') as f:
        mw = Writer(f)
        mw.start(profile='protobuf', library='x')
        mw.finish()
    u = BagWriter(tmp_path / 'unknown')
    u.add_topic('/thing', 'no_such_pkg/msg/Thing', definition='int32 x\n',
                type_description_hash='')
    u.write('/thing', bytes(8), 0)
    u.close()
    cases = {'truncated.mcap': 'truncated', 'text.mcap': 'not an MCAP file',
             'protobuf.mcap': "MCAP profile is 'protobuf', not 'ros2'",
             'unknown': 'no_such_pkg/msg/Thing is not installed'}
    for name, problem in cases.items():
        rc, err = _player_error(tmp_path / name)
        assert rc == 1, (name, err)
        assert str(tmp_path / name) in err and problem in err, (name, err)


def test_replay_into_recorder_in_clock_mode_is_byte_exact(start_node, tmp_path):
    """player (/clock) -> DDS -> recorder with use_sim_time: the same payloads, stamped with
    the bag's time instead of the wall clock."""
    from bearing_bag.reader import BagReader
    src = ROOT / 'bags' / 'cwru_OR007_6_0'
    out = tmp_path / 'rerecorded'
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={out}',
                     '-p', 'use_sim_time:=true', '-p', 'topics:=[/clock, accel/uniaxial]')
    assert rec.wait_for_output('recording', 60.0), rec.output()
    player = start_node('bearing_bag', 'player', str(src), '--ros-args', '-p', 'rate:=10.0',
                        '-p', 'topics:=[accel/uniaxial]', '-p', 'wait_for_subscribers:=1',
                        '-p', 'delay_s:=1.0')
    end = time.monotonic() + 40
    while player.alive() and time.monotonic() < end:
        time.sleep(0.1)
    assert player.proc.returncode == 0, player.output()
    time.sleep(0.5)
    assert rec.stop() == 0, rec.output()
    src_msgs = list(BagReader(src).messages(['/accel/uniaxial']))
    got = list(BagReader(out).messages(['/accel/uniaxial']))
    assert [m.data for m in got] == [m.data for m in src_msgs]
    # log time = sim time from /clock (100 Hz at rate 10: 0.1 s of bag time resolution): the
    # bag's own log times (from 2000-01-31, the recording's date), not the wall clock
    # (~1.7e9 s): never before the message's own bag time (less one clock step), and later
    # only by the receive lag, which a loaded machine stretches (x 10 at rate 10), so the
    # upper bound is the bag's end plus 2 s of sim time (200 ms of wall lag).
    t = np.array([m.log_time_ns for m in got]) * 1e-9
    stamps = np.array([m.log_time_ns for m in src_msgs]) * 1e-9
    assert stamps[0] > 9e8 and abs(stamps[0] - time.time()) > 1e8      # a real, past epoch
    assert np.all(t - stamps >= -0.1 - 1e-6), np.min(t - stamps)
    assert np.all(np.diff(t) >= 0) and t[-1] <= stamps[-1] + 2.0, (t[-1], stamps[-1])


def test_loop_replays_the_bag_again(rclpy_node, start_node, tmp_path):
    from bearing_msgs.msg import AccelerometerBlock
    bag = tmp_path / 'short'
    _rosbags_bag(bag, n=10)
    blocks = Collector()
    rclpy_node.create_subscription(AccelerometerBlock, '/accel/uniaxial', blocks, _qos())
    start_node('bearing_bag', 'player', str(bag), '--ros-args', '-p', 'loop:=true',
               '-p', 'rate:=4.0', '-p', 'wait_for_subscribers:=1', '-p', 'clock:=false')
    assert spin_until(rclpy_node, lambda: len(blocks) >= 25, timeout=30)
    idx = [m.first_sample_index // 256 for m in blocks.msgs()][:25]
    assert idx == [k % 10 for k in range(25)]
