"""analyze_dataset gives the diagnostic node's per-window verdicts: the two shipped CWRU bags
replayed by the player through the diagnostic node over DDS, and the same bags through
bearing_diag.batch (no DDS); and the .mat sources give the verdicts of their bags, bearing by
bearing."""
from pathlib import Path

import pytest

from rigtest import ROOT, Collector, spin_until, spin_until_quiet, wait_matched

pytestmark = [pytest.mark.integration, pytest.mark.slow]
BAGS = {'cwru_OR007_6_0': '12k_Drive_End_OR007@6_0_130.mat',
        'cwru_IR007_0': '12k_Drive_End_IR007_0_105.mat'}
CWRU = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru'


def _key(sensor, t0_s, fault_type, channel, detected, consecutive):
    # stamps to the microsecond (a window start is a sample time at 12 kHz: 83 us apart)
    return (sensor, round(t0_s * 1e6), fault_type, channel, bool(detected), int(consecutive))




@pytest.mark.parametrize('bag, speed',
                         [(b, 'given') for b in sorted(BAGS)] + [('cwru_IR007_0', 'estimate')])
def test_replayed_bag_verdicts_equal_analyze_dataset(rclpy_node, start_node, bag, speed):
    """speed 'given': the bag's shaft_state is played (order domain); 'estimate': only the
    accelerometer topic is played, and both estimate the speed from the vibration."""
    from bearing_diag.batch import Settings, analyze_file
    from bearing_msgs.msg import FaultDetection
    path = ROOT / 'bags' / bag
    diag = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205_2RS',
                      '-p', 'channels:=[drive_end]', '-p', 'publish_spectra:=false')
    assert diag.wait_for_output('diagnosing bearing SKF_6205_2RS', 30.0), diag.output()
    got = Collector()
    sub = rclpy_node.create_subscription(FaultDetection, 'fault_detection', got, 1000)
    assert wait_matched(rclpy_node, [sub], 30.0)
    # the documented replay recipe: the player waits for the node's subscriptions
    topics = '[/accel/uniaxial,/shaft_state]' if speed == 'given' else '[/accel/uniaxial]'
    player = start_node('bearing_bag', 'player', str(path), '--ros-args', '-p', 'rate:=2.0',
                        '-p', 'wait_for_subscribers:=1', '-p', f'topics:={topics}')
    assert spin_until(rclpy_node, lambda: not player.alive(), 120.0), player.output()
    assert player.proc.returncode == 0, player.output()
    # the node analyses the stream's tail once the data stopped (stale_timeout_s), as the batch
    # does at the file's end: wait for it (a record that ends on a window boundary has no tail,
    # hence no assert here: the comparison below tells), then for the last messages
    diag.wait_for_output('stream ended', 60.0)
    spin_until_quiet(rclpy_node, got, quiet_s=3.0, timeout=60.0)
    assert diag.alive(), diag.output()
    node = sorted(_key(m.sensor_id, m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                       m.fault_type,
                       m.channel_name, m.detected, m.consecutive_windows) for m in got.msgs())
    batch = analyze_file(path,
                         Settings(bearing='SKF_6205_2RS', channels=('drive_end',), speed=speed))
    assert not batch.error, batch.error
    assert batch.speed_source == ('given: shaft_state' if speed == 'given' else 'estimated')
    ours = sorted(_key(v.sensor, v.t0_s, v.fault_type, v.channel, v.detected,
                       v.consecutive_windows)
                  for v in batch.verdicts)
    # every window of the bag with a speed, the first one included (the player waited for
    # the node); without a speed input the first windows wait for 3 agreeing estimates
    if speed == 'given':
        assert len(node) == len(ours) == 4 * batch.windows and batch.windows >= 26
    assert len(ours) >= 4 * 20
    assert node == ours
    want = 'BPFO' if 'OR' in bag else 'BPFI'
    assert batch.alarms[want] >= 1 and sum(batch.alarms.values()) == batch.alarms[want]


def test_recording_files_give_the_verdicts_of_their_bags():
    """bag_convert's bag and the .mat it came from: the same windows, the same verdicts."""
    from bearing_bag.reader import BagReader
    from bearing_diag.batch import analyze_file
    for bag, src in BAGS.items():
        a = analyze_file(ROOT / 'bags' / bag)
        b = analyze_file(CWRU / src)
        assert not a.error and not b.error, (a.error, b.error)
        t0 = BagReader(ROOT / 'bags' / bag).start_ns * 1e-9
        # per bearing: the drive-end SKF 6205 on drive_end (the labelled one, the input's own
        # fields) and the fan-end SKF 6203 on fan_end, from the bag's custom_data as from the .mat
        assert [(r.bearing, r.channels) for r in a.bearings] == [
            (r.bearing, r.channels) for r in b.bearings] \
            == [('SKF_6205_2RS', 'drive_end'), ('SKF_6203_2RS', 'fan_end')]
        for ra, rb in zip([a] + a.bearings, [b] + b.bearings):
            ka = [_key(v.sensor, v.t0_s - t0, v.fault_type, v.channel, v.detected,
                       v.consecutive_windows)
                  for v in ra.verdicts]
            kb = [_key(v.sensor, v.t0_s, v.fault_type, v.channel, v.detected,
                       v.consecutive_windows)
                  for v in rb.verdicts]
            assert ka == kb and ka
        assert a.channels == b.channels == 'drive_end'
        assert Path(a.file).name == bag
