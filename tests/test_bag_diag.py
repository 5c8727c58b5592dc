"""Bags feed the diagnostic node: a recorded live stream, replayed, gives the same detections
as the live stream did; a bag written by rosbags (a foreign producer) is analysed."""
import array

import numpy as np
import pytest

from bearing_common.node import matched_text
from realdata import cwru
from rigtest import Collector, spin_until, spin_until_quiet, wait_matched

pytestmark = [pytest.mark.integration, pytest.mark.slow]
FS = 12000.0
BLK = 1200                                    # 0.1 s blocks
SECONDS = 6.0                                 # of the record, enough for ~20 windows
CWRU_TOPIC = '/accel/cwru'
# The player starts on seeing the diagnostic node's subscription (wait_for_subscribers), which
# can be before that subscription has matched the player on its side; a volatile subscription
# drops what it gets before. A source we do not start ourselves gets this margin (a CI run
# under load saw 0.5 s between the two sides of a match).
REPLAY_DELAY_S = 2.0


def _cwru_de():
    x, fs, shaft_hz = cwru('12k_Drive_End_OR007@6_0_130')
    assert fs == FS, fs
    return x, shaft_hz * 60.0


def _block(i0, x):
    from bearing_msgs.msg import AccelerometerBlock
    m = AccelerometerBlock(sensor_id='cwru', sample_rate_hz=FS, first_sample_index=i0,
                           num_samples=x.size, channel_names=['drive_end'], channel_axes=['+z'])
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(round(i0 * 1e9 / FS), 10**9)
    m.header.frame_id = 'housing'
    m.data = array.array('f', x.astype(np.float32).tobytes())
    return m


def _diag(start_node, rpm):
    node = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205_2RS',
                      '-p', f'shaft_speed_rpm:={rpm}', '-p', 'accel_topics:=[accel/cwru]',
                      '-p', 'publish_spectra:=false')
    assert node.wait_for_output('diagnosing bearing SKF_6205_2RS', 30.0), node.output()
    return node


def _matched(node, sub, timeout=30.0):
    """Wait until the diagnostic node's fault_detection publisher reached our subscription."""
    assert wait_matched(node, [sub], timeout)


def _key(m):
    """What a detection says, bit for bit."""
    return (m.header.stamp.sec, m.header.stamp.nanosec, m.fault_type, m.channel_name, m.detected,
            m.consecutive_windows, m.measured_hz, m.expected_hz, m.harmonics_found,
            m.amplitude, m.snr_db, m.band_low_hz, m.band_high_hz)




def test_replayed_bag_gives_the_live_detections(rclpy_node, start_node, tmp_path):
    from bearing_msgs.msg import AccelerometerBlock, FaultDetection
    x, rpm = _cwru_de()
    n = int(SECONDS * FS)
    bag = tmp_path / 'live'
    # Live: the test publishes the record over DDS; the diagnostic node and the recorder listen.
    diag = _diag(start_node, rpm)
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}',
                     '-p', 'topics:=[accel/cwru]')
    live = Collector()
    sub = rclpy_node.create_subscription(FaultDetection, 'fault_detection', live, 500)
    pub = rclpy_node.create_publisher(AccelerometerBlock, 'accel/cwru', 50)
    _matched(rclpy_node, sub)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() >= 2, 30.0), \
        diag.output() + rec.output()
    # and their side of the match (a volatile subscription drops what comes before it)
    assert diag.wait_for_output(matched_text(CWRU_TOPIC, 1), 30.0), diag.output()
    assert rec.wait_for_output(matched_text(CWRU_TOPIC, 1), 30.0), rec.output()
    for i in range(0, n, BLK):
        pub.publish(_block(i, x[i:i + BLK]))
        # ~2x real time: fast enough for a short test, slow enough that a diagnostic node
        # on a loaded 2-core machine never drops blocks (its queue holds 50)
        spin_until(rclpy_node, lambda: False, 0.05)
    diag.wait_for_output('stream ended', 30.0)    # its tail, analysed once the data stopped
    spin_until_quiet(rclpy_node, live)
    assert rec.stop() == 0, rec.output()
    diag.stop()
    rclpy_node.destroy_subscription(sub)
    live_keys = [_key(m) for m in live.msgs() if m.sensor_id == 'cwru']
    assert sum(k[2] == 'BPFO' and k[4] for k in live_keys) >= 1, live_keys[:8]
    # Replay: a fresh diagnostic node fed by the player from the recorded bag.
    diag2 = _diag(start_node, rpm)
    replay = Collector()
    _matched(rclpy_node, rclpy_node.create_subscription(FaultDetection, 'fault_detection',
                                                        replay, 500))
    player = start_node('bearing_bag', 'player', str(bag), '--ros-args', '-p', 'rate:=2.0',
                        '-p', 'wait_for_subscribers:=1', '-p', f'delay_s:={REPLAY_DELAY_S}')
    assert spin_until(rclpy_node, lambda: not player.alive(), 60.0), player.output()
    assert player.proc.returncode == 0, player.output()
    diag2.wait_for_output('stream ended', 30.0)    # its tail, analysed once the data stopped
    spin_until_quiet(rclpy_node, replay)
    replay_keys = [_key(m) for m in replay.msgs() if m.sensor_id == 'cwru']
    assert replay_keys == live_keys
    assert diag2.alive()


def test_rosbags_written_bag_is_analysed(rclpy_node, start_node, tmp_path):
    """A bag from an independent producer (rosbags' writer and CDR serializer) replays and
    the diagnostic node finds the outer-race fault at CWRU's BPFO = 3.5848 x shaft."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from bearing_bag.schema import SEPARATOR, msg_definition
    from bearing_msgs.msg import FaultDetection
    x, rpm = _cwru_de()
    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(get_types_from_msg(msg_definition('bearing_msgs/msg/AccelerometerBlock')
                                   .split(SEPARATOR)[0], 'bearing_msgs/msg/AccelerometerBlock'))
    Block = ts.types['bearing_msgs/msg/AccelerometerBlock']
    Header, Time = ts.types['std_msgs/msg/Header'], ts.types['builtin_interfaces/msg/Time']
    bag = tmp_path / 'foreign'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection('/accel/cwru', Block.__msgtype__, typestore=ts)
        for i in range(0, int(SECONDS * FS), BLK):
            t = round(i * 1e9 / FS)
            m = Block(Header(Time(t // 10**9, t % 10**9), 'housing'), 'cwru', FS, i, BLK,
                      ['drive_end'], ['+z'], x[i:i + BLK].astype(np.float32))
            w.write(c, t, ts.serialize_cdr(m, Block.__msgtype__))
    _diag(start_node, rpm)
    got = Collector()
    _matched(rclpy_node, rclpy_node.create_subscription(FaultDetection, 'fault_detection',
                                                        got, 500))
    player = start_node('bearing_bag', 'player', str(bag), '--ros-args', '-p', 'rate:=2.0',
                        '-p', 'wait_for_subscribers:=1', '-p', f'delay_s:={REPLAY_DELAY_S}')
    assert spin_until(rclpy_node, lambda: not player.alive(), 60.0), player.output()
    assert player.proc.returncode == 0, player.output()
    spin_until_quiet(rclpy_node, got)
    bpfo = [m for m in got.msgs() if m.fault_type == 'BPFO']
    # 6 s of data, 1 s windows every 0.25 s (the node's defaults): at most 21 windows.
    assert 10 <= len(bpfo) <= 21, len(bpfo)
    assert sum(m.detected for m in bpfo) >= 1
    for m in bpfo:
        assert m.expected_hz == pytest.approx(3.5848 * rpm / 60.0, rel=1e-3)   # CWRU multiple
    assert not any(m.detected for m in got.msgs() if m.fault_type == 'BPFI')


def _from_first_windows(bag, out, first_s):
    """Copy of the accelerometer topics of ``bag`` into ``out``, each stream from the block
    whose stamp is its first analysed window's start (``first_s``: sensor -> seconds).

    Returns sensor -> stamp [s] of the first block the bag holds, so the caller can check
    that the bag has everything the live node analysed.
    """
    from rclpy.serialization import deserialize_message

    from bearing_bag.reader import BagReader
    from bearing_bag.writer import BagWriter
    from bearing_msgs.msg import AccelerometerBlock
    r = BagReader(bag)
    topics = [t for t in r.topics if t.startswith('/accel/')]
    w = BagWriter(out)
    for t in topics:
        i = r.topics[t]
        w.add_topic(t, i.type, i.offered_qos_profiles, i.type_description_hash or None,
                    i.definition)
    first_in_bag = {}
    for m in r.messages(topics):
        b = deserialize_message(bytes(m.data), AccelerometerBlock)
        t0 = b.header.stamp.sec + b.header.stamp.nanosec * 1e-9
        first_in_bag.setdefault(b.sensor_id, t0)
        if b.sensor_id in first_s and t0 >= first_s[b.sensor_id] - 1e-6:
            w.write(m.topic, bytes(m.data), m.log_time_ns)
    w.close()
    return first_in_bag


def test_simulated_rig_recorded_and_replayed_gives_the_same_detections(rclpy_node, start_node,
                                                                       tmp_path):
    """The rig (speed_profile + simulation, outer-race spall, 600 rpm) is
    recorded while a diagnostic node analyses it live; the bag replayed into a fresh
    diagnostic node gives the same detections, bit for bit.

    The analysis of a stream depends on where it starts (windows are laid from the first
    block received, and the kurtogram band is carried from window to window), so the replay
    must start each stream at the block the live node started with: the bag is cut there
    (each stream from the stamp of its first live window). A live node that received the
    rig's first blocks later than the recorder (DDS matching under load) then
    gives the same detections as the replay, by design. The bag must hold every block from
    the live node's first one: a recorder that missed blocks the live node analysed fails.
    """
    from bearing_msgs.msg import AccelerometerBlock, FaultDetection
    bag = tmp_path / 'rig'
    # Both diagnostic runs take the speed from the parameter (shaft_state remapped away),
    # so the only input is the accelerometer stream that the bag carries.
    diag_args = ('--ros-args', '-p', 'bearing:=ER16K', '-p', 'shaft_speed_rpm:=600.0',
                 '-p', 'publish_spectra:=false', '-r', 'shaft_state:=/unused/shaft_state',
                 '-r', 'tachometer:=/unused/tachometer')
    diag = start_node('bearing_diag', 'diagnostic', *diag_args)
    assert diag.wait_for_output('diagnosing bearing ER16K', 30.0), diag.output()
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}',
                     '-p', 'topics:=[accel/triaxial, accel/uniaxial, shaft_state, bearing_health]')
    assert rec.wait_for_output('recording', 60.0), rec.output()
    live, blocks = Collector(), Collector()
    sub = rclpy_node.create_subscription(FaultDetection, 'fault_detection', live, 500)
    accel_subs = [rclpy_node.create_subscription(AccelerometerBlock, 'accel/uniaxial', blocks,
                                                 100),
                  rclpy_node.create_subscription(AccelerometerBlock, 'accel/triaxial', Collector(),
                                                 100)]
    _matched(rclpy_node, sub)
    # Real time (not the /clock mode, which runs as fast as the model): the live
    # diagnostic node must not be overrun on a loaded machine, or live != replay.
    sim = start_node('bearing_sim', 'simulation', '--ros-args',
                     '-p', 'condition:=outer_race', '-p', 'duration_s:=4.0',
                     '-p', 'start_after_subscribers:=3')      # diagnostic, recorder, this test
    # No block before the first shaft state: the profile starts once the recorder has matched
    # the simulation on its side, so the bag holds the stream from its first block.
    for topic in ('/accel/triaxial', '/accel/uniaxial'):
        assert rec.wait_for_output(matched_text(topic, 1), 60.0), rec.output()
    start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'preset:=seed_600rpm')
    assert spin_until(rclpy_node, lambda: len(blocks) >= 40, 90.0), sim.output()[-2000:]
    diag.wait_for_output('stream ended', 30.0)    # its tail, analysed once the data stopped
    spin_until_quiet(rclpy_node, live)
    assert rec.stop() == 0, rec.output()
    diag.stop()
    rclpy_node.destroy_subscription(sub)
    for s in accel_subs:              # so that the player's wait_for_subscribers counts diag2
        rclpy_node.destroy_subscription(s)
    live_msgs = live.msgs()
    live_keys = [_key(m) for m in live_msgs]
    assert sum(k[2] == 'BPFO' and k[4] for k in live_keys) >= 3, live_keys[:8]
    first_live = {}
    for m in live_msgs:
        first_live.setdefault(m.sensor_id, m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
    assert sorted(first_live) == ['triaxial', 'uniaxial'], first_live
    cut = tmp_path / 'rig_from_first_windows'
    first_in_bag = _from_first_windows(bag, cut, first_live)
    print('first live window / first block in the bag [s]:',
          {s: (round(first_live[s], 3), round(first_in_bag[s], 3)) for s in first_live})
    for sensor, t in first_live.items():
        assert first_in_bag[sensor] <= t + 1e-6, \
            f'{sensor}: the bag starts at {first_in_bag[sensor]:.3f} s, after the live ' \
            f'node\'s first window at {t:.3f} s: the recorder missed blocks'

    diag2 = start_node('bearing_diag', 'diagnostic', *diag_args)
    assert diag2.wait_for_output('diagnosing bearing ER16K', 30.0), diag2.output()
    replay = Collector()
    _matched(rclpy_node, rclpy_node.create_subscription(FaultDetection, 'fault_detection',
                                                        replay, 500))
    player = start_node('bearing_bag', 'player', str(cut), '--ros-args', '-p', 'rate:=1.0',
                        '-p', 'wait_for_subscribers:=1', '-p', f'delay_s:={REPLAY_DELAY_S}')
    assert spin_until(rclpy_node, lambda: not player.alive(), 60.0), player.output()
    assert player.proc.returncode == 0, player.output()
    diag2.wait_for_output('stream ended', 30.0)    # its tail, analysed once the data stopped
    spin_until_quiet(rclpy_node, replay)
    assert [_key(m) for m in replay.msgs()] == live_keys
